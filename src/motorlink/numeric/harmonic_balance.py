"""Harmonic balance (HB) with alternating frequency-time evaluation and Hill stability.

The response over one period ``T = 2 pi m / Omega`` is ``x(t) = c0 + sum_{h=1..H} a_h cos(h w t) +
b_h sin(h w t)``, ``w = 2 pi / T``.  The residual is the Fourier projection of ``x' - f(t, x, p)``
sampled at M equidistant times (AFT: any nonlinearity, exact for polynomials when M is large
enough), built as one CasADi SX expression so its Jacobian is exact and sparse.  Stability by
Hill's method (:func:`motorlink.numeric.floquet.hill_multipliers`); the error estimate is the
time-domain residual at 4x oversampling and the decay of the highest harmonics, with automatic
refinement of H (:func:`refine_harmonics`).  Quasi-periodic responses to two incommensurate
frequencies use :mod:`.quasi_periodic`.
"""
from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np

from motorlink.errors import ConvergenceError, DesignError
from motorlink.numeric.base import Discretization, FastFunction, _peak_to_peak
from motorlink.numeric.floquet import hill_blocks, hill_multipliers
from motorlink.numeric.options import CollocationOptions, HarmonicBalanceOptions
from motorlink.numeric.solvers import make_discretization

__all__ = ["HarmonicBalanceDiscretization", "fourier_matrices", "refine_harmonics"]


def fourier_matrices(H: int, M: int):
    """Synthesis E (M x 2H+1), projection P (2H+1 x M) and derivative Dm (d/dtheta on coefficients)."""
    th = 2 * np.pi * np.arange(M) / M
    E = np.ones((M, 2 * H + 1))
    P = np.full((2 * H + 1, M), 1.0 / M)
    Dm = np.zeros((2 * H + 1, 2 * H + 1))
    for h in range(1, H + 1):
        E[:, 2 * h - 1] = np.cos(h * th)
        E[:, 2 * h] = np.sin(h * th)
        P[2 * h - 1] = 2.0 / M * np.cos(h * th)
        P[2 * h] = 2.0 / M * np.sin(h * th)
        Dm[2 * h - 1, 2 * h] = h  # cos coefficient of x' gets h b_h
        Dm[2 * h, 2 * h - 1] = -h
    return E, P, Dm


