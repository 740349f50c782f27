"""``Dataset.study``: helpers on a study's results (figures, failures, summary)."""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr

if TYPE_CHECKING:
    import pandas as pd


__all__ = ["StudyAccessor"]


@xr.register_dataset_accessor("study")
class StudyAccessor:
    """``ds.study.margin_map(...)``, ``ds.study.in_band_map(...)``, ``ds.study.frequency_bands(...)``, ``ds.study.histograms()``,
    ``ds.study.percentile_bands(...)``, ``ds.study.plot_all(folder)``, ``ds.study.failures()``,
    ``ds.study.summary()``."""

    def __init__(self, ds: xr.Dataset) -> None:
        self._ds = ds

    def margin_map(self, x: str | None = None, y: str | None = None, *, mode: int = 1, path: str | Path | None = None, **kw: Any) -> Any:
        """Resonance margin of ``mode`` over two grid axes (:func:`~motorlink.reports.plotting.study.plot_margin_map`)."""
        from ..reports.plotting.study import plot_margin_map

        return plot_margin_map(self._ds, x, y, mode=mode, path=path, **kw)

    def in_band_map(self, x: str | None = None, y: str | None = None, *, mode: int = 1, path: str | Path | None = None,
                    **kw: Any) -> Any:
        """Fraction of the cycle in the resonance band of ``mode`` over two grid axes."""
        from ..reports.plotting.study import plot_in_band_map

        return plot_in_band_map(self._ds, x, y, mode=mode, path=path, **kw)

    def frequency_bands(self, x: str | None = None, *, path: str | Path | None = None, **kw: Any) -> Any:
        """Frequency bands of every mode against a grid axis (a Campbell-type picture)."""
        from ..reports.plotting.study import plot_frequency_bands

        return plot_frequency_bands(self._ds, x, path=path, **kw)

    def histograms(self, *, path: str | Path | None = None, **kw: Any) -> Any:
        """Histograms of the frequencies and margins over the samples, with percentiles."""
        from ..reports.plotting.study import plot_sample_histograms

        return plot_sample_histograms(self._ds, path=path, **kw)

    def percentile_bands(self, x: str | None = None, *, path: str | Path | None = None, **kw: Any) -> Any:
        """Percentile bands over the samples of the frequencies and margins against a grid axis."""
        from ..reports.plotting.study import plot_percentile_bands

        return plot_percentile_bands(self._ds, x, path=path, **kw)

    def plot_all(self, folder: str | Path) -> list[Path]:
        """Every figure that applies to this study, written to ``folder``; returns the paths."""
        from ..reports.plotting.study import plot_study

        return plot_study(self._ds, folder)

    def failures(self) -> pd.DataFrame:
        """The failed and partial points as a pandas DataFrame (their coordinates, status, reason)."""
        ds = self._ds
        bad = ds["status"] >= 2
        if not bool(bad.any()):
            import pandas as pd

            return pd.DataFrame(columns=list(ds["status"].dims) + ["status", "reason"])
        st = ds[["status", "reason"]].where(bad, drop=True)
        df = st.to_dataframe().dropna(subset=["status"]).reset_index()
        df = df[df["status"] >= 2]
        meanings = ds["status"].attrs.get("flag_meanings", "pending ok partial failed").split()
        df["status"] = [meanings[int(s)] for s in df["status"]]
        return df

    def summary(self) -> str:
        """A few lines: size, status counts, ranges of the main quantities."""
        ds = self._ds
        s = ds["status"].values.ravel()
        names = ds["status"].attrs.get("flag_meanings", "pending ok partial failed").split()
        counts = ", ".join(f"{n} {int(np.count_nonzero(s == i))}" for i, n in enumerate(names))
        lines = [f"{ds.attrs.get('title', 'study')}: {s.size} designs ({counts})",
                 "  dims: " + ", ".join(f"{d}={n}" for d, n in ds.sizes.items())]
        for name in ("frequency_min", "frequency_max", "resonance_margin", "response_rms", "response_peak", "frc_peak"):
            if name in ds:
                v = ds[name]
                if "mode" in v.dims:
                    for m in v["mode"].values:
                        a = v.sel(mode=m).values
                        a = a[np.isfinite(a)]
                        if a.size:
                            lines.append(f"  {name}[mode {m}]: {a.min():.4g} .. {a.max():.4g} {v.attrs.get('units', '')}")
                else:
                    a = v.values[np.isfinite(v.values)]
                    if a.size:
                        lines.append(f"  {name}: {a.min():.4g} .. {a.max():.4g} {v.attrs.get('units', '')}")
        if "wall_seconds" in ds.attrs:
            lines.append(f"  this run: {ds.attrs.get('startup_seconds', 0.0):.1f} s startup, {ds.attrs['wall_seconds']:.1f} s "
                         f"wall, {ds.attrs['compute_seconds']:.1f} s of compute on {ds.attrs['workers']} worker(s), "
                         f"overhead {100 * ds.attrs['overhead_fraction']:.0f} % of the compute")
        return "\n".join(lines)
