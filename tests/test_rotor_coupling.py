"""The rotor angle as a coordinate (model/rotor.py, model/coupled_motion.py; issue 9).

References, each independent of the code under test:

* Interlacing (Rayleigh's theorem of constraint, Courant–Fischer; e.g. Géradin & Rixen,
  *Mechanical Vibrations*, 3rd ed., Sect. 2.12): holding the rotor angle (the ideal drive) is one
  constraint on the coupled system, so every elastic frequency of the coupled system is at or
  above the ideal-drive one, and at or below the next one.
* The limits J₀ → ∞ (the ideal drive) and J₀ → 0 with a massless shaft (a crank root that
  transmits no moment: the linkage alone with a free crank-root rotation, the no-motor model
  with a 1e-3 N m/rad root spring, the softest plausible).
* The independent frame model with a free rotor (tests/test_model_validation.py).
* Time integration of the full coupled Eq. (34) (frozen and configuration-dependent) from a
  small elastic perturbation: the observed frequency (Prony's method on the coupler midpoint)
  equals the coupled mode, not the ideal-drive one.
* The Kloss curve T/T_b = 2/(s/s_b + s_b/s) (Fitzgerald & Kingsley, *Electric Machinery*, 6th
  ed., Sect. 6.5): it passes through the rated point, peaks at T_b at s_b, and its slope at s
  against a central difference.
"""
from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from motorlink.design import paper_design
from motorlink.cli.commands.model import modes_command
from motorlink.model import MotorLinkageSystem
from motorlink.model.rotor import kloss_characteristic

ANGLES = np.radians(np.arange(0, 360, 30))


def _with_motor(d, **kw):
    return d.with_(motor=replace(d.motor, **kw))


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    J10=st.floats(1e-4, 0.2),
    thickness=st.floats(3e-3, 8e-3),
    d_shaft=st.floats(0.012, 0.03),
    variant=st.sampled_from(["1-links", "2-links"]),
)
def test_interlacing_coupled_above_ideal_below_next(J10, thickness, d_shaft, variant):
    d = paper_design(variant)
    d = _with_motor(d, rotor_inertia=J10, shaft=replace(d.motor.shaft, diameter=d_shaft))
    lk = d.linkage
    d = d.with_(linkage=replace(lk, crank=replace(lk.crank, thickness=thickness),
                                coupler=replace(lk.coupler, thickness=thickness)))
    s = MotorLinkageSystem(d)
    coupled = s.sweep(ANGLES, 4, shapes=False).frequencies_hz
    ideal = s.sweep(ANGLES, 5, shapes=False, drive="ideal").frequencies_hz
    assert np.all(coupled >= ideal[:, :4] * (1 - 1e-10))
    assert np.all(coupled <= ideal[:, 1:5] * (1 + 1e-10))


def test_large_rotor_inertia_gives_the_ideal_drive():
    d = paper_design("1-links")
    s = MotorLinkageSystem(_with_motor(d, rotor_inertia=1e5))  # the largest plausible J10
    c = s.sweep(ANGLES, 5, shapes=False).frequencies_hz
    i = s.sweep(ANGLES, 5, shapes=False, drive="ideal").frequencies_hz
    assert np.abs(c / i - 1).max() < 1e-6


def test_vanishing_rotor_inertia_gives_a_moment_free_crank_root():
    d = paper_design("1-links")
    sh = replace(d.motor.shaft, density=100.0)  # the lightest plausible shaft material (1.3 % of steel)
    s = MotorLinkageSystem(_with_motor(d, rotor_inertia=1e-8, shaft=sh))
    c = s.sweep(ANGLES, 3, shapes=False).frequencies_hz
    free = MotorLinkageSystem(d.with_(linkage=replace(d.linkage, crank_root="spring", crank_root_stiffness=1e-3)),
                              include_motor=False)
    f = free.sweep(ANGLES, 4, shapes=False).frequencies_hz
    assert np.all(f[:, 0] < 0.2)  # the mechanism mode of the (nearly) free root
    err = np.abs(c / f[:, 1:] - 1).max()
    assert err < 3e-4, err  # measured 1.1e-4: the light shaft still carries a little torsional inertia


def _prony_frequencies(t, y, order=8):
    """Frequencies [Hz] of a sum of damped sinusoids by linear prediction (Prony)."""
    A = np.column_stack([y[order - k - 1: len(y) - k - 1] for k in range(order)])
    a = np.linalg.lstsq(A, y[order:], rcond=None)[0]
    z = np.roots(np.r_[1.0, -a])
    dt = t[1] - t[0]
    f = np.abs(np.angle(z)) / (2 * math.pi * dt)
    return np.unique(np.round(f[np.abs(z) > 0.9], 6))


