"""The on-disk memo of report.html's MathML (motorlink.reports.mathml_memo; issue 15 goal 5).

Reference: latex2mathml itself, the same formula converted with the memo turned off
(``MOTORLINK_MATHML_MEMO=0``): a remembered value must be that very string.  The file is data:
corrupt, forged or mismatched memos are refused with a RuntimeWarning and the formula is converted
again; a value that is not MathML of whitelisted elements and attributes (a script, a link, an
event handler, an entity declaration) is never put into a report.
"""
from __future__ import annotations

import json
import warnings

import pytest

from motorlink import json_memo
from motorlink.reports import html as report_html
from motorlink.reports import mathml_memo

FORMULAS = [
    (r"\omega_{1}^{2} = \frac{k}{m}", False),
    (r"\ddot{\mathbf u}_1 + \overline{\mathbf k}_{01}\mathbf u_1", False),
    (r"\sqrt{a^{2} + b^{2}}\,\sin\left(\Omega_1 t + \varphi\right)", True),
    (r"\begin{aligned} x &= 1 \\ y &= \sum_{k=1}^{n} k \end{aligned}", True),
    (r"\hat{a}\,\tilde{b}\,\dot{\delta}\,\mathrm{d}t \approx 0.5\,\varepsilon", False),
]


@pytest.fixture
def memo(tmp_path, monkeypatch):
    """A private memo folder and a fresh in-process view of it."""
    monkeypatch.setenv("MOTORLINK_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("MOTORLINK_MATHML_MEMO", raising=False)
    _fresh(monkeypatch)
    yield tmp_path / "mathml.json"
    report_html.math_to_mathml.cache_clear()


def _fresh(monkeypatch):
    """Forget the in-process state, as a new process would."""
    monkeypatch.setattr(mathml_memo, "_ENTRIES", None)
    monkeypatch.setattr(mathml_memo, "_PENDING", False)
    report_html.math_to_mathml.cache_clear()


def _convert_all():
    out = [report_html.math_to_mathml(t, d) for t, d in FORMULAS]
    mathml_memo.flush()
    return out


def _reference(monkeypatch):
    monkeypatch.setenv("MOTORLINK_MATHML_MEMO", "0")
    _fresh(monkeypatch)
    try:
        return [report_html.math_to_mathml(t, d) for t, d in FORMULAS]
    finally:
        monkeypatch.delenv("MOTORLINK_MATHML_MEMO")
        _fresh(monkeypatch)


def _no_converter(monkeypatch):
    import latex2mathml.converter as conv

    def refuse(*args, **kwargs):
        raise AssertionError("latex2mathml was called for a remembered formula")

    monkeypatch.setattr(conv, "convert", refuse)


def test_remembered_mathml_is_the_string_latex2mathml_gives(memo, monkeypatch):
    first = _convert_all()
    doc = json.loads(memo.read_text())
    assert len(doc["entries"]) == len(FORMULAS)
    reference = _reference(monkeypatch)
    _fresh(monkeypatch)
    _no_converter(monkeypatch)
    again = _convert_all()  # from the file, the converter never called
    assert again == first == reference
    assert all(mathml_memo.valid_mathml(m) for m in again)  # the whitelist covers the converter's output


@pytest.mark.parametrize("payload", [
    '<math xmlns="http://www.w3.org/1998/Math/MathML"><script>alert(1)</script></math>',
    '<math xmlns="http://www.w3.org/1998/Math/MathML"><mi onclick="alert(1)">x</mi></math>',
    '<math xmlns="http://www.w3.org/1998/Math/MathML"><mi href="javascript:alert(1)">x</mi></math>',
    '<math xmlns="http://www.w3.org/1998/Math/MathML"><mi>x</mi></math><script>alert(1)</script>',
    '<!DOCTYPE m [<!ENTITY a "aaaa">]><math xmlns="http://www.w3.org/1998/Math/MathML"><mi>&a;</mi></math>',
    '<svg><mi>x</mi></svg>',
    '<math><mi>x</mi></math>',  # no MathML namespace
    42,
])
def test_a_forged_entry_is_refused_and_the_formula_converted_again(memo, monkeypatch, payload):
    _convert_all()
    doc = json.loads(memo.read_text())
    name = next(iter(doc["entries"]))
    doc["entries"][name] = payload
    doc["checksum"] = json_memo.checksum(doc["entries"])  # a forger can recompute the checksum
    memo.write_text(json.dumps(doc))
    _fresh(monkeypatch)
    with pytest.warns(RuntimeWarning, match="MathML memo .* is corrupt"):
        out = [report_html.math_to_mathml(t, d) for t, d in FORMULAS]
    assert out == _reference(monkeypatch)
    assert not any("script" in m or "onclick" in m or "javascript" in m for m in out)


@pytest.mark.parametrize("damage", ["not json", "checksum", "list"])
def test_a_corrupt_memo_is_refused_and_replaced(memo, monkeypatch, damage):
    _convert_all()
    doc = json.loads(memo.read_text())
    if damage == "not json":
        memo.write_text("{not json")
    elif damage == "checksum":
        name = next(iter(doc["entries"]))
        doc["entries"][name] = doc["entries"][name].replace("<mi>", "<mn>", 1)
        memo.write_text(json.dumps(doc))
    else:
        memo.write_text(json.dumps([1, 2, 3]))
    _fresh(monkeypatch)
    with pytest.warns(RuntimeWarning, match="MathML memo"):
        _convert_all()
    reference = _reference(monkeypatch)
    _fresh(monkeypatch)  # the refused file was replaced on that report's write
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _no_converter(monkeypatch)
        assert _convert_all() == reference


def test_a_memo_of_another_version_starts_again_silently(memo, monkeypatch):
    _convert_all()
    doc = json.loads(memo.read_text())
    doc["key"] = "0" * 64
    memo.write_text(json.dumps(doc))
    _fresh(monkeypatch)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _convert_all()
    assert json.loads(memo.read_text())["key"] == mathml_memo._key()


def test_the_memo_can_be_turned_off(memo, monkeypatch):
    monkeypatch.setenv("MOTORLINK_MATHML_MEMO", "0")
    _convert_all()
    assert not memo.exists()
