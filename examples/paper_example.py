"""The paper's example (Section 4), stage by stage, with motorlink's public API.

Run:  python examples/paper_example.py [paper-1links|paper-2links] [--quick] [--out DIR]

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


def main(name: str = "paper-1links", quick: bool = False, out_dir: str | Path | None = None) -> Path:
    from motorlink.design import load_design
    from motorlink.materials import effective_material
    from motorlink.model import build_system
    from motorlink.perturbation.resonance import check_resonances
    from motorlink.reports.plotting.style import save_figure
    from motorlink.symbolic import element_models

    out = Path(out_dir) if out_dir is not None else Path("reports") / f"example-{name}"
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

    print("\n== 7. multiple scales of the paper's cases with the design's own Eq. (36) (Section 3)")
    from motorlink.analysis.design_modal import paper_resonance_analysis

    analysis = paper_resonance_analysis(design, check_angles=12 if quick else 36, max_check_cases=0 if quick else 2)
    for case in analysis.cases:
        sigma = ", ".join(f"{x / (2 * math.pi):+.3f} Hz" for x in case.nominal_detuning)
        state = "holds" if case.holds_at_nominal else "NOT near resonance"
        print(f"  {case.case.name:45s} sigma at the operating speed {sigma}: {state}; "
              + ("excited" if case.excited else "not excited in this model"))
        if case.solvability is not None:
            for A, cond in zip(case.solvability.A, case.solvability.conditions):
                print(f"    d{A}/dT1 = {str(cond)[:110]}")
        if case.peak is not None:
            print(f"    peak modal amplitude {case.peak['a']:.4g} at {case.case.variable} = "
                  f"{case.peak['excitation'] / (2 * math.pi):.4f} Hz")
    analysis.plot(out / "mms_cases.png")

    print("\n== 8. time response of the coupler midpoint (Figs. 8-13)")
    try:
        from motorlink.analysis.design_response import simulate_design
    except ImportError as exc:
        print(f"  not computed: {exc}")
    else:
        tr = simulate_design(design, duration=(0.5 if quick else 2.0))
        print(tr.summary())
        tr.plot(out / "time_response")

    print(f"\nfigures in {out}/; the full report: motorlink analyze {name}")
    return out


if __name__ == "__main__":
    argv = sys.argv[1:]
    out_arg = argv[argv.index("--out") + 1] if "--out" in argv else None
    args = [a for a in argv if not a.startswith("--") and a != out_arg]
    main(args[0] if args else "paper-1links", quick="--quick" in argv, out_dir=out_arg)
