"""Frozen dataclasses for everything a user describes (the *design*).

All quantities are SI: metres, kilograms, seconds, pascals, radians, ampere-turns.
Units written by a user (``"210 mm"``, ``"288 rpm"``) are converted at the
boundary by :mod:`motorlink.design.units` / :mod:`motorlink.design.io`.

Validation
----------
Leaf specs do not raise on their own; each has ``problems(prefix)`` returning a
list of messages (field, value, allowed range). :class:`Design` collects the
problems of every part in ``__post_init__`` and raises one
:class:`~motorlink.errors.DesignError` that lists them all at once.

Paper: Section 4 (1)-(4) gives the example's numbers; Sections 2.1-2.2 define
the quantities.  Hands a validated :class:`Design` to ``materials`` (effective
constants), ``symbolic`` (element models) and ``model`` (the 24-DOF system).
"""
from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass, field, replace
from typing import Literal

from ..errors import DesignError

__all__ = [
    "Fibre",
    "Matrix",
    "BraidedComposite",
    "LinkSpec",
    "ShaftSpec",
    "MotorSpec",
    "Linkage",
    "OperatingPoint",
    "Mesh",
    "Options",
    "PaperData",
    "Design",
    "DesignWarning",
    "PLAUSIBLE",
]


class DesignWarning(UserWarning):
    """A design value that is possible but probably not what was meant, or a value that
    motorlink filled in (e.g. MMFs estimated from the ratings); the message says which."""

MICROMECHANICS_RULES = ("rule_of_mixtures", "chamis", "halpin_tsai")
AXIAL_MODULUS_RULES = ("compliance", "stiffness")
BENDING_SIDES = ("thickness", "width")
ASSEMBLY_MODES = ("open", "crossed")
CRANK_ROOTS = ("clamped", "spring")
ROCKER_ROOTS = ("pinned",)
DAMPING_KINDS = ("modal", "stiffness")
ROCKER_ROOT_CURVATURES = ("free", "zero")


def _positive(problems: list[str], name: str, value: float, unit: str = "") -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        problems.append(f"{name} = {value!r}{unit}: must be a finite number > 0")


def _in_open(problems: list[str], name: str, value: float, lo: float, hi: float, shown: str) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and lo < value < hi):
        problems.append(f"{name} = {value!r}: must lie in {shown}")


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


@dataclass(frozen=True)
class LinkSpec:
    """One link: a straight prismatic beam of rectangular section b × h.

    ``bending_side`` says which side lies in the plane of motion: ``"thickness"``
    (default, NOTES.md item 10: the h side is in the plane, I = b h³/12) or ``"width"``
    (I = h b³/12).
    """

    length: float
    width: float = 0.020
    thickness: float = 0.005
    material: BraidedComposite = field(default_factory=BraidedComposite)
    bending_side: str = "thickness"

    @property
    def area(self) -> float:
        """Cross-section area A = b h [m²]."""
        return self.width * self.thickness

    @property
    def second_moment(self) -> float:
        """Second moment of area about the axis normal to the plane of motion [m⁴]."""
        if self.bending_side == "width":
            return self.thickness * self.width**3 / 12.0
        return self.width * self.thickness**3 / 12.0

    @property
    def mass(self) -> float:
        """Link mass ρ A L [kg]."""
        return self.material.density * self.area * self.length

    def problems(self, prefix: str) -> list[str]:
        """Problems of the link's dimensions and material, named under ``prefix``; empty when valid."""
        p: list[str] = []
        for f in ("length", "width", "thickness"):
            _positive(p, f"{prefix}.{f}", getattr(self, f), " m")
        if self.bending_side not in BENDING_SIDES:
            p.append(f"{prefix}.bending_side = {self.bending_side!r}: must be one of {BENDING_SIDES}")
        return p + self.material.problems(f"{prefix}.material")


SHAFT_MODELS = ("paper", "flexible")


@dataclass(frozen=True)
class EccentricitySpec:
    """Air-gap eccentricity of the rotor (issue 11; not in the paper, default none).

    ``static`` e_s [m] at ``static_angle`` β_s [rad] (fixed in the stator, global X, Y axes);
    ``dynamic`` e_d [m], turning with the rotor at ``dynamic_angle`` β_d from the rotor angle.
    The air-gap eccentricity is E(t) = e_s(cos β_s, sin β_s) + e_d(cos(θ + β_d), sin(θ + β_d)) + (U1, U2).
    """

    static: float = 0.0
    static_angle: float = 0.0
    dynamic: float = 0.0
    dynamic_angle: float = 0.0

    @property
    def any(self) -> bool:
        """Whether there is any eccentricity."""
        return self.static != 0.0 or self.dynamic != 0.0

    def problems(self, prefix: str = "motor.eccentricity") -> list[str]:
        """Problems of the eccentricities (finite lengths >= 0, finite angles); empty when valid."""
        p: list[str] = []
        for f in ("static", "dynamic"):
            v = getattr(self, f)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v >= 0):
                p.append(f"{prefix}.{f} = {v!r}: must be a finite length >= 0 m")
        for f in ("static_angle", "dynamic_angle"):
            v = getattr(self, f)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)):
                p.append(f"{prefix}.{f} = {v!r}: must be a finite angle")
        return p


