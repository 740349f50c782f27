"""motorlink: nonlinear vibration of motor-driven elastic linkages.

A three-phase AC motor drives a four-bar linkage whose links are 3D four-directional
braided composite beams (Chen et al.'s 24-DOF finite-element model, Eq. 1-36):

``design`` (what the user describes) → ``materials`` (effective composite) →
``symbolic`` (SymPy element models, exported to CasADi) → ``model`` (the assembled
motor–linkage system, its modes and modal equations) → ``perturbation`` (frequency
factors, resonance cases, multiple scales) and ``numeric`` (time response,
collocation, harmonic balance, continuation) → ``reports``.

The subpackages are imported on demand; the most used names are re-exported here.
"""
from __future__ import annotations

__version__ = "0.1.0"

from .errors import (  # noqa: F401
    AssemblyError,
    ConvergenceError,
    DerivationError,
    DesignError,
    MotorlinkError,
    UnitError,
    UnsupportedTermError,
)

#: The most used names, imported on first use (``motorlink.load_design`` ...), so that
#: ``import motorlink`` stays light.
_LAZY = {
    "load_design": "design",
    "save_design": "design",
    "paper_design": "design",
    "list_presets": "design",
    "Design": "design",
    "effective_material": "materials",
    "element_models": "symbolic",
    "build_system": "model",
    "MotorLinkageSystem": "model",
    "ModalSystem": "model",
    "check_resonances": "perturbation",
    "frequency_factors": "perturbation",
    "interference_diagram": "perturbation",
    "WeaklyNonlinearSystem": "perturbation",
    "solvability_conditions": "perturbation",
    "paper_resonance_analysis": "perturbation",
    "PeriodicProblem": "numeric",
    "frequency_response": "numeric",
    "backbone": "numeric",
    "solve_orbit": "numeric",
    "simulate": "numeric",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'motorlink' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "__version__",
    "AssemblyError",
    "ConvergenceError",
    "DerivationError",
    "DesignError",
    "MotorlinkError",
    "UnitError",
    "UnsupportedTermError",
    *_LAZY,
]
