"""Designs as TOML files: load (with units and complete validation) and save.

Layout of a design file (every quantity may carry a unit, e.g. ``"210 mm"``)::

    name = "paper-1links"
    description = "..."
    [motor]            # MotorSpec fields (Section 4 (1), Eq. 4, 21-26)
    [motor.shaft]      # ShaftSpec
    [material]         # default BraidedComposite of every link (Section 4 (3))
    [material.fibre]   # Fibre
    [material.matrix]  # Matrix
    [links.crank]      # LinkSpec: length, width, thickness, bending_side (Section 4 (2))
    [links.crank.material]   # optional partial override of [material]
    [links.coupler] / [links.rocker]
    [linkage]          # frame_length, assembly, crank_root, crank_root_stiffness, rocker_root, pin_mass
    [operating]        # crank_speed, magnetic_frequency (optional)
    [mesh]             # crank, coupler, rocker
    [options]          # eccentricity_order, damping_kind, damping_ratio, fourier_terms, include_motor, rocker_root_curvature
    [paper]            # optional: natural_frequencies, cases the paper publishes for this design (PaperData)

:func:`design_from_dict` reports *every* problem at once in one
:class:`~motorlink.errors.DesignError` (``.problems``): unknown keys (with a "did you
mean" suggestion), wrong units, wrong types, missing required fields, and everything
:meth:`Design.problems <motorlink.design.specs.Design.problems>` finds, named by their
path in the file.  Hands a validated :class:`~motorlink.design.specs.Design` to the
rest of motorlink.
"""
from __future__ import annotations

import difflib
import json
import math
import re
import tomllib
import warnings
from dataclasses import fields
from pathlib import Path
from typing import Any, Mapping

from ..errors import DesignError
from ..files import write_new_file
from .specs import (
    BraidedComposite,
    Design,
    DesignWarning,
    Fibre,
    Linkage,
    LinkSpec,
    Matrix,
    Mesh,
    MotorSpec,
    OperatingPoint,
    Options,
    PaperData,
    ShaftSpec,
    EccentricitySpec,
)
from .units import DIMENSIONS, format_quantity, to_si

__all__ = ["design_from_dict", "design_to_dict", "load_design", "save_design", "dumps_design", "dumps_toml", "SCHEMA"]

_HINT = "fix the fields named above; units may be written, e.g. '210 mm', '288 rpm', '30 deg'"

# Field kinds: a dimension name (a quantity), or "int", "str", "bool", "fractions" (4 numbers),
# "frequencies" (a list of frequencies), "strings" (a list of strings), or a nested table given as a dict.
FIBRE = {
    "name": "str",
    "longitudinal_modulus": "pressure",
    "transverse_modulus": "pressure",
    "shear_modulus_12": "pressure",
    "shear_modulus_23": "pressure",
    "poisson_12": "dimensionless",
    "density": "density",
}
MATRIX = {"name": "str", "shear_modulus": "pressure", "poisson": "dimensionless", "density": "density"}
MATERIAL = {
    "fibre": FIBRE,
    "matrix": MATRIX,
    "fibre_volume_fraction": "dimensionless",
    "braid_angle": "angle",
    "braid_angle_beta": "angle",
    "micromechanics": "str",
    "axial_modulus_rule": "str",
    "yarn_fractions": "fractions",
}
SHAFT = {
    "l11": "length",
    "l12": "length",
    "l13": "length",
    "diameter": "length",
    "youngs_modulus": "pressure",
    "shear_modulus": "pressure",
    "density": "density",
    "model": "str",
    "bearing_stiffness": "stiffness",
    "rotor_diametral_inertia": "inertia",
}
ECCENTRICITY = {"static": "length", "static_angle": "angle", "dynamic": "length", "dynamic_angle": "angle"}
MOTOR = {
    "core_length": "length",
    "stator_inner_diameter": "length",
    "air_gap": "length",
    "permeability": "permeability",
    "saturation": "dimensionless",
    "pole_pairs": "int",
    "rotor_mass": "mass",
    "rotor_inertia": "inertia",
    "supply_frequency": "frequency",
    "slip": "dimensionless",
    "stator_mmf": "mmf",
    "rotor_mmf": "mmf",
    "current_phase": "angle",
    "mmf_pole_pairs": "int",
    "shaft": SHAFT,
    "rated_power": "power",
    "rated_speed": "angular_speed",
    "rated_voltage": "voltage",
    "rated_current": "current",
    "breakdown_torque_ratio": "dimensionless",
    "eccentricity": ECCENTRICITY,
    "unbalance": "mass_length",
}
LINK = {"length": "length", "width": "length", "thickness": "length", "bending_side": "str", "material": MATERIAL}
LINKS = {"crank": LINK, "coupler": LINK, "rocker": LINK}
LINKAGE = {
    "frame_length": "length",
    "assembly": "str",
    "crank_root": "str",
    "crank_root_stiffness": "stiffness_rotational",
    "rocker_root": "str",
    "pin_mass": "mass",
}
OPERATING = {"crank_speed": "angular_speed", "magnetic_frequency": "angular_speed"}
MESH = {"crank": "int", "coupler": "int", "rocker": "int"}
OPTIONS = {
    "eccentricity_order": "int",
    "damping_kind": "str",
    "damping_ratio": "dimensionless",
    "fourier_terms": "int",
    "include_motor": "bool",
    "rocker_root_curvature": "str",
}
PAPER = {"natural_frequencies": "frequencies", "cases": "strings"}
SCHEMA: dict[str, Any] = {
    "name": "str",
    "description": "str",
    "motor": MOTOR,
    "material": MATERIAL,
    "links": LINKS,
    "linkage": LINKAGE,
    "operating": OPERATING,
    "mesh": MESH,
    "options": OPTIONS,
    "paper": PAPER,
}
_REQUIRED = {"links.crank.length", "links.coupler.length", "links.rocker.length", "linkage.frame_length"}
_REQUIRED_TABLES = {"links", "links.crank", "links.coupler", "links.rocker", "linkage"}