@dataclass(frozen=True)
class ShaftSpec:
    """Motor shaft of the shaft-disk model (Section 2.1, Fig. 2).

    ``l11``: left bearing → rotor centre, ``l12``: rotor centre → right bearing,
    ``l13``: right bearing → shaft output (where the crank is fixed). Uniform
    circular section of ``diameter``.

    ``model``: ``"paper"`` (the Appendix shape functions: the rotor moves between rigid
    bearings, the overhang and the crank root do not translate) or ``"flexible"`` (Euler–
    Bernoulli shaft elements left bearing – rotor – right bearing – output in both bending
    planes; the crank root follows the shaft output: :mod:`motorlink.model.flexible_shaft`).
    ``bearing_stiffness`` [N/m] of each bearing in each direction (``inf``: rigid; flexible
    model only). ``rotor_diametral_inertia`` [kg m²] on the rotor node's bending slopes
    (flexible model only; 0: a point mass).
    """

    l11: float = 0.070
    l12: float = 0.070
    l13: float = 0.045
    diameter: float = 0.020
    youngs_modulus: float = 210e9
    shear_modulus: float = 81e9
    density: float = 7850.0
    model: str = "paper"
    bearing_stiffness: float = math.inf
    rotor_diametral_inertia: float = 0.0

    @property
    def length(self) -> float:
        """l1 = l11 + l12 + l13 [m]."""
        return self.l11 + self.l12 + self.l13

    @property
    def area(self) -> float:
        """A1 = pi d^2/4 [m^2] (cross-section of the round shaft)."""
        return math.pi * self.diameter**2 / 4.0

    @property
    def second_moment(self) -> float:
        """I1 = π d⁴/64 [m⁴]."""
        return math.pi * self.diameter**4 / 64.0

    @property
    def polar_moment(self) -> float:
        """J01 = π d⁴/32 [m⁴] (torsion constant of a round shaft)."""
        return math.pi * self.diameter**4 / 32.0

    def problems(self, prefix: str = "motor.shaft") -> list[str]:
        """Problems of the shaft's lengths, diameter, material, model and bearings; empty when valid."""
        p: list[str] = []
        for f in ("l11", "l12", "l13", "diameter", "youngs_modulus", "shear_modulus", "density"):
            _positive(p, f"{prefix}.{f}", getattr(self, f))
        if self.model not in SHAFT_MODELS:
            p.append(f"{prefix}.model = {self.model!r}: must be one of {SHAFT_MODELS}")
        kb = self.bearing_stiffness
        if not (isinstance(kb, (int, float)) and not isinstance(kb, bool) and kb > 0 and not math.isnan(kb)):
            p.append(f"{prefix}.bearing_stiffness = {kb!r}: must be > 0 N/m (inf = rigid bearings)")
        Id = self.rotor_diametral_inertia
        if not (isinstance(Id, (int, float)) and not isinstance(Id, bool) and math.isfinite(Id) and Id >= 0):
            p.append(f"{prefix}.rotor_diametral_inertia = {Id!r}: must be a finite number >= 0 kg m^2")
        return p


@dataclass(frozen=True)
class MotorSpec:
    """Three-phase AC induction motor (Section 2.1, Eq. 4, 21-26; Section 4 (1)).

    Parameters
    ----------
    core_length : L01, effective rotor (iron core) length [m].
    stator_inner_diameter : D1 [m]; R1 = D1/2.
    air_gap : δ0, even air gap [m].
    permeability : μ0 [H/m].
    saturation : k_μ [-] (> 0), σ = k_μ δ0.
    pole_pairs : p.
    rotor_mass : m10 [kg].  rotor_inertia : J10 [kg m²].
    supply_frequency : f [Hz].  slip : s in [0, 1).
    stator_mmf, rotor_mmf : F1m, F2m [A-turns].  current_phase : φ [rad].
        Not given (``None``, the default): all three are estimated from the ratings by
        :func:`~motorlink.design.motor_estimates.estimate_mmf` on construction, as the
        presets do (F1m ≈ 997 A, F2m ≈ 897 A, φ ≈ 172° for the defaults); a design file
        that omits them gets a :class:`DesignWarning` saying so.  Giving one MMF without
        the other, or the MMFs without φ (φ = 0 makes the torque g1 vanish), is a problem.
    mmf_pole_pairs : space harmonic of the MMF in Eq. (4); 1 = as printed (NOTES.md item 5).
    shaft : :class:`ShaftSpec`.
    rated_power, rated_speed, rated_voltage, rated_current : ratings [W, rad/s, V, A]
        (informational; used to estimate F1m, F2m, φ).
    eccentricity : :class:`EccentricitySpec` (static and dynamic air-gap eccentricity).
    unbalance : m_u r_u [kg m], a rotating force m_u r_u Ω1² on the rotor (direct drive).
    breakdown_torque_ratio : T_b/T_n of the Kloss torque–speed curve (> 1; default 2.2,
        typical of small 4-pole IEC motors), for the electromechanical damping of the rotor
        angle rate (:func:`motorlink.model.coupling.electromechanical_damping`).
    """

    core_length: float = 0.080
    stator_inner_diameter: float = 0.075
    air_gap: float = 0.25e-3
    permeability: float = 4e-7 * math.pi
    saturation: float = 1.2
    pole_pairs: int = 2
    rotor_mass: float = 2.93
    rotor_inertia: float = 0.021
    supply_frequency: float = 50.0
    slip: float = 0.04
    stator_mmf: float | None = None
    rotor_mmf: float | None = None
    current_phase: float | None = None
    mmf_pole_pairs: int = 1
    shaft: ShaftSpec = field(default_factory=ShaftSpec)
    rated_power: float = 750.0
    rated_speed: float = 1440.0 * 2.0 * math.pi / 60.0
    rated_voltage: float = 380.0
    rated_current: float = 2.01
    breakdown_torque_ratio: float = 2.2
    eccentricity: EccentricitySpec = field(default_factory=EccentricitySpec)
    unbalance: float = 0.0

    def __post_init__(self) -> None:
        if self.stator_mmf is None and self.rotor_mmf is None and self.current_phase is None:
            estimate = _estimated_mmf(self)
            if estimate is not None:
                for name, value in zip(("stator_mmf", "rotor_mmf", "current_phase"), estimate):
                    object.__setattr__(self, name, value)

    @property
    def mmf_given(self) -> bool:
        """Whether F1m, F2m and φ are all set (given or estimated on construction)."""
        return None not in (self.stator_mmf, self.rotor_mmf, self.current_phase)

    @property
    def stator_inner_radius(self) -> float:
        """R1 = D1/2 [m]."""
        return self.stator_inner_diameter / 2.0

    @property
    def sigma(self) -> float:
        """σ = k_μ δ0, effective air gap [m] (Eq. 4)."""
        return self.saturation * self.air_gap

    @property
    def permeance(self) -> float:
        """Λ0 = μ0/σ, even air-gap permeance [H/m²] (Eq. 4)."""
        return self.permeability / self.sigma

    @property
    def synchronous_speed(self) -> float:
        """ω0 = 2π f / p [rad/s] (Eq. 4: ω0 = 60 f / p in rpm; NOTES.md item 14)."""
        return 2.0 * math.pi * self.supply_frequency / self.pole_pairs

    @property
    def magnetic_frequency(self) -> float:
        """Ω0 = 2 ω0 [rad/s] (Eq. 24), the pulsation of the magnetic stiffness."""
        return 2.0 * self.synchronous_speed

    def problems(self, prefix: str = "motor") -> list[str]:
        """Problems of the motor's electromagnetic data, shaft and eccentricity; empty when valid."""
        p: list[str] = []
        for f in (
            "core_length",
            "stator_inner_diameter",
            "air_gap",
            "permeability",
            "saturation",
            "rotor_mass",
            "rotor_inertia",
            "supply_frequency",
            "rated_power",
            "rated_speed",
            "rated_voltage",
            "rated_current",
        ):
            _positive(p, f"{prefix}.{f}", getattr(self, f))
        for f, top in (("pole_pairs", 50), ("mmf_pole_pairs", 8)):  # mmf_pole_pairs: the symbolic model's range
            v = getattr(self, f)
            if not (isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= top):
                p.append(f"{prefix}.{f} = {v!r}: must be an integer in [1, {top}]")
        if not (isinstance(self.slip, (int, float)) and 0.0 <= self.slip < 1.0):
            p.append(f"{prefix}.slip = {self.slip!r}: must lie in [0, 1)")
        p += self.eccentricity.problems(f"{prefix}.eccentricity")
        u = self.unbalance
        if not (isinstance(u, (int, float)) and not isinstance(u, bool) and math.isfinite(u) and u >= 0):
            p.append(f"{prefix}.unbalance = {u!r}: must be a finite number >= 0 kg m")
        if self.eccentricity.static + self.eccentricity.dynamic >= self.air_gap:
            p.append(f"{prefix}.eccentricity: static + dynamic = "
                     f"{(self.eccentricity.static + self.eccentricity.dynamic) * 1e6:.4g} um must stay below the air gap "
                     f"{self.air_gap * 1e6:.4g} um (the rotor would touch the stator)")
        r = self.breakdown_torque_ratio
        if not (isinstance(r, (int, float)) and not isinstance(r, bool) and math.isfinite(r) and 1.0 < r <= 10.0):
            p.append(f"{prefix}.breakdown_torque_ratio = {r!r}: must lie in (1, 10] (breakdown over rated torque)")
        p += _mmf_problems(self, prefix)
        return p + self.shaft.problems(f"{prefix}.shaft")


