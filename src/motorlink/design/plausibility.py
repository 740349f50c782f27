"""Plausibility and conditioning of a whole design (issue 12 §4): values outside what a
motor-driven linkage can have (a typing or unit mistake), doubtful values (warnings), and a
mass/stiffness spread that the eigen-solver cannot resolve."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .specs import Design

__all__ = ["MAX_EIGENVALUE_SPREAD", "PLAUSIBLE"]


# ------------------------------------------------------------------------- plausibility
PLAUSIBLE: dict[str, tuple[float, float, str]] = {
    # kind: (lowest, highest, SI unit) of a value that a motor-driven linkage can have.  Outside
    # these ranges a value is a typing or unit mistake (a plain number is SI: 210 is 210 m).
    "link_length": (1e-3, 10.0, "m"),
    "section": (1e-4, 0.5, "m"),
    "shaft_length": (1e-3, 2.0, "m"),
    "shaft_diameter": (1e-3, 0.5, "m"),
    "motor_size": (5e-3, 5.0, "m"),
    "crank_speed": (0.0, 10000.0 * math.pi / 30.0, "rad/s"),
    "supply_frequency": (1.0, 1000.0, "Hz"),
}
"""Plausible ranges (SI) checked by :meth:`Design.problems` (issue 12 §4)."""


def _length_text(x: float) -> str:
    if abs(x) >= 1.0:
        return f"{x:.6g} m"
    if abs(x) >= 1e-3:
        return f"{x * 1e3:.6g} mm"
    return f"{x * 1e3:.3g} mm" if abs(x) >= 1e-9 else f"{x:.3g} m"


def _finite(*xs: object) -> bool:
    return all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) and x > 0 for x in xs)


def _length_range(p: list[str], name: str, value: float, kind: str, what: str) -> None:
    lo, hi, _ = PLAUSIBLE[kind]
    if not _finite(value) or lo <= value <= hi:
        return
    msg = (f"{name} = {_length_text(value)}: implausible {what} (plausible {_length_text(lo)} to {_length_text(hi)})")
    if value > hi:
        msg += (f"; a plain number is in metres: if {value:.6g} mm was meant, write \"{value:.6g} mm\"")
    p.append(msg)


# field (below the design) -> (lowest, highest, shown unit, SI per shown unit): values outside are
# typing or unit mistakes (e.g. a modulus in GPa written as a plain number of Pa).
_RANGES: dict[str, tuple[float, float, str, float]] = {
    **{f"fibre.{f}": (0.1e9, 1200e9, "GPa", 1e9) for f in
       ("longitudinal_modulus", "transverse_modulus", "shear_modulus_12", "shear_modulus_23")},
    "fibre.density": (100.0, 25000.0, "kg/m^3", 1.0),
    "matrix.shear_modulus": (1e6, 100e9, "GPa", 1e9),
    "matrix.density": (100.0, 25000.0, "kg/m^3", 1.0),
}
_MOTOR_RANGES: dict[str, tuple[float, float, str, float]] = {
    "shaft.youngs_modulus": (1e9, 1200e9, "GPa", 1e9), "shaft.shear_modulus": (0.4e9, 500e9, "GPa", 1e9),
    "shaft.density": (100.0, 25000.0, "kg/m^3", 1.0),
    "rotor_mass": (1e-3, 1e5, "kg", 1.0), "rotor_inertia": (1e-8, 1e5, "kg*m^2", 1.0),
    "permeability": (1e-7, 1e-4, "H/m", 1.0), "saturation": (0.5, 10.0, "", 1.0),
    "rated_power": (1.0, 1e8, "W", 1.0), "rated_voltage": (1.0, 1e5, "V", 1.0), "rated_current": (1e-3, 1e5, "A", 1.0),
    "stator_mmf": (0.0, 1e7, "A", 1.0), "rotor_mmf": (0.0, 1e7, "A", 1.0),
}


def _get(obj: object, dotted: str) -> object:
    for part in dotted.split("."):
        obj = getattr(obj, part, None)
    return obj


def _range_problems(p: list[str], obj: object, prefix: str, ranges: dict) -> None:
    for path, (lo, hi, unit, scale) in ranges.items():
        v = _get(obj, path)
        if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v >= 0 \
                and not lo <= v <= hi:
            shown = f"{v / scale:.6g} {unit}".strip()
            p.append(f"{prefix}.{path} = {shown}: implausible (plausible {lo / scale:.6g} to {hi / scale:.6g} {unit}); "
                     "a plain number is SI" + (f" (Pa: write e.g. \"{v:.6g} {unit}\" if {unit} was meant)"
                                               if unit == "GPa" and v < lo else ""))


def _plausibility_problems(d: "Design") -> list[str]:
    """Values no motor-driven linkage has: unit mistakes (issue 12 §4), named in readable units."""
    p: list[str] = []
    try:
        lk, m, op = d.linkage, d.motor, d.operating
        links = {"crank": lk.crank, "coupler": lk.coupler, "rocker": lk.rocker}
    except AttributeError:
        return p
    seen: set[int] = set()
    for name, link in links.items():
        if id(link.material) not in seen:  # a material shared by links is reported once
            seen.add(id(link.material))
            _range_problems(p, link.material, f"linkage.{name}.material", _RANGES)
    _range_problems(p, m, "motor", _MOTOR_RANGES)
    cs = op.crank_speed
    if _finite(cs) and cs < 1e-3 * math.pi / 30:
        p.append(f"operating.crank_speed = {cs * 30 / math.pi:.3g} rpm: implausible (plausible from 0.001 rpm)")
    k = lk.crank_root_stiffness
    if lk.crank_root == "spring" and _finite(k) and not 1e-3 <= k <= 1e12:
        p.append(f"linkage.crank_root_stiffness = {k:.6g} N*m/rad: implausible (plausible 0.001 to 1e12 N*m/rad, "
                 "or inf for a rigid root)")
    if _finite(lk.pin_mass) and lk.pin_mass > 1e3:
        p.append(f"linkage.pin_mass = {lk.pin_mass:.6g} kg: implausible (plausible up to 1000 kg)")
    for name, link in links.items():
        _length_range(p, f"linkage.{name}.length", link.length, "link_length", "link length")
        for f in ("width", "thickness"):
            _length_range(p, f"linkage.{name}.{f}", getattr(link, f), "section", f"section {f}")
    _length_range(p, "linkage.frame_length", lk.frame_length, "link_length", "frame length")
    for f in ("l11", "l12", "l13"):
        _length_range(p, f"motor.shaft.{f}", getattr(m.shaft, f), "shaft_length", "shaft length")
    _length_range(p, "motor.shaft.diameter", m.shaft.diameter, "shaft_diameter", "shaft diameter")
    for f in ("core_length", "stator_inner_diameter"):
        _length_range(p, f"motor.{f}", getattr(m, f), "motor_size", f"motor {f.replace('_', ' ')}")
    if _finite(m.air_gap, m.stator_inner_diameter) and m.air_gap >= m.stator_inner_radius:
        p.append(f"motor.air_gap = {_length_text(m.air_gap)}: not smaller than the stator inner radius "
                 f"D1/2 = {_length_text(m.stator_inner_radius)} (the rotor would have no radius)")
    lo, hi, _ = PLAUSIBLE["supply_frequency"]
    if _finite(m.supply_frequency) and not lo <= m.supply_frequency <= hi:
        p.append(f"motor.supply_frequency = {m.supply_frequency:.6g} Hz: implausible (plausible {lo:g} to {hi:g} Hz)")
    hi = PLAUSIBLE["crank_speed"][1]
    if _finite(op.crank_speed) and op.crank_speed > hi:
        p.append(f"operating.crank_speed = {op.crank_speed * 30 / math.pi:.6g} rpm ({op.crank_speed:.6g} rad/s): "
                 f"implausible for a four-bar crank (plausible up to {hi * 30 / math.pi:.6g} rpm); a plain number "
                 "is rad/s, write e.g. \"288 rpm\"")
    if op.magnetic_frequency is not None and _finite(op.magnetic_frequency) and op.magnetic_frequency > 4 * math.pi * 1000.0:
        p.append(f"operating.magnetic_frequency = {op.magnetic_frequency / (2 * math.pi):.6g} Hz: implausible "
                 "(Omega0 = 2 omega0 is at most 2 x 1000 Hz); a plain number is rad/s, write e.g. \"50 Hz\"")
    if _finite(m.rated_speed, m.supply_frequency) and isinstance(m.pole_pairs, int) and m.pole_pairs >= 1:
        sync = m.synchronous_speed
        if m.rated_speed > sync * (1 + 1e-12):
            p.append(f"motor.rated_speed = {m.rated_speed * 30 / math.pi:.6g} rpm: above the synchronous speed "
                     f"60 f/p = {sync * 30 / math.pi:.6g} rpm (f = {m.supply_frequency:.6g} Hz, p = {m.pole_pairs}); "
                     "an induction motor runs below it (a plain number is rad/s, write e.g. \"1440 rpm\")")
    if _finite(m.rated_power, m.rated_voltage, m.rated_current):
        apparent = math.sqrt(3.0) * m.rated_voltage * m.rated_current
        if m.rated_power > apparent:
            p.append(f"motor.rated_current = {m.rated_current:.6g} A with motor.rated_power = {m.rated_power:.6g} W "
                     f"and motor.rated_voltage = {m.rated_voltage:.6g} V (line-to-line): implies a power factor "
                     f"P_N/(sqrt3 V I) = {m.rated_power / apparent:.4g} > 1 even at 100 % efficiency; the line "
                     f"current must exceed {m.rated_power / (math.sqrt(3.0) * m.rated_voltage):.4g} A")
    return p


def _plausibility_doubts(d: "Design") -> list[str]:
    """Possible but probably unmeant values (warnings)."""
    out: list[str] = []
    m, op = d.motor, d.operating
    sync = m.synchronous_speed
    if op.crank_speed > sync:
        out.append(f"operating.crank_speed = {op.crank_speed * 30 / math.pi:.6g} rpm is above the motor's synchronous "
                   f"speed {sync * 30 / math.pi:.6g} rpm: the crank would need a step-up gear; a plain number is "
                   f"rad/s (if {op.crank_speed:.6g} rpm was meant, write \"{op.crank_speed:.6g} rpm\")")
    if m.air_gap > 0.1 * m.stator_inner_radius:
        out.append(f"motor.air_gap = {_length_text(m.air_gap)} is more than a tenth of the stator inner radius "
                   f"{_length_text(m.stator_inner_radius)} (small induction motors have 0.2-1 mm)")
    return out


# ------------------------------------------------------------------------- conditioning
MAX_EIGENVALUE_SPREAD = 1e14
"""Largest ratio of the highest to the lowest eigenvalue scale (ω²) of the parts of a design.

