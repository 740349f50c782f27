"""On-disk cache of the multiple-scales derivations (paper Section 3): solvability conditions
and frequency-response relations, stored as SymPy ``srepr`` text.

The derivation of one resonance case (:func:`motorlink.perturbation.mms.solvability_conditions`:
ordering, the O(eps) solvability conditions, polar and Cartesian modulation equations) and the
elimination of the phase (:meth:`~motorlink.perturbation.response.FrequencyResponseRelation.from_solvability`)
take seconds each for the paper's Eq. (36); their inputs and results are plain SymPy
expressions, so they are cached like the element models (:mod:`motorlink.symbolic.cache`,
whose helpers this module uses):

* **Location**: ``<cache directory>/mms/`` (``$MOTORLINK_CACHE_DIR``, else
  ``$XDG_CACHE_HOME/motorlink``, else ``~/.cache/motorlink``), one JSON file per derivation
  (the file names carry the ``elements-`` prefix of :func:`motorlink.symbolic.cache.entry_path`).
  Delete the folder to clear it; nothing else refers to it.
* **Key**: SHA-256 (:func:`motorlink.symbolic.cache.cache_key`: SymPy, CasADi and motorlink
  versions) of a canonical text of the inputs and of the SOURCE of the deriving modules
  (:func:`engine_source_hash`: every ``perturbation/*.py``, ``equations.py`` and
  ``expression_parser.py``), so an edit of the engine invalidates every entry.
  ``solvability_conditions``: the coordinates, the equations, eps, the parameter values (float
  hex), the resolved relations of the case, the requested order and ``hard_excitation``.
  ``from_solvability``: the polar modulation equations and the symbols it reads (amplitudes,
  phases, the phase definitions, detunings, autonomy), the mode and the detuning name; a result
  whose numbers were changed afterwards (e.g. turned into Floats) has another key.
* **Payload**: every field of the frozen result as ``srepr`` text (numbers exact: Rationals,
  Floats with their precision), strings, integers and booleans; the inputs the caller holds
  (the system, the case, the solvability result) are not stored but attached again.
* **Reading**: only through the whitelist reader :func:`motorlink.expression_parser.read_srepr`
  (``ast`` walk of SymPy constructors): nothing read from a file is evaluated as code, and no
  pickle is used. An entry that is unreadable, mismatched (format, key, checksum, fields) or
  refused by the reader gives a ``RuntimeWarning`` and is derived again and overwritten.
* **Writing**: atomic (temporary file + ``os.replace``); a result is stored only after its
  text has been read back to expressions equal to the derived ones (``srepr`` identical), so
  a cache hit returns what the derivation returns.

``cache=False`` (``solvability_conditions``, ``from_solvability``, ``analyze_case``) skips the
cache both ways; the derivation path itself is unchanged.
"""
from __future__ import annotations

import hashlib
import time
import warnings
from pathlib import Path
from typing import Any, Callable

import sympy as sp

from ..errors import MotorlinkError
from ..expression_parser import ExpressionError, read_srepr
from ..symbolic import cache as _store
from .ordering import OrderedSystem

__all__ = [
    "CACHE_SUBDIRECTORY",
    "CacheStats",
    "cache_stats",
    "derivation_directory",
    "engine_source_hash",
    "solvability_key",
    "response_key",
    "load_solvability",
    "load_fields",
    "store_fields",
    "store_solvability",
    "load_response",
    "store_response",
]

#: Subfolder of :func:`motorlink.symbolic.cache.cache_directory` holding these entries.
CACHE_SUBDIRECTORY = "mms"
_FORMAT = 1


class CacheStats:
    """Counters of this process (hits, misses, stores, rejected entries) per kind of entry."""

    def __init__(self) -> None:
        self.counts: dict[str, int] = {}
        self.seconds: dict[str, float] = {}

    def add(self, what: str, seconds: float = 0.0) -> None:
        """Count one event ``what`` (e.g. ``"solvability hit"``) and its seconds."""
        self.counts[what] = self.counts.get(what, 0) + 1
        self.seconds[what] = self.seconds.get(what, 0.0) + seconds

    def clear(self) -> None:
        """Reset every counter."""
        self.counts.clear()
        self.seconds.clear()

    def summary(self) -> str:
        """One line per counter."""
        return "\n".join(f"{k}: {v} ({self.seconds.get(k, 0.0):.3f} s)" for k, v in sorted(self.counts.items())) \
            or "no multiple-scales cache events"


_STATS = CacheStats()


