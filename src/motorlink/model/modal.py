"""Natural frequencies, mode shapes and the modal equations (Eq. 35-36).

* Batched generalized eigenproblems K φ = ω² M φ (mass-normalized, φᵀMφ = I) over any
  number of crank angles in one numpy call (Cholesky, then a symmetric eigensolve).
* Damping C (Eq. 20): stiffness-proportional C = βK with β = 2ξ/ω1, or modal ratios ξ_r.
* The modal reduction U = φη (Eq. 35) of Eq. (34) to r retained modes, giving Eq. (36):
  ω_r, ξ_r, F0Dk = φᵀF_Dk, K011..3 = φᵀK11..3φ, K0ε1..3 = φᵀKε1..3φ, φᵀMU_ε, U_ε1ᵀφ.

Hands a frozen :class:`ModalSystem` to the perturbation engine (``.to_arrays()``) and a
:class:`ModeSweep` (frequencies over the crank cycle) to the reports.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import DesignError

__all__ = [
    "RigidMode",
    "generalized_modes",
    "damping_matrix",
    "ModeSweep",
    "ModalSystem",
    "modal_reduction",
]


def generalized_modes(M: np.ndarray, K: np.ndarray, count: int | None = None, *, vectors: bool = True
                      ) -> tuple[np.ndarray, np.ndarray | None]:
    """Solve K φ = ω² M φ for one or a stack of matrix pairs.

    Parameters
    ----------
    M, K : (..., n, n) symmetric, M positive definite.
    count : number of lowest modes kept (all if None).
    vectors : compute the mode shapes (False: frequencies only, ``phi`` is None).

    Returns
    -------
    omega : (..., count) natural circular frequencies [rad/s], ascending.
    phi : (..., n, count) mass-normalized mode shapes (φᵀMφ = I), sign fixed so that the
        largest component of each is positive.
    """
    M = np.asarray(M, float)
    K = np.asarray(K, float)
    try:
        L = np.linalg.cholesky(M)
    except np.linalg.LinAlgError as exc:
        raise DesignError("the mass matrix is not positive definite (a DOF without inertia?)") from exc
    Linv = _triangular_inverse(L)
    A = Linv @ K @ np.swapaxes(Linv, -1, -2)
    A = 0.5 * (A + np.swapaxes(A, -1, -2))
    if count is not None and not (isinstance(count, (int, np.integer)) and 1 <= count <= A.shape[-1]):
        raise DesignError(f"count = {count!r}: must be an integer in [1, {A.shape[-1]}] (the number of DOFs)")
    if vectors:
        lam, V = np.linalg.eigh(A)
    else:
        lam, V = np.linalg.eigvalsh(A), None
    if count is not None:
        lam = lam[..., :count]
        V = None if V is None else V[..., :count]
    if np.any(lam < -1e-9 * np.max(np.abs(lam))):
        raise DesignError(
            f"negative eigenvalue {lam.min():.4g} (rad/s)^2: the stiffness is not positive semi-definite "
            "(a destabilising magnetic stiffness larger than the shaft stiffness?)"
        )
    if V is None:
        return np.sqrt(np.maximum(lam, 0.0)), None
    phi = np.swapaxes(Linv, -1, -2) @ V
    idx = np.argmax(np.abs(phi), axis=-2)  # (..., count)
    sign = np.sign(np.take_along_axis(phi, idx[..., None, :], axis=-2))
    sign[sign == 0] = 1.0
    return np.sqrt(np.maximum(lam, 0.0)), phi * sign


def _triangular_inverse(L: np.ndarray) -> np.ndarray:
    """Inverse of lower-triangular matrices (..., n, n) with LAPACK dtrtri (about 3x
    faster than a general batched inverse for the small matrices here)."""
    from scipy.linalg import lapack

    flat = L.reshape(-1, L.shape[-2], L.shape[-1])
    out = np.empty_like(flat)
    for j, l in enumerate(flat):
        inv, info = lapack.dtrtri(l, lower=1)
        if info != 0:
            raise DesignError("singular mass matrix (zero pivot in its Cholesky factor)")
        out[j] = inv
    return out.reshape(L.shape)


def damping_matrix(Mq: np.ndarray, Kq: np.ndarray, kind: str, ratio: float) -> tuple[np.ndarray, np.ndarray]:
    """Damping matrix C (Eq. 20) in the independent coordinates and the modal ratios ξ_r.

    ``kind="stiffness"``: C = βK with β = 2ξ/ω1 (mode 1 gets ξ, mode r gets ξ ω_r/ω1);
    ``kind="modal"``: C = M Φ diag(2 ξ ω_r) Φᵀ M (every mode gets ξ).
    """
    omega, phi = generalized_modes(Mq, Kq)
    if kind == "stiffness":
        beta = 2.0 * ratio / omega[0]
        return beta * np.asarray(Kq), beta * omega / 2.0
    if kind == "modal":
        MP = np.asarray(Mq) @ phi
        return MP @ np.diag(2.0 * ratio * omega) @ MP.T, np.full_like(omega, ratio)
    raise DesignError(f"options.damping_kind = {kind!r}: must be 'modal' or 'stiffness'")


@dataclass(frozen=True)
class RigidMode:
    """The rigid rotation of rotor and mechanism, a mode of zero frequency (coupled drive).

    Attributes
    ----------
    inertia : (n_angles,) J = J₀ + U_εᵀMU_ε, the inertia of the rigid rotation [kg m²].
    rotor_inertia : J₀ [kg m²].
    electromechanical_damping : c_e = −dT_e/dθ̇ from the Kloss curve [N m s/rad].
    slip : the operating slip s.   torque_slope : dT/ds at s [N m].

    With zero stiffness the mode has no damping *ratio* (ζ = c/(2√(kJ)) is infinite): its
    angle is neutral and its speed perturbations decay at the rate c_e/J [1/s]. A mean load
    torque T_L changes the slip by T_L/(dT/ds) (a steady speed drop, not a drift).
    """

    inertia: np.ndarray
    rotor_inertia: float
    electromechanical_damping: float
    slip: float
    torque_slope: float

    frequency_hz: float = 0.0

    @property
    def decay_rate(self) -> np.ndarray:
        """c_e/J [1/s] at each crank angle."""
        return self.electromechanical_damping / np.asarray(self.inertia)

    @property
    def reflected_inertia_fraction(self) -> np.ndarray:
        """U_εᵀMU_ε/J₀ at each crank angle."""
        return np.asarray(self.inertia) / self.rotor_inertia - 1.0

    def slip_change(self, load_torque: float) -> float:
        """Δs = T_L/(dT/ds) for a mean load torque ``load_torque`` [N m] (linearised)."""
        return float(load_torque) / self.torque_slope

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (min/max over the crank angles)."""
        d = self.decay_rate
        return {
            "frequency_hz": 0.0,
            "damping_ratio": None,
            "decay_rate_per_s": [float(d.min()), float(d.max())],
            "time_constant_s": [float(1 / d.max()), float(1 / d.min())],
            "inertia_kg_m2": [float(np.min(self.inertia)), float(np.max(self.inertia))],
            "rotor_inertia_kg_m2": self.rotor_inertia,
            "electromechanical_damping_N_m_s": self.electromechanical_damping,
            "slip": self.slip,
            "torque_slope_N_m": self.torque_slope,
        }

    def __str__(self) -> str:
        d = self.decay_rate
        f = self.reflected_inertia_fraction
        return (f"rigid rotation: 0 Hz, speed perturbations decay at {d.min():.3g}-{d.max():.3g} 1/s "
                f"(c_e = {self.electromechanical_damping:.4g} N m s/rad, J = J0 (1 + {f.min():.3f}..{f.max():.3f})); "
                f"slip {self.slip:.4f}, dT/ds = {self.torque_slope:.4g} N m")


