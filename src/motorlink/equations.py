"""Oscillator files: a small TOML format for sets of ordinary differential equations.

This module is neutral: the perturbation engine (:mod:`motorlink.perturbation`) and the
numeric engine (:mod:`motorlink.numeric`) both read the same files through it. It
implements no equation of the paper; it hands an :class:`OscillatorFile` (SymPy equations
in ``expr = 0`` form, parameter values, resonance relations and evaluation requests) to
the next stage, and :meth:`OscillatorFile.first_order` gives the first-order form
``x' = f(t, x, p)`` that a numerical integrator needs.

Format
------
::

    [system]
    coordinates = ["u"]
    equations = ["u'' + w0**2*u + eps*(2*mu*u' + alpha*u**3 - F*cos(Omega*t)) = 0"]

    [parameters]
    w0 = 1.0
    mu = 0.005
    alpha = 1.0
    F = 0.002
    eps = 1.0

    [resonance]
    detuning = "Omega = w0 + eps*sigma"          # or detunings = ["...", "..."]

    [[evaluate]]
    what = "frequency_response"
    sigma = {from = -0.5, to = 0.5, points = 201}

Rules
-----
* ``u'`` and ``u''`` are the first and second derivatives of coordinate ``u`` with respect
  to time ``t``; higher derivatives are not allowed.
* Expressions are read by the restricted parser :mod:`motorlink.expression_parser`
  (numbers, names, ``+ - * / **``, parentheses, ``u'``/``u''`` and the functions of
  :data:`~motorlink.expression_parser.FUNCTIONS`); nothing in a file is evaluated.
* Every other name in an equation must be a coordinate, ``t``, ``pi`` or a key of
  ``[parameters]`` (numbers). Names that appear only in ``[resonance]`` relations
  (detunings such as ``sigma``) need no value, but appear only multiplied by ``eps``.
  Reserved: :data:`RESERVED`, names starting with ``__``, ``<c>_dot`` and ``<c>_ddot``.
* The full format, with the ``[[evaluate]]`` vocabulary: ``docs/oscillator_files.md``.
* An equation is ``lhs = rhs`` (stored as ``lhs - rhs``) or an expression meaning ``= 0``.
* ``[resonance]`` holds ``detuning`` (one relation) or ``detunings`` (a list of relations
  holding at once), each ``"symbol = expression"``; other keys are kept as strings.
* ``[[evaluate]]`` tables are requests for the engine that reads the file; each needs a
  ``what`` key. The perturbation engine's vocabulary is documented in
  :mod:`motorlink.perturbation.response`.

Errors name the key (``system.equations[1]``, ``parameters.mu``) and the offending value.
"""
from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import sympy as sp

from .errors import DesignError
from .expression_parser import CONSTANTS, FUNCTIONS, expression_names, parse_equation, parse_expression

__all__ = [
    "OscillatorFile",
    "load_oscillator_file",
    "parse_oscillator_text",
    "parse_relation",
    "resolve_relations",
    "check_relation_names",
    "RESERVED",
    "TIME",
]

#: The time symbol of every oscillator file.
TIME = sp.Symbol("t", real=True)

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
#: Names a file cannot declare: the time, the functions and constants of the expression grammar.
#: (Names ``<c>_dot`` and ``<c>_ddot`` of a coordinate ``c`` are reserved too: the state symbols.)
RESERVED = frozenset({"t"} | set(FUNCTIONS) | set(CONSTANTS))
_RESERVED = RESERVED


def _symbol(name: str) -> sp.Symbol:
    return sp.Symbol(name, real=True)


