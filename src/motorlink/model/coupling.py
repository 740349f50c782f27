"""Electromechanical coupling and self-excitation (Eq. 21-34).

* The rotor equation J0 φ̈1 = T_e − T_Cu − T_r (Eq. 21) with the symbolic T_e
  (``torque_coefficients``: T_e = g1 + uᵀQ0u + uᵀQc u cos Ω0t + uᵀQs u sin Ω0t),
  T_Cu = s T_e (Eq. 25) and T_r = E2 I2 U6 (Eq. 26) → Eq. (28):
  φ̈1 = U_ε1ᵀU + UᵀK_ε1U + UᵀK_ε2U cos Ω0t + UᵀK_ε3U sin Ω0t, with
  (U_ε1)_6 = −E2I2/J0 and K_εj = (1 − s)/J0 · Q_j on the rotor block. The constant
  (1 − s) g1/J0 is dropped as in Eq. (27) (NOTES.md item 6: at steady speed it balances
  the mean load) and kept as :attr:`RotorCoupling.torque_constant`.
* The magnetic stiffness K01(t) = K11 + K12 cos Ω0t + K13 sin Ω0t (Eq. 33).
* The kinematic coefficients U_ω, U_ε of Eq. (30) for every DOF, the self-excitation
  inertia force Q = −M Ü_r (Eq. 29) and its Fourier series in kΩ1 (Eq. 31-32).
* The nonlinear equations of motion (Eq. 34; frozen or configuration-dependent) as a
  CasADi Function ``(t, U, dU) -> ddU``.

Hands to :mod:`motorlink.model.modal` the 24-space vectors and matrices it projects.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import DesignError
from .dofs import DofMap
from .kinematics import FourBar, loop_angles

if TYPE_CHECKING:
    from collections.abc import Callable
    from pathlib import Path

    import casadi as ca
    import pandas as pd
    from numpy.typing import ArrayLike

    from ..design.specs import Design, MotorSpec, ShaftSpec
    from ..symbolic.models import ElementModels
    from .assembly import Assembly


__all__ = [
    "RotorCoupling",
    "rotor_coupling",
    "kinematic_coefficients",
    "kinematic_coefficients_sx",
    "FourierForce",
    "fourier_series",
    "self_excitation_force",
    "equations_of_motion",
    "link_orientation",
    "shaft_polar_inertia",
]


@dataclass(frozen=True)
class RotorCoupling:
    """The rotor equation (Eq. 28) and the magnetic stiffness (Eq. 33) in global DOFs U.

    Attributes
    ----------
    J0 : rotor + shaft polar inertia [kg m²] (Eq. 21).
    U_eps1 : (n,) vector, the paper's printed (U_ε1)_6 = −E2I2/J0 (Eq. 28), kept for the report
        only: its sign is inconsistent with the elastic field and the rotor coupling is built
        exactly from the Lagrangian instead (:mod:`motorlink.model.rotor`).
    K_eps : (3, n, n): K_ε1, K_ε2, K_ε3 of Eq. (28) [1/(m² s²)].
    K1 : (3, n, n): K11, K12, K13 of Eq. (33) [N/m].
    torque_constant : (1 − s) g1/J0 [rad/s²], the constant dropped from Eq. (27).
    magnetic_frequency : Ω0 [rad/s].
    slip : s.
    crank_root_EI : E2 I2 [N m²].
    """

    J0: float
    U_eps1: np.ndarray
    K_eps: np.ndarray
    K1: np.ndarray
    torque_constant: float
    magnetic_frequency: float
    slip: float
    crank_root_EI: float

    def K01(self, t: float) -> np.ndarray:
        """K01(t) = K11 + K12 cos Ω0t + K13 sin Ω0t (Eq. 33)."""
        w = self.magnetic_frequency * t
        return self.K1[0] + self.K1[1] * math.cos(w) + self.K1[2] * math.sin(w)

    def crank_acceleration(self, t: float, U: np.ndarray) -> float:
        """φ̈1 of Eq. (28) for the elastic state U (without the dropped constant)."""
        w = self.magnetic_frequency * t
        U = np.asarray(U, float)
        return float(
            self.U_eps1 @ U
            + U @ self.K_eps[0] @ U
            + U @ self.K_eps[1] @ U * math.cos(w)
            + U @ self.K_eps[2] @ U * math.sin(w)
        )

    def __str__(self) -> str:
        return (
            f"RotorCoupling: J0 = {self.J0:.5g} kg m^2, (U_eps1)_crank-root = {self.U_eps1[self.U_eps1 != 0]} 1/s^2, "
            f"max |K_eps| = {np.abs(self.K_eps).max():.4g}, max |K11..13| = {np.abs(self.K1).max():.4g} N/m, "
            f"dropped torque constant (1-s)g1/J0 = {self.torque_constant:.4g} rad/s^2"
        )


def _motor_args(motor: MotorSpec) -> tuple[float, ...]:
    return (
        motor.stator_inner_radius,
        motor.core_length,
        motor.permeance,
        motor.sigma,
        motor.stator_mmf,
        motor.rotor_mmf,
        motor.current_phase,
    )


def shaft_polar_inertia(shaft: ShaftSpec) -> float:
    """ρ J_p l1 of the motor shaft [kg m²]."""
    return shaft.density * shaft.polar_moment * shaft.length


def rotor_coupling(design: Design, dofmap: DofMap, element_models: ElementModels, crank_EI: float) -> RotorCoupling:
    """Build :class:`RotorCoupling` for ``design`` (Eq. 21-28, 33).

    ``crank_EI`` is E2 I2 of the crank root (Eq. 26). Without the motor element the crank
    is driven by an ideal constant-speed drive, so every coupling term is zero.
    """
    n = dofmap.n
    motor = design.motor
    J0 = motor.rotor_inertia + shaft_polar_inertia(motor.shaft)
    s = motor.slip
    U_eps1 = np.zeros(n)
    if dofmap.motor is not None:
        # Without the motor (the paper's "linkage without the effect of the electromotor") the
        # crank is driven at constant speed by an ideal drive: no rotor equation, no feedback.
        U_eps1[dofmap.named["crank_root_curvature"]] = -crank_EI / J0
    K_eps = np.zeros((3, n, n))
    K1 = np.zeros((3, n, n))
    g1 = 0.0
    if dofmap.motor is not None:
        args = _motor_args(motor)
        g1_, Q0, Qc, Qs = element_models.motor.torque_coefficients(*args)
        g1 = float(g1_)
        iu = list(dofmap.motor[:2])
        for j, Q in enumerate((Q0, Qc, Qs)):
            K_eps[j][np.ix_(iu, iu)] = (1.0 - s) / J0 * np.array(Q)
        parts = element_models.motor.magnetic_stiffness_parts(*args)
        im = list(dofmap.motor)
        for j, Kp in enumerate(parts):
            K1[j][np.ix_(im, im)] = np.array(Kp)
    return RotorCoupling(
        J0=J0,
        U_eps1=U_eps1,
        K_eps=K_eps,
        K1=K1,
        torque_constant=(1.0 - s) * g1 / J0,
        magnetic_frequency=design.magnetic_frequency,
        slip=s,
        crank_root_EI=crank_EI,
    )


# -- kinematic coefficients (Eq. 30) --------------------------------------------------
def kinematic_coefficients(fourbar: FourBar, dofmap: DofMap, thetas: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """U_ω and U_ε of Eq. (30) at the crank angles ``thetas``: arrays (n_angles, n).

    Nodal translations: the node's rigid acceleration in X, Y (P'' and P' of the point
    with respect to the crank angle); slopes: the link's angular acceleration (ψ'', ψ');
    curvatures and rotor displacements: 0; shaft torsion: the shaft's angular
    acceleration (0, 1).
    """
    th = np.atleast_1d(np.asarray(thetas, float))
    n = dofmap.n
    Uw = np.zeros((th.size, n))
    Ue = np.zeros((th.size, n))
    rates = fourbar.link_rates(th)
    cache: dict[tuple[str, float], tuple[np.ndarray, np.ndarray]] = {}
    for i, d in enumerate(dofmap.dofs):
        if d.kind == "torsion":
            Ue[:, i] = 1.0
        elif d.kind == "slope":
            dpsi, ddpsi = rates[d.link]
            Uw[:, i], Ue[:, i] = ddpsi, dpsi
        elif d.kind in ("x", "y"):
            key = (d.link, d.s)
            if key not in cache:
                _, dP, ddP = fourbar.point_kinematics(th, d.link, d.s)
                cache[key] = (dP, ddP)
            dP, ddP = cache[key]
            c = 0 if d.kind == "x" else 1
            Uw[:, i], Ue[:, i] = ddP[:, c], dP[:, c]
    return Uw, Ue


def link_orientation(fourbar: FourBar) -> Callable[[str, ca.SX], ca.SX]:
    """``orientation(link, theta)``: the element axis angle of each link (CasADi)."""

    def orientation(link: str, theta: ca.SX) -> ca.SX:
        """Axis angle of the elements of ``link`` at crank angle ``theta``."""
        t3, t4 = loop_angles(theta, *fourbar.lengths, branch=fourbar.branch)
        if link == "crank":
            return theta
        if link == "coupler":
            return t3
        if link == "rocker":
            return t4 + math.pi  # element direction B → O4
        raise ValueError(f"link = {link!r}")

    return orientation


def kinematic_coefficients_sx(fourbar: FourBar, dofmap: DofMap, theta: ca.SX) -> tuple[ca.SX, ca.SX]:
    """U_ω(θ), U_ε(θ) as CasADi SX expressions of the SX crank angle ``theta``, by
    automatic differentiation of the loop-closure positions (second method beside the
    closed-form :func:`kinematic_coefficients`)."""
    import casadi as ca

    a, b, c, d = fourbar.lengths
    t3, t4 = loop_angles(theta, a, b, c, d, branch=fourbar.branch)
    ang = {"crank": theta, "coupler": t3, "rocker": t4}
    n = dofmap.n
    pos = []
    for dof in dofmap.dofs:
        if dof.kind == "slope":
            pos.append(ang[dof.link])
        elif dof.kind in ("x", "y"):
            if dof.link == "crank":
                P = (dof.s * a * ca.cos(theta), dof.s * a * ca.sin(theta))
            elif dof.link == "coupler":
                P = (a * ca.cos(theta) + dof.s * b * ca.cos(t3), a * ca.sin(theta) + dof.s * b * ca.sin(t3))
            else:
                r = (1.0 - dof.s) * c
                P = (d + r * ca.cos(t4), r * ca.sin(t4))
            pos.append(P[0] if dof.kind == "x" else P[1])
        elif dof.kind == "torsion":
            pos.append(theta)
        else:
            pos.append(ca.SX(0.0))
    pos = ca.vertcat(*pos)
    Ue = ca.jacobian(pos, theta)
    Uw = ca.jacobian(Ue, theta)
    for i, dof in enumerate(dofmap.dofs):  # torsion: φ̈ only (no φ̇² term)
        if dof.kind == "torsion":
            Uw[i] = 0.0
    return ca.reshape(Uw, n, 1), ca.reshape(Ue, n, 1)


# -- Fourier series of the self-excitation force (Eq. 31-32) ---------------------------
def fourier_series(samples: np.ndarray, terms: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Real Fourier series of periodic samples over one cycle.

    ``samples`` (n_samples, n) at θ_j = 2πj/n_samples. Returns ``(mean, amplitude,
    phase)`` with amplitude, phase of shape (terms, n) such that
    F(θ) ≈ mean + Σ_k amplitude_k cos(kθ + phase_k), k = 1..terms (Eq. 32).
    """
    x = np.asarray(samples, float)
    ns = x.shape[0]
    if terms >= ns // 2:
        raise DesignError(f"options.fourier_terms = {terms}: must be < n_samples/2 = {ns // 2}; use more samples")
    c = np.fft.rfft(x, axis=0) / ns
    mean = c[0].real
    ck = c[1 : terms + 1]
    return mean, 2.0 * np.abs(ck), np.angle(ck)


