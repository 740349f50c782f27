"""Air-gap eccentricity series and fast symbolic angular averages (Eq. 3-4, 22, 24, 33).

Implements the air-gap magnetic energy N12 of Eq. (4) truncated at a chosen order of the
eccentricity series, integrated over the air gap *symbolically*: every ``cos``/``sin`` whose
argument is linear in the integration angle is rewritten as complex exponentials
``z = exp(i alpha)``, the integrand is expanded as a Laurent polynomial in ``z`` and only the
``z**0`` coefficient (the alpha-independent part) is kept, times ``2 pi``. This is exact for
trigonometric polynomials and takes milliseconds where ``sympy.integrate`` of the expanded
trigonometric product takes tens of seconds.

The same average splits a time-periodic coefficient into its constant, ``cos(Omega0 t)`` and
``sin(Omega0 t)`` parts (Eq. 33). Hands N12 (a function of ``u1, u2``, the crank/rotor angle
``phi1`` and ``t``) to :mod:`motorlink.symbolic.motor_element`.
"""
from __future__ import annotations

import sympy as sp

from ..errors import DerivationError

__all__ = [
    "angular_average",
    "angular_integral",
    "fourier_split",
    "permeance_series",
    "air_gap_integrand",
]


def _linear_in(arg: sp.Expr, angle: sp.Symbol) -> tuple[int, sp.Expr]:
    """Split ``arg = n*angle + rest`` with an integer ``n``; raise if impossible."""
    arg = sp.expand(arg)
    n = arg.coeff(angle, 1)
    rest = sp.expand(arg - n * angle)
    if rest.has(angle) or not (n.is_Integer):
        raise DerivationError(
            f"angular average over {angle}: the argument {arg} is not an integer multiple of {angle} "
            "plus an angle-free phase; only trigonometric polynomials can be averaged exactly"
        )
    return int(n), rest


def _laurent_to_real(coeff: sp.Expr, phase_of: dict[sp.Symbol, tuple[sp.Symbol, sp.Expr]]) -> sp.Expr:
    """Turn a Laurent polynomial in phase placeholders ``E = exp(i r)`` back into cos/sin.

    ``phase_of`` maps each placeholder (and its inverse placeholder) to ``(partner, +r or -r)``.
    The result must be real: pairs of opposite exponent vectors must carry conjugate
    coefficients (checked, DerivationError otherwise).
    """
    gens = list(phase_of)
    if not gens:
        c = sp.expand(coeff)
        im = c.coeff(sp.I)
        if sp.expand(im) != 0:
            raise DerivationError(f"angular average is not real: imaginary part {im}")
        return c
    poly = sp.Poly(sp.expand(coeff), *gens)
    grouped: dict[tuple[int, ...], sp.Expr] = {}
    # net exponent of each independent phase r_k: gens come in (E_k, Einv_k) pairs
    pairs = [g for g in gens if phase_of[g][1] is not None]
    index = {g: k for k, g in enumerate(pairs)}
    for monom, c in poly.terms():
        net = [0] * len(pairs)
        for g, power in zip(gens, monom):
            if power == 0:
                continue
            if g in index:
                net[index[g]] += power
            else:
                net[index[phase_of[g][0]]] -= power
        key = tuple(net)
        grouped[key] = grouped.get(key, sp.S.Zero) + c.as_expr()
    phases = [phase_of[g][1] for g in pairs]
    result = sp.S.Zero
    done: set[tuple[int, ...]] = set()
    for key, c in grouped.items():
        if key in done:
            continue
        neg = tuple(-k for k in key)
        c = sp.expand(c)
        im = sp.expand(c.coeff(sp.I))
        re = sp.expand(c - sp.I * im)
        if all(k == 0 for k in key):
            if im != 0:
                raise DerivationError(f"angular average is not real: imaginary constant part {im}")
            result += re
            done.add(key)
            continue
        partner = sp.expand(grouped.get(neg, sp.S.Zero))
        if sp.expand(partner - (re - sp.I * im)) != 0:
            raise DerivationError("angular average is not real: opposite harmonics are not conjugate")
        angle = sp.Add(*[k * r for k, r in zip(key, phases)])
        result += 2 * (re * sp.cos(angle) - im * sp.sin(angle))
        done.update({key, neg})
    return result


