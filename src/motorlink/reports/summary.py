"""What the command line and the report share about a design.

``design_resonance_report`` (from
:mod:`motorlink.analysis.resonance_check`) is the resonance check of Eq. (37) over the crank
cycle from the model's ω_r(φ1) (``motorlink check``, ``analyze``, ``mms``).
It only reads results; nothing upstream imports it. The text of these commands is printed by
:mod:`motorlink.cli.commands`.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from ..analysis.resonance_check import CHECK_ANGLE_STEP_DEG, CHECK_MODES, design_resonance_report, off_resonance_cases
from ..design.specs import Design

__all__ = ["design_frequency_bands", "design_resonance_report",
           "CHECK_ANGLE_STEP_DEG", "CHECK_MODES", "off_resonance_cases", "design_mms_analysis"]


def design_frequency_bands(design: Design, *, angles_deg: Sequence[float], count: int = 3,
                           include_motor: bool | None = None):
    """Natural frequencies [Hz] of ``design`` at the given crank angles (rows) for
    ``count`` modes (columns)."""
    from ..model import build_system

    if include_motor is not None and include_motor != design.options.include_motor:
        from dataclasses import replace

        design = replace(design, options=replace(design.options, include_motor=include_motor))
    system = build_system(design)
    sweep = system.mode_sweep(np.radians(np.asarray(angles_deg, dtype=float)), count=count)
    return np.asarray(sweep.frequencies_hz)


def design_mms_analysis(design: Design, case: str | None = None):
    """``motorlink mms DESIGN [--case REL]``: the multiple-scales analysis of the design's Eq. (36)
    (:func:`motorlink.analysis.design_modal.paper_resonance_analysis`), of the one case ``case``
    (e.g. ``"6*Omega1 - omega1"``) when given; its check over the cycle is the ranked one of
    ``check`` (:func:`design_resonance_report`)."""
    from ..analysis.design_modal import design_case, paper_resonance_analysis
    from ..errors import DesignError
    from ..perturbation.frequency_factors import canonical_sign
    from ..perturbation.resonance import format_relation, parse_combination

    kw = {"check_angles": int(round(360 / CHECK_ANGLE_STEP_DEG))}
    if case is None:
        return _ranked(paper_resonance_analysis(design, **kw), design)
    text = case.replace("≈ 0", "").replace("≈0", "").strip()
    v = canonical_sign(parse_combination(text, CHECK_MODES))
    if v[0] == 0 and v[1] == 0:
        raise DesignError(f"--case = {case!r}: an internal resonance (no Omega0, Omega1) is not a forced case",
                          hint="e.g. --case '6*Omega1 - omega1' or 'Omega0 - Omega1 - omega1'")
    if v[0] < 0 or (v[0] == 0 and v[1] < 0):
        v = tuple(-x for x in v)
    kind = "super-harmonic" if v[0] == 0 else "combination"
    pc = design_case(f"{format_relation(v)} ≈ 0", [v], "user", kind)
    return _ranked(paper_resonance_analysis(design, cases=[pc], **kw), design)


def _ranked(analysis, design: Design):
    """The analysis with its check over the cycle replaced by :func:`design_resonance_report`
    (the same conditions, ranked by risk with the same numbers as ``check`` and ``analyze``)."""
    analysis.report = design_resonance_report(design, tolerance=analysis.tolerance)
    return analysis