_MMF_FIELDS = ("stator_mmf", "rotor_mmf", "current_phase")


def _estimated_mmf(motor: "MotorSpec") -> tuple[float, float, float] | None:
    """F1m, F2m, φ estimated from the ratings, or None when the ratings do not allow it."""
    from .motor_estimates import estimate_mmf

    try:
        return tuple(estimate_mmf(replace(motor, stator_mmf=0.0, rotor_mmf=0.0, current_phase=0.0)))
    except (DesignError, ArithmeticError, TypeError, ValueError):
        return None  # reported by _mmf_problems


def _mmf_problems(motor: "MotorSpec", prefix: str) -> list[str]:
    """F1m, F2m >= 0 and φ finite; none of the three silently missing (issue 12 §4)."""
    p: list[str] = []
    missing = [f for f in _MMF_FIELDS if getattr(motor, f) is None]
    if len(missing) == 3:  # the estimate on construction failed
        from .motor_estimates import estimate_mmf

        try:
            estimate_mmf(replace(motor, stator_mmf=0.0, rotor_mmf=0.0, current_phase=0.0))
            reason = "the ratings are invalid"
        except (DesignError, ArithmeticError, TypeError, ValueError) as exc:
            reason = str(exc).splitlines()[0]
        p.append(f"{prefix}.stator_mmf: missing, and F1m, F2m, φ cannot be estimated from the ratings ({reason}); "
                 f"give {prefix}.stator_mmf, rotor_mmf (A-turns) and current_phase, or fix the ratings")
        return p
    if missing:
        given = [f for f in _MMF_FIELDS if f not in missing]
        p.append(f"{prefix}.{missing[0]}: missing while {', '.join(prefix + '.' + g for g in given)} "
                 f"{'is' if len(given) == 1 else 'are'} given; give all of stator_mmf, rotor_mmf, current_phase "
                 "(phi = 0 or F = 0 would make the magnetic terms vanish) or none of them (estimated from the ratings)")
    for f in ("stator_mmf", "rotor_mmf"):
        v = getattr(motor, f)
        if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
            p.append(f"{prefix}.{f} = {v!r}: must be a finite number >= 0 (A-turns)")
    v = motor.current_phase
    if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v)):
        p.append(f"{prefix}.current_phase = {v!r}: must be a finite angle")
    return p


