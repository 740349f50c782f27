"""Regression tests for the multiple-scales defects of issue 10 (each from a case of our own).

Every test failed on the engine before the fix (commit e81b37e) and passes after; the failure
mode is named in each docstring. References: Nayfeh & Mook, "Nonlinear Oscillations" (1979)
(N&M), the DLMF §28.6 series of the Mathieu characteristic values, and closed forms derived in
the docstrings.
"""
from __future__ import annotations

import functools
import math
import re

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from motorlink.equations import RESERVED, parse_oscillator_text
from motorlink.errors import DesignError, UnsupportedTermError
from motorlink.perturbation import (
    FrequencyResponseRelation,
    WeaklyNonlinearSystem,
    evaluate_request,
    solvability_conditions,
    stability_boundaries,
)


def system(text: str) -> WeaklyNonlinearSystem:
    return WeaklyNonlinearSystem.from_file(parse_oscillator_text(text))


def duffing_text(names=("delta", "beta", "gamma", "W", "s", "x"), values=(0.2, 1.0, 0.25), w0="1"):
    """x'' + w0^2 x + eps (delta x' + beta x^3 - gamma cos W t) = 0 in the names given."""
    d, b, g, W, s, x = names
    return f"""[system]
coordinates = ["{x}"]
equations = ["{x}'' + {w0}**2*{x} + eps*({d}*{x}' + {b}*{x}**3 - {g}*cos({W}*t)) = 0"]
[parameters]
{d} = {values[0]}
{b} = {values[1]}
{g} = {values[2]}
eps = 0.1
[resonance]
detuning = "{W} = {w0} + eps*{s}"
"""


# ------------------------------------------------------------------ defect 1: user names
def test_duffing_in_delta_beta_gamma_notation():
    """Defect 1: gamma (forcing) merged with the engine's phase gamma: "not linear in cos(gamma)".

    N&M Sec. 4.1.1 with 2 mu = delta, alpha = beta, F = gamma, w0 = 1: the peak is at
    a = F/(2 mu w0) = 1.25 and sigma = 3 alpha a^2/(8 w0) = 0.5859375 (exact)."""
    rel = FrequencyResponseRelation.from_solvability(solvability_conditions(system(duffing_text())))
    pk = rel.peak()
    assert pk["a"] == pytest.approx(1.25, rel=1e-12) and pk["sigma"] == pytest.approx(3 * 1.25**2 / 8, rel=1e-12)
    assert {g.name for g in rel.solvability.gamma}.isdisjoint({"gamma", "delta", "beta"})


def test_damped_mathieu_written_with_q_and_p():
    """Defect 1: q (pump) and p (detuning) merged with the Cartesian p, q: no transition curves.

    x'' + 2 eps c x' + (d + 2 eps q cos 2t) x = 0, d = 1 + eps p: N&M Sec. 5.3 (with their
    2 eps cos 2t scaled by q) gives p = +- sqrt(q^2 - 4 c^2)."""
    text = """[system]
coordinates = ["x"]
equations = ["x'' + 2*eps*c*x' + (d + 2*eps*q*cos(2*t))*x = 0"]
[parameters]
c = 0.1
q = 1.0
eps = 0.1
[resonance]
detuning = "d = 1 + eps*p"
"""
    res = solvability_conditions(system(text))
    sb = stability_boundaries(res)
    ref = math.sqrt(1.0 - 4 * 0.01)
    got = sorted(v["p"] for v in sb["values"])
    assert got == pytest.approx([-ref, ref], rel=1e-12)
    q, c = sp.Symbol("q", real=True), sp.Symbol("c", real=True)
    assert {sp.simplify(r**2 - (q**2 - 4 * c**2)) for r in sb["roots"]} == {0}
    assert {s.name for s in res.cartesian_state}.isdisjoint({"p", "q"})
    js = evaluate_request(res, {"what": "stability_boundaries"}).to_jsonable()
    assert all("p" in v and v["detuning"] == "p" for v in js["data"]["values"])  # labelled by its own name


def test_json_is_unambiguous_with_user_a_and_beta():
    """Defect 1: a user parameter named a printed as 3*a*a**2/8 (amplitude and parameter alike)."""
    text = duffing_text(names=("mu", "a", "F", "Omega", "sigma", "u"))
    res = solvability_conditions(system(text))
    assert res.a[0].name != "a"
    d = res.to_dict()
    names = set()
    for expr in d["phase_rates"].values():
        names |= set(re.findall(r"[A-Za-z_]\w*", expr))
    assert {"a", res.a[0].name} <= names  # the parameter a and the amplitude, apart


