"""The README's promises hold: its Python example runs, its shown `check` outputs are what the
commands print, and it says where the paper, its reading notes and TeX come from (issue 14)."""
from __future__ import annotations

import contextlib
import io
import re
import sys
from pathlib import Path

import pytest

from motorlink.cli import main

import background_runs
from figure_checks import assert_png

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _api_example() -> str:
    """The first Python block of the section '## From Python' (the API example)."""
    assert "\n## From Python\n" in README, "the README has no section '## From Python'"
    section = README.split("\n## From Python\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert blocks, "no Python block under '## From Python'"
    return blocks[0]


#: ``python example.py`` (the README's API example) in a fresh interpreter, in its own folder, started
#: early in the background once the session's cache holds the element models (tests/background_runs.py).
EXAMPLE_JOB = background_runs.job(
    "README example", lambda folder: [sys.executable, "example.py"],
    prepare=lambda folder: (folder / "example.py").write_text(_api_example(), encoding="utf-8"),
    needs_element_models=True, timeout=900)


@pytest.mark.background("README example")
def test_python_example_runs():
    proc = EXAMPLE_JOB.result()
    tmp_path = EXAMPLE_JOB.folder
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "rank" in proc.stdout and "ModeSweep" in proc.stdout
    assert_png(tmp_path / "frc.png")  # this test is about the file the README's example writes
    assert not (tmp_path / "frc.pdf").exists()  # --plot x.png / .plot("x.png") writes what it says


def _shown(command: str) -> list[str]:
    """The lines the README shows under ``$ motorlink COMMAND`` (up to the next ``$``)."""
    block = README.split("$ motorlink " + command, 1)[1].split("\n", 1)[1]
    lines = []
    for ln in block.splitlines():
        if ln.startswith("$") or ln.startswith("```"):
            break
        lines.append(ln)
    return lines


@pytest.mark.parametrize("command", ["check paper-1links --top 3",
                                     "check --frequencies 47,153,269 --omega0 50 --omega1 4.8 --all"])
def test_shown_check_output_is_true(command):
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(command.split()) == 0
    out = [" ".join(x.split()) for x in buf.getvalue().splitlines()]
    shown = _shown(command)
    for ln in shown:
        text = ln.split("#")[0] if ln.startswith("$") else ln
        text = re.sub(r"\s*(\.\.\.|…)\s*$", "", text).strip()
        if not text or text == "...":
            continue
        norm = " ".join(text.split())
        assert any(o.startswith(norm) or norm in o for o in out), f"README shows {ln!r}; the command prints:\n" + \
            "\n".join(out[:14])


def test_readme_cites_the_paper_notes_and_tex():
    assert "Analysis of nonlinear vibration of a motor-linkage mechanism system" in README
    assert (ROOT / "docs" / "paper_notes.md").is_file() and "docs/paper_notes.md" in README
    for line in ("apt-get install texlive-latex-base", "brew install --cask mactex-no-gui",
                 "winget install MiKTeX.MiKTeX"):
        assert line in README, line
    # every "paper note N" cited in the docs exists in the notes
    notes = (ROOT / "docs" / "paper_notes.md").read_text(encoding="utf-8")
    numbers = {int(n) for n in re.findall(r"(?m)^(\d+)\. \*\*", notes)}
    cited = (ROOT / "docs" / "assumptions.md").read_text(encoding="utf-8")
    for a, b in re.findall(r"paper notes? (\d+)(?:[-–](\d+))?", cited):
        for n in range(int(a), int(b or a) + 1):
            assert n in numbers, f"docs/assumptions.md cites paper note {n}, which docs/paper_notes.md lacks"
    assert "NOTES" not in cited


def test_readme_material_and_modes_outputs_are_true():
    """The shown `material` and `modes` lines equal what the commands print now."""
    from motorlink.cli import main as cli_main
    import contextlib
    import io

    text = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    for argv, marker in ((["material", "paper-1links"], "  crank    E_x ="),
                         (["modes", "paper-1links", "--angles", "0:360:45", "--count", "5"], "        0.0 ")):
        shown = next(line for line in text.splitlines() if line.startswith(marker))
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            cli_main(argv)
        printed = next(line for line in buf.getvalue().splitlines() if line.startswith(marker))
        assert printed == shown, (argv, printed, shown)
