"""Electromechanical coupling, kinematic coefficients, self-excitation force and Eq. (34)
(motorlink.model.coupling).

References: the paper's closed forms — Eq. (23) with g1, g2, g3 and the Appendix g4, g5,
g6 (typed in here from the paper, not taken from motorlink.symbolic); Eq. (26)-(28) for
U_ε1; the analytic centripetal load of a uniformly rotating consistent-mass rod
(axial load ρA Ω² ∫ N_b x dx = ρA a² Ω²/3 at the tip, a pure 1·Ω1 harmonic); an
analytic trigonometric polynomial for the FFT; automatic differentiation (CasADi) of
the loop-closure positions against the closed-form kinematic coefficients; and a direct
evaluation of −M(θ)U_ω(θ)Ω1² off the FFT grid for the series reconstruction.
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from motorlink.design import paper_design
from motorlink.model import MotorLinkageSystem
from motorlink.model.coupling import fourier_series, kinematic_coefficients, kinematic_coefficients_sx, \
    self_excitation_force

from figure_checks import assert_axis_labels, assert_png, axes_of, legend_labels


@pytest.fixture(scope="module")
def system():
    return MotorLinkageSystem(paper_design("1-links"))


def _paper_g(motor):
    R, L, sig = motor.stator_inner_radius, motor.core_length, motor.sigma
    Lam, F1, F2, ph = motor.permeance, motor.stator_mmf, motor.rotor_mmf, motor.current_phase
    g = math.pi * R * L * Lam
    g1 = g * F1 * F2 * math.sin(ph)
    g2 = g * (F1 * F2 * math.cos(ph) + F2**2 * math.cos(2 * ph))
    g3 = g * (F1 * F2 * math.sin(ph) + F2**2 * math.sin(2 * ph))
    c = g / (4 * sig**2)
    g4 = c * (F1**2 + F2**2 + 2 * F1 * F2 * math.cos(ph))
    g5 = c * (F1**2 + F2**2 * math.cos(2 * ph) + 2 * F1 * F2 * math.cos(ph))
    g6 = c * (F2**2 * math.sin(2 * ph) + 2 * F1 * F2 * math.sin(ph))
    return g1, g2, g3, g4, g5, g6, sig


def test_rotor_equation_matches_eq23_and_eq28(system):
    """φ̈1 quadratic terms = (1 − s)/J0 × Eq. (23) (without the /J0 typo, NOTES item 6)."""
    d = system.design
    g1, g2, g3, _, _, _, sig = _paper_g(d.motor)
    s = d.motor.slip
    sh = d.motor.shaft
    J0 = d.motor.rotor_inertia + sh.density * math.pi * sh.diameter**4 / 32 * (sh.l11 + sh.l12 + sh.l13)
    c = system.coupling
    assert c.J0 == pytest.approx(J0, rel=1e-12)
    rng = np.random.default_rng(1)
    for _ in range(5):
        U = rng.normal(size=system.n) * 1e-5
        u1, u2 = U[0], U[1]
        const = g1 / (2 * sig**2) * (u1**2 + u2**2)
        cos_part = g3 / (4 * sig**2) * (u1**2 - u2**2) + g2 / (2 * sig**2) * u1 * u2
        sin_part = -(g2 / (4 * sig**2) * (u1**2 - u2**2) - g3 / (2 * sig**2) * u1 * u2)
        f = (1 - s) / J0
        np.testing.assert_allclose(U @ c.K_eps[0] @ U, f * const, rtol=1e-9)
        np.testing.assert_allclose(U @ c.K_eps[1] @ U, f * cos_part, rtol=1e-9)
        np.testing.assert_allclose(U @ c.K_eps[2] @ U, f * sin_part, rtol=1e-9)
    # (U_eps1)_6 = -E2 I2 / J0 (Eq. 28), all other entries zero
    EI = system.properties["crank"].EI
    assert c.U_eps1[5] == pytest.approx(-EI / J0, rel=1e-12)
    assert np.count_nonzero(c.U_eps1) == 1
    assert c.torque_constant == pytest.approx((1 - s) * g1 / J0, rel=1e-9)


def test_magnetic_stiffness_matches_appendix(system):
    """K11, K12, K13 (Eq. 33) entries against the Appendix with g4, g5, g6."""
    _, _, _, g4, g5, g6, _ = _paper_g(system.design.motor)
    K11, K12, K13 = system.coupling.K1
    np.testing.assert_allclose([K11[0, 0], K11[1, 1]], [-2 * g4, -2 * g4], rtol=1e-9)
    np.testing.assert_allclose([K12[0, 0], K12[0, 1], K12[1, 0], K12[1, 1]], [-g5, g6, g6, g5], rtol=1e-9)
    np.testing.assert_allclose([K13[0, 0], K13[0, 1], K13[1, 0], K13[1, 1]], [-g6, -g5, -g5, g6], rtol=1e-9)
    for K in (K11, K12, K13):
        assert np.count_nonzero(K[2:, :]) == 0 and np.count_nonzero(K[:, 2:]) == 0
    t = 0.0123
    w = system.coupling.magnetic_frequency * t
    np.testing.assert_allclose(system.coupling.K01(t), K11 + K12 * math.cos(w) + K13 * math.sin(w))


def test_fourier_series_of_known_signal():
    """3 + 2 cos(θ + 0.3) + 0.5 cos(3θ − 1): exact amplitudes and phases (to 1e-12)."""
    th = 2 * np.pi * np.arange(64) / 64
    x = 3 + 2 * np.cos(th + 0.3) + 0.5 * np.cos(3 * th - 1.0)
    mean, amp, ph = fourier_series(x[:, None], 5)
    assert mean[0] == pytest.approx(3.0, abs=1e-12)
    np.testing.assert_allclose(amp[:, 0], [2, 0, 0.5, 0, 0], atol=1e-12)
    assert ph[0, 0] == pytest.approx(0.3, abs=1e-12) and ph[2, 0] == pytest.approx(-1.0, abs=1e-12)


def test_crank_centripetal_load_is_pure_first_harmonic(system):
    """Only the crank has mass: Q at pin A is ρA a² Ω1²/3 (cos, sin)(Ω1 t) — amplitude
    ρA a²Ω1²/3 at k = 1 in X and Y, phases 0 and −π/2, nothing at k ≠ 1, no mean; no
    load on the crank-root or crank-tip slopes (α = 0 at constant speed)."""
    p = system.p.copy()
    p[3] = p[6] = 0.0  # coupler, rocker mass per length
    mass_at = lambda th: system.matrices_over(th, independent=False, p=p)[0]  # noqa: E731
    W = system.design.operating.crank_speed
    F = self_excitation_force(mass_at, system.fourbar, system.dofmap, W, 6, samples=64)
    a = system.fourbar.crank
    expected = system.properties["crank"].mass_per_length * a**2 * W**2 / 3
    ix, iy = system.dofmap.named["pin_A_x"], system.dofmap.named["pin_A_y"]
    np.testing.assert_allclose(F.amplitude[0, [ix, iy]], expected, rtol=1e-10)
    assert F.phase[0, ix] == pytest.approx(0.0, abs=1e-10)
    assert F.phase[0, iy] == pytest.approx(-math.pi / 2, abs=1e-10)
    assert np.abs(F.amplitude[1:]).max() < 1e-10 * expected
    assert np.abs(F.mean).max() < 1e-10 * expected
    for name in ("crank_root_slope", "crank_root_curvature", "crank_tip_slope"):
        assert np.abs(F.amplitude[:, system.dofmap.named[name]]).max() < 1e-10 * expected


def test_series_reconstructs_force_off_grid(system):
    """N = 12 harmonics reproduce −M(θ)U_ω(θ)Ω1² at 50 random angles (not on the FFT
    grid) to 1e-3 of its largest value."""
    F = system.self_excitation(12)
    W = system.design.operating.crank_speed
    th = np.random.default_rng(2).uniform(0, 2 * np.pi, 50)
    M = system.matrices_over(th, independent=False)[0]
    Uw, _ = system.kinematic_coefficients(th)
    Q = -np.einsum("aij,aj->ai", M, Uw) * W**2
    rec = F.evaluate(th / W)
    err = np.abs(rec - Q).max() / np.abs(Q).max()
    assert err < 1e-3
    assert F.rms_residual < 1e-3 * F.rms_force


def test_kinematic_coefficients_closed_form_vs_autodiff(system):
    th = ca.SX.sym("th")
    Uw, Ue = kinematic_coefficients_sx(system.fourbar, system.dofmap, th)
    f = ca.Function("k", [th], [Uw, Ue])
    angles = np.radians(np.arange(0, 360, 20))
    Uw_n, Ue_n = kinematic_coefficients(system.fourbar, system.dofmap, angles)
    for j, a in enumerate(angles):
        w, e = f(a)
        np.testing.assert_allclose(np.array(w).ravel(), Uw_n[j], atol=1e-10)
        np.testing.assert_allclose(np.array(e).ravel(), Ue_n[j], atol=1e-10)
    # torsion DOFs follow the shaft: U_eps = 1, U_omega = 0; rotor and curvature DOFs 0
    assert np.all(Ue_n[:, 2:4] == 1) and np.all(Uw_n[:, 2:4] == 0)
    assert np.all(Uw_n[:, [0, 1, 5]] == 0) and np.all(Ue_n[:, [0, 1, 5]] == 0)


def test_configuration_equations_at_rest(system):
    """With U = U̇ = 0 and constant speed, the configuration-dependent Eq. (34) gives the
    elastic acceleration −U_ω Ω1² (M(θ) cancels), at θ = Ω1 t."""
    f = system.equations("configuration")
    W = system.design.operating.crank_speed
    for t in (0.0, 0.031, 0.077):
        dd = np.array(f(t, np.zeros(system.n), np.zeros(system.n))).ravel()
        Uw, _ = system.kinematic_coefficients(W * t)
        np.testing.assert_allclose(dd, -Uw[0] * W**2, rtol=1e-7, atol=1e-7 * np.abs(Uw).max() * W**2)


def test_frozen_equations_against_numpy_eq34(system):
    """The frozen ideal-drive Eq. (34) Function against the same equation assembled in numpy
    (an ideal drive holds θ̈ = 0: no rotor term)."""
    f = system.equations("frozen", angle=0.4)
    M, K = system.matrices(0.4, independent=False)
    T = system.T
    F = system.self_excitation(theta0=0.4)
    C, _ = system.damping(T.T @ M @ T, T.T @ K @ T)
    rng = np.random.default_rng(3)
    c = system.coupling
    for t in (0.01, 0.2):
        q = rng.normal(size=T.shape[1]) * 1e-6
        dq = rng.normal(size=T.shape[1]) * 1e-4
        U, dU = T @ q, T @ dq
        rhs = F.evaluate(np.array(t), include_mean=False) - K @ U - c.K01(t) @ U
        ddq = np.linalg.solve(T.T @ M @ T, T.T @ rhs - C @ dq)
        np.testing.assert_allclose(np.array(f(t, U, dU)).ravel(), T @ ddq, rtol=1e-8, atol=1e-10 * np.abs(T @ ddq).max())


def test_coupled_frozen_equations_against_numpy(system):
    """The coupled Eq. (34) (rotor angle a state) against the same equations in numpy:
    [[M, m], [mᵀ, J]] [q̈, δ̈] = [Tᵀ(F_U − K01 U) − K q, F_θ + T_d + J₀UᵀK_ε(t)U] − C [q̇, δ̇]."""
    from motorlink.model.coupled_motion import coupled_damping

    f = system.coupled_equations("frozen", angle=0.4)
    op = system.coupled(0.4)
    o = system.design.options
    C = coupled_damping(op, o.damping_kind, o.damping_ratio)
    F = system.self_excitation(theta0=0.4)
    R = system.rotor_inertia_torque(theta0=0.4)
    c, k = system.coupling, system.kloss
    T = system.T
    nq = T.shape[1]
    rng = np.random.default_rng(5)
    for t in (0.01, 0.2):
        x = rng.normal(size=2 * (nq + 1) + 1) * 1e-5
        q, dl, dq, ddl, Td = x[:nq], x[nq], x[nq + 1:2 * nq + 1], x[2 * nq + 1], x[-1]
        U = T @ q
        w = c.magnetic_frequency * t
        Tm = c.J0 * (U @ c.K_eps[0] @ U + U @ c.K_eps[1] @ U * math.cos(w) + U @ c.K_eps[2] @ U * math.sin(w))
        rhs = np.r_[T.T @ (F.evaluate(np.array(t), include_mean=False) - c.K01(t) @ U) - op.Kq @ q,
                    R.evaluate(np.array(t), include_mean=False)[0] + Td + Tm] - C @ np.r_[dq, ddl]
        acc = np.linalg.solve(op.full_mass(), rhs)
        want = np.r_[dq, ddl, acc, (-k.damping * ddl - Td) / k.rotor_time_constant]
        np.testing.assert_allclose(np.array(f(t, x)).ravel(), want, rtol=1e-8, atol=1e-10 * np.abs(want).max())


def test_frozen_mass_force_and_spectrum_plot(system, tmp_path):
    """mass="frozen": the series reproduces −M(θ0)U_ω(θ)Ω1² (M frozen at θ0 = 0.4)."""
    F = system.self_excitation(12, theta0=0.4, mass="frozen")
    W = system.design.operating.crank_speed
    M0 = system.matrices(0.4, independent=False)[0]
    t = np.array([0.0, 0.05, 0.11])
    Uw, _ = system.kinematic_coefficients(0.4 + W * t)
    Q = -(Uw @ M0.T) * W**2
    assert np.abs(F.evaluate(t) - Q).max() < 1e-3 * np.abs(Q).max()
    # the figure: bars |F_Dk| of the 4 most loaded DOFs at k Omega1 [Hz], one legend entry per DOF
    (ax,) = axes_of(F.plot())
    top = np.argsort(-F.amplitude.max(axis=0))[:4]
    heights = np.array([b.get_height() for b in ax.patches]).reshape(4, -1).T
    np.testing.assert_allclose(heights, np.maximum(F.amplitude[:, top], 1e-300), rtol=1e-12)
    widths = ax.patches[0].get_width()
    centres = np.array([b.get_x() + widths / 2 for b in ax.patches[:F.terms]]) + 1.5 * widths
    np.testing.assert_allclose(centres, np.arange(1, F.terms + 1) * W / (2 * np.pi), rtol=1e-12)
    assert len(legend_labels(ax)) == 4
    assert_axis_labels(ax, "Hz", None)
    F.plot(tmp_path / "spec.png")
    assert_png(tmp_path / "spec.png")
    assert len(F.to_frame()) == system.n * 13
    with pytest.raises(Exception, match="mass"):
        system.self_excitation(mass="average")
