"""The paper's own modal system (Eq. 36) through the multiple-scales engine (Section 3-4).

Implements, for a :class:`~motorlink.design.specs.Design`, the chain the paper follows in
Section 4: the modal equations (Eq. 36) with the design's OWN coefficients, the frequency
factors (Eq. 37) and the resonance conditions (1)-(7) they meet over the crank cycle, and
for the resonance cases the paper names (super-harmonic 10Ω1 ≈ ω1, combination
Ω0 − Ω1 ≈ ω1 and both at once for the 1-links; Ω0 + Ω1 ≈ ω1 and 11Ω1 ≈ ω1 for the
2-links) plus the cases the check finds near the operating point, the solvability
conditions, modulation equations and frequency-response curves.

Mapping of Eq. (36) onto :meth:`WeaklyNonlinearSystem.from_modal` (term by term, with the
paper's signs; NOTES.md item 7: "los" is cos and K0ε2 multiplies the cos Ω0t term)::

    η̈ + K0 η = Σ_k F0Dk                                   -> forcing (hard), k Ω1, phase arg F0Dk
      + ε[ −(φᵀMU_ε)(U_ε1ᵀφ) η                             -> linear  L = −b uᵀ   ("rotor_stiffness")
           −(φᵀMU_ε) ηᵀK0ε1η                               -> quadratic (−b, K0ε1)  ("rotor_quadratic")
           −(φᵀMU_ε) ηᵀK0ε2η cos Ω0t − (…)K0ε3 sin Ω0t    -> quadratic_parametric (−b, K0ε2|3, Ω0)
                                                              ("rotor_parametric")
           −K011 η                                         -> linear  −K011      ("magnetic_stiffness")
           −K012 η cos Ω0t − K013 η sin Ω0t                -> linear_parametric (−K012|3, Ω0)
                                                              ("magnetic_parametric")
           −C0 η̇ ]                                         -> damping c_r = 2 ξ_r ω_r ("damping")

with b = φᵀMU_ε and u = U_ε1ᵀφ as printed. On the coupled rotor–linkage modes (the default with
the motor, :mod:`motorlink.model.rotor`) the rotor coupling is exact in K0 = diag(ω_r²): u = 0,
b = −J₀ψ_θ (the same torque projection, exactly), F0Dk includes the rotor row's share, C0 the
electromechanical damping; the optional group ``configuration_parametric`` adds the variation
of the coupled modes over the crank cycle, −Σ_k Re(P_k e^{ikΩ1t})η.  φᵀF_Dk(t) = Re(F0Dk e^{ikΩ1t}) = Re F0Dk cos kΩ1t −
Im F0Dk sin kΩ1t.  The natural frequencies enter as symbols ``omega<m>`` (m: the mode
number in the full modal system), Ω1, Ω0 as ``Omega1``, ``Omega0``, all with their values
in ``parameters`` so that resonance is decided exactly on the symbols.

Hands :class:`PaperResonanceAnalysis` (solvability conditions and response curves per case)
to the reports and, through :func:`modal_rhs` / :func:`modal_problem`, the same Eq. (36) as
a CasADi Function to :mod:`motorlink.numeric` (time integration, continuation).
"""
from __future__ import annotations

import hashlib
import json
import math
from collections import OrderedDict
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np
import sympy as sp

from ..errors import DesignError
from ..perturbation.oscillators import WeaklyNonlinearSystem
from ..perturbation.resonance import parse_combination

if TYPE_CHECKING:
    from ..design.specs import Design, PaperData

__all__ = [
    "EPSILON_TERMS",
    "ModalCoefficients",
    "modal_coefficients",
    "modal_oscillators",
    "modal_rhs",
    "modal_problem",
    "effective_frequencies",
    "PaperCase",
    "paper_cases",
    "CaseAnalysis",
    "analyze_case",
    "PaperResonanceAnalysis",
    "paper_resonance_analysis",
    "design_case",
    "case_relation",
    "symbolic_modal_oscillators",
]

#: The groups of ε-terms of Eq. (36) (see the module docstring).
EPSILON_TERMS: tuple[str, ...] = (
    "rotor_stiffness",
    "rotor_quadratic",
    "rotor_parametric",
    "magnetic_stiffness",
    "magnetic_parametric",
    "damping",
)
#: ε-groups that exist but are not in the default bracket: ``configuration_parametric`` is the
#: variation of the coupled modes' stiffness over the crank cycle (ModalSystem.parametric), up
#: to ±40 % of ω_r² for the paper's designs: too large for a first-order perturbation, so it is
#: asked for explicitly (the configuration-dependent Eq. 34 carries it exactly).
OPTIONAL_EPSILON_TERMS: tuple[str, ...] = ("configuration_parametric",)

OMEGA0 = sp.Symbol("Omega0", real=True)
OMEGA1 = sp.Symbol("Omega1", real=True)
EPS = sp.Symbol("eps", real=True)


def _omega_symbol(mode: int) -> sp.Symbol:
    return sp.Symbol(f"omega{mode}", real=True)


def _exact(a: Any) -> np.ndarray:
    """Float array -> object array of exact decimal rationals (``repr`` digits).

    The engine decides resonance by exact equality of frequency expressions; float
    coefficients would turn the O(1) stiffness into ``1.0*omega**2`` (a SymPy Poly over the
    reals) and hide the resonant key, so every coefficient enters as an exact rational.
    """
    arr = np.asarray(a, float)
    out = np.empty(arr.shape, dtype=object)
    for idx, x in np.ndenumerate(arr):
        out[idx] = sp.Integer(0) if x == 0 else sp.Rational(repr(float(x)))
    return out


def _check_terms(epsilon_terms: Sequence[str]) -> tuple[str, ...]:
    terms = tuple(epsilon_terms)
    bad = [t for t in terms if t not in EPSILON_TERMS + OPTIONAL_EPSILON_TERMS]
    if bad:
        raise DesignError(f"epsilon_terms = {list(terms)!r}: unknown {bad}; allowed are "
                          f"{list(EPSILON_TERMS + OPTIONAL_EPSILON_TERMS)}")
    return terms


