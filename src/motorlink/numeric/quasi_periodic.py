"""Multi-frequency harmonic balance: quasi-periodic responses to two incommensurate excitations.

The response is a function on the 2-torus, ``x(t) = X(Omega_0 t, Omega_1 t)``, expanded as
``X = c_00 + sum_k a_k cos(k . theta) + b_k sin(k . theta)`` over the multi-indices
``k = (k0, k1)`` with ``|k0| + |k1| <= H`` in a half plane (k0 > 0, or k0 = 0 and k1 > 0).  The
residual ``(Omega . grad_theta) X - f(theta, X, p)`` is evaluated on an M0 x M1 hypertime grid
(2D AFT) and projected; Newton with the exact CasADi Jacobian.  The problem needs the hypertime
form ``torus_rhs`` (:meth:`PeriodicProblem.from_second_order` with ``torus=``).  For
commensurate frequencies use the common period with collocation or 1D harmonic balance instead.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from motorlink.errors import ConvergenceError, DesignError

__all__ = ["QuasiPeriodicResponse", "solve_quasi_periodic", "torus_indices"]


def torus_indices(H: int) -> np.ndarray:
    """Multi-indices (k0, k1), |k0| + |k1| <= H, one of each +-k pair, (0, 0) first."""
    out = [(0, 0)]
    for k0 in range(0, H + 1):
        for k1 in range(-H, H + 1):
            if abs(k0) + abs(k1) > H or (k0 == 0 and k1 <= 0):
                continue
            out.append((k0, k1))
    return np.array(out, dtype=int)


@dataclass(frozen=True, eq=False)
class QuasiPeriodicResponse:
    """Quasi-periodic response on the torus.

    Attributes
    ----------
    problem, params : inputs
    frequencies : (float, float)
        Omega_0, Omega_1.
    indices : ndarray (K, 2)
        Multi-indices of the harmonics.
    coefficients : ndarray (2K - 1, nx)
        ``c_00``, then ``a_k, b_k`` for each index after the first.
    error_estimate : float
        Time-domain residual on a 2x finer hypertime grid relative to max |x'|.
    """

    problem: Any
    params: dict
    frequencies: tuple
    indices: np.ndarray
    coefficients: np.ndarray
    error_estimate: float

    def evaluate(self, t: np.ndarray) -> np.ndarray:
        """x(t) (len(t), nx) from the torus expansion with theta_j = Omega_j t."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        ph = np.outer(t, self.indices[1:] @ np.asarray(self.frequencies))  # (nt, K-1)
        E = np.concatenate([np.ones((t.size, 1)), np.stack([np.cos(ph), np.sin(ph)], axis=2).reshape(t.size, -1)], axis=1)
        return E @ self.coefficients

    def amplitude(self, k0: int, k1: int, state: int = 0) -> float:
        """Amplitude of harmonic k0 Omega_0 + k1 Omega_1 of one state."""
        for i, (a, b) in enumerate(self.indices):
            if (a, b) in ((k0, k1), (-k0, -k1)):
                if i == 0:
                    return float(abs(self.coefficients[0, state]))
                return float(np.hypot(self.coefficients[2 * i - 1, state], self.coefficients[2 * i, state]))
        raise DesignError(f"harmonic ({k0}, {k1}) is not in the truncation (|k0| + |k1| <= H)")

    def summary(self) -> str:
        H = int(np.max(np.abs(self.indices).sum(axis=1)))
        amps = sorted(((self.amplitude(*k), tuple(k)) for k in self.indices), reverse=True)[:5]
        lines = [f"QuasiPeriodicResponse: Omega = {self.frequencies}, H = {H} ({len(self.indices)} harmonics), "
                 f"error estimate {self.error_estimate:.2e}",
                 "  largest harmonics of x0: " + ", ".join(f"{k}: {a:.4g}" for a, k in amps)]
        return "\n".join(lines)

    __str__ = summary

    def to_frame(self):
        import pandas as pd

        nx = self.coefficients.shape[1]
        rows = []
        for i, k in enumerate(self.indices):
            rows.append({"k0": int(k[0]), "k1": int(k[1]),
                         **{f"amplitude_x{j}": self.amplitude(int(k[0]), int(k[1]), j) for j in range(nx)}})
        return pd.DataFrame(rows)

    def plot(self, path=None, *, t_span=None, state: int = 0):
        from motorlink.reports.plotting.style import COLORS, new_figure, save_figure

        T0 = 2 * np.pi / min(self.frequencies)
        t = np.linspace(*(t_span or (0.0, 20 * T0)), 4000)
        fig, ax = new_figure()
        ax.plot(t, self.evaluate(t)[:, state], color=COLORS[0], linewidth=0.8)
        ax.set_xlabel("t")
        ax.set_ylabel(f"x{state}")
        if path is not None:
            save_figure(fig, path)
        return fig


def _basis(indices, th0, th1):
    ph = np.outer(th0, indices[1:, 0]) + np.outer(th1, indices[1:, 1])
    n = th0.size
    return np.concatenate([np.ones((n, 1)), np.stack([np.cos(ph), np.sin(ph)], axis=2).reshape(n, -1)], axis=1)


