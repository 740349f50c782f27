"""Motor element (Eq. 1-7, 22-24, 33, Appendix) against the Appendix formulas and exact integrals.

References:
* the Appendix of the paper: k01 = [[-2g4 - g5 cos - g6 sin, -g5 sin + g6 cos], [., -2g4 + g5 cos
  + g6 sin]], K11, K12, K13 and g4, g5, g6 typed below; Eq. (23) g1, g2, g3;
* the exact permeance integral Int dalpha/(1 - eps cos alpha) = 2 pi/sqrt(1 - eps^2) and its
  moments (closed forms by the residue theorem);
* numerical quadrature (scipy.integrate.quad) of the shape-function integrals and of the
  air-gap integrand, coded independently with numpy;
* two-node linear torsion elements (consistent mass J L/6 [[2,1],[1,2]], stiffness GJ/L [[1,-1],[-1,1]]).
"""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import quad

from motorlink.symbolic import angular_integral, element_models, permeance_series
from motorlink.symbolic.eccentricity import air_gap_integrand
from motorlink.symbolic.motor_element import motor_symbols

S = motor_symbols()


@pytest.fixture(scope="module")
def em():
    """The paper's element models from the session's cache (tests/conftest.py: derived once)."""
    return element_models()


def appendix_g():
    c = sp.pi * S.R1 * S.L01 * S.Lambda0 / (4 * S.sigma**2)
    F1, F2, phi = S.F1m, S.F2m, S.phi
    g4 = c * (F1**2 + F2**2 + 2 * F1 * F2 * sp.cos(phi))
    g5 = c * (F1**2 + F2**2 * sp.cos(2 * phi) + 2 * F1 * F2 * sp.cos(phi))
    g6 = c * (F2**2 * sp.sin(2 * phi) + 2 * F1 * F2 * sp.sin(phi))
    return g4, g5, g6


def eq23_g():
    c = sp.pi * S.R1 * S.L01 * S.Lambda0
    F1, F2, phi = S.F1m, S.F2m, S.phi
    return (c * F1 * F2 * sp.sin(phi), c * (F1 * F2 * sp.cos(phi) + F2**2 * sp.cos(2 * phi)),
            c * (F1 * F2 * sp.sin(phi) + F2**2 * sp.sin(2 * phi)))


def test_k01_equals_appendix_symbolically(em):
    g4, g5, g6 = appendix_g()
    W = 2 * S.omega0 * S.t  # Omega0 t, Eq. (24)
    appendix = sp.zeros(4, 4)
    appendix[0, 0] = -2 * g4 - g5 * sp.cos(W) - g6 * sp.sin(W)
    appendix[0, 1] = appendix[1, 0] = -g5 * sp.sin(W) + g6 * sp.cos(W)
    appendix[1, 1] = -2 * g4 + g5 * sp.cos(W) + g6 * sp.sin(W)
    for name in ("k01_raw", "k01"):
        derived = em.sympy[name]
        difference = (derived - appendix).applyfunc(lambda e: sp.expand(sp.expand_trig(sp.expand(e))))
        assert difference == sp.zeros(4, 4), name


def test_K11_K12_K13_equal_appendix_symbolically(em):
    g4, g5, g6 = appendix_g()
    K11, K12, K13 = sp.zeros(4, 4), sp.zeros(4, 4), sp.zeros(4, 4)
    K11[0, 0] = K11[1, 1] = -2 * g4
    K12[0, 0], K12[0, 1], K12[1, 0], K12[1, 1] = -g5, g6, g6, g5
    K13[0, 0], K13[0, 1], K13[1, 0], K13[1, 1] = -g6, -g5, -g5, g6
    for name, ref in (("K11", K11), ("K12", K12), ("K13", K13)):
        assert sp.simplify(em.sympy[name] - ref) == sp.zeros(4, 4), name