@dataclass(frozen=True)
class FourierForce:
    """The self-excitation inertia force Q = −M Ü_r at constant crank speed Ω1 as the
    Fourier series of Eq. (32): (F_Dk)_i = F_Dki cos(kΩ1t + φ_ki), plus its mean
    (the k = 0 term, a static load the paper's sum from k = 1 leaves out).

    The crank angle is θ2 = θ0 + Ω1 t.
    """

    crank_speed: float
    theta0: float
    mean: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    labels: tuple[str, ...] = field(default=())
    rms_residual: float = float("nan")
    rms_force: float = float("nan")

    @property
    def terms(self) -> int:
        """N, the number of harmonics kept."""
        return self.amplitude.shape[0]

    @property
    def complex_amplitude(self) -> np.ndarray:
        """C_k = F_Dk e^{iφ_k}: F_Dk(t) = Re(C_k e^{ikΩ1t})."""
        return self.amplitude * np.exp(1j * self.phase)

    def evaluate(self, t: ArrayLike, *, include_mean: bool = True) -> np.ndarray:
        """The series at times t: shape t.shape + (n,)."""
        t = np.asarray(t, float)
        k = np.arange(1, self.terms + 1)
        arg = k[:, None] * self.crank_speed * t.reshape(-1)[None, :]  # (N, nt)
        out = np.einsum("kn,kt->tn", self.amplitude * np.cos(self.phase), np.cos(arg)) - np.einsum(
            "kn,kt->tn", self.amplitude * np.sin(self.phase), np.sin(arg)
        )
        if include_mean:
            out = out + self.mean[None, :]
        return out.reshape(t.shape + (self.mean.size,))

    def casadi(self, t: ca.SX) -> ca.SX:
        """The series (without the mean) as a CasADi expression of the symbolic time ``t``."""
        import casadi as ca

        arg = ca.DM(np.arange(1, self.terms + 1)) * self.crank_speed * t
        return ca.mtimes(ca.DM((self.amplitude * np.cos(self.phase)).T), ca.cos(arg)) - ca.mtimes(
            ca.DM((self.amplitude * np.sin(self.phase)).T), ca.sin(arg))

    def to_frame(self) -> pd.DataFrame:
        """Long table: k, DOF, amplitude [N or N m], phase [rad]."""
        import pandas as pd

        rows = []
        labels = self.labels or tuple(f"U{i + 1}" for i in range(self.mean.size))
        for i, lb in enumerate(labels):
            rows.append({"k": 0, "dof": lb, "amplitude": self.mean[i], "phase": 0.0})
            for k in range(self.terms):
                rows.append({"k": k + 1, "dof": lb, "amplitude": self.amplitude[k, i], "phase": self.phase[k, i]})
        return pd.DataFrame(rows)

    def plot(self, path: str | Path | None = None, *, dofs: int = 4) -> Any:
        """Amplitude spectra F_Dk of the ``dofs`` most loaded DOFs against k Ω1."""
        from ..reports.plotting.frequencies import plot_force_spectrum

        return plot_force_spectrum(self, path, dofs=dofs)

    def __str__(self) -> str:
        top = np.argsort(-self.amplitude.max(axis=0))[:3]
        labels = self.labels or tuple(f"U{i + 1}" for i in range(self.mean.size))
        big = ", ".join(f"{labels[i]} {self.amplitude[:, i].max():.3g}" for i in top)
        return (
            f"FourierForce: N = {self.terms} harmonics of {self.crank_speed / (2 * math.pi):.3f} Hz; largest "
            f"amplitudes {big}; rms truncation residual {self.rms_residual:.3g} of rms force {self.rms_force:.3g}"
        )


