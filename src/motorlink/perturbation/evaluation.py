"""The ``[[evaluate]]`` requests of an oscillator file and their results (``motorlink mms FILE``).

:func:`evaluate_request` carries out one request (the vocabulary is in
:mod:`motorlink.perturbation.response` and ``docs/oscillator_files.md``) with the one-mode
relations of :mod:`.response` and the many-mode steady states of :mod:`.steady_states`;
:class:`MMSResponse` is its result, with ``.plot()``, ``.to_frame()`` and ``summary()``.
:func:`standalone_latex` wraps a LaTeX body into a complete document.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from ..errors import DerivationError, DesignError
from .mms import SolvabilityResult, solvability_conditions
from .response import FrequencyResponseRelation, _values
from .steady_states import (
    SteadyState,
    slow_flow_eigenvalues,
    stability_boundaries,
    steady_states,
)

__all__ = ["MMSResponse", "evaluate_request", "standalone_latex"]


# ---------------------------------------------------------------- results
@dataclass(frozen=True)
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


def evaluate_request(res: SolvabilityResult, request: dict) -> MMSResponse:
    """Carry out one ``[[evaluate]]`` request (vocabulary in the module docstring and in
    ``docs/oscillator_files.md``)."""
    what, params, mode, sweep_key, a_max, search_points, search = _checked_request(res, request)
    rel = None
    if what in ("frequency_response", "peak", "folds") or (what == "backbone" and res.gamma):
        rel = FrequencyResponseRelation.from_solvability(res, mode=mode)
    if what in _SWEEPS and sweep_key is None:
        dets = [d.name for d in res.detunings]
        example = dets[0] if dets else "sigma"
        raise DesignError(f"evaluate: {what} needs a sweep of the detuning {dets}, e.g. "
                          f"{example} = {{from = -1, to = 1, points = 201}} (or a list of values)")
    data: dict[str, Any] = {}
    if what == "frequency_response":
        data = _frequency_response_data(rel, _grid(request[sweep_key], sweep_key), params, search_points, a_max)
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
        data = _backbone_data(res, request, params, mode, rel)
    elif what == "peak":
        data = rel.peak(params)
        if a_max is not None and data["a"] > a_max:
            raise DerivationError(f"the peak amplitude {data['a']:.6g} is above a_max = {a_max:g}")
    elif what == "folds":
        data = {"folds": rel.folds(params, points=search_points, a_max=a_max)}
    elif what == "stability_boundaries":
        data = _stability_boundaries_data(res, request.get("detuning"), params)
    elif what == "first_order_solution":
        data = res.first_order_solution(parameters=params)
    out = MMSResponse(res, what, dict(request), data, rel)
    if "plot" in request:
        out.plot(request["plot"])
    return out


def _checked_request(res: SolvabilityResult, request: dict
                     ) -> tuple[str, dict, int | None, str | None, float | None, int, dict[str, Any]]:
    """The checked keys of one request: ``(what, parameters, mode, swept detuning, a_max,
    search_points, steady-state search options)``; every wrong key raises a DesignError."""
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
    return what, params, mode, sweep_key, a_max, search_points, search


def _frequency_response_data(rel: FrequencyResponseRelation, grid: np.ndarray, params: dict, search_points: int,
                             a_max: float | None) -> dict[str, Any]:
    """Amplitudes with stability over the sweep, the backbone (where it exists) and, for two
    branches, the folds and the peak."""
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
    return data


def _backbone_data(res: SolvabilityResult, request: dict, params: dict, mode: int | None,
                   rel: FrequencyResponseRelation | None) -> dict[str, Any]:
    """Free-oscillation frequency at the requested amplitudes (and the detuning with a phase)."""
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
    return data


def _stability_boundaries_data(res: SolvabilityResult, detuning: str | None, params: dict) -> dict[str, Any]:
    """:func:`stability_boundaries`; a degenerate first order chosen automatically is derived
    again at second order."""
    data = stability_boundaries(res, detuning=detuning, parameters=params)
    if data["degenerate"] and res.order == 1 and res.requested_order is None:
        # automatic order met a double root where stability does not change: go to second order
        res2 = solvability_conditions(res.system, res.case, order=2, hard_excitation=res.hard_excitation)
        data = stability_boundaries(res2, detuning=detuning, parameters=params)
        data["notes"].insert(0, "first order degenerate (a double root where the stability does not change): "
                                "derived again at second order")
    return data


def standalone_latex(body: str, title: str) -> str:
    """``body`` (a derivation fragment) as a complete document that compiles with pdflatex and the
    standard packages (``mms FILE --latex``)."""
    t = title.replace("\\", "/").replace("_", r"\_").replace("&", r"\&").replace("%", r"\%").replace("#", r"\#")
    return ("\\documentclass[10pt,a4paper]{article}\n\\usepackage[T1]{fontenc}\n\\usepackage[utf8]{inputenc}\n"
            "\\usepackage{lmodern}\n\\usepackage[margin=2cm]{geometry}\n\\usepackage{amsmath,amssymb}\n"
            "\\allowdisplaybreaks\n\\begin{document}\n\\section*{" + t + "}\n" + body + "\n\\end{document}\n")
