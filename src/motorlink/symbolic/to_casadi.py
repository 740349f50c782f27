"""SymPy -> CasADi export: every derived matrix becomes a named ``casadi.Function`` (SX).

The expressions are first reduced with ``sympy.cse`` (common subexpressions computed once),
then translated node by node into CasADi SX (``+``, ``*``, integer/rational powers, ``sqrt``,
``sin``, ``cos``, ``tan``, ``exp``, ``log``, ``Abs``, constants). Complex numbers, undefined
functions and unevaluated integrals/derivatives are refused with a DerivationError.

:class:`NumpyEvaluator` is the fast numeric path from Python: zero-copy evaluation through
``Function.buffer`` into preallocated numpy arrays, optionally batched (``Function.map``) and
JIT-compiled (:func:`jit_compile`, needs a C compiler).

Hands ``casadi.Function`` objects to :mod:`.models` (and through the cache to the rest of
motorlink: the assembly evaluates them numerically, never SymPy).
"""
from __future__ import annotations

from typing import Sequence

import casadi as ca
import numpy as np
import sympy as sp

from ..errors import DerivationError

__all__ = ["sympy_to_casadi", "expression_to_sx", "NumpyEvaluator", "jit_compile"]

_UNARY = {
    sp.sin: ca.sin,
    sp.cos: ca.cos,
    sp.tan: ca.tan,
    sp.exp: ca.exp,
    sp.log: ca.log,
    sp.Abs: ca.fabs,
    sp.sinh: ca.sinh,
    sp.cosh: ca.cosh,
    sp.tanh: ca.tanh,
    sp.asin: ca.asin,
    sp.acos: ca.acos,
    sp.atan: ca.atan,
}


def expression_to_sx(expr: sp.Expr, table: dict[sp.Basic, ca.SX]) -> ca.SX:
    """Translate one SymPy expression into CasADi SX; ``table`` maps symbols (and cse names) to SX."""
    memo: dict[sp.Basic, ca.SX] = {}

    def go(e: sp.Basic) -> ca.SX:
        if e in table:
            return table[e]
        if e in memo:
            return memo[e]
        if e.is_Integer or e.is_Rational or e.is_Float:
            out = ca.SX(float(e))
        elif e is sp.pi:
            out = ca.SX(float(sp.pi))
        elif e is sp.E:
            out = ca.SX(float(sp.E))
        elif e.is_Symbol:
            raise DerivationError(f"symbol {e} is not among the Function inputs")
        elif e.is_Add:
            terms = [go(a) for a in e.args]
            out = terms[0]
            for t in terms[1:]:
                out = out + t
        elif e.is_Mul:
            factors = [go(a) for a in e.args]
            out = factors[0]
            for f in factors[1:]:
                out = out * f
        elif e.is_Pow:
            base, expo = e.args
            b = go(base)
            if expo.is_Integer:
                n = int(expo)
                if n == -1:
                    out = 1 / b
                elif n == 2:
                    out = b * b
                else:
                    out = b ** n
            elif expo == sp.Rational(1, 2):
                out = ca.sqrt(b)
            elif expo == -sp.Rational(1, 2):
                out = 1 / ca.sqrt(b)
            else:
                out = b ** go(expo)
        elif type(e) in _UNARY:
            out = _UNARY[type(e)](go(e.args[0]))
        elif e.has(sp.I) or e.is_number and not e.is_real:
            raise DerivationError(f"complex expression {e} cannot be exported to CasADi")
        else:
            raise DerivationError(f"cannot export {type(e).__name__} ({e}) to CasADi")
        memo[e] = out
        return out

    return go(sp.sympify(expr))


def sympy_to_casadi(
    name: str,
    exprs: Sequence[sp.Expr | sp.MatrixBase],
    inputs: Sequence[sp.Symbol | Sequence[sp.Symbol]],
    input_names: Sequence[str],
    output_names: Sequence[str],
) -> ca.Function:
    """Export SymPy expressions/matrices as one ``casadi.Function`` with named inputs and outputs.

    Parameters
    ----------
    name : str
        Function name.
    exprs : sequence of sympy.Expr or sympy.Matrix
        One entry per output (a scalar gives a 1x1 output, a Matrix keeps its shape).
    inputs : sequence of Symbol or sequence of Symbols
        One entry per input: a Symbol (scalar input) or a sequence of Symbols (column vector).
    input_names, output_names : sequence of str
        Names of the inputs and outputs (same lengths as ``inputs`` and ``exprs``).

    Returns
    -------
    casadi.Function
        SX function evaluating the expressions after common-subexpression elimination.

    Raises
    ------
    DerivationError
        On mismatched lengths, symbols that are not inputs, or untranslatable expressions.
    """
    if len(inputs) != len(input_names):
        raise DerivationError(f"{name}: {len(inputs)} inputs but {len(input_names)} input names")
    if len(exprs) != len(output_names):
        raise DerivationError(f"{name}: {len(exprs)} outputs but {len(output_names)} output names")
    table: dict[sp.Basic, ca.SX] = {}
    sx_inputs = []
    for inp, label in zip(inputs, input_names):
        if isinstance(inp, sp.Symbol):
            v = ca.SX.sym(label)
            table[inp] = v
        else:
            syms = list(inp)
            v = ca.SX.sym(label, len(syms))
            for k, s in enumerate(syms):
                table[s] = v[k]
        sx_inputs.append(v)
    matrices = [sp.Matrix(e) if isinstance(e, sp.MatrixBase) else sp.Matrix([[sp.sympify(e)]]) for e in exprs]
    flat = [entry for m in matrices for entry in m]
    if any(entry.has(sp.Integral, sp.Derivative) for entry in flat):
        raise DerivationError(f"{name}: unevaluated integral or derivative cannot be exported")
    replacements, reduced = sp.cse(flat, symbols=sp.numbered_symbols("_cse"), optimizations="basic")
    for sym, sub in replacements:
        table[sym] = expression_to_sx(sub, table)
    values = [expression_to_sx(r, table) for r in reduced]
    outputs, k = [], 0
    for m in matrices:
        rows, cols = m.shape
        out = ca.SX.zeros(rows, cols)
        for i in range(rows):
            for j in range(cols):
                out[i, j] = values[k]
                k += 1
        outputs.append(out)
    return ca.Function(name, sx_inputs, outputs, list(input_names), list(output_names))


