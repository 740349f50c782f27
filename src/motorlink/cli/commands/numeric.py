"""The numeric-engine commands: ``frc``, ``backbone`` and ``simulate``.

``frc`` / ``backbone`` of an oscillator TOML file (:mod:`motorlink.equations`) or a built-in
example (``duffing``, ``mathieu``, ``parametric_duffing``): continuation by collocation or harmonic
balance (:mod:`motorlink.numeric.continuation`); ``frc FILE --quasi-periodic`` continues a torus
(:mod:`motorlink.numeric.qp_continuation`). ``frc DESIGN --case`` is the frequency response of a
design's super-harmonic case (:func:`motorlink.analysis.design_response.paper_frequency_response`),
``frc DESIGN --quasi-periodic`` the design torus (:mod:`.torus`). ``simulate DESIGN`` integrates the
design (:func:`motorlink.analysis.design_response.simulate_design`). Each prints the result's
``summary()`` or its JSON.
"""
from __future__ import annotations

import argparse
import json
import warnings
from typing import Any, Sequence

import numpy as np

from ...analysis.design_response import paper_frequency_response, simulate_design, time_method
from ...design import load_design
from ...errors import ConvergenceError, DesignError
from ...limits import check_simulation
from ...model import build_system
from ...numeric import problem as pr
from ...numeric.continuation import AccuracyWarning, frequency_response
from ...numeric.continuation import backbone as backbone_branch
from ...numeric.options import CollocationOptions, HarmonicBalanceOptions
from ...numeric.problem import PeriodicProblem
from ...numeric.qp_continuation import TorusContinuationOptions, continue_torus
from ...numeric.torus_problem import (
    DEFAULT_HARMONICS,
    torus_problem_from_oscillator_file,
)
from ...progress import Progress
from ..common import check_csv, is_design, load, write_table
from ..tables import simulate_rows
from .torus import design_torus_command

__all__ = ["frc", "backbone", "simulate", "frc_command", "backbone_command", "qp_frc_command", "simulate_command",
           "load_problem", "parse_range", "parse_collocation", "parse_coordinates", "EXAMPLES"]

EXAMPLES = ("duffing", "mathieu", "parametric_duffing")


def load_problem(source: str) -> PeriodicProblem:
    """A PeriodicProblem from an oscillator TOML path or an example name."""
    if source in EXAMPLES:
        return {"duffing": pr.duffing_example, "mathieu": pr.mathieu_example,
                "parametric_duffing": pr.parametric_duffing_example}[source]()
    return pr.problem_from_oscillator_file(source)


def parse_range(range_: str | Sequence[float]) -> tuple[float, float]:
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


def parse_collocation(spec: str | Sequence[int] | None) -> CollocationOptions | None:
    """``"N,D"`` (or a tuple) -> CollocationOptions(intervals=N, degree=D)."""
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


def parse_coordinates(spec: str | int | Sequence[str | int] | None, problem: PeriodicProblem) -> tuple[int, ...]:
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


def frc_command(source: str, parameter: str, range_: str | Sequence[float], *, harmonics: int | None = None,
                collocation: str | Sequence[int] | None = None,
                as_json: bool = False, plot: str | None = None,
                coordinate: str | int | Sequence[str | int] | None = None, strict: bool = True) -> str:
    """``motorlink frc SOURCE --parameter NAME --range A:B [--harmonics H | --collocation N,D]``.

    Harmonic balance with H harmonics when ``harmonics`` is given, else collocation (default
    20 intervals of degree 4).  Peaks are located for every state in ``coordinate`` (names or
    indices; default the first state).  Returns the summary text, or JSON with ``as_json``; writes
    the figure to ``plot`` (PDF + PNG) when given.  With ``strict`` (the CLI), a branch whose status
    is not ``success`` (inaccurate, requested range not covered, failed) prints the result and then
    raises :class:`ConvergenceError`, so the command exits with status 1.
    """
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


