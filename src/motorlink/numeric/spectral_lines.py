"""Labels of spectral lines as integer combinations of base frequencies (``Omega0 - 2*Omega1``).

A quasi-periodic response to the magnetic pulsation Omega0 and the crank speed Omega1 has lines at
``m Omega0 + n Omega1`` (paper Eq. (37): the frequency factors ``k Omega1 +- Omega0``).  Given a
peak frequency, :func:`label_line` searches the small integer combinations of the base
frequencies and returns the SIMPLEST one that matches within the tolerance: least order
``sum |m_i|``, then fewest non-zero coefficients, then smallest mismatch.  Searching simplest
first matters because incommensurate bases approximate any frequency by some high-order
combination; the order limit and the tolerance say how far the search may go.

Labels are written like the ``k*Omega1`` labels of :mod:`.spectrum`: ``Omega0``, ``3*Omega1``,
``Omega0 - Omega1``, ``Omega0 + 2*Omega1``, positive term first (``2*Omega1 - Omega0`` rather
than ``-Omega0 + 2*Omega1``), ``0`` for the mean.  :func:`parse_label` reads them back (no
evaluation of code: a small grammar of integer multiples of the base names).
"""
from __future__ import annotations

import itertools
import re
from dataclasses import dataclass, replace
from typing import Mapping, Sequence

import numpy as np

from motorlink.errors import DesignError
from motorlink.numeric.spectrum import Peak

__all__ = ["SpectralLine", "combination_label", "label_line", "label_lines", "parse_label",
           "combination_frequency", "label_spectrum_peaks"]


@dataclass(frozen=True)
class SpectralLine:
    """A matched line: the label, its integer coefficients, its exact frequency and the mismatch.

    Attributes
    ----------
    label : str
        E.g. ``"Omega0 - 2*Omega1"``.
    coefficients : tuple of int
        ``(m_0, m_1, ...)`` in the order of the base names, sign chosen so that the combination is >= 0.
    frequency : float
        ``|sum m_i Omega_i|``.
    peak : float
        The frequency that was labelled.
    error : float
        ``peak - frequency``.
    """

    label: str
    coefficients: tuple
    frequency: float
    peak: float
    error: float

    @property
    def order(self) -> int:
        """``sum |m_i|``."""
        return int(sum(abs(m) for m in self.coefficients))

    def __str__(self) -> str:
        return f"{self.peak:.6g} = {self.label} ({self.frequency:.6g}, error {self.error:+.2e})"


def _term(m: int, name: str) -> str:
    a = abs(m)
    return name if a == 1 else f"{a}*{name}"


def combination_label(coefficients: Sequence[int], names: Sequence[str], *, frequency: float | None = None) -> str:
    """The label of ``sum m_i names_i``, written as a non-negative frequency.

    ``frequency`` (the signed value of the combination) decides the sign convention: a negative
    combination is written with all signs flipped.  Without it the first non-zero coefficient is
    made positive.

    Examples
    --------
    >>> combination_label((1, -1), ("Omega0", "Omega1"), frequency=3.0)
    'Omega0 - Omega1'
    >>> combination_label((1, -2), ("Omega0", "Omega1"), frequency=-1.0)
    '2*Omega1 - Omega0'
    >>> combination_label((0, 3), ("Omega0", "Omega1"))
    '3*Omega1'
    >>> combination_label((0, 0), ("Omega0", "Omega1"))
    '0'
    """
    m = [int(v) for v in coefficients]
    if len(m) != len(names):
        raise DesignError(f"combination_label: {len(m)} coefficients for {len(names)} names {list(names)!r}")
    if not any(m):
        return "0"
    if frequency is not None:
        flip = frequency < 0
    else:
        flip = next(v for v in m if v) < 0
    if flip:
        m = [-v for v in m]
    pos = [(v, n) for v, n in zip(m, names) if v > 0]
    neg = [(v, n) for v, n in zip(m, names) if v < 0]
    out = " + ".join(_term(v, n) for v, n in pos)
    for v, n in neg:
        out = f"{out} - {_term(v, n)}" if out else f"-{_term(v, n)}"
    return out


def _check_bases(bases: Mapping[str, float]) -> tuple[list[str], np.ndarray]:
    if not isinstance(bases, Mapping) or not bases:
        raise DesignError(f"bases = {bases!r}: need a mapping of names to base frequencies, e.g. "
                          "{'Omega0': 314.2, 'Omega1': 10.5}")
    names = [str(n) for n in bases]
    vals = np.array([float(bases[n]) for n in bases])
    bad = [f"bases[{n!r}] = {float(v)!r}: must be a finite number > 0" for n, v in zip(names, vals)
           if not (np.isfinite(v) and v > 0)]
    for n in names:
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", n):
            bad.append(f"bases name {n!r}: must be an identifier (letters, digits, _)")
    if bad:
        raise DesignError(bad)
    return names, vals


def _combinations(nb: int, max_order: int) -> np.ndarray:
    """All integer vectors with ``0 < sum |m| <= max_order``, sorted by simplicity."""
    rng = range(-max_order, max_order + 1)
    out = [m for m in itertools.product(rng, repeat=nb) if 0 < sum(map(abs, m)) <= max_order]
    out.sort(key=lambda m: (sum(map(abs, m)), sum(1 for v in m if v)))
    return np.array(out, dtype=int).reshape(-1, nb)


