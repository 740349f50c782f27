"""The CLI without surprises (issue 14, "Consistency" and "Long commands show progress").

Every test calls :func:`motorlink.cli.main` in-process with small inputs; the heavy analyses
behind ``mms DESIGN``, ``frc DESIGN --case`` and ``analyze`` are replaced by stand-ins where
only the progress wiring is under test.
"""
from __future__ import annotations

import argparse
import csv
import io
import json
import sys

import pytest

from motorlink import cli
from motorlink.errors import ConvergenceError
from motorlink.progress import Progress, progress_enabled

BAD_FREQUENCIES = ["check", "--frequencies", "47,abc", "--omega0", "50", "--omega1", "4.8"]
GOOD_CHECK = ["check", "--frequencies", "47,153,269", "--omega0", "50", "--omega1", "4.8"]


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = cli.build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


# ------------------------------------------------------------------ --debug anywhere
@pytest.mark.parametrize("argv", [["--debug", *BAD_FREQUENCIES], [*BAD_FREQUENCIES, "--debug"],
                                  [BAD_FREQUENCIES[0], "--debug", *BAD_FREQUENCIES[1:]]])
def test_debug_is_accepted_before_and_after_the_command(argv, capsys):
    assert cli.main(argv) == 1
    err = capsys.readouterr().err
    assert "Traceback" in err and "DesignError" in err


def test_without_debug_one_line_and_a_hint(capsys):
    assert cli.main(BAD_FREQUENCIES) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert "motorlink check: error: --frequencies = '47,abc'" in err


def test_every_subcommand_accepts_debug():
    for name, sp in _subparsers().items():
        assert any("--debug" in a.option_strings for a in sp._actions), name


