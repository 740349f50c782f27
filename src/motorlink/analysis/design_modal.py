"""The paper's own modal system (Eq. 36) through the multiple-scales engine (Section 3-4).

Implements, for a :class:`~motorlink.design.specs.Design`, the chain the paper follows in
Section 4: the modal equations (Eq. 36) with the design's OWN coefficients, the frequency
factors (Eq. 37) and the resonance conditions (1)-(7) they meet over the crank cycle, and
for the resonance cases the paper names (super-harmonic 10Ω1 ≈ ω1, combination
Ω0 − Ω1 ≈ ω1 and both at once for the 1-links; Ω0 + Ω1 ≈ ω1 and 11Ω1 ≈ ω1 for the
2-links) plus the cases the check finds near the operating point, the solvability
conditions, modulation equations and frequency-response curves.

The modal equations and their coefficients live in :mod:`motorlink.analysis.design_equations`
(Eq. 36 and its mapping onto the engine), the cases in :mod:`motorlink.analysis.design_cases`;
this module analyses the cases (with a bounded memo of the derived results) and re-exports
every public name of both.

Hands :class:`PaperResonanceAnalysis` (solvability conditions and response curves per case)
to the reports (its figure: :mod:`motorlink.reports.plotting.paper_resonance`) and, through
:func:`modal_rhs` / :func:`modal_problem` (re-exported), the same Eq. (36) as a CasADi Function
to :mod:`motorlink.numeric` (time integration, continuation).
"""
from __future__ import annotations

import hashlib
import json
import math
from collections import OrderedDict
from dataclasses import dataclass, field, replace
from typing import Any, Sequence

import numpy as np
import sympy as sp

from ..errors import DesignError, MotorlinkError
from ..perturbation.oscillators import WeaklyNonlinearSystem
from .amplitude_relation import SYMPY_ERRORS
from .design_cases import PaperCase, case_relation, design_case, paper_cases
from .design_equations import (
    EPS,
    EPSILON_TERMS,
    ModalCoefficients,
    _check_terms,
    effective_frequencies,
    modal_coefficients,
    modal_oscillators,
    modal_problem,
    modal_rhs,
    symbolic_modal_oscillators,
)

__all__ = [
    "EPSILON_TERMS",
    "ModalCoefficients",
    "modal_coefficients",
    "modal_oscillators",
    "modal_rhs",
    "modal_problem",
    "effective_frequencies",
    "PaperCase",
    "paper_cases",
    "CaseAnalysis",
    "analyze_case",
    "PaperResonanceAnalysis",
    "paper_resonance_analysis",
    "design_case",
    "case_relation",
    "symbolic_modal_oscillators",
]

