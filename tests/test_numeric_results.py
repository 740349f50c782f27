"""Result objects, options validation, error handling and CLI functions of motorlink.numeric.

The oscillator-file path (SymPy -> CasADi) is checked against the hand-written CasADi Duffing
example: two independent constructions of the same equations.
"""
import json

import numpy as np
import pytest

import motorlink.numeric as mn
from motorlink.cli.commands.numeric import backbone_command, frc_command
from motorlink.errors import ConvergenceError, DesignError


@pytest.fixture(scope="module")
def frc():
    return mn.frequency_response(mn.duffing_example(), "Omega", (0.5, 1.6))


@pytest.mark.parametrize(
    "cls, kwargs, match",
    [
        (mn.CollocationOptions, {"intervals": 1}, "intervals"),
        (mn.CollocationOptions, {"degree": 0}, "degree"),
        (mn.CollocationOptions, {"scheme": "chebyshev"}, "scheme"),
        (mn.HarmonicBalanceOptions, {"harmonics": 0}, "harmonics"),
        (mn.HarmonicBalanceOptions, {"harmonics": 5, "samples": 4}, "samples"),
        (mn.ContinuationOptions, {"step": 1.0, "max_step": 0.1}, "step"),
        (mn.ContinuationOptions, {"direction": 0}, "direction"),
        (mn.ContinuationOptions, {"tolerance": 0.5}, "tolerance"),
        (mn.ShootingOptions, {"abstol": -1.0}, "abstol"),
    ],
)
def test_options_validation(cls, kwargs, match):
    with pytest.raises(DesignError, match=match):
        cls(**kwargs)


def test_problem_validation():
    pr = mn.duffing_example()
    with pytest.raises(DesignError, match="not a parameter"):
        pr.with_params(omega=1.0)
    with pytest.raises(DesignError, match="must be > 0"):
        pr.period(pr.param_vector({"Omega": 0.0}))
    with pytest.raises(DesignError, match="frequency"):
        mn.PeriodicProblem(pr.rhs, 2, pr.param_names, pr.params, frequency="W")
    with pytest.raises(DesignError, match="method"):
        mn.frequency_response(pr, "Omega", (0.5, 1.0), method="galerkin")
    with pytest.raises(DesignError, match="lam_range"):
        mn.frequency_response(pr, "Omega", (0.5, 0.5))


def test_summary_frame_plot_and_save_load(frc, tmp_path):
    s = str(frc)
    assert "fold" in s and "peak" in s
    df = frc.to_frame()
    assert {"Omega", "q_first_harmonic", "q_peak_to_peak", "stable", "special"} <= set(df.columns)
    assert len(df) == len(frc) and (df["special"] == "fold").sum() == 2
    out = frc.plot(tmp_path / "frc")
    assert (tmp_path / "frc.png").exists() and (tmp_path / "frc.pdf").exists()
    p = frc.save(tmp_path / "frc.npz")
    back = mn.FrequencyResponse.load(p)
    np.testing.assert_array_equal(back.parameter, frc.parameter)
    np.testing.assert_array_equal(back.first_harmonic, frc.first_harmonic)
    assert [s.kind for s in back.special_points] == [s.kind for s in frc.special_points]
    assert back.stable.dtype == bool


def test_orbit_results(frc, tmp_path):
    orb = frc.orbit(10)
    assert "PeriodicOrbit" in orb.summary() and orb.stable
    assert list(orb.to_frame().columns) == ["t", "q", "q_dot"]
    orb.plot(tmp_path / "orbit.png")
    back = mn.PeriodicOrbit.load(orb.save(tmp_path / "orbit"))
    np.testing.assert_array_equal(back.x, orb.x)
    assert back.period == orb.period
    # first harmonic from the stored samples (FFT) agrees with the quadrature amplitude
    assert abs(orb.harmonics(2)[1, 0]) == pytest.approx(orb.first_harmonic[0], rel=1e-6)
    tr = mn.simulate(mn.duffing_example(), (0, 50), samples=501)
    tr.plot(tmp_path / "tr.png")
    back = mn.TimeResponse.load(tr.save(tmp_path / "tr"))
    np.testing.assert_array_equal(back.x, tr.x)


