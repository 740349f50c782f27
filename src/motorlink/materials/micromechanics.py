"""Micromechanics: unidirectional (UD) lamina constants from fibre and matrix.

Paper: Section 2.2, the sentence after Eq. (10) ("the elastic constants E_ij, G_ij and
μ_ij can be calculated from elastic constants of fiber and matrix, volume ratio of fiber
and the microstructure parameters"), and Section 4 (3)-(4) for the T300/epoxy data
(NOTES.md items 8 and 9: v2f = 0.25, v2m = 0.35 are Poisson ratios; the fibre
constants are standard T300 values).  The paper does not say which rule it uses; three
are offered, by name, through :data:`MICROMECHANICS`:

``"rule_of_mixtures"``
    Voigt (iso-strain) for E11 and ν12, Reuss (iso-stress) for E22, G12 and G23
    (Jones, *Mechanics of Composite Materials*, 2nd ed., Sec. 3.2, Eq. 3.5, 3.9, 3.13,
    3.27).
``"chamis"``
    Chamis' simplified micromechanics (Chamis, NASA TM-83320, 1983; Barbero,
    *Introduction to Composite Materials Design*, Sec. 4.2):
    E22 = E_m / (1 − √V_f (1 − E_m/E_f2)), and the same form for G12 (with G_f12) and
    G23 (with G_f23); E11, ν12 by mixtures.
``"halpin_tsai"``
    Halpin–Tsai (Jones Sec. 3.5, Eq. 3.63-3.64; Barbero Sec. 4.2):
    M/M_m = (1 + ξ η V_f)/(1 − η V_f), η = (M_f/M_m − 1)/(M_f/M_m + ξ), with
    ξ = 2 for E22 (circular fibres in a square array, Jones) and ξ = 1 for G12 and G23;
    E11, ν12 by mixtures.

For every rule ν23 = E22/(2 G23) − 1 (transverse isotropy in the 2-3 plane).

Hands a :class:`LaminaProperties` to :mod:`motorlink.materials.lamina` (stiffness of one
yarn, Eq. 10).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from ..design.specs import Fibre, Matrix
from ..errors import DesignError

__all__ = [
    "LaminaProperties",
    "MICROMECHANICS",
    "lamina_properties",
    "rule_of_mixtures",
    "chamis",
    "halpin_tsai",
    "voigt_mean",
    "reuss_mean",
    "chamis_modulus",
    "halpin_tsai_modulus",
]


@dataclass(frozen=True)
class LaminaProperties:
    """Engineering constants of a transversely isotropic UD lamina (axis 1 = fibre).

    Parameters
    ----------
    E11, E22 : longitudinal and transverse Young's moduli [Pa] (E33 = E22).
    G12, G23 : longitudinal and transverse shear moduli [Pa] (G13 = G12).
    nu12, nu23 : Poisson ratios [-] (ν13 = ν12; ν23 = E22/(2 G23) − 1).
    density : ρ [kg/m³].
    rule : name of the micromechanics rule that produced them (or ``"given"``).

    Raises
    ------
    DesignError
        If a modulus is not positive and finite, or the constants do not give a
        positive-definite compliance (|ν23| < 1, 1 − ν12 ν21 > 0, K > 0 of Eq. 10).
    """

    E11: float
    E22: float
    G12: float
    G23: float
    nu12: float
    nu23: float
    density: float
    rule: str = "given"

    def __post_init__(self) -> None:
        problems: list[str] = []
        for name in ("E11", "E22", "G12", "G23", "density"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                problems.append(f"lamina.{name} = {v!r} (rule {self.rule!r}): must be a finite number > 0")
        for name in ("nu12", "nu23"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                problems.append(f"lamina.{name} = {v!r} (rule {self.rule!r}): must be a finite number")
        if not problems:
            if not (-1.0 < self.nu23 < 1.0):
                problems.append(f"lamina.nu23 = {self.nu23!r} (rule {self.rule!r}): must lie in (-1, 1)")
            if not (1.0 - self.nu12 * self.nu21 > 0.0):
                problems.append(
                    f"lamina.nu12 = {self.nu12!r} (rule {self.rule!r}): needs nu12² < E11/E22 = "
                    f"{self.E11 / self.E22:.6g} for a positive-definite compliance"
                )
            elif not (self.stiffness_denominator > 0.0):
                problems.append(
                    f"lamina: K = 1 - 2 nu12 nu21 (1 + nu23) - nu23² = {self.stiffness_denominator!r} "
                    f"(rule {self.rule!r}): must be > 0 (Eq. 10)"
                )
        if problems:
            raise DesignError(problems, hint="check the fibre and matrix constants and the fibre volume fraction")

    @property
    def nu21(self) -> float:
        """ν21 = ν12 E22 / E11 (reciprocity of the compliance)."""
        return self.nu12 * self.E22 / self.E11

    @property
    def stiffness_denominator(self) -> float:
        """K = 1 − 2 ν12 ν21 (1 + ν23) − ν23² of Eq. (10)."""
        return 1.0 - 2.0 * self.nu12 * self.nu21 * (1.0 + self.nu23) - self.nu23**2

    def to_dict(self) -> dict[str, float | str]:
        """JSON-ready constants (SI)."""
        return {
            "E11_pa": float(self.E11),
            "E22_pa": float(self.E22),
            "G12_pa": float(self.G12),
            "G23_pa": float(self.G23),
            "nu12": float(self.nu12),
            "nu21": float(self.nu21),
            "nu23": float(self.nu23),
            "density_kg_m3": float(self.density),
            "rule": self.rule,
        }

    def summary(self) -> str:
        """A readable one-block description."""
        return (
            f"UD lamina ({self.rule}): E11 = {self.E11 / 1e9:.4g} GPa, E22 = {self.E22 / 1e9:.4g} GPa, "
            f"G12 = {self.G12 / 1e9:.4g} GPa, G23 = {self.G23 / 1e9:.4g} GPa, "
            f"nu12 = {self.nu12:.4g}, nu23 = {self.nu23:.4g}, rho = {self.density:.5g} kg/m3"
        )

    def __str__(self) -> str:
        return self.summary()


# --- one-constant rules -------------------------------------------------------------------


def voigt_mean(m_f: float, m_m: float, vf: float) -> float:
    """Iso-strain (Voigt) mixture M = M_f V_f + M_m (1 − V_f) (Jones Eq. 3.5)."""
    return m_f * vf + m_m * (1.0 - vf)


def reuss_mean(m_f: float, m_m: float, vf: float) -> float:
    """Iso-stress (Reuss) mixture 1/M = V_f/M_f + (1 − V_f)/M_m (Jones Eq. 3.13)."""
    return 1.0 / (vf / m_f + (1.0 - vf) / m_m)


def chamis_modulus(m_f: float, m_m: float, vf: float) -> float:
    """Chamis' transverse rule M = M_m / (1 − √V_f (1 − M_m/M_f)) (Chamis 1983)."""
    return m_m / (1.0 - math.sqrt(vf) * (1.0 - m_m / m_f))


