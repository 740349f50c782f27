"""Numeric results never claim success when they are wrong (issue 12, section 2).

Every branch carries per-point error estimates and a refined-discretisation check; a branch above
the tolerance, one that does not cover the requested range, a non-positive excitation frequency
and non-finite residuals are all reported as such.
"""
from __future__ import annotations

import json
import warnings

import casadi as ca
import numpy as np
import pytest

import motorlink.numeric as mn
from motorlink.cli import main
from motorlink.errors import ConvergenceError, DesignError, NonFiniteError
from motorlink.cli.commands.numeric import frc_command
from motorlink.numeric.continuation import AccuracyWarning

PRIMARY = """[system]
coordinates = ["u"]
equations = ["{eq} = 0"]

[parameters]
w0 = 1.0
mu = 0.1
alpha = {alpha}
F = 0.25
eps = 0.1
Omega = 1.0
"""


def _oscillator(tmp_path, eq="u'' + w0**2*u + eps*(2*mu*u' + alpha*u**3 - F*cos(Omega*t))", alpha=1.0):
    path = tmp_path / "osc.toml"
    path.write_text(PRIMARY.format(eq=eq, alpha=alpha))
    return str(path)


def test_coarse_collocation_is_not_success(capsys):
    """`frc duffing --collocation 2,1` used to report success with a 1e-33 peak (the midpoint rule
    on two intervals samples the forcing at its zeros).  The refined check finds the error."""
    with pytest.warns(AccuracyWarning, match="error estimate"):
        frc = mn.frequency_response(mn.duffing_example(), "Omega", (0.5, 1.6),
                                    collocation=mn.CollocationOptions(intervals=2, degree=1))
    assert frc.status == "inaccurate" and not frc.success
    assert frc.error_estimate > frc.options.error_tolerance
    # the CLI prints the result (JSON says so) and exits 1
    rc = main(["frc", "duffing", "--parameter", "Omega", "--range", "0.5:1.6", "--collocation", "2,1", "--json"])
    out, err = capsys.readouterr()
    d = json.loads(out)
    assert rc == 1 and d["status"] == "inaccurate" and d["success"] is False
    assert d["error_estimate"] > d["error_tolerance"] == pytest.approx(1e-4)
    assert "inaccurate" in err


def test_error_estimate_matches_the_true_error():
    """The refined-mesh estimate of a coarse collocation (N=8, d=2) agrees with its true error,
    measured against an independent method: harmonic balance with H = 21 (converged to ~1e-12 for
    this smooth orbit), at the primary-resonance peak of the NLvib Duffing oscillator."""
    pr = mn.duffing_example()
    opts = mn.ContinuationOptions(error_tolerance=0.5)
    frc = mn.frequency_response(pr, "Omega", (1.0, 1.3), collocation=mn.CollocationOptions(intervals=8, degree=2),
                                options=opts)
    i = int(np.argmax(frc.first_harmonic[:, 0]))
    Om = float(frc.parameter[i])
    ref = mn.solve_orbit(pr, method="harmonic_balance", params={"Omega": Om},
                         harmonic_balance=mn.HarmonicBalanceOptions(harmonics=21), guess=frc.orbit(i))
    orb = frc.orbit(i)
    # the estimate's measure: amplitudes, peak-to-peak and harmonics 0..3 of all states, relative
    true = max(np.max(np.abs(orb.first_harmonic - ref.first_harmonic)) / np.max(ref.first_harmonic),
               np.max(np.abs(orb.peak_to_peak - ref.peak_to_peak)) / np.max(ref.peak_to_peak),
               np.max(np.abs(orb.harmonics(3) - ref.harmonics(3))) / np.max(np.abs(ref.harmonics(3))))
    est = dict(frc.accuracy["points"])[Om]
    assert 1e-6 < true < 0.1
    # the 2N mesh is >= 2^3 times more accurate, so the difference is 7/8 .. 1 of the error
    assert true / 2 < est < true * 2, (est, true)
    assert np.all(frc.error_estimates > 0) and np.all(np.isfinite(frc.error_estimates))