@dataclass(frozen=True)
class Linkage:
    """The four-bar linkage O2-A-B-O4 (Fig. 1, 7; Section 4 (2)).

    ``crank`` O2A is driven by the motor, ``coupler`` AB, ``rocker`` O4B, frame O2O4 of
    ``frame_length``. ``assembly`` picks the open or crossed branch; the crank angle is
    measured from the frame line O2→O4, counter-clockwise.  ``crank_root``: ``"clamped"``
    to the motor shaft (default, NOTES.md item 11) or a rotational ``"spring"`` of
    ``crank_root_stiffness`` [N m/rad] between the shaft output and the crank root.
    """

    crank: LinkSpec
    coupler: LinkSpec
    rocker: LinkSpec
    frame_length: float
    assembly: str = "open"
    crank_root: str = "clamped"
    crank_root_stiffness: float = math.inf
    rocker_root: str = "pinned"
    pin_mass: float = 0.0

    def problems(self, prefix: str = "linkage") -> list[str]:
        """Problems of the links and the frame length; empty when valid."""
        p = (
            self.crank.problems(f"{prefix}.crank")
            + self.coupler.problems(f"{prefix}.coupler")
            + self.rocker.problems(f"{prefix}.rocker")
        )
        _positive(p, f"{prefix}.frame_length", self.frame_length, " m")
        if self.assembly not in ASSEMBLY_MODES:
            p.append(f"{prefix}.assembly = {self.assembly!r}: must be one of {ASSEMBLY_MODES}")
        if self.crank_root not in CRANK_ROOTS:
            p.append(f"{prefix}.crank_root = {self.crank_root!r}: must be one of {CRANK_ROOTS}")
        if self.rocker_root not in ROCKER_ROOTS:
            p.append(f"{prefix}.rocker_root = {self.rocker_root!r}: must be one of {ROCKER_ROOTS}")
        if not (isinstance(self.crank_root_stiffness, (int, float)) and self.crank_root_stiffness > 0):
            p.append(f"{prefix}.crank_root_stiffness = {self.crank_root_stiffness!r}: must be > 0 (inf = rigid)")
        if not (isinstance(self.pin_mass, (int, float)) and math.isfinite(self.pin_mass) and self.pin_mass >= 0):
            p.append(f"{prefix}.pin_mass = {self.pin_mass!r}: must be a finite number >= 0 kg")
        return p


@dataclass(frozen=True)
class OperatingPoint:
    """Operating point: crank speed Ω1 [rad/s] (Section 4: 288 rpm) and the magnetic
    pulsation Ω0 [rad/s]; ``magnetic_frequency=None`` takes Ω0 = 2ω0 from the motor
    (Eq. 24; NOTES.md item 14 says to use Ω1 and Ω0 as inputs)."""

    crank_speed: float = 288.0 * 2.0 * math.pi / 60.0
    magnetic_frequency: float | None = None

    def problems(self, prefix: str = "operating") -> list[str]:
        """Problems of the crank speed and magnetic frequency (finite, > 0); empty when valid."""
        p: list[str] = []
        _positive(p, f"{prefix}.crank_speed", self.crank_speed, " rad/s")
        if self.magnetic_frequency is not None:
            _positive(p, f"{prefix}.magnetic_frequency", self.magnetic_frequency, " rad/s")
        return p


@dataclass(frozen=True)
class Mesh:
    """Number of beam elements per link (paper default 1-2-2, Section 2.3, Fig. 7)."""

    crank: int = 1
    coupler: int = 2
    rocker: int = 2

    def problems(self, prefix: str = "mesh") -> list[str]:
        """Problems of the element counts (integers in [1, 200]); empty when valid."""
        p: list[str] = []
        for f in ("crank", "coupler", "rocker"):
            v = getattr(self, f)
            if not (isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 200):
                p.append(f"{prefix}.{f} = {v!r}: must be an integer in [1, 200]")
        return p


@dataclass(frozen=True)
class Options:
    """Modelling options.

    eccentricity_order : highest power n of ε1 kept in the series of Eq. (4) (default 2,
        as the paper; even orders above 2 add the nonlinear unbalanced magnetic pull).
    damping_kind : ``"modal"`` (ratios ξ_r) or ``"stiffness"`` (C = β K, Eq. 20).
    damping_ratio : ξ used for every mode (``"modal"``) or at mode 1 to set β (``"stiffness"``).
    fourier_terms : N of Eq. (31)-(32), harmonics of the self-excitation force kept.
    include_motor : include the motor element (False: "linkage without the motor").
    rocker_root_curvature : ``"free"`` (the paper keeps the curvature U24 at the pinned rocker
        root, NOTES.md item 12) or ``"zero"`` (impose the moment-free pin).
    """

    eccentricity_order: int = 2
    damping_kind: str = "modal"
    damping_ratio: float = 0.02
    fourier_terms: int = 12
    include_motor: bool = True
    rocker_root_curvature: str = "free"

    def problems(self, prefix: str = "options") -> list[str]:
        """Problems of the model options (series order, damping kind, ...); empty when valid."""
        p: list[str] = []
        v = self.eccentricity_order
        if not (isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= 12):
            p.append(f"{prefix}.eccentricity_order = {v!r}: must be an integer in [0, 12]")
        if self.damping_kind not in DAMPING_KINDS:
            p.append(f"{prefix}.damping_kind = {self.damping_kind!r}: must be one of {DAMPING_KINDS}")
        if not (isinstance(self.damping_ratio, (int, float)) and 0.0 <= self.damping_ratio < 1.0):
            p.append(f"{prefix}.damping_ratio = {self.damping_ratio!r}: must lie in [0, 1)")
        v = self.fourier_terms
        if not (isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 200):
            p.append(f"{prefix}.fourier_terms = {v!r}: must be an integer in [1, 200]")
        if not isinstance(self.include_motor, bool):
            p.append(f"{prefix}.include_motor = {self.include_motor!r}: must be true or false")
        if self.rocker_root_curvature not in ROCKER_ROOT_CURVATURES:
            p.append(f"{prefix}.rocker_root_curvature = {self.rocker_root_curvature!r}: must be one of "
                     f"{ROCKER_ROOT_CURVATURES}")
        return p


#: A resonance relation of the paper's form "factor - omega_j" (Eq. 37), e.g. "10*Omega1 - omega1".
_TERM = r"(?:\d+\s*\*\s*)?(?:Omega[01]|omega[1-9]\d*)"
_RELATION = re.compile(rf"^\s*[+-]?\s*{_TERM}(?:\s*[+-]\s*{_TERM})*\s*-\s*omega[1-9]\d*\s*$")


