"""The motor (Section 2.1, Eq. 3-6): ratings, air gap, MMFs, rotor, shaft, eccentricity."""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from ..errors import DesignError
from .validation import _positive

__all__ = ["SHAFT_MODELS", "EccentricitySpec", "MotorSpec", "ShaftSpec"]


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
    def air_gap_path(self) -> bool:
        """Whether the rotor loads the air gap off-centre: eccentricity or unbalance (the exact
        air-gap force and the imposed magnetic forcing of :mod:`motorlink.model.magnetic_path`)."""
        return self.eccentricity.any or self.unbalance != 0.0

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
    from .motor_estimates import estimate_mmf  # motor_estimates works on MotorSpec: imported at call time

    try:
        return tuple(estimate_mmf(replace(motor, stator_mmf=0.0, rotor_mmf=0.0, current_phase=0.0)))
    except (DesignError, ArithmeticError, TypeError, ValueError):
        return None  # reported by _mmf_problems


def _mmf_problems(motor: "MotorSpec", prefix: str) -> list[str]:
    """F1m, F2m >= 0 and φ finite; none of the three silently missing (issue 12 §4)."""
    p: list[str] = []
    missing = [f for f in _MMF_FIELDS if getattr(motor, f) is None]
    if len(missing) == 3:  # the estimate on construction failed
        from .motor_estimates import estimate_mmf  # as in _estimated_mmf (a cycle otherwise)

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