# ----------------------------------------------------------------------------------- reading
class _Collector:
    def __init__(self) -> None:
        self.problems: list[str] = []
        self.bad: set[str] = set()  # paths whose given value could not be used

    def add(self, path: str, message: str) -> None:
        self.bad.add(path)
        self.problems.append(message)

    def is_bad(self, path: str) -> bool:
        """Whether ``path`` or a table above it could not be used."""
        parts = path.split(".")
        return any(".".join(parts[:i]) in self.bad for i in range(1, len(parts) + 1))


def _convert(kind: str, value: Any, path: str, col: _Collector) -> Any:
    try:
        if kind == "int":
            if isinstance(value, bool) or not isinstance(value, int):
                raise DesignError(f"{path} = {value!r}: must be an integer, got type {type(value).__name__}")
            return value
        if kind == "str":
            if not isinstance(value, str):
                raise DesignError(f"{path} = {value!r}: must be a string, got type {type(value).__name__}")
            return value
        if kind == "bool":
            if not isinstance(value, bool):
                raise DesignError(f"{path} = {value!r}: must be true or false, got type {type(value).__name__}")
            return value
        if kind == "fractions":
            if not isinstance(value, (list, tuple)):
                raise DesignError(f"{path} = {value!r}: must be a list of four numbers, got type {type(value).__name__}")
            return tuple(to_si(v, "dimensionless", f"{path}[{i}]") for i, v in enumerate(value))
        if kind in ("frequencies", "strings"):
            if not isinstance(value, (list, tuple)):
                raise DesignError(f"{path} = {value!r}: must be a list, got type {type(value).__name__}")
            if kind == "strings":
                bad = [i for i, v in enumerate(value) if not isinstance(v, str)]
                if bad:
                    raise DesignError(f"{path}[{bad[0]}] = {value[bad[0]]!r}: must be a string")
                return tuple(value)
            return tuple(to_si(v, "frequency", f"{path}[{i}]") for i, v in enumerate(value))
        return to_si(value, kind, path)
    except DesignError as exc:  # UnitError is a DesignError
        col.add(path, exc.problems[0])
        return _MISSING


_MISSING = object()


