"""Design-level time response and spectrum (paper Figs. 8-13) and frequency-response curves
of the paper's system (Section 4).

* :func:`simulate_design` integrates the coupled system of a design from rest: the full
  24-DOF Eq. (34) (= Eq. 20 with the rotor equation Eq. 28 substituted through
  −M U_ε φ̈1) with frozen or configuration-dependent matrices, or the modal equations
  Eq. (36); CVODES through CasADi, with scipy's ``solve_ivp`` as an independent
  cross-check.  The response is taken at a node (default the coupler midpoint, DOFs U11,
  U12, transverse to the coupler at the current crank angle).
* :class:`DesignSpectrum`: a Hann-windowed FFT amplitude spectrum whose peaks are labelled
  by the frequency factor of Eq. (37) (kΩ1, Ω0 ± …, ω_r ± …) or the natural frequency
  that explains them; computed in :mod:`motorlink.analysis.design_spectrum`, re-exported here.
* :func:`paper_frequency_response` compares the multiple-scales frequency-response relation
  of a resonance case (:mod:`motorlink.analysis.design_modal`) with the numerical
  continuation (harmonic balance) of the same modal equations.

Hands :class:`DesignTimeResponse`, :class:`DesignSpectrum` and
:class:`PaperFrequencyResponse` to the reports; their figures are drawn by
:mod:`motorlink.reports.plotting.design_response`.
"""
from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from ..errors import ConvergenceError, DesignError
from ..limits import check_simulation
from ..model.coupled_motion import coupled_damping, coupled_split_form
from ..model.exponential_integrator import exponential_rk4
from .design_spectrum import DesignSpectrum, SpectrumPeak, amplitude_spectrum, label_frequency

__all__ = [
    "DesignTimeResponse",
    "DesignSpectrum",
    "PaperCaseSetup",
    "paper_case_setup",
    "SpectrumPeak",
    "amplitude_spectrum",
    "label_frequency",
    "simulate_design",
    "time_method",
    "PaperFrequencyResponse",
    "paper_frequency_response",
]

METHODS = ("cvodes", "scipy", "exponential")
FORMULATIONS = ("auto", "split", "direct")
#: CVODES options of the split form: BDF as for the direct form, with a sparse LU of its sparse
#: Newton matrix (the default dense QR factorises 49 x 49 at every setup).
SPLIT_CVODES = {"linear_solver": "csparse"}
#: The exponential scheme's first try: steps per output sample (its step halves while the error
#: estimate fails; paper-1links at 1000 samples per crank period passes with 1, at ~1e-3 of rtol).
EXPONENTIAL_STEPS = 1
MATRICES = ("frozen", "configuration")
MODELS = ("full", "modal")


