"""motorlink.design: what a user describes (Section 4 (1)-(4) of the paper).

Frozen specs (:mod:`.specs`), quantities with units (:mod:`.units`), TOML load/save with
validation of every problem at once (:mod:`.io`), MMF estimates from the motor ratings
(:mod:`.motor_estimates`) and the paper's presets (:mod:`.presets`).  Hands a validated
:class:`Design` to ``materials``, ``symbolic`` and ``model``.
"""
from .io import design_from_dict, design_to_dict, dumps_design, load_design, save_design
from .motor_estimates import MMFEstimate, estimate_mmf, mmf_details, rated_slip, with_estimated_mmf
from .presets import PRESETS, list_presets, load_preset, paper_design, write_preset
from .specs import (
    BraidedComposite,
    Design,
    DesignWarning,
    Fibre,
    Linkage,
    LinkSpec,
    Matrix,
    Mesh,
    MotorSpec,
    OperatingPoint,
    Options,
    ShaftSpec,
    EccentricitySpec,
)
from .units import format_quantity, to_si

__all__ = [
    "Fibre",
    "Matrix",
    "BraidedComposite",
    "LinkSpec",
    "ShaftSpec",
    "EccentricitySpec",
    "MotorSpec",
    "Linkage",
    "OperatingPoint",
    "Mesh",
    "Options",
    "Design",
    "DesignWarning",
    "to_si",
    "format_quantity",
    "design_from_dict",
    "design_to_dict",
    "load_design",
    "save_design",
    "dumps_design",
    "estimate_mmf",
    "mmf_details",
    "with_estimated_mmf",
    "rated_slip",
    "MMFEstimate",
    "PRESETS",
    "list_presets",
    "load_preset",
    "paper_design",
    "write_preset",
]
