"""Figures of a design's time response (paper Figs. 8, 10, 12), its labelled amplitude spectrum
(Figs. 9, 11, 13) and the frequency-response comparison of a resonance case (Section 4).

Called by :meth:`motorlink.analysis.design_response.DesignTimeResponse.plot`,
:meth:`motorlink.analysis.design_spectrum.DesignSpectrum.plot` and
:meth:`motorlink.analysis.design_response.PaperFrequencyResponse.plot`.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from motorlink.reports.plotting.style import COLORS, MARKERS, STABLE, UNSTABLE, new_figure, save_figure

__all__ = ["plot_design_spectrum", "plot_design_time_response", "plot_paper_frequency_response"]


def plot_design_spectrum(spec: Any, path: Any = None, *, ax: Any = None, max_hz: float | None = None) -> Any:
    """Amplitude spectrum (log scale) up to ``max_hz`` with its labelled peaks, the natural
    frequencies ω_r (dotted) and the effective ones ω_r,eff of Eq. (36)'s linear part (dashed)."""
    if ax is None:
        fig, ax = new_figure()
    else:
        fig = ax.figure
    f, a = spec.frequency_hz, spec.amplitude
    m = f <= max_hz if max_hz is not None else np.ones_like(f, bool)
    ax.semilogy(f[m][1:], a[m][1:] + 1e-300, color=COLORS[0], linewidth=0.9)
    shown = [p for p in spec.peaks if max_hz is None or p.frequency_hz <= max_hz]
    for i, p in enumerate(shown):
        ax.plot([p.frequency_hz], [p.amplitude], **MARKERS["peak"])
        if p.label and (i < 8 or "Omega0" in p.label):
            lab = p.label.replace("Omega", "Ω").replace("omega", "ω").replace("*", "")
            ax.annotate(lab, (p.frequency_hz, p.amplitude), textcoords="offset points", xytext=(2, 3 + 7 * (i % 2)),
                        fontsize=6.5)
    for w in spec.natural_hz:
        if max_hz is None or w <= max_hz:
            ax.axvline(w, color=COLORS[2], linewidth=0.7, linestyle=":")
    for w in spec.effective_hz:
        if max_hz is None or w <= max_hz:
            ax.axvline(w, color=COLORS[3], linewidth=0.7, linestyle="--")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("amplitude [m]")
    ax.text(0.99, 0.97, "dotted: ω_r   dashed: ω_r,eff (Eq. 36 linear part)", transform=ax.transAxes,
            ha="right", va="top", fontsize=6.5)
    if np.any(a[m][1:] > 0):
        top = a[m][1:].max()
        # headroom above the highest peak (about 0.8 decade): its label and the line key stay inside
        ax.set_ylim(max(top * 1e-5, 1e-300), top * 6.0)
    else:
        ax.set_ylim(1e-12, None)
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_design_time_response(resp: Any, path: Any = None, *, settle: float = 0.0, max_hz: float = 100.0) -> Any:
    """Transverse displacement of the response node against time (top) above the spectrum
    of the response from ``settle`` seconds on (bottom)."""
    fig, (a1, a2) = new_figure(2, 1, width=6.0, height=5.2)
    a1.plot(resp.t, resp.response * 1e3, color=COLORS[0], linewidth=0.7)
    a1.set_xlabel("t [s]")
    a1.set_ylabel("transverse displacement [mm]")
    a1.set_title(f"{resp.design.name}, {'with' if resp.include_motor else 'without'} the motor: {resp.node} "
                 f"({resp.model}, {resp.matrices})")
    plot_design_spectrum(resp.spectrum(settle=settle, max_hz=max_hz), ax=a2, max_hz=max_hz)
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_paper_frequency_response(res: Any, path: Any = None) -> Any:
    """Harmonic-balance continuation (stable solid, unstable dashed) and the multiple-scales
    relation against the crank speed, with the multiple-scales peak marked."""
    fig, ax = new_figure()
    x = res.excitation / (2 * math.pi)
    st = np.asarray(res.numeric.stable, bool)
    ax.plot(x, np.where(st, res.numeric_amplitude, np.nan), color=COLORS[0],
            label="harmonic balance (continuation)", **STABLE)
    if np.any(~st):
        ax.plot(x, np.where(~st, res.numeric_amplitude, np.nan), color=COLORS[0], **UNSTABLE)
    ax.plot(x, res.mms_amplitude, color=COLORS[1], label="multiple scales", linestyle=":", linewidth=1.6)
    a = res.agreement
    ax.plot([a["mms_peak_hz"]], [a["mms_peak_amplitude"]], **MARKERS["peak"])
    ax.set_xlabel("crank speed Omega1 [Hz]")
    ax.set_ylabel(f"amplitude of eta{res.mode} at {res.harmonic}*Omega1")
    ax.set_title(f"{res.analysis.case.name}")
    ax.legend(loc="best")
    if path is not None:
        save_figure(fig, path)
    return fig
