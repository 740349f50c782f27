"""The problems of the continuation: a frequency-response curve of a forced problem, the backbone
(nonlinear normal mode) of the unforced undamped one, and branch switching at a period-doubling or
branch point.  Each builds its discretisation, start point and tangent and calls
:func:`~motorlink.numeric.continuation.branch.continue_branch`.
"""
from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np

from motorlink.errors import DesignError
from motorlink.numeric.collocation import CollocationDiscretization
from motorlink.numeric.continuation.branch import continue_branch
from motorlink.numeric.options import CollocationOptions, ContinuationOptions
from motorlink.numeric.problem import PeriodicProblem
from motorlink.numeric.results import Backbone, FrequencyResponse
from motorlink.numeric.solvers import make_discretization

__all__ = ["backbone", "frequency_response", "switch_branch"]


def _make_disc(problem, parameter, params, method, collocation, harmonic_balance, shooting):
    return make_discretization(problem, parameter, params=params, method=method, collocation=collocation,
                               harmonic_balance=harmonic_balance, shooting=shooting)


def frequency_response(
    problem,
    parameter: str | None = None,
    lam_range: tuple[float, float] | None = None,
    *,
    method: str = "collocation",
    params=None,
    options: ContinuationOptions | None = None,
    collocation: CollocationOptions | None = None,
    harmonic_balance=None,
    shooting=None,
    coordinate: int | tuple[int, ...] = 0,
    raise_on_failure: bool = False,
) -> FrequencyResponse:
    """Frequency-response curve (or any one-parameter branch) of a forced problem.

    Parameters
    ----------
    problem : PeriodicProblem
    parameter : str, optional
        Continuation parameter (default: the excitation frequency).
    lam_range : (start, end)
        The branch starts at ``start`` and runs towards ``end``.
    method : {"collocation", "harmonic_balance", "shooting"}
    """
    if problem.autonomous:
        raise DesignError("frequency_response needs a forced problem; use backbone() for autonomous ones")
    parameter = parameter or problem.frequency
    if lam_range is None or len(lam_range) != 2 or not np.all(np.isfinite(lam_range)) or lam_range[0] == lam_range[1]:
        raise DesignError(f"lam_range = {lam_range!r}: need (start, end) with finite start != end")
    a, b = map(float, lam_range)
    problem.check_frequency(params, parameter, (a, b))
    o = options or ContinuationOptions()
    if (b - a) * o.direction < 0:
        o = replace(o, direction=-o.direction)
    disc = _make_disc(problem, parameter, params, method, collocation, harmonic_balance, shooting)
    w0 = disc.initial_guess(a)
    return continue_branch(disc, w0, lam_range=(a, b), options=o, coordinate=coordinate,
                           label=f"{method} {parameter}", raise_on_failure=raise_on_failure, target=b)


def backbone(
    problem,
    *,
    mode: int = 0,
    amplitude_max: float = 1.0,
    coordinate: int = 0,
    params=None,
    options: ContinuationOptions | None = None,
    collocation: CollocationOptions | None = None,
    frequency_range: tuple[float, float] = (0.0, np.inf),
) -> Backbone:
    """Backbone curve (nonlinear normal mode) of the unforced, undamped system.

    The autonomous problem ``x' = f(0, x, p)`` (pass the problem with its forcing and damping
    parameters set to zero; a forced problem is made autonomous by evaluating at ``t = 0`` with
    ``params``) is continued in the period from the linear mode ``mode`` (sorted by frequency)
    until the first-harmonic amplitude of ``coordinate`` reaches ``amplitude_max``.

    Returns
    -------
    Backbone
    """
    if problem.unfolding is None:
        raise DesignError("backbone needs problem.unfolding (from_second_order and the examples provide it)")
    if not (isinstance(amplitude_max, (int, float)) and np.isfinite(amplitude_max) and amplitude_max > 0):
        raise DesignError(f"backbone: amplitude_max = {amplitude_max!r}: must be a finite number > 0")
    if not (0 <= coordinate < problem.nx):
        raise DesignError(f"backbone: coordinate = {coordinate!r}: must be in [0, {problem.nx - 1}]")
    if not (isinstance(mode, int) and mode >= 0):
        raise DesignError(f"backbone: mode = {mode!r}: must be an integer >= 0")
    pv = problem.param_vector(params)
    pr = problem
    if not problem.autonomous:
        t, x, p = ca.SX.sym("t"), ca.SX.sym("x", problem.nx), ca.SX.sym("p", pv.size)
        f = problem.rhs(0, x, p)
        rhs = ca.Function("rhs", [t, x, p], [f], ["t", "x", "p"], ["xdot"])
        pr = PeriodicProblem(rhs, problem.nx, problem.param_names, dict(zip(problem.param_names, pv)), None, 1,
                             problem.state_names, problem.unfolding, problem.ndof, problem.name + " (autonomous)")
    disc = CollocationDiscretization(pr, None, params=params, options=collocation).build()
    xs = ca.SX.sym("x", pr.nx)
    A = np.asarray(ca.Function("A", [xs], [ca.jacobian(pr.rhs(0, xs, pv), xs)])(np.zeros(pr.nx)))
    ev, V = np.linalg.eig(A)
    osc = [i for i in np.argsort(np.abs(ev.imag)) if ev[i].imag > 1e-9]
    if mode >= len(osc):
        raise DesignError(f"backbone: mode = {mode}: the linearised system has {len(osc)} oscillating modes")
    i = osc[mode]
    om = ev[i].imag
    v = V[:, i] / V[coordinate, i] if abs(V[coordinate, i]) > 1e-12 else V[:, i]
    taus, _ = disc.shift_samples(np.zeros(disc.n + 1))
    shape = np.real(np.outer(np.exp(2j * np.pi * taus), v))  # (points, nx)
    t0 = np.zeros(disc.n + 1)
    t0[: disc.n_states] = shape.ravel()
    w0 = np.zeros(disc.n + 1)
    w0[-1] = 2 * np.pi / om
    o = options or ContinuationOptions(step=0.02, max_step=0.05)
    lo = 2 * np.pi / frequency_range[1] if frequency_range[1] > 0 else 0.0
    hi = 2 * np.pi / frequency_range[0] if frequency_range[0] > 0 else np.inf
    frc = continue_branch(disc, w0, lam_range=(lo, hi), options=o, tangent=t0, coordinate=coordinate,
                          amplitude_max=amplitude_max, solve_first=False, label="backbone")
    return Backbone.from_response(frc, linear_frequency=float(om), mode=mode)


