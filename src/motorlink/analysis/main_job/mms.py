"""Stage 6 of the main job: the multiple-scales solvability conditions of the main cases.

For every case of :func:`~.cases.main_cases` the modal equations (Eq. 36) of its modes are
written symbolically with the harmonic its relation needs and handed to the multiple-scales
engine (:func:`motorlink.perturbation.mms.solvability_conditions`: solvability conditions,
polar and Cartesian modulation equations). The design's own numeric analysis
(:func:`motorlink.analysis.design_modal.paper_resonance_analysis`: Eq. 36 with numbers,
force scaled to the case's crank speed) is attached to each case by relation; a case only it
has is added. Every case gets its curve from this one Eq. (36) mapping.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import pandas as pd
import sympy as sp

from ...errors import DerivationError, MotorlinkError
from ...perturbation.frequency_factors import canonical_sign
from ...perturbation.mms import solvability_conditions
from ..amplitude_relation import SYMPY_ERRORS, amplitude_relation
from ..design_modal import (
    analyze_case,
    case_relation,
    design_case,
    modal_coefficients,
    paper_resonance_analysis,
    symbolic_modal_oscillators,
)
from ..resonance_check import relations_off_resonance
from .cases import ResonanceCaseResult, main_cases
from .settings import STAGE_ERRORS

if TYPE_CHECKING:
    from ...design.specs import Design
    from ...model.modal import ModalSystem
    from ..design_modal import CaseAnalysis, ModalCoefficients, PaperResonanceAnalysis
    from .modes import ModalStage, ModesStage
    from .resonance import ResonanceStage
    from .settings import AnalysisSettings

__all__ = ["MmsStage", "mms_stage"]


def _reason(exc: BaseException) -> str:
    """``Type: first line`` of an exception, at most 300 characters."""
    msg = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    return (f"{type(exc).__name__}: {msg}" if msg else type(exc).__name__)[:300]


@dataclass(frozen=True)
class MmsStage:
    """The main cases with their solvability conditions.

    Attributes
    ----------
    cases : the cases (paper's first, then the check's, then those only the design analysis has).
    analysis : the design's multiple-scales analysis, None when it failed (see ``source``).
    source : where the numbers came from, or why the design analysis is missing.
    closed_form : how many cases got symbolic solvability conditions.
    """

    cases: tuple[ResonanceCaseResult, ...]
    analysis: PaperResonanceAnalysis | None
    source: str
    closed_form: int

    def to_frame(self) -> pd.DataFrame:
        """``tables/mms_cases.csv``: the design analysis's cases (empty without it)."""
        return self.analysis.to_frame() if self.analysis is not None else pd.DataFrame()

    def summary(self) -> str:
        """How many cases got closed-form conditions, and where the numbers came from."""
        return f"{self.closed_form}/{len(self.cases)} cases in closed form" + (f"; {self.source}" if self.source else "")


def mms_stage(design: Design, settings: AnalysisSettings, modal: ModalStage,
              resonance: ResonanceStage | None, modes: ModesStage | None = None) -> MmsStage:
    """The solvability conditions of the main cases of ``design`` (paper's and the check's);
    the design analysis reuses the system the modes stage built (``modes``) instead of building it again."""
    ms = modal.modal
    report = resonance.report if resonance is not None else None
    paper_cases = tuple(design.paper.cases) if design.paper is not None else ()
    cases = [_derive(c, ms) for c in main_cases(paper_cases, report, ms, settings.extra_cases)]
    done = sum(1 for c in cases if c.solvability is not None)
    analysis, source = None, ""
    try:
        system = None
        if modes is not None:
            system = modes.systems["with_motor" if design.options.include_motor else "without_motor"]
        analysis = paper_resonance_analysis(design, modes=tuple(range(1, ms.count + 1)),
                                            check_angles=max(2, int(round(360 / settings.angle_step_deg))),
                                            max_check_cases=settings.extra_cases, kmax=design.options.fourier_terms,
                                            system=system)
        source = "numbers: motorlink.analysis.design_modal"
    except STAGE_ERRORS as exc:
        source = f"analysis.design_modal failed ({_reason(exc)})"
        cases = [replace(c, notes=c.notes + ("numeric multiple-scales curve of analysis.design_modal not computed: "
                                             f"{_reason(exc)}",)) for c in cases]
    if analysis is not None:
        cases = _attach(cases, analysis.cases, ms)
    if any(c.paper is None and c.coefficients and c.solvability is not None for c in cases):
        coefficients = modal_coefficients(ms)  # one mapping of Eq. (36) for every remaining case
        cases = [_remaining(c, ms, coefficients) for c in cases]
    if report is not None:
        cases = [replace(c, off_resonance=relations_off_resonance(report, c.vectors)) for c in cases]
    if not done and analysis is None:
        raise DerivationError("no resonance case could be taken through multiple scales: "
                              + "; ".join(n for c in cases for n in c.notes))
    return MmsStage(tuple(cases), analysis, source, done)


