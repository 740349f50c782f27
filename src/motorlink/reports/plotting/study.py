"""Figures of a design study (an xarray Dataset from :func:`motorlink.study.run`).

* :func:`plot_margin_map` — the resonance margin of one mode over two grid axes, the
  forbidden region (margin below the tolerance) hatched, the base design marked.
* :func:`plot_in_band_map` — the fraction of the crank cycle each mode spends inside the
  ±tolerance band of a forced factor, over two grid axes.
* :func:`plot_frequency_bands` — the band [min, max] over the crank cycle of every mode
  against a grid axis, with the crank harmonics kΩ1 (a Campbell-type picture over design space).
* :func:`plot_sample_histograms` — histograms of the frequencies and margins over the samples,
  with the 5 / 50 / 95 % percentiles.
* :func:`plot_percentile_bands` — 5-95 % and 25-75 % bands and the median over the samples
  against a grid axis.
* :func:`plot_study` — every figure that applies, written to a folder.
"""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import DesignError
from .style import COLORS, new_figure, save_figure

__all__ = ["plot_margin_map", "plot_in_band_map", "plot_frequency_bands", "plot_sample_histograms", "plot_percentile_bands", "plot_study"]


def _axes_meta(ds: Any) -> dict[str, dict]:
    return {a["name"]: a for a in json.loads(ds.attrs.get("axes_json", "[]"))}


def _grid_dims(ds: Any) -> list[str]:
    return [d for d in _axes_meta(ds) if d in ds.dims]


def _label(ds: Any, name: str) -> str:
    meta = _axes_meta(ds).get(name, {})
    unit = meta.get("unit") or ds[name].attrs.get("units", "")
    return f"{meta.get('field', name)} [{unit}]" if unit else meta.get("field", name)


def _base_value(ds: Any, name: str) -> float | None:
    base = json.loads(ds.attrs.get("base_values_json", "{}")).get(name)
    meta = _axes_meta(ds).get(name)
    if base is None or meta is None or not isinstance(base, (int, float)):
        return None
    return float(base) / float(meta.get("scale", 1.0))


def _reduce(da: Any, keep: list[str], how: str) -> tuple[Any, list[str]]:
    """Reduce every dim of ``da`` but ``keep`` (and ``mode``); returns the names reduced."""
    other = [d for d in da.dims if d not in keep and d != "mode"]
    if not other:
        return da, []
    return getattr(da, how)(dim=other, skipna=True), other


def _need(ds: Any, names: tuple[str, ...], what: str) -> None:
    missing = [n for n in names if n not in ds]
    if missing:
        raise DesignError(f"{what}: the study has no {', '.join(missing)} (add it to quantities)")


