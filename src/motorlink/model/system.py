"""The motor–linkage system built from a Design (Section 2.3, 3; Eq. 17-36).

:class:`MotorLinkageSystem` ties the stages of :mod:`motorlink.model` together: the
four-bar kinematics, the DOF map, the assembled CasADi Function M(θ2), K(θ2), the rotor
coupling and the magnetic stiffness, the self-excitation force and its Fourier series,
natural frequencies over the crank cycle (with and without the motor element) and the
modal reduction (Eq. 35-36) into a :class:`~motorlink.model.modal.ModalSystem`.

Hands the ModalSystem to the perturbation engine and the Eq. (34) CasADi Function to
the numeric solvers.
"""
from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import numpy as np

from ..design import load_design
from ..errors import DesignError
from ..limits import check_angle_text, check_mesh
from ..symbolic import element_models
from .assembly import PARAMETER_NAMES, Assembly, SectionProperties, build_assembly, link_properties, parameter_vector
from .coupling import (
    FourierForce,
    _motor_args,
    fourier_series,
    RotorCoupling,
    equations_of_motion,
    kinematic_coefficients,
    link_orientation,
    rotor_coupling,
    self_excitation_force,
)
from .coupled_motion import coupled_damping, coupled_equations_of_motion
from .dofs import DofMap, build_dofmap
from .flexible_shaft import flexible_dofmap, shaft_matrices
from .magnetic_path import MagneticForcing, magnetic_forcing
from .kinematics import FourBar
from .modal import (
    ModalSystem,
    ModeSweep,
    RigidMode,
    coupled_modal_reduction,
    damping_matrix,
    generalized_modes,
    modal_reduction,
)
from .rotor import (
    CoupledOperator,
    KlossCharacteristic,
    coupled_modes,
    coupled_operator,
    kloss_characteristic,
    rotor_kinematic_vector,
    shaft_twist_coupling,
)

__all__ = ["MotorLinkageSystem", "build_system", "check_motor_option", "parse_angles", "load_any_design"]


@lru_cache(maxsize=8)
def _element_models(order: int, mmf_pole_pairs: int) -> Any:
    return element_models(eccentricity_order=order, mmf_pole_pairs=mmf_pole_pairs)


