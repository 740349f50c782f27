"""Time integration and spectra.

References: the closed-form response of the damped linear oscillator
x'' + 2 z w x' + w^2 x = F cos(W t) (transient + steady state, any textbook, e.g. Inman,
"Engineering Vibration" §2.2 / §3.1) and synthetic sinusoids of known amplitude.
"""
import numpy as np
import pytest

import motorlink.numeric as mn
from motorlink.errors import DesignError


def _linear_exact(t, c, F, W, x0, v0):
    wn = 1.0
    z = c / 2
    wd = wn * np.sqrt(1 - z**2)
    X = F / np.sqrt((wn**2 - W**2) ** 2 + (c * W) ** 2)
    ph = np.arctan2(c * W, wn**2 - W**2)
    xp = X * np.cos(W * t - ph)
    xp0, vp0 = X * np.cos(-ph), -X * W * np.sin(-ph)
    A = x0 - xp0
    B = (v0 - vp0 + z * wn * A) / wd
    return np.exp(-z * wn * t) * (A * np.cos(wd * t) + B * np.sin(wd * t)) + xp


@pytest.mark.parametrize("method", ["cvodes", "scipy"])
def test_integrators_match_linear_closed_form(method):
    c, F, W = 0.1, 0.3, 1.3
    pr = mn.duffing_example(damping=c, alpha=0.0, force=F, Omega=W)
    r = mn.simulate(pr, (0, 40), [0.2, -0.1], samples=401, method=method, rtol=1e-11, atol=1e-12)
    ref = _linear_exact(r.t, c, F, W, 0.2, -0.1)
    np.testing.assert_allclose(r.x[:, 0], ref, atol=1e-8)


def test_cvodes_and_scipy_agree_on_duffing():
    pr = mn.duffing_example(Omega=1.1)
    a = mn.simulate(pr, (0, 60), [0.5, 0.0], samples=301, method="cvodes", rtol=1e-11, atol=1e-12)
    b = mn.simulate(pr, (0, 60), [0.5, 0.0], samples=301, method="scipy", rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(a.x, b.x, atol=1e-7)


def test_hann_spectrum_is_amplitude_correct_and_labels_peaks():
    dt = 0.01
    t = np.arange(8192) * dt
    df = 2 * np.pi / (t.size * dt)
    w1, w2 = 200 * df, 537.3 * df  # one on a bin, one between bins
    y = 0.7 * np.cos(w1 * t) + 0.2 * np.sin(w2 * t + 0.3) + 0.05
    spec = mn.amplitude_spectrum(t, y)
    k = int(round(w1 / df))
    assert spec.amplitude[k] == pytest.approx(0.7, rel=1e-9)
    assert spec.amplitude[0] == pytest.approx(0.05, rel=1e-6)
    sp = mn.find_peaks(spec, count=2, factors={"omega1": w1, "2*Omega": w2, "other": 3.0})
    peaks = sorted(sp.peaks, key=lambda p: p.frequency)
    assert [p.label for p in peaks] == ["omega1", "2*Omega"]
    assert peaks[1].frequency == pytest.approx(w2, rel=2e-4)
    assert peaks[1].amplitude == pytest.approx(0.2, rel=0.02)  # Hann scalloping after interpolation


def test_label_peaks_tolerance():
    out = mn.label_peaks([48.5, 47.0, 10.0], [1, 1, 1], {"10*Omega1": 48.0, "omega1": 47.0}, tolerance=0.02)
    assert [p.label for p in out] == ["10*Omega1", "omega1", None]
    with pytest.raises(DesignError, match="tolerance"):
        mn.label_peaks([1.0], [1.0], {"a": 1.0}, tolerance=0)


def test_time_response_spectrum_finds_forcing_frequency():
    pr = mn.duffing_example(Omega=0.8)
    r = mn.simulate(pr, (0, 400), samples=8001)
    sp = r.spectrum(0, factors={"Omega": 0.8, "3*Omega": 2.4})
    labels = {p.label for p in sp.peaks}
    assert "Omega" in labels and "3*Omega" in labels
    assert "TimeResponse" in str(r)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"t_span": (1.0, 0.0)}, "t_span"),
        ({"t_span": (0.0, 1.0), "x0": [1.0]}, "x0"),
        ({"t_span": (0.0, 1.0), "method": "euler"}, "method"),
        ({"t_span": (0.0, 1.0), "samples": 1}, "samples"),
    ],
)
def test_simulate_bad_input(kwargs, match):
    with pytest.raises(DesignError, match=match):
        mn.simulate(mn.duffing_example(), **kwargs)


def test_spectrum_bad_input():
    with pytest.raises(DesignError, match="uniform"):
        mn.amplitude_spectrum(np.r_[np.arange(10.0), 11.0], np.ones(11))
    with pytest.raises(DesignError, match="NaN"):
        mn.amplitude_spectrum(np.arange(10.0), np.r_[np.ones(9), np.nan])
