"""Estimates of the motor's MMF amplitudes F1m, F2m and current phase φ from its ratings.

The paper (Section 4 (1)) gives the YS8024 motor's ratings but not the stator and
rotor MMF amplitudes F1m, F2m nor the phase φ between them that enter the air-gap
MMF of Eq. (4) and the electromagnetic torque of Eq. (23) (NOTES.md item 13).  This
module estimates them:

1. magnetising (resultant) MMF amplitude ``F_m = B_g σ / μ0`` with σ = k_μ δ0 and a
   typical air-gap flux density of a small induction motor, B_g = 0.7 T;
2. rated torque ``T_N = P_N / Ω_N``;
3. power factor ``pf = (P_N / η) / (√3 V I)`` with efficiency η = 0.75;
4. the constant part of Eq. (23) at zero eccentricity, g1 = π R1 L01 Λ0 F1m F2m sin φ
   (Λ0 = μ0/σ), equals T_N; in the MMF phasor triangle F_m = F1 + F2 the stator MMF
   makes the angle θ = 90° − acos(pf) with F_m, so F1m F2m sin φ = F1m F_m sin θ =
   F1m F_m pf, hence ``F1m = T_N / (π R1 L01 Λ0 F_m pf)``;
5. ``F2m = |F_m − F1|`` by the law of cosines, and φ from
   F1m² + F2m² + 2 F1m F2m cos φ = F_m² (the resultant of Eq. (4)'s bracket), sin φ > 0
   (motoring).

For the paper's motor: F1m ≈ 997 A, F2m ≈ 897 A, φ ≈ 172°.  Hands the three numbers
to :class:`~motorlink.design.specs.MotorSpec` (``stator_mmf``, ``rotor_mmf``,
``current_phase``), see :func:`with_estimated_mmf`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, NamedTuple

from ..errors import DesignError
from .motor_specs import MotorSpec

__all__ = [
    "MMFEstimate",
    "MMFDetails",
    "estimate_mmf",
    "mmf_details",
    "with_estimated_mmf",
    "rated_slip",
    "electromagnetic_torque",
]


class MMFEstimate(NamedTuple):
    """``(F1m, F2m, φ)``: stator and rotor MMF amplitudes [A-turns] and phase [rad]."""

    stator_mmf: float
    rotor_mmf: float
    current_phase: float


@dataclass(frozen=True)
class MMFDetails:
    """Every intermediate number of the MMF estimate (inputs kept)."""

    motor: MotorSpec
    air_gap_flux_density: float
    efficiency: float
    magnetising_mmf: float
    rated_torque: float
    power_factor: float
    stator_angle: float
    stator_mmf: float
    rotor_mmf: float
    current_phase: float

    @property
    def estimate(self) -> MMFEstimate:
        """The estimate alone (stator and rotor MMF amplitudes and the current phase)."""
        return MMFEstimate(self.stator_mmf, self.rotor_mmf, self.current_phase)

    def summary(self) -> str:
        """A readable account of the estimate."""
        return "\n".join(
            [
                f"MMF estimate (B_g = {self.air_gap_flux_density:g} T, eta = {self.efficiency:g})",
                f"  magnetising MMF F_m = B_g sigma/mu0 = {self.magnetising_mmf:.4g} A",
                f"  rated torque T_N = P_N/Omega_N = {self.rated_torque:.4g} N m",
                f"  power factor pf = (P_N/eta)/(sqrt3 V I) = {self.power_factor:.4f}",
                f"  angle(F1, F_m) = 90 deg - acos(pf) = {math.degrees(self.stator_angle):.3f} deg",
                f"  F1m = {self.stator_mmf:.6g} A, F2m = {self.rotor_mmf:.6g} A, "
                f"phi = {math.degrees(self.current_phase):.4f} deg",
            ]
        )

    __str__ = summary

    def plot(self, path: str | Path | None = None, *, ax: Any = None) -> tuple[Any, Any]:
        """Draw the MMF phasor triangle F1 + F2 = F_m (with ``path``: save it, PDF and PNG).

        Drawn by :func:`motorlink.reports.plotting.motor.plot_mmf_triangle`; returns ``(fig, ax)``.
        """
        from ..reports.plotting.motor import plot_mmf_triangle

        return plot_mmf_triangle(self, path, ax=ax)

    def to_frame(self):
        """The numbers as a one-column pandas DataFrame (quantity -> value)."""
        import pandas as pd

        rows = {
            "air_gap_flux_density [T]": self.air_gap_flux_density,
            "efficiency [-]": self.efficiency,
            "magnetising_mmf [A]": self.magnetising_mmf,
            "rated_torque [N m]": self.rated_torque,
            "power_factor [-]": self.power_factor,
            "stator_angle [rad]": self.stator_angle,
            "stator_mmf [A]": self.stator_mmf,
            "rotor_mmf [A]": self.rotor_mmf,
            "current_phase [rad]": self.current_phase,
        }
        return pd.DataFrame({"value": list(rows.values())}, index=list(rows))


def _check(problems: list[str], name: str, value: float, lo: float, hi: float, shown: str, lo_closed=False, hi_closed=False) -> None:
    ok = isinstance(value, (int, float)) and math.isfinite(value)
    if ok:
        ok = (lo <= value if lo_closed else lo < value) and (value <= hi if hi_closed else value < hi)
    if not ok:
        problems.append(f"{name} = {value!r}: must lie in {shown}")


def mmf_details(motor: MotorSpec, *, air_gap_flux_density: float = 0.7, efficiency: float = 0.75) -> MMFDetails:
    """The MMF estimate with all its intermediate numbers; see :func:`estimate_mmf`."""
    p = motor.problems("motor")
    _check(p, "air_gap_flux_density", air_gap_flux_density, 0.0, math.inf, "(0, inf) T")
    _check(p, "efficiency", efficiency, 0.0, 1.0, "(0, 1]", hi_closed=True)
    for f in ("rated_power", "rated_speed", "rated_voltage", "rated_current"):
        _check(p, f"motor.{f}", getattr(motor, f), 0.0, math.inf, "(0, inf) (SI units)")
    if p:
        raise DesignError(p, hint="the MMF estimate needs positive ratings and air-gap data")

    mu0 = motor.permeability
    sigma = motor.sigma
    f_m = air_gap_flux_density * sigma / mu0
    torque = motor.rated_power / motor.rated_speed
    pf = (motor.rated_power / efficiency) / (math.sqrt(3.0) * motor.rated_voltage * motor.rated_current)
    if not (0.0 < pf < 1.0):
        raise DesignError(
            f"power factor pf = (P_N/eta)/(sqrt3 V I) = {pf:.4g} from rated_power = {motor.rated_power!r} W, "
            f"efficiency = {efficiency!r}, rated_voltage = {motor.rated_voltage!r} V, rated_current = "
            f"{motor.rated_current!r} A: must lie in (0, 1)",
            hint="check the ratings (line voltage and line current of the three-phase supply) or the efficiency",
        )
    theta = math.pi / 2.0 - math.acos(pf)
    coeff = math.pi * motor.stator_inner_radius * motor.core_length * motor.permeance  # g1 = coeff F1m F2m sin φ
    f1 = torque / (coeff * f_m * pf)
    f2 = math.sqrt(max(f1 * f1 + f_m * f_m - 2.0 * f1 * f_m * math.cos(theta), 0.0))
    if not (f2 > 0.0 and math.isfinite(f1) and math.isfinite(f2)):
        raise DesignError(
            f"MMF estimate: rotor MMF F2m = {f2!r} A from F1m = {f1!r} A and F_m = {f_m!r} A: must be > 0",
            hint="change air_gap_flux_density or the ratings",
        )
    cos_phi = (f_m * f_m - f1 * f1 - f2 * f2) / (2.0 * f1 * f2)
    if abs(cos_phi) > 1.0 + 1e-12:
        raise DesignError(f"MMF estimate: cos(phi) = {cos_phi!r} outside [-1, 1]: the MMF triangle does not close")
    phi = math.acos(max(-1.0, min(1.0, cos_phi)))  # in [0, π]: sin φ >= 0, motoring
    return MMFDetails(
        motor=motor,
        air_gap_flux_density=float(air_gap_flux_density),
        efficiency=float(efficiency),
        magnetising_mmf=f_m,
        rated_torque=torque,
        power_factor=pf,
        stator_angle=theta,
        stator_mmf=f1,
        rotor_mmf=f2,
        current_phase=phi,
    )


def estimate_mmf(motor: MotorSpec, *, air_gap_flux_density: float = 0.7, efficiency: float = 0.75) -> MMFEstimate:
    """Estimate F1m, F2m [A-turns] and φ [rad] of Eq. (4) from the motor's ratings.

    Parameters
    ----------
    motor : MotorSpec
        Uses L01, D1, δ0, μ0, k_μ and the ratings P_N, Ω_N, V, I.
    air_gap_flux_density : float
        B_g [T] of the magnetising MMF F_m = B_g σ/μ0 (0.7 T: typical small induction motor).
    efficiency : float
        η, to get the electrical input P_N/η and the power factor.

    Returns
    -------
    MMFEstimate
        ``(stator_mmf, rotor_mmf, current_phase)`` such that g1 = π R1 L01 Λ0 F1m F2m sin φ
        (Eq. 23 at zero eccentricity) equals T_N = P_N/Ω_N and the resultant of F1 and F2
        at phase φ is F_m.

    Raises
    ------
    DesignError
        Non-positive ratings or air-gap data, efficiency outside (0, 1], or a power factor
        outside (0, 1).

    Examples
    --------
    >>> import math
    >>> f1, f2, phi = estimate_mmf(MotorSpec())
    >>> round(f1), round(f2), round(math.degrees(phi))
    (997, 897, 172)
    """
    return mmf_details(motor, air_gap_flux_density=air_gap_flux_density, efficiency=efficiency).estimate


def with_estimated_mmf(motor: MotorSpec, **kwargs: float) -> MotorSpec:
    """A copy of ``motor`` with stator_mmf, rotor_mmf and current_phase from :func:`estimate_mmf`."""
    f1, f2, phi = estimate_mmf(motor, **kwargs)
    return replace(motor, stator_mmf=f1, rotor_mmf=f2, current_phase=phi)


def electromagnetic_torque(motor: MotorSpec) -> float:
    """g1 = π R1 L01 Λ0 F1m F2m sin φ [N m], the constant torque of Eq. (23) at ε = 0."""
    return (
        math.pi
        * motor.stator_inner_radius
        * motor.core_length
        * motor.permeance
        * motor.stator_mmf
        * motor.rotor_mmf
        * math.sin(motor.current_phase)
    )


def rated_slip(motor: MotorSpec) -> float:
    """Rated slip s = (n_sync − n_N)/n_sync (0.04 for 1500/1440 rpm).

    n_sync = 60 f / p [rpm] (ω0 of Eq. 4), n_N the rated speed.

    Raises
    ------
    DesignError
        When the rated speed is not below the synchronous speed (s outside [0, 1)).
    """
    sync = motor.synchronous_speed
    s = (sync - motor.rated_speed) / sync
    if not (math.isfinite(s) and 0.0 <= s < 1.0):
        raise DesignError(
            f"motor.rated_speed = {motor.rated_speed * 30 / math.pi:.6g} rpm with synchronous speed "
            f"{sync * 30 / math.pi:.6g} rpm gives slip s = {s:.6g}: must lie in [0, 1)"
        )
    return s
