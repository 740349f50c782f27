"""The continuation algorithm: predictor -> corrector -> step control -> events -> recording.

:func:`continue_branch` runs the loop over the steps of :mod:`.predictor`, :mod:`.corrector` and
:mod:`.events`; the mutable state of one branch (its points, special points, the last test values,
the stop reason) lives in :class:`_Branch`, whose methods are the algorithm's steps.  The result is
assembled at the end (:meth:`_Branch.result`): amplitudes and error estimates of all points in one
vectorised call, the refined-discretisation accuracy check, the status.
"""
from __future__ import annotations

import math
import sys
import warnings
from typing import Any

import numpy as np

from motorlink.errors import ConvergenceError, DesignError
from motorlink.numeric.base import refined_error
from motorlink.numeric.continuation.corrector import _Tracer
from motorlink.numeric.continuation.events import (
    NS_BAND,
    detect,
    locate,
    locate_found,
    special_point,
)
from motorlink.numeric.continuation.predictor import predictor
from motorlink.numeric.floquet import classify_multipliers
from motorlink.numeric.options import ContinuationOptions
from motorlink.numeric.results import FrequencyResponse

__all__ = ["AccuracyWarning", "continue_branch"]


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


class _Branch:
    """State of one branch being traced and the steps of the algorithm (internal)."""

    def __init__(self, disc, tr, o, lam_range, amplitude_max, target, label) -> None:
        self.disc, self.tr, self.o = disc, tr, o
        self.lo, self.hi = float(min(lam_range)), float(max(lam_range))
        self.lam_range = lam_range
        self.coordinate = tr.coords[0]
        self.amplitude_max = amplitude_max
        self.track_amplitude = bool(np.isfinite(amplitude_max))
        self.target, self.label = target, label
        self.pts: list[dict[str, Any]] = []
        self.specials: list = []
        self.status, self.message, self.stop_reason = "success", "reached the end of the parameter range", "reached_end"
        self.last_rn = float("nan")
        self.tests: dict[str, float] = {}
        self.counts = None

    def record(self, wv, tv, mult, special=False) -> None:
        """Append a point; amplitudes of all points are computed at the end in one vectorised call,
        only the end test on amplitude_max and the special points need the first harmonic now."""
        a1 = self.disc.first_harmonic(wv) if (self.track_amplitude or special) else None
        self.pts.append({"w": wv, "t": tv, "mult": mult, "a1": a1, "ptp": None})

    def start(self, w, t) -> None:
        """Record the first point with its multipliers and test values."""
        mult = self.tr.multipliers(w) if self.o.stability else None
        self.record(w, t, mult)
        self.tests = self.tr.tests(w, t, mult)
        self.counts = classify_multipliers(mult, NS_BAND) if mult is not None else None

    def corrected_step(self, h: float, first: bool):
        """Predictor and corrector of a step h from the last point, with the tangent-angle check:
        ``(wn, tn, iterations, residual, why)``, wn None when the step is refused."""
        tr, o = self.tr, self.o
        wa, ta = self.pts[-1]["w"], self.pts[-1]["t"]
        start = predictor(tr, self.pts, h) if (o.predictor == "hermite" and not first) else None
        wn, tn, it, rn, why = tr.correct(wa + h * ta, ta, start)
        if wn is None and start is not None:  # a poor extrapolation must not cost more than the tangent
            wn, tn, it, rn, why = tr.correct(wa + h * ta, ta)
        if wn is not None and not first:
            cosang = float(np.dot(tr.W * ta, tn))
            if cosang < 0.97 and h > o.min_step * 4:
                wn = None
                why = f"tangent turned by {np.degrees(np.arccos(np.clip(cosang, -1, 1))):.1f} deg"
        return wn, tn, it, rn, why

    def end_event(self, wa, wn):
        """``(test, ga, gb, bound)`` when the step leaves the parameter range (bound: the end it
        crosses) or passes amplitude_max (bound None); None else."""
        disc, c, amax = self.disc, self.coordinate, self.amplitude_max
        if not (self.lo <= wn[-1] <= self.hi):
            bound = self.hi if wn[-1] > self.hi else self.lo
            return (lambda wv, tv, b=bound: wv[-1] - b), wa[-1] - bound, wn[-1] - bound, bound
        if self.track_amplitude and self.pts[-1]["a1"][c] <= amax < disc.first_harmonic(wn)[c]:
            return ((lambda wv, tv: disc.first_harmonic(wv)[c] - amax), self.pts[-1]["a1"][c] - amax,
                    disc.first_harmonic(wn)[c] - amax, None)
        return None

    def locate_end(self, end, wa, ta, h, wn, tn):
        """The located end point ``(s, "end", w, t)`` (moved exactly onto a parameter bound), or None."""
        fn, ga, gb, bound = end
        res = locate(self.tr, wa, ta, h, fn, ga, gb, self.o.locate_tolerance, wn, tn)
        if res is None:
            return None
        endpt = (res[2], "end", res[0], res[1])
        if bound is not None and not self.disc.problem.autonomous:
            endpt = (endpt[0], "end", _on_boundary(self.disc, endpt[2], bound, self.o.tolerance), endpt[3])
        return endpt

    def record_specials(self, located, stop_s, edge) -> None:
        """Record the located special points before the end of the branch (arclength stop_s)."""
        tr, o = self.tr, self.o
        for s, kind, wv, tv in located:
            if s > stop_s:
                continue
            mv = tr.multipliers(wv) if o.stability else None
            self.record(wv, tv, mv, special=True)
            self.specials.append(special_point(kind, wv, tv, mv, len(self.pts) - 1, self.pts[-1]["a1"], edge))

    def finish_at_end(self, endpt, bound) -> None:
        """Record the end point and say why the branch stopped there."""
        mv = self.tr.multipliers(endpt[2]) if self.o.stability else None
        self.record(endpt[2], endpt[3], mv)
        par, target = self.disc.parameter, self.target
        if bound is None:
            self.stop_reason, self.message = "reached_amplitude", f"reached amplitude_max = {self.amplitude_max:g}"
        elif target is not None and bound != target:
            self.stop_reason = "turned_back"
            self.message = (f"the branch turned back and left the range through {par} = {bound:g}, "
                            f"not the requested end {target:g}")
        elif target is None and len(self.pts) > 2:
            self.stop_reason = "left_range"
            self.message = f"left the range at {par} = {bound:g}"

    def events(self, h, wn, tn, switching_first: bool) -> bool:
        """Multipliers and test functions at the new point, detection and location of the special
        points and of the end over the step; records the point.  True when the branch ends here."""
        tr, o = self.tr, self.o
        wa, ta = self.pts[-1]["w"], self.pts[-1]["t"]
        multn = tr.multipliers(wn, reuse=not o.exact_multipliers) if o.stability else None
        testn = tr.tests(wn, tn, multn)
        countn = classify_multipliers(multn, NS_BAND) if multn is not None else None
        found, edge = ([], None)
        if o.detect and not switching_first:
            found, edge = detect(tr, self.tests, testn, self.counts, countn, self.pts[-1]["mult"], multn)
        end = self.end_event(wa, wn)
        located = locate_found(tr, found, edge, self.tests, testn, wa, ta, h, wn, tn, o.locate_tolerance)
        endpt = self.locate_end(end, wa, ta, h, wn, tn) if end is not None else None
        self.record_specials(located, endpt[0] if endpt else np.inf, edge)
        if endpt is not None:
            self.finish_at_end(endpt, end[3])
            return True
        if len(self.pts) > 4 and _closes_loop(tr, self.pts[0], wa, wn, tn):
            self.record(wn, tn, multn)
            self.stop_reason = "closed_loop"
            self.message = (f"the branch closed a loop (returned to its first point) at {self.disc.parameter} = "
                            f"{wn[-1]:.6g}")
            return True
        self.record(wn, tn, multn)
        self.tests, self.counts = testn, countn
        return False

    def run(self, switching: bool) -> None:
        """The loop over the steps, with step control (halving on a refused step, growth / shrinkage
        with the Newton count)."""
        o = self.o
        h = o.step
        prog = _Progress(o.progress, self.label)
        first = True
        while True:
            if len(self.pts) >= o.max_points:
                self.status, self.message, self.stop_reason = ("max_points", f"stopped at max_points = {o.max_points}",
                                                               "max_points")
                break
            wn, tn, it, rn, why = self.corrected_step(h, first)
            if wn is None:
                h *= 0.5
                self.last_rn = rn
                if h < o.min_step:
                    wa = self.pts[-1]["w"]
                    self.status, self.stop_reason = "failed", "failed"
                    self.message = (f"step below minimum ({o.min_step:g}) at {self.disc.parameter} = {wa[-1]:.10g}: "
                                    f"{why} (residual {rn:.3e})")
                    break
                continue
            first_step, first = first, False
            if self.events(h, wn, tn, switching and first_step):
                break
            prog.update(len(self.pts), wn[-1])
            if it <= 3:
                h = min(h * 1.5, o.max_step)
            elif it >= 6:
                h = max(h * 0.6, o.min_step)
        prog.close()

    def result(self, raise_on_failure: bool) -> FrequencyResponse:
        """Amplitudes and error estimates of all points, the accuracy check, the status; the result."""
        disc, o, pts = self.disc, self.o, self.pts
        ws = np.array([q["w"] for q in pts])
        a1s, ptps = disc.amplitudes_many(ws)
        for q, a1, ptp in zip(pts, a1s, ptps):
            q["a1"], q["ptp"] = a1, ptp
        lam_all = ws[:, -1]
        covered = (float(lam_all.min()), float(lam_all.max()))
        status, message, target = self.status, self.message, self.target
        if status == "success" and target is not None and self.stop_reason != "reached_end":
            status = "incomplete"
        errors = disc.error_estimates_many(ws)
        accuracy = _accuracy(disc, ws, errors, a1s, self.tr.coords, o) if o.accuracy_check else None
        if accuracy is not None and not accuracy["estimate"] <= o.error_tolerance:
            if status in ("success", "incomplete"):
                status = "inaccurate"
            message += (f"; error estimate {accuracy['estimate']:.1e} > tolerance {o.error_tolerance:.0e} "
                        f"({accuracy['method']}): refine the discretisation")
        elif accuracy is None and status == "success":
            status = "unchecked"
            message += "; accuracy not checked (ContinuationOptions.accuracy_check = False)"
        if target is not None and self.stop_reason != "reached_end":
            message += f"; covered {disc.parameter} {covered[0]:.6g} .. {covered[1]:.6g} of the requested range"
        frc = FrequencyResponse.from_points(disc, pts, self.specials, status, message, o)
        frc.stop_reason = self.stop_reason
        frc.covered_range = covered
        frc.requested_range = (float(self.lam_range[0]), float(self.lam_range[1]))
        frc.error_estimates = errors
        frc.accuracy = accuracy
        frc.coordinates = self.tr.coords
        if status in ("inaccurate", "incomplete"):
            warnings.warn(f"{self.label}: {message}", AccuracyWarning, stacklevel=3)
        if status == "failed" and raise_on_failure:
            raise ConvergenceError(message, reason=message.split(": ")[-1], parameter=float(pts[-1]["w"][-1]),
                                   residual=self.last_rn, partial=frc,
                                   hint="reduce ContinuationOptions.min_step or refine the discretisation")
        return frc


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
) -> FrequencyResponse:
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
    o = options or ContinuationOptions()
    coords = tuple(int(c) for c in np.atleast_1d(coordinate))
    for c in coords:
        if not 0 <= c < disc.nx:
            raise DesignError(f"coordinate = {c!r}: must be a state index in [0, {disc.nx - 1}]")
    tr = _Tracer(disc, o, coords)
    w = np.array(w0, dtype=float)
    if solve_first:
        w, _ = disc.solve_fixed(w, tolerance=o.tolerance)
    if tangent is None:
        e = np.zeros(disc.n + 1)
        e[-1] = o.direction
        t = tr.tangent_at(w, e)
    else:
        t = np.asarray(tangent, dtype=float)
        t = t / tr.norm(t)
    br = _Branch(disc, tr, o, lam_range, amplitude_max, target, label)
    br.start(w, t)
    br.run(switching=tangent is not None)
    return br.result(raise_on_failure)
