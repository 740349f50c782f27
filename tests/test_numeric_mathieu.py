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


# ------------------------------------------------------------------ the Mathieu oscillator FILE
EXAMPLES = __import__("pathlib").Path(__file__).resolve().parents[1] / "examples" / "oscillators"


def test_mathieu_file_with_numeric_frequency_loads_and_gives_first_tongue():
    """examples/oscillators/mathieu.toml writes its excitation cos(2*t) with a NUMERIC frequency:
    the loader makes it the frequency parameter Omega = 2 (period pi, fixed by default).
    Reference: first-tongue transition curves delta = 1 +- eps - eps^2/8 -+ eps^3/64 - eps^4/1536
    (Nayfeh & Mook 1979 §5.2, Eqs. 5.2.14-5.2.24), mu = 0.  Tolerance: against the second-order
    curves 1 +- eps - eps^2/8 within 1.2 eps^3/64 (their first neglected term); against the
    third-order curves within 2 eps^4/1536 + 1e-8.  Measured: eps 0.05 errors +1.949e-6 / -1.957e-6
    (eps^3/64 = 1.953e-6); eps 0.1 +1.5557e-5 / -1.5687e-5 (1.5625e-5)."""
    pr = mn.problem_from_oscillator_file(EXAMPLES / "mathieu.toml")
    assert pr.frequency == "Omega" and pr.params["Omega"] == 2.0 and not pr.autonomous
    assert pr.period() == pytest.approx(np.pi, rel=1e-15)
    # the equation is unchanged: u'' = -(delta + 2 eps cos 2t) u at t = 0.3
    xdot = np.asarray(pr.rhs(0.3, [1.0, 0.0], pr.param_vector({"eps": 0.1, "delta": 1.0}))).ravel()
    assert xdot[1] == pytest.approx(-(1 + 0.2 * np.cos(0.6)), rel=1e-14)
    for eps in (0.05, 0.1):
        frc = mn.frequency_response(pr, "delta", (1 - 2 * eps, 1 + 2 * eps), params={"eps": eps, "mu": 0.0},
                                    options=mn.ContinuationOptions(step=0.02, max_step=0.05))
        pds = np.array(sorted(s.parameter for s in frc.points_of("period_doubling")))
        assert frc.status == "success" and len(pds) == 2
        second = np.array([1 - eps - eps**2 / 8, 1 + eps - eps**2 / 8])
        third = second + np.array([1, -1]) * eps**3 / 64 - eps**4 / 1536
        assert np.all(np.abs(pds - second) < 1.2 * eps**3 / 64), pds - second
        assert np.all(np.abs(pds - third) < 2 * eps**4 / 1536 + 1e-8), pds - third


def test_numeric_frequencies_are_reduced_to_their_fundamental(tmp_path):
    """cos(2 t) and sin(3 t) together: fundamental 1 (period 2 pi); incommensurate numbers are refused."""
    from motorlink.errors import DesignError

    body = ('[system]\ncoordinates = ["u"]\n'
            'equations = ["u\'\' + u + eps*cos(2*t)*u = eps*sin({k}*t)"]\n[parameters]\neps = 0.1\n')
    path = tmp_path / "two.toml"
    path.write_text(body.format(k=3))
    pr = mn.problem_from_oscillator_file(path)
    assert pr.params["Omega"] == 1.0 and pr.period() == pytest.approx(2 * np.pi)
    xdot = np.asarray(pr.rhs(0.7, [0.5, 0.0], pr.param_vector())).ravel()
    assert xdot[1] == pytest.approx(-0.5 - 0.1 * np.cos(1.4) * 0.5 + 0.1 * np.sin(2.1), rel=1e-14)
    path.write_text(body.format(k="sqrt(2)"))
    with pytest.raises(DesignError, match="commensurate"):
        mn.problem_from_oscillator_file(path)
    path.write_text(body.format(k="Omega").replace("eps = 0.1", "eps = 0.1\nOmega = 1.3"))
    with pytest.raises(DesignError, match="not a rational multiple of Omega"):  # cos(2 t) with sin(Omega t)
        mn.problem_from_oscillator_file(path)
    path.write_text(body.format(k=3).replace("cos(2*t)*u", "t*u"))
    with pytest.raises(DesignError, match="outside cos/sin"):
        mn.problem_from_oscillator_file(path)


# ---------------------------------- stability edges of a combination resonance (Krein collision)
W1, W2, F = 1.0, 2.3, np.array([[0.5, 1.0], [0.8, 0.3]])


def _combination(eps, mu):
    """u_n'' + 2 eps mu u_n' + w_n^2 u_n + 2 eps cos(Omega t) sum_m f_nm u_m = 0 (N&M §5.7)."""
    return mn.PeriodicProblem.from_second_order(
        np.eye(2), 2 * eps * mu * np.eye(2), np.diag([W1**2, W2**2]),
        parametric=[("Omega", 2 * eps * F, np.zeros((2, 2)))], params={"Omega": W1 + W2}, name="combination")


