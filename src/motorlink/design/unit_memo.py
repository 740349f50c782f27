"""On-disk memo of the unit conversions of :mod:`motorlink.design.units` (data only).

Reading a design converts its quantity strings (``"210 mm"``, ``"288 rpm"``) to SI with pint.
Importing pint and building its ``UnitRegistry`` (parsing pint's definitions file) costs about
a second in every new process, for conversions that give the same float every time. This memo
keeps ``(text, dimension) -> SI float`` of the conversions that succeeded in one JSON file,
``<cache directory>/units.json`` (``$MOTORLINK_CACHE_DIR``, else ``$XDG_CACHE_HOME/motorlink``,
else ``~/.cache/motorlink``), so that a process that converts only strings it has seen before
never imports pint.

* **Data, not code**: the file holds strings and floats; it is read with :func:`json.loads` and
  every value is checked to be a finite float before use. Nothing in it is evaluated.
* **Key**: the memo is valid for one pint version and one source text of
  :mod:`motorlink.design.units` (SHA-256), so a change of either starts a new memo.
* **Checksum**: the file carries a SHA-256 of its entries; a corrupt, forged or mismatched file
  is ignored with a ``RuntimeWarning`` and replaced on the next write, never trusted.
* **Refusals are not kept**: a string pint cannot read, or of the wrong dimension, is converted
  (and refused) again each time, so its message always comes from pint itself.
* **Bounded**: at most :data:`MAX_ENTRIES` entries; a full memo starts again empty.
* Read, checked and written by :mod:`motorlink.json_memo` (atomic writes: temporary file + rename). ``MOTORLINK_UNIT_MEMO=0`` turns the memo off.

Hands floats to :func:`motorlink.design.units.to_si`.
"""
from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path

from ..files import cache_directory
from ..json_memo import enabled, memo_key, read_memo, write_memo

__all__ = ["MAX_ENTRIES", "lookup", "memo_path", "remember"]

#: Largest number of conversions kept (a design has about 50 quantity strings).
MAX_ENTRIES = 4096
_FORMAT = 1
_ENTRIES: dict[str, float] | None = None  # this process's view of the file


def memo_path() -> Path:
    """The memo file, ``<cache directory>/units.json`` (not created)."""
    return cache_directory() / "units.json"


def _enabled() -> bool:
    return enabled("MOTORLINK_UNIT_MEMO")


@lru_cache(maxsize=1)
def _key() -> str:
    """SHA-256 of the memo format, pint's version and the source of :mod:`.units`."""
    return memo_key(_FORMAT, "pint", Path(__file__).parent / "units.py")


def _entry_name(text: str, dimension: str) -> str:
    return f"{dimension}|{text}"


def _valid(name: str, value: object) -> bool:
    return isinstance(value, float) and math.isfinite(value)


def _load() -> dict[str, float]:
    """The memo's entries ({} when there is none, or it is refused: see the module docstring)."""
    global _ENTRIES
    if _ENTRIES is None:
        _ENTRIES = read_memo(memo_path(), _key(), _valid, "unit memo", "converting with pint")
    return _ENTRIES


def lookup(text: str, dimension: str) -> float | None:
    """The remembered SI value of ``text`` as ``dimension``, or None."""
    if not _enabled():
        return None
    return _load().get(_entry_name(text, dimension))


def remember(text: str, dimension: str, value: float) -> None:
    """Keep a successful conversion (written at once; a failed write only warns)."""
    if not (_enabled() and isinstance(value, float) and math.isfinite(value)):
        return
    entries = _load()
    name = _entry_name(text, dimension)
    if entries.get(name) == value:
        return
    if len(entries) >= MAX_ENTRIES:
        entries.clear()
    entries[name] = value
    write_memo(memo_path(), _key(), entries, "unit memo", "conversions still work")
