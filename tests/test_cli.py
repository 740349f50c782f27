"""The command line: help texts, one-line errors, and the JSON shapes the issues fix."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from motorlink.cli import build_parser, main


def run_cli(*args: str) -> tuple[int, str, str]:
    """``python -m motorlink.cli ARGS`` in a fresh interpreter: exit status, stdout, stderr."""
    proc = subprocess.run([sys.executable, "-m", "motorlink.cli", *args], capture_output=True, text=True, timeout=300)
    return proc.returncode, proc.stdout, proc.stderr


def run_main(capsys, *args: str) -> tuple[int, str, str]:
    """``main(ARGS)`` in this process: what ``python -m motorlink.cli`` runs (``sys.exit(main())``),
    without the 3-4 s start-up of a fresh interpreter per call; the start-up path itself (the exit
    status and stderr of a real process) is checked by the first two error tests with :func:`run_cli`."""
    capsys.readouterr()
    rc = main(list(args))
    out, err = capsys.readouterr()
    return rc, out, err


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


@pytest.mark.parametrize("design, e_x_gpa, g_xz_gpa", [("paper-1links", 53.04, 10.10), ("paper-2links", 12.18, 19.70)])
def test_material_json_values(design, e_x_gpa, g_xz_gpa, capsys):
    # E_x and G_xz of the Chamis model with the compliance rule, to the four digits of
    # docs/validation.md (Section 2.2 of the paper, Eq. 9-14); the density is the rule of
    # mixtures of the T300 fibre and the epoxy: 0.6 * 1760 + 0.4 * 1360 = 1600 kg/m^3.
    assert main(["material", design, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["design"] == design and list(data["links"]) == ["crank", "coupler", "rocker"]
    for link in ("crank", "coupler", "rocker"):
        d = data["links"][link]
        assert len(d["stiffness_pa"]) == 6 and len(d["stiffness_pa"][0]) == 6
        assert d["axial_modulus_pa"] / 1e9 == pytest.approx(e_x_gpa, abs=0.006)
        assert d["shear_modulus_pa"] / 1e9 == pytest.approx(g_xz_gpa, abs=0.006)
        assert d["density_kg_m3"] == pytest.approx(0.6 * 1760 + 0.4 * 1360, rel=1e-12)
        assert (d["micromechanics"], d["axial_modulus_rule"]) == ("chamis", "compliance")


def test_material_text_shows_the_json_numbers(capsys):
    assert main(["material", "paper-1links"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "Effective braided-composite properties of design 'paper-1links'"
    assert lines[1].startswith("  crank    E_x =   53.044 GPa   G_xz =  10.099 GPa   rho =  1600.0 kg/m^3")


def test_design_materials_is_the_result_the_command_prints(capsys):
    import dataclasses

    from motorlink.design import load_design
    from motorlink.materials import design_materials, effective_material, material_report

    design = load_design("paper-2links")
    res = design_materials(design)
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.design_name = "x"
    assert [n for n, _ in res.links] == list(design.links)
    assert res.links[0][1] == effective_material(design.links["crank"].material)
    assert res.to_dict() == material_report(design)
    assert main(["material", "paper-2links"]) == 0
    assert capsys.readouterr().out == res.summary() + "\n"


def test_elements_pins_the_closed_form_entries(capsys):
    # The design's own numbers: a link of width b and thickness h (bending in the thickness) has
    # EA = E_x b h and EI = E_x b h^3 / 12; its elements are l / n long. The motor element's torsion
    # DOFs u3, u4 are joined by the shaft segment l13: GJ/l13 [[., -1], [-1, 1]] with J = pi d^4 / 32
    # (a uniform shaft in torsion; Przemieniecki, Theory of Matrix Structural Analysis, Sec. 5.4);
    # the trace of each beam element's k2 from its closed form.
    import math

    from motorlink.design import load_design
    from motorlink.materials import effective_material

    assert main(["elements", "paper-1links", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    design = load_design("paper-1links")
    for name, link in design.links.items():
        li = data["links"][name]
        e_x = effective_material(link.material).axial_modulus
        assert e_x / 1e9 == pytest.approx(53.04, abs=0.006)
        b, h = link.width, link.thickness
        assert li["elements"] == getattr(design.mesh, name)
        assert li["element_length_m"] == pytest.approx(link.length / li["elements"], rel=1e-14)
        assert li["EA_n"] == pytest.approx(e_x * b * h, rel=1e-12)
        assert li["EI_n_m2"] == pytest.approx(e_x * b * h**3 / 12, rel=1e-12)
        assert li["rho_a_kg_m"] == pytest.approx(1600.0 * b * h, rel=1e-12)
        # trace of the beam element k2 (Eq. 16): the linear bar EA/l [[1, -1], [-1, 1]] and the quintic
        # Hermite bending element EI/(70 l^3) with diagonal 1200, 384 l^2, 6 l^4 at each node (the closed
        # form tests/test_symbolic_beam.py checks entry by entry)
        le, ea, ei = link.length / li["elements"], e_x * b * h, e_x * b * h**3 / 12
        trace = 2 * ea / le + ei / (70 * le**3) * 2 * (1200 + 384 * le**2 + 6 * le**4)
        assert li["trace_k2"] == pytest.approx(trace, rel=1e-12)
    sh = design.motor.shaft
    gj_l13 = sh.shear_modulus * math.pi * sh.diameter**4 / 32 / sh.l13
    k1 = data["motor"]["stiffness_k1"]
    assert k1[3][3] == pytest.approx(gj_l13, rel=1e-12)
    assert k1[2][3] == k1[3][2] == pytest.approx(-gj_l13, rel=1e-12)
    assert data["motor"]["mass_m1"][0][0] == data["motor"]["mass_m1"][1][1]


def test_element_numbers_is_a_frozen_result_the_command_prints(capsys):
    import dataclasses

    from motorlink.analysis.elements import element_numbers
    from motorlink.design import load_design

    res = element_numbers(load_design("paper-1links"))
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.design_name = "x"
    assert main(["elements", "paper-1links"]) == 0
    assert capsys.readouterr().out == res.summary() + "\n"
    frame = res.to_frame()
    assert list(frame["link"]) == ["crank", "coupler", "rocker"]
    for b in res.beams:  # the consistent bar: m/3 + m/6 + m/6 + m/3 = rho A l_e
        assert b.element_mass == pytest.approx(b.mass_per_length * b.element_length, rel=1e-12)
        assert b.mass.shape == b.stiffness.shape == (8, 8)


def test_elements_text(capsys):
    assert main(["elements", "paper-1links"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("Element models (eccentricity series order 2, MMF space harmonic 1)\n")
    assert ("  crank: 1 beam element(s) of 210.0 mm, EA = 5.304e+06 N, EI = 11.05 N m^2, rho A = 0.16 kg/m; "
            "element mass 0.0336 kg") in out


def test_check_design_over_the_crank_cycle(capsys):
    # paper-1links over its crank cycle (every 5 deg, 3 modes; README "A short tour" and
    # docs/validation.md): 114 conditions, 7 of them excited by a term of Eq. (36), the top one
    # 6*Omega1 - omega1 at 6 * 4.8 = 28.8 Hz; the paper's two cases are not near resonance, their
    # detuning at crank angle 0 the hand arithmetic of the crank speed and `modes` at 0 deg.
    assert main(["check", "paper-1links", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    conds = data["conditions"]
    assert len(conds) == 114
    assert sum(1 for c in conds if c["forcing"]) == 7
    assert sorted(data["ranking"]) == list(range(114))
    top = conds[data["ranking"][0]]
    assert (top["expression"], top["type"], top["modes"]) == ("6*Omega1 - omega1", "super-harmonic", [1])
    assert top["excitation_hz"] == pytest.approx(6 * 4.8, rel=1e-12)
    assert data["risk_definition"].startswith("risk = a_peak * dwell")
    assert main(["modes", "paper-1links", "--angles", "0", "--count", "1", "--json"]) == 0
    f1 = json.loads(capsys.readouterr().out)["frequency_hz"][0][0]
    off = {c["expression"]: c for c in data["not_near_resonance"]}
    assert set(off) == {"10*Omega1 - omega1", "Omega0 - Omega1 - omega1"}
    assert off["10*Omega1 - omega1"]["detuning_hz"] == pytest.approx(10 * 4.8 - f1, abs=1e-6)
    assert off["Omega0 - Omega1 - omega1"]["detuning_hz"] == pytest.approx(50 - 4.8 - f1, abs=1e-6)
    assert off["10*Omega1 - omega1"]["relative_detuning"] == pytest.approx((48 - f1) / f1, rel=1e-6)
    assert main(["check", "paper-1links", "--top", "3"]) == 0
    text = capsys.readouterr().out
    assert "114 conditions (super-harmonic 13, primary 1, combination 97, internal 3), ranked by risk" in text
    assert "   1   6  super-harmonic   6*Omega1 - omega1 " in text
    assert "... 4 more (super-harmonic 4), risk ≤ 3.2 % of the top; 107 not excited" in text
    assert "paper case 10*Omega1 - omega1: not near resonance at the operating speed (σ = +16.33 Hz" in text


def test_check_of_given_frequencies_json_shape(capsys):
    # moved from tests/test_resonance.py (the library's second check command is gone)
    from motorlink.perturbation.resonance import RESONANCE_TYPES

    assert main(["check", "--frequencies", "47,153,269", "--omega0", "50", "--omega1", "4.8", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"conditions", "multiple", "ranking", "risk_definition"}
    assert sorted(out["ranking"]) == list(range(len(out["conditions"])))
    assert out["risk_definition"] is None  # frequencies only: no forcing, no risk
    required = {"type", "expression", "modes", "excitation_hz", "natural_hz", "detuning_hz", "relative_detuning",
                "dwell_fraction", "smallest_detuning", "forcing", "risk"}
    for c in out["conditions"]:
        assert required <= set(c)
        assert c["type"] in RESONANCE_TYPES
        assert isinstance(c["modes"], list) and all(isinstance(m, int) and m >= 1 for m in c["modes"])
        for k in ("excitation_hz", "natural_hz", "detuning_hz", "relative_detuning"):
            assert isinstance(c[k], float)
    assert isinstance(out["multiple"], list)
    assert all(isinstance(g, list) and all(isinstance(i, int) for i in g) for g in out["multiple"])
    by = {c["expression"]: c for c in out["conditions"]}
    # hand arithmetic: 10 * 4.8 - 47 = 1 Hz, 50 - 4.8 - 47 = -1.8 Hz
    assert by["10*Omega1 - omega1"]["detuning_hz"] == pytest.approx(1.0, abs=1e-12)
    assert by["Omega0 - Omega1 - omega1"]["detuning_hz"] == pytest.approx(-1.8, abs=1e-12)


def test_check_of_given_frequencies_text(capsys):
    assert main(["check", "--frequencies", "47,153,269", "--omega0", "50", "--omega1", "4.8", "--all"]) == 0
    txt = capsys.readouterr().out
    assert txt.startswith("Resonance check (Eq. 37, conditions (1)-(7)): Omega0 = 50 Hz, Omega1 = 4.8 Hz, "
                          "natural frequencies [47, 153, 269] Hz, kmax = 12, tolerance = 5 %\n")
    assert "10*Omega1 - omega1" in txt and "multiple" in txt


def test_check_one_function_for_designs_and_frequencies():
    from motorlink.cli.commands.check import check_report
    from motorlink.errors import DesignError

    with pytest.raises(DesignError, match="give a DESIGN or --frequencies"):
        check_report(None)
    with pytest.raises(DesignError, match="--omega0 is required"):
        check_report(None, frequencies=[47.0])
    report, off = check_report(None, frequencies=[47.0, 153.0, 269.0], omega0_hz=50.0, omega1_hz=4.8)
    assert off == [] and report.kmax == 12 and not report.has_forcing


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
def test_check_bad_input_is_reported(args, capsys):
    rc, out, err = run_main(capsys, *args)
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
    from motorlink.cli.common import is_design as _is_design
    from motorlink.design import write_preset

    assert _is_design("paper-1links")
    design_file = write_preset("paper-2links", tmp_path / "d.toml")
    assert _is_design(str(design_file))
    assert not _is_design("examples/oscillators/duffing_primary.toml")
    assert not _is_design("duffing")


def test_frc_of_a_design_needs_a_case(capsys):
    rc, out, err = run_main(capsys, "frc", "paper-1links")
    assert rc == 1 and "--case" in err and "Traceback" not in err


@pytest.mark.parametrize("args", [["backbone", "duffing", "--amplitude", "-1"],
                                  ["backbone", "duffing", "--amplitude", "nan"],
                                  ["backbone", "duffing", "--mode", "-1"]])
def test_backbone_bad_input_is_refused(args, capsys):
    rc, out, err = run_main(capsys, *args)
    assert rc == 1 and "backbone:" in err and "Traceback" not in err


def test_python_dash_m_motorlink_and_light_commands():
    # `python -m motorlink` is the command; `presets` imports none of the engines (the command
    # modules are imported when their command runs, motorlink.cli.entry._handler)
    proc = subprocess.run([sys.executable, "-m", "motorlink", "--version"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip() == __import__("motorlink").__version__
    code = ("import sys; from motorlink.cli import main; rc = main(['presets']); "
            "print(rc, sorted(m for m in ('casadi', 'sympy', 'dask', 'xarray') if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.stdout.splitlines()[-1] == "0 []", proc.stdout + proc.stderr


def test_a_bug_is_an_internal_error_with_exit_status_2(monkeypatch, capsys):
    from motorlink.cli.commands import design

    def broken(args):
        raise TypeError("unsupported operand")

    monkeypatch.setattr(design, "presets", broken)
    assert main(["presets"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[0] == "motorlink presets: internal error: unsupported operand"
    assert err[1].startswith("hint: this is a bug in motorlink; run with --debug")
    assert main(["--debug", "presets"]) == 2
    assert "Traceback" in capsys.readouterr().err
