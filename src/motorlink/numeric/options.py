"""Options of the periodic-steady-state solvers (frozen, validated dataclasses).

All defaults of :mod:`motorlink.numeric` live here, in one place: collocation mesh,
harmonic-balance truncation, Newton and pseudo-arclength continuation settings.
Every option set validates itself in ``__post_init__`` and raises
:class:`motorlink.errors.DesignError` naming the field, the value and the allowed range.
"""
from __future__ import annotations

from dataclasses import dataclass

from motorlink.errors import DesignError

__all__ = [
    "CollocationOptions",
    "HarmonicBalanceOptions",
    "ShootingOptions",
    "ContinuationOptions",
]


def _check(problems: list[str], cond: bool, msg: str) -> None:
    if not cond:
        problems.append(msg)


@dataclass(frozen=True)
class CollocationOptions:
    """Orthogonal collocation on a uniform mesh of the (scaled) period.

    Parameters
    ----------
    intervals : int
        Number of mesh intervals N (>= 2).
    degree : int
        Collocation degree d (1..9, CasADi's collocation points): number of collocation points per interval.
    scheme : {"legendre", "radau"}
        Gauss-Legendre points (superconvergent, order 2d at mesh points) or Radau IIA.
    linear_solver : {"auto", "sparse", "condensed", "levels"}
        Newton linear algebra: one CasADi call with a sparse LU of the bordered system ("sparse"),
        condensation of the interval unknowns (batched dense solves, cyclic recursion on the
        mesh values, bordered (nx+1) system), which also yields the monodromy matrix of every
        Newton iterate ("condensed"), or block elimination over the levels of the state-coupling
        graph, which keeps the bands of sparse (chain, mesh) systems (:mod:`.levels`; cost linear in
        the number of states).  "auto" picks "levels" for nx >= 16 when the widest level holds at
        most a quarter of the states, else "condensed" for nx >= 8, else "sparse".
    """

    intervals: int = 20
    degree: int = 4
    scheme: str = "legendre"
    linear_solver: str = "auto"

    def __post_init__(self) -> None:
        p: list[str] = []
        _check(p, self.linear_solver in ("auto", "sparse", "condensed", "levels"),
               f"CollocationOptions.linear_solver = {self.linear_solver!r}: must be 'auto', 'sparse', 'condensed' "
               "or 'levels'")
        _check(p, isinstance(self.intervals, int) and self.intervals >= 2,
               f"CollocationOptions.intervals = {self.intervals!r}: must be an integer >= 2")
        _check(p, isinstance(self.degree, int) and 1 <= self.degree <= 9,
               f"CollocationOptions.degree = {self.degree!r}: must be an integer in 1..9")
        _check(p, self.scheme in ("legendre", "radau"),
               f"CollocationOptions.scheme = {self.scheme!r}: must be 'legendre' or 'radau'")
        if p:
            raise DesignError(p)


@dataclass(frozen=True)
class HarmonicBalanceOptions:
    """Harmonic balance with alternating frequency-time (AFT) evaluation.

    Parameters
    ----------
    harmonics : int
        Number of harmonics H of the response period (>= 1).
    samples : int or None
        Time samples per period of the AFT; default ``6 H + 4`` (exact for cubic terms).
    error_tolerance : float
        Target of the error estimate used by the automatic refinement of H.
    max_harmonics : int
        Largest H the refinement may use.
    linear_solver : {"auto", "sparse", "levels"}
        Newton linear algebra: CasADi's sparse LU of the bordered system, or block elimination
        over the levels of the state-coupling graph (:mod:`motorlink.numeric.levels`, cost linear in
        the number of states of a chain or mesh).  "auto" picks "levels" for nx >= 32 when the
        widest level holds at most a quarter of the states.
    stability : {"auto", "hill", "variational"}
        Floquet multipliers by Hill's method (eigenvalues of the dense Hill matrix of size
        nx (2H+1)) or from the monodromy of the variational equations over the HB orbit
        (collocation of ``dx' = J(t) dx`` with ``stability_intervals`` intervals of degree 4, eigenvalues
        of an nx x nx matrix).  "auto" picks "variational" for nx >= 16.
    stability_intervals : int
        Intervals of that collocation (>= 2; default 0: ``max(20, 8 H)``, multipliers to ~1e-6).
    """

    harmonics: int = 7
    samples: int | None = None
    error_tolerance: float = 1e-6
    max_harmonics: int = 60
    linear_solver: str = "auto"
    stability: str = "auto"
    stability_intervals: int = 0

    def __post_init__(self) -> None:
        p: list[str] = []
        _check(p, isinstance(self.harmonics, int) and self.harmonics >= 1,
               f"HarmonicBalanceOptions.harmonics = {self.harmonics!r}: must be an integer >= 1")
        if self.samples is not None:
            _check(p, isinstance(self.samples, int) and self.samples >= 2 * self.harmonics + 1,
                   f"HarmonicBalanceOptions.samples = {self.samples!r}: must be an integer >= 2H+1 = "
                   f"{2 * self.harmonics + 1}")
        _check(p, self.error_tolerance > 0,
               f"HarmonicBalanceOptions.error_tolerance = {self.error_tolerance!r}: must be > 0")
        _check(p, isinstance(self.max_harmonics, int) and self.max_harmonics >= self.harmonics,
               f"HarmonicBalanceOptions.max_harmonics = {self.max_harmonics!r}: must be >= harmonics")
        _check(p, self.linear_solver in ("auto", "sparse", "levels"),
               f"HarmonicBalanceOptions.linear_solver = {self.linear_solver!r}: must be 'auto', 'sparse' or 'levels'")
        _check(p, self.stability in ("auto", "hill", "variational"),
               f"HarmonicBalanceOptions.stability = {self.stability!r}: must be 'auto', 'hill' or 'variational'")
        _check(p, isinstance(self.stability_intervals, int) and (self.stability_intervals == 0 or self.stability_intervals >= 2),
               f"HarmonicBalanceOptions.stability_intervals = {self.stability_intervals!r}: must be 0 (automatic) "
               "or an integer >= 2")
        if p:
            raise DesignError(p)

    @property
    def n_samples(self) -> int:
        """AFT samples per period actually used."""
        return self.samples if self.samples is not None else 6 * self.harmonics + 4


