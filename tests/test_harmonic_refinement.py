"""The main job computes a harmonic-balance curve again with more harmonics when it fails its own
refined accuracy check (``AnalysisSettings.harmonic_refinements``; docs/assumptions.md).

On the paper's design the curves of the quick run (H = 14) fail the check against H = 28 by a
factor 2-3 (about 2e-4 against the tolerance 1e-4); with 1.5 times the harmonics they pass.  The
reference is harmonic convergence itself: the refined curve's peak lies within the coarse curve's
error estimate of the coarse peak, and its own estimate is below the tolerance.
"""
from __future__ import annotations

import warnings

import numpy as np
import pytest

import motorlink.analysis.main_job.response as response
from motorlink.analysis.main_job.settings import AnalysisSettings
from motorlink.errors import ConvergenceError, DesignError
from motorlink.numeric.continuation import AccuracyWarning


@pytest.fixture(scope="module")
def job(paper_quick_analysis):
    return paper_quick_analysis.job  # one quick run of the session (tests/conftest.py)


def _case(job):
    return next(c for c in job.response.cases if c.numeric_pfr is not None)


def _run(job, refinements):
    notes: list[str] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = response._harmonic_balance(job.design, _case(job), job.modal.modal, notes,
                                         coefficients=job.mms.analysis.coefficients, refinements=refinements)
    return out, notes, [w for w in caught if issubclass(w.category, AccuracyWarning)]


def test_a_curve_that_fails_its_check_is_computed_again_with_more_harmonics(job):
    coarse = _case(job).numeric  # the quick run keeps its first curve (harmonic_refinements = 0)
    assert coarse.status == "inaccurate" and coarse.discretization.H == 14  # the premise of this test
    out, notes, caught = _run(job, refinements=1)
    fine = out["numeric"]
    assert fine.discretization.H == 21 and fine.status == "success"
    assert fine.accuracy["estimate"] <= fine.options.error_tolerance
    assert any("computed again with H = 21" in n for n in notes)
    assert not caught  # the warning of the refused curve does not reach the user
    assert out["numeric_source"].endswith("H = 21)")
    # convergence in H: the refined peak lies within the coarse estimate of the coarse peak
    a_c, a_f = float(np.max(coarse.first_harmonic)), float(np.max(fine.first_harmonic))
    assert abs(a_f - a_c) <= coarse.accuracy["estimate"] * a_f


def test_without_refinements_the_check_is_reported(job):
    out, notes, caught = _run(job, refinements=0)
    assert out["numeric"].status == "inaccurate" and out["numeric"].discretization.H == 14
    assert caught and "error estimate" in str(caught[0].message)
    assert not any("computed again" in n for n in notes)


def test_a_refinement_that_fails_keeps_the_curve_it_has(job, monkeypatch):
    real = response.paper_frequency_response

    def refined_fails(*args, harmonics=None, **kwargs):
        if harmonics is not None:
            raise ConvergenceError("continuation gave 2 points", reason="test")
        return real(*args, harmonics=harmonics, **kwargs)

    monkeypatch.setattr(response, "paper_frequency_response", refined_fails)
    out, notes, caught = _run(job, refinements=2)
    assert out["numeric"].discretization.H == 14 and out["numeric"].status == "inaccurate"
    assert any("with H = 21 not computed" in n and "fewer harmonics is kept" in n for n in notes)
    assert caught  # the kept curve is inaccurate: its warning is shown


@pytest.mark.parametrize("value", [-1, 6, 1.5, True])
def test_harmonic_refinements_out_of_range_is_refused(value):
    with pytest.raises(DesignError, match=r"settings.harmonic_refinements = .*: must be an integer in \[0, 5\]"):
        AnalysisSettings(harmonic_refinements=value)


def test_the_quick_run_does_not_refine_and_the_full_run_does():
    assert AnalysisSettings.quick().harmonic_refinements == 0
    assert AnalysisSettings.full().harmonic_refinements == 2
