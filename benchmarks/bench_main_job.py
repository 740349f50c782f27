"""Benchmark of the main job, ``motorlink analyze paper-1links`` (issue 15, goal 5).

Run with ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_main_job.py [--full] [--repeats N]
[--baseline REV]``. Goal: warm (symbolic element cache filled) ``--quick`` <= 10 s and the full
run <= 30 s, single-threaded.

The job runs as a user runs it, one process per run (``--no-pdf``, so the LaTeX build is left
out), and each stage's time is read from the run's ``summary.json`` (``timings_s``); "report" is
the rest of ``timings_s["total"]`` (HTML and LaTeX source), "start-up" the wall time outside it
(imports, CLI, moving the output folder into place). The runs write and read Python's bytecode
cache as an installed package does (``PYTHONDONTWRITEBYTECODE`` is removed from their environment).
The previous method is motorlink itself at the git revision ``--baseline`` (default: the last
commit before the speed-ups of issue 15, :data:`BASELINE`), unpacked with ``git archive`` into a
temporary folder and run the same way IN THE SAME RUN, so the ratios compare like with like on
the same machine and load. Every run is preceded by one untimed warm-up run per version (it
fills the element cache of that version's sources). Prints medians of the repeats per stage,
the ratio previous/now, and whether the results (summary.json without timings and paths) agree
to 1e-9 relative.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The commit before the speed-ups of issue 15 goal 5 (the previous method).
BASELINE = "3039432"
#: Goal of issue 15, goal 5 [s]: warm quick run, full run.
GOALS = {"quick": 10.0, "full": 30.0}
#: Keys of summary.json that hold timings or paths, not results.
VOLATILE = {"timings_s", "seconds", "out_dir", "figures", "tables", "report", "reports", "generated",
            "created", "path", "paths", "files", "output", "outputs", "version", "motorlink_version", "elapsed_s",
            "report_seconds"}

_LAUNCH = ("import sys; from motorlink.cli import main; sys.argv = ['motorlink'] + sys.argv[1:]; "
           "sys.exit(main())")


def _source_tree(rev: str, where: Path) -> Path:
    """``src`` of revision ``rev`` unpacked under ``where`` (git archive)."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "src"], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(where)], input=archive, check=True)
    return where / "src"


def _run(src: Path | None, quick: bool, out: Path) -> tuple[float, dict]:
    """One ``motorlink analyze`` in a fresh process; (wall seconds, summary.json)."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MPLBACKEND="Agg")
    # as an installed package runs: Python's bytecode cache is written by the warm-up run and read
    # afterwards (an environment that sets PYTHONDONTWRITEBYTECODE, as this machine's does, would
    # otherwise compile motorlink's ~130 modules from source in every run: 1-3 s of start-up)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    if src is not None:
        env["PYTHONPATH"] = str(src)
    cmd = [sys.executable, "-c", _LAUNCH, "analyze", "paper-1links", "--no-pdf", "--out", str(out)]
    if quick:
        cmd.insert(cmd.index("--no-pdf"), "--quick")
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"analyze failed ({'baseline' if src else 'current'}): {proc.stderr[-2000:]}")
    return wall, json.loads((out / "summary.json").read_text())


def _strip(obj):
    if isinstance(obj, dict):
        return {k: _strip(v) for k, v in obj.items() if k not in VOLATILE}
    if isinstance(obj, list):
        return [_strip(v) for v in obj]
    return obj


def compare(a, b, rtol: float = 1e-9, path: str = "") -> list[str]:
    """Differences between two summary.json trees (numbers to ``rtol`` relative)."""
    out: list[str] = []
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{path}/{k}: only in {'previous' if k in a else 'current'}")
            else:
                out += compare(a[k], b[k], rtol, f"{path}/{k}")
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: {len(a)} vs {len(b)} entries")
        else:
            for i, (x, y) in enumerate(zip(a, b)):
                out += compare(x, y, rtol, f"{path}[{i}]")
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        if not (a == b or (math.isnan(a) and math.isnan(b)) or abs(a - b) <= rtol * max(abs(a), abs(b))):
            out.append(f"{path}: {a!r} vs {b!r}")
    elif a != b:
        out.append(f"{path}: {str(a)[:80]!r} vs {str(b)[:80]!r}")
    return out


def _stages(wall: float, summary: dict) -> dict[str, float]:
    """Seconds per stage, the report (``total`` minus the stages) and the start-up (wall minus ``total``)."""
    t = {k: float(v) for k, v in summary.get("timings_s", {}).items()}
    total = t.pop("total", sum(t.values()))
    t["report"] = max(0.0, total - sum(t.values()))
    t["start-up (imports, CLI)"] = max(0.0, wall - total)
    t["total (wall)"] = wall
    return t


def bench(kind: str, repeats: int, baseline_src: Path | None, tmp: Path) -> None:
    quick = kind == "quick"
    versions = {"now": None} if baseline_src is None else {"previous": baseline_src, "now": None}
    times: dict[str, list[dict[str, float]]] = {v: [] for v in versions}
    summaries: dict[str, dict] = {}
    for v, src in versions.items():  # warm-up: fills the element cache of that version
        _run(src, quick, tmp / f"{kind}_{v}_warm")
    for r in range(repeats):
        for v, src in versions.items():  # interleaved: the same load for both
            wall, summary = _run(src, quick, tmp / f"{kind}_{v}_{r}")
            times[v].append(_stages(wall, summary))
            summaries[v] = summary
    med = {v: {k: statistics.median(run[k] for run in rows) for k in rows[0]} for v, rows in times.items()}
    names = list(med["now"])
    print(f"\nmain job, {kind} run (motorlink analyze paper-1links{' --quick' if quick else ''} --no-pdf), "
          f"median of {repeats}, warm, single-threaded:")
    head = f"  {'stage':24s} {'now [s]':>9s}"
    if "previous" in med:
        head += f" {'previous [s]':>13s} {'previous/now':>13s}"
    print(head)
    for k in names:
        line = f"  {k:24s} {med['now'][k]:9.2f}"
        if "previous" in med:
            p = med["previous"].get(k, float("nan"))
            line += f" {p:13.2f} {p / med['now'][k] if med['now'][k] > 0 else float('nan'):13.2f}"
        print(line)
    if "previous" in med:
        print("  (a stage's work may sit elsewhere in the other version, e.g. figures drawn in the report phase:"
              " compare the totals)")
    total = med["now"]["total (wall)"]
    goal = GOALS[kind]
    print(f"  goal: {kind} run <= {goal:g} s: {'met' if total <= goal else f'MISSED by {total - goal:.1f} s'}")
    if "previous" in summaries:
        diffs = compare(_strip(summaries["previous"]), _strip(summaries["now"]))
        print("  results (summary.json without timings and paths) equal to 1e-9 relative: "
              + ("yes" if not diffs else f"NO, {len(diffs)} differences:"))
        for d in diffs[:20]:
            print("    " + d)


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="also the full run (not only --quick)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--baseline", default=BASELINE, help="git revision of the previous method ('' : none)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench_main_job_") as d:
        tmp = Path(d)
        base = None
        if args.baseline:
            (tmp / "baseline").mkdir()
            base = _source_tree(args.baseline, tmp / "baseline")
        for kind in ("quick", "full") if args.full else ("quick",):
            bench(kind, args.repeats, base, tmp)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
