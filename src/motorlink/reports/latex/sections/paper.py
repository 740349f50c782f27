"""Section 'The paper's numbers beside ours' (Section 4; NOTES.md items 15, 17) and the headline
sentences of the abstract."""
from __future__ import annotations

from typing import Any

from ....perturbation.resonance import relation_latex
from ..blocks import _longtable, _stage_box

__all__: list[str] = []


def _sec_paper(result: Any) -> str:
    out = [r"\section{The paper's numbers beside ours}\label{sec:paper}"]
    paper = result.paper
    fr = result.modes.to_dict()["frequencies_hz"] if result.modes is not None else None
    if paper is None or not paper.natural_frequencies:
        out.append("This design has no \\texttt{[paper]} table: it is not one of the paper's examples, and the "
                   "published numbers do not apply.")
        return "\n".join(out) + "\n"
    pub = paper.natural_frequencies
    if not fr:
        return "\n".join(out) + "\n" + (_stage_box(result, "modes") or "")
    rows = []
    for r, p in enumerate(pub):
        a = fr["with_motor"].get(f"mode{r + 1}")
        b = fr["without_motor"].get(f"mode{r + 1}")
        if a is None:
            continue
        rows.append((f"$\\omega_{r + 1}$", f"{p:g}", f"{a['at_0_deg']:.1f}", f"{a['min']:.1f}--{a['max']:.1f}",
                     f"{b['min']:.1f}--{b['max']:.1f}" if b else "--",
                     f"{100 * (a['at_0_deg'] - p) / p:+.0f}"))
    out.append(_longtable("lrrrrr", ["", "paper [Hz]", r"ours, $\theta_2=0$", "ours over the cycle (motor)",
                                     "ours (no motor)", r"diff. at $0$ [\%]"], rows,
                          caption="Published natural frequencies (Section 4; 2-links: 54 Hz, paper note 15) and "
                                  "ours.", label="tab:paper"))
    out.append(r"\paragraph{Why they differ (paper note 17).} The published frequencies cannot be reproduced from "
               r"the printed data under any one consistent set of assumptions we tried; in particular the 2-links "
               r"braid angles make the links axially much softer, yet the paper's 2-link frequencies are higher. "
               r"The paper does not give the fibre constants (we use T300 data, item~9), which side of the "
               r"$20\times5$\,mm section bends in the plane of motion (item~10), the crank-root condition (item~11), "
               r"the shaft dimensions and motor MMFs (item~13); its strain--displacement relation read literally "
               r"has no bending stiffness (item~2); and its frequencies are single numbers although $\mathbf M$ and "
               r"$\mathbf K$ vary over the crank cycle (item~18). We do not tune the model to hit them; "
               r"\texttt{motorlink calibrate} fits uncertain parameters to measured frequencies instead.")
    return "\n".join(out) + "\n"


def _headline_sentences(result: Any) -> str:
    """The headline numbers of the run, for the abstract."""
    out = []
    mat = result.material.to_dict() if result.material is not None else None
    if mat:
        ex = sorted({round(v["E_x_gpa"], 2) for v in mat.values()})
        out.append("The links' effective axial modulus is " + ", ".join(f"{x:g}" for x in ex) + "\\,GPa.")
    fr = result.modes.to_dict()["frequencies_hz"]["with_motor"] if result.modes is not None else None
    if fr:
        rng = "; ".join(f"{m['min']:.1f}--{m['max']:.1f}" for m in list(fr.values())[:3])
        s = f"Over the crank cycle the first three natural frequencies with the motor are {rng}\\,Hz"
        if result.paper is not None and result.paper.natural_frequencies:
            s += " (the paper: " + "/".join(f"{x:g}" for x in result.paper.natural_frequencies) + "\\,Hz)"
        out.append(s + ".")
    res = result.resonance.to_dict() if result.resonance is not None else None
    if res:
        top = [c for c in res.get("top", []) if c.get("risk")]
        s_ = (f"Of the {res['count']} resonance conditions within {100 * res['tolerance']:g}\\,\\% somewhere over the "
              f"cycle, {res['count'] - res.get('not_excited', 0)} are excited by a term of the modal equations")
        if top:
            s_ += (f"; the highest risk is ${relation_latex(top[0]['expression'])}\\approx0$ (in the band over "
                   f"{100 * top[0]['dwell_fraction']:.0f}\\,\\% of the crank cycle)")
        out.append(s_ + ".")
    return (" " + " ".join(out)) if out else ""
