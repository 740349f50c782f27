"""The one plotting style of motorlink.

Every figure is made by :func:`new_figure` and written by :func:`save_figure`
(the file asked for; a stem gives PDF and PNG side by side), so that all result types look alike: the same size
for a report column, the same fonts, the same colours, stable branches solid and
unstable ones dashed, special points with the same markers.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

__all__ = [
    "COLORS",
    "STABLE",
    "UNSTABLE",
    "MARKERS",
    "new_figure",
    "save_figure",
    "use_backend",
]

#: Colour cycle (colour-blind safe, Okabe-Ito).
COLORS = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442", "#000000")
#: Line style of stable branches.
STABLE: dict[str, Any] = {"linestyle": "-", "linewidth": 1.6}
#: Line style of unstable branches.
UNSTABLE: dict[str, Any] = {"linestyle": "--", "linewidth": 1.2}
#: Markers of special points by type.
MARKERS: dict[str, dict[str, Any]] = {
    "fold": {"marker": "o", "color": "k", "markersize": 5, "linestyle": "none"},
    "branch_point": {"marker": "s", "color": "k", "markersize": 5, "linestyle": "none"},
    "period_doubling": {"marker": "D", "color": "#D55E00", "markersize": 5, "linestyle": "none"},
    "neimark_sacker": {"marker": "^", "color": "#009E73", "markersize": 6, "linestyle": "none"},
    "peak": {"marker": "*", "color": "#CC79A7", "markersize": 8, "linestyle": "none"},
}

_RC = {
    "font.size": 9,
    "axes.labelsize": 9,
    "axes.titlesize": 9,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.prop_cycle": None,  # filled in use_backend
    "figure.dpi": 100,
    "savefig.dpi": 200,
    "savefig.bbox": "tight",
}


def use_backend() -> Any:
    """Select a non-interactive backend when no display is present; return pyplot."""
    import os

    import matplotlib

    if not os.environ.get("DISPLAY") and matplotlib.get_backend().lower() not in ("agg", "pdf", "svg"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from cycler import cycler

    rc = dict(_RC)
    rc["axes.prop_cycle"] = cycler(color=list(COLORS))
    plt.rcParams.update(rc)
    return plt


def new_figure(nrows: int = 1, ncols: int = 1, *, width: float = 6.0, height: float = 3.6, **kw: Any):
    """A figure sized for one report column (inches); returns ``(fig, axes)``."""
    plt = use_backend()
    fig, axes = plt.subplots(nrows, ncols, figsize=(width, height), constrained_layout=True, **kw)
    return fig, axes


def save_figure(fig: Any, path: str | Path, *, formats: tuple[str, ...] | None = None) -> list[Path]:
    """Write ``fig`` to ``path`` and close it; returns the written paths.

    ``path`` with a suffix (``.png``, ``.pdf``, ``.svg``) writes exactly that file: a user who
    asks for ``x.png`` gets ``x.png`` and nothing else. ``path`` without a suffix is a stem:
    the report's figures, written as ``stem.pdf`` and ``stem.png`` (or ``formats``).
    """
    import matplotlib.pyplot as plt

    path = Path(path)
    suffix = path.suffix.lower().lstrip(".")
    if suffix in ("pdf", "png", "svg"):
        stem = path.with_suffix("")
        if formats is None:
            formats = (suffix,)
    else:
        stem = path
        if formats is None:
            formats = ("pdf", "png")
    stem.parent.mkdir(parents=True, exist_ok=True)
    out = []
    for fmt in formats:
        p = path if fmt == suffix else stem.with_name(f"{stem.name}.{fmt}")
        fig.savefig(p, **({"metadata": {"Date": None}} if fmt == "svg" else {}))
        out.append(p)
    plt.close(fig)
    return out
