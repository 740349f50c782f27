"""The disk cache of the multiple-scales derivations (issue 15, goal 5).

Reference: the derivation itself, run in the same process (``cache=False`` or the first,
storing call). A cached result must equal it field by field (``srepr`` identical: exact
numbers, the same symbols and assumptions); a broken, forged or mismatched entry must be
refused with a ``RuntimeWarning`` and derived again; nothing read from the cache is evaluated
as code. The paper's cases use the paper-1links design's Eq. (36) on mode 1 (the three cases of
the paper live on it) to stay within seconds.
"""
from __future__ import annotations

import dataclasses
import json
import os
import warnings

import numpy as np
import pytest
import sympy as sp

from motorlink.analysis import design_modal as dm
from motorlink.perturbation import derivation_cache as dc
from motorlink.perturbation.mms import SolvabilityResult, solvability_conditions
from motorlink.perturbation.ordering import OrderedSystem
from motorlink.perturbation.oscillators import WeaklyNonlinearSystem
from motorlink.perturbation.response import FrequencyResponseRelation
from motorlink.symbolic import cache as symbolic_cache

CALLER_FIELDS = {"system", "case", "_cache", "solvability", "_fn"}


def _same(a, b, what: str) -> None:
    """Every field of two results of one dataclass equal by srepr (ordered systems recursively)."""
    for f in dataclasses.fields(a):
        if f.name in CALLER_FIELDS:
            continue
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, OrderedSystem):
            _same(x, y, f"{what}.{f.name}")
        elif isinstance(x, frozenset):  # names: no order to compare
            assert x == y and type(y) is frozenset, f"{what}.{f.name}"
        else:
            assert sp.srepr(x) == sp.srepr(y), f"{what}.{f.name}"
            assert type(x) is type(y), f"{what}.{f.name}"


def _duffing() -> WeaklyNonlinearSystem:
    """Forced, damped Duffing oscillator (Nayfeh & Mook 1979, Sec. 4.1.1)."""
    return WeaklyNonlinearSystem.from_modal(
        [1], [sp.Rational(1, 5)], cubic=[[[[sp.Rational(1, 2)]]]], soft_forcing=[([sp.Rational(3, 10)], "Omega", 0)],
        parameters={"Omega": 1.0})


DUFFING_CASE = "Omega = 1 + eps*sigma"


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    """A fresh cache folder through MOTORLINK_CACHE_DIR (after anything that loads element models)."""
    monkeypatch.setenv("MOTORLINK_CACHE_DIR", str(tmp_path / "cache"))
    dc.cache_stats().clear()
    return tmp_path / "cache" / dc.CACHE_SUBDIRECTORY


def _entries(folder):
    return sorted(folder.glob("*.json")) if folder.exists() else []


# ------------------------------------------------------------------ the paper's cases
@pytest.fixture(scope="module")
def paper_coefficients():
    """The paper-1links Eq. (36) coefficients on mode 1 and the paper's cases on it (built with
    the session's element cache, before any test points MOTORLINK_CACHE_DIR elsewhere)."""
    from motorlink.model import build_system

    system = build_system("paper-1links")
    ms = system.modal(system.dofmap.n_independent, angle=0.0)
    return dm.modal_coefficients(ms, (1,)), dm.paper_cases(system.design.paper, 1, include_motor=system.include_motor)


@pytest.fixture(scope="module")
def paper_systems(paper_coefficients):
    """The oscillators of each paper case, prepared as design_modal prepares them."""
    co, cases = paper_coefficients
    out = []
    for case in cases:
        scale = 1.0
        if case.variable == "Omega1":
            params = {"omega1": float(co.omega[0]), "Omega1": co.crank_speed, "Omega0": co.magnetic_frequency}
            scale = (dm._case_variable_value(case, params) / co.crank_speed) ** 2
        osc, rels = dm._with_numbers(dm.modal_oscillators(co.scaled(scale)), case.relations, case.variable)
        out.append((case, osc, rels))
    assert len(out) == 3  # 10 Omega1 ~ omega1, Omega0 - Omega1 ~ omega1 and both at once
    return out


