"""Pseudo-arclength continuation of periodic orbits with bifurcation detection.

Works on any :class:`~motorlink.numeric.base.Discretization`.  Predictor along the tangent
(``ContinuationOptions.predictor = "tangent"``) or the cubic Hermite extrapolation through the last
two points and their tangents, moved along itself onto the corrector plane (``"hermite"``, error
O(h^4)), corrector on ``[R(w); t^T W (w - w_pred)] = 0`` (one CasADi call per Newton iteration
solves the bordered system for the correction AND the new tangent).  A first correction is final
when two independent estimates of the next one are below the tolerance: the quadratic rate
``2 K e^2`` with the largest Newton constant K measured on the branch, and the residual
contraction ``e |R(w_1)| / |R(w_0)|`` (one residual evaluation, margin 10); with the Hermite
predictor most points then cost one factorisation.  Adaptive steps (Newton count, tangent
angle), and on every accepted step the Floquet multipliers at the converged point and the test
functions

* fold (saddle-node): the parameter component of the tangent changes sign;
* peak: the slope of the first-harmonic amplitude of a chosen coordinate changes from + to -;
* branch point: a real multiplier crosses +1 without a fold, ``prod(mu - 1)``;
* period doubling: a real multiplier crosses -1, ``prod(mu + 1)``;
* Neimark-Sacker (kind ``"neimark_sacker"``): a complex pair leaves (or re-enters) the unit
  circle; returned as :class:`StabilityEdge` (a :class:`SpecialPoint` with ``mechanism``):

  - ``mechanism = "crossing"`` (damped system, ``|det M| < 1``): the pair crosses the circle
    transversally, the classical Neimark-Sacker (secondary Hopf, torus) bifurcation.  Test
    :func:`neimark_sacker_test`, ``|mu_(k+1)| - 1 - NS_BAND`` (k pairs outside on both sides).
  - ``mechanism = "krein_collision"`` (no damping, ``|det M| = 1``: conservative, volume-preserving
    or reversible systems).  The multipliers of the stable side sit ON the circle, so ``|mu| - 1``
    is ~0 (roundoff) all along it and useless as a test function.  A pair can leave the circle
    only by colliding with another multiplier and splitting into a complex quadruple
    ``mu, conj(mu), 1/mu, 1/conj(mu)``: the edge of a (combination) parametric resonance band,
    Nayfeh & Mook 1979 §5.7 (a Krein collision of multipliers of opposite signature in a
    Hamiltonian system).  No torus is born: it is NOT a classical Neimark-Sacker bifurcation.
    Test :func:`krein_collision_test`, the discriminant ``Re (log mu_a - log mu_b)^2`` of the two
    colliding multipliers: ``-(theta_a - theta_b)^2`` while both are on the circle, ``(2 log r)^2``
    after the split, with a simple zero at the collision (symmetric functions of an eigenvalue
    pair are smooth), so the edge is located as accurately as a fold even where the multipliers
    themselves carry noise (~1e-9 with shooting).

Each crossing is located by an Illinois (safeguarded secant, bracketing) iteration on the
arclength, every trial point being a strictly converged corrector (started from the cubic Hermite
interpolant of the step ends) with exact multipliers, so a fold parameter or a stability edge is
accurate to ~1e-9; an end point on the parameter bound is put exactly on it by Newton at fixed
parameter.  Amplitudes of all points are computed at the end in one vectorised call.  Branch
switching: at period doubling onto the period-2T branch (doubled mesh, tangent = the Floquet
eigenfunction with ``v(t + T) = -v(t)``), at branch points along the second kernel direction.
Backbone curves (nonlinear normal modes) continue the unforced, undamped orbits in the period,
starting from the linear mode.  A failed step keeps the branch so far.
"""
from __future__ import annotations

import math
import sys
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from motorlink.errors import ConvergenceError, DesignError
from motorlink.numeric.floquet import classify_multipliers, drop_trivial
from motorlink.numeric.options import CollocationOptions, ContinuationOptions
from motorlink.numeric.results import SpecialPoint

__all__ = [
    "continue_branch",
    "frequency_response",
    "backbone",
    "switch_branch",
    "StabilityEdge",
    "AccuracyWarning",
    "neimark_sacker_test",
    "krein_collision_test",
    "is_conservative",
    "NS_BAND",
    "CONSERVATIVE_TOLERANCE",
]

