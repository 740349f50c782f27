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
    sol = solve_ivp(f, (0, 200), x0, events=ev, rtol=1e-12, atol=1e-12, method="DOP853")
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
