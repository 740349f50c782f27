"""Stiffness and compliance of one transversely isotropic yarn (Eq. 10).

Paper: Section 2.2, Eq. (10), C_2j of the j-th part in its own axes x'y'z' (x' along the
yarn).  The printed closed form has typos (NOTES.md item 1): the printed "C23" is
C12 = C13, the true C23 is missing and "C61" is C66.  Here C is built as the inverse of
the compliance S, and the corrected closed form is offered for checking:

    C11 = (1 − ν23²) E11 / K,          C22 = C33 = (1 − ν12 ν21) E22 / K,
    C12 = C13 = ν21 (1 + ν23) E11 / K, C23 = (ν23 + ν12 ν21) E22 / K,
    C44 = G23,  C55 = C66 = G12,       K = 1 − 2 ν12 ν21 (1 + ν23) − ν23².

Voigt order (used throughout motorlink.materials): 11, 22, 33, 23, 13, 12, with
*engineering* shear strains γ_23 = 2ε_23, γ_13 = 2ε_13, γ_12 = 2ε_12, so that
σ = C ε with ε = (ε11, ε22, ε33, γ23, γ13, γ12).

Hands the 6×6 yarn stiffness C' to :mod:`motorlink.materials.braided`, which rotates it
to the beam axes with the Bond matrices of :mod:`motorlink.materials.rotation`.
"""
from __future__ import annotations

import numpy as np

from .micromechanics import LaminaProperties

__all__ = [
    "VOIGT_ORDER",
    "compliance_matrix",
    "stiffness_matrix",
    "stiffness_closed_form",
    "isotropic_stiffness",
]

#: Voigt order of the 6-vectors (engineering shear strains).
VOIGT_ORDER: tuple[str, ...] = ("11", "22", "33", "23", "13", "12")


def compliance_matrix(lamina: LaminaProperties) -> np.ndarray:
    """Compliance S [1/Pa] of a transversely isotropic lamina, ε = S σ.

    Voigt order 11, 22, 33, 23, 13, 12, engineering shear strains (Jones Eq. 2.17 with
    E33 = E22, ν13 = ν12, G13 = G12).
    """
    e1, e2 = lamina.E11, lamina.E22
    s = np.zeros((6, 6))
    s[0, 0] = 1.0 / e1
    s[1, 1] = s[2, 2] = 1.0 / e2
    s[0, 1] = s[1, 0] = s[0, 2] = s[2, 0] = -lamina.nu12 / e1
    s[1, 2] = s[2, 1] = -lamina.nu23 / e2
    s[3, 3] = 1.0 / lamina.G23
    s[4, 4] = s[5, 5] = 1.0 / lamina.G12
    return s


def stiffness_matrix(lamina: LaminaProperties) -> np.ndarray:
    """Stiffness C = S⁻¹ [Pa] of the lamina (Eq. 10), Voigt order 11, 22, 33, 23, 13, 12."""
    c = np.linalg.inv(compliance_matrix(lamina))
    return 0.5 * (c + c.T)


def stiffness_closed_form(lamina: LaminaProperties) -> np.ndarray:
    """The corrected closed form of Eq. (10) (NOTES.md item 1) [Pa].

    Same order as :func:`stiffness_matrix`; equal to it to rounding.
    """
    e1, e2 = lamina.E11, lamina.E22
    n12, n21, n23 = lamina.nu12, lamina.nu21, lamina.nu23
    k = lamina.stiffness_denominator
    c = np.zeros((6, 6))
    c[0, 0] = (1.0 - n23 * n23) * e1 / k
    c[1, 1] = c[2, 2] = (1.0 - n12 * n21) * e2 / k
    c[0, 1] = c[1, 0] = c[0, 2] = c[2, 0] = n21 * (1.0 + n23) * e1 / k
    c[1, 2] = c[2, 1] = (n23 + n12 * n21) * e2 / k
    c[3, 3] = lamina.G23
    c[4, 4] = c[5, 5] = lamina.G12
    return c


def isotropic_stiffness(youngs_modulus: float, poisson: float) -> np.ndarray:
    """Stiffness of an isotropic solid in Lamé form: C_ij = λ + 2μ δ_ij (normal block), C44..66 = μ."""
    lam = youngs_modulus * poisson / ((1.0 + poisson) * (1.0 - 2.0 * poisson))
    mu = youngs_modulus / (2.0 * (1.0 + poisson))
    c = np.zeros((6, 6))
    c[:3, :3] = lam
    c[[0, 1, 2], [0, 1, 2]] = lam + 2.0 * mu
    c[[3, 4, 5], [3, 4, 5]] = mu
    return c
