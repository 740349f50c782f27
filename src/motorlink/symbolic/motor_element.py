"""Motor (shaft-disk) element: T1, N11, N12 -> m1, k1, k01, K11..K13, T_e (Eq. 1-7, 22-24, 33).

* ``T1`` (Eq. 1): uniform shaft mass per length ``m1`` and polar inertia per length ``J1 = rho
  J_p`` distributed over the shaft, the rotor mass ``m10`` and inertia ``J10`` as point terms at
  ``x = l11`` (NOTES item 4: the printed ``(J1 + J10)`` mixes both; ``J10`` drops out because
  the torsion shape functions vanish at the rotor — the rotor inertia belongs to ``J0`` of
  Eq. 21).
* ``N11`` (Eq. 2): ``EI1 Integral(W'')^2`` in Y and Z and ``GJ1 Integral(V')^2``.
* ``N12`` (Eq. 4): the air-gap magnetic energy with the eccentricity series truncated at
  ``order``, MMF space harmonic ``P`` (``mmf_pole_pairs``, default 1 as printed: NOTES item 5),
  integrated over the air gap exactly (:mod:`.eccentricity`). It is a co-energy: it enters the
  Lagrangian with ``+``, so ``k01 = -d2N12/du2`` (unbalanced magnetic pull) and the magnetic
  force on ``(u1, u2)`` is ``+dN12/du``.
* ``T_e = dN12/dphi1`` (Eq. 22) at steady rotation ``phi1 = (1 - s) omega0 t``; the magnetic
  stiffness then pulses at ``Omega0 = 2 omega0`` (Eq. 24) and splits as
  ``K11 + K12 cos(Omega0 t) + K13 sin(Omega0 t)`` (Eq. 33).

Hands the SymPy matrices to :mod:`.models`, which exports them to CasADi.
"""
from __future__ import annotations

import sympy as sp

from ..errors import DerivationError
from .eccentricity import air_gap_integrand, angular_integral, fourier_split
from .lagrange import Energy, EnergyIntegral, lagrange_system
from .shape_functions import motor_shape_functions

__all__ = ["MotorSymbols", "motor_symbols", "derive_motor"]


class MotorSymbols:
    """The SymPy symbols of the motor element (one shared instance: :func:`motor_symbols`)."""

    def __init__(self) -> None:
        pos = {"positive": True}
        real = {"real": True}
        self.x = sp.Symbol("x", **real)
        self.l11, self.l12, self.l13 = sp.symbols("l_11 l_12 l_13", **pos)
        self.m1 = sp.Symbol("m_1", **pos)
        self.J1 = sp.Symbol("J_1", **pos)
        self.m10 = sp.Symbol("m_10", **pos)
        self.J10 = sp.Symbol("J_10", **pos)
        self.EI1 = sp.Symbol("EI_1", **pos)
        self.GJ1 = sp.Symbol("GJ_1", **pos)
        self.t = sp.Symbol("t", **real)
        self.R1 = sp.Symbol("R_1", **pos)
        self.L01 = sp.Symbol("L_01", **pos)
        self.Lambda0 = sp.Symbol("Lambda_0", **pos)
        self.sigma = sp.Symbol("sigma", **pos)
        self.F1m = sp.Symbol("F_1m", **pos)
        self.F2m = sp.Symbol("F_2m", **pos)
        self.phi = sp.Symbol("phi", **real)
        self.omega0 = sp.Symbol("omega_0", **pos)
        self.s = sp.Symbol("s", **real)
        self.varphi1 = sp.Symbol("varphi_1", **real)
        self.alpha = sp.Symbol("alpha", **real)
        self.theta = sp.Symbol("theta", **real)  # omega0 * t, for the Fourier split
        self.q = sp.symbols("u1:5", **real)
        self.qd = sp.symbols("udot1:5", **real)

    @property
    def magnetic_parameters(self) -> tuple[sp.Symbol, ...]:
        """``(R1, L01, Lambda0, sigma, F1m, F2m, phi)``."""
        return (self.R1, self.L01, self.Lambda0, self.sigma, self.F1m, self.F2m, self.phi)


_SYMBOLS: MotorSymbols | None = None


def motor_symbols() -> MotorSymbols:
    """The shared :class:`MotorSymbols` instance."""
    global _SYMBOLS
    if _SYMBOLS is None:
        _SYMBOLS = MotorSymbols()
    return _SYMBOLS


def _split_matrix(K: sp.Matrix, S: MotorSymbols) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """Eq. (33): ``K(t) = K11 + K12 cos(2 omega0 t) + K13 sin(2 omega0 t)``, entry by entry."""
    shape = K.shape
    parts = [sp.zeros(*shape) for _ in range(3)]
    for i in range(shape[0]):
        for j in range(shape[1]):
            entry = sp.expand(K[i, j].xreplace({S.t: S.theta / S.omega0}))
            if entry == 0:
                continue
            for part, value in zip(parts, fourier_split(entry, S.theta, 2)):
                if value.has(S.theta, S.omega0, S.s, S.t):
                    raise DerivationError(f"Eq. (33) split of entry ({i}, {j}) still depends on time or slip: {value}")
                part[i, j] = sp.factor(value) if value != 0 else sp.S.Zero
    return parts[0], parts[1], parts[2]


