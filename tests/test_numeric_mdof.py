"""Multi-DOF checks: collocation vs harmonic balance vs shooting, HB error estimate vs H, Hill vs
collocation multipliers, second-order assembly, backbone against the exact Duffing period.

References: the three methods against each other (independent discretisations), a hand-written
first-order right-hand side, and the exact period of the undamped Duffing oscillator
T(A) = 4 int_0^{pi/2} dth / sqrt(1 + alpha A^2 (1 + sin^2 th) / 2) (energy integral; Nayfeh &
Mook §4.1.1) evaluated with scipy quad.
"""
import numpy as np
import pytest
from scipy.integrate import quad

import motorlink.numeric as mn


def two_dof(damped=True, forced=True, **kw):
    M = np.diag([1.0, 2.0])
    K = np.array([[2.0, -1.0], [-1.0, 1.5]])
    C = (0.02 * K + 0.01 * M) if damped else np.zeros((2, 2))
    return mn.PeriodicProblem.from_second_order(
        M, C, K, nonlinear=lambda q, v, t, p: [p["kappa"] * q[0] ** 3, 0],
        forcing=[(1.0, [0.1, 0.0], [0.0, 0.05]), (2.0, [0.0, 0.02], [0.0, 0.0])] if forced else [],
        params={"Omega": kw.get("Omega", 0.9), "kappa": 0.3}, frequency="Omega")


def test_from_second_order_matches_hand_written_rhs():
    pr = two_dof()
    rng = np.random.default_rng(1)
    for _ in range(5):
        t = rng.uniform(0, 10)
        x = rng.normal(size=4)
        q, v = x[:2], x[2:]
        Om, ka = 0.9, 0.3
        M = np.diag([1.0, 2.0])
        K = np.array([[2.0, -1.0], [-1.0, 1.5]])
        C = 0.02 * K + 0.01 * M
        F = np.array([0.1 * np.cos(Om * t), 0.05 * np.sin(Om * t) + 0.02 * np.cos(2 * Om * t)])
        acc = np.linalg.solve(M, F - C @ v - K @ q - np.array([ka * q[0] ** 3, 0]))
        got = np.asarray(pr.rhs(t, x, pr.param_vector())).ravel()
        np.testing.assert_allclose(got, np.concatenate([v, acc]), rtol=1e-13, atol=1e-14)


def test_chain_example_single_dof_is_the_hand_written_duffing():
    """chain_example(1) (the single-DOF case of the pyHarm benchmark) is q'' + 0.022 q' + (1 + 0.1 cos 2 W t) q
    + 0.05 q^3 = 0.05 cos W t (it used to fail: CasADi's s[1:] of a 1 x 1 expression is not empty)."""
    pr = mn.chain_example(1, Omega=0.7, forcing=(0.05,))
    for t, q, v in ((0.3, 0.8, -0.2), (2.1, -1.3, 0.4)):
        acc = 0.05 * np.cos(0.7 * t) - 0.022 * v - (1 + 0.1 * np.cos(1.4 * t)) * q - 0.05 * q**3
        got = np.asarray(pr.rhs(t, [q, v], pr.param_vector())).ravel()
        np.testing.assert_allclose(got, [v, acc], rtol=1e-14, atol=1e-15)


def test_parametric_stiffness_term():
    pr = mn.PeriodicProblem.from_second_order(
        [[1.0]], [[0.0]], [[1.0]], parametric=[(2.0, [[0.3]], [[0.1]])], params={"Omega": 1.5})
    t, x = 0.7, np.array([0.4, 0.0])
    got = float(pr.rhs(t, x, pr.param_vector())[1])
    assert got == pytest.approx(-(1 + 0.3 * np.cos(3.0 * t) + 0.1 * np.sin(3.0 * t)) * 0.4, rel=1e-14)


@pytest.fixture(scope="module")
def orbits():
    pr = two_dof()
    oc = mn.solve_orbit(pr, collocation=mn.CollocationOptions(intervals=30, degree=5))
    ohb = mn.solve_orbit(pr, method="harmonic_balance", harmonic_balance=mn.HarmonicBalanceOptions(harmonics=15))
    osh = mn.solve_orbit(pr, method="shooting")
    return oc, ohb, osh