def angular_average(expr: sp.Expr, angle: sp.Symbol) -> sp.Expr:
    """Exact mean ``(1/2pi) * Integral(expr, (angle, 0, 2pi))`` of a trigonometric polynomial.

    Every ``cos(n*angle + r)`` / ``sin(n*angle + r)`` (``n`` integer, ``r`` free of the angle) is
    written with ``z = exp(i*angle)`` and a phase placeholder ``E_r = exp(i*r)``; the expanded
    Laurent polynomial's ``z**0`` coefficient is the mean; placeholders are turned back into
    real ``cos``/``sin`` of the phases.

    Parameters
    ----------
    expr : sympy.Expr
        A polynomial in ``cos``/``sin`` of integer multiples of ``angle`` (plus phases), with
        angle-free coefficients.
    angle : sympy.Symbol
        The integration angle.

    Returns
    -------
    sympy.Expr
        The mean over one period, real, free of ``angle``.

    Raises
    ------
    DerivationError
        If ``expr`` is not such a trigonometric polynomial.
    """
    expr = sp.sympify(expr)
    if not expr.has(angle):
        return expr
    z = sp.Dummy("z")
    zi = sp.Dummy("z_inv")
    phase_symbol: dict[sp.Expr, tuple[sp.Symbol, sp.Symbol]] = {}
    phase_of: dict[sp.Symbol, tuple[sp.Symbol, sp.Expr]] = {}

    def placeholder(rest: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
        if rest == 0:
            return sp.S.One, sp.S.One
        if rest in phase_symbol:
            e, ei = phase_symbol[rest]
            return e, ei
        if -rest in phase_symbol:
            e, ei = phase_symbol[-rest]
            return ei, e
        k = len(phase_symbol)
        e = sp.Symbol(f"_E{k}")
        ei = sp.Symbol(f"_E{k}_inv")
        phase_symbol[rest] = (e, ei)
        phase_of[e] = (ei, rest)
        phase_of[ei] = (e, None)
        return e, ei

    replacements: dict[sp.Expr, sp.Expr] = {}
    for f in expr.atoms(sp.cos, sp.sin):
        if not f.has(angle):
            continue
        n, rest = _linear_in(f.args[0], angle)
        e, ei = placeholder(rest)
        zp = z**n if n >= 0 else zi ** (-n)
        zm = zi**n if n >= 0 else z ** (-n)
        if isinstance(f, sp.cos):
            replacements[f] = (e * zp + ei * zm) / 2
        else:
            replacements[f] = (e * zp - ei * zm) / (2 * sp.I)
    laurent = expr.xreplace(replacements)
    if laurent.has(angle):
        raise DerivationError(
            f"angular average over {angle}: {angle} appears outside cos/sin; the expression is not a "
            "trigonometric polynomial"
        )
    poly = sp.Poly(sp.expand(laurent), z, zi)
    mean = sp.Add(*[c.as_expr() for (a, b), c in poly.terms() if a == b])
    return _laurent_to_real(mean, phase_of)


def angular_integral(expr: sp.Expr, angle: sp.Symbol) -> sp.Expr:
    """Exact ``Integral(expr, (angle, 0, 2*pi))`` of a trigonometric polynomial (see :func:`angular_average`)."""
    return 2 * sp.pi * angular_average(expr, angle)


def fourier_split(expr: sp.Expr, theta: sp.Symbol, harmonic: int = 2) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """Split ``expr(theta) = A + B cos(h theta) + C sin(h theta)`` exactly (Eq. 33).

    The coefficients are Fourier averages ``A = <f>``, ``B = 2<f cos h theta>``,
    ``C = 2<f sin h theta>``; the remainder is verified to vanish.

    Raises
    ------
    DerivationError
        If ``expr`` contains other harmonics of ``theta``.
    """
    a = angular_average(expr, theta)
    b = 2 * angular_average(expr * sp.cos(harmonic * theta), theta)
    c = 2 * angular_average(expr * sp.sin(harmonic * theta), theta)
    rest = expr - a - b * sp.cos(harmonic * theta) - c * sp.sin(harmonic * theta)
    # every Fourier coefficient of the remainder must vanish (exact, via the same average)
    top = max([abs(_linear_in(f.args[0], theta)[0]) for f in sp.sympify(expr).atoms(sp.cos, sp.sin) if f.has(theta)]
              + [harmonic])
    for k in range(top + 1):
        for weight in ((sp.S.One,) if k == 0 else (sp.cos(k * theta), sp.sin(k * theta))):
            coefficient = sp.expand(angular_average(sp.expand(rest * weight), theta))
            if coefficient != 0 and sp.simplify(coefficient) != 0:
                raise DerivationError(
                    f"{expr} has harmonics of {theta} other than 0 and {harmonic} (coefficient {coefficient} "
                    f"of {weight})"
                )
    return sp.expand(a), sp.expand(b), sp.expand(c)


def permeance_series(relative_eccentricity_cos: sp.Expr, order: int) -> sp.Expr:
    """Truncated eccentricity series of the air-gap permeance (Eq. 4).

    ``sum_{m=0}^{order} (eps*cos(alpha-theta))**m``, the expansion of
    ``1/(1 - eps*cos(alpha-theta))`` (the permeance of an eccentric gap, relative to Lambda0).
    """
    if not isinstance(order, int) or order < 0:
        raise DerivationError(f"eccentricity order = {order!r}: must be an integer >= 0")
    return sp.Add(*[relative_eccentricity_cos**m for m in range(order + 1)])


def air_gap_integrand(
    alpha: sp.Symbol,
    u1: sp.Symbol,
    u2: sp.Symbol,
    sigma: sp.Symbol,
    stator_phase: sp.Expr,
    rotor_phase: sp.Expr,
    F1m: sp.Symbol,
    F2m: sp.Symbol,
    order: int,
    mmf_pole_pairs: int = 1,
) -> sp.Expr:
    """The air-gap integrand of Eq. (4) divided by ``R1 L01 Lambda0 / 2``.

    ``sum_m (eps cos(alpha - theta))**m * [F1m cos(stator_phase - P alpha)
    + F2m cos(rotor_phase - P alpha)]**2`` with ``eps cos(alpha - theta) = (u1 cos alpha +
    u2 sin alpha)/sigma`` (Eq. 3: ``eps = e/sigma``, ``e = sqrt(u1**2 + u2**2)``).
    """
    ecos = (u1 * sp.cos(alpha) + u2 * sp.sin(alpha)) / sigma
    P = mmf_pole_pairs
    mmf = F1m * sp.cos(stator_phase - P * alpha) + F2m * sp.cos(rotor_phase - P * alpha)
    return permeance_series(ecos, order) * mmf**2