# ----------------------------------------------------------------- results
@dataclass(frozen=True)
class CaseAnalysis:
    """The multiple-scales analysis of one case with the design's coefficients.

    Attributes
    ----------
    case : the case.
    nominal_detuning : σ of each relation at the nominal Ω0, Ω1 [rad/s].
    holds_at_nominal : whether every |σ|/ω_j is within the tolerance at the nominal speeds.
    excited : whether the solvability conditions hold a term the case's excitation drives
        (a slow exponential: soft forcing, parametric or combination term).
    solvability : SolvabilityResult (None if the derivation failed: see ``notes``).
    relation : FrequencyResponseRelation of the resonant mode (None when none exists).
    curve : dict ``sigma, a, stable, excitation`` [rad/s, modal amplitude] or None.
    peak : dict ``a, sigma, excitation`` or None.
    force_scale : factor applied to F0Dk for the case's crank speed ((Ω1,case/Ω1)²).
    notes : what was found.
    centre : the backbone detuning the curve is centred on [rad/s].
    """

    case: PaperCase
    nominal_detuning: tuple
    holds_at_nominal: bool
    excited: bool
    solvability: Any = None
    relation: Any = None
    curve: dict | None = None
    peak: dict | None = None
    force_scale: float = 1.0
    notes: list = field(default_factory=list)
    centre: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record of the case (name, source, type, relations, variable and the solved conditions)."""
        d: dict[str, Any] = {
            "name": self.case.name,
            "source": self.case.source,
            "type": self.case.type,
            "relations": [f"{s} = {sp.sstr(e)}" for s, e in self.case.relations],
            "variable": self.case.variable,
            "nominal_detuning_rad_s": [float(x) for x in self.nominal_detuning],
            "holds_at_nominal": bool(self.holds_at_nominal),
            "excited": bool(self.excited),
            "force_scale": float(self.force_scale),
            "notes": list(self.notes),
        }
        if self.solvability is not None:
            d["solvability"] = {f"d{A}/dT1": sp.sstr(cnd) for A, cnd in zip(self.solvability.A,
                                                                            self.solvability.conditions)}
        if self.relation is not None:
            d["frequency_response_relation"] = sp.sstr(self.relation.relation) + " = 0"
        if self.peak is not None:
            d["peak"] = {k: float(v) for k, v in self.peak.items()}
        return d


@dataclass(frozen=True)
class PaperResonanceAnalysis:
    """Resonance analysis of a design's own Eq. (36) (result of :func:`paper_resonance_analysis`).

    Keeps its inputs: ``design``, ``include_motor``, the full ``modal_system``, the retained
    ``coefficients``, the ``report`` (ResonanceReport over the crank cycle), the
    ``frozen_report`` (at the frozen crank angle; the check cases come from it) and one
    :class:`CaseAnalysis` per case.
    """

    design: Any
    include_motor: bool
    modal_system: Any
    coefficients: ModalCoefficients
    report: Any
    cases: list
    full_sizes: dict
    rotor_modes: tuple
    tolerance: float
    epsilon_terms: tuple
    frozen_report: Any = None

    def coefficient_table(self) -> str:
        """The sizes of every coefficient group, retained modes and all modes."""
        s = self.coefficients.sizes()
        lines = [f"  {'coefficient':26s} {'retained modes':>15s} {'all modes':>12s}"]
        for k, v in s.items():
            lines.append(f"  {k:26s} {v:15.4g} {self.full_sizes.get(k, float('nan')):12.4g}")
        return "\n".join(lines)

    def summary(self) -> str:
        """Crank and magnetic speeds, modes, coefficient check and the cases, as text."""
        c = self.coefficients
        ms = self.modal_system
        lines = [
            f"Resonance analysis of Eq. (36) for {self.design.name!r} "
            f"({'with' if self.include_motor else 'without'} the motor)",
            f"  Omega1 = {c.crank_speed / (2 * math.pi):.4g} Hz, "
            f"Omega0 = {c.magnetic_frequency / (2 * math.pi):.4g} Hz; retained modes {list(c.modes)}: "
            + ", ".join(f"{w / (2 * math.pi):.2f}" for w in c.omega) + " Hz",
            "  rotor (magnetic) modes: " + (", ".join(
                f"{m} ({ms.frequencies_hz[m - 1]:.1f} Hz)" for m in self.rotor_modes) or "none (no motor element)"),
            "  coefficient sizes (Eq. 36):",
            self.coefficient_table(),
            f"  resonance check over the crank cycle: {len(self.report.conditions)} conditions within "
            f"{100 * self.tolerance:g} %",
        ]
        for i, cond in enumerate(self.report.conditions[:6]):
            lines.append(f"    [{i}] {cond}")
        if self.frozen_report is not None:
            lines.append(f"  at the frozen crank angle: {len(self.frozen_report.conditions)} conditions")
            for i, cond in enumerate(self.frozen_report.conditions[:6]):
                lines.append(f"    [{i}] {cond}")
        lines.append("  cases:")
        for ca_ in self.cases:
            sig = ", ".join(f"{x / (2 * math.pi):+.3f} Hz" for x in ca_.nominal_detuning)
            lines.append(f"    {ca_.case.name} [{ca_.case.source}, {ca_.case.type}]: nominal sigma {sig}; "
                         f"{'holds' if ca_.holds_at_nominal else 'does not hold'} at the nominal speeds; "
                         f"{'excited' if ca_.excited else 'NOT excited (zero coefficients)'}")
            if ca_.peak is not None:
                lines.append(f"      peak: modal amplitude {ca_.peak['a']:.4g} at {ca_.case.variable} = "
                             f"{ca_.peak['excitation'] / (2 * math.pi):.4f} Hz (sigma = {ca_.peak['sigma']:.4g} rad/s)")
            for n in ca_.notes:
                lines.append(f"      - {n}")
        return "\n".join(lines)

    __str__ = summary

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record (coefficient sizes, check, cases with their conditions)."""
        return {
            "design": self.design.name,
            "include_motor": self.include_motor,
            "modes": list(self.coefficients.modes),
            "frequencies_hz": [float(w / (2 * math.pi)) for w in self.coefficients.omega],
            "rotor_modes": list(self.rotor_modes),
            "coefficient_sizes": self.coefficients.sizes(),
            "coefficient_sizes_all_modes": self.full_sizes,
            "resonance_check": self.report.to_dict(),
            "resonance_check_frozen": self.frozen_report.to_dict() if self.frozen_report is not None else None,
            "cases": [c.to_dict() for c in self.cases],
            "epsilon_terms": list(self.epsilon_terms),
        }

    def to_json(self, indent: int | None = 2) -> str:
        """The analysis as JSON text (:meth:`to_dict`)."""
        return json.dumps(self.to_dict(), indent=indent, ensure_ascii=False)

    def to_frame(self) -> Any:
        """One row per case."""
        import pandas as pd

        rows = []
        for c in self.cases:
            rows.append({"case": c.case.name, "source": c.case.source, "type": c.case.type,
                         "variable": c.case.variable,
                         "nominal_detuning_hz": c.nominal_detuning[0] / (2 * math.pi),
                         "holds_at_nominal": c.holds_at_nominal, "excited": c.excited,
                         "peak_amplitude": c.peak["a"] if c.peak else np.nan,
                         "peak_excitation_hz": c.peak["excitation"] / (2 * math.pi) if c.peak else np.nan})
        return pd.DataFrame(rows)

    def latex(self) -> str:
        """The solvability conditions of every case as LaTeX."""
        out = [f"% Eq. (36) of {self.design.name}: multiple scales (motorlink)"]
        for c in self.cases:
            out.append(f"\\paragraph{{{c.case.name}}}")
            if c.solvability is not None:
                out.append(c.solvability.latex())
            if c.relation is not None:
                out.append("$$" + sp.latex(c.relation.relation) + " = 0$$")
            out.extend(f"% {n}" for n in c.notes)
        return "\n".join(out)

    def plot(self, path: Any = None) -> Any:
        """Frequency-response curves (modal amplitude vs the case's excitation frequency)."""
        from ..reports.plotting.paper_resonance import plot_paper_resonance_analysis

        return plot_paper_resonance_analysis(self, path)


