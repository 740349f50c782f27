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


from _timing import median_time  # noqa: E402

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

        design_bundle(em, loop_calls)


def design_bundle(em, loop_calls: int) -> None:
    """All element matrices of one design evaluation, as an assembly needs them.

    A user of ``lambdify`` calls one lambdified function per element matrix (motor m1, k1,
    K11..K13; m2, k2 of each of the five beam elements of the paper's 1-2-2 mesh: 15 calls);
    with CasADi the same Functions are composed into ONE Function of the design numbers and
    evaluated in one call into preallocated numpy buffers.
    """
    from motorlink.symbolic.beam_element import beam_symbols
    from motorlink.symbolic.motor_element import motor_symbols
    B, M = beam_symbols(), motor_symbols()
    # design numbers: motor shaft/rotor (7), stiffness (2), magnetic (7), three links (length, rhoA, EA, EI)
    names = ["l11", "l12", "l13", "m1", "J1", "m10", "J10", "EI1", "GJ1",
             "R1", "L01", "Lambda0", "sigma", "F1m", "F2m", "phi"]
    names += [f"{k}_{link}" for link in ("crank", "coupler", "rocker") for k in ("le", "rhoA", "EA", "EI")]
    x = {n: ca.SX.sym(n) for n in names}
    outs = [em.motor.mass(x["l11"], x["l12"], x["l13"], x["m1"], x["J1"], x["m10"], x["J10"]),
            em.motor.stiffness(x["l11"], x["l12"], x["l13"], x["EI1"], x["GJ1"])]
    outs += list(em.motor.magnetic_stiffness_parts(*[x[n] for n in ("R1", "L01", "Lambda0", "sigma", "F1m", "F2m", "phi")]))
    counts = {"crank": 1, "coupler": 2, "rocker": 2}
    for link, n in counts.items():
        le, rho_a, ea, ei = (x[f"{k}_{link}"] for k in ("le", "rhoA", "EA", "EI"))
        for _ in range(n):  # one evaluation per element, as an assembly would do
            outs += [em.beam.mass(le, rho_a), em.beam.stiffness(le, ea, ei)]
    # one dense output vector (all matrices column-major, concatenated): a single buffer to read
    # one input vector (the design numbers) and one dense output vector: one buffer each way
    xv = ca.vertcat(*[x[n] for n in names])
    flat_inputs = ca.SX.sym("design", len(names))
    body = ca.substitute(ca.vertcat(*[ca.vec(ca.densify(o)) for o in outs]), xv, flat_inputs)
    bundle = ca.Function("design_elements", [flat_inputs], [body])
    shapes = [o.shape for o in outs]

    def unpack(vec):
        res, k = [], 0
        for r, c in shapes:
            res.append(vec[k:k + r * c].reshape((r, c), order="F"))
            k += r * c
        return res

    buf, trigger = bundle.buffer()
    arg = np.zeros(len(names))
    out = np.zeros(bundle.numel_out(0))
    buf.set_arg(0, memoryview(arg))
    buf.set_res(0, memoryview(out))
    views = unpack(out)  # the matrices as views into the output buffer, made once

    def evaluate(vals):
        arg[:] = vals
        trigger()
        return views  # refreshed in place by each call (copy them to keep a result)
    values = [0.07, 0.07, 0.045, 2.47, 1.2e-4, 2.93, 0.021, 1649.0, 1.27e3,
              0.0375, 0.08, 4.19e-3, 3e-4, 997.0, 897.0, 3.0]
    values += [0.21, 0.16, 5.3e6, 11.0, 0.2925, 0.16, 5.3e6, 11.0, 0.215, 0.16, 5.3e6, 11.0]
    # lambdify baseline: one function per derived matrix, called per element
    lm1 = sp.lambdify([M.l11, M.l12, M.l13, M.m1, M.J1, M.m10, M.J10], em.sympy["m1"], "numpy")
    lk1 = sp.lambdify([M.l11, M.l12, M.l13, M.EI1, M.GJ1], em.sympy["k1"], "numpy")
    lk1x = [sp.lambdify(list(M.magnetic_parameters), em.sympy[k], "numpy") for k in ("K11", "K12", "K13")]
    lm2 = sp.lambdify([B.length, B.mass_per_length], em.sympy["m2"], "numpy")
    lk2 = sp.lambdify([B.length, B.EA, B.EI], em.sympy["k2"], "numpy")
    v = dict(zip(names, values))

    def run_lambdify():
        out = [lm1(v["l11"], v["l12"], v["l13"], v["m1"], v["J1"], v["m10"], v["J10"]),
               lk1(v["l11"], v["l12"], v["l13"], v["EI1"], v["GJ1"])]
        mag = [v[n] for n in ("R1", "L01", "Lambda0", "sigma", "F1m", "F2m", "phi")]
        out += [f(*mag) for f in lk1x]
        for link, n in counts.items():
            for _ in range(n):
                out += [lm2(v[f"le_{link}"], v[f"rhoA_{link}"]),
                        lk2(v[f"le_{link}"], v[f"EA_{link}"], v[f"EI_{link}"])]
        return out

    ref = run_lambdify()
    got = [m.copy() for m in evaluate(values)]
    ok = all(np.allclose(np.asarray(a, dtype=float), b, rtol=1e-12, atol=1e-9) for a, b in zip(ref, got))
    reps = max(50, loop_calls // 10)
    t_la = median_time(lambda: [run_lambdify() for _ in range(reps)], 5) / reps
    vals = np.asarray(values, dtype=float)
    t_ca = median_time(lambda: [evaluate(vals) for _ in range(reps)], 5) / reps
    print(f"\nall element matrices of a design (motor m1, k1, K11-K13 + 5 beam elements m2, k2: {len(outs)} matrices), "
          f"median of 5 x {reps} evaluations (CasADi: one input vector, one output buffer, the matrices as "
          f"views into it, refreshed by each call):")
    print(f"  lambdify, one call per matrix {t_la * 1e6:8.1f} us   CasADi, one composed Function {t_ca * 1e6:8.1f} us   "
          f"ratio {t_la / t_ca:5.1f}x (target >= 10x){'' if ok else '  (VALUES DIFFER)'}")


if __name__ == "__main__":
    main()
