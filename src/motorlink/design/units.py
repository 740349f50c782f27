"""Quantities written by a user, converted to SI with pint (and written back).

A design file may give any quantity either as a plain number, taken as SI (metres,
pascals, kilograms, radians, rad/s, hertz, A-turns, ...), or as a string with a unit:
``"210 mm"``, ``"1.26 GPa"``, ``"288 rpm"``, ``"30 deg"``, ``"1.76 g/cm^3"``,
``"0.021 kg*m^2"``, ``"4*pi*1e-7 H/m"``.  Each design field names the *dimension* it
expects (a key of :data:`DIMENSIONS`); a string of the wrong kind of unit, an unknown
unit or an unparsable string is reported as a problem naming the field, the value and
the expected kind of unit.

Rotation: one revolution is 2π rad.  A speed written in hertz (``"4.8 Hz"``, the
paper's Ω1 = 288 rpm = 4.8 Hz, Section 4) is a *rotation frequency* and becomes
2π·4.8 rad/s; conversely a ``frequency`` field (e.g. the supply frequency f) written in
rpm or rad/s is divided by 2π.

Hands SI floats to :mod:`motorlink.design.io`, which builds the
:mod:`motorlink.design.specs` dataclasses.
"""
from __future__ import annotations

import math
import re
import tokenize
from dataclasses import dataclass
from functools import lru_cache

from ..errors import UnitError
from . import unit_memo

__all__ = [
    "DIMENSIONS",
    "Dimension",
    "to_si",
    "format_quantity",
    "unit_registry",
    "MAX_QUANTITY_LENGTH",
    "MAX_UNIT_EXPONENT",
]


@dataclass(frozen=True)
class Dimension:
    """One kind of quantity.

    Attributes
    ----------
    name : key in :data:`DIMENSIONS`.
    description : words used in messages ("a length").
    si_unit : pint unit string of the SI value returned by :func:`to_si`.
    example : an example written in the message ("210 mm").
    radian_power : power of the radian in the SI unit (1 for angles and angular speeds,
        -1 for N*m/rad, 0 otherwise).  pint treats the radian as dimensionless, so only
        two conversions between cycles and radians are made explicitly: hertz given for an
        angular speed (×2π) and rpm or rad/s given for a frequency (÷2π).
    """

    name: str
    description: str
    si_unit: str
    example: str
    radian_power: int = 0


DIMENSIONS: dict[str, Dimension] = {
    d.name: d
    for d in (
        Dimension("length", "a length", "m", "210 mm"),
        Dimension("area", "an area", "m^2", "100 mm^2"),
        Dimension("pressure", "a pressure or elastic modulus", "Pa", "1.26 GPa"),
        Dimension("density", "a density", "kg/m^3", "1.76 g/cm^3"),
        Dimension("mass", "a mass", "kg", "2.93 kg"),
        Dimension("inertia", "a moment of inertia", "kg*m^2", "0.021 kg*m^2"),
        Dimension("angle", "an angle", "rad", "30 deg", radian_power=1),
        Dimension("angular_speed", "an angular speed", "rad/s", "288 rpm", radian_power=1),
        Dimension("frequency", "a frequency", "Hz", "50 Hz"),
        Dimension("time", "a time", "s", "0.1 s"),
        Dimension("permeability", "a magnetic permeability", "H/m", "4*pi*1e-7 H/m"),
        Dimension("flux_density", "a magnetic flux density", "T", "0.7 T"),
        Dimension("mmf", "a magnetomotive force (A-turns)", "A", "997 A"),
        Dimension("power", "a power", "W", "0.75 kW"),
        Dimension("voltage", "a voltage", "V", "380 V"),
        Dimension("current", "a current", "A", "2.01 A"),
        Dimension("torque", "a torque", "N*m", "5 N*m"),
        Dimension("force", "a force", "N", "10 N"),
        Dimension("dimensionless", "a dimensionless number", "dimensionless", "0.6"),
        Dimension("stiffness_rotational", "a rotational stiffness", "N*m/rad", "1e4 N*m/rad", radian_power=-1),
        Dimension("stiffness", "a stiffness", "N/m", "1e6 N/m"),
        Dimension("mass_length", "a mass moment (unbalance m_u r_u)", "kg*m", "1e-4 kg*m"),
    )
}

