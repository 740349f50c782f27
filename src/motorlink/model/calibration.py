"""Calibration of unknown design parameters to measured natural frequencies.

The paper's published frequencies cannot be reproduced from its printed data (NOTES.md
item 17); a user with measured frequencies fits what is unknown: the fibre volume
fraction, an effective modulus factor, the bending side of the section (NOTES item 10),
the pin masses and the crank-root torsional stiffness (NOTES item 11).

Least squares (``scipy.optimize.least_squares``) on the relative frequency errors, with
the exact Jacobian from eigenvalue sensitivities dλ_r = φ_rᵀ(dK − λ_r dM)φ_r
(mass-normalized φ_r) where dK, dM come from CasADi differentiation of the assembled
Function (the micromechanics chain dE/dV_f is a central difference of
:func:`motorlink.materials.effective_material`, the one non-CasADi link). The
discrete bending side is fitted by trying both sides. Identifiability: the rank,
singular values and condition number of the scaled sensitivity matrix and the
parameter correlation matrix.

Hands a calibrated :class:`~motorlink.design.specs.Design` back to the user (and to
``motorlink.design.save_design``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from ..errors import ConvergenceError, DesignError
from ..materials import effective_material
from .assembly import PARAMETER_NAMES
from .modal import generalized_modes
from .rotor import CoupledOperator, coupled_modes, rotor_kinematic_vector
from .system import MotorLinkageSystem, load_any_design

if TYPE_CHECKING:
    import pandas as pd
    from numpy.typing import ArrayLike

    from ..design.specs import BraidedComposite, Design, LinkSpec
    from ..symbolic.models import ElementModels


__all__ = ["CALIBRATION_PARAMETERS", "CalibrationResult", "calibrate", "scale_moduli"]

#: Parameters :func:`calibrate` can fit.
CALIBRATION_PARAMETERS = ("fibre_volume_fraction", "modulus_factor", "bending_side", "pin_mass",
                          "crank_root_stiffness")

_P = {n: i for i, n in enumerate(PARAMETER_NAMES)}
_LINKS = ("crank", "coupler", "rocker")


def scale_moduli(material: BraidedComposite, factor: float) -> BraidedComposite:
    """A braided composite whose fibre and matrix moduli are all multiplied by ``factor``.

    The micromechanics rules are homogeneous of degree one in the moduli (Poisson
    ratios unchanged), so the effective E_x scales by exactly ``factor``: this is how a
    fitted modulus factor is written into a Design.
    """
    f = material.fibre
    fib = replace(f, longitudinal_modulus=f.longitudinal_modulus * factor, transverse_modulus=f.transverse_modulus * factor,
                  shear_modulus_12=f.shear_modulus_12 * factor, shear_modulus_23=f.shear_modulus_23 * factor)
    mat = replace(material.matrix, shear_modulus=material.matrix.shear_modulus * factor)
    return replace(material, fibre=fib, matrix=mat)


@dataclass(frozen=True)
class CalibrationResult:
    """Outcome of :func:`calibrate`.

    Attributes
    ----------
    design : the calibrated design.   initial_design : the design it started from.
    free : the fitted parameter names.   values, initial : fitted / starting values.
    target_hz, fitted_hz, initial_hz : frequencies [Hz] of the matched modes.
    modes : the matched mode numbers (1-based).   angle : crank angle [rad].
    residuals : relative errors (fitted − target)/target.
    jacobian : d(relative frequency)/d(relative parameter), (m × k).
    singular_values, rank, condition : identifiability of the fitted parameters.
    correlation : parameter correlation matrix (k × k) from (JᵀJ)⁺.
    side_costs : least-squares cost for each bending side tried.
    success, message, nfev : the optimiser's report.
    """

    design: Design
    initial_design: Design
    free: tuple[str, ...]
    values: dict[str, Any]
    initial: dict[str, Any]
    target_hz: np.ndarray
    fitted_hz: np.ndarray
    initial_hz: np.ndarray
    modes: tuple[int, ...]
    angle: float
    residuals: np.ndarray
    jacobian: np.ndarray
    singular_values: np.ndarray
    rank: int
    condition: float
    correlation: np.ndarray
    side_costs: dict[str, float] = field(default_factory=dict)
    success: bool = True
    message: str = ""
    nfev: int = 0

    @property
    def identifiable(self) -> bool:
        """Full column rank, condition number < 1e3 (relative parameters) and every
        parameter correlation |ρ_ij| < 0.99."""
        cont = [p for p in self.free if p != "bending_side"]
        off = self.correlation - np.diag(np.diag(self.correlation)) if self.correlation.size else np.zeros(1)
        return self.rank == len(cont) and self.condition < 1e3 and float(np.abs(off).max(initial=0.0)) < 0.99

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary of the fit and its identifiability."""
        return {
            "design": self.design.name,
            "free": list(self.free),
            "values": {k: (v if isinstance(v, str) else float(v)) for k, v in self.values.items()},
            "initial": {k: (v if isinstance(v, str) else float(v)) for k, v in self.initial.items()},
            "modes": list(self.modes),
            "crank_angle_deg": math.degrees(self.angle),
            "target_hz": self.target_hz.tolist(),
            "fitted_hz": self.fitted_hz.tolist(),
            "initial_hz": self.initial_hz.tolist(),
            "relative_residuals": self.residuals.tolist(),
            "singular_values": self.singular_values.tolist(),
            "rank": int(self.rank),
            "condition": float(self.condition),
            "correlation": self.correlation.tolist(),
            "side_costs": self.side_costs,
            "identifiable": self.identifiable,
            "success": bool(self.success),
            "message": self.message,
        }

    def to_frame(self) -> pd.DataFrame:
        """One row per matched mode: target, initial, fitted, relative residual."""
        import pandas as pd

        return pd.DataFrame({"mode": list(self.modes), "target_hz": self.target_hz, "initial_hz": self.initial_hz,
                             "fitted_hz": self.fitted_hz, "relative_residual": self.residuals})

    def summary(self) -> str:
        """Readable report: parameters, frequencies, residuals, identifiability."""
        lines = [f"Calibration of {self.initial_design.name!r} at crank angle {math.degrees(self.angle):.1f} deg: "
                 f"{'converged' if self.success else 'NOT converged'} ({self.message}; {self.nfev} evaluations)"]
        for k in self.free:
            v0, v = self.initial[k], self.values[k]
            fmt = (lambda x: x) if isinstance(v, str) else (lambda x: f"{x:.6g}")
            lines.append(f"  {k:<24} {fmt(v0):>12} -> {fmt(v):>12}")
        lines.append(f"  {'mode':>4} {'target':>10} {'initial':>10} {'fitted':>10} {'rel. res.':>10}")
        for m, t, i, f, r in zip(self.modes, self.target_hz, self.initial_hz, self.fitted_hz, self.residuals):
            lines.append(f"  {m:>4} {t:10.3f} {i:10.3f} {f:10.3f} {r:10.2e}")
        lines.append(f"  identifiability: rank {self.rank} of {len([p for p in self.free if p != 'bending_side'])}, "
                     f"condition {self.condition:.3g}, singular values {np.array2string(self.singular_values, precision=3)}")
        if self.correlation.size > 1:
            lines.append("  correlation: " + np.array2string(self.correlation, precision=3).replace("\n", "\n               "))
        if self.side_costs:
            lines.append("  bending side costs: " + ", ".join(f"{k} {v:.3g}" for k, v in self.side_costs.items()))
        return "\n".join(lines)

    __str__ = summary

    def plot(self, path: str | Path | None = None, *, ax: Any = None) -> Any:
        """Target, initial and fitted frequencies per mode (bar chart), drawn by
        :func:`motorlink.reports.plotting.calibration.plot_calibration`; returns the figure."""
        from ..reports.plotting.calibration import plot_calibration

        return plot_calibration(self, path, ax=ax)


