"""``motorlink mms FILE --verify``: every multiple-scales answer of a file checked by the numerics.

For each ``[[evaluate]]`` request of an oscillator file, the multiple-scales result
(:mod:`motorlink.perturbation`, paper Section 3) is set beside the numeric engine's answer on
the same equations at the file's eps (:mod:`motorlink.numeric`: collocation, pseudo-arclength
continuation, Floquet multipliers), with their difference:

* ``frequency_response``, ``peak``, ``folds``: the continuation branch in the excitation
  frequency of the resonance relation; the peak (amplitude, frequency) and the fold
  (jump) points. The amplitude compared is the harmonic of the response at the natural
  frequency (harmonic 1 for primary, 3 for ``3 Omega ~ w0`` ...);
* ``backbone``: the numeric backbone (nonlinear normal mode) against ``omega(a)``;
* ``stability_boundaries``: the excitation value where the largest Floquet multiplier of
  the trivial (or hard-forced period-1) orbit crosses the unit circle, found near each
  multiple-scales boundary;
* ``eigenvalues`` with ``state = "trivial"``: the Floquet exponent ``ln|mu|/T`` against the
  growth rate ``eps max Re(lambda)``.

A sub-harmonic response (``Omega ~ m omega``, one oscillator) is checked by Newton on the
period-m orbit started from the numeric period-1 orbit plus the multiple-scales free
oscillation; ``steady_states`` (any number of modes) by Newton on the period-m orbit from the
multiple-scales fixed point. Kinds the numeric engine cannot express here
(``first_order_solution``, eigenvalues of non-trivial states) are listed as such. A difference is flagged when it exceeds ``3 eps**order`` (relative for amplitudes; in
detuning units ``(Omega - Omega_r)/eps``, relative to ``max(1, |sigma|)``, for frequencies):
a first-order expansion is wrong by O(eps), a second-order one by O(eps**2)
(docs/validation.md gives the measured constants, 0.5-1.5).

This module is the glue between the two engines (they do not import each other).
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp
from scipy.optimize import brentq

from ..equations import TIME, load_oscillator_file
from ..errors import ConvergenceError, DerivationError, DesignError
from ..perturbation import (
    FrequencyResponseRelation,
    WeaklyNonlinearSystem,
    evaluate_request,
    solvability_conditions,
)
from ..perturbation.oscillators import to_exact

__all__ = ["VerifyRow", "VerifyReport", "verify_file", "FLAG_FACTOR"]

#: A difference above ``FLAG_FACTOR * eps**order`` (in the units of each row) is flagged.
FLAG_FACTOR = 3.0


@dataclass(frozen=True)
class VerifyRow:
    """One compared number.

    ``difference`` is in ``unit``: "relative" (``(numeric - mms)/|mms|``) or "detuning"
    (``(numeric - mms)/eps`` of a frequency, i.e. in units of the detuning sigma);
    ``allowed`` is the flag threshold in the same unit.
    """

    evaluate: int
    what: str
    quantity: str
    mms: float
    numeric: float
    difference: float
    unit: str
    allowed: float
    flagged: bool


@dataclass(frozen=True)
class VerifyReport:
    """The comparison of one file (see the module docstring)."""

    path: str
    eps: float
    order: int
    rows: list[VerifyRow] = field(default_factory=list)
    skipped: list[tuple[int, str, str]] = field(default_factory=list)

    @property
    def flagged(self) -> list[VerifyRow]:
        """The rows whose difference exceeds the expected order of the method."""
        return [r for r in self.rows if r.flagged]

    def to_dict(self) -> dict[str, Any]:
        """Rows, requests not verified (with the reason) and the number flagged, for JSON."""
        return {"file": self.path, "eps": self.eps, "order": self.order, "flag_factor": FLAG_FACTOR,
                "rows": [asdict(r) for r in self.rows],
                "not_verified": [{"evaluate": i, "what": w, "why": why} for i, w, why in self.skipped],
                "flagged": len(self.flagged)}

    def to_json(self) -> str:
        """:meth:`to_dict` as JSON text."""
        return json.dumps(self.to_dict(), indent=2)

    def to_frame(self):
        """The rows as a pandas DataFrame."""
        import pandas as pd

        return pd.DataFrame([asdict(r) for r in self.rows])

    def summary(self) -> str:
        """One line per compared number, then the requests not verified."""
        lines = [f"verify {self.path}: multiple scales (order {self.order}) vs numerics at eps = {self.eps:g}; "
                 f"flagged when |difference| > {FLAG_FACTOR:g}*eps**{self.order} = "
                 f"{FLAG_FACTOR * self.eps ** self.order:.3g} (relative, or x max(1, |sigma|) in detuning units)"]
        for r in self.rows:
            lines.append(f"  evaluate[{r.evaluate}] {r.what} {r.quantity}: mms {r.mms:.8g}  numeric {r.numeric:.8g}  "
                         f"difference {r.difference:+.3g} ({r.unit})" + ("  FLAGGED" if r.flagged else ""))
        for i, w, why in self.skipped:
            lines.append(f"  evaluate[{i}] {w}: not verified: {why}")
        lines.append(f"  {len(self.rows)} number(s) compared, {len(self.flagged)} flagged")
        return "\n".join(lines)

    __str__ = summary


# ------------------------------------------------------------------ helpers
class _Skip(Exception):
    """The numeric engine cannot express this request (the message says why)."""


def _numeric():
    import motorlink.numeric as mn  # the numeric engine, imported only by this glue module

    return mn


def _values(res, request: dict) -> dict:
    vals = dict(res.system.parameters)
    for k, v in (request.get("parameters") or {}).items():
        vals[sp.Symbol(k, real=True)] = float(v)
    return vals


def _relation_of(res, sig: sp.Symbol):
    """``(X, expr)``: the relation that holds the detuning (``Omega = w0 + eps*sigma``)."""
    for s, e in res.ordered.relations:
        if e.has(sig):
            return s, e
    raise _Skip(f"no resonance relation holds the detuning {sig}")


def _excitation_map(res, sig, vals):
    X, e = _relation_of(res, sig)
    ex = sp.lambdify(sig, e.xreplace({k: v for k, v in vals.items() if k != sig}), "numpy", dummify=True)
    return X, (lambda s: float(ex(s)))


def _row(i, what, quantity, mms, num, unit, eps, order, scale=1.0) -> VerifyRow:
    if unit == "relative":
        diff = (num - mms) / abs(mms) if mms != 0 else num - mms
        allowed = FLAG_FACTOR * eps ** order
    else:  # a frequency, in detuning units
        diff = (num - mms) / eps
        allowed = FLAG_FACTOR * eps ** order * max(1.0, abs(scale))
    return VerifyRow(i, what, quantity, float(mms), float(num), float(diff), unit, float(allowed),
                     bool(not abs(diff) <= allowed))


def _is_frequency(res, X: sp.Symbol) -> bool:
    """Whether ``X`` multiplies t inside a cos/sin of the equations."""
    for eq in res.system.equations:
        for f in eq.atoms(sp.cos, sp.sin):
            if f.args[0].has(TIME) and sp.diff(f.args[0], TIME).has(X):
                return True
    return False


def _params_for(problem, eps: float, vals: dict, skip: set, res=None, det: dict | None = None) -> dict:
    """Parameter values for the numeric problem: the file's (and overrides), eps, and the values of
    symbols defined by other relations (``w2 = 2*w1 + eps*sigma1``), which the numeric engine would
    otherwise set to 1.0. A defined symbol that depends on an unknown (the swept detuning) is refused."""
    names = set(problem.param_names)
    out = {}
    for k, v in vals.items():
        if k.name in names and k.name not in skip:
            out[k.name] = float(v)
    if "eps" in names:
        out["eps"] = eps
    if res is not None:
        exact = {k: to_exact(v) for k, v in vals.items()}
        exact[res.ordered.eps] = to_exact(eps)
        for s_, e_ in res.ordered.relations:
            if s_.name in skip or s_.name not in names:
                continue
            v = e_.xreplace({**exact, **(det or {})})
            if v.free_symbols:
                raise _Skip(f"the relation {s_} = {sp.sstr(e_)} depends on {sorted(z.name for z in v.free_symbols)}, "
                            "which has no value here; give it in the request's parameters")
            out[s_.name] = float(v)
    return out


# ------------------------------------------------------------------ frequency response, peak, folds
def _response_rows(i, what, path, res, request, eps, order, mn) -> list[VerifyRow]:
    mode = request.get("mode")
    rel = FrequencyResponseRelation.from_solvability(res, mode=mode)
    sig = rel.detuning
    vals = _values(res, request)
    X, exc = _excitation_map(res, sig, vals)
    if not _is_frequency(res, X):
        raise _Skip(f"{X} is not an excitation frequency of the equations (continuation needs one)")
    r = rel.mode
    om = float(res.ordered.omegas[r].xreplace({k: to_exact(v) for k, v in vals.items()}))
    X0 = exc(0.0)
    ratio = om / X0
    n = round(ratio)
    m = round(1 / ratio) if ratio > 0 else 0
    if n < 1 and m > 1 and abs(1 / ratio - m) <= 1e-9 * m:
        return _subharmonic_rows(i, what, path, res, rel, request, eps, order, mn, X, exc, m)
    if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
        raise _Skip(f"the response at omega = {om:g} is not a harmonic or a sub-harmonic of the excitation "
                    f"{X} = {X0:g}")
    params = request.get("parameters") or {}
    closed = len(rel.branches) == 2
    try:
        pk = rel.peak(params) if closed else None
    except DerivationError:
        pk = None
    folds = (rel.folds(params, a_max=request.get("a_max"), points=int(request.get("search_points", 2000)))
             if closed else [])
    if not closed and what != "frequency_response":
        raise _Skip(f"the relation has no closed-form branches (e.g. Lambda at the actual excitation): no {what} "
                    "to compare; the frequency_response amplitudes are compared instead")
    sigs = [f["sigma"] for f in folds] + ([pk["sigma"]] if pk else [])
    if what == "frequency_response":
        key = next(k for k in request if k == sig.name)
        spec = request[key]
        grid = (np.linspace(float(spec["from"]), float(spec["to"]), 3) if isinstance(spec, dict)
                else np.asarray(spec, float))
        lo, hi = float(np.min(grid)), float(np.max(grid))
        if sigs:
            lo, hi = min(lo, min(sigs) - 0.5), max(hi, max(sigs) + 0.5)
    else:
        if not sigs:
            raise _Skip("the multiple-scales response has no peak or fold to compare")
        span = max(1.0, max(sigs) - min(sigs))
        lo, hi = min(sigs) - span, max(sigs) + span
    problem = mn.problem_from_oscillator_file(path, frequency=X.name)
    p = _params_for(problem, eps, vals, {X.name}, res)
    rng = tuple(sorted((exc(lo), exc(hi))))
    frc = mn.frequency_response(problem, X.name, rng, params=p, coordinate=r,
                                options=mn.ContinuationOptions(step=0.02, max_step=0.05))
    if frc.status not in ("success",):
        note = f"continuation status {frc.status}: {frc.message}"
        if frc.status == "failed":
            raise _Skip(note)
    disc = frc.discretization
    state = r

    def amp(w):
        return float(abs(disc.harmonics(np.asarray(w, float), n)[n, state]))

    rows = []
    if pk is not None and what in ("frequency_response", "peak"):
        if n == 1 and frc.points_of("peak"):
            cand = [s for s in frc.points_of("peak") if s.coordinate in (None, state)]
            best = max(cand, key=lambda s: amp(s.solution))
            a_num, x_num = amp(best.solution), best.parameter
        else:
            amps = np.array([amp(w) for w in frc.solutions])
            j = int(np.argmax(amps))
            a_num, x_num = float(amps[j]), float(frc.parameter[j])
        rows.append(_row(i, what, "peak amplitude", pk["a"], a_num, "relative", eps, order))
        rows.append(_row(i, what, f"peak {X}", pk["excitation"], x_num, "detuning", eps, order, pk["sigma"]))
    if what == "frequency_response":
        rows += _single_valued_amplitudes(i, what, rel, params, exc, lo, hi, frc, amp, X, eps, order)
    if what in ("frequency_response", "folds") and closed:
        nf = sorted(frc.folds, key=lambda s: s.parameter)
        if len(nf) != len(folds):
            rows.append(VerifyRow(i, what, "number of folds", float(len(folds)), float(len(nf)),
                                  float(len(nf) - len(folds)), "count", 0.0, True))
        else:
            for k, (fm, fn) in enumerate(zip(folds, nf)):
                rows.append(_row(i, what, f"fold {k} amplitude", fm["a"], amp(fn.solution), "relative", eps, order))
                rows.append(_row(i, what, f"fold {k} {X}", fm["excitation"], fn.parameter, "detuning", eps, order,
                                 fm["sigma"]))
    return rows


def _single_valued_amplitudes(i, what, rel, params, exc, lo, hi, frc, amp, X, eps, order, count=5) -> list[VerifyRow]:
    """Amplitudes at ``count`` detunings where both engines have exactly one steady state."""
    rows = []
    lam = np.asarray(frc.parameter, float)
    for s in np.linspace(lo, hi, count + 2)[1:-1]:
        d = rel.amplitudes([s], params)
        x = exc(float(s))
        cross = np.nonzero((lam[:-1] - x) * (lam[1:] - x) <= 0)[0]
        if len(d["a"]) != 1 or len(cross) != 1:
            continue
        j = int(cross[0])
        w = np.array(frc.solutions[j], dtype=float)
        w[-1] = x
        try:
            w, _ = frc.discretization.solve_fixed(w)
        except ConvergenceError:
            continue
        rows.append(_row(i, what, f"amplitude at {X} = {x:.6g}", float(d["a"][0]), amp(w), "relative", eps, order))
    return rows


def _subharmonic_rows(i, what, path, res, rel, request, eps, order, mn, X, exc, m, count=4) -> list[VerifyRow]:
    """Sub-harmonic response (``Omega ~ m omega``) of one oscillator: Newton on the period-m orbit.

    The guess is the numeric period-1 orbit (the hard-forced response) plus the multiple-scales
    free oscillation ``a cos(Omega t/m + beta0)``, ``beta0 = gamma/c`` from ``gamma = c beta + s T1``
    at ``t = 0``; the amplitude compared is harmonic 1 of the period-m orbit (frequency Omega/m).
    An orbit that falls back to the period-1 response (harmonic 1 below 10 % of a) is flagged.
    """
    if what != "frequency_response" or res.ordered.n != 1:
        raise _Skip("sub-harmonic responses are verified for frequency_response of one oscillator only")
    key = next(k for k in request if k == rel.detuning.name)
    spec = request[key]
    grid = (np.linspace(float(spec["from"]), float(spec["to"]), 201) if isinstance(spec, dict)
            else np.asarray(spec, float))
    params = request.get("parameters") or {}
    d = rel.amplitudes(grid, params)
    nontrivial = [(s_, a_) for s_, a_, st_ in zip(d["sigma"], d["a"], d["stable"]) if st_ and a_ > 0]
    if not nontrivial:
        raise _Skip("the multiple-scales response has no stable non-trivial sub-harmonic state on the sweep")
    vals = _values(res, request)
    problem = mn.problem_from_oscillator_file(path, frequency=X.name)
    p = _params_for(problem, eps, vals, {X.name}, res)
    opts = mn.CollocationOptions(intervals=40, degree=5)
    d1 = mn.CollocationDiscretization(problem, X.name, params=p, options=opts).build()
    dm = mn.CollocationDiscretization(problem.with_subharmonic(m), X.name, params=p, options=opts).build()
    c = sp.expand(res.gamma_definitions[0]).coeff(res.beta[0])
    cg = sp.lambdify((rel.amplitude, rel.detuning), rel.cos_gamma.xreplace(
        {k: v for k, v in vals.items() if k not in (rel.amplitude, rel.detuning)}), "numpy", dummify=True)
    sg = sp.lambdify((rel.amplitude, rel.detuning), rel.sin_gamma.xreplace(
        {k: v for k, v in vals.items() if k not in (rel.amplitude, rel.detuning)}), "numpy", dummify=True)
    picks = [nontrivial[int(k)] for k in np.linspace(0, len(nontrivial) - 1, count).round().astype(int)]
    rows = []
    for s_, a_ in dict(picks).items():
        x = exc(float(s_))
        w1 = d1.initial_guess(x)
        w1, _ = d1.solve_fixed(w1)
        t1, X1 = d1.samples(w1, fine=True)
        T = float(d1.period(w1))
        gam = math.atan2(float(sg(a_, s_)), float(cg(a_, s_)))
        beta0 = gam / float(c)
        tau = np.linspace(0.0, 1.0, 40 * m * 5 + 1)
        t = tau * m * T
        base = np.column_stack([np.interp(np.mod(t, T), t1, X1[:, j], period=T) for j in range(X1.shape[1])])
        nu = x / m
        base[:, 0] += a_ * np.cos(nu * t + beta0)
        base[:, 1] += -a_ * nu * np.sin(nu * t + beta0)
        try:
            w, _ = dm.solve_fixed(dm.initial_guess(x, (tau, base)))
        except ConvergenceError:
            rows.append(VerifyRow(i, what, f"sub-harmonic amplitude at {X} = {x:.6g}", float(a_), float("nan"),
                                  float("nan"), "relative", 0.0, True))
            continue
        a_num = float(abs(dm.harmonics(w, 1)[1, 0]))
        if a_num < 0.1 * a_:
            rows.append(VerifyRow(i, what, f"sub-harmonic amplitude at {X} = {x:.6g} (Newton fell back to the "
                                  "period-1 orbit)", float(a_), a_num, float("nan"), "relative", 0.0, True))
            continue
        rows.append(_row(i, what, f"sub-harmonic amplitude at {X} = {x:.6g}", float(a_), a_num, "relative", eps,
                         order))
    return rows


def _steady_rows(i, what, path, res, request, eps, order, mn, count=3) -> list[VerifyRow]:
    """Fixed points of several modes: Newton on the numeric period-m orbit from the multiple-scales
    state ``u_r = p_r cos(W_r t) + q_r sin(W_r t)``, ``W_r = omega_r + eps nu_r`` (a rational multiple of
    the excitation frequency); each mode's amplitude against the harmonic W_r of the orbit."""
    from fractions import Fraction

    dets = [z.name for z in res.detunings]
    sweep = next((k for k in request if k in dets), None)
    sig = next(z for z in res.detunings if z.name == sweep)
    vals = _values(res, request)
    X, exc = _excitation_map(res, sig, vals)
    if not _is_frequency(res, X):
        raise _Skip(f"{X} is not an excitation frequency of the equations")
    states = [st_ for st_ in evaluate_request(res, request).data["states"]
              if st_.stable and all(a_ > 0 for a_ in st_.amplitudes)]
    if not states:
        states = [st_ for st_ in evaluate_request(res, request).data["states"] if st_.stable and max(st_.amplitudes) > 0]
    if not states:
        raise _Skip("no stable non-trivial fixed point on the sweep")
    picks = [states[int(k)] for k in np.unique(np.linspace(0, len(states) - 1, count).round().astype(int))]
    problem = mn.problem_from_oscillator_file(path, frequency=X.name)
    rows = []
    exact = {k: to_exact(v) for k, v in vals.items()}
    for st_ in picks:
        x = exc(st_.detuning)
        det = {sig: to_exact(st_.detuning)}
        p = _params_for(problem, eps, vals, {X.name}, res, det)
        W = []
        for r in range(res.ordered.n):
            om = res.ordered.omegas[r].xreplace({**exact, **det})
            om = om.xreplace({s_: e_.xreplace({**exact, **det}) for s_, e_ in res.ordered.relations})
            nu = sp.sympify(res.nu[r]).xreplace({**exact, **det})
            W.append(float(om + eps * nu))
        ratios = [Fraction(w / x).limit_denominator(12) for w in W]
        if any(abs(float(q) - w / x) > 1e-6 for q, w in zip(ratios, W)):
            raise _Skip(f"mode frequencies {W} are not rational multiples of {X} = {x:g}")
        m = 1
        for q in ratios:
            m = m * q.denominator // math.gcd(m, q.denominator)
        opts = mn.CollocationOptions(intervals=30 * m, degree=5)
        dm = mn.CollocationDiscretization(problem.with_subharmonic(m), X.name, params=p, options=opts).build()
        T = 2 * math.pi / x
        tau = np.linspace(0.0, 1.0, 60 * m + 1)
        t = tau * m * T
        n = res.ordered.n
        G = np.zeros((t.size, 2 * n))
        for r in range(n):
            G[:, r] = st_.p[r] * np.cos(W[r] * t) + st_.q[r] * np.sin(W[r] * t)
            G[:, n + r] = W[r] * (-st_.p[r] * np.sin(W[r] * t) + st_.q[r] * np.cos(W[r] * t))
        try:
            w, _ = dm.solve_fixed(dm.initial_guess(x, (tau, G)))
        except ConvergenceError:
            rows.append(VerifyRow(i, what, f"orbit at {X} = {x:.6g}", 0.0, float("nan"), float("nan"), "relative",
                                  0.0, True))
            continue
        kmax = max(int(q * m) for q in ratios)
        H = dm.harmonics(w, kmax)
        for r in range(n):
            k = int(ratios[r] * m)
            a_num = float(abs(H[k, r]))
            rows.append(_row(i, what, f"amplitude of {res.ordered.coordinates[r]} at {X} = {x:.6g}",
                             float(st_.amplitudes[r]), a_num, "relative", eps, order))
    return rows


