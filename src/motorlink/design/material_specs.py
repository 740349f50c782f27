"""The braided composite of a link (Section 2.2): fibre, matrix, braid angles, yarn fractions."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from .validation import _in_open, _positive

__all__ = ["AXIAL_MODULUS_RULES", "MICROMECHANICS_RULES", "BraidedComposite", "Fibre", "Matrix"]

MICROMECHANICS_RULES = ("rule_of_mixtures", "chamis", "halpin_tsai")
AXIAL_MODULUS_RULES = ("compliance", "stiffness")


@dataclass(frozen=True)
class Fibre:
    """Transversely isotropic fibre (axis 1 along the fibre).

    Parameters
    ----------
    longitudinal_modulus : E_f1 [Pa]
    transverse_modulus : E_f2 [Pa]
    shear_modulus_12 : G_f12 [Pa]
    shear_modulus_23 : G_f23 [Pa]
    poisson_12 : ν_f12 [-]
    density : ρ_f [kg/m³]
    """

    longitudinal_modulus: float = 230e9
    transverse_modulus: float = 15e9
    shear_modulus_12: float = 15e9
    shear_modulus_23: float = 7e9
    poisson_12: float = 0.25
    density: float = 1760.0
    name: str = "T300"

    @property
    def poisson_23(self) -> float:
        """ν_f23 = E_f2 / (2 G_f23) − 1 (transverse isotropy)."""
        return self.transverse_modulus / (2.0 * self.shear_modulus_23) - 1.0

    def problems(self, prefix: str = "fibre") -> list[str]:
        """Problems of the fibre data (field, value, allowed range); empty when valid."""
        p: list[str] = []
        for f in ("longitudinal_modulus", "transverse_modulus", "shear_modulus_12", "shear_modulus_23", "density"):
            _positive(p, f"{prefix}.{f}", getattr(self, f))
        _in_open(p, f"{prefix}.poisson_12", self.poisson_12, -1.0, 0.5, "(-1, 0.5)")
        if not p:
            nu23 = self.poisson_23
            if not (-1.0 < nu23 < 1.0):
                p.append(
                    f"{prefix}.shear_modulus_23 = {self.shear_modulus_23!r} with {prefix}.transverse_modulus = "
                    f"{self.transverse_modulus!r}: gives ν_f23 = E_f2/(2 G_f23) - 1 = "
                    f"{nu23:.3g}, must lie in (-1, 1), i.e. G_f23 in ({self.transverse_modulus / 4:.3g}, inf) Pa"
                )
            else:  # a positive definite transversely isotropic compliance: (1 + ν23)(1 - ν23 - 2 ν12² E2/E1) > 0
                k = 1.0 - nu23 - 2.0 * self.poisson_12**2 * self.transverse_modulus / self.longitudinal_modulus
                if k <= 0:
                    p.append(
                        f"{prefix}.longitudinal_modulus = {self.longitudinal_modulus!r} with transverse_modulus = "
                        f"{self.transverse_modulus!r}, poisson_12 = {self.poisson_12!r}: 1 - ν23 - 2 ν12² E2/E1 = "
                        f"{k:.3g}, must be > 0 (the fibre's elastic constants are not positive definite)")
        return p


@dataclass(frozen=True)
class Matrix:
    """Isotropic matrix, given by its shear modulus and Poisson ratio (Section 4 (3)).

    ``E_m = 2 G_m (1 + ν_m)`` (NOTES.md item 8).
    """

    shear_modulus: float = 1.26e9
    poisson: float = 0.35
    density: float = 1360.0
    name: str = "epoxy"

    @property
    def youngs_modulus(self) -> float:
        """E_m = 2 G_m (1 + ν_m) [Pa]."""
        return 2.0 * self.shear_modulus * (1.0 + self.poisson)

    def problems(self, prefix: str = "matrix") -> list[str]:
        """Problems of the matrix data (field, value, allowed range); empty when valid."""
        p: list[str] = []
        _positive(p, f"{prefix}.shear_modulus", self.shear_modulus)
        _positive(p, f"{prefix}.density", self.density)
        _in_open(p, f"{prefix}.poisson", self.poisson, -1.0, 0.5, "(-1, 0.5)")
        return p


@dataclass(frozen=True)
class BraidedComposite:
    """3D four-directional braided composite (Section 2.2, Fig. 4-5).

    Parameters
    ----------
    fibre, matrix : the constituents.
    fibre_volume_fraction : V_f in each yarn, in (0, 1).
    braid_angle : α, angle of each yarn with the beam axis x [rad], in (0, π/2).
    braid_angle_beta : β, angle of the yarn's projection on the y-z plane with y [rad],
        in (0, π/2).
    micromechanics : ``"rule_of_mixtures"``, ``"chamis"`` (default) or ``"halpin_tsai"``.
    axial_modulus_rule : ``"compliance"`` (E_x = 1/S̄11, default) or ``"stiffness"`` (C̄11).
    yarn_fractions : volume fraction of each of the four yarn directions (sum 1).
    """

    fibre: Fibre = field(default_factory=Fibre)
    matrix: Matrix = field(default_factory=Matrix)
    fibre_volume_fraction: float = 0.6
    braid_angle: float = math.radians(30.0)
    braid_angle_beta: float = math.radians(30.0)
    micromechanics: str = "chamis"
    axial_modulus_rule: str = "compliance"
    yarn_fractions: tuple[float, float, float, float] = (0.25, 0.25, 0.25, 0.25)

    @property
    def density(self) -> float:
        """ρ = ρ_f V_f + ρ_m (1 − V_f) [kg/m³] (Eq. 8, NOTES.md item 8)."""
        vf = self.fibre_volume_fraction
        return self.fibre.density * vf + self.matrix.density * (1.0 - vf)

    def problems(self, prefix: str = "material") -> list[str]:
        """Problems of the composite (its fibre, matrix, volume fraction and braid angles); empty when valid."""
        p = self.fibre.problems(f"{prefix}.fibre") + self.matrix.problems(f"{prefix}.matrix")
        _in_open(p, f"{prefix}.fibre_volume_fraction", self.fibre_volume_fraction, 0.0, 1.0, "(0, 1)")
        for name in ("braid_angle", "braid_angle_beta"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0.0 < v < math.pi / 2):
                shown = f"{math.degrees(v):.6g} deg" if isinstance(v, (int, float)) and math.isfinite(v) else repr(v)
                p.append(f"{prefix}.{name} = {shown}: must lie in (0 deg, 90 deg)")
        if self.micromechanics not in MICROMECHANICS_RULES:
            p.append(f"{prefix}.micromechanics = {self.micromechanics!r}: must be one of {MICROMECHANICS_RULES}")
        if self.axial_modulus_rule not in AXIAL_MODULUS_RULES:
            p.append(f"{prefix}.axial_modulus_rule = {self.axial_modulus_rule!r}: must be one of {AXIAL_MODULUS_RULES}")
        yf = tuple(self.yarn_fractions)
        if len(yf) != 4 or any((not isinstance(x, (int, float))) or x < 0 for x in yf) or abs(sum(yf) - 1.0) > 1e-9:
            p.append(f"{prefix}.yarn_fractions = {yf!r}: must be four numbers >= 0 that sum to 1")
        return p
