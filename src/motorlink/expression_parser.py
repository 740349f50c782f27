"""A restricted parser for the expressions of oscillator files (nothing in the text is run).

Every equation and relation of an oscillator file (:mod:`motorlink.equations`) reaches
SymPy through :func:`parse_expression`: a tokeniser and a recursive-descent parser that
build SymPy objects directly. It never calls ``eval``, ``sympify`` or ``parse_expr`` on
the text, so an equation such as ``__import__('os').mkdir('x')`` is refused with the
position and the token, and has no effect.

Grammar (Python precedence; ``**`` binds to the right, ``-x**2 = -(x**2)``)::

    expression := term (("+" | "-") term)*
    term       := unary (("*" | "/") unary)*
    unary      := ("+" | "-") unary | power
    power      := atom ("**" unary)?
    atom       := NUMBER | NAME | NAME "'" | NAME "''" | FUNCTION "(" expression ")"
                  | "(" expression ")"

* ``NUMBER``: ``12``, ``0.5``, ``.5``, ``1e-3``, ``2.5E+4`` (integers exact, decimals as
  SymPy Floats with 15 digits, as ``sympy.parse_expr`` would make them);
* ``NAME``: a declared name (``names``: parameters, coordinates, ``t``), or ``pi``;
* ``u'`` and ``u''``: first and second time derivatives of a coordinate (``derivatives``);
* ``FUNCTION``: one of :data:`FUNCTIONS` with one argument.

Limits (each refusal names the limit): :data:`MAX_LENGTH` characters, :data:`MAX_DEPTH`
levels of nesting, integer literals of at most :data:`MAX_DIGITS` digits, numeric powers
whose exponent is at most :data:`MAX_EXPONENT` in size and whose exact value has at most
:data:`MAX_BITS` bits. Errors are :class:`ExpressionError` (a
:class:`~motorlink.errors.DesignError`, so a ``ValueError``) with the key, the column and
the offending token.
"""
from __future__ import annotations

import ast
import math
import re
from dataclasses import dataclass
from typing import Callable, Mapping

import sympy as sp

from .errors import DesignError

__all__ = [
    "ExpressionError",
    "parse_expression",
    "parse_equation",
    "FUNCTIONS",
    "CONSTANTS",
    "MAX_LENGTH",
    "MAX_DEPTH",
    "MAX_EXPONENT",
    "MAX_BITS",
    "MAX_DIGITS",
    "MAX_SUM_POWER",
    "expression_names",
]

#: Functions an expression may call (one argument each); all are exported to CasADi too.
FUNCTIONS: dict[str, Callable[[sp.Expr], sp.Expr]] = {
    "cos": sp.cos, "sin": sp.sin, "tan": sp.tan, "exp": sp.exp, "log": sp.log, "sqrt": sp.sqrt,
    "Abs": sp.Abs, "abs": sp.Abs, "cosh": sp.cosh, "sinh": sp.sinh, "tanh": sp.tanh,
    "asin": sp.asin, "acos": sp.acos, "atan": sp.atan,
}
#: Named constants.
CONSTANTS: dict[str, sp.Expr] = {"pi": sp.pi}

MAX_LENGTH = 20_000
MAX_DEPTH = 60
MAX_EXPONENT = 1000
MAX_BITS = 4096
MAX_DIGITS = 100
#: A power of a sum (expanded later) may have an integer exponent of at most this size.
MAX_SUM_POWER = 12


class ExpressionError(DesignError):
    """An expression of an oscillator file was refused (names the key, column and token)."""


_TOKEN = re.compile(
    r"""(?P<ws>\s+)
      | (?P<number>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)
      | (?P<name>[A-Za-z_][A-Za-z0-9_]*)
      | (?P<op>\*\*|[-+*/(),'=]|\^)
    """,
    re.VERBOSE,
)


@dataclass(frozen=True)
class _Tok:
    kind: str  # "number", "name", "op", "end"
    text: str
    pos: int


