"""The design commands: ``presets``, ``init`` and ``material``.

They read designs and the effective braided composite only (:func:`motorlink.materials.design_materials`),
so they stay quick: no symbolic or numeric engine is imported.
"""
from __future__ import annotations

import argparse
import json

from ...design import list_presets, write_preset
from ...materials import design_materials
from ..common import check_csv, load, write_table
from ..tables import material_rows, presets_rows

__all__ = ["presets", "init", "material"]


# ---------------------------------------------------------------- presets, init
def presets(args: argparse.Namespace) -> str:
    """``motorlink presets [--json] [--csv FILE]``: the built-in designs."""
    rows = list_presets()
    if args.csv:
        written = write_table(args, presets_rows(rows))
        if not args.json:
            return written
    if args.json:
        return json.dumps([{"name": n, "description": d} for n, d in rows], indent=2)
    width = max(len(n) for n, _ in rows)
    return "\n".join(f"{n:<{width}}  {d}" for n, d in rows)


def init(args: argparse.Namespace) -> str:
    """``motorlink init FILE [--from PRESET] [--force]``: an editable TOML design."""
    path = write_preset(args.source, args.file, overwrite=args.force)
    return f"wrote {path} (from preset {args.source}); edit it and run: motorlink analyze {path}"


# ---------------------------------------------------------------- material, elements
def material(args: argparse.Namespace) -> str:
    """``motorlink material DESIGN``: effective braided-composite properties per link (Section 2.2)."""
    check_csv(args)
    materials = design_materials(load(args.design))
    if args.csv:
        written = write_table(args, material_rows(materials.to_dict()))
        if not args.json:
            return written
    return json.dumps(materials.to_dict(), indent=2) if args.json else materials.summary()
