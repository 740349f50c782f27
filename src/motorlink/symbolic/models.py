"""The ElementModels bundle: derived element matrices as CasADi Functions, cached on disk.

:func:`element_models` derives (or loads from :mod:`.cache`) the motor element (Eq. 1-7, 22-24,
33) and the braided-beam element (Eq. 8-16), exports every matrix through
:func:`.to_casadi.sympy_to_casadi` and returns an :class:`ElementModels`. The SymPy results are
kept as ``srepr`` text and parsed lazily (``em.sympy[name]``), so a warm load only
deserializes the CasADi Functions. Hands the Functions to :mod:`motorlink.model` (assembly).
"""
from __future__ import annotations

import math
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Iterator

import casadi as ca
import numpy as np
import sympy as sp

from ..errors import DesignError
from ..expression_parser import read_srepr
from . import cache as _cache
from .beam_element import beam_symbols, derive_beam
from .latex import element_latex
from .motor_element import derive_motor, motor_symbols
from .to_casadi import sympy_to_casadi

__all__ = ["ElementModels", "MotorModels", "BeamModels", "SymbolicResults", "element_models", "clear_memory_cache"]

MAX_ORDER = 12
MAX_POLE_PAIRS = 8

MOTOR_PARAMETERS = ("R1", "L01", "Lambda0", "sigma", "F1m", "F2m", "phi")


class SymbolicResults(Mapping):
    """Read-only mapping ``name -> SymPy expression``, parsed lazily from ``srepr`` text."""

    def __init__(self, text: dict[str, str], parsed: dict[str, sp.Basic] | None = None) -> None:
        self._text = dict(text)
        self._parsed: dict[str, sp.Basic] = dict(parsed or {})

    def __getitem__(self, name: str) -> sp.Basic:
        if name not in self._text:
            raise KeyError(f"{name!r}: no such derived quantity; available: {', '.join(self._text)}")
        if name not in self._parsed:
            # rebuilt by a whitelist walk of the srepr text: nothing read from the cache is evaluated
            self._parsed[name] = read_srepr(self._text[name], key=f"derivation cache entry {name!r}")
        return self._parsed[name]

    def __contains__(self, name: object) -> bool:
        return name in self._text  # without parsing the text (Mapping's default reads the item)

    def __iter__(self) -> Iterator[str]:
        return iter(self._text)

    def __len__(self) -> int:
        return len(self._text)

    def __repr__(self) -> str:
        return f"SymbolicResults({', '.join(self._text)})"


