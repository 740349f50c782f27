"""Benchmark of the main job's writer: figures, report.tex and report.html (issue 15, goal 5).

Run with ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_report_writer.py [--repeats N]
[--baseline REV]``. The quick job of paper-1links runs once; then its writer (everything
``motorlink analyze`` does after the stages: figures, CSV tables, report.tex, report.html,
summary.json; no pdflatex) runs ``N`` times in each of three ways, in the same process:

* previous: ``reports/plotting/style.py`` and ``reports/html.py`` of revision ``REV``
  (default :data:`BASELINE`, before this work), loaded from ``git show``, no figure cache;
* cold: the current writer with the figure cache off (``MOTORLINK_FIGURE_CACHE=0``), the
  shared mathtext and the MathML memo emptied before each run: every figure drawn;
* warm: the current writer with a figure cache (a temporary folder) that the first, untimed,
  run filled: what a second ``motorlink analyze`` of the same design does;
* png: as cold, with ``--figure-formats png`` (PNGs only, the reports use them; not compared).

Prints medians (CPU seconds of the process, and wall seconds) of the writer and its parts,
the ratios previous/cold and previous/warm, and the cold drawing per figure and per format
(layout, PNG, PDF, SVG). CPU time is the measure that other programs on the machine disturb
least; the goal is a writer >= 4x faster than the previous one. Checks that every run wrote
the same files: PNGs pixel-identical to the previous writer's, PDFs byte-identical (with
``SOURCE_DATE_EPOCH``), SVGs and report.html identical once the random SVG ids are taken out,
report.tex identical but for its date line.
"""
from __future__ import annotations