def test_torque_matches_eq23_without_J0(em):
    g1, g2, g3 = eq23_g()
    sig2 = S.sigma**2
    assert sp.simplify(em.sympy["g1"] - g1) == 0
    Q0 = sp.Matrix([[g1 / (2 * sig2), 0], [0, g1 / (2 * sig2)]])
    # Eq. (23): [g3/(4s^2)(U1^2 - U2^2) + g2/(2s^2) U1 U2] cos, -[g2/(4s^2)(U1^2 - U2^2) - g3/(2s^2) U1 U2] sin
    Qc = sp.Matrix([[g3 / (4 * sig2), g2 / (4 * sig2)], [g2 / (4 * sig2), -g3 / (4 * sig2)]])
    Qs = sp.Matrix([[-g2 / (4 * sig2), g3 / (4 * sig2)], [g3 / (4 * sig2), g2 / (4 * sig2)]])
    for name, ref in (("Q0", Q0), ("Qc", Qc), ("Qs", Qs)):
        assert sp.simplify(em.sympy[name] - ref) == sp.zeros(2, 2), name
    # and the full Te of order 2 is exactly g1 + u^T Q u terms (no other terms)
    u1, u2 = S.q[0], S.q[1]
    u = sp.Matrix([u1, u2])
    W = 2 * S.omega0 * S.t
    rebuilt = g1 + (u.T * (Q0 + Qc * sp.cos(W) + Qs * sp.sin(W)) * u)[0, 0]
    assert sp.expand(sp.expand_trig(sp.expand(em.sympy["Te"] - rebuilt))) == 0


MAG = dict(R1=0.055, L01=0.09, Lambda0=1.2e-3, sigma=0.6e-3, F1m=520.0, F2m=310.0, phi=0.4)


def _mmf(alpha, t, w0, s, phi1, P=1):
    return (MAG["F1m"] * np.cos(w0 * t - P * alpha) + MAG["F2m"] * np.cos(phi1 + s * w0 * t - P * alpha - MAG["phi"]))


def test_torque_and_force_against_quadrature(em):
    """T_e = dN12/dphi1 and f = dN12/du (order 2) vs quad of the differentiated Eq. (4) integrand."""
    t, w0, s = 0.0123, 157.08, 0.04
    u1, u2 = 1.1e-4, -0.7e-4
    phi1 = (1 - s) * w0 * t
    pre = MAG["R1"] * MAG["L01"] * MAG["Lambda0"] / 2
    sig = MAG["sigma"]

    def series(a):
        ec = (u1 * np.cos(a) + u2 * np.sin(a)) / sig
        return 1 + ec + ec**2

    def dseries(a, k):
        ec = (u1 * np.cos(a) + u2 * np.sin(a)) / sig
        return (1 + 2 * ec) * (np.cos(a) if k == 0 else np.sin(a)) / sig

    def dmmf2(a):  # d/dphi1 of MMF^2
        m = _mmf(a, t, w0, s, phi1)
        return -2 * m * MAG["F2m"] * np.sin(phi1 + s * w0 * t - a - MAG["phi"])

    Te_ref = pre * quad(lambda a: series(a) * dmmf2(a), 0, 2 * np.pi, epsabs=0, epsrel=1e-13, limit=200)[0]
    f_ref = [pre * quad(lambda a, k=k: dseries(a, k) * _mmf(a, t, w0, s, phi1) ** 2, 0, 2 * np.pi, epsabs=0,
                        epsrel=1e-13, limit=200)[0] for k in (0, 1)]
    args = [MAG[k] for k in ("R1", "L01", "Lambda0", "sigma", "F1m", "F2m", "phi")]
    Te = float(em.motor.torque(t, u1, u2, *args, w0, s))
    f = np.array(em.motor.magnetic_force(t, u1, u2, *args, w0, s)).ravel()
    assert Te == pytest.approx(Te_ref, rel=1e-10)
    np.testing.assert_allclose(f, f_ref, rtol=1e-10)
    # the linear part of the force is -K01 u (co-energy: destabilising)
    K01 = np.array(em.motor.magnetic_stiffness(t, *args, w0, s))[:2, :2]
    np.testing.assert_allclose(f, -K01 @ np.array([u1, u2]), rtol=1e-12)
    assert np.all(np.linalg.eigvalsh(K01) < 0)  # unbalanced magnetic pull


