"""Effective stiffness of the 3D four-directional braided composite (Section 2.2, Eq. 9-14).

Paper: Section 2.2: "the materials can be regarded as the superposition of four
unidirectional fiber composite materials, and the stiffness of the materials is the
superposition of stiffness of the four parts according to their volume fractions";
Eq. (13)-(14) sum ∫ Lᵀ_2j C_2j L_2j over the four parts.  With the four parts filling the
element in the volume fractions v_j (yarn_fractions), that is

    C̄ = Σ_j v_j L_2jᵀ C_2j L_2j,      S̄ = C̄⁻¹.

The axial modulus of the beam is E_x = 1/S̄11 (uniaxial stress, rule ``"compliance"``,
default) or C̄11 (uniaxial strain, rule ``"stiffness"``); the transverse shear modulus is
G_xz = 1/S̄55.  Section 4 (3)-(4) gives the T300/epoxy data and α = β = 30° (1-links),
α = 53°, β = 47° (2-links).

Hands :class:`EffectiveMaterial` (E_x, G_xz, ρ and the full C̄) to the beam elements of
``symbolic``/``model`` and, through :func:`material_report`, to the CLI command
``motorlink material DESIGN --json``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np

from ..design.specs import AXIAL_MODULUS_RULES, BraidedComposite
from ..errors import DesignError
from .lamina import stiffness_matrix
from .micromechanics import MICROMECHANICS, LaminaProperties, lamina_properties
from .rotation import rotate_stiffness, yarn_frame

if TYPE_CHECKING:  # pragma: no cover
    from pathlib import Path

    from ..design.specs import Design

__all__ = ["EffectiveMaterial", "effective_material", "average_stiffness", "DesignMaterials", "design_materials",
           "material_report"]


@dataclass(frozen=True, eq=False)
class EffectiveMaterial:
    """Homogenised constants of a braided composite in the beam axes (x along the beam).

    Attributes
    ----------
    composite : the input :class:`~motorlink.design.specs.BraidedComposite`.
    lamina : UD constants of one yarn (:class:`LaminaProperties`).
    stiffness : C̄ [Pa], 6×6, Voigt order 11, 22, 33, 23, 13, 12 (read-only).
    compliance : S̄ = C̄⁻¹ [1/Pa] (read-only).
    axial_modulus : E_x [Pa], 1/S̄11 (``"compliance"``) or C̄11 (``"stiffness"``).
    shear_modulus : G_xz = 1/S̄55 [Pa].
    density : ρ [kg/m³] (Eq. 8, = composite.density).
    """

    composite: BraidedComposite
    lamina: LaminaProperties
    stiffness: np.ndarray
    compliance: np.ndarray
    axial_modulus: float
    shear_modulus: float
    density: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (floats and lists, SI units)."""
        c = self.composite
        return {
            "stiffness_pa": self.stiffness.tolist(),
            "compliance_per_pa": self.compliance.tolist(),
            "axial_modulus_pa": float(self.axial_modulus),
            "shear_modulus_pa": float(self.shear_modulus),
            "density_kg_m3": float(self.density),
            "lamina": self.lamina.to_dict(),
            "micromechanics": c.micromechanics,
            "axial_modulus_rule": c.axial_modulus_rule,
            "fibre_volume_fraction": float(c.fibre_volume_fraction),
            "braid_angle_deg": math.degrees(c.braid_angle),
            "braid_angle_beta_deg": math.degrees(c.braid_angle_beta),
            "yarn_fractions": [float(v) for v in c.yarn_fractions],
        }

    def to_frame(self):
        """The scalar constants as a pandas DataFrame (quantity, value, unit)."""
        import pandas as pd

        lam = self.lamina
        rows = [
            ("E_x", self.axial_modulus, "Pa"),
            ("G_xz", self.shear_modulus, "Pa"),
            ("density", self.density, "kg/m3"),
            ("E11", lam.E11, "Pa"),
            ("E22", lam.E22, "Pa"),
            ("G12", lam.G12, "Pa"),
            ("G23", lam.G23, "Pa"),
            ("nu12", lam.nu12, "-"),
            ("nu23", lam.nu23, "-"),
        ]
        return pd.DataFrame(rows, columns=["quantity", "value", "unit"]).set_index("quantity")

    def summary(self) -> str:
        """A readable description."""
        c = self.composite
        return "\n".join(
            [
                f"Braided {c.fibre.name}/{c.matrix.name}: V_f = {c.fibre_volume_fraction:.3g}, "
                f"alpha = {math.degrees(c.braid_angle):.4g} deg, beta = {math.degrees(c.braid_angle_beta):.4g} deg, "
                f"yarn fractions {tuple(round(v, 4) for v in c.yarn_fractions)}",
                f"  {self.lamina.summary()}",
                f"  E_x = {self.axial_modulus / 1e9:.4g} GPa ({c.axial_modulus_rule} rule), "
                f"G_xz = {self.shear_modulus / 1e9:.4g} GPa, rho = {self.density:.5g} kg/m3",
            ]
        )

    def __str__(self) -> str:
        return self.summary()

    def plot(self, path: str | Path | None = None, *, ax: Any = None, n: int = 91) -> tuple[Any, Any]:
        """E_x and G_xz against the braid angle α (β, V_f, rule fixed), this α marked.

        Drawn by :func:`motorlink.reports.plotting.materials.plot_braid_angle_sweep`; with
        ``path``: saved. Returns ``(fig, ax)``.
        """
        from ..reports.plotting.materials import plot_braid_angle_sweep

        return plot_braid_angle_sweep(self, path, ax=ax, n=n)


