"""What several commands share: reading a design, parsing a number list, ``--csv``, telling a
design from an oscillator file."""
from __future__ import annotations

import argparse
import tomllib
from pathlib import Path
from typing import Any, Sequence

from ..design import PRESETS, load_design
from ..design.specs import Design
from ..errors import DesignError
from ..reports.output_folder import check_new_file
from .tables import write_csv

__all__ = ["load", "check_csv", "write_table", "parse_floats", "is_design"]


def load(design: str) -> Design:
    """The design of a preset name or a TOML design file."""
    return load_design(design)


def check_csv(args: argparse.Namespace) -> None:
    """Refuse an existing ``--csv`` file (without ``--force``) before any work."""
    if getattr(args, "csv", None):
        check_new_file(args.csv, force=args.force, what="--csv file")


def write_table(args: argparse.Namespace, rows: Sequence[dict[str, Any]]) -> str:
    """Write the command's table to ``--csv`` instead of printing it; returns the line that says so."""
    return write_csv(args.csv, rows, force=args.force)


def parse_floats(text: str | None, name: str) -> list[float] | None:
    """``"47,153,269"`` -> ``[47.0, 153.0, 269.0]`` (None stays None); ``name`` is the option in the error."""
    if text is None:
        return None
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise DesignError(f"{name} = {text!r}: must be a comma-separated list of numbers, e.g. 47,153,269") from None


def is_design(source: str) -> bool:
    """A preset name or a TOML design file (not an oscillator file, which has [system])."""
    if source in PRESETS:
        return True
    path = Path(source)
    if path.suffix == ".toml" and path.is_file():
        try:
            data = tomllib.loads(path.read_text())
        except (OSError, tomllib.TOMLDecodeError):
            return False
        return "system" not in data and ("motor" in data or "links" in data)
    return False