def _tokenise(text: str, fail) -> list[_Tok]:
    out: list[_Tok] = []
    i = 0
    while i < len(text):
        m = _TOKEN.match(text, i)
        if m is None:
            ch = text[i]
            hint = ""
            if ch in "[]{}":
                hint = " (brackets other than ( ) are not part of an expression)"
            elif ch in "\"":
                hint = " (no strings in an expression)"
            elif ch in ".":
                hint = " (attribute access is not allowed)"
            elif ch in "=<>!":
                hint = " (one '=' separates the two sides of an equation; no comparisons)"
            elif ch in "@%&|~:;":
                hint = " (allowed operators are + - * / ** and parentheses)"
            fail(i, ch, f"character {ch!r} is not allowed{hint}")
        kind = m.lastgroup
        if kind != "ws":
            out.append(_Tok(kind, m.group(), i))
        i = m.end()
    out.append(_Tok("end", "", len(text)))
    return out


def _int_bits(x: sp.Expr) -> int:
    """Bits of the numerator and denominator of an exact rational (0 for other numbers)."""
    if isinstance(x, sp.Rational):
        return int(x.p).bit_length() + int(x.q).bit_length()
    return 0


class _Parser:
    def __init__(self, text: str, key: str, names: Mapping[str, sp.Expr],
                 derivatives: Mapping[str, tuple[sp.Expr, sp.Expr]]):
        self.text, self.key = text, key
        self.names, self.derivatives = names, derivatives
        self.toks = _tokenise(text, self.fail)
        self.i = 0
        self.depth = 0

    # ------------------------------------------------------------------ helpers
    def fail(self, pos: int, token: str, why: str):
        col = pos + 1
        shown = self.text if len(self.text) <= 120 else self.text[:117] + "..."
        raise ExpressionError(f"{self.key} = {shown!r} cannot be parsed: at column {col} ({token!r}): {why}")

    @property
    def tok(self) -> _Tok:
        return self.toks[self.i]

    def take(self) -> _Tok:
        t = self.toks[self.i]
        self.i += 1
        return t

    def expect(self, text: str, why: str) -> _Tok:
        if self.tok.text != text or self.tok.kind == "end" and text:
            t = self.tok
            self.fail(t.pos, t.text or "end of text", why)
        return self.take()

    def call_text(self, start: int, paren: int) -> str:
        """The text of a call ``g(...)`` from ``start`` to its matching ')' (for messages)."""
        depth = 0
        for j in range(paren, min(len(self.text), paren + 200)):
            depth += {"(": 1, ")": -1}.get(self.text[j], 0)
            if depth == 0:
                return self.text[start:j + 1]
        return self.text[start:paren + 1] + "..."

    def enter(self, t: _Tok) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            self.fail(t.pos, t.text, f"nesting deeper than {MAX_DEPTH} levels")

    # ------------------------------------------------------------------ grammar
    def parse(self, equation: bool = False):
        if not self.text.strip():
            self.fail(0, "", "the expression is empty")
        e = self.expression()
        if equation:
            if self.tok.text == "=":
                self.take()
                if self.tok.kind == "end":
                    self.fail(self.tok.pos, "end of text", "nothing after '='")
                e = (e, self.expression())
            else:
                e = (e, sp.Integer(0))
        t = self.tok
        if t.text == "=":
            self.fail(t.pos, t.text, "only one '=' is allowed (an equation 'lhs = rhs', or an expression "
                      "meaning '= 0')" if equation else "'=' is not part of an expression")
        if t.kind != "end":
            if t.text == "(" or t.kind in ("name", "number"):
                self.fail(t.pos, t.text, "an operator is missing before this token (write 2*x, not 2x or 2 x)")
            if t.text == ")":
                self.fail(t.pos, t.text, "unbalanced ')'")
            if t.text == ",":
                self.fail(t.pos, t.text, "a ',' outside a function call (functions take one argument)")
            self.fail(t.pos, t.text, "unexpected token")
        return e

    def expression(self) -> sp.Expr:
        e = self.term()
        while self.tok.text in ("+", "-"):
            op = self.take().text
            rhs = self.term()
            e = e + rhs if op == "+" else e - rhs
        return e

    def term(self) -> sp.Expr:
        e = self.unary()
        while self.tok.text in ("*", "/"):
            op = self.take()
            rhs = self.unary()
            if op.text == "*":
                e = e * rhs
            else:
                if rhs == 0:
                    self.fail(op.pos, op.text, "division by zero")
                e = e / rhs
        return e

    def unary(self) -> sp.Expr:
        t = self.tok
        if t.text in ("+", "-"):
            self.take()
            self.enter(t)
            e = self.unary()
            self.depth -= 1
            return -e if t.text == "-" else e
        return self.power()

    def power(self) -> sp.Expr:
        base = self.atom()
        t = self.tok
        if t.text == "^":
            self.fail(t.pos, t.text, "'^' is not a power: write x**2")
        if t.text == "**":
            self.take()
            self.enter(t)
            ex = self.unary()
            self.depth -= 1
            return self.pow(base, ex, t)
        return base

    def pow(self, base: sp.Expr, ex: sp.Expr, t: _Tok) -> sp.Expr:
        if ex.is_number:
            try:
                size = abs(complex(ex))
            except (TypeError, ValueError):
                size = math.inf
            if not size <= MAX_EXPONENT:
                self.fail(t.pos, t.text, f"exponent {sp.sstr(ex)[:40]} is larger than {MAX_EXPONENT} in size")
            if base.is_number and isinstance(base, sp.Rational) and isinstance(ex, sp.Rational):
                bits = _int_bits(base) * abs(float(ex))
                if bits > MAX_BITS:
                    self.fail(t.pos, t.text, f"the power has about {int(bits)} bits (more than {MAX_BITS})")
            elif base.is_number and not isinstance(base, sp.Rational):
                # e.g. 1.5**900: a float power is bounded by float range
                try:
                    val = abs(complex(base)) ** abs(float(ex)) if complex(base) != 0 else 0.0
                except (OverflowError, TypeError, ValueError):
                    val = math.inf
                if not math.isfinite(val):
                    self.fail(t.pos, t.text, "the power overflows")
        out = base ** ex
        for p in ([out] if isinstance(out, sp.Pow) else []):
            if isinstance(p.base, sp.Add) and p.exp.is_Integer and abs(int(p.exp)) > MAX_SUM_POWER:
                self.fail(t.pos, t.text, f"a power of a sum with exponent {p.exp} (at most {MAX_SUM_POWER}: "
                          "it is expanded)")
        return out

    def atom(self) -> sp.Expr:
        t = self.tok
        if t.kind == "number":
            self.take()
            return self.number(t)
        if t.kind == "name":
            self.take()
            return self.name(t)
        if t.text == "(":
            self.take()
            self.enter(t)
            e = self.expression()
            self.depth -= 1
            self.expect(")", "expected ')' to close the '(' at column " + str(t.pos + 1))
            return e
        if t.kind == "end":
            self.fail(t.pos, "end of text", "the expression ends where a number, name or '(' is expected")
        if t.text == "'":
            self.fail(t.pos, t.text, "a prime (') must follow a coordinate name: u' or u''")
        self.fail(t.pos, t.text, "expected a number, a name or '('")
        raise AssertionError  # pragma: no cover

    def number(self, t: _Tok) -> sp.Expr:
        s = t.text
        if re.fullmatch(r"\d+", s):
            if len(s) > MAX_DIGITS:
                self.fail(t.pos, s[:20] + "...", f"integer with more than {MAX_DIGITS} digits")
            return sp.Integer(int(s))
        v = float(s)
        if not math.isfinite(v):
            self.fail(t.pos, s, "the number overflows (not finite)")
        if v == 0.0 and re.search(r"[1-9]", s.split("e")[0].split("E")[0]):
            self.fail(t.pos, s, "the number underflows to zero")
        return sp.Float(s, 15)

    def name(self, t: _Tok) -> sp.Expr:
        n = t.text
        if n.startswith("__") or n.endswith("__"):
            self.fail(t.pos, n, "names with double underscores are not allowed")
        if self.tok.text == "'":
            return self.derivative(t)
        if n in FUNCTIONS:
            if self.tok.text != "(":
                self.fail(t.pos, n, f"function {n} needs an argument in parentheses: {n}(...)")
            op = self.take()
            self.enter(op)
            arg = self.expression()
            self.depth -= 1
            if self.tok.text == ",":
                self.fail(self.tok.pos, ",", f"function {n} takes one argument")
            self.expect(")", f"expected ')' to close {n}( at column {op.pos + 1}")
            return FUNCTIONS[n](arg)
        if self.tok.text == "(":
            what = "a declared name, not a function" if n in self.names else "not an allowed function"
            self.fail(t.pos, self.call_text(t.pos, self.tok.pos), f"{n!r} is {what}; allowed functions are "
                      f"{sorted(FUNCTIONS)}")
        if n in self.names:
            return self.names[n]
        if n in CONSTANTS:
            return CONSTANTS[n]
        if n in self.derivatives:  # pragma: no cover - coordinates are in names
            return self.names[n]
        if n in ("lambda", "import", "for", "in", "if", "else", "not", "and", "or", "is", "def", "class",
                 "yield", "await", "async", "return", "while", "with", "global", "exec", "eval"):
            self.fail(t.pos, n, "Python keywords and statements are not part of an expression")
        known = sorted(self.names)
        self.fail(t.pos, n, f"undeclared name(s) [{n!r}]; give them a value in [parameters] (or make them "
                  f"coordinates); declared names are {known[:40]}" + (" ..." if len(known) > 40 else ""))
        raise AssertionError  # pragma: no cover

    def derivative(self, t: _Tok) -> sp.Expr:
        n = t.text
        primes = 0
        while self.tok.text == "'":
            self.take()
            primes += 1
        if n not in self.derivatives:
            self.fail(t.pos, n + "'" * primes, f"a prime (') follows {n!r}, which is not a coordinate "
                      f"{sorted(self.derivatives)}; write u' or u'' for the derivatives of coordinate u")
        if primes > 2:
            what = "third derivative" if primes == 3 else f"derivative of order {primes}"
            self.fail(t.pos, n + "'" * primes, f"{what} {n + chr(39) * primes} is not supported (at most {n}'')")
        return self.derivatives[n][primes - 1]