def test_failed_continuation_keeps_partial_branch():
    pr = mn.duffing_example()
    o = mn.ContinuationOptions(step=0.05, max_step=0.3, min_step=0.04, max_iterations=2,
                                predictor="tangent")  # too few iterations for the Euler predictor
    res = mn.frequency_response(pr, "Omega", (0.5, 1.6), options=o)
    assert res.status == "failed" and "step below minimum" in res.message and len(res) >= 1
    with pytest.raises(ConvergenceError) as ei:
        mn.frequency_response(pr, "Omega", (0.5, 1.6), options=o, raise_on_failure=True)
    err = ei.value
    assert isinstance(err.partial, mn.FrequencyResponse) and len(err.partial) >= 1
    assert err.parameter == pytest.approx(err.partial.parameter[-1])
    assert err.residual is not None and np.isfinite(err.residual) and "step below minimum" in str(err)


def test_solver_registry():
    assert mn.list_solvers() == ["collocation", "harmonic_balance", "shooting"]


DUFFING_TOML = """
[system]
coordinates = ["q"]
equations = ["q'' + c*q' + k*q + alpha*q**3 = F*cos(Omega*t)"]

[parameters]
c = 0.05
k = 1.0
alpha = 0.1
F = 0.18
Omega = 0.5
"""


def test_cli_frc_from_oscillator_file(tmp_path, frc):
    path = tmp_path / "duffing.toml"
    path.write_text(DUFFING_TOML)
    out = frc_command(str(path), "Omega", "0.5:1.6", as_json=True, plot=str(tmp_path / "cli"))
    d = json.loads(out)
    folds = sorted(s["parameter"] for s in d["special_points"] if s["kind"] == "fold")
    np.testing.assert_allclose(folds, sorted(s.parameter for s in frc.folds), atol=1e-9)
    assert (tmp_path / "cli.png").exists()
    txt = frc_command(str(path), "Omega", "0.5:1.6", harmonics=7)
    assert "harmonic_balance" in txt and "fold" in txt
    with pytest.raises(DesignError, match="range"):
        frc_command(str(path), "Omega", "0.5-1.6")
    with pytest.raises(DesignError, match="collocation"):
        frc_command(str(path), "Omega", "0.5:1.6", collocation="20")
    with pytest.raises(DesignError, match="not a parameter"):
        frc_command(str(path), "omega", "0.5:1.6")


def test_cli_backbone():
    d = json.loads(backbone_command("duffing", amplitude=2.0, as_json=True))
    assert d["linear_frequency"] == pytest.approx(1.0)
    assert max(a[0] for a in d["first_harmonic"]) == pytest.approx(2.0, abs=1e-8)


def test_orbit_harmonics_phase_convention():
    """x(t) ~ Re sum c_k exp(i k w t): for the linear oscillator c_1 = X exp(-i phi) with the textbook
    X = F / sqrt((1 - W^2)^2 + (c W)^2), phi = atan2(c W, 1 - W^2)."""
    c, F, W = 0.05, 0.18, 0.5
    o = mn.solve_orbit(mn.duffing_example(damping=c, alpha=0.0, force=F, Omega=W))
    X = F / np.hypot(1 - W**2, c * W)
    phi = np.arctan2(c * W, 1 - W**2)
    assert o.harmonics(1)[1, 0] == pytest.approx(X * np.exp(-1j * phi), abs=1e-8)
    assert o.first_harmonic[0] == pytest.approx(X, rel=1e-10)


def test_continuation_in_forcing_amplitude():
    """Any parameter can be continued: the branch in F at Omega = 0.9 ends at the orbit solved directly."""
    pr = mn.duffing_example(Omega=0.9)
    br = mn.frequency_response(pr, "F", (0.01, 0.18))
    assert br.parameter_name == "F" and br.parameter[-1] == pytest.approx(0.18, abs=1e-10)
    direct = mn.solve_orbit(pr)
    assert br.first_harmonic[-1, 0] == pytest.approx(direct.first_harmonic[0], abs=1e-9)


def test_hermite_and_tangent_predictors_give_the_same_branch():
    """The predictor only changes where each corrector starts: the converged folds must agree to
    the corrector tolerance, and the branch ends exactly on the range bound."""
    pr = mn.duffing_example()
    folds = {}
    for predictor in ("tangent", "hermite"):
        res = mn.frequency_response(pr, "Omega", (0.5, 1.6), options=mn.ContinuationOptions(predictor=predictor))
        assert res.status == "success"
        folds[predictor] = sorted(s.parameter for s in res.special_points if s.kind == "fold")
        assert res.parameter[-1] == 1.6 and res.parameter[0] == 0.5
    assert len(folds["hermite"]) == 2
    np.testing.assert_allclose(folds["hermite"], folds["tangent"], rtol=0, atol=1e-9)
