"""The main job of motorlink (``motorlink analyze``) as typed stages.

Where a design meets the engines for the full analysis: each stage is a function
``<name>_stage(design, settings, earlier results...)`` returning a frozen result with
``to_frame()`` (the table it stands for), ``plot()`` where a figure exists (drawn by
:mod:`motorlink.reports.plotting`) and ``summary()``:

1. :func:`material_stage` — effective braided-composite properties (Section 2.2, Eq. 9-14);
2. :func:`elements_stage` — the symbolic element models and their numbers (Eq. 1-16);
3. :func:`modes_stage` — natural frequencies over the crank cycle (Eq. 17-20, 35);
4. :func:`modal_stage` — the modal equations (Eq. 36) and the magnetic path's lines;
5. :func:`resonance_stage` — the resonance check of Eq. (37), ranked by risk;
6. :func:`mms_stage` — multiple-scales solvability conditions of the main cases;
7. :func:`response_stage` — frequency-response and backbone curves (MMS and harmonic balance);
8. :func:`time_response_stage` — a time response and spectrum of the coupler midpoint (Eq. 34).

:func:`run_main_job` runs them in order into a :class:`MainJobResult`; the report
(:mod:`motorlink.reports.analyze`) writes it.
"""
from __future__ import annotations

from .cases import ResonanceCaseResult
from .job import MainJobResult, run_main_job
from .mms import MmsStage, mms_stage
from .modes import ModalStage, ModesStage, modal_stage, modes_stage
from .resonance import ResonanceStage, resonance_stage
from .response import ResponseStage, response_stage
from .settings import STAGE_ERRORS, STAGES, AnalysisSettings, StageRecord, StageStatus
from .structure import ElementsStage, MaterialStage, elements_stage, material_stage
from .time_response import TimeResponseStage, time_response_stage

__all__ = [
    "AnalysisSettings", "StageStatus", "StageRecord", "STAGES", "STAGE_ERRORS",
    "MainJobResult", "run_main_job", "ResonanceCaseResult",
    "MaterialStage", "ElementsStage", "ModesStage", "ModalStage", "ResonanceStage", "MmsStage", "ResponseStage",
    "TimeResponseStage",
    "material_stage", "elements_stage", "modes_stage", "modal_stage", "resonance_stage", "mms_stage",
    "response_stage", "time_response_stage",
]
