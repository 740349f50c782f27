"""The paper's own modal system (Eq. 36) through the multiple-scales engine.

References: the full Eq. (34) CasADi Function of motorlink.model (projected with φᵀM, an
independent assembly of the same terms in the 24-space); the textbook linear resonance of a
damped oscillator (Nayfeh & Mook 1979, Sec. 4.1.1: peak amplitude f/(2 ω μ), μ = ξω); the
harmonic-balance continuation of the same modal equations (motorlink.numeric, a different
numerical method); the eigenvalues of the linearised Eq. (34) in q-space.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from motorlink.errors import DesignError
from motorlink.model import build_system
from motorlink.analysis.design_modal import (
    EPSILON_TERMS,
    PaperResonanceAnalysis,
    effective_frequencies,
    modal_coefficients,
    modal_oscillators,
    modal_problem,
    modal_rhs,
    paper_cases,
    paper_resonance_analysis,
)


@pytest.fixture(scope="module")
def sys1():
    return build_system("paper-1links")


@pytest.fixture(scope="module")
def modal1(sys1):
    return sys1.modal(sys1.dofmap.n_independent)


@pytest.fixture(scope="module")
def analysis1():
    return paper_resonance_analysis("paper-1links", max_check_cases=1)


@pytest.mark.parametrize("name,motor", [("paper-1links", True), ("paper-2links", False)])
def test_modal_rhs_is_projected_eq34(name, motor):
    """Eq. (36) from the modal arrays == φᵀ M (Eq. 34 right-hand side at U = φη), all modes."""
    s = build_system(name, include_motor=motor)
    n = s.dofmap.n_independent
    ms = s.modal(n)
    eq34 = s.equations("frozen")
    M = s.matrices(0.0, independent=False)[0]
    f36 = modal_rhs(ms)
    p = [s.design.operating.crank_speed, s.design.magnetic_frequency]
    rng = np.random.default_rng(3)
    for _ in range(5):
        eta = rng.normal(size=n) * 1e-3
        deta = rng.normal(size=n) * 1e-1
        t = float(rng.uniform(0, 1))
        lhs = np.asarray(f36(t, eta, deta, p)).ravel()
        ddU = np.asarray(eq34(t, ms.phi @ eta, ms.phi @ deta)).ravel()
        rhs = ms.phi.T @ M @ ddU
        np.testing.assert_allclose(lhs, rhs, rtol=0, atol=1e-10 * np.abs(rhs).max())


def test_oscillators_are_eq36_term_by_term(modal1):
    """The SymPy equations of modal_oscillators equal the CasADi Eq. (36), with a rotor mode
    retained so that every ε-group (K011..K013, K0ε1..K0ε3, rotor feedback, damping) is non-zero."""
    rot = [m + 1 for m in range(modal1.count) if np.abs(modal1.phi[:2, m]).max() > 1e-9]
    modes = (1, 2, rot[0], rot[1])
    co = modal_coefficients(modal1, modes)
    sz = co.sizes()
    assert all(sz[k] > 0 for k in ("max|K011|", "max|K012|", "max|K013|", "max|K0eps1|", "max|K0eps2|",
                                    "max|K0eps3|"))
    wns = modal_oscillators(co)
    f36 = modal_rhs(co)
    vals = dict(wns.parameters)
    rng = np.random.default_rng(7)
    x, v, a = wns.x, wns.v, wns.acc
    t = sp.Symbol("t", real=True)
    for _ in range(3):
        eta = rng.normal(size=4) * 1e-3
        deta = rng.normal(size=4) * 1e-1
        tt = float(rng.uniform(0, 1))
        acc = np.asarray(f36(tt, eta, deta, [co.crank_speed, co.magnetic_frequency])).ravel()
        sub = {**vals, **dict(zip(x, eta)), **dict(zip(v, deta)), **dict(zip(a, acc))}
        sub = {**sub, **{s_: val for s_, val in zip([t], [tt])}}
        for e, ar in zip(wns.equations, acc):
            scale = abs(ar) + float(np.max(co.omega) ** 2 * np.abs(eta).max())
            res = float(sp.N(e.subs({sp.Symbol(k.name, real=True): val for k, val in sub.items()})))
            assert abs(res) <= 1e-9 * scale


def test_effective_frequencies_match_linearised_eq34(sys1, modal1):
    """Eigenfrequencies of the constant linear part of Eq. (36) (all modes) equal those of the
    linearised Eq. (34) in q-space: Mq⁻¹ Tᵀ(K + K11 + M U_ε U_ε1ᵀ)T (independent assembly)."""
    M, K = sys1.matrices(0.0, independent=False)
    Ue = sys1.kinematic_coefficients(0.0)[1][0]
    c = sys1.coupling
    T = sys1.T
    A = np.linalg.solve(T.T @ M @ T, T.T @ (K + c.K1[0] + M @ np.outer(Ue, c.U_eps1)) @ T)
    ref = np.sort(np.sqrt(np.linalg.eigvals(A).real)) / (2 * math.pi)
    got = effective_frequencies(modal1)
    np.testing.assert_allclose(got, ref, rtol=1e-8)
    # the rotor feedback softens mode 1 by far more than a "small" term: ~12 %
    assert got[0] < 0.92 * modal1.frequencies_hz[0]


def test_textbook_linear_resonance_damping_only(modal1):
    """Damping as the only ε-term: the MMS peak of kΩ1 ≈ ω1 is the textbook f/(2 ω μ) at σ = 0
    (Nayfeh & Mook 1979, Sec. 4.1.1), μ = ξ ω, f = |F0D_k| (Ω1,case/Ω1)²."""
    from motorlink.analysis.design_modal import _make_case, analyse_case

    co = modal_coefficients(modal1, (1, 2, 3))
    case = _make_case("6*Omega1 - omega1", [(0, 6, -1, 0, 0)], "test", "super-harmonic")
    an = analyse_case(co, case, epsilon_terms=("damping",))
    assert an.excited and an.relation is not None
    w, xi = co.omega[0], co.xi[0]
    f = abs(co.F0D[5, 0]) * (w / 6 / co.crank_speed) ** 2
    assert an.peak["a"] == pytest.approx(f / (2 * w * xi * w), rel=1e-9)
    assert an.peak["sigma"] == pytest.approx(0.0, abs=1e-9 * w)


def test_analysis_coefficients_and_cases(analysis1, modal1):
    an = analysis1
    assert isinstance(an, PaperResonanceAnalysis)
    s = an.coefficients.sizes()
    # the rotor transverse DOFs do not couple to the linkage: magnetic terms vanish in linkage modes
    for k in ("max|K011|", "max|K012|", "max|K013|", "max|K0eps1|", "max|K0eps2|", "max|K0eps3|"):
        assert s[k] == 0.0
        assert an.full_sizes[k] > 0.0
    assert an.rotor_modes and all(modal1.frequencies_hz[m - 1] > 500 for m in an.rotor_modes)
    names = [c.case.name for c in an.cases]
    assert names[:3] == [c.name for c in paper_cases("paper-1links", 3)]
    sup, comb, both = an.cases[:3]
    w = modal1.omega[0]
    W1, W0 = modal1.crank_speed, modal1.magnetic_frequency
    assert sup.nominal_detuning[0] == pytest.approx(10 * W1 - w, rel=1e-12)
    assert comb.nominal_detuning[0] == pytest.approx(W0 - W1 - w, rel=1e-12)
    assert sup.excited and sup.peak is not None
    assert not comb.excited and comb.curve is None
    assert both.excited and both.peak["a"] == pytest.approx(sup.peak["a"], rel=1e-9)
    # a case near the nominal speed found by the check at the frozen angle
    assert any(c.case.source == "check" for c in an.cases)
    d = an.to_dict()
    assert d["coefficient_sizes"]["max|K012|"] == 0.0 and len(d["cases"]) == len(an.cases)
    assert "Resonance analysis" in an.summary()
    assert "\\frac" in an.latex()
    assert len(an.to_frame()) == len(an.cases)


def test_analysis_plot(analysis1, tmp_path):
    analysis1.plot(tmp_path / "frc")
    assert (tmp_path / "frc.png").stat().st_size > 1000


def test_mms_against_harmonic_balance():
    """MMS relation vs HB continuation of the same Eq. (36) (1-links, 6Ω1 ≈ ω1).

    Damping only: first-order MMS is exact to O(ξ²): 0.3 % in the peak frequency (the HB
    points are ~0.16 % apart), 1 % in amplitude.  All ε-terms: the rotor feedback is
    |b1 u1|/ω1² ≈ 0.22, not small; first order then misses the peak frequency by O(ε²/8)
    and the amplitude by the factor ω1/ω1,eff (the exact resonance is at ω1,eff) - checked
    to 3 % against that ratio, and to 1.5 % in frequency.  H = 8 harmonics of Ω1 suffice: the
    linkage-mode equations are linear in η, so harmonic 6 does not mix with the others.
    """
    from motorlink.analysis.design_response import paper_frequency_response

    a = paper_frequency_response("paper-1links", "6*Omega1 - omega1", epsilon_terms=("damping",), harmonics=8, span=0.06)
    assert abs(a.agreement["peak_frequency_rel_diff"]) < 3e-3
    assert abs(a.agreement["peak_amplitude_rel_diff"]) < 1e-2
    b = paper_frequency_response("paper-1links", "6*Omega1 - omega1", harmonics=8, span=0.06)
    assert abs(b.agreement["peak_frequency_rel_diff"]) < 1.5e-2
    ms = build_system("paper-1links").modal(23)
    ratio = ms.frequencies_hz[0] / effective_frequencies(ms)[0]
    got = b.agreement["numeric_peak_amplitude"] / b.agreement["mms_peak_amplitude"]
    assert got == pytest.approx(ratio, rel=3e-2)
    assert "harmonic balance" in b.summary() and len(b.to_frame()) == len(b.excitation)


@pytest.mark.parametrize(
    "kw,match",
    [
        ({"epsilon_terms": ("bogus",)}, "epsilon_terms"),
        ({"modes": (0, 1)}, "modes"),
        ({"modes": (1, 1)}, "modes"),
    ],
)
def test_bad_input_oscillators(modal1, kw, match):
    with pytest.raises(DesignError, match=match):
        modal_oscillators(modal1, **kw)


def test_bad_input_problem_and_analysis(modal1):
    rot = [m + 1 for m in range(modal1.count) if np.abs(modal1.phi[:2, m]).max() > 1e-9]
    with pytest.raises(DesignError, match="quasi-periodic"):
        modal_problem(modal1, modes=(1, rot[0]))
    with pytest.raises(DesignError, match="frequency"):
        modal_problem(modal1, frequency="Omega2", modes=(1,))
    with pytest.raises(DesignError, match="harmonics"):
        modal_oscillators(modal1, modes=(1,), harmonics=(0,))
    with pytest.raises(DesignError, match="tolerance"):
        paper_resonance_analysis("paper-1links", tolerance=2.0)
    assert set(EPSILON_TERMS) >= {"damping", "rotor_stiffness"}


def test_self_excitation_force_scales_with_crank_speed_squared():
    """Eq. (29)-(30) at constant speed: Q = -M U_ω Ω1², so the modal force at 1.5 Ω1 is 2.25
    times the force at Ω1 (same phase Ω1 t); 'fixed' keeps it unchanged."""
    import casadi as ca

    from motorlink.design import paper_design
    from motorlink.model import build_system

    ms = build_system(paper_design("1-links")).modal(count=3)
    w1, w0 = ms.crank_speed, ms.magnetic_frequency
    zero = np.zeros(3)
    sq = modal_rhs(ms, epsilon_terms=("damping",))
    fx = modal_rhs(ms, epsilon_terms=("damping",), forcing="fixed")
    for t in (0.013, 0.077):
        at_nominal = np.array(sq(t, zero, zero, ca.DM([w1, w0]))).ravel()
        np.testing.assert_allclose(at_nominal, np.array(fx(t, zero, zero, ca.DM([w1, w0]))).ravel(), rtol=1e-13)
        tau = t / 1.5  # same crank angle Ω1 t at 1.5 Ω1
        fast = np.array(sq(tau, zero, zero, ca.DM([1.5 * w1, w0]))).ravel()
        np.testing.assert_allclose(fast, 2.25 * at_nominal, rtol=1e-12)
        np.testing.assert_allclose(np.array(fx(tau, zero, zero, ca.DM([1.5 * w1, w0]))).ravel(), at_nominal, rtol=1e-12)