def self_excitation_force(
    mass_at: Any, fourbar: FourBar, dofmap: DofMap, crank_speed: float, terms: int, *, samples: int = 256,
    theta0: float = 0.0,
) -> FourierForce:
    """Fourier series (Eq. 31-32) of Q(θ2) = −M(θ2) U_ω(θ2) Ω1² (Eq. 29-30, φ̈1 = 0).

    ``mass_at(thetas)`` returns the global mass matrices (n_angles, n, n) (U-space).
    """
    samples = max(samples, 4 * terms + 4)
    th = theta0 + 2 * np.pi * np.arange(samples) / samples
    M = mass_at(th)
    Uw, _ = kinematic_coefficients(fourbar, dofmap, th)
    Q = -np.einsum("aij,aj->ai", M, Uw) * crank_speed**2
    mean, amp, ph = fourier_series(Q, terms)
    # truncation residual on the same samples
    k = np.arange(1, terms + 1)
    phi = 2 * np.pi * np.arange(samples) / samples
    rec = mean[None, :] + np.einsum("kn,ka->an", amp * np.cos(ph), np.cos(np.outer(k, phi))) - np.einsum(
        "kn,ka->an", amp * np.sin(ph), np.sin(np.outer(k, phi))
    )
    resid = float(np.sqrt(np.mean((rec - Q) ** 2)))
    return FourierForce(
        crank_speed, theta0, mean, amp, ph, dofmap.labels, resid, float(np.sqrt(np.mean(Q**2)))
    )