# ----------------------------------------------------------------- coefficients
@dataclass(frozen=True)
class ModalCoefficients:
    """The coefficients of Eq. (36) restricted to the retained modes.

    Attributes
    ----------
    modes : 1-based mode numbers (in the full modal system) of the retained modes.
    omega, xi : (r,) ω_r [rad/s] and ξ_r.
    F0D : (N, r) complex: φᵀF_Dk(t) = Re(F0D_k e^{ikΩ1t}).
    b : (r,) the rotor participation: the torque T enters mode r as −b_r T/J₀ (the paper's
        φᵀMU_ε; on the coupled modes exactly −J₀ψ_θ).   u : (r,) U_ε1ᵀφ, the paper's O(ε) rotor
        stiffness −b uᵀ (0 on the coupled modes and for the ideal drive).
    K01 : (3, r, r) K011, K012, K013.   K0eps : (3, r, r) K0ε1, K0ε2, K0ε3.
    crank_speed, magnetic_frequency : Ω1, Ω0 [rad/s] (nominal).
    force_scale : factor the F0D were multiplied by (see :meth:`scaled`).
    F0D_mean : (r,) modal projection of the mean (k = 0) self-excitation force, which the
        paper's Σ from k = 1 leaves out (used only with ``include_mean_force``).
    damping_matrix : (r, r) full C0 (structural + electromechanical on the coupled modes), or
        None (diagonal 2ξω). The multiple-scales mapping keeps its diagonal (off-diagonal damping
        is non-resonant at first order unless two retained modes are in 1:1 resonance).
    parametric : (P, r, r) complex, Σ_k Re(P_k e^{ikΩ1t}) (ModalSystem.parametric), or None.
    magnetic_lines, magnetic_F0D : the eccentricity / unbalance forcing lines (a, n) at
        a ω0 + n Ω1 = (a/2)Ω0 + nΩ1 and their (L, r) complex modal amplitudes (hard forcing, like
        F0Dk; :mod:`motorlink.model.magnetic_path`).
    """

    modes: tuple[int, ...]
    omega: np.ndarray
    xi: np.ndarray
    F0D: np.ndarray
    b: np.ndarray
    u: np.ndarray
    K01: np.ndarray
    K0eps: np.ndarray
    crank_speed: float
    magnetic_frequency: float
    force_scale: float = 1.0
    F0D_mean: np.ndarray | None = None
    damping_matrix: np.ndarray | None = None
    parametric: np.ndarray | None = None
    magnetic_lines: tuple[tuple[int, int], ...] = ()
    magnetic_F0D: np.ndarray | None = None

    @property
    def has_omega0_forcing(self) -> bool:
        """Whether a forcing line contains Ω0 (then the response is quasi-periodic in Ω1)."""
        return any(a != 0 for a, _ in self.magnetic_lines)

    @property
    def count(self) -> int:
        """Number of modes kept (length of ``modes``)."""
        return len(self.modes)

    @property
    def damping(self) -> np.ndarray:
        """c_r = 2 ξ_r ω_r (C0 of Eq. 36)."""
        return 2.0 * self.xi * self.omega

    def linear(self, epsilon_terms: Sequence[str] = EPSILON_TERMS) -> np.ndarray:
        """L of the ε-term L η: −b uᵀ ("rotor_stiffness") − K011 ("magnetic_stiffness")."""
        L = np.zeros((self.count, self.count))
        if "rotor_stiffness" in epsilon_terms:
            L -= np.outer(self.b, self.u)
        if "magnetic_stiffness" in epsilon_terms:
            L -= self.K01[0]
        return L

    def scaled(self, factor: float) -> "ModalCoefficients":
        """A copy with the self-excitation force multiplied by ``factor`` (F_D ∝ Ω1², Eq. 29-30)."""
        mean = None if self.F0D_mean is None else self.F0D_mean * factor
        return replace(self, F0D=self.F0D * factor, force_scale=self.force_scale * factor, F0D_mean=mean)

    def sizes(self) -> dict[str, float]:
        """Largest magnitude of every coefficient group (the honest measure of what couples)."""
        L = np.outer(self.b, self.u)
        w2 = self.omega ** 2
        return {
            "max|F0Dk|": float(np.abs(self.F0D).max()) if self.F0D.size else 0.0,
            "max|b u^T|": float(np.abs(L).max()),
            "max|b_r u_r|/omega_r^2": float(np.max(np.abs(np.diag(L)) / w2)),
            "max|K011|": float(np.abs(self.K01[0]).max()),
            "max|K012|": float(np.abs(self.K01[1]).max()),
            "max|K013|": float(np.abs(self.K01[2]).max()),
            "max|K0eps1|": float(np.abs(self.K0eps[0]).max()),
            "max|K0eps2|": float(np.abs(self.K0eps[1]).max()),
            "max|K0eps3|": float(np.abs(self.K0eps[2]).max()),
            "max|b| (rotor participation)": float(np.abs(self.b).max()),
            "max|u| (O(eps) rotor stiffness)": float(np.abs(self.u).max()),
        }


def _clean(a: np.ndarray, tol: float) -> np.ndarray:
    a = np.array(a, copy=True)
    m = np.abs(a).max() if a.size else 0.0
    if m > 0:
        a[np.abs(a) < tol * m] = 0
    return a


def modal_coefficients(modal_system: Any, modes: Sequence[int] | None = None, *, zero_tolerance: float = 1e-12
                       ) -> ModalCoefficients:
    """The Eq. (36) coefficients of ``modal_system`` for the 1-based ``modes`` (default all).

    Entries smaller than ``zero_tolerance`` times the largest entry of their array are set to
    exactly zero (round-off of projections on uncoupled blocks).
    """
    n = modal_system.count
    modes = tuple(range(1, n + 1)) if modes is None else tuple(int(m) for m in modes)
    if not modes or any(not (1 <= m <= n) for m in modes) or len(set(modes)) != len(modes):
        raise DesignError(f"modes = {modes!r}: must be distinct mode numbers in [1, {n}]")
    if not (0 <= zero_tolerance < 1e-3):
        raise DesignError(f"zero_tolerance = {zero_tolerance!r}: must lie in [0, 1e-3)")
    i = np.array(modes) - 1
    ix = np.ix_(i, i)
    return ModalCoefficients(
        modes=modes,
        omega=np.asarray(modal_system.omega, float)[i],
        xi=np.asarray(modal_system.xi, float)[i],
        F0D=_clean(np.asarray(modal_system.F0D)[:, i], zero_tolerance),
        b=_clean(np.asarray(modal_system.phiT_M_Ueps, float)[i], zero_tolerance),
        u=_clean(np.asarray(modal_system.Ueps1_phi, float)[i], zero_tolerance),
        K01=np.stack([_clean(k[ix], zero_tolerance) for k in modal_system.K01]),
        K0eps=np.stack([_clean(k[ix], zero_tolerance) for k in modal_system.K0eps]),
        crank_speed=float(modal_system.crank_speed),
        magnetic_frequency=float(modal_system.magnetic_frequency),
        F0D_mean=np.asarray(getattr(modal_system, "F0D_mean", np.zeros(n)), float)[i],
        damping_matrix=None if getattr(modal_system, "damping_matrix", None) is None
        else np.asarray(modal_system.damping_matrix, float)[ix],
        parametric=None if getattr(modal_system, "parametric", None) is None
        else _clean(np.asarray(modal_system.parametric)[(slice(None),) + ix], zero_tolerance),
        magnetic_lines=tuple(getattr(modal_system, "magnetic_lines", ()) or ()),
        magnetic_F0D=None if getattr(modal_system, "magnetic_F0D", None) is None
        else np.asarray(modal_system.magnetic_F0D)[:, i],
    )


def _as_coefficients(obj: Any, modes: Sequence[int] | None) -> ModalCoefficients:
    if isinstance(obj, ModalCoefficients):
        if modes is not None and tuple(modes) != obj.modes:
            raise DesignError(f"modes = {modes!r}: the coefficients hold modes {obj.modes}")
        return obj
    return modal_coefficients(obj, modes)


# ----------------------------------------------------------------- Eq. (36) symbolic
def modal_oscillators(
    modal_system: Any,
    *,
    epsilon_terms: Sequence[str] = EPSILON_TERMS,
    modes: Sequence[int] | None = None,
    harmonics: Sequence[int] | None = None,
) -> WeaklyNonlinearSystem:
    """Eq. (36) of ``modal_system`` as a :class:`WeaklyNonlinearSystem` (see the module docstring).

    Parameters
    ----------
    modal_system : :class:`~motorlink.model.modal.ModalSystem` or :class:`ModalCoefficients`.
    epsilon_terms : which groups of the ε-bracket of Eq. (36) to keep (:data:`EPSILON_TERMS`).
    modes : 1-based mode numbers retained (default: all of ``modal_system``).
    harmonics : which k of Σ_k F0Dk to keep (default all 1..N).

    Returns
    -------
    WeaklyNonlinearSystem
        Coordinates ``eta<m>``; symbols ``omega<m>``, ``Omega1``, ``Omega0``, ``eps`` with their
        values in ``parameters``.
    """
    terms = _check_terms(epsilon_terms)
    c = _as_coefficients(modal_system, modes)
    N = c.F0D.shape[0]
    ks = tuple(range(1, N + 1)) if harmonics is None else tuple(int(k) for k in harmonics)
    if any(not (1 <= k <= N) for k in ks):
        raise DesignError(f"harmonics = {ks!r}: must lie in [1, {N}] (the Fourier terms of the modal system)")
    forcing = []
    for k in ks:
        Fk = c.F0D[k - 1]
        if np.any(Fk.real != 0):
            forcing.append((_exact(Fk.real), k * OMEGA1, 0))
        if np.any(Fk.imag != 0):
            forcing.append((_exact(Fk.imag), k * OMEGA1, sp.pi / 2))
    if c.magnetic_F0D is not None:
        for (a, n), Fl in zip(c.magnetic_lines, c.magnetic_F0D):
            w = sp.Rational(a, 2) * OMEGA0 + n * OMEGA1
            if np.any(Fl.real != 0):
                forcing.append((_exact(Fl.real), w, 0))
            if np.any(Fl.imag != 0):
                forcing.append((_exact(Fl.imag), w, sp.pi / 2))
    linear = []
    L = c.linear(terms)
    if np.any(L != 0):
        linear.append(_exact(L))
    lin_par = []
    if "configuration_parametric" in terms:
        if c.parametric is None:
            raise DesignError("epsilon_terms has 'configuration_parametric' but the modal system carries no "
                              "parametric terms (ideal drive or averaged matrices)")
        for k, Pk in enumerate(c.parametric, start=1):
            if np.any(Pk.real != 0):
                lin_par.append((_exact(-Pk.real), k * OMEGA1, "cos"))
            if np.any(Pk.imag != 0):
                lin_par.append((_exact(Pk.imag), k * OMEGA1, "sin"))
    if "magnetic_parametric" in terms:
        if np.any(c.K01[1] != 0):
            lin_par.append((_exact(-c.K01[1]), OMEGA0, "cos"))
        if np.any(c.K01[2] != 0):
            lin_par.append((_exact(-c.K01[2]), OMEGA0, "sin"))
    quad, quad_par = [], []
    if np.any(c.b != 0):
        nb = _exact(-c.b)
        if "rotor_quadratic" in terms and np.any(c.K0eps[0] != 0):
            quad.append((nb, _exact(c.K0eps[0])))
        if "rotor_parametric" in terms:
            if np.any(c.K0eps[1] != 0):
                quad_par.append((nb, _exact(c.K0eps[1]), OMEGA0, "cos"))
            if np.any(c.K0eps[2] != 0):
                quad_par.append((nb, _exact(c.K0eps[2]), OMEGA0, "sin"))
    params: dict[str, float] = {f"omega{m}": float(w) for m, w in zip(c.modes, c.omega)}
    params.update({"Omega1": c.crank_speed, "Omega0": c.magnetic_frequency, "eps": 1.0})
    return WeaklyNonlinearSystem.from_modal(
        [_omega_symbol(m) for m in c.modes],
        _exact(c.damping) if "damping" in terms else None,
        forcing=forcing,
        linear=linear,
        linear_parametric=lin_par,
        quadratic=quad,
        quadratic_parametric=quad_par,
        parameters=params,
        names=[f"eta{m}" for m in c.modes],
    )