@dataclass(frozen=True)
class PaperData:
    """What the paper publishes for one of its examples (a ``[paper]`` table of a design file).

    The main job (``motorlink analyze``) sets these beside its own results; nothing is
    matched by the design's name: a design without a ``[paper]`` table has no paper data.

    Attributes
    ----------
    natural_frequencies : the published natural frequencies [Hz], lowest first (Section 4;
        54 Hz for the 2-links, NOTES.md item 15).
    cases : the resonance cases Section 4 names, each a relation ``"factor - omega_j"`` that
        is nearly zero (Eq. 37), e.g. ``"10*Omega1 - omega1"``, ``"Omega0 - Omega1 - omega1"``.
    """

    natural_frequencies: tuple[float, ...] = ()
    cases: tuple[str, ...] = ()

    def problems(self, prefix: str = "paper") -> list[str]:
        """Problems of the published data (frequencies and cases); empty when valid."""
        p: list[str] = []
        f = self.natural_frequencies
        if not isinstance(f, tuple) or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in f):
            p.append(f"{prefix}.natural_frequencies = {f!r}: must be a list of frequencies, e.g. [\"47 Hz\", \"153 Hz\"]")
        else:
            for i, x in enumerate(f):
                if not (math.isfinite(x) and x > 0):
                    p.append(f"{prefix}.natural_frequencies[{i}] = {x!r}: must be a positive frequency [Hz]")
            if all(math.isfinite(x) and x > 0 for x in f) and any(b < a for a, b in zip(f, f[1:])):
                p.append(f"{prefix}.natural_frequencies = {list(f)!r}: must be in increasing order (mode 1 first)")
        if not isinstance(self.cases, tuple):
            p.append(f"{prefix}.cases = {self.cases!r}: must be a list of relations such as \"10*Omega1 - omega1\"")
            return p
        for i, c in enumerate(self.cases):
            if not isinstance(c, str) or not _RELATION.match(c):
                p.append(f"{prefix}.cases[{i}] = {c!r}: must be a relation \"factor - omega_j\" of Eq. (37) over "
                         "Omega0, Omega1, omega1..omegaN with integer factors, e.g. \"10*Omega1 - omega1\" or "
                         "\"Omega0 - Omega1 - omega1\"")
        if len(set(self.cases)) != len(self.cases):
            p.append(f"{prefix}.cases = {list(self.cases)!r}: a case is listed twice")
        return p

    @property
    def case_names(self) -> tuple[str, ...]:
        """The cases as ``"factor ≈ omega_j"`` (``"10*Omega1 ≈ omega1"``), the names the design's
        multiple-scales analysis gives them."""
        return tuple(re.sub(r"\s*-\s*(omega\d+)\s*$", r" ≈ \1", c.strip()) for c in self.cases)


@dataclass(frozen=True)
class Design:
    """A complete motor–linkage design; validated as a whole on construction.

    ``paper`` holds what the paper publishes for this design (:class:`PaperData`; the
    presets' ``[paper]`` table), None for a design of one's own.

    Raises
    ------
    DesignError
        Listing every problem of every part at once (field, value, allowed range),
        including a linkage that cannot be assembled or whose crank cannot turn.
    """

    name: str
    motor: MotorSpec
    linkage: Linkage
    operating: OperatingPoint = field(default_factory=OperatingPoint)
    mesh: Mesh = field(default_factory=Mesh)
    options: Options = field(default_factory=Options)
    description: str = ""
    paper: PaperData | None = None

    def __post_init__(self) -> None:
        problems = self.problems()
        if problems:
            raise DesignError(problems, hint="fix the fields named above; units may be written, e.g. '210 mm'")
        for message in self.doubts():
            warnings.warn(message, DesignWarning, stacklevel=3)

    def doubts(self) -> list[str]:
        """Values that are possible but probably not meant (warned on construction)."""
        return _plausibility_doubts(self)

    def problems(self) -> list[str]:
        """Every problem of the design (empty when it is valid)."""
        p = (
            self.motor.problems("motor")
            + self.linkage.problems("linkage")
            + self.operating.problems("operating")
            + self.mesh.problems("mesh")
            + self.options.problems("options")
            + (self.paper.problems("paper") if self.paper is not None else [])
        )
        p += _linkage_geometry_problems(self.linkage)
        p += _plausibility_problems(self)
        if not p:
            p += _conditioning_problems(self)
        return p

    @property
    def links(self) -> dict[str, LinkSpec]:
        """The three moving links by name."""
        return {"crank": self.linkage.crank, "coupler": self.linkage.coupler, "rocker": self.linkage.rocker}

    @property
    def magnetic_frequency(self) -> float:
        """Ω0 [rad/s]: the operating point's value, else 2ω0 of the motor (Eq. 24)."""
        if self.operating.magnetic_frequency is not None:
            return self.operating.magnetic_frequency
        return self.motor.magnetic_frequency

    def with_(self, **changes: object) -> "Design":
        """A copy with top-level fields replaced (validated again)."""
        return replace(self, **changes)

    def summary(self) -> str:
        """A short readable description."""
        lk = self.linkage
        lines = [
            f"Design {self.name!r}" + (f": {self.description}" if self.description else ""),
            f"  links  crank {lk.crank.length * 1e3:.1f} mm, coupler {lk.coupler.length * 1e3:.1f} mm, "
            f"rocker {lk.rocker.length * 1e3:.1f} mm, frame {lk.frame_length * 1e3:.1f} mm ({lk.assembly})",
            f"  section {lk.crank.width * 1e3:.1f} x {lk.crank.thickness * 1e3:.1f} mm, "
            f"{lk.crank.bending_side} side in the plane of motion",
            f"  braid  alpha = {math.degrees(lk.crank.material.braid_angle):.1f} deg, "
            f"beta = {math.degrees(lk.crank.material.braid_angle_beta):.1f} deg, "
            f"V_f = {lk.crank.material.fibre_volume_fraction:.2f}, {lk.crank.material.micromechanics}",
            f"  motor  {self.motor.rated_power / 1e3:.2f} kW, p = {self.motor.pole_pairs}, "
            f"f = {self.motor.supply_frequency:.0f} Hz, s = {self.motor.slip:.3f}, "
            f"F1m = {self.motor.stator_mmf:.4g} A, F2m = {self.motor.rotor_mmf:.4g} A, "
            f"phi = {math.degrees(self.motor.current_phase):.2f} deg",
            f"  speeds Omega1 = {self.operating.crank_speed * 30 / math.pi:.1f} rpm "
            f"({self.operating.crank_speed / (2 * math.pi):.3f} Hz), "
            f"Omega0 = {self.magnetic_frequency / (2 * math.pi):.3f} Hz",
            f"  mesh   {self.mesh.crank}-{self.mesh.coupler}-{self.mesh.rocker} elements, "
            f"eccentricity order {self.options.eccentricity_order}",
        ]
        return "\n".join(lines)


