"""Numeric continuation branches against the multiple-scales relations (issue 6 §4).

For every textbook case of ``examples/oscillators/*.toml`` the NUMERIC branch
(:mod:`motorlink.numeric`: collocation, pseudo-arclength continuation, Floquet multipliers,
branch switching) is compared with the MULTIPLE-SCALES relation (:mod:`motorlink.perturbation`)
derived from the same file, at the file's eps and at a smaller one.  Neither engine is a
reference for the other by itself: the reference is the ORDER of the expansion.  A first-order
relation is wrong by O(eps) (relative, in amplitude and detuning sigma = (Omega - Omega_r)/eps),
a second-order one by O(eps^2), so the difference must shrink by ~2 (resp. ~4) when eps is
halved; the constants are stated per test with the measured value.  Where the textbook gives
the next term (Duffing backbone: Lindstedt-Poincare omega = 1 + 3/8 eps A^2 - 21/256 eps^2 A^4,
Nayfeh 1981 §4.1 / Nayfeh & Mook 1979 §4.1.1; Mathieu: delta = 1 +- eps - eps^2/8, N&M §5.2) the
difference is checked against that term itself.

Discretisation errors of the numeric branches (collocation N = 20..30, d = 4) are < 1e-7,
far below every eps-error tested here (tests/test_numeric_duffing.py, and the Radau/Legendre
test at the end of this file).
"""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from scipy.optimize import brentq

import motorlink.numeric as mn
from motorlink.numeric.collocation import CollocationDiscretization
from motorlink.perturbation import (
    FrequencyResponseRelation,
    WeaklyNonlinearSystem,
    solvability_conditions,
    stability_boundaries,
    steady_states,
)

EX = Path(__file__).resolve().parents[1] / "examples" / "oscillators"
CONT = mn.ContinuationOptions(step=0.02, max_step=0.05)


@lru_cache(maxsize=None)
def mms(name: str, order: int | None = None):
    """(system, solvability result, relation or None) of an oscillator file."""
    system = WeaklyNonlinearSystem.from_file(EX / f"{name}.toml")
    res = solvability_conditions(system, order=order)
    try:
        rel = FrequencyResponseRelation.from_solvability(res)
    except Exception:  # several phases / no detuning: steady_states or backbone instead
        rel = None
    return system, res, rel


@lru_cache(maxsize=None)
def problem(name: str, frequency: str | None = None):
    return mn.problem_from_oscillator_file(EX / f"{name}.toml", frequency=frequency)


def rel_err(num, ref):
    return abs(num - ref) / abs(ref)


def segment(frc, lo, hi):
    """Indices lo..hi of a branch, sorted by parameter (a single-valued piece)."""
    idx = np.arange(lo, hi)
    return idx[np.argsort(frc.parameter[idx])]


def orbit_at(frc, lam, seg):
    """The branch's orbit at parameter ``lam`` on the piece ``seg``: Newton at fixed lam from the
    nearest branch point (no interpolation error; continuation points are sparse in sigma)."""
    seg = np.asarray(seg)
    assert frc.parameter[seg].min() <= lam <= frc.parameter[seg].max(), (lam, frc.parameter[seg].min(),
                                                                        frc.parameter[seg].max())
    i = seg[int(np.argmin(abs(frc.parameter[seg] - lam)))]
    w = np.array(frc.solutions[i], dtype=float)
    w[-1] = lam
    w, _ = frc.discretization.solve_fixed(w)
    return w


def harmonic_at(frc, lam, seg, k=1, state=0):
    """|harmonic k| of ``state`` (of the response period) of the orbit at ``lam`` on ``seg``."""
    return float(abs(frc.discretization.harmonics(orbit_at(frc, lam, seg), k)[k, state]))


# =========================================================== case 3: damped Duffing, primary
@lru_cache(maxsize=None)
def duffing_primary(eps: float, method: str = "collocation"):
    kw = {"harmonic_balance": mn.HarmonicBalanceOptions(harmonics=9)} if method == "harmonic_balance" else {}
    return mn.frequency_response(problem("duffing_primary"), "Omega", (1 - eps, 1 + 1.5 * eps), method=method,
                                 params={"eps": eps}, options=CONT, **kw)


def primary_errors(eps):
    """Relative errors of peak (a, sigma) and of both folds (a, sigma), numeric vs MMS."""
    _, _, rel = mms("duffing_primary")
    frc = duffing_primary(eps)
    assert frc.status == "success" and len(frc.folds) == 2 and len(frc.points_of("peak")) == 1
    pk, pk_m = frc.points_of("peak")[0], rel.peak()
    folds = sorted(frc.folds, key=lambda s: s.parameter)
    folds_m = rel.folds()
    assert len(folds_m) == 2
    out = {"peak_a": rel_err(pk.first_harmonic[0], pk_m["a"]),
           "peak_sigma": rel_err((pk.parameter - 1) / eps, pk_m["sigma"])}
    for k, (f, fm) in enumerate(zip(folds, folds_m)):  # both sorted by detuning
        out[f"fold{k}_a"] = rel_err(f.first_harmonic[0], fm["a"])
        out[f"fold{k}_sigma"] = rel_err((f.parameter - 1) / eps, fm["sigma"])
    return out


