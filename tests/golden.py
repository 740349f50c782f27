"""Golden (regression) values from ``tests/data/golden.toml``, each with its provenance.

Such a value guards against unintended change, not correctness (see the file's header).
"""
from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import pytest

__all__ = ["golden", "assert_golden"]

FILE = Path(__file__).resolve().parent / "data" / "golden.toml"
REQUIRED = ("what", "how", "commit", "date", "reference", "rel", "value")


def golden(key: str) -> dict[str, Any]:
    """The entry ``key`` (dotted table name) of golden.toml; every entry must carry its provenance."""
    entry: Any = tomllib.loads(FILE.read_text(encoding="utf-8"))
    for part in key.split("."):
        entry = entry[part]
    missing = [k for k in REQUIRED if k not in entry]
    assert not missing, f"golden entry {key} lacks {missing}"
    return entry


def assert_golden(key: str, name: str, actual: Any) -> None:
    """``actual`` equals ``value[name]`` of entry ``key`` within the entry's relative tolerance."""
    entry = golden(key)
    assert actual == pytest.approx(entry["value"][name], rel=entry["rel"]), (
        f"{key}[{name}] changed: {actual!r}, stored {entry['value'][name]!r} (commit {entry['commit']}, "
        f"{entry['date']}; {entry['how']}). If the change is intended, update tests/data/golden.toml.")
