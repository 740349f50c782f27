"""Benchmark: the main job's time response (issue 15, goal 5), the exponential integrator
against CVODES in the same run.

The record is the full run's: paper-1links from rest over 10 crank periods at 1000 samples per
period (``simulate_design``, full coupled Eq. 34, frozen matrices, split modal form, default
rtol 1e-8 / atol 1e-12). Each method's time is the median of the repeats of the whole
``simulate_design`` call; its error is max|w − w_ref| / max|w_ref| of the coupler-midpoint
deflection (and the same for the rotor angle δ) against two references: CVODES at rtol 1e-12,
atol 1e-16, and the exponential scheme at h = Δt/8. Then the stage itself
(``time_response_stage``) at the quick and full settings with either method. Goal: the
exponential method >= 5x faster than CVODES at an error no larger.

Run:  OPENBLAS_NUM_THREADS=1 python benchmarks/bench_time_response.py [--repeats N]
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import math  # noqa: E402

import numpy as np  # noqa: E402
from _timing import median_time_and_result  # noqa: E402

import motorlink.analysis.design_response as dr  # noqa: E402
import motorlink.analysis.main_job.time_response as trm  # noqa: E402
from motorlink.analysis.main_job.settings import AnalysisSettings  # noqa: E402
from motorlink.design.io import load_design  # noqa: E402

#: The speed-up goal of the exponential method over CVODES on the full record.
GOAL = 5.0


def _err(a: np.ndarray, ref: np.ndarray) -> float:
    return float(np.abs(a - ref).max() / np.abs(ref).max())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    d = load_design("paper-1links")
    periods = 10
    T = periods * 2 * math.pi / d.operating.crank_speed
    kw = {"duration": T, "sample_rate": periods * 1000 / T, "angle": 0.0}
    ref = dr.simulate_design(d, rtol=1e-12, atol=1e-16, **kw)
    steps = dr.EXPONENTIAL_STEPS
    dr.EXPONENTIAL_STEPS = 8
    try:
        fine = dr.simulate_design(d, method="exponential", **kw)
    finally:
        dr.EXPONENTIAL_STEPS = steps
    print(f"references agree: w {_err(fine.response, ref.response):.2e}, delta {_err(fine.rotor_angle, ref.rotor_angle):.2e}")
    print(f"10 crank periods, 10 000 samples, median of {args.repeats} (simulate_design whole):")
    print(f"  {'method':<12} {'time [s]':>9} {'steps':>9}  w error (CVODES tight / exp h/8)  delta error")
    times = {}
    for meth in ("exponential", "cvodes"):
        t, r = median_time_and_result(lambda m=meth: dr.simulate_design(d, method=m, **kw), args.repeats)
        times[meth] = t
        print(f"  {meth:<12} {t:9.3f} {r.stats['steps']:9d}  {_err(r.response, ref.response):.2e} / "
              f"{_err(r.response, fine.response):.2e}          {_err(r.rotor_angle, ref.rotor_angle):.2e} / "
              f"{_err(r.rotor_angle, fine.rotor_angle):.2e}"
              + (f"  (estimate of w {r.stats['response_error_estimate']:.2e})" if meth == "exponential" else ""))
    ratio = times["cvodes"] / times["exponential"]
    print(f"  CVODES / exponential: {ratio:.1f}x (goal >= {GOAL:.0f}x: {'met' if ratio >= GOAL else 'MISSED'})")
    print("time_response_stage:")
    method = trm.METHOD
    try:
        for label, st in (("quick", AnalysisSettings.quick()), ("full", AnalysisSettings.full())):
            row = {}
            for meth in ("exponential", "cvodes"):
                trm.METHOD = meth
                row[meth] = median_time_and_result(lambda s=st: trm.time_response_stage(d, s), args.repeats)[0]
            print(f"  {label:<6} exponential {row['exponential']:.3f} s, cvodes {row['cvodes']:.3f} s "
                  f"({row['cvodes'] / row['exponential']:.1f}x)")
    finally:
        trm.METHOD = method


if __name__ == "__main__":
    main()
