"""The paper's own modal system (Eq. 36) through the multiple-scales engine.

References: the full Eq. (34) CasADi Function of motorlink.model (projected with φᵀM, an
independent assembly of the same terms in the 24-space); the textbook linear resonance of a
damped oscillator (Nayfeh & Mook 1979, Sec. 4.1.1: peak amplitude f/(2 ω μ), μ = ξω); the
harmonic-balance continuation of the same modal equations (motorlink.numeric, a different
numerical method); the eigenvalues of the linearised Eq. (34) in q-space.
"""
from __future__ import annotations

from dataclasses import replace

import math

import numpy as np
import scipy.linalg as sl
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

from figure_checks import assert_axis_labels, assert_has_line, assert_png, axes_of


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
    """Eq. (36) from the modal arrays == the projection of Eq. (34), all modes.

    Ideal drive (no motor): φᵀM (Eq. 34 at U = φη). With the motor: Ψᵀ M_c (coupled Eq. 34
    with the rotor angle as a state, model/coupled_motion.py, at q = φ_q η, δ = ψ_θ η), at
    rest in velocity (the full model's electromechanical torque is a lag state, the modal one
    its frequency-domain damping c(ω_r); velocities are compared in test_design_response)."""
    s = build_system(name, include_motor=motor)
    n = s.dofmap.n_independent
    ms = s.modal(n)
    f36 = modal_rhs(ms)
    p = [s.design.operating.crank_speed, s.design.magnetic_frequency]
    rng = np.random.default_rng(3)
    if motor:
        eq = s.coupled_equations("frozen")
        op = s.coupled(0.0)
        phi_q = np.linalg.pinv(s.T) @ ms.phi
        Psi = np.vstack([phi_q, ms.rotor_participation[None, :]])
        nq = s.T.shape[1]
    else:
        eq34 = s.equations("frozen")
        M = s.matrices(0.0, independent=False)[0]
    for _ in range(5):
        eta = rng.normal(size=n) * 1e-3
        deta = np.zeros(n) if motor else rng.normal(size=n) * 1e-1
        t = float(rng.uniform(0, 1))
        lhs = np.asarray(f36(t, eta, deta, p)).ravel()
        if motor:
            x = np.zeros(2 * (nq + 1) + 1)
            x[:nq + 1] = Psi @ eta
            acc = np.asarray(eq(t, x)).ravel()[nq + 1: 2 * nq + 2]
            rhs = Psi.T @ op.full_mass() @ acc
        else:
            ddU = np.asarray(eq34(t, ms.phi @ eta, ms.phi @ deta)).ravel()
            rhs = ms.phi.T @ M @ ddU
        np.testing.assert_allclose(lhs, rhs, rtol=0, atol=1e-10 * np.abs(rhs).max())