# Unit in which format_quantity writes each dimension (with an optional automatic prefix).
_DISPLAY: dict[str, tuple[tuple[float, str], ...]] = {
    # (threshold in SI, unit): the first whose threshold <= |value| is used.
    "length": ((10.0, "m"), (0.0, "mm")),
    "area": ((0.0, "mm^2"),),
    "pressure": ((1e8, "GPa"), (1e5, "MPa"), (0.0, "Pa")),
    "density": ((0.0, "g/cm^3"),),
    "mass": ((0.0, "kg"),),
    "inertia": ((0.0, "kg*m^2"),),
    "angle": ((0.0, "deg"),),
    "angular_speed": ((0.0, "rpm"),),
    "frequency": ((0.0, "Hz"),),
    "time": ((0.0, "s"),),
    "permeability": ((0.0, "H/m"),),
    "flux_density": ((0.0, "T"),),
    "mmf": ((0.0, "A"),),
    "power": ((100.0, "kW"), (0.0, "W")),
    "voltage": ((0.0, "V"),),
    "current": ((0.0, "A"),),
    "torque": ((0.0, "N*m"),),
    "force": ((0.0, "N"),),
    "stiffness_rotational": ((0.0, "N*m/rad"),),
    "stiffness": ((0.0, "N/m"),),
    "mass_length": ((0.0, "kg*m"),),
}

_TURNS = re.compile(r"\bA(?:[\s*·\-]*turns?|t)\b")

# Bounds on a unit string before it reaches pint (issue 12 §1, §4): pint evaluates
# ``10**10**10`` exactly and hangs, and reads a bare unit ``"mm"`` as 1 mm.
MAX_QUANTITY_LENGTH = 80
"""Longest unit string accepted (characters); ``"4*pi*1e-7 H/m"`` has 13."""
MAX_UNIT_EXPONENT = 4
"""Largest |exponent| of a unit power (``m^4`` of a second moment is the highest needed)."""
_ALLOWED = re.compile(r"^[\w\s.*/^()+\-%°·µμΩ]*$")
_NUMBER_FIRST = re.compile(r"^[-+]?(?:\d|\.\d)")
_POWER = re.compile(r"(\*\*|\^)\s*(\(?\s*[-+]?\s*)?([^\s*/^()]*)(\s*\)?)")
_INT = re.compile(r"^\d+$")


def _text_problem(text: str) -> str | None:
    """Why ``text`` may not be handed to pint, or None (a bounded, number-first string)."""
    if len(text) > MAX_QUANTITY_LENGTH:
        return f"longer than {MAX_QUANTITY_LENGTH} characters ({len(text)})"
    if not _ALLOWED.match(text):
        bad = next(c for c in text if not _ALLOWED.match(c))
        return f"character {bad!r} at position {text.index(bad)} is not allowed in a quantity"
    if not _NUMBER_FIRST.match(text):
        return "no number: a quantity starts with its magnitude (a bare unit is not read as 1 of it)"
    for m in _POWER.finditer(text):
        exponent = m.group(3)
        if not _INT.match(exponent) or int(exponent) > MAX_UNIT_EXPONENT:
            return (f"exponent {text[m.start():m.end()].strip()!r} at position {m.start()}: powers must be "
                    f"integers of at most {MAX_UNIT_EXPONENT} in magnitude (e.g. mm^2, m**4, s^-1)")
        rest = text[m.end():].lstrip()
        if rest.startswith(("**", "^")):
            return f"chained exponent at position {m.end()}: not allowed"
    return None


@lru_cache(maxsize=1)
def unit_registry():
    """The shared pint ``UnitRegistry`` (created on first use)."""
    import pint  # heavy (~0.2 s): loaded on the first unit conversion, not with motorlink


    return pint.UnitRegistry(autoconvert_offset_to_baseunit=True)


@lru_cache(maxsize=1)
def unit_parse_errors() -> tuple[type[Exception], ...]:
    """What pint raises on text it cannot read as a quantity.

    Found by feeding it 30,000 random strings: its own ``PintError`` family (undefined unit,
    definition syntax, dimensionality, offset units), ``tokenize.TokenError`` (unbalanced
    brackets), ``AssertionError`` (a lone operator or quote), ``ZeroDivisionError`` (``1/0``);
    ``ValueError`` and ``TypeError`` for the builtin failures beneath those.
    """
    import pint  # loaded with the registry (see unit_registry)

    return (pint.errors.PintError, tokenize.TokenError, AssertionError, ArithmeticError, ValueError, TypeError)


