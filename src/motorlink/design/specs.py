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
from dataclasses import dataclass, field, fields, replace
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
    "Design",
]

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
        p: list[str] = []
        for f in ("longitudinal_modulus", "transverse_modulus", "shear_modulus_12", "shear_modulus_23", "density"):
            _positive(p, f"{prefix}.{f}", getattr(self, f))
        _in_open(p, f"{prefix}.poisson_12", self.poisson_12, -1.0, 0.5, "(-1, 0.5)")
        if not p:
            nu23 = self.poisson_23
            if not (-1.0 < nu23 < 1.0):
                p.append(
                    f"{prefix}.shear_modulus_23 = {self.shear_modulus_23!r}: gives ν_f23 = E_f2/(2 G_f23) - 1 = "
                    f"{nu23:.3g}, must lie in (-1, 1), i.e. G_f23 in ({self.transverse_modulus / 4:.3g}, inf) Pa"
                )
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
        p: list[str] = []
        for f in ("length", "width", "thickness"):
            _positive(p, f"{prefix}.{f}", getattr(self, f), " m")
        if self.bending_side not in BENDING_SIDES:
            p.append(f"{prefix}.bending_side = {self.bending_side!r}: must be one of {BENDING_SIDES}")
        return p + self.material.problems(f"{prefix}.material")


@dataclass(frozen=True)
class ShaftSpec:
    """Motor shaft of the shaft-disk model (Section 2.1, Fig. 2).

    ``l11``: left bearing → rotor centre, ``l12``: rotor centre → right bearing,
    ``l13``: right bearing → shaft output (where the crank is fixed). Uniform
    circular section of ``diameter``.
    """

    l11: float = 0.070
    l12: float = 0.070
    l13: float = 0.045
    diameter: float = 0.020
    youngs_modulus: float = 210e9
    shear_modulus: float = 81e9
    density: float = 7850.0

    @property
    def length(self) -> float:
        """l1 = l11 + l12 + l13 [m]."""
        return self.l11 + self.l12 + self.l13

    @property
    def area(self) -> float:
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
        p: list[str] = []
        for f in ("l11", "l12", "l13", "diameter", "youngs_modulus", "shear_modulus", "density"):
            _positive(p, f"{prefix}.{f}", getattr(self, f))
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
    mmf_pole_pairs : space harmonic of the MMF in Eq. (4); 1 = as printed (NOTES.md item 5).
    shaft : :class:`ShaftSpec`.
    rated_power, rated_speed, rated_voltage, rated_current : ratings [W, rad/s, V, A]
        (informational; used to estimate F1m, F2m, φ).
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
    stator_mmf: float = 0.0
    rotor_mmf: float = 0.0
    current_phase: float = 0.0
    mmf_pole_pairs: int = 1
    shaft: ShaftSpec = field(default_factory=ShaftSpec)
    rated_power: float = 750.0
    rated_speed: float = 1440.0 * 2.0 * math.pi / 60.0
    rated_voltage: float = 380.0
    rated_current: float = 2.01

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
        for f in ("pole_pairs", "mmf_pole_pairs"):
            v = getattr(self, f)
            if not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
                p.append(f"{prefix}.{f} = {v!r}: must be an integer >= 1")
        if not (isinstance(self.slip, (int, float)) and 0.0 <= self.slip < 1.0):
            p.append(f"{prefix}.slip = {self.slip!r}: must lie in [0, 1)")
        for f in ("stator_mmf", "rotor_mmf"):
            v = getattr(self, f)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                p.append(f"{prefix}.{f} = {v!r}: must be a finite number >= 0 (A-turns)")
        if not (isinstance(self.current_phase, (int, float)) and math.isfinite(self.current_phase)):
            p.append(f"{prefix}.current_phase = {self.current_phase!r}: must be a finite angle")
        return p + self.shaft.problems(f"{prefix}.shaft")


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


@dataclass(frozen=True)
class Design:
    """A complete motor–linkage design; validated as a whole on construction.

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

    def __post_init__(self) -> None:
        problems = self.problems()
        if problems:
            raise DesignError(problems, hint="fix the fields named above; units may be written, e.g. '210 mm'")

    def problems(self) -> list[str]:
        """Every problem of the design (empty when it is valid)."""
        p = (
            self.motor.problems("motor")
            + self.linkage.problems("linkage")
            + self.operating.problems("operating")
            + self.mesh.problems("mesh")
            + self.options.problems("options")
        )
        p += _linkage_geometry_problems(self.linkage)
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
            f"linkage: crank + frame = {a + d:.6g} m > coupler + rocker = {b + c:.6g} m: "
            "the loop cannot close at crank angle 180 deg (the crank cannot turn a full revolution)"
        )
    if abs(b - c) > abs(d - a):
        p.append(
            f"linkage: |coupler - rocker| = {abs(b - c):.6g} m > |frame - crank| = {abs(d - a):.6g} m: "
            "the loop cannot close at crank angle 0 deg (the crank cannot turn a full revolution)"
        )
    return p


def _field_names(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in fields(cls))
