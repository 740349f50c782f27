"""Eccentricity and unbalance: the magnetic forcing of the rotor (issue 11; Eq. 4, 22-23, 33).

The air-gap eccentricity is E(t) = E0(t) + (U1, U2) with the imposed part

    E0(t) = e_s (cos β_s, sin β_s) + e_d (cos(θ + β_d), sin(θ + β_d)),   θ = θ0 + Ω1 t

(static, fixed in the stator; dynamic, turning with the rotor: the crank is read as directly on
the shaft, so the rotor angle is the crank angle θ). The magnetic co-energy series N12 of Eq. (4)
is symbolic to any order (:mod:`motorlink.symbolic.motor_element`); its force f = ∂N12/∂u and
torque T_e = ∂N12/∂φ1 are evaluated about E0(t):

* the pull force f(t, E0) on U1, U2 — at order 2 exactly −K01(t)E0 (Eq. 33): a constant part
  (unbalanced magnetic pull) and Ω0-modulated parts, and with dynamic eccentricity lines at
  Ω1, Ω0 ± Ω1;
* the stiffness about E0, −∂f/∂u — at order 2 K01(t) itself, whatever E0 (the paper's term);
* the torque pulsation (1 − s)(T_e(t, E0) − g1) on the rotor angle (E0ᵀQ(t)E0 at order 2) and
  the linear coupling (1 − s)∂T_e/∂u·U (2E0ᵀQ(t)U), kept in the full time integration;
* the unbalance m_u r_u Ω1² (cos θ, sin θ) on U1, U2.

The forcing is a function of the stator phase ω0 t (Ω0 = 2ω0) and of θ; :func:`magnetic_forcing`
samples it on a grid of both phases and returns its lines a ω0 + n Ω1 (2-D FFT, exact for the
trigonometric polynomial the series is). With P = 1 (Eq. 4 as printed) only even a occur: the
lines are mΩ0 + nΩ1.

Hands :class:`MagneticForcing` to :mod:`motorlink.model.modal` (its modal projection) and the
exact force/torque to :mod:`motorlink.model.coupled_motion`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .coupling import _motor_args

if TYPE_CHECKING:
    import pandas as pd
    from numpy.typing import ArrayLike

    from ..design.specs import Design, MotorSpec
    from ..symbolic.models import ElementModels


__all__ = ["MagneticForcing", "imposed_eccentricity", "magnetic_forcing", "line_label"]


def imposed_eccentricity(motor: MotorSpec, theta: ArrayLike) -> np.ndarray:
    """E0 (…, 2) [m] at rotor angles ``theta`` [rad] (global X, Y)."""
    e = motor.eccentricity
    th = np.asarray(theta, float)
    x = e.static * math.cos(e.static_angle) + e.dynamic * np.cos(th + e.dynamic_angle)
    y = e.static * math.sin(e.static_angle) + e.dynamic * np.sin(th + e.dynamic_angle)
    return np.stack([x, y], axis=-1)


def line_label(a: int, n: int) -> str:
    """``"Omega0 - Omega1"`` for a ω0 + n Ω1 with a even (a/2 Ω0); ``"omega0"`` multiples when odd."""
    parts = []
    if a:
        if a % 2 == 0:
            m = a // 2
            parts.append("Omega0" if m == 1 else f"{m}*Omega0")
        else:
            parts.append("omega0" if a == 1 else f"{a}*omega0")
    if n:
        term = "Omega1" if abs(n) == 1 else f"{abs(n)}*Omega1"
        if parts:
            parts.append(("+ " if n > 0 else "- ") + term)
        else:
            parts.append(term if n > 0 else "-" + term)
    return " ".join(parts) if parts else "0"


@dataclass(frozen=True)
class MagneticForcing:
    """Lines of the imposed magnetic and unbalance forcing.

    Attributes
    ----------
    lines : ((a, n), …): frequencies a ω0 + n Ω1 [rad/s] (a ≥ 0; n > 0 when a = 0).
    force : (L, 2) complex: the force on (U1, U2) is Σ Re(force_l e^{i w_l t}) (+ ``mean_force``).
    torque : (L,) complex: the torque on the rotor angle likewise (+ ``mean_torque``).
    mean_force : (2,) the static pull [N].   mean_torque : [N m].
    omega0 : ω0 [rad/s] (Ω0 = 2ω0).   crank_speed : Ω1 [rad/s].
    """

    lines: tuple[tuple[int, int], ...]
    force: np.ndarray
    torque: np.ndarray
    mean_force: np.ndarray
    mean_torque: float
    omega0: float
    crank_speed: float

    def frequencies(self) -> np.ndarray:
        """w_l [rad/s]."""
        return np.array([a * self.omega0 + n * self.crank_speed for a, n in self.lines], float)

    def labels(self) -> list[str]:
        """``["Omega0 - Omega1", …]``."""
        return [line_label(a, n) for a, n in self.lines]

    @property
    def empty(self) -> bool:
        """No imposed forcing at all."""
        return not self.lines and not np.any(self.mean_force) and self.mean_torque == 0.0

    def evaluate(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Force (…, 2) and torque (…) at times t (the series)."""
        t = np.asarray(t, float)
        w = self.frequencies()
        ph = np.exp(1j * t[..., None] * w)
        f = np.real(ph @ self.force) + self.mean_force
        tq = np.real(ph @ self.torque) + self.mean_torque
        return f, tq

    def to_frame(self) -> pd.DataFrame:
        """One row per line: label, frequency [Hz], |F_x|, |F_y| [N], |T| [N m]."""
        import pandas as pd

        return pd.DataFrame({"line": self.labels(), "frequency_hz": self.frequencies() / (2 * math.pi),
                             "force_x_N": np.abs(self.force[:, 0]), "force_y_N": np.abs(self.force[:, 1]),
                             "torque_N_m": np.abs(self.torque)})

    def __str__(self) -> str:
        if self.empty:
            return "MagneticForcing: none (no eccentricity, no unbalance)"
        top = np.argsort(-np.abs(self.force).max(axis=1))[:4] if self.lines else []
        big = ", ".join(f"{self.labels()[i]} {np.abs(self.force[i]).max():.3g} N" for i in top)
        return (f"MagneticForcing: static pull {np.hypot(*self.mean_force):.4g} N, {len(self.lines)} lines"
                + (f" (largest {big})" if big else ""))


