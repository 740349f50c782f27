"""Run every benchmark script in this folder, one after the other, single-threaded.

Usage: ``OPENBLAS_NUM_THREADS=1 python benchmarks/run_all.py [name ...]``
(names without ``bench_`` and ``.py``, e.g. ``symbolic modes``).  ``bench_pyharm`` needs
``PYHARM_PYTHON`` (a python with pyHarm-os installed, see its docstring) and is skipped without it.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(argv: list[str]) -> int:
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MPLBACKEND="Agg")
    scripts = sorted(HERE.glob("bench_*.py"))
    if argv:
        scripts = [s for s in scripts if s.stem.removeprefix("bench_") in argv]
    rc = 0
    for s in scripts:
        print(f"==== {s.name} ====", flush=True)
        rc |= subprocess.call([sys.executable, str(s)], env=env)
    return rc


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
