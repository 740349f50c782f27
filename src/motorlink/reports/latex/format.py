"""Formatting for the LaTeX report: escaping, Markdown of the docs, math layout, numbers.

:func:`latex_escape` makes any text safe for LaTeX text mode; :func:`markdown_to_latex`
sets the Markdown of ``docs/assumptions.md``; :func:`math_display` and :func:`fit_math`
lay out long expressions (split over aligned lines, or scaled to the line width, never cut
off); :func:`visible_width` estimates their width. ``_fmt`` is the one number format of every
table and matrix; ``_round_floats`` and ``_normalised`` tidy SymPy results
for display only (SymPy's display failures: :data:`motorlink.analysis.amplitude_relation.SYMPY_ERRORS`).
It computes nothing and imports no engine.
"""
from __future__ import annotations

import math
import re
import string
import unicodedata
from collections.abc import Sequence
from importlib import resources
from typing import Any

import numpy as np
import sympy as sp

from ...analysis.amplitude_relation import SYMPY_ERRORS as SYMPY_DISPLAY_ERRORS

__all__ = [
    "LINE_WIDTH",
    "latex_escape",
    "markdown_to_latex",
    "load_template",
    "visible_width",
    "fit_math",
    "math_display",
    "family_latex",
    "case_title_latex",
]

#: Width of a display line in "visible characters" before it is split or scaled.
LINE_WIDTH = 72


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
    "⊗": r"$\otimes$", "∆": r"$\Delta$", "µ": r"$\mu$", "†": r"\dag{}", "✓": "ok",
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
    fmt = lambda r: " & ".join(_markdown_inline(c) for c in (r + [""] * n)[:n]) + r" \\"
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
    terms = sp.Add.make_args(expr) if isinstance(expr, sp.Add) else (expr,)
    if isinstance(expr, sp.Add):
        # the printer's order, so that the split lines read like sympy.latex(expr)
        try:
            terms = expr.as_ordered_terms()
        except SYMPY_DISPLAY_ERRORS:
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


def _round_floats(e: Any, digits: int = 4) -> Any:
    """``e`` with every float shown to ``digits`` significant digits (display only)."""
    try:
        e = sp.sympify(e)
        rep = {f: sp.Float(f, digits) for f in e.atoms(sp.Float)}
        rep.update({r: sp.Float(r, digits) for r in e.atoms(sp.Rational) if abs(r.q) > 1000})
        return e.xreplace(rep)
    except SYMPY_DISPLAY_ERRORS:
        return e


def _normalised(e: Any) -> Any:
    """A relation ``e = 0`` divided by its largest numeric coefficient (display only)."""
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


def family_latex(family: str) -> str:
    """A family of Eq. (37) (``"k*Omega1±omega_r"``) as math (``k\\Omega_1\\pm\\omega_r``)."""
    t = family.replace("*", "").replace("±", r"\pm ")
    t = re.sub(r"Omega(\d)", r"\\Omega_\1", t)
    return re.sub(r"omega_([a-z])", r"\\omega_\1", t)


def case_title_latex(vectors: Sequence[Sequence[int]]) -> str:
    """The relations of a case as math, e.g. ``$10\\Omega_{1}-\\omega_{1}\\approx0$ \\& ...``."""
    from ...perturbation.resonance import format_relation, relation_latex

    return r" \& ".join(f"${relation_latex(format_relation(v))}\\approx0$" for v in vectors)