#: Tolerance band of the Neimark-Sacker test: a complex multiplier counts as outside the unit
#: circle when ``|mu| > 1 + NS_BAND`` (roundoff of |mu| on the circle is ~1e-13 with collocation).
NS_BAND = 1e-9

#: ``|log |det M|| <`` this at a stability edge: no damping (Liouville), the multipliers are on
#: the unit circle there and the edge is a collision of multipliers (``mechanism = "krein_collision"``).
CONSERVATIVE_TOLERANCE = 1e-7


@dataclass(frozen=True, eq=False)
class StabilityEdge(SpecialPoint):
    """A located Neimark-Sacker test zero (``kind = "neimark_sacker"``) with its mechanism.

    Attributes
    ----------
    mechanism : {"crossing", "krein_collision"}
        ``"crossing"``: a complex pair crosses the unit circle transversally (damped system:
        classical Neimark-Sacker / torus bifurcation).  ``"krein_collision"``: no damping
        (``|det M| = 1``), all multipliers on the unit circle at the edge; two of them collide and
        leave the circle as a complex quadruple (edge of a parametric / combination resonance
        instability band, Nayfeh & Mook 1979 §5.7), not a classical Neimark-Sacker bifurcation.
    log_det : float
        ``log |det M| = sum log |mu|`` at the point (0 without damping; ``-int tr(C M^-1) dt`` else).
    """

    mechanism: str = "crossing"
    log_det: float = float("nan")

    def __str__(self) -> str:
        what = ("Krein collision on the unit circle (conservative system: parametric instability edge)"
                if self.mechanism == "krein_collision" else "complex pair crosses the unit circle")
        return f"{self.kind} [{what}] at {self.parameter:.10g} (amplitude {self.first_harmonic[0]:.8g})"


def is_conservative(mult: np.ndarray | None, tol: float | None = None) -> bool:
    """``|log |det M|| = |sum log |mu|| < tol`` (default :data:`CONSERVATIVE_TOLERANCE`): no damping.

    By Liouville ``det M = exp(int_0^T tr J dt)``; it is 1 for undamped mechanical systems
    ``q'' + K(t) q + f(q) = F(t)``, where the multipliers come in pairs ``mu, 1/mu``.
    """
    if mult is None or len(mult) == 0:
        return False
    tol = CONSERVATIVE_TOLERANCE if tol is None else tol
    m = np.asarray(mult, dtype=complex).tolist()
    if 0 in m:
        return False
    return abs(math.fsum(math.log(abs(z)) for z in m)) < tol


def _pair_discriminants(mult) -> np.ndarray:
    m = np.asarray(mult, dtype=complex)
    up = m[m.imag > 1e-7 * np.maximum(1.0, np.abs(m))]
    L = np.log(up)
    return np.sort(((L[:, None] - L[None, :]) ** 2)[np.triu_indices(up.size, 1)].real)[::-1]


def krein_collision_test(mult: np.ndarray | None, rank: int = 0) -> float:
    """Collision test of multipliers on the unit circle: ``Re (log mu_a - log mu_b)^2``.

    Over all pairs (a, b) of the multipliers in the upper half plane the (rank+1)-th largest value
    (``rank`` pairs already split off on both sides of the step).  Two multipliers on the circle,
    ``e^{i theta_a}, e^{i theta_b}``, give ``-(theta_a - theta_b)^2 < 0``; after the collision the
    pair is ``r e^{i theta}, e^{i theta}/r`` (members of the quadruple with equal argument) and gives
    ``(2 log r)^2 > 0``.  The value is the discriminant of the pair, a smooth function of the
    monodromy matrix with a simple zero at the collision.  NaN without two such multipliers.

    Examples
    --------
    >>> krein_collision_test(np.exp(1j * np.array([1.9, -1.9, 1.8, -1.8]))) < 0       # on the circle
    True
    >>> q = 1.01 * np.exp(1.85j)                                                     # split off
    >>> krein_collision_test(np.array([q, q.conjugate(), 1 / q.conjugate(), 1 / q])) > 0
    True
    """
    if mult is None:
        return float("nan")
    vals = _pair_discriminants(mult)
    return float(vals[rank]) if vals.size > rank else float("nan")


