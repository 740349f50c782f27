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

__all__ = [
    "__version__",
    "AssemblyError",
    "ConvergenceError",
    "DerivationError",
    "DesignError",
    "MotorlinkError",
    "UnitError",
    "UnsupportedTermError",
]
