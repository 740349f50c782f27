"""Interference (Campbell-type) diagram: speeds to avoid, from Eq. (37).

The design-level view of the resonance check (:mod:`.resonance`): the
excitation lines of Eq. (37) that move with the crank speed,

* ``k*Omega1`` (self-excitation harmonics, Eq. 32; super-harmonic resonance),
* ``Omega0`` (motor excitation, Eq. 33; primary resonance),
* ``|Omega0 ± k*Omega1|`` (combination resonance, item 5),

with k = 1..kmax, are drawn against the natural-frequency bands
``[min, max]`` of ``omega_r(phi1)`` over the crank cycle (Note 18), each band
widened by the relative tolerance.  Wherever a line lies inside a widened band
the crank speed is to be avoided.  ``Omega0`` is either fixed (a motor fed at a
fixed supply frequency with a gearbox) or given per speed.

The result, :class:`InterferenceDiagram`, gives the speed intervals, the
critical speeds (a line meeting a band's mid frequency) as a list and a
DataFrame, and draws itself with
:func:`motorlink.reports.plotting.resonance.plot_interference`.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from motorlink.errors import DesignError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from .forcing import ModalForcing


__all__ = [
    "ExcitationLine",
    "SpeedInterval",
    "CriticalSpeed",
    "InterferenceDiagram",
    "excitation_lines",
    "interference_diagram",
]


@dataclass(frozen=True)
class ExcitationLine:
    """An excitation frequency ``a0*Omega0 + k*Omega1`` (its absolute value).

    Attributes
    ----------
    name : str
        E.g. ``"10*Omega1"``, ``"Omega0"``, ``"Omega0 - 3*Omega1"``.
    a0 : int
        Coefficient of ``Omega0`` (0 or 1).
    k : int
        Coefficient of ``Omega1`` (may be negative).
    type : str
        The resonance type a crossing means (``"super-harmonic"``,
        ``"primary"``, ``"combination"``).
    """

    name: str
    a0: int
    k: int
    type: str

    def frequency_hz(self, crank_hz, omega0_hz) -> np.ndarray:
        """``|a0*Omega0 + k*Omega1|`` in Hz for arrays of crank speed (Hz) and Omega0 (Hz)."""
        return np.abs(self.a0 * np.asarray(omega0_hz, dtype=float) + self.k * np.asarray(crank_hz, dtype=float))


def _kname(k: int) -> str:
    return "Omega1" if abs(k) == 1 else f"{abs(k)}*Omega1"


def excitation_lines(kmax: int, *, with_omega0: bool = True) -> list[ExcitationLine]:
    """The lines ``k*Omega1`` (k = 1..kmax), ``Omega0`` and ``Omega0 ± k*Omega1``."""
    if not isinstance(kmax, (int, np.integer)) or isinstance(kmax, bool) or kmax < 1:
        raise DesignError(f"kmax: {kmax!r}, must be an integer >= 1 (N of Eq. 31)")
    lines = [ExcitationLine(_kname(k), 0, k, "super-harmonic") for k in range(1, kmax + 1)]
    if with_omega0:
        lines.append(ExcitationLine("Omega0", 1, 0, "primary"))
        for k in range(1, kmax + 1):
            lines.append(ExcitationLine("Omega0 + " + _kname(k), 1, k, "combination"))
            lines.append(ExcitationLine("Omega0 - " + _kname(k), 1, -k, "combination"))
    return lines


@dataclass(frozen=True)
class SpeedInterval:
    """Crank-speed interval (rpm) where a line lies in a widened mode band."""

    line: str
    type: str
    mode: int
    rpm_low: float
    rpm_high: float
    band_low_hz: float
    band_high_hz: float


@dataclass(frozen=True)
class CriticalSpeed:
    """Crank speed (rpm) where a line meets a band's mid frequency."""

    line: str
    type: str
    mode: int
    rpm: float
    frequency_hz: float


