"""Building blocks of the report's sections: figures, stage boxes, long tables, matrix entries.

Each returns LaTeX source; a stage that was not computed, or a figure that was not drawn,
becomes a ``\\notcomputed{...}`` box (defined in ``templates/preamble.tex``).
"""
from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import sympy as sp

from .format import fit_math, latex_escape, visible_width

__all__: list[str] = []


def _notcomputed(reason: str) -> str:
    return r"\notcomputed{" + latex_escape(reason) + "}\n"


def _figure(result: Any, name: str, caption: str, label: str | None = None, width: str = r"\linewidth",
            height: str = r"0.42\textheight") -> str:
    stem = result.figures.get(name)
    if stem is None:
        return _notcomputed(f"figure {name} was not drawn")
    rel = Path(stem).relative_to(result.out_dir).as_posix()
    ext = "pdf" if "pdf" in getattr(result, "figure_formats", ("pdf",)) else "png"  # what was written
    lab = rf"\label{{{label}}}" if label else ""
    return (f"\\begin{{figure}}[tbp]\n\\centering\n\\includegraphics[width={width},height={height},keepaspectratio]{{{rel}.{ext}}}\n"
            f"\\caption{{{caption}}}{lab}\n\\end{{figure}}\n")


def _stage_box(result: Any, name: str) -> str | None:
    try:
        rec = result.stage(name)
    except KeyError:
        return _notcomputed(f"stage {name} did not run")
    if rec.ok:
        return None
    return _notcomputed(f"{rec.title}: {rec.reason}")


def _longtable(spec: str, header: Sequence[str], rows: Iterable[Sequence[str]], caption: str = "",
               label: str = "", size: str = r"\small") -> str:
    head = " & ".join(header) + r" \\"
    out = ["{" + size, f"\\begin{{longtable}}{{{spec}}}"]
    if caption:
        out.append(f"\\caption{{{caption}}}" + (f"\\label{{{label}}}" if label else "") + r"\\")
    out += [r"\toprule", head, r"\midrule", r"\endfirsthead", r"\toprule", head, r"\midrule", r"\endhead",
            r"\bottomrule", r"\endfoot"]
    for r in rows:
        out.append(" & ".join(r) + r" \\")
    out += [r"\end{longtable}", "}"]
    return "\n".join(out) + "\n"


def _entries_table(M: Any, name: str, names: dict | None = None, caption: str = "") -> str:
    sym = M.is_square and (M - M.T).is_zero_matrix
    cells = []
    for i in range(M.rows):
        for j in range(M.cols):
            if sym and j < i:
                continue
            e = M[i, j]
            if e != 0:
                cells.append((i + 1, j + 1, sp.latex(e, symbol_names=names or {})))
    widest = max((visible_width(t) for _, _, t in cells), default=0)
    per_row = 4 if widest <= 11 else (2 if widest <= 28 else 1)
    pattern = _pattern(M)
    symnote = r", symmetric: entries with $i\le j$ listed" if sym else ""
    nnz = sum(1 for x in M if x != 0)
    text = (f"Structure of ${name}$ ({M.rows}$\\times${M.cols}, {nnz} nonzero entries{symnote}):\n"
            f"\\[ {pattern} \\]\n")
    if per_row == 1:
        rows = [(f"$({i},{j})$", fit_math(t, width=80, box=r"13.5cm")) for i, j, t in cells]
        spec, head = "lL{13.8cm}", ["$(i,j)$", "entry"]
    else:
        colw = {4: 2.5, 2: 6.3}[per_row]
        rows = []
        for k in range(0, len(cells), per_row):
            row = []
            for i, j, t in cells[k:k + per_row]:
                row += [f"$({i},{j})$", fit_math(t, width=4.5 * colw, box=f"{colw - 0.1:.1f}cm")]
            row += [""] * (2 * per_row - len(row))
            rows.append(row)
        spec = ("l" + f"L{{{colw}cm}}") * per_row
        head = ["$(i,j)$", "entry"] * per_row
    return (text + r"{\renewcommand{\arraystretch}{1.7}" + "\n"
            + _longtable(spec, head, rows, caption=caption, size=r"\small") + "}\n")


def _pattern(M: Any) -> str:
    rows = []
    for i in range(M.rows):
        rows.append(" & ".join(r"\bullet" if M[i, j] != 0 else r"\cdot" for j in range(M.cols)))
    return r"\left[\begin{array}{" + "c" * M.cols + "}" + r" \\ ".join(rows) + r"\end{array}\right]"
