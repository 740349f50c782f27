"""Benchmark (issue 6): the paper's 3-mode modal system (Eq. 36), a >= 500-point
frequency-response curve in the crank speed Omega1 with Floquet stability at every point.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_paper_frc.py [--quick]``.

Chain: ``paper_design("1-links")`` -> ``build_system`` -> ``system.modal(count=3)`` ->
``modal_problem(..., frequency="Omega1")`` (Eq. 36 with the self-excitation harmonics kOmega1
of Eq. 32) -> ``frequency_response`` (pseudo-arclength continuation) over a crank-speed
range through the super-harmonic resonances kOmega1 ~ omega_r,eff.

Prints medians of repeats and RATIOS against the baseline a user would otherwise use: a
warm-started brute-force sweep with scipy ``solve_ivp`` (LSODA) integrated period by period
to steady state at every frequency of the curve.  The baseline is run on a subset of the
frequencies (each warm-started from the steady state of its neighbouring frequency on the
curve, the best warm start a sweep can have) and extrapolated to the curve's point count;
the output says so.  Independent checks of the numbers: (1) brute-force steady state from
rest (solve_ivp on a numpy right-hand side written here from the Eq. 36 coefficients, not
motorlink's CasADi function) at 3 crank speeds; (2) because the Omega0 and quadratic terms of
Eq. 36 vanish in the linkage modes, the closed-form harmonic solution of the resulting
linear time-invariant system, X_k = (K - L - (k W)^2 + i k W C)^-1 F0D_k, and its Floquet
multipliers exp(lambda T), at EVERY point of the curve.
"""
from __future__ import annotations

import math
import os
import sys
import time
from fractions import Fraction

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np
from scipy.integrate import solve_ivp

import motorlink.numeric as mn
from motorlink.design import paper_design
from motorlink.model import build_system
from motorlink.analysis.design_modal import effective_frequencies, modal_coefficients, modal_problem

QUICK = "--quick" in sys.argv
HZ = 2 * math.pi
RANGE_HZ = (3.5, 6.5)          # crank speed range [Hz] (nominal 4.8 Hz)
MIN_POINTS = 500
TARGET_S = 30.0


from _timing import median_time_and_result as median_time  # noqa: E402

def section(title):
    print(f"\n--- {title} ---", flush=True)


# ----------------------------------------------------------------- independent Eq. (36) in numpy
def numpy_rhs(c):
    """Eq. (36) for the retained modes as a numpy right-hand side ``f(t, x, W)`` (x = [eta, eta'])
    written from the coefficients (paper signs, see paper_system's module docstring); raises if a
    Omega0 term is present (the brute force then has no period)."""
    if np.any(c.K01[1:] != 0) or (np.any(c.b != 0) and np.any(c.K0eps[1:] != 0)):
        raise RuntimeError("Omega0 terms present in the retained modes: the response is not periodic in Omega1")
    r = c.count
    w2 = c.omega ** 2
    L = c.linear()
    Fc, Fs = c.F0D.real.T.copy(), c.F0D.imag.T.copy()      # (r, N)
    k = np.arange(1, c.F0D.shape[0] + 1)
    b, K1, cd = c.b, c.K0eps[0], c.damping

    def f(t, x, W):
        q, v = x[:r], x[r:]
        F = Fc @ np.cos(k * W * t) - Fs @ np.sin(k * W * t)
        a = -w2 * q + F + L @ q - b * (q @ K1 @ q) - cd * v
        return np.concatenate([v, a])

    return f


def brute_force_steady(rhs, x0, W, *, rtol_ss, rtol, atol, max_periods=3000, samples=0):
    """Integrate period by period until the Poincare point moves by < rtol_ss (relative, per
    displacement/velocity block).  Returns (x_T, periods, samples X of one more period or None)."""
    T = 2 * np.pi / W
    x = np.array(x0, float)
    r = len(x) // 2
    t = 0.0
    for k in range(1, max_periods + 1):
        sol = solve_ivp(rhs, (t, t + T), x, method="LSODA", rtol=rtol, atol=atol, args=(W,))
        xn = sol.y[:, -1]
        dq = np.linalg.norm(xn[:r] - x[:r]) / (np.linalg.norm(xn[:r]) + 1e-300)
        dv = np.linalg.norm(xn[r:] - x[r:]) / (np.linalg.norm(xn[r:]) + 1e-300)
        x, t = xn, t + T
        if max(dq, dv) < rtol_ss:
            X = None
            if samples:
                te = t + np.arange(samples + 1) * T / samples
                X = solve_ivp(rhs, (te[0], te[-1]), x, method="LSODA", rtol=rtol, atol=atol, t_eval=te,
                              args=(W,)).y.T
            return x, k, X
    raise RuntimeError(f"brute force: no steady state within {max_periods} periods at {W / HZ:.4f} Hz")


