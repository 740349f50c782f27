"""Stage 7 of the main job: frequency-response and backbone curves of the main cases.

Each case with solvability conditions gets the multiple-scales steady states of the design's
analysis (:mod:`motorlink.analysis.design_modal`: F0Dk scaled to the case's crank speed),
its backbone (the free oscillation, omega_nl(a) - omega), and, where the case is periodic (a
single-mode super-harmonic case k*Omega1 = omega_r), the numerical continuation of the same
modal equations by harmonic balance
(:func:`motorlink.analysis.design_response.paper_frequency_response`). A case whose steady
amplitude is zero everywhere (no term excites it) keeps no curve. Hands new frozen cases on.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from ...errors import ConvergenceError, MotorlinkError
from ...numeric.continuation import AccuracyWarning
from ..design_response import paper_frequency_response
from .mms import _reason
from .settings import STAGE_ERRORS

if TYPE_CHECKING:
    from ...design.specs import Design
    from ...model.modal import ModalSystem
    from ..design_modal import ModalCoefficients
    from .cases import ResonanceCaseResult
    from .mms import MmsStage
    from .modes import ModalStage, ModesStage
    from .settings import AnalysisSettings

__all__ = ["ResponseStage", "response_stage", "coupler_midpoint"]

#: Most harmonics a refined harmonic-balance curve may use (its check runs at twice as many).
_MAX_HARMONICS = 30

_NOT_PERIODIC = ("numerical continuation not computed: periodic-orbit continuation is run for single-mode "
                 "super-harmonic cases k*Omega1 = omega_r; with Omega0 beside the self-excitation harmonics (or "
                 "several resonant modes) the response is quasi-periodic")
_ZERO = ("the steady-state amplitude is zero over the whole detuning range: no term of the modal equations of "
         "this case excites it in this model (e.g. the magnetic terms K012, K013 and the rotor coupling vanish for "
         "a mode without rotor transverse motion u1, u2); no frequency-response figure")


@dataclass(frozen=True)
class ResponseStage:
    """The cases of stage 6 with their curves (``cases`` in the same order)."""

    cases: tuple[ResonanceCaseResult, ...]
    modal: ModalSystem

    @property
    def with_curves(self) -> tuple[ResonanceCaseResult, ...]:
        """The cases with a multiple-scales or a numerical curve (each has a figure)."""
        return tuple(c for c in self.cases if c.response is not None or c.numeric is not None)

    def mms_frame(self, case: ResonanceCaseResult) -> pd.DataFrame:
        """``tables/frc_mms_<case>.csv``: detuning [Hz], amplitude of each mode, stability."""
        s_hz = case.response["sigma"] / (2 * math.pi)
        rows: dict[str, Any] = {"sigma_hz": s_hz}
        for j, m in enumerate(case.modes):
            rows[f"mms_amplitude_eta{m}"] = case.response["amplitude"][:, j]
        rows["mms_stable"] = case.response["stable"]
        return pd.DataFrame(rows)

    def numeric_frame(self, case: ResonanceCaseResult) -> pd.DataFrame:
        """``tables/frc_numeric_<case>.csv``: the numerical curve on the same detuning axis."""
        s_num, a_num, stab, _ = numeric_curve(case, self.modal)
        return pd.DataFrame({"sigma_hz": s_num, "amplitude": a_num, "stable": stab})

    def plot(self, case: ResonanceCaseResult, path: Any = None, *, design_name: str = "") -> Any:
        """The frequency-response figure of ``case``."""
        return case.plot(self.modal, path, design_name=design_name)

    def summary(self) -> str:
        """How many cases have curves."""
        return f"{len(self.with_curves)} case(s)"


def numeric_curve(case: ResonanceCaseResult, modal: ModalSystem) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
    """The numerical curve of ``case`` as (detuning [Hz], amplitude, stable, method label)."""
    fr, pfr = case.numeric, case.numeric_pfr
    if pfr is not None:
        cf = case.coefficients
        base = sum(cf[2 + j] * float(modal.omega[j]) for j in range(min(modal.count, len(cf) - 2)))
        s_num = (cf[1] * np.asarray(pfr.excitation, float) + base) / (2 * math.pi)
        return s_num, np.asarray(pfr.numeric_amplitude, float), np.asarray(fr.stable, bool), "harmonic balance"
    s_num = (fr.parameter - case.response_center) / (2 * math.pi)
    return s_num, fr.first_harmonic[:, 0], np.asarray(fr.stable, bool), "collocation"


def coupler_midpoint(system: Any, U: np.ndarray, theta0: float) -> np.ndarray:
    """Transverse deflection of the coupler node at s = 0.5 (start of its second element) for
    the rows of ``U`` (all DOFs), at crank angle ``theta0``."""
    els = [e for e in system.dofmap.elements if e.link == "coupler"]
    mid = min(els, key=lambda e: abs(e.s0 - 0.5))
    ix, iy = mid.dofs[0], mid.dofs[1]
    stt = system.fourbar.solve(np.array([theta0]))
    A, B = np.asarray(stt.A[0]), np.asarray(stt.B[0])
    psi = math.atan2(B[1] - A[1], B[0] - A[0])
    return -math.sin(psi) * U[:, ix] + math.cos(psi) * U[:, iy]


def _mm_per_modal_unit(modes: ModesStage | None, mode: int) -> float | None:
    """Coupler-midpoint deflection [mm] per unit modal amplitude of ``mode`` (crank angle 0)."""
    if modes is None:
        return None
    shapes = np.asarray(modes.sweeps["with_motor"].shapes[0])
    if mode - 1 >= shapes.shape[1]:
        return None
    w = coupler_midpoint(modes.system, shapes[:, mode - 1][None, :], 0.0)
    v = abs(float(w[0])) * 1e3
    return v if v > 0 else None


def response_stage(design: Design, settings: AnalysisSettings, modal: ModalStage, mms: MmsStage,
                   modes: ModesStage | None = None) -> ResponseStage:
    """The curves of every case of ``mms`` that has solvability conditions."""
    ms = modal.modal
    if not any(c.solvability is not None for c in mms.cases):
        raise MotorlinkError("no solvability conditions to evaluate")
    coefficients = mms.analysis.coefficients if mms.analysis is not None else None  # Eq. (36), all modes
    cases = tuple(_curves(design, c, ms, modes, coefficients, settings.harmonic_refinements)
                  if c.solvability is not None else c
                  for c in mms.cases)
    stage = ResponseStage(cases, ms)
    if not stage.with_curves:
        raise ConvergenceError("; ".join(n for c in cases for n in c.notes))
    return stage


def _curves(design: Design, c: ResonanceCaseResult, modal: ModalSystem, modes: ModesStage | None,
            coefficients: ModalCoefficients | None = None, refinements: int = 0) -> ResonanceCaseResult:
    """``c`` with its multiple-scales curve, backbone and (periodic cases) numerical curve."""
    omega = float(modal.omega[min(c.modes) - 1])
    ch: dict[str, Any] = {"response_center": omega, "coupler_mm_per_modal_unit": _mm_per_modal_unit(
        modes, c.modes[0] if c.modes else 1)}
    notes = list(c.notes)
    pc = c.paper
    response = None
    if pc is not None and pc.curve is not None and len(pc.curve["a"]):
        cv = pc.curve
        o = np.argsort(cv["sigma"])
        response = {"sigma": np.asarray(cv["sigma"], float)[o], "amplitude": np.asarray(cv["a"], float)[o][:, None],
                    "stable": np.asarray(cv["stable"], bool)[o], "excitation": np.asarray(cv["excitation"], float)[o]}
        ch["response_source"] = f"analysis.design_modal (F0Dk scaled by (Omega1_case/Omega1)^2 = {pc.force_scale:.4g})"
    else:
        notes.append("MMS frequency response not computed: the design's analysis has no steady-state curve for this "
                     "case" + (f" ({'; '.join(pc.notes)})" if pc is not None and pc.notes else ""))
    backbone = None
    if c.frequency_relation is not None and response is not None:
        try:
            a = np.linspace(0.0, 1.2 * float(np.nanmax(response["amplitude"])), 50)
            backbone = {"amplitude": a, "sigma": np.asarray(c.frequency_relation.backbone_sigma(a), float),
                        "expression": c.frequency_relation.backbone}
        except (MotorlinkError, ValueError, ArithmeticError) as exc:
            notes.append(f"MMS backbone (analysis.design_modal) not computed: {_reason(exc)}")
    if c.type == "super-harmonic" and len(c.modes) == 1 and c.coefficients and c.coefficients[0] == 0:
        ch.update(_harmonic_balance(design, c, modal, notes, coefficients, refinements))
    else:
        notes.append(_NOT_PERIODIC)
    if response is not None:
        amp = np.asarray(response["amplitude"])
        if np.all(np.nan_to_num(amp) <= 1e-14 * max(1.0, float(np.nanmax(np.abs(amp))) if amp.size else 1.0)):
            notes.append(_ZERO)
            response, backbone = None, None
    return replace(c, response=response, backbone=backbone, notes=tuple(notes), **ch)


def _harmonic_balance(design: Design, c: ResonanceCaseResult, modal: ModalSystem, notes: list[str],
                      coefficients: ModalCoefficients | None = None, refinements: int = 0) -> dict[str, Any]:
    """The numerical curve of a periodic case by harmonic balance (notes say why not), on the
    mms stage's Eq. (36) ``coefficients`` (of the modal stage's modes) when given.

    A curve that fails its refined accuracy check (``status == "inaccurate"``: the branch against
    twice the harmonics) is computed again with 1.5 times the harmonics, up to ``refinements``
    times (``AnalysisSettings.harmonic_refinements``); the notes record every refused attempt, and
    only the accuracy warning of the curve that is kept reaches the user."""
    pc = c.paper
    if pc is not None and pc.excited:
        kept, harmonics = None, None
        for attempt in range(refinements + 1):
            try:
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always", AccuracyWarning)
                    pfr = paper_frequency_response(design, pc.case, modes=tuple(range(1, modal.count + 1)),
                                                   coefficients=coefficients, harmonics=harmonics)
            except STAGE_ERRORS as exc:
                notes.append(f"harmonic-balance continuation {'with H = %d ' % harmonics if kept else ''}"
                             f"not computed: {_reason(exc)}" + ("; the curve with fewer harmonics is kept" if kept else ""))
                break
            kept = (pfr, caught)
            fr = pfr.numeric
            used = int(fr.discretization.H)
            if fr.status != "inaccurate" or attempt == refinements or math.ceil(1.5 * used) > _MAX_HARMONICS:
                break
            harmonics = math.ceil(1.5 * used)
            accuracy = fr.accuracy or {}
            notes.append(f"harmonic balance with H = {used}: refined error estimate "
                         f"{accuracy.get('estimate', float('nan')):.1e} > tolerance "
                         f"{accuracy.get('tolerance', float('nan')):.0e}; computed again with H = {harmonics}")
        if kept is not None:
            pfr, caught = kept
            for w in caught:  # only the warnings of the curve that is kept reach the user
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
            return {"numeric": pfr.numeric, "numeric_pfr": pfr, "agreement": dict(pfr.agreement),
                    "numeric_source": "harmonic balance (analysis.design_response.paper_frequency_response, "
                                      f"H = {int(pfr.numeric.discretization.H)})"}
        return {}
    notes.append("numerical continuation not computed: the case is not excited in the design's Eq. (36)"
                 if pc is not None and not pc.excited else
                 "numerical continuation not computed: no design analysis of this case")
    return {}
