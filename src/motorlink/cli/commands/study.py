"""``motorlink study STUDY.toml``: run a design study on Dask (:mod:`motorlink.study`) and print
what it wrote: the study's summary, where the results are, the figures and the failed points."""
from __future__ import annotations

import argparse
from pathlib import Path

from ...errors import DesignError
from ...study.runner import results_path, run, to_netcdf
from ...study.spec import load_study

__all__ = ["study", "study_command"]


def study_command(args: argparse.Namespace) -> str:
    """Run the study of ``args`` (the options of :func:`motorlink.cli.parser.build_parser`'s
    ``study``) and return the text to print."""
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


#: The handler the parser names (``study:study``).
study = study_command
