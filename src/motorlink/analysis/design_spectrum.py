"""Amplitude spectrum of a design's response with peaks labelled by the frequency factors of
Eq. (37) (paper Figs. 9, 11, 13).

* :func:`amplitude_spectrum`: Hann-windowed, amplitude-corrected FFT of a uniformly sampled
  signal; the peaks refined by a parabola through the log amplitudes.
* :func:`label_frequency`: the explanation of a line: a harmonic kΩ1, a line mΩ0 + nΩ1 of the
  quasi-periodic response, or the simplest Eq. (37) factor (kΩ1, Ω0 ± …, ω_r ± …), natural
  frequency ω_r or effective frequency ω_r,eff of Eq. (36)'s linear part (and its sidebands).

Hands :class:`DesignSpectrum` (with :class:`SpectrumPeak`) to
:class:`motorlink.analysis.design_response.DesignTimeResponse` and to the reports;
:mod:`motorlink.analysis.design_response` re-exports every public name.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..errors import DesignError
from ..numeric.peaks import local_maxima
from ..numeric.spectral_lines import label_line

__all__ = ["DesignSpectrum", "SpectrumPeak", "amplitude_spectrum", "label_frequency"]


@dataclass(frozen=True)
class SpectrumPeak:
    """One spectral peak: frequency [Hz], amplitude, its label and the alternatives."""

    frequency_hz: float
    amplitude: float
    label: str
    family: str
    alternatives: tuple[str, ...] = ()

    def __str__(self) -> str:
        alt = f" (also {', '.join(self.alternatives)})" if self.alternatives else ""
        return f"{self.frequency_hz:9.3f} Hz  {self.amplitude:.4g}  {self.label or '?'} [{self.family or '-'}]{alt}"


def _candidates(omega0_hz: float, omega1_hz: float, natural_hz: Sequence[float], kmax: int,
                effective_hz: Sequence[float] = (), sidebands: int = 3, omega0_factors: bool = True):
    """(value Hz, label, family, complexity) of every candidate explanation of a peak.

    The Eq. (37) factors (complexity: sum of |coefficients|), the natural frequencies
    ``omega<r>`` (1), the effective frequencies of Eq. (36)'s linear part ``omega<r>_eff`` (1)
    and their sidebands ``omega<r>_eff ± k*Omega1`` (1 + k, k ≤ ``sidebands``: the node
    response is projected on the moving link axis, which modulates it at kΩ1).  With
    ``omega0_factors=False`` the factors containing Ω0 are left out.
    """
    from ..perturbation.frequency_factors import frequency_factors

    nat = np.asarray(natural_hz, float)
    out = [(float(w), f"omega{r + 1}", "natural frequency", 1) for r, w in enumerate(nat)]
    for r, w in enumerate(effective_hz):
        out.append((float(w), f"omega{r + 1}_eff", "effective natural frequency", 1))
        for k in range(1, sidebands + 1):
            kk = "" if k == 1 else f"{k}*"
            out.append((float(w) + k * omega1_hz, f"omega{r + 1}_eff + {kk}Omega1", "sideband", 1 + k))
            out.append((abs(float(w) - k * omega1_hz), f"omega{r + 1}_eff - {kk}Omega1", "sideband", 1 + k))
    for f in frequency_factors(len(nat), kmax):
        if not omega0_factors and f.coefficients[0] != 0:
            continue
        v = f.value(omega0_hz, omega1_hz, nat)
        out.append((abs(float(v)), f.expression if v >= 0 else f"-({f.expression})", f.family,
                    int(sum(abs(c) for c in f.coefficients))))
    return out


def label_frequency(frequency_hz: float, omega0_hz: float, omega1_hz: float, natural_hz: Sequence[float], *,
                    kmax: int = 12, tolerance_hz: float = 0.25, harmonic_tolerance_hz: float | None = None,
                    effective_hz: Sequence[float] = (), candidates=None,
                    omega0_lines: bool = True) -> tuple[str, str, tuple[str, ...]]:
    """The explanation of a spectral line at ``frequency_hz``.

    1. A harmonic kΩ1 (k ≤ ``kmax``) within ``harmonic_tolerance_hz`` (default a tenth of
       ``tolerance_hz``): forced lines sit exactly on the excitation frequencies;
    2. with ``omega0_lines``, likewise a line mΩ0 + nΩ1 of the quasi-periodic response
       (|m| ≤ 2, |m| + |n| ≤ ``kmax`` + 2; the simplest by
       :func:`motorlink.numeric.spectral_lines.label_line`), labelled ``Omega0 - Omega1``,
       ``Omega0 + 2*Omega1``, ``2*Omega1 - Omega0`` …;
    3. otherwise the simplest candidate of :func:`_candidates` within ``tolerance_hz``
       (smallest complexity, then nearest).

    Returns ``(label, family, alternatives)``; ``("", "", ())`` when nothing is within tolerance.
    """
    cands = candidates if candidates is not None else _candidates(omega0_hz, omega1_hz, natural_hz, kmax,
                                                                  effective_hz)
    htol = 0.1 * tolerance_hz if harmonic_tolerance_hz is None else harmonic_tolerance_hz
    near = sorted(((abs(v - frequency_hz), c, lab, fam) for v, lab, fam, c in cands
                   if abs(v - frequency_hz) <= tolerance_hz), key=lambda n: (n[0], n[1]))
    k = int(round(frequency_hz / omega1_hz)) if omega1_hz > 0 else 0
    if 1 <= k <= kmax and abs(k * omega1_hz - frequency_hz) <= htol:
        lab = "Omega1" if k == 1 else f"{k}*Omega1"
        return lab, "k*Omega1", tuple(n[2] for n in near if n[2] != lab)[:4]
    if omega0_lines and omega0_hz > 0 and omega1_hz > 0 and frequency_hz > htol:
        line = label_line(frequency_hz, {"Omega0": omega0_hz, "Omega1": omega1_hz}, max_order=max(int(kmax), 1) + 2,
                          rtol=0.0, atol=htol)
        if line is not None and 1 <= abs(line.coefficients[0]) <= 2:
            fam = next((n[3] for n in near if n[2] == line.label), "m*Omega0+n*Omega1")
            return line.label, fam, tuple(n[2] for n in near if n[2] != line.label)[:4]
    if not near:
        return "", "", ()
    best = min(near, key=lambda n: (n[1], n[0]))
    return best[2], best[3], tuple(n[2] for n in near if n[2] != best[2])[:4]


@dataclass(frozen=True)
class DesignSpectrum:
    """Single-sided amplitude spectrum (Hann window, amplitude-corrected) with labelled peaks.

    Attributes
    ----------
    frequency_hz, amplitude : the spectrum (a pure tone A cos 2πft shows as ≈ A at f).
    peaks : labelled peaks, largest first.
    name : what was analysed.  omega0_hz, omega1_hz, natural_hz, effective_hz : the
    labelling frequencies.   resolution_hz : bin width.
    """

    frequency_hz: np.ndarray
    amplitude: np.ndarray
    peaks: tuple[SpectrumPeak, ...]
    name: str
    omega0_hz: float
    omega1_hz: float
    natural_hz: tuple[float, ...]
    resolution_hz: float
    effective_hz: tuple[float, ...] = ()

    def peak_near(self, frequency_hz: float, tolerance_hz: float | None = None) -> SpectrumPeak | None:
        """The labelled peak nearest ``frequency_hz`` within ``tolerance_hz`` (default 2 bins)."""
        tol = 2 * self.resolution_hz if tolerance_hz is None else tolerance_hz
        near = [p for p in self.peaks if abs(p.frequency_hz - frequency_hz) <= tol]
        return min(near, key=lambda p: abs(p.frequency_hz - frequency_hz)) if near else None

    def summary(self) -> str:
        """Resolution and the labelled peaks, as text."""
        lines = [f"Spectrum of {self.name}: resolution {self.resolution_hz:.4g} Hz, {len(self.peaks)} peaks"]
        lines += ["  " + str(p) for p in self.peaks]
        return "\n".join(lines)

    __str__ = summary

    def to_frame(self) -> Any:
        """A pandas DataFrame with the columns ``frequency_hz`` and ``amplitude``."""
        import pandas as pd

        return pd.DataFrame({"frequency_hz": self.frequency_hz, "amplitude": self.amplitude})

    def plot(self, path: Any = None, *, ax: Any = None, max_hz: float | None = None) -> Any:
        """Amplitude spectrum with the labelled peaks (paper Figs. 9, 11, 13)."""
        from ..reports.plotting.design_response import plot_design_spectrum

        return plot_design_spectrum(self, path, ax=ax, max_hz=max_hz)


def amplitude_spectrum(t: np.ndarray, y: np.ndarray, *, omega0_hz: float, omega1_hz: float,
                       natural_hz: Sequence[float], effective_hz: Sequence[float] = (), kmax: int = 12,
                       omega0_factors: bool = True, max_peaks: int = 12,
                       min_relative_height: float = 1e-3, max_hz: float | None = None,
                       name: str = "signal", omega0_floor: float | None = None) -> DesignSpectrum:
    """Hann-windowed FFT of uniformly sampled ``y(t)``; peaks labelled by :func:`label_frequency`.

    Peaks: local maxima above ``min_relative_height`` times the largest, refined by a
    parabola through the log amplitudes of the three bins, at most ``max_peaks``; label
    tolerance max(bin, 0.5 % of the frequency), harmonics kΩ1 within 0.1 bin + 0.1 %.
    ``omega0_floor``: also keep, after those, up to ``max_peaks`` peaks labelled as lines
    mΩ0 + nΩ1 (m ≠ 0) down to ``omega0_floor`` times the largest (the eccentricity lines are µm
    beside the mm of the kΩ1 response).
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    if t.ndim != 1 or y.shape != t.shape or t.size < 16:
        raise DesignError(f"amplitude_spectrum: t and y must be 1D of the same length >= 16 (got {t.shape}, {y.shape})")
    dt = np.diff(t)
    if not np.allclose(dt, dt[0], rtol=1e-6, atol=0):
        raise DesignError("amplitude_spectrum: t must be uniformly spaced")
    if not np.all(np.isfinite(y)):
        raise DesignError("amplitude_spectrum: y has non-finite values")
    n = t.size
    w = np.hanning(n)
    Y = np.fft.rfft((y - y.mean()) * w)
    amp = 2.0 * np.abs(Y) / w.sum()
    f = np.fft.rfftfreq(n, dt[0])
    df = f[1] - f[0]
    top = amp.max() if amp.size else 0.0
    cands = _candidates(omega0_hz, omega1_hz, natural_hz, kmax, effective_hz, omega0_factors=omega0_factors)
    peaks: list[SpectrumPeak] = []

    def refined(i: int) -> tuple[float, float]:
        fi, ai = f[i], amp[i]
        if 0 < i < n // 2:
            la, lb, lc = np.log(amp[i - 1] + 1e-300), np.log(amp[i] + 1e-300), np.log(amp[i + 1] + 1e-300)
            den = la - 2 * lb + lc
            if den < 0:
                d = 0.5 * (la - lc) / den
                fi = f[i] + d * df
                ai = math.exp(lb - 0.25 * (la - lc) * d)
        return fi, ai

    def peak_at(i: int) -> SpectrumPeak:
        fi, ai = refined(i)
        lab, fam, alt = label_frequency(fi, omega0_hz, omega1_hz, natural_hz, kmax=kmax,
                                        tolerance_hz=max(df, 0.005 * fi),
                                        harmonic_tolerance_hz=0.1 * df + 0.001 * fi, candidates=cands,
                                        omega0_lines=omega0_factors)
        return SpectrumPeak(float(fi), float(ai), lab, fam, alt)

    if top > 0:
        idx = local_maxima(amp, height=min_relative_height * top)
        idx = idx[np.argsort(-amp[idx])]
        idx = [i for i in idx if max_hz is None or f[i] <= max_hz]
        peaks = [peak_at(i) for i in idx[:max_peaks]]
        if omega0_floor is not None and omega0_factors:
            deep = local_maxima(amp, height=omega0_floor * top)
            taken = set(idx[:max_peaks])
            extra: list[SpectrumPeak] = []
            for i in deep[np.argsort(-amp[deep])]:
                if len(extra) >= max_peaks:
                    break
                if i in taken or (max_hz is not None and f[i] > max_hz):
                    continue
                fi = refined(i)[0]
                line = label_line(fi, {"Omega0": omega0_hz, "Omega1": omega1_hz}, max_order=max(int(kmax), 1) + 2,
                                  rtol=0.0, atol=0.1 * df + 0.001 * fi) if omega0_hz > 0 and omega1_hz > 0 else None
                if line is None or not 1 <= abs(line.coefficients[0]) <= 2:
                    continue  # cheap test first: the full labelling scans every Eq. (37) factor
                p = peak_at(i)
                if "Omega0" in p.label and "omega" not in p.label:  # a line m*Omega0 + n*Omega1
                    extra.append(p)
            peaks += extra
    return DesignSpectrum(f, amp, tuple(peaks), name, float(omega0_hz), float(omega1_hz),
                          tuple(float(x) for x in natural_hz), float(df), tuple(float(x) for x in effective_hz))
