"""Benchmark of the multiple-scales engine (motorlink.perturbation).

Run with ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_mms.py``. Prints medians of
repeats and ratios against the baseline a user would otherwise use:

1. the first-order derivation of the damped, forced Duffing primary resonance (target
   < 2 s), against a hand-written SymPy multiple-scales script for the same case;
2. a 3-mode system shaped like the paper's Eq. (36) (hard forcing at Omega1, linear and
   quadratic parametric terms at Omega0, modal damping; random but fixed coefficients):
   finding its resonance cases and the first-order derivation of every case (target < 30 s);
3. evaluating a frequency-response relation at 1000 detunings with stability (target
   < 50 ms), against a loop of ``numpy.roots`` and a 2x2 Jacobian per point.
"""
from __future__ import annotations

import os
import statistics
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import sympy as sp  # noqa: E402

from motorlink.perturbation import (  # noqa: E402
    FrequencyResponseRelation,
    WeaklyNonlinearSystem,
    near_resonances,
    solvability_conditions,
)

EX = Path(__file__).resolve().parents[1] / "examples" / "oscillators"


from _timing import median_time  # noqa: E402

def hand_duffing():
    """What a user would write by hand in SymPy: expand u0**3 with exponentials."""
    T0, T1 = sp.symbols("T0 T1", real=True)
    w0, mu, alpha, F, sigma = sp.symbols("w0 mu alpha F sigma", positive=True)
    A = sp.Function("A")(T1)
    Ab = sp.Function("Abar")(T1)
    u0 = A * sp.exp(sp.I * w0 * T0) + Ab * sp.exp(-sp.I * w0 * T0)
    rhs = (-2 * sp.diff(sp.diff(u0, T0), T1) - 2 * mu * sp.diff(u0, T0) - alpha * u0 ** 3
           + F / 2 * (sp.exp(sp.I * (w0 * T0 + sigma * T1)) + sp.exp(-sp.I * (w0 * T0 + sigma * T1))))
    rhs = sp.expand(sp.powsimp(sp.expand(rhs)))
    sec = sp.expand(sp.powsimp(sp.expand(rhs * sp.exp(-sp.I * w0 * T0))))
    sec = sum(t for t in sp.Add.make_args(sec) if not t.has(T0))
    return sp.solve(sec, sp.diff(A, T1))


def paper_like_system():
    rng = np.random.default_rng(2024)
    n = 3
    om = [1.0, 2.7, 4.1]
    return WeaklyNonlinearSystem.from_modal(
        om, 2 * 0.02 * np.asarray(om),
        forcing=[(rng.normal(size=n), "Omega1", 0.0), (0.3 * rng.normal(size=n), "Omega1", 0.5)],
        linear=[0.1 * rng.normal(size=(n, n))],
        linear_parametric=[(rng.normal(size=(n, n)), "Omega0", "cos"), (rng.normal(size=(n, n)), "Omega0", "sin")],
        quadratic=[(rng.normal(size=n), rng.normal(size=(n, n)))],
        quadratic_parametric=[(rng.normal(size=n), rng.normal(size=(n, n)), "Omega0", "cos"),
                              (rng.normal(size=n), rng.normal(size=(n, n)), "Omega0", "sin")],
        parameters={"Omega1": 0.335, "Omega0": 3.72})


def main():
    print("motorlink multiple-scales benchmark (medians; OPENBLAS_NUM_THREADS=%s)" % os.environ["OPENBLAS_NUM_THREADS"])
    duff = WeaklyNonlinearSystem.from_file(EX / "duffing_primary.toml")
    from sympy.core.cache import clear_cache

    # SymPy caches results: clear the cache before each repeat (a cold derivation)
    t_eng = median_time(lambda: (clear_cache(), solvability_conditions(duff)), 5)
    t_hand = median_time(lambda: (clear_cache(), hand_duffing()), 5)
    print(f"1. Duffing primary resonance, first order (conditions + polar + Cartesian): {t_eng:.3f} s "
          f"(target 2 s: {t_eng / 2:.2f} of it); hand-written SymPy secular terms only: {t_hand:.3f} s "
          f"(ratio engine/hand = {t_eng / t_hand:.2f})")

    sysm = paper_like_system()

    def all_cases():
        clear_cache()
        cases = near_resonances(sysm, tolerance=0.03)
        return cases, [solvability_conditions(sysm, c, order=1) for c in cases]

    t0 = time.perf_counter()
    cases, results = all_cases()
    t_all = time.perf_counter() - t0
    t_all = statistics.median([t_all] + [median_time(all_cases, 1) for _ in range(2)])
    print(f"2. 3-mode Eq. (36)-like system, {len(cases)} cases found and derived: {t_all:.2f} s "
          f"(target 30 s: {t_all / 30:.3f} of it)")
    for c in cases:
        print(f"     {c}")

    rel = FrequencyResponseRelation.from_solvability(solvability_conditions(duff))
    sig = np.linspace(-0.5, 1.5, 1000)
    rel.amplitudes(sig)  # lambdify once
    t_eval = median_time(lambda: rel.amplitudes(sig), 20)
    vals = {k: v for k, v in duff.parameters.items()}
    coeffs = [sp.lambdify(rel.detuning, c.subs(vals)) for c in sp.Poly(rel.relation, rel.amplitude).all_coeffs()]
    res = rel.solvability
    J = res.polar_jacobian().subs(vals)
    fJ = sp.lambdify((rel.amplitude, rel.gamma, rel.detuning), J)
    cg = sp.lambdify((rel.amplitude, rel.detuning), rel.cos_gamma.subs(vals))
    sg = sp.lambdify((rel.amplitude, rel.detuning), rel.sin_gamma.subs(vals))

    def loop():
        out = []
        for s in sig:
            r = np.roots([float(f(s)) for f in coeffs])
            for a in r[(abs(r.imag) < 1e-9) & (r.real > 0)].real:
                g = np.arctan2(sg(a, s), cg(a, s))
                out.append((s, a, np.linalg.eigvals(np.array(fJ(a, g, s), float)).real.max() < 0))
        return out

    t_loop = median_time(loop, 3)
    print(f"3. frequency response at 1000 detunings with stability: {t_eval * 1e3:.1f} ms "
          f"(target 50 ms); numpy.roots loop: {t_loop * 1e3:.1f} ms (speed-up {t_loop / t_eval:.1f}x)")


if __name__ == "__main__":
    main()
