"""One generic Lagrange builder: energies -> mass matrix, stiffness, forcing (Eq. 6, 15).

For a Lagrangian ``L = T(q_dot) - V(q, t)`` the Lagrange equations (Eq. 6 and 15, without the
element-coupling forces) read ``M q_ddot + dV/dq = 0`` with ``M = d2T/dq_dot2``. This module
turns energies written as sums of integrals over segments (``EnergyIntegral``) and point terms
into

* ``M``  = Hessian of ``T`` in the velocities (must be constant: checked),
* ``K``  = Hessian of ``V`` in the coordinates at ``q = 0`` (the linear stiffness),
* ``f0`` = ``-dV/dq`` at ``q = 0`` (the constant generalized force),
* ``force`` = ``-dV/dq`` (the full, possibly nonlinear, generalized force).

Hessians are taken under the integral sign (a linear operation) and the entries integrated
exactly; polynomial integrands go through ``sympy.Poly`` (fast). Used by both the motor and the
beam element; a co-energy (the magnetic energy N12) is passed as ``V = -N12``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, Sequence

import sympy as sp

from ..errors import DerivationError

__all__ = ["EnergyIntegral", "Energy", "LagrangeSystem", "lagrange_system", "integrate_exact"]


@dataclass(frozen=True)
class EnergyIntegral:
    """``Integral(density, (variable, lower, upper))`` — one segment's share of an energy."""

    density: sp.Expr
    variable: sp.Symbol
    lower: sp.Expr
    upper: sp.Expr

    def __post_init__(self) -> None:
        if not isinstance(self.variable, sp.Symbol):
            raise DerivationError(f"EnergyIntegral.variable = {self.variable!r}: must be a sympy Symbol")

    def as_integral(self) -> sp.Integral:
        """The unevaluated ``sympy.Integral`` (for LaTeX)."""
        return sp.Integral(self.density, (self.variable, self.lower, self.upper))