def parse_expression(text: str, *, key: str, names: Mapping[str, sp.Expr],
                     derivatives: Mapping[str, tuple[sp.Expr, sp.Expr]] | None = None) -> sp.Expr:
    """Parse one expression of an oscillator file into SymPy, evaluating nothing.

    Parameters
    ----------
    text : str
        The expression (one side of an equation or relation).
    key : str
        Where it comes from (``system.equations[0]``), for the error messages.
    names : mapping
        Declared name -> the SymPy object it stands for (parameters, coordinates, ``t``).
    derivatives : mapping, optional
        Coordinate name -> ``(first derivative, second derivative)`` objects, for ``u'``, ``u''``.

    Returns
    -------
    sympy.Expr

    Raises
    ------
    ExpressionError
        Anything outside the grammar of the module docstring, an undeclared name, or a limit
        exceeded; the message gives the key, the column and the token.
    """
    if not isinstance(text, str):
        raise ExpressionError(f"{key} = {text!r} must be a string")
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"{key}: the expression has {len(text)} characters, more than the limit {MAX_LENGTH}")
    expr = _Parser(text, key, names, derivatives or {}).parse()
    _check_sum_powers(expr, key)
    return expr


def parse_equation(text: str, *, key: str, names: Mapping[str, sp.Expr],
                   derivatives: Mapping[str, tuple[sp.Expr, sp.Expr]] | None = None) -> tuple[sp.Expr, sp.Expr]:
    """Parse ``"lhs = rhs"`` (or an expression meaning ``= 0``) into ``(lhs, rhs)``; as
    :func:`parse_expression` otherwise (columns count in the whole text)."""
    if not isinstance(text, str):
        raise ExpressionError(f"{key} = {text!r} must be a string like \"u'' + u = 0\"")
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"{key}: the equation has {len(text)} characters, more than the limit {MAX_LENGTH}")
    lhs, rhs = _Parser(text, key, names, derivatives or {}).parse(equation=True)
    for side in (lhs, rhs):
        _check_sum_powers(side, key)
    return lhs, rhs


