"""The method of multiple scales for weakly nonlinear oscillators (paper Section 3).

Implements the multiple-scales analysis the paper applies to its modal equations,
Eq. (36), for the resonance conditions listed after Eq. (37) (Nayfeh & Mook 1979,
Ch. 4-6; Nayfeh 1981, Ch. 6). With ``T0 = t``, ``T1 = eps t`` (and ``T2 = eps**2 t`` at
second order) and

    eta_r = A_r(T1) exp(i omega_r T0) + cc + (particular solution of the hard forcing)
            + eps eta_r1 + ...

the secular (``exp(i omega_r T0)``) terms at O(eps) give the solvability conditions
``dA_r/dT1 = G_r(A, conj(A), exp(i s T1))``; at second order the O(eps**2) conditions are
added by reconstitution, ``dA_r/dT1 = G_r + eps H_r``. From them :func:`solvability_conditions`
builds the modulation (slow-flow) equations in polar form (``A_r = a_r/2 exp(i beta_r)``,
phases ``gamma_k``) and Cartesian form (``A_r = (p_r - i q_r)/2 exp(i nu_r T1)``), their
Jacobians, and hands a :class:`SolvabilityResult` to :mod:`motorlink.perturbation.response`
(steady states, backbone, stability).

Time-harmonic terms are carried as exponentials: a fast one ``exp(i nu T0)`` is a key of a
dictionary ("exponential polynomial"), a slow one ``exp(i s T1)`` a symbol ``E`` with
``D1 E = i s E``. Nothing is dropped silently: a term of ``f_r`` whose frequency equals
``omega_r`` in value but not in form (neither secular nor a valid non-resonant term) raises
:class:`~motorlink.errors.UnsupportedTermError` naming it; the polar form finds the phases
``exp(i beta)`` in numerators and (symbolic) denominators alike (:func:`_exp_split`).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import sympy as sp

from ..equations import TIME
from ..errors import DerivationError, DesignError, UnsupportedTermError
from .oscillators import (
    OrderedSystem,
    WeaklyNonlinearSystem,
    equal_in_value,
    fresh_name,
    to_exact,
)

__all__ = ["SolvabilityResult", "solvability_conditions", "T1"]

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


# ---------------------------------------------------------------- the result
@dataclass
class SolvabilityResult:
    """Solvability conditions and modulation equations of one resonance case.

    Attributes
    ----------
    system : WeaklyNonlinearSystem
        The input.
    ordered : OrderedSystem
        The system ordered for the case.
    order : int
        Perturbation order (1 or 2).
    A, Abar : tuple of Symbol
        Complex amplitudes and their conjugates.
    conditions : tuple of Expr
        ``dA_r/dT1`` (reconstituted to the order used), in ``A``, ``Abar`` and slow
        exponentials ``E`` (``slow`` gives their frequencies).
    first_order : tuple of Expr
        The O(eps) conditions ``D1 A_r``; ``second_order`` the O(eps**2) ones ``D2 A_r``
        (empty at first order).
    a, beta, gamma : tuple of Symbol
        Polar amplitudes, phases of the modes and the autonomous phase combinations.
    gamma_definitions : tuple of Expr
        ``gamma_k = c_k . beta + s_k T1``.
    polar : tuple of Expr
        ``[a_r' ...] + [gamma_k' ...]`` (derivatives with respect to T1).
    phase_rates : tuple of Expr
        ``beta_r'`` of every mode (in a and gamma).
    p, q : tuple of Symbol
        Cartesian amplitudes; ``nu`` their rotation rates; ``cartesian`` ``[p_r', q_r', ...]``.
    autonomous : bool
        Whether the slow flow is autonomous (steady states exist).
    notes : tuple of str
    T1 : Symbol
        The slow time ``eps t`` (named ``T1`` unless a user name takes it).
    requested_order : int or None
        The order asked for (None: automatic); ``case`` the resonance case asked for.
    hard_excitation : str
        Where Lambda of a hard forcing is evaluated (see :func:`solvability_conditions`).
    """

    system: WeaklyNonlinearSystem
    ordered: OrderedSystem
    order: int
    A: tuple
    Abar: tuple
    conditions: tuple
    first_order: tuple
    second_order: tuple
    slow: dict
    a: tuple
    beta: tuple
    gamma: tuple
    gamma_definitions: tuple
    polar: tuple
    phase_rates: tuple
    p: tuple
    q: tuple
    nu: tuple
    cartesian: tuple
    autonomous: bool
    notes: tuple = ()
    T1: sp.Symbol = T1
    requested_order: int | None = None
    case: Any = None
    hard_excitation: str = "resonance"
    _cache: dict = field(default_factory=dict, repr=False)

    # ------------------------------------------------------------- derived forms
    @property
    def detunings(self) -> tuple:
        """The detuning symbols of the ordered system."""
        return self.ordered.detunings

    @property
    def polar_state(self) -> tuple:
        """State of the polar slow flow: amplitudes then phases."""
        return tuple(self.a) + tuple(self.gamma)

    @property
    def cartesian_state(self) -> tuple:
        """The slow-flow state in Cartesian form (p1, q1, p2, q2, ...)."""
        out = []
        for p, q in zip(self.p, self.q):
            out += [p, q]
        return tuple(out)

    def polar_jacobian(self) -> sp.Matrix:
        """Jacobian of the polar slow flow with respect to ``(a, gamma)``."""
        if "pj" not in self._cache:
            self._cache["pj"] = sp.Matrix(self.polar).jacobian(list(self.polar_state))
        return self._cache["pj"]

    def cartesian_jacobian(self) -> sp.Matrix:
        """Jacobian of the Cartesian slow flow with respect to ``(p1, q1, p2, q2, ...)``."""
        if "cj" not in self._cache:
            self._cache["cj"] = sp.Matrix(self.cartesian).jacobian(list(self.cartesian_state))
        return self._cache["cj"]

    def steady_state_equations(self) -> list[sp.Expr]:
        """Polar fixed-point equations ``a_r' = 0`` and ``a * gamma_k' = 0`` (denominators cleared)."""
        out = [sp.expand(e) for e in self.polar[: len(self.a)]]
        for e in self.polar[len(self.a):]:
            out.append(sp.expand(sp.numer(sp.together(e))))
        return out

    def first_order_solution(self, parameters: dict | None = None) -> dict[str, Any]:
        """The O(eps) correction ``u1`` of every coordinate (the particular solution of O(eps)).

        ``u = u0 + eps*u1 + ...`` with ``u0 = a cos(theta) + (hard-forcing particular solution)``,
        ``theta = omega t + beta``; ``u1`` holds every non-secular term of O(eps), including the
        constant (mean drift) of quadratic terms: for ``u'' + w0**2 u + eps alpha2 u**2 = 0``,
        ``u1 = -alpha2 a**2/(2 w0**2) + alpha2 a**2/(6 w0**2) cos(2 theta)`` (Nayfeh & Mook 1979,
        Sec. 4.3). The homogeneous part of ``u1`` is taken as zero (it renormalises ``a``, ``beta``).

        Returns ``{"u1": {coordinate: text}, "mean": {coordinate: text}, "expressions": {coordinate:
        Expr}, "form": text}``, in ``a``, ``beta``, ``t`` (and the parameters, or their values with
        ``parameters`` given as overrides, ``{}`` for the file's values; None keeps them symbolic).
        """
        o = self.ordered
        key = ("u1", self.hard_excitation)
        if key not in self._cache:
            D, R1, u0, up = self._cache.get("parts", (None, [], None, None))
            if D is None:
                raise DerivationError("internal: the first-order parts of the derivation are not available")
            if not R1:
                lam: dict = {}
                _, R1, _, _, _ = _first_order(o, D, full=True, hard_excitation=self.hard_excitation, lambdas=lam)
                R1 = [{k: c.xreplace(lam) for k, c in r1.items()} for r1 in R1]
            exprs, means = {}, {}
            sub = {}
            for r in range(o.n):
                sub[self.A[r]] = self.a[r] / 2 * sp.exp(sp.I * self.beta[r])
                sub[self.Abar[r]] = self.a[r] / 2 * sp.exp(-sp.I * self.beta[r])
            for E, s_ in self.slow.items():
                sub[E] = sp.exp(sp.I * s_ * o.eps * TIME)
            for r, c in enumerate(o.coordinates):
                w = _key(o.omegas[r])
                tot, mean = sp.Integer(0), sp.Integer(0)
                for k, coef in R1[r].items():
                    if k == w or k == _key(-w):
                        continue
                    term = sp.expand(coef / (o.omegas[r] ** 2 - k ** 2)).xreplace(sub)
                    if k == 0:
                        mean += term
                    tot += term * sp.exp(sp.I * k * TIME)
                exprs[c] = _real_form(tot)
                means[c] = _real_form(mean)
            self._cache[key] = (exprs, means)
        exprs, means = self._cache[key]
        if parameters is not None:
            vals = dict(self.system.parameters)
            vals.update({sp.Symbol(k, real=True): float(v) for k, v in parameters.items()})
            vals.pop(o.eps, None)
            vals = {k: to_exact(v) for k, v in vals.items()}
            exprs = {c: e.xreplace(vals) for c, e in exprs.items()}
            means = {c: e.xreplace(vals) for c, e in means.items()}
        form = (f"u = a*cos(omega*t + beta) + (hard-forcing part) + {o.eps}*u1; the homogeneous part of u1 is zero"
                if len(o.coordinates) == 1 else
                f"u_r = a_r*cos(omega_r*t + beta_r) + (hard-forcing part) + {o.eps}*u_r1; homogeneous parts zero")
        return {"u1": {c: sp.sstr(e) for c, e in exprs.items()}, "mean": {c: sp.sstr(e) for c, e in means.items()},
                "expressions": exprs, "form": form}

    def frequency_response(self, mode: int | None = None):
        """The steady-state amplitude-frequency relation (see :mod:`.response`)."""
        # response builds on this module's SolvabilityResult: imported at call time (a cycle otherwise)
        from .response import FrequencyResponseRelation

        return FrequencyResponseRelation.from_solvability(self, mode=mode)

    def backbone(self, mode: int = 0) -> sp.Expr:
        """Free-oscillation frequency of mode ``mode`` vs its amplitude (to the order used).

        ``omega_nl(a) = omega_r + eps * beta_r'(a)`` with the phase-dependent (forcing,
        parametric) terms and the other modes' amplitudes removed.
        """
        r = mode
        rate = self.phase_rates[r]
        gz = sp.Dummy("gzero")
        rate = rate.xreplace({g: gz for g in self.gamma})
        free = sp.Integer(0)
        for term in sp.Add.make_args(sp.expand(rate)):
            if term.has(gz) or any(term.has(aj) for j, aj in enumerate(self.a) if j != r):
                continue
            free += term
        return sp.expand(self.ordered.omegas[r] + self.ordered.eps * free)

    # -------------------------------------------------------------- presentation
    def to_dict(self) -> dict[str, Any]:
        """All expressions as strings (for JSON)."""
        return {
            "order": self.order,
            "case": [f"{s} = {e}" for s, e in self.ordered.relations],
            "omegas": [sp.sstr(w) for w in self.ordered.omegas],
            "slow_time": f"{self.T1} = {self.ordered.eps}*t",
            "slow_exponentials": {str(E): f"exp(I*({sp.sstr(s)})*{self.T1})" for E, s in self.slow.items()},
            "solvability": {f"d{A}/d{self.T1}": sp.sstr(c) for A, c in zip(self.A, self.conditions)},
            "gamma": {str(g): sp.sstr(d) for g, d in zip(self.gamma, self.gamma_definitions)},
            "polar": {f"d{s}/d{self.T1}": sp.sstr(e) for s, e in zip(self.polar_state, self.polar)},
            "phase_rates": {f"d{b}/d{self.T1}": sp.sstr(e) for b, e in zip(self.beta, self.phase_rates)},
            "cartesian_rotation": {str(p): sp.sstr(n) for p, n in zip(self.p, self.nu)},
            "cartesian": {f"d{s}/d{self.T1}": sp.sstr(e) for s, e in zip(self.cartesian_state, self.cartesian)},
            "autonomous": self.autonomous,
            "hard_excitation": self.hard_excitation,
            "notes": list(self.notes),
        }

    def latex(self) -> str:
        """The derivation as LaTeX (an ``align`` environment per form)."""
        names = {self.ordered.eps: r"\varepsilon"}

        def L(e):
            return sp.latex(e, symbol_names=names)

        lines = ["% multiple-scales solvability conditions (motorlink)"]
        if self.ordered.relations:
            lines.append("Resonance case: $" + ",\\; ".join(f"{L(s)} = {L(e)}" for s, e in self.ordered.relations) + "$.")
        for E, s in self.slow.items():
            lines.append(f"${L(E)} = e^{{i ({L(s)}) T_1}}$.")
        lines.append("\\begin{align}")
        lines.append(" \\\\\n".join(f"\\frac{{d {L(A)}}}{{d T_1}} &= {L(c)}" for A, c in zip(self.A, self.conditions)))
        lines.append("\\end{align}")
        if self.gamma:
            lines.append("$" + ",\\; ".join(f"{L(g)} = {L(d)}" for g, d in zip(self.gamma, self.gamma_definitions)) + "$")
        lines.append("\\begin{align}")
        lines.append(" \\\\\n".join(f"{L(s)}' &= {L(e)}" for s, e in zip(self.polar_state, self.polar)))
        lines.append("\\end{align}")
        lines.append("\\begin{align}")
        lines.append(" \\\\\n".join(f"{L(s)}' &= {L(e)}" for s, e in zip(self.cartesian_state, self.cartesian)))
        lines.append("\\end{align}")
        return "\n".join(lines)

    def summary(self) -> str:
        """A readable summary."""
        o = self.ordered
        case = "; ".join(f"{s} = {sp.sstr(e)}" for s, e in o.relations) or "no resonance relation (free oscillation)"
        lines = [f"Multiple scales, order {self.order}, case: {case}",
                 "  omegas: " + ", ".join(f"{c}: {sp.sstr(w)}" for c, w in zip(o.coordinates, o.omegas))]
        for E, s in self.slow.items():
            lines.append(f"  {E} = exp(I*({sp.sstr(s)})*{self.T1})")
        lines.append(f"  solvability conditions ({self.T1} = {self.ordered.eps}*t):")
        for A, c in zip(self.A, self.conditions):
            lines.append(f"    d{A}/d{self.T1} = {sp.sstr(c)}")
        if self.gamma:
            lines.append("  phases: " + ", ".join(f"{g} = {sp.sstr(d)}" for g, d in zip(self.gamma, self.gamma_definitions)))
        lines.append("  polar modulation equations:")
        for s, e in zip(self.polar_state, self.polar):
            lines.append(f"    {s}' = {sp.sstr(e)}")
        for b, e in zip(self.beta, self.phase_rates):
            lines.append(f"    {b}' = {sp.sstr(e)}")
        lines.append(f"  Cartesian modulation equations (A = (p - I*q)/2*exp(I*nu*{self.T1}), nu = "
                     + ", ".join(sp.sstr(n) for n in self.nu) + "):")
        for s, e in zip(self.cartesian_state, self.cartesian):
            lines.append(f"    {s}' = {sp.sstr(e)}")
        if not self.autonomous:
            lines.append(f"  the slow flow is NOT autonomous (explicit {self.T1}): no steady states")
        for n in self.notes:
            lines.append(f"  note: {n}")
        return "\n".join(lines)

    __str__ = summary


# ---------------------------------------------------------------- derivation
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


def _real_form(expr: sp.Expr) -> sp.Expr:
    """A real expression written with exponentials ``exp(I*x)`` as cos/sin (imaginary parts cancel)."""
    e = sp.expand(sp.expand(expr).rewrite(sp.cos), trig=False)
    re_, im_ = e.as_real_imag()
    if sp.simplify(im_) != 0:
        raise DerivationError(f"internal: the first-order solution is not real (imaginary part {sp.sstr(im_)})")
    if re_ == 0:
        return sp.Integer(0)
    re_ = sp.expand(sp.trigsimp(re_))
    return sp.collect(re_, sorted(re_.atoms(sp.cos, sp.sin), key=sp.default_sort_key))


def _has_phase(expr: sp.Expr, phase_syms: set) -> bool:
    return any(e.args[0].free_symbols & phase_syms for e in expr.atoms(sp.exp))


def _exp_split(term: sp.Expr, phase_syms: set) -> tuple[sp.Expr, sp.Expr]:
    """term = coef * exp(I*phase) with the phase linear in ``phase_syms``; returns (coef, phase).

    The exponentials are found in the numerator AND the denominator: ``expand`` pushes a
    factor ``exp(-I*beta)`` into a symbolic denominator, ``1/(8*w0**3*exp(I*beta) -
    8*w0*Omega1**2*exp(I*beta))``; such an Add is factored (``factor_terms``) and its phase
    subtracted. The part of an exponent free of ``phase_syms`` (a constant forcing phase)
    stays in the coefficient. A phase that cannot be factored out raises
    :class:`DerivationError` (never reported as non-autonomous by mistake).
    """
    coef: list[sp.Expr] = []
    phase: list[sp.Expr] = []

    def walk(f: sp.Expr, ex: sp.Expr) -> None:
        if not _has_phase(f, phase_syms):
            coef.append(f ** ex)
            return
        if isinstance(f, sp.exp):
            arg = sp.expand(f.args[0] * ex / sp.I)
            ph = sp.Add(*[t for t in sp.Add.make_args(arg) if t.free_symbols & phase_syms])
            rest = sp.expand(arg - ph)
            phase.append(ph)
            if rest != 0:
                coef.append(sp.exp(sp.I * rest))
            return
        if isinstance(f, sp.Pow) and f.exp.is_Rational:
            walk(f.base, f.exp * ex)
            return
        if isinstance(f, sp.Mul):
            if ex.is_integer:
                for g in f.args:
                    walk(g, ex)
                return
            if all(isinstance(g, sp.exp) or not _has_phase(g, phase_syms) for g in f.args):
                for g in f.args:
                    if isinstance(g, sp.exp):
                        walk(g, ex)
                coef.append(sp.Mul(*[g for g in f.args if not isinstance(g, sp.exp)]) ** ex)
                return
        if isinstance(f, sp.Add):
            g = sp.factor_terms(f)
            if isinstance(g, sp.Mul) and not any(isinstance(h, sp.Add) and _has_phase(h, phase_syms) for h in g.args):
                walk(g, ex)
                return
        raise DerivationError(
            f"internal: cannot separate the phase exp(I*(...)) in {sp.sstr(f)} (term {sp.sstr(term)}) of the "
            "polar/Cartesian modulation equations")

    walk(sp.sympify(term), sp.Integer(1))
    return sp.Mul(*coef), sp.expand(sp.Add(*phase))


def _re_im(e: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    ec = e.subs(sp.I, -sp.I)
    return sp.expand((e + ec) / 2), sp.expand((e - ec) / (2 * sp.I))


def _polar(o, G, A, B, slow, T1=T1, taken: set | None = None):
    n = o.n
    taken = set(o.taken) if taken is None else taken
    a = tuple(sp.Symbol(fresh_name(f"a{r + 1}" if n > 1 else "a", taken), positive=True) for r in range(n))
    beta = tuple(sp.Symbol(fresh_name(f"beta{r + 1}" if n > 1 else "beta", taken), real=True) for r in range(n))
    sub = {}
    for r in range(n):
        sub[A[r]] = a[r] / 2 * sp.exp(sp.I * beta[r])
        sub[B[r]] = a[r] / 2 * sp.exp(-sp.I * beta[r])
    for E, s in slow.items():
        sub[E] = sp.exp(sp.I * s * T1)
    psyms = set(beta) | {T1}
    terms = []  # per mode: list of (coef, phase)
    phases: list[sp.Expr] = []
    for r in range(n):
        W = sp.expand(2 * G[r].xreplace(sub) * sp.exp(-sp.I * beta[r]))
        tl = []
        for term in sp.Add.make_args(W):
            c, ph = _exp_split(term, psyms)
            tl.append((c, ph))
            if ph != 0:
                canon = -ph if _neg(ph, beta, T1) else ph
                if canon not in phases:
                    phases.append(canon)
        terms.append(tl)
    # choose a basis of phase combinations
    def bvec(ph):
        return [sp.expand(ph).coeff(b) for b in beta]

    phases.sort(key=lambda ph: (sum(1 for c in bvec(ph) if c != 0), sp.default_sort_key(ph)))
    basis: list[sp.Expr] = []
    for ph in phases:
        M = sp.Matrix([bvec(b) for b in basis + [ph]])
        if M.rank() > len(basis):
            basis.append(ph)
    K = len(basis)
    gamma = tuple(sp.Symbol(fresh_name(f"gamma{k + 1}" if K > 1 else "gamma", taken), real=True) for k in range(K))
    Bm = sp.Matrix([bvec(b) for b in basis]) if K else sp.zeros(0, n)
    autonomous = True

    def express(ph):
        nonlocal autonomous
        if ph == 0:
            return sp.Integer(0)
        if K == 0:
            autonomous = False
            return ph
        lam = sp.symbols(f"l0:{K}", cls=sp.Dummy)
        sol = sp.solve([sp.Eq(sum(l * Bm[k, j] for k, l in enumerate(lam)), bvec(ph)[j]) for j in range(n)], lam, dict=True)
        if not sol:
            autonomous = False
            return ph
        sol = sol[0]
        lv = [sol.get(l, 0) for l in lam]
        comb = sum(lv[k] * gamma[k] for k in range(K))
        resid = sp.expand(ph - sum(lv[k] * basis[k] for k in range(K)))
        if resid != 0:
            autonomous = False
            comb += resid
        return comb

    re_eq, im_eq = [], []
    for r in range(n):
        e = sp.Integer(0)
        for c, ph in terms[r]:
            g = express(ph)
            e += c * (sp.cos(g) + sp.I * sp.sin(g))
        re_, im_ = _re_im(sp.expand(e))
        re_eq.append(re_)
        im_eq.append(im_)
    phase_rates = tuple(sp.expand(im_eq[r] / a[r]) for r in range(n))
    polar = list(re_eq)
    for k in range(K):
        s_k = sp.expand(basis[k]).coeff(T1)
        polar.append(sp.expand(sum(Bm[k, j] * phase_rates[j] for j in range(n)) + s_k))
    return a, beta, gamma, tuple(basis), tuple(polar), phase_rates, autonomous


def _neg(ph, beta, T1=T1):
    """Canonical sign of a phase: T1 coefficient not negative, else the last beta positive."""
    s = sp.expand(ph).coeff(T1)
    if s != 0:
        return s.could_extract_minus_sign()
    for b in reversed(beta):
        c = sp.expand(ph).coeff(b)
        if c != 0:
            return bool(c < 0)
    return False


def _cartesian(o, G, A, B, slow, T1=T1, taken: set | None = None):
    n = o.n
    taken = set(o.taken) if taken is None else taken
    rows, rhs = [], []
    for r in range(n):
        for term in sp.Add.make_args(sp.expand(G[r])):
            pw = term.as_powers_dict()
            row = [0] * n
            for j in range(n):
                row[j] += pw.get(A[j], 0) - pw.get(B[j], 0)
            row[r] -= 1
            S = sum((s * pw.get(E, 0) for E, s in slow.items()), sp.Integer(0))
            if any(row) or S != 0:
                rows.append(row)
                rhs.append(-S)
    autonomous = True
    if rows:
        M = sp.Matrix(rows)
        b = sp.Matrix(rhs)
        nu = M.pinv() * b
        nu = [sp.expand(z) for z in nu]
        if any(sp.expand(z) != 0 for z in (M * sp.Matrix(nu) - b)):
            autonomous = False
    else:
        nu = [sp.Integer(0)] * n
    p = tuple(sp.Symbol(fresh_name(f"p{r + 1}" if n > 1 else "p", taken), real=True) for r in range(n))
    q = tuple(sp.Symbol(fresh_name(f"q{r + 1}" if n > 1 else "q", taken), real=True) for r in range(n))
    sub = {}
    for r in range(n):
        sub[A[r]] = (p[r] - sp.I * q[r]) / 2 * sp.exp(sp.I * nu[r] * T1)
        sub[B[r]] = (p[r] + sp.I * q[r]) / 2 * sp.exp(-sp.I * nu[r] * T1)
    for E, s in slow.items():
        sub[E] = sp.exp(sp.I * s * T1)
    eqs = []
    for r in range(n):
        Z = sp.expand(2 * G[r].xreplace(sub) * sp.exp(-sp.I * nu[r] * T1) - sp.I * nu[r] * (p[r] - sp.I * q[r]))
        Z = sp.expand(sp.powsimp(Z, combine="exp"))
        terms = []
        for term in sp.Add.make_args(Z):
            c, ph = _exp_split(term, {T1})
            ph = sp.expand(ph)
            if ph != 0:
                autonomous = False
                c = c * sp.exp(sp.I * ph)
            terms.append(c)
        Z = sp.Add(*terms)
        re_, im_ = _re_im(Z)
        eqs += [re_, -im_]
    return p, q, tuple(nu), tuple(eqs), autonomous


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


HARD_EXCITATION = ("resonance", "excitation")


def solvability_conditions(system: WeaklyNonlinearSystem, case: Any = None, *, order: int | None = None,
                           hard_excitation: str = "resonance") -> SolvabilityResult:
    """Derive the solvability conditions and modulation equations of one resonance case.

    Parameters
    ----------
    system : WeaklyNonlinearSystem
        The oscillators (paper Eq. (36) form or any other).
    case : str, list of str, ResonanceCase or None
        The detuning relation(s), e.g. ``"Omega = w0 + eps*sigma"``; simultaneous ones in a
        list. ``None``: the system's default (possibly none: free oscillation).
    order : {1, 2, None}
        Perturbation order. ``None`` chooses 2 when the first-order conditions have no
        secular nonlinear term and no resonant excitation (a quadratic nonlinearity's
        backbone needs it), else 1.
    hard_excitation : {"resonance", "excitation"}
        Where the amplitude ``Lambda = F/(omega**2 - Omega**2)`` of the particular solution of
        a hard (O(1)) forcing is evaluated: ``"resonance"`` (default) at the exactly resonant
        frequency (``Omega = w0/3`` for ``3 Omega = w0 + eps sigma``: consistent in eps);
        ``"excitation"`` at the actual excitation frequency ``Omega = w0/3 + eps sigma/3``
        (Nayfeh & Mook 1979, Sec. 4.1.2: closer to the numerics away from the centre of the
        resonance). First order only.

    Returns
    -------
    SolvabilityResult
    """
    if order not in (None, 1, 2):
        raise UnsupportedTermError(f"order = {order!r}; allowed are 1, 2 or None (automatic)")
    if hard_excitation not in HARD_EXCITATION:
        raise DesignError(f"hard_excitation = {hard_excitation!r}; allowed are {list(HARD_EXCITATION)}")
    requested = order
    o = system.ordered(case)
    n = o.n
    taken = set(o.taken)
    A = tuple(sp.Symbol(fresh_name(f"A{r + 1}" if n > 1 else "A", taken)) for r in range(n))
    B = tuple(sp.Symbol(fresh_name(f"Abar{r + 1}" if n > 1 else "Abar", taken)) for r in range(n))
    slow_time = T1 if "T1" not in taken else sp.Symbol(fresh_name("T1", taken), real=True)
    taken.add("T1")
    D = _Derivation(A, B, o.slow)
    if hard_excitation == "excitation" and order == 2:
        raise DesignError("hard_excitation = 'excitation' (Lambda at the actual excitation frequency) is a "
                          "first-order convention; use order=1, or hard_excitation='resonance' at second order")
    need_full = order == 2 or order is None
    lambdas: dict = {}
    G, R1, u0, v0, up = _first_order(o, D, full=need_full, hard_excitation=hard_excitation, lambdas=lambdas)
    if lambdas:
        G = [g.xreplace(lambdas) for g in G]
        R1 = [{k: c.xreplace(lambdas) for k, c in r1.items()} for r1 in R1]
    D.G = G
    D.Gc = [D.conj(g) for g in G]
    if order is None:
        order = _auto_order(o, G, A, B, o.slow)
        if hard_excitation == "excitation":
            order = 1
    H: list[sp.Expr] = []
    notes = list(o.notes)
    if order == 2:
        H = _second_order(o, D, R1, u0, v0, up)
        cond = tuple(sp.expand(g + o.eps * h) for g, h in zip(G, H))
        notes.append("second order: dA/dT1 = D1 A + eps D2 A (reconstitution); u1 without homogeneous part")
    else:
        cond = tuple(G)
    if any(_to_ep(h, o.fast) for h in o.hard):
        notes.append("hard excitation: Lambda = F/(omega**2 - Omega**2) at " + (
            "the actual excitation frequency (Nayfeh & Mook convention)" if hard_excitation == "excitation"
            else "the exactly resonant frequency (eps*sigma = 0; option hard_excitation='excitation' for the "
                 "Nayfeh & Mook convention)"))
    a, beta, gamma, gdef, polar, rates, aut1 = _polar(o, list(cond), A, B, o.slow, slow_time, taken)
    p, q, nu, cart, aut2 = _cartesian(o, list(cond), A, B, o.slow, slow_time, taken)
    return SolvabilityResult(
        system=system, ordered=o, order=order, A=A, Abar=B, conditions=cond, first_order=tuple(G),
        second_order=tuple(H), slow=dict(o.slow), a=a, beta=beta, gamma=gamma, gamma_definitions=gdef,
        polar=polar, phase_rates=rates, p=p, q=q, nu=nu, cartesian=cart, autonomous=aut1 and aut2,
        notes=tuple(notes), T1=slow_time, requested_order=requested, case=case, hard_excitation=hard_excitation,
        _cache={"parts": (D, R1, u0, up)},
    )
