"""motorlink.symbolic — SymPy derivation of the element models, exported to CasADi (Sections 2.1-2.2, Appendix).

Energies ``T1, N11, N12`` (motor, Eq. 1-5) and ``T2, N2`` (braided beam, Eq. 8-14) go through
one generic Lagrange builder (:mod:`.lagrange`) to the element matrices; the air-gap magnetic
energy is integrated exactly over the air gap (:mod:`.eccentricity`), the torque is
``T_e = dN12/dphi1`` (Eq. 22) and the magnetic stiffness splits as in Eq. (33). Every matrix
becomes a named ``casadi.Function`` (:mod:`.to_casadi`), cached on disk (:mod:`.cache`), and can
be rendered in LaTeX (:mod:`.latex`).

Contract (what :mod:`motorlink.model` codes against)
----------------------------------------------------
All quantities SI, angles in radians, ``omega0`` in rad/s, ``t`` in s::

    from motorlink.symbolic import element_models, ElementModels
    em = element_models(eccentricity_order=2, mmf_pole_pairs=1)   # cached; an ElementModels

    # braided beam, local DOFs [u_a, w_a, theta_a, kappa_a, u_b, w_b, theta_b, kappa_b] (= u5..u12)
    em.beam.mass             # 'beam_mass'(length, mass_per_length) -> (M) 8x8; mass_per_length = rho A [kg/m]
    em.beam.stiffness        # 'beam_stiffness'(length, EA, EI) -> (K) 8x8; EA [N], EI [N m^2]
    em.beam.shape_functions  # 'beam_shape'(xi, length) -> (N_u 1x8, N_w 1x8); xi = x/length in [0, 1]:
                             #   u(x) = N_u @ q, w(x) = N_w @ q (theta = dw/dx, kappa = d2w/dx2 at the nodes)

    # motor, DOFs (u1, u2, u3, u4): rotor-centre displacement in Y, Z; shaft torsion at the right
    # bearing and at the output (relative to the rotor)
    em.motor.mass       # 'motor_mass'(l11, l12, l13, m1, J1, m10, J10) -> (M) 4x4
                        #   m1 = shaft mass per length [kg/m], J1 = shaft polar mass moment per length rho*J_p [kg m],
                        #   m10 rotor mass [kg], J10 rotor inertia [kg m^2] (drops out: phi3 = phi4 = 0 at the rotor)
    em.motor.stiffness  # 'motor_stiffness'(l11, l12, l13, EI1, GJ1) -> (K) 4x4
    em.motor.magnetic_stiffness        # 'motor_magnetic_stiffness'(t, R1, L01, Lambda0, sigma, F1m, F2m, phi,
                                       #   omega0, s) -> (K01) 4x4 = -d2N12/du2 at u = 0 (Eq. 7, Appendix)
    em.motor.magnetic_stiffness_parts  # 'motor_magnetic_parts'(R1, L01, Lambda0, sigma, F1m, F2m, phi)
                                       #   -> (K11, K12, K13) 4x4 each: K01 = K11 + K12 cos(2 omega0 t) + K13 sin(2 omega0 t) (Eq. 33)
    em.motor.torque     # 'motor_torque'(t, u1, u2, R1, L01, Lambda0, sigma, F1m, F2m, phi, omega0, s) -> (Te) 1x1,
                        #   Eq. (22) at the series order, at steady rotation phi1 = (1 - s) omega0 t
    em.motor.torque_coefficients  # 'motor_torque_coefficients'(R1, L01, Lambda0, sigma, F1m, F2m, phi) -> (g1, Q0, Qc, Qs):
                        #   Te = g1 + u^T Q0 u + u^T Qc u cos(Omega0 t) + u^T Qs u sin(Omega0 t) + O(u^4),
                        #   u = (u1, u2), Q* 2x2 symmetric, Omega0 = 2 omega0 (Eq. 23-24; not divided by J0)
    em.motor.magnetic_force  # 'motor_magnetic_force'(t, u1, u2, R1, ..., phi, omega0, s) -> (f) 2x1 = +dN12/d(u1, u2),
                             #   full series order (nonlinear unbalanced magnetic pull)
    em.order, em.mmf_pole_pairs   # the inputs
    em.sympy                      # Mapping of the SymPy results (energies, matrices) for LaTeX and reports
    em.latex()                    # {name: LaTeX} for T1, N11, N12, T2, N2, m1, k1, k01, K11..K13, Te, m2, k2

Magnetic parameters: ``R1`` stator inner radius [m], ``L01`` rotor effective length [m],
``Lambda0 = mu0/sigma`` mean air-gap permeance [H/m^2], ``sigma = k_mu delta0`` effective air gap
[m], ``F1m, F2m`` stator/rotor MMF amplitudes [A], ``phi`` rotor-current phase lag [rad],
``s`` slip [-]. With ``mmf_pole_pairs = 1`` odd series orders integrate to zero.
Numeric conveniences: ``em.beam.mass_matrix(length, mass_per_length)``,
``em.beam.stiffness_matrix(length, EA, EI)``, ``em.motor.mass_matrix(...)``,
``em.motor.stiffness_matrix(...)`` return numpy arrays after validating the inputs; for hot
loops from Python use ``NumpyEvaluator(f, batch=N, jit=False)`` (zero-copy ``Function.buffer``
evaluation, ~1-3 us per call instead of ~20 us for a plain DM call).

Cache: ``$MOTORLINK_CACHE_DIR``, else ``$XDG_CACHE_HOME/motorlink``, else ``~/.cache/motorlink``.
"""
from __future__ import annotations

from .eccentricity import angular_average, angular_integral, fourier_split, permeance_series
from .latex import element_latex, matrix_entries_latex
from .models import BeamModels, ElementModels, MotorModels, clear_memory_cache, element_models
from .to_casadi import NumpyEvaluator, sympy_to_casadi

__all__ = [
    "element_models",
    "ElementModels",
    "BeamModels",
    "MotorModels",
    "clear_memory_cache",
    "sympy_to_casadi",
    "NumpyEvaluator",
    "matrix_entries_latex",
    "element_latex",
    "angular_average",
    "angular_integral",
    "fourier_split",
    "permeance_series",
]
