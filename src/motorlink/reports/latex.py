"""The derivation report of ``motorlink analyze``: LaTeX source, compilation, checks.

:func:`build_report` turns an :class:`~motorlink.reports.analyze.AnalysisResult` into a
readable LaTeX document: the design and its assumptions (``docs/assumptions.md`` read at
run time), the energies T1, N11, N12 (Eq. 1-4), T2, N2 (Eq. 8-14) and the element
matrices (Eq. 7, 16) as derived by SymPy, the assembled system (Eq. 17-20, 28-34), the
modal equations (Eq. 35-36) with the design's numbers, the frequency factors and
resonance cases (Eq. 37), the multiple-scales solvability conditions and
frequency-response relations, the numerical results and figures, and the paper's
published frequencies beside ours. Static text lives in ``reports/templates/*.tex``
(``string.Template``). Long expressions are split over lines (``aligned``) or scaled to
the line width; long matrices are shown by their nonzero entries. :func:`compile_pdf`
runs pdflatex (twice) and :func:`overfull_boxes` reads the log. It only reads results.
"""
from __future__ import annotations

import math
import re
import shutil
import string
import subprocess
import unicodedata
from datetime import datetime, timezone
from importlib import resources
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from ..perturbation.resonance import relation_latex

__all__ = [
    "latex_escape",
    "markdown_to_latex",
    "load_template",
    "read_assumptions",
    "math_display",
    "fit_math",
    "visible_width",
    "build_report",
    "write_report",
    "find_latex",
    "compile_pdf",
    "overfull_boxes",
    "latex_errors",
    "latex_document",
    "design_mms_latex",
    "case_title_latex",
]

#: Width of a display line in "visible characters" before it is split or scaled.
LINE_WIDTH = 72
#: Resonance conditions shown in the report's ranked table (the rest are summarised).
RANKED_TOP = 12

_SPECIALS = {
    "\\": r"\textbackslash{}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
    "<": r"\textless{}",
    ">": r"\textgreater{}",
    "|": r"\textbar{}",
    '"': r"\textquotedbl{}",
}

# characters of the docs and design names that pdflatex (utf8, T1) cannot set by itself
_UNICODE = {
    "α": r"$\alpha$", "β": r"$\beta$", "γ": r"$\gamma$", "δ": r"$\delta$", "ε": r"$\varepsilon$", "ζ": r"$\zeta$",
    "η": r"$\eta$", "θ": r"$\theta$", "κ": r"$\kappa$", "λ": r"$\lambda$", "μ": r"$\mu$", "ν": r"$\nu$",
    "ξ": r"$\xi$", "π": r"$\pi$", "ρ": r"$\rho$", "σ": r"$\sigma$", "τ": r"$\tau$", "φ": r"$\varphi$",
    "ϕ": r"$\phi$", "χ": r"$\chi$", "ψ": r"$\psi$", "ω": r"$\omega$", "Γ": r"$\Gamma$", "Δ": r"$\Delta$",
    "Θ": r"$\Theta$", "Λ": r"$\Lambda$", "Ξ": r"$\Xi$", "Π": r"$\Pi$", "Σ": r"$\Sigma$", "Φ": r"$\Phi$",
    "Ψ": r"$\Psi$", "Ω": r"$\Omega$", "∂": r"$\partial$", "∫": r"$\int$", "∑": r"$\sum$", "√": r"$\surd$",
    "≈": r"$\approx$", "≠": r"$\neq$", "≤": r"$\leq$", "≥": r"$\geq$", "±": r"$\pm$", "∓": r"$\mp$",
    "×": r"$\times$", "·": r"$\cdot$", "⋅": r"$\cdot$", "→": r"$\rightarrow$", "←": r"$\leftarrow$",
    "↔": r"$\leftrightarrow$", "⇒": r"$\Rightarrow$", "∞": r"$\infty$", "∈": r"$\in$", "∝": r"$\propto$",
    "−": r"$-$", "′": r"$'$", "″": r"$''$", "°": r"\textdegree{}", "²": r"\textsuperscript{2}",
    "³": r"\textsuperscript{3}", "¹": r"\textsuperscript{1}", "⁴": r"\textsuperscript{4}", "⁻": r"\textsuperscript{-}",
    "⁰": r"\textsuperscript{0}", "₀": r"\textsubscript{0}", "₁": r"\textsubscript{1}", "₂": r"\textsubscript{2}",
    "₃": r"\textsubscript{3}", "ᵀ": r"\textsuperscript{T}", "̄": "", "̇": "", "–": "--", "—": "---",
    "…": r"\dots{}", "‘": "`", "’": "'", "“": "``", "”": "''", "≡": r"$\equiv$", "∼": r"$\sim$", "∘": r"$\circ$",
    "⊗": r"$\otimes$", "√": r"$\surd$", "∆": r"$\Delta$", "µ": r"$\mu$", "†": r"\dag{}", "✓": "ok",
    "÷": r"$\div$", "½": r"$\tfrac12$", "¼": r"$\tfrac14$", "⁺": r"\textsuperscript{+}", "ʹ": "'", "\u00a0": "~",
}


def latex_escape(text: Any) -> str:
    """``text`` safe for LaTeX text mode: the ten specials escaped, Greek and math symbols
    mapped to math mode, other non-ASCII characters shown as ``[U+XXXX]`` (never dropped)."""
    out = []
    for ch in str(text):
        if ch in _SPECIALS:
            out.append(_SPECIALS[ch])
        elif ord(ch) < 128:
            out.append(ch if ch.isprintable() or ch in "\n\t" else f"[U+{ord(ch):04X}]")
        elif ch in _UNICODE:
            out.append(_UNICODE[ch])
        elif 0xC0 <= ord(ch) <= 0x17F and ch not in "×÷":
            out.append(ch)  # accented Latin letters: set by inputenc utf8 with T1 fonts
        else:
            base = unicodedata.normalize("NFKD", ch)
            if base and all(ord(c) < 128 for c in base) and base.isprintable():
                out.append(latex_escape(base))
            else:
                out.append(f"[U+{ord(ch):04X}]")
    return "".join(out)


def markdown_to_latex(text: str) -> str:
    """Markdown of the docs to escaped LaTeX: inline ```code```, ``**bold**``, and tables
    (lines ``| a | b |`` with a ``|---|`` rule under the header) as a ``tabular``."""
    lines = text.split("\n")
    if any(ln.startswith("|") for ln in lines):
        out, block = [], []
        for ln in lines + [""]:
            if ln.startswith("|"):
                block.append(ln)
                continue
            if block:
                out.append(_markdown_table(block))
                block = []
            if ln:
                out.append(_markdown_inline(ln))
        return " ".join(out)
    return _markdown_inline(text)


def _markdown_table(rows: list[str]) -> str:
    cells = [[c.strip() for c in re.sub(r"^\s*\||\|\s*$", "", r).split("|")] for r in rows]
    head, body = cells[0], [r for r in cells[1:] if not all(re.fullmatch(r":?-{3,}:?", c) for c in r if c)]
    while head and not head[-1]:
        head = head[:-1]
    n = max(len(head), 1)
    fmt = lambda r: " & ".join(_markdown_inline(c) for c in (r + [""] * n)[:n]) + r" \\"  # noqa: E731
    col = f"p{{{10.6 / n:.2f}cm}}"  # wrapping columns that fit the cell of the assumptions table
    return ("{\\begin{tabular}{@{}" + col * n + "@{}}\\toprule " + fmt(head) + " \\midrule "
            + " ".join(fmt(r) for r in body) + " \\bottomrule\\end{tabular}}")


def _markdown_inline(text: str) -> str:
    parts = re.split(r"(`[^`]*`)", text)
    out = []
    for p in parts:
        if p.startswith("`") and p.endswith("`") and len(p) >= 2:
            out.append(r"\texttt{" + latex_escape(p[1:-1]) + "}")
            continue
        q = re.split(r"(\*\*[^*]+\*\*)", p)
        for s in q:
            if s.startswith("**") and s.endswith("**") and len(s) > 4:
                out.append(r"\textbf{" + latex_escape(s[2:-2]) + "}")
            else:
                out.append(latex_escape(s))
    return "".join(out)


def load_template(name: str) -> string.Template:
    """A template of ``motorlink/reports/templates`` (``string.Template``, ``$name`` fields)."""
    text = resources.files("motorlink.reports").joinpath("templates", name).read_text(encoding="utf-8")
    return string.Template(text)


# ------------------------------------------------------------------------------------ math
_CMD_WIDTH0 = {"left", "right", "big", "Big", "bigg", "Bigg", "displaystyle", "limits", "mathrm", "mathbf",
               "operatorname", "overline", "boldsymbol", "quad", "qquad", ",", ";", "!", " ", "tfrac", "dfrac"}


_FUNCS = {"cos": 3.2, "sin": 3.0, "tan": 3.2, "exp": 3.2, "log": 3.0, "ln": 2.0, "int": 1.6, "sum": 2.0,
          "cdot": 0.6, "partial": 1.2, "infty": 1.5, "ldots": 2.0, "dots": 2.0, "cdots": 2.0}


