"""The global degrees of freedom of the motor–linkage system (Section 2.3, Fig. 6-7).

Builds the DOF map: which global DOF U_k every local DOF of every element is (the
compatibility matrices B_i of Eq. 17-18), what each DOF is physically, where it sits on
the mechanism (for the rigid-body accelerations of Eq. 30), and the constraint
transformation U = T q that eliminates dependent DOFs.

Paper numbering (1-2-2 mesh with the motor; NOTES.md items 10-12):

====  ==========================================  ====  ==========================================
U1    rotor centre transverse (Y)                  U13   coupler mid-node slope
U2    rotor centre transverse (Z)                  U14   coupler mid-node curvature
U3    shaft torsion at the right bearing           U15   pin B, X
U4    shaft torsion at the output                  U16   pin B, Y
U5    crank-root slope (rotation)                  U17   coupler-end slope (at B)
U6    crank-root curvature                         U18   rocker slope at B
U7    pin A, X                                     U19   rocker mid-node X
U8    pin A, Y                                     U20   rocker mid-node Y
U9    crank-tip slope (at A)                       U21   rocker mid-node slope
U10   coupler-start slope (at A)                   U22   rocker mid-node curvature
U11   coupler mid-node X                           U23   rocker-root slope (at O4)
U12   coupler mid-node Y                           U24   rocker-root curvature
====  ==========================================  ====  ==========================================

Pins share translations, not rotations; the curvature at the moving pins A and B is zero
(no DOF); the crank root and the rocker root have no translations.  A refined mesh adds
interior nodes (X, Y, slope, curvature) in the same order, numbered on.

Hands to :mod:`motorlink.model.assembly` the element list with their B_i index maps and
to :mod:`motorlink.model.coupling` the DOF roles.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..errors import DesignError

if TYPE_CHECKING:
    from ..design.specs import Mesh


__all__ = ["DofInfo", "BeamElementDofs", "DofMap", "build_dofmap", "straight_beam_dofmap", "ROCKER_ROOT_CURVATURE"]

ROCKER_ROOT_CURVATURE = ("free", "zero")
LINKS = ("crank", "coupler", "rocker")


@dataclass(frozen=True)
class DofInfo:
    """One global DOF.

    kind : ``"rotor"``, ``"torsion"``, ``"x"``, ``"y"``, ``"slope"`` or ``"curvature"``.
    link : the link the DOF belongs to (for a shared pin translation, the first link).
    s : position along that link as a fraction of its length (0 at its start node).
    description : words.
    """

    label: str
    kind: str
    link: str
    s: float
    description: str


@dataclass(frozen=True)
class BeamElementDofs:
    """One beam element: link, its span [s0, s1] along the link, length, and the global
    index of each local DOF ``[X_a, Y_a, θ_a, κ_a, X_b, Y_b, θ_b, κ_b]`` (−1: held at zero).
    """

    link: str
    number: int
    s0: float
    s1: float
    length: float
    dofs: tuple[int, ...]


@dataclass(frozen=True)
class DofMap:
    """The DOFs of the system and the constraint transformation U = T q.

    Attributes
    ----------
    dofs : one :class:`DofInfo` per global DOF U (paper labels U1, U2, ...).
    elements : the beam elements.
    motor : indices of (u1, u2, u3, u4) in U, or None without the motor.
    T : n_U × n_q matrix, U = T q (q the independent coordinates).
    independent : for each column of T, the index in U of the DOF it stands for.
    named : name → index in U of the DOFs other stages need
        (``crank_root_slope``, ``crank_root_curvature``, ``pin_A_x`` ...).
    crank_root_spring : (i, j) indices of the rotational spring's ends (j = −1: ground), or None.
    pin_translations : ((iAx, iAy), (iBx, iBy)) for the pin masses.
    """

    dofs: tuple[DofInfo, ...]
    elements: tuple[BeamElementDofs, ...]
    motor: tuple[int, int, int, int] | None
    T: np.ndarray
    independent: tuple[int, ...]
    named: dict[str, int] = field(default_factory=dict)
    crank_root_spring: tuple[int, int] | None = None
    pin_translations: tuple[tuple[int, int], ...] = ()

    @property
    def n(self) -> int:
        """Number of global DOFs U."""
        return len(self.dofs)

    @property
    def n_independent(self) -> int:
        """Number of independent coordinates q."""
        return self.T.shape[1]

    @property
    def labels(self) -> tuple[str, ...]:
        """Paper labels U1, U2, ... of the global DOFs."""
        return tuple(d.label for d in self.dofs)

    def index(self, label_or_name: str) -> int:
        """Index in U of a label (``"U6"``) or a name (``"crank_root_curvature"``)."""
        if label_or_name in self.named:
            return self.named[label_or_name]
        for i, d in enumerate(self.dofs):
            if d.label == label_or_name:
                return i
        raise KeyError(f"{label_or_name!r}: no such DOF; known names {sorted(self.named)}")

    def table(self) -> str:
        """The DOF table as text."""
        lines = [f"{'DOF':<6}{'kind':<11}{'link':<9}{'s':>6}  description"]
        for i, d in enumerate(self.dofs):
            dep = "" if i in self.independent else "   (dependent)"
            lines.append(f"{d.label:<6}{d.kind:<11}{d.link:<9}{d.s:6.3f}  {d.description}{dep}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return (
            f"DofMap: {self.n} global DOFs U, {self.n_independent} independent, {len(self.elements)} beam "
            f"elements{', motor element' if self.motor else ''}"
        )


class _Builder:
    def __init__(self, offset: int = 0) -> None:
        self.dofs: list[DofInfo] = []
        self.named: dict[str, int] = {}
        self.offset = offset

    def add(self, kind: str, link: str, s: float, description: str, name: str | None = None) -> int:
        i = len(self.dofs)
        self.dofs.append(DofInfo(f"U{i + 1 + self.offset}", kind, link, s, description))
        if name:
            self.named[name] = i
        return i


def build_dofmap(
    mesh: Mesh,
    lengths: tuple[float, float, float],
    *,
    include_motor: bool = True,
    crank_root: str = "clamped",
    crank_root_stiffness: float = math.inf,
    rocker_root_curvature: str = "free",
    free_roots: bool = False,
) -> DofMap:
    """The DOF map of the four-bar (with or without the motor element).

    Parameters
    ----------
    mesh : :class:`motorlink.design.specs.Mesh` (elements per link).
    lengths : crank, coupler, rocker lengths [m].
    include_motor : with the motor element (U1-U4) or the "linkage without the motor"
        (crank root driven rigidly).
    crank_root : ``"clamped"`` (U5 ≡ U4, or U5 = 0 without the motor; NOTES.md item 11) or
        ``"spring"`` (U5 independent, rotational spring to U4 or to the ground). A
        ``"spring"`` of infinite stiffness is the clamped root.
    rocker_root_curvature : ``"free"`` (the paper keeps U24) or ``"zero"`` (eliminated).
    free_roots : give the root nodes O2 and O4 translation DOFs as well (appended after
        the paper's DOFs; for checks on the unconstrained assembly, e.g. the total mass).
    """
    if crank_root not in ("clamped", "spring"):
        raise DesignError(f"linkage.crank_root = {crank_root!r}: must be 'clamped' or 'spring'")
    if rocker_root_curvature not in ROCKER_ROOT_CURVATURE:
        raise DesignError(f"rocker_root_curvature = {rocker_root_curvature!r}: must be one of {ROCKER_ROOT_CURVATURE}")
    counts = {"crank": mesh.crank, "coupler": mesh.coupler, "rocker": mesh.rocker}
    for k, v in counts.items():
        if not (isinstance(v, int) and v >= 1):
            raise DesignError(f"mesh.{k} = {v!r}: must be an integer >= 1")
    if crank_root == "spring" and not math.isfinite(crank_root_stiffness):
        crank_root = "clamped"
    b = _Builder(0 if include_motor else 4)  # paper labels: without the motor U1-U4 are absent
    motor = None
    if include_motor:
        motor = (
            b.add("rotor", "motor", 0.0, "rotor centre transverse displacement (Y)", "rotor_y"),
            b.add("rotor", "motor", 0.0, "rotor centre transverse displacement (Z)", "rotor_z"),
            b.add("torsion", "motor", 0.0, "shaft torsion at the right bearing", "shaft_bearing_torsion"),
            b.add("torsion", "motor", 0.0, "shaft torsion at the output", "shaft_output_torsion"),
        )
    nodes, pin_a, pin_b = _link_nodes(b, counts, free_roots)
    elements = _beam_elements(nodes, counts, lengths)
    T, independent, spring = _constraints(b, include_motor, crank_root, rocker_root_curvature)
    return DofMap(
        dofs=tuple(b.dofs),
        elements=tuple(elements),
        motor=motor,
        T=T,
        independent=independent,
        named=dict(b.named),
        crank_root_spring=spring,
        pin_translations=(pin_a, pin_b),
    )


def _interior_nodes(b: _Builder, link: str, n: int) -> list[dict[str, int]]:
    """The n - 1 interior nodes of a link of n elements (X, Y, slope, curvature each)."""
    out = []
    for j in range(1, n):
        s = j / n
        tag = f"{link} node {j}/{n}"
        if link in ("coupler", "rocker") and n == 2:
            tag = f"{link} mid-node"
        out.append(
            {
                "x": b.add("x", link, s, f"{tag} X", f"{link}_node{j}_x"),
                "y": b.add("y", link, s, f"{tag} Y", f"{link}_node{j}_y"),
                "slope": b.add("slope", link, s, f"{tag} slope", f"{link}_node{j}_slope"),
                "curvature": b.add("curvature", link, s, f"{tag} curvature", f"{link}_node{j}_curvature"),
            }
        )
    return out


def _link_nodes(b: _Builder, counts: dict[str, int], free_roots: bool
                ) -> tuple[dict[str, list[dict[str, int]]], tuple[int, int], tuple[int, int]]:
    """The nodes of each link in the paper's DOF order (dicts kind -> index, −1 absent): crank
    root, crank interior, pin A, coupler interior, pin B, rocker interior, rocker root; the
    pins A and B share their translations between the links they join."""
    nodes: dict[str, list[dict[str, int]]] = {}
    root = {
        "x": -1,
        "y": -1,
        "slope": b.add("slope", "crank", 0.0, "crank-root slope (rotation)", "crank_root_slope"),
        "curvature": b.add("curvature", "crank", 0.0, "crank-root curvature", "crank_root_curvature"),
    }
    crank_int = _interior_nodes(b, "crank", counts["crank"])
    ax = b.add("x", "crank", 1.0, "pin A, X", "pin_A_x")
    ay = b.add("y", "crank", 1.0, "pin A, Y", "pin_A_y")
    tip = {"x": ax, "y": ay, "slope": b.add("slope", "crank", 1.0, "crank-tip slope (at A)", "crank_tip_slope"),
           "curvature": -1}
    nodes["crank"] = [root] + crank_int + [tip]
    cstart = {"x": ax, "y": ay, "slope": b.add("slope", "coupler", 0.0, "coupler-start slope (at A)",
                                                 "coupler_start_slope"), "curvature": -1}
    coupler_int = _interior_nodes(b, "coupler", counts["coupler"])
    bx = b.add("x", "coupler", 1.0, "pin B, X", "pin_B_x")
    by = b.add("y", "coupler", 1.0, "pin B, Y", "pin_B_y")
    cend = {"x": bx, "y": by, "slope": b.add("slope", "coupler", 1.0, "coupler-end slope (at B)", "coupler_end_slope"),
            "curvature": -1}
    nodes["coupler"] = [cstart] + coupler_int + [cend]
    rstart = {"x": bx, "y": by, "slope": b.add("slope", "rocker", 0.0, "rocker slope at B", "rocker_B_slope"),
              "curvature": -1}
    rocker_int = _interior_nodes(b, "rocker", counts["rocker"])
    rroot = {
        "x": -1,
        "y": -1,
        "slope": b.add("slope", "rocker", 1.0, "rocker-root slope (at O4)", "rocker_root_slope"),
        "curvature": b.add("curvature", "rocker", 1.0, "rocker-root curvature", "rocker_root_curvature"),
    }
    nodes["rocker"] = [rstart] + rocker_int + [rroot]
    if free_roots:
        root["x"] = b.add("x", "crank", 0.0, "O2 X (free-roots check only)", "O2_x")
        root["y"] = b.add("y", "crank", 0.0, "O2 Y (free-roots check only)", "O2_y")
        rroot["x"] = b.add("x", "rocker", 1.0, "O4 X (free-roots check only)", "O4_x")
        rroot["y"] = b.add("y", "rocker", 1.0, "O4 Y (free-roots check only)", "O4_y")
    return nodes, (ax, ay), (bx, by)


def _beam_elements(nodes: dict[str, list[dict[str, int]]], counts: dict[str, int],
                   lengths: tuple[float, float, float]) -> list[BeamElementDofs]:
    """The beam elements of the links: their 8 local DOFs (Eq. 17-18) as global indices."""
    elements = []
    for link, L in zip(LINKS, lengths):
        n = counts[link]
        for j in range(n):
            na, nb = nodes[link][j], nodes[link][j + 1]
            idx = tuple(nd[k] for nd in (na, nb) for k in ("x", "y", "slope", "curvature"))
            elements.append(BeamElementDofs(link, j + 1, j / n, (j + 1) / n, L / n, idx))
    return elements


def _constraints(b: _Builder, include_motor: bool, crank_root: str, rocker_root_curvature: str
                 ) -> tuple[np.ndarray, tuple[int, ...], tuple[int, int] | None]:
    """The constraint transformation U = T q: the clamped crank root follows the shaft output
    torsion (or is 0 without the motor), a zero rocker-root curvature is eliminated; returns
    ``(T, independent, crank_root_spring)``."""
    n = len(b.dofs)
    dependent: dict[int, tuple[int, float] | None] = {}  # index -> (master, factor) or None (zero)
    i5 = b.named["crank_root_slope"]
    spring = None
    if crank_root == "clamped":
        dependent[i5] = (b.named["shaft_output_torsion"], 1.0) if include_motor else None
    else:
        spring = (i5, b.named["shaft_output_torsion"] if include_motor else -1)
    if rocker_root_curvature == "zero":
        dependent[b.named["rocker_root_curvature"]] = None
    independent = tuple(i for i in range(n) if i not in dependent)
    col = {i: c for c, i in enumerate(independent)}
    T = np.zeros((n, len(independent)))
    for i in range(n):
        if i in col:
            T[i, col[i]] = 1.0
        elif dependent[i] is not None:
            m, f = dependent[i]
            T[i, col[m]] = f
    return T, independent, spring


def straight_beam_dofmap(n_elements: int, length: float, *, root: str = "clamped", tip: str = "free") -> DofMap:
    """A single straight link along X of ``n_elements`` paper beam elements (for checks
    against closed-form beams): ``root`` ``"clamped"`` (no translation, no slope) or
    ``"pinned"``; ``tip`` ``"free"``, ``"pinned"`` (no translation, zero curvature) or
    ``"clamped"``.
    """
    if root not in ("clamped", "pinned") or tip not in ("free", "pinned", "clamped"):
        raise ValueError(f"root = {root!r}, tip = {tip!r}: root in (clamped, pinned), tip in (free, pinned, clamped)")
    b = _Builder()
    nodes = []
    for j in range(n_elements + 1):
        s = j / n_elements
        nd = {k: b.add(k, "beam", s, f"node {j} {k}") for k in ("x", "y", "slope", "curvature")}
        nodes.append(nd)
    held: set[int] = set()
    held |= {nodes[0]["x"], nodes[0]["y"]} | ({nodes[0]["slope"]} if root == "clamped" else set())
    if root == "pinned":
        held.add(nodes[0]["curvature"])
    if tip in ("pinned", "clamped"):
        held |= {nodes[-1]["x"], nodes[-1]["y"]}
    if tip == "pinned":
        held.add(nodes[-1]["curvature"])
    if tip == "clamped":
        held.add(nodes[-1]["slope"])
    elements = []
    for j in range(n_elements):
        idx = tuple(nd[k] for nd in (nodes[j], nodes[j + 1]) for k in ("x", "y", "slope", "curvature"))
        elements.append(BeamElementDofs("beam", j + 1, j / n_elements, (j + 1) / n_elements, length / n_elements, idx))
    independent = tuple(i for i in range(len(b.dofs)) if i not in held)
    T = np.zeros((len(b.dofs), len(independent)))
    for c, i in enumerate(independent):
        T[i, c] = 1.0
    return DofMap(tuple(b.dofs), tuple(elements), None, T, independent, dict(b.named))
