"""Frozen dataclasses for everything a user describes (the *design*).

All quantities are SI: metres, kilograms, seconds, pascals, radians, ampere-turns.
Units written by a user (``"210 mm"``, ``"288 rpm"``) are converted at the
boundary by :mod:`motorlink.design.units` / :mod:`motorlink.design.io`.

Validation
----------
Leaf specs do not raise on their own; each has ``problems(prefix)`` returning a
list of messages (field, value, allowed range). :class:`Design` collects the
problems of every part in ``__post_init__`` and raises one
:class:`~motorlink.errors.DesignError` that lists them all at once.

The specs live by part, re-exported here: :mod:`.material_specs` (fibre, matrix, braided
composite), :mod:`.motor_specs` (motor, shaft, eccentricity), :mod:`.linkage_specs` (links,
linkage), :mod:`.plausibility` (whole-design plausibility and conditioning); this module
holds the operating point, mesh, options, the paper's data and the :class:`Design`.

Paper: Section 4 (1)-(4) gives the example's numbers; Sections 2.1-2.2 define
the quantities.  Hands a validated :class:`Design` to ``materials`` (effective
constants), ``symbolic`` (element models) and ``model`` (the 24-DOF system).
"""
from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass, field, replace

from ..errors import DesignError
from .linkage_specs import (
    ASSEMBLY_MODES,
    BENDING_SIDES,
    CRANK_ROOTS,
    ROCKER_ROOTS,
    Linkage,
    LinkSpec,
    _linkage_geometry_problems,
)
from .material_specs import (
    AXIAL_MODULUS_RULES,
    MICROMECHANICS_RULES,
    BraidedComposite,
    Fibre,
    Matrix,
)
from .motor_specs import SHAFT_MODELS, EccentricitySpec, MotorSpec, ShaftSpec
from .plausibility import (
    MAX_EIGENVALUE_SPREAD,
    PLAUSIBLE,
    _conditioning_problems,
    _plausibility_doubts,
    _plausibility_problems,
)
from .validation import DesignWarning, _positive

__all__ = [
    "Fibre",
    "Matrix",
    "BraidedComposite",
    "LinkSpec",
    "ShaftSpec",
    "MotorSpec",
    "Linkage",
    "OperatingPoint",
    "Mesh",
    "Options",
    "PaperData",
    "Design",
    "DesignWarning",
    "EccentricitySpec",
    "PLAUSIBLE",
    "MAX_EIGENVALUE_SPREAD",
    "ASSEMBLY_MODES",
    "AXIAL_MODULUS_RULES",
    "BENDING_SIDES",
    "CRANK_ROOTS",
    "DAMPING_KINDS",
    "MICROMECHANICS_RULES",
    "ROCKER_ROOTS",
    "ROCKER_ROOT_CURVATURES",
    "SHAFT_MODELS",
]

DAMPING_KINDS = ("modal", "stiffness")
ROCKER_ROOT_CURVATURES = ("free", "zero")


@dataclass(frozen=True)
class OperatingPoint:
    """Operating point: crank speed Ω1 [rad/s] (Section 4: 288 rpm) and the magnetic
    pulsation Ω0 [rad/s]; ``magnetic_frequency=None`` takes Ω0 = 2ω0 from the motor
    (Eq. 24; NOTES.md item 14 says to use Ω1 and Ω0 as inputs)."""

    crank_speed: float = 288.0 * 2.0 * math.pi / 60.0
    magnetic_frequency: float | None = None

    def problems(self, prefix: str = "operating") -> list[str]:
        """Problems of the crank speed and magnetic frequency (finite, > 0); empty when valid."""
        p: list[str] = []
        _positive(p, f"{prefix}.crank_speed", self.crank_speed, " rad/s")
        if self.magnetic_frequency is not None:
            _positive(p, f"{prefix}.magnetic_frequency", self.magnetic_frequency, " rad/s")
        return p


@dataclass(frozen=True)
class Mesh:
    """Number of beam elements per link (paper default 1-2-2, Section 2.3, Fig. 7)."""

    crank: int = 1
    coupler: int = 2
    rocker: int = 2

    def problems(self, prefix: str = "mesh") -> list[str]:
        """Problems of the element counts (integers in [1, 200]); empty when valid."""
        p: list[str] = []
        for f in ("crank", "coupler", "rocker"):
            v = getattr(self, f)
            if not (isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 200):
                p.append(f"{prefix}.{f} = {v!r}: must be an integer in [1, 200]")
        return p


