"""The element models of a design, evaluated with its numbers (``motorlink elements``).

:func:`element_numbers` evaluates the symbolic element models
(:func:`motorlink.symbolic.element_models`, derived once and cached) for one design: the motor
element (Eq. 7: mass ``m1``, stiffness ``k1`` and the magnetic stiffness parts ``K11, K12, K13``
of Eq. 33, from the motor's air gap and MMFs) and, per link, its beam element (Eq. 16) with the
link's effective braided-composite modulus and density (Section 2.2, Eq. 9-14). Hands an
:class:`ElementNumbers` (with ``to_dict()``, ``summary()``, ``to_frame()``) to the command line.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..materials import effective_material
from ..symbolic import element_models

if TYPE_CHECKING:
    import pandas as pd

    from ..design.specs import Design

__all__ = ["BeamElementNumbers", "ElementNumbers", "element_numbers"]

#: The motor element's DOFs (Eq. 7): u1, u2 rotor transverse, u3, u4 shaft torsion.
MOTOR_DOFS = ("u1", "u2", "u3", "u4")


def _matrix_lines(a: np.ndarray) -> list[str]:
    return ["    [" + " ".join(f"{x:10.4g}" for x in row) + "]" for row in np.asarray(a)]


@dataclass(frozen=True)
class BeamElementNumbers:
    """The beam element (Eq. 16) of one link with the design's numbers.

    Attributes
    ----------
    link : the link's name (``crank``, ``coupler``, ``rocker``).
    elements : number of beam elements of the link (the mesh).
    element_length : length of one element l / n [m].
    axial_stiffness : EA [N] with the effective axial modulus E_x of the braid.
    bending_stiffness : EI [N m^2].
    mass_per_length : rho A [kg/m].
    mass, stiffness : the element's 8 x 8 matrices m2, k2 (axial DOFs 0 and 4).
    """

    link: str
    elements: int
    element_length: float
    axial_stiffness: float
    bending_stiffness: float
    mass_per_length: float
    mass: np.ndarray
    stiffness: np.ndarray

    @property
    def element_mass(self) -> float:
        """The element's mass [kg]: the sum of the axial block of m2 (rho A l for a consistent bar)."""
        return float(self.mass[np.ix_([0, 4], [0, 4])].sum())

    def to_dict(self) -> dict[str, float | int]:
        """``{"elements", "element_length_m", "EA_n", "EI_n_m2", "rho_a_kg_m", "element_mass_kg", "trace_k2"}``."""
        return {"elements": self.elements, "element_length_m": self.element_length, "EA_n": self.axial_stiffness,
                "EI_n_m2": self.bending_stiffness, "rho_a_kg_m": self.mass_per_length,
                "element_mass_kg": self.element_mass, "trace_k2": float(np.trace(self.stiffness))}

    def summary(self) -> str:
        """One line: elements, their length, EA, EI, rho A, element mass, trace of k2."""
        return (f"{self.link}: {self.elements} beam element(s) of {self.element_length * 1e3:.1f} mm, "
                f"EA = {self.axial_stiffness:.4g} N, EI = {self.bending_stiffness:.4g} N m^2, "
                f"rho A = {self.mass_per_length:.4g} kg/m; element mass {self.element_mass:.4g} kg, "
                f"trace(k2) = {float(np.trace(self.stiffness)):.4g}")


