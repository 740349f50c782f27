"""``motorlink mms FILE --latex`` writes a complete document that compiles (issue 14)."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from motorlink.cli.commands.mms import mms_command

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "oscillators"


@pytest.mark.parametrize("name", ["duffing_primary.toml", "mathieu.toml", "internal_resonance_saturation.toml"])
def test_mms_file_latex_compiles(name, tmp_path):
    src = EXAMPLES / name
    if not src.exists():
        pytest.fail(f"example {name} is missing")
    out = tmp_path / "d.tex"
    mms_command(src, latex_path=out)
    text = out.read_text(encoding="utf-8")
    assert text.startswith("\\documentclass") and text.rstrip().endswith("\\end{document}")
    if shutil.which("pdflatex") is None:
        return  # CI installs TeX (.ci/run); without it the structure is what can be checked
    r = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", out.name], cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout[-2000:]
    assert (tmp_path / "d.pdf").exists()
