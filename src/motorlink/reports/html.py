"""The derivation report as one self-contained ``report.html`` (readable without TeX).

:func:`latex_to_html` turns the LaTeX source that :mod:`motorlink.reports.latex` writes into
HTML with the same sections, in the same order: headings with a table of contents, the
equations as MathML converted from the same LaTeX strings by ``latex2mathml`` (numbered as
in the PDF), tables as ``<table>``, and the figures inlined as SVG, or as PNG where no SVG was
written (``data:`` URIs, so the file needs nothing beside it). It reads only the LaTeX subset that ``latex.py`` emits
(sections, paragraphs, ``equation``, ``\\[...\\]``, ``longtable``/``tabular``, ``figure``,
``itemize``, the ``\\notcomputed``/``\\notebox`` boxes and the inline text commands); any
other command is shown as its text and counted in :attr:`HtmlReport.unknown`, never
dropped silently. :func:`write_html` writes the file.
"""
from __future__ import annotations

import base64
import functools
import html
import re
from dataclasses import dataclass, field
from pathlib import Path

from . import mathml_memo as _mathml_memo

__all__ = ["HtmlReport", "latex_to_html", "write_html", "math_to_mathml"]

_CSS = """
body{font-family:"Latin Modern Roman","CMU Serif",Georgia,serif;max-width:60rem;margin:2rem auto;padding:0 1.2rem;
line-height:1.45;color:#111}
h1{font-size:1.7rem;text-align:center}h2{font-size:1.35rem;margin-top:2.2rem;border-bottom:1px solid #ccc}
h3{font-size:1.12rem;margin-top:1.6rem}.meta{text-align:center;color:#444}
.abstract{margin:1.2rem 3rem;font-size:.95rem}.abstract b{display:block;text-align:center}
nav.toc{border:1px solid #ddd;background:#fafafa;padding:.6rem 1.2rem;margin:1.5rem 0}
nav.toc ol{margin:.2rem 0;padding-left:1.4rem;list-style:none}nav.toc li{margin:.1rem 0}
.eq{display:flex;align-items:center;margin:.8rem 0;padding:.15rem 0;overflow-x:auto;overflow-y:hidden}.eq math{flex:1}
.eqno{min-width:4.5rem;text-align:right;color:#333}
table{border-collapse:collapse;margin:.8rem auto;font-size:.88rem}caption{caption-side:top;padding:.3rem;
font-size:.9rem}th,td{padding:.15rem .5rem;border-top:1px solid #ddd;vertical-align:top;text-align:left}
thead th{border-bottom:2px solid #444;border-top:2px solid #444}tbody tr:last-child td{border-bottom:2px solid #444}
figure{margin:1.2rem 0;text-align:center}figure img{max-width:100%;height:auto}
figcaption{font-size:.9rem;margin-top:.3rem}.notcomputed{border:1px solid #933;background:#fdf1f1;padding:.4rem .7rem;
margin:.8rem 0}.notebox{border:1px solid #999;background:#f4f4f4;padding:.4rem .7rem;margin:.8rem 0}
code{font-size:.9em}.para{font-weight:bold;margin-right:.4em}
"""


@dataclass(frozen=True)
class HtmlReport:
    """The converted report: ``text`` (the HTML), the ``sections`` ``[(level, id, title)]``,
    the ``figures`` inlined, the number of equations and the LaTeX commands it did not know."""

    text: str
    sections: list = field(default_factory=list)
    figures: list = field(default_factory=list)
    equations: int = 0
    unknown: dict = field(default_factory=dict)
    missing_figures: list = field(default_factory=list)


# ------------------------------------------------------------------------------ math
def _clean_math(tex: str) -> tuple[str, str | None]:
    """Math for latex2mathml: ``\\tag`` taken out (returned), sizing wrappers removed."""
    tag = None
    m = re.search(r"\\tag\{([^{}]*)\}", tex)
    if m:
        tag = m.group(1)
        tex = tex[: m.start()] + tex[m.end():]
    tex = re.sub(r"\\notag|\\label\{[^{}]*\}|\\allowbreak(\{\})?", "", tex)
    while True:  # \resizebox{w}{!}{$...$} -> ...
        m = re.search(r"\\resizebox\{[^{}]*\}\{!\}\{\$", tex)
        if not m:
            break
        depth, j = 1, m.end()
        while j < len(tex) and depth:
            depth += {"{": 1, "}": -1}.get(tex[j], 0)
            j += 1
        inner = tex[m.end():j - 1]
        tex = tex[: m.start()] + inner.rstrip("$") + tex[j:]
    tex = tex.replace(r"\displaystyle", "")
    # latex2mathml has no aligned: the same two-column layout as an array (right, left)
    tex = tex.replace(r"\begin{aligned}", r"\begin{array}{rl}").replace(r"\end{aligned}", r"\end{array}")
    return tex.strip(), tag