@dataclass(frozen=True)
class Options:
    """Modelling options.

    eccentricity_order : highest power n of ε1 kept in the series of Eq. (4) (default 2,
        as the paper; even orders above 2 add the nonlinear unbalanced magnetic pull).
    damping_kind : ``"modal"`` (ratios ξ_r) or ``"stiffness"`` (C = β K, Eq. 20).
    damping_ratio : ξ used for every mode (``"modal"``) or at mode 1 to set β (``"stiffness"``).
    fourier_terms : N of Eq. (31)-(32), harmonics of the self-excitation force kept.
    include_motor : include the motor element (False: "linkage without the motor").
    rocker_root_curvature : ``"free"`` (the paper keeps the curvature U24 at the pinned rocker
        root, NOTES.md item 12) or ``"zero"`` (impose the moment-free pin).
    """

    eccentricity_order: int = 2
    damping_kind: str = "modal"
    damping_ratio: float = 0.02
    fourier_terms: int = 12
    include_motor: bool = True
    rocker_root_curvature: str = "free"

    def problems(self, prefix: str = "options") -> list[str]:
        """Problems of the model options (series order, damping kind, ...); empty when valid."""
        p: list[str] = []
        v = self.eccentricity_order
        if not (isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= 12):
            p.append(f"{prefix}.eccentricity_order = {v!r}: must be an integer in [0, 12]")
        if self.damping_kind not in DAMPING_KINDS:
            p.append(f"{prefix}.damping_kind = {self.damping_kind!r}: must be one of {DAMPING_KINDS}")
        if not (isinstance(self.damping_ratio, (int, float)) and 0.0 <= self.damping_ratio < 1.0):
            p.append(f"{prefix}.damping_ratio = {self.damping_ratio!r}: must lie in [0, 1)")
        v = self.fourier_terms
        if not (isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 200):
            p.append(f"{prefix}.fourier_terms = {v!r}: must be an integer in [1, 200]")
        if not isinstance(self.include_motor, bool):
            p.append(f"{prefix}.include_motor = {self.include_motor!r}: must be true or false")
        if self.rocker_root_curvature not in ROCKER_ROOT_CURVATURES:
            p.append(f"{prefix}.rocker_root_curvature = {self.rocker_root_curvature!r}: must be one of "
                     f"{ROCKER_ROOT_CURVATURES}")
        return p


#: A resonance relation of the paper's form "factor - omega_j" (Eq. 37), e.g. "10*Omega1 - omega1".
_TERM = r"(?:\d+\s*\*\s*)?(?:Omega[01]|omega[1-9]\d*)"
_RELATION = re.compile(rf"^\s*[+-]?\s*{_TERM}(?:\s*[+-]\s*{_TERM})*\s*-\s*omega[1-9]\d*\s*$")


@dataclass(frozen=True)
class PaperData:
    """What the paper publishes for one of its examples (a ``[paper]`` table of a design file).

    The main job (``motorlink analyze``) sets these beside its own results; nothing is
    matched by the design's name: a design without a ``[paper]`` table has no paper data.

    Attributes
    ----------
    natural_frequencies : the published natural frequencies [Hz], lowest first (Section 4;
        54 Hz for the 2-links, NOTES.md item 15).
    cases : the resonance cases Section 4 names, each a relation ``"factor - omega_j"`` that
        is nearly zero (Eq. 37), e.g. ``"10*Omega1 - omega1"``, ``"Omega0 - Omega1 - omega1"``.
    """

    natural_frequencies: tuple[float, ...] = ()
    cases: tuple[str, ...] = ()

    def problems(self, prefix: str = "paper") -> list[str]:
        """Problems of the published data (frequencies and cases); empty when valid."""
        p: list[str] = []
        f = self.natural_frequencies
        if not isinstance(f, tuple) or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in f):
            p.append(f"{prefix}.natural_frequencies = {f!r}: must be a list of frequencies, e.g. [\"47 Hz\", \"153 Hz\"]")
        else:
            for i, x in enumerate(f):
                if not (math.isfinite(x) and x > 0):
                    p.append(f"{prefix}.natural_frequencies[{i}] = {x!r}: must be a positive frequency [Hz]")
            if all(math.isfinite(x) and x > 0 for x in f) and any(b < a for a, b in zip(f, f[1:])):
                p.append(f"{prefix}.natural_frequencies = {list(f)!r}: must be in increasing order (mode 1 first)")
        if not isinstance(self.cases, tuple):
            p.append(f"{prefix}.cases = {self.cases!r}: must be a list of relations such as \"10*Omega1 - omega1\"")
            return p
        for i, c in enumerate(self.cases):
            if not isinstance(c, str) or not _RELATION.match(c):
                p.append(f"{prefix}.cases[{i}] = {c!r}: must be a relation \"factor - omega_j\" of Eq. (37) over "
                         "Omega0, Omega1, omega1..omegaN with integer factors, e.g. \"10*Omega1 - omega1\" or "
                         "\"Omega0 - Omega1 - omega1\"")
        if len(set(self.cases)) != len(self.cases):
            p.append(f"{prefix}.cases = {list(self.cases)!r}: a case is listed twice")
        return p

    @property
    def case_names(self) -> tuple[str, ...]:
        """The cases as ``"factor ≈ omega_j"`` (``"10*Omega1 ≈ omega1"``), the names the design's
        multiple-scales analysis gives them."""
        return tuple(re.sub(r"\s*-\s*(omega\d+)\s*$", r" ≈ \1", c.strip()) for c in self.cases)


