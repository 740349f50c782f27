"""Autonomous limit cycles: the van der Pol oscillator x'' - mu (1 - x^2) x' + x = 0.

References: the period T(mu = 1) = 6.66328685932 (e.g. Strogatz, "Nonlinear Dynamics and Chaos",
§7.5, and the standard tables; Andersen & Geer 1982), and, along the branch, the return time of
the Poincare section x' = 0 found by scipy solve_ivp event location (independent of collocation).
"""
import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import motorlink.numeric as mn


def vdp():
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 2), ca.SX.sym("p", 1)
    f = ca.vertcat(x[1], p[0] * (1 - x[0] ** 2) * x[1] - x[0])
    return mn.PeriodicProblem.from_casadi(f, 2, ["mu"], t=t, x=x, p=p, params={"mu": 1.0})


def _period_by_events(mu, x0):
    f = lambda t, x: [x[1], mu * (1 - x[0] ** 2) * x[1] - x[0]]
    ev = lambda t, x: x[0]
    ev.direction = 1
    # 60 time units (6-8 crossings; was 200): the last return time equals the one after 200 to 6e-15
    # relative, from an orbit point or from off the cycle (x0 = (0.5, 0.3), mu = 2)
    sol = solve_ivp(f, (0, 60), x0, events=ev, rtol=1e-12, atol=1e-12, method="DOP853")
    te = sol.t_events[0]
    return te[-1] - te[-2]


