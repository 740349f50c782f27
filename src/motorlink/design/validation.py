"""What the design specs share for their validation: the warning class of doubtful values and
the two range checks that build the ``problems`` messages (field, value, allowed range)."""
from __future__ import annotations

import math

__all__ = ["DesignWarning"]


class DesignWarning(UserWarning):
    """A design value that is possible but probably not what was meant, or a value that
    motorlink filled in (e.g. MMFs estimated from the ratings); the message says which."""


def _positive(problems: list[str], name: str, value: float, unit: str = "") -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        problems.append(f"{name} = {value!r}{unit}: must be a finite number > 0")


def _in_open(problems: list[str], name: str, value: float, lo: float, hi: float, shown: str) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and lo < value < hi):
        problems.append(f"{name} = {value!r}: must lie in {shown}")
