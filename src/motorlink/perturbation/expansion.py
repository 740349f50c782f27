"""Exponential polynomials and eps-series: the expansion step of the method of multiple scales.

Paper Section 3 applies the method of multiple scales to its modal equations, Eq. (36)
(Nayfeh & Mook 1979, Sec. 4.1-4.2, 6.2). With ``T0 = t`` and ``T1 = eps t`` each coordinate is
expanded as ``eta_r = eta_r0 + eps eta_r1 + ...``; this module carries those expansions.
A fast harmonic ``exp(i nu T0)`` is a key of a dictionary ("exponential polynomial", the
coefficient its value), a slow one ``exp(i s T1)`` a symbol ``E`` with ``D1 E = i s E``
(:class:`_Derivation`, the slow derivative ``D1``). A right-hand side ``f_r`` is split into
state monomials (:func:`_monomials`) and evaluated on the truncated series of the states
(:func:`_evaluate`), keeping only the secular frequency where asked.

Hands on to :mod:`.secular` (the O(eps) and O(eps**2) solvability conditions) and to
:mod:`.cases`; :mod:`.mms` re-exports ``T1``.
"""
from __future__ import annotations

import sympy as sp

from ..errors import DerivationError

__all__ = ["T1"]  # the rest is the engine's internals (used by .secular, .mms, .cases)

#: The slow time symbol.
T1 = sp.Symbol("T1", real=True)

ExpPoly = dict  # fast frequency -> coefficient


# ------------------------------------------------------------ exponential polynomials
def _key(nu: sp.Expr) -> sp.Expr:
    return sp.expand(nu)


def _ep_add(*polys: ExpPoly) -> ExpPoly:
    out: ExpPoly = {}
    for p in polys:
        for k, c in p.items():
            out[k] = out.get(k, 0) + c
    return out


def _ep_mul(a: ExpPoly, b: ExpPoly, keep: sp.Expr | None = None, dropped: set | None = None) -> ExpPoly:
    """Product; with ``keep`` only that frequency (the others are recorded in ``dropped``)."""
    out: ExpPoly = {}
    for ka, ca in a.items():
        for kb, cb in b.items():
            k = _key(ka + kb)
            if keep is not None and k != keep:
                if dropped is not None:
                    dropped.add(k)
                continue
            out[k] = out.get(k, 0) + ca * cb
    return {k: sp.expand(c) for k, c in out.items()}


def _ep_d0(a: ExpPoly) -> ExpPoly:
    return {k: sp.I * k * c for k, c in a.items()}


def _ep_clean(a: ExpPoly) -> ExpPoly:
    out = {}
    for k, c in a.items():
        c = sp.expand(c)
        if c != 0:
            out[k] = c
    return out


class _Derivation:
    """The slow-time derivative D1 acting on coefficients."""

    def __init__(self, A, B, slow):
        self.A, self.B, self.slow = A, B, slow
        self.G: list[sp.Expr] | None = None
        self.Gc: list[sp.Expr] | None = None
        self._swap = {**{a: b for a, b in zip(A, B)}, **{b: a for a, b in zip(A, B)},
                      **{E: 1 / E for E in slow}}

    def conj(self, expr: sp.Expr) -> sp.Expr:
        return sp.expand(sp.sympify(expr).xreplace(self._swap).subs(sp.I, -sp.I))

    def __call__(self, expr: sp.Expr, with_amplitudes: bool = True) -> sp.Expr:
        expr = sp.sympify(expr)
        out = sp.Integer(0)
        for E, s in self.slow.items():
            if expr.has(E):
                out += sp.diff(expr, E) * sp.I * s * E
        if with_amplitudes:
            if self.G is None:
                raise DerivationError("internal: D1 of an amplitude before the solvability condition")
            for a, b, g, gc in zip(self.A, self.B, self.G, self.Gc):
                if expr.has(a):
                    out += sp.diff(expr, a) * g
                if expr.has(b):
                    out += sp.diff(expr, b) * gc
        return sp.expand(out)


def _to_ep(expr: sp.Expr, fast: dict) -> ExpPoly:
    """An expression polynomial in the fast symbols W -> exponential polynomial."""
    out: ExpPoly = {}
    ones = {w: 1 for w in fast}
    for term in sp.Add.make_args(sp.expand(expr)):
        if term == 0:
            continue
        pw = term.as_powers_dict()
        nu = sum((fast[w] * p for w, p in pw.items() if w in fast), sp.Integer(0))
        k = _key(nu)
        out[k] = out.get(k, 0) + term.xreplace(ones)
    return _ep_clean(out)


def _monomials(expr: sp.Expr, states: list[sp.Symbol], fast: dict) -> dict[tuple[int, ...], ExpPoly]:
    """Split a right-hand side into state monomials with exponential-polynomial coefficients."""
    out: dict[tuple[int, ...], sp.Expr] = {}
    expr = sp.expand(expr)
    if expr == 0:
        return {}
    poly = sp.Poly(expr, *states, domain="EX")
    for monom, coef in poly.terms():
        out[monom] = coef
    return {m: _to_ep(c, fast) for m, c in out.items()}


class _Series:
    """Truncated eps-series of exponential polynomials."""

    def __init__(self, terms: list[ExpPoly]):
        self.terms = terms

    def mul(self, other: "_Series", order: int, keep=None, dropped: set | None = None) -> "_Series":
        out = [dict() for _ in range(order + 1)]
        for i, a in enumerate(self.terms[: order + 1]):
            for j, b in enumerate(other.terms[: order + 1 - i]):
                if not a or not b:
                    continue
                out[i + j] = _ep_add(out[i + j], _ep_mul(a, b, keep, dropped))
        return _Series(out)


def _prefix(factors: tuple, series: list[_Series], order: int, cache: dict) -> _Series:
    key = (factors, order)
    if key not in cache:
        if len(factors) == 1:
            cache[key] = _Series(series[factors[0]].terms[: order + 1])
        else:
            cache[key] = _prefix(factors[:-1], series, order, cache).mul(series[factors[-1]], order)
    return cache[key]


def _evaluate(monos: dict, series: list[_Series], order: int, keep=None, cache=None,
              dropped: set | None = None) -> list[ExpPoly]:
    """Evaluate ``sum_m coef_m * prod states**m`` as an eps-series up to ``order``.

    ``keep``: only this fast frequency is kept (the secular one); the frequencies left out
    are added to ``dropped`` (for :func:`_guard_frequencies`).
    """
    total = [dict() for _ in range(order + 1)]
    cache = {} if cache is None else cache
    for monom, coef in monos.items():
        factors = tuple(i for i, e in enumerate(monom) for _ in range(e))
        if factors:
            res = _Series([coef]).mul(_prefix(factors, series, order, cache), order, keep=keep, dropped=dropped)
        else:
            c0 = {k: c for k, c in coef.items() if keep is None or k == keep}
            if dropped is not None and keep is not None:
                dropped.update(k for k in coef if k != keep)
            res = _Series([c0])
        for j in range(min(order + 1, len(res.terms))):
            total[j] = _ep_add(total[j], res.terms[j])
    return [_ep_clean(t) for t in total]

