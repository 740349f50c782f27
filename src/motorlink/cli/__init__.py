"""The ``motorlink`` command line: argument parsing and text output only.

* :mod:`motorlink.cli.parser` - the argument parser (:func:`build_parser`);
* :mod:`motorlink.cli.entry` - :func:`main`: runs one command, prints its text, one-line errors;
* :mod:`motorlink.cli.commands` - one module per command family; each command calls the library,
  which returns result objects, and prints their ``summary()`` / ``to_dict()`` / CSV rows;
* :mod:`motorlink.cli.tables` - the ``--csv`` tables.

Nothing in the library imports this package. ``python -m motorlink.cli`` and ``python -m motorlink``
run :func:`main`, as the ``motorlink`` console script does.
"""
from __future__ import annotations

from .entry import main
from .parser import CALIBRATION_FREE, build_parser

__all__ = ["main", "build_parser", "CALIBRATION_FREE"]