@functools.lru_cache(maxsize=4096)
def math_to_mathml(tex: str, display: bool = False) -> str:
    """MathML of a LaTeX math string (``latex2mathml``); raises ValueError when it cannot.

    Memoised: the conversion is a pure function of its arguments, and the report repeats the
    same symbols many times (and :func:`latex_to_html` reads the body twice, for the labels).
    """
    hit = _mathml_memo.lookup(tex, display)  # converted by an earlier process (checked MathML)
    if hit is not None:
        return hit
    from latex2mathml.converter import convert

    body, _ = _clean_math(tex)
    try:
        out = convert(body, display="block" if display else "inline")
    except Exception as exc:  # noqa: BLE001 - the converter raises many kinds
        raise ValueError(f"latex2mathml cannot convert {body[:80]!r}: {exc}") from exc
    _mathml_memo.remember(tex, display, out)
    return out


# ------------------------------------------------------------------------------ text
_ESC = {r"\%": "%", r"\&": "&amp;", r"\_": "_", r"\#": "#", r"\$": "$", r"\{": "{", r"\}": "}",
        r"\textbackslash{}": "\\", r"\textasciitilde{}": "~", r"\textasciicircum{}": "^", r"\textless{}": "&lt;",
        r"\textgreater{}": "&gt;", r"\textbar{}": "|", r"\textquotedbl{}": "&quot;", r"\textdegree{}": "°",
        r"\dots{}": "…", r"\dots": "…", r"\dag{}": "†", r"\ldots": "…", r"\,": "&#8201;", r"\ ": " ",
        r"\allowbreak{}": "", r"\allowbreak": "", "---": "—", "--": "–", "``": "“", "''": "”", "~": "&nbsp;"}
#: The backslash escapes of :data:`_ESC`, longest first (the order in which ``inline`` tries them).
_ESC_COMMANDS = tuple(k for k in sorted(_ESC, key=len, reverse=True) if k.startswith("\\"))
#: Where plain text stops in ``inline``: math, commands, groups, line ends and the ligatures
#: (``---``, ``--``, quotes, ``~``) of :data:`_ESC`; the text between is only HTML-escaped.
_SPECIAL = re.compile(r"[$\\{}\n~`'-]")
_DROP = ("noindent", "medskip", "bigskip", "smallskip", "small", "footnotesize", "scriptsize", "normalsize",
         "large", "Large", "centering", "raggedright", "par", "hfill", "quad", "qquad", "protect", "relax")


def _group(s: str, i: int) -> tuple[str, int]:
    """``s[i] == "{"``: the content of the group and the index after it."""
    depth, j = 0, i
    while j < len(s):
        ch = s[j]
        if ch == "\\":
            j += 2
            continue
        if ch == "{":
            depth += 1
        elif ch == "}":
            depth -= 1
            if depth == 0:
                return s[i + 1:j], j + 1
        j += 1
    return s[i + 1:], len(s)


def _opt(s: str, i: int) -> int:
    """Skip an optional ``[...]`` argument at ``s[i]``."""
    if i < len(s) and s[i] == "[":
        j = s.find("]", i)
        return j + 1 if j > 0 else i
    return i


