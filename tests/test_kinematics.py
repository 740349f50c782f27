"""Four-bar kinematics (motorlink.model.kinematics).

References: the loop-closure equation itself (O2A + AB − O4B − O2O4 = 0, exact),
central finite differences of the positions (independent numerical method), the
law of cosines for the transmission angle, and the Grashof rule (Norton, *Design of
Machinery*, Sect. 2.12).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from motorlink.errors import AssemblyError
from motorlink.model.kinematics import FourBar

PAPER = FourBar(0.210, 0.585, 0.430, 0.600)


@st.composite
def crank_rockers(draw):
    """Random Grashof crank-rockers: crank shortest, both full-rotation conditions with a
    5 % margin (|b − c| < 0.95 |d − a|, a + d < 0.95 (b + c))."""
    a = draw(st.floats(0.05, 0.3))
    b, c, d = (draw(st.floats(a * 1.5, 1.5)) for _ in range(3))
    assume(abs(b - c) < 0.95 * abs(d - a) and a + d < 0.95 * (b + c))
    return FourBar(a, b, c, d, draw(st.sampled_from(["open", "crossed"])))


@settings(max_examples=40, deadline=None)
@given(crank_rockers())
def test_loop_closure_every_angle(fb):
    """|O2A + AB − O2O4 − O4B| < 1e-12 m at 360 angles (exact loop closure)."""
    t = np.linspace(0, 2 * np.pi, 361)
    s = fb.solve(t)
    a, b, c, d = fb.lengths
    AB = s.B - s.A
    assert np.max(np.abs(np.hypot(AB[:, 0], AB[:, 1]) - b)) < 1e-12
    O4B = s.B - np.array([d, 0.0])
    assert np.max(np.abs(np.hypot(O4B[:, 0], O4B[:, 1]) - c)) < 1e-12
    # coupler direction consistent with theta3
    assert np.max(np.abs(s.A + b * np.stack([np.cos(s.theta3), np.sin(s.theta3)], -1) - s.B)) < 1e-12
    assert fb.grashof() == "crank-rocker"


@settings(max_examples=25, deadline=None)
@given(crank_rockers(), st.floats(0.5, 40.0), st.floats(-100.0, 100.0))
def test_velocities_accelerations_match_finite_differences(fb, omega, alpha):
    """Closed-form ω3, ω4, α3, α4 against central differences of θ3(t), θ4(t) for the
    crank motion θ2(t) = θ0 + ω t + α t²/2 (step 1e-4 s; tolerance 1e-5 relative)."""
    t0 = np.linspace(0, 2 * np.pi, 13)[:-1]
    h = 1e-4 / max(omega, 1.0)

    def ang(t):
        return fb.angles(t0 + omega * t + 0.5 * alpha * t**2)

    (p3, p4), (m3, m4), (z3, z4) = ang(h), ang(-h), ang(0.0)
    unwrap = lambda x: (x + np.pi) % (2 * np.pi) - np.pi  # noqa: E731
    w3_fd, w4_fd = unwrap(p3 - m3) / (2 * h), unwrap(p4 - m4) / (2 * h)
    a3_fd = (unwrap(p3 - z3) - unwrap(z3 - m3)) / h**2
    a4_fd = (unwrap(p4 - z4) - unwrap(z4 - m4)) / h**2
    s = fb.solve(t0, omega, alpha)
    scale_w = np.max(np.abs(s.omega3)) + np.max(np.abs(s.omega4))
    np.testing.assert_allclose(s.omega3, w3_fd, atol=1e-6 * scale_w)
    np.testing.assert_allclose(s.omega4, w4_fd, atol=1e-6 * scale_w)
    scale_a = np.max(np.abs(s.alpha3)) + np.max(np.abs(s.alpha4)) + 1.0
    np.testing.assert_allclose(s.alpha3, a3_fd, atol=2e-4 * scale_a)
    np.testing.assert_allclose(s.alpha4, a4_fd, atol=2e-4 * scale_a)


def test_point_kinematics_finite_differences():
    """dP/dθ2 and d²P/dθ2² of nodes of every link against central differences (h = 1e-5)."""
    t = np.linspace(0, 2 * np.pi, 25)
    h = 1e-5
    for link in ("crank", "coupler", "rocker"):
        for s in (0.0, 0.5, 1.0):
            P, dP, ddP = PAPER.point_kinematics(t, link, s)
            Pp, _, _ = PAPER.point_kinematics(t + h, link, s)
            Pm, _, _ = PAPER.point_kinematics(t - h, link, s)
            np.testing.assert_allclose(dP, (Pp - Pm) / (2 * h), atol=1e-8)
            np.testing.assert_allclose(ddP, (Pp - 2 * P + Pm) / h**2, atol=5e-5)


def test_transmission_angle_law_of_cosines():
    """μ equals the angle between the vectors B→A and B→O4 computed from the positions."""
    t = np.linspace(0, 2 * np.pi, 73)
    s = PAPER.solve(t)
    u, v = s.A - s.B, s.O4 - s.B
    mu = np.arccos(np.sum(u * v, -1) / (np.linalg.norm(u, axis=-1) * np.linalg.norm(v, axis=-1)))
    np.testing.assert_allclose(s.transmission_angle, mu, atol=1e-10)


def test_crossed_branch_is_mirror_of_open():
    """The crossed branch at θ2 is the reflection of the open branch at −θ2."""
    cr = FourBar(0.210, 0.585, 0.430, 0.600, "crossed")
    t = np.linspace(0, 2 * np.pi, 37)
    so, sc = PAPER.solve(-t), cr.solve(t)
    np.testing.assert_allclose(sc.B[:, 0], so.B[:, 0], atol=1e-12)
    np.testing.assert_allclose(sc.B[:, 1], -so.B[:, 1], atol=1e-12)
    assert np.all(PAPER.solve(np.array([0.0])).B[:, 1] > 0)


@pytest.mark.parametrize(
    "lengths, expected",
    [
        ((0.21, 0.585, 0.43, 0.6), "crank-rocker"),  # the paper's linkage
        ((0.5, 0.6, 0.7, 0.2), "double-crank"),  # frame shortest
        ((0.5, 0.6, 0.2, 0.7), "rocker-crank"),  # rocker shortest
        ((0.5, 0.2, 0.6, 0.7), "double-rocker"),  # coupler shortest (Grashof)
        ((0.5, 0.6, 0.7, 0.9), "double-rocker"),  # non-Grashof triple rocker
        ((0.2, 0.5, 0.4, 0.3), "change-point"),  # s + l = p + q
    ],
)
def test_grashof_classes(lengths, expected):
    assert FourBar(*lengths, require_full_rotation=False).grashof() == expected


@pytest.mark.parametrize(
    "lengths, words",
    [
        ((0.5, 0.6, 0.7, 0.9), "crank + frame"),
        ((0.21, 0.9, 0.2, 0.6), "|coupler - rocker|"),
        ((0.2, 0.5, 0.4, 0.3), "change point"),
    ],
)
def test_refuses_crank_that_cannot_turn(lengths, words):
    with pytest.raises(AssemblyError) as err:
        FourBar(*lengths)
    assert words in str(err.value)
    assert isinstance(err.value, ValueError)


def test_bad_length_named():
    with pytest.raises(AssemblyError, match="coupler = -1"):
        FourBar(0.2, -1.0, 0.4, 0.6)


def test_cannot_assemble_angle_named():
    fb = FourBar(0.5, 0.6, 0.7, 0.9, require_full_rotation=False)
    with pytest.raises(AssemblyError, match="crank angle 180 deg"):
        fb.solve(np.array([0.0, math.pi]))