def test_duffing_primary_peak_and_folds_first_order():
    """N&M (1979) §4.1.1 relation (engine) vs the continuation branch at eps = 0.1 (file) and 0.05.

    First order: relative errors O(eps).  Measured at eps = 0.1: peak a 4.9 %, peak sigma 12 %,
    jump-up fold sigma 2 %, jump-down fold sigma 11 %; all halve with eps (ratios 1.8-2.0).
    Tolerance: 1.5 eps each, ratio in (1.6, 2.4).
    """
    e1, e2 = primary_errors(0.1), primary_errors(0.05)
    for key in e1:
        assert e1[key] < 1.5 * 0.1, (key, e1[key])
        assert e2[key] < 1.5 * 0.05, (key, e2[key])
        if e1[key] > 0.01:  # ratios are only meaningful well above the O(eps^2) remainder
            assert 1.6 < e1[key] / e2[key] < 2.4, (key, e1[key], e2[key])


def test_duffing_primary_middle_branch_unstable_in_both_engines():
    """Stability along the whole numeric branch (Floquet) = MMS stability (slow-flow eigenvalues)
    of the MMS state nearest in amplitude; the middle branch between the folds is unstable in both.
    At sigma = 0.45 (inside both fold intervals) the three amplitudes agree to O(eps)."""
    eps = 0.1
    _, _, rel = mms("duffing_primary")
    frc = duffing_primary(eps)
    sig = (frc.parameter - 1) / eps
    i1, i2 = sorted(s.index for s in frc.folds)
    assert not frc.stable[i1 + 1:i2].any() and frc.stable[:i1].all() and frc.stable[i2 + 1:].all()
    fold_sig = [(s.parameter - 1) / eps for s in frc.folds] + [f["sigma"] for f in rel.folds()]
    checked = 0
    for i in range(len(frc)):
        if min(abs(sig[i] - f) for f in fold_sig) < 0.03:
            continue  # near a fold the two engines' folds are O(eps) apart: the branch labels differ
        d = rel.amplitudes([sig[i]])
        j = int(np.argmin(abs(d["a"] - frc.first_harmonic[i, 0])))
        assert bool(d["stable"][j]) == bool(frc.stable[i]), (sig[i], frc.first_harmonic[i, 0], d)
        checked += 1
    assert checked > 0.5 * len(frc)  # continuation puts many points near the folds
    # three states at sigma = 0.45: lower / middle / upper
    d = rel.amplitudes([0.45])
    assert len(d["a"]) == 3 and list(d["stable"][np.argsort(d["a"])]) == [True, False, True]
    segs = [segment(frc, 0, i1 + 1), segment(frc, i1, i2 + 1), segment(frc, i2, len(frc))]
    num = sorted(harmonic_at(frc, 1 + eps * 0.45, s) for s in segs)
    for a_n, a_m in zip(num, np.sort(d["a"])):
        assert rel_err(a_n, a_m) < 1.0 * eps, (num, d["a"])


def test_duffing_primary_harmonic_balance_sees_the_same_mms_error():
    """HB (H = 9) and collocation branches agree to 1e-6, so the O(eps) difference to the MMS
    relation belongs to the expansion, not to one discretisation."""
    c, h = duffing_primary(0.1), duffing_primary(0.1, "harmonic_balance")
    for kind in ("fold", "peak"):
        np.testing.assert_allclose(sorted(s.parameter for s in c.points_of(kind)),
                                   sorted(s.parameter for s in h.points_of(kind)), atol=1e-6)
    assert c.peak()[1] == pytest.approx(h.peak()[1], abs=1e-6)


# ================================================================ case 1: Duffing backbone
def backbone_errors(name, eps):
    """(a1, omega_num - omega_mms(a1)) along the numeric backbone (no interpolation)."""
    system, res, _ = mms(name)
    bb = mn.backbone(problem(name, frequency="w0"), amplitude_max=1.0, params={"eps": eps})
    assert bb.status == "success" and bb.first_harmonic[-1, 0] == pytest.approx(1.0, abs=1e-8)
    vals = {k: v for k, v in system.parameters.items() if k.name != "eps"}
    vals[sp.Symbol("eps", real=True)] = eps
    f = sp.lambdify(res.a[0], res.backbone(0).subs(vals), "numpy")
    a = bb.first_harmonic[:, 0]
    keep = a > 0.3
    return a[keep], bb.parameter[keep] - f(a[keep]), bb.parameter[keep]


