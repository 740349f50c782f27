"""Result of the continuation of quasi-periodic tori: :class:`QuasiPeriodicBranch`.

One point per torus of the branch: the parameter, the two base frequencies, the 2-D Fourier
coefficients, the Floquet exponents (Hill's method on the 2-D basis), stability, the amplitude of
every spectral line ``k0 Omega0 + k1 Omega1`` (labelled by :mod:`.spectral_lines`), the
peak-to-peak and RMS of each state over the torus.  ``to_dict()`` / ``to_json()`` follow the
JSON of the periodic :class:`~motorlink.numeric.results.FrequencyResponse` (same keys where the
meaning is the same: ``parameter_name``, ``method``, ``status``, ``message``, ``parameter``,
``peak_to_peak``, ``stable``, ``state_names``, ``special_points``, ``success``, ``stop_reason``,
``requested_range``, ``covered_range``, ``error_estimate`` (the largest), ``error_tolerance``,
``error_estimates`` (per point)), with the torus-specific ``frequencies``, ``lines``,
``line_amplitudes``, ``floquet_exponents`` (instead of multipliers) and ``coefficients`` added.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from motorlink.errors import DesignError
from motorlink.numeric.quasi_periodic import QuasiPeriodicResponse, synthesize
from motorlink.numeric.spectral_lines import combination_label, parse_label

__all__ = ["QuasiPeriodicBranch", "TorusSpecialPoint"]

METHOD = "quasi_periodic_harmonic_balance"


@dataclass(frozen=True, eq=False)
class TorusSpecialPoint:
    """A located special point of a torus branch: ``fold`` or ``stability_change``.

    ``mechanism`` of a stability change: ``"single"`` when the number of exponents with positive
    real part changes by one (a self-conjugate exponent family, the torus analogue of a real
    multiplier leaving the unit circle: branch point or torus doubling), ``"pair"`` when it changes
    by two (a complex pair of families: secondary Hopf, a 3-torus is born); "" for folds.
    """

    kind: str
    parameter: float
    index: int
    exponents: np.ndarray | None = None
    mechanism: str = ""

    def __str__(self) -> str:
        ex = "" if self.exponents is None else (
            " (exponents " + ", ".join(f"{z.real:.4g}{z.imag:+.4g}i" for z in self.exponents) + ")")
        mech = f" [{self.mechanism}]" if self.mechanism else ""
        return f"{self.kind}{mech} at {self.parameter:.10g}{ex}"


def _torus_stats(indices, coef, nfine: int) -> tuple[np.ndarray, np.ndarray]:
    """Peak-to-peak (sup - inf over a fine torus grid: a quasi-periodic orbit is dense on it) and RMS."""
    X = np.array([synthesize(indices, cf, (nfine, nfine)) for cf in coef])  # (points, grid, nx) by FFT
    ptp = X.max(axis=1) - X.min(axis=1)
    rms = np.sqrt(coef[:, 0] ** 2 + 0.5 * np.sum(coef[:, 1:] ** 2, axis=1))
    return ptp, rms


@dataclass(frozen=True, eq=False)
class QuasiPeriodicBranch:
    """A branch of quasi-periodic tori from :func:`motorlink.numeric.qp_continuation.continue_torus`.

    Attributes
    ----------
    parameter_name : str
    parameter : ndarray (npts)
    frequency_names : (str, str)
        Names of the base frequencies Omega_0, Omega_1.
    frequencies : ndarray (npts, 2)
    indices : ndarray (nk, 2)
        Multi-indices k of the lines (first (0, 0)).
    coefficients : ndarray (npts, 2 nk - 1, nx)
    exponents : ndarray (npts, nx) complex or None
        Floquet exponents, largest real part first (real parts = Lyapunov exponents of the torus).
    stable : ndarray of bool (npts)
    error_estimate : ndarray (npts)
        Harmonic-balance residual on a finer grid relative to max |x'|.
    trace_defect : ndarray (npts) or None
        Error estimate of the exponents (``|sum Re lambda - <tr J>|``).
    peak_to_peak, rms : ndarray (npts, nx)
    special_points : tuple of TorusSpecialPoint
    status : {"success", "inaccurate", "max_points", "failed"}
        ``"inaccurate"``: the range is covered but the error estimate exceeds the tolerance.
    message : str
    state_names : tuple of str
    harmonics : int
    problem : PeriodicProblem or None (after loading)
    params : dict
        The other parameters of the branch.
    tied : dict or None
        Parameters moved with the continuation parameter, name -> factor (``p = factor * lam``).
    requested_range : (float, float)
        The parameter range asked for (the points cover ``covered_range``).
    error_tolerance : float
        The largest error estimate of a ``"success"``.
    stop_reason : {"reached_end", "max_points", "failed"}
    """

    parameter_name: str
    parameter: np.ndarray
    frequency_names: tuple
    frequencies: np.ndarray
    indices: np.ndarray
    coefficients: np.ndarray
    exponents: np.ndarray | None
    stable: np.ndarray
    error_estimate: np.ndarray
    trace_defect: np.ndarray | None
    peak_to_peak: np.ndarray
    rms: np.ndarray
    special_points: tuple = ()
    status: str = "success"
    message: str = ""
    state_names: tuple = ()
    harmonics: int = 0
    problem: Any = None
    params: dict | None = None
    tied: dict | None = None
    requested_range: tuple = ()
    error_tolerance: float = float("nan")
    stop_reason: str = ""

    @classmethod
    def from_points(cls, hb, parameter: str, pts: list, specials: list, status: str, message: str,
                    p0: np.ndarray, tied: dict | None = None) -> "QuasiPeriodicBranch":
        """Assemble a branch from the torus continuation's points and special points (used by the continuation)."""
        pr = hb.problem
        j = pr.index(parameter)
        W = np.array([q["w"] for q in pts])
        lam = W[:, -1]
        coef = W[:, :-1].reshape(len(pts), hb.K, hb.nx)
        pvs = []
        for lv in lam:
            pv = p0.copy()
            pv[j] = lv
            for i, f in (tied or {}).items():
                pv[i] = f * lv
            pvs.append(pv)
        freqs = np.array([hb.frequencies(pv) for pv in pvs])
        if pts and pts[0]["ex"] is not None:
            ex = np.array([q["ex"].exponents for q in pts])
            stable = np.max(ex.real, axis=1) < 0
            td = np.array([q["ex"].trace_defect for q in pts])
        else:
            ex, td = None, None
            stable = np.ones(len(pts), dtype=bool)
        err = np.array([hb.error_estimate(W[i, :-1], pvs[i]) for i in range(len(pts))])
        ptp, rms = _torus_stats(hb.idx, coef, 2 * max(hb.M0, hb.M1))
        tied_names = {pr.param_names[i] for i in (tied or {})}
        others = {k: float(v) for k, v in zip(pr.param_names, p0) if k != parameter and k not in tied_names}
        return cls(parameter, lam, tuple(pr.torus_frequencies), freqs, hb.idx.copy(), coef, ex, stable, err, td,
                   ptp, rms, tuple(specials), status, message, tuple(pr.state_names), hb.H, pr, others,
                   {pr.param_names[i]: float(f) for i, f in (tied or {}).items()} or None)

    # ------------------------------------------------------------------ access
    def __len__(self) -> int:
        return len(self.parameter)

    @property
    def success(self) -> bool:
        """True unless the continuation failed."""
        return self.status != "failed"

    @property
    def covered_range(self) -> tuple[float, float]:
        """(min, max) of the continuation parameter over the branch (NaN, NaN when empty)."""
        return (float(self.parameter.min()), float(self.parameter.max())) if len(self) else (float("nan"),) * 2

    @property
    def folds(self) -> list:
        """The fold points of the branch."""
        return [s for s in self.special_points if s.kind == "fold"]

    def _line_index(self, line) -> int:
        k = parse_label(line, self.frequency_names) if isinstance(line, str) else tuple(int(v) for v in line)
        if len(k) != 2:
            raise DesignError(f"line {line!r}: need two integers (k0, k1) or a label such as 'Omega0 - Omega1'")
        for i, kk in enumerate(self.indices):
            if tuple(kk) == k or tuple(-kk) == k:
                return i
        raise DesignError(f"line {line!r} = {k}: not in the truncation |k0| + |k1| <= {self.harmonics}")

    def line_amplitude(self, line, state: int = 0) -> np.ndarray:
        """Amplitude of one spectral line along the branch.

        ``line`` is ``(k0, k1)`` or a label such as ``"Omega0"``, ``"Omega0 - Omega1"``.
        """
        i = self._line_index(line)
        if i == 0:
            return np.abs(self.coefficients[:, 0, state])
        return np.hypot(self.coefficients[:, 2 * i - 1, state], self.coefficients[:, 2 * i, state])

    def line_labels(self) -> list[str]:
        """Label of each line of ``indices`` (sign by the frequencies of the first point)."""
        W = self.frequencies[0] if len(self) else np.ones(2)
        return [combination_label(tuple(int(v) for v in k), self.frequency_names, frequency=float(k @ W))
                for k in self.indices]

    def line_amplitudes(self) -> np.ndarray:
        """Amplitudes (npts, nk, nx) of all lines."""
        c = self.coefficients
        return np.concatenate([np.abs(c[:, :1]), np.hypot(c[:, 1::2], c[:, 2::2])], axis=1)

    def torus(self, i: int) -> QuasiPeriodicResponse:
        """The QuasiPeriodicResponse at point i (also after loading: it needs only the coefficients)."""
        params = dict(self.params or {})
        params[self.parameter_name] = float(self.parameter[i])
        for nm, f in (self.tied or {}).items():
            params[nm] = f * float(self.parameter[i])
        ex = None if self.exponents is None else self.exponents[i]
        return QuasiPeriodicResponse(self.problem, params, tuple(map(float, self.frequencies[i])), self.indices,
                                     self.coefficients[i], float(self.error_estimate[i]), ex)

    def max_real_exponent(self) -> np.ndarray | None:
        """Largest real part of the torus exponents at each point, or None when stability was not computed."""
        return None if self.exponents is None else np.max(self.exponents.real, axis=1)

    # ----------------------------------------------------------------- output
    def summary(self) -> str:
        """Points, parameter range, status, base frequencies and amplitudes, as text."""
        n = len(self)
        lines = [f"QuasiPeriodicBranch (2-D harmonic balance, H = {self.harmonics}) in {self.parameter_name}: "
                 f"{n} points, {self.parameter.min():.6g} .. {self.parameter.max():.6g}; status {self.status}: "
                 f"{self.message}",
                 f"  base frequencies {self.frequency_names[0]}, {self.frequency_names[1]}: "
                 f"{self.frequencies[0, 0]:.6g}, {self.frequencies[0, 1]:.6g} at the start"]
        if n:
            i = int(np.argmax(self.peak_to_peak[:, 0]))
            nm = self.state_names[0] if self.state_names else "x0"
            lines.append(f"  largest peak-to-peak of {nm}: {self.peak_to_peak[i, 0]:.8g} at {self.parameter[i]:.8g}")
            amps = self.line_amplitudes()[i, :, 0]
            labs = self.line_labels()
            top = np.argsort(-amps)[:5]
            lines.append("  its largest lines: " + ", ".join(f"{labs[k]}: {amps[k]:.4g}" for k in top))
            lines.append(f"  max error estimate {np.max(self.error_estimate):.2e}")
            if self.exponents is not None:
                lines.append(f"  unstable points: {int(np.sum(~self.stable))}; exponent check "
                             f"(sum Re = <tr J>) max defect {np.max(self.trace_defect):.1e}")
        for s in self.special_points:
            lines.append(f"  {s}")
        return "\n".join(lines)

    __str__ = summary

    def to_frame(self):
        """One row per point: parameter, frequencies, per state peak-to-peak, RMS and the lines at
        Omega0 and Omega1, stability, max Re exponent, special point kind."""
        import pandas as pd

        names = self.state_names or tuple(f"x{i}" for i in range(self.coefficients.shape[2]))
        data: dict[str, Any] = {self.parameter_name: self.parameter}
        for k, fn in enumerate(self.frequency_names):
            if fn != self.parameter_name:
                data[fn] = self.frequencies[:, k]
        for j, nm in enumerate(names):
            data[f"{nm}_peak_to_peak"] = self.peak_to_peak[:, j]
            data[f"{nm}_rms"] = self.rms[:, j]
            for fn, k in zip(self.frequency_names, ((1, 0), (0, 1))):
                data[f"{nm}_{fn}"] = self.line_amplitude(k, j)
        data["stable"] = self.stable
        if self.exponents is not None:
            data["max_real_exponent"] = self.max_real_exponent()
        data["error_estimate"] = self.error_estimate
        kinds = [""] * len(self)
        for s in self.special_points:
            kinds[s.index] = s.kind
        data["special"] = kinds
        return pd.DataFrame(data)

    def plot(self, path=None, *, coordinate: int = 0, amplitude: str = "peak_to_peak", ax=None):
        """Amplitude vs parameter (stable solid, unstable dashed, special points marked).

        ``amplitude`` is ``"peak_to_peak"``, ``"rms"`` or a line label (``"Omega0 - Omega1"``).
        """
        from motorlink.reports.plotting.quasi_periodic import plot_quasi_periodic_branch

        return plot_quasi_periodic_branch(self, path=path, coordinate=coordinate, amplitude=amplitude, ax=ax)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (CLI ``--json``), in the style of ``FrequencyResponse.to_dict``."""
        return {
            "type": "QuasiPeriodicBranch",
            "parameter_name": self.parameter_name, "method": METHOD, "status": self.status,
            "message": self.message, "harmonics": self.harmonics,
            "parameter": self.parameter.tolist(),
            "frequency_names": list(self.frequency_names), "frequencies": self.frequencies.tolist(),
            "lines": [{"k": [int(k[0]), int(k[1])], "label": lab} for k, lab in zip(self.indices, self.line_labels())],
            "line_amplitudes": self.line_amplitudes().tolist(),
            "peak_to_peak": self.peak_to_peak.tolist(), "rms": self.rms.tolist(),
            "stable": self.stable.tolist(), "state_names": list(self.state_names),
            "floquet_exponents": (None if self.exponents is None else
                                  [[[float(z.real), float(z.imag)] for z in row] for row in self.exponents]),
            "exponent_trace_defect": None if self.trace_defect is None else self.trace_defect.tolist(),
            "success": self.success, "stop_reason": self.stop_reason,
            "requested_range": [float(v) for v in self.requested_range],
            "covered_range": list(self.covered_range),
            "error_estimate": float(np.max(self.error_estimate)) if len(self) else None,
            "error_tolerance": float(self.error_tolerance) if np.isfinite(self.error_tolerance) else None,
            "error_estimates": self.error_estimate.tolist(),
            "params": dict(self.params or {}), "tied": dict(self.tied or {}),
            "coefficients": self.coefficients.tolist(),
            "special_points": [{"kind": s.kind, "type": s.kind, "parameter": s.parameter, "index": s.index,
                                "mechanism": s.mechanism,
                                "peak_to_peak": self.peak_to_peak[s.index].tolist()} for s in self.special_points],
        }

    def to_json(self, **kw) -> str:
        """The branch as JSON text (:meth:`to_dict`; keyword arguments go to ``json.dumps``)."""
        return json.dumps(self.to_dict(), **kw)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "QuasiPeriodicBranch":
        """Inverse of :meth:`to_dict` (no problem attached)."""
        if d.get("type") != "QuasiPeriodicBranch":
            raise DesignError(f"holds a {d.get('type')!r}, not a QuasiPeriodicBranch")
        ex = d["floquet_exponents"]
        exa = None if ex is None else np.array([[complex(a, b) for a, b in row] for row in ex])
        idx = np.array([ln["k"] for ln in d["lines"]], dtype=int)
        sps = tuple(TorusSpecialPoint(s["kind"], float(s["parameter"]), int(s["index"]),
                                      None if exa is None else exa[int(s["index"])], s.get("mechanism", ""))
                    for s in d["special_points"])
        td = d.get("exponent_trace_defect")
        return cls(d["parameter_name"], np.array(d["parameter"]), tuple(d["frequency_names"]),
                   np.array(d["frequencies"]), idx, np.array(d["coefficients"]), exa,
                   np.array(d["stable"], dtype=bool), np.array(d["error_estimates"]),
                   None if td is None else np.array(td), np.array(d["peak_to_peak"]), np.array(d["rms"]), sps,
                   d["status"], d["message"], tuple(d["state_names"]), int(d["harmonics"]), None, d.get("params"),
                   d.get("tied") or None, tuple(d.get("requested_range") or ()),
                   float("nan") if d.get("error_tolerance") is None else float(d["error_tolerance"]),
                   d.get("stop_reason", ""))

    def save(self, path, *, overwrite: bool = False) -> Path:
        """Write the JSON of :meth:`to_dict` (refuses to overwrite an existing file unless asked)."""
        path = Path(path)
        if path.exists() and not overwrite:
            raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")
        path.write_text(self.to_json())
        return path

    @classmethod
    def load(cls, path) -> "QuasiPeriodicBranch":
        """The branch written as JSON (:meth:`to_json`) at ``path``."""
        return cls.from_dict(json.loads(Path(path).read_text()))
