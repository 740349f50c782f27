"""Pseudo-arclength continuation of quasi-periodic tori (2-D harmonic balance) in any parameter.

The unknowns are the 2-D Fourier coefficients c of the torus (:class:`~.quasi_periodic.TorusHarmonicBalance`)
and the continuation parameter lam (a forcing frequency, an amplitude, a damping, any parameter of
the problem).  The ideas are those of :mod:`.continuation` for periodic orbits, re-implemented on
the torus system:

* predictor along the unit tangent ``t`` (arclength norm of ``(c, lam)``);
* corrector: Newton on ``[R(c, lam); t . (w - w_pred)] = 0`` (bordered system, exact Jacobian;
  dense LAPACK, or sparse LU above :data:`~.quasi_periodic.DENSE_LIMIT` unknowns); the new
  tangent solves the same bordered matrix with right-hand side ``(0, 1)``;
* step control: a step that needs <= 3 Newton iterations grows the next one by 1.5, >= 6 shrinks
  it by 0.6, a failed corrector or a tangent turned by more than ~14 degrees halves it, down to
  ``min_step`` (then the branch so far is returned with ``status = "failed"``);
* on every point the Floquet exponents by Hill's method on the 2-D basis (:mod:`.qp_stability`);
* special points located by an Illinois (safeguarded secant) iteration on the arclength, every
  trial a converged corrector: ``fold`` (the lam component of the tangent changes sign: saddle-node
  of tori) and ``stability_change`` (an exponent crosses the imaginary axis: the real part of the
  (u+1)-th exponent, u unstable on both sides, is the test function);
* the end point is put exactly on the parameter bound by Newton at fixed parameter.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Mapping

import numpy as np
import scipy.sparse as sps

from motorlink.errors import ConvergenceError, DesignError
from motorlink.numeric.qp_results import QuasiPeriodicBranch, TorusSpecialPoint
from motorlink.numeric.qp_stability import torus_exponents
from motorlink.numeric.quasi_periodic import TorusHarmonicBalance, solve_linear

__all__ = ["TorusContinuationOptions", "continue_torus"]


@dataclass(frozen=True)
class TorusContinuationOptions:
    """Options of :func:`continue_torus` (validated; defaults in one place).

    Parameters
    ----------
    harmonics : int
        H of the diamond truncation ``|k0| + |k1| <= H`` (>= 1).
    samples : (int, int) or None
        Hypertime grid (each > 2H); default ``(4H + 4, 4H + 4)``.
    step, min_step, max_step : float
        Arclength steps (norm of the change of ``(c, lam)``): first, smallest, largest.
    max_points : int
        Largest number of points of the branch.
    tolerance : float
        Newton tolerance on the correction, relative to ``1 + |w|``.
    max_iterations : int
        Newton iterations per corrector.
    stability : bool
        Floquet exponents on every point.
    stability_harmonics : int or None
        Hill basis of the exponents (default: ``harmonics``); fewer is much cheaper for large
        systems (see :func:`~.qp_stability.torus_exponents`), the trace defect says what it costs.
    detect : bool
        Locate folds and stability changes.
    locate_tolerance : float
        Relative arclength accuracy of located special points.
    error_tolerance : float
        Largest harmonic-balance error estimate (relative residual on a finer grid) of a branch
        called ``"success"``; above it the status is ``"inaccurate"`` (raise ``harmonics``).
    """

    harmonics: int = 5
    samples: tuple | None = None
    step: float = 0.02
    min_step: float = 1e-6
    max_step: float = 0.2
    max_points: int = 500
    tolerance: float = 1e-10
    max_iterations: int = 10
    stability: bool = True
    stability_harmonics: int | None = None
    detect: bool = True
    locate_tolerance: float = 1e-9
    error_tolerance: float = 1e-3

    def __post_init__(self) -> None:
        p: list[str] = []
        if not (isinstance(self.harmonics, int) and not isinstance(self.harmonics, bool) and self.harmonics >= 1):
            p.append(f"TorusContinuationOptions.harmonics = {self.harmonics!r}: must be an integer >= 1")
        for nm in ("step", "min_step", "max_step", "tolerance", "locate_tolerance", "error_tolerance"):
            v = getattr(self, nm)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                p.append(f"TorusContinuationOptions.{nm} = {v!r}: must be a finite number > 0")
        if not p and not (self.min_step <= self.step <= self.max_step):
            p.append(f"TorusContinuationOptions: need min_step <= step <= max_step; got {self.min_step!r}, "
                     f"{self.step!r}, {self.max_step!r}")
        for nm, lo in (("max_points", 2), ("max_iterations", 2)):
            v = getattr(self, nm)
            if not (isinstance(v, int) and v >= lo):
                p.append(f"TorusContinuationOptions.{nm} = {v!r}: must be an integer >= {lo}")
        sh = self.stability_harmonics
        if sh is not None and not (isinstance(sh, int) and isinstance(self.harmonics, int) and 1 <= sh <= self.harmonics):
            p.append(f"TorusContinuationOptions.stability_harmonics = {sh!r}: must be an integer in 1..harmonics")
        if p:
            raise DesignError(p)


class _TorusTracer:
    """Bordered corrector and tangent on the torus system ``(c, lam)``."""

    def __init__(self, hb: TorusHarmonicBalance, lam_index: int, pv: np.ndarray, opts: TorusContinuationOptions,
                 tied: dict[int, float] | None = None):
        self.hb = hb
        self.j = lam_index
        self.p0 = pv.copy()
        self.o = opts
        self.n = hb.n
        self.tied = dict(tied or {})  # parameter index -> factor: p_i = factor * lam

    def params(self, lam: float) -> np.ndarray:
        p = self.p0.copy()
        p[self.j] = lam
        for i, f in self.tied.items():
            p[i] = f * lam
        return p

    def lam_derivative(self, c: np.ndarray, pv: np.ndarray) -> np.ndarray:
        """dR/dlam, the tied parameters included (chain rule)."""
        d = self.hb.parameter_derivative(c, pv, self.j)
        for i, f in self.tied.items():
            d = d + f * self.hb.parameter_derivative(c, pv, i)
        return d

    def _bordered(self, w: np.ndarray, t: np.ndarray):
        pv = self.params(w[-1])
        R, Jc = self.hb.jacobian(w[:-1], pv)
        Jl = self.lam_derivative(w[:-1], pv)
        if sps.issparse(Jc):
            A = sps.bmat([[Jc, sps.csc_matrix(Jl[:, None])], [sps.csc_matrix(t[None, :-1]), sps.csc_matrix([[t[-1]]])]],
                         format="csc")
        else:
            A = np.block([[Jc, Jl[:, None]], [t[None, :]]])
        return R, A

    def tangent(self, w: np.ndarray, t_prev: np.ndarray) -> np.ndarray | None:
        _, A = self._bordered(w, t_prev)
        rhs = np.zeros(self.n + 1)
        rhs[-1] = 1.0
        tn = solve_linear(A, rhs)
        if tn is None or not np.all(np.isfinite(tn)):
            return None
        tn /= np.linalg.norm(tn)
        return tn if np.dot(tn, t_prev) >= 0 else -tn

    def correct(self, wp: np.ndarray, t: np.ndarray):
        """Newton on ``[R; t.(w - wp)] = 0`` from wp. Returns ``(w, t_new, iterations, why)``."""
        w = wp.copy()
        o = self.o
        rn = np.inf
        for it in range(1, o.max_iterations + 1):
            R, A = self._bordered(w, t)
            rn = float(np.max(np.abs(R))) if R.size else 0.0
            rhs = -np.append(R, np.dot(t, w - wp))
            dw = solve_linear(A, rhs)
            if dw is None or not np.all(np.isfinite(dw)):
                return None, None, it, f"singular bordered Jacobian (residual {rn:.3e})"
            w = w + dw
            e = float(np.linalg.norm(dw))
            if e < o.tolerance * (1 + np.linalg.norm(w)):
                tn = self.tangent(w, t)
                if tn is None:
                    return None, None, it, "singular tangent system"
                return w, tn, it, ""
            if it > 2 and e > 1e3 * (1 + np.linalg.norm(wp)):
                return None, None, it, f"diverging Newton iteration (residual {rn:.3e})"
        return None, None, o.max_iterations, f"no convergence in {o.max_iterations} iterations (residual {rn:.3e})"


def _illinois(g, ga: float, gb: float, h: float, tol: float, max_iter: int = 40):
    """Root s in (0, h) of g(s) (g(0) = ga, g(h) = gb of opposite signs); returns (s, payload) or None."""
    a, b, fa, fb = 0.0, h, ga, gb
    side = 0
    best = None
    for _ in range(max_iter):
        s = b - fb * (b - a) / (fb - fa) if fb != fa else 0.5 * (a + b)
        if not (a < s < b):
            s = 0.5 * (a + b)
        val, payload = g(s)
        if payload is None:
            s = 0.5 * (a + b)
            val, payload = g(s)
            if payload is None:
                return best
        best = (s, payload)
        if val == 0 or abs(b - a) < tol * h:
            return best
        if np.sign(val) == np.sign(fb):
            b, fb = s, val
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a, fa = s, val
            if side == 1:
                fb *= 0.5
            side = 1
        if abs(b - a) < tol * h:
            return best
    return best


def continue_torus(problem, parameter: str, lam_range: tuple[float, float], *, params=None,
                   options: TorusContinuationOptions | None = None, start: np.ndarray | None = None,
                   tied: Mapping[str, float] | None = None, raise_on_failure: bool = False):
    """Continue a quasi-periodic torus in ``parameter`` from ``lam_range[0]`` towards ``lam_range[1]``.

    Parameters
    ----------
    problem : PeriodicProblem
        With ``torus_rhs`` (two incommensurate excitation frequencies).
    parameter : str
        Any parameter of the problem (e.g. one of the torus frequencies, a forcing amplitude).
    lam_range : (start, end)
    params : Mapping[str, float], optional
        Values of the other parameters.
    options : TorusContinuationOptions, optional
    start : ndarray or QuasiPeriodicResponse, optional
        Initial guess at ``lam_range[0]``: coefficients (K nx,), or a torus of any truncation (e.g. a
        point of a coarser branch, ``branch.torus(i)``; common lines are copied).  Default: Newton
        from zero.
    tied : Mapping[str, float], optional
        Parameters that move with the continuation parameter, ``p = factor * lam`` (e.g. the
        magnetic pulsation proportional to the crank speed through a gear ratio:
        ``continue_torus(pr, "Omega1", (a, b), tied={"Omega0": 10.4})``).
    raise_on_failure : bool
        Raise ConvergenceError (with the branch so far as ``partial``) instead of returning it
        with ``status = "failed"``.

    Returns
    -------
    QuasiPeriodicBranch
    """

    o = options or TorusContinuationOptions()
    hb, tr, w, t, (a, b), tied_idx = _torus_start(problem, parameter, lam_range, params, o, start, tied)
    lo, hi = min(a, b), max(a, b)
    pts: list[dict] = []
    specials: list = []

    def stab(wv):
        return torus_exponents(hb, wv[:-1], tr.params(wv[-1]), harmonics=o.stability_harmonics) if o.stability else None

    def record(wv, tv, ex):
        pts.append({"w": wv, "t": tv, "ex": ex})

    record(w, t, stab(w))
    h = o.step
    status, message = "success", "reached the end of the parameter range"
    first = True
    while True:
        if len(pts) >= o.max_points:
            status, message = "max_points", f"stopped at max_points = {o.max_points}"
            break
        wa, ta, exa = pts[-1]["w"], pts[-1]["t"], pts[-1]["ex"]
        wn, tn, it, why = tr.correct(wa + h * ta, ta)
        if wn is not None and not first and float(np.dot(ta, tn)) < 0.97 and h > 4 * o.min_step:
            why = f"tangent turned by {np.degrees(np.arccos(np.clip(np.dot(ta, tn), -1, 1))):.1f} deg"
            wn = None
        if wn is None:
            h *= 0.5
            if h < o.min_step:
                status = "failed"
                message = f"step below minimum ({o.min_step:g}) at {parameter} = {wa[-1]:.10g}: {why}"
                break
            continue
        first = False
        exn = stab(wn)
        located = _torus_events(tr, stab, o, wa, ta, exa, tn, exn, h)
        end = None
        if not (lo <= wn[-1] <= hi):
            end = _torus_end(hb, tr, o, wa, ta, wn, h, lo, hi)
            if end is None:
                bound = hi if wn[-1] > hi else lo
                status, message = "failed", f"no torus on the parameter bound {parameter} = {bound:.10g}"
        stop_s = end[0] if end is not None else np.inf
        for s, kind, wv, tv in located:
            if s > stop_s or not (lo - 1e-12 <= wv[-1] <= hi + 1e-12):
                continue
            exv = stab(wv)
            record(wv, tv, exv)
            mech = ""
            if kind == "stability_change":
                mech = "single" if abs(exa.unstable_count - exn.unstable_count) == 1 else "pair"
            specials.append(TorusSpecialPoint(kind, float(wv[-1]), len(pts) - 1,
                                              None if exv is None else exv.exponents, mech))
        if end is not None or status == "failed":
            if end is not None:
                record(end[1], end[2], stab(end[1]))
            break
        record(wn, tn, exn)
        if it <= 3:
            h = min(h * 1.5, o.max_step)
        elif it >= 6:
            h = max(h * 0.6, o.min_step)
    return _torus_result(hb, tr, parameter, pts, specials, status, message, tied_idx, (a, b), o, raise_on_failure)


def _torus_start(problem, parameter, lam_range, params, o, start, tied):
    """Checks, the torus HB and tracer, the first torus and its tangent:
    ``(hb, tracer, w, t, (a, b), tied_idx)``."""
    if lam_range is None or len(lam_range) != 2 or not np.all(np.isfinite(lam_range)) or lam_range[0] == lam_range[1]:
        raise DesignError(f"lam_range = {lam_range!r}: need (start, end) with finite start != end")
    a, b = map(float, lam_range)
    j = problem.index(parameter)
    tied_idx: dict[int, float] = {}
    for nm, f in (tied or {}).items():
        i = problem.index(nm)
        if nm == parameter or not (isinstance(f, (int, float)) and math.isfinite(f)):
            raise DesignError(f"tied[{nm!r}] = {f!r}: need another parameter than {parameter!r} and a finite factor")
        tied_idx[i] = float(f)
    hb = TorusHarmonicBalance(problem, o.harmonics, o.samples)
    pv0 = problem.param_vector(params)
    tr = _TorusTracer(hb, j, pv0, o, tied_idx)
    for nm in problem.torus_frequencies:
        lo_hi = [tr.params(v)[problem.index(nm)] for v in (a, b)]
        if min(lo_hi) <= 0:
            raise DesignError(f"lam_range = {lam_range!r}: the torus frequency {nm} must stay > 0 "
                              f"(it runs {lo_hi[0]:g} .. {lo_hi[1]:g})")
    if start is not None and hasattr(start, "coefficients"):
        start = hb.coefficients_from(start)
    c0, _ = hb.solve(start, tr.params(a), tolerance=o.tolerance)
    w = np.append(c0, a)
    e_l = np.zeros(hb.n + 1)
    e_l[-1] = 1.0 if b > a else -1.0
    t = tr.tangent(w, e_l)
    if t is None:
        raise ConvergenceError(f"continue_torus: singular tangent at {parameter} = {a:.10g}",
                               reason="singular Jacobian", parameter=a,
                               hint="start at a parameter value away from a fold")
    if t[-1] * (b - a) < 0:
        t = -t
    return hb, tr, w, t, (a, b), tied_idx


def _torus_events(tr, stab, o, wa, ta, exa, tn, exn, h) -> list[tuple]:
    """Folds and stability changes over the step from (wa, ta, exponents exa) to (tn, exn), located:
    ``[(s, kind, w, t), ...]`` sorted by arclength."""
    found = []
    if o.detect:
        if np.sign(tn[-1]) != np.sign(ta[-1]) and ta[-1] != 0:
            found.append("fold")
        if (exa is not None and exn is not None and exa.unstable_count != exn.unstable_count
                and "fold" not in found):  # at a fold a real exponent crosses 0: the fold is that point
            found.append("stability_change")
    located = []
    for kind in found:
        if kind == "fold":
            ga, gb = ta[-1], tn[-1]

            def g(s):
                wv, tv, _, _ = tr.correct(wa + s * ta, ta)
                return (tv[-1], (wv, tv)) if wv is not None else (0.0, None)
        else:
            rank = min(exa.unstable_count, exn.unstable_count)
            ga, gb = float(exa.exponents.real[rank]), float(exn.exponents.real[rank])

            def g(s, rank=rank):
                wv, tv, _, _ = tr.correct(wa + s * ta, ta)
                if wv is None:
                    return 0.0, None
                return float(stab(wv).exponents.real[rank]), (wv, tv)
        if np.sign(ga) == np.sign(gb):
            continue
        res = _illinois(g, ga, gb, h, o.locate_tolerance)
        if res is not None:
            located.append((res[0], kind, res[1][0], res[1][1]))
    located.sort(key=lambda r: r[0])
    return located


def _torus_end(hb, tr, o, wa, ta, wn, h, lo, hi):
    """The torus on the parameter bound the step crossed, ``(s, w, t)``; None when it has none."""
    bound = hi if wn[-1] > hi else lo
    frac = (bound - wa[-1]) / (wn[-1] - wa[-1])
    try:
        cb, _ = hb.solve(wa[:-1] + frac * (wn[:-1] - wa[:-1]), tr.params(bound), tolerance=o.tolerance)
    except ConvergenceError:
        return None
    we = np.append(cb, bound)
    te = tr.tangent(we, ta)
    return frac * h, we, te if te is not None else ta


def _torus_result(hb, tr, parameter, pts, specials, status, message, tied_idx, ab, o, raise_on_failure):
    """The branch with its status (``inaccurate`` above the error tolerance), or the raised failure."""
    branch = QuasiPeriodicBranch.from_points(hb, parameter, pts, specials, status, message, tr.p0, tied_idx)
    branch = replace(branch, requested_range=ab, error_tolerance=o.error_tolerance,
                     stop_reason={"success": "reached_end"}.get(status, status))
    worst = float(np.max(branch.error_estimate))
    if status == "success" and worst > o.error_tolerance:
        i = int(np.argmax(branch.error_estimate))
        branch = replace(branch, status="inaccurate",
                         message=f"{message}; error estimate {worst:.2e} at {parameter} = {branch.parameter[i]:.8g} "
                                 f"exceeds error_tolerance = {o.error_tolerance:g} (raise harmonics)")
    if status == "failed" and raise_on_failure:
        raise ConvergenceError(message, reason=message.split(": ")[-1], parameter=float(pts[-1]["w"][-1]),
                               partial=branch, hint="reduce TorusContinuationOptions.min_step or raise harmonics")
    return branch
