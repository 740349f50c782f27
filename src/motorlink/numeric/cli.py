"""Command-line entry points of the numeric engine (``motorlink frc`` and ``motorlink backbone``).

``source`` is an oscillator TOML file (:mod:`motorlink.equations`) or the name of a built-in
example (``duffing``, ``mathieu``); the functions return the text (or JSON) the CLI prints.
"""
from __future__ import annotations

import json
import warnings

import numpy as np

from motorlink.errors import DesignError

__all__ = ["frc_command", "backbone_command", "load_problem", "parse_range", "parse_collocation", "parse_coordinates"]

EXAMPLES = ("duffing", "mathieu", "parametric_duffing")


def load_problem(source: str):
    """A PeriodicProblem from an oscillator TOML path or an example name."""
    from motorlink.numeric import problem as pr

    if source in EXAMPLES:
        return {"duffing": pr.duffing_example, "mathieu": pr.mathieu_example,
                "parametric_duffing": pr.parametric_duffing_example}[source]()
    return pr.problem_from_oscillator_file(source)


def parse_range(range_: str | tuple) -> tuple[float, float]:
    """``"A:B"`` -> (A, B)."""
    if isinstance(range_, (tuple, list)):
        a, b = range_
    else:
        parts = str(range_).split(":")
        if len(parts) != 2:
            raise DesignError(f"--range {range_!r}: expected START:END, e.g. 0.5:1.6")
        try:
            a, b = float(parts[0]), float(parts[1])
        except ValueError:
            raise DesignError(f"--range {range_!r}: START and END must be numbers") from None
    if not (np.isfinite(a) and np.isfinite(b)) or a == b:
        raise DesignError(f"--range {range_!r}: need finite START != END")
    return float(a), float(b)


def parse_collocation(spec):
    """``"N,D"`` (or a tuple) -> CollocationOptions(intervals=N, degree=D)."""
    from motorlink.numeric.options import CollocationOptions

    if spec is None:
        return None
    if isinstance(spec, str):
        try:
            n, d = (int(v) for v in spec.split(","))
        except ValueError:
            raise DesignError(f"--collocation {spec!r}: expected N,D (intervals, degree), e.g. 20,4") from None
    else:
        n, d = spec
    return CollocationOptions(intervals=int(n), degree=int(d))


def parse_coordinates(spec, problem) -> tuple[int, ...]:
    """``--coordinate`` values (state names or indices, each may be comma-separated) -> indices."""
    if spec is None:
        return (0,)
    items = [spec] if isinstance(spec, (str, int)) else list(spec)
    out: list[int] = []
    for item in items:
        for tok in str(item).split(","):
            tok = tok.strip()
            if not tok:
                continue
            if tok in problem.state_names:
                out.append(problem.state_names.index(tok))
                continue
            try:
                k = int(tok)
            except ValueError:
                raise DesignError(f"--coordinate {tok!r}: not a state of {problem.name}; states are "
                                  f"{list(problem.state_names)} (names or indices 0..{problem.nx - 1})") from None
            if not 0 <= k < problem.nx:
                raise DesignError(f"--coordinate {k}: must be in 0..{problem.nx - 1} (states {list(problem.state_names)})")
            out.append(k)
    if not out:
        raise DesignError(f"--coordinate {spec!r}: no state given")
    return tuple(dict.fromkeys(out))


def frc_command(source: str, parameter: str, range_, *, harmonics: int | None = None, collocation=None,
                as_json: bool = False, plot: str | None = None, coordinate=None, strict: bool = True) -> str:
    """``motorlink frc SOURCE --parameter NAME --range A:B [--harmonics H | --collocation N,D]``.

    Harmonic balance with H harmonics when ``harmonics`` is given, else collocation (default
    20 intervals of degree 4).  Peaks are located for every state in ``coordinate`` (names or
    indices; default the first state).  Returns the summary text, or JSON with ``as_json``; writes
    the figure to ``plot`` (PDF + PNG) when given.  With ``strict`` (the CLI), a branch whose status
    is not ``success`` (inaccurate, requested range not covered, failed) prints the result and then
    raises :class:`ConvergenceError`, so the command exits with status 1.
    """
    from motorlink.errors import ConvergenceError
    from motorlink.numeric.continuation import AccuracyWarning, frequency_response
    from motorlink.numeric.options import HarmonicBalanceOptions

    if harmonics is not None and collocation is not None:
        raise DesignError("give either --harmonics or --collocation, not both")
    problem = load_problem(source)
    a, b = parse_range(range_)
    problem.index(parameter)
    coords = parse_coordinates(coordinate, problem)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AccuracyWarning)  # the status and the exit code say it
        if harmonics is not None:
            frc = frequency_response(problem, parameter, (a, b), method="harmonic_balance", coordinate=coords,
                                     harmonic_balance=HarmonicBalanceOptions(harmonics=int(harmonics)))
        else:
            frc = frequency_response(problem, parameter, (a, b), method="collocation", coordinate=coords,
                                     collocation=parse_collocation(collocation))
    if plot:
        frc.plot(plot)
    out = json.dumps(frc.to_dict()) if as_json else frc.summary()
    if strict and frc.status != "success":
        print(out, flush=True)
        raise ConvergenceError(f"status {frc.status}: {frc.message}", reason=frc.status, partial=frc,
                               hint="the result above is printed for inspection; refine the discretisation "
                                    "(--collocation N,D or --harmonics H) or change the range")
    return out


def backbone_command(source: str, *, amplitude: float = 1.0, mode: int = 1, collocation=None,
                     as_json: bool = False, plot: str | None = None, zero: tuple[str, ...] = ()) -> str:
    """``motorlink backbone SOURCE [--amplitude A] [--mode K]``: the nonlinear normal mode ``mode``.

    ``mode`` counts from 1 (1 = the lowest linear mode), as every command does; the Python API
    :func:`motorlink.numeric.continuation.backbone` keeps its 0-based ``mode`` (0 = the lowest),
    so this passes ``mode - 1``. Parameters named in ``zero`` (e.g. damping and forcing
    amplitude) are set to zero first; for the built-in Duffing example ``c`` and ``F`` are
    zeroed automatically.
    """
    from motorlink.numeric.continuation import backbone

    if isinstance(mode, bool) or not isinstance(mode, int) or mode < 1:
        raise DesignError(f"--mode = {mode!r}: modes count from 1 (1 = the lowest linear mode); must be an "
                          "integer >= 1")
    problem = load_problem(source)
    if source == "duffing" and not zero:
        zero = ("c", "F")
    params = {z: 0.0 for z in zero}
    try:
        bb = backbone(problem, mode=mode - 1, amplitude_max=float(amplitude), params=params,
                      collocation=parse_collocation(collocation))
    except DesignError as exc:  # the API's 0-based mode named in its message: say it 1-based
        text = str(exc)
        if not text.startswith("backbone: mode = "):
            raise
        raise DesignError(f"--mode = {mode}: {text.split(': ', 2)[-1]} (modes count from 1)") from None
    if plot:
        bb.plot(plot)
    if as_json:
        d = bb.to_dict()
        d["linear_frequency"] = bb.linear_frequency
        d["mode"] = mode  # counted from 1, as --mode (the result's index bb.mode is mode - 1)
        return json.dumps(d)
    return bb.summary()
