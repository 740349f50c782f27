"""The exponential Runge-Kutta scheme of :mod:`motorlink.model.exponential_integrator`
(Hochbruck & Ostermann 2005, stiff order 4) on problems with a known answer.

* A purely linear problem is integrated exactly at any step (the step is not limited by A).
* A lightly damped slow oscillator with a weak cubic, a parametric term and a harmonic load,
  coupled to a fast lightly damped mode (500 Hz, 2 %), against CVODES (Adams) at rtol 1e-14: the error
  falls by ≈ 16 when h halves (order 4), and the step-doubling estimate is within x10 of the
  true error.
* A matrix without an eigenbasis (a Jordan block) goes through the dense path to the same answer.

No timing is asserted (speed lives in ``benchmarks/``).
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
import scipy.linalg as sla
from scipy.integrate import solve_ivp

from motorlink.errors import ConvergenceError
from motorlink.model.exponential_integrator import (
    exponential_rk4,
    phi_functions,
    real_eigenbasis,
)

W1, W2, XI = 2 * np.pi * 5, 2 * np.pi * 500, 0.02
EPS, F0, OM = 2e4, 1.0, 2 * np.pi * 3


def _oscillators():
    """y = [x1, x2, x1', x2']: x1'' + 2ξω1x1' + ω1²x1 = −εx1³ + F cos Ωt + 0.1ω1² cos(2Ωt) x2,
    x2'' + 2ξω2x2' + ω2²x2 = −0.05ω2² sin(Ωt) x1, as A y + B r(t, C y)."""
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1.0
    A[2, 0], A[3, 1] = -W1 ** 2, -W2 ** 2
    A[2, 2], A[3, 3] = -2 * XI * W1, -2 * XI * W2
    B = np.zeros((4, 2))
    B[2, 0] = B[3, 1] = 1.0
    C = np.zeros((2, 4))
    C[0, 0] = C[1, 1] = 1.0

    def r(t, v):
        return ca.vertcat(-EPS * v[0] ** 3 + F0 * ca.cos(OM * t) + 0.1 * W1 ** 2 * ca.cos(2 * OM * t) * v[1],
                          -0.05 * W2 ** 2 * ca.sin(OM * t) * v[0])

    return A, B, C, r


@pytest.fixture(scope="module")
def oscillators():
    A, B, C, r = _oscillators()
    tg = np.linspace(0.0, 1.0, 201)
    y0 = np.array([0.01, 0.001, 0.0, 0.0])
    t, x = ca.SX.sym("t"), ca.SX.sym("x", 4)
    dae = {"x": x, "t": t, "ode": ca.DM(A) @ x + ca.DM(B) @ r(t, ca.DM(C) @ x)}
    F = ca.integrator("reference", "cvodes", dae, 0.0, list(tg[1:]),
                      {"reltol": 1e-14, "abstol": 1e-20, "max_num_steps": 10 ** 7, "linear_multistep_method": "adams",
                       "nonlinear_solver_iteration": "functional"})
    ref = np.vstack([y0, np.array(F(x0=y0)["xf"]).T])
    return A, B, C, r, tg, y0, ref


def test_linear_part_is_exact_at_any_step():
    """r ≡ 0: y(t) = e^{At} y0 to 1e-12 with one step per output interval although hω2 ≈ 16
    (an explicit or BDF scheme would need tens of steps per interval)."""
    A, B, C, _ = _oscillators()
    tg = np.linspace(0.0, 0.5, 101)
    y0 = np.array([0.01, 0.001, 0.3, -2.0])
    res = exponential_rk4(A, lambda t, v: ca.SX.zeros(2), tg, y0, B=B, C=C)
    exact = np.array([sla.expm(A * t) @ y0 for t in tg])
    assert res.stats["steps"] == 100 and res.stats["eigenbasis"]
    assert "100 steps" in res.summary() and "eigenbasis" in str(res)
    assert np.abs(res.y - exact).max() <= 1e-12 * np.abs(exact).max()


