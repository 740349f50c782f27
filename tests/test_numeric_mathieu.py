"""Mathieu equation u'' + (delta + 2 eps cos 2t) u = 0 and the parametrically excited Duffing.

References: the transition curves of Nayfeh & Mook, "Nonlinear Oscillations" (1979) §5.2
(Eqs. 5.2.14-5.2.24): delta = 1 +- eps - eps^2/8 -+ eps^3/64, delta = -eps^2/2 (+ 7 eps^4/128),
delta = 4 - eps^2/12, delta = 4 + 5 eps^2/12 (+ O(eps^4)); and the first-order multiple-scales
amplitude of the principal parametric resonance of q'' + c q' + (1 + h cos W t) q + alpha q^3 = 0:
a^2 = 4/(3 alpha) (sigma -+ sqrt(h^2/4 - c^2)), sigma = W - 2 (Nayfeh & Mook §5.7.1).
"""
import numpy as np
import pytest
from scipy.optimize import brentq

import motorlink.numeric as mn


def _trace(disc, delta):
    w = np.zeros(disc.n + 1)
    w[-1] = delta
    return np.trace(disc.monodromy(w)).real


@pytest.fixture(scope="module")
def discs():
    out = {}
    for eps in (0.05, 0.1):
        pr = mn.mathieu_example(epsilon=eps)
        out[eps] = mn.CollocationDiscretization(pr, "delta", options=mn.CollocationOptions(intervals=20, degree=5)).build()
    return out


@pytest.mark.parametrize("eps", [0.05, 0.1])
@pytest.mark.parametrize(
    "series, target, tol",
    [
        (lambda e: 1 + e - e**2 / 8 - e**3 / 64, -2.0, 2e-6),  # error O(eps^4 / 1536)
        (lambda e: 1 - e - e**2 / 8 + e**3 / 64, -2.0, 2e-6),
        (lambda e: -e**2 / 2, 2.0, 7 / 128 * 1.2 * 0.1**4),  # next term 7 eps^4 / 128
        (lambda e: 4 - e**2 / 12, 2.0, 1e-6),
        (lambda e: 4 + 5 * e**2 / 12, 2.0, 763 / 13824 * 1.2 * 0.1**4),  # next term -763 eps^4/13824
    ],
)
def test_transition_curves(discs, eps, series, target, tol):
    d = discs[eps]
    d0 = series(eps)
    width = eps**2 / 5 if abs(d0 - 4) < 0.5 else (4 * eps**2 if abs(d0) < 0.5 else 3 * eps**3)
    f = lambda delta: _trace(d, delta) - target
    root = brentq(f, d0 - width, d0 + width, xtol=1e-13)
    assert root == pytest.approx(d0, abs=tol)


def test_inside_first_tongue_is_unstable_with_negative_multiplier(discs):
    d = discs[0.1]
    w = np.zeros(d.n + 1)
    w[-1] = 1.0
    m = d.multipliers(w)
    assert np.max(np.abs(m)) > 1 and np.all(np.abs(m.imag) < 1e-9) and np.all(m.real < 0)
    # Liouville: no damping -> det M = 1
    assert np.prod(m).real == pytest.approx(1.0, abs=1e-10)


def test_period_doubling_at_first_tongue_boundary():
    eps = 0.1
    pr = mn.mathieu_example(epsilon=eps)
    frc = mn.frequency_response(pr, "delta", (0.7, 1.3), options=mn.ContinuationOptions(step=0.02, max_step=0.02))
    pds = sorted(s.parameter for s in frc.points_of("period_doubling"))
    assert len(pds) == 2
    assert pds[0] == pytest.approx(1 - eps - eps**2 / 8 + eps**3 / 64, abs=2e-6)
    assert pds[1] == pytest.approx(1 + eps + -eps**2 / 8 - eps**3 / 64, abs=2e-6)
    for s in frc.points_of("period_doubling"):
        assert np.min(np.abs(s.multipliers + 1)) < 1e-6


@pytest.fixture(scope="module")
def parametric_branch():
    c, h, alpha = 0.02, 0.1, 0.1
    pr = mn.parametric_duffing_example(damping=c, h=h, alpha=alpha)
    trivial = mn.frequency_response(pr, "Omega", (1.9, 2.1), options=mn.ContinuationOptions(step=0.01, max_step=0.02))
    return c, h, alpha, trivial


