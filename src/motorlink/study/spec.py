"""Study files: a base design, what varies (a grid and/or random samples) and what to compute.

Layout (every quantity may carry a unit, as in a design file; docs/studies.md)::

    name = "braid-speed-map"
    design = "paper-1links"          # a preset name or a design TOML file (relative to this file)
    quantities = ["frequencies", "resonance_margin", "response"]

    [[grid]]                         # one table per varied field (a dimension of the results)
    field = "material.braid_angle"   # dotted path of a design field (motorlink.design.io.SCHEMA)
    from = "20 deg"
    to = "45 deg"
    steps = 6                        # or: values = ["20 deg", "30 deg"]
    unit = "deg"                     # unit of the coordinate (default: the unit written)
    name = "braid_angle"             # name of the dimension (default: the last path part)

    [samples]                        # random samples (the dimension "sample")
    count = 100
    seed = 1
    [[samples.field]]
    field = "material.fibre_volume_fraction"
    distribution = "normal"          # normal (mean, std), uniform (low, high), lognormal (median, sigma)
    mean = 0.6
    std = 0.02

    [options]                        # motorlink.study.quantities.QuantityOptions
    modes = 5
    crank_angles = 36

:func:`load_study` / :func:`study_from_dict` report *every* problem at once in one
:class:`~motorlink.errors.DesignError`, and nothing is run.  A point whose design is
invalid (e.g. a linkage that cannot be assembled) is not a problem of the file: the
runner records it with its reason.
"""
from __future__ import annotations

import copy
import difflib
import hashlib
import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .. import __version__
from ..design import Design, design_from_dict, design_to_dict, load_design, to_si
from ..design.io import SCHEMA
from ..design.units import DIMENSIONS, unit_parse_errors, unit_registry
from ..errors import DesignError
from .quantities import QUANTITIES, QuantityOptions

__all__ = ["GridAxis", "SampledField", "Study", "load_study", "study_from_dict", "DISTRIBUTIONS"]

DISTRIBUTIONS: dict[str, tuple[str, str]] = {
    "normal": ("mean", "std"),
    "uniform": ("low", "high"),
    "lognormal": ("median", "sigma"),
}
_TOP = ("name", "description", "design", "quantities", "grid", "samples", "options")
_GRID = ("field", "from", "to", "steps", "values", "unit", "name")
_SAMPLES = ("count", "seed", "field")
_SAMPLED = ("field", "distribution", "mean", "std", "low", "high", "median", "sigma", "unit", "name")
_OPTIONS = ("modes", "crank_angles", "tolerance", "forcing_tolerance", "kmax", "response_modes", "response_method",
            "harmonics", "angle", "frc_band", "frc_points")
#: Largest number of designs in one study (the runner holds about 2 kB per design in memory).
MAX_DESIGNS = 1_000_000
_HINT = "fix the fields named above; see docs/studies.md for the layout of a study file"


def lookup(table: Mapping[str, Any], path: str) -> Any:
    """The entry at a dotted ``path`` of nested tables, or None."""
    node: Any = table
    for part in path.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    return node


def _schema_kind(path: str) -> Any:
    return lookup(SCHEMA, path)


def _unknown(key: str, allowed: tuple[str, ...], where: str) -> str:
    close = difflib.get_close_matches(key, list(allowed), n=1, cutoff=0.6)
    hint = f'did you mean "{close[0]}"?' if close else f"allowed keys: {', '.join(allowed)}"
    return f"{where}{key}: unknown key; {hint}"


def _unit_of(value: Any) -> str | None:
    if isinstance(value, str):
        try:
            q = unit_registry().Quantity(value.strip())
        except unit_parse_errors():
            return None
        if hasattr(q, "units") and dict(q.unit_items()):
            return f"{q.units:~}"
    return None


