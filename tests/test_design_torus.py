"""The design torus (issue 11 item 4): Eq. (36) with the magnetic lines as a 2-torus in (Ω0, Ω1).

References, each independent of the torus harmonic balance under test:

* the design's own Eq. (36), :func:`motorlink.analysis.design_modal.modal_rhs` (the hypertime
  form must be that function on θ = (Ω0 t, Ω1 t));
* a design REBUILT with another eccentricity (its ``ModalSystem.magnetic_F0D``): the
  eccentricity polynomial of the torus forcing must reproduce it;
* long time integration (CVODES, ``simulate_design(model="modal")``) from rest: after the
  transient, the lines mΩ0 + nΩ1 of the global Y displacement of the coupler midpoint, taken over
  an exact common period of Ω0 and Ω1 (2.5 s for 50 Hz and 4.8 Hz: every other line is
  orthogonal on it);
* for a linear constant-coefficient Eq. (36) (damping only, magnetic lines only): the direct
  frequency-domain solve η = (K0 − w²I + iwC0)⁻¹F per line (as
  :mod:`motorlink.analysis.magnetic_response`), and for the Hill exponents the eigenvalues of the
  state matrix [[0, I], [−K0, −C0]].
"""
from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from motorlink.analysis.design_modal import modal_coefficients, modal_rhs
from motorlink.analysis.design_response import simulate_design
from motorlink.analysis.design_torus import STATE_SCALE, design_torus_branch, design_torus_problem
from motorlink.cli import main
from motorlink.design import EccentricitySpec, paper_design
from motorlink.errors import DesignError
from motorlink.model import build_system
from motorlink.numeric.quasi_periodic import TorusHarmonicBalance

from figure_checks import assert_png


def _design(es=25e-6, ed=10e-6):
    d = paper_design("1-links")
    return d.with_(motor=replace(d.motor, eccentricity=EccentricitySpec(static=es, dynamic=ed),
                                 shaft=replace(d.motor.shaft, model="flexible")))


@pytest.fixture(scope="module")
def torus_problem():
    return design_torus_problem(_design(), modes=(1, 2, 3))


def test_hypertime_form_is_the_designs_eq36(torus_problem):
    """rhs(t) = modal_rhs(t) of the design (to round-off) and torus_rhs(Ω0t, Ω1t) = rhs(t)."""
    pr, co = torus_problem.problem, torus_problem.coefficients
    g = modal_rhs(co)
    pv = pr.param_vector(None)
    rng = np.random.default_rng(1)
    for t in (0.0, 0.137, 1.91, 7.3):
        x = rng.normal(size=6)
        a = np.array(pr.rhs(t, x, pv)).ravel()
        b = np.array(g(t, STATE_SCALE * x[:3], STATE_SCALE * x[3:], pv[:2])).ravel() / STATE_SCALE
        th = np.array([pv[1] * t, pv[0] * t])
        c = np.array(pr.torus_rhs(th, x, pv)).ravel()
        assert np.abs(a[3:] - b).max() < 1e-12 * np.abs(b).max()
        assert np.abs(a - c).max() < 1e-12 * np.abs(a).max()
        np.testing.assert_allclose(a[:3], x[3:])


def test_eccentricity_polynomial_reproduces_a_rebuilt_design(torus_problem):
    """The forcing at e_static = 40 um, e_dynamic = 4 um of the torus problem built at 25/10 um
    equals the modal forcing of the design rebuilt at 40/4 um (tolerance 1e-9 relative)."""
    assert torus_problem.polynomial_check < 1e-9
    pr = torus_problem.problem
    s = build_system(_design(40e-6, 4e-6))
    co = modal_coefficients(s.modal(s.dofmap.n_independent), (1, 2, 3))
    g = modal_rhs(co)
    pv = pr.param_vector({"e_static": 40.0, "e_dynamic": 4.0})
    z = np.zeros(3)
    for t in (0.011, 0.3, 2.2):
        a = np.array(pr.rhs(t, np.zeros(6), pv)).ravel()[3:] * STATE_SCALE
        b = np.array(g(t, z, z, pv[:2])).ravel()
        assert np.abs(a - b).max() < 1e-9 * np.abs(b).max()


