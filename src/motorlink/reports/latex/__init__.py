"""The derivation report of ``motorlink analyze``: LaTeX source, compilation, checks.

:func:`build_report` turns an :class:`~motorlink.reports.analyze.AnalysisResult` into a
readable LaTeX document: the design and its assumptions (``docs/assumptions.md`` read at
run time), the energies T1, N11, N12 (Eq. 1-4), T2, N2 (Eq. 8-14) and the element
matrices (Eq. 7, 16) as derived by SymPy, the assembled system (Eq. 17-20, 28-34), the
modal equations (Eq. 35-36) with the design's numbers, the frequency factors and
resonance cases (Eq. 37), the multiple-scales solvability conditions and
frequency-response relations, the numerical results and figures, and the paper's
published frequencies beside ours. It only reads results.

Layout: :mod:`.format` (escaping, math layout, numbers), :mod:`.blocks` (figures, tables,
"not computed" boxes), :mod:`.sections` (one renderer per section, over the static text in
``reports/templates/*.tex``), :mod:`.document` (the whole document, pdflatex, log checks).
"""
from __future__ import annotations

from .document import (build_report, compile_pdf, design_mms_latex, find_latex, latex_document, latex_errors,
                       overfull_boxes, write_report)
from .format import (LINE_WIDTH, case_title_latex, family_latex, fit_math, latex_escape, load_template,
                     markdown_to_latex, math_display, visible_width)
from .sections.assumptions import KEY_ASSUMPTIONS, read_assumptions
from .sections.magnetic import _sec_magnetic as _sec_magnetic  # the tests render this one section
from .sections.resonance import RANKED_TOP

__all__ = [
    "latex_escape",
    "markdown_to_latex",
    "load_template",
    "read_assumptions",
    "math_display",
    "fit_math",
    "visible_width",
    "build_report",
    "write_report",
    "find_latex",
    "compile_pdf",
    "overfull_boxes",
    "latex_errors",
    "latex_document",
    "design_mms_latex",
    "case_title_latex",
    "family_latex",
    "LINE_WIDTH",
    "RANKED_TOP",
    "KEY_ASSUMPTIONS",
]