@dataclass(frozen=True)
class OscillatorFile:
    """A parsed oscillator file.

    Attributes
    ----------
    coordinates : tuple of str
        Names of the generalised coordinates, in file order.
    equations : tuple of sympy.Expr
        One expression per equation, meaning ``expr = 0``; coordinate ``u`` appears as
        ``u(t)`` with ``Derivative(u(t), t)`` and ``Derivative(u(t), (t, 2))``.
    parameters : dict
        Parameter name -> float value.
    resonance : dict
        The ``[resonance]`` table (relations as strings).
    evaluate : tuple of dict
        The ``[[evaluate]]`` requests, in file order.
    source : pathlib.Path or None
        The file read (None for text).
    related : tuple of str
        Names without a value that are defined by a ``[resonance]`` relation (``Omega`` in
        ``"Omega = w0 + eps*sigma"``) and may appear in the equations.
    """

    coordinates: tuple[str, ...]
    equations: tuple[sp.Expr, ...]
    parameters: dict[str, float]
    resonance: dict[str, Any] = field(default_factory=dict)
    evaluate: tuple[dict[str, Any], ...] = ()
    source: Path | None = None
    related: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not self.coordinates:
            raise DesignError("system.coordinates is empty; list at least one coordinate name")
        if len(self.equations) != len(self.coordinates):
            raise DesignError(
                f"system.equations has {len(self.equations)} equations for {len(self.coordinates)} "
                f"coordinates {list(self.coordinates)}; they must be equal in number"
            )

    # ------------------------------------------------------------------ symbols
    @property
    def time(self) -> sp.Symbol:
        """The time symbol ``t``."""
        return TIME

    def coordinate_functions(self) -> list[sp.Function]:
        """``[u(t), ...]`` in coordinate order."""
        return [sp.Function(c, real=True)(TIME) for c in self.coordinates]

    def parameter_symbols(self) -> list[sp.Symbol]:
        """Parameter symbols in file order, then the names defined by resonance relations."""
        return [_symbol(n) for n in self.parameters] + [_symbol(n) for n in self.related]

    def symbol_values(self) -> dict[sp.Symbol, float]:
        """``{Symbol: value}`` of all parameters."""
        return {_symbol(n): float(v) for n, v in self.parameters.items()}

    def detunings(self) -> list[str]:
        """The resonance relations of ``[resonance]`` (``detuning`` or ``detunings``)."""
        res = self.resonance
        if "detunings" in res:
            return [str(x) for x in res["detunings"]]
        if "detuning" in res:
            d = res["detuning"]
            return [str(x) for x in d] if isinstance(d, list) else [str(d)]
        return []

    def state_equations(self) -> tuple[list[sp.Symbol], list[sp.Symbol], list[sp.Symbol], list[sp.Expr]]:
        """Equations with derivatives replaced by plain symbols.

        Returns ``(x, v, acc, exprs)``: displacement symbols (named like the coordinates),
        velocity symbols ``<c>_dot``, acceleration symbols ``<c>_ddot`` and the equations.
        """
        x = [_symbol(c) for c in self.coordinates]
        v = [_symbol(c + "_dot") for c in self.coordinates]
        a = [_symbol(c + "_ddot") for c in self.coordinates]
        funcs = self.coordinate_functions()
        rep: dict[Any, Any] = {}
        for f, xi, vi, ai in zip(funcs, x, v, a):
            rep[sp.Derivative(f, (TIME, 2))] = ai
            rep[sp.Derivative(f, TIME)] = vi
        exprs = []
        for eq in self.equations:
            e = eq.subs(rep)
            e = e.subs({f: xi for f, xi in zip(funcs, x)})
            exprs.append(e)
        return x, v, a, exprs

    def first_order(self) -> tuple[sp.Symbol, list[sp.Symbol], list[sp.Expr], list[sp.Symbol]]:
        """First-order form ``states' = rhs(t, states, params)``.

        Each equation is solved for the second derivatives (jointly: the equations must be
        linear in them, with a non-singular coefficient matrix).

        Returns
        -------
        t : Symbol
        states : list of Symbol
            ``[u, v, ..., u_dot, v_dot, ...]`` (displacements first, then velocities).
        rhs : list of Expr
            ``[u_dot, ..., u_ddot solved, ...]``.
        params : list of Symbol
            Parameter symbols in file order, then those defined only by a resonance
            relation (e.g. ``Omega``; the caller gives their values).

        Raises
        ------
        DesignError
            If a coordinate has no second derivative in any equation, an equation is not
            linear in the second derivatives, or they cannot be solved for.
        """
        x, v, a, exprs = self.state_equations()
        for c, ai in zip(self.coordinates, a):
            if not any(e.has(ai) for e in exprs):
                raise DesignError(
                    f"coordinate {c!r} has no second derivative {c}'' in system.equations; "
                    "every coordinate needs one"
                )
        for i, e in enumerate(exprs):
            for ai, c in zip(a, self.coordinates):
                if not e.has(ai):
                    continue
                try:
                    poly = sp.Poly(sp.expand(e), *a)
                except sp.PolynomialError:
                    poly = None
                if poly is None or poly.total_degree() > 1 or any(
                    coef.has(*a) for coef in poly.coeffs()
                ):
                    raise DesignError(
                        f"system.equations[{i}] = {sp.sstr(self.equations[i])!r} is not linear in the "
                        f"second derivative {c}''; write it as m*{c}'' + ... = 0"
                    )
        try:
            M, b = sp.linear_eq_to_matrix(exprs, a)
        except ValueError as exc:  # pragma: no cover - guarded above (SymPy's NonlinearError is a ValueError)
            raise DesignError(f"system.equations are not linear in the second derivatives: {exc}") from exc
        if sp.simplify(M.det()) == 0:
            raise DesignError(
                "system.equations cannot be solved for the second derivatives "
                f"{[c + chr(39) * 2 for c in self.coordinates]}: their coefficient matrix is singular"
            )
        sol = M.LUsolve(b)
        rhs = list(v) + [sp.simplify(s) if len(exprs) > 1 else s for s in sol]
        return TIME, list(x) + list(v), rhs, self.parameter_symbols()

    def summary(self) -> str:
        """A readable summary."""
        lines = [f"Oscillator file {self.source or '<text>'}: {len(self.coordinates)} coordinate(s) "
                 f"{', '.join(self.coordinates)}"]
        for i, e in enumerate(self.equations):
            lines.append(f"  eq[{i}]: {sp.sstr(e)} = 0")
        lines.append("  parameters: " + ", ".join(f"{k}={v:g}" for k, v in self.parameters.items()))
        if self.detunings():
            lines.append("  resonance: " + "; ".join(self.detunings()))
        if self.evaluate:
            lines.append("  evaluate: " + ", ".join(str(e.get("what")) for e in self.evaluate))
        return "\n".join(lines)

    __str__ = summary


