"""Beam element of 3D braided composite: T2, N2 -> m2, k2 (Eq. 8-16, Appendix).

* ``T2 = 1/2 Integral(rho A (w_dot^2 + u_dot^2), (x, 0, l2))`` (Eq. 8) with the Appendix shape
  functions (linear axial, quintic Hermite transverse).
* ``N2 = sum_j 1/2 Integral(eps^T L_j^T C_j L_j eps, Omega_j)`` (Eq. 9-14) with the corrected
  strain of NOTES item 2, ``eps = [u' - y w'', 0, 0, 0, 0, 0]`` over the rectangular section
  ``b x h`` (``y`` across ``h``, in the plane of motion). The four parts are smeared over the
  section with volume fractions ``v_j``, so ``sum_j Integral(., Omega_j) = Integral(sum_j v_j .,
  Omega)``. The section integral is done symbolically and reduces exactly to the
  Euler-Bernoulli energy ``1/2 Integral(E A u'^2 + E I w''^2)`` with
  ``E = C11_bar = sum_j v_j (L_j^T C_j L_j)_11``, ``A = b h``, ``I = b h^3/12`` (checked; a
  DerivationError otherwise).
* The element matrices are then written for the inputs ``EA`` and ``EI`` so that the materials
  stage chooses the axial-modulus rule. The Appendix's 1/2 in ``k2`` is not applied a second
  time (NOTES item 3).

Hands ``m2`` (8x8), ``k2`` (8x8) and the interpolation rows to :mod:`motorlink.symbolic.models`.
"""
from __future__ import annotations

import sympy as sp

from ..errors import DerivationError
from .lagrange import Energy, EnergyIntegral, lagrange_system
from .shape_functions import beam_shape_functions

__all__ = ["BeamSymbols", "beam_symbols", "derive_beam", "literal_strain_energy_density"]


class BeamSymbols:
    """The SymPy symbols of the beam element (one shared instance: :func:`beam_symbols`)."""

    def __init__(self) -> None:
        pos = {"positive": True}
        self.x = sp.Symbol("xbar", real=True)
        self.xi = sp.Symbol("xi", real=True)
        self.length = sp.Symbol("l_2", **pos)
        self.mass_per_length = sp.Symbol("m_2", **pos)  # rho_2 * A_2
        self.EA = sp.Symbol("EA", **pos)
        self.EI = sp.Symbol("EI", **pos)
        self.b = sp.Symbol("b", **pos)
        self.h = sp.Symbol("h", **pos)
        self.y = sp.Symbol("y", real=True)
        self.z = sp.Symbol("z", real=True)
        self.q = sp.symbols("u5:13", real=True)
        self.qd = sp.symbols("udot5:13", real=True)
        self.volume_fractions = sp.symbols("v1:5", positive=True)
        # symbolic (L_j^T C_j L_j) per part, symmetric 6x6
        self.part_stiffness = tuple(
            sp.Matrix(6, 6, lambda i, k, j=j: sp.Symbol(f"Cbar{j}_{min(i, k) + 1}{max(i, k) + 1}", real=True))
            for j in range(1, 5)
        )


_SYMBOLS: BeamSymbols | None = None


def beam_symbols() -> BeamSymbols:
    """The shared :class:`BeamSymbols` instance."""
    global _SYMBOLS
    if _SYMBOLS is None:
        _SYMBOLS = BeamSymbols()
    return _SYMBOLS