def cache_stats() -> CacheStats:
    """The counters of this process (tests and benchmarks read them)."""
    return _STATS


def derivation_directory() -> Path:
    """The folder of the multiple-scales entries (not created)."""
    return _store.cache_directory() / CACHE_SUBDIRECTORY


_SOURCE_HASH: str | None = None


def engine_source_hash() -> str:
    """SHA-256 of the source of the deriving modules: ``perturbation/*.py``, ``equations.py``
    and ``expression_parser.py`` (computed once per process)."""
    global _SOURCE_HASH
    if _SOURCE_HASH is None:
        here = Path(__file__).resolve().parent
        files = sorted(here.glob("*.py")) + [here.parent / "equations.py", here.parent / "expression_parser.py"]
        digest = hashlib.sha256()
        for path in files:
            digest.update(path.name.encode())
            digest.update(path.read_bytes())
        _SOURCE_HASH = digest.hexdigest()
    return _SOURCE_HASH


# ------------------------------------------------------------------ canonical text of inputs
def _number_text(v: Any) -> str:
    """A parameter value as exact text: SymPy objects by ``srepr``, numbers by float hex."""
    if isinstance(v, sp.Basic):
        return sp.srepr(v)
    return float(v).hex()


def solvability_key(system: Any, relations: list, order: int | None, hard_excitation: str) -> str:
    """Key of ``solvability_conditions(system, case, order=..., hard_excitation=...)``.

    ``relations`` are the case's parsed relations (``system.relations(case)``): the case in
    whatever form it was given (text, list, :class:`~.cases.ResonanceCase`) reaches the engine
    as these.
    """
    inputs = {
        "derivation": "solvability_conditions",
        "format": _FORMAT,
        "engine": engine_source_hash(),
        "coordinates": list(system.coordinates),
        "equations": [sp.srepr(e) for e in system.equations],
        "eps": sp.srepr(system.eps),
        "parameters": [[sp.srepr(k), _number_text(v)] for k, v in system.parameters.items()],
        "relations": [[sp.srepr(s), sp.srepr(e)] for s, e in relations],
        "order": order,
        "hard_excitation": hard_excitation,
    }
    return _store.cache_key(inputs)


def response_key(res: Any, mode: int | None, detuning: str | None) -> str:
    """Key of ``FrequencyResponseRelation.from_solvability(res, mode, detuning)``: what the
    elimination reads of ``res`` (polar equations, amplitudes, phases, their definitions, the
    detunings, autonomy), the mode and the detuning name."""
    inputs = {
        "derivation": "frequency_response_relation",
        "format": _FORMAT,
        "engine": engine_source_hash(),
        "polar": [sp.srepr(e) for e in res.polar],
        "a": [sp.srepr(s) for s in res.a],
        "beta": [sp.srepr(s) for s in res.beta],
        "gamma": [sp.srepr(s) for s in res.gamma],
        "gamma_definitions": [sp.srepr(e) for e in res.gamma_definitions],
        "detunings": [sp.srepr(s) for s in res.detunings],
        "autonomous": bool(res.autonomous),
        "mode": mode,
        "detuning": detuning,
    }
    return _store.cache_key(inputs)


# ------------------------------------------------------------------ field codecs
# One codec per kind of field: encode (value -> JSON) and decode (JSON -> value, through read_srepr).
def _read(text: Any, what: str) -> sp.Basic:
    if not isinstance(text, str):
        raise ValueError(f"{what}: expected srepr text, got {type(text).__name__}")
    return read_srepr(text, key=f"multiple-scales cache field {what!r}")


def _strs(value: Any, what: str) -> tuple:
    if not isinstance(value, list) or not all(isinstance(s, str) for s in value):
        raise ValueError(f"{what}: expected a list of strings")
    return tuple(value)


def _pairs(value: Any, what: str) -> list:
    if not isinstance(value, list) or not all(isinstance(p, list) and len(p) == 2 for p in value):
        raise ValueError(f"{what}: expected a list of pairs")
    return [(_read(k, what), _read(v, what)) for k, v in value]


def _typed(kind: type | tuple, what: str) -> Callable[[Any, str], Any]:
    def decode(value: Any, _what: str) -> Any:
        if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
            raise ValueError(f"{what}: expected {kind}, got {type(value).__name__}")
        return value
    return decode


