"""What the motor's magnetic field does to the linkage: the steady lines of the eccentricity and
unbalance forcing at the coupler midpoint (issue 11).

The imposed forcing (:mod:`motorlink.model.magnetic_path`) is a sum of lines a ω0 + n Ω1
(Ω0 = 2ω0). On the linear part of Eq. (36) on the coupled modes (frozen at the crank angle θ0,
all modes) each line has the steady amplitude

    η_r = F_r,l / (ω_r² − w_l² + i w_l C0)   (C0 the modal damping matrix, solved as a system)

and the coupler-midpoint deflection transverse to the coupler follows from the mode shapes.
This is the frequency-domain answer; :func:`motorlink.analysis.design_response.simulate_design`
gives the same lines by time integration (validated in tests/test_magnetic_path.py).
:func:`magnetic_line_response` also retunes the supply frequency so that a chosen line meets a
natural frequency ("tuned"), the worst case.

Hands :class:`MagneticLineResponse` to the CLI and the report.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..errors import DesignError
from ..model.magnetic_path import line_label

__all__ = ["MagneticLineResponse", "magnetic_line_response"]


@dataclass(frozen=True)
class MagneticLineResponse:
    """Steady amplitudes of the magnetic-forcing lines at the coupler midpoint.

    Attributes
    ----------
    design_name : the design.   angle : frozen crank angle [rad].
    labels, frequencies_hz, amplitudes_m : per line.
    magnetic_frequency_hz : Ω0 used [Hz] (retuned for ``tuned_to``; Ω0 is an input of the design).
    tuned_to : ``None`` or ``(label, mode)`` of the line placed on ω_mode.
    """

    design_name: str
    angle: float
    labels: tuple[str, ...]
    frequencies_hz: np.ndarray
    amplitudes_m: np.ndarray
    magnetic_frequency_hz: float
    tuned_to: tuple[str, int] | None = None

    def largest(self, family: str = "Omega0") -> tuple[str, float]:
        """(label, amplitude) of the largest line whose label contains ``family``."""
        idx = [i for i, lb in enumerate(self.labels) if family in lb]
        if not idx:
            return "", 0.0
        i = max(idx, key=lambda j: self.amplitudes_m[j])
        return self.labels[i], float(self.amplitudes_m[i])

    def to_frame(self) -> Any:
        """One row per line."""
        import pandas as pd

        return pd.DataFrame({"line": self.labels, "frequency_hz": self.frequencies_hz,
                             "amplitude_um": self.amplitudes_m * 1e6})

    def summary(self) -> str:
        """A short table in µm."""
        how = (f"Omega0 retuned to {self.magnetic_frequency_hz:.3f} Hz so that {self.tuned_to[0]} = omega{self.tuned_to[1]}"
               if self.tuned_to else f"Omega0 = {self.magnetic_frequency_hz:.3f} Hz")
        rows = [f"Magnetic lines at the coupler midpoint of {self.design_name!r} ({how}):"]
        for lb, f, a in zip(self.labels, self.frequencies_hz, self.amplitudes_m):
            rows.append(f"  {lb:<22} {f:9.3f} Hz  {a * 1e6:10.4g} um")
        return "\n".join(rows)

    __str__ = summary


def _midpoint_row(system: Any, angle: float) -> np.ndarray:
    """The row vector giving the coupler-midpoint deflection transverse to the coupler from U."""
    from ..model.kinematics import loop_angles

    els = [e for e in system.dofmap.elements if e.link == "coupler"]
    mid = min(els, key=lambda e: abs(e.s0 - 0.5))
    ix, iy = mid.dofs[0], mid.dofs[1]
    if abs(mid.s0 - 0.5) > 1e-9 or ix < 0:
        raise DesignError("the coupler mesh has no node at its midpoint (use an even number of coupler elements)")
    t3, _ = loop_angles(angle, *system.fourbar.lengths, branch=system.fourbar.branch)
    row = np.zeros(system.dofmap.n)
    row[ix], row[iy] = -math.sin(float(t3)), math.cos(float(t3))
    return row


def magnetic_line_response(design: Any, *, angle: float = 0.0, tuned_to: tuple[str, int] | None = None
                           ) -> MagneticLineResponse:
    """Steady coupler-midpoint amplitude of every eccentricity / unbalance line (module docstring).

    ``tuned_to = ("Omega0", 1)`` retunes Ω0 (``operating.magnetic_frequency``) so that the line
    meets ω1 (``"Omega0 - Omega1"``, ``"Omega0 + Omega1"`` likewise).
    """
    from ..model import build_system

    system = build_system(design)
    d = system.design
    if not system.include_motor:
        raise DesignError("the magnetic path needs the motor (include_motor = True)")
    if tuned_to is not None:
        label, mode = tuned_to
        n_of = {"Omega0": 0, "Omega0 - Omega1": -1, "Omega0 + Omega1": 1}
        if label not in n_of:
            raise DesignError(f"tuned_to = {tuned_to!r}: the line must be one of {sorted(n_of)}")
        w = system.natural_frequencies(angle, mode)[mode - 1] * 2 * math.pi
        W0 = w - n_of[label] * d.operating.crank_speed
        if W0 <= 0:
            raise DesignError(f"tuned_to = {tuned_to!r}: needs Omega0 = {W0 / (2 * math.pi):.4g} Hz <= 0")
        d = d.with_(operating=replace(d.operating, magnetic_frequency=W0))  # Ω0 as an input (paper note 14)
        system = build_system(d)
    ms = system.modal(system.dofmap.n_independent, angle=angle)
    if not ms.magnetic_lines:
        raise DesignError(f"design {d.name!r} has no eccentricity and no unbalance: no magnetic forcing lines "
                          "(set [motor.eccentricity] static/dynamic or [motor] unbalance)")
    row = _midpoint_row(system, angle) @ ms.phi  # (r,)
    w0 = float(d.magnetic_frequency) / 2.0
    W1 = float(d.operating.crank_speed)
    K0 = np.diag(ms.omega**2)
    amps, freqs, labels = [], [], []
    for (a, n), F in zip(ms.magnetic_lines, ms.magnetic_F0D):
        w = a * w0 + n * W1
        eta = np.linalg.solve(K0 - w * w * np.eye(ms.count) + 1j * w * ms.C0, F)
        amps.append(abs(row @ eta))
        freqs.append(w / (2 * math.pi))
        labels.append(line_label(a, n))
    return MagneticLineResponse(d.name, float(angle), tuple(labels), np.array(freqs), np.array(amps),
                                float(d.magnetic_frequency) / (2 * math.pi), tuned_to)
