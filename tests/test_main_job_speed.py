"""The main job's speed-ups give the results of the paths they replace (issue 15, goal 5).

References: the previous path of each change, kept reachable by an option and run here in
the same process: the CVODES integration on MX symbols (``sx=False``), the multiple-scales
case analysis without the memo (``cache=False``), and one ``savefig`` per format with its
own layout. No timing is asserted (speed lives in ``benchmarks/bench_main_job.py``).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from motorlink.analysis import design_modal as dm
from motorlink.analysis.design_response import _integrate
from motorlink.model import build_system
from motorlink.reports.plotting.style import new_figure, save_figure


@pytest.fixture(scope="module")
def coefficients():
    system = build_system("paper-1links")
    ms = system.modal(system.dofmap.n_independent, angle=0.0)
    return system, dm.modal_coefficients(ms, (1,))


# ----------------------------------------------------------------- integrator
def test_sx_integration_equals_the_mx_path(coefficients):
    """The ODE on SX symbols gives the MX call graph's trajectory to 1e-10 (the same operations)."""
    import casadi as ca

    system, _ = coefficients
    ms = system.modal(system.dofmap.n_independent, angle=0.0)
    co = dm.modal_coefficients(ms, (1, 2, 3))
    g = dm.modal_rhs(co)
    pw = ca.DM([co.crank_speed, co.magnetic_frequency])

    def f(t, x):
        return ca.vertcat(x[3:], g(t, x[:3], x[3:], pw))

    period = 2 * math.pi / co.crank_speed
    tgrid = np.linspace(0.0, 2 * period, 201)
    new, st_new = _integrate(f, 6, tgrid, "cvodes", 1e-8, 1e-12)
    old, st_old = _integrate(f, 6, tgrid, "cvodes", 1e-8, 1e-12, sx=False)
    scale = np.abs(old).max()
    assert scale > 0
    assert np.abs(new - old).max() <= 1e-10 * scale
    assert st_new["steps"] == st_old["steps"]


def test_integration_falls_back_to_mx_for_an_mx_only_rhs():
    """A right-hand side that refuses SX input is integrated on MX symbols (same result)."""
    import casadi as ca

    tgrid = np.linspace(0.0, 1.0, 11)

    def f(t, x):
        if isinstance(x, ca.SX):
            raise NotImplementedError("MX only")
        return ca.vertcat(x[1], -x[0] + ca.cos(t))

    X, _ = _integrate(f, 2, tgrid, "cvodes", 1e-10, 1e-12)
    exact = 0.5 * tgrid * np.sin(tgrid)  # x'' + x = cos t from rest
    assert np.abs(X[:, 0] - exact).max() < 1e-8


# ----------------------------------------------------------------- case-analysis memo
def test_case_analysis_memo_returns_the_derived_result(coefficients):
    """A repeated analyze_case gives the uncached numbers exactly, as an independent copy."""
    _, co = coefficients
    case = dm.design_case("10*Omega1 ≈ omega1", [(0, 10, -1)], "paper", "super-harmonic")
    dm.clear_analysis_memo()
    first = dm.analyze_case(co, case)
    assert len(dm._ANALYSIS_MEMO) >= 1
    again = dm.analyze_case(co, case)
    fresh = dm.analyze_case(co, case, cache=False)
    for other in (again, fresh):
        assert other is not first
        assert other.notes == first.notes
        assert other.excited == first.excited and other.centre == first.centre
        assert [str(e) for e in other.solvability.conditions] == [str(e) for e in first.solvability.conditions]
        if first.curve is not None:
            for k in ("sigma", "a", "stable", "excitation"):
                np.testing.assert_array_equal(other.curve[k], first.curve[k])
        assert other.peak == first.peak
    again.notes.append("changed by the caller")
    assert dm.analyze_case(co, case).notes == first.notes


def test_case_analysis_memo_is_bounded(coefficients, monkeypatch):
    _, co = coefficients
    monkeypatch.setattr(dm, "ANALYSIS_MEMO_SIZE", 1)
    dm.clear_analysis_memo()
    case = dm.design_case("10*Omega1 ≈ omega1", [(0, 10, -1)], "paper", "super-harmonic")
    dm.analyze_case(co, case, force_scale=1.0)
    dm.analyze_case(co, case, force_scale=1.0, span=0.05)
    assert len(dm._ANALYSIS_MEMO) == 1
    dm.clear_analysis_memo()
    assert not dm._ANALYSIS_MEMO


def test_coefficients_digest_sees_every_number(coefficients):
    """The memo key: equal for a rebuilt system's coefficients, different for a changed number."""
    _, co = coefficients
    rebuilt = build_system("paper-1links")
    again = dm.modal_coefficients(rebuilt.modal(rebuilt.dofmap.n_independent, angle=0.0), (1,))
    assert dm._coefficients_digest(again) == dm._coefficients_digest(co)
    assert dm._coefficients_digest(co.scaled(1.0 + 1e-15)) != dm._coefficients_digest(co)


