"""The main job (``motorlink analyze``): every stage of the pipeline on one design, in order.

:func:`run_main_job` runs the eight stages of :data:`~.settings.STAGES`, each on the design,
the settings and the results of the stages before it (no stage recomputes what an earlier one
holds), and returns a frozen :class:`MainJobResult` with one typed result and one
:class:`~.settings.StageRecord` per stage. A stage degrades to "not computed" (with the
reason) only on the known failures of :data:`~.settings.STAGE_ERRORS`; a stage whose input
stage was not computed is not run. The report (:mod:`motorlink.reports.analyze`) writes what
this holds and computes nothing.
"""
from __future__ import annotations

import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import pandas as pd

from .mms import _reason, mms_stage
from .modes import modal_stage, modes_stage
from .resonance import resonance_stage
from .response import response_stage
from .settings import STAGE_ERRORS, STAGES, AnalysisSettings, StageRecord, StageStatus
from .structure import elements_stage, material_stage
from .time_response import time_response_stage

if TYPE_CHECKING:
    from ...design.specs import Design
    from ...progress import Progress
    from .cases import ResonanceCaseResult
    from .mms import MmsStage
    from .modes import ModalStage, ModesStage
    from .resonance import ResonanceStage
    from .response import ResponseStage
    from .structure import ElementsStage, MaterialStage
    from .time_response import TimeResponseStage

__all__ = ["MainJobResult", "run_main_job", "STAGE_FUNCTIONS", "NEEDS"]


@dataclass(frozen=True)
class MainJobResult:
    """What the main job computed: one typed result per stage (None when not computed).

    Attributes
    ----------
    design, settings : the inputs.
    records : one :class:`~.settings.StageRecord` per stage that was started, in order.
    material ... time_response : the stage results (:mod:`.structure`, :mod:`.modes`,
        :mod:`.resonance`, :mod:`.mms`, :mod:`.response`, :mod:`.time_response`).
    seconds : the time of all stages.
    """

    design: Design
    settings: AnalysisSettings
    records: tuple[StageRecord, ...] = ()
    material: MaterialStage | None = None
    elements: ElementsStage | None = None
    modes: ModesStage | None = None
    modal: ModalStage | None = None
    resonance: ResonanceStage | None = None
    mms: MmsStage | None = None
    response: ResponseStage | None = None
    time_response: TimeResponseStage | None = None
    seconds: float = 0.0

    def stage(self, name: str) -> StageRecord:
        """The record of stage ``name`` (KeyError naming the stages when there is none)."""
        for s in self.records:
            if s.name == name:
                return s
        raise KeyError(f"{name!r}: no such stage; stages are {[s.name for s in self.records]}")

    def ran(self, name: str) -> bool:
        """Whether stage ``name`` ran to the end."""
        try:
            return self.stage(name).ok
        except KeyError:
            return False

    @property
    def ok(self) -> bool:
        """Whether every stage ran to the end."""
        return bool(self.records) and all(s.ok for s in self.records)

    @property
    def cases(self) -> tuple[ResonanceCaseResult, ...]:
        """The resonance cases as far as they got (with curves when the response stage ran)."""
        if self.response is not None:
            return self.response.cases
        return self.mms.cases if self.mms is not None else ()

    def to_dict(self) -> dict[str, Any]:
        """The stages' numbers for ``summary.json`` (material, frequencies, modal, resonance, cases, time response)."""
        d: dict[str, Any] = {}
        paper = self.design.paper
        if paper is not None:
            d["paper_frequencies_hz"] = list(paper.natural_frequencies)
            d["paper_cases"] = list(paper.cases)
        if self.material is not None:
            d["material"] = self.material.to_dict()
        if self.modes is not None:
            d.update(self.modes.to_dict())
        if self.modal is not None:
            d.update(self.modal.to_dict())
        if self.resonance is not None:
            d["resonance"] = self.resonance.to_dict()
        if self.mms is not None:
            d["cases"] = [c.to_dict() for c in self.cases]
        if self.time_response is not None:
            d["time_response"] = self.time_response.to_dict()
        return d

    def to_frame(self) -> pd.DataFrame:
        """One row per stage (name, title, status, seconds, reason)."""
        return pd.DataFrame([{"stage": s.name, "title": s.title, "status": s.status.value, "seconds": s.seconds,
                              "reason": s.reason} for s in self.records])

    def summary(self) -> str:
        """One line per stage."""
        return "\n".join(s.summary() for s in self.records)


#: The stages by name: each takes the result so far and the settings, and returns its result.
STAGE_FUNCTIONS: dict[str, Callable[[MainJobResult, AnalysisSettings], Any]] = {
    "material": lambda job, st: material_stage(job.design, st),
    "elements": lambda job, st: elements_stage(job.design, st, job.material),
    "modes": lambda job, st: modes_stage(job.design, st),
    "modal": lambda job, st: modal_stage(job.design, st, job.modes),
    "resonance": lambda job, st: resonance_stage(job.design, st, job.modes, job.modal),
    "mms": lambda job, st: mms_stage(job.design, st, job.modal, job.resonance, job.modes),
    "response": lambda job, st: response_stage(job.design, st, job.modal, job.mms, job.modes),
    "time_response": lambda job, st: time_response_stage(job.design, st, job.modes),
}

#: The stage each stage cannot run without.
NEEDS: dict[str, str | None] = {"material": None, "elements": None, "modes": None, "modal": "modes",
                                "resonance": "modes", "mms": "modal", "response": "mms", "time_response": "modes"}


def run_main_job(design: Design, settings: AnalysisSettings | None = None, *,
                 progress: Progress | None = None) -> MainJobResult:
    """Run every stage of the main job on ``design`` (default settings: the full ones).

    ``progress`` (a :class:`motorlink.progress.Progress`) gets one start/done per stage.
    """
    st = settings if settings is not None else AnalysisSettings()
    job = MainJobResult(design, st)
    t_all = time.perf_counter()
    for name, title in STAGES:
        if progress is not None:
            progress.start(title)
        t0 = time.perf_counter()
        need = NEEDS.get(name)
        result, rec = None, StageRecord(name, title)
        if need and not job.ran(need):
            rec = replace(rec, reason=f"needs the stage '{need}', which was not computed")
        else:
            try:
                result = STAGE_FUNCTIONS[name](job, st)
            except STAGE_ERRORS as exc:  # a known failure: the stage degrades, the run goes on
                rec = replace(rec, reason=_reason(exc), details=traceback.format_exc(limit=6))
            else:
                summary = getattr(result, "summary", None)
                rec = replace(rec, status=StageStatus.OK, details=summary() if callable(summary) else "")
        rec = replace(rec, seconds=time.perf_counter() - t0)
        changes: dict[str, Any] = {"records": job.records + (rec,)}
        if result is not None:
            changes[name] = result
        job = replace(job, **changes)
        if progress is not None:
            progress.done("ok" if rec.ok else f"not computed: {rec.reason}", rec.seconds)
    return replace(job, seconds=time.perf_counter() - t_all)
