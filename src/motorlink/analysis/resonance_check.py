"""The resonance check of Eq. (37) of a design over its crank cycle, ranked by risk.

One check for every command that checks a design (``check``, ``analyze``, ``mms``), so that
they report the same conditions with the same numbers: the natural frequencies from the model
at every ``CHECK_ANGLE_STEP_DEG`` of the cycle, the modal forcing (``F0Dk``, ``K012/K013``,
``K0eps``, damping) from its modal equations (Eq. 36) at crank angle 0. Hands a
:class:`~motorlink.perturbation.resonance.ResonanceReport` on; also says which named cases
(the paper's, :class:`~motorlink.design.specs.PaperData`) the check does not find.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..model import build_system
from ..perturbation.resonance import (
    ModalForcing,
    check_resonances,
    format_relation,
    parse_combination,
)

if TYPE_CHECKING:
    from ..design.specs import Design
    from ..model.modal import ModalSystem
    from ..model.system import MotorLinkageSystem
    from ..perturbation.resonance import ResonanceReport

__all__ = ["CHECK_ANGLE_STEP_DEG", "CHECK_MODES", "design_resonance_report", "resonance_report_of",
           "off_resonance_cases", "relations_off_resonance"]

#: Crank-angle step of the resonance check over the cycle, the same in `check`, `analyze`
#: (full and --quick) and `mms`, so that every command reports the same conditions.
CHECK_ANGLE_STEP_DEG = 5.0
#: Modes compared with the frequency factors (the modes of the modal equations, Eq. 36).
CHECK_MODES = 3


def resonance_report_of(design: Design, system: MotorLinkageSystem, modal: ModalSystem, *,
                        kmax: int | None = None, tolerance: float = 0.05,
                        angle_step_deg: float = CHECK_ANGLE_STEP_DEG, count: int = CHECK_MODES,
                        omega0_hz: float | None = None, omega1_hz: float | None = None,
                        sweep_hz: np.ndarray | None = None) -> ResonanceReport:
    """The check of ``design`` from its assembled ``system`` and its modal equations ``modal``
    at crank angle 0 (``count`` modes). ``sweep_hz`` are the frequencies at the check's crank
    angles when already known (rows: angles every ``angle_step_deg``), else swept here."""
    count = min(int(count), system.dofmap.n_independent)
    angles = np.arange(0.0, 360.0, float(angle_step_deg))
    if sweep_hz is None:
        sweep_hz = np.asarray(system.sweep(np.radians(angles), count).frequencies_hz)
    w0 = design.magnetic_frequency / (2 * math.pi) if omega0_hz is None else omega0_hz
    w1 = design.operating.crank_speed / (2 * math.pi) if omega1_hz is None else omega1_hz
    N = design.options.fourier_terms if kmax is None else kmax
    return check_resonances(np.asarray(sweep_hz)[:, :count], w0, w1, kmax=N, tolerance=tolerance,
                            crank_angles_deg=angles, forcing=ModalForcing.from_modal(modal))


def design_resonance_report(design: Design, *, kmax: int | None = None, tolerance: float = 0.05,
                            angle_step_deg: float = CHECK_ANGLE_STEP_DEG, count: int = CHECK_MODES,
                            omega0_hz: float | None = None, omega1_hz: float | None = None) -> ResonanceReport:
    """The resonance check of Eq. (37) of ``design`` over its crank cycle, ranked by risk
    (builds the system and its modal equations; :func:`resonance_report_of` when they exist)."""
    system = build_system(design)
    count = min(int(count), system.dofmap.n_independent)
    modal = system.modal(count, angle=0.0, matrices="frozen")
    return resonance_report_of(design, system, modal, kmax=kmax, tolerance=tolerance, angle_step_deg=angle_step_deg,
                               count=count, omega0_hz=omega0_hz, omega1_hz=omega1_hz)


def off_resonance_cases(report: ResonanceReport, cases: Sequence[str], natural_hz_at_0: Sequence[float]) -> list[dict]:
    """The named cases (e.g. the paper's) that the check over the cycle does not find: not near
    resonance at the operating speed. Each ``{"expression", "detuning_hz", "relative_detuning"}``
    at crank angle 0."""
    out = []
    n = report.n_modes
    base = np.concatenate([[report.omega0_hz, report.omega1_hz], np.asarray(natural_hz_at_0, float)[:n]])
    for e in cases:
        if report.find(e) is not None:
            continue
        v = np.asarray(parse_combination(e, n), float)
        j = int(np.nonzero(v[2:] < 0)[0][0]) if np.any(v[2:] < 0) else int(np.nonzero(v[2:])[0][0])
        sigma = float(v @ base[: len(v)])
        out.append({"expression": e, "detuning_hz": sigma, "relative_detuning": sigma / float(base[2 + j])})
    return out


def relations_off_resonance(report: ResonanceReport, vectors: Sequence[Sequence[int]]) -> bool:
    """Whether one of the relations ``vectors`` (over Omega0, Omega1, omega_1..) is not found by
    the check over the crank cycle (it holds at no crank angle within the tolerance); a relation
    on modes the check does not cover cannot say, and gives False."""
    n = report.n_modes
    for v in vectors:
        v = tuple(v)
        if any(v[2 + n:]):
            return False
        if report.find(format_relation(v[: 2 + n])) is None:
            return True
    return False
