"""On-disk memo of the MathML of report.html's formulas (data only; issue 15, goal 5).

report.html converts every formula of report.tex to MathML with latex2mathml
(:func:`motorlink.reports.html.math_to_mathml`): about 500 distinct formulas per main job, 0.4-0.6 s,
the same strings every time a design is analysed again. This memo keeps ``formula -> MathML`` in
``<cache directory>/mathml.json`` (:mod:`motorlink.json_memo`: key, checksum, atomic writes), so a
later process converts only the formulas it has not seen.

* **Key**: the memo format, latex2mathml's version and the source of :mod:`.html` (which cleans the
  LaTeX before the conversion).
* **Data, checked before use**: every stored value must parse as XML whose elements are all
  MathML presentation elements of :data:`ELEMENTS` with attributes of :data:`ATTRIBUTES` only (no
  script, no links, no event handlers): a forged entry cannot put markup other than MathML into
  report.html. A file that fails is ignored with a ``RuntimeWarning`` and replaced on the next write.
* Entries are named by SHA-256 of ``(display, formula)``; at most :data:`MAX_ENTRIES`, a full memo
  starts again empty. New conversions are written once per report (:func:`flush`).
  ``MOTORLINK_MATHML_MEMO=0`` turns the memo off.

Hands MathML strings to :func:`motorlink.reports.html.math_to_mathml`.
"""
from __future__ import annotations

import hashlib
import xml.etree.ElementTree as ET
from functools import lru_cache
from pathlib import Path

from ..files import cache_directory
from ..json_memo import enabled, memo_key, read_memo, write_memo

__all__ = ["ATTRIBUTES", "ELEMENTS", "MAX_ENTRIES", "flush", "lookup", "memo_path", "remember", "valid_mathml"]

#: Largest number of formulas kept (a main job has about 500).
MAX_ENTRIES = 20000
_FORMAT = 1
_NS = "{http://www.w3.org/1998/Math/MathML}"
#: MathML presentation elements a stored value may contain (MathML 3, chapter 3).
ELEMENTS = frozenset({
    "math", "mi", "mn", "mo", "mtext", "mspace", "ms", "mglyph", "mrow", "mfrac", "msqrt", "mroot", "mstyle",
    "merror", "mpadded", "mphantom", "mfenced", "menclose", "msub", "msup", "msubsup", "munder", "mover",
    "munderover", "mmultiscripts", "mprescripts", "none", "mtable", "mtr", "mlabeledtr", "mtd", "maligngroup",
    "malignmark", "mstack", "mlongdiv", "msgroup", "msrow", "mscarries", "mscarry", "msline", "semantics",
    "annotation",
})
#: Attributes a stored element may carry (presentation attributes; no href, no event handlers).
ATTRIBUTES = frozenset({
    "display", "xmlns", "mathvariant", "mathsize", "mathcolor", "mathbackground", "dir", "stretchy", "fence",
    "form", "separator", "lspace", "rspace", "minsize", "maxsize", "symmetric", "largeop", "movablelimits",
    "accent", "accentunder", "width", "height", "depth", "linethickness", "numalign", "denomalign", "bevelled",
    "displaystyle", "scriptlevel", "columnalign", "rowalign", "columnspacing", "rowspacing", "columnlines",
    "rowlines", "frame", "framespacing", "equalrows", "equalcolumns", "notation", "open", "close",
    "separators", "columnspan", "rowspan", "align", "voffset", "encoding", "subscriptshift",
    "superscriptshift", "linebreak",
})
_ENTRIES: dict[str, str] | None = None  # this process's view of the file
_PENDING = False  # conversions not yet written


def memo_path() -> Path:
    """The memo file, ``<cache directory>/mathml.json`` (not created)."""
    return cache_directory() / "mathml.json"


def _enabled() -> bool:
    return enabled("MOTORLINK_MATHML_MEMO")


@lru_cache(maxsize=1)
def _key() -> str:
    """SHA-256 of the memo format, latex2mathml's version and the source of :mod:`.html`."""
    return memo_key(_FORMAT, "latex2mathml", Path(__file__).parent / "html.py")


def valid_mathml(text: object) -> bool:
    """Whether ``text`` is one ``<math>`` element of MathML presentation elements and attributes only."""
    if not isinstance(text, str) or not text.startswith("<math") or "<!" in text:
        return False  # no DOCTYPE or ENTITY declarations (nothing for the parser to expand)
    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return False
    for el in root.iter():
        tag = el.tag[len(_NS):] if el.tag.startswith(_NS) else None
        if tag not in ELEMENTS or any(a not in ATTRIBUTES for a in el.attrib):
            return False
    return root.tag == _NS + "math"


def _name(tex: str, display: bool) -> str:
    return hashlib.sha256(f"{int(display)}|{tex}".encode()).hexdigest()[:40]


def _load() -> dict[str, str]:
    global _ENTRIES
    if _ENTRIES is None:
        _ENTRIES = read_memo(memo_path(), _key(), lambda name, value: valid_mathml(value), "MathML memo",
                             "converting with latex2mathml")
    return _ENTRIES


def lookup(tex: str, display: bool) -> str | None:
    """The remembered MathML of ``tex``, or None."""
    if not _enabled():
        return None
    return _load().get(_name(tex, display))


def remember(tex: str, display: bool, mathml: str) -> None:
    """Keep a conversion (written by :func:`flush`)."""
    global _PENDING
    if not (_enabled() and valid_mathml(mathml)):
        return
    entries = _load()
    if len(entries) >= MAX_ENTRIES:
        entries.clear()
    entries[_name(tex, display)] = mathml
    _PENDING = True


def flush() -> None:
    """Write the conversions remembered since the last write (a failed write only warns)."""
    global _PENDING
    if _PENDING and _ENTRIES is not None:
        write_memo(memo_path(), _key(), _ENTRIES, "MathML memo", "report.html is still written")
        _PENDING = False
