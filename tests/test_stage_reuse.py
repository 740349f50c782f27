"""The main job's mms and time-response stages do not rebuild the system the modes stage holds
(issue 15, goal 5: "do not recompute what an earlier stage already holds").

Reference: the same stage run the way it ran before this change (building its own system with
:func:`motorlink.model.build_system`), in the same process; the reuse must give the same cases,
numbers and records exactly, because it is the same system of the same design.
"""
from __future__ import annotations

import pytest

import motorlink.model as model
from motorlink.analysis.design_modal import paper_resonance_analysis
from motorlink.analysis.design_response import paper_frequency_response, simulate_design
from motorlink.analysis.main_job.mms import mms_stage
from motorlink.analysis.main_job.time_response import time_response_stage
from motorlink.errors import DesignError


@pytest.fixture(scope="module")
def job(paper_quick_analysis):
    return paper_quick_analysis.job  # one quick run of the session (tests/conftest.py)


def _numbers(stage):
    return [(c.expression, str(c.relation), None if c.paper is None else
             (tuple(c.paper.nominal_detuning), c.paper.excited, str(c.paper.peak), c.paper.force_scale))
            for c in stage.cases]


def test_the_design_analysis_uses_the_modes_stage_system(job, monkeypatch):
    """With the modes stage given, build_system is never called, and the cases are those of the
    stage that built its own system."""
    rebuilt = mms_stage(job.design, job.settings, job.modal, job.resonance)  # builds its own system

    def no_build(*args, **kwargs):
        raise AssertionError("the mms stage built the system again")

    monkeypatch.setattr(model, "build_system", no_build)
    reused = mms_stage(job.design, job.settings, job.modal, job.resonance, job.modes)
    assert reused.analysis is not None and reused.source.startswith("numbers:")
    assert _numbers(reused) == _numbers(rebuilt)
    assert any(c.paper is not None and c.paper.peak for c in reused.cases)  # the comparison has numbers in it


def test_a_system_of_the_other_motor_option_is_refused(job):
    """A system built without the motor cannot stand in for one with it (the error names both)."""
    other = job.modes.systems["without_motor"]
    with pytest.raises(DesignError, match="include_motor"):
        paper_resonance_analysis(job.design, include_motor=True, system=other)


def test_the_time_response_uses_the_modes_stage_system(job, monkeypatch):
    """The record integrated on the modes stage's system equals the one on a freshly built system."""
    settings = job.settings
    rebuilt = time_response_stage(job.design, settings)

    def no_build(*args, **kwargs):
        raise AssertionError("the time-response stage built the system again")

    monkeypatch.setattr(model, "build_system", no_build)
    reused = time_response_stage(job.design, settings, job.modes)
    assert reused.w.size > 100 and abs(reused.w).max() > 0
    assert (reused.t == rebuilt.t).all() and (reused.w == rebuilt.w).all()
    assert reused.to_dict() == rebuilt.to_dict()


def test_simulate_refuses_a_system_of_the_other_motor_option(job):
    with pytest.raises(DesignError, match="include_motor"):
        simulate_design(job.design, duration=0.05, include_motor=True, system=job.modes.systems["without_motor"])


def test_the_harmonic_balance_uses_the_mms_stage_coefficients(job, monkeypatch):
    """The response stage's continuation on the mms stage's Eq. (36) coefficients gives the
    branch computed from a freshly built system's coefficients."""
    co = job.mms.analysis.coefficients
    case = next(c.paper.case for c in job.response.cases if c.numeric_pfr is not None)
    fresh = paper_frequency_response(job.design, case, modes=tuple(co.modes))

    def no_build(*args, **kwargs):
        raise AssertionError("the harmonic balance built the system again")

    monkeypatch.setattr(model, "build_system", no_build)
    import motorlink.analysis.design_response as dr

    monkeypatch.setattr(dr, "_COEFFICIENTS", type(dr._COEFFICIENTS)())  # no memo to fall back on
    reused = paper_frequency_response(job.design, case, modes=tuple(co.modes), coefficients=co)
    a, b = fresh.numeric, reused.numeric
    assert len(a) == len(b) > 10
    assert (a.parameter == b.parameter).all() and (a.first_harmonic == b.first_harmonic).all()
    assert (a.stable == b.stable).all()
    assert [p.kind for p in a.special_points] == [p.kind for p in b.special_points]
    with pytest.raises(DesignError, match="coefficients.modes"):
        paper_frequency_response(job.design, case, modes=(1,), coefficients=co)