def _intervals(x: np.ndarray, g_lo: np.ndarray, g_hi: np.ndarray) -> list[tuple[float, float]]:
    """Sub-intervals of ``x`` where ``g_lo >= 0`` and ``g_hi >= 0`` (linear interpolation
    of the boundaries; exact for lines linear in ``x``)."""
    g = np.minimum(g_lo, g_hi)
    inside = g >= 0
    out: list[tuple[float, float]] = []
    i, n = 0, len(x)
    while i < n:
        if not inside[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and inside[j + 1]:
            j += 1
        lo = x[i] if i == 0 else _root(x, g_lo, g_hi, i - 1)
        hi = x[j] if j == n - 1 else _root(x, g_lo, g_hi, j)
        out.append((float(lo), float(hi)))
        i = j + 1
    return out


def _root(x, g_lo, g_hi, q) -> float:
    """Boundary between samples q and q+1: where the binding constraint crosses 0."""
    cands = []
    for g in (g_lo, g_hi):
        if (g[q] >= 0) != (g[q + 1] >= 0):
            t = g[q] / (g[q] - g[q + 1])
            cands.append(x[q] + t * (x[q + 1] - x[q]))
    if not cands:
        return float(x[q])
    # entering: the last constraint to be satisfied; leaving: the first to fail
    return float(max(cands) if (np.minimum(g_lo[q], g_hi[q]) < 0) else min(cands))


def _crossings(x: np.ndarray, h: np.ndarray) -> list[float]:
    s = np.sign(h)
    out = [float(x[q]) for q in np.nonzero(s == 0)[0]]
    for q in np.nonzero(s[:-1] * s[1:] < 0)[0]:
        t = h[q] / (h[q] - h[q + 1])
        out.append(float(x[q] + t * (x[q + 1] - x[q])))
    return sorted(out)


@dataclass(frozen=True)
class InterferenceDiagram:
    """Result of :func:`interference_diagram`; keeps its inputs.

    Attributes
    ----------
    crank_rpm : ndarray
        Crank speeds (rpm), increasing.
    omega0_hz : ndarray or None
        ``Omega0`` at each speed (Hz); constant when it was given fixed;
        ``None`` when the Omega0 lines were left out.
    bands_hz : ndarray, shape (n_modes, 2)
        ``[min, max]`` of each natural frequency over the crank cycle.
    tolerance : float
        Relative widening of the bands.
    kmax : int
    lines : tuple of ExcitationLine
    intervals : tuple of SpeedInterval
        Speeds to avoid.
    operating_rpm : float or None
    unforced : tuple of str
        Lines left out because no term of Eq. (36) forces a mode at them (only when a
        :class:`~motorlink.perturbation.resonance.ModalForcing` was given).
    """

    crank_rpm: np.ndarray
    omega0_hz: np.ndarray | None
    bands_hz: np.ndarray
    tolerance: float
    kmax: int
    lines: tuple[ExcitationLine, ...]
    intervals: tuple[SpeedInterval, ...]
    operating_rpm: float | None = None
    unforced: tuple[str, ...] = ()

    @property
    def n_modes(self) -> int:
        """Number of modes (rows of ``bands_hz``)."""
        return int(self.bands_hz.shape[0])

    def _omega0(self) -> np.ndarray:
        return np.zeros_like(self.crank_rpm) if self.omega0_hz is None else self.omega0_hz

    def line_frequencies(self) -> dict[str, np.ndarray]:
        """Frequency (Hz) of each line over :attr:`crank_rpm`."""
        f1 = self.crank_rpm / 60.0
        return {ln.name: ln.frequency_hz(f1, self._omega0()) for ln in self.lines}

    def critical_speeds(self) -> list[CriticalSpeed]:
        """Speeds (rpm) where a line meets a band's mid frequency, sorted by speed."""
        f1 = self.crank_rpm / 60.0
        out = []
        for ln in self.lines:
            f = ln.frequency_hz(f1, self._omega0())
            for m, (lo, hi) in enumerate(self.bands_hz, start=1):
                mid = 0.5 * (lo + hi)
                for rpm in _crossings(self.crank_rpm, f - mid):
                    out.append(CriticalSpeed(ln.name, ln.type, m, rpm, float(mid)))
        return sorted(out, key=lambda c: (c.rpm, c.mode, c.line))

    def speeds_to_avoid(self) -> list[tuple[float, float]]:
        """Union of all :attr:`intervals` as sorted, merged (rpm_low, rpm_high) pairs."""
        iv = sorted((i.rpm_low, i.rpm_high) for i in self.intervals)
        merged: list[list[float]] = []
        for a, b in iv:
            if merged and a <= merged[-1][1]:
                merged[-1][1] = max(merged[-1][1], b)
            else:
                merged.append([a, b])
        return [(a, b) for a, b in merged]

    def is_clear(self, rpm: float) -> bool:
        """True when no line lies in a widened band at crank speed ``rpm``."""
        return not any(a <= rpm <= b for a, b in self.speeds_to_avoid())

    def to_frame(self):
        """One row per speed interval to avoid (pandas DataFrame)."""
        import pandas as pd

        cols = ["line", "type", "mode", "rpm_low", "rpm_high", "band_low_hz", "band_high_hz"]
        return pd.DataFrame([{c: getattr(i, c) for c in cols} for i in self.intervals], columns=cols)

    def summary(self) -> str:
        """Readable summary: bands, operating speed, intervals to avoid."""
        lines = [
            f"Interference diagram: crank speed {self.crank_rpm[0]:g}-{self.crank_rpm[-1]:g} rpm, "
            + ("no Omega0 lines" if self.omega0_hz is None else f"Omega0 {self.omega0_hz.min():g}-{self.omega0_hz.max():g} Hz")
            + f", kmax = {self.kmax}, "
            f"tolerance = {100 * self.tolerance:g} %",
            "bands: " + ", ".join(f"mode {m}: {lo:g}-{hi:g} Hz" for m, (lo, hi) in enumerate(self.bands_hz, 1)),
        ]
        if self.operating_rpm is not None:
            hits = [i for i in self.intervals if i.rpm_low <= self.operating_rpm <= i.rpm_high]
            lines.append(
                f"operating speed {self.operating_rpm:g} rpm: "
                + ("clear" if not hits else "inside " + "; ".join(f"{i.line} / mode {i.mode}" for i in hits))
            )
        lines.append(f"{len(self.intervals)} interval(s) to avoid:")
        for i in self.intervals:
            lines.append(f"  {i.line:20s} mode {i.mode}  {i.rpm_low:9.1f} - {i.rpm_high:9.1f} rpm  ({i.type})")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.summary()

    def plot(self, path: str | Path | None = None, *, ax: Any = None, **kw: Any) -> Any:
        """Campbell-type figure, see :func:`motorlink.reports.plotting.resonance.plot_interference`."""
        from motorlink.reports.plotting.resonance import plot_interference

        return plot_interference(self, path, ax=ax, **kw)


def _bands(natural_hz) -> np.ndarray:
    try:
        w = np.asarray(natural_hz, dtype=float)
    except (TypeError, ValueError):
        raise DesignError(f"natural_hz: {natural_hz!r} is not an array of numbers") from None
    if w.ndim == 1:
        w = w[None, :]
    if w.ndim != 2 or w.size == 0:
        raise DesignError(f"natural_hz: shape {w.shape}, need (n_modes,), (n_modes, 2) bands or (n_angles, n_modes)")
    if not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise DesignError("natural_hz: all values must be finite and > 0 Hz")
    return np.column_stack([w.min(axis=0), w.max(axis=0)])


def interference_diagram(
    natural_hz: ArrayLike,
    crank_rpm: ArrayLike,
    *,
    omega0_hz: ArrayLike | None = 50.0,
    kmax: int = 12,
    tolerance: float = 0.05,
    operating_rpm: float | None = None,
    bands: bool = False,
    forcing: ModalForcing | None = None,
) -> InterferenceDiagram:
    """Speeds to avoid: excitation lines of Eq. (37) against natural-frequency bands.

    Parameters
    ----------
    natural_hz : array_like
        ``(n_modes,)`` fixed frequencies, ``(n_angles, n_modes)`` ``omega_r(phi1)``
        over the crank cycle, or, with ``bands=True``, ``(n_modes, 2)``
        ``[min, max]`` per mode (Hz).
    crank_rpm : array_like
        Increasing crank speeds ``Omega1`` (rpm), at least 2.
    omega0_hz : float or array_like, default 50
        ``Omega0`` (Hz): fixed, or one value per speed; ``None`` leaves the
        ``Omega0`` lines out.
    kmax : int, default 12
        Highest harmonic k of the lines (N of Eq. 31).
    tolerance : float, default 0.05
        Relative widening of each band.
    operating_rpm : float, optional
        Operating crank speed, drawn as a vertical line.
    bands : bool
        Read ``natural_hz`` as ``(n_modes, 2)`` bands.
    forcing : ModalForcing, optional
        Keep only the lines that force some mode (modal force ``S > 0`` of
        :meth:`~motorlink.perturbation.resonance.ModalForcing.strength`); the others are
        listed in :attr:`InterferenceDiagram.unforced` and give no speeds to avoid.

    Returns
    -------
    InterferenceDiagram
    """
    x, tol, w0 = _checked_speeds(crank_rpm, omega0_hz, kmax, tolerance, operating_rpm)
    if bands:
        b = np.asarray(natural_hz, dtype=float)
        if b.ndim != 2 or b.shape[1] != 2 or not np.all(np.isfinite(b)) or np.any(b <= 0) or np.any(b[:, 1] < b[:, 0]):
            raise DesignError("natural_hz: with bands=True, need (n_modes, 2) of 0 < min <= max Hz")
        band = b.copy()
    else:
        band = _bands(natural_hz)
    lines = excitation_lines(int(kmax), with_omega0=w0 is not None)
    lines, unforced = _forced_lines(lines, forcing, band.shape[0])
    ivs = _speed_intervals(lines, band, x, w0, tol)
    return InterferenceDiagram(
        crank_rpm=x,
        omega0_hz=w0,
        bands_hz=band,
        tolerance=tol,
        kmax=int(kmax),
        lines=tuple(lines),
        intervals=tuple(ivs),
        operating_rpm=None if operating_rpm is None else float(operating_rpm),
        unforced=tuple(unforced),
    )


def _checked_speeds(crank_rpm: ArrayLike, omega0_hz: ArrayLike | None, kmax: int, tolerance: float,
                    operating_rpm: float | None) -> tuple[np.ndarray, float, np.ndarray | None]:
    """The speeds, tolerance and ``Omega0`` per speed of :func:`interference_diagram`, every
    problem reported at once (one :class:`~motorlink.errors.DesignError`)."""
    problems = []
    x = np.asarray(crank_rpm, dtype=float)
    if x.ndim != 1 or x.size < 2 or not np.all(np.isfinite(x)) or np.any(np.diff(x) <= 0) or np.any(x < 0):
        problems.append("crank_rpm: must be a 1D, strictly increasing array of >= 2 speeds >= 0 rpm")
    try:
        tol = float(tolerance)
        if not (0 < tol < 1):
            problems.append(f"tolerance: {tolerance!r}, must be a relative detuning in (0, 1)")
    except (TypeError, ValueError):
        problems.append(f"tolerance: {tolerance!r}, must be a number in (0, 1)")
        tol = 0.0
    if not isinstance(kmax, (int, np.integer)) or isinstance(kmax, bool) or kmax < 1:
        problems.append(f"kmax: {kmax!r}, must be an integer >= 1 (N of Eq. 31)")
    if operating_rpm is not None and not (np.isfinite(operating_rpm) and operating_rpm >= 0):
        problems.append(f"operating_rpm: {operating_rpm!r}, must be >= 0 rpm")
    w0 = None
    if omega0_hz is not None and not problems:
        w0 = np.broadcast_to(np.asarray(omega0_hz, dtype=float), x.shape).copy() if np.ndim(omega0_hz) == 0 else np.asarray(omega0_hz, dtype=float)
        if w0.shape != x.shape:
            problems.append(f"omega0_hz: shape {w0.shape}, must be a number or match crank_rpm {x.shape}")
        elif not np.all(np.isfinite(w0)) or np.any(w0 <= 0):
            problems.append("omega0_hz: must be finite and > 0 Hz")
    if problems:
        raise DesignError(problems)
    return x, tol, w0


def _forced_lines(lines: list[ExcitationLine], forcing: ModalForcing | None, n_bands: int
                  ) -> tuple[list[ExcitationLine], list[str]]:
    """The lines that force some mode (modal force S > 0), and the names of the others."""
    if forcing is None:
        return lines, []
    n = forcing.n_modes
    kept, unforced = [], []
    for ln in lines:
        if any(forcing.strength((ln.a0, ln.k) + (0,) * n, j)[0] > 0 for j in range(min(n, n_bands))):
            kept.append(ln)
        else:
            unforced.append(ln.name)
    return kept, unforced


def _speed_intervals(lines: list[ExcitationLine], band: np.ndarray, x: np.ndarray, w0: np.ndarray | None,
                     tol: float) -> list[SpeedInterval]:
    """The crank-speed intervals where a line lies inside a band widened by the tolerance."""
    f1 = x / 60.0
    w0_arr = w0 if w0 is not None else np.zeros_like(x)
    ivs = []
    for ln in lines:
        f = ln.frequency_hz(f1, w0_arr)
        for m, (lo, hi) in enumerate(band, start=1):
            lo_w, hi_w = lo * (1 - tol), hi * (1 + tol)
            for a, bnd in _intervals(x, f - lo_w, hi_w - f):
                ivs.append(SpeedInterval(ln.name, ln.type, m, a, bnd, float(lo_w), float(hi_w)))
    ivs.sort(key=lambda i: (i.rpm_low, i.mode, i.line))
    return ivs