# ------------------------------------------------------------------ backbone
def _backbone_rows(i, what, path, res, request, eps, order, mn) -> list[VerifyRow]:
    r = request.get("mode") or 0
    vals = _values(res, request)
    a_req = request.get("a", request.get("amplitudes"))
    if isinstance(a_req, dict):
        a_max = float(a_req["to"])
    elif isinstance(a_req, (list, tuple)) and a_req:
        a_max = float(max(a_req))
    else:
        raise _Skip("backbone needs amplitudes")
    if not a_max > 0:
        raise _Skip("the largest amplitude is not positive")
    problem = mn.problem_from_oscillator_file(path)
    p = _params_for(problem, eps, vals, set(), res)
    bb = mn.backbone(problem, mode=r, amplitude_max=a_max, coordinate=r, params=p)
    expr = res.backbone(r).xreplace({k: v for k, v in vals.items() if k != res.ordered.eps})
    expr = expr.xreplace({res.ordered.eps: eps})
    f = sp.lambdify(res.a[r], expr, "numpy", dummify=True)
    a_num = np.asarray(bb.first_harmonic)[:, r] if np.ndim(bb.first_harmonic) == 2 else np.asarray(bb.first_harmonic)
    om0 = float(res.ordered.omegas[r].xreplace({k: to_exact(v) for k, v in vals.items()}))
    rows = []
    for target in (0.5 * a_max, a_max):
        j = int(np.argmin(np.abs(a_num - target)))
        a = float(a_num[j])
        if a <= 0:
            continue
        w_mms = float(f(a))
        rows.append(_row(i, what, f"frequency at a = {a:.4g}", w_mms, float(bb.parameter[j]), "detuning", eps, order,
                         (w_mms - om0) / eps))
    return rows


