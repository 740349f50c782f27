"""The model commands: ``elements`` (the element models of Eq. 7 and 16 with a design's numbers)
and ``modes`` (natural frequencies over the crank cycle, Eq. 35).

The library returns result objects (:class:`~motorlink.analysis.elements.ElementNumbers`,
:class:`~motorlink.model.modal.ModeSweep`); these commands print their ``summary()``, JSON or
``--csv`` rows.
"""
from __future__ import annotations

import argparse
import json
from typing import Any

from ...analysis.elements import element_numbers
from ...errors import DesignError
from ...model.system import MotorLinkageSystem, load_any_design, parse_angles
from ...progress import Progress
from ..common import check_csv, load, write_table
from ..tables import elements_rows, modes_rows

__all__ = ["elements", "modes", "modes_command"]


def elements(args: argparse.Namespace) -> str:
    """``motorlink elements DESIGN``: the symbolic element models with the design's numbers."""
    check_csv(args)
    with Progress(2) as bar:
        with bar.stage(f"loading {args.design}"):
            design = load(args.design)
        with bar.stage("element models (symbolic derivation, cached after the first run)"):
            numbers = element_numbers(design)
    if args.csv:
        written = write_table(args, elements_rows(numbers.to_dict()))
        if not args.json:
            return written
    return json.dumps(numbers.to_dict(), indent=2) if args.json else numbers.summary()


def modes_command(design: Any, *, angles: str = "0:360:30", count: int = 5, no_motor: bool = False,
                  as_json: bool = False, plot: Any = None) -> str:
    """``motorlink modes DESIGN``: natural frequencies over the crank cycle (Eq. 35).

    Returns JSON ``{"crank_angle_deg": [...], "frequency_hz": [[...], ...]}`` (one row per angle,
    ``count`` modes ascending) with ``as_json``, else :meth:`ModeSweep.summary`; writes the figure
    to ``plot`` when given.
    """
    system = MotorLinkageSystem(load_any_design(design), include_motor=False if no_motor else None)
    if not (isinstance(count, int) and 1 <= count <= system.dofmap.n_independent):
        raise DesignError(f"count = {count!r}: must be an integer in [1, {system.dofmap.n_independent}]")
    sweep = system.sweep(parse_angles(angles), count)
    if plot:
        sweep.plot(plot)
    return json.dumps(sweep.to_dict()) if as_json else sweep.summary()


def modes(args: argparse.Namespace) -> str:
    """``motorlink modes DESIGN [--angles A:B:S] [--count N] [--no-motor] [--json] [--csv FILE]``."""
    check_csv(args)
    out = modes_command(args.design, angles=args.angles, count=args.count, no_motor=args.no_motor,
                        as_json=args.json or bool(args.csv), plot=args.plot)
    if args.csv:  # the table from the same sweep as --json
        written = write_table(args, modes_rows(json.loads(out)))
        return out if args.json else written
    return out
