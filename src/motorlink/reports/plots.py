"""All figures of motorlink, re-exported from :mod:`motorlink.reports.plotting`.

Result objects' ``.plot()`` methods call into these modules, which all draw with
:mod:`motorlink.reports.plotting.style`.
"""
from __future__ import annotations

from .plotting.style import COLORS, MARKERS, STABLE, UNSTABLE, new_figure, save_figure

__all__ = ["COLORS", "MARKERS", "STABLE", "UNSTABLE", "new_figure", "save_figure"]