def test_parts_reassemble_k01(em):
    args = [MAG[k] for k in ("R1", "L01", "Lambda0", "sigma", "F1m", "F2m", "phi")]
    K11, K12, K13 = (np.array(k) for k in em.motor.magnetic_stiffness_parts(*args))
    for t in (0.0, 0.003, 0.0171):
        w0 = 150.0
        K01 = np.array(em.motor.magnetic_stiffness(t, *args, w0, 0.03))
        np.testing.assert_allclose(K01, K11 + K12 * np.cos(2 * w0 * t) + K13 * np.sin(2 * w0 * t), rtol=1e-12,
                                   atol=1e-9 * np.abs(K11).max())


# --- eccentricity series against the exact permeance integral -------------------------------

eps = sp.Symbol("epsilon", positive=True)
alpha = sp.Symbol("alpha", real=True)


def exact_moments(e):
    """Int_0^{2pi} cos^k(alpha)/(1 - e cos alpha) dalpha for k = 0, 1, 2 (residue theorem)."""
    i0 = 2 * np.pi / np.sqrt(1 - e**2)
    i1 = (i0 - 2 * np.pi) / e
    return np.array([i0, i1, i1 / e])


def series_moments(order, e):
    series = permeance_series(eps * sp.cos(alpha), order)
    return np.array([float(angular_integral(series * sp.cos(alpha) ** k, alpha).subs(eps, e)) for k in (0, 1, 2)])


@pytest.mark.parametrize("order", [2, 4, 6])
def test_series_error_is_of_order_n_plus_1(order):
    errs = []
    for e in (0.1, 0.05):
        errs.append(np.abs(series_moments(order, e) - exact_moments(e)))
    # each moment's truncation error shrinks at least like eps^(n+1) when eps halves
    ratio = errs[0] / errs[1]
    assert np.all(ratio > 2 ** (order + 1) * 0.9), ratio
    assert np.all(ratio < 2 ** (order + 3) * 1.1), ratio


def test_series_high_order_matches_exact_to_1e12():
    # order 28 (was 40: twice the SymPy time): the truncation error 0.3**29 ~ 7e-16 is already below
    # round-off (measured 1.6e-15 relative at 28 and 1.8e-15 at 40), so 1e-12 tests the same thing
    np.testing.assert_allclose(series_moments(28, 0.3), exact_moments(0.3), rtol=1e-12)


def test_odd_orders_integrate_to_zero_for_P1():
    f = {n: air_gap_integrand(S.alpha, S.q[0], S.q[1], S.sigma, S.omega0 * S.t, S.varphi1 - S.phi, S.F1m, S.F2m, n)
         for n in (2, 3)}
    assert sp.expand(angular_integral(f[3], S.alpha) - angular_integral(f[2], S.alpha)) == 0
    # with P = 2 (steady rotation) the order-2 magnetic stiffness does not pulse; odd orders still vanish
    g = {n: air_gap_integrand(S.alpha, S.q[0], S.q[1], S.sigma, S.omega0 * S.t, S.omega0 * S.t - S.phi, S.F1m, S.F2m, n,
                              mmf_pole_pairs=2) for n in (2, 3)}
    n2 = angular_integral(g[2], S.alpha)
    assert sp.expand(angular_integral(g[3], S.alpha) - n2) == 0
    assert not sp.expand(sp.diff(n2, S.q[0], 2)).has(S.t)


