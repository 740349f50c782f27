"""Benchmark of motorlink.symbolic: cold derivation, warm (cached) load, CasADi vs lambdify evaluation.

Run:  OPENBLAS_NUM_THREADS=1 python benchmarks/bench_symbolic.py [--quick]

Prints medians of repeats and RATIOS against the baseline a user would otherwise use
(``sympy.lambdify`` to numpy of the same SymPy matrices), both per call from a Python loop and
batched over many parameter sets (CasADi ``Function.map`` vs lambdify on numpy arrays).
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402
import sympy as sp  # noqa: E402


def median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    args = parser.parse_args()
    cold_repeats = 1 if args.quick else 3
    loop_calls = 500 if args.quick else 2000
    batch = 10_000

    from motorlink.symbolic import clear_memory_cache, element_models
    from motorlink.symbolic.beam_element import beam_symbols
    from motorlink.symbolic.motor_element import motor_symbols

    print(f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}, python {sys.version.split()[0]}, "
          f"sympy {sp.__version__}, casadi {ca.__version__}")
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["MOTORLINK_CACHE_DIR"] = tmp
        colds = []
        for k in range(cold_repeats):
            for f in os.listdir(tmp):
                os.remove(os.path.join(tmp, f))
            clear_memory_cache()
            t0 = time.perf_counter()
            em = element_models()
            colds.append(time.perf_counter() - t0)
        print(f"cold derivation of all element models (order 2, P = 1, empty cache): median {statistics.median(colds):.2f} s "
              f"over {cold_repeats}")

        def warm():
            clear_memory_cache()
            element_models()

        t_warm = median_time(warm, 5)
        print(f"warm load from the disk cache (in process, modules imported): median {t_warm * 1e3:.1f} ms over 5")
        code = "import motorlink.symbolic as s; s.element_models()"
        t_proc = median_time(lambda: subprocess.run([sys.executable, "-c", code], check=True), 5)
        t_import = median_time(lambda: subprocess.run([sys.executable, "-c", "import motorlink.symbolic"], check=True), 5)
        print(f"warm load in a fresh process incl. imports: median {t_proc:.2f} s (the imports alone: {t_import:.2f} s)")

        em = element_models()
        B, M = beam_symbols(), motor_symbols()
        mag = list(M.magnetic_parameters)
        cases = [
            ("beam_stiffness 8x8", em.beam.stiffness, em.sympy["k2"], [B.length, B.EA, B.EI],
             lambda r: [r.uniform(0.05, 0.5), r.uniform(1e5, 1e7), r.uniform(1, 100)]),
            ("beam_mass 8x8", em.beam.mass, em.sympy["m2"], [B.length, B.mass_per_length],
             lambda r: [r.uniform(0.05, 0.5), r.uniform(0.1, 2.0)]),
            ("motor_magnetic_stiffness 4x4", em.motor.magnetic_stiffness, em.sympy["k01"],
             [M.t] + mag + [M.omega0, M.s],
             lambda r: [r.uniform(0, 1), 0.05, 0.1, 1e-3, 6e-4, 500.0, 300.0, r.uniform(0, 1), 157.0, 0.04]),
        ]
        rng = np.random.default_rng(0)
        from motorlink.symbolic.to_casadi import NumpyEvaluator

        try:
            NumpyEvaluator(em.beam.mass, jit=True)
            jit_ok = True
        except Exception as exc:  # noqa: BLE001 - no C compiler: report and go on
            print(f"(JIT unavailable: {exc})")
            jit_ok = False

        def close(a, b):
            return np.allclose(a, b, rtol=1e-12, atol=1e-12 * np.abs(b).max())

        print(f"\nper-call from a Python loop ({loop_calls} calls, numpy array out), median of 5; "
              "ratio = lambdify time / CasADi time:")
        print(f"  {'function':30s} {'lambdify':>9s} {'DM call':>9s} {'buffer':>9s} {'jit+buf':>9s}   ratios "
              "(DM, buffer, jit) [times in us]")
        for name, fn, expr, symbols, draw in cases:
            lam = sp.lambdify(symbols, expr, "numpy")
            points = [draw(rng) for _ in range(loop_calls)]
            t_la = median_time(lambda: [lam(*p) for p in points], 5) / loop_calls
            t_dm = median_time(lambda: [fn(*p).full() for p in points], 5) / loop_calls
            buf = NumpyEvaluator(fn)
            t_buf = median_time(lambda: [buf(*p) for p in points], 5) / loop_calls
            ok = close(buf(*points[0])[0], lam(*points[0])) and close(fn(*points[0]).full(), lam(*points[0]))
            t_jit = float("nan")
            if jit_ok:
                jb = NumpyEvaluator(fn, jit=True)
                t_jit = median_time(lambda: [jb(*p) for p in points], 5) / loop_calls
                ok = ok and close(jb(*points[0])[0], lam(*points[0]))
            print(f"  {name:30s} {t_la * 1e6:9.2f} {t_dm * 1e6:9.2f} {t_buf * 1e6:9.2f} {t_jit * 1e6:9.2f}   "
                  f"{t_la / t_dm:5.2f}x {t_la / t_buf:5.2f}x {t_la / t_jit:5.2f}x{'' if ok else '  (VALUES DIFFER)'}")

        print(f"\nbatched over {batch} parameter sets, median of 5; ratio = lambdify time / CasADi time:")
        print(f"  {'function':30s} {'lambdify':>9s} {'map DM':>9s} {'map buf':>9s} {'jit+buf':>9s}   ratios "
              "(DM, buffer, jit) [times in ms]")
        for name, fn, expr, symbols, draw in cases:
            data = np.array([draw(rng) for _ in range(batch)]).T  # (n_inputs, batch)
            mapped = fn.map(batch)
            flat = [sp.lambdify(symbols, e, "numpy") for e in expr]
            rows, cols = expr.shape

            def run_dm():
                out = mapped(*[d.reshape(1, -1) for d in data]).full()  # rows x (cols * batch)
                return out.reshape(rows, batch, cols).transpose(1, 0, 2)

            def run_lambdify():
                vals = np.broadcast_arrays(*[f(*data) for f in flat])
                return np.stack(vals, axis=-1).reshape(batch, rows, cols)

            buf = NumpyEvaluator(fn, batch=batch)
            t_la = median_time(run_lambdify, 5)
            t_dm = median_time(run_dm, 5)
            t_buf = median_time(lambda: buf(*data), 5)
            ref = run_lambdify()
            ok = close(run_dm(), ref) and close(buf(*data)[0], ref)
            t_jit = float("nan")
            if jit_ok:
                jb = NumpyEvaluator(fn, batch=batch, jit=True)
                t_jit = median_time(lambda: jb(*data), 5)
                ok = ok and close(jb(*data)[0], ref)
            print(f"  {name:30s} {t_la * 1e3:9.2f} {t_dm * 1e3:9.2f} {t_buf * 1e3:9.2f} {t_jit * 1e3:9.2f}   "
                  f"{t_la / t_dm:5.2f}x {t_la / t_buf:5.2f}x {t_la / t_jit:5.2f}x{'' if ok else '  (VALUES DIFFER)'}")


if __name__ == "__main__":
    main()
