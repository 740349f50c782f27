"""Validation of the paper-element model against independent references.

1. ``tests/reference_fe.py``: an independent cubic Euler–Bernoulli frame FE model
   (40 elements per link, converged to ~3e-6 relative: 40 vs 80 elements), at 12 crank
   angles, both presets, modes 1-5, without the motor (crank clamped to a rigid drive)
   and with the motor (reference: crank root on a torsional spring GJ/(l12 + l13),
   the shaft between rotor and output).
   Tolerances: the paper's 1-2-2 quintic mesh is coarse but its elements are quintic;
   measured 7e-6 (modes 1-3) and 1.3e-3 (modes 4-5); allowed 5e-5 and 5e-3. A refined
   4-8-8 quintic mesh must agree to 2e-5 (measured 6e-7, the reference's own error).
2. Blevins, *Formulas for Natural Frequency and Mode Shape* (1979), Table 8-1: a single
   cantilever / clamped-pinned link, λ = 1.87510407, 4.69409113, 7.85475744 and
   3.92660231, 7.06858275, 10.21017612; f = λ²/(2πL²)·√(EI/ρA).
3. The motor element's effect on the first three frequencies (the paper: none):
   measured ≤ 0.7 % (1-links), ≤ 0.17 % (2-links); asserted < 1 %.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg as sl

import reference_fe as ref
from motorlink.design import paper_design
from motorlink.design.specs import Mesh
from motorlink.model import MotorLinkageSystem
from motorlink.model.assembly import build_assembly
from motorlink.model.dofs import straight_beam_dofmap

ANGLES = np.radians(np.arange(0, 360, 30))


def _props(s):
    return {k: (p.mass_per_length, p.EA, p.EI) for k, p in s.properties.items()}


@pytest.fixture(scope="module", params=["1-links", "2-links"])
def preset(request):
    d = paper_design(request.param)
    s = MotorLinkageSystem(d, include_motor=False)
    R = np.array([ref.four_bar_frequencies(a, s.fourbar.lengths, _props(s), n_per_link=40, count=5) for a in ANGLES])
    return d, s, R


def test_paper_mesh_against_reference_fe(preset):
    d, s, R = preset
    P = s.sweep(ANGLES, 5).frequencies_hz
    err = np.abs(P / R - 1)
    assert err[:, :3].max() < 5e-5, err.max(axis=0)
    assert err[:, 3:].max() < 5e-3, err.max(axis=0)


def test_refined_quintic_mesh_against_reference_fe(preset):
    d, _, R = preset
    s = MotorLinkageSystem(d.with_(mesh=Mesh(4, 8, 8)), include_motor=False)
    F = s.sweep(ANGLES, 5).frequencies_hz
    assert np.abs(F / R - 1).max() < 2e-5


def test_ideal_drive_with_motor_element_against_reference_fe_with_shaft_spring():
    """The motor element with an IDEAL drive (rotor angle held): the crank root sits on the
    shaft's torsional spring GJ/(l12 + l13) to the ground."""
    d = paper_design("1-links")
    s = MotorLinkageSystem(d)
    sh = d.motor.shaft
    k = sh.shear_modulus * sh.polar_moment / (sh.l12 + sh.l13)
    th = ANGLES[::3]
    R = np.array([ref.four_bar_frequencies(a, s.fourbar.lengths, _props(s), n_per_link=40, count=5, k_root=k)
                  for a in th])
    P = s.sweep(th, 5, drive="ideal").frequencies_hz
    err = np.abs(P / R - 1)
    assert err[:, :3].max() < 5e-5 and err[:, 3:].max() < 5e-3, err.max(axis=0)


def _free_rotor(d):
    sh = d.motor.shaft
    J1 = sh.density * sh.polar_moment
    return (d.motor.rotor_inertia + J1 * sh.l11, sh.shear_modulus * sh.polar_moment, J1, sh.l12, sh.l13)


