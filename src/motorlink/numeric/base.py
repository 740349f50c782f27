"""Common machinery of the periodic-orbit discretisations (collocation, harmonic balance, shooting).

A discretisation turns a :class:`~motorlink.numeric.problem.PeriodicProblem` into a square
nonlinear system ``R(u, lam) = 0`` in the unknowns ``u`` (mesh values, Fourier coefficients or an
initial state, plus the period or an unfolding parameter for autonomous systems) and the
continuation parameter ``lam``.  It builds, ONCE, a CasADi Function of the sparse periodic
Jacobian ``[dR/du, dR/dlam]`` and the residual; the pseudo-arclength row is appended afterwards in
an MX graph that also solves the bordered system (Newton correction and new tangent in one
sparse LU, one CasADi call per Newton iteration).  Floquet multipliers, harmonic amplitudes and
orbit samples are supplied by the subclasses; continuation (:mod:`.continuation`) and the orbit
solver (:func:`motorlink.numeric.solve_orbit`) only talk to this interface.
"""
from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from motorlink.errors import ConvergenceError

__all__ = ["Discretization", "FastFunction"]


class FastFunction:
    """Repeated evaluation of a CasADi Function through preallocated buffers (no conversions).

    ``f(*inputs)`` copies the inputs into the buffers, evaluates, and returns the list of output
    arrays (nonzeros, column-major).  The arrays are reused: copy what you keep.
    """

    def __init__(self, f: ca.Function) -> None:
        self.f = f
        self.buf, self.trigger = f.buffer()
        self.args = [np.zeros(f.nnz_in(i)) for i in range(f.n_in())]
        self.res = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]
        for i, a in enumerate(self.args):
            self.buf.set_arg(i, memoryview(a))
        for i, r in enumerate(self.res):
            self.buf.set_res(i, memoryview(r))

    def __call__(self, *inputs):
        for a, x in zip(self.args, inputs):
            a[:] = x
        self.trigger()
        return self.res