@dataclass(frozen=True)
class ModeSweep:
    """Natural frequencies and mode shapes over the crank cycle (NOTES.md item 18).

    Attributes
    ----------
    angles : crank angles [rad] (n_angles,).
    frequencies_hz : (n_angles, count), ascending at each angle.
    shapes : (n_angles, n, count) mode shapes in global DOFs U (mass-normalized), or
        None when the sweep was asked for frequencies only.
    labels : DOF labels.
    design_name, include_motor : what was computed.
    system : the system (for drawing mode shapes on the mechanism), may be None.
    drive : ``"coupled"`` (rotor angle free: the elastic modes of the coupled operator) or
        ``"ideal"`` (constant-speed drive).
    rigid_mode : the rigid rotation (coupled drive only), reported apart.
    rotor_angle : (n_angles, count) the rotor-angle part ψ_θ of each coupled mode, or None.
    """

    angles: np.ndarray
    frequencies_hz: np.ndarray
    shapes: np.ndarray | None
    labels: tuple[str, ...]
    design_name: str = ""
    include_motor: bool = True
    system: Any = field(default=None, repr=False, compare=False)
    drive: str = "ideal"
    rigid_mode: RigidMode | None = None
    rotor_angle: np.ndarray | None = None

    @property
    def count(self) -> int:
        """Number of modes per angle."""
        return self.frequencies_hz.shape[1]

    def to_frame(self) -> Any:
        """One row per angle: crank_angle_deg, f1_hz, f2_hz, ..."""
        import pandas as pd

        cols = {"crank_angle_deg": np.degrees(self.angles)}
        for r in range(self.count):
            cols[f"f{r + 1}_hz"] = self.frequencies_hz[:, r]
        return pd.DataFrame(cols)

    def to_dict(self) -> dict[str, Any]:
        """``{"crank_angle_deg": [...], "frequency_hz": [[...], ...], "drive": ..., "rigid_mode": ...}``
        (JSON-ready; ``frequency_hz`` are the elastic modes, the rigid rotation is apart)."""
        out: dict[str, Any] = {
            "crank_angle_deg": [float(x) for x in np.round(np.degrees(self.angles), 10)],
            "frequency_hz": [[float(x) for x in row] for row in self.frequencies_hz],
            "drive": self.drive,
        }
        if self.rigid_mode is not None:
            out["rigid_mode"] = self.rigid_mode.to_dict()
        return out

    def table(self) -> str:
        """Text table: one row per crank angle."""
        head = f"{'crank [deg]':>11}" + "".join(f"{'f' + str(r + 1) + ' [Hz]':>12}" for r in range(self.count))
        rows = [head]
        for a, f in zip(self.angles, self.frequencies_hz):
            rows.append(f"{math.degrees(a):11.1f}" + "".join(f"{x:12.3f}" for x in f))
        return "\n".join(rows)

    def summary(self) -> str:
        """The one-line description (``str``) and the :meth:`table` below it (``motorlink modes``)."""
        return str(self) + "\n" + self.table()

    def __str__(self) -> str:
        lo, hi = self.frequencies_hz.min(axis=0), self.frequencies_hz.max(axis=0)
        rng = ", ".join(f"f{r + 1} {lo[r]:.2f}-{hi[r]:.2f}" for r in range(self.count))
        if self.drive == "coupled":
            how = "with the motor, rotor angle free"
        else:
            how = ("motor element, " if self.include_motor else "without the motor: ") + "ideal constant-speed drive"
        text = f"ModeSweep {self.design_name!r} ({how}), {self.angles.size} crank angles: {rng} Hz"
        if self.rigid_mode is not None:
            text += f"\n  {self.rigid_mode}"
        return text

    def plot(self, path: Any = None, **kw: Any) -> Any:
        """Frequencies over the crank cycle (:mod:`motorlink.reports.plotting.frequencies`)."""
        from ..reports.plotting.frequencies import plot_frequency_sweep

        return plot_frequency_sweep(self, path, **kw)

    def plot_mode(self, mode: int = 1, angle_index: int = 0, path: Any = None, **kw: Any) -> Any:
        """Draw mode ``mode`` (1-based) at ``angles[angle_index]`` on the mechanism."""
        from ..reports.plotting.frequencies import plot_mode_shape

        if self.system is None or self.shapes is None:
            raise ValueError("this sweep keeps no system or no shapes; use MotorLinkageSystem.sweep(shapes=True)")
        return plot_mode_shape(self.system, self.angles[angle_index], self.shapes[angle_index][:, mode - 1],
                               mode=mode, frequency_hz=self.frequencies_hz[angle_index, mode - 1], path=path, **kw)