def _mms_edges(eps, mu):
    """Multiple scales, Omega = w1 + w2 + eps sigma, equal damping: A_n = B_n exp((lambda + i sigma/2) T1)
    gives (lambda + mu)^2 = (Lambda - sigma^2)/4, Lambda = f12 f21/(w1 w2): edges sigma = +-sqrt(Lambda - 4 mu^2)."""
    s = np.sqrt(F[0, 1] * F[1, 0] / (W1 * W2) - 4 * mu**2)
    return W1 + W2 - eps * s, W1 + W2 + eps * s


@pytest.mark.parametrize("mu, mechanism", [(0.0, "krein_collision"), (0.1, "crossing")])
def test_combination_resonance_edges_undamped_and_damped(mu, mechanism):
    """Undamped: the stable multipliers sit ON the unit circle; at each edge two of them collide and
    split into a complex quadruple (Krein collision).  Damped: a complex pair crosses the circle.
    References: the multiple-scales edges sigma = +-sqrt(f12 f21/(w1 w2) - 4 mu^2) (N&M 1979 §5.7),
    first order, tolerance 0.1 eps |sigma| (measured 4e-4, 2e-4 in sigma at mu = 0, eps = 0.05);
    the collocation, harmonic-balance (Hill) and shooting (CVODES sensitivities) branches must put
    the edges at the same Omega within 1e-8 (measured 5e-11 undamped, 3e-10 damped: shooting vs
    collocation); Liouville log|det M| = -tr(C) T (1e-8; measured 3e-9 shooting, 1e-12 others)."""
    eps = 0.05
    pr = _combination(eps, mu)
    ref = _mms_edges(eps, mu)
    found = {}
    for method in ("collocation", "harmonic_balance", "shooting"):
        frc = mn.frequency_response(pr, "Omega", (3.2, 3.4), method=method,
                                    options=mn.ContinuationOptions(step=0.02, max_step=0.05))
        ns = sorted(frc.points_of("neimark_sacker"), key=lambda s: s.parameter)
        assert frc.status == "success" and len(ns) == 2, (method, [str(s) for s in frc.special_points])
        assert [s.mechanism for s in ns] == [mechanism] * 2
        found[method] = np.array([s.parameter for s in ns])
        for s, r in zip(ns, ref):
            assert abs(s.parameter - r) / eps < 0.1 * abs(r - (W1 + W2)) / eps
            T = 2 * np.pi / s.parameter
            assert s.log_det == pytest.approx(-4 * eps * mu * T, abs=1e-8)
            m = s.multipliers
            # at a collision |mu| - 1 ~ sqrt(distance to the edge) and the eigenvalues of the nearly
            # defective M carry sqrt(noise): measured 1e-8 (collocation, HB), 4.6e-6 (shooting)
            assert np.max(np.abs(m)) == pytest.approx(1.0, abs=1e-5)
            gap = np.sort(np.abs(m[:, None] - m[None, :])[np.triu_indices(4, 1)])
            if mechanism == "krein_collision":  # all four on the circle, two pairs coincide
                assert np.all(np.abs(np.abs(m) - 1) < 1e-5) and gap[1] < 5e-5, (np.abs(m) - 1, gap)
            else:  # the other pair stays well inside: exp(-2 eps mu T)-ish
                assert np.min(np.abs(m)) < 0.99 and gap[0] > 1e-3
        inside = (frc.parameter > found[method][0] + 1e-6) & (frc.parameter < found[method][1] - 1e-6)
        outside = (frc.parameter < found[method][0] - 1e-6) | (frc.parameter > found[method][1] + 1e-6)
        assert inside.any() and not frc.stable[inside].any() and frc.stable[outside].all()
    for method in ("harmonic_balance", "shooting"):
        np.testing.assert_allclose(found[method], found["collocation"], atol=1e-8)


def test_stability_edge_test_functions_on_synthetic_multipliers():
    """A symplectic 4 x 4 family (two rotations coupled so that the eigenvalues collide at k = 0):
    the Krein test changes sign exactly at the collision, the modulus test only after it."""
    from motorlink.numeric.continuation import is_conservative, krein_collision_test, neimark_sacker_test

    th = 1.85

    def mult(k):  # quadruple r e^{+-i th}, e^{+-i th}/r with log r = sqrt(k); on the circle for k < 0
        if k >= 0:
            r = np.exp(np.sqrt(k))
            return np.array([r * np.exp(1j * th), r * np.exp(-1j * th), np.exp(1j * th) / r, np.exp(-1j * th) / r])
        d = np.sqrt(-k)
        return np.exp(1j * np.array([th + d, -th - d, th - d, -th + d]))

    for k in (-1e-2, -1e-6, 1e-6, 1e-2):
        m = mult(k)
        assert is_conservative(m)
        assert krein_collision_test(m) == pytest.approx(4 * k, rel=1e-6)  # linear in k: a simple zero
        assert (neimark_sacker_test(m) > 0) == (k > 0)
    assert not is_conservative(0.99 * mult(-1e-2))