# ----------------------------------------------------------------- Eq. (36) numeric
def modal_rhs(
    modal_system: Any,
    *,
    epsilon_terms: Sequence[str] = EPSILON_TERMS,
    modes: Sequence[int] | None = None,
    eps: float = 1.0,
    include_mean_force: bool = False,
    forcing: str = "speed_squared",
) -> Any:
    """Eq. (36) as a CasADi Function ``(t, eta, deta, p) -> ddeta`` with ``p = [Omega1, Omega0]``.

    The same terms, signs and ε-groups as :func:`modal_oscillators` (ε = ``eps``);
    ``include_mean_force`` adds the k = 0 term φᵀF̄_D of the self-excitation (a static load
    the paper's Σ_{k≥1} leaves out; the configuration-dependent Eq. (34) contains it).
    ``forcing``: ``"speed_squared"`` (default) scales the self-excitation force with the crank
    speed in ``p`` as the inertia force of Eq. (29)-(30) at constant speed does,
    F_D ∝ Ω1² (equal to the computed F0Dk at the speed they were computed for);
    ``"fixed"`` keeps the F0Dk as they are whatever Ω1 is (for comparisons with a
    first-order multiple-scales relation that holds the forcing at its resonant value).
    """
    import casadi as ca

    terms = _check_terms(epsilon_terms)
    c = _as_coefficients(modal_system, modes)
    if not np.isfinite(eps):
        raise DesignError(f"eps = {eps!r}: must be finite")
    r = c.count
    t = ca.SX.sym("t")
    x = ca.SX.sym("eta", r)
    v = ca.SX.sym("deta", r)
    p = ca.SX.sym("p", 2)
    W1, W0 = p[0], p[1]
    if forcing not in ("speed_squared", "fixed"):
        raise DesignError(f"forcing = {forcing!r}: must be 'speed_squared' or 'fixed'")
    N = c.F0D.shape[0]
    k = ca.DM(np.arange(1, N + 1))
    F = ca.mtimes(ca.DM(c.F0D.real.T), ca.cos(k * W1 * t)) - ca.mtimes(ca.DM(c.F0D.imag.T), ca.sin(k * W1 * t))
    if forcing == "speed_squared":  # the F0D hold force_scale * F_D(crank_speed)
        F = F * ((W1 / float(c.crank_speed)) ** 2 / float(c.force_scale))
    if c.magnetic_F0D is not None:  # eccentricity / unbalance lines (a/2)Ω0 + nΩ1 (hard, not scaled)
        for (a, n), Fl in zip(c.magnetic_lines, c.magnetic_F0D):
            w = 0.5 * a * W0 + n * W1
            F = F + ca.DM(Fl.real) * ca.cos(w * t) - ca.DM(Fl.imag) * ca.sin(w * t)
    weak = ca.mtimes(ca.DM(c.linear(terms)), x)
    cw, sw = ca.cos(W0 * t), ca.sin(W0 * t)
    if "magnetic_parametric" in terms:
        weak -= ca.mtimes(ca.DM(c.K01[1]), x) * cw + ca.mtimes(ca.DM(c.K01[2]), x) * sw
    b = ca.DM(c.b)
    if "rotor_quadratic" in terms:
        weak -= b * ca.dot(x, ca.mtimes(ca.DM(c.K0eps[0]), x))
    if "rotor_parametric" in terms:
        weak -= b * (ca.dot(x, ca.mtimes(ca.DM(c.K0eps[1]), x)) * cw + ca.dot(x, ca.mtimes(ca.DM(c.K0eps[2]), x)) * sw)
    if "damping" in terms:
        weak -= (ca.mtimes(ca.DM(c.damping_matrix), v) if c.damping_matrix is not None else ca.DM(c.damping) * v)
    if "configuration_parametric" in terms and c.parametric is not None:
        for k, Pk in enumerate(c.parametric, start=1):
            weak -= (ca.mtimes(ca.DM(Pk.real), x) * ca.cos(k * W1 * t) - ca.mtimes(ca.DM(Pk.imag), x)
                     * ca.sin(k * W1 * t))
    if include_mean_force:
        if c.F0D_mean is None:
            raise DesignError("include_mean_force: these coefficients carry no mean force (F0D_mean)")
        F = F + ca.DM(c.F0D_mean)
    acc = -ca.DM(c.omega ** 2) * x + F + float(eps) * weak
    return ca.Function("eq36", [t, x, v, p], [acc], ["t", "eta", "deta", "p"], ["ddeta"])


def modal_problem(
    modal_system: Any,
    *,
    frequency: str = "Omega1",
    epsilon_terms: Sequence[str] = EPSILON_TERMS,
    modes: Sequence[int] | None = None,
    eps: float = 1.0,
    forcing: str = "speed_squared",
) -> Any:
    """Eq. (36) as a :class:`~motorlink.numeric.problem.PeriodicProblem` (states η, η̇;
    parameters ``Omega1``, ``Omega0``; ``frequency`` names the one that sets the period).
    ``forcing`` as in :func:`modal_rhs` (default: F_D ∝ Ω1², the physical inertia force).

    Raises DesignError when the retained equations are not periodic in that frequency's
    period (Ω0 terms present while continuing in Ω1, or Ω1 forcing while continuing in Ω0).
    """
    import casadi as ca

    from ..numeric.problem import PeriodicProblem

    if frequency not in ("Omega1", "Omega0"):
        raise DesignError(f"frequency = {frequency!r}: must be 'Omega1' or 'Omega0'")
    terms = _check_terms(epsilon_terms)
    c = _as_coefficients(modal_system, modes)
    has_w0 = (("magnetic_parametric" in terms and np.any(c.K01[1:] != 0))
              or ("rotor_parametric" in terms and np.any(c.b != 0) and np.any(c.K0eps[1:] != 0))
              or (c.has_omega0_forcing and c.magnetic_F0D is not None and np.any(c.magnetic_F0D != 0)))
    if frequency == "Omega1" and has_w0:
        raise DesignError("modal_problem: the retained modes carry Ω0 terms (K012, K013 or K0ε2, K0ε3 ≠ 0), so the "
                          "response to kΩ1 and Ω0 is quasi-periodic; drop 'magnetic_parametric'/'rotor_parametric' "
                          "from epsilon_terms or integrate in time")
    if frequency == "Omega0" and np.any(c.F0D != 0):
        raise DesignError("modal_problem: continuing in Omega0 needs Ω1-free equations (the F0Dk forcing makes the "
                          "response quasi-periodic); integrate in time instead")
    f = modal_rhs(c, epsilon_terms=terms, eps=eps, forcing=forcing)
    r = c.count
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", 2 * r)
    p = ca.SX.sym("p", 2)
    xd = ca.vertcat(x[r:], f(t, x[:r], x[r:], p))
    names = tuple(f"eta{m}" for m in c.modes)
    return PeriodicProblem.from_casadi(
        xd, 2 * r, ["Omega1", "Omega0"], t=t, x=x, p=p,
        params={"Omega1": c.crank_speed, "Omega0": c.magnetic_frequency}, frequency=frequency,
        state_names=names + tuple(n + "_dot" for n in names), name="Eq. (36) modal equations",
    )


