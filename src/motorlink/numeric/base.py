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
import scipy.sparse as sps

from motorlink.errors import ConvergenceError, NonFiniteError
from motorlink.numeric.levels import LevelSolver, state_levels
from motorlink.numeric.results import PeriodicOrbit

__all__ = ["Discretization", "FastFunction", "raise_non_finite", "refined_error"]


#: Width of the mapped right-hand side of :meth:`Discretization.rhs_many` (samples per call).
RHS_MAP_WIDTH = 1024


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
        #: Functions built when first used, shared by the copies of :func:`make_discretization`.
        self._lazy: dict[str, Any] = {}
        #: :class:`~motorlink.numeric.levels.LevelSolver` of the Newton steps (sparse systems), or None
        self.levels = None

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
        self._residual_parts = (w, p, aux, R)  # residual and residual_norm: built when first used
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
        self._build_extra()
        self._built = True
        return self

    def _build_extra(self) -> None:
        """Subclass hook for extra Functions (stage Jacobians, ...)."""

    def _init_levels(self, f, x, *, force: bool = False, cost_ratio=None) -> None:
        """Use block elimination over the levels of the state-coupling graph of ``f(x)`` (SX) for the
        Newton steps (:mod:`.levels`) when the widest level holds at most a quarter of the states
        and (``cost_ratio(level sizes)``) it needs under 40 % of the flops of the alternative, or
        when ``force``.  Unknowns and residual rows must be ordered ``index % nx = state``."""
        nx = self.nx
        if not force and nx < 16:
            return
        r, c = ca.jacobian(f, x).sparsity().get_triplet()
        lev = state_levels(sps.coo_matrix((np.ones(len(r)), (r, c)), shape=(nx, nx)))
        sizes = np.bincount(lev)
        if not force and (sizes.max() * 4 > nx or (cost_ratio is not None and cost_ratio(sizes) > 0.4)):
            return
        st = np.arange(self.n) % nx  # state of every unknown and of every equation
        self.levels = LevelSolver(self._jrow, self._jcol, self.n, lev[st], lev[st])
        self.state_level = lev

    def _level_step(self, w, wp, tw, aux):
        """Bordered Newton iteration by block elimination over the state levels (:mod:`.levels`).
        The componentwise backward error of the solve is checked; a failed or inaccurate one falls
        back to the sparse LU of :meth:`build` (counted in ``level_fallbacks``)."""
        Jnz, R = self.fast_jac(w, self.p_base, aux)
        if not (np.all(np.isfinite(Jnz)) and np.all(np.isfinite(R))):
            self.check_finite(w)
        ls = self.levels
        ls.set_values(Jnz)
        b = np.zeros((self.n, 2))
        b[:, 0] = -R
        phi = np.array([-float(np.dot(tw, w - wp)), 1.0])
        try:
            sol = ls.solve_bordered(b, tw, tw[-1], phi)
        except np.linalg.LinAlgError:
            sol = None
        if sol is not None and np.all(np.isfinite(sol)) and ls.residual_ratio(sol, b) <= 1e-10:
            return sol[:, 0].copy(), sol[:, 1].copy(), float(np.max(np.abs(R)))
        self.level_fallbacks = getattr(self, "level_fallbacks", 0) + 1
        return self._sparse_step(w, wp, tw, aux)

    def _solve_fixed_bordered(self, w0, tolerance: float, max_iterations: int):
        """Newton at fixed lam through :meth:`step` with the bordering row e_lam."""
        self.build()
        w = np.array(w0, dtype=float)
        e = np.zeros(self.n + 1)
        e[-1] = 1.0
        rn = np.inf
        aux = self.aux(w)
        for it in range(1, max_iterations + 1):
            dw, _, rn = self.step(w, w, e, aux)
            if not np.all(np.isfinite(dw)):
                self.check_finite(w)
                raise ConvergenceError(f"{self.method}: singular Jacobian at {self.parameter} = {w[-1]:.10g}",
                                       reason="singular Jacobian", parameter=float(w[-1]), residual=rn)
            w = w + dw
            if np.max(np.abs(dw)) < tolerance * (1 + np.max(np.abs(w[:-1]))):
                return w, it
        raise ConvergenceError(f"{self.method}: Newton did not converge in {max_iterations} iterations at "
                               f"{self.parameter} = {w[-1]:.10g} (residual {rn:.3e})", reason="no convergence",
                               parameter=float(w[-1]), residual=rn)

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
        if self.levels is not None:
            return self._level_step(w, wp, tw, aux)
        return self._sparse_step(w, wp, tw, aux)

    def _sparse_step(self, w, wp, tw, aux):
        """:meth:`step` by CasADi's sparse LU of the whole bordered system."""
        try:
            dw, tn, rn = self.fast_step(w, wp, tw, self.p_base, aux)
        except RuntimeError as exc:  # CasADi's sparse LU asserts on inf / NaN entries
            self._non_finite(exc, w)
        return dw.copy(), tn.copy(), float(rn[0])

    def _non_finite(self, exc: Exception, w: np.ndarray):
        """Re-raise a CasADi failure of the linear solve as :class:`NonFiniteError` (naming the term)
        when the residual or Jacobian at w is not finite, else as a :class:`ConvergenceError`
        (singular Jacobian)."""
        self.check_finite(w)
        raise ConvergenceError(f"{self.method}: the linear solve failed at {self.parameter} = {w[-1]:.10g}: "
                               f"{str(exc).strip().splitlines()[-1]}", reason="singular Jacobian",
                               parameter=float(w[-1])) from exc

    @property
    def residual(self) -> ca.Function:
        """``R(w, p, aux)``, the residual alone (built on first use: a refined discretisation that only
        runs Newton at fixed parameter never needs it, and at H = 28 it costs 0.1 s to build)."""
        self.build()
        if "residual" not in self._lazy:
            w, p, aux, R = self._residual_parts
            self._lazy["residual"] = ca.Function("residual", [w, p, aux], [R], ["w", "p", "aux"], ["R"])
        return self._lazy["residual"]

    def residual_norm(self, w, aux) -> float:
        """``max |R(w)|`` (one cheap CasADi call: verification of a one-iteration corrector)."""
        if "residual_norm" not in self._lazy:
            wv, p, a, R = self._residual_parts
            self._lazy["residual_norm"] = FastFunction(ca.Function("residual_norm", [wv, p, a], [ca.norm_inf(R)]))
        return float(self._lazy["residual_norm"](w, self.p_base, aux)[0][0])

    def point_multipliers(self, w):
        """Multipliers at an accepted continuation point (may reuse the last Newton factorisation)."""
        return self.multipliers(w)

    def solve_fixed(self, w0: np.ndarray, *, tolerance: float = 1e-10, max_iterations: int = 30,
                    aux: np.ndarray | None = None) -> tuple[np.ndarray, int]:
        """Newton at fixed lam from w0. Returns ``(w, iterations)``; raises ConvergenceError."""
        self.build()
        if self.levels is not None and aux is None:
            return self._solve_fixed_bordered(w0, tolerance, max_iterations)
        w = np.array(w0, dtype=float)
        a = self.aux(w) if aux is None else aux
        rn = np.inf
        for it in range(1, max_iterations + 1):
            try:
                du, rn = self.fast_newton(w, self.p_base, a)
            except RuntimeError as exc:
                self._non_finite(exc, w)
            du = du.copy()
            rn = float(rn[0])
            if not np.all(np.isfinite(du)):
                self.check_finite(w)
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
        if not a > 1e-12 * (1.0 + float(np.max(np.abs(w[: self.n])))):
            return 0.0  # an amplitude at roundoff level has no peaks
        return float((c * dc + s * ds) / a)

    def multipliers(self, w: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        """Floquet multipliers of the orbit w, largest modulus first."""
        raise NotImplementedError

    def samples(self, w: np.ndarray, fine: bool = False) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover
        """Time samples ``(t, X)`` of one period, X of shape (len(t), nx)."""
        raise NotImplementedError

    def error_estimate(self, w: np.ndarray) -> float:
        """Discretisation error estimate (relative); NaN where none is available."""
        return float("nan")

    def rhs_many(self, t: np.ndarray, X: np.ndarray, P: np.ndarray) -> np.ndarray:
        """``f(t_i, X_i, P_i)`` for many samples (t: (m,), X: (m, nx), P: (m, np)) by a mapped CasADi
        Function evaluated through buffers; (m, nx).

        The map has a fixed width (:data:`RHS_MAP_WIDTH` samples, built once per discretisation) and
        runs over the samples in chunks, the last one padded with copies of the last sample:
        building a map costs about 10 us per copy, so a map as wide as a whole branch's samples
        (tens of thousands) took longer to build than to evaluate."""
        t = np.asarray(t, dtype=float)
        X = np.asarray(X, dtype=float).reshape(len(t), -1)
        P = np.asarray(P, dtype=float)
        P = P.reshape(len(t), -1) if P.size else np.zeros((len(t), 0))
        m = len(t)
        width = min(RHS_MAP_WIDTH, max(m, 1))
        cache = self.__dict__.setdefault("_rhs_maps", {})
        if width not in cache:
            if len(cache) > 8:
                cache.clear()
            cache[width] = FastFunction(self.problem.rhs.map(width))
        fun = cache[width]
        out = np.empty((m, self.nx))
        for a in range(0, m, width):
            b = min(a + width, m)
            idx = np.minimum(np.arange(a, a + width), b - 1)  # pad the last chunk with its last sample
            (res,) = fun(t[idx], X[idx].ravel(), P[idx].ravel())
            out[a:b] = res.reshape(width, self.nx)[: b - a]
        return out

    def error_estimates_many(self, ws: np.ndarray) -> np.ndarray:
        """:meth:`error_estimate` of many solutions (rows of ws); subclasses vectorise it."""
        return np.array([self.error_estimate(w) for w in np.atleast_2d(ws)], dtype=float)

    def refined(self) -> "Discretization | None":
        """The same problem on a finer discretisation (twice the mesh, harmonics or a hundredth of
        the integrator tolerance), built once and cached; None where there is none.  Used for the
        refined-discretisation error check of a branch (:func:`refined_error`)."""
        return None

    def transfer(self, w: np.ndarray, other: "Discretization") -> np.ndarray:
        """Solution w expressed in the unknowns of ``other`` (a :meth:`refined` discretisation)."""
        raise NotImplementedError

    def check_finite(self, w: np.ndarray) -> None:
        """Raise :class:`NonFiniteError` naming the state, time and term where the residual or the
        Jacobian at w is not finite (e.g. ``alpha/u`` at ``u = 0``); nothing when both are finite."""
        self.build()
        Jnz, R = self.fast_jac(w, self.p_base, self.aux(w))
        if np.all(np.isfinite(R)) and np.all(np.isfinite(Jnz)):
            return
        t, X = self.samples(w)
        raise_non_finite(self.problem, t, X, self.full_params(w), self.method)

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


def raise_non_finite(problem, t: np.ndarray, X: np.ndarray, p: np.ndarray, method: str = "") -> None:
    """Find the first sample (t_i, X_i) where ``f`` or ``df/dx`` of ``problem`` is not finite and
    raise :class:`~motorlink.errors.NonFiniteError` naming the equation, the term (when the problem
    keeps its symbolic equations, ``problem.expressions``) and the state values."""

    xs, ts, ps = ca.SX.sym("x", problem.nx), ca.SX.sym("t"), ca.SX.sym("p", len(p))
    f = problem.rhs(ts, xs, ps)
    fj = ca.Function("fj", [ts, xs, ps], [f, ca.jacobian(f, xs)])
    names = problem.state_names
    for ti, xi in zip(np.asarray(t, dtype=float), np.asarray(X, dtype=float)):
        fv, Jv = (np.asarray(v, dtype=float) for v in fj(ti, xi, p))
        bad_f = np.flatnonzero(~np.isfinite(fv.ravel()))
        bad_j = np.argwhere(~np.isfinite(Jv))
        if bad_f.size == 0 and bad_j.size == 0:
            continue
        row = int(bad_f[0]) if bad_f.size else int(bad_j[0][0])
        what = "residual" if bad_f.size else f"Jacobian (d/d{names[int(bad_j[0][1])]})"
        state = ", ".join(f"{n} = {v:.6g}" for n, v in zip(names, xi))
        term = _offending_term(problem, row, ti, xi, p)
        raise NonFiniteError(
            f"{method + ': ' if method else ''}the {what} of the equation for d{names[row]}/dt is not finite at "
            f"t = {ti:.6g} ({state}){term}",
            state=names[row], time=float(ti), term=term.split("term ")[-1].split(" is")[0] if term else "",
            hint="a term divides by a state or is singular where the orbit passes (e.g. alpha/u at u = 0); "
                 "rewrite the equation or start from a guess away from the singularity")


def _offending_term(problem, row: int, t: float, x: np.ndarray, p: np.ndarray) -> str:
    """``": term alpha/u is infinite"`` for the first additive term of equation ``row`` (symbolic
    equations of oscillator files) that is not finite at (t, x, p), or its d/dx; "" if unknown."""
    exprs = getattr(problem, "expressions", None)
    if exprs is None:
        return ""
    import sympy as sp

    e, t_sym, x_syms, p_syms = exprs[0][row], exprs[1], exprs[2], exprs[3]
    subs = {t_sym: t, **dict(zip(x_syms, x)), **dict(zip(p_syms, p))}
    for term in sp.Add.make_args(sp.expand(e)):
        for expr, label in [(term, "is not finite")] + [(sp.diff(term, s), f"has a non-finite derivative d/d{s}")
                                                         for s in x_syms]:
            try:
                v = complex(expr.subs(subs).evalf())
            except (TypeError, ValueError, ZeroDivisionError):
                v = complex("nan")
            if not np.isfinite(v):
                return f": term {sp.sstr(term)} {label}"
    return ""


def refined_error(disc, ws: np.ndarray, indices, tolerance: float = 1e-10) -> list[tuple[int, float]]:
    """Refined-discretisation check of solutions ``ws[i]``, i in ``indices``: each is transferred to
    :meth:`Discretization.refined`, re-solved there (Newton at the same parameter) and compared.

    The error of point i is ``max_j |a_j - a_j^ref| / max_j a_j^ref`` over the first-harmonic
    amplitudes, the peak-to-peak values and the complex harmonics 0..3 (mean included) of all
    states (the refined solution is ``2^order``
    times more accurate, so the difference estimates the error of the coarse one).  A refined
    solve that fails counts as an error of 1.  Returns ``[(i, error), ...]``; [] without a refined
    discretisation.
    """
    fine = disc.refined()
    if fine is None:
        return []
    out = []
    for i in sorted(set(int(i) for i in indices)):
        w = np.asarray(ws[i], dtype=float)
        if not np.any(w[: disc.n]):
            out.append((i, 0.0))  # the zero orbit (start of a backbone) is exact on any discretisation
            continue
        try:
            wf, _ = fine.solve_fixed(disc.transfer(w, fine), tolerance=tolerance)
        except ConvergenceError:
            out.append((i, 1.0))
            continue
        a_c, p_c = disc.amplitudes_many(w[None])
        a_f, p_f = fine.amplitudes_many(wf[None])
        h_c, h_f = disc.harmonics(w, 3), fine.harmonics(wf, 3)
        size = float(np.max(np.abs(h_f)))
        floor = 1e-9 * size if size > 0 else 1e-300  # amplitudes at roundoff level of the orbit are not compared
        err = max(float(np.max(np.abs(a_c - a_f))) / max(float(np.max(a_f)), floor),
                  float(np.max(np.abs(p_c - p_f))) / max(float(np.max(p_f)), floor),
                  float(np.max(np.abs(h_c - h_f))) / max(size, floor))
        out.append((i, err if np.isfinite(err) else 1.0))
    return out
