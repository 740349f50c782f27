"""The paper's published data stored with the presets: the ``[paper]`` table (design/specs.py
``PaperData``, design/io.py), read by the main job and the design's multiple-scales analysis.

Nothing is matched by the design's name: a copy of a preset without its ``[paper]`` table has
no paper data, whatever it is called, and a design of one's own with such a table has it.
"""
from __future__ import annotations

import dataclasses
import tomllib

import pytest

from motorlink.analysis.design_modal import paper_cases
from motorlink.design import load_design
from motorlink.design.io import design_from_dict, dumps_design, save_design
from motorlink.design.presets import preset_text
from motorlink.design.specs import PaperData
from motorlink.errors import DesignError


def _preset_dict(name: str = "paper-1links") -> dict:
    return tomllib.loads(preset_text(name))


@pytest.mark.parametrize("name, freqs, cases", [
    ("paper-1links", (47.0, 153.0, 269.0), ("10*Omega1 - omega1", "Omega0 - Omega1 - omega1")),  # Section 4
    ("paper-2links", (54.0, 177.0, 313.0), ("11*Omega1 - omega1", "Omega0 + Omega1 - omega1")),  # NOTES item 15
])
def test_presets_carry_the_papers_numbers(name, freqs, cases):
    d = load_design(name)
    assert d.paper == PaperData(natural_frequencies=freqs, cases=cases)


def test_paper_data_is_frozen():
    p = load_design("paper-1links").paper
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.cases = ()  # type: ignore[misc]


def test_a_copy_named_like_a_preset_without_the_table_has_no_paper_data(tmp_path):
    data = _preset_dict()
    del data["paper"]
    data["name"] = "my-1links-copy"
    d = design_from_dict(data)
    assert d.paper is None
    assert paper_cases(d, 3) == []  # no case inherited through the name


def test_a_design_of_ones_own_with_a_paper_table_gets_it(tmp_path):
    data = _preset_dict("paper-2links")
    data["name"] = "bench-rig"
    data["paper"] = {"natural_frequencies": ["50 Hz", "160 Hz"], "cases": ["Omega0 - omega2"]}
    d = design_from_dict(data)
    assert d.paper == PaperData((50.0, 160.0), ("Omega0 - omega2",))
    (case,) = paper_cases(d, 3)
    assert case.name == "Omega0 ≈ omega2" and case.vectors == ((1, 0, 0, -1, 0),) and case.type == "primary"
    assert paper_cases(d, 3, include_motor=False) == []  # Omega0 needs the motor's magnetic terms


def test_paper_cases_of_the_presets_as_section_4_names_them():
    d = load_design("paper-1links")
    names = [c.name for c in paper_cases(d, 3)]
    assert names == ["10*Omega1 ≈ omega1", "Omega0 - Omega1 ≈ omega1",
                     "10*Omega1 ≈ omega1 & Omega0 - Omega1 ≈ omega1"]
    assert [c.type for c in paper_cases(d, 3)] == ["super-harmonic", "combination", "multiple"]
    assert [c.name for c in paper_cases(d.paper, 3, include_motor=False)] == ["10*Omega1 ≈ omega1"]


def test_saving_a_design_writes_the_paper_table_back(tmp_path):
    d = load_design("paper-1links")
    text = dumps_design(d)
    assert "[paper]" in text and '"10*Omega1 - omega1"' in text and '"47 Hz"' in text
    path = save_design(d, tmp_path / "d.toml")
    assert load_design(path).paper == d.paper
    mine = dataclasses.replace(d, name="mine", paper=None)
    assert "[paper]" not in dumps_design(mine)


@pytest.mark.parametrize("table, message", [
    ({"natural_frequencies": ["47 Hz", "-3 Hz"]}, r"paper.natural_frequencies\[1\] = -3.0: must be a positive"),
    ({"natural_frequencies": ["153 Hz", "47 Hz"]}, "must be in increasing order"),
    ({"natural_frequencies": "47 Hz"}, "paper.natural_frequencies = '47 Hz': must be a list"),
    ({"natural_frequencies": ["47 kg"]}, r"paper.natural_frequencies\[0\]"),
    ({"cases": ["10*Omega1 + omega1"]}, r"paper.cases\[0\] = '10\*Omega1 \+ omega1': must be a relation"),
    ({"cases": ["10*Omega2 - omega1"]}, r"paper.cases\[0\]"),
    ({"cases": [10]}, r"paper.cases\[0\] = 10: must be a string"),
    ({"cases": ["Omega0 - omega1", "Omega0 - omega1"]}, "listed twice"),
    ({"frequencies": ["47 Hz"]}, 'paper.frequencies: unknown key; did you mean "natural_frequencies"'),
])
def test_a_bad_paper_table_is_refused_with_the_field_named(table, message):
    data = _preset_dict()
    data["paper"] = table
    with pytest.raises(DesignError, match=message):
        design_from_dict(data)
