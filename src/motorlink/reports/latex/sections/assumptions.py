"""Appendix: the assumptions of the analysis, read from ``docs/assumptions.md`` at run time
(the key ones stated when the docs are not installed)."""
from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from ..blocks import _longtable
from ..format import latex_escape, markdown_to_latex

__all__: list[str] = []


def read_assumptions(root: str | Path | None = None) -> tuple[list[dict[str, str]], str]:
    """Entries of ``docs/assumptions.md`` (or, before the lead merged them,
    ``docs/parts/assumptions-*.md``) of the source tree: ``[{title, paper, says, we_do, why}]``
    and the file(s) they came from (``""`` when none is found)."""
    if root is None:
        root = Path(__file__).resolve().parents[5]
    root = Path(root)
    files: list[Path] = []
    main = root / "docs" / "assumptions.md"
    if main.is_file():
        files = [main]
    elif (root / "docs" / "parts").is_dir():
        files = sorted((root / "docs" / "parts").glob("assumptions-*.md"))
    entries: list[dict[str, str]] = []
    for f in files:
        cur: dict[str, str] | None = None
        key = None
        for line in f.read_text(encoding="utf-8").splitlines():
            if line.startswith("### "):
                cur = {"title": line[4:].strip(), "paper": "", "says": "", "we_do": "", "why": "",
                       "source": f.name}
                entries.append(cur)
                key = None
                continue
            if line.startswith("#"):
                cur, key = None, None
                continue
            if cur is None:
                continue
            m = re.match(r"-\s*(Paper|Says|We do|Why)\s*:\s*(.*)", line)
            if m:
                key = {"Paper": "paper", "Says": "says", "We do": "we_do", "Why": "why"}[m.group(1)]
                cur[key] = m.group(2).strip()
            elif key and line.strip():
                # a Markdown table keeps its lines (it is rendered as a table, not pasted as text)
                cur[key] += ("\n" if line.strip().startswith("|") else " ") + line.strip()
    where = ", ".join(str(f.relative_to(root)) for f in files)
    return entries, where


#: The key assumptions, stated when no docs/assumptions.md is found (an installed package).
KEY_ASSUMPTIONS: tuple[tuple[str, str], ...] = (
    ("Euler–Bernoulli beam (paper note 2)", "the axial strain is u′ − y·w″ over the section, so the links have bending stiffness"),
    ("Poisson ratios (paper note 8)", "v2f = 0.25 and v2m = 0.35 are the Poisson ratios ν of fibre and matrix"),
    ("Fibre data (paper note 9)", "standard T300 constants"),
    ("Section orientation (paper note 10)", "the 5 mm side lies in the plane of motion, I = b·h³/12"),
    ("Crank root (paper note 11)", "the crank is clamped to the motor shaft"),
    ("Motor data (paper note 13)", "F1m, F2m and φ estimated from the ratings"),
    ("Speeds (paper note 14)", "Ω₁ and Ω₀ are inputs (4.8 Hz and 50 Hz in the example)"),
    ("Frozen configuration (paper note 18)", "frequencies over the whole crank cycle; Eq. (34) frozen at one angle"),
)


def _sec_assumptions(result: Any) -> str:
    entries, where = read_assumptions()
    out = [r"\appendix", r"\section{Assumptions}\label{sec:assumptions}"]
    if entries:
        files = ", ".join(r"\texttt{" + latex_escape(w.strip()) + "}" for w in where.split(","))
        out.append(r"{\raggedright " + f"Every reading of the paper and every default this analysis rests on, from "
                   f"{files} (what the paper says, and why, is in the source files).\\par}}")
        rows = []
        for e in entries:
            title = markdown_to_latex(e["title"])
            paper = markdown_to_latex(e["paper"]) if e["paper"] else ""
            rows.append((r"\textbf{" + title + "}" + (r"\newline{\scriptsize " + paper + "}" if paper else ""),
                         markdown_to_latex(e["we_do"] or e["says"])))
        out.append(_longtable("L{4.0cm}L{11.4cm}", ["assumption (paper)", "what motorlink does"], rows,
                              size=r"\scriptsize"))
    else:
        out.append("No \\texttt{docs/assumptions.md} was found next to the package; the key assumptions are:")
        out.append(r"\begin{itemize}")
        for t, v in KEY_ASSUMPTIONS:
            out.append(rf"\item \textbf{{{latex_escape(t)}}}: {latex_escape(v)}.")
        out.append(r"\end{itemize}")
    return "\n".join(out) + "\n"
