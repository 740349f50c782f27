"""Rigid-body kinematics of the four-bar linkage O2-A-B-O4 (Fig. 1, 7; Eq. 30).

Closed-form positions, angular velocities and angular accelerations of the coupler
and the rocker for a given crank angle, speed and acceleration; both assembly modes;
the transmission angle; the Grashof classification; and the kinematic coefficients
of Eq. (30), ``Ü_r = U_ω φ̇1² + U_ε φ̈1``, i.e. the first and second derivatives of
every point of the mechanism with respect to the crank angle.

Conventions
-----------
O2 is the origin, O4 = (d, 0); the crank angle θ2 is measured from the frame line
O2→O4, counter-clockwise. θ3 is the direction of A→B, θ4 that of O4→B.  The
``"open"`` branch puts B on the left of the diagonal A→O4 (above the frame line
at θ2 = 0); ``"crossed"`` is its mirror image.

Hands to :mod:`motorlink.model.assembly` the element orientations (through the
same formulas evaluated on CasADi symbols, :func:`loop_angles`) and to
:mod:`motorlink.model.coupling` the rigid-body accelerations.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import AssemblyError

if TYPE_CHECKING:
    import casadi as ca
    import pandas as pd
    from numpy.typing import ArrayLike

    from ..design.specs import Linkage


__all__ = [
    "FourBar",
    "FourBarState",
    "GRASHOF_CLASSES",
    "loop_angles",
]

GRASHOF_CLASSES = ("crank-rocker", "double-crank", "rocker-crank", "double-rocker", "change-point")


class _CasadiOps:
    """The few math functions of the loop closure, on CasADi symbols."""

    def __init__(self) -> None:
        import casadi as ca

        self.sin, self.cos, self.sqrt, self.arctan2, self.arccos = ca.sin, ca.cos, ca.sqrt, ca.atan2, ca.acos


def _ops_for(x: Any) -> Any:
    if type(x).__module__.startswith("casadi"):
        return _CasadiOps()
    return np


def loop_angles(theta2: ArrayLike | ca.SX, a: float, b: float, c: float, d: float, branch: int = 1) -> tuple[Any, Any]:
    """Coupler and rocker angles (θ3, θ4) from the loop closure O2A + AB = O2O4 + O4B.

    Works on numpy arrays and on CasADi symbols (for the assembled Function).

    Parameters
    ----------
    theta2 : crank angle(s) [rad].
    a, b, c, d : crank, coupler, rocker, frame lengths [m].
    branch : +1 open, -1 crossed.

    Notes
    -----
    With the diagonal f = |A O4|, f² = a² + d² − 2ad cos θ2, its direction ψ from A to
    O4, and the angle γ at A of the triangle A-B-O4 (cos γ = (b² + f² − c²)/(2bf)),
    θ3 = ψ + branch·γ; B = A + b e(θ3), θ4 = atan2(B_y, B_x − d).
    """
    xp = _ops_for(theta2)
    ax, ay = a * xp.cos(theta2), a * xp.sin(theta2)
    f2 = a * a + d * d - 2.0 * a * d * xp.cos(theta2)
    f = xp.sqrt(f2)
    psi = xp.arctan2(-ay, d - ax)
    gamma = xp.arccos((b * b + f2 - c * c) / (2.0 * b * f))
    theta3 = psi + branch * gamma
    bx, by = ax + b * xp.cos(theta3), ay + b * xp.sin(theta3)
    theta4 = xp.arctan2(by, bx - d)
    return theta3, theta4


@dataclass(frozen=True)
class FourBarState:
    """Positions, velocities and accelerations of the four-bar at a set of crank angles.

    All arrays have the shape of ``theta2`` (points: shape + (2,)).  Angular
    velocities/accelerations are for the crank speed ``omega2`` and acceleration
    ``alpha2`` the state was solved for.
    """

    theta2: np.ndarray
    omega2: np.ndarray
    alpha2: np.ndarray
    theta3: np.ndarray
    theta4: np.ndarray
    omega3: np.ndarray
    omega4: np.ndarray
    alpha3: np.ndarray
    alpha4: np.ndarray
    A: np.ndarray
    B: np.ndarray
    O4: np.ndarray
    vA: np.ndarray
    vB: np.ndarray
    aA: np.ndarray
    aB: np.ndarray
    transmission_angle: np.ndarray

    def to_frame(self) -> pd.DataFrame:
        """The state as a pandas DataFrame, one row per crank angle (degrees, rad/s)."""
        import pandas as pd

        t2 = np.atleast_1d(self.theta2)
        cols = {
            "crank_angle_deg": np.degrees(t2),
            "coupler_angle_deg": np.degrees(np.atleast_1d(self.theta3)),
            "rocker_angle_deg": np.degrees(np.atleast_1d(self.theta4)),
            "omega3": np.atleast_1d(self.omega3),
            "omega4": np.atleast_1d(self.omega4),
            "alpha3": np.atleast_1d(self.alpha3),
            "alpha4": np.atleast_1d(self.alpha4),
            "transmission_angle_deg": np.degrees(np.atleast_1d(self.transmission_angle)),
        }
        return pd.DataFrame(cols)

    def __str__(self) -> str:
        t2 = np.atleast_1d(self.theta2)
        mu = np.degrees(np.atleast_1d(self.transmission_angle))
        return (
            f"FourBarState at {t2.size} crank angle(s) "
            f"[{np.degrees(t2.min()):.1f}, {np.degrees(t2.max()):.1f}] deg; "
            f"transmission angle {mu.min():.1f}..{mu.max():.1f} deg"
        )


@dataclass(frozen=True)
class FourBar:
    """A planar four-bar O2-A-B-O4 with crank ``a``, coupler ``b``, rocker ``c``, frame ``d``.

    Parameters
    ----------
    crank, coupler, rocker, frame : link lengths [m].
    assembly : ``"open"`` or ``"crossed"``.
    require_full_rotation : refuse (AssemblyError) a linkage whose crank cannot turn a
        full revolution or that passes through a change point.

    Raises
    ------
    AssemblyError
        Naming the link lengths and the condition they violate.
    """

    crank: float
    coupler: float
    rocker: float
    frame: float
    assembly: str = "open"
    require_full_rotation: bool = True

    def __post_init__(self) -> None:
        problems: list[str] = []
        for name in ("crank", "coupler", "rocker", "frame"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                problems.append(f"{name} = {v!r} m: must be a finite length > 0")
        if self.assembly not in ("open", "crossed"):
            problems.append(f"assembly = {self.assembly!r}: must be 'open' or 'crossed'")
        if problems:
            raise AssemblyError(problems)
        if self.require_full_rotation:
            problems = self.rotation_problems()
            if problems:
                raise AssemblyError(
                    problems,
                    hint=f"this linkage is a {self.grashof()} (Grashof classification); the driven crank must "
                    "be the shortest link with shortest + longest < sum of the other two",
                )

    @classmethod
    def from_linkage(cls, linkage: Linkage) -> "FourBar":
        """From a :class:`motorlink.design.specs.Linkage`."""
        return cls(
            linkage.crank.length, linkage.coupler.length, linkage.rocker.length, linkage.frame_length, linkage.assembly
        )

    @property
    def lengths(self) -> tuple[float, float, float, float]:
        """(crank, coupler, rocker, frame) [m]."""
        return (self.crank, self.coupler, self.rocker, self.frame)

    @property
    def branch(self) -> int:
        """+1 for the open branch, −1 for the crossed one."""
        return 1 if self.assembly == "open" else -1

    # -- classification ------------------------------------------------------------
    def grashof(self, rtol: float = 1e-12) -> str:
        """Grashof class: crank-rocker, double-crank, rocker-crank, double-rocker or change-point.

        With s the shortest and l the longest link and p, q the others: s + l < p + q is
        Grashof (the class follows from which link is the shortest: crank → crank-rocker,
        frame → double-crank, rocker → rocker-crank, coupler → double-rocker);
        s + l = p + q is a change-point linkage; s + l > p + q is a (triple) double-rocker.
        """
        a, b, c, d = self.lengths
        ls = sorted(self.lengths)
        s, l, pq = ls[0], ls[-1], ls[1] + ls[2]
        if abs((s + l) - pq) <= rtol * pq:
            return "change-point"
        if s + l > pq:
            return "double-rocker"
        shortest = min(range(4), key=lambda i: self.lengths[i])
        return ("crank-rocker", "double-rocker", "rocker-crank", "double-crank")[shortest]

    def rotation_problems(self) -> list[str]:
        """Why the crank cannot turn a full revolution (empty when it can).

        The loop closes at crank angle θ2 iff |b − c| ≤ f(θ2) ≤ b + c with f the
        diagonal |A O4| ∈ [|d − a|, d + a]; strict inequalities exclude change points.
        """
        a, b, c, d = self.lengths
        p: list[str] = []
        if a + d >= b + c:
            p.append(
                f"crank + frame = {a:.6g} + {d:.6g} = {a + d:.6g} m {'>' if a + d > b + c else '='} "
                f"coupler + rocker = {b:.6g} + {c:.6g} = {b + c:.6g} m: the loop "
                + ("cannot close" if a + d > b + c else "reaches a change point (B on the diagonal)")
                + " at crank angle 180 deg; needs crank + frame < coupler + rocker"
            )
        if abs(b - c) >= abs(d - a):
            p.append(
                f"|coupler - rocker| = |{b:.6g} - {c:.6g}| = {abs(b - c):.6g} m "
                f"{'>' if abs(b - c) > abs(d - a) else '='} |frame - crank| = |{d:.6g} - {a:.6g}| = "
                f"{abs(d - a):.6g} m: the loop "
                + ("cannot close" if abs(b - c) > abs(d - a) else "reaches a change point")
                + " at crank angle 0 deg; needs |coupler - rocker| < |frame - crank|"
            )
        return p

    # -- positions, velocities, accelerations ----------------------------------------
    def angles(self, theta2: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """(θ3, θ4) at the crank angle(s) ``theta2`` (vectorised)."""
        t2 = np.asarray(theta2, dtype=float)
        self._check_closes(t2)
        return loop_angles(t2, *self.lengths, branch=self.branch)

    def _check_closes(self, t2: np.ndarray) -> None:
        a, b, c, d = self.lengths
        f = np.sqrt(a * a + d * d - 2 * a * d * np.cos(t2))
        bad = (f > b + c) | (f < abs(b - c))
        if np.any(bad):
            i = int(np.argmax(bad))
            raise AssemblyError(
                f"crank angle {math.degrees(float(np.ravel(t2)[i])):.6g} deg: diagonal |A O4| = "
                f"{float(np.ravel(f)[i]):.6g} m lies outside [|coupler - rocker|, coupler + rocker] = "
                f"[{abs(b - c):.6g}, {b + c:.6g}] m; the linkage cannot be assembled there"
            )

    def solve(self, theta2: ArrayLike, omega2: ArrayLike = 1.0, alpha2: ArrayLike = 0.0) -> FourBarState:
        """Positions, angular velocities and accelerations at crank angle(s) ``theta2``.

        Velocity loop: a ω2 i e^{iθ2} + b ω3 i e^{iθ3} = c ω4 i e^{iθ4}; acceleration loop
        its time derivative; each a 2×2 linear system solved in closed form (Cramer).
        """
        a, b, c, d = self.lengths
        t2 = np.asarray(theta2, dtype=float)
        w2 = np.broadcast_to(np.asarray(omega2, dtype=float), t2.shape)
        al2 = np.broadcast_to(np.asarray(alpha2, dtype=float), t2.shape)
        t3, t4 = self.angles(t2)
        s2, c2, s3, c3, s4, c4 = np.sin(t2), np.cos(t2), np.sin(t3), np.cos(t3), np.sin(t4), np.cos(t4)
        # [-b s3, c s4; b c3, -c c4] [w3; w4] = [a w2 s2; -a w2 c2]
        det = b * c * (s3 * c4 - c3 * s4)  # = b c sin(θ3 − θ4)
        if np.any(np.abs(det) < 1e-12 * b * c):
            raise AssemblyError("the coupler and rocker are collinear (transmission angle 0): singular position")
        r1, r2 = a * w2 * s2, -a * w2 * c2
        w3 = (r1 * (-c * c4) - c * s4 * r2) / det
        w4 = ((-b * s3) * r2 - b * c3 * r1) / det
        # acceleration: same matrix, rhs with the centripetal terms
        q1 = a * al2 * s2 + a * w2**2 * c2 + b * w3**2 * c3 - c * w4**2 * c4
        q2 = -a * al2 * c2 + a * w2**2 * s2 + b * w3**2 * s3 - c * w4**2 * s4
        al3 = (q1 * (-c * c4) - c * s4 * q2) / det
        al4 = ((-b * s3) * q2 - b * c3 * q1) / det
        A = np.stack([a * c2, a * s2], axis=-1)
        B = np.stack([d + c * c4, c * s4], axis=-1)
        vA = np.stack([-a * w2 * s2, a * w2 * c2], axis=-1)
        vB = np.stack([-c * w4 * s4, c * w4 * c4], axis=-1)
        aA = np.stack([-a * al2 * s2 - a * w2**2 * c2, a * al2 * c2 - a * w2**2 * s2], axis=-1)
        aB = np.stack([-c * al4 * s4 - c * w4**2 * c4, c * al4 * c4 - c * w4**2 * s4], axis=-1)
        O4 = np.broadcast_to(np.array([d, 0.0]), A.shape).copy()
        return FourBarState(
            theta2=t2,
            omega2=np.asarray(w2),
            alpha2=np.asarray(al2),
            theta3=t3,
            theta4=t4,
            omega3=w3,
            omega4=w4,
            alpha3=al3,
            alpha4=al4,
            A=A,
            B=B,
            O4=O4,
            vA=vA,
            vB=vB,
            aA=aA,
            aB=aB,
            transmission_angle=self.transmission_angle(t2),
        )

    def transmission_angle(self, theta2: ArrayLike) -> np.ndarray:
        """Transmission angle μ ∈ [0, π] between coupler and rocker:
        cos μ = (b² + c² − f²)/(2bc), f² = a² + d² − 2ad cos θ2."""
        a, b, c, d = self.lengths
        t2 = np.asarray(theta2, dtype=float)
        f2 = a * a + d * d - 2 * a * d * np.cos(t2)
        return np.arccos(np.clip((b * b + c * c - f2) / (2 * b * c), -1.0, 1.0))

    def link_rates(self, theta2: ArrayLike) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Kinematic coefficients of the link angles: ``{link: (dψ/dθ2, d²ψ/dθ2²)}``.

        The angular acceleration of a link is ψ'' φ̇1² + ψ' φ̈1 (Eq. 30).
        """
        one = self.solve(theta2, 1.0, 0.0)  # ω = ψ', α = ψ''
        t2 = np.asarray(theta2, dtype=float)
        return {
            "crank": (np.ones_like(t2), np.zeros_like(t2)),
            "coupler": (one.omega3, one.alpha3),
            "rocker": (one.omega4, one.alpha4),
        }

    def point_kinematics(self, theta2: ArrayLike, link: str, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position P, dP/dθ2 and d²P/dθ2² of the point at fraction ``s`` ∈ [0, 1] along ``link``.

        Links run crank O2→A, coupler A→B, rocker B→O4 (the element direction of the
        assembly).  The rigid acceleration of the point is P'' φ̇1² + P' φ̈1 (Eq. 30).
        """
        if not (0.0 <= s <= 1.0):
            raise ValueError(f"s = {s!r}: must lie in [0, 1]")
        a, b, c, d = self.lengths
        t2 = np.asarray(theta2, dtype=float)
        st = self.solve(t2, 1.0, 0.0)
        e = lambda ang: np.stack([np.cos(ang), np.sin(ang)], axis=-1)  # noqa: E731
        n = lambda ang: np.stack([-np.sin(ang), np.cos(ang)], axis=-1)  # noqa: E731
        if link == "crank":
            P = s * a * e(t2)
            dP = s * a * n(t2)
            ddP = -s * a * e(t2)
        elif link == "coupler":
            w3, al3 = st.omega3[..., None], st.alpha3[..., None]
            P = st.A + s * b * e(st.theta3)
            dP = st.vA + s * b * w3 * n(st.theta3)
            ddP = st.aA + s * b * (al3 * n(st.theta3) - w3**2 * e(st.theta3))
        elif link == "rocker":
            r = (1.0 - s) * c  # distance from O4
            w4, al4 = st.omega4[..., None], st.alpha4[..., None]
            P = st.O4 + r * e(st.theta4)
            dP = r * w4 * n(st.theta4)
            ddP = r * (al4 * n(st.theta4) - w4**2 * e(st.theta4))
        else:
            raise ValueError(f"link = {link!r}: must be 'crank', 'coupler' or 'rocker'")
        return P, dP, ddP

    def __str__(self) -> str:
        return (
            f"FourBar crank {self.crank * 1e3:.1f} mm, coupler {self.coupler * 1e3:.1f} mm, rocker "
            f"{self.rocker * 1e3:.1f} mm, frame {self.frame * 1e3:.1f} mm ({self.assembly}, {self.grashof()})"
        )
