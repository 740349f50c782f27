"""The resonance cases of the main job and what each one carries through stages 6-7.

:func:`main_cases` picks the cases: the paper's (the design's ``[paper]`` table) and, by
risk, the highest excited condition of each type the check found (``extra_cases`` of them).
A :class:`ResonanceCaseResult` is frozen: the multiple-scales stage makes it, the response
stage makes a new one with its curves (:func:`dataclasses.replace`).
"""
from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np
import sympy as sp

from ...perturbation.frequency_factors import canonical_sign
from ...perturbation.resonance import parse_combination

if TYPE_CHECKING:
    from ...model.modal import ModalSystem
    from ...numeric.results import FrequencyResponse
    from ...perturbation.mms import SolvabilityResult
    from ...perturbation.resonance import ResonanceCondition, ResonanceReport
    from ...perturbation.response import FrequencyResponseRelation
    from ..design_modal import CaseAnalysis
    from ..design_response import PaperFrequencyResponse
    from ..amplitude_relation import AmplitudeRelation

__all__ = ["ResonanceCaseResult", "main_cases", "classify_relation"]

#: The types of condition a case is taken from, in order (the check's highest risk of each).
CASE_TYPES = ("super-harmonic", "combination", "primary", "subharmonic-1/2", "subharmonic-1/3", "internal")


@dataclass(frozen=True)
class ResonanceCaseResult:
    """One resonance case taken through multiple scales (and continuation).

    Attributes
    ----------
    expression : the relation ``factor - omega_j`` that is nearly zero (e.g. ``"10*Omega1 - omega1"``).
    origin : ``"paper"`` or ``"check"`` (found by the resonance check), or both (``"paper+check"``).
    type : resonance type (:data:`motorlink.perturbation.resonance.RESONANCE_TYPES`).
    modes : the modes of the relation (1-based).
    detuning_hz, relative_detuning : of the condition in our model (NaN when not found by the check).
    coefficients : the relation over (Omega0, Omega1, omega_1..omega_n) (empty for a multiple case).
    relation : the detuning relation handed to the engine, e.g. ``"Omega1 = (eps*sigma + omega1)/10"``.
    harmonics : the harmonics k of the self-excitation force kept in the modal model.
    solvability : the solvability conditions (:class:`~motorlink.perturbation.mms.SolvabilityResult`) or None.
    symbols : ``[(name, latex, value, meaning)]`` of the coefficients of the modal model.
    symbolic_backbone : omega_nl(a) of the free oscillation of the first mode (closed form), or None;
        ``backbone_note`` says why not when it failed.
    amplitude_relation : the closed-form amplitude-frequency relation of a one-mode case, or None.
    paper : the design's analysis of the case (:class:`~motorlink.analysis.design_modal.CaseAnalysis`).
    frequency_relation : its amplitude-frequency relation, or None.
    numbers_only : a case only the design's analysis has (its equations carry the design's numbers).
    detuning_at_nominal : the detuning is the one at the nominal speeds (the check does not find it).
    off_resonance : one of its relations holds at no crank angle within the check's band.
    response : MMS steady states ``{"sigma", "amplitude", "stable", "excitation"}`` or None.
    response_center : omega of the lowest resonant mode [rad/s] (the detuning is measured from it).
    response_source, numeric_source : where the curves came from.
    backbone : ``{"amplitude", "sigma", "expression"}`` of the MMS backbone, or None.
    numeric : the numerical FrequencyResponse (harmonic balance) or None.
    numeric_pfr : the design's PaperFrequencyResponse it came from, or None.
    agreement : peak of multiple scales against the numerical curve, or None.
    coupler_mm_per_modal_unit : coupler-midpoint deflection [mm] per unit modal amplitude.
    notes : what was not computed and why, and what the design's analysis found.
    """

    expression: str
    origin: str
    type: str
    modes: tuple[int, ...]
    detuning_hz: float = float("nan")
    relative_detuning: float = float("nan")
    coefficients: tuple[int, ...] = ()
    relation: str = ""
    harmonics: tuple[int, ...] = ()
    solvability: SolvabilityResult | None = None
    symbols: tuple[tuple[str, str, float, str], ...] = ()
    symbolic_backbone: sp.Expr | None = None
    amplitude_relation: AmplitudeRelation | None = None
    backbone_note: str = ""
    paper: CaseAnalysis | None = None
    frequency_relation: FrequencyResponseRelation | None = None
    numbers_only: bool = False
    detuning_at_nominal: bool = False
    off_resonance: bool = False
    response: dict[str, np.ndarray] | None = None
    response_center: float = 0.0
    response_source: str = ""
    backbone: dict[str, Any] | None = None
    numeric: FrequencyResponse | None = None
    numeric_pfr: PaperFrequencyResponse | None = None
    numeric_source: str = ""
    agreement: dict[str, float] | None = None
    coupler_mm_per_modal_unit: float | None = None
    notes: tuple[str, ...] = field(default=())

    @property
    def slug(self) -> str:
        """The expression as a file-name part (``10_Omega1_omega1``)."""
        return re.sub(r"[^A-Za-z0-9]+", "_", self.expression).strip("_")

    @property
    def vectors(self) -> tuple[tuple[int, ...], ...]:
        """The relations of the case (the design analysis's, else its own coefficients)."""
        if self.paper is not None:
            return tuple(tuple(v) for v in self.paper.case.vectors)
        return (tuple(self.coefficients),) if self.coefficients else ()

    def plot(self, modal: ModalSystem, path: Any = None, *, design_name: str = "") -> Any:
        """The frequency-response figure of the case: multiple scales, backbone, numerical points."""
        from ...reports.plotting.mms import plot_case_response

        return plot_case_response(self, modal, path, design_name=design_name)

    def summary(self) -> str:
        """One line: the relation, its type and origin, and whether it has curves."""
        curves = [k for k, v in (("multiple scales", self.response), ("numeric", self.numeric)) if v is not None]
        return (f"{self.expression} ({self.type}, {self.origin}): "
                + ("solvability conditions" if self.solvability is not None else "no solvability conditions")
                + (f"; curves: {', '.join(curves)}" if curves else ""))

    def to_dict(self) -> dict[str, Any]:
        """The case in ``summary.json``."""
        d: dict[str, Any] = {
            "expression": self.expression,
            "origin": self.origin,
            "type": self.type,
            "modes": list(self.modes),
            "relation": self.relation,
            "harmonics": list(self.harmonics),
            "solvability": self.solvability is not None,
            "autonomous": bool(getattr(self.solvability, "autonomous", False)),
            "order": getattr(self.solvability, "order", None),
        }
        if math.isfinite(self.detuning_hz):
            d["detuning_hz"] = float(self.detuning_hz)
            d["relative_detuning"] = float(self.relative_detuning)
        if self.response is not None and len(self.response["amplitude"]):
            amp = np.asarray(self.response["amplitude"])[:, 0]
            if np.any(np.isfinite(amp)):
                i = int(np.nanargmax(amp))
                d["mms_peak"] = {"sigma_hz": float(self.response["sigma"][i] / (2 * math.pi)),
                                 "amplitude": float(amp[i])}
        if self.agreement:
            d["mms_vs_numeric"] = {k: float(v) for k, v in self.agreement.items()}
        elif self.numeric is not None and len(self.numeric):
            lam, amp_ = self.numeric.peak()
            d["numeric_peak"] = {"sigma_hz": float((lam - self.response_center) / (2 * math.pi)),
                                 "amplitude": float(amp_)}
        if self.paper is not None:
            d["excited"] = bool(self.paper.excited)
            d["holds_at_nominal"] = bool(self.paper.holds_at_nominal)
        if self.response_source:
            d["response_source"] = self.response_source
        if self.numeric_source:
            d["numeric_source"] = self.numeric_source
        if self.notes:
            d["notes"] = list(self.notes)
        return d


