"""An exponential Runge-Kutta integrator of order 4 for y' = A y + B r(t, C y).

The linear time-invariant part A y is integrated exactly: the scheme samples only the
remainder g(t, y) = B r(t, C y), so its step is set by how fast that remainder varies along
the solution and not by the stiffness or the fast oscillations of A (the lightly damped high
modes of :func:`motorlink.model.coupled_motion.coupled_split_form`, which hold a BDF step to
the stability of its top mode). A generic problem y' = A y + g(t, y) is B = C = I; the
factored form lets the few motor DOFs of Eq. (34) reach the state through small matrices.

The scheme is the five-stage explicit exponential Runge-Kutta method of stiff order 4 of
Hochbruck & Ostermann (2005, "Explicit exponential Runge-Kutta methods for semilinear parabolic
problems", SIAM J. Numer. Anal. 43(3), 1069-1090; also in their review, Acta Numerica 19 (2010),
209-286), with c = (0, 1/2, 1/2, 1, 1/2):

    U_i     = e^{c_i hA} y_n + h Σ_{j<i} a_ij(hA) G_j,    G_j = g(t_n + c_j h, U_j)
    y_{n+1} = e^{hA} y_n + h Σ_i b_i(hA) G_i

    a21 = ½φ1(½hA)           a31 = ½φ1(½hA) − φ2(½hA),   a32 = φ2(½hA)
    a41 = φ1(hA) − 2φ2(hA),  a42 = a43 = φ2(hA)
    a52 = a53 = ½φ2(½hA) − φ3(hA) + ¼φ2(hA) − ½φ3(½hA),  a54 = ¼φ2(½hA) − a52,
    a51 = ½φ1(½hA) − 2a52 − a54
    b1 = φ1 − 3φ2 + 4φ3,  b4 = −φ2 + 4φ3,  b5 = 4φ2 − 8φ3  (of hA),  b2 = b3 = 0

with φ_k(X) = ∫_0^1 e^{(1−s)X} s^{k−1}/(k−1)! ds (each row of a sums to c_iφ1(c_ihA) and b to
φ1(hA): exact for constant g; tests/test_exponential_integrator.py shows the order 4).

The φ-functions are computed once per step size, from one matrix exponential of the augmented
matrix [[X, B, 0, 0], [0, 0, I, 0], [0, 0, 0, I], [0, 0, 0, 0]] for X = hA and X = hA/2, whose
first block row is [e^X, φ1(X)B, φ2(X)B, φ3(X)B] (Saad 1992, SIAM J. Numer. Anal. 29, 209;
Sidje 1998, ACM TOMS 24, 130, Expokit), by ``scipy.linalg.expm`` after a diagonal balancing
(``scipy.linalg.matrix_balance``: the modal A has entries from 1 to ω_max² ≈ 1e10, and the
scaling-and-squaring error is relative to the norm). Not by the scalar formula on eigenvalues:
A has a zero eigenvalue (the rigid rotation), where φ_k(λ) = (e^λ − Σ_{j<k} λ^j/j!)/λ^k cancels,
and the expm route needs no case for it. The steps themselves run in A's real eigenbasis when
it is well conditioned (:func:`real_eigenbasis`; cond V = 2.8 for the split form of paper-1links,
balanced): there e^{hA} and the φ-functions are block diagonal (191 nonzeros instead of 2401 for
n = 49), which is most of a step's cost; otherwise (a Jordan block, cond V > 1e4) with the
dense matrices.

Each step is an SX Function of (y_n, t_n) (the stage values C U_i from small matrices, the update
e^{hA} y_n + Σ (h b_i B) r_i, common subexpressions merged); ``Function.mapaccum`` runs the m
steps of an output interval and blocks of :data:`BLOCK` intervals, one CasADi call per block, no
Python loop per step. The error is always estimated, by step doubling (Richardson): the record
at h (returned) and a check run at 2h over every other output sample (half the cost), the
estimated error of the former |y_2h − y_h|/15 (order 4), checked against rtol·max|y| + atol
component by component; h is halved while it fails (the run at h becoming the check run;
bounded by ``max_steps``), then :class:`ConvergenceError`.

Hands :func:`exponential_rk4` (an :class:`ExponentialResult`) to
:mod:`motorlink.analysis.design_response` (``simulate_design(method="exponential")``).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
import scipy.linalg as sla

from ..errors import ConvergenceError

__all__ = ["ExponentialResult", "exponential_rk4", "phi_functions", "real_eigenbasis"]

#: Nodes c_i of the Hochbruck-Ostermann scheme.
NODES = (0.0, 0.5, 0.5, 1.0, 0.5)
#: Order of the scheme: the Richardson factor of step doubling is 2**ORDER - 1.
ORDER = 4


@dataclass(frozen=True)
class ExponentialResult:
    """Result of :func:`exponential_rk4`.

    Attributes
    ----------
    t : (nt,) output times.  y : (nt, n) the state there (the run at step h, returned).
    coarse_t, coarse : every other output time and the state there of the run at step 2h
        (for the estimate of a quantity derived from the record, :meth:`estimated_error`).
    steps_per_sample : m, the steps per output interval (h = Δt / m).
    stats : ``steps`` (of the returned run), ``h``, ``error_estimate`` (max over t and components
        of |y_2h − y_h|/15 / (rtol·max_t|y_i| + atol); ≤ 1 when accepted), ``error_estimate_abs``
        (the largest |y_2h − y_h|/15), ``doublings`` (times h was halved), ``rhs_evals``
        (remainder evaluations, all runs), ``eigenbasis`` (whether the steps ran in A's real
        eigenbasis, :func:`real_eigenbasis`).
    """

    t: np.ndarray
    y: np.ndarray
    coarse_t: np.ndarray
    coarse: np.ndarray
    steps_per_sample: int
    stats: dict = field(default_factory=dict)

    def summary(self) -> str:
        """Steps, step size and the error estimate, as text."""
        st = self.stats
        return (f"exponential RK4 (Hochbruck-Ostermann, order 4): {self.t.size} samples, {st['steps']} steps of "
                f"h = {st['h']:.4g} s ({self.steps_per_sample} per sample, {st['doublings']} halvings), "
                f"error estimate {st['error_estimate']:.3g} of the tolerance (largest {st['error_estimate_abs']:.3g}), "
                f"{'in the eigenbasis of A' if st['eigenbasis'] else 'dense'}")

    __str__ = summary

    def estimated_error(self, values: np.ndarray, coarse_values: np.ndarray) -> float:
        """The step-doubling estimate max|v_2h − v_h|/15 of a quantity v derived from the record
        (``values`` on ``t``, ``coarse_values`` on ``coarse_t``)."""
        fine = np.asarray(values)[::2][:self.coarse_t.size]
        return float(np.abs(fine - np.asarray(coarse_values)).max() / (2 ** ORDER - 1))


def phi_functions(X: np.ndarray, B: np.ndarray, count: int = 3) -> list[np.ndarray]:
    """``[e^X, φ1(X)B, …, φ_count(X)B]`` from one ``expm`` of the augmented matrix (module docstring).

    X is balanced first by a diagonal similarity (``scipy.linalg.matrix_balance``), which leaves
    the φ-functions exact: φ_k(DXD⁻¹) = Dφ_k(X)D⁻¹.
    """
    X = np.asarray(X, float)
    B = np.asarray(B, float)
    n, p = B.shape
    _, (scale, _) = sla.matrix_balance(X, permute=False, separate=True)
    Xb = X * (1.0 / scale)[:, None] * scale[None, :]
    Bb = B / scale[:, None]
    N = n + count * p
    M = np.zeros((N, N))
    M[:n, :n] = Xb
    M[:n, n:n + p] = Bb
    for k in range(1, count):
        M[n + (k - 1) * p:n + k * p, n + k * p:n + (k + 1) * p] = np.eye(p)
    E = sla.expm(M)
    out = [E[:n, :n] * scale[:, None] / scale[None, :]]
    out += [E[:n, n + k * p:n + (k + 1) * p] * scale[:, None] for k in range(count)]
    return out


def _coefficients(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, list, list]:
    """e^{½hA}, e^{hA}, the stage matrices h a_ij B and the weights h b_i B of the scheme."""
    Eh, p1, p2, p3 = phi_functions(h * A, B)
    Ehh, q1, q2, q3 = phi_functions(0.5 * h * A, B)
    a52 = 0.5 * q2 - p3 + 0.25 * p2 - 0.5 * q3
    a54 = 0.25 * q2 - a52
    a = [[],
         [0.5 * q1],
         [0.5 * q1 - q2, q2],
         [p1 - 2 * p2, p2, p2],
         [0.5 * q1 - 2 * a52 - a54, a52, a52, a54]]
    b = [p1 - 3 * p2 + 4 * p3, None, None, -p2 + 4 * p3, 4 * p2 - 8 * p3]
    return Ehh, Eh, [[h * x for x in row] for row in a], [None if x is None else h * x for x in b]


def real_eigenbasis(A: np.ndarray, max_condition: float = 1e4) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """``(V, V⁻¹, Λ)`` with A = V Λ V⁻¹, Λ real block diagonal (a 2 x 2 block [[α, β], [−β, α]] per
    complex pair α ± iβ), or None when V is worse conditioned than ``max_condition``.

    The eigenvectors are those of the balanced A (``scipy.linalg.matrix_balance``), scaled back:
    the modal A of Eq. (34) (entries 1 to ω_max²) has cond(V) ≈ 3 that way. In these coordinates
    e^{hA} is block diagonal (2 entries per state instead of n), which is what makes a step cheap.
    """
    n = A.shape[0]
    _, (scale, _) = sla.matrix_balance(A, permute=False, separate=True)
    lam, Vb = np.linalg.eig(A * (1.0 / scale)[:, None] * scale[None, :])
    V = np.empty((n, n))
    L = np.zeros((n, n))
    order = np.argsort(np.abs(lam.imag) > 0, kind="stable")  # real ones first, then the pairs
    i = 0
    used = np.zeros(n, bool)
    for k in order:
        if used[k]:
            continue
        if lam[k].imag == 0.0 or abs(lam[k].imag) <= 1e-14 * abs(lam[k]):
            V[:, i] = Vb[:, k].real
            L[i, i] = lam[k].real
            used[k] = True
            i += 1
            continue
        if lam[k].imag < 0:  # take the pair from its upper member
            continue
        mate = np.flatnonzero(~used & (np.abs(lam - np.conj(lam[k])) <= 1e-10 * abs(lam[k])))
        mate = mate[mate != k]
        if mate.size == 0:
            return None
        used[k] = used[mate[0]] = True
        V[:, i], V[:, i + 1] = Vb[:, k].real, Vb[:, k].imag
        L[i, i] = L[i + 1, i + 1] = lam[k].real
        L[i, i + 1], L[i + 1, i] = lam[k].imag, -lam[k].imag
        i += 2
    if i != n or np.linalg.cond(V) > max_condition:
        return None
    V = V * scale[:, None]
    return V, np.linalg.inv(V), L


def _step_function(A: np.ndarray, B: np.ndarray, C: np.ndarray, r: Any, h: float) -> ca.Function:
    """One step of size h as an SX Function (y_n, t_n) -> y_{n+1}: the stage values C U_i from the
    small matrices C e^{c_i hA}, C h a_ij B, the update e^{hA} y_n + Σ (h b_i B) r_i (common
    subexpressions, e.g. the load series at the repeated node t + h/2, computed once)."""
    Ehh, Eh, a, b = _coefficients(A, B, h)
    n = A.shape[0]
    CE = {0.0: _dm(C), 0.5: _dm(C @ Ehh), 1.0: _dm(C @ Eh)}
    CaB = [[_dm(C @ x) for x in row] for row in a]
    y = ca.SX.sym("y", n)
    t = ca.SX.sym("t")
    G = []
    for i, c in enumerate(NODES):
        v = CE[c] @ y
        for k in range(i):
            v = v + CaB[i][k] @ G[k]
        G.append(r(t + c * h, v))
    bB = np.hstack([x for x in b if x is not None])
    y_next = _dm(Eh) @ y + _dm(bB) @ ca.vertcat(*[G[i] for i in range(len(NODES)) if b[i] is not None])
    return ca.Function("exprk4_step", [y, t], [ca.cse(y_next)], ["y", "t"], ["y_next"])


def _dm(A: np.ndarray) -> ca.DM:
    """A constant matrix without its exact zeros (no operations on them)."""
    return ca.sparsify(ca.DM(np.asarray(A, float)))


#: Output intervals per CasADi call of :func:`_run` (the record is a few such calls).
BLOCK = 250


def _run(A: np.ndarray, B: np.ndarray, C: np.ndarray, r: Any, tgrid: np.ndarray, y0: np.ndarray, m: int) -> np.ndarray:
    """The record on ``tgrid`` (uniform) with m steps per output interval: the step folded over
    the m steps of an interval, that accumulated over blocks of :data:`BLOCK` intervals (one
    CasADi call per block; a whole-record ``mapaccum`` costs more to build than to run)."""
    dt = float(tgrid[1] - tgrid[0])
    h = dt / m
    step = _step_function(A, B, C, r, h)
    if m > 1:
        y = ca.MX.sym("y", A.shape[0])
        t = ca.MX.sym("t")
        last = step.mapaccum("exprk4_steps", m, 1, {"base": -1})(y, t + ca.DM(h * np.arange(m)).T)[:, -1]
        step = ca.Function("exprk4_interval", [y, t], [last], ["y", "t"], ["y_next"])
    intervals = tgrid.size - 1
    out = [y0[None, :]]
    blocks: dict[int, ca.Function] = {}
    yk = y0
    for lo in range(0, intervals, BLOCK):
        k = min(BLOCK, intervals - lo)
        if k not in blocks:
            blocks[k] = step.mapaccum("exprk4_block", k, 1, {"base": -1})
        Y = np.array(blocks[k](yk, ca.DM(tgrid[lo:lo + k]).T)).T
        out.append(Y)
        yk = Y[-1]
    return np.vstack(out)


def exponential_rk4(
    A: np.ndarray,
    r: Any,
    tgrid: np.ndarray,
    y0: np.ndarray,
    *,
    B: np.ndarray | None = None,
    C: np.ndarray | None = None,
    rtol: float = 1e-8,
    atol: float = 1e-12,
    steps_per_sample: int = 1,
    max_steps: int = 2_000_000,
) -> ExponentialResult:
    """Integrate y' = A y + B r(t, C y) from y(tgrid[0]) = y0 on the uniform grid ``tgrid``.

    Parameters
    ----------
    A : (n, n) the constant linear part, integrated exactly.
    r : callable ``r(t, v)`` on CasADi SX (t scalar, v = C y of length k) returning p values;
        a CasADi Function or a Python function of SX.
    tgrid : (nt,) uniform output times, nt ≥ 3.
    y0 : (n,) the initial state.
    B : (n, p) how the remainder enters (default I: r returns g itself).
    C : (k, n) what of the state the remainder reads (default I).
    rtol, atol : the error estimate of the returned record must satisfy
        |y_2h − y_h|/15 ≤ rtol·max_t|y_i| + atol for every component i (at every other sample,
        where the run at 2h has its own).
    steps_per_sample : the first try's m: h = Δt/m, the check run at 2h over every other sample
        (half the cost). While the estimate fails, m doubles (the run at h becomes the check run).
    max_steps : bound on the steps of one run; past it, :class:`ConvergenceError`.

    Returns
    -------
    ExponentialResult : the run at h, the check run at 2h and the statistics.
    """
    A = np.asarray(A, float)
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValueError(f"A has shape {A.shape}: must be square")
    B = np.eye(n) if B is None else np.asarray(B, float)
    C = np.eye(n) if C is None else np.asarray(C, float)
    if B.ndim != 2 or B.shape[0] != n or C.ndim != 2 or C.shape[1] != n:
        raise ValueError(f"B {B.shape}, C {C.shape}: need B (n, p) and C (k, n) with n = {n}")
    tgrid = np.asarray(tgrid, float)
    if tgrid.ndim != 1 or tgrid.size < 3 or not np.all(np.diff(tgrid) > 0):
        raise ValueError("tgrid must be increasing with at least 3 points")
    dt = np.diff(tgrid)
    if np.abs(dt - dt[0]).max() > 1e-9 * dt[0]:
        raise ValueError("tgrid must be uniform (the step is Δt / m)")
    y0 = np.asarray(y0, float).ravel()
    if y0.size != n:
        raise ValueError(f"y0 has {y0.size} entries: need {n}")
    if not (isinstance(steps_per_sample, (int, np.integer)) and steps_per_sample >= 1):
        raise ValueError(f"steps_per_sample = {steps_per_sample!r}: must be an integer >= 1")
    if not (0 < rtol < 1 and atol >= 0):
        raise ValueError(f"rtol, atol = {rtol!r}, {atol!r}: need 0 < rtol < 1 and atol >= 0")
    m = int(steps_per_sample)
    intervals = tgrid.size - 1
    if m * intervals > max_steps:
        raise ValueError(f"steps_per_sample = {m} gives {m * intervals} steps > max_steps = {max_steps}")
    basis = real_eigenbasis(A)

    def run(grid: np.ndarray, mm: int) -> np.ndarray:
        """The record on ``grid`` at mm steps per interval, in A's eigenbasis w = V⁻¹y where it has one."""
        if basis is None:
            return _run(A, B, C, r, grid, y0, mm)
        V, Vi, L = basis
        return _run(L, Vi @ B, C @ V, r, grid, Vi @ y0, mm) @ V.T
    tc = tgrid[: 2 * (intervals // 2) + 1: 2]  # every other sample: the coarse run's grid, step 2h
    coarse = run(tc, m)
    evals = len(NODES) * m * (tc.size - 1)
    doublings = 0
    while True:
        fine = run(tgrid, m)
        evals += len(NODES) * m * intervals
        if not np.all(np.isfinite(fine)):
            raise ConvergenceError(f"exponential RK4: non-finite state at h = {dt[0] / m:.3g} s",
                                   reason="non-finite state", hint="check the problem or use method='cvodes'")
        err = np.abs(coarse - fine[::2][:tc.size]) / (2 ** ORDER - 1)
        tol = rtol * np.abs(fine).max(axis=0) + atol
        ratio = float((err / tol).max())
        if ratio <= 1.0:
            break
        if 2 * m * intervals > max_steps:
            raise ConvergenceError(
                f"exponential RK4: the error estimate is {ratio:.3g} x the tolerance at h = {dt[0] / m:.3g} s "
                f"and a finer run needs {2 * m * intervals} steps > max_steps = {max_steps}",
                reason="error estimate above tolerance", residual=ratio,
                hint="loosen rtol/atol, raise max_steps, shorten the record or use method='cvodes'")
        coarse, m = fine[::2][:tc.size], 2 * m  # the run at h is the coarse run of h/2
        doublings += 1
    stats = {"steps": m * intervals, "h": float(dt[0] / m), "error_estimate": ratio,
             "error_estimate_abs": float(err.max()), "doublings": doublings, "rhs_evals": evals,
             "eigenbasis": basis is not None}
    return ExponentialResult(tgrid, fine, tc, coarse, m, stats)