def _composite_problems(c: BraidedComposite) -> list[str]:
    """Like ``BraidedComposite.problems`` but admitting the limits α, β ∈ [0, π/2]."""
    p = c.fibre.problems("material.fibre") + c.matrix.problems("material.matrix")
    vf = c.fibre_volume_fraction
    if not (isinstance(vf, (int, float)) and math.isfinite(vf) and 0.0 < vf < 1.0):
        p.append(f"material.fibre_volume_fraction = {vf!r}: must lie in (0, 1)")
    for name in ("braid_angle", "braid_angle_beta"):
        v = getattr(c, name)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and 0.0 <= v <= math.pi / 2):
            shown = f"{math.degrees(v):.6g} deg" if isinstance(v, (int, float)) and math.isfinite(v) else repr(v)
            p.append(f"material.{name} = {shown}: must lie in [0 deg, 90 deg]")
    if c.micromechanics not in MICROMECHANICS:
        p.append(f"material.micromechanics = {c.micromechanics!r}: unknown rule, must be one of {tuple(MICROMECHANICS)}")
    if c.axial_modulus_rule not in AXIAL_MODULUS_RULES:
        p.append(f"material.axial_modulus_rule = {c.axial_modulus_rule!r}: must be one of {AXIAL_MODULUS_RULES}")
    try:
        yf = tuple(c.yarn_fractions)
    except TypeError:
        yf = (c.yarn_fractions,)
    if (
        len(yf) != 4
        or any(isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) or x < 0 for x in yf)
        or abs(sum(yf) - 1.0) > 1e-9
    ):
        p.append(f"material.yarn_fractions = {yf!r}: must be four finite numbers >= 0 that sum to 1")
    return p


def average_stiffness(c_yarn: np.ndarray, alpha: float, beta: float, yarn_fractions: tuple[float, ...]) -> np.ndarray:
    """C̄ = Σ_j v_j L_jᵀ C' L_j over the four yarn directions (Section 2.2, Eq. 14) [Pa]."""
    c = np.zeros((6, 6))
    for j, v in enumerate(yarn_fractions):
        if v:
            c += v * rotate_stiffness(c_yarn, yarn_frame(alpha, beta, j))
    return 0.5 * (c + c.T)