# ------------------------------------------------------------------ Floquet: trivial orbit
def _floquet(problem, X: str, params: dict, mn, forced: bool):
    disc = mn.CollocationDiscretization(problem, X, params=params,
                                        options=mn.CollocationOptions(intervals=24, degree=5)).build()
    state = {"w": None}

    def multipliers(x: float) -> tuple[np.ndarray, float]:
        w = np.zeros(disc.n + 1) if state["w"] is None else state["w"].copy()
        w[-1] = x
        if forced:
            w, _ = disc.solve_fixed(w)
            state["w"] = w
        return disc.multipliers(w), float(disc.period(w))

    return multipliers


def _boundary_rows(i, what, path, res, request, eps, order, mn) -> list[VerifyRow]:
    data = evaluate_request(res, request).data
    sig = data["detuning"]
    vals = _values(res, request)
    X, exc = _excitation_map(res, sig, vals)
    forced = any(h != 0 for h in res.ordered.hard)
    problem = mn.problem_from_oscillator_file(path, frequency=X.name if _is_frequency(res, X) else None)
    p = _params_for(problem, eps, vals, {X.name}, res)
    mult = _floquet(problem, X.name, p, mn, forced)

    def g(x):
        m, _ = mult(x)
        return float(np.max(np.abs(m))) - 1.0 - 1e-9

    rows = []
    for v in data["values"]:
        if not v.get("changes_stability", True):
            continue
        s_m = v[sig.name]
        x_m = exc(s_m)
        width = max(1.0, abs(s_m)) * 0.5
        grid = sorted({exc(s_m + width * d) for d in np.linspace(-1, 1, 17)})
        gv = [g(x) for x in grid]
        brackets = [(grid[k], grid[k + 1]) for k in range(len(grid) - 1) if gv[k] * gv[k + 1] < 0]
        if not brackets:
            rows.append(VerifyRow(i, what, f"boundary near {X} = {x_m:.6g}", x_m, float("nan"), float("nan"),
                                  "detuning", 0.0, True))
            continue
        a, b = min(brackets, key=lambda br: abs(0.5 * (br[0] + br[1]) - x_m))
        x_n = brentq(g, a, b, xtol=1e-10)
        rows.append(_row(i, what, f"boundary {X}", x_m, x_n, "detuning", eps, order, s_m))
    return rows


