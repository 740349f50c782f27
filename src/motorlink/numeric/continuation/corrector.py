"""The corrector of the pseudo-arclength continuation: Newton on the predictor's hyperplane.

``[R(w); t^T W (w - w_pred)] = 0``, one call of the discretisation's bordered step per iteration
(the correction and the new tangent together).  A first correction is final when two independent
estimates of the next one are below the tolerance (:meth:`_Tracer._one_step_converged`).  The
tracer also holds the test functions evaluated at every accepted point.
"""
from __future__ import annotations

import math

import numpy as np

from motorlink.errors import ConvergenceError
from motorlink.numeric.continuation.events import neimark_sacker_test
from motorlink.numeric.floquet import drop_trivial
from motorlink.numeric.options import ContinuationOptions

__all__: list[str] = []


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