def test_torus_lines_agree_with_long_time_integration(torus_problem):
    """One torus (H = 14, every F0Dk and the magnetic lines, all ε-terms, modes 1-3) against CVODES
    from rest over 7.5 s, lines from the last 2.5 s (an exact common period; the slowest mode decays
    like e^{-4.2 t}). Tolerance: 2e-3 relative on the Ω0-family lines above 0.01 um, 1e-10 m on the
    others (measured 6e-7 .. 4e-4 relative and ~1e-13 m: docs/validation.md)."""
    pr = torus_problem.problem
    pv = pr.param_vector(None)
    hb = TorusHarmonicBalance(pr, 14)
    c, _ = hb.solve(None, pv)
    assert hb.error_estimate(c, pv) < 1e-6
    C = c.reshape(hb.K, hb.nx)[:, :3] * STATE_SCALE
    d = torus_problem.design
    s = build_system(d)
    iy = min((e for e in s.dofmap.elements if e.link == "coupler"), key=lambda e: abs(e.s0 - 0.5)).dofs[1]
    Y = C @ torus_problem.dof_rows[iy]
    r = simulate_design(d, duration=7.5, model="modal", modes=(1, 2, 3), sample_rate=1000.0)
    keep = (r.t >= 5.0 - 1e-9) & (r.t < 7.5 - 1e-9)
    t, y = r.t[keep], r.U[keep, iy]
    assert t.size == 2500
    W = hb.frequencies(pv)
    checked = 0
    for i, k in enumerate(hb.idx[1:], start=1):
        if k[0] == 0:
            continue
        want = math.hypot(Y[2 * i - 1], Y[2 * i])
        got = 2 * abs(np.mean(y * np.exp(-1j * float(k @ W) * t)))
        if want > 1e-8:
            assert got == pytest.approx(want, rel=2e-3), tuple(k)
            checked += 1
        else:
            assert abs(got - want) < 1e-10, tuple(k)
    assert checked >= 6  # Omega0, Omega0 - n*Omega1 (n = 1..4), Omega0 + Omega1
    # simulate's JSON lists the um-level Omega0 family beside the mm-level k*Omega1 peaks, labelled
    peaks = r.to_dict()["peaks"]
    labels = {p["label"] for p in peaks}
    assert {"Omega0", "Omega0 - Omega1", "Omega1"} <= labels
    p0 = next(p for p in peaks if p["label"] == "Omega0")
    assert abs(p0["frequency_hz"] - 50.0) < 0.1


