"""report.html (reports/html.py): the same report as the LaTeX source, readable without TeX.

Checked against the LaTeX source it is converted from (an independent count of its
sections, equations, tables and figures by regular expressions), and the MathML against
what latex2mathml makes of the same strings.
"""
from __future__ import annotations

import re
from html.parser import HTMLParser

import pytest

from motorlink.reports import html as H


class _Collect(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.tags: dict[str, int] = {}
        self.h2: list[str] = []
        self._in_h2 = False
        self.imgs: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.tags[tag] = self.tags.get(tag, 0) + 1
        if tag == "h2":
            self._in_h2 = True
            self.h2.append("")
        if tag == "img":
            self.imgs.append(dict(attrs).get("src", ""))

    def handle_endtag(self, tag):
        if tag == "h2":
            self._in_h2 = False

    def handle_data(self, data):
        if self._in_h2:
            self.h2[-1] += data


@pytest.fixture(scope="module")
def report(paper_quick_analysis):
    tex = paper_quick_analysis.report_tex.read_text(encoding="utf-8")
    text = paper_quick_analysis.report_html.read_text(encoding="utf-8")
    c = _Collect()
    c.feed(text)
    return tex, text, c


def test_same_sections_as_the_latex_report(report):
    tex, _, c = report
    titles = re.findall(r"\\section\{([^{}]*(?:\{[^{}]*\}[^{}]*)*)\}", tex)
    assert len(c.h2) == len(titles) >= 10
    for h, t in zip(c.h2, titles):
        plain = re.sub(r"\\[A-Za-z]+|[{}$\\]", "", t).replace("~", " ").strip()
        words = [w for w in re.findall(r"[A-Za-z]{4,}", plain)]
        assert all(w in h for w in words), (h, t)


def test_equations_tables_and_figures_all_there(report, paper_quick_analysis):
    tex, text, c = report
    body = tex[tex.index(r"\begin{document}"):]
    n_eq = len(re.findall(r"\\begin\{equation\}", body)) + len(re.findall(r"\\\[", body))
    assert text.count('class="eq"') == n_eq
    n_tab = len(re.findall(r"\\begin\{(longtable|tabular)\}", body))
    assert c.tags.get("table", 0) == n_tab
    n_fig = len(re.findall(r"\\begin\{figure\}", body))
    assert len(c.imgs) == n_fig >= 5
    assert all(s.startswith("data:image/svg+xml;base64,") for s in c.imgs)  # self-contained
    assert 'src="figures/' not in text and "http" not in re.sub(r'xmlns="http[^"]*"', "", text)


def test_no_command_left_unconverted(paper_quick_analysis):
    tex = paper_quick_analysis.report_tex.read_text(encoding="utf-8")
    rep = H.latex_to_html(tex, paper_quick_analysis.out_dir)
    assert rep.unknown == {}, rep.unknown
    assert not rep.missing_figures
    assert "merror" not in rep.text and "math-unconverted" not in rep.text
    bare = re.findall(r".{30}&(?![A-Za-z]+;|#x?[0-9A-Fa-f]+;).{10}", rep.text)
    assert not bare, f"unescaped & (e.g. an alignment mark latex2mathml kept): {bare[:3]}"
    assert not re.search(r"\\(begin|end|section|texttt|textbf|paragraph|caption)\b", re.sub(r"<math.*?</math>", "",
                                                                                            rep.text, flags=re.S))


def test_mathml_is_latex2mathml_of_the_same_string():
    from latex2mathml.converter import convert

    tex = r"\ddot\eta_1+2\xi_1\omega_1\dot\eta_1+\omega_1^2\eta_1=F_{0D1}\cos(\Omega_1 t)"
    assert H.math_to_mathml(tex) == convert(tex)
    # the equation number is taken out of the formula and shown beside it
    conv = H.latex_to_html("\\begin{document}\n\\begin{equation}a=b\\tag{36}\\end{equation}\n\\end{document}")
    assert '<span class="eqno">(36)</span>' in conv.text and "tag" not in conv.text.split("<math")[1]


def test_tables_are_real_tables_with_escapes_resolved():
    tex = ("\\begin{document}\n\\begin{longtable}{lr}\n\\caption{Two rows.}\\label{tab:x}\\\\\n\\toprule\n"
           "a \\& b & $x_1$ \\\\\n\\midrule\n\\endfirsthead\n\\toprule\na \\& b & $x_1$ \\\\\n\\midrule\n\\endhead\n"
           "\\bottomrule\n\\endfoot\n10\\,\\% & \\texttt{p\\_q} \\\\\n3 & 4 \\\\\n\\end{longtable}\n"
           "See Table~\\ref{tab:x}.\n\\end{document}")
    rep = H.latex_to_html(tex)
    assert rep.text.count("<th>") == 2 and rep.text.count("<tr>") == 3  # the repeated head is dropped
    assert "a &amp; b" in rep.text and "<code>p_q</code>" in rep.text and "10&#8201;%" in rep.text
    assert '<a href="#tab-x" data-ref="tab:x">1</a>' in rep.text and 'id="tab-x"' in rep.text


def test_missing_svg_is_said(tmp_path):
    tex = ("\\begin{document}\n\\begin{figure}[tbp]\n\\centering\n\\includegraphics[width=\\linewidth]"
           "{figures/none.pdf}\n\\caption{A figure.}\\label{fig:none}\n\\end{figure}\n\\end{document}")
    rep = H.write_html(tex, tmp_path / "r.html")
    assert rep.missing_figures == ["figures/none.pdf"]
    assert "no SVG was written" in (tmp_path / "r.html").read_text()


def test_not_a_document_is_refused():
    with pytest.raises(ValueError, match="not a LaTeX document"):
        H.latex_to_html("no document here")
