"""Textbook verification of the multiple-scales engine, each case symbolically AND numerically.

Symbolic references are typed in from Nayfeh & Mook, *Nonlinear Oscillations* (1979)
(N&M) and Nayfeh, *Introduction to Perturbation Techniques* (1981), section given per test.
Numerical references are independent of the engine: periodic orbits by shooting with
scipy's solve_ivp + fsolve, Floquet multipliers from the monodromy matrix, long time
integration, and the exact elliptic-integral period of the Duffing oscillator.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, root
from scipy.special import ellipk

from motorlink.perturbation import (
    FrequencyResponseRelation,
    WeaklyNonlinearSystem,
    solvability_conditions,
    stability_boundaries,
    steady_states,
)

EX = Path(__file__).resolve().parents[1] / "examples" / "oscillators"
R = lambda n: sp.Symbol(n, real=True)  # noqa: E731


def load(name):
    return WeaklyNonlinearSystem.from_file(EX / name)


def same_polynomial_in(x, p, q):
    """p and q are the same polynomial in x up to a factor free of x."""
    P, Q = sp.Poly(sp.expand(p), x), sp.Poly(sp.expand(q), x)
    return P.degree() == Q.degree() and all(sp.simplify(c) == 0 for c in (P.monic() - Q.monic()).all_coeffs())


# ----------------------------------------------------------------- numerics (independent)
def shoot(rhs, T, x0, args=()):
    """Periodic orbit of period T by shooting; returns (x0, monodromy multipliers)."""
    def flow(x):
        return solve_ivp(rhs, (0, T), x, args=args, rtol=1e-10, atol=1e-12, method="DOP853").y[:, -1]

    sol = root(lambda z: flow(z) - z, x0, method="hybr", options={"xtol": 1e-11})
    assert sol.success, sol.message
    x = sol.x
    n = len(x)
    M = np.empty((n, n))
    for j in range(n):
        h = 1e-6 * max(1.0, abs(x[j]))
        e = np.zeros(n)
        e[j] = h
        M[:, j] = (flow(x + e) - flow(x - e)) / (2 * h)
    assert np.linalg.norm(flow(x) - x) < 1e-8
    return x, np.linalg.eigvals(M)


def harmonic(rhs, x0, T, freq, args=(), n=2048):
    """Amplitude of the component at angular frequency ``freq`` of u over one period T."""
    t = np.linspace(0, T, n, endpoint=False)
    u = solve_ivp(rhs, (0, T), x0, args=args, t_eval=t, rtol=1e-10, atol=1e-12, method="DOP853").y[0]
    return 2 * abs(np.mean(u * np.exp(-1j * freq * t)))


def duffing_rhs(t, x, w0, eps, mu, alpha, F, Om):
    u, v = x
    return [v, -w0 ** 2 * u - eps * (2 * mu * v + alpha * u ** 3) + F * np.cos(Om * t)]


# ===================================================================== case 1
def test_duffing_backbone_symbolic_and_exact_period():
    """N&M (1979) Sec. 4.1.1: omega = w0 + 3 eps alpha a^2/(8 w0); exact: elliptic integral."""
    s = load("duffing_backbone.toml")
    res = solvability_conditions(s)
    w0, alpha, eps, a = R("w0"), R("alpha"), R("eps"), res.a[0]
    textbook = w0 + 3 * eps * alpha * a ** 2 / (8 * w0)
    assert sp.simplify(res.backbone(0) - textbook) == 0
    # numeric: exact frequency of u'' + u + beta u^3 = 0 with amplitude A:
    # omega = pi sqrt(1 + beta A^2) / (2 K(m)), m = beta A^2 / (2 (1 + beta A^2))
    f = sp.lambdify((a, eps), res.backbone(0).subs({w0: 1, alpha: 1}))
    errs = []
    for e in (0.05, 0.1):
        A = 1.0
        m = e * A ** 2 / (2 * (1 + e * A ** 2))
        exact = np.pi * np.sqrt(1 + e * A ** 2) / (2 * ellipk(m))
        # amplitude A = max displacement = a + O(eps); the O(eps) amplitude shift changes the
        # frequency only at O(eps^2): the error of the first-order backbone is O(eps^2)
        errs.append(abs(f(A, e) - exact) / exact)
    assert errs[0] < 0.3 * 0.05 ** 2 and errs[1] < 0.3 * 0.1 ** 2
    assert 3.0 < errs[1] / errs[0] < 5.0  # second-order convergence
    # and a direct integration agrees with the exact period (independent check of the check)
    sol = solve_ivp(lambda t, x: [x[1], -x[0] - 0.1 * x[0] ** 3], (0, 40), [1.0, 0.0],
                    rtol=1e-11, atol=1e-12, events=lambda t, x: x[1], dense_output=True)
    tz = sol.t_events[0]
    tz = tz[tz > 1e-6]
    period = 2 * np.mean(np.diff(tz))
    m = 0.1 / (2 * 1.1)
    assert abs(2 * np.pi / period - np.pi * np.sqrt(1.1) / (2 * ellipk(m))) < 1e-8


# ===================================================================== case 2
def test_quadratic_cubic_backbone_second_order():
    """Nayfeh (1981) Sec. 6.4 / N&M (1979) Sec. 4.3 (u'' + w0^2 u + eps a2 u^2 + eps^2 a3 u^3 = 0):
    omega = w0 + eps^2 (9 alpha3 w0^2 - 10 alpha2^2) a^2 / (24 w0^3)."""
    s = load("quadratic_cubic_backbone.toml")
    res = solvability_conditions(s)  # automatic order: 2 (no secular nonlinear term at first order)
    assert res.order == 2
    w0, a2, a3, eps, a = R("w0"), R("alpha2"), R("alpha3"), R("eps"), res.a[0]
    textbook = w0 + eps ** 2 * (9 * a3 * w0 ** 2 - 10 * a2 ** 2) * a ** 2 / (24 * w0 ** 3)
    assert sp.simplify(res.backbone(0) - textbook) == 0
    # numeric: a periodic orbit of u'' + u + eps u^2 = 0 (alpha2 = 1, alpha3 = 0), its
    # period and its first-harmonic amplitude a1; compare omega(a1). Expected error O(eps^4 a^4).
    e = 0.1
    rhs = lambda t, x: [x[1], -x[0] - e * x[0] ** 2]  # noqa: E731
    sol = solve_ivp(rhs, (0, 30), [1.0, 0.0], rtol=1e-12, atol=1e-12, events=lambda t, x: x[1])
    tz = sol.t_events[0]
    T = tz[tz > 1e-6][1]  # second velocity zero = one full period
    w_num = 2 * np.pi / T
    a1 = harmonic(rhs, [1.0, 0.0], T, w_num)
    w_mms = float(res.backbone(0).subs({w0: 1, a2: 1, a3: 0, eps: e, a: a1}))
    correction = abs(w_mms - 1.0)
    assert abs(w_num - w_mms) < 0.05 * correction  # the second-order term is right to < 5 %
    assert abs(w_num - 1.0) > 0.5 * correction  # and first order (omega = w0) would miss it


# ===================================================================== case 3
@pytest.fixture(scope="module")
def duffing_primary():
    s = load("duffing_primary.toml")
    res = solvability_conditions(s)
    return s, res, FrequencyResponseRelation.from_solvability(res)


def test_duffing_primary_relation_symbolic(duffing_primary):
    """N&M (1979) Sec. 4.1.1: sigma = 3 alpha a^2/(8 w0) +- sqrt(F^2/(4 w0^2 a^2) - mu^2)."""
    _, res, rel = duffing_primary
    w0, mu, alpha, F, sig, a = R("w0"), R("mu"), R("alpha"), R("F"), rel.detuning, rel.amplitude
    for sgn in (+1, -1):
        s_tb = 3 * alpha * a ** 2 / (8 * w0) + sgn * sp.sqrt(F ** 2 / (4 * w0 ** 2 * a ** 2) - mu ** 2)
        assert sp.simplify(rel.relation.subs(sig, s_tb)) == 0
    # modulation equations, N&M Eq. (4.1.18)-(4.1.19): a' = -mu a + F/(2 w0) sin(gamma),
    # a gamma' = sigma a - 3 alpha a^3/(8 w0) + F/(2 w0) cos(gamma)
    g = res.gamma[0]
    assert sp.simplify(res.polar[0] - (-mu * a + F / (2 * w0) * sp.sin(g))) == 0
    assert sp.simplify(a * res.polar[1] - (sig * a - 3 * alpha * a ** 3 / (8 * w0) + F / (2 * w0) * sp.cos(g))) == 0
    assert sp.simplify(rel.backbone - 3 * alpha * a ** 2 / (8 * w0)) == 0


def test_duffing_primary_folds_against_textbook(duffing_primary):
    """Jump points = where d sigma/da = 0 on the textbook branch (independent numpy root)."""
    s, _, rel = duffing_primary
    p = {k.name: v for k, v in s.parameters.items()}
    w0, mu, alpha, F = p["w0"], p["mu"], p["alpha"], p["F"]

    def s_plus(a):
        return 3 * alpha * a ** 2 / (8 * w0) + np.sqrt(F ** 2 / (4 * w0 ** 2 * a ** 2) - mu ** 2)

    def ds(a, h=1e-7):
        return (s_plus(a + h) - s_plus(a - h)) / (2 * h)

    apk = F / (2 * w0 * mu)
    grid = np.linspace(0.05, apk * (1 - 1e-6), 4000)
    dv = ds(grid)
    roots = [brentq(ds, grid[i], grid[i + 1]) for i in np.nonzero(np.sign(dv[:-1]) != np.sign(dv[1:]))[0]]
    folds = rel.folds()
    assert len(folds) == len(roots) == 2
    for f_, r_ in zip(sorted(folds, key=lambda z: z["a"]), sorted(roots)):
        assert abs(f_["a"] - r_) < 1e-6 * apk
        assert abs(f_["sigma"] - s_plus(r_)) < 1e-8
    pk = rel.peak()
    assert abs(pk["a"] - apk) < 1e-10 and abs(pk["sigma"] - 3 * alpha * apk ** 2 / (8 * w0)) < 1e-10


def test_duffing_primary_numeric_shooting(duffing_primary):
    """Periodic orbits by shooting agree with the multiple-scales amplitude to O(eps), and the
    middle branch of the three-solution region is unstable (Floquet multiplier > 1)."""
    s, res, rel = duffing_primary
    p = {k.name: v for k, v in s.parameters.items()}
    eps = p["eps"]
    w0 = p["w0"]
    args_base = (w0, eps, p["mu"], p["alpha"], eps * p["F"])  # soft forcing: eps*F cos(Omega t)
    sigma = 0.45  # inside the fold interval: three states
    d = rel.amplitudes([sigma])
    assert len(d["a"]) == 3
    Om = w0 + eps * sigma
    cg = sp.lambdify((rel.amplitude, rel.detuning), rel.cos_gamma.subs(s.parameters))
    sg = sp.lambdify((rel.amplitude, rel.detuning), rel.sin_gamma.subs(s.parameters))
    errs = []
    for a, stable in zip(d["a"], d["stable"]):
        gam = np.arctan2(sg(a, sigma), cg(a, sigma))
        x0 = [a * np.cos(gam), a * Om * np.sin(gam)]
        x, mult = shoot(duffing_rhs, 2 * np.pi / Om, x0, args=args_base + (Om,))
        a_num = harmonic(duffing_rhs, x, 2 * np.pi / Om, Om, args=args_base + (Om,))
        errs.append(abs(a_num - a) / a)
        assert (np.abs(mult).max() < 1) == bool(stable)
    assert max(errs) < 1.0 * eps, errs  # relative error O(eps)


# ===================================================================== case 4
def test_duffing_superharmonic_symbolic_and_numeric():
    """N&M (1979) Sec. 4.1.2, 3 Omega = w0 + eps sigma, Lambda = F/(2 (w0^2 - Omega^2)):
    [mu^2 + (sigma - 3 alpha Lambda^2/w0 - 3 alpha a^2/(8 w0))^2] a^2 = alpha^2 Lambda^6 / w0^2."""
    s = load("duffing_superharmonic.toml")
    res = solvability_conditions(s)
    rel = FrequencyResponseRelation.from_solvability(res)
    w0, mu, alpha, F, sig, a = R("w0"), R("mu"), R("alpha"), R("F"), rel.detuning, rel.amplitude
    Lam = F / (2 * (w0 ** 2 - (w0 / 3) ** 2))  # Omega at its resonant value w0/3 (difference O(eps))
    tb = (mu ** 2 + (sig - 3 * alpha * Lam ** 2 / w0 - 3 * alpha * a ** 2 / (8 * w0)) ** 2) * a ** 2 \
        - alpha ** 2 * Lam ** 6 / w0 ** 2
    assert same_polynomial_in(sig, rel.relation, tb)
    # numeric: shooting at a few detunings, compare the 3 Omega harmonic
    p = {k.name: v for k, v in s.parameters.items()}
    eps = p["eps"]
    args0 = (p["w0"], eps, p["mu"], p["alpha"], p["F"])
    Lnum = float(Lam.subs({F: p["F"], w0: p["w0"]}))
    errs = []
    cg = sp.lambdify((a, sig), rel.cos_gamma.subs(s.parameters))
    sg = sp.lambdify((a, sig), rel.sin_gamma.subs(s.parameters))
    for sigma in (0.5, 1.0):  # single-valued part (near the folds MMS at this eps is too coarse)
        d = rel.amplitudes([sigma])
        i = int(np.argmax(d["a"] * d["stable"]))
        amp = d["a"][i]
        Om = (p["w0"] + eps * sigma) / 3
        gam = np.arctan2(sg(amp, sigma), cg(amp, sigma))
        x0 = [amp * np.cos(gam) + 2 * Lnum, 3 * Om * amp * np.sin(gam)]
        x, mult = shoot(duffing_rhs, 2 * np.pi / Om, x0, args=args0 + (Om,))
        a_num = harmonic(duffing_rhs, x, 2 * np.pi / Om, 3 * Om, args=args0 + (Om,))
        errs.append(abs(a_num - amp) / amp)
        assert np.abs(mult).max() < 1
    # hard forcing (Lambda ~ 0.56): the expansion parameter is eps*alpha*Lambda^2/eps-scaled; O(eps)
    assert max(errs) < 5 * eps, errs


def test_duffing_subharmonic_symbolic_and_numeric():
    """N&M (1979) Sec. 4.1.3, Omega = 3 w0 + eps sigma:
    9 mu^2 + [sigma - 9 alpha Lambda^2/w0 - 9 alpha a^2/(8 w0)]^2 = 81 alpha^2 Lambda^2 a^2/(16 w0^2)."""
    s = load("duffing_subharmonic.toml")
    res = solvability_conditions(s)
    rel = FrequencyResponseRelation.from_solvability(res)
    w0, mu, alpha, F, sig, a = R("w0"), R("mu"), R("alpha"), R("F"), rel.detuning, rel.amplitude
    Lam = F / (2 * (w0 ** 2 - (3 * w0) ** 2))
    tb = 9 * mu ** 2 + (sig - 9 * alpha * Lam ** 2 / w0 - 9 * alpha * a ** 2 / (8 * w0)) ** 2 \
        - 81 * alpha ** 2 * Lam ** 2 * a ** 2 / (16 * w0 ** 2)
    assert same_polynomial_in(sig, rel.relation, tb)
    assert rel.trivial
    p = {k.name: v for k, v in s.parameters.items()}
    eps = p["eps"]
    args0 = (p["w0"], eps, p["mu"], p["alpha"], p["F"])
    Lnum = float(Lam.subs({F: p["F"], w0: p["w0"]}))
    sigma = 2.0
    d = rel.amplitudes([sigma])
    assert len(d["a"]) == 2 and d["stable"].sum() == 1  # upper stable, lower unstable
    amp = float(d["a"][d["stable"]][0])
    cg = sp.lambdify((a, sig), rel.cos_gamma.subs(s.parameters))
    sgf = sp.lambdify((a, sig), rel.sin_gamma.subs(s.parameters))
    gam = np.arctan2(sgf(amp, sigma), cg(amp, sigma))
    Om = 3 * p["w0"] + eps * sigma
    w = Om / 3
    x0 = [amp * np.cos(gam / 3) + 2 * Lnum, w * amp * np.sin(gam / 3)]
    x, mult = shoot(duffing_rhs, 3 * 2 * np.pi / Om, x0, args=args0 + (Om,))
    a_num = harmonic(duffing_rhs, x, 3 * 2 * np.pi / Om, w, args=args0 + (Om,))
    assert abs(a_num - amp) / amp < 3 * eps
    assert np.abs(mult).max() < 1


# ===================================================================== case 5
def quad_rhs(t, x, w0, eps, mu, a2, F, Om):
    u, v = x
    return [v, -w0 ** 2 * u - eps * (2 * mu * v + a2 * u ** 2) + F * np.cos(Om * t)]


def test_quadratic_superharmonic_symbolic_and_numeric():
    """N&M (1979) Sec. 4.3, 2 Omega = w0 + eps sigma: a^2 (mu^2 + sigma^2) = alpha2^2 Lambda^4 / w0^2."""
    s = load("quadratic_superharmonic.toml")
    res = solvability_conditions(s)
    rel = FrequencyResponseRelation.from_solvability(res)
    w0, mu, a2, F, sig, a = R("w0"), R("mu"), R("alpha2"), R("F"), rel.detuning, rel.amplitude
    Lam = F / (2 * (w0 ** 2 - (w0 / 2) ** 2))
    tb = a ** 2 * (mu ** 2 + sig ** 2) - a2 ** 2 * Lam ** 4 / w0 ** 2
    assert same_polynomial_in(sig, rel.relation, tb)
    p = {k.name: v for k, v in s.parameters.items()}
    eps = p["eps"]
    args0 = (p["w0"], eps, p["mu"], p["alpha2"], p["F"])
    Lnum = float(Lam.subs({F: p["F"], w0: p["w0"]}))
    cg = sp.lambdify((a, sig), rel.cos_gamma.subs(s.parameters))
    sgf = sp.lambdify((a, sig), rel.sin_gamma.subs(s.parameters))
    for sigma in (0.0, 0.5):
        d = rel.amplitudes([sigma])
        amp = float(d["a"][0])
        Om = (p["w0"] + eps * sigma) / 2
        gam = np.arctan2(sgf(amp, sigma), cg(amp, sigma))
        x0 = [amp * np.cos(gam) + 2 * Lnum, 2 * Om * amp * np.sin(gam)]
        x, mult = shoot(quad_rhs, 2 * np.pi / Om, x0, args=args0 + (Om,))
        a_num = harmonic(quad_rhs, x, 2 * np.pi / Om, 2 * Om, args=args0 + (Om,))
        assert abs(a_num - amp) / amp < 5 * eps, (sigma, a_num, amp)


def test_quadratic_subharmonic_boundary_symbolic_and_floquet():
    """N&M (1979) Sec. 4.3, Omega = 2 w0 + eps sigma: the non-subharmonic response loses
    stability (period doubling) for sigma^2 < 4 (alpha2^2 Lambda^2/w0^2 - mu^2)."""
    s = load("quadratic_subharmonic.toml")
    res = solvability_conditions(s)
    sb = stability_boundaries(res)
    w0, mu, a2, F = R("w0"), R("mu"), R("alpha2"), R("F")
    Lam = F / (2 * (w0 ** 2 - (2 * w0) ** 2))
    tb = 2 * sp.sqrt(a2 ** 2 * Lam ** 2 / w0 ** 2 - mu ** 2)
    roots = sorted(sb["roots"], key=lambda r: float(r.subs(s.parameters)))
    # equal squares (w0 is only known to be real, so compare squares) and opposite signs
    assert all(sp.simplify(r ** 2 - tb ** 2) == 0 for r in roots)
    assert float(roots[0].subs(s.parameters)) < 0 < float(roots[1].subs(s.parameters))
    p = {k.name: v for k, v in s.parameters.items()}
    eps = p["eps"]
    args0 = (p["w0"], eps, p["mu"], p["alpha2"], p["F"])
    Lnum = float(Lam.subs({F: p["F"], w0: p["w0"]}))

    def growth(sigma):
        Om = 2 * p["w0"] + eps * sigma
        x, mult = shoot(quad_rhs, 2 * np.pi / Om, [2 * Lnum, 0.0], args=args0 + (Om,))
        return np.abs(mult).max() - 1

    s_mms = float(tb.subs(s.parameters))
    s_num = brentq(growth, 0.5 * s_mms, 2 * s_mms, xtol=1e-6)
    assert abs(s_num - s_mms) / s_mms < 3 * eps, (s_num, s_mms)
    assert growth(0.0) > 0  # inside: period doubling


# ===================================================================== case 6
def floquet_max(rhs, T, n, args=()):
    M = np.empty((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1.0
        M[:, j] = solve_ivp(rhs, (0, T), e, args=args, rtol=1e-11, atol=1e-13, method="DOP853").y[:, -1]
    return np.abs(np.linalg.eigvals(M)).max()


def mathieu_rhs(t, x, delta, eps, mu):
    return [x[1], -2 * eps * mu * x[1] - (delta + 2 * eps * np.cos(2 * t)) * x[0]]


def test_mathieu_transition_curves():
    """N&M (1979) Sec. 5.2 (Eq. 5.2.?): delta = 1 +- eps + O(eps^2) for u'' + (delta + 2 eps cos 2t) u = 0;
    damped (N&M Sec. 5.3): delta = 1 +- eps sqrt(1 - 4 mu^2), instability only if mu < 1/2."""
    s = load("mathieu.toml")
    res = solvability_conditions(s)
    sb = stability_boundaries(res)
    mu = R("mu")
    assert {sp.simplify(r - sp.sqrt(1 - 4 * mu ** 2)) == 0 or sp.simplify(r + sp.sqrt(1 - 4 * mu ** 2)) == 0
            for r in sb["roots"]} == {True}
    assert len(sb["roots"]) == 2
    eps = 0.1
    for mu_v in (0.0, 0.3):
        pred = [1 - eps * np.sqrt(1 - 4 * mu_v ** 2), 1 + eps * np.sqrt(1 - 4 * mu_v ** 2)]
        got = sorted(v["excitation"] for v in stability_boundaries(res, parameters={"mu": mu_v, "eps": eps})["values"])
        assert np.allclose(got, pred, rtol=1e-12)
        g = lambda d: floquet_max(mathieu_rhs, np.pi, 2, (d, eps, mu_v)) - 1 - 1e-9  # noqa: E731
        lo = brentq(g, 0.8, 1.0, xtol=1e-9)
        hi = brentq(g, 1.0, 1.2, xtol=1e-9)
        # first-order theory: error O(eps^2) (N&M: delta = 1 +- eps - eps^2/8 + ...)
        assert abs(lo - pred[0]) < 0.3 * eps ** 2 and abs(hi - pred[1]) < 0.3 * eps ** 2, (lo, hi, pred)
    # damped threshold: at delta = 1 unstable for mu < 1/2, stable above
    assert floquet_max(mathieu_rhs, np.pi, 2, (1.0, eps, 0.4)) > 1
    assert floquet_max(mathieu_rhs, np.pi, 2, (1.0, eps, 0.6)) < 1


# ===================================================================== case 7
def test_combination_parametric_resonance():
    """N&M (1979) Sec. 5.7: Omega = w1 + w2 + eps sigma; unstable for sigma^2 < f12 f21/(w1 w2)."""
    s = load("combination_parametric.toml")
    res = solvability_conditions(s)
    sb = stability_boundaries(res)
    w1, w2, f12, f21 = R("w1"), R("w2"), R("f12"), R("f21")
    tb = sp.sqrt(f12 * f21 / (w1 * w2))
    assert sorted(sp.sstr(sp.simplify(r)) for r in sb["roots"]) == sorted([sp.sstr(tb), sp.sstr(-tb)])
    p = {k.name: v for k, v in s.parameters.items()}
    eps = p["eps"]

    def rhs(t, x, Om):
        u1, u2, v1, v2 = x
        c = 2 * eps * np.cos(Om * t)
        return [v1, v2, -p["w1"] ** 2 * u1 - c * (p["f11"] * u1 + p["f12"] * u2),
                -p["w2"] ** 2 * u2 - c * (p["f21"] * u1 + p["f22"] * u2)]

    def g(sigma):
        Om = p["w1"] + p["w2"] + eps * sigma
        return floquet_max(rhs, 2 * np.pi / Om, 4, (Om,)) - 1 - 1e-7

    s_mms = float(tb.subs(s.parameters))
    s_num_hi = brentq(g, 0.0, 3 * s_mms, xtol=1e-6)
    s_num_lo = brentq(g, -3 * s_mms, 0.0, xtol=1e-6)
    width_num = s_num_hi - s_num_lo
    assert abs(width_num - 2 * s_mms) / (2 * s_mms) < 2 * eps, (s_num_lo, s_num_hi, s_mms)


# ===================================================================== case 8
def test_internal_resonance_saturation():
    """N&M (1979) Sec. 6.5 (1:2 internal resonance, second mode forced): the coupled branch has
    a2 = (2 w1/|alpha1|) sqrt(4 mu1^2 + (sigma1 + sigma2)^2), independent of F (saturation)."""
    s = load("internal_resonance_saturation.toml")
    res = solvability_conditions(s)
    w1, mu1, mu2, al1, al2, F = (R(n) for n in ("w1", "mu1", "mu2", "alpha1", "alpha2", "F"))
    a1, a2 = res.a
    g = res.gamma
    # modulation equations of N&M Sec. 6.5 (w2 = 2 w1 at leading order):
    # a1' = -mu1 a1 - alpha1/(4 w1) a1 a2 sin(g2),  a2' = -mu2 a2 + alpha2/(4 w2) a1^2 sin(g2) + F/(2 w2) sin(g1)
    assert sp.simplify(res.polar[0] - (-mu1 * a1 - al1 / (4 * w1) * a1 * a2 * sp.sin(g[1]))) == 0
    assert sp.simplify(res.polar[1] - (-mu2 * a2 + al2 / (8 * w1) * a1 ** 2 * sp.sin(g[1]) + F / (4 * w1) * sp.sin(g[0]))) == 0
    p = {k.name: v for k, v in s.parameters.items()}
    sat = lambda s1, s2: 2 * p["w1"] / abs(p["alpha1"]) * np.sqrt(4 * p["mu1"] ** 2 + (s1 + s2) ** 2)  # noqa: E731
    for F_v in (0.5, 1.0):
        st = steady_states(res, [0.0, 0.2], detuning="sigma2", parameters={"sigma1": 0.0, "F": F_v})
        coupled = [x for x in st if x.amplitudes[0] > 1e-6 and x.stable]
        assert coupled
        for x in coupled:
            assert abs(x.amplitudes[1] - sat(0.0, x.detuning)) < 1e-8
    # numeric: long integration of the 2-DOF equations, sigma1 = sigma2 = 0; a2 saturates at 4 mu1 w1/alpha1
    eps = 0.05
    mu = 0.2
    for F_v in (1.5, 2.5):
        def rhs(t, x):
            u1, u2, v1, v2 = x
            return [v1, v2, -u1 - eps * (2 * mu * v1 + u1 * u2),
                    -4 * u2 - eps * (2 * mu * v2 + u1 ** 2 - F_v * np.cos(2 * t))]
        T = 1500.0
        t = np.linspace(T - 20 * np.pi, T, 4000, endpoint=False)
        y = solve_ivp(rhs, (0, T), [0.1, 0.0, 0.0, 0.0], t_eval=t, rtol=1e-8, atol=1e-10, method="DOP853").y
        a2_num = 2 * abs(np.mean(y[1] * np.exp(-2j * t)))
        a1_num = 2 * abs(np.mean(y[0] * np.exp(-1j * t)))
        a2_mms = 2 * 1.0 / 1.0 * np.sqrt(4 * mu ** 2)
        assert a1_num > 0.1  # the first mode is excited through the internal resonance
        assert abs(a2_num - a2_mms) / a2_mms < 3 * eps, (F_v, a2_num, a2_mms)


def test_mathieu_second_order_transition_curves():
    """N&M (1979) Sec. 5.2: delta = 1 ± eps - eps^2/8 + O(eps^3) (second order); Floquet reference."""
    s = load("mathieu.toml")
    res = solvability_conditions(s, order=2)
    sb = stability_boundaries(res, parameters={"mu": 0.0, "eps": 0.1})
    eps, mu = R("eps"), R("mu")
    assert len(sb["roots"]) == 2  # the two 1/eps roots are dropped, with a note each
    assert sum("grows like 1/eps" in n for n in sb["notes"]) == 2
    series = sorted((sp.series(r.subs(mu, 0), eps, 0, 2).removeO() for r in sb["roots"]), key=lambda e: float(e.subs(eps, 0)))
    assert sp.simplify(series[0] - (-1 - eps / 8)) == 0 and sp.simplify(series[1] - (1 - eps / 8)) == 0
    got = sorted(v["excitation"] for v in sb["values"])
    g = lambda d: floquet_max(mathieu_rhs, np.pi, 2, (d, 0.1, 0.0)) - 1 - 1e-9  # noqa: E731
    num = [brentq(g, 0.8, 1.0, xtol=1e-10), brentq(g, 1.0, 1.2, xtol=1e-10)]
    # second order: error O(eps^3) (first order had -eps^2/8 = -1.25e-3)
    assert max(abs(a - b) for a, b in zip(got, num)) < 0.1 * 0.1 ** 2, (got, num)
