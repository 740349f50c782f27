"""Time integration of periodic problems: CasADi CVODES, with scipy ``solve_ivp`` as a cross-check.

:func:`simulate` integrates any :class:`~motorlink.numeric.problem.PeriodicProblem` from an
initial state and returns a :class:`TimeResponse` (samples, spectrum of the steady part via
:mod:`.spectrum`).  :func:`steady_state` integrates period by period until the stroboscopic map
settles (the brute-force reference of the validation and benchmarks).
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import casadi as ca
import numpy as np

from motorlink.errors import ConvergenceError, DesignError
from motorlink.numeric.spectrum import amplitude_spectrum, find_peaks

__all__ = ["TimeResponse", "simulate", "steady_state", "INTEGRATORS"]

INTEGRATORS = ("cvodes", "scipy")


@dataclass(frozen=True, eq=False)
class TimeResponse:
    """Samples of a time integration.

    Attributes
    ----------
    problem, params, method : inputs
    t : ndarray (nt)
    x : ndarray (nt, nx)
    """

    problem: Any
    params: dict
    method: str
    t: np.ndarray
    x: np.ndarray

    @property
    def state_names(self) -> tuple:
        """Names of the states (the problem's, else x0, x1, ...)."""
        return self.problem.state_names if self.problem is not None else tuple(f"x{i}" for i in range(self.x.shape[1]))

    def spectrum(self, state: int | str = 0, *, t_start: float | None = None, factors: Mapping[str, float] | None = None,
                 tolerance: float = 0.02, count: int = 10):
        """Hann-windowed amplitude spectrum of one state after ``t_start`` (default: second half)."""

        j = self.state_names.index(state) if isinstance(state, str) else int(state)
        t0 = t_start if t_start is not None else self.t[0] + 0.5 * (self.t[-1] - self.t[0])
        m = self.t >= t0
        spec = amplitude_spectrum(self.t[m], self.x[m, j], name=self.state_names[j])
        return find_peaks(spec, factors=factors, tolerance=tolerance, count=count)

    def summary(self) -> str:
        """Time span, samples, and each state's final value and peak-to-peak over the second half, as text."""
        lines = [f"TimeResponse ({self.method}): t = {self.t[0]:.6g} .. {self.t[-1]:.6g}, {len(self.t)} samples"]
        for j, nm in enumerate(self.state_names):
            tail = self.x[len(self.t) // 2:, j]
            lines.append(f"  {nm:<12s} final {self.x[-1, j]:12.6g}   peak-to-peak (2nd half) {np.ptp(tail):.6g}")
        return "\n".join(lines)

    __str__ = summary

    def to_frame(self):
        """A pandas DataFrame with the column ``t`` and one column per state."""
        import pandas as pd

        df = pd.DataFrame(self.x, columns=list(self.state_names))
        df.insert(0, "t", self.t)
        return df

    def plot(self, path=None, *, state: int = 0, factors: Mapping[str, float] | None = None):
        """Time history and spectrum of one state."""
        from motorlink.reports.plotting.time_response import plot_time_response

        return plot_time_response(self, path=path, state=state, factors=factors)

    def save(self, path) -> Path:
        """Write the response to an ``.npz`` file; returns the path. Read it with :meth:`load`."""
        path = Path(path).with_suffix(".npz")
        meta = {"type": "TimeResponse", "params": self.params, "method": self.method,
                "state_names": list(self.state_names)}
        np.savez(path, _meta=np.array(json.dumps(meta)), t=self.t, x=self.x)
        return path

    @classmethod
    def load(cls, path) -> "TimeResponse":
        """The response saved by :meth:`save` at ``path`` (without its problem); DesignError if the file holds another type."""
        with np.load(Path(path)) as z:
            meta = json.loads(str(z["_meta"]))
            if meta.get("type") != "TimeResponse":
                raise DesignError(f"{path}: holds a {meta.get('type')!r}, not a TimeResponse")
            return cls(None, meta["params"], meta["method"], z["t"], z["x"])


def _grid(t_span, samples, t_eval):
    if t_eval is not None:
        g = np.asarray(t_eval, dtype=float)
        if g.ndim != 1 or g.size < 2 or np.any(np.diff(g) <= 0):
            raise DesignError("t_eval must be a strictly increasing 1-D array of >= 2 times")
        return g
    t0, t1 = map(float, t_span)
    if not t1 > t0:
        raise DesignError(f"t_span = {t_span!r}: need t_end > t_start")
    if not (isinstance(samples, (int, np.integer)) and samples >= 2):
        raise DesignError(f"samples = {samples!r}: must be an integer >= 2")
    return np.linspace(t0, t1, int(samples))


def simulate(problem, t_span, x0=None, *, params=None, samples: int = 2001, t_eval=None, method: str = "cvodes",
             rtol: float = 1e-9, atol: float = 1e-11, scipy_method: str = "LSODA") -> TimeResponse:
    """Integrate ``x' = f(t, x, p)`` and sample the solution.

    Parameters
    ----------
    problem : PeriodicProblem
    t_span : (float, float)
    x0 : array_like, optional
        Initial state (default zero).
    params : Mapping[str, float], optional
    samples : int
        Number of equally spaced output samples (ignored with ``t_eval``).
    method : {"cvodes", "scipy"}
        CasADi CVODES (BDF, exact Jacobian) or scipy ``solve_ivp`` with ``scipy_method``.
    """
    if method not in INTEGRATORS:
        raise DesignError(f"method = {method!r}: choose one of {INTEGRATORS}")
    p = problem.param_vector(params)
    x0 = np.zeros(problem.nx) if x0 is None else np.asarray(x0, dtype=float).ravel()
    if x0.size != problem.nx or not np.all(np.isfinite(x0)):
        raise DesignError(f"x0 has {x0.size} entries (finite) expected {problem.nx}")
    g = _grid(t_span, samples, t_eval)
    if method == "cvodes":
        t = ca.SX.sym("t")
        x = ca.SX.sym("x", problem.nx)
        pp = ca.SX.sym("p", p.size)
        dae = {"t": t, "x": x, "p": pp, "ode": problem.rhs(t, x, pp)}
        F = ca.integrator("sim", "cvodes", dae, float(g[0]), list(g[1:]),
                          {"abstol": atol, "reltol": rtol, "max_num_steps": 100000})
        try:
            xs = np.asarray(F(x0=x0, p=p)["xf"]).T
        except RuntimeError as exc:
            raise ConvergenceError(f"CVODES failed: {exc}", reason="integrator failure",
                                   hint="lower the tolerances or check the model for blow-up") from None
        X = np.vstack([x0, xs])
    else:
        from scipy.integrate import solve_ivp  # the cross-check only: scipy.integrate costs ~0.4 s to import

        f = problem.rhs

        def fun(tt, xx):
            return np.asarray(f(tt, xx, p)).ravel()

        sol = solve_ivp(fun, (g[0], g[-1]), x0, method=scipy_method, t_eval=g, rtol=rtol, atol=atol)
        if not sol.success:
            raise ConvergenceError(f"solve_ivp failed: {sol.message}", reason="integrator failure")
        X = sol.y.T
    if not np.all(np.isfinite(X)):
        raise ConvergenceError("the integration produced NaN/inf", reason="blow-up")
    return TimeResponse(problem, dict(zip(problem.param_names, p)), method, g, X)


def steady_state(problem, *, params=None, x0=None, periods: int = 2000, tolerance: float = 1e-8,
                 method: str = "scipy", scipy_method: str = "LSODA", rtol: float = 1e-10, atol: float = 1e-12,
                 samples_per_period: int = 64):
    """Integrate period by period until the stroboscopic map converges (brute force).

    Returns
    -------
    (TimeResponse of the last period, number of periods integrated)
    """
    T = problem.period(problem.param_vector(params))
    x = np.zeros(problem.nx) if x0 is None else np.asarray(x0, dtype=float)
    t0 = 0.0
    for k in range(1, periods + 1):
        r = simulate(problem, (t0, t0 + T), x, params=params, samples=samples_per_period + 1, method=method,
                     scipy_method=scipy_method, rtol=rtol, atol=atol)
        xn = r.x[-1]
        if np.max(np.abs(xn - x)) < tolerance * (1 + np.max(np.abs(xn))):
            return r, k
        x, t0 = xn, t0 + T
    raise ConvergenceError(f"no steady state after {periods} periods", reason="no convergence",
                           residual=float(np.max(np.abs(xn - x))), partial=r)