@dataclass(frozen=True)
class GridAxis:
    """One varied field of the grid: a dimension of the results.

    ``values_si`` are the SI values given to the design; ``values`` the coordinate in ``unit``.
    """

    name: str
    field: str
    kind: str
    values_si: tuple[Any, ...]
    unit: str
    scale: float = 1.0  # SI value of one ``unit``

    @property
    def values(self) -> np.ndarray:
        """The coordinate values (in ``unit`` for quantities)."""
        if self.kind in DIMENSIONS:
            return np.array([v / self.scale for v in self.values_si], float)
        return np.array(self.values_si)


@dataclass(frozen=True)
class SampledField:
    """An uncertain input: ``distribution`` with parameters ``a``, ``b`` (SI; sigma dimensionless)."""

    name: str
    field: str
    distribution: str
    a: float
    b: float
    unit: str
    scale: float = 1.0

    def draw(self, rng: np.random.Generator, count: int) -> np.ndarray:
        """``count`` SI values (one call per field, in file order: same seed, same values)."""
        if self.distribution == "normal":
            return self.a + self.b * rng.standard_normal(count)
        if self.distribution == "uniform":
            return self.a + (self.b - self.a) * rng.random(count)
        return self.a * np.exp(self.b * rng.standard_normal(count))


@dataclass(frozen=True)
class Study:
    """A validated study: the base design, the grid axes, the samples and the options.

    Points are ordered C-style over the grid axes (file order), then the sample index.
    """

    name: str
    description: str
    base: Design
    base_si: dict = field(repr=False, compare=False)
    grid: tuple[GridAxis, ...]
    sampled: tuple[SampledField, ...]
    sample_count: int
    seed: int | None
    options: QuantityOptions
    source: str = ""

    @property
    def dims(self) -> tuple[str, ...]:
        """Dimension names of the results (grid axes, then ``sample`` when sampled)."""
        return tuple(a.name for a in self.grid) + (("sample",) if self.sampled else ())

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of the design grid: one axis per grid variable, plus the sample count when sampled."""
        return tuple(len(a.values_si) for a in self.grid) + ((self.sample_count,) if self.sampled else ())

    @property
    def size(self) -> int:
        """Number of designs."""
        return int(np.prod(self.shape)) if self.shape else 1

    def samples_si(self) -> dict[str, np.ndarray]:
        """``{name: SI values (sample_count,)}`` drawn from ``seed`` (reproducible)."""
        rng = np.random.default_rng(self.seed)
        return {s.name: s.draw(rng, self.sample_count) for s in self.sampled}

    def point_overrides(self, index: int, samples: dict[str, np.ndarray] | None = None) -> dict[str, Any]:
        """``{field path: SI value}`` of design number ``index`` (0-based, C order)."""
        if not 0 <= index < self.size:
            raise DesignError(f"index = {index!r}: must lie in [0, {self.size})")
        idx = np.unravel_index(index, self.shape) if self.shape else ()
        out: dict[str, Any] = {}
        for ax, i in zip(self.grid, idx):
            out[ax.field] = ax.values_si[int(i)]
        if self.sampled:
            smp = self.samples_si() if samples is None else samples
            for s in self.sampled:
                out[s.field] = float(smp[s.name][int(idx[-1])])
        return out

    def design(self, index: int, samples: dict[str, np.ndarray] | None = None) -> Design:
        """The validated design of point ``index`` (raises DesignError / AssemblyError)."""
        return design_with(self.base_si, self.point_overrides(index, samples), name=f"{self.name}[{index}]")

    def fingerprint(self) -> str:
        """SHA-256 of what determines the results (base design, axes, samples, options, version)."""
        payload = {
            "base": self.base_si,
            "grid": [(a.field, [repr(v) for v in a.values_si]) for a in self.grid],
            "sampled": [(s.field, s.distribution, repr(s.a), repr(s.b)) for s in self.sampled],
            "count": self.sample_count,
            "seed": self.seed,
            "options": repr(self.options),
            "motorlink": __version__,
        }
        return hashlib.sha256(json.dumps(payload, sort_keys=True, default=repr).encode()).hexdigest()

    def summary(self) -> str:
        """Base design, size, grid axes and sampled variables, as text."""
        lines = [f"Study {self.name!r}: {self.size} designs from {self.base.name!r}"]
        for a in self.grid:
            v = a.values
            lines.append(f"  grid {a.name} ({a.field}): {len(v)} values {v[0]} .. {v[-1]} {a.unit}")
        for s in self.sampled:
            lines.append(f"  sample {s.name} ({s.field}): {s.distribution}({s.a:g}, {s.b:g}) [SI]")
        if self.sampled:
            lines.append(f"  {self.sample_count} samples, seed {self.seed}")
        lines.append(f"  quantities: {', '.join(self.options.quantities)}")
        return "\n".join(lines)

    __str__ = summary


def design_with(base_si: Mapping[str, Any], overrides: Mapping[str, Any], *, name: str) -> Design:
    """A design from the SI table of a base design with dotted-path ``overrides``."""
    d = copy.deepcopy(dict(base_si))
    for path, value in overrides.items():
        node = d
        parts = path.split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = value
    return design_from_dict(d, name=name)


def _si_table(data: Mapping[str, Any], schema: Mapping[str, Any], path: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in data.items():
        kind = schema.get(k)
        sub = f"{path}.{k}" if path else k
        if isinstance(kind, Mapping):
            out[k] = _si_table(v, kind, sub)
        elif kind in DIMENSIONS and isinstance(v, str):
            out[k] = to_si(v, kind, sub)
        elif kind == "fractions":
            out[k] = [float(x) for x in v]
        else:
            out[k] = v
    return out


def _quantity(value: Any, kind: str, where: str, problems: list[str]) -> float | None:
    try:
        return to_si(value, kind, where)
    except DesignError as exc:
        problems.extend(exc.problems)
        return None


def _unit_scale(unit: str | None, kind: str, where: str, problems: list[str]) -> tuple[str, float]:
    if unit is None:
        return DIMENSIONS[kind].si_unit, 1.0
    if not isinstance(unit, str):
        problems.append(f"{where}.unit = {unit!r}: must be a unit string, e.g. \"{DIMENSIONS[kind].example.split()[-1]}\"")
        return DIMENSIONS[kind].si_unit, 1.0
    s = _quantity(f"1 {unit}", kind, f"{where}.unit", problems)
    return (unit, s) if s else (DIMENSIONS[kind].si_unit, 1.0)


def _check_field(path: Any, where: str, problems: list[str]) -> Any:
    if not isinstance(path, str):
        problems.append(f"{where}.field = {path!r}: must be a dotted design field, e.g. \"material.braid_angle\"")
        return None
    kind = _schema_kind(path)
    if kind is None or isinstance(kind, Mapping) or path in ("name", "description"):
        leaves = sorted(_leaves(SCHEMA))
        close = difflib.get_close_matches(path, leaves, n=1, cutoff=0.6)
        hint = f'; did you mean "{close[0]}"?' if close else "; see motorlink.design.io.SCHEMA for the fields"
        problems.append(f"{where}.field = {path!r}: not a design field{hint}")
        return None
    return kind


def _leaves(schema: Mapping[str, Any], prefix: str = "") -> set[str]:
    out: set[str] = set()
    for k, v in schema.items():
        if isinstance(v, Mapping):
            out |= _leaves(v, prefix + k + ".")
        else:
            out.add(prefix + k)
    return out


def _varied(t: Any, where: str, allowed: tuple[str, ...], table: str, problems: list[str]
            ) -> tuple[str, Any, str] | None:
    """(field path, schema kind, name) of a [[grid]] or [[samples.field]] table, or None."""
    if not isinstance(t, Mapping):
        problems.append(f"{where} = {t!r}: must be a table {table}")
        return None
    for k in t:
        if k not in allowed:
            problems.append(_unknown(str(k), allowed, f"{where}."))
    kind = _check_field(t.get("field"), where, problems)
    if kind is None:
        return None
    path = t["field"]
    name = t.get("name", path.split(".")[-1])
    if not isinstance(name, str) or not name.isidentifier():
        problems.append(f"{where}.name = {name!r}: must be an identifier (letters, digits, _)")
        return None
    return path, kind, name


def _grid_axis(t: Any, i: int, problems: list[str]) -> GridAxis | None:
    where = f"grid[{i}]"
    head = _varied(t, where, _GRID, "[[grid]] with field, from/to/steps or values", problems)
    if head is None:
        return None
    path, kind, name = head
    has_range = any(k in t for k in ("from", "to", "steps"))
    if has_range == ("values" in t):
        problems.append(f"{where}: give either from/to/steps or values (not both, not neither)")
        return None
    n0 = len(problems)
    if "values" in t:
        vals = t["values"]
        if not isinstance(vals, list) or not vals:
            problems.append(f"{where}.values = {vals!r}: must be a non-empty list")
            return None
        if kind in DIMENSIONS:
            si = [_quantity(v, kind, f"{where}.values[{j}]", problems) for j, v in enumerate(vals)]
        else:
            ok = {"int": lambda v: isinstance(v, int) and not isinstance(v, bool), "str": lambda v: isinstance(v, str),
                  "bool": lambda v: isinstance(v, bool)}.get(kind, lambda v: False)
            si = list(vals)
            for j, v in enumerate(vals):
                if not ok(v):
                    problems.append(f"{where}.values[{j}] = {v!r}: {path} needs a value of kind {kind!r}")
        first = vals[0]
    else:
        if kind not in DIMENSIONS:
            problems.append(f"{where}: from/to/steps need a quantity field; {path} is of kind {kind!r} (use values)")
            return None
        missing = [k for k in ("from", "to", "steps") if k not in t]
        if missing:
            problems.append(f"{where}: missing {', '.join(missing)} (a range needs from, to and steps)")
            return None
        lo = _quantity(t["from"], kind, f"{where}.from", problems)
        hi = _quantity(t["to"], kind, f"{where}.to", problems)
        steps = t["steps"]
        if isinstance(steps, bool) or not isinstance(steps, int) or not 1 <= steps <= 100_000:
            problems.append(f"{where}.steps = {steps!r}: must be an integer in [1, 100000]")
            return None
        if lo is None or hi is None:
            return None
        if steps == 1 and lo != hi:
            problems.append(f"{where}.steps = 1: from and to must then be equal (or use values)")
        si = [float(x) for x in np.linspace(lo, hi, steps)]
        first = t["from"]
    if len(problems) > n0:
        return None
    if len(set(map(repr, si))) != len(si):
        problems.append(f"{where}: the values of {path} repeat; each grid value must be distinct")
        return None
    if kind in DIMENSIONS:
        unit, scale = _unit_scale(t.get("unit", _unit_of(first)), kind, where, problems)
    else:
        if "unit" in t:
            problems.append(f"{where}.unit: {path} is of kind {kind!r} and has no unit")
        unit, scale = "", 1.0
    return GridAxis(name, path, kind, tuple(si), unit, scale)


def _sampled_field(t: Any, i: int, problems: list[str]) -> SampledField | None:
    where = f"samples.field[{i}]"
    head = _varied(t, where, _SAMPLED, "[[samples.field]]", problems)
    if head is None:
        return None
    path, kind, name = head
    if kind not in DIMENSIONS:
        problems.append(f"{where}.field = {path!r}: only quantity fields can be sampled (it is of kind {kind!r})")
        return None
    dist = t.get("distribution")
    if dist not in DISTRIBUTIONS:
        problems.append(f"{where}.distribution = {dist!r}: must be one of {list(DISTRIBUTIONS)}")
        return None
    ka, kb = DISTRIBUTIONS[dist]
    for k in ("mean", "std", "low", "high", "median", "sigma"):
        if k in t and k not in (ka, kb):
            problems.append(f"{where}.{k}: not a parameter of {dist} (it takes {ka} and {kb})")
    n0 = len(problems)
    vals = {}
    for k in (ka, kb):
        if k not in t:
            problems.append(f"{where}.{k}: missing ({dist} needs {ka} and {kb})")
            continue
        vals[k] = _quantity(t[k], "dimensionless" if k == "sigma" else kind, f"{where}.{k}", problems)
    if len(problems) > n0:
        return None
    a, b = vals[ka], vals[kb]
    if dist == "normal" and not b > 0:
        problems.append(f"{where}.std = {t['std']!r}: must be > 0")
    if dist == "uniform" and not b > a:
        problems.append(f"{where}.high = {t['high']!r}: must be > low = {t['low']!r}")
    if dist == "lognormal" and not (a > 0 and b > 0):
        problems.append(f"{where}: lognormal needs median > 0 and sigma > 0 (got {t['median']!r}, {t['sigma']!r})")
    if len(problems) > n0:
        return None
    unit, scale = _unit_scale(t.get("unit", _unit_of(t[ka])), kind, where, problems)
    return SampledField(name, path, dist, float(a), float(b), unit, scale)


def _options(t: Any, quantities: tuple[str, ...], problems: list[str]) -> QuantityOptions | None:
    if not isinstance(t, Mapping):
        problems.append(f"options = {t!r}: must be a table [options]")
        return None
    kw: dict[str, Any] = {}
    for k, v in t.items():
        if k not in _OPTIONS:
            problems.append(_unknown(str(k), _OPTIONS, "options."))
        elif k == "angle":
            kw[k] = _quantity(v, "angle", "options.angle", problems)
        elif k == "frc_band":
            if not isinstance(v, list) or len(v) != 2:
                problems.append(f"options.frc_band = {v!r}: must be two crank speeds, e.g. [\"250 rpm\", \"330 rpm\"]")
                continue
            b = [_quantity(x, "angular_speed", f"options.frc_band[{j}]", problems) for j, x in enumerate(v)]
            if None not in b:
                kw[k] = tuple(b)
        else:
            kw[k] = v
    kw = {k: v for k, v in kw.items() if v is not None}
    probe = object.__new__(QuantityOptions)
    defaults = QuantityOptions()
    for f in defaults.__dataclass_fields__:
        object.__setattr__(probe, f, kw.get(f, getattr(defaults, f)))
    object.__setattr__(probe, "quantities", quantities)
    found = probe.problems("options")
    problems.extend(found)
    return None if found else QuantityOptions(**{**kw, "quantities": quantities})


def study_from_dict(data: Mapping[str, Any], *, name: str = "study", base_dir: str | Path = ".",
                    source: str = "") -> Study:
    """Build a validated :class:`Study` from a parsed study file (see the module docstring).

    Raises
    ------
    DesignError
        With ``.problems`` listing every problem of the file (and of its base design).
    """
    problems: list[str] = []
    if not isinstance(data, Mapping):
        raise DesignError(f"study = {data!r}: must be a table (a TOML file)")
    for k in data:
        if k not in _TOP:
            problems.append(_unknown(str(k), _TOP, ""))
    base = _base_design(data.get("design"), base_dir, problems)
    q = data.get("quantities", list(QuantityOptions().quantities))
    if not isinstance(q, list) or not q or any(x not in QUANTITIES for x in q) or len(set(q)) != len(q):
        problems.append(f"quantities = {q!r}: must be a list of distinct names from {list(QUANTITIES)}")
        quantities = QuantityOptions().quantities
    else:
        quantities = tuple(q)
    grid_t = data.get("grid", [])
    if not isinstance(grid_t, list):
        problems.append("grid: must be an array of tables [[grid]]")
        grid_t = []
    grid = [_grid_axis(t, i, problems) for i, t in enumerate(grid_t)]
    samp = data.get("samples")
    sampled, count, seed = _samples(samp, problems)
    if not grid_t and samp is None:
        problems.append("nothing varies: give [[grid]] tables and/or a [samples] table")
    options = _options(data.get("options", {}), quantities, problems)
    _check_varied(grid, sampled, count, problems)
    nm = data.get("name", name)
    if not isinstance(nm, str) or not nm:
        problems.append(f"name = {nm!r}: must be a non-empty string")
    if problems:
        raise DesignError(problems, hint=_HINT)
    base_si = _si_table(design_to_dict(base), SCHEMA)
    return Study(nm, str(data.get("description", "")), base, base_si, tuple(grid), tuple(sampled), int(count),
                 seed, options, source)


def _base_design(spec: object, base_dir: str | Path, problems: list[str]) -> Design | None:
    """The study's base design: a preset name or a design file (relative to ``base_dir``)."""
    base = None
    if not isinstance(spec, str):
        problems.append(f"design = {spec!r}: missing or not a string; name a preset (e.g. \"paper-1links\") "
                        "or a design TOML file")
    else:
        p = Path(base_dir) / spec
        try:
            base = load_design(p if (not Path(spec).is_absolute() and p.is_file()) else spec)
        except DesignError as exc:
            problems.extend(f"design {spec!r}: {x}" for x in exc.problems)
    return base