def derive_motor(order: int = 2, mmf_pole_pairs: int = 1) -> dict[str, sp.Expr]:
    """Derive the motor element symbolically (Eq. 1-7, 22-24, 33, Appendix).

    Parameters
    ----------
    order : int
        Order ``n`` of the eccentricity series of Eq. (4) (default 2, the paper).
    mmf_pole_pairs : int
        MMF space harmonic ``P`` of Eq. (4) (default 1, as printed).

    Returns
    -------
    dict
        ``T1``, ``N11`` (unevaluated integrals), ``N12_series`` (Eq. 4 as an unevaluated
        integral), ``N12`` (integrated, function of ``u1, u2, varphi_1, t``), ``m1``, ``k1``,
        ``k01`` (4x4, at steady rotation, as ``K11 + K12 cos + K13 sin``), ``K11``, ``K12``,
        ``K13``, ``Te`` (Eq. 22 at steady rotation), ``g1``, ``Q0``, ``Qc``, ``Qs`` (2x2),
        ``f_mag`` (2x1, ``+dN12/du``).
    """
    S = motor_symbols()
    x = S.x
    segments = motor_shape_functions(x, S.l11, S.l12, S.l13)
    q, qd = S.q, S.qd
    to_velocity = dict(zip(q, qd))

    # --- T1 (Eq. 1) and N11 (Eq. 2) -------------------------------------------------------
    kin, pot = [], []
    for seg in segments:
        wy, wz, v = seg.field(q, (0,)), seg.field(q, (1,)), seg.field(q, (2, 3))
        wyd, wzd, vd = (f.xreplace(to_velocity) for f in (wy, wz, v))
        half = sp.Rational(1, 2)
        kin.append(EnergyIntegral(half * S.m1 * (wyd**2 + wzd**2) + half * S.J1 * vd**2, x, seg.lower, seg.upper))
        pot.append(EnergyIntegral(half * S.EI1 * (sp.diff(wy, x, 2) ** 2 + sp.diff(wz, x, 2) ** 2)
                                  + half * S.GJ1 * sp.diff(v, x) ** 2, x, seg.lower, seg.upper))
    rotor = segments[0]
    at_rotor = {x: S.l11}
    wyd_r = rotor.field(qd, (0,)).xreplace(at_rotor)
    wzd_r = rotor.field(qd, (1,)).xreplace(at_rotor)
    vd_r = rotor.field(qd, (2, 3)).xreplace(at_rotor)
    point_kinetic = sp.Rational(1, 2) * (S.m10 * (wyd_r**2 + wzd_r**2) + S.J10 * vd_r**2)
    kinetic = Energy(tuple(kin), (point_kinetic,))
    elastic = Energy(tuple(pot))
    structural = lagrange_system(q, qd, kinetic, elastic, full_force=False)

    # --- N12 (Eq. 4), a co-energy ---------------------------------------------------------
    stator_phase = S.omega0 * S.t
    rotor_phase = S.varphi1 + S.s * S.omega0 * S.t - S.phi
    integrand = air_gap_integrand(S.alpha, q[0], q[1], S.sigma, stator_phase, rotor_phase, S.F1m, S.F2m,
                                  order, mmf_pole_pairs)
    prefactor = S.R1 * S.L01 * S.Lambda0 / 2
    N12 = sp.expand(prefactor * angular_integral(integrand, S.alpha))
    magnetic = lagrange_system(q, qd, None, Energy((), (-N12,)))
    steady = {S.varphi1: (1 - S.s) * S.omega0 * S.t}

    k01_raw = magnetic.stiffness.xreplace(steady)
    K11, K12, K13 = _split_matrix(k01_raw, S)
    Omega0t = 2 * S.omega0 * S.t
    k01 = K11 + K12 * sp.cos(Omega0t) + K13 * sp.sin(Omega0t)

    Te = sp.expand(sp.diff(N12, S.varphi1).xreplace(steady))
    u = (q[0], q[1])
    Te_zero = sp.Matrix([[Te.xreplace({q[0]: 0, q[1]: 0})]])
    g1_parts = _split_matrix(Te_zero, S)
    if g1_parts[1][0, 0] != 0 or g1_parts[2][0, 0] != 0:
        raise DerivationError("T_e at u = 0 pulses in time: expected the constant g1 of Eq. (23)")
    g1 = g1_parts[0][0, 0]
    Qfull = (sp.hessian(Te, u) / 2).xreplace({q[0]: 0, q[1]: 0})
    Q0, Qc, Qs = _split_matrix(Qfull, S)
    f_mag = sp.Matrix([sp.expand(magnetic.force[i].xreplace(steady)) for i in range(2)])

    W1Y, W1Z, V1 = (sp.Function(n)(x, S.t) for n in ("W_1Y", "W_1Z", "V_1"))
    l1 = S.l11 + S.l12 + S.l13
    half = sp.Rational(1, 2)
    T1 = (half * sp.Integral(S.m1 * (sp.Derivative(W1Y, S.t) ** 2 + sp.Derivative(W1Z, S.t) ** 2)
                             + S.J1 * sp.Derivative(V1, S.t) ** 2, (x, 0, l1))
          + half * S.m10 * (sp.Derivative(W1Y, S.t) ** 2 + sp.Derivative(W1Z, S.t) ** 2).subs(x, S.l11)
          + half * S.J10 * sp.Derivative(V1, S.t).subs(x, S.l11) ** 2)
    N11 = half * sp.Integral(S.EI1 * (sp.Derivative(W1Y, (x, 2)) ** 2 + sp.Derivative(W1Z, (x, 2)) ** 2)
                             + S.GJ1 * sp.Derivative(V1, x) ** 2, (x, 0, l1))
    N12_series = prefactor * sp.Integral(integrand, (S.alpha, 0, 2 * sp.pi))
    return {
        "T1": T1,
        "N11": N11,
        "N12_series": N12_series,
        "N12": N12,
        "m1": structural.mass,
        "k1": structural.stiffness,
        "k01_raw": k01_raw,
        "k01": k01,
        "K11": K11,
        "K12": K12,
        "K13": K13,
        "Te": Te,
        "g1": g1,
        "Q0": Q0,
        "Qc": Qc,
        "Qs": Qs,
        "f_mag": f_mag,
    }
