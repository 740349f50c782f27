"""Section 'The design': the design's data, the key readings of the paper and the table of stages."""
from __future__ import annotations

import math
from typing import Any

from ..blocks import _longtable
from ..format import latex_escape
from .assumptions import KEY_ASSUMPTIONS

__all__: list[str] = []


def _sec_design(result: Any) -> str:
    d = result.design
    lk = d.linkage
    link = next(iter(d.links.values()))
    mat = link.material
    m = d.motor
    rows = [
        ("links (crank, coupler, rocker, frame)",
         f"{lk.crank.length * 1e3:.1f}, {lk.coupler.length * 1e3:.1f}, {lk.rocker.length * 1e3:.1f}, "
         f"{lk.frame_length * 1e3:.1f} mm"),
        ("section", f"{link.width * 1e3:.1f} × {link.thickness * 1e3:.1f} mm ({link.bending_side} side in the plane "
                    "of motion)"),
        ("braid angles", f"α = {math.degrees(mat.braid_angle):.1f}°, β = {math.degrees(mat.braid_angle_beta):.1f}°"),
        ("fibre / matrix", f"{mat.fibre.name} / {mat.matrix.name}, V_f = {mat.fibre_volume_fraction:.2f}, "
                           f"{mat.micromechanics}"),
        ("motor", f"{m.rated_power / 1e3:.3g} kW, p = {m.pole_pairs}, s = {m.slip:.3f}, F1m = {m.stator_mmf:.1f} A, "
                  f"F2m = {m.rotor_mmf:.1f} A, φ = {math.degrees(m.current_phase):.2f}°"),
        ("speeds", f"Ω1 = {d.operating.crank_speed * 60 / (2 * math.pi):.1f} rpm "
                   f"({d.operating.crank_speed / (2 * math.pi):.3f} Hz), Ω0 = {d.magnetic_frequency / (2 * math.pi):.3f} Hz"),
        ("mesh", f"{d.mesh.crank}-{d.mesh.coupler}-{d.mesh.rocker} beam elements, eccentricity series order "
                 f"{d.options.eccentricity_order}"),
        ("damping", f"{d.options.damping_kind}, ξ = {d.options.damping_ratio:g}"),
        ("self-excitation harmonics", f"N = {d.options.fourier_terms}"),
    ]
    out = [r"\section{The design}\label{sec:design}"]
    desc = getattr(d, "description", "")
    out.append(f"Design \\texttt{{{latex_escape(d.name)}}}" + (f": {latex_escape(desc)}." if desc else "."))
    out.append(r"\begin{center}\small\begin{tabular}{L{5cm}L{10.5cm}}\toprule")
    for k, v in rows:
        out.append(f"{latex_escape(k)} & {latex_escape(v)} \\\\")
    out.append(r"\bottomrule\end{tabular}\end{center}")
    out.append(r"\paragraph{Key readings of the paper.} (All of them, with what the paper says and why, in "
               r"Appendix~\ref{sec:assumptions}; ``paper note~$N$'' cites the numbered reading notes of the paper "
               r"shipped as \texttt{docs/paper\_notes.md}.)")
    out.append(r"\begin{itemize}\small")
    for t, v in KEY_ASSUMPTIONS:
        out.append(rf"\item \textbf{{{latex_escape(t)}}}: {latex_escape(v)}.")
    out.append(r"\end{itemize}")
    # stage table
    out.append(r"\paragraph{What was computed.}")
    srows = []
    for s in result.stages:
        st = r"\textcolor{green!40!black}{ok}" if s.ok else r"\textcolor{red!60!black}{not computed}"
        srows.append((latex_escape(s.title), st, f"{s.seconds:.2f}", latex_escape(s.reason or s.details)
                      if not s.ok else latex_escape(s.details[:140])))
    out.append(_longtable("L{5.2cm}lrL{6.8cm}", ["stage", "status", "s", "result / reason"], srows,
                          size=r"\footnotesize"))
    out.append(f"Analysis run time {result.seconds:.1f} s before the report ({'quick settings: ' if result.quick else 'full settings: '}"
               f"crank angles every {result.settings.angle_step_deg:g} deg).")
    return "\n".join(out) + "\n"
