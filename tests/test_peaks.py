"""``numeric.peaks.local_maxima`` against ``scipy.signal.find_peaks(x, height=h)`` (the reference:
SciPy's peak finder, whose indices the spectra used before; scipy.signal is imported here only)."""
from __future__ import annotations

import sys

import numpy as np
import pytest
from scipy.signal import find_peaks

from motorlink.numeric.peaks import local_maxima

import background_runs


def _signals(rng: np.random.Generator):
    for n in (0, 1, 2, 3, 4, 5, 17, 200, 2049):
        yield rng.normal(size=n)
        yield np.round(rng.normal(size=n), 1)            # many plateaus, also at the ends
        yield rng.integers(0, 3, size=n).astype(float)   # long plateaus of few levels
        z = rng.normal(size=n)
        if n:
            z[rng.integers(0, n, size=max(1, n // 7))] = np.nan
        yield z
    t = np.linspace(0, 1, 4000)
    yield np.abs(np.fft.rfft(np.sin(2 * np.pi * 37.3 * t) + 0.1 * np.sin(2 * np.pi * 301 * t)))
    yield np.array([0.0, 1, 1, 1, 0, 2, 2, 0, 3, 3, 3, 3, 0])  # odd / even plateaus: middle, left middle
    yield np.array([1.0, 1, 1])
    yield np.array([0.0, np.inf, 0, -np.inf, 0])


@pytest.mark.parametrize("seed", range(6))
def test_local_maxima_equals_scipy_find_peaks(seed):
    rng = np.random.default_rng(seed)
    for x in _signals(rng):
        for h in (None, 0.0, 0.5, -1.0):
            ref = find_peaks(x, height=h)[0] if x.size else np.zeros(0, int)
            got = local_maxima(x, height=h)
            np.testing.assert_array_equal(got, ref, err_msg=f"x={x!r}, height={h}")
            assert got.dtype == np.intp


def test_local_maxima_refuses_2d():
    with pytest.raises(ValueError, match="one-dimensional"):
        local_maxima(np.zeros((3, 3)))


#: The imports of ``motorlink analyze`` in a fresh interpreter, started early in the background
#: (tests/background_runs.py).
START_UP = background_runs.job(
    "analyze start-up imports",
    lambda folder: [sys.executable, "-c", "import sys, motorlink.reports.analyze, motorlink.analysis.main_job, "
                    "motorlink.numeric.spectrum; print('scipy.signal' in sys.modules, 'scipy.integrate' in sys.modules)"],
    timeout=300)


@pytest.mark.background("analyze start-up imports")
def test_motorlink_analyze_start_up_leaves_out_scipy_signal_and_integrate():
    """The spectra no longer pull in scipy.signal (1.5-2 s of start-up), nor the numeric package
    scipy.integrate (0.4 s with scipy.optimize: only the solve_ivp cross-check needs it), in a fresh
    interpreter."""
    proc = START_UP.result()
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout.strip() == "False False"
