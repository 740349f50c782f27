"""The NLvib Duffing benchmark with motorlink.numeric.

q'' + 0.05 q' + q + 0.1 q^3 = 0.18 cos(Omega t), Omega from 0.5 to 1.6: frequency-response curve
by collocation and harmonic balance (stability, folds, peak), the backbone curve, a time
simulation on the upper branch with its spectrum, and the period-2 branch of a parametrically
excited Duffing oscillator by branch switching.  Figures go to ``examples/out/`` (or ``--out DIR``).

Run: ``python examples/numeric_duffing.py [--out DIR]``
"""
from __future__ import annotations

from pathlib import Path

import motorlink.numeric as mn
from motorlink.reports.plotting.response import plot_frequency_response
from motorlink.reports.plotting.style import COLORS, new_figure, save_figure

OUT = Path(__file__).resolve().parent / "out"


def main(out: Path = OUT) -> Path:
    out = Path(out)
    duffing = mn.duffing_example()
    opts = mn.ContinuationOptions(step=0.02, max_step=0.05)
    frc = mn.frequency_response(duffing, "Omega", (0.5, 1.6), options=opts)
    hb = mn.frequency_response(duffing, "Omega", (0.5, 1.6), method="harmonic_balance", options=opts)
    bb = mn.backbone(duffing, params={"c": 0.0, "F": 0.0}, amplitude_max=3.0)
    print(frc, hb, bb, sep="\n\n")

    fig, ax = new_figure()
    plot_frequency_response(frc, ax=ax, label="collocation")
    plot_frequency_response(bb, ax=ax, color=COLORS[2], label="backbone")
    ax.set_xlim(0.5, 1.6)
    save_figure(fig, out / "duffing_frc")

    # time response on the upper branch near the peak, and its spectrum
    i = max(range(len(frc)), key=lambda k: frc.first_harmonic[k, 0])
    orbit = frc.orbit(i - 5)
    sim = mn.simulate(duffing.with_params(Omega=float(frc.parameter[i - 5])), (0, 40 * orbit.period),
                      orbit.x[0], samples=8001)
    W = float(frc.parameter[i - 5])
    sim.plot(out / "duffing_time", factors={"Omega": W, "3*Omega": 3 * W, "5*Omega": 5 * W})
    print(sim.spectrum(0, factors={"Omega": W, "3*Omega": 3 * W, "5*Omega": 5 * W}))

    # parametric resonance: trivial branch, period doubling, switch onto the period-2 branch
    pd = mn.parametric_duffing_example()
    trivial = mn.frequency_response(pd, "Omega", (1.9, 2.2), options=mn.ContinuationOptions(step=0.01, max_step=0.02))
    lower = min(trivial.points_of("period_doubling"), key=lambda s: s.parameter)
    sub = mn.switch_branch(trivial, lower, lam_range=(1.9, 2.2), step=0.02)
    print(trivial, sub, sep="\n\n")
    sub.plot(out / "parametric_duffing")
    return out


if __name__ == "__main__":
    import sys

    main(Path(sys.argv[sys.argv.index("--out") + 1]) if "--out" in sys.argv else OUT)
