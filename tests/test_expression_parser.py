"""The restricted parser of oscillator-file expressions (issue 12 §1): nothing in a file runs.

Injection payloads (attribute access, dunder names, lambda, comprehensions, calls of builtins,
very long and deeply nested input, huge exponents) must be refused with the position and the
token, and without side effects: each payload tries to create a sentinel directory, and the
test asserts that it does not exist afterwards. Legal expressions must give the same SymPy
objects as the SymPy parser did before (the reference here is SymPy's own constructors).
"""
from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from motorlink.equations import TIME, load_oscillator_file, parse_oscillator_text
from motorlink.errors import DesignError
from motorlink.expression_parser import (
    MAX_DEPTH,
    MAX_EXPONENT,
    MAX_LENGTH,
    ExpressionError,
    parse_expression,
    read_srepr,
)

x, y = sp.symbols("x y", real=True)
NAMES = {"x": x, "y": y, "t": TIME}


def parse(text: str) -> sp.Expr:
    return parse_expression(text, key="test", names=NAMES)


@pytest.mark.parametrize("text, expected", [
    ("x + 2*y", x + 2 * y),
    ("-x**2", -(x**2)),
    ("2**-1", sp.Rational(1, 2)),
    ("x**2**3", x**8),
    ("(x + y)/(x - y)", (x + y) / (x - y)),
    ("1e-3*x", sp.Float("1e-3") * x),
    (".5*x + 2.5E+1", sp.Float("0.5") * x + sp.Float("25.0")),
    ("cos(2*t) + sin(x) - exp(-y) + sqrt(x) + Abs(y) + tan(x) + log(y)",
     sp.cos(2 * TIME) + sp.sin(x) - sp.exp(-y) + sp.sqrt(x) + sp.Abs(y) + sp.tan(x) + sp.log(y)),
    ("pi*x", sp.pi * x),
    ("+x - -y", x + y),
    ("x/2/y", x / 2 / y),
])
def test_legal_expressions(text, expected):
    assert sp.simplify(parse(text) - expected) == 0


def test_names_that_sympy_would_have_read_as_constants_are_ordinary_names():
    """I, E, S, N, O, Q were SymPy objects under parse_expr; now they are the user's names."""
    names = {n: sp.Symbol(n, real=True) for n in ("I", "E", "S", "N", "O", "Q", "gamma", "beta", "lambda")}
    e = parse_expression("I + E + S + N + O + Q + gamma + beta + lambda", key="k", names=names)
    assert e == sum(names.values())
    assert not e.has(sp.I, sp.E)


def test_derivative_marks():
    u = sp.Function("u", real=True)(TIME)
    d = {"u": (sp.Derivative(u, TIME), sp.Derivative(u, (TIME, 2)))}
    e = parse_expression("u'' + 2*u' + u", key="k", names={"u": u, "t": TIME}, derivatives=d)
    assert e == sp.Derivative(u, (TIME, 2)) + 2 * sp.Derivative(u, TIME) + u
    with pytest.raises(ExpressionError, match="third derivative"):
        parse_expression("u''' + u", key="k", names={"u": u}, derivatives=d)
    with pytest.raises(ExpressionError, match="not a coordinate"):
        parse_expression("x' + u", key="k", names={"u": u, "x": x}, derivatives=d)


SENTINEL = "motorlink_injection_sentinel"