class MotorLinkageSystem:
    """The 24-DOF motor–four-bar system of a :class:`~motorlink.design.specs.Design`.

    Parameters
    ----------
    design : the design.
    include_motor : override ``design.options.include_motor``.
    rocker_root_curvature : ``"free"`` (the paper's U24) or ``"zero"``; default
        ``design.options.rocker_root_curvature``.
    properties : link section properties (default: from :func:`link_properties`).
    modulus_factor : multiplies the links' effective modulus (calibration).
    element_models : the symbolic element Functions (default
        :func:`motorlink.symbolic.element_models` for the design's options).
    free_roots : give O2 and O4 translation DOFs (checks on the unconstrained assembly).
    """

    def __init__(
        self,
        design: Any,
        *,
        include_motor: bool | None = None,
        rocker_root_curvature: str | None = None,
        properties: dict[str, SectionProperties] | None = None,
        modulus_factor: float = 1.0,
        element_models: Any = None,
        free_roots: bool = False,
    ) -> None:
        check_mesh(design.mesh)  # bounded work (issue 12 §5): the cost grows as N^2.75
        self.design = design
        self.include_motor = design.options.include_motor if include_motor is None else bool(include_motor)
        if rocker_root_curvature is None:
            rocker_root_curvature = design.options.rocker_root_curvature
        self.rocker_root_curvature = rocker_root_curvature
        lk = design.linkage
        self.fourbar = FourBar.from_linkage(lk)
        self.element_models = element_models or _element_models(
            design.options.eccentricity_order, design.motor.mmf_pole_pairs
        )
        self.properties = properties or link_properties(design, modulus_factor=modulus_factor)
        self.dofmap: DofMap = build_dofmap(
            design.mesh,
            (lk.crank.length, lk.coupler.length, lk.rocker.length),
            include_motor=self.include_motor,
            crank_root=lk.crank_root,
            crank_root_stiffness=lk.crank_root_stiffness,
            rocker_root_curvature=rocker_root_curvature,
            free_roots=free_roots,
        )
        self.shaft_model = design.motor.shaft.model if self.include_motor else "paper"
        motor_dofs = None
        if self.shaft_model == "flexible":
            if free_roots:
                raise DesignError("free_roots is a check of the paper shaft; the flexible shaft uses the O2 DOFs")
            base = build_dofmap(
                design.mesh, (lk.crank.length, lk.coupler.length, lk.rocker.length), include_motor=True,
                crank_root=lk.crank_root, crank_root_stiffness=lk.crank_root_stiffness,
                rocker_root_curvature=rocker_root_curvature, free_roots=True)
            self.dofmap, motor_dofs = flexible_dofmap(base, design.motor.shaft)
        self.p = parameter_vector(self.properties, lk.pin_mass, lk.crank_root_stiffness)
        self.motor_matrices = self._motor_matrices() if self.include_motor else None
        if self.shaft_model == "flexible":
            self.motor_matrices = shaft_matrices(*self.motor_matrices, design.motor.shaft, design.motor.rotor_mass)
        self.assembly: Assembly = build_assembly(
            self.dofmap, self.element_models, link_orientation(self.fourbar), motor_matrices=self.motor_matrices,
            motor_dofs=motor_dofs,
        )
        self.coupling: RotorCoupling = rotor_coupling(design, self.dofmap, self.element_models,
                                                      self.properties["crank"].EI)
        #: the motor's torque–speed curve (None for the ideal drive without the motor)
        self.kloss: KlossCharacteristic | None = kloss_characteristic(design.motor) if self.include_motor else None
        self._shaft_b = shaft_twist_coupling(design.motor, self.dofmap)

    @classmethod
    def from_design(cls, design: Any, **kw: Any) -> "MotorLinkageSystem":
        """Build from a Design, a preset name or a path (see :func:`load_any_design`)."""
        return cls(load_any_design(design), **kw)

    # -- pieces ---------------------------------------------------------------------
    def _motor_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        sh = self.design.motor.shaft
        em = self.element_models.motor
        m1 = sh.density * sh.area
        J1 = sh.density * sh.polar_moment
        M = em.mass(sh.l11, sh.l12, sh.l13, m1, J1, self.design.motor.rotor_mass, self.design.motor.rotor_inertia)
        K = em.stiffness(sh.l11, sh.l12, sh.l13, sh.youngs_modulus * sh.second_moment, sh.shear_modulus * sh.polar_moment)
        return np.array(M), np.array(K)

    @property
    def n(self) -> int:
        """Number of global DOFs U."""
        return self.dofmap.n

    @property
    def T(self) -> np.ndarray:
        """The constraint transformation U = T q."""
        return self.dofmap.T

    @property
    def parameters(self) -> dict[str, float]:
        """The design numbers fed to the assembled Function."""
        return dict(zip(PARAMETER_NAMES, self.p.tolist()))

    # -- matrices ---------------------------------------------------------------------
    def matrices(self, angle: float = 0.0, *, independent: bool = True, p: np.ndarray | None = None):
        """M, K at crank angle ``angle`` [rad] (independent coordinates q, or U)."""
        return self.assembly.evaluate(angle, self.p if p is None else p, independent=independent)

    def matrices_over(self, angles: Any, *, independent: bool = True, p: np.ndarray | None = None):
        """M, K at many crank angles, (n_angles, n, n) each (one mapped call)."""
        return self.assembly.sweep(angles, self.p if p is None else p, independent=independent)

    def frozen(self, angle: float = 0.0, *, independent: bool = True):
        """M, K frozen at one crank angle (Eq. 34 treats them as constant)."""
        return self.matrices(angle, independent=independent)

    def averaged(self, samples: int = 360, *, independent: bool = True):
        """M, K averaged over the crank cycle (``samples`` equally spaced angles)."""
        th = 2 * np.pi * np.arange(samples) / samples
        M, K = self.matrices_over(th, independent=independent)
        return M.mean(axis=0), K.mean(axis=0)

    def damping(self, Mq: np.ndarray, Kq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """C (q-space, Eq. 20) and ξ_r from the design's options."""
        o = self.design.options
        return damping_matrix(Mq, Kq, o.damping_kind, o.damping_ratio)

    # -- modes ------------------------------------------------------------------------
    def _drive(self, drive: str | None) -> str:
        d = ("coupled" if self.include_motor else "ideal") if drive is None else drive
        if d not in ("coupled", "ideal"):
            raise DesignError(f"drive = {drive!r}: must be 'coupled' (finite rotor inertia) or 'ideal' "
                              "(constant-speed drive)")
        if d == "coupled" and not self.include_motor:
            raise DesignError("drive = 'coupled' needs the motor element (include_motor = True)")
        return d

    def coupled(self, angles: Any = 0.0, *, p: np.ndarray | None = None) -> CoupledOperator:
        """The coupled rotor–linkage operator (:mod:`motorlink.model.rotor`) at the crank angle(s)
        ``angles`` [rad]: a scalar gives one operator, an array a stacked one."""
        if not self.include_motor:
            raise DesignError("the coupled operator needs the motor element (the ideal drive has no rotor angle)")
        th = np.asarray(angles, float)
        if th.ndim == 0:
            M, K = self.matrices(float(th), independent=False, p=p)
            Ue = self.kinematic_coefficients(float(th))[1][0]
        else:
            M, K = self.matrices_over(th, independent=False, p=p)
            Ue = self.kinematic_coefficients(th)[1]
        return coupled_operator(M, K, self.T, Ue, self.dofmap, J0=self.coupling.J0, b=self._shaft_b,
                                c_e=self.kloss.damping, tau=self.kloss.rotor_time_constant)

    def modes(self, angle: float = 0.0, count: int | None = None, *, drive: str | None = None
              ) -> tuple[np.ndarray, np.ndarray]:
        """Natural frequencies [Hz] and mode shapes in U (n, count) at one crank angle.

        ``drive``: ``"coupled"`` (default with the motor: the rotor angle free, the elastic
        modes of the coupled operator) or ``"ideal"`` (constant-speed drive).
        """
        if self._drive(drive) == "coupled":
            w, phi, _ = coupled_modes(self.coupled(angle), count)
        else:
            Mq, Kq = self.matrices(angle)
            w, phi = generalized_modes(Mq, Kq, count)
        return w / (2 * math.pi), self.T @ phi

    def natural_frequencies(self, angle: float = 0.0, count: int = 5, *, drive: str | None = None) -> np.ndarray:
        """The ``count`` lowest (elastic) natural frequencies [Hz] at crank angle ``angle``."""
        return self.modes(angle, count, drive=drive)[0]

    def sweep(self, angles: Any = None, count: int = 5, *, shapes: bool = True, drive: str | None = None
              ) -> ModeSweep:
        """Natural frequencies (and, with ``shapes``, mode shapes) over the crank cycle
        (default 360 equally spaced angles).

        With the motor (``drive="coupled"``, the default) these are the elastic modes of the
        coupled rotor–linkage operator and the sweep carries the rigid rotation mode apart
        (:class:`~motorlink.model.modal.RigidMode`); ``drive="ideal"`` gives the constant-speed
        drive's modes (of the same DOFs).
        """
        th = np.linspace(0, 2 * np.pi, 360, endpoint=False) if angles is None else np.atleast_1d(
            np.asarray(angles, float))
        drive = self._drive(drive)
        rigid = None
        psi = None
        if drive == "coupled":
            op = self.coupled(th)
            w, phi, psi = coupled_modes(op, count, vectors=shapes)
            rigid = RigidMode(inertia=op.J, rotor_inertia=op.J0, electromechanical_damping=op.c_e,
                              slip=self.kloss.operating_slip, torque_slope=self.kloss.torque_slope)
        else:
            Mq, Kq = self.matrices_over(th)
            w, phi = generalized_modes(Mq, Kq, count, vectors=shapes)
        return ModeSweep(th, w / (2 * math.pi), None if phi is None else self.T @ phi, self.dofmap.labels,
                         self.design.name, self.include_motor, self, drive=drive, rigid_mode=rigid,
                         rotor_angle=psi)

    def mode_sweep(self, angles: Any = None, count: int = 5, *, shapes: bool = True, drive: str | None = None
                   ) -> ModeSweep:
        """Alias of :meth:`sweep`."""
        return self.sweep(angles, count, shapes=shapes, drive=drive)

    # -- forcing and coupling ---------------------------------------------------------
    def kinematic_coefficients(self, angles: Any) -> tuple[np.ndarray, np.ndarray]:
        """U_ω, U_ε of Eq. (30) at the crank angles (n_angles, n)."""
        return kinematic_coefficients(self.fourbar, self.dofmap, angles)

    def self_excitation(self, terms: int | None = None, *, samples: int = 256, theta0: float = 0.0,
                        mass: str = "configuration") -> FourierForce:
        """The Fourier series of Q = −M U_ω(θ2) Ω1² over the crank cycle (Eq. 29-32).

        ``mass="configuration"`` (default) uses M(θ2) at each angle; ``"frozen"`` the
        mass matrix frozen at θ0, consistent with a frozen-matrix Eq. (34).
        """
        N = self.design.options.fourier_terms if terms is None else terms
        if mass == "configuration":
            mass_at = self._mass_over  # noqa: E731
        elif mass == "frozen":
            M0 = self.matrices(theta0, independent=False)[0]
            mass_at = lambda th: np.broadcast_to(M0, (np.size(th),) + M0.shape)  # noqa: E731
        else:
            raise DesignError(f"mass = {mass!r}: must be 'configuration' or 'frozen'")
        return self_excitation_force(
            mass_at,
            self.fourbar,
            self.dofmap,
            self.design.operating.crank_speed,
            N,
            samples=samples,
            theta0=theta0,
        )

    def _matrices_kind(self, matrices: str, angle: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if matrices == "frozen":
            M, K = self.matrices(angle, independent=False)
            Ue = self.kinematic_coefficients(angle)[1][0]
        elif matrices == "averaged":
            M, K = self.averaged(independent=False)
            th = 2 * np.pi * np.arange(360) / 360
            Ue = self.kinematic_coefficients(th)[1].mean(axis=0)
        else:
            raise DesignError(f"matrices = {matrices!r}: must be 'frozen' or 'averaged'")
        return M, K, Ue

    def _mass_over(self, th: np.ndarray) -> np.ndarray:
        """U-space M at the sample angles ``th``; the last call is kept, so that the linkage load and
        the rotor-row torque of one modal reduction share one assembly sweep."""
        key = (th.size, float(th[0]), float(th[-1]))
        if getattr(self, "_mass_cache", (None,))[0] != key:
            self._mass_cache = (key, self.matrices_over(th, independent=False)[0])
        return self._mass_cache[1]

    def rotor_inertia_torque(self, terms: int | None = None, *, samples: int = 256, theta0: float = 0.0
                             ) -> FourierForce:
        """The rotor row's share of the inertia load, −U_εᵀ M(θ2) U_ω(θ2) Ω1² (the torque the
        rigid mechanism needs to keep turning at Ω1; zero mean), as a one-entry Fourier series
        in kΩ1 (θ2 = θ0 + Ω1 t)."""
        N = self.design.options.fourier_terms if terms is None else terms
        samples = max(samples, 4 * N + 4)
        th = theta0 + 2 * np.pi * np.arange(samples) / samples
        M = self._mass_over(th)
        Uw, Ue = self.kinematic_coefficients(th)
        Ue = rotor_kinematic_vector(Ue, self.dofmap)
        W = self.design.operating.crank_speed
        tq = -np.einsum("ai,aij,aj->a", Ue, M, Uw)[:, None] * W**2
        mean, amp, ph = fourier_series(tq, N)
        return FourierForce(W, theta0, mean, amp, ph, ("theta",))

    def modal(self, count: int = 5, *, angle: float = 0.0, matrices: str = "frozen", terms: int | None = None,
              drive: str | None = None, parametric_samples: int = 64) -> ModalSystem:
        """The modal equations (Eq. 36) with ``count`` retained modes.

        ``matrices="frozen"`` takes M, K, U_ε at crank angle ``angle``; ``"averaged"``
        their cycle averages.  The self-excitation force is the configuration-dependent
        one (Fourier series over the cycle, crank angle θ0 = ``angle`` at t = 0).

        With the motor (``drive="coupled"``, default) the modes are the elastic modes of the
        coupled rotor–linkage operator (:mod:`motorlink.model.rotor`): the rotor coupling is
        exact in the O(1) operator, the rotor row's inertia torque and the electromechanical
        damping are projected with the rotor-angle parts ψ_θ, and the variation of the coupled
        operator over the crank cycle (projected on the frozen modes) is kept as the parametric
        terms of :attr:`ModalSystem.parametric` (frozen matrices only).
        """
        drive = self._drive(drive)
        if drive == "ideal":
            M, K, Ue = self._matrices_kind(matrices, angle)
            force = self.self_excitation(terms, theta0=angle)
            return modal_reduction(
                M=M, K=K, T=self.T, coupling=self.coupling, U_eps=Ue, force=force, count=count,
                damping_kind=self.design.options.damping_kind, damping_ratio=self.design.options.damping_ratio,
                angle=angle if matrices == "frozen" else float("nan"), matrices=matrices,
                design_name=self.design.name, labels=self.dofmap.labels,
            )
        if matrices == "frozen":
            op = self.coupled(angle)
            th = angle + 2 * np.pi * np.arange(parametric_samples) / parametric_samples
            cycle = self.coupled(th)
        elif matrices == "averaged":
            th = 2 * np.pi * np.arange(360) / 360
            ops = self.coupled(th)
            op = CoupledOperator(ops.Mq.mean(0), ops.Kq.mean(0), ops.m.mean(0), np.asarray(ops.J.mean()),
                                 ops.J0, ops.c_e, ops.tau)
            cycle = None
        else:
            raise DesignError(f"matrices = {matrices!r}: must be 'frozen' or 'averaged'")
        return coupled_modal_reduction(
            op=op, T=self.T, coupling=self.coupling, force=self.self_excitation(terms, theta0=angle),
            rotor_torque=self.rotor_inertia_torque(terms, theta0=angle), count=count,
            damping_kind=self.design.options.damping_kind, damping_ratio=self.design.options.damping_ratio,
            angle=angle if matrices == "frozen" else float("nan"), matrices=matrices, cycle=cycle,
            magnetic=self.magnetic_forcing(theta0=angle), motor_dofs=self.dofmap.motor[:2],
            design_name=self.design.name, labels=self.dofmap.labels,
        )

    def _air_gap(self) -> dict | None:
        """The exact air-gap force and torque for the coupled equations (eccentricity/unbalance)."""
        m = self.design.motor
        if not m.air_gap_path:
            return None
        em = self.element_models.motor
        args = _motor_args(m)
        w0 = float(self.design.magnetic_frequency) / 2.0
        return {"force": em.magnetic_force, "torque": em.torque, "args": args, "omega0": w0, "slip": m.slip,
                "motor": m, "g1": float(em.torque(0.0, 0.0, 0.0, *args, w0, m.slip))}

    def magnetic_forcing(self, *, theta0: float = 0.0) -> MagneticForcing | None:
        """The imposed eccentricity / unbalance forcing (:mod:`motorlink.model.magnetic_path`),
        None without the motor or when the design has neither."""
        m = self.design.motor
        if not self.include_motor or not m.air_gap_path:
            return None
        return magnetic_forcing(self.design, self.element_models, theta0=theta0)

    def equations(self, kind: str = "frozen", *, angle: float = 0.0, matrices: str = "frozen",
                  include_mean_force: bool = False) -> Any:
        """Eq. (34) of the IDEAL constant-speed drive as a CasADi Function ``(t, U, dU) -> ddU``
        (global DOFs U); with a finite rotor inertia use :meth:`coupled_equations`.

        ``kind="frozen"``: constant matrices (``matrices`` = "frozen" at ``angle`` or
        "averaged") and the Fourier series of the self-excitation force;
        ``kind="configuration"``: M(θ2), K(θ2), U_ω, U_ε at θ2 = angle + Ω1 t.
        """
        M, K, Ue = self._matrices_kind(matrices, angle)
        C, _ = self.damping(self.T.T @ M @ self.T, self.T.T @ K @ self.T)
        if kind == "frozen":
            return equations_of_motion(
                dofmap=self.dofmap, coupling=self.coupling, damping=C, kind="frozen", M=M, K=K, U_eps=Ue,
                force=self.self_excitation(theta0=angle), include_mean_force=include_mean_force,
            )
        return equations_of_motion(
            dofmap=self.dofmap, coupling=self.coupling, damping=C, kind=kind, assembly=self.assembly, p=self.p,
            fourbar=self.fourbar, crank_speed=self.design.operating.crank_speed, theta0=angle,
        )

    def coupled_equations(self, kind: str = "frozen", *, angle: float = 0.0, include_mean_force: bool = False
                          ) -> Any:
        """The coupled Eq. (34) with the rotor angle as a state, a CasADi Function ``(t, x) -> xdot``
        with ``x = [q, δ, q̇, δ̇, T_d]`` (:mod:`motorlink.model.coupled_motion`; θ = angle + Ω1t + δ).

        ``kind="frozen"``: M, K, m, J at ``angle`` and the inertia loads as their Fourier series;
        ``kind="configuration"``: everything at the actual rotor angle θ.
        """
        if not self.include_motor:
            raise DesignError("coupled equations need the motor element; without it the drive is ideal "
                              "(use equations())")
        op = self.coupled(angle)
        o = self.design.options
        C = coupled_damping(op, o.damping_kind, o.damping_ratio)
        common = dict(dofmap=self.dofmap, coupling=self.coupling, damping=C, c_e=self.kloss.damping,
                      tau=self.kloss.rotor_time_constant, magnetic=self._air_gap())
        if kind == "frozen":
            return coupled_equations_of_motion(
                **common, kind="frozen", op=op, force=self.self_excitation(theta0=angle),
                rotor_torque=self.rotor_inertia_torque(theta0=angle), include_mean_force=include_mean_force)
        return coupled_equations_of_motion(
            **common, kind=kind, b=self._shaft_b, assembly=self.assembly, p=self.p, fourbar=self.fourbar,
            crank_speed=self.design.operating.crank_speed, theta0=angle)

    # -- text -------------------------------------------------------------------------
    def summary(self) -> str:
        """Readable description with the first natural frequencies at crank angle 0."""
        f = self.natural_frequencies(0.0, min(5, self.dofmap.n_independent))
        pr = self.properties["crank"]
        return "\n".join(
            [
                f"MotorLinkageSystem {self.design.name!r} ({'with' if self.include_motor else 'without'} the motor)",
                f"  {self.fourbar}",
                f"  {self.dofmap}",
                f"  links: E_x = {pr.modulus / 1e9:.4g} GPa, rho = {pr.density:.5g} kg/m^3, "
                f"rhoA = {pr.mass_per_length:.4g} kg/m, EI = {pr.EI:.4g} N m^2",
                f"  crank root {self.design.linkage.crank_root}, rocker-root curvature {self.rocker_root_curvature}",
                f"  {self.coupling}",
                "  natural frequencies at crank angle 0: " + ", ".join(f"{x:.2f}" for x in f) + " Hz",
            ]
        )

    __str__ = summary

    def __repr__(self) -> str:
        return f"MotorLinkageSystem({self.design.name!r}, n={self.n}, include_motor={self.include_motor})"


def build_system(design: Any, **kw: Any) -> MotorLinkageSystem:
    """:class:`MotorLinkageSystem` of a Design, preset name or path."""
    return MotorLinkageSystem.from_design(design, **kw)


def check_motor_option(system: MotorLinkageSystem, include_motor: bool | None) -> MotorLinkageSystem:
    """``system`` when it was built with the motor option asked for (None: any), else DesignError.

    For functions that take a system a caller already built instead of building one."""
    if include_motor is not None and bool(system.include_motor) != bool(include_motor):
        raise DesignError(f"system.include_motor = {system.include_motor!r} but include_motor = {include_motor!r}: "
                          "pass the system built with the motor option asked for, or no system")
    return system


def load_any_design(design: Any) -> Any:
    """A Design as is, or :func:`motorlink.design.load_design` of a preset name / path."""
    if hasattr(design, "linkage") and hasattr(design, "motor"):
        return design
    return load_design(str(design))


def parse_angles(text: str) -> np.ndarray:
    """``"START:STOP:STEP"`` in degrees (STOP excluded, as Python's range) → radians;
    a single number or a comma list is accepted too."""
    check_angle_text(text)  # the count before arange allocates it (issue 12 §5)
    try:
        if ":" in text:
            parts = [float(x) for x in text.split(":")]
            if len(parts) != 3:
                raise ValueError
            start, stop, step = parts
            if step <= 0 or stop <= start:
                raise ValueError
            deg = np.arange(start, stop - 1e-9 * step, step)
        else:
            deg = np.array([float(x) for x in text.split(",")])
    except ValueError:
        raise DesignError(f"angles = {text!r}: must be START:STOP:STEP in degrees with STEP > 0 and STOP > START, "
                          "or a comma-separated list") from None
    return np.radians(deg)