def effective_frequencies(modal_system: Any, *, epsilon_terms: Sequence[str] = EPSILON_TERMS,
                          modes: Sequence[int] | None = None, eps: float = 1.0) -> np.ndarray:
    """Natural frequencies [Hz] of the constant linear part of Eq. (36), K0 − ε L (L of
    :meth:`ModalCoefficients.linear`: the rotor feedback −b uᵀ and the mean magnetic
    stiffness −K011), ascending: what the undamped modes oscillate at once the O(ε) linear
    terms are not treated as small.  Raises DesignError if one is unstable (λ < 0).
    """
    c = _as_coefficients(modal_system, modes)
    A = np.diag(c.omega ** 2) - eps * c.linear(_check_terms(epsilon_terms))
    lam = np.linalg.eigvals(A)
    if np.any(np.abs(lam.imag) > 1e-9 * np.abs(lam).max()) or np.any(lam.real < 0):
        bad = lam[(np.abs(lam.imag) > 1e-9 * np.abs(lam).max()) | (lam.real < 0)]
        raise DesignError(f"the linear part of Eq. (36) has eigenvalues {bad[:3]} (rad/s)^2: not oscillatory "
                          "(the epsilon terms destabilise the frozen system)")
    return np.sort(np.sqrt(lam.real)) / (2 * math.pi)


# ----------------------------------------------------------------- resonance cases
@dataclass(frozen=True)
class PaperCase:
    """A resonance case: one or several relations ``excitation = natural + eps*sigma``.

    Attributes
    ----------
    name : short name, e.g. ``"10*Omega1 ≈ omega1"``.
    relations : tuple of (Symbol, Expr): the symbol (``Omega1`` or ``Omega0``) and its value.
    vectors : tuple of coefficient tuples over (Omega0, Omega1, omega_1..omega_n) of each
        relation ``vector · base = sigma``.
    detunings : the detuning symbols, one per relation.
    variable : ``"Omega1"`` or ``"Omega0"``: the excitation frequency the curve runs in.
    source : ``"paper"`` (Section 4) or ``"check"`` (found by the resonance check).
    type : resonance type (super-harmonic, combination, multiple, ...).
    """

    name: str
    relations: tuple
    vectors: tuple
    detunings: tuple
    variable: str
    source: str
    type: str


def _vector(c0: int, c1: int, modes: dict[int, int], n: int) -> tuple[int, ...]:
    v = [c0, c1] + [0] * n
    for m, cm in modes.items():
        v[1 + m] += cm
    return tuple(v)


def _relation(vector: Sequence[int], sigma: sp.Symbol, substitute: dict | None = None) -> tuple[sp.Symbol, sp.Expr]:
    """Solve ``vector · (Omega0, Omega1, omega...) = eps*sigma`` for Omega0 (if present) else Omega1."""
    base = [OMEGA0, OMEGA1] + [_omega_symbol(m) for m in range(1, len(vector) - 1)]
    lhs = sum(int(c) * s for c, s in zip(vector, base)) - EPS * sigma
    var = OMEGA0 if vector[0] != 0 else OMEGA1
    if vector[0] == 0 and vector[1] == 0:
        raise DesignError(f"relation {vector}: involves neither Omega0 nor Omega1 (an internal resonance)")
    sol = sp.solve(sp.Eq(lhs, 0), var)[0]
    if substitute:
        sol = sp.expand(sol.xreplace(substitute))
    return var, sp.expand(sol)


def design_case(name: str, vectors: Sequence[Sequence[int]], source: str, type_: str,
                detuning_names: Sequence[str] | None = None) -> PaperCase:
    """A resonance case of a design: ``vectors`` are integer relations over
    (Ω0, Ω1, ω1, …, ωn) with ``vector · frequencies = εσ`` (one per simultaneous condition), each
    solved for Ω0 if it appears, else Ω1 (the excitation is moved, the structure kept).
    ``source`` says where the case comes from (``"paper"``, ``"check"``, ``"user"``)."""
    sig = tuple(sp.Symbol(nm, real=True) for nm in (detuning_names or (
        ["sigma"] if len(vectors) == 1 else [f"sigma{i + 1}" for i in range(len(vectors))])))
    rels = []
    sub: dict = {}
    # relations on Omega1 first, so that an Omega0 relation can use the Omega1 of the case
    order = sorted(range(len(vectors)), key=lambda i: vectors[i][0] != 0)
    out = [None] * len(vectors)
    for i in order:
        var, expr = _relation(vectors[i], sig[i], sub)
        if var in sub:
            raise DesignError(f"case {name!r}: two relations fix {var}")
        sub[var] = expr
        out[i] = (var, expr)
    rels = tuple(out)
    variable = "Omega1" if any(v[1] != 0 and v[0] == 0 for v in vectors) else "Omega0"
    return PaperCase(name, rels, tuple(tuple(v) for v in vectors), sig, variable, source, type_)


def paper_cases(paper: PaperData | Design | None, n_modes: int, *, include_motor: bool = True) -> list[PaperCase]:
    """The resonance cases the paper names for a design: its ``[paper]`` table
    (:class:`~motorlink.design.specs.PaperData`, Section 4), nothing matched by name.

    ``paper`` is the design or its PaperData; None (a design of one's own) gives no cases.
    Each case ``"factor - omega_j"`` becomes a case ``"factor ≈ omega_j"`` on mode j;
    the cases with Ω0 (the motor's magnetic terms) are left out with ``include_motor=False``;
    two or more cases also give the multiple case of all of them at once. For
    ``paper-1links`` with the motor: 10Ω1 ≈ ω1, Ω0 − Ω1 ≈ ω1 and both at once; without it
    10Ω1 ≈ ω1 alone; ``paper-2links``: 11Ω1 ≈ ω1, Ω0 + Ω1 ≈ ω1 and both at once.
    """
    data = getattr(paper, "paper", paper)
    if data is None:
        return []
    kept = []
    for relation, name in zip(data.cases, data.case_names):
        v = parse_combination(relation, n_modes)
        if v[0] != 0 and not include_motor:
            continue
        if v[0] == 0:
            kind = "primary" if abs(v[1]) == 1 else "super-harmonic"
        else:
            kind = "primary" if v[1] == 0 else "combination"
        kept.append((name, v, kind))
    cases = [design_case(name, [v], "paper", kind) for name, v, kind in kept]
    if len(kept) >= 2:
        cases.append(design_case(" & ".join(name for name, _, _ in kept), [v for _, v, _ in kept], "paper",
                                 "multiple"))
    return cases


