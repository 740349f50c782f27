"""motorlink against pyHarm-os 1.2.2 on the same Duffing chain (issue 15, goal 3).

The chain of :func:`motorlink.numeric.chain_example` without the parametric stiffness and with one
forcing harmonic (pyHarm has no time-varying stiffness element): N masses, fixed-free linear
springs 1, cubic springs 0.05 between neighbours and to the ground, damping 0.02 K0 + 0.002 M,
0.05 cos(Omega t) on the last mass; N = 1 is the single Duffing oscillator.  Both sides: harmonic
balance with H = 3, frequency-response curve over Omega = 0.05 .. 2.0, single-threaded.
motorlink computes the Floquet multipliers at every point and locates the peak of the forced DOF;
pyHarm runs without stability (its FRF has none) and its peak is the largest computed point.
The two peaks are compared with each other (the same H: the same truncation) and, with
``--reference``, with motorlink at 3 H (stability off): the truncation error of H = 3 itself, which
is large on this chain (the first-mode peak carries superharmonic resonances of the higher modes:
N = 10 gives 17.583 at H = 3, 17.039 at H = 5, 14.94 at H = 9).

Printed per N: points, seconds, ms per point, relative peak error of each side, and the ratio
pyHarm / motorlink of the time per point and of the total time.  pyHarm runs in a separate
interpreter (it pins pandas < 3, which motorlink does not accept): the one named by the
environment variable ``PYHARM_PYTHON``, else this one if it imports pyHarm; without it the
comparison is skipped with a message.  pyHarm's numba kernels are compiled by a short untimed run
first.

Run: ``OPENBLAS_NUM_THREADS=1 PYHARM_PYTHON=/path/to/venv/bin/python python benchmarks/bench_pyharm.py
[--quick] [--sizes 1,10,24] [--range 0.05,0.4]``.  ``--range`` runs both programs over a segment
of the curve only (per-point cost at N = 24-100 in bounded time: pyHarm alone takes minutes per N
on the whole curve at N = 10); its peaks are then those of the segment.
"""
from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import time
import warnings
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

import motorlink.numeric as mn

HERE = Path(__file__).resolve().parent
QUICK = "--quick" in sys.argv
SIZES = (1, 10, 24) if QUICK else (1, 10, 24, 50, 100)
if "--sizes" in sys.argv[:-1]:
    SIZES = tuple(int(v) for v in sys.argv[sys.argv.index("--sizes") + 1].split(","))
RANGE = (0.05, 2.0)
if "--range" in sys.argv[:-1]:  # a segment of the curve: per-point cost at large N in bounded time
    RANGE = tuple(float(v) for v in sys.argv[sys.argv.index("--range") + 1].split(","))
H = 3
PYHARM_DS_MAX = 0.05  # pyHarm's largest arc-length step
REFERENCE = "--reference" in sys.argv


def pyharm_python() -> str | None:
    """Interpreter with pyHarm: ``$PYHARM_PYTHON``, or this one if it has pyHarm; else None."""
    exe = os.environ.get("PYHARM_PYTHON")
    if exe:
        return exe if Path(exe).exists() else None
    return sys.executable if importlib.util.find_spec("pyHarm") is not None else None


def chain(n: int):
    return mn.chain_example(n, parametric=0.0, forcing=(0.05,), Omega=RANGE[0])


def motorlink_frc(n: int, harmonics: int, stability: bool = True):
    """(seconds, points, located peak of the forced DOF) of motorlink's HB branch."""
    pr = chain(n)
    hb = mn.HarmonicBalanceOptions(harmonics=harmonics)
    o = mn.ContinuationOptions(stability=stability, accuracy_check=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mn.frequency_response(pr, "Omega", (RANGE[0], RANGE[0] + 0.01), method="harmonic_balance",
                              harmonic_balance=hb, options=o, coordinate=n - 1)  # build, warm
        t0 = time.perf_counter()
        frc = mn.frequency_response(pr, "Omega", RANGE, method="harmonic_balance", harmonic_balance=hb,
                                    options=o, coordinate=n - 1)
        sec = time.perf_counter() - t0
    peaks = [sp.first_harmonic[n - 1] for sp in frc.special_points if sp.kind == "peak"]
    peak = max(peaks) if peaks else float(np.max(frc.first_harmonic[:, n - 1]))
    return sec, len(frc), float(peak)


def pyharm_frc(exe: str, n: int) -> dict:
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1")
    out = subprocess.run([exe, "-W", "ignore", str(HERE / "_pyharm_chain.py"), str(n), str(H), str(RANGE[0]),
                          str(RANGE[1]), str(PYHARM_DS_MAX)], capture_output=True, text=True, env=env, check=False)
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    if out.returncode != 0 or not lines:
        raise RuntimeError(f"pyHarm run failed (N = {n}): {out.stderr.strip().splitlines()[-1:]}")
    return json.loads(lines[-1])


def main() -> int:
    print(f"motorlink vs pyHarm-os (OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}, quick={QUICK}): "
          f"Duffing chain, HB H = {H}, Omega {RANGE[0]} .. {RANGE[1]}; motorlink WITH stability, pyHarm without")
    exe = pyharm_python()
    if exe is None:
        print("pyHarm-os is not installed: comparison skipped (install it into a separate virtual environment, "
              "`pip install pyharm-os==1.2.2`, and set PYHARM_PYTHON to its python)")
        return 0
    print(f"{'N':>4s} {'ml pts':>7s} {'ml s':>8s} {'ml ms/pt':>9s} {'ml peak':>10s} {'ph pts':>7s} {'ph s':>8s} "
          f"{'ph ms/pt':>9s} {'ph peak':>10s} {'ph vs ml':>8s} {'per-pt ratio':>12s} {'total ratio':>11s}"
          + (f" {'H=3 vs 3H':>9s}" if REFERENCE else ""))
    for n in SIZES:
        sec, pts, peak = motorlink_frc(n, H)
        ref = motorlink_frc(n, 3 * H, stability=False)[2] if REFERENCE else None
        tail = f" {abs(peak - ref) / ref:9.1e}" if ref is not None else ""
        try:
            ph = pyharm_frc(exe, n)
        except RuntimeError as exc:
            print(f"{n:4d} {pts:7d} {sec:8.2f} {1e3 * sec / pts:9.2f} {peak:10.6g}  {exc}")
            continue
        ml_pp, ph_pp = sec / pts, ph["seconds"] / ph["points"]
        print(f"{n:4d} {pts:7d} {sec:8.2f} {1e3 * ml_pp:9.2f} {peak:10.6g} {ph['points']:7d} {ph['seconds']:8.2f} "
              f"{1e3 * ph_pp:9.2f} {ph['peak']:10.6g} {abs(ph['peak'] - peak) / peak:8.1e} {ph_pp / ml_pp:11.1f}x "
              f"{ph['seconds'] / sec:10.1f}x" + tail, flush=True)
    print("goal: per-point ratio >= 3 at every N (single DOF included), at equal peak accuracy (same H; pyHarm's "
          "peak is its largest computed point, motorlink's is located)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
