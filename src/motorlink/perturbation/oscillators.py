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
orders the terms, handing an :class:`OrderedSystem` to :mod:`motorlink.perturbation.mms`.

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
    check_relation_names,
    load_oscillator_file,
    parse_relation,
    resolve_relations,
)
from ..errors import DesignError, UnsupportedTermError
from ..expression_parser import expression_names, parse_expression

__all__ = ["WeaklyNonlinearSystem", "OrderedSystem", "to_exact", "exact_numbers", "equal_in_value", "fresh_name"]


def _text_expr(text: str, key: str) -> sp.Expr:
    """An expression given as text to the Python API, read by the restricted parser (every name
    a real symbol); nothing is evaluated."""
    names = {n: sp.Symbol(n, real=True) for n in expression_names(text)
             if not (n.startswith("__") or n.endswith("__"))}
    return parse_expression(text, key=key, names=names)


def fresh_name(base: str, taken: set[str]) -> str:
    """``base``, or ``base_``, ``base__`` ... : the first not in ``taken`` (which is updated).

    The engine's own symbols (amplitudes ``a``, phases ``gamma``, Cartesian ``p``, ``q``,
    slow time ``T1``, exponentials ``W0``, ``E0`` ...) take names that no user name has, so that
    every identifier a user writes keeps its meaning (issue 10, defect 1) and printed results are
    unambiguous.
    """
    name = base
    while name in taken:
        name += "_"
    taken.add(name)
    return name


def to_exact(x: Any) -> sp.Expr:
    """A float as a short exact rational (``3.7 -> 37/10``); SymPy input unchanged.

    Frequencies must be exact so that resonance (``Omega0 - omega1 == omega2``) is decided
    exactly, not to rounding.
    """
    if isinstance(x, sp.Basic):
        return x
    if isinstance(x, (int, np.integer)):
        return sp.Integer(int(x))
    xf = float(x)
    if not np.isfinite(xf):
        raise DesignError(f"value {x!r} must be finite")
    # the decimal of 15 significant digits (SymPy's Float precision) when it names the same double
    # to a few ulps (0.7**2 = 0.48999999999999994 -> 49/100), else the shortest round-trip decimal;
    # read as an exact rational (sp.Rational of the text: nsimplify was 3000x slower)
    s15 = f"{xf:.15g}"
    if abs(float(s15) - xf) <= 4 * np.spacing(abs(xf)):
        return sp.Rational(s15)
    return sp.Rational(repr(xf))


def exact_numbers(expr: Any) -> sp.Expr:
    """``expr`` with every Float replaced by its short exact rational (:func:`to_exact`).

    Applied to frequencies, stiffnesses and resonance relations: ``1.0*omega**2`` becomes
    ``omega**2`` and ``1.3`` becomes ``13/10``, so that a frequency written with float literals
    is the same SymPy object as the natural frequency it resonates with (``Float(1.0)`` and
    ``Integer(1)`` are different dictionary keys in SymPy >= 1.13).
    """
    expr = sp.sympify(expr)
    floats = expr.atoms(sp.Float)
    if not floats:
        return expr
    return expr.xreplace({f: to_exact(float(f)) for f in floats})


def _numeric_harmonics(expr: sp.Expr, fast: dict, slow: dict, eps: sp.Symbol) -> sp.Expr | None:
    """``expr`` (numeric coefficients times products of fast ``W`` and slow ``E`` exponential
    symbols) as the real sum ``sum_th A cos(t*th) + B sin(t*th)``; symbolic coefficients in
    conjugate pairs through :func:`_symbolic_harmonics`; None when it is of neither form (an
    imaginary remainder, ...): then ``simplify`` writes it.

    ``c exp(i th t) + conj(c) exp(-i th t) = 2 Re(c) cos(th t) - 2 Im(c) sin(th t)`` term by term,
    with ``th = nu + eps s`` of ``W = exp(i nu t)``, ``E = exp(i s eps t)``: what ``simplify``
    gives for such a sum (a design's hard forcing, exact rationals), without its search.
    """
    freq = {w: nu for nu, w in fast.items()}
    freq.update({e_: eps * s for s, e_ in slow.items()})
    terms = []
    for term in sp.Add.make_args(sp.expand(expr)):
        coef, theta = sp.Integer(1), sp.Integer(0)
        for base, power in term.as_powers_dict().items():
            if base in freq:
                if not power.is_Integer:
                    return None
                theta += power * freq[base]
            else:
                coef *= base ** power
        terms.append((coef, sp.expand(theta)))
    if not all(c.is_number for c, _ in terms):
        return _symbolic_harmonics(terms)
    parts: dict[sp.Expr, list] = {}
    for coef, theta in terms:
        re_, im_ = coef.as_real_imag()
        theta = sp.expand(theta)
        sign = -1 if theta.could_extract_minus_sign() else 1
        theta = sign * theta
        acc = parts.setdefault(theta, [sp.Integer(0), sp.Integer(0), sp.Integer(0), sp.Integer(0)])
        # c e^{i th} = (re cos - im sin) + i (re sin + im cos), with sin(-th) = -sin(th)
        acc[0] += re_
        acc[1] += -sign * im_
        acc[2] += sign * re_
        acc[3] += im_
    out = sp.Integer(0)
    for theta, (cos_re, sin_re, sin_im, cos_im) in parts.items():
        if theta == 0:
            if cos_im != 0:
                return None
            out += cos_re
            continue
        if sin_im != 0 or cos_im != 0:
            return None  # not real
        arg = sp.Mul(TIME, theta)
        out += cos_re * sp.cos(arg) + sin_re * sp.sin(arg)
    return out


