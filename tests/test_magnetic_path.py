"""The magnetic path (issue 11): flexible shaft, eccentricity, unbalanced magnetic pull.

References, each independent of the code under test:

* Blevins, *Formulas for Natural Frequency and Mode Shape* (1979), Table 8-1: simply supported
  beam λ = π, 2π; cantilever λ = 1.87510407, 4.69409113; f = λ²/(2πL²)√(EI/ρA).
* Jeffcott rotor (Genta, *Dynamics of Rotating Systems*, 2005, Sect. 3.2) on a massless simply
  supported shaft: k = 3EI L/(a² b²) at a, b from the bearings, with the unbalanced magnetic
  pull as a negative stiffness: ω² = (k − k_UMP)/m.
* The classical linear unbalanced magnetic pull of a sinusoidal air-gap field of amplitude
  B_m = μ0 F_m/g over the mean gap g (Maxwell stress B²/2μ0 on the permeance 1/(g(1 − ε cos α)),
  first order in ε = e/g; e.g. Früchtenicht, Jordan & Seinsch, *Arch. Elektrotech.* 65 (1982)):
  F = π R L B_m² e/(2 μ0 g), i.e. k_UMP = π R L B_m²/(2 μ0 g), valid for ε ≪ 1.
* Superposition: the steady line of a linear modal system by time integration (CVODES) against
  the direct frequency-domain solve of the same lines.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg as sl

from motorlink.analysis.design_response import simulate_design
from motorlink.analysis.magnetic_response import magnetic_line_response
from motorlink.design import EccentricitySpec, paper_design
from motorlink.errors import DesignError
from motorlink.model import MotorLinkageSystem
from motorlink.model.flexible_shaft import hermite_beam, shaft_plane_matrices
from motorlink.model.magnetic_path import magnetic_forcing

ECC = EccentricitySpec(static=25e-6, dynamic=10e-6)


def _design(variant="1-links", shaft="flexible", ecc=ECC, **motor):
    d = paper_design(variant)
    return d.with_(motor=replace(d.motor, eccentricity=ecc, shaft=replace(d.motor.shaft, model=shaft), **motor))


@pytest.mark.parametrize("bc, lams", [("pinned", (math.pi, 2 * math.pi)), ("cantilever", (1.87510407, 4.69409113))])
def test_shaft_element_against_blevins(bc, lams):
    sh = paper_design("1-links").motor.shaft
    rhoA, EI, L, n = sh.density * sh.area, sh.youngs_modulus * sh.second_moment, 0.2, 48
    M = np.zeros((2 * n + 2, 2 * n + 2))
    K = np.zeros_like(M)
    for e in range(n):
        m, k = hermite_beam(L / n, rhoA, EI)
        ix = np.ix_(range(2 * e, 2 * e + 4), range(2 * e, 2 * e + 4))
        M[ix] += m
        K[ix] += k
    held = [0, 2 * n] if bc == "pinned" else [0, 1]
    free = np.setdiff1d(np.arange(2 * n + 2), held)
    f = np.sqrt(sl.eigh(K[np.ix_(free, free)], M[np.ix_(free, free)], eigvals_only=True)[:2]) / (2 * math.pi)
    ref = np.array(lams) ** 2 / (2 * math.pi * L**2) * math.sqrt(EI / rhoA)
    assert np.abs(f / ref - 1).max() < 1e-6


def test_rotor_critical_speed_jeffcott_with_magnetic_pull():
    """The flexible shaft's rotor mode (massless shaft, rigid bearings) with the design's mean pull
    stiffness against ω² = (k − k_UMP)/m."""
    d = _design()
    sh = replace(d.motor.shaft, density=0.0)  # a massless shaft: the slopes condense exactly (Guyan)
    Mp, Kp = shaft_plane_matrices(sh, d.motor.rotor_mass)
    s = MotorLinkageSystem(d)
    k_ump = -s.coupling.K1[0][0, 0]
    Kp = Kp.copy()
    Kp[2, 2] -= k_ump
    free = [1, 2, 3, 5, 6, 7]  # B1, B2 translations held (rigid bearings)
    flex = np.linalg.inv(Kp[np.ix_(free, free)])
    w = math.sqrt(1.0 / flex[1, 1] / Mp[2, 2])
    a, b = sh.l11, sh.l12
    EI = sh.youngs_modulus * sh.second_moment
    k = 3 * EI * (a + b) / (a * a * b * b)
    assert w == pytest.approx(math.sqrt((k - k_ump) / d.motor.rotor_mass), rel=1e-6)
    assert k_ump > 0 and k_ump < k  # the pull softens, the shaft still holds


def test_static_pull_against_the_classical_formula():
    d = _design(ecc=EccentricitySpec(static=10e-6))
    m = d.motor
    s = MotorLinkageSystem(d)
    F_res = abs(m.stator_mmf + m.rotor_mmf * np.exp(-1j * m.current_phase))
    Bm = m.permeability * F_res / m.sigma
    k = math.pi * m.stator_inner_radius * m.core_length * Bm**2 / (2 * m.permeability * m.sigma)
    assert -s.coupling.K1[0][0, 0] == pytest.approx(k, rel=1e-9)
    mf = magnetic_forcing(d, s.element_models)
    assert np.hypot(*mf.mean_force) == pytest.approx(k * 10e-6, rel=1e-9)  # F = k e, along e
    assert mf.mean_force[0] > 0 and abs(mf.mean_force[1]) < 1e-9 * mf.mean_force[0]


def test_limits_no_eccentricity_and_a_stiff_flexible_shaft():
    base = MotorLinkageSystem(paper_design("1-links"))
    same = MotorLinkageSystem(_design(shaft="paper", ecc=EccentricitySpec()))
    assert same.magnetic_forcing() is None
    a, b = base.modal(5), same.modal(5)
    np.testing.assert_array_equal(a.omega, b.omega)
    np.testing.assert_array_equal(a.F0D, b.F0D)
    assert not a.magnetic_lines and not b.magnetic_lines
    d = _design(ecc=EccentricitySpec())
    stiff = replace(d.motor.shaft, diameter=d.motor.shaft.diameter * 3, density=d.motor.shaft.density / 9)
    s = MotorLinkageSystem(d.with_(motor=replace(d.motor, shaft=stiff)))
    th = np.radians([0.0, 120.0, 240.0])
    # EI × 81 with the shaft mass kept (ρA × 1), towards the paper idealisation (torsion is stiffer too,
    # GJ × 81, so compare with the paper model of the same stiff shaft); measured 3e-4 with the real shaft
    ref = MotorLinkageSystem(paper_design("1-links").with_(motor=replace(base.design.motor, shaft=replace(
        stiff, model="paper"))))
    np.testing.assert_allclose(s.sweep(th, 3).frequencies_hz, ref.sweep(th, 3).frequencies_hz, rtol=2e-5)


def test_flexible_shaft_brings_the_magnetic_terms_to_the_linkage_modes():
    paper = MotorLinkageSystem(_design(shaft="paper")).modal(5)
    flex = MotorLinkageSystem(_design()).modal(5)
    assert np.all(paper.K01[:, :3, :3] == 0)
    assert np.abs(flex.K01[0][:3, :3]).max() > 0 and np.abs(flex.K01[1][:3, :3]).max() > 0
    labels = {(a, n) for a, n in flex.magnetic_lines}
    assert {(0, 1), (2, 0), (2, -1)} <= labels  # Omega1, Omega0, Omega0 - Omega1 (mixed eccentricity)
    F = {ln: np.abs(f[:3]).max() for ln, f in zip(flex.magnetic_lines, flex.magnetic_F0D)}
    P = {ln: np.abs(f[:3]).max() for ln, f in zip(paper.magnetic_lines, paper.magnetic_F0D)}
    assert F[(2, 0)] > 2 * P[(2, 0)]  # the shaft path adds to the torque path


def test_simulated_lines_agree_with_the_frequency_domain_solution():
    """Modal model, the 10 lowest coupled modes, frozen at crank angle 0; the Ω0 and Ω0 − Ω1 lines
    of the global Y displacement of the coupler midpoint after the transient (Hann-weighted
    projection of the difference to the same run without eccentricity), against the direct solve
    of the same 10 modes, both linear (damping as the only ε-term). With every ε-term the quadratic
    torque terms b ηᵀK0ε2,3(t)η couple the eccentricity's Ω1 line with the self-excited 2Ω1 line (the
    modal form of 2E0ᵀQ(t)U) and raise the Ω0 − Ω1 line from 1.37 to 2.17 µm (measured): physics the
    direct solve of the lines alone does not have."""
    d = _design()
    s = MotorLinkageSystem(d)
    modes = tuple(range(1, 11))
    lin = ("damping",)  # the linear modal model the direct solve is (the other ε-terms: see below)
    r = simulate_design(d, duration=3.0, model="modal", modes=modes, sample_rate=1000.0, epsilon_terms=lin)
    # the same run without eccentricity: the difference is the magnetic response alone (superposition;
    # it removes the mm-sized kΩ1 lines, e.g. 9Ω1 = 43.2 Hz beside Ω0 − Ω1 = 45.2 Hz)
    r0 = simulate_design(_design(ecc=EccentricitySpec()), duration=3.0, model="modal", modes=modes,
                         sample_rate=1000.0, epsilon_terms=lin)
    ms = s.modal(s.dofmap.n_independent)
    i = np.array(modes) - 1
    om, C, phi = ms.omega[i], ms.C0[np.ix_(i, i)], ms.phi[:, i]
    els = [e for e in s.dofmap.elements if e.link == "coupler"]
    iy = min(els, key=lambda e: abs(e.s0 - 0.5)).dofs[1]
    keep = r.t >= 1.0 + 1e-12
    t, y = r.t[keep], r.U[keep, iy] - r0.U[keep, iy]
    win = np.hanning(t.size)
    w0, W1 = d.magnetic_frequency / 2, d.operating.crank_speed
    for (a, nn), F in zip(ms.magnetic_lines, ms.magnetic_F0D):
        if (a, nn) not in ((2, 0), (2, -1)):
            continue
        w = a * w0 + nn * W1
        eta = np.linalg.solve(np.diag(om**2) - w * w * np.eye(len(i)) + 1j * w * C, F[i])
        want = abs(phi[iy] @ eta)
        got = 2 * abs(np.sum(win * y * np.exp(-1j * w * t))) / win.sum()
        assert got == pytest.approx(want, rel=0.03), (a, nn)


def test_spectrum_labels_the_omega0_family_and_the_estimate():
    d = _design()
    r = simulate_design(d, duration=4.0, model="modal", modes=tuple(range(1, 11)))
    labels = {p.label for p in r.spectrum(settle=1.0, max_peaks=40, max_hz=120).peaks}
    assert {"Omega0", "Omega0 - Omega1"} <= labels
    off = magnetic_line_response(d)
    tuned = magnetic_line_response(d, tuned_to=("Omega0", 1))
    assert 0.1e-6 < off.largest("Omega0")[1] < 10e-6  # of order 1 um off resonance
    assert tuned.largest("Omega0")[1] > 5 * off.largest("Omega0")[1]
    with pytest.raises(DesignError, match="eccentricity"):
        magnetic_line_response(paper_design("1-links"))


def test_eccentricity_input_is_validated():
    with pytest.raises(DesignError, match="air gap"):
        _design(ecc=EccentricitySpec(static=0.3e-3))
    with pytest.raises(DesignError, match="model"):
        _design(shaft="rigid")
    with pytest.raises(DesignError, match="unbalance"):
        _design(unbalance=-1.0)


def test_check_ranks_omega0_factors_by_the_magnetic_lines():
    """The risk ranking's modal force S of an Ω0 factor includes the eccentricity lines that carry it
    (perturbation/resonance.py ModalForcing), and is the line's |F| where the line dominates."""
    from motorlink.perturbation.resonance import ModalForcing

    ms = MotorLinkageSystem(_design()).modal(3)
    mf = ModalForcing.from_modal(ms)
    line = {ln: f for ln, f in zip(ms.magnetic_lines, ms.magnetic_F0D)}
    S, term = mf.strength([1, -1, 0, 0, 0], 0)  # the factor Omega0 - Omega1 on mode 1
    assert term.startswith("eccentricity") and S >= abs(line[(2, -1)][0])
    assert S == pytest.approx(abs(line[(2, -1)][0]), rel=0.05)
    S0, _ = ModalForcing.from_modal(MotorLinkageSystem(_design(ecc=EccentricitySpec())).modal(3)).strength(
        [1, -1, 0, 0, 0], 0)
    assert S0 < 5e-2 * S  # without eccentricity the quadratic rotor term is left: measured 2.2 % of S


