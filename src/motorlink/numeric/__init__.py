"""motorlink.numeric: numeric periodic steady states of any ODE with periodic excitation.

Problems (:mod:`.problem`) -> discretisations (collocation, harmonic balance, shooting; the
name registry :data:`SOLVERS`) -> Newton / pseudo-arclength continuation with Floquet stability
and bifurcation detection (:mod:`.continuation`, :mod:`.floquet`) -> results
(:class:`PeriodicOrbit`, :class:`FrequencyResponse`, :class:`Backbone`), plus time integration
(:mod:`.simulate`) and spectra (:mod:`.spectrum`).  The motor-linkage model hands its
``M q'' + C q' + K(t) q + f_nl = F(t)`` (paper Eqs. (36)-(37)) to
:meth:`PeriodicProblem.from_second_order`.
"""
from motorlink.numeric.collocation import CollocationDiscretization
from motorlink.numeric.continuation import backbone, continue_branch, frequency_response, switch_branch
from motorlink.numeric.floquet import hill_multipliers, stability_label
from motorlink.numeric.harmonic_balance import HarmonicBalanceDiscretization, refine_harmonics
from motorlink.numeric.options import (
    CollocationOptions,
    ContinuationOptions,
    HarmonicBalanceOptions,
    ShootingOptions,
)
from motorlink.numeric.problem import (
    PeriodicProblem,
    chain_example,
    duffing_example,
    mathieu_example,
    parametric_duffing_example,
    problem_from_oscillator_file,
)
from motorlink.numeric.qp_continuation import TorusContinuationOptions, continue_torus
from motorlink.numeric.qp_results import QuasiPeriodicBranch
from motorlink.numeric.qp_stability import lyapunov_exponents, torus_exponents
from motorlink.numeric.quasi_periodic import QuasiPeriodicResponse, solve_quasi_periodic
from motorlink.numeric.results import Backbone, FrequencyResponse, PeriodicOrbit, SpecialPoint
from motorlink.numeric.shooting import ShootingDiscretization
from motorlink.numeric.simulate import TimeResponse, simulate, steady_state
from motorlink.numeric.solvers import SOLVERS, list_solvers, make_discretization, solve_orbit
from motorlink.numeric.spectral_lines import label_line, label_spectrum_peaks
from motorlink.numeric.spectrum import Spectrum, amplitude_spectrum, find_peaks, label_peaks
from motorlink.numeric.torus_problem import torus_problem_from_oscillator_file

__all__ = [
    "PeriodicProblem", "duffing_example", "mathieu_example", "parametric_duffing_example", "chain_example",
    "problem_from_oscillator_file",
    "CollocationOptions", "HarmonicBalanceOptions", "ShootingOptions", "ContinuationOptions",
    "CollocationDiscretization", "HarmonicBalanceDiscretization", "ShootingDiscretization",
    "SOLVERS", "list_solvers", "make_discretization", "solve_orbit", "refine_harmonics",
    "frequency_response", "continue_branch", "backbone", "switch_branch",
    "hill_multipliers", "stability_label",
    "PeriodicOrbit", "FrequencyResponse", "Backbone", "SpecialPoint",
    "simulate", "steady_state", "TimeResponse",
    "Spectrum", "amplitude_spectrum", "find_peaks", "label_peaks",
    "solve_quasi_periodic", "QuasiPeriodicResponse",
    "continue_torus", "TorusContinuationOptions", "QuasiPeriodicBranch", "torus_exponents", "lyapunov_exponents",
    "label_line", "label_spectrum_peaks", "torus_problem_from_oscillator_file",
]