def _linkage_geometry_problems(lk: Linkage) -> list[str]:
    """Assembly and full-rotation (Grashof crank) conditions of a four-bar.

    The crank (driven link) turns a full revolution in an assemblable four-bar when it is
    the shortest link and s + l <= p + q (Grashof), i.e. the three conditions below.
    """
    try:
        a, b, c, d = lk.crank.length, lk.coupler.length, lk.rocker.length, lk.frame_length
        if not all(isinstance(x, (int, float)) and math.isfinite(x) and x > 0 for x in (a, b, c, d)):
            return []  # reported as field problems already
    except AttributeError:
        return []
    p: list[str] = []
    # The crank can turn fully iff the loop closes at crank angles 0 and 180 deg:
    #   |b - c| <= |d - a|  and  a + d <= b + c.
    if a + d > b + c:
        p.append(
            f"links.crank.length + linkage.frame_length (crank + frame) = {a + d:.6g} m > links.coupler.length + "
            f"links.rocker.length (coupler + rocker) = {b + c:.6g} m: "
            "the loop cannot close at crank angle 180 deg (the crank cannot turn a full revolution)"
        )
    if abs(b - c) > abs(d - a):
        p.append(
            f"links.coupler.length, links.rocker.length: |coupler - rocker| = {abs(b - c):.6g} m > "
            f"|frame - crank| = {abs(d - a):.6g} m (linkage.frame_length, links.crank.length): "
            "the loop cannot close at crank angle 0 deg (the crank cannot turn a full revolution)"
        )
    return p


# ------------------------------------------------------------------------- plausibility
PLAUSIBLE: dict[str, tuple[float, float, str]] = {
    # kind: (lowest, highest, SI unit) of a value that a motor-driven linkage can have.  Outside
    # these ranges a value is a typing or unit mistake (a plain number is SI: 210 is 210 m).
    "link_length": (1e-3, 10.0, "m"),
    "section": (1e-4, 0.5, "m"),
    "shaft_length": (1e-3, 2.0, "m"),
    "shaft_diameter": (1e-3, 0.5, "m"),
    "motor_size": (5e-3, 5.0, "m"),
    "crank_speed": (0.0, 10000.0 * math.pi / 30.0, "rad/s"),
    "supply_frequency": (1.0, 1000.0, "Hz"),
}
"""Plausible ranges (SI) checked by :meth:`Design.problems` (issue 12 §4)."""


def _length_text(x: float) -> str:
    if abs(x) >= 1.0:
        return f"{x:.6g} m"
    if abs(x) >= 1e-3:
        return f"{x * 1e3:.6g} mm"
    return f"{x * 1e3:.3g} mm" if abs(x) >= 1e-9 else f"{x:.3g} m"


def _finite(*xs: object) -> bool:
    return all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) and x > 0 for x in xs)


def _length_range(p: list[str], name: str, value: float, kind: str, what: str) -> None:
    lo, hi, _ = PLAUSIBLE[kind]
    if not _finite(value) or lo <= value <= hi:
        return
    msg = (f"{name} = {_length_text(value)}: implausible {what} (plausible {_length_text(lo)} to {_length_text(hi)})")
    if value > hi:
        msg += (f"; a plain number is in metres: if {value:.6g} mm was meant, write \"{value:.6g} mm\"")
    p.append(msg)


# field (below the design) -> (lowest, highest, shown unit, SI per shown unit): values outside are
# typing or unit mistakes (e.g. a modulus in GPa written as a plain number of Pa).
_RANGES: dict[str, tuple[float, float, str, float]] = {
    **{f"fibre.{f}": (0.1e9, 1200e9, "GPa", 1e9) for f in
       ("longitudinal_modulus", "transverse_modulus", "shear_modulus_12", "shear_modulus_23")},
    "fibre.density": (100.0, 25000.0, "kg/m^3", 1.0),
    "matrix.shear_modulus": (1e6, 100e9, "GPa", 1e9),
    "matrix.density": (100.0, 25000.0, "kg/m^3", 1.0),
}
_MOTOR_RANGES: dict[str, tuple[float, float, str, float]] = {
    "shaft.youngs_modulus": (1e9, 1200e9, "GPa", 1e9), "shaft.shear_modulus": (0.4e9, 500e9, "GPa", 1e9),
    "shaft.density": (100.0, 25000.0, "kg/m^3", 1.0),
    "rotor_mass": (1e-3, 1e5, "kg", 1.0), "rotor_inertia": (1e-8, 1e5, "kg*m^2", 1.0),
    "permeability": (1e-7, 1e-4, "H/m", 1.0), "saturation": (0.5, 10.0, "", 1.0),
    "rated_power": (1.0, 1e8, "W", 1.0), "rated_voltage": (1.0, 1e5, "V", 1.0), "rated_current": (1e-3, 1e5, "A", 1.0),
    "stator_mmf": (0.0, 1e7, "A", 1.0), "rotor_mmf": (0.0, 1e7, "A", 1.0),
}