# ----------------------------------------------------------------- the analysis
def _slow_forced(res: Any) -> bool:
    """Whether a solvability condition holds a slow exponential (a resonant excitation)."""
    Es = set(res.slow)
    return any(cnd.has(*Es) for cnd in res.conditions) if Es else False


def _with_numbers(system: WeaklyNonlinearSystem, relations: Sequence[tuple], keep: str
                  ) -> tuple[WeaklyNonlinearSystem, list[tuple]]:
    """Replace ``omega<m>`` and the excitation frequency other than ``keep`` by exact rationals.

    The particular solutions of the hard forcing then have numeric denominators: the
    solvability conditions stay short (a design has dozens of modal coefficients) and
    which frequencies are resonant is decided on exact numbers. (The engine itself now
    handles phases inside symbolic denominators as well; this is for size and speed.)
    """
    rep = {}
    for sym, val in system.parameters.items():
        if sym.name.startswith("omega") or (sym.name in ("Omega0", "Omega1") and sym.name != keep):
            rep[sym] = sp.Rational(repr(float(val)))
    eqs = tuple(sp.expand(e.xreplace(rep)) for e in system.equations)
    rels = [(s_, sp.expand(e.xreplace(rep))) for s_, e in relations]
    params = {k: v for k, v in system.parameters.items() if k not in rep}
    return WeaklyNonlinearSystem(system.coordinates, eqs, system.eps, params, (), system.source), rels


def _floated(res: Any, digits: int = 30) -> Any:
    """The solvability result with its exact rationals as ``digits``-digit Floats.

    The derivation runs on exact numbers (resonance decided exactly); the response
    evaluation then works on floats (the exact rationals grow past the float range).
    """
    def f(e):
        return sp.N(e, digits) if isinstance(e, sp.Basic) else e

    # a new (frozen) result; its derived-form cache starts empty (the forms are of the floats)
    return replace(res, conditions=tuple(f(e) for e in res.conditions),
                   first_order=tuple(f(e) for e in res.first_order), polar=tuple(f(e) for e in res.polar),
                   phase_rates=tuple(f(e) for e in res.phase_rates), cartesian=tuple(f(e) for e in res.cartesian),
                   _cache={})