@pytest.mark.parametrize("variant", ["1-links", "2-links"])
def test_coupled_modes_against_reference_fe_with_free_rotor(variant):
    """The coupled rotor–linkage modes (rotor angle free, model/rotor.py) against the independent
    frame model with a FREE rotor of inertia J10 + ρJ_p l11 behind the shaft's two torsion
    elements (reference_fe.py, absolute angles, its rigid mode dropped): 12 crank angles, modes
    1-3 (the paper's 1-2-2 quintic mesh; the frame model's own error is ~3e-6).
    Measured: 1-links ≤ 7e-6, 2-links ≤ 7e-6 (modes 1-3). Allowed 5e-5. At crank angle 0 the
    1-links' ω1 is 31.67 Hz (ideal drive 28.67 Hz)."""
    d = paper_design(variant)
    s = MotorLinkageSystem(d)
    R = np.array([ref.four_bar_frequencies(a, s.fourbar.lengths, _props(s), n_per_link=40, count=3,
                                           free_rotor=_free_rotor(d)) for a in ANGLES])
    P = s.sweep(ANGLES, 3).frequencies_hz
    err = np.abs(P / R - 1)
    assert err.max() < 5e-5, err.max(axis=0)
    if variant == "1-links":
        assert P[0, 0] == pytest.approx(31.67, abs=0.01)


BLEVINS = {
    ("clamped", "free"): (1.87510407, 4.69409113, 7.85475744),
    ("clamped", "pinned"): (3.92660231, 7.06858275, 10.21017612),
}


@pytest.mark.parametrize("bc", list(BLEVINS))
@pytest.mark.parametrize("n_el, tol", [(2, (1e-5, 2e-3, 1e-2)), (8, (1e-6, 1e-6, 1e-6))])
def test_single_link_blevins(bc, n_el, tol):
    d = paper_design("1-links")
    s = MotorLinkageSystem(d, include_motor=False)
    p = s.properties["crank"]
    L = d.linkage.rocker.length
    dm = straight_beam_dofmap(n_el, L, root=bc[0], tip=bc[1])
    asm = build_assembly(dm, s.element_models, lambda link, th: 0 * th)
    M, K = asm.evaluate(0.0, s.p)
    w = np.sqrt(sl.eigh(K, M, eigvals_only=True)) / (2 * math.pi)
    c = math.sqrt(p.EA / p.mass_per_length)
    axial = [(2 * j - 1) * c / (4 * L) for j in (1, 2, 3)] if bc[1] == "free" else [j * c / (2 * L) for j in (1, 2, 3)]
    bending = [x for x in w if min(abs(x / f - 1) for f in axial) > 1e-3][:3]
    fb = np.array(BLEVINS[bc]) ** 2 / (2 * math.pi * L**2) * math.sqrt(p.EI / p.mass_per_length)
    assert np.all(np.abs(np.array(bending) / fb - 1) < np.array(tol))
    # the reference element itself reproduces Blevins (validates the reference)
    fr = ref.straight_beam_frequencies(L, p.mass_per_length, p.EA, p.EI, n=40, root=bc[0], tip=bc[1], count=3)
    assert np.abs(fr / fb - 1).max() < 1e-5


@pytest.mark.parametrize("variant, limit", [("1-links", 0.01), ("2-links", 0.01)])
def test_motor_element_effect_on_first_three_frequencies(variant, limit):
    """The motor ELEMENT (shaft compliance, ideal drive) changes ω1-3 by < 1 % (the paper
    reports the same ω1-3 with and without the motor); measured ≤ 0.7 % / 0.17 %."""
    d = paper_design(variant)
    with_m = MotorLinkageSystem(d).sweep(ANGLES, 3, drive="ideal").frequencies_hz
    without = MotorLinkageSystem(d, include_motor=False).sweep(ANGLES, 3).frequencies_hz
    rel = np.abs(with_m / without - 1)
    assert rel.max() < limit
    assert np.all(with_m <= without * (1 + 1e-12))  # a compliant shaft can only lower them


def test_crossed_branch_and_spring_root_against_reference_fe():
    """Crossed assembly, no motor, crank root on a 300 N m/rad spring to the ground."""
    d = paper_design("1-links")
    lk = replace(d.linkage, assembly="crossed", crank_root="spring", crank_root_stiffness=300.0)
    s = MotorLinkageSystem(d.with_(linkage=lk), include_motor=False)
    th = ANGLES[::3]
    R = np.array([ref.four_bar_frequencies(a, s.fourbar.lengths, _props(s), n_per_link=40, count=5,
                                           open_branch=False, k_root=300.0) for a in th])
    P = s.sweep(th, 5).frequencies_hz
    err = np.abs(P / R - 1)
    assert err[:, :3].max() < 5e-5 and err[:, 3:].max() < 5e-3, err.max(axis=0)