# ----------------------------------------------------------------- closed form (linear Eq. 36)
def closed_form(c, W):
    """Harmonics X (N+1, r) complex of eta and the Floquet multipliers (moduli, sorted) of the
    linear time-invariant Eq. (36) at crank speed W (valid when K0eps1 = 0 and no Omega0 term)."""
    r = c.count
    N = c.F0D.shape[0]
    K = np.diag(c.omega ** 2) - c.linear()
    C = np.diag(c.damping)
    X = np.zeros((N + 1, r), complex)
    for k in range(1, N + 1):
        X[k] = np.linalg.solve(K - (k * W) ** 2 * np.eye(r) + 1j * k * W * C, c.F0D[k - 1])
    A = np.block([[np.zeros((r, r)), np.eye(r)], [-K, -C]])
    lam = np.linalg.eigvals(A)
    mu = np.sort(np.abs(np.exp(lam * 2 * np.pi / W)))
    return X, mu


def ptp_from_harmonics(X, m=4096):
    th = np.arange(m) / m * 2 * np.pi
    k = np.arange(X.shape[0])
    E = np.exp(1j * np.outer(th, k))
    x = np.real(E @ X)
    return x.max(axis=0) - x.min(axis=0)


def local_maxima(x, y, rel=1.02):
    """Indices of interior local maxima of y that stand rel above the curve 5 % of the range away."""
    out = []
    span = max(3, len(y) // 40)
    for i in range(1, len(y) - 1):
        if y[i] >= y[i - 1] and y[i] > y[i + 1]:
            lo, hi = max(0, i - span), min(len(y) - 1, i + span)
            if y[i] > rel * max(y[lo], y[hi]):
                out.append(i)
    return out


def main():
    print(f"bench_paper_frc (OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}, quick={QUICK})")
    section("build: paper_design('1-links') -> build_system -> modal(count=3) -> modal_problem(Omega1)")
    t0 = time.perf_counter()
    design = paper_design("1-links")
    t1 = time.perf_counter()
    system = build_system(design)
    t2 = time.perf_counter()
    modal = system.modal(count=3)
    t3 = time.perf_counter()
    problem = modal_problem(modal, frequency="Omega1", forcing="fixed")  # as the numpy baseline
    t4 = time.perf_counter()
    c = modal_coefficients(modal)
    t_build = t4 - t0
    print(f"design {t1 - t0:.3f} s, system {t2 - t1:.3f} s, 3-mode modal system {t3 - t2:.3f} s, "
          f"periodic problem {t4 - t3:.3f} s: total {t_build:.2f} s")
    f_nat = c.omega / HZ
    f_eff = effective_frequencies(c)
    print(f"modes {c.modes}: omega_r = {', '.join(f'{x:.3f}' for x in f_nat)} Hz; effective (K0 - eps L) "
          f"{', '.join(f'{x:.3f}' for x in f_eff)} Hz; xi = {c.xi.tolist()}; N = {c.F0D.shape[0]} harmonics of Omega1")

    section("the two excitation frequencies Omega0 (magnetic) and Omega1 (crank)")
    W0, W1 = c.magnetic_frequency / HZ, c.crank_speed / HZ
    sz = c.sizes()
    om0 = {k: sz[k] for k in ("max|K012|", "max|K013|", "max|K0eps2|", "max|K0eps3|")}
    other = {k: sz[k] for k in ("max|K011|", "max|K0eps1|", "max|F0Dk|", "max|b u^T|")}
    ratio = Fraction(W0 / W1).limit_denominator(1000)
    print(f"Omega0 = {W0:g} Hz, Omega1 = {W1:g} Hz (nominal): Omega0/Omega1 = {ratio} "
          f"-> common period {ratio.numerator / W0:.4g} s = {ratio.numerator} supply periods = {ratio.denominator} crank "
          f"revolutions (if both entered)")
    print(f"Omega0 terms on the retained modes: {om0}; other epsilon terms: {other}")
    omega0_zero = all(v == 0 for v in om0.values())
    linear = omega0_zero and sz["max|K0eps1|"] == 0
    if omega0_zero:
        print("=> every Omega0 term of Eq. (36) is exactly zero on linkage modes 1-3 (the magnetic coefficients "
              "live on the rotor modes, 1167 Hz): Omega0 does not enter; the response is periodic with the crank "
              "period 2 pi/Omega1 and the curve is continued in Omega1 alone (no common period needed).")
    if linear:
        print("=> K0eps1 = 0 as well: Eq. (36) on these modes is linear time-invariant with the rotor feedback "
              "-b u^T, forced at k*Omega1 (k = 1..N); resonances are super-harmonic k*Omega1 ~ omega_r,eff; "
              "no folds or bifurcations can occur (a closed-form reference exists, used below).")
    lo_hz, hi_hz = RANGE_HZ
    res_list = [(k, r + 1, fe / k) for r, fe in enumerate(f_eff) for k in range(1, c.F0D.shape[0] + 1)
                if lo_hz < fe / k < hi_hz]
    print(f"super-harmonic resonances k*Omega1 = omega_r,eff in {lo_hz}-{hi_hz} Hz: "
          + ", ".join(f"{k}W1~w{r} @ {x:.3f} Hz" for k, r, x in sorted(res_list, key=lambda z: z[2])))
    print("note: modal_problem holds the F0Dk at their nominal-speed values along the curve (the F_D ~ Omega1^2 "
          "scaling of Eq. 29-30 is not applied by the API)")

    section(f"frequency-response curve, Omega1 {lo_hz} -> {hi_hz} Hz, stability at every point")
    lam = (lo_hz * HZ, hi_hz * HZ)
    opts = mn.ContinuationOptions(step=0.01, max_step=0.03, max_points=5000, progress=False)
    variants = [
        ("collocation N=40 d=4", dict(method="collocation", collocation=mn.CollocationOptions(intervals=40))),
        ("harmonic balance H=14", dict(method="harmonic_balance",
                                       harmonic_balance=mn.HarmonicBalanceOptions(harmonics=14))),
    ]
    reps = 1 if QUICK else 3
    results = {}
    for name, kw in variants:
        t_cold, frc = median_time(lambda: mn.frequency_response(problem, "Omega1", lam, options=opts, **kw), 1)
        t_warm, frc = median_time(lambda: mn.frequency_response(problem, "Omega1", lam, options=opts, **kw), reps)
        o_ns = mn.ContinuationOptions(step=opts.step, max_step=opts.max_step, max_points=opts.max_points,
                                      progress=False, stability=False, detect=False)
        o_nd = mn.ContinuationOptions(step=opts.step, max_step=opts.max_step, max_points=opts.max_points,
                                      progress=False, detect=False)
        t_nostab, frc_ns = median_time(lambda: mn.frequency_response(problem, "Omega1", lam, options=o_ns, **kw), 1)
        t_nodet, _ = median_time(lambda: mn.frequency_response(problem, "Omega1", lam, options=o_nd, **kw), 1)
        n = len(frc)
        results[name] = (t_warm, frc)
        sp = [str(s) for s in frc.special_points]
        share = max(0.0, t_nodet - t_nostab) / t_warm
        print(f"{name}: {n} points ({frc.status}: {frc.message}), {frc.parameter.min() / HZ:.4f}..{frc.parameter.max() / HZ:.4f} Hz")
        print(f"  continuation {t_warm:.2f} s (median of {reps}; cold incl. CasADi build {t_cold:.2f} s), "
              f"{t_warm / n * 1e3:.2f} ms per point; without stability/detection {t_nostab:.2f} s "
              f"({len(frc_ns)} points; with stability, no detection {t_nodet:.2f} s; single runs) -> stability "
              f"(multipliers at every point) {100 * share:.0f} % of the time")
        print(f"  stable points {int(frc.stable.sum())}/{n}; special points from the detector: {sp if sp else 'none'}; "
              f"max |multiplier| {np.nanmax(np.abs(frc.multipliers)):.6f}")
        print(f"  build + continuation {t_build + t_cold:.2f} s (cold) -> target < {TARGET_S:g} s with >= {MIN_POINTS} "
              f"points: {'MET' if (t_build + t_cold) < TARGET_S and n >= MIN_POINTS else 'NOT MET'}")
    main_name = variants[0][0]
    t_main, frc = results[main_name]
    disc = frc.discretization
    n = len(frc)
    W = frc.parameter
    r = c.count

    section("resonances on the curve (local maxima of peak-to-peak of eta_r)")
    for j in range(r):
        idx = local_maxima(W, frc.peak_to_peak[:, j])
        txt = []
        for i in idx:
            f = W[i] / HZ
            k, m, fx = min(res_list, key=lambda z: abs(z[2] - f)) if res_list else (0, 0, np.nan)
            txt.append(f"{f:.4f} Hz (ptp {frc.peak_to_peak[i, j]:.4g}; nearest {k}W1~w{m}_eff {fx:.4f} Hz, "
                       f"{100 * (f - fx) / fx:+.2f} %)")
        print(f"  eta{j + 1}: " + ("; ".join(txt) if txt else "no interior maximum"))

    if linear:
        section(f"check 1: closed-form linear solution and Floquet multipliers at all {n} points ({main_name})")
        N = c.F0D.shape[0]
        for name, (_, f_) in results.items():
            err_h = err_ptp = err_dom = err_mu = 0.0
            agree = True
            for i in range(len(f_)):
                Xc, mu = closed_form(c, f_.parameter[i])
                Xn = f_.discretization.harmonics(f_.solutions[i], count=N)[:, :r]
                err_h = max(err_h, np.max(np.abs(Xn - Xc)) / np.max(np.abs(Xc)))
                pc = ptp_from_harmonics(Xc)
                err_ptp = max(err_ptp, np.max(np.abs(f_.peak_to_peak[i, :r] - pc) / pc))
                mun = np.sort(np.abs(f_.multipliers[i]))
                err_dom = max(err_dom, abs(mun[-1] - mu[-1]) / mu[-1])
                err_mu = max(err_mu, np.max(np.abs(mun - mu) / mu))
                agree &= bool(f_.stable[i]) == bool(mu[-1] < 1)
            print(f"  {name}: max over {len(f_)} points of max_k |X_k - X_k,closed| / max|X_closed| = {err_h:.1e}; "
                  f"peak-to-peak rel. error {err_ptp:.1e}; dominant multiplier modulus rel. error {err_dom:.1e} "
                  f"(all moduli {err_mu:.1e}); stability verdict agrees at every point: {agree}")
        print("  (the all-moduli error is that of the fast, strongly damped mode-3 multiplier exp(-xi3 omega3 T) ~ 0.06: "
              "collocation resolves ~omega3/Omega1 = 12-22 free oscillations per period on 40 intervals; Hill's "
              "method with H = 14 < omega3/Omega1 has no member of the mode-3 exponent family in its band)")

    section("check 2: brute-force steady state from rest (solve_ivp LSODA rtol 1e-10, Poincare tol 1e-8, numpy Eq. 36) at 3 crank speeds")
    rhs = numpy_rhs(c)
    pk = int(np.argmax(frc.peak_to_peak[:, 0]))
    picks = sorted({int(n * 0.2), pk, int(n * 0.8)})
    worst = 0.0
    for i in picks:
        xT, k, X = brute_force_steady(rhs, np.zeros(2 * r), W[i], rtol_ss=1e-8, rtol=1e-10, atol=1e-13, samples=2048)
        ptp_bf = X[:-1, :r].max(axis=0) - X[:-1, :r].min(axis=0)
        ptp_num = frc.peak_to_peak[i, :r]
        rel = np.abs(ptp_num - ptp_bf) / ptp_bf
        worst = max(worst, rel.max())
        print(f"  Omega1 = {W[i] / HZ:.4f} Hz ({k} periods from rest): ptp eta = "
              f"{', '.join(f'{x:.6g}' for x in ptp_bf)} (brute force) vs {', '.join(f'{x:.6g}' for x in ptp_num)} "
              f"(curve); rel. diff {', '.join(f'{x:.1e}' for x in rel)}")
    print(f"  worst relative amplitude difference: {worst:.1e}")

    section("baseline: warm-started brute-force sweep (solve_ivp LSODA rtol 1e-8, period by period to steady state)")
    n_sub = 6 if QUICK else 15
    sub = np.unique(np.linspace(1, n - 1, n_sub).astype(int))
    sweeps = {}
    for tol in (1e-6, 1e-4):
        t_bf, periods = 0.0, 0
        for i in sub:
            _, X0 = disc.samples(frc.solutions[i - 1])          # steady state at the neighbouring frequency
            t1 = time.perf_counter()
            _, k, _ = brute_force_steady(rhs, X0[0], W[i], rtol_ss=tol, rtol=1e-8, atol=1e-11)
            t_bf += time.perf_counter() - t1
            periods += k
        per = t_bf / len(sub)
        sweeps[tol] = (per, per * n)
        print(f"Poincare rel. tol {tol:g}: {per * 1e3:.0f} ms per frequency ({periods / len(sub):.1f} periods each), "
              f"measured on {len(sub)} of the {n} curve frequencies, each warm-started from the steady state at its "
              f"neighbour on the curve; EXTRAPOLATED to {n} frequencies: {per * n:.1f} s (no stability, no "
              f"special points)")
        for name, (t, f_) in results.items():
            print(f"  RATIO brute-force sweep (tol {tol:g}) / {name}: {per * len(f_) / t:.0f}x (per point: "
                  f"{per * 1e3:.1f} ms vs {t / len(f_) * 1e3:.2f} ms)")
    per, t_sweep = sweeps[1e-6]
    print(f"\nsummary: build {t_build:.2f} s; {main_name} {n} points in {t_main:.2f} s ({t_main / n * 1e3:.2f} ms/pt); "
          f"baseline (tol 1e-6, extrapolated) {t_sweep:.1f} s; ratio {t_sweep / t_main:.0f}x; target < {TARGET_S:g} s "
          f"{'MET' if t_build + t_main < TARGET_S and n >= MIN_POINTS else 'NOT MET'}")


if __name__ == "__main__":
    main()
