"""What the command line and the report share about a design.

``element_data`` are the element models of Section 2.1-2.2 and the Appendix evaluated for a
design (``motorlink elements``); ``design_resonance_report`` is the resonance check of Eq. (37)
over the crank cycle from the model's ω_r(φ1) (``motorlink check``, ``analyze``, ``mms``).
It only reads results; nothing upstream imports it. The text of these commands is printed by
:mod:`motorlink.cli.commands`.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ..design.specs import Design

__all__ = ["element_data", "design_frequency_bands", "design_resonance_report",
           "CHECK_ANGLE_STEP_DEG", "CHECK_MODES", "off_resonance_cases", "design_mms_analysis"]

#: Crank-angle step of the resonance check over the cycle, the same in `check`, `analyze`
#: (full and --quick) and `mms`, so that every command reports the same conditions.
CHECK_ANGLE_STEP_DEG = 5.0
#: Modes compared with the frequency factors (the modes of the modal equations, Eq. 36).
CHECK_MODES = 3


def element_data(design: Design) -> dict:
    """The element models of ``design`` as JSON-ready numbers (``motorlink elements --json``):
    the motor element (Eq. 7: mass ``m1``, stiffness ``k1``, magnetic stiffness parts
    ``K11, K12, K13`` of the rotor block) and, per link, its beam elements (Eq. 16)."""
    from ..materials import effective_material
    from ..symbolic import element_models

    em = element_models(eccentricity_order=design.options.eccentricity_order,
                        mmf_pole_pairs=design.motor.mmf_pole_pairs)
    m, sh = design.motor, design.motor.shaft
    mass = np.array(em.motor.mass(sh.l11, sh.l12, sh.l13, sh.density * sh.area, sh.density * sh.polar_moment,
                                  m.rotor_mass, m.rotor_inertia), dtype=float)
    stiff = np.array(em.motor.stiffness(sh.l11, sh.l12, sh.l13, sh.youngs_modulus * sh.second_moment,
                                        sh.shear_modulus * sh.polar_moment), dtype=float)
    parts = [np.array(x, dtype=float) for x in em.motor.magnetic_stiffness_parts(
        m.stator_inner_radius, m.core_length, m.permeance, m.sigma, m.stator_mmf, m.rotor_mmf, m.current_phase)]
    links = {}
    for link_name, link in design.links.items():
        eff = effective_material(link.material)
        n_el = getattr(design.mesh, link_name)
        le = link.length / n_el
        mb = np.array(em.beam.mass(le, eff.density * link.area), dtype=float)
        kb = np.array(em.beam.stiffness(le, eff.axial_modulus * link.area, eff.axial_modulus * link.second_moment),
                      dtype=float)
        links[link_name] = {"elements": int(n_el), "element_length_m": le, "EA_n": eff.axial_modulus * link.area,
                            "EI_n_m2": eff.axial_modulus * link.second_moment,
                            "rho_a_kg_m": eff.density * link.area,
                            "element_mass_kg": float(mb[np.ix_([0, 4], [0, 4])].sum()),
                            "trace_k2": float(np.trace(kb))}
    return {"design": design.name, "eccentricity_order": em.order, "mmf_pole_pairs": em.mmf_pole_pairs,
            "motor": {"dofs": ["u1", "u2", "u3", "u4"], "mass_m1": mass.tolist(), "stiffness_k1": stiff.tolist(),
                      "magnetic_stiffness_rotor_block": {n: k[:2, :2].tolist()
                                                         for n, k in zip(("K11", "K12", "K13"), parts)}},
            "links": links}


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


def design_resonance_report(design: Design, *, kmax: int | None = None, tolerance: float = 0.05,
                            angle_step_deg: float = CHECK_ANGLE_STEP_DEG, count: int = CHECK_MODES,
                            omega0_hz: float | None = None, omega1_hz: float | None = None):
    """The resonance check of Eq. (37) of a design over its crank cycle, ranked by risk.

    The natural frequencies come from the model at every ``angle_step_deg`` of the cycle;
    the modal forcing (``F0Dk``, ``K012/K013``, ``K0eps``, damping) from its modal equations
    (Eq. 36) at crank angle 0. Every command that checks a design calls this, so that they
    report the same numbers.
    """
    from ..model import build_system
    from ..perturbation.resonance import ModalForcing, check_resonances

    system = build_system(design)
    count = min(int(count), system.dofmap.n_independent)
    angles = np.arange(0.0, 360.0, float(angle_step_deg))
    sweep = system.sweep(np.radians(angles), count)
    modal = system.modal(count, angle=0.0, matrices="frozen")
    w0 = design.magnetic_frequency / (2 * math.pi) if omega0_hz is None else omega0_hz
    w1 = design.operating.crank_speed / (2 * math.pi) if omega1_hz is None else omega1_hz
    N = design.options.fourier_terms if kmax is None else kmax
    return check_resonances(np.asarray(sweep.frequencies_hz)[:, :count], w0, w1, kmax=N, tolerance=tolerance,
                            crank_angles_deg=angles, forcing=ModalForcing.from_modal(modal))


def off_resonance_cases(report, cases: Sequence[str], natural_hz_at_0: Sequence[float]) -> list[dict]:
    """The named cases (e.g. the paper's) that the check over the cycle does not find: not near
    resonance at the operating speed. Each ``{"expression", "detuning_hz", "relative_detuning"}``
    at crank angle 0."""
    from ..perturbation.resonance import parse_combination

    out = []
    n = report.n_modes
    base = np.concatenate([[report.omega0_hz, report.omega1_hz], np.asarray(natural_hz_at_0, float)[:n]])
    for e in cases:
        if report.find(e) is not None:
            continue
        v = np.asarray(parse_combination(e, n), float)
        j = int(np.nonzero(v[2:] < 0)[0][0]) if np.any(v[2:] < 0) else int(np.nonzero(v[2:])[0][0])
        sigma = float(v @ base[: len(v)])
        out.append({"expression": e, "detuning_hz": sigma, "relative_detuning": sigma / float(base[2 + j])})
    return out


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


def case_is_off_resonance(result, case) -> bool:
    """Whether a case of an analysis run (:class:`~motorlink.reports.analyze.ResonanceCaseResult`)
    is not near resonance at the operating speed: one of its relations is not found by the
    check over the crank cycle (it holds at no crank angle within the tolerance)."""
    from ..perturbation.resonance import format_relation

    rep = result.data.get("resonance")
    if rep is None:
        return False
    paper = getattr(case, "paper", None)
    vectors = list(paper.case.vectors) if paper is not None else ([case.coefficients] if case.coefficients else [])
    n = rep.n_modes
    for v in vectors:
        v = tuple(v)
        if any(v[2 + n:]):  # a relation on modes the check does not cover: cannot say
            return False
        if rep.find(format_relation(v[: 2 + n])) is None:
            return True
    return False
