"""The per-design quantities of a design study (the documented vocabulary, docs/studies.md).

This module is the one adapter between a study and the physics: it calls only public
functions of :mod:`motorlink.model` (the system, its modes over the crank cycle and its modal
equations, Eq. 34-36), :mod:`motorlink.perturbation` (the frequency factors of Eq. 37 and the
coefficients of Eq. 36) and :mod:`motorlink.numeric` (harmonic balance), so that a change of
the physics behind those names changes the numbers of a study, not its code.

Vocabulary (names used in a study file's ``quantities``):

``frequencies``
    ``frequency_min/max/mean`` [Hz] of each of the ``modes`` lowest modes over
    ``crank_angles`` equally spaced crank angles (:meth:`MotorLinkageSystem.sweep`).
``resonance_margin``
    For mode j: ``resonance_margin`` = min over the crank angles θ and over every frequency
    factor f of Eq. (37) that is *forced* on mode j (see :func:`forcing_filter`) of
    ``| ±f(θ) − ω_j(θ) | / ω_j(θ)``, the factors evaluated with ω_r(θ) at the same angle;
    a sign change of ``±f − ω_j`` between two neighbouring angles (the relation is crossed)
    gives 0.  ``in_band_fraction`` = the fraction of the crank angles at which some forced
    factor lies within ``tolerance`` of ω_j.  ``margin_factor`` names the factor,
    ``margin_angle`` [deg] the angle.  ``inf`` when no forced factor reaches the mode.
``response``
    Steady-state response at the operating speed by harmonic balance of Eq. (36) with the
    ``response_modes`` lowest modes (matrices frozen at crank angle ``angle``), the
    Ω1-periodic part of the default ε-bracket (terms in Ω0 left out: they make the response
    quasi-periodic; the optional group ``configuration_parametric`` is not included):
    ``response_rms``, ``response_peak`` [m] of the coupler-midpoint displacement transverse
    to the coupler, ``response_error`` the harmonic-balance error estimate.
``frc_peak``
    The largest ``response_peak`` over ``frc_points`` crank speeds in ``frc_band``
    (Newton from the previous speed's solution): ``frc_peak`` [m], ``frc_peak_speed`` [rad/s].
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING, Callable, Sequence

import numpy as np

from ..analysis.design_modal import EPSILON_TERMS, modal_coefficients
from ..errors import ConvergenceError, DesignError
from ..model import MotorLinkageSystem
from ..numeric import (
    HarmonicBalanceDiscretization,
    HarmonicBalanceOptions,
    PeriodicProblem,
)
from ..perturbation.forcing import ModalForcing
from ..perturbation.frequency_factors import frequency_factors

if TYPE_CHECKING:
    from ..analysis.design_modal import ModalCoefficients
    from ..design.specs import Design


__all__ = [
    "QUANTITIES",
    "DEFAULT_QUANTITIES",
    "QuantityOptions",
    "evaluate_design",
    "empty_values",
    "forcing_filter",
    "output_variables",
    "response_problem",
    "warm_up",
]

#: The vocabulary of a study file's ``quantities``.
QUANTITIES: tuple[str, ...] = ("frequencies", "resonance_margin", "response", "frc_peak")
DEFAULT_QUANTITIES: tuple[str, ...] = ("frequencies", "resonance_margin", "response")

#: ε-groups of Eq. (36) kept by the Ω1-periodic harmonic balance (the Ω0 groups are left out).
RESPONSE_TERMS: tuple[str, ...] = tuple(t for t in EPSILON_TERMS if t not in ("rotor_parametric", "magnetic_parametric"))


@dataclass(frozen=True)
class QuantityOptions:
    """What to compute per design and how finely (defaults in one place).

    Parameters
    ----------
    quantities : names from :data:`QUANTITIES`.
    modes : number of lowest modes reported (frequencies, margins).
    crank_angles : equally spaced crank angles over the cycle.
    tolerance : relative band ±tolerance of the in-band fraction.
    forcing_tolerance : a factor is forced on mode j when its modal forcing S
        (:func:`forcing_filter`) is at least this fraction of the largest self-excitation
        harmonic max |F0D|.
    kmax : highest harmonic N of Ω1 in the frequency factors (default the design's
        ``options.fourier_terms``).
    response_modes : modes kept in the harmonic balance (default ``modes``).
    response_method : ``"auto"`` (exact per-harmonic solve when the retained equations are
        linear, else the AFT harmonic balance), ``"harmonic_balance"`` or ``"linear"``.
    harmonics : harmonics of Ω1 in the harmonic balance (default N + 2).
    angle : crank angle [rad] at which the modal equations (Eq. 36) are frozen.
    frc_band : (low, high) crank speeds [rad/s] of ``frc_peak``.
    frc_points : crank speeds in the band.
    """

    quantities: tuple[str, ...] = DEFAULT_QUANTITIES
    modes: int = 5
    crank_angles: int = 36
    tolerance: float = 0.05
    forcing_tolerance: float = 1e-3
    kmax: int | None = None
    response_modes: int | None = None
    response_method: str = "auto"
    harmonics: int | None = None
    angle: float = 0.0
    frc_band: tuple[float, float] | None = None
    frc_points: int = 41

    def __post_init__(self) -> None:
        p = self.problems("options")
        if p:
            raise DesignError(p)

    def problems(self, prefix: str = "options") -> list[str]:
        """Every invalid option, named ``prefix.field = value: allowed range``."""
        p: list[str] = []
        bad = [q for q in self.quantities if q not in QUANTITIES]
        if bad or not self.quantities:
            p.append(f"quantities = {list(self.quantities)!r}: each must be one of {list(QUANTITIES)} (at least one)")

        def integer(name: str, lo: int, hi: int, allow_none: bool = False) -> None:
            v = getattr(self, name)
            if v is None and allow_none:
                return
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v <= hi:
                p.append(f"{prefix}.{name} = {v!r}: must be an integer in [{lo}, {hi}]")

        integer("modes", 1, 23)
        integer("crank_angles", 4, 3600)
        integer("kmax", 1, 60, True)
        integer("response_modes", 1, 23, True)
        integer("harmonics", 1, 80, True)
        integer("frc_points", 3, 2000)
        for name, lo, hi in (("tolerance", 0.0, 1.0), ("forcing_tolerance", 0.0, 1.0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (lo < v < hi):
                p.append(f"{prefix}.{name} = {v!r}: must lie in ({lo:g}, {hi:g})")
        if self.response_method not in ("auto", "harmonic_balance", "linear"):
            p.append(f"{prefix}.response_method = {self.response_method!r}: must be 'auto', 'harmonic_balance' or 'linear'")
        if not (isinstance(self.angle, (int, float)) and math.isfinite(self.angle)):
            p.append(f"{prefix}.angle = {self.angle!r}: must be a finite angle")
        if "frc_peak" in self.quantities:
            b = self.frc_band
            if b is None:
                p.append(f"{prefix}.frc_band: missing; quantity 'frc_peak' needs a crank-speed band, "
                         'e.g. frc_band = ["250 rpm", "330 rpm"]')
            elif not (len(b) == 2 and all(math.isfinite(x) for x in b) and 0 < b[0] < b[1]):
                p.append(f"{prefix}.frc_band = {b!r}: must be two crank speeds 0 < low < high")
        return p


def output_variables(options: QuantityOptions) -> dict[str, tuple[tuple[str, ...], str, str, str]]:
    """``{name: (extra dims, dtype, units, description)}`` of what :func:`evaluate_design` returns."""
    out: dict[str, tuple[tuple[str, ...], str, str, str]] = {}
    q = options.quantities
    if "frequencies" in q:
        for s in ("min", "max", "mean"):
            out[f"frequency_{s}"] = (("mode",), "f8", "Hz", f"{s} over the crank cycle of the natural frequency")
    if "resonance_margin" in q:
        out["resonance_margin"] = (("mode",), "f8", "1", "smallest relative distance over the cycle between "
                                   "omega_j and a forced frequency factor of Eq. (37) (docs/studies.md)")
        out["in_band_fraction"] = (("mode",), "f8", "1", "fraction of the crank angles with a forced factor "
                                   "within +-tolerance of omega_j")
        out["margin_angle"] = (("mode",), "f8", "deg", "crank angle of the resonance margin")
        out["margin_factor"] = (("mode",), "U48", "", "frequency factor of the resonance margin (Eq. 37)")
    if "response" in q:
        out["response_rms"] = ((), "f8", "m", "rms of the coupler-midpoint transverse displacement (harmonic balance)")
        out["response_peak"] = ((), "f8", "m", "largest |coupler-midpoint transverse displacement| (harmonic balance)")
        out["response_error"] = ((), "f8", "1", "harmonic-balance error estimate (relative)")
    if "frc_peak" in q:
        out["frc_peak"] = ((), "f8", "m", "largest response_peak over the crank-speed band")
        out["frc_peak_speed"] = ((), "f8", "rad/s", "crank speed of frc_peak")
    return out


def empty_values(options: QuantityOptions) -> dict[str, np.ndarray]:
    """The outputs of :func:`evaluate_design` before anything is computed (NaN, "")."""
    values: dict[str, np.ndarray] = {}
    for name, (dims, dtype, _, _) in output_variables(options).items():
        shape = (options.modes,) if dims else ()
        values[name] = np.full(shape, "" if dtype.startswith("U") else np.nan, dtype=dtype)
    return values


# ------------------------------------------------------------------ resonance margin
@dataclass(frozen=True)
class _FactorTable:
    """The factors of Eq. (37) for (modes, kmax), built once per process."""

    C: np.ndarray  # (F, n + 2) coefficients over (Omega0, Omega1, omega_1..n)
    names: tuple[str, ...]


@lru_cache(maxsize=16)
def _factor_table(n_modes: int, kmax: int) -> _FactorTable:
    fs = frequency_factors(n_modes, kmax)
    return _FactorTable(np.array([f.coefficients for f in fs], dtype=float), tuple(f.expression for f in fs))


def forcing_filter(coefficients: ModalCoefficients, forcing_tolerance: float) -> Callable[[Sequence[int], int], bool]:
    """``forced(factor_coefficients, j)``: whether the modal forcing of a frequency factor on
    mode j (0-based) is not negligible.

    The modal forcing is S of :meth:`motorlink.perturbation.resonance.ModalForcing.strength`
    (the force of the term of Eq. (36) that carries the factor, every modal coordinate at its
    linear forced amplitude; the same S ranks the conditions of ``motorlink check``), built
    from the Eq. (36) coefficients of the retained modes.  Negligible: S below
    ``forcing_tolerance`` times the largest self-excitation harmonic max_k,r |F0D_k,r|.
    """
    c = coefficients
    mf = ModalForcing(np.abs(np.asarray(c.F0D)), np.asarray(c.omega, float), np.asarray(c.xi, float),
                      float(c.crank_speed), np.asarray(c.K01, float), np.asarray(c.K0eps, float),
                      np.asarray(c.b, float))
    fmax = float(np.abs(c.F0D).max()) if np.size(c.F0D) else 0.0
    thr = forcing_tolerance * fmax
    cache: dict[tuple[tuple[int, ...], int], bool] = {}
    N = np.shape(c.F0D)[0]
    # S is a sum of terms each proportional to one coefficient group: a factor carried only by
    # groups that vanish has S = 0 exactly (skips the evaluation for most factors)
    quad1 = bool(np.any(c.K0eps[0] != 0) and np.any(c.b != 0))
    omega0_terms = bool(np.any(c.K01[1:] != 0) or (np.any(c.K0eps[1:] != 0) and np.any(c.b != 0)))

    def forced(coeffs: Sequence[int], j: int) -> bool:
        key = (tuple(int(x) for x in coeffs), int(j))
        if key not in cache:
            c0, c1, rest = key[0][0], abs(key[0][1]), key[0][2:]
            if fmax == 0.0:
                possible = False
            elif c0 == 0:
                possible = quad1 or (not any(rest) and 1 <= c1 <= N)
            else:
                possible = omega0_terms
            cache[key] = possible and mf.strength(key[0], key[1])[0] >= thr
        return cache[key]

    def candidates(C: np.ndarray) -> np.ndarray:
        """The factors (rows of C) whose S can be non-zero (the test of ``forced`` before S)."""
        if fmax == 0.0:
            return np.zeros(C.shape[0], bool)
        pure = ~np.any(C[:, 2:] != 0, axis=1) & (np.abs(C[:, 1]) >= 1) & (np.abs(C[:, 1]) <= N)
        return np.where(C[:, 0] == 0, quad1 | pure, omega0_terms)

    forced.candidates = candidates  # type: ignore[attr-defined]
    return forced


def _margins(freq_hz: np.ndarray, omega0_hz: float, omega1_hz: float, tab: _FactorTable,
             forced: Callable[[Sequence[int], int], bool], tolerance: float,
             angles_deg: np.ndarray) -> dict[str, np.ndarray]:
    """Resonance margin, in-band fraction, angle and factor per mode (module docstring).

    Per mode j the candidate (sign, factor) pairs are visited from the nearest over the cycle
    outwards; the first forced one gives the margin (so S is computed for a few factors only),
    and every forced one within the tolerance somewhere marks its angles in the band.
    """
    C, names = tab.C, tab.names
    m, n = freq_hz.shape
    base = np.column_stack([np.full(m, omega0_hz), np.full(m, omega1_hz), freq_hz])
    V = base @ C.T  # (angles, factors)
    margin = np.full(n, np.inf)
    angle = np.full(n, np.nan)
    factor = np.full(n, "", dtype="U48")
    frac = np.zeros(n)
    possible = forced.candidates(C) if hasattr(forced, "candidates") else np.ones(C.shape[0], bool)
    for j in range(n):
        wj = freq_hz[:, j : j + 1]
        cands = []  # (closest relative distance, sign, factor index, angle index, |rel| over the angles)
        for s in (1, -1):
            ok = np.flatnonzero((s * C[:, 2 + j] != 1.0) & possible)  # omega_j cancels: not a resonance
            sig = s * V[:, ok] - wj
            rel = np.abs(sig) / wj
            cross = sig * np.roll(sig, -1, axis=0) <= 0  # crossed between angle q and q+1 (cyclic)
            relc = np.where(cross, 0.0, rel)
            amin = relc.argmin(axis=0)
            vmin = relc[amin, np.arange(ok.size)]
            cands += [(float(vmin[i]), s, int(ok[i]), int(amin[i]), rel[:, i]) for i in range(ok.size)]
        cands.sort(key=lambda x: (x[0], x[2], -x[1]))
        band = np.zeros(m, bool)
        for dist, s, fi, ai, rel in cands:
            near = rel <= tolerance
            if not np.isfinite(margin[j]) or (dist <= tolerance and np.any(near & ~band)):
                if not forced(C[fi].astype(int), j):
                    continue
                if not np.isfinite(margin[j]):
                    margin[j], angle[j] = dist, float(angles_deg[ai])
                    factor[j] = names[fi] if s > 0 else f"-({names[fi]})"
                band |= near
            if np.isfinite(margin[j]) and dist > tolerance:
                break
        frac[j] = float(np.mean(band))
    return {"resonance_margin": margin, "in_band_fraction": frac, "margin_angle": angle, "margin_factor": factor}


# ------------------------------------------------------------------ harmonic balance
@lru_cache(maxsize=8)
def response_problem(r: int, N: int, H: int) -> tuple[PeriodicProblem, HarmonicBalanceDiscretization]:
    """Eq. (36) (Ω1-periodic ε-groups :data:`RESPONSE_TERMS`, ε = 1) with its coefficients as
    *parameters*, and its harmonic-balance discretisation, built once per process.

    Parameters of the problem: ``Omega1, Omega0, Omega1_ref`` then ω (r), the damping
    matrix C0 (r·r, row-major; diag(2ξω) when the coefficients carry none), L (r·r), b (r),
    K0ε1 (r·r), Re F0D (N·r), Im F0D (N·r).  The equations are
    those of :func:`motorlink.analysis.design_modal.modal_rhs` with
    ``forcing="speed_squared"`` (F ∝ (Ω1/Ω1_ref)²) term for term; tests compare the two.
    """
    import casadi as ca

    t = ca.SX.sym("t")
    x = ca.SX.sym("x", 2 * r)
    names = ["Omega1", "Omega0", "Omega1_ref"]
    parts = {"omega": r, "D": r * r, "L": r * r, "b": r, "K1": r * r, "Fre": N * r, "Fim": N * r}
    for key, size in parts.items():
        names += [f"{key}_{i}" for i in range(size)]
    p = ca.SX.sym("p", len(names))
    i0 = 3
    sym = {}
    for key, size in parts.items():
        sym[key] = p[i0 : i0 + size]
        i0 += size
    eta, deta = x[:r], x[r:]
    W1 = p[0]
    L = ca.reshape(sym["L"], r, r).T
    K1 = ca.reshape(sym["K1"], r, r).T
    Fre = ca.reshape(sym["Fre"], r, N)  # column k-1: harmonic k
    Fim = ca.reshape(sym["Fim"], r, N)
    kv = ca.DM(np.arange(1, N + 1))
    F = ca.mtimes(Fre, ca.cos(kv * W1 * t)) - ca.mtimes(Fim, ca.sin(kv * W1 * t))
    F = F * (W1 / p[2]) ** 2
    D = ca.reshape(sym["D"], r, r).T
    weak = ca.mtimes(L, eta) - sym["b"] * ca.dot(eta, ca.mtimes(K1, eta)) - ca.mtimes(D, deta)
    acc = -(sym["omega"] ** 2) * eta + F + weak
    params = {n: 0.0 for n in names}
    params.update({"Omega1": 1.0, "Omega1_ref": 1.0, "Omega0": 1.0})
    problem = PeriodicProblem.from_casadi(ca.vertcat(deta, acc), 2 * r, names, t=t, x=x, p=p, params=params,
                                          frequency="Omega1", name=f"Eq. (36), {r} modes, parametrised")
    disc = HarmonicBalanceDiscretization(problem, "Omega1", options=HarmonicBalanceOptions(harmonics=H)).build()
    return problem, disc


def response_parameters(c: ModalCoefficients) -> np.ndarray:
    """The parameter vector of :func:`response_problem` for coefficients ``c`` (crank speed Ω1)."""
    L = c.linear(RESPONSE_TERMS)
    F0D = np.asarray(c.F0D) / float(c.force_scale)
    return np.concatenate([
        [c.crank_speed, c.magnetic_frequency, c.crank_speed], c.omega, damping_of(c).ravel(), L.ravel(), c.b,
        c.K0eps[0].ravel(), F0D.real.ravel(), F0D.imag.ravel(),
    ])


def damping_of(c: ModalCoefficients) -> np.ndarray:
    """The (r, r) damping matrix C0 of Eq. (36): the coefficients' full one (coupled modes) or diag(2ξω)."""
    D = getattr(c, "damping_matrix", None)
    return np.diag(c.damping) if D is None else np.asarray(D, float)


