"""An INDEPENDENT finite-element model of the elastic four-bar (test-only).

Standard planar Euler–Bernoulli frame elements (Przemieniecki, *Theory of Matrix
Structural Analysis*, 1968, Ch. 5 and 11; Cook et al., *Concepts and Applications of
FEA*, 4th ed., Sect. 2.4 and 11.3): axial displacement linear, bending cubic Hermite,
three DOFs (u, w, θ) per node, consistent mass matrix. Written from scratch with numpy;
it shares no code with motorlink.model (own geometry by circle intersection, own DOF
numbering, own assembly).

Joints as in motorlink's reading of the paper: pins A and B share the translations of
the links they join but not their rotations (moment-free); the crank root at O2 is
clamped (to a rigid drive, or through a torsional spring ``k_root`` of an inertia
``J_root`` for a compliant shaft); the rocker root at O4 is pinned.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sl

__all__ = ["frame_element", "four_bar_positions", "four_bar_frequencies", "straight_beam_frequencies"]


def frame_element(L: float, rhoA: float, EA: float, EI: float, angle: float) -> tuple[np.ndarray, np.ndarray]:
    """Global 6 × 6 mass and stiffness of a 2-node frame element [u1, v1, θ1, u2, v2, θ2]."""
    k = np.zeros((6, 6))
    a = EA / L
    k[np.ix_([0, 3], [0, 3])] = a * np.array([[1, -1], [-1, 1]])
    b = EI / L**3
    kb = b * np.array(
        [[12, 6 * L, -12, 6 * L], [6 * L, 4 * L * L, -6 * L, 2 * L * L], [-12, -6 * L, 12, -6 * L],
         [6 * L, 2 * L * L, -6 * L, 4 * L * L]]
    )
    ib = [1, 2, 4, 5]
    k[np.ix_(ib, ib)] = kb
    m = np.zeros((6, 6))
    m[np.ix_([0, 3], [0, 3])] = rhoA * L / 6 * np.array([[2, 1], [1, 2]])
    mb = rhoA * L / 420 * np.array(
        [[156, 22 * L, 54, -13 * L], [22 * L, 4 * L * L, 13 * L, -3 * L * L], [54, 13 * L, 156, -22 * L],
         [-13 * L, -3 * L * L, -22 * L, 4 * L * L]]
    )
    m[np.ix_(ib, ib)] = mb
    c, s = math.cos(angle), math.sin(angle)
    r = np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])
    R = np.zeros((6, 6))
    R[:3, :3] = r
    R[3:, 3:] = r
    return R.T @ m @ R, R.T @ k @ R


def four_bar_positions(theta2: float, a: float, b: float, c: float, d: float, open_branch: bool = True):
    """A and B by intersecting the circle |B − A| = b with |B − O4| = c (own geometry)."""
    A = np.array([a * math.cos(theta2), a * math.sin(theta2)])
    O4 = np.array([d, 0.0])
    v = O4 - A
    f = float(np.hypot(*v))
    x = (b * b - c * c + f * f) / (2 * f)  # distance from A along A→O4 to the chord
    h = math.sqrt(max(b * b - x * x, 0.0))
    ev = v / f
    nv = np.array([-ev[1], ev[0]])
    B = A + x * ev + (h if open_branch else -h) * nv
    return A, B, O4


def _mesh_link(P0, P1, n, start_nodes, end_nodes, node_xy, new_node):
    """Nodes along P0→P1 with n elements; returns list of (translation node ids)."""
    ids = [start_nodes]
    for j in range(1, n):
        ids.append(new_node(P0 + (P1 - P0) * j / n))
    ids.append(end_nodes)
    return ids


def four_bar_frequencies(
    theta2: float,
    lengths: tuple[float, float, float, float],
    props: dict[str, tuple[float, float, float]],
    *,
    n_per_link: int = 40,
    count: int = 6,
    open_branch: bool = True,
    pin_mass: float = 0.0,
    k_root: float | None = None,
    J_root: float = 0.0,
    free_rotor: tuple[float, float, float, float, float] | None = None,
) -> np.ndarray:
    """Natural frequencies [Hz] of the elastic four-bar at crank angle ``theta2``.

    props : link → (ρA, EA, EI).  ``k_root`` None: crank root clamped to a rigid drive;
    else a torsional spring to the ground with an extra rotary inertia ``J_root`` on the
    crank-root rotation.

    ``free_rotor = (J_rotor, GJ, J1, l12, l13)``: the motor instead of a drive — a FREE rotor
    node of inertia ``J_rotor`` tied to the crank root through the shaft in torsion, two
    linear torsion elements (rotor → bearing, l12; bearing → output, l13) with stiffness
    GJ/l [1 −1; −1 1] and consistent mass J1 l/6 [2 1; 1 2] (Przemieniecki Ch. 5), all in
    absolute angles. The system is then free in rigid rotation: its zero mode (the mechanism
    turning as a whole) is dropped and the ``count`` elastic ones returned.
    """
    a, b, c, d = lengths
    A, B, O4 = four_bar_positions(theta2, a, b, c, d, open_branch)
    O2 = np.zeros(2)
    # DOF bookkeeping: translation pairs per point, a rotation per (link, node)
    trans: list[tuple[int, int]] = []
    ndof = [0]

    def new_t():
        trans.append((ndof[0], ndof[0] + 1))
        ndof[0] += 2
        return len(trans) - 1

    def new_r():
        ndof[0] += 1
        return ndof[0] - 1

    tO2, tA, tB, tO4 = new_t(), new_t(), new_t(), new_t()
    fixed: list[int] = list(trans[tO2]) + list(trans[tO4])
    elems = []
    root_rot = None
    for link, P0, P1, t0, t1 in (("crank", O2, A, tO2, tA), ("coupler", A, B, tA, tB), ("rocker", O4, B, tO4, tB)):
        pts = [t0] + [new_t() for _ in range(1, n_per_link)] + [t1]
        rots = [new_r() for _ in range(n_per_link + 1)]
        if link == "crank":
            root_rot = rots[0]
        ang = math.atan2(*(P1 - P0)[::-1])
        Le = float(np.hypot(*(P1 - P0))) / n_per_link
        for j in range(n_per_link):
            dofs = [*trans[pts[j]], rots[j], *trans[pts[j + 1]], rots[j + 1]]
            elems.append((dofs, Le, props[link], ang))
    N = ndof[0]
    M = np.zeros((N, N))
    K = np.zeros((N, N))
    for dofs, Le, (rhoA, EA, EI), ang in elems:
        me, ke = frame_element(Le, rhoA, EA, EI, ang)
        M[np.ix_(dofs, dofs)] += me
        K[np.ix_(dofs, dofs)] += ke
    for t in (tA, tB):
        for i in trans[t]:
            M[i, i] += pin_mass
    skip = 0
    if free_rotor is not None:
        J_rotor, GJ, J1, l12, l13 = free_rotor
        rotor, bearing = N, N + 1
        M = np.pad(M, ((0, 2), (0, 2)))
        K = np.pad(K, ((0, 2), (0, 2)))
        for a, b, L in ((rotor, bearing, l12), (bearing, root_rot, l13)):
            ix = np.ix_([a, b], [a, b])
            K[ix] += GJ / L * np.array([[1.0, -1.0], [-1.0, 1.0]])
            M[ix] += J1 * L / 6 * np.array([[2.0, 1.0], [1.0, 2.0]])
        M[rotor, rotor] += J_rotor
        N += 2
        skip = 1
    elif k_root is None:
        fixed.append(root_rot)
    else:
        K[root_rot, root_rot] += k_root
        M[root_rot, root_rot] += J_root
    free = np.setdiff1d(np.arange(N), fixed)
    lam = sl.eigh(K[np.ix_(free, free)], M[np.ix_(free, free)], eigvals_only=True,
                  subset_by_index=[skip, skip + count - 1])
    return np.sqrt(np.maximum(lam, 0.0)) / (2 * math.pi)


def straight_beam_frequencies(L, rhoA, EA, EI, *, n=40, root="clamped", tip="free", count=3):
    """Bending/axial frequencies [Hz] of one straight beam with the frame element."""
    N = 3 * (n + 1)
    M = np.zeros((N, N))
    K = np.zeros((N, N))
    for j in range(n):
        me, ke = frame_element(L / n, rhoA, EA, EI, 0.0)
        idx = list(range(3 * j, 3 * j + 6))
        M[np.ix_(idx, idx)] += me
        K[np.ix_(idx, idx)] += ke
    fixed = [0, 1] + ([2] if root == "clamped" else [])
    if tip in ("pinned", "clamped"):
        fixed += [3 * n, 3 * n + 1] + ([3 * n + 2] if tip == "clamped" else [])
    free = np.setdiff1d(np.arange(N), fixed)
    lam = sl.eigh(K[np.ix_(free, free)], M[np.ix_(free, free)], eigvals_only=True, subset_by_index=[0, count - 1])
    return np.sqrt(lam) / (2 * math.pi)