def test_period_doubling_of_trivial_solution(parametric_branch):
    c, h, alpha, trivial = parametric_branch
    pds = sorted(s.parameter for s in trivial.points_of("period_doubling"))
    assert len(pds) == 2
    half = np.sqrt(h**2 / 4 - c**2)
    # multiple scales: W = 2 +- sqrt(h^2/4 - c^2), first order: error O(h^2) ~ 1e-2 relative to the width
    np.testing.assert_allclose(pds, [2 - half, 2 + half], atol=0.1 * half)


@pytest.mark.parametrize("which, sign, stable", [("upper", -1, False), ("lower", +1, True)])
def test_branch_switching_onto_period_two_branch(parametric_branch, which, sign, stable):
    """Hardening: the branch born at the upper tongue boundary is the unstable one (a^2 with
    sigma - sqrt), the one born at the lower boundary the stable one (sigma + sqrt), Nayfeh & Mook
    Fig. 5-21."""
    c, h, alpha, trivial = parametric_branch
    pds = sorted(trivial.points_of("period_doubling"), key=lambda s: s.parameter)
    pd = pds[1] if which == "upper" else pds[0]
    sub = mn.switch_branch(trivial, pd, lam_range=(1.9, 2.2), step=0.02,
                           options=mn.ContinuationOptions(step=0.02, max_step=0.03))
    assert sub.status == "success"
    assert sub.problem.subharmonic == 2
    W = sub.parameter
    a = sub.first_harmonic[:, 0]  # amplitude at W/2 (first harmonic of the doubled period)
    sel = (W > 2.08) & (W < 2.2) & (a > 0.3)
    assert sel.sum() > 5
    sigma = W[sel] - 2
    a_ms = np.sqrt(4 / (3 * alpha) * (sigma + sign * np.sqrt(h**2 / 4 - c**2)))
    # first order in eps ~ alpha a^2 <= 0.3: within 6 %
    np.testing.assert_allclose(a[sel], a_ms, rtol=0.06)
    # the single-harmonic balance with exact w^2 - 1 and c w (no small-detuning approximation): 1 %
    w = W[sel] / 2
    a_hb1 = np.sqrt(4 / (3 * alpha) * (w**2 - 1 + sign * np.sqrt(h**2 / 4 - (c * w) ** 2)))
    np.testing.assert_allclose(a[sel], a_hb1, rtol=0.01)
    assert (sub.stable[sel] == stable).all()


def test_branch_point_switching_on_doubled_trivial_branch(parametric_branch):
    """On the trivial branch computed with the doubled period, the tongue boundaries are symmetric
    pitchforks (a multiplier mu^2 = +1 without fold): detected as branch points; switching along the
    monodromy kernel lands on the same period-2 branches (single-harmonic reference, 1 %)."""
    c, h, alpha, trivial = parametric_branch
    pr2 = mn.parametric_duffing_example(damping=c, h=h, alpha=alpha).with_subharmonic(2)
    triv2 = mn.frequency_response(pr2, "Omega", (1.9, 2.1), options=mn.ContinuationOptions(step=0.01, max_step=0.02))
    bps = sorted(triv2.points_of("branch_point"), key=lambda s: s.parameter)
    pds = sorted(s.parameter for s in trivial.points_of("period_doubling"))
    assert not triv2.folds
    np.testing.assert_allclose([b.parameter for b in bps], pds, atol=1e-8)
    for bp, sign, stable in zip(bps, (+1, -1), (True, False)):
        sub = mn.switch_branch(triv2, bp, lam_range=(1.9, 2.2), step=0.02,
                               options=mn.ContinuationOptions(step=0.02, max_step=0.03))
        W, a = sub.parameter, sub.first_harmonic[:, 0]
        sel = (W > 2.08) & (W < 2.2) & (a > 0.3)
        assert sel.sum() > 5
        w = W[sel] / 2
        a_hb1 = np.sqrt(4 / (3 * alpha) * (w**2 - 1 + sign * np.sqrt(h**2 / 4 - (c * w) ** 2)))
        np.testing.assert_allclose(a[sel], a_hb1, rtol=0.01)
        assert (sub.stable[sel] == stable).all()
