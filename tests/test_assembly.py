"""DOF map and assembly (motorlink.model.dofs, motorlink.model.assembly).

References: the paper's DOF classification list (Section 2.3), rigid-body physics
(a rigid translation or rotation stores no strain energy: K u = 0; its kinetic energy
is that of the total mass: uᵀMu = Σ ρ A L + pin masses), the Rayleigh–Ritz upper-bound
property of nested conforming meshes (frequencies decrease monotonically under
refinement), and positive definiteness.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from motorlink.design import paper_design
from motorlink.design.specs import Mesh
from motorlink.errors import DesignError
from motorlink.model import MotorLinkageSystem
from motorlink.model.dofs import build_dofmap

ANGLES = np.radians(np.arange(0, 360, 45))


@pytest.fixture(scope="module")
def design():
    return paper_design("1-links")


@pytest.fixture(scope="module")
def system(design):
    return MotorLinkageSystem(design)


def test_paper_dof_classification(system):
    """Section 2.3: U1,2,7,8,11,12,15,16,19,20 displacements; U5,9,10,13,17,18,21,23
    rotation angles; U3,4 torsion; U6,14,22,24 curvatures."""
    kinds = {d.label: d.kind for d in system.dofmap.dofs}
    assert len(kinds) == 24
    disp = {k for k, v in kinds.items() if v in ("x", "y", "rotor")}
    assert disp == {f"U{i}" for i in (1, 2, 7, 8, 11, 12, 15, 16, 19, 20)}
    assert {k for k, v in kinds.items() if v == "slope"} == {f"U{i}" for i in (5, 9, 10, 13, 17, 18, 21, 23)}
    assert {k for k, v in kinds.items() if v == "torsion"} == {"U3", "U4"}
    assert {k for k, v in kinds.items() if v == "curvature"} == {"U6", "U14", "U22", "U24"}
    # clamped crank root: U5 follows U4 -> 23 independent coordinates
    assert system.dofmap.n_independent == 23
    T = system.dofmap.T
    u = T @ np.arange(1.0, 24.0)
    assert u[4] == u[3]


def test_without_motor_labels_and_count(design):
    s = MotorLinkageSystem(design, include_motor=False)
    assert s.dofmap.labels[0] == "U5" and s.dofmap.labels[-1] == "U24"
    assert s.dofmap.n_independent == 19  # U5 = 0 (rigid drive)


def test_spring_root_and_zero_rocker_curvature(design):
    lk = replace(design.linkage, crank_root="spring", crank_root_stiffness=500.0)
    s = MotorLinkageSystem(design.with_(linkage=lk), rocker_root_curvature="zero")
    assert s.dofmap.n == 24 and s.dofmap.n_independent == 23  # U5 free, U24 eliminated
    M, K = s.matrices(0.3)
    i4, i5 = 3, 4
    K0 = MotorLinkageSystem(design.with_(linkage=replace(lk, crank_root_stiffness=1000.0)),
                            rocker_root_curvature="zero").matrices(0.3)[1]
    np.testing.assert_allclose(K0[i5, i5] - K[i5, i5], 500.0, rtol=1e-12)
    np.testing.assert_allclose(K0[i4, i5] - K[i4, i5], -500.0, rtol=1e-12)
    with pytest.raises(DesignError, match="rocker_root_curvature"):
        MotorLinkageSystem(design, rocker_root_curvature="maybe")


@pytest.mark.parametrize("include_motor", [True, False])
def test_mass_spd_stiffness_pd(system, design, include_motor):
    s = system if include_motor else MotorLinkageSystem(design, include_motor=False)
    M, K = s.matrices_over(ANGLES)
    for Mi, Ki in zip(M, K):
        np.testing.assert_allclose(Mi, Mi.T, atol=1e-14 * np.abs(Mi).max())
        np.testing.assert_allclose(Ki, Ki.T, atol=1e-12 * np.abs(Ki).max())
        assert np.linalg.eigvalsh(Mi).min() > 0
        # clamped crank root: K positive definite on the independent DOFs (no spurious zero mode)
        lam = np.linalg.eigvalsh(np.linalg.solve(np.linalg.cholesky(Mi), np.linalg.solve(np.linalg.cholesky(Mi), Ki).T))
        assert lam.min() > (2 * math.pi * 5.0) ** 2  # lowest mode well above 5 Hz


def test_rigid_body_modes_and_total_mass(design):
    """Free roots, no motor: X, Y translations and a rotation about O2 have K u = 0;
    uᵀMu of a unit translation = the links' mass + 2 pin masses."""
    lk = replace(design.linkage, pin_mass=0.05)
    d = design.with_(linkage=lk)
    s = MotorLinkageSystem(d, include_motor=False, free_roots=True)
    total = sum(link.mass for link in d.links.values()) + 2 * 0.05
    for th in ANGLES:
        M, K = s.matrices(th, independent=False)
        P = {}
        for i, dof in enumerate(s.dofmap.dofs):
            if dof.kind in ("x", "y"):
                P[i] = s.fourbar.point_kinematics(np.array([th]), dof.link, dof.s)[0][0]
        ux, uy, urot = (np.zeros(s.n) for _ in range(3))
        for i, dof in enumerate(s.dofmap.dofs):
            if dof.kind == "x":
                ux[i] = 1.0
                urot[i] = -P[i][1]
            elif dof.kind == "y":
                uy[i] = 1.0
                urot[i] = P[i][0]
            elif dof.kind == "slope":
                urot[i] = 1.0
        for u in (ux, uy):
            np.testing.assert_allclose(u @ M @ u, total, rtol=1e-12)
        scale = np.abs(K).max()
        for u in (ux, uy, urot):
            assert np.abs(K @ u).max() < 1e-9 * scale


def test_refined_mesh_converges_monotonically(design):
    """Nested conforming meshes (bisection): Rayleigh–Ritz gives decreasing frequencies
    whose successive differences shrink (quintic elements converge fast)."""
    f = []
    for m in (Mesh(1, 2, 2), Mesh(2, 4, 4), Mesh(4, 8, 8)):
        s = MotorLinkageSystem(design.with_(mesh=m), include_motor=False)
        f.append(s.natural_frequencies(0.7, 5))
    f = np.array(f)
    assert np.all(f[0] >= f[1] * (1 - 1e-12)) and np.all(f[1] >= f[2] * (1 - 1e-12))
    d1, d2 = f[0] - f[1], f[1] - f[2]
    assert np.all(d2 <= 0.2 * d1 + 1e-9 * f[2])


def test_refined_mesh_dof_count(design):
    dm = build_dofmap(Mesh(2, 3, 4), (0.21, 0.585, 0.43))
    # 4 motor + 2 crank root + 4*(1+2+3) interior + 2 pins*(2 + 2 slopes) + 2 rocker root
    assert dm.n == 4 + 2 + 4 * 6 + 2 * 4 + 2
    assert len(dm.elements) == 9


def test_sweep_equals_single_evaluations(system):
    M, K = system.matrices_over(ANGLES)
    for j, th in enumerate(ANGLES):
        Mi, Ki = system.matrices(th)
        np.testing.assert_array_equal(M[j], Mi)
        np.testing.assert_array_equal(K[j], Ki)