def _expected(dim: Dimension) -> str:
    if dim.name == "dimensionless":
        return f'expected {dim.description} (e.g. {dim.example} or "60 %")'
    return f'expected {dim.description} (e.g. "{dim.example}", or a plain number in {dim.si_unit})'


def _snap(x: float) -> float:
    """Remove noise from a conversion factor: 999.9999999999999 -> 1000.0.

    Only a factor within 1 ulp of a short decimal (at most 8 significant digits, such as
    1000, 1e-9 or 0.0254) is snapped; π/180 and 2π/60 are kept as they are.
    """
    if x == 0.0 or not math.isfinite(x):
        return x
    snapped = float(f"{x:.8g}")
    return snapped if abs(snapped - x) <= math.ulp(x) else x


def _radian_power(quantity) -> int:
    root = quantity.to_root_units()
    return int(round(dict(root.unit_items()).get("radian", 0)))


def _has_hertz(quantity) -> bool:
    return any(name.endswith("hertz") for name, _ in quantity.unit_items())


def to_si(value: object, dimension: str, field: str) -> float:
    """A user-written quantity as an SI float.

    Parameters
    ----------
    value : int, float or str
        A number (taken as SI: radians for angles, rad/s for angular speeds) or a string
        with a unit, e.g. ``"210 mm"``, ``"288 rpm"``, ``"4.8 Hz"`` (a rotation frequency:
        2π·4.8 rad/s for an angular speed), ``"30 deg"``, ``"4*pi*1e-7 H/m"``.
    dimension : str
        A key of :data:`DIMENSIONS` (``"length"``, ``"angle"``, ``"angular_speed"`` ...).
    field : str
        The field's dotted name, used in messages (``"links.crank.length"``).

    Returns
    -------
    float
        The value in the SI unit of ``DIMENSIONS[dimension].si_unit``.

    Raises
    ------
    UnitError
        Wrong dimension, unknown unit, unparsable string or wrong type; the message names
        the field, the value and the expected kind of unit.

    Examples
    --------
    >>> round(to_si("288 rpm", "angular_speed", "operating.crank_speed"), 4)
    30.1593
    >>> to_si("210 mm", "length", "links.crank.length")
    0.21
    """
    if dimension not in DIMENSIONS:
        raise ValueError(f"unknown dimension {dimension!r}; known: {sorted(DIMENSIONS)}")
    dim = DIMENSIONS[dimension]
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise UnitError(f"{field} = {value!r}: {_expected(dim)}, got type {type(value).__name__}")
    if isinstance(value, (int, float)):
        return float(value)
    result = _text_to_si(value, dimension)
    if isinstance(result, _Refusal):
        raise UnitError(f"{field} = {value!r}: {result}")
    return result


class _Refusal(str):
    """Why a quantity string was refused (the message after ``field = value:``)."""


@lru_cache(maxsize=4096)
def _text_to_si(value: str, dimension: str) -> "float | _Refusal":
    """:func:`to_si` of a string (cached: pint takes milliseconds per string, a design has ~50;
    a conversion that succeeded is also kept on disk by :mod:`.unit_memo`, so that a later
    process reading the same strings does not import pint)."""
    remembered = unit_memo.lookup(value, dimension)
    if remembered is not None:
        return remembered
    result = _convert_text(value, dimension)
    if not isinstance(result, _Refusal):
        unit_memo.remember(value, dimension, result)
    return result