def _growth_rows(i, what, path, res, request, eps, order, mn) -> list[VerifyRow]:
    if request.get("state", "steady") != "trivial":
        raise _Skip("growth rates of non-trivial steady states need their numeric orbits (not automated)")
    data = evaluate_request(res, request).data
    sig = next(s for s in res.detunings if s.name == data["detuning"])
    vals = _values(res, request)
    X, exc = _excitation_map(res, sig, vals)
    problem = mn.problem_from_oscillator_file(path, frequency=X.name if _is_frequency(res, X) else None)
    p = _params_for(problem, eps, vals, {X.name}, res)
    mult = _floquet(problem, X.name, p, mn, forced=any(h != 0 for h in res.ordered.hard))
    rows = []
    for st in data["states"]:
        m, T = mult(exc(st["detuning"]))
        rho = math.log(float(np.max(np.abs(m)))) / T
        rows.append(_row(i, what, f"growth rate at {sig} = {st['detuning']:.4g}", st["growth_rate"], rho,
                         "detuning", eps, order, st["growth_rate"] / eps))
    return rows


_VERIFY = {"frequency_response": _response_rows, "peak": _response_rows, "folds": _response_rows,
           "backbone": _backbone_rows, "stability_boundaries": _boundary_rows, "eigenvalues": _growth_rows,
           "steady_states": _steady_rows}
