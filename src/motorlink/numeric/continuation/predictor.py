"""Predictors of the pseudo-arclength continuation: the tangent, or the cubic Hermite extrapolation
through the last two points and their tangents moved along itself onto the corrector plane
(error O(h^4); most correctors then converge in one verified Newton iteration)."""
from __future__ import annotations

import numpy as np

__all__: list[str] = []


def hermite_on_plane(tr, w0, t0, w1, t1, sig, x, ta, s):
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


def predictor(tr, pts, h):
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
    return hermite_on_plane(tr, w0, t0, w1, t1, sig, 1.0 + h / sig, t1, h)


