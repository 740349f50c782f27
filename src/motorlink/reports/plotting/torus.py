"""Figures of the design torus (:class:`motorlink.analysis.design_torus.DesignTorusBranch`)."""
from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .style import COLORS

if TYPE_CHECKING:
    from pathlib import Path

    from ...analysis.design_torus import DesignTorusBranch

__all__ = ["plot_design_torus"]

_PARAMETER_NAMES = {"Omega1": "crank speed Ω1", "Omega0": "magnetic frequency Ω0"}


def plot_design_torus(branch: DesignTorusBranch, path: str | Path | None = None, *, ax: Any = None,
                      lines: Sequence[str] | None = None) -> Any:
    """Midpoint line amplitudes [µm] along the continuation parameter (stable solid, unstable
    dashed, special points as dotted verticals). ``lines``: the labels to draw; default the four
    largest Ω0 lines, leaving out round-off lines (below 1e-6 of the largest).

    With ``path``: written at 130 dpi and closed. Returns the figure.
    """
    import matplotlib.pyplot as plt  # this figure keeps matplotlib's own style (not .style's rcParams)

    if lines:
        sel = list(lines)
    else:  # the four largest Omega0 lines, not the round-off ones
        top = branch.omega0_lines(count=4)
        sel = [lb for lb, _, a in top if a > 1e-6 * max(top[0][2], 1e-300)] if top else []
    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 4.2))
    else:
        fig = ax.figure
    st = branch.branch.stable
    for c_, lb in zip(itertools.cycle(COLORS), sel):
        y = branch.line(lb) * 1e6
        for mask, ls in ((st, "-"), (~st, "--")):
            yy = np.where(mask, y, np.nan)
            ax.plot(branch.values, yy, color=c_, linestyle=ls,
                    label=lb.replace("Omega", "Ω") if ls == "-" else None)
    for s in branch.branch.special_points:
        ax.axvline(branch.values[s.index], color="0.6", linewidth=0.8, linestyle=":")
    ax.set_yscale("log")
    ax.set_xlabel(f"{_PARAMETER_NAMES.get(branch.parameter, branch.parameter)} [{branch.unit}]")
    ax.set_ylabel("line amplitude at the coupler midpoint [µm]")
    ax.set_title(f"{branch.design_name}: quasi-periodic torus (unstable dashed)", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=130)
        plt.close(fig)
    return fig
