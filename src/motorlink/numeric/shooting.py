"""Single shooting with CVODES: ``R(x0) = phi_T(x0) - x0`` and the monodromy from sensitivities.

The integrator (time scaled to [0, 1], ``x' = T f(T tau, x, p)``) is part of an MX graph, so the
Jacobian ``dphi/dx0 - I`` (and hence the monodromy matrix, the Floquet multipliers) comes from
CVODES forward sensitivities.  A cross-check for collocation and harmonic balance.
"""
from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np

from motorlink.errors import DesignError
from motorlink.numeric.base import Discretization, _peak_to_peak
from motorlink.numeric.options import ShootingOptions
from motorlink.numeric.solvers import make_discretization

__all__ = ["ShootingDiscretization"]


class ShootingDiscretization(Discretization):
    """Single shooting of a forced :class:`PeriodicProblem`; unknowns are the initial state."""

    method = "shooting"
    symbolic = ca.MX

    def __init__(self, problem, parameter, params=None, options: ShootingOptions | None = None,
                 samples: int = 256) -> None:
        super().__init__(problem, parameter, params)
        if problem.autonomous:
            raise DesignError("shooting supports forced problems; use collocation for autonomous ones")
        self.options = options or ShootingOptions()
        self.n = problem.nx
        self.n_samples = int(samples)
        tau = ca.SX.sym("tau")
        x = ca.SX.sym("x", problem.nx)
        pT = ca.SX.sym("pT", self.p_base.size + 1)
        T = pT[-1]
        ode = T * problem.rhs(T * tau, x, pT[:-1])
        dae = {"t": tau, "x": x, "p": pT, "ode": ode}
        opts = {"abstol": self.options.abstol, "reltol": self.options.reltol}
        self._F = ca.integrator("F", "cvodes", dae, 0.0, 1.0, opts)
        grid = list(np.linspace(0, 1, self.n_samples + 1)[1:])
        self._Fgrid = ca.integrator("Fg", "cvodes", dae, 0.0, grid, opts)

    def _residual(self, u, lam, p, aux):
        om = p[self.problem.index(self.problem.frequency)]
        T = 2 * np.pi * self.problem.subharmonic / om
        xf = self._F(x0=u, p=ca.vertcat(p, T))["xf"]
        return xf - u

    def multipliers(self, w) -> np.ndarray:
        Mo = self.jacobian_dense(w)[:, : self.n] + np.eye(self.n)
        ev = np.linalg.eigvals(Mo)
        return ev[np.argsort(-np.abs(ev))]

    def samples(self, w, fine: bool = False):
        T = self.period(w)
        p = self.full_params(w)
        xs = np.asarray(self._Fgrid(x0=w[: self.n], p=np.append(p, T))["xf"]).T
        X = np.vstack([w[: self.n], xs])
        t = np.linspace(0, T, self.n_samples + 1)
        X[-1] = X[0]  # periodic closure (differs by the residual only)
        return t, X

    def harmonic_maps(self):
        raise DesignError("shooting has no linear harmonic map; amplitudes are computed from samples")

    def amplitudes(self, w):
        t, X = self.samples(w)
        m = len(t) - 1
        F = np.fft.rfft(X[:m], axis=0) / m
        return 2 * np.abs(F[1]), _peak_to_peak(X)

    def first_harmonic(self, w):
        return self.amplitudes(w)[0]

    def amplitude_slope(self, w, t, coordinate):
        eps = 1e-6
        a0 = self.amplitudes(w)[0][coordinate]
        a1 = self.amplitudes(w + eps * t)[0][coordinate]
        return float((a1 - a0) / eps)

    def refined(self):
        """The same problem with integrator tolerances a hundred times smaller (at least 1e-14)."""

        o = self.options
        opts = replace(o, abstol=max(o.abstol / 100, 1e-14), reltol=max(o.reltol / 100, 1e-14))
        return make_discretization(self.problem, self.parameter, params=dict(zip(self.problem.param_names, self.p_base)),
                                   method="shooting", shooting=opts)

    def transfer(self, w, other) -> np.ndarray:
        """The initial state is the same unknown on any shooting discretisation."""
        return np.array(w, dtype=float)

    def initial_guess(self, lam: float, orbit_samples=None) -> np.ndarray:
        """Unknown vector at parameter ``lam``: zeros, or the first sample of ``orbit_samples = (tau, X)`` as the initial state."""
        w = np.zeros(self.n + 1)
        w[-1] = lam
        if orbit_samples is not None:
            w[: self.n] = orbit_samples[1][0]
        return w