@lru_cache(maxsize=256)
def _effective_cached(composite: BraidedComposite) -> EffectiveMaterial:
    lam = lamina_properties(composite.fibre, composite.matrix, composite.fibre_volume_fraction, composite.micromechanics)
    c_bar = average_stiffness(
        stiffness_matrix(lam), composite.braid_angle, composite.braid_angle_beta, tuple(composite.yarn_fractions)
    )
    s_bar = np.linalg.inv(c_bar)
    s_bar = 0.5 * (s_bar + s_bar.T)
    ex = 1.0 / s_bar[0, 0] if composite.axial_modulus_rule == "compliance" else c_bar[0, 0]
    gxz = 1.0 / s_bar[4, 4]
    if not (np.all(np.isfinite(c_bar)) and np.all(np.isfinite(s_bar)) and ex > 0 and gxz > 0):
        raise DesignError(
            f"material: the averaged stiffness is singular or not finite (E_x = {ex!r}, G_xz = {gxz!r})",
            hint="check the constituents and the braid angles",
        )
    c_bar.setflags(write=False)
    s_bar.setflags(write=False)
    return EffectiveMaterial(
        composite=composite,
        lamina=lam,
        stiffness=c_bar,
        compliance=s_bar,
        axial_modulus=float(ex),
        shear_modulus=float(gxz),
        density=float(composite.density),
    )


def effective_material(composite: BraidedComposite) -> EffectiveMaterial:
    """Effective constants of a 3D four-directional braided composite (Section 2.2).

    Parameters
    ----------
    composite : :class:`~motorlink.design.specs.BraidedComposite`; α = 0 and β = 0 are
        accepted (all yarns along x, or in the x-y plane), as is α = 90°.

    Returns
    -------
    EffectiveMaterial
        Cached per (hashable, frozen) composite; its arrays are read-only.

    Raises
    ------
    DesignError
        Listing every invalid field (value and allowed range), e.g. an unknown
        micromechanics rule or yarn fractions that do not sum to 1.

    Examples
    --------
    >>> from motorlink.design.specs import BraidedComposite
    >>> em = effective_material(BraidedComposite())
    >>> round(em.density, 3)
    1600.0
    """
    if not isinstance(composite, BraidedComposite):
        raise DesignError(f"composite = {composite!r}: must be a BraidedComposite")
    problems = _composite_problems(composite)
    if problems:
        raise DesignError(problems, hint="fix the material fields named above")
    if not isinstance(composite.yarn_fractions, tuple):
        composite = replace(composite, yarn_fractions=tuple(composite.yarn_fractions))
    return _effective_cached(composite)


@dataclass(frozen=True)
class DesignMaterials:
    """The effective material of every link of a design (``motorlink material DESIGN``).

    Attributes
    ----------
    design_name : the design's name.
    links : ``(link name, EffectiveMaterial)`` in the design's order.
    """

    design_name: str
    links: tuple[tuple[str, EffectiveMaterial], ...]

    def to_dict(self) -> dict[str, Any]:
        """``{"design": name, "links": {"crank": {...}, ...}}``, each entry :meth:`EffectiveMaterial.to_dict`."""
        return {"design": self.design_name, "links": {name: eff.to_dict() for name, eff in self.links}}

    def summary(self) -> str:
        """One line per link: E_x, G_xz [GPa], density and the rules used."""
        lines = [f"Effective braided-composite properties of design {self.design_name!r}"]
        for name, eff in self.links:
            c = eff.composite
            lines.append(
                f"  {name:<8} E_x = {float(eff.axial_modulus) / 1e9:8.3f} GPa   "
                f"G_xz = {float(eff.shear_modulus) / 1e9:7.3f} GPa   rho = {float(eff.density):7.1f} kg/m^3   "
                f"({c.micromechanics}, {c.axial_modulus_rule})"
            )
        return "\n".join(lines)


def design_materials(design: "Design") -> DesignMaterials:
    """The effective material (:func:`effective_material`) of each link of ``design``."""
    return DesignMaterials(design.name, tuple((name, effective_material(link.material))
                                              for name, link in design.links.items()))


def material_report(design: "Design") -> dict[str, Any]:
    """Effective material of each link, JSON-ready, for ``motorlink material DESIGN --json``.

    Returns ``{"design": name, "links": {"crank": {...}, "coupler": {...}, "rocker": {...}}}``
    with each entry :meth:`EffectiveMaterial.to_dict` (:meth:`DesignMaterials.to_dict` of
    :func:`design_materials`).
    """
    return design_materials(design).to_dict()
