"""Figures of the braided material (:class:`motorlink.materials.braided.EffectiveMaterial`)."""
from __future__ import annotations

import math
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np

from ...materials.braided import effective_material
from .style import COLORS, MARKERS, STABLE, new_figure, save_figure

if TYPE_CHECKING:
    from pathlib import Path

    from ...materials.braided import EffectiveMaterial

__all__ = ["plot_braid_angle_sweep"]


def plot_braid_angle_sweep(material: EffectiveMaterial, path: str | Path | None = None, *, ax: Any = None,
                           n: int = 91) -> tuple[Any, Any]:
    """E_x and G_xz against the braid angle α (β, V_f and the rule fixed; Eqs. 11-14), the
    material's own α marked. With ``path``: save it (see :func:`.style.save_figure`).

    Returns ``(fig, ax)``.
    """
    if ax is None:
        fig, ax = new_figure()
    else:
        fig = ax.figure
    c = material.composite
    alphas = np.linspace(0.0, math.pi / 2, n)
    ex, gxz = [], []
    for a in alphas:
        em = effective_material(replace(c, braid_angle=float(a)))
        ex.append(em.axial_modulus / 1e9)
        gxz.append(em.shear_modulus / 1e9)
    deg = np.degrees(alphas)
    ax.plot(deg, ex, color=COLORS[0], label=r"$E_x$", **STABLE)
    ax.plot(deg, gxz, color=COLORS[1], label=r"$G_{xz}$", **STABLE)
    a0 = math.degrees(c.braid_angle)
    ax.plot([a0, a0], [material.axial_modulus / 1e9, material.shear_modulus / 1e9], **MARKERS["peak"])
    ax.set_xlabel(r"braid angle $\alpha$ [deg]")
    ax.set_ylabel("modulus [GPa]")
    ax.set_title(rf"$\beta$ = {math.degrees(c.braid_angle_beta):.3g} deg, {c.micromechanics}")
    ax.legend()
    if path is not None:
        save_figure(fig, path)
    return fig, ax
