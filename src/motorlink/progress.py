"""Progress of long stages on a terminal (``analyze``, ``mms DESIGN``, ``frc DESIGN --case``,
``elements`` cold; issue 14).

A neutral low-level module: the library (e.g. :func:`motorlink.reports.analyze.run_analysis`) and
the command line (:mod:`motorlink.cli`) both use it, and it imports neither.
:class:`Progress` writes to ``stderr`` only when ``stderr`` is a terminal (or when asked), so that
pipes, files and the test suite see nothing. Each stage shows ``[i/n] title ... 12 s`` with the
elapsed time refreshed about once a second by a background thread while the stage runs, then
``[i/n] title ... 24.1 s ok`` (or the reason it was not computed) when it ends; a run of several
stages ends with the total.
"""
from __future__ import annotations

import sys
import threading
import time
from contextlib import contextmanager
from typing import IO, Iterator

__all__ = ["Progress", "progress_enabled"]

#: Seconds between refreshes of the elapsed time of a running stage.
REFRESH_S = 1.0


def progress_enabled(enabled: bool | None = None, stream: IO[str] | None = None) -> bool:
    """Whether to show progress: ``enabled`` when given, else whether ``stream``
    (default ``sys.stderr``) is a terminal."""
    if enabled is not None:
        return bool(enabled)
    s = sys.stderr if stream is None else stream
    try:
        return bool(s.isatty())
    except (AttributeError, ValueError):  # a closed or a file-like stream without isatty
        return False


class Progress:
    """Stages of a long command on ``stderr``, numbered ``[i/n]``.

    Parameters
    ----------
    total : number of stages (``None``: unnumbered stages).
    enabled : show it (``None``: when the stream is a terminal).
    stream : where to write (default ``sys.stderr``, read when the object is made).
    refresh_s : seconds between refreshes of the running stage's elapsed time (0: none).

    Use ``with progress.stage("title"):`` around the work of one stage, or
    :meth:`start` / :meth:`done` where the stage's outcome is known only afterwards.
    """

    def __init__(self, total: int | None = None, *, enabled: bool | None = None, stream: IO[str] | None = None,
                 refresh_s: float = REFRESH_S) -> None:
        self.stream = sys.stderr if stream is None else stream
        self.enabled = progress_enabled(enabled, self.stream)
        self.total = total
        self.refresh_s = float(refresh_s)
        self.i = 0
        self.t_first: float | None = None
        self._title = ""
        self._t0 = 0.0
        self._stop: threading.Event | None = None
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()

    # ------------------------------------------------------------ one stage
    def _prefix(self) -> str:
        return f"[{self.i}/{self.total}] " if self.total else ""

    def _write(self, text: str) -> None:
        with self._lock:
            try:
                self.stream.write(text)
                self.stream.flush()
            except (OSError, ValueError):  # a closed terminal: progress is never worth an error
                self.enabled = False

    def _tick(self, stop: threading.Event) -> None:
        while not stop.wait(self.refresh_s):
            self._write(f"\r{self._prefix()}{self._title} ... {time.perf_counter() - self._t0:.0f} s ")

    def start(self, title: str) -> None:
        """A stage begins: its line is shown and its elapsed time refreshed."""
        self._finish_thread()
        self.i += 1
        self._title = title
        self._t0 = time.perf_counter()
        if self.t_first is None:
            self.t_first = self._t0
        if not self.enabled:
            return
        self._write(f"{self._prefix()}{title} ...")
        if self.refresh_s > 0:
            self._stop = threading.Event()
            self._thread = threading.Thread(target=self._tick, args=(self._stop,), daemon=True)
            self._thread.start()

    def done(self, message: str = "ok", seconds: float | None = None) -> float:
        """The running stage ended with ``message``; returns its seconds."""
        self._finish_thread()
        dt = time.perf_counter() - self._t0 if seconds is None else float(seconds)
        if self.enabled:
            self._write(f"\r{self._prefix()}{self._title} ... {dt:.2f} s {message}\n")
        return dt

    def _finish_thread(self) -> None:
        if self._thread is not None:
            assert self._stop is not None
            self._stop.set()
            self._thread.join()
            self._thread, self._stop = None, None

    @contextmanager
    def stage(self, title: str) -> Iterator[None]:
        """``with p.stage(title): ...``: the stage is ``ok`` unless the block raises."""
        self.start(title)
        try:
            yield
        except BaseException as exc:
            self.done(f"failed ({type(exc).__name__})")
            raise
        self.done()

    def close(self) -> None:
        """Stop the refresh thread; several stages end with their total time."""
        self._finish_thread()
        if self.enabled and self.t_first is not None and (self.total or 0) > 1:
            self._write(f"done: {self.i} stages in {time.perf_counter() - self.t_first:.1f} s\n")

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