def test_duffing_backbone_error_is_the_second_order_lindstedt_term():
    """omega_MMS = w0 + 3 eps alpha a^2/(8 w0) (N&M Eq. 4.1.12) is first order: its error is
    O(eps^2).  Lindstedt-Poincare (Nayfeh 1981 §4.1): omega = 1 + 3/8 eps A^2 - 21/256 eps^2 A^4
    with x(0) = A and x = A cos + eps A^3/32 (cos 3 - cos), so in the first-harmonic amplitude
    a1 = A - eps A^3/32 the error is -15/256 eps^2 a1^4 + O(eps^3).
    Measured at a1 = 1: -5.71e-4 (eps 0.1), -1.446e-4 (eps 0.05) vs -5.86e-4, -1.465e-4.
    Tolerance: within 10 % of -15/256 eps^2 a^4 at every point with a1 > 0.3."""
    ratios = []
    for eps in (0.1, 0.05):
        a, err, _ = backbone_errors("duffing_backbone", eps)
        pred = -15 / 256 * eps**2 * a**4
        assert np.all(np.abs(err - pred) < 0.1 * np.abs(pred)), np.max(np.abs(err / pred - 1))
        ratios.append(err[-1])
    assert 3.6 < ratios[0] / ratios[1] < 4.4


def test_quadratic_cubic_backbone_second_order():
    """Nayfeh (1981) §6.4: omega = w0 + eps^2 (9 alpha3 w0^2 - 10 alpha2^2) a^2/(24 w0^3) at second
    order.  u -> -u, eps -> -eps leaves the equation unchanged, so omega(a) is even in eps and the
    remainder is O(eps^4 a^4): the relative error of the frequency shift is O(eps^2).
    Measured at a = 1: 2.22e-4 (eps 0.2), 1.46e-5 (eps 0.1), ratio 15.2; error / (eps^4 a^4)
    = 0.14-0.15.  Tolerance |err| < 0.3 eps^4 a^4, ratio in (12, 20); and the shift itself is
    > 20x the error (a first-order omega = w0 would be wrong)."""
    last = []
    for eps in (0.2, 0.1):
        a, err, w = backbone_errors("quadratic_cubic_backbone", eps)
        assert np.all(np.abs(err) < 0.3 * eps**4 * a**4)
        assert np.all(np.abs(w - 1.0) > 20 * np.abs(err))
        last.append(err[-1])
    assert 12 < last[0] / last[1] < 20


# ============================================================ case 4a: Duffing super-harmonic
@lru_cache(maxsize=None)
def superharmonic(eps):
    frc = mn.frequency_response(problem("duffing_superharmonic"), "Omega", ((1 - 2 * eps) / 3, (1 + 4 * eps) / 3),
                                params={"eps": eps}, options=CONT)
    return frc


def superharmonic_errors(eps):
    _, _, rel = mms("duffing_superharmonic")
    frc = superharmonic(eps)
    assert frc.status == "success" and len(frc.folds) == 2
    i1, i2 = sorted(s.index for s in frc.folds)
    out = {}
    for s0 in (-1.0, 0.5, 1.0, 3.0):  # single-valued part of the response
        seg = segment(frc, 0, i1 + 1) if s0 < 1.2 else segment(frc, i2, len(frc))
        d = rel.amplitudes([s0])
        assert len(d["a"]) == 1 and d["stable"][0]
        out[f"a(sigma={s0})"] = rel_err(harmonic_at(frc, (1 + eps * s0) / 3, seg, 3), d["a"][0])
    folds = sorted(frc.folds, key=lambda s: s.parameter)
    folds_m = rel.folds()
    assert len(folds_m) == 2
    for k, (f, fm) in enumerate(zip(folds, folds_m)):
        out[f"fold{k}_sigma"] = rel_err((3 * f.parameter - 1) / eps, fm["sigma"])
        out[f"fold{k}_a"] = rel_err(abs(frc.discretization.harmonics(f.solution, 3)[3, 0]), fm["a"])
    return out


