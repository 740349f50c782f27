"""The multiple-scales analysis of a design's cases, as ``motorlink mms DESIGN`` shows it.

:func:`design_mms_analysis` runs :func:`motorlink.analysis.design_modal.paper_resonance_analysis`
(the design's own Eq. (36) with numbers: solvability conditions, frequency-response relations
and curves of its cases, Section 3) on the paper's cases of the design (its ``[paper]`` table)
and those the check finds, or on one case given as a relation, and replaces its check over the
crank cycle by the ranked one of ``motorlink check``
(:func:`motorlink.analysis.resonance_check.design_resonance_report`, Eq. 37), so that every
command reports the same conditions with the same numbers. Hands a
:class:`~motorlink.analysis.design_modal.PaperResonanceAnalysis` to the command line.
"""
from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

from ..errors import DesignError
from ..perturbation.frequency_factors import canonical_sign
from ..perturbation.resonance import format_relation, parse_combination
from .design_modal import design_case, paper_resonance_analysis
from .resonance_check import CHECK_ANGLE_STEP_DEG, CHECK_MODES, design_resonance_report

if TYPE_CHECKING:
    from ..design.specs import Design
    from .design_modal import PaperResonanceAnalysis

__all__ = ["design_mms_analysis"]


def design_mms_analysis(design: Design, case: str | None = None) -> PaperResonanceAnalysis:
    """The multiple-scales analysis of ``design``'s Eq. (36): of its cases, or of the one case
    ``case`` (a relation such as ``"6*Omega1 - omega1"``) when given; its check over the cycle
    is the ranked one of ``motorlink check``.

    Raises
    ------
    DesignError
        ``case`` is not a relation over Omega0, Omega1, omega1..omega3, or is an internal
        resonance (no Omega0, Omega1: not a forced case).
    """
    kw = {"check_angles": int(round(360 / CHECK_ANGLE_STEP_DEG))}
    if case is None:
        return _ranked(paper_resonance_analysis(design, **kw), design)
    text = case.replace("≈ 0", "").replace("≈0", "").strip()
    v = canonical_sign(parse_combination(text, CHECK_MODES))
    if v[0] == 0 and v[1] == 0:
        raise DesignError(f"--case = {case!r}: an internal resonance (no Omega0, Omega1) is not a forced case",
                          hint="e.g. --case '6*Omega1 - omega1' or 'Omega0 - Omega1 - omega1'")
    if v[0] < 0 or (v[0] == 0 and v[1] < 0):
        v = tuple(-x for x in v)
    kind = "super-harmonic" if v[0] == 0 else "combination"
    pc = design_case(f"{format_relation(v)} ≈ 0", [v], "user", kind)
    return _ranked(paper_resonance_analysis(design, cases=[pc], **kw), design)


def _ranked(analysis: PaperResonanceAnalysis, design: Design) -> PaperResonanceAnalysis:
    """The analysis with its check over the cycle replaced by :func:`design_resonance_report`
    (the same conditions, ranked by risk with the same numbers as ``check`` and ``analyze``)."""
    return replace(analysis, report=design_resonance_report(design, tolerance=analysis.tolerance))