_NOT_EXPRESSIBLE = {
    "first_order_solution": "an expression, not a number (compare the harmonics of a numeric orbit by hand)",
}


def verify_file(path: str | Path, *, order: int | None = None, case: Any = None,
                hard_excitation: str | None = None) -> VerifyReport:
    """Compare every ``[[evaluate]]`` of an oscillator file with the numeric engine (module docstring).

    Raises
    ------
    DesignError
        The file has no value for ``eps`` (the numerics run at the file's eps), or a request is invalid.
    """
    mn = _numeric()
    f = load_oscillator_file(path)
    if "eps" not in f.parameters:
        raise DesignError(f"{path}: --verify runs the numerics at the file's eps; give parameters.eps a value")
    eps = float(f.parameters["eps"])
    system = WeaklyNonlinearSystem.from_file(f)
    if hard_excitation is None:
        hard_excitation = str(f.resonance.get("hard_excitation", "resonance"))
    res = solvability_conditions(system, case, order=order, hard_excitation=hard_excitation)
    report = VerifyReport(str(path), eps, res.order)
    if case is not None:
        report.skipped.append((-1, "case", "--case given: the numerics use the file's equations, the comparison "
                                           "holds for the case's relation"))
    for i, req in enumerate(f.evaluate):
        what = req.get("what")
        if what in _NOT_EXPRESSIBLE:
            report.skipped.append((i, what, _NOT_EXPRESSIBLE[what]))
            continue
        fn = _VERIFY.get(what)
        if fn is None:
            report.skipped.append((i, str(what), "unknown kind"))
            continue
        try:
            report.rows.extend(fn(i, what, str(path), res, req, eps, res.order, mn))
        except _Skip as exc:
            report.skipped.append((i, what, str(exc)))
        except (DerivationError, ConvergenceError) as exc:
            # the multiple-scales side has no such answer for this case, or a numeric solve failed: say so
            report.skipped.append((i, what, f"{type(exc).__name__}: {exc}"))
    return report
