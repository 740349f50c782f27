"""``motorlink analyze DESIGN``: the main job (:func:`motorlink.reports.analyze.run_analysis`).

Prints the :class:`~motorlink.reports.analyze.AnalysisResult` summary (stages, headline numbers,
where the outputs are). The report is written either way; when a stage was not computed the
command still prints the summary and then fails (exit status 1), naming the first such stage.
"""
from __future__ import annotations

import argparse

from ...errors import MotorlinkError
from ...reports.analyze import run_analysis

__all__ = ["analyze"]


def analyze(args: argparse.Namespace) -> str:
    """``motorlink analyze DESIGN [--out DIR] [--pdf/--no-pdf] [--quick] [--force]``."""
    result = run_analysis(args.design, args.out, quick=args.quick, pdf=args.pdf, progress=None, force=args.force,
                          figure_formats=args.figure_formats)
    failed = [s for s in result.stages if not s.ok]
    if failed:  # the report is written either way; the exit status says it is incomplete
        print(result.summary())
        raise MotorlinkError(
            f"{len(failed)} of {len(result.stages)} stages were not computed (first: {failed[0].name}: "
            f"{failed[0].reason})\nhint: the report marks them; run with --debug for the traceback"
        )
    return result.summary()