# ----------------------------------------------------------------- time response
@dataclass(frozen=True)
class DesignTimeResponse:
    """Time response of a design (result of :func:`simulate_design`).

    Attributes
    ----------
    design, include_motor, model, matrices, method, node : the inputs.
    t : (nt,) times [s].  U : (nt, n) global DOFs (full model; modal: φη).
    response : (nt,) displacement at the node transverse to the link [m].
    natural_hz : the model's natural frequencies (frozen matrices, lowest 5; with the motor the
        elastic modes of the coupled rotor–linkage operator).
    effective_hz : the lowest 5 frequencies of Eq. (36)'s constant linear part (with the
        mean magnetic stiffness K011; :func:`effective_frequencies`).
    rotor_angle : (nt,) δ = θ − (θ0 + Ω1t), the rotor angle from steady rotation [rad] (motor only):
        the full model's includes the rigid mode (the speed ripple driven by ½J'(θ)Ω1²), the modal
        model's is the elastic part Σ ψ_θr η_r only.
    omega0_active : whether an Ω0 term (K012, K013, or φᵀMU_ε with K0ε2, K0ε3) reaches a mode
        the self-excitation forces; if not, Ω0 factors are not used as peak labels.
    omega0_lines : whether the design has eccentricity / unbalance lines containing Ω0 (then the
        spectrum also lists the lines mΩ0 + nΩ1 down to 1e-6 of the largest peak).
    omega0_hz, omega1_hz : Ω0, Ω1 [Hz].   labels : DOF labels.
    stats : integrator statistics.
    """

    design: Any
    include_motor: bool
    model: str
    matrices: str
    method: str
    node: str
    t: np.ndarray
    U: np.ndarray
    response: np.ndarray
    natural_hz: np.ndarray
    omega0_hz: float
    omega1_hz: float
    labels: tuple
    kmax: int = 12
    stats: dict = field(default_factory=dict)
    effective_hz: np.ndarray = field(default_factory=lambda: np.zeros(0))
    omega0_active: bool = True
    rotor_angle: np.ndarray | None = None
    omega0_lines: bool = False

    def spectrum(self, *, settle: float = 0.0, max_peaks: int = 12, max_hz: float | None = 100.0) -> DesignSpectrum:
        """Spectrum of the node response from ``settle`` seconds on."""
        if not (0 <= settle < self.t[-1] - self.t[0]):
            raise DesignError(f"settle = {settle!r}: must lie in [0, {self.t[-1] - self.t[0]:.4g}) s")
        m = self.t >= self.t[0] + settle
        return amplitude_spectrum(self.t[m], self.response[m], omega0_hz=self.omega0_hz, omega1_hz=self.omega1_hz,
                                  natural_hz=self.natural_hz, effective_hz=self.effective_hz, kmax=self.kmax,
                                  omega0_factors=self.omega0_active,
                                  max_peaks=max_peaks, max_hz=max_hz, omega0_floor=1e-6 if self.omega0_lines else None,
                                  name=f"{self.node} of {self.design.name}")

    @property
    def rms(self) -> float:
        """Root mean square of ``response`` [m]."""
        return float(np.sqrt(np.mean(self.response ** 2)))

    @property
    def peak_to_peak(self) -> float:
        """max - min of ``response`` [m]."""
        return float(self.response.max() - self.response.min())

    def summary(self) -> str:
        """Model, samples, natural frequencies, rms, peak-to-peak and the spectrum's peaks, as text."""
        sp_ = self.spectrum()
        lines = [
            f"Time response of {self.design.name!r} ({'with' if self.include_motor else 'without'} the motor), "
            f"{self.model} model, {self.matrices} matrices, {self.method}",
            f"  {self.t.size} samples over {self.t[-1] - self.t[0]:.4g} s; node {self.node} (transverse)",
            f"  natural frequencies: " + ", ".join(f"{x:.2f}" for x in self.natural_hz) + " Hz (effective, with the "
            "rotor feedback of Eq. 36: " + ", ".join(f"{x:.2f}" for x in self.effective_hz) + " Hz); "
            f"Omega1 = {self.omega1_hz:.4g} Hz, Omega0 = {self.omega0_hz:.4g} Hz",
            f"  response: peak-to-peak {self.peak_to_peak:.4g} m, rms {self.rms:.4g} m",
            "  spectral peaks (Hz, amplitude m, label):"
            + ("" if self.omega0_active else " [no Omega0 term reaches the forced modes: Omega0 factors not used]"),
        ]
        lines += ["    " + str(p) for p in sp_.peaks]
        return "\n".join(lines)

    __str__ = summary

    def to_dict(self, *, max_samples: int = 2000) -> dict[str, Any]:
        """JSON-ready: inputs, statistics, peaks and the (decimated) node response."""
        step = max(1, self.t.size // max_samples)
        sp_ = self.spectrum()
        return {
            "design": self.design.name,
            "include_motor": self.include_motor,
            "model": self.model,
            "matrices": self.matrices,
            "method": self.method,
            "node": self.node,
            "natural_hz": [float(x) for x in self.natural_hz],
            "effective_hz": [float(x) for x in self.effective_hz],
            "omega0_hz": self.omega0_hz,
            "omega1_hz": self.omega1_hz,
            "peak_to_peak_m": self.peak_to_peak,
            "rms_m": self.rms,
            "peaks": [{"frequency_hz": p.frequency_hz, "amplitude_m": p.amplitude, "label": p.label,
                       "family": p.family, "alternatives": list(p.alternatives)} for p in sp_.peaks],
            "t": [float(x) for x in self.t[::step]],
            "response_m": [float(x) for x in self.response[::step]],
        }

    def to_frame(self) -> Any:
        """Columns ``t``, ``response`` and one per global DOF."""
        import pandas as pd

        df = pd.DataFrame(self.U, columns=list(self.labels))
        df.insert(0, "response", self.response)
        df.insert(0, "t", self.t)
        return df

    def plot(self, path: Any = None, *, settle: float = 0.0, max_hz: float = 100.0) -> Any:
        """Time history (paper Figs. 8, 10, 12) above its spectrum (Figs. 9, 11, 13)."""
        from ..reports.plotting.design_response import plot_design_time_response

        return plot_design_time_response(self, path, settle=settle, max_hz=max_hz)


def _node_dofs(system: Any, node: str) -> tuple[int, int, str]:
    """Global indices of the X, Y DOFs of ``node`` and the link it is transverse to."""
    if node == "coupler_mid":
        link, s = "coupler", 0.5
    elif node == "rocker_mid":
        link, s = "rocker", 0.5
    else:
        raise DesignError(f"node = {node!r}: must be 'coupler_mid' or 'rocker_mid'")
    best = None
    for i, d in enumerate(system.dofmap.dofs):
        if d.link == link and d.kind == "x":
            if best is None or abs(d.s - s) < abs(best[1] - s):
                best = (i, d.s)
    if best is None or abs(best[1] - s) > 1e-9:
        raise DesignError(f"node = {node!r}: the mesh has no node at the {link} midpoint (mesh.{link} must be even)")
    ix = best[0]
    iy = [i for i, d in enumerate(system.dofmap.dofs) if d.link == link and d.kind == "y" and abs(d.s - s) < 1e-9]
    return ix, iy[0], link


def _integrate(f: Any, nx: int, tgrid: np.ndarray, method: str, rtol: float, atol: float, params: Any = None,
               *, sx: bool = True, x0: np.ndarray | None = None, cvodes: dict | None = None
               ) -> tuple[np.ndarray, dict]:
    """Integrate x' = f(t, x) from x(t0) = ``x0`` (default 0) on ``tgrid`` (CasADi Function f(t, x) -> xdot).

    CVODES runs once over the whole output grid. ``sx`` (default) builds the ODE on SX symbols:
    the right-hand sides are SX Functions, so the ODE and the Jacobian CVODES evaluates at every
    step are one flat SX graph (the same operations, ~3x faster than the MX call graph, which
    ``sx=False`` keeps; a right-hand side that only takes MX falls back to it). ``cvodes``: further
    CVODES options (the method, the linear solver; never the tolerances). The statistics returned
    are ``steps`` and, for CVODES, ``fevals``, ``linear_setups``, ``error_test_failures``,
    ``newton_failures`` and ``order`` (the last order used).
    """
    import casadi as ca

    x0 = np.zeros(nx) if x0 is None else np.asarray(x0, float)
    if method == "cvodes":
        t = ca.SX.sym("t")
        x = ca.SX.sym("x", nx)
        try:
            ode = f(t, x) if sx else None
        except (NotImplementedError, RuntimeError):  # a right-hand side that only takes MX
            ode = None
        if ode is None:
            t = ca.MX.sym("t")
            x = ca.MX.sym("x", nx)
            ode = f(t, x)
        dae = {"x": x, "t": t, "ode": ode}
        opts = {**(cvodes or {}), "reltol": rtol, "abstol": atol, "max_num_steps": 1_000_000}
        F = ca.integrator("design_sim", "cvodes", dae, float(tgrid[0]), [float(s) for s in tgrid[1:]], opts)
        try:
            sol = F(x0=x0)
        except RuntimeError as exc:
            raise ConvergenceError(f"CVODES failed: {exc}", reason="integrator failure",
                                   hint="shorten the duration, loosen rtol or use method='scipy'") from exc
        X = np.hstack([x0[:, None], np.array(sol["xf"])]).T
        st = F.stats()
        st = st if isinstance(st, dict) else {}
        names = {"steps": "nsteps", "fevals": "nfevals", "linear_setups": "nlinsetups",
                 "error_test_failures": "netfails", "newton_failures": "nncfails", "order": "qlast"}
        return X, {k: int(st.get(v, -1)) for k, v in names.items()}
    from scipy.integrate import solve_ivp

    tt, xx = ca.SX.sym("t"), ca.SX.sym("x", nx)
    fx = ca.Function("fx", [tt, xx], [f(tt, xx)])
    J = ca.Function("J", [tt, xx], [ca.jacobian(f(tt, xx), xx)])
    sol = solve_ivp(lambda s, z: np.asarray(fx(s, z)).ravel(), (tgrid[0], tgrid[-1]), x0, method="BDF",
                    t_eval=tgrid, rtol=rtol, atol=atol, jac=lambda s, z: np.asarray(J(s, z)))
    if not sol.success:
        raise ConvergenceError(f"solve_ivp failed: {sol.message}", reason=sol.message,
                               hint="shorten the duration or use method='cvodes'")
    return sol.y.T, {"steps": int(sol.nfev)}


def _transverse(system: Any, angle: float, W1: float, tgrid: np.ndarray, U: np.ndarray, ix: int, iy: int,
                link: str) -> np.ndarray:
    """The displacement of DOFs (ix, iy) transverse to ``link`` at the crank angle angle + Ω1 t."""
    t3, t4 = system.fourbar.angles(angle + W1 * tgrid)
    psi = t3 if link == "coupler" else t4 + math.pi
    return -np.sin(psi) * U[:, ix] + np.cos(psi) * U[:, iy]


def _split_form(system: Any, angle: float, include_mean_force: bool, tau: float | None = None) -> Any:
    """The frozen coupled Eq. (34) of ``system`` at ``angle`` in the split modal form (``tau``:
    the Kloss lag's time constant instead of the motor's; 0 makes the torque instantaneous)."""
    op = system.coupled(angle)
    o = system.design.options
    return coupled_split_form(dofmap=system.dofmap, coupling=system.coupling,
                              damping=coupled_damping(op, o.damping_kind, o.damping_ratio), op=op,
                              force=system.self_excitation(theta0=angle),
                              rotor_torque=system.rotor_inertia_torque(theta0=angle),
                              c_e=system.kloss.damping,
                              tau=system.kloss.rotor_time_constant if tau is None else tau,
                              include_mean_force=include_mean_force)


def time_method(design: Any, *, include_motor: bool = True, model: str = "full", matrices: str = "frozen") -> str:
    """The ``method`` of :func:`simulate_design` to use for a run: ``"exponential"`` where the split
    form holds it (the full model with the motor and frozen matrices, and no air-gap path:
    neither eccentricity nor unbalance), ``"cvodes"`` elsewhere.  The main job's time response
    and ``motorlink simulate --model full`` choose by it."""
    from ..design import load_design

    d = design if hasattr(design, "motor") else load_design(str(design))
    split = model == "full" and matrices == "frozen" and include_motor and not d.motor.air_gap_path
    return "exponential" if split else "cvodes"


def simulate_design(
    design: Any,
    *,
    duration: float | None = None,
    include_motor: bool = True,
    matrices: str = "frozen",
    method: str = "cvodes",
    node: str = "coupler_mid",
    model: str = "full",
    modes: Sequence[int] | None = None,
    angle: float = 0.0,
    sample_rate: float = 1000.0,
    rtol: float = 1e-8,
    atol: float = 1e-12,
    include_mean_force: bool = False,
    epsilon_terms: Sequence[str] | None = None,
    formulation: str = "auto",
    system: Any = None,
) -> DesignTimeResponse:
    """Time response of a design from rest (paper Section 4, Figs. 8-13).

    Parameters
    ----------
    design : Design, preset name or path.
    duration : seconds (default 10 crank revolutions).
    include_motor : with the motor element and its magnetic terms (False: the linkage
        alone, as in the paper's Figs. 8-9).
    matrices : ``"frozen"`` (M, K at ``angle``, Eq. 34 as printed; force as the Fourier
        series Eq. 31-32) or ``"configuration"`` (M(θ2), K(θ2), U_ω, U_ε at θ2 = angle + Ω1t).
    method : ``"cvodes"`` (CasADi), ``"scipy"`` (solve_ivp BDF, the cross-check) or
        ``"exponential"``: the split form (``formulation`` "auto" or "split"; full model, frozen
        matrices, the motor, no air-gap path) by the exponential Runge-Kutta scheme of order 4 of
        :func:`~motorlink.model.exponential_integrator.exponential_rk4`, its linear constant part
        integrated exactly; its step is halved until the step-doubling error estimate of the state
        meets rtol, atol (``stats``: ``error_estimate``, ``response_error_estimate`` the estimated
        error of ``response`` relative to its largest value, ``steps``, ``h``).
    node : ``"coupler_mid"`` (U11, U12) or ``"rocker_mid"``.
    model : ``"full"`` (24-DOF Eq. 34) or ``"modal"`` (Eq. 36 with ``modes``, frozen only).
    modes : 1-based modes of the modal model (default the 5 lowest).
    sample_rate : output samples per second [Hz].
    rtol, atol : integrator tolerances.
    include_mean_force : frozen matrices only: add the k = 0 term of the self-excitation
        (the paper's Eq. 31 sums from k = 1; the configuration-dependent force contains it).
    epsilon_terms : modal model only: the ε-groups of Eq. (36) kept
        (:data:`~motorlink.analysis.design_modal.EPSILON_TERMS`, default all); e.g.
        ``("damping",)`` drives the crank at exactly constant speed (no rotor feedback).
    formulation : how CVODES integrates the full model with the motor and frozen matrices:
        ``"split"`` the same equations in the coupled modal coordinates with the forced linear
        response solved exactly (:func:`~motorlink.model.coupled_motion.coupled_split_form`;
        ~5x cheaper at the same tolerances and a smaller error against a tight reference,
        docs/validation.md);
        ``"direct"`` the state of Eq. (34) as written (BDF); ``"auto"`` (default) the split form
        where it applies (no air-gap path) and ``"direct"`` elsewhere. ``method="scipy"`` always
        integrates the direct form (the independent cross-check).
    system : the :class:`~motorlink.model.system.MotorLinkageSystem` of ``design`` with
        ``include_motor`` when the caller already built it (the main job's modes stage); built
        here otherwise.
    """
    from ..model import build_system
    from ..model.system import check_motor_option

    probs = []
    if matrices not in MATRICES:
        probs.append(f"matrices = {matrices!r}: must be one of {MATRICES}")
    if method not in METHODS:
        probs.append(f"method = {method!r}: must be one of {METHODS}")
    if model not in MODELS:
        probs.append(f"model = {model!r}: must be one of {MODELS}")
    if model == "modal" and matrices != "frozen":
        probs.append("model = 'modal' needs matrices = 'frozen' (Eq. 36 has constant modal matrices)")
    if epsilon_terms is not None and model != "modal":
        probs.append("epsilon_terms applies to model = 'modal' (the full Eq. 34 keeps every term)")
    if formulation not in FORMULATIONS:
        probs.append(f"formulation = {formulation!r}: must be one of {FORMULATIONS}")
    elif formulation == "split" and not (model == "full" and matrices == "frozen" and include_motor
                                         and method in ("cvodes", "exponential")):
        probs.append("formulation = 'split' applies to model = 'full', matrices = 'frozen', include_motor = True "
                     "and method = 'cvodes' or 'exponential'")
    if method == "exponential" and not (model == "full" and matrices == "frozen" and include_motor
                                        and formulation in ("auto", "split")):
        probs.append("method = 'exponential' integrates the split form: it needs model = 'full', matrices = 'frozen', "
                     "include_motor = True and formulation = 'auto' or 'split'")
    if include_mean_force and matrices != "frozen":
        probs.append("include_mean_force applies to matrices = 'frozen' (the configuration force contains the mean)")
    if not (isinstance(sample_rate, (int, float)) and 10 <= sample_rate <= 1e5):
        probs.append(f"sample_rate = {sample_rate!r}: must lie in [10, 1e5] Hz")
    if duration is not None and not (isinstance(duration, (int, float)) and 0 < duration <= 120):
        probs.append(f"duration = {duration!r}: must lie in (0, 120] s")
    if not (0 < rtol < 1e-2 and 0 < atol < 1e-3):
        probs.append(f"rtol, atol = {rtol!r}, {atol!r}: need 0 < rtol < 1e-2 and 0 < atol < 1e-3")
    if probs:
        raise DesignError(probs)
    import casadi as ca

    if system is None:
        system = build_system(design, include_motor=include_motor)
    else:
        check_motor_option(system, include_motor)
    d = system.design
    W1 = float(d.operating.crank_speed)
    W0 = float(d.magnetic_frequency)
    T = float(duration) if duration is not None else 10 * 2 * math.pi / W1
    check_simulation(T, sample_rate, W1, 2 * system.T.shape[1], min_revolutions=0)  # bounded work (issue 12 §5)
    nt = int(round(T * sample_rate)) + 1
    tgrid = np.linspace(0.0, T, nt)
    ix, iy, link = _node_dofs(system, node)
    from .design_modal import effective_frequencies, modal_coefficients, modal_rhs

    natural = system.natural_frequencies(angle, min(5, system.dofmap.n_independent))
    n_all = system.dofmap.n_independent
    ms = system.modal(n_all, angle=angle)
    call = modal_coefficients(ms)
    effective = effective_frequencies(call)[:5]
    forced = np.nonzero(np.abs(call.F0D).max(axis=0) > 0)[0]
    fx = np.ix_(forced, forced)
    omega0_active = bool(np.any(call.K01[1][fx] != 0) or np.any(call.K01[2][fx] != 0)
                         or (np.any(call.b[forced] != 0) and (np.any(call.K0eps[1][fx] != 0)
                                                               or np.any(call.K0eps[2][fx] != 0)))
                         or (call.has_omega0_forcing and np.any(call.magnetic_F0D != 0)))
    rotor_angle = None
    wc = None
    if model == "full" and system.include_motor:
        # the rotor angle is a state: θ = angle + Ω1 t + δ (model/coupled_motion.py)
        nq = system.T.shape[1]
        split = (formulation != "direct" and matrices == "frozen" and method in ("cvodes", "exponential")
                 and system._air_gap() is None)
        if method == "exponential" and not split:
            raise DesignError("method = 'exponential': the design has the air-gap path (eccentricity or unbalance), "
                              "which the split form does not hold; use method = 'cvodes'")
        if formulation == "split" and not split:
            raise DesignError("formulation = 'split': the design has the air-gap path (eccentricity or unbalance), "
                              "which the split form does not hold; use formulation = 'direct'")
        if split:
            sf = _split_form(system, angle, include_mean_force)
            y0 = sf.initial_state(float(tgrid[0]))
            if method == "exponential":
                res = exponential_rk4(sf.linear, sf.remainder, tgrid, y0, B=sf.remainder_out, C=sf.remainder_in,
                                      rtol=rtol, atol=atol, steps_per_sample=EXPONENTIAL_STEPS)
                Y, stats = res.y, dict(res.stats)
                Xc = sf.state(res.coarse_t, res.coarse)
                wc = (res, _transverse(system, angle, W1, res.coarse_t, Xc[:, :nq] @ system.T.T, ix, iy, link))
            else:
                Y, stats = _integrate(lambda t, y: sf.ode(t, y), 2 * (nq + 1) + 1, tgrid, method, rtol, atol,
                                      x0=y0, cvodes=SPLIT_CVODES)
            X = sf.state(tgrid, Y)
        else:
            eq = system.coupled_equations(matrices, angle=angle, include_mean_force=include_mean_force)
            X, stats = _integrate(lambda t, x: eq(t, x), 2 * (nq + 1) + 1, tgrid, method, rtol, atol)
        stats = {**stats, "formulation": "split" if split else "direct"}
        U = X[:, :nq] @ system.T.T
        rotor_angle = X[:, nq]
    elif model == "full":
        eq = system.equations(matrices, angle=angle, include_mean_force=include_mean_force)
        Tm = system.T
        Tp = np.linalg.pinv(Tm)
        nq = Tm.shape[1]
        TD, TpD = ca.DM(Tm), ca.DM(Tp)

        def f(t, x):
            q, dq = x[:nq], x[nq:]
            return ca.vertcat(dq, TpD @ eq(t, TD @ q, TD @ dq))

        X, stats = _integrate(f, 2 * nq, tgrid, method, rtol, atol)
        U = X[:, :nq] @ Tm.T
    else:
        mods = tuple(range(1, min(5, n_all) + 1)) if modes is None else tuple(modes)
        co = modal_coefficients(ms, mods)
        from .design_modal import EPSILON_TERMS

        g = modal_rhs(co, include_mean_force=include_mean_force,
                      epsilon_terms=EPSILON_TERMS if epsilon_terms is None else epsilon_terms)
        r = co.count
        pw = ca.DM([W1, W0])

        def f(t, x):
            return ca.vertcat(x[r:], g(t, x[:r], x[r:], pw))

        X, stats = _integrate(f, 2 * r, tgrid, method, rtol, atol)
        phi = ms.phi[:, np.array(mods) - 1]
        U = X[:, :r] @ phi.T
        if ms.rotor_participation is not None:
            rotor_angle = X[:, :r] @ ms.rotor_participation[np.array(mods) - 1]
    w = _transverse(system, angle, W1, tgrid, U, ix, iy, link)
    if wc is not None:
        stats["response_error_estimate"] = wc[0].estimated_error(w, wc[1]) / max(float(np.abs(w).max()), 1e-300)
    if not np.all(np.isfinite(w)):
        raise ConvergenceError("the time response has non-finite values", reason="non-finite state",
                               hint="check the design (negative stiffness?) or use tighter tolerances")
    return DesignTimeResponse(d, system.include_motor, model, matrices, method, node, tgrid, U, w,
                              np.asarray(natural, float), W0 / (2 * math.pi), W1 / (2 * math.pi),
                              system.dofmap.labels, d.options.fourier_terms, stats, np.asarray(effective, float),
                              omega0_active, rotor_angle,
                              bool(call.has_omega0_forcing and np.any(call.magnetic_F0D != 0)))


# ----------------------------------------------------------------- frequency response
@dataclass(frozen=True)
class PaperFrequencyResponse:
    """Frequency-response curve of one resonance case: multiple scales beside continuation.

    Attributes
    ----------
    analysis : the :class:`~motorlink.analysis.design_modal.CaseAnalysis` (MMS relation).
    coefficients : the retained modal coefficients (force already scaled for the case).
    numeric : the :class:`~motorlink.numeric.results.FrequencyResponse` (harmonic balance).
    excitation : (m,) the case variable (Ω1) along the numeric branch [rad/s].
    numeric_amplitude : (m,) amplitude of the resonant harmonic of the resonant mode.
    mms_amplitude : (m,) the MMS amplitude at the same detunings (largest root).
    harmonic : which harmonic of Ω1 is resonant (k of kΩ1 ≈ ω_j).
    mode : 1-based resonant mode.
    agreement : peak frequencies and amplitudes of both and their relative differences.
    """

    analysis: Any
    coefficients: Any
    numeric: Any
    excitation: np.ndarray
    numeric_amplitude: np.ndarray
    mms_amplitude: np.ndarray
    harmonic: int
    mode: int
    agreement: dict
    epsilon_terms: tuple = ()

    def summary(self) -> str:
        """Case, mode, harmonic, and the peaks of the multiple-scales and harmonic-balance curves, as text."""
        a = self.agreement
        return "\n".join([
            f"Frequency response of {self.analysis.case.name} (mode {self.mode}, harmonic {self.harmonic} of Omega1), "
            f"epsilon terms {list(self.epsilon_terms)}",
            f"  multiple scales: peak {a['mms_peak_amplitude']:.5g} at Omega1 = {a['mms_peak_hz']:.5f} Hz",
            f"  harmonic balance: peak {a['numeric_peak_amplitude']:.5g} at Omega1 = {a['numeric_peak_hz']:.5f} Hz "
            f"({len(self.excitation)} points, status {getattr(self.numeric, 'status', '?')})",
            f"  difference: peak frequency {100 * a['peak_frequency_rel_diff']:+.3f} %, "
            f"peak amplitude {100 * a['peak_amplitude_rel_diff']:+.2f} %",
        ])

    __str__ = summary

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record (case, mode, harmonic, agreement, excitation [Hz] and both amplitude curves)."""
        return {"case": self.analysis.case.name, "mode": self.mode, "harmonic": self.harmonic,
                "agreement": {k: float(v) for k, v in self.agreement.items()},
                "excitation_hz": [float(x / (2 * math.pi)) for x in self.excitation],
                "numeric_amplitude": [float(x) for x in self.numeric_amplitude],
                "mms_amplitude": [float(x) for x in self.mms_amplitude]}

    def to_frame(self) -> Any:
        """A pandas DataFrame with ``Omega1_hz`` and the harmonic-balance and multiple-scales amplitudes."""
        import pandas as pd

        return pd.DataFrame({"Omega1_hz": self.excitation / (2 * math.pi), "harmonic_balance": self.numeric_amplitude,
                             "multiple_scales": self.mms_amplitude})

    def plot(self, path: Any = None) -> Any:
        """Both curves against the crank speed."""
        from ..reports.plotting.design_response import plot_paper_frequency_response

        return plot_paper_frequency_response(self, path)


#: Eq. (36) coefficients of :func:`_all_mode_coefficients` by design (its value), motor, angle
#: and modes (least recently used dropped past 4): the cases of a design share them.
_COEFFICIENTS: "OrderedDict[tuple, Any]" = OrderedDict()


def _all_mode_coefficients(design: Any, include_motor: bool | None, angle: float, modes: tuple) -> Any:
    """``modal_coefficients(system.modal(all modes, angle), modes)`` of the design's system (memo)."""
    from ..model import build_system
    from ..model.system import load_any_design
    from .design_modal import modal_coefficients

    d = load_any_design(design)
    key = (d, include_motor, float(angle), modes)
    co = _COEFFICIENTS.get(key)
    if co is None:
        system = build_system(d, include_motor=include_motor)
        co = modal_coefficients(system.modal(system.dofmap.n_independent, angle=angle), modes)
        _COEFFICIENTS[key] = co
        while len(_COEFFICIENTS) > 4:
            _COEFFICIENTS.popitem(last=False)
    else:
        _COEFFICIENTS.move_to_end(key)
    return co


#: Eq. (36) problems of :func:`_scaled_force_problem` by the content of their coefficients and
#: ε-groups (least recently used dropped past 8): every case of a design shares one problem, so
#: the harmonic-balance discretisations (and their refined checks) are built once per design.
_FORCE_PROBLEMS: "OrderedDict[tuple, Any]" = OrderedDict()


def _scaled_force_problem(co: Any, terms: tuple, force_scale: float) -> tuple[Any, dict | None]:
    """Eq. (36) of ``co`` with the self-excitation held fixed (``forcing="fixed"``) and scaled by
    ``force_scale``, as ``(problem, params)``.

    Without eccentricity lines the force scale is a parameter ``force_scale`` of one problem
    per coefficient set: ẍ = f₀(t, η, η̇) + s F(t), with f₀ the equations of ``co.scaled(0)``
    and F the forcing of ``co`` (exactly its terms, obtained at η = η̇ = 0 with the ε-groups
    off); the same equations as ``modal_problem(co.scaled(s))`` up to rounding. With
    eccentricity lines (not scaled by ``scaled``) the scaled problem itself, not shared.
    """
    import casadi as ca

    from ..numeric.problem import PeriodicProblem
    from .design_modal import _coefficients_digest, modal_problem, modal_rhs

    if co.magnetic_F0D is not None and np.any(co.magnetic_F0D != 0):
        return modal_problem(co.scaled(force_scale), frequency="Omega1", epsilon_terms=terms, forcing="fixed"), None
    key = (_coefficients_digest(co), terms)
    pr = _FORCE_PROBLEMS.get(key)
    if pr is None:
        free = modal_problem(co.scaled(0.0), frequency="Omega1", epsilon_terms=terms, forcing="fixed")
        r = co.count
        t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 2 * r), ca.SX.sym("p", 3)
        force = modal_rhs(co, epsilon_terms=(), forcing="fixed")(t, ca.DM.zeros(r), ca.DM.zeros(r), p[:2])
        xd = free.rhs(t, x, p[:2]) + ca.vertcat(ca.SX.zeros(r), p[2] * force)
        pr = PeriodicProblem.from_casadi(
            xd, 2 * r, ["Omega1", "Omega0", "force_scale"], t=t, x=x, p=p,
            params={**free.params, "force_scale": 1.0}, frequency="Omega1", state_names=free.state_names,
            name=free.name)
        _FORCE_PROBLEMS[key] = pr
        while len(_FORCE_PROBLEMS) > 8:
            _FORCE_PROBLEMS.popitem(last=False)
    else:
        _FORCE_PROBLEMS.move_to_end(key)
    return pr, {"force_scale": float(force_scale)}