def test_reserved_state_name_is_refused_with_its_name():
    """Names that must stay reserved are refused with a message that names them."""
    text = duffing_text(names=("x_dot", "beta", "gamma", "W", "s", "x"))
    with pytest.raises(DesignError, match="'x_dot' is reserved for the state symbol of coordinate 'x'"):
        parse_oscillator_text(text)
    with pytest.raises(DesignError, match="'t' is the time"):
        parse_oscillator_text(duffing_text(names=("t", "beta", "gamma", "W", "s", "x")))
    with pytest.raises(DesignError, match="'cos' is a function"):
        parse_oscillator_text(duffing_text(names=("cos", "beta", "gamma", "W", "s", "x")))


#: The engine's own names (and SymPy's, Python's, NumPy's) are the likeliest to collide.
_TRICKY = ["a", "beta", "gamma", "p", "q", "A", "Abar", "T1", "W0", "E0", "E1", "E", "I", "S", "N", "O", "Q",
           "sigma", "lambda", "numpy", "l0", "nu0", "X", "Y", "gzero", "Symbol", "Float", "oo", "nan", "Dummy",
           "u", "x", "exp_", "math", "mu", "a1", "p1", "_x", "if", "None"]
_LEGAL = st.one_of(st.sampled_from(_TRICKY), st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,7}", fullmatch=True)).filter(
    lambda n: n not in RESERVED and n != "eps" and not n.startswith("__") and not n.endswith("__"))
#: (the expression parser refuses names that begin or end with a double underscore, e.g. ``A__``:
#: tests/test_expression_parser.py)


@functools.lru_cache(maxsize=1)
def _reference_duffing():
    res = solvability_conditions(system(duffing_text(values=(0.2, 3.0, 0.25))))
    rel = FrequencyResponseRelation.from_solvability(res)
    return res, rel.peak(), rel.folds()


def _renamed_back(res, names):
    """The polar modulation equations of ``res`` in the reference's names (user and engine symbols)."""
    ref_res = _reference_duffing()[0]
    user = dict(zip(names, ("delta", "beta", "gamma", "W", "s", "x")))
    rep = {z: sp.Symbol(user[z.name], real=True) for e in res.polar for z in e.free_symbols if z.name in user}
    for mine, theirs in zip(res.polar_state, ref_res.polar_state):  # engine symbols by position
        rep[mine] = theirs
    rep[res.T1] = ref_res.T1
    return [sp.expand(e.xreplace(rep)) for e in res.polar], [sp.expand(e) for e in ref_res.polar]


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(_LEGAL, min_size=6, max_size=6, unique=True).filter(
    lambda ns: all(not (ns[i] in (ns[5] + "_dot", ns[5] + "_ddot")) for i in range(5))))
def test_results_do_not_depend_on_the_names(names):
    """Property (issue 10): random legal identifiers as parameter, detuning and coordinate names
    (the engine's own names among them) give the same modulation equations, symbol for symbol
    once renamed back (reference: the same file in delta/beta/gamma notation)."""
    res = solvability_conditions(system(duffing_text(names, (0.2, 3.0, 0.25))))
    got, ref = _renamed_back(res, names)
    assert got == ref


def test_peak_and_folds_do_not_depend_on_the_names():
    """The numbers too, with the engine's likeliest collisions as user names."""
    _, ref_peak, f0 = _reference_duffing()
    for names in (("gamma", "p", "q", "a", "T1", "x"), ("beta", "A", "Abar", "W0", "E0", "u"),
                  ("I", "E", "numpy", "lambda", "None", "S")):
        rel = FrequencyResponseRelation.from_solvability(
            solvability_conditions(system(duffing_text(names, (0.2, 3.0, 0.25)))))
        for key in ("a", "sigma", "excitation"):
            assert rel.peak()[key] == pytest.approx(ref_peak[key], rel=1e-12)
        f1 = rel.folds()
        assert len(f0) == len(f1) == 2
        for p0, p1 in zip(f0, f1):
            assert p1["a"] == pytest.approx(p0["a"], rel=1e-9) and p1["sigma"] == pytest.approx(p0["sigma"], rel=1e-9)


# ------------------------------------------------------------------ defect 2: nested definitions
SATURATION = """[system]
coordinates = ["u1", "u2"]
equations = ["u1'' + w1**2*u1 + eps*(2*mu1*u1' + alpha1*u1*u2) = 0",
             "u2'' + w2**2*u2 + eps*(2*mu2*u2' + alpha2*u1**2 - F*cos(Omega*t)) = 0"]
[parameters]
w1 = 1.0
mu1 = 0.05
mu2 = 0.05
alpha1 = 1.0
alpha2 = 1.0
F = 0.5
eps = 0.05
[resonance]
detunings = [{rels}]
"""