_CODECS: dict[str, tuple[Callable[[Any], Any], Callable[[Any, str], Any]]] = {
    "expr": (sp.srepr, _read),
    "optexpr": (lambda v: None if v is None else sp.srepr(v), lambda v, w: None if v is None else _read(v, w)),
    "exprs": (lambda v: [sp.srepr(e) for e in v], lambda v, w: tuple(_read(e, w) for e in _list(v, w))),
    "map": (lambda v: [[sp.srepr(k), sp.srepr(e)] for k, e in v.items()], lambda v, w: dict(_pairs(v, w))),
    "pairs": (lambda v: [[sp.srepr(k), sp.srepr(e)] for k, e in v], lambda v, w: tuple(_pairs(v, w))),
    "strs": (list, _strs),
    "strset": (sorted, lambda v, w: frozenset(_strs(v, w))),
    "str": (str, lambda v, w: _typed(str, w)(v, w)),
    "int": (int, lambda v, w: _typed(int, w)(v, w)),
    "optint": (lambda v: None if v is None else int(v), lambda v, w: v if v is None else _typed(int, w)(v, w)),
    "bool": (bool, lambda v, w: _typed(bool, w)(v, w)),
}


def _list(value: Any, what: str) -> list:
    if not isinstance(value, list):
        raise ValueError(f"{what}: expected a list")
    return value


#: Stored fields of :class:`~.ordering.OrderedSystem` and their codecs (every field).
ORDERED_FIELDS: dict[str, str] = {
    "coordinates": "strs", "x": "exprs", "v": "exprs", "omegas": "exprs", "hard": "exprs", "f1": "exprs",
    "f2": "exprs", "fast": "map", "slow": "map", "eps": "expr", "relations": "pairs", "detunings": "exprs",
    "notes": "strs", "values": "map", "taken": "strset",
}
#: Stored fields of :class:`~.mms.SolvabilityResult`; ``system`` and ``case`` come from the caller,
#: ``ordered`` is stored by :data:`ORDERED_FIELDS`, ``_cache`` is rebuilt.
SOLVABILITY_FIELDS: dict[str, str] = {
    "order": "int", "A": "exprs", "Abar": "exprs", "conditions": "exprs", "first_order": "exprs",
    "second_order": "exprs", "slow": "map", "a": "exprs", "beta": "exprs", "gamma": "exprs",
    "gamma_definitions": "exprs", "polar": "exprs", "phase_rates": "exprs", "p": "exprs", "q": "exprs",
    "nu": "exprs", "cartesian": "exprs", "autonomous": "bool", "notes": "strs", "T1": "expr",
    "requested_order": "optint", "hard_excitation": "str",
}
SOLVABILITY_FROM_CALLER = ("system", "case", "ordered", "_cache")
#: Stored fields of :class:`~.response.FrequencyResponseRelation`; ``solvability`` comes from the caller.
RESPONSE_FIELDS: dict[str, str] = {
    "mode": "int", "amplitude": "expr", "detuning": "expr", "gamma": "expr", "relation": "expr",
    "cos_gamma": "expr", "sin_gamma": "expr", "branches": "exprs", "backbone": "expr", "trivial": "bool",
}
RESPONSE_FROM_CALLER = ("solvability", "_fn")


def _encode(obj: Any, table: dict[str, str]) -> dict[str, Any]:
    return {name: _CODECS[kind][0](getattr(obj, name)) for name, kind in table.items()}


def _decode(payload: Any, table: dict[str, str], what: str) -> dict[str, Any]:
    if not isinstance(payload, dict) or set(payload) != set(table):
        raise ValueError(f"{what}: the stored fields are not those of the result")
    return {name: _CODECS[kind][1](payload[name], f"{what}.{name}") for name, kind in table.items()}


# ------------------------------------------------------------------ load / store
def _load(key: str, what: str) -> dict[str, Any] | None:
    start = time.perf_counter()
    payload = _store.load_entry(key, derivation_directory())
    if payload is None:
        _STATS.add(f"{what} miss", time.perf_counter() - start)
    return payload


def _reject(key: str, what: str, exc: BaseException) -> None:
    path = _store.entry_path(key, derivation_directory())
    warnings.warn(f"motorlink multiple-scales cache entry {path} could not be read ({exc}); deriving it again",
                  RuntimeWarning, stacklevel=3)
    _STATS.add(f"{what} rejected")


#: What reading an entry may raise: the reader's refusal and a wrong shape of the JSON.
READ_ERRORS: tuple[type[BaseException], ...] = (ExpressionError, ValueError, TypeError, KeyError)


