"""Sections 'The assembled system' (Eq. 17-20, 28-34) and 'Natural frequencies over the crank
cycle' (Eq. 35 over the cycle, NOTES.md item 18), with the rigid mode of rotor and mechanism."""
from __future__ import annotations

from typing import Any

import numpy as np

from ..blocks import _figure, _longtable, _stage_box
from ..format import _fmt, load_template

__all__: list[str] = []


def _sec_assembly(result: Any) -> str:
    d = result.design
    systems = result.modes.systems if result.modes is not None else None
    if not systems:
        return r"\section{The assembled system}" + "\n" + (_stage_box(result, "modes") or "")
    s = systems["with_motor"]
    text = load_template("assembly.tex").substitute(
        n_crank=d.mesh.crank, n_coupler=d.mesh.coupler, n_rocker=d.mesh.rocker, n_dofs=s.n,
        n_independent=s.dofmap.n_independent, fourier_terms=d.options.fourier_terms)
    text += _figure(result, "assembled_structure", r"Nonzero pattern of the assembled $\mathbf M$ and "
                    r"$\mathbf K+\mathbf K_{11}$ at crank angle $0$ (Eq.~19).", "fig:assembled", r"0.8\linewidth")
    cp = s.coupling
    rows = []
    for nm in ("U_eps1",):
        v = np.asarray(getattr(cp, nm, []))
        for i in np.nonzero(np.abs(v) > 0)[0]:
            rows.append((r"$(\mathbf U_{\varepsilon1})_{" + str(i + 1) + "}$", _fmt(v[i])))
    for q, A in enumerate(getattr(cp, "K_eps", [])):
        A = np.asarray(A)
        for a, b in zip(*np.nonzero(np.abs(A) > 0)):
            if a <= b:
                rows.append((rf"$(\mathbf K_{{\varepsilon{q + 1}}})_{{{a + 1},{b + 1}}}$", _fmt(A[a, b])))
    if rows:
        text += _longtable("lr", ["coefficient of Eq. (28)", "value (SI)"], rows,
                           caption="Nonzero coefficients of the rotor equation, Eq.~(28), for this design.")
    return text


def _sec_modes(result: Any) -> str:
    out = [r"\section{Natural frequencies over the crank cycle}\label{sec:modes}"]
    box = _stage_box(result, "modes")
    if box:
        return out[0] + "\n" + box
    sw = result.modes.sweeps
    head = result.modes.to_dict()
    out.append(r"The generalised eigenproblem is solved at every crank angle (paper note~18): with the motor, "
               r"for the coupled rotor--linkage operator with the rotor angle free (mass "
               r"$\begin{bmatrix}\mathbf M&\mathbf m\\\mathbf m^{\mathrm T}&J\end{bmatrix}$, "
               r"stiffness $\mathrm{diag}(\mathbf K,0)$; its elastic modes lie at or above those of an ideal "
               r"drive, paper note~19), and for the linkage alone driven at constant speed.")
    rm = head.get("rigid_mode")
    if rm:
        out.append(r"The rigid rotation of rotor and mechanism is a mode of zero frequency with no damping ratio "
                   r"(zero stiffness): its speed perturbations decay at " + _fmt(rm["decay_rate_per_s"][0]) + "--"
                   + _fmt(rm["decay_rate_per_s"][1]) + r"\,s$^{-1}$ over the cycle (electromechanical damping "
                   r"$c_e$ = " + _fmt(rm["electromechanical_damping_N_m_s"]) + r"\,N\,m\,s/rad from the Kloss curve, "
                   r"inertia $J$ = " + _fmt(rm["inertia_kg_m2"][0]) + "--" + _fmt(rm["inertia_kg_m2"][1])
                   + r"\,kg\,m$^2$, reflected linkage inertia "
                   + f"{100 * rm['reflected_inertia_fraction'][0]:.0f}--{100 * rm['reflected_inertia_fraction'][1]:.0f}"
                   + r"\,\% of $J_0$); the mean slip is $s$ = " + _fmt(rm["slip"]) + " (no external load).")
    rows = []
    fr = head["frequencies_hz"]
    for r in range(sw["with_motor"].count):
        a = fr["with_motor"][f"mode{r + 1}"]
        b = fr["without_motor"].get(f"mode{r + 1}", {})
        rows.append((str(r + 1), _fmt(a["at_0_deg"]), _fmt(a["min"]), _fmt(a["max"]), _fmt(b.get("min", np.nan)),
                     _fmt(b.get("max", np.nan))))
    out.append(_longtable("crrrrr", ["mode", r"$\theta_2=0$", "min (motor)", "max (motor)", "min (no motor)",
                                     "max (no motor)"], rows,
                          caption="Natural frequencies [Hz] over the crank cycle.", label="tab:freq"))
    out.append(_figure(result, "frequencies_over_cycle", r"Natural frequencies over the crank cycle, with and "
                       r"without the motor element; dotted: the paper's values.", "fig:freq"))
    out.append(_figure(result, "mode_shapes", r"The first mode shapes at crank angle $0$ drawn on the mechanism.",
                       "fig:modes"))
    return "\n".join(out) + "\n"