@dataclass(frozen=True)
class Design:
    """A complete motor–linkage design; validated as a whole on construction.

    ``paper`` holds what the paper publishes for this design (:class:`PaperData`; the
    presets' ``[paper]`` table), None for a design of one's own.

    Raises
    ------
    DesignError
        Listing every problem of every part at once (field, value, allowed range),
        including a linkage that cannot be assembled or whose crank cannot turn.
    """

    name: str
    motor: MotorSpec
    linkage: Linkage
    operating: OperatingPoint = field(default_factory=OperatingPoint)
    mesh: Mesh = field(default_factory=Mesh)
    options: Options = field(default_factory=Options)
    description: str = ""
    paper: PaperData | None = None

    def __post_init__(self) -> None:
        problems = self.problems()
        if problems:
            raise DesignError(problems, hint="fix the fields named above; units may be written, e.g. '210 mm'")
        for message in self.doubts():
            warnings.warn(message, DesignWarning, stacklevel=3)

    def doubts(self) -> list[str]:
        """Values that are possible but probably not meant (warned on construction)."""
        return _plausibility_doubts(self)

    def problems(self) -> list[str]:
        """Every problem of the design (empty when it is valid)."""
        p = (
            self.motor.problems("motor")
            + self.linkage.problems("linkage")
            + self.operating.problems("operating")
            + self.mesh.problems("mesh")
            + self.options.problems("options")
            + (self.paper.problems("paper") if self.paper is not None else [])
        )
        p += _linkage_geometry_problems(self.linkage)
        p += _plausibility_problems(self)
        if not p:
            p += _conditioning_problems(self)
        return p

    @property
    def links(self) -> dict[str, LinkSpec]:
        """The three moving links by name."""
        return {"crank": self.linkage.crank, "coupler": self.linkage.coupler, "rocker": self.linkage.rocker}

    @property
    def magnetic_frequency(self) -> float:
        """Ω0 [rad/s]: the operating point's value, else 2ω0 of the motor (Eq. 24)."""
        if self.operating.magnetic_frequency is not None:
            return self.operating.magnetic_frequency
        return self.motor.magnetic_frequency

    def with_(self, **changes: object) -> "Design":
        """A copy with top-level fields replaced (validated again)."""
        return replace(self, **changes)

    def summary(self) -> str:
        """A short readable description."""
        lk = self.linkage
        lines = [
            f"Design {self.name!r}" + (f": {self.description}" if self.description else ""),
            f"  links  crank {lk.crank.length * 1e3:.1f} mm, coupler {lk.coupler.length * 1e3:.1f} mm, "
            f"rocker {lk.rocker.length * 1e3:.1f} mm, frame {lk.frame_length * 1e3:.1f} mm ({lk.assembly})",
            f"  section {lk.crank.width * 1e3:.1f} x {lk.crank.thickness * 1e3:.1f} mm, "
            f"{lk.crank.bending_side} side in the plane of motion",
            f"  braid  alpha = {math.degrees(lk.crank.material.braid_angle):.1f} deg, "
            f"beta = {math.degrees(lk.crank.material.braid_angle_beta):.1f} deg, "
            f"V_f = {lk.crank.material.fibre_volume_fraction:.2f}, {lk.crank.material.micromechanics}",
            f"  motor  {self.motor.rated_power / 1e3:.2f} kW, p = {self.motor.pole_pairs}, "
            f"f = {self.motor.supply_frequency:.0f} Hz, s = {self.motor.slip:.3f}, "
            f"F1m = {self.motor.stator_mmf:.4g} A, F2m = {self.motor.rotor_mmf:.4g} A, "
            f"phi = {math.degrees(self.motor.current_phase):.2f} deg",
            f"  speeds Omega1 = {self.operating.crank_speed * 30 / math.pi:.1f} rpm "
            f"({self.operating.crank_speed / (2 * math.pi):.3f} Hz), "
            f"Omega0 = {self.magnetic_frequency / (2 * math.pi):.3f} Hz",
            f"  mesh   {self.mesh.crank}-{self.mesh.coupler}-{self.mesh.rocker} elements, "
            f"eccentricity order {self.options.eccentricity_order}",
        ]
        return "\n".join(lines)
