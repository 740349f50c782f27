"""The whole report: assembly from the sections, writing, compilation and log checks.

:func:`build_report` puts the sections of :mod:`motorlink.reports.latex.sections` together
under the preamble template; :func:`compile_pdf` runs pdflatex (twice) with the auxiliary
files in ``build/``; :func:`overfull_boxes` and :func:`latex_errors` read its log.
:func:`latex_document` and :func:`design_mms_latex` write complete stand-alone documents
(``motorlink mms DESIGN --latex FILE``).
"""
from __future__ import annotations

import math
import re
import shutil
import subprocess
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import sympy as sp

from .format import _normalised, _round_floats, case_title_latex, latex_escape, load_template, math_display
from .sections.assumptions import _sec_assumptions
from .sections.design import _sec_design
from .sections.elements import _sec_elements
from .sections.magnetic import _sec_magnetic
from .sections.material import _sec_material
from .sections.mms import _sec_mms
from .sections.modal import _sec_modal
from .sections.modes import _sec_assembly, _sec_modes
from .sections.paper import _headline_sentences, _sec_paper
from .sections.resonance import _sec_resonance
from .sections.time import _sec_time

__all__ = ["build_report", "write_report", "find_latex", "compile_pdf", "overfull_boxes", "latex_errors",
           "latex_document", "design_mms_latex"]