def test_duffing_superharmonic_first_order():
    """N&M (1979) §4.1.2 (3 Omega = w0 + eps sigma, hard forcing F = 1): the 3 Omega harmonic of
    the numeric branch vs the MMS amplitude a, at eps = 0.02 (file) and 0.01.
    First order: O(eps).  Measured error / eps at eps = 0.02, 0.01, 0.005: off-resonance amplitudes
    0.5-3.6 (constant in eps), jump-up fold sigma 3.8, 3.9, 4.0 and a 3.1, 3.2, 3.2; jump-down fold
    (the peak, a = 1.78) sigma 13, 16, 19 and a 9.7, 11.9, 13.5 (21 at eps = 0.0025): the O(eps)
    constant is large at the peak and the eps^2 term opposes it, so the error ratio there is 1.6
    at these eps.  Tolerance: 5 eps off the peak and at the jump-up fold, 25 eps at the jump-down
    fold; every error shrinks by a factor in (1.5, 2.6) from eps = 0.02 to 0.01."""
    e1, e2 = superharmonic_errors(0.02), superharmonic_errors(0.01)
    for key in e1:
        lim = 25 if key.startswith("fold1") else 5
        assert e1[key] < lim * 0.02 and e2[key] < lim * 0.01, (key, e1[key], e2[key])
        assert 1.5 < e1[key] / e2[key] < 2.6, (key, e1[key], e2[key])


# ======================================================== case 5a: quadratic super-harmonic
def quadratic_superharmonic_errors(eps):
    _, _, rel = mms("quadratic_superharmonic")
    frc = mn.frequency_response(problem("quadratic_superharmonic"), "Omega", ((1 - 2 * eps) / 2, (1 + 2 * eps) / 2),
                                params={"eps": eps}, options=CONT)
    assert frc.status == "success" and not frc.folds
    seg = segment(frc, 0, len(frc))
    out = {}
    for s0 in (-1.0, 0.0, 0.5, 1.0):
        d = rel.amplitudes([s0])
        assert len(d["a"]) == 1
        out[s0] = rel_err(harmonic_at(frc, (1 + eps * s0) / 2, seg, 2), d["a"][0])  # the 2 Omega harmonic
    return out


def test_quadratic_superharmonic_first_order():
    """N&M (1979) §4.3 (2 Omega = w0 + eps sigma): a^2 (mu^2 + sigma^2) = alpha2^2 Lambda^4/w0^2 (engine)
    vs the 2 Omega harmonic of the numeric branch, eps = 0.05 (file) and 0.025.  First order:
    O(eps), measured error / eps 0.23-0.57 at sigma = -1, 0.5, 1.  At the peak sigma = 0 the
    O(eps) shift of the resonance moves a only at O(eps^2) (da/dsigma = 0): measured error / eps^2
    25, 30, 32 at eps = 0.05, 0.025, 0.0125.  Tolerance: eps and ratio in (1.6, 2.6) off the
    peak; 40 eps^2 and ratio in (2.9, 4.5) at the peak."""
    e1, e2 = quadratic_superharmonic_errors(0.05), quadratic_superharmonic_errors(0.025)
    for s0 in (-1.0, 0.5, 1.0):
        assert e1[s0] < 0.05 and e2[s0] < 0.025, (s0, e1[s0], e2[s0])
        assert 1.6 < e1[s0] / e2[s0] < 2.6, (s0, e1[s0], e2[s0])
    assert e1[0.0] < 40 * 0.05**2 and e2[0.0] < 40 * 0.025**2, (e1[0.0], e2[0.0])
    assert 2.9 < e1[0.0] / e2[0.0] < 4.5, (e1[0.0], e2[0.0])


# ============================================================== case 4b: Duffing sub-harmonic
def mms_orbit_guess(system, rel, sigma, eps, m, forcing_frequency_factor):
    """Collocation start from the MMS solution u = a cos(Omega t/m - gamma/m) + 2 Lambda cos(Omega t)."""
    P = {k.name: v for k, v in system.parameters.items()}
    d = rel.amplitudes([sigma])
    amp = float(d["a"][d["stable"]][0])
    cg = sp.lambdify((rel.amplitude, rel.detuning), rel.cos_gamma.subs(system.parameters))
    sg = sp.lambdify((rel.amplitude, rel.detuning), rel.sin_gamma.subs(system.parameters))
    gam = float(np.arctan2(sg(amp, sigma), cg(amp, sigma)))
    Om = forcing_frequency_factor * P["w0"] + eps * sigma
    Lam = P["F"] / (2 * (P["w0"] ** 2 - Om**2))
    tau = np.linspace(0, 1, 401)
    t = tau * 2 * np.pi * m / Om
    w = Om / m
    X = np.column_stack([amp * np.cos(w * t - gam / m) + 2 * Lam * np.cos(Om * t),
                         -w * amp * np.sin(w * t - gam / m) - 2 * Lam * Om * np.sin(Om * t)])
    return Om, (tau, X)