def _case_variable_value(case: PaperCase, params: dict, sigma: float = 0.0) -> float:
    """Value of the case's excitation variable at its first detuning = ``sigma`` (others 0)."""
    for s, e in case.relations:
        if s.name == case.variable:
            vals = {sp.Symbol(k, real=True): v for k, v in params.items()}
            vals.update({d: 0.0 for d in case.detunings})
            vals[case.detunings[0]] = float(sigma)
            vals[EPS] = 1.0
            return float(e.xreplace(vals))
    raise DesignError(f"case {case.name!r}: no relation for {case.variable}")  # pragma: no cover


def _resonant_mode(vector: Sequence[int]) -> int:
    """The 1-based mode of the natural frequency a relation ``excitation - omega_j`` tunes to
    (the first mode with a negative coefficient once the excitation's is positive)."""
    v = list(vector)
    if v[0] < 0 or (v[0] == 0 and v[1] < 0):
        v = [-x for x in v]
    for m in range(1, len(v) - 1):
        if v[1 + m] < 0:
            return m
    # e.g. Ω0 − 17Ω1 + ω1 ≈ 0, i.e. 17Ω1 − Ω0 ≈ ω1: the excitation is a difference whose
    # Ω0 coefficient is negative; the mode then sits on the other side
    for m in range(1, len(v) - 1):
        if v[1 + m] > 0:
            return m
    raise DesignError(f"relation {tuple(vector)}: no natural frequency in it")


def analyze_case(
    coefficients: ModalCoefficients,
    case: PaperCase,
    *,
    epsilon_terms: Sequence[str] = EPSILON_TERMS,
    tolerance: float = 0.05,
    span: float = 0.08,
    points: int = 401,
    force_scale: float | None = None,
    cache: bool = True,
) -> CaseAnalysis:
    """Multiple scales of Eq. (36) for one case: solvability conditions, frequency response.

    The F0Dk are the self-excitation at the nominal crank speed.  For a case that moves Ω1
    (``variable == "Omega1"``) they are scaled by (Ω1,case/Ω1)² (F_D = −M U_ω Ω1², Eq.
    29-30), Ω1,case being the crank speed at the centre of the curve (the backbone: the
    linear frequency shift of the ε-terms), and held fixed across the (narrow) curve;
    ``force_scale`` fixes the factor instead (1: no scaling).  The curve spans σ in
    ±``span`` ω_j around the backbone.  ``cache`` (default) reuses the result of an identical
    earlier call in this process (:data:`ANALYSIS_MEMO_SIZE`; the same numbers, a copy) and
    the engine's disk cache of derivations (:mod:`motorlink.perturbation.derivation_cache`:
    solvability conditions and frequency-response relation); False derives again.
    """
    terms = _check_terms(epsilon_terms)
    c = coefficients
    if force_scale is not None:
        return _analyze(c, case, terms, tolerance, span, points, float(force_scale), [], cache=cache)
    scale = 1.0
    params = {f"omega{m}": float(w) for m, w in zip(c.modes, c.omega)}
    params.update({"Omega1": c.crank_speed, "Omega0": c.magnetic_frequency})
    if case.variable != "Omega1":
        return _analyze(c, case, terms, tolerance, span, points, 1.0, [], cache=cache)
    w1 = _case_variable_value(case, params)
    scale = (w1 / c.crank_speed) ** 2
    out = _analyze(c, case, terms, tolerance, span, points, scale, [], cache=cache)
    if out.relation is not None and out.centre != 0.0:
        w1c = _case_variable_value(case, params, out.centre)
        sc = (w1c / c.crank_speed) ** 2
        if abs(sc / scale - 1) > 1e-3:
            out = _analyze(c, case, terms, tolerance, span, points, sc, [], cache=cache)
            w1 = w1c
            scale = sc
    if abs(scale - 1) > 1e-12:
        out.notes.append(f"F0Dk scaled by (Omega1_case/Omega1)^2 = {scale:.4g} (crank speed at the centre of the "
                         f"curve {w1 / (2 * math.pi):.4g} Hz), held fixed along the curve")
    return out