# ----------------------------------------------------------------- results
@dataclass
class CaseAnalysis:
    """The multiple-scales analysis of one case with the design's coefficients.

    Attributes
    ----------
    case : the case.
    nominal_detuning : σ of each relation at the nominal Ω0, Ω1 [rad/s].
    holds_at_nominal : whether every |σ|/ω_j is within the tolerance at the nominal speeds.
    excited : whether the solvability conditions hold a term the case's excitation drives
        (a slow exponential: soft forcing, parametric or combination term).
    solvability : SolvabilityResult (None if the derivation failed: see ``notes``).
    relation : FrequencyResponseRelation of the resonant mode (None when none exists).
    curve : dict ``sigma, a, stable, excitation`` [rad/s, modal amplitude] or None.
    peak : dict ``a, sigma, excitation`` or None.
    force_scale : factor applied to F0Dk for the case's crank speed ((Ω1,case/Ω1)²).
    notes : what was found.
    centre : the backbone detuning the curve is centred on [rad/s].
    """

    case: PaperCase
    nominal_detuning: tuple
    holds_at_nominal: bool
    excited: bool
    solvability: Any = None
    relation: Any = None
    curve: dict | None = None
    peak: dict | None = None
    force_scale: float = 1.0
    notes: list = field(default_factory=list)
    centre: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record of the case (name, source, type, relations, variable and the solved conditions)."""
        d: dict[str, Any] = {
            "name": self.case.name,
            "source": self.case.source,
            "type": self.case.type,
            "relations": [f"{s} = {sp.sstr(e)}" for s, e in self.case.relations],
            "variable": self.case.variable,
            "nominal_detuning_rad_s": [float(x) for x in self.nominal_detuning],
            "holds_at_nominal": bool(self.holds_at_nominal),
            "excited": bool(self.excited),
            "force_scale": float(self.force_scale),
            "notes": list(self.notes),
        }
        if self.solvability is not None:
            d["solvability"] = {f"d{A}/dT1": sp.sstr(cnd) for A, cnd in zip(self.solvability.A,
                                                                            self.solvability.conditions)}
        if self.relation is not None:
            d["frequency_response_relation"] = sp.sstr(self.relation.relation) + " = 0"
        if self.peak is not None:
            d["peak"] = {k: float(v) for k, v in self.peak.items()}
        return d


@dataclass
class PaperResonanceAnalysis:
    """Resonance analysis of a design's own Eq. (36) (result of :func:`paper_resonance_analysis`).

    Keeps its inputs: ``design``, ``include_motor``, the full ``modal_system``, the retained
    ``coefficients``, the ``report`` (ResonanceReport over the crank cycle), the
    ``frozen_report`` (at the frozen crank angle; the check cases come from it) and one
    :class:`CaseAnalysis` per case.
    """

    design: Any
    include_motor: bool
    modal_system: Any
    coefficients: ModalCoefficients
    report: Any
    cases: list
    full_sizes: dict
    rotor_modes: tuple
    tolerance: float
    epsilon_terms: tuple
    frozen_report: Any = None

    def coefficient_table(self) -> str:
        """The sizes of every coefficient group, retained modes and all modes."""
        s = self.coefficients.sizes()
        lines = [f"  {'coefficient':26s} {'retained modes':>15s} {'all modes':>12s}"]
        for k, v in s.items():
            lines.append(f"  {k:26s} {v:15.4g} {self.full_sizes.get(k, float('nan')):12.4g}")
        return "\n".join(lines)

    def summary(self) -> str:
        """Crank and magnetic speeds, modes, coefficient check and the cases, as text."""
        c = self.coefficients
        ms = self.modal_system
        lines = [
            f"Resonance analysis of Eq. (36) for {self.design.name!r} "
            f"({'with' if self.include_motor else 'without'} the motor)",
            f"  Omega1 = {c.crank_speed / (2 * math.pi):.4g} Hz, "
            f"Omega0 = {c.magnetic_frequency / (2 * math.pi):.4g} Hz; retained modes {list(c.modes)}: "
            + ", ".join(f"{w / (2 * math.pi):.2f}" for w in c.omega) + " Hz",
            "  rotor (magnetic) modes: " + (", ".join(
                f"{m} ({ms.frequencies_hz[m - 1]:.1f} Hz)" for m in self.rotor_modes) or "none (no motor element)"),
            "  coefficient sizes (Eq. 36):",
            self.coefficient_table(),
            f"  resonance check over the crank cycle: {len(self.report.conditions)} conditions within "
            f"{100 * self.tolerance:g} %",
        ]
        for i, cond in enumerate(self.report.conditions[:6]):
            lines.append(f"    [{i}] {cond}")
        if self.frozen_report is not None:
            lines.append(f"  at the frozen crank angle: {len(self.frozen_report.conditions)} conditions")
            for i, cond in enumerate(self.frozen_report.conditions[:6]):
                lines.append(f"    [{i}] {cond}")
        lines.append("  cases:")
        for ca_ in self.cases:
            sig = ", ".join(f"{x / (2 * math.pi):+.3f} Hz" for x in ca_.nominal_detuning)
            lines.append(f"    {ca_.case.name} [{ca_.case.source}, {ca_.case.type}]: nominal sigma {sig}; "
                         f"{'holds' if ca_.holds_at_nominal else 'does not hold'} at the nominal speeds; "
                         f"{'excited' if ca_.excited else 'NOT excited (zero coefficients)'}")
            if ca_.peak is not None:
                lines.append(f"      peak: modal amplitude {ca_.peak['a']:.4g} at {ca_.case.variable} = "
                             f"{ca_.peak['excitation'] / (2 * math.pi):.4f} Hz (sigma = {ca_.peak['sigma']:.4g} rad/s)")
            for n in ca_.notes:
                lines.append(f"      - {n}")
        return "\n".join(lines)

    __str__ = summary

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record (coefficient sizes, check, cases with their conditions)."""
        return {
            "design": self.design.name,
            "include_motor": self.include_motor,
            "modes": list(self.coefficients.modes),
            "frequencies_hz": [float(w / (2 * math.pi)) for w in self.coefficients.omega],
            "rotor_modes": list(self.rotor_modes),
            "coefficient_sizes": self.coefficients.sizes(),
            "coefficient_sizes_all_modes": self.full_sizes,
            "resonance_check": self.report.to_dict(),
            "resonance_check_frozen": self.frozen_report.to_dict() if self.frozen_report is not None else None,
            "cases": [c.to_dict() for c in self.cases],
            "epsilon_terms": list(self.epsilon_terms),
        }

    def to_json(self, indent: int | None = 2) -> str:
        """The analysis as JSON text (:meth:`to_dict`)."""
        return json.dumps(self.to_dict(), indent=indent, ensure_ascii=False)

    def to_frame(self) -> Any:
        """One row per case."""
        import pandas as pd

        rows = []
        for c in self.cases:
            rows.append({"case": c.case.name, "source": c.case.source, "type": c.case.type,
                         "variable": c.case.variable,
                         "nominal_detuning_hz": c.nominal_detuning[0] / (2 * math.pi),
                         "holds_at_nominal": c.holds_at_nominal, "excited": c.excited,
                         "peak_amplitude": c.peak["a"] if c.peak else np.nan,
                         "peak_excitation_hz": c.peak["excitation"] / (2 * math.pi) if c.peak else np.nan})
        return pd.DataFrame(rows)

    def latex(self) -> str:
        """The solvability conditions of every case as LaTeX."""
        out = [f"% Eq. (36) of {self.design.name}: multiple scales (motorlink)"]
        for c in self.cases:
            out.append(f"\\paragraph{{{c.case.name}}}")
            if c.solvability is not None:
                out.append(c.solvability.latex())
            if c.relation is not None:
                out.append("$$" + sp.latex(c.relation.relation) + " = 0$$")
            out.extend(f"% {n}" for n in c.notes)
        return "\n".join(out)

    def plot(self, path: Any = None) -> Any:
        """Frequency-response curves (modal amplitude vs the case's excitation frequency)."""
        return _plot_analysis(self, path)


def _plot_analysis(an: PaperResonanceAnalysis, path: Any = None) -> Any:
    from ..reports.plotting.style import COLORS, MARKERS, STABLE, UNSTABLE, new_figure, save_figure

    curves = [c for c in an.cases if c.curve is not None and len(c.curve["a"])]
    n = max(1, len(curves))
    fig, axes = new_figure(n, 1, width=6.0, height=2.6 * n, squeeze=False)
    for ax, c, col in zip(axes[:, 0], curves, COLORS):
        cv = c.curve
        x = cv["excitation"] / (2 * math.pi)
        o = np.argsort(x)
        x, a, st = x[o], cv["a"][o], cv["stable"][o]
        ax.plot(x, np.where(st, a, np.nan), color=col, label="multiple scales (stable)", **STABLE)
        if np.any(~st):
            ax.plot(x, np.where(~st, a, np.nan), color=col, label="unstable", **UNSTABLE)
        if c.peak is not None:
            ax.plot([c.peak["excitation"] / (2 * math.pi)], [c.peak["a"]], **MARKERS["peak"])
        ax.set_xlabel(f"{c.case.variable} [Hz]")
        ax.set_ylabel(f"amplitude of {c.relation.amplitude}" if c.relation is not None else "amplitude")
        sig = ", ".join(f"{x_ / (2 * math.pi):+.2f} Hz" for x_ in c.nominal_detuning)
        ax.set_title(f"{an.design.name}: {c.case.name} (nominal sigma {sig})")
        ax.legend(loc="best")
    if not curves:
        axes[0, 0].text(0.5, 0.5, "no excited resonance case", ha="center", va="center",
                        transform=axes[0, 0].transAxes)
    if path is not None:
        save_figure(fig, path)
    return fig