# ---------------------------------------------------------------------- parsing
def _to_expr(text: str, key: str, coordinates: list[str], names: set[str],
             extra_ok: bool = False) -> sp.Expr:
    """Parse one expression with ``u'``/``u''`` notation by the restricted parser
    (:func:`motorlink.expression_parser.parse_expression`: nothing in the text is evaluated).

    ``extra_ok``: names outside ``names`` become real symbols (relations: detunings)."""
    local: dict[str, Any] = {"t": TIME}
    derivs: dict[str, tuple[sp.Expr, sp.Expr]] = {}
    for n in names:
        local[n] = _symbol(n)
    if extra_ok:
        for n in expression_names(text):
            if n.startswith("__") or n.endswith("__"):
                continue  # refused by the parser, with its column
            if n not in local and n not in coordinates:
                _check_name(n, key)
                local[n] = _symbol(n)
    for c in coordinates:
        f = sp.Function(c, real=True)(TIME)
        local[c] = f
        derivs[c] = (sp.Derivative(f, TIME), sp.Derivative(f, (TIME, 2)))
    expr = parse_expression(text, key=key, names=local, derivatives=derivs)
    if not isinstance(expr, sp.Expr):  # pragma: no cover - the grammar builds expressions only
        raise DesignError(f"{key} = {text!r} is not an expression")
    return expr


def _check_name(n: str, key: str) -> None:
    """Refuse a reserved name (:data:`RESERVED`), naming it."""
    if n in RESERVED or n.startswith("__"):
        why = ("the time" if n == "t" else "a function" if n in FUNCTIONS else "a constant" if n in CONSTANTS
               else "reserved")
        raise DesignError(f"{key}: {n!r} is {why} and cannot be used as a name; reserved names are "
                          f"{sorted(RESERVED)} and names starting with '__'")


