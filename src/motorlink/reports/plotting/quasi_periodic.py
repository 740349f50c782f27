"""Figures of quasi-periodic steady states: torus branches and single tori (time trace + line spectrum).

Stable tori solid (``style.STABLE``), unstable dashed (``style.UNSTABLE``), special points
marked with ``style.MARKERS`` (a stability change uses the Neimark-Sacker marker).  Called by
``QuasiPeriodicBranch.plot()`` and ``QuasiPeriodicResponse.plot()`` of :mod:`motorlink.numeric`.
"""
from __future__ import annotations

import numpy as np

from motorlink.reports.plotting.response import stability_segments
from motorlink.reports.plotting.style import COLORS, MARKERS, STABLE, UNSTABLE, new_figure, save_figure

__all__ = ["plot_quasi_periodic_branch", "plot_torus"]

_KIND_MARKER = {"fold": "fold", "stability_change": "neimark_sacker"}


def _branch_values(branch, amplitude: str, coordinate: int) -> tuple[np.ndarray, str]:
    if amplitude == "peak_to_peak":
        return branch.peak_to_peak[:, coordinate], "peak-to-peak"
    if amplitude == "rms":
        return branch.rms[:, coordinate], "RMS"
    return branch.line_amplitude(amplitude, coordinate), f"amplitude of the line {amplitude}"


def plot_quasi_periodic_branch(branch, path=None, *, coordinate: int = 0, amplitude: str = "peak_to_peak", ax=None,
                               color: str | None = None, label: str | None = None):
    """Amplitude of ``coordinate`` against the parameter of a QuasiPeriodicBranch."""
    if ax is None:
        fig, ax = new_figure()
    else:
        fig = ax.figure
    y, what = _branch_values(branch, amplitude, coordinate)
    x = branch.parameter
    c = color or COLORS[0]
    for k, (a, b, st) in enumerate(stability_segments(branch.stable)):
        ax.plot(x[a:b + 1], y[a:b + 1], color=c, **(STABLE if st else UNSTABLE),
                label=(label or "torus (2-D HB)") if k == 0 else None)
    done = set()
    for sp in branch.special_points:
        m = MARKERS.get(_KIND_MARKER.get(sp.kind, sp.kind))
        if m is None:
            continue
        ax.plot([sp.parameter], [y[sp.index]], **m, label=sp.kind.replace("_", " ") if sp.kind not in done else None)
        done.add(sp.kind)
    name = branch.state_names[coordinate] if branch.state_names else f"x{coordinate}"
    ax.set_xlabel(branch.parameter_name)
    ax.set_ylabel(f"{name} {what}")
    ax.legend()
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_torus(torus, path=None, *, t_span=None, state: int = 0, lines: int = 12):
    """Time history of one state (top) and its ``lines`` largest spectral lines, labelled (bottom)."""
    fig, (a1, a2) = new_figure(2, 1, width=6.0, height=5.0)
    T0 = 2 * np.pi / min(torus.frequencies)
    t = np.linspace(*(t_span or (0.0, 20 * T0)), 4000)
    a1.plot(t, torus.evaluate(t)[:, state], color=COLORS[0], linewidth=0.8)
    a1.set_xlabel("t")
    names = torus.problem.state_names if torus.problem is not None else None
    nm = names[state] if names else f"x{state}"
    a1.set_ylabel(nm)
    top = [ln for ln in torus.lines(state) if ln[2] > 0][:lines]
    for lab, f, amp in top:
        a2.semilogy([f, f], [1e-300 + amp * 1e-3, amp], color=COLORS[0], linewidth=1.2)
        a2.plot([f], [amp], **MARKERS["peak"])
        a2.annotate(lab, (f, amp), textcoords="offset points", xytext=(3, 4), fontsize=7)
    a2.set_xlabel("angular frequency [rad/s]")
    a2.set_ylabel(f"line amplitude of {nm}")
    if path is not None:
        save_figure(fig, path)
    return fig
