"""Tests of the oscillator-file reader (motorlink.equations)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from motorlink.equations import (
    TIME,
    OscillatorFile,
    load_oscillator_file,
    parse_oscillator_text,
    parse_relation,
)
from motorlink.errors import DesignError

EX = Path(__file__).resolve().parents[1] / "examples" / "oscillators"

DUFFING = """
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
detuning = "Omega = w0 + eps*sigma"
[[evaluate]]
what = "frequency_response"
sigma = {from = -0.5, to = 0.5, points = 201}
"""


def test_parse_duffing_example_of_the_issue():
    f = parse_oscillator_text(DUFFING)
    assert f.coordinates == ("u",)
    assert f.parameters == {"w0": 1.0, "mu": 0.005, "alpha": 1.0, "F": 0.002, "eps": 1.0}
    assert f.detunings() == ["Omega = w0 + eps*sigma"]
    assert f.related == ("Omega",)
    assert f.evaluate[0]["what"] == "frequency_response"
    assert f.evaluate[0]["sigma"] == {"from": -0.5, "to": 0.5, "points": 201}
    u = sp.Function("u", real=True)(TIME)
    S = lambda n: sp.Symbol(n, real=True)  # noqa: E731
    expected = u.diff(TIME, 2) + S("w0") ** 2 * u + S("eps") * (
        2 * S("mu") * u.diff(TIME) + S("alpha") * u ** 3 - S("F") * sp.cos(S("Omega") * TIME))
    assert sp.simplify(f.equations[0] - expected) == 0
    assert "Oscillator file" in str(f)


def test_first_order_matches_hand_written_duffing_and_integrates():
    t, states, rhs, params = parse_oscillator_text(DUFFING).first_order()
    u, v = states
    S = lambda n: sp.Symbol(n, real=True)  # noqa: E731
    hand = -S("w0") ** 2 * u - S("eps") * (2 * S("mu") * v + S("alpha") * u ** 3 - S("F") * sp.cos(S("Omega") * t))
    assert rhs[0] == v
    assert sp.simplify(rhs[1] - hand) == 0
    assert [p.name for p in params] == ["w0", "mu", "alpha", "F", "eps", "Omega"]
    # the first-order form integrates like a hand-written right-hand side
    f = sp.lambdify((t, states, params), rhs)
    pv = [1.0, 0.005, 1.0, 0.002, 1.0, 1.1]
    y1 = solve_ivp(lambda tt, x: f(tt, x, pv), (0, 10), [0.1, 0.0], rtol=1e-10, atol=1e-12).y[:, -1]
    y2 = solve_ivp(lambda tt, x: [x[1], -x[0] - (0.01 * x[1] + x[0] ** 3 - 0.002 * np.cos(1.1 * tt))],
                   (0, 10), [0.1, 0.0], rtol=1e-10, atol=1e-12).y[:, -1]
    np.testing.assert_allclose(y1, y2, rtol=1e-8, atol=1e-10)


def test_first_order_solves_coupled_inertia_and_equals_sign():
    f = parse_oscillator_text("""
[system]
coordinates = ["x", "y"]
equations = ["2*x'' + y'' + k*x = 0", "x'' + y'' = -k*y"]
[parameters]
k = 3.0
""")
    t, states, rhs, params = f.first_order()
    x, y, xd, yd = states
    k = sp.Symbol("k", real=True)
    # M = [[2, 1], [1, 1]], M^-1 = [[1, -1], [-1, 2]]
    assert sp.simplify(rhs[2] - (-k * x + k * y)) == 0
    assert sp.simplify(rhs[3] - (k * x - 2 * k * y)) == 0


def test_parse_relation_solves_for_the_left_symbol():
    s, e = parse_relation("3*Omega = w0 + eps*sigma")
    assert s.name == "Omega"
    S = lambda n: sp.Symbol(n, real=True)  # noqa: E731
    assert sp.simplify(e - (S("w0") + S("eps") * S("sigma")) / 3) == 0


def test_every_example_file_loads():
    files = sorted(EX.glob("*.toml"))
    assert len(files) >= 8
    for p in files:
        f = load_oscillator_file(p)
        assert isinstance(f, OscillatorFile) and f.source == p
        f.first_order()


BAD = [
    ("[system]\ncoordinates = ['u']\nequations = [\"u''**2 + u = 0\"]", "not linear in the second derivative"),
    ("[system]\ncoordinates = ['u', 'v']\nequations = [\"u'' + u = 0\", \"v' + v = 0\"]", "has no second derivative"),
    ("[system]\ncoordinates = ['u']\nequations = [\"u'' + k*u = 0\"]", "undeclared name(s) ['k']"),
    ("[system]\ncoordinates = ['u']\nequations = [\"u''' + u = 0\"]", "third derivative"),
    ("[system]\ncoordinates = ['u']\nequations = [\"u'' + x' = 0\"]", "prime"),
    ("[system]\ncoordinates = ['u', 'u']\nequations = [\"u'' = 0\", \"u'' = 0\"]", "repeated"),
    ("[system]\ncoordinates = ['u']\nequations = [\"u'' + u = 0\"]\n[parameters]\nk = 'a'", "parameters.k"),
    ("[system]\ncoordinates = ['u']\nequations = [\"u'' + u = 0\", \"u = 0\"]", "2 equations for 1"),
    ("[system]\ncoordinates = ['u']\nequations = [\"u'' + (u = 0\"]", "cannot be parsed"),
    ("[system\ncoordinates = ['u']", "not valid TOML"),
    ("[system]\ncoordinates = ['u']\nequations = [\"u'' + u = 0\"]\n[resonance]\ndetuning = 'w = 1 = 2'", "resonance.detuning"),
    ("[system]\ncoordinates = ['u']\nequations = [\"u'' + u = 0\"]\n[[evaluate]]\nsigma = 1", "evaluate[0]"),
    ("[sys]\ncoordinates = ['u']", "unknown table"),
]


@pytest.mark.parametrize("text, message", BAD)
def test_bad_files_raise_clear_errors(text, message):
    with pytest.raises(DesignError) as exc:
        parse_oscillator_text(text).first_order()  # some problems show only when solving
    assert message in str(exc.value)


def test_missing_file():
    with pytest.raises(DesignError, match="does not exist"):
        load_oscillator_file("/nonexistent/file.toml")
