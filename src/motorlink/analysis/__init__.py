"""Where a design meets the engines (see ARCHITECTURE.md).

* :mod:`.design_modal` — a design's Eq. (36) on its coupled modes mapped onto the
  multiple-scales engine (:mod:`motorlink.perturbation`) and onto the numeric engine
  (:mod:`motorlink.numeric`), its resonance cases and their solvability conditions.
* :mod:`.design_response` — a design's steady-state and time responses (Eq. 34 and 36):
  frequency-response curves of its cases, time integration and spectra.

The engines never import this package, nor each other.
"""
