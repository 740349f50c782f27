"""Figures of the main job's stages (``motorlink analyze``), drawn from their typed results.

The frequency sweeps with and without the motor side by side (the paper's values as
reference lines), the first mode shapes on the mechanism, the nonzero pattern of the
assembled M and K (Eq. 19) and the harmonics of the modal self-excitation force (Eq. 32).
Each returns the matplotlib Figure; the caller saves it.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from .frequencies import plot_frequency_sweep, plot_mode_shape
from .style import COLORS, new_figure

__all__ = ["plot_sweeps", "plot_mode_shapes", "plot_structure", "plot_modal_forcing"]


def plot_sweeps(modes: Any, reference_hz: Any = None) -> Any:
    """Both sweeps of a :class:`~motorlink.analysis.main_job.ModesStage` on one figure."""
    fig, axes = new_figure(1, 2, width=7.0, height=3.4, sharey=True)
    for ax, (kind, sw) in zip(axes, modes.sweeps.items()):
        plot_frequency_sweep(sw, None, reference_hz=reference_hz, ax=ax)
        ax.set_title(kind.replace("_", " "))
    return fig


def plot_mode_shapes(modes: Any) -> Any:
    """The first three mode shapes with the motor at the first crank angle."""
    s, sw = modes.system, modes.sweeps["with_motor"]
    fig, axes = new_figure(1, 3, width=7.2, height=2.9)
    for r, ax in enumerate(np.atleast_1d(axes)[: min(3, sw.count)]):
        plot_mode_shape(s, sw.angles[0], sw.shapes[0][:, r], mode=r + 1, frequency_hz=sw.frequencies_hz[0, r], ax=ax)
        ax.set_title(f"mode {r + 1}: {sw.frequencies_hz[0, r]:.1f} Hz\n" + ax.get_title().split(" at ")[-1]
                     if " at " in ax.get_title() else f"mode {r + 1}: {sw.frequencies_hz[0, r]:.1f} Hz")
    return fig


def plot_structure(modes: Any) -> Any:
    """The nonzero pattern of the assembled M and K + K01 (frozen) at crank angle 0 (Eq. 19)."""
    s = modes.system
    fig, axes = new_figure(1, 2, width=6.0, height=3.0)
    for ax, A, nm in zip(axes, modes.assembled, ("M", "K + K01 (frozen)")):
        A = np.abs(np.asarray(A))
        nz = A > 1e-12 * A.max()
        ax.spy(nz, markersize=3, color="#0072B2")
        ax.set_title(f"{nm}: {int(np.count_nonzero(nz))} nonzeros")
        ax.set_xticks(range(0, s.n, 4))
        ax.set_xticklabels([s.dofmap.labels[i] for i in range(0, s.n, 4)], fontsize=6)
        ax.set_yticks(range(0, s.n, 4))
        ax.set_yticklabels([s.dofmap.labels[i] for i in range(0, s.n, 4)], fontsize=6)
        ax.grid(False)
    return fig


def plot_modal_forcing(modal: Any, title: str = "") -> Any:
    """Bars of |F0Dk| per harmonic k and mode (log scale) of a ModalSystem (Eq. 32)."""
    amp = modal.F0D_amplitude
    fig, ax = new_figure(height=3.0)
    k = np.arange(1, amp.shape[0] + 1)
    w = 0.8 / modal.count
    for r in range(modal.count):
        ax.bar(k + (r - (modal.count - 1) / 2) * w, amp[:, r], width=w, color=COLORS[r % len(COLORS)],
               label=f"mode {r + 1}")
    ax.set_xlabel(r"harmonic $k$ of the crank speed (frequency $k\Omega_1$)")
    ax.set_ylabel(r"$|F_{0Dk}|$ (modal force)")
    ax.set_yscale("log")
    ax.set_xticks(k)
    ax.legend()
    ax.set_title(f"{title}: modal self-excitation force, Eq. (32), crank angle 0 at t = 0" if title else
                 "modal self-excitation force, Eq. (32), crank angle 0 at t = 0")
    return fig