# ----------------------------------------------------------------- the analysis
def _slow_forced(res: Any) -> bool:
    """Whether a solvability condition holds a slow exponential (a resonant excitation)."""
    Es = set(res.slow)
    return any(cnd.has(*Es) for cnd in res.conditions) if Es else False


def _with_numbers(system: WeaklyNonlinearSystem, relations: Sequence[tuple], keep: str
                  ) -> tuple[WeaklyNonlinearSystem, list[tuple]]:
    """Replace ``omega<m>`` and the excitation frequency other than ``keep`` by exact rationals.

    The particular solutions of the hard forcing then have numeric denominators: the
    solvability conditions stay short (a design has dozens of modal coefficients) and
    which frequencies are resonant is decided on exact numbers. (The engine itself now
    handles phases inside symbolic denominators as well; this is for size and speed.)
    """
    rep = {}
    for sym, val in system.parameters.items():
        if sym.name.startswith("omega") or (sym.name in ("Omega0", "Omega1") and sym.name != keep):
            rep[sym] = sp.Rational(repr(float(val)))
    eqs = tuple(sp.expand(e.xreplace(rep)) for e in system.equations)
    rels = [(s_, sp.expand(e.xreplace(rep))) for s_, e in relations]
    params = {k: v for k, v in system.parameters.items() if k not in rep}
    return WeaklyNonlinearSystem(system.coordinates, eqs, system.eps, params, (), system.source), rels


def _floated(res: Any, digits: int = 30) -> Any:
    """The solvability result with its exact rationals as ``digits``-digit Floats.

    The derivation runs on exact numbers (resonance decided exactly); the response
    evaluation then works on floats (the exact rationals grow past the float range).
    """
    def f(e):
        return sp.N(e, digits) if isinstance(e, sp.Basic) else e

    res.conditions = tuple(f(e) for e in res.conditions)
    res.first_order = tuple(f(e) for e in res.first_order)
    res.polar = tuple(f(e) for e in res.polar)
    res.phase_rates = tuple(f(e) for e in res.phase_rates)
    res.cartesian = tuple(f(e) for e in res.cartesian)
    res._cache.clear()
    return res


def _case_variable_value(case: PaperCase, params: dict, sigma: float = 0.0) -> float:
    """Value of the case's excitation variable at its first detuning = ``sigma`` (others 0)."""
    for s, e in case.relations:
        if s.name == case.variable:
            vals = {sp.Symbol(k, real=True): v for k, v in params.items()}
            vals.update({d: 0.0 for d in case.detunings})
            vals[case.detunings[0]] = float(sigma)
            vals[EPS] = 1.0
            return float(e.xreplace(vals))
    raise DesignError(f"case {case.name!r}: no relation for {case.variable}")  # pragma: no cover


def _resonant_mode(vector: Sequence[int]) -> int:
    """The 1-based mode of the natural frequency a relation ``excitation - omega_j`` tunes to
    (the first mode with a negative coefficient once the excitation's is positive)."""
    v = list(vector)
    if v[0] < 0 or (v[0] == 0 and v[1] < 0):
        v = [-x for x in v]
    for m in range(1, len(v) - 1):
        if v[1 + m] < 0:
            return m
    # e.g. Ω0 − 17Ω1 + ω1 ≈ 0, i.e. 17Ω1 − Ω0 ≈ ω1: the excitation is a difference whose
    # Ω0 coefficient is negative; the mode then sits on the other side
    for m in range(1, len(v) - 1):
        if v[1 + m] > 0:
            return m
    raise DesignError(f"relation {tuple(vector)}: no natural frequency in it")


def analyze_case(
    coefficients: ModalCoefficients,
    case: PaperCase,
    *,
    epsilon_terms: Sequence[str] = EPSILON_TERMS,
    tolerance: float = 0.05,
    span: float = 0.08,
    points: int = 401,
    force_scale: float | None = None,
    cache: bool = True,
) -> CaseAnalysis:
    """Multiple scales of Eq. (36) for one case: solvability conditions, frequency response.

    The F0Dk are the self-excitation at the nominal crank speed.  For a case that moves Ω1
    (``variable == "Omega1"``) they are scaled by (Ω1,case/Ω1)² (F_D = −M U_ω Ω1², Eq.
    29-30), Ω1,case being the crank speed at the centre of the curve (the backbone: the
    linear frequency shift of the ε-terms), and held fixed across the (narrow) curve;
    ``force_scale`` fixes the factor instead (1: no scaling).  The curve spans σ in
    ±``span`` ω_j around the backbone.  ``cache`` (default) reuses the result of an identical
    earlier call in this process (:data:`ANALYSIS_MEMO_SIZE`; the same numbers, a copy);
    False derives again.
    """
    terms = _check_terms(epsilon_terms)
    c = coefficients
    if force_scale is not None:
        return _analyze(c, case, terms, tolerance, span, points, float(force_scale), [], cache=cache)
    scale = 1.0
    params = {f"omega{m}": float(w) for m, w in zip(c.modes, c.omega)}
    params.update({"Omega1": c.crank_speed, "Omega0": c.magnetic_frequency})
    if case.variable != "Omega1":
        return _analyze(c, case, terms, tolerance, span, points, 1.0, [], cache=cache)
    w1 = _case_variable_value(case, params)
    scale = (w1 / c.crank_speed) ** 2
    out = _analyze(c, case, terms, tolerance, span, points, scale, [], cache=cache)
    if out.relation is not None and out.centre != 0.0:
        w1c = _case_variable_value(case, params, out.centre)
        sc = (w1c / c.crank_speed) ** 2
        if abs(sc / scale - 1) > 1e-3:
            out = _analyze(c, case, terms, tolerance, span, points, sc, [], cache=cache)
            w1 = w1c
            scale = sc
    if abs(scale - 1) > 1e-12:
        out.notes.append(f"F0Dk scaled by (Omega1_case/Omega1)^2 = {scale:.4g} (crank speed at the centre of the "
                         f"curve {w1 / (2 * math.pi):.4g} Hz), held fixed along the curve")
    return out


#: Per-process memo of :func:`_analyze` (the multiple-scales derivation of one case with the
#: design's numbers, its frequency-response relation and curve), keyed by the content of the
#: coefficients and every argument; bounded (least recently used dropped past
#: :data:`ANALYSIS_MEMO_SIZE`). The main job derives a case in the multiple-scales stage and
#: again in :func:`~motorlink.analysis.design_response.paper_frequency_response`; the second
#: call gets a copy of the first result. :func:`clear_analysis_memo` empties it.
ANALYSIS_MEMO_SIZE = 32
_ANALYSIS_MEMO: "OrderedDict[tuple, CaseAnalysis]" = OrderedDict()


def clear_analysis_memo() -> None:
    """Forget every memoised case analysis (see :data:`ANALYSIS_MEMO_SIZE`)."""
    _ANALYSIS_MEMO.clear()


def _coefficients_digest(c: ModalCoefficients) -> str:
    """SHA-256 of every field of ``c`` (arrays by dtype, shape and bytes)."""
    h = hashlib.sha256()
    for name in c.__dataclass_fields__:
        v = getattr(c, name)
        h.update(name.encode())
        if isinstance(v, np.ndarray):
            a = np.ascontiguousarray(v)
            h.update(f"{a.dtype.str}{a.shape}".encode())
            h.update(a.tobytes())
        else:
            h.update(repr(v).encode())
    return h.hexdigest()


def _copy_analysis(a: CaseAnalysis) -> CaseAnalysis:
    """A copy whose mutable parts (notes, curve, peak) the caller may change."""
    return replace(a, notes=list(a.notes), curve=None if a.curve is None else dict(a.curve),
                   peak=None if a.peak is None else dict(a.peak))


def _analyze(c: ModalCoefficients, case: PaperCase, terms: tuple, tolerance: float, span: float, points: int,
             scale: float, notes: list, *, cache: bool = True) -> CaseAnalysis:
    """:func:`_analyze_uncached` through the memo (``cache=False``: derive again, store nothing)."""
    if not cache:
        return _analyze_uncached(c, case, terms, tolerance, span, points, scale, notes)
    key = (_coefficients_digest(c), case, tuple(terms), float(tolerance), float(span), int(points), float(scale),
           tuple(notes))
    hit = _ANALYSIS_MEMO.get(key)
    if hit is None:
        hit = _analyze_uncached(c, case, terms, tolerance, span, points, scale, list(notes))
        _ANALYSIS_MEMO[key] = hit
        while len(_ANALYSIS_MEMO) > ANALYSIS_MEMO_SIZE:
            _ANALYSIS_MEMO.popitem(last=False)
    else:
        _ANALYSIS_MEMO.move_to_end(key)
    return _copy_analysis(hit)