@dataclass(frozen=True)
class ModalSystem:
    """The modal equations (Eq. 36) with r retained modes:

    η̈ + C0 η̇ + K0 η = Σ_k F0Dk + ε[ −(φᵀMU_ε)(U_ε1ᵀφ) η − (φᵀMU_ε) ηᵀK0ε1η
        − (φᵀMU_ε) ηᵀK0ε2η cos Ω0t − (φᵀMU_ε) ηᵀK0ε3η sin Ω0t
        − K011η − K012η cos Ω0t − K013η sin Ω0t ]

    (Eq. 36 with NOTES.md item 7: "los" is cos, and K0ε2 multiplies the cos term).

    Attributes
    ----------
    omega : ω_r [rad/s] (r,).  xi : ξ_r (r,).
    phi : (n, r) mode shapes in U (mass-normalized).
    F0D : (N, r) complex modal force amplitudes: φᵀF_Dk(t) = Re(F0D_k e^{ikΩ1t}).
    F0D_mean : (r,) modal projection of the mean (k = 0) self-excitation force.
    K01 : (3, r, r) K011, K012, K013.   K0eps : (3, r, r) K0ε1, K0ε2, K0ε3.
    phiT_M_Ueps : (r,) φᵀ M U_ε.   Ueps1_phi : (r,) U_ε1ᵀ φ.
    crank_speed : Ω1 [rad/s]; magnetic_frequency : Ω0 [rad/s].
    angle : the crank angle the matrices were frozen at (NaN: averaged over the cycle).
    matrices : ``"frozen"`` or ``"averaged"``.
    design_name : the design.
    drive : ``"ideal"`` (constant-speed drive: the paper's Eq. 36 with the rotor feedback
        −(φᵀMU_ε)(U_ε1ᵀφ) as an ε-term) or ``"coupled"`` (the modes of the coupled rotor–linkage
        operator, :mod:`motorlink.model.rotor`). With ``"coupled"``: the rotor coupling is exact in
        K0 = diag(ω_r²), so ``Ueps1_phi`` is 0; ``phiT_M_Ueps`` is the effective −J₀ψ_θ (the torque
        T enters mode r as ψ_θr T = −(phiT_M_Ueps)_r T/J₀, the paper's form, exactly); F0D holds
        φᵀF_Dk + ψ_θ T_Dk (the rotor row's inertia torque).
    rotor_participation : (r,) ψ_θ, the rotor-angle part of each coupled mode.
    damping_matrix : (r, r) C0 (see :attr:`C0`): diag(2ξ_r ω_r) + g gᵀ, g_r = ψ_θr √c(ω_r) with
        the electromechanical damping c(ω) = c_e/(1 + ω²τ'²) of the rotor angle rate; ``xi`` is
        its diagonal as ratios and ``xi_structural`` the structural part alone.
    parametric : (P, r, r) complex, the variation of the coupled modes' stiffness over the crank
        cycle, P(t) = diag(ω_r²(θ2) − ω_r²(θ0)) = Σ_k Re(P_k e^{ikΩ1t}) (modal tracking: each mode
        keeps its shape; it includes the factor-4 change of the reflected inertia), entering as
        −P(t)η; ``parametric_mean`` its k = 0 part (cycle mean minus the frozen value).
    rigid_mode : the rigid rotation (coupled drive).
    magnetic_lines, magnetic_F0D, magnetic_mean : the imposed eccentricity/unbalance forcing
        (:mod:`motorlink.model.magnetic_path`) on the modes: Σ_l Re(magnetic_F0D_l e^{i w_l t}) +
        magnetic_mean with w_l = a ω0 + n Ω1 for lines (a, n) (Ω0 = 2ω0); empty without it.
    """

    omega: np.ndarray
    xi: np.ndarray
    phi: np.ndarray
    F0D: np.ndarray
    F0D_mean: np.ndarray
    K01: np.ndarray
    K0eps: np.ndarray
    phiT_M_Ueps: np.ndarray
    Ueps1_phi: np.ndarray
    crank_speed: float
    magnetic_frequency: float
    angle: float
    matrices: str
    design_name: str = ""
    labels: tuple[str, ...] = ()
    drive: str = "ideal"
    rotor_participation: np.ndarray | None = None
    damping_matrix: np.ndarray | None = None
    xi_structural: np.ndarray | None = None
    parametric: np.ndarray | None = None
    parametric_mean: np.ndarray | None = None
    rigid_mode: RigidMode | None = None
    magnetic_lines: tuple[tuple[int, int], ...] = ()
    magnetic_F0D: np.ndarray | None = None
    magnetic_mean: np.ndarray | None = None

    @property
    def count(self) -> int:
        """Number of retained modes r."""
        return self.omega.size

    @property
    def C0(self) -> np.ndarray:
        """The modal damping matrix (r, r): diag(2ξ_r ω_r) for the ideal drive; with the
        coupled drive structural + electromechanical (see ``damping_matrix``)."""
        if self.damping_matrix is not None:
            return self.damping_matrix
        return np.diag(2.0 * self.xi * self.omega)

    @property
    def frequencies_hz(self) -> np.ndarray:
        """ω_r/2π [Hz]."""
        return self.omega / (2 * math.pi)

    @property
    def F0D_amplitude(self) -> np.ndarray:
        """|F0Dk| (N, r)."""
        return np.abs(self.F0D)

    @property
    def F0D_phase(self) -> np.ndarray:
        """Phase of F0Dk (N, r) [rad]."""
        return np.angle(self.F0D)

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Plain numpy arrays (and floats) for the perturbation engine."""
        return {
            "omega": self.omega.copy(),
            "xi": self.xi.copy(),
            "phi": self.phi.copy(),
            "F0D": self.F0D.copy(),
            "F0D_amplitude": self.F0D_amplitude,
            "F0D_phase": self.F0D_phase,
            "F0D_mean": self.F0D_mean.copy(),
            "K011": self.K01[0].copy(),
            "K012": self.K01[1].copy(),
            "K013": self.K01[2].copy(),
            "K0eps1": self.K0eps[0].copy(),
            "K0eps2": self.K0eps[1].copy(),
            "K0eps3": self.K0eps[2].copy(),
            "phiT_M_Ueps": self.phiT_M_Ueps.copy(),
            "Ueps1_phi": self.Ueps1_phi.copy(),
            "crank_speed": np.float64(self.crank_speed),
            "magnetic_frequency": np.float64(self.magnetic_frequency),
        }

    def to_frame(self) -> Any:
        """One row per mode: frequency, damping, largest harmonic of the modal force."""
        import pandas as pd

        amp = self.F0D_amplitude
        return pd.DataFrame(
            {
                "mode": np.arange(1, self.count + 1),
                "frequency_hz": self.frequencies_hz,
                "omega_rad_s": self.omega,
                "xi": self.xi,
                "K011_diag": np.diag(self.K01[0]),
                "phiT_M_Ueps": self.phiT_M_Ueps,
                "Ueps1_phi": self.Ueps1_phi,
                "largest_F0D": amp.max(axis=0),
                "largest_F0D_k": amp.argmax(axis=0) + 1,
            }
        )

    def summary(self) -> str:
        """Readable table of the modal equations' coefficients."""
        where = f"frozen at crank angle {math.degrees(self.angle):.1f} deg" if self.matrices == "frozen" else \
            "averaged over the crank cycle"
        lines = [
            f"ModalSystem {self.design_name!r}: {self.count} modes, matrices {where}",
            f"  Omega1 = {self.crank_speed / (2 * math.pi):.3f} Hz, Omega0 = {self.magnetic_frequency / (2 * math.pi):.3f} Hz,"
            f" N = {self.F0D.shape[0]} harmonics",
            f"  {'r':>2} {'f_r [Hz]':>10} {'xi_r':>7} {'K011_rr':>11} {'phiT M Ue':>11} {'Ue1T phi':>11} {'max|F0Dk|':>11} {'k':>3}",
        ]
        amp = self.F0D_amplitude
        for r in range(self.count):
            lines.append(
                f"  {r + 1:>2} {self.frequencies_hz[r]:10.3f} {self.xi[r]:7.4f} {self.K01[0][r, r]:11.4g} "
                f"{self.phiT_M_Ueps[r]:11.4g} {self.Ueps1_phi[r]:11.4g} {amp[:, r].max():11.4g} {amp[:, r].argmax() + 1:3d}"
            )
        return "\n".join(lines)

    __str__ = summary

    def plot(self, path: Any = None, **kw: Any) -> Any:
        """Amplitudes |F0Dk| of the modal self-excitation force against k Ω1."""
        from ..reports.plotting.frequencies import plot_modal_forces

        return plot_modal_forces(self, path, **kw)