def test_definitions_that_use_other_definitions():
    """Defect 2: Omega = w2 + eps*s2 with w2 = 2*w1 + eps*s1 lost the forcing (only a = 0 remained).

    N&M Sec. 6.5 (saturation): the coupled state has a2 = (4 w1/alpha1) sqrt(mu1^2 + (s1 + s2)^2/4),
    independent of F: 4 sqrt(0.0025 + 0.01) = 0.4472136 at s1 = 0, s2 = 0.2."""
    s = system(SATURATION.format(rels='"w2 = 2*w1 + eps*s1", "Omega = w2 + eps*s2"'))
    res = solvability_conditions(s)
    states = evaluate_request(res, {"what": "steady_states", "s2": [0.2], "parameters": {"s1": 0.0}}).data["states"]
    a2 = sorted(st_.amplitudes[1] for st_ in states if st_.amplitudes[0] > 0)
    assert a2 and a2[0] == pytest.approx(4 * math.sqrt(0.05**2 + 0.2**2 / 4), rel=1e-9)


def test_cyclic_definitions_are_refused():
    with pytest.raises(DesignError, match="through itself"):
        parse_oscillator_text(SATURATION.format(rels='"w2 = Omega - eps*s2", "Omega = w2 + eps*s2"'))


# ------------------------------------------------------------------ defect 3: equal in value only
def test_stiffness_number_against_a_numeric_frequency_is_refused():
    """Defect 3: k*x with k = 1, forced at W = 1 + eps*sigma, dropped the forcing silently (no phase).

    Now refused, naming the term, the parameter values and the form to use; written through
    the natural frequency it works: the peak a = F/(2 mu w0) = 1.25 (N&M Sec. 4.1.1)."""
    text = duffing_text(w0="1").replace("x'' + 1**2*x", "x'' + k*x").replace("[parameters]", "[parameters]\nk = 1.0")
    with pytest.raises(UnsupportedTermError, match=r"in value at the parameter values \{k: 1\}"):
        solvability_conditions(system(text))
    fixed = text.replace('"W = 1 + eps*s"', '"W = sqrt(k) + eps*s"')
    rel = FrequencyResponseRelation.from_solvability(solvability_conditions(system(fixed)))
    assert rel.peak()["a"] == pytest.approx(1.25, rel=1e-12)


# ------------------------------------------------------------------ defect 4: complex-pair crossings
COMBINATION = """[system]
coordinates = ["u1", "u2"]
equations = ["u1'' + w1**2*u1 + eps*(2*m1*u1' + 2*cos(Omega*t)*(f11*u1 + f12*u2)) = 0",
             "u2'' + w2**2*u2 + eps*(2*m2*u2' + 2*cos(Omega*t)*(f21*u1 + f22*u2)) = 0"]
[parameters]
w1 = 1.0
w2 = 2.3
f11 = 0.5
f12 = 1.0
f21 = 0.8
f22 = 0.3
m1 = 0.05
m2 = 0.15
eps = 0.05
[resonance]
detuning = "Omega = w1 + w2 + eps*sigma"
"""


def _monodromy_max(Omega, p, eps):
    def rhs(t, y):
        u1, u2, v1, v2 = y
        c = 2 * np.cos(Omega * t)
        return [v1, v2, -p["w1"] ** 2 * u1 - eps * (2 * p["m1"] * v1 + c * (p["f11"] * u1 + p["f12"] * u2)),
                -p["w2"] ** 2 * u2 - eps * (2 * p["m2"] * v2 + c * (p["f21"] * u1 + p["f22"] * u2))]
    T = 2 * np.pi / Omega
    M = np.column_stack([solve_ivp(rhs, (0, T), e, rtol=1e-9, atol=1e-11, method="DOP853").y[:, -1]
                         for e in np.eye(4)])
    return float(np.abs(np.linalg.eigvals(M)).max())