def halpin_tsai_modulus(m_f: float, m_m: float, vf: float, xi: float) -> float:
    """Halpin–Tsai M = M_m (1 + ξ η V_f)/(1 − η V_f), η = (M_f/M_m − 1)/(M_f/M_m + ξ).

    Jones Eq. (3.63)-(3.64); ξ = 0 gives the Reuss mean, ξ → ∞ the Voigt mean.
    """
    r = m_f / m_m
    eta = (r - 1.0) / (r + xi)
    return m_m * (1.0 + xi * eta * vf) / (1.0 - eta * vf)


# --- lamina rules ---------------------------------------------------------------------------


def _check_vf(vf: float) -> None:
    if not (isinstance(vf, (int, float)) and not isinstance(vf, bool) and math.isfinite(vf) and 0.0 <= vf <= 1.0):
        raise DesignError(f"fibre_volume_fraction = {vf!r}: must lie in [0, 1]")


def _lamina(fibre: Fibre, matrix: Matrix, vf: float, rule: str, e22: float, g12: float, g23: float) -> LaminaProperties:
    return LaminaProperties(
        E11=voigt_mean(fibre.longitudinal_modulus, matrix.youngs_modulus, vf),
        E22=e22,
        G12=g12,
        G23=g23,
        nu12=voigt_mean(fibre.poisson_12, matrix.poisson, vf),
        nu23=e22 / (2.0 * g23) - 1.0,
        density=voigt_mean(fibre.density, matrix.density, vf),
        rule=rule,
    )


