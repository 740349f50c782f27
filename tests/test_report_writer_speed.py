"""The main job's writer gives the same files on its faster paths (issue 15, goal 5).

References: the paths they replace, run here in the same process: the character loops of
``reports/html.py`` (written out below as they were), matplotlib's own per-parser mathtext
cache (the shared one switched off), and the figures drawn (the figure cache off). No
timing is asserted (speed lives in ``benchmarks/bench_main_job.py``).
"""
from __future__ import annotations

import html

import matplotlib as mpl
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from motorlink.reports import figure_cache as FC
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
    fig, axes = S.new_figure(2, 1, width=5.0, height=4.0, sharex=True)  # shared: a Grouper of axes
    t = np.linspace(1.0, 100.0, 300)
    for i, ax in enumerate(axes):
        ax.loglog(t, t ** (i + 1), label=rf"$\eta_{{{i + 1}}}$")  # log ticks: $\mathdefault{10^{2}}$
        # the minor log ticks (2-9 per decade) carry no label over 2+ decades, so no mathtext: they
        # were about 60 % of every drawing here (tick layout) and the same 20 mathtext strings are
        # parsed without them
        ax.minorticks_off()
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


# ----------------------------------------------------------------- the figure cache
@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A fresh cache folder, the cache on, reproducible SVG ids and PDF dates."""
    monkeypatch.setenv("MOTORLINK_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv(FC.ENV, "1")
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "0")
    with mpl.rc_context({"svg.hashsalt": "motorlink-test"}):
        yield tmp_path


FORMATS = ("pdf", "png", "svg")


def test_figure_key_is_equal_for_equal_figures_and_sees_every_change(cache):
    fig = _math_figure()
    key = FC.figure_key(fig, FORMATS)
    assert key is not None and FC.figure_key(fig, FORMATS) == key  # the key leaves the figure as it was
    assert FC.figure_key(_math_figure(), FORMATS) == key
    other = _math_figure()
    line = other.axes[0].lines[0]
    y = line.get_ydata().copy()
    y[7] = np.nextafter(y[7], np.inf)  # one number, one ulp
    line.set_ydata(y)
    assert FC.figure_key(other, FORMATS) != key
    assert FC.figure_key(_math_figure(), ("png",)) != key
    with mpl.rc_context({"lines.antialiased": False}):  # read when drawing, not when plotting
        assert FC.figure_key(_math_figure(), FORMATS) != key


def test_cached_files_are_the_files_a_drawing_gives(cache, monkeypatch):
    from PIL import Image

    drawn, hit = FC.save_cached(_math_figure(), cache / "first", FORMATS)
    assert not hit and [p.suffix for p in drawn] == [".pdf", ".png", ".svg"]
    copied, hit = FC.save_cached(_math_figure(), cache / "second", FORMATS)
    assert hit
    monkeypatch.setenv(FC.ENV, "0")  # the reference: drawn, the cache not read
    fresh, hit = FC.save_cached(_math_figure(), cache / "fresh", FORMATS)
    assert not hit
    for a, b, c in zip(drawn, copied, fresh):
        assert a.read_bytes() == b.read_bytes(), b.name
        if a.suffix == ".png":
            assert np.array_equal(np.asarray(Image.open(a)), np.asarray(Image.open(c)))
        else:
            assert a.read_bytes() == c.read_bytes(), c.name


def test_a_broken_entry_is_drawn_again_never_trusted(cache):
    FC.save_cached(_math_figure(), cache / "a", FORMATS)
    key = FC.figure_key(_math_figure(), FORMATS)
    png = FC.cache_folder() / key[:32] / "figure.png"
    png.write_bytes(png.read_bytes()[:100])  # truncated
    with pytest.warns(RuntimeWarning, match="broken"):
        paths, hit = FC.save_cached(_math_figure(), cache / "b", FORMATS)
    assert not hit and paths[1].read_bytes() == (cache / "a.png").read_bytes()
    assert FC.save_cached(_math_figure(), cache / "c", FORMATS)[1]  # rewritten whole


def test_off_unpicklable_and_file_names_are_drawn(cache, monkeypatch):
    import threading

    fig = _math_figure()
    fig.axes[0].lock = threading.Lock()  # nothing pickles a lock
    assert FC.figure_key(fig, FORMATS) is None
    assert not FC.save_cached(fig, cache / "lock", FORMATS)[1]
    assert not FC.cache_folder().exists()
    assert FC.save_cached(_math_figure(), cache / "x.png", ("png",)) == ([cache / "x.png"], False)  # a file name
    monkeypatch.setenv(FC.ENV, "off")
    assert not FC.enabled()
    FC.save_cached(_math_figure(), cache / "off", FORMATS)
    assert not FC.cache_folder().exists()


def test_least_recently_used_entries_go_first(cache, monkeypatch):
    import os

    monkeypatch.setattr(FC, "MAX_ENTRIES", 2)
    keys = []
    for i in range(3):
        fig = _math_figure()
        fig.axes[0].set_xlabel(f"label {i}")
        keys.append(FC.figure_key(fig, ("png",))[:32])
        FC.save_cached(fig, cache / f"f{i}", ("png",))
        os.utime(FC.cache_folder() / keys[-1], (1e9 + i, 1e9 + i))  # distinct ages
    assert sorted(p.name for p in FC.cache_folder().iterdir()) == sorted(keys[1:])


# ----------------------------------------------------------------- fewer figure formats
def test_figure_formats_are_checked():
    from motorlink.errors import DesignError
    from motorlink.reports import analyze as an

    assert an._figure_formats(None) == an.FIGURE_FORMATS == ("pdf", "png", "svg")
    assert an._figure_formats("svg, PNG") == ("png", "svg") and an._figure_formats([".pdf"]) == ("pdf",)
    with pytest.raises(DesignError, match="unknown gif; allowed: one or more of pdf, png, svg"):
        an._figure_formats("png,gif")
    with pytest.raises(DesignError, match="empty"):
        an._figure_formats(" , ")
    with pytest.raises(DesignError, match="report.tex needs pdf or png"):
        an._figure_formats("svg")


def test_png_only_report_includes_and_inlines_the_pngs(monkeypatch, tmp_path):
    """``analyze --figure-formats png``: PNGs only; report.tex includes them, report.html inlines
    them, pdflatex (when installed) builds report.pdf from them."""
    import json
    import shutil

    from motorlink import cli
    from motorlink.errors import ConvergenceError
    from motorlink.reports import analyze as an

    def not_run(job, st):
        raise ConvergenceError("not run in this test")  # only the material stage runs (one figure)

    for name in list(an._STAGE_FUNCS):
        if name != "material":
            monkeypatch.setitem(an._STAGE_FUNCS, name, not_run)
    monkeypatch.setenv(FC.ENV, "0")
    out = tmp_path / "out"
    args = ["analyze", "paper-1links", "--out", str(out), "--figure-formats", "png"]
    assert cli.main(args + ([] if shutil.which("pdflatex") else ["--no-pdf"])) == 1  # stages not computed
    figures = sorted(p.name for p in (out / "figures").iterdir())
    assert figures == ["material_crank.png"]
    tex = (out / "report.tex").read_text(encoding="utf-8")
    assert "{figures/material_crank.png}" in tex and "material_crank.pdf" not in tex
    page = (out / "report.html").read_text(encoding="utf-8")
    assert page.count('src="data:image/png;base64,') == 1 and "no SVG was written" not in page
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["outputs"]["figures"] == ["figures/material_crank"]
    if shutil.which("pdflatex"):
        assert (out / "report.pdf").read_bytes()[:5] == b"%PDF-", summary["outputs"]["pdf_reason"]
