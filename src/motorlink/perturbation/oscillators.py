"""Weakly nonlinear oscillators: the input of the multiple-scales engine.

The engine treats N coupled oscillators in the form of the paper's modal equations,
Eq. (36),

    eta_r'' + omega_r**2 eta_r = H_r(t) + eps f_r(eta, eta', t) + eps**2 g_r(eta, eta', t),

where ``H_r`` is hard (O(1)) forcing, and ``f_r``, ``g_r`` are polynomials in the
coordinates and velocities whose coefficients are constants or products of
``cos``/``sin`` of any excitation frequencies (parametric terms, parametric-quadratic
terms ``eta^T K eta cos(Omega0 t)``, modal damping, non-symmetric linear coupling).

:class:`WeaklyNonlinearSystem` holds the equations (built from an oscillator file, from
SymPy equations or from modal coefficient arrays with :meth:`WeaklyNonlinearSystem.from_modal`);
:meth:`WeaklyNonlinearSystem.ordered` applies a resonance case (detuning relations) and
orders the terms (:mod:`.ordering`), handing an :class:`OrderedSystem` to
:mod:`motorlink.perturbation.mms`. The exact-number and frequency-form helpers live in
:mod:`.exact_forms`; both are re-exported here.

Ordering rules (automatic): the O(1) part must be ``eta_r'' + omega_r**2 eta_r`` plus
forcing that depends on time only; a forcing harmonic whose fast frequency equals
``omega_r`` once the detuning relations are substituted is ordered soft (moved to
O(eps) as ``eps*(F/eps)``), the others stay hard and give a particular solution.
Frequencies, stiffnesses and relations are first made exact (:func:`exact_numbers`: float
literals such as ``1.0*omega**2`` or ``Omega = 1.3 + eps*sigma`` become ``omega**2`` and
``13/10``), because resonance is decided by the form of the frequency; a hard forcing term
whose frequency equals ``omega_r`` in value but not in form (:func:`equal_in_value`) raises
:class:`~motorlink.errors.UnsupportedTermError` instead of being lost.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np
import sympy as sp

from ..equations import (
    TIME,
    OscillatorFile,
    load_oscillator_file,
    parse_relation,
)
from ..errors import DesignError, UnsupportedTermError
from .exact_forms import (  # noqa: F401  (re-exported: the engine's modules and tests import them from here)
    _numeric_harmonics,
    _text_expr,
    equal_in_value,
    exact_numbers,
    fresh_name,
    to_exact,
)
from .ordering import OrderedSystem, order_system

__all__ = ["WeaklyNonlinearSystem", "OrderedSystem", "to_exact", "exact_numbers", "equal_in_value", "fresh_name"]


class _ModalArrays:
    """The coefficient arrays of :meth:`WeaklyNonlinearSystem.from_modal`, checked and made SymPy.

    Every shape error names the argument and the expected shape ``(n,)``, ``(n, n)`` ...
    """

    def __init__(self, n: int):
        self.n = n

    @staticmethod
    def num(z: Any) -> sp.Expr:
        """A coefficient: SymPy unchanged, an integer as Integer, else a Float."""
        return z if isinstance(z, sp.Basic) else (sp.Float(float(z)) if not float(z).is_integer() else sp.Integer(int(z)))

    def vec(self, arr: Any, what: str) -> sp.Matrix:
        """A vector of ``n`` coefficients."""
        n = self.n
        arr = np.asarray(arr, dtype=object).ravel()
        if arr.shape != (n,):
            raise DesignError(f"from_modal: {what} has shape {arr.shape}, expected ({n},)")
        return sp.Matrix([self.num(z) for z in arr])

    def mat(self, arr: Any, what: str) -> sp.Matrix:
        """An ``n x n`` coefficient matrix."""
        n = self.n
        arr = np.asarray(arr, dtype=object)
        if arr.shape != (n, n):
            raise DesignError(f"from_modal: {what} has shape {arr.shape}, expected ({n}, {n})")
        return sp.Matrix(n, n, [self.num(z) for z in arr.ravel()])

    @staticmethod
    def freq(f: Any, what: str) -> sp.Expr:
        """A frequency: number (exact), symbol, name or expression text."""
        if isinstance(f, str):
            f = _text_expr(f, f"from_modal: {what} frequency")
        if isinstance(f, sp.Basic):
            # one symbol per name: every frequency symbol is real (as in the relations)
            return f.xreplace({z: sp.Symbol(z.name, real=True) for z in f.free_symbols})
        return to_exact(f)

    def harm(self, kind: str, f: Any, what: str) -> sp.Expr:
        """``cos`` or ``sin`` of ``f t``."""
        if kind not in ("cos", "sin"):
            raise DesignError(f"from_modal: {what} kind = {kind!r}; allowed are 'cos' and 'sin'")
        return (sp.cos if kind == "cos" else sp.sin)(self.freq(f, what) * TIME)

    def terms(self, x: sp.Matrix, v: sp.Matrix, *, damping, forcing, soft_forcing, linear, linear_parametric,
              quadratic, quadratic_parametric, cubic) -> tuple[sp.Matrix, sp.Matrix]:
        """The hard (O(1)) forcing and the weak (O(eps)) right-hand side of every mode."""
        n, t = self.n, TIME
        vec, mat, freq, harm, num = self.vec, self.mat, self.freq, self.harm, self.num
        hard = sp.zeros(n, 1)
        for j, (amp, f, ph) in enumerate(forcing):
            hard += vec(amp, f"forcing[{j}] amplitude") * sp.cos(freq(f, "forcing") * t + to_exact(ph))
        weak = sp.zeros(n, 1)
        for j, (amp, f, ph) in enumerate(soft_forcing):
            weak += vec(amp, f"soft_forcing[{j}] amplitude") * sp.cos(freq(f, "soft_forcing") * t + to_exact(ph))
        if damping is not None:
            c = vec(damping, "damping")
            weak -= sp.Matrix([c[i] * v[i] for i in range(n)])
        for j, L in enumerate(linear):
            weak += mat(L, f"linear[{j}]") * x
        for j, (K, f, kind) in enumerate(linear_parametric):
            weak += mat(K, f"linear_parametric[{j}]") * x * harm(kind, f, f"linear_parametric[{j}]")
        for j, (b, K) in enumerate(quadratic):
            q = (x.T * mat(K, f"quadratic[{j}] K") * x)[0, 0]
            weak += vec(b, f"quadratic[{j}] b") * q
        for j, (b, K, f, kind) in enumerate(quadratic_parametric):
            q = (x.T * mat(K, f"quadratic_parametric[{j}] K") * x)[0, 0]
            weak += vec(b, f"quadratic_parametric[{j}] b") * q * harm(kind, f, f"quadratic_parametric[{j}]")
        if cubic is not None:
            C = np.asarray(cubic, dtype=object)
            if C.shape != (n, n, n, n):
                raise DesignError(f"from_modal: cubic has shape {C.shape}, expected ({n}, {n}, {n}, {n})")
            for r in range(n):
                weak[r] += sum(num(C[r, j, k, l]) * x[j] * x[k] * x[l]
                               for j in range(n) for k in range(n) for l in range(n) if C[r, j, k, l] != 0)
        return hard, weak


@dataclass(frozen=True)
class WeaklyNonlinearSystem:
    """N weakly nonlinear oscillators (the paper's Eq. (36) form, or any other).

    Attributes
    ----------
    coordinates : tuple of str
        Names of the coordinates.
    equations : tuple of sympy.Expr
        ``expr = 0`` in the symbols ``x`` (named like the coordinates), ``<c>_dot``,
        ``<c>_ddot`` and ``t``.
    eps : Symbol
        The bookkeeping (small) parameter.
    parameters : dict
        Symbol -> numerical value, used when results are evaluated (may be incomplete).
    detunings : tuple of str
        The default resonance case (relations like ``"Omega = w0 + eps*sigma"``).
    source : object
        What the system was built from (file path, "equations", "modal").
    """

    coordinates: tuple[str, ...]
    equations: tuple[sp.Expr, ...]
    eps: sp.Symbol
    parameters: dict[sp.Symbol, float] = field(default_factory=dict)
    detunings: tuple[str, ...] = ()
    source: Any = None

    def __post_init__(self) -> None:
        if len(self.equations) != len(self.coordinates) or not self.coordinates:
            raise DesignError(
                f"WeaklyNonlinearSystem: {len(self.equations)} equations for coordinates "
                f"{list(self.coordinates)}; need one equation per coordinate (at least one)"
            )
        if not isinstance(self.eps, sp.Symbol):
            raise DesignError(f"eps = {self.eps!r} must be a SymPy Symbol")

    # --------------------------------------------------------------- symbols
    @property
    def x(self) -> tuple[sp.Symbol, ...]:
        """The coordinates as real SymPy symbols."""
        return tuple(sp.Symbol(c, real=True) for c in self.coordinates)

    @property
    def v(self) -> tuple[sp.Symbol, ...]:
        """The velocities as real SymPy symbols (``<coordinate>_dot``)."""
        return tuple(sp.Symbol(c + "_dot", real=True) for c in self.coordinates)

    @property
    def acc(self) -> tuple[sp.Symbol, ...]:
        """The accelerations as real SymPy symbols (``<coordinate>_ddot``)."""
        return tuple(sp.Symbol(c + "_ddot", real=True) for c in self.coordinates)

    # ---------------------------------------------------------- constructors
    @classmethod
    def from_file(cls, source: str | Path | OscillatorFile, *, eps: str = "eps") -> "WeaklyNonlinearSystem":
        """Build from an oscillator file (path or :class:`~motorlink.equations.OscillatorFile`)."""
        f = source if isinstance(source, OscillatorFile) else load_oscillator_file(source)
        _, _, _, exprs = f.state_equations()
        eps_sym = sp.Symbol(eps, real=True)
        if not any(e.has(eps_sym) for e in exprs):
            raise DesignError(
                f"{f.source or 'oscillator file'}: no equation contains the small parameter {eps!r}; "
                f"mark the weak terms with it, e.g. u'' + w0**2*u + {eps}*alpha*u**3 = 0"
            )
        return cls(
            coordinates=tuple(f.coordinates),
            equations=tuple(exprs),
            eps=eps_sym,
            parameters=f.symbol_values(),
            detunings=tuple(f.detunings()),
            source=f.source or "text",
        )

    @classmethod
    def from_equations(
        cls,
        equations: Sequence[sp.Expr | sp.Eq],
        coordinates: Sequence[sp.Expr | str],
        *,
        eps: sp.Symbol | str = "eps",
        parameters: dict[Any, float] | None = None,
        detunings: Sequence[str] = (),
    ) -> "WeaklyNonlinearSystem":
        """Build from SymPy equations written with functions of time.

        Parameters
        ----------
        equations : list of Expr or Eq
            In ``u(t)``, ``u(t).diff(t)``, ``u(t).diff(t, 2)`` and ``t`` =
            :data:`motorlink.equations.TIME` (any symbol named ``t`` is accepted).
        coordinates : list of ``u(t)`` applied functions or names.
        eps : the small parameter.
        parameters : dict, optional
            Values (keys: symbols or names) used when results are evaluated.
        detunings : default resonance relations.
        """
        names = [c if isinstance(c, str) else c.func.__name__ for c in coordinates]
        eps_sym = sp.Symbol(eps, real=True) if isinstance(eps, str) else sp.Symbol(eps.name, real=True)
        out = []
        for k, eq in enumerate(equations):
            if isinstance(eq, str):
                raise DesignError(f"from_equations: equation {k} is text {eq[:60]!r}; give SymPy expressions "
                                  "(text is read only from oscillator files, by the restricted parser)")
            e = eq.lhs - eq.rhs if isinstance(eq, sp.Eq) else sp.sympify(eq)
            # unify symbols: every free symbol becomes a real symbol of the same name
            e = e.xreplace({s: sp.Symbol(s.name, real=True) for s in e.free_symbols})
            rep: dict[Any, Any] = {}
            for d in e.atoms(sp.Derivative):
                f = d.expr
                if not (isinstance(f, sp.core.function.AppliedUndef) and f.func.__name__ in names):
                    raise UnsupportedTermError(f"equation {k}: derivative {d} is not of a coordinate {names}")
                order = sum(c for _, c in d.variable_count)
                n = f.func.__name__
                if order == 1:
                    rep[d] = sp.Symbol(n + "_dot", real=True)
                elif order == 2:
                    rep[d] = sp.Symbol(n + "_ddot", real=True)
                else:
                    raise UnsupportedTermError(f"equation {k}: derivative {d} of order {order} (at most 2)")
            e = e.xreplace(rep)
            fun = {f: sp.Symbol(f.func.__name__, real=True) for f in e.atoms(sp.core.function.AppliedUndef)
                   if f.func.__name__ in names}
            e = e.xreplace(fun)
            out.append(e)
        params = {(sp.Symbol(k, real=True) if isinstance(k, str) else sp.Symbol(k.name, real=True)): float(v)
                  for k, v in (parameters or {}).items()}
        return cls(tuple(names), tuple(out), eps_sym, params, tuple(detunings), "equations")

    @classmethod
    def from_modal(
        cls,
        omegas: Sequence[float | sp.Expr],
        damping: Sequence[float | sp.Expr] | None = None,
        *,
        forcing: Iterable[tuple[Any, Any, Any]] = (),
        soft_forcing: Iterable[tuple[Any, Any, Any]] = (),
        linear: Iterable[Any] = (),
        linear_parametric: Iterable[tuple[Any, Any, str]] = (),
        quadratic: Iterable[tuple[Any, Any]] = (),
        quadratic_parametric: Iterable[tuple[Any, Any, Any, str]] = (),
        cubic: Any = None,
        eps: str = "eps",
        parameters: dict[Any, float] | None = None,
        names: Sequence[str] | None = None,
        detunings: Sequence[str] = (),
    ) -> "WeaklyNonlinearSystem":
        """Build from modal coefficient arrays (the paper's Eq. (36)).

        The equations are, every term entering the right-hand side as given,

        ``eta'' + diag(omega**2) eta = sum_f a_f cos(Omega_f t + phi_f)
        + eps [ -c * eta' + L eta + sum (K eta) cos|sin(Omega t) + sum b (eta^T K eta)
        + sum b (eta^T K eta) cos|sin(Omega t) + sum_jkl C[r,j,k,l] eta_j eta_k eta_l
        + sum_f a_f cos(Omega_f t + phi_f) (soft) ]``.

        Parameters
        ----------
        omegas : array (N,)
            Linear natural frequencies (rad/s or any consistent unit).
        damping : array (N,), optional
            Modal damping coefficients ``c_r`` of the term ``-eps c_r eta_r'`` (the paper's
            ``C0 = diag(2 xi_r omega_r)``).
        forcing : list of (amplitude_vector, frequency, phase)
            Hard (O(1)) forcing ``a cos(Omega t + phi)``; ``frequency`` is a number, a symbol,
            a name or an expression (``"10*Omega1"``: the paper's ``F_Dk`` at ``k Omega1``);
            the engine moves a resonant one to O(eps).
        soft_forcing : like ``forcing`` but at O(eps).
        linear : list of (N, N) arrays ``L`` (non-symmetric coupling allowed), term ``eps L eta``.
        linear_parametric : list of (K, frequency, "cos"|"sin"), term ``eps (K eta) cos(Omega t)``.
        quadratic : list of (b, K), term ``eps b (eta^T K eta)``.
        quadratic_parametric : list of (b, K, frequency, "cos"|"sin"), as in Eq. (36).
        cubic : array (N, N, N, N), optional, term ``eps sum C[r,j,k,l] eta_j eta_k eta_l``.
        eps : name of the small parameter.
        parameters : dict, optional
            Values of symbolic frequencies/coefficients (keys: names or symbols).
        names : coordinate names (default ``eta1 ... etaN``).
        detunings : default resonance relations.
        """
        om = [to_exact(_text_expr(w, "from_modal: omegas") if isinstance(w, str) else w)
              for w in np.atleast_1d(np.asarray(omegas, dtype=object)).ravel()]
        # symbolic frequencies: one real symbol per name (as in parameters and relations)
        om = [w.xreplace({z: sp.Symbol(z.name, real=True) for z in w.free_symbols}) for w in om]
        n = len(om)
        if n == 0:
            raise DesignError("from_modal: omegas is empty; give at least one natural frequency")
        for i, w in enumerate(om):
            if w.is_number and not (float(w) > 0):
                raise DesignError(f"from_modal: omegas[{i}] = {w} must be positive")
        names = list(names) if names is not None else [f"eta{i + 1}" for i in range(n)]
        if len(names) != n:
            raise DesignError(f"from_modal: names has {len(names)} entries for {n} modes")
        x = sp.Matrix([sp.Symbol(c, real=True) for c in names])
        v = sp.Matrix([sp.Symbol(c + "_dot", real=True) for c in names])
        a = sp.Matrix([sp.Symbol(c + "_ddot", real=True) for c in names])
        e = sp.Symbol(eps, real=True)

        arrays = _ModalArrays(n)
        hard, weak = arrays.terms(x, v, damping=damping, forcing=forcing, soft_forcing=soft_forcing, linear=linear,
                                  linear_parametric=linear_parametric, quadratic=quadratic,
                                  quadratic_parametric=quadratic_parametric, cubic=cubic)
        eqs = tuple(sp.expand(a[r] + om[r] ** 2 * x[r] - hard[r] - e * weak[r]) for r in range(n))
        params = {(sp.Symbol(k, real=True) if isinstance(k, str) else sp.Symbol(k.name, real=True)): float(val)
                  for k, val in (parameters or {}).items()}
        params.setdefault(e, 1.0)
        return cls(tuple(names), eqs, e, params, tuple(detunings), "modal")

    # ---------------------------------------------------------------- ordering
    # ---------------------------------------------------------------- ordering
    def relations(self, case: Any = None) -> list[tuple[sp.Symbol, sp.Expr]]:
        """Parse a resonance case: None (the default), a relation string, a list of them, or
        a :class:`~motorlink.perturbation.cases.ResonanceCase`."""
        if case is None:
            case = list(self.detunings)
        if hasattr(case, "relations") and not isinstance(case, (str, list, tuple)):
            case = list(case.relations)
        if isinstance(case, str):
            case = [c for c in case.replace(";", ",").split(",") if c.strip()] if ";" in case or "," in case else [case]
        out = []
        names = {s.name for s in self.parameters}
        for i, rel in enumerate(case):
            if isinstance(rel, tuple) and len(rel) == 2 and isinstance(rel[0], sp.Symbol):
                rhs = _text_expr(rel[1], f"case[{i}]") if isinstance(rel[1], str) else sp.sympify(rel[1])
                out.append((sp.Symbol(rel[0].name, real=True),
                            rhs.xreplace({s: sp.Symbol(s.name, real=True) for s in rhs.free_symbols})))
            else:
                out.append(parse_relation(str(rel), key=f"case[{i}]", names=names))
        lhs = [s for s, _ in out]
        if len(set(lhs)) != len(lhs):
            raise DesignError(f"resonance case {case!r}: a symbol is defined twice")
        return out


    def ordered(self, case: Any = None) -> OrderedSystem:
        """Apply the resonance case and order the terms (see :mod:`.ordering`)."""
        return order_system(self, case)

    @property
    def n_dof(self) -> int:
        """Number of coordinates."""
        return len(self.coordinates)

    def summary(self) -> str:
        """A readable summary."""
        lines = [f"WeaklyNonlinearSystem ({self.n_dof} oscillator(s): {', '.join(self.coordinates)}; "
                 f"small parameter {self.eps}; from {self.source})"]
        for c, e in zip(self.coordinates, self.equations):
            lines.append(f"  {c}: {sp.sstr(e)} = 0")
        if self.detunings:
            lines.append("  default case: " + "; ".join(self.detunings))
        return "\n".join(lines)

    __str__ = summary

