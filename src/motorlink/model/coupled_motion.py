"""Eq. (34) with the rotor angle as a state: the full nonlinear equations of rotor + linkage.

The coupled form of :mod:`motorlink.model.rotor` written out for time integration. The state
is ``x = [q, δ, q̇, δ̇, T_d]``: the independent elastic coordinates q (U = T q), the rotor angle
θ = θ0 + Ω1 t + δ measured from steady rotation, and the dynamic electromechanical torque T_d
(first-order lag of the Kloss linearisation, T_d' = (−c_e δ̇ − T_d)/τ'). The equations are

    [ M   m ] [q̈]   [C q̇ + (K + K01(t)) q]   [ Tᵀ F_U            ]
    [ mᵀ  J ] [δ̈] + [          0          ] = [ F_θ + T_d + T_m(t, U) ]

with (``kind="frozen"``) M, K, m, J at θ0 and the inertia loads F_U = −MU_ωΩ1²,
F_θ = −U_εᵀMU_ωΩ1² as their Fourier series in kΩ1 (Eq. 31-32), or (``kind="configuration"``)
M(θ), K(θ), U_ω(θ), U_ε(θ) at the actual rotor angle θ and the loads −MU_ωθ̇², −U_εᵀMU_ωθ̇².
T_m = J₀ Uᵀ(K_ε1 + K_ε2 cos Ω0t + K_ε3 sin Ω0t)U is the U-quadratic electromagnetic torque of
Eq. (23)/(28) and K01(t) the magnetic stiffness (Eq. 33). C is the structural damping of the
coupled elastic modes (``damping_kind`` modal: C = M_cΨ diag(2ξω)ΨᵀM_c; stiffness: βK).

Hands a CasADi Function ``(t, x) -> xdot`` to :mod:`motorlink.analysis.design_response`.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from ..errors import DesignError
from .coupling import FourierForce, RotorCoupling, kinematic_coefficients_sx
from .kinematics import FourBar
from .rotor import CoupledOperator, coupled_modes

if TYPE_CHECKING:
    from .assembly import Assembly
    from .dofs import DofMap


__all__ = ["coupled_damping", "coupled_equations_of_motion", "state_size"]


def state_size(n_q: int) -> int:
    """Length of the state ``[q, δ, q̇, δ̇, T_d]``."""
    return 2 * (n_q + 1) + 1


def coupled_damping(op: CoupledOperator, kind: str, ratio: float) -> np.ndarray:
    """Structural damping (n_q + 1, n_q + 1) of the coupled elastic modes (none on the rigid one)."""
    w, phi, psi = coupled_modes(op)
    n = op.Mq.shape[-1]
    if kind == "stiffness":
        C = np.zeros((n + 1, n + 1))
        C[:n, :n] = 2.0 * ratio / w[0] * op.Kq
        return C
    if kind == "modal":
        Psi = np.vstack([phi, psi[None, :]])
        MP = op.full_mass() @ Psi
        return MP @ np.diag(2.0 * ratio * w) @ MP.T
    raise DesignError(f"options.damping_kind = {kind!r}: must be 'modal' or 'stiffness'")


def coupled_equations_of_motion(
    *,
    dofmap: DofMap,
    coupling: RotorCoupling,
    damping: np.ndarray,
    c_e: float,
    tau: float,
    kind: str,
    op: CoupledOperator | None = None,
    force: FourierForce | None = None,
    rotor_torque: FourierForce | None = None,
    b: np.ndarray | None = None,
    assembly: Assembly | None = None,
    p: np.ndarray | None = None,
    fourbar: FourBar | None = None,
    crank_speed: float = 0.0,
    theta0: float = 0.0,
    include_mean_force: bool = False,
    magnetic: dict | None = None,
) -> Any:
    """The coupled Eq. (34) as a CasADi Function ``(t, x) -> xdot`` (module docstring).

    ``magnetic`` (eccentricity or unbalance, :mod:`motorlink.model.magnetic_path`): a dict with
    the symbolic ``force`` and ``torque`` Functions of the motor element, their ``args``,
    ``omega0``, ``slip``, the ``motor`` spec and ``g1``; then the air-gap force and torque are
    evaluated exactly at E = E0(θ) + (U1, U2) (any order of the series) instead of the
    linear K01(t)U and the quadratic UᵀK_εU, and the unbalance m_u r_u θ̇² acts on U1, U2.

    ``damping`` is the structural C (n_q + 1 square, :func:`coupled_damping`); ``tau`` = 0
    makes the electromechanical torque instantaneous (T_d = −c_e δ̇ algebraically).
    """
    if kind not in ("frozen", "configuration"):
        raise ValueError(f"kind = {kind!r}: must be 'frozen' or 'configuration'")
    T = np.asarray(dofmap.T)
    n, nq = T.shape
    sym = ca.SX if kind == "frozen" else ca.MX
    t = sym.sym("t")
    x = sym.sym("x", state_size(nq))
    q, dl = x[:nq], x[nq]
    dq, ddl = x[nq + 1: 2 * nq + 1], x[2 * nq + 1]
    Td = x[2 * nq + 2]
    TD = ca.DM(T)
    U = TD @ q
    w0 = coupling.magnetic_frequency * t
    quad = lambda A: ca.dot(U, ca.DM(A) @ U)  # noqa: E731
    Tm = coupling.J0 * (quad(coupling.K_eps[0]) + quad(coupling.K_eps[1]) * ca.cos(w0)
                        + quad(coupling.K_eps[2]) * ca.sin(w0))
    K01 = ca.DM(coupling.K1[0]) + ca.DM(coupling.K1[1]) * ca.cos(w0) + ca.DM(coupling.K1[2]) * ca.sin(w0)
    F_air = None
    if magnetic is not None:
        F_air, Tm = _air_gap_terms(magnetic, sym, t, U, dofmap, n, theta0 + crank_speed * t + dl, crank_speed + ddl)
        K01 = ca.DM.zeros(n, n)  # the air-gap force is in F_air
    if kind == "frozen":
        Mc, Kq, FU, Fth = _frozen_terms(op, force, rotor_torque, t, include_mean_force)
    else:
        Mc, Kq, FU, Fth = _configuration_terms(assembly, p, fourbar, b, dofmap, coupling, TD,
                                               theta0 + crank_speed * t + dl, crank_speed + ddl)
    rhs_q = TD.T @ (FU - K01 @ U + (F_air if F_air is not None else 0)) - Kq @ q
    Te = Td if tau > 0 else -c_e * ddl
    rhs = ca.vertcat(rhs_q, Fth + Te + Tm) - ca.DM(damping) @ ca.vertcat(dq, ddl)
    if kind == "frozen":
        acc = ca.DM(np.linalg.inv(np.asarray(op.full_mass()))) @ rhs
    else:
        acc = ca.solve(Mc, rhs, "lapackqr", {})
    dTd = (-c_e * ddl - Td) / tau if tau > 0 else -Td * 0.0
    xdot = ca.vertcat(dq, ddl, acc, dTd)
    return ca.Function(f"eq34_coupled_{kind}", [t, x], [xdot], ["t", "x"], ["xdot"])


def _air_gap_terms(magnetic: dict, sym: type, t: ca.SX, U: ca.SX, dofmap: DofMap, n: int, th_r: ca.SX,
                   rate: ca.SX) -> tuple[ca.SX, ca.SX]:
    """The air-gap force on U1, U2 and torque of the motor element evaluated exactly at
    E = E0(θ) + (U1, U2), with the unbalance m_u r_u θ̇² (Eq. 34 with ``magnetic``)."""
    mot = magnetic["motor"]
    e = mot.eccentricity
    i1, i2 = dofmap.motor[0], dofmap.motor[1]
    Ex = e.static * np.cos(e.static_angle) + e.dynamic * ca.cos(th_r + e.dynamic_angle) + U[i1]
    Ey = e.static * np.sin(e.static_angle) + e.dynamic * ca.sin(th_r + e.dynamic_angle) + U[i2]
    extra = list(magnetic["args"]) + [magnetic["omega0"], magnetic["slip"]]
    fxy = magnetic["force"](t, Ex, Ey, *extra)
    unb = mot.unbalance * rate ** 2
    F_air = sym.zeros(n, 1)
    F_air[i1] = fxy[0] + unb * ca.cos(th_r)
    F_air[i2] = fxy[1] + unb * ca.sin(th_r)
    Tm = (1.0 - magnetic["slip"]) * (magnetic["torque"](t, Ex, Ey, *extra) - magnetic["g1"])
    return F_air, Tm


def _frozen_terms(op: CoupledOperator | None, force: FourierForce | None, rotor_torque: FourierForce | None,
                  t: ca.SX, include_mean_force: bool) -> tuple[ca.DM, ca.DM, ca.SX, ca.SX]:
    """Mass, stiffness and the linkage load and rotor-row torque of the frozen configuration."""
    if op is None or force is None or rotor_torque is None:
        raise ValueError("kind='frozen' needs op, force and rotor_torque")
    Mc = ca.DM(op.full_mass())
    Kq = ca.DM(op.Kq)
    FU = force.casadi(t)
    Fth = rotor_torque.casadi(t)[0]
    if include_mean_force:
        FU = FU + ca.DM(force.mean)
        Fth = Fth + float(rotor_torque.mean[0])
    return Mc, Kq, FU, Fth


def _configuration_terms(assembly: Assembly | None, p: np.ndarray | None, fourbar: FourBar | None,
                         b: np.ndarray | None, dofmap: DofMap, coupling: RotorCoupling, TD: ca.DM, theta: ca.MX,
                         rate: ca.MX) -> tuple[ca.MX, ca.MX, ca.MX, ca.MX]:
    """Mass, stiffness, load and torque at the current configuration θ = θ0 + Ω1 t + δ."""
    if assembly is None or p is None or fourbar is None or b is None:
        raise ValueError("kind='configuration' needs assembly, p, fourbar and b")
    M, K = assembly.MK(theta, ca.DM(p))
    th = ca.SX.sym("th")
    Uw_sx, Ue_sx = kinematic_coefficients_sx(fourbar, dofmap, th)
    if dofmap.motor is not None:  # the shaft twist is measured from the rotor angle
        for i in dofmap.motor:
            Ue_sx[i] = 0.0
            Uw_sx[i] = 0.0
    Uw, Ue = ca.Function("kin", [th], [Uw_sx, Ue_sx])(theta)
    MUe = M @ Ue
    mq = TD.T @ (MUe + ca.DM(b))
    J = coupling.J0 + ca.dot(Ue, MUe)
    Kq = TD.T @ K @ TD
    Mc = ca.vertcat(ca.horzcat(TD.T @ M @ TD, mq), ca.horzcat(mq.T, J))
    FU = -(M @ Uw) * rate**2
    Fth = -ca.dot(Ue, M @ Uw) * rate**2
    return Mc, Kq, FU, Fth
