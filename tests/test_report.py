"""Tests of the main job ``motorlink analyze`` (reports/analyze.py) and the LaTeX report (reports/latex.py).

One quick run of the paper's 1-links design is shared by the session (tests/conftest.py) (about 30-40 s on two
slow cores); its report is compiled for real with pdflatex.
"""
from __future__ import annotations

import json
import math
import os
import shutil

import numpy as np
import pandas as pd
import pytest
import sympy as sp

from motorlink.errors import ConvergenceError, DesignError
from motorlink.analysis import design_modal as DM
from motorlink.reports import analyze as A
from motorlink.reports import latex as L

PDFLATEX = shutil.which("pdflatex")


def _need_pdflatex() -> None:
    """pdflatex is required on CI (the environment variable CI is set); elsewhere a missing
    pdflatex skips the compile tests with this reason."""
    if PDFLATEX is None:
        if os.environ.get("CI"):
            pytest.fail("CI is set but pdflatex is not installed: install texlive-latex-base, "
                        "texlive-latex-recommended, texlive-fonts-recommended, lmodern")
        pytest.skip("pdflatex is not installed (apt-get install texlive-latex-base texlive-latex-recommended "
                    "texlive-fonts-recommended lmodern); the test runs, and is required, when CI is set")


@pytest.fixture(scope="module")
def quick(paper_quick_analysis):
    return paper_quick_analysis  # one quick run of the session (tests/conftest.py)