def label_line(frequency: float, bases: Mapping[str, float], *, max_order: int = 6, rtol: float = 0.005,
               atol: float = 0.0) -> SpectralLine | None:
    """The simplest integer combination of ``bases`` within tolerance of ``frequency``.

    Parameters
    ----------
    frequency : float
        The peak frequency (>= 0; same unit as the bases).
    bases : Mapping[str, float]
        Base frequencies by name, e.g. ``{"Omega0": W0, "Omega1": W1}`` (each > 0).
    max_order : int
        Largest ``sum |m_i|`` searched (>= 1).
    rtol, atol : float
        A combination f_m matches when ``|frequency - f_m| <= max(atol, rtol * frequency)``.
        ``atol`` is typically the spectral resolution (bin width) of the spectrum.

    Returns
    -------
    SpectralLine or None
        None when nothing up to ``max_order`` matches.  A frequency within ``atol`` of 0 is the mean: ``"0"``.

    Examples
    --------
    >>> label_line(2.0 - 1.41421, {"Omega0": 2.0, "Omega1": 2 ** 0.5}).label
    'Omega0 - Omega1'
    >>> label_line(2 * 2 ** 0.5 - 2.0, {"Omega0": 2.0, "Omega1": 2 ** 0.5}).label
    '2*Omega1 - Omega0'
    """
    names, vals = _check_bases(bases)
    f = float(frequency)
    if not (np.isfinite(f) and f >= 0):
        raise DesignError(f"label_line: frequency = {frequency!r}: must be a finite number >= 0")
    if not (isinstance(max_order, (int, np.integer)) and max_order >= 1):
        raise DesignError(f"label_line: max_order = {max_order!r}: must be an integer >= 1")
    if not (np.isfinite(rtol) and rtol >= 0 and np.isfinite(atol) and atol >= 0 and (rtol > 0 or atol > 0)):
        raise DesignError(f"label_line: rtol = {rtol!r}, atol = {atol!r}: need finite values >= 0, not both 0")
    tol = max(atol, rtol * f)
    if f <= atol:
        return SpectralLine("0", (0,) * len(names), 0.0, f, f)
    combos = _combinations(len(names), int(max_order))
    fm = np.abs(combos @ vals)
    err = np.abs(f - fm)
    ok = np.flatnonzero(err <= tol)
    if ok.size == 0:
        return None
    order = np.abs(combos[ok]).sum(axis=1)
    nnz = (combos[ok] != 0).sum(axis=1)
    best = ok[np.lexsort((err[ok], nnz, order))[0]]
    m = combos[best]
    signed = float(m @ vals)
    if signed < 0:
        m = -m
    return SpectralLine(combination_label(tuple(m), names, frequency=1.0), tuple(int(v) for v in m),
                        float(fm[best]), f, f - float(fm[best]))


def label_lines(frequencies, bases: Mapping[str, float], **kw) -> list[SpectralLine | None]:
    """:func:`label_line` of each frequency."""
    return [label_line(float(f), bases, **kw) for f in np.atleast_1d(frequencies)]


_TERM = re.compile(r"\s*([+-]?)\s*(?:(\d+)\s*\*\s*)?([A-Za-z_][A-Za-z0-9_]*)\s*")


def parse_label(label: str, names: Sequence[str]) -> tuple[int, ...]:
    """Integer coefficients of a label such as ``"2*Omega1 - Omega0"`` over ``names``.

    Examples
    --------
    >>> parse_label("2*Omega1 - Omega0", ("Omega0", "Omega1"))
    (-1, 2)
    """
    names = list(names)
    text = str(label).strip()
    if text == "0":
        return (0,) * len(names)
    out = [0] * len(names)
    pos = 0
    first = True
    while pos < len(text):
        m = _TERM.match(text, pos)
        if m is None or m.end() == pos or (not first and not m.group(1)):
            raise DesignError(f"label {label!r}: cannot read it at {text[pos:]!r}; expected terms like "
                              "'Omega0', '2*Omega1', joined by + or -")
        sign = -1 if m.group(1) == "-" else 1
        k = int(m.group(2)) if m.group(2) else 1
        nm = m.group(3)
        if nm not in names:
            raise DesignError(f"label {label!r}: {nm!r} is not a base frequency; allowed {names!r}")
        out[names.index(nm)] += sign * k
        pos = m.end()
        first = False
    return tuple(out)


def combination_frequency(label: str, bases: Mapping[str, float]) -> float:
    """``|sum m_i Omega_i|`` of a label (see :func:`parse_label`)."""
    names, vals = _check_bases(bases)
    return float(abs(np.dot(parse_label(label, names), vals)))


def label_spectrum_peaks(spectrum, bases: Mapping[str, float], **kw):
    """A :class:`~motorlink.numeric.spectrum.Spectrum` whose peaks carry combination labels.

    ``atol`` defaults to the bin width of the spectrum.  Peaks that match no combination keep
    their previous label (None or a named factor).
    """

    if "atol" not in kw and len(spectrum.frequency) > 1:
        kw["atol"] = float(spectrum.frequency[1] - spectrum.frequency[0])
    peaks = []
    for p in spectrum.peaks:
        line = label_line(p.frequency, bases, **kw)
        peaks.append(Peak(p.frequency, p.amplitude, line.label if line is not None else p.label))
    return replace(spectrum, peaks=tuple(peaks))
