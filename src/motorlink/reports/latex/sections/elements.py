"""Section 'Element models derived by SymPy': the energies T1, N11, N12 (Eq. 1-4), T2, N2
(Eq. 8-14), the element matrices of Eq. (7) and (16) entry by entry, and their numbers."""
from __future__ import annotations

from typing import Any

from ..blocks import _entries_table, _longtable, _stage_box
from ..format import _file, _fmt, latex_escape, math_display

__all__: list[str] = []


def _sec_elements(result: Any) -> str:
    out = [r"\section{Element models derived by SymPy}\label{sec:elements}"]
    box = _stage_box(result, "elements")
    if box:
        return out[0] + "\n" + box
    em = result.elements.models
    S = em.sympy
    out.append(f"The energies are written with the paper's shape functions and integrated exactly by SymPy "
               f"(eccentricity series order {em.order}, MMF space harmonic $P={em.mmf_pole_pairs}$); Lagrange's "
               r"equations (Eq.~6, 15) give the element matrices, exported to CasADi Functions "
               f"(models {latex_escape(em.source)}).")
    out.append(r"\subsection{Motor element (Section 2.1)}")
    out.append(r"Kinetic energy of the shaft and rotor:")
    out.append(math_display("T_{1}", S["T1"], tag="1"))
    out.append(r"Elastic energy of the shaft (bending in $Y$, $Z$ and torsion):")
    out.append(math_display("N_{11}", S["N11"], tag="2"))
    out.append(r"Air-gap magnetic energy, the permeance expanded in the eccentricity $\varepsilon_1=e/\sigma$ "
               r"to the series order (cf.\ Eq.~3--4, paper note~5):")
    out.append(math_display("N_{12}", S["N12_series"], tag="3"))
    if "N12" in S:
        out.append(r"Integrated over the air gap:")
        out.append(math_display("N_{12}", S["N12"], tag="4"))
    out.append(r"The motor element, $\mathbf u_1=(u_1,u_2,u_3,u_4)^{\mathrm T}$ "
               r"(rotor centre in $Y$, $Z$; torsion at the right bearing and at the output):")
    out.append(r"\begin{equation}\overline{\mathbf m}_1\ddot{\mathbf u}_1+\left(\overline{\mathbf k}_1+"
               r"\overline{\mathbf k}_{01}\right)\mathbf u_1=\overline{\mathbf f}_1+\overline{\mathbf q}_1-"
               r"\overline{\mathbf m}_1\ddot{\mathbf u}_{1r}\tag{7}\end{equation}")
    for key, tex, cap in (("m1", r"\overline{\mathbf m}_1", "Mass matrix of the motor element (Eq. 7, Appendix)."),
                          ("k1", r"\overline{\mathbf k}_1", "Shaft stiffness of the motor element (Eq. 7, Appendix)."),
                          ("K11", r"\mathbf K_{11}", r"Constant part of the magnetic stiffness (Eq.~33)."),
                          ("K12", r"\mathbf K_{12}", r"$\cos(\Omega_0 t)$ part of the magnetic stiffness (Eq.~33)."),
                          ("K13", r"\mathbf K_{13}", r"$\sin(\Omega_0 t)$ part of the magnetic stiffness (Eq.~33).")):
        if key in S:
            out.append(_entries_table(S[key], tex, caption=cap))
    if "Te" in S:
        out.append(r"Electromagnetic torque $T_e=\partial N_{12}/\partial\varphi_1$ at steady rotation "
                   r"(cf.\ Eq.~22--23; not divided by $J_0$, paper note~6):")
        out.append(math_display("T_{e}", S["Te"], tag="23"))
    out.append(r"\subsection{Braided beam element (Section 2.2)}")
    out.append(r"Kinetic and elastic energy of an element of length $l_2$, local DOFs "
               r"$\mathbf u_2=(u_a,w_a,\theta_a,\kappa_a,u_b,w_b,\theta_b,\kappa_b)^{\mathrm T}$ "
               r"(Euler--Bernoulli strain $\varepsilon_x=u'-y\,w''$, paper note~2; no $\tfrac12$ in $\mathbf k_2$, item~3):")
    out.append(math_display("T_{2}", S["T2"], tag="8"))
    out.append(math_display("N_{2}", S["N2"], tag="14"))
    out.append(r"\begin{equation}\overline{\mathbf m}_2\ddot{\mathbf u}_2+\overline{\mathbf k}_2\mathbf u_2="
               r"\overline{\mathbf f}_2+\overline{\mathbf q}_2-\overline{\mathbf m}_2\ddot{\mathbf u}_{2r}\tag{16}"
               r"\end{equation}")
    for key, tex, cap in (("m2", r"\overline{\mathbf m}_2", "Mass matrix of the beam element (Eq. 16)."),
                          ("k2", r"\overline{\mathbf k}_2", "Stiffness matrix of the beam element (Eq. 16).")):
        if key in S:
            out.append(_entries_table(S[key], tex, caption=cap))
    # numbers
    nums = result.elements.motor_numbers
    if nums:
        out.append(r"\paragraph{With the design's numbers.} Motor element (SI units):")
        for key, tex in (("m1", r"\overline{\mathbf m}_1"), ("k1", r"\overline{\mathbf k}_1"),
                         ("K11", r"\mathbf K_{11}")):
            A = nums[key]
            body = r" \\ ".join(" & ".join(_fmt(x)[1:-1] if x != 0 else "0" for x in row) for row in A)
            out.append(rf"\[ {tex} = \left[\begin{{array}}{{rrrr}}{body}\end{{array}}\right] \]")
    beams = result.elements.beam_numbers
    if beams:
        rows = [(latex_escape(k), _fmt(le * 1e3), _fmt(mb[0, 0]), _fmt(kb[0, 0]), _fmt(kb[1, 1]))
                for k, (le, mb, kb) in beams.items()]
        out.append(_longtable("lrrrr", ["link", r"$l_2$ [mm]", r"$(\overline{\mathbf m}_2)_{11}$ [kg]",
                                        r"$(\overline{\mathbf k}_2)_{11}=EA/l_2$ [N/m]",
                                        r"$(\overline{\mathbf k}_2)_{22}$ [N/m]"], rows,
                              caption="Beam elements of the design (all entries in " + _file("tables/elements_beam.csv") + ")."))
    return "\n".join(out) + "\n"