class Discretization:
    """Base class: a periodic BVP as a square system ``R(u, lam) = 0``.

    Subclasses set ``self.n`` (number of unknowns u), ``self.aux_size`` and implement
    :meth:`_residual` (SX, or MX when ``self.symbolic is ca.MX``), :meth:`multipliers`,
    :meth:`harmonic_maps`, :meth:`samples` and :meth:`initial_guess`.

    Parameters
    ----------
    problem : PeriodicProblem
    parameter : str or None
        Continuation parameter (a name of ``problem.param_names``); None for the period itself
        (backbone of an autonomous conservative system).
    params : Mapping[str, float] or None
        Values of the other parameters.
    """

    method = "base"
    symbolic: Any = ca.SX

    def __init__(self, problem, parameter: str | None, params=None) -> None:
        self.problem = problem
        self.parameter = parameter
        self.p_base = problem.param_vector(params)
        self.lam_index = problem.index(parameter) if parameter is not None else None
        self.nx = problem.nx
        self.aux_size = 0
        self._built = False

    # ---------------------------------------------------------------- building
    def _params_sym(self, lam, p):
        """Parameter vector with lam substituted at the continuation parameter."""
        if self.lam_index is None:
            return p
        parts = [p[i] if i != self.lam_index else lam for i in range(p.numel())]
        return ca.vertcat(*parts)

    def _residual(self, u, lam, p, aux):  # pragma: no cover - abstract
        raise NotImplementedError

    def _jacobian(self, R, w, p, aux):
        """``[dR/du, dR/dlam]`` (default: CasADi AD with sparsity detection)."""
        return ca.jacobian(R, w)

    def build(self) -> "Discretization":
        """Create the CasADi Functions (once). Returns self."""
        if self._built:
            return self
        S = self.symbolic
        n = self.n
        w = S.sym("w", n + 1)
        p = S.sym("p", self.p_base.size)
        aux = S.sym("aux", self.aux_size)
        R = self._residual(w[:n], w[n], self._params_sym(w[n], p), aux)
        J = self._jacobian(R, w, p, aux)  # periodic Jacobian first (sparsity detection on R)
        self.jac_res = ca.Function("jac_res", [w, p, aux], [J, R], ["w", "p", "aux"], ["J", "R"])
        self.residual = ca.Function("residual", [w, p, aux], [R], ["w", "p", "aux"], ["R"])
        # bordered Newton step + tangent in one MX call
        wm = ca.MX.sym("w", n + 1)
        wp = ca.MX.sym("w_pred", n + 1)
        tw = ca.MX.sym("tw", n + 1)
        pm = ca.MX.sym("p", self.p_base.size)
        am = ca.MX.sym("aux", self.aux_size)
        Jm, Rm = self.jac_res(wm, pm, am)
        A = ca.vertcat(Jm, tw.T)
        rhs = ca.horzcat(ca.vertcat(-Rm, -ca.dot(tw, wm - wp)), ca.vertcat(ca.MX.zeros(n), 1))
        sol = ca.solve(A, rhs, "csparse")
        self.arclength_step = ca.Function(
            "arclength_step", [wm, wp, tw, pm, am], [sol[:, 0], sol[:, 1], ca.norm_inf(Rm)],
            ["w", "w_pred", "tw", "p", "aux"], ["dw", "tangent", "rnorm"])
        Ju = Jm[:, :n]
        self.newton_step = ca.Function(
            "newton_step", [wm, pm, am], [ca.solve(Ju, -Rm, "csparse"), ca.norm_inf(Rm)],
            ["w", "p", "aux"], ["du", "rnorm"])
        self.fast_step = FastFunction(self.arclength_step)
        self.fast_jac = FastFunction(self.jac_res)
        sp = self.jac_res.sparsity_out(0)
        self._jrow, self._jcol = (np.asarray(v) for v in sp.get_triplet())
        self.fast_newton = FastFunction(self.newton_step)
        self.fast_residual_norm = FastFunction(
            ca.Function("residual_norm", [wm, pm, am], [ca.norm_inf(self.residual(wm, pm, am))]))
        self._build_extra()
        self._built = True
        return self

    def _build_extra(self) -> None:
        """Subclass hook for extra Functions (stage Jacobians, ...)."""

    # -------------------------------------------------------------- interface
    @property
    def weights(self) -> np.ndarray:
        """Diagonal weights of the arclength norm (length n + 1)."""
        return np.ones(self.n + 1)

    def aux(self, w: np.ndarray) -> np.ndarray:
        """Auxiliary input (phase-condition reference) from a solution w."""
        return _EMPTY if self.aux_size == 0 else np.zeros(self.aux_size)

    def period(self, w: np.ndarray) -> float:
        """Period of the orbit w."""
        p = self.full_params(w)
        return self.problem.period(p)

    def full_params(self, w: np.ndarray) -> np.ndarray:
        """Parameter vector of solution w."""
        p = self.p_base.copy()
        if self.lam_index is not None:
            p[self.lam_index] = w[-1]
        return p

    def step(self, w, wp, tw, aux):
        """One bordered Newton iteration: ``(dw, tangent, residual_norm)`` (see :meth:`build`)."""
        dw, tn, rn = self.fast_step(w, wp, tw, self.p_base, aux)
        return dw.copy(), tn.copy(), float(rn[0])

    def residual_norm(self, w, aux) -> float:
        """``max |R(w)|`` (one cheap CasADi call: verification of a one-iteration corrector)."""
        return float(self.fast_residual_norm(w, self.p_base, aux)[0][0])

    def point_multipliers(self, w):
        """Multipliers at an accepted continuation point (may reuse the last Newton factorisation)."""
        return self.multipliers(w)

    def solve_fixed(self, w0: np.ndarray, *, tolerance: float = 1e-10, max_iterations: int = 30,
                    aux: np.ndarray | None = None) -> tuple[np.ndarray, int]:
        """Newton at fixed lam from w0. Returns ``(w, iterations)``; raises ConvergenceError."""
        self.build()
        w = np.array(w0, dtype=float)
        a = self.aux(w) if aux is None else aux
        rn = np.inf
        for it in range(1, max_iterations + 1):
            du, rn = self.fast_newton(w, self.p_base, a)
            du = du.copy()
            rn = float(rn[0])
            if not np.all(np.isfinite(du)):
                raise ConvergenceError(
                    f"{self.method}: singular Jacobian at {self.parameter} = {w[-1]:.10g}",
                    reason="singular Jacobian", parameter=float(w[-1]), residual=rn,
                    hint="start from a different guess or change the parameter slightly")
            w[:-1] += du
            if np.max(np.abs(du)) < tolerance * (1 + np.max(np.abs(w[:-1]))):
                return w, it
        raise ConvergenceError(
            f"{self.method}: Newton did not converge in {max_iterations} iterations at "
            f"{self.parameter} = {w[-1]:.10g} (residual {rn:.3e})",
            reason="no convergence", parameter=float(w[-1]), residual=rn,
            hint="possible reasons: poor initial guess, too coarse a discretisation; "
                 "try continuation from a parameter value where the response is small")

    def jacobian_dense(self, w: np.ndarray) -> np.ndarray:
        """Dense periodic Jacobian ``[dR/du, dR/dlam]`` at w (n x n+1)."""
        self.build()
        Jnz, _ = self.fast_jac(w, self.p_base, self.aux(w))
        J = np.zeros((self.n, self.n + 1))
        J[self._jrow, self._jcol] = Jnz
        return J

    def harmonic_maps(self) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - abstract
        """Linear maps ``(Cc, Cs)`` (nx x n) from u to the first-harmonic cos/sin coefficients."""
        raise NotImplementedError

    def amplitudes(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """First-harmonic amplitude and peak-to-peak of each state."""
        Cc, Cs = self.harmonic_maps()
        u = w[: self.n]
        a1 = np.hypot(Cc @ u, Cs @ u)
        _, X = self.samples(w, fine=True)
        return a1, _peak_to_peak(X)

    def first_harmonic(self, w: np.ndarray) -> np.ndarray:
        """First-harmonic amplitude of each state (the first output of :meth:`amplitudes`)."""
        Cc, Cs = self.harmonic_maps()
        u = w[: self.n]
        return np.hypot(Cc @ u, Cs @ u)

    def amplitudes_many(self, ws: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`amplitudes` of many solutions (rows of ws): arrays (points, nx) of the first-harmonic
        amplitude and the peak-to-peak (subclasses vectorise it over the points)."""
        out = [self.amplitudes(w) for w in ws]
        nx = self.nx
        return (np.array([o[0] for o in out]).reshape(-1, nx), np.array([o[1] for o in out]).reshape(-1, nx))

    def amplitude_slope(self, w: np.ndarray, t: np.ndarray, coordinate: int) -> float:
        """Derivative of the first-harmonic amplitude of ``coordinate`` along tangent t."""
        Cc, Cs = self.harmonic_maps()
        key = ("rows", coordinate)
        if key not in self.__dict__.setdefault("_rows", {}):
            rows = np.vstack([Cc[coordinate], Cs[coordinate]])
            nz = np.flatnonzero(np.any(rows != 0, axis=0))
            self._rows[key] = (nz, rows[:, nz])
        nz, rows = self._rows[key]
        c, s = rows @ w[nz]
        dc, ds = rows @ t[nz]
        a = (c * c + s * s) ** 0.5
        if a == 0:
            return 0.0
        return float((c * dc + s * ds) / a)

    def multipliers(self, w: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def samples(self, w: np.ndarray, fine: bool = False) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover
        """Time samples ``(t, X)`` of one period, X of shape (len(t), nx)."""
        raise NotImplementedError

    def error_estimate(self, w: np.ndarray) -> float:
        """Discretisation error estimate (relative); NaN where none is available."""
        return float("nan")

    def harmonics(self, w: np.ndarray, count: int = 8) -> np.ndarray:
        """Complex Fourier coefficients (count+1, nx): x ~ Re sum c_k exp(i k 2 pi t / T), from samples."""
        t, X = self.samples(w, fine=True)
        Tp = self.period(w)
        m = len(t) - 1  # samples include both ends
        Xs = X[:m]
        F = np.fft.rfft(Xs, axis=0) / m
        F[1:] *= 2
        return F[: count + 1]

    def orbit(self, w: np.ndarray):
        """The :class:`~motorlink.numeric.results.PeriodicOrbit` of solution w."""
        from motorlink.numeric.results import PeriodicOrbit

        t, X = self.samples(w, fine=True)
        a1, ptp = self.amplitudes(w)
        mult = self.multipliers(w)
        return PeriodicOrbit(
            problem=self.problem, params=dict(zip(self.problem.param_names, self.full_params(w))),
            method=self.method, period=self.period(w), t=t, x=X, first_harmonic=a1,
            peak_to_peak=ptp, multipliers=mult, error_estimate=self.error_estimate(w),
            autonomous=self.problem.autonomous, solution=np.array(w, dtype=float),
        )


_EMPTY = np.zeros(0)


def _peak_to_peak(X: np.ndarray) -> np.ndarray:
    """Peak-to-peak of periodic samples (last row repeats the first), refined by parabolas.

    X is (samples + 1, nx), or (points, samples + 1, nx) for many orbits at once.
    """
    if X.ndim == 3:
        Y = X[:, :-1]
        m = Y.shape[1]
        ext = []
        for k in (np.argmax(Y, axis=1), np.argmin(Y, axis=1)):
            y0 = np.take_along_axis(Y, ((k - 1) % m)[:, None, :], axis=1)[:, 0]
            y1 = np.take_along_axis(Y, k[:, None, :], axis=1)[:, 0]
            y2 = np.take_along_axis(Y, ((k + 1) % m)[:, None, :], axis=1)[:, 0]
            den = y0 - 2 * y1 + y2
            safe = np.where(den != 0, den, 1.0)
            ext.append(np.where(den != 0, y1 - 0.125 * (y2 - y0) ** 2 / safe, y1))
        return ext[0] - ext[1]
    Y = X[:-1]
    m, nx = Y.shape
    cols = np.arange(nx)
    ext = []
    for k in (np.argmax(Y, axis=0), np.argmin(Y, axis=0)):
        y0, y1, y2 = Y[(k - 1) % m, cols], Y[k, cols], Y[(k + 1) % m, cols]
        den = y0 - 2 * y1 + y2
        safe = np.where(den != 0, den, 1.0)
        ext.append(np.where(den != 0, y1 - 0.125 * (y2 - y0) ** 2 / safe, y1))
    return ext[0] - ext[1]