import argparse
import collections
import importlib.util
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The commit before this work (the writer's figures drawn three times, report.html by character loops).
BASELINE = "e05aadf"
#: The goal: the writer this many times faster than the previous one.
GOAL_RATIO = 4.0


def _module_at(rev: str, rel: str, name: str, where: Path):
    """The module ``rel`` (a standalone file: stdlib and third-party imports only) at ``rev``."""
    path = where / f"{name}.py"
    path.write_bytes(subprocess.run(["git", "-C", str(ROOT), "show", f"{rev}:{rel}"], check=True,
                                    capture_output=True).stdout)
    spec = importlib.util.spec_from_file_location(f"_bench_{name}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # (dataclasses look their module up)
    spec.loader.exec_module(module)
    return module


def _clock():
    return time.process_time(), time.perf_counter()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--baseline", default=BASELINE)
    args = ap.parse_args(argv)
    os.environ.setdefault("MPLBACKEND", "Agg")
    os.environ["SOURCE_DATE_EPOCH"] = "0"  # the PDFs' date: byte-comparable
    tmp = Path(tempfile.mkdtemp(prefix="bench_writer_"))

    import matplotlib
    from matplotlib.figure import Figure

    import motorlink.reports.analyze as A
    from motorlink.analysis.main_job import AnalysisSettings, run_main_job
    from motorlink.design import load_design
    from motorlink.reports import figure_cache as FC
    from motorlink.reports import html as H
    from motorlink.reports.plotting import style as S

    old_style = _module_at(args.baseline, "src/motorlink/reports/plotting/style.py", "style", tmp)
    old_html = _module_at(args.baseline, "src/motorlink/reports/html.py", "html", tmp)
    design = load_design("paper-1links")
    t0 = time.perf_counter()
    job = run_main_job(design, AnalysisSettings.quick())
    print(f"quick job of paper-1links: {time.perf_counter() - t0:.1f} s (once)", flush=True)
    A.run_main_job = lambda d, s, progress=None: job

    # per figure and format (cold runs): the savefig calls and the layout, by figure stem
    parts: dict[tuple[str, str], list[float]] = collections.defaultdict(list)
    current = {"figure": None, "record": False}
    savefig = Figure.savefig

    def timed_savefig(self, fname, *a, **k):
        c0 = time.process_time()
        try:
            return savefig(self, fname, *a, **k)
        finally:
            if current["record"]:
                parts[(current["figure"], Path(str(fname)).suffix.lstrip("."))].append(time.process_time() - c0)

    freeze = S._freeze_layout

    def timed_freeze(fig):
        c0 = time.process_time()
        try:
            return freeze(fig)
        finally:
            if current["record"]:
                parts[(current["figure"], "layout")].append(time.process_time() - c0)

    save_figure = S.save_figure

    def named_save(fig, path, **k):
        current["figure"] = Path(str(path)).name
        return save_figure(fig, path, **k)

    Figure.savefig = timed_savefig
    S._freeze_layout, S.save_figure = timed_freeze, named_save
    html_module, cache_dir = A._html, tmp / "figure-cache"

    def run(kind: str, i: int) -> tuple[float, float, Path]:
        out = tmp / f"{kind}{i}"
        if kind == "previous":
            A._html = old_html
            os.environ[FC.ENV] = "0"
            saved = S.save_figure
            S.save_figure = old_style.save_figure
        else:
            A._html = html_module
            os.environ[FC.ENV] = "1" if kind == "warm" else "0"
            S._MATHTEXT.clear()
            H.math_to_mathml.cache_clear()
        formats = ("png",) if kind == "png" else None
        os.environ["MOTORLINK_CACHE_DIR"] = str(cache_dir)  # only the figures are read from it (the job ran)
        current["record"] = kind == "cold"
        c0, w0 = _clock()
        A.run_analysis(design, out, quick=True, pdf=False, progress=False, force=True, figure_formats=formats)
        c1, w1 = _clock()
        if kind == "previous":
            S.save_figure = saved
        return c1 - c0, w1 - w0, out

    with matplotlib.rc_context():
        run("warm", -1)  # fills the figure cache (untimed)
        results: dict[str, list[tuple[float, float, Path]]] = {k: [] for k in ("previous", "cold", "warm", "png")}
        for i in range(args.repeats):
            for kind in results:
                results[kind].append(run(kind, i))
                cpu, wall, _ = results[kind][-1]
                print(f"  {kind:<8} run {i}: cpu {cpu:6.2f} s, wall {wall:6.2f} s", flush=True)

    med = {k: (statistics.median(r[0] for r in v), statistics.median(r[1] for r in v)) for k, v in results.items()}
    print(f"\nwriter of `analyze paper-1links --quick --no-pdf`, medians of {args.repeats} (previous = {args.baseline})")
    print(f"{'':<10}{'cpu s':>9}{'wall s':>9}{'prev/this (cpu)':>18}{'(wall)':>9}")
    for k, (c, w) in med.items():
        print(f"{k:<10}{c:9.2f}{w:9.2f}{med['previous'][0] / c:18.2f}{med['previous'][1] / w:9.2f}")
    ratio = med["previous"][0] / med["warm"][0]
    print(f"goal previous/warm >= {GOAL_RATIO}: {'met' if ratio >= GOAL_RATIO else 'missed'} ({ratio:.1f}x; "
          f"cold {med['previous'][0] / med['cold'][0]:.2f}x)")

    stems = sorted({k[0] for k in parts})
    cols = ["layout", "png", "pdf", "svg"]
    print(f"\ncold drawing per figure and format, CPU s (medians of {args.repeats})")
    print(f"{'figure':<46}" + "".join(f"{c:>8}" for c in cols) + f"{'sum':>8}")
    sums = dict.fromkeys(cols, 0.0)
    for stem in stems:
        row = {c: statistics.median(parts[(stem, c)]) if parts.get((stem, c)) else 0.0 for c in cols}
        for c in cols:
            sums[c] += row[c]
        print(f"{stem:<46}" + "".join(f"{row[c]:8.3f}" for c in cols) + f"{sum(row.values()):8.3f}")
    print(f"{'all figures':<46}" + "".join(f"{sums[c]:8.3f}" for c in cols) + f"{sum(sums.values()):8.3f}")

    problems = _compare(results["previous"][0][2], [r[2] for k, v in results.items() if k != "png" for r in v])
    print("\noutputs: " + ("every run wrote the previous writer's files" if not problems else "; ".join(problems)))
    return 1 if problems else 0


def _svg_free(data: bytes) -> bytes:
    """SVG or HTML without matplotlib's random SVG ids (and the base64 SVGs decoded so)."""
    import base64

    def inline(m: re.Match) -> bytes:
        return b"SVG[" + _svg_free(base64.b64decode(m.group(1))) + b"]"

    data = re.sub(rb"data:image/svg\+xml;base64,([A-Za-z0-9+/=]+)", inline, data)
    return re.sub(rb'(id="|#|url\(#)[A-Za-z0-9_-]+', rb"\1X", data)


def _compare(reference: Path, outs: list[Path]) -> list[str]:
    import numpy as np
    from PIL import Image

    problems = []
    for out in outs:
        for ref in sorted(reference.rglob("*")):
            if not ref.is_file() or ref.name in ("summary.json", ".motorlink-output.json"):  # timings, paths
                continue
            rel = ref.relative_to(reference)
            new = out / rel
            if not new.is_file():
                problems.append(f"{out.name}: {rel} missing")
                continue
            a, b = ref.read_bytes(), new.read_bytes()
            if ref.suffix == ".png":
                same = np.array_equal(np.asarray(Image.open(ref)), np.asarray(Image.open(new)))
            elif ref.suffix == ".svg":
                same = _svg_free(a) == _svg_free(b)
            elif ref.suffix in (".tex", ".html"):  # the date of the run, and in the HTML the SVG ids
                a, b = (re.sub(rb"\d{4}-\d\d-\d\d \d\d:\d\d UTC", b"DATE", x) for x in (a, b))
                same = _svg_free(a) == _svg_free(b)
            else:
                same = a == b
            if not same:
                problems.append(f"{out.name}: {rel} differs")
    return problems


if __name__ == "__main__":
    sys.exit(main())