def modal_reduction(
    *,
    M: np.ndarray,
    K: np.ndarray,
    T: np.ndarray,
    coupling: Any,
    U_eps: np.ndarray,
    force: Any,
    count: int,
    damping_kind: str,
    damping_ratio: float,
    angle: float,
    matrices: str,
    design_name: str = "",
    labels: tuple[str, ...] = (),
) -> ModalSystem:
    """Project Eq. (34) on the r lowest modes (Eq. 35-36).

    ``M``, ``K`` are the global (U-space) matrices; the modes are solved in the
    independent coordinates (Tᵀ M T) and mapped back, φ_U = T φ_q.
    """
    Mq, Kq = T.T @ M @ T, T.T @ K @ T
    n_q = Mq.shape[0]
    if not (isinstance(count, int) and 1 <= count <= n_q):
        raise DesignError(f"count = {count!r}: must be an integer in [1, {n_q}] (the independent DOFs)")
    omega_all, phi_all = generalized_modes(Mq, Kq)
    _, xi_all = damping_matrix(Mq, Kq, damping_kind, damping_ratio)
    phi = T @ phi_all[:, :count]
    omega = omega_all[:count]
    F0D = force.complex_amplitude @ phi  # (N, r)
    K01 = np.stack([phi.T @ k @ phi for k in coupling.K1])
    K0eps = np.stack([phi.T @ k @ phi for k in coupling.K_eps])
    return ModalSystem(
        omega=omega,
        xi=xi_all[:count],
        phi=phi,
        F0D=F0D,
        F0D_mean=force.mean @ phi,
        K01=K01,
        K0eps=K0eps,
        phiT_M_Ueps=np.zeros(count),  # ideal drive: θ̈ = 0, no rotor term reaches the linkage
        Ueps1_phi=np.zeros(count),
        crank_speed=force.crank_speed,
        magnetic_frequency=coupling.magnetic_frequency,
        angle=angle,
        matrices=matrices,
        design_name=design_name,
        labels=labels,
    )


