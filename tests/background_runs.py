"""Fresh-interpreter runs started early, on the machine's otherwise idle second core.

A few tests run a script as a user would (``python examples/X.py``, the README's example): each
is a fresh interpreter that imports motorlink and computes for 10-25 s while the pytest process
waits, one core busy out of two. Here such a run is a :class:`Job`: the test module declares it
(:func:`job`) and marks its test with ``@pytest.mark.background(KEY)``; tests/conftest.py starts
the jobs of the collected tests one at a time in the background (those that read the element
models once the session's cache holds them, so that they read what the session derived instead
of deriving it again beside it), and the test waits for its job (:meth:`Job.result`) and checks
what it printed and wrote exactly as before. A job whose test comes before it was started is
started then (the run the test made before). Nothing a test checks changes: the same command,
environment, working folder and timeout, only when it starts.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

_JOBS: dict[str, Job] = {}


@dataclass
class Job:
    """One fresh-interpreter run: ``args`` (a function of the job's folder) run in that folder."""

    key: str
    args: Callable[[Path], list[str]]
    prepare: Callable[[Path], None] | None = None
    needs_element_models: bool = False
    timeout: float = 600.0
    folder: Path | None = None
    proc: subprocess.Popen | None = field(default=None, repr=False)
    started: float = 0.0
    _done: subprocess.CompletedProcess | None = field(default=None, repr=False)
    _error: Exception | None = field(default=None, repr=False)

    def start(self, env: dict[str, str]) -> None:
        """Start the run (once) with ``env``; stdout and stderr go to files beside its folder."""
        if self.tried():
            return
        self.folder = Path(tempfile.mkdtemp(prefix="motorlink-job-"))
        if self.prepare is not None:
            try:
                self.prepare(self.folder)
            except (AssertionError, OSError) as exc:  # reported by the job's test (result), not by the hook
                self._error = exc
                return
        with open(self.folder.parent / f"{self.folder.name}.out", "w", encoding="utf-8") as out, \
                open(self.folder.parent / f"{self.folder.name}.err", "w", encoding="utf-8") as err:
            self.proc = subprocess.Popen(self.args(self.folder), cwd=self.folder, env=env, stdout=out, stderr=err,
                                         text=True)
        self.started = time.monotonic()

    def tried(self) -> bool:
        """Started, or its folder could not be prepared."""
        return self.proc is not None or self._error is not None

    def running(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def result(self, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
        """Wait for the run (starting it now if it was not started) and return it like ``subprocess.run``.

        Raises
        ------
        subprocess.TimeoutExpired
            If it ran longer than ``timeout`` seconds from its start (it is killed).
        """
        if self._done is not None:
            return self._done
        self.start(env if env is not None else _environment())
        if self._error is not None:
            raise self._error
        assert self.proc is not None and self.folder is not None
        try:
            self.proc.wait(timeout=max(1.0, self.timeout - (time.monotonic() - self.started)))
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            raise
        stdout = (self.folder.parent / f"{self.folder.name}.out").read_text(encoding="utf-8")
        stderr = (self.folder.parent / f"{self.folder.name}.err").read_text(encoding="utf-8")
        self._done = subprocess.CompletedProcess(self.proc.args, self.proc.returncode, stdout, stderr)
        return self._done

    def stop(self) -> None:
        """Kill the run if it is still going and remove its folder and output files."""
        if self.running():
            self.proc.kill()
            self.proc.wait()
        if self.folder is not None:
            shutil.rmtree(self.folder, ignore_errors=True)
            for suffix in (".out", ".err"):
                (self.folder.parent / f"{self.folder.name}{suffix}").unlink(missing_ok=True)


_ENV: dict[str, str] = {}


def _environment() -> dict[str, str]:
    """The environment of every job: the session's (its cache folder) as it was at collection."""
    return dict(_ENV or os.environ, MPLBACKEND="Agg", OPENBLAS_NUM_THREADS="1")


def job(key: str, args: Callable[[Path], list[str]], *, prepare: Callable[[Path], None] | None = None,
        needs_element_models: bool = False, timeout: float = 600.0) -> Job:
    """Declare (once) the run ``key``; returns its :class:`Job`."""
    if key not in _JOBS:
        _JOBS[key] = Job(key, args, prepare, needs_element_models, timeout)
    return _JOBS[key]


def plan(keys: list[str]) -> None:
    """The jobs to run in the background, in this order (the collected tests' marks); the session's
    environment is taken now."""
    global _QUEUE
    _ENV.clear()
    _ENV.update(os.environ)
    _QUEUE = [_JOBS[k] for k in dict.fromkeys(keys) if k in _JOBS]


_QUEUE: list[Job] = []


def drop(key: str) -> None:
    """Take the job ``key`` out of the plan if it has not started."""
    global _QUEUE
    _QUEUE = [j for j in _QUEUE if j.key != key or j.tried()]


def start_next(element_models_ready: bool) -> None:
    """Start the next planned job if none is running (one at a time: one core for the jobs)."""
    global _QUEUE
    _QUEUE = [j for j in _QUEUE if not j.tried()]
    if any(j.running() for j in _JOBS.values()):
        return
    for j in _QUEUE:
        if element_models_ready or not j.needs_element_models:
            j.start(_environment())
            return


def stop_all() -> None:
    """Kill what still runs and remove the jobs' folders (end of the session)."""
    for j in _JOBS.values():
        j.stop()
