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

The package follows the problem / algorithm / options split of BifurcationKit: the problems
(:mod:`.problems`: frequency response, backbone, branch switching), the algorithm's steps
(:mod:`.predictor`, :mod:`.corrector`, :mod:`.events`: test functions, detection and location;
:mod:`.branch`: the loop with step control and the recording of the result) and the options
(:class:`~motorlink.numeric.options.ContinuationOptions`).
"""
from __future__ import annotations

from motorlink.numeric.continuation.branch import AccuracyWarning, continue_branch
from motorlink.numeric.continuation.events import (
    CONSERVATIVE_TOLERANCE,
    NS_BAND,
    StabilityEdge,
    is_conservative,
    krein_collision_test,
    neimark_sacker_test,
)
from motorlink.numeric.continuation.problems import (
    backbone,
    frequency_response,
    switch_branch,
)

__all__ = [
    "CONSERVATIVE_TOLERANCE",
    "NS_BAND",
    "AccuracyWarning",
    "StabilityEdge",
    "backbone",
    "continue_branch",
    "frequency_response",
    "is_conservative",
    "krein_collision_test",
    "neimark_sacker_test",
    "switch_branch",
]