@pytest.fixture(scope="module")
def paper_results(paper_systems, tmp_path_factory):
    """Each paper case derived (and stored), then read back, in one module-wide cache folder."""
    folder = tmp_path_factory.mktemp("mms-cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("MOTORLINK_CACHE_DIR", str(folder))
        dc.cache_stats().clear()
        out = []
        for case, osc, rels in paper_systems:
            derived = solvability_conditions(osc, rels, order=1)
            loaded = solvability_conditions(osc, rels, order=1)
            rel_d = rel_l = None
            if dm._slow_forced(derived):
                fd, fl = dm._floated(derived), dm._floated(loaded)
                kw = {"mode": 0, "detuning": case.detunings[0].name}
                try:
                    rel_d = FrequencyResponseRelation.from_solvability(fd, **kw)
                    rel_l = FrequencyResponseRelation.from_solvability(fl, **kw)
                except dm.DERIVATION_ERRORS:
                    pass
            out.append((case, derived, loaded, rel_d, rel_l))
        stats = dict(dc.cache_stats().counts)
    return out, stats, folder


def test_paper_cases_read_back_equal_to_the_derivation(paper_results):
    results, stats, folder = paper_results
    assert stats.get("solvability hit") == 3 and stats.get("solvability store") == 3
    for case, derived, loaded, _, _ in results:
        assert loaded is not derived
        _same(derived, loaded, case.name)
        assert loaded.ordered == derived.ordered  # dataclass equality too (dicts, frozenset)
        assert loaded.case is derived.case and loaded.system is derived.system


def test_paper_relations_read_back_equal(paper_results):
    results, stats, _ = paper_results
    with_relation = [r for r in results if r[3] is not None]
    assert with_relation, "no paper case has a frequency-response relation"
    assert stats.get("response hit") == len(with_relation)
    for case, derived, loaded, rel_d, rel_l in with_relation:
        _same(rel_d, rel_l, case.name)
        sig = np.linspace(-0.05, 0.05, 41) * float(derived.ordered.omegas[0])
        a, b = rel_d.amplitudes(sig), rel_l.amplitudes(sig)
        for k in ("sigma", "a", "stable", "excitation"):
            np.testing.assert_array_equal(a[k], b[k])


def test_analyze_case_read_back_equals_the_derived_one(paper_coefficients, cache_dir):
    """analyze_case on a cold cache (derives and stores) and again with the memo emptied (reads
    the entries back): the same conditions, relation, curve and peak, exactly."""
    co, cases = paper_coefficients
    case = cases[0]
    dm.clear_analysis_memo()
    first = dm.analyze_case(co, case)
    dm.clear_analysis_memo()
    again = dm.analyze_case(co, case)
    dm.clear_analysis_memo()
    stats = dc.cache_stats().counts
    assert stats.get("solvability hit", 0) >= 1 and stats.get("response hit", 0) >= 1
    _same(first.solvability, again.solvability, case.name)
    _same(first.relation, again.relation, case.name)
    assert again.notes == first.notes and again.centre == first.centre and again.peak == first.peak
    for k in ("sigma", "a", "stable", "excitation"):
        np.testing.assert_array_equal(first.curve[k], again.curve[k])


# ------------------------------------------------------------------ refused entries
def _derive_and_path(cache_dir):
    res = solvability_conditions(_duffing(), DUFFING_CASE)
    (path,) = _entries(cache_dir)
    return res, path


def test_corrupt_entry_is_refused_and_derived_again(cache_dir):
    res, path = _derive_and_path(cache_dir)
    path.write_text("{not json", encoding="utf-8")
    with pytest.warns(RuntimeWarning, match="unreadable"):
        again = solvability_conditions(_duffing(), DUFFING_CASE)
    _same(res, again, "rederived")
    json.loads(path.read_text(encoding="utf-8"))  # overwritten by a good entry
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _same(res, solvability_conditions(_duffing(), DUFFING_CASE), "read back")


def test_entry_with_changed_payload_fails_its_checksum(cache_dir):
    res, path = _derive_and_path(cache_dir)
    doc = json.loads(path.read_text(encoding="utf-8"))
    doc["payload"]["result"]["conditions"][0] = sp.srepr(sp.Integer(0))
    path.write_text(json.dumps(doc), encoding="utf-8")
    with pytest.warns(RuntimeWarning, match="checksum"):
        again = solvability_conditions(_duffing(), DUFFING_CASE)
    _same(res, again, "rederived")


def _forge(path, part: str, field: str, text) -> None:
    """Replace one stored field and give the entry a valid checksum (a deliberate forgery)."""
    doc = json.loads(path.read_text(encoding="utf-8"))
    doc["payload"][part][field] = text
    doc["checksum"] = symbolic_cache._checksum(doc["payload"])
    path.write_text(json.dumps(doc), encoding="utf-8")


def test_code_in_an_entry_is_never_run(cache_dir, tmp_path):
    res, path = _derive_and_path(cache_dir)
    target = tmp_path / "pwned"
    _forge(path, "result", "conditions", [f"__import__('os').mkdir({str(target)!r})"])
    with pytest.warns(RuntimeWarning, match="could not be read"):
        again = solvability_conditions(_duffing(), DUFFING_CASE)
    assert not target.exists()
    _same(res, again, "rederived")
    # a forged constructor call and an attribute access are refused as well
    for text in ("eval('1')", "Symbol('x').__class__", "Add.__dict__"):
        _forge(path, "ordered", "omegas", [text])
        with pytest.warns(RuntimeWarning, match="could not be read"):
            solvability_conditions(_duffing(), DUFFING_CASE)


def test_entry_of_the_wrong_shape_is_refused(cache_dir):
    res, path = _derive_and_path(cache_dir)
    for part, field, value in (("result", "order", "1"), ("result", "autonomous", 1),
                               ("ordered", "taken", "abc"), ("result", "slow", [["E0"]])):
        _forge(path, part, field, value)
        with pytest.warns(RuntimeWarning, match="could not be read"):
            again = solvability_conditions(_duffing(), DUFFING_CASE)
        _same(res, again, f"rederived after a bad {field}")
    doc = json.loads(path.read_text(encoding="utf-8"))
    del doc["payload"]["result"]["polar"]
    doc["checksum"] = symbolic_cache._checksum(doc["payload"])
    path.write_text(json.dumps(doc), encoding="utf-8")
    with pytest.warns(RuntimeWarning, match="stored fields"):
        solvability_conditions(_duffing(), DUFFING_CASE)


def test_entry_under_another_key_is_refused(cache_dir):
    _, path = _derive_and_path(cache_dir)
    doc = json.loads(path.read_text(encoding="utf-8"))
    doc["key"] = "0" * 64
    path.write_text(json.dumps(doc), encoding="utf-8")
    with pytest.warns(RuntimeWarning, match="key mismatch"):
        solvability_conditions(_duffing(), DUFFING_CASE)


# ------------------------------------------------------------------ keys
def test_a_changed_input_gives_another_key(monkeypatch):
    base = _duffing()
    rels = base.relations(DUFFING_CASE)
    k0 = dc.solvability_key(base, rels, None, "resonance")
    assert dc.solvability_key(_duffing(), _duffing().relations(DUFFING_CASE), None, "resonance") == k0
    other_eq = WeaklyNonlinearSystem.from_modal(
        [1], [sp.Rational(1, 5)], cubic=[[[[sp.Rational(1, 2) + sp.Rational(1, 10**15)]]]],
        soft_forcing=[([sp.Rational(3, 10)], "Omega", 0)], parameters={"Omega": 1.0})
    other_value = dataclasses.replace(base, parameters={**base.parameters, sp.Symbol("Omega", real=True): 1.0 + 2e-16})
    keys = {
        "equation": dc.solvability_key(other_eq, rels, None, "resonance"),
        "parameter value": dc.solvability_key(other_value, rels, None, "resonance"),
        "relation": dc.solvability_key(base, base.relations("Omega = 1 + eps*sigma/2"), None, "resonance"),
        "order": dc.solvability_key(base, rels, 1, "resonance"),
        "hard excitation": dc.solvability_key(base, rels, None, "excitation"),
    }
    monkeypatch.setattr(dc, "_SOURCE_HASH", "edited engine")
    keys["engine source"] = dc.solvability_key(base, rels, None, "resonance")
    assert k0 not in keys.values() and len(set(keys.values())) == len(keys)


def test_response_key_sees_the_numbers_and_the_mode():
    res = solvability_conditions(_duffing(), DUFFING_CASE, cache=False)
    k0 = dc.response_key(res, 0, "sigma")
    assert dc.response_key(res, 0, "sigma") == k0
    assert dc.response_key(res, None, "sigma") != k0
    assert dc.response_key(res, 0, None) != k0
    assert dc.response_key(dm._floated(res), 0, "sigma") != k0


def test_engine_source_hash_covers_the_engine():
    dc._SOURCE_HASH = None
    h = dc.engine_source_hash()
    assert len(h) == 64 and dc.engine_source_hash() == h


# ------------------------------------------------------------------ the switch and the folder
def test_cache_false_stores_and_reads_nothing(cache_dir):
    res = solvability_conditions(_duffing(), DUFFING_CASE, cache=False)
    FrequencyResponseRelation.from_solvability(res, cache=False)
    assert _entries(cache_dir) == []
    solvability_conditions(_duffing(), DUFFING_CASE)
    assert len(_entries(cache_dir)) == 1
    dc.cache_stats().clear()
    solvability_conditions(_duffing(), DUFFING_CASE, cache=False)
    assert dc.cache_stats().counts == {}


def test_folder_follows_motorlink_cache_dir(cache_dir, tmp_path, monkeypatch):
    assert dc.derivation_directory() == cache_dir
    solvability_conditions(_duffing(), DUFFING_CASE)
    assert len(_entries(cache_dir)) == 1
    monkeypatch.setenv("MOTORLINK_CACHE_DIR", str(tmp_path / "elsewhere"))
    assert dc.derivation_directory() == tmp_path / "elsewhere" / "mms"
    solvability_conditions(_duffing(), DUFFING_CASE)
    assert len(_entries(tmp_path / "elsewhere" / "mms")) == 1


def test_read_back_result_has_the_first_order_solution_and_relation(cache_dir):
    """What a read-back result derives later (u1, the frequency response) equals the derived one's."""
    derived = solvability_conditions(_duffing(), DUFFING_CASE)
    loaded = solvability_conditions(_duffing(), DUFFING_CASE)
    assert dc.cache_stats().counts.get("solvability hit") == 1
    assert loaded.first_order_solution()["u1"] == derived.first_order_solution()["u1"]
    assert sp.srepr(loaded.polar_jacobian()) == sp.srepr(derived.polar_jacobian())
    rel_d = FrequencyResponseRelation.from_solvability(derived)
    rel_l = FrequencyResponseRelation.from_solvability(loaded)
    _same(rel_d, rel_l, "duffing relation")
    assert rel_l.solvability is loaded
    # the textbook peak of the Duffing oscillator: a = f/(c omega) = (3/10)/(1/5) (Nayfeh & Mook Eq. 4.1.23)
    assert rel_l.peak()["a"] == pytest.approx(1.5, rel=1e-12)


def test_the_codec_tables_cover_every_field():
    tables = {
        OrderedSystem: set(dc.ORDERED_FIELDS),
        SolvabilityResult: set(dc.SOLVABILITY_FIELDS) | set(dc.SOLVABILITY_FROM_CALLER),
        FrequencyResponseRelation: set(dc.RESPONSE_FIELDS) | set(dc.RESPONSE_FROM_CALLER),
    }
    for cls, covered in tables.items():
        assert covered == {f.name for f in dataclasses.fields(cls)}, cls.__name__


def test_unwritable_folder_only_warns(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("x", encoding="utf-8")
    monkeypatch.setenv("MOTORLINK_CACHE_DIR", str(blocker))
    with pytest.warns(RuntimeWarning, match="not writable"):
        res = solvability_conditions(_duffing(), DUFFING_CASE)
    assert res.autonomous
    assert not os.path.isdir(blocker)


def test_memo_key_ignores_what_the_case_analysis_does_not_read(paper_coefficients):
    """The main job's modal stage and paper_frequency_response compute the modes with different mode
    counts; their F0D_mean differ by round-off. The case analysis never reads it (nor the full damping
    matrix): the memo key is the same, and it still sees every number the analysis reads."""
    co, _ = paper_coefficients
    other = dataclasses.replace(co, F0D_mean=co.F0D_mean * (1 + 1e-15) + 1e-17,
                                damping_matrix=np.eye(co.count))
    assert dm._coefficients_digest(other) == dm._coefficients_digest(co)
    assert dm._coefficients_digest(dataclasses.replace(co, xi=co.xi * (1 + 1e-15))) != dm._coefficients_digest(co)
