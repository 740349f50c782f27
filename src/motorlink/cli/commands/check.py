"""``motorlink check``: the resonance conditions of Eq. (37), of a design over its crank cycle or of
given frequencies, through one function (:func:`check_report`).

A design's check is :func:`motorlink.analysis.resonance_check.design_resonance_report` (the same conditions
and risks as ``analyze`` and ``mms DESIGN``); given frequencies go to
:func:`motorlink.perturbation.resonance.check_resonances`. The command prints the
:class:`~motorlink.perturbation.resonance.ResonanceReport`'s summary, its JSON or ``--csv`` rows.
"""
from __future__ import annotations

import argparse
import json
import math
from typing import Any, Sequence

import numpy as np

from ...analysis.resonance_check import (
    CHECK_ANGLE_STEP_DEG,
    CHECK_MODES,
    design_resonance_report,
    off_resonance_cases,
)
from ...design.specs import Design
from ...errors import DesignError
from ...limits import check_kmax
from ...perturbation.resonance import ResonanceReport, check_resonances
from ..common import check_csv, load, parse_floats, write_table
from ..tables import check_rows

__all__ = ["check", "check_report", "check_command"]


def _paper_cases(design: Design) -> tuple[str, ...]:
    """The resonance cases the paper names for ``design`` (its ``[paper]`` table), none without one."""
    return tuple(design.paper.cases) if design.paper is not None else ()


def check_report(design: str | Design | None, *, frequencies: Sequence[float] | None = None,
                 omega0_hz: float | None = None, omega1_hz: float | None = None, kmax: int | None = None,
                 tolerance: float = 0.05, angles_deg: Sequence[float] | None = None,
                 count: int = CHECK_MODES) -> tuple[ResonanceReport, list[dict[str, Any]]]:
    """The resonance check of Eq. (37) behind ``motorlink check``.

    Parameters
    ----------
    design : a preset name, a TOML file or a :class:`Design`; None with ``frequencies``.
    frequencies : natural frequencies [Hz]; given, they replace the design's (no forcing is then
        known, and the conditions are ranked by whether they hold).
    omega0_hz, omega1_hz : magnetic pulsation Omega0 and crank speed Omega1 [Hz] (default: the design's).
    kmax : largest harmonic k, p of Omega1 (default: the design's N, 12 with frequencies only).
    tolerance : detuning tolerance |sigma|/omega_r as a fraction.
    angles_deg, count : crank angles of the design's sweep (their median step is used; default
        :data:`~motorlink.analysis.resonance_check.CHECK_ANGLE_STEP_DEG`) and the number of modes.

    Returns
    -------
    (report, off) : the :class:`ResonanceReport` over the crank cycle, ranked by risk
        (:func:`~motorlink.analysis.resonance_check.design_resonance_report`) or of the given frequencies
        (:func:`~motorlink.perturbation.resonance.check_resonances`); ``off`` the cases the paper
        names for the design that the check does not find (not near resonance at the operating speed).
    """
    if design is None and frequencies is None:
        raise DesignError("check: give a DESIGN or --frequencies F1,F2,...", hint="e.g. motorlink check paper-1links")
    d = None if design is None else design if isinstance(design, Design) else load(design)
    if omega0_hz is None:
        if d is None:
            raise DesignError("--omega0 is required with --frequencies and no design (magnetic pulsation, Hz)")
        omega0_hz = d.magnetic_frequency / (2 * math.pi)
    if omega1_hz is None:
        if d is None:
            raise DesignError("--omega1 is required with --frequencies and no design (crank speed, Hz)")
        omega1_hz = d.operating.crank_speed / (2 * math.pi)
    if frequencies is not None:
        report = check_resonances(np.asarray(frequencies, dtype=float), omega0_hz, omega1_hz,
                                  kmax=12 if kmax is None else kmax, tolerance=tolerance)
        return report, []
    assert d is not None
    step = CHECK_ANGLE_STEP_DEG
    if angles_deg is not None:
        a = np.asarray(angles_deg, dtype=float)
        step = float(np.median(np.diff(a))) if a.size > 1 else step
    report = design_resonance_report(d, kmax=kmax, tolerance=tolerance, angle_step_deg=step, count=count,
                                     omega0_hz=omega0_hz, omega1_hz=omega1_hz)
    cases = _paper_cases(d)
    off = off_resonance_cases(report, cases, np.asarray(report.natural_hz)[0]) if cases else []
    return report, off


def check_command(design: str | Design | None, *, frequencies: Sequence[float] | None = None,
                  omega0_hz: float | None = None, omega1_hz: float | None = None, kmax: int | None = None,
                  tolerance: float = 0.05, as_json: bool = False, top: int | None = 10) -> str:
    """The text of ``motorlink check`` (:func:`check_report`): the JSON of
    :meth:`ResonanceReport.to_dict` (with ``not_near_resonance``) or :meth:`ResonanceReport.summary`
    of the ``top`` conditions (None: all) and a line per paper case not near resonance."""
    report, off = check_report(design, frequencies=frequencies, omega0_hz=omega0_hz, omega1_hz=omega1_hz,
                               kmax=kmax, tolerance=tolerance)
    if as_json:
        out = report.to_dict()
        if off:
            out["not_near_resonance"] = off
        return json.dumps(out, indent=2)
    text = report.summary(top)
    for c in off:
        text += (f"\npaper case {c['expression']}: not near resonance at the operating speed "
                 f"(σ = {c['detuning_hz']:+.2f} Hz = {100 * c['relative_detuning']:+.0f} % at crank angle 0, "
                 f"outside ±{100 * tolerance:g} % over the whole cycle)")
    return text


def check(args: argparse.Namespace) -> str:
    """``motorlink check DESIGN | --frequencies F1,F2,... [--omega0] [--omega1] [--kmax] [--tolerance]``."""
    if args.kmax is not None:  # before the design's frequency bands are computed
        check_kmax(args.kmax)
    check_csv(args)
    out = check_command(args.design, frequencies=parse_floats(args.frequencies, "--frequencies"),
                        omega0_hz=args.omega0, omega1_hz=args.omega1, kmax=args.kmax, tolerance=args.tolerance,
                        as_json=args.json or bool(args.csv), top=None if args.all else args.top)
    if args.csv:  # every condition, ranked (as --json)
        written = write_table(args, check_rows(json.loads(out)))
        return out if args.json else written
    return out