def test_van_der_pol_limit_cycle_branch():
    pr = vdp()
    sim = mn.simulate(pr, (0, 60), [2.0, 0.0], samples=6001)
    xs, ts = sim.x[:, 0], sim.t
    up = np.where((xs[:-1] < 0) & (xs[1:] >= 0))[0]
    T0 = ts[up[-1]] - ts[up[-2]]
    seg = (ts >= ts[up[-2]]) & (ts <= ts[up[-1]])
    d = mn.CollocationDiscretization(pr, "mu", options=mn.CollocationOptions(intervals=40, degree=5)).build()
    w0 = d.initial_guess(1.0, ((ts[seg] - ts[up[-2]]) / T0, sim.x[seg]))
    w0[d.n_states] = T0
    w, _ = d.solve_fixed(w0, aux=d.aux(w0))
    assert d.period(w) == pytest.approx(6.66328685932, abs=1e-9)
    m = d.multipliers(w)
    assert np.min(np.abs(m - 1)) < 1e-9  # trivial multiplier of an autonomous orbit
    # Liouville: the other multiplier is exp(int_0^T mu (1 - x^2) dt)
    t, X = d.samples(w)
    frc = mn.continue_branch(d, w, lam_range=(1.0, 3.0), options=mn.ContinuationOptions(step=0.05, max_step=0.2))
    assert frc.status == "success" and frc.stable.all()
    for i in (len(frc) // 2, len(frc) - 1):
        mu = frc.parameter[i]
        T = frc.solutions[i][d.n_states]
        x0 = frc.orbit(i).x[0]
        # N = 40, d = 5: measured 9e-8 at mu = 3 (relaxation sharpens; N = 160 gives 1.6e-11)
        assert T == pytest.approx(_period_by_events(mu, x0), rel=2e-7)


# ------------------------------------------------------ autonomous oscillator FILES (no excitation)
from pathlib import Path  # noqa: E402

from scipy.special import ellipk  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "oscillators"


def _energy(d, w, potential):
    """Mean over the orbit samples of v^2/2 + V(u) (conserved on the backbone, mu = 0)."""
    _, X = d.samples(w)
    return float(np.mean(0.5 * X[:, 1] ** 2 + potential(X[:, 0])))


@pytest.mark.parametrize("eps, tol", [(0.05, 1e-9), (1.0, 1e-8)])
def test_duffing_backbone_file_against_exact_elliptic_period(eps, tol):
    """examples/oscillators/duffing_backbone.toml has no excitation: it loads as an AUTONOMOUS
    problem (free period, phase condition) and backbone() continues it.
    Reference: the exact period of u'' + w0^2 u + eps alpha u^3 = 0 with amplitude A,
    T = 4 K(m) / sqrt(w0^2 + k), k = eps alpha A^2, m = k / (2 (w0^2 + k)) (complete elliptic
    integral of the first kind, scipy.special.ellipk with parameter m; e.g. Kovacic & Brennan,
    "The Duffing Equation" 2011, §2; Nayfeh & Mook 1979 §2.3), A from the orbit's energy.
    Tolerance: 1e-9 relative (eps = 0.05), 1e-8 (eps = 1, k = 1: strongly nonlinear).
    Measured: 7.4e-11 and 2.4e-9 (collocation N = 20, d = 4)."""
    pr = mn.problem_from_oscillator_file(EXAMPLES / "duffing_backbone.toml")
    assert pr.autonomous and pr.frequency is None and pr.param_names == ("w0", "alpha", "eps")
    bb = mn.backbone(pr, amplitude_max=1.0, params={"eps": eps})
    assert bb.status == "success" and len(bb) > 10 and bb.first_harmonic[-1, 0] == pytest.approx(1.0, abs=1e-8)
    d = bb.discretization
    errs = []
    for i in range(1, len(bb)):
        E = _energy(d, bb.solutions[i], lambda u: 0.5 * u**2 + 0.25 * eps * u**4)
        A = np.sqrt((-1 + np.sqrt(1 + 4 * eps * E)) / eps)  # E = A^2/2 + eps A^4/4 (w0 = alpha = 1)
        k = eps * A**2
        T = 4 * ellipk(k / (2 * (1 + k))) / np.sqrt(1 + k)
        errs.append(abs(2 * np.pi / bb.parameter[i] - T) / T)
    assert max(errs) < tol, max(errs)
    assert bb.parameter[-1] > 1.0 + 0.3 * eps  # hardening: the period really changed


def test_quadratic_cubic_backbone_file_against_energy_quadrature():
    """examples/oscillators/quadratic_cubic_backbone.toml (autonomous, asymmetric potential
    V = w0^2 u^2/2 + eps alpha2 u^3/3 + eps^2 alpha3 u^4/4), at eps = 0.3.
    Reference: T = 2 int_{u-}^{u+} du / sqrt(2 (E - V(u))) between the turning points (roots of
    E = V), with E - V = (u+ - u)(u - u-) g(u) and u = c + r sin(theta): a smooth integrand,
    64-point Gauss-Legendre (independent of collocation).  Tolerance 1e-9 relative; measured 1.2e-10."""
    eps, a2, a3 = 0.3, 0.5, 1.0
    pr = mn.problem_from_oscillator_file(EXAMPLES / "quadratic_cubic_backbone.toml")
    assert pr.autonomous
    bb = mn.backbone(pr, amplitude_max=1.0, params={"eps": eps})
    assert bb.status == "success" and len(bb) > 10
    V = np.array([eps**2 * a3 / 4, eps * a2 / 3, 0.5, 0.0, 0.0])  # highest power first
    xg, wg = np.polynomial.legendre.leggauss(64)
    errs = []
    for i in range(1, len(bb)):
        E = _energy(bb.discretization, bb.solutions[i], lambda u: np.polyval(V, u))
        P = -V.copy()
        P[-1] += E  # E - V(u)
        r = np.roots(P)
        r = np.sort(r[np.abs(r.imag) < 1e-12].real)
        j = np.searchsorted(r, 0.0)
        lo, hi = r[j - 1], r[j]
        g, rem = np.polydiv(P, -np.poly([hi, lo]))
        assert np.max(np.abs(rem)) < 1e-12
        u = 0.5 * (hi + lo) + 0.5 * (hi - lo) * np.sin(xg * np.pi / 2)
        T = 2 * np.sum(wg * (np.pi / 2) / np.sqrt(2 * np.polyval(g, u)))
        errs.append(abs(2 * np.pi / bb.parameter[i] - T) / T)
    assert max(errs) < 1e-9, max(errs)


def test_van_der_pol_file_is_a_limit_cycle_problem(tmp_path):
    """A non-conservative autonomous file: the limit cycle with free period and phase condition.
    Reference: T(mu = 1) = 6.66328685932 (as in test_van_der_pol_limit_cycle_branch)."""
    path = tmp_path / "vdp.toml"
    path.write_text('[system]\ncoordinates = ["x"]\nequations = ["x\'\' - mu*(1 - x**2)*x\' + x = 0"]\n'
                    '[parameters]\nmu = 1.0\n')
    pr = mn.problem_from_oscillator_file(path)
    assert pr.autonomous
    sim = mn.simulate(pr, (0, 60), [2.0, 0.0], samples=6001)
    xs, ts = sim.x[:, 0], sim.t
    up = np.where((xs[:-1] < 0) & (xs[1:] >= 0))[0]
    T0 = ts[up[-1]] - ts[up[-2]]
    seg = (ts >= ts[up[-2]]) & (ts <= ts[up[-1]])
    d = mn.CollocationDiscretization(pr, "mu", options=mn.CollocationOptions(intervals=40, degree=5)).build()
    w0 = d.initial_guess(1.0, ((ts[seg] - ts[up[-2]]) / T0, sim.x[seg]))
    w0[d.n_states] = T0
    w, _ = d.solve_fixed(w0, aux=d.aux(w0))
    assert d.period(w) == pytest.approx(6.66328685932, abs=1e-9)