def _symbolic_harmonics(terms: list) -> sp.Expr | None:
    """``[(coefficient, th), ...]`` in conjugate pairs ``R exp(i phi) e^{i th t} + R exp(-i phi)
    e^{-i th t}`` (``R``, ``phi`` real symbolic) as ``sum 2 R cos(th t + phi)``, the text
    ``simplify`` gives for them (a symbolic forcing ``F cos(k Omega1 t + phi)``); None otherwise."""
    if len(terms) % 2:
        return None
    by_theta: dict[sp.Expr, dict[int, tuple]] = {}
    for coef, theta in terms:
        if theta == 0:
            return None
        sign = -1 if theta.could_extract_minus_sign() else 1
        exps = [f for f in sp.Mul.make_args(coef) if isinstance(f, sp.exp)]
        if len(exps) != 1:
            return None
        phase = sp.expand(exps[0].args[0] / sp.I)
        rest = sp.Mul(*[f for f in sp.Mul.make_args(coef) if f is not exps[0]])
        if not (phase.is_real and rest.is_real) or rest.has(sp.I) or phase.has(sp.I):
            return None
        slot = by_theta.setdefault(sign * theta, {})
        if sign in slot:
            return None
        slot[sign] = (rest, sign * phase)
    out = sp.Integer(0)
    for theta, slot in by_theta.items():
        if len(slot) != 2 or slot[1] != slot[-1]:
            return None
        rest, phase = slot[1]
        out += 2 * rest * sp.cos(sp.expand(TIME * theta) + phase)
    return out


def _canonical(nu: sp.Expr) -> sp.Expr:
    """Canonical form of a frequency: exact numbers, powers denested, expanded."""
    nu = exact_numbers(nu)
    if any(not p.exp.is_Integer for p in nu.atoms(sp.Pow)) or nu.has(sp.Abs):
        nu = sp.powdenest(nu, force=True)
    return sp.expand(nu)


def _is_monomial(m: sp.Expr) -> bool:
    """A product of integer powers of symbols (or 1)."""
    return all(f.is_Symbol or (f.is_Pow and f.base.is_Symbol and f.exp.is_Integer) or f == 1
               for f in sp.Mul.make_args(m))


_PROBE = ((0.7316, 1.2741, 0.9137, 1.6623, 0.5519, 1.1093, 1.4471, 0.8358),
          (1.3871, 0.6129, 1.7302, 0.8817, 1.2269, 0.6633, 0.9911, 1.5207))


