"""Quasi-periodic steady states of a design: the 2-torus in (Ω0, Ω1) of Eq. (36) with the
magnetic path (issue 11, item 4).

With eccentricity or unbalance (:mod:`motorlink.model.magnetic_path`) the modal equations (36)
on the coupled modes are forced at the self-excitation harmonics kΩ1 (F0Dk, Eq. 32) AND at the
magnetic lines mΩ0 + nΩ1, and carry the parametric terms K012 cos Ω0t, K013 sin Ω0t. Ω0 and Ω1
are in general incommensurate: the steady state is a function on the 2-torus,
η(t) = X(Ω0t, Ω1t). This module builds that problem for the generic engine
(:class:`~motorlink.numeric.quasi_periodic.TorusHarmonicBalance`,
:func:`~motorlink.numeric.qp_continuation.continue_torus`, Hill stability
:func:`~motorlink.numeric.qp_stability.torus_exponents`) and hands back the torus lines at the
coupler midpoint.

The hypertime form is taken from :func:`motorlink.analysis.design_modal.modal_rhs` itself, not
re-derived: with ``forcing="fixed"`` every explicit time dependence of ``modal_rhs(t, η, η̇, p)``
is a product of t with a frequency of ``p = [Ω1, Ω0]``, so ``modal_rhs(1, η, η̇, [θ1, θ0])`` is
the right-hand side on the torus (θ0 = Ω0t, θ1 = Ω1t). It is split into

    η̈ = f_hom(θ, η, η̇)                            (K0, the ε-bracket, no forcing)
        + s(Ω1) · F_D(θ1)                           (F0Dk; s = (Ω1/Ω1,nom)² for "speed_squared")
        + Σ_ij e_s^i e_d^j · G_ij(θ)                 (pull force and torque pulsation lines)
        + (Ω1/Ω1,nom)² · G_u(θ1)                     (unbalance m_u r_u Ω1²)

The magnetic lines are exactly a polynomial of degree ``options.eccentricity_order`` in the
static and dynamic eccentricities e_s, e_d (force −K01(t)E0 and torque E0ᵀQ(t)E0 at order 2);
its coefficients G_ij come from :func:`~motorlink.model.magnetic_path.magnetic_forcing` at a few
eccentricities and the projection on the coupled modes (φ at U1, U2 and the rotor share ψ), and
are checked against the design's own ``ModalSystem.magnetic_F0D`` and at an extra eccentricity.
So any of ``Omega1``, ``Omega0`` (both rad/s) or ``e_static``, ``e_dynamic`` (µm) can be
continued. The states are η/:data:`STATE_SCALE` (modal coordinates in mm·√kg) so that the
Newton and arclength norms see O(1) numbers.

Hands :class:`DesignTorusBranch` (and :class:`DesignTorusProblem`) to the CLI
(:mod:`motorlink.cli.commands.torus`) and the report.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Sequence

import casadi as ca
import numpy as np

from ..errors import DesignError
from ..model.magnetic_path import magnetic_forcing
from ..numeric.problem import PeriodicProblem
from ..numeric.qp_continuation import TorusContinuationOptions, continue_torus
from ..numeric.qp_results import QuasiPeriodicBranch
from ..numeric.spectral_lines import combination_label
from .design_modal import EPSILON_TERMS, modal_coefficients, modal_rhs
from .magnetic_response import _midpoint_row

__all__ = ["DesignTorusProblem", "DesignTorusBranch", "design_torus_problem", "design_torus_branch",
           "TORUS_PARAMETERS", "STATE_SCALE", "default_harmonics"]

#: The parameters of the design torus problem and their display unit: Ω1, Ω0 in rad/s inside the
#: problem (Hz on the CLI), the eccentricities in µm.
TORUS_PARAMETERS: dict[str, str] = {"Omega1": "Hz", "Omega0": "Hz", "e_static": "um", "e_dynamic": "um"}
#: Modal coordinates are solved as η / STATE_SCALE (mm·√kg for mass-normalised modes).
STATE_SCALE = 1e-3
_UM = 1e-6


def default_harmonics(fourier_terms: int) -> int:
    """H = N + 2: the diamond |k0| + |k1| <= H holds every F0Dk (k <= N) and Ω0 ± 2Ω1."""
    return int(fourier_terms) + 2


@dataclass(frozen=True, eq=False)
class DesignTorusProblem:
    """The torus problem of a design's Eq. (36) on its coupled modes (module docstring).

    Attributes
    ----------
    design : the design.   modes : 1-based retained modes.   angle : frozen crank angle θ0 [rad].
    problem : :class:`~motorlink.numeric.problem.PeriodicProblem` with ``torus_rhs``, states
        η/STATE_SCALE and η̇/STATE_SCALE, parameters ``Omega1``, ``Omega0`` [rad/s], ``e_static``,
        ``e_dynamic`` [µm]; ``torus_frequencies = ("Omega0", "Omega1")``.
    midpoint_row : (r,) the coupler-midpoint deflection transverse to the coupler at θ0 [m] per
        unit η (:func:`motorlink.analysis.magnetic_response._midpoint_row` times φ).
    dof_rows : (n, r) φ of the retained modes (global displacement per unit η).
    lines : the magnetic forcing lines (a, n) at a ω0 + n Ω1.
    coefficients : the :class:`~motorlink.analysis.design_modal.ModalCoefficients` used.
    polynomial_check : relative misfit of the eccentricity polynomial at a check eccentricity
        (NaN without eccentricity).
    """

    design: Any
    modes: tuple[int, ...]
    angle: float
    problem: PeriodicProblem
    midpoint_row: np.ndarray
    dof_rows: np.ndarray
    lines: tuple[tuple[int, int], ...]
    coefficients: Any
    polynomial_check: float
    self_excitation: bool = True

    def nominal(self) -> dict[str, float]:
        """The design's own parameter values."""
        return dict(self.problem.params)