def test_linear_branch_in_omega0_against_the_direct_solve_and_eigenvalues():
    """Damping only, magnetic lines only: the continued torus across Ω0 − Ω1 = ω1 (Ω0 34-38 Hz)
    against the per-line direct solve at the coupler midpoint (1e-8 relative) and its Hill
    exponents against the eigenvalues of the state matrix (1e-8)."""
    tp = design_torus_problem(_design(), modes=(1, 2, 3), epsilon_terms=("damping",), self_excitation=False)
    br = design_torus_branch(None, "Omega0", (34.0, 38.0), problem=tp, harmonics=3)
    assert br.status == "success" and len(br) >= 5 and np.all(br.stable)
    co = tp.coefficients
    C = co.damping_matrix
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-np.diag(co.omega**2), -C]])
    lam = np.linalg.eigvals(A)
    lam = lam[np.argsort(-lam.real, kind="stable")]
    ex = br.branch.exponents
    assert np.abs(np.sort(ex.real, axis=1) - np.sort(lam.real)).max() < 1e-8 * np.abs(lam.real).max()
    W1 = co.crank_speed
    for i, W0 in enumerate(br.values * 2 * math.pi):
        for (a, n), F in zip(tp.lines, co.magnetic_F0D):
            w = 0.5 * a * W0 + n * W1
            want = abs(tp.midpoint_row @ np.linalg.solve(np.diag(co.omega**2) - w * w * np.eye(3) + 1j * w * C, F))
            lab = br.labels[[tuple(k) for k in br.branch.indices].index((a // 2, n))] if a else None
            if lab is None:
                continue
            assert br.line(lab)[i] == pytest.approx(want, rel=1e-8), (lab, W0)
    # the resonance Omega0 - Omega1 = omega1 lies inside: the line peaks there
    k = br.line("Omega0 - Omega1")
    j = int(np.argmax(k))
    assert 0 < j < len(br) - 1
    assert abs((br.values[j] - W1 / (2 * math.pi)) - co.omega[0] / (2 * math.pi)) < 0.5


def test_cli_frc_design_quasi_periodic(tmp_path, capsys):
    d = _design()
    path = tmp_path / "ecc.toml"
    assert main(["init", str(path), "--from", "paper-1links"]) == 0
    out = []
    for ln in path.read_text().splitlines():  # the header line carries a comment
        out.append(ln)
        if ln.startswith("[motor.shaft]"):
            out.append('model = "flexible"')
    path.write_text("\n".join(out) + '\n[motor.eccentricity]\nstatic = "25 um"\ndynamic = "10 um"\n')
    capsys.readouterr()
    rc = main(["frc", str(path), "--quasi-periodic", "--parameter", "e_static", "--range", "20:30",
               "--harmonics", "3", "--json", "--plot", str(tmp_path / "t.png")])
    assert rc == 0
    data = json.loads(capsys.readouterr().out)
    assert data["type"] == "DesignTorusBranch" and data["parameter"] == "e_static" and data["unit"] == "um"
    assert data["values"][0] == 20.0 and data["values"][-1] == pytest.approx(30.0)
    labels = [ln["label"] for ln in data["lines"]]
    assert {"Omega0", "Omega0 - Omega1", "Omega1"} <= set(labels)
    assert_png(tmp_path / "t.png")  # the CLI's --plot writes the file it names
    assert d.motor.eccentricity.static == 25e-6
    assert main(["frc", str(path), "--quasi-periodic", "--parameter", "speed", "--range", "1:2"]) == 1
    assert "e_static" in capsys.readouterr().err
    assert main(["frc", "paper-1links", "--quasi-periodic", "--range", "4:5"]) == 1
    assert "magnetic path" in capsys.readouterr().err


def test_bad_inputs_are_refused():
    with pytest.raises(DesignError, match="parameter"):
        design_torus_branch(_design(), "Omega2", (1, 2))
    with pytest.raises(DesignError, match="air gap"):
        design_torus_branch(_design(), "e_static", (0, 300))
    with pytest.raises(DesignError, match="modes"):
        design_torus_problem(_design(), modes=(0, 1))


def test_spectrum_peaks_carry_combination_labels():
    """label_frequency names a line at m*Omega0 + n*Omega1 by the exact combination (the reference
    is the arithmetic of the base frequencies) and keeps k*Omega1 first; a 2 um line beside a 1 mm
    tone is found by the Hann-windowed spectrum with its label and amplitude (2 % scalloping)."""
    from motorlink.analysis.design_response import amplitude_spectrum, label_frequency

    W0, W1, nat = 50.0, 4.8, (31.66, 38.3, 78.1)
    for f, want in ((W0, "Omega0"), (W0 - W1, "Omega0 - Omega1"), (W0 + 2 * W1, "Omega0 + 2*Omega1"),
                    (12 * W1 - W0, "12*Omega1 - Omega0"), (2 * W0 - 3 * W1, "2*Omega0 - 3*Omega1"),
                    (3 * W1, "3*Omega1")):
        assert label_frequency(f, W0, W1, nat, tolerance_hz=0.25, harmonic_tolerance_hz=0.01)[0] == want, f
    t = np.arange(0, 10.0, 1e-3)
    y = 1e-3 * np.cos(2 * np.pi * W1 * t) + 2e-6 * np.cos(2 * np.pi * (W0 - 2 * W1) * t + 0.3)
    sp = amplitude_spectrum(t, y, omega0_hz=W0, omega1_hz=W1, natural_hz=nat, min_relative_height=1e-4)
    p = sp.peak_near(W0 - 2 * W1)
    assert p is not None and p.label == "Omega0 - 2*Omega1" and p.amplitude == pytest.approx(2e-6, rel=0.02)
    assert sp.peak_near(W1).label == "Omega1"