def _equation(text: str, key: str, coordinates: list[str], names: set[str]) -> sp.Expr:
    """``lhs - rhs`` of one equation (restricted parser, nothing evaluated)."""
    local: dict[str, Any] = {"t": TIME}
    for n in names:
        local[n] = _symbol(n)
    derivs: dict[str, tuple[sp.Expr, sp.Expr]] = {}
    for c in coordinates:
        f = sp.Function(c, real=True)(TIME)
        local[c] = f
        derivs[c] = (sp.Derivative(f, TIME), sp.Derivative(f, (TIME, 2)))
    lhs, rhs = parse_equation(text, key=key, names=local, derivatives=derivs)
    return sp.expand(lhs - rhs) if rhs != 0 else lhs


_RELATION_FORM = ("a relation is 'SYMBOL = expression' with one symbol on the left, optionally times a "
                  "number ('Omega = w0 + eps*sigma', '3*Omega = w0 + eps*sigma', 'delta = 1 + eps*delta1'); "
                  "a combination resonance is solved for one frequency ('O1 = w0 - O2 + eps*sigma'); "
                  "names without a value (detunings) appear only multiplied by eps")


def parse_relation(text: str, *, key: str = "resonance.detuning",
                   names: set[str] | None = None) -> tuple[sp.Symbol, sp.Expr]:
    """Parse a relation ``"symbol = expression"`` (e.g. ``"Omega = w0 + eps*sigma"``).

    The left side may be a multiple of one symbol (``"3*Omega = w0 + eps*sigma"``); the
    relation is solved for that symbol. Names not in ``names`` become real symbols
    (detuning parameters such as ``sigma``). Parsed by the restricted parser: nothing in the
    text is evaluated.

    Returns
    -------
    (symbol, expression) with ``symbol = expression``.
    """
    if not isinstance(text, str) or text.count("=") != 1:
        raise DesignError(f"{key} = {text!r} is not one relation: {_RELATION_FORM}")
    lhs_s, rhs_s = text.split("=")
    allnames = set(names or ())
    lhs = _to_expr(lhs_s, key, [], allnames, extra_ok=True)
    rhs = _to_expr(rhs_s, key, [], allnames, extra_ok=True)
    syms = sorted(lhs.free_symbols, key=lambda s: s.name)
    if len(syms) != 1:
        raise DesignError(f"{key} = {text!r}: the left side has {len(syms)} symbols {[s.name for s in syms]}; "
                          f"{_RELATION_FORM}")
    s = syms[0]
    if not sp.expand(lhs).is_polynomial(s) or sp.Poly(lhs, s).degree() != 1 or sp.expand(lhs).subs(s, 0) != 0:
        raise DesignError(f"{key} = {text!r}: the left side {sp.sstr(lhs)} is not a multiple of {s.name}; "
                          f"{_RELATION_FORM}")
    if rhs.has(s):
        raise DesignError(f"{key} = {text!r}: {s.name} appears on both sides; {_RELATION_FORM}")
    # lhs = c*s with a number c != 0 (checked above): the unique solution is rhs/c, exactly (no
    # sympy.solve, whose checks import sympy.physics.units, about 0.3 s of a run's start)
    c = sp.Poly(lhs, s).LC()
    return s, sp.expand(rhs / c)


def resolve_relations(relations: list[tuple[sp.Symbol, sp.Expr]], *, key: str = "resonance") -> list[tuple[sp.Symbol, sp.Expr]]:
    """Substitute relations into one another until each right side uses no defined symbol.

    ``Omega = w2 + eps*s2`` with ``w2 = 2*w1 + eps*s1`` becomes ``Omega = 2*w1 + eps*(s1 + s2)``.
    The order of the list is kept.

    Raises
    ------
    DesignError
        A symbol defined twice, or a cycle (``a = b + eps*s``, ``b = a - eps*s``), naming them.
    """
    lhs = [s for s, _ in relations]
    dup = sorted({s.name for s in lhs if lhs.count(s) > 1})
    if dup:
        raise DesignError(f"{key}: {dup} defined by more than one relation")
    defs = dict(relations)
    done: dict[sp.Symbol, sp.Expr] = {}

    def resolve(s: sp.Symbol, path: list[sp.Symbol]) -> sp.Expr:
        if s in done:
            return done[s]
        if s in path:
            cyc = " -> ".join(z.name for z in path[path.index(s):] + [s])
            raise DesignError(f"{key}: the relations define {s.name} through itself ({cyc}); break the cycle")
        e = defs[s]
        deps = sorted((z for z in e.free_symbols if z in defs), key=lambda z: z.name)
        if deps:
            e = sp.expand(e.xreplace({z: resolve(z, path + [s]) for z in deps}))
        done[s] = e
        return e

    return [(s, resolve(s, [])) for s in lhs]