class _Converter:
    def __init__(self, out_dir: Path | None) -> None:
        self.out_dir = out_dir
        self.sections: list = []
        self.figures: list = []
        self.missing: list = []
        self.unknown: dict = {}
        self.labels: dict[str, str] = {}
        self.equations = 0
        self.sec = [0, 0]
        self.appendix = False
        self.n_fig = 0
        self.n_tab = 0

    # -- inline -----------------------------------------------------------------------
    def inline(self, s: str) -> str:
        out: list[str] = []
        i = 0
        while i < len(s):
            ch = s[i]
            if ch == "$" and (i == 0 or s[i - 1] != "\\"):
                j = i + 1
                while j < len(s) and not (s[j] == "$" and s[j - 1] != "\\"):
                    j += 1
                out.append(self.math(s[i + 1:j], display=False))
                i = j + 1
                continue
            if ch == "\\":
                hit = next((k for k in _ESC_COMMANDS if s.startswith(k, i)), None)
                if hit:
                    out.append(_ESC[hit])
                    i += len(hit)
                    continue
                m = re.match(r"\\([A-Za-z]+)\*?\s*", s[i:])
                if not m:
                    if s.startswith("\\\\", i):
                        out.append("<br>")
                        i += 2
                        continue
                    out.append(html.escape(s[i + 1:i + 2]))
                    i += 2
                    continue
                i = self.command(m.group(1), s, i, i + m.end(), out)
                continue
            if ch in "{}":
                i += 1
                continue
            if ch == "\n":
                out.append(" ")
                i += 1
                continue
            hit = next((k for k in ("---", "--", "``", "''", "~") if s.startswith(k, i)), None)
            if hit:
                out.append(_ESC[hit])
                i += len(hit)
                continue
            m = _SPECIAL.search(s, i + 1)  # plain text up to the next special character, escaped at once
            k = m.start() if m else len(s)
            out.append(html.escape(s[i:k], quote=False))
            i = k
        return "".join(out)

    def command(self, name: str, s: str, i: int, j: int, out: list[str]) -> int:
        """HTML of the command ``\\name`` at ``s[i]`` (its arguments from ``s[j]``) appended to
        ``out``; returns the index after its arguments."""
        if name in ("texttt", "textbf", "emph", "textit", "textsuperscript", "textsubscript", "mbox", "text"):
            arg, j = _group(s, j) if j < len(s) and s[j] == "{" else ("", j)
            tag = {"texttt": "code", "textbf": "strong", "emph": "em", "textit": "em",
                   "textsuperscript": "sup", "textsubscript": "sub"}.get(name)
            inner = self.inline(arg)
            out.append(f"<{tag}>{inner}</{tag}>" if tag else inner)
        elif name == "textcolor":
            col, j = _group(s, j)
            arg, j = _group(s, j)
            color = "#1a6b1a" if col.startswith("green") else ("#9b1c1c" if col.startswith("red") else "#333")
            out.append(f'<span style="color:{color}">{self.inline(arg)}</span>')
        elif name in ("ref", "eqref"):
            arg, j = _group(s, j)
            out.append(f'<a href="#{html.escape(_slug(arg))}" data-ref="{html.escape(arg)}">'
                       f"{html.escape(self.labels.get(arg, '?'))}</a>")
        elif name == "label":
            _, j = _group(s, j)
        elif name == "resizebox":
            _, j = _group(s, j)
            _, j = _group(s, j)
            arg, j = _group(s, j)
            out.append(self.inline(arg))
        elif name == "newline":
            out.append("<br>")
        elif name in _DROP:
            pass
        elif name == "renewcommand":
            _, j = _group(s, j)
            _, j = _group(s, j)
        elif name in ("notcomputed", "notebox"):
            arg, j = _group(s, j)
            head = "<strong>Not computed:</strong> " if name == "notcomputed" else ""
            out.append(f'<div class="{name}">{head}{self.inline(arg)}</div>')
        elif name == "begin" and s.startswith("{tabular}", j):  # a table inside a cell
            k = _find_end(s, j + len("{tabular}"), "tabular")
            inner = s[j + len("{tabular}"):k]
            _, b0 = _group(inner, 0) if inner.startswith("{") else ("", 0)
            out.append(self.table(inner[b0:]))
            j = k + len(r"\end{tabular}")
        elif name == "tfrac":
            out.append(self.math(s[i:j + 2], display=False))
            j += 2
        else:
            self.unknown[name] = self.unknown.get(name, 0) + 1
            out.append(html.escape("\\" + name))
        return j

    def math(self, tex: str, display: bool) -> str:
        try:
            return math_to_mathml(tex, display=display)
        except ValueError as exc:
            self.unknown["math: " + str(exc)[:60]] = self.unknown.get("math: " + str(exc)[:60], 0) + 1
            return f'<code class="math-unconverted">{html.escape(tex)}</code>'

    def display(self, tex: str) -> str:
        body, tag = _clean_math(tex)
        self.equations += 1
        no = f"({html.escape(tag)})" if tag else ""
        return f'<div class="eq">{self.math(body, display=True)}<span class="eqno">{no}</span></div>'

    # -- blocks -----------------------------------------------------------------------
    def table(self, body: str) -> str:
        """A longtable/tabular body (without the column spec) as <table>."""
        caption = ""
        m = re.search(r"\\caption\{", body)
        if m:
            cap, j = _group(body, m.end() - 1)
            label = ""
            lm = re.match(r"\s*\\label\{([^{}]*)\}", body[j:])
            if lm:
                label = lm.group(1)
                j += lm.end()
            body = body[: m.start()] + body[j:].lstrip().removeprefix("\\\\")
            self.n_tab += 1
            if label:
                self.labels[label] = str(self.n_tab)
            caption = f'<caption id="{_slug(label)}">Table {self.n_tab}: {self.inline(cap)}</caption>' if label else \
                f"<caption>Table {self.n_tab}: {self.inline(cap)}</caption>"
        if r"\endfirsthead" in body:  # longtable: the first header, then (repeated header) \endhead ... \endfoot
            first, rest = body.split(r"\endfirsthead", 1)
            rest = rest.split(r"\endfoot", 1)[-1]
            body = first + rest
        for cmd in (r"\toprule", r"\bottomrule", r"\hline", r"\endhead", r"\endfoot"):
            body = body.replace(cmd, "")
        parts = body.split(r"\midrule", 1)
        head_rows = _rows(parts[0]) if len(parts) == 2 else []
        body_rows = _rows(parts[-1])
        out = ["<table>", caption] if caption else ["<table>"]
        if head_rows:
            out.append("<thead>" + "".join("<tr>" + "".join(f"<th>{self.inline(c)}</th>" for c in r) + "</tr>"
                                           for r in head_rows) + "</thead>")
        out.append("<tbody>" + "".join("<tr>" + "".join(f"<td>{self.inline(c)}</td>" for c in r) + "</tr>"
                                       for r in body_rows) + "</tbody></table>")
        return "".join(out)

    def figure(self, body: str) -> str:
        m = re.search(r"\\includegraphics(\[[^\]]*\])?\{([^{}]*)\}", body)
        cap = ""
        cm = re.search(r"\\caption\{", body)
        label = ""
        if cm:
            cap, j = _group(body, cm.end() - 1)
            lm = re.match(r"\s*\\label\{([^{}]*)\}", body[j:])
            label = lm.group(1) if lm else ""
        self.n_fig += 1
        if label:
            self.labels[label] = str(self.n_fig)
        img = ""
        if m:
            rel = m.group(2)
            # the SVG, or the PNG when the figures were written without SVG
            found = [(p, mime) for p, mime in (((self.out_dir / rel).with_suffix(".svg"), "svg+xml"),
                                                ((self.out_dir / rel).with_suffix(".png"), "png"))
                     if p.is_file()] if self.out_dir is not None else []
            if found:
                path, mime = found[0]
                data = base64.b64encode(path.read_bytes()).decode("ascii")
                alt = html.escape(re.sub(r"<[^>]+>", "", self.inline(cap))[:200], quote=True)
                img = f'<img src="data:image/{mime};base64,{data}" alt="{alt}">'
                self.figures.append(rel)
            else:
                self.missing.append(rel)
                img = f'<div class="notcomputed">figure {html.escape(rel)}: no SVG was written</div>'
        ident = f' id="{_slug(label)}"' if label else ""
        return f"<figure{ident}>{img}<figcaption>Figure {self.n_fig}: {self.inline(cap)}</figcaption></figure>"

    def itemize(self, body: str) -> str:
        items = [x for x in re.split(r"\\item\b", body)[1:]]
        return "<ul>" + "".join(f"<li>{self.inline(x.strip())}</li>" for x in items) + "</ul>"

    def heading(self, level: int, title: str, label: str) -> str:
        if level == 1:
            self.sec = [self.sec[0] + 1, 0]
            num = chr(ord("A") + self.sec[0] - 1) if self.appendix else str(self.sec[0])
        else:
            self.sec[1] += 1
            num = (chr(ord("A") + self.sec[0] - 1) if self.appendix else str(self.sec[0])) + f".{self.sec[1]}"
        ident = _slug(label) if label else f"sec-{num.replace('.', '-')}"
        if label:
            self.labels[label] = num
        text = self.inline(title)
        self.sections.append((level, ident, f"{num} {text}"))
        tag = "h2" if level == 1 else "h3"
        return f'<{tag} id="{ident}">{num}&ensp;{text}</{tag}>'

    def blocks(self, tex: str) -> str:
        out: list[str] = []
        para: list[str] = []
        pending: list[str] = []  # a \paragraph heading runs into its paragraph, as in LaTeX

        def flush() -> None:
            text = "".join(para).strip()
            para.clear()
            if text or pending:
                out.append(f"<p>{''.join(pending)}{self.inline(text)}</p>")
                pending.clear()

        i = 0
        pat = re.compile(r"\\(section|subsection)\*?\{|\\paragraph\{|\\begin\{(equation\*?|figure|center|itemize|"
                         r"enumerate|longtable|tabular|abstract)\}|\\\[|\\appendix\b|\\(notcomputed|notebox)\{|\n\s*\n")
        while i < len(tex):
            m = pat.search(tex, i)
            if not m:
                para.append(tex[i:])
                break
            para.append(tex[i:m.start()])
            tok = m.group(0)
            j = m.end()
            if tok.startswith("\n"):
                flush()
            elif m.group(1):
                flush()
                title, j = _group(tex, j - 1)
                lm = re.match(r"\s*\\label\{([^{}]*)\}", tex[j:])
                label = ""
                if lm:
                    label = lm.group(1)
                    j += lm.end()
                out.append(self.heading(1 if m.group(1) == "section" else 2, title, label))
            elif tok.startswith(r"\paragraph"):
                flush()
                title, j = _group(tex, j - 1)
                pending.append(f'<span class="para">{self.inline(title)}</span>')
            elif tok == r"\appendix":
                flush()
                self.appendix = True
                self.sec = [0, 0]
            elif m.group(3):
                flush()
                arg, j = _group(tex, j - 1)
                head = "<strong>Not computed:</strong> " if m.group(3) == "notcomputed" else ""
                out.append(f'<div class="{m.group(3)}">{head}{self.inline(arg)}</div>')
            elif tok == r"\[":
                flush()
                k = tex.find(r"\]", j)
                out.append(self.display(tex[j:k]))
                j = k + 2
            else:
                env = m.group(2)
                end = f"\\end{{{env}}}"
                k = _find_end(tex, j, env)
                body = tex[j:k]
                j = k + len(end)
                flush()
                if env.startswith("equation"):
                    out.append(self.display(body))
                elif env == "figure":
                    out.append(self.figure(body[_opt(body, 0):]))
                elif env in ("itemize", "enumerate"):
                    out.append(self.itemize(body))
                elif env in ("longtable", "tabular"):
                    _, b = _group(body, 0) if body.startswith("{") else ("", 0)
                    out.append(self.table(body[b:]))
                elif env == "abstract":
                    out.append(f'<div class="abstract"><b>Abstract</b>{self.inline(body)}</div>')
                else:  # center: its content as blocks
                    out.append(self.blocks(body))
            i = j
        flush()
        return "\n".join(out)


