"""The solvability conditions at O(eps) and O(eps**2) (method of multiple scales, paper Section 3).

For the modal equations of the paper, Eq. (36), ordered for one resonance case (an
:class:`~motorlink.perturbation.oscillators.OrderedSystem`), the O(1) solution is
``eta_r0 = A_r(T1) exp(i omega_r T0) + cc + (particular solution of the hard forcing)``;
removing the secular terms ``exp(i omega_r T0)`` of the O(eps) equation gives
``D1 A_r = G_r`` (:func:`_first_order`), and with the non-secular part of O(eps) solved for
``eta_r1`` the O(eps**2) equation gives ``D2 A_r = H_r`` (:func:`_second_order`; Nayfeh & Mook
1979, Sec. 4.1-4.2 and 6.2; Nayfeh 1981, Ch. 6). Nothing is dropped silently: a term whose
frequency equals ``omega_r`` in value but not in form raises
:class:`~motorlink.errors.UnsupportedTermError` (:func:`_guard_frequencies`).

Hands ``G_r`` (and ``H_r``) to :func:`motorlink.perturbation.mms.solvability_conditions`,
which reconstitutes ``dA_r/dT1 = G_r + eps H_r`` and builds the modulation equations
(:mod:`.modulation`).
"""
from __future__ import annotations

import sympy as sp

from ..errors import DerivationError, UnsupportedTermError
from .exact_forms import equal_in_value
from .expansion import (
    _Derivation,
    _ep_add,
    _ep_clean,
    _ep_d0,
    _evaluate,
    _key,
    _monomials,
    _Series,
    _to_ep,
)
from .ordering import OrderedSystem

__all__: list[str] = []  # internals of solvability_conditions (motorlink.perturbation.mms)


def _guard_frequencies(o: OrderedSystem, r: int, keys, term_at, what: str) -> None:
    """Refuse a term of ``f_r`` whose frequency equals ``+-omega_r`` in value but not in form.

    The secular part is picked by frequency (dictionary key); a term at ``1.0*w0`` or at
    ``Abs(w0)`` against ``omega_r = w0`` would be neither secular nor a valid non-resonant term
    (its particular solution has a zero divisor): it would be lost silently. ``term_at(k)``
    gives the coefficient of ``exp(i k T0)`` for the message.
    """
    w = _key(o.omegas[r])
    keys = sorted((k for k in keys if k != w and k != _key(-w)), key=sp.default_sort_key)
    for target in (w, _key(-w)):  # deterministic: report the term at +omega first
        for k in keys:
            if equal_in_value(k, target, values=o.values):
                _refuse_frequency(o, r, k, w, term_at, what)


def _refuse_frequency(o: OrderedSystem, r: int, k, w, term_at, what: str) -> None:
    """Raise the guard's :class:`UnsupportedTermError`, naming the term."""
    raise UnsupportedTermError(
        f"equation of {o.coordinates[r]!r}: the {what} term {sp.sstr(term_at(k))}*exp(I*({sp.sstr(k)})*T0) "
        f"has frequency {sp.sstr(k)} equal to omega = {sp.sstr(w)} in value{_at_values(o, k, w)} but not in form; "
        "it is "
        "neither resonant (secular) nor accounted for as non-resonant. Write the frequencies in one "
        "form (e.g. the same symbol, exact numbers) or state the resonance as a detuning relation")


def _at_values(o: OrderedSystem, k, w) -> str:
    """`` at the parameter values {...}`` when the two frequencies differ in their symbols."""
    syms = sorted((sp.sympify(k).free_symbols | sp.sympify(w).free_symbols) & set(o.values), key=lambda z: z.name)
    if not syms or sp.expand(sp.sympify(k) - w).is_number:
        return ""
    return " at the parameter values {" + ", ".join(f"{z.name}: {float(o.values[z]):g}" for z in syms) + "}"


