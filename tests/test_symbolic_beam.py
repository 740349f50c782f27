"""Braided-beam element (Eq. 8-16, Appendix) against closed-form Euler-Bernoulli results.

References: R. D. Blevins, "Formulas for natural frequency and mode shape" (single-span beams:
cantilever beta_n L = 1.87510407, 4.69409113, 7.85475744, 10.99554073, 14.13716839; pinned-pinned
n pi; fixed-free bar omega_k = (2k-1) pi/(2L) sqrt(E/rho)); the frequency equation
cos(bL) cosh(bL) = -1 solved independently with brentq.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sl
import sympy as sp
from scipy.optimize import brentq

from motorlink.symbolic import element_models
from motorlink.symbolic.beam_element import beam_symbols, literal_strain_energy_density

BLEVINS_CANTILEVER = np.array([1.87510407, 4.69409113, 7.85475744, 10.99554073, 14.13716839])


@pytest.fixture(scope="module")
def em():
    """The paper's element models from the session's cache (tests/conftest.py: derived once)."""
    return element_models()


def assemble(em, n, L=1.0, EA=1.0, EI=1.0, m=1.0):
    """Global K, M of n equal elements on [0, L] (4 DOFs per node: u, w, theta, kappa)."""
    le = L / n
    size = 4 * (n + 1)
    K, M = np.zeros((size, size)), np.zeros((size, size))
    ke, me = em.beam.stiffness_matrix(le, EA, EI), em.beam.mass_matrix(le, m)
    for e in range(n):
        idx = np.arange(4 * e, 4 * e + 8)
        K[np.ix_(idx, idx)] += ke
        M[np.ix_(idx, idx)] += me
    return K, M


def _transverse(K, M):
    tr = [i for i in range(K.shape[0]) if i % 4 in (1, 2, 3)]
    return K[np.ix_(tr, tr)], M[np.ix_(tr, tr)]


def cantilever_omegas(em, n, L=1.0):
    Kt, Mt = _transverse(*assemble(em, n, L))
    keep = [i for i in range(Kt.shape[0]) if i not in (0, 1)]  # clamp w, theta at x = 0
    return np.sqrt(sl.eigh(Kt[np.ix_(keep, keep)], Mt[np.ix_(keep, keep)], eigvals_only=True))


def pinned_omegas(em, n, L=1.0):
    Kt, Mt = _transverse(*assemble(em, n, L))
    keep = [i for i in range(Kt.shape[0]) if i not in (0, 3 * n)]  # w = 0 at both ends
    return np.sqrt(sl.eigh(Kt[np.ix_(keep, keep)], Mt[np.ix_(keep, keep)], eigvals_only=True))


def cantilever_roots():
    f = lambda b: np.cos(b) * np.cosh(b) + 1.0  # noqa: E731
    return np.array([brentq(f, (k - 0.5) * np.pi - 0.5, (k - 0.5) * np.pi + 0.5, xtol=1e-15) for k in range(1, 6)])


def test_frequency_equation_roots_match_blevins():
    np.testing.assert_allclose(cantilever_roots(), BLEVINS_CANTILEVER, rtol=1e-8)


def test_element_matrices_symmetric_psd_and_three_rigid_modes(em):
    L = 0.37
    K = em.beam.stiffness_matrix(L, 2.3e6, 41.0)
    M = em.beam.mass_matrix(L, 0.8)
    np.testing.assert_allclose(K, K.T, rtol=0, atol=1e-12 * np.abs(K).max())
    np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-15)
    assert np.linalg.eigvalsh(M).min() > 0
    # scale the DOFs (u, w, theta*L, kappa*L^2) before the rank test
    d = np.diag([1, 1, 1 / L, 1 / L**2] * 2)
    Ks = d @ K @ d
    ev = np.linalg.eigvalsh(Ks)
    assert ev.min() > -1e-10 * ev.max()
    assert np.sum(ev < 1e-10 * ev.max()) == 3, ev
    # rigid modes: axial translation, transverse translation, rotation w = x (theta = 1)
    axial = np.array([1, 0, 0, 0, 1, 0, 0, 0.0])
    transverse = np.array([0, 1, 0, 0, 0, 1, 0, 0.0])
    rotation = np.array([0, 0, 1, 0, 0, L, 1, 0.0])
    for r in (axial, transverse, rotation):
        assert np.linalg.norm(K @ r) < 1e-10 * np.linalg.norm(K)
    # rigid translation carries the whole mass (Eq. 8): r^T M r = m L
    for r in (axial, transverse):
        assert r @ M @ r == pytest.approx(0.8 * L, rel=1e-13)


def test_cantilever_and_pinned_converge_to_euler_bernoulli(em):
    ref_c = cantilever_roots() ** 2  # omega L^2 sqrt(m/EI) with EI = m = L = 1
    ref_p = (np.pi * np.arange(1, 6)) ** 2
    errors_c, errors_p = {}, {}
    for n in (2, 4, 8, 16):
        errors_c[n] = np.abs(cantilever_omegas(em, n)[:5] / ref_c - 1)
        errors_p[n] = np.abs(pinned_omegas(em, n)[:5] / ref_p - 1)
    assert errors_c[16].max() < 1e-6 and errors_p[16].max() < 1e-6
    # a quintic (C2) element: the error in mode 5 falls at least ~h^6 from n = 4 to 8
    assert errors_c[4][4] / errors_c[8][4] > 2**6
    assert errors_p[4][4] / errors_p[8][4] > 2**6
    # the Rayleigh-Ritz bound: every FE frequency lies above the exact one
    assert np.all(cantilever_omegas(em, 4)[:5] >= ref_c * (1 - 1e-12))


def test_axial_bar_fixed_free(em):
    E, rho, A, L = 7.0e10, 2700.0, 1e-4, 0.8
    exact = (2 * np.arange(1, 4) - 1) * np.pi / (2 * L) * np.sqrt(E / rho)
    err = {}
    for n in (16, 32, 64):
        K, M = assemble(em, n, L=L, EA=E * A, EI=1.0, m=rho * A)
        ax = [i for i in range(K.shape[0]) if i % 4 == 0][1:]  # axial u, clamped at x = 0
        omega = np.sqrt(sl.eigh(K[np.ix_(ax, ax)], M[np.ix_(ax, ax)], eigvals_only=True))[:3]
        err[n] = omega / exact - 1
    assert np.all(err[64] > 0) and np.abs(err[64]).max() < 1e-3
    # linear elements with a consistent mass: error O(h^2)
    np.testing.assert_allclose(err[32] / err[64], 4.0, rtol=0.02)


def test_literal_section_integral_is_euler_bernoulli():
    S = beam_symbols()
    du, d2w = sp.symbols("du d2w")
    density, c11 = literal_strain_energy_density(S, du, d2w)
    A, I = S.b * S.h, S.b * S.h**3 / 12
    assert sp.simplify(density - sp.Rational(1, 2) * c11 * (A * du**2 + I * d2w**2)) == 0
    assert c11 == sum(v * C[0, 0] for v, C in zip(S.volume_fractions, S.part_stiffness))


def test_stiffness_has_no_spurious_half(em):
    """NOTES item 3: k2 of a bar element is EA/L [[1,-1],[-1,1]] (textbook), not half of it."""
    K = em.beam.stiffness_matrix(0.5, 3.0, 1.0)
    assert K[0, 0] == pytest.approx(3.0 / 0.5, rel=1e-14)
    assert K[0, 4] == pytest.approx(-3.0 / 0.5, rel=1e-14)


@pytest.mark.parametrize("field,value", [("length", 0.0), ("length", -1.0), ("EA", float("nan")), ("EI", "x")])
def test_bad_input_names_the_field(em, field, value):
    from motorlink.errors import DesignError

    args = {"length": 1.0, "EA": 1.0, "EI": 1.0}
    args[field] = value
    with pytest.raises(DesignError, match=field):
        em.beam.stiffness_matrix(**args)


def test_lagrange_builder_on_textbook_systems():
    """Generic builder (Eq. 6, 15): spring-mass M = m, K = k; pendulum-like V gives K = V''(0), f0 = -V'(0)."""
    from motorlink.errors import DerivationError
    from motorlink.symbolic.lagrange import Energy, EnergyIntegral, lagrange_system

    q, v, m, k, F, x, L = sp.symbols("q v m k F x L", positive=True)
    sys_ = lagrange_system([q], [v], Energy((), (m * v**2 / 2,)), Energy((), (k * q**2 / 2 - F * q + k * q**4,)))
    assert sys_.mass[0, 0] == m and sys_.stiffness[0, 0] == k and sys_.constant_force[0] == F
    assert sp.expand(sys_.force[0] - (F - k * q - 4 * k * q**3)) == 0
    # distributed: a uniform rod of length L rotating rigidly (u = x q): J = m L^3/3 (textbook)
    rod = lagrange_system([q], [v], Energy((EnergyIntegral(m * (x * v) ** 2 / 2, x, 0, L),)))
    assert sp.simplify(rod.mass[0, 0] - m * L**3 / 3) == 0
    with pytest.raises(DerivationError, match="depends on the coordinates"):
        lagrange_system([q], [v], Energy((), (m * q * v**2,)))
    with pytest.raises(DerivationError, match="quadratic"):
        lagrange_system([q], [v], Energy((), (m * v**3,)))
    with pytest.raises(DerivationError, match="velocities"):
        lagrange_system([q], [v, k], Energy((), (m * v**2,)))


