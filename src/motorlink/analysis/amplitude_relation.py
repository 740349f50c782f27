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
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import sympy as sp

from ..expression_parser import ExpressionError, read_srepr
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


def _encode(rel: AmplitudeRelation | None) -> dict[str, Any]:
    if rel is None:
        return {"none": True}
    text = {k: None if v is None else sp.srepr(v) for k, v in (("raw", rel.raw), ("lhs", rel.lhs), ("rhs", rel.rhs))}
    return {"none": False, **text, "has_sigma": bool(rel.has_sigma)}


def _decode(payload: dict[str, Any], where: str) -> AmplitudeRelation | None:
    if not isinstance(payload, dict) or set(payload) - {"none", "raw", "lhs", "rhs", "has_sigma"}:
        raise ValueError("the entry's fields are not those of an amplitude relation")
    if payload["none"] is True:
        return None

    def read(name: str) -> Any:
        v = payload[name]
        return None if v is None else read_srepr(v, key=f"{where} {name}")

    if not isinstance(payload["has_sigma"], bool) or payload["raw"] is None:
        raise ValueError("the entry's has_sigma or raw field is malformed")
    return AmplitudeRelation(read("raw"), read("lhs"), read("rhs"), payload["has_sigma"])


def amplitude_relation(sol: SolvabilityResult, *, cache: bool = True) -> AmplitudeRelation | None:
    """The relation of a single-mode autonomous case, None for any other (or when the steady
    state is not linear in sin gamma, cos gamma); ``cache``: read/keep it on disk (module
    docstring)."""
    if not cache:
        return _derive(sol)
    key = _key(sol)
    folder = _dc.derivation_directory()
    payload = _store.load_entry(key, folder)
    if payload is not None:
        try:
            return _decode(payload, f"amplitude-relation cache entry {key[:12]}")
        except (ExpressionError, ValueError, TypeError, KeyError) as exc:
            warnings.warn(f"motorlink amplitude-relation cache entry {_store.entry_path(key, folder)} could not be "
                          f"read ({exc}); deriving it again", RuntimeWarning, stacklevel=2)
    rel = _derive(sol)
    text = _encode(rel)
    try:
        same = _encode(_decode(text, "check")) == text
    except (ExpressionError, ValueError, TypeError, KeyError, RecursionError):
        same = False
    if same:  # only what reads back to the same expressions is kept
        _store.store_entry(key, text, folder)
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
