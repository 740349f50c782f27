"""Stage 5 of the main job: the resonance check of Eq. (37) over the crank cycle.

The same check as ``motorlink check`` (:mod:`motorlink.analysis.resonance_check`: 5 deg grid,
ranked by risk, forcing from the modal equations of stage 4), the frequency factors of
Eq. (37) with their values at the cycle mean, the interference diagram, and, for a design
with a ``[paper]`` table, the paper's published frequencies through the same check and
whether the paper's cases are found. Hands a :class:`ResonanceStage` on.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from ...perturbation.frequency_factors import frequency_factors
from ...perturbation.interference import interference_diagram
from ...perturbation.resonance import RESONANCE_TYPES, RISK_DEFINITION, check_resonances
from ..resonance_check import CHECK_ANGLE_STEP_DEG, resonance_report_of

if TYPE_CHECKING:
    from ...design.specs import Design
    from ...perturbation.frequency_factors import FrequencyFactor
    from ...perturbation.interference import InterferenceDiagram
    from ...perturbation.resonance import ResonanceReport
    from .modes import ModalStage, ModesStage
    from .settings import AnalysisSettings

__all__ = ["ResonanceStage", "resonance_stage", "CHECK_TOLERANCE"]

#: Relative band of the check, |sigma|/omega_j (as ``motorlink check``).
CHECK_TOLERANCE = 0.05


@dataclass(frozen=True)
class ResonanceStage:
    """The resonance conditions of the design over the crank cycle.

    Attributes
    ----------
    report : the ranked ResonanceReport of the model's frequencies.
    paper_report : the check of the paper's published frequencies (None without paper data).
    paper_cases : the paper's cases (``"factor - omega_j"``), empty without paper data.
    factors : the distinct frequency factors of Eq. (37).
    factor_values_hz : each factor's value at the cycle-mean frequencies [Hz].
    interference : the interference diagram over 0.25-2 times the crank speed.
    """

    report: ResonanceReport
    paper_report: ResonanceReport | None
    paper_cases: tuple[str, ...]
    factors: tuple[FrequencyFactor, ...]
    factor_values_hz: tuple[float, ...]
    interference: InterferenceDiagram

    def to_frame(self) -> pd.DataFrame:
        """``tables/resonance_conditions.csv``: every condition with its detuning, dwell and risk."""
        return self.report.to_frame()

    def multiple_frame(self) -> pd.DataFrame:
        """``tables/resonance_multiple.csv``: the groups of conditions that hold together."""
        rep = self.report
        groups = [{"group": g, "conditions": " & ".join(rep.conditions[i].expression for i in grp)}
                  for g, grp in enumerate(rep.multiple)]
        return pd.DataFrame(groups, columns=["group", "conditions"])

    def factors_frame(self) -> pd.DataFrame:
        """``tables/frequency_factors.csv``: the factors of Eq. (37), family, value, sources."""
        return pd.DataFrame([{"expression": f.expression, "family": f.family, "value_hz_at_cycle_mean": v,
                              "sources": "; ".join(f.sources)} for f, v in zip(self.factors, self.factor_values_hz)])

    def plot(self) -> Any:
        """The highest-risk conditions (the report's own figure)."""
        return self.report.plot()

    def plot_interference(self) -> Any:
        """The interference diagram (excitation lines against the frequency bands)."""
        return self.interference.plot()

    def to_dict(self) -> dict[str, Any]:
        """``resonance`` of ``summary.json``: counts by type, ranking, top ten, every condition."""
        rep = self.report
        by_type = {t: len(rep.of_type(t)) for t in RESONANCE_TYPES[:-1] if rep.of_type(t)}
        out: dict[str, Any] = {
            "omega0_hz": rep.omega0_hz, "omega1_hz": rep.omega1_hz, "kmax": rep.kmax, "tolerance": rep.tolerance,
            "angle_step_deg": CHECK_ANGLE_STEP_DEG, "risk_definition": RISK_DEFINITION,
            "count": len(rep.conditions), "by_type": by_type, "multiple_groups": len(rep.multiple),
            "not_excited": sum(1 for c in rep.conditions if not c.excited),
            "ranking": [int(i) for i in rep.ranked()],
            "top": [dict(rep.conditions[i].to_dict(), rank=r + 1) for r, i in enumerate(rep.ranked()[:10])],
            "conditions": [c.to_dict() for c in rep.conditions],
            "multiple": [[int(i) for i in g] for g in rep.multiple],
        }
        if self.paper_cases:
            out["paper_cases"] = {
                e: {"found_in_model": rep.find(e) is not None,
                    "found_with_paper_frequencies": self.paper_report is not None
                    and self.paper_report.find(e) is not None}
                for e in self.paper_cases}
        return out

    def summary(self) -> str:
        """How many conditions and multiple groups the check found."""
        return f"{len(self.report.conditions)} conditions, {len(self.report.multiple)} multiple groups"


def resonance_stage(design: Design, settings: AnalysisSettings, modes: ModesStage,
                    modal: ModalStage | None = None) -> ResonanceStage:
    """The check of ``design`` from the swept system of ``modes`` and the modal equations of
    ``modal`` (made here when that stage did not run, or holds another system)."""
    d = design
    sw = modes.sweeps["with_motor"]
    nm = min(settings.check_modes, sw.count)
    omega0_hz = d.magnetic_frequency / (2 * math.pi)
    omega1_hz = d.operating.crank_speed / (2 * math.pi)
    kmax = d.options.fourier_terms
    # the same check as `motorlink check` (5 deg grid), on the system the design asks for
    kind = "with_motor" if d.options.include_motor else "without_motor"
    system = modes.systems[kind]
    check_modal = modal.modal if modal is not None and kind == "with_motor" and modal.modal.count == nm else \
        system.modal(nm, angle=0.0, matrices="frozen")
    same_grid = np.allclose(np.degrees(sw.angles), np.arange(0.0, 360.0, CHECK_ANGLE_STEP_DEG)) \
        if len(sw.angles) == int(round(360 / CHECK_ANGLE_STEP_DEG)) else False
    sweep_hz = np.asarray(modes.sweeps[kind].frequencies_hz) if same_grid else None
    rep = resonance_report_of(d, system, check_modal, kmax=kmax, tolerance=CHECK_TOLERANCE, count=nm,
                              sweep_hz=sweep_hz)
    paper = d.paper
    paper_report = None
    if paper is not None and paper.natural_frequencies:
        paper_report = check_resonances(np.array(paper.natural_frequencies), omega0_hz, omega1_hz, kmax=kmax,
                                        tolerance=CHECK_TOLERANCE)
    rpm = np.linspace(0.25, 2.0, 241) * d.operating.crank_speed * 60 / (2 * math.pi)
    diag = interference_diagram(rep.natural_hz, rpm, omega0_hz=omega0_hz, kmax=kmax,
                                operating_rpm=d.operating.crank_speed * 60 / (2 * math.pi), forcing=rep.forcing)
    ff = tuple(frequency_factors(nm, kmax))
    mean = sw.frequencies_hz[:, :nm].mean(axis=0)
    values = tuple(float(np.asarray(f.value(omega0_hz, omega1_hz, mean))) for f in ff)
    return ResonanceStage(rep, paper_report, tuple(paper.cases) if paper is not None else (), ff, values, diag)
