"""The one plotting style of motorlink.

Every figure is made by :func:`new_figure` and written by :func:`save_figure`
(the file asked for; a stem gives PDF and PNG side by side), so that all result types look alike: the same size
for a report column, the same fonts, the same colours, stable branches solid and
unstable ones dashed, special points with the same markers.
"""
from __future__ import annotations

import contextlib
import inspect
from collections.abc import Iterator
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
    with _shared_mathtext():
        frozen, engine = _freeze_layout(fig) if len(formats) > 1 else ({}, None)
        try:
            for fmt in formats:
                p = path if fmt == suffix else stem.with_name(f"{stem.name}.{fmt}")
                fig.savefig(p, **frozen, **({"metadata": {"Date": None}} if fmt == "svg" else {}))
                out.append(p)
        finally:
            if engine is not None:
                fig.set_layout_engine(engine)
    plt.close(fig)
    return out


#: Parsed mathtext shared by every renderer while :func:`save_figure` runs (see :func:`_shared_mathtext`).
_MATHTEXT: dict[tuple, Any] = {}
#: Entries kept in :data:`_MATHTEXT` before it is emptied (a report has a few hundred strings).
_MATHTEXT_SIZE = 4096
#: The arguments of ``MathTextParser._parse_cached`` that the shared cache is written for.
_PARSE_ARGS = ["self", "s", "dpi", "prop", "antialiased", "load_glyph_flags"]


@contextlib.contextmanager
def _shared_mathtext() -> Iterator[None]:
    """Parse each mathtext string once per resolution for all renderers, while in the block.

    matplotlib caches a parse (``MathTextParser._parse_cached``, 50 entries) per parser, and
    every renderer has its own parser: the same label is parsed again for the layout, the PNG,
    the PDF and the SVG of a figure, and for every figure (the parse, by pyparsing, is about a
    fifth of the time of a save). The parse depends on the parser only through its output type
    ("vector" or "raster"), so here it is keyed by that type and the arguments matplotlib
    already keys it by (string, dpi, font, antialiasing, hinting): the same result objects the
    renderers got before, so the files are unchanged. A matplotlib whose method has other
    arguments keeps its own cache (nothing is replaced).
    """
    from matplotlib.mathtext import MathTextParser

    cached = MathTextParser.__dict__.get("_parse_cached")
    parse = getattr(cached, "__wrapped__", None)
    if parse is None or list(inspect.signature(parse).parameters) != _PARSE_ARGS:
        yield
        return

    def shared(self: Any, s: str, dpi: float, prop: Any, antialiased: bool, load_glyph_flags: Any) -> Any:
        key = (self._output_type, s, dpi, prop, antialiased, load_glyph_flags)
        hit = _MATHTEXT.get(key)
        if hit is None:
            if len(_MATHTEXT) >= _MATHTEXT_SIZE:
                _MATHTEXT.clear()
            hit = _MATHTEXT[key] = parse(self, s, dpi, prop, antialiased, load_glyph_flags)
        return hit

    MathTextParser._parse_cached = shared
    try:
        yield
    finally:
        MathTextParser._parse_cached = cached


def _freeze_layout(fig: Any) -> tuple[dict[str, Any], Any]:
    """Lay ``fig`` out once for several files.

    Returns the ``savefig`` keywords that reuse the layout and the layout engine to restore
    afterwards (None: nothing to restore).

    ``savefig`` with a layout engine and ``bbox_inches="tight"`` runs a dry draw (the constrained
    layout and every text extent) before each file. For the report's three formats of one figure
    that is done once here, at the PNG resolution (``savefig.dpi``): the constrained layout
    positions the axes, the layout engine is then switched off for the saves (restored after) and
    the tight bounding box, padded by ``savefig.pad_inches``, is passed to each ``savefig``. Text
    sizes are in points and the layout in inches, so every format gets the same layout it got
    before (to the sub-point differences of the renderers' text metrics).
    """
    import matplotlib as mpl

    out: dict[str, Any] = {}
    engine = fig.get_layout_engine()
    tight = mpl.rcParams["savefig.bbox"] == "tight"
    if engine is None and not tight:
        return out, None
    dpi = mpl.rcParams["savefig.dpi"]
    original = fig.dpi
    if dpi != "figure":
        fig.dpi = float(dpi)
    try:
        fig.draw_without_rendering()  # the constrained layout, once
        pad = mpl.rcParams["savefig.pad_inches"]
        if tight and isinstance(pad, (int, float)):  # ("layout": savefig finds the box itself)
            out["bbox_inches"] = fig.get_tightbbox().padded(pad)
    finally:
        fig.dpi = original
    if engine is not None:
        fig.set_layout_engine(None)  # positions stay as laid out
    return out, engine
