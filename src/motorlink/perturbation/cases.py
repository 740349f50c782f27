"""Resonance cases: detuning relations for the multiple-scales engine.

The paper lists, after Eq. (37), the resonance conditions of its modal equations
(super-harmonic ``k Omega1 ~ omega_r``, primary ``Omega0 ~ omega_r``, sub-harmonic
``Omega0 ~ 2 omega_r``, ``3 omega_r``, combination and internal resonances). A
:class:`ResonanceCase` writes one such condition (or several at once: "multiple
resonance") as detuning relations ``symbol = expression + eps*sigma`` that
:func:`motorlink.perturbation.mms.solvability_conditions` substitutes.
:func:`near_resonances` finds the cases of a system numerically: the frequency
combinations that actually occur in its O(eps) secular-term candidates and lie within a
tolerance of a natural frequency.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import sympy as sp

from ..errors import DesignError
from .mms import _ep_add, _ep_d0, _evaluate, _key, _monomials, _Series, _to_ep
from .oscillators import WeaklyNonlinearSystem, to_exact

__all__ = ["ResonanceCase", "near_resonances"]


@dataclass(frozen=True)
class ResonanceCase:
    """One resonance case: relations that hold at once.

    Attributes
    ----------
    relations : tuple of str
        ``"Omega = w0 + eps*sigma"``-style relations.
    kind : str
        A label: "external" (one excitation frequency against numbers or one natural
        frequency: primary, super-, sub-harmonic or parametric), "combination" (several
        frequencies), "internal" (natural frequencies only), "multiple" (several cases at
        once) or "user".
    mode : int or None
        The mode (0-based) it concerns, when there is one.
    mismatch : float or None
        Relative distance from exact resonance at the given numbers.
    """

    relations: tuple[str, ...]
    kind: str = "user"
    mode: int | None = None
    mismatch: float | None = None

    def __post_init__(self) -> None:
        if isinstance(self.relations, str):
            object.__setattr__(self, "relations", (self.relations,))
        if not self.relations:
            raise DesignError("ResonanceCase.relations is empty; give at least one relation 'X = ... + eps*sigma'")
        for r in self.relations:
            if not isinstance(r, str) or r.count("=") != 1:
                raise DesignError(f"ResonanceCase.relations: {r!r} must be one relation 'symbol = expression'")

    @classmethod
    def together(cls, *cases: "ResonanceCase") -> "ResonanceCase":
        """A multiple resonance: several cases at once (each keeps its own detuning)."""
        rels = []
        for c in cases:
            rels += list(c.relations)
        return cls(tuple(rels), "multiple")

    @classmethod
    def from_condition(cls, condition: Any, *, omegas: Any = None, excitations: tuple[str, str] = ("Omega0", "Omega1"),
                       detuning: str = "sigma", eps: str = "eps") -> "ResonanceCase":
        """A case from a :class:`~motorlink.perturbation.resonance.ResonanceCondition` of the
        resonance check (conditions (1)-(6) after Eq. (37)).

        The condition's relation ``c . (Omega0, Omega1, omega_1 .. omega_n) ≈ 0`` becomes
        ``c . (...) = eps*detuning``, solved for the first excitation frequency it holds
        (else the highest natural frequency: an internal resonance).

        Parameters
        ----------
        condition : ResonanceCondition (its ``relation`` tuple) or a sequence of integers.
        omegas : sequence of numbers or names, optional
            What ``omega_1 .. omega_n`` are in the system (numbers for a ``from_modal``
            system with numeric frequencies; default names ``omega1 ..``).
        excitations : names of ``Omega0`` and ``Omega1`` in the system.
        """
        coeffs = tuple(getattr(condition, "relation", condition))
        if len(coeffs) < 3 or not all(float(c).is_integer() for c in coeffs):
            raise DesignError(f"ResonanceCase.from_condition: relation {coeffs!r} must be integers over "
                              "(Omega0, Omega1, omega_1, ...)")
        n = len(coeffs) - 2
        if omegas is None:
            om = [sp.Symbol(f"omega{i + 1}", real=True) for i in range(n)]
        else:
            omegas = list(omegas)
            if len(omegas) < n:
                raise DesignError(f"ResonanceCase.from_condition: {len(omegas)} natural frequencies given, "
                                  f"the relation needs {n}")
            om = [sp.Symbol(w, real=True) if isinstance(w, str) else to_exact(w) for w in omegas[:n]]
        ex = [sp.Symbol(e, real=True) for e in excitations]
        names = ex + om
        rel = sum(int(c) * z for c, z in zip(coeffs, names))
        sig = sp.Symbol(detuning, real=True)
        e = sp.Symbol(eps, real=True)
        target = next((z for c, z in zip(coeffs, names) if c != 0 and isinstance(z, sp.Symbol)), None)
        if target is None:
            raise DesignError(f"ResonanceCase.from_condition: relation {coeffs!r} has no symbol to solve for")
        for c, z in zip(coeffs[:2], ex):
            if c != 0:
                target = z
                break
        else:
            syms = [z for c, z in zip(coeffs[2:], om) if c != 0 and isinstance(z, sp.Symbol)]
            target = syms[-1] if syms else target
        sol = sp.solve(sp.Eq(rel, e * sig), target)
        kind = getattr(condition, "type", "user")
        return cls((f"{target} = {sp.sstr(sp.expand(sol[0]))}",), str(kind),
                   None, getattr(condition, "relative_detuning", None))

    @classmethod
    def from_report(cls, report: Any, **kw: Any) -> list["ResonanceCase"]:
        """Every condition of a :class:`~motorlink.perturbation.resonance.ResonanceReport`,
        each with its own detuning ``sigma1, sigma2, ...`` (keywords as in :meth:`from_condition`)."""
        base = kw.pop("detuning", "sigma")
        return [cls.from_condition(c, detuning=f"{base}{i + 1}", **kw) for i, c in enumerate(report.conditions)]

    def __str__(self) -> str:
        return f"{self.kind} resonance: " + "; ".join(self.relations)


def _frequency_symbols(system: WeaklyNonlinearSystem) -> list[sp.Symbol]:
    t = sp.Symbol("t", real=True)
    out = []
    for eq in system.equations:
        for f in eq.atoms(sp.cos, sp.sin):
            if f.has(t):
                a = sp.Poly(sp.expand(f.args[0]), t).coeff_monomial(t)
                for s in a.free_symbols:
                    if s not in out and s != system.eps:
                        out.append(s)
    return sorted(out, key=lambda z: z.name)


def near_resonances(system: WeaklyNonlinearSystem, values: dict | None = None, *,
                    tolerance: float = 0.05, max_harmonic: int = 3) -> list[ResonanceCase]:
    """Resonance cases of a system at given numbers.

    The fast frequencies of the O(eps) right-hand side, with the natural frequencies and
    the excitation frequencies held free (no case), are compared with each ``omega_r``;
    a combination ``nu`` with ``|nu - omega_r| <= tolerance*omega_r`` gives a case
    ``X = (solved) + eps*sigma_k`` where ``X`` is an excitation frequency of ``nu`` (or the
    highest natural frequency for internal resonances).

    Parameters
    ----------
    system : WeaklyNonlinearSystem
    values : dict, optional
        Numbers of symbolic frequencies (default: ``system.parameters``).
    tolerance : float
        Relative detuning tolerance, in (0, 1).
    max_harmonic : int
        Largest multiple of an excitation frequency considered for hard-forcing
        super-harmonics (bounds the search; the paper's note 16).
    """
    if not (0 < tolerance < 1):
        raise DesignError(f"near_resonances: tolerance = {tolerance} must be in (0, 1)")
    vals = {**system.parameters, **{(sp.Symbol(k, real=True) if isinstance(k, str) else k): v
                                    for k, v in (values or {}).items()}}
    o = system.ordered([])
    n = o.n
    A = tuple(sp.Symbol(f"A{r + 1}") for r in range(n))
    B = tuple(sp.Symbol(f"Abar{r + 1}") for r in range(n))
    states = list(o.x) + list(o.v)
    u0, v0 = [], []
    for r in range(n):
        w = _key(o.omegas[r])
        h = _to_ep(o.hard[r], o.fast)
        part = {k: sp.Integer(1) for k in h}
        hom = {w: A[r], _key(-w): B[r]}
        u0.append(_ep_add(hom, part))
        v0.append(_ep_d0(_ep_add(hom, part)))
    series = [_Series([p]) for p in u0] + [_Series([p]) for p in v0]
    omega_num = []
    for w in o.omegas:
        wv = w.subs(vals)
        if wv.free_symbols:
            raise DesignError(f"near_resonances: no value for {sorted(s.name for s in wv.free_symbols)}")
        omega_num.append(float(wv))
    exc_syms = [s for s in _frequency_symbols(system)]
    cases: list[ResonanceCase] = []
    seen = set()
    count = 0
    for r in range(n):
        monos = _monomials(o.f1[r], states, o.fast)
        rhs = _evaluate(monos, series, 0)[0]
        freqs = list(rhs.keys())
        # hard-forcing super-harmonics k*nu (from higher-order feeding)
        for k, c in _to_ep(o.hard[r], o.fast).items():
            for m in range(2, max_harmonic + 1):
                freqs.append(_key(m * k))
        for nu in freqs:
            nv = nu.subs(vals)
            if nv.free_symbols:
                continue
            nv = float(nv)
            if nv <= 0:
                continue
            wr = omega_num[r]
            if abs(nv - wr) > tolerance * wr:
                continue
            diff = sp.expand(nu - o.omegas[r])
            if diff == 0:
                continue  # already exactly resonant (a free term), no case
            # choose the symbol to solve for
            cand = [s for s in exc_syms if diff.has(s)]
            natural = sorted((s for s in diff.free_symbols if s not in exc_syms), key=lambda s: s.name)
            target = cand[0] if cand else (natural[-1] if natural else None)
            if target is None:
                # purely numeric mismatch: cannot be written as a relation
                continue
            count += 1
            sig = sp.Symbol(f"sigma{count}", real=True)
            sol = sp.solve(sp.Eq(diff, system.eps * sig), target)
            if len(sol) != 1:
                continue
            rel = f"{target} = {sp.sstr(sp.expand(sol[0]))}"
            key = (sp.sstr(sp.expand(sol[0].subs(sig, 0))), str(target))
            if key in seen:
                count -= 1
                continue
            seen.add(key)
            n_exc = sum(1 for z in exc_syms if diff.has(z))
            kind = "internal" if n_exc == 0 else ("combination" if n_exc > 1 or natural else "external")
            cases.append(ResonanceCase((rel,), kind, r, abs(nv - wr) / wr))
    return cases