# -- Eq. (34) as a CasADi Function -----------------------------------------------------
def equations_of_motion(
    *,
    dofmap: DofMap,
    coupling: RotorCoupling,
    damping: np.ndarray,
    kind: str,
    M: np.ndarray | None = None,
    K: np.ndarray | None = None,
    U_eps: np.ndarray | None = None,
    force: FourierForce | None = None,
    assembly: Assembly | None = None,
    p: np.ndarray | None = None,
    fourbar: FourBar | None = None,
    crank_speed: float = 0.0,
    theta0: float = 0.0,
    include_mean_force: bool = False,
) -> Any:
    """Eq. (34) for the IDEAL constant-speed drive as a CasADi Function ``(t, U, dU) -> ddU``.

    The crank turns at exactly Ω1 (θ̈ = 0), so the rotor equation exerts nothing on the
    linkage: the paper's −MU_ε φ̈1 with φ̈1 of Eq. (28) is not applied (its printed sign is
    wrong, and the finite rotor inertia belongs in the O(1) operator: the coupled equations
    are :func:`motorlink.model.coupled_motion.coupled_equations_of_motion`). ``U_eps``
    is accepted for the frozen case but no longer used.

    ``kind="frozen"``: M, K, U_ε constant (the matrices at one angle, or averaged), the
    self-excitation force as its Fourier series (``force``);
    ``kind="configuration"``: M(θ2), K(θ2), U_ω(θ2), U_ε(θ2) at θ2 = θ0 + Ω1 t from the
    assembled Function (NOTES.md item 18).

    Both: −K01(t) U (Eq. 33), −C U̇ with C given in
    q-coordinates (``damping``, n_q × n_q).  The system is solved in the independent
    coordinates q (U = T q, q = T⁺U) and ddU = T q̈ is returned.
    """
    import casadi as ca

    if kind not in ("frozen", "configuration"):
        raise ValueError(f"kind = {kind!r}: must be 'frozen' or 'configuration'")
    sym = ca.SX if kind == "frozen" else ca.MX  # MX: a linear solve per call instead of a symbolic inverse
    t = sym.sym("t")
    U = sym.sym("U", dofmap.n)
    dU = sym.sym("dU", dofmap.n)
    T = ca.DM(dofmap.T)
    Tp = ca.DM(np.linalg.pinv(dofmap.T))
    q, dq = Tp @ U, Tp @ dU
    Ufull = T @ q
    w0 = coupling.magnetic_frequency * t
    K01 = ca.DM(coupling.K1[0]) + ca.DM(coupling.K1[1]) * ca.cos(w0) + ca.DM(coupling.K1[2]) * ca.sin(w0)
    if kind == "frozen":
        if M is None or K is None or force is None:
            raise ValueError("kind='frozen' needs M, K (U-space) and force")
        Mx, Kx = ca.DM(M), ca.DM(K)
        Fd = force.casadi(t)
        if include_mean_force:
            Fd = Fd + ca.DM(force.mean)
        rhs = Fd
    elif kind == "configuration":
        if assembly is None or p is None or fourbar is None:
            raise ValueError("kind='configuration' needs assembly, p and fourbar")
        theta = theta0 + crank_speed * t
        Mx, Kx = assembly.MK(theta, ca.DM(p))
        th = ca.SX.sym("th")
        Uw_sx, _ = kinematic_coefficients_sx(fourbar, dofmap, th)
        Uw = ca.Function("kin", [th], [Uw_sx])(theta)
        rhs = -Mx @ Uw * crank_speed**2
    rhs = rhs - Kx @ Ufull - K01 @ Ufull
    rq = T.T @ rhs - ca.DM(damping) @ dq
    if kind == "frozen":
        ddq = ca.DM(np.linalg.inv(dofmap.T.T @ np.asarray(M) @ dofmap.T)) @ rq
    else:
        ddq = ca.solve(T.T @ Mx @ T, rq, "lapackqr", {})
    return ca.Function(f"eq34_{kind}", [t, U, dU], [T @ ddq], ["t", "U", "dU"], ["ddU"])
