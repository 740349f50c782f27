"""Fixtures shared by several test modules."""
from __future__ import annotations

import collections
import functools
import os
import sys

import pytest

from motorlink import symbolic
from motorlink.symbolic import cache as symbolic_cache
from motorlink.symbolic import models as symbolic_models

import background_runs


#: ``motorlink analyze paper-1links --quick --no-pdf`` in a fresh interpreter, run in the background
#: (tests/background_runs.py) when a collected test uses :func:`paper_quick_analysis`: it fills the
#: session's figure cache (the 12 figures in 3 formats, about 20 s of drawing) and multiple-scales
#: cache with the very entries the fixture's own run then reads. Its outcome is not a test result:
#: whatever it did not store, the fixture's run computes and draws itself.
QUICK_ANALYSIS_WARMUP = background_runs.job(
    "quick analysis cache warm-up",
    lambda folder: [sys.executable, "-m", "motorlink.cli", "analyze", "paper-1links", "--quick", "--no-pdf",
                    "--out", str(folder / "paper-1links")],
    needs_element_models=True, timeout=900)


@pytest.fixture(scope="session")
def paper_quick_analysis(tmp_path_factory):
    """One quick ``motorlink analyze paper-1links`` run (no PDF), shared by the report tests
    (test_report.py, test_report_html.py, test_report_html_browser.py): about a minute on two
    slow cores, so it is made once per session. If the background warm-up
    (:data:`QUICK_ANALYSIS_WARMUP`) is running it is waited for; if it has not started it is
    dropped (this run would wait longer for it than it saves)."""
    from motorlink.reports import analyze

    if QUICK_ANALYSIS_WARMUP.running():
        QUICK_ANALYSIS_WARMUP.result()
    else:
        background_runs.drop(QUICK_ANALYSIS_WARMUP.key)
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
    config.addinivalue_line("markers", "background(key): the test checks the fresh-interpreter run KEY of "
                            "tests/background_runs.py, started early in the background")
    # a cold cache: the paper's element models are derived by a fresh interpreter while this one
    # collects (10-15 s); element_models here waits for it, then reads its entry
    load = symbolic_models.element_models

    @functools.wraps(load)
    def after_the_background_derivation(eccentricity_order: int = 2, mmf_pole_pairs: int = 1, *,
                                        cache: bool = True):
        if ELEMENTS_DERIVATION.running():
            ELEMENTS_DERIVATION.result()
        return load(eccentricity_order, mmf_pole_pairs, cache=cache)

    symbolic_models.element_models = symbolic.element_models = after_the_background_derivation
    if not config.option.collectonly and not _element_models_ready():
        ELEMENTS_DERIVATION.start(dict(os.environ, OPENBLAS_NUM_THREADS="1"))


# --- fresh-interpreter runs on the second core (tests/background_runs.py) -------------------------
#
# The examples and the README's example run as subprocesses for 10-25 s each while pytest waits.
# They are started in the background one at a time, as soon as the session's cache holds the paper's
# element models (they read them instead of deriving them beside the session), and each test waits
# for its run and checks it as before.

_ELEMENTS_ENTRY: list = []

#: The paper's element models (order 2, P 1) derived into the session's cache by a fresh interpreter,
#: started in pytest_configure when the cache lacks them (the element_models of motorlink itself).
_DERIVE = "from motorlink.symbolic import element_models; print(element_models().source)"
ELEMENTS_DERIVATION = background_runs.job("element models", lambda folder: [sys.executable, "-c", _DERIVE],
                                          timeout=900)


def _element_models_ready() -> bool:
    """The session's cache holds the (order 2, P 1) element models (the key of element_models)."""
    if not _ELEMENTS_ENTRY:
        key = symbolic_cache.cache_key({"elements": ["motor", "beam"], "eccentricity_order": 2, "mmf_pole_pairs": 1})
        _ELEMENTS_ENTRY.append(symbolic_cache.entry_path(key))
    return _ELEMENTS_ENTRY[0].exists()


def pytest_collection_finish(session):
    """Plan the background runs of the collected tests (in their order) and start the first."""
    if session.config.option.collectonly:
        return
    keys = [m.args[0] for item in session.items for m in item.iter_markers("background")]
    users = [i for i, item in enumerate(session.items) if "paper_quick_analysis" in getattr(item, "fixturenames", ())]
    if users and users[0] >= 200:  # other tests to run beside it first (else the fixture would wait for it)
        keys.append(QUICK_ANALYSIS_WARMUP.key)  # last: the runs that tests check come first
    background_runs.plan(keys)
    background_runs.start_next(_element_models_ready())


def pytest_runtest_logfinish(nodeid, location):
    """After each test: start the next background run if none is running."""
    background_runs.start_next(_element_models_ready())


def pytest_unconfigure(config):
    """Stop what still runs and remove the runs' folders."""
    background_runs.stop_all()


def pytest_terminal_summary(terminalreporter):
    """One line: how many cold symbolic derivations this session made, per (order, P), and whether
    the background one was made."""
    counts = collections.Counter(_DERIVATIONS)
    listed = ", ".join(f"order {o}, P {p}: {n}" for (o, p), n in sorted(counts.items())) or "none"
    job = ELEMENTS_DERIVATION
    if job.tried() and not job.running():
        done = job.result()
        background = ("1 (order 2, P 1)" if done.returncode == 0 and done.stdout.strip() == "derived"
                      else f"failed (exit status {done.returncode}): {done.stderr.strip()[-300:]}")
    else:
        background = "none" if not job.tried() else "stopped unfinished"
    terminalreporter.write_line(f"symbolic derivations in this process (cache {os.environ['MOTORLINK_CACHE_DIR']}): "
                                f"{len(_DERIVATIONS)} ({listed}); in the background: {background}")


@pytest.fixture(autouse=True)
def _close_figures():
    """Close the figures a test left open (``.plot()`` without a path returns an open figure, as a
    user wants it): without this, matplotlib warned of more than 20 open figures late in the run.
    pyplot is not imported here (only closed when some test imported it)."""
    yield
    plt = sys.modules.get("matplotlib.pyplot")
    if plt is not None:
        plt.close("all")
