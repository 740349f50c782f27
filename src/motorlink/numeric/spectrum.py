"""Windowed FFT amplitude spectra with peak detection and labelling.

A Hann window with amplitude-correct scaling (``A_k = 2 |X_k| / sum(w)``: a sinusoid of amplitude
A on a bin reads A), peaks by :func:`motorlink.numeric.peaks.local_maxima` (the indices of
``scipy.signal.find_peaks`` with a height, without its import cost) refined by a parabola through the
log-amplitudes of the three bins around each maximum, and labels from a table of named
frequency factors (the combination frequencies of the paper, e.g. ``"10*Omega1"``).
Used by :class:`motorlink.numeric.simulate.TimeResponse`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
from motorlink.errors import DesignError

from .peaks import local_maxima

__all__ = ["Spectrum", "Peak", "amplitude_spectrum", "find_peaks", "label_peaks"]


@dataclass(frozen=True)
class Peak:
    """A spectral peak: angular frequency (rad/s), amplitude, and the matched label (or None)."""

    frequency: float
    amplitude: float
    label: str | None = None

    def __str__(self) -> str:
        return f"{self.frequency:.6g} rad/s  amplitude {self.amplitude:.4g}" + (f"  [{self.label}]" if self.label else "")


@dataclass(frozen=True, eq=False)
class Spectrum:
    """One-sided amplitude spectrum of a signal (angular frequencies in rad/s)."""

    frequency: np.ndarray
    amplitude: np.ndarray
    window: str = "hann"
    name: str = "signal"
    peaks: tuple = field(default=())

    def summary(self) -> str:
        """Window, bins, resolution [rad/s] and the labelled peaks, as text."""
        lines = [f"Spectrum of {self.name} ({self.window} window, {len(self.frequency)} bins, "
                 f"resolution {self.frequency[1] - self.frequency[0]:.4g} rad/s)"]
        lines += [f"  {p}" for p in self.peaks]
        return "\n".join(lines)

    __str__ = summary

    def to_frame(self):
        """A pandas DataFrame with the columns ``frequency`` [rad/s] and ``amplitude``."""
        import pandas as pd

        return pd.DataFrame({"frequency": self.frequency, "amplitude": self.amplitude})

    def plot(self, path=None, ax=None):
        """Plot the amplitude spectrum with its peaks (saved to ``path`` if given); returns the Figure."""
        from motorlink.reports.plotting.time_response import plot_spectrum

        return plot_spectrum(self, path=path, ax=ax)


def amplitude_spectrum(t: np.ndarray, y: np.ndarray, *, window: str = "hann", name: str = "signal") -> Spectrum:
    """Amplitude spectrum of samples ``y`` at uniform times ``t``.

    Raises
    ------
    DesignError
        If the samples are not uniform, too few, or contain NaN.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or y.shape != t.shape or t.size < 8:
        raise DesignError(f"amplitude_spectrum: need 1-D t and y of equal length >= 8; got {t.shape} and {y.shape}")
    if not np.all(np.isfinite(y)):
        raise DesignError("amplitude_spectrum: y contains NaN or inf")
    dt = np.diff(t)
    if np.max(np.abs(dt - dt[0])) > 1e-6 * abs(dt[0]):
        raise DesignError("amplitude_spectrum: t must be uniformly spaced")
    if window == "hann":
        w = np.hanning(t.size)
    elif window in ("none", "boxcar", "rectangular"):
        w = np.ones(t.size)
    else:
        raise DesignError(f"amplitude_spectrum: window = {window!r}: use 'hann' or 'none'")
    mean = float(np.sum(w * y) / np.sum(w))  # window-weighted mean: no leakage from off-bin lines
    Y = np.fft.rfft((y - mean) * w)
    amp = 2 * np.abs(Y) / np.sum(w)
    amp[0] = abs(mean)
    freq = 2 * np.pi * np.fft.rfftfreq(t.size, dt[0])
    return Spectrum(freq, amp, window, name)


def find_peaks(spec: Spectrum, *, min_amplitude: float | None = None, count: int = 10,
               factors: Mapping[str, float] | None = None, tolerance: float = 0.02) -> Spectrum:
    """The spectrum with its ``count`` largest peaks (refined; labelled if ``factors`` is given)."""

    a = spec.amplitude
    thr = min_amplitude if min_amplitude is not None else 1e-3 * np.max(a[1:])
    idx = local_maxima(a, height=thr)
    idx = idx[np.argsort(-a[idx])][:count]
    df = spec.frequency[1] - spec.frequency[0]
    fr, am = [], []
    for k in sorted(idx):
        if 0 < k < len(a) - 1 and min(a[k - 1], a[k], a[k + 1]) > 0:
            l0, l1, l2 = np.log(a[k - 1]), np.log(a[k]), np.log(a[k + 1])
            den = l0 - 2 * l1 + l2
            off = 0.5 * (l0 - l2) / den if den != 0 else 0.0
            fr.append(spec.frequency[k] + off * df)
            am.append(float(np.exp(l1 - 0.25 * (l0 - l2) * off)))
        else:
            fr.append(spec.frequency[k])
            am.append(a[k])
    labels = label_peaks(np.array(fr), np.array(am), factors or {}, tolerance=tolerance)
    return Spectrum(spec.frequency, spec.amplitude, spec.window, spec.name, tuple(labels))


def label_peaks(freqs, amps, factors: Mapping[str, float], *, tolerance: float = 0.02) -> list[Peak]:
    """Match each peak frequency with the nearest named frequency within a relative ``tolerance``.

    Parameters
    ----------
    freqs, amps : array_like
        Peak frequencies and amplitudes.
    factors : Mapping[str, float]
        Named frequencies, e.g. ``{"10*Omega1": 48.0, "omega1": 47.0}`` (same unit as ``freqs``).
    tolerance : float
        Largest relative distance ``|f - f_named| / f_named`` of a match.

    Examples
    --------
    >>> [p.label for p in label_peaks([47.1, 60.0], [1.0, 0.5], {"omega1": 47.0, "10*Omega1": 48.0})]
    ['omega1', None]
    """
    if tolerance <= 0:
        raise DesignError(f"label_peaks: tolerance = {tolerance!r}: must be > 0")
    out = []
    names = list(factors)
    vals = np.array([float(factors[n]) for n in names]) if names else np.zeros(0)
    for f, a in zip(np.atleast_1d(freqs), np.atleast_1d(amps)):
        label = None
        if vals.size:
            rel = np.abs(f - vals) / np.maximum(np.abs(vals), 1e-300)
            k = int(np.argmin(rel))
            if rel[k] <= tolerance:
                label = names[k]
        out.append(Peak(float(f), float(a), label))
    return out
