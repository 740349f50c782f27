"""Steady states, frequency response, backbone and stability from the modulation equations.

Takes a :class:`~motorlink.perturbation.mms.SolvabilityResult` (paper Section 3: the
multiple-scales solvability conditions of Eq. (36) for one resonance case) and gives

* :class:`FrequencyResponseRelation` - for one mode with one phase ``gamma``: the
  steady-state amplitude-frequency relation ``R(a, sigma) = 0`` (``cos gamma`` and
  ``sin gamma`` eliminated), its branches ``sigma(a)``, backbone, peak, fold (jump)
  points, and stability from the eigenvalues of the polar Jacobian; evaluated by
  lambdified NumPy functions (1000 points in a few milliseconds);
* :func:`steady_states` - fixed points of the Cartesian slow flow of any number of modes
  (Newton from many starts) with their stability;
* :func:`stability_boundaries` - detunings where the trivial solution changes stability
  (e.g. the Mathieu transition curves);
* :class:`MMSResponse` - an evaluated result with ``.plot()`` and ``.to_frame()``;
* :func:`evaluate_request` - one ``[[evaluate]]`` request of an oscillator file (``motorlink mms FILE``
  prints them: :func:`motorlink.cli.commands.mms.mms_command`).

``[[evaluate]]`` vocabulary of oscillator files (key ``what``)
----------------------------------------------------------------
``frequency_response``
    Steady amplitudes with stability over a detuning sweep. Keys: the detuning name
    (e.g. ``sigma``) = ``{from = x0, to = x1, points = n}`` or a list of values;
    optional ``mode`` (0-based, default 0), ``parameters = {name = value}`` overrides,
    ``plot = "file.png"`` (writes the figure).
``steady_states``
    Same keys as ``frequency_response``; fixed points of all modes (any number of modes,
    Newton on the Cartesian slow flow), each with its stability.
``backbone``
    Free-oscillation frequency at given amplitudes: ``a = {from, to, points}`` or
    ``amplitudes = [...]``; optional ``mode``, ``parameters``.
``peak``
    The peak of the frequency response (amplitude, detuning, excitation value).
``folds``
    The fold (jump) points: saddle-node points of the frequency response.
``stability_boundaries``
    Detuning values where the trivial solution changes stability (transition curves):
    real crossings (``det J = 0``) and complex-pair crossings (Routh-Hurwitz), symbolic and
    at the parameter values, labelled by the detuning's name; optional ``detuning``.
``eigenvalues``
    Slow-flow eigenvalues and growth rates at states: detuning sweep, ``state = "steady"``
    (every fixed point; ``starts``, ``radius``, ``seed``) or ``"trivial"``.
``first_order_solution``
    The O(eps) correction ``u1`` of each coordinate, with its constant (mean drift) part.

Search limits: ``a_max`` and ``search_points`` (``folds``, ``peak``, ``frequency_response``),
``starts``, ``radius``, ``seed`` (``steady_states``, ``eigenvalues``). The full table with an
example file of each kind is ``docs/oscillator_files.md``.

Every numeric result also gives the excitation value of the resonance relation (e.g.
``Omega = w0 + eps*sigma``) at each detuning.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import sympy as sp

from ..errors import DerivationError, DesignError
from .mms import SolvabilityResult, solvability_conditions
from .oscillators import to_exact

__all__ = [
    "FrequencyResponseRelation",
    "SteadyState",
    "MMSResponse",
    "steady_states",
    "stability_boundaries",
    "slow_flow_eigenvalues",
    "evaluate_request",
]


def _values(res: SolvabilityResult, overrides: dict | None) -> dict[sp.Symbol, float]:
    vals = dict(res.system.parameters)
    for k, v in (overrides or {}).items():
        vals[sp.Symbol(k, real=True) if isinstance(k, str) else sp.Symbol(k.name, real=True)] = float(v)
    return vals


def _detuning_symbol(res: SolvabilityResult, name: str | None = None) -> sp.Symbol | None:
    d = res.detunings
    if name is not None:
        for s in d:
            if s.name == name:
                return s
        raise DesignError(f"detuning {name!r} is not a detuning of the case; the case has {[s.name for s in d]}")
    return d[0] if d else None


def _excitation(res: SolvabilityResult, sigma: sp.Symbol | None, vals: dict):
    """Numeric map detuning -> value of the first relation's left side (e.g. Omega)."""
    if sigma is None:
        return None, None
    for s, e in res.ordered.relations:
        if e.has(sigma):
            f = e.subs({k: v for k, v in vals.items() if k != sigma})
            if f.free_symbols - {sigma}:
                return s, None
            return s, sp.lambdify(sigma, f, "numpy", dummify=True)
    return None, None


