"""Benchmarks of motorlink.numeric: periodic orbits, FRCs with stability, against brute force.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_numeric.py [--quick] [--only duffing]``.
Prints medians of repeats and RATIOS against the baseline a user would otherwise use
(scipy solve_ivp to steady state, LSODA, warm-started sweeps), all measured in this one run.
Brute-force sweeps are run on a subset of frequencies and extrapolated (said in the output).
"""
from __future__ import annotations

import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np
from scipy.integrate import solve_ivp

import motorlink.numeric as mn

QUICK = "--quick" in sys.argv
ONLY = sys.argv[sys.argv.index("--only") + 1] if "--only" in sys.argv[:-1] else None
if ONLY not in (None, "duffing"):
    sys.exit(f"--only {ONLY!r}: the only section that can be run alone is 'duffing'")


def median_time(fn, repeats=5):
    ts = []
    out = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts)), out


def brute_force_steady(rhs, x0, W, *, tol, max_periods, method="LSODA", rtol=1e-8, atol=1e-10, extrapolate=False):
    """Integrate period by period until the Poincare point moves by < tol; returns (x0_T, amplitude, periods).

    With ``extrapolate``, a run capped at ``max_periods`` returns the number of periods it would need,
    from the decay rate of the Poincare-point change over the last periods (linear convergence).
    """
    T = 2 * np.pi / W
    x = np.array(x0, dtype=float)
    t = 0.0
    hist = []
    for k in range(1, max_periods + 1):
        sol = solve_ivp(rhs, (t, t + T), x, method=method, rtol=rtol, atol=atol, args=(W,))
        xn = sol.y[:, -1]
        d = np.max(np.abs(xn - x))
        hist.append(d)
        if d < tol:
            te = t + T + np.arange(65) * T / 64
            s2 = solve_ivp(rhs, (te[0], te[-1]), xn, method=method, rtol=rtol, atol=atol, t_eval=te, args=(W,))
            a = 2 * np.abs(np.fft.rfft(s2.y[0, :64])[1]) / 64
            return xn, a, k
        x, t = xn, t + T
    if extrapolate and len(hist) > 20:
        m = min(len(hist) // 2, 100)
        rate = (np.log(hist[-1]) - np.log(hist[-m])) / (m - 1)
        if rate < 0:
            return x, np.nan, max_periods + int(np.ceil((np.log(tol) - np.log(hist[-1])) / rate))
    return x, np.nan, max_periods


def duffing_rhs(t, x, W):
    return [x[1], -0.05 * x[1] - x[0] - 0.1 * x[0] ** 3 + 0.18 * np.cos(W * t)]


def section(title):
    print(f"\n--- {title} ---", flush=True)


#: The speed target of the Duffing FRC benchmark (issue 6): points, fold accuracy, warm time.
TARGET_POINTS, TARGET_FOLD_ERROR, TARGET_MS = 200, 1e-8, 50.0


def duffing():
    section("Duffing FRC, Omega 0.5 -> 1.6 (NLvib benchmark), stability at every point, folds located")
    pr = mn.duffing_example()
    o = mn.ContinuationOptions(step=0.02, max_step=0.05, predictor="tangent")
    oh = mn.ContinuationOptions(step=0.02, max_step=0.05, predictor="hermite")
    # converged reference folds: a much finer collocation (N=40, d=6; order 12 at the mesh points)
    fine = mn.frequency_response(pr, "Omega", (0.5, 1.6), options=o,
                                 collocation=mn.CollocationOptions(intervals=40, degree=6))
    ref_folds = sorted(s.parameter for s in fine.folds)
    print(f"reference folds (collocation N=40 d=6): {ref_folds[0]:.12f} {ref_folds[1]:.12f}")
    res = {}
    configs = [("collocation N=20 d=4", dict(method="collocation"), o),
               ("collocation N=10 d=4", dict(method="collocation", collocation=mn.CollocationOptions(intervals=10)), o),
               ("collocation N=7 d=6", dict(method="collocation", collocation=mn.CollocationOptions(intervals=7, degree=6)), o),
               ("harmonic balance H=7", dict(method="harmonic_balance"), o),
               ("harmonic balance H=5", dict(method="harmonic_balance", harmonic_balance=mn.HarmonicBalanceOptions(harmonics=5)), o),
               ("collocation N=20 d=4 hermite", dict(method="collocation"), oh),
               ("collocation N=7 d=6 hermite", dict(method="collocation", collocation=mn.CollocationOptions(intervals=7, degree=6)), oh),
               ("harmonic balance H=5 hermite", dict(method="harmonic_balance", harmonic_balance=mn.HarmonicBalanceOptions(harmonics=5)), oh)]
    meets = []
    built = set()
    for name, kw, opts in configs:
        t_cold, frc = median_time(lambda: mn.frequency_response(pr, "Omega", (0.5, 1.6), options=opts, **kw), 1)
        t, frc = median_time(lambda: mn.frequency_response(pr, "Omega", (0.5, 1.6), options=opts, **kw), 3 if QUICK else 9)
        folds = sorted(s.parameter for s in frc.folds)
        ferr = max(abs(a - b) for a, b in zip(folds, ref_folds)) if len(folds) == 2 else np.inf
        every = frc.multipliers is not None and bool(np.all(np.isfinite(frc.multipliers[:, 0])))
        ok = len(frc) >= TARGET_POINTS and every and ferr < TARGET_FOLD_ERROR and t * 1e3 < TARGET_MS
        res[name] = (t, frc)
        key = repr(sorted(kw.items()))
        first = "first call, discretisation already built" if key in built else "cold incl. build"
        built.add(key)
        if ok:
            meets.append((t, name, ferr, len(frc)))
        print(f"{name:29s}: {len(frc)} points, warm {t * 1e3:6.1f} ms ({first} {t_cold * 1e3:6.1f} ms), "
              f"folds {folds[0]:.10f} {folds[1]:.10f} (max error {ferr:.1e}), stability at every point: {every}, "
              f"peak {frc.peak()[1]:.8f} at {frc.peak()[0]:.8f}{'  <- meets the target' if ok else ''}")
    print(f"target: >= {TARGET_POINTS} points, multipliers at every point, both folds within {TARGET_FOLD_ERROR:.0e} "
          f"of the reference, warm < {TARGET_MS:.0f} ms (median, OPENBLAS_NUM_THREADS=1)")
    if meets:
        t, name, ferr, npts = min(meets)
        print(f"TARGET MET by {len(meets)} configuration(s); fastest: {name}, {t * 1e3:.1f} ms, {npts} points, "
              f"fold error {ferr:.1e}")
    else:
        print("TARGET NOT MET by any configuration on this machine")
    ref = res["collocation N=20 d=4"][1]
    # brute force: warm-started LSODA sweep up and down; per-frequency cost measured on a subset
    n_sub = 8 if QUICK else 20
    Ws = np.linspace(0.5, 1.6, n_sub)
    t0 = time.perf_counter()
    x = np.zeros(2)
    amps_up = []
    periods = 0
    for W in Ws:
        x, a, k = brute_force_steady(duffing_rhs, x, W, tol=1e-7, max_periods=3000)
        amps_up.append(a)
        periods += k
    for W in Ws[::-1]:
        x, a, k = brute_force_steady(duffing_rhs, x, W, tol=1e-7, max_periods=3000)
        periods += k
    t_sub = time.perf_counter() - t0
    per_freq = t_sub / (2 * n_sub)
    t150 = per_freq * 300
    # frequency spacing needed for 1e-4 relative peak accuracy (from the located peak's curvature)
    pk_W, pk_a = ref.peak()
    i = int(np.argmax(ref.first_harmonic[:, 0]))
    sl = slice(max(i - 3, 0), i + 1)
    cf = np.polyfit(ref.parameter[sl] - pk_W, ref.first_harmonic[sl, 0], 2)
    curv = abs(cf[0])
    dW = np.sqrt(1e-4 * pk_a / curv) if curv > 0 else 1e-3
    n_needed = int(np.ceil(1.1 / dW))
    t_equal = per_freq * 2 * n_needed
    print(f"brute force solve_ivp LSODA (warm-started, up+down, tol 1e-7): {per_freq * 1e3:.0f} ms per frequency "
          f"(measured on {2 * n_sub} frequencies, {periods} periods)")
    print(f"  extrapolated 150 frequencies up and down: {t150:.1f} s (folds bracketed to +-{1.1 / 150 / 2:.1e} only)")
    print(f"  equal peak accuracy 1e-4 needs spacing {dW:.2e} near the peak -> {n_needed} frequencies each way: "
          f"{t_equal:.1f} s (extrapolated)")
    for name, (t, frc) in res.items():
        print(f"  ratio brute force (equal accuracy) / {name}: {t_equal / t:8.0f}x ; vs 150-frequency sweep: {t150 / t:6.0f}x")
    return res


def chain_orbit():
    section("24-DOF chain, K(t) = K0 + K1 cos(2 Omega t), forcing at Omega, 2 Omega, 3 Omega, cubic springs")
    for damping in (0.02, 0.01) if QUICK else (0.04, 0.02, 0.01):
        pr = mn.chain_example(24, damping=damping, Omega=0.3)
        tb0 = time.perf_counter()
        hb = mn.make_discretization(pr, "Omega", method="harmonic_balance", harmonic_balance=mn.HarmonicBalanceOptions(harmonics=5))
        t_build_hb = time.perf_counter() - tb0
        tb0 = time.perf_counter()
        co = mn.make_discretization(pr, "Omega", collocation=mn.CollocationOptions(intervals=10, degree=4))
        t_build_co = time.perf_counter() - tb0

        def one_hb():
            w, _ = hb.solve_fixed(hb.initial_guess(0.3))
            return w

        def one_co():
            w, _ = co.solve_fixed(co.initial_guess(0.3))
            return co.point_multipliers(w)

        t_hb, w = median_time(one_hb, 5)
        t_co, frc1 = median_time(one_co, 3)
        a_hb = hb.amplitudes(w)[0][:24].max()
        t_hill, _ = median_time(lambda: hb.multipliers(w), 1)
        # brute force: solve_ivp from zero to steady state
        f = pr.rhs
        p = pr.param_vector()
        J = pr.rhs  # CasADi rhs called from numpy (what a user of the model would do)
        rhs = lambda t, x, W: np.asarray(f(t, x, p)).ravel()
        cap = 30 if QUICK else 300
        tbf0 = time.perf_counter()
        xT, a_bf, k = brute_force_steady(rhs, np.zeros(48), 0.3, tol=1e-7, max_periods=cap, extrapolate=True)
        t_bf = (time.perf_counter() - tbf0) / min(k, cap) * k
        note = f" (integrated {min(k, cap)} periods, extrapolated to {k} from the observed decay rate)" if k > cap else ""
        print(f"damping {damping}: build HB {t_build_hb:.2f} s, collocation {t_build_co:.2f} s; one orbit: HB(H=5) "
              f"{t_hb * 1e3:.1f} ms (Hill stability +{t_hill * 1e3:.0f} ms), collocation(N=10,d=4, condensed, with "
              f"multipliers) {t_co * 1e3:.1f} ms; solve_ivp to steady state {t_bf:.2f} s ({k} periods){note}; "
              f"ratio solve_ivp/HB {t_bf / t_hb:.0f}x, solve_ivp/collocation {t_bf / t_co:.0f}x; "
              f"max first-harmonic amplitude HB {a_hb:.6f}")


def chain_frc():
    section("24-DOF chain FRC with stability at every point (collocation N=10 d=4, condensed)")
    pr = mn.chain_example(24, Omega=0.3)
    co = mn.make_discretization(pr, "Omega", collocation=mn.CollocationOptions(intervals=10, degree=4))
    o = mn.ContinuationOptions(step=0.05, max_step=0.3, max_points=200)
    t0 = time.perf_counter()
    frc = mn.frequency_response(pr, "Omega", (0.3, 1.5), collocation=mn.CollocationOptions(intervals=10, degree=4), options=o)
    t_frc = time.perf_counter() - t0
    # stability share: eig of the condensed monodromy vs one corrector (measured)
    w = frc.solutions[-1]
    ts, _ = median_time(lambda: co.step(w, w, co.weights, np.zeros(0)), 5)
    te, _ = median_time(lambda: co.point_multipliers(co._last[0]), 5)
    n = len(frc)
    # one-way brute force sweep (warm-started), measured on a few frequencies, extrapolated to n
    f, p = pr.rhs, pr.param_vector()
    Ws = frc.parameter[:: max(1, n // (3 if QUICK else 6))]
    x = np.zeros(48)
    cap = 20 if QUICK else 150
    t_bf = 0.0
    for W in Ws:
        pv = p.copy()
        pv[pr.index("Omega")] = W
        rhs = lambda t, xx, Wv, pv=pv: np.asarray(f(t, xx, pv)).ravel()
        t1 = time.perf_counter()
        x, _, k = brute_force_steady(rhs, x, W, tol=1e-6, max_periods=cap, extrapolate=True)
        t_bf += (time.perf_counter() - t1) / min(k, cap) * k
    t_bf = t_bf / len(Ws) * n
    print(f"{n} points over Omega {frc.parameter.min():.3f}..{frc.parameter.max():.3f} in {t_frc:.2f} s "
          f"({t_frc / n * 1e3:.1f} ms per point); special points: {[str(s) for s in frc.special_points][:6]}")
    print(f"  corrector iteration {ts * 1e3:.2f} ms; stability (eig of the condensed monodromy) {te * 1e3:.2f} ms "
          f"= {100 * te / ts:.1f} % of one corrector iteration")
    print(f"  one-way brute-force sweep (solve_ivp LSODA, warm-started, tol 1e-6) extrapolated from {len(Ws)} "
          f"frequencies to {n} (each capped at {cap} periods and extrapolated from its decay rate): {t_bf:.1f} s "
          f"-> ratio {t_bf / t_frc:.1f}x")


def cost_table():
    section("cost per Newton iteration (ms; build time in s) vs DOFs, harmonics, intervals")
    print(f"{'DOFs':>5s} {'method':>22s} {'unknowns':>9s} {'build s':>8s} {'iter ms':>8s}")
    for ndof in (2, 6, 12, 24):
        pr = mn.chain_example(ndof, Omega=0.3)
        for label, kw in [("HB H=3", dict(method="harmonic_balance", harmonic_balance=mn.HarmonicBalanceOptions(harmonics=3))),
                          ("HB H=7", dict(method="harmonic_balance", harmonic_balance=mn.HarmonicBalanceOptions(harmonics=7))),
                          ("colloc N=10 d=4", dict(collocation=mn.CollocationOptions(intervals=10))),
                          ("colloc N=20 d=4", dict(collocation=mn.CollocationOptions(intervals=20))),
                          ("colloc N=40 d=4", dict(collocation=mn.CollocationOptions(intervals=40)))]:
            if QUICK and ndof == 24 and "40" in label:
                continue
            tb0 = time.perf_counter()
            d = mn.make_discretization(pr, "Omega", **kw)
            tb = time.perf_counter() - tb0
            w = d.initial_guess(0.3)
            t, _ = median_time(lambda: d.step(w, w, d.weights, d.aux(w)), 3)
            print(f"{ndof:5d} {label:>22s} {d.n:9d} {tb:8.2f} {t * 1e3:8.2f}")


if __name__ == "__main__":
    print(f"motorlink.numeric benchmarks (OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}, quick={QUICK})")
    duffing()
    if ONLY == "duffing":
        sys.exit(0)
    chain_orbit()
    chain_frc()
    cost_table()
