"""``motorlink calibrate DESIGN --target-hz F1,F2,... --free NAME ...``: fit uncertain parameters to
measured natural frequencies (:func:`motorlink.model.calibration.calibrate`) and print the
:class:`~motorlink.model.calibration.CalibrationResult` summary, its JSON or ``--csv`` rows."""
from __future__ import annotations

import argparse
import json
from typing import Any, Sequence

from ...design import save_design
from ...design.specs import Design
from ...model.calibration import calibrate as calibrate_design
from ...reports.output_folder import check_new_file
from ..common import check_csv, parse_floats, write_table
from ..tables import calibrate_rows

__all__ = ["calibrate", "calibrate_command"]


def calibrate_command(design: str | Design, target_hz: Any, free: str | Sequence[str], out: str | None = None,
                      as_json: bool = False, force: bool = False) -> str:
    """Fit ``free`` (a list of names or a comma-separated string) to ``target_hz`` and return the text.

    Writes the calibrated design to ``out`` (TOML, via :func:`motorlink.design.save_design`) when
    given; an existing ``out`` only with ``force`` (checked before the fit). JSON: the result's
    :meth:`~motorlink.model.calibration.CalibrationResult.to_dict` and ``written``.
    """
    if out is not None:
        check_new_file(out, force=force, what="--out file")
    names = [s for s in (free.split(",") if isinstance(free, str) else free) if s]
    res = calibrate_design(design, target_hz, names)
    written = None
    if out is not None:
        written = str(save_design(res.design, out, overwrite=force))
    if as_json:
        d = res.to_dict()
        d["written"] = written
        return json.dumps(d)
    return res.summary() + (f"\n  calibrated design written to {written}" if written else "")


def calibrate(args: argparse.Namespace) -> str:
    """``motorlink calibrate`` with ``--out``, ``--json`` and ``--csv``."""
    check_csv(args)
    out = calibrate_command(args.design, parse_floats(args.target_hz, "--target-hz"), args.free, out=args.out,
                            as_json=args.json or bool(args.csv), force=args.force)
    if args.csv:
        written = write_table(args, calibrate_rows(json.loads(out)))
        return out if args.json else written
    return out