def test_combination_resonance_with_unequal_damping_has_complex_pair_boundaries():
    """Defect 4: with unequal modal damping the boundaries are complex-pair crossings; the engine
    returned none (det J = 0 has no real root).

    Hand calculation (N&M Sec. 5.7 ansatz A1 ~ exp((lam + i s/2) T1), conj(A2) ~ exp((lam - i s/2) T1)):
    (lam + m1 + i s/2)(lam + m2 - i s/2) = G, G = f12 f21/(4 w1 w2); at Re lam = 0,
    s^2 = (m1 + m2)^2 (G - m1 m2)/(m1 m2) = 0.4238 -> s = +-0.65097. Floquet check of the full
    equations: the numeric boundary (max |multiplier| = 1) lies within 2 eps of it in sigma."""
    s = system(COMBINATION)
    res = solvability_conditions(s)
    sb = stability_boundaries(res)
    m1, m2, G = 0.05, 0.15, 0.8 / (4 * 2.3)
    ref = (m1 + m2) * math.sqrt((G - m1 * m2) / (m1 * m2))
    got = sorted(v["sigma"] for v in sb["values"])
    assert got == pytest.approx([-ref, ref], rel=1e-9)
    assert all(v["kind"] == "complex pair" and v["changes_stability"] for v in sb["values"])
    p = {k.name: v for k, v in s.parameters.items()}
    eps = p["eps"]
    g = lambda sig: _monodromy_max(p["w1"] + p["w2"] + eps * sig, p, eps) - 1 - 1e-9  # noqa: E731
    assert g(0.0) > 0 and g(2 * ref) < 0  # unstable inside, stable outside
    num = brentq(g, 0.0, 2 * ref, xtol=1e-3)
    assert abs(num - ref) < 2 * eps * ref, (num, ref)


# ------------------------------------------------------------------ defect 5: float algebra
def test_float_coefficients_make_no_false_junction():
    """Defect 5: 0.26*x' + 1.7*x**3 - 0.51*cos(W t) at w0 = 0.7 gave a false branch junction at
    a = 3409 ("no peak"). Exact (N&M Sec. 4.1.1): a_peak = F/(2 mu w0) = 0.51/(0.26*0.7)."""
    text = """[system]
coordinates = ["x"]
equations = ["x'' + 0.7**2*x + eps*(0.26*x' + 1.7*x**3 - 0.51*cos(W*t)) = 0"]
[parameters]
eps = 0.1
[resonance]
detuning = "W = 0.7 + eps*sigma"
"""
    rel = FrequencyResponseRelation.from_solvability(solvability_conditions(system(text)))
    apk = 0.51 / (0.26 * 0.7)
    assert rel.peak()["a"] == pytest.approx(apk, rel=1e-12)
    assert rel.peak()["sigma"] == pytest.approx(3 * 1.7 * apk**2 / (8 * 0.7), rel=1e-12)
    assert len(rel.folds()) == 2
    assert list(rel._junctions({})) == pytest.approx([apk], rel=1e-12)


# ------------------------------------------------------------------ defect 6: second-order series
def test_second_order_mathieu_curve_keeps_only_the_order_solved():
    """Defect 6: delta = 1 + eps*delta1 at second order carried a wrong eps^3 term.

    u'' + (delta + 2 eps cos 2t) u = 0 is DLMF 28.2.1 with a = delta, q = -eps; DLMF 28.6.1 and
    28.6.2: a1 = 1 + q - q^2/8 - q^3/64 ..., b1 = 1 - q - q^2/8 + q^3/64 ... so
    delta = 1 -+ eps - eps^2/8 +- eps^3/64. The engine must give exactly 1 +- eps - eps^2/8."""
    text = """[system]
coordinates = ["u"]
equations = ["u'' + (delta + 2*eps*cos(2*t))*u = 0"]
[parameters]
eps = 0.1
[resonance]
detuning = "delta = 1 + eps*delta1"
"""
    res = solvability_conditions(system(text), order=2)
    sb = stability_boundaries(res)
    eps = sp.Symbol("eps", real=True)
    curves = sorted((sp.expand(1 + eps * r) for r in sb["roots"]), key=lambda e: float(e.subs(eps, 0.1)))
    assert curves == [1 - eps - eps**2 / 8, 1 + eps - eps**2 / 8]
    got = sorted(v["excitation"] for v in sb["values"])
    assert got == pytest.approx([1 - 0.1 - 0.01 / 8, 1 + 0.1 - 0.01 / 8], rel=1e-14)