def jit_compile(function: ca.Function, flags: Sequence[str] = ("-O2",)) -> ca.Function:
    """A JIT-compiled copy of an SX ``function`` (CasADi ``jit`` with the system C compiler).

    Raises
    ------
    DerivationError
        If no C compiler is available or compilation fails (the message says so).
    """
    ins = [ca.SX.sym(name, function.sparsity_in(k)) for k, name in enumerate(function.name_in())]
    try:
        return ca.Function(function.name(), ins, function.call(ins), function.name_in(), function.name_out(),
                           {"jit": True, "compiler": "shell", "jit_options": {"flags": list(flags)}})
    except RuntimeError as exc:
        raise DerivationError(f"JIT compilation of {function.name()} failed (is a C compiler installed?): {exc}") from exc


class NumpyEvaluator:
    """Zero-copy numpy evaluation of a CasADi Function, optionally batched and JIT-compiled.

    ``NumpyEvaluator(f)(*scalars)`` returns a tuple of dense numpy arrays (one per output,
    shape ``(rows, cols)``); with ``batch=N`` every input is a length-N array and each output
    has shape ``(N, rows, cols)``. Inputs and outputs live in preallocated buffers
    (``Function.buffer``), so a call costs about a microsecond plus the evaluation itself;
    the returned arrays are copies unless ``copy=False``.

    Parameters
    ----------
    function : casadi.Function
        A Function with scalar inputs (e.g. ``em.beam.stiffness``).
    batch : int
        Number of parameter sets per call (``Function.map``), default 1.
    jit : bool
        JIT-compile first (:func:`jit_compile`), default False.
    """

    def __init__(self, function: ca.Function, batch: int = 1, *, jit: bool = False) -> None:
        if not isinstance(batch, int) or batch < 1:
            raise DerivationError(f"NumpyEvaluator batch = {batch!r}: must be an integer >= 1")
        for k in range(function.n_in()):
            if function.numel_in(k) != 1:
                raise DerivationError(f"NumpyEvaluator: input {function.name_in(k)} of {function.name()} is not scalar")
        f = jit_compile(function) if jit else function
        if batch > 1:
            f = f.map(batch)
        self.function = function
        self.batch = batch
        self._buffer, self._trigger = f.buffer()
        self._args = [np.zeros(batch) for _ in range(function.n_in())]
        self._shapes = [(function.size1_out(k), function.size2_out(k)) for k in range(function.n_out())]
        dense = [ca.densify(ca.DM(function.sparsity_out(k))).sparsity() for k in range(function.n_out())]
        self._dense = all(function.sparsity_out(k) == dense[k] for k in range(function.n_out()))
        if not self._dense:
            raise DerivationError(f"NumpyEvaluator: {function.name()} has sparse outputs; densify them first")
        self._res = [np.zeros(r * c * batch) for r, c in self._shapes]
        for k, a in enumerate(self._args):
            self._buffer.set_arg(k, memoryview(a))
        for k, r in enumerate(self._res):
            self._buffer.set_res(k, memoryview(r))

    def __call__(self, *args, copy: bool = True) -> tuple[np.ndarray, ...]:
        """Evaluate; ``args`` are scalars (``batch == 1``) or length-``batch`` arrays."""
        if len(args) != len(self._args):
            raise DerivationError(f"{self.function.name()} takes {len(self._args)} inputs "
                                  f"({', '.join(self.function.name_in())}), got {len(args)}")
        for k, (dst, src) in enumerate(zip(self._args, args)):
            dst[...] = src
        self._trigger()
        out = []
        for (rows, cols), res in zip(self._shapes, self._res):
            if self.batch == 1:
                view = res.reshape(cols, rows).T
            else:  # column-major rows x (cols * batch)
                view = res.reshape(self.batch, cols, rows).transpose(0, 2, 1)
            out.append(view.copy() if copy else view)
        return tuple(out)
