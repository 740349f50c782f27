"""Assembly of the global mass and stiffness matrices (Eq. 17-19).

M(θ2) = Σ_i B_iᵀ R_iᵀ m̄_i R_i B_i and K(θ2) likewise, for the motor element (i = 1,
constant) and the beam elements (i = 2..6 in the 1-2-2 mesh), whose orientation, hence
R_i, follows the crank angle θ2 through the loop closure (NOTES.md item 18). The
element matrices m̄, k̄ are the CasADi Functions of :mod:`motorlink.symbolic`; the whole
angle-dependent assembly is ONE CasADi Function ``(theta, p) -> (M, K)`` of the crank
angle and the design numbers p (mass per length, EA, EI of each link, pin mass,
crank-root spring), mapped over many angles with ``Function.map``.

Hands to :mod:`motorlink.model.system` the Functions in global DOFs U and in the
independent coordinates q (M_q = Tᵀ M T).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from ..errors import DesignError
from ..materials import effective_material
from .dofs import DofMap

if TYPE_CHECKING:
    import casadi as ca
    from numpy.typing import ArrayLike

    from ..design.specs import Design
    from ..symbolic.models import ElementModels


__all__ = [
    "SectionProperties",
    "PARAMETER_NAMES",
    "link_properties",
    "parameter_vector",
    "element_rotation",
    "Assembly",
    "build_assembly",
    "batch",
]

#: Layout of the design-number vector p of the assembled Function.
PARAMETER_NAMES = (
    "crank.mass_per_length",
    "crank.EA",
    "crank.EI",
    "coupler.mass_per_length",
    "coupler.EA",
    "coupler.EI",
    "rocker.mass_per_length",
    "rocker.EA",
    "rocker.EI",
    "pin_mass",
    "crank_root_stiffness",
)


@dataclass(frozen=True)
class SectionProperties:
    """What the beam element needs of one link: ρA [kg/m], EA [N], EI [N m²]
    (E = the braided composite's effective axial modulus E_x)."""

    mass_per_length: float
    EA: float
    EI: float
    modulus: float
    density: float

    def __post_init__(self) -> None:
        for f in ("mass_per_length", "EA", "EI", "modulus", "density"):
            v = getattr(self, f)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise DesignError(f"section.{f} = {v!r}: must be a finite number > 0")


def link_properties(design: Design, *, modulus_factor: float = 1.0) -> dict[str, SectionProperties]:
    """ρA, EA, EI of the crank, coupler and rocker of ``design`` (Eq. 8, 14).

    E is :func:`motorlink.materials.effective_material` ``.axial_modulus`` of each link's
    composite, times ``modulus_factor`` (a calibration knob, 1 by default); ρ its density.
    """
    out = {}
    for name, link in design.links.items():
        mat = effective_material(link.material)
        E = float(mat.axial_modulus) * modulus_factor
        rho = float(mat.density)
        out[name] = SectionProperties(rho * link.area, E * link.area, E * link.second_moment, E, rho)
    return out


def parameter_vector(props: dict[str, SectionProperties], pin_mass: float, crank_root_stiffness: float) -> np.ndarray:
    """The vector p (layout :data:`PARAMETER_NAMES`)."""
    p = []
    for link in ("crank", "coupler", "rocker"):
        s = props[link]
        p += [s.mass_per_length, s.EA, s.EI]
    k = crank_root_stiffness if math.isfinite(crank_root_stiffness) else 0.0
    return np.array(p + [pin_mass, k], dtype=float)


def element_rotation(angle: float | ca.SX) -> np.ndarray | ca.SX:
    """R_i (Eq. 17): the 8 × 8 map from global [X, Y, θ, κ]×2 to local [u, w, θ, κ]×2
    of an element whose axis makes ``angle`` with X (CasADi SX)."""
    import casadi as ca

    c, s = ca.cos(angle), ca.sin(angle)
    R = ca.SX.zeros(8, 8)
    for o in (0, 4):
        R[o, o], R[o, o + 1] = c, s
        R[o + 1, o], R[o + 1, o + 1] = -s, c
        R[o + 2, o + 2] = 1.0
        R[o + 3, o + 3] = 1.0
    return R


@dataclass(frozen=True)
class Assembly:
    """The assembled system as CasADi Functions.

    Attributes
    ----------
    MK : Function ``(theta, p) -> (M, K)`` in global DOFs U (n × n).
    MKq : Function ``(theta, p) -> (Mq, Kq)`` in independent coordinates q.
    dofmap : the DOF map.
    """

    MK: ca.Function
    MKq: ca.Function
    dofmap: DofMap
    _evaluators: dict = field(default_factory=dict, repr=False, compare=False)

    def evaluate(self, theta: float, p: np.ndarray, *, independent: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """M, K at one crank angle (numpy)."""
        M, K = self.sweep(np.array([float(theta)]), p, independent=independent)
        return M[0], K[0]

    def sweep(self, thetas: ArrayLike, p: np.ndarray, *, independent: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """M, K at many crank angles: arrays (n_angles, n, n), one mapped Function call
        (evaluated through CasADi's buffer interface straight into numpy memory)."""
        f = self.MKq if independent else self.MK
        th = np.ascontiguousarray(np.atleast_1d(np.asarray(thetas, dtype=float)))
        pv = np.ascontiguousarray(np.asarray(p, dtype=float).ravel())
        if pv.size != len(PARAMETER_NAMES):
            raise ValueError(f"p has {pv.size} entries: must have {len(PARAMETER_NAMES)} ({PARAMETER_NAMES})")
        key = (independent, th.size)
        ev = self._evaluators.get(key)
        if ev is None:
            if len(self._evaluators) > 16:  # many different angle counts: keep memory bounded
                self._evaluators.clear()
            ev = self._evaluators[key] = _MappedEvaluator(f, th.size)
        return ev.evaluate(th, pv)


class _MappedEvaluator:
    """``Function.map(count)`` of the sparse assembly with numpy buffers (no DM conversion): the
    nonzeros of every angle are scattered into dense numpy stacks.  (Mapping the densified Function
    instead took 5.5 s to build on the 8-16-16 mesh, against 0.1 s: its n^2 outputs are mostly
    structural zeros.)"""

    def __init__(self, f: ca.Function, count: int) -> None:
        self.n = f.size1_out(0)
        self.count = count
        self.fm = f.map(count, [False, True], [False, False])
        self.buf, self.trigger = self.fm.buffer()
        self.th = np.zeros(count)
        self.p = np.zeros(f.size1_in(1))
        self.pattern = [tuple(np.asarray(v) for v in f.sparsity_out(k).get_triplet()) for k in range(2)]
        self.out = [np.zeros(f.nnz_out(k) * count) for k in range(2)]
        self.buf.set_arg(0, memoryview(self.th))
        self.buf.set_arg(1, memoryview(self.p))
        self.buf.set_res(0, memoryview(self.out[0]))
        self.buf.set_res(1, memoryview(self.out[1]))

    def evaluate(self, th: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(M, K) stacks (count, n, n) at the angles ``th`` for parameters ``p``."""
        self.th[:] = th
        self.p[:] = p
        self.trigger()
        n, c = self.n, self.count
        res = []
        for o, (rows, cols) in zip(self.out, self.pattern):
            # the mapped output is n x (n count), horizontally stacked: per angle, the nonzeros in
            # the Function's own (column-major) order
            A = np.zeros((c, n, n))
            A[:, rows, cols] = o.reshape(c, rows.size)
            res.append(A)
        return res[0], res[1]


def batch(dm: ca.DM, count: int) -> np.ndarray:
    """Turn a mapped output (n × n·count, horizontally stacked) into (count, n, n)."""
    a = np.array(dm)
    n = a.shape[0]
    return a.reshape(n, count, a.shape[1] // count).transpose(1, 0, 2)


def build_assembly(
    dofmap: DofMap,
    element_models: ElementModels,
    orientation: Callable[[str, Any], Any],
    *,
    motor_matrices: tuple[np.ndarray, np.ndarray] | None = None,
    motor_dofs: list[int] | None = None,
    name: str = "assembly",
) -> Assembly:
    """Build the assembled M(θ2), K(θ2) as CasADi Functions.

    Parameters
    ----------
    dofmap : the DOFs and elements.
    element_models : :func:`motorlink.symbolic.element_models` result (``.beam.mass``,
        ``.beam.stiffness``).
    orientation : ``orientation(link, theta)`` → the angle of the link's element axis
        with X (CasADi SX expression of the crank angle SX ``theta``).
    motor_matrices : the motor element's m̄1, k̄1 (4 × 4, constant: the shaft axis does
        not turn with the linkage), placed at ``dofmap.motor``; or a larger constant block
        placed at ``motor_dofs`` (entries −1: held, skipped; the flexible shaft).
    """
    import casadi as ca

    n = dofmap.n
    theta = ca.SX.sym("theta")
    p = ca.SX.sym("p", len(PARAMETER_NAMES))
    pidx = {nm: i for i, nm in enumerate(PARAMETER_NAMES)}
    # structurally sparse (ca.SX(n, n), not SX.zeros): the entries the elements touch become the
    # pattern, so that T^T M T and the mapped sweeps work on the band, not on n^2 symbolic zeros
    # (8-16-16 mesh: build_system 4.6 -> 0.4 s, a 256-angle sweep 5.3 -> 0.14 s; docs/validation.md)
    M = ca.SX(n, n)
    K = ca.SX(n, n)
    links = {e.link for e in dofmap.elements}
    rot = {lk: element_rotation(orientation(lk, theta)) for lk in links}
    for e in dofmap.elements:
        key = e.link if e.link in ("crank", "coupler", "rocker") else "crank"
        m_loc = element_models.beam.mass(e.length, p[pidx[f"{key}.mass_per_length"]])
        k_loc = element_models.beam.stiffness(e.length, p[pidx[f"{key}.EA"]], p[pidx[f"{key}.EI"]])
        R = rot[e.link]
        me = R.T @ m_loc @ R
        ke = R.T @ k_loc @ R
        keep = [j for j, k in enumerate(e.dofs) if k >= 0]
        glob = [e.dofs[j] for j in keep]
        for a_, ga in zip(keep, glob):
            for b_, gb in zip(keep, glob):
                M[ga, gb] += me[a_, b_]
                K[ga, gb] += ke[a_, b_]
    # lumped pin masses on the translations of A and B
    for ix, iy in dofmap.pin_translations:
        M[ix, ix] += p[pidx["pin_mass"]]
        M[iy, iy] += p[pidx["pin_mass"]]
    if dofmap.crank_root_spring is not None:
        i, j = dofmap.crank_root_spring
        k = p[pidx["crank_root_stiffness"]]
        K[i, i] += k
        if j >= 0:
            K[j, j] += k
            K[i, j] -= k
            K[j, i] -= k
    if motor_matrices is not None:
        if dofmap.motor is None:
            raise ValueError("motor_matrices given but the DOF map has no motor element")
        Mm, Km = (np.asarray(x, float) for x in motor_matrices)
        mi = list(dofmap.motor) if motor_dofs is None else list(motor_dofs)
        for a_, ga in enumerate(mi):
            for b_, gb in enumerate(mi):
                if ga >= 0 and gb >= 0 and (Mm[a_, b_] != 0 or Km[a_, b_] != 0):
                    M[ga, gb] += Mm[a_, b_]
                    K[ga, gb] += Km[a_, b_]
    T = ca.sparsify(ca.DM(dofmap.T))
    MK = ca.Function(name, [theta, p], [M, K], ["theta", "p"], ["M", "K"])
    MKq = ca.Function(name + "_q", [theta, p], [T.T @ M @ T, T.T @ K @ T], ["theta", "p"], ["Mq", "Kq"])
    return Assembly(MK, MKq, dofmap)
