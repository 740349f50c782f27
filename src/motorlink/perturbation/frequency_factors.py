"""Frequency factors of the first-order modal equations, Eq. (37).

The modal equations (36) of the motor-linkage system are solved to first order
by the method of multiple scales.  The zeroth-order solution of mode ``r`` is a
free oscillation at ``omega_r`` plus the forced response to the self-excitation
harmonics ``F0Dk`` (Eq. 32) at ``k*Omega1``::

    eta_r0 = A_r exp(i omega_r T0) + sum_k P_rk exp(i k Omega1 T0) + c.c.

Substituting it into the epsilon terms of Eq. (36) gives the first-order right
side; the frequency of each of its terms is a *frequency factor* (the paper's
Definition).  The products that generate each row of Eq. (37) are:

=============================  ==============================================
term of Eq. (36)               frequencies it generates at first order
=============================  ==============================================
F0Dk (Eq. 32)                  k*Omega1 (zeroth-order forcing)
U_eps1 coupling, K011, C0      k*Omega1 (acting on the forced part; the free
  (linear, time-invariant)     part gives omega_r itself, the secular term)
K0eps1 quadratic eta^T K eta   omega_r ± omega_i (r = i included: 2*omega_r),
                               k*Omega1 ± omega_r, (k ± p)*Omega1
K012/K013 x cos/sin Omega0 t   Omega0 ± omega_r, Omega0 ± k*Omega1
K0eps2/K0eps3 quadratic x      Omega0 ± (omega_r ± omega_i), Omega0 ± 2*omega_r,
  cos/sin Omega0 t             Omega0 ± (omega_r ± k*Omega1),
                               Omega0 ± (k ± p)*Omega1, and Omega0 itself
                               (from omega_r - omega_r and k = p)
=============================  ==============================================

A factor is an integer combination of the base frequencies
``(Omega0, Omega1, omega_1 .. omega_n)``.  Identical factors (the same
coefficient vector up to an overall sign) are counted once, with their sources
and families merged.  The zero frequency (``omega_r - omega_r``,
``(k - k)*Omega1``) is not a factor.  The result is handed to
:mod:`motorlink.perturbation.resonance`, which compares every factor with every
natural frequency.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from motorlink.errors import DesignError

__all__ = [
    "FAMILIES",
    "SOURCES",
    "FrequencyFactor",
    "frequency_factors",
    "format_combination",
    "canonical_sign",
]

#: The forms of Eq. (37), in the order the paper prints them.
FAMILIES: tuple[str, ...] = (
    "k*Omega1",
    "(k±p)*Omega1",
    "k*Omega1±omega_r",
    "omega_r±omega_i",
    "Omega0",
    "Omega0±omega_r",
    "Omega0±k*Omega1",
    "Omega0±(k±p)*Omega1",
    "Omega0±2*omega_r",
    "Omega0±(omega_r±omega_i)",
    "Omega0±(omega_r±k*Omega1)",
)

#: Names of the terms of Eq. (36) that generate factors at first order.
SOURCES: dict[str, str] = {
    "F0Dk": "F0Dk (self-excitation harmonics, Eq. 32)",
    "Ue1": "U_ε1 coupling (φᵀMU_εU_ε1ᵀφη)",
    "K011": "K011",
    "C0": "C0 damping (C0 η̇)",
    "K0e1": "K0ε1 parametric-quadratic (M U_ε ηᵀK0ε1η)",
    "K0e23": "K0ε2/K0ε3 parametric-quadratic × cos/sin Ω0t",
    "K01213": "K012/K013 parametric × cos/sin Ω0t",
}


def canonical_sign(coefficients: Sequence[int]) -> tuple[int, ...]:
    """Return ``coefficients`` with the sign that makes the first non-zero entry positive."""
    c = tuple(int(x) for x in coefficients)
    for x in c:
        if x != 0:
            return c if x > 0 else tuple(-y for y in c)
    return c


def _base_names(n_modes: int) -> list[str]:
    return ["Omega0", "Omega1"] + [f"omega{r}" for r in range(1, n_modes + 1)]


def format_combination(coefficients: Sequence[int]) -> str:
    """Write an integer combination of (Omega0, Omega1, omega_1..omega_n) as text.

    Examples
    --------
    >>> format_combination((1, -1, 0, 0))
    'Omega0 - Omega1'
    >>> format_combination((0, 10, -1))
    '10*Omega1 - omega1'
    """
    names = _base_names(len(coefficients) - 2)
    parts: list[str] = []
    for c, name in zip(coefficients, names):
        c = int(c)
        if c == 0:
            continue
        mag = abs(c)
        term = name if mag == 1 else f"{mag}*{name}"
        if not parts:
            parts.append(term if c > 0 else "-" + term)
        else:
            parts.append(("+ " if c > 0 else "- ") + term)
    return " ".join(parts) if parts else "0"


@dataclass(frozen=True)
class FrequencyFactor:
    """One frequency factor of Eq. (37).

    Attributes
    ----------
    coefficients : tuple of int
        Integer coefficients over ``(Omega0, Omega1, omega_1, ..., omega_n)``,
        with the first non-zero one positive.
    expression : str
        The factor as text, e.g. ``"Omega0 - Omega1"`` or ``"10*Omega1"``.
    family : str
        The first form of Eq. (37) (in the paper's order) that produces it.
    sources : tuple of str
        The terms of Eq. (36) that generate it at first order.
    families : tuple of str
        Every form of Eq. (37) that produces it (a factor such as ``2*Omega1``
        is both ``k*Omega1`` and ``(k±p)*Omega1``).
    """

    coefficients: tuple[int, ...]
    expression: str
    family: str
    sources: tuple[str, ...]
    families: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        if len(self.coefficients) < 3:
            raise DesignError(
                f"FrequencyFactor.coefficients: length {len(self.coefficients)}, need >= 3 "
                "(Omega0, Omega1, omega_1..omega_n)"
            )
        if all(c == 0 for c in self.coefficients):
            raise DesignError("FrequencyFactor.coefficients: all zero; the zero frequency is not a factor")
        if self.family not in FAMILIES:
            raise DesignError(f"FrequencyFactor.family: {self.family!r}, allowed {FAMILIES}")

    @property
    def n_modes(self) -> int:
        """Number of modes the coefficient vector spans."""
        return len(self.coefficients) - 2

    @property
    def modes(self) -> tuple[int, ...]:
        """1-based indices of the modes that appear in the factor."""
        return tuple(r + 1 for r, c in enumerate(self.coefficients[2:]) if c != 0)

    def value(self, omega0: float, omega1: float, omegas) -> np.ndarray | float:
        """Value of the factor, ``c0*Omega0 + c1*Omega1 + sum_r b_r*omega_r``.

        Parameters
        ----------
        omega0, omega1 : float or array
            Motor excitation frequency and crank speed (any one unit, e.g. Hz).
        omegas : array_like, shape (n_modes,) or (..., n_modes)
            Natural frequencies in the same unit; a 2D array (angles x modes)
            gives one value per row.

        Returns
        -------
        float or ndarray
            Signed value (it may be negative, e.g. ``omega1 - omega2``).
        """
        w = np.asarray(omegas, dtype=float)
        if w.shape[-1] != self.n_modes:
            raise DesignError(
                f"omegas: last dimension {w.shape[-1]}, this factor spans {self.n_modes} modes"
            )
        c = np.asarray(self.coefficients, dtype=float)
        out = c[0] * np.asarray(omega0, dtype=float) + c[1] * np.asarray(omega1, dtype=float) + w @ c[2:]
        return float(out) if np.ndim(out) == 0 else out

    def __str__(self) -> str:
        return f"{self.expression}  [{self.family}]"


class _Factors:
    """The distinct factors found so far (coefficient vector up to sign -> families, sources)."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.found: dict[tuple[int, ...], tuple[list[str], list[str]]] = {}

    def vec(self, a0: int = 0, a1: int = 0, modes: Sequence[tuple[int, int]] = ()) -> list[int]:
        """The coefficient vector a0*Omega0 + a1*Omega1 + sum c*omega_r."""
        v = [a0, a1] + [0] * self.n
        for r, c in modes:
            v[2 + r] += c
        return v

    def add(self, v: list[int], family: str, sources: Sequence[str]) -> None:
        """Record ``v`` (merging the family and sources of an equal factor up to sign)."""
        if all(x == 0 for x in v):
            return  # the zero frequency (omega_r - omega_r, (k - k)*Omega1)
        key = canonical_sign(v)
        fams, srcs = self.found.setdefault(key, ([], []))
        if family not in fams:
            fams.append(family)
        for s in sources:
            if s not in srcs:
                srcs.append(s)


_PM = (1, -1)


def _row1(c: _Factors, ks: range, modes: range) -> None:
    """Row 1 of Eq. (37): k*Omega1, (k±p)*Omega1, k*Omega1 ± omega_r, omega_r ± omega_i."""
    S, pm = SOURCES, _PM
    lin = [S["F0Dk"], S["Ue1"], S["K011"], S["C0"]]
    for k in ks:
        c.add(c.vec(a1=k), "k*Omega1", lin)
    for k in ks:
        for p in ks:
            for s in pm:
                c.add(c.vec(a1=k + s * p), "(k±p)*Omega1", [S["K0e1"]])
    for k in ks:
        for r in modes:
            for s in pm:
                c.add(c.vec(a1=k, modes=[(r, s)]), "k*Omega1±omega_r", [S["K0e1"]])
    for r in modes:
        for i in modes:
            for s in pm:
                c.add(c.vec(modes=[(r, 1), (i, s)]), "omega_r±omega_i", [S["K0e1"]])


def _row2(c: _Factors, ks: range, modes: range) -> None:
    """Row 2 of Eq. (37): Omega0, Omega0 ± omega_r, Omega0 ± k*Omega1, Omega0 ± (k±p)*Omega1."""
    S, pm = SOURCES, _PM
    c.add(c.vec(a0=1), "Omega0", [S["K0e23"]])
    for r in modes:
        for s in pm:
            c.add(c.vec(a0=1, modes=[(r, s)]), "Omega0±omega_r", [S["K01213"]])
    for k in ks:
        for s in pm:
            c.add(c.vec(a0=1, a1=s * k), "Omega0±k*Omega1", [S["K01213"]])
    for k in ks:
        for p in ks:
            for s in pm:
                for t in pm:
                    c.add(c.vec(a0=1, a1=t * (k + s * p)), "Omega0±(k±p)*Omega1", [S["K0e23"]])


def _row3(c: _Factors, ks: range, modes: range) -> None:
    """Row 3 of Eq. (37): Omega0 ± 2*omega_r, Omega0 ± (omega_r ± omega_i), Omega0 ± (omega_r ± k*Omega1)."""
    S, pm = SOURCES, _PM
    for r in modes:
        for s in pm:
            c.add(c.vec(a0=1, modes=[(r, 2 * s)]), "Omega0±2*omega_r", [S["K0e23"]])
    for r in modes:
        for i in modes:
            for s in pm:
                for t in pm:
                    c.add(c.vec(a0=1, modes=[(r, t), (i, t * s)]), "Omega0±(omega_r±omega_i)", [S["K0e23"]])
    for r in modes:
        for k in ks:
            for s in pm:
                for t in pm:
                    c.add(c.vec(a0=1, a1=t * s * k, modes=[(r, t)]), "Omega0±(omega_r±k*Omega1)", [S["K0e23"]])


def frequency_factors(n_modes: int, kmax: int) -> list[FrequencyFactor]:
    """Enumerate the frequency factors of Eq. (37).

    Parameters
    ----------
    n_modes : int
        Number of retained modes ``n`` (the paper uses all 24; r, i = 1..n).
    kmax : int
        Highest harmonic ``N`` of the self-excitation series, Eq. (31);
        k, p = 1..N.

    Returns
    -------
    list of FrequencyFactor
        Each distinct factor once (coefficient vector up to sign), in the order
        of first appearance in Eq. (37), with merged sources and families.

    Examples
    --------
    >>> [f.expression for f in frequency_factors(1, 1)][:4]
    ['Omega1', '2*Omega1', 'Omega1 + omega1', 'Omega1 - omega1']
    """
    if not isinstance(n_modes, (int, np.integer)) or isinstance(n_modes, bool) or n_modes < 1:
        raise DesignError(f"n_modes: {n_modes!r}, must be an integer >= 1")
    if not isinstance(kmax, (int, np.integer)) or isinstance(kmax, bool) or kmax < 1:
        raise DesignError(f"kmax: {kmax!r}, must be an integer >= 1 (N of Eq. 31)")
    n, N = int(n_modes), int(kmax)
    c = _Factors(n)
    ks, modes = range(1, N + 1), range(n)
    _row1(c, ks, modes)
    _row2(c, ks, modes)
    _row3(c, ks, modes)
    found = c.found
    return [
        FrequencyFactor(
            coefficients=key,
            expression=format_combination(key),
            family=fams[0],
            sources=tuple(srcs),
            families=tuple(fams),
        )
        for key, (fams, srcs) in found.items()
    ]
