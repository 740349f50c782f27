"""motorlink.materials: fibre + matrix → UD lamina → four rotated yarns → effective C̄.

Paper Section 2.2 (Eq. 9-14, Fig. 4-5) and Section 4 (3)-(4).
:func:`effective_material` is the entry point; :func:`design_materials` the material of every link of a
design (``motorlink material``).
"""
from __future__ import annotations

from .braided import (
    DesignMaterials,
    EffectiveMaterial,
    average_stiffness,
    design_materials,
    effective_material,
    material_report,
)
from .lamina import VOIGT_ORDER, compliance_matrix, isotropic_stiffness, stiffness_closed_form, stiffness_matrix
from .micromechanics import (
    MICROMECHANICS,
    LaminaProperties,
    chamis,
    chamis_modulus,
    halpin_tsai,
    halpin_tsai_modulus,
    lamina_properties,
    reuss_mean,
    rule_of_mixtures,
    voigt_mean,
)
from .rotation import (
    YARN_SIGNS,
    rotate_stiffness,
    strain_bond_matrix,
    stress_bond_matrix,
    yarn_directions,
    yarn_frame,
)

__all__ = [
    "EffectiveMaterial",
    "effective_material",
    "average_stiffness",
    "material_report",
    "DesignMaterials",
    "design_materials",
    "VOIGT_ORDER",
    "compliance_matrix",
    "stiffness_matrix",
    "stiffness_closed_form",
    "isotropic_stiffness",
    "MICROMECHANICS",
    "LaminaProperties",
    "lamina_properties",
    "rule_of_mixtures",
    "chamis",
    "halpin_tsai",
    "voigt_mean",
    "reuss_mean",
    "chamis_modulus",
    "halpin_tsai_modulus",
    "YARN_SIGNS",
    "yarn_directions",
    "yarn_frame",
    "strain_bond_matrix",
    "stress_bond_matrix",
    "rotate_stiffness",
]
