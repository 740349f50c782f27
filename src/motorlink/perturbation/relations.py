"""The text forms of the linear frequency relations of the resonance check (Section 3).

A relation is a coefficient vector over ``(Omega0, Omega1, omega_1..omega_n)``:
:func:`format_relation` writes it (``"10*Omega1 - omega1"``), :func:`parse_combination`
reads it back, :func:`relation_unicode` and :func:`relation_latex` typeset it, and
:func:`classify` names its resonance type among the paper's seven (:data:`RESONANCE_TYPES`,
items (1)-(7) after Eq. (37)).
"""
from __future__ import annotations

import re
from typing import Sequence

import numpy as np

from ..errors import DesignError
from .frequency_factors import FrequencyFactor

__all__ = ["RESONANCE_TYPES", "classify", "format_relation", "parse_combination", "relation_latex",
           "relation_unicode"]

#: The paper's seven resonance types, in its order.
RESONANCE_TYPES: tuple[str, ...] = (
    "super-harmonic",
    "primary",
    "subharmonic-1/2",
    "subharmonic-1/3",
    "combination",
    "internal",
    "multiple",
)

_TYPE_ORDER = {t: i for i, t in enumerate(RESONANCE_TYPES)}


def classify(factor: FrequencyFactor, sign: int, j: int) -> str:
    """Resonance type of ``sign*factor ≈ omega_j`` (``j`` 0-based), items (1)-(6).

    Parameters
    ----------
    factor : FrequencyFactor
    sign : int
        +1 or -1 (which sign of the factor is compared with ``omega_j``).
    j : int
        0-based index of the natural frequency.
    """
    c = np.asarray(factor.coefficients) * sign
    a0, a1, b = int(c[0]), int(c[1]), c[2:]
    nb = int(np.abs(b).sum())
    if a0 == 0 and nb == 0:
        return "super-harmonic"
    if a0 == 0 and a1 == 0:
        return "internal"
    if a0 == 1 and a1 == 0 and nb == 0:
        return "primary"
    if a0 == 1 and a1 == 0 and nb == 1 and b[j] == -1:
        return "subharmonic-1/2"
    if a0 == 1 and a1 == 0 and nb == 2 and b[j] == -2:
        return "subharmonic-1/3"
    return "combination"


def format_relation(coefficients: Sequence[int]) -> str:
    """Write a relation with its positive terms first.

    Examples
    --------
    >>> format_relation((-1, 20, -1))
    '20*Omega1 - Omega0 - omega1'
    >>> format_relation((0, 10, -1))
    '10*Omega1 - omega1'
    """
    c = [int(x) for x in coefficients]
    names = ["Omega0", "Omega1"] + [f"omega{r}" for r in range(1, len(c) - 1)]
    pos = [(x, nm) for x, nm in zip(c, names) if x > 0]
    neg = [(x, nm) for x, nm in zip(c, names) if x < 0]
    parts: list[str] = []
    for x, nm in pos + neg:
        term = nm if abs(x) == 1 else f"{abs(x)}*{nm}"
        if not parts:
            parts.append(term if x > 0 else "-" + term)
        else:
            parts.append(("+ " if x > 0 else "- ") + term)
    return " ".join(parts) if parts else "0"


def parse_combination(expression: str, n_modes: int) -> tuple[int, ...]:
    """Coefficient vector over ``(Omega0, Omega1, omega_1..omega_n)`` of a text
    such as ``"Omega0 - Omega1 - omega1"`` (inverse of :func:`format_relation`)."""
    names = {"Omega0": 0, "Omega1": 1, **{f"omega{r}": r + 1 for r in range(1, n_modes + 1)}}
    v = [0] * (n_modes + 2)
    text = expression.replace(" ", "")
    if not text:
        raise DesignError("expression: empty, expected e.g. '10*Omega1 - omega1'")
    if text[0] not in "+-":
        text = "+" + text
    pos = 0
    for m in re.finditer(r"([+-])(?:(\d+)\*)?(Omega0|Omega1|omega\d+)", text):
        if m.start() != pos or m.group(3) not in names:
            raise DesignError(f"expression: {expression!r} is not a combination of Omega0, Omega1, omega1..omega{n_modes}")
        v[names[m.group(3)]] += (1 if m.group(1) == "+" else -1) * int(m.group(2) or 1)
        pos = m.end()
    if pos != len(text):
        raise DesignError(f"expression: {expression!r} is not a combination of Omega0, Omega1, omega1..omega{n_modes}")
    return tuple(v)


_UNICODE_SUB = str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉")


def relation_unicode(expression: str) -> str:
    """``"10*Omega1 - omega1"`` as ``"10Ω₁ − ω₁"`` (figure titles, terminal, HTML text)."""
    out = re.sub(r"(\d+)\*", r"\1", expression)
    out = re.sub(r"Omega(\d)", lambda m: "Ω" + m.group(1).translate(_UNICODE_SUB), out)
    out = re.sub(r"omega(\d+)", lambda m: "ω" + m.group(1).translate(_UNICODE_SUB), out)
    return out.replace(" - ", " − ").replace("-", "−")


def relation_latex(expression: str) -> str:
    """``"10*Omega1 - omega1"`` as ``"10\\Omega_1-\\omega_1"`` (math mode, report and HTML)."""
    out = re.sub(r"(\d+)\*", r"\1", expression)
    out = re.sub(r"Omega(\d)", r"\\Omega_{\1}", out)
    out = re.sub(r"omega(\d+)", r"\\omega_{\1}", out)
    return out.replace(" ", "")
