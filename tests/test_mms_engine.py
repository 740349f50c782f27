"""Tests of the multiple-scales engine: input forms, ordering, errors, result objects, CLI command."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from motorlink.cli.commands.mms import mms_command
from motorlink.equations import TIME, parse_oscillator_text
from motorlink.errors import DerivationError, DesignError, UnsupportedTermError
from motorlink.perturbation import (
    FrequencyResponseRelation,
    MMSResponse,
    ResonanceCase,
    WeaklyNonlinearSystem,
    evaluate_request,
    near_resonances,
    solvability_conditions,
    steady_states,
)

from figure_checks import assert_png, labelled_lines, legend_labels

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


def test_unknown_function_is_refused_when_the_file_is_read():
    """An undeclared function is refused by the restricted parser (issue 12 §1), naming the call."""
    with pytest.raises(DesignError) as exc:
        one("u'' + w0**2*u + eps*g(u) = 0", "w0 = 1.0\neps = 0.1")
    assert "g(u)" in str(exc.value) and "not an allowed function" in str(exc.value)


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
    # the figure against the textbook (N&M Eq. 4.1.22-4.1.23): the backbone sigma = 3 alpha a^2/(8 w0), the
    # peak a = F/(2 mu w0) on it; every steady state of the result is a vertex of a drawn branch
    fig, ax = resp.plot()
    lines = labelled_lines(ax)
    ab = np.asarray(lines["backbone"].get_ydata())
    np.testing.assert_allclose(lines["backbone"].get_xdata(), 3 * p["alpha"] * ab ** 2 / (8 * p["w0"]), rtol=1e-12)
    a_peak = p["F"] / (2 * p["mu"] * p["w0"])
    np.testing.assert_allclose(lines["peak"].get_ydata(), [a_peak], rtol=1e-9)
    np.testing.assert_allclose(lines["peak"].get_xdata(), [3 * p["alpha"] * a_peak ** 2 / (8 * p["w0"])], rtol=1e-9)
    branches = [ln for ln in ax.get_lines() if ln.get_label().startswith(("response", "_child"))]
    xs = np.concatenate([np.asarray(ln.get_xdata(), float) for ln in branches])
    ys = np.concatenate([np.asarray(ln.get_ydata(), float) for ln in branches])
    assert xs.size >= sg.size
    drawn_resid = (p["mu"] ** 2 + (xs - 3 * p["alpha"] * ys ** 2 / (8 * p["w0"])) ** 2) * ys ** 2 \
        - p["F"] ** 2 / (4 * p["w0"] ** 2)
    assert np.max(np.abs(drawn_resid)) < 1e-10
    assert {"response (stable)", "response (unstable)", "backbone", "peak"} <= set(legend_labels(ax))
    assert ax.get_ylabel().startswith("amplitude") and ax.get_xlabel()
    out = resp.plot(tmp_path / "frc.png")
    assert_png(next(o for o in out if Path(o).suffix == ".png"))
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


# ------------------------------------------------- regression: float coefficients, symbolic phases
def _nm_forced_residual(a, sigma, mu, alpha, F, w0):
    """N&M (1979) Sec. 4.1 steady state of u'' + w0^2 u + eps(2 mu u' + alpha u^3 - F cos Omega t) = 0,
    Omega = w0 + eps sigma: [mu^2 + (sigma - 3 alpha a^2/(8 w0))^2] a^2 = F^2/(4 w0^2), i.e.
    sigma = 3 alpha a^2/(8 w0) ± sqrt(F^2/(4 w0^2 a^2) - mu^2)."""
    return (mu ** 2 + (sigma - 3 * alpha * a ** 2 / (8 * w0)) ** 2) * a ** 2 - F ** 2 / (4 * w0 ** 2)


def _float_built(kind):
    u = sp.Function("u")(TIME)
    eps, Om, w0 = sp.symbols("eps Omega w0")
    uu, ud = u.diff(TIME, 2), u.diff(TIME)
    if kind == "modal":  # damping c = 2 mu = 0.2, soft forcing 0.5 cos(Omega t)
        return (WeaklyNonlinearSystem.from_modal([1.0], [0.2], soft_forcing=[([0.5], "Omega", 0.0)]),
                "Omega = 1.0 + eps*sigma", dict(mu=0.1, alpha=0.0, F=0.5, w0=1.0))
    if kind == "equations":
        return (WeaklyNonlinearSystem.from_equations(
            [uu + 1.0 * u + eps * (0.2 * ud - 0.5 * sp.cos(Om * TIME))], [u], eps=eps),
            "Omega = 1 + eps*sigma", dict(mu=0.1, alpha=0.0, F=0.5, w0=1.0))
    if kind == "float_times_symbol":  # 1.0*w0**2: omega = 1.0*w0 against the relation's w0
        return (WeaklyNonlinearSystem.from_equations(
            [uu + 1.0 * w0 ** 2 * u + eps * (0.2 * ud - 0.5 * sp.cos(Om * TIME))], [u], eps=eps,
            parameters={"w0": 1.0}), "Omega = w0 + eps*sigma", dict(mu=0.1, alpha=0.0, F=0.5, w0=1.0))
    if kind == "duffing_file":  # float literals in an oscillator file, w0 = 1.3
        return (one("u'' + 1.69*u + eps*(0.2*u' + 0.4*u**3 - 0.5*cos(Omega*t)) = 0", "Omega = 1.3\neps = 0.1"),
                "Omega = 1.3 + eps*sigma", dict(mu=0.1, alpha=0.4, F=0.5, w0=1.3))
    raise AssertionError(kind)


@pytest.mark.parametrize("kind", ["modal", "equations", "float_times_symbol", "duffing_file"])
def test_float_coefficients_keep_the_soft_forcing(kind):
    """Regression (bug 1): with float coefficients the resonant soft forcing was silently dropped.

    Reference: Nayfeh & Mook (1979) Sec. 4.1, forced damped (Duffing) oscillator: every steady
    state solves [mu^2 + (sigma - 3 alpha a^2/(8 w0))^2] a^2 = F^2/(4 w0^2); linear: peak
    a = F/(2 mu w0). Tolerance 1e-9 (relative to F^2/(4 w0^2)), peak 1e-9 relative.
    """
    s, case, p = _float_built(kind)
    res = solvability_conditions(s, case, order=1)
    assert res.autonomous and res.gamma
    rel = FrequencyResponseRelation.from_solvability(res)
    sig = np.linspace(-0.6, 0.9, 31)
    d = rel.amplitudes(sig, parameters={"eps": 0.1})
    assert d["a"].size >= sig.size  # a forced response at every detuning (no trivial-only answer)
    resid = _nm_forced_residual(d["a"], d["sigma"], p["mu"], p["alpha"], p["F"], p["w0"])
    assert np.max(np.abs(resid)) < 1e-9 * p["F"] ** 2 / (4 * p["w0"] ** 2)
    if p["alpha"] == 0.0:
        assert rel.peak(parameters={"eps": 0.1})["a"] == pytest.approx(p["F"] / (2 * p["mu"] * p["w0"]), rel=1e-9)


def test_frequency_equal_to_omega_only_in_value_is_an_error():
    """Guard (bug 1): a forcing whose frequency equals omega in value but not in form (omega**2 = 2.0
    gives omega = sqrt(2); the relation has the float 1.4142135623730951) raises UnsupportedTermError
    naming the term, at O(eps) (soft) and at O(1) (hard); written exactly, it is resonant."""
    case = "Omega = 1.4142135623730951 + eps*sigma"
    soft = one("u'' + 2.0*u + eps*(0.2*u' - 0.5*cos(Omega*t)) = 0", "Omega = 1.4\neps = 0.1")
    for order in (1, None):
        with pytest.raises(UnsupportedTermError) as exc:
            solvability_conditions(soft, case, order=order)
        msg = str(exc.value)
        assert "'u'" in msg and "O(eps) term E0/4" in msg and "sqrt(2)" in msg and "in value but not in form" in msg
    hard = one("u'' + 2.0*u + eps*0.2*u' = 0.5*cos(Omega*t)", "Omega = 1.4\neps = 0.1")
    with pytest.raises(UnsupportedTermError, match="hard forcing term .* in value but not in form"):
        solvability_conditions(hard, case, order=1)
    res = solvability_conditions(soft, "Omega = sqrt(2) + eps*sigma", order=1)
    E = list(res.slow)[0]  # N&M Sec. 4.1: D1 A = -mu A - i F E/(4 w0), mu = 0.1, F = 0.5
    assert sp.simplify(res.conditions[0] - (-sp.Rational(1, 10) * res.A[0] - sp.I * sp.Rational(1, 2) * E / (4 * sp.sqrt(2)))) == 0


def test_phase_inside_a_symbolic_denominator_is_autonomous():
    """Regression (bug 2): symbolic omegas put exp(i beta) inside the denominator
    1/(8 w0 (w0^2 - Omega1^2)); the polar form was reported non-autonomous.

    u'' + w0^2 u + eps(2 mu u' - K u cos(Omega0 t)) = F cos(Omega1 t), Omega0 = Omega1 + w0 + eps sigma:
    the O(1) response F/(w0^2 - Omega1^2) cos(Omega1 t) times K cos(Omega0 t) is (hand calculation)
    a resonant soft forcing of amplitude Fe = K F/(2 (w0^2 - Omega1^2)). Reference: Nayfeh & Mook (1979)
    Sec. 4.1 forced damped linear oscillator, sigma = ± sqrt(Fe^2/(4 w0^2 a^2) - mu^2), peak
    a = Fe/(2 mu w0). Tolerance 1e-9.
    """
    u = sp.Function("u")(TIME)
    eps, mu, K, F, w0, O0, O1 = sp.symbols("eps mu K F w0 Omega0 Omega1")
    s = WeaklyNonlinearSystem.from_equations(
        [u.diff(TIME, 2) + w0 ** 2 * u + eps * (2 * mu * u.diff(TIME) - K * u * sp.cos(O0 * TIME)) - F * sp.cos(O1 * TIME)],
        [u], eps=eps, parameters={"w0": 1.0, "mu": 0.1, "K": 0.5, "F": 1.0, "Omega1": 0.3, "eps": 0.1})
    res = solvability_conditions(s, "Omega0 = Omega1 + w0 + eps*sigma", order=1)
    assert res.autonomous and len(res.gamma) == 1
    assert not any(e.has(R("beta"), TIME) or e.has(sp.Symbol("T1", real=True)) for e in res.polar)
    Fe = 0.5 * 1.0 / (2 * (1.0 - 0.3 ** 2))
    rel = res.frequency_response()
    assert rel.peak()["a"] == pytest.approx(Fe / (2 * 0.1 * 1.0), rel=1e-9)
    d = rel.amplitudes(np.linspace(-0.5, 0.5, 21))
    resid = _nm_forced_residual(d["a"], d["sigma"], 0.1, 0.0, Fe, 1.0)
    assert d["a"].size == 21 and np.max(np.abs(resid)) < 1e-9 * Fe ** 2 / 4


def test_exp_split_sees_phases_in_numerator_and_denominator():
    """Unit check of the phase splitter (bug 2): exp(i beta) pushed by expand() into an Add
    denominator, a constant phase (0.3) kept in the coefficient, and a phase in an Add that
    cannot be factored raises."""
    from motorlink.errors import DerivationError as DE
    from motorlink.perturbation.mms import T1, _exp_split

    b, w, s = R("beta"), R("w"), R("sigma")
    term = sp.expand(2 * sp.exp(sp.I * s * T1) / (4 * w + 4 * s) * sp.exp(-sp.I * b))
    assert isinstance(term, sp.Mul) and any(isinstance(f, sp.Pow) and f.base.has(b) for f in term.args)
    c, ph = _exp_split(term, {b, T1})
    assert sp.expand(ph - (s * T1 - b)) == 0 and not c.has(b, T1)
    assert sp.simplify(c - 1 / (2 * (w + s))) == 0
    c2, ph2 = _exp_split(sp.exp(sp.I * (b + sp.Rational(3, 10))) * w, {b, T1})
    assert sp.expand(ph2 - b) == 0 and sp.simplify(c2 - w * sp.exp(sp.I * sp.Rational(3, 10))) == 0
    with pytest.raises(DE, match="phase"):
        _exp_split(w / (1 + sp.exp(sp.I * b)), {b, T1})


# ------------------------------------------- regression: folds are saddle-nodes, not junctions
def _subharmonic_fold_by_hand(w0, mu, alpha, F):
    """N&M (1979) Sec. 4.1.3, u'' + w0^2 u + eps(2 mu u' + alpha u^3) = F cos Omega t,
    Omega = 3 w0 + eps sigma, u0 = a cos(w0 t + beta) + 2 Lambda cos(Omega t) with
    Lambda = F/(2 (w0^2 - Omega^2)) taken at Omega = 3 w0 (first order).  Steady states (a != 0):
    mu^2 + (sigma/3 - 3 alpha Lambda^2/w0 - 3 alpha a^2/(8 w0))^2 = 9 alpha^2 Lambda^2 a^2/(16 w0^2),
    i.e. sigma = 9 alpha Lambda^2/w0 + 9 alpha a^2/(8 w0) -+ 3 sqrt(k a^2 - mu^2),
    k = 9 alpha^2 Lambda^2/(16 w0^2).  Derived here with SymPy, independently of the engine:
    the fold is d sigma_-/da = 0; the branches meet (square root zero) at a_j = mu/sqrt(k),
    sigma_j = 9 alpha Lambda^2/w0 + 9 alpha a_j^2/(8 w0).  Returns (a_f, sigma_f, a_j, sigma_j)."""
    a, k, m, al, w, L = sp.symbols("a k m al w L", positive=True)
    s_minus = 9 * al * L ** 2 / w + 9 * al * a ** 2 / (8 * w) - 3 * sp.sqrt(k * a ** 2 - m ** 2)
    sub = {k: 9 * al ** 2 * L ** 2 / (16 * w ** 2)}
    roots = sp.solve(sp.diff(s_minus, a).subs(sub), a)
    assert len(roots) == 1  # one fold on the lower branch, none on the upper one (d sigma_+/da > 0)
    Lam = F / (2 * (w0 ** 2 - 9 * w0 ** 2))
    num = {m: mu, al: alpha, w: w0, L: abs(Lam)}
    a_f = float(roots[0].subs(num))
    s_f = float(s_minus.subs(sub).subs(num).subs(a, a_f))
    a_j = float((m / sp.sqrt(k)).subs(sub).subs(num))
    s_j = float((9 * al * L ** 2 / w + 9 * al * a ** 2 / (8 * w)).subs(num).subs(a, a_j))
    return a_f, s_f, a_j, s_j


@pytest.mark.parametrize("over", [{}, {"mu": 0.05}, {"F": 6.0, "alpha": 0.5}])
def test_subharmonic_folds_are_saddle_nodes_not_the_branch_junction(over):
    """Bug (cross-check against the numeric continuation): folds() reported the junction of the two
    sub-harmonic branches a = 64 mu w0^3/(3 F alpha) (sigma = 0.5753 for the example file), where
    d sigma/da is infinite and the square root vanishes, as a second fold (Jacobian eigenvalues
    0.02, -0.06).  Reference: the hand derivation above (N&M 1979 Sec. 4.1.3).  Tolerance: fold
    amplitude 1e-9 relative, detuning 1e-9 absolute; a zero Jacobian eigenvalue below 1e-8."""
    s = WeaklyNonlinearSystem.from_file(EX / "duffing_subharmonic.toml")
    rel = FrequencyResponseRelation.from_solvability(solvability_conditions(s))
    p = {k.name: v for k, v in s.parameters.items()} | over
    a_f, s_f, a_j, s_j = _subharmonic_fold_by_hand(p["w0"], p["mu"], p["alpha"], p["F"])
    assert a_j == pytest.approx(64 * p["mu"] * p["w0"] ** 3 / (3 * p["F"] * p["alpha"]), rel=1e-12)
    for a_max in (None, 3 * a_f, 10 * a_f):
        folds = rel.folds(over, a_max=a_max)
        assert len(folds) == 1, (a_max, folds)
        f = folds[0]
        assert abs(f["a"] - a_f) < 1e-9 * a_f and abs(f["sigma"] - s_f) < 1e-9
        _, ev = rel.stability([f["a"]], [f["sigma"]], over)
        assert np.min(np.abs(ev)) < 1e-8
    # the junction is a steady state of the relation but not a saddle-node
    assert np.min(np.abs(rel.stability([a_j], [s_j], over)[1])) > 1e-3


def _primary_folds_by_hand(w0, mu, alpha, F):
    """N&M (1979) Sec. 4.1.1 (Eq. 4.1.22): G = rho [mu^2 + (sigma - kappa rho)^2] - f^2 = 0 with
    rho = a^2, kappa = 3 alpha/(8 w0), f = F/(2 w0).  A fold (d sigma/drho = 0) has dG/drho = 0:
    mu^2 + y^2 - 2 kappa rho y = 0, y = sigma - kappa rho; eliminating rho with G = 0 gives the
    quartic (mu^2 + y^2)^2 - 2 kappa f^2 y = 0; each real root y > 0 gives
    rho = (mu^2 + y^2)/(2 kappa y), sigma = y + kappa rho."""
    kappa, f = 3 * alpha / (8 * w0), F / (2 * w0)
    y = np.roots([1.0, 0.0, 2 * mu ** 2, -2 * kappa * f ** 2, mu ** 4])
    y = np.sort(y[(np.abs(y.imag) < 1e-10) & (y.real > 0)].real)
    rho = (mu ** 2 + y ** 2) / (2 * kappa * y)
    return np.sqrt(rho), y + kappa * rho


def test_primary_folds_still_two_also_past_the_peak():
    """The damped Duffing primary resonance keeps its two folds (reference: the quartic above,
    N&M 1979 Sec. 4.1.1), also when the search runs past the peak, where the branches meet and
    turn complex (before the fix a third, false fold was reported at the peak a = F/(2 mu w0)).
    Tolerance: 1e-9 relative in a, 1e-9 absolute in sigma."""
    rel = _duffing_rel()
    p = {k.name: v for k, v in rel.solvability.system.parameters.items()}
    a_ref, s_ref = _primary_folds_by_hand(p["w0"], p["mu"], p["alpha"], p["F"])
    assert a_ref.size == 2
    apk = p["F"] / (2 * p["w0"] * p["mu"])
    for a_max in (None, 3 * apk):
        folds = sorted(rel.folds(a_max=a_max), key=lambda z: z["a"])
        assert len(folds) == 2, (a_max, folds)
        np.testing.assert_allclose([z["a"] for z in folds], np.sort(a_ref), rtol=1e-9)
        np.testing.assert_allclose([z["sigma"] for z in folds], s_ref[np.argsort(a_ref)], atol=1e-9)


def test_parametric_and_superharmonic_folds():
    """Cubic parametric resonance u'' + w0^2 u + eps(2 mu u' + alpha u^3 + 2 f u cos Omega t) = 0,
    Omega = 2 w0 + eps sigma (N&M 1979 Sec. 5.7): branches sigma = 3 alpha a^2/(4 w0) +- const are
    monotonic in a, so no fold (the branches leave a = 0 at pitchforks); the linear Mathieu file
    (amplitude-independent relation) has none either and no peak (DerivationError, not a crash).
    Super-harmonic (N&M Sec. 4.1.2): two folds, each with a zero Jacobian eigenvalue (< 1e-8)."""
    rel = FrequencyResponseRelation.from_solvability(solvability_conditions(one(
        "u'' + w0**2*u + eps*(2*mu*u' + alpha*u**3 + 2*f*u*cos(Omega*t)) = 0",
        "w0 = 1.0\nmu = 0.1\nalpha = 1.0\nf = 0.5\neps = 0.1", "Omega = 2*w0 + eps*sigma")))
    assert len(rel.branches) == 2
    assert rel.folds() == [] and rel.folds(a_max=5.0) == []
    m = FrequencyResponseRelation.from_solvability(solvability_conditions(
        WeaklyNonlinearSystem.from_file(EX / "mathieu.toml")))
    assert m.folds() == []
    with pytest.raises(DerivationError, match="no peak"):
        m.peak()
    sup = FrequencyResponseRelation.from_solvability(solvability_conditions(
        WeaklyNonlinearSystem.from_file(EX / "duffing_superharmonic.toml")))
    for a_max in (None, 3 * sup.peak()["a"]):
        folds = sup.folds(a_max=a_max)
        assert len(folds) == 2
        for z in folds:
            assert np.min(np.abs(sup.stability([z["a"]], [z["sigma"]])[1])) < 1e-8