@pytest.mark.slow
def test_which_magnetic_terms_survive_for_p_1_and_p_2():
    """Eq. (4) as printed (P = 1, a 2-pole field) against the design's 4-pole field (P = 2, cold
    derivation ~50 s): with P = 2 the pull no longer pulsates (K12 = K13 = K0eps2 = K0eps3 = 0), so
    no Omega0 line is left; the mean pull K11 and the quadratic torque Q0 are the same.
    Reference: the Maxwell-stress pull of a p-pole-pair field on an eccentric rotor has a 2*omega0
    component only for p = 1 (Früchtenicht et al. 1982)."""
    out = {}
    for P in (1, 2):
        d = _design(mmf_pole_pairs=P)
        s = MotorLinkageSystem(d)
        out[P] = (s.coupling, magnetic_forcing(d, s.element_models))
    c1, m1 = out[1]
    c2, m2 = out[2]
    assert c2.K1[0][0, 0] == pytest.approx(c1.K1[0][0, 0], rel=1e-12)
    assert np.abs(c2.K1[1:]).max() == 0 and np.abs(c2.K_eps[1:]).max() == 0
    assert np.abs(c1.K1[1:]).max() > 0
    assert m2.labels() == ["Omega1"] and "Omega0" in m1.labels()


def test_report_section_on_the_magnetic_path(tmp_path):
    """The report's magnetic-path section (only when the design has one): every line with its
    amplitude and tuned value; it converts to HTML with no unknown command and compiles with
    pdflatex (longtable) when TeX is present."""
    import shutil
    from types import SimpleNamespace

    from motorlink.reports import latex as L
    from motorlink.reports.html import latex_to_html

    d = _design()
    mag = {"off": magnetic_line_response(d)}
    for line in ("Omega0", "Omega0 - Omega1"):
        mag[line] = magnetic_line_response(d, tuned_to=(line, 1))
    text = L._sec_magnetic(SimpleNamespace(design=d, modal=SimpleNamespace(magnetic=mag)))
    assert r"\section{The magnetic path}" in text and r"\Omega_{0}-\Omega_{1}" in text
    assert L._sec_magnetic(SimpleNamespace(design=paper_design("1-links"), modal=None)) == ""
    doc = L.latex_document(text, "magnetic path").replace(r"\usepackage{graphicx}",
                                                          r"\usepackage{graphicx,longtable,booktabs}")
    html = latex_to_html(doc, tmp_path)
    assert not html.unknown
    if shutil.which("pdflatex"):
        src = tmp_path / "m.tex"
        src.write_text(doc)
        pdf, log, why = L.compile_pdf(src)
        assert pdf is not None, why
