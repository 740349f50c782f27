"""Figures of time responses: time history and windowed amplitude spectrum with labelled peaks.

Called by :meth:`motorlink.numeric.simulate.TimeResponse.plot` and
:meth:`motorlink.numeric.spectrum.Spectrum.plot`.
"""
from __future__ import annotations

from motorlink.reports.plotting.style import COLORS, MARKERS, new_figure, save_figure

__all__ = ["plot_time_response", "plot_spectrum"]


def plot_spectrum(spec, path=None, *, ax=None):
    """Amplitude spectrum (log scale) with its peaks and their labels."""
    if ax is None:
        fig, ax = new_figure()
    else:
        fig = ax.figure
    ax.semilogy(spec.frequency[1:], spec.amplitude[1:] + 1e-300, color=COLORS[0], linewidth=1.0)
    for p in spec.peaks:
        ax.plot([p.frequency], [p.amplitude], **MARKERS["peak"])
        if p.label:
            ax.annotate(p.label, (p.frequency, p.amplitude), textcoords="offset points", xytext=(3, 4), fontsize=7)
    ax.set_xlabel("angular frequency [rad/s]")
    ax.set_ylabel(f"amplitude of {spec.name}")
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_time_response(resp, path=None, *, state: int = 0, factors=None):
    """Time history (top) and the spectrum of its second half (bottom)."""
    fig, (a1, a2) = new_figure(2, 1, width=6.0, height=5.0)
    a1.plot(resp.t, resp.x[:, state], color=COLORS[0], linewidth=0.8)
    a1.set_xlabel("t")
    a1.set_ylabel(resp.state_names[state])
    plot_spectrum(resp.spectrum(state, factors=factors), ax=a2)
    if path is not None:
        save_figure(fig, path)
    return fig
