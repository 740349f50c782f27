"""Tests of the multiple-scales engine: input forms, ordering, errors, result objects, CLI command."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from motorlink.equations import TIME, parse_oscillator_text
from motorlink.errors import DerivationError, DesignError, UnsupportedTermError
from motorlink.perturbation import (
    FrequencyResponseRelation,
    MMSResponse,
    ResonanceCase,
    WeaklyNonlinearSystem,
    evaluate_request,
    mms_command,
    near_resonances,
    solvability_conditions,
    steady_states,
)

EX = Path(__file__).resolve().parents[1] / "examples" / "oscillators"
R = lambda n: sp.Symbol(n, real=True)  # noqa: E731


def one(eq: str, params="w0 = 1.0\neps = 0.1", detuning=None):
    txt = f"[system]\ncoordinates = ['u']\nequations = [\"{eq}\"]\n[parameters]\n{params}\n"
    if detuning:
        txt += f"[resonance]\ndetuning = '{detuning}'\n"
    return WeaklyNonlinearSystem.from_file(parse_oscillator_text(txt))


@pytest.mark.parametrize("eq, params, word", [
    ("u'' + w0**2*u + eps*Abs(u) = 0", "w0 = 1.0\neps = 0.1", "Abs(u)"),
    ("u'' + w0**2*u + eps*sin(u) = 0", "w0 = 1.0\neps = 0.1", "sin(u)"),
    ("u'' + w0**2*u + eps*g(u) = 0", "w0 = 1.0\neps = 0.1", "g(u)"),
    ("u'' + w0**2*u + eps*t*u = 0", "w0 = 1.0\neps = 0.1", "t"),
    ("u'' + w0**2*u + alpha*u**3 + eps*u' = 0", "w0 = 1.0\nalpha = 1.0\neps = 0.1", "O(1) term"),
    ("u'' + (w0**2 + cos(t))*u + eps*u' = 0", "w0 = 1.0\neps = 0.1", "O(1) term"),
    ("u'' + eps*u = 0", "eps = 0.1", "stiffness"),
    ("u'' + w0**2*u + eps*u*cos(u*t) = 0", "w0 = 1.0\neps = 0.1", "not linear in t"),
])
def test_unsupported_terms_are_named(eq, params, word):
    with pytest.raises(UnsupportedTermError) as exc:
        solvability_conditions(one(eq, params))
    assert word in str(exc.value)


def test_no_small_parameter_is_an_error():
    txt = "[system]\ncoordinates = ['u']\nequations = [\"u'' + u + u**3 = 0\"]\n"
    with pytest.raises(DesignError, match="small parameter"):
        WeaklyNonlinearSystem.from_file(parse_oscillator_text(txt))


def test_bad_order_and_case():
    s = one("u'' + w0**2*u + eps*u**3 = 0")
    with pytest.raises(UnsupportedTermError, match="order"):
        solvability_conditions(s, order=3)
    with pytest.raises(DesignError, match="case"):
        solvability_conditions(s, case="Omega = = 1")


def test_from_equations_equals_from_file():
    u = sp.Function("u")(TIME)
    w0, eps, alpha, mu = sp.symbols("w0 eps alpha mu")
    s1 = WeaklyNonlinearSystem.from_equations(
        [sp.Eq(u.diff(TIME, 2) + w0 ** 2 * u + eps * (2 * mu * u.diff(TIME) + alpha * u ** 3), 0)], [u], eps=eps)
    s2 = one("u'' + w0**2*u + eps*(2*mu*u' + alpha*u**3) = 0", "w0 = 1.0\nmu = 0.1\nalpha = 1.0\neps = 0.1")
    c1 = solvability_conditions(s1).conditions[0]
    c2 = solvability_conditions(s2).conditions[0]
    assert sp.simplify(c1 - c2) == 0


def test_resonant_hard_forcing_is_moved_to_soft():
    """F cos(Omega t) at O(1) with Omega = w0 + eps sigma: treated as eps*(F/eps) (same physics)."""
    s = one("u'' + w0**2*u + eps*2*mu*u' = F*cos(Omega*t)", "w0 = 1.0\nmu = 0.1\nF = 0.01\neps = 0.1",
            "Omega = w0 + eps*sigma")
    res = solvability_conditions(s)
    F, eps, w0 = R("F"), R("eps"), R("w0")
    E = list(res.slow)[0]
    # D1 A = -mu A - i (F/eps) E / (4 w0)   (N&M Sec. 4.1.1 with soft forcing F/eps)
    assert sp.simplify(res.conditions[0] - (-R("mu") * res.A[0] - sp.I * F / eps * E / (4 * w0))) == 0
    assert any("ordered soft" in n for n in res.notes)


def test_from_modal_combination_and_internal_coefficients():
    """Hand-computed solvability coefficients (N&M Sec. 5.7 / 6.5 forms) for modal arrays."""
    K = np.array([[0.0, 0.7], [0.4, 0.0]])
    s = WeaklyNonlinearSystem.from_modal([1.0, 3.0], [0.2, 0.1], linear_parametric=[(K, "Omega", "cos")])
    res = solvability_conditions(s, "Omega = 4 + eps*sigma")
    A1, A2 = res.A
    B1, B2 = res.Abar
    E = list(res.slow)[0]
    # term eps K12 eta2 cos(Omega t) -> [f1]_{w1} = K12 Abar2 E / 2 ; D1 A1 = that/(2 i w1) - c1/2 A1
    expect1 = -sp.Float(0.2) / 2 * A1 + sp.Float(0.7) * B2 * E / (4 * sp.I * 1)
    expect2 = -sp.Float(0.1) / 2 * A2 + sp.Float(0.4) * B1 * E / (4 * sp.I * 3)
    assert sp.simplify(res.conditions[0] - expect1) == 0
    assert sp.simplify(res.conditions[1] - expect2) == 0
    # quadratic b (eta^T K eta) with exact 1:2 internal resonance (omegas 1 and 2)
    b = np.array([0.3, 0.5])
    Kq = np.array([[1.0, 0.2], [0.6, 0.0]])
    s2 = WeaklyNonlinearSystem.from_modal([1.0, 2.0], quadratic=[(b, Kq)])
    r2 = solvability_conditions(s2, order=1)
    A1, A2 = r2.A
    B1, _ = r2.Abar
    assert sp.simplify(r2.conditions[0] - 0.3 * (0.2 + 0.6) * B1 * A2 / (2 * sp.I)) == 0
    assert sp.simplify(r2.conditions[1] - 0.5 * 1.0 * A1 ** 2 / (2 * sp.I * 2)) == 0


def test_from_modal_quadratic_parametric_like_eq36():
    """b (eta^T K eta) cos(Omega0 t) with Omega0 = w2 - w1 + eps sigma (w1 = 1, w2 = 3):
    in mode 1, eta1 eta2 cos(Omega0 t) holds A2 Abar1 ... no; eta2 * cos gives exp(i(w2 - Omega0)) = w1."""
    b = np.array([1.0, 0.0])
    K = np.array([[0.0, 0.5], [0.5, 0.0]])  # eta^T K eta = eta1 eta2
    s = WeaklyNonlinearSystem.from_modal([1.0, 3.0], quadratic_parametric=[(b, K, "Omega0", "cos")])
    res = solvability_conditions(s, "Omega0 = 2 + eps*sigma", order=1)
    # eta1*eta2*cos(Omega0 t): A1 A2 Ebar... frequencies w1 + w2 - Omega0 = 2 != 1; w2 - w1 - Omega0 = 0 ...
    # the secular combinations at w1 = 1: (A2 e^{3i})(Abar1 e^{-i})(Ebar e^{-2i})/2 -> Abar1 A2 /E/2? 3 - 1 - 2 = 0: no;
    # (A2)(A1bar)... only w2 - Omega0 = 1 with eta1 at frequency 0 does not exist -> no term. Check the other:
    # (A1 e^{i})(A2 e^{3i})(Ebar^{-} e^{-2i}) -> 1 + 3 - 2 = 2 no; (Abar1)(A2)(E^{-1}) -> -1 + 3 - 2 = 0 no.
    # So mode 1 sees no parametric-quadratic secular term at first order: only a free oscillator.
    assert res.conditions[0] == 0
    # mode 2 at w2 = 3: (A1 e^{i})(A1 ... ) not present (b2 = 0)
    assert res.conditions[1] == 0
    # with Omega0 = w2 + eps*sigma (resonance of eta1*eta2*cos with mode 1: 1 + 3 - 3 = 1):
    res2 = solvability_conditions(s, "Omega0 = 3 + eps*sigma", order=1)
    A1, A2 = res2.A
    B1, B2 = res2.Abar
    E = list(res2.slow)[0]
    # eta1 eta2 cos(Omega0 t) ⊃ A1 A2 Ebar/2 e^{i(1+3-3)} + Abar... : frequency 1 terms:
    #   A1 * A2 * (1/E)/2  [1 + 3 - 3 = 1]  and  A1 * Abar2 * E / 2 [1 - 3 + 3 = 1]
    expect = (A1 * A2 / E / 2 + A1 * B2 * E / 2) * sp.Rational(1, 1) / (2 * sp.I)
    assert sp.simplify(res2.conditions[0] - expect) == 0


def test_near_resonances_finds_the_paper_kind_of_cases():
    rng = np.random.default_rng(1)
    n = 3
    om = [1.0, 2.7, 4.1]
    b = rng.normal(size=n)
    K = rng.normal(size=(n, n))
    s = WeaklyNonlinearSystem.from_modal(
        om, [0.02, 0.02, 0.02], forcing=[(rng.normal(size=n), "Omega1", 0.0)],
        linear_parametric=[(rng.normal(size=(n, n)), "Omega0", "cos")],
        quadratic_parametric=[(b, K, "Omega0", "cos")], parameters={"Omega1": 0.335, "Omega0": 3.72})
    cases = near_resonances(s, tolerance=0.03)
    rels = {c.relations[0] for c in cases}
    # Omega0 - w2 ~ w1 (3.72 - 2.7 = 1.02), Omega0 ~ w1 + w2 (3.7) and 3*Omega1 ~ w1 (1.005)
    assert any(r.startswith("Omega0 = ") and "37/10" in r for r in rels), rels
    assert any(r.startswith("Omega1 = ") and r.endswith("+ 1/3") for r in rels), rels
    assert any("Omega1" in r and "Omega0" in r and "41/10" in r for r in rels), rels  # Omega0 + Omega1 ~ w3
    for c in cases:
        res = solvability_conditions(s, c, order=1)
        assert res.slow  # each case brings its slow exponential


def test_non_autonomous_multiple_resonance_is_reported():
    s = one("u'' + w0**2*u + eps*(2*mu*u' - F1*cos(W1*t) - F2*cos(W2*t)) = 0",
            "w0 = 1.0\nmu = 0.1\nF1 = 0.1\nF2 = 0.1\nW1 = 1.0\nW2 = 1.0\neps = 0.1")
    res = solvability_conditions(s, ["W1 = w0 + eps*s1", "W2 = w0 + eps*s2"])
    assert not res.autonomous
    assert "NOT autonomous" in res.summary()
    with pytest.raises(DerivationError, match="autonomous"):
        steady_states(res, [0.0])
    both = ResonanceCase.together(ResonanceCase("W1 = w0 + eps*s1"), ResonanceCase("W2 = w0 + eps*s2"))
    assert both.kind == "multiple" and len(both.relations) == 2


def test_results_render_and_export(tmp_path):
    s = WeaklyNonlinearSystem.from_file(EX / "duffing_primary.toml")
    res = solvability_conditions(s)
    d = res.to_dict()
    json.dumps(d)
    assert "dA/dT1" in d["solvability"] and d["autonomous"]
    assert "\\frac" in res.latex()
    assert "polar modulation equations" in str(res)
    resp = evaluate_request(res, {"what": "frequency_response", "sigma": {"from": -0.5, "to": 1.5, "points": 101}})
    assert isinstance(resp, MMSResponse)
    df = resp.to_frame()
    assert {"sigma", "a", "stable", "excitation"} <= set(df.columns)
    # every steady state satisfies the textbook relation (N&M Sec. 4.1.1)
    p = {k.name: v for k, v in s.parameters.items()}
    a, sg = df["a"].to_numpy(), df["sigma"].to_numpy()
    resid = (p["mu"] ** 2 + (sg - 3 * p["alpha"] * a ** 2 / (8 * p["w0"])) ** 2) * a ** 2 - p["F"] ** 2 / (4 * p["w0"] ** 2)
    assert np.max(np.abs(resid)) < 1e-10
    # callable, and the same states addressed by the excitation Omega = w0 + eps*sigma
    rel = resp.relation
    np.testing.assert_allclose(rel([0.45])["a"], rel.amplitudes_vs_excitation([1.0 + 0.1 * 0.45])["a"], rtol=1e-12)
    out = resp.plot(tmp_path / "frc.png")
    assert any(Path(o).suffix == ".png" and Path(o).stat().st_size > 1000 for o in out)
    with pytest.raises(DesignError, match="allowed are"):
        evaluate_request(res, {"what": "nonsense"})
    with pytest.raises(DesignError, match="unknown key"):
        evaluate_request(res, {"what": "peak", "bogus": 1})
    with pytest.raises(DesignError, match="needs a sweep"):
        evaluate_request(res, {"what": "frequency_response"})


def test_mms_command_text_json_latex(tmp_path):
    txt = mms_command(EX / "duffing_primary.toml")
    assert "solvability conditions" in txt and "folds: 2 fold point(s)" in txt
    js = json.loads(mms_command(EX / "mathieu.toml", as_json=True, latex_path=tmp_path / "m.tex"))
    assert js["derivation"]["order"] == 1
    assert (tmp_path / "m.tex").read_text().count("align") >= 2
    vals = js["evaluate"][0]["data"]["values"]
    assert sorted(round(v["excitation"], 12) for v in vals) == [0.9, 1.1]
    other = mms_command(EX / "duffing_primary.toml", case="Omega = 3*w0 + eps*sigma", order=1)
    assert "Omega = eps*sigma + 3*w0" in other
    assert "not available for this case" in other  # soft forcing: no secular term at Omega ~ 3 w0


def test_steady_states_and_backbone_requests():
    s = WeaklyNonlinearSystem.from_file(EX / "internal_resonance_saturation.toml")
    res = solvability_conditions(s)
    r = evaluate_request(res, {"what": "steady_states", "sigma2": [0.0], "parameters": {"sigma1": 0.0}})
    df = r.to_frame()
    assert set(df.columns) >= {"detuning", "stable", "a1", "a2"}
    assert "fixed points" in str(r)
    b = evaluate_request(solvability_conditions(WeaklyNonlinearSystem.from_file(EX / "duffing_backbone.toml")),
                         {"what": "backbone", "amplitudes": [0.0, 1.0]})
    np.testing.assert_allclose(b.data["frequency"], [1.0, 1.0 + 3 * 0.05 / 8], rtol=1e-14)


@settings(max_examples=20, deadline=None)
@given(mu=st.floats(0.01, 0.3),
       alpha=st.one_of(st.just(0.0), st.floats(0.05, 2.0), st.floats(-1.0, -0.05)),
       F=st.floats(0.01, 1.0), sigma=st.floats(-2, 2))
def test_amplitudes_solve_the_textbook_relation(mu, alpha, F, sigma):
    """Property: every amplitude returned satisfies N&M Sec. 4.1.1's relation; there are 1 or 3."""
    rel = _duffing_rel()
    d = rel.amplitudes([sigma], parameters={"mu": mu, "alpha": alpha, "F": F, "w0": 1.0})
    assert len(d["a"]) in (1, 3)
    a = d["a"]
    resid = (mu ** 2 + (sigma - 3 * alpha * a ** 2 / 8) ** 2) * a ** 2 - F ** 2 / 4
    assert np.all(np.abs(resid) <= 1e-9 * (F ** 2 + 1e-300) + 1e-13)
    if len(a) == 3:  # middle one unstable (saddle)
        order = np.argsort(a)
        assert list(d["stable"][order]) == [True, False, True]