class _Problem:
    """Frequencies and their exact sensitivities as functions of the free parameters."""

    def __init__(self, design: Design, free: tuple[str, ...], side: str, modes: tuple[int, ...], angle: float,
                 include_motor: bool | None, element_models: ElementModels | None) -> None:
        import casadi as ca

        self.effective_material = effective_material
        self.design = design
        self.free = free
        self.side = side
        self.modes = modes
        self.angle = angle
        lk = design.linkage
        if "crank_root_stiffness" in free and not (lk.crank_root == "spring" and math.isfinite(lk.crank_root_stiffness)):
            k0 = 100.0 * MotorLinkageSystem(design, include_motor=include_motor, element_models=element_models
                                            ).properties["crank"].EI / lk.crank.length
            lk = replace(lk, crank_root="spring", crank_root_stiffness=k0)
            design = design.with_(linkage=lk)
        self.start_design = design
        self.system = MotorLinkageSystem(design, include_motor=include_motor, element_models=element_models)
        th = ca.SX.sym("th")
        p = ca.SX.sym("p", len(PARAMETER_NAMES))
        Mq, Kq = self.system.assembly.MKq(th, p)
        self.n = Mq.shape[0]
        self.dMK = ca.Function("dMK", [th, p], [ca.jacobian(ca.vec(Mq), p), ca.jacobian(ca.vec(Kq), p)])
        self.rotor = None
        if self.system.include_motor:  # the coupled modes (model/rotor.py): m(p), J(p) and their derivatives
            sysm = self.system
            MU, _ = sysm.assembly.MK(th, p)
            Ue = ca.DM(rotor_kinematic_vector(sysm.kinematic_coefficients(angle)[1][0], sysm.dofmap))
            mq = ca.DM(sysm.T).T @ (MU @ Ue + ca.DM(sysm._shaft_b))
            J = sysm.coupling.J0 + ca.dot(Ue, MU @ Ue)
            self.rotor = ca.Function("mJ", [th, p], [mq, J, ca.jacobian(mq, p), ca.jacobian(J, p)])
        self._mat_cache: dict[tuple[int, float], tuple[float, float]] = {}

    # parameter vector x (continuous free parameters, natural units; stiffness as log)
    @property
    def continuous(self) -> tuple[str, ...]:
        """The free parameters other than the discrete bending side."""
        return tuple(f for f in self.free if f != "bending_side")

    def initial_x(self) -> np.ndarray:
        """Starting point x0 (natural units; ln k for the crank-root stiffness)."""
        lk = self.start_design.linkage
        vals = {"fibre_volume_fraction": lk.crank.material.fibre_volume_fraction, "modulus_factor": 1.0,
                "pin_mass": lk.pin_mass, "crank_root_stiffness": math.log(lk.crank_root_stiffness)}
        return np.array([vals[f] for f in self.continuous], float)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Physical bounds of x."""
        lo = {"fibre_volume_fraction": 0.05, "modulus_factor": 1e-3, "pin_mass": 0.0, "crank_root_stiffness": -20.0}
        hi = {"fibre_volume_fraction": 0.85, "modulus_factor": 1e3, "pin_mass": 100.0, "crank_root_stiffness": 60.0}
        return np.array([lo[f] for f in self.continuous]), np.array([hi[f] for f in self.continuous])

    def values(self, x: np.ndarray) -> dict[str, float]:
        """x as a name → value dictionary in natural units."""
        v = dict(zip(self.continuous, x.tolist()))
        if "crank_root_stiffness" in v:
            v["crank_root_stiffness"] = math.exp(v["crank_root_stiffness"])
        return v

    def _link_EM(self, link: LinkSpec, vf: float | None) -> tuple[float, float]:
        mat = link.material if vf is None else replace(link.material, fibre_volume_fraction=vf)
        key = (id(link), -1.0 if vf is None else vf)
        if key not in self._mat_cache:
            em = self.effective_material(mat)
            self._mat_cache[key] = (float(em.axial_modulus), float(em.density))
        return self._mat_cache[key]

    def p_and_dp(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The assembly parameter vector p(x) and dp/dx (len(p) × len(x))."""
        v = dict(zip(self.continuous, x.tolist()))
        lk = self.start_design.linkage
        vf = v.get("fibre_volume_fraction")
        fac = v.get("modulus_factor", 1.0)
        p = self.system.p.copy()
        dp = np.zeros((p.size, x.size))
        col = {f: j for j, f in enumerate(self.continuous)}
        for name in _LINKS:
            link = getattr(lk, name)
            I = link.second_moment if self.side == link.bending_side else (
                replace(link, bending_side=self.side).second_moment)
            E, rho = self._link_EM(link, vf)
            A = link.area
            p[_P[f"{name}.mass_per_length"]] = rho * A
            p[_P[f"{name}.EA"]] = fac * E * A
            p[_P[f"{name}.EI"]] = fac * E * I
            if "modulus_factor" in col:
                j = col["modulus_factor"]
                dp[_P[f"{name}.EA"], j] = E * A
                dp[_P[f"{name}.EI"], j] = E * I
            if vf is not None:
                j = col["fibre_volume_fraction"]
                h = 1e-6
                Ep, _ = self._link_EM(link, vf + h)
                Em, _ = self._link_EM(link, vf - h)
                dE = (Ep - Em) / (2 * h)
                m = link.material
                dp[_P[f"{name}.mass_per_length"], j] = (m.fibre.density - m.matrix.density) * A
                dp[_P[f"{name}.EA"], j] = fac * dE * A
                dp[_P[f"{name}.EI"], j] = fac * dE * I
        if "pin_mass" in col:
            p[_P["pin_mass"]] = v["pin_mass"]
            dp[_P["pin_mass"], col["pin_mass"]] = 1.0
        if "crank_root_stiffness" in col:
            k = math.exp(v["crank_root_stiffness"])
            p[_P["crank_root_stiffness"]] = k
            dp[_P["crank_root_stiffness"], col["crank_root_stiffness"]] = k
        return p, dp

    def frequencies(self, x: np.ndarray, jac: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
        """Matched frequencies [Hz] and, with ``jac``, df/dx from dλ = φᵀ(dK − λ dM)φ."""

        p, dp = self.p_and_dp(x)
        Mq, Kq = self.system.assembly.evaluate(self.angle, p)
        psi = None
        if self.rotor is not None:  # coupled rotor–linkage modes, ψ = (φ, ψ_θ) normalised in [[M, m], [mᵀ, J]]

            mq, J, dmq, dJ = (np.array(a) for a in self.rotor(self.angle, p))
            mq, J = mq.ravel(), float(np.ravel(J)[0])
            w, phi, psi = coupled_modes(CoupledOperator(Mq, Kq, mq, np.asarray(J), self.system.coupling.J0, 0.0))
        else:
            w, phi = generalized_modes(Mq, Kq)
        idx = np.array(self.modes) - 1
        f = w[idx] / (2 * math.pi)
        if not jac:
            return f, None
        dM, dK = (np.array(a) for a in self.dMK(self.angle, p))
        n = self.n
        # CasADi vec is column-major: reshape each column back with order="F"
        dMp = dM.T.reshape(-1, n, n).transpose(0, 2, 1)
        dKp = dK.T.reshape(-1, n, n).transpose(0, 2, 1)
        lam = w[idx] ** 2
        ph = phi[:, idx]
        dmass = np.einsum("ir,kij,jr->rk", ph, dMp, ph)
        if psi is not None:  # dλ = ψᵀ(dK_c − λ dM_c)ψ with dM_c = [[dM, dm], [dmᵀ, dJ]]
            ps = psi[idx]
            dmass = dmass + 2 * ps[:, None] * (ph.T @ dmq) + (ps**2)[:, None] * np.asarray(dJ).reshape(1, -1)
        dlam_dp = np.einsum("ir,kij,jr->rk", ph, dKp, ph) - lam[:, None] * dmass
        df_dp = dlam_dp / (4 * math.pi * np.sqrt(lam))[:, None]
        return f, df_dp @ dp

    def design_for(self, x: np.ndarray) -> Design:
        """The Design with the parameters x written into its fields."""
        v = self.values(x)
        lk = self.start_design.linkage
        links = {}
        for name in _LINKS:
            link = getattr(lk, name)
            mat = link.material
            if "fibre_volume_fraction" in v:
                mat = replace(mat, fibre_volume_fraction=v["fibre_volume_fraction"])
            if "modulus_factor" in v:
                mat = scale_moduli(mat, v["modulus_factor"])
            links[name] = replace(link, material=mat, bending_side=self.side)
        lk2 = replace(lk, **links)
        if "pin_mass" in v:
            lk2 = replace(lk2, pin_mass=v["pin_mass"])
        if "crank_root_stiffness" in v:
            lk2 = replace(lk2, crank_root="spring", crank_root_stiffness=v["crank_root_stiffness"])
        desc = (self.design.description + " | " if self.design.description else "") + "calibrated: " + ", ".join(
            f"{k} = {val:.6g}" for k, val in v.items()) + (f", bending_side = {self.side}" if "bending_side" in
                                                              self.free else "")
        return self.design.with_(linkage=lk2, description=desc)


def _parse_targets(target_hz: ArrayLike | str) -> np.ndarray:
    if isinstance(target_hz, str):
        try:
            target_hz = [float(x) for x in target_hz.replace(" ", "").split(",") if x]
        except ValueError:
            raise DesignError(f"target_hz = {target_hz!r}: must be comma-separated frequencies in Hz") from None
    t = np.atleast_1d(np.asarray(target_hz, float))
    if t.size == 0 or not np.all(np.isfinite(t)) or np.any(t <= 0):
        raise DesignError(f"target_hz = {t.tolist()!r}: must be one or more finite frequencies > 0 Hz")
    return t


def _fit(prob: _Problem, x0: np.ndarray, target: np.ndarray, max_nfev: int) -> tuple[np.ndarray, bool, str, int]:
    """Least squares on the relative residuals f/target − 1 with the exact Jacobian, within the
    bounds; returns ``(x, success, message, evaluations)``."""
    # scipy.optimize costs ~0.3 s to import: only for a fit
    from scipy.optimize import least_squares

    lo, hi = prob.bounds()
    sol = least_squares(lambda x: prob.frequencies(x)[0] / target - 1.0, x0,
                        jac=lambda x: prob.frequencies(x, jac=True)[1] / target[:, None], bounds=(lo, hi),
                        x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=max_nfev)
    return sol.x, bool(sol.success), str(sol.message), int(sol.nfev)


def _identifiability(prob: _Problem, x: np.ndarray, J: np.ndarray, target: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, int, float, np.ndarray]:
    """Identifiability on relative parameters, d(f/target)/d(ln x) (log already for the
    stiffness): ``(scaled Jacobian, singular values, rank, condition, correlation)``."""
    if not prob.continuous:
        return np.zeros((target.size, 0)), np.zeros(0), 0, 1.0, np.zeros((0, 0))
    scale = np.array([1.0 if c == "crank_root_stiffness" else (abs(v) if abs(v) > 1e-12 else 1.0)
                      for c, v in zip(prob.continuous, x)])
    Js = (J / target[:, None]) * scale[None, :]
    sv = np.linalg.svd(Js, compute_uv=False)
    rank = int(np.sum(sv > 1e-8 * sv.max())) if sv.max() > 0 else 0
    cond = float(sv.max() / sv.min()) if sv.min() > 0 else float("inf")
    cov = np.linalg.pinv(Js.T @ Js)
    dsd = np.sqrt(np.abs(np.diag(cov)))
    dsd[dsd == 0] = 1.0
    return Js, sv, rank, cond, cov / np.outer(dsd, dsd)


def _on_a_bound(prob: _Problem, x: np.ndarray, f: np.ndarray, target: np.ndarray) -> str | None:
    """A fit that ended on a bound with residuals left (above 0.1 %): the message naming the
    bound (the targets are out of reach within the bounds); None otherwise."""
    if np.abs(f / target - 1).max() <= 1e-3:
        return None
    lo, hi = prob.bounds()
    span = np.maximum(hi - lo, 1e-300)
    at = [(c, "lower" if abs(v - a) <= 1e-6 * s_ else "upper", a if abs(v - a) <= 1e-6 * s_ else b)
          for c, v, a, b, s_ in zip(prob.continuous, x, lo, hi, span)
          if abs(v - a) <= 1e-6 * s_ or abs(v - b) <= 1e-6 * s_]
    if not at:
        return None
    named = ", ".join(f"{c} at its {side} bound {math.exp(b) if c == 'crank_root_stiffness' else b:.6g}"
                      for c, side, b in at)
    return (f"the target is unreachable within the bounds: {named}; largest residual "
            f"{100 * np.abs(f / target - 1).max():.3g} %")


def calibrate(
    design: Design | str | Path,
    target_hz: ArrayLike | str,
    free: Sequence[str] = ("modulus_factor",),
    *,
    modes: Sequence[int] | None = None,
    angle: float = 0.0,
    include_motor: bool | None = None,
    element_models: ElementModels | None = None,
    max_nfev: int = 200,
    raise_on_failure: bool = False,
) -> CalibrationResult:
    """Fit ``free`` parameters of ``design`` so that its natural frequencies match ``target_hz``.

    Parameters
    ----------
    design : a Design, preset name or path.
    target_hz : measured frequencies [Hz] (sequence or "47,153,269").
    free : names from :data:`CALIBRATION_PARAMETERS`.
    modes : which modes (1-based) the targets are; default 1..len(target_hz).
    angle : crank angle [rad] of the measurement configuration.
    include_motor : override the design's ``options.include_motor``.
    raise_on_failure : raise :class:`ConvergenceError` if the optimiser fails.
    """

    design = load_any_design(design)
    target = _parse_targets(target_hz)
    free_t = tuple(dict.fromkeys(free))
    bad = [f for f in free_t if f not in CALIBRATION_PARAMETERS]
    if bad or not free_t:
        raise DesignError(f"free = {list(free)!r}: each must be one of {CALIBRATION_PARAMETERS} (at least one)")
    modes_t = tuple(range(1, target.size + 1)) if modes is None else tuple(int(m) for m in modes)
    if len(modes_t) != target.size or any(m < 1 for m in modes_t):
        raise DesignError(f"modes = {modes!r}: need one mode number >= 1 per target frequency ({target.size})")
    n_cont = len([f for f in free_t if f != "bending_side"])
    if n_cont > target.size:
        raise DesignError(f"free = {list(free_t)}: {n_cont} continuous parameters but only {target.size} target "
                          "frequencies; the fit is not determined")
    sides = ("thickness", "width") if "bending_side" in free_t else (design.linkage.crank.bending_side,)
    best = None
    side_costs: dict[str, float] = {}
    for side in sides:
        prob = _Problem(design, free_t, side, modes_t, angle, include_motor, element_models)
        x0 = prob.initial_x()
        f0, _ = prob.frequencies(x0)
        x, ok, msg, nfev = _fit(prob, x0, target, max_nfev) if n_cont else (
            x0, True, "only the discrete bending side was free", 1)
        f, J = prob.frequencies(x, jac=True)
        cost = 0.5 * float(np.sum((f / target - 1) ** 2))
        side_costs[side] = cost
        if best is None or cost < best[0]:
            best = (cost, prob, x, x0, f, f0, J, ok, msg, nfev)
    cost, prob, x, x0, f, f0, J, ok, msg, nfev = best
    Js, sv, rank, cond, corr = _identifiability(prob, x, J, target)
    values: dict[str, Any] = prob.values(x)
    initial: dict[str, Any] = prob.values(x0)
    if "bending_side" in free_t:
        values["bending_side"] = prob.side
        initial["bending_side"] = design.linkage.crank.bending_side
    unreachable = _on_a_bound(prob, x, f, target) if n_cont else None
    if unreachable:
        ok, msg = False, unreachable
    if not ok and raise_on_failure:
        raise ConvergenceError(f"calibration did not converge: {msg}", reason=msg, residual=math.sqrt(2 * cost),
                               hint="fix fewer parameters, give more target frequencies, or check the mode numbers")
    return CalibrationResult(
        design=prob.design_for(x), initial_design=design, free=free_t, values=values, initial=initial,
        target_hz=target, fitted_hz=f, initial_hz=f0, modes=modes_t, angle=angle, residuals=f / target - 1.0,
        jacobian=Js, singular_values=sv, rank=rank, condition=cond, correlation=corr, side_costs=side_costs,
        success=ok, message=msg, nfev=nfev,
    )
