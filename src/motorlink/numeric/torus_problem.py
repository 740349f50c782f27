"""Torus problems of oscillator files with two incommensurate tones (``motorlink frc FILE --quasi-periodic``).

:func:`torus_problem_from_oscillator_file` reads an oscillator TOML file (:mod:`motorlink.equations`)
whose excitation has two frequency PARAMETERS (``cos(Omega0*t)``, ``cos(Omega1*t)``, also
combinations such as ``cos((Omega0 - 2*Omega1)*t + phi)``) and builds the
:class:`~motorlink.numeric.problem.PeriodicProblem` with both forms of the right-hand side: ``rhs(t, x, p)``
for time integration and the hypertime form ``torus_rhs(theta, x, p)`` with every trigonometric
argument ``(k0 Omega0 + k1 Omega1) t + phi`` written ``k0 theta0 + k1 theta1 + phi``.
The command line (:func:`motorlink.cli.commands.numeric.qp_frc_command`) continues it
(:func:`~motorlink.numeric.qp_continuation.continue_torus`) and prints the
:class:`~motorlink.numeric.qp_results.QuasiPeriodicBranch`.
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import casadi as ca
import sympy as sp

from motorlink.equations import load_oscillator_file
from motorlink.errors import DesignError
from motorlink.numeric.problem import PeriodicProblem
from motorlink.symbolic.to_casadi import sympy_to_casadi

__all__ = ["torus_problem_from_oscillator_file", "DEFAULT_HARMONICS"]

#: Default truncation |k0| + |k1| <= H of ``frc FILE --quasi-periodic``.
DEFAULT_HARMONICS = 7


def _trig_arguments(exprs, t) -> list:
    return [fn.args[0] for e in exprs for fn in e.atoms(sp.cos, sp.sin) if fn.args[0].has(t)]


def _torus_names(path, rates, names: list[str], frequencies) -> tuple[str, str]:
    if frequencies is not None:
        if isinstance(frequencies, str):
            frequencies = [f.strip() for f in frequencies.split(",") if f.strip()]
        fr = tuple(str(f) for f in frequencies)
        if len(fr) != 2 or fr[0] == fr[1]:
            raise DesignError(f"--quasi-periodic {','.join(fr)!r}: name two different frequency parameters, "
                              "e.g. Omega0,Omega1")
        bad = [f for f in fr if f not in names]
        if bad:
            raise DesignError(f"{path}: torus frequencies {bad} are not parameters; parameters are {names}")
        return fr
    cands = sorted({str(s) for r in rates for s in r.free_symbols if str(s) in names})
    if len(cands) != 2:
        raise DesignError(f"{path}: the excitation depends on the parameters {cands} through t; a torus needs "
                          "exactly two frequency parameters (name them: --quasi-periodic Omega0,Omega1)")
    return cands[0], cands[1]


def torus_problem_from_oscillator_file(path: str | Path, *, frequencies: Sequence[str] | str | None = None,
                                       params: Mapping[str, float] | None = None) -> PeriodicProblem:
    """A PeriodicProblem with ``torus_rhs`` from an oscillator file with two excitation frequencies.

    Parameters
    ----------
    path : str or Path
        Oscillator TOML file.
    frequencies : (str, str) or "W0,W1", optional
        The two incommensurate frequency parameters (default: the two parameters that multiply t
        inside cos/sin).
    params : Mapping[str, float], optional
        Values overriding those of the file.

    Raises
    ------
    DesignError
        t outside cos/sin, an argument not of the form ``(k0 W0 + k1 W1) t + phi`` with integers
        k0, k1, a parameter without a value, or not exactly two frequency parameters.
    """
    osc = load_oscillator_file(path)
    t, states, rhs, psyms = osc.first_order()
    names = [str(s) for s in psyms]
    rhs = list(rhs)
    phase = sp.Dummy("phase")
    for e in rhs:
        rest = e.replace(lambda a: isinstance(a, (sp.cos, sp.sin)) and a.args[0].has(t), lambda a: a.func(phase))
        if rest.has(t):
            raise DesignError(f"{path}: the equations depend on t outside cos/sin ({sp.sstr(e)}); a torus needs "
                              "excitation cos((k0*W0 + k1*W1)*t + phi)")
    args = _trig_arguments(rhs, t)
    rates = [sp.expand(sp.diff(a, t)) for a in args]
    for a, r in zip(args, rates):
        if r.has(t):
            raise DesignError(f"{path}: trigonometric argument {a} is not linear in t")
    W = _torus_names(path, rates, names, frequencies)
    sym = {str(s): s for s in psyms}
    w0, w1 = sym[W[0]], sym[W[1]]
    th = sp.symbols("theta0 theta1", real=True)
    table = {}
    for a, r in zip(args, rates):
        k0, k1 = r.coeff(w0), r.coeff(w1)
        if sp.expand(r - k0 * w0 - k1 * w1) != 0 or not (k0.is_Integer and k1.is_Integer):
            raise DesignError(f"{path}: excitation frequency {r} of cos/sin({a}) is not k0*{W[0]} + k1*{W[1]} with "
                              "integers k0, k1; write it with the two base frequencies")
        table[a] = int(k0) * th[0] + int(k1) * th[1] + sp.expand(a - r * t)
    trhs = [e.replace(lambda a: isinstance(a, (sp.cos, sp.sin)) and a.args[0] in table,
                      lambda a: a.func(table[a.args[0]])) for e in rhs]
    if any(e.has(t) for e in trhs):
        raise DesignError(f"{path}: the hypertime form still depends on t; check the excitation terms")
    vals = {}
    missing = []
    over = dict(params or {})
    for k in over:
        if k not in names:
            raise DesignError(f"parameter {k!r} is not in {path}; parameters are {names}")
    for n in names:
        if n in over:
            vals[n] = float(over[n])
        elif n in osc.parameters:
            vals[n] = float(osc.parameters[n])
        else:
            missing.append(n)
    if missing:
        raise DesignError(f"{path}: parameters {missing} have no value; give them in [parameters]")
    for n in W:
        if not vals[n] > 0:
            raise DesignError(f"{path}: torus frequency {n} = {vals[n]!r}: must be > 0")
    f = sympy_to_casadi("rhs", [sp.Matrix(rhs)], [t, list(states), list(psyms)], ["t", "x", "p"], ["xdot"])
    ft = sympy_to_casadi("torus_rhs", [sp.Matrix(trhs)], [list(th), list(states), list(psyms)],
                         ["theta", "x", "p"], ["xdot"])
    n = len(states) // 2
    x = ca.SX.sym("x", len(states))
    unf = ca.Function("unfolding", [x], [ca.vertcat(ca.SX.zeros(n), x[n:])], ["x"], ["g"])
    return PeriodicProblem(f, len(states), tuple(names), vals, W[0], 1, tuple(str(s) for s in states), unf, n,
                           str(path), ft, tuple(W))
