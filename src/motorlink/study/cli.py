"""``motorlink study STUDY.toml``: run a design study (the handler of the CLI subcommand)."""
from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import DesignError

__all__ = ["add_arguments", "study_command"]


def add_arguments(sp: argparse.ArgumentParser) -> None:
    """The options of ``motorlink study``."""
    sp.add_argument("study", help="a study TOML file (docs/studies.md)")
    g = sp.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, help="worker processes of the local Dask cluster (default: the CPU count; "
                                               "0: no Dask, one point after the other)")
    g.add_argument("--scheduler", metavar="ADDRESS", help="address of a running Dask scheduler, e.g. tcp://host:8786 "
                                                          "(dask-jobqueue, Kubernetes, ...; default: a local "
                                                          "cluster)")
    sp.add_argument("--out", metavar="DIR", help="output folder; results in DIR/results.zarr (default: study-<name>)")
    sp.add_argument("--resume", action="store_true", help="continue an interrupted study in --out (pending points only)")
    sp.add_argument("--plot", metavar="DIR", help="write the figures to DIR (default: no figures)")
    sp.add_argument("--netcdf", metavar="FILE", help="also write the results as NetCDF (must not "
                    "exist; default: not written)")
    sp.add_argument("--batch-size", type=int, help="points per Dask task (default: automatic)")
    sp.add_argument("--no-progress", action="store_true", help="no progress line")
    sp.add_argument("--check", action="store_true", help="validate the study file and print what it would run")


def study_command(args: argparse.Namespace) -> str:
    """Run the study of ``args`` and return the text to print."""
    from .runner import results_path, run, to_netcdf
    from .spec import load_study

    st = load_study(args.study)
    if args.check:
        return st.summary() + "\nthe study file is valid (nothing was run)"
    if args.netcdf and Path(args.netcdf).exists():
        raise DesignError(f"--netcdf {args.netcdf}: exists; choose another file (nothing is overwritten)")
    out = Path(args.out) if args.out else Path(f"study-{st.name}")
    ds = run(st, out=out, resume=args.resume, workers=args.workers, scheduler=args.scheduler,
             batch_size=args.batch_size, progress=False if args.no_progress else None)
    lines = [ds.study.summary(), f"results: {results_path(out)} (motorlink.study.open_results('{out}'))"]
    if args.netcdf:
        lines.append(f"NetCDF: {to_netcdf(ds, args.netcdf)}")
    if args.plot:
        paths = ds.study.plot_all(args.plot)
        lines.append("figures: " + ", ".join(str(p) for p in paths))
    fails = ds.study.failures()
    if len(fails):
        lines.append(f"{len(fails)} point(s) failed or partial; first reasons:")
        for r in fails["reason"].head(5):
            lines.append(f"  - {r}")
    return "\n".join(lines)