def _draw_map(ds: Any, name: str, x: str | None, y: str | None, mode: int, how: str, *, cmap: str,
              label: str, hatch: Any, hatch_label: str, what: str, path: Any, ax: Any,
              level: float | None = None) -> Any:
    """A map of ``ds[name]`` (mode ``mode``) over two grid axes; other dims reduced by ``how``;
    cells where ``hatch(values)`` is true hatched (``hatch`` None: none); ``level`` marked on the
    colour bar; failed points crossed; base design starred."""
    _need(ds, (name,), what)
    dims = _grid_dims(ds)
    x = x or (dims[0] if dims else None)
    y = y or (dims[1] if len(dims) > 1 else None)
    if x is None or y is None or x == y or x not in dims or y not in dims:
        raise DesignError(f"{what}: needs two distinct grid axes x, y among {dims} (got x={x!r}, y={y!r})")
    if mode not in ds["mode"].values:
        raise DesignError(f"mode = {mode!r}: must be one of {ds['mode'].values.tolist()}")
    da, reduced = _reduce(ds[name].sel(mode=mode), [x, y], how)
    Z = np.array(da.transpose(y, x).values, float)
    failed, _ = _reduce(ds["status"] == 3, [x, y], "max")
    failed = failed.transpose(y, x).values.astype(bool)
    none = np.isinf(Z)
    xv, yv = ds[x].values.astype(float), ds[y].values.astype(float)
    if ax is None:
        fig, ax = new_figure(width=6.0, height=4.4)
    else:
        fig = ax.figure
    import matplotlib.patches as mpatches
    import matplotlib.pyplot as plt

    cm = plt.get_cmap(cmap).with_extremes(bad="#d9d9d9")
    finite = Z[np.isfinite(Z)]
    vmax = float(finite.max()) if finite.size and finite.max() > 0 else 1.0
    if level is not None:
        vmax = max(vmax, 2 * level)
    mesh = ax.pcolormesh(xv, yv, np.ma.masked_invalid(np.where(none, np.nan, Z)), cmap=cm, vmin=0.0,
                         vmax=vmax, shading="nearest")
    cb = fig.colorbar(mesh, ax=ax)
    cb.set_label(label)
    if level is not None:
        cb.ax.axhline(level, color="w", linewidth=1.5)
    marked = np.where(np.isfinite(Z), hatch(Z), False) if hatch is not None else np.zeros(Z.shape, bool)
    dx = np.diff(xv).min() / 2 if xv.size > 1 else 0.5
    dy = np.diff(yv).min() / 2 if yv.size > 1 else 0.5
    for (j, i) in zip(*np.nonzero(marked)):
        ax.add_patch(plt.Rectangle((xv[i] - dx, yv[j] - dy), 2 * dx, 2 * dy, fill=False, hatch="///",
                                   edgecolor="w", linewidth=0.0))
    if np.any(failed):
        jj, ii = np.nonzero(failed)
        ax.plot(xv[ii], yv[jj], "x", color=COLORS[1], markersize=7, mew=1.6, linestyle="none", label="failed point")
    bx, by = _base_value(ds, x), _base_value(ds, y)
    if bx is not None and by is not None:
        ax.plot([bx], [by], marker="*", color="w", markeredgecolor="k", markersize=14, linestyle="none",
                label="base design")
    handles, _ = ax.get_legend_handles_labels()
    if hatch is not None:
        handles.append(mpatches.Patch(facecolor="none", edgecolor="k", hatch="///", label=hatch_label))
    if np.any(none):
        handles.append(mpatches.Patch(facecolor="#d9d9d9", label="no forced factor"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.0, -0.14), ncol=3, fontsize=7, frameon=False)
    ax.set_xlabel(_label(ds, x))
    ax.set_ylabel(_label(ds, y))
    title = f"{ds.attrs.get('study_name', 'study')}: {what}, mode {mode}"
    if reduced:
        title += f" ({'minimum' if how == 'min' else 'maximum'} over {', '.join(reduced)})"
    ax.set_title(title, fontsize=9)
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_margin_map(ds: Any, x: str | None = None, y: str | None = None, *, mode: int = 1,
                    tolerance: float | None = None, path: Any = None, ax: Any = None) -> Any:
    """Resonance margin of ``mode`` over the grid axes ``x`` and ``y`` (default the first two).

    Other grid axes and the samples are reduced to their minimum (the worst case, named in
    the title).  Cells whose margin is below ``tolerance`` (default the study's) are hatched:
    a forced frequency factor comes within the tolerance of ω_mode somewhere on the crank
    cycle.  Failed points are crossed, the base design is the star.
    """
    tol = float(ds.attrs.get("tolerance", 0.05) if tolerance is None else tolerance)
    return _draw_map(ds, "resonance_margin", x, y, mode, "min", cmap="viridis",
                     label=f"resonance margin of mode {mode} (relative)", hatch=lambda z: z < tol,
                     hatch_label=f"margin < {tol:g} (forbidden)", what="resonance margin", path=path, ax=ax,
                     level=tol)


def plot_in_band_map(ds: Any, x: str | None = None, y: str | None = None, *, mode: int = 1, path: Any = None,
                     ax: Any = None) -> Any:
    """Fraction of the crank cycle that mode ``mode`` spends within ±tolerance of a forced factor,
    over two grid axes (other dims: the maximum).  Where the margin is 0 everywhere (a band over
    the cycle wider than Ω1), this is the map to read."""
    tol = float(ds.attrs.get("tolerance", 0.05))
    return _draw_map(ds, "in_band_fraction", x, y, mode, "max", cmap="magma_r",
                     label=f"fraction of the cycle within ±{tol:g} of a forced factor, mode {mode}",
                     hatch=None, hatch_label="", what="time in the resonance band",
                     path=path, ax=ax)


