"""The main job as typed stages (analysis/main_job/): settings, statuses, frozen stage results,
degradation only on known failures, the paper's data read from the design, values pinned.

The values pinned here come from docs/validation.md (their independent references are there):
the Chamis E_x = 53.04 GPa and G_xz = 10.10 GPa of the 1-links braid, the rule-of-mixtures density
0.6 * 1760 + 0.4 * 1360 = 1600 kg/m^3, the coupled first frequency 31.67 Hz at crank angle 0 and
25.7-33.5 Hz over the cycle (validation: "coupled 31.67 ... 25.72 Hz (over the cycle 25.7-33.5 Hz)"),
modes 1-3 of the frozen modal equations 31.67, 38.32, 78.06 Hz.
"""
from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from dataclasses import replace

import numpy as np
import pytest

from motorlink.analysis import main_job as MJ
from motorlink.analysis.main_job import AnalysisSettings, StageRecord, StageStatus
from motorlink.analysis.main_job.job import STAGE_FUNCTIONS
from motorlink.design import load_design
from motorlink.design.io import design_from_dict
from motorlink.design.presets import preset_text
from motorlink.errors import ConvergenceError, DesignError
from motorlink.reports import analyze as A


@pytest.fixture(scope="module")
def quick(paper_quick_analysis):
    return paper_quick_analysis  # one quick run of the session (tests/conftest.py)


# ------------------------------------------------------------------------------ settings
def test_settings_defaults_and_quick():
    full, quick = AnalysisSettings(), AnalysisSettings.quick()
    assert AnalysisSettings.full() == full
    assert (full.angle_step_deg, full.extra_cases, full.time_periods, full.time_samples_per_period) == (5.0, 4, 10.0, 1000)
    assert (quick.angle_step_deg, quick.extra_cases, quick.time_periods, quick.time_samples_per_period) == (30.0, 1, 2.0, 250)
    assert quick.to_dict() == {"crank_angle_step_deg": 30.0, "modes_checked": 3, "frc_points": 80,
                               "time_response_crank_periods": 2.0, "harmonic_refinements": 0}
    with pytest.raises(dataclasses.FrozenInstanceError):
        full.angle_step_deg = 10.0  # type: ignore[misc]


@pytest.mark.parametrize("field, value, message", [
    ("angle_step_deg", 0.0, r"settings.angle_step_deg = 0.0: must be a number in \(0, 90\]"),
    ("angle_step_deg", 120.0, "angle_step_deg = 120.0"),
    ("angle_step_deg", math.nan, "angle_step_deg = nan"),
    ("sweep_modes", 0, r"settings.sweep_modes = 0: must be an integer in \[1, 50\]"),
    ("sweep_modes", 2.5, "sweep_modes = 2.5: must be an integer"),
    ("check_modes", True, "check_modes = True: must be an integer"),
    ("frc_points", 5, "frc_points = 5"),
    ("extra_cases", -1, "extra_cases = -1"),
    ("time_periods", 0, "time_periods = 0"),
    ("time_samples_per_period", "250", "time_samples_per_period = '250'"),
])
def test_settings_refuse_bad_values_naming_the_field(field, value, message):
    with pytest.raises(DesignError, match=message):
        AnalysisSettings(**{field: value})


def test_settings_check_modes_within_the_swept_modes():
    with pytest.raises(DesignError, match="check_modes = 6: must not exceed sweep_modes = 5"):
        AnalysisSettings(check_modes=6)


def test_run_analysis_refuses_settings_of_another_type(tmp_path):
    with pytest.raises(DesignError, match="settings"):
        A.run_analysis("paper-1links", tmp_path / "x", settings={"angle_step_deg": 30})


# ------------------------------------------------------------------------------ statuses and records
def test_stage_status_and_record():
    assert StageStatus.OK.value == "ok" and StageStatus.NOT_COMPUTED.value == "not computed"
    rec = StageRecord("modes", "natural frequencies", StageStatus.OK, 1.23456)
    assert rec.ok and rec.to_dict() == {"title": "natural frequencies", "status": "ok", "seconds": 1.2346}
    bad = StageRecord("modes", "natural frequencies", reason="ConvergenceError: no")
    assert not bad.ok and bad.status is StageStatus.NOT_COMPUTED
    assert bad.to_dict()["reason"] == "ConvergenceError: no" and "not computed: ConvergenceError" in bad.summary()
    with pytest.raises(dataclasses.FrozenInstanceError):
        rec.status = StageStatus.NOT_COMPUTED  # type: ignore[misc]