def _line_matrix(mf, lines: Sequence[tuple[int, int]]) -> tuple[np.ndarray, np.ndarray]:
    """(L, 2) force and (L,) torque of MagneticForcing ``mf`` on the line set ``lines`` (0 if absent)."""
    pos = {ln: i for i, ln in enumerate(mf.lines)} if mf is not None else {}
    F = np.zeros((len(lines), 2), complex)
    T = np.zeros(len(lines), complex)
    for j, ln in enumerate(lines):
        if ln in pos:
            F[j], T[j] = mf.force[pos[ln]], mf.torque[pos[ln]]
    return F, T


def _eccentric(design: Any, es: float, ed: float, unbalance: float) -> Any:
    m = design.motor
    return design.with_(motor=replace(m, eccentricity=replace(m.eccentricity, static=es, dynamic=ed),
                                      unbalance=unbalance))


def _magnetic_polynomial(system: Any, ms: Any, modes: np.ndarray, angle: float):
    """Lines, the monomial exponents ((i, j), ...) and the modal coefficients G_ij (per monomial
    (L, r), e in µm) of the eccentricity forcing, the unbalance part G_u, and the check misfit."""
    d = system.design
    m = d.motor
    q = int(d.options.eccentricity_order)
    em = system.element_models
    iu = list(system.dofmap.motor[:2])
    phi = ms.phi[:, modes]
    psi = (np.zeros(len(modes)) if ms.rotor_participation is None
           else np.asarray(ms.rotor_participation)[modes])

    def project(F: np.ndarray, T: np.ndarray) -> np.ndarray:
        return F @ phi[iu, :] + T[:, None] * psi[None, :]

    monos = [(i, j) for i in range(q + 1) for j in range(q + 1 - i)]
    e_ref = 0.2 * m.air_gap / max(q, 1)
    samples = [(i * e_ref, j * e_ref) for i, j in monos]  # unisolvent for the degree-q monomials
    forcings = [magnetic_forcing(_eccentric(d, es, ed, 0.0), em, theta0=angle) for es, ed in samples]
    unb = (magnetic_forcing(_eccentric(d, 0.0, 0.0, m.unbalance), em, theta0=angle) if m.unbalance else None)
    nominal = magnetic_forcing(d, em, theta0=angle)
    lines = sorted({ln for f in forcings + [unb, nominal] if f is not None for ln in f.lines},
                   key=lambda ln: (ln[0] * nominal.omega0 + ln[1] * nominal.crank_speed))
    if any(a % 2 for a, _ in lines):
        odd = [ln for ln in lines if ln[0] % 2]
        raise DesignError(f"design {d.name!r}: magnetic lines {odd} at odd multiples of omega0 = Omega0/2 (pole "
                          "pairs / MMF harmonic); the design torus is built on Omega0 and needs even multiples")
    V = np.array([[(es / _UM) ** i * (ed / _UM) ** j for i, j in monos] for es, ed in samples])
    Y = np.stack([project(*_line_matrix(f, lines)) for f in forcings])  # (S, L, r)
    G = np.linalg.solve(V, Y.reshape(len(samples), -1)).reshape(Y.shape)  # G[0]: the e-independent part
    Gu = (project(*_line_matrix(unb, lines)) - Y[0]) if unb is not None else np.zeros_like(Y[0])
    e = m.eccentricity
    check = float("nan")
    if e.any:
        es, ed = e.static / _UM, e.dynamic / _UM
        fit = sum(G[k] * es**i * ed**j for k, (i, j) in enumerate(monos)) + Gu
        want = project(*_line_matrix(nominal, lines))
        scale = max(np.abs(want).max(), 1e-300)
        # the design's own projection (ModalSystem.magnetic_F0D) must be what we reproduce
        own = np.zeros_like(want)
        pos = {ln: i for i, ln in enumerate(ms.magnetic_lines)}
        for jl, ln in enumerate(lines):
            if ln in pos:
                own[jl] = np.asarray(ms.magnetic_F0D)[pos[ln]][modes]
        if np.abs(own - want).max() > 1e-9 * scale:
            raise DesignError("design torus: the projection of the magnetic lines on the coupled modes does not "
                              "reproduce ModalSystem.magnetic_F0D (model change?)")
        check = float(np.abs(fit - want).max() / scale)
        if check > 1e-7:
            raise DesignError(f"design torus: the magnetic lines are not a polynomial of degree {q} in the "
                              f"eccentricity (misfit {check:.2e}); cannot continue in an eccentricity")
    return tuple(lines), tuple(monos), G, Gu, check