def _convert_text(value: str, dimension: str) -> "float | _Refusal":
    """The conversion of :func:`_text_to_si` by pint (bounds checked first)."""
    dim = DIMENSIONS[dimension]
    text = value.strip()
    if not text:
        return _Refusal(f"{_expected(dim)}, got an empty string")
    problem = _text_problem(text)
    if problem:
        return _Refusal(f"{problem}; {_expected(dim)}")
    if dimension == "mmf":
        text = _TURNS.sub("A", text)  # "997 A-turns", "997 A*turn", "997 At" -> "997 A"
    ureg = unit_registry()
    try:
        q = ureg.Quantity(text)
    except unit_parse_errors() as exc:
        reason = f"unknown unit ({exc})" if type(exc).__name__ == "UndefinedUnitError" else "cannot be parsed"
        return _Refusal(f"{reason}; {_expected(dim)}")
    if not hasattr(q, "to"):  # a bare number written as a string: SI
        q = ureg.Quantity(float(q), "dimensionless")
    if not isinstance(q.magnitude, (int, float)):
        return _Refusal(f"not a single number; {_expected(dim)}")
    if not dict(q.unit_items()):
        return float(q.magnitude)  # "0.6", "1e-3": SI as for a plain number
    target = ureg.Unit(dim.si_unit)
    if q.dimensionality != (1 * target).dimensionality:
        return _Refusal(f"{_expected(dim)}; {q.units:~} is not {dim.description}")
    written_rad = _radian_power(q)
    if dimension == "dimensionless" and written_rad != 0:
        return _Refusal(f"{_expected(dim)}; an angle unit is not allowed here")
    if dimension == "angle" and written_rad != 1:
        return _Refusal(f"{_expected(dim)}; {q.units:~} is not an angle unit")
    factor = _snap(float(ureg.Quantity(1.0, q.units).to(target).magnitude))  # g/cm^3 -> 1000, not 999.99..
    si = float(q.magnitude) * factor
    # pint treats the radian as dimensionless: a rotation frequency (Hz) given for an angular
    # speed is one revolution (2π rad) per cycle; an angular speed (rpm, rad/s) given for a
    # frequency is divided by 2π.
    if dimension == "angular_speed" and written_rad == 0 and _has_hertz(q):
        si *= 2.0 * math.pi
    elif dimension == "frequency" and written_rad == 1:
        si /= 2.0 * math.pi
    if not math.isfinite(si):
        return _Refusal("not a finite number")
    return si


def _display_unit(value_si: float, dimension: str) -> str | None:
    for threshold, unit in _DISPLAY.get(dimension, ()):
        if abs(value_si) >= threshold:
            return unit
    return None


def format_quantity(value_si: float, dimension: str) -> str | float:
    """Write an SI value as a readable unit string that :func:`to_si` reads back exactly.

    ``format_quantity(0.21, "length") == "210 mm"``, ``format_quantity(1.26e9,
    "pressure") == "1.26 GPa"``, ``format_quantity(30.159289474462014,
    "angular_speed") == "288 rpm"``, ``format_quantity(math.radians(30), "angle") ==
    "30 deg"``.  Dimensionless and non-finite values come back as plain floats.  The
    shortest magnitude whose conversion gives back the very same float is written; when
    no such magnitude exists in the display unit, the SI unit is used.
    """
    if dimension not in DIMENSIONS:
        raise ValueError(f"unknown dimension {dimension!r}; known: {sorted(DIMENSIONS)}")
    value_si = float(value_si)
    unit = _display_unit(value_si, dimension)
    if unit is None or not math.isfinite(value_si):
        return value_si
    if dimension == "permeability" and value_si == 4e-7 * math.pi:
        return "4*pi*1e-7 H/m"
    probe = to_si(f"1 {unit}", dimension, "format_quantity")
    m = value_si / probe
    for candidate in _candidates(m):
        text = f"{candidate} {unit}"
        if to_si(text, dimension, "format_quantity") == value_si:
            return text
    si_text = f"{value_si!r} {DIMENSIONS[dimension].si_unit}"
    if to_si(si_text, dimension, "format_quantity") == value_si:
        return si_text
    return value_si


def _short(x: float) -> str:
    s = repr(x)
    if s.endswith(".0"):
        s = s[:-2]
    return s


def _candidates(m: float):
    """Magnitudes near ``m``: short roundings first, then neighbouring floats."""
    seen = set()
    for digits in range(1, 18):
        c = float(f"{m:.{digits}g}")
        s = _short(c)
        if s not in seen:
            seen.add(s)
            if math.isclose(c, m, rel_tol=1e-12, abs_tol=0.0) or digits >= 16:
                yield s
    x = m
    for _ in range(4):
        x = math.nextafter(x, math.inf)
        yield _short(x)
    x = m
    for _ in range(4):
        x = math.nextafter(x, -math.inf)
        yield _short(x)
