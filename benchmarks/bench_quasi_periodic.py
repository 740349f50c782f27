"""Benchmark of quasi-periodic tori (2-D harmonic balance) against long time integration.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_quasi_periodic.py [--quick]``.

1. One torus of ``examples/oscillators/duffing_two_tone.toml`` at Omega0 = 0.8: the spectral lines
   by 2-D harmonic balance (H = 9, with Hill stability) against what a user would otherwise do, a
   CVODES run from rest (transient 500, window 1400, rtol 1e-10) and the Hann-windowed spectrum
   (the lines to ~1e-5 with a DTFT refinement).  Both give the same lines to ~3e-5; ratio of the
   median wall times.
2. A branch through the primary resonance (Omega0 = 0.6 .. 2, H = 7, stability and folds) against
   a brute-force sweep with the same per-point integration, timed on 3 frequencies and
   extrapolated to the branch's number of distinct frequencies (said in the output).  The sweep
   cannot follow the unstable middle branch at all.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _timing import median_time_and_result  # noqa: E402

import motorlink.numeric as mn  # noqa: E402
from motorlink.numeric.torus_problem import torus_problem_from_oscillator_file  # noqa: E402
from motorlink.numeric.qp_continuation import TorusContinuationOptions, continue_torus  # noqa: E402

QUICK = "--quick" in sys.argv
FILE = Path(__file__).resolve().parents[1] / "examples" / "oscillators" / "duffing_two_tone.toml"


def lines_by_integration(pr, par, labels_k):
    """Amplitudes of the lines k . Omega of u from a CVODES run from rest (Hann window + DTFT peak)."""
    from scipy.optimize import minimize_scalar

    sim = mn.simulate(pr, (0.0, 1900.0), params=par, samples=38001, rtol=1e-10, atol=1e-12)
    m = sim.t >= 500.0
    tt, yy = sim.t[m], sim.x[m, 0]
    w = np.hanning(tt.size)
    yy = yy - np.sum(w * yy) / np.sum(w)
    W = np.array([pr.param_vector(par)[pr.index(n)] for n in pr.torus_frequencies])
    out = []
    df = 2 * np.pi / (tt[-1] - tt[0])
    for k in labels_k:
        f0 = abs(float(np.dot(k, W)))
        res = minimize_scalar(lambda f: -2 * abs(np.sum(w * yy * np.exp(-1j * f * tt))) / np.sum(w),
                              bounds=(f0 - df, f0 + df), method="bounded", options={"xatol": 1e-11})
        out.append(-res.fun)
    return np.array(out)


def main() -> None:
    pr = torus_problem_from_oscillator_file(FILE)
    par = {"Omega0": 0.8}
    rep = 3 if QUICK else 5
    t_hb, tor = median_time_and_result(lambda: mn.solve_quasi_periodic(pr, params=par, harmonics=9, stability=True),
                                       rep)
    t_hb0 = median_time_and_result(lambda: mn.solve_quasi_periodic(pr, params=par, harmonics=9), rep)[0]
    top = [ln for ln in sorted(((tor.amplitude(int(k[0]), int(k[1])), tuple(int(v) for v in k))
                                for k in tor.indices), reverse=True)[:5]]
    ks = [k for _, k in top]
    t_ti, amps = median_time_and_result(lambda: lines_by_integration(pr, par, ks), 1 if QUICK else 3)
    hb_amps = np.array([a for a, _ in top])
    err = float(np.max(np.abs(amps / hb_amps - 1)))
    print("1. one torus, duffing_two_tone at Omega0 = 0.8 (5 largest lines)")
    print(f"   2-D HB (H = 9, 91 harmonics, with Hill stability): {t_hb * 1e3:8.1f} ms (median of {rep})")
    print(f"   2-D HB alone (no stability):                        {t_hb0 * 1e3:8.1f} ms")
    print(f"   CVODES from rest, t = 1900, + windowed DTFT:        {t_ti * 1e3:8.1f} ms")
    print(f"   largest relative difference of the 5 line amplitudes: {err:.1e}")
    print(f"   RATIO time integration / harmonic balance: {t_ti / t_hb:.1f}x with stability, {t_ti / t_hb0:.1f}x without")

    opts = TorusContinuationOptions(harmonics=7)
    t_br, br = median_time_and_result(lambda: continue_torus(pr, "Omega0", (0.6, 2.0), options=opts), 1 if QUICK else 3)
    print("2. branch Omega0 = 0.6 .. 2 (H = 7, stability, folds)")
    print(f"   continuation: {len(br)} points, {len(br.folds)} folds, {int(np.sum(~br.stable))} unstable points: "
          f"{t_br:.2f} s; status {br.status}")
    sample = [0.8, 1.2, 1.6]
    t_one, _ = median_time_and_result(lambda: [lines_by_integration(pr, {"Omega0": w}, ks[:2]) for w in sample], 1)
    n_freq = int(np.sum(br.stable))  # brute force reaches only the stable tori
    est = t_one / len(sample) * n_freq
    print(f"   brute-force sweep: {t_one / len(sample):.2f} s per frequency (measured on {len(sample)}), "
          f"extrapolated to the {n_freq} stable points: {est:.1f} s (the unstable ones are out of its reach)")
    print(f"   RATIO sweep / continuation: {est / t_br:.1f}x")


if __name__ == "__main__":
    main()
