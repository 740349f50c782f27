"""Bounded work: refuse, before starting, a job whose cost is out of all proportion (issue 12 §5).

Each check states the cost in its message (time, memory or count, with the measurement it
is scaled from) and the limit, so that a user knows what to change.  The limits are far
beyond what the paper's analysis needs (mesh 1-2-2, 36 crank angles, k ≤ 12, a few seconds
of response) and below what takes minutes or exhausts memory:

=====================  ========================  =============================================
check                  limit                     cost it prevents
=====================  ========================  =============================================
mesh (all links)       60 elements in all        build ≈ 10 s at 48 elements, growing ~N^2.75
                                                 (50-50-50 took 103 s for ``modes``)
crank angles           3600 (a 0.1° step)        one eigenproblem per angle; ``0:360:1e-9``
                                                 would allocate 2.6 TiB for the angles alone
k max (Eq. 31, 37)     200                       ≈ 24·kmax frequency combinations per mode set;
                                                 3.6 s at 200, ``--kmax 100000`` hangs
simulated samples      10^6 (duration × rate)    memory of the state history (states × samples)
simulated duration     ≥ one crank revolution    a shorter response has no spectrum at Ω1
=====================  ========================  =============================================

The timings were measured on one core (OPENBLAS_NUM_THREADS=1) of the development
machine; docs/validation.md has them.  Setting the environment variable
``MOTORLINK_LIMITS=off`` lifts the limits for a user who knows the cost.

Called from the CLI commands and the public entry points (``MotorLinkageSystem``,
``parse_angles``, ``check_resonances``, ``simulate_design``).
"""
from __future__ import annotations

import math
import os
from typing import Any

from .errors import DesignError

__all__ = [
    "MAX_MESH_ELEMENTS",
    "MAX_CRANK_ANGLES",
    "MAX_KMAX",
    "MAX_SAMPLES",
    "limits_enforced",
    "check_mesh",
    "check_angle_count",
    "check_angle_text",
    "check_kmax",
    "check_simulation",
]

MAX_MESH_ELEMENTS = 60
MAX_CRANK_ANGLES = 3600
MAX_KMAX = 200
MAX_SAMPLES = 1_000_000

_HINT = "set MOTORLINK_LIMITS=off to run it anyway"
# Measured build time of MotorLinkageSystem (one core): 1.3 s at 24 elements, 9.8 s at 48.
_BUILD_S_AT_48 = 9.8
_BUILD_EXPONENT = 2.75


def limits_enforced() -> bool:
    """False when the environment variable ``MOTORLINK_LIMITS`` is ``off`` (or 0, no, false)."""
    return os.environ.get("MOTORLINK_LIMITS", "on").strip().lower() not in ("off", "0", "no", "false")


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.2g} s"
    if seconds < 7200:
        return f"{seconds / 60:.3g} min"
    if seconds < 3 * 86400:
        return f"{seconds / 3600:.3g} h"
    return f"{seconds / 86400:.3g} days"


def _bytes(n: float) -> str:
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} B"


def check_mesh(mesh: Any) -> None:
    """Refuse a mesh with more than :data:`MAX_MESH_ELEMENTS` elements in all links.

    Raises
    ------
    DesignError
        Naming ``mesh.crank/coupler/rocker``, the estimated build time and the limit.
    """
    counts = [getattr(mesh, f) for f in ("crank", "coupler", "rocker")]
    if not all(isinstance(c, int) for c in counts) or not limits_enforced():
        return
    total = sum(counts)
    if total > MAX_MESH_ELEMENTS:
        est = _BUILD_S_AT_48 * (total / 48) ** _BUILD_EXPONENT
        raise DesignError(
            f"mesh.crank, coupler, rocker = {counts[0]}, {counts[1]}, {counts[2]}: {total} elements in all; building "
            f"the system would take about {_duration(est)} (about 10 s at 48 elements, growing as N^{_BUILD_EXPONENT}) "
            f"and every crank angle costs an eigenproblem of {4 * total + 4} DOFs; the limit is {MAX_MESH_ELEMENTS} "
            "elements in all (the paper uses 1-2-2; 8-8-8 converges the lowest five frequencies)",
            hint=_HINT)