#: What a derivation step of :func:`_analyze_uncached` may raise and is reported in the case's
#: notes: the engine's own errors, SymPy's (unsupported term, polynomial errors) and numeric ones.
DERIVATION_ERRORS: tuple[type[BaseException], ...] = (MotorlinkError, np.linalg.LinAlgError, *SYMPY_ERRORS)


#: Per-process memo of :func:`_analyze` (the multiple-scales derivation of one case with the
#: design's numbers, its frequency-response relation and curve), keyed by the content of the
#: coefficients and every argument; bounded (least recently used dropped past
#: :data:`ANALYSIS_MEMO_SIZE`). The main job derives a case in the multiple-scales stage and
#: again in :func:`~motorlink.analysis.design_response.paper_frequency_response`; the second
#: call gets a copy of the first result. :func:`clear_analysis_memo` empties it.
ANALYSIS_MEMO_SIZE = 32
_ANALYSIS_MEMO: "OrderedDict[tuple, CaseAnalysis]" = OrderedDict()


def clear_analysis_memo() -> None:
    """Forget every memoised case analysis (see :data:`ANALYSIS_MEMO_SIZE`)."""
    _ANALYSIS_MEMO.clear()


#: Fields of :class:`ModalCoefficients` the case analysis never reads (only the CasADi right side
#: :func:`modal_rhs` does): left out of the memo key. The main job's modal stage and
#: :func:`~motorlink.analysis.design_response.paper_frequency_response` compute the modes with
#: different mode counts, and their ``F0D_mean`` differ by round-off (4e-17 of 0.69), which made
#: the response stage miss the memo.
_NOT_ANALYSED = ("F0D_mean", "damping_matrix")


def _coefficients_digest(c: ModalCoefficients) -> str:
    """SHA-256 of every field of ``c`` the case analysis reads (arrays by dtype, shape and bytes;
    :data:`_NOT_ANALYSED` left out)."""
    h = hashlib.sha256()
    for name in c.__dataclass_fields__:
        if name in _NOT_ANALYSED:
            continue
        v = getattr(c, name)
        h.update(name.encode())
        if isinstance(v, np.ndarray):
            a = np.ascontiguousarray(v)
            h.update(f"{a.dtype.str}{a.shape}".encode())
            h.update(a.tobytes())
        else:
            h.update(repr(v).encode())
    return h.hexdigest()


def _copy_analysis(a: CaseAnalysis) -> CaseAnalysis:
    """A copy whose mutable parts (notes, curve, peak) the caller may change."""
    return replace(a, notes=list(a.notes), curve=None if a.curve is None else dict(a.curve),
                   peak=None if a.peak is None else dict(a.peak))


def _analyze(c: ModalCoefficients, case: PaperCase, terms: tuple, tolerance: float, span: float, points: int,
             scale: float, notes: list, *, cache: bool = True) -> CaseAnalysis:
    """:func:`_analyze_uncached` through the memo (``cache=False``: derive again, store nothing)."""
    if not cache:
        return _analyze_uncached(c, case, terms, tolerance, span, points, scale, notes, cache=False)
    key = (_coefficients_digest(c), case, tuple(terms), float(tolerance), float(span), int(points), float(scale),
           tuple(notes))
    hit = _ANALYSIS_MEMO.get(key)
    if hit is None:
        hit = _analyze_uncached(c, case, terms, tolerance, span, points, scale, list(notes))
        _ANALYSIS_MEMO[key] = hit
        while len(_ANALYSIS_MEMO) > ANALYSIS_MEMO_SIZE:
            _ANALYSIS_MEMO.popitem(last=False)
    else:
        _ANALYSIS_MEMO.move_to_end(key)
    return _copy_analysis(hit)