def _parse_table(data: Any, schema: Mapping[str, Any], path: str, col: _Collector) -> dict[str, Any]:
    """Convert one table; returns {field: SI value or nested dict} for the usable keys."""
    out: dict[str, Any] = {}
    if not isinstance(data, Mapping):
        shown = path or "design"
        col.add(path, f"{shown} = {data!r}: must be a table [{shown}], got type {type(data).__name__}")
        return out
    for key, value in data.items():
        sub = f"{path}.{key}" if path else str(key)
        if key not in schema:
            close = difflib.get_close_matches(str(key), list(schema), n=1, cutoff=0.6)
            hint = f'; did you mean "{close[0]}"?' if close else f"; allowed keys: {', '.join(schema)}"
            col.add(sub, f"{sub}: unknown key{hint}")
            continue
        kind = schema[key]
        if isinstance(kind, dict):
            out[key] = _parse_table(value, kind, sub, col)
        else:
            v = _convert(kind, value, sub, col)
            if v is not _MISSING:
                out[key] = v
    return out


def _require(table: dict[str, Any], key: str, path: str, col: _Collector, placeholder: Any) -> None:
    if key not in table:
        full = f"{path}.{key}"
        if col.is_bad(full):
            col.bad.add(full)
        else:
            kind = _kind_at(full)
            example = DIMENSIONS[kind].example if kind in DIMENSIONS else ""
            col.add(full, f"{full}: missing (required" + (f'; e.g. {key} = "{example}"' if example else "") + ")")
        table[key] = placeholder


def _kind_at(path: str) -> Any:
    node: Any = SCHEMA
    for part in path.split("."):
        node = node[part]
    return node


def _flat_keys(table: Mapping[str, Any], prefix: str = "") -> set[str]:
    keys: set[str] = set()
    for k, v in table.items():
        keys.add(prefix + k)
        if isinstance(v, Mapping):
            keys |= _flat_keys(v, prefix + k + ".")
    return keys


def _material(default: dict[str, Any], override: dict[str, Any]) -> BraidedComposite:
    fibre = Fibre(**{**default.get("fibre", {}), **override.get("fibre", {})})
    matrix = Matrix(**{**default.get("matrix", {}), **override.get("matrix", {})})
    rest = {k: v for k, v in {**default, **override}.items() if k not in ("fibre", "matrix")}
    return BraidedComposite(fibre=fibre, matrix=matrix, **rest)


_PATH = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*)*(?:\[\d+\])?)(?= = |:)")


def _translate(problem: str, overrides: dict[str, set[str]]) -> tuple[str, str | None]:
    """Rename a Design.problems() path (``linkage.crank...``) to its path in the file."""
    m = _PATH.match(problem)
    if not m:
        return problem, None
    path = m.group(1)
    new = path
    for link in ("crank", "coupler", "rocker"):
        head = f"linkage.{link}"
        if path == head or path.startswith(head + "."):
            rest = path[len(head) :]
            mat = ".material."
            if rest.startswith(mat):
                key = rest[len(mat) :]
                new = f"links.{link}.material.{key}" if key in overrides[link] else f"material.{key}"
            else:
                new = f"links.{link}{rest}"
    return new + problem[len(path) :], new


