"""Fixtures shared by several test modules."""
from __future__ import annotations

import collections
import functools
import os

import pytest

from motorlink.symbolic import cache as symbolic_cache
from motorlink.symbolic import models as symbolic_models


@pytest.fixture(scope="session")
def paper_quick_analysis(tmp_path_factory):
    """One quick ``motorlink analyze paper-1links`` run (no PDF), shared by the report tests
    (test_report.py, test_report_html.py, test_report_html_browser.py): about a minute on two
    slow cores, so it is made once per session."""
    from motorlink.reports import analyze

    out = tmp_path_factory.mktemp("analyze") / "paper-1links"
    return analyze.run_analysis("paper-1links", out, quick=True, pdf=False, progress=False)


# --- one symbolic cache for the whole session (issue 13: the cold derivation ran twice) --------
#
# The symbolic element models (motorlink.symbolic.element_models) take about 100 s to derive cold
# on two slow cores. Before, the symbolic test modules pointed MOTORLINK_CACHE_DIR at a fresh
# session folder while every other test (and every subprocess: CLI, examples) used the user's
# cache, so a cold machine derived the paper's model twice and a warm one still once. Now the
# whole session, subprocesses included, uses one folder: $MOTORLINK_CACHE_DIR if set (CI can point
# it at a cached folder), else motorlink's default user cache. Entries are keyed by the source hash
# of motorlink.symbolic and checksummed, so a reused entry is the derivation of the current code.
# Tests of the cache logic itself (tests/test_symbolic_casadi.py) use their own tmp_path.

_DERIVATIONS: list[tuple[int, int]] = []


def pytest_configure(config):
    """Fix the session's cache folder and count the cold derivations made in this process."""
    os.environ["MOTORLINK_CACHE_DIR"] = str(symbolic_cache.cache_directory().resolve())
    derive = symbolic_models.derive_element_models

    @functools.wraps(derive)
    def counted(eccentricity_order: int = 2, mmf_pole_pairs: int = 1):
        _DERIVATIONS.append((int(eccentricity_order), int(mmf_pole_pairs)))
        return derive(eccentricity_order, mmf_pole_pairs)

    symbolic_models.derive_element_models = counted


def pytest_terminal_summary(terminalreporter):
    """One line: how many cold symbolic derivations this session made, per (order, P)."""
    counts = collections.Counter(_DERIVATIONS)
    listed = ", ".join(f"order {o}, P {p}: {n}" for (o, p), n in sorted(counts.items())) or "none"
    terminalreporter.write_line(f"symbolic derivations in this process (cache {os.environ['MOTORLINK_CACHE_DIR']}): "
                                f"{len(_DERIVATIONS)} ({listed})")
