"""The resonance cases of a design's Eq. (36): the cases the paper names (Section 4) and
the relations of any combination of frequency factors (Eq. 37).

* :class:`PaperCase` / :func:`design_case`: a case as resonance vectors over
  (Ω0, Ω1, ω_1 … ω_N), with its detuning relations (σ) and excitation variable;
* :func:`paper_cases`: the paper's cases for a design (super-harmonic 10Ω1 ≈ ω1, combination
  Ω0 − Ω1 ≈ ω1 and both at once for the 1-links; Ω0 + Ω1 ≈ ω1 and 11Ω1 ≈ ω1 for the 2-links);
* :func:`case_relation`: the text form and type of a combination of Eq. (37)'s factors.

Hands :class:`PaperCase` to :func:`motorlink.analysis.design_modal.analyze_case`;
:mod:`motorlink.analysis.design_modal` re-exports every public name.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import sympy as sp

from ..errors import DesignError
from ..perturbation.resonance import parse_combination
from .design_equations import EPS, OMEGA0, OMEGA1, _omega_symbol

if TYPE_CHECKING:
    from ..design.specs import Design, PaperData


__all__ = ["PaperCase", "case_relation", "design_case", "paper_cases"]


# ----------------------------------------------------------------- resonance cases
@dataclass(frozen=True)
class PaperCase:
    """A resonance case: one or several relations ``excitation = natural + eps*sigma``.

    Attributes
    ----------
    name : short name, e.g. ``"10*Omega1 ≈ omega1"``.
    relations : tuple of (Symbol, Expr): the symbol (``Omega1`` or ``Omega0``) and its value.
    vectors : tuple of coefficient tuples over (Omega0, Omega1, omega_1..omega_n) of each
        relation ``vector · base = sigma``.
    detunings : the detuning symbols, one per relation.
    variable : ``"Omega1"`` or ``"Omega0"``: the excitation frequency the curve runs in.
    source : ``"paper"`` (Section 4) or ``"check"`` (found by the resonance check).
    type : resonance type (super-harmonic, combination, multiple, ...).
    """

    name: str
    relations: tuple
    vectors: tuple
    detunings: tuple
    variable: str
    source: str
    type: str


def _vector(c0: int, c1: int, modes: dict[int, int], n: int) -> tuple[int, ...]:
    v = [c0, c1] + [0] * n
    for m, cm in modes.items():
        v[1 + m] += cm
    return tuple(v)


def _relation(vector: Sequence[int], sigma: sp.Symbol, substitute: dict | None = None) -> tuple[sp.Symbol, sp.Expr]:
    """Solve ``vector · (Omega0, Omega1, omega...) = eps*sigma`` for Omega0 (if present) else Omega1."""
    base = [OMEGA0, OMEGA1] + [_omega_symbol(m) for m in range(1, len(vector) - 1)]
    lhs = sum(int(c) * s for c, s in zip(vector, base)) - EPS * sigma
    var = OMEGA0 if vector[0] != 0 else OMEGA1
    if vector[0] == 0 and vector[1] == 0:
        raise DesignError(f"relation {vector}: involves neither Omega0 nor Omega1 (an internal resonance)")
    # linear in var with the integer coefficient c != 0: var = -(lhs - c var)/c, exactly
    c = int(vector[0] if var is OMEGA0 else vector[1])
    sol = -(lhs - c * var) / c
    if substitute:
        sol = sp.expand(sol.xreplace(substitute))
    return var, sp.expand(sol)


def design_case(name: str, vectors: Sequence[Sequence[int]], source: str, type_: str,
                detuning_names: Sequence[str] | None = None) -> PaperCase:
    """A resonance case of a design: ``vectors`` are integer relations over
    (Ω0, Ω1, ω1, …, ωn) with ``vector · frequencies = εσ`` (one per simultaneous condition), each
    solved for Ω0 if it appears, else Ω1 (the excitation is moved, the structure kept).
    ``source`` says where the case comes from (``"paper"``, ``"check"``, ``"user"``)."""
    sig = tuple(sp.Symbol(nm, real=True) for nm in (detuning_names or (
        ["sigma"] if len(vectors) == 1 else [f"sigma{i + 1}" for i in range(len(vectors))])))
    rels = []
    sub: dict = {}
    # relations on Omega1 first, so that an Omega0 relation can use the Omega1 of the case
    order = sorted(range(len(vectors)), key=lambda i: vectors[i][0] != 0)
    out = [None] * len(vectors)
    for i in order:
        var, expr = _relation(vectors[i], sig[i], sub)
        if var in sub:
            raise DesignError(f"case {name!r}: two relations fix {var}")
        sub[var] = expr
        out[i] = (var, expr)
    rels = tuple(out)
    variable = "Omega1" if any(v[1] != 0 and v[0] == 0 for v in vectors) else "Omega0"
    return PaperCase(name, rels, tuple(tuple(v) for v in vectors), sig, variable, source, type_)


def paper_cases(paper: PaperData | Design | None, n_modes: int, *, include_motor: bool = True) -> list[PaperCase]:
    """The resonance cases the paper names for a design: its ``[paper]`` table
    (:class:`~motorlink.design.specs.PaperData`, Section 4), nothing matched by name.

    ``paper`` is the design or its PaperData; None (a design of one's own) gives no cases.
    Each case ``"factor - omega_j"`` becomes a case ``"factor ≈ omega_j"`` on mode j;
    the cases with Ω0 (the motor's magnetic terms) are left out with ``include_motor=False``;
    two or more cases also give the multiple case of all of them at once. For
    ``paper-1links`` with the motor: 10Ω1 ≈ ω1, Ω0 − Ω1 ≈ ω1 and both at once; without it
    10Ω1 ≈ ω1 alone; ``paper-2links``: 11Ω1 ≈ ω1, Ω0 + Ω1 ≈ ω1 and both at once.
    """
    data = getattr(paper, "paper", paper)
    if data is None:
        return []
    kept = []
    for relation, name in zip(data.cases, data.case_names):
        v = parse_combination(relation, n_modes)
        if v[0] != 0 and not include_motor:
            continue
        if v[0] == 0:
            kind = "primary" if abs(v[1]) == 1 else "super-harmonic"
        else:
            kind = "primary" if v[1] == 0 else "combination"
        kept.append((name, v, kind))
    cases = [design_case(name, [v], "paper", kind) for name, v, kind in kept]
    if len(kept) >= 2:
        cases.append(design_case(" & ".join(name for name, _, _ in kept), [v for _, v, _ in kept], "paper",
                                 "multiple"))
    return cases


def case_relation(coefficients: Sequence[int], n_modes: int) -> tuple[str, str, int]:
    """The detuning relation handed to the multiple-scales engine for a resonance relation.

    ``coefficients`` are over ``(Omega0, Omega1, omega_1..omega_n)`` with
    ``c . (Omega0, Omega1, omega) = eps*sigma`` defining the detuning ``sigma`` (so that
    ``sigma`` is the paper's "factor - omega_j"). The relation is solved for ``Omega0`` if it
    appears, else ``Omega1``, else the highest mode frequency (internal resonance).

    Returns ``(relation, solved_for, coefficient)``, e.g.
    ``("Omega1 = eps*sigma/10 + omega1/10", "Omega1", 10)``.
    """
    names = ["Omega0", "Omega1"] + [f"omega{r + 1}" for r in range(n_modes)]
    c = list(coefficients)
    if len(c) != len(names) or not any(c):
        raise DesignError(f"case coefficients {coefficients!r}: need {len(names)} integers, not all zero")
    if c[0]:
        j = 0
    elif c[1]:
        j = 1
    else:
        j = max(i for i, x in enumerate(c) if x)
    syms = [sp.Symbol(n, real=True) for n in names]
    eps, sigma = sp.Symbol("eps", real=True), sp.Symbol("sigma", real=True)
    rest = sum(ci * s for i, (ci, s) in enumerate(zip(c, syms)) if i != j)
    rhs = sp.expand((eps * sigma - rest) / c[j])
    return f"{names[j]} = {sp.sstr(rhs)}", names[j], int(c[j])