def _samples(samp: object, problems: list[str]) -> tuple[list[SampledField | None], int, int | None]:
    """``[samples]``: the sampled fields, their count and the seed."""
    sampled: list[SampledField | None] = []
    count, seed = 0, None
    if samp is not None:
        if not isinstance(samp, Mapping):
            problems.append("samples: must be a table [samples]")
        else:
            for k in samp:
                if k not in _SAMPLES:
                    problems.append(_unknown(str(k), _SAMPLES, "samples."))
            count = samp.get("count")
            if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= MAX_DESIGNS:
                problems.append(f"samples.count = {count!r}: must be an integer in [1, {MAX_DESIGNS}]")
                count = 0
            seed = samp.get("seed")
            if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
                problems.append(f"samples.seed = {seed!r}: must be an integer >= 0 (the same seed gives the same samples)")
            fl = samp.get("field", [])
            if not isinstance(fl, list) or not fl:
                problems.append("samples.field: missing; give one or more [[samples.field]] tables")
                fl = []
            sampled = [_sampled_field(t, i, problems) for i, t in enumerate(fl)]
    return sampled, count, seed


def _check_varied(grid: list[GridAxis | None], sampled: list[SampledField | None], count: int,
                  problems: list[str]) -> None:
    """Each varied field and name once, ``sample`` reserved, at most :data:`MAX_DESIGNS` designs."""
    names = [a.name for a in grid if a] + [s.name for s in sampled if s]
    fields = [a.field for a in grid if a] + [s.field for s in sampled if s]
    for n in sorted({n for n in names if names.count(n) > 1}):
        problems.append(f"name {n!r}: used by two varied fields; give each a distinct name = \"...\"")
    for f in sorted({f for f in fields if fields.count(f) > 1}):
        problems.append(f"field {f!r}: varied twice (in the grid and/or the samples)")
    if "sample" in names:
        problems.append("name 'sample': reserved for the sample dimension")
    size = int(np.prod([len(a.values_si) for a in grid if a] + ([count] if sampled else []) or [1]))
    if size > MAX_DESIGNS:
        problems.append(f"the study has {size} designs; at most {MAX_DESIGNS} in one study (the runner keeps "
                        "about 2 kB per design in memory); split it into several studies")


def load_study(path: str | Path) -> Study:
    """Load and validate a study TOML file (every problem at once; see :func:`study_from_dict`)."""
    path = Path(path)
    if not path.is_file():
        raise DesignError(f"study file {str(path)!r}: no such file")
    text = path.read_text(encoding="utf-8")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DesignError(f"{path}: invalid TOML: {exc}") from None
    return study_from_dict(data, name=path.stem, base_dir=path.parent, source=text)