@dataclass(frozen=True)
class ElementNumbers:
    """The element models of a design with its numbers (:func:`element_numbers`).

    Attributes
    ----------
    design_name : the design's name.
    eccentricity_order, mmf_pole_pairs : the models' eccentricity series order and MMF space harmonic.
    motor_mass, motor_stiffness : the motor element's 4 x 4 ``m1`` [kg, kg m^2] and ``k1``
        [N/m, N m/rad] (Eq. 7) in the DOFs :data:`MOTOR_DOFS`.
    magnetic_stiffness : ``(K11, K12, K13)`` of K01 = K11 + K12 cos(Omega0 t) + K13 sin(Omega0 t)
        (Eq. 33) [N/m], 4 x 4 each (the rotor block is the upper left 2 x 2).
    beams : one :class:`BeamElementNumbers` per link, in the design's order.
    """

    design_name: str
    eccentricity_order: int
    mmf_pole_pairs: int
    motor_mass: np.ndarray
    motor_stiffness: np.ndarray
    magnetic_stiffness: tuple[np.ndarray, np.ndarray, np.ndarray]
    beams: tuple[BeamElementNumbers, ...]

    def to_dict(self) -> dict:
        """JSON-ready (``motorlink elements --json``): ``design``, ``eccentricity_order``,
        ``mmf_pole_pairs``, ``motor`` (``dofs``, ``mass_m1``, ``stiffness_k1``,
        ``magnetic_stiffness_rotor_block`` K11..K13) and ``links`` (:meth:`BeamElementNumbers.to_dict`)."""
        return {"design": self.design_name, "eccentricity_order": self.eccentricity_order,
                "mmf_pole_pairs": self.mmf_pole_pairs,
                "motor": {"dofs": list(MOTOR_DOFS), "mass_m1": self.motor_mass.tolist(),
                          "stiffness_k1": self.motor_stiffness.tolist(),
                          "magnetic_stiffness_rotor_block": {n: k[:2, :2].tolist() for n, k in
                                                             zip(("K11", "K12", "K13"), self.magnetic_stiffness)}},
                "links": {b.link: b.to_dict() for b in self.beams}}

    def summary(self) -> str:
        """The motor element's matrices and one line per link's beam element (``motorlink elements``)."""
        lines = [f"Element models (eccentricity series order {self.eccentricity_order}, MMF space harmonic "
                 f"{self.mmf_pole_pairs})",
                 "  motor element, DOFs (u1, u2 rotor transverse; u3, u4 shaft torsion)",
                 "   mass m1 [kg, kg m^2]:", *_matrix_lines(self.motor_mass),
                 "   stiffness k1 [N/m, N m/rad]:", *_matrix_lines(self.motor_stiffness),
                 "   magnetic stiffness K01 = K11 + K12 cos(Omega0 t) + K13 sin(Omega0 t) [N/m], rotor block:"]
        for name, k in zip(("K11", "K12", "K13"), self.magnetic_stiffness):
            lines.append(f"    {name}: " + "  ".join(f"{x:11.4g}" for x in np.ravel(k[:2, :2])))
        lines += ["  " + b.summary() for b in self.beams]
        return "\n".join(lines)

    def to_frame(self) -> pd.DataFrame:
        """One row per link: its beam elements (the columns of :meth:`BeamElementNumbers.to_dict`)."""
        import pandas as pd

        return pd.DataFrame([{"link": b.link, **b.to_dict()} for b in self.beams])


def element_numbers(design: Design) -> ElementNumbers:
    """The element models of ``design`` evaluated with its numbers (module docstring).

    The symbolic models are those of the design's eccentricity series order and MMF space
    harmonic (derived once, then read from the cache); each link's beam element uses the
    effective axial modulus and density of its braided composite and the design's mesh.
    """
    em = element_models(eccentricity_order=design.options.eccentricity_order,
                        mmf_pole_pairs=design.motor.mmf_pole_pairs)
    m, sh = design.motor, design.motor.shaft
    mass = np.array(em.motor.mass(sh.l11, sh.l12, sh.l13, sh.density * sh.area, sh.density * sh.polar_moment,
                                  m.rotor_mass, m.rotor_inertia), dtype=float)
    stiff = np.array(em.motor.stiffness(sh.l11, sh.l12, sh.l13, sh.youngs_modulus * sh.second_moment,
                                        sh.shear_modulus * sh.polar_moment), dtype=float)
    k11, k12, k13 = (np.array(x, dtype=float) for x in em.motor.magnetic_stiffness_parts(
        m.stator_inner_radius, m.core_length, m.permeance, m.sigma, m.stator_mmf, m.rotor_mmf, m.current_phase))
    beams = []
    for link_name, link in design.links.items():
        eff = effective_material(link.material)
        n_el = int(getattr(design.mesh, link_name))
        le = link.length / n_el
        mb = np.array(em.beam.mass(le, eff.density * link.area), dtype=float)
        kb = np.array(em.beam.stiffness(le, eff.axial_modulus * link.area, eff.axial_modulus * link.second_moment),
                      dtype=float)
        beams.append(BeamElementNumbers(link_name, n_el, le, eff.axial_modulus * link.area,
                                        eff.axial_modulus * link.second_moment, eff.density * link.area, mb, kb))
    return ElementNumbers(design.name, em.order, em.mmf_pole_pairs, mass, stiff, (k11, k12, k13), tuple(beams))
