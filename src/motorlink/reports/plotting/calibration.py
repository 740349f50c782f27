"""Figures of a frequency calibration (:class:`motorlink.model.calibration.CalibrationResult`)."""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .style import COLORS, new_figure, save_figure

if TYPE_CHECKING:
    from pathlib import Path

    from ...model.calibration import CalibrationResult

__all__ = ["plot_calibration"]


def plot_calibration(result: CalibrationResult, path: str | Path | None = None, *, ax: Any = None) -> Any:
    """Target, initial and fitted natural frequencies per mode (grouped bars).

    With ``path``: save it (see :func:`.style.save_figure`). Returns the figure.
    """
    if ax is None:
        fig, ax = new_figure()
    else:
        fig = ax.figure
    x = np.arange(len(result.modes))
    for j, (lab, y) in enumerate((("target", result.target_hz), ("initial", result.initial_hz),
                                  ("fitted", result.fitted_hz))):
        ax.bar(x + (j - 1) * 0.27, y, 0.27, label=lab, color=COLORS[j])
    ax.set_xticks(x, [f"mode {m}" for m in result.modes])
    ax.set_ylabel("natural frequency [Hz]")
    ax.set_title(f"calibration of {result.initial_design.name}: " + ", ".join(result.free))
    ax.legend()
    if path is not None:
        save_figure(fig, path)
    return fig
