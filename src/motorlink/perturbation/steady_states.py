"""Steady states of the slow flow of any number of modes, their stability, and the
stability boundaries of the trivial solution (paper Section 3, the modulation equations of
Eq. (36) in Cartesian form).

Takes a :class:`~motorlink.perturbation.mms.SolvabilityResult` and gives

* :func:`steady_states` - fixed points of the Cartesian slow flow (Newton from many starts)
  with their stability;
* :func:`stability_boundaries` - detunings where the trivial solution changes stability
  (real crossings ``det J = 0`` and complex-pair crossings by Routh-Hurwitz; e.g. the
  Mathieu transition curves);
* :func:`slow_flow_eigenvalues` - the slow-flow eigenvalues and growth rates at states.

One-mode relations (frequency response, backbone, folds) are in :mod:`.response`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np
import sympy as sp

from ..errors import DerivationError, DesignError
from .mms import SolvabilityResult
from .oscillators import to_exact
from .response import _detuning_symbol, _excitation, _values

__all__ = ["SteadyState", "slow_flow_eigenvalues", "stability_boundaries", "steady_states"]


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
    notes: list[str] = []
    det, roots = _determinant_roots(J0, sig, eps, res.order, notes)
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
    candidates = _crossing_candidates(coeffs, hurwitz, sig, left, notes)
    Jf = sp.lambdify(sig, Jnum, "numpy", dummify=True) if not left else None
    found, degenerate = _checked_crossings(candidates, Jf, n, sig, exc, res.order, abs(float(vals.get(eps, 0.0))),
                                           notes)
    kept_roots = _reported_roots(roots, vals, sig, found, order=res.order, left=bool(left), exc=exc, eps=eps)
    return {"detuning": sig, "determinant": det, "roots": kept_roots, "values": found,
            "excitation_symbol": exc_sym, "notes": notes, "hurwitz": hurwitz, "degenerate": degenerate,
            "order": res.order}


def _determinant_roots(J0: sp.Matrix, sig: sp.Symbol, eps: sp.Symbol, order: int,
                       notes: list[str]) -> tuple[sp.Expr, list[sp.Expr]]:
    """``det J`` of the trivial state and its roots in the detuning (real crossings); at second
    order without the 1/eps roots of reconstitution and truncated to the order solved."""
    det = sp.factor(sp.expand(J0.det()))
    roots = sp.solve(det, sig) if det.has(sig) else []
    # simplified for display when small (simplify of a large quartic root costs seconds, adds nothing)
    roots = [sp.simplify(r) if sp.count_ops(r) <= 60 else r for r in roots]
    if order == 2:
        # reconstitution gives extra roots of size 1/eps, outside the validity of the expansion
        kept = []
        for r in roots:
            lim = sp.limit(r, eps, 0, "+")
            if lim.is_finite is False or lim.has(sp.oo, sp.zoo, -sp.oo):
                notes.append(f"root {sp.sstr(r)} dropped: it grows like 1/eps (outside the expansion)")
                continue
            kept.append(r)
        roots = kept
        trunc = [_truncate_in_eps(r, eps, order) for r in roots]
        if any(sp.expand(t - r) != 0 for t, r in zip(trunc, roots)):
            notes.append(f"roots truncated to O({eps}**{order - 1}) in the detuning (the order solved)")
        roots = trunc
    return det, roots


def _crossing_candidates(coeffs: list[sp.Expr], hurwitz: sp.Expr, sig: sp.Symbol, left: set[sp.Symbol],
                         notes: list[str]) -> list[tuple[float, str, sp.Expr | None]]:
    """Real detunings where ``c_n = 0`` (a real eigenvalue through 0) or ``Delta_(n-1) = 0``
    (a complex pair through the imaginary axis), from the polynomials at the parameter values."""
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
    return candidates


def _checked_crossings(candidates: list[tuple[float, str, sp.Expr | None]], Jf: Callable | None, n: int,
                       sig: sp.Symbol, exc: Callable | None, order: int, eps_val: float,
                       notes: list[str]) -> tuple[list[dict], bool]:
    """The candidates that are crossings at the parameter values: the largest real part of the
    eigenvalues ~0 there, and whether it changes sign across (``changes_stability``)."""
    def max_re(x: float) -> tuple[float, np.ndarray]:
        ev = np.linalg.eigvals(np.asarray(Jf(x), dtype=float).reshape(n, n))
        return float(ev.real.max()), ev

    found: list[dict] = []
    degenerate = False
    scale = 1.0 + float(np.abs(np.asarray(Jf(0.0), dtype=float)).max()) if Jf else 1.0
    for x, kind, _ in sorted(candidates, key=lambda c: c[0]):
        if any(abs(x - f[sig.name]) <= 1e-9 * (1 + abs(x)) for f in found):
            continue
        if order >= 2 and eps_val > 0 and abs(x) * eps_val > 0.5:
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
                         if order == 1 else f"{sig.name} = {x:.6g}: no change of stability")
        found.append(entry)
    return found, degenerate


def _reported_roots(roots: list[sp.Expr], vals: dict, sig: sp.Symbol, found: list[dict], *, order: int, left: bool,
                    exc: Callable | None, eps: sp.Symbol) -> list[sp.Expr]:
    """The symbolic roots of ``det J`` that are crossings found (or cannot be evaluated); at
    second order the real crossings take the truncated root's value (``found`` is updated)."""
    # symbolic roots of det J that are crossings, with their values in order
    sym_vals = []
    for r in roots:
        rv = r.subs({k: v for k, v in vals.items() if k != sig})
        c = complex(rv) if not rv.free_symbols else None
        sym_vals.append(c)
    if order >= 2 and not left:
        # report the truncated symbolic root's value (the reconstituted J carries higher-order junk)
        ev_eps = abs(float(vals.get(eps, 0.0)))
        tol = max(1e-7, 10 * ev_eps ** order)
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
    return kept_roots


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
