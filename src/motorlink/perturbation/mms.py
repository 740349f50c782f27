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

The steps live in their own modules: :mod:`.expansion` (exponential polynomials, eps-series,
the slow derivative D1), :mod:`.secular` (the O(eps) and O(eps**2) solvability conditions),
:mod:`.modulation` (polar and Cartesian modulation equations); this module holds the result
and the driver :func:`solvability_conditions`, and re-exports the names others import from it.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import sympy as sp

from ..equations import TIME
from ..errors import DerivationError, DesignError, MotorlinkError, UnsupportedTermError
from . import derivation_cache as _dcache
from .expansion import (  # noqa: F401  (re-exported: perturbation.cases imports them from here)
    T1,
    _Derivation,
    _ep_add,
    _ep_d0,
    _evaluate,
    _key,
    _monomials,
    _Series,
    _to_ep,
)
from .modulation import _cartesian, _exp_split, _polar, _real_form  # noqa: F401  (_exp_split: tests)
from .oscillators import (
    OrderedSystem,
    WeaklyNonlinearSystem,
    fresh_name,
    to_exact,
)
from .secular import _auto_order, _first_order, _second_order

__all__ = ["SolvabilityResult", "solvability_conditions", "T1"]


# ---------------------------------------------------------------- the result
@dataclass(frozen=True)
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


HARD_EXCITATION = ("resonance", "excitation")


def solvability_conditions(system: WeaklyNonlinearSystem, case: Any = None, *, order: int | None = None,
                           hard_excitation: str = "resonance", cache: bool = True) -> SolvabilityResult:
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
    cache : bool
        Use the disk cache of derivations (default True; :mod:`.derivation_cache`): a case
        derived before with the same system, relations, order and code is read back instead of
        derived. False derives and stores nothing.

    Returns
    -------
    SolvabilityResult
    """
    if order not in (None, 1, 2):
        raise UnsupportedTermError(f"order = {order!r}; allowed are 1, 2 or None (automatic)")
    if hard_excitation not in HARD_EXCITATION:
        raise DesignError(f"hard_excitation = {hard_excitation!r}; allowed are {list(HARD_EXCITATION)}")
    if not cache:
        return _derive(system, case, order, hard_excitation)
    try:
        key = _dcache.solvability_key(system, system.relations(case), order, hard_excitation)
    except MotorlinkError:  # a case the engine refuses: the derivation raises its own message
        return _derive(system, case, order, hard_excitation)
    hit = _dcache.load_solvability(key, system, case, SolvabilityResult, _rebuilt_parts)
    if hit is not None:
        return hit
    res = _derive(system, case, order, hard_excitation)
    _dcache.store_solvability(key, res)
    return res


def _rebuilt_parts(ordered: OrderedSystem, values: dict[str, Any]) -> dict:
    """The ``_cache`` of a result read from the disk cache: the slow derivative D1 with the
    first-order conditions (what :meth:`SolvabilityResult.first_order_solution` needs; its
    O(eps) residues are derived again on demand)."""
    D = _Derivation(values["A"], values["Abar"], ordered.slow)
    D.G = list(values["first_order"])
    D.Gc = [D.conj(g) for g in D.G]
    return {"parts": (D, [], None, None)}


def _derive(system: WeaklyNonlinearSystem, case: Any, order: int | None, hard_excitation: str) -> SolvabilityResult:
    """The derivation of :func:`solvability_conditions` (arguments checked, no cache)."""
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
