"""Figures of the modal analysis: natural frequencies over the crank cycle, and a mode
shape drawn on the mechanism (Fig. 7 geometry; NOTES.md item 18).

Called by :meth:`motorlink.model.modal.ModeSweep.plot` and ``.plot_mode``.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from .style import COLORS, STABLE, new_figure, save_figure

__all__ = ["plot_frequency_sweep", "plot_mode_shape", "beam_deflection", "plot_modal_forces", "plot_force_spectrum"]


def plot_frequency_sweep(sweep: Any, path: Any = None, *, reference_hz: Any = None, ax: Any = None) -> Any:
    """Natural frequencies [Hz] against the crank angle [deg], one line per mode.

    ``reference_hz``: optional horizontal lines (e.g. the paper's published values).
    Returns the figure (written as PDF + PNG to ``path`` when given, then closed).
    """
    if ax is None:
        fig, ax = new_figure()
    else:
        fig = ax.figure
    deg = np.degrees(sweep.angles)
    freq = np.asarray(sweep.frequencies_hz)
    if deg.size > 2:  # a sweep over the whole cycle closes at 360 deg (the frequencies are periodic)
        step = float(np.median(np.diff(deg)))
        if abs(deg[0] + 360.0 - deg[-1] - step) <= 1e-6 * 360:
            deg, freq = np.append(deg, deg[0] + 360.0), np.vstack([freq, freq[:1]])
    for r in range(sweep.count):
        ax.plot(deg, freq[:, r], color=COLORS[r % len(COLORS)], label=f"mode {r + 1}",
                marker="o" if deg.size <= 40 else None, markersize=3, **STABLE)
    if reference_hz is not None:
        for j, f in enumerate(np.atleast_1d(reference_hz)):
            ax.axhline(f, color="0.4", linestyle=":", linewidth=1.0, label="paper" if j == 0 else None)
    ax.set_xlabel("crank angle $\\theta_2$ [deg]")
    ax.set_ylabel("natural frequency [Hz]")
    ax.set_xlim(deg.min(), max(deg.max(), deg.min() + 1e-9))
    if deg.size > 1 and deg.max() - deg.min() > 90:
        ax.set_xticks(np.arange(0, 361, 60))
    ax.set_yscale("log")
    motor = "with" if sweep.include_motor else "without"
    ax.set_title(f"{sweep.design_name}: natural frequencies over the crank cycle ({motor} the motor)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    if path is not None:
        save_figure(fig, path)
    return fig


def beam_deflection(xi: np.ndarray, length: float, u_local: np.ndarray, shape_functions: Any) -> tuple[np.ndarray, np.ndarray]:
    """Axial and transverse deflection along an element from its local DOFs (paper shape
    functions through the symbolic ``beam_shape`` Function)."""
    du, dw = [], []
    for x in xi:
        Nu, Nw = shape_functions(float(x), length)
        du.append(float((np.array(Nu) @ u_local).item()))
        dw.append(float((np.array(Nw) @ u_local).item()))
    return np.array(du), np.array(dw)


def plot_mode_shape(system: Any, angle: float, shape: np.ndarray, *, mode: int = 1, frequency_hz: float | None = None,
                    path: Any = None, scale: float | None = None, ax: Any = None) -> Any:
    """Draw the mechanism at crank angle ``angle`` and a mode shape (U-space vector) on it."""
    if ax is None:
        fig, ax = new_figure(width=6.0, height=4.0)
    else:
        fig = ax.figure
    fb = system.fourbar
    st = fb.solve(np.array([angle]))
    O2, A, B, O4 = np.zeros(2), st.A[0], st.B[0], st.O4[0]
    ax.plot(*np.array([O2, A, B, O4]).T, color="0.6", linewidth=2.5, label="undeformed", solid_capstyle="round")
    ax.plot([O2[0], O4[0]], [0, 0], color="0.3", linewidth=1.0, linestyle="--")
    shp = np.asarray(shape, float)
    sf = system.element_models.beam.shape_functions
    xi = np.linspace(0, 1, 21)
    ends = {"crank": (O2, A), "coupler": (A, B), "rocker": (B, O4)}
    paths = []
    for e in system.dofmap.elements:
        P0, P1 = ends[e.link]
        ang = math.atan2(*(P1 - P0)[::-1])
        c, s = math.cos(ang), math.sin(ang)
        ug = np.array([shp[k] if k >= 0 else 0.0 for k in e.dofs])
        R = np.eye(8)
        for o in (0, 4):
            R[o:o + 2, o:o + 2] = [[c, s], [-s, c]]
        du, dw = beam_deflection(xi, e.length, R @ ug, sf)
        pts = P0 + np.outer(e.s0 + (e.s1 - e.s0) * xi, P1 - P0)
        paths.append((pts, du, dw, np.array([c, s]), np.array([-s, c])))
    dmax = max(np.max(np.hypot(du, dw)) for _, du, dw, _, _ in paths) or 1.0
    if scale is None:
        scale = 0.12 * max(fb.frame, fb.coupler) / dmax
    for j, (pts, du, dw, ex, ey) in enumerate(paths):
        q = pts + scale * (np.outer(du, ex) + np.outer(dw, ey))
        ax.plot(q[:, 0], q[:, 1], color=COLORS[0], label="deformed (mode shape)" if j == 0 else None, **STABLE)
    ax.plot(*np.array([O2, O4]).T, "k^", markersize=7)
    ax.text(0.02, 0.97, f"largest deflection drawn {0.12 * max(fb.frame, fb.coupler) * 1e3:.0f} mm\n"
            f"(mass-normalised shape × {scale:.3g})", transform=ax.transAxes, va="top", ha="left", fontsize=6,
            color="0.3")
    ax.set_aspect("equal")
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    f = f", {frequency_hz:.2f} Hz" if frequency_hz is not None else ""
    ax.set_title(f"{system.design.name}: mode {mode}{f} at crank angle $\\theta_2$ = {math.degrees(angle):.0f}°")
    ax.legend(loc="lower right", fontsize=6)
    if path is not None:
        save_figure(fig, path)
    return fig


def _spectrum(ax: Any, f_hz: np.ndarray, amps: np.ndarray, labels: list[str]) -> None:
    width = 0.8 * (f_hz[1] - f_hz[0] if f_hz.size > 1 else 1.0) / max(len(labels), 1)
    for j, lab in enumerate(labels):
        ax.bar(f_hz + (j - (len(labels) - 1) / 2) * width, amps[:, j], width, color=COLORS[j % len(COLORS)], label=lab)
    ax.set_yscale("log")
    ax.set_xlabel("frequency k Ω1 [Hz]")
    ax.legend(loc="upper right")


def plot_modal_forces(modal: Any, path: Any = None) -> Any:
    """|F0Dk| of each retained mode against k Ω1 (Eq. 36), with the natural frequencies."""
    fig, ax = new_figure()
    N = modal.F0D.shape[0]
    f = np.arange(1, N + 1) * modal.crank_speed / (2 * math.pi)
    _spectrum(ax, f, np.maximum(modal.F0D_amplitude, 1e-300), [f"mode {r + 1}" for r in range(modal.count)])
    for r, fr in enumerate(modal.frequencies_hz):
        if fr <= f.max() * 1.05:
            ax.axvline(fr, color=COLORS[r % len(COLORS)], linestyle=":", linewidth=1.0)
    ax.set_ylabel("|F0Dk| [modal force]")
    ax.set_title(f"{modal.design_name}: modal self-excitation force (N = {N})")
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_force_spectrum(force: Any, path: Any = None, *, dofs: int = 4) -> Any:
    """F_Dk (Eq. 32) of the most loaded DOFs against k Ω1."""
    fig, ax = new_figure()
    top = np.argsort(-force.amplitude.max(axis=0))[:dofs]
    labels = force.labels or tuple(f"U{i + 1}" for i in range(force.mean.size))
    f = np.arange(1, force.terms + 1) * force.crank_speed / (2 * math.pi)
    _spectrum(ax, f, np.maximum(force.amplitude[:, top], 1e-300), [labels[i] for i in top])
    ax.set_ylabel("F_Dk [N or N m]")
    ax.set_title("self-excitation inertia force, Fourier amplitudes (Eq. 32)")
    if path is not None:
        save_figure(fig, path)
    return fig
