"""The four-bar linkage (Section 2.3): links, their sections and materials, frame, roots, geometry."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from .material_specs import BraidedComposite
from .validation import _positive

__all__ = ["ASSEMBLY_MODES", "BENDING_SIDES", "CRANK_ROOTS", "ROCKER_ROOTS", "Linkage", "LinkSpec"]

BENDING_SIDES = ("thickness", "width")
ASSEMBLY_MODES = ("open", "crossed")
CRANK_ROOTS = ("clamped", "spring")
ROCKER_ROOTS = ("pinned",)


@dataclass(frozen=True)
class LinkSpec:
    """One link: a straight prismatic beam of rectangular section b × h.

    ``bending_side`` says which side lies in the plane of motion: ``"thickness"``
    (default, NOTES.md item 10: the h side is in the plane, I = b h³/12) or ``"width"``
    (I = h b³/12).
    """

    length: float
    width: float = 0.020
    thickness: float = 0.005
    material: BraidedComposite = field(default_factory=BraidedComposite)
    bending_side: str = "thickness"

    @property
    def area(self) -> float:
        """Cross-section area A = b h [m²]."""
        return self.width * self.thickness

    @property
    def second_moment(self) -> float:
        """Second moment of area about the axis normal to the plane of motion [m⁴]."""
        if self.bending_side == "width":
            return self.thickness * self.width**3 / 12.0
        return self.width * self.thickness**3 / 12.0

    @property
    def mass(self) -> float:
        """Link mass ρ A L [kg]."""
        return self.material.density * self.area * self.length

    def problems(self, prefix: str) -> list[str]:
        """Problems of the link's dimensions and material, named under ``prefix``; empty when valid."""
        p: list[str] = []
        for f in ("length", "width", "thickness"):
            _positive(p, f"{prefix}.{f}", getattr(self, f), " m")
        if self.bending_side not in BENDING_SIDES:
            p.append(f"{prefix}.bending_side = {self.bending_side!r}: must be one of {BENDING_SIDES}")
        return p + self.material.problems(f"{prefix}.material")


@dataclass(frozen=True)
class Linkage:
    """The four-bar linkage O2-A-B-O4 (Fig. 1, 7; Section 4 (2)).

    ``crank`` O2A is driven by the motor, ``coupler`` AB, ``rocker`` O4B, frame O2O4 of
    ``frame_length``. ``assembly`` picks the open or crossed branch; the crank angle is
    measured from the frame line O2→O4, counter-clockwise.  ``crank_root``: ``"clamped"``
    to the motor shaft (default, NOTES.md item 11) or a rotational ``"spring"`` of
    ``crank_root_stiffness`` [N m/rad] between the shaft output and the crank root.
    """

    crank: LinkSpec
    coupler: LinkSpec
    rocker: LinkSpec
    frame_length: float
    assembly: str = "open"
    crank_root: str = "clamped"
    crank_root_stiffness: float = math.inf
    rocker_root: str = "pinned"
    pin_mass: float = 0.0

    def problems(self, prefix: str = "linkage") -> list[str]:
        """Problems of the links and the frame length; empty when valid."""
        p = (
            self.crank.problems(f"{prefix}.crank")
            + self.coupler.problems(f"{prefix}.coupler")
            + self.rocker.problems(f"{prefix}.rocker")
        )
        _positive(p, f"{prefix}.frame_length", self.frame_length, " m")
        if self.assembly not in ASSEMBLY_MODES:
            p.append(f"{prefix}.assembly = {self.assembly!r}: must be one of {ASSEMBLY_MODES}")
        if self.crank_root not in CRANK_ROOTS:
            p.append(f"{prefix}.crank_root = {self.crank_root!r}: must be one of {CRANK_ROOTS}")
        if self.rocker_root not in ROCKER_ROOTS:
            p.append(f"{prefix}.rocker_root = {self.rocker_root!r}: must be one of {ROCKER_ROOTS}")
        if not (isinstance(self.crank_root_stiffness, (int, float)) and self.crank_root_stiffness > 0):
            p.append(f"{prefix}.crank_root_stiffness = {self.crank_root_stiffness!r}: must be > 0 (inf = rigid)")
        if not (isinstance(self.pin_mass, (int, float)) and math.isfinite(self.pin_mass) and self.pin_mass >= 0):
            p.append(f"{prefix}.pin_mass = {self.pin_mass!r}: must be a finite number >= 0 kg")
        return p


def _linkage_geometry_problems(lk: Linkage) -> list[str]:
    """Assembly and full-rotation (Grashof crank) conditions of a four-bar.

    The crank (driven link) turns a full revolution in an assemblable four-bar when it is
    the shortest link and s + l <= p + q (Grashof), i.e. the three conditions below.
    """
    try:
        a, b, c, d = lk.crank.length, lk.coupler.length, lk.rocker.length, lk.frame_length
        if not all(isinstance(x, (int, float)) and math.isfinite(x) and x > 0 for x in (a, b, c, d)):
            return []  # reported as field problems already
    except AttributeError:
        return []
    p: list[str] = []
    # The crank can turn fully iff the loop closes at crank angles 0 and 180 deg:
    #   |b - c| <= |d - a|  and  a + d <= b + c.
    if a + d > b + c:
        p.append(
            f"links.crank.length + linkage.frame_length (crank + frame) = {a + d:.6g} m > links.coupler.length + "
            f"links.rocker.length (coupler + rocker) = {b + c:.6g} m: "
            "the loop cannot close at crank angle 180 deg (the crank cannot turn a full revolution)"
        )
    if abs(b - c) > abs(d - a):
        p.append(
            f"links.coupler.length, links.rocker.length: |coupler - rocker| = {abs(b - c):.6g} m > "
            f"|frame - crank| = {abs(d - a):.6g} m (linkage.frame_length, links.crank.length): "
            "the loop cannot close at crank angle 0 deg (the crank cannot turn a full revolution)"
        )
    return p
