"""Quasi-periodic tori: 2-D harmonic balance, Hill stability on the 2-D basis, cross-checks by time integration.

References (independent of the 2-D harmonic balance):
* Mathieu-type case: the exponents of the torus of a linear system are those of its variational
  equation, here the damped Mathieu equation, computed from its monodromy matrix (scipy DOP853
  over one period 2 pi / Omega1, rtol 1e-12).
* Lyapunov spectrum of a 2-DOF two-tone Duffing system by Benettin's QR method (CVODES).
* Spectral lines of a long CVODES integration started from rest (Hann window).
"""
from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

import motorlink.numeric as mn
import motorlink.numeric.quasi_periodic as qpm
from motorlink.errors import DesignError
from motorlink.numeric.torus_problem import torus_problem_from_oscillator_file
from motorlink.numeric.qp_stability import lyapunov_exponents, torus_exponents
from motorlink.numeric.quasi_periodic import TorusHarmonicBalance
from motorlink.numeric.spectral_lines import label_spectrum_peaks

TWO_TONE = "examples/oscillators/duffing_two_tone.toml"
GOLDEN = 0.5 * (1 + np.sqrt(5))


def mathieu_torus(Omega1: float, eps: float = 0.1, c: float = 0.02):
    """q'' + c q' + (1 + 2 eps cos(Omega1 t)) q = 0.1 cos(Omega0 t), Omega0 = golden ratio / 2."""
    return mn.PeriodicProblem.from_second_order(
        [[1.0]], [[c]], [[1.0]], forcing=[("Omega0", [0.1], [0.0])],
        parametric=[("Omega1", [[2 * eps]], [[0.0]])],
        params={"Omega0": 0.5 * GOLDEN, "Omega1": Omega1}, frequency="Omega0", torus=("Omega0", "Omega1"))


def two_dof():
    """Two coupled cubic oscillators, unequal damping, tone Omega0 on q0 and Omega1 = sqrt(3) Omega0 on q1."""
    return mn.PeriodicProblem.from_second_order(
        np.eye(2), np.diag([0.05, 0.3]), [[1.2, -0.2], [-0.2, 1.5]],
        nonlinear=lambda q, v, t, p: [p["alpha"] * q[0] ** 3, p["alpha"] * (q[1] - q[0]) ** 3],
        forcing=[("Omega0", [0.2, 0.0], [0.0, 0.0]), ("Omega1", [0.0, 0.4], [0.0, 0.0])],
        params={"Omega0": 0.9, "Omega1": 0.9 * np.sqrt(3), "alpha": 0.5}, frequency="Omega0",
        torus=("Omega0", "Omega1"))


def mathieu_monodromy_exponents(Omega1, eps=0.1, c=0.02):
    T = 2 * np.pi / Omega1

    def f(t, y):  # two solutions at once: y = [q_a, q_b, v_a, v_b]
        q, v = y[:2], y[2:]
        return np.concatenate([v, -c * v - (1 + 2 * eps * np.cos(Omega1 * t)) * q])

    s = solve_ivp(f, (0, T), [1, 0, 0, 1], rtol=1e-12, atol=1e-13, method="DOP853")
    mono = s.y[:, -1].reshape(2, 2).T
    return np.sort(np.log(np.abs(np.linalg.eigvals(mono))) / T)[::-1]


# ---------------------------------------------------------------- discretisation
def test_fft_convolution_jacobian_equals_finite_differences_and_sparse_path(monkeypatch):
    pr = two_dof()
    hb = TorusHarmonicBalance(pr, 4)
    pv = pr.param_vector()
    c, _ = hb.solve(None, pv)
    _, J = hb.jacobian(c, pv)
    h = 1e-6
    Jfd = np.empty_like(J)
    for i in range(hb.n):
        e = np.zeros(hb.n)
        e[i] = h
        Jfd[:, i] = (hb.residual(c + e, pv) - hb.residual(c - e, pv)) / (2 * h)
    assert np.max(np.abs(J - Jfd)) < 1e-7 * np.max(np.abs(J))  # central differences: O(h^2) + roundoff
    _, Js = hb.jacobian(c, pv, sparse=True)
    assert_allclose(Js.toarray(), J, atol=1e-14)
    assert Js.nnz < 0.5 * J.size  # the q' = v blocks are diagonal, D is 2x2 blocks
    monkeypatch.setattr(qpm, "DENSE_LIMIT", 10)  # force sparse LU in the Newton solve
    c_sparse, _ = TorusHarmonicBalance(pr, 4).solve(None, pv)
    assert_allclose(c_sparse, c, atol=1e-12)


