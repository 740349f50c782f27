"""Steady states, frequency response, backbone and stability from the modulation equations.

Takes a :class:`~motorlink.perturbation.mms.SolvabilityResult` (paper Section 3: the
multiple-scales solvability conditions of Eq. (36) for one resonance case) and gives

* :class:`FrequencyResponseRelation` - for one mode with one phase ``gamma``: the
  steady-state amplitude-frequency relation ``R(a, sigma) = 0`` (``cos gamma`` and
  ``sin gamma`` eliminated), its branches ``sigma(a)``, backbone, peak, fold (jump)
  points, and stability from the eigenvalues of the polar Jacobian; evaluated by
  lambdified NumPy functions (1000 points in a few milliseconds);
* in :mod:`.steady_states`: :func:`~.steady_states.steady_states` - fixed points of the
  Cartesian slow flow of any number of modes (Newton from many starts) with their stability;
  :func:`~.steady_states.stability_boundaries` - detunings where the trivial solution changes
  stability (e.g. the Mathieu transition curves); :func:`~.steady_states.slow_flow_eigenvalues`;
* in :mod:`.evaluation`: :class:`~.evaluation.MMSResponse` - an evaluated result with ``.plot()``
  and ``.to_frame()``; :func:`~.evaluation.evaluate_request` - one ``[[evaluate]]`` request of an
  oscillator file (``motorlink mms FILE`` prints them: :func:`motorlink.cli.commands.mms.mms_command`).

The module was one file of 1,146 lines; it is split along its three jobs: one mode (here),
many modes (:mod:`.steady_states`), the requests of an oscillator file (:mod:`.evaluation`).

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

import numpy as np
import sympy as sp

from ..errors import DerivationError, DesignError
from . import derivation_cache as _dcache
from .mms import SolvabilityResult
from .oscillators import to_exact

__all__ = ["FrequencyResponseRelation"]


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
@dataclass(frozen=True)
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
    def from_solvability(cls, res: SolvabilityResult, mode: int | None = None, detuning: str | None = None, *,
                         cache: bool = True) -> "FrequencyResponseRelation":
        """Eliminate ``gamma`` from the polar steady-state equations of one mode.

        ``cache`` (default True) reads a relation derived before from the same polar equations,
        mode and detuning from the disk cache (:mod:`.derivation_cache`) and stores a new one;
        False derives and stores nothing.
        """
        if not cache:
            return cls._eliminate(res, mode, detuning)
        key = _dcache.response_key(res, mode, detuning)
        hit = _dcache.load_response(key, res, cls)
        if hit is not None:
            return hit
        rel = cls._eliminate(res, mode, detuning)
        _dcache.store_response(key, rel)
        return rel

    @classmethod
    def _eliminate(cls, res: SolvabilityResult, mode: int | None, detuning: str | None) -> "FrequencyResponseRelation":
        """The derivation of :meth:`from_solvability` (no cache)."""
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
        """The peak: largest amplitude at which the two branches sigma(a) meet.

        Kept per parameter values (the relation is immutable): a later stage asking for the peak
        an earlier one found gets it without the root search again."""
        vals = _values(self.solvability, parameters)
        key = ("peak", frozenset(vals.items()))
        if key not in self._fn:
            self._fn[key] = self._peak(vals)
        return dict(self._fn[key])

    def _peak(self, vals: dict) -> dict[str, float]:
        if len(self.branches) != 2:
            raise DerivationError("the peak needs a relation quadratic in the detuning (two branches)")
        poly = sp.Poly(self.relation, self.detuning)
        c2, c1, c0 = [sp.expand(c) for c in poly.all_coeffs()]
        disc = self._discriminant(vals)
        real = self._junctions(vals)
        if real.size == 0:
            raise DerivationError("the frequency response has no peak (the branches never meet)")
        ap = float(real.max())
        dfun = sp.lambdify(self.amplitude, disc, "numpy", dummify=True)  # numpy only: no scipy import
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
        key = ("discriminant", frozenset(vals.items()))
        if key not in self._fn:
            self._fn[key] = self._discriminant_of(vals)
        return self._fn[key]

    def _discriminant_of(self, vals: dict):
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
