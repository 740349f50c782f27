"""LaTeX rendering of the derived quantities (``sympy.latex``).

:func:`element_latex` turns the SymPy results of the motor and beam derivations into a dict of
named LaTeX strings (``T1, N11, N12, T2, N2, m1, k1, k01, K11, K12, K13, Te, m2, k2``);
:func:`matrix_entries_latex` lists the nonzero entries of a (long) matrix so that the report
builder can show its structure plus the entries.
"""
from __future__ import annotations

from typing import Mapping

import sympy as sp

from ..errors import DerivationError

__all__ = ["matrix_entries_latex", "element_latex", "LATEX_NAMES"]

#: name in the result dict -> (key in the SymPy results, LaTeX symbol shown on the left)
LATEX_NAMES: dict[str, tuple[str, str]] = {
    "T1": ("T1", r"T_{1}"),
    "N11": ("N11", r"N_{11}"),
    "N12": ("N12_series", r"N_{12}"),
    "T2": ("T2", r"T_{2}"),
    "N2": ("N2", r"N_{2}"),
    "m1": ("m1", r"\overline{\mathbf{m}}_{1}"),
    "k1": ("k1", r"\overline{\mathbf{k}}_{1}"),
    "k01": ("k01", r"\overline{\mathbf{k}}_{01}"),
    "K11": ("K11", r"\mathbf{K}_{11}"),
    "K12": ("K12", r"\mathbf{K}_{12}"),
    "K13": ("K13", r"\mathbf{K}_{13}"),
    "Te": ("Te", r"T_{e}"),
    "m2": ("m2", r"\overline{\mathbf{m}}_{2}"),
    "k2": ("k2", r"\overline{\mathbf{k}}_{2}"),
}


def matrix_entries_latex(matrix: sp.MatrixBase) -> list[tuple[int, int, str]]:
    """Nonzero entries of ``matrix`` as ``(i, j, latex)`` with 1-based indices (the paper's).

    Symmetric matrices list each off-diagonal pair once (``i <= j``).
    """
    if not isinstance(matrix, sp.MatrixBase):
        raise DerivationError(f"matrix_entries_latex: expected a sympy Matrix, got {type(matrix).__name__}")
    symmetric = matrix.is_square and (matrix - matrix.T).is_zero_matrix
    out = []
    for i in range(matrix.rows):
        for j in range(matrix.cols):
            if symmetric and j < i:
                continue
            entry = matrix[i, j]
            if entry != 0:
                out.append((i + 1, j + 1, sp.latex(entry)))
    return out


def element_latex(results: Mapping[str, sp.Basic]) -> dict[str, str]:
    """``{name: "lhs = latex"}`` for every derived quantity present in ``results``."""
    out = {}
    for name, (key, lhs) in LATEX_NAMES.items():
        if key in results:
            out[name] = f"{lhs} = {sp.latex(results[key])}"
    return out
