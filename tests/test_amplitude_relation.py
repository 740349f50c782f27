"""The closed-form amplitude-frequency relation (analysis.amplitude_relation) and its disk cache.

Reference for the relation: Nayfeh & Mook (1979), Sec. 4.1.1, Eq. 4.1.22, the forced damped
Duffing oscillator u'' + w0^2 u + eps (2 mu u' + alpha u^3 - F cos Omega t) = 0 at
Omega = w0 + eps sigma: a^2 [ (sigma - 3 alpha a^2 / (8 w0))^2 + mu^2 ] = F^2 / (4 w0^2).
Reference for the cache: the derivation itself (``cache=False``), compared by ``srepr``.
"""
from __future__ import annotations

import json
import warnings
from pathlib import Path

import pytest
import sympy as sp

from motorlink.analysis.amplitude_relation import amplitude_relation
from motorlink.perturbation import WeaklyNonlinearSystem, solvability_conditions
from motorlink.perturbation import derivation_cache as dc

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "oscillators" / "duffing_primary.toml"
R = lambda n: sp.Symbol(n, real=True)  # noqa: E731


@pytest.fixture(scope="module")
def duffing_solvability():
    return solvability_conditions(WeaklyNonlinearSystem.from_file(EXAMPLE), cache=False)


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("MOTORLINK_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


def _entries(cache_dir: Path) -> list[Path]:
    return sorted((cache_dir / dc.CACHE_SUBDIRECTORY).glob("*.json"))


def _srepr(rel) -> tuple:
    return tuple(None if x is None else sp.srepr(x) for x in (rel.raw, rel.lhs, rel.rhs)) + (rel.has_sigma,)


def test_duffing_relation_is_nayfeh_mook_4_1_22(duffing_solvability):
    rel = amplitude_relation(duffing_solvability, cache=False)
    assert rel is not None and rel.factored and rel.has_sigma
    a = duffing_solvability.a[0]
    sigma, w0, mu, alpha, F = (R(n) for n in ("sigma", "w0", "mu", "alpha", "F"))
    book = a**2 * ((sigma - 3 * alpha * a**2 / (8 * w0)) ** 2 + mu**2) - F**2 / (4 * w0**2)
    # lhs = rhs is the textbook relation divided by 4 (the form is motorlink's; the content is exact)
    assert sp.simplify(4 * (rel.lhs - rel.rhs) - book) == 0
    assert sp.simplify(rel.raw / book - rel.raw.subs(a, 1) / book.subs(a, 1)) == 0  # raw is a multiple of it


def test_cached_relation_reads_back_identical(duffing_solvability, cache_dir):
    derived = amplitude_relation(duffing_solvability, cache=False)
    assert _entries(cache_dir) == []
    first = amplitude_relation(duffing_solvability)      # derives and stores
    assert len(_entries(cache_dir)) == 1
    again = amplitude_relation(duffing_solvability)      # reads back
    assert _srepr(first) == _srepr(derived) == _srepr(again)


def test_cache_false_stores_nothing(duffing_solvability, cache_dir):
    amplitude_relation(duffing_solvability, cache=False)
    assert _entries(cache_dir) == []


def test_corrupt_entry_is_refused_and_derived_again(duffing_solvability, cache_dir):
    derived = amplitude_relation(duffing_solvability)
    (path,) = _entries(cache_dir)
    path.write_text("{not json", encoding="utf-8")
    with pytest.warns(RuntimeWarning, match="unreadable"):
        again = amplitude_relation(duffing_solvability)
    assert _srepr(again) == _srepr(derived)
    json.loads(path.read_text(encoding="utf-8"))          # rewritten, valid again


def test_code_in_an_entry_is_never_run(duffing_solvability, cache_dir, tmp_path):
    from motorlink.symbolic import cache as store

    derived = amplitude_relation(duffing_solvability)
    (path,) = _entries(cache_dir)
    doc = json.loads(path.read_text(encoding="utf-8"))
    marker = tmp_path / "ran"
    doc["payload"]["amplitude_relation"]["raw"] = f"__import__('pathlib').Path({str(marker)!r}).touch()"
    store.store_entry(doc["key"], doc["payload"], path.parent)  # a valid checksum over forged text
    with pytest.warns(RuntimeWarning, match="could not be read"):
        again = amplitude_relation(duffing_solvability)
    assert not marker.exists()
    assert _srepr(again) == _srepr(derived)


def test_other_case_gets_another_entry(cache_dir):
    sys2 = WeaklyNonlinearSystem.from_file(EXAMPLE)
    amplitude_relation(solvability_conditions(sys2, cache=False))
    amplitude_relation(solvability_conditions(sys2, "Omega = 3*w0 + eps*sigma", order=1, cache=False))
    assert len(_entries(cache_dir)) == 2


def test_multi_mode_or_non_autonomous_gives_none(duffing_solvability):
    import dataclasses

    two = dataclasses.replace(duffing_solvability, a=duffing_solvability.a * 2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert amplitude_relation(two, cache=False) is None