def _check_sum_powers(expr: sp.Expr, key: str) -> None:
    for p in expr.atoms(sp.Pow):  # products of equal sums are combined into powers by SymPy
        if isinstance(p.base, sp.Add) and p.exp.is_Integer and abs(int(p.exp)) > MAX_SUM_POWER:
            raise ExpressionError(f"{key}: the expression holds a power of a sum with exponent {p.exp} "
                                  f"(at most {MAX_SUM_POWER}: it is expanded)")


def expression_names(text: str) -> list[str]:
    """The names (identifiers) in an expression, in order of appearance, without functions and
    constants. Only tokenises: nothing is parsed or evaluated."""
    out: list[str] = []
    for m in re.finditer(r"[A-Za-z_][A-Za-z0-9_]*", text if isinstance(text, str) else ""):
        start = m.start()
        if start > 0 and (text[start - 1].isdigit() or text[start - 1] == "."):
            continue  # the exponent of 1e-3 or a digit run
        n = m.group()
        if n not in FUNCTIONS and n not in CONSTANTS and n not in out:
            out.append(n)
    return out


# ---------------------------------------------------------------- srepr text of the derivation cache
#: SymPy constructors that ``srepr`` text may call (the derivation cache, :mod:`motorlink.symbolic.models`).
SREPR_CALLS: dict[str, Callable] = {
    name: getattr(sp, name) for name in (
        "Add", "Mul", "Pow", "Symbol", "Dummy", "Integer", "Rational", "Float", "Function", "Derivative",
        "Integral", "Tuple", "MutableDenseMatrix", "ImmutableDenseMatrix", "Abs", "sign", "Piecewise",
        "Eq", "Ne", "Lt", "Le", "Gt", "Ge", "And", "Or", "Not", "Max", "Min", "re", "im",
        "conjugate", "Heaviside", "DiracDelta", "KroneckerDelta", "StrictGreaterThan", "StrictLessThan",
        "GreaterThan", "LessThan", "Equality", "Unequality")
}
SREPR_CALLS.update(FUNCTIONS)
SREPR_CALLS["ExprCondPair"] = sp.functions.elementary.piecewise.ExprCondPair
#: Constants that ``srepr`` text names without a call.
SREPR_NAMES: dict[str, sp.Basic] = {"pi": sp.pi, "I": sp.I, "E": sp.E, "oo": sp.oo, "zoo": sp.zoo, "nan": sp.nan,
                                     "true": sp.true, "false": sp.false, "EulerGamma": sp.EulerGamma}