def switch_branch(frc, point, *, options: ContinuationOptions | None = None, lam_range=None,
                  step: float | None = None, direction: int = 1) -> FrequencyResponse:
    """Branch switching at a special point of ``frc``.

    ``period_doubling``: onto the period-2T branch (collocation on 2N intervals of the doubled
    period); ``branch_point``: along the kernel direction of the monodromy matrix at +1.

    Parameters
    ----------
    frc : FrequencyResponse
        A collocation branch.
    point : SpecialPoint or int
        The special point (or its index in ``frc.special_points``).
    lam_range : (float, float), optional
        Parameter interval of the new branch (default: that of ``frc``).
    step : float, optional
        First arclength step along the new direction.
    direction : +1 or -1
        Which side of the bifurcating branch.
    """
    if isinstance(point, (int, np.integer)):
        point = frc.special_points[int(point)]
    disc = frc.discretization
    if not isinstance(disc, CollocationDiscretization) or disc.mode != "forced":
        raise DesignError("switch_branch works on forced collocation branches (method='collocation')")
    if point.kind not in ("period_doubling", "branch_point"):
        raise DesignError(f"switch_branch: point kind {point.kind!r}: need 'period_doubling' or 'branch_point'")
    w = point.solution
    Y, Phi = disc.transfer_matrices(w)
    Mo = np.eye(disc.nx)
    for P in Phi:
        Mo = P @ Mo
    ev, V = np.linalg.eig(Mo)
    target = -1.0 if point.kind == "period_doubling" else 1.0
    k = int(np.argmin(np.abs(ev - target)))
    v = np.real(V[:, k])
    v /= np.max(np.abs(v))
    nx, N, d = disc.nx, disc.N, disc.d
    dU = np.zeros((N, d + 1, nx))
    x = v.copy()
    for i in range(N):
        dU[i, 0] = x
        dU[i, 1:] = (Y[i] @ x).reshape(d, nx)
        x = Phi[i] @ x
    dU = dU.reshape(-1)
    U = np.asarray(w[: disc.n_states])
    o = options or frc.options
    lam_range = lam_range or frc.lam_range
    if point.kind == "period_doubling":
        pr2 = disc.problem.with_subharmonic(2 * disc.problem.subharmonic)
        d2 = CollocationDiscretization(pr2, disc.parameter, params=dict(zip(disc.problem.param_names, disc.p_base)),
                                       options=replace(disc.options, intervals=2 * N), fine=disc.fine)
        w2 = np.concatenate([U, U, [w[-1]]])
        t2 = np.concatenate([dU, -dU, [0.0]]) * direction
    else:
        d2 = disc
        w2 = np.array(w, dtype=float)
        # second kernel direction: the Floquet mode, made orthogonal to the branch tangent
        t2 = np.concatenate([dU, [0.0]]) * direction
        W = disc.weights
        tb = point.tangent
        t2 = t2 - np.dot(W * t2, tb) / np.dot(W * tb, tb) * tb
    if step is not None:
        o = replace(o, step=step)
    return continue_branch(d2, w2, lam_range=lam_range, options=o, tangent=t2, solve_first=False,
                           label=f"switch at {point.kind}")