@dataclass(frozen=True)
class PaperCaseSetup:
    """Everything the harmonic-balance branch of one super-harmonic case kΩ1 ≈ ω_j needs
    (:func:`paper_case_setup`): the multiple-scales analysis, the Eq. (36) problem with the force
    scaled for the case, the Ω1 range and the harmonics.

    Attributes
    ----------
    analysis : the :class:`~motorlink.analysis.design_modal.CaseAnalysis` (MMS relation).
    coefficients : the modal coefficients of the retained modes, force scaled for the case.
    problem : the :class:`~motorlink.numeric.problem.PeriodicProblem` in Ω1 (Eq. 36).
    params : parameter values of ``problem`` for the case (the force scale), or None.
    omega_range : (lo, hi) of Ω1 [rad/s]: σ in ±span·ω_j around the MMS peak.
    harmonics : HB harmonics of Ω1 (at least k + 1).
    harmonic : k; mode : 1-based resonant mode j; index : its position in ``coefficients.modes``.
    omega : ω_j [rad/s]; terms : the ε-groups kept.
    """

    analysis: Any
    coefficients: Any
    problem: Any
    params: dict | None
    omega_range: tuple[float, float]
    harmonics: int
    harmonic: int
    mode: int
    index: int
    omega: float
    terms: tuple