@dataclass(frozen=True)
class ShootingOptions:
    """Single shooting with CVODES and forward sensitivities.

    Parameters
    ----------
    abstol, reltol : float
        Integrator tolerances (> 0).
    """

    abstol: float = 1e-11
    reltol: float = 1e-11

    def __post_init__(self) -> None:
        p: list[str] = []
        _check(p, self.abstol > 0, f"ShootingOptions.abstol = {self.abstol!r}: must be > 0")
        _check(p, self.reltol > 0, f"ShootingOptions.reltol = {self.reltol!r}: must be > 0")
        if p:
            raise DesignError(p)


@dataclass(frozen=True)
class ContinuationOptions:
    """Pseudo-arclength continuation settings.

    Parameters
    ----------
    step, min_step, max_step : float
        Initial, smallest and largest arclength step (weighted norm, see
        :mod:`motorlink.numeric.continuation`); ``0 < min_step <= step <= max_step``.
    max_points : int
        Largest number of branch points.
    tolerance : float
        Newton tolerance on the correction norm.
    max_iterations : int
        Newton iterations per corrector before the step is halved.
    locate_tolerance : float
        Arclength tolerance of the location of special points.
    stability : bool
        Compute Floquet multipliers at every point.
    detect : bool
        Detect and locate folds, peaks, branch points, period doubling and Neimark-Sacker points.
    direction : {+1, -1}
        Initial direction of the parameter.
    progress : bool or None
        Progress bar; None shows it only on a TTY.
    exact_multipliers : bool
        Recompute the monodromy at every converged point.  By default a condensed collocation
        reuses the monodromy of its last Newton iterate (error of the order of the last correction,
        ~1e-5; special points are always located with exact multipliers).
    predictor : {"tangent", "hermite"}
        Start of each corrector (default ``"hermite"``): the tangent (Euler) predictor ``w + h t`` (error O(h^2), about two
        Newton iterations per point), or the cubic Hermite extrapolation through the last two points
        and their tangents, moved onto the corrector plane (error O(h^4): most points converge in
        one verified Newton iteration, see :mod:`motorlink.numeric.continuation`).
    error_tolerance : float
        Largest accepted error estimate of a branch (relative amplitude, default 1e-4): the
        refined-discretisation comparison at a few points (each requested coordinate's peak, the
        point of largest per-point estimate, the ends; :func:`motorlink.numeric.base.refined_error`).
        A branch above it has ``status = "inaccurate"``.
    accuracy_check : bool
        Do that refined comparison (default True).  Without it the branch has per-point estimates
        only and its status says so (``"unchecked"``).
    """

    step: float = 0.05
    min_step: float = 1e-7
    max_step: float = 0.1
    max_points: int = 2000
    tolerance: float = 1e-10
    max_iterations: int = 8
    locate_tolerance: float = 1e-9
    stability: bool = True
    detect: bool = True
    direction: int = 1
    progress: bool | None = None
    exact_multipliers: bool = False
    predictor: str = "hermite"
    error_tolerance: float = 1e-4
    accuracy_check: bool = True

    def __post_init__(self) -> None:
        p: list[str] = []
        _check(p, 0 < self.min_step <= self.step <= self.max_step,
               f"ContinuationOptions step/min_step/max_step = {self.step!r}/{self.min_step!r}/"
               f"{self.max_step!r}: need 0 < min_step <= step <= max_step")
        _check(p, isinstance(self.max_points, int) and self.max_points >= 2,
               f"ContinuationOptions.max_points = {self.max_points!r}: must be an integer >= 2")
        _check(p, 0 < self.tolerance < 1e-2,
               f"ContinuationOptions.tolerance = {self.tolerance!r}: must be in (0, 1e-2)")
        _check(p, isinstance(self.max_iterations, int) and 1 <= self.max_iterations <= 100,
               f"ContinuationOptions.max_iterations = {self.max_iterations!r}: must be in 1..100")
        _check(p, self.locate_tolerance > 0,
               f"ContinuationOptions.locate_tolerance = {self.locate_tolerance!r}: must be > 0")
        _check(p, self.predictor in ("tangent", "hermite"),
               f"ContinuationOptions.predictor = {self.predictor!r}: must be 'tangent' or 'hermite'")
        _check(p, isinstance(self.error_tolerance, (int, float)) and 0 < self.error_tolerance < 1,
               f"ContinuationOptions.error_tolerance = {self.error_tolerance!r}: must be in (0, 1)")
        _check(p, self.direction in (1, -1),
               f"ContinuationOptions.direction = {self.direction!r}: must be +1 or -1")
        if p:
            raise DesignError(p)