def literal_strain_energy_density(S: BeamSymbols, du: sp.Expr, d2w: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """Eq. (9)-(14) per unit length: ``sum_j v_j 1/2 Integral(eps^T L_j^T C_j L_j eps, section)``.

    Parameters
    ----------
    S : BeamSymbols
    du, d2w : sympy.Expr
        ``u'`` and ``w''`` (any expressions free of ``y, z``).

    Returns
    -------
    (density, C11_bar) : the section-integrated energy per unit length and
        ``C11_bar = sum_j v_j (L_j^T C_j L_j)_11``.
    """
    eps = sp.Matrix([du - S.y * d2w, 0, 0, 0, 0, 0])  # NOTES item 2: Euler-Bernoulli strain
    integrand = sp.S.Zero
    for v, Cj in zip(S.volume_fractions, S.part_stiffness):
        integrand += v * sp.Rational(1, 2) * (eps.T * Cj * eps)[0, 0]
    density = sp.integrate(sp.expand(integrand), (S.y, -S.h / 2, S.h / 2), (S.z, -S.b / 2, S.b / 2))
    c11 = sp.Add(*[v * Cj[0, 0] for v, Cj in zip(S.volume_fractions, S.part_stiffness)])
    return sp.expand(density), c11


def derive_beam() -> dict[str, sp.Expr]:
    """Derive the beam element symbolically (Eq. 8-16, Appendix).

    Returns
    -------
    dict
        ``T2``, ``N2`` (unevaluated integrals), ``N2_section`` (Eq. 14 integrated over the
        section, literal), ``C11_bar``, ``m2``, ``k2`` (8x8 Matrices in ``l_2, m_2, EA, EI``),
        ``N_u``, ``N_w`` (1x8 interpolation rows in ``xi = x/l_2`` and ``l_2``).

    Raises
    ------
    DerivationError
        If the literal section integral does not reduce to the Euler-Bernoulli energy.
    """
    S = beam_symbols()
    x, L = S.x, S.length
    n_u, n_w = beam_shape_functions(x, L)
    u = sp.Add(*[n * q for n, q in zip(n_u, S.q)])
    w = sp.Add(*[n * q for n, q in zip(n_w, S.q)])
    ud = u.xreplace(dict(zip(S.q, S.qd)))
    wd = w.xreplace(dict(zip(S.q, S.qd)))
    du, d2w = sp.Symbol("du"), sp.Symbol("d2w")

    # Literal Eq. (9)-(14) over the section, then the check that it is Euler-Bernoulli.
    density_literal, c11 = literal_strain_energy_density(S, du, d2w)
    area, inertia = S.b * S.h, S.b * S.h**3 / 12
    euler_bernoulli = sp.Rational(1, 2) * c11 * (area * du**2 + inertia * d2w**2)
    if sp.expand(density_literal - euler_bernoulli) != 0:
        raise DerivationError("the section integral of Eq. (14) did not reduce to the Euler-Bernoulli energy")

    kinetic = Energy((EnergyIntegral(sp.Rational(1, 2) * S.mass_per_length * (wd**2 + ud**2), x, 0, L),))
    density = sp.Rational(1, 2) * (S.EA * du**2 + S.EI * d2w**2)
    density = density.xreplace({du: sp.diff(u, x), d2w: sp.diff(w, x, 2)})
    potential = Energy((EnergyIntegral(density, x, 0, L),))
    system = lagrange_system(S.q, S.qd, kinetic, potential, full_force=False)

    n_u_xi = sp.Matrix([[sp.expand(n.xreplace({x: S.xi * L})) for n in n_u]])
    n_w_xi = sp.Matrix([[sp.expand(n.xreplace({x: S.xi * L})) for n in n_w]])
    t = sp.Symbol("t", real=True)
    DU, DW = sp.Function("V_2")(x, t), sp.Function("W_2")(x, t)
    return {
        "T2": sp.Integral(sp.Rational(1, 2) * S.mass_per_length * (sp.Derivative(DW, t) ** 2
                                                                  + sp.Derivative(DU, t) ** 2), (x, 0, L)),
        "N2": sp.Integral(sp.Rational(1, 2) * (S.EA * sp.Derivative(DU, x) ** 2
                                               + S.EI * sp.Derivative(DW, (x, 2)) ** 2), (x, 0, L)),
        "N2_section": density_literal,
        "C11_bar": c11,
        "m2": system.mass,
        "k2": system.stiffness,
        "N_u": n_u_xi,
        "N_w": n_w_xi,
    }

