"""Section 'Multiple scales': per case the solvability conditions, modulation equations,
frequency-response relation, backbone, coefficients and the frequency-response figure."""
from __future__ import annotations

import math
import re
from typing import Any

import numpy as np
import sympy as sp

from ....analysis.amplitude_relation import real_form as _real_form
from ....perturbation.resonance import relation_latex
from ..blocks import _figure, _longtable, _notcomputed, _stage_box
from ..format import (
    _fmt,
    _normalised,
    _round_floats,
    case_title_latex,
    latex_escape,
    load_template,
    math_display,
)

__all__: list[str] = []


def _symbol_names(case: Any) -> dict:
    names = {sp.Symbol(n, real=True): tex for n, tex, _, _ in case.symbols}
    names[sp.Symbol("eps", real=True)] = r"\varepsilon"
    return names


def _sec_mms(result: Any) -> str:
    out = [load_template("mms_intro.tex").substitute()]
    box = _stage_box(result, "mms")
    cases = result.cases
    if box and not cases:
        return out[0] + box
    tolerance = getattr(result.mms.analysis if result.mms is not None else None, "tolerance", 0.05)
    for n, c in enumerate(cases):
        out += _case_heading(n, c, tolerance)
        if c.solvability is None:
            out.append(_notcomputed("; ".join(c.notes) or "solvability conditions not computed"))
            continue
        out += _case_equations(c)
        out += _case_results(result, n, c)
    if box:
        out.append(box)
    rbox = _stage_box(result, "response")
    if rbox:
        out.append(rbox)
    return "\n".join(out) + "\n"


def _case_heading(n: int, c: Any, tolerance: float) -> list[str]:
    """The subsection title of case ``n``, the off-resonance box, and its detuning in our model."""
    title = (case_title_latex(c.paper.case.vectors) if c.paper is not None else
             " \\& ".join(f"${relation_latex(e.replace('≈ 0', '').strip())}\\approx0$"
                          for e in c.expression.split(" & ")))
    off = c.off_resonance
    out = [rf"\subsection{{Case {n + 1}: {title} ({latex_escape(c.type)}, {latex_escape(c.origin)}"
           + ("; not near resonance" if off else "") + ")}"]
    if off:
        sig = ", ".join(f"{x / (2 * math.pi):+.2f}" for x in c.paper.nominal_detuning)
        out.append(r"\notebox{\textbf{Not near resonance at the operating speed:} at no crank angle within the "
                   f"band; at crank angle 0 the detuning is $\\sigma/2\\pi={sig}$\\,Hz"
                   + (f" (${100 * c.relative_detuning:+.0f}$\\,\\% of $\\omega_j$)" if math.isfinite(c.relative_detuning)
                      else "")
                   + f" (band $\\pm{100 * tolerance:g}$\\,\\%). "
                   "It is derived because the paper names it; its curves below are at the crank speed where "
                   "it would hold, not at the operating speed, and it is not among the ranked risks.}")
    where = ("at the nominal speeds with the matrices frozen at crank angle 0 (the check over the cycle does "
             "not find it within the tolerance)" if c.detuning_at_nominal else
             "at the crank angle of the smallest relative detuning")
    out.append(f"In our model the detuning is $\\sigma={c.detuning_hz:+.3f}$\\,Hz "
               f"({100 * c.relative_detuning:+.2f}\\,\\% of $\\omega_j$) {where}."
               if math.isfinite(c.detuning_hz) else
               "The check does not find this condition in our model (its frequencies differ from the paper's); "
               "the solvability conditions are derived anyway, since they hold for any design tuned to it.")
    return out


