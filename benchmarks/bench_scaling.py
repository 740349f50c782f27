"""Cost per continuation point against the size of the system (issue 15, goals 1, 2 and 6).

Chain of N Duffing oscillators (:func:`motorlink.numeric.chain_example`, K(t) = K0 + K1 cos 2 Omega t,
cubic springs, forcing at Omega, 2 Omega, 3 Omega), N = 10, 24, 50, 100, a frequency-response
curve with stability at every point, the same continuation settings (every method computes the
same points: checked).  For each N and method: time per point (median of repeats, single thread), the share of
the corrector and of the stability, and the ratio against motorlink's previous dense method in
this same run (collocation: the condensation, ``linear_solver="condensed"``; harmonic balance:
CasADi's sparse LU and Hill's method, ``linear_solver="sparse", stability="hill"``).  Then the fitted
exponents ``t ~ N^p``, a table against harmonics and intervals, and where the multipliers of one point
go at N = 50 and 100 (transfer matrices alone against the previous level path and dense interval
solves, their product, ``eigvals``; the multipliers against those of the dense solves).

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_scaling.py [--quick] [--sizes 10,24]``.
"""
from __future__ import annotations

import os
import sys
import time
import warnings

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import motorlink.numeric as mn  # noqa: E402
from _timing import median_time, median_time_and_result  # noqa: E402

QUICK = "--quick" in sys.argv
SIZES = (10, 24, 50) if QUICK else (10, 24, 50, 100)
if "--sizes" in sys.argv[:-1]:
    SIZES = tuple(int(v) for v in sys.argv[sys.argv.index("--sizes") + 1].split(","))
H_STEP = 0.02  # first arclength step (adaptive up to 0.1): the same points for every method


class Meter:
    """Wall time spent in a discretisation's Newton steps and in its multipliers.

    Only the outermost timed call counts: ``point_multipliers`` calls ``multipliers`` (which would
    otherwise be counted twice, as it was before this benchmark's fix)."""

    def __init__(self, disc):
        self.corrector = self.stability = 0.0
        self._depth = 0
        for name, slot in (("step", "corrector"), ("multipliers", "stability"), ("point_multipliers", "stability")):
            fn = getattr(disc, name)

            def timed(*a, _fn=fn, _slot=slot, **k):
                if self._depth:
                    return _fn(*a, **k)
                self._depth += 1
                t0 = time.perf_counter()
                try:
                    return _fn(*a, **k)
                finally:
                    setattr(self, _slot, getattr(self, _slot) + time.perf_counter() - t0)
                    self._depth -= 1
            setattr(disc, name, timed)

    def undo(self, disc):
        for name in ("step", "multipliers", "point_multipliers"):
            disc.__dict__.pop(name, None)


def configs():
    co = mn.CollocationOptions(intervals=10, degree=4)
    hb = mn.HarmonicBalanceOptions(harmonics=3)
    return [
        ("collocation 10x4", "collocation", dict(collocation=co), True),
        ("collocation 10x4 previous (dense condensation)", "collocation",
         dict(collocation=mn.CollocationOptions(intervals=10, degree=4, linear_solver="condensed")), True),
        ("HB H=3", "harmonic_balance", dict(harmonic_balance=hb), True),
        ("HB H=3 previous (sparse LU + Hill)", "harmonic_balance",
         dict(harmonic_balance=mn.HarmonicBalanceOptions(harmonics=3, linear_solver="sparse", stability="hill")), True),
        ("HB H=3, stability off", "harmonic_balance", dict(harmonic_balance=hb), False),
        ("HB H=3 previous, stability off", "harmonic_balance",
         dict(harmonic_balance=mn.HarmonicBalanceOptions(harmonics=3, linear_solver="sparse", stability="hill")), False),
    ]