def paper_case_setup(
    design: Any,
    case: Any,
    *,
    include_motor: bool | None = None,
    modes: Sequence[int] = (1, 2, 3),
    angle: float = 0.0,
    span: float = 0.08,
    epsilon_terms: Sequence[str] | None = None,
    harmonics: int | None = None,
    coefficients: Any = None,
) -> PaperCaseSetup:
    """The continuation problem of a super-harmonic case kΩ1 ≈ ω_j of the design's Eq. (36)
    (arguments as :func:`paper_frequency_response`, which runs it); also what
    ``benchmarks/bench_linkage_scaling.py`` times on refined meshes."""
    from .design_modal import EPSILON_TERMS, PaperCase, design_case, analyze_case
    from ..perturbation.resonance import parse_combination

    terms = tuple(EPSILON_TERMS if epsilon_terms is None else epsilon_terms)
    if coefficients is None:
        co = _all_mode_coefficients(design, include_motor, angle, tuple(modes))
    elif tuple(coefficients.modes) != tuple(modes):
        raise DesignError(f"coefficients.modes = {tuple(coefficients.modes)!r} but modes = {tuple(modes)!r}: "
                          "pass the coefficients of the modes asked for, or none")
    else:
        co = coefficients
    if isinstance(case, str):
        v = parse_combination(case.replace("≈ 0", "").strip(), max(co.modes))
        case = design_case(case, [v], "user", "super-harmonic")
    if not isinstance(case, PaperCase) or len(case.vectors) != 1 or case.vectors[0][0] != 0 or case.vectors[0][1] == 0:
        raise DesignError(f"case = {getattr(case, 'name', case)!r}: need one relation k*Omega1 - omega_j (no Omega0)")
    an = analyze_case(co, case, epsilon_terms=terms, span=span)
    if an.relation is None:
        raise DesignError(f"case {case.name!r}: no multiple-scales frequency response ({'; '.join(an.notes)})")
    v = case.vectors[0]
    k = abs(int(v[1]))
    mode = next(m for m in range(1, len(v) - 1) if v[1 + m] * np.sign(v[1]) < 0)
    j = co.modes.index(mode)
    cs = co.scaled(an.force_scale)
    # the forcing held at its value at the case's resonant speed on both sides (first order)
    pr, params = _scaled_force_problem(co, terms, an.force_scale)
    wj = float(co.omega[j])
    pk = an.relation.peak()
    lo, hi = (wj + pk["sigma"] - span * wj) / k, (wj + pk["sigma"] + span * wj) / k
    H = harmonics if harmonics is not None else co.F0D.shape[0] + 2
    return PaperCaseSetup(an, cs, pr, params, (lo, hi), max(H, k + 1), k, mode, j, wj, terms)