def test_nonlinear_ump_converges_to_exact_permeance():
    """Order-4 magnetic force vs quad of the exact permeance Lambda0/(1 - eps cos(alpha - theta))."""
    f4 = air_gap_integrand(S.alpha, S.q[0], S.q[1], S.sigma, S.theta, S.theta - S.phi, S.F1m, S.F2m, 4)
    force = sp.lambdify((S.q[0], S.q[1], S.sigma, S.F1m, S.F2m, S.phi, S.theta),
                        sp.diff(angular_integral(f4, S.alpha), S.q[0]))
    F1, F2, ph, th, sig = 520.0, 310.0, 0.4, 0.37, 1.0

    def exact(u1, u2):
        def integrand(a):
            ec = (u1 * np.cos(a) + u2 * np.sin(a)) / sig
            m = F1 * np.cos(th - a) + F2 * np.cos(th - a - ph)
            return np.cos(a) / sig / (1 - ec) ** 2 * m**2
        return quad(integrand, 0, 2 * np.pi, epsabs=0, epsrel=1e-13, limit=200)[0]

    errs = []
    for e in (0.2, 0.1):
        u1, u2 = e * np.cos(0.3), e * np.sin(0.3)
        errs.append(abs(force(u1, u2, sig, F1, F2, ph, th) - exact(u1, u2)) / abs(exact(u1, u2)))
    assert errs[0] < 5e-3
    # next surviving term is eps^6 in the energy -> eps^5 in the force, relative eps^4
    assert 2**3.5 < errs[0] / errs[1] < 2**4.5, errs


# --- structural matrices ----------------------------------------------------------------------

def _q(e):
    return 1 - 10 * e**3 + 15 * e**4 - 6 * e**5


def _d2q(e):
    return -60 * e + 180 * e**2 - 120 * e**3


def test_m1_k1_against_quadrature_and_textbook_torsion(em):
    l11, l12, l13, m1, J1, m10, J10, EI1, GJ1 = 0.11, 0.13, 0.05, 3.1, 2.2e-4, 4.2, 0.021, 1.9e4, 1.5e4
    M = em.motor.mass_matrix(l11, l12, l13, m1, J1, m10, J10)
    K = em.motor.stiffness_matrix(l11, l12, l13, EI1, GJ1)
    opts = dict(epsabs=0, epsrel=1e-13)
    # transverse: quad of the corrected shape function on segments 1 and 2 + rotor point mass
    m11 = m1 * (quad(lambda x: _q((l11 - x) / l11) ** 2, 0, l11, **opts)[0]
                + quad(lambda x: _q((x - l11) / l12) ** 2, l11, l11 + l12, **opts)[0]) + m10
    k11 = EI1 * (quad(lambda x: (_d2q((l11 - x) / l11) / l11**2) ** 2, 0, l11, **opts)[0]
                 + quad(lambda x: (_d2q((x - l11) / l12) / l12**2) ** 2, l11, l11 + l12, **opts)[0])
    for i in (0, 1):
        assert M[i, i] == pytest.approx(m11, rel=1e-12)
        assert K[i, i] == pytest.approx(k11, rel=1e-12)
    # torsion: two linear elements (right-bearing node shared), J10 drops out (phi3 = phi4 = 0 at the rotor)
    Mt = J1 * np.array([[(l12 + l13) / 3, l13 / 6], [l13 / 6, l13 / 3]])
    Kt = GJ1 * np.array([[1 / l12 + 1 / l13, -1 / l13], [-1 / l13, 1 / l13]])
    np.testing.assert_allclose(M[2:, 2:], Mt, rtol=1e-13)
    np.testing.assert_allclose(K[2:, 2:], Kt, rtol=1e-13)
    assert np.all(M[:2, 2:] == 0) and np.all(K[:2, 2:] == 0) and M[0, 1] == 0 and K[0, 1] == 0


@pytest.mark.parametrize("kwargs,field", [({"eccentricity_order": -1}, "eccentricity_order"),
                                          ({"eccentricity_order": 2.5}, "eccentricity_order"),
                                          ({"mmf_pole_pairs": 0}, "mmf_pole_pairs"),
                                          ({"mmf_pole_pairs": True}, "mmf_pole_pairs")])
def test_element_models_rejects_bad_arguments(kwargs, field):
    from motorlink.errors import DesignError

    with pytest.raises(DesignError, match=field):
        element_models(**kwargs)