def _derive(c: ResonanceCaseResult, modal: ModalSystem) -> ResonanceCaseResult:
    """The symbolic solvability conditions of one case (a note instead when they fail)."""
    k = abs(int(c.coefficients[1]))
    changes: dict[str, Any] = {"harmonics": (k,) if 1 <= k <= modal.F0D.shape[0] else ()}
    try:
        changes["relation"], _, _ = case_relation(c.coefficients, modal.count)
        system, symbols = symbolic_modal_oscillators(modal, c.modes, changes["harmonics"])
        changes["symbols"] = tuple(tuple(s) for s in symbols)
        changes["solvability"] = sol = solvability_conditions(system, changes["relation"])
    except STAGE_ERRORS as exc:  # one case must not stop the others
        changes["notes"] = c.notes + (f"solvability conditions not computed: {_reason(exc)}",)
        return replace(c, **changes)
    try:
        changes["symbolic_backbone"] = sol.backbone(0)
    except (MotorlinkError, ValueError, NotImplementedError, ArithmeticError) as exc:
        changes["backbone_note"] = f"backbone: {exc}"
    try:
        changes["amplitude_relation"] = amplitude_relation(sol)
    except SYMPY_ERRORS:  # no closed-form relation in the report
        pass
    return replace(c, **changes)


def _attach(cases: list[ResonanceCaseResult], analysed: Any, modal: ModalSystem) -> list[ResonanceCaseResult]:
    """Each of the design analysis's cases attached to ours by relation; those only it has added."""
    n = modal.count
    by_vec = {canonical_sign(c.coefficients): i for i, c in enumerate(cases) if c.coefficients}
    for ca_ in analysed:
        vecs = [tuple(v) + (0,) * (2 + n - len(v)) for v in ca_.case.vectors]
        key = canonical_sign(vecs[0][: 2 + n]) if len(vecs) == 1 else None
        i = by_vec.get(key) if key is not None else None
        if i is None:
            modes = tuple(sorted({m for v in vecs for m in range(1, n + 1) if v[1 + m]}))
            c = ResonanceCaseResult(ca_.case.name.replace(" ≈ 0", ""), ca_.case.source, ca_.case.type, modes,
                                    solvability=ca_.solvability,
                                    relation="; ".join(f"{s_} = {sp.sstr(e)}" for s_, e in ca_.case.relations),
                                    coefficients=tuple(vecs[0]) if len(vecs) == 1 else (), numbers_only=True)
            cases.append(c)
            i = len(cases) - 1
        cases[i] = _with_analysis(cases[i], ca_, vecs, modal)
    return cases


def _with_analysis(c: ResonanceCaseResult, ca_: CaseAnalysis, vecs: list[tuple[int, ...]],
                   modal: ModalSystem) -> ResonanceCaseResult:
    """``c`` with the design analysis ``ca_`` of its relation, its detuning when the check has none."""
    n = modal.count
    changes: dict[str, Any] = {"paper": ca_, "frequency_relation": ca_.relation}
    if not math.isfinite(c.detuning_hz) and ca_.nominal_detuning:
        j = next((m for m in range(1, n + 1) if vecs[0][1 + m]), 1)
        changes.update(detuning_hz=float(ca_.nominal_detuning[0]) / (2 * math.pi),
                       relative_detuning=float(ca_.nominal_detuning[0]) / float(modal.omega[j - 1]),
                       detuning_at_nominal=True)
    notes = c.notes + tuple(f"design analysis: {note}" for note in ca_.notes)
    if not ca_.excited:
        notes += ("design analysis: the case is NOT excited in this model (its coefficients vanish)",)
    return replace(c, notes=notes, **changes)


def _remaining(c: ResonanceCaseResult, modal: ModalSystem, coefficients: ModalCoefficients) -> ResonanceCaseResult:
    """A case the design analysis did not cover gets its curve from the same Eq. (36) mapping
    (:func:`motorlink.analysis.design_modal.analyze_case`)."""
    if c.paper is not None or not c.coefficients or c.solvability is None:
        return c
    n = modal.count
    v = tuple(c.coefficients) + (0,) * (2 + n - len(c.coefficients))
    try:
        pc = analyze_case(coefficients, design_case(f"{c.expression} ≈ 0", [v[: 2 + n]], c.origin,
                                                                  c.type))
    except (MotorlinkError, ValueError, ArithmeticError) as exc:
        return replace(c, notes=c.notes + (f"multiple-scales curve (analysis.design_modal) not computed: "
                                           f"{_reason(exc)}",))
    return replace(c, paper=pc, frequency_relation=pc.relation)