def _find_end(tex: str, j: int, env: str) -> int:
    """Index of the ``\\end{env}`` that closes the environment opened before ``j`` (nesting kept)."""
    depth, k = 1, j
    b, e = f"\\begin{{{env}}}", f"\\end{{{env}}}"
    while depth:
        nb, ne = tex.find(b, k), tex.find(e, k)
        if ne < 0:
            return len(tex)
        if 0 <= nb < ne:
            depth += 1
            k = nb + len(b)
        else:
            depth -= 1
            k = ne + (0 if depth == 0 else len(e))
    return k


def _rows(body: str) -> list[list[str]]:
    rows = []
    for r in _split_top(body, "\\\\"):
        r = r.strip()
        if not r or r in ("}",):
            continue
        rows.append([c.strip() for c in _split_top(r, "&")])
    return rows


#: What ``_split_top`` looks at: an escaped pair (``\\x``, skipped whole), math, groups, ``&``.
_SPLIT_TOKENS = re.compile(r"\\.|[${}&]", re.S)


def _split_top(s: str, sep: str) -> list[str]:
    """Split ``s`` at ``sep`` (``\\\\`` or ``&``) outside braces and math, not at an escaped ``\\&``."""
    out, depth, start, in_math = [], 0, 0, False
    for m in _SPLIT_TOKENS.finditer(s):
        tok = m.group()
        if tok[0] == "\\":
            if tok == sep and depth == 0 and not in_math:
                out.append(s[start:m.start()])
                start = m.end()
        elif tok == "$":
            in_math = not in_math
        elif tok == "{":
            depth += 1
        elif tok == "}":
            depth -= 1
        elif tok == sep and depth == 0 and not in_math:
            out.append(s[start:m.start()])
            start = m.end()
    out.append(s[start:])
    return out


