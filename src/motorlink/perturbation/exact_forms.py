"""Exact numbers, frequency forms and harmonic sums: the helpers of the ordering step.

The method of multiple scales (paper Section 3, applied to the modal equations, Eq. (36);
Nayfeh & Mook 1979, Ch. 4-6) decides resonance by the *form* of a frequency: the secular
terms are picked by dictionary key. So every frequency, stiffness and relation is first made
exact (:func:`to_exact`, :func:`exact_numbers`, :func:`_canonical`: ``1.0*omega**2`` becomes
``omega**2``, ``1.3`` becomes ``13/10``), and a term whose frequency equals ``omega_r`` in
value but not in form is found by :func:`equal_in_value` (and refused by the guards).
:func:`_numeric_harmonics` writes a sum of exponentials back as the real cos/sin sum (for
messages), :func:`fresh_name` names the engine's own symbols apart from the user's.

Hands these to :mod:`.ordering` (which orders a :class:`~.oscillators.WeaklyNonlinearSystem`),
:mod:`.secular` and :mod:`.modulation`; :mod:`.oscillators` re-exports the public names.
"""
from __future__ import annotations

from typing import Any

import numpy as np
import sympy as sp

from ..equations import TIME
from ..errors import DesignError
from ..expression_parser import expression_names, parse_expression

__all__ = ["equal_in_value", "exact_numbers", "fresh_name", "to_exact"]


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

