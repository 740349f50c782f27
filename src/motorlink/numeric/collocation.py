"""Orthogonal collocation of periodic orbits, with Floquet multipliers by condensation.

The period is scaled to ``tau in [0, 1]`` (``x' = T f``), cut into N intervals; on each the state
is a polynomial of degree d through the mesh value and d collocation points (Gauss-Legendre or
Radau IIA).  Unknowns per interval: ``x_i, X_i1..X_id``; equations: collocation
``sum_k C_kj X_ik = h T f(t_ij, X_ij)`` and continuity ``x_{i+1} = sum_k D_k X_ik`` with
``x_N = x_0`` (periodicity).  Autonomous problems add the period (limit cycles) or the unfolding
parameter mu of ``x' = T (f + mu g)`` (backbones of conservative systems) and an integral phase
condition.  Condensing the interval unknowns gives each interval's transfer matrix; their product
is the monodromy matrix, whose eigenvalues are the Floquet multipliers.
"""
from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np
import scipy.sparse as sps

from motorlink.errors import DesignError
from motorlink.numeric.base import Discretization, FastFunction, _peak_to_peak
from motorlink.numeric.floquet import eigenvalues_sorted
from motorlink.numeric.levels import (
    LevelProjection,
    batched_block_tridiagonal_solve,
    state_levels,
)
from motorlink.numeric.options import CollocationOptions
from motorlink.numeric.solvers import make_discretization

__all__ = ["CollocationDiscretization", "collocation_coefficients"]


def collocation_coefficients(degree: int, scheme: str = "legendre"):
    """Nodes ``tau`` (d+1, with 0 first), derivative matrix C, continuity D and quadrature B.

    ``C[k, j] = L_k'(tau_j)``, ``D[k] = L_k(1)``, ``B[j] = int_0^1 l_j`` over the d collocation nodes.
    """
    tau = np.append(0.0, ca.collocation_points(degree, scheme))
    d = degree
    C = np.zeros((d + 1, d + 1))
    D = np.zeros(d + 1)
    for k in range(d + 1):
        others = np.delete(tau, k)
        poly = np.poly1d(np.poly(others)) / np.prod(tau[k] - others)
        D[k] = poly(1.0)
        dp = np.polyder(poly)
        C[k] = dp(tau)
    B = np.zeros(d)
    nodes = tau[1:]
    for j in range(d):
        others = np.delete(nodes, j)
        poly = np.poly1d(np.poly(others)) / np.prod(nodes[j] - others) if d > 1 else np.poly1d([1.0])
        B[j] = np.polyint(poly)(1.0)
    return tau, C, D, B