def _slug(label: str) -> str:
    return re.sub(r"[^A-Za-z0-9_-]+", "-", label).strip("-") or "x"


def _preamble_field(tex: str, name: str) -> str:
    m = re.search(rf"\\{name}\{{", tex)
    if not m:
        return ""
    val, _ = _group(tex, m.end() - 1)
    return val


def latex_to_html(tex: str, out_dir: str | Path | None = None) -> HtmlReport:
    """Convert the report's LaTeX source to a self-contained HTML page.

    Parameters
    ----------
    tex : the LaTeX source written by :func:`motorlink.reports.latex.build_report`.
    out_dir : the folder the figure paths are relative to (their ``.svg`` is inlined).
    """
    conv = _Converter(Path(out_dir) if out_dir is not None else None)
    start = tex.find(r"\begin{document}")
    end = tex.rfind(r"\end{document}")
    if start < 0 or end < 0:
        raise ValueError("latex_to_html: not a LaTeX document (no \\begin{document} ... \\end{document})")
    body = tex[start + len(r"\begin{document}"):end]
    body = re.sub(r"(?m)^%.*$", "", body)
    body = re.sub(r"(?<!\\)%[^\n]*", "", body)
    body = body.replace(r"\maketitle", "").replace(r"\tableofcontents", "\n\n\x00TOC\x00\n\n")
    body = re.sub(r"(?m)^\{\\(small|footnotesize|scriptsize|renewcommand\{\\arraystretch\}\{[0-9.]+\})\s*$", "", body)
    body = re.sub(r"(?m)^\}\s*$", "", body)
    # labels of the figures and tables first, so that forward \ref's resolve: two passes
    conv.blocks(body)
    labels = dict(conv.labels)
    conv2 = _Converter(conv.out_dir)
    conv2.labels = labels
    main = conv2.blocks(body)
    toc = ['<nav class="toc"><strong>Contents</strong><ol>']
    open_sub = False
    for level, ident, title in conv2.sections:
        if level == 1:
            if open_sub:
                toc.append("</ol></li>")
                open_sub = False
            toc.append(f'<li><a href="#{ident}">{title}</a>')
            toc.append("<ol>")
            open_sub = True
        else:
            toc.append(f'<li><a href="#{ident}">{title}</a></li>')
    if open_sub:
        toc.append("</ol></li>")
    toc.append("</ol></nav>")
    toc_html = "".join(toc).replace("<ol></ol>", "")
    main = main.replace("<p>\x00TOC\x00</p>", toc_html).replace("\x00TOC\x00", toc_html)
    title = conv2.inline(_preamble_field(tex, "title").replace(r"\\[0.3em]", " ").replace("\\\\", " "))
    author = conv2.inline(_preamble_field(tex, "author"))
    date = conv2.inline(_preamble_field(tex, "date"))
    plain_title = re.sub(r"<[^>]+>", "", title)
    page = ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>{plain_title}</title>"
            f"<style>{_CSS}</style></head><body>\n<h1>{title}</h1><p class=\"meta\">{author}<br>{date}</p>\n"
            f"{main}\n</body></html>\n")
    return HtmlReport(page, conv2.sections, conv2.figures, conv2.equations, conv2.unknown, conv2.missing)


def write_html(tex: str, path: str | Path, out_dir: str | Path | None = None) -> HtmlReport:
    """Write :func:`latex_to_html` of ``tex`` to ``path`` (figures relative to ``out_dir``,
    default the folder of ``path``)."""
    path = Path(path)
    rep = latex_to_html(tex, path.parent if out_dir is None else out_dir)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(rep.text, encoding="utf-8")
    _mathml_memo.flush()  # the new conversions, for the next report
    return rep

