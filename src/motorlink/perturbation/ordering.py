"""Ordering a weakly nonlinear system for one resonance case (method of multiple scales, paper Section 3).

Takes a :class:`~motorlink.perturbation.oscillators.WeaklyNonlinearSystem` (the paper's modal
equations, Eq. (36), or any other in that form) and a resonance case (the detuning relations
after Eq. (37), e.g. ``Omega = w0 + eps*sigma``) and writes the equations in the engine's working
form, an :class:`OrderedSystem` (Nayfeh & Mook 1979, Sec. 4.1, 6.1: ordering of the terms):

1. the relations are made exact and resolved (:func:`_case_relations`);
2. every ``cos``/``sin(nu t + phi)`` becomes fast ``W = exp(i nu0 T0)`` and slow
   ``E = exp(i s T1)`` exponential symbols, ``nu = nu0 + eps s`` (:class:`_Harmonics`);
3. the equations are solved for the accelerations (:func:`_accelerations`) and split in powers of
   eps up to eps**2 (:func:`_eps_orders`);
4. per coordinate (:func:`_order_coordinate`): the O(1) part must be ``omega_r**2 eta_r`` plus
   forcing; a forcing harmonic at ``omega_r`` (in form) is ordered soft (moved to O(eps)), one
   equal in value but not in form raises :class:`~motorlink.errors.UnsupportedTermError`.

Hands the :class:`OrderedSystem` to :mod:`motorlink.perturbation.mms`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import sympy as sp

from ..equations import TIME, check_relation_names, resolve_relations
from ..errors import UnsupportedTermError
from .exact_forms import (
    _canonical,
    _numeric_harmonics,
    equal_in_value,
    exact_numbers,
    fresh_name,
    to_exact,
)

if TYPE_CHECKING:
    from .oscillators import WeaklyNonlinearSystem

__all__ = ["OrderedSystem", "order_system"]


@dataclass(frozen=True)
class OrderedSystem:
    """A system ordered for one resonance case (the engine's working form).

    Attributes
    ----------
    coordinates : tuple of str
    x, v : tuple of Symbol
        Displacement and velocity symbols of the coordinates.
    omegas : tuple of Expr
        Linear natural frequencies ``omega_r`` (after the detuning relations).
    hard : tuple of Expr
        O(1) forcing of each coordinate, in fast-exponential symbols (see ``fast``).
    f1, f2 : tuple of Expr
        O(eps) and O(eps**2) right-hand sides (polynomials in x, v, fast and slow symbols).
    fast : dict
        Fast-exponential symbol ``W`` -> its frequency ``nu`` (``W = exp(i nu T0)``).
    slow : dict
        Slow-exponential symbol ``E`` -> its frequency ``s`` (``E = exp(i s T1)``).
    eps : Symbol
    relations : tuple of (Symbol, Expr)
        The detuning relations applied.
    detunings : tuple of Symbol
        Detuning parameters (symbols of the relations without a value).
    notes : tuple of str
        What the ordering did (terms moved to O(eps), terms of O(eps**3) neglected ...).
    values : dict
        Parameter values (exact rationals), for the guards that compare frequencies in value.
    taken : frozenset of str
        Every name of the system and its case (user names and W/E): the engine's own symbols
        are named apart from them (:func:`fresh_name`).
    """

    coordinates: tuple[str, ...]
    x: tuple[sp.Symbol, ...]
    v: tuple[sp.Symbol, ...]
    omegas: tuple[sp.Expr, ...]
    hard: tuple[sp.Expr, ...]
    f1: tuple[sp.Expr, ...]
    f2: tuple[sp.Expr, ...]
    fast: dict[sp.Symbol, sp.Expr]
    slow: dict[sp.Symbol, sp.Expr]
    eps: sp.Symbol
    relations: tuple[tuple[sp.Symbol, sp.Expr], ...]
    detunings: tuple[sp.Symbol, ...]
    notes: tuple[str, ...] = ()
    values: dict = field(default_factory=dict)
    taken: frozenset = frozenset()

    @property
    def n(self) -> int:
        """Number of oscillators."""
        return len(self.coordinates)

    def has_nonlinear_terms(self) -> bool:
        """True if f1 or f2 hold terms of degree >= 2 in the states."""
        st = list(self.x) + list(self.v)
        for f in self.f1 + self.f2:
            for term in sp.Add.make_args(sp.expand(f)):
                if sp.Poly(term, *st).total_degree() >= 2:
                    return True
        return False


def _trig_back(expr: sp.Expr, fast: dict, slow: dict, eps: sp.Symbol) -> sp.Expr:
    """A term in fast/slow exponential symbols written back with exp(i*nu*t) (for messages)."""
    harmonics = _numeric_harmonics(expr, fast, slow, eps)
    if harmonics is not None:
        return harmonics
    rep = {w: sp.exp(sp.I * nu * TIME) for nu, w in fast.items()}
    rep.update({e_: sp.exp(sp.I * s * eps * TIME) for s, e_ in slow.items()})
    try:
        return sp.simplify(sp.sympify(expr).xreplace(rep).rewrite(sp.cos))
    except (ValueError, TypeError, AttributeError, sp.SympifyError):  # pragma: no cover - only used for messages
        return expr


class _Harmonics:
    """Step 2: ``cos``/``sin(nu t + phi)`` -> fast ``W`` and slow ``E`` exponential symbols.

    ``fast`` maps a fast frequency ``nu0`` to its symbol ``W = exp(i nu0 T0)``, ``slow`` a slow one
    ``s`` to ``E = exp(i s T1)``; new symbols are named apart from ``taken`` (which is updated).
    """

    def __init__(self, system: WeaklyNonlinearSystem, taken: set[str]):
        self.coordinates, self.eps, self.taken = system.coordinates, system.eps, taken
        self.states = list(system.x) + list(system.v)
        self.fast: dict[sp.Expr, sp.Symbol] = {}
        self.slow: dict[sp.Expr, sp.Symbol] = {}

    def wsym(self, nu: sp.Expr) -> sp.Expr:
        """The fast exponential symbol of frequency ``nu`` (its inverse for a negative one)."""
        nu = sp.expand(nu)
        if nu.could_extract_minus_sign():
            return 1 / self.wsym(-nu)
        if nu == 0:
            return sp.Integer(1)
        if nu not in self.fast:
            self.fast[nu] = sp.Symbol(fresh_name(f"W{len(self.fast)}", self.taken), positive=True)
        return self.fast[nu]

    def esym(self, s: sp.Expr) -> sp.Expr:
        """The slow exponential symbol of slow frequency ``s``."""
        s = sp.expand(s)
        if s == 0:
            return sp.Integer(1)
        if s.could_extract_minus_sign():
            return 1 / self.esym(-s)
        if s not in self.slow:
            self.slow[s] = sp.Symbol(fresh_name(f"E{len(self.slow)}", self.taken), positive=True)
        return self.slow[s]

    def reduce(self, expr: sp.Expr, k: int) -> sp.Expr:
        """``expr`` (equation of coordinate ``k``) with its trig functions of time as exponentials."""
        eps = self.eps
        reps = {}
        for f in sorted(expr.atoms(sp.cos, sp.sin), key=sp.default_sort_key):  # stable E0, E1 names
            if not f.has(TIME):
                continue
            arg = sp.expand(f.args[0])
            try:
                pa = sp.Poly(arg, TIME)
            except sp.PolynomialError:
                raise UnsupportedTermError(
                    f"equation of {self.coordinates[k]!r}: {f} has an argument not linear in t; "
                    "only cos/sin(Omega*t + phase) excitation is supported")
            if pa.degree() > 1 or any(c.has(*self.states) for c in pa.all_coeffs()):
                raise UnsupportedTermError(
                    f"equation of {self.coordinates[k]!r}: {f} has an argument not linear in t")
            a = _canonical(pa.coeff_monomial(TIME))  # exact frequency (floats -> rationals)
            b = pa.coeff_monomial(1)
            a0 = sp.expand(a.subs(eps, 0))
            s = sp.expand(sp.cancel((a - a0) / eps))
            if s.has(eps) and sp.limit(s, eps, 0) is sp.oo:
                raise UnsupportedTermError(f"{f}: frequency is singular in eps")
            P = self.wsym(a0) * self.esym(s) * sp.exp(sp.I * b)
            if isinstance(f, sp.cos):
                reps[f] = (P + 1 / P) / 2
            else:
                reps[f] = (P - 1 / P) / (2 * sp.I)
        return expr.xreplace(reps)

    def back(self, expr: sp.Expr) -> sp.Expr:
        """A term in W/E symbols written back with cos/sin of time (for messages)."""
        return _trig_back(expr, self.fast, self.slow, self.eps)


def _case_relations(system: WeaklyNonlinearSystem, case: Any):
    """Step 1: the exact, resolved relations, their substitution, the detunings and the names taken."""
    # exact numbers in the relations: "Omega = 1.0 + eps*sigma" resonates with omega = 1;
    # relations that use other relations are substituted recursively (cycles refused)
    eps = system.eps
    rels = resolve_relations([(s_, sp.expand(exact_numbers(e_))) for s_, e_ in system.relations(case)],
                             key=f"resonance case {case!r}" if case is not None else "resonance")
    rep = {s: e for s, e in rels}
    eq_syms = set().union(*(eq.free_symbols for eq in system.equations))
    known = {z.name for z in system.parameters} | {s.name for s in rep} | {z.name for z in eq_syms}
    check_relation_names(rels, eps, known)
    detunings = []
    for s, e in rels:
        for d in sorted(e.free_symbols, key=lambda z: z.name):
            if d not in system.parameters and d != eps and d not in rep and d not in detunings:
                detunings.append(d)
    taken = {z.name for z in eq_syms} | {z.name for z in system.parameters} | set(system.coordinates)
    taken |= {n for s, e in rels for n in [s.name] + [z.name for z in e.free_symbols]}
    taken |= {"t", str(eps)}
    return rels, rep, detunings, taken


def _check_time_terms(system: WeaklyNonlinearSystem, eqs: list[sp.Expr]) -> None:
    """Refuse a time dependence other than products of cos/sin, and unknown functions."""
    for k, e in enumerate(eqs):
        if e.has(TIME):
            bad = [t_ for t_ in sp.Add.make_args(e) if t_.has(TIME)]
            raise UnsupportedTermError(
                f"equation of {system.coordinates[k]!r}: term {bad[0]} depends on t in a way the engine cannot "
                "treat (only products of cos/sin(Omega*t + phase))")
        for fn in e.atoms(sp.core.function.AppliedUndef):
            raise UnsupportedTermError(f"equation of {system.coordinates[k]!r}: unknown function {fn}")


def _accelerations(system: WeaklyNonlinearSystem, eqs: list[sp.Expr], states: list) -> list[sp.Expr]:
    """Step 3a: the equations solved for the accelerations (no O(1) inertia coupling)."""
    n = system.n_dof
    try:
        M, b = sp.linear_eq_to_matrix(eqs, list(system.acc))
    except ValueError as exc:  # SymPy's NonlinearError
        raise UnsupportedTermError(f"equations are not linear in the accelerations: {exc}") from exc
    if any(M[i, j].has(*states) for i in range(n) for j in range(n)):
        raise UnsupportedTermError("the inertia terms depend on the coordinates (not supported)")
    M0 = M.subs(system.eps, 0)
    for i in range(n):
        for j in range(n):
            if i != j and sp.simplify(M0[i, j]) != 0:
                raise UnsupportedTermError(
                    f"O(1) inertia coupling {M0[i, j]} between {system.coordinates[i]} and {system.coordinates[j]}: "
                    "transform to modal coordinates first (Eq. 35)")
    return list(M.LUsolve(b)) if M != sp.eye(n) else list(b)


def _eps_orders(system: WeaklyNonlinearSystem, g: list[sp.Expr]) -> tuple[list[list[sp.Expr]], list[str]]:
    """Step 3b: each acceleration split into its O(1), O(eps), O(eps**2) parts (and notes)."""
    eps = system.eps
    notes = []
    orders: list[list[sp.Expr]] = []
    for k, gk in enumerate(g):
        gk = sp.expand(gk)
        if gk.is_polynomial(eps):
            # coeff() keeps exact numbers (a Poly would turn rationals into floats)
            cs = [sp.expand(gk.coeff(eps, j)) for j in range(3)]
            # degree in eps of the expanded polynomial: the largest power of a term (no Poly
            # over EX of the whole right-hand side)
            if max((t_.as_powers_dict().get(eps, 0) for t_ in sp.Add.make_args(gk)), default=0) > 2:
                notes.append(f"{system.coordinates[k]}: terms of O(eps**3) and higher neglected")
        else:
            cs = [sp.expand(gk.subs(eps, 0)), sp.expand(sp.diff(gk, eps).subs(eps, 0)),
                  sp.expand(sp.diff(gk, eps, 2).subs(eps, 0) / 2)]
            notes.append(f"{system.coordinates[k]}: expanded in eps to second order (terms of O(eps**3) neglected)")
        orders.append(cs)
    return orders, notes


def _omega(name: str, g0: sp.Expr, x_k: sp.Symbol, states: list, enc: _Harmonics, eps: sp.Symbol):
    """Step 4a: ``omega_r`` and the O(1) forcing ``H_r`` of ``eta_r'' = -omega_r**2 eta_r + H_r(t)``."""
    H = sp.Integer(0)
    stiff = sp.Integer(0)
    for term in sp.Add.make_args(g0):
        if not term.has(*states):
            H += term
            continue
        if (sp.Poly(term, *states).total_degree() == 1 and term.has(x_k)
                and not term.has(*enc.fast.values(), *enc.slow.values())):
            stiff += term / x_k
            continue
        raise UnsupportedTermError(
            f"equation of {name!r}: O(1) term {-term} (the engine needs {name}'' + omega**2*{name} at O(1), "
            f"in modal form; mark weak terms with {eps})")
    w2 = _canonical(-stiff)  # 1.0*w0**2 -> w0**2, 1.69 -> 169/100
    if w2 == 0 or (w2.is_number and not (w2 > 0)):
        raise UnsupportedTermError(f"equation of {name!r}: O(1) stiffness omega**2 = {w2} must be positive")
    return _canonical(sp.powdenest(sp.sqrt(w2), force=True)), H


def _split_hard(name: str, H: sp.Expr, w: sp.Expr, enc: _Harmonics, values: dict):
    """Step 4b: the hard forcing kept at O(1) and the resonant part moved to O(eps) (soft)."""
    wfreq = {W: nu for nu, W in enc.fast.items()}
    Hkeep, Hmove = sp.Integer(0), sp.Integer(0)
    for term in sp.Add.make_args(sp.expand(H)):
        nu = sum((wfreq[s] * p for s, p in term.as_powers_dict().items() if s in wfreq), sp.Integer(0))
        if sp.expand(nu - w) == 0 or sp.expand(nu + w) == 0:
            Hmove += term
        elif equal_in_value(nu, w, values=values) or equal_in_value(nu, -w, values=values):
            at = {z.name: float(values[z]) for z in sorted(w.free_symbols | nu.free_symbols,
                                                            key=lambda z: z.name) if z in values}
            raise UnsupportedTermError(
                f"equation of {name!r}: hard forcing term {sp.sstr(enc.back(term))} has "
                f"frequency {sp.sstr(nu)} equal to omega = {sp.sstr(w)} in value"
                + (f" at the parameter values {at}" if at else "") + " but not in form; it is "
                "neither resonant (soft) nor a valid particular solution (zero divisor). Write the "
                f"frequency in the same form as omega (e.g. through the relation "
                f"'X = {sp.sstr(w)} + {enc.eps}*sigma'), or the stiffness as a number")
        else:
            Hkeep += term
    return Hkeep, Hmove


def _check_polynomial(name: str, fk: sp.Expr, states: list, enc: _Harmonics) -> None:
    """Step 4c: a weak right-hand side must be polynomial in the coordinates and velocities."""
    for term in sp.Add.make_args(sp.expand(fk)):
        if term.has(*states) and not term.is_polynomial(*states):
            raise UnsupportedTermError(
                f"equation of {name!r}: term {enc.back(term)} is not polynomial in the "
                f"coordinates and velocities; the engine cannot treat it")
        if any(a_.has(*states) for a_ in term.atoms(sp.Function)):
            raise UnsupportedTermError(
                f"equation of {name!r}: term {enc.back(term)} has a coordinate inside a function")


def _order_coordinate(system: WeaklyNonlinearSystem, k: int, parts: list[sp.Expr], enc: _Harmonics,
                      values: dict, notes: list[str]):
    """Step 4: ``omega_r``, the hard forcing kept at O(1), ``f_r`` and ``g_r`` of coordinate ``k``."""
    name = system.coordinates[k]
    g0, g1, g2 = parts
    w, H = _omega(name, g0, system.x[k], enc.states, enc, system.eps)
    Hkeep, Hmove = _split_hard(name, H, w, enc, values)
    if Hmove != 0:
        notes.append(f"{name}: resonant forcing {sp.sstr(enc.back(Hmove))} ordered soft (moved to O(eps))")
    f1k = g1 + sp.expand(Hmove / system.eps)
    for fk in (f1k, g2):
        _check_polynomial(name, fk, enc.states, enc)
    return w, Hkeep, sp.expand(f1k), sp.expand(g2)


def order_system(system: WeaklyNonlinearSystem, case: Any = None) -> OrderedSystem:
    """Apply the resonance case to ``system`` and order its terms (steps 1-4 of the module docstring)."""
    eps = system.eps
    rels, rep, detunings, taken = _case_relations(system, case)
    user_names = frozenset(taken)
    enc = _Harmonics(system, taken)
    # exact rationals everywhere (floats would leave 1e-8 where the algebra gives 0: issue 10, defect 5)
    eqs = [sp.expand(exact_numbers(eq.xreplace(rep))) for eq in system.equations]
    eqs = [sp.expand(enc.reduce(e, k)) for k, e in enumerate(eqs)]
    _check_time_terms(system, eqs)
    orders, notes = _eps_orders(system, _accelerations(system, eqs, enc.states))
    values = {k: to_exact(v) for k, v in system.parameters.items() if k not in rep}
    omegas, hard, f1, f2 = [], [], [], []
    for k, parts in enumerate(orders):
        w, Hk, f1k, f2k = _order_coordinate(system, k, parts, enc, values, notes)
        omegas.append(w)
        hard.append(Hk)
        f1.append(f1k)
        f2.append(f2k)
    return OrderedSystem(
        coordinates=system.coordinates, x=tuple(system.x), v=tuple(system.v), omegas=tuple(omegas),
        hard=tuple(hard), f1=tuple(f1), f2=tuple(f2), fast={w: nu for nu, w in enc.fast.items()},
        slow={e_: s for s, e_ in enc.slow.items()}, eps=eps, relations=tuple(rels), detunings=tuple(detunings),
        notes=tuple(notes), values=values, taken=frozenset(taken | user_names),
    )
