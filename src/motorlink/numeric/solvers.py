"""Name registry of the periodic-orbit solvers and the one-orbit entry point.

``SOLVERS`` maps "collocation", "harmonic_balance" and "shooting" to their discretisation
classes so that the CLI can list and pick them; :func:`solve_orbit` computes one periodic orbit.
"""
from __future__ import annotations

import copy
import weakref
from typing import Any

from motorlink.errors import DesignError

__all__ = ["SOLVERS", "make_discretization", "solve_orbit", "list_solvers"]


def _registry() -> dict[str, Any]:
    from motorlink.numeric.collocation import CollocationDiscretization
    from motorlink.numeric.harmonic_balance import HarmonicBalanceDiscretization
    from motorlink.numeric.shooting import ShootingDiscretization

    return {"collocation": CollocationDiscretization, "harmonic_balance": HarmonicBalanceDiscretization,
            "shooting": ShootingDiscretization}


SOLVERS = ("collocation", "harmonic_balance", "shooting")

#: Built discretisations per problem (the CasADi Functions are built once per model and option set;
#: the parameter vector is an input of those Functions, so other parameter values get a shallow
#: copy of the built discretisation with its own ``p_base``).
_CACHE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def list_solvers() -> list[str]:
    """Names of the registered solvers."""
    return list(SOLVERS)


def make_discretization(problem, parameter, *, params=None, method: str = "collocation", collocation=None,
                        harmonic_balance=None, shooting=None):
    """The discretisation object of ``method`` for ``problem`` continued in ``parameter``."""
    reg = _registry()
    if method not in reg:
        raise DesignError(f"method = {method!r}: unknown solver; choose one of {list(SOLVERS)}")
    opts = {"collocation": collocation, "harmonic_balance": harmonic_balance, "shooting": shooting}[method]
    structure = (parameter, method, repr(opts))
    key = structure + (tuple(problem.param_vector(params)),)
    cache = _CACHE.setdefault(problem, {})
    if key not in cache:
        built = cache.get(structure)
        if built is None:
            built = cache[structure] = reg[method](problem, parameter, params=params, options=opts).build()
        disc = copy.copy(built)
        disc.p_base = problem.param_vector(params)
        if getattr(built, "levels", None) is not None:  # its factorisation is per copy
            disc.levels = copy.copy(built.levels)
        cache[key] = disc
    return cache[key]


def solve_orbit(problem, *, method: str = "collocation", params=None, guess=None, collocation=None,
                harmonic_balance=None, shooting=None, tolerance: float = 1e-10):
    """One periodic orbit of a forced problem at ``params`` (Newton from ``guess`` or from zero).

    Parameters
    ----------
    problem : PeriodicProblem
    method : {"collocation", "harmonic_balance", "shooting"}
    params : Mapping[str, float], optional
    guess : PeriodicOrbit, optional
        Warm start (samples are interpolated onto the new discretisation).

    Returns
    -------
    PeriodicOrbit
    """
    if problem.autonomous:
        raise DesignError("solve_orbit needs a forced problem; use backbone() for autonomous ones")
    problem.check_frequency(params)
    disc = make_discretization(problem, problem.frequency, params=params, method=method, collocation=collocation,
                               harmonic_balance=harmonic_balance, shooting=shooting).build()
    lam = problem.param_vector(params)[problem.index(problem.frequency)]
    samples = None
    if guess is not None:
        samples = (guess.t / guess.period, guess.x)
    w0 = disc.initial_guess(lam, samples)
    w, _ = disc.solve_fixed(w0, tolerance=tolerance)
    return disc.orbit(w)
