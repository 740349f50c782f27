"""Duffing benchmark of NLvib: q'' + 0.05 q' + q + 0.1 q^3 = 0.18 cos(Omega t), Omega in [0.5, 1.6].

References (independent of motorlink): the multiple-scales amplitude a(sigma) of Nayfeh & Mook,
"Nonlinear Oscillations" (1979) §4.1.4, the single-harmonic closed form
(1 - W^2 + 3 alpha a^2 / 4)^2 a^2 + (c W a)^2 = F^2 (Worden & Tomlinson; NLvib's analytical check),
brute-force time integration with scipy solve_ivp, and the methods against each other.
"""
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

import motorlink.numeric as mn

C, ALPHA, F = 0.05, 0.1, 0.18


@pytest.fixture(scope="module")
def duffing():
    return mn.duffing_example()


@pytest.fixture(scope="module")
def frc_colloc(duffing):
    return mn.frequency_response(duffing, "Omega", (0.5, 1.6), method="collocation",
                                 options=mn.ContinuationOptions(step=0.02, max_step=0.05))


@pytest.fixture(scope="module")
def frc_hb(duffing):
    return mn.frequency_response(duffing, "Omega", (0.5, 1.6), method="harmonic_balance",
                                 harmonic_balance=mn.HarmonicBalanceOptions(harmonics=9),
                                 options=mn.ContinuationOptions(step=0.02, max_step=0.05))


def _special(frc, kind):
    return sorted(s.parameter for s in frc.points_of(kind))


def test_branch_has_two_folds_a_peak_and_enough_points(frc_colloc):
    assert frc_colloc.status == "success"
    assert len(frc_colloc) >= 200
    assert len(frc_colloc.folds) == 2
    assert len(frc_colloc.points_of("peak")) == 1
    assert frc_colloc.parameter[0] == pytest.approx(0.5) and frc_colloc.parameter[-1] == pytest.approx(1.6, abs=1e-9)


def test_collocation_and_harmonic_balance_agree(frc_colloc, frc_hb):
    # methods vs each other at converged discretisation: 1e-6 (measured ~1e-9)
    for kind in ("fold", "peak"):
        np.testing.assert_allclose(_special(frc_colloc, kind), _special(frc_hb, kind), atol=1e-6)
    pc, ph = frc_colloc.peak(), frc_hb.peak()
    assert pc[1] == pytest.approx(ph[1], abs=1e-6)
    assert pc[0] == pytest.approx(ph[0], abs=1e-6)


def _hb1_amplitudes(W):
    """Real roots a > 0 of the single-harmonic closed form at frequency W."""
    # with z = a^2: (9/16 al^2) z^3 + (3/2 al (1 - W^2)) z^2 + ((1 - W^2)^2 + c^2 W^2) z - F^2 = 0
    k = 1 - W**2
    r = np.roots([9 / 16 * ALPHA**2, 1.5 * ALPHA * k, k**2 + (C * W) ** 2, -F**2])
    z = np.sort(r[(abs(r.imag) < 1e-9) & (r.real > 0)].real)
    return np.sqrt(z)


def test_against_single_harmonic_closed_form(frc_colloc):
    # reference: classical one-term harmonic balance; differences are the higher harmonics,
    # O(alpha a^3 / 32) relative ~ 1e-3 at this forcing: tolerance 5e-3 relative
    peak_W = minimize_scalar(lambda W: -_hb1_amplitudes(W).max(), bounds=(1.1, 1.4), method="bounded").x
    peak_a = _hb1_amplitudes(peak_W).max()
    pw, pa = frc_colloc.peak()
    assert pa == pytest.approx(peak_a, rel=5e-3)
    assert pw == pytest.approx(peak_W, rel=5e-3)
    for W in (0.7, 1.0, 1.5):  # single-valued there
        assert len(_hb1_amplitudes(W)) == 1
        a = mn.solve_orbit(mn.duffing_example(Omega=W)).first_harmonic[0]
        assert a == pytest.approx(_hb1_amplitudes(W)[0], rel=5e-3)


def test_against_multiple_scales(frc_colloc, duffing):
    """sigma = 3 alpha a^2/(8 w0) +- sqrt(F^2/(4 w0^2 a^2) - mu^2), 2 mu = c (Nayfeh & Mook §4.1.4).

    First order in eps ~ alpha a^2: at the benchmark forcing (alpha a^2 ~ 0.8) the peak is only
    expected within ~30 %; at 1/8 of the forcing (alpha a^2 ~ 0.02) within 3 %.
    """
    mu, w0 = C / 2, 1.0

    def ms(Fo):
        a_pk = Fo / (2 * w0 * mu)
        s_pk = 3 * ALPHA * a_pk**2 / (8 * w0)
        root = lambda a: np.sqrt(max(Fo**2 / (4 * w0**2 * a**2) - mu**2, 0.0))
        s_plus = lambda a: 3 * ALPHA * a**2 / (8 * w0) + root(a)
        s_minus = lambda a: 3 * ALPHA * a**2 / (8 * w0) - root(a)
        lo = minimize_scalar(s_plus, bounds=(1e-3, a_pk), method="bounded").fun
        hi = -minimize_scalar(lambda a: -s_minus(a), bounds=(1e-3, a_pk), method="bounded").fun
        return 1 + s_pk, a_pk, 1 + lo, 1 + hi

    W_pk, a_pk, fold_up, fold_down = ms(F)
    pw, pa = frc_colloc.peak()
    folds = _special(frc_colloc, "fold")
    assert pa == pytest.approx(a_pk, rel=0.3)
    assert pw == pytest.approx(W_pk, rel=0.2)
    assert folds[0] == pytest.approx(fold_up, rel=0.1)
    assert folds[1] == pytest.approx(fold_down, rel=0.2)
    weak = mn.frequency_response(duffing, "Omega", (0.9, 1.1), params={"F": F / 8},
                                 options=mn.ContinuationOptions(step=0.01, max_step=0.02))
    W_pk, a_pk, fold_up, fold_down = ms(F / 8)
    pw, pa = weak.peak()
    assert pa == pytest.approx(a_pk, rel=0.03)
    assert pw == pytest.approx(W_pk, rel=0.003)