def _analyze_uncached(c: ModalCoefficients, case: PaperCase, terms: tuple, tolerance: float, span: float,
                      points: int, scale: float, notes: list) -> CaseAnalysis:
    from ..perturbation.mms import solvability_conditions
    from ..perturbation.response import FrequencyResponseRelation

    n_full = max(c.modes)
    omegas_full = np.zeros(n_full)
    omegas_full[np.array(c.modes) - 1] = c.omega
    # the relations' vectors may be shorter/longer than the modes: pad
    vec = [tuple(v) + (0,) * (2 + n_full - len(v)) for v in case.vectors]
    missing = sorted({m for v in vec for m in range(1, len(v) - 1) if v[1 + m] != 0} - set(c.modes))
    if missing:
        raise DesignError(f"case {case.name!r} involves modes {missing} that are not retained ({list(c.modes)})")
    base = np.concatenate([[c.magnetic_frequency, c.crank_speed], omegas_full])
    nominal = tuple(float(np.dot(v, base[: len(v)])) for v in vec)
    nat = [omegas_full[_resonant_mode(v) - 1] for v in vec]
    holds = all(abs(s) <= tolerance * w for s, w in zip(nominal, nat))
    if not holds:
        notes.append("the model's frequencies do not meet this case at the nominal speeds (sigma above); the curve "
                     "uses sigma as the continuation variable around the case")
    cs = c.scaled(scale) if scale != 1.0 else c
    system, rels = _with_numbers(modal_oscillators(cs, epsilon_terms=terms), case.relations, case.variable)
    out = CaseAnalysis(case, nominal, holds, False, force_scale=scale, notes=notes)
    try:
        res = solvability_conditions(system, rels, order=1)
    except Exception as exc:  # the engine says why (unsupported term, small divisor ...)
        notes.append(f"multiple-scales derivation failed: {exc}")
        return out
    out.solvability = res = _floated(res)
    out.excited = _slow_forced(res)
    if not out.excited:
        notes.append("no term of Eq. (36) is resonant in this case with the design's coefficients: the solvability "
                     "conditions are those of the free damped modes (a = 0 is the only steady state)")
        return out
    # the resonant mode: the first relation's natural frequency
    j = _resonant_mode(vec[0])
    mode = c.modes.index(j)
    try:
        rel = FrequencyResponseRelation.from_solvability(res, mode=mode, detuning=case.detunings[0].name)
    except Exception as exc:
        notes.append(f"no closed-form frequency-response relation: {exc}")
        return out
    out.relation = rel
    over = {d.name: 0.0 for d in case.detunings[1:]}
    w_j = float(omegas_full[j - 1])
    try:  # centre the curve on the backbone (the linear frequency shift of the ε-terms)
        centre = float(rel.backbone.subs({EPS: 1.0}).subs({sp.Symbol(k, real=True): v for k, v in over.items()}))
        centre = centre if np.isfinite(centre) else 0.0
    except (TypeError, ValueError):
        centre = 0.0
    out.centre = centre
    sig = centre + np.linspace(-span * w_j, span * w_j, points)
    try:
        out.curve = rel.amplitudes(sig, parameters=over)
        if len(rel.branches) == 2:
            out.peak = rel.peak(parameters=over)
        elif len(out.curve["a"]):
            i = int(np.argmax(out.curve["a"]))
            out.peak = {"a": float(out.curve["a"][i]), "sigma": float(out.curve["sigma"][i]),
                        "excitation": float(out.curve["excitation"][i])}
    except Exception as exc:
        notes.append(f"evaluating the frequency response failed: {exc}")
    return out


def _check_cases(report: Any, modes: tuple[int, ...], n_checked: int, max_cases: int,
                 known: set) -> list[PaperCase]:
    """Cases from the resonance check (relations on the retained modes, excitation Ω0 or Ω1)."""
    out = []
    for cond in report.conditions:
        if len(out) >= max_cases:
            break
        if cond.type not in ("super-harmonic", "primary", "combination", "subharmonic-1/2", "subharmonic-1/3"):
            continue
        v = tuple(cond.relation)
        if v[0] == 0 and v[1] == 0:
            continue
        if any(v[2 + i] != 0 and (i + 1) not in modes for i in range(n_checked)):
            continue
        key = v if v[0] > 0 or (v[0] == 0 and v[1] > 0) else tuple(-x for x in v)
        if key in known:
            continue
        known.add(key)
        out.append(design_case(f"{cond.expression} ≈ 0", [key], "check", cond.type))
    return out


def paper_resonance_analysis(
    design: Any,
    *,
    cases: Sequence[PaperCase] | None = None,
    include_motor: bool | None = None,
    modes: Sequence[int] = (1, 2, 3),
    angle: float = 0.0,
    tolerance: float = 0.05,
    kmax: int | None = None,
    check_angles: int = 36,
    max_check_cases: int = 3,
    epsilon_terms: Sequence[str] = EPSILON_TERMS,
    span: float = 0.08,
) -> PaperResonanceAnalysis:
    """The paper's Section 4 analysis with the design's own Eq. (36) coefficients.

    Parameters
    ----------
    design : Design, preset name or path.
    cases : the cases to analyze (default: :func:`paper_cases` of the design plus up to
        ``max_check_cases`` cases found by the check near the nominal speeds).
    include_motor : override ``design.options.include_motor``.
    modes : 1-based modes retained in the multiple-scales analysis (lowest linkage modes).
    angle : crank angle [rad] the matrices are frozen at (Eq. 34).
    tolerance : relative detuning of the resonance check (conditions (1)-(7)).
    kmax : N of Eq. (31) for the check (default ``design.options.fourier_terms``).
    check_angles : crank angles over the cycle for the check.
    epsilon_terms : ε-groups of Eq. (36) kept (:data:`EPSILON_TERMS`).
    span : half-width of the response curves as a fraction of ω_j.

    Returns
    -------
    PaperResonanceAnalysis
    """
    from ..model import build_system
    from ..perturbation.resonance import check_resonances

    if not (0 < tolerance < 1):
        raise DesignError(f"tolerance = {tolerance!r}: must lie in (0, 1)")
    if not (isinstance(check_angles, int) and check_angles >= 2):
        raise DesignError(f"check_angles = {check_angles!r}: must be an integer >= 2")
    if not (0 < span < 0.5):
        raise DesignError(f"span = {span!r}: must lie in (0, 0.5)")
    terms = _check_terms(epsilon_terms)
    system = build_system(design, include_motor=include_motor)
    d = system.design
    n_all = system.dofmap.n_independent
    ms = system.modal(n_all, angle=angle)
    coeffs = modal_coefficients(ms, modes)
    full = modal_coefficients(ms).sizes()
    if system.dofmap.motor is not None:
        rot_idx = list(system.dofmap.motor[:2])
        rot = tuple(int(m + 1) for m in np.nonzero(np.abs(ms.phi[rot_idx, :]).max(axis=0) > 1e-9)[0])
    else:
        rot = ()
    n_check = max(coeffs.modes)
    th = np.linspace(0, 2 * np.pi, check_angles, endpoint=False)
    sweep = system.sweep(th, n_check)
    N = kmax if kmax is not None else d.options.fourier_terms
    W0, W1 = coeffs.magnetic_frequency / (2 * math.pi), coeffs.crank_speed / (2 * math.pi)
    report = check_resonances(sweep.frequencies_hz, W0, W1, kmax=N, tolerance=tolerance,
                              crank_angles_deg=np.degrees(th))
    frozen = check_resonances(ms.frequencies_hz[:n_check], W0, W1, kmax=N, tolerance=tolerance)
    if cases is None:
        cs = paper_cases(d.paper, n_check, include_motor=system.include_motor)
        known = set()
        for pc in cs:
            for v in pc.vectors:
                known.add(v if v[0] > 0 or (v[0] == 0 and v[1] > 0) else tuple(-x for x in v))
        cs += _check_cases(frozen, coeffs.modes, n_check, max_check_cases, known)
    else:
        cs = list(cases)
    analyses = [analyze_case(coeffs, pc, epsilon_terms=terms, tolerance=tolerance, span=span) for pc in cs]
    return PaperResonanceAnalysis(d, system.include_motor, ms, coeffs, report, analyses, full, rot, tolerance, terms,
                                  frozen)