# ----------------------------------------------------------------- figures
def _figure():
    fig, axes = new_figure(2, 1, width=5.0, height=4.0)
    t = np.linspace(0.0, 1.0, 400)
    for i, ax in enumerate(axes):
        ax.plot(t, np.sin(2 * math.pi * (i + 1) * t), label=rf"$\eta_{{{i + 1}}}$")
        ax.set_xlabel(r"$k\Omega_1$ [Hz]")
        ax.set_title(f"case {i}: a long title that the constrained layout must fit")
        ax.legend(loc="best")
    return fig


def test_one_layout_for_several_formats_gives_the_same_png(tmp_path):
    """Saving PDF, PNG and SVG from one layout gives the PNG a lone save gives, pixel for pixel."""
    from PIL import Image

    save_figure(_figure(), tmp_path / "lone.png")
    fig = _figure()
    engine = fig.get_layout_engine()
    paths = save_figure(fig, tmp_path / "all", formats=("pdf", "png", "svg"))
    assert [p.suffix for p in paths] == [".pdf", ".png", ".svg"] and all(p.stat().st_size > 0 for p in paths)
    assert fig.get_layout_engine() is engine  # restored after the saves
    a = np.asarray(Image.open(tmp_path / "lone.png"))
    b = np.asarray(Image.open(tmp_path / "all.png"))
    assert a.shape == b.shape
    assert np.array_equal(a, b)


# ----------------------------------------------------------------- the engine's messages
def test_numeric_harmonics_write_what_simplify_writes():
    """The note of a resonant forcing ordered soft: the direct real form is simplify's text."""
    import sympy as sp

    from motorlink.equations import TIME
    from motorlink.perturbation.oscillators import _numeric_harmonics

    eps, sig = sp.Symbol("eps", real=True), sp.Symbol("sigma", real=True)
    W0, W1, E0 = sp.symbols("W0 W1 E0", positive=True)
    fast = {sp.Rational(497, 25): W0, sp.Rational(3, 7): W1}
    slow = {sig: E0}
    cases = [
        sp.Rational(33, 200) * E0 * W0 - sp.Rational(58, 2000) * sp.I * E0 * W0 + sp.Rational(33, 200) / (E0 * W0)
        + sp.Rational(58, 2000) * sp.I / (E0 * W0),
        3 * W1 + 3 / W1,
        (2 + sp.I) * W1 + (2 - sp.I) / W1,
        sp.I * W1 / 2 - sp.I / (2 * W1),
        sp.Rational(1, 3) * W0 * E0 + sp.Rational(1, 3) / (W0 * E0) + 5 * W1 + 5 / W1,
        W0 / W1 + W1 / W0,
    ]
    rep = {w: sp.exp(sp.I * nu * TIME) for nu, w in fast.items()}
    rep.update({e_: sp.exp(sp.I * s * eps * TIME) for s, e_ in slow.items()})
    for e in cases:
        ref = sp.simplify(e.xreplace(rep).rewrite(sp.cos))
        assert sp.sstr(_numeric_harmonics(e, fast, slow, eps)) == sp.sstr(ref)
    # not of that form: simplify writes it (a symbolic coefficient, an imaginary remainder)
    F = sp.Symbol("F", real=True)
    assert _numeric_harmonics(F * W1 + F / W1, fast, slow, eps) is None
    assert _numeric_harmonics(sp.I * W1 + sp.I / W1, fast, slow, eps) is None


def test_symbolic_harmonics_write_what_simplify_writes():
    """The same for symbolic amplitudes and phases, F cos(k Omega1 t + phi) (the report's cases)."""
    import sympy as sp

    from motorlink.equations import TIME
    from motorlink.perturbation.oscillators import _numeric_harmonics

    eps, sig = sp.Symbol("eps", real=True), sp.Symbol("sigma", real=True)
    om1, om2 = sp.symbols("omega1 omega2", real=True)
    F, G, phi, psi = sp.symbols("F1_10 G2 phi1_10 psi", real=True)
    W0, W1, E0 = sp.symbols("W0 W1 E0", positive=True)
    fast, slow = {om1: W0, 3 * om2 / 7: W1}, {sig: E0}
    pair = E0 * F * W0 * sp.exp(sp.I * phi) / 2 + F * sp.exp(-sp.I * phi) / (2 * E0 * W0)
    other = G * W1 * sp.exp(sp.I * psi) / 2 + G * sp.exp(-sp.I * psi) / (2 * W1)
    rep = {w: sp.exp(sp.I * nu * TIME) for nu, w in fast.items()}
    rep.update({e_: sp.exp(sp.I * s * eps * TIME) for s, e_ in slow.items()})
    for e in (pair, pair + other, F * G * W1 * sp.exp(sp.I * (phi + sp.pi / 3))
              + F * G * sp.exp(-sp.I * (phi + sp.pi / 3)) / W1):
        ref = sp.simplify(e.xreplace(rep).rewrite(sp.cos))
        assert sp.sstr(_numeric_harmonics(e, fast, slow, eps)) == sp.sstr(ref)
    # not a conjugate pair: left to simplify
    assert _numeric_harmonics(E0 * F * W0 * sp.exp(sp.I * phi) / 2 + F * sp.exp(sp.I * phi) / (2 * E0 * W0),
                              fast, slow, eps) is None