def test_phi_functions_of_a_scalar():
    """φ_k(x) = (e^x − Σ_{j<k} x^j/j!)/x^k for x = −0.7 and the augmented-matrix formula."""
    x = -0.7
    E, p1, p2, p3 = phi_functions(np.array([[x]]), np.array([[1.0]]))
    assert E[0, 0] == pytest.approx(np.exp(x), rel=1e-14)
    assert p1[0, 0] == pytest.approx((np.exp(x) - 1) / x, rel=1e-13)
    assert p2[0, 0] == pytest.approx((np.exp(x) - 1 - x) / x ** 2, rel=1e-13)
    assert p3[0, 0] == pytest.approx((np.exp(x) - 1 - x - x ** 2 / 2) / x ** 3, rel=1e-12)


def test_fourth_order_convergence_and_honest_estimate(oscillators):
    """h = Δt/m for m = 16, 32, 64 (hω2 = 1 ... 0.25): each halving divides the error of x1 and
    x2 by 16 ± 4 (measured 18.7-19.0 and 15.4-16.6), and the step-doubling estimate |y_2h − y_h|/15
    is within x10 of the true error (measured 0.58-0.61)."""
    A, B, C, r, tg, y0, ref = oscillators
    errs = []
    for m in (16, 32, 64):
        res = exponential_rk4(A, r, tg, y0, B=B, C=C, steps_per_sample=m, rtol=1e-3, atol=1e-3)
        assert res.stats["doublings"] == 0 and res.steps_per_sample == m
        true = np.abs(res.y - ref)[:, :2].max(axis=0)
        errs.append(true)
        ratio = res.stats["error_estimate_abs"] / np.abs(res.y - ref).max()
        assert 0.1 <= ratio <= 10, (m, ratio)
    for a, b in zip(errs, errs[1:]):
        assert np.all((12 <= a / b) & (a / b <= 20)), a / b


def test_step_is_halved_until_the_estimate_passes(oscillators):
    """From one step per sample, h halves until the estimate meets rtol 1e-9, atol 1e-14; the
    returned record then meets it against the reference too (within the x10 of the estimate)."""
    A, B, C, r, tg, y0, ref = oscillators
    res = exponential_rk4(A, r, tg, y0, B=B, C=C, rtol=1e-9, atol=1e-14)
    assert res.stats["doublings"] >= 3 and res.stats["error_estimate"] <= 1.0
    tol = 1e-9 * np.abs(ref).max(axis=0) + 1e-14
    assert np.all(np.abs(res.y - ref).max(axis=0) <= 10 * tol)


def test_dense_path_without_an_eigenbasis():
    """A Jordan block (x'' = −x³ + cos t, A = [[0, 1], [0, 0]]) has no eigenbasis: the dense
    φ-functions give the DOP853 answer to 1e-9."""
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    assert real_eigenbasis(A) is None
    B = np.array([[0.0], [1.0]])
    C = np.array([[1.0, 0.0]])
    tg = np.linspace(0.0, 5.0, 101)
    y0 = np.array([0.5, 0.0])
    res = exponential_rk4(A, lambda t, v: -v[0] ** 3 + ca.cos(t), tg, y0, B=B, C=C, rtol=1e-10, atol=1e-12)
    assert not res.stats["eigenbasis"]
    ref = solve_ivp(lambda t, y: [y[1], -y[0] ** 3 + np.cos(t)], (0, 5), y0, method="DOP853", t_eval=tg,
                    rtol=1e-13, atol=1e-15).y.T
    assert np.abs(res.y - ref).max() <= 1e-9


def test_estimate_above_tolerance_raises(oscillators):
    A, B, C, r, tg, y0, _ = oscillators
    with pytest.raises(ConvergenceError, match="max_steps"):
        exponential_rk4(A, r, tg, y0, B=B, C=C, rtol=1e-12, atol=1e-16, max_steps=800)


@pytest.mark.parametrize("kw, match", [
    (dict(tgrid=np.array([0.0, 1.0])), "at least 3"),
    (dict(tgrid=np.array([0.0, 0.1, 0.3])), "uniform"),
    (dict(steps_per_sample=0), "steps_per_sample"),
    (dict(rtol=0.0), "rtol"),
    (dict(y0=np.zeros(3)), "y0"),
])
def test_bad_input(kw, match):
    A, B, C, r = _oscillators()
    args = dict(tgrid=np.linspace(0, 1, 11), y0=np.zeros(4), B=B, C=C)
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        exponential_rk4(A, r, args.pop("tgrid"), args.pop("y0"), **args)