@lru_cache(maxsize=None)
def subharmonic(eps):
    """Period-3 orbits (PeriodicProblem.subharmonic = 3) continued in Omega from the MMS guess at
    sigma = 3.8 on the upper branch, down through the fold and back along the lower branch."""
    system, _, rel = mms("duffing_subharmonic")
    pr = problem("duffing_subharmonic").with_subharmonic(3)
    Om, samples = mms_orbit_guess(system, rel, 3.8, eps, 3, 3.0)
    disc = CollocationDiscretization(pr, "Omega", params={"eps": eps}, options=mn.CollocationOptions(intervals=30))
    w0 = disc.initial_guess(Om, samples)
    return mn.continue_branch(disc, w0, lam_range=(3.0, 3 + 4 * eps),
                              options=mn.ContinuationOptions(step=0.02, max_step=0.05, direction=-1))


def subharmonic_errors(eps):
    _, _, rel = mms("duffing_subharmonic")
    frc = subharmonic(eps)
    assert frc.status == "success" and len(frc.folds) == 1 and frc.discretization.problem.subharmonic == 3
    fold = frc.folds[0]
    i = fold.index
    upper, lower = segment(frc, 0, i + 1), segment(frc, i, len(frc))
    # Floquet: the upper branch is stable, the lower one unstable (a saddle), as in the slow flow
    assert frc.stable[:i].all() and not frc.stable[i + 1:].any()
    true_fold = min(rel.folds(), key=lambda f: f["sigma"])  # the saddle-node
    out = {"fold_sigma": rel_err((fold.parameter - 3) / eps, true_fold["sigma"]),
           "fold_a": rel_err(fold.first_harmonic[0], true_fold["a"])}
    for s0 in (1.0, 2.0, 3.0):
        d = rel.amplitudes([s0])
        assert len(d["a"]) == 2 and list(d["stable"][np.argsort(d["a"])]) == [False, True]
        lo_m, up_m = np.sort(d["a"])
        out[f"upper(sigma={s0})"] = rel_err(harmonic_at(frc, 3 + eps * s0, upper), up_m)
        out[f"lower(sigma={s0})"] = rel_err(harmonic_at(frc, 3 + eps * s0, lower), lo_m)
    return out


def test_duffing_subharmonic_period3_branch_first_order():
    """N&M (1979) §4.1.3 (Omega = 3 w0 + eps sigma): the 1/3 sub-harmonic (first harmonic of the
    period-3 orbit) vs the MMS relation, eps = 0.05 (file) and 0.025.  First order: O(eps).
    Measured error / eps (eps = 0.05, 0.025, 0.0125): fold sigma 0.68, 0.70, 0.71, fold a 0.30,
    0.31, 0.32, upper branch (sigma = 1, 2, 3) 0.27-0.38, lower branch 1.05-1.66.
    Tolerance 2.5 eps, ratio in (1.6, 2.5)."""
    e1, e2 = subharmonic_errors(0.05), subharmonic_errors(0.025)
    for key in e1:
        assert e1[key] < 2.5 * 0.05 and e2[key] < 2.5 * 0.025, (key, e1[key], e2[key])
        assert 1.6 < e1[key] / e2[key] < 2.5, (key, e1[key], e2[key])


def test_duffing_subharmonic_mms_reports_only_true_folds():
    _, _, rel = mms("duffing_subharmonic")
    assert len(subharmonic(0.05).folds) == 1
    folds = rel.folds()
    for f in folds:  # a fold (saddle-node) has a zero eigenvalue of the slow-flow Jacobian
        _, ev = rel.stability([f["a"]], [f["sigma"]])
        assert np.min(np.abs(ev)) < 1e-8, f
    assert len(folds) == 1


# ===================================================== case 5b: quadratic sub-harmonic (PD)
@lru_cache(maxsize=None)
def quadratic_sub(eps):
    frc = mn.frequency_response(problem("quadratic_subharmonic"), "Omega", (2 - 2 * eps, 2 + 2 * eps),
                                params={"eps": eps}, options=CONT)
    pd = sorted(frc.points_of("period_doubling"), key=lambda s: s.parameter)
    two = mn.switch_branch(frc, pd[0], lam_range=(2 - 2 * eps, 2 + 2 * eps),
                           options=mn.ContinuationOptions(step=0.01, max_step=0.05, max_points=60))
    return frc, pd, two