def test_every_stage_result_is_frozen_and_typed(quick):
    job = quick.job
    assert isinstance(job, MJ.MainJobResult) and job.ok
    kinds = {"material": MJ.MaterialStage, "elements": MJ.ElementsStage, "modes": MJ.ModesStage,
             "modal": MJ.ModalStage, "resonance": MJ.ResonanceStage, "mms": MJ.MmsStage,
             "response": MJ.ResponseStage, "time_response": MJ.TimeResponseStage}
    assert [n for n, _ in MJ.STAGES] == list(kinds)
    for name, cls in kinds.items():
        stage = getattr(job, name)
        assert isinstance(stage, cls), name
        assert dataclasses.is_dataclass(stage) and stage.__dataclass_params__.frozen, name
        assert isinstance(stage.summary(), str) and stage.summary(), name
        assert job.stage(name).details == stage.summary()
    for case in job.cases:
        assert isinstance(case, MJ.ResonanceCaseResult) and case.__dataclass_params__.frozen
    with pytest.raises(dataclasses.FrozenInstanceError):
        job.material = None  # type: ignore[misc]
    with pytest.raises(KeyError, match="no such stage"):
        job.stage("nope")


# ------------------------------------------------------------------------------ pinned values
def test_material_values_are_the_chamis_ones(quick):
    m = quick.material.to_dict()
    for link in ("crank", "coupler", "rocker"):
        assert m[link]["E_x_gpa"] == pytest.approx(53.04, abs=0.005)  # docs/validation.md, Chamis
        assert m[link]["G_xz_gpa"] == pytest.approx(10.10, abs=0.005)
        assert m[link]["density_kg_m3"] == pytest.approx(0.6 * 1760 + 0.4 * 1360, rel=1e-12)
    assert quick.material.figure_links == ("crank",)  # one material, one figure
    assert quick.material.summary().startswith("crank E_x = 53.04 GPa")


def test_frequencies_and_modal_values(quick):
    f = quick.modes.to_dict()["frequencies_hz"]["with_motor"]["mode1"]
    assert f["at_0_deg"] == pytest.approx(31.67, abs=0.005)  # docs/validation.md, coupled rotor-linkage
    assert f["min"] == pytest.approx(25.72, abs=0.01) and f["max"] == pytest.approx(33.50, abs=0.01)
    np.testing.assert_allclose(quick.modal.modal.frequencies_hz, [31.67, 38.32, 78.06], atol=0.006)
    frame = quick.modes.to_frame()
    assert frame["f1_hz"].min() == pytest.approx(f["min"], rel=1e-12)


def test_time_response_peaks_at_the_crank_frequency(quick):
    tr = quick.time_response
    bin_hz = tr.freq[1] - tr.freq[0]
    assert abs(tr.largest_peak_hz - 4.8) <= bin_hz  # the k = 1 harmonic of F0D is the largest (Eq. 32)
    assert tr.t_end == pytest.approx(2 / 4.8, rel=1e-12)  # two crank periods at 288 rpm
    assert len(tr.to_frame()) == len(tr.t)


def test_paper_cases_come_from_the_design(quick):
    assert quick.resonance.paper_cases == ("10*Omega1 - omega1", "Omega0 - Omega1 - omega1")
    origins = {c.expression: c.origin for c in quick.cases}
    assert origins["10*Omega1 - omega1"].startswith("paper") and origins["Omega0 - Omega1 - omega1"].startswith("paper")
    d = json.loads((quick.out_dir / "summary.json").read_text())
    assert d["paper_frequencies_hz"] == [47.0, 153.0, 269.0] and d["paper_cases"] == list(quick.resonance.paper_cases)
    assert d["stages"]["modes"]["status"] == "ok"


# ------------------------------------------------------------------------------ degradation
def test_a_copy_named_like_the_paper_gets_no_paper_data_in_the_report(tmp_path, monkeypatch):
    raw = tomllib.loads(preset_text("paper-1links"))
    del raw["paper"]
    raw["name"] = "my-1links-copy"
    d = design_from_dict(raw)

    def skip(job, st):
        raise ConvergenceError("not run in this test")

    for name in ("elements", "modes", "time_response"):
        monkeypatch.setitem(STAGE_FUNCTIONS, name, skip)
    result = A.run_analysis(d, tmp_path / "out", quick=True, pdf=False, progress=False)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert "paper_frequencies_hz" not in summary and "paper_cases" not in summary
    assert result.paper is None
    tex = (tmp_path / "out" / "report.tex").read_text()
    assert "not one of the paper's examples" in tex


def test_a_bug_in_a_stage_is_not_hidden(tmp_path, monkeypatch):
    def bug(job, st):
        raise TypeError("a plain bug")

    monkeypatch.setitem(STAGE_FUNCTIONS, "material", bug)
    with pytest.raises(TypeError, match="a plain bug"):
        A.run_analysis("paper-1links", tmp_path / "out", quick=True, pdf=False, progress=False)


def test_a_stage_reads_the_earlier_results_and_needs_them():
    assert MJ.job.NEEDS["response"] == "mms" and MJ.job.NEEDS["mms"] == "modal"
    d = replace(load_design("paper-1links"), name="x")
    job = MJ.MainJobResult(d, AnalysisSettings.quick())
    assert job.cases == () and not job.ran("modes") and not job.ok