def magnetic_forcing(design: Design, element_models: ElementModels, *, theta0: float = 0.0, samples: int = 16,
                     relative_cutoff: float = 1e-9) -> MagneticForcing:
    """The lines of the pull force, torque pulsation and unbalance of ``design`` (module docstring).

    ``samples`` points per phase (stator phase over one period of ω0, rotor angle over a turn);
    lines smaller than ``relative_cutoff`` of the largest are dropped (FFT round-off).
    """
    m = design.motor
    W1 = float(design.operating.crank_speed)
    w0 = float(design.magnetic_frequency) / 2.0
    args = _motor_args(m)
    f_mag = element_models.motor.magnetic_force
    Te = element_models.motor.torque
    S = int(samples)
    tk = 2 * math.pi / w0 * np.arange(S) / S  # stator phase ω0 t over one period
    phi = 2 * math.pi * np.arange(S) / S  # rotor angle θ − θ0 over a turn
    E0 = imposed_eccentricity(m, theta0 + phi)  # (S, 2)
    g1 = float(Te(0.0, 0.0, 0.0, *args, w0, m.slip))
    F = np.zeros((S, S, 2))
    T = np.zeros((S, S))
    fmap = f_mag.map(S * S)
    tmap = Te.map(S * S)
    tt = np.repeat(tk, S)
    ex = np.tile(E0[:, 0], S)
    ey = np.tile(E0[:, 1], S)
    reps = [np.full(S * S, a) for a in (*args, w0, m.slip)]
    F = np.array(fmap(tt, ex, ey, *reps)).T.reshape(S, S, 2)
    T = (1.0 - m.slip) * (np.array(tmap(tt, ex, ey, *reps)).ravel().reshape(S, S) - g1)
    unb = m.unbalance * W1**2
    F[..., 0] += unb * np.cos(theta0 + phi)[None, :]
    F[..., 1] += unb * np.sin(theta0 + phi)[None, :]
    # 2-D FFT: x[k, j] = Σ c[a, n] e^{i(2π a k/S + 2π n j/S)}, a over ω0 t, n over θ − θ0
    cF = np.fft.fft2(F, axes=(0, 1)) / (S * S)
    cT = np.fft.fft2(T) / (S * S)
    lines, fl, tl = [], [], []
    scale = max(np.abs(cF).max(), 1e-300)
    tscale = max(np.abs(cT).max(), 1e-300)
    half = S // 2
    for a in range(0, half):
        for n in range(-half + 1, half):
            if a == 0 and n <= 0:
                continue
            cf = 2 * cF[a % S, n % S]
            ct = 2 * cT[a % S, n % S]
            if np.abs(cf).max() <= relative_cutoff * scale and abs(ct) <= relative_cutoff * tscale:
                continue
            lines.append((a, n))
            fl.append(cf)
            tl.append(ct)
    if lines:
        # the rotor angle is θ0 + Ω1 t: the phase θ0 is already in the samples; the line at
        # a ω0 + n Ω1 is Re(C e^{i(a ω0 + n Ω1) t})
        order = np.argsort([a * w0 + n * W1 for a, n in lines])
        lines = [lines[i] for i in order]
        fl = [fl[i] for i in order]
        tl = [tl[i] for i in order]
    return MagneticForcing(tuple(lines), np.array(fl, complex).reshape(-1, 2), np.array(tl, complex),
                           np.real(cF[0, 0]), float(np.real(cT[0, 0])), w0, W1)
