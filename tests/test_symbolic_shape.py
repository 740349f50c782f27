"""Shape functions (Appendix, corrected per NOTES item 4): interpolation properties.

Reference: the defining properties of Hermite interpolation (value/slope/curvature Kronecker
deltas at the nodes, exact reproduction of rigid-body fields) and of the motor-shaft boundary
conditions (zero displacement at the bearings, unit value at the own node, continuity).
"""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from motorlink.symbolic import element_models
from motorlink.symbolic.shape_functions import beam_shape_functions, motor_shape_functions, quintic_step

x = sp.Symbol("x", real=True)
L = sp.Symbol("L", positive=True)


def test_quintic_step_properties():
    e = sp.Symbol("e")
    q = quintic_step(e)
    assert q.subs(e, 0) == 1 and q.subs(e, 1) == 0
    for k in (1, 2):
        assert sp.diff(q, e, k).subs(e, 0) == 0 and sp.diff(q, e, k).subs(e, 1) == 0
    assert sp.integrate(sp.diff(q, e, 2) ** 2, (e, 0, 1)) == sp.Rational(120, 7)


def test_beam_shape_functions_kronecker_deltas():
    n_u, n_w = beam_shape_functions(x, L)
    # transverse: DOF k in (w, theta, kappa) at node a (indices 1,2,3) and node b (5,6,7)
    for idx, node, deriv in [(1, 0, 0), (2, 0, 1), (3, 0, 2), (5, L, 0), (6, L, 1), (7, L, 2)]:
        for jdx in (1, 2, 3, 5, 6, 7):
            for node2, deriv2 in [(0, 0), (0, 1), (0, 2), (L, 0), (L, 1), (L, 2)]:
                value = sp.simplify(sp.diff(n_w[jdx], x, deriv2).subs(x, node2))
                expected = 1 if (jdx == idx and node2 == node and deriv2 == deriv) else 0
                if (node2, deriv2) == (node, deriv):
                    assert value == expected, (jdx, node2, deriv2)
    # axial: linear, Kronecker at the nodes
    assert n_u[0].subs(x, 0) == 1 and n_u[0].subs(x, L) == 0
    assert n_u[4].subs(x, 0) == 0 and n_u[4].subs(x, L) == 1
    assert all(n_u[k] == 0 for k in (1, 2, 3, 5, 6, 7)) and n_w[0] == 0 and n_w[4] == 0


def test_beam_partition_of_unity_and_rigid_body_fields():
    n_u, n_w = beam_shape_functions(x, L)
    assert sp.simplify(n_u[0] + n_u[4] - 1) == 0
    assert sp.simplify(n_w[1] + n_w[5] - 1) == 0
    a, b = sp.symbols("a b")
    # rigid transverse field w = a + b x: nodal (w, theta, kappa) = (a, b, 0), (a + b L, b, 0)
    q = [0, a, b, 0, 0, a + b * L, b, 0]
    w = sum(n * qi for n, qi in zip(n_w, q))
    assert sp.simplify(w - (a + b * x)) == 0
    # any quintic is reproduced exactly (value, slope, curvature at both ends)
    c = sp.symbols("c0:6")
    f = sum(ci * x**i for i, ci in enumerate(c))
    qf = [0, f.subs(x, 0), sp.diff(f, x).subs(x, 0), sp.diff(f, x, 2).subs(x, 0), 0,
          f.subs(x, L), sp.diff(f, x).subs(x, L), sp.diff(f, x, 2).subs(x, L)]
    assert sp.simplify(sum(n * qi for n, qi in zip(n_w, qf)) - f) == 0


def test_motor_shape_functions_boundary_values_and_continuity():
    l11, l12, l13 = sp.symbols("l11 l12 l13", positive=True)
    s1, s2, s3 = motor_shape_functions(x, l11, l12, l13)
    b1, rotor, b2, out = 0, l11, l11 + l12, l11 + l12 + l13
    # transverse phi1 = phi2: zero at both bearings, one at the rotor, C2 across the rotor
    for k in (0, 1):
        assert s1.functions[k].subs(x, b1) == 0
        assert sp.simplify(s1.functions[k].subs(x, rotor)) == 1
        assert sp.simplify(s2.functions[k].subs(x, rotor)) == 1
        assert sp.simplify(s2.functions[k].subs(x, b2)) == 0
        assert s3.functions[k] == 0
        for d in (1, 2):
            left = sp.diff(s1.functions[k], x, d).subs(x, rotor)
            right = sp.diff(s2.functions[k], x, d).subs(x, rotor)
            assert sp.simplify(left - right) == 0
    # torsion: phi3 = 0 at the rotor, 1 at the right bearing, 0 at the output; phi4 = 1 at the output
    assert s1.functions[2] == 0 and s1.functions[3] == 0 and s2.functions[3] == 0
    assert sp.simplify(s2.functions[2].subs(x, rotor)) == 0
    assert sp.simplify(s2.functions[2].subs(x, b2)) == 1 and sp.simplify(s3.functions[2].subs(x, b2)) == 1
    assert sp.simplify(s3.functions[2].subs(x, out)) == 0
    assert sp.simplify(s3.functions[3].subs(x, b2)) == 0 and sp.simplify(s3.functions[3].subs(x, out)) == 1
    # rigid torsion u3 = u4 = c gives a constant twist on the overhang
    assert sp.simplify(s3.functions[2] + s3.functions[3] - 1) == 0


def test_casadi_shape_rows_match_sympy():
    em = element_models()
    n_u, n_w = beam_shape_functions(x, L)
    rng = np.random.default_rng(3)
    for xi, length in zip(rng.uniform(0, 1, 5), rng.uniform(0.05, 2.0, 5)):
        Nu, Nw = (np.array(v).ravel() for v in em.beam.shape_functions(xi, length))
        subs = {x: xi * length, L: length}
        np.testing.assert_allclose(Nu, [float(n.subs(subs)) for n in n_u], rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(Nw, [float(n.subs(subs)) for n in n_w], rtol=1e-12, atol=1e-15)


def test_shape_segment_rejects_bad_input():
    from motorlink.errors import DerivationError
    from motorlink.symbolic.shape_functions import ShapeSegment

    with pytest.raises(DerivationError, match="variable"):
        ShapeSegment(1, 0, 1, (x,))
    with pytest.raises(DerivationError, match="coordinates"):
        ShapeSegment(x, 0, 1, (x, 1 - x)).field((sp.Symbol("a"),))
