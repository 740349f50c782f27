"""The on-disk memo of unit conversions (motorlink.design.unit_memo; issue 15 goal 5, start-up).

Reference: pint itself, through the same conversion with the memo turned off
(``MOTORLINK_UNIT_MEMO=0``): a remembered value must be that very float. The file is data:
corrupt, forged or mismatched memos are refused with a RuntimeWarning and pint converts again.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings

import pytest

from motorlink import json_memo
from motorlink.design import unit_memo, units
from motorlink.errors import UnitError

SAMPLES = [("210 mm", "length"), ("1.26 GPa", "pressure"), ("288 rpm", "angular_speed"), ("4.8 Hz", "angular_speed"),
           ("30 deg", "angle"), ("1.76 g/cm^3", "density"), ("0.021 kg*m^2", "inertia"),
           ("4*pi*1e-7 H/m", "permeability"), ("50 Hz", "frequency"), ("0.6", "dimensionless")]


@pytest.fixture
def memo(tmp_path, monkeypatch):
    """A private memo folder and a fresh in-process view of it."""
    monkeypatch.setenv("MOTORLINK_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("MOTORLINK_UNIT_MEMO", raising=False)
    monkeypatch.setattr(unit_memo, "_ENTRIES", None)
    units._text_to_si.cache_clear()
    yield tmp_path / "units.json"
    units._text_to_si.cache_clear()


def _fresh(monkeypatch):
    """Forget the in-process state, as a new process would."""
    monkeypatch.setattr(unit_memo, "_ENTRIES", None)
    units._text_to_si.cache_clear()


def _pint(monkeypatch, text, dim):
    monkeypatch.setenv("MOTORLINK_UNIT_MEMO", "0")
    _fresh(monkeypatch)
    try:
        return units.to_si(text, dim, "f")
    finally:
        monkeypatch.delenv("MOTORLINK_UNIT_MEMO")
        _fresh(monkeypatch)


def test_remembered_values_are_the_floats_pint_gives(memo, monkeypatch):
    dims = {d for _, d in SAMPLES}
    assert dims <= set(units.DIMENSIONS), dims - set(units.DIMENSIONS)
    first = [units.to_si(t, d, "f") for t, d in SAMPLES]
    doc = json.loads(memo.read_text())
    assert len(doc["entries"]) == len(SAMPLES)
    _fresh(monkeypatch)
    again = [units.to_si(t, d, "f") for t, d in SAMPLES]  # from the file
    reference = [_pint(monkeypatch, t, d) for t, d in SAMPLES]
    assert again == first == reference
    assert again[0] == 0.21 and again[4] == pytest.approx(0.5235987755982988, rel=0, abs=0)


def test_refusals_are_not_remembered(memo):
    with pytest.raises(UnitError, match="links.crank.length"):
        units.to_si("210 kg", "length", "links.crank.length")
    with pytest.raises(UnitError):
        units.to_si("210 furlongz", "length", "links.crank.length")
    assert not memo.exists()


@pytest.mark.parametrize("damage", ["not json", "checksum", "value", "list"])
def test_a_corrupt_or_forged_memo_is_refused_and_pint_converts(memo, monkeypatch, damage):
    units.to_si("210 mm", "length", "f")
    doc = json.loads(memo.read_text())
    if damage == "not json":
        memo.write_text("{not json")
    elif damage == "checksum":  # a value changed without its checksum
        doc["entries"]["length|210 mm"] = 5.0
        memo.write_text(json.dumps(doc))
    elif damage == "value":  # a value that is not a float (with a matching checksum)
        doc["entries"]["length|210 mm"] = "__import__('os')"
        doc["checksum"] = json_memo.checksum(doc["entries"])
        memo.write_text(json.dumps(doc))
    else:
        memo.write_text(json.dumps([1, 2, 3]))
    _fresh(monkeypatch)
    with pytest.warns(RuntimeWarning, match="unit memo"):
        assert units.to_si("210 mm", "length", "f") == 0.21
    _fresh(monkeypatch)  # the refused file was replaced by a good one on that conversion's write
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert units.to_si("210 mm", "length", "f") == 0.21


def test_a_memo_of_another_pint_or_units_source_starts_again(memo, monkeypatch):
    units.to_si("210 mm", "length", "f")
    doc = json.loads(memo.read_text())
    doc["key"] = "0" * 64
    doc["entries"]["length|210 mm"] = 5.0
    doc["checksum"] = json_memo.checksum(doc["entries"])
    memo.write_text(json.dumps(doc))
    _fresh(monkeypatch)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # silently: a new memo, not a damaged one
        assert units.to_si("210 mm", "length", "f") == 0.21
    assert json.loads(memo.read_text())["key"] == unit_memo._key()


def test_a_warm_process_reads_a_design_without_pint(tmp_path):
    """The preset read in a fresh process with the memo filled: pint is never imported, and the
    design equals the one read through pint (memo off)."""
    code = ("import sys; from motorlink.design.io import load_design; d = load_design('paper-1links'); "
            "print('pint' in sys.modules); print(repr(d))")
    env = dict(os.environ, MOTORLINK_CACHE_DIR=str(tmp_path))
    env.pop("MOTORLINK_UNIT_MEMO", None)

    def run(**extra):
        out = subprocess.run([sys.executable, "-c", code], env={**env, **extra}, capture_output=True, text=True,
                             check=True).stdout.splitlines()
        return out[0] == "True", "\n".join(out[1:])

    used_pint, cold = run()
    assert used_pint and (tmp_path / "units.json").exists()
    used_pint, warm = run()
    assert not used_pint
    used_pint, reference = run(MOTORLINK_UNIT_MEMO="0")
    assert used_pint and warm == cold == reference