def check_relation_names(relations: list[tuple[sp.Symbol, sp.Expr]], eps: sp.Symbol, valued: set[str], *,
                         labels: list[str] | None = None) -> None:
    """Refuse a relation that names a symbol with no value outside the eps-terms.

    After :func:`resolve_relations`, every name of a right side is a parameter (a value), eps, or a
    detuning. A detuning is small by construction and may only appear multiplied by ``eps``: a
    name without a value in the O(1) part (``Omega = wo + eps*sigma`` with a typo ``wo``) would
    make a resonance relation that matches no natural frequency, and the forcing would be lost.
    """
    for j, (s, e) in enumerate(relations):
        e0 = sp.expand(e).subs(eps, 0)
        bad = sorted(z.name for z in e0.free_symbols if z.name not in valued and z != eps)
        if bad:
            where = labels[j] if labels else f"relation {s.name} = {sp.sstr(e)}"
            raise DesignError(
                f"{where} names {bad}, which have no value in [parameters] and are not defined by another "
                f"relation, outside the terms multiplied by {eps.name}; give them a value, correct the name, "
                f"or write them as detunings ({eps.name}*{bad[0]}); {_RELATION_FORM}")


def parse_oscillator_text(text: str, *, source: Path | None = None) -> OscillatorFile:
    """Parse the text of an oscillator file (see the module docstring for the format)."""
    where = str(source) if source else "<text>"
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DesignError(f"{where}: not valid TOML: {exc}") from exc
    allowed = {"system", "parameters", "resonance", "evaluate"}
    extra = sorted(set(data) - allowed)
    if extra:
        raise DesignError(f"{where}: unknown table(s) {extra}; allowed are {sorted(allowed)}")
    system = data.get("system")
    if not isinstance(system, dict):
        raise DesignError(f"{where}: missing [system] table with 'coordinates' and 'equations'")
    coords = system.get("coordinates")
    if not isinstance(coords, list) or not coords or not all(isinstance(c, str) for c in coords):
        raise DesignError(f"system.coordinates = {coords!r} must be a non-empty list of names")
    for c in coords:
        if not _NAME.match(c):
            raise DesignError(f"system.coordinates: {c!r} is not a name (letters, digits and _, not starting "
                              "with a digit)")
        _check_name(c, "system.coordinates")
    if len(set(coords)) != len(coords):
        raise DesignError(f"system.coordinates = {coords!r} has repeated names")
    eqs = system.get("equations")
    if not isinstance(eqs, list) or not eqs:
        raise DesignError(f"system.equations = {eqs!r} must be a non-empty list of strings")
    extra = sorted(set(system) - {"coordinates", "equations"})
    if extra:
        raise DesignError(f"[system]: unknown key(s) {extra}; allowed are ['coordinates', 'equations']")
    params = _checked_parameters(data.get("parameters", {}), coords)
    names = set(params)
    resonance = data.get("resonance", {})
    related, rels, texts, keys = _resonance_relations(resonance, coords, names)
    # a symbol defined by a resonance relation (e.g. Omega) may appear in the equations without a value
    equations = tuple(_equation(e, f"system.equations[{i}]", list(coords), names | set(related))
                      for i, e in enumerate(eqs))
    _check_relations_used(rels, texts, keys, equations)
    evaluate = _checked_evaluate(data.get("evaluate", []))
    return OscillatorFile(
        coordinates=tuple(coords),
        equations=equations,
        parameters=params,
        resonance=dict(resonance),
        evaluate=tuple(dict(e) for e in evaluate),
        source=source,
        related=tuple(related),
    )

