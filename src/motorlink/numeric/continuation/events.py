"""Test functions of the special points of a branch, their detection on a step, and their location.

Test functions (see :mod:`motorlink.numeric.continuation` for what each one detects): the fold
(parameter component of the tangent), the peak (slope of a coordinate's first-harmonic
amplitude), the branch point and period doubling (real multipliers crossing +1 / -1, counted by
:func:`~motorlink.numeric.floquet.classify_multipliers`), and the stability edge of a complex pair:
:func:`neimark_sacker_test` (damped systems) or :func:`krein_collision_test` (no damping,
:func:`is_conservative`).  :func:`detect` lists what changed sign over a step, :func:`locate` finds
a zero by an Illinois iteration on the arclength whose every trial is a strict corrector.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from motorlink.numeric.continuation.predictor import hermite_on_plane
from motorlink.numeric.results import SpecialPoint

__all__ = [
    "CONSERVATIVE_TOLERANCE",
    "NS_BAND",
    "StabilityEdge",
    "detect",
    "is_conservative",
    "krein_collision_test",
    "locate",
    "neimark_sacker_test",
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


def detect(tr, tests, testn, counts, countn, mult_a, mult_b) -> tuple[list[str], tuple | None]:
    """Special points between the step ends a (``tests``, ``counts``, multipliers ``mult_a``) and b.

    Returns ``(kinds, edge)``: the kinds whose test changed sign over the step (``"fold"``,
    ``"peak:<coordinate>"``, ``"period_doubling"``, ``"neimark_sacker"``, ``"branch_point"``) and the
    stability-edge test of :func:`_stability_edge_test` (or None).
    """
    found = []
    edge = None
    if np.sign(testn["fold"]) != np.sign(tests["fold"]) and tests["fold"] != 0:
        found.append("fold")
    for c in tr.coords:
        if tests[f"peak:{c}"] > 0 >= testn[f"peak:{c}"]:
            found.append(f"peak:{c}")
    if counts is not None and countn is not None:
        if countn[1] != counts[1]:
            found.append("period_doubling")
        edge = _stability_edge_test(mult_a, mult_b, counts, countn)
        if edge is not None:
            found.append("neimark_sacker")
        if countn[0] != counts[0] and "fold" not in found:
            found.append("branch_point")
    return found, edge


def locate_found(tr, found, edge, tests, testn, wa, ta, h, wn, tn, tol) -> list[tuple]:
    """Locate every detected kind over the step: ``[(s, kind, w, t), ...]`` sorted by arclength s
    (a kind whose location fails is left out)."""
    located = []
    for kind in found:
        if kind == "neimark_sacker":
            edge_fn, ga, gb, _ = edge

            def fn(wv, tv, edge_fn=edge_fn):
                return edge_fn(tr.multipliers(wv))
        else:
            ga, gb = tests[kind], testn[kind]

            def fn(wv, tv, kind=kind):
                m = tr.multipliers(wv) if kind != "fold" and not kind.startswith("peak") else None
                return tr.tests(wv, tv, m)[kind]
        res = locate(tr, wa, ta, h, fn, ga, gb, tol, wn, tn)
        if res is not None:
            located.append((res[2], kind, res[0], res[1]))
    located.sort(key=lambda r: r[0])
    return located


def special_point(kind, wv, tv, mv, index, a1, edge):
    """The :class:`SpecialPoint` (a :class:`StabilityEdge` for ``"neimark_sacker"``) of a located kind."""
    coord = int(kind.split(":")[1]) if kind.startswith("peak:") else None
    common = {"kind": kind.split(":")[0], "parameter": float(wv[-1]), "index": index, "first_harmonic": a1,
                  "multipliers": mv, "solution": wv, "tangent": tv, "coordinate": coord}
    if kind == "neimark_sacker":
        log_det = float(np.sum(np.log(np.abs(mv))))
        return StabilityEdge(**common, mechanism=edge[3], log_det=log_det)
    return SpecialPoint(**common)


def locate(tr, wa, ta, h, fn, ga, gb, tol, wb=None, tb=None):
    """Illinois iteration on s in (0, h) for fn(w, t) = 0; returns (w, t, s).

    Every trial is a strict corrector on the plane ``ta . W (w - wa) = s``, started from the
    cubic Hermite interpolant of the step ends ``(wa, ta)``, ``(wb, tb)`` when these are given.
    """
    lo, hi, glo, ghi = 0.0, h, ga, gb
    side = 0
    best = None
    s_prev = None
    sig = tr.norm(wb - wa) if wb is not None else 0.0

    def trial(s):
        start = hermite_on_plane(tr, wa, ta, wb, tb, sig, s / h, ta, s) if sig > 0 else None
        return tr.correct(wa + s * ta, ta, start, strict=True)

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