def visible_width(tex: str) -> float:
    """A rough width of LaTeX math in characters (fractions count their wider part,
    scripts 0.7, commands one character), for deciding where to break lines."""

    def group(s: str, i: int) -> tuple[str, int]:
        # s[i] == "{": return the content and the index after the closing brace
        depth, j = 0, i
        while j < len(s):
            if s[j] == "{":
                depth += 1
            elif s[j] == "}":
                depth -= 1
                if depth == 0:
                    return s[i + 1:j], j + 1
            j += 1
        return s[i + 1:], len(s)

    def arg(s: str, i: int) -> tuple[str, int]:
        while i < len(s) and s[i] == " ":
            i += 1
        if i < len(s) and s[i] == "{":
            return group(s, i)
        if i < len(s) and s[i] == "\\":
            m = re.match(r"\\([A-Za-z]+|.)", s[i:])
            return m.group(0), i + len(m.group(0))
        return s[i:i + 1], i + 1

    def width(s: str) -> float:
        w, i = 0.0, 0
        while i < len(s):
            ch = s[i]
            if ch == "\\":
                m = re.match(r"\\([A-Za-z]+|.)", s[i:])
                name = m.group(1)
                i += len(m.group(0))
                if name in ("frac", "tfrac", "dfrac"):
                    a, i = arg(s, i)
                    b, i = arg(s, i)
                    w += max(width(a), width(b)) + 0.5
                elif name in ("sqrt",):
                    a, i = arg(s, i)
                    w += width(a) + 1
                elif name in ("text", "mathrm", "texttt", "operatorname"):
                    a, i = arg(s, i)
                    w += 0.8 * len(a)
                elif name in _CMD_WIDTH0:
                    continue
                elif name in _FUNCS:
                    w += _FUNCS[name]
                else:
                    w += 1.0
            elif ch in "^_":
                a, i = arg(s, i + 1)
                w += 0.7 * width(a)
            elif ch == "{":
                a, i = group(s, i)
                w += width(a)
            elif ch in " }&":
                i += 1
            else:
                w += 1.0
                i += 1
        return w

    return width(tex)


def fit_math(tex: str, *, width: float = LINE_WIDTH, box: str = r"\linewidth", display: bool = True) -> str:
    """``$tex$`` as is when it fits ``width`` characters, else scaled to ``box``."""
    ds = r"\displaystyle " if display else ""
    if visible_width(tex) <= width:
        return f"${ds}{tex}$"
    return r"\resizebox{" + box + r"}{!}{$" + ds + tex + "$}"


def _terms_latex(expr: Any, names: dict | None) -> list[str]:
    import sympy as sp

    terms = sp.Add.make_args(expr) if isinstance(expr, sp.Add) else (expr,)
    if isinstance(expr, sp.Add):
        # the printer's order, so that the split lines read like sympy.latex(expr)
        try:
            terms = expr.as_ordered_terms()
        except Exception:  # noqa: BLE001
            pass
    return [sp.latex(t, symbol_names=names or {}) for t in terms]


def math_display(lhs: str, expr: Any, *, tag: str | None = None, names: dict | None = None,
                 width: float = LINE_WIDTH) -> str:
    """A displayed equation ``lhs = expr`` with the paper's equation number ``tag``.

    A sum is split over aligned lines of at most ``width`` visible characters; a single
    term (or a non-sum) wider than that is scaled to the line width, never cut off.
    ``expr`` is a SymPy expression or a LaTeX string.
    """
    tag_tex = rf"\tag{{{tag}}}" if tag else r"\notag"
    if isinstance(expr, str):
        terms = [expr]
    else:
        terms = _terms_latex(expr, names)
    lhs_w = visible_width(lhs) + 2
    lines: list[list[str]] = [[]]
    cur = lhs_w
    for t in terms:
        tw = visible_width(t) + 2
        if lines[-1] and cur + tw > width:
            lines.append([])
            cur = 4
        lines[-1].append(t)
        cur += tw
    if len(lines) == 1:
        body = _join_terms(lines[0])
        full = f"{lhs} = {body}"
        if visible_width(full) <= width + 6:
            return f"\\begin{{equation}}\n{full}{tag_tex}\n\\end{{equation}}\n"
        return (f"\\begin{{equation}}\n\\resizebox{{0.88\\linewidth}}{{!}}{{$\\displaystyle {full}$}}{tag_tex}\n"
                f"\\end{{equation}}\n")
    rows = []
    for k, ln in enumerate(lines):
        body = _join_terms(ln, leading=k > 0)
        if visible_width(body) > width + 6:
            body = (r"{}+{}" if k > 0 and not body.lstrip().startswith("-") else "") + \
                r"\resizebox{0.8\linewidth}{!}{$\displaystyle " + _join_terms(ln) + "$}"
        rows.append((f"{lhs} &= " if k == 0 else r"&\quad ") + body)
    return ("\\begin{equation}\n\\begin{aligned}\n" + " \\\\\n".join(rows) + f"\n\\end{{aligned}}{tag_tex}\n"
            "\\end{equation}\n")


def _join_terms(terms: Sequence[str], leading: bool = False) -> str:
    out = ""
    for k, t in enumerate(terms):
        t = t.strip()
        if t.startswith("-"):
            out += f" {t}" if out or leading else t
        else:
            out += f" + {t}" if out or leading else t
    return out.strip()


# ------------------------------------------------------------------------------ assumptions
def read_assumptions(root: str | Path | None = None) -> tuple[list[dict[str, str]], str]:
    """Entries of ``docs/assumptions.md`` (or, before the lead merged them,
    ``docs/parts/assumptions-*.md``) of the source tree: ``[{title, paper, says, we_do, why}]``
    and the file(s) they came from (``""`` when none is found)."""
    if root is None:
        root = Path(__file__).resolve().parents[3]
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


# ------------------------------------------------------------------------------- the report
def _fmt(x: float, digits: int = 4) -> str:
    """A number for a table cell (math mode, ×10^k for large/small)."""
    if x is None or not np.isfinite(x):
        return "--"
    if x == 0:
        return "$0$"
    e = int(math.floor(math.log10(abs(x))))
    if -3 <= e < digits:  # plain digits; otherwise always m x 10^e (one format in every table and matrix)
        return f"${x:.{digits}g}$"
    m = x / 10 ** e
    return f"${m:.{max(digits - 1, 1)}f}\\times10^{{{e}}}$"


def _file(name: str) -> str:
    """A file name in typewriter type that may break after each ``/`` and ``_``."""
    return r"\texttt{" + latex_escape(name).replace("/", r"/\allowbreak{}").replace(r"\_", r"\_\allowbreak{}") + "}"


def _notcomputed(reason: str) -> str:
    return r"\notcomputed{" + latex_escape(reason) + "}\n"