def equal_in_value(nu: sp.Expr, w: sp.Expr, rtol: float = 1e-9, values: dict | None = None) -> bool:
    """Whether two frequencies are equal in value (to ``rtol``), whatever their form.

    Pure numbers are compared numerically; symbolic ones at two sets of positive probe values
    of their symbols (frequencies and parameters are positive) and, with ``values`` (the
    parameter values), also at those values: ``1`` and ``sqrt(k)`` are equal at ``k = 1``.
    Used by the guards that refuse a term whose frequency equals ``omega_r`` in value but not
    in form: such a term would be neither secular (dictionary lookup by form) nor a valid
    particular solution (small divisor).
    """
    w = sp.sympify(w)
    d = sp.expand(sp.sympify(nu) - w)
    if d == 0:
        return True
    if values and not d.is_number:
        dv, wv = d.xreplace(values), w.xreplace(values)
        if not (dv.free_symbols or wv.free_symbols):
            try:
                if abs(complex(sp.N(dv))) <= rtol * (1.0 + abs(complex(sp.N(wv)))):
                    return True
            except (TypeError, ValueError):
                pass
    if d.is_number:  # fast path: pure numbers
        try:
            dv, wv = complex(d), complex(w) if w.is_number else 1.0
        except (TypeError, ValueError):
            return False
        return abs(dv) <= rtol * (1.0 + abs(wv))
    cd = d.as_coefficients_dict()
    if all(_is_monomial(m) for m in cd):  # fast path: distinct monomials, numeric coefficients
        scale = 1.0 + max((abs(complex(c)) for c in w.as_coefficients_dict().values()), default=0.0)
        return all(abs(complex(c)) <= rtol * scale for c in cd.values())
    syms = sorted(d.free_symbols | w.free_symbols, key=lambda z: z.name)
    probes = [{}] if not syms else [
        {z: p[i % len(p)] * (1 + 0.013 * (i // len(p))) for i, z in enumerate(syms)} for p in _PROBE]
    for vals in probes:
        try:
            dv = complex(sp.N(d.xreplace(vals)))
            wv = complex(sp.N(w.xreplace(vals)))
        except (TypeError, ValueError):
            return False
        if not abs(dv) <= rtol * (1.0 + abs(wv)):
            return False
    return True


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
        t = TIME

        def num(z):
            return z if isinstance(z, sp.Basic) else (sp.Float(float(z)) if not float(z).is_integer() else sp.Integer(int(z)))

        def vec(arr, what):
            arr = np.asarray(arr, dtype=object).ravel()
            if arr.shape != (n,):
                raise DesignError(f"from_modal: {what} has shape {arr.shape}, expected ({n},)")
            return sp.Matrix([num(z) for z in arr])

        def mat(arr, what):
            arr = np.asarray(arr, dtype=object)
            if arr.shape != (n, n):
                raise DesignError(f"from_modal: {what} has shape {arr.shape}, expected ({n}, {n})")
            return sp.Matrix(n, n, [num(z) for z in arr.ravel()])

        def freq(f, what):
            if isinstance(f, str):
                f = _text_expr(f, f"from_modal: {what} frequency")
            if isinstance(f, sp.Basic):
                # one symbol per name: every frequency symbol is real (as in the relations)
                return f.xreplace({z: sp.Symbol(z.name, real=True) for z in f.free_symbols})
            return to_exact(f)

        def harm(kind, f, what):
            if kind not in ("cos", "sin"):
                raise DesignError(f"from_modal: {what} kind = {kind!r}; allowed are 'cos' and 'sin'")
            return (sp.cos if kind == "cos" else sp.sin)(freq(f, what) * t)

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
        eqs = tuple(sp.expand(a[r] + om[r] ** 2 * x[r] - hard[r] - e * weak[r]) for r in range(n))
        params = {(sp.Symbol(k, real=True) if isinstance(k, str) else sp.Symbol(k.name, real=True)): float(val)
                  for k, val in (parameters or {}).items()}
        params.setdefault(e, 1.0)
        return cls(tuple(names), eqs, e, params, tuple(detunings), "modal")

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
        """Apply the resonance case and order the terms (see the module docstring)."""
        # exact numbers in the relations: "Omega = 1.0 + eps*sigma" resonates with omega = 1;
        # relations that use other relations are substituted recursively (cycles refused)
        eps = self.eps
        rels = resolve_relations([(s_, sp.expand(exact_numbers(e_))) for s_, e_ in self.relations(case)],
                                 key=f"resonance case {case!r}" if case is not None else "resonance")
        rep = {s: e for s, e in rels}
        eq_syms = set().union(*(eq.free_symbols for eq in self.equations))
        known = {z.name for z in self.parameters} | {s.name for s in rep} | {z.name for z in eq_syms}
        check_relation_names(rels, eps, known)
        detunings = []
        for s, e in rels:
            for d in sorted(e.free_symbols, key=lambda z: z.name):
                if d not in self.parameters and d != eps and d not in rep and d not in detunings:
                    detunings.append(d)
        x, v, acc = self.x, self.v, self.acc
        states = list(x) + list(v)
        taken = {z.name for z in eq_syms} | {z.name for z in self.parameters} | set(self.coordinates)
        taken |= {n for s, e in rels for n in [s.name] + [z.name for z in e.free_symbols]}
        taken |= {"t", str(eps)}
        user_names = frozenset(taken)
        # exact rationals everywhere (floats would leave 1e-8 where the algebra gives 0: issue 10, defect 5)
        eqs = [sp.expand(exact_numbers(eq.xreplace(rep))) for eq in self.equations]
        # trig functions of time -> fast (W) and slow (E) exponential symbols
        fast: dict[sp.Expr, sp.Symbol] = {}
        slow: dict[sp.Expr, sp.Symbol] = {}

        def wsym(nu):
            nu = sp.expand(nu)
            if nu.could_extract_minus_sign():
                return 1 / wsym(-nu)
            if nu == 0:
                return sp.Integer(1)
            if nu not in fast:
                fast[nu] = sp.Symbol(fresh_name(f"W{len(fast)}", taken), positive=True)
            return fast[nu]

        def esym(s):
            s = sp.expand(s)
            if s == 0:
                return sp.Integer(1)
            if s.could_extract_minus_sign():
                return 1 / esym(-s)
            if s not in slow:
                slow[s] = sp.Symbol(fresh_name(f"E{len(slow)}", taken), positive=True)
            return slow[s]

        def trig_rep(expr, k):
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
                if pa.degree() > 1 or any(c.has(*states) for c in pa.all_coeffs()):
                    raise UnsupportedTermError(
                        f"equation of {self.coordinates[k]!r}: {f} has an argument not linear in t")
                a = _canonical(pa.coeff_monomial(TIME))  # exact frequency (floats -> rationals)
                b = pa.coeff_monomial(1)
                a0 = sp.expand(a.subs(eps, 0))
                s = sp.expand(sp.cancel((a - a0) / eps))
                if s.has(eps) and sp.limit(s, eps, 0) is sp.oo:
                    raise UnsupportedTermError(f"{f}: frequency is singular in eps")
                P = wsym(a0) * esym(s) * sp.exp(sp.I * b)
                if isinstance(f, sp.cos):
                    reps[f] = (P + 1 / P) / 2
                else:
                    reps[f] = (P - 1 / P) / (2 * sp.I)
            return expr.xreplace(reps)

        eqs = [sp.expand(trig_rep(e, k)) for k, e in enumerate(eqs)]
        for k, e in enumerate(eqs):
            if e.has(TIME):
                bad = [t_ for t_ in sp.Add.make_args(e) if t_.has(TIME)]
                raise UnsupportedTermError(
                    f"equation of {self.coordinates[k]!r}: term {bad[0]} depends on t in a way the engine cannot "
                    "treat (only products of cos/sin(Omega*t + phase))")
            for fn in e.atoms(sp.core.function.AppliedUndef):
                raise UnsupportedTermError(f"equation of {self.coordinates[k]!r}: unknown function {fn}")
        # solve for the accelerations
        try:
            M, b = sp.linear_eq_to_matrix(eqs, list(acc))
        except ValueError as exc:  # SymPy's NonlinearError
            raise UnsupportedTermError(f"equations are not linear in the accelerations: {exc}") from exc
        if any(M[i, j].has(*states) for i in range(self.n_dof) for j in range(self.n_dof)):
            raise UnsupportedTermError("the inertia terms depend on the coordinates (not supported)")
        M0 = M.subs(eps, 0)
        for i in range(self.n_dof):
            for j in range(self.n_dof):
                if i != j and sp.simplify(M0[i, j]) != 0:
                    raise UnsupportedTermError(
                        f"O(1) inertia coupling {M0[i, j]} between {self.coordinates[i]} and {self.coordinates[j]}: "
                        "transform to modal coordinates first (Eq. 35)")
        g = list(M.LUsolve(b)) if M != sp.eye(self.n_dof) else list(b)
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
                    notes.append(f"{self.coordinates[k]}: terms of O(eps**3) and higher neglected")
            else:
                cs = [sp.expand(gk.subs(eps, 0)), sp.expand(sp.diff(gk, eps).subs(eps, 0)),
                      sp.expand(sp.diff(gk, eps, 2).subs(eps, 0) / 2)]
                notes.append(f"{self.coordinates[k]}: expanded in eps to second order (terms of O(eps**3) neglected)")
            orders.append(cs)
        # O(1): eta_r'' = -omega_r**2 eta_r + H_r(t)
        omegas, hard, f1, f2 = [], [], [], []
        wfreq = {w: nu for nu, w in fast.items()}
        values = {k: to_exact(v) for k, v in self.parameters.items() if k not in rep}
        for k, (g0, g1, g2) in enumerate(orders):
            name = self.coordinates[k]
            H = sp.Integer(0)
            stiff = sp.Integer(0)
            for term in sp.Add.make_args(g0):
                if not term.has(*states):
                    H += term
                    continue
                if sp.Poly(term, *states).total_degree() == 1 and term.has(x[k]) and not term.has(*fast.values(), *slow.values()):
                    stiff += term / x[k]
                    continue
                raise UnsupportedTermError(
                    f"equation of {name!r}: O(1) term {-term} (the engine needs {name}'' + omega**2*{name} at O(1), "
                    f"in modal form; mark weak terms with {eps})")
            w2 = _canonical(-stiff)  # 1.0*w0**2 -> w0**2, 1.69 -> 169/100
            if w2 == 0 or (w2.is_number and not (w2 > 0)):
                raise UnsupportedTermError(f"equation of {name!r}: O(1) stiffness omega**2 = {w2} must be positive")
            w = _canonical(sp.powdenest(sp.sqrt(w2), force=True))
            omegas.append(w)
            # reorder resonant hard forcing to O(eps)
            Hkeep, Hmove = sp.Integer(0), sp.Integer(0)
            for term in sp.Add.make_args(sp.expand(H)):
                nu = sum((wfreq[s] * p for s, p in term.as_powers_dict().items() if s in wfreq), sp.Integer(0))
                if sp.expand(nu - w) == 0 or sp.expand(nu + w) == 0:
                    Hmove += term
                elif equal_in_value(nu, w, values=values) or equal_in_value(nu, -w, values=values):
                    at = {z.name: float(values[z]) for z in sorted(w.free_symbols | nu.free_symbols,
                                                                    key=lambda z: z.name) if z in values}
                    raise UnsupportedTermError(
                        f"equation of {name!r}: hard forcing term {sp.sstr(self._trig_back(term, fast, slow))} has "
                        f"frequency {sp.sstr(nu)} equal to omega = {sp.sstr(w)} in value"
                        + (f" at the parameter values {at}" if at else "") + " but not in form; it is "
                        "neither resonant (soft) nor a valid particular solution (zero divisor). Write the "
                        f"frequency in the same form as omega (e.g. through the relation "
                        f"'X = {sp.sstr(w)} + {eps}*sigma'), or the stiffness as a number")
                else:
                    Hkeep += term
            if Hmove != 0:
                notes.append(f"{name}: resonant forcing {sp.sstr(self._trig_back(Hmove, fast, slow))} ordered soft (moved to O(eps))")
            hard.append(Hkeep)
            f1k = g1 + sp.expand(Hmove / eps)
            for j, fk in enumerate((f1k, g2)):
                for term in sp.Add.make_args(sp.expand(fk)):
                    if term.has(*states) and not term.is_polynomial(*states):
                        raise UnsupportedTermError(
                            f"equation of {name!r}: term {self._trig_back(term, fast, slow)} is not polynomial in the "
                            f"coordinates and velocities; the engine cannot treat it")
                    if any(a_.has(*states) for a_ in term.atoms(sp.Function)):
                        raise UnsupportedTermError(
                            f"equation of {name!r}: term {self._trig_back(term, fast, slow)} has a coordinate inside a function")
            f1.append(sp.expand(f1k))
            f2.append(sp.expand(g2))
        return OrderedSystem(
            coordinates=self.coordinates, x=tuple(x), v=tuple(v), omegas=tuple(omegas), hard=tuple(hard),
            f1=tuple(f1), f2=tuple(f2), fast={w: nu for nu, w in fast.items()},
            slow={e_: s for s, e_ in slow.items()}, eps=eps, relations=tuple(rels), detunings=tuple(detunings),
            notes=tuple(notes), values=values, taken=frozenset(taken | user_names),
        )

    def _trig_back(self, expr, fast, slow):
        """A term in fast/slow exponential symbols written back with exp(i*nu*t) (for messages)."""
        harmonics = _numeric_harmonics(expr, fast, slow, self.eps)
        if harmonics is not None:
            return harmonics
        rep = {w: sp.exp(sp.I * nu * TIME) for nu, w in fast.items()}
        rep.update({e_: sp.exp(sp.I * s * self.eps * TIME) for s, e_ in slow.items()})
        try:
            return sp.simplify(sp.sympify(expr).xreplace(rep).rewrite(sp.cos))
        except (ValueError, TypeError, AttributeError, sp.SympifyError):  # pragma: no cover - only used for messages
            return expr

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
