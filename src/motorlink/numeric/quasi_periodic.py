"""Multi-frequency harmonic balance: quasi-periodic responses to two incommensurate excitations.

The response is a function on the 2-torus, ``x(t) = X(Omega_0 t, Omega_1 t)``, expanded as
``X = c_00 + sum_k a_k cos(k . theta) + b_k sin(k . theta)`` over the multi-indices
``k = (k0, k1)`` with ``|k0| + |k1| <= H`` in a half plane (k0 > 0, or k0 = 0 and k1 > 0).  The
residual ``(Omega . grad_theta) X - f(theta, X, p)`` is evaluated on an M0 x M1 hypertime grid
(2D AFT) and projected.  :class:`TorusHarmonicBalance` holds that discretisation once: residual,
the exact Jacobian in the coefficients (built by 2-D FFT convolution of the state Jacobian, not by
dense products over the grid; constant blocks such as ``q' = v`` become diagonal and zero blocks
are skipped, so the matrix is assembled sparse where that pays) and the parameter derivative.
It is shared by the single solve (:func:`solve_quasi_periodic`), the continuation of tori
(:mod:`.qp_continuation`) and Hill's method on the 2-D basis (:mod:`.qp_stability`).

The problem needs the hypertime form ``torus_rhs`` (:meth:`PeriodicProblem.from_second_order` with
``torus=``, or :func:`motorlink.numeric.torus_problem.torus_problem_from_oscillator_file`).  For
commensurate frequencies use the common period with collocation or 1D harmonic balance instead.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
import scipy.linalg as sla
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from motorlink.errors import ConvergenceError, DesignError
from motorlink.numeric.base import FastFunction
from motorlink.numeric.qp_stability import torus_exponents
from motorlink.numeric.spectral_lines import combination_label

__all__ = ["QuasiPeriodicResponse", "TorusHarmonicBalance", "solve_quasi_periodic", "torus_indices",
           "synthesize", "DENSE_LIMIT"]

#: Systems up to this many unknowns are solved dense (LAPACK); larger ones by sparse LU (SuperLU).
DENSE_LIMIT = 1200


def torus_indices(H: int) -> np.ndarray:
    """Multi-indices (k0, k1), |k0| + |k1| <= H, one of each +-k pair, (0, 0) first."""
    out = [(0, 0)]
    for k0 in range(0, H + 1):
        for k1 in range(-H, H + 1):
            if abs(k0) + abs(k1) > H or (k0 == 0 and k1 <= 0):
                continue
            out.append((k0, k1))
    return np.array(out, dtype=int)


def _basis(indices, th0, th1):
    ph = np.outer(th0, indices[1:, 0]) + np.outer(th1, indices[1:, 1])
    n = th0.size
    return np.concatenate([np.ones((n, 1)), np.stack([np.cos(ph), np.sin(ph)], axis=2).reshape(n, -1)], axis=1)


def synthesize(indices: np.ndarray, coef: np.ndarray, shape: tuple[int, int], shift: float = 0.0) -> np.ndarray:
    """Values (N0 N1, nx) of the torus expansion on the grid ``theta_j = 2 pi (n_j + shift) / N_j``.

    By one inverse 2-D FFT (the trigonometric polynomial is exact on any grid with N_j > 2H): no
    dense basis matrix.  ``coef`` is (2 len(indices) - 1, nx) as in :class:`QuasiPeriodicResponse`.
    """
    N0, N1 = map(int, shape)
    H = int(np.max(np.abs(indices).sum(axis=1)))
    if min(N0, N1) <= 2 * H:
        raise DesignError(f"synthesize: grid {shape!r} too coarse for H = {H}; need each > {2 * H}")
    nx = coef.shape[1]
    k = indices[1:]
    Z = np.zeros((N0, N1, nx), dtype=complex)
    Z[0, 0] = coef[0]
    half = 0.5 * (coef[1::2] - 1j * coef[2::2])  # weight of e^{+i k theta}
    if shift:
        half = half * np.exp(2j * np.pi * shift * (k[:, 0] / N0 + k[:, 1] / N1))[:, None]
    Z[k[:, 0] % N0, k[:, 1] % N1] += half
    Z[(-k[:, 0]) % N0, (-k[:, 1]) % N1] += np.conj(half)
    return (np.fft.ifft2(Z, axes=(0, 1)).real * (N0 * N1)).reshape(N0 * N1, nx)


class TorusHarmonicBalance:
    """The 2-D harmonic-balance system ``R(c, p) = D(Omega) c - P f(theta, E c, p) = 0`` of a torus.

    Parameters
    ----------
    problem : PeriodicProblem
        With ``torus_rhs`` and ``torus_frequencies``.
    harmonics : int
        H of the diamond truncation ``|k0| + |k1| <= H``.
    samples : (int, int), optional
        Hypertime grid M0 x M1; default ``(4H + 4, 4H + 4)`` (no aliasing of cubic terms).

    Notes
    -----
    Unknowns are ``c`` of shape (K, nx), K = 2 len(indices) - 1 rows ``c_00, a_k1, b_k1, ...``,
    flattened row-major (``c.ravel()``).  The Jacobian block of states (a, b) is
    ``-P diag(df_a/dx_b) E``; with ``j^_m`` the 2-D DFT of ``df_a/dx_b`` on the grid it is the
    convolution ``j^_(k-l) +- j^_(k+l)`` (indices modulo the grid, so it equals the discrete
    product exactly, aliasing included).
    """

    def __init__(self, problem, harmonics: int = 5, samples: tuple[int, int] | None = None) -> None:
        if getattr(problem, "torus_rhs", None) is None:
            raise DesignError("quasi-periodic harmonic balance needs problem.torus_rhs "
                              "(from_second_order(..., torus=(W0, W1)) or torus_problem_from_oscillator_file)")
        if not (isinstance(harmonics, (int, np.integer)) and not isinstance(harmonics, bool) and harmonics >= 1):
            raise DesignError(f"harmonics = {harmonics!r}: must be an integer >= 1")
        H = int(harmonics)
        if samples is not None:
            if len(samples) != 2 or not all(isinstance(m, (int, np.integer)) for m in samples) or min(samples) <= 2 * H:
                raise DesignError(f"samples = {samples!r}: need two integers, each > 2H = {2 * H}")
        self.problem = problem
        self.H = H
        self.nx = int(problem.nx)
        self.idx = torus_indices(H)
        self.nk = len(self.idx)
        self.K = 2 * self.nk - 1
        self.n = self.K * self.nx
        self.freq_index = [problem.index(nm) for nm in problem.torus_frequencies]
        M0, M1 = samples or (4 * H + 4, 4 * H + 4)
        self.M0, self.M1 = int(M0), int(M1)
        g0, g1 = np.meshgrid(2 * np.pi * np.arange(M0) / M0, 2 * np.pi * np.arange(M1) / M1, indexing="ij")
        self.grid = np.vstack([g0.ravel(), g1.ravel()])
        self.M = self.grid.shape[1]
        self.E = _basis(self.idx, self.grid[0], self.grid[1])  # (M, K)
        scale = np.full(self.K, 2.0 / self.M)
        scale[0] = 1.0 / self.M
        self.P = self.E.T * scale[:, None]  # exact projection: the basis is orthogonal on the grid
        # integer wave vector of each coefficient row (for D and dD/dOmega)
        self.kvec = np.zeros((self.K, 2))
        self.kvec[1::2] = self.idx[1:]
        self.kvec[2::2] = self.idx[1:]
        # convolution gather indices (flat, on the M0 x M1 grid) of k - l and k + l
        k0, k1 = self.idx[:, 0], self.idx[:, 1]
        self._dif = ((k0[:, None] - k0[None, :]) % M0) * M1 + (k1[:, None] - k1[None, :]) % M1
        self._sum = ((k0[:, None] + k0[None, :]) % M0) * M1 + (k1[:, None] + k1[None, :]) % M1
        npar = len(problem.param_names)
        x = ca.SX.sym("x", self.nx)
        th = ca.SX.sym("th", 2)
        p = ca.SX.sym("p", npar)
        fx = problem.torus_rhs(th, x, p)
        jx = ca.jacobian(fx, x)
        jp = ca.jacobian(fx, p)
        # grid evaluations: one mapped call each, through preallocated buffers (FastFunction)
        self._f = ca.Function("f", [th, x, p], [fx]).map("fm", "serial", self.M, [2], [])
        self._fj = ca.Function("fj", [th, x, p], [fx, ca.densify(jx)]).map("fjm", "serial", self.M, [2], [])
        self._fp = ca.Function("fp", [th, x, p], [ca.densify(jp)]).map("fpm", "serial", self.M, [2], [])
        self._fx_sx = (th, x, p, fx)
        sp_jx = jx.sparsity()
        self.structure = np.zeros((self.nx, self.nx), dtype=bool)  # structurally non-zero blocks
        for r, cidx in zip(*sp_jx.get_triplet()):
            self.structure[r, cidx] = True
        self._fast_f = FastFunction(self._f)
        self._fast_fj = FastFunction(self._fj)
        self._grid_f = self.grid.ravel(order="F")
        self._fine = None
        self._jp_depends = np.array([ca.depends_on(fx, p[i]) for i in range(npar)], dtype=bool)

    # ------------------------------------------------------------------ helpers
    def rhs_on_grid(self, X: np.ndarray, pv: np.ndarray) -> np.ndarray:
        """f on the grid, (M, nx), for states X (M, nx)."""
        (F,) = self._fast_f(self._grid_f, X.ravel(), pv)
        return F.reshape(self.M, self.nx).copy()

    def rhs_and_jacobian_on_grid(self, X: np.ndarray, pv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """f (M, nx) and df/dx as (a, grid, b) = (nx, M, nx) for states X (M, nx)."""
        F, J = self._fast_fj(self._grid_f, X.ravel(), pv)
        return F.reshape(self.M, self.nx).copy(), J.reshape(self.M, self.nx, self.nx).transpose(2, 0, 1).copy()

    def frequencies(self, pv: np.ndarray) -> np.ndarray:
        """``(Omega_0, Omega_1)`` from a parameter vector."""
        return np.array([pv[i] for i in self.freq_index], dtype=float)

    def derivative_matrix(self, Om) -> np.ndarray:
        """``D`` (K x K): d/dt on the coefficients for the frequencies ``Om``."""
        fk = self.idx[1:] @ np.asarray(Om, dtype=float)
        D = np.zeros((self.K, self.K))
        r = np.arange(len(fk))
        D[2 * r + 1, 2 * r + 2] = fk  # d/dt (b sin) -> cos coefficient fk b
        D[2 * r + 2, 2 * r + 1] = -fk
        return D

    def states(self, c: np.ndarray) -> np.ndarray:
        """State samples X (M, nx) on the grid."""
        return self.E @ c.reshape(self.K, self.nx)

    def residual(self, c: np.ndarray, pv: np.ndarray) -> np.ndarray:
        """R (K nx,) at coefficients c and parameters pv."""
        C = c.reshape(self.K, self.nx)
        F = self.rhs_on_grid(self.E @ C, pv)
        return (self.derivative_matrix(self.frequencies(pv)) @ C - self.P @ F).ravel()

    def _conv_block(self, col: np.ndarray) -> np.ndarray:
        """``P diag(col) E`` (K x K) of a grid function col, by 2-D FFT convolution."""
        jh = (np.fft.fft2(col.reshape(self.M0, self.M1)) / self.M).ravel()
        A = jh[self._dif]
        B = jh[self._sum]
        S, Dd = A + B, A - B
        K = self.K
        out = np.empty((K, K))
        # columns: 0 (constant), then cos l, sin l for l >= 1; rows likewise
        cc, sc, cs, ss = S.real, -S.imag, Dd.imag, Dd.real
        out[0, 0] = 0.5 * cc[0, 0]
        out[0, 1::2] = 0.5 * cc[0, 1:]
        out[0, 2::2] = 0.5 * cs[0, 1:]
        out[1::2, 0] = cc[1:, 0]
        out[2::2, 0] = sc[1:, 0]
        out[1::2, 1::2] = cc[1:, 1:]
        out[1::2, 2::2] = cs[1:, 1:]
        out[2::2, 1::2] = sc[1:, 1:]
        out[2::2, 2::2] = ss[1:, 1:]
        return out

    def jacobian(self, c: np.ndarray | None, pv: np.ndarray, *, sparse: bool | None = None,
                 states: np.ndarray | None = None):
        """``(R, dR/dc)``; dR/dc dense (ndarray) or ``scipy.sparse.csc_matrix`` when ``sparse``.

        ``sparse=None`` picks sparse above :data:`DENSE_LIMIT` unknowns.  With ``states`` (M, nx) on
        this grid the Jacobian is taken along those states (e.g. a torus computed with more
        harmonics: the Hill matrix of a smaller basis) and R is None.
        """
        K, nx = self.K, self.nx
        X = states if states is not None else self.E @ c.reshape(K, nx)
        F, J = self.rhs_and_jacobian_on_grid(X, pv)  # J: (a, grid, b)
        D = self.derivative_matrix(self.frequencies(pv))
        R = None if states is not None else (D @ c.reshape(K, nx) - self.P @ F).ravel()
        if sparse is None:
            sparse = self.n > DENSE_LIMIT
        blocks: list[list[Any]] = [[None] * nx for _ in range(nx)]
        Dsp = sps.csr_matrix(D)
        for a in range(nx):
            for b in range(nx):
                col = J[a, :, b]
                blk = None
                if self.structure[a, b] and np.any(col):
                    if np.all(col == col[0]):  # constant on the torus: diagonal (orthogonal basis)
                        blk = sps.diags(np.full(K, -col[0]), format="csr") if sparse else -col[0] * np.eye(K)
                    else:
                        blk = -self._conv_block(col)
                if a == b:
                    if blk is None:
                        blk = Dsp if sparse else D
                    elif isinstance(blk, np.ndarray):
                        blk = blk + D
                    else:
                        blk = blk + Dsp
                blocks[a][b] = blk
        if sparse:
            Jm = sps.bmat([[(sps.csr_matrix(bk) if isinstance(bk, np.ndarray) else bk) for bk in row]
                           for row in blocks], format="csr")
            # bmat orders unknowns state-major; permute to the coefficient-major order c.ravel()
            perm = (np.arange(nx)[None, :] * K + np.arange(K)[:, None]).ravel()
            Jm = Jm[perm][:, perm].tocsc()
            return R, Jm
        Jm = np.zeros((K, nx, K, nx))
        for a in range(nx):
            for b in range(nx):
                if blocks[a][b] is not None:
                    Jm[:, a, :, b] = blocks[a][b]
        return R, Jm.reshape(self.n, self.n)

    def parameter_derivative(self, c: np.ndarray, pv: np.ndarray, j: int) -> np.ndarray:
        """``dR/dp_j`` (K nx,): explicit dependence of f, and of D when p_j is a torus frequency."""
        C = c.reshape(self.K, self.nx)
        out = np.zeros((self.K, self.nx))
        if j in self.freq_index:
            e = np.zeros(2)
            e[self.freq_index.index(j)] = 1.0
            out += self.derivative_matrix(e) @ C
        if self._jp_depends[j]:
            Fp = np.asarray(self._fp(self.grid, (self.E @ C).T, pv)).reshape(self.nx, self.M, -1)[:, :, j].T
            out -= self.P @ Fp
        return out.ravel()

    def solve(self, c0: np.ndarray | None, pv: np.ndarray, *, tolerance: float = 1e-10,
              max_iterations: int = 30) -> tuple[np.ndarray, int]:
        """Newton at fixed parameters from c0 (default zero). Returns ``(c, iterations)``."""
        c = np.zeros(self.n) if c0 is None else np.array(c0, dtype=float).ravel()
        R = np.zeros(1)
        for it in range(1, max_iterations + 1):
            R, Jm = self.jacobian(c, pv)
            dc = solve_linear(Jm, -R)
            if dc is None or not np.all(np.isfinite(dc)):
                raise ConvergenceError("quasi-periodic HB: singular Jacobian", reason="singular Jacobian",
                                       residual=float(np.max(np.abs(R))),
                                       hint="the torus may be at a fold; change the parameter slightly or continue")
            c = c + dc
            if np.max(np.abs(dc)) < tolerance * (1 + np.max(np.abs(c))):
                return c, it
        raise ConvergenceError(f"quasi-periodic HB did not converge in {max_iterations} iterations",
                               reason="no convergence", residual=float(np.max(np.abs(R))),
                               hint="possible reasons: poor initial guess (start where the response is small and "
                                    "continue), too few harmonics")

    def error_estimate(self, c: np.ndarray, pv: np.ndarray) -> float:
        """Residual ``max |X' - f|`` on a 2x finer staggered grid, relative to ``max |X'|``."""
        coef = c.reshape(self.K, self.nx)
        shape = (2 * self.M0, 2 * self.M1)
        if self._fine is None:
            f0, f1 = np.meshgrid(2 * np.pi * (np.arange(shape[0]) + 0.5) / shape[0],
                                 2 * np.pi * (np.arange(shape[1]) + 0.5) / shape[1], indexing="ij")
            npts = shape[0] * shape[1]
            fn = ca.Function("f", list(self._fx_sx[:3]), [self._fx_sx[3]]).map("ffine", "serial", npts, [2], [])
            self._fine = (np.vstack([f0.ravel(), f1.ravel()]).ravel(order="F"), FastFunction(fn))
        grid, fn = self._fine
        Xf = synthesize(self.idx, coef, shape, 0.5)
        Xd = synthesize(self.idx, self.derivative_matrix(self.frequencies(pv)) @ coef, shape, 0.5)
        Ff = fn(grid, Xf.ravel(), pv)[0].reshape(Xf.shape)
        return float(np.max(np.abs(Xd - Ff)) / (np.max(np.abs(Xd)) + 1e-300))

    def fine_samples(self, c: np.ndarray, factor: int = 2) -> np.ndarray:
        """States on a ``factor`` times finer grid of the torus: (factor^2 M, nx)."""
        return synthesize(self.idx, c.reshape(self.K, self.nx), (factor * self.M0, factor * self.M1))

    def reduced(self, harmonics: int) -> "TorusHarmonicBalance":
        """The discretisation with fewer harmonics on the SAME grid (cached): Hill matrices of a
        smaller basis along this torus."""
        if not (isinstance(harmonics, (int, np.integer)) and 1 <= harmonics <= self.H):
            raise DesignError(f"stability harmonics = {harmonics!r}: must be an integer in 1..{self.H}")
        if harmonics == self.H:
            return self
        cache = self.__dict__.setdefault("_reduced", {})
        if harmonics not in cache:
            cache[harmonics] = TorusHarmonicBalance(self.problem, int(harmonics), (self.M0, self.M1))
        return cache[harmonics]

    def coefficients_from(self, torus: "QuasiPeriodicResponse") -> np.ndarray:
        """Coefficients (K nx,) of another torus (any H) in this basis: common lines copied, others 0."""
        coef = np.asarray(torus.coefficients, dtype=float)
        if coef.shape[1] != self.nx:
            raise DesignError(f"start torus has {coef.shape[1]} states; the problem has {self.nx}")
        pos = {(int(k[0]), int(k[1])): i for i, k in enumerate(self.idx)}
        out = np.zeros((self.K, self.nx))
        out[0] = coef[0]
        for j, k in enumerate(torus.indices[1:], start=1):
            i = pos.get((int(k[0]), int(k[1])))
            if i is not None:
                out[2 * i - 1], out[2 * i] = coef[2 * j - 1], coef[2 * j]
        return out.ravel()

    def line_amplitudes(self, c: np.ndarray) -> np.ndarray:
        """Amplitude (len(indices), nx) of each line ``k . Omega`` (|c_00| for k = 0)."""
        C = c.reshape(self.K, self.nx)
        return np.vstack([np.abs(C[:1]), np.hypot(C[1::2], C[2::2])])

    def response(self, c: np.ndarray, pv: np.ndarray, exponents=None) -> "QuasiPeriodicResponse":
        """The :class:`QuasiPeriodicResponse` of coefficients c."""
        Om = self.frequencies(pv)
        return QuasiPeriodicResponse(self.problem, dict(zip(self.problem.param_names, map(float, pv))),
                                     (float(Om[0]), float(Om[1])), self.idx,
                                     np.array(c, dtype=float).reshape(self.K, self.nx),
                                     self.error_estimate(c, pv), exponents)


def solve_linear(A, b):
    """Solve ``A x = b`` (dense or scipy.sparse); None when A is singular."""
    try:
        if sps.issparse(A):
            return spla.splu(sps.csc_matrix(A)).solve(b)
        return sla.solve(A, b, check_finite=False)
    except (np.linalg.LinAlgError, RuntimeError, ValueError):
        return None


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
    exponents : ndarray (nx,) complex or None
        Floquet exponents of the torus by Hill's method on the 2-D basis
        (:func:`motorlink.numeric.qp_stability.torus_exponents`), largest real part first; their real
        parts are the Lyapunov exponents of the torus.  None when not computed.
    """

    problem: Any
    params: dict
    frequencies: tuple
    indices: np.ndarray
    coefficients: np.ndarray
    error_estimate: float
    exponents: np.ndarray | None = None

    @property
    def stable(self) -> bool | None:
        """All exponents with negative real part (None when they were not computed)."""
        if self.exponents is None:
            return None
        return bool(np.max(np.real(self.exponents)) < 0)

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

    def lines(self, state: int = 0, *, names: tuple[str, str] | None = None) -> list[tuple[str, float, float]]:
        """Spectral lines ``(label, frequency, amplitude)`` of one state, largest amplitude first.

        The frequency is ``|k0 Omega_0 + k1 Omega_1|``; the label is written with ``names``
        (default the problem's torus frequency names, else ``Omega0, Omega1``) by
        :func:`motorlink.numeric.spectral_lines.combination_label`.
        """

        if names is None:
            names = tuple(self.problem.torus_frequencies) if self.problem is not None else ("Omega0", "Omega1")
        out = []
        for k in self.indices:
            f = float(k @ np.asarray(self.frequencies))
            out.append((combination_label(tuple(int(v) for v in k), names, frequency=f), abs(f),
                        self.amplitude(int(k[0]), int(k[1]), state)))
        return sorted(out, key=lambda r: -r[2])

    def summary(self) -> str:
        """Base frequencies, harmonic count, error estimate and the five largest harmonics of x0, as text."""
        H = int(np.max(np.abs(self.indices).sum(axis=1)))
        amps = sorted(((self.amplitude(int(k[0]), int(k[1])), (int(k[0]), int(k[1]))) for k in self.indices),
                      reverse=True)[:5]
        lines = [f"QuasiPeriodicResponse: Omega = {self.frequencies}, H = {H} ({len(self.indices)} harmonics), "
                 f"error estimate {self.error_estimate:.2e}",
                 "  largest harmonics of x0: " + ", ".join(f"{k}: {a:.4g}" for a, k in amps)]
        if self.exponents is not None:
            lines.append(f"  {'stable' if self.stable else 'unstable'} torus; Floquet exponents: "
                         + ", ".join(f"{z.real:.6g}{z.imag:+.6g}i" for z in self.exponents))
        return "\n".join(lines)

    __str__ = summary

    def to_frame(self):
        """One row per harmonic: k0, k1, label, frequency and the amplitude of each state."""
        import pandas as pd

        nx = self.coefficients.shape[1]
        names = tuple(self.problem.torus_frequencies) if self.problem is not None else ("Omega0", "Omega1")
        rows = []
        for k in self.indices:
            kk = (int(k[0]), int(k[1]))
            f = float(np.asarray(k) @ np.asarray(self.frequencies))
            rows.append({"k0": kk[0], "k1": kk[1], "label": combination_label(kk, names, frequency=f),
                         "frequency": abs(f),
                         **{f"amplitude_x{j}": self.amplitude(kk[0], kk[1], j) for j in range(nx)}})
        return pd.DataFrame(rows)

    def plot(self, path=None, *, t_span=None, state: int = 0):
        """Time history over ``t_span`` and the line spectrum of one state. Returns the figure."""
        from motorlink.reports.plotting.quasi_periodic import plot_torus

        return plot_torus(self, path=path, t_span=t_span, state=state)


def solve_quasi_periodic(problem, *, params=None, harmonics: int = 5, samples: tuple[int, int] | None = None,
                         tolerance: float = 1e-10, max_iterations: int = 30,
                         stability: bool = False) -> QuasiPeriodicResponse:
    """Quasi-periodic steady state by 2D harmonic balance (see module docstring).

    Parameters
    ----------
    problem : PeriodicProblem
        With ``torus_rhs`` and ``torus_frequencies``.
    harmonics : int
        H of the diamond truncation ``|k0| + |k1| <= H``.
    samples : (int, int), optional
        Hypertime grid; default ``(4H + 4, 4H + 4)``.
    stability : bool
        Also compute the Floquet exponents (Hill's method on the 2-D basis, :mod:`.qp_stability`).
    """
    hb = TorusHarmonicBalance(problem, harmonics, samples)
    pv = problem.param_vector(params)
    c, _ = hb.solve(None, pv, tolerance=tolerance, max_iterations=max_iterations)
    ex = None
    if stability:
        ex = torus_exponents(hb, c, pv).exponents
    return hb.response(c, pv, ex)