def _case_equations(c: Any) -> list[str]:
    """Solvability conditions, modulation equations, response relation and backbone of a case."""
    sol = c.solvability
    names = _symbol_names(c)
    numbers_only = c.numbers_only
    L = lambda e: sp.latex(_round_floats(e), symbol_names=names)
    rel = c.relation.replace("eps", "ε")
    out = [r"Detuning relation handed to the engine: \texttt{" + latex_escape(rel) + "}, "
           f"modes {', '.join(map(str, c.modes))}, self-excitation harmonics "
           f"{', '.join(map(str, c.harmonics)) or 'none'}; order {sol.order}."]
    if sol.slow:
        out.append(r"Slow exponentials: " + ", ".join(f"${L(E)}=e^{{i({L(s)})T_1}}$" for E, s in sol.slow.items())
                   + ".")
    out.append(r"\paragraph{Solvability conditions.}" + (
        " (The design's numbers are in the equations: this case comes from the numeric multiple-scales "
        "analysis of \\texttt{paper\\_system}; coefficients rounded to 4 digits.)" if numbers_only else ""))
    for A, cond in zip(sol.A, sol.conditions):
        out.append(math_display(rf"\frac{{\mathrm d {L(A)}}}{{\mathrm d T_1}}", _round_floats(cond), names=names,
                                tag=None))
    if sol.gamma:
        out.append("Phases: " + ", ".join(f"${L(g)}={L(dfn)}$" for g, dfn in zip(sol.gamma, sol.gamma_definitions))
                   + ".")
    if not numbers_only:
        out.append(r"\paragraph{Polar modulation equations.}")
        for s_, e in zip(sol.polar_state, sol.polar):
            out.append(math_display(f"{L(s_)}'", _round_floats(_real_form(e)), names=names))
        out.append(r"\paragraph{Cartesian modulation equations.} ($A=\tfrac12(p-iq)e^{i\nu T_1}$, $\nu="
                   + ", ".join(L(v) for v in sol.nu) + "$)")
        for s_, e in zip(sol.cartesian_state, sol.cartesian):
            out.append(math_display(f"{L(s_)}'", _round_floats(_real_form(e)), names=names))
    rel_tex = _response_relation(c, names)
    if rel_tex:
        out.append(r"\paragraph{Frequency-response relation.} Eliminating the phase from the steady state "
                   r"($a'=0$, $\gamma'=0$):")
        out.append(rel_tex)
    if not numbers_only and c.symbolic_backbone is not None:
        out.append(r"\paragraph{Backbone.} Free oscillation of mode " + str(c.modes[0]) + ":")
        out.append(math_display(r"\omega_{\mathrm{nl}}", _round_floats(c.symbolic_backbone), names=names))
    elif not numbers_only and c.backbone_note:
        out.append(_notcomputed(c.backbone_note))
    if not sol.autonomous:
        out.append(r"\notebox{The slow flow depends explicitly on $T_1$ (the engine did not find an autonomous "
                   r"phase combination for this case), so it has no steady states: no frequency-response "
                   r"curve.}")
    return out


def _breakable(text: str) -> str:
    """``text`` escaped, with line breaks allowed inside dotted and underscored identifiers
    (``analysis.design_response.paper_frequency_response`` is wider than a short line)."""
    return re.sub(r"(?<=[A-Za-z])\.(?=[A-Za-z])", r".\\allowbreak{}",
                  latex_escape(text).replace(r"\_", r"\_\allowbreak{}"))


def _case_results(result: Any, n: int, c: Any) -> list[str]:
    """The coefficients of case ``n``, where its curves came from, its figure and its notes."""
    out = []
    rows = [(f"${tex}$", _fmt(v), latex_escape(meaning)) for _, tex, v, meaning in c.symbols]
    if rows:
        out.append(_longtable("lrL{9cm}", ["symbol", "value (SI)", "meaning"], rows,
                              caption=f"Coefficients of case {n + 1} for this design.", size=r"\footnotesize"))
    if c.response_source or c.numeric_source:
        out.append(r"\noindent\emph{Curves:} multiple scales from " + _breakable(c.response_source or "--")
                   + "; numerical continuation: " + _breakable(c.numeric_source or "none") + r".\par")
    figure = f"frc_{c.slug}"
    if figure in result.figures:
        method = ("harmonic balance" if "harmonic" in c.numeric_source else
                  "orthogonal collocation" if c.numeric_source else "")
        out.append(_figure(result, figure, f"Frequency response of case {n + 1} "
                           f"(${relation_latex(c.expression.split(' & ')[0].replace(' ≈ omega', ' - omega'))}\\approx0$): "
                           "multiple scales (lines; dashed unstable), backbone"
                           + (f", and the numerical continuation by {method} (points)" if method else "")
                           + "; right axis: the transverse amplitude of the coupler midpoint.", f"fig:case{n + 1}",
                           r"0.85\linewidth"))
        cmp_ = _compare_peaks(c)
        if cmp_:
            out.append(cmp_)
    info = [nt for nt in c.notes if "not computed" not in nt]
    missing = [nt for nt in c.notes if "not computed" in nt]
    if info:
        out.append(r"\notebox{\small " + r"\\ ".join(latex_escape(nt) for nt in info) + "}")
    for note in missing:
        out.append(_notcomputed(note))
    return out