def load_solvability(key: str, system: Any, case: Any, build: Callable[..., Any],
                     rebuild_parts: Callable[[Any, dict], dict]) -> Any | None:
    """The cached solvability result of ``key`` for ``system`` and ``case``, or None.

    ``build(**fields)`` makes the result (``SolvabilityResult``); ``rebuild_parts(ordered,
    fields)`` gives its ``_cache`` (the first-order parts the derivation keeps).
    """
    start = time.perf_counter()
    payload = _load(key, "solvability")
    if payload is None:
        return None
    try:
        ordered = OrderedSystem(**_decode(_list_or_dict(payload, "ordered"), ORDERED_FIELDS, "ordered"))
        values = _decode(_list_or_dict(payload, "result"), SOLVABILITY_FIELDS, "result")
        out = build(system=system, ordered=ordered, case=case, _cache=rebuild_parts(ordered, values), **values)
    except READ_ERRORS as exc:
        _reject(key, "solvability", exc)
        return None
    _STATS.add("solvability hit", time.perf_counter() - start)
    return out


def _list_or_dict(payload: Any, name: str) -> Any:
    if not isinstance(payload, dict) or name not in payload:
        raise ValueError(f"the entry has no {name!r} part")
    return payload[name]


def store_solvability(key: str, res: Any) -> Path | None:
    """Store ``res`` under ``key`` if its text reads back to the same expressions (else nothing)."""
    start = time.perf_counter()
    payload = {"ordered": _encode(res.ordered, ORDERED_FIELDS), "result": _encode(res, SOLVABILITY_FIELDS)}
    if not _reads_back(payload, {"ordered": ORDERED_FIELDS, "result": SOLVABILITY_FIELDS}):
        _STATS.add("solvability not storable", time.perf_counter() - start)
        return None
    path = _store.store_entry(key, payload, derivation_directory())
    _STATS.add("solvability store", time.perf_counter() - start)
    return path


def load_response(key: str, res: Any, build: Callable[..., Any]) -> Any | None:
    """The cached frequency-response relation of ``key`` on ``res``, or None."""
    start = time.perf_counter()
    payload = _load(key, "response")
    if payload is None:
        return None
    try:
        values = _decode(_list_or_dict(payload, "relation"), RESPONSE_FIELDS, "relation")
        out = build(solvability=res, **values)
    except READ_ERRORS as exc:
        _reject(key, "response", exc)
        return None
    _STATS.add("response hit", time.perf_counter() - start)
    return out


def store_response(key: str, rel: Any) -> Path | None:
    """Store ``rel`` under ``key`` if its text reads back to the same expressions."""
    start = time.perf_counter()
    payload = {"relation": _encode(rel, RESPONSE_FIELDS)}
    if not _reads_back(payload, {"relation": RESPONSE_FIELDS}):
        _STATS.add("response not storable", time.perf_counter() - start)
        return None
    path = _store.store_entry(key, payload, derivation_directory())
    _STATS.add("response store", time.perf_counter() - start)
    return path


def load_fields(key: str, table: dict[str, str], what: str) -> dict[str, Any] | None:
    """The fields ``table`` (name -> codec kind) stored under ``key`` as part ``what``, decoded
    through :func:`read_srepr`; None if absent or refused (warned). For a result of another module
    (e.g. :func:`motorlink.analysis.amplitude_relation.amplitude_relation`) kept in this cache."""
    start = time.perf_counter()
    payload = _load(key, what)
    if payload is None:
        return None
    try:
        values = _decode(_list_or_dict(payload, what), table, what)
    except READ_ERRORS as exc:
        _reject(key, what, exc)
        return None
    _STATS.add(f"{what} hit", time.perf_counter() - start)
    return values


def store_fields(key: str, obj: Any, table: dict[str, str], what: str) -> Path | None:
    """Store the attributes ``table`` of ``obj`` under ``key`` as part ``what`` if they read back
    to the same text (else nothing); the counterpart of :func:`load_fields`."""
    start = time.perf_counter()
    payload = {what: _encode(obj, table)}
    if not _reads_back(payload, {what: table}):
        _STATS.add(f"{what} not storable", time.perf_counter() - start)
        return None
    path = _store.store_entry(key, payload, derivation_directory())
    _STATS.add(f"{what} store", time.perf_counter() - start)
    return path


def _reads_back(payload: dict[str, Any], tables: dict[str, dict[str, str]]) -> bool:
    """Whether every part of ``payload`` decodes and encodes again to the same text."""
    try:
        for part, table in tables.items():
            decoded = _decode(payload[part], table, part)
            again = {name: _CODECS[kind][0](decoded[name]) for name, kind in table.items()}
            if again != payload[part]:
                return False
    except (MotorlinkError, *READ_ERRORS, RecursionError):
        return False
    return True