def test_three_methods_agree_on_2dof(orbits):
    oc, ohb, osh = orbits
    for o in (ohb, osh):
        np.testing.assert_allclose(o.first_harmonic, oc.first_harmonic, atol=1e-7)
        np.testing.assert_allclose(o.peak_to_peak, oc.peak_to_peak, atol=1e-6)
    # Hill's method and shooting sensitivities vs collocation condensation
    for o in (ohb, osh):
        np.testing.assert_allclose(np.sort(np.abs(o.multipliers)), np.sort(np.abs(oc.multipliers)), atol=1e-6)
        np.testing.assert_allclose(np.sort(np.angle(o.multipliers)), np.sort(np.angle(oc.multipliers)), atol=1e-6)
    # Liouville: det M = exp(trace(A) T), trace(A) = -trace(M^-1 C)
    Mi = np.diag([1.0, 0.5])
    C = 0.02 * np.array([[2.0, -1.0], [-1.0, 1.5]]) + 0.01 * np.diag([1.0, 2.0])
    assert np.prod(oc.multipliers).real == pytest.approx(np.exp(-np.trace(Mi @ C) * oc.period), rel=1e-9)


def test_hb_error_estimate_decreases_with_harmonics():
    pr = two_dof(Omega=0.6)
    errs = []
    for H in (1, 3, 5, 9):
        o = mn.solve_orbit(pr, method="harmonic_balance", harmonic_balance=mn.HarmonicBalanceOptions(harmonics=H))
        errs.append(o.error_estimate)
    assert all(b < a for a, b in zip(errs, errs[1:]))
    assert errs[-1] < 1e-6


def test_refine_harmonics_reaches_tolerance():
    orb, hist = mn.refine_harmonics(mn.duffing_example(Omega=1.25), tolerance=1e-9,
                                    options=mn.HarmonicBalanceOptions(harmonics=2))
    assert hist[-1][1] <= 1e-9 and len(hist) >= 2
    ref = mn.solve_orbit(mn.duffing_example(Omega=1.25), collocation=mn.CollocationOptions(intervals=30, degree=6))
    np.testing.assert_allclose(orb.first_harmonic, ref.first_harmonic, atol=1e-8)


def test_chain_with_parametric_and_multiharmonic_forcing():
    pr = mn.chain_example(3, Omega=0.7)
    oc = mn.solve_orbit(pr)
    ohb = mn.solve_orbit(pr, method="harmonic_balance", harmonic_balance=mn.HarmonicBalanceOptions(harmonics=12))
    osh = mn.solve_orbit(pr, method="shooting")
    np.testing.assert_allclose(ohb.first_harmonic, oc.first_harmonic, atol=1e-7)
    np.testing.assert_allclose(osh.first_harmonic, oc.first_harmonic, atol=1e-7)
    h = oc.harmonics(3)
    assert np.abs(h[2]).max() > 1e-4  # forcing at 2 Omega and K(t) at 2 Omega show up


def test_backbone_matches_exact_duffing_period():
    alpha = 0.1
    bb = mn.backbone(mn.duffing_example(), params={"c": 0.0, "F": 0.0}, amplitude_max=3.0)
    assert bb.status == "success" and len(bb) > 20
    assert bb.first_harmonic[-1, 0] == pytest.approx(3.0, abs=1e-8)
    A = bb.peak_to_peak[:, 0] / 2
    T = np.array([4 * quad(lambda th: 1 / np.sqrt(1 + alpha * a**2 * (1 + np.sin(th) ** 2) / 2), 0, np.pi / 2,
                           epsabs=1e-13)[0] for a in A])
    np.testing.assert_allclose(bb.parameter, 2 * np.pi / T, rtol=1e-8)
    np.testing.assert_allclose(np.abs(bb.solutions[:, -2]), 0, atol=1e-9)  # unfolding parameter stays 0
    assert bb.linear_frequency == pytest.approx(1.0)