def test_oscillators_are_eq36_term_by_term(modal1):
    """The SymPy equations of modal_oscillators equal the CasADi Eq. (36), with a rotor mode
    retained so that every ε-group (K011..K013, K0ε1..K0ε3, rotor feedback, damping) is non-zero."""
    rot = [m + 1 for m in range(modal1.count) if np.abs(modal1.phi[:2, m]).max() > 1e-9]
    modes = (1, 2, rot[0], rot[1])
    co = replace(modal_coefficients(modal1, modes), damping_matrix=None)  # the engine's damping is diagonal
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
    linearised coupled Eq. (34): K_c + K11 against [[M, m], [mᵀ, J]] (independent assembly of the
    full symmetric pencil, its zero rigid mode dropped)."""
    op = sys1.coupled(0.0)
    T = sys1.T
    Kc = op.full_stiffness()
    Kc[:-1, :-1] += T.T @ sys1.coupling.K1[0] @ T
    lam = np.sort(sl.eigh(Kc, op.full_mass(), eigvals_only=True))
    ref = np.sqrt(np.maximum(lam[1:], 0)) / (2 * math.pi)
    got = effective_frequencies(modal1)
    np.testing.assert_allclose(got, ref, rtol=1e-7)
    assert abs(lam[0]) < 1e-6 * lam[1]
    # the finite rotor inertia RAISES ω1 (a constraint released): 31.67 Hz against 28.67 Hz
    ideal = sys1.natural_frequencies(0.0, 1, drive="ideal")[0]
    assert got[0] > 1.08 * ideal

def test_textbook_linear_resonance_damping_only(modal1):
    """Damping as the only ε-term: the MMS peak of kΩ1 ≈ ω1 is the textbook f/(2 ω μ) at σ = 0
    (Nayfeh & Mook 1979, Sec. 4.1.1), μ = ξ ω, f = |F0D_k| (Ω1,case/Ω1)²."""
    from motorlink.analysis.design_modal import design_case, analyze_case

    co = modal_coefficients(modal1, (1, 2, 3))
    case = design_case("6*Omega1 - omega1", [(0, 6, -1, 0, 0)], "test", "super-harmonic")
    an = analyze_case(co, case, epsilon_terms=("damping",))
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
    assert names[:3] == [c.name for c in paper_cases(an.design, 3)]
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
    """One panel per excited case: its multiple-scales curve against the crank speed [Hz], the peak marked."""
    curves = [c for c in analysis1.cases if c.curve is not None and len(c.curve["a"])]
    axes = axes_of(analysis1.plot())
    assert curves and len(axes) == len(curves)
    for ax, c in zip(axes, curves):
        x = c.curve["excitation"] / (2 * np.pi)
        o = np.argsort(x)
        a = np.where(c.curve["stable"][o], c.curve["a"][o], np.nan)
        assert_has_line(ax, x[o], a, label="multiple scales (stable)", rtol=1e-12)
        if c.peak is not None:
            assert any(np.allclose(ln.get_xdata(), [c.peak["excitation"] / (2 * np.pi)], rtol=1e-12)
                       and np.allclose(ln.get_ydata(), [c.peak["a"]], rtol=1e-12) for ln in ax.get_lines())
        assert_axis_labels(ax, "Hz", None)
        assert c.case.name in ax.get_title()
    analysis1.plot(tmp_path / "frc")
    assert_png(tmp_path / "frc.png")


def test_mms_against_harmonic_balance():
    """MMS relation vs HB continuation of the same Eq. (36) (1-links, 6Ω1 ≈ ω1, coupled modes).

    With the rotor coupling exact in the O(1) operator the remaining ε-terms on the linkage
    modes are the damping (K011-K013 and K0ε vanish there in the paper's model), so first-order
    MMS is exact to O(ξ²): measured 0.011 % in the peak frequency and 0.032 % in amplitude (all
    ε-terms), where the old O(ε) rotor feedback gave +0.8 % / −12 %. Allowed 0.1 % / 0.3 %.
    H = 8 harmonics of Ω1 suffice: the linkage-mode equations are linear in η.
    """
    from motorlink.analysis.design_response import paper_frequency_response

    a = paper_frequency_response("paper-1links", "6*Omega1 - omega1", epsilon_terms=("damping",), harmonics=8, span=0.06)
    assert abs(a.agreement["peak_frequency_rel_diff"]) < 1e-3
    assert abs(a.agreement["peak_amplitude_rel_diff"]) < 3e-3
    b = paper_frequency_response("paper-1links", "6*Omega1 - omega1", harmonics=8, span=0.06)
    assert abs(b.agreement["peak_frequency_rel_diff"]) < 1e-3
    assert abs(b.agreement["peak_amplitude_rel_diff"]) < 3e-3
    ms = build_system("paper-1links").modal(23)
    assert effective_frequencies(ms)[0] == pytest.approx(ms.frequencies_hz[0], rel=1e-9)  # no O(ε) linear term left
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


def test_paper_case_setup_is_what_the_frequency_response_runs():
    """``paper_case_setup`` (the case's Eq. 36 problem, Ω1 range and harmonics, also timed by
    benchmarks/bench_linkage_scaling.py) is the branch ``paper_frequency_response`` computes:
    6Ω1 ≈ ω1 of paper-1links, H = 8.  The range is σ in ±span ω1 around the MMS peak (its
    definition), the problem has 2 r states, the case's k and mode are read from the text."""
    from motorlink.analysis.design_response import paper_case_setup, paper_frequency_response

    su = paper_case_setup("paper-1links", "6*Omega1 - omega1", harmonics=8, span=0.06)
    assert (su.harmonic, su.mode, su.index, su.harmonics) == (6, 1, 0, 8)
    assert su.problem.nx == 2 * len(su.coefficients.modes) == 6
    lo, hi = su.omega_range
    sigma = su.analysis.relation.peak()["sigma"]
    assert 6 * lo == pytest.approx(su.omega + sigma - 0.06 * su.omega, rel=1e-12)
    assert 6 * hi == pytest.approx(su.omega + sigma + 0.06 * su.omega, rel=1e-12)
    a = paper_frequency_response("paper-1links", "6*Omega1 - omega1", harmonics=8, span=0.06)
    assert a.excitation.min() >= lo * (1 - 1e-9) and a.excitation.max() <= hi * (1 + 1e-9)
    assert a.numeric.discretization.H == su.harmonics
    with pytest.raises(DesignError, match="need one relation"):
        paper_case_setup("paper-1links", "Omega0 - omega1")
