"""The paper's modal equations (Eq. 36) with a design's OWN coefficients: the coefficients,
the symbolic oscillators for the multiple-scales engine and the numeric right side.

* :class:`ModalCoefficients` / :func:`modal_coefficients`: K0, F0Dk, K0ε1-3, K011-3, C0 and
  b = φᵀMU_ε, u = U_ε1ᵀφ of Eq. (36) on the chosen modes of a modal system.
* :func:`modal_oscillators`: Eq. (36) as a :class:`WeaklyNonlinearSystem` (the mapping below);
  :func:`symbolic_modal_oscillators`: the same with every coefficient a named symbol (the report).
* :func:`modal_rhs` / :func:`modal_problem`: the same Eq. (36) as a CasADi Function (time
  integration, continuation); :func:`effective_frequencies`: its linear part's frequencies.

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

Hands :class:`ModalCoefficients`, the oscillators and the CasADi right side to
:mod:`motorlink.analysis.design_modal` (the case analysis), :mod:`motorlink.analysis.design_torus`,
:mod:`motorlink.analysis.design_response` and :mod:`motorlink.numeric`;
:mod:`motorlink.analysis.design_modal` re-exports every public name.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Sequence

import numpy as np
import sympy as sp

from ..errors import DesignError
from ..perturbation.oscillators import WeaklyNonlinearSystem

__all__ = [
    "EPSILON_TERMS",
    "OPTIONAL_EPSILON_TERMS",
    "ModalCoefficients",
    "effective_frequencies",
    "modal_coefficients",
    "modal_oscillators",
    "modal_problem",
    "modal_rhs",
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