def build_report(result: Any) -> str:
    """The LaTeX source of the derivation report of an :class:`AnalysisResult`."""
    from ... import __version__

    d = result.design
    n_ok = sum(1 for s in result.stages if s.ok)
    abstract = (f"A full analysis of design \\texttt{{{latex_escape(d.name)}}} with motorlink: effective composite "
                f"properties, the element models derived symbolically, the assembled 24-DOF system, natural "
                f"frequencies over the crank cycle, the modal equations, the resonance conditions of Eq.~(37), "
                f"multiple-scales solvability conditions with frequency-response and backbone curves, and a time "
                f"response of the coupler midpoint. {n_ok} of {len(result.stages)} stages were computed"
                + ("" if n_ok == len(result.stages) else "; the others are marked \\emph{not computed} where they "
                   "would appear") + ".")
    abstract += _headline_sentences(result)
    pre = load_template("preamble.tex").substitute(
        design=latex_escape(d.name), version=latex_escape(__version__),
        date=datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"), abstract=abstract)
    body = [
        _sec_design(result),
        _sec_material(result),
        _sec_elements(result),
        _sec_assembly(result),
        _sec_modes(result),
        _sec_modal(result),
        _sec_magnetic(result),
        _sec_resonance(result),
        _sec_mms(result),
        _sec_time(result),
        _sec_paper(result),
        _sec_assumptions(result),
    ]
    return pre + "\n".join(body) + "\n\\end{document}\n"


def write_report(result: Any, path: str | Path) -> Path:
    """Write :func:`build_report` to ``path``; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(build_report(result), encoding="utf-8")
    return path


def find_latex() -> str | None:
    """The pdflatex (preferred) or lualatex executable, or None."""
    for exe in ("pdflatex", "lualatex"):
        p = shutil.which(exe)
        if p:
            return p
    return None


def compile_pdf(tex: str | Path, exe: str | None = None, *, runs: int = 2, timeout: float = 180.0,
                build_dir: str | Path | None = None) -> tuple[Path | None, str, str]:
    """Compile ``tex`` in its folder; returns ``(pdf or None, log text, reason when no pdf)``.

    The auxiliary files (``.aux``, ``.log``, ``.toc``, ``.out``) go to ``build_dir``
    (default ``build/`` beside the source); only the PDF is placed beside the ``.tex``.
    """
    tex = Path(tex)
    exe = exe or find_latex()
    if exe is None:
        return None, "", "pdflatex/lualatex is not installed"
    build = Path(build_dir) if build_dir is not None else tex.parent / "build"
    build.mkdir(parents=True, exist_ok=True)
    log = ""
    for _ in range(runs):
        try:
            proc = subprocess.run([exe, "-interaction=nonstopmode", "-halt-on-error", "-file-line-error",
                                   f"-output-directory={build.resolve()}", tex.name],
                                  cwd=tex.parent, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return None, log, f"{Path(exe).name} timed out after {timeout:.0f} s"
        logf = build / (tex.stem + ".log")
        log = logf.read_text(encoding="latin-1") if logf.exists() else proc.stdout
        if proc.returncode != 0:
            errs = latex_errors(log)
            return None, log, f"{Path(exe).name} failed: {errs[0] if errs else 'exit status ' + str(proc.returncode)}"
    built = build / (tex.stem + ".pdf")
    if not built.exists():
        return None, log, "no PDF written"
    pdf = tex.with_suffix(".pdf")
    shutil.move(str(built), str(pdf))
    return pdf, log, ""


def overfull_boxes(log: str) -> list[float]:
    """Widths [pt] of every ``Overfull \\hbox`` in a LaTeX log."""
    return [float(x) for x in re.findall(r"Overfull \\hbox \(([0-9.]+)pt too wide\)", log)]


def latex_errors(log: str) -> list[str]:
    """The error lines (``! ...`` or ``file:line: ...``) of a LaTeX log."""
    out = []
    for line in log.splitlines():
        if line.startswith("! ") or re.match(r"^[^:\s]+\.tex:\d+: ", line):
            out.append(line.strip())
    return out


def latex_document(body: str, title: str) -> str:
    """``body`` as a complete LaTeX document that compiles on its own (pdflatex, standard packages)."""
    return ("\\documentclass[10pt,a4paper]{article}\n\\usepackage[T1]{fontenc}\n\\usepackage[utf8]{inputenc}\n"
            "\\usepackage{lmodern}\n\\usepackage[margin=2.2cm]{geometry}\n\\usepackage{amsmath,amssymb}\n"
            "\\usepackage{graphicx}\n\\allowdisplaybreaks\n\\setlength{\\emergencystretch}{3em}\n"
            f"\\title{{{title}}}\n\\author{{motorlink}}\n\\date{{}}\n\\begin{{document}}\n\\maketitle\n"
            f"{body}\n\\end{{document}}\n")


def design_mms_latex(analysis: Any) -> str:
    """``motorlink mms DESIGN --latex FILE``: the multiple-scales analysis of a design's cases
    (a :class:`~motorlink.analysis.design_modal.PaperResonanceAnalysis`) as a complete document.

    Case names are typeset from their relation vectors (no raw ``≈`` or ``&``), the design's
    numbers are rounded to 4 significant digits (no 16-digit rationals), long conditions are
    split over lines."""
    out = [f"Multiple-scales analysis of Eq.~(36) for design \\texttt{{{latex_escape(analysis.design.name)}}} "
           f"({'with' if analysis.include_motor else 'without'} the motor element); the design's numbers are "
           r"rounded to 4 significant digits."]
    for c in analysis.cases:
        out.append(f"\\section*{{{case_title_latex(c.case.vectors)}}}")
        sig = ", ".join(f"{x / (2 * math.pi):+.3f}" for x in c.nominal_detuning)
        out.append(f"{latex_escape(c.case.type)} case ({latex_escape(c.case.source)}); detuning at the operating "
                   f"speed $\\sigma/2\\pi = {sig}$\\,Hz: "
                   + ("it holds" if c.holds_at_nominal else r"\emph{not near resonance} at the operating speed")
                   + "; " + ("excited" if c.excited else "not excited in this model (its coefficients vanish)") + ".")
        out.append("Relations: " + ", ".join(f"${sp.latex(s)} = {sp.latex(_round_floats(e))}$"
                                              for s, e in c.case.relations) + ".")
        sol = c.solvability
        if sol is not None:
            out.append(r"\paragraph{Solvability conditions.}")
            for A, cond in zip(sol.A, sol.conditions):
                out.append(math_display(rf"\frac{{\mathrm d {sp.latex(A)}}}{{\mathrm d T_1}}",
                                        _round_floats(cond), names={sp.Symbol("eps", real=True): r"\varepsilon"}))
        if c.relation is not None:
            out.append(r"\paragraph{Frequency-response relation.}")
            out.append(math_display("0", _round_floats(_normalised(c.relation.relation))))
        if c.notes:
            out.append(r"\begin{itemize}\small" + "".join(f"\\item {latex_escape(n)}" for n in c.notes)
                       + r"\end{itemize}")
    return latex_document("\n".join(out), f"Multiple scales of design \\texttt{{{latex_escape(analysis.design.name)}}}")