def _lagrange(nodes: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lagrange basis of ``nodes`` and its derivative at the points s: two arrays (len(s), len(nodes))."""
    s = np.asarray(s, dtype=float)
    k = len(nodes)
    L = np.ones((s.size, k))
    dL = np.zeros((s.size, k))
    for j in range(k):
        others = np.delete(nodes, j)
        den = np.prod(nodes[j] - others)
        fac = s[:, None] - others[None, :]
        L[:, j] = np.prod(fac, axis=1) / den
        for m in range(k - 1):
            dL[:, j] += np.prod(np.delete(fac, m, axis=1), axis=1) / den
    return L, dL


class CollocationDiscretization(Discretization):
    """Collocation of a :class:`PeriodicProblem` (see module docstring).

    Parameters
    ----------
    problem : PeriodicProblem
    parameter : str or None
        Continuation parameter; None for a backbone (autonomous, lam = period T).
    params : Mapping[str, float], optional
    options : CollocationOptions, optional
    fine : int
        Samples per interval for output and peak-to-peak.
    """

    method = "collocation"

    def __init__(self, problem, parameter, params=None, options: CollocationOptions | None = None,
                 fine: int = 12) -> None:
        super().__init__(problem, parameter, params)
        self.options = options or CollocationOptions()
        N, d, nx = self.options.intervals, self.options.degree, problem.nx
        self.N, self.d = N, d
        self.tau, self.C, self.D, self.B = collocation_coefficients(d, self.options.scheme)
        self.n_states = N * (d + 1) * nx
        if problem.autonomous:
            if parameter is None and problem.unfolding is None:
                raise DesignError(
                    "a backbone (parameter=None) of an autonomous problem needs problem.unfolding")
            self.mode = "backbone" if parameter is None else "limit_cycle"
            self.n = self.n_states + 1
            self.aux_size = nx * N * d
        else:
            if parameter is None:
                raise DesignError("a forced problem needs a continuation parameter name")
            self.mode = "forced"
            self.n = self.n_states
        self.fine = int(fine)
        h = 1.0 / N
        self.t_stage = np.array([(i + self.tau[j]) * h for i in range(N) for j in range(1, d + 1)])
        self.stage_cols = np.array([i * (d + 1) + j for i in range(N) for j in range(1, d + 1)])
        self.mesh_cols = np.arange(N) * (d + 1)
        # derivative (wrt tau) at stages and continuity as sparse linear maps on U (nx x N(d+1))
        self.Dstage = np.kron(np.eye(N), self.C[:, 1:]) * N  # (N(d+1)) x (N d): dU/dtau at stages
        self.Dend = np.kron(np.eye(N), self.D.reshape(-1, 1))  # (N(d+1)) x N: end values
        fine_tau = np.linspace(0.0, 1.0, self.fine, endpoint=False)
        L = np.zeros((self.fine, d + 1))
        for k in range(d + 1):
            others = np.delete(self.tau, k)
            L[:, k] = np.prod((fine_tau[:, None] - others) / (self.tau[k] - others), axis=1)
        self.L_fine = L
        # dense interpolation matrix: fine samples (N*fine) from the unknown points (N(d+1))
        self.L_big = np.kron(np.eye(N), L)
        # quadrature weights of the stages over [0, 1]
        self.w_stage = np.tile(self.B, N) * h
        cs = np.cos(2 * np.pi * self.t_stage) * self.w_stage * 2
        sn = np.sin(2 * np.pi * self.t_stage) * self.w_stage * 2
        Cc = np.zeros((nx, self.n))
        Cs = np.zeros((nx, self.n))
        for s, col in enumerate(self.stage_cols):
            for k in range(nx):
                Cc[k, col * nx + k] = cs[s]
                Cs[k, col * nx + k] = sn[s]
        self._Cc, self._Cs = Cc, Cs

    # --------------------------------------------------------------- residual
    def _period_sym(self, u, lam, p):
        if self.mode == "forced":
            om = p[self.problem.index(self.problem.frequency)]
            return 2 * np.pi * self.problem.subharmonic / om, 0
        if self.mode == "backbone":
            return lam, u[-1]
        return u[-1], 0

    def _residual(self, u, lam, p, aux):
        nx, N, d = self.nx, self.N, self.d
        U = ca.reshape(u[: self.n_states], nx, N * (d + 1))
        T, mu = self._period_sym(u, lam, p)
        Xs = U[:, list(self.stage_cols)]
        dX = ca.mtimes(U, ca.sparsify(ca.DM(self.Dstage)))
        fm = self.problem.rhs.map(N * d)
        ts = ca.DM(self.t_stage).T * T
        F = fm(ts, Xs, ca.repmat(p, 1, N * d))
        if self.mode == "backbone":
            F = F + mu * self.problem.unfolding.map(N * d)(Xs)
        Rc = dX - T * F
        ends = ca.mtimes(U, ca.sparsify(ca.DM(self.Dend)))
        nxt = U[:, [int(c) for c in np.roll(self.mesh_cols, -1)]]
        Rp = ends - nxt
        parts = [ca.vec(Rc), ca.vec(Rp)]
        if self.mode != "forced":
            ref = ca.reshape(aux, nx, N * d)
            wq = ca.DM(self.w_stage).T
            parts.append(ca.sum2(ca.sum1(Xs * ref) * wq))
        return ca.vertcat(*parts)

    def _build_extra(self) -> None:
        self._build_monodromy()
        nx = self.nx
        solver = self.options.linear_solver
        if self.mode == "forced" and solver in ("auto", "levels"):
            self._init_levels(self._f_sym[0], self._f_sym[1], force=solver == "levels",
                              cost_ratio=self._level_cost_ratio)
        self.condensed = self.mode == "forced" and self.levels is None and (
            solver == "condensed" or (solver == "auto" and nx >= 8))
        if self.condensed:
            jf, d = self._jf, self.d
            w = ca.SX.sym("w", self.n + 1)
            pp = ca.SX.sym("p", self.p_base.size)
            lam = w[self.n]
            psub = self._params_sym(lam, pp)
            R = self._residual(w[: self.n], lam, psub, ca.SX.sym("aux", 0))
            U = ca.reshape(w[: self.n_states], nx, self.N * (d + 1))
            Tt, _ = self._period_sym(w[: self.n], lam, psub)
            Xs = U[:, list(self.stage_cols)]
            Jst = jf.map(self.N * d)(ca.DM(self.t_stage).T * Tt, Xs, ca.repmat(psub, 1, self.N * d), 0)
            dRdl = ca.densify(ca.jacobian(R, lam))
            self._blocks = FastFunction(ca.Function("blocks", [w, pp], [R, ca.densify(Jst), dRdl]))
            self._Cn = np.kron(self.C[1:, 1:].T, np.eye(nx)) * self.N  # dRc/dX without the f part
            self._Bn = np.kron(self.C[0, 1:].reshape(-1, 1), np.eye(nx)) * self.N  # dRc/dx_i
            self._last = None

    def _build_monodromy(self) -> None:
        """What :meth:`monodromy` needs (stage Jacobians, the interval matrices' constant parts, the
        state levels and their transfer maps), built once; also alone, without the Newton
        Functions of :meth:`build`, for a collocation used only for its monodromy (the variational
        equations over a harmonic-balance orbit: the full build of a 112-interval collocation of 24
        states spent 14 s on the Jacobian of a residual that is never solved)."""
        if getattr(self, "_monodromy_built", False):
            return
        S = ca.SX
        x = S.sym("x", self.nx)
        t = S.sym("t")
        p = S.sym("p", self.p_base.size)
        mu = S.sym("mu")
        f = self.problem.rhs(t, x, p)
        if self.problem.unfolding is not None:
            f = f + mu * self.problem.unfolding(x)
        jf = ca.Function("jf", [t, x, p, mu], [ca.densify(ca.jacobian(f, x))])
        self._jf, self._f_sym = jf, (f, x)
        self._stage_jac = FastFunction(jf.map("stage_jac", "serial", self.N * self.d, [2, 3], []))
        nx, d = self.nx, self.d
        self._A0 = np.kron(self.C[1:, 1:].T, np.eye(nx))
        r, c = [], []
        for j in range(d):
            for a in range(nx):
                for b in range(nx):
                    r.append(j * nx + a)
                    c.append(j * nx + b)
        self._bd_r, self._bd_c = np.array(r), np.array(c)
        B = np.zeros((d * nx, nx))
        for j in range(d):
            B[j * nx:(j + 1) * nx] = -self.C[0, j + 1] * np.eye(nx)
        self._Bc = B
        self._Dk = np.kron(self.D[1:].reshape(1, -1), np.eye(nx))
        # monodromy in one CasADi call (small systems): per-interval dense solves inside an MX graph
        self._mono = None
        if nx * d <= 64:
            wm = ca.MX.sym("w", self.n + 1)
            pm = ca.MX.sym("p", self.p_base.size)
            lam = wm[self.n]
            psub = self._params_sym(lam, pm)
            Um = ca.reshape(wm[: self.n_states], nx, self.N * (d + 1))
            Tm, mum = self._period_sym(wm[: self.n], lam, psub)
            Xsm = Um[:, list(self.stage_cols)]
            Jm = jf.map(self.N * d)(ca.DM(self.t_stage).T * Tm, Xsm, ca.repmat(psub, 1, self.N * d), mum)
            A0 = ca.DM(self._A0)
            Bc = ca.DM(self._Bc)
            Dk = ca.DM(self._Dk)
            Mo = ca.MX.eye(nx)
            for i in range(self.N):
                blocks = [Jm[:, (i * d + j) * nx:(i * d + j + 1) * nx] for j in range(d)]
                Ai = A0 - (Tm / self.N) * ca.diagcat(*blocks)
                Yi = ca.solve(Ai, Bc, "qr")
                Phi = self.D[0] * ca.MX.eye(nx) + ca.mtimes(Dk, Yi)
                Mo = ca.mtimes(Phi, Mo)
            self._mono = FastFunction(ca.Function("monodromy", [wm, pm], [Mo]))
        # state levels of the interval matrices (transfer matrices, monodromy) of sparse systems
        self._interval_levels = None
        # (also for "sparse": with the dense d nx blocks the monodromy dominated a sparse-LU branch)
        if nx >= 16 and self.options.linear_solver in ("auto", "levels", "sparse"):
            r, c = ca.jacobian(f, x).sparsity().get_triplet()
            lev = state_levels(sps.coo_matrix((np.ones(len(r)), (r, c)), shape=(nx, nx)))
            if np.bincount(lev).max() * 4 <= nx:
                self._interval_levels = [np.flatnonzero(lev == k) for k in range(lev.max() + 1)]
                self._init_level_index(ca.Function("jf_sparse", [t, x, p, mu], [ca.jacobian(f, x)]))
        self._monodromy_built = True

    def _level_cost_ratio(self, sizes: np.ndarray) -> float:
        """Flops of the level elimination over those of the condensation (per Newton step)."""
        nx, N, d = self.nx, self.N, self.d
        m = sizes * N * (d + 1)
        lev = float(np.sum(2 / 3 * m**3 + 2 * m**2 * (N * d * 2 + 3)))
        dn = d * nx
        cond = N * (2 / 3 * dn**3 + 2 * dn**2 * (nx + 3)) + 2 * N * nx**3
        return lev / cond

    # ------------------------------------------------------------- interface
    @property
    def weights(self) -> np.ndarray:
        w = np.full(self.n + 1, 1.0 / (self.N * (self.d + 1)))
        w[self.n_states:] = 1.0
        return w

    def _U(self, w):
        return np.asarray(w[: self.n_states]).reshape(self.N * (self.d + 1), self.nx).T

    def period(self, w) -> float:
        if self.mode == "forced":
            return self.problem.period(self.full_params(w))
        if self.mode == "backbone":
            return float(w[-1])
        return float(w[self.n_states])

    def aux(self, w) -> np.ndarray:
        if self.mode == "forced":
            return super().aux(w)
        U = self._U(w)
        return (U @ self.Dstage).T.ravel()

    def step(self, w, wp, tw, aux):
        """Bordered Newton iteration by condensation (forced problems, see CollocationOptions)."""
        if self.levels is not None:
            return self._level_step(w, wp, tw, aux)
        if not self.condensed:
            return super().step(w, wp, tw, aux)
        nx, N, d = self.nx, self.N, self.d
        R, Jnz, g = self._blocks(w, self.p_base)
        T = self.period(w)
        J = Jnz.reshape(N * d, nx, nx).transpose(0, 2, 1)  # J[s] = df/dx at stage s
        A = np.broadcast_to(self._Cn, (N, d * nx, d * nx)).copy()
        Jb = J.reshape(N, d, nx, nx)
        for j in range(d):
            A[:, j * nx:(j + 1) * nx, j * nx:(j + 1) * nx] -= T * Jb[:, j]
        nc = N * d * nx
        Rc = R[:nc].reshape(N, d * nx)
        Rp = R[nc:].reshape(N, nx)
        gc = g[:nc].reshape(N, d * nx)
        gp = g[nc:].reshape(N, nx)
        # columns: [Y (nx) | y for Newton | y for tangent (= 0) | z]
        rhs = np.concatenate([np.broadcast_to(-self._Bn, (N, d * nx, nx)), -Rc[:, :, None],
                              np.zeros((N, d * nx, 1)), -gc[:, :, None]], axis=2)
        try:
            S = np.linalg.solve(A, rhs)
        except np.linalg.LinAlgError:
            nan = np.full(self.n + 1, np.nan)
            return nan, nan, float(np.max(np.abs(R)))
        Y = S[:, :, :nx]
        Dk = self._Dk
        Phi = self.D[0] * np.eye(nx) + Dk @ Y
        b = Dk @ S[:, :, nx:nx + 2] + np.stack([Rp, np.zeros_like(Rp)], axis=2)  # (N, nx, 2)
        e = (Dk @ S[:, :, nx + 2:]).reshape(N, nx) + gp
        tvec = tw[: self.n_states].reshape(N, d + 1, nx)
        tx, tX = tvec[:, 0], tvec[:, 1:].reshape(N, d * nx)
        ci = tx + np.einsum("nab,na->nb", Y, tX)
        P = np.eye(nx)
        q = np.zeros((nx, 2))
        sv = np.zeros(nx)
        rowP = np.zeros(nx)
        rowq = np.zeros(2)
        rows = 0.0
        Ps, qs, ss = [], [], []
        for i in range(N):
            Ps.append(P); qs.append(q); ss.append(sv)
            rowP += ci[i] @ P
            rowq += ci[i] @ q
            rows += ci[i] @ sv
            P = Phi[i] @ P
            q = Phi[i] @ q + b[i]
            sv = Phi[i] @ sv + e[i]
        self._last = (w, P)
        rows += float(np.sum(tX * S[:, :, nx + 2])) + tw[-1]
        rowq += np.einsum("na,nac->c", tX, S[:, :, nx:nx + 2])
        rho = np.array([-float(np.dot(tw, w - wp)), 1.0]) - rowq
        K = np.zeros((nx + 1, nx + 1))
        K[:nx, :nx] = P - np.eye(nx)
        K[:nx, nx] = sv
        K[nx, :nx] = rowP
        K[nx, nx] = rows
        rhs2 = np.vstack([-q, rho])
        try:
            sol = np.linalg.solve(K, rhs2)  # (nx+1, 2)
        except np.linalg.LinAlgError:
            nan = np.full(self.n + 1, np.nan)
            return nan, nan, float(np.max(np.abs(R)))
        dx0, dl = sol[:nx], sol[nx]
        out = np.zeros((N, d + 1, nx, 2))
        for i in range(N):
            dxi = Ps[i] @ dx0 + qs[i] + np.outer(ss[i], dl)
            out[i, 0] = dxi
            dX = Y[i] @ dxi + S[i, :, nx:nx + 2] + np.outer(S[i, :, nx + 2], dl)
            out[i, 1:] = dX.reshape(d, nx, 2)
        flat = out.reshape(self.n_states, 2)
        dw = np.append(flat[:, 0], dl[0])
        tn = np.append(flat[:, 1], dl[1])
        self._last = (w + dw, P)
        return dw, tn, float(np.max(np.abs(R)))

    def solve_fixed(self, w0, *, tolerance: float = 1e-10, max_iterations: int = 30, aux=None):
        """Newton at fixed lam; by condensation or level elimination when one is used (the bordering
        row is e_lam)."""
        if not (self.condensed or self.levels is not None):
            return super().solve_fixed(w0, tolerance=tolerance, max_iterations=max_iterations, aux=aux)
        return self._solve_fixed_bordered(w0, tolerance, max_iterations)

    def point_multipliers(self, w):
        """Multipliers from the monodromy of the last condensed Newton iterate (error ~ last correction)."""
        if self.condensed and self._last is not None and self._last[0].shape == w.shape and np.array_equal(self._last[0], w):
            return eigenvalues_sorted(self._last[1])
        return self.multipliers(w)

    def transfer_matrices(self, w) -> tuple[np.ndarray, np.ndarray]:
        """Condensation of each interval: stage sensitivities Y_i (d nx x nx) and transfer Phi_i.

        Linearising the collocation equations of interval i, ``dX_i = Y_i dx_i`` and
        ``dx_{i+1} = Phi_i dx_i``; batched dense solves of size d nx.
        """
        self.build()
        nx, N, d = self.nx, self.N, self.d
        J, T = self._stage_jacobians(w)
        if self._interval_levels is not None:
            return self._transfer_levels(J.reshape(N, d, nx, nx).transpose(0, 1, 3, 2), T)
        return self._transfer_dense(J, T)

    def _stage_jacobians(self, w) -> tuple[np.ndarray, float]:
        """Dense ``df/dx`` at every stage (nx x (N d nx), column-major: entry (a, s nx + b) at index
        (s nx + b) nx + a) and the period."""
        T = self.period(w)
        mu = float(w[self.n_states]) if self.mode == "backbone" else 0.0
        Xs = self._U(w)[:, self.stage_cols]
        (J,) = self._stage_jac(self.t_stage * T, Xs.T.ravel(), self.full_params(w), mu)
        return J, T

    def _transfer_dense(self, J: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`transfer_matrices` by batched dense solves of the d nx interval matrices; ``J`` is
        the stage Jacobian output of ``_stage_jac`` (column-major blocks)."""
        nx, N, d = self.nx, self.N, self.d
        Jb = J.reshape(N * d, nx, nx).transpose(0, 2, 1).reshape(N, d * nx * nx)
        A = np.broadcast_to(self._A0, (N, d * nx, d * nx)).copy()
        A[:, self._bd_r, self._bd_c] -= (T / N) * Jb
        Y = np.linalg.solve(A, np.broadcast_to(self._Bc, (N, d * nx, nx)))
        Phi = self.D[0] * np.eye(nx) + self._Dk @ Y
        return Y, Phi

    def _transfer_levels(self, J: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`transfer_matrices` with each interval's collocation matrix ``A_i`` (d nx square)
        solved by block elimination over the state levels (:mod:`.levels`): in the order (level,
        stage, state) ``A_i`` is block tridiagonal with blocks of (states of the level) x d, all
        intervals at once.  ``J`` is (N, d, nx, nx), ``J[i, j] = df/dx`` at stage j of interval i.

        The levels are padded to the widest one with decoupled dummy states (zero Jacobian, zero
        right-hand side, so a zero solution), which lets every block be gathered in one indexing
        operation; the elimination itself is :func:`.levels.batched_block_tridiagonal_solve`."""
        nx, N, d = self.nx, self.N, self.d
        idx, prev, nxt = self._level_index
        L, m = idx.shape
        h = T / N
        Jp = np.zeros((N, d, nx + 1, nx + 1))
        Jp[:, :, :nx, :nx] = J
        jj = np.arange(d)

        def blocks(rows_, cols_):  # (N, L, d m, d m): -h J[rows, cols] on the stage diagonal
            G = Jp[:, :, rows_[:, :, None], cols_[:, None, :]]  # (N, d, L, m, m)
            B = np.zeros((N, L, d, m, d, m))
            B[:, :, jj, :, jj, :] = -h * G.transpose(1, 0, 2, 3, 4)
            return B.reshape(N, L, d * m, d * m)

        Dg = blocks(idx, idx) + self._level_A0
        Lg, Ug = blocks(idx, prev), blocks(idx, nxt)
        rhs = self._level_rhs  # (L, d m, nx), the same for every interval
        xs = batched_block_tridiagonal_solve([Dg[:, i] for i in range(L)], [Lg[:, i] for i in range(L)],
                                             [Ug[:, i] for i in range(L)],
                                             [np.broadcast_to(rhs[i], (N,) + rhs[i].shape) for i in range(L)])
        X = np.stack(xs, axis=1).reshape(N, L, d, m, nx)  # (interval, level, stage, state, column)
        Y = np.zeros((N, d, nx + 1, nx))
        Y[:, :, idx.ravel(), :] = X.transpose(0, 2, 1, 3, 4).reshape(N, d, L * m, nx)
        Y = Y[:, :, :nx, :]
        Phi = self.D[0] * np.eye(nx) + np.einsum("j,njab->nab", self.D[1:], Y)
        return Y.reshape(N, d * nx, nx), Phi

    def _init_level_index(self, jac_sparse: ca.Function) -> None:
        """Index arrays of :meth:`_transfer_levels`: the states of every level padded with the dummy
        state nx, those of the previous and the next level, and the constant blocks; and those of
        :meth:`_transfer_phi_levels` (:meth:`_init_phi_levels`) from ``jac_sparse``, ``df/dx`` with
        its sparsity (inputs t, x, p, mu)."""
        self._init_phi_levels(jac_sparse)
        nx, d = self.nx, self.d
        groups = self._interval_levels
        L, m = len(groups), max(g.size for g in groups)
        idx = np.full((L, m), nx)
        for i, g in enumerate(groups):
            idx[i, : g.size] = g
        dummy = np.full((1, m), nx)
        prev = np.vstack([dummy, idx[:-1]])
        nxt = np.vstack([idx[1:], dummy])
        Cs = self.C[1:, 1:].T  # A0 = kron(Cs, I): stage j of state a meets stage k of state a
        self._level_A0 = np.kron(Cs, np.eye(m))  # (d m, d m), also keeps the dummy states regular
        rhs = np.zeros((L, d, m, nx))
        for i, g in enumerate(groups):
            rhs[i, :, np.arange(g.size), g] = -self.C[0, 1:][None, :]
        self._level_rhs = rhs.reshape(L, d * m, nx)
        self._level_index = (idx, prev, nxt)

    def _init_phi_levels(self, jac_sparse: ca.Function) -> None:
        """Scatter maps of :meth:`_transfer_phi_levels`: where every structural nonzero of ``df/dx``
        goes, at every stage, in the diagonal blocks of the level-ordered interval matrix (all levels
        padded to m states, as in :meth:`_transfer_levels`) or in the nonzero columns of its
        coupling blocks (level l to l - 1 and l + 1, all rows of level l), which sit beside the
        right-hand side in the operands of :class:`.levels.LevelProjection` (one flat buffer)."""
        nx, N, d = self.nx, self.N, self.d
        groups = self._interval_levels
        L, m = len(groups), max(g.size for g in groups)
        k = d * m
        self._stage_jac_sparse = FastFunction(jac_sparse.map("stage_jac_sparse", "serial", N * d, [2, 3], []))
        r, c = (np.asarray(v) for v in jac_sparse.sparsity_out(0).get_triplet())
        K = r.size
        lev = np.zeros(nx, dtype=int)
        pos = np.zeros(nx, dtype=int)
        for i, g in enumerate(groups):
            lev[g], pos[g] = i, np.arange(g.size)
        lr, lc = lev[r], lev[c]
        j = np.repeat(np.arange(d), K)  # stage of each (stage, nonzero) value, in the solver's order
        src = np.arange(d * K)
        row, col = j * m + pos[np.tile(r, d)], j * m + pos[np.tile(c, d)]
        lr_, lc_ = np.tile(lr, d), np.tile(lc, d)
        on = lr_ == lc_
        self._phi_diag = (src[on], (lr_[on] * k + row[on]) * k + col[on])
        cols_of = {}
        for side, shift in (("lower", -1), ("upper", 1)):
            cols_of[side] = [np.unique(col[(lr_ == lv) & (lc_ == lv + shift)]) for lv in range(L)]
        self._phi_pos = np.concatenate([lv * m + np.arange(g.size) for lv, g in enumerate(groups)])[
            np.argsort(np.concatenate(groups))]  # padded position of every state
        self._phi_A0 = np.kron(self.C[1:, 1:].T, np.eye(m))
        rhs = -np.kron(self.C[0, 1:].reshape(-1, 1), np.eye(m))  # every level: (d m) x m
        proj = np.kron(self.D[1:].reshape(1, -1), np.eye(m))  # end values of the level's states
        solver = LevelProjection(L, k, cols_of["lower"], cols_of["upper"], rhs, proj)
        # operands W_l = [rhs | -lower block | -upper block] (k x width, row-major) in one flat buffer
        widths = np.array(solver.widths)
        offsets = np.concatenate([[0], np.cumsum(k * widths)])
        off_src, off_flat = [], []
        for side, shift in (("lower", -1), ("upper", 1)):
            for lv in range(L):
                if not 0 <= lv + shift < L:
                    continue
                sel = np.flatnonzero((lr_ == lv) & (lc_ == lv + shift))
                first = (solver.lower_slots if side == "lower" else solver.upper_slots)[lv].start
                off_src.append(src[sel])
                off_flat.append(offsets[lv] + row[sel] * widths[lv] + first
                                + np.searchsorted(cols_of[side][lv], col[sel]))
        self._phi_off = (np.concatenate(off_src), np.concatenate(off_flat), solver.operand_template(), offsets, widths)
        self._phi_solver = solver

    def _transfer_phi_levels(self, w, padded: bool = False) -> np.ndarray:
        """The transfer matrices ``Phi_i = D_0 I + D_k Y_i`` alone (N, nx, nx), for sparse systems;
        with ``padded`` in the level order of the padded states (N, L m, L m): the dummy states of
        the padding are decoupled from the others, so the states' block of a product of these is
        the product of the ``Phi_i``.

        The same level-ordered elimination of the interval matrices ``A_i Y_i = B`` as
        :meth:`_transfer_levels`, but (i) the stage Jacobians are evaluated on the nonzeros of
        ``df/dx`` only and scattered into the blocks, (ii) the right-hand side ``B`` (block diagonal
        over the levels) keeps its lower block-triangular fill in the forward sweep, and (iii) only the
        end values ``D_k Y_i`` and the rows the couplings read are carried through the back
        substitution (:class:`.levels.LevelProjection`): the stage values
        ``Y_i`` are never formed.  Equal to :meth:`transfer_matrices` up to rounding (test).
        """
        N = self.N
        T = self.period(w)
        mu = float(w[self.n_states]) if self.mode == "backbone" else 0.0
        U = self._U(w)
        (Jnz,) = self._stage_jac_sparse(self.t_stage * T, U[:, self.stage_cols].T.ravel(), self.full_params(w), mu)
        vals = (-T / N) * Jnz.reshape(N, -1)  # -h df/dx: (interval, stage x nonzero)
        L, k = len(self._interval_levels), self._phi_A0.shape[0]
        Dg = np.broadcast_to(self._phi_A0, (N, L, k, k)).copy()
        src, flat = self._phi_diag
        Dg.reshape(N, -1)[:, flat] += vals[:, src]
        src, flat, template, offsets, widths = self._phi_off
        buf = np.broadcast_to(template, (N, template.size)).copy()
        buf[:, flat] = -vals[:, src]  # the solver takes the coupling blocks negated
        E = self._phi_solver(Dg, [buf[:, offsets[lv]:offsets[lv + 1]].reshape(N, k, widths[lv]) for lv in range(L)])
        Phi = E.reshape(N, E.shape[1] * E.shape[2], -1)
        Phi[:, np.arange(Phi.shape[1]), np.arange(Phi.shape[1])] += self.D[0]
        if padded:
            return Phi
        pos = self._phi_pos
        return Phi[:, pos[:, None], pos[None, :]]

    def monodromy(self, w) -> np.ndarray:
        """Monodromy matrix: product of the interval transfer matrices (condensation; for sparse
        systems the transfer matrices alone by level elimination, :meth:`_transfer_phi_levels`, with
        the dense condensation as the fallback when a pivot block is singular or the result is not
        finite, counted in ``transfer_fallbacks``)."""
        self._build_monodromy()
        if self._mono is not None:
            (Mo,) = self._mono(w, self.p_base)
            return Mo.reshape(self.nx, self.nx).T.copy()
        Phi, pos = None, None
        if self._interval_levels is not None:
            try:
                Phi, pos = self._transfer_phi_levels(w, padded=True), self._phi_pos
            except np.linalg.LinAlgError:
                pass
            if Phi is None or not np.all(np.isfinite(Phi)):
                self.transfer_fallbacks = getattr(self, "transfer_fallbacks", 0) + 1
                Phi, pos = None, None
        if Phi is None:
            _, Phi = self._transfer_dense(*self._stage_jacobians(w))
        Mo = Phi[0]
        for P in Phi[1:]:
            Mo = P @ Mo
        return Mo if pos is None else Mo[pos[:, None], pos[None, :]]

    def multipliers(self, w) -> np.ndarray:
        return eigenvalues_sorted(self.monodromy(w))

    def harmonic_maps(self):
        return self._Cc, self._Cs

    def samples(self, w, fine: bool = False):
        U = self._U(w)
        T = self.period(w)
        nx, N, d = self.nx, self.N, self.d
        if not fine:
            t = np.append(self.t_stage, 1.0) * T
            X = np.vstack([U[:, self.stage_cols].T, U[:, 0]])
            return t, X
        Xf = self.L_big @ U.T
        t = np.arange(N * self.fine + 1) / (N * self.fine) * T
        return t, np.vstack([Xf, U[:, 0]])

    def amplitudes_many(self, ws):
        """First-harmonic amplitudes and peak-to-peak of many solutions (rows of ws), vectorised."""

        ws = np.atleast_2d(np.asarray(ws, dtype=float))
        u = ws[:, : self.n]
        a1 = np.hypot(u @ self._Cc.T, u @ self._Cs.T)
        P = len(ws)
        U = ws[:, : self.n_states].reshape(P, self.N, self.d + 1, self.nx)
        Xf = np.matmul(self.L_fine, U).reshape(P, self.N * self.fine, self.nx)  # block-diagonal L_big
        X = np.concatenate([Xf, U[:, 0, :1]], axis=1)
        return a1, _peak_to_peak(X)

    def _defect_maps(self):
        """Lagrange values and tau-derivatives at the defect points: the midpoints of the first and
        the last gap between the nodes ``0, c_1, .., c_d, 1`` of each interval (never a collocation
        node; two points per interval keep the estimate cheap next to the branch)."""
        if getattr(self, "_defect", None) is None:
            nodes = np.append(self.tau, 1.0)
            s = 0.5 * (nodes[:-1] + nodes[1:])
            s = np.unique(s[[0, -1]])
            self._defect = (s,) + _lagrange(self.tau, s)
        return self._defect

    def error_estimates_many(self, ws) -> np.ndarray:
        """Relative collocation defect of many solutions (rows of ws), one vectorised call.

        The collocation polynomial satisfies the ODE exactly at the collocation nodes only; between
        them its defect ``x_tau - T f(T tau, x)`` is O(h^d) (Ascher, Mattheij & Russell 1995,
        Sec. 5.6).  Returned: ``max |defect| / max(|x_tau|, |T f|)`` at the midpoints of the end gaps
        between the nodes of every interval (all states), per solution.  It is an indicator of mesh
        adequacy (it over-estimates the O(h^2d) mesh-point error), cheap enough for every point; the
        error of a branch is measured by the refined-mesh comparison
        (:func:`motorlink.numeric.base.refined_error`).
        """
        ws = np.atleast_2d(np.asarray(ws, dtype=float))
        P, N, d, nx = len(ws), self.N, self.d, self.nx
        s, L, dL = self._defect_maps()
        m = len(s)
        U = ws[:, : self.n_states].reshape(P, N, d + 1, nx)
        X = np.matmul(L, U)  # (P, N, m, nx)
        Xt = np.matmul(dL, U) * N  # d/dtau
        T = np.array([self.period(w) for w in ws])
        tau = ((np.arange(N)[:, None] + s[None, :]) / N).ravel()
        pm = np.repeat(np.array([self.full_params(w) for w in ws]), N * m, axis=0)
        mu = np.repeat(ws[:, self.n_states] if self.mode == "backbone" else np.zeros(P), N * m)
        f = self.rhs_many((tau[None, :] * T[:, None]).ravel(), X.reshape(-1, nx), pm).reshape(P, N, m, nx)
        if self.mode == "backbone":
            g = np.asarray(self.problem.unfolding.map(P * N * m)(X.reshape(-1, nx).T)).T.reshape(P, N, m, nx)
            f = f + mu.reshape(P, N, m, 1) * g
        f = f * T[:, None, None, None]
        defect = np.max(np.abs(Xt - f), axis=(1, 2, 3))
        scale = np.maximum(np.max(np.abs(Xt), axis=(1, 2, 3)), np.max(np.abs(f), axis=(1, 2, 3)))
        with np.errstate(invalid="ignore", divide="ignore"):
            out = np.where(scale > 0, defect / np.where(scale > 0, scale, 1.0), 0.0)
        return np.where(np.isfinite(out), out, np.inf)

    def refined(self):
        """The same problem on twice the intervals (same degree and scheme), built once (cached)."""

        opts = replace(self.options, intervals=2 * self.N)
        params = dict(zip(self.problem.param_names, self.p_base))
        if self.mode == "forced":
            return make_discretization(self.problem, self.parameter, params=params, collocation=opts)
        key = ("_refined", opts)
        if getattr(self, "_refined_disc", None) is None:
            self._refined_disc = CollocationDiscretization(self.problem, self.parameter, params, opts, self.fine).build()
        return self._refined_disc

    def evaluate(self, w, taus) -> np.ndarray:
        """The collocation polynomial of w at scaled times ``taus`` in [0, 1]: array (len, nx)."""
        taus = np.mod(np.asarray(taus, dtype=float), 1.0)
        i = np.minimum((taus * self.N).astype(int), self.N - 1)
        sl = taus * self.N - i
        U = np.asarray(w[: self.n_states]).reshape(self.N, self.d + 1, self.nx)
        L, _ = _lagrange(self.tau, sl)
        return np.einsum("pk,pkx->px", L, U[i])

    def transfer(self, w, other) -> np.ndarray:
        """w on the unknown points of another collocation (its polynomial evaluated there)."""
        taus, _ = other.shift_samples(np.zeros(other.n + 1))
        out = np.zeros(other.n + 1)
        out[: other.n_states] = self.evaluate(w, taus).ravel()
        out[other.n_states:] = w[self.n_states:]
        return out

    def error_estimate(self, w) -> float:
        """Relative collocation defect between the nodes (see :meth:`error_estimates_many`)."""
        return float(self.error_estimates_many(np.asarray(w)[None])[0])

    def derivative_jump(self, w) -> float:
        """Relative size of the jump of the derivative between intervals (mesh adequacy)."""
        U = self._U(w)
        N, d = self.N, self.d
        blocks = U.reshape(self.nx, N, d + 1)
        dC = [np.polyder(np.poly1d(np.poly(np.delete(self.tau, k))) / np.prod(self.tau[k] - np.delete(self.tau, k)))
              for k in range(d + 1)]
        d0 = np.array([dC[k](0.0) for k in range(d + 1)])
        d1 = np.array([dC[k](1.0) for k in range(d + 1)])
        left = np.einsum("k,xik->xi", d1, blocks)
        right = np.einsum("k,xik->xi", d0, np.roll(blocks, -1, axis=1))
        scale = np.max(np.abs(U @ self.Dstage)) / N + 1e-300
        return float(np.max(np.abs(left - right)) / scale)

    def initial_guess(self, lam: float, orbit_samples=None) -> np.ndarray:
        """Zero orbit (a Newton step from it is the linear response) or interpolated samples.

        ``orbit_samples`` = ``(tau, X)`` with tau in [0, 1] and X (len(tau), nx).
        """
        w = np.zeros(self.n + 1)
        w[-1] = lam
        if orbit_samples is not None:
            tau, X = orbit_samples
            taus = np.array([(i + self.tau[k]) / self.N for i in range(self.N) for k in range(self.d + 1)])
            Ui = np.column_stack([np.interp(taus, tau, X[:, j], period=1.0) for j in range(self.nx)])
            w[: self.n_states] = Ui.ravel()
        return w

    def shift_samples(self, w) -> tuple[np.ndarray, np.ndarray]:
        """``(tau, X)`` at all unknown points (for re-meshing and warm starts)."""
        taus = np.array([(i + self.tau[k]) / self.N for i in range(self.N) for k in range(self.d + 1)])
        return taus, self._U(w).T
