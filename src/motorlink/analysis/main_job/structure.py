"""Stages 1-2 of the main job: the links' material and the element models.

:func:`material_stage` gives the effective braided-composite properties of every link
(Section 2.2, Eq. 9-14: micromechanics, the stiffness rotated to the four yarn directions and
averaged); :func:`elements_stage` the symbolic element models (Eq. 1-16, Appendix) and their
numbers for the design: the motor element's ``m1``, ``k1`` and magnetic stiffness parts
``K11, K12, K13`` (Eq. 7, 33) and each link's beam element (Eq. 16) with the material of
stage 1. Both hand their typed results to the report and to the later stages.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from ...materials import effective_material
from ...symbolic import element_models
from ..elements import element_numbers

if TYPE_CHECKING:
    from ...design.specs import Design
    from ...materials.braided import EffectiveMaterial
    from ...symbolic.models import ElementModels
    from .settings import AnalysisSettings

__all__ = ["MaterialStage", "ElementsStage", "material_stage", "elements_stage"]


@dataclass(frozen=True)
class MaterialStage:
    """The effective material of every link (Eq. 9-14).

    Attributes
    ----------
    materials : link name -> :class:`~motorlink.materials.braided.EffectiveMaterial`.
    rows : one row per link (moduli [GPa], density, braid angles, EA, EI, rho A).
    figure_links : the links whose material is drawn (the first of each distinct material).
    """

    materials: dict[str, EffectiveMaterial]
    rows: tuple[dict[str, Any], ...]
    figure_links: tuple[str, ...]

    def to_frame(self) -> pd.DataFrame:
        """The table ``tables/material.csv``: one row per link."""
        return pd.DataFrame(list(self.rows))

    def stiffness_frame(self) -> pd.DataFrame:
        """The averaged stiffness of the first link [GPa] (``tables/material_stiffness_gpa.csv``)."""
        first = next(iter(self.materials.values()))
        frame = pd.DataFrame(first.stiffness / 1e9, columns=[f"C{j + 1}" for j in range(6)])
        frame.insert(0, "row", [f"C{i + 1}" for i in range(6)])
        return frame

    def plot(self, link: str | None = None) -> Any:
        """The moduli of ``link``'s material against the braid angle (default: the first link)."""
        return self.materials[link or next(iter(self.materials))].plot()

    def to_dict(self) -> dict[str, dict[str, float]]:
        """``{link: {E_x_gpa, G_xz_gpa, density_kg_m3}}`` for ``summary.json``."""
        return {r["link"]: {"E_x_gpa": r["E_x_gpa"], "G_xz_gpa": r["G_xz_gpa"], "density_kg_m3": r["density_kg_m3"]}
                for r in self.rows}

    def summary(self) -> str:
        """``crank E_x = 53.04 GPa, ...``."""
        return ", ".join(f"{r['link']} E_x = {r['E_x_gpa']:.2f} GPa" for r in self.rows)


def material_stage(design: Design, settings: AnalysisSettings | None = None) -> MaterialStage:
    """The effective braided-composite properties of every link of ``design`` (Eq. 9-14)."""
    mats: dict[str, EffectiveMaterial] = {}
    rows = []
    seen: dict[str, str] = {}
    for name, link in design.links.items():
        eff = effective_material(link.material)
        mats[name] = eff
        c = link.material
        rows.append({
            "link": name,
            "E_x_gpa": eff.axial_modulus / 1e9,
            "G_xz_gpa": eff.shear_modulus / 1e9,
            "density_kg_m3": eff.density,
            "braid_angle_alpha_deg": math.degrees(c.braid_angle),
            "braid_angle_beta_deg": math.degrees(c.braid_angle_beta),
            "fibre_volume_fraction": c.fibre_volume_fraction,
            "micromechanics": c.micromechanics,
            "EA_n": eff.axial_modulus * link.area,
            "EI_nm2": eff.axial_modulus * link.second_moment,
            "rhoA_kg_m": eff.density * link.area,
        })
        seen.setdefault(repr(c), name)
    return MaterialStage(mats, tuple(rows), tuple(seen.values()))


@dataclass(frozen=True)
class ElementsStage:
    """The element models (Eq. 1-16) and their numbers for the design.

    Attributes
    ----------
    models : the symbolic :class:`~motorlink.symbolic.models.ElementModels` (SymPy and CasADi).
    motor_numbers : ``m1``, ``k1``, ``K11``, ``K12``, ``K13`` of the motor element (SI).
    beam_numbers : link -> (element length [m], mass matrix m2, stiffness matrix k2) (Eq. 16),
        empty when the material stage did not run.
    """

    models: ElementModels
    motor_numbers: dict[str, np.ndarray]
    beam_numbers: dict[str, tuple[float, np.ndarray, np.ndarray]] = field(default_factory=dict)

    def to_frame(self) -> pd.DataFrame:
        """``tables/elements_motor.csv``: the nonzero upper-triangle entries of the motor element."""
        rows = []
        for nm in ("m1", "k1", "K11", "K12", "K13"):
            A = self.motor_numbers[nm]
            for i in range(A.shape[0]):
                for j in range(i, A.shape[1]):
                    if A[i, j] != 0:
                        rows.append({"matrix": nm, "i": i + 1, "j": j + 1, "value": float(A[i, j])})
        return pd.DataFrame(rows)

    def beam_frame(self) -> pd.DataFrame:
        """``tables/elements_beam.csv``: the nonzero upper-triangle entries of each link's beam element."""
        rows = []
        for link_name, (le, mb, kb) in self.beam_numbers.items():
            for nm, A in (("m2", mb), ("k2", kb)):
                for i in range(8):
                    for j in range(i, 8):
                        if A[i, j] != 0:
                            rows.append({"link": link_name, "element_length_m": le, "matrix": nm, "i": i + 1,
                                         "j": j + 1, "value": float(A[i, j])})
        return pd.DataFrame(rows)

    def summary(self) -> str:
        """Where the models came from and how long they took."""
        return f"{self.models.source} in {self.models.seconds:.2f} s"


def elements_stage(design: Design, settings: AnalysisSettings | None = None,
                   material: MaterialStage | None = None) -> ElementsStage:
    """The element models of ``design`` with its numbers (those of ``motorlink elements``:
    :func:`motorlink.analysis.elements.element_numbers`); the beam elements are listed when the
    material stage ran."""
    numbers = element_numbers(design)
    motor = {"m1": numbers.motor_mass, "k1": numbers.motor_stiffness,
             **dict(zip(("K11", "K12", "K13"), numbers.magnetic_stiffness))}
    beams = ({b.link: (b.element_length, b.mass, b.stiffness) for b in numbers.beams}
             if material is not None else {})
    models = element_models(eccentricity_order=design.options.eccentricity_order,
                            mmf_pole_pairs=design.motor.mmf_pole_pairs)  # the in-memory model of element_numbers
    return ElementsStage(models, motor, beams)
