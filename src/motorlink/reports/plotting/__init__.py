"""Figures of every motorlink result type, in one style (see :mod:`.style`).

Each area module (``frequencies``, ``resonance``, ``response``, ``time_response`` ...)
draws one family of results; :mod:`motorlink.reports.plots` re-exports them.
Result objects' ``.plot()`` methods import from here inside the method, so that
results never depend on matplotlib at import time.
"""