def design_from_dict(data: Mapping[str, Any], *, name: str | None = None) -> Design:
    """Build a validated :class:`Design` from a nested dict (e.g. a parsed TOML file).

    Parameters
    ----------
    data : mapping
        The layout of the module docstring; quantities as SI numbers or unit strings.
    name : str, optional
        The design's name; overrides ``data["name"]`` (default ``"design"``).

    Raises
    ------
    DesignError
        With ``.problems`` listing every problem found: unknown keys (with a suggestion),
        wrong units or types, missing required fields, invalid values and a linkage that
        cannot be assembled or whose crank cannot turn.
    """
    col = _Collector()
    top = _parse_table(data, SCHEMA, "", col)
    if col.problems and "" in col.bad:
        raise DesignError(col.problems, hint="a design is a table (a TOML file or a dict) with the layout of motorlink.design.io")
    for t in ("links", "linkage"):
        if t not in top and t not in col.bad:
            top[t] = {}
    links = top.get("links", {})
    for link in ("crank", "coupler", "rocker"):
        if link not in links:
            links[link] = {}
    for link in ("crank", "coupler", "rocker"):
        _require(links[link], "length", f"links.{link}", col, math.nan)
    linkage_kw = top.get("linkage", {})
    _require(linkage_kw, "frame_length", "linkage", col, math.nan)

    default_material = top.get("material", {})
    overrides: dict[str, set[str]] = {}
    link_specs: dict[str, LinkSpec] = {}
    for link in ("crank", "coupler", "rocker"):
        kw = dict(links[link])
        override = kw.pop("material", {})
        overrides[link] = _flat_keys(override)
        link_specs[link] = LinkSpec(material=_material(default_material, override), **kw)
    motor_kw = dict(top.get("motor", {}))
    shaft = ShaftSpec(**motor_kw.pop("shaft", {}))
    motor_kw["eccentricity"] = EccentricitySpec(**motor_kw.pop("eccentricity", {}))
    parts = {
        "name": name if name is not None else top.get("name", "design"),
        "description": top.get("description", ""),
        "motor": MotorSpec(shaft=shaft, **motor_kw),
        "linkage": Linkage(**link_specs, **linkage_kw),
        "operating": OperatingPoint(**top.get("operating", {})),
        "mesh": Mesh(**top.get("mesh", {})),
        "options": Options(**top.get("options", {})),
        "paper": PaperData(**top["paper"]) if "paper" in top else None,
    }
    # Design.problems() on an unvalidated instance, so that its whole-design checks are merged
    # with ours before anything raises.
    probe = object.__new__(Design)
    for f in fields(Design):
        object.__setattr__(probe, f.name, parts[f.name])
    problems = list(col.problems)
    for problem in probe.problems():
        text, path = _translate(problem, overrides)
        if path is not None and col.is_bad(path):
            continue  # already reported as a unit/type/missing problem
        if text not in problems:
            problems.append(text)
    if problems:
        raise DesignError(problems, hint=_HINT)
    design = Design(**parts)
    _say_what_was_filled_in(top, design)
    return design


def _say_what_was_filled_in(top: Mapping[str, Any], design: Design) -> None:
    """Warn when the motor or its MMFs were not in the file (issue 12 §4: never silently)."""
    motor = top.get("motor")
    m = design.motor
    if not design.options.include_motor:
        return  # the linkage alone: no magnetic terms to lose
    if motor is None:
        warnings.warn(
            "no [motor] table: the motor is MotorSpec's default (the paper's YS8024, 0.75 kW, p = 2), with "
            f"F1m = {m.stator_mmf:.4g} A, F2m = {m.rotor_mmf:.4g} A, phi = {math.degrees(m.current_phase):.4g} deg "
            "estimated from its ratings (motorlink.design.motor_estimates); give [motor] to describe yours, or set "
            "options.include_motor = false for the linkage alone", DesignWarning, stacklevel=3)
    elif not any(k in motor for k in ("stator_mmf", "rotor_mmf", "current_phase")):
        warnings.warn(
            f"motor.stator_mmf, rotor_mmf, current_phase not given: estimated from the ratings as the presets do "
            f"(F1m = {m.stator_mmf:.4g} A, F2m = {m.rotor_mmf:.4g} A, phi = {math.degrees(m.current_phase):.4g} deg; "
            "B_g = 0.7 T, eta = 0.75, motorlink.design.motor_estimates); write them in [motor] to fix them",
            DesignWarning, stacklevel=3)


