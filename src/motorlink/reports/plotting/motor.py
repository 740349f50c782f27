"""Figures of the motor estimates (:class:`motorlink.design.motor_estimates.MMFDetails`)."""
from __future__ import annotations

import cmath
import math
from typing import TYPE_CHECKING, Any

from .style import COLORS, new_figure, save_figure

if TYPE_CHECKING:
    from pathlib import Path

    from ...design.motor_estimates import MMFDetails

__all__ = ["plot_mmf_triangle"]


def plot_mmf_triangle(details: MMFDetails, path: str | Path | None = None, *, ax: Any = None) -> tuple[Any, Any]:
    """The MMF phasor triangle F1 + F2 = F_m (with ``path``: save it, see :func:`.style.save_figure`).

    Returns ``(fig, ax)``.
    """
    if ax is None:
        fig, ax = new_figure(width=4.5, height=4.0)
    else:
        fig = ax.figure
    f1 = complex(details.stator_mmf, 0.0)
    f2 = details.rotor_mmf * cmath.exp(1j * details.current_phase)
    fm = f1 + f2
    for start, vec, color, label in (
        (0j, f1, COLORS[0], f"F1 = {details.stator_mmf:.0f} A"),
        (f1, f2, COLORS[1], f"F2 = {details.rotor_mmf:.0f} A"),
        (0j, fm, COLORS[2], f"F_m = {details.magnetising_mmf:.0f} A"),
    ):
        end = start + vec
        ax.annotate("", xy=(end.real, end.imag), xytext=(start.real, start.imag),
                    arrowprops={"arrowstyle": "->", "color": color, "lw": 1.6})
        ax.plot([start.real, end.real], [start.imag, end.imag], color=color, label=label)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("MMF, real part [A-turns]")
    ax.set_ylabel("MMF, imaginary part [A-turns]")
    ax.set_title(f"phi = {math.degrees(details.current_phase):.2f} deg, pf = {details.power_factor:.3f}")
    ax.legend(loc="best")
    if path is not None:
        save_figure(fig, path)
    return fig, ax
