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
from typing import TYPE_CHECKING, Any

import numpy as np

from motorlink.reports.plotting.style import COLORS, MARKERS, new_figure, save_figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ...perturbation.interference import InterferenceDiagram
    from ...perturbation.resonance import ResonanceReport


__all__ = ["plot_interference", "plot_resonance_report"]

_LINE_COLORS = {"super-harmonic": COLORS[0], "primary": COLORS[1], "combination": COLORS[2]}


def plot_interference(
    diagram: InterferenceDiagram,
    path: str | Path | None = None,
    *,
    ax: Axes | None = None,
    fmax_hz: float | None = None,
    label_lines: bool | str = True,
) -> Any:
    """Draw an :class:`~motorlink.perturbation.interference.InterferenceDiagram`.

    Parameters
    ----------
    diagram : InterferenceDiagram
    path : str or Path, optional
        Write PDF and PNG there (:func:`save_figure`); the figure is closed.
    ax : matplotlib Axes, optional
        Draw into it; otherwise a new figure is made.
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
        fig, ax = new_figure(width=7.0, height=4.4)
    else:
        fig = ax.figure
    x = diagram.crank_rpm
    tol = diagram.tolerance
    top = float(diagram.bands_hz[:, 1].max()) * (1 + tol)
    fmax = fmax_hz if fmax_hz is not None else 1.25 * top
    for q, (a, b) in enumerate(diagram.speeds_to_avoid()):  # the avoided speeds, where they are
        ax.axvspan(a, b, color="#D55E00", alpha=0.10, lw=0, zorder=0,
                   label="speeds to avoid (a forced line in a band)" if q == 0 else None)
    for m, (lo, hi) in enumerate(diagram.bands_hz, start=1):
        c = COLORS[(m + 3) % len(COLORS)]
        ax.axhspan(lo * (1 - tol), hi * (1 + tol), color=c, alpha=0.12, lw=0)
        ax.axhspan(lo, max(hi, lo * (1 + 1e-3)), color=c, alpha=0.35, lw=0,
                   label=f"$\\omega_{{{m}}}(\\varphi_1)$: {lo:.4g}–{hi:.4g} Hz")
        ax.text(x[0] + 0.01 * (x[-1] - x[0]), 0.5 * (lo + hi), f"$\\omega_{{{m}}}$", va="center", ha="left",
                fontsize=8, color="k", bbox=dict(fc="white", ec="none", alpha=0.7, pad=0.5))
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
            # the label where the line leaves the plot: the top edge, else the right edge
            out = np.nonzero(f > fmax)[0]
            name = _line_tex(ln.name)
            if out.size and out[0] > 0:
                q = out[0]
                xe = x[q - 1] + (fmax - f[q - 1]) / (f[q] - f[q - 1]) * (x[q] - x[q - 1])
                ax.text(xe, fmax, name, fontsize=6.5, color=c, ha="center", va="bottom", clip_on=False)
            else:
                ax.text(x[-1], f[-1], " " + name, fontsize=6.5, color=c, ha="left", va="center", clip_on=False)
    crit = [c for c in diagram.critical_speeds() if c.frequency_hz <= fmax]
    if crit:
        mk = dict(MARKERS["fold"])
        mk["label"] = "critical speed (line meets a band's mid frequency)"
        mk["markersize"] = 3.5
        ax.plot([c.rpm for c in crit], [c.frequency_hz for c in crit], **mk)
    if diagram.operating_rpm is not None:
        ax.axvline(diagram.operating_rpm, color="k", linestyle=":", linewidth=1.2,
                   label=f"operating speed {diagram.operating_rpm:g} rpm")
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(0, fmax)
    ax.set_xlabel("crank speed $\\Omega_1$ (rpm)")
    ax.set_ylabel("frequency (Hz)")
    title = f"Interference diagram (Eq. 37), $k \\leq {diagram.kmax}$, tolerance ±{100 * tol:g} %"
    if diagram.unforced:
        title += f"\nforced lines only ({len(diagram.unforced)} lines force no mode in Eq. 36 and are left out)"
    ax.set_title(title, pad=14)
    ax.legend(loc="upper left", bbox_to_anchor=(1.06, 1.0), fontsize=6.5, framealpha=0.9)
    if path is not None:
        return save_figure(fig, path)
    return ax


def _line_tex(name: str) -> str:
    """``"Omega0 - 3*Omega1"`` as mathtext ``$\\Omega_0-3\\Omega_1$``."""
    from motorlink.perturbation.resonance import relation_latex

    return f"${relation_latex(name)}$"


def plot_resonance_report(report: ResonanceReport, path: str | Path | None = None, *, ax: Axes | None = None,
                          top: int = 15) -> Any:
    """The ``top`` highest-risk conditions of a ResonanceReport as horizontal bars.

    With forcing (:meth:`ResonanceReport.ranked`): the risk relative to the highest, one
    colour per resonance type (legend), the dwell in the band and the smallest detuning
    written beside each bar; the conditions not shown are counted in the title. Without
    forcing: the fraction of the cycle in the tolerance band.

    Returns the Axes, or the written paths when ``path`` is given.
    """
    from motorlink.perturbation.resonance import RESONANCE_TYPES, relation_latex

    idx = [i for i in report.ranked() if report.conditions[i].excited][:top] if report.has_forcing else \
        report.ranked()[:top]
    conds = [report.conditions[i] for i in idx]
    if ax is None:
        fig, ax = new_figure(width=6.5, height=1.2 + 0.24 * max(len(conds), 3))
    else:
        fig = ax.figure
    colors = {t: COLORS[i % len(COLORS)] for i, t in enumerate(RESONANCE_TYPES)}
    y = np.arange(len(conds))
    if report.has_forcing:
        rmax = max((c.risk for c in report.conditions if np.isfinite(c.risk)), default=0.0) or 1.0
        vals = [100 * c.risk / rmax for c in conds]
        ax.set_xlabel("risk relative to the highest (%)   (risk = linear resonant amplitude × dwell in the band)")
    else:
        vals = [100 * c.dwell_fraction for c in conds]
        ax.set_xlabel("fraction of the crank cycle inside the tolerance band (%)")
    ax.barh(y, vals, color=[colors[c.type] for c in conds], height=0.7)
    ax.set_yticks(y, [f"${relation_latex(c.expression)}$" for c in conds], fontsize=7)
    ax.invert_yaxis()
    ax.set_xlim(0, 105)
    for yy, v, c in zip(y, vals, conds):
        note = f"dwell {100 * c.dwell_fraction:.0f} %, δmin {100 * c.smallest_detuning:.1f} %"
        if v > 55:  # inside a long bar
            ax.text(v - 1.0, yy, note, va="center", ha="right", fontsize=6, color="white")
        else:
            ax.text(v + 1.0, yy, note, va="center", ha="left", fontsize=6, color="0.25")
    used = list(dict.fromkeys(c.type for c in conds))
    from matplotlib.patches import Patch

    ax.legend(handles=[Patch(color=colors[t], label=t) for t in used], loc="lower right", fontsize=7,
              framealpha=0.9)
    n_rest = len(report.conditions) - len(conds)
    n_zero = sum(1 for c in report.conditions if not c.excited) if report.has_forcing else 0
    ax.set_title(f"Resonance conditions ranked by risk: top {len(conds)} of {len(report.conditions)}"
                 + (f" ({n_zero} not excited by Eq. 36)" if n_zero else (f" ({n_rest} more)" if n_rest else "")))
    ax.grid(axis="y", visible=False)
    if path is not None:
        return save_figure(fig, path)
    return ax
