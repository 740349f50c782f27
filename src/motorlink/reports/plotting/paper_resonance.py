"""Figures of a design's multiple-scales analysis of the paper's resonance cases (Section 4,
Eq. 36): one panel per excited case with its frequency-response curve (stable solid, unstable
dashed) and the peak marked.

Called by :meth:`motorlink.analysis.design_modal.PaperResonanceAnalysis.plot`.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from motorlink.reports.plotting.style import COLORS, MARKERS, STABLE, UNSTABLE, new_figure, save_figure

__all__ = ["plot_paper_resonance_analysis"]


def plot_paper_resonance_analysis(an: Any, path: Any = None) -> Any:
    """Modal amplitude against the excitation frequency of each case that has a curve."""
    curves = [c for c in an.cases if c.curve is not None and len(c.curve["a"])]
    n = max(1, len(curves))
    fig, axes = new_figure(n, 1, width=6.0, height=2.6 * n, squeeze=False)
    for ax, c, col in zip(axes[:, 0], curves, COLORS):
        cv = c.curve
        x = cv["excitation"] / (2 * math.pi)
        o = np.argsort(x)
        x, a, st = x[o], cv["a"][o], cv["stable"][o]
        ax.plot(x, np.where(st, a, np.nan), color=col, label="multiple scales (stable)", **STABLE)
        if np.any(~st):
            ax.plot(x, np.where(~st, a, np.nan), color=col, label="unstable", **UNSTABLE)
        if c.peak is not None:
            ax.plot([c.peak["excitation"] / (2 * math.pi)], [c.peak["a"]], **MARKERS["peak"])
        ax.set_xlabel(f"{c.case.variable} [Hz]")
        ax.set_ylabel(f"amplitude of {c.relation.amplitude}" if c.relation is not None else "amplitude")
        sig = ", ".join(f"{x_ / (2 * math.pi):+.2f} Hz" for x_ in c.nominal_detuning)
        ax.set_title(f"{an.design.name}: {c.case.name} (nominal sigma {sig})")
        ax.legend(loc="best")
    if not curves:
        axes[0, 0].text(0.5, 0.5, "no excited resonance case", ha="center", va="center",
                        transform=axes[0, 0].transAxes)
    if path is not None:
        save_figure(fig, path)
    return fig