def _figure(result: Any, name: str, caption: str, label: str | None = None, width: str = r"\linewidth",
            height: str = r"0.42\textheight") -> str:
    stem = result.figures.get(name)
    if stem is None:
        return _notcomputed(f"figure {name} was not drawn")
    rel = Path(stem).relative_to(result.out_dir).as_posix()
    lab = rf"\label{{{label}}}" if label else ""
    return (f"\\begin{{figure}}[tbp]\n\\centering\n\\includegraphics[width={width},height={height},keepaspectratio]{{{rel}.pdf}}\n"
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


def _sec_design(result: Any) -> str:
    d = result.design
    lk = d.linkage
    link = next(iter(d.links.values()))
    mat = link.material
    m = d.motor
    rows = [
        ("links (crank, coupler, rocker, frame)",
         f"{lk.crank.length * 1e3:.1f}, {lk.coupler.length * 1e3:.1f}, {lk.rocker.length * 1e3:.1f}, "
         f"{lk.frame_length * 1e3:.1f} mm"),
        ("section", f"{link.width * 1e3:.1f} × {link.thickness * 1e3:.1f} mm ({link.bending_side} side in the plane "
                    "of motion)"),
        ("braid angles", f"α = {math.degrees(mat.braid_angle):.1f}°, β = {math.degrees(mat.braid_angle_beta):.1f}°"),
        ("fibre / matrix", f"{mat.fibre.name} / {mat.matrix.name}, V_f = {mat.fibre_volume_fraction:.2f}, "
                           f"{mat.micromechanics}"),
        ("motor", f"{m.rated_power / 1e3:.3g} kW, p = {m.pole_pairs}, s = {m.slip:.3f}, F1m = {m.stator_mmf:.1f} A, "
                  f"F2m = {m.rotor_mmf:.1f} A, φ = {math.degrees(m.current_phase):.2f}°"),
        ("speeds", f"Ω1 = {d.operating.crank_speed * 60 / (2 * math.pi):.1f} rpm "
                   f"({d.operating.crank_speed / (2 * math.pi):.3f} Hz), Ω0 = {d.magnetic_frequency / (2 * math.pi):.3f} Hz"),
        ("mesh", f"{d.mesh.crank}-{d.mesh.coupler}-{d.mesh.rocker} beam elements, eccentricity series order "
                 f"{d.options.eccentricity_order}"),
        ("damping", f"{d.options.damping_kind}, ξ = {d.options.damping_ratio:g}"),
        ("self-excitation harmonics", f"N = {d.options.fourier_terms}"),
    ]
    out = [r"\section{The design}\label{sec:design}"]
    desc = getattr(d, "description", "")
    out.append(f"Design \\texttt{{{latex_escape(d.name)}}}" + (f": {latex_escape(desc)}." if desc else "."))
    out.append(r"\begin{center}\small\begin{tabular}{L{5cm}L{10.5cm}}\toprule")
    for k, v in rows:
        out.append(f"{latex_escape(k)} & {latex_escape(v)} \\\\")
    out.append(r"\bottomrule\end{tabular}\end{center}")
    out.append(r"\paragraph{Key readings of the paper.} (All of them, with what the paper says and why, in "
               r"Appendix~\ref{sec:assumptions}; ``paper note~$N$'' cites the numbered reading notes of the paper "
               r"shipped as \texttt{docs/paper\_notes.md}.)")
    out.append(r"\begin{itemize}\small")
    for t, v in KEY_ASSUMPTIONS:
        out.append(rf"\item \textbf{{{latex_escape(t)}}}: {latex_escape(v)}.")
    out.append(r"\end{itemize}")
    # stage table
    out.append(r"\paragraph{What was computed.}")
    srows = []
    for s in result.stages:
        st = r"\textcolor{green!40!black}{ok}" if s.ok else r"\textcolor{red!60!black}{not computed}"
        srows.append((latex_escape(s.title), st, f"{s.seconds:.2f}", latex_escape(s.reason or s.details)
                      if not s.ok else latex_escape(s.details[:140])))
    out.append(_longtable("L{5.2cm}lrL{6.8cm}", ["stage", "status", "s", "result / reason"], srows,
                          size=r"\footnotesize"))
    out.append(f"Analysis run time {result.seconds:.1f} s before the report ({'quick settings: ' if result.quick else 'full settings: '}"
               f"crank angles every {result.headline['settings']['crank_angle_step_deg']:g} deg).")
    return "\n".join(out) + "\n"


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


def _sec_material(result: Any) -> str:
    out = [r"\section{Effective braided-composite properties}\label{sec:material}"]
    box = _stage_box(result, "material")
    if box:
        return out[0] + "\n" + box
    out.append("Fibre and matrix give the unidirectional lamina (micromechanics); its stiffness "
               r"$\mathbf C$ (the inverse of the compliance, paper note~1, cf.\ Eq.~10) is rotated to each of the four "
               r"yarn directions ($\pm\alpha$, $\pm\beta$) and averaged (cf.\ Eq.~11--14). The beam uses "
               r"$E_x = 1/\bar S_{11}$, $EA$, $EI$ with $I=bh^3/12$ and $\rho A$.")
    rows = []
    for r in result.data["material_rows"]:
        rows.append((latex_escape(r["link"]), _fmt(r["E_x_gpa"]), _fmt(r["G_xz_gpa"]), _fmt(r["density_kg_m3"], 5),
                     _fmt(r["EA_n"]), _fmt(r["EI_nm2"]), _fmt(r["rhoA_kg_m"])))
    out.append(_longtable("lrrrrrr", ["link", r"$E_x$ [GPa]", r"$G_{xz}$ [GPa]", r"$\rho$ [kg/m$^3$]", r"$EA$ [N]",
                                       r"$EI$ [N\,m$^2$]", r"$\rho A$ [kg/m]"], rows,
                          caption="Effective properties of the links.", label="tab:material"))
    eff = next(iter(result.data["material"].values()))
    C = np.asarray(eff.stiffness) / 1e9
    body = r" \\ ".join(" & ".join(f"{x:.3f}" if abs(x) > 1e-9 * np.abs(C).max() else "0" for x in row) for row in C)
    out.append(r"The averaged stiffness of the first link [GPa] (Voigt order $x,y,z,yz,xz,xy$):")
    out.append(r"\[ \bar{\mathbf C} = \left[\begin{array}{rrrrrr}" + body + r"\end{array}\right] \]")
    for name in result.figures:
        if name.startswith("material_"):
            link = name.split("_", 1)[1]
            out.append(_figure(result, name, f"Effective moduli of the {latex_escape(link)} material against the "
                                             r"braid angle $\alpha$ (this design marked).", width=r"0.75\linewidth"))
    return "\n".join(out) + "\n"


def _entries_table(M: Any, name: str, names: dict | None = None, caption: str = "") -> str:
    import sympy as sp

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


def _sec_elements(result: Any) -> str:
    out = [r"\section{Element models derived by SymPy}\label{sec:elements}"]
    box = _stage_box(result, "elements")
    if box:
        return out[0] + "\n" + box
    em = result.data["elements"]
    S = em.sympy
    out.append(f"The energies are written with the paper's shape functions and integrated exactly by SymPy "
               f"(eccentricity series order {em.order}, MMF space harmonic $P={em.mmf_pole_pairs}$); Lagrange's "
               r"equations (Eq.~6, 15) give the element matrices, exported to CasADi Functions "
               f"(models {latex_escape(em.source)}).")
    out.append(r"\subsection{Motor element (Section 2.1)}")
    out.append(r"Kinetic energy of the shaft and rotor:")
    out.append(math_display("T_{1}", S["T1"], tag="1"))
    out.append(r"Elastic energy of the shaft (bending in $Y$, $Z$ and torsion):")
    out.append(math_display("N_{11}", S["N11"], tag="2"))
    out.append(r"Air-gap magnetic energy, the permeance expanded in the eccentricity $\varepsilon_1=e/\sigma$ "
               r"to the series order (cf.\ Eq.~3--4, paper note~5):")
    out.append(math_display("N_{12}", S["N12_series"], tag="3"))
    if "N12" in S:
        out.append(r"Integrated over the air gap:")
        out.append(math_display("N_{12}", S["N12"], tag="4"))
    out.append(r"The motor element, $\mathbf u_1=(u_1,u_2,u_3,u_4)^{\mathrm T}$ "
               r"(rotor centre in $Y$, $Z$; torsion at the right bearing and at the output):")
    out.append(r"\begin{equation}\overline{\mathbf m}_1\ddot{\mathbf u}_1+\left(\overline{\mathbf k}_1+"
               r"\overline{\mathbf k}_{01}\right)\mathbf u_1=\overline{\mathbf f}_1+\overline{\mathbf q}_1-"
               r"\overline{\mathbf m}_1\ddot{\mathbf u}_{1r}\tag{7}\end{equation}")
    for key, tex, cap in (("m1", r"\overline{\mathbf m}_1", "Mass matrix of the motor element (Eq. 7, Appendix)."),
                          ("k1", r"\overline{\mathbf k}_1", "Shaft stiffness of the motor element (Eq. 7, Appendix)."),
                          ("K11", r"\mathbf K_{11}", r"Constant part of the magnetic stiffness (Eq.~33)."),
                          ("K12", r"\mathbf K_{12}", r"$\cos(\Omega_0 t)$ part of the magnetic stiffness (Eq.~33)."),
                          ("K13", r"\mathbf K_{13}", r"$\sin(\Omega_0 t)$ part of the magnetic stiffness (Eq.~33).")):
        if key in S:
            out.append(_entries_table(S[key], tex, caption=cap))
    if "Te" in S:
        out.append(r"Electromagnetic torque $T_e=\partial N_{12}/\partial\varphi_1$ at steady rotation "
                   r"(cf.\ Eq.~22--23; not divided by $J_0$, paper note~6):")
        out.append(math_display("T_{e}", S["Te"], tag="23"))
    out.append(r"\subsection{Braided beam element (Section 2.2)}")
    out.append(r"Kinetic and elastic energy of an element of length $l_2$, local DOFs "
               r"$\mathbf u_2=(u_a,w_a,\theta_a,\kappa_a,u_b,w_b,\theta_b,\kappa_b)^{\mathrm T}$ "
               r"(Euler--Bernoulli strain $\varepsilon_x=u'-y\,w''$, paper note~2; no $\tfrac12$ in $\mathbf k_2$, item~3):")
    out.append(math_display("T_{2}", S["T2"], tag="8"))
    out.append(math_display("N_{2}", S["N2"], tag="14"))
    out.append(r"\begin{equation}\overline{\mathbf m}_2\ddot{\mathbf u}_2+\overline{\mathbf k}_2\mathbf u_2="
               r"\overline{\mathbf f}_2+\overline{\mathbf q}_2-\overline{\mathbf m}_2\ddot{\mathbf u}_{2r}\tag{16}"
               r"\end{equation}")
    for key, tex, cap in (("m2", r"\overline{\mathbf m}_2", "Mass matrix of the beam element (Eq. 16)."),
                          ("k2", r"\overline{\mathbf k}_2", "Stiffness matrix of the beam element (Eq. 16).")):
        if key in S:
            out.append(_entries_table(S[key], tex, caption=cap))
    # numbers
    nums = result.data.get("element_numbers", {})
    if nums:
        out.append(r"\paragraph{With the design's numbers.} Motor element (SI units):")
        for key, tex in (("m1", r"\overline{\mathbf m}_1"), ("k1", r"\overline{\mathbf k}_1"),
                         ("K11", r"\mathbf K_{11}")):
            A = nums[key]
            body = r" \\ ".join(" & ".join(_fmt(x)[1:-1] if x != 0 else "0" for x in row) for row in A)
            out.append(rf"\[ {tex} = \left[\begin{{array}}{{rrrr}}{body}\end{{array}}\right] \]")
    beams = result.data.get("beam_numbers", {})
    if beams:
        rows = [(latex_escape(k), _fmt(le * 1e3), _fmt(mb[0, 0]), _fmt(kb[0, 0]), _fmt(kb[1, 1]))
                for k, (le, mb, kb) in beams.items()]
        out.append(_longtable("lrrrr", ["link", r"$l_2$ [mm]", r"$(\overline{\mathbf m}_2)_{11}$ [kg]",
                                        r"$(\overline{\mathbf k}_2)_{11}=EA/l_2$ [N/m]",
                                        r"$(\overline{\mathbf k}_2)_{22}$ [N/m]"], rows,
                              caption="Beam elements of the design (all entries in " + _file("tables/elements_beam.csv") + ")."))
    return "\n".join(out) + "\n"


def _sec_assembly(result: Any) -> str:
    d = result.design
    systems = result.data.get("systems")
    if not systems:
        return r"\section{The assembled system}" + "\n" + (_stage_box(result, "modes") or "")
    s = systems["with_motor"]
    text = load_template("assembly.tex").substitute(
        n_crank=d.mesh.crank, n_coupler=d.mesh.coupler, n_rocker=d.mesh.rocker, n_dofs=s.n,
        n_independent=s.dofmap.n_independent, fourier_terms=d.options.fourier_terms)
    text += _figure(result, "assembled_structure", r"Nonzero pattern of the assembled $\mathbf M$ and "
                    r"$\mathbf K+\mathbf K_{11}$ at crank angle $0$ (Eq.~19).", "fig:assembled", r"0.8\linewidth")
    cp = s.coupling
    rows = []
    for nm in ("U_eps1",):
        v = np.asarray(getattr(cp, nm, []))
        for i in np.nonzero(np.abs(v) > 0)[0]:
            rows.append((r"$(\mathbf U_{\varepsilon1})_{" + str(i + 1) + "}$", _fmt(v[i])))
    for q, A in enumerate(getattr(cp, "K_eps", [])):
        A = np.asarray(A)
        for a, b in zip(*np.nonzero(np.abs(A) > 0)):
            if a <= b:
                rows.append((rf"$(\mathbf K_{{\varepsilon{q + 1}}})_{{{a + 1},{b + 1}}}$", _fmt(A[a, b])))
    if rows:
        text += _longtable("lr", ["coefficient of Eq. (28)", "value (SI)"], rows,
                           caption="Nonzero coefficients of the rotor equation, Eq.~(28), for this design.")
    return text


def _sec_modes(result: Any) -> str:
    out = [r"\section{Natural frequencies over the crank cycle}\label{sec:modes}"]
    box = _stage_box(result, "modes")
    if box:
        return out[0] + "\n" + box
    sw = result.data["sweeps"]
    out.append(r"The generalised eigenproblem is solved at every crank angle (paper note~18): with the motor, "
               r"for the coupled rotor--linkage operator with the rotor angle free (mass "
               r"$\begin{bmatrix}\mathbf M&\mathbf m\\\mathbf m^{\mathrm T}&J\end{bmatrix}$, "
               r"stiffness $\mathrm{diag}(\mathbf K,0)$; its elastic modes lie at or above those of an ideal "
               r"drive, paper note~19), and for the linkage alone driven at constant speed.")
    rm = result.headline.get("rigid_mode")
    if rm:
        out.append(r"The rigid rotation of rotor and mechanism is a mode of zero frequency with no damping ratio "
                   r"(zero stiffness): its speed perturbations decay at " + _fmt(rm["decay_rate_per_s"][0]) + "--"
                   + _fmt(rm["decay_rate_per_s"][1]) + r"\,s$^{-1}$ over the cycle (electromechanical damping "
                   r"$c_e$ = " + _fmt(rm["electromechanical_damping_N_m_s"]) + r"\,N\,m\,s/rad from the Kloss curve, "
                   r"inertia $J$ = " + _fmt(rm["inertia_kg_m2"][0]) + "--" + _fmt(rm["inertia_kg_m2"][1])
                   + r"\,kg\,m$^2$, reflected linkage inertia "
                   + f"{100 * rm['reflected_inertia_fraction'][0]:.0f}--{100 * rm['reflected_inertia_fraction'][1]:.0f}"
                   + r"\,\% of $J_0$); the mean slip is $s$ = " + _fmt(rm["slip"]) + " (no external load).")
    rows = []
    fr = result.headline["frequencies_hz"]
    for r in range(sw["with_motor"].count):
        a = fr["with_motor"][f"mode{r + 1}"]
        b = fr["without_motor"].get(f"mode{r + 1}", {})
        rows.append((str(r + 1), _fmt(a["at_0_deg"]), _fmt(a["min"]), _fmt(a["max"]), _fmt(b.get("min", np.nan)),
                     _fmt(b.get("max", np.nan))))
    out.append(_longtable("crrrrr", ["mode", r"$\theta_2=0$", "min (motor)", "max (motor)", "min (no motor)",
                                     "max (no motor)"], rows,
                          caption="Natural frequencies [Hz] over the crank cycle.", label="tab:freq"))
    out.append(_figure(result, "frequencies_over_cycle", r"Natural frequencies over the crank cycle, with and "
                       r"without the motor element; dotted: the paper's values.", "fig:freq"))
    out.append(_figure(result, "mode_shapes", r"The first mode shapes at crank angle $0$ drawn on the mechanism.",
                       "fig:modes"))
    return "\n".join(out) + "\n"


def _sec_magnetic(result: Any) -> str:
    """The magnetic path (eccentricity / unbalance), when the design has one (issue 11)."""
    mag = result.data.get("magnetic")
    if not mag:
        return ""
    from ..perturbation.resonance import relation_latex

    d = result.design
    e = d.motor.eccentricity
    out = [r"\section{The magnetic path}\label{sec:magnetic}",
           r"The rotor's air-gap eccentricity is $E(t)=E_0(t)+(U_1,U_2)$ with static "
           + _fmt(e.static * 1e6) + r"\,$\mu$m and dynamic " + _fmt(e.dynamic * 1e6)
           + r"\,$\mu$m eccentricity, unbalance " + _fmt(d.motor.unbalance) + r"\,kg\,m, shaft model "
           + latex_escape(d.motor.shaft.model) + r". The pull force $\partial N_{12}/\partial u$ and the torque "
           r"$\partial N_{12}/\partial\varphi_1$ of Eq.~(4) about $E_0(t)$ force the coupled modes at the lines "
           r"$a\omega_0+n\Omega_1$ (docs/assumptions.md, ``The magnetic path''). Steady amplitudes at the coupler "
           r"midpoint (transverse, crank angle 0, linear modal solve, all modes):"]
    rows = []
    off = mag["off"]
    for lb, f, a in zip(off.labels, off.frequencies_hz, off.amplitudes_m):
        tuned = mag.get(lb)
        ta = tuned.largest(lb)[1] if tuned is not None else float("nan")
        rows.append(("$" + relation_latex(lb) + "$" if lb != "0" else "0", _fmt(f), _fmt(a * 1e6),
                     _fmt(ta * 1e6) if tuned is not None else "--"))
    out.append(_longtable("lrrr", ["line", "frequency [Hz]", r"amplitude [$\mu$m]",
                                   r"tuned onto $\omega_1$ [$\mu$m]"], rows,
                          caption="Lines of the magnetic path at the coupler midpoint; the last column moves "
                                  r"$\Omega_0$ so that the line meets $\omega_1$.", label="tab:magnetic"))
    return "\n".join(out) + "\n"


def _sec_modal(result: Any) -> str:
    box = _stage_box(result, "modal")
    if box:
        return r"\section{Modal equations}" + "\n" + box
    d = result.design
    modal = result.data["modal"]
    text = load_template("modal.tex").substitute(angle=f"{math.degrees(modal.angle):.0f}",
                                                 damping=f"{d.options.damping_ratio:g}",
                                                 damping_kind=latex_escape(d.options.damping_kind),
                                                 count=modal.count)
    amp = modal.F0D_amplitude
    rows = []
    for r in range(modal.count):
        rows.append((str(r + 1), _fmt(modal.frequencies_hz[r]), _fmt(modal.omega[r]), _fmt(modal.xi[r]),
                     _fmt(modal.K01[0][r, r]), _fmt(modal.phiT_M_Ueps[r]), _fmt(modal.Ueps1_phi[r]),
                     _fmt(modal.K0eps[0][r, r]), _fmt(amp[:, r].max()), str(int(amp[:, r].argmax() + 1))))
    text += _longtable("crrrrrrrrr", [r"$r$", r"$f_r$ [Hz]", r"$\omega_r$ [rad/s]", r"$\xi_r$",
                                      r"$(\mathbf K_{011})_{rr}$", r"$\boldsymbol\phi^{\mathrm T}\mathbf M\mathbf U_\varepsilon$",
                                      r"$\mathbf U_{\varepsilon1}^{\mathrm T}\boldsymbol\phi$",
                                      r"$(\mathbf K_{0\varepsilon1})_{rr}$", r"$\max_k|F_{0Dk}|$", r"$k$"], rows,
                       caption="Coefficients of the modal equations (Eq. 36) for this design.", label="tab:modal",
                       size=r"\footnotesize")
    # mode 1 written out with its numbers
    r = 0
    k = int(amp[:, r].argmax())
    w = modal.omega[r]
    kap = modal.K01[0][r, r] + modal.phiT_M_Ueps[r] * modal.Ueps1_phi[r]
    eq = (rf"\ddot\eta_1+{_fmt(2 * modal.xi[r] * w)[1:-1]}\,\dot\eta_1+{_fmt(w * w)[1:-1]}\,\eta_1"
          rf"=\sum_{{k=1}}^{{{amp.shape[0]}}}F_{{0Dk,1}}\cos(k\Omega_1t+\varphi_{{k1}})"
          rf"+\varepsilon\big[{_fmt(-kap)[1:-1]}\,\eta_1+\dots\big]")
    text += ("For mode 1 (only its own terms; $F_{0Dk,1}$ largest at $k=" + str(k + 1) + r"$, $|F_{0D" + str(k + 1)
             + r",1}|=" + _fmt(amp[k, r])[1:-1] + "$):\n")
    text += r"\begin{equation}" + "\n" + (r"\resizebox{0.9\linewidth}{!}{$" + eq + "$}" if visible_width(eq) > LINE_WIDTH
                                         else eq) + r"\tag{cf. 36}" + "\n" + r"\end{equation}" + "\n"
    text += _figure(result, "modal_forcing", r"Harmonics of the modal self-excitation force $|F_{0Dk}|$ (Eq.~32).",
                    "fig:modalforcing", r"0.85\linewidth")
    return text


def _sec_resonance(result: Any) -> str:
    out = [r"\section{Frequency factors and resonance cases (Eq. 37)}\label{sec:resonance}"]
    box = _stage_box(result, "resonance")
    if box:
        return out[0] + "\n" + box
    rep = result.data["resonance"]
    ff = result.data.get("frequency_factors", [])
    from collections import Counter

    fam = Counter(f.family for f in ff)
    out.append(r"The frequency factors of Eq.~(37),")
    out.append(r"\begin{equation}\begin{aligned}&k\Omega_1,\ (k\pm p)\Omega_1,\ k\Omega_1\pm\omega_r,\ "
               r"\omega_r\pm\omega_i,\ \Omega_0,\ \Omega_0\pm\omega_r,\ \Omega_0\pm k\Omega_1,\\ &\Omega_0\pm(k\pm p)"
               r"\Omega_1,\ \Omega_0\pm2\omega_r,\ \Omega_0\pm(\omega_r\pm\omega_i),\ \Omega_0\pm(\omega_r\pm k"
               r"\Omega_1),\end{aligned}\tag{37}\end{equation}")
    out.append(f"with $r,i=1..{rep.n_modes}$ and $k,p=1..{rep.kmax}$ (paper note~16) give {len(ff)} distinct factors "
               r"(Table~\ref{tab:ff}; each one's value is in " + _file("tables/frequency_factors.csv") + "). A condition "
               r"``factor $\approx\omega_j$'' holds where the detuning $\sigma=$ factor $-\ \omega_j$ is within "
               f"{100 * rep.tolerance:g}\\,\\% of $\\omega_j$ at some crank angle, or changes sign between two angles.")
    rows = [(f"${family_latex(k)}$", str(v)) for k, v in fam.items()]
    out.append(_longtable("ll", ["family of Eq. (37)", "factors"], rows, caption="Frequency factors by family.",
                          label="tab:ff"))
    by = result.headline["resonance"]["by_type"]
    from ..perturbation.resonance import relation_latex

    idx = rep.ranked()
    ntop = RANKED_TOP
    shown = [i for i in idx if rep.conditions[i].excited][:ntop]
    rest = [rep.conditions[i] for i in idx if i not in set(shown)]
    zero = [c for c in rep.conditions if not c.excited]
    out.append(f"Over the crank cycle (every {result.headline['resonance'].get('angle_step_deg', 5):g}\\,deg), with "
               f"$\\Omega_0={rep.omega0_hz:.3f}$\\,Hz and $\\Omega_1={rep.omega1_hz:.3f}$"
               f"\\,Hz, the check finds {len(rep.conditions)} conditions ("
               + ", ".join(f"{latex_escape(k)}: {v}" for k, v in by.items())
               + r"). Since the natural frequencies move by up to $\pm40$\,\% over the cycle, almost every "
                 r"condition holds at some crank angle; they are therefore \emph{ranked by risk}. For each "
                 r"condition ``factor $\approx\omega_j$'': $S$ is the modal force on mode $j$ of the term of "
                 r"Eq.~(36) that carries the factor (the harmonic $|F_{0Dk,j}|$ of Eq.~32 for $k\Omega_1$; for "
                 r"the other families the magnetic or quadratic coefficient times the linear amplitudes of the "
                 r"modal coordinates involved), $\delta_{\min}$ the smallest relative detuning over the cycle, and "
                 r"the dwell the fraction of the cycle inside the tolerance band. The risk is the linear resonant "
                 r"amplitude times the dwell,")
    out.append(r"\begin{equation}a_{\mathrm{peak}}=\frac{S}{2\omega_j^2\sqrt{\delta_{\min}^2+\xi_j^2}},\qquad "
               r"\mathrm{risk}=a_{\mathrm{peak}}\cdot\mathrm{dwell},\notag\end{equation}")
    out.append(f"shown relative to the highest one. {len(zero)} of the {len(rep.conditions)} conditions are not "
               r"excited by any term of Eq.~(36) in this model ($S=0$: the magnetic terms and the quadratic rotor "
               r"terms vanish on the linkage modes, or $k$ exceeds the $N$ harmonics kept).")
    rmax = max((c.risk for c in rep.conditions if np.isfinite(c.risk)), default=float("nan"))
    rows = []
    for r, i in enumerate(shown, start=1):
        c = rep.conditions[i]
        ang = c.crank_angles_deg or ()
        rel_risk = 100 * c.risk / rmax if np.isfinite(c.risk) and rmax > 0 else float("nan")
        rows.append((str(r), f"${relation_latex(c.expression)}$", latex_escape(c.type), str(c.mode_j),
                     f"{c.excitation_hz:.2f}", f"{100 * c.smallest_detuning:.2f}", f"{100 * c.dwell_fraction:.1f}",
                     _fmt(c.forcing, 3), _fmt(c.peak_amplitude, 3),
                     f"{rel_risk:.1f}" if np.isfinite(rel_risk) else "--"))
    summary_rest = ""
    if rest:
        live = [c for c in rest if c.excited]
        parts = []
        if live:
            parts.append(f"{len(live)} excited with a lower risk"
                         + (f" (at most {100 * max(c.risk for c in live) / rmax:.2g}\\,\\% of the top)"
                            if rmax > 0 else ""))
        if len(rest) > len(live):
            parts.append(f"{len(rest) - len(live)} not excited")
        summary_rest = f" The other {len(rest)}: " + ", ".join(parts) + f"; all in {_file('tables/resonance_conditions.csv')}."
    out.append(_longtable("rlllrrrrrr", ["rank", r"relation $\approx0$", "type", "$j$", "Hz",
                                         r"$\delta_{\min}$ [\%]", r"dwell [\%]", "$S$", r"$a_{\mathrm{peak}}$",
                                         r"risk [\%]"],
                          rows, caption=f"The {len(rows)} highest-risk resonance conditions of {len(rep.conditions)}."
                                        + summary_rest, label="tab:risk", size=r"\scriptsize"))
    out.append(_figure(result, "resonance_detunings", r"The highest-risk resonance conditions: risk relative to the "
                       r"highest (bars, colour by type), with the dwell in the tolerance band written beside each.",
                       "fig:risk", r"0.85\linewidth"))
    shown_set = set(shown)
    sub = {tuple(i for i in g if i in shown_set) for g in rep.multiple}
    groups = sorted((g for g in sub if len(g) >= 2 and not any(set(g) < set(h) for h in sub)),
                    key=lambda g: (min(shown.index(i) for i in g), g))
    if groups:
        items = [r"\item " + " \\& ".join(f"${relation_latex(rep.conditions[i].expression)}\\approx0$" for i in g)
                 for g in groups[:4]]
        out.append(r"\paragraph{Multiple resonance.} Of the conditions in Table~\ref{tab:risk}, these hold together "
                   r"at one crank angle (" + f"{len(groups)} group(s); {len(rep.multiple)} groups among all conditions, "
                   f"in {_file('tables/resonance_multiple.csv')}):")
        out.append(r"\begin{itemize}\small" + "\n".join(items) + r"\end{itemize}")
    key = result.paper_key
    if key:
        from .analyze import PAPER_CASES, PAPER_FREQUENCIES_HZ
        from .summary import off_resonance_cases

        prep = result.data.get("resonance_paper")
        off = {c["expression"]: c for c in off_resonance_cases(rep, PAPER_CASES[key], np.asarray(rep.natural_hz)[0])}
        out.append(r"\paragraph{The paper's cases.} The paper reports " + ", ".join(
            f"${relation_latex(e)}\\approx0$" for e in PAPER_CASES[key]) + ". ")
        for e in PAPER_CASES[key]:
            i = rep.find(e)
            j = prep.find(e) if prep is not None else None
            if i is not None:
                where = f"in our model it holds over part of the cycle (rank {idx.index(i) + 1})"
            else:
                o = off[e]
                where = (f"in our model it is \\emph{{not near resonance}} at the operating speed "
                         f"($\\sigma={o['detuning_hz']:+.2f}$\\,Hz $={100 * o['relative_detuning']:+.0f}$\\,\\% at "
                         f"crank angle 0, outside the band over the whole cycle)")
            s_ = (f"${relation_latex(e)}$: {where}"
                  + ("; it holds with the paper's frequencies " + "/".join(f"{x:g}" for x in PAPER_FREQUENCIES_HZ[key])
                     + f" Hz ($\\sigma={prep.conditions[j].detuning_hz:+.2f}$\\,Hz)" if j is not None else
                     "; not with the paper's frequencies either") + ". ")
            out.append(s_)
    out.append(_figure(result, "interference_diagram", r"Interference diagram: excitation lines of Eq.~(37) "
                       r"against the natural-frequency bands over the crank cycle; vertical line: the operating "
                       r"speed.", "fig:interference"))
    return "\n".join(out) + "\n"


class _Skip(Exception):
    """Internal: a part of the report that does not apply."""


def _symbol_names(case: Any) -> dict:
    import sympy as sp

    names = {sp.Symbol(n, real=True): tex for n, tex, _, _ in case.symbols}
    names[sp.Symbol("eps", real=True)] = r"\varepsilon"
    return names


def _sec_mms(result: Any) -> str:
    out = [load_template("mms_intro.tex").substitute()]
    box = _stage_box(result, "mms")
    cases = result.data.get("cases", [])
    if box and not cases:
        return out[0] + box
    import sympy as sp

    for n, c in enumerate(cases):
        title = (case_title_latex(c.paper.case.vectors) if c.paper is not None else
                 " \\& ".join(f"${relation_latex(e.replace('≈ 0', '').strip())}\\approx0$"
                              for e in c.expression.split(" & ")))
        from .summary import case_is_off_resonance

        off = case_is_off_resonance(result, c)
        out.append(rf"\subsection{{Case {n + 1}: {title} ({latex_escape(c.type)}, {latex_escape(c.origin)}"
                   + ("; not near resonance" if off else "") + ")}")
        if off:
            sig = ", ".join(f"{x / (2 * math.pi):+.2f}" for x in c.paper.nominal_detuning)
            out.append(r"\notebox{\textbf{Not near resonance at the operating speed:} at no crank angle within the "
                       f"band; at crank angle 0 the detuning is $\\sigma/2\\pi={sig}$\\,Hz"
                       + (f" (${100 * c.relative_detuning:+.0f}$\\,\\% of $\\omega_j$)" if math.isfinite(c.relative_detuning)
                          else "")
                       + f" (band $\\pm{100 * getattr(result.data.get('paper_analysis'), 'tolerance', 0.05):g}$\\,\\%). "
                       "It is derived because the paper names it; its curves below are at the crank speed where "
                       "it would hold, not at the operating speed, and it is not among the ranked risks.}")
        where = ("at the nominal speeds with the matrices frozen at crank angle 0 (the check over the cycle does "
                 "not find it within the tolerance)" if c.detuning_at_nominal else
                 "at the crank angle of the smallest relative detuning")
        det = (f"In our model the detuning is $\\sigma={c.detuning_hz:+.3f}$\\,Hz "
               f"({100 * c.relative_detuning:+.2f}\\,\\% of $\\omega_j$) {where}."
               if math.isfinite(c.detuning_hz) else
               "The check does not find this condition in our model (its frequencies differ from the paper's); "
               "the solvability conditions are derived anyway, since they hold for any design tuned to it.")
        out.append(det)
        if c.solvability is None:
            out.append(_notcomputed("; ".join(c.notes) or "solvability conditions not computed"))
            continue
        sol = c.solvability
        names = _symbol_names(c)
        numbers_only = bool(getattr(c, "numbers_only", False))
        L = lambda e: sp.latex(_round_floats(e), symbol_names=names)  # noqa: E731
        rel = c.relation.replace("eps", "ε")
        out.append(r"Detuning relation handed to the engine: \texttt{" + latex_escape(rel) + "}, "
                   f"modes {', '.join(map(str, c.modes))}, self-excitation harmonics "
                   f"{', '.join(map(str, c.harmonics)) or 'none'}; order {sol.order}.")
        if sol.slow:
            out.append(r"Slow exponentials: " + ", ".join(f"${L(E)}=e^{{i({L(s)})T_1}}$" for E, s in sol.slow.items())
                       + ".")
        out.append(r"\paragraph{Solvability conditions.}" + (
            " (The design's numbers are in the equations: this case comes from the numeric multiple-scales "
            "analysis of \\texttt{paper\\_system}; coefficients rounded to 4 digits.)" if numbers_only else ""))
        for A, cond in zip(sol.A, sol.conditions):
            out.append(math_display(rf"\frac{{\mathrm d {L(A)}}}{{\mathrm d T_1}}", _round_floats(cond), names=names,
                                    tag=None))
        if sol.gamma:
            out.append("Phases: " + ", ".join(f"${L(g)}={L(dfn)}$" for g, dfn in zip(sol.gamma, sol.gamma_definitions))
                       + ".")
        if not numbers_only:
            out.append(r"\paragraph{Polar modulation equations.}")
            for s_, e in zip(sol.polar_state, sol.polar):
                out.append(math_display(f"{L(s_)}'", _round_floats(_real_form(e)), names=names))
            out.append(r"\paragraph{Cartesian modulation equations.} ($A=\tfrac12(p-iq)e^{i\nu T_1}$, $\nu="
                       + ", ".join(L(v) for v in sol.nu) + "$)")
            for s_, e in zip(sol.cartesian_state, sol.cartesian):
                out.append(math_display(f"{L(s_)}'", _round_floats(_real_form(e)), names=names))
        rel_tex = _response_relation(c, names)
        if rel_tex:
            out.append(r"\paragraph{Frequency-response relation.} Eliminating the phase from the steady state "
                       r"($a'=0$, $\gamma'=0$):")
            out.append(rel_tex)
        try:
            if numbers_only:
                raise _Skip
            bb = sol.backbone(0)
            out.append(r"\paragraph{Backbone.} Free oscillation of mode " + str(c.modes[0]) + ":")
            out.append(math_display(r"\omega_{\mathrm{nl}}", _round_floats(bb), names=names))
        except _Skip:
            pass
        except Exception as exc:  # noqa: BLE001
            out.append(_notcomputed(f"backbone: {exc}"))
        if not sol.autonomous:
            out.append(r"\notebox{The slow flow depends explicitly on $T_1$ (the engine did not find an autonomous "
                       r"phase combination for this case), so it has no steady states: no frequency-response "
                       r"curve.}")
        # coefficient values
        rows = [(f"${tex}$", _fmt(v), latex_escape(meaning)) for _, tex, v, meaning in c.symbols]
        if rows:
            out.append(_longtable("lrL{9cm}", ["symbol", "value (SI)", "meaning"], rows,
                                  caption=f"Coefficients of case {n + 1} for this design.", size=r"\footnotesize"))
        if c.response_source or c.numeric_source:
            out.append(r"\noindent\emph{Curves:} multiple scales from " + latex_escape(c.response_source or "--")
                       + "; numerical continuation: " + latex_escape(c.numeric_source or "none") + r".\par")
        # response
        if c.figure:
            method = ("harmonic balance" if "harmonic" in c.numeric_source else
                      "orthogonal collocation" if c.numeric_source else "")
            out.append(_figure(result, c.figure, f"Frequency response of case {n + 1} "
                               f"(${relation_latex(c.expression.split(' & ')[0].replace(' ≈ omega', ' - omega'))}\\approx0$): "
                               "multiple scales (lines; dashed unstable), backbone"
                               + (f", and the numerical continuation by {method} (points)" if method else "")
                               + "; right axis: the transverse amplitude of the coupler midpoint.", f"fig:case{n + 1}",
                               r"0.85\linewidth"))
            cmp_ = _compare_peaks(c)
            if cmp_:
                out.append(cmp_)
        info = [nt for nt in c.notes if "not computed" not in nt]
        missing = [nt for nt in c.notes if "not computed" in nt]
        if info:
            out.append(r"\notebox{\small " + r"\\ ".join(latex_escape(nt) for nt in info) + "}")
        for note in missing:
            out.append(_notcomputed(note))
    if box:
        out.append(box)
    rbox = _stage_box(result, "response")
    if rbox:
        out.append(rbox)
    return "\n".join(out) + "\n"


def _round_floats(e: Any, digits: int = 4) -> Any:
    """``e`` with every float shown to ``digits`` significant digits (display only)."""
    import sympy as sp

    try:
        e = sp.sympify(e)
        rep = {f: sp.Float(f, digits) for f in e.atoms(sp.Float)}
        rep.update({r: sp.Float(r, digits) for r in e.atoms(sp.Rational) if abs(r.q) > 1000})
        return e.xreplace(rep)
    except Exception:  # noqa: BLE001
        return e


def _normalised(e: Any) -> Any:
    """A relation ``e = 0`` divided by its largest numeric coefficient (display only)."""
    import sympy as sp

    e = sp.expand(e)
    coeffs = []
    for t in sp.Add.make_args(e):
        c, _ = t.as_coeff_Mul()
        try:
            coeffs.append(abs(complex(c)))
        except TypeError:
            pass
    big = max(coeffs, default=0.0)
    return sp.expand(e / sp.Float(big)) if big > 0 else e


def _real_form(e: Any) -> Any:
    """A modulation equation with ``exp(±i phi)`` pairs combined into cos/sin (real form)."""
    import sympy as sp

    try:
        e2 = sp.expand(sp.expand_complex(sp.expand(e)))
        if not e2.has(sp.I):
            return e2
        if sp.count_ops(e2) <= sp.count_ops(e):
            return e2
    except Exception:  # noqa: BLE001
        pass
    return e


def _response_relation(c: Any, names: dict) -> str:
    """Closed-form amplitude-frequency relation of a one-mode case: the steady state is linear in
    (sin gamma, cos gamma); eliminate them with sin^2 + cos^2 = 1."""
    import sympy as sp

    sol = c.solvability
    if getattr(c, "numbers_only", False):
        rel = getattr(c, "frequency_relation", None)
        if rel is None:
            return ""
        return math_display("0", _round_floats(_normalised(rel.relation)), names=names) + (
            rf"\noindent(amplitude ${sp.latex(rel.amplitude)}$ against the detuning ${sp.latex(rel.detuning)}$).\par" + "\n")
    if len(sol.a) != 1 or len(sol.gamma) != 1 or not sol.autonomous:
        return ""
    a, g = sol.a[0], sol.gamma[0]
    eqs = [sp.expand(_real_form(sol.polar[0])), sp.expand(_real_form(sol.polar[1]) * a)]
    S, C = sp.symbols("S_, C_")
    lin = [sp.expand(e.subs({sp.sin(g): S, sp.cos(g): C})) for e in eqs]
    if any(x.has(g) or x.has(sp.I) for x in lin):
        return ""
    Amat, bvec = sp.linear_eq_to_matrix(lin, [S, C])
    det = sp.expand(Amat.det())
    if det == 0:
        return ""
    s_num = sp.expand((bvec[0] * Amat[1, 1] - Amat[0, 1] * bvec[1]))
    c_num = sp.expand((Amat[0, 0] * bvec[1] - bvec[0] * Amat[1, 0]))
    num = sp.expand(s_num ** 2 + c_num ** 2 - det ** 2)
    sigma = sp.Symbol("sigma", real=True)
    try:
        parts = sp.collect(num, a, evaluate=False)
        parts = {k: sp.factor(sp.trigsimp(v)) for k, v in parts.items()}
        common = sp.Integer(1)
        vals = [v for v in parts.values() if v != 0]
        if vals:
            common = vals[0]
            for v in vals[1:]:
                common = sp.gcd(common, v)
        rhs = -parts.pop(sp.Integer(1), sp.Integer(0)) / common
        lhs = sum((k * sp.factor(v / common) for k, v in parts.items()), sp.Integer(0))
        return (r"\begin{equation}" + sp.latex(lhs, symbol_names=names) + " = "
                + sp.latex(sp.factor(rhs), symbol_names=names) + r"\end{equation}" + "\n"
                + r"\noindent(amplitude $a$ of mode " + str(c.modes[0]) + r" against the detuning $\sigma$).\par" + "\n")
    except Exception:  # noqa: BLE001
        pass
    return math_display("0", num, names=names) + (
        r"\noindent(the amplitude $a$ of mode " + str(c.modes[0]) + r" against the detuning $\sigma$"
        + (")" if num.has(sigma) else r"; $\sigma$ enters through the phase)") + ".\n")


def _compare_peaks(c: Any) -> str:
    ag = getattr(c, "agreement", None)
    if ag:
        return (r"\noindent Peak: multiple scales $a=" + _fmt(ag["mms_peak_amplitude"])[1:-1] + r"$ at $\Omega_1="
                + f"{ag['mms_peak_hz']:.4f}" + r"$\,Hz; harmonic balance $a=" + _fmt(ag["numeric_peak_amplitude"])[1:-1]
                + r"$ at $\Omega_1=" + f"{ag['numeric_peak_hz']:.4f}" + r"$\,Hz: peak frequency differs by "
                + f"{100 * ag['peak_frequency_rel_diff']:+.3f}" + r"\,\%, peak amplitude by "
                + f"{100 * ag['peak_amplitude_rel_diff']:+.2f}" + r"\,\%." + _size_note(c) + r"\par" + "\n")
    if c.response is None or c.numeric is None or not len(c.numeric):
        return ""
    amp = c.response["amplitude"][:, 0]
    if not np.any(np.isfinite(amp)):
        return ""
    i = int(np.nanargmax(amp))
    s_m, a_m = c.response["sigma"][i] / (2 * math.pi), amp[i]
    lam, a_n = c.numeric.peak()
    s_n = (lam - c.response_center) / (2 * math.pi)
    return (r"\noindent Peak: multiple scales $a=" + _fmt(a_m)[1:-1] + r"$ at $\sigma/2\pi=" + f"{s_m:+.3f}" +
            r"$\,Hz; collocation $a=" + _fmt(a_n)[1:-1] + r"$ at $\sigma/2\pi=" + f"{s_n:+.3f}" +
            r"$\,Hz (relative difference of the peak amplitude " + f"{100 * abs(a_m - a_n) / max(abs(a_n), 1e-300):.2f}"
            + r"\,\%)." + _size_note(c) + r"\par" + "\n")


def _size_note(c: Any) -> str:
    """Why first-order multiple scales and collocation differ: the size of the 'small' terms."""
    vals = {n: v for n, _, v, _ in c.symbols}
    m = c.modes[0]
    w = vals.get(f"omega{m}")
    kap = vals.get(f"kappa{m}{m}")
    if not w or kap is None or abs(kap) < 0.02 * w * w:
        return ""
    exact = math.sqrt(max(w * w + kap, 0.0)) - w
    return (rf" The linear coupling is not small here: $\kappa_{{{m}{m}}}/\omega_{m}^2={kap / w ** 2:+.3f}$, so the "
            rf"first-order shift $\kappa/2\omega={kap / (2 * w) / (2 * math.pi):+.3f}$\,Hz differs from the exact "
            rf"$\sqrt{{\omega^2+\kappa}}-\omega={exact / (2 * math.pi):+.3f}$\,Hz by the $O(\varepsilon^2)$ term the "
            r"first-order expansion leaves out; the numerical continuation solves the modal equation without that "
            r"truncation.")


def _sec_time(result: Any) -> str:
    out = [r"\section{Time response and spectrum of the coupler midpoint}\label{sec:time}"]
    box = _stage_box(result, "time_response")
    if box:
        return out[0] + "\n" + box
    tr = result.data["time_response"]
    h = result.headline["time_response"]
    out.append(r"Eq.~(34) with $\mathbf M$, $\mathbf K$, $\mathbf U_\varepsilon$ frozen at crank angle $0$, the "
               r"self-excitation force as its Fourier series (Eq.~32), the nonlinear rotor coupling (Eq.~28) and "
               r"the magnetic stiffness (Eq.~33), integrated from rest over "
               f"{h['t_end_s']:.2f}\\,s by {latex_escape(tr['source'])}. The transverse deflection of the "
               f"{latex_escape(tr['label'])} reaches {h['max_abs_deflection_m'] * 1e3:.4g}\\,mm; its spectrum "
               f"(second half of the record) peaks at {h['largest_spectral_peak_hz']:.2f}\\,Hz. "
               r"Compare the paper's Figs.~8--13.")
    out.append(_figure(result, "time_response_coupler_midpoint", "Coupler midpoint: time response and spectrum.",
                       "fig:time", r"0.85\linewidth"))
    return "\n".join(out) + "\n"


def _sec_paper(result: Any) -> str:
    from .analyze import PAPER_FREQUENCIES_HZ

    out = [r"\section{The paper's numbers beside ours}\label{sec:paper}"]
    key = result.paper_key
    fr = result.headline.get("frequencies_hz")
    if not key:
        out.append("This design is not one of the paper's examples; the published numbers do not apply.")
        return "\n".join(out) + "\n"
    pub = PAPER_FREQUENCIES_HZ[key]
    if not fr:
        return "\n".join(out) + "\n" + (_stage_box(result, "modes") or "")
    rows = []
    for r, p in enumerate(pub):
        a = fr["with_motor"].get(f"mode{r + 1}")
        b = fr["without_motor"].get(f"mode{r + 1}")
        if a is None:
            continue
        rows.append((f"$\\omega_{r + 1}$", f"{p:g}", f"{a['at_0_deg']:.1f}", f"{a['min']:.1f}--{a['max']:.1f}",
                     f"{b['min']:.1f}--{b['max']:.1f}" if b else "--",
                     f"{100 * (a['at_0_deg'] - p) / p:+.0f}"))
    out.append(_longtable("lrrrrr", ["", "paper [Hz]", r"ours, $\theta_2=0$", "ours over the cycle (motor)",
                                     "ours (no motor)", r"diff. at $0$ [\%]"], rows,
                          caption="Published natural frequencies (Section 4; 2-links: 54 Hz, paper note 15) and "
                                  "ours.", label="tab:paper"))
    out.append(r"\paragraph{Why they differ (paper note 17).} The published frequencies cannot be reproduced from "
               r"the printed data under any one consistent set of assumptions we tried; in particular the 2-links "
               r"braid angles make the links axially much softer, yet the paper's 2-link frequencies are higher. "
               r"The paper does not give the fibre constants (we use T300 data, item~9), which side of the "
               r"$20\times5$\,mm section bends in the plane of motion (item~10), the crank-root condition (item~11), "
               r"the shaft dimensions and motor MMFs (item~13); its strain--displacement relation read literally "
               r"has no bending stiffness (item~2); and its frequencies are single numbers although $\mathbf M$ and "
               r"$\mathbf K$ vary over the crank cycle (item~18). We do not tune the model to hit them; "
               r"\texttt{motorlink calibrate} fits uncertain parameters to measured frequencies instead.")
    return "\n".join(out) + "\n"


def _headline_sentences(result: Any) -> str:
    """The headline numbers of the run, for the abstract."""
    from .analyze import PAPER_FREQUENCIES_HZ

    h = result.headline
    out = []
    mat = h.get("material")
    if mat:
        ex = sorted({round(v["E_x_gpa"], 2) for v in mat.values()})
        out.append("The links' effective axial modulus is " + ", ".join(f"{x:g}" for x in ex) + "\\,GPa.")
    fr = h.get("frequencies_hz", {}).get("with_motor")
    if fr:
        rng = "; ".join(f"{m['min']:.1f}--{m['max']:.1f}" for m in list(fr.values())[:3])
        s = f"Over the crank cycle the first three natural frequencies with the motor are {rng}\\,Hz"
        key = result.paper_key
        if key:
            s += " (the paper: " + "/".join(f"{x:g}" for x in PAPER_FREQUENCIES_HZ[key]) + "\\,Hz)"
        out.append(s + ".")
    res = h.get("resonance")
    if res:
        top = [c for c in res.get("top", []) if c.get("risk")]
        s_ = (f"Of the {res['count']} resonance conditions within {100 * res['tolerance']:g}\\,\\% somewhere over the "
              f"cycle, {res['count'] - res.get('not_excited', 0)} are excited by a term of the modal equations")
        if top:
            s_ += (f"; the highest risk is ${relation_latex(top[0]['expression'])}\\approx0$ (in the band over "
                   f"{100 * top[0]['dwell_fraction']:.0f}\\,\\% of the crank cycle)")
        out.append(s_ + ".")
    return (" " + " ".join(out)) if out else ""


def build_report(result: Any) -> str:
    """The LaTeX source of the derivation report of an :class:`AnalysisResult`."""
    from .. import __version__

    d = result.design
    n_ok = sum(1 for s in result.stages if s.ok)
    abstract = (f"A full analysis of design \\texttt{{{latex_escape(d.name)}}} with motorlink: effective composite "
                f"properties, the element models derived symbolically, the assembled 24-DOF system, natural "
                f"frequencies over the crank cycle, the modal equations, the resonance conditions of Eq.~(37), "
                f"multiple-scales solvability conditions with frequency-response and backbone curves, and a time "
                f"response of the coupler midpoint. {n_ok} of {len(result.stages)} stages were computed"
                + ("" if n_ok == len(result.stages) else "; the others are marked \\emph{not computed} where they "
                   "would appear") + ".")
    abstract += _headline_sentences(result)
    pre = load_template("preamble.tex").substitute(
        design=latex_escape(d.name), version=latex_escape(__version__),
        date=datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"), abstract=abstract)
    body = [
        _sec_design(result),
        _sec_material(result),
        _sec_elements(result),
        _sec_assembly(result),
        _sec_modes(result),
        _sec_modal(result),
        _sec_magnetic(result),
        _sec_resonance(result),
        _sec_mms(result),
        _sec_time(result),
        _sec_paper(result),
        _sec_assumptions(result),
    ]
    return pre + "\n".join(body) + "\n\\end{document}\n"


def write_report(result: Any, path: str | Path) -> Path:
    """Write :func:`build_report` to ``path``; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(build_report(result), encoding="utf-8")
    return path


# ------------------------------------------------------------------------------ compilation
def find_latex() -> str | None:
    """The pdflatex (preferred) or lualatex executable, or None."""
    for exe in ("pdflatex", "lualatex"):
        p = shutil.which(exe)
        if p:
            return p
    return None


def compile_pdf(tex: str | Path, exe: str | None = None, *, runs: int = 2, timeout: float = 180.0,
                build_dir: str | Path | None = None) -> tuple[Path | None, str, str]:
    """Compile ``tex`` in its folder; returns ``(pdf or None, log text, reason when no pdf)``.

    The auxiliary files (``.aux``, ``.log``, ``.toc``, ``.out``) go to ``build_dir``
    (default ``build/`` beside the source); only the PDF is placed beside the ``.tex``.
    """
    tex = Path(tex)
    exe = exe or find_latex()
    if exe is None:
        return None, "", "pdflatex/lualatex is not installed"
    build = Path(build_dir) if build_dir is not None else tex.parent / "build"
    build.mkdir(parents=True, exist_ok=True)
    log = ""
    for _ in range(runs):
        try:
            proc = subprocess.run([exe, "-interaction=nonstopmode", "-halt-on-error", "-file-line-error",
                                   f"-output-directory={build.resolve()}", tex.name],
                                  cwd=tex.parent, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return None, log, f"{Path(exe).name} timed out after {timeout:.0f} s"
        logf = build / (tex.stem + ".log")
        log = logf.read_text(encoding="latin-1") if logf.exists() else proc.stdout
        if proc.returncode != 0:
            errs = latex_errors(log)
            return None, log, f"{Path(exe).name} failed: {errs[0] if errs else 'exit status ' + str(proc.returncode)}"
    built = build / (tex.stem + ".pdf")
    if not built.exists():
        return None, log, "no PDF written"
    pdf = tex.with_suffix(".pdf")
    shutil.move(str(built), str(pdf))
    return pdf, log, ""


def overfull_boxes(log: str) -> list[float]:
    """Widths [pt] of every ``Overfull \\hbox`` in a LaTeX log."""
    return [float(x) for x in re.findall(r"Overfull \\hbox \(([0-9.]+)pt too wide\)", log)]


def latex_errors(log: str) -> list[str]:
    """The error lines (``! ...`` or ``file:line: ...``) of a LaTeX log."""
    out = []
    for line in log.splitlines():
        if line.startswith("! ") or re.match(r"^[^:\s]+\.tex:\d+: ", line):
            out.append(line.strip())
    return out


# ------------------------------------------------------------------- standalone documents
def latex_document(body: str, title: str) -> str:
    """``body`` as a complete LaTeX document that compiles on its own (pdflatex, standard packages)."""
    return ("\\documentclass[10pt,a4paper]{article}\n\\usepackage[T1]{fontenc}\n\\usepackage[utf8]{inputenc}\n"
            "\\usepackage{lmodern}\n\\usepackage[margin=2.2cm]{geometry}\n\\usepackage{amsmath,amssymb}\n"
            "\\usepackage{graphicx}\n\\allowdisplaybreaks\n\\setlength{\\emergencystretch}{3em}\n"
            f"\\title{{{title}}}\n\\author{{motorlink}}\n\\date{{}}\n\\begin{{document}}\n\\maketitle\n"
            f"{body}\n\\end{{document}}\n")


def family_latex(family: str) -> str:
    """A family of Eq. (37) (``"k*Omega1±omega_r"``) as math (``k\\Omega_1\\pm\\omega_r``)."""
    t = family.replace("*", "").replace("±", r"\pm ")
    t = re.sub(r"Omega(\d)", r"\\Omega_\1", t)
    return re.sub(r"omega_([a-z])", r"\\omega_\1", t)


def case_title_latex(vectors: Sequence[Sequence[int]]) -> str:
    """The relations of a case as math, e.g. ``$10\\Omega_{1}-\\omega_{1}\\approx0$ \\& ...``."""
    from ..perturbation.resonance import format_relation, relation_latex

    return r" \& ".join(f"${relation_latex(format_relation(v))}\\approx0$" for v in vectors)


def design_mms_latex(analysis: Any) -> str:
    """``motorlink mms DESIGN --latex FILE``: the multiple-scales analysis of a design's cases
    (a :class:`~motorlink.analysis.design_modal.PaperResonanceAnalysis`) as a complete document.

    Case names are typeset from their relation vectors (no raw ``≈`` or ``&``), the design's
    numbers are rounded to 4 significant digits (no 16-digit rationals), long conditions are
    split over lines."""
    import sympy as sp

    out = [f"Multiple-scales analysis of Eq.~(36) for design \\texttt{{{latex_escape(analysis.design.name)}}} "
           f"({'with' if analysis.include_motor else 'without'} the motor element); the design's numbers are "
           r"rounded to 4 significant digits."]
    for c in analysis.cases:
        out.append(f"\\section*{{{case_title_latex(c.case.vectors)}}}")
        sig = ", ".join(f"{x / (2 * math.pi):+.3f}" for x in c.nominal_detuning)
        out.append(f"{latex_escape(c.case.type)} case ({latex_escape(c.case.source)}); detuning at the operating "
                   f"speed $\\sigma/2\\pi = {sig}$\\,Hz: "
                   + ("it holds" if c.holds_at_nominal else r"\emph{not near resonance} at the operating speed")
                   + "; " + ("excited" if c.excited else "not excited in this model (its coefficients vanish)") + ".")
        out.append("Relations: " + ", ".join(f"${sp.latex(s)} = {sp.latex(_round_floats(e))}$"
                                              for s, e in c.case.relations) + ".")
        sol = c.solvability
        if sol is not None:
            out.append(r"\paragraph{Solvability conditions.}")
            for A, cond in zip(sol.A, sol.conditions):
                out.append(math_display(rf"\frac{{\mathrm d {sp.latex(A)}}}{{\mathrm d T_1}}",
                                        _round_floats(cond), names={sp.Symbol("eps", real=True): r"\varepsilon"}))
        if c.relation is not None:
            out.append(r"\paragraph{Frequency-response relation.}")
            out.append(math_display("0", _round_floats(_normalised(c.relation.relation))))
        if c.notes:
            out.append(r"\begin{itemize}\small" + "".join(f"\\item {latex_escape(n)}" for n in c.notes)
                       + r"\end{itemize}")
    return latex_document("\n".join(out), f"Multiple scales of design \\texttt{{{latex_escape(analysis.design.name)}}}")