def _quintic_hermite_matrices() -> tuple[np.ndarray, np.ndarray]:
    """Unit-length quintic Hermite (DOFs w, w', w'' at both ends) stiffness int N''^T N'' and mass int N^T N,
    computed here with numpy alone: the basis from the 6 interpolation conditions, the integrals by an
    8-point Gauss-Legendre rule (exact for these degree-10 polynomials)."""
    powers = np.arange(6)

    def derivative_rows(x: float) -> list[np.ndarray]:
        return [np.where(powers >= d, np.array([math.perm(int(k), d) for k in powers]) * x ** np.maximum(powers - d, 0),
                         0.0) for d in (0, 1, 2)]

    coefficients = np.linalg.inv(np.array(derivative_rows(0.0) + derivative_rows(1.0)))
    g, weights = np.polynomial.legendre.leggauss(8)
    xs, weights = (g + 1) / 2, weights / 2
    N = np.array([derivative_rows(x)[0] @ coefficients for x in xs])
    N2 = np.array([derivative_rows(x)[2] @ coefficients for x in xs])
    return (N2.T * weights) @ N2, (N.T * weights) @ N


def test_element_matrices_are_the_closed_form_linear_bar_and_quintic_hermite_beam(em):
    """k2, m2 entry by entry: axial EA/l [[1, -1], [-1, 1]] and m l/6 [[2, 1], [1, 2]] (linear bar); bending the
    quintic Hermite element, K = EI/(70 l^3) [1200, 600 l, 30 l^2, -1200, 600 l, -30 l^2; ...] with mass entry
    181/462 m l (first rows typed below as exact fractions, full matrices from the quadrature above)."""
    length, EA, EI, m = 0.37, 2.3e6, 41.0, 1.9
    K, M = em.beam.stiffness_matrix(length, EA, EI), em.beam.mass_matrix(length, m)
    axial, bending = [0, 4], [1, 2, 3, 5, 6, 7]
    np.testing.assert_allclose(K[np.ix_(axial, axial)], EA / length * np.array([[1, -1], [-1, 1]]), rtol=1e-13)
    np.testing.assert_allclose(M[np.ix_(axial, axial)], m * length / 6 * np.array([[2, 1], [1, 2]]), rtol=1e-13)
    assert np.all(K[np.ix_(axial, bending)] == 0) and np.all(M[np.ix_(axial, bending)] == 0)
    k_unit, m_unit = _quintic_hermite_matrices()
    scale = np.array([1, length, length**2, 1, length, length**2])  # DOF w, w' = dw/dx, w'' per unit length
    k_ref = EI / length**3 * k_unit * np.outer(scale, scale)
    m_ref = m * length * m_unit * np.outer(scale, scale)
    np.testing.assert_allclose(K[np.ix_(bending, bending)], k_ref, rtol=1e-12, atol=1e-12 * np.abs(k_ref).max())
    np.testing.assert_allclose(M[np.ix_(bending, bending)], m_ref, rtol=1e-12, atol=1e-12 * np.abs(m_ref).max())
    first_k = EI / (70 * length**3) * np.array([1200, 600 * length, 30 * length**2, -1200, 600 * length,
                                                 -30 * length**2])
    first_m = m * length * np.array([181 / 462, 311 / 4620 * length, 281 / 55440 * length**2, 25 / 231,
                                     -151 / 4620 * length, 181 / 55440 * length**2])
    np.testing.assert_allclose(K[1, bending], first_k, rtol=1e-12)
    np.testing.assert_allclose(M[1, bending], first_m, rtol=1e-12)