def per_point(pr, method, kw, stability, points, repeats):
    """(seconds per point, corrector share, stability share, branch, levels used) of an FRC from
    Omega = 0.3: the time of ``3 + points`` points minus that of 3 points, over ``points`` (the start,
    solved at fixed Omega from zero, and the end-of-branch work are not counted)."""
    def run(P):
        o = mn.ContinuationOptions(step=H_STEP, max_step=0.1, max_points=P, stability=stability, accuracy_check=False)
        return mn.frequency_response(pr, "Omega", (0.3, 2.0), method=method, options=o, **kw)

    disc = mn.make_discretization(pr, "Omega", method=method, **kw)
    t, share, frc = branch_cost(run, disc, points, repeats)
    return t, share, frc, getattr(disc, "levels", None) is not None


def branch_cost(run, disc, points: int, repeats: int):
    """(seconds per point, (corrector share, stability share), branch) of ``run(P)``, a
    continuation of at most P points whose discretisation is ``disc`` (the cached one): the time
    of ``3 + points`` points minus that of 3, over the extra points computed, medians of
    ``repeats`` after one untimed run (the build)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run(3)  # build, warm
        t0, short = median_time_and_result(lambda: run(3), repeats)
        meter = Meter(disc)
        t1, frc = median_time_and_result(lambda: run(3 + points), repeats)
        meter.undo(disc)
    n = len(frc) - len(short)
    total = meter.corrector + meter.stability
    share = (meter.corrector / total, meter.stability / total) if total > 0 else (np.nan, np.nan)
    return (t1 - t0) / n, share, frc


def monodromy_breakdown(N: int, repeats: int = 7) -> None:
    """Where the multipliers of one point go (N-chain, Omega = 0.6): the HB variational collocation
    (24 x 4) and the collocation 10 x 4 of the branch.  Transfer matrices alone by the projected
    level elimination (the monodromy's path) against the previous level path (all stage values
    Y_i, then Phi_i) and dense interval solves; the product of the Phi_i; eigvals.  The multipliers
    of the new path against those of the dense solves."""
    pr = mn.chain_example(N, Omega=0.3)
    hb = mn.make_discretization(pr, "Omega", method="harmonic_balance", harmonic_balance=mn.HarmonicBalanceOptions(harmonics=3))
    w, _ = hb.solve_fixed(hb.initial_guess(0.6))
    orb, wv = hb._variational_point(w)
    orb.build()
    col = mn.make_discretization(pr, "Omega", collocation=mn.CollocationOptions(intervals=10, degree=4)).build()
    wc = orb.transfer(wv, col)
    print(f"\nmultipliers of one point at N = {N} (ms, medians of {repeats}):")
    for label, co, x in (("HB variational 24x4", orb, wv), ("collocation 10x4", col, wc)):
        if co._interval_levels is None:
            print(f"  {label}: no state levels")
            continue
        t_new = median_time(lambda: co._transfer_phi_levels(x), repeats)
        t_old = median_time(lambda: co.transfer_matrices(x), repeats)
        J, T = co._stage_jacobians(x)
        t_dense = median_time(lambda: co._transfer_dense(J, T), max(1, repeats // 3))
        _, Phi = co._transfer_dense(J, T)
        M = np.eye(co.nx)
        for P in Phi:
            M = P @ M

        def product(Phi=Phi):
            Mo = Phi[0]
            for P in Phi[1:]:
                Mo = P @ Mo
            return Mo
        t_prod = median_time(product, repeats)
        t_eig = median_time(lambda: np.linalg.eigvals(M), repeats)
        t_all = median_time(lambda: co.multipliers(x), repeats)
        err = np.max(np.abs(np.sort_complex(co.multipliers(x)) - np.sort_complex(np.linalg.eigvals(M))))
        print(f"  {label}: transfer matrices alone {t_new * 1e3:.2f} (previous, with the stage values "
              f"{t_old * 1e3:.2f}: {t_old / t_new:.1f}x; dense interval solves {t_dense * 1e3:.1f}), product "
              f"{t_prod * 1e3:.2f}, eigvals {t_eig * 1e3:.2f}; multipliers {t_all * 1e3:.2f}; "
              f"max |multiplier difference| against the dense solves {err:.1e}")


def main():
    print(f"motorlink scaling benchmark (OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}, "
          f"quick={QUICK}): chain of N Duffing oscillators, FRC from Omega = 0.3, first step {H_STEP}, "
          "stability at every point unless said")
    table = {}
    shares = {}
    print(f"{'N':>4s}  {'method':48s} {'ms/point':>9s} {'corrector':>9s} {'stability':>9s} {'levels':>6s} "
          f"{'vs previous':>11s}")
    for N in SIZES:
        pr = mn.chain_example(N, Omega=0.3)
        prev = {}
        for name, method, kw, stab in configs():
            slow = "previous" in name and N >= 50
            points = 3 if (slow and N >= 100) else (5 if slow else 8)
            repeats = 1 if slow or N >= 50 else 3
            t, (sc, ss), frc, lev = per_point(pr, method, kw, stab, points, repeats)
            table[(name, N)] = t
            shares[(name, N)] = ss / sc if sc > 0 else np.nan  # stability time / corrector time
            base = name.replace(" previous (dense condensation)", "").replace(" previous (sparse LU + Hill)", "") \
                .replace(" previous", "")
            ratio = ""
            if "previous" in name and (base, N) in table:
                ratio = f"{t / table[(base, N)]:9.1f}x"
            prev[name] = frc
            print(f"{N:4d}  {name:48s} {t * 1e3:9.2f} {100 * sc:8.0f}% {100 * ss:8.0f}% {str(lev):>6s} {ratio:>11s}",
                  flush=True)
        # the new and the previous methods computed the same points: same verdicts?
        for a, b in (("collocation 10x4", "collocation 10x4 previous (dense condensation)"),
                     ("HB H=3", "HB H=3 previous (sparse LU + Hill)")):
            fa, fb = prev[a], prev[b]
            k = min(len(fa), len(fb))
            dl = float(np.max(np.abs(fa.parameter[:k] - fb.parameter[:k])))
            same = bool(np.array_equal(fa.stable[:k], fb.stable[:k]))
            print(f"      {a}: first {k} points vs previous: max |d Omega| {dl:.1e}, same stability verdicts: {same}")
    names = [c[0] for c in configs()]
    if len(SIZES) > 1:
        print("\nfitted exponents t/point ~ N^p (least squares over N = " + ", ".join(map(str, SIZES)) + "):")
    for name in names if len(SIZES) > 1 else ():
        ts = np.array([table[(name, N)] for N in SIZES])
        p = np.polyfit(np.log(SIZES), np.log(ts), 1)[0]
        p_hi = np.polyfit(np.log(SIZES[-2:]), np.log(ts[-2:]), 1)[0]
        print(f"  {name:48s} p = {p:5.2f} (last two sizes: {p_hi:5.2f})")
    print("  goal: p <= 1.3 for collocation and HB with stability")
    N = 24
    pr = mn.chain_example(N, Omega=0.3)
    print(f"\ncost per point at N = {N} against intervals and harmonics (stability on):")
    for label, method, kw in ([(f"collocation {k}x4", "collocation", dict(collocation=mn.CollocationOptions(intervals=k)))
                               for k in (10, 20, 40)] +
                              [(f"HB H={h}", "harmonic_balance", dict(harmonic_balance=mn.HarmonicBalanceOptions(harmonics=h)))
                               for h in (3, 5, 7)]):
        t, (sc, ss), frc, lev = per_point(pr, method, kw, True, 6, 1 if QUICK else 3)
        d = mn.make_discretization(pr, "Omega", method=method, **kw)
        print(f"  {label:20s} unknowns {d.n:6d}  {t * 1e3:8.2f} ms/point  (corrector {100 * sc:.0f} %, stability "
              f"{100 * ss:.0f} %, levels {lev})")
    for N in [n for n in (50, 100) if n in SIZES] or SIZES[-1:]:
        monodromy_breakdown(N, 3 if QUICK else 7)
    print("\nstability time / corrector time at N = 50: " + ", ".join(
        f"{name} {100 * shares[(name, 50)]:.0f} %" for name in names if (name, 50) in shares and "off" not in name)
        + " (goal <= 20 % of the corrector)")
    print("pyHarm-os: see benchmarks/bench_pyharm.py (same chain without the parametric term)")


if __name__ == "__main__":
    main()
