"""The main job's mms stage does not rebuild what the modes stage holds (issue 15, goal 5:
"do not recompute what an earlier stage already holds").

Reference: the same stage run the way it ran before this change (the design analysis builds its
own system with :func:`motorlink.model.build_system`), in the same process; the reuse must give
the same cases and numbers exactly, because it is the same system of the same design.
"""
from __future__ import annotations

import pytest

import motorlink.model as model
from motorlink.analysis.design_modal import paper_resonance_analysis
from motorlink.analysis.main_job.mms import mms_stage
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