def test_middle_branch_is_unstable_with_one_multiplier_above_one(frc_colloc):
    i1, i2 = sorted(s.index for s in frc_colloc.folds)
    inner = slice(i1 + 1, i2)
    assert not frc_colloc.stable[inner].any()
    assert frc_colloc.stable[: i1 - 1].all() and frc_colloc.stable[i2 + 2:].all()
    for m in frc_colloc.multipliers[inner]:
        real_above = [x for x in m if abs(x.imag) < 1e-9 and x.real > 1]
        assert len(real_above) == 1
    # at a fold one multiplier is +1 (saddle-node), to the location accuracy
    for s in frc_colloc.folds:
        assert np.min(np.abs(s.multipliers - 1.0)) < 1e-6


def _steady_first_harmonic(W, x0, t_end):
    T = 2 * np.pi / W
    f = lambda t, x: [x[1], -C * x[1] - x[0] - ALPHA * x[0] ** 3 + F * np.cos(W * t)]
    n = int(np.ceil(t_end / T))
    te = n * T + np.arange(65) * T / 64
    sol = solve_ivp(f, (0, te[-1]), x0, method="LSODA", t_eval=te, rtol=1e-11, atol=1e-12)
    q = sol.y[0, :64]
    return 2 * np.abs(np.fft.rfft(q)[1]) / 64, sol.y[:, -1]


def test_against_brute_force_time_integration(frc_colloc):
    # solve_ivp to steady state (decay e^{-c t/2}: t = 1000 leaves ~1e-11): tolerance 1e-6
    for W in (0.8, 1.45):
        a_ref, _ = _steady_first_harmonic(W, [0.0, 0.0], 1000.0)
        a = mn.solve_orbit(mn.duffing_example(Omega=W)).first_harmonic[0]
        assert a == pytest.approx(a_ref, abs=1e-6)
    # the upper branch at W = 1.2, reached from a state near the collocation orbit
    upper = [i for i in range(len(frc_colloc)) if abs(frc_colloc.parameter[i] - 1.2) < 0.03 and frc_colloc.first_harmonic[i, 0] > 2]
    i = upper[0]
    orb = frc_colloc.orbit(i)
    W = frc_colloc.parameter[i]
    a_ref, _ = _steady_first_harmonic(W, orb.x[0] * 1.01, 1000.0)
    assert orb.first_harmonic[0] == pytest.approx(a_ref, abs=1e-6)


def test_middle_branch_multipliers_match_variational_equations(frc_colloc):
    """Monodromy matrix of the middle-branch orbit from the variational equations integrated by
    solve_ivp (independent of the collocation condensation): multipliers agree to 1e-6, one > 1."""
    i1, i2 = sorted(s.index for s in frc_colloc.folds)
    i = (i1 + i2) // 2
    orb = frc_colloc.orbit(i)
    W = 2 * np.pi / orb.period

    def f(t, y):
        x, v = y[0], y[1]
        Phi = y[2:].reshape(2, 2)
        J = np.array([[0.0, 1.0], [-1 - 3 * ALPHA * x**2, -C]])
        return np.concatenate([[v, -C * v - x - ALPHA * x**3 + F * np.cos(W * t)], (J @ Phi).ravel()])

    y0 = np.concatenate([orb.x[0], np.eye(2).ravel()])
    sol = solve_ivp(f, (0, orb.period), y0, method="DOP853", rtol=1e-12, atol=1e-13)
    mono = sol.y[2:, -1].reshape(2, 2)
    ref = np.sort(np.linalg.eigvals(mono).real)
    got = np.sort(frc_colloc.multipliers[i].real)
    np.testing.assert_allclose(got, ref, atol=1e-6)
    assert ref.max() > 1.0 and not orb.stable


def test_shooting_agrees_with_collocation_and_hill(duffing, frc_hb):
    oc = mn.solve_orbit(duffing, params={"Omega": 1.0})
    osh = mn.solve_orbit(duffing, method="shooting", params={"Omega": 1.0})
    ohb = mn.solve_orbit(duffing, method="harmonic_balance", params={"Omega": 1.0},
                         harmonic_balance=mn.HarmonicBalanceOptions(harmonics=12))
    for o in (osh, ohb):
        np.testing.assert_allclose(o.first_harmonic, oc.first_harmonic, atol=1e-7)
        np.testing.assert_allclose(np.sort_complex(o.multipliers), np.sort_complex(oc.multipliers), atol=1e-7)
    # damped 1-DOF: product of the multipliers is exp(-c T) (Liouville), exactly
    assert np.prod(oc.multipliers).real == pytest.approx(np.exp(-C * oc.period), rel=1e-9)


def test_fold_is_located_precisely(duffing, frc_colloc):
    # a finer mesh and a different step sequence find the same folds to < 1e-8
    fine = mn.frequency_response(duffing, "Omega", (0.5, 1.6),
                                 collocation=mn.CollocationOptions(intervals=40, degree=6),
                                 options=mn.ContinuationOptions(step=0.013, max_step=0.037))
    np.testing.assert_allclose(_special(fine, "fold"), _special(frc_colloc, "fold"), atol=1e-8)