def _first_order(o: OrderedSystem, D: _Derivation, full: bool, hard_excitation: str = "resonance",
                 lambdas: dict | None = None):
    n = o.n
    states = list(o.x) + list(o.v)
    u0, v0, up = [], [], []
    for r in range(n):
        w = _key(o.omegas[r])
        h = _to_ep(o.hard[r], o.fast)
        part = {}
        for k, c in h.items():
            den = sp.expand(o.omegas[r] ** 2 - k ** 2)
            if den == 0:
                raise DerivationError(f"internal: resonant hard forcing of {o.coordinates[r]} at {k}")
            if hard_excitation == "excitation":
                # Nayfeh & Mook: Lambda at the actual excitation frequency k + eps*s of each term; the
                # factor 1/(omega**2 - (k + eps*s)**2) is a placeholder symbol until the conditions are
                # derived (expand would otherwise push the slow exponentials into its denominator)
                lambdas = {} if lambdas is None else lambdas
                tot = sp.Integer(0)
                for term in sp.Add.make_args(sp.expand(c)):
                    S = sum((s_ * p for E, p in term.as_powers_dict().items() for E2, s_ in o.slow.items()
                             if E == E2), sp.Integer(0))
                    value = 1 / sp.expand(o.omegas[r] ** 2 - (k + o.eps * S) ** 2)
                    L = next((z for z, v in lambdas.items() if v == value), None)
                    if L is None:
                        L = sp.Dummy(f"Lam{len(lambdas)}")
                        lambdas[L] = value
                    tot += term * L
                part[k] = sp.expand(tot)
            else:
                part[k] = sp.expand(c / den)
        up.append(part)
        hom = {w: D.A[r], _key(-w): D.B[r]}
        u0.append(_ep_add(hom, part))
        # velocity at O(1): D0 u0
        v0.append(_ep_d0(_ep_add(hom, part)))
    series = [_Series([p]) for p in u0] + [_Series([p]) for p in v0]
    cache: dict = {}
    G, R1 = [], []
    for r in range(n):
        w = _key(o.omegas[r])
        monos = _monomials(o.f1[r], states, o.fast)
        if full:
            rhs = _evaluate(monos, series, 0, cache=cache)[0]
            # -2 D0 D1 of the particular solution (slow exponentials in the forcing)
            d1p = {k: D(c, with_amplitudes=False) for k, c in up[r].items()}
            rhs = _ep_clean(_ep_add(rhs, {k: -2 * c for k, c in _ep_d0(d1p).items()}))
            R1.append(rhs)
            _guard_frequencies(o, r, list(rhs), lambda k, rhs=rhs: rhs[k], "O(eps)")
            sec = rhs.get(w, 0)
        else:
            dropped: set = set()
            sec = _evaluate(monos, series, 0, keep=w, cache=cache, dropped=dropped)[0].get(w, 0)
            _guard_frequencies(o, r, dropped, lambda k, m=monos: _evaluate(m, series, 0, keep=k)[0].get(k, 0), "O(eps)")
        G.append(sp.expand(sec / (2 * sp.I * o.omegas[r])))
    return G, R1, u0, v0, up


def _second_order(o: OrderedSystem, D: _Derivation, R1, u0, v0, up):
    n = o.n
    states = list(o.x) + list(o.v)
    u1, v1 = [], []
    for r in range(n):
        w = _key(o.omegas[r])
        part = {}
        for k, c in R1[r].items():
            if k == w or k == _key(-w):
                continue
            den = sp.expand(o.omegas[r] ** 2 - k ** 2)
            if den == 0:
                raise DerivationError(f"internal: small divisor in u1 of {o.coordinates[r]} at {k}")
            part[k] = sp.expand(c / den)
        u1.append(part)
    for r in range(n):
        w = _key(o.omegas[r])
        d1u0 = {w: D.G[r], _key(-w): D.Gc[r]}
        d1u0 = _ep_add(d1u0, {k: D(c, with_amplitudes=False) for k, c in up[r].items()})
        v1.append(_ep_clean(_ep_add(_ep_d0(u1[r]), d1u0)))
    series = [_Series([u0[i], u1[i]]) for i in range(n)] + [_Series([v0[i], v1[i]]) for i in range(n)]
    H = []
    cache: dict = {}
    for r in range(n):
        w = _key(o.omegas[r])
        m1 = _monomials(o.f1[r], states, o.fast)
        m2 = _monomials(o.f2[r], states, o.fast)
        dropped: set = set()
        part1 = _evaluate(m1, series, 1, keep=w, cache=cache, dropped=dropped)[1].get(w, 0)
        ser0 = [_Series([s.terms[0]]) for s in series]
        part2 = _evaluate(m2, ser0, 0, keep=w, dropped=dropped)[0].get(w, 0)
        _guard_frequencies(o, r, dropped, lambda k: sp.Add(_evaluate(m1, series, 1, keep=k)[1].get(k, 0),
                                                         _evaluate(m2, ser0, 0, keep=k)[0].get(k, 0)), "O(eps**2)")
        sec = sp.expand(-D(D.G[r]) + part1 + part2)
        H.append(sp.expand(sec / (2 * sp.I * o.omegas[r])))
    return H



def _auto_order(o: OrderedSystem, G: list[sp.Expr], A, B, slow) -> int:
    if not o.has_nonlinear_terms():
        return 1
    amps = list(A) + list(B)
    for g in G:
        for term in sp.Add.make_args(sp.expand(g)):
            if term.has(*slow.keys()) if slow else False:
                return 1
            if sp.Poly(term, *amps).total_degree() >= 2:
                return 1
    return 2