def rule_of_mixtures(fibre: Fibre, matrix: Matrix, vf: float) -> LaminaProperties:
    """Voigt E11, ν12; Reuss E22, G12, G23 (Jones Sec. 3.2)."""
    _check_vf(vf)
    em, gm = matrix.youngs_modulus, matrix.shear_modulus
    return _lamina(
        fibre,
        matrix,
        vf,
        "rule_of_mixtures",
        reuss_mean(fibre.transverse_modulus, em, vf),
        reuss_mean(fibre.shear_modulus_12, gm, vf),
        reuss_mean(fibre.shear_modulus_23, gm, vf),
    )


def chamis(fibre: Fibre, matrix: Matrix, vf: float) -> LaminaProperties:
    """Chamis' rules for E22, G12, G23; mixtures for E11, ν12 (Chamis 1983; Barbero Sec. 4.2)."""
    _check_vf(vf)
    em, gm = matrix.youngs_modulus, matrix.shear_modulus
    return _lamina(
        fibre,
        matrix,
        vf,
        "chamis",
        chamis_modulus(fibre.transverse_modulus, em, vf),
        chamis_modulus(fibre.shear_modulus_12, gm, vf),
        chamis_modulus(fibre.shear_modulus_23, gm, vf),
    )


def halpin_tsai(fibre: Fibre, matrix: Matrix, vf: float) -> LaminaProperties:
    """Halpin–Tsai with ξ = 2 (E22) and ξ = 1 (G12, G23); mixtures for E11, ν12 (Jones Sec. 3.5)."""
    _check_vf(vf)
    em, gm = matrix.youngs_modulus, matrix.shear_modulus
    return _lamina(
        fibre,
        matrix,
        vf,
        "halpin_tsai",
        halpin_tsai_modulus(fibre.transverse_modulus, em, vf, 2.0),
        halpin_tsai_modulus(fibre.shear_modulus_12, gm, vf, 1.0),
        halpin_tsai_modulus(fibre.shear_modulus_23, gm, vf, 1.0),
    )


#: Micromechanics rules by name (the CLI lists these keys).
MICROMECHANICS: dict[str, Callable[[Fibre, Matrix, float], LaminaProperties]] = {
    "rule_of_mixtures": rule_of_mixtures,
    "chamis": chamis,
    "halpin_tsai": halpin_tsai,
}


def lamina_properties(fibre: Fibre, matrix: Matrix, fibre_volume_fraction: float, rule: str = "chamis") -> LaminaProperties:
    """UD lamina constants of ``fibre`` in ``matrix`` at V_f by the named rule.

    Parameters
    ----------
    fibre, matrix : constituents (:class:`~motorlink.design.specs.Fibre`, ``Matrix``).
    fibre_volume_fraction : V_f in [0, 1] (0 gives the matrix, 1 the fibre).
    rule : a key of :data:`MICROMECHANICS`.

    Raises
    ------
    DesignError
        Unknown rule, V_f outside [0, 1], or constants without a positive-definite compliance.
    """
    try:
        fn = MICROMECHANICS[rule]
    except (KeyError, TypeError):
        raise DesignError(
            f"micromechanics = {rule!r}: unknown rule, must be one of {tuple(MICROMECHANICS)}"
        ) from None
    return fn(fibre, matrix, fibre_volume_fraction)