def design_torus_problem(design: Any, *, modes: Sequence[int] | None = None, angle: float = 0.0,
                         epsilon_terms: Sequence[str] = EPSILON_TERMS, forcing: str = "speed_squared",
                         self_excitation: bool = True) -> DesignTorusProblem:
    """The 2-torus problem of ``design``'s Eq. (36) with its magnetic lines (module docstring).

    Parameters
    ----------
    design : Design, preset name or path (with the motor; eccentricity or unbalance give the
        Ω0 lines, else only K012/K013 carry Ω0).
    modes : 1-based coupled modes kept (default the 3 lowest).
    angle : frozen crank angle θ0 [rad] of the modal model (as ``simulate --model modal``).
    epsilon_terms : the ε-groups of Eq. (36) (default all).
    forcing : ``"speed_squared"`` (F0Dk ∝ Ω1², the inertia force) or ``"fixed"``.
    self_excitation : keep the F0Dk forcing at kΩ1 (default). ``False`` leaves the torus of the
        magnetic lines alone (a few harmonics suffice; exact superposition only for the linear part).
    """
    from ..model import build_system

    if forcing not in ("speed_squared", "fixed"):
        raise DesignError(f"forcing = {forcing!r}: must be 'speed_squared' or 'fixed'")
    system = build_system(design)
    d = system.design
    if not system.include_motor:
        raise DesignError(f"design {d.name!r}: the torus in Omega0 and Omega1 needs the motor (include_motor = true)")
    n_all = system.dofmap.n_independent
    mods = tuple(range(1, min(3, n_all) + 1)) if modes is None else tuple(int(m) for m in modes)
    if not mods or any(not 1 <= m <= n_all for m in mods) or len(set(mods)) != len(mods):
        raise DesignError(f"modes = {modes!r}: must be distinct mode numbers in [1, {n_all}]")
    ms = system.modal(n_all, angle=angle)
    co = modal_coefficients(ms, mods)
    ix = np.array(mods) - 1
    has_mag = d.motor.air_gap_path
    if has_mag:
        lines, monos, G, Gu, check = _magnetic_polynomial(system, ms, ix, angle)
    else:
        lines, monos, G, Gu, check = (), (), np.zeros((0, 0, co.count)), np.zeros((0, co.count)), float("nan")
    if not (has_mag or np.any(co.K01[1:] != 0)):
        raise DesignError(f"design {d.name!r}: no Omega0 term reaches the retained modes, the magnetic path is off "
                          "(no eccentricity, no unbalance, K012 = K013 = 0): the response is periodic in Omega1; "
                          "use `frc DESIGN --case`",
                          hint="set [motor.eccentricity] static/dynamic and [motor.shaft] model = \"flexible\"")
    r = co.count
    W1n = float(co.crank_speed)
    th = ca.SX.sym("theta", 2)  # (Ω0 t, Ω1 t)
    x = ca.SX.sym("x", 2 * r)
    p = ca.SX.sym("p", 4)  # Omega1, Omega0, e_static [um], e_dynamic [um]
    eta, deta = STATE_SCALE * x[:r], STATE_SCALE * x[r:]
    hyper = ca.vertcat(th[1], th[0])  # modal_rhs's p = [Ω1, Ω0] at t = 1
    zero = ca.DM.zeros(r)
    unforced = replace(co, F0D=np.zeros_like(co.F0D), magnetic_lines=(), magnetic_F0D=None)
    acc = modal_rhs(unforced, epsilon_terms=epsilon_terms, forcing="fixed")(1.0, eta, deta, hyper)
    scale1 = (p[0] / W1n) ** 2
    if self_excitation and np.any(co.F0D != 0):
        fd = modal_rhs(replace(co, magnetic_lines=(), magnetic_F0D=None), epsilon_terms=epsilon_terms,
                       forcing="fixed")(1.0, zero, zero, hyper)
        acc += fd * (scale1 / float(co.force_scale) if forcing == "speed_squared" else 1.0)

    def lines_force(Fl: np.ndarray):
        return modal_rhs(replace(unforced, magnetic_lines=lines, magnetic_F0D=Fl), epsilon_terms=epsilon_terms,
                         forcing="fixed")(1.0, zero, zero, hyper)

    for k, (i, j) in enumerate(monos):
        if np.any(G[k] != 0):
            acc += lines_force(G[k]) * p[2] ** i * p[3] ** j
    if np.any(Gu != 0):
        acc += lines_force(Gu) * scale1
    xdot = ca.vertcat(x[r:], acc / STATE_SCALE)
    trhs = ca.Function("torus_rhs", [th, x, p], [xdot], ["theta", "x", "p"], ["xdot"])
    t = ca.SX.sym("t")
    rhs = ca.Function("rhs", [t, x, p], [trhs(ca.vertcat(p[1] * t, p[0] * t), x, p)], ["t", "x", "p"], ["xdot"])
    v = ca.SX.sym("v", 2 * r)
    unf = ca.Function("unfolding", [v], [ca.vertcat(ca.SX.zeros(r), v[r:])], ["x"], ["g"])
    names = tuple(f"eta{m}" for m in mods)
    e = d.motor.eccentricity
    params = {"Omega1": W1n, "Omega0": float(co.magnetic_frequency), "e_static": e.static / _UM,
              "e_dynamic": e.dynamic / _UM}
    problem = PeriodicProblem(rhs, 2 * r, tuple(params), params, "Omega0", 1,
                              names + tuple(n + "_dot" for n in names), unf, r,
                              f"Eq. (36) torus of {d.name} (states eta/{STATE_SCALE:g})", trhs, ("Omega0", "Omega1"))
    row = _midpoint_row(system, angle) @ ms.phi[:, ix]
    return DesignTorusProblem(d, mods, float(angle), problem, row, ms.phi[:, ix], tuple(lines), co, check,
                              bool(self_excitation))


