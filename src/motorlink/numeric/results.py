"""Result objects of the periodic-steady-state solvers.

:class:`PeriodicOrbit` (one orbit), :class:`FrequencyResponse` (a branch from continuation, with
its special points) and :class:`Backbone` (nonlinear normal mode).  Each keeps its inputs, prints a
summary, has ``.plot()`` (drawn by :mod:`motorlink.reports.plotting.response`), ``.to_frame()``
and ``save``/``load`` (one ``.npz`` with a JSON header).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from motorlink.errors import DesignError
from motorlink.numeric.floquet import drop_trivial, is_stable, stability_label

__all__ = ["PeriodicOrbit", "SpecialPoint", "FrequencyResponse", "Backbone"]


def _finite_or_none(v) -> float | None:
    """JSON-safe number: None for NaN and inf."""
    v = float(v)
    return v if np.isfinite(v) else None


def _save_npz(path: str | Path, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> Path:
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_suffix(".npz")
    np.savez(path, _meta=np.array(json.dumps(meta)), **arrays)
    return path


def _load_npz(path: str | Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    with np.load(Path(path), allow_pickle=False) as z:
        meta = json.loads(str(z["_meta"]))
        arrays = {k: z[k] for k in z.files if k != "_meta"}
    return meta, arrays


@dataclass(frozen=True, eq=False)
class PeriodicOrbit:
    """One periodic orbit.

    Attributes
    ----------
    problem : PeriodicProblem or None (after load)
    params : dict
    method : str
    period : float
    t, x : ndarray
        Samples over one period (``x[i]`` at ``t[i]``; last sample = first).
    first_harmonic, peak_to_peak : ndarray (nx)
        Amplitude of the first harmonic of the response period, and peak-to-peak, per state.
    multipliers : ndarray (complex)
        Floquet multipliers (trivial ones of autonomous orbits included).
    error_estimate : float
    autonomous : bool
    solution : ndarray
        The discretisation's unknown vector (for warm starts).
    """

    problem: Any
    params: dict
    method: str
    period: float
    t: np.ndarray
    x: np.ndarray
    first_harmonic: np.ndarray
    peak_to_peak: np.ndarray
    multipliers: np.ndarray
    error_estimate: float = float("nan")
    autonomous: bool = False
    solution: np.ndarray | None = None

    @property
    def stable(self) -> bool:
        """Asymptotic stability from the multipliers (trivial multiplier removed if autonomous)."""

        m = drop_trivial(self.multipliers) if self.autonomous else self.multipliers
        return is_stable(m)

    @property
    def stability(self) -> str:
        """Readable stability label."""

        m = drop_trivial(self.multipliers) if self.autonomous else self.multipliers
        return stability_label(m)

    def harmonics(self, count: int = 8) -> np.ndarray:
        """Complex amplitudes (count+1, nx) of harmonics 0..count of the period: x ~ Re sum c_k e^{ik w t}."""
        m = len(self.t) - 1
        F = np.fft.rfft(self.x[:m], axis=0) / m
        F[1:] *= 2
        return F[: count + 1]

    def summary(self) -> str:
        """Period, stability, parameters, error estimate and the amplitudes of each state, as text."""
        names = self.problem.state_names if self.problem is not None else tuple(f"x{i}" for i in range(len(self.first_harmonic)))
        lines = [f"PeriodicOrbit ({self.method}), period T = {self.period:.8g}, {self.stability}",
                 "  params: " + ", ".join(f"{k}={v:g}" for k, v in self.params.items()),
                 f"  error estimate: {self.error_estimate:.2e}",
                 "  state        first harmonic   peak-to-peak"]
        for nm, a, p in zip(names, self.first_harmonic, self.peak_to_peak):
            lines.append(f"  {nm:<12s} {a:14.8g} {p:14.8g}")
        lines.append("  multipliers: " + ", ".join(f"{m:.6g}" for m in self.multipliers[:8]))
        return "\n".join(lines)

    __str__ = summary

    def to_frame(self):
        """Samples as a DataFrame (column ``t`` and one per state)."""
        import pandas as pd

        names = self.problem.state_names if self.problem is not None else tuple(f"x{i}" for i in range(self.x.shape[1]))
        df = pd.DataFrame(self.x, columns=list(names))
        df.insert(0, "t", self.t)
        return df

    def plot(self, path=None, *, states=None):
        """Time history and phase portrait; written to ``path`` if given. Returns the figure."""
        from motorlink.reports.plotting.response import plot_orbit

        return plot_orbit(self, path=path, states=states)

    def save(self, path) -> Path:
        """Write the orbit to an ``.npz`` file (arrays + JSON metadata); returns the path. Read it with :meth:`load`."""
        meta = {"type": "PeriodicOrbit", "params": self.params, "method": self.method, "period": self.period,
                "error_estimate": self.error_estimate, "autonomous": self.autonomous,
                "state_names": list(self.problem.state_names) if self.problem is not None else None}
        arrays = {"t": self.t, "x": self.x, "first_harmonic": self.first_harmonic,
                  "peak_to_peak": self.peak_to_peak, "multipliers": self.multipliers}
        if self.solution is not None:
            arrays["solution"] = self.solution
        return _save_npz(path, meta, arrays)

    @classmethod
    def load(cls, path) -> "PeriodicOrbit":
        """The orbit saved by :meth:`save` at ``path`` (without its problem); DesignError if the file holds another type."""
        meta, a = _load_npz(path)
        if meta.get("type") != "PeriodicOrbit":
            raise DesignError(f"{path}: holds a {meta.get('type')!r}, not a PeriodicOrbit")
        return cls(None, meta["params"], meta["method"], meta["period"], a["t"], a["x"], a["first_harmonic"],
                   a["peak_to_peak"], a["multipliers"], meta["error_estimate"], meta["autonomous"], a.get("solution"))


@dataclass(frozen=True, eq=False)
class SpecialPoint:
    """A located special point of a branch (fold, peak, branch_point, period_doubling, neimark_sacker).

    ``coordinate`` is the state whose first-harmonic amplitude peaks there (peaks only).
    """

    kind: str
    parameter: float
    index: int
    first_harmonic: np.ndarray
    multipliers: np.ndarray | None = None
    solution: np.ndarray | None = None
    tangent: np.ndarray | None = None
    coordinate: int | None = None

    def __str__(self) -> str:
        c = self.coordinate or 0
        return f"{self.kind} at {self.parameter:.10g} (amplitude {self.first_harmonic[c]:.8g})"


@dataclass(eq=False)
class FrequencyResponse:
    """A branch of periodic orbits (frequency-response curve or other one-parameter branch).

    Attributes
    ----------
    parameter_name : str
    parameter : ndarray (npts)
    first_harmonic, peak_to_peak : ndarray (npts, nx)
    multipliers : ndarray (npts, nm) complex, or None
    stable : ndarray of bool (npts)
    special_points : list of SpecialPoint
    status : {"success", "inaccurate", "incomplete", "unchecked", "max_points", "failed"}
        ``"success"`` only when the branch covers the requested range and its error estimate is
        within ``ContinuationOptions.error_tolerance``; ``"inaccurate"``: the estimate exceeds it;
        ``"incomplete"``: the requested range is not covered (see ``stop_reason``).
    message : str
    stop_reason : str
        Why continuation stopped: ``"reached_end"``, ``"reached_amplitude"``, ``"turned_back"``,
        ``"left_range"``, ``"closed_loop"``, ``"max_points"``, ``"failed"``.
    requested_range, covered_range : (float, float)
        The parameter range asked for and the one the points actually cover.
    error_estimates : ndarray (npts)
        Per-point discretisation error estimate (collocation defect between the nodes, harmonic
        balance truncation estimate; NaN for shooting).
    accuracy : dict or None
        The branch's error estimate from the refined-discretisation check (``estimate``,
        ``tolerance``, ``method``, ``points``).
    coordinates : tuple of int
        States whose peaks were located.
    method : str
    solutions, tangents : ndarray (npts, n+1)
    problem, discretization, options : inputs (None after load)
    """

    parameter_name: str
    parameter: np.ndarray
    first_harmonic: np.ndarray
    peak_to_peak: np.ndarray
    multipliers: np.ndarray | None
    stable: np.ndarray
    special_points: list = field(default_factory=list)
    status: str = "success"
    message: str = ""
    method: str = ""
    solutions: np.ndarray | None = None
    tangents: np.ndarray | None = None
    problem: Any = None
    discretization: Any = None
    options: Any = None
    state_names: tuple = ()
    lam_range: tuple = (-np.inf, np.inf)
    stop_reason: str = ""
    requested_range: tuple = (-np.inf, np.inf)
    covered_range: tuple = (-np.inf, np.inf)
    error_estimates: np.ndarray | None = None
    accuracy: dict | None = None
    coordinates: tuple = (0,)

    @classmethod
    def from_points(cls, disc, pts, specials, status, message, options) -> "FrequencyResponse":
        """Assemble a response from the continuation's points, special points, status and options (used by the continuation)."""
        lam = np.array([p["w"][-1] for p in pts])
        a1 = np.array([p["a1"] for p in pts])
        ptp = np.array([p["ptp"] for p in pts])
        if pts and pts[0]["mult"] is not None:
            nm = max(len(p["mult"]) for p in pts)
            mult = np.full((len(pts), nm), np.nan + 0j)
            for i, p in enumerate(pts):
                mult[i, : len(p["mult"])] = p["mult"]
            stable = np.all(~(np.abs(mult) > 1 + 1e-6), axis=1)  # is_stable of each point (NaN = padding)
        else:
            mult, stable = None, np.ones(len(pts), dtype=bool)
        lo = min(lam) if len(lam) else -np.inf
        hi = max(lam) if len(lam) else np.inf
        return cls(disc.parameter or "period", lam, a1, ptp, mult, stable, list(specials), status, message,
                   disc.method, np.array([p["w"] for p in pts]), np.array([p["t"] for p in pts]),
                   disc.problem, disc, options, tuple(disc.problem.state_names), (lo, hi))

    @property
    def success(self) -> bool:
        """The requested range is covered and the error estimate is within tolerance."""
        return self.status == "success"

    @property
    def error_estimate(self) -> float:
        """The branch's error estimate (refined check; else the largest per-point estimate)."""
        if self.accuracy is not None:
            return float(self.accuracy["estimate"])
        if self.error_estimates is not None and len(self.error_estimates):
            return float(np.max(self.error_estimates))
        return float("nan")

    def peaks(self) -> dict[str, list]:
        """Located peaks per state name: ``{name: [SpecialPoint, ...]}`` for every requested coordinate."""
        names = self.state_names or tuple(f"x{i}" for i in range(self.first_harmonic.shape[1]))
        out: dict[str, list] = {names[c]: [] for c in self.coordinates}
        for s in self.points_of("peak"):
            out.setdefault(names[s.coordinate or 0], []).append(s)
        return out

    def points_of(self, kind: str) -> list:
        """Special points of one kind."""
        return [s for s in self.special_points if s.kind == kind]

    @property
    def folds(self) -> list:
        """The fold (saddle-node) points of the branch."""
        return self.points_of("fold")

    def peak(self, coordinate: int = 0) -> tuple[float, float]:
        """``(parameter, amplitude)`` of the largest first-harmonic amplitude of ``coordinate``."""
        i = int(np.argmax(self.first_harmonic[:, coordinate]))
        return float(self.parameter[i]), float(self.first_harmonic[i, coordinate])

    def orbit(self, i: int):
        """The PeriodicOrbit at point i (needs the discretisation: not after load)."""
        if self.discretization is None:
            raise DesignError("orbit(): this FrequencyResponse was loaded from disk; it has no discretisation")
        return self.discretization.orbit(self.solutions[i])

    def __len__(self) -> int:
        return len(self.parameter)

    def summary(self) -> str:
        """Points, parameter range, status, and the peak and folds of each coordinate, as text."""
        lines = [f"FrequencyResponse ({self.method}) in {self.parameter_name}: {len(self)} points, "
                 f"{self.parameter.min():.6g} .. {self.parameter.max():.6g}; status {self.status}: {self.message}"]
        names = self.state_names or tuple(f"x{i}" for i in range(self.first_harmonic.shape[1]))
        if len(self):
            for c in self.coordinates:
                pk = self.peak(c)
                lines.append(f"  peak of {names[c]}: amplitude {pk[1]:.8g} at {pk[0]:.8g}")
            lines.append(f"  unstable points: {int(np.sum(~self.stable))}")
        if self.accuracy is not None:
            lines.append(f"  error estimate {self.accuracy['estimate']:.2e} (tolerance {self.accuracy['tolerance']:.0e}, "
                         f"{self.accuracy['method']} at {len(self.accuracy['points'])} points)")
        for s in self.special_points:
            of = f" of {names[s.coordinate]}" if s.coordinate is not None and len(self.coordinates) > 1 else ""
            lines.append(f"  {s.kind}{of}{str(s)[len(s.kind):]}")
        return "\n".join(lines)

    __str__ = summary

    def to_frame(self):
        """One row per point: parameter, amplitudes of each state, stability, max |multiplier|."""
        import pandas as pd

        names = self.state_names or tuple(f"x{i}" for i in range(self.first_harmonic.shape[1]))
        data = {self.parameter_name: self.parameter}
        for j, nm in enumerate(names):
            data[f"{nm}_first_harmonic"] = self.first_harmonic[:, j]
            data[f"{nm}_peak_to_peak"] = self.peak_to_peak[:, j]
        data["stable"] = self.stable
        if self.multipliers is not None:
            data["max_abs_multiplier"] = np.nanmax(np.abs(self.multipliers), axis=1)
        kinds = [""] * len(self)
        for s in self.special_points:
            kinds[s.index] = s.kind
        data["special"] = kinds
        return pd.DataFrame(data)

    def plot(self, path=None, *, coordinate: int = 0, amplitude: str = "first_harmonic", ax=None):
        """Amplitude vs parameter: stable solid, unstable dashed, special points marked."""
        from motorlink.reports.plotting.response import plot_frequency_response

        return plot_frequency_response(self, path=path, coordinate=coordinate, amplitude=amplitude, ax=ax)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (CLI ``--json``)."""
        return {
            "parameter_name": self.parameter_name, "method": self.method, "status": self.status,
            "message": self.message, "parameter": self.parameter.tolist(),
            "first_harmonic": self.first_harmonic.tolist(), "peak_to_peak": self.peak_to_peak.tolist(),
            "stable": self.stable.tolist(), "state_names": list(self.state_names),
            "floquet_multipliers": (None if self.multipliers is None else
                                    [[[float(m.real), float(m.imag)] for m in row] for row in np.asarray(self.multipliers)]),
            "special_points": [{"kind": s.kind, "type": s.kind, "parameter": s.parameter, "index": s.index,
                                "first_harmonic": np.asarray(s.first_harmonic).tolist(),
                                **({"coordinate": s.coordinate, "state": self.state_names[s.coordinate]}
                                   if s.coordinate is not None and self.state_names else {})}
                               for s in self.special_points],
            "success": self.success, "stop_reason": self.stop_reason,
            "requested_range": [float(v) for v in self.requested_range],
            "covered_range": [float(v) for v in self.covered_range],
            "error_estimate": _finite_or_none(self.error_estimate),
            "error_tolerance": None if self.accuracy is None else self.accuracy["tolerance"],
            "accuracy_check": None if self.accuracy is None else {
                "method": self.accuracy["method"], "points": [[a, b] for a, b in self.accuracy["points"]]},
            "error_estimates": (None if self.error_estimates is None
                                else [_finite_or_none(v) for v in self.error_estimates]),
        }

    def save(self, path) -> Path:
        """Write the response to an ``.npz`` file (arrays + JSON metadata); returns the path. Read it with :meth:`load`."""
        meta = self.to_dict()
        for k in ("parameter", "first_harmonic", "peak_to_peak", "stable", "floquet_multipliers", "error_estimates"):
            meta.pop(k)
        meta["type"] = type(self).__name__
        meta.update(self._extra_meta())
        arrays = {"parameter": self.parameter, "first_harmonic": self.first_harmonic,
                  "peak_to_peak": self.peak_to_peak, "stable": self.stable}
        if self.multipliers is not None:
            arrays["multipliers"] = self.multipliers
        if self.error_estimates is not None:
            arrays["error_estimates"] = self.error_estimates
        return _save_npz(path, meta, arrays)

    def _extra_meta(self) -> dict[str, Any]:
        return {}

    @classmethod
    def load(cls, path) -> "FrequencyResponse":
        """The response (or backbone) saved by :meth:`save` at ``path``; DesignError if the file holds another type."""
        meta, a = _load_npz(path)
        if meta.get("type") not in ("FrequencyResponse", "Backbone"):
            raise DesignError(f"{path}: holds a {meta.get('type')!r}, not a FrequencyResponse")
        sps = [SpecialPoint(s["kind"], s["parameter"], s["index"], np.array(s["first_harmonic"]),
                            coordinate=s.get("coordinate")) for s in meta["special_points"]]
        acc = meta.get("accuracy_check")
        obj = cls(meta["parameter_name"], a["parameter"], a["first_harmonic"], a["peak_to_peak"],
                  a.get("multipliers"), a["stable"].astype(bool), sps, meta["status"], meta["message"],
                  meta["method"], state_names=tuple(meta["state_names"]), stop_reason=meta.get("stop_reason", ""),
                  requested_range=tuple(meta.get("requested_range", (-np.inf, np.inf))),
                  covered_range=tuple(meta.get("covered_range", (-np.inf, np.inf))),
                  error_estimates=a.get("error_estimates"),
                  accuracy=None if acc is None else {"estimate": meta["error_estimate"], "tolerance": meta["error_tolerance"],
                                                     "method": acc["method"], "points": [tuple(p) for p in acc["points"]]})
        if isinstance(obj, Backbone):
            obj.linear_frequency = meta.get("linear_frequency", float("nan"))
            obj.mode = meta.get("mode", 0)
        return obj


@dataclass(eq=False)
class Backbone(FrequencyResponse):
    """Backbone curve: ``parameter`` is the response frequency ``2 pi / T`` of the free oscillation."""

    linear_frequency: float = float("nan")
    mode: int = 0

    @classmethod
    def from_response(cls, frc: FrequencyResponse, *, linear_frequency: float, mode: int) -> "Backbone":
        """The backbone of ``mode`` from a period continuation ``frc`` (parameter T turned into the frequency 2 pi/T)."""
        T = frc.parameter
        obj = cls(**{k: getattr(frc, k) for k in FrequencyResponse.__dataclass_fields__})
        obj.parameter_name = "frequency"
        obj.parameter = 2 * np.pi / T
        obj.special_points = [s for s in frc.special_points if s.kind not in ("fold", "peak")]
        obj.stable = np.ones(len(T), dtype=bool)
        obj.linear_frequency = linear_frequency
        obj.mode = mode
        return obj

    def _extra_meta(self) -> dict[str, Any]:
        return {"linear_frequency": self.linear_frequency, "mode": self.mode}

    def summary(self) -> str:
        """Mode, linear frequency, frequency range, largest amplitude and status, as one line."""
        return (f"Backbone of mode {self.mode + 1} (counted from 1; index mode={self.mode}) (linear frequency {self.linear_frequency:.8g}): {len(self)} points, "
                f"frequency {self.parameter.min():.6g} .. {self.parameter.max():.6g}, max amplitude "
                f"{self.first_harmonic[:, 0].max():.6g}; status {self.status}")

    __str__ = summary
