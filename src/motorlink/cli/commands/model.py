"""The model commands: ``elements`` (the element models of Eq. 7 and 16 with a design's numbers)
and ``modes`` (natural frequencies over the crank cycle, Eq. 35).

The library returns the data (:func:`motorlink.reports.summary.element_data`) and the
:class:`~motorlink.model.modal.ModeSweep`; these commands print their text, JSON or ``--csv`` rows.
"""
from __future__ import annotations

import argparse
import json
from typing import Any

import numpy as np

from ...errors import DesignError
from ...model.system import MotorLinkageSystem, load_any_design, parse_angles
from ...progress import Progress
from ...reports.summary import element_data
from ..common import check_csv, load, write_table
from ..tables import elements_rows, modes_rows

__all__ = ["elements", "elements_text", "modes", "modes_command"]


def _fmt_matrix(a: Any) -> list[str]:
    return ["    [" + " ".join(f"{x:10.4g}" for x in row) + "]" for row in np.asarray(a)]


def elements_text(data: dict[str, Any]) -> str:
    """The element models of :func:`~motorlink.reports.summary.element_data` as text: the motor
    element (Eq. 7) and the beam element of each link (Eq. 16) evaluated with the design's numbers."""
    mo = data["motor"]
    head = f"Element models (eccentricity series order {data['eccentricity_order']}, MMF space harmonic "
    lines = [head + f"{data['mmf_pole_pairs']})"]
    lines.append("  motor element, DOFs (u1, u2 rotor transverse; u3, u4 shaft torsion)")
    lines.append("   mass m1 [kg, kg m^2]:")
    lines += _fmt_matrix(mo["mass_m1"])
    lines.append("   stiffness k1 [N/m, N m/rad]:")
    lines += _fmt_matrix(mo["stiffness_k1"])
    lines.append("   magnetic stiffness K01 = K11 + K12 cos(Omega0 t) + K13 sin(Omega0 t) [N/m], rotor block:")
    for name, k in mo["magnetic_stiffness_rotor_block"].items():
        lines.append(f"    {name}: " + "  ".join(f"{x:11.4g}" for x in np.ravel(k)))
    for link_name, li in data["links"].items():
        lines.append(
            f"  {link_name}: {li['elements']} beam element(s) of {li['element_length_m'] * 1e3:.1f} mm, "
            f"EA = {li['EA_n']:.4g} N, EI = {li['EI_n_m2']:.4g} N m^2, "
            f"rho A = {li['rho_a_kg_m']:.4g} kg/m; element mass {li['element_mass_kg']:.4g} kg, "
            f"trace(k2) = {li['trace_k2']:.4g}"
        )
    return "\n".join(lines)


def elements(args: argparse.Namespace) -> str:
    """``motorlink elements DESIGN``: the symbolic element models with the design's numbers."""
    check_csv(args)
    with Progress(2) as bar:
        with bar.stage(f"loading {args.design}"):
            design = load(args.design)
        with bar.stage("element models (symbolic derivation, cached after the first run)"):
            data = element_data(design)
    if args.csv:
        written = write_table(args, elements_rows(data))
        if not args.json:
            return written
    return json.dumps(data, indent=2) if args.json else elements_text(data)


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