def test_quadratic_subharmonic_period_doubling_boundaries():
    """N&M (1979) §4.3 (Omega = 2 w0 + eps sigma): the period-1 response loses stability through a
    multiplier -1 at sigma = +-2 sqrt(alpha2^2 Lambda^2/w0^2 - mu^2) (engine: stability_boundaries).
    First order: each boundary is off by O(eps) — a common shift of the centre of the interval
    (measured -0.0315 at eps 0.05, -0.0156 at 0.025) — while the half-width is right to O(eps^2)
    (measured 0.53 %, 0.13 %: ratio 4.0).  Tolerance: boundaries 1.5 eps relative and ratio in
    (1.6, 2.5); centre |c| < eps; half-width < 4 eps^2 relative, ratio in (3, 5)."""
    _, res, _ = mms("quadratic_subharmonic")
    errs = {}
    for eps in (0.05, 0.025):
        frc, pd, _ = quadratic_sub(eps)
        assert len(pd) == 2
        for s in pd:  # a real multiplier at -1
            assert np.min(np.abs(s.multipliers + 1)) < 1e-8
        num = [(s.parameter - 2) / eps for s in pd]
        ref = sorted(v["sigma"] for v in stability_boundaries(res, parameters={"eps": eps})["values"])
        b = [rel_err(n, r) for n, r in zip(num, ref)]
        assert max(b) < 1.5 * eps, (num, ref)
        centre = 0.5 * (num[0] + num[1])
        assert abs(centre) < eps
        hw = rel_err(0.5 * (num[1] - num[0]), 0.5 * (ref[1] - ref[0]))
        assert hw < 4 * eps**2, hw
        # inside the interval the period-1 orbit is unstable, outside stable (Floquet)
        sig = (frc.parameter - 2) / eps
        inside = (sig > num[0] + 1e-6) & (sig < num[1] - 1e-6)
        outside = (sig < num[0] - 1e-6) | (sig > num[1] + 1e-6)
        assert not frc.stable[inside].any() and frc.stable[outside].all()
        errs[eps] = (b, abs(centre), hw)
    (b1, c1, h1), (b2, c2, h2) = errs[0.05], errs[0.025]
    assert all(1.6 < x / y < 2.5 for x, y in zip(b1, b2)) and 1.6 < c1 / c2 < 2.5
    assert 3 < h1 / h2 < 5


def test_quadratic_subharmonic_period_two_branch_by_switching():
    """Branch switching at the period doubling onto the period-2 (Omega/2) orbit.  At first order
    the MMS slow flow of this case is linear in the amplitude: sub-harmonic states exist only ON
    the boundary, the bifurcating branch is vertical in (sigma, a).  Numerically its sigma moves
    by O(eps a^2) (measured -0.87 eps a^2 and -0.83 eps a^2 at a ~ 0.33): tolerance
    |delta sigma| < 1.5 eps a^2 and ratio in (1.6, 2.5)."""
    shifts = []
    for eps in (0.05, 0.025):
        _, pd, two = quadratic_sub(eps)
        assert two.discretization.problem.subharmonic == 2
        a = two.first_harmonic[:, 0]  # harmonic at Omega/2
        assert a[0] < 1e-8 and a.max() > 0.3
        k = int(np.argmin(abs(a - 0.3)))
        ds = (two.parameter[k] - pd[0].parameter) / eps
        assert abs(ds) < 1.5 * eps * a[k] ** 2, (ds, a[k])
        shifts.append(abs(ds) / a[k] ** 2)
    assert 1.6 < shifts[0] / shifts[1] < 2.5


# ================================================================= case 6: Mathieu tongue
@lru_cache(maxsize=None)
def mathieu_problem(tmp_dir: str):
    """The Mathieu file with its excitation cos(2 t) written cos(Omega t), Omega = 2 (the numeric
    engine needs a named frequency parameter; the equation is unchanged)."""
    txt = (EX / "mathieu.toml").read_text()
    assert txt.count("cos(2*t)") == 1
    txt = txt.replace("cos(2*t)", "cos(Omega*t)").replace("[parameters]\n", "[parameters]\nOmega = 2.0\n")
    path = Path(tmp_dir) / "mathieu_omega.toml"
    path.write_text(txt)
    return mn.problem_from_oscillator_file(path)