def paper_frequency_response(
    design: Any,
    case: Any,
    *,
    include_motor: bool | None = None,
    modes: Sequence[int] = (1, 2, 3),
    angle: float = 0.0,
    span: float = 0.08,
    epsilon_terms: Sequence[str] | None = None,
    harmonics: int | None = None,
    coefficients: Any = None,
) -> PaperFrequencyResponse:
    """Frequency-response curve of a super-harmonic case kΩ1 ≈ ω_j of the design's Eq. (36):
    harmonic-balance continuation in Ω1 beside the multiple-scales relation.

    Parameters
    ----------
    design : Design, preset name or path.
    case : a :class:`~motorlink.analysis.design_modal.PaperCase` or its relation text
        ``"k*Omega1 - omega<j>"`` (one relation in Ω1 only).
    modes : retained modes (1-based).
    span : the branch covers σ in ±span·ω_j around the case.
    epsilon_terms : ε-groups kept (default all; the Ω0 groups vanish in linkage modes and
        are required to vanish for a periodic response in Ω1).
    harmonics : HB harmonics of Ω1 (default N + 2).
    coefficients : the design's Eq. (36) coefficients of ``modes`` on all modes at ``angle`` when
        the caller holds them (the main job's mms stage:
        :attr:`~motorlink.analysis.design_modal.PaperResonanceAnalysis.coefficients`); computed
        here otherwise. Their modes must be ``modes``.
    """
    from ..numeric.continuation import frequency_response
    from ..numeric.options import ContinuationOptions, HarmonicBalanceOptions

    su = paper_case_setup(design, case, include_motor=include_motor, modes=modes, angle=angle, span=span,
                          epsilon_terms=epsilon_terms, harmonics=harmonics, coefficients=coefficients)
    an, cs, pr, params, (lo, hi) = su.analysis, su.coefficients, su.problem, su.params, su.omega_range
    k, mode, j, wj, terms = su.harmonic, su.mode, su.index, su.omega, su.terms
    pk = an.relation.peak()
    hb = HarmonicBalanceOptions(harmonics=su.harmonics)
    opts = ContinuationOptions(step=0.02, max_step=0.05, max_points=600, stability=True, progress=False)
    frc = frequency_response(pr, "Omega1", (lo, hi), method="harmonic_balance", harmonic_balance=hb, options=opts,
                             params=params)
    if len(frc) < 3:
        raise ConvergenceError(f"continuation gave {len(frc)} points: {frc.message}", reason=frc.message)
    amp = np.empty(len(frc))
    for i in range(len(frc)):
        c = frc.discretization.harmonics(frc.solutions[i], count=k)
        amp[i] = abs(c[k, j])
    lam = np.asarray(frc.parameter, float)
    sig = k * lam - wj
    res_m = an.relation.amplitudes(sig)
    mms = np.full(lam.shape, np.nan)
    for i, s in enumerate(sig):
        m = np.isclose(res_m["sigma"], s, rtol=0, atol=1e-12 * (1 + abs(s)))
        if np.any(m):
            mms[i] = res_m["a"][m].max()
    ip = int(np.nanargmax(amp))
    mms_peak_hz = (wj + pk["sigma"]) / k / (2 * math.pi)
    num_peak_hz = lam[ip] / (2 * math.pi)
    agreement = {
        "mms_peak_hz": mms_peak_hz,
        "mms_peak_amplitude": pk["a"],
        "numeric_peak_hz": num_peak_hz,
        "numeric_peak_amplitude": float(amp[ip]),
        "peak_frequency_rel_diff": (mms_peak_hz - num_peak_hz) / num_peak_hz,
        "peak_amplitude_rel_diff": (pk["a"] - amp[ip]) / amp[ip],
        "max_curve_rel_diff": float(np.nanmax(np.abs(mms - amp)) / amp[ip]),
    }
    return PaperFrequencyResponse(an, cs, frc, lam, amp, mms, k, mode, agreement, terms)