_REL = {}


def _duffing_rel():
    if "r" not in _REL:
        s = WeaklyNonlinearSystem.from_file(EX / "duffing_primary.toml")
        _REL["r"] = FrequencyResponseRelation.from_solvability(solvability_conditions(s))
    return _REL["r"]


def test_cases_from_the_resonance_check():
    """Conditions of the Eq. (37) check become engine cases (paper: 10 Omega1 ≈ omega1, Omega0 - Omega1 ≈ omega1)."""
    c = ResonanceCase.from_condition((0, 10, -1, 0, 0), omegas=[47.0, 153.0, 269.0])
    assert c.relations == ("Omega1 = eps*sigma/10 + 47/10",)
    c2 = ResonanceCase.from_condition((1, -1, -1, 0, 0), omegas=["w1", "w2", "w3"], detuning="s")
    assert c2.relations == ("Omega0 = Omega1 + eps*s + w1",)
    c3 = ResonanceCase.from_condition((0, 0, 2, -1), omegas=["w1", "w2"])  # internal 2 w1 ≈ w2
    assert c3.relations == ("w2 = -eps*sigma + 2*w1",)
    from motorlink.perturbation import check_resonances

    rep = check_resonances([47.0, 153.0, 269.0], 50.0, 4.8, kmax=12, tolerance=0.03)
    cases = ResonanceCase.from_report(rep, omegas=[47.0, 153.0, 269.0])
    assert len(cases) == len(rep.conditions) and any("Omega1 = eps*sigma" in x.relations[0] for x in cases)
    # the paper's super-harmonic case with forcing harmonics k*Omega1 (k = 1..10) in Eq. (36) form:
    # with hard forcing at 1..10 Omega1 the 10th harmonic is resonant and is ordered soft
    forcing = [(np.array([1.0, 0.0, 0.0]), sp.Symbol("Omega1") * k, 0.0) for k in (1, 10)]
    s = WeaklyNonlinearSystem.from_modal([47.0, 153.0, 269.0], [1.0, 1.0, 1.0], forcing=forcing)
    res = solvability_conditions(s, c, order=1)
    assert any("ordered soft" in n for n in res.notes)
    assert R("sigma") in list(res.slow.values())
    assert sp.simplify(res.conditions[0] - (-res.A[0] / 2 - sp.I * next(E for E, f in res.slow.items() if f == R("sigma")) / (2 * 47 * 2 * R("eps")))) == 0


@pytest.mark.parametrize("kw, word", [
    ({"omegas": []}, "empty"),
    ({"omegas": [1.0, -2.0]}, "omegas[1]"),
    ({"omegas": [1.0, 2.0], "damping": [0.1]}, "damping has shape"),
    ({"omegas": [1.0, 2.0], "linear": [np.eye(3)]}, "linear[0] has shape"),
    ({"omegas": [1.0, 2.0], "linear_parametric": [(np.eye(2), 1.0, "tan")]}, "kind = 'tan'"),
    ({"omegas": [1.0, 2.0], "cubic": np.zeros((2, 2, 2))}, "cubic has shape"),
])
def test_from_modal_validates(kw, word):
    with pytest.raises(DesignError) as exc:
        WeaklyNonlinearSystem.from_modal(**kw)
    assert word in str(exc.value)