def test_default_discretisations_are_checked_and_accurate():
    pr = mn.duffing_example()
    for kw in ({}, {"method": "harmonic_balance"}):
        frc = mn.frequency_response(pr, "Omega", (0.5, 1.6), **kw)
        assert frc.status == "success" and frc.stop_reason == "reached_end"
        assert frc.error_estimate < 1e-4 and len(frc.accuracy["points"]) >= 3
        assert frc.covered_range == pytest.approx((0.5, 1.6), abs=1e-12)
        assert frc.error_estimates.shape == (len(frc),)


def test_softening_branch_that_turns_back_is_incomplete(tmp_path, capsys):
    """A softening Duffing bends left: from 0.5 the branch folds and leaves through 0.5 again; it
    covers 0.5 .. fold only, which the result and the exit code say."""
    with pytest.warns(AccuracyWarning, match="turned back"):
        frc = mn.frequency_response(mn.duffing_example(alpha=-0.1), "Omega", (0.5, 1.6))
    assert frc.status == "incomplete" and frc.stop_reason == "turned_back"
    fold = max(s.parameter for s in frc.folds)
    assert frc.covered_range[0] == pytest.approx(0.5) and frc.covered_range[1] == pytest.approx(fold, abs=1e-9)
    assert frc.covered_range[1] < 1.0 and frc.requested_range == (0.5, 1.6)
    assert "covered Omega 0.5 .. " in frc.message
    path = _oscillator(tmp_path, alpha=-3.0)
    rc = main(["frc", path, "--parameter", "Omega", "--range", "0.9:1.4", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 1 and d["status"] == "incomplete" and d["stop_reason"] == "turned_back"
    assert d["covered_range"][1] < 1.4


def test_closed_loop_is_reported():
    """x' = x^2 + lam^2 - 1 has the constant periodic orbits x^2 + lam^2 = 1: a closed circle
    with folds at lam = +-1 exactly (closed form)."""
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 1), ca.SX.sym("p", 2)
    rhs = ca.Function("rhs", [t, x, p], [x**2 + p[0] ** 2 - 1 + 0 * ca.cos(p[1] * t)], ["t", "x", "p"], ["xdot"])
    pr = mn.PeriodicProblem(rhs, 1, ("lam", "Omega"), {"lam": -0.5, "Omega": 1.0}, "Omega")
    d = mn.make_discretization(pr, "lam", method="harmonic_balance")
    w0 = d.initial_guess(-0.5, (np.array([0.0, 1.0]), np.full((2, 1), -np.sqrt(0.75))))
    with pytest.warns(AccuracyWarning, match="closed a loop"):
        frc = mn.continue_branch(d, w0, lam_range=(-2.0, 2.0), target=2.0)
    assert frc.status == "incomplete" and frc.stop_reason == "closed_loop"
    assert sorted(s.parameter for s in frc.folds) == pytest.approx([-1.0, 1.0], abs=1e-8)
    assert frc.covered_range == pytest.approx((-1.0, 1.0), abs=1e-8)


@pytest.mark.parametrize("rng", ["-0.5:1.6", "0:1.6", "1.6:-0.1"])
def test_non_positive_frequency_range_is_refused(rng, capsys):
    with pytest.raises(DesignError, match=r"excitation frequency Omega .* is not > 0"):
        mn.frequency_response(mn.duffing_example(), "Omega", tuple(float(v) for v in rng.split(":")))
    assert main(["frc", "duffing", "--parameter", "Omega", f"--range={rng}"]) == 1
    assert "is not > 0" in capsys.readouterr().err


def test_non_positive_frequency_of_a_fixed_parameter_is_refused():
    with pytest.raises(DesignError, match=r"Omega = -1.0: must be > 0"):
        mn.frequency_response(mn.duffing_example(), "F", (0.1, 0.2), params={"Omega": -1.0})
    with pytest.raises(DesignError, match=r"Omega = 0.0: must be > 0"):
        mn.solve_orbit(mn.duffing_example(), params={"Omega": 0.0})


@pytest.mark.parametrize("method", ["collocation", "harmonic_balance"])
@pytest.mark.parametrize("eq, term", [
    ("u'' + w0**2*u + eps*(2*mu*u' + alpha/u - F*cos(Omega*t))", "alpha*eps/u"),
    ("u''*u + w0**2*u + eps*(2*mu*u' + alpha*u**3 - F*cos(Omega*t))", "/u"),
])
def test_non_finite_residual_names_term_and_state(tmp_path, capsys, method, eq, term):
    """alpha/u and u''*u are singular at u = 0 (the zero start of the branch): a clear error that
    names the equation, the term and the state values, not a CasADi assertion."""
    path = _oscillator(tmp_path, eq=eq)
    harmonics = ["--harmonics", "3"] if method == "harmonic_balance" else []
    rc = main(["frc", path, "--parameter", "Omega", "--range", "0.8:1.2", *harmonics])
    err = capsys.readouterr().err
    assert rc == 1 and "internal error" not in err and "Assertion" not in err
    assert "not finite" in err and "u = 0" in err and term in err
    with pytest.raises(NonFiniteError) as exc:
        frc_command(path, "Omega", "0.8:1.2", harmonics=3 if harmonics else None)
    assert exc.value.state == "u_dot" and term in exc.value.term


def test_strict_frc_command_prints_and_raises(capsys):
    with pytest.raises(ConvergenceError, match="status inaccurate"):
        frc_command("duffing", "Omega", "0.5:1.6", collocation="2,1")
    assert "status inaccurate" in capsys.readouterr().out
    with warnings.catch_warnings():
        warnings.simplefilter("error", AccuracyWarning)
        out = frc_command("duffing", "Omega", "0.5:1.6", collocation="2,1", strict=False)
    assert "status inaccurate" in out


def test_rhs_many_in_chunks_equals_the_right_hand_side_sample_by_sample():
    """``rhs_many`` runs a fixed-width map over chunks (the last one padded): every sample equals a
    direct evaluation of the problem's right-hand side, for sample counts below, at and across the
    map width (reference: CasADi's ``problem.rhs`` called once per sample)."""
    from motorlink.numeric import base

    rng = np.random.default_rng(15)
    pr = mn.duffing_example()
    disc = mn.make_discretization(pr, "Omega", method="harmonic_balance")
    p = disc.full_params(np.append(np.zeros(disc.n), 1.1))
    for m in (1, 7, base.RHS_MAP_WIDTH, 2 * base.RHS_MAP_WIDTH + 3):
        t = rng.uniform(0, 10, m)
        X = rng.normal(size=(m, disc.nx))
        P = np.tile(p, (m, 1))
        got = disc.rhs_many(t, X, P)
        ref = np.array([np.asarray(pr.rhs(t[i], X[i], p)).ravel() for i in range(m)])
        assert got.shape == (m, disc.nx)
        np.testing.assert_allclose(got, ref, rtol=1e-15, atol=1e-15)


@pytest.mark.parametrize("parameter, harmonics, subharmonic", [
    ("Omega", 5, 1), ("Omega", 28, 1), ("F", 5, 1), ("Omega", 5, 3), ("alpha", 7, 2)])
def test_harmonic_balance_parameter_derivative_equals_automatic_differentiation(parameter, harmonics, subharmonic):
    """dR/dlam of harmonic balance, assembled from the mapped derivative of f (the continuation
    parameter enters through the frequency, the sample times and f's parameters), equals CasADi's
    AD of the whole residual (the reference: what was used before) in value and sparsity, for the
    frequency, a forcing amplitude and a stiffness, with and without a sub-harmonic period."""
    pr = mn.duffing_example().with_subharmonic(subharmonic)
    d = mn.make_discretization(pr, parameter, method="harmonic_balance",
                               harmonic_balance=mn.HarmonicBalanceOptions(harmonics=harmonics))
    n = d.n
    w, p, aux = ca.SX.sym("w", n + 1), ca.SX.sym("p", d.p_base.size), ca.SX.sym("aux", d.aux_size)
    R = d._residual(w[:n], w[n], d._params_sym(w[n], p), aux)
    ad, mine = ca.jacobian(R, w[n]), d._parameter_derivative(w, p)
    assert mine.sparsity() == ad.sparsity()
    F = ca.Function("F", [w, p], [ca.densify(ad), ca.densify(mine)])
    wv = np.random.default_rng(3).normal(size=n + 1)
    wv[-1] = 1.1
    a, b = (np.asarray(v).ravel() for v in F(wv, d.p_base))
    assert np.max(np.abs(a)) > 0
    np.testing.assert_allclose(b, a, rtol=0, atol=1e-14 * np.max(np.abs(a)))
