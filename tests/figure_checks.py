"""Checks of what a matplotlib figure shows (issue 13: the figure tests checked only PNG byte counts).

A figure test draws the result without a path (so the Figure or Axes comes back open), then
checks that the axes hold the result's own numbers, with labelled axes (units in brackets or
parentheses) and a legend naming the curves. :func:`assert_png` is for the tests that are
about writing a file.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np

__all__ = ["axes_of", "labelled_lines", "legend_labels", "assert_axis_labels", "assert_has_line", "assert_png"]

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def axes_of(drawn: Any) -> list[Any]:
    """The Axes of what a ``plot`` returned: a Figure, one Axes, or an array/list of Axes."""
    if hasattr(drawn, "get_axes") and hasattr(drawn, "savefig"):  # a Figure
        return list(drawn.get_axes())
    if hasattr(drawn, "get_lines"):  # one Axes
        return [drawn]
    return [a for a in np.ravel(np.asarray(drawn, dtype=object))]


def labelled_lines(ax: Any) -> dict[str, Any]:
    """The Line2D objects of ``ax`` that carry a legend label (matplotlib names the others ``_child...``)."""
    return {ln.get_label(): ln for ln in ax.get_lines() if not ln.get_label().startswith("_")}


def legend_labels(ax: Any) -> list[str]:
    """The texts of the legend of ``ax`` (empty list when there is none)."""
    legend = ax.get_legend()
    return [] if legend is None else [t.get_text() for t in legend.get_texts()]


def assert_axis_labels(ax: Any, x_unit: str | None, y_unit: str | None) -> None:
    """Both axes are labelled and name their unit, written ``[unit]`` or ``(unit)``; None: no unit required."""
    for which, label, unit in (("x", ax.get_xlabel(), x_unit), ("y", ax.get_ylabel(), y_unit)):
        assert label.strip(), f"the {which} axis has no label"
        if unit is not None:
            assert f"[{unit}]" in label or f"({unit})" in label, f"{which} label {label!r} does not name [{unit}]"


def assert_has_line(ax: Any, x: Sequence[float], y: Sequence[float], *, label: str | None = None,
                    rtol: float = 1e-12) -> Any:
    """``ax`` holds a line with exactly these data (NaN gaps included; and this legend label, if given)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    lines = [labelled_lines(ax)[label]] if label is not None else ax.get_lines()
    for ln in lines:
        lx, ly = np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float)
        if (lx.shape == x.shape and np.allclose(lx, x, rtol=rtol, atol=0, equal_nan=True)
                and np.allclose(ly, y, rtol=rtol, atol=0, equal_nan=True)):
            return ln
    shown = [(ln.get_label(), np.shape(ln.get_xdata())) for ln in ax.get_lines()]
    raise AssertionError(f"no line with these data{f' labelled {label!r}' if label else ''}; the axes hold {shown}")


def assert_png(path: str | Path, *, min_pixels: int = 200 * 150) -> None:
    """``path`` is a PNG file (signature and header) of at least ``min_pixels`` pixels."""
    data = Path(path).read_bytes()
    assert data[:8] == PNG_MAGIC, f"{path} is not a PNG file"
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert width * height >= min_pixels, f"{path} is only {width} x {height} pixels"
