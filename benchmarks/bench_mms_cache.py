"""Benchmark of the disk cache of the multiple-scales derivations (issue 15, goal 5).

Run with ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_mms_cache.py [--repeats N] [--cases K]``.
On paper-1links, Eq. (36) on modes 1-3 as :func:`motorlink.analysis.design_modal.analyze_case`
prepares it, for each of the paper's cases:

1. **the cache** (:mod:`motorlink.perturbation.derivation_cache`): the derivation without the
   cache (``cache=False``, the previous path), with a cold cache (derive, check the read-back,
   store) and warm (key + read back), medians of ``--repeats`` in fresh cache folders;
2. **symbolic coefficients** (the feasibility measurement of the issue's "derive once with
   symbolic coefficients and substitute the numbers"; not a library path): every numeric
   coefficient of a hard or weak term AND every natural / excitation frequency replaced by a
   symbol, derived once; then, for the paper's numbers and 3 random designs (omegas and every
   coefficient x (1 + 0.1 N(0, 1))), the numbers substituted into the conditions, the polar and
   Cartesian forms, the phase rates and the phase definitions, compared exactly with the numeric
   derivation of that design, with the time of each.
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import tempfile
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import sympy as sp  # noqa: E402

from motorlink.analysis import design_modal as dm  # noqa: E402
from motorlink.model import build_system  # noqa: E402
from motorlink.perturbation.mms import solvability_conditions  # noqa: E402
from motorlink.perturbation.oscillators import WeaklyNonlinearSystem  # noqa: E402

FIELDS = ("conditions", "polar", "cartesian", "phase_rates", "gamma_definitions")


def symbolic_coefficients(osc: WeaklyNonlinearSystem) -> tuple[WeaklyNonlinearSystem, dict]:
    """Every numeric coefficient of a hard or weak term -> a symbol, numbered by the ``srepr`` of its
    monomial (SymPy's term order depends on the numbers); the O(1) inertia and stiffness stay."""
    states = set(osc.x) | set(osc.acc)
    values: dict = {}
    eqs = []
    for r, e in enumerate(osc.equations):
        out, pending = sp.Integer(0), []
        for term in sp.Add.make_args(sp.expand(e)):
            c, rest = term.as_coeff_Mul()
            if not term.has(osc.eps) and term.has(*states):
                out += term
            else:
                pending.append((sp.srepr(rest), c, rest))
        for _, c, rest in sorted(pending, key=lambda p: p[0]):
            s = sp.Symbol(f"k{r}_{len(values)}", real=True)
            values[s] = c
            out += s * rest
        eqs.append(out)
    return WeaklyNonlinearSystem(osc.coordinates, tuple(eqs), osc.eps, dict(osc.parameters), (), osc.source), values


def _timed(f):
    start = time.perf_counter()
    out = f()
    return out, time.perf_counter() - start


def _cache_part(co, cases, repeats: int) -> None:
    print("1. disk cache: seconds per case (median of", repeats, "; cold = derive + read-back check + store)")
    print(f"   {'case':48s} {'no cache':>9s} {'cold':>8s} {'warm':>8s} {'speed-up':>9s}")
    for case in cases:
        osc, rels = dm._with_numbers(dm.modal_oscillators(co), case.relations, case.variable)
        plain, cold, warm = [], [], []
        for _ in range(repeats):
            with tempfile.TemporaryDirectory() as folder:
                os.environ["MOTORLINK_CACHE_DIR"] = folder
                plain.append(_timed(lambda: solvability_conditions(osc, rels, order=1, cache=False))[1])
                cold.append(_timed(lambda: solvability_conditions(osc, rels, order=1))[1])
                warm.append(_timed(lambda: solvability_conditions(osc, rels, order=1))[1])
        p, c, w = (statistics.median(x) for x in (plain, cold, warm))
        print(f"   {case.name:48s} {p:9.2f} {c:8.2f} {w:8.3f} {p / w:8.0f}x")


def _symbolic_part(co, cases, seed: int) -> None:
    print("2. symbolic coefficients: one derivation, numbers substituted, against the numeric derivation")
    rng = np.random.default_rng(seed)

    def perturbed(a):
        return a * (1 + 0.1 * rng.standard_normal(np.shape(a)))

    designs = [("paper", co)] + [(f"random {i + 1}", dataclasses.replace(
        co, omega=perturbed(co.omega), xi=perturbed(co.xi), F0D=perturbed(co.F0D.real) + 1j * perturbed(co.F0D.imag),
        b=perturbed(co.b), K01=perturbed(co.K01), K0eps=perturbed(co.K0eps))) for i in range(3)]
    for case in cases:
        sym0, _ = symbolic_coefficients(dm.modal_oscillators(co))
        res, t_sym = _timed(lambda: solvability_conditions(sym0, list(case.relations), order=1, cache=False))
        print(f"   {case.name}: symbolic derivation {t_sym:.2f} s")
        for name, c in designs:
            osc = dm.modal_oscillators(c)
            sym, values = symbolic_coefficients(osc)
            same = [sp.srepr(e) for e in sym.equations] == [sp.srepr(e) for e in sym0.equations]
            values.update({s: sp.Rational(repr(float(v))) for s, v in osc.parameters.items()
                           if s.name.startswith("omega") or (s.name in ("Omega0", "Omega1") and s.name != case.variable)})
            osc_n, rels_n = dm._with_numbers(osc, case.relations, case.variable)
            num, t_num = _timed(lambda: solvability_conditions(osc_n, rels_n, order=1, cache=False))
            sub, t_sub = _timed(lambda: {f: [sp.expand(e.xreplace(values)) for e in getattr(res, f)] for f in FIELDS})
            exact = all(sp.expand(a - b) == 0 for f in FIELDS for a, b in zip(sub[f], getattr(num, f)))
            print(f"     {name:9s}: same structure {same}; numeric derivation {t_num:.2f} s, substitution {t_sub:.3f} s; "
                  f"{', '.join(FIELDS)} {'exactly equal' if exact else 'DIFFER'}; notes equal {res.notes == num.notes}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--cases", type=int, default=3, help="how many of the paper's cases (1-3)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--skip-symbolic", action="store_true")
    args = parser.parse_args()
    system = build_system("paper-1links")
    ms = system.modal(system.dofmap.n_independent, angle=0.0)
    co = dm.modal_coefficients(ms, (1, 2, 3))
    cases = dm.paper_cases(system.design.paper, 3, include_motor=True)[: args.cases]
    keep = os.environ.get("MOTORLINK_CACHE_DIR")
    try:
        _cache_part(co, cases, args.repeats)
    finally:
        if keep is None:
            os.environ.pop("MOTORLINK_CACHE_DIR", None)
        else:
            os.environ["MOTORLINK_CACHE_DIR"] = keep
    if not args.skip_symbolic:
        _symbolic_part(co, cases, args.seed)


if __name__ == "__main__":
    main()