@dataclass(frozen=True)
class Energy:
    """An energy as a sum of segment integrals and point (already integrated) terms."""

    integrals: tuple[EnergyIntegral, ...] = ()
    points: tuple[sp.Expr, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        object.__setattr__(self, "integrals", tuple(self.integrals))
        object.__setattr__(self, "points", tuple(sp.sympify(p) for p in self.points))
        for item in self.integrals:
            if not isinstance(item, EnergyIntegral):
                raise DerivationError(f"Energy.integrals: {item!r} is not an EnergyIntegral")

    def expression(self) -> sp.Expr:
        """The energy as an unevaluated SymPy expression (integrals kept symbolic)."""
        return sp.Add(*[i.as_integral() for i in self.integrals], *self.points)

    def map(self, operation) -> list[sp.Expr]:
        """Apply ``operation`` (linear) under every integral and to the point terms; integrate."""
        out = []
        for item in self.integrals:
            out.append(integrate_exact(operation(item.density), item.variable, item.lower, item.upper))
        for p in self.points:
            out.append(operation(p))
        return out

    def evaluate(self) -> sp.Expr:
        """The energy with every integral evaluated exactly."""
        return sp.Add(*self.map(lambda e: e))


def integrate_exact(expr: sp.Expr, x: sp.Symbol, lower: sp.Expr, upper: sp.Expr) -> sp.Expr:
    """Exact definite integral; polynomials in ``x`` via ``sympy.Poly`` (fast), else ``sympy.integrate``."""
    expr = sp.expand(expr)
    if expr == 0:
        return sp.S.Zero
    if not expr.has(x):
        return expr * (upper - lower)
    try:
        poly = sp.Poly(expr, x)
    except sp.PolynomialError:
        poly = None
    if poly is not None and all(not c.has(x) for c in poly.coeffs()):
        antiderivative = poly.integrate().as_expr()
        return sp.factor(antiderivative.subs(x, upper) - antiderivative.subs(x, lower))
    result = sp.integrate(expr, (x, lower, upper))
    if result.has(sp.Integral):
        raise DerivationError(f"could not integrate {expr} over {x} in [{lower}, {upper}] exactly")
    return result


@dataclass(frozen=True)
class LagrangeSystem:
    """Linearized Lagrange equations ``M q_ddot + K q = f0 + (force - f0 + K q)`` of one element.

    Attributes
    ----------
    coordinates, velocities : tuple of Symbol
        ``q`` and ``q_dot``.
    mass : sympy.Matrix or None
        ``d2T/dq_dot2`` (None when no kinetic energy was given).
    stiffness : sympy.Matrix or None
        ``d2V/dq2`` at ``q = 0`` (None when no potential energy was given).
    constant_force : sympy.Matrix or None
        ``-dV/dq`` at ``q = 0``.
    force : sympy.Matrix or None
        ``-dV/dq`` (full nonlinear generalized force).
    """

    coordinates: tuple[sp.Symbol, ...]
    velocities: tuple[sp.Symbol, ...]
    mass: sp.Matrix | None
    stiffness: sp.Matrix | None
    constant_force: sp.Matrix | None
    force: sp.Matrix | None

    def __str__(self) -> str:
        n = len(self.coordinates)
        parts = [f"LagrangeSystem with {n} coordinates {tuple(map(str, self.coordinates))}"]
        for name in ("mass", "stiffness", "constant_force"):
            m = getattr(self, name)
            if m is not None:
                parts.append(f"  {name}: {m.shape[0]}x{m.shape[1]}, {sum(1 for e in m if e != 0)} nonzero entries")
        return "\n".join(parts)


def _check_symbols(symbols: Sequence[sp.Symbol], name: str) -> tuple[sp.Symbol, ...]:
    symbols = tuple(symbols)
    if not symbols or not all(isinstance(s, sp.Symbol) for s in symbols):
        raise DerivationError(f"{name} = {symbols!r}: must be a non-empty sequence of sympy Symbols")
    if len(set(symbols)) != len(symbols):
        raise DerivationError(f"{name} = {symbols!r}: contains duplicates")
    return symbols


def _hessian(energy: Energy, variables: tuple[sp.Symbol, ...]) -> sp.Matrix:
    n = len(variables)
    H = sp.zeros(n, n)
    for i in range(n):
        for j in range(i, n):
            value = sp.Add(*energy.map(lambda e, a=variables[i], b=variables[j]: sp.diff(e, a, b)))
            H[i, j] = H[j, i] = sp.factor(value) if value != 0 else sp.S.Zero
    return H


def lagrange_system(
    coordinates: Iterable[sp.Symbol],
    velocities: Iterable[sp.Symbol],
    kinetic: Energy | None = None,
    potential: Energy | None = None,
    *,
    full_force: bool = True,
) -> LagrangeSystem:
    """Build ``M``, ``K``, ``f0`` and the nonlinear force from the energies (Eq. 6, 15).

    Parameters
    ----------
    coordinates, velocities : sequences of Symbol
        Generalized coordinates ``q`` and their velocities ``q_dot`` (same length).
    kinetic : Energy, optional
        ``T``, quadratic in the velocities and free of the coordinates (checked).
    potential : Energy, optional
        ``V`` (elastic energy; a co-energy enters with a minus sign).
    full_force : bool
        Also return the full ``-dV/dq`` (integrals evaluated), default True.

    Returns
    -------
    LagrangeSystem

    Raises
    ------
    DerivationError
        If ``T`` depends on ``q`` or is not quadratic in ``q_dot``, or an integral cannot be done.
    """
    q = _check_symbols(coordinates, "coordinates")
    qd = _check_symbols(velocities, "velocities")
    if len(q) != len(qd):
        raise DerivationError(f"{len(q)} coordinates but {len(qd)} velocities: must be equal")
    mass = stiffness = f0 = force = None
    if kinetic is not None:
        for item in list(kinetic.integrals) + [sp.Integral(p, sp.Dummy()) for p in kinetic.points]:
            dens = item.density if isinstance(item, EnergyIntegral) else item.function
            if dens.has(*q):
                raise DerivationError("kinetic energy depends on the coordinates: the mass matrix would not be constant")
            poly = sp.Poly(sp.expand(dens), *qd) if dens != 0 else None
            if poly is not None and any(sum(m) != 2 for m in poly.monoms()):
                raise DerivationError("kinetic energy is not a quadratic form in the velocities")
        mass = _hessian(kinetic, qd)
    if potential is not None:
        at_zero = {s: 0 for s in q}
        stiffness = _hessian(potential, q).xreplace(at_zero)
        grad = [sp.Add(*potential.map(lambda e, a=s: -sp.diff(e, a))) for s in q]
        f0 = sp.Matrix([sp.expand(g.xreplace(at_zero)) for g in grad])
        if full_force:
            force = sp.Matrix(grad)
    return LagrangeSystem(q, qd, mass, stiffness, f0, force)
