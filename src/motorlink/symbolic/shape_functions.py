"""Shape functions of the motor and beam elements (Appendix, corrected per NOTES items 4).

Motor element (4 DOFs ``u1, u2`` rotor-centre transverse in Y, Z; ``u3, u4`` torsion at the
right bearing and at the output), piecewise on the three shaft segments
``[0, l11]``, ``[l11, l11+l12]``, ``[l11+l12, l1]``:

* transverse ``phi1 = phi2``: ``q(e11)`` with ``e11 = (l11 - x)/l11`` on segment 1,
  ``q(xi)`` with ``xi = (x - l11)/l12`` on segment 2 (the printed ``e12`` would put the zero
  at the rotor), zero on the overhang; ``q(e) = 1 - 10 e^3 + 15 e^4 - 6 e^5``;
* torsion ``phi3 = 1 - e12`` on segment 2, ``e13`` on segment 3; ``phi4 = 1 - e13`` on segment 3,
  with ``e12 = (l11 + l12 - x)/l12`` and ``e13 = (l1 - x)/l13``.

Beam element (8 DOFs ``[u_a, w_a, theta_a, kappa_a, u_b, w_b, theta_b, kappa_b]`` =
``u5..u12``): linear axial ``phi5, phi9`` and quintic Hermite transverse ``phi6..phi8,
phi10..phi12`` in ``e2 = x/l2`` (value, slope, curvature at both nodes).

Hands :class:`ShapeSegment` lists to :mod:`motorlink.symbolic.lagrange` (energies per segment).
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..errors import DerivationError

__all__ = [
    "ShapeSegment",
    "quintic_step",
    "motor_shape_functions",
    "beam_shape_functions",
    "MOTOR_DOFS",
    "BEAM_DOFS",
]

MOTOR_DOFS = ("u1", "u2", "u3", "u4")
BEAM_DOFS = ("u_a", "w_a", "theta_a", "kappa_a", "u_b", "w_b", "theta_b", "kappa_b")


@dataclass(frozen=True)
class ShapeSegment:
    """One interval ``[lower, upper]`` of ``variable`` and the shape functions on it.

    ``functions[k]`` is the shape function of DOF ``k`` on this segment (zero where the DOF
    does not act).
    """

    variable: sp.Symbol
    lower: sp.Expr
    upper: sp.Expr
    functions: tuple[sp.Expr, ...]

    def __post_init__(self) -> None:
        if not isinstance(self.variable, sp.Symbol):
            raise DerivationError(f"ShapeSegment.variable = {self.variable!r}: must be a sympy Symbol")
        if len(self.functions) == 0:
            raise DerivationError("ShapeSegment.functions is empty: at least one shape function is needed")

    def field(self, coordinates: tuple[sp.Expr, ...], dofs: tuple[int, ...] | None = None) -> sp.Expr:
        """Interpolated field ``sum_k functions[k] * coordinates[k]`` (over ``dofs`` if given)."""
        if len(coordinates) != len(self.functions):
            raise DerivationError(
                f"ShapeSegment.field: {len(coordinates)} coordinates for {len(self.functions)} shape functions"
            )
        idx = range(len(self.functions)) if dofs is None else dofs
        return sp.Add(*[self.functions[k] * coordinates[k] for k in idx])


def quintic_step(e: sp.Expr) -> sp.Expr:
    """``q(e) = 1 - 10 e^3 + 15 e^4 - 6 e^5``: ``q(0) = 1``, ``q(1) = 0``, ``q' = q'' = 0`` at both ends (Appendix)."""
    return 1 - 10 * e**3 + 15 * e**4 - 6 * e**5


def motor_shape_functions(
    x: sp.Symbol, l11: sp.Expr, l12: sp.Expr, l13: sp.Expr
) -> tuple[ShapeSegment, ShapeSegment, ShapeSegment]:
    """Piecewise motor-shaft shape functions ``(phi1, phi2, phi3, phi4)`` on three segments (Appendix).

    Corrected per NOTES item 4 (see ``docs/parts/assumptions-symbolic.md``): ``e11 = (l11 -
    x)/l11``; on segment 2 the transverse function uses ``xi = (x - l11)/l12``; the torsion
    functions use ``e12 = (l11 + l12 - x)/l12`` and ``e13 = (l1 - x)/l13``.

    Returns
    -------
    tuple of ShapeSegment
        Segments ``[0, l11]``, ``[l11, l11 + l12]``, ``[l11 + l12, l11 + l12 + l13]``; each holds
        ``(phi1, phi2, phi3, phi4)``.
    """
    l1 = l11 + l12 + l13
    e11 = (l11 - x) / l11
    xi = (x - l11) / l12
    e12 = (l11 + l12 - x) / l12
    e13 = (l1 - x) / l13
    z = sp.S.Zero
    seg1 = ShapeSegment(x, sp.S.Zero, l11, (quintic_step(e11), quintic_step(e11), z, z))
    seg2 = ShapeSegment(x, l11, l11 + l12, (quintic_step(xi), quintic_step(xi), 1 - e12, z))
    seg3 = ShapeSegment(x, l11 + l12, l1, (z, z, e13, 1 - e13))
    return seg1, seg2, seg3


def beam_shape_functions(x: sp.Symbol, length: sp.Expr) -> tuple[tuple[sp.Expr, ...], tuple[sp.Expr, ...]]:
    """Beam-element shape functions (Appendix ``phi5..phi12``) as interpolation rows.

    Returns
    -------
    (N_u, N_w) : tuple of 8-tuples
        ``u(x) = N_u . u2`` (axial, linear: ``phi5 = 1 - e2``, ``phi9 = e2``) and
        ``w(x) = N_w . u2`` (transverse, quintic Hermite ``phi6, phi7, phi8, phi10, phi11,
        phi12``), with ``e2 = x/length``, in the local DOF order :data:`BEAM_DOFS`.
    """
    e = x / length
    phi5 = 1 - e
    phi6 = 1 - 10 * e**3 + 15 * e**4 - 6 * e**5
    phi7 = length * (e - 6 * e**3 + 8 * e**4 - 3 * e**5)
    phi8 = length**2 * (e**2 - 3 * e**3 + 3 * e**4 - e**5) / 2
    phi9 = e
    phi10 = 10 * e**3 - 15 * e**4 + 6 * e**5
    phi11 = length * (-4 * e**3 + 7 * e**4 - 3 * e**5)
    phi12 = length**2 * (e**3 - 2 * e**4 + e**5) / 2
    z = sp.S.Zero
    n_u = (phi5, z, z, z, phi9, z, z, z)
    n_w = (z, phi6, phi7, phi8, z, phi10, phi11, phi12)
    return n_u, n_w
