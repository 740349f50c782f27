"""Stages 3-4 of the main job: natural frequencies over the crank cycle and the modal equations.

:func:`modes_stage` assembles the system (Eq. 17-20, 28-34) with and without the motor
element and solves the eigenproblem at every crank angle of the settings (Eq. 35; NOTES.md
item 18), with the rigid mode of rotor and mechanism reported apart (model/rotor.py).
:func:`modal_stage` reduces the system with the motor at crank angle 0 to the modal equations
(Eq. 36: frequencies, damping, the harmonics F0Dk of the self-excitation force, Eq. 32) and,
when the design has a magnetic path (eccentricity or unbalance), its lines at the coupler
midpoint. Both hand typed results on; nothing here draws.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from ...model import build_system
from ..magnetic_response import magnetic_line_response

if TYPE_CHECKING:
    from ...design.specs import Design
    from ...model.modal import ModalSystem, ModeSweep
    from ...model.system import MotorLinkageSystem as System
    from ..magnetic_response import MagneticLineResponse
    from .settings import AnalysisSettings

__all__ = ["ModesStage", "ModalStage", "modes_stage", "modal_stage", "with_motor_option"]

#: The two systems of the sweep: with the motor element, and the linkage alone at constant speed.
KINDS: tuple[tuple[str, bool], ...] = (("with_motor", True), ("without_motor", False))


def with_motor_option(design: Design, include_motor: bool) -> Design:
    """``design`` with ``options.include_motor`` set (the same object when it already is)."""
    if design.options.include_motor == include_motor:
        return design
    return replace(design, options=replace(design.options, include_motor=include_motor))


@dataclass(frozen=True)
class ModesStage:
    """The natural frequencies over the crank cycle, with and without the motor.

    Attributes
    ----------
    systems : ``"with_motor"`` / ``"without_motor"`` -> the assembled System.
    sweeps : the same keys -> ModeSweep (frequencies and shapes at every crank angle).
    assembled : (M, K) of the system with the motor at crank angle 0, all DOFs (Eq. 19).
    """

    systems: dict[str, System]
    sweeps: dict[str, ModeSweep]
    assembled: tuple[np.ndarray, np.ndarray]

    @property
    def system(self) -> System:
        """The system with the motor element."""
        return self.systems["with_motor"]

    def to_frame(self, kind: str = "with_motor") -> pd.DataFrame:
        """``tables/frequencies_<kind>.csv``: frequencies at every crank angle."""
        return self.sweeps[kind].to_frame()

    def dofs_frame(self) -> pd.DataFrame:
        """``tables/dofs.csv``: every DOF of the assembled system and whether it is independent."""
        s = self.system
        return pd.DataFrame([{"dof": x.label, "kind": x.kind, "link": x.link, "s": x.s, "description": x.description,
                              "independent": i in s.dofmap.independent} for i, x in enumerate(s.dofmap.dofs)])

    def plot(self, reference_hz: Any = None) -> Any:
        """Both sweeps side by side, ``reference_hz`` (the paper's values) as reference lines."""
        from ...reports.plotting.main_job import plot_sweeps

        return plot_sweeps(self, reference_hz)

    def plot_shapes(self) -> Any:
        """The first three mode shapes at the first crank angle, drawn on the mechanism."""
        from ...reports.plotting.main_job import plot_mode_shapes

        return plot_mode_shapes(self)

    def plot_structure(self) -> Any:
        """The nonzero pattern of the assembled M and K (Eq. 19)."""
        from ...reports.plotting.main_job import plot_structure

        return plot_structure(self)

    def to_dict(self) -> dict[str, Any]:
        """``frequencies_hz`` (min, max, value at crank angle 0 per mode and kind) and the
        ``rigid_mode`` (when the motor's rotor turns with the mechanism) for ``summary.json``."""
        head = {}
        for kind, sw in self.sweeps.items():
            f = sw.frequencies_hz
            head[kind] = {f"mode{r + 1}": {"min": float(f[:, r].min()), "max": float(f[:, r].max()),
                                           "at_0_deg": float(f[0, r])} for r in range(sw.count)}
        out: dict[str, Any] = {"frequencies_hz": head}
        rm = self.sweeps["with_motor"].rigid_mode
        if rm is not None:
            out["rigid_mode"] = {**rm.to_dict(), "reflected_inertia_fraction":
                                 [float(rm.reflected_inertia_fraction.min()),
                                  float(rm.reflected_inertia_fraction.max())]}
        return out

    def summary(self) -> str:
        """The two sweeps, one after the other."""
        return "; ".join(str(sw) for sw in self.sweeps.values())


def modes_stage(design: Design, settings: AnalysisSettings) -> ModesStage:
    """Sweep the natural frequencies of ``design`` over the crank cycle, with and without the motor."""
    angles = np.radians(np.arange(0.0, 360.0, settings.angle_step_deg))
    systems, sweeps = {}, {}
    for kind, motor in KINDS:
        s = build_system(with_motor_option(design, motor))
        systems[kind] = s
        sweeps[kind] = s.sweep(angles, min(settings.sweep_modes, s.dofmap.n_independent))
    M, K = systems["with_motor"].matrices(0.0, independent=False)
    return ModesStage(systems, sweeps, (np.asarray(M), np.asarray(K)))


@dataclass(frozen=True)
class ModalStage:
    """The modal equations (Eq. 36) of the system with the motor at crank angle 0.

    Attributes
    ----------
    modal : the :class:`~motorlink.model.modal.ModalSystem`.
    magnetic : the magnetic path's lines at the coupler midpoint (``"off"``, and tuned onto
        omega_1 by moving Omega0: ``"Omega0"``, ``"Omega0 - Omega1"``), None without one.
    """

    modal: ModalSystem
    magnetic: dict[str, MagneticLineResponse] | None = None

    def to_frame(self) -> pd.DataFrame:
        """``tables/modal.csv``: the coefficients of the modal equations."""
        return self.modal.to_frame()

    def forcing_frame(self) -> pd.DataFrame:
        """``tables/modal_forcing.csv``: |F0Dk| and its phase per harmonic k and mode (Eq. 32)."""
        amp, ph = self.modal.F0D_amplitude, self.modal.F0D_phase
        rows: dict[str, Any] = {"k": np.arange(1, amp.shape[0] + 1)}
        for r in range(self.modal.count):
            rows[f"F0D_mode{r + 1}"] = amp[:, r]
            rows[f"phase_mode{r + 1}_rad"] = ph[:, r]
        return pd.DataFrame(rows)

    def plot(self, title: str = "") -> Any:
        """The harmonics of the modal self-excitation force |F0Dk| (Eq. 32)."""
        from ...reports.plotting.main_job import plot_modal_forcing

        return plot_modal_forcing(self.modal, title)

    def to_dict(self) -> dict[str, Any]:
        """``modal`` (frequencies, damping ratios, largest harmonic per mode) and, with a
        magnetic path, ``magnetic_lines_um`` for ``summary.json``."""
        modal = self.modal
        out: dict[str, Any] = {"modal": {
            "frequencies_hz": [float(x) for x in modal.frequencies_hz],
            "damping_ratios": [float(x) for x in modal.xi],
            "largest_F0D_harmonic": [int(x) for x in modal.F0D_amplitude.argmax(axis=0) + 1]}}
        if self.magnetic:
            off = self.magnetic["off"]
            out["magnetic_lines_um"] = {lb: float(x * 1e6) for lb, x in zip(off.labels, off.amplitudes_m)}
        return out

    def summary(self) -> str:
        """How many modes the modal equations keep."""
        return f"{self.modal.count} modes"


def modal_stage(design: Design, settings: AnalysisSettings, modes: ModesStage) -> ModalStage:
    """The modal equations of the swept system with the motor (``modes``) at crank angle 0."""
    s = modes.system
    modal = s.modal(min(settings.check_modes, s.dofmap.n_independent), angle=0.0, matrices="frozen")
    magnetic = None
    if modal.magnetic_lines:  # the magnetic path (eccentricity / unbalance): its lines at the coupler midpoint
        magnetic = {"off": magnetic_line_response(design)}
        for line in ("Omega0", "Omega0 - Omega1"):
            magnetic[line] = magnetic_line_response(design, tuned_to=(line, 1))
    return ModalStage(modal, magnetic)