def classify_relation(coeffs: Sequence[int]) -> str:
    """The resonance type of a relation over (Omega0, Omega1, omega_1..omega_n) (Eq. 37)."""
    c0, c1, om = coeffs[0], coeffs[1], coeffs[2:]
    nz = sum(1 for x in om if x)
    if c0 == 0 and c1 == 0:
        return "internal"
    if c0 == 0 and nz == 1 and sum(abs(x) for x in om) == 1:
        return "super-harmonic"
    if c1 == 0 and nz == 1 and abs(c0) == 1:
        tot = sum(abs(x) for x in om)
        return {1: "primary", 2: "subharmonic-1/2", 3: "subharmonic-1/3"}.get(tot, "combination")
    return "combination"


def main_cases(paper_cases: Sequence[str], report: ResonanceReport | None, modal: ModalSystem,
               extra_cases: int) -> list[ResonanceCaseResult]:
    """The cases of the main job: ``paper_cases`` first, then by risk the highest excited
    condition of each type in :data:`CASE_TYPES` (at most ``extra_cases``), one per relation
    (a relation that is both gets origin ``"paper+check"``)."""
    n = modal.count
    cases: list[ResonanceCaseResult] = []
    index: dict[tuple[int, ...], int] = {}

    def add(expr: str, origin: str, cond: ResonanceCondition | None = None) -> None:
        coeffs = canonical_sign(parse_combination(expr, n)) if cond is None else canonical_sign(cond.relation)
        if coeffs in index:
            old = cases[index[coeffs]]
            if origin not in old.origin:
                cases[index[coeffs]] = replace(old, origin=f"{old.origin}+{origin}")
            return
        modes = tuple(r + 1 for r in range(n) if coeffs[2 + r])
        if cond is None and report is not None:
            i = report.find(expr)
            cond = report.conditions[i] if i is not None else None
        if cond is not None:
            case = ResonanceCaseResult(cond.expression, origin, cond.type, modes, cond.detuning_hz,
                                       cond.relative_detuning, coefficients=tuple(coeffs))
        else:
            case = ResonanceCaseResult(expr, origin, classify_relation(coeffs), modes, coefficients=tuple(coeffs))
        index[coeffs] = len(cases)
        cases.append(case)

    for e in paper_cases:
        add(e, "paper")
    if report is None:
        return cases
    picked = 0
    rank = {id(report.conditions[i]): r for r, i in enumerate(report.ranked())}
    for typ in CASE_TYPES:
        cands = [c for c in report.of_type(typ) if len(c.modes) <= 2 and abs(c.relation[1]) <= modal.F0D.shape[0]]
        cands = [c for c in cands if c.excited]  # by risk; a condition no term excites is not a case
        cands.sort(key=lambda c: rank[id(c)])
        if cands and picked < extra_cases:
            add(cands[0].expression, "check", cands[0])
            picked += 1
    return cases

