"""Section 'Effective braided-composite properties' (Section 2.2, Eq. 9-14): the links'
effective moduli, the averaged stiffness matrix and the material figures."""
from __future__ import annotations

from typing import Any

import numpy as np

from ..blocks import _figure, _longtable, _stage_box
from ..format import _fmt, latex_escape

__all__: list[str] = []


def _sec_material(result: Any) -> str:
    out = [r"\section{Effective braided-composite properties}\label{sec:material}"]
    box = _stage_box(result, "material")
    if box:
        return out[0] + "\n" + box
    out.append("Fibre and matrix give the unidirectional lamina (micromechanics); its stiffness "
               r"$\mathbf C$ (the inverse of the compliance, paper note~1, cf.\ Eq.~10) is rotated to each of the four "
               r"yarn directions ($\pm\alpha$, $\pm\beta$) and averaged (cf.\ Eq.~11--14). The beam uses "
               r"$E_x = 1/\bar S_{11}$, $EA$, $EI$ with $I=bh^3/12$ and $\rho A$.")
    rows = []
    for r in result.material.rows:
        rows.append((latex_escape(r["link"]), _fmt(r["E_x_gpa"]), _fmt(r["G_xz_gpa"]), _fmt(r["density_kg_m3"], 5),
                     _fmt(r["EA_n"]), _fmt(r["EI_nm2"]), _fmt(r["rhoA_kg_m"])))
    out.append(_longtable("lrrrrrr", ["link", r"$E_x$ [GPa]", r"$G_{xz}$ [GPa]", r"$\rho$ [kg/m$^3$]", r"$EA$ [N]",
                                       r"$EI$ [N\,m$^2$]", r"$\rho A$ [kg/m]"], rows,
                          caption="Effective properties of the links.", label="tab:material"))
    eff = next(iter(result.material.materials.values()))
    C = np.asarray(eff.stiffness) / 1e9
    body = r" \\ ".join(" & ".join(f"{x:.3f}" if abs(x) > 1e-9 * np.abs(C).max() else "0" for x in row) for row in C)
    out.append(r"The averaged stiffness of the first link [GPa] (Voigt order $x,y,z,yz,xz,xy$):")
    out.append(r"\[ \bar{\mathbf C} = \left[\begin{array}{rrrrrr}" + body + r"\end{array}\right] \]")
    for name in result.figures:
        if name.startswith("material_"):
            link = name.split("_", 1)[1]
            out.append(_figure(result, name, f"Effective moduli of the {latex_escape(link)} material against the "
                                             r"braid angle $\alpha$ (this design marked).", width=r"0.75\linewidth"))
    return "\n".join(out) + "\n"
