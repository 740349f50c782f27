"""Single output files that never overwrite by accident (issue 12 §3).

:func:`write_new_file` replaces an existing file only with ``force`` and writes the new
content to a temporary file renamed into place (``save_design``, ``init``, ``calibrate
--out``, ``mms --latex``); :func:`check_new_file` refuses a bad target before any work.
A bottom-layer utility: ``design`` uses it to save designs, ``reports.output_folder``
(whole output folders) and the CLI build on it. :func:`cache_directory` is where every disk
cache of motorlink lives.
"""
from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path

from .errors import OutputError

__all__ = ["cache_directory", "check_new_file", "current_umask", "os_reason", "write_new_file"]


def cache_directory() -> Path:
    """motorlink's cache directory (not created): ``$MOTORLINK_CACHE_DIR`` >
    ``$XDG_CACHE_HOME/motorlink`` > ``~/.cache/motorlink`` (the symbolic, multiple-scales, figure
    and unit caches all live under it)."""
    explicit = os.environ.get("MOTORLINK_CACHE_DIR")
    if explicit:
        return Path(explicit).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    if xdg:
        return Path(xdg).expanduser() / "motorlink"
    return Path.home() / ".cache" / "motorlink"


def os_reason(exc: OSError) -> str:
    """A short reason for an OS error: read-only file system, permission denied, no space ..."""
    if exc.errno == errno.EROFS:
        return "read-only file system"
    if isinstance(exc, PermissionError) or exc.errno in (errno.EACCES, errno.EPERM):
        return "permission denied"
    if exc.errno == errno.ENOSPC:
        return "no space left on the device"
    return exc.strerror or type(exc).__name__


def current_umask() -> int:
    """The process umask (read without changing it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def check_new_file(path: str | Path, *, force: bool = False, what: str = "output file") -> Path:
    """Refuse, before any work, an output file that exists (without ``force``), is a
    folder, or whose folder does not exist; returns ``Path(path)``.

    Raises
    ------
    OutputError
    """
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"{what} {path}: is a folder, not a file")
    if path.exists() and not force:
        raise OutputError(f"{what} {path}: exists; pass --force (or force=True) to replace it")
    if not path.absolute().parent.is_dir():
        raise OutputError(f"{what} {path}: the folder {path.absolute().parent} does not exist")
    return path


def write_new_file(path: str | Path, content: str | bytes, *, force: bool = False, what: str = "output file") -> Path:
    """Write ``content`` to ``path``; an existing file only with ``force`` (atomic rename).

    Raises
    ------
    OutputError
        ``path`` exists (without ``force``), is a folder, or cannot be written
        (permission denied, read-only file system, missing folder).
    """
    path = check_new_file(path, force=force, what=what)
    parent = path.absolute().parent
    data = content.encode("utf-8") if isinstance(content, str) else content
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=parent)
    except OSError as exc:
        raise OutputError(f"{what} {path}: cannot write into {parent}: {os_reason(exc)}") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, 0o666 & ~current_umask())  # as open() would create it (mkstemp makes 0600)
        os.replace(tmp, path)
    except BaseException as exc:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise OutputError(f"{what} {path}: cannot be written: {os_reason(exc)}") from None
        raise
    return path