def _analyze_uncached(c: ModalCoefficients, case: PaperCase, terms: tuple, tolerance: float, span: float,
                      points: int, scale: float, notes: list, *, cache: bool = True) -> CaseAnalysis:
    """One case derived (no memo); ``cache`` passes on to the engine's disk cache of derivations."""
    from ..perturbation.mms import solvability_conditions
    from ..perturbation.response import FrequencyResponseRelation

    n_full = max(c.modes)
    omegas_full = np.zeros(n_full)
    omegas_full[np.array(c.modes) - 1] = c.omega
    # the relations' vectors may be shorter/longer than the modes: pad
    vec = [tuple(v) + (0,) * (2 + n_full - len(v)) for v in case.vectors]
    missing = sorted({m for v in vec for m in range(1, len(v) - 1) if v[1 + m] != 0} - set(c.modes))
    if missing:
        raise DesignError(f"case {case.name!r} involves modes {missing} that are not retained ({list(c.modes)})")
    base = np.concatenate([[c.magnetic_frequency, c.crank_speed], omegas_full])
    nominal = tuple(float(np.dot(v, base[: len(v)])) for v in vec)
    nat = [omegas_full[_resonant_mode(v) - 1] for v in vec]
    holds = all(abs(s) <= tolerance * w for s, w in zip(nominal, nat))
    if not holds:
        notes.append("the model's frequencies do not meet this case at the nominal speeds (sigma above); the curve "
                     "uses sigma as the continuation variable around the case")
    cs = c.scaled(scale) if scale != 1.0 else c
    system, rels = _with_numbers(modal_oscillators(cs, epsilon_terms=terms), case.relations, case.variable)
    out = CaseAnalysis(case, nominal, holds, False, force_scale=scale, notes=notes)
    try:
        res = solvability_conditions(system, rels, order=1, cache=cache)
    except DERIVATION_ERRORS as exc:  # the engine says why (unsupported term, small divisor ...)
        notes.append(f"multiple-scales derivation failed: {exc}")
        return out
    res = _floated(res)
    out = replace(out, solvability=res, excited=_slow_forced(res))
    if not out.excited:
        notes.append("no term of Eq. (36) is resonant in this case with the design's coefficients: the solvability "
                     "conditions are those of the free damped modes (a = 0 is the only steady state)")
        return out
    # the resonant mode: the first relation's natural frequency
    j = _resonant_mode(vec[0])
    mode = c.modes.index(j)
    try:
        rel = FrequencyResponseRelation.from_solvability(res, mode=mode, detuning=case.detunings[0].name,
                                                         cache=cache)
    except DERIVATION_ERRORS as exc:
        notes.append(f"no closed-form frequency-response relation: {exc}")
        return out
    out = replace(out, relation=rel)
    over = {d.name: 0.0 for d in case.detunings[1:]}
    w_j = float(omegas_full[j - 1])
    try:  # centre the curve on the backbone (the linear frequency shift of the ε-terms)
        centre = float(rel.backbone.subs({EPS: 1.0}).subs({sp.Symbol(k, real=True): v for k, v in over.items()}))
        centre = centre if np.isfinite(centre) else 0.0
    except (TypeError, ValueError):
        centre = 0.0
    out = replace(out, centre=centre)
    sig = centre + np.linspace(-span * w_j, span * w_j, points)
    try:
        curve = rel.amplitudes(sig, parameters=over)
        out = replace(out, curve=curve)
        if len(rel.branches) == 2:
            out = replace(out, peak=rel.peak(parameters=over))
        elif len(curve["a"]):
            i = int(np.argmax(curve["a"]))
            out = replace(out, peak={"a": float(curve["a"][i]), "sigma": float(curve["sigma"][i]),
                                     "excitation": float(curve["excitation"][i])})
    except DERIVATION_ERRORS as exc:
        notes.append(f"evaluating the frequency response failed: {exc}")
    return out


def _check_cases(report: Any, modes: tuple[int, ...], n_checked: int, max_cases: int,
                 known: set) -> list[PaperCase]:
    """Cases from the resonance check (relations on the retained modes, excitation Ω0 or Ω1)."""
    out = []
    for cond in report.conditions:
        if len(out) >= max_cases:
            break
        if cond.type not in ("super-harmonic", "primary", "combination", "subharmonic-1/2", "subharmonic-1/3"):
            continue
        v = tuple(cond.relation)
        if v[0] == 0 and v[1] == 0:
            continue
        if any(v[2 + i] != 0 and (i + 1) not in modes for i in range(n_checked)):
            continue
        key = v if v[0] > 0 or (v[0] == 0 and v[1] > 0) else tuple(-x for x in v)
        if key in known:
            continue
        known.add(key)
        out.append(design_case(f"{cond.expression} ≈ 0", [key], "check", cond.type))
    return out