def _stability_edge_test(ma, mb, ca_, cb_):
    """``(test(mult), ga, gb, mechanism)`` if a complex pair leaves / re-enters the circle between
    the step ends with multipliers ``ma``, ``mb`` (unstable-multiplier counts ``ca_``, ``cb_``), else None."""
    if ma is None or mb is None or ca_ is None or cb_ is None:
        return None
    if is_conservative(ma) and is_conservative(mb):
        rank = min(int(np.sum(_pair_discriminants(ma) > 0)), int(np.sum(_pair_discriminants(mb) > 0)))

        def fn(m, rank=rank):
            return krein_collision_test(m, rank)
        mech = "krein_collision"
    else:
        if ca_[2] == cb_[2]:
            return None
        rank = min(ca_[2], cb_[2])

        def fn(m, rank=rank):
            return neimark_sacker_test(m, rank)
        mech = "crossing"
    ga, gb = fn(ma), fn(mb)
    if not (np.isfinite(ga) and np.isfinite(gb)) or np.sign(ga) == np.sign(gb):
        return None  # e.g. a complex pair outside the circle merely turned real: no stability change
    return fn, ga, gb, mech


def neimark_sacker_test(mult: np.ndarray | None, rank: int = 0, band: float = NS_BAND) -> float:
    """Test function of a complex pair leaving the unit circle: ``|mu_(rank+1)| - 1 - band``.

    ``mu_(rank+1)`` is the (rank+1)-th largest in modulus of the complex multipliers with positive
    imaginary part (one per conjugate pair); ``rank`` pairs are outside the circle on both sides of
    the step.  Negative while that pair is inside the circle or ON it (conservative systems, where
    ``|mu| - 1`` alone is ~0 all along the stable side), positive once it is outside.  NaN when
    there are not ``rank + 1`` complex pairs.

    Examples
    --------
    >>> mu = np.exp(1j * np.array([0.3, -0.3, 1.1, -1.1]))          # stable, on the circle
    >>> neimark_sacker_test(mu) < 0
    True
    >>> q = 1.01 * np.exp(0.7j)                                      # after a Krein collision
    >>> neimark_sacker_test(np.array([q, q.conjugate(), 1 / q, 1 / q.conjugate()])) > 0
    True
    """
    if mult is None:
        return float("nan")
    r = sorted((abs(z) for z in np.asarray(mult, dtype=complex).tolist() if z.imag > 1e-7 * max(1.0, abs(z))),
               reverse=True)
    if len(r) <= rank:
        return float("nan")
    return float(r[rank] - 1.0 - band)


class _Progress:
    def __init__(self, enabled: bool | None, label: str) -> None:
        self.on = sys.stderr.isatty() if enabled is None else bool(enabled)
        self.label = label

    def update(self, npts: int, lam: float) -> None:
        if self.on:
            sys.stderr.write(f"\r{self.label}: {npts:5d} points, parameter = {lam:.6g}   ")
            sys.stderr.flush()

    def close(self) -> None:
        if self.on:
            sys.stderr.write("\n")