@pytest.mark.parametrize("kw, message", [
    ({"harmonics": 0}, "harmonics = 0"),
    ({"harmonics": 2, "samples": (4, 9)}, "samples = (4, 9)"),
])
def test_bad_truncation_is_refused(kw, message):
    with pytest.raises(DesignError, match=message.replace("(", r"\(").replace(")", r"\)")):
        mn.solve_quasi_periodic(two_dof(), **kw)


def test_problem_without_torus_form_is_refused():
    with pytest.raises(DesignError, match="torus_rhs"):
        mn.solve_quasi_periodic(mn.duffing_example())


# ---------------------------------------------------------------- stability
def test_hill_exponents_of_a_damped_linear_two_tone_oscillator_are_exact():
    """q'' + 2 zeta q' + q = cos W0 t + cos W1 t: exponents -zeta +- i sqrt(1 - zeta^2) (mod k.Omega)."""
    zeta = 0.07
    pr = mn.PeriodicProblem.from_second_order(
        [[1.0]], [[2 * zeta]], [[1.0]], forcing=[("W0", [1.0], [0.0]), ("W1", [0.5], [0.0])],
        params={"W0": 0.7, "W1": 0.7 * np.sqrt(2)}, frequency="W0", torus=("W0", "W1"))
    r = mn.solve_quasi_periodic(pr, harmonics=3, stability=True)
    assert_allclose(r.exponents.real, [-zeta, -zeta], atol=1e-12)
    wd = np.sqrt(1 - zeta**2)
    assert_allclose(sorted(r.exponents.imag), [-wd, wd], atol=1e-12)  # constant eigenfunctions: no shift
    assert r.stable is True


@pytest.mark.parametrize("Omega1, unstable", [(2.0, True), (2.3, False)])
def test_hill_exponents_on_the_torus_match_the_mathieu_monodromy(Omega1, unstable):
    """Inside the principal Mathieu tongue (Omega1 = 2) the torus is unstable; its exponents are
    mu +- i Omega1/2 with eigenfunctions split over k1 = 0, -1, where the central weights tie: the
    copy removal must keep the two DIFFERENT real parts.  Reference: log|mu|/T of the monodromy."""
    r = mn.solve_quasi_periodic(mathieu_torus(Omega1), harmonics=9, stability=True)
    ref = mathieu_monodromy_exponents(Omega1)
    assert_allclose(r.exponents.real, ref, atol=1e-9)  # measured agreement ~1e-12
    assert r.stable is (not unstable)
    if unstable:
        assert ref[0] > 0.03  # the case really is inside the tongue (growth ~ eps/2 - c/2 = 0.04)


def test_hill_exponents_match_lyapunov_exponents_of_a_long_integration():
    """2-DOF two-tone Duffing: Hill exponents (two complex pairs with different real parts) against
    the Lyapunov spectrum of CVODES + QR over t = 1000.  The QR estimate converges like 1/T; its
    running spread over the last quarter is ~1e-3, the tolerance 2.5e-3."""
    pr = two_dof()
    r = mn.solve_quasi_periodic(pr, harmonics=7, stability=True)
    assert r.error_estimate < 1e-4
    ly = lyapunov_exponents(pr, x0=r.evaluate(0.0)[0], t_transient=50, t_total=1000)
    assert np.all(ly.spread() < 2.5e-3)
    assert_allclose(np.sort(r.exponents.real)[::-1], ly.exponents, atol=2.5e-3)
    assert r.exponents.real[0] - r.exponents.real[-1] > 0.05  # the test tells the two pairs apart


def test_exponent_sum_is_the_torus_average_of_the_divergence():
    hb = TorusHarmonicBalance(two_dof(), 5)
    pv = hb.problem.param_vector()
    c, _ = hb.solve(None, pv)
    ex = torus_exponents(hb, c, pv)
    # tr J = -tr(M^-1 C); the defect is a truncation error (3e-9 at H = 5), not roundoff
    assert ex.trace_defect < 1e-7
    assert_allclose(np.sum(ex.exponents.real), -(0.05 + 0.3), atol=1e-7)
    assert ex.margin > 0.1 and ex.stable and ex.unstable_count == 0


# ---------------------------------------------------------------- spectral lines vs time integration
@pytest.fixture(scope="module")
def two_tone_run():
    pr = torus_problem_from_oscillator_file(TWO_TONE)
    par = {"Omega0": 0.8}
    tor = mn.solve_quasi_periodic(pr, params=par, harmonics=9, stability=True)
    sim = mn.simulate(pr, (0.0, 1900.0), params=par, samples=38001, rtol=1e-10, atol=1e-12)  # from rest
    return pr, tor, sim