# ----------------------------------------------------------------- branch
@dataclass(frozen=True, eq=False)
class DesignTorusBranch:
    """A continued design torus with its lines at the coupler midpoint.

    Attributes
    ----------
    design_name : the design.   parameter : ``Omega1``, ``Omega0``, ``e_static`` or ``e_dynamic``.
    values : (npts,) the parameter in its display unit (:data:`TORUS_PARAMETERS`: Hz or µm).
    unit : that unit.   modes, angle : the modal model.
    branch : the generic :class:`~motorlink.numeric.qp_results.QuasiPeriodicBranch` (states
        η/STATE_SCALE, parameters in rad/s and µm).
    labels : (nk,) line labels ``Omega0 - Omega1`` …   frequencies_hz : (npts, nk) line frequencies.
    midpoint_m : (npts, nk) amplitude of each line of the coupler-midpoint deflection transverse to
        the coupler at θ0 [m] (the frozen projection of :mod:`motorlink.analysis.magnetic_response`).
    """

    design_name: str
    parameter: str
    values: np.ndarray
    unit: str
    modes: tuple[int, ...]
    angle: float
    branch: QuasiPeriodicBranch
    labels: tuple[str, ...]
    frequencies_hz: np.ndarray
    midpoint_m: np.ndarray

    def __len__(self) -> int:
        return len(self.values)

    @property
    def stable(self) -> np.ndarray:
        """Stability of each point of the branch (Hill exponents; see :class:`QuasiPeriodicBranch`)."""
        return self.branch.stable

    @property
    def status(self) -> str:
        """Status of the torus continuation."""
        return self.branch.status

    def line(self, label: str) -> np.ndarray:
        """Midpoint amplitude [m] of one line along the branch (``"Omega0"``, ``"Omega0 - Omega1"``)."""
        if label in self.labels:
            return self.midpoint_m[:, self.labels.index(label)]
        i = self.branch._line_index(label)  # also (k0, k1) and other spellings, with the truncation error
        return self.midpoint_m[:, i]

    def omega0_lines(self, i: int = -1, *, count: int = 6) -> list[tuple[str, float, float]]:
        """The largest Ω0-family lines at point ``i``: (label, frequency Hz, amplitude m)."""
        rows = [(lb, float(self.frequencies_hz[i, k]), float(self.midpoint_m[i, k]))
                for k, lb in enumerate(self.labels) if "Omega0" in lb]
        return sorted(rows, key=lambda r_: -r_[2])[:count]

    def summary(self) -> str:
        """Points, range, error estimate, Hill stability and the largest lines, as text."""
        b = self.branch
        err = float(np.max(b.error_estimate)) if len(b) else float("nan")
        lo, hi = (float(self.values.min()), float(self.values.max())) if len(self) else (math.nan, math.nan)
        if b.exponents is None:
            hill = "Hill stability not computed"
        else:
            td = float(np.max(b.trace_defect)) if b.trace_defect is not None else float("nan")
            hill = (f"Hill stability: {int(np.sum(~b.stable))} unstable points, largest Re(exponent) "
                    f"{float(np.max(b.max_real_exponent())):.4g} 1/s (trace defect {td:.1e})")
        rows = [f"Quasi-periodic torus (Omega0, Omega1) of {self.design_name!r}: {self.parameter} "
                f"{lo:.6g}..{hi:.6g} {self.unit}, {len(self)} points, status {b.status} ({b.message})",
                f"  modal model: coupled modes {list(self.modes)} frozen at crank angle "
                f"{math.degrees(self.angle):.4g} deg; 2-D harmonic balance H = {b.harmonics}, error estimate {err:.2e}",
                f"  {hill}",
                "  largest Omega0-family lines at the coupler midpoint (last point):"]
        rows += [f"    {lb:<22} {f:9.3f} Hz  {a * 1e6:10.4g} um" for lb, f, a in self.omega0_lines()]
        j1 = [k for k, lb in enumerate(self.labels) if "Omega0" not in lb and lb != "0"]
        if j1:
            k = max(j1, key=lambda kk: self.midpoint_m[-1, kk])
            rows.append(f"  largest Omega1 line: {self.labels[k]} {self.midpoint_m[-1, k] * 1e3:.4g} mm")
        rows += ["  " + str(sp_) for sp_ in b.special_points]
        return "\n".join(rows)

    __str__ = summary

    def to_frame(self) -> Any:
        """One row per point: the parameter, stability, error estimate and every line [um]."""
        import pandas as pd

        df = pd.DataFrame({f"{self.parameter}_{self.unit}": self.values, "stable": self.branch.stable,
                           "error_estimate": self.branch.error_estimate})
        for k, lb in enumerate(self.labels):
            df[f"{lb} [um]"] = self.midpoint_m[:, k] * 1e6
        return df

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the midpoint lines plus the generic branch (``branch``)."""
        return {
            "type": "DesignTorusBranch", "design": self.design_name, "parameter": self.parameter,
            "unit": self.unit, "values": self.values.tolist(), "modes": list(self.modes),
            "angle_rad": self.angle, "status": self.branch.status, "message": self.branch.message,
            "stable": self.branch.stable.tolist(),
            "error_estimate": float(np.max(self.branch.error_estimate)) if len(self) else None,
            "node": "coupler_mid (transverse to the coupler at the frozen angle)",
            "lines": [{"label": lb, "frequency_hz": self.frequencies_hz[:, k].tolist(),
                       "amplitude_um": (self.midpoint_m[:, k] * 1e6).tolist()} for k, lb in enumerate(self.labels)],
            "special_points": [{"kind": s.kind, "index": s.index, "mechanism": s.mechanism,
                                "value": float(self.values[s.index])} for s in self.branch.special_points],
            "branch": self.branch.to_dict(),
        }

    def to_json(self, **kw) -> str:
        """The branch as JSON text (:meth:`to_dict`; keyword arguments go to ``json.dumps``)."""
        return json.dumps(self.to_dict(), default=float, **kw)

    def plot(self, path: str | Path | None = None, *, ax: Any = None, lines: Sequence[str] | None = None) -> Any:
        """Midpoint line amplitudes [um] along the parameter (stable solid, unstable dashed),
        drawn by :func:`motorlink.reports.plotting.torus.plot_design_torus`; returns the figure."""
        from ..reports.plotting.torus import plot_design_torus

        return plot_design_torus(self, path, ax=ax, lines=lines)


def _to_internal(parameter: str, value: float) -> float:
    return 2 * math.pi * value if TORUS_PARAMETERS[parameter] == "Hz" else value


def design_torus_branch(design: Any, parameter: str, value_range: tuple[float, float], *,
                        modes: Sequence[int] | None = None, angle: float = 0.0, harmonics: int | None = None,
                        stability: bool = True, stability_harmonics: int | None = 4,
                        options: TorusContinuationOptions | None = None, problem: DesignTorusProblem | None = None,
                        epsilon_terms: Sequence[str] = EPSILON_TERMS, self_excitation: bool = True
                        ) -> DesignTorusBranch:
    """Continue the design torus in ``parameter`` over ``value_range`` (Hz for ``Omega1``/``Omega0``,
    µm for ``e_static``/``e_dynamic``) with Hill stability on a ``stability_harmonics`` basis.

    The coefficients of Eq. (36) are those of the design at its nominal speeds (frozen coupled
    modes; F0Dk ∝ Ω1²; magnetic lines exact in the eccentricities; unbalance ∝ Ω1²).
    ``harmonics`` defaults to :func:`default_harmonics` of the design's Fourier terms (3 without
    the self-excitation). ``problem`` reuses a :func:`design_torus_problem` (then ``modes``,
    ``angle``, ``epsilon_terms``, ``self_excitation`` are its own).
    """
    if parameter not in TORUS_PARAMETERS:
        raise DesignError(f"parameter = {parameter!r}: must be one of {list(TORUS_PARAMETERS)} "
                          "(Omega1, Omega0 in Hz; e_static, e_dynamic in um)")
    if value_range is None or len(value_range) != 2 or not all(np.isfinite(v) for v in value_range) \
            or value_range[0] == value_range[1]:
        raise DesignError(f"range = {value_range!r}: need A:B with finite A != B")
    lo, hi = sorted(map(float, value_range))
    tp = problem if problem is not None else design_torus_problem(design, modes=modes, angle=angle,
                                                                  epsilon_terms=epsilon_terms,
                                                                  self_excitation=self_excitation)
    d = tp.design
    if TORUS_PARAMETERS[parameter] == "Hz" and lo <= 0:
        raise DesignError(f"--range {lo:g}:{hi:g} Hz for {parameter}: must be > 0")
    if parameter.startswith("e_"):
        gap = d.motor.air_gap / _UM
        other = tp.problem.params["e_dynamic" if parameter == "e_static" else "e_static"]
        if lo < 0 or hi + other >= gap:
            raise DesignError(f"--range {lo:g}:{hi:g} um for {parameter}: must lie in [0, {gap - other:.4g}) um "
                              f"(static + dynamic below the air gap {gap:.4g} um)")
    if harmonics is None:
        harmonics = default_harmonics(d.options.fourier_terms) if tp.self_excitation else 3
    H = harmonics
    sh = None if stability_harmonics is None else min(int(stability_harmonics), int(H))
    a, b = (_to_internal(parameter, v) for v in value_range)
    span = abs(b - a)  # arclength steps relative to the range (the states are O(1) in mm·√kg)
    o = options or TorusContinuationOptions(harmonics=int(H), stability=stability, stability_harmonics=sh,
                                            step=span / 20, max_step=span / 6, min_step=span * 1e-7)
    br = continue_torus(tp.problem, parameter, (a, b), options=o)
    return _design_branch(tp, br, parameter)


def _design_branch(tp: DesignTorusProblem, br: QuasiPeriodicBranch, parameter: str) -> DesignTorusBranch:
    r = len(tp.modes)
    coef = br.coefficients[:, :, :r] * STATE_SCALE  # (npts, K, r) η coefficients
    y = coef @ tp.midpoint_row  # (npts, K)
    amp = np.concatenate([np.abs(y[:, :1]), np.hypot(y[:, 1::2], y[:, 2::2])], axis=1)
    W = br.frequencies  # (npts, 2) rad/s (Ω0, Ω1)
    f = np.abs(W @ br.indices.T) / (2 * math.pi)
    labels = tuple(combination_label(tuple(int(v) for v in k), ("Omega0", "Omega1"), frequency=float(k @ W[0]))
                   for k in br.indices)
    vals = br.parameter / (2 * math.pi) if TORUS_PARAMETERS[parameter] == "Hz" else br.parameter.copy()
    return DesignTorusBranch(tp.design.name, parameter, vals, TORUS_PARAMETERS[parameter], tp.modes, tp.angle, br,
                             labels, f, amp)