def load_design(name_or_path: str | Path) -> Design:
    """Load a design: a preset name (``"paper-1links"``) or the path of a ``.toml`` file.

    The design's name defaults to the file's stem when the file has no ``name`` key.

    Raises
    ------
    DesignError
        Unknown preset / missing file, invalid TOML, or an invalid design (all problems).
    """
    from . import presets  # presets are parsed by this module (presets imports io): the one call back up

    text = str(name_or_path)
    if isinstance(name_or_path, str) and text in presets.PRESETS:
        return presets.load_preset(text)
    path = Path(name_or_path)
    if path.is_dir():
        raise DesignError(f"design {text!r}: is a folder, not a design file (a .toml file or a preset name)")
    if not path.is_file():
        known = ", ".join(presets.PRESETS)
        raise DesignError(f"design {text!r}: no such file and not a preset name (presets: {known})")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise DesignError(f"{path}: invalid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise DesignError(f"{path}: not UTF-8 text ({exc.reason}, byte 0x{exc.object[exc.start]:02x} at position "
                          f"{exc.start}); save it as UTF-8") from None
    except OSError as exc:
        raise DesignError(f"{path}: cannot be read: {(exc.strerror or str(exc)).lower()}") from None
    return design_from_dict(data, name=None if "name" in data else path.stem)


# ----------------------------------------------------------------------------------- writing
def _value_out(kind: str, value: Any) -> Any:
    if kind in ("int", "str", "bool"):
        return value
    if kind == "strings":
        return list(value)
    if kind == "frequencies":
        return [format_quantity(v, "frequency") for v in value]
    if kind == "fractions":
        return [float(v) for v in value]
    if kind == "dimensionless":
        return float(value)
    return format_quantity(value, kind)


def _spec_dict(spec: Any, schema: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, kind in schema.items():
        value = getattr(spec, key)
        if value is None:
            continue
        out[key] = _spec_dict(value, kind) if isinstance(kind, dict) else _value_out(kind, value)
    return out


def _diff(sub: dict[str, Any], base: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in sub.items():
        if isinstance(v, dict):
            d = _diff(v, base.get(k, {}))
            if d:
                out[k] = d
        elif base.get(k) != v:
            out[k] = v
    return out


def design_to_dict(design: Design) -> dict[str, Any]:
    """The design as a nested dict of readable values (unit strings), the TOML layout.

    Every field is written explicitly.  ``[material]`` is the material most links share;
    a link with another material gets a partial ``[links.<link>.material]`` override.
    """
    lk = design.linkage
    mats = [lk.crank.material, lk.coupler.material, lk.rocker.material]
    default = max(mats, key=mats.count)
    default_d = _spec_dict(default, MATERIAL)
    links: dict[str, Any] = {}
    for link in ("crank", "coupler", "rocker"):
        spec = getattr(lk, link)
        d = _spec_dict(spec, {k: v for k, v in LINK.items() if k != "material"})
        override = _diff(_spec_dict(spec.material, MATERIAL), default_d)
        if override:
            d["material"] = override
        links[link] = d
    return {
        "name": design.name,
        "description": design.description,
        "motor": _spec_dict(design.motor, MOTOR),
        "material": default_d,
        "links": links,
        "linkage": _spec_dict(lk, LINKAGE),
        "operating": _spec_dict(design.operating, OPERATING),
        "mesh": _spec_dict(design.mesh, MESH),
        "options": _spec_dict(design.options, OPTIONS),
        **({"paper": _spec_dict(design.paper, PAPER)} if design.paper is not None else {}),
    }


_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(k: str) -> str:
    return k if _BARE.match(k) else json.dumps(k, ensure_ascii=False)


def _scalar(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")  # TOML forbids raw DEL
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_scalar(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} ({type(v).__name__}) to TOML")


def dumps_toml(data: Mapping[str, Any], *, header: str = "") -> str:
    """A small TOML writer: nested tables, strings, ints, floats (repr), booleans, lists."""
    lines: list[str] = [f"# {line}" if line else "#" for line in header.splitlines()]

    def table(d: Mapping[str, Any], path: list[str]) -> None:
        scalars = [(k, v) for k, v in d.items() if not isinstance(v, Mapping)]
        subs = [(k, v) for k, v in d.items() if isinstance(v, Mapping)]
        if path and (scalars or not subs):
            if lines:
                lines.append("")
            lines.append("[" + ".".join(_key(p) for p in path) + "]")
        for k, v in scalars:
            lines.append(f"{_key(k)} = {_scalar(v)}")
        for k, v in subs:
            table(v, path + [k])

    table(data, [])
    return "\n".join(lines) + "\n"


def dumps_design(design: Design) -> str:
    """The design as TOML text (readable units; :func:`load_design` reads it back equal)."""
    header = (
        f"motorlink design {design.name!r}\n"
        'Quantities are SI numbers or strings with units ("210 mm", "288 rpm", "30 deg", "1.26 GPa").'
    )
    return dumps_toml(design_to_dict(design), header=header)


def save_design(design: Design, path: str | Path, *, overwrite: bool = False) -> Path:
    """Write ``design`` to ``path`` as TOML; returns the path.

    Raises
    ------
    OutputError
        ``path`` exists and ``overwrite`` is False, is a folder, or cannot be written.
    """
    return write_new_file(path, dumps_design(design), force=overwrite, what="design file")