# ------------------------------------------------------------------ modes count from 1
def test_backbone_mode_counts_from_one(capsys):
    # The built-in Duffing example q'' + c q' + k q + alpha q^3 = F cos(Omega t) has k = 1: its one linear
    # mode has the angular frequency sqrt(k) = 1 (closed form); --mode 1 is that mode.
    assert cli.main(["backbone", "duffing", "--mode", "1", "--amplitude", "0.2", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["mode"] == 1
    assert data["linear_frequency"] == pytest.approx(1.0, rel=1e-9)
    # backbone of the Duffing oscillator by Lindstedt-Poincare to second order (Nayfeh, Introduction to
    # Perturbation Techniques, 1981, Sec. 4.2): omega = 1 + 3 e/8 - 15 e^2/256 with e = alpha a^2 = 0.004;
    # the dropped O(e^3) term is ~1e-8 relative (measured: 1e-9).
    e = 0.1 * 0.2**2
    assert data["parameter"][-1] == pytest.approx(1 + 3 * e / 8 - 15 * e**2 / 256, rel=1e-7)


def test_backbone_summary_names_the_mode_from_one(capsys):
    assert cli.main(["backbone", "duffing", "--amplitude", "0.1"]) == 0
    assert capsys.readouterr().out.startswith("Backbone of mode 1 (counted from 1; index mode=0)")


@pytest.mark.parametrize("mode, expected", [("0", "--mode = 0: modes count from 1"),
                                            ("2", "--mode = 2: the linearised system has 1 oscillating modes")])
def test_backbone_mode_out_of_range_is_named_one_based(mode, expected, capsys):
    assert cli.main(["backbone", "duffing", "--mode", mode]) == 1
    assert expected in capsys.readouterr().err


def test_backbone_python_api_stays_zero_based():
    from motorlink.errors import DesignError
    from motorlink.cli.commands.numeric import backbone_command, load_problem
    from motorlink.numeric.continuation import backbone

    assert "0-based" in backbone_command.__doc__ and "mode - 1" in backbone_command.__doc__
    with pytest.raises(DesignError, match="mode = -1: must be an integer >= 0"):
        backbone(load_problem("duffing"), mode=-1)


# ------------------------------------------------------------------ help: default and unit
UNITS = {  # (command, option): a word of the unit or the kind of tolerance the help must name
    ("simulate", "--duration"): "in s",
    ("modes", "--angles"): "degrees",
    ("check", "--frequencies"): "Hz",
    ("check", "--omega0"): "Hz",
    ("check", "--omega1"): "Hz",
    ("check", "--tolerance"): "as a fraction, not a percentage",
    ("calibrate", "--target-hz"): "Hz",
    ("backbone", "--amplitude"): "units of the oscillator file's states",
}


def test_every_option_help_shows_its_default():
    missing = []
    for name, sp in _subparsers().items():
        fmt = sp._get_formatter()
        for a in sp._actions:
            if not a.option_strings or a.nargs == 0 or isinstance(a, argparse._HelpAction):
                continue  # positionals, flags (off unless given), -h
            text = fmt._get_help_string(a) % {"default": a.default}
            if "default" not in text:
                missing.append(f"{name} {a.option_strings[0]}: {text!r}")
    assert not missing, missing


def test_help_names_units_and_the_kind_of_tolerance():
    subs = _subparsers()
    for (name, option), unit in UNITS.items():
        action = next(a for a in subs[name]._actions if option in a.option_strings)
        assert unit in action.help, (name, option, action.help)
    assert "(default: 0.05)" in subs["check"].format_help()


# ------------------------------------------------------------------ calibrate --free
def test_calibrate_free_lists_the_allowed_names(capsys):
    from motorlink.model.calibration import CALIBRATION_PARAMETERS

    assert cli.CALIBRATION_FREE == CALIBRATION_PARAMETERS
    help_text = " ".join(_subparsers()["calibrate"].format_help().split())
    assert "one or more of: " + ", ".join(CALIBRATION_PARAMETERS) in help_text
    with pytest.raises(SystemExit) as exc:  # refused by the parser, before the design is loaded
        cli.main(["calibrate", "paper-1links", "--target-hz", "47", "--free", "fibre_fraction"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'fibre_fraction'" in err
    assert all(repr(n) in err for n in CALIBRATION_PARAMETERS)


# ------------------------------------------------------------------ --json
def test_presets_json(capsys):
    from motorlink.design import list_presets

    assert cli.main(["presets", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [(d["name"], d["description"]) for d in data] == list_presets()


def test_elements_json_and_csv(tmp_path, capsys):
    assert cli.main(["elements", "paper-1links", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    mass = data["motor"]["mass_m1"]
    assert len(mass) == 4 and all(mass[i][j] == mass[j][i] for i in range(4) for j in range(4))
    for name, li in data["links"].items():
        # a consistent bar mass matrix has the element's mass as the sum of its axial block:
        # m/3 + m/6 + m/6 + m/3 = rho A l_e (Przemieniecki, Theory of Matrix Structural Analysis, Eq. 11.6)
        assert li["element_mass_kg"] == pytest.approx(li["rho_a_kg_m"] * li["element_length_m"], rel=1e-12), name
    path = tmp_path / "elements.csv"
    assert cli.main(["elements", "paper-1links", "--csv", str(path)]) == 0
    rows = list(csv.DictReader(path.open()))
    assert [r["link"] for r in rows] == list(data["links"])
    assert float(rows[0]["EA_n"]) == pytest.approx(data["links"][rows[0]["link"]]["EA_n"], rel=1e-12)


# ------------------------------------------------------------------ --csv, never overwriting
def test_check_csv_has_every_condition_and_refuses_to_overwrite(tmp_path, capsys):
    assert cli.main([*GOOD_CHECK, "--json"]) == 0
    conditions = json.loads(capsys.readouterr().out)["conditions"]
    path = tmp_path / "check.csv"
    assert cli.main([*GOOD_CHECK, "--csv", str(path)]) == 0
    assert f"wrote {path} ({len(conditions)} rows" in capsys.readouterr().out
    rows = list(csv.DictReader(path.open()))
    assert [r["expression"] for r in rows] == [c["expression"] for c in conditions]
    assert [int(r["rank"]) for r in rows] == list(range(1, len(rows) + 1))
    # Omega0 + 12*Omega1 + omega1 - omega2 = 50 + 57.6 + 47 - 153 = 1.6 Hz (hand arithmetic)
    first = next(r for r in rows if r["expression"] == "Omega0 + 12*Omega1 + omega1 - omega2")
    assert float(first["detuning_hz"]) == pytest.approx(1.6, abs=1e-9)

    path.write_text("mine\n")
    assert cli.main([*GOOD_CHECK, "--csv", str(path)]) == 1
    err = capsys.readouterr().err
    assert f"--csv file {path}: exists; pass --force" in err
    assert path.read_text() == "mine\n"  # untouched
    assert cli.main([*GOOD_CHECK, "--csv", str(path), "--force"]) == 0
    assert path.read_text().startswith("rank,")


def test_presets_csv(tmp_path, capsys):
    from motorlink.design import list_presets

    path = tmp_path / "presets.csv"
    assert cli.main(["presets", "--csv", str(path)]) == 0
    assert [(r["name"], r["description"]) for r in csv.DictReader(path.open())] == list_presets()


def test_every_table_command_has_csv():
    subs = _subparsers()
    for name in ("presets", "material", "elements", "modes", "check", "calibrate", "simulate"):
        opts = {o for a in subs[name]._actions for o in a.option_strings}
        assert {"--csv", "--force"} <= opts, name


def test_csv_rows_of_modes_and_calibrate_count_modes_from_one():
    from motorlink.cli.tables import calibrate_rows, modes_rows, simulate_rows

    peaks = {"peaks": [{"frequency_hz": 24.0, "amplitude_m": 1e-4, "label": "5*Omega1", "family": "k*Omega1",
                        "alternatives": ["Omega0 - 5*Omega1"]}]}
    assert simulate_rows(peaks) == [{**peaks["peaks"][0]}]

    rows = modes_rows({"crank_angle_deg": [0.0, 90.0], "frequency_hz": [[31.7, 38.3], [29.5, 40.4]]})
    assert list(rows[0]) == ["crank_angle_deg", "mode_1_hz", "mode_2_hz"] and rows[1]["mode_2_hz"] == 40.4
    rows = calibrate_rows({"modes": [1, 2], "target_hz": [47, 153], "initial_hz": [46, 150],
                           "fitted_hz": [47.1, 152.9], "relative_residuals": [0.002, -0.0007]})
    assert rows[1] == {"mode": 2, "target_hz": 153, "initial_hz": 150, "fitted_hz": 152.9,
                       "relative_residual": -0.0007}


# ------------------------------------------------------------------ progress on a terminal
def test_progress_only_on_a_terminal():
    quiet = io.StringIO()  # StringIO.isatty() is False
    with Progress(2, stream=quiet) as p, p.stage("first"):
        pass
    assert quiet.getvalue() == ""
    assert progress_enabled(True, quiet) and not progress_enabled(None, quiet)


def test_progress_shows_stages_and_elapsed_time():
    import time

    out = io.StringIO()
    with Progress(2, enabled=True, stream=out, refresh_s=0.02) as p:
        with p.stage("slow stage"):
            time.sleep(0.15)
        with pytest.raises(KeyError), p.stage("failing stage"):
            raise KeyError("x")
    text = out.getvalue()
    assert "[1/2] slow stage ..." in text and "\r[1/2] slow stage ... 0 s" in text  # refreshed while running
    assert "ok\n" in text and "[2/2] failing stage ... " in text and "failed (KeyError)" in text
    assert "done: 2 stages in" in text


class _Stand:
    """Stand-in for a heavy analysis result (only the wiring of the progress is under test)."""

    def summary(self) -> str:
        return "stand-in summary"

    def to_json(self) -> str:
        return "{}"


def _as_terminal(monkeypatch) -> None:
    """stderr (capsys's: called in the test body, where it is active) answers isatty() like a terminal."""
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)


def test_mms_design_shows_progress(monkeypatch, capsys):
    _as_terminal(monkeypatch)
    from motorlink.cli.commands import mms

    monkeypatch.setattr(mms, "design_mms_analysis", lambda design, case: _Stand())
    assert cli.main(["mms", "paper-1links", "--case", "6*Omega1 - omega1"]) == 0
    err = capsys.readouterr().err
    assert "[1/2] loading paper-1links" in err and "[2/2] multiple-scales analysis of Eq. (36), case 6*Omega1" in err


def test_frc_design_shows_progress(monkeypatch, capsys):
    _as_terminal(monkeypatch)
    from motorlink.cli.commands import numeric

    monkeypatch.setattr(numeric, "paper_frequency_response", lambda design, case, harmonics=None: _Stand())
    assert cli.main(["frc", "paper-1links", "--case", "6*Omega1 - omega1"]) == 0
    assert "[2/2] frequency response of 6*Omega1 - omega1 by continuation" in capsys.readouterr().err


def test_elements_progress_not_shown_off_a_terminal(capsys):
    assert cli.main(["presets"]) == 0 and cli.main(["elements", "paper-1links"]) == 0
    assert "[1/2]" not in capsys.readouterr().err


def test_analyze_shows_every_stage(monkeypatch, tmp_path, capsys):
    _as_terminal(monkeypatch)
    import motorlink.reports.analyze as an

    def not_run(job, st):
        raise ConvergenceError("not run in this test")  # a known failure: the stage degrades

    for name in list(an._STAGE_FUNCS):
        monkeypatch.setitem(an._STAGE_FUNCS, name, not_run)
    assert cli.main(["analyze", "paper-1links", "--out", str(tmp_path / "out"), "--no-pdf"]) == 1
    err = capsys.readouterr().err
    n = len(an.STAGES) + 1
    for i, (_, title) in enumerate(an.STAGES, start=1):
        assert f"[{i}/{n}] {title} ..." in err
    assert f"[{n}/{n}] derivation report (LaTeX) ..." in err and f"done: {n} stages in" in err
