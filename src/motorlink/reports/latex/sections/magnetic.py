"""Section 'The magnetic path' (issue 11): the lines of the eccentricity / unbalance forcing of
Eq. (4) at the coupler midpoint, off and tuned onto omega_1."""
from __future__ import annotations

from typing import Any

from ....perturbation.resonance import relation_latex
from ..blocks import _longtable
from ..format import _fmt, latex_escape

__all__: list[str] = []


def _sec_magnetic(result: Any) -> str:
    """The magnetic path (eccentricity / unbalance), when the design has one (issue 11)."""
    mag = result.modal.magnetic if result.modal is not None else None
    if not mag:
        return ""

    d = result.design
    e = d.motor.eccentricity
    out = [r"\section{The magnetic path}\label{sec:magnetic}",
           r"The rotor's air-gap eccentricity is $E(t)=E_0(t)+(U_1,U_2)$ with static "
           + _fmt(e.static * 1e6) + r"\,$\mu$m and dynamic " + _fmt(e.dynamic * 1e6)
           + r"\,$\mu$m eccentricity, unbalance " + _fmt(d.motor.unbalance) + r"\,kg\,m, shaft model "
           + latex_escape(d.motor.shaft.model) + r". The pull force $\partial N_{12}/\partial u$ and the torque "
           r"$\partial N_{12}/\partial\varphi_1$ of Eq.~(4) about $E_0(t)$ force the coupled modes at the lines "
           r"$a\omega_0+n\Omega_1$ (docs/assumptions.md, ``The magnetic path''). Steady amplitudes at the coupler "
           r"midpoint (transverse, crank angle 0, linear modal solve, all modes):"]
    rows = []
    off = mag["off"]
    for lb, f, a in zip(off.labels, off.frequencies_hz, off.amplitudes_m):
        tuned = mag.get(lb)
        ta = tuned.largest(lb)[1] if tuned is not None else float("nan")
        rows.append(("$" + relation_latex(lb) + "$" if lb != "0" else "0", _fmt(f), _fmt(a * 1e6),
                     _fmt(ta * 1e6) if tuned is not None else "--"))
    out.append(_longtable("lrrr", ["line", "frequency [Hz]", r"amplitude [$\mu$m]",
                                   r"tuned onto $\omega_1$ [$\mu$m]"], rows,
                          caption="Lines of the magnetic path at the coupler midpoint; the last column moves "
                                  r"$\Omega_0$ so that the line meets $\omega_1$.", label="tab:magnetic"))
    return "\n".join(out) + "\n"