def plot_frequency_bands(ds: Any, x: str | None = None, *, kmax: int | None = None, path: Any = None,
                         ax: Any = None) -> Any:
    """Band [min, max] over the crank cycle and the cycle mean of each mode against grid axis
    ``x``, with the crank harmonics kΩ1 (k ≤ ``kmax``) and Ω0.  Other grid axes and the
    samples are pooled (band from the smallest minimum to the largest maximum)."""
    _need(ds, ("frequency_min", "frequency_max", "frequency_mean"), "frequency bands")
    dims = _grid_dims(ds)
    x = x or (dims[0] if dims else None)
    if x is None or x not in dims:
        raise DesignError(f"frequency bands: x must be a grid axis among {dims} (got {x!r})")
    lo, reduced = _reduce(ds["frequency_min"], [x], "min")
    hi, _ = _reduce(ds["frequency_max"], [x], "max")
    me, _ = _reduce(ds["frequency_mean"], [x], "mean")
    xv = ds[x].values.astype(float)
    if ax is None:
        fig, ax = new_figure(width=6.0, height=4.2)
    else:
        fig = ax.figure
    top = float(np.nanmax(hi.values)) * 1.08
    for m in ds["mode"].values:
        c = COLORS[(int(m) - 1) % len(COLORS)]
        ax.fill_between(xv, lo.sel(mode=m).values, hi.sel(mode=m).values, color=c, alpha=0.3, linewidth=0)
        ax.plot(xv, me.sel(mode=m).values, color=c, label=f"mode {m} (band over the crank cycle, mean)")
    K = int(kmax or ds.attrs.get("kmax", 12))
    meta = _axes_meta(ds)[x]
    if meta["field"] == "operating.crank_speed":
        w1_hz = xv * float(meta.get("scale", 1.0)) / (2 * math.pi)
    else:
        w1_hz = np.full(xv.shape, float(ds.attrs.get("crank_speed", math.nan)) / (2 * math.pi))
    for k in range(1, K + 1):
        yk = k * w1_hz
        if np.nanmin(yk) > top:
            break
        ax.plot(xv, yk, color="0.55", linewidth=0.6, linestyle=":")
        j = int(np.argmin(np.abs(np.clip(yk, None, top) - top))) if np.nanmax(yk) > top else len(xv) - 1
        if yk[j] <= top:
            ax.annotate("Ω1" if k == 1 else f"{k}Ω1", (xv[j], yk[j]), fontsize=6, color="0.35", xytext=(2, 0), textcoords="offset points")
    w0 = float(ds.attrs.get("magnetic_frequency", math.nan)) / (2 * math.pi)
    if math.isfinite(w0) and w0 <= top:
        ax.axhline(w0, color="k", linewidth=0.8, linestyle="--", label="Ω0")
    ax.set_ylim(0, top)
    ax.set_xlim(xv.min(), xv.max()) if xv.size > 1 else None
    ax.set_xlabel(_label(ds, x))
    ax.set_ylabel("natural frequency [Hz]")
    title = f"{ds.attrs.get('study_name', 'study')}: natural frequencies over the crank cycle, dotted kΩ1"
    if meta["field"] != "operating.crank_speed":
        title += " (base crank speed)"
    if reduced:
        title += f"\n(pooled over {', '.join(reduced)})"
    ax.set_title(title, fontsize=9)
    ax.legend(loc="upper left", fontsize=7)
    if path is not None:
        save_figure(fig, path)
    return fig


def _sample_values(ds: Any, name: str, mode: int) -> np.ndarray:
    v = ds[name].sel(mode=mode).values.ravel()
    return v[np.isfinite(v)]