def test_mathieu_transition_curves_from_floquet_multipliers(tmp_path_factory):
    """Continuation of the trivial orbit in delta; the transition curves are the located period
    doublings (multiplier -1, period 2 pi).  MMS first order delta = 1 +- eps sqrt(1 - 4 mu^2)
    (N&M §5.2-5.3): error O(eps^2), for mu = 0 equal to -eps^2/8 (+- eps^3/64) (N&M §5.2);
    second order (engine, order=2): error O(eps^3).
    Measured (mu = 0, eps 0.1): first-order errors -1.234e-3 / -1.266e-3 (-eps^2/8 = -1.25e-3),
    second order 4.4e-5 / 5.0e-5; eps 0.05: -3.1e-4 / -3.1e-4 and 5.7e-6 / 6.0e-6.
    Tolerance: first order within 0.3 eps^3 of -eps^2/8 (mu = 0), < 0.2 eps^2 (mu = 0.3), ratio in
    (3.5, 4.5); second order < 0.1 eps^3, ratio in (6, 10)."""
    pr = mathieu_problem(str(tmp_path_factory.mktemp("mathieu")))
    _, r1, _ = mms("mathieu", 1)
    _, r2, _ = mms("mathieu", 2)
    for mu in (0.0, 0.3):
        e1, e2 = {}, {}
        for eps in (0.1, 0.05):
            frc = mn.frequency_response(pr, "delta", (1 - 2 * eps, 1 + 2 * eps), params={"eps": eps, "mu": mu},
                                        options=CONT)
            num = np.array(sorted(s.parameter for s in frc.points_of("period_doubling")))
            assert len(num) == 2
            p = {"eps": eps, "mu": mu}
            ref1 = np.array(sorted(v["excitation"] for v in stability_boundaries(r1, parameters=p)["values"]))
            ref2 = np.array(sorted(v["excitation"] for v in stability_boundaries(r2, parameters=p)["values"] if v))
            e1[eps], e2[eps] = num - ref1, num - ref2
            if mu == 0.0:
                assert np.all(np.abs(e1[eps] + eps**2 / 8) < 0.3 * eps**3), e1[eps]
            assert np.all(np.abs(e1[eps]) < 0.2 * eps**2), e1[eps]
            assert np.all(np.abs(e2[eps]) < 0.1 * eps**3), e2[eps]
        r = np.abs(e1[0.1] / e1[0.05])
        assert np.all((3.5 < r) & (r < 4.5)), r
        r = np.abs(e2[0.1] / e2[0.05])
        assert np.all((6 < r) & (r < 10)), r


# ============================================================= case 7: combination parametric
def combination_boundaries(eps):
    """Edges of the instability interval of the trivial orbit near Omega = w1 + w2, bisected on
    the numeric engine's Floquet multipliers (collocation monodromy)."""
    W = 3.3  # w1 + w2
    disc = mn.make_discretization(problem("combination_parametric"), "Omega", params={"eps": eps}).build()

    def growth(s):
        return np.abs(disc.multipliers(disc.initial_guess(W + eps * s))).max() - 1 - 1e-9

    assert growth(0.0) > 0 and growth(-2.0) < 0 and growth(2.0) < 0
    return brentq(growth, -2.0, 0.0, xtol=1e-10), brentq(growth, 0.0, 2.0, xtol=1e-10)


def test_combination_parametric_resonance_boundaries():
    """N&M (1979) §5.7: unstable for sigma^2 < f12 f21/(w1 w2) (engine: stability_boundaries).
    First order: boundaries O(eps) off (a shift of the centre: measured 3.1e-4 at eps 0.05,
    1.5e-4 at 0.025), half-width O(eps^2) (1.1e-4 -> 2.8e-5).  Tolerance: 0.1 eps relative per
    boundary, centre ratio in (1.6, 2.5), half-width < 0.1 eps^2 and ratio in (3, 5)."""
    _, res, _ = mms("combination_parametric")
    out = {}
    for eps in (0.05, 0.025):
        lo, hi = combination_boundaries(eps)
        ref = sorted(v["sigma"] for v in stability_boundaries(res, parameters={"eps": eps})["values"])
        assert rel_err(lo, ref[0]) < 0.1 * eps and rel_err(hi, ref[1]) < 0.1 * eps
        hw = abs(0.5 * (hi - lo) - ref[1])
        assert hw < 0.1 * eps**2
        out[eps] = (abs(0.5 * (hi + lo)), hw)
    assert 1.6 < out[0.05][0] / out[0.025][0] < 2.5
    assert 3 < out[0.05][1] / out[0.025][1] < 5


def test_combination_parametric_neimark_sacker_points_are_located():
    eps = 0.05
    frc = mn.frequency_response(problem("combination_parametric"), "Omega", (3.3 - 2 * eps, 3.3 + 2 * eps),
                                params={"eps": eps}, options=CONT)
    ns = sorted((s.parameter - 3.3) / eps for s in frc.points_of("neimark_sacker"))
    np.testing.assert_allclose(ns, combination_boundaries(eps), atol=1e-4)


# ================================================ case 8: 1:2 internal resonance, saturation
@lru_cache(maxsize=None)
def saturation(eps, s1=0.0, s2=0.2):
    """Period-1 branch (u1 = 0) continued in F; at the period doubling the first mode takes over
    (switch onto the period-2 branch: u1 at Omega/2, u2 at Omega)."""
    pr = problem("internal_resonance_saturation")
    p = {"eps": eps, "w2": 2 + eps * s1, "Omega": 2 + eps * (s1 + s2)}
    frc = mn.frequency_response(pr, "F", (0.01, 1.0), params=p, options=CONT)
    pd = frc.points_of("period_doubling")
    two = mn.switch_branch(frc, pd[0], lam_range=(0.01, 1.0), options=CONT)
    return frc, pd, two


