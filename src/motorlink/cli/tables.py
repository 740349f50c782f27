"""The tables that the commands print, as CSV rows (``--csv FILE``, issue 14).

Each ``*_rows`` function turns the JSON-ready data a command already computes into a list
of rows (dicts with the same keys, units in the column names); :func:`write_csv` writes them
without replacing an existing file unless ``force`` (the rule of ``init``, ``mms --latex`` and
``calibrate --out``: :func:`motorlink.reports.output_folder.write_new_file`).
"""
from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any, Sequence

from ..errors import OutputError
from ..reports.output_folder import write_new_file

__all__ = ["write_csv", "presets_rows", "material_rows", "modes_rows", "check_rows", "calibrate_rows",
           "elements_rows", "simulate_rows"]


def _cell(v: Any) -> Any:
    if isinstance(v, (list, tuple)):
        return "; ".join(str(x) for x in v)  # one cell; items may contain spaces ("6*Omega1 - omega2")
    return "" if v is None else v


def write_csv(path: str | Path, rows: Sequence[dict[str, Any]], *, force: bool = False) -> str:
    """Write ``rows`` (dicts, the first one's keys are the header) as CSV to ``path``;
    returns the line to print. An existing ``path`` is replaced only with ``force``."""
    if not rows:
        raise OutputError(f"--csv file {path}: the command produced no table rows; nothing written")
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: _cell(v) for k, v in r.items()})
    written = write_new_file(Path(path), buf.getvalue(), force=force, what="--csv file")
    return f"wrote {written} ({len(rows)} rows, columns: {', '.join(rows[0])})"


def presets_rows(presets: Sequence[tuple[str, str]]) -> list[dict[str, Any]]:
    """One row per built-in design: name and description (the table of ``presets``)."""
    return [{"name": n, "description": d} for n, d in presets]


def material_rows(report: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per link: effective moduli [Pa], density [kg/m^3] and the rules used (``material``)."""
    return [{"link": link, "axial_modulus_pa": d["axial_modulus_pa"], "shear_modulus_pa": d["shear_modulus_pa"],
             "density_kg_m3": d["density_kg_m3"], "micromechanics": d["micromechanics"],
             "axial_modulus_rule": d["axial_modulus_rule"]} for link, d in report["links"].items()]


def modes_rows(sweep: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per crank angle; modes numbered from 1."""
    rows = []
    for a, f in zip(sweep["crank_angle_deg"], sweep["frequency_hz"]):
        row: dict[str, Any] = {"crank_angle_deg": a}
        row.update({f"mode_{r + 1}_hz": x for r, x in enumerate(f)})
        rows.append(row)
    return rows


def check_rows(report: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per resonance condition, in the ranked order of ``check``; ``rank`` from 1."""
    return [{"rank": i + 1, **c} for i, c in enumerate(report["conditions"])]


def calibrate_rows(result: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per matched mode: target, initial and fitted frequency, relative residual."""
    return [{"mode": m, "target_hz": t, "initial_hz": i, "fitted_hz": f, "relative_residual": r}
            for m, t, i, f, r in zip(result["modes"], result["target_hz"], result["initial_hz"], result["fitted_hz"],
                                     result["relative_residuals"])]


def elements_rows(data: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per link: its beam elements (the table of ``elements``)."""
    return [{"link": name, **d} for name, d in data["links"].items()]


def simulate_rows(response: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per labelled peak of the coupler-midpoint spectrum (the table of ``simulate``)."""
    return [{"frequency_hz": p["frequency_hz"], "amplitude_m": p["amplitude_m"], "label": p["label"],
             "family": p["family"], "alternatives": p["alternatives"]} for p in response["peaks"]]
