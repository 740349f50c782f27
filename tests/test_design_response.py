"""Design-level time response and spectrum (paper Figs. 8-13 analogues).

References: scipy's solve_ivp (BDF, a different integrator from CasADi's CVODES); the full
24-DOF Eq. (34) against the modal Eq. (36) with all modes (a different formulation of the
same equations); synthetic signals with known tones (exact amplitudes and frequencies).
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from motorlink.cli.commands.numeric import simulate_command
from motorlink.errors import DesignError
from motorlink.analysis.design_response import (
    amplitude_spectrum,
    label_frequency,
    simulate_design,
)

from figure_checks import assert_axis_labels, assert_has_line, assert_png, axes_of
from golden import assert_golden

MODES10 = tuple(range(1, 11))


@pytest.fixture(scope="module")
def responses():
    """Both presets with and without the motor, modal model (10 modes), 3 s from rest."""
    out = {}
    for name in ("paper-1links", "paper-2links"):
        for motor in (False, True):
            out[(name, motor)] = simulate_design(name, duration=3.0, include_motor=motor, model="modal",
                                                 modes=MODES10)
        out[(name, "ideal")] = simulate_design(name, duration=3.0, include_motor=False, model="modal", modes=MODES10,
                                               epsilon_terms=("damping",))
    return out


def test_cvodes_agrees_with_scipy():
    kw = dict(duration=0.4, model="modal", modes=(1, 2, 3, 4, 5, 6))
    a = simulate_design("paper-1links", **kw)
    b = simulate_design("paper-1links", method="scipy", **kw)
    assert np.abs(a.response - b.response).max() <= 1e-6 * np.abs(a.response).max()


def test_full_eq34_agrees_with_modal_eq36_all_modes():
    """Ideal drive: the 24-DOF Eq. (34) and Eq. (36) with all modes are the same equations
    (1e-7). With the motor: the coupled Eq. (34) with the rotor angle as a state against
    Eq. (36) on all coupled modes; they differ only in the electromechanical torque (a lag state
    in the full model, its frequency-domain damping c(ω_r) in the modal one) — measured 7.1e-3
    of the response over 50 ms, allowed 1e-2."""
    from motorlink.model import build_system

    n = build_system("paper-1links", include_motor=False).dofmap.n_independent
    full = simulate_design("paper-1links", duration=0.05, include_motor=False)
    modal = simulate_design("paper-1links", duration=0.05, include_motor=False, model="modal",
                            modes=tuple(range(1, n + 1)))
    assert np.abs(full.response - modal.response).max() <= 1e-7 * np.abs(full.response).max()
    np.testing.assert_allclose(full.U, modal.U, rtol=0, atol=1e-7 * np.abs(full.U).max())
    full = simulate_design("paper-1links", duration=0.05)
    modal = simulate_design("paper-1links", duration=0.05, model="modal", modes=tuple(range(1, 24)))
    assert np.abs(full.response - modal.response).max() <= 1e-2 * np.abs(full.response).max()
    # the rotor angle: the modal model holds the elastic part −mᵀq/J (the rigid mode, the speed
    # ripple driven by ½J'(θ)Ω1², is apart and decoupled); the full model holds both
    s = build_system("paper-1links")
    op = s.coupled(0.0)
    q = full.U @ np.linalg.pinv(s.T).T
    elastic = -(q @ op.m) / op.J
    assert np.abs(elastic - modal.rotor_angle).max() <= 3e-2 * np.abs(elastic).max()  # measured 2.0e-2
    assert np.abs(full.rotor_angle).max() > 2 * np.abs(elastic).max()  # the speed ripple dominates δ


def test_spectrum_of_known_tones():
    """Tones at 3Ω1, ω1 and Ω0 − Ω1 (on bins) and one off-bin at 5Ω1: amplitudes and labels."""
    W0, W1, nat = 50.0, 4.8, [21.1, 61.7]
    t = np.arange(0, 10.0, 1e-3)
    y = (2e-3 * np.cos(2 * np.pi * 14.4 * t) + 1e-3 * np.sin(2 * np.pi * 21.1 * t + 0.3)
         + 5e-4 * np.cos(2 * np.pi * 45.2 * t) + 3e-4 * np.cos(2 * np.pi * 24.0 * t + 1.0))
    sp_ = amplitude_spectrum(t, y, omega0_hz=W0, omega1_hz=W1, natural_hz=nat)
    want = {14.4: ("3*Omega1", 2e-3), 21.1: ("omega1", 1e-3), 45.2: ("Omega0 - Omega1", 5e-4),
            24.0: ("5*Omega1", 3e-4)}
    for f, (lab, amp) in want.items():
        p = sp_.peak_near(f)
        assert p is not None, f
        assert p.label == lab
        assert p.frequency_hz == pytest.approx(f, abs=0.01)
        assert p.amplitude == pytest.approx(amp, rel=0.01)
    off = amplitude_spectrum(t[:9500], y[:9500] + 4e-4 * np.cos(2 * np.pi * 33.33 * t[:9500]), omega0_hz=W0,
                             omega1_hz=W1, natural_hz=nat)
    p = off.peak_near(33.33, 0.05)
    assert p is not None and p.amplitude == pytest.approx(4e-4, rel=0.03)  # log-parabola on Hann: <= 3 % bias
    assert label_frequency(7.77, W0, W1, nat, tolerance_hz=0.01) == ("", "", ())


def test_spectrum_bad_input():
    with pytest.raises(DesignError, match="uniformly"):
        amplitude_spectrum(np.array([0, 1, 3] + list(range(4, 20)), float), np.zeros(19), omega0_hz=50,
                           omega1_hz=4.8, natural_hz=[20])
    with pytest.raises(DesignError, match="non-finite"):
        amplitude_spectrum(np.arange(20.0), np.full(20, np.nan), omega0_hz=50, omega1_hz=4.8, natural_hz=[20])


def test_figs_8_13_qualitative(responses):
    """Peaks at kΩ1 (the paper's 'forced vibrations') in every case; no Ω0 line (the rotor
    transverse DOFs do not couple to the linkage, so the magnetic terms never reach it).
    Without the motor the crank is driven at constant speed (an ideal drive, no rotor equation),
    which equals the modal model with damping only; with the motor the coupled modes (finite
    J0, rotor angle free) change the response by several per cent (paper claim (1))."""
    for (name, motor), r in responses.items():
        sp_ = r.spectrum()
        labels = [p.label for p in sp_.peaks]
        for k in ("Omega1", "2*Omega1", "3*Omega1", "4*Omega1"):
            assert k in labels, (name, motor, labels)
        assert not r.omega0_active
        assert all(not p.label.startswith("Omega0") for p in sp_.peaks)
    for name in ("paper-1links", "paper-2links"):
        a, b = responses[(name, False)].rms, responses[(name, True)].rms
        # the paper's claim (1), recomputed with the coupled rotor (10 modes, 3 s from rest):
        # 1-links 3.0 % smaller, 2-links 9.6 % larger than with the ideal drive (stored as golden values)
        assert abs(b / a - 1) > 0.02
        assert_golden("design_response.rms_coupled_over_ideal", name, b / a)
        assert responses[(name, "ideal")].rms == pytest.approx(a, rel=0.02)


def test_figures_written(responses, tmp_path):
    for (name, motor), r in responses.items():
        # above: the time history in mm; below: the spectrum with every listed peak marked where it is
        top, bottom = axes_of(r.plot())
        assert_has_line(top, r.t, r.response * 1e3)
        assert_axis_labels(top, "s", "mm")
        assert_axis_labels(bottom, "Hz", "m")
        for p in r.spectrum().peaks:
            assert any(np.allclose(ln.get_xdata(), [p.frequency_hz], rtol=1e-12)
                       and np.allclose(ln.get_ydata(), [p.amplitude], rtol=1e-12) for ln in bottom.get_lines()), p
    r.plot(tmp_path / "figure")
    assert_png(tmp_path / "figure.png")
    r = responses[("paper-1links", True)]
    assert "spectral peaks" in r.summary()
    df = r.to_frame()
    assert list(df.columns[:2]) == ["t", "response"] and len(df) == r.t.size


def test_simulate_command_json(tmp_path):
    out = simulate_command("paper-1links", duration=0.25, no_motor=True, as_json=True, model="modal",
                           plot=tmp_path / "sim")
    d = json.loads(out)
    assert d["include_motor"] is False and d["node"] == "coupler_mid" and d["peaks"]
    assert len(d["t"]) == len(d["response_m"]) > 100
    assert_png(tmp_path / "sim.png")
    assert "Time response" in simulate_command("paper-2links", duration=0.25, model="modal")
    with pytest.raises(DesignError, match="revolution"):
        simulate_command("paper-2links", duration=0.05, model="modal")


def test_simulate_command_full_model_uses_the_exponential_integrator():
    """``simulate --model full`` integrates the split form by the exponential integrator where it
    holds the design (analysis.design_response.time_method); the record equals CVODES's (the
    library default, the reference here) to 1e-7 of its largest value."""
    from motorlink.analysis.design_response import simulate_design

    d = json.loads(simulate_command("paper-1links", duration=0.25, as_json=True, model="full"))
    assert d["method"] == "exponential"
    ref = simulate_design("paper-1links", duration=0.25, model="full", method="cvodes", rtol=1e-10, atol=1e-13)
    got = np.interp(ref.t, d["t"], d["response_m"])
    assert np.max(np.abs(got - ref.response)) <= 1e-7 * np.max(np.abs(ref.response))


@pytest.mark.parametrize(
    "kw,match",
    [
        ({"matrices": "averaged"}, "matrices"),
        ({"method": "rk4"}, "method"),
        ({"model": "modal", "matrices": "configuration"}, "frozen"),
        ({"duration": -1.0}, "duration"),
        ({"sample_rate": 1.0}, "sample_rate"),
        ({"node": "crank_tip"}, "node"),
        ({"epsilon_terms": ("damping",)}, "epsilon_terms"),
        ({"include_mean_force": True, "matrices": "configuration"}, "include_mean_force"),
    ],
)
def test_bad_input(kw, match):
    with pytest.raises(DesignError, match=match):
        simulate_design("paper-1links", **kw)


def test_configuration_matrices_close_to_frozen_at_start():
    """Over 8 ms the crank turns 14 deg: configuration-dependent and frozen matrices (with the
    mean self-excitation force, which the configuration force contains) give the same start of
    the response within 3 % (same M, K, force at t = 0; they part as the configuration moves)."""
    a = simulate_design("paper-1links", duration=0.008, matrices="configuration")
    b = simulate_design("paper-1links", duration=0.008, include_mean_force=True)
    assert np.abs(a.response - b.response).max() <= 0.03 * np.abs(b.response).max()
