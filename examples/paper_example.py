"""The paper's example (Section 4), stage by stage, with motorlink's public API.

Run:  python examples/paper_example.py [paper-1links|paper-2links] [--quick]

Each stage prints its result object and writes a figure under ``reports/example-<design>/``:
design → effective composite (Section 2.2) → element models (Eq. 1-16) → the system and its
natural frequencies over the crank cycle (Eq. 17-20, 35) → modal equations (Eq. 36) →
resonance check (Eq. 37) → multiple scales of the paper's cases → time response of the
coupler midpoint (Figs. 8-13).  ``motorlink analyze`` runs the same chain and writes the
LaTeX report (:func:`motorlink.reports.analyze.run_analysis`).
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np


def main(name: str = "paper-1links", quick: bool = False) -> None:
    from motorlink.design import load_design
    from motorlink.materials import effective_material
    from motorlink.model import build_system
    from motorlink.perturbation.resonance import check_resonances
    from motorlink.reports.plotting.style import save_figure
    from motorlink.symbolic import element_models

    out = Path("reports") / f"example-{name}"
    out.mkdir(parents=True, exist_ok=True)

    print("== 1. the design (Section 4 (1)-(4))")
    design = load_design(name)
    print(design.summary())

    print("\n== 2. effective braided composite (Section 2.2, Eq. 9-14)")
    eff = effective_material(design.linkage.crank.material)
    print(eff.summary())
    fig, _ = eff.plot()
    save_figure(fig, out / "material")

    print("\n== 3. element models derived by SymPy (Eq. 1-16, Appendix)")
    em = element_models(eccentricity_order=design.options.eccentricity_order,
                        mmf_pole_pairs=design.motor.mmf_pole_pairs)
    print(em.summary())
    print("  T2 =", em.sympy["T2"])

    print("\n== 4. natural frequencies over the crank cycle (Eq. 17-20, 35)")
    angles = np.radians(np.arange(0, 360, 30 if quick else 10))
    system = build_system(design)
    sweep = system.sweep(angles, 5)
    print(sweep)
    sweep.plot(out / "frequencies")
    sweep.plot_mode(1, 0, out / "mode1")
    alone = build_system(design, include_motor=False).sweep(angles, 5)
    print(alone)

    print("\n== 5. modal equations (Eq. 36) at crank angle 0")
    modal = system.modal(3)
    print(modal)

    print("\n== 6. resonance conditions over the cycle (Eq. 37, 5 % tolerance)")
    report = check_resonances(sweep.frequencies_hz[:, :3], design.magnetic_frequency / (2 * math.pi),
                              design.operating.crank_speed / (2 * math.pi), kmax=design.options.fourier_terms,
                              crank_angles_deg=np.degrees(angles))
    print("\n".join(report.summary().splitlines()[:14]), "\n  ...")
    for expr in ("10*Omega1 - omega1", "Omega0 - Omega1 - omega1", "11*Omega1 - omega1", "Omega0 + Omega1 - omega1"):
        i = report.find(expr)
        print(f"  paper case {expr:28s}: " + ("found: " + str(report.conditions[i]) if i is not None else
                                               "not met by this model's frequencies"))

    print("\n== 7. multiple scales of the paper's super-harmonic case, closed form (Section 3)")
    from motorlink.perturbation.mms import solvability_conditions
    from motorlink.reports.analyze import case_relation, modal_oscillators, slow_flow_response

    k = 10 if "1links" in name else 11
    oscillators, symbols = modal_oscillators(modal, (1,), (k,))
    relation, _, _ = case_relation((0, k, -1, 0, 0), modal.count)
    sol = solvability_conditions(oscillators, relation)
    print(sol.summary())
    values = {n: v for n, _, v, _ in symbols}
    sigma = np.linspace(-40, 40, 201)
    resp = slow_flow_response(sol, values, sigma)
    i = int(np.nanargmax(resp["amplitude"][:, 0]))
    print(f"  peak modal amplitude {resp['amplitude'][i, 0]:.4g} at sigma = {sigma[i] / (2 * math.pi):+.3f} Hz "
          f"(nominal F0D{k}; the case's own crank speed is (omega1/{k}) = {modal.frequencies_hz[0] / k:.3f} Hz)")

    print("\n== 8. time response of the coupler midpoint (Figs. 8-13)")
    try:
        from motorlink.analysis.design_response import simulate_design
    except ImportError as exc:
        print(f"  not computed: {exc}")
    else:
        tr = simulate_design(design, duration=(1.0 if quick else 2.0))
        print(tr.summary())
        tr.plot(out / "time_response")

    print(f"\nfigures in {out}/; the full report: motorlink analyze {name}")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    main(args[0] if args else "paper-1links", quick="--quick" in sys.argv)