# ------------------------------------------------------------------------------ the run
def test_quick_run_writes_report_figures_tables_and_summary(quick):
    out = quick.out_dir
    assert (out / "report.tex").is_file()
    assert quick.figures, "no figure was written"
    for name, stem in quick.figures.items():  # real files of each format, not placeholders
        assert stem.with_suffix(".pdf").read_bytes()[:5] == b"%PDF-", name
        assert stem.with_suffix(".png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert b"<svg" in stem.with_suffix(".svg").read_bytes()[:400], name
    for name, path in quick.tables.items():
        frame = pd.read_csv(path)
        assert len(frame) > 0 or name == "resonance_multiple", name
    for required in ("material", "frequencies_with_motor", "frequencies_without_motor", "modal",
                     "resonance_conditions", "frequency_factors", "time_response_coupler_midpoint"):
        assert required in quick.tables, required
    for required in ("frequencies_over_cycle", "mode_shapes", "assembled_structure", "modal_forcing",
                     "time_response_coupler_midpoint"):
        assert required in quick.figures, required


def test_every_stage_ran_on_the_paper_design(quick):
    failed = {s.name: s.reason for s in quick.stages if not s.ok}
    assert not failed, failed
    assert [s.name for s in quick.stages] == [n for n, _ in A.STAGES]


def test_summary_json_has_the_headline_numbers(quick):
    d = json.loads((quick.out_dir / "summary.json").read_text())
    for key in ("design", "material", "frequencies_hz", "resonance", "cases", "timings_s", "stages", "stages_run",
                "paper_frequencies_hz", "outputs"):
        assert key in d, key
    assert set(d["material"]) == {"crank", "coupler", "rocker"}
    for v in d["material"].values():  # Chamis E_x, G_xz of the 1-links braid (docs/validation.md)
        assert v["E_x_gpa"] == pytest.approx(53.04, abs=0.005) and v["G_xz_gpa"] == pytest.approx(10.10, abs=0.005)
    for kind in ("with_motor", "without_motor"):
        modes = d["frequencies_hz"][kind]
        assert {"mode1", "mode2", "mode3"} <= set(modes)
        for m in modes.values():
            assert 0 < m["min"] <= m["at_0_deg"] <= m["max"]
    assert d["paper_frequencies_hz"] == [47.0, 153.0, 269.0]  # paper Section 4, 1-links
    assert d["resonance"]["count"] == len(d["resonance"]["conditions"]) == 114  # as `motorlink check` (validation)
    assert d["resonance"]["by_type"] == {"super-harmonic": 13, "primary": 1, "combination": 97, "internal": 3}
    assert set(d["stages_run"]) == {n for n, _ in A.STAGES}
    assert d["timings_s"]["total"] > 0
    exprs = [c["expression"] for c in d["cases"]]
    assert "10*Omega1 - omega1" in exprs and "Omega0 - Omega1 - omega1" in exprs  # the paper's 1-links cases


def test_summary_frequencies_match_the_csv_tables(quick):
    d = json.loads((quick.out_dir / "summary.json").read_text())
    frame = pd.read_csv(quick.tables["frequencies_with_motor"])
    assert math.isclose(frame["f1_hz"].min(), d["frequencies_hz"]["with_motor"]["mode1"]["min"], rel_tol=1e-12)
    assert math.isclose(frame["f3_hz"].max(), d["frequencies_hz"]["with_motor"]["mode3"]["max"], rel_tol=1e-12)


def test_terminal_summary_says_where_the_outputs_are(quick):
    text = quick.summary()
    assert str(quick.out_dir) in text and "report.tex" in text and "summary.json" in text
    assert "E_x" in text and "resonance conditions" in text


def test_result_to_frame_and_plot(quick, tmp_path):
    frame = quick.to_frame()
    assert list(frame["stage"]) == [n for n, _ in A.STAGES]
    quick.plot(tmp_path / "stages")
    assert (tmp_path / "stages.png").is_file()


# ------------------------------------------------------------------------------ the report
def test_report_carries_the_paper_equation_numbers_and_sections(quick):
    tex = (quick.out_dir / "report.tex").read_text()
    for tag in ("1", "2", "4", "7", "8", "14", "16", "18", "20", "28", "34", "36", "37"):
        assert rf"\tag{{{tag}}}" in tex, tag
    for section in ("The design", "Element models derived by SymPy", "The assembled system",
                    "Natural frequencies over the crank cycle", "Modal equations", "Frequency factors",
                    "Multiple scales", "Time response", "The paper's numbers beside ours", "Assumptions"):
        assert section in tex, section
    # the published 1-links frequencies beside ours at crank angle 0 and over the cycle (Table tab:paper)
    assert r"$\omega_1$ & 47 & 31.7 & 25.7--33.5 &" in tex
    assert r"$\omega_2$ & 153 &" in tex and r"$\omega_3$ & 269 &" in tex


def test_report_compiles_with_pdflatex_without_errors_or_wide_overfull_boxes(quick):
    _need_pdflatex()
    pdf, log, reason = L.compile_pdf(quick.out_dir / "report.tex", PDFLATEX)
    assert pdf is not None and pdf.stat().st_size > 50_000, reason
    assert L.latex_errors(log) == []
    wide = [w for w in L.overfull_boxes(log) if w > 20.0]
    assert wide == [], f"overfull boxes above 20 pt: {wide}"
    assert "Undefined control sequence" not in log


# ------------------------------------------------------------------------------ escaping
@pytest.mark.parametrize(
    "text, expected",
    [
        ("a_b", r"a\_b"),
        ("50% & #1", r"50\% \& \#1"),
        ("{x}^~", r"\{x\}\textasciicircum{}\textasciitilde{}"),
        ("c:\\dir", r"c:\textbackslash{}dir"),
        ("$5", r"\$5"),
        ("Ω1 ≈ ω1", r"$\Omega$1 $\approx$ $\omega$1"),
        ("30°", r"30\textdegree{}"),
    ],
)
def test_latex_escape(text, expected):
    assert L.latex_escape(text) == expected


def test_latex_escape_keeps_unknown_characters_visible():
    assert L.latex_escape("a\u2603b") == "a[U+2603]b"  # a snowman is shown by its code point, never dropped
    assert L.latex_escape("déjà ÷") == r"déjà $\div$"  # accented Latin letters pass to inputenc


def test_odd_design_names_compile(tmp_path):
    _need_pdflatex()
    names = ["my_design #1 & 50% {test}", "α=30°, Ω0≈ω1 — $x^2$ ~ \\path", "naïve—déjà vu"]
    body = "\n".join(r"\section{" + L.latex_escape(n) + "}" + L.latex_escape(n) + r"\par" for n in names)
    tex = tmp_path / "odd.tex"
    tex.write_text(r"\documentclass{article}\usepackage[T1]{fontenc}\usepackage[utf8]{inputenc}"
                   r"\usepackage{lmodern}\usepackage{textcomp}\begin{document}" + body + r"\end{document}",
                   encoding="utf-8")
    pdf, log, reason = L.compile_pdf(tex, PDFLATEX, runs=1)
    assert pdf is not None, reason
    assert L.latex_errors(log) == []


def test_markdown_to_latex():
    assert L.markdown_to_latex("use `a_b` and **bold**") == r"use \texttt{a\_b} and \textbf{bold}"


def test_default_output_dir_is_file_safe(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)

    class D:
        name = "my design/with:odd*chars"

    p = A.default_output_dir(D())
    assert p.parent == tmp_path / "reports"
    assert "/" not in p.name and ":" not in p.name and "*" not in p.name


# ------------------------------------------------------------------------------ math layout
def test_long_sums_are_split_into_lines_that_fit():
    x = sp.symbols("x1:40")
    expr = sum(sp.Rational(k + 1, 7) * s ** 2 for k, s in enumerate(x))
    tex = L.math_display("S", expr, tag="99")
    assert r"\begin{aligned}" in tex and r"\tag{99}" in tex
    rows = tex.split(r"\\")
    assert len(rows) >= 3
    for row in rows:
        assert L.visible_width(row.replace("&", "")) <= L.LINE_WIDTH + 12


def test_a_wide_single_term_is_scaled_not_cut():
    x = sp.symbols("y1:60")
    expr = sp.Mul(*x, evaluate=False)
    tex = L.math_display("P", expr)
    assert r"\resizebox" in tex


def test_visible_width_counts_the_wider_part_of_a_fraction():
    assert L.visible_width(r"\frac{abcdef}{g}") < L.visible_width("abcdefg")
    assert L.visible_width(r"\cos{\left(x \right)}") > L.visible_width("x") + 2


def test_overfull_boxes_and_errors_are_read_from_a_log():
    log = ("Overfull \\hbox (23.5pt too wide) in paragraph at lines 1--2\n"
           "Overfull \\hbox (1.2pt too wide) detected at line 9\n! Undefined control sequence.\n")
    assert L.overfull_boxes(log) == [23.5, 1.2]
    assert L.latex_errors(log) == ["! Undefined control sequence."]


def test_read_assumptions_parses_the_entries(tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "assumptions.md").write_text(
        "# Assumptions\n\n### Beam\n- Paper: Eq. (12)\n- Says: u', w'\n- We do: Euler-Bernoulli,\n  with curvature\n"
        "- Why: bending\n\n### Other\n- Paper: none\n- We do: x\n", encoding="utf-8")
    entries, where = L.read_assumptions(tmp_path)
    assert where == "docs/assumptions.md"
    assert [e["title"] for e in entries] == ["Beam", "Other"]
    assert entries[0]["we_do"] == "Euler-Bernoulli, with curvature"
    assert entries[0]["paper"] == "Eq. (12)"


# ------------------------------------------------------------------------------ multiple scales
def _one_mode_modal(omega: float, xi: float, F: float, phase: float, k: int, N: int = 12):
    """A ModalSystem with one mode and only the self-excitation harmonic k (no coupling terms)."""
    from motorlink.model.modal import ModalSystem

    F0D = np.zeros((N, 1), dtype=complex)
    F0D[k - 1, 0] = F * np.exp(1j * phase)
    z = np.zeros((3, 1, 1))
    return ModalSystem(omega=np.array([omega]), xi=np.array([xi]), phi=np.ones((1, 1)), F0D=F0D,
                       F0D_mean=np.zeros(1), K01=z, K0eps=z.copy(), phiT_M_Ueps=np.zeros(1),
                       Ueps1_phi=np.zeros(1), crank_speed=2 * math.pi * 4.8, magnetic_frequency=2 * math.pi * 50,
                       angle=0.0, matrices="frozen")


def test_case_relation_solves_for_the_excitation():
    rel, var, c = DM.case_relation((0, 10, -1, 0, 0), 3)
    assert var == "Omega1" and c == 10
    eps, sigma, w1, O1 = sp.symbols("eps sigma omega1 Omega1", real=True)
    loc = {"eps": eps, "sigma": sigma, "omega1": w1, "Omega1": O1}
    lhs, rhs = rel.split("=")
    assert sp.simplify(sp.sympify(rhs, locals=loc) - (w1 + eps * sigma) / 10) == 0
    rel, var, _ = DM.case_relation((1, -1, -1, 0, 0), 3)
    assert var == "Omega0"
    assert sp.simplify(sp.sympify(rel.split("=")[1], locals=loc) - (O1 + w1 + eps * sigma)) == 0
    with pytest.raises(DesignError):
        DM.case_relation((0, 0, 0), 1)


def test_super_harmonic_response_matches_the_linear_oscillator_textbook_result():
    """Nayfeh & Mook (1979) Sec. 4.1: for x'' + 2 mu x' + w^2 x = F cos(Omega t), Omega = w + sigma,
    first-order multiple scales gives a^2 (mu^2 + sigma^2) = (F / 2w)^2; the exact steady amplitude is
    F / sqrt((w^2 - Omega^2)^2 + (2 mu Omega)^2)."""
    from motorlink.perturbation.mms import solvability_conditions

    w, xi, F, k = 2 * math.pi * 28.0, 0.02, 50.0, 6
    modal = _one_mode_modal(w, xi, F, 0.3, k)
    system, symbols = DM.symbolic_modal_oscillators(modal, (1,), (k,))
    rel, _, _ = DM.case_relation((0, k, -1), 1)
    sol = solvability_conditions(system, rel)
    assert sol.autonomous  # the report's symbolic derivation of the same case
    # the curve of the one Eq. (36) mapping (analysis.design_modal), force held at its value
    case = DM.design_case(f"{k}*Omega1 - omega1 ≈ 0", [(0, k, -1)], "test", "super-harmonic")
    out = DM.analyze_case(DM.modal_coefficients(modal), case, force_scale=1.0, span=0.03)
    sigma, amp = np.asarray(out.curve["sigma"], float), np.asarray(out.curve["a"], float)
    mu = xi * w
    textbook = (F / (2 * w)) / np.sqrt(mu ** 2 + sigma ** 2)
    np.testing.assert_allclose(amp, textbook, rtol=1e-6)
    assert np.all(out.curve["stable"])  # a damped linear oscillator: every steady state is stable
    Om = w + sigma
    exact = F / np.sqrt((w ** 2 - Om ** 2) ** 2 + (2 * mu * Om) ** 2)
    np.testing.assert_allclose(amp, exact, rtol=0.03)  # first-order accuracy near resonance


def test_symbolic_modal_oscillators_rejects_modes_out_of_range():
    modal = _one_mode_modal(100.0, 0.02, 1.0, 0.0, 3)
    with pytest.raises(DesignError, match="modes"):
        DM.symbolic_modal_oscillators(modal, (2,), (3,))


# ------------------------------------------------------------------------------ degradation and input
def test_a_failing_stage_is_marked_not_computed_and_the_run_continues(tmp_path, monkeypatch):
    def boom(job, st):
        raise ConvergenceError("simulated failure of the model stage")

    from dataclasses import replace

    from motorlink.design import load_design

    monkeypatch.setitem(A._STAGE_FUNCS, "modes", boom)
    odd = replace(load_design("paper-2links"), name="paper-2links #2 & 50% {odd}_name~^\\ Ω≈ω")
    result = A.run_analysis(odd, tmp_path / "out", quick=True, pdf=False, progress=False)
    assert result.ran("material") and result.ran("elements")
    assert not result.ran("modes") and "simulated failure" in result.stage("modes").reason
    assert not result.ran("resonance") and "needs the stage 'modes'" in result.stage("resonance").reason
    d = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert "modes" in d["stages_not_computed"] and "material" in d["stages_run"]
    assert d["paper_frequencies_hz"] == [54.0, 177.0, 313.0]  # NOTES.md item 15: 54 Hz for 2-links
    tex = (tmp_path / "out" / "report.tex").read_text()
    assert r"\notcomputed{" in tex and "simulated failure of the model stage" in tex
    assert L.latex_escape(odd.name) in tex  # the odd design name, escaped, in title and text
    if PDFLATEX or os.environ.get("CI"):
        _need_pdflatex()
        pdf, log, reason = L.compile_pdf(tmp_path / "out" / "report.tex", PDFLATEX, runs=1)
        assert pdf is not None, reason
        assert L.latex_errors(log) == []


def test_bad_arguments_raise_clear_errors(tmp_path):
    with pytest.raises(DesignError, match="pdf"):
        A.run_analysis("paper-1links", tmp_path, pdf="yes")
    with pytest.raises(DesignError):
        A.run_analysis("no-such-design-preset", tmp_path, pdf=False, quick=True, progress=False)
