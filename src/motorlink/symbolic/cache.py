"""On-disk cache of the symbolic derivations (SymPy ``srepr`` text + serialized CasADi Functions).

Location: ``$MOTORLINK_CACHE_DIR``, else ``$XDG_CACHE_HOME/motorlink``, else
``~/.cache/motorlink``. An entry is keyed by a SHA-256 of the derivation inputs (element set,
series order, MMF harmonic ...), the versions of SymPy, CasADi and motorlink, and a hash of the
source files of :mod:`motorlink.symbolic` (so an edit of a derivation invalidates it). Each entry
is one JSON file carrying its own key and a checksum of its payload; anything unreadable,
mismatched or corrupt is reported (``RuntimeWarning``) and rebuilt, never trusted. Writes are
atomic (temporary file in the same directory + ``os.replace``).

Hands cached payloads (``{"sympy": {name: srepr}, "casadi": {name: serialized}}``) to
:mod:`.models`.
"""
from __future__ import annotations

import hashlib
import json
import os
import tempfile
import warnings
from pathlib import Path
from typing import Any

import casadi
import sympy

from .. import __version__
from ..files import cache_directory

__all__ = ["cache_directory", "cache_key", "entry_path", "load_entry", "store_entry", "source_hash"]

_FORMAT = 1


def source_hash() -> str:
    """SHA-256 of the source files of ``motorlink.symbolic`` (sorted by name)."""
    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def cache_key(inputs: dict[str, Any]) -> str:
    """Key of a derivation: hash of ``inputs`` + SymPy/CasADi/motorlink versions + :func:`source_hash`."""
    material = {
        "format": _FORMAT,
        "inputs": inputs,
        "sympy": sympy.__version__,
        "casadi": casadi.__version__,
        "motorlink": __version__,
        "source": source_hash(),
    }
    return hashlib.sha256(json.dumps(material, sort_keys=True).encode()).hexdigest()


def entry_path(key: str, directory: Path | None = None) -> Path:
    """File of the entry ``key``."""
    return (directory or cache_directory()) / f"elements-{key[:32]}.json"


def _checksum(payload: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def load_entry(key: str, directory: Path | None = None) -> dict[str, Any] | None:
    """The payload stored under ``key``, or None if absent, unreadable or corrupt (warned).

    A corrupt entry is not deleted here; the caller rebuilds it and :func:`store_entry`
    overwrites it atomically.
    """
    path = entry_path(key, directory)
    if not path.exists():
        return None
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
        if not isinstance(document, dict) or document.get("format") != _FORMAT or document.get("key") != key:
            raise ValueError("format or key mismatch")
        payload = document["payload"]
        if document.get("checksum") != _checksum(payload):
            raise ValueError("checksum mismatch")
        return payload
    except (OSError, ValueError, KeyError, TypeError) as exc:  # unreadable, not JSON, wrong shape: rebuild
        warnings.warn(f"motorlink cache entry {path} is unreadable ({exc}); rebuilding it", RuntimeWarning,
                      stacklevel=2)
        return None


def store_entry(key: str, payload: dict[str, Any], directory: Path | None = None) -> Path | None:
    """Write ``payload`` under ``key`` atomically; returns the path, or None if the directory is not writable (warned)."""
    path = entry_path(key, directory)
    document = {"format": _FORMAT, "key": key, "checksum": _checksum(payload), "payload": payload}
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as handle:
                json.dump(document, handle)
                handle.flush()
                os.fsync(handle.fileno())
            os.chmod(tmp, 0o644)
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    except OSError as exc:
        warnings.warn(f"motorlink cache directory {path.parent} is not writable ({exc}); not caching",
                      RuntimeWarning, stacklevel=2)
        return None
    return path