def plot_sample_histograms(ds: Any, *, path: Any = None, bins: int = 30) -> Any:
    """Histograms over the samples (pooled over any grid axes) of the cycle-mean frequency and of
    the resonance margin of each mode, with the 5, 50 and 95 % percentiles."""
    if "sample" not in ds.dims:
        raise DesignError("histograms: the study has no samples ([samples] in the study file)")
    rows = [n for n in ("frequency_mean", "resonance_margin") if n in ds]
    if not rows:
        raise DesignError("histograms: the study has neither frequencies nor resonance_margin")
    modes = ds["mode"].values
    fig, axes = new_figure(len(rows), len(modes), width=min(2.2 * len(modes) + 1, 11), height=2.4 * len(rows) + 0.6,
                           squeeze=False)
    for r, name in enumerate(rows):
        unit = ds[name].attrs.get("units", "")
        for c, m in enumerate(modes):
            ax = axes[r][c]
            v = _sample_values(ds, name, int(m))
            if v.size == 0:
                ax.text(0.5, 0.5, "no finite values", ha="center", va="center", transform=ax.transAxes, fontsize=7)
            else:
                ax.hist(v, bins=bins, color=COLORS[c % len(COLORS)], alpha=0.75)
                for q, ls in zip(np.percentile(v, [5, 50, 95]), (":", "-", ":")):
                    ax.axvline(q, color="k", linestyle=ls, linewidth=0.9)
                p5, p50, p95 = np.percentile(v, [5, 50, 95])
                ax.set_title(f"mode {m}: median {p50:.4g}\n5-95 %: {p5:.4g} .. {p95:.4g}", fontsize=7)
            if name == "resonance_margin":
                ax.axvspan(0, float(ds.attrs.get("tolerance", 0.05)), color=COLORS[1], alpha=0.15, linewidth=0)
                ax.set_xlim(left=0.0)
            ax.set_xlabel(("cycle-mean frequency" if name == "frequency_mean" else "resonance margin")
                          + (f" [{unit}]" if unit and unit != "1" else ""), fontsize=7)
            if c == 0:
                ax.set_ylabel("samples")
    pooled = [f"{d} ({ds.sizes[d]} values)" for d in _grid_dims(ds)]
    fig.suptitle(f"{ds.attrs.get('study_name', 'study')}: {ds.sizes['sample']} samples "
                 f"(seed {ds.attrs.get('seed')})" + (f", pooled over {', '.join(pooled)}" if pooled else "")
                 + "; lines: 5 / 50 / 95 %, shaded: margin below the tolerance", fontsize=8)
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_percentile_bands(ds: Any, x: str | None = None, *, path: Any = None) -> Any:
    """Median, 25-75 % and 5-95 % bands over the samples of the cycle-mean frequency and the
    resonance margin of each mode against grid axis ``x`` (other grid axes pooled)."""
    if "sample" not in ds.dims:
        raise DesignError("percentile bands: the study has no samples")
    dims = _grid_dims(ds)
    x = x or (dims[0] if dims else None)
    if x is None or x not in dims:
        raise DesignError(f"percentile bands: x must be a grid axis among {dims} (got {x!r})")
    rows = [n for n in ("frequency_mean", "resonance_margin") if n in ds]
    fig, axes = new_figure(len(rows), 1, width=6.0, height=2.8 * len(rows) + 0.4, squeeze=False)
    xv = ds[x].values.astype(float)
    for r, name in enumerate(rows):
        ax = axes[r][0]
        da = ds[name]
        other = [d for d in da.dims if d not in (x, "mode")]
        for m in ds["mode"].values:
            c = COLORS[(int(m) - 1) % len(COLORS)]
            v = da.sel(mode=m).transpose(x, *other).values.reshape(len(xv), -1)
            v = np.where(np.isfinite(v), v, np.nan)
            with np.errstate(all="ignore"):
                q = np.nanpercentile(v, [5, 25, 50, 75, 95], axis=1)
            ax.fill_between(xv, q[0], q[4], color=c, alpha=0.15, linewidth=0)
            ax.fill_between(xv, q[1], q[3], color=c, alpha=0.3, linewidth=0)
            ax.plot(xv, q[2], color=c, label=f"mode {m}")
        if name == "resonance_margin":
            ax.axhspan(0, float(ds.attrs.get("tolerance", 0.05)), color=COLORS[1], alpha=0.12, linewidth=0)
            ax.set_ylabel("resonance margin")
        else:
            ax.set_ylabel("cycle-mean frequency [Hz]")
        ax.set_xlabel(_label(ds, x))
        ax.legend(fontsize=7, loc="best")
    axes[0][0].set_title(f"{ds.attrs.get('study_name', 'study')}: median, 25-75 % and 5-95 % over "
                         f"{ds.sizes['sample']} samples", fontsize=9)
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_study(ds: Any, folder: str | Path) -> list[Path]:
    """Every figure that applies to ``ds``, as PNG files in ``folder``; returns their paths.

    Existing files of the same names are not overwritten (a FileExistsError names them)."""
    folder = Path(folder)
    dims = _grid_dims(ds)
    jobs: list[tuple[str, Any]] = []
    if len(dims) >= 2 and "resonance_margin" in ds:
        for m in ds["mode"].values:
            jobs.append((f"margin_map_mode{m}.png", lambda p, m=int(m): plot_margin_map(ds, mode=m, path=p)))
            jobs.append((f"in_band_map_mode{m}.png", lambda p, m=int(m): plot_in_band_map(ds, mode=m, path=p)))
    if dims and "frequency_min" in ds:
        jobs.append(("frequency_bands.png", lambda p: plot_frequency_bands(ds, path=p)))
    if "sample" in ds.dims and ("frequency_mean" in ds or "resonance_margin" in ds):
        jobs.append(("histograms.png", lambda p: plot_sample_histograms(ds, path=p)))
        if dims:
            jobs.append(("percentile_bands.png", lambda p: plot_percentile_bands(ds, path=p)))
    exist = [folder / n for n, _ in jobs if (folder / n).exists()]
    if exist:
        raise FileExistsError(f"{', '.join(map(str, exist))}: exist; choose another --plot folder")
    out = []
    for name, fn in jobs:
        fn(folder / name)
        out.append(folder / name)
    return out
