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

:func:`coupled_split_form` writes the frozen equations (without the air-gap path) exactly in
the coupled modal coordinates z = [q; δ] = Ψη (Ψᵀ M_c Ψ = I, Ψᵀ K_c Ψ = diag(ω²), Ψᵀ C Ψ
diagonal for modal or stiffness damping; the rigid rotation ψ₀ = e_δ/√J), and splits off the
forced response of the decoupled linear part, η = η_p(t) + ζ, with η_p the exact periodic
solution of η̈ + D η̇ + W² η = Ψᵀ F(t) for the Fourier load (Eq. 31-32). What is left for the
integrator is ζ with the motor terms only: the magnetic stiffness K01(t), the quadratic torque
T_m and the Kloss torque T_d act through the few DOFs they touch (U1, U2, δ), so its
right-hand side costs a few hundred operations instead of the dense M_c⁻¹ products.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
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


__all__ = ["CoupledSplitForm", "coupled_damping", "coupled_equations_of_motion", "coupled_split_form", "state_size"]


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


@dataclass(frozen=True)
class CoupledSplitForm:
    """The frozen coupled Eq. (34) in modal coordinates with the forced linear response split off
    (result of :func:`coupled_split_form`).

    The state of the integrated system is ``y = [ζ, ζ̇, T_d]``; the state of Eq. (34) is
    ``x = [z, ż, T_d]`` with z = [q; δ] = Ψ(η_p(t) + ζ).

    Attributes
    ----------
    ode : CasADi Function ``(t, y) -> ydot`` (SX).
    psi : (n_q + 1, n_q + 1) Ψ, columns the mass-normalised coupled modes, the last the rigid rotation.
    frequencies : (K,) the load's frequencies kΩ1 [rad/s].
    eta_p : (n_q + 1, K) complex: η_p(t) = Re Σ_k eta_p[:, k] e^{i kΩ1 t}.
    linear, remainder, remainder_in, remainder_out : the same ``ode`` as ẏ = A y + B r(t, C y)
        with A = ``linear`` everything linear and constant (−W², −D, the mean magnetic stiffness
        TPᵀK1[0]TP, the Kloss lag on pd·ζ̇), B = ``remainder_out``, C = ``remainder_in`` (C y = TP ζ,
        the motor DOFs' part of ζ) and ``remainder`` the SX Function (t, v) -> r of what is left:
        the Ω0-modulated magnetic stiffness, the quadratic torque T_m, K1[0] and the Kloss torque
        acting on the forced response η_p(t), and the mean load (for
        :func:`motorlink.model.exponential_integrator.exponential_rk4`).
    """

    ode: Any
    psi: np.ndarray
    frequencies: np.ndarray
    eta_p: np.ndarray
    linear: np.ndarray | None = None
    remainder: Any = None
    remainder_in: np.ndarray | None = None
    remainder_out: np.ndarray | None = None

    def particular(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """η_p(t) and η̇_p(t), each (nt, n_q + 1)."""
        E = np.exp(1j * np.outer(np.asarray(t, float), self.frequencies))
        return (E @ self.eta_p.T).real, (E @ (self.eta_p * (1j * self.frequencies)[None, :]).T).real

    def initial_state(self, t0: float = 0.0) -> np.ndarray:
        """y(t0) for Eq. (34) starting from rest (x = 0): ζ = −η_p, ζ̇ = −η̇_p, T_d = 0."""
        e, de = self.particular(np.array([t0]))
        return np.concatenate([-e[0], -de[0], [0.0]])

    def state(self, t: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The state ``x = [q, δ, q̇, δ̇, T_d]`` of Eq. (34) at times ``t`` from rows ``y``."""
        n1 = self.psi.shape[0]
        e, de = self.particular(t)
        return np.hstack([(y[:, :n1] + e) @ self.psi.T, (y[:, n1:2 * n1] + de) @ self.psi.T, y[:, 2 * n1:]])


def coupled_split_form(
    *,
    dofmap: DofMap,
    coupling: RotorCoupling,
    damping: np.ndarray,
    op: CoupledOperator,
    force: FourierForce,
    rotor_torque: FourierForce,
    c_e: float,
    tau: float,
    include_mean_force: bool = False,
) -> CoupledSplitForm:
    """The frozen coupled Eq. (34) (:func:`coupled_equations_of_motion` with ``kind="frozen"``
    and no air-gap path) in the split modal form of the module docstring.

    The change of coordinates is exact: Ψ holds all n_q elastic modes of the coupled operator
    and the rigid rotation, the damping Ψᵀ C Ψ is kept whole (entries below 1e-12 of its largest,
    the rounding of a diagonal matrix, are dropped), and η_p solves the decoupled linear part
    harmonic by harmonic, (W² − k²Ω1² I + ikΩ1 D) η̂_k = Ψᵀ F̂_k. The mean load (``include_mean_force``)
    stays in the right-hand side as a constant.
    """
    if rotor_torque.terms != force.terms or rotor_torque.crank_speed != force.crank_speed:
        raise ValueError("force and rotor_torque must be series of the same harmonics of the same crank speed")
    T = np.asarray(dofmap.T)
    nq = T.shape[1]
    n1 = nq + 1
    w, phi, psi_th = coupled_modes(op)
    J = float(np.asarray(op.J))
    Psi = np.zeros((n1, n1))
    Psi[:nq, :nq] = phi
    Psi[nq, :nq] = psi_th
    Psi[nq, nq] = 1.0 / math.sqrt(J)
    w2 = np.append(np.asarray(w, float) ** 2, 0.0)
    D = Psi.T @ np.asarray(damping, float) @ Psi
    D[np.abs(D) <= 1e-12 * np.abs(D).max(initial=0.0)] = 0.0
    # the load in modal coordinates: Ψᵀ [Tᵀ F_U; F_θ], harmonic k as Re(Ĝ_k e^{ikΩ1t})
    G = Psi.T @ np.vstack([T.T @ force.complex_amplitude.T, rotor_torque.complex_amplitude.T])
    om = np.arange(1, force.terms + 1) * float(force.crank_speed)
    eta_p = np.empty(G.shape, complex)
    for k, wk in enumerate(om):
        eta_p[:, k] = np.linalg.solve(np.diag(w2) - wk ** 2 * np.eye(n1) + 1j * wk * D, G[:, k])
    # the DOFs the motor terms touch, and U there: U_S = (T Ψ_q)[S] η
    mats = list(coupling.K1) + list(coupling.K_eps)
    S = np.nonzero(sum(np.abs(np.asarray(A)) for A in mats).sum(axis=0)
                   + sum(np.abs(np.asarray(A)) for A in mats).sum(axis=1))[0]
    TP = (T @ Psi[:nq, :])[S, :]
    pd_ = Psi[nq, :]
    ts = ca.SX.sym("t")
    y = ca.SX.sym("y", 2 * n1 + 1)
    z, dz, Td = y[:n1], y[n1:2 * n1], y[2 * n1]
    arg = ca.DM(om) * ts
    ck, sk = ca.cos(arg), ca.sin(arg)

    def series(A: np.ndarray) -> ca.SX:
        """Re Σ_k A_k e^{ikΩ1t} for the rows of A."""
        return _dm(A.real) @ ck - _dm(A.imag) @ sk

    dl_rate = series((pd_ @ (eta_p * (1j * om)[None, :]))[None, :]) + ca.dot(_dm(pd_), dz)
    acc = -_dm(w2) * z - _dm(D) @ dz
    if S.size:
        U_S = series(TP @ eta_p) + _dm(TP) @ z
        w0 = coupling.magnetic_frequency * ts
        sub = lambda A: _dm(np.asarray(A)[np.ix_(S, S)])  # noqa: E731
        K01 = sub(coupling.K1[0]) + sub(coupling.K1[1]) * ca.cos(w0) + sub(coupling.K1[2]) * ca.sin(w0)
        quad = lambda A: ca.dot(U_S, sub(A) @ U_S)  # noqa: E731
        Tm = coupling.J0 * (quad(coupling.K_eps[0]) + quad(coupling.K_eps[1]) * ca.cos(w0)
                            + quad(coupling.K_eps[2]) * ca.sin(w0))
        acc = acc - _dm(TP.T) @ (K01 @ U_S)
    else:
        Tm = 0.0
    Te = Td if tau > 0 else -c_e * dl_rate
    acc = acc + _dm(pd_) * (Te + Tm)
    if include_mean_force:
        acc = acc + _dm(Psi.T @ np.append(T.T @ force.mean, float(rotor_torque.mean[0])))
    dTd = (-c_e * dl_rate - Td) / tau if tau > 0 else Td * 0.0
    ode = ca.Function("eq34_coupled_split", [ts, y], [ca.vertcat(dz, acc, dTd)], ["t", "y"], ["ydot"])
    A, B, C, rem = _split_semilinear(coupling, S, TP, pd_, w2, D, eta_p, om, c_e, tau,
                                     Psi.T @ np.append(T.T @ force.mean, float(rotor_torque.mean[0]))
                                     if include_mean_force else None)
    return CoupledSplitForm(ode, Psi, om, eta_p, A, rem, C, B)


def _split_semilinear(coupling: RotorCoupling, S: np.ndarray, TP: np.ndarray, pd_: np.ndarray, w2: np.ndarray,
                      D: np.ndarray, eta_p: np.ndarray, om: np.ndarray, c_e: float, tau: float,
                      mean: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, ca.Function]:
    """The split form's ẏ = A y + B r(t, C y) (:class:`CoupledSplitForm`): the same equations
    as its ``ode``, with every linear constant term in A.

    Columns of B: TPᵀ (the forces on the motor DOFs), pd (the torques T_m and, for τ = 0, the
    Kloss torque of the forced rotation rate), the T_d row (τ > 0: the Kloss lag driven by the
    forced rate), the mean load (with ``mean``, its r entry 1).
    """
    n1 = w2.size
    ns = S.size
    has_td = tau > 0
    n = 2 * n1 + 1
    A = np.zeros((n, n))
    A[:n1, n1:2 * n1] = np.eye(n1)
    A[n1:2 * n1, :n1] = -np.diag(w2)
    A[n1:2 * n1, n1:2 * n1] = -D
    if ns:
        A[n1:2 * n1, :n1] -= TP.T @ np.asarray(coupling.K1[0], float)[np.ix_(S, S)] @ TP
    if has_td:
        A[n1:2 * n1, 2 * n1] = pd_
        A[2 * n1, n1:2 * n1] = -c_e / tau * pd_
        A[2 * n1, 2 * n1] = -1.0 / tau
    else:  # T_d = 0 stays; the torque −c_e δ̇ acts at once
        A[n1:2 * n1, n1:2 * n1] -= c_e * np.outer(pd_, pd_)
    cols = [np.vstack([np.zeros((n1, ns)), -TP.T, np.zeros((1, ns))]) if ns else np.zeros((n, 0)),
            np.concatenate([np.zeros(n1), pd_, [0.0]])[:, None]]
    if has_td:
        cols.append(np.eye(n)[:, [2 * n1]])
    if mean is not None:
        cols.append(np.concatenate([np.zeros(n1), mean, [0.0]])[:, None])
    B = np.hstack(cols)
    C = np.hstack([TP, np.zeros((ns, n1 + 1))]) if ns else np.zeros((0, n))
    t = ca.SX.sym("t")
    v = ca.SX.sym("v", ns)
    arg = ca.DM(om) * t
    ck, sk = ca.cos(arg), ca.sin(arg)
    rate_p = ca.dot(_dm((pd_ @ (eta_p * (1j * om)[None, :])).real), ck) \
        - ca.dot(_dm((pd_ @ (eta_p * (1j * om)[None, :])).imag), sk)
    out = []
    torque = 0.0
    if ns:
        Up = _dm((TP @ eta_p).real) @ ck - _dm((TP @ eta_p).imag) @ sk
        U_S = Up + v
        w0 = coupling.magnetic_frequency * t
        sub = lambda A_: _dm(np.asarray(A_)[np.ix_(S, S)])  # noqa: E731
        out.append(sub(coupling.K1[0]) @ Up + (sub(coupling.K1[1]) * ca.cos(w0) + sub(coupling.K1[2]) * ca.sin(w0)) @ U_S)
        quad = lambda A_: ca.dot(U_S, sub(A_) @ U_S)  # noqa: E731
        torque = coupling.J0 * (quad(coupling.K_eps[0]) + quad(coupling.K_eps[1]) * ca.cos(w0)
                                + quad(coupling.K_eps[2]) * ca.sin(w0))
    if has_td:
        out += [torque, -c_e / tau * rate_p]
    else:
        out.append(torque - c_e * rate_p)
    if mean is not None:
        out.append(ca.SX(1.0))
    r = ca.Function("eq34_split_remainder", [t, v], [ca.vertcat(*out)], ["t", "v"], ["r"])
    return A, B, C, r


def _dm(A: np.ndarray) -> ca.DM:
    """A constant matrix (a 1-D array as a column) without its zero entries (no operations on them)."""
    return ca.sparsify(ca.DM(np.asarray(A, float)))