class _Tracer:
    """Corrector, tangent and test functions of one branch."""

    def __init__(self, disc, opts: ContinuationOptions, coordinates: tuple[int, ...]) -> None:
        self.d = disc.build()
        self.o = opts
        self.W = disc.weights
        self.coords = tuple(coordinates)
        self.p = disc.p_base
        self.n_trivial = 0
        if disc.problem.autonomous:
            self.n_trivial = 2 if getattr(disc, "mode", "") == "backbone" else 1
        #: Largest Newton constant ``e_{k+1} / e_k^2`` seen on this branch (None: none measured yet,
        #: so the first correctors always take a second iteration).
        self.newton_constant: float | None = None

    def norm(self, v: np.ndarray) -> float:
        return math.sqrt(float(np.dot(self.W * v, v)))

    def correct(self, wp: np.ndarray, t: np.ndarray, start: np.ndarray | None = None, strict: bool = False):
        """Corrector on the hyperplane through wp orthogonal to the arclength row t.

        Newton starts from ``start`` (default wp: a higher-order predictor on or near that plane).
        Returns ``(w, t_new, iterations, residual, why)``; w is None on failure.  A correction
        whose successor is predicted below the tolerance by the quadratic rate is accepted without
        one more iteration: ``e_{k+1} ~ e_k^3 / e_{k-1}^2`` from the last two corrections, or
        (``strict=False``, after the first one) when :meth:`_one_step_converged` says so (quadratic
        rate with the Newton constant measured on this branch AND residual contraction).  Special
        points are located with ``strict=True``.
        """
        d, o = self.d, self.o
        aux = d.aux(wp)
        tw = self.W * t
        w = (wp if start is None else start).copy()
        rn = np.inf
        prev = None
        wn = 1.0 + self.norm(w)
        for it in range(1, o.max_iterations + 1):
            try:
                dw, tn, rn = d.step(w, wp, tw, aux)
                if not np.all(np.isfinite(dw)):
                    d.check_finite(w)
            except ConvergenceError as exc:  # non-finite values (named) or a failed sparse LU
                return None, None, it, rn, str(exc).split("\nhint:")[0]
            if not np.all(np.isfinite(dw)):
                return None, None, it, rn, "singular Jacobian"
            w += dw
            e = self.norm(dw)
            lim = o.tolerance * wn
            if prev is not None and 1e-12 * wn < e and prev < 1e-3:
                k_new = e / prev**2
                self.newton_constant = k_new if self.newton_constant is None else max(self.newton_constant, k_new)
            if (e < lim or (prev is not None and e < 1e-3 and e < prev and e**3 < lim * prev**2)
                    or (prev is None and not strict and self._one_step_converged(w, aux, e, rn, lim))):
                tn = tn / self.norm(tn)
                if np.dot(tw, tn) < 0:
                    tn = -tn
                return w, tn, it, rn, ""
            if it > 2 and e > 1e3:
                return None, None, it, rn, "diverging Newton iteration"
            prev = e
        return None, None, o.max_iterations, rn, "no convergence"

    def _one_step_converged(self, w, aux, e, rn0, lim) -> bool:
        """Accept the first correction (size e, residual rn0 before it) without a second iteration?

        Two independent estimates of the next correction must both be below the tolerance: the
        quadratic rate ``2 K e^2`` (K: :attr:`newton_constant`, measured on this branch) and the
        residual contraction ``e |R(w)| / rn0`` (one residual evaluation at the new iterate), the
        latter with a margin of 10.
        """
        K = self.newton_constant
        if K is None or not (2.0 * K * e * e < lim) or not rn0 > 0:
            return False
        return e * self.d.residual_norm(w, aux) / rn0 < 0.1 * lim

    def tangent_at(self, w: np.ndarray, direction_row: np.ndarray) -> np.ndarray:
        _, tn, _ = self.d.step(w, w, self.W * direction_row, self.d.aux(w))
        tn = tn / self.norm(tn)
        return tn if np.dot(self.W * direction_row, tn) >= 0 else -tn

    def multipliers(self, w: np.ndarray, reuse: bool = False) -> np.ndarray:
        m = self.d.point_multipliers(w) if reuse else self.d.multipliers(w)
        return drop_trivial(m, self.n_trivial) if self.n_trivial else m

    def tests(self, w, t, mult) -> dict[str, float]:
        out = {"fold": float(t[-1])}
        for c in self.coords:
            out[f"peak:{c}"] = self.d.amplitude_slope(w, t, c)
        if mult is not None and len(mult):
            pd = bp = 1.0 + 0j
            for m in mult.tolist():
                pd *= m + 1.0
                bp *= m - 1.0
            out["period_doubling"] = pd.real
            out["branch_point"] = bp.real
            out["neimark_sacker"] = neimark_sacker_test(mult)
        return out

    def locate(self, wa, ta, h, fn, ga, gb, tol, wb=None, tb=None):
        """Illinois iteration on s in (0, h) for fn(w, t) = 0; returns (w, t, s).

        Every trial is a strict corrector on the plane ``ta . W (w - wa) = s``, started from the
        cubic Hermite interpolant of the step ends ``(wa, ta)``, ``(wb, tb)`` when these are given.
        """
        lo, hi, glo, ghi = 0.0, h, ga, gb
        side = 0
        best = None
        s_prev = None
        sig = self.norm(wb - wa) if wb is not None else 0.0

        def trial(s):
            start = _hermite_on_plane(self, wa, ta, wb, tb, sig, s / h, ta, s) if sig > 0 else None
            return self.correct(wa + s * ta, ta, start, strict=True)

        for _ in range(80):
            s = (lo * ghi - hi * glo) / (ghi - glo) if ghi != glo else 0.5 * (lo + hi)
            if not (lo < s < hi):
                s = 0.5 * (lo + hi)
            w, t, _, _, _ = trial(s)
            if w is None:
                s = 0.5 * (lo + hi)
                w, t, _, _, _ = trial(s)
                if w is None:
                    break
            g = fn(w, t)
            best = (w, t, s)
            if g == 0 or abs(hi - lo) < tol or (s_prev is not None and abs(s - s_prev) < tol):
                break
            s_prev = s
            if np.sign(g) == np.sign(ghi):
                hi, ghi = s, g
                if side == 1:
                    glo *= 0.5
                side = 1
            else:
                lo, glo = s, g
                if side == -1:
                    ghi *= 0.5
                side = -1
        return best