def _positive(name: str, value: float, allow_zero: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise DesignError(f"{name} = {value!r}: must be a real number") from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise DesignError(f"{name} = {value!r}: must be finite and {bound}")
    return v


@dataclass(frozen=True)
class BeamModels:
    """Braided-beam element Functions (Eq. 8-16, Appendix), local DOFs ``[u_a, w_a, theta_a, kappa_a, u_b, w_b, theta_b, kappa_b]``.

    Attributes
    ----------
    mass : casadi.Function
        ``beam_mass(length, mass_per_length) -> (M)`` 8x8.
    stiffness : casadi.Function
        ``beam_stiffness(length, EA, EI) -> (K)`` 8x8.
    shape_functions : casadi.Function
        ``beam_shape(xi, length) -> (N_u 1x8, N_w 1x8)`` with ``xi = x/length`` in [0, 1].
    """

    mass: ca.Function
    stiffness: ca.Function
    shape_functions: ca.Function
    dofs: tuple[str, ...] = ("u_a", "w_a", "theta_a", "kappa_a", "u_b", "w_b", "theta_b", "kappa_b")

    def mass_matrix(self, length: float, mass_per_length: float) -> np.ndarray:
        """Numeric 8x8 mass matrix ``m2`` [kg, kg m, ...]; ``mass_per_length = rho A`` [kg/m]."""
        return np.array(self.mass(_positive("length", length), _positive("mass_per_length", mass_per_length)))

    def stiffness_matrix(self, length: float, EA: float, EI: float) -> np.ndarray:
        """Numeric 8x8 stiffness matrix ``k2``; ``EA`` [N], ``EI`` [N m^2]."""
        return np.array(self.stiffness(_positive("length", length), _positive("EA", EA), _positive("EI", EI)))


@dataclass(frozen=True)
class MotorModels:
    """Motor element Functions (Eq. 1-7, 22-24, 33, Appendix), DOFs ``(u1, u2, u3, u4)``.

    See the package docstring (:mod:`motorlink.symbolic`) for the exact signatures.
    """

    mass: ca.Function
    stiffness: ca.Function
    magnetic_stiffness: ca.Function
    magnetic_stiffness_parts: ca.Function
    torque: ca.Function
    torque_coefficients: ca.Function
    magnetic_force: ca.Function
    dofs: tuple[str, ...] = ("u1", "u2", "u3", "u4")

    def mass_matrix(self, l11: float, l12: float, l13: float, m1: float, J1: float, m10: float,
                    J10: float) -> np.ndarray:
        """Numeric 4x4 ``m1`` (lengths [m], ``m1`` [kg/m], ``J1`` [kg m], ``m10`` [kg], ``J10`` [kg m^2])."""
        args = [_positive(n, v) for n, v in (("l11", l11), ("l12", l12), ("l13", l13))]
        args += [_positive(n, v, allow_zero=True) for n, v in (("m1", m1), ("J1", J1), ("m10", m10), ("J10", J10))]
        return np.array(self.mass(*args))

    def stiffness_matrix(self, l11: float, l12: float, l13: float, EI1: float, GJ1: float) -> np.ndarray:
        """Numeric 4x4 ``k1`` (lengths [m], ``EI1`` [N m^2], ``GJ1`` [N m^2])."""
        args = [_positive(n, v) for n, v in (("l11", l11), ("l12", l12), ("l13", l13), ("EI1", EI1), ("GJ1", GJ1))]
        return np.array(self.stiffness(*args))


@dataclass(frozen=True)
class ElementModels:
    """Derived element models at one eccentricity order and MMF harmonic.

    Attributes
    ----------
    order : int
        Eccentricity-series order of Eq. (4).
    mmf_pole_pairs : int
        MMF space harmonic ``P`` of Eq. (4).
    beam : BeamModels
    motor : MotorModels
    sympy : SymbolicResults
        The SymPy energies and matrices (``T1, N11, N12_series, N12, m1, k1, k01, k01_raw, K11,
        K12, K13, Te, g1, Q0, Qc, Qs, f_mag, T2, N2, N2_section, C11_bar, m2, k2, N_u, N_w``).
    source : str
        ``"derived"`` or ``"cache"``; ``seconds``: how long building or loading took.
    """

    order: int
    mmf_pole_pairs: int
    beam: BeamModels
    motor: MotorModels
    sympy: SymbolicResults = field(repr=False)
    source: str = "derived"
    seconds: float = 0.0
    cache_file: str | None = None

    def latex(self) -> dict[str, str]:
        """Named LaTeX strings of every derived quantity (see :func:`.latex.element_latex`)."""
        return element_latex(self.sympy)

    def functions(self) -> dict[str, ca.Function]:
        """All CasADi Functions by name."""
        out = {}
        for group in (self.beam, self.motor):
            for f in group.__dataclass_fields__:
                obj = getattr(group, f)
                if isinstance(obj, ca.Function):
                    out[obj.name()] = obj
        return out

    def summary(self) -> str:
        """Readable summary: the inputs, where the models came from, every Function signature."""
        lines = [f"ElementModels: eccentricity order {self.order}, MMF harmonic P = {self.mmf_pole_pairs} "
                 f"({self.source} in {self.seconds:.2f} s{', ' + self.cache_file if self.cache_file else ''})"]
        for f in self.functions().values():
            ins = ", ".join(f.name_in())
            outs = ", ".join(f"{n} {f.size1_out(k)}x{f.size2_out(k)}" for k, n in enumerate(f.name_out()))
            lines.append(f"  {f.name()}({ins}) -> ({outs})")
        return "\n".join(lines)

    __str__ = summary

    def to_frame(self):
        """One row per CasADi Function (name, inputs, outputs), as a pandas DataFrame."""
        import pandas as pd

        rows = [{"function": f.name(), "inputs": ", ".join(f.name_in()), "outputs": ", ".join(f.name_out())}
                for f in self.functions().values()]
        return pd.DataFrame(rows)


# ---------------------------------------------------------------------------------------------

def _export(results: dict[str, sp.Basic]) -> dict[str, ca.Function]:
    B, M = beam_symbols(), motor_symbols()
    mag = list(M.magnetic_parameters)
    mag_names = list(MOTOR_PARAMETERS)
    f = {}
    f["beam_mass"] = sympy_to_casadi("beam_mass", [results["m2"]], [B.length, B.mass_per_length],
                                     ["length", "mass_per_length"], ["M"])
    f["beam_stiffness"] = sympy_to_casadi("beam_stiffness", [results["k2"]], [B.length, B.EA, B.EI],
                                          ["length", "EA", "EI"], ["K"])
    f["beam_shape"] = sympy_to_casadi("beam_shape", [results["N_u"], results["N_w"]], [B.xi, B.length],
                                      ["xi", "length"], ["N_u", "N_w"])
    f["motor_mass"] = sympy_to_casadi("motor_mass", [results["m1"]],
                                      [M.l11, M.l12, M.l13, M.m1, M.J1, M.m10, M.J10],
                                      ["l11", "l12", "l13", "m1", "J1", "m10", "J10"], ["M"])
    f["motor_stiffness"] = sympy_to_casadi("motor_stiffness", [results["k1"]], [M.l11, M.l12, M.l13, M.EI1, M.GJ1],
                                           ["l11", "l12", "l13", "EI1", "GJ1"], ["K"])
    timed = [M.t] + mag + [M.omega0, M.s]
    timed_names = ["t"] + mag_names + ["omega0", "s"]
    f["motor_magnetic_stiffness"] = sympy_to_casadi("motor_magnetic_stiffness", [results["k01"]], timed,
                                                    timed_names, ["K01"])
    f["motor_magnetic_parts"] = sympy_to_casadi("motor_magnetic_parts", [results["K11"], results["K12"],
                                                                          results["K13"]],
                                                mag, mag_names, ["K11", "K12", "K13"])
    u1, u2 = M.q[0], M.q[1]
    state = [M.t, u1, u2] + mag + [M.omega0, M.s]
    state_names = ["t", "u1", "u2"] + mag_names + ["omega0", "s"]
    f["motor_torque"] = sympy_to_casadi("motor_torque", [results["Te"]], state, state_names, ["Te"])
    f["motor_torque_coefficients"] = sympy_to_casadi(
        "motor_torque_coefficients", [results["g1"], results["Q0"], results["Qc"], results["Qs"]], mag, mag_names,
        ["g1", "Q0", "Qc", "Qs"])
    f["motor_magnetic_force"] = sympy_to_casadi("motor_magnetic_force", [results["f_mag"]], state, state_names, ["f"])
    return f


def _assemble(order: int, P: int, functions: dict[str, ca.Function], sym: SymbolicResults, source: str,
              seconds: float, path: str | None) -> ElementModels:
    beam = BeamModels(functions["beam_mass"], functions["beam_stiffness"], functions["beam_shape"])
    motor = MotorModels(functions["motor_mass"], functions["motor_stiffness"], functions["motor_magnetic_stiffness"],
                        functions["motor_magnetic_parts"], functions["motor_torque"],
                        functions["motor_torque_coefficients"], functions["motor_magnetic_force"])
    return ElementModels(order, P, beam, motor, sym, source, seconds, path)


def derive_element_models(eccentricity_order: int = 2, mmf_pole_pairs: int = 1) -> tuple[dict, dict]:
    """Derive everything from scratch (no cache): ``(sympy results, casadi functions)``."""
    results: dict[str, sp.Basic] = {}
    results.update(derive_motor(eccentricity_order, mmf_pole_pairs))
    results.update(derive_beam())
    return results, _export(results)


_MEMO: dict[tuple, ElementModels] = {}


def clear_memory_cache() -> None:
    """Forget the in-process memo of :func:`element_models` (the disk cache is untouched)."""
    _MEMO.clear()


def _check_int(name: str, value: Any, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not low <= int(value) <= high:
        raise DesignError(f"{name} = {value!r}: must be an integer in [{low}, {high}]")
    return int(value)


def element_models(eccentricity_order: int = 2, mmf_pole_pairs: int = 1, *, cache: bool = True) -> ElementModels:
    """The derived motor and beam element models as CasADi Functions (cached on disk).

    Parameters
    ----------
    eccentricity_order : int
        Order ``n`` of the eccentricity series of Eq. (4), 0..12 (default 2, the paper).
    mmf_pole_pairs : int
        MMF space harmonic ``P`` of Eq. (4), 1..8 (default 1, as printed; NOTES item 5).
    cache : bool
        Use the disk cache (default True). Within one process results are also memoized.

    Returns
    -------
    ElementModels

    Raises
    ------
    DesignError
        If an argument is out of range.
    """
    order = _check_int("eccentricity_order", eccentricity_order, 0, MAX_ORDER)
    P = _check_int("mmf_pole_pairs", mmf_pole_pairs, 1, MAX_POLE_PAIRS)
    start = time.perf_counter()
    key = path = None
    if cache:
        key = _cache.cache_key({"elements": ["motor", "beam"], "eccentricity_order": order, "mmf_pole_pairs": P})
        path = _cache.entry_path(key)
        memo_key = (order, P, str(path))
        if memo_key in _MEMO:
            return _MEMO[memo_key]
        payload = _cache.load_entry(key)
        if payload is not None:
            try:
                functions = {name: ca.Function.deserialize(text) for name, text in payload["casadi"].items()}
                sym = SymbolicResults(payload["sympy"])
                em = _assemble(order, P, functions, sym, "cache", time.perf_counter() - start, str(path))
                _MEMO[memo_key] = em
                return em
            except (RuntimeError, KeyError, TypeError, AttributeError, ValueError) as exc:
                # a corrupt entry (CasADi's deserialize raises RuntimeError; a missing or
                # mistyped part KeyError/TypeError/AttributeError): rebuild, never trust
                warnings.warn(f"motorlink cache entry {path} could not be loaded ({exc}); rebuilding it",
                              RuntimeWarning, stacklevel=2)
    results, functions = derive_element_models(order, P)
    sym = SymbolicResults({k: sp.srepr(v) for k, v in results.items()}, results)
    stored = None
    if cache:
        payload = {"sympy": dict(sym._text), "casadi": {n: f.serialize() for n, f in functions.items()}}
        stored = _cache.store_entry(key, payload)
    em = _assemble(order, P, functions, sym, "derived", time.perf_counter() - start, str(stored) if stored else None)
    if cache:
        _MEMO[(order, P, str(path))] = em
    return em
