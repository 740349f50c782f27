"""The rotor angle as a coordinate: the coupled rotor–linkage operator (Eq. 21, 29-31 from
the Lagrangian) and the motor's torque–speed characteristic.

Why
---
The paper couples the rotor through Eq. (28), φ̈1 = U_ε1ᵀU + …, with (U_ε1)₆ = −E₂I₂/J₀, and
substitutes it into the inertia force −M U_ε φ̈1 (Eq. 31) as an O(ε) term. Derived from the
Lagrangian of the rigid rotation θ of the mechanism plus the elastic field U (measured from the
rigid configuration, as U_r of Eq. 30), the kinetic energy is

    T = ½ J₀ θ̇² + θ̇ bᵀU̇ + ½ (U̇ + U_ε θ̇)ᵀ M (U̇ + U_ε θ̇)        (U_ε: linkage part)

(J₀ = J₁₀ + ρJ_p l₁: rotor and the whole shaft as a rigid body, Eq. 21; b = ρJ_p ∫ φ_k dx the
exact cross term of the shaft's twist field, whose rigid part is not in the span of the motor
element's torsion shape functions), and V = ½ UᵀKU does not depend on θ. Lagrange's equations,
linearised about steady rotation θ̇ = Ω1, give the symmetric coupled operator

    [ M        m ] [Ü]   [K  0] [U]   [ −M U_ω Ω1²      ]
    [ mᵀ       J ] [θ̈] + [0  0] [θ] = [ −U_εᵀ M U_ω Ω1² + T_e … ],   m = M U_ε + b,  J = J₀ + U_εᵀ M U_ε

(in the independent coordinates q, m → Tᵀm). Substituting θ̈ from the second row into the
first gives J₀θ̈ = T_e + (elastic moment of the shaft on the rotor): the elastic restoring force
does virtual work on the rigid rotation. The printed sign of (U_ε1)₆ lowers ω1 and destabilises
the operator for small J₀ (docs/assumptions.md, "Eq. 27-31: the rotor coupling"). The reflected
inertia U_εᵀMU_ε is 9-37 % of J₀ over the 1-links cycle: not an O(ε) term.

Reduced form used here (exact, not an approximation): the rigid mode is (U, θ) = (0, 1)/√J with
ω = 0; every elastic mode is mass-orthogonal to it, ψ_θ = −mᵀφ/J, and φ solves
K φ = ω² (M − m mᵀ/J) φ (the Schur complement of the coupled mass). By interlacing (one
constraint, θ fixed, released) every elastic frequency lies at or above the ideal-drive one.

The torque–speed characteristic (Kloss curve from the ratings, :func:`kloss_characteristic`)
adds the electromechanical damping c_e = −dT_e/dθ̇ on the rotor angle rate: the rigid mode's
speed perturbations decay at the rate c_e/J, and a mean load torque T_L gives the steady
slip change ΔS = T_L/(dT/ds) instead of a drift.

Hands :class:`CoupledOperator` (modes and modal quantities on the coupled modes) to
:mod:`motorlink.model.modal` and :mod:`motorlink.model.system`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import DesignError
from .modal import generalized_modes

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..design.specs import MotorSpec
    from .dofs import DofMap


__all__ = [
    "KlossCharacteristic",
    "kloss_characteristic",
    "shaft_twist_coupling",
    "rotor_kinematic_vector",
    "CoupledOperator",
    "coupled_operator",
    "coupled_modes",
]


# ----------------------------------------------------------------- torque-speed curve
@dataclass(frozen=True)
class KlossCharacteristic:
    """The induction motor's torque–speed curve T(s) = 2 T_b / (s/s_b + s_b/s) (Kloss)
    fitted to the ratings, linearised at the operating slip.

    Attributes
    ----------
    rated_torque : T_n = P_n/ω_n [N m].   rated_slip : s_n = 1 − ω_n/ω_sync.
    breakdown_torque : T_b = λ T_n [N m].   breakdown_slip : s_b = s_n (λ + √(λ² − 1)).
    operating_slip : s (design.motor.slip).   operating_torque : T(s) [N m].
    torque_slope : dT/ds at s [N m].
    synchronous_speed : ω_sync [rad/s] (mechanical).
    damping : c_e = (dT/ds)/ω_sync [N m s/rad], the electromechanical damping on θ̇.
    rotor_time_constant : τ' = 1/(s_b ω_el) [s] (ω_el = 2πf): the lag of the torque behind a
        slip change. The breakdown slip of the equivalent circuit is s_b = R_r'/X_σ, so
        τ' = X_σ/(ω_el R_r'); a speed oscillation at ω meets the torque
        δT = −c_e δθ̇/(1 + jωτ'): the damping falls as c_e/(1 + ω²τ'²) above 1/τ'.
    """

    rated_torque: float
    rated_slip: float
    breakdown_torque: float
    breakdown_slip: float
    operating_slip: float
    operating_torque: float
    torque_slope: float
    synchronous_speed: float
    damping: float
    rotor_time_constant: float

    def dynamic_damping(self, omega: ArrayLike) -> float | np.ndarray:
        """The in-phase part of the torque response at the oscillation frequency ω [rad/s]:
        c(ω) = c_e/(1 + ω²τ'²) [N m s/rad] (c(0) = c_e, the rigid mode's)."""
        w = np.asarray(omega, float)
        return self.damping / (1.0 + (w * self.rotor_time_constant) ** 2)

    def torque(self, slip: ArrayLike) -> float | np.ndarray:
        """T(s) [N m] of the Kloss curve."""
        s = np.asarray(slip, float)
        return 2.0 * self.breakdown_torque / (s / self.breakdown_slip + self.breakdown_slip / s)

    def slip_under_load(self, load_torque: float) -> float:
        """The steady slip at which T(s) = ``load_torque`` on the stable branch (s < s_b)."""
        if not (0.0 <= load_torque < self.breakdown_torque):
            raise DesignError(f"load torque {load_torque:.4g} N m: must lie in [0, T_b = {self.breakdown_torque:.4g}) "
                              "(beyond the breakdown torque the motor stalls)")
        if load_torque == 0.0:
            return 0.0
        r = self.breakdown_torque / load_torque
        return self.breakdown_slip * (r - math.sqrt(r * r - 1.0))

    def __str__(self) -> str:
        return (f"Kloss curve: T_n = {self.rated_torque:.4g} N m at s_n = {self.rated_slip:.4f}, T_b = "
                f"{self.breakdown_torque:.4g} N m at s_b = {self.breakdown_slip:.4f}; at s = {self.operating_slip:.4f}: "
                f"dT/ds = {self.torque_slope:.4g} N m, c_e = {self.damping:.4g} N m s/rad, "
                f"tau' = {self.rotor_time_constant * 1e3:.3g} ms")


def kloss_characteristic(motor: MotorSpec) -> KlossCharacteristic:
    """:class:`KlossCharacteristic` of ``motor`` (a :class:`~motorlink.design.specs.MotorSpec`).

    T_n = P_n/ω_n, s_n = 1 − ω_n/ω_sync (ω_sync = 2πf/p), λ = ``breakdown_torque_ratio``;
    Kloss: T/T_b = 2/(s/s_b + s_b/s) through (s_n, T_n) on the stable branch gives
    s_b = s_n (λ + √(λ² − 1)). dT/ds = 2T_b (1/s_b − s_b/s²)/(s/s_b + s_b/s)² ... with the sign
    that makes the torque fall as the speed rises: c_e = (dT/ds)/ω_sync.
    """
    w_sync = 2.0 * math.pi * motor.supply_frequency / motor.pole_pairs
    s_n = 1.0 - motor.rated_speed / w_sync
    if not (0.0 < s_n < 1.0):
        raise DesignError(
            f"motor.rated_speed = {motor.rated_speed * 30 / math.pi:.1f} rpm: must lie below the synchronous speed "
            f"{w_sync * 30 / math.pi:.1f} rpm (60 f/p) for an induction motor (rated slip in (0, 1))")
    lam = float(motor.breakdown_torque_ratio)
    if not lam > 1.0:
        raise DesignError(f"motor.breakdown_torque_ratio = {lam!r}: must be > 1")
    Tn = motor.rated_power / motor.rated_speed
    Tb = lam * Tn
    sb = s_n * (lam + math.sqrt(lam * lam - 1.0))
    s = float(motor.slip)
    if s <= 0.0:
        # no slip: the curve's slope at s = 0 (T ≈ 2 T_b s/s_b)
        slope, T = 2.0 * Tb / sb, 0.0
    else:
        D = s / sb + sb / s
        T = 2.0 * Tb / D
        slope = -2.0 * Tb * (1.0 / sb - sb / (s * s)) / (D * D)
    tau = 1.0 / (sb * 2.0 * math.pi * motor.supply_frequency)
    return KlossCharacteristic(Tn, s_n, Tb, sb, s, T, slope, w_sync, slope / w_sync, tau)


# ----------------------------------------------------------------- coupling vectors
def shaft_twist_coupling(motor: MotorSpec, dofmap: DofMap) -> np.ndarray:
    """b (n,): the cross term θ̇ bᵀU̇ of the shaft's kinetic energy ½ρJ_p∫(θ̇ + v̇)² dx.

    With the Appendix torsion shape functions (φ3 = 1 − e12 on segment 2 and e13 on segment 3,
    φ4 = 1 − e13 on segment 3, both zero on segment 1 and at the rotor): b3 = ρJ_p (l12 + l13)/2,
    b4 = ρJ_p l13/2 (∫ of a linear hat). Zero without the motor element.
    """
    b = np.zeros(dofmap.n)
    if dofmap.motor is None:
        return b
    sh = motor.shaft
    J1 = sh.density * sh.polar_moment
    i3, i4 = dofmap.motor[2], dofmap.motor[3]
    b[i3] = J1 * (sh.l12 + sh.l13) / 2.0
    b[i4] = J1 * sh.l13 / 2.0
    return b


def rotor_kinematic_vector(U_eps: np.ndarray, dofmap: DofMap) -> np.ndarray:
    """U_ε restricted to the linkage: the motor element's torsion entries (measured from the
    rotor angle, so with no rigid part of their own) set to zero. Works on (n,) or (a, n)."""
    Ue = np.array(U_eps, float, copy=True)
    if dofmap.motor is not None:
        Ue[..., list(dofmap.motor)] = 0.0
    return Ue


# ----------------------------------------------------------------- the operator
@dataclass(frozen=True)
class CoupledOperator:
    """The coupled linear operator of rotor + linkage at one (or each of many) crank angles.

    Attributes (leading axis ``a`` over crank angles when built for many)
    ----------
    Mq, Kq : (…, n_q, n_q) linkage + motor element mass and stiffness, independent coordinates.
    m : (…, n_q) the coupling vector Tᵀ(M U_ε + b).
    J : (…,) J₀ + U_εᵀ M U_ε, the rigid-rotation inertia [kg m²].
    J0 : J₀ (rotor and shaft) [kg m²].
    c_e : electromechanical damping on θ̇ [N m s/rad] (quasi-static, ω → 0).
    tau : the torque lag τ' [s] (c(ω) = c_e/(1 + ω²τ'²)).
    """

    Mq: np.ndarray
    Kq: np.ndarray
    m: np.ndarray
    J: np.ndarray
    J0: float
    c_e: float
    tau: float = 0.0

    @property
    def reflected_inertia(self) -> np.ndarray:
        """U_εᵀ M U_ε [kg m²], the linkage inertia seen by the rotor."""
        return self.J - self.J0

    @property
    def reduced_mass(self) -> np.ndarray:
        """M − m mᵀ/J: the mass of the elastic modes with the rigid rotation released."""
        return self.Mq - self.m[..., :, None] * self.m[..., None, :] / self.J[..., None, None]

    def full_mass(self) -> np.ndarray:
        """The symmetric coupled mass [[M, m], [mᵀ, J]] (…, n_q + 1, n_q + 1)."""
        n = self.Mq.shape[-1]
        out = np.zeros(self.Mq.shape[:-2] + (n + 1, n + 1))
        out[..., :n, :n] = self.Mq
        out[..., :n, n] = self.m
        out[..., n, :n] = self.m
        out[..., n, n] = self.J
        return out

    def full_stiffness(self) -> np.ndarray:
        """[[K, 0], [0, 0]] (…, n_q + 1, n_q + 1)."""
        n = self.Kq.shape[-1]
        out = np.zeros(self.Kq.shape[:-2] + (n + 1, n + 1))
        out[..., :n, :n] = self.Kq
        return out

    @property
    def rigid_decay_rate(self) -> np.ndarray:
        """c_e/J [1/s]: speed perturbations of the rigid rotation decay as exp(−c_e t/J)."""
        return self.c_e / self.J


def coupled_operator(M: np.ndarray, K: np.ndarray, T: np.ndarray, U_eps: np.ndarray, dofmap: DofMap, *,
                     J0: float, b: np.ndarray, c_e: float, tau: float = 0.0) -> CoupledOperator:
    """:class:`CoupledOperator` from U-space M, K (…, n, n) and U_ε (…, n) (one or many angles)."""
    if not (J0 > 0 and math.isfinite(J0)):
        raise DesignError(f"J0 = {J0!r} kg m^2: the rotor and shaft inertia must be finite and > 0")
    Ue = rotor_kinematic_vector(U_eps, dofmap)
    MUe = np.einsum("...ij,...j->...i", M, Ue)
    mU = MUe + b
    J = J0 + np.einsum("...i,...i->...", Ue, MUe)
    Mq = T.T @ M @ T  # (batched matmul; a three-operand einsum is ~20x slower here)
    Kq = T.T @ K @ T
    return CoupledOperator(Mq, Kq, mU @ T, np.asarray(J, float), float(J0), float(c_e), float(tau))


def coupled_modes(op: CoupledOperator, count: int | None = None, *, vectors: bool = True
                  ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """Elastic modes of the coupled operator.

    Returns
    -------
    omega : (…, count) [rad/s], ascending.
    phi : (…, n_q, count) linkage parts, normalised so that the coupled modes ψ = (φ, ψ_θ)
        satisfy ψᵀ [[M, m], [mᵀ, J]] ψ = I (None without ``vectors``).
    psi_theta : (…, count) their rotor-angle parts ψ_θ = −mᵀφ/J.
    """
    omega, phi = generalized_modes(op.reduced_mass, op.Kq, count, vectors=vectors)
    if phi is None:
        return omega, None, None
    psi = -np.einsum("...i,...ir->...r", op.m, phi) / op.J[..., None]
    return omega, phi, psi
