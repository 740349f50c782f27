"""Modes, damping, modal reduction, sweeps, figures and the modes CLI function
(motorlink.model.modal, motorlink.model.system, motorlink.reports.plotting.frequencies).

References: scipy.linalg.eigh (LAPACK's generalized symmetric solver, a different
method than the batched Cholesky + eigh of motorlink); the definitions of Eq. (35)-(36)
(φᵀMφ = I, φᵀKφ = diag ω², C0 = diag 2ξω); and the direct frequency-domain solution
(K − Ω²M + iΩC)U = F of the full linear system against modal superposition over all
modes (exact when every mode is kept).
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.linalg as sl

from motorlink.design import paper_design
from motorlink.errors import DesignError
from motorlink.cli.commands.model import modes_command
from motorlink.model import MotorLinkageSystem
from motorlink.model.modal import damping_matrix, generalized_modes

from figure_checks import assert_axis_labels, assert_has_line, assert_png, axes_of, legend_labels
from golden import assert_golden


@pytest.fixture(scope="module")
def system():
    return MotorLinkageSystem(paper_design("1-links"))


def test_batched_modes_match_scipy(system):
    angles = np.radians([0, 77, 190, 300])
    M, K = system.matrices_over(angles)
    w, phi = generalized_modes(M, K, 8)
    for j in range(angles.size):
        lam = sl.eigh(K[j], M[j], eigvals_only=True, subset_by_index=[0, 7])
        np.testing.assert_allclose(w[j] ** 2, lam, rtol=1e-9)
        np.testing.assert_allclose(phi[j].T @ M[j] @ phi[j], np.eye(8), atol=1e-9)
        np.testing.assert_allclose(phi[j].T @ K[j] @ phi[j], np.diag(w[j] ** 2), atol=1e-7 * w[j, -1] ** 2)


@pytest.mark.parametrize("kind", ["stiffness", "modal"])
def test_damping_definitions(system, kind):
    Mq, Kq = system.matrices(0.5)
    C, xi = damping_matrix(Mq, Kq, kind, 0.03)
    w, phi = generalized_modes(Mq, Kq)
    Cm = phi.T @ C @ phi
    np.testing.assert_allclose(np.diag(Cm), 2 * xi * w, rtol=1e-7)
    assert np.abs(Cm - np.diag(np.diag(Cm))).max() < 1e-7 * np.abs(Cm).max()
    assert xi[0] == pytest.approx(0.03, rel=1e-12)
    if kind == "stiffness":
        np.testing.assert_allclose(xi, 0.03 * w / w[0], rtol=1e-12)
    with pytest.raises(DesignError, match="damping_kind"):
        damping_matrix(Mq, Kq, "viscous", 0.03)


def test_modal_reduction_definitions(system):
    """The ideal-drive reduction (the coupled one: tests/test_rotor_coupling.py)."""
    ms = system.modal(5, angle=0.5, drive="ideal")
    M, K = system.matrices(0.5, independent=False)
    phi = ms.phi
    T = system.T
    np.testing.assert_allclose(phi.T @ M @ phi, np.eye(5), atol=1e-9)
    np.testing.assert_allclose(phi.T @ K @ phi, np.diag(ms.omega**2), atol=1e-7 * ms.omega[-1] ** 2)
    for j in range(3):
        np.testing.assert_allclose(ms.K01[j], phi.T @ system.coupling.K1[j] @ phi)
        np.testing.assert_allclose(ms.K0eps[j], phi.T @ system.coupling.K_eps[j] @ phi)
    # an ideal drive holds the rotor angle: no rotor term reaches the linkage
    assert not np.any(ms.phiT_M_Ueps) and not np.any(ms.Ueps1_phi)
    # F0Dk: modal projection of the series, at a few times
    F = system.self_excitation(theta0=0.5)
    W = system.design.operating.crank_speed
    t = np.array([0.0, 0.013, 0.1])
    direct = F.evaluate(t, include_mean=False) @ phi
    k = np.arange(1, F.terms + 1)
    modal = np.real(np.einsum("kr,kt->tr", ms.F0D, np.exp(1j * np.outer(k, W * t))))
    np.testing.assert_allclose(modal, direct, atol=1e-10 * np.abs(direct).max())
    arrays = ms.to_arrays()
    for key in ("omega", "xi", "F0D", "K011", "K012", "K013", "K0eps1", "K0eps2", "K0eps3", "phiT_M_Ueps",
                "Ueps1_phi"):
        assert key in arrays
    assert "ModalSystem" in ms.summary() and len(ms.to_frame()) == 5
    assert T.shape[1] == 23


def test_all_mode_superposition_equals_direct_solution(system):
    """(K − Ω²M + iΩC) U = F solved directly equals Σ_r φ_r φ_rᵀF/(ω_r² − Ω² + 2iξ_rω_rΩ)."""
    Mq, Kq = system.matrices(1.1)
    C, xi = system.damping(Mq, Kq)
    w, phi = generalized_modes(Mq, Kq)
    F = np.random.default_rng(4).normal(size=Mq.shape[0])
    for Om in (2 * math.pi * 10.0, 2 * math.pi * 77.0):
        direct = np.linalg.solve(Kq - Om**2 * Mq + 1j * Om * C, F)
        modal = phi @ ((phi.T @ F) / (w**2 - Om**2 + 2j * xi * w * Om))
        np.testing.assert_allclose(modal, direct, rtol=1e-6, atol=1e-9 * np.abs(direct).max())


def test_averaged_modal_system(system):
    ms = system.modal(3, matrices="averaged", drive="ideal")
    assert ms.matrices == "averaged" and math.isnan(ms.angle)
    # definition: the mean of the matrices at 360 equally spaced angles
    Ma, Ka = system.averaged()
    th = 2 * np.pi * np.arange(360) / 360
    Ms = [system.matrices(a) for a in th[::45]]
    Mb, Kb = system.averaged(samples=8)
    np.testing.assert_allclose(Mb, np.mean([m for m, _ in Ms], axis=0), rtol=1e-12)
    np.testing.assert_allclose(Kb, np.mean([k for _, k in Ms], axis=0), rtol=1e-12)
    w, _ = generalized_modes(Ma, Ka, 3)
    np.testing.assert_allclose(ms.omega, w, rtol=1e-10)
    with pytest.raises(DesignError, match="count"):
        system.modal(99)


def test_sweep_frame_dict_and_plots(system, tmp_path):
    sw = system.sweep(np.radians(np.arange(0, 360, 15)), 4)
    df = sw.to_frame()
    assert list(df.columns) == ["crank_angle_deg", "f1_hz", "f2_hz", "f3_hz", "f4_hz"] and len(df) == 24
    assert np.all(np.diff(sw.frequencies_hz, axis=1) > 0)
    # the figure shows the sweep: one line per mode, x = crank angle [deg] closed at 360, y = f_r [Hz]
    (ax,) = axes_of(sw.plot())
    deg = np.append(np.arange(0, 360, 15), 360.0)
    for r in range(4):
        assert_has_line(ax, deg, np.append(sw.frequencies_hz[:, r], sw.frequencies_hz[0, r]), label=f"mode {r + 1}")
    assert legend_labels(ax) == ["mode 1", "mode 2", "mode 3", "mode 4"]
    assert_axis_labels(ax, "deg", "Hz")
    sw.plot(tmp_path / "freq.png")
    assert_png(tmp_path / "freq.png")
    assert not (tmp_path / "freq.pdf").exists()  # --plot x.png writes x.png only (issue 14)
    # the mode shape is drawn on the mechanism at the sweep's 4th angle (45 deg): O2, A, B, O4 of the four-bar
    (ax,) = axes_of(sw.plot_mode(1, 3))
    st = system.fourbar.solve(np.radians([45.0]))
    joints = np.array([[0.0, 0.0], st.A[0], st.B[0], st.O4[0]])
    assert_has_line(ax, joints[:, 0], joints[:, 1], label="undeformed")
    assert f"{sw.frequencies_hz[3, 0]:.2f} Hz" in ax.get_title() and "45°" in ax.get_title()
    assert_axis_labels(ax, "m", "m")


def test_modes_command_json_and_table(tmp_path):
    out = json.loads(modes_command("paper-1links", angles="0:360:90", count=3, as_json=True,
                                   plot=tmp_path / "m.png"))
    assert out["crank_angle_deg"] == [0.0, 90.0, 180.0, 270.0]
    assert len(out["frequency_hz"]) == 4 and all(len(r) == 3 for r in out["frequency_hz"])
    assert all(r == sorted(r) for r in out["frequency_hz"])
    assert_png(tmp_path / "m.png")
    text = modes_command("paper-2links", angles="0:360:120", count=2, no_motor=True)
    assert "without the motor" in text and "f2 [Hz]" in text
    with pytest.raises(DesignError, match="angles"):
        modes_command("paper-1links", angles="0:360:-5")
    with pytest.raises(DesignError, match="count"):
        modes_command("paper-1links", count=0)


def test_modal_force_plot_and_frequency_only_sweep(system, tmp_path):
    modal = system.modal(3)
    (ax,) = axes_of(modal.plot())
    # one bar per (k, mode), heights |F0Dk| of each mode in turn; one dotted line per natural frequency shown
    heights = np.array([b.get_height() for b in ax.patches]).reshape(modal.count, -1).T
    np.testing.assert_allclose(heights, np.maximum(modal.F0D_amplitude, 1e-300), rtol=1e-12)
    assert legend_labels(ax) == ["mode 1", "mode 2", "mode 3"]
    assert_axis_labels(ax, "Hz", None)
    modal.plot(tmp_path / "mf.png")
    assert_png(tmp_path / "mf.png")
    sw = system.sweep(np.radians([0.0, 90.0]), 3, shapes=False)
    assert sw.shapes is None
    np.testing.assert_allclose(sw.frequencies_hz, system.sweep(np.radians([0.0, 90.0]), 3).frequencies_hz, rtol=1e-10)
    with pytest.raises(ValueError, match="shapes"):
        sw.plot_mode(1, 0)


@pytest.mark.parametrize("variant", ["1-links", "2-links"])
def test_paper_frequencies_at_crank_angle_0_are_unchanged(variant):
    """Regression guard (tests/data/golden.toml): the presets' first three frequencies at crank angle 0."""
    f = MotorLinkageSystem(paper_design(variant)).sweep(np.radians([0.0]), 3).frequencies_hz[0]
    assert_golden("modal.frequencies_hz_at_crank_angle_0", variant, list(f))