# ------------------------------------------------------------------ one mode
@dataclass
class FrequencyResponseRelation:
    """Steady-state amplitude-frequency relation of one mode (one phase ``gamma``).

    Attributes
    ----------
    solvability : SolvabilityResult
        Where it comes from.
    mode : int
    amplitude, detuning, gamma : Symbol
    relation : Expr
        ``R(a, sigma)`` with ``R = 0`` on steady states (trivial factor ``a**k`` removed).
    cos_gamma, sin_gamma : Expr
        ``cos gamma`` and ``sin gamma`` on a steady state, in ``a`` and ``sigma``.
    branches : tuple of Expr
        ``sigma(a)`` solving the relation (empty when it has no closed form).
    backbone : Expr
        ``sigma(a)`` of the free undamped oscillation (phase terms removed).
    trivial : bool
        Whether ``a = 0`` is a steady state too.
    """

    solvability: SolvabilityResult
    mode: int
    amplitude: sp.Symbol
    detuning: sp.Symbol
    gamma: sp.Symbol
    relation: sp.Expr
    cos_gamma: sp.Expr
    sin_gamma: sp.Expr
    branches: tuple
    backbone: sp.Expr
    trivial: bool
    _fn: dict = field(default_factory=dict, repr=False)

    @classmethod
    def from_solvability(cls, res: SolvabilityResult, mode: int | None = None, detuning: str | None = None):
        """Eliminate ``gamma`` from the polar steady-state equations of one mode."""
        if not res.autonomous:
            raise DerivationError("the slow flow is not autonomous (explicit T1): no steady states")
        if len(res.gamma) != 1:
            raise DerivationError(
                f"a closed-form relation needs one phase; this case has {len(res.gamma)} "
                f"({[str(g) for g in res.gamma]}): use steady_states() for the fixed points of all modes")
        sig = _detuning_symbol(res, detuning)
        if sig is None:
            raise DerivationError("the case has no detuning parameter: nothing to sweep (use backbone)")
        g = res.gamma[0]
        if mode is None:
            involved = [r for r, b in enumerate(res.beta) if sp.expand(res.gamma_definitions[0]).coeff(b) != 0]
            mode = involved[0]
        others = [aj for j, aj in enumerate(res.a) if j != mode]
        eqs = res.steady_state_equations()
        a = res.a[mode]
        e1 = eqs[mode].subs({aj: 0 for aj in others})
        e2 = eqs[len(res.a)].subs({aj: 0 for aj in others})
        X, Y = sp.Dummy("X"), sp.Dummy("Y")
        e1, e2 = (sp.expand(e.subs({sp.cos(g): X, sp.sin(g): Y})) for e in (e1, e2))
        if e1.has(g) or e2.has(g):
            raise DerivationError("steady-state equations are not linear in cos(gamma), sin(gamma)")
        sol = sp.solve([e1, e2], [X, Y], dict=True)
        if len(sol) != 1 or X not in sol[0] or Y not in sol[0]:
            raise DerivationError("cannot solve the steady-state equations for cos(gamma), sin(gamma)"
                                  " (not determined by the amplitude and detuning of one mode): use steady_states()")
        cg, sg = sp.simplify(sol[0][X]), sp.simplify(sol[0][Y])
        rel = sp.numer(sp.together(sp.expand(cg ** 2 + sg ** 2 - 1)))
        rel = sp.expand(rel)
        trivial = True
        if rel.has(a):
            k = min(m[0] for m in sp.Poly(rel, a).monoms())
            rel = sp.expand(rel / a ** k)
        # trivial solution exists if a = 0 is a fixed point of a' (no forcing term)
        trivial = sp.expand(res.polar[mode].subs(a, 0)) == 0 if not res.polar[mode].has(1 / a) else False
        branches: tuple = ()
        if rel.has(sig) and sp.Poly(rel, sig).degree() <= 2:
            branches = tuple(sp.solve(rel, sig))
        # backbone: gamma' = 0 without the phase terms
        ge = sp.expand(res.polar[len(res.a)].subs({aj: 0 for aj in others}))
        free = sp.Add(*[t for t in sp.Add.make_args(ge) if not t.has(g)])
        bb = sp.solve(free, sig)
        backbone = sp.expand(bb[0]) if len(bb) == 1 else sp.nan
        return cls(res, mode, a, sig, g, rel, cg, sg, branches, backbone, trivial)

    # -------------------------------------------------------------- numerics
    def _lamb(self, name: str, expr, args, vals):
        """A NumPy function of ``args`` with the parameters bound from ``vals``.

        Lambdified once per expression (parameters are arguments), so new parameter values
        cost nothing.
        """
        key = (name, tuple(args))
        if key not in self._fn:
            e = sp.sympify(expr)
            params = sorted(e.free_symbols - set(args), key=lambda z: z.name)
            # dummify: a user name such as "numpy" or "exp" cannot shadow the generated code's names
            self._fn[key] = (sp.lambdify(list(args) + params, e, "numpy", dummify=True), params)
        f, params = self._fn[key]
        missing = [p.name for p in params if p not in vals]
        if missing:
            raise DesignError(f"{name}: no value for parameter(s) {missing}; give them in [parameters] or as overrides")
        pv = [vals[p] for p in params]
        return lambda *x: f(*x, *pv)

    def _jacobians(self, a, sigma, vals: dict) -> np.ndarray:
        """Polar slow-flow Jacobians ``d(a', gamma')/d(a, gamma)`` at steady states ``(a, sigma)``.

        ``gamma`` on the steady state comes from ``cos_gamma``, ``sin_gamma``; the other modes
        are at zero amplitude. Returns an array of shape ``(n, 2, 2)``.
        """
        res = self.solvability
        a = np.atleast_1d(np.asarray(a, float))
        s = np.broadcast_to(np.asarray(sigma, float), a.shape)
        cg = self._lamb("cos_gamma", self.cos_gamma, (self.amplitude, self.detuning), vals)(a, s)
        sg = self._lamb("sin_gamma", self.sin_gamma, (self.amplitude, self.detuning), vals)(a, s)
        gam = np.arctan2(np.broadcast_to(sg, a.shape), np.broadcast_to(cg, a.shape))
        others = {aj: 0 for j, aj in enumerate(res.a) if j != self.mode}
        J = res.polar_jacobian()
        rows = [self.mode, len(res.a)]
        Jm = sp.Matrix([[J[i, j].subs(others) for j in rows] for i in rows])
        M = np.empty((a.size, 2, 2))
        for i in range(2):
            for j in range(2):
                fij = self._lamb(f"jac{i}{j}", Jm[i, j], (self.amplitude, self.gamma, self.detuning), vals)
                M[:, i, j] = np.broadcast_to(np.asarray(fij(a, gam, s), float), a.shape)
        return M

    def stability(self, a, sigma, parameters: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Eigenvalues of the polar Jacobian at steady states ``(a, sigma)``.

        Returns ``(stable, eigenvalues)``; ``stable`` is True where all real parts are < 0.
        """
        M = self._jacobians(a, sigma, _values(self.solvability, parameters))
        ev = np.linalg.eigvals(M)
        return ev.real.max(axis=1) < 0, ev

    def amplitudes(self, sigma, parameters: dict | None = None) -> dict[str, np.ndarray]:
        """Steady amplitudes at each detuning value (all positive real roots) with stability.

        Returns a dict of arrays ``sigma``, ``a``, ``stable`` (one entry per steady state;
        a detuning value with three states gives three entries) and ``excitation``.
        """
        res = self.solvability
        vals = _values(res, parameters)
        sig = np.atleast_1d(np.asarray(sigma, float))
        poly = sp.Poly(self.relation, self.amplitude)
        deg = poly.degree()
        coeffs = [self._lamb(f"coef{k}", c, (self.detuning,), vals) for k, c in enumerate(poly.all_coeffs())]
        C = np.stack([np.broadcast_to(np.asarray(f(sig), float), sig.shape) for f in coeffs], axis=1)
        out_s, out_a = [], []
        # effective degree per point: leading coefficients below 1e-13 of the largest are zero
        # (e.g. alpha = 0 turns the Duffing relation from degree 6 into degree 2 in a)
        big = np.abs(C).max(axis=1, keepdims=True)
        nz = np.abs(C) > 1e-13 * np.where(big > 0, big, 1.0)
        first = np.where(nz.any(axis=1), nz.argmax(axis=1), deg + 1)
        for lead_k in np.unique(first):
            rows = np.nonzero(first == lead_k)[0]
            d_eff = deg - lead_k
            if d_eff < 1:
                continue
            Cr = C[rows, lead_k:]
            comp = np.zeros((rows.size, d_eff, d_eff))
            comp[:, 0, :] = -Cr[:, 1:] / Cr[:, :1]
            if d_eff > 1:
                comp[:, np.arange(1, d_eff), np.arange(d_eff - 1)] = 1.0
            roots = np.linalg.eigvals(comp)
            scale = np.abs(roots).max(axis=1, keepdims=True) + 1e-300
            good = (np.abs(roots.imag) <= 1e-7 * scale) & (roots.real > 0)
            idx, col = np.nonzero(good)
            aa = roots.real[idx, col]
            ii = rows[idx]
            # polish with two Newton steps on the full polynomial
            for _ in range(2):
                pv = sum(C[ii, k] * aa ** (deg - k) for k in range(deg + 1))
                dp = sum(C[ii, k] * (deg - k) * aa ** (deg - k - 1) for k in range(deg))
                aa = aa - np.where(np.abs(dp) > 0, pv / np.where(dp == 0, 1, dp), 0)
            out_s.append(sig[ii])
            out_a.append(aa)
        order = np.argsort(np.concatenate(out_s), kind="stable") if out_s else np.zeros(0, int)
        out_s = np.concatenate(out_s)[order] if out_s else []
        out_a = np.concatenate(out_a)[order] if out_a else []
        out_s = np.asarray(out_s, float)
        out_a = np.asarray(out_a, float)
        stable = self.stability(out_a, out_s, parameters)[0] if out_a.size else np.zeros(0, bool)
        exc_sym, exc = _excitation(res, self.detuning, vals)
        return {"sigma": out_s, "a": out_a, "stable": stable,
                "excitation": exc(out_s) * np.ones_like(out_s) if exc else np.full_like(out_s, np.nan)}

    __call__ = amplitudes

    def amplitudes_vs_excitation(self, values, parameters: dict | None = None) -> dict[str, np.ndarray]:
        """Steady amplitudes at values of the excitation (left side of the relation, e.g. Omega)."""
        res = self.solvability
        vals = _values(res, parameters)
        for s_, e in res.ordered.relations:
            if e.has(self.detuning):
                X = sp.Dummy("X")
                sol = sp.solve(sp.Eq(X, e), self.detuning)
                if len(sol) != 1:
                    break
                f = sp.lambdify(X, sol[0].subs({k: v for k, v in vals.items() if k != self.detuning}), "numpy",
                                dummify=True)
                return self.amplitudes(np.asarray(f(np.asarray(values, float)), float) * np.ones(np.shape(values)),
                                       parameters)
        raise DerivationError(f"cannot express the detuning {self.detuning} through an excitation value")

    def peak(self, parameters: dict | None = None) -> dict[str, float]:
        """The peak: largest amplitude at which the two branches sigma(a) meet."""
        vals = _values(self.solvability, parameters)
        if len(self.branches) != 2:
            raise DerivationError("the peak needs a relation quadratic in the detuning (two branches)")
        poly = sp.Poly(self.relation, self.detuning)
        c2, c1, c0 = [sp.expand(c) for c in poly.all_coeffs()]
        disc = self._discriminant(vals)
        real = self._junctions(vals)
        if real.size == 0:
            raise DerivationError("the frequency response has no peak (the branches never meet)")
        ap = float(real.max())
        dfun = sp.lambdify(self.amplitude, disc, dummify=True)
        if float(dfun(ap * (1 + 1e-6))) > 0:
            raise DerivationError(
                f"the frequency response has no peak: the branches meet at a = {ap:.6g} and open towards "
                "larger amplitudes (a minimum amplitude, as in a sub-harmonic resonance)")
        sp_ = float((-c1 / (2 * c2)).subs(vals).subs(self.amplitude, ap))
        exc_sym, exc = _excitation(self.solvability, self.detuning, vals)
        return {"a": ap, "sigma": sp_, "excitation": float(exc(sp_)) if exc else float("nan")}

    def curve(self, a_max: float | None = None, points: int = 400, parameters: dict | None = None) -> dict[str, np.ndarray]:
        """The response curve parametrised by amplitude: both branches ``sigma(a)``.

        Returns arrays ``a``, ``sigma``, ``stable``, ``branch`` (0/1) and ``excitation``.
        """
        if not self.branches:
            raise DerivationError("no closed-form branches sigma(a); use amplitudes(sigma)")
        vals = _values(self.solvability, parameters)
        a_max = self._a_max(a_max, parameters)
        u = np.linspace(0.0, 1.0, points)[1:]
        a = a_max * (1 - (1 - u) ** 2)
        a[-1] = a_max
        out = {"a": [], "sigma": [], "branch": []}
        for b, expr in enumerate(self.branches):
            f = self._lamb(f"branch{b}", expr, (self.amplitude,), vals)
            with np.errstate(invalid="ignore"):
                s = np.asarray(f(a.astype(complex)), complex) * np.ones_like(a)
            ok = np.abs(s.imag) < 1e-9 * (1 + np.abs(s.real))
            out["a"].append(a[ok])
            out["sigma"].append(s.real[ok])
            out["branch"].append(np.full(ok.sum(), b))
        A = np.concatenate(out["a"])
        S = np.concatenate(out["sigma"])
        Bn = np.concatenate(out["branch"])
        stable = self.stability(A, S, parameters)[0]
        exc_sym, exc = _excitation(self.solvability, self.detuning, vals)
        return {"a": A, "sigma": S, "branch": Bn, "stable": stable,
                "excitation": exc(S) * np.ones_like(S) if exc else np.full_like(S, np.nan)}

    def _discriminant(self, vals: dict):
        """Discriminant ``c1**2 - 4 c2 c0`` of ``R`` as a quadratic in the detuning, at ``vals``.

        It vanishes where the two branches ``sigma(a)`` meet (their square-root argument is
        zero): the peak of a primary or super-harmonic response, the minimum amplitude of a
        sub-harmonic one. ``None`` when ``R`` is not quadratic in the detuning.
        """
        poly = sp.Poly(self.relation, self.detuning)
        if poly.degree() != 2:
            return None
        c2, c1, c0 = (sp.expand(c) for c in poly.all_coeffs())
        # exact rationals: float values would leave ~1e-8 where the leading coefficient is 0, a false
        # junction at an absurd amplitude (issue 10, defect 5)
        exact = {k: to_exact(v) for k, v in vals.items() if k != self.amplitude}
        disc = sp.expand((c1 ** 2 - 4 * c2 * c0).xreplace(exact))
        left = disc.free_symbols - {self.amplitude}
        if left:
            raise DesignError(f"no value for parameter(s) {sorted(s.name for s in left)}; "
                              "give them in [parameters] or as overrides")
        return disc

    def _junctions(self, vals: dict) -> np.ndarray:
        """Positive amplitudes (ascending) where the two branches ``sigma(a)`` meet."""
        disc = self._discriminant(vals)
        if disc is None or not disc.has(self.amplitude):
            return np.zeros(0)
        P = sp.Poly(disc, self.amplitude)
        if P.degree() < 1:
            return np.zeros(0)
        try:
            rts = [complex(z) for z in P.nroots(n=20, maxsteps=200)]
        except (sp.polys.polyerrors.PolynomialError, TypeError, ValueError, sp.core.sympify.SympifyError):
            rts = [complex(z) for z in np.roots([float(x) for x in P.all_coeffs()])]
        big = max((abs(z) for z in rts), default=0.0) + 1e-300
        r = np.array(sorted({z.real for z in rts if abs(z.imag) < 1e-9 * big and z.real > 0}))
        # sanity check of every root: the discriminant vanishes there relative to the size of its terms
        terms = [(float(c), m[0]) for m, c in P.terms()]
        keep = []
        for x in r:
            size = sum(abs(c) * x ** k for c, k in terms)
            val = sum(c * x ** k for c, k in terms)
            if size > 0 and abs(val) <= 1e-8 * size:
                keep.append(x)
        return np.unique(np.asarray(keep, float))

    def _a_max(self, a_max: float | None, parameters: dict | None) -> float:
        """Amplitude range of the curve: given, else the peak, else 3x where the branches meet."""
        if a_max is not None:
            if not (a_max > 0):
                raise DesignError(f"a_max = {a_max!r} must be positive")
            return float(a_max)
        if len(self.branches) == 2:
            try:
                return self.peak(parameters)["a"]
            except DerivationError:
                r = self._junctions(_values(self.solvability, parameters))
                if r.size:
                    return float(3 * r.max())
        return 1.0

    def folds(self, parameters: dict | None = None, points: int = 2000,
              a_max: float | None = None) -> list[dict[str, float]]:
        """Fold (jump, saddle-node) points of the frequency response.

        A fold is a steady state with ``a > 0`` where a real branch ``sigma(a)`` turns
        (``d sigma/da = 0``) and the polar slow-flow Jacobian is singular (``det J = 0``, one
        zero eigenvalue). Searched on ``0 < a < a_max`` (default: the peak amplitude, else
        three times the amplitude where the branches meet), on each interval between the
        junctions of the two branches (where their square-root argument vanishes, e.g. the
        minimum amplitude of a sub-harmonic response: ``d sigma/da`` is infinite there and
        changes sign through the complex values beyond, which is not a fold). Candidates
        whose Jacobian is not singular (``|det J| > 1e-7 |J|_F**2``) are dropped.
        """
        from scipy.optimize import brentq

        if not self.branches:
            raise DerivationError("no closed-form branches sigma(a) to locate folds on")
        if int(points) < 2:
            raise DesignError(f"folds: points = {points!r} must be at least 2")
        vals = _values(self.solvability, parameters)
        a_max = self._a_max(a_max, parameters)
        lo, hi = a_max * 1e-3, a_max * (1 - 1e-9)
        cuts = [lo] + [float(r) for r in self._junctions(vals) if lo < r < hi] + [hi]
        shrink = 1e-9
        segments = []
        for k in range(len(cuts) - 1):
            a0 = cuts[k] * (1 + shrink) if k > 0 else cuts[k]
            a1 = cuts[k + 1] * (1 - shrink) if k + 1 < len(cuts) - 1 else cuts[k + 1]
            if a1 > a0:
                n = max(50, int(np.ceil(points * (a1 - a0) / (hi - lo))))
                segments.append(np.linspace(a0, a1, n))
        exc_sym, exc = _excitation(self.solvability, self.detuning, vals)
        out = []
        for b, expr in enumerate(self.branches):
            d = self._lamb(f"dbranch{b}", sp.diff(expr, self.amplitude), (self.amplitude,), vals)
            f = self._lamb(f"branch{b}", expr, (self.amplitude,), vals)

            def real_at(z):
                with np.errstate(invalid="ignore", divide="ignore"):
                    sv = np.asarray(f(z.astype(complex)), complex) * np.ones_like(z)
                    dv = np.asarray(d(z.astype(complex)), complex) * np.ones_like(z)
                ok = (np.isfinite(sv) & np.isfinite(dv) & (np.abs(sv.imag) <= 1e-9 * (1 + np.abs(sv.real)))
                      & (np.abs(dv.imag) <= 1e-9 * (1 + np.abs(dv.real))))
                return ok, dv.real

            for aa in segments:
                ok, dv = real_at(aa)
                brackets = np.nonzero(ok[:-1] & ok[1:] & (np.sign(dv[:-1]) * np.sign(dv[1:]) < 0))[0]
                for i in brackets:
                    ar = brentq(lambda z: float(np.real(d(complex(z)))), aa[i], aa[i + 1], xtol=1e-14)
                    sr = float(np.real(f(complex(ar))))
                    if not (ar > 0) or not real_at(np.array([ar]))[0][0]:
                        continue
                    J = self._jacobians([ar], [sr], vals)[0]
                    scale = float(np.sum(J ** 2))
                    if not (np.all(np.isfinite(J)) and abs(np.linalg.det(J)) <= 1e-7 * scale):
                        continue  # not a saddle-node (e.g. a pole of d sigma/da)
                    out.append({"a": ar, "sigma": sr, "excitation": float(exc(sr)) if exc else float("nan"),
                                "branch": b})
        return sorted(out, key=lambda p: p["sigma"])

    def backbone_sigma(self, a, parameters: dict | None = None) -> np.ndarray:
        """Detuning on the backbone at amplitudes ``a``."""
        vals = _values(self.solvability, parameters)
        f = self._lamb("backbone", self.backbone, (self.amplitude,), vals)
        a = np.asarray(a, float)
        return np.asarray(f(a), float) * np.ones_like(a)

    def summary(self) -> str:
        """The relation, cos/sin of the phase and the branches, as text."""
        lines = [f"Frequency-response relation of mode {self.mode} ({self.amplitude}, {self.detuning}):",
                 f"  {sp.sstr(self.relation)} = 0",
                 f"  cos({self.gamma}) = {sp.sstr(self.cos_gamma)}",
                 f"  sin({self.gamma}) = {sp.sstr(self.sin_gamma)}"]
        for b in self.branches:
            lines.append(f"  branch: {self.detuning} = {sp.sstr(b)}")
        lines.append(f"  backbone: {self.detuning} = {sp.sstr(self.backbone)}")
        if self.trivial:
            lines.append("  a = 0 is a steady state too")
        return "\n".join(lines)

    __str__ = summary


# ---------------------------------------------------------------- many modes
@dataclass(frozen=True)
class SteadyState:
    """A fixed point of the Cartesian slow flow (all modes)."""

    detuning: float
    p: tuple
    q: tuple
    amplitudes: tuple
    stable: bool
    eigenvalues: tuple


def _cart_functions(res: SolvabilityResult, sig: sp.Symbol | None, vals: dict):
    z = list(res.cartesian_state)
    args = z + ([sig] if sig is not None else [])
    F = sp.Matrix(res.cartesian).subs({k: v for k, v in vals.items() if k != sig})
    J = res.cartesian_jacobian().subs({k: v for k, v in vals.items() if k != sig})
    left = (F.free_symbols | J.free_symbols) - set(args)
    if left:
        raise DesignError(f"steady states: no value for parameter(s) {sorted(s.name for s in left)}")
    f = sp.lambdify(args, list(F), "numpy", dummify=True)
    j = sp.lambdify(args, J, "numpy", dummify=True)
    return f, j


def steady_states(res: SolvabilityResult, detuning_values: Sequence[float], *, detuning: str | None = None,
                  parameters: dict | None = None, starts: int = 12, radius: float | None = None,
                  seed: int = 0) -> list[SteadyState]:
    """Fixed points of the Cartesian slow flow at each detuning value, with stability.

    Newton (``scipy.optimize.root``, analytic Jacobian) from the trivial state, the
    previous value's solutions and ``starts`` random points (fixed ``seed``) of radius up
    to ``radius`` (default 1). Fixed points with the same amplitudes (images of one
    another under a phase symmetry such as ``A1 -> -A1``) are reported once.
    """
    from scipy.optimize import root

    if not res.autonomous:
        raise DerivationError("the slow flow is not autonomous (explicit T1): no steady states")
    vals = _values(res, parameters)
    sig = _detuning_symbol(res, detuning)
    f, j = _cart_functions(res, sig, vals)
    n = len(res.cartesian_state)
    rng = np.random.default_rng(seed)
    R = radius if radius is not None else 1.0
    rand = rng.normal(size=(starts, n))
    rand *= (R * rng.uniform(0.01, 1.0, size=(starts, 1)) ** 0.5) / np.linalg.norm(rand, axis=1, keepdims=True)
    out: list[SteadyState] = []
    prev: list[np.ndarray] = []
    for s in np.atleast_1d(np.asarray(detuning_values, float)):
        extra = (s,) if sig is not None else ()
        fun = lambda z: np.asarray(f(*z, *extra), float).ravel()
        jac = lambda z: np.asarray(j(*z, *extra), float).reshape(n, n)
        found: list[np.ndarray] = []
        for z0 in [np.zeros(n)] + prev + list(rand):
            try:
                sol = root(fun, z0, jac=jac, method="hybr", options={"xtol": 1e-12})
            except (ValueError, ArithmeticError, np.linalg.LinAlgError):  # pragma: no cover - singular start
                continue
            if not sol.success or np.linalg.norm(fun(sol.x)) > 1e-9 * (1 + np.linalg.norm(sol.x)):
                continue
            if all(np.linalg.norm(sol.x - y) > 1e-6 * (1 + np.linalg.norm(y)) for y in found):
                found.append(sol.x)
        prev = found
        kept: list[tuple] = []
        for zz in found:
            ev = np.linalg.eigvals(jac(zz))
            scale = 1e-12 * (1 + np.linalg.norm(zz))
            amps = tuple(float(h) if h > scale else 0.0
                         for h in (np.hypot(zz[2 * r], zz[2 * r + 1]) for r in range(n // 2)))
            # states that differ only by a phase symmetry (same amplitudes) are reported once
            if any(np.allclose(amps, k, rtol=1e-7, atol=1e-10) for k in kept):
                continue
            kept.append(amps)
            out.append(SteadyState(float(s), tuple(zz[0::2]), tuple(zz[1::2]), amps,
                                   bool(ev.real.max() < 0), tuple(complex(e) for e in ev)))
    return out


def _hurwitz(coeffs: list[sp.Expr], k: int) -> sp.Expr:
    """Hurwitz determinant ``Delta_k`` of ``lambda**n + c1 lambda**(n-1) + ... + cn``
    (``coeffs = [1, c1, ..., cn]``): ``H[i, j] = c_(2j - i + 1)`` (1-based), ``c_m = 0`` outside 0..n."""
    n = len(coeffs) - 1

    def c(m):
        return coeffs[m] if 0 <= m <= n else sp.Integer(0)

    H = sp.Matrix(k, k, lambda i, j: c(2 * (j + 1) - (i + 1)))
    return sp.expand(H.det())


def _truncate_in_eps(root: sp.Expr, eps: sp.Symbol, order: int) -> sp.Expr:
    """A detuning root of a reconstituted order-``order`` slow flow, kept to the order solved.

    The detuning is already divided by eps (``delta = 1 + eps*delta1``), so an order-2 result
    is right to O(eps) in the detuning and is truncated there (issue 10, defect 6: the eps**2
    term of a reconstituted root is not the one of the true series, DLMF §28.6).
    """
    if order < 2 or not root.has(eps):
        return root
    return sp.expand(sp.series(root, eps, 0, order).removeO())


def stability_boundaries(res: SolvabilityResult, *, detuning: str | None = None,
                         parameters: dict | None = None) -> dict[str, Any]:
    """Detunings where the trivial solution changes stability (transition curves).

    The trivial state ``p = q = 0`` of the Cartesian slow flow has the constant Jacobian
    ``J(sigma)``. Its stability changes where an eigenvalue crosses the imaginary axis
    (Routh-Hurwitz): a real eigenvalue through zero, ``det J = 0`` (the characteristic
    polynomial's last coefficient ``c_n``), or a complex pair through ``+-i w``, the Hurwitz
    determinant ``Delta_(n-1) = 0`` with ``c_n > 0`` (for two modes with unequal damping in a
    combination parametric resonance, trace J = 0 with det J > 0 in the 2x2 blocks; N&M Sec. 5.7).
    Every candidate is checked at the parameter values: the eigenvalues there have a largest real
    part ~0, and the largest real part changes sign across it (else it is listed as not
    changing stability, e.g. a double root of a degenerate first order: go to second order).

    Returns a dict: ``detuning`` (its symbol), ``determinant``, ``roots`` (symbolic roots of
    ``det J`` that are crossings, truncated to the order solved), ``values`` (one dict per
    boundary at the parameter values: ``{<detuning name>: value, "excitation": ..., "kind":
    "real" | "complex pair", "changes_stability": bool}``), ``hurwitz`` (``Delta_(n-1)``),
    ``degenerate`` (a root where stability does not change), ``notes``. ``hurwitz`` is
    evaluated at the parameter values (a polynomial in the detuning) when they are all given.
    """
    sig = _detuning_symbol(res, detuning)
    if sig is None:
        raise DerivationError("the case has no detuning parameter")
    z0 = {s: 0 for s in res.cartesian_state}
    rhs0 = [sp.expand(e.subs(z0)) for e in res.cartesian]
    if any(e != 0 for e in rhs0):
        raise DerivationError("the trivial solution p = q = 0 is not a steady state of this case (forced)")
    J0 = res.cartesian_jacobian().subs(z0)
    eps = res.ordered.eps
    det = sp.factor(sp.expand(J0.det()))
    notes: list[str] = []
    roots = sp.solve(det, sig) if det.has(sig) else []
    # simplified for display when small (simplify of a large quartic root costs seconds, adds nothing)
    roots = [sp.simplify(r) if sp.count_ops(r) <= 60 else r for r in roots]
    if res.order == 2:
        # reconstitution gives extra roots of size 1/eps, outside the validity of the expansion
        kept = []
        for r in roots:
            lim = sp.limit(r, eps, 0, "+")
            if lim.is_finite is False or lim.has(sp.oo, sp.zoo, -sp.oo):
                notes.append(f"root {sp.sstr(r)} dropped: it grows like 1/eps (outside the expansion)")
                continue
            kept.append(r)
        roots = kept
        trunc = [_truncate_in_eps(r, eps, res.order) for r in roots]
        if any(sp.expand(t - r) != 0 for t, r in zip(trunc, roots)):
            notes.append(f"roots truncated to O({eps}**{res.order - 1}) in the detuning (the order solved)")
        roots = trunc
    vals = _values(res, parameters)
    exact = {k: to_exact(v) for k, v in vals.items() if k != sig}
    exc_sym, exc = _excitation(res, sig, vals)
    n = J0.shape[0]
    lam = sp.Dummy("lam")
    Jnum = J0.xreplace(exact)
    left = Jnum.free_symbols - {sig}
    # the characteristic polynomial at the (exact) parameter values: a polynomial in the detuning
    cp = sp.Poly(sp.expand((lam * sp.eye(n) - (Jnum if not left else J0)).det(method="berkowitz")), lam)
    coeffs = cp.all_coeffs()
    hurwitz = _hurwitz(coeffs, n - 1) if n >= 2 else sp.Integer(1)
    candidates: list[tuple[float, str, sp.Expr | None]] = []
    if not left:
        for kind, poly_expr in (("real", sp.numer(sp.together(coeffs[-1]))),
                                ("complex pair", sp.numer(sp.together(hurwitz)))):
            pe = sp.expand(poly_expr)
            if not pe.has(sig):
                continue
            try:
                P = sp.Poly(pe, sig)
            except sp.PolynomialError:
                notes.append(f"{kind} crossings: the condition is not polynomial in {sig}; not searched")
                continue
            for rt in P.nroots(n=30, maxsteps=200):
                rc = complex(rt)
                if abs(rc.imag) <= 1e-10 * (1 + abs(rc.real)):
                    candidates.append((rc.real, kind, None))
    else:
        notes.append(f"no value for {sorted(z.name for z in left)}: boundaries not evaluated")
    Jf = sp.lambdify(sig, Jnum, "numpy", dummify=True) if not left else None

    def max_re(x: float) -> tuple[float, np.ndarray]:
        ev = np.linalg.eigvals(np.asarray(Jf(x), dtype=float).reshape(n, n))
        return float(ev.real.max()), ev

    numeric: list[dict | None] = []
    found: list[dict] = []
    degenerate = False
    scale = 1.0 + float(np.abs(np.asarray(Jf(0.0), dtype=float)).max()) if Jf else 1.0
    eps_val = abs(float(vals.get(eps, 0.0)))
    for x, kind, _ in sorted(candidates, key=lambda c: c[0]):
        if any(abs(x - f[sig.name]) <= 1e-9 * (1 + abs(x)) for f in found):
            continue
        if res.order >= 2 and eps_val > 0 and abs(x) * eps_val > 0.5:
            notes.append(f"{sig.name} = {x:.6g} dropped: eps*{sig.name} = {eps_val * x:.3g} is O(1), outside the "
                         "expansion (an artefact of reconstitution)")
            continue
        m0, ev = max_re(x)
        if abs(m0) > 1e-7 * scale:
            continue  # the condition holds, but other eigenvalues keep the trivial state unstable/stable
        if kind == "complex pair" and np.min(np.abs(ev)) <= 1e-7 * scale and np.all(np.abs(ev.imag) <= 1e-9):
            continue  # Delta_(n-1) = 0 at a real zero eigenvalue: already a real crossing
        h = 1e-5 * (1 + abs(x))
        ml, mr = max_re(x - h)[0], max_re(x + h)[0]
        tiny = 1e-10 * scale  # neutral (a centre, undamped) counts as not unstable
        change = (ml > tiny) != (mr > tiny)
        entry = {sig.name: x, "excitation": float(exc(x)) if exc else None, "kind": kind,
                 "changes_stability": bool(change)}
        if sig.name != "sigma":
            entry["detuning"] = sig.name
        if not change:
            degenerate = True
            notes.append(f"{sig.name} = {x:.6g}: a {kind} crossing where the stability of the trivial state does not "
                         f"change (a double root: the first order is degenerate here; use order=2)"
                         if res.order == 1 else f"{sig.name} = {x:.6g}: no change of stability")
        found.append(entry)
    # symbolic roots of det J that are crossings, with their values in order
    sym_vals = []
    for r in roots:
        rv = r.subs({k: v for k, v in vals.items() if k != sig})
        c = complex(rv) if not rv.free_symbols else None
        sym_vals.append(c)
    if res.order >= 2 and not left:
        # report the truncated symbolic root's value (the reconstituted J carries higher-order junk)
        ev_eps = abs(float(vals.get(eps, 0.0)))
        tol = max(1e-7, 10 * ev_eps ** res.order)
        for f in found:
            near = [c.real for c in sym_vals if c is not None and abs(c.imag) <= 1e-9
                    and abs(c.real - f[sig.name]) <= tol * (1 + abs(f[sig.name]))]
            if f["kind"] == "real" and near:
                x = min(near, key=lambda z: abs(z - f[sig.name]))
                f[sig.name] = x
                f["excitation"] = float(exc(x)) if exc else None
    kept_roots = []
    for r, c in zip(roots, sym_vals):
        # a symbolic root is reported when it is one of the crossings found (or cannot be evaluated)
        if c is None or left or any(f["kind"] == "real" and abs(f[sig.name] - c.real) <= 1e-7 * (1 + abs(c.real))
                                    and abs(c.imag) <= 1e-9 for f in found):
            kept_roots.append(r)
    numeric = found
    return {"detuning": sig, "determinant": det, "roots": kept_roots, "values": numeric,
            "excitation_symbol": exc_sym, "notes": notes, "hurwitz": hurwitz, "degenerate": degenerate,
            "order": res.order}


# ---------------------------------------------------------------- results
@dataclass
class MMSResponse:
    """An evaluated multiple-scales result (one ``[[evaluate]]`` request).

    Attributes
    ----------
    solvability : SolvabilityResult
    what : str
        The request (see the module docstring).
    request : dict
        The request as given.
    data : dict
        Arrays or values computed.
    relation : FrequencyResponseRelation or None
    """

    solvability: SolvabilityResult
    what: str
    request: dict
    data: dict
    relation: FrequencyResponseRelation | None = None

    def to_frame(self):
        """The numbers as a pandas DataFrame (one row per point)."""
        import pandas as pd

        d = self.data
        if self.what == "frequency_response":
            return pd.DataFrame({k: np.asarray(d[k]) for k in ("sigma", "excitation", "a", "stable")})
        if self.what == "backbone":
            return pd.DataFrame({k: np.asarray(d[k]) for k in ("a", "frequency", "sigma") if k in d})
        if self.what == "steady_states":
            rows = []
            for s in d["states"]:
                row = {"detuning": s.detuning, "stable": s.stable}
                for r, a in enumerate(s.amplitudes):
                    row[f"a{r + 1}"] = a
                rows.append(row)
            return pd.DataFrame(rows)
        if self.what in ("peak",):
            return pd.DataFrame([d])
        if self.what == "folds":
            return pd.DataFrame(d["folds"])
        if self.what == "stability_boundaries":
            return pd.DataFrame([v for v in d["values"] if v is not None])
        if self.what == "eigenvalues":
            rows = []
            for st in d["states"]:
                row = {"detuning": st["detuning"], "growth_rate": st["growth_rate"], "stable": st["stable"]}
                row.update({f"a{r + 1}": a for r, a in enumerate(st["amplitudes"])})
                row.update({f"lambda{k + 1}": complex(z) for k, z in enumerate(st["eigenvalues"])})
                rows.append(row)
            return pd.DataFrame(rows)
        if self.what == "first_order_solution":
            return pd.DataFrame([{"coordinate": c, "u1": d["u1"][c], "mean": d["mean"][c]} for c in d["u1"]])
        return pd.DataFrame([{k: v for k, v in d.items()}])

    def plot(self, path: str | Path | None = None, **kw):
        """Frequency-response figure (stable solid, unstable dashed, backbone, folds, peak)."""
        from ..reports.plotting.mms import plot_mms_response

        return plot_mms_response(self, path, **kw)

    def to_jsonable(self) -> dict:
        """The response data as JSON-ready Python objects (complex numbers as {re, im})."""
        def conv(v):
            if isinstance(v, np.ndarray):
                if np.iscomplexobj(v):
                    return [{"re": float(z.real), "im": float(z.imag)} for z in v.ravel()]
                return v.tolist()
            if isinstance(v, (complex, np.complexfloating)):
                return {"re": float(v.real), "im": float(v.imag)}
            if isinstance(v, (np.floating, np.integer, np.bool_)):
                return v.item()
            if isinstance(v, sp.Basic):
                return sp.sstr(v)
            if isinstance(v, SteadyState):
                return {"detuning": v.detuning, "amplitudes": list(v.amplitudes), "stable": v.stable}
            if isinstance(v, dict):
                return {str(k): conv(x) for k, x in v.items()}
            if isinstance(v, (list, tuple)):
                return [conv(x) for x in v]
            return v

        return {"what": self.what, "request": conv(self.request), "data": conv(self.data)}

    def summary(self) -> str:
        """What was computed and its headline numbers (steady states, stability), as text."""
        d = self.data
        head = f"{self.what}:"
        if self.what == "frequency_response":
            n = len(d["sigma"])
            ns = int(np.sum(d["stable"]))
            lines = [f"{head} {n} steady states over {d['sigma_grid'].min():g} .. {d['sigma_grid'].max():g} "
                     f"({ns} stable, {n - ns} unstable); max amplitude {np.max(d['a']) if n else float('nan'):.6g}"]
            return "\n".join(lines)
        if self.what == "backbone":
            rows = [f"  a = {a:.6g}: frequency = {w:.8g}" for a, w in zip(d["a"], d["frequency"])]
            return "\n".join([head] + rows[:12] + (["  ..."] if len(rows) > 12 else []))
        if self.what == "peak":
            return f"{head} a = {d['a']:.8g} at detuning {d['sigma']:.8g} (excitation {d['excitation']:.8g})"
        if self.what == "folds":
            rows = [f"  a = {p['a']:.8g} at detuning {p['sigma']:.8g} (excitation {p['excitation']:.8g})" for p in d["folds"]]
            return "\n".join([f"{head} {len(rows)} fold point(s)"] + rows)
        if self.what == "stability_boundaries":
            name = str(d["detuning"])
            rows = [f"  {name} = {sp.sstr(r)}  (det J = 0)" for r in d["roots"]]
            for v in d["values"]:
                exc = f" (excitation {v['excitation']:.10g})" if v.get("excitation") is not None else ""
                rows.append(f"  {v['kind']} crossing at {name} = {v[name]:.10g}{exc}"
                            + ("" if v["changes_stability"] else ": stability does not change"))
            if not d["values"]:
                rows.append("  none found at the parameter values")
            rows += [f"  note: {n}" for n in d.get("notes", ())]
            return "\n".join([head] + rows)
        if self.what == "eigenvalues":
            rows = []
            for st in d["states"][:20]:
                ev = ", ".join(f"{z.real:.6g}{z.imag:+.6g}j" for z in np.asarray(st["eigenvalues"]))
                rows.append(f"  {d['detuning']} = {st['detuning']:.6g}, amplitudes "
                            f"{', '.join(f'{a:.6g}' for a in st['amplitudes'])}: growth rate "
                            f"{st['growth_rate']:.6g} per unit t ({st['stability']}); "
                            f"eigenvalues [{ev}]")
            more = ["  ..."] if len(d["states"]) > 20 else []
            return "\n".join([f"{head} {len(d['states'])} state(s); {d['time_unit']}"] + rows + more)
        if self.what == "first_order_solution":
            rows = [f"  {c}1 = {d['u1'][c]}   (mean {d['mean'][c]})" for c in d["u1"]]
            return "\n".join([f"{head} {d['form']}"] + rows)
        if self.what == "steady_states":
            st = d["states"]
            rows = [f"  detuning {s.detuning:.6g}: amplitudes {', '.join(f'{a:.6g}' for a in s.amplitudes)} "
                    f"({'stable' if s.stable else 'unstable'})" for s in st[:20]]
            return "\n".join([f"{head} {len(st)} fixed points"] + rows + (["  ..."] if len(st) > 20 else []))
        return f"{head} {d}"

    __str__ = summary


def _grid(spec: Any, key: str) -> np.ndarray:
    if isinstance(spec, dict):
        try:
            a, b, n = float(spec["from"]), float(spec["to"]), int(spec.get("points", 101))
        except (KeyError, TypeError, ValueError) as exc:
            raise DesignError(f"evaluate.{key} = {spec!r} must be {{from = x0, to = x1, points = n}}") from exc
        if n < 1 or n > 1_000_000:
            raise DesignError(f"evaluate.{key}.points = {n} must be in [1, 1000000]")
        return np.linspace(a, b, n)
    if isinstance(spec, (list, tuple)):
        return np.asarray(spec, float)
    if isinstance(spec, (int, float)):
        return np.asarray([float(spec)])
    raise DesignError(f"evaluate.{key} = {spec!r} must be a number, a list or {{from, to, points}}")


#: Keys each ``[[evaluate]]`` kind accepts besides ``what``, ``parameters`` and the detuning sweep.
_KEYS: dict[str, set[str]] = {
    "frequency_response": {"mode", "plot", "a_max", "search_points"},
    "steady_states": {"starts", "radius", "seed"},
    "backbone": {"mode", "a", "amplitudes"},
    "peak": {"mode", "a_max"},
    "folds": {"mode", "a_max", "search_points"},
    "stability_boundaries": {"detuning"},
    "eigenvalues": {"state", "starts", "radius", "seed"},
    "first_order_solution": set(),
}
_KNOWN = set(_KEYS)
#: Kinds that sweep a detuning (the sweep key is the detuning's own name).
_SWEEPS = {"frequency_response", "steady_states", "eigenvalues"}


def _positive_number(request: dict, key: str, integer: bool = False, lo: float = 0.0, hi: float = np.inf):
    v = request[key]
    ok = isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) and lo < v <= hi
    if integer:
        ok = ok and float(v).is_integer()
    if not ok:
        kind = "an integer" if integer else "a number"
        raise DesignError(f"evaluate.{key} = {v!r} must be {kind} in ({lo:g}, {hi:g}]")
    return int(v) if integer else float(v)


def _check_overrides(res: SolvabilityResult, params: dict) -> None:
    """Refuse an override of a name the case does not have (it would be ignored silently)."""
    known = {z.name for z in res.system.parameters} | {z.name for z in res.detunings} | {res.ordered.eps.name}
    for k, v in params.items():
        if k not in known:
            raise DesignError(f"evaluate.parameters.{k}: {k!r} is not a parameter or detuning of the case; "
                              f"known are {sorted(known)}")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
            raise DesignError(f"evaluate.parameters.{k} = {v!r} must be a finite number")


def slow_flow_eigenvalues(res: SolvabilityResult, detuning_values: Sequence[float], *, state: str = "steady",
                          detuning: str | None = None, parameters: dict | None = None, **search: Any) -> list[dict]:
    """Eigenvalues of the slow flow (Cartesian Jacobian) and growth rates at states of the case.

    ``state = "trivial"``: the state ``p = q = 0`` at each detuning (unforced cases: parametric
    resonances); ``"steady"``: every fixed point found by :func:`steady_states` (``search``:
    ``starts``, ``radius``, ``seed``). The eigenvalues ``lambda`` are per unit slow time
    ``T1 = eps t``; the growth rate per unit time ``t`` is ``eps * max Re(lambda)`` (the
    perturbation grows like ``exp(eps Re(lambda) t)``; for the Mathieu equation
    ``u'' + (delta + 2 eps cos 2t) u = 0`` at ``delta = 1 + eps delta1``, ``eps/2 sqrt(1 - delta1**2)``,
    Nayfeh & Mook 1979, Sec. 5.2).
    """
    if state not in ("steady", "trivial"):
        raise DesignError(f"evaluate.state = {state!r}; allowed are 'steady' and 'trivial'")
    vals = _values(res, parameters)
    eps_v = vals.get(res.ordered.eps)
    if eps_v is None:
        raise DesignError(f"eigenvalues: no value for the small parameter {res.ordered.eps} (growth rate per unit t)")
    out: list[dict] = []
    if state == "steady":
        for st in steady_states(res, detuning_values, detuning=detuning, parameters=parameters, **search):
            ev = np.asarray(st.eigenvalues, complex)
            out.append({"detuning": st.detuning, "amplitudes": list(st.amplitudes), "eigenvalues": ev,
                        "growth_rate": float(eps_v * ev.real.max()), "stable": st.stable,
                        "stability": _stability_word(ev)})
        return out
    sig = _detuning_symbol(res, detuning)
    z0 = {z: 0 for z in res.cartesian_state}
    if any(sp.expand(e.subs(z0)) != 0 for e in res.cartesian):
        raise DerivationError("the trivial state p = q = 0 is not a fixed point of this case (forced): use state = 'steady'")
    _, j = _cart_functions(res, sig, vals)
    n = len(res.cartesian_state)
    for sv in np.atleast_1d(np.asarray(detuning_values, float)):
        extra = (sv,) if sig is not None else ()
        ev = np.linalg.eigvals(np.asarray(j(*np.zeros(n), *extra), float).reshape(n, n))
        out.append({"detuning": float(sv), "amplitudes": [0.0] * (n // 2), "eigenvalues": ev,
                    "growth_rate": float(eps_v * ev.real.max()), "stable": bool(ev.real.max() < 0),
                    "stability": _stability_word(ev)})
    return out


def _stability_word(ev: np.ndarray) -> str:
    """"stable", "unstable", or "neutral" (largest real part zero to 1e-10 of the spectrum: a centre,
    whose stability the order solved cannot decide)."""
    m = float(np.max(ev.real))
    tol = 1e-10 * (1.0 + float(np.max(np.abs(ev))))
    return "neutral" if abs(m) <= tol else ("stable" if m < 0 else "unstable")


def evaluate_request(res: SolvabilityResult, request: dict) -> MMSResponse:
    """Carry out one ``[[evaluate]]`` request (vocabulary in the module docstring and in
    ``docs/oscillator_files.md``)."""
    what = request.get("what")
    if what not in _KNOWN:
        raise DesignError(f"evaluate.what = {what!r}; allowed are {sorted(_KNOWN)}")
    params = request.get("parameters", {})
    if not isinstance(params, dict):
        raise DesignError(f"evaluate.parameters = {params!r} must be a table name = value")
    _check_overrides(res, params)
    mode = request.get("mode")
    if mode is not None and (isinstance(mode, bool) or not isinstance(mode, int) or not 0 <= mode < len(res.a)):
        raise DesignError(f"evaluate.mode = {mode!r} must be a mode index in 0..{len(res.a) - 1}")
    dets = [s.name for s in res.detunings]
    sweeps = [k for k in request if k in dets]
    if len(sweeps) > 1:
        raise DesignError(f"evaluate: sweeps of several detunings {sweeps}; sweep one, give the others in parameters")
    sweep_key = sweeps[0] if sweeps else None
    allowed = {"what", "parameters"} | _KEYS[what] | (set(dets) if what in _SWEEPS else set())
    extra = sorted(set(request) - allowed)
    if extra:
        raise DesignError(f"evaluate: unknown key(s) {extra} for what = {what!r}; allowed are {sorted(allowed)}")
    a_max = _positive_number(request, "a_max") if "a_max" in request else None
    search_points = _positive_number(request, "search_points", True, 1, 1e6) if "search_points" in request else 2000
    search = {}
    if "starts" in request:
        search["starts"] = _positive_number(request, "starts", True, 0, 10000)
    if "radius" in request:
        search["radius"] = _positive_number(request, "radius")
    if "seed" in request:
        search["seed"] = _positive_number(request, "seed", True, -1, 2**32)
    rel = None
    if what in ("frequency_response", "peak", "folds") or (what == "backbone" and res.gamma):
        rel = FrequencyResponseRelation.from_solvability(res, mode=mode)
    if what in _SWEEPS and sweep_key is None:
        example = dets[0] if dets else "sigma"
        raise DesignError(f"evaluate: {what} needs a sweep of the detuning {dets}, e.g. "
                          f"{example} = {{from = -1, to = 1, points = 201}} (or a list of values)")
    data: dict[str, Any] = {}
    if what == "frequency_response":
        grid = _grid(request[sweep_key], sweep_key)
        data = rel.amplitudes(grid, params)
        data["sigma_grid"] = grid
        try:
            data["backbone_a"] = np.linspace(0, max(float(np.max(data["a"])) if data["a"].size else 1.0, 1e-12), 100)
            data["backbone_sigma"] = rel.backbone_sigma(data["backbone_a"], params)
        except (DerivationError, ValueError, ArithmeticError, TypeError):  # backbone not available: not plotted
            pass
        if len(rel.branches) == 2:
            try:
                data["fold_points"] = rel.folds(params, points=search_points, a_max=a_max)
                data["peak"] = rel.peak(params)
            except DerivationError:
                pass
    elif what == "steady_states":
        grid = _grid(request[sweep_key], sweep_key)
        data = {"states": steady_states(res, grid, detuning=sweep_key, parameters=params, **search), "sigma_grid": grid}
    elif what == "eigenvalues":
        grid = _grid(request[sweep_key], sweep_key)
        data = {"states": slow_flow_eigenvalues(res, grid, state=request.get("state", "steady"), detuning=sweep_key,
                                                parameters=params, **search),
                "detuning": sweep_key, "time_unit": f"growth_rate per unit t; eigenvalues per unit {res.T1} = "
                                                   f"{res.ordered.eps}*t"}
    elif what == "backbone":
        if "a" in request:
            a = _grid(request["a"], "a")
        elif "amplitudes" in request:
            a = _grid(request["amplitudes"], "amplitudes")
        else:
            raise DesignError("evaluate: backbone needs amplitudes: a = {from, to, points} or amplitudes = [...]")
        vals = _values(res, params)
        r = mode or 0
        expr = res.backbone(r).subs({k: v for k, v in vals.items()})
        left = expr.free_symbols - {res.a[r]}
        if left:
            raise DesignError(f"backbone: no value for {sorted(s.name for s in left)}")
        f = sp.lambdify(res.a[r], expr, "numpy", dummify=True)
        data = {"a": a, "frequency": np.asarray(f(a), float) * np.ones_like(a)}
        if rel is not None:
            data["sigma"] = rel.backbone_sigma(a, params)
    elif what == "peak":
        data = rel.peak(params)
        if a_max is not None and data["a"] > a_max:
            raise DerivationError(f"the peak amplitude {data['a']:.6g} is above a_max = {a_max:g}")
    elif what == "folds":
        data = {"folds": rel.folds(params, points=search_points, a_max=a_max)}
    elif what == "stability_boundaries":
        data = stability_boundaries(res, detuning=request.get("detuning"), parameters=params)
        if data["degenerate"] and res.order == 1 and res.requested_order is None:
            # automatic order met a double root where stability does not change: go to second order
            res2 = solvability_conditions(res.system, res.case, order=2, hard_excitation=res.hard_excitation)
            data = stability_boundaries(res2, detuning=request.get("detuning"), parameters=params)
            data["notes"].insert(0, "first order degenerate (a double root where the stability does not change): "
                                    "derived again at second order")
    elif what == "first_order_solution":
        data = res.first_order_solution(parameters=params)
    out = MMSResponse(res, what, dict(request), data, rel)
    if "plot" in request:
        out.plot(request["plot"])
    return out


def standalone_latex(body: str, title: str) -> str:
    """``body`` (a derivation fragment) as a complete document that compiles with pdflatex and the
    standard packages (``mms FILE --latex``)."""
    t = title.replace("\\", "/").replace("_", r"\_").replace("&", r"\&").replace("%", r"\%").replace("#", r"\#")
    return ("\\documentclass[10pt,a4paper]{article}\n\\usepackage[T1]{fontenc}\n\\usepackage[utf8]{inputenc}\n"
            "\\usepackage{lmodern}\n\\usepackage[margin=2cm]{geometry}\n\\usepackage{amsmath,amssymb}\n"
            "\\allowdisplaybreaks\n\\begin{document}\n\\section*{" + t + "}\n" + body + "\n\\end{document}\n")
