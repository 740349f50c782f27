"""How much the main job computes, and how each stage ended.

:class:`AnalysisSettings` holds the knobs of ``motorlink analyze`` (validated when built;
:meth:`AnalysisSettings.quick` trims crank angles, cases and the time response);
:class:`StageStatus` and :class:`StageRecord` say what each stage did. ``STAGE_ERRORS`` are the
failures a stage degrades on ("not computed" with the reason); anything else is a bug and
propagates.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np

from ...errors import ConvergenceError, DesignError, MotorlinkError

__all__ = ["AnalysisSettings", "StageStatus", "StageRecord", "STAGES", "STAGE_ERRORS"]

#: The failures a stage (or one case of a stage) degrades on: motorlink's own errors (a design
#: the model cannot take, a derivation that fails, ConvergenceError of a solver) and a singular
#: or non-finite linear algebra step. Everything else propagates: a bug fails the run.
STAGE_ERRORS: tuple[type[BaseException], ...] = (MotorlinkError, ConvergenceError, np.linalg.LinAlgError,
                                                  FloatingPointError, ZeroDivisionError)

#: Stage names in run order, with their report titles.
STAGES: tuple[tuple[str, str], ...] = (
    ("material", "effective material properties"),
    ("elements", "element models"),
    ("modes", "natural frequencies over the crank cycle"),
    ("modal", "modal equations (Eq. 36)"),
    ("resonance", "resonance check (Eq. 37)"),
    ("mms", "multiple-scales solvability conditions"),
    ("response", "frequency-response and backbone curves"),
    ("time_response", "time response and spectrum of the coupler midpoint"),
)


@dataclass(frozen=True)
class AnalysisSettings:
    """How much ``motorlink analyze`` computes (full defaults; :meth:`quick` for a short run).

    Attributes
    ----------
    angle_step_deg : crank-angle step of the natural-frequency sweep [deg], in (0, 90]
        (the resonance check always uses its own 5 deg grid, as ``motorlink check``).
    sweep_modes : modes followed over the crank cycle, 1-50.
    check_modes : modes of the modal equations (Eq. 36) and of the resonance check, 1-20.
    frc_points : points asked of a frequency-response curve, 10-10000 (recorded in
        ``summary.json``; the design's analysis, :mod:`motorlink.analysis.design_modal`,
        sets the grid of its curves).
    extra_cases : resonance cases taken from the check beside the paper's, 0-20.
    time_periods : crank periods of the time response, (0, 1000].
    time_samples_per_period : output samples per crank period, 10-100000.
    harmonic_refinements : how many times a harmonic-balance curve that fails its refined accuracy
        check (against twice the harmonics) is computed again with 1.5 times the harmonics, 0-5
        (quick: 0, a first look reports the check's verdict; docs/assumptions.md).
    """

    angle_step_deg: float = 5.0
    sweep_modes: int = 5
    check_modes: int = 3
    frc_points: int = 300
    extra_cases: int = 4
    time_periods: float = 10.0
    time_samples_per_period: int = 1000
    harmonic_refinements: int = 2

    def __post_init__(self) -> None:
        problems = self.problems()
        if problems:
            raise DesignError(problems, hint="AnalysisSettings() are the full defaults, AnalysisSettings.quick() "
                                             "the short run")

    @classmethod
    def quick(cls) -> AnalysisSettings:
        """The short run (``--quick``): crank angles every 30 deg, one case from the check,
        two crank periods of time response at 250 samples each."""
        return cls(angle_step_deg=30.0, sweep_modes=5, check_modes=3, frc_points=80, extra_cases=1,
                   time_periods=2.0, time_samples_per_period=250, harmonic_refinements=0)

    @classmethod
    def full(cls) -> AnalysisSettings:
        """The full defaults (the same as ``AnalysisSettings()``)."""
        return cls()

    def problems(self) -> list[str]:
        """Every invalid field (empty when valid), each with its value and allowed range."""
        p: list[str] = []

        def number(name: str, lo: float, hi: float, *, integer: bool, lo_open: bool = False) -> None:
            v = getattr(self, name)
            ok_type = (isinstance(v, int) if integer else isinstance(v, (int, float))) and not isinstance(v, bool)
            shown = f"({lo:g}, {hi:g}]" if lo_open else f"[{lo:g}, {hi:g}]"
            if not ok_type or not math.isfinite(v) or not (lo < v <= hi if lo_open else lo <= v <= hi):
                kind = "an integer" if integer else "a number"
                p.append(f"settings.{name} = {v!r}: must be {kind} in {shown}")

        number("angle_step_deg", 0.0, 90.0, integer=False, lo_open=True)
        number("sweep_modes", 1, 50, integer=True)
        number("check_modes", 1, 20, integer=True)
        number("frc_points", 10, 10000, integer=True)
        number("extra_cases", 0, 20, integer=True)
        number("time_periods", 0.0, 1000.0, integer=False, lo_open=True)
        number("time_samples_per_period", 10, 100000, integer=True)
        number("harmonic_refinements", 0, 5, integer=True)
        if not p and self.check_modes > self.sweep_modes:
            p.append(f"settings.check_modes = {self.check_modes}: must not exceed sweep_modes = {self.sweep_modes} "
                     "(the check reads the swept modes)")
        return p

    def to_dict(self) -> dict[str, Any]:
        """The settings as ``summary.json`` records them."""
        return {"crank_angle_step_deg": self.angle_step_deg, "modes_checked": self.check_modes,
                "frc_points": self.frc_points, "time_response_crank_periods": self.time_periods,
                "harmonic_refinements": self.harmonic_refinements}


class StageStatus(str, Enum):
    """How a stage of the main job ended (the value is what ``summary.json`` records)."""

    OK = "ok"
    NOT_COMPUTED = "not computed"


@dataclass(frozen=True)
class StageRecord:
    """What one stage did: its status, time, and the reason when it was not computed.

    ``details`` is the stage's one-line summary when it ran, the traceback of the known
    failure when it did not.
    """

    name: str
    title: str
    status: StageStatus = StageStatus.NOT_COMPUTED
    seconds: float = 0.0
    reason: str = ""
    details: str = ""

    @property
    def ok(self) -> bool:
        """Whether the stage ran to the end."""
        return self.status is StageStatus.OK

    def to_dict(self) -> dict[str, Any]:
        """``{"title", "status", "seconds"[, "reason"]}`` for ``summary.json``."""
        d: dict[str, Any] = {"title": self.title, "status": self.status.value, "seconds": round(self.seconds, 4)}
        if self.reason:
            d["reason"] = self.reason
        return d

    def summary(self) -> str:
        """One line: the title and its time, or why it was not computed."""
        return f"{self.title}: " + (f"{self.seconds:.2f} s" if self.ok else f"not computed: {self.reason}")