The generalized eigenproblem is solved in double precision: its eigenvalues carry an
absolute round-off of about ε·λ_max (ε = 2.2e-16), so a spread above 1e14 leaves the lowest
eigenvalue with more than 2 % relative error (1 % in frequency), and far above it with none at
all (the "negative eigenvalue" or "did not converge" failures of issue 12 §5, seen at 1e21 and
more).  The paper's design has 6e6; a 1 mm shaft segment 2.5e13.  The scales are those
of the parts alone (order of magnitude, from the design's numbers):

* a link, lowest: the first cantilever mode 12.36 EI/(ρA L⁴); highest: its stiffest element,
  axial 12 E/(ρ ℓe²) or bending 720 EI/(ρA ℓe⁴) with ℓe = L / elements;
* a shaft segment l: bending 720 E I1/(ρ A1 l⁴), torsion 12 G/(ρ l²); the rotor between the
  bearings, 3 E I1 (l11 + l12)/(l11² l12² m10) (a point mass on a simply supported beam);
with E the rule-of-mixtures axial modulus of the braided link (an upper bound, within a
factor of 3 of the braided value at the paper's angles).
"""


def _part_scales(d: "Design") -> list[tuple[float, str, str]]:
    """(ω² scale [1/s²], field that sets it, what) of each part of the design."""
    out: list[tuple[float, str, str]] = []
    lk, m = d.linkage, d.motor
    for name in ("crank", "coupler", "rocker"):
        link = getattr(lk, name)
        mat = link.material
        vf = mat.fibre_volume_fraction
        E = vf * mat.fibre.longitudinal_modulus + (1 - vf) * mat.matrix.youngs_modulus
        rho = mat.density
        EI_rhoA = E * link.second_moment / (rho * link.area)
        le = link.length / getattr(d.mesh, name)
        side = "thickness" if link.bending_side == "thickness" else "width"
        out.append((12.36 * EI_rhoA / link.length**4, f"links.{name}.{side}",
                    f"the {name}'s first bending mode ({side} {_length_text(getattr(link, side))}, length "
                    f"{_length_text(link.length)})"))
        out.append((12 * E / (rho * le**2), f"links.{name}.length",
                    f"the {name}'s axial element stiffness (element length {_length_text(le)})"))
        out.append((720 * EI_rhoA / le**4, f"links.{name}.{side}",
                    f"the {name}'s element bending ({side} {_length_text(getattr(link, side))}, element "
                    f"{_length_text(le)})"))
    sh = m.shaft
    EI_rhoA = sh.youngs_modulus * sh.second_moment / (sh.density * sh.area)
    for f in ("l11", "l12", "l13"):
        l = getattr(sh, f)
        out.append((720 * EI_rhoA / l**4, f"motor.shaft.{f}",
                    f"the shaft segment {f} = {_length_text(l)} in bending (diameter {_length_text(sh.diameter)})"))
        out.append((12 * sh.shear_modulus / (sh.density * l**2), f"motor.shaft.{f}",
                    f"the shaft segment {f} = {_length_text(l)} in torsion"))
    k_rotor = 3 * sh.youngs_modulus * sh.second_moment * (sh.l11 + sh.l12) / (sh.l11**2 * sh.l12**2)  # between bearings
    out.append((k_rotor / m.rotor_mass, "motor.shaft.diameter",
                f"the rotor ({m.rotor_mass:.4g} kg) on the shaft (diameter {_length_text(sh.diameter)}, length "
                f"{_length_text(sh.length)})"))
    return out


def _conditioning_problems(d: "Design") -> list[str]:
    """Refuse a design whose parts differ so much in stiffness that double precision cannot
    resolve its lowest modes, naming the fields (issue 12 §5)."""
    try:
        scales = [x for x in _part_scales(d) if math.isfinite(x[0]) and x[0] > 0]
    except (AttributeError, ArithmeticError, TypeError, ZeroDivisionError):
        return []
    if len(scales) < 2:
        return []
    lo, hi = min(scales), max(scales)
    spread = hi[0] / lo[0]
    if spread <= MAX_EIGENVALUE_SPREAD:
        return []
    return [f"{hi[1]}, {lo[1]}: {hi[2]} and {lo[2]} differ by {spread:.2g} in stiffness over mass (ω², "
            f"about {math.sqrt(hi[0]) / (2 * math.pi):.3g} Hz against {math.sqrt(lo[0]) / (2 * math.pi):.3g} Hz); "
            f"above {MAX_EIGENVALUE_SPREAD:.0e} double precision cannot resolve the lowest modes (eigenvalue "
            f"round-off ε·λ_max = {2.2e-16 * spread:.2g} of the lowest): make the parts less disparate"]
