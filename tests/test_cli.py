"""The command line: help texts, one-line errors, and the JSON shapes the issues fix."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from motorlink.cli import build_parser, main


def run_cli(*args: str) -> tuple[int, str, str]:
    proc = subprocess.run([sys.executable, "-m", "motorlink.cli", *args], capture_output=True, text=True, timeout=300)
    return proc.returncode, proc.stdout, proc.stderr


def test_every_subcommand_has_help_with_an_example():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert {"analyze", "presets", "init", "material", "elements", "modes", "check", "mms", "frc", "backbone", "simulate",
            "calibrate"} <= set(sub.choices)
    for name, sp in sub.choices.items():
        assert sp.description, name
        assert "example:" in (sp.epilog or ""), name


def test_presets_lists_both_paper_designs(capsys):
    assert main(["presets"]) == 0
    out = capsys.readouterr().out
    assert "paper-1links" in out and "paper-2links" in out


def test_error_is_one_clear_line_without_traceback():
    rc, out, err = run_cli("material", "no-such-design")
    assert rc == 1
    assert "Traceback" not in err
    first = err.strip().splitlines()[0]
    assert first.startswith("motorlink material: error:") and "no-such-design" in first


def test_debug_shows_traceback():
    rc, out, err = run_cli("--debug", "material", "no-such-design")
    assert rc == 1 and "Traceback" in err


def test_init_writes_an_editable_design_that_loads(tmp_path, capsys):
    from motorlink.design import load_design, paper_design

    path = tmp_path / "mine.toml"
    assert main(["init", str(path), "--from", "paper-2links"]) == 0
    assert load_design(str(path)) == paper_design("2-links")
    # refuses to overwrite
    assert main(["init", str(path), "--from", "paper-2links"]) == 1


def test_material_json_shape(capsys):
    assert main(["material", "paper-1links", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    for link in ("crank", "coupler", "rocker"):
        d = data["links"][link]
        assert len(d["stiffness_pa"]) == 6 and len(d["stiffness_pa"][0]) == 6
        assert d["axial_modulus_pa"] > 1e9 and 1000 < d["density_kg_m3"] < 2000


def test_check_with_given_frequencies_reproduces_paper_statement(capsys):
    # Paper, Section 4: with omega1 = 47 Hz, Omega0 = 50 Hz, Omega1 = 4.8 Hz, 10*Omega1 ~ omega1
    # and Omega0 - Omega1 ~ omega1 hold together (multiple resonance).
    assert main(["check", "--frequencies", "47,153,269", "--omega0", "50", "--omega1", "4.8", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    exprs = {c["expression"].replace(" ", "") for c in data["conditions"]}
    assert "10*Omega1-omega1" in exprs
    assert "Omega0-Omega1-omega1" in exprs
    assert data["multiple"], "the two conditions on mode 1 form a multiple resonance"


@pytest.mark.parametrize("args", [["check"], ["check", "--frequencies", "47,x"]])
def test_check_bad_input_is_reported(args):
    rc, out, err = run_cli(*args)
    assert rc == 1 and "error:" in err and "Traceback" not in err


def test_frc_of_the_builtin_duffing_finds_both_folds(capsys):
    # NLvib Duffing q'' + 0.05q' + q + 0.1q^3 = 0.18 cos(Omega t): the one-term harmonic-balance
    # backbone w^2 = 1 + 0.075 a^2 and the damped peak a ~ F/(c w) put the peak near
    # (1.27, 2.83) (Krack & Gross, Harmonic Balance for Nonlinear Vibration Problems, 2019, Sec. 5).
    assert main(["frc", "duffing", "--parameter", "Omega", "--range", "0.5:1.6", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    folds = [p for p in data["special_points"] if p["type"] == "fold"]
    assert len(folds) == 2
    assert 1.25 < max(p["parameter"] for p in folds) < 1.29


def test_design_and_oscillator_sources_are_told_apart(tmp_path):
    from motorlink.cli import _is_design
    from motorlink.design import write_preset

    assert _is_design("paper-1links")
    design_file = write_preset("paper-2links", tmp_path / "d.toml")
    assert _is_design(str(design_file))
    assert not _is_design("examples/oscillators/duffing_primary.toml")
    assert not _is_design("duffing")


def test_frc_of_a_design_needs_a_case():
    rc, out, err = run_cli("frc", "paper-1links")
    assert rc == 1 and "--case" in err and "Traceback" not in err


@pytest.mark.parametrize("args", [["backbone", "duffing", "--amplitude", "-1"],
                                  ["backbone", "duffing", "--amplitude", "nan"],
                                  ["backbone", "duffing", "--mode", "-1"]])
def test_backbone_bad_input_is_refused(args):
    rc, out, err = run_cli(*args)
    assert rc == 1 and "backbone:" in err and "Traceback" not in err