def _response_relation(c: Any, names: dict) -> str:
    """The amplitude-frequency relation of a case: the design analysis's (numbers only) or the
    closed form the multiple-scales stage derived (:mod:`motorlink.analysis.main_job.relations`)."""
    if getattr(c, "numbers_only", False):
        rel = getattr(c, "frequency_relation", None)
        if rel is None:
            return ""
        return math_display("0", _round_floats(_normalised(rel.relation)), names=names) + (
            rf"\noindent(amplitude ${sp.latex(rel.amplitude)}$ against the detuning ${sp.latex(rel.detuning)}$).\par" + "\n")
    rel = c.amplitude_relation
    if rel is None:
        return ""
    if rel.factored:
        return (r"\begin{equation}" + sp.latex(rel.lhs, symbol_names=names) + " = "
                + sp.latex(rel.rhs, symbol_names=names) + r"\end{equation}" + "\n"
                + r"\noindent(amplitude $a$ of mode " + str(c.modes[0]) + r" against the detuning $\sigma$).\par" + "\n")
    return math_display("0", rel.raw, names=names) + (
        r"\noindent(the amplitude $a$ of mode " + str(c.modes[0]) + r" against the detuning $\sigma$"
        + (")" if rel.has_sigma else r"; $\sigma$ enters through the phase)") + ".\n")


def _compare_peaks(c: Any) -> str:
    ag = getattr(c, "agreement", None)
    if ag:
        return (r"\noindent Peak: multiple scales $a=" + _fmt(ag["mms_peak_amplitude"])[1:-1] + r"$ at $\Omega_1="
                + f"{ag['mms_peak_hz']:.4f}" + r"$\,Hz; harmonic balance $a=" + _fmt(ag["numeric_peak_amplitude"])[1:-1]
                + r"$ at $\Omega_1=" + f"{ag['numeric_peak_hz']:.4f}" + r"$\,Hz: peak frequency differs by "
                + f"{100 * ag['peak_frequency_rel_diff']:+.3f}" + r"\,\%, peak amplitude by "
                + f"{100 * ag['peak_amplitude_rel_diff']:+.2f}" + r"\,\%." + _size_note(c) + r"\par" + "\n")
    if c.response is None or c.numeric is None or not len(c.numeric):
        return ""
    amp = c.response["amplitude"][:, 0]
    if not np.any(np.isfinite(amp)):
        return ""
    i = int(np.nanargmax(amp))
    s_m, a_m = c.response["sigma"][i] / (2 * math.pi), amp[i]
    lam, a_n = c.numeric.peak()
    s_n = (lam - c.response_center) / (2 * math.pi)
    return (r"\noindent Peak: multiple scales $a=" + _fmt(a_m)[1:-1] + r"$ at $\sigma/2\pi=" + f"{s_m:+.3f}" +
            r"$\,Hz; collocation $a=" + _fmt(a_n)[1:-1] + r"$ at $\sigma/2\pi=" + f"{s_n:+.3f}" +
            r"$\,Hz (relative difference of the peak amplitude " + f"{100 * abs(a_m - a_n) / max(abs(a_n), 1e-300):.2f}"
            + r"\,\%)." + _size_note(c) + r"\par" + "\n")


def _size_note(c: Any) -> str:
    """Why first-order multiple scales and collocation differ: the size of the 'small' terms."""
    vals = {n: v for n, _, v, _ in c.symbols}
    m = c.modes[0]
    w = vals.get(f"omega{m}")
    kap = vals.get(f"kappa{m}{m}")
    if not w or kap is None or abs(kap) < 0.02 * w * w:
        return ""
    exact = math.sqrt(max(w * w + kap, 0.0)) - w
    return (rf" The linear coupling is not small here: $\kappa_{{{m}{m}}}/\omega_{m}^2={kap / w ** 2:+.3f}$, so the "
            rf"first-order shift $\kappa/2\omega={kap / (2 * w) / (2 * math.pi):+.3f}$\,Hz differs from the exact "
            rf"$\sqrt{{\omega^2+\kappa}}-\omega={exact / (2 * math.pi):+.3f}$\,Hz by the $O(\varepsilon^2)$ term the "
            r"first-order expansion leaves out; the numerical continuation solves the modal equation without that "
            r"truncation.")
