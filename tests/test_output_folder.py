"""Output folders and files never lose or mix up results (issue 12 §3).

Each test is one item of the issue: a user's non-empty folder refused, an earlier
motorlink output replaced only with force (else a fresh sibling, said), staging with a
rename at the end, a lock refusing a concurrent run, an interrupted run leaving nothing
that looks complete, and single output files never overwritten without force.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import warnings

import pytest

from motorlink.errors import OutputError
from motorlink.reports.output_folder import (
    MARKER,
    OutputFolder,
    OutputFolderWarning,
    is_motorlink_output,
    write_new_file,
)


def _run(target, files, *, force=False):
    """A 'run' writing ``files`` (name -> text) through an OutputFolder; returns it."""
    with OutputFolder(target, force=force, tool="test") as folder:
        for name, text in files.items():
            p = folder.staging / name
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_text(text)
    return folder


def test_new_folder_gets_files_and_marker(tmp_path):
    out = tmp_path / "out"
    folder = _run(out, {"summary.json": "{}", "figures/a.png": "png"})
    assert folder.final == out
    assert sorted(p.name for p in out.iterdir()) == sorted([MARKER, "summary.json", "figures"])
    manifest = json.loads((out / MARKER).read_text())["files"]
    assert set(manifest) == {"summary.json", "figures/a.png"}
    assert is_motorlink_output(out)
    # nothing left beside it: no staging folder, no lock
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert out.stat().st_mode & 0o777 == 0o777 & ~_umask()  # as mkdir makes it, not mkdtemp's 0700


def test_empty_folder_is_used(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    assert _run(out, {"x.txt": "1"}).final == out
    assert (out / "x.txt").read_text() == "1"


def test_user_folder_is_refused_and_untouched(tmp_path):
    out = tmp_path / "thesis"
    out.mkdir()
    (out / "chapter1.tex").write_text("my work")
    with pytest.raises(OutputError, match=r"not empty and not a motorlink output folder.*chapter1\.tex"):
        _run(out, {"report.tex": "x"})
    with pytest.raises(OutputError, match="not a motorlink output folder"):
        _run(out, {"report.tex": "x"}, force=True)  # force never deletes a user's folder
    assert [p.name for p in out.iterdir()] == ["chapter1.tex"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis"]


def test_output_path_that_is_a_file(tmp_path):
    f = tmp_path / "out"
    f.write_text("data")
    with pytest.raises(OutputError, match="is a file, not a folder"):
        _run(f, {"a": "b"})
    assert f.read_text() == "data"


def test_earlier_output_goes_to_a_sibling_and_says_so(tmp_path):
    out = tmp_path / "out"
    _run(out, {"summary.json": "first", "only-in-first.csv": "1"})
    with pytest.warns(OutputFolderWarning, match=r"earlier motorlink output; writing into .*out-2"):
        folder = _run(out, {"summary.json": "second"})
    assert folder.final == tmp_path / "out-2"
    assert (out / "summary.json").read_text() == "first" and (out / "only-in-first.csv").exists()
    assert sorted(p.name for p in (tmp_path / "out-2").iterdir()) == [MARKER, "summary.json"]
    with pytest.warns(OutputFolderWarning, match="out-3"):
        assert _run(out, {"summary.json": "third"}).final == tmp_path / "out-3"


def test_force_replaces_the_whole_folder(tmp_path):
    out = tmp_path / "out"
    _run(out, {"summary.json": "first", "stale.csv": "from another design"})
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no sibling, no warning
        _run(out, {"summary.json": "second"}, force=True)
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "summary.json"]  # no stale file mixed in
    assert (out / "summary.json").read_text() == "second"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_force_refuses_hand_edited_or_added_files(tmp_path):
    out = tmp_path / "out"
    _run(out, {"report.tex": "generated", "summary.json": "{}"})
    (out / "report.tex").write_text("generated + my edits")
    (out / "notes.txt").write_text("mine")
    with pytest.raises(OutputError, match=r"report\.tex \(edited\).*notes\.txt \(added\)|notes\.txt \(added\).*report\.tex \(edited\)"):
        _run(out, {"report.tex": "new"}, force=True)
    assert (out / "report.tex").read_text() == "generated + my edits"
    assert (out / "notes.txt").read_text() == "mine"


def test_legacy_motorlink_folder_without_marker_is_recognised(tmp_path):
    out = tmp_path / "old"
    out.mkdir()
    (out / "summary.json").write_text(json.dumps({"headline": {"motorlink_version": "0.0.9"}}))
    (out / "report.tex").write_text("old")
    with pytest.warns(OutputFolderWarning):
        assert _run(out, {"summary.json": "{}"}).final == tmp_path / "old-2"
    _run(out, {"summary.json": "{}"}, force=True)
    assert not (out / "report.tex").exists()


def test_interrupted_run_leaves_nothing_that_looks_complete(tmp_path):
    out = tmp_path / "out"
    _run(out, {"summary.json": "old, complete"})
    with pytest.raises(KeyboardInterrupt):
        with OutputFolder(out, force=True) as folder:
            (folder.staging / "figures").mkdir()
            (folder.staging / "figures" / "half.png").write_text("partial")
            raise KeyboardInterrupt
    # the old output is intact and nothing new lies beside it; the lock is released
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "summary.json"]
    assert (out / "summary.json").read_text() == "old, complete"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_killed_run_leaves_a_hidden_unmarked_folder_and_a_stale_lock(tmp_path):
    """A process killed outright (SIGKILL) cannot clean up: what it leaves must not look
    complete, and its lock must not block the next run."""
    out = tmp_path / "out"
    script = textwrap.dedent(f"""
        import os
        from motorlink.reports.output_folder import OutputFolder
        f = OutputFolder({str(out)!r}).__enter__()
        (f.staging / "summary.json").write_text("partial")
        os._exit(9)  # no cleanup, as under SIGKILL
    """)
    subprocess.run([sys.executable, "-c", script], check=False, timeout=60)
    left = sorted(p.name for p in tmp_path.iterdir())
    assert not out.exists() and any(n.startswith(".out.motorlink-partial-") for n in left)
    assert ".out.motorlink.lock" in left
    assert not any(is_motorlink_output(tmp_path / n) for n in left)
    _run(out, {"summary.json": "complete"})  # the stale lock (dead pid) is removed
    assert (out / "summary.json").read_text() == "complete"


def test_a_second_concurrent_run_is_refused(tmp_path):
    out = tmp_path / "out"
    with OutputFolder(out) as first:
        (first.staging / "a.txt").write_text("first")
        with pytest.raises(OutputError, match=rf"another motorlink run \(pid {os.getpid()}"):
            with OutputFolder(out):
                pass
    assert (out / "a.txt").read_text() == "first"
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "a.txt"]


@pytest.mark.parametrize("err, said", [(PermissionError(13, "Permission denied"), "permission denied"),
                                       (OSError(30, "Read-only file system"), "read-only file system")])
def test_unwritable_parent_is_one_clean_error(tmp_path, monkeypatch, err, said):
    """The OS refusing the staging folder (permission bits, or a read-only mount: simulated,
    since the tests may run as root, whom permission bits do not stop)."""
    import tempfile

    def refuse(*a, **k):
        raise err

    monkeypatch.setattr(tempfile, "mkdtemp", refuse)
    with pytest.raises(OutputError, match=rf"cannot write into .*: {said}$"):
        _run(tmp_path / "out", {"a": "b"})
    assert list(tmp_path.iterdir()) == []  # the lock is released


def test_write_new_file_never_overwrites_unasked(tmp_path):
    p = tmp_path / "calibrated.toml"
    write_new_file(p, "first")
    with pytest.raises(OutputError, match="exists; pass --force"):
        write_new_file(p, "second")
    assert p.read_text() == "first"
    write_new_file(p, "second", force=True)
    assert p.read_text() == "second"
    assert oct(p.stat().st_mode & 0o777) == oct(0o666 & ~_umask())
    with pytest.raises(OutputError, match="is a folder"):
        write_new_file(tmp_path, "x")
    with pytest.raises(OutputError, match="does not exist"):
        write_new_file(tmp_path / "missing" / "f.tex", "x")
    assert sorted(x.name for x in tmp_path.iterdir()) == ["calibrated.toml"]  # no temporary left


def _umask() -> int:
    m = os.umask(0o022)
    os.umask(m)
    return m
