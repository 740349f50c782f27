"""The main job's writer gives the same files on its faster paths (issue 15, goal 5).

References: the paths they replace, run here in the same process: the character loops of
``reports/html.py`` (written out below as they were), matplotlib's own per-parser mathtext
cache (the shared one switched off), and one render per format (the figure cache off). No
timing is asserted (speed lives in ``benchmarks/bench_main_job.py``).
"""
from __future__ import annotations

import html

import matplotlib as mpl
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from motorlink.reports import html as H
from motorlink.reports.plotting import style as S


# ----------------------------------------------------------------- report.html
def _split_top_reference(s: str, sep: str) -> list[str]:
    """``_split_top`` as it was: one character at a time."""
    out, depth, cur, i, in_math = [], 0, [], 0, False
    while i < len(s):
        ch = s[i]
        if ch == "\\" and s.startswith(sep, i) and sep == "\\\\" and depth == 0 and not in_math:
            out.append("".join(cur))
            cur = []
            i += 2
            continue
        if ch == "\\":
            cur.append(s[i:i + 2])
            i += 2
            continue
        if ch == "$":
            in_math = not in_math
        elif ch == "{":
            depth += 1
        elif ch == "}":
            depth -= 1
        if sep == "&" and ch == "&" and depth == 0 and not in_math:
            out.append("".join(cur))
            cur = []
            i += 1
            continue
        cur.append(ch)
        i += 1
    out.append("".join(cur))
    return out


@settings(max_examples=400, deadline=None)
@given(st.text(alphabet="ab \\${}&\n", max_size=40), st.sampled_from(["\\\\", "&"]))
def test_split_top_splits_where_the_character_loop_split(s, sep):
    assert H._split_top(s, sep) == _split_top_reference(s, sep)


def _plain_reference(s: str) -> str:
    """``inline`` on text without math or commands, as it was: one character at a time."""
    out, i = [], 0
    while i < len(s):
        ch = s[i]
        if ch in "{}":
            i += 1
            continue
        if ch == "\n":
            out.append(" ")
            i += 1
            continue
        hit = next((k for k in ("---", "--", "``", "''", "~") if s.startswith(k, i)), None)
        if hit:
            out.append(H._ESC[hit])
            i += len(hit)
            continue
        out.append(html.escape(ch, quote=False))
        i += 1
    return "".join(out)


@settings(max_examples=400, deadline=None)
@given(st.text(alphabet="ab -`'~&<>\"{}\n", max_size=40))
def test_plain_text_runs_give_the_character_loop_html(s):
    assert H._Converter(None).inline(s) == _plain_reference(s)


def test_backslash_escapes_are_tried_longest_first():
    assert H._ESC_COMMANDS == tuple(k for k in sorted(H._ESC, key=len, reverse=True) if k.startswith("\\"))
    assert H._Converter(None).inline(r"a\textbackslash{}b \dots{} c\,d 50\%") == "a\\b … c&#8201;d 50%"


def test_math_conversion_is_memoised_and_unchanged():
    from latex2mathml.converter import convert

    tex = r"\omega_{1}^{2} + \frac{a}{b}"
    H.math_to_mathml.cache_clear()
    first = H.math_to_mathml(tex, display=True)
    again = H.math_to_mathml(tex, display=True)
    assert first == again == convert(tex, display="block")
    assert H.math_to_mathml.cache_info().hits == 1


# ----------------------------------------------------------------- figures
def _math_figure():
    fig, axes = S.new_figure(2, 1, width=5.0, height=4.0)
    t = np.linspace(1.0, 100.0, 300)
    for i, ax in enumerate(axes):
        ax.loglog(t, t ** (i + 1), label=rf"$\eta_{{{i + 1}}}$")  # log ticks: $\mathdefault{10^{2}}$
        ax.set_xlabel(r"detuning $\sigma/2\pi$ [Hz]   ($10\Omega_{1}-\omega_{1} = \varepsilon\sigma$)")
        ax.set_title(rf"case {i}: $k\Omega_1 \approx \omega_{i + 1}$")
        ax.legend(loc="best")
    return fig


def _save(tmp_path, name, monkeypatch=None):
    if monkeypatch is not None:  # matplotlib's own cache: the shared one does not recognise the method
        monkeypatch.setattr(S, "_PARSE_ARGS", ["not", "this", "method"])
    with mpl.rc_context({"svg.hashsalt": "motorlink-test"}):  # reproducible SVG ids
        paths = S.save_figure(_math_figure(), tmp_path / name, formats=("png", "svg"))
    if monkeypatch is not None:
        monkeypatch.undo()
    return paths


def test_shared_mathtext_gives_the_same_png_and_svg(tmp_path, monkeypatch):
    from matplotlib.mathtext import MathTextParser
    from PIL import Image

    method = MathTextParser.__dict__["_parse_cached"]
    S._MATHTEXT.clear()
    ref_png, ref_svg = _save(tmp_path, "reference", monkeypatch)
    assert not S._MATHTEXT  # the reference used matplotlib's cache only
    png, svg = _save(tmp_path, "shared")
    assert S._MATHTEXT, "the shared cache was not used"
    assert MathTextParser.__dict__["_parse_cached"] is method  # restored after the save
    assert np.array_equal(np.asarray(Image.open(png)), np.asarray(Image.open(ref_png)))
    assert svg.read_bytes() == ref_svg.read_bytes()
    png2, svg2 = _save(tmp_path, "again")  # every string from the shared cache now
    assert np.array_equal(np.asarray(Image.open(png2)), np.asarray(Image.open(ref_png)))
    assert svg2.read_bytes() == ref_svg.read_bytes()