def _coupler_node(system: MotorLinkageSystem) -> tuple[int, int]:
    """Global indices of the X, Y DOFs of the coupler midpoint."""
    ix = [i for i, d in enumerate(system.dofmap.dofs) if d.link == "coupler" and abs(d.s - 0.5) < 1e-9 and d.kind == "x"]
    iy = [i for i, d in enumerate(system.dofmap.dofs) if d.link == "coupler" and abs(d.s - 0.5) < 1e-9 and d.kind == "y"]
    if not ix or not iy:
        raise DesignError(f"mesh.coupler = {system.design.mesh.coupler!r}: the coupler needs a node at its midpoint "
                          "(an even number of elements) for the response")
    return ix[0], iy[0]


class _Response:
    """Steady-state solves of one design's Eq. (36) at several crank speeds.

    When the retained Ω1-periodic equations are linear (K0ε1 = 0 on the retained modes) the
    harmonic balance decouples harmonic by harmonic and is solved exactly,
    (diag(ω²) − L − (kΩ1)² + ikΩ1 C0) η_k = F0D_k (Ω1/Ω1_ref)², k = 1..N; otherwise the
    AFT harmonic balance of :mod:`motorlink.numeric` (:func:`response_problem`) by Newton,
    warm-started from the previous speed.
    """

    def __init__(self, system: MotorLinkageSystem, coefficients: ModalCoefficients, phi: np.ndarray, H: int, angle: float,
                 method: str = "auto") -> None:
        c = coefficients
        self.c = c
        self.r = c.count
        self.N = c.F0D.shape[0]
        self.H = H
        linear = not np.any(c.K0eps[0] != 0) or not np.any(c.b != 0)
        if method not in ("auto", "harmonic_balance", "linear"):
            raise DesignError(f"method = {method!r}: must be 'auto', 'harmonic_balance' or 'linear'")
        if method == "linear" and not linear:
            raise DesignError("method = 'linear': the retained equations have a quadratic term (K0eps1, b != 0)")
        self.method = "linear" if (method == "auto" and linear) or method == "linear" else "harmonic_balance"
        self.p = response_parameters(c)
        ix, iy = _coupler_node(system)
        self.node = np.vstack([phi[ix], phi[iy]])  # (2, r)
        self.system = system
        self.angle = angle
        self.w: np.ndarray | None = None
        self.samples = max(8 * H, 64)

    def _eta_linear(self, speed: float) -> tuple[np.ndarray, float]:
        c = self.c
        L = c.linear(RESPONSE_TERMS)
        F = np.asarray(c.F0D) / float(c.force_scale) * (speed / float(c.crank_speed)) ** 2  # (N, r)
        K = np.diag(c.omega ** 2) - L
        k = np.arange(1, self.N + 1)
        A = K[None] - ((k * speed) ** 2)[:, None, None] * np.eye(self.r) + (1j * k * speed)[:, None, None] * damping_of(c)
        eta_k = np.linalg.solve(A, F[:, :, None])[:, :, 0]  # (N, r)
        res = np.abs(np.einsum("kij,kj->ki", A, eta_k) - F).max() / max(np.abs(F).max(), 1e-300)
        m = self.samples
        tau = 2 * np.pi * np.arange(m) / m
        E = np.exp(1j * np.outer(tau, np.arange(1, self.N + 1)))
        return (E @ eta_k).real, float(res)

    def _eta_hb(self, speed: float) -> tuple[np.ndarray, float]:
        _, disc = response_problem(self.r, self.N, self.H)
        disc.p_base = self.p.copy()
        w0 = disc.initial_guess(speed) if self.w is None else np.concatenate([self.w[:-1], [speed]])
        w, _ = disc.solve_fixed(w0, tolerance=1e-12)
        self.w = w
        err = float(disc.error_estimate(w))
        _, X = disc.samples(w, fine=True)
        X = X[:-1]
        if X.shape[0] != self.samples:
            raise ConvergenceError(f"harmonic balance gave {X.shape[0]} samples, expected {self.samples}")
        return X[:, : self.r], err

    def at(self, speed: float) -> tuple[float, float, float]:
        """(rms, peak, error estimate) of the coupler-midpoint transverse displacement at Ω1 = speed."""
        eta, err = self._eta_linear(speed) if self.method == "linear" else self._eta_hb(speed)
        tt = np.arange(eta.shape[0]) / eta.shape[0] * 2 * math.pi / speed
        t3, _ = self.system.fourbar.angles(self.angle + speed * tt)
        u = eta @ self.node.T  # (m, 2)
        y = -np.sin(t3) * u[:, 0] + np.cos(t3) * u[:, 1]
        if not np.all(np.isfinite(y)):
            raise ConvergenceError("the steady-state response has non-finite values", reason="non-finite state")
        return float(np.sqrt(np.mean(y ** 2))), float(np.max(np.abs(y))), err


