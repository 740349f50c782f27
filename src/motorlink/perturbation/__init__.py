"""motorlink.perturbation: frequency factors, resonance cases and multiple scales (paper Section 3).

The multiple-scales engine works on any set of weakly nonlinear oscillators
(:class:`WeaklyNonlinearSystem`, the paper's Eq. (36) form): solvability conditions,
modulation equations (polar and Cartesian), frequency response, backbone and stability.
"""
from .cases import ResonanceCase, near_resonances
from .frequency_factors import FrequencyFactor, frequency_factors
from .interference import InterferenceDiagram, interference_diagram
from .mms import SolvabilityResult, solvability_conditions
from .oscillators import OrderedSystem, WeaklyNonlinearSystem
from .resonance import ResonanceCondition, ResonanceReport, check_resonances
from .evaluation import MMSResponse, evaluate_request
from .response import FrequencyResponseRelation
from .steady_states import SteadyState, slow_flow_eigenvalues, stability_boundaries, steady_states

__all__ = [
    "FrequencyFactor",
    "frequency_factors",
    "ResonanceCondition",
    "ResonanceReport",
    "check_resonances",
    "InterferenceDiagram",
    "interference_diagram",
    "WeaklyNonlinearSystem",
    "OrderedSystem",
    "SolvabilityResult",
    "solvability_conditions",
    "ResonanceCase",
    "near_resonances",
    "FrequencyResponseRelation",
    "MMSResponse",
    "SteadyState",
    "steady_states",
    "stability_boundaries",
    "slow_flow_eigenvalues",
    "evaluate_request",
]