def _get(obj: object, dotted: str) -> object:
    for part in dotted.split("."):
        obj = getattr(obj, part, None)
    return obj


def _range_problems(p: list[str], obj: object, prefix: str, ranges: dict) -> None:
    for path, (lo, hi, unit, scale) in ranges.items():
        v = _get(obj, path)
        if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v >= 0 \
                and not lo <= v <= hi:
            shown = f"{v / scale:.6g} {unit}".strip()
            p.append(f"{prefix}.{path} = {shown}: implausible (plausible {lo / scale:.6g} to {hi / scale:.6g} {unit}); "
                     "a plain number is SI" + (f" (Pa: write e.g. \"{v:.6g} {unit}\" if {unit} was meant)"
                                               if unit == "GPa" and v < lo else ""))


def _plausibility_problems(d: "Design") -> list[str]:
    """Values no motor-driven linkage has: unit mistakes (issue 12 §4), named in readable units."""
    p: list[str] = []
    try:
        lk, m, op = d.linkage, d.motor, d.operating
        links = {"crank": lk.crank, "coupler": lk.coupler, "rocker": lk.rocker}
    except AttributeError:
        return p
    seen: set[int] = set()
    for name, link in links.items():
        if id(link.material) not in seen:  # a material shared by links is reported once
            seen.add(id(link.material))
            _range_problems(p, link.material, f"linkage.{name}.material", _RANGES)
    _range_problems(p, m, "motor", _MOTOR_RANGES)
    cs = op.crank_speed
    if _finite(cs) and cs < 1e-3 * math.pi / 30:
        p.append(f"operating.crank_speed = {cs * 30 / math.pi:.3g} rpm: implausible (plausible from 0.001 rpm)")
    k = lk.crank_root_stiffness
    if lk.crank_root == "spring" and _finite(k) and not 1e-3 <= k <= 1e12:
        p.append(f"linkage.crank_root_stiffness = {k:.6g} N*m/rad: implausible (plausible 0.001 to 1e12 N*m/rad, "
                 "or inf for a rigid root)")
    if _finite(lk.pin_mass) and lk.pin_mass > 1e3:
        p.append(f"linkage.pin_mass = {lk.pin_mass:.6g} kg: implausible (plausible up to 1000 kg)")
    for name, link in links.items():
        _length_range(p, f"linkage.{name}.length", link.length, "link_length", "link length")
        for f in ("width", "thickness"):
            _length_range(p, f"linkage.{name}.{f}", getattr(link, f), "section", f"section {f}")
    _length_range(p, "linkage.frame_length", lk.frame_length, "link_length", "frame length")
    for f in ("l11", "l12", "l13"):
        _length_range(p, f"motor.shaft.{f}", getattr(m.shaft, f), "shaft_length", "shaft length")
    _length_range(p, "motor.shaft.diameter", m.shaft.diameter, "shaft_diameter", "shaft diameter")
    for f in ("core_length", "stator_inner_diameter"):
        _length_range(p, f"motor.{f}", getattr(m, f), "motor_size", f"motor {f.replace('_', ' ')}")
    if _finite(m.air_gap, m.stator_inner_diameter) and m.air_gap >= m.stator_inner_radius:
        p.append(f"motor.air_gap = {_length_text(m.air_gap)}: not smaller than the stator inner radius "
                 f"D1/2 = {_length_text(m.stator_inner_radius)} (the rotor would have no radius)")
    lo, hi, _ = PLAUSIBLE["supply_frequency"]
    if _finite(m.supply_frequency) and not lo <= m.supply_frequency <= hi:
        p.append(f"motor.supply_frequency = {m.supply_frequency:.6g} Hz: implausible (plausible {lo:g} to {hi:g} Hz)")
    hi = PLAUSIBLE["crank_speed"][1]
    if _finite(op.crank_speed) and op.crank_speed > hi:
        p.append(f"operating.crank_speed = {op.crank_speed * 30 / math.pi:.6g} rpm ({op.crank_speed:.6g} rad/s): "
                 f"implausible for a four-bar crank (plausible up to {hi * 30 / math.pi:.6g} rpm); a plain number "
                 "is rad/s, write e.g. \"288 rpm\"")
    if op.magnetic_frequency is not None and _finite(op.magnetic_frequency) and op.magnetic_frequency > 4 * math.pi * 1000.0:
        p.append(f"operating.magnetic_frequency = {op.magnetic_frequency / (2 * math.pi):.6g} Hz: implausible "
                 "(Omega0 = 2 omega0 is at most 2 x 1000 Hz); a plain number is rad/s, write e.g. \"50 Hz\"")
    if _finite(m.rated_speed, m.supply_frequency) and isinstance(m.pole_pairs, int) and m.pole_pairs >= 1:
        sync = m.synchronous_speed
        if m.rated_speed > sync * (1 + 1e-12):
            p.append(f"motor.rated_speed = {m.rated_speed * 30 / math.pi:.6g} rpm: above the synchronous speed "
                     f"60 f/p = {sync * 30 / math.pi:.6g} rpm (f = {m.supply_frequency:.6g} Hz, p = {m.pole_pairs}); "
                     "an induction motor runs below it (a plain number is rad/s, write e.g. \"1440 rpm\")")
    if _finite(m.rated_power, m.rated_voltage, m.rated_current):
        apparent = math.sqrt(3.0) * m.rated_voltage * m.rated_current
        if m.rated_power > apparent:
            p.append(f"motor.rated_current = {m.rated_current:.6g} A with motor.rated_power = {m.rated_power:.6g} W "
                     f"and motor.rated_voltage = {m.rated_voltage:.6g} V (line-to-line): implies a power factor "
                     f"P_N/(sqrt3 V I) = {m.rated_power / apparent:.4g} > 1 even at 100 % efficiency; the line "
                     f"current must exceed {m.rated_power / (math.sqrt(3.0) * m.rated_voltage):.4g} A")
    return p


