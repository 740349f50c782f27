"""Output folders and files that never lose or mix up results (issue 12 §3).

A run (``motorlink analyze --out DIR``) writes into a hidden staging folder beside
``DIR`` and renames it into place only when everything was written, so that

* a folder that is not empty and was not written by motorlink is refused (its files are
  the user's); an empty folder is used;
* an earlier motorlink output folder is replaced only with ``force`` (``--force``);
  otherwise the run goes into a fresh sibling ``DIR-2``, ``DIR-3``, ... and says which
  (an :class:`OutputFolderWarning`); with ``force``, files edited or added by hand since
  that run (checked against the manifest the run left) are not deleted: the run is
  refused and names them;
* a lock file beside ``DIR`` refuses a second concurrent run into the same folder
  (a lock whose process no longer exists on this machine is stale and removed);
* an interrupted or failed run removes its staging folder; if the process is killed
  outright, the staging folder stays hidden (``.DIR.motorlink-partial-*``) and has no
  marker, so nothing that looks complete is left, and the old ``DIR`` is untouched.

A motorlink output folder is recognised by its marker file :data:`MARKER` (a JSON
manifest: tool, version, time, and the SHA-256 of every file written), or, for folders
written before the marker existed, by a ``summary.json`` that names a
``motorlink_version``.

:func:`write_new_file` (from :mod:`motorlink.files`, re-exported here) is the same rule for single output files (``calibrate --out``,
``mms --latex``, ``init``): an existing file is replaced only with ``force``, and the
new content is written to a temporary file that is renamed into place.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
import socket
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

from ..errors import OutputError
from ..files import check_new_file, write_new_file
from ..files import current_umask as _umask
from ..files import os_reason as _os_reason

__all__ = ["MARKER", "OutputFolder", "OutputFolderWarning", "check_new_file", "write_new_file", "is_motorlink_output"]

MARKER = ".motorlink-output.json"
"""Name of the manifest file that marks a complete motorlink output folder."""

_SHOWN_FILES = 5


class OutputFolderWarning(UserWarning):
    """The output went somewhere other than asked (a fresh sibling folder); says where."""


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _files(folder: Path) -> list[Path]:
    """Every file under ``folder`` (relative paths, sorted), the marker excluded."""
    out = []
    for root, _dirs, names in os.walk(folder):
        for name in names:
            rel = (Path(root) / name).relative_to(folder)
            if rel.as_posix() != MARKER:
                out.append(rel)
    return sorted(out)


def _read_marker(folder: Path) -> dict[str, Any] | None:
    path = folder / MARKER
    if path.is_file():
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            return data if isinstance(data, dict) else {}
        except (OSError, ValueError):
            return {}  # a damaged marker: still motorlink's folder, but no manifest to trust
    summary = folder / "summary.json"
    if summary.is_file():  # written before the marker existed
        try:
            data = json.loads(summary.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        if isinstance(data, dict) and ("motorlink_version" in data or "motorlink_version" in data.get("headline", {})):
            return {}
    return None


def is_motorlink_output(folder: str | Path) -> bool:
    """Whether ``folder`` is a folder written by a complete motorlink run."""
    folder = Path(folder)
    return folder.is_dir() and _read_marker(folder) is not None


def _changed_files(folder: Path, marker: dict[str, Any]) -> list[str]:
    """Files edited, added or unknown since the run that wrote ``folder`` (all, without a manifest)."""
    manifest = marker.get("files")
    present = _files(folder)
    if not isinstance(manifest, dict):
        return []  # an older motorlink folder without a manifest: nothing to compare with
    changed = []
    for rel in present:
        key = rel.as_posix()
        if key not in manifest:
            changed.append(f"{key} (added)")
        else:
            try:
                if _sha256(folder / rel) != manifest[key]:
                    changed.append(f"{key} (edited)")
            except OSError as exc:
                changed.append(f"{key} ({_os_reason(exc)})")
    return changed


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _shown(items: list[str]) -> str:
    more = len(items) - _SHOWN_FILES
    return ", ".join(items[:_SHOWN_FILES]) + (f" and {more} more" if more > 0 else "")


class OutputFolder:
    """A context manager that stages a run's output and renames it into place.

    Parameters
    ----------
    target : the folder asked for.
    force : replace an earlier motorlink output folder at ``target``.
    tool : what writes it (recorded in the marker), e.g. ``"analyze"``.

    Attributes
    ----------
    requested : ``target`` as given.
    final : where the output will be (``target`` or a fresh sibling).
    staging : the hidden folder written during the run (valid inside ``with``).
    note : a sentence when ``final`` is not ``requested`` (also warned).

    Raises
    ------
    OutputError
        ``target`` is a file; a non-empty folder that motorlink did not write; a motorlink
        folder with hand-edited files and ``force``; another run holds the lock; or the
        folder cannot be created or written (permission denied, read-only).
    """

    def __init__(self, target: str | Path, *, force: bool = False, tool: str = "motorlink") -> None:
        self.requested = Path(target)
        self.force = bool(force)
        self.tool = tool
        self.final = self.requested
        self.staging: Path | None = None
        self.note: str | None = None
        self._lock: Path | None = None

    # ------------------------------------------------------------------ lifecycle
    def __enter__(self) -> "OutputFolder":
        target = self.requested
        if target.exists() and not target.is_dir():
            raise OutputError(f"output folder {target}: exists and is a file, not a folder; choose another --out")
        parent = target.absolute().parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"output folder {target}: cannot create its parent {parent}: {_os_reason(exc)}") from None
        self._acquire_lock(parent / f".{target.name}.motorlink.lock")
        try:
            self.final = self._choose_final(target)
            try:
                self.staging = Path(tempfile.mkdtemp(prefix=f".{self.final.name}.motorlink-partial-", dir=parent))
                os.chmod(self.staging, 0o777 & ~_umask())  # as mkdir would (mkdtemp makes 0700)
            except OSError as exc:
                raise OutputError(f"output folder {target}: cannot write into {parent}: {_os_reason(exc)}") from None
        except BaseException:
            self._release_lock()
            raise
        if self.note:
            warnings.warn(self.note, OutputFolderWarning, stacklevel=2)
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            if exc_type is None:
                self._commit()
        finally:
            if self.staging is not None and self.staging.exists():
                shutil.rmtree(self.staging, ignore_errors=True)
            self._release_lock()

    # ------------------------------------------------------------------ helpers
    def _choose_final(self, target: Path) -> Path:
        if not target.exists():
            return target
        try:
            entries = list(target.iterdir())
        except OSError as exc:
            raise OutputError(f"output folder {target}: cannot be read: {_os_reason(exc)}") from None
        if not entries:
            return target
        marker = _read_marker(target)
        if marker is None:
            names = sorted(p.name + ("/" if p.is_dir() else "") for p in entries)
            raise OutputError(
                f"output folder {target}: not empty and not a motorlink output folder (it holds {_shown(names)}); "
                "motorlink does not write among other files: choose another --out, or an empty or new folder")
        if self.force:
            changed = _changed_files(target, marker)
            if changed:
                raise OutputError(
                    f"output folder {target}: --force would delete files changed since the motorlink run that wrote "
                    f"it: {_shown(changed)}; move them away first, or choose another --out")
            return target
        for i in range(2, 10_000):
            sibling = target.with_name(f"{target.name}-{i}")
            if not sibling.exists() and not (sibling.parent / f".{sibling.name}.motorlink.lock").exists():
                self.note = (f"{target} holds an earlier motorlink output; writing into {sibling} instead "
                             "(pass --force, or force=True, to replace it)")
                return sibling
        raise OutputError(f"output folder {target}: no free sibling name {target.name}-N; clean up old outputs")

    def _acquire_lock(self, lock: Path) -> None:
        body = json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "started": time.time(),
                           "target": str(self.requested)})
        for attempt in range(2):
            try:
                fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                holder = self._lock_holder(lock)
                if holder is None and attempt == 0:  # stale: its process is gone
                    lock.unlink(missing_ok=True)
                    continue
                raise OutputError(
                    f"output folder {self.requested}: another motorlink run ({holder or 'unknown process'}) is "
                    f"writing it; wait for it to finish (if no run is active, delete the lock file {lock})") from None
            except OSError as exc:
                raise OutputError(f"output folder {self.requested}: cannot write into {lock.parent}: "
                                  f"{_os_reason(exc)}") from None
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(body)
            self._lock = lock
            return

    @staticmethod
    def _lock_holder(lock: Path) -> str | None:
        """'pid N since HH:MM:SS' of a live lock, None for a stale one (same host, process gone)."""
        try:
            data = json.loads(lock.read_text(encoding="utf-8"))
            pid, host, started = int(data["pid"]), str(data["host"]), float(data["started"])
        except FileNotFoundError:
            return None
        except (OSError, ValueError, KeyError, TypeError):
            return "a process that left an unreadable lock"
        if host == socket.gethostname() and not _pid_alive(pid):
            return None
        return f"pid {pid} on {host}, since {time.strftime('%H:%M:%S', time.localtime(started))}"

    def _release_lock(self) -> None:
        if self._lock is not None:
            self._lock.unlink(missing_ok=True)
            self._lock = None

    def _commit(self) -> None:
        assert self.staging is not None
        manifest = {rel.as_posix(): _sha256(self.staging / rel) for rel in _files(self.staging)}
        try:
            from .. import __version__ as version
        except ImportError:  # pragma: no cover
            version = "unknown"
        (self.staging / MARKER).write_text(json.dumps(
            {"tool": self.tool, "motorlink_version": version, "written": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
             "files": manifest}, indent=1), encoding="utf-8")
        old = None
        if self.final.exists():  # an empty folder, or a motorlink folder replaced with force
            old = self.final.with_name(f".{self.final.name}.motorlink-old-{os.getpid()}-{time.time_ns()}")
            self.final.rename(old)
        try:
            self.staging.rename(self.final)
        except OSError:
            if old is not None:
                old.rename(self.final)
            raise
        self.staging = None
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)

    def path(self, staged: str | Path) -> Path:
        """Where a path written under :attr:`staging` will be once the run is committed."""
        staged = Path(staged)
        if self.staging is not None:
            try:
                return self.final / staged.relative_to(self.staging)
            except ValueError:
                pass
        return staged

    def rebase(self, obj: Any) -> None:
        """Point every :class:`~pathlib.Path` field of a dataclass ``obj`` (also inside
        dicts and lists) from :attr:`staging` to :attr:`final`, before it is saved."""
        for f in dataclasses.fields(obj):
            setattr(obj, f.name, self._rebased(getattr(obj, f.name)))

    def _rebased(self, value: Any) -> Any:
        if isinstance(value, Path):
            return self.path(value)
        if isinstance(value, dict):  # rebuilt only when a path inside moved
            items = {k: self._rebased(v) for k, v in value.items()}
            return items if any(items[k] is not value[k] for k in items) else value
        if isinstance(value, list):
            items = [self._rebased(v) for v in value]
            return items if any(a is not b for a, b in zip(items, value)) else value
        return value
