"""Fixtures shared by several test modules."""
from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def paper_quick_analysis(tmp_path_factory):
    """One quick ``motorlink analyze paper-1links`` run (no PDF), shared by the report tests
    (test_report.py, test_report_html.py, test_report_html_browser.py): about a minute on two
    slow cores, so it is made once per session."""
    from motorlink.reports import analyze

    out = tmp_path_factory.mktemp("analyze") / "paper-1links"
    return analyze.run_analysis("paper-1links", out, quick=True, pdf=False, progress=False)
