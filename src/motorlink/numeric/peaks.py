"""Local maxima of a sampled curve: the peak search of the spectra (no paper equation).

:func:`local_maxima` returns the same indices as ``scipy.signal.find_peaks(x, height=h)[0]``
(a sample larger than both neighbours; a flat top counts once, at the middle of the plateau,
the left one of two middles; the first and last sample are never peaks; NaN is never a peak nor
lets a neighbour be one). It exists because importing :mod:`scipy.signal` costs 1.5-2 s (it
pulls in :mod:`scipy.stats`), more than every other start-up import of ``motorlink analyze``
together, for a function the spectra call with a height threshold only.
``tests/test_peaks.py`` checks the equality against scipy on random, plateau-laden and NaN
signals. Used by :mod:`motorlink.numeric.spectrum` and
:mod:`motorlink.analysis.design_spectrum`.
"""
from __future__ import annotations

import numpy as np

__all__ = ["local_maxima"]


def local_maxima(x: np.ndarray, height: float | None = None) -> np.ndarray:
    """Indices of the local maxima of ``x`` at or above ``height`` (ascending, ``intp``).

    Parameters
    ----------
    x : (n,) samples.
    height : the smallest peak value kept (``None``: all peaks).

    Returns
    -------
    The indices ``scipy.signal.find_peaks(x, height=height)[0]`` would return.
    """
    a = np.asarray(x, dtype=float)
    if a.ndim != 1:
        raise ValueError(f"local_maxima: x must be one-dimensional (got shape {a.shape})")
    n = a.size
    if n < 3:
        return np.zeros(0, dtype=np.intp)
    # runs of equal values (NaN never equals its neighbour, so each NaN is a run of its own)
    change = np.flatnonzero(a[1:] != a[:-1]) + 1
    start = np.concatenate(([0], change))
    stop = np.concatenate((change, [n])) - 1          # last index of each run
    value = a[start]
    if value.size < 3:
        return np.zeros(0, dtype=np.intp)
    v, left, right = value[1:-1], value[:-2], value[2:]
    top = (left < v) & (right < v)                    # comparisons with NaN are False
    i = np.flatnonzero(top) + 1
    peaks = (start[i] + stop[i]) // 2
    if height is not None:
        peaks = peaks[a[peaks] >= height]
    return peaks.astype(np.intp)