def backbone_command(source: str, *, amplitude: float = 1.0, mode: int = 1,
                     collocation: str | Sequence[int] | None = None,
                     as_json: bool = False, plot: str | None = None, zero: tuple[str, ...] = ()) -> str:
    """``motorlink backbone SOURCE [--amplitude A] [--mode K]``: the nonlinear normal mode ``mode``.

    ``mode`` counts from 1 (1 = the lowest linear mode), as every command does; the Python API
    :func:`motorlink.numeric.continuation.backbone` keeps its 0-based ``mode`` (0 = the lowest),
    so this passes ``mode - 1``. Parameters named in ``zero`` (e.g. damping and forcing
    amplitude) are set to zero first; for the built-in Duffing example ``c`` and ``F`` are
    zeroed automatically.
    """
    if isinstance(mode, bool) or not isinstance(mode, int) or mode < 1:
        raise DesignError(f"--mode = {mode!r}: modes count from 1 (1 = the lowest linear mode); must be an "
                          "integer >= 1")
    problem = load_problem(source)
    if source == "duffing" and not zero:
        zero = ("c", "F")
    params = {z: 0.0 for z in zero}
    try:
        bb = backbone_branch(problem, mode=mode - 1, amplitude_max=float(amplitude), params=params,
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


def _state_index(problem: PeriodicProblem, state: str | int) -> int:
    names = list(problem.state_names)
    if str(state) in names:
        return names.index(str(state))
    try:
        i = int(state)
    except (TypeError, ValueError):
        i = -1
    if not 0 <= i < len(names):
        raise DesignError(f"--coordinate {state!r}: not a state; states are {names} (or indices 0..{len(names) - 1})")
    return i


def qp_frc_command(source: str, parameter: str | None, range_: str | Sequence[float] | None, *,
                   frequencies: str | None = None, harmonics: int | None = None,
                   collocation: str | Sequence[int] | None = None, as_json: bool = False, plot: str | None = None,
                   coordinate: Sequence[str | int] | None = None) -> str:
    """``motorlink frc FILE --quasi-periodic [W0,W1] --parameter NAME --range A:B [--harmonics H]``.

    Continues the quasi-periodic torus of an oscillator file
    (:func:`~motorlink.numeric.torus_problem.torus_problem_from_oscillator_file`) in NAME (default:
    the first torus frequency) with 2-D harmonic balance (H harmonics, default
    :data:`~motorlink.numeric.torus_problem.DEFAULT_HARMONICS`) and Hill stability; returns the
    :class:`~motorlink.numeric.qp_results.QuasiPeriodicBranch` summary or JSON; writes the figure to
    ``plot`` (peak-to-peak of the first state of ``coordinate``, a name or an index; default the first state).
    """
    if collocation is not None:
        raise DesignError("--quasi-periodic uses 2-D harmonic balance: give --harmonics H, not --collocation")
    if range_ is None:
        raise DesignError("frc FILE --quasi-periodic needs --range A:B", hint="e.g. --parameter Omega0 --range 0.6:2")
    auto = frequencies in (None, "", "auto")
    problem = torus_problem_from_oscillator_file(source, frequencies=None if auto else frequencies)
    parameter = parameter or problem.torus_frequencies[0]
    problem.index(parameter)
    state = _state_index(problem, coordinate[0]) if coordinate else 0
    a, b = parse_range(range_)
    H = DEFAULT_HARMONICS if harmonics is None else harmonics
    branch = continue_torus(problem, parameter, (a, b), options=TorusContinuationOptions(harmonics=int(H)))
    if plot:
        branch.plot(plot, coordinate=state)
    return branch.to_json() if as_json else branch.summary()


def simulate_command(design: Any, *, duration: float | None = None, no_motor: bool = False, plot: Any = None,
                     as_json: bool = False, model: str = "modal", modes: Sequence[int] | None = None) -> str:
    """``motorlink simulate DESIGN [--duration S] [--no-motor] [--plot FILE] [--json]``.

    Integrates the design from rest (:func:`~motorlink.analysis.design_response.simulate_design`,
    frozen matrices): by default the modal equations Eq. (36) with the 10 lowest modes (CVODES);
    ``model="full"``: the 24-DOF Eq. (34), by the exponential integrator of its split form where
    that holds the design (with the motor, no air-gap path; about 10x faster than CVODES, which
    follows the kHz modes the start from rest excites) and by CVODES elsewhere
    (:func:`~motorlink.analysis.design_response.time_method`); the two models agree to 1e-10 with
    all modes;
    writes the time history and labelled spectrum to ``plot`` when given and returns the
    :class:`~motorlink.analysis.design_response.DesignTimeResponse` summary (or JSON with the peaks
    and the decimated coupler-midpoint response).
    """
    if duration is not None:
        d = design if hasattr(design, "operating") else load_design(str(design))
        check_simulation(float(duration), 2000.0, float(d.operating.crank_speed), 0)  # >= 1 revolution
    if model == "modal" and modes is None:
        n = build_system(design, include_motor=not no_motor).dofmap.n_independent
        modes = tuple(range(1, min(10, n) + 1))
    method = time_method(design, include_motor=not no_motor, model=model) if model == "full" else "cvodes"
    resp = simulate_design(design, duration=duration, include_motor=not no_motor, model=model, modes=modes,
                           method=method)
    if plot:
        resp.plot(plot)
    if as_json:
        return json.dumps(resp.to_dict())
    return resp.summary()


# ---------------------------------------------------------------- the handlers
def _frc_design_case(args: argparse.Namespace) -> str:
    """``frc DESIGN --case 'k*Omega1 - omega<j>'``: harmonic balance beside multiple scales."""
    if not args.case:
        raise DesignError("frc DESIGN needs --case 'k*Omega1 - omega<j>' (a super-harmonic case of the design)",
                          hint="find the cases with `motorlink check DESIGN`, e.g. --case '6*Omega1 - omega1'")
    with Progress(3 if args.plot else 2) as bar:
        with bar.stage(f"loading {args.source}"):
            design = load(args.source)
        with bar.stage(f"frequency response of {args.case} by continuation"):
            res = paper_frequency_response(design, args.case, harmonics=args.harmonics)
        if args.plot:
            with bar.stage(f"figure {args.plot}"):
                res.plot(args.plot)
    return json.dumps(res.to_dict(), indent=2, default=float) if args.json else res.summary()


def frc(args: argparse.Namespace) -> str:
    """``motorlink frc SOURCE ...``: a design torus, a file torus, a design case or a file's curve."""
    if args.quasi_periodic and is_design(args.source):
        return design_torus_command(load(args.source), args.parameter, args.range, frequencies=args.quasi_periodic,
                                    harmonics=args.harmonics, collocation=args.collocation, as_json=args.json,
                                    plot=args.plot, lines=args.coordinate)
    if args.quasi_periodic:
        return qp_frc_command(args.source, args.parameter, args.range, frequencies=args.quasi_periodic,
                              harmonics=args.harmonics, collocation=args.collocation, as_json=args.json,
                              plot=args.plot, coordinate=args.coordinate)
    if is_design(args.source):
        return _frc_design_case(args)
    if not args.parameter or not args.range:
        raise DesignError("frc FILE needs --parameter NAME and --range A:B", hint="e.g. --parameter Omega --range 0.5:1.6")
    return frc_command(args.source, args.parameter, args.range, harmonics=args.harmonics, collocation=args.collocation,
                       as_json=args.json, plot=args.plot, coordinate=args.coordinate)


def backbone(args: argparse.Namespace) -> str:
    """``motorlink backbone SOURCE [--amplitude A] [--mode K] [--zero P,...]``."""
    zero = tuple(z for z in (args.zero or "").split(",") if z.strip())
    return backbone_command(  # --mode counts from 1; backbone_command refuses 0
        args.source, amplitude=args.amplitude, mode=args.mode, collocation=args.collocation, as_json=args.json,
        plot=args.plot, zero=zero,
    )


def simulate(args: argparse.Namespace) -> str:
    """``motorlink simulate DESIGN [--duration S] [--no-motor] [--plot FILE] [--json] [--csv FILE]``."""
    check_csv(args)
    out = simulate_command(args.design, duration=args.duration, no_motor=args.no_motor, plot=args.plot,
                           as_json=args.json or bool(args.csv))
    if args.csv:  # the labelled spectrum peaks
        written = write_table(args, simulate_rows(json.loads(out)))
        return out if args.json else written
    return out