def solve_quasi_periodic(problem, *, params=None, harmonics: int = 5, samples: tuple[int, int] | None = None,
                         tolerance: float = 1e-10, max_iterations: int = 30) -> QuasiPeriodicResponse:
    """Quasi-periodic steady state by 2D harmonic balance (see module docstring).

    Parameters
    ----------
    problem : PeriodicProblem
        With ``torus_rhs`` and ``torus_frequencies``.
    harmonics : int
        H of the diamond truncation ``|k0| + |k1| <= H``.
    samples : (int, int), optional
        Hypertime grid; default ``(4H + 4, 4H + 4)``.
    """
    if problem.torus_rhs is None:
        raise DesignError("solve_quasi_periodic needs problem.torus_rhs (from_second_order(..., torus=(W0, W1)))")
    if not (isinstance(harmonics, int) and harmonics >= 1):
        raise DesignError(f"harmonics = {harmonics!r}: must be an integer >= 1")
    if samples is not None and min(samples) <= 2 * harmonics:
        raise DesignError(f"samples = {samples!r}: each must exceed 2H = {2 * harmonics}")
    pv = problem.param_vector(params)
    Om = np.array([pv[problem.index(n)] for n in problem.torus_frequencies])
    idx = torus_indices(harmonics)
    K = 2 * len(idx) - 1
    M0, M1 = samples or (4 * harmonics + 4, 4 * harmonics + 4)
    g0, g1 = np.meshgrid(2 * np.pi * np.arange(M0) / M0, 2 * np.pi * np.arange(M1) / M1, indexing="ij")
    th0, th1 = g0.ravel(), g1.ravel()
    E = _basis(idx, th0, th1)  # (M, K)
    # exact projection on the grid: the basis is orthogonal there when M0, M1 > 2H
    scale = np.full(K, 2.0 / th0.size)
    scale[0] = 1.0 / th0.size
    P = E.T * scale[:, None]
    freqs = idx[1:] @ Om
    D = np.zeros((K, K))  # time derivative on coefficients
    for i, fk in enumerate(freqs):
        D[2 * i + 1, 2 * i + 2] = fk  # d/dt (b sin) -> cos coefficient fk b
        D[2 * i + 2, 2 * i + 1] = -fk
    nx = problem.nx
    M = th0.size
    x = ca.SX.sym("x", nx)
    th = ca.SX.sym("th", 2)
    p = ca.SX.sym("p", pv.size)
    fx = problem.torus_rhs(th, x, p)
    fj = ca.Function("fj", [th, x, p], [fx, ca.densify(ca.jacobian(fx, x))]).map("fjm", "serial", M, [2], [])
    grid = np.vstack([th0, th1])
    Dk = np.kron(D, np.eye(nx))  # on c.ravel() with c (K, nx)
    c = np.zeros((K, nx))
    Rv = np.zeros(1)
    for it in range(max_iterations):
        X = E @ c  # (M, nx)
        Fv, Jv = fj(grid, X.T, pv)
        Fv = np.asarray(Fv).T  # (M, nx)
        Jv = np.asarray(Jv).reshape(nx, M, nx).transpose(1, 0, 2)  # (M, a, b)
        Rv = (D @ c - P @ Fv).ravel()
        Jm = Dk.copy().reshape(K, nx, K, nx)
        for a in range(nx):
            for b in range(nx):
                col = Jv[:, a, b]
                if not np.any(col):
                    continue
                Jm[:, a, :, b] -= P @ (col[:, None] * E)
        Jm = Jm.reshape(K * nx, K * nx)
        try:
            dc = np.linalg.solve(Jm, -Rv)
        except np.linalg.LinAlgError:
            raise ConvergenceError("quasi-periodic HB: singular Jacobian", reason="singular Jacobian",
                                   residual=float(np.max(np.abs(Rv)))) from None
        c = c + dc.reshape(K, nx)
        if np.max(np.abs(dc)) < tolerance * (1 + np.max(np.abs(c))):
            break
    else:
        raise ConvergenceError(f"quasi-periodic HB did not converge in {max_iterations} iterations",
                               reason="no convergence", residual=float(np.max(np.abs(Rv))))
    c = c.ravel()
    coef = c.reshape(K, nx)
    # error estimate: residual on a finer grid
    f0, f1 = np.meshgrid(2 * np.pi * (np.arange(2 * M0) + 0.5) / (2 * M0),
                         2 * np.pi * (np.arange(2 * M1) + 0.5) / (2 * M1), indexing="ij")
    Ef = _basis(idx, f0.ravel(), f1.ravel())
    Xf = Ef @ coef
    Xd = Ef @ (D @ coef)
    Ff = np.asarray(problem.torus_rhs.map(Ef.shape[0])(np.vstack([f0.ravel(), f1.ravel()]), Xf.T,
                                                          np.tile(pv[:, None], (1, Ef.shape[0])))).T
    err = float(np.max(np.abs(Xd - Ff)) / (np.max(np.abs(Xd)) + 1e-300))
    return QuasiPeriodicResponse(problem, dict(zip(problem.param_names, pv)), (float(Om[0]), float(Om[1])), idx, coef, err)