def coupled_modal_reduction(
    *,
    op: Any,
    T: np.ndarray,
    coupling: Any,
    force: Any,
    rotor_torque: Any,
    count: int,
    damping_kind: str,
    damping_ratio: float,
    angle: float,
    matrices: str,
    cycle: Any = None,
    magnetic: Any = None,
    motor_dofs: tuple[int, int] | None = None,
    design_name: str = "",
    labels: tuple[str, ...] = (),
) -> ModalSystem:
    """Eq. (36) on the elastic modes of the coupled rotor–linkage operator ``op``
    (:class:`motorlink.model.rotor.CoupledOperator`, one crank angle).

    ``force`` is the linkage inertia load −MU_ωΩ1² (U-space Fourier series), ``rotor_torque``
    the rotor row's −U_εᵀMU_ωΩ1² (one-entry series); ``cycle`` the coupled operator at the
    angles θ0 + 2πj/S (for :attr:`ModalSystem.parametric`), or None; ``magnetic`` the
    :class:`~motorlink.model.magnetic_path.MagneticForcing` (on U1, U2 = ``motor_dofs`` and the
    rotor angle), or None.
    """
    # rotor uses this module's generalized_modes: imported at call time (a cycle otherwise)
    from .rotor import coupled_modes

    n_q = op.Mq.shape[-1]
    if not (isinstance(count, int) and 1 <= count <= n_q):
        raise DesignError(f"count = {count!r}: must be an integer in [1, {n_q}] (the independent DOFs)")
    omega_all, phi_all, psi_all = coupled_modes(op)
    if damping_kind == "stiffness":
        xi_s = damping_ratio * omega_all / omega_all[0]
    elif damping_kind == "modal":
        xi_s = np.full_like(omega_all, damping_ratio)
    else:
        raise DesignError(f"options.damping_kind = {damping_kind!r}: must be 'modal' or 'stiffness'")
    phi_q, psi = phi_all[:, :count], psi_all[:count]
    omega, xi_s = omega_all[:count], xi_s[:count]
    phi = T @ phi_q
    # electromechanical damping at each mode's frequency, c(ω) = c_e/(1 + ω²τ'²) (rotor.py)
    g = np.sqrt(op.c_e / (1.0 + (omega * op.tau) ** 2)) * psi
    C0 = np.diag(2.0 * xi_s * omega) + np.outer(g, g)
    F0D = force.complex_amplitude @ phi + rotor_torque.complex_amplitude[:, :1] * psi[None, :]
    F0D_mean = force.mean @ phi + rotor_torque.mean[0] * psi
    K01 = np.stack([phi.T @ k @ phi for k in coupling.K1])
    K0eps = np.stack([phi.T @ k @ phi for k in coupling.K_eps])
    par = par_mean = None
    if cycle is not None:
        # modal tracking: each coupled mode keeps its shape and sees its own ω_r²(θ2) over the
        # cycle (the sorted branches are continuous); the projection of M(θ2), K(θ2) on frozen
        # global-axis shapes would mix the links' axial stiffness into bending and is meaningless.
        w_cycle = coupled_modes(cycle, count, vectors=False)[0]  # (S, r)
        dK = w_cycle**2 - (omega**2)[None, :]
        S = dK.shape[0]
        c = np.fft.rfft(dK, axis=0) / S
        par_mean = np.diag(c[0].real)
        par = np.stack([np.diag(2.0 * ck) for ck in c[1: S // 2]])
    mag_lines, mag_F, mag_mean = (), None, None
    if magnetic is not None and not magnetic.empty:
        iu = list(motor_dofs)
        mag_lines = magnetic.lines
        mag_F = magnetic.force @ phi[iu, :] + magnetic.torque[:, None] * psi[None, :]
        mag_mean = magnetic.mean_force @ phi[iu, :] + magnetic.mean_torque * psi
    return ModalSystem(
        omega=omega,
        xi=np.diag(C0) / (2.0 * omega),
        phi=phi,
        F0D=F0D,
        F0D_mean=F0D_mean,
        K01=K01,
        K0eps=K0eps,
        phiT_M_Ueps=-op.J0 * psi,
        Ueps1_phi=np.zeros(count),
        crank_speed=force.crank_speed,
        magnetic_frequency=coupling.magnetic_frequency,
        angle=angle,
        matrices=matrices,
        design_name=design_name,
        labels=labels,
        drive="coupled",
        rotor_participation=psi,
        damping_matrix=C0,
        xi_structural=xi_s,
        parametric=par,
        parametric_mean=par_mean,
        rigid_mode=RigidMode(inertia=np.atleast_1d(op.J), rotor_inertia=op.J0, electromechanical_damping=op.c_e,
                             slip=float("nan"), torque_slope=float("nan")),
        magnetic_lines=mag_lines,
        magnetic_F0D=mag_F,
        magnetic_mean=mag_mean,
    )
