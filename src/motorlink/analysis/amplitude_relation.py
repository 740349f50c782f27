"""The closed-form amplitude-frequency relation of a one-mode case (multiple scales, Section 3).

The steady state of the polar modulation equations (a' = 0, gamma' = 0) of a single-mode
autonomous case is linear in (sin gamma, cos gamma); eliminating them with
sin^2 + cos^2 = 1 gives one polynomial relation between the amplitude a and the detuning
sigma (Nayfeh & Mook 1979, Sec. 4.1.3). :func:`amplitude_relation` derives it for the report;
:func:`real_form` writes exp(+-i phi) pairs as cos/sin.

The derivation (expand, linear elimination, factor, gcd: 0.3-1 s a case) is kept on disk beside
the multiple-scales entries (:mod:`motorlink.perturbation.derivation_cache`: same folder, key of
the inputs it reads + versions + the engine's and this module's source), the expressions as
``srepr`` text read back only through :func:`motorlink.expression_parser.read_srepr`; an entry
that does not read back is warned about and derived again. ``cache=False`` derives without it.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import TYPE_CHECKING, Any

import sympy as sp

from ..perturbation import derivation_cache as _dc
from ..symbolic import cache as _store

if TYPE_CHECKING:
    from ...perturbation.mms import SolvabilityResult

__all__ = ["AmplitudeRelation", "amplitude_relation", "real_form", "SYMPY_ERRORS"]

#: What SymPy raises when an expression cannot be brought to a form (the expression is then
#: kept as it is): bad input, an operation it does not implement, polynomial algebra that
#: fails (sympy.polys.polyerrors), an arithmetic error.
SYMPY_ERRORS: tuple[type[BaseException], ...] = (ValueError, TypeError, AttributeError, NotImplementedError,
                                                 ArithmeticError, sp.polys.polyerrors.BasePolynomialError)


def real_form(e: Any) -> Any:
    """A modulation equation with ``exp(±i phi)`` pairs combined into cos/sin (real form)."""
    try:
        e2 = sp.expand(sp.expand_complex(sp.expand(e)))
        if not e2.has(sp.I):
            return e2
        if sp.count_ops(e2) <= sp.count_ops(e):
            return e2
    except SYMPY_ERRORS:
        pass
    return e


@dataclass(frozen=True)
class AmplitudeRelation:
    """``lhs = rhs`` between the amplitude and the detuning (``factored``), or, when the
    factoring fails, ``raw = 0`` (``lhs``, ``rhs`` None); ``has_sigma``: sigma appears in it
    (else it enters through the phase)."""

    raw: sp.Expr
    lhs: sp.Expr | None
    rhs: sp.Expr | None
    has_sigma: bool

    @property
    def factored(self) -> bool:
        """Whether the relation was brought to ``lhs = rhs``."""
        return self.lhs is not None


_SOURCE = hashlib.sha256(Path(__file__).read_bytes()).hexdigest()


def _key(sol: SolvabilityResult) -> str:
    """Cache key: what :func:`amplitude_relation` reads of ``sol``, versions and sources."""
    return _store.cache_key({
        "derivation": "amplitude_relation", "format": 1, "engine": _dc.engine_source_hash(), "source": _SOURCE,
        "polar": [sp.srepr(e) for e in sol.polar], "a": [sp.srepr(x) for x in sol.a],
        "gamma": [sp.srepr(x) for x in sol.gamma], "autonomous": bool(sol.autonomous)})


#: Stored fields of :class:`AmplitudeRelation` (codecs of :mod:`~motorlink.perturbation.derivation_cache`);
#: a case without a relation is stored with ``raw`` None.
FIELDS: dict[str, str] = {"raw": "optexpr", "lhs": "optexpr", "rhs": "optexpr", "has_sigma": "bool"}
_NONE = SimpleNamespace(raw=None, lhs=None, rhs=None, has_sigma=False)


def amplitude_relation(sol: SolvabilityResult, *, cache: bool = True) -> AmplitudeRelation | None:
    """The relation of a single-mode autonomous case, None for any other (or when the steady
    state is not linear in sin gamma, cos gamma); ``cache``: read/keep it on disk (module
    docstring)."""
    if not cache:
        return _derive(sol)
    key = _key(sol)
    stored = _dc.load_fields(key, FIELDS, "amplitude_relation")
    if stored is not None:
        return None if stored["raw"] is None else AmplitudeRelation(**stored)
    rel = _derive(sol)
    _dc.store_fields(key, _NONE if rel is None else rel, FIELDS, "amplitude_relation")
    return rel


def _derive(sol: SolvabilityResult) -> AmplitudeRelation | None:
    """:func:`amplitude_relation` without the cache."""
    if len(sol.a) != 1 or len(sol.gamma) != 1 or not sol.autonomous:
        return None
    a, g = sol.a[0], sol.gamma[0]
    eqs = [sp.expand(real_form(sol.polar[0])), sp.expand(real_form(sol.polar[1]) * a)]
    S, C = sp.symbols("S_, C_")
    lin = [sp.expand(e.subs({sp.sin(g): S, sp.cos(g): C})) for e in eqs]
    if any(x.has(g) or x.has(sp.I) for x in lin):
        return None
    Amat, bvec = sp.linear_eq_to_matrix(lin, [S, C])
    det = sp.expand(Amat.det())
    if det == 0:
        return None
    s_num = sp.expand((bvec[0] * Amat[1, 1] - Amat[0, 1] * bvec[1]))
    c_num = sp.expand((Amat[0, 0] * bvec[1] - bvec[0] * Amat[1, 0]))
    num = sp.expand(s_num ** 2 + c_num ** 2 - det ** 2)
    has_sigma = num.has(sp.Symbol("sigma", real=True))
    try:
        parts = sp.collect(num, a, evaluate=False)
        parts = {k: sp.factor(sp.trigsimp(v)) for k, v in parts.items()}
        common = sp.Integer(1)
        vals = [v for v in parts.values() if v != 0]
        if vals:
            common = vals[0]
            for v in vals[1:]:
                common = sp.gcd(common, v)
        rhs = -parts.pop(sp.Integer(1), sp.Integer(0)) / common
        lhs = sum((k * sp.factor(v / common) for k, v in parts.items()), sp.Integer(0))
        return AmplitudeRelation(num, lhs, sp.factor(rhs), has_sigma)
    except SYMPY_ERRORS:  # shown unfactored
        return AmplitudeRelation(num, None, None, has_sigma)
