"""Cost per continuation point on refined meshes of the paper's linkage (issue 15, goal 1).

The chain of ``bench_scaling.py`` is banded; the paper's linkage is not: its continuation runs on
the modal Eq. (36) (:func:`motorlink.analysis.design_response.paper_case_setup`), whose retained
modes are all coupled to each other by the parametric and eccentricity terms.  So two questions:

1. **the mesh** (elements per link 1-2-2, 2-4-4, 4-8-8, 8-16-16; the first five modes kept): what
   grows with the finite-element DOFs is the modal build (modes and Eq. 36 coefficients of the
   assembled system), not the continuation, which sees five modes whatever the mesh;
2. **the retained modes** r = 3, 6, 12, 24 (mesh 4-8-8, 83 independent DOFs): the continuation
   of a dense system of 2 r states (without the Omega0 groups of epsilon-terms, which the rotor and
   magnetic modes past the fifth carry: with them the response is quasi-periodic).

Per configuration: the build (coefficients of all modes at the frozen angle), the time per
point of the case's harmonic-balance branch with stability at every point (the time of
``3 + points`` points minus that of 3, over the extra points, median of repeats; the same
continuation settings as :func:`~motorlink.analysis.design_response.paper_frequency_response`),
the shares of the corrector and of the stability, and the first natural frequency (it converges
as the mesh is refined).  Then the fitted exponents ``t ~ n^p`` against the DOFs and against the
states.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_linkage_scaling.py [--quick]``.
"""
from __future__ import annotations

import os
import sys
import time
from dataclasses import replace

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import motorlink.numeric as mn  # noqa: E402
from bench_scaling import branch_cost  # noqa: E402
from motorlink.analysis.design_equations import EPSILON_TERMS  # noqa: E402
from motorlink.analysis.design_response import _all_mode_coefficients, paper_case_setup  # noqa: E402
from motorlink.design import load_design  # noqa: E402
from motorlink.design.specs import Mesh  # noqa: E402
from motorlink.model import build_system  # noqa: E402

QUICK = "--quick" in sys.argv
DESIGN = "paper-1links"
CASE = "6*Omega1 - omega1"  # the super-harmonic case of tests/test_design_modal.py (6 Omega1 ~ omega1)
MESHES = ((1, 2, 2), (2, 4, 4), (4, 8, 8)) if QUICK else ((1, 2, 2), (2, 4, 4), (4, 8, 8), (8, 16, 16))
MODES = (3, 6, 12) if QUICK else (3, 6, 12, 24)
MODE_MESH = (4, 8, 8)
#: section 2 drops the Omega0 groups: past the fifth mode the rotor and magnetic modes carry them,
#: and their response to k Omega1 and Omega0 together is quasi-periodic (no periodic branch)
MODE_TERMS = tuple(t for t in EPSILON_TERMS if t not in ("magnetic_parametric", "rotor_parametric"))


def continuation_options(points: int) -> mn.ContinuationOptions:
    """The settings of ``paper_frequency_response`` with ``points`` points at most."""
    return mn.ContinuationOptions(step=0.02, max_step=0.05, max_points=points, stability=True, progress=False,
                                  accuracy_check=False)


def per_point(setup, points: int, repeats: int) -> tuple[float, float, float]:
    """(s/point, corrector share, stability share) of the case's branch."""
    hb = mn.HarmonicBalanceOptions(harmonics=setup.harmonics)
    disc = mn.make_discretization(setup.problem, "Omega1", method="harmonic_balance", harmonic_balance=hb,
                                  params=setup.params)

    def run(P):
        return mn.frequency_response(setup.problem, "Omega1", setup.omega_range, method="harmonic_balance",
                                     harmonic_balance=hb, options=continuation_options(P), params=setup.params)

    t, (sc, ss), _ = branch_cost(run, disc, points, repeats)
    return t, sc, ss


def configuration(design, modes: tuple, points: int, repeats: int, terms: tuple | None = None) -> dict:
    system = build_system(design)
    t = time.perf_counter()
    _all_mode_coefficients(design, None, 0.0, modes)
    build = time.perf_counter() - t
    setup = paper_case_setup(design, CASE, modes=modes, epsilon_terms=terms)
    tp, sc, ss = per_point(setup, points, repeats)
    return dict(dofs=system.dofmap.n_independent, build=build, per_point=tp, corrector=sc, stability=ss,
                omega1=float(setup.coefficients.omega[0]), harmonics=setup.harmonics, states=2 * len(modes))


def fit(x, y) -> float:
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def main() -> None:
    base = load_design(DESIGN)
    print(f"motorlink linkage scaling benchmark (OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}, "
          f"quick={QUICK}): {DESIGN}, case {CASE}, harmonic balance with stability at every point")
    head = (f"{'mesh':>9s} {'DOFs':>5s} {'modes':>5s} {'states':>6s} {'H':>3s} {'build s':>8s} {'ms/point':>9s} "
            f"{'corrector':>9s} {'stability':>9s} {'omega_1 rad/s':>14s}")
    rows = []
    print("\n1. refining the mesh, first five modes retained")
    print(head)
    for mesh in MESHES:
        r = configuration(replace(base, mesh=Mesh(*mesh)), (1, 2, 3, 4, 5), 8, 1 if QUICK else 3)
        rows.append(r)
        print(f"{'-'.join(map(str, mesh)):>9s} {r['dofs']:5d} {5:5d} {r['states']:6d} {r['harmonics']:3d} "
              f"{r['build']:8.2f} {r['per_point'] * 1e3:9.2f} {100 * r['corrector']:8.0f}% {100 * r['stability']:8.0f}% "
              f"{r['omega1']:14.6f}", flush=True)
    dofs = [r["dofs"] for r in rows]
    print(f"   fitted over the DOFs: per point p = {fit(dofs, [r['per_point'] for r in rows]):.2f}, "
          f"build p = {fit(dofs, [r['build'] for r in rows]):.2f}")
    print("\n2. more retained modes, mesh " + "-".join(map(str, MODE_MESH)) + ", epsilon-groups without the Omega0 ones: "
          + ", ".join(MODE_TERMS))
    print(head)
    design = replace(base, mesh=Mesh(*MODE_MESH))
    mrows = []
    for m in MODES:
        pts = 3 if m >= 24 else (5 if m >= 12 else 8)
        r = configuration(design, tuple(range(1, m + 1)), pts, 1 if (QUICK or m >= 12) else 3, MODE_TERMS)
        mrows.append(r)
        print(f"{'-'.join(map(str, MODE_MESH)):>9s} {r['dofs']:5d} {m:5d} {r['states']:6d} {r['harmonics']:3d} "
              f"{r['build']:8.2f} {r['per_point'] * 1e3:9.2f} {100 * r['corrector']:8.0f}% {100 * r['stability']:8.0f}% "
              f"{r['omega1']:14.6f}", flush=True)
    st = [r["states"] for r in mrows]
    tp = [r["per_point"] for r in mrows]
    print(f"   fitted over the states: per point p = {fit(st, tp):.2f} (last two: {fit(st[-2:], tp[-2:]):.2f}); "
          "Eq. (36) couples every retained mode with every other (dense Jacobian: no levels), so the "
          "banded chain's p <= 1.3 does not apply here")


if __name__ == "__main__":
    main()
