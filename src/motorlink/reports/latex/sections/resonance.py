"""Section 'Frequency factors and resonance cases' (Eq. 37): the factors by family, the conditions
ranked by risk, the multiple resonances and the paper's cases."""
from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np

from ....analysis.resonance_check import CHECK_ANGLE_STEP_DEG, off_resonance_cases
from ....perturbation.resonance import relation_latex
from ..blocks import _figure, _longtable, _stage_box
from ..format import _file, _fmt, family_latex, latex_escape

__all__: list[str] = []


#: Resonance conditions shown in the report's ranked table (the rest are summarised).
RANKED_TOP = 12


def _sec_resonance(result: Any) -> str:
    out = [r"\section{Frequency factors and resonance cases (Eq. 37)}\label{sec:resonance}"]
    box = _stage_box(result, "resonance")
    if box:
        return out[0] + "\n" + box
    stage = result.resonance
    rep = stage.report
    ff = stage.factors
    fam = Counter(f.family for f in ff)
    out.append(r"The frequency factors of Eq.~(37),")
    out.append(r"\begin{equation}\begin{aligned}&k\Omega_1,\ (k\pm p)\Omega_1,\ k\Omega_1\pm\omega_r,\ "
               r"\omega_r\pm\omega_i,\ \Omega_0,\ \Omega_0\pm\omega_r,\ \Omega_0\pm k\Omega_1,\\ &\Omega_0\pm(k\pm p)"
               r"\Omega_1,\ \Omega_0\pm2\omega_r,\ \Omega_0\pm(\omega_r\pm\omega_i),\ \Omega_0\pm(\omega_r\pm k"
               r"\Omega_1),\end{aligned}\tag{37}\end{equation}")
    out.append(f"with $r,i=1..{rep.n_modes}$ and $k,p=1..{rep.kmax}$ (paper note~16) give {len(ff)} distinct factors "
               r"(Table~\ref{tab:ff}; each one's value is in " + _file("tables/frequency_factors.csv") + "). A condition "
               r"``factor $\approx\omega_j$'' holds where the detuning $\sigma=$ factor $-\ \omega_j$ is within "
               f"{100 * rep.tolerance:g}\\,\\% of $\\omega_j$ at some crank angle, or changes sign between two angles.")
    rows = [(f"${family_latex(k)}$", str(v)) for k, v in fam.items()]
    out.append(_longtable("ll", ["family of Eq. (37)", "factors"], rows, caption="Frequency factors by family.",
                          label="tab:ff"))
    by = stage.to_dict()["by_type"]

    idx = rep.ranked()
    ntop = RANKED_TOP
    shown = [i for i in idx if rep.conditions[i].excited][:ntop]
    rest = [rep.conditions[i] for i in idx if i not in set(shown)]
    zero = [c for c in rep.conditions if not c.excited]
    out.append(f"Over the crank cycle (every {CHECK_ANGLE_STEP_DEG:g}\\,deg), with "
               f"$\\Omega_0={rep.omega0_hz:.3f}$\\,Hz and $\\Omega_1={rep.omega1_hz:.3f}$"
               f"\\,Hz, the check finds {len(rep.conditions)} conditions ("
               + ", ".join(f"{latex_escape(k)}: {v}" for k, v in by.items())
               + r"). Since the natural frequencies move by up to $\pm40$\,\% over the cycle, almost every "
                 r"condition holds at some crank angle; they are therefore \emph{ranked by risk}. For each "
                 r"condition ``factor $\approx\omega_j$'': $S$ is the modal force on mode $j$ of the term of "
                 r"Eq.~(36) that carries the factor (the harmonic $|F_{0Dk,j}|$ of Eq.~32 for $k\Omega_1$; for "
                 r"the other families the magnetic or quadratic coefficient times the linear amplitudes of the "
                 r"modal coordinates involved), $\delta_{\min}$ the smallest relative detuning over the cycle, and "
                 r"the dwell the fraction of the cycle inside the tolerance band. The risk is the linear resonant "
                 r"amplitude times the dwell,")
    out.append(r"\begin{equation}a_{\mathrm{peak}}=\frac{S}{2\omega_j^2\sqrt{\delta_{\min}^2+\xi_j^2}},\qquad "
               r"\mathrm{risk}=a_{\mathrm{peak}}\cdot\mathrm{dwell},\notag\end{equation}")
    out.append(f"shown relative to the highest one. {len(zero)} of the {len(rep.conditions)} conditions are not "
               r"excited by any term of Eq.~(36) in this model ($S=0$: the magnetic terms and the quadratic rotor "
               r"terms vanish on the linkage modes, or $k$ exceeds the $N$ harmonics kept).")
    out.append(_ranked_table(rep, shown, rest))
    out.append(_figure(result, "resonance_detunings", r"The highest-risk resonance conditions: risk relative to the "
                       r"highest (bars, colour by type), with the dwell in the tolerance band written beside each.",
                       "fig:risk", r"0.85\linewidth"))
    shown_set = set(shown)
    sub = {tuple(i for i in g if i in shown_set) for g in rep.multiple}
    groups = sorted((g for g in sub if len(g) >= 2 and not any(set(g) < set(h) for h in sub)),
                    key=lambda g: (min(shown.index(i) for i in g), g))
    if groups:
        items = [r"\item " + " \\& ".join(f"${relation_latex(rep.conditions[i].expression)}\\approx0$" for i in g)
                 for g in groups[:4]]
        out.append(r"\paragraph{Multiple resonance.} Of the conditions in Table~\ref{tab:risk}, these hold together "
                   r"at one crank angle (" + f"{len(groups)} group(s); {len(rep.multiple)} groups among all conditions, "
                   f"in {_file('tables/resonance_multiple.csv')}):")
        out.append(r"\begin{itemize}\small" + "\n".join(items) + r"\end{itemize}")
    if stage.paper_cases:
        out.append(_paper_cases_paragraph(result, rep, idx))
    out.append(_figure(result, "interference_diagram", r"Interference diagram: excitation lines of Eq.~(37) "
                       r"against the natural-frequency bands over the crank cycle; vertical line: the operating "
                       r"speed.", "fig:interference"))
    return "\n".join(out) + "\n"