# ------------------------------------------------------------------ defect 8: degenerate first order
def test_degenerate_first_order_goes_to_second_order():
    """Defect 8: at delta ~ 4 the first order gives det J = delta1^2/16: a double root delta1 = 0
    where the stability does not change; it was reported as a transition curve.

    Now flagged, and the automatic order derives the second order: DLMF 28.6.3, 28.6.4 (a2 = 4 +
    5 q^2/12, b2 = 4 - q^2/12, q = -eps) give delta1 = 5 eps/12 and -eps/12."""
    text = """[system]
coordinates = ["u"]
equations = ["u'' + (delta + 2*eps*cos(2*t))*u = 0"]
[parameters]
eps = 0.1
[resonance]
detuning = "delta = 4 + eps*delta1"
"""
    res = solvability_conditions(system(text))
    assert res.order == 1
    sb = stability_boundaries(res)
    assert sb["degenerate"] and not any(v["changes_stability"] for v in sb["values"])
    assert any("use order=2" in n for n in sb["notes"])
    out = evaluate_request(res, {"what": "stability_boundaries"}).data
    assert out["order"] == 2 and "second order" in out["notes"][0]
    eps = sp.Symbol("eps", real=True)
    assert sorted(out["roots"], key=lambda r: float(r.subs(eps, 1))) == [-eps / 12, 5 * eps / 12]
    assert sorted(v["delta1"] for v in out["values"]) == pytest.approx([-0.1 / 12, 0.5 / 12], rel=1e-12)


# ------------------------------------------------------------------ defect 7: hard excitation
SUPER = """[system]
coordinates = ["u"]
equations = ["u'' + w0**2*u + eps*(2*mu*u' + alpha*u**3) = F*cos(Omega*t)"]
[parameters]
w0 = 1.0
mu = 0.1
alpha = 1.0
F = 1.0
eps = 0.02
[resonance]
detuning = "3*Omega = w0 + eps*sigma"
"""


def test_hard_excitation_lambda_at_the_actual_frequency():
    """Defect 7 (option): N&M Sec. 4.1.2 super-harmonic, Lambda = F/(2 (w0^2 - Omega^2)).
    Default: at Omega = w0/3 (Lambda = 9/16 here); option "excitation": at the actual Omega =
    (w0 + eps sigma)/3. The steady amplitude of the free-oscillation term satisfies
    a^2 [mu^2 + (sigma - 3 alpha Lambda^2/w0 - 3 alpha a^2/(8 w0))^2] = (alpha Lambda^3/w0)^2
    (N&M Eq. 4.1.42 with their w0 = 1); checked pointwise with both Lambdas."""
    s = system(SUPER)
    res0 = solvability_conditions(s)
    res1 = solvability_conditions(s, hard_excitation="excitation")
    assert res1.to_dict()["hard_excitation"] == "excitation" and any("Nayfeh & Mook" in n for n in res1.notes)
    assert any("exactly resonant" in n for n in res0.notes)
    for res, actual in ((res0, False), (res1, True)):
        rel = FrequencyResponseRelation.from_solvability(res)
        for sig in (-1.0, 1.0, 3.0):
            d = rel.amplitudes([sig])
            Om = (1 + 0.02 * sig) / 3 if actual else 1 / 3
            Lam = 1.0 / (2 * (1 - Om**2))
            for a in d["a"]:
                lhs = a**2 * (0.01 + (sig - 3 * Lam**2 - 3 * a**2 / 8) ** 2)
                assert lhs == pytest.approx(Lam**6, rel=1e-9), (sig, a, actual)
    with pytest.raises(DesignError, match="first-order convention"):
        solvability_conditions(s, order=2, hard_excitation="excitation")


# ------------------------------------------------------------------ issue 12 §4: undefined names
def test_relation_naming_an_undefined_symbol_is_refused():
    """Issue 12 §4: 'Omega = wo + eps*sigma' (typo wo) silently dropped the forcing."""
    text = duffing_text(names=("mu", "alpha", "F", "Omega", "sigma", "u"), w0="w0").replace(
        "[parameters]", "[parameters]\nw0 = 1.0").replace('"Omega = w0 + eps*sigma"', '"Omega = wo + eps*sigma"')
    with pytest.raises(DesignError, match=r"names \['wo'\], which have no value"):
        parse_oscillator_text(text)
    with pytest.raises(DesignError, match=r"names \['wo'\]"):  # the same through --case / the Python API
        solvability_conditions(system(text.replace("wo + eps", "w0 + eps")), "Omega = wo + eps*sigma")
    unused = text.replace('"Omega = wo + eps*sigma"', '"W = w0 + eps*sigma"').replace("[parameters]",
                                                                                   "[parameters]\nOmega = 1.0")
    with pytest.raises(DesignError, match="defines 'W', which appears in no equation"):
        parse_oscillator_text(unused)


def test_relation_error_says_what_form_is_expected():
    text = duffing_text(names=("mu", "alpha", "F", "Omega", "sigma", "u")).replace(
        '"Omega = 1 + eps*sigma"', '"O1 + O2 = 1 + eps*sigma"')
    with pytest.raises(DesignError, match="one symbol on the left") as exc:
        parse_oscillator_text(text)
    assert "O1 = w0 - O2 + eps*sigma" in str(exc.value)
