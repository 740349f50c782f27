"""Resonance check: the seven resonance conditions (1)-(7) after Eq. (37).

Every frequency factor of Eq. (37) (:mod:`.frequency_factors`) is compared with
every natural frequency ``omega_j``; a near-coincidence ``|factor| ≈ omega_j``
within a relative tolerance is a resonance condition, classified as

1. ``"super-harmonic"``: ``k*Omega1 ≈ omega_r`` or ``(k±p)*Omega1 ≈ omega_r``;
2. ``"primary"``: ``Omega0 ≈ omega_r``;
3. ``"subharmonic-1/2"``: ``Omega0 - omega_r ≈ omega_r`` (``Omega0 ≈ 2*omega_r``);
4. ``"subharmonic-1/3"``: ``Omega0 - 2*omega_r ≈ omega_r`` (``Omega0 ≈ 3*omega_r``);
5. ``"combination"``: ``Omega0 ± omega_r``, ``Omega0 ± (omega_r ± omega_i)``,
   ``Omega0 ± (omega_r ± k*Omega1)``, ``Omega0 ± k*Omega1`` (and
   ``Omega0 ± (k±p)*Omega1``, ``Omega0 ± 2*omega_r`` with ``j != r``,
   ``k*Omega1 ± omega_r``) ``≈ omega_j``;
6. ``"internal"``: ``omega_r ± omega_i ≈ omega_j``;
7. ``"multiple"``: two or more conditions at once, reported as groups of
   condition indices that share a mode (and, over the crank cycle, hold at a
   common crank angle).

Each condition is the linear relation ``factor - omega_j ≈ 0`` on the base
frequencies; relations equal up to sign are reported once.  The natural
frequencies can be fixed (1D) or given over the crank cycle (2D, angles x
modes), Note 18.  The :class:`ResonanceReport` feeds the CLI ``motorlink check``,
the multiple-scales engine (which resonance case to solve) and the reports.

The text forms of the relations and the seven types live in :mod:`.relations`, the modal
forcing of the risk ranking in :mod:`.forcing` (both re-exported here); this module is the
check itself, :func:`check_resonances` and its :class:`ResonanceReport` (its many views:
summary, ranking, JSON, frame, figure) - one job, about 700 lines.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from ..errors import DesignError
from ..limits import check_kmax
from .forcing import ModalForcing
from .frequency_factors import FrequencyFactor, canonical_sign, frequency_factors
from .relations import (
    _TYPE_ORDER,
    RESONANCE_TYPES,
    classify,
    format_relation,
    parse_combination,
    relation_latex,
    relation_unicode,
)

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = [
    "RESONANCE_TYPES",
    "RISK_DEFINITION",
    "ModalForcing",
    "ResonanceCondition",
    "ResonanceReport",
    "check_resonances",
    "classify",
    "format_relation",
    "parse_combination",
    "relation_latex",
    "relation_unicode",
]

#: How the risk score of a condition is built (printed with every ranked table).
RISK_DEFINITION = (
    "risk = a_peak * dwell, with a_peak = S / (2 omega_j^2 sqrt(delta_min^2 + xi_j^2)) the linear resonant "
    "modal amplitude of mode j under the modal force S of the term of Eq. (36) that carries the frequency "
    "factor (every modal coordinate at its linear forced amplitude), delta_min the smallest relative detuning "
    "over the cycle and dwell the fraction of the crank cycle inside the tolerance band"
)

@dataclass(frozen=True)
class ResonanceCondition:
    """One near-coincidence ``factor ≈ omega_j``.

    Attributes
    ----------
    type : str
        One of :data:`RESONANCE_TYPES` (never ``"multiple"``: those are groups).
    expression : str
        The relation ``factor - omega_j`` that is nearly zero, e.g.
        ``"10*Omega1 - omega1"`` or ``"Omega0 - 2*omega2"``.
    modes : tuple of int
        1-based modes involved (those of the factor and ``j``).
    excitation_hz, natural_hz : float
        Value of the factor and of ``omega_j`` (Hz); over a crank cycle, at the
        angle of smallest relative detuning.
    detuning_hz : float
        ``sigma = excitation - natural`` (Hz).
    relative_detuning : float
        ``sigma / natural``.
    factor : FrequencyFactor
        The Eq. (37) factor (with the sign that makes it positive here).
    factor_sign : int
        +1 or -1: the factor's canonical coefficients times this sign give
        the excitation.
    mode_j : int
        The 1-based mode ``j`` of the natural frequency compared with.
    relation : tuple of int
        Coefficients of the relation over ``(Omega0, Omega1, omega_1..omega_n)``.
    crank_angles_deg : tuple of float or None
        Over the cycle: crank angles where the condition holds (``None`` for
        fixed frequencies).
    dwell_fraction : float
        Fraction of the crank cycle inside the tolerance band (the relative
        detuning interpolated linearly between the crank angles, the cycle
        closed at 360 deg); 1 or 0 for fixed frequencies.
    forcing : float
        ``S``: the modal force of the term of Eq. (36) that carries the factor,
        acting on mode ``j`` (modal-force units of ``F0Dk``; NaN when no
        :class:`ModalForcing` was given, 0 when no term of Eq. (36) makes it).
    forcing_term : str
        Which term of Eq. (36) makes the factor (``"F0Dk"``, ``"K012/K013"``, ...).
    peak_amplitude : float
        ``a_peak`` of :data:`RISK_DEFINITION` (modal amplitude), NaN without forcing.
    risk : float
        ``a_peak * dwell_fraction`` (modal amplitude), NaN without forcing.
    """

    type: str
    expression: str
    modes: tuple[int, ...]
    excitation_hz: float
    natural_hz: float
    detuning_hz: float
    relative_detuning: float
    factor: FrequencyFactor
    factor_sign: int = 1
    mode_j: int = 1
    relation: tuple[int, ...] = ()
    crank_angles_deg: tuple[float, ...] | None = None
    dwell_fraction: float = float("nan")
    forcing: float = float("nan")
    forcing_term: str = ""
    peak_amplitude: float = float("nan")
    risk: float = float("nan")

    @property
    def smallest_detuning(self) -> float:
        """``|sigma|/omega_j`` at its smallest over the cycle (0 where the relation is crossed)."""
        return abs(float(self.relative_detuning))

    @property
    def excited(self) -> bool:
        """False when no term of Eq. (36) carries the factor to mode j (``forcing == 0``)."""
        return not (np.isfinite(self.forcing) and self.forcing == 0.0)

    def __post_init__(self) -> None:
        if self.type not in RESONANCE_TYPES[:-1]:
            raise DesignError(f"ResonanceCondition.type: {self.type!r}, allowed {RESONANCE_TYPES[:-1]}")

    def to_dict(self) -> dict[str, Any]:
        """The JSON record of the condition (see :meth:`ResonanceReport.to_dict`)."""
        d: dict[str, Any] = {
            "type": self.type,
            "expression": self.expression,
            "modes": [int(m) for m in self.modes],
            "excitation_hz": float(self.excitation_hz),
            "natural_hz": float(self.natural_hz),
            "detuning_hz": float(self.detuning_hz),
            "relative_detuning": float(self.relative_detuning),
            "factor": ("-(" + self.factor.expression + ")") if self.factor_sign < 0 else self.factor.expression,
            "family": self.factor.family,
        }
        if self.crank_angles_deg is not None:
            d["crank_angles_deg"] = [float(a) for a in self.crank_angles_deg]
        d["dwell_fraction"] = float(self.dwell_fraction)
        d["smallest_detuning"] = self.smallest_detuning
        for k in ("forcing", "peak_amplitude", "risk"):
            v = float(getattr(self, k))
            d[k] = v if np.isfinite(v) else None
        d["forcing_term"] = self.forcing_term
        return d

    def __str__(self) -> str:
        return (
            f"{self.type:16s} {self.expression} ≈ 0  (modes {list(self.modes)}, "
            f"{self.excitation_hz:.3f} Hz vs {self.natural_hz:.3f} Hz, "
            f"σ = {self.detuning_hz:+.3f} Hz = {100 * self.relative_detuning:+.2f} %)"
        )


def _dwell_fraction(rel: np.ndarray, tol: float, angles: np.ndarray | None) -> float:
    """Fraction of the crank cycle with ``|rel| <= tol``, ``rel`` linear between the angles and
    the cycle closed from the last angle back to the first + 360 deg."""
    if angles is None:
        return 1.0 if abs(float(rel[0])) <= tol else 0.0
    a, r = np.asarray(angles, float), np.asarray(rel, float)
    if len(a) == 1:
        return 1.0 if abs(float(r[0])) <= tol else 0.0
    step = float(np.median(np.diff(a)))
    closed = a[0] + 360.0 - a[-1] <= 1.5 * step + 1e-9  # the angles cover the whole cycle
    total = 360.0 if closed else float(a[-1] - a[0])
    if closed:
        a, r = np.append(a, a[0] + 360.0), np.append(r, r[0])
    inside = 0.0
    for q in range(len(a) - 1):
        r0, r1, da = float(r[q]), float(r[q + 1]), float(a[q + 1] - a[q])
        if r0 == r1:
            inside += da if abs(r0) <= tol else 0.0
            continue
        # the part of [0, 1] where -tol <= r0 + t (r1 - r0) <= tol
        t_lo, t_hi = sorted(((-tol - r0) / (r1 - r0), (tol - r0) / (r1 - r0)))
        inside += da * max(0.0, min(1.0, t_hi) - max(0.0, t_lo))
    return inside / total


def _validate(natural_hz, omega0_hz, omega1_hz, kmax, tolerance, crank_angles_deg):
    problems: list[str] = []
    try:
        w = np.asarray(natural_hz, dtype=float)
    except (TypeError, ValueError):
        raise DesignError(f"natural_hz: {natural_hz!r} is not an array of numbers") from None
    if w.ndim not in (1, 2) or w.size == 0:
        problems.append(f"natural_hz: shape {w.shape}, need (n_modes,) or (n_angles, n_modes) with n >= 1")
    elif not np.all(np.isfinite(w)) or np.any(w <= 0):
        problems.append(f"natural_hz: {w.min() if np.all(np.isfinite(w)) else 'non-finite'}, all must be finite and > 0 Hz")
    for name, v in (("omega0_hz", omega0_hz), ("omega1_hz", omega1_hz)):
        try:
            fv = float(v)
        except (TypeError, ValueError):
            problems.append(f"{name}: {v!r}, must be a number > 0 Hz")
            continue
        if not np.isfinite(fv) or fv <= 0:
            problems.append(f"{name}: {v!r}, must be finite and > 0 Hz")
    if not isinstance(kmax, (int, np.integer)) or isinstance(kmax, bool) or kmax < 1:
        problems.append(f"kmax: {kmax!r}, must be an integer >= 1 (N of Eq. 31)")
    try:
        tol = float(tolerance)
        if not np.isfinite(tol) or tol <= 0 or tol >= 1:
            problems.append(f"tolerance: {tolerance!r}, must be a relative detuning in (0, 1)")
    except (TypeError, ValueError):
        problems.append(f"tolerance: {tolerance!r}, must be a number in (0, 1)")
    angles = None
    if not problems and w.ndim == 2:
        if crank_angles_deg is None:
            angles = np.linspace(0.0, 360.0, w.shape[0], endpoint=False)
        else:
            angles = np.asarray(crank_angles_deg, dtype=float)
            if angles.shape != (w.shape[0],):
                problems.append(
                    f"crank_angles_deg: shape {angles.shape}, must be ({w.shape[0]},) to match natural_hz rows"
                )
            elif not np.all(np.isfinite(angles)) or np.any(np.diff(angles) <= 0):
                problems.append("crank_angles_deg: must be finite and strictly increasing")
    elif not problems and crank_angles_deg is not None:
        problems.append("crank_angles_deg: given, but natural_hz is 1D (fixed frequencies); pass a 2D natural_hz")
    if problems:
        raise DesignError(problems)
    return w, float(omega0_hz), float(omega1_hz), int(kmax), float(tolerance), angles


def check_resonances(
    natural_hz: ArrayLike,
    omega0_hz: float,
    omega1_hz: float,
    *,
    kmax: int = 12,
    tolerance: float = 0.05,
    crank_angles_deg: ArrayLike | None = None,
    forcing: ModalForcing | None = None,
) -> ResonanceReport:
    """Find every resonance condition (1)-(7) of Section 3 within a tolerance.

    Parameters
    ----------
    natural_hz : array_like
        Natural frequencies ``omega_r`` in Hz: shape ``(n_modes,)`` (fixed) or
        ``(n_angles, n_modes)`` (``omega_r(phi1)`` over the crank cycle).
    omega0_hz : float
        Motor excitation frequency ``Omega0 = 2*omega0`` (Hz), Eq. (24).
    omega1_hz : float
        Crank speed ``Omega1`` (Hz).
    kmax : int, default 12
        Highest harmonic ``N`` of Eq. (31); bounds ``k, p`` (Note 16).
    tolerance : float, default 0.05
        Relative detuning ``|sigma|/omega_j`` below which a condition holds.
    crank_angles_deg : array_like, optional
        Crank angles of the rows of a 2D ``natural_hz`` (default: evenly over
        [0, 360) deg).

    forcing : ModalForcing, optional
        The modal forcing of Eq. (36): with it every condition gets its modal force
        ``S``, resonant amplitude and risk (:data:`RISK_DEFINITION`), and
        :meth:`ResonanceReport.ranked` orders them by risk.

    Returns
    -------
    ResonanceReport
        Conditions ordered by ``|relative_detuning|``, the multiple-resonance
        groups, and the ranking by risk (:meth:`ResonanceReport.ranked`).

    Notes
    -----
    Over the cycle a condition holds at an angle where ``|sigma(phi1)| <=
    tolerance*omega_j(phi1)``, or between two samples where ``sigma`` changes
    sign (the relation is crossed; the crossing angle is interpolated linearly
    and its detuning is 0).  For a one-mode relation this is the band test
    ``[min, max]`` of ``omega_j(phi1)`` widened by the tolerance; for several
    modes it keeps the modes at the same crank angle.
    """
    w, W0, W1, N, tol, angles = _validate(natural_hz, omega0_hz, omega1_hz, kmax, tolerance, crank_angles_deg)
    if forcing is not None and (not isinstance(forcing, ModalForcing) or forcing.n_modes < w.shape[-1]):
        raise DesignError(f"forcing: must be a ModalForcing of at least {w.shape[-1]} modes (one per checked "
                          f"natural frequency), got {type(forcing).__name__}"
                          + (f" of {forcing.n_modes} modes" if isinstance(forcing, ModalForcing) else ""))
    check_kmax(N, w.shape[-1])  # bounded work (issue 12 §5): the factors grow as ~24 kmax
    cycle = w.ndim == 2
    W = w if cycle else w[None, :]
    n = W.shape[1]
    factors = frequency_factors(n, N)
    base = np.column_stack([np.full(W.shape[0], W0), np.full(W.shape[0], W1), W])  # (m, n+2)

    C = np.array([f.coefficients for f in factors], dtype=float)  # (F, n+2)
    V = base @ C.T  # (m, F)
    seen: set[tuple[int, ...]] = set()
    found: list[ResonanceCondition] = []
    masks: list[np.ndarray] = []
    for fi, si, j in _prescreen(V, C, W, tol, cycle):
        f = factors[fi]
        sign = (1, -1)[si]
        rel_vec = sign * np.asarray(f.coefficients)
        rel_vec[2 + j] -= 1
        if rel_vec[2 + j] == 0:
            continue  # omega_j cancels: "omega_i ≈ 0", not a resonance
        held = _where_it_holds(sign * V[:, fi], W[:, j], tol, angles, cycle)
        if held is None:
            continue
        key = canonical_sign(rel_vec)
        if key in seen:
            continue
        seen.add(key)
        masks.append(held.mask)
        found.append(_condition(f, sign, j, rel_vec, held, tol, angles if cycle else None, forcing))
    order = sorted(
        range(len(found)),
        key=lambda i: (abs(found[i].relative_detuning), _TYPE_ORDER[found[i].type], found[i].expression),
    )
    found = [found[i] for i in order]
    masks = [masks[i] for i in order]
    multiple = _multiple_groups(found, masks, n)
    return ResonanceReport(
        natural_hz=w,
        omega0_hz=W0,
        omega1_hz=W1,
        kmax=N,
        tolerance=tol,
        crank_angles_deg=angles,
        conditions=tuple(found),
        multiple=tuple(tuple(g) for g in multiple),
        forcing=forcing,
    )


def _prescreen(V: np.ndarray, C: np.ndarray, W: np.ndarray, tol: float, cycle: bool) -> list[tuple[int, int, int]]:
    """Vectorised pre-screen of :func:`check_resonances`: the sorted ``(factor, sign, j)`` that
    hold at some sample (``|sign*factor - omega_j| <= tol*omega_j``) or, over the cycle, are
    crossed between two samples; ``omega_j`` must not cancel. Only these are examined one by one."""
    candidates: list[tuple[int, int, int]] = []
    for si, sign in enumerate((1, -1)):
        for j in range(W.shape[1]):
            sig = sign * V - W[:, j : j + 1]
            ok = np.any(np.abs(sig) <= tol * W[:, j : j + 1], axis=0)
            if cycle:
                ok |= np.any(sig[:-1] * sig[1:] < 0, axis=0)
            ok &= sign * C[:, 2 + j] != 1.0  # omega_j cancels
            candidates.extend((int(fi), si, j) for fi in np.nonzero(ok)[0])
    candidates.sort()
    return candidates


@dataclass(frozen=True)
class _Held:
    """Where one relation ``excitation ≈ natural`` holds: the closest values, the angles, the mask."""

    excitation: float
    natural: float
    detuning: float
    relative: float
    angles: tuple[float, ...]
    mask: np.ndarray
    rel: np.ndarray


def _where_it_holds(exc: np.ndarray, nat: np.ndarray, tol: float, angles: np.ndarray | None,
                    cycle: bool) -> _Held | None:
    """The samples where ``|exc - nat| <= tol*nat`` and, over the cycle, the crossings
    (angle interpolated linearly, detuning 0); None where the relation never holds."""
    sigma = exc - nat
    rel = sigma / nat
    hold = np.abs(rel) <= tol
    best = int(np.argmin(np.abs(rel)))
    best_vals = (float(exc[best]), float(nat[best]), float(sigma[best]), float(rel[best]))
    hold_angles: list[float] = []
    if cycle:
        hold_angles = [float(a) for a in angles[hold]]
        s = np.sign(sigma)
        cross = np.nonzero(s[:-1] * s[1:] < 0)[0]
        for q in cross:
            t = sigma[q] / (sigma[q] - sigma[q + 1])
            hold_angles.append(float(angles[q] + t * (angles[q + 1] - angles[q])))
            ex = float(exc[q] + t * (exc[q + 1] - exc[q]))
            if abs(best_vals[3]) > 0.0:
                best_vals = (ex, ex, 0.0, 0.0)
        hold_angles = sorted(set(hold_angles))
        if not hold_angles:
            return None
        mask = hold.copy()
        mask[cross] = True
        mask[cross + 1] = True
    elif not hold[0]:
        return None
    else:
        mask = hold.copy()
    return _Held(*best_vals, tuple(hold_angles), mask, rel)


def _condition(f: FrequencyFactor, sign: int, j: int, rel_vec: np.ndarray, held: _Held, tol: float,
               angles: np.ndarray | None, forcing: ModalForcing | None) -> ResonanceCondition:
    """The :class:`ResonanceCondition` of ``sign*f ≈ omega_j`` where it holds; with ``forcing``
    its modal force, resonant amplitude and risk (:data:`RISK_DEFINITION`)."""
    dwell = _dwell_fraction(held.rel, tol, angles)
    S, term, a_pk, risk = float("nan"), "", float("nan"), float("nan")
    if forcing is not None:
        S, term = forcing.strength(sign * np.asarray(f.coefficients), j)
        w_j, xi_j = float(forcing.omega[j]), float(forcing.xi[j])
        a_pk = S / (2 * w_j ** 2 * float(np.hypot(held.relative, xi_j)))
        risk = a_pk * dwell
    return ResonanceCondition(
        type=classify(f, sign, j),
        expression=format_relation(rel_vec),
        modes=tuple(sorted(set(f.modes) | {j + 1})),
        excitation_hz=held.excitation,
        natural_hz=held.natural,
        detuning_hz=held.detuning,
        relative_detuning=held.relative,
        factor=f,
        factor_sign=sign,
        mode_j=j + 1,
        relation=tuple(int(x) for x in rel_vec),
        crank_angles_deg=held.angles if angles is not None else None,
        dwell_fraction=dwell,
        forcing=S,
        forcing_term=term,
        peak_amplitude=a_pk,
        risk=risk,
    )


def _multiple_groups(
    conds: Sequence[ResonanceCondition], masks: Sequence[np.ndarray], n_modes: int
) -> list[list[int]]:
    """Item (7): maximal groups of >= 2 conditions that share a mode and hold
    at a common crank-angle sample (fixed frequencies: one sample)."""
    groups: list[frozenset[int]] = []
    for m in range(1, n_modes + 1):
        idx = [i for i, c in enumerate(conds) if m in c.modes]
        if len(idx) < 2:
            continue
        n_samples = len(masks[idx[0]])
        for q in range(n_samples):
            s = frozenset(i for i in idx if masks[i][q])
            if len(s) >= 2:
                groups.append(s)
    uniq = list(dict.fromkeys(groups))
    maximal = [g for g in uniq if not any(g < h for h in uniq)]
    return sorted((sorted(g) for g in maximal), key=lambda g: (g[0], len(g), g))


@dataclass(frozen=True)
class ResonanceReport:
    """Result of :func:`check_resonances`; keeps its inputs.

    Attributes
    ----------
    natural_hz : ndarray
        Input natural frequencies (1D fixed or 2D angles x modes).
    omega0_hz, omega1_hz : float
        Motor excitation frequency and crank speed (Hz).
    kmax : int
        ``N`` of Eq. (31).
    tolerance : float
        Relative detuning threshold.
    crank_angles_deg : ndarray or None
        Crank angles of the rows of a 2D ``natural_hz``.
    conditions : tuple of ResonanceCondition
        Ordered by ``|relative_detuning|``.
    multiple : tuple of tuple of int
        Item (7): indices into ``conditions`` of conditions that hold together.
    forcing : ModalForcing or None
        The modal forcing the risks were computed with.
    """

    natural_hz: np.ndarray
    omega0_hz: float
    omega1_hz: float
    kmax: int
    tolerance: float
    crank_angles_deg: np.ndarray | None
    conditions: tuple[ResonanceCondition, ...]
    multiple: tuple[tuple[int, ...], ...] = field(default=())
    forcing: "ModalForcing | None" = None

    @property
    def has_forcing(self) -> bool:
        """Whether the conditions carry a modal force and risk (a :class:`ModalForcing` was given)."""
        return self.forcing is not None

    def ranked(self) -> list[int]:
        """Indices into :attr:`conditions`, highest risk first.

        With forcing: by ``risk`` (:data:`RISK_DEFINITION`), conditions no term of Eq. (36)
        excites (``forcing == 0``) last. Without (frequencies only): by the fraction of the
        cycle inside the band, then the smallest detuning.
        """
        def key(i: int) -> tuple:
            c = self.conditions[i]
            risk = c.risk if np.isfinite(c.risk) else -1.0
            dwell = c.dwell_fraction if np.isfinite(c.dwell_fraction) else 0.0
            return (-risk, -dwell, abs(c.relative_detuning), _TYPE_ORDER[c.type], c.expression)

        return sorted(range(len(self.conditions)), key=key)

    def top(self, n: int | None) -> list[ResonanceCondition]:
        """The ``n`` highest-risk conditions (all with ``n=None``)."""
        idx = self.ranked()
        return [self.conditions[i] for i in (idx if n is None else idx[: _check_top(n)])]

    @property
    def n_modes(self) -> int:
        """Number of modes checked."""
        return int(np.asarray(self.natural_hz).shape[-1])

    def of_type(self, type_: str) -> list[ResonanceCondition]:
        """Conditions of one type (``"multiple"`` gives the members of every group)."""
        if type_ not in RESONANCE_TYPES:
            raise DesignError(f"type: {type_!r}, allowed {RESONANCE_TYPES}")
        if type_ == "multiple":
            return [self.conditions[i] for g in self.multiple for i in g]
        return [c for c in self.conditions if c.type == type_]

    def find(self, expression: str) -> int | None:
        """Index of the condition whose relation is ``expression`` (either sign,
        any term order, e.g. ``"Omega0 - Omega1 - omega1"``), or None."""
        key = canonical_sign(parse_combination(expression, self.n_modes))
        for i, c in enumerate(self.conditions):
            if canonical_sign(c.relation) == key:
                return i
        return None

    def to_dict(self) -> dict[str, Any]:
        """``{"conditions": [{type, expression, modes, excitation_hz, natural_hz,
        detuning_hz, relative_detuning, ...}], "multiple": [[i, j], ...]}``."""
        return {
            "conditions": [c.to_dict() for c in self.conditions],
            "multiple": [[int(i) for i in g] for g in self.multiple],
            "ranking": [int(i) for i in self.ranked()],
            "risk_definition": RISK_DEFINITION if self.has_forcing else None,
        }

    def to_json(self, indent: int | None = 2) -> str:
        """:meth:`to_dict` as a JSON string."""
        return json.dumps(self.to_dict(), indent=indent, ensure_ascii=False)

    def table(self, top: int | None = None) -> str:
        """The conditions ranked by risk as a text table: the ``top`` first (all with None),
        the rest summarised in one line per kind, then the multiple groups among those shown."""
        cycle = self.crank_angles_deg is not None
        idx = self.ranked()
        shown = idx if top is None else idx[: _check_top(top)]
        rmax = max((c.risk for c in self.conditions if np.isfinite(c.risk)), default=float("nan"))
        head = (f"{'rank':>4} {'#':>3}  {'type':16s} {'relation ≈ 0':36s} {'modes':6s} {'excit. Hz':>9} "
                f"{'σ_min %':>7} {'in band':>7}")
        if self.has_forcing:
            head += f" {'force S':>9} {'a_peak':>9} {'risk':>6}"
        if cycle:
            head += "  crank angles (deg)"
        lines = [head, "-" * len(head)]
        for rank, i in enumerate(shown, start=1):
            c = self.conditions[i]
            row = (f"{rank:>4} {i:>3}  {c.type:16s} {c.expression:36s} {','.join(map(str, c.modes)):6s} "
                   f"{c.excitation_hz:9.3f} {100 * c.smallest_detuning:7.2f} {100 * c.dwell_fraction:6.1f}%")
            if self.has_forcing:
                rel = (100 * c.risk / rmax) if np.isfinite(rmax) and rmax > 0 else float("nan")
                row += f" {c.forcing:9.3g} {c.peak_amplitude:9.3g} {rel:5.1f}%"
            if cycle:
                row += "  " + _angle_ranges(c.crank_angles_deg or ())
            lines.append(row)
        if not self.conditions:
            lines.append("  (no resonance condition within the tolerance)")
        rest = [self.conditions[i] for i in idx[len(shown):]]
        if rest:
            zero = [c for c in rest if not c.excited]
            live = [c for c in rest if c.excited]
            parts = []
            if live:
                hi = max((c.risk for c in live if np.isfinite(c.risk)), default=float("nan"))
                tail = (f", risk ≤ {100 * hi / rmax:.2g} % of the top" if np.isfinite(hi) and rmax > 0 else
                        f", in band ≤ {100 * max(c.dwell_fraction for c in live):.1f} % of the cycle" if cycle else
                        f", |σ|/ω ≥ {100 * min(c.smallest_detuning for c in live):.2f} %")
                parts.append(f"{len(live)} more ({_count_types(live)}){tail}")
            if zero:
                parts.append(f"{len(zero)} not excited by any term of Eq. (36) (S = 0: {_count_types(zero)})")
            lines.append("  ... " + "; ".join(parts) + "  (all: --all)")
        if self.has_forcing:
            lines.append("risk: " + RISK_DEFINITION + "; shown relative to the top one.")
        lines.append("")
        shown_set = set(shown)
        sub = {tuple(i for i in g if i in shown_set) for g in self.multiple}
        groups = sorted((g for g in sub if len(g) >= 2 and not any(set(g) < set(h) for h in sub)),
                        key=lambda g: (min(shown.index(i) for i in g), g))
        if groups:
            lines.append(f"multiple resonance among the conditions shown ({len(groups)} group(s) that hold "
                         f"together at one crank angle; {len(self.multiple)} groups in all):")
            for g in groups[:10]:
                lines.append("  " + " & ".join(f"[{i}] {self.conditions[i].expression}" for i in g))
            if len(groups) > 10:
                lines.append(f"  ... {len(groups) - 10} more groups")
        else:
            lines.append(f"multiple resonance among the conditions shown: none ({len(self.multiple)} groups in all)")
        return "\n".join(lines)

    def summary(self, top: int | None = 10) -> str:
        """Header line plus :meth:`table` of the ``top`` conditions."""
        w = np.asarray(self.natural_hz)
        if w.ndim == 1:
            nat = ", ".join(f"{x:g}" for x in w)
        else:
            nat = ", ".join(f"{a:g}-{b:g}" for a, b in zip(w.min(axis=0), w.max(axis=0))) + " (over the crank cycle)"
        counts = {t: len(self.of_type(t)) for t in RESONANCE_TYPES[:-1]}
        cstr = ", ".join(f"{t} {k}" for t, k in counts.items() if k)
        return (
            f"Resonance check (Eq. 37, conditions (1)-(7)): Omega0 = {self.omega0_hz:g} Hz, "
            f"Omega1 = {self.omega1_hz:g} Hz, natural frequencies [{nat}] Hz, kmax = {self.kmax}, "
            f"tolerance = {100 * self.tolerance:g} %\n"
            f"{len(self.conditions)} conditions ({cstr or 'none'}), ranked by "
            + ("risk" if self.has_forcing else "the fraction of the cycle in the band (frequencies only: no forcing)")
            + "\n" + self.table(top)
        )

    def __str__(self) -> str:
        return self.summary()

    def to_frame(self):
        """One row per condition (pandas DataFrame); column ``multiple_groups``
        lists the groups a condition belongs to."""
        import pandas as pd

        rows = []
        for i, c in enumerate(self.conditions):
            d = c.to_dict()
            d["modes"] = ",".join(map(str, c.modes))
            if "crank_angles_deg" in d:
                d["crank_angles_deg"] = _angle_ranges(c.crank_angles_deg or ())
            d["multiple_groups"] = ",".join(str(g) for g, grp in enumerate(self.multiple) if i in grp)
            rows.append(d)
        rank = {i: r + 1 for r, i in enumerate(self.ranked())}
        for i, d in enumerate(rows):
            d["rank"] = rank[i]
        cols = ["rank", "type", "expression", "modes", "excitation_hz", "natural_hz", "detuning_hz",
                "relative_detuning", "smallest_detuning", "dwell_fraction", "forcing", "forcing_term",
                "peak_amplitude", "risk", "factor", "family", "multiple_groups"]
        if self.crank_angles_deg is not None:
            cols.append("crank_angles_deg")
        return pd.DataFrame(rows, columns=cols)

    def plot(self, path: str | Path | None = None, *, ax: Any = None, top: int = 15) -> Any:
        """Bar chart of the relative detunings with the tolerance band
        (drawn by :func:`motorlink.reports.plotting.resonance.plot_resonance_report`)."""
        from motorlink.reports.plotting.resonance import plot_resonance_report

        return plot_resonance_report(self, path, ax=ax, top=top)


def _angle_ranges(angles: Sequence[float]) -> str:
    a = list(angles)
    if not a:
        return ""
    if len(a) <= 4:
        return ", ".join(f"{x:.1f}" for x in a)
    return f"{a[0]:.1f} … {a[-1]:.1f} ({len(a)} angles)"


def _check_top(n: Any) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise DesignError(f"top: {n!r}, must be an integer >= 1 (or None for all conditions)")
    return int(n)


def _count_types(conds: Sequence[ResonanceCondition]) -> str:
    from collections import Counter

    return ", ".join(f"{t} {k}" for t, k in Counter(c.type for c in conds).most_common())