def test_backbone_of_second_mode_2dof_is_a_periodic_orbit():
    from scipy.integrate import solve_ivp

    pr = two_dof(damped=False, forced=False)
    bb = mn.backbone(pr, mode=1, amplitude_max=0.5, coordinate=0,
                     options=mn.ContinuationOptions(step=0.01, max_step=0.05))
    assert bb.status == "success"
    w_lin = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(np.diag([1.0, 2.0]),
                                                              np.array([[2.0, -1.0], [-1.0, 1.5]]))).real))
    assert bb.linear_frequency == pytest.approx(w_lin[1], rel=1e-12)
    assert bb.parameter[0] == pytest.approx(w_lin[1], rel=1e-12)
    # independent check: integrate the NNM orbit for one period with solve_ivp, it closes
    orb = bb.orbit(len(bb) - 1)
    f = lambda t, x: np.asarray(pr.rhs(t, x, pr.param_vector())).ravel()
    sol = solve_ivp(f, (0, orb.period), orb.x[0], method="DOP853", rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(sol.y[:, -1], orb.x[0], atol=1e-7)


def test_condensed_newton_matches_sparse_lu():
    """Condensation of the interval unknowns (cyclic recursion + bordered (nx+1) system) against the
    sparse LU of the whole bordered system: same branch, folds and multipliers."""
    pr = mn.duffing_example()
    o = mn.ContinuationOptions(step=0.05, max_step=0.1)
    a = mn.frequency_response(pr, "Omega", (0.9, 1.4), options=o,
                              collocation=mn.CollocationOptions(linear_solver="sparse"))
    b = mn.frequency_response(pr, "Omega", (0.9, 1.4), options=o,
                              collocation=mn.CollocationOptions(linear_solver="condensed"))
    assert len(a) == len(b)
    np.testing.assert_allclose(b.first_harmonic, a.first_harmonic, atol=1e-8)
    np.testing.assert_allclose([s.parameter for s in b.folds], [s.parameter for s in a.folds], atol=1e-9)
    # reused monodromy of the last Newton iterate: error of the order of the last correction
    np.testing.assert_allclose(np.abs(b.multipliers), np.abs(a.multipliers), atol=1e-4)
    from dataclasses import replace

    c = mn.frequency_response(pr, "Omega", (0.9, 1.4), options=replace(o, exact_multipliers=True),
                              collocation=mn.CollocationOptions(linear_solver="condensed"))
    np.testing.assert_allclose(np.abs(c.multipliers), np.abs(a.multipliers), atol=1e-9)
    pr3 = mn.chain_example(4, Omega=0.5)
    oc = mn.solve_orbit(pr3, collocation=mn.CollocationOptions(linear_solver="condensed"))
    osp = mn.solve_orbit(pr3, collocation=mn.CollocationOptions(linear_solver="sparse"))
    np.testing.assert_allclose(oc.first_harmonic, osp.first_harmonic, atol=1e-10)


def test_quasi_periodic_two_frequency_response_matches_time_integration():
    """2D (torus) harmonic balance for forcing at Omega0 and Omega1 = sqrt(2) Omega0 against a long
    DOP853 integration (transient decays as exp(-0.1 t): 1e-11 after t = 250)."""
    from scipy.integrate import solve_ivp

    pr = mn.PeriodicProblem.from_second_order(
        [[1.0]], [[0.2]], [[1.0]], nonlinear=lambda q, v, t, p: [p["alpha"] * q[0] ** 3],
        forcing=[("Omega0", [0.3], [0.0]), ("Omega1", [0.2], [0.0])],
        params={"Omega0": 0.8, "Omega1": 0.8 * np.sqrt(2), "alpha": 0.2}, frequency="Omega0",
        torus=("Omega0", "Omega1"))
    W0, W1 = 0.8, 0.8 * np.sqrt(2)
    f = lambda t, x: [x[1], -0.2 * x[1] - x[0] - 0.2 * x[0] ** 3 + 0.3 * np.cos(W0 * t) + 0.2 * np.cos(W1 * t)]
    te = np.linspace(250, 300, 101)
    sol = solve_ivp(f, (0, 300), [0, 0], t_eval=te, rtol=1e-11, atol=1e-12, method="DOP853")
    errs = []
    for H in (5, 9):
        r = mn.solve_quasi_periodic(pr, harmonics=H)
        errs.append(np.max(np.abs(r.evaluate(te)[:, 0] - sol.y[0])))
    assert errs[1] < errs[0] / 10 and errs[1] < 2e-5  # measured 2.1e-4 -> 5.7e-6
    assert r.error_estimate < 1e-5
    assert r.amplitude(0, 1) > r.amplitude(1, 0) > r.amplitude(1, -2) > 0.01  # combination tone W0 - 2 W1
    assert "QuasiPeriodicResponse" in str(r) and len(r.to_frame()) == len(r.indices)
