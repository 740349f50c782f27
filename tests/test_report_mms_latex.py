"""``motorlink mms DESIGN --latex FILE`` writes a document that compiles, and ``--case`` is honoured
(issue 14: the file had a raw ≈, an unescaped & in \\paragraph, 16-digit rationals, and
--case was ignored for designs)."""
from __future__ import annotations

import contextlib
import io
import json
import os
import re
import shutil
import subprocess

import pytest

from motorlink.cli import main

PDFLATEX = shutil.which("pdflatex")


@pytest.fixture(scope="module")
def mms_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("mms") / "mms.tex"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["mms", "paper-1links", "--case", "6*Omega1 - omega1", "--latex", str(out), "--json"]) == 0
    return out, json.loads(buf.getvalue())


@pytest.fixture(scope="module")
def mms_tex(mms_run):
    return mms_run[0]


def test_mms_reports_the_same_ranked_check_as_check(mms_run):
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["check", "paper-1links", "--json"]) == 0
    check = json.loads(buf.getvalue())
    mms = mms_run[1]["resonance_check"]
    assert len(mms["conditions"]) == len(check["conditions"])
    assert mms["ranking"] == check["ranking"]
    assert [c["risk"] for c in mms["conditions"]] == [c["risk"] for c in check["conditions"]]


def test_case_is_honoured_and_text_is_clean(mms_tex, capsys):
    tex = mms_tex.read_text(encoding="utf-8")
    assert tex.count(r"\section*{") == 1  # the one case asked for
    assert r"6\Omega_{1}-\omega_{1}\approx0" in tex
    body = tex[tex.index(r"\begin{document}"):]
    assert "≈" not in body and not re.search(r"[^\x00-\x7f]", body), "raw non-ASCII characters"
    assert not re.search(r"\d{9,}", body), "unrounded rationals"
    assert not re.search(r"(?<!\\)&", re.sub(r"\\begin\{aligned\}.*?\\end\{aligned\}", "", body, flags=re.S))


def test_it_compiles(mms_tex, tmp_path):
    if PDFLATEX is None:
        if os.environ.get("CI"):
            pytest.fail("CI is set but pdflatex is not installed")
        pytest.skip("pdflatex is not installed (apt-get install texlive-latex-base texlive-latex-recommended "
                    "texlive-fonts-recommended lmodern)")
    shutil.copy(mms_tex, tmp_path / "mms.tex")
    proc = subprocess.run([PDFLATEX, "-interaction=nonstopmode", "-halt-on-error", "mms.tex"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=180)
    assert proc.returncode == 0, proc.stdout[-3000:]
    assert (tmp_path / "mms.pdf").stat().st_size > 5000


def test_an_unknown_case_is_an_error(tmp_path, capsys):
    assert main(["mms", "paper-1links", "--case", "6*Omega1 - omega9", "--latex", str(tmp_path / "x.tex")]) == 1
    assert "expression" in capsys.readouterr().err
    assert not (tmp_path / "x.tex").exists()