def test_torus_spectral_lines_agree_with_long_time_integration(two_tone_run):
    """The FFT peaks of a CVODES run from rest (transient e^{-0.05 t} < 1e-10 after t = 500, window
    1400, Hann) sit at m Omega0 + n Omega1, are labelled so by the line labeller, and agree with the
    torus lines: (a) the project's FFT peaks within 0.05 bin and 3 % (Hann scalloping with the
    log-parabola refinement reaches 2 %), (b) the maximum of the Hann-windowed DTFT near each peak
    (no scalloping) within 1e-6 rad/s and 2e-4 relative (measured 1e-7 and 3e-5)."""
    pr, tor, sim = two_tone_run
    assert tor.stable and tor.error_estimate < 1e-5
    W = tor.frequencies
    spec = label_spectrum_peaks(sim.spectrum(0, t_start=500.0, count=5), {"Omega0": W[0], "Omega1": W[1]})
    lines = {lab: (f, a) for lab, f, a in tor.lines(0)}
    df = spec.frequency[1] - spec.frequency[0]
    labels = [p.label for p in spec.peaks]
    assert {"Omega0", "Omega1", "Omega1 - 2*Omega0", "3*Omega0"} <= set(labels)
    m = sim.t >= 500.0
    tt, yy = sim.t[m], sim.x[m, 0]
    w = np.hanning(tt.size)
    yy = yy - np.sum(w * yy) / np.sum(w)

    def dtft(f):
        return 2 * abs(np.sum(w * yy * np.exp(-1j * f * tt))) / np.sum(w)

    for p in spec.peaks:
        f, a = lines[p.label]
        assert abs(p.frequency - f) < 0.05 * df
        assert abs(p.amplitude / a - 1) < 0.03
        best = minimize_scalar(lambda x: -dtft(x), bounds=(p.frequency - df, p.frequency + df), method="bounded",
                               options={"xatol": 1e-11})
        assert abs(best.x - f) < 1e-6
        assert abs(dtft(best.x) / a - 1) < 2e-4


def test_time_integration_from_the_torus_stays_on_it(two_tone_run):
    pr, tor, _ = two_tone_run
    te = np.linspace(0.0, 200.0, 401)
    run = mn.simulate(pr, (0.0, 200.0), tor.evaluate(0.0)[0], params={"Omega0": 0.8}, t_eval=te,
                      rtol=1e-11, atol=1e-12)
    assert np.max(np.abs(run.x - tor.evaluate(te))) < 1e-5  # HB error estimate 1.4e-6


def test_response_output(two_tone_run, tmp_path):
    _, tor, _ = two_tone_run
    df = tor.to_frame()
    assert {"k0", "k1", "label", "frequency", "amplitude_x0", "amplitude_x1"} <= set(df.columns)
    assert df.loc[(df.k0 == 2) & (df.k1 == -1), "label"].item() == "Omega1 - 2*Omega0"
    s = tor.summary()
    assert "stable torus" in s and "(1, 0)" in s
    tor.plot(tmp_path / "torus.png")
    assert (tmp_path / "torus.png").stat().st_size > 1000


def test_exponents_split_at_a_combination_resonance_are_kept_apart():
    """duffing_two_tone at Omega0 = 0.7966: Omega1 - Omega0 ~ 2 x 1.016 (twice the response frequency),
    a combination resonance where the exponent pair has split into two real parts 3.6e-3 apart, each
    with eigenvectors weighted 50/50 on k = 0 and k = (1, -1).  A loose copy tolerance would merge them;
    the exact reference is Liouville's identity sum Re = <tr J> = -2 zeta = -0.1."""
    pr = torus_problem_from_oscillator_file(TWO_TONE)
    r = mn.solve_quasi_periodic(pr, params={"Omega0": 0.7965553}, harmonics=7, stability=True)
    re = np.sort(r.exponents.real)
    assert_allclose(re.sum(), -0.1, atol=1e-10)
    assert 2e-3 < re[1] - re[0] < 6e-3


def test_a_smaller_hill_basis_along_the_full_torus():
    """Hill matrix with H_s < H harmonics along the H = 9 torus of the 2-DOF case: exponents converge
    with H_s (measured |difference| 4e-5 at H_s = 3, 4e-8 at H_s = 5) at a fraction of the cost."""
    pr = two_dof()
    hb = TorusHarmonicBalance(pr, 9)
    pv = pr.param_vector()
    c, _ = hb.solve(None, pv)
    full = np.sort(torus_exponents(hb, c, pv).exponents.real)
    errs = [np.max(np.abs(np.sort(torus_exponents(hb, c, pv, harmonics=h).exponents.real) - full)) for h in (3, 5)]
    assert errs[1] < 1e-6 and errs[1] < errs[0] / 100
    with pytest.raises(DesignError, match="stability harmonics = 10"):
        torus_exponents(hb, c, pv, harmonics=10)
