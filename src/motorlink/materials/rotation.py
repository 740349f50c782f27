"""Yarn directions of the 3D four-directional unit cell and Bond transformations (Eq. 11).

Paper: Section 2.2, Fig. 4-5: four yarns along the diagonals of the unit cell; each
makes the braid angle α with the beam axis x, and its projection on the y-z plane makes
β with y.  The four directions are

    d_j = (cos α, s_y sin α cos β, s_z sin α sin β),  (s_y, s_z) = (+,+), (−,+), (−,−), (+,−).

Eq. (11), ε_2j = L_2j ε_2, transforms the engineering strain 6-vector (Voigt order
11, 22, 33, 23, 13, 12, see :mod:`motorlink.materials.lamina`) from the beam axes xyz to
the yarn axes x'y'z'; L_2j is the strain Bond matrix of the direction cosines
a_ik = e'_i · e_k, and the yarn's stiffness in beam axes is L_2jᵀ C' L_2j (Eq. 13-14).

Hands the four L_2j to :mod:`motorlink.materials.braided`.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import DesignError

__all__ = [
    "YARN_SIGNS",
    "yarn_directions",
    "yarn_frame",
    "strain_bond_matrix",
    "stress_bond_matrix",
    "rotate_stiffness",
]

#: Signs (s_y, s_z) of the y and z components of the four yarn directions.
YARN_SIGNS: tuple[tuple[int, int], ...] = ((1, 1), (-1, 1), (-1, -1), (1, -1))

_VOIGT_PAIRS = ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))


def _check_angle(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and 0.0 <= value <= math.pi / 2):
        shown = f"{math.degrees(value):.6g} deg" if isinstance(value, (int, float)) and math.isfinite(value) else repr(value)
        raise DesignError(f"{name} = {shown}: must lie in [0 deg, 90 deg]")


def _azimuths(beta: float) -> list[float]:
    """Azimuth φ_j of each yarn's projection on the y-z plane (cos φ, sin φ) = (s_y cos β, s_z sin β)."""
    return [math.atan2(sz * math.sin(beta), sy * math.cos(beta)) for sy, sz in YARN_SIGNS]


def yarn_directions(alpha: float, beta: float) -> np.ndarray:
    """Unit vectors d_j (rows, beam axes) of the four yarns (Section 2.2, Fig. 4-5).

    Parameters
    ----------
    alpha : braid angle α with the beam axis x [rad], in [0, π/2].
    beta : angle β of the projection on the y-z plane with y [rad], in [0, π/2].
    """
    _check_angle("braid_angle", alpha)
    _check_angle("braid_angle_beta", beta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array([[ca, sy * sa * math.cos(beta), sz * sa * math.sin(beta)] for sy, sz in YARN_SIGNS])


def yarn_frame(alpha: float, beta: float, yarn: int, transverse_angle: float = 0.0) -> np.ndarray:
    """Direction cosines a (3×3, rows e'_1, e'_2, e'_3 in beam axes) of yarn ``yarn`` (0..3).

    e'_1 = d_j; e'_2 = (−sin α, cos α cos φ, cos α sin φ) turned by ``transverse_angle``
    about d_j, e'_3 = e'_1 × e'_2 (right-handed). Any ``transverse_angle`` gives the same
    rotated stiffness for a transversely isotropic yarn.
    """
    if not (isinstance(yarn, int) and 0 <= yarn < 4):
        raise DesignError(f"yarn = {yarn!r}: must be an integer in [0, 3]")
    d = yarn_directions(alpha, beta)[yarn]
    phi = _azimuths(beta)[yarn]
    ca, sa = math.cos(alpha), math.sin(alpha)
    t2 = np.array([-sa, ca * math.cos(phi), ca * math.sin(phi)])
    t3 = np.cross(d, t2)
    c, s = math.cos(transverse_angle), math.sin(transverse_angle)
    e2 = c * t2 + s * t3
    e3 = np.cross(d, e2)
    return np.vstack([d, e2, e3])


def strain_bond_matrix(a: np.ndarray) -> np.ndarray:
    """Strain Bond matrix L (6×6): ε' = L ε for engineering strains, ε'_kl = a_ki a_lj ε_ij.

    ``a[i, k] = e'_i · e_k``.  Voigt order 11, 22, 33, 23, 13, 12 (L_2j of Eq. 11).
    """
    a = np.asarray(a, dtype=float)
    out = np.empty((6, 6))
    for row, (k, l) in enumerate(_VOIGT_PAIRS):
        for col, (i, j) in enumerate(_VOIGT_PAIRS):
            if i == j:
                term = a[k, i] * a[l, i]
            else:
                term = a[k, i] * a[l, j] + a[k, j] * a[l, i]  # γ_ij = 2 ε_ij carries the ½
                term *= 0.5
            out[row, col] = term * (2.0 if k != l else 1.0)
    return out


def stress_bond_matrix(a: np.ndarray) -> np.ndarray:
    """Stress Bond matrix M (6×6): σ' = M σ; M = L⁻ᵀ (Auld's Bond matrix)."""
    a = np.asarray(a, dtype=float)
    out = np.empty((6, 6))
    for row, (k, l) in enumerate(_VOIGT_PAIRS):
        for col, (i, j) in enumerate(_VOIGT_PAIRS):
            term = a[k, i] * a[l, j] + (a[k, j] * a[l, i] if i != j else 0.0)
            out[row, col] = term
    return out


def rotate_stiffness(c_local: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Stiffness in beam axes Lᵀ C' L from the yarn-axes stiffness C' (Eq. 13-14)."""
    L = strain_bond_matrix(a)
    c = L.T @ np.asarray(c_local, dtype=float) @ L
    return 0.5 * (c + c.T)
