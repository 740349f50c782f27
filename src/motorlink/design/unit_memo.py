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
* Writes are atomic (:func:`motorlink.files.write_new_file`: temporary file + rename). ``MOTORLINK_UNIT_MEMO=0`` turns the memo off.

Hands floats to :func:`motorlink.design.units.to_si`.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import warnings
from functools import lru_cache
from importlib import metadata
from pathlib import Path

from ..files import cache_directory, write_new_file

__all__ = ["MAX_ENTRIES", "lookup", "memo_path", "remember"]

#: Largest number of conversions kept (a design has about 50 quantity strings).
MAX_ENTRIES = 4096
_FORMAT = 1
_ENTRIES: dict[str, float] | None = None  # this process's view of the file


def memo_path() -> Path:
    """The memo file, ``<cache directory>/units.json`` (not created)."""
    return cache_directory() / "units.json"


def _enabled() -> bool:
    return os.environ.get("MOTORLINK_UNIT_MEMO", "1") != "0"


@lru_cache(maxsize=1)
def _key() -> str:
    """SHA-256 of the memo format, pint's version and the source of :mod:`.units`."""
    try:
        pint_version = metadata.version("pint")
    except metadata.PackageNotFoundError:
        pint_version = "absent"
    digest = hashlib.sha256(f"{_FORMAT}|{pint_version}|".encode())
    digest.update((Path(__file__).parent / "units.py").read_bytes())
    return digest.hexdigest()


def _checksum(entries: dict[str, float]) -> str:
    return hashlib.sha256(json.dumps(entries, sort_keys=True).encode()).hexdigest()


def _entry_name(text: str, dimension: str) -> str:
    return f"{dimension}|{text}"


def _load() -> dict[str, float]:
    """The memo's entries ({} when there is none, or it is refused: see the module docstring)."""
    global _ENTRIES
    if _ENTRIES is not None:
        return _ENTRIES
    _ENTRIES = {}
    path = memo_path()
    try:
        raw = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return _ENTRIES
    except OSError as exc:
        warnings.warn(f"unit memo {path} not read ({exc}); converting with pint", RuntimeWarning, stacklevel=3)
        return _ENTRIES
    try:
        doc = json.loads(raw)
    except ValueError:
        doc = None
    if not isinstance(doc, dict) or doc.get("key") != _key():
        if isinstance(doc, dict) and isinstance(doc.get("key"), str):
            return _ENTRIES  # another pint version or units.py: a new memo, silently
        warnings.warn(f"unit memo {path} is not a memo file; ignored (it is replaced on the next write)",
                      RuntimeWarning, stacklevel=3)
        return _ENTRIES
    entries = doc.get("entries")
    ok = isinstance(entries, dict) and all(
        isinstance(k, str) and isinstance(v, float) and math.isfinite(v) for k, v in entries.items())
    if not ok or doc.get("checksum") != _checksum(entries):
        warnings.warn(f"unit memo {path} is corrupt (entries or checksum); ignored (it is replaced on the next "
                      "write)", RuntimeWarning, stacklevel=3)
        return _ENTRIES
    _ENTRIES = dict(entries)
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
    path = memo_path()
    doc = {"key": _key(), "checksum": _checksum(entries), "entries": entries}
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_new_file(path, json.dumps(doc, sort_keys=True), force=True, what="unit memo")
    except OSError as exc:  # OutputError is one
        warnings.warn(f"unit memo {path} not written ({exc}); conversions still work", RuntimeWarning, stacklevel=3)