def read_srepr(text: str, *, key: str = "srepr") -> sp.Basic:
    """Rebuild a SymPy object from its ``sympy.srepr`` text without evaluating the text.

    The text is parsed by :func:`ast.parse` (which runs nothing) and walked: only calls of
    :data:`SREPR_CALLS` (and ``Function('f')(...)``), names of :data:`SREPR_NAMES`, literal
    strings, numbers, booleans, lists and tuples are accepted; anything else (attribute
    access, other names, lambdas, comprehensions, operators) raises :class:`ExpressionError`.
    """
    if not isinstance(text, str):
        raise ExpressionError(f"{key}: srepr text must be a string, got {type(text).__name__}")
    hit = _SREPR_MEMO.get(text)
    if hit is not None:
        return hit
    out = _read_srepr(text, key)
    if not isinstance(out, sp.Basic):  # a list or a number: mutable or cheap, not kept
        return out
    if len(_SREPR_MEMO) >= SREPR_MEMO_SIZE:
        _SREPR_MEMO.pop(next(iter(_SREPR_MEMO)))  # the oldest entry
    _SREPR_MEMO[text] = out
    return out


#: Texts :func:`read_srepr` keeps with what they built (SymPy objects are immutable), so that a
#: text read again (a warm run reads about 2 of 3 texts more than once) is not walked again.
SREPR_MEMO_SIZE = 4096
_SREPR_MEMO: dict[str, sp.Basic] = {}


