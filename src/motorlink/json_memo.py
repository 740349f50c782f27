"""One JSON file of remembered results (data only): read, checked, written atomically.

The on-disk memos of motorlink (:mod:`motorlink.design.unit_memo`: unit conversions;
:mod:`motorlink.reports.mathml_memo`: the MathML of report.html's formulas) keep results that
a later process would compute again to the same value. Each is one JSON file
``{"key": ..., "checksum": ..., "entries": {name: value}}`` in the cache directory:

* **key**: what the entries are valid for (library versions, the source of the code that made
  them); a file with another key is a memo of other code, ignored silently and replaced on the
  next write;
* **checksum**: SHA-256 of the entries; a file that is not a memo, whose checksum does not match,
  or with an entry ``valid_entry`` refuses is ignored with a ``RuntimeWarning`` and replaced on the
  next write, never trusted;
* nothing in it is evaluated: values are JSON strings and numbers, checked by ``valid_entry``
  before use (a finite float; MathML of whitelisted elements only).

Writes go through :func:`motorlink.files.write_new_file` (temporary file and rename).
"""
from __future__ import annotations

import hashlib
import json
import os
import warnings
from importlib import metadata
from pathlib import Path
from typing import Any, Callable

from .files import write_new_file

__all__ = ["checksum", "enabled", "memo_key", "read_memo", "write_memo"]


def enabled(variable: str) -> bool:
    """Whether the memo of the environment variable ``variable`` is on (anything but ``0``)."""
    return os.environ.get(variable, "1") != "0"


def memo_key(fmt: int, distribution: str, *sources: Path) -> str:
    """SHA-256 of a memo's format, the version of ``distribution`` (the library that computes the
    entries) and the source text of ``sources`` (the code around it)."""
    try:
        version = metadata.version(distribution)
    except metadata.PackageNotFoundError:
        version = "absent"
    digest = hashlib.sha256(f"{fmt}|{version}|".encode())
    for path in sources:
        digest.update(Path(path).read_bytes())
    return digest.hexdigest()


def checksum(entries: dict[str, Any]) -> str:
    """SHA-256 of the entries (sorted JSON)."""
    return hashlib.sha256(json.dumps(entries, sort_keys=True).encode()).hexdigest()


def read_memo(path: Path, key: str, valid_entry: Callable[[str, Any], bool], what: str, fallback: str) -> dict[str, Any]:
    """The entries of the memo file ``path`` made for ``key``; {} when there is none or it is
    refused (warned, with ``fallback`` saying what happens instead)."""
    try:
        raw = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return {}
    except OSError as exc:
        warnings.warn(f"{what} {path} not read ({exc}); {fallback}", RuntimeWarning, stacklevel=3)
        return {}
    try:
        doc = json.loads(raw)
    except ValueError:
        doc = None
    if not isinstance(doc, dict) or doc.get("key") != key:
        if isinstance(doc, dict) and isinstance(doc.get("key"), str):
            return {}  # a memo of other versions or other code: a new memo, silently
        warnings.warn(f"{what} {path} is not a memo file; ignored (it is replaced on the next write)",
                      RuntimeWarning, stacklevel=3)
        return {}
    entries = doc.get("entries")
    ok = isinstance(entries, dict) and all(isinstance(k, str) and valid_entry(k, v) for k, v in entries.items())
    if not ok or doc.get("checksum") != checksum(entries):
        warnings.warn(f"{what} {path} is corrupt (entries or checksum); ignored (it is replaced on the next "
                      "write)", RuntimeWarning, stacklevel=3)
        return {}
    return dict(entries)


def write_memo(path: Path, key: str, entries: dict[str, Any], what: str, fallback: str) -> None:
    """Write the memo file (a failed write only warns, with ``fallback``)."""
    doc = {"key": key, "checksum": checksum(entries), "entries": entries}
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_new_file(path, json.dumps(doc, sort_keys=True), force=True, what=what)
    except OSError as exc:  # OutputError is one
        warnings.warn(f"{what} {path} not written ({exc}); {fallback}", RuntimeWarning, stacklevel=3)