def _ranked_table(rep: Any, shown: list[int], rest: list[Any]) -> str:
    """The table of the highest-risk conditions ``shown`` (indices), with a line on the ``rest``."""
    rmax = max((c.risk for c in rep.conditions if np.isfinite(c.risk)), default=float("nan"))
    rows = []
    for r, i in enumerate(shown, start=1):
        c = rep.conditions[i]
        rel_risk = 100 * c.risk / rmax if np.isfinite(c.risk) and rmax > 0 else float("nan")
        rows.append((str(r), f"${relation_latex(c.expression)}$", latex_escape(c.type), str(c.mode_j),
                     f"{c.excitation_hz:.2f}", f"{100 * c.smallest_detuning:.2f}", f"{100 * c.dwell_fraction:.1f}",
                     _fmt(c.forcing, 3), _fmt(c.peak_amplitude, 3),
                     f"{rel_risk:.1f}" if np.isfinite(rel_risk) else "--"))
    summary_rest = ""
    if rest:
        live = [c for c in rest if c.excited]
        parts = []
        if live:
            parts.append(f"{len(live)} excited with a lower risk"
                         + (f" (at most {100 * max(c.risk for c in live) / rmax:.2g}\\,\\% of the top)"
                            if rmax > 0 else ""))
        if len(rest) > len(live):
            parts.append(f"{len(rest) - len(live)} not excited")
        summary_rest = f" The other {len(rest)}: " + ", ".join(parts) + f"; all in {_file('tables/resonance_conditions.csv')}."
    return _longtable("rlllrrrrrr", ["rank", r"relation $\approx0$", "type", "$j$", "Hz", r"$\delta_{\min}$ [\%]",
                                     r"dwell [\%]", "$S$", r"$a_{\mathrm{peak}}$", r"risk [\%]"],
                      rows, caption=f"The {len(rows)} highest-risk resonance conditions of {len(rep.conditions)}."
                                    + summary_rest, label="tab:risk", size=r"\scriptsize")


def _paper_cases_paragraph(result: Any, rep: Any, idx: list[int]) -> str:
    """Where the paper's cases stand in our model and with the paper's own frequencies."""
    stage = result.resonance
    paper_cases = stage.paper_cases
    out = []
    prep = stage.paper_report
    pub = result.paper.natural_frequencies
    off = {c["expression"]: c for c in off_resonance_cases(rep, paper_cases, np.asarray(rep.natural_hz)[0])}
    out.append(r"\paragraph{The paper's cases.} The paper reports " + ", ".join(
        f"${relation_latex(e)}\\approx0$" for e in paper_cases) + ". ")
    for e in paper_cases:
        i = rep.find(e)
        j = prep.find(e) if prep is not None else None
        if i is not None:
            where = f"in our model it holds over part of the cycle (rank {idx.index(i) + 1})"
        else:
            o = off[e]
            where = (f"in our model it is \\emph{{not near resonance}} at the operating speed "
                     f"($\\sigma={o['detuning_hz']:+.2f}$\\,Hz $={100 * o['relative_detuning']:+.0f}$\\,\\% at "
                     f"crank angle 0, outside the band over the whole cycle)")
        s_ = (f"${relation_latex(e)}$: {where}"
              + ("; it holds with the paper's frequencies " + "/".join(f"{x:g}" for x in pub)
                 + f" Hz ($\\sigma={prep.conditions[j].detuning_hz:+.2f}$\\,Hz)" if j is not None else
                 "; not with the paper's frequencies either") + ". ")
        out.append(s_)
    return "\n".join(out)