class HarmonicBalanceDiscretization(Discretization):
    """Harmonic balance of a forced :class:`PeriodicProblem` (see module docstring).

    Unknowns ``u = [c0, a1, b1, ..., aH, bH]`` (each a vector of nx), then the parameter.
    """

    method = "harmonic_balance"

    def __init__(self, problem, parameter, params=None, options: HarmonicBalanceOptions | None = None) -> None:
        super().__init__(problem, parameter, params)
        if problem.autonomous:
            raise DesignError("harmonic_balance supports forced problems; use collocation for autonomous ones")
        self.options = options or HarmonicBalanceOptions()
        self.H = self.options.harmonics
        self.M = self.options.n_samples
        self.n = (2 * self.H + 1) * problem.nx
        self.E, self.P, self.Dm = fourier_matrices(self.H, self.M)
        self._synth: dict[int, np.ndarray] = {}

    def _residual(self, u, lam, p, aux):
        nx, H, M = self.nx, self.H, self.M
        Cm = ca.reshape(u, nx, 2 * H + 1)
        om = p[self.problem.index(self.problem.frequency)]
        T = 2 * np.pi * self.problem.subharmonic / om
        Xs = ca.mtimes(Cm, ca.DM(self.E.T))
        ts = ca.DM(np.arange(M) / M).T * T
        F = self.problem.rhs.map(M)(ts, Xs, ca.repmat(p, 1, M))
        R = (2 * np.pi / T) * ca.mtimes(Cm, ca.DM(self.Dm.T)) - ca.mtimes(F, ca.DM(self.P.T))
        self._sym = (ts, Xs, p, T)
        return ca.vec(R)

    def _jacobian(self, R, w, p, aux):
        """AFT Jacobian: ``dR/dc = w Dm (x) I - [P diag(df/dx(t_m)) E]`` assembled from the discrete
        Fourier sums ``Sc(j), Ss(j)`` (j <= 2H) of each entry of df/dx, exact for the discrete residual
        and far cheaper than differentiating the projection; dR/dlam by AD."""
        ts, Xs, psub, T = self._sym
        nx, H, M = self.nx, self.H, self.M
        K = 2 * H + 1
        xs, tt = ca.SX.sym("x", nx), ca.SX.sym("t")
        pp = ca.SX.sym("p", psub.numel())
        Jf_sym = ca.jacobian(self.problem.rhs(tt, xs, pp), xs)
        jf = ca.Function("jf", [tt, xs, pp], [ca.densify(Jf_sym)])
        G = jf.map(M)(ts, Xs, ca.repmat(psub, 1, M))  # nx x (nx M)
        th = 2 * np.pi * np.arange(M) / M
        jj = np.arange(2 * H + 1)
        Cmat = ca.DM(np.cos(np.outer(th, jj)) / M)
        Smat = ca.DM(np.sin(np.outer(th, jj)) / M)
        om = 2 * np.pi / T
        rows, cols, vals = [], [], []

        def basis(k):  # (harmonic, kind) of coefficient row k
            return (0, "0") if k == 0 else ((k + 1) // 2, "c" if k % 2 == 1 else "s")

        for a in range(nx):
            for b in range(nx):
                e = Jf_sym[a, b]
                if e.is_zero():
                    continue
                const = e.is_constant() if hasattr(e, "is_constant") else False
                if const:
                    val = float(ca.DM(e))
                    for k in range(K):
                        rows.append(k * nx + a)
                        cols.append(k * nx + b)
                        vals.append(-val)
                    continue
                g = G[a, [b + nx * m for m in range(M)]]
                Sc = ca.mtimes(g, Cmat)
                Ss = ca.mtimes(g, Smat)

                def sc(j):
                    return Sc[abs(j)]

                def ss(j):
                    return Ss[j] if j >= 0 else -Ss[-j]

                for k in range(K):
                    hk, tk = basis(k)
                    for l in range(K):
                        hl, tl = basis(l)
                        if tk == "0":
                            v = sc(0) if tl == "0" else (sc(hl) if tl == "c" else ss(hl))
                        elif tl == "0":
                            v = 2 * (sc(hk) if tk == "c" else ss(hk))
                        elif tk == "c" and tl == "c":
                            v = sc(hk - hl) + sc(hk + hl)
                        elif tk == "s" and tl == "s":
                            v = sc(hk - hl) - sc(hk + hl)
                        elif tk == "c" and tl == "s":
                            v = ss(hk + hl) - ss(hk - hl)
                        else:
                            v = ss(hk + hl) + ss(hk - hl)
                        rows.append(k * nx + a)
                        cols.append(l * nx + b)
                        vals.append(-v)
        for k in range(K):
            for l in range(K):
                if self.Dm[k, l] != 0:
                    for a in range(nx):
                        rows.append(k * nx + a)
                        cols.append(l * nx + a)
                        vals.append(om * self.Dm[k, l])
        acc: dict = {}
        for r, c, v in zip(rows, cols, vals):  # duplicates are summed (triplet would drop them)
            acc[(r, c)] = acc[(r, c)] + v if (r, c) in acc else v
        keys = list(acc)
        Ju = ca.SX.triplet([k[0] for k in keys], [k[1] for k in keys], ca.vertcat(*[acc[k] for k in keys]),
                           self.n, self.n)
        Jl = self._parameter_derivative(w, p)
        self._hill_sym = (w, p, aux, Ju)
        return ca.horzcat(Ju, Jl)

    def _parameter_derivative(self, w, p):
        """``dR/dlam`` assembled like dR/du: the continuation parameter enters the residual
        ``R = (2 pi/T) C Dm^T - F P^T`` only through the parameter vector (the frequency, hence T
        and the sample times, among them), so ``dR/dlam = d(2 pi/T)/dlam C Dm^T - G P^T`` with
        ``G[:, m] = d/dlam f(tau_m T(lam), x_m, p(lam))`` at fixed samples ``x_m``: one small
        derivative of f, mapped over the M samples.  Equal to AD of the whole residual (test), and
        cheaper to build: the main job's H = 28 discretisation 0.96 -> 0.65 s (AD traced every AFT
        product)."""
        nx, H, M = self.nx, self.H, self.M
        lam = w[self.n]
        Cm = ca.reshape(w[: self.n], nx, 2 * H + 1)
        Xs = ca.mtimes(Cm, ca.DM(self.E.T))
        ls, tau, xs = ca.SX.sym("lam"), ca.SX.sym("tau"), ca.SX.sym("x", nx)
        pb = ca.SX.sym("p", p.numel())
        ps = self._params_sym(ls, pb)
        om = ps[self.problem.index(self.problem.frequency)] / self.problem.subharmonic  # 2 pi / T
        g = self.problem.rhs(tau * (2 * np.pi / om), xs, ps)
        dg = ca.Function("dg", [tau, xs, pb, ls], [ca.jacobian(g, ls)])
        dom = ca.Function("dom", [pb, ls], [ca.jacobian(om, ls)])
        G = dg.map(M)(ca.DM(np.arange(M) / M).T, Xs, ca.repmat(p, 1, M), ca.repmat(lam, 1, M))
        (dom_v,) = dom.call([p, lam])
        dR = dom_v * ca.mtimes(Cm, ca.sparsify(ca.DM(self.Dm.T))) - ca.mtimes(G, ca.sparsify(ca.DM(self.P.T)))
        return ca.vec(dR)

    def _build_extra(self) -> None:
        if self.options.linear_solver in ("auto", "levels"):
            x, t = ca.SX.sym("x", self.nx), ca.SX.sym("t")
            f = self.problem.rhs(t, x, ca.SX.sym("p", self.p_base.size))
            # CasADi's sparse LU is as fast up to ~ 30 states (measured, benchmarks/bench_scaling.py)
            if self.options.linear_solver == "levels" or self.nx >= 32:
                self._init_levels(f, x, force=self.options.linear_solver == "levels")
        st = self.options.stability
        self.variational = st == "variational" or (st == "auto" and self.nx >= 16)
        self._hill: list = []  # filled on the first Hill matrix (:meth:`_hill_parts`), shared by copies

    def _hill_parts(self):
        """dR/du alone for the Hill matrix (the same expressions as in jac_res, without R and dR/dlam),
        its nonzero pattern and the blocks of unknowns it does not couple (Hill's eigenproblem per block)."""
        if not self._hill:
            w, p, aux, Ju = self._hill_sym
            rc = tuple(np.asarray(v) for v in Ju.sparsity().get_triplet())
            self._hill.append((FastFunction(ca.Function("jac_u", [w, p, aux], [Ju])), rc, hill_blocks(*rc, self.n)))
        return self._hill[0]

    @property
    def hill_blocks(self) -> list[np.ndarray]:
        """Index sets of the unknowns the Hill matrix does not couple to each other (:func:`hill_blocks`)."""
        self.build()
        return self._hill_parts()[2]

    def variational_collocation(self):
        """The collocation (degree 4, ``stability_intervals`` intervals, default ``max(20, 8 H)``) whose monodromy at the HB
        orbit gives the multipliers of ``stability = "variational"`` (built once per parameter values, only
        its monodromy part: :meth:`CollocationDiscretization._build_monodromy`)."""
        return self._variational_parts()[0]

    def _variational_parts(self):
        """(variational collocation, Fourier matrix (its unknown points x 2H+1)), kept per parameter
        values (the last 8, shared by the copies)."""
        # the variational equations carry the orbit's harmonics (cubic terms: up to 3H): degree-4
        # collocation needs ~8 intervals per harmonic for multipliers to ~1e-6 (measured)
        N = self.options.stability_intervals or max(20, 8 * self.H)
        kept = self._lazy.setdefault("variational", {})
        key = (self.p_base.tobytes(), N)
        parts = kept.pop(key, None)
        if parts is None:  # only its monodromy is used: the Newton Functions of build() are not made
            from motorlink.numeric.collocation import CollocationDiscretization

            co = CollocationDiscretization(self.problem, self.parameter,
                                           params=dict(zip(self.problem.param_names, self.p_base)),
                                           options=replace(CollocationOptions(), intervals=N, degree=4))
            co._build_monodromy()
            taus, _ = co.shift_samples(np.zeros(co.n + 1))  # fractions of the same period T
            th = 2 * np.pi * taus
            Ek = np.ones((taus.size, 2 * self.H + 1))
            for h in range(1, self.H + 1):
                Ek[:, 2 * h - 1] = np.cos(h * th)
                Ek[:, 2 * h] = np.sin(h * th)
            parts = (co, Ek)
            while len(kept) >= 8:
                kept.pop(next(iter(kept)))
        kept[key] = parts  # most recently used last
        return parts

    def variational_multipliers(self, w) -> np.ndarray:
        """Floquet multipliers from the monodromy of the variational equations ``dx' = J(t) dx``
        along the HB orbit (its Fourier series evaluated at the collocation nodes), not from the
        Hill matrix: an nx x nx eigenproblem instead of nx (2H+1)."""
        co, wc = self._variational_point(w)
        return co.multipliers(wc)

    def _variational_point(self, w):
        """The variational collocation and the HB orbit w on its unknowns (the Fourier series
        evaluated at its mesh and stage points, the same period)."""
        co, Ek = self._variational_parts()
        wc = np.zeros(co.n + 1)
        wc[: co.n_states] = (Ek @ self.coefficients(w)).ravel()
        wc[-1] = w[-1]
        return co, wc

    @property
    def weights(self) -> np.ndarray:
        w = np.full(self.n + 1, 0.5)
        w[: self.nx] = 1.0
        w[-1] = 1.0
        return w

    def coefficients(self, w) -> np.ndarray:
        """Fourier coefficients (2H+1, nx): rows c0, a1, b1, ..."""
        return np.asarray(w[: self.n]).reshape(2 * self.H + 1, self.nx)

    def harmonic_maps(self):
        nx = self.nx
        Cc = np.zeros((nx, self.n))
        Cs = np.zeros((nx, self.n))
        for j in range(nx):
            Cc[j, nx + j] = 1.0
            Cs[j, 2 * nx + j] = 1.0
        return Cc, Cs

    def hill_matrix(self, w) -> np.ndarray:
        """Hill matrix ``-dR/du`` (its eigenvalues are the Floquet exponents modulo i w)."""
        self.build()
        fast_ju, (rows, cols), _ = self._hill_parts()
        (Jnz,) = fast_ju(w, self.p_base, self.aux(w))
        Hm = np.zeros((self.n, self.n))
        Hm[rows, cols] = -Jnz
        return Hm

    def multipliers(self, w) -> np.ndarray:
        """Floquet multipliers: Hill's method, or the variational monodromy (``options.stability``)."""
        self.build()
        if self.variational:
            return self.variational_multipliers(w)
        return hill_multipliers(self.hill_matrix(w), self.period(w), self.nx, self.hill_blocks)

    def samples(self, w, fine: bool = False):
        m = max(8 * self.H, 64) if fine else self.M
        T = self.period(w)
        if m not in self._synth:
            self._synth[m] = fourier_matrices(self.H, m)[0]
        E = self._synth[m]
        X = E @ self.coefficients(w)
        t = np.arange(m + 1) / m * T
        return t, np.vstack([X, X[:1]])

    def amplitudes_many(self, ws):
        """First-harmonic amplitudes and peak-to-peak of many solutions (rows of ws), vectorised."""

        ws = np.atleast_2d(np.asarray(ws, dtype=float))
        nx = self.nx
        Cf = ws[:, : self.n].reshape(len(ws), 2 * self.H + 1, nx)
        a1 = np.hypot(Cf[:, 1], Cf[:, 2])
        m = max(8 * self.H, 64)
        if m not in self._synth:
            self._synth[m] = fourier_matrices(self.H, m)[0]
        X = np.matmul(self._synth[m], Cf)
        return a1, _peak_to_peak(np.concatenate([X, X[:, :1]], axis=1))

    def error_estimates(self, w) -> dict[str, float]:
        """Time-domain residual at 4x oversampling (relative to max |x'|) and highest-harmonic decay."""
        self.build()
        m = 4 * self.M
        T = self.period(w)
        E, _, Dm = fourier_matrices(self.H, m)
        Cf = self.coefficients(w)
        X = E @ Cf
        Xd = (2 * np.pi / T) * E @ (Dm @ Cf)
        p = self.full_params(w)
        F = np.asarray(self.problem.rhs.map(m)(np.arange(m) / m * T, X.T, np.tile(p[:, None], (1, m)))).T
        res = float(np.max(np.abs(Xd - F)) / (np.max(np.abs(Xd)) + 1e-300))
        amp = np.hypot(Cf[1::2], Cf[2::2])  # (H, nx)
        decay = float(np.max(amp[-1]) / (np.max(amp) + 1e-300))
        return {"residual": res, "harmonic_decay": decay}

    def error_estimate(self, w) -> float:
        e = self.error_estimates(w)
        return max(e["residual"], e["harmonic_decay"])

    def error_estimates_many(self, ws) -> np.ndarray:
        """:meth:`error_estimate` (truncation: residual at 4x oversampling, highest-harmonic decay) of
        many solutions (rows of ws), in one vectorised CasADi call."""
        ws = np.atleast_2d(np.asarray(ws, dtype=float))
        P, nx, K = len(ws), self.nx, 2 * self.H + 1
        m = 4 * self.M
        E, _, Dm = fourier_matrices(self.H, m)
        Cf = ws[:, : self.n].reshape(P, K, nx)
        T = np.array([self.period(w) for w in ws])
        X = np.matmul(E, Cf)  # (P, m, nx)
        Xd = (2 * np.pi / T)[:, None, None] * np.matmul(E @ Dm, Cf)
        pm = np.repeat(np.array([self.full_params(w) for w in ws]), m, axis=0)
        ts = ((np.arange(m) / m)[None, :] * T[:, None]).ravel()
        F = self.rhs_many(ts, X.reshape(-1, nx), pm).reshape(P, m, nx)
        res = np.max(np.abs(Xd - F), axis=(1, 2)) / (np.max(np.abs(Xd), axis=(1, 2)) + 1e-300)
        amp = np.hypot(Cf[:, 1::2], Cf[:, 2::2])  # (P, H, nx)
        decay = np.max(amp[:, -1], axis=1) / (np.max(amp, axis=(1, 2)) + 1e-300)
        out = np.maximum(res, decay)
        return np.where(np.isfinite(out), out, np.inf)

    def refined(self):
        """The same problem with twice the harmonics (default AFT samples), built once (cached)."""

        H2 = 2 * self.H
        opts = replace(self.options, harmonics=H2, samples=None, max_harmonics=max(self.options.max_harmonics, H2))
        return make_discretization(self.problem, self.parameter, params=dict(zip(self.problem.param_names, self.p_base)),
                                   method="harmonic_balance", harmonic_balance=opts)

    def transfer(self, w, other) -> np.ndarray:
        """w with the harmonics above H set to zero (exact: the same Fourier series)."""
        out = np.zeros(other.n + 1)
        k = min(self.n, other.n)
        out[:k] = w[:k]
        out[-1] = w[-1]
        return out

    def initial_guess(self, lam: float, orbit_samples=None) -> np.ndarray:
        """Unknown vector at parameter ``lam``: zeros, or the Fourier coefficients of ``orbit_samples = (tau, X)`` (tau in [0, 1))."""
        w = np.zeros(self.n + 1)
        w[-1] = lam
        if orbit_samples is not None:
            tau, X = orbit_samples
            th = np.arange(self.M) / self.M
            Xi = np.column_stack([np.interp(th, tau, X[:, j], period=1.0) for j in range(self.nx)])
            w[: self.n] = (self.P @ Xi).ravel()
        return w


def refine_harmonics(problem, *, params=None, options: HarmonicBalanceOptions | None = None,
                     tolerance: float | None = None, growth: float = 1.5):
    """Solve one orbit by HB, increasing H until the error estimate is below ``tolerance``.

    Returns
    -------
    (PeriodicOrbit, list of (H, error estimate))
        The orbit at the final H and the refinement history.
    """

    o = options or HarmonicBalanceOptions()
    tol = tolerance if tolerance is not None else o.error_tolerance
    history = []
    H = o.harmonics
    guess = None
    lam = problem.param_vector(params)[problem.index(problem.frequency)]
    while True:
        oH = replace(o, harmonics=H, samples=None)
        disc = HarmonicBalanceDiscretization(problem, problem.frequency, params=params, options=oH).build()
        w0 = disc.initial_guess(lam, guess)
        w, _ = disc.solve_fixed(w0)
        err = disc.error_estimate(w)
        history.append((H, err))
        orbit = disc.orbit(w)
        if err <= tol:
            return orbit, history
        if H >= o.max_harmonics:
            raise ConvergenceError(
                f"harmonic balance: error estimate {err:.2e} > {tol:.1e} at H = {H} = max_harmonics",
                reason="no convergence", residual=err, partial=(orbit, history),
                hint="raise HarmonicBalanceOptions.max_harmonics or use collocation")
        guess = (orbit.t / orbit.period, orbit.x)
        H = min(o.max_harmonics, max(H + 1, int(np.ceil(H * growth))))