def check_angle_count(count: float, what: str = "angles") -> None:
    """Refuse more than :data:`MAX_CRANK_ANGLES` crank angles (counted before any allocation)."""
    if not limits_enforced() or count <= MAX_CRANK_ANGLES:
        return
    raise DesignError(
        f"{what}: {count:.4g} crank angles; each is one eigenproblem (about 3 ms at the paper's mesh), so this would "
        f"take about {_duration(count * 3e-3)} and the angle array alone needs {_bytes(count * 8)}; the limit is "
        f"{MAX_CRANK_ANGLES} angles (a 0.1 deg step over the cycle)", hint=_HINT)


def check_angle_text(text: Any) -> None:
    """The count of ``"START:STOP:STEP"`` (degrees) checked before ``numpy.arange`` allocates
    it; text that does not parse is left to the caller's own message."""
    if not isinstance(text, str):
        return
    if len(text) > 10_000:
        raise DesignError(f"angles = {text[:40]!r}...: {len(text)} characters; give START:STOP:STEP")
    try:
        start, stop, step = (float(x) for x in text.split(":"))
    except ValueError:
        return
    if not all(math.isfinite(x) for x in (start, stop, step)):
        raise DesignError(f"angles = {text!r}: START, STOP and STEP must be finite numbers of degrees")
    if step > 0 and stop > start:
        check_angle_count((stop - start) / step, f"angles = {text!r}")


def check_kmax(kmax: Any, n_modes: int = 3) -> None:
    """Refuse ``kmax`` above :data:`MAX_KMAX` (k, p ≤ kmax of Eq. 31 and 37)."""
    if not isinstance(kmax, int) or isinstance(kmax, bool) or not limits_enforced() or kmax <= MAX_KMAX:
        return
    combos = 24 * kmax * max(n_modes, 1) / 3
    est = 3.6 * (kmax / 200) ** 1.5
    raise DesignError(
        f"kmax = {kmax}: the resonance check would enumerate about {combos:.3g} frequency combinations of "
        f"{n_modes} modes (4834 at kmax = 200, 3.6 s) and take about {_duration(est)}; the limit is {MAX_KMAX} "
        "(harmonics of the crank speed above 200 are beyond options.fourier_terms <= 200 of Eq. 31)", hint=_HINT)


def check_simulation(duration: float, sample_rate: float, crank_speed: float, n_states: int, *,
                     min_revolutions: float = 1.0) -> None:
    """Refuse a simulation shorter than one crank revolution or with more than :data:`MAX_SAMPLES` samples.

    Parameters
    ----------
    duration : simulated time [s].   sample_rate : output samples per second [Hz].
    crank_speed : Ω1 [rad/s].   n_states : states integrated (2 × DOFs or modes).
    min_revolutions : the shortest duration in crank revolutions (0: any; the Python API
        integrates short spans, the CLI's spectrum needs a revolution).
    """
    period = 2 * math.pi / crank_speed
    if min_revolutions > 0 and duration < min_revolutions * period * (1 - 1e-9):
        raise DesignError(
            f"duration = {duration:.4g} s: shorter than one crank revolution 2 pi/Omega1 = {period:.4g} s "
            f"({crank_speed * 30 / math.pi:.4g} rpm); the response and its spectrum need at least one revolution "
            f"(default: 10 revolutions = {10 * period:.4g} s)")
    samples = duration * sample_rate
    if samples < 2:
        raise DesignError(
            f"duration = {duration:.4g} s at {sample_rate:.4g} samples/s: {samples:.3g} output samples; at least 2 are "
            f"needed (duration >= {2 / sample_rate:.4g} s), and a spectrum needs at least one crank revolution "
            f"({period:.4g} s)")
    if limits_enforced() and samples > MAX_SAMPLES:
        raise DesignError(
            f"duration = {duration:.4g} s at {sample_rate:.4g} samples/s: {samples:.3g} samples of {n_states} states "
            f"({_bytes(samples * n_states * 8)} of history, integrated step by step); the limit is {MAX_SAMPLES:.0e} "
            f"samples (e.g. {MAX_SAMPLES / sample_rate:.4g} s at this rate)", hint=_HINT)