def _hermite_on_plane(tr, w0, t0, w1, t1, sig, x, ta, s):
    """Point of the cubic Hermite curve through ``w0`` (slope t0) at x = 0 and ``w1`` (slope t1)
    at x = 1 (chord ``sig``) that lies on the corrector plane ``ta . W (w - w_ref) = s`` with
    ``w_ref = w1`` for ``x > 1`` (extrapolation) and ``w_ref = w0`` else (interpolation); x is the
    first guess of its curve parameter (two scalar Newton steps on the plane equation move it
    along the curve)."""
    tw = tr.W * ta
    q0, q1, r0, r1 = float(np.dot(tw, w0)), float(np.dot(tw, w1)), sig * float(np.dot(tw, t0)), sig * float(np.dot(tw, t1))
    target = s + (q1 if x > 1 else q0)
    for _ in range(2):
        x2 = x * x
        x3 = x2 * x
        val = (2 * x3 - 3 * x2 + 1) * q0 + (x3 - 2 * x2 + x) * r0 + (3 * x2 - 2 * x3) * q1 + (x3 - x2) * r1 - target
        der = (6 * x2 - 6 * x) * (q0 - q1) + (3 * x2 - 4 * x + 1) * r0 + (3 * x2 - 2 * x) * r1
        if der == 0:
            break
        x -= val / der
    x2 = x * x
    x3 = x2 * x
    return (2 * x3 - 3 * x2 + 1) * w0 + ((x3 - 2 * x2 + x) * sig) * t0 + (3 * x2 - 2 * x3) * w1 + ((x3 - x2) * sig) * t1


def _predictor(tr, pts, h):
    """Start of the corrector for a step h from the last point: the cubic Hermite extrapolation
    through the last two points and their tangents, moved along it onto the corrector plane (error
    O(h^4) instead of the tangent predictor's O(h^2), so most correctors converge in one Newton
    iteration), or None (the tangent predictor) when there is no previous point or the step is
    much longer than the last one."""
    if len(pts) < 2:
        return None
    w0, t0, w1, t1 = pts[-2]["w"], pts[-2]["t"], pts[-1]["w"], pts[-1]["t"]
    sig = tr.norm(w1 - w0)
    if not (sig > 0 and h <= 1.6 * sig):
        return None
    return _hermite_on_plane(tr, w0, t0, w1, t1, sig, 1.0 + h / sig, t1, h)


class AccuracyWarning(UserWarning):
    """A branch is less accurate than ``ContinuationOptions.error_tolerance``, or it does not cover
    the requested range (its ``status`` says which)."""


def _closes_loop(tr, first, wa, wn, tn) -> bool:
    """The step wa -> wn passes the branch's first point going the same way (an isola or a closed
    branch): the chord comes within a quarter of its length of it, tangents aligned."""
    d = wn - wa
    dd = float(np.dot(tr.W * d, d))
    if not dd > 0 or float(np.dot(tr.W * first["t"], tn)) < 0.9:
        return False
    s = min(max(float(np.dot(tr.W * (first["w"] - wa), d)) / dd, 0.0), 1.0)
    return tr.norm(wa + s * d - first["w"]) < 0.25 * math.sqrt(dd)


def _accuracy(disc, ws, errors, a1s, coords, o) -> dict[str, Any] | None:
    """Refined-discretisation error check of a branch at a few points: the peak of each requested
    coordinate, the point with the largest per-point estimate, and both ends.  Returns
    ``{"estimate", "tolerance", "method", "points": [(parameter, error), ...]}`` or None when the
    discretisation has no refinement."""
    from motorlink.numeric.base import refined_error

    fine = disc.refined()
    if fine is None:
        return None
    idx = {0, len(ws) - 1}
    idx.update(int(np.argmax(a1s[:, c])) for c in coords)
    finite = np.where(np.isfinite(errors), errors, np.inf)
    idx.add(int(np.argmax(finite)))
    checked = refined_error(disc, ws, sorted(idx), tolerance=o.tolerance)
    method = {"collocation": f"vs collocation on {getattr(fine, 'N', '?')} intervals",
              "harmonic_balance": f"vs harmonic balance with H = {getattr(fine, 'H', '?')}",
              "shooting": "vs shooting with 100x tighter tolerances"}.get(disc.method, "vs a refined discretisation")
    est = max(e for _, e in checked) if checked else float("nan")
    return {"estimate": float(est), "tolerance": float(o.error_tolerance), "method": "refined check " + method,
            "points": [(float(ws[i, -1]), float(e)) for i, e in checked]}


