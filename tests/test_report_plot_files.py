"""``--plot x.png`` writes x.png and nothing else (issue 14); a stem still gives PDF + PNG."""
from __future__ import annotations

from motorlink.cli import main
from motorlink.reports.plotting.style import new_figure, save_figure


def test_cli_plot_writes_only_the_file_asked_for(tmp_path):
    target = tmp_path / "modes.png"
    assert main(["modes", "paper-1links", "--angles", "0:360:90", "--count", "3", "--plot", str(target)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["modes.png"]
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_save_figure_suffix_and_stem(tmp_path):
    fig, ax = new_figure()
    ax.plot([0, 1], [0, 1])
    assert save_figure(fig, tmp_path / "a.svg") == [tmp_path / "a.svg"]
    fig, ax = new_figure()
    written = save_figure(fig, tmp_path / "b")
    assert sorted(p.name for p in written) == ["b.pdf", "b.png"]
    fig, ax = new_figure()
    assert [p.name for p in save_figure(fig, tmp_path / "run.v2")] == ["run.v2.pdf", "run.v2.png"]
    assert (tmp_path / "a.svg").read_text().lstrip().startswith("<?xml")
