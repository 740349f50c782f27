"""The flexible motor shaft (issue 11): Euler–Bernoulli bending elements that tie the rotor to
the crank root, so that the air-gap field reaches the linkage.

The paper's motor element (Appendix) lets the rotor centre move (U1, U2) between rigid
bearings with shape functions that vanish on the overhang, and the crank root has no
translations (Fig. 7), so U1, U2 share no DOF with the links and every magnetic coefficient
is zero on the linkage modes (docs/assumptions.md). ``motor.shaft.model = "flexible"``
replaces the transverse part of that element by a shaft model:

* nodes left bearing B1 – rotor R – right bearing B2 – output O, at 0, l11, l11 + l12, l1;
* per bending plane (the shaft axis is normal to the linkage plane: shaft Y, Z are the global
  X, Y), cubic Hermite elements with consistent mass ρA and stiffness EI (Przemieniecki,
  *Theory of Matrix Structural Analysis*, Ch. 5 and 11), DOFs (w, w') at each node;
* the rotor as a point mass m10 on w_R (U1, U2), its diametral inertia on w_R' (option);
* bearings rigid (w = 0) or springs ``bearing_stiffness`` in each direction;
* the output's translation IS the crank root's (O2 X, Y); the output slopes are out of the
  linkage plane and carry only the shaft's own inertia.

The torsion part (U3, U4, Eq. 2 with the Appendix φ3, φ4) is unchanged, and so are K01 and T_e,
which act on the rotor centre U1, U2. Gyroscopic moments of the spinning rotor are neglected
(Ω1 J0 ≪ k l² here).

Hands :func:`flexible_dofmap` (the DOF map with the shaft DOFs appended) and
:func:`shaft_matrices` (the constant motor block) to :mod:`motorlink.model.system`.
"""
from __future__ import annotations

import math
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from .dofs import DofInfo, DofMap

if TYPE_CHECKING:
    from ..design.specs import ShaftSpec


__all__ = ["hermite_beam", "shaft_plane_matrices", "flexible_dofmap", "shaft_matrices", "SHAFT_NODES"]

SHAFT_NODES = ("B1", "R", "B2", "O")


def hermite_beam(L: float, rhoA: float, EI: float) -> tuple[np.ndarray, np.ndarray]:
    """Consistent mass and stiffness of a cubic Euler–Bernoulli element, DOFs (w1, w1', w2, w2')."""
    k = EI / L**3 * np.array([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L * L, -6 * L, 2 * L * L],
                              [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L * L, -6 * L, 4 * L * L]], float)
    m = rhoA * L / 420 * np.array([[156, 22 * L, 54, -13 * L], [22 * L, 4 * L * L, 13 * L, -3 * L * L],
                                   [54, 13 * L, 156, -22 * L], [-13 * L, -3 * L * L, -22 * L, 4 * L * L]], float)
    return m, k


def shaft_plane_matrices(shaft: ShaftSpec, rotor_mass: float) -> tuple[np.ndarray, np.ndarray]:
    """Mass and stiffness of one bending plane, DOFs (w, w') at B1, R, B2, O (8 × 8), with the
    rotor mass and diametral inertia and the bearing springs (infinite stiffness: not added;
    the caller holds those DOFs)."""
    rhoA = shaft.density * shaft.area
    EI = shaft.youngs_modulus * shaft.second_moment
    M = np.zeros((8, 8))
    K = np.zeros((8, 8))
    for e, L in enumerate((shaft.l11, shaft.l12, shaft.l13)):
        m, k = hermite_beam(L, rhoA, EI)
        ix = np.ix_(range(2 * e, 2 * e + 4), range(2 * e, 2 * e + 4))
        M[ix] += m
        K[ix] += k
    M[2, 2] += rotor_mass
    M[3, 3] += shaft.rotor_diametral_inertia
    if math.isfinite(shaft.bearing_stiffness):
        K[0, 0] += shaft.bearing_stiffness
        K[4, 4] += shaft.bearing_stiffness
    return M, K


def flexible_dofmap(base: DofMap, shaft: ShaftSpec) -> tuple[DofMap, list[int]]:
    """Append the shaft's bending DOFs to ``base`` (a DOF map built with ``free_roots=True``).

    O4's translations are held; O2's become the shaft output's. Returns the new map and the
    index list of the motor block ``[U1, U2, U3, U4, <plane X: 8>, <plane Y: 8>]`` with −1
    where a DOF is held (rigid bearing), in the order of :func:`shaft_matrices`.
    """
    if base.motor is None:
        raise ValueError("the flexible shaft needs the motor element")
    named = dict(base.named)
    dofs = list(base.dofs)
    rigid = not math.isfinite(shaft.bearing_stiffness)
    u1, u2 = base.motor[0], base.motor[1]
    o2 = {"X": named["O2_x"], "Y": named["O2_y"]}
    rotor = {"X": u1, "Y": u2}
    block: list[int] = []
    for plane in ("X", "Y"):
        for node in SHAFT_NODES:
            for what in ("w", "slope"):
                if node == "R" and what == "w":
                    block.append(rotor[plane])
                    continue
                if node == "O" and what == "w":
                    block.append(o2[plane])
                    continue
                if node in ("B1", "B2") and what == "w" and rigid:
                    block.append(-1)
                    continue
                name = f"shaft_{node}_{what}_{plane}"
                named[name] = len(dofs)
                desc = (f"shaft {'translation' if what == 'w' else 'slope'} at {node} "
                        f"({'global X' if plane == 'X' else 'global Y'} plane)")
                dofs.append(DofInfo(f"U{len(dofs) + 1}", "shaft", "motor", 0.0, desc))
                block.append(len(dofs) - 1)
    n0, n = base.n, len(dofs)
    held = {named["O4_x"], named["O4_y"]}
    keep_cols = [c for c, i in enumerate(base.independent) if i not in held]
    T = np.zeros((n, len(keep_cols) + n - n0))
    T[:n0, :len(keep_cols)] = base.T[:, keep_cols]
    T[n0:, len(keep_cols):] = np.eye(n - n0)
    independent = tuple(base.independent[c] for c in keep_cols) + tuple(range(n0, n))
    dm = replace(base, dofs=tuple(dofs), T=T, independent=independent, named=named)
    return dm, list(base.motor[:4]) + block


def shaft_matrices(paper_M: np.ndarray, paper_K: np.ndarray, shaft: ShaftSpec, rotor_mass: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The motor block (20 × 20, in the order of :func:`flexible_dofmap`'s index list): the
    paper element's torsion part on U3, U4 (positions 2, 3) and the two bending planes
    (positions 4-11 and 12-19). Positions 0, 1 (U1, U2) stay empty: the same DOFs are the rotor's
    w in the planes (positions 6 and 14). Rows whose index is −1 (a rigid bearing) are dropped."""
    M = np.zeros((20, 20))
    K = np.zeros((20, 20))
    M[2:4, 2:4] = paper_M[2:4, 2:4]
    K[2:4, 2:4] = paper_K[2:4, 2:4]
    Mp, Kp = shaft_plane_matrices(shaft, rotor_mass)
    for off in (4, 12):
        ix = np.ix_(range(off, off + 8), range(off, off + 8))
        M[ix] += Mp
        K[ix] += Kp
    return M, K
