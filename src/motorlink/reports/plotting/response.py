"""Figures of periodic steady states: frequency-response curves, backbones, periodic orbits.

Stable branches solid (``style.STABLE``), unstable dashed (``style.UNSTABLE``), special points
marked with ``style.MARKERS``.  Called by the ``.plot()`` methods of
:mod:`motorlink.numeric.results`.
"""
from __future__ import annotations

import numpy as np

from motorlink.reports.plotting.style import COLORS, MARKERS, STABLE, UNSTABLE, new_figure, save_figure

__all__ = ["plot_frequency_response", "plot_orbit", "stability_segments"]


def stability_segments(stable: np.ndarray) -> list[tuple[int, int, bool]]:
    """Runs ``(start, stop_inclusive, stable)`` of equal stability (adjacent runs share a point)."""
    out = []
    s = 0
    for i in range(1, len(stable) + 1):
        if i == len(stable) or stable[i] != stable[s]:
            out.append((s, min(i, len(stable) - 1), bool(stable[s])))
            s = i
    return out


def plot_frequency_response(frc, path=None, *, coordinate: int = 0, amplitude: str = "first_harmonic", ax=None,
                            color: str | None = None, label: str | None = None):
    """Amplitude of ``coordinate`` against the parameter of a FrequencyResponse (or Backbone)."""
    if ax is None:
        fig, ax = new_figure()
    else:
        fig = ax.figure
    y = getattr(frc, amplitude)[:, coordinate]
    x = frc.parameter
    c = color or COLORS[0]
    for k, (a, b, st) in enumerate(stability_segments(frc.stable)):
        ax.plot(x[a:b + 1], y[a:b + 1], color=c, **(STABLE if st else UNSTABLE),
                label=(label or frc.method) if k == 0 else None)
    done = set()
    for sp in frc.special_points:
        if sp.kind not in MARKERS:
            continue
        yy = sp.first_harmonic[coordinate] if amplitude == "first_harmonic" else y[sp.index]
        ax.plot([sp.parameter], [yy], **MARKERS[sp.kind], label=sp.kind.replace("_", " ") if sp.kind not in done else None)
        done.add(sp.kind)
    name = frc.state_names[coordinate] if frc.state_names else f"x{coordinate}"
    ax.set_xlabel(frc.parameter_name)
    ax.set_ylabel(f"{name} {'first-harmonic amplitude' if amplitude == 'first_harmonic' else 'peak-to-peak'}")
    ax.legend()
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_orbit(orbit, path=None, *, states=None):
    """Time history of the chosen states over one period and the phase portrait of the first two."""
    fig, (a1, a2) = new_figure(1, 2, width=7.0, height=3.0)
    names = orbit.problem.state_names if orbit.problem is not None else tuple(f"x{i}" for i in range(orbit.x.shape[1]))
    idx = list(states) if states is not None else list(range(min(3, orbit.x.shape[1])))
    for k, j in enumerate(idx):
        a1.plot(orbit.t, orbit.x[:, j], color=COLORS[k % len(COLORS)], label=names[j])
    a1.set_xlabel("t")
    a1.legend()
    if orbit.x.shape[1] >= 2:
        a2.plot(orbit.x[:, 0], orbit.x[:, 1], color=COLORS[0], **(STABLE if orbit.stable else UNSTABLE))
        a2.set_xlabel(names[0])
        a2.set_ylabel(names[1])
    a2.set_title(orbit.stability, fontsize=8)
    if path is not None:
        save_figure(fig, path)
    return fig