PAYLOADS = {
    "dunder import": "__import__('os').mkdir('{d}')",
    "dunder import no quotes": "__import__",
    "attribute access": "x.__class__.__base__",
    "attribute on a number": "(1).__class__",
    "getattr": "getattr(x, 'y')",
    "builtin eval": "eval('1')",
    "builtin exec": "exec('import os')",
    "open a file": "open('/etc/passwd')",
    "lambda": "(lambda: __import__('os').mkdir('{d}'))()",
    "lambda without call": "lambda q: q",
    "list comprehension": "[__import__('os').mkdir('{d}') for _ in (1,)]",
    "generator": "sum(i for i in range(10))",
    "dict": "{{'a': 1}}",
    "string": "'abc'",
    "subscript": "x[0]",
    "semicolon statement": "x; import os",
    "walrus": "(z := 1)",
    "sympy function outside the whitelist": "Symbol('x')",
    "sympify": "sympify('__import__(\"os\")')",
    "Function": "Function('f')(x)",
    "xor caret": "x^2",
    "matrix multiply": "x @ y",
    "comparison": "x < y",
    "bitwise": "x | y",
    "unicode letters": "x + \u00e9",
    "dunder name": "__builtins__",
    "os.system": "os.system('mkdir {d}')",
    "mkdir via sympy srepr trick": "Integer(1).__class__.__mro__",
    "implicit multiplication": "2 x",
    "huge exponent": "10**10**10",
    "huge float exponent": "2.0**5000",
    "power of a sum": "(x + y)**200",
    "product of many sums": "*".join(["(x + y)"] * 40),
    "very long": "+".join(["x"] * (MAX_LENGTH // 2 + 10)),
    "deeply nested": "(" * (MAX_DEPTH + 5) + "x" + ")" * (MAX_DEPTH + 5),
    "deeply nested unary": "-" * (MAX_DEPTH + 5) + "x",
    "long integer": "1" * 200,
    "overflowing float": "1e999",
    "empty": "   ",
    "unbalanced": "(x + y",
}


@pytest.mark.parametrize("name", sorted(PAYLOADS))
def test_injection_payloads_are_refused_without_side_effects(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    sentinel = tmp_path / SENTINEL
    text = PAYLOADS[name].format(d=str(sentinel))
    t0 = time.perf_counter()
    with pytest.raises(ExpressionError) as exc:
        parse(text)
    assert time.perf_counter() - t0 < 2.0  # bounded work
    assert not sentinel.exists() and not os.listdir(tmp_path)
    msg = str(exc.value)
    assert msg.startswith("test") and ("column" in msg or "characters" in msg or "power of a sum" in msg), msg
    assert isinstance(exc.value, DesignError) and isinstance(exc.value, ValueError)


def test_error_names_position_and_token():
    with pytest.raises(ExpressionError) as exc:
        parse("x + __import__('os')")
    assert "column 5" in str(exc.value) and "'__import__'" in str(exc.value)
    with pytest.raises(ExpressionError) as exc:
        parse("x + foo(y)")
    assert "column 5" in str(exc.value) and "foo(y)" in str(exc.value) and "allowed functions" in str(exc.value)
    with pytest.raises(ExpressionError, match=r"exponent .* larger than " + str(MAX_EXPONENT)):
        parse("x**(10**9)")


def test_oscillator_file_with_a_payload_has_no_side_effect(tmp_path, monkeypatch):
    """The issue's reproduction: an equation with __import__(...) created a directory (before the
    fix, this quote-free payload made the directory, then the command reported "cannot be parsed")."""
    monkeypatch.chdir(tmp_path)
    sentinel = tmp_path / SENTINEL
    chars = "+".join(f"chr({ord(c)})" for c in SENTINEL)
    for field in ("equation", "relation", "rhs"):
        eq = "u'' + u = 0"
        rel = "Omega = 1 + eps*sigma"
        payload = f"__import__(chr(111)+chr(115)).mkdir({chars})"
        if field == "equation":
            eq = f"u'' + u + eps*{payload} = 0"
        elif field == "relation":
            rel = f"Omega = 1 + eps*{payload}"
        else:
            eq = f"u'' + u = {payload}"
        text = (f'[system]\ncoordinates = ["u"]\nequations = ["{eq}"]\n[parameters]\neps = 0.1\n'
                f'[resonance]\ndetuning = "{rel}"\n')
        with pytest.raises(DesignError) as exc:
            parse_oscillator_text(text)
        assert "__import__" in str(exc.value) and "column" in str(exc.value)
        assert not sentinel.exists()


def test_bundled_examples_parse_as_before():
    """Every bundled file parses; the Duffing equation is the SymPy expression written by hand."""
    root = Path(__file__).resolve().parents[1] / "examples" / "oscillators"
    for p in sorted(root.glob("*.toml")):
        load_oscillator_file(p)
    f = load_oscillator_file(root / "duffing_primary.toml")
    u = sp.Function("u", real=True)(TIME)
    w0, mu, alpha, F, eps, Om = sp.symbols("w0 mu alpha F eps Omega", real=True)
    ref = sp.Derivative(u, (TIME, 2)) + w0**2 * u + eps * (2 * mu * sp.Derivative(u, TIME) + alpha * u**3
                                                            - F * sp.cos(Om * TIME))
    assert sp.expand(f.equations[0] - ref) == 0


_ATOMS = st.sampled_from(["x", "y", "t", "2", "0.5", "pi", "3e-2"])


@st.composite
def _exprs(draw, depth=0):
    if depth > 3 or draw(st.booleans()):
        return draw(_ATOMS)
    op = draw(st.sampled_from(["+", "-", "*", "/", "**", "f", "neg", "par"]))
    a = draw(_exprs(depth + 1))
    if op == "f":
        return f"{draw(st.sampled_from(['cos', 'sin', 'exp']))}({a})"
    if op == "neg":
        return f"-{a}"
    if op == "par":
        return f"({a})"
    b = draw(_exprs(depth + 1)) if op != "**" else draw(st.sampled_from(["2", "3", "-1"]))
    return f"({a}){op}({b})"


@settings(max_examples=80, deadline=None)
@given(_exprs())
def test_agrees_with_sympy_on_random_legal_expressions(text):
    """Property: on the legal subset the restricted parser builds what SymPy's parser builds
    (reference: sympy.parse_expr on OUR generated text only, never on user input)."""
    from sympy.parsing.sympy_parser import parse_expr

    ref = parse_expr(text, local_dict={"x": x, "y": y, "t": TIME, "pi": sp.pi})
    if ref.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
        # e.g. x/((x)-(x)): SymPy builds zoo, the restricted parser refuses the division by zero
        with pytest.raises(ExpressionError, match="division by zero"):
            parse(text)
        return
    got = parse(text)
    diff = sp.simplify(got - ref) if (got.has(sp.Float) or ref.has(sp.Float)) else sp.expand(got - ref)
    if diff != 0:
        vals = {x: 0.37, y: 1.21, TIME: 0.83}
        assert abs(complex(sp.N((got - ref).xreplace(vals)))) < 1e-9 * (1 + abs(complex(sp.N(ref.xreplace(vals)))))


# ------------------------------------------------------------------ the derivation cache
def test_srepr_round_trip_without_eval():
    f = sp.Function("V_1")
    th = sp.Symbol("theta", real=True)
    exprs = [
        sp.Rational(1, 2) * sp.Symbol("J", positive=True) * sp.Derivative(f(sp.Symbol("l"), TIME), TIME) ** 2,
        sp.Matrix([[sp.cos(th), -sp.sin(th)], [sp.sin(th), sp.cos(th)]]),
        sp.Integral(sp.exp(-th**2), (th, 0, 1)) + sp.pi + sp.Float("1.25"),
        sp.Piecewise((th, th > 0), (0, True)),
    ]
    for e in exprs:
        assert read_srepr(sp.srepr(e)) == e


def test_srepr_memo_keeps_immutable_results_only():
    """A text read again gives the object built the first time (SymPy objects are immutable); a
    mutable result (a matrix) is built afresh each time, so a caller's edit cannot leak into a
    later read; the memo never lets a refused text through."""
    e = sp.Symbol("x") ** 2 + sp.Rational(3, 7) * sp.Symbol("y", positive=True)
    text = sp.srepr(e)
    first = read_srepr(text)
    assert first == e and read_srepr(text) is first
    m_text = sp.srepr(sp.Matrix([[1, 2], [3, 4]]))
    m1 = read_srepr(m_text)
    m1[0, 0] = 99
    assert read_srepr(m_text) == sp.Matrix([[1, 2], [3, 4]])
    for _ in range(2):
        with pytest.raises(ExpressionError, match="refused"):
            read_srepr("Add(Integer(1), eval('1'))")


@pytest.mark.parametrize("payload", [
    "__import__('os').mkdir('{d}')",
    "Symbol('x').__class__",
    "(lambda: 1)()",
    "[x for x in ()]",
    "Add(Integer(1), eval('1'))",
    "Symbol(__import__('os').mkdir('{d}'))",
    "Integer('1'*10)",
    "Function('f')(Symbol('x')).func.__globals__",
    "exec",
    "Add(1, 2) + 1",
])
def test_srepr_payloads_are_refused(payload, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    sentinel = tmp_path / SENTINEL
    with pytest.raises(ExpressionError, match="refused|not srepr|does not build|Integer needs"):
        read_srepr(payload.format(d=str(sentinel)), key="cache entry")
    assert not sentinel.exists()


def test_poisoned_cache_entry_is_not_evaluated(tmp_path, monkeypatch):
    """A cache entry whose SymPy text is a payload: refused when read, no side effect."""
    from motorlink.symbolic.models import SymbolicResults

    monkeypatch.chdir(tmp_path)
    sentinel = tmp_path / SENTINEL
    res = SymbolicResults({"K": json.loads(json.dumps(f"__import__('os').mkdir('{sentinel}')"))})
    with pytest.raises(ExpressionError, match="derivation cache entry 'K'"):
        res["K"]
    assert not sentinel.exists()


@pytest.mark.parametrize("name", ["__x", "A__", "__class__"])
def test_names_with_a_leading_or_trailing_double_underscore_are_refused(name):
    """Dunder-like names are refused wherever the double underscore stands (the property test of
    tests/test_mms_defects.py draws its legal names without them)."""
    with pytest.raises(ExpressionError, match="double underscores are not allowed"):
        parse(f"1 + {name}")