def _checked_parameters(params_raw: object, coords: list[str]) -> dict[str, float]:
    """``[parameters]``: finite numbers under names that are neither coordinates nor their
    state symbols (``<c>_dot``, ``<c>_ddot``)."""
    if not isinstance(params_raw, dict):
        raise DesignError("[parameters] must be a table of name = number")
    params: dict[str, float] = {}
    for k, v in params_raw.items():
        if not _NAME.match(k):
            raise DesignError(f"parameters.{k}: not a name (letters, digits and _, not starting with a digit)")
        _check_name(k, f"parameters.{k}")
        if k in coords:
            raise DesignError(f"parameters.{k}: {k!r} is a coordinate and cannot be a parameter too")
        state = [c for c in coords if k in (c + "_dot", c + "_ddot")]
        if state:
            raise DesignError(f"parameters.{k}: {k!r} is reserved for the state symbol of coordinate "
                              f"{state[0]!r} ({state[0]}_dot, {state[0]}_ddot); choose another name")
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise DesignError(f"parameters.{k} = {v!r} must be a number")
        fv = float(v)
        if fv != fv or fv in (float("inf"), float("-inf")):
            raise DesignError(f"parameters.{k} = {v!r} must be finite")
        params[k] = fv
    return params


def _resonance_relations(resonance: object, coords: list[str], names: set[str]
                         ) -> tuple[list[str], list[tuple[sp.Symbol, sp.Expr]], list[str], list[str]]:
    """``[resonance]``: the relations ``symbol = expression`` (``detuning`` or ``detunings``),
    resolved and checked; returns ``(related names, relations, their texts, their keys)``."""
    if not isinstance(resonance, dict):
        raise DesignError("[resonance] must be a table")
    related: list[str] = []
    rels: list[tuple[sp.Symbol, sp.Expr]] = []
    texts: list[str] = []
    keys: list[str] = []
    if "detuning" in resonance and "detunings" in resonance:
        raise DesignError("[resonance] has both 'detuning' and 'detunings'; give one of them")
    for key in ("detuning", "detunings"):
        if key in resonance:
            vals = resonance[key] if isinstance(resonance[key], list) else [resonance[key]]
            for j, r in enumerate(vals):
                k_ = f"resonance.{key}" + (f"[{j}]" if isinstance(resonance[key], list) else "")
                for n in expression_names(r) if isinstance(r, str) else ():
                    if n in coords:
                        raise DesignError(f"{k_} = {r!r} names the coordinate {n!r}; relations hold between "
                                          "frequencies and parameters")
                s, e_ = parse_relation(r, key=k_, names=names)
                rels.append((s, e_))
                texts.append(r)
                keys.append(k_)
                if s.name not in names and s.name not in related:
                    related.append(s.name)
    if rels:
        resolved = resolve_relations(rels)
        eps_sym = _symbol("eps")
        check_relation_names(resolved, eps_sym, names | set(related),
                             labels=[f"{k_} = {t_!r}" for t_, k_ in zip(texts, keys)])
    return related, rels, texts, keys


def _check_relations_used(rels: list[tuple[sp.Symbol, sp.Expr]], texts: list[str], keys: list[str],
                          equations: tuple[sp.Expr, ...]) -> None:
    """Every symbol a relation defines appears in an equation or another relation."""
    if not rels:
        return
    used = set().union(*(e.free_symbols for e in equations))
    used |= set().union(*(e_.free_symbols for _, e_ in rels))
    for (s, _), t_, k_ in zip(rels, texts, keys):
        if s not in used:
            raise DesignError(f"{k_} = {t_!r} defines {s.name!r}, which appears in no equation and no other "
                              "relation: the resonance would not apply; correct the name")


def _checked_evaluate(evaluate: object) -> list[dict]:
    """``[[evaluate]]``: an array of tables, each with a string ``what``."""
    if not isinstance(evaluate, list) or not all(isinstance(e, dict) for e in evaluate):
        raise DesignError("[[evaluate]] must be an array of tables")
    for j, e in enumerate(evaluate):
        if "what" not in e or not isinstance(e["what"], str):
            raise DesignError(f"evaluate[{j}] needs a string key 'what' (e.g. what = \"frequency_response\")")
    return evaluate



def load_oscillator_file(path: str | Path) -> OscillatorFile:
    """Read an oscillator TOML file (see the module docstring for the format)."""
    p = Path(path)
    if not p.is_file():
        raise DesignError(f"oscillator file {str(p)!r} does not exist")
    return parse_oscillator_text(p.read_text(encoding="utf-8"), source=p)