def saturation_errors(eps, s1=0.0, s2=0.2):
    _, res, _ = mms("internal_resonance_saturation")
    frc, pd, two = saturation(eps, s1, s2)
    assert frc.status == "success" and len(pd) == 1 and two.status == "success"
    assert two.discretization.problem.subharmonic == 2

    def states(F):
        st = steady_states(res, [s2], detuning="sigma2", parameters={"sigma1": s1, "F": F, "eps": eps}, radius=3.0)
        single = [x for x in st if x.amplitudes[0] == 0.0]
        coupled = [x for x in st if x.amplitudes[0] > 1e-6 and x.stable]
        assert len(single) == 1 and len(coupled) == 1
        return single[0], coupled[0]

    single, coupled = states(0.5)
    a2_sat = coupled.amplitudes[1]
    F_c = 0.5 * a2_sat / single.amplitudes[1]  # single-mode a2 is linear in F
    assert not single.stable  # above the threshold the single-mode state is unstable
    out = {"F_pd": rel_err(pd[0].parameter, F_c), "a2_pd": rel_err(pd[0].first_harmonic[1], a2_sat)}
    k0 = int(np.argmin(two.parameter))
    seg = np.arange(k0, len(two))  # F increasing from the turning point on
    assert np.all(np.diff(two.parameter[seg]) > 0)
    for F in (0.5, 1.0):
        _, c = states(F)
        a1 = harmonic_at(two, F, seg, 1, 0)  # u1 at Omega/2
        a2 = harmonic_at(two, F, seg, 2, 1)  # u2 at Omega
        out[f"a1(F={F})"] = rel_err(a1, c.amplitudes[0])
        out[f"a2(F={F})"] = rel_err(a2, c.amplitudes[1])
        i = seg[int(np.argmin(abs(two.parameter[seg] - F)))]
        assert bool(two.stable[i]) == c.stable
    return out


def test_internal_resonance_saturation_first_order():
    """N&M (1979) §6.5: the single-mode response a2 ~ F loses stability (numeric: period doubling,
    the first mode at Omega/2 appears) when a2 reaches the saturation value
    (2 w1/alpha1) sqrt(4 mu1^2 + (sigma1 + sigma2)^2) = 0.4472; beyond, a2 stays near it while a1
    grows.  MMS values from the engine's steady_states (sigma1 = 0, sigma2 = 0.2).
    First order: O(eps).  Measured at eps = 0.05: F_pd 0.44 %, a2_pd 0.18 %, a1 / a2 on the coupled
    branch 0.2-6.6 % (largest at F = 1, a1 = 1.6); halved at eps = 0.025.
    Tolerance 1.5 eps, ratio in (1.6, 2.6)."""
    e1, e2 = saturation_errors(0.05), saturation_errors(0.025)
    for key in e1:
        assert e1[key] < 1.5 * 0.05 and e2[key] < 1.5 * 0.025, (key, e1[key], e2[key])
        assert 1.6 < e1[key] / e2[key] < 2.6, (key, e1[key], e2[key])


# ======================================================== Radau IIA vs Gauss-Legendre points
def test_radau_collocation_against_gauss_legendre_on_duffing_benchmark():
    """NLvib Duffing benchmark (q'' + 0.05 q' + q + 0.1 q^3 = 0.18 cos Omega t).  Reference: Gauss-
    Legendre N = 40, d = 6.  Radau IIA of degree d has order 2d - 1 = 7 (Hairer & Wanner II, §IV.5),
    Gauss-Legendre 2d = 8: doubling N must cut the Radau error of the peak amplitude by ~2^7
    (measured 4.6e-5 -> 3.7e-7, ratio 124), and Legendre is more accurate at the same mesh
    (measured 9.8e-8 at N = 10).  Tolerance: Radau N = 20 agrees with the reference to 1e-6 on
    folds and peak; ratio in (64, 256); Legendre error < Radau error / 10 at N = 10."""
    du = mn.duffing_example()
    run = lambda N, d, scheme: mn.frequency_response(  # noqa: E731
        du, "Omega", (0.5, 1.6), options=CONT, collocation=mn.CollocationOptions(intervals=N, degree=d, scheme=scheme))
    ref = run(40, 6, "legendre")
    ref_pk = ref.points_of("peak")[0].first_harmonic[0]
    ref_folds = sorted(s.parameter for s in ref.folds)

    def errors(frc):
        pk = frc.points_of("peak")[0]
        return abs(pk.first_harmonic[0] - ref_pk), np.max(np.abs(np.sort([s.parameter for s in frc.folds]) - ref_folds))

    r10, r20, g10 = errors(run(10, 4, "radau")), errors(run(20, 4, "radau")), errors(run(10, 4, "legendre"))
    assert r20[0] < 1e-6 and r20[1] < 1e-6
    assert 64 < r10[0] / r20[0] < 256, (r10, r20)
    assert g10[0] < r10[0] / 10
