"""Figures of the resonance check and the interference (Campbell-type) diagram.

* :func:`plot_interference`: natural-frequency bands ``omega_r(phi1)`` over the
  crank cycle as shaded horizontal strips (the tolerance widening lighter),
  the excitation lines ``k*Omega1``, ``Omega0``, ``|Omega0 ± k*Omega1|`` of
  Eq. (37) against the crank speed (rpm), the critical speeds marked, the
  operating speed as a vertical line.
* :func:`plot_resonance_report`: relative detuning of every condition of a
  :class:`~motorlink.perturbation.resonance.ResonanceReport`, with the
  tolerance band.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from motorlink.reports.plotting.style import COLORS, MARKERS, new_figure, save_figure

__all__ = ["plot_interference", "plot_resonance_report"]

_LINE_COLORS = {"super-harmonic": COLORS[0], "primary": COLORS[1], "combination": COLORS[2]}


def plot_interference(
    diagram,
    ax=None,
    path: str | Path | None = None,
    *,
    fmax_hz: float | None = None,
    label_lines: bool | str = True,
) -> Any:
    """Draw an :class:`~motorlink.perturbation.interference.InterferenceDiagram`.

    Parameters
    ----------
    diagram : InterferenceDiagram
    ax : matplotlib Axes, optional
        Draw into it; otherwise a new figure is made.
    path : str or Path, optional
        Write PDF and PNG there (:func:`save_figure`); the figure is closed.
    fmax_hz : float, optional
        Upper frequency limit (default: 1.25 x the top of the highest band).
    label_lines : bool or "all"
        Write the names of the k*Omega1 and Omega0 lines at their right end
        (``"all"``: the combination lines too).

    Returns
    -------
    Axes, or the list of written paths when ``path`` is given.
    """
    if ax is None:
        fig, ax = new_figure(width=6.5, height=4.2)
    else:
        fig = ax.figure
    x = diagram.crank_rpm
    tol = diagram.tolerance
    top = float(diagram.bands_hz[:, 1].max()) * (1 + tol)
    fmax = fmax_hz if fmax_hz is not None else 1.25 * top
    for m, (lo, hi) in enumerate(diagram.bands_hz, start=1):
        c = COLORS[(m + 3) % len(COLORS)]
        ax.axhspan(lo * (1 - tol), hi * (1 + tol), color=c, alpha=0.12, lw=0)
        ax.axhspan(lo, max(hi, lo * (1 + 1e-3)), color=c, alpha=0.35, lw=0,
                   label=f"ω{m}(φ1): {lo:.4g}–{hi:.4g} Hz")
        ax.text(x[0], 0.5 * (lo + hi), f" ω{m}", va="center", ha="left", fontsize=7, color="k")
    freqs = diagram.line_frequencies()
    seen_types: set[str] = set()
    for ln in diagram.lines:
        f = freqs[ln.name]
        if np.all(f > fmax):
            continue
        c = _LINE_COLORS.get(ln.type, COLORS[7])
        style = {"super-harmonic": "-", "primary": "-", "combination": "--"}[ln.type]
        lab = ln.type if ln.type not in seen_types else None
        seen_types.add(ln.type)
        ax.plot(x, f, color=c, linestyle=style, linewidth=0.9, label=lab)
        if label_lines and (ln.type != "combination" or label_lines == "all"):
            inside = np.nonzero(f <= 0.97 * fmax)[0]
            q = inside[-1]
            ax.text(x[q], f[q], ln.name.replace("Omega", "Ω") + " ", fontsize=5.5, color=c,
                    va="bottom", ha="right", clip_on=True)
    crit = [c for c in diagram.critical_speeds() if c.frequency_hz <= fmax]
    if crit:
        mk = dict(MARKERS["fold"])
        mk["label"] = "critical speed"
        ax.plot([c.rpm for c in crit], [c.frequency_hz for c in crit], **mk)
    for q, (a, b) in enumerate(diagram.speeds_to_avoid()):
        ax.axvspan(a, b, ymin=0, ymax=0.012, color="k", alpha=0.7, lw=0,
                   label="speeds to avoid" if q == 0 else None)
    if diagram.operating_rpm is not None:
        ax.axvline(diagram.operating_rpm, color="k", linestyle=":", linewidth=1.2,
                   label=f"operating speed {diagram.operating_rpm:g} rpm")
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(0, fmax)
    ax.set_xlabel("crank speed Ω1 (rpm)")
    ax.set_ylabel("frequency (Hz)")
    ax.set_title(f"Interference diagram (Eq. 37), k ≤ {diagram.kmax}, tolerance ±{100 * tol:g} %")
    ax.legend(loc="best", fontsize=6.5, framealpha=0.85)
    if path is not None:
        return save_figure(fig, path)
    return ax


def plot_resonance_report(report, ax=None, path: str | Path | None = None) -> Any:
    """Relative detuning (%) of each condition of a ResonanceReport, by type.

    Returns the Axes, or the written paths when ``path`` is given.
    """
    from motorlink.perturbation.resonance import RESONANCE_TYPES

    conds = report.conditions
    if ax is None:
        fig, ax = new_figure(width=6.5, height=max(2.0, 0.22 * len(conds) + 1.0))
    else:
        fig = ax.figure
    colors = {t: COLORS[i % len(COLORS)] for i, t in enumerate(RESONANCE_TYPES)}
    in_multiple = {i for g in report.multiple for i in g}
    y = np.arange(len(conds))
    vals = [100 * c.relative_detuning for c in conds]
    ax.barh(y, vals, color=[colors[c.type] for c in conds],
            edgecolor=["k" if i in in_multiple else "none" for i in range(len(conds))])
    ax.set_yticks(y, [f"{c.expression} ({c.type})" for c in conds], fontsize=6)
    ax.invert_yaxis()
    t = 100 * report.tolerance
    ax.axvspan(-t, t, color="0.9", zorder=0)
    ax.axvline(0, color="k", linewidth=0.8)
    ax.set_xlim(-1.1 * t, 1.1 * t)
    ax.set_xlabel("relative detuning σ/ω_j (%)")
    ax.set_title(f"Resonance conditions within ±{t:g} % (black edge: part of a multiple resonance)")
    if path is not None:
        return save_figure(fig, path)
    return ax