def _plausibility_doubts(d: "Design") -> list[str]:
    """Possible but probably unmeant values (warnings)."""
    out: list[str] = []
    m, op = d.motor, d.operating
    sync = m.synchronous_speed
    if op.crank_speed > sync:
        out.append(f"operating.crank_speed = {op.crank_speed * 30 / math.pi:.6g} rpm is above the motor's synchronous "
                   f"speed {sync * 30 / math.pi:.6g} rpm: the crank would need a step-up gear; a plain number is "
                   f"rad/s (if {op.crank_speed:.6g} rpm was meant, write \"{op.crank_speed:.6g} rpm\")")
    if m.air_gap > 0.1 * m.stator_inner_radius:
        out.append(f"motor.air_gap = {_length_text(m.air_gap)} is more than a tenth of the stator inner radius "
                   f"{_length_text(m.stator_inner_radius)} (small induction motors have 0.2-1 mm)")
    return out


# ------------------------------------------------------------------------- conditioning
MAX_EIGENVALUE_SPREAD = 1e14
"""Largest ratio of the highest to the lowest eigenvalue scale (ω²) of the parts of a design.

The generalized eigenproblem is solved in double precision: its eigenvalues carry an
absolute round-off of about ε·λ_max (ε = 2.2e-16), so a spread above 1e14 leaves the lowest
eigenvalue with more than 2 % relative error (1 % in frequency), and far above it with none at
all (the "negative eigenvalue" or "did not converge" failures of issue 12 §5, seen at 1e21 and
more).  The paper's design has 6e6; a 1 mm shaft segment 2.5e13.  The scales are those
of the parts alone (order of magnitude, from the design's numbers):

* a link, lowest: the first cantilever mode 12.36 EI/(ρA L⁴); highest: its stiffest element,
  axial 12 E/(ρ ℓe²) or bending 720 EI/(ρA ℓe⁴) with ℓe = L / elements;
* a shaft segment l: bending 720 E I1/(ρ A1 l⁴), torsion 12 G/(ρ l²); the rotor between the
  bearings, 3 E I1 (l11 + l12)/(l11² l12² m10) (a point mass on a simply supported beam);
with E the rule-of-mixtures axial modulus of the braided link (an upper bound, within a
factor of 3 of the braided value at the paper's angles).
"""


def _part_scales(d: "Design") -> list[tuple[float, str, str]]:
    """(ω² scale [1/s²], field that sets it, what) of each part of the design."""
    out: list[tuple[float, str, str]] = []
    lk, m = d.linkage, d.motor
    for name in ("crank", "coupler", "rocker"):
        link = getattr(lk, name)
        mat = link.material
        vf = mat.fibre_volume_fraction
        E = vf * mat.fibre.longitudinal_modulus + (1 - vf) * mat.matrix.youngs_modulus
        rho = mat.density
        EI_rhoA = E * link.second_moment / (rho * link.area)
        le = link.length / getattr(d.mesh, name)
        side = "thickness" if link.bending_side == "thickness" else "width"
        out.append((12.36 * EI_rhoA / link.length**4, f"links.{name}.{side}",
                    f"the {name}'s first bending mode ({side} {_length_text(getattr(link, side))}, length "
                    f"{_length_text(link.length)})"))
        out.append((12 * E / (rho * le**2), f"links.{name}.length",
                    f"the {name}'s axial element stiffness (element length {_length_text(le)})"))
        out.append((720 * EI_rhoA / le**4, f"links.{name}.{side}",
                    f"the {name}'s element bending ({side} {_length_text(getattr(link, side))}, element "
                    f"{_length_text(le)})"))
    sh = m.shaft
    EI_rhoA = sh.youngs_modulus * sh.second_moment / (sh.density * sh.area)
    for f in ("l11", "l12", "l13"):
        l = getattr(sh, f)
        out.append((720 * EI_rhoA / l**4, f"motor.shaft.{f}",
                    f"the shaft segment {f} = {_length_text(l)} in bending (diameter {_length_text(sh.diameter)})"))
        out.append((12 * sh.shear_modulus / (sh.density * l**2), f"motor.shaft.{f}",
                    f"the shaft segment {f} = {_length_text(l)} in torsion"))
    k_rotor = 3 * sh.youngs_modulus * sh.second_moment * (sh.l11 + sh.l12) / (sh.l11**2 * sh.l12**2)  # between bearings
    out.append((k_rotor / m.rotor_mass, "motor.shaft.diameter",
                f"the rotor ({m.rotor_mass:.4g} kg) on the shaft (diameter {_length_text(sh.diameter)}, length "
                f"{_length_text(sh.length)})"))
    return out


def _conditioning_problems(d: "Design") -> list[str]:
    """Refuse a design whose parts differ so much in stiffness that double precision cannot
    resolve its lowest modes, naming the fields (issue 12 §5)."""
    try:
        scales = [x for x in _part_scales(d) if math.isfinite(x[0]) and x[0] > 0]
    except (AttributeError, ArithmeticError, TypeError, ZeroDivisionError):
        return []
    if len(scales) < 2:
        return []
    lo, hi = min(scales), max(scales)
    spread = hi[0] / lo[0]
    if spread <= MAX_EIGENVALUE_SPREAD:
        return []
    return [f"{hi[1]}, {lo[1]}: {hi[2]} and {lo[2]} differ by {spread:.2g} in stiffness over mass (ω², "
            f"about {math.sqrt(hi[0]) / (2 * math.pi):.3g} Hz against {math.sqrt(lo[0]) / (2 * math.pi):.3g} Hz); "
            f"above {MAX_EIGENVALUE_SPREAD:.0e} double precision cannot resolve the lowest modes (eigenvalue "
            f"round-off ε·λ_max = {2.2e-16 * spread:.2g} of the lowest): make the parts less disparate"]