def _read_srepr(text: str, key: str) -> sp.Basic:
    """:func:`read_srepr` without the memo: parse and walk ``text``."""
    try:
        tree = ast.parse(text, mode="eval")
    except (SyntaxError, ValueError, MemoryError, RecursionError) as exc:
        raise ExpressionError(f"{key}: not srepr text ({exc.__class__.__name__}: {exc})") from None

    def bad(node, why):
        raise ExpressionError(f"{key}: at column {getattr(node, 'col_offset', 0) + 1}: {why} "
                              f"({ast.dump(node)[:80]}); refused")

    def lit(node):
        if isinstance(node, ast.Constant) and isinstance(node.value, (str, int, float, bool)) or (
                isinstance(node, ast.Constant) and node.value is None):
            return node.value
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub) and isinstance(node.operand, ast.Constant) \
                and isinstance(node.operand.value, (int, float)) and not isinstance(node.operand.value, bool):
            return -node.operand.value
        if isinstance(node, (ast.List, ast.Tuple)):
            return [walk(e) for e in node.elts]
        return walk(node)

    def walk(node):
        if isinstance(node, ast.Call):
            f = node.func
            if isinstance(f, ast.Name):
                if f.id not in SREPR_CALLS:
                    bad(node, f"call of {f.id!r} is not a SymPy constructor of the whitelist")
                fn = SREPR_CALLS[f.id]
            elif isinstance(f, ast.Call) and isinstance(f.func, ast.Name) and f.func.id == "Function":
                fn = walk(f)  # Function('V_1') -> an undefined function class
            else:
                bad(node, "only calls of named SymPy constructors are allowed")
            args = [lit(a) for a in node.args]
            kw = {}
            for k in node.keywords:
                if k.arg is None or not isinstance(k.value, ast.Constant):
                    bad(node, "keyword arguments must be literals")
                kw[k.arg] = k.value.value
            if f is not None and isinstance(f, ast.Name) and f.id in ("Symbol", "Dummy", "Function"):
                if not args or not isinstance(args[0], str):
                    bad(node, f"{f.id} needs a name string")
            if isinstance(f, ast.Name) and f.id in ("Integer",) and not all(isinstance(a, int) for a in args):
                bad(node, "Integer needs an integer literal")
            return fn(*args, **kw)
        if isinstance(node, ast.Name):
            if node.id in SREPR_NAMES:
                return SREPR_NAMES[node.id]
            bad(node, f"name {node.id!r} is not a SymPy constant")
        if isinstance(node, ast.Constant) and isinstance(node.value, (str, int, float)):
            return node.value
        if isinstance(node, (ast.List, ast.Tuple)):
            return [walk(e) for e in node.elts]
        bad(node, f"{type(node).__name__} is not part of srepr text")

    try:
        return walk(tree.body)
    except ExpressionError:
        raise
    except RecursionError:
        raise ExpressionError(f"{key}: srepr text nested too deeply") from None
    except (TypeError, ValueError, AttributeError) as exc:
        raise ExpressionError(f"{key}: srepr text does not build a SymPy object: {exc}") from None