@pytest.mark.parametrize("kind", ["frozen", pytest.param("configuration", marks=pytest.mark.slow)])
def test_time_integration_oscillates_at_the_coupled_frequency(kind):
    import casadi as ca

    d = paper_design("1-links")
    d = d.with_(operating=replace(d.operating, crank_speed=2 * math.pi * 0.01))  # quasi-frozen configuration
    d = d.with_(options=replace(d.options, damping_ratio=1e-6))
    s = MotorLinkageSystem(d)
    f = s.coupled_equations(kind)
    nq = s.T.shape[1]
    ideal_hz, phi = s.modes(0.0, 1, drive="ideal")
    x0 = np.zeros(2 * (nq + 1) + 1)
    x0[:nq] = np.linalg.pinv(s.T) @ phi[:, 0] * 1e-6  # the IDEAL-drive mode 1, released
    tg = np.linspace(0.0, 0.12, 1201)
    X, T = ca.SX.sym("x", x0.size), ca.SX.sym("t")  # SX: the same equations, cheaper per step
    integ = ca.integrator("I", "cvodes", {"x": X, "t": T, "ode": f(T, X)}, 0.0, tg, {"abstol": 1e-13, "reltol": 1e-9})
    U = np.array(integ(x0=x0)["xf"]).T[:, :nq] @ s.T.T
    y = U[:, s.dofmap.index("U12")]
    found = _prony_frequencies(tg, y - y.mean())
    coupled = s.natural_frequencies(0.0, 2)
    near = found[np.argmin(np.abs(found - coupled[0]))]
    assert near == pytest.approx(coupled[0], rel=2e-3)
    assert abs(near - ideal_hz[0]) > 2.5  # 31.67 Hz, not the ideal drive's 28.67 Hz


def test_kloss_curve_rated_point_breakdown_and_slope():
    m = paper_design("1-links").motor
    k = kloss_characteristic(m)
    s_n = 1 - m.rated_speed / (2 * math.pi * m.supply_frequency / m.pole_pairs)
    assert k.torque(s_n) == pytest.approx(m.rated_power / m.rated_speed, rel=1e-12)
    s = np.linspace(1e-3, 0.9, 200001)
    T = k.torque(s)
    assert T.max() == pytest.approx(m.breakdown_torque_ratio * k.rated_torque, rel=1e-8)
    assert s[T.argmax()] == pytest.approx(k.breakdown_slip, abs=1e-5)
    h = 1e-6
    num = (k.torque(m.slip + h) - k.torque(m.slip - h)) / (2 * h)
    assert k.torque_slope == pytest.approx(num, rel=1e-7)
    assert k.damping == pytest.approx(num / k.synchronous_speed, rel=1e-7)
    assert k.slip_under_load(k.rated_torque) == pytest.approx(s_n, rel=1e-10)
    assert k.dynamic_damping(0.0) == k.damping
    assert k.dynamic_damping(1 / k.rotor_time_constant) == pytest.approx(k.damping / 2)


def test_modes_command_reports_the_coupled_modes_and_the_rigid_mode():
    out = json.loads(modes_command("paper-1links", angles="0,330", count=3, as_json=True))
    assert out["drive"] == "coupled"
    f = np.array(out["frequency_hz"])
    ideal = json.loads(modes_command("paper-1links", angles="0,330", count=3, as_json=True, no_motor=True))
    assert np.all(f[:, 0] > np.array(ideal["frequency_hz"])[:, 0])
    rm = out["rigid_mode"]
    assert rm["frequency_hz"] == 0.0 and rm["damping_ratio"] is None
    k = kloss_characteristic(paper_design("1-links").motor)
    assert rm["electromechanical_damping_N_m_s"] == pytest.approx(k.damping)
    J = np.array(rm["inertia_kg_m2"])
    assert np.all(J > 0.021)


def test_coupled_modal_system_definitions():
    """ψ = (φ, ψ_θ) is mass-normalised in the coupled mass and K-orthogonal; F0D carries the
    rotor row's share; the paper's form −(φᵀMU_ε)T/J₀ equals ψ_θ T."""
    s = MotorLinkageSystem(paper_design("1-links"))
    ms = s.modal(4, angle=0.5)
    op = s.coupled(0.5)
    phi_q = np.linalg.pinv(s.T) @ ms.phi
    Psi = np.vstack([phi_q, ms.rotor_participation[None, :]])
    np.testing.assert_allclose(Psi.T @ op.full_mass() @ Psi, np.eye(4), atol=1e-9)
    np.testing.assert_allclose(Psi.T @ op.full_stiffness() @ Psi, np.diag(ms.omega**2), rtol=1e-9,
                               atol=1e-6 * ms.omega[-1] ** 2)
    F = s.self_excitation(theta0=0.5)
    R = s.rotor_inertia_torque(theta0=0.5)
    np.testing.assert_allclose(ms.F0D, F.complex_amplitude @ ms.phi + R.complex_amplitude[:, :1] * ms.rotor_participation,
                               rtol=1e-12)
    np.testing.assert_allclose(-ms.phiT_M_Ueps / op.J0, ms.rotor_participation, rtol=1e-12)
    assert abs(R.mean[0]) < 1e-6 * np.abs(R.amplitude).max()  # ½ dJ/dθ Ω1² has no mean