# ----------------------------------------------------------------- symbolic coefficients (the report)
def case_relation(coefficients: Sequence[int], n_modes: int) -> tuple[str, str, int]:
    """The detuning relation handed to the multiple-scales engine for a resonance relation.

    ``coefficients`` are over ``(Omega0, Omega1, omega_1..omega_n)`` with
    ``c . (Omega0, Omega1, omega) = eps*sigma`` defining the detuning ``sigma`` (so that
    ``sigma`` is the paper's "factor - omega_j"). The relation is solved for ``Omega0`` if it
    appears, else ``Omega1``, else the highest mode frequency (internal resonance).

    Returns ``(relation, solved_for, coefficient)``, e.g.
    ``("Omega1 = eps*sigma/10 + omega1/10", "Omega1", 10)``.
    """
    names = ["Omega0", "Omega1"] + [f"omega{r + 1}" for r in range(n_modes)]
    c = list(coefficients)
    if len(c) != len(names) or not any(c):
        raise DesignError(f"case coefficients {coefficients!r}: need {len(names)} integers, not all zero")
    if c[0]:
        j = 0
    elif c[1]:
        j = 1
    else:
        j = max(i for i, x in enumerate(c) if x)
    syms = [sp.Symbol(n, real=True) for n in names]
    eps, sigma = sp.Symbol("eps", real=True), sp.Symbol("sigma", real=True)
    rest = sum(ci * s for i, (ci, s) in enumerate(zip(c, syms)) if i != j)
    rhs = sp.expand((eps * sigma - rest) / c[j])
    return f"{names[j]} = {sp.sstr(rhs)}", names[j], int(c[j])


def symbolic_modal_oscillators(modal: Any, modes: Sequence[int], harmonics: Sequence[int], *,
                      relative_cutoff: float = 1e-9) -> tuple[Any, list]:
    """The modal equations (Eq. 36) of ``modes`` as a weakly nonlinear system with SYMBOLIC
    coefficients, for the closed-form solvability conditions the report prints; the same terms,
    signs and ε-groups as :func:`modal_oscillators`, which maps them with the design's numbers
    (both read :func:`modal_coefficients`).

    Every coefficient becomes a symbol with its value from the :class:`ModalSystem`
    (so that the solvability conditions come out in closed form and are evaluated
    with the design's numbers):

    ``eta_r'' + omega_r^2 eta_r = sum_k F_rk cos(k Omega1 t + phi_rk)
    + eps [ -c_r eta_r' - sum_j kappa_rj eta_j - sum_j (kc_rj cos Omega0 t + ks_rj sin Omega0 t) eta_j
    - b_r (eta^T Q eta + eta^T Qc eta cos Omega0 t + eta^T Qs eta sin Omega0 t) ]``

    with ``c_r = 2 xi_r omega_r`` (the diagonal of C0), ``kappa = K011 − b uᵀ`` (on the coupled
    modes u = 0: the rotor coupling is exact in omega_r), ``kc, ks = K012, K013``, ``b`` the
    rotor participation (φᵀMU_ε for the paper's form; −J₀ψ_θ on the coupled modes),
    ``Q, Qc, Qs = K0eps1..3`` restricted to ``modes``, and the self-excitation harmonics ``k`` in
    ``harmonics`` (Eq. 32).
    Coefficients smaller than ``relative_cutoff`` times the largest of their group are
    dropped (they are rounding noise of the projection).

    Returns
    -------
    (WeaklyNonlinearSystem, symbols) with ``symbols = [(name, latex, value, meaning)]``.
    """
    idx = [int(m) - 1 for m in modes]
    if not idx or min(idx) < 0 or max(idx) >= modal.count:
        raise DesignError(f"modes = {list(modes)!r}: must lie in [1, {modal.count}] (the retained modes)")
    n = len(idx)
    table: list = []
    params: dict[str, float] = {}

    def S(name: str, latex: str, value: float, meaning: str) -> Any:
        s = sp.Symbol(name, real=True)
        params[name] = float(value)
        table.append((name, latex, float(value), meaning))
        return s

    omegas = [S(f"omega{m}", rf"\omega_{{{m}}}", modal.omega[i], f"natural frequency of mode {m} [rad/s]")
              for m, i in zip(modes, idx)]
    damping = [S(f"c{m}", rf"c_{{{m}}}", 2 * modal.xi[i] * modal.omega[i], f"2 xi omega of mode {m} [1/s]")
               for m, i in zip(modes, idx)]
    O1 = S("Omega1", r"\Omega_{1}", modal.crank_speed, "crank speed [rad/s]")
    O0 = S("Omega0", r"\Omega_{0}", modal.magnetic_frequency, "magnetic pulsation [rad/s]")
    forcing = []
    for k in harmonics:
        if not 1 <= k <= modal.F0D.shape[0]:
            continue
        F = modal.F0D[k - 1]
        scale = max(np.abs(F[idx]).max(), 1e-300)
        for j, (m, i) in enumerate(zip(modes, idx)):
            if abs(F[i]) <= relative_cutoff * scale:
                continue
            vec = [0] * n
            vec[j] = S(f"F{m}_{k}", rf"F_{{{m},{k}}}", abs(F[i]), f"|F0D{k}| of mode {m} (Eq. 32)")
            phase = S(f"phi{m}_{k}", rf"\varphi_{{{m},{k}}}", float(np.angle(F[i])), f"phase of F0D{k}, mode {m} [rad]")
            forcing.append((vec, k * O1, phase))

    def mat(A: np.ndarray, stem: str, tex: str, meaning: str, sym_upper: bool = False) -> Any:
        A = np.asarray(A, float)[np.ix_(idx, idx)]
        if sym_upper:
            A = np.triu(A + A.T) - np.diag(np.diag(A))
        scale = np.abs(A).max()
        if scale == 0:
            return None
        out = np.zeros((n, n), dtype=object)
        any_ = False
        for a in range(n):
            for b in range(n):
                if abs(A[a, b]) > relative_cutoff * scale:
                    out[a, b] = -S(f"{stem}{modes[a]}{modes[b]}", rf"{tex}_{{{modes[a]}{modes[b]}}}", A[a, b], meaning)
                    any_ = True
        return out if any_ else None

    linear = []
    L = mat(modal.K01[0] + np.outer(modal.phiT_M_Ueps, modal.Ueps1_phi), "kappa", r"\kappa",
            "K011 - b u^T (u = 0 on the coupled modes)")
    if L is not None:
        linear.append(L)
    lin_par = []
    for A, nm, tex, kind in ((modal.K01[1], "kc", r"k^{c}", "cos"), (modal.K01[2], "ks", r"k^{s}", "sin")):
        Lp = mat(A, nm, tex, f"K01{2 if kind == 'cos' else 3} (Eq. 33)")
        if Lp is not None:
            lin_par.append((Lp, O0, kind))
    bvals = np.asarray(modal.phiT_M_Ueps, float)[idx]
    quad, quad_par = [], []
    if np.abs(bvals).max() > 0:
        b = [S(f"b{m}", rf"b_{{{m}}}", bvals[j], f"rotor participation of mode {m} (-J0 psi_theta)") if bvals[j] != 0
             else 0
             for j, m in enumerate(modes)]
        for A, nm, tex, kind in ((modal.K0eps[0], "q", "q", None), (modal.K0eps[1], "qc", r"q^{c}", "cos"),
                                 (modal.K0eps[2], "qs", r"q^{s}", "sin")):
            Q = mat(A, nm, tex, "K0eps (Eq. 36), symmetric part, upper triangle", sym_upper=True)
            if Q is None:
                continue
            Q = -Q  # mat() returns minus the symbols; the minus sign goes on b
            negb = [-x for x in b]
            if kind is None:
                quad.append((negb, Q))
            else:
                quad_par.append((negb, Q, O0, kind))
    system = WeaklyNonlinearSystem.from_modal(
        omegas, damping, forcing=forcing, linear=linear, linear_parametric=lin_par, quadratic=quad,
        quadratic_parametric=quad_par, parameters=params, names=[f"eta{m}" for m in modes])
    return system, table
