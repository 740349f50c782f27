"""Every script in examples/ runs to the end (issue 14: an example that crashed with an
ImportError after a rename went unnoticed).

Each example is run as a user would run it (a fresh interpreter, ``python examples/X.py``),
with its lightest settings and its figures written to a temporary folder, and must exit 0
and write the figures it announces.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))

#: Extra arguments per example (the lightest settings) and figures it must write.
ARGS = {
    "paper_example.py": (["paper-1links", "--quick"], ["material.png", "frequencies.png", "mms_cases.png",
                                                       "time_response.png"]),
    "numeric_duffing.py": ([], ["duffing_frc.png", "duffing_time.png", "parametric_duffing.png"]),
}


def test_every_example_is_listed():
    """A new example must be added to ARGS (so that it is run with known settings)."""
    assert EXAMPLES, "no examples found"
    assert sorted(p.name for p in EXAMPLES) == sorted(ARGS)


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs(script: Path, tmp_path: Path):
    args, figures = ARGS[script.name]
    env = dict(os.environ, MPLBACKEND="Agg", OPENBLAS_NUM_THREADS="1")
    proc = subprocess.run([sys.executable, str(script), *args, "--out", str(tmp_path)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"{script.name} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-5000:]}"
    missing = [f for f in figures if not (tmp_path / f).is_file()]
    assert not missing, f"{script.name} did not write {missing}; wrote {sorted(p.name for p in tmp_path.iterdir())}"
