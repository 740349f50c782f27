"""Resonances ranked by risk (issue 14 item 3): dwell fraction, modal force, resonant amplitude.

References are independent of motorlink: the measure of {phi : sin(phi) in [s1, s2]} in closed
form, the steady amplitude of a damped linear oscillator (any vibration textbook, e.g. Rao,
Mechanical Vibrations, Eq. 3.30), and the product-to-sum identity checked by an FFT.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from motorlink.errors import DesignError
from motorlink.perturbation.resonance import ModalForcing, check_resonances, relation_latex, relation_unicode


def _forcing(n=2, N=12, F=None, omega_hz=(48.0, 150.0), xi=0.02, crank_hz=4.8, K012=None):
    F0D = np.zeros((N, n)) if F is None else np.asarray(F, float)
    K01 = np.zeros((3, n, n))
    if K012 is not None:
        K01[1] = K012
    return ModalForcing(F0D, 2 * np.pi * np.asarray(omega_hz, float), np.full(n, xi), 2 * np.pi * crank_hz, K01,
                        np.zeros((3, n, n)), np.zeros(n))


def test_dwell_fraction_matches_closed_form():
    # omega1(phi) = 48 (1 + 0.2 sin phi) Hz, 10*Omega1 = 48 Hz: the condition holds where
    # |48/omega1 - 1| <= tol, i.e. sin(phi) in [s1, s2]; its measure is 2 (asin s2 - asin s1) / (2 pi)
    tol = 0.05
    phi = np.arange(0.0, 360.0, 1.0)
    w1 = 48.0 * (1 + 0.2 * np.sin(np.radians(phi)))
    r = check_resonances(np.column_stack([w1, 3.1 * w1]), 50.0, 4.8, kmax=10, tolerance=tol, crank_angles_deg=phi)
    c = r.conditions[r.find("10*Omega1 - omega1")]
    # excitation/natural - 1 in [-tol, tol]  <=>  1/(1+0.2 s) in [1 - tol, 1 + tol]
    s1, s2 = (1 / (1 + tol) - 1) / 0.2, (1 / (1 - tol) - 1) / 0.2
    exact = 2 * (math.asin(s2) - math.asin(s1)) / (2 * math.pi)
    assert c.dwell_fraction == pytest.approx(exact, abs=2e-3)
    assert c.smallest_detuning == 0.0  # the relation is crossed


def test_fixed_frequencies_dwell_is_all_or_nothing():
    r = check_resonances([47.0], 50.0, 4.8, kmax=10)
    c = r.conditions[r.find("10*Omega1 - omega1")]
    assert c.dwell_fraction == 1.0 and math.isnan(c.risk)


def test_peak_amplitude_is_the_damped_oscillator_response():
    # 10*Omega1 = 48 Hz against a fixed omega1 = 48/(1+delta): |F0D_10| drives mode 1
    F = np.zeros((12, 2))
    F[9, 0] = 3.0
    for delta in (0.0, 0.01, 0.03):
        w = 48.0 / (1 + delta)
        fo = _forcing(F=F, omega_hz=(w, 150.0))
        r = check_resonances([w, 150.0], 50.0, 4.8, kmax=12, forcing=fo)
        c = r.conditions[r.find("10*Omega1 - omega1")]
        assert c.forcing == pytest.approx(3.0) and c.forcing_term.startswith("F0Dk")
        om, W, xi = 2 * np.pi * w, 2 * np.pi * 48.0, 0.02
        exact = 3.0 / math.sqrt((om ** 2 - W ** 2) ** 2 + (2 * xi * om * W) ** 2)
        assert c.peak_amplitude == pytest.approx(exact, rel=0.05)  # small-detuning form of the exact amplitude
        assert c.risk == pytest.approx(c.peak_amplitude * c.dwell_fraction)


def test_parametric_term_strength_is_half_the_product():
    # K012 cos(Omega0 t) eta_2(t) with eta_2 = eta cos(k Omega1 t) has a component of amplitude
    # K012 * eta / 2 at Omega0 - k Omega1: measured here by an FFT of the product
    F = np.zeros((12, 2))
    F[2, 1] = 5.0  # 3*Omega1 drives mode 2
    K = np.array([[0.0, 40.0], [40.0, 0.0]])
    fo = _forcing(F=F, omega_hz=(35.6, 150.0), K012=K)
    r = check_resonances([35.6, 150.0], 50.0, 4.8, kmax=12, forcing=fo)
    i = r.find("Omega0 - 3*Omega1 - omega1")
    assert i is not None
    c = r.conditions[i]
    eta = fo.forced_amplitudes()[1, 2]
    fs, T = 4000.0, 25.0  # 25 s: every line on an FFT bin (0.04 Hz)
    t = np.arange(0, T, 1 / fs)
    prod = K[0, 1] * eta * np.cos(2 * np.pi * 3 * 4.8 * t) * np.cos(2 * np.pi * 50.0 * t)
    spec = 2 * np.abs(np.fft.rfft(prod)) / len(t)
    f = np.fft.rfftfreq(len(t), 1 / fs)
    measured = spec[np.argmin(np.abs(f - (50.0 - 3 * 4.8)))]
    assert c.forcing == pytest.approx(measured, rel=1e-6)


def test_ranking_orders_by_risk_and_puts_unexcited_last():
    F = np.zeros((12, 2))
    F[9, 0], F[8, 0] = 1.0, 4.0
    phi = np.arange(0.0, 360.0, 5.0)
    w1 = 45.6 * (1 + 0.08 * np.sin(np.radians(phi)))
    nat = np.column_stack([w1, np.full_like(w1, 150.0)])
    fo = _forcing(F=F, omega_hz=(45.6, 150.0))
    r = check_resonances(nat, 50.0, 4.8, kmax=12, crank_angles_deg=phi, forcing=fo)
    order = r.ranked()
    risks = [r.conditions[i].risk for i in order]
    assert risks == sorted(risks, reverse=True)
    assert r.conditions[order[0]].expression in ("9*Omega1 - omega1", "10*Omega1 - omega1")
    zero = [i for i in order if not r.conditions[i].excited]
    assert zero and order[-len(zero):] == zero  # K01 = 0: every Omega0 condition is unexcited, ranked last
    txt = r.table(top=2)
    assert "not excited by any term of Eq. (36)" in txt and "risk = a_peak * dwell" in txt
    assert len(r.top(2)) == 2 and len(r.top(None)) == len(r.conditions)
    with pytest.raises(DesignError, match="top"):
        r.table(top=0)


def test_forcing_must_cover_the_modes():
    with pytest.raises(DesignError, match="forcing"):
        check_resonances([47.0, 150.0, 260.0], 50.0, 4.8, forcing=_forcing(n=2))


def test_relation_in_typeset_forms():
    assert relation_unicode("10*Omega1 - omega1") == "10Ω₁ − ω₁"
    assert relation_latex("10*Omega1 - omega1") == r"10\Omega_{1}-\omega_{1}"
    assert relation_latex("Omega0 - 2*omega12") == r"\Omega_{0}-2\omega_{12}"