def _on_boundary(disc, w, bound, tolerance):
    """The located end point w moved exactly onto the parameter bound (Newton at fixed parameter;
    the located point itself where that fails)."""
    wb = np.array(w, dtype=float)
    wb[-1] = bound
    try:
        wb, _ = disc.solve_fixed(wb, tolerance=tolerance)
    except ConvergenceError:
        return w
    wb[-1] = bound
    return wb


def continue_branch(
    disc,
    w0: np.ndarray,
    *,
    lam_range: tuple[float, float] = (-np.inf, np.inf),
    options: ContinuationOptions | None = None,
    tangent: np.ndarray | None = None,
    coordinate: int | tuple[int, ...] = 0,
    amplitude_max: float = np.inf,
    solve_first: bool = True,
    label: str = "continuation",
    raise_on_failure: bool = False,
    target: float | None = None,
):
    """Trace a branch of periodic orbits from ``w0`` (``[u, lam]``).

    Parameters
    ----------
    disc : Discretization
    w0 : ndarray (n + 1)
        Start (corrected at fixed lam first when ``solve_first``).
    lam_range : (float, float)
        The branch ends where lam leaves this interval (the end point is located on the boundary).
    options : ContinuationOptions
    tangent : ndarray, optional
        Initial tangent (branch switching); default the tangent with ``dlam/ds`` of sign
        ``options.direction``.
    coordinate : int or sequence of int
        States whose first-harmonic amplitude peaks are located ("peak" points, each with its
        ``coordinate``); the first one also defines ``amplitude_max``.
    amplitude_max : float
        Stop when that amplitude exceeds this value.
    raise_on_failure : bool
        Raise :class:`ConvergenceError` (with the branch in ``.partial``) instead of returning a
        result with ``status = "failed"``.
    target : float, optional
        The end of ``lam_range`` the branch is meant to reach (a frequency-response curve from
        start to end).  A branch that stops elsewhere (it turned back and left through the other
        end, or closed a loop) has ``status = "incomplete"`` and says so in ``stop_reason``.

    The result says why the branch stopped (``stop_reason``: ``"reached_end"``,
    ``"reached_amplitude"``, ``"turned_back"``, ``"left_range"``, ``"closed_loop"``,
    ``"max_points"`` or ``"failed"``), the range it covers, and its error estimate (per point, and
    the refined-discretisation check of ``options.error_tolerance``); ``status`` is ``"success"``
    only when the requested range is covered and the estimate is within tolerance.

    Returns
    -------
    FrequencyResponse
    """
    from motorlink.numeric.results import FrequencyResponse

    o = options or ContinuationOptions()
    coords = tuple(int(c) for c in np.atleast_1d(coordinate))
    for c in coords:
        if not 0 <= c < disc.nx:
            raise DesignError(f"coordinate = {c!r}: must be a state index in [0, {disc.nx - 1}]")
    coordinate = coords[0]
    tr = _Tracer(disc, o, coords)
    lo, hi = float(min(lam_range)), float(max(lam_range))
    w = np.array(w0, dtype=float)
    if solve_first:
        w, _ = disc.solve_fixed(w, tolerance=o.tolerance)
    if tangent is None:
        e = np.zeros(disc.n + 1)
        e[-1] = o.direction
        t = tr.tangent_at(w, e)
        switching = False
    else:
        t = np.asarray(tangent, dtype=float)
        t = t / tr.norm(t)
        switching = True
    pts: list[dict[str, Any]] = []
    specials: list = []

    track_amplitude = bool(np.isfinite(amplitude_max))

    def record(wv, tv, mult, special=False):
        # amplitudes of all points are computed at the end in one vectorised call; only the end
        # test on amplitude_max and the special points need the first harmonic now
        a1 = disc.first_harmonic(wv) if (track_amplitude or special) else None
        pts.append({"w": wv, "t": tv, "mult": mult, "a1": a1, "ptp": None})

    mult = tr.multipliers(w) if o.stability else None
    record(w, t, mult)
    tests = tr.tests(w, t, mult)
    counts = classify_multipliers(mult, NS_BAND) if mult is not None else None
    h = o.step
    status, message, stop_reason = "success", "reached the end of the parameter range", "reached_end"
    prog = _Progress(o.progress, label)
    first = True
    last_rn = float("nan")
    while True:
        if len(pts) >= o.max_points:
            status, message, stop_reason = "max_points", f"stopped at max_points = {o.max_points}", "max_points"
            break
        wa, ta = pts[-1]["w"], pts[-1]["t"]
        start = _predictor(tr, pts, h) if (o.predictor == "hermite" and not first) else None
        wn, tn, it, rn, why = tr.correct(wa + h * ta, ta, start)
        if wn is None and start is not None:  # a poor extrapolation must not cost more than the tangent
            wn, tn, it, rn, why = tr.correct(wa + h * ta, ta)
        if wn is not None and not first:
            cosang = float(np.dot(tr.W * ta, tn))
            if cosang < 0.97 and h > o.min_step * 4:
                wn = None
                why = f"tangent turned by {np.degrees(np.arccos(np.clip(cosang, -1, 1))):.1f} deg"
        if wn is None:
            h *= 0.5
            last_rn = rn
            if h < o.min_step:
                status, stop_reason = "failed", "failed"
                message = (f"step below minimum ({o.min_step:g}) at {disc.parameter} = {wa[-1]:.10g}: "
                           f"{why} (residual {rn:.3e})")
                break
            continue
        first_step = first
        first = False
        multn = tr.multipliers(wn, reuse=not o.exact_multipliers) if o.stability else None
        testn = tr.tests(wn, tn, multn)
        countn = classify_multipliers(multn, NS_BAND) if multn is not None else None
        found = []
        if o.detect and not (switching and first_step):
            if np.sign(testn["fold"]) != np.sign(tests["fold"]) and tests["fold"] != 0:
                found.append("fold")
            for c in tr.coords:
                if tests[f"peak:{c}"] > 0 >= testn[f"peak:{c}"]:
                    found.append(f"peak:{c}")
            if counts is not None and countn is not None:
                if countn[1] != counts[1]:
                    found.append("period_doubling")
                edge = _stability_edge_test(pts[-1]["mult"], multn, counts, countn)
                if edge is not None:
                    found.append("neimark_sacker")
                if countn[0] != counts[0] and "fold" not in found:
                    found.append("branch_point")
        # boundary / amplitude end
        end = None
        bound = None
        if not (lo <= wn[-1] <= hi):
            bound = hi if wn[-1] > hi else lo
            end = ("end", lambda wv, tv, b=bound: wv[-1] - b, wa[-1] - bound, wn[-1] - bound)
        elif track_amplitude and pts[-1]["a1"][coordinate] <= amplitude_max < disc.first_harmonic(wn)[coordinate]:
            end = ("end", lambda wv, tv: disc.first_harmonic(wv)[coordinate] - amplitude_max,
                   pts[-1]["a1"][coordinate] - amplitude_max, disc.first_harmonic(wn)[coordinate] - amplitude_max)
        located = []
        for kind in found:
            if kind == "neimark_sacker":
                edge_fn, ga, gb, mechanism = edge

                def fn(wv, tv, edge_fn=edge_fn):
                    return edge_fn(tr.multipliers(wv))
            else:
                ga, gb = tests[kind], testn[kind]

                def fn(wv, tv, kind=kind):
                    m = tr.multipliers(wv) if kind != "fold" and not kind.startswith("peak") else None
                    return tr.tests(wv, tv, m)[kind]
            res = tr.locate(wa, ta, h, fn, ga, gb, o.locate_tolerance, wn, tn)
            if res is not None:
                located.append((res[2], kind, res[0], res[1]))
        if end is not None:
            res = tr.locate(wa, ta, h, end[1], end[2], end[3], o.locate_tolerance, wn, tn)
            endpt = (res[2], "end", res[0], res[1]) if res is not None else None
            if endpt is not None and bound is not None and not disc.problem.autonomous:
                endpt = (endpt[0], "end", _on_boundary(disc, endpt[2], bound, o.tolerance), endpt[3])
        else:
            endpt = None
        located.sort(key=lambda r: r[0])
        stop_s = endpt[0] if endpt else np.inf
        for s, kind, wv, tv in located:
            if s > stop_s:
                continue
            mv = tr.multipliers(wv) if o.stability else None
            record(wv, tv, mv, special=True)
            coord = int(kind.split(":")[1]) if kind.startswith("peak:") else None
            common = dict(kind=kind.split(":")[0], parameter=float(wv[-1]), index=len(pts) - 1,
                          first_harmonic=pts[-1]["a1"], multipliers=mv, solution=wv, tangent=tv, coordinate=coord)
            if kind == "neimark_sacker":
                log_det = float(np.sum(np.log(np.abs(mv))))
                specials.append(StabilityEdge(**common, mechanism=mechanism, log_det=log_det))
            else:
                specials.append(SpecialPoint(**common))
        if endpt is not None:
            mv = tr.multipliers(endpt[2]) if o.stability else None
            record(endpt[2], endpt[3], mv)
            if bound is None:
                stop_reason, message = "reached_amplitude", f"reached amplitude_max = {amplitude_max:g}"
            elif target is not None and bound != target:
                stop_reason = "turned_back"
                message = (f"the branch turned back and left the range through {disc.parameter} = {bound:g}, "
                           f"not the requested end {target:g}")
            elif target is None and len(pts) > 2:
                stop_reason = "left_range"
                message = f"left the range at {disc.parameter} = {bound:g}"
            break
        if len(pts) > 4 and _closes_loop(tr, pts[0], wa, wn, tn):
            record(wn, tn, multn)
            stop_reason = "closed_loop"
            message = f"the branch closed a loop (returned to its first point) at {disc.parameter} = {wn[-1]:.6g}"
            break
        record(wn, tn, multn)
        tests, counts = testn, countn
        prog.update(len(pts), wn[-1])
        if it <= 3:
            h = min(h * 1.5, o.max_step)
        elif it >= 6:
            h = max(h * 0.6, o.min_step)
    prog.close()
    ws = np.array([q["w"] for q in pts])
    a1s, ptps = disc.amplitudes_many(ws)
    for q, a1, ptp in zip(pts, a1s, ptps):
        q["a1"], q["ptp"] = a1, ptp
    lam_all = ws[:, -1]
    covered = (float(lam_all.min()), float(lam_all.max()))
    if status == "success" and target is not None and stop_reason != "reached_end":
        status = "incomplete"
    errors = disc.error_estimates_many(ws)
    accuracy = _accuracy(disc, ws, errors, a1s, coords, o) if o.accuracy_check else None
    if accuracy is not None and not accuracy["estimate"] <= o.error_tolerance:
        if status in ("success", "incomplete"):
            status = "inaccurate"
        message += (f"; error estimate {accuracy['estimate']:.1e} > tolerance {o.error_tolerance:.0e} "
                    f"({accuracy['method']}): refine the discretisation")
    elif accuracy is None and status == "success":
        status = "unchecked"
        message += "; accuracy not checked (ContinuationOptions.accuracy_check = False)"
    if target is not None and stop_reason != "reached_end":
        message += f"; covered {disc.parameter} {covered[0]:.6g} .. {covered[1]:.6g} of the requested range"
    frc = FrequencyResponse.from_points(disc, pts, specials, status, message, o)
    frc.stop_reason = stop_reason
    frc.covered_range = covered
    frc.requested_range = (float(lam_range[0]), float(lam_range[1]))
    frc.error_estimates = errors
    frc.accuracy = accuracy
    frc.coordinates = coords
    if status in ("inaccurate", "incomplete"):
        warnings.warn(f"{label}: {message}", AccuracyWarning, stacklevel=2)
    if status == "failed" and raise_on_failure:
        raise ConvergenceError(message, reason=message.split(": ")[-1], parameter=float(pts[-1]["w"][-1]),
                               residual=last_rn, partial=frc, hint="reduce ContinuationOptions.min_step or refine the discretisation")
    return frc


def _make_disc(problem, parameter, params, method, collocation, harmonic_balance, shooting):
    from motorlink.numeric.solvers import make_discretization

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
):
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
        from dataclasses import replace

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
):
    """Backbone curve (nonlinear normal mode) of the unforced, undamped system.

    The autonomous problem ``x' = f(0, x, p)`` (pass the problem with its forcing and damping
    parameters set to zero; a forced problem is made autonomous by evaluating at ``t = 0`` with
    ``params``) is continued in the period from the linear mode ``mode`` (sorted by frequency)
    until the first-harmonic amplitude of ``coordinate`` reaches ``amplitude_max``.

    Returns
    -------
    Backbone
    """
    import casadi as ca

    from motorlink.numeric.collocation import CollocationDiscretization
    from motorlink.numeric.problem import PeriodicProblem
    from motorlink.numeric.results import Backbone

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
                  step: float | None = None, direction: int = 1):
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
    from dataclasses import replace

    from motorlink.numeric.collocation import CollocationDiscretization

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