# ------------------------------------------------------------------ one design
def warm_up(design: Design, options: QuantityOptions) -> None:
    """Build the heavy objects of a study once in this process (element models, the
    assembled CasADi Functions' code paths, the harmonic-balance Functions)."""
    evaluate_design(design, options)


def evaluate_design(design: Design, options: QuantityOptions) -> tuple[dict[str, np.ndarray], dict[str, float], list[str]]:
    """The quantities of one design.

    Returns
    -------
    values : ``{name: array}`` with the names of :func:`output_variables` (NaN where a
        quantity could not be computed; ``problems`` says why).
    timing : seconds per stage (``build``, ``modes``, ``margin``, ``response``, ``frc``).
    problems : why a quantity is missing (empty when all were computed).

    Raises
    ------
    DesignError, AssemblyError
        The design is invalid or cannot be assembled (nothing can be computed).
    """
    timing: dict[str, float] = {}
    values = empty_values(options)
    problems: list[str] = []
    q = options.quantities
    t0 = time.perf_counter()
    system = MotorLinkageSystem(design)
    n_ind = system.dofmap.n_independent
    if options.modes > n_ind:
        raise DesignError(f"options.modes = {options.modes}: the design has only {n_ind} independent DOFs")
    timing["build"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    angles = np.linspace(0.0, 2 * np.pi, options.crank_angles, endpoint=False)
    sweep = system.sweep(angles, options.modes, shapes=False)
    f = sweep.frequencies_hz
    if "frequencies" in q:
        values["frequency_min"], values["frequency_max"], values["frequency_mean"] = f.min(0), f.max(0), f.mean(0)
    timing["modes"] = time.perf_counter() - t0
    need_modal = any(x in q for x in ("resonance_margin", "response", "frc_peak"))
    if not need_modal:
        return values, timing, problems
    t0 = time.perf_counter()
    r_resp = min(options.response_modes or options.modes, n_ind)
    ms = system.modal(max(options.modes, r_resp), angle=options.angle)
    co = modal_coefficients(ms)
    N = co.F0D.shape[0]
    timing["modal"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    if "resonance_margin" in q:
        kmax = options.kmax or N
        cm = modal_coefficients(ms, tuple(range(1, options.modes + 1)))
        forced = forcing_filter(cm, options.forcing_tolerance)
        values.update(_margins(f, design.magnetic_frequency / (2 * math.pi), design.operating.crank_speed / (2 * math.pi),
                               _factor_table(options.modes, kmax), forced, options.tolerance, np.degrees(angles)))
    timing["margin"] = time.perf_counter() - t0
    if "response" in q or "frc_peak" in q:
        cr = modal_coefficients(ms, tuple(range(1, r_resp + 1)))
        H = options.harmonics or N + 2
        t0 = time.perf_counter()
        try:
            resp = _Response(system, cr, ms.phi[:, :r_resp], H, options.angle, options.response_method)
        except DesignError as exc:  # e.g. no coupler-midpoint node: the other quantities stand
            problems.append(f"response: {str(exc).splitlines()[0]}")
            return values, timing, problems
        if "response" in q:
            try:
                rms, peak, err = resp.at(design.operating.crank_speed)
                values["response_rms"], values["response_peak"], values["response_error"] = (
                    np.float64(rms), np.float64(peak), np.float64(err))
            except ConvergenceError as exc:
                problems.append(f"response: {str(exc).splitlines()[0]}")
        timing["response"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        if "frc_peak" in q:
            lo, hi = options.frc_band
            speeds = np.linspace(lo, hi, options.frc_points)
            resp.w = None
            try:
                peaks = np.array([resp.at(s)[1] for s in speeds])
                i = int(np.argmax(peaks))
                values["frc_peak"], values["frc_peak_speed"] = np.float64(peaks[i]), np.float64(speeds[i])
            except ConvergenceError as exc:
                problems.append(f"frc_peak: {str(exc).splitlines()[0]}")
        timing["frc"] = time.perf_counter() - t0
    return values, timing, problems