def paper_resonance_analysis(
    design: Any,
    *,
    cases: Sequence[PaperCase] | None = None,
    include_motor: bool | None = None,
    modes: Sequence[int] = (1, 2, 3),
    angle: float = 0.0,
    tolerance: float = 0.05,
    kmax: int | None = None,
    check_angles: int = 36,
    max_check_cases: int = 3,
    epsilon_terms: Sequence[str] = EPSILON_TERMS,
    span: float = 0.08,
    system: Any = None,
) -> PaperResonanceAnalysis:
    """The paper's Section 4 analysis with the design's own Eq. (36) coefficients.

    Parameters
    ----------
    design : Design, preset name or path.
    cases : the cases to analyze (default: :func:`paper_cases` of the design plus up to
        ``max_check_cases`` cases found by the check near the nominal speeds).
    include_motor : override ``design.options.include_motor``.
    modes : 1-based modes retained in the multiple-scales analysis (lowest linkage modes).
    angle : crank angle [rad] the matrices are frozen at (Eq. 34).
    tolerance : relative detuning of the resonance check (conditions (1)-(7)).
    kmax : N of Eq. (31) for the check (default ``design.options.fourier_terms``).
    check_angles : crank angles over the cycle for the check.
    epsilon_terms : ε-groups of Eq. (36) kept (:data:`EPSILON_TERMS`).
    span : half-width of the response curves as a fraction of ω_j.
    system : the :class:`~motorlink.model.system.MotorLinkageSystem` of ``design`` when the caller
        already built it (the main job's modes stage); built here otherwise. It must be the
        system ``design`` asks for (``include_motor``).

    Returns
    -------
    PaperResonanceAnalysis
    """
    from ..model import build_system
    from ..model.system import check_motor_option
    from ..perturbation.resonance import check_resonances

    if not (0 < tolerance < 1):
        raise DesignError(f"tolerance = {tolerance!r}: must lie in (0, 1)")
    if not (isinstance(check_angles, int) and check_angles >= 2):
        raise DesignError(f"check_angles = {check_angles!r}: must be an integer >= 2")
    if not (0 < span < 0.5):
        raise DesignError(f"span = {span!r}: must lie in (0, 0.5)")
    terms = _check_terms(epsilon_terms)
    if system is None:
        system = build_system(design, include_motor=include_motor)
    else:
        check_motor_option(system, include_motor)
    d = system.design
    n_all = system.dofmap.n_independent
    ms = system.modal(n_all, angle=angle)
    coeffs = modal_coefficients(ms, modes)
    full = modal_coefficients(ms).sizes()
    if system.dofmap.motor is not None:
        rot_idx = list(system.dofmap.motor[:2])
        rot = tuple(int(m + 1) for m in np.nonzero(np.abs(ms.phi[rot_idx, :]).max(axis=0) > 1e-9)[0])
    else:
        rot = ()
    n_check = max(coeffs.modes)
    th = np.linspace(0, 2 * np.pi, check_angles, endpoint=False)
    sweep = system.sweep(th, n_check)
    N = kmax if kmax is not None else d.options.fourier_terms
    W0, W1 = coeffs.magnetic_frequency / (2 * math.pi), coeffs.crank_speed / (2 * math.pi)
    report = check_resonances(sweep.frequencies_hz, W0, W1, kmax=N, tolerance=tolerance,
                              crank_angles_deg=np.degrees(th))
    frozen = check_resonances(ms.frequencies_hz[:n_check], W0, W1, kmax=N, tolerance=tolerance)
    if cases is None:
        cs = paper_cases(d.paper, n_check, include_motor=system.include_motor)
        known = set()
        for pc in cs:
            for v in pc.vectors:
                known.add(v if v[0] > 0 or (v[0] == 0 and v[1] > 0) else tuple(-x for x in v))
        cs += _check_cases(frozen, coeffs.modes, n_check, max_check_cases, known)
    else:
        cs = list(cases)
    analyses = [analyze_case(coeffs, pc, epsilon_terms=terms, tolerance=tolerance, span=span) for pc in cs]
    return PaperResonanceAnalysis(d, system.include_motor, ms, coeffs, report, analyses, full, rot, tolerance, terms,
                                  frozen)
