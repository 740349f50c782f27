"""The main job's figures kept on disk, keyed by everything their files depend on (issue 15, goal 5).

Drawing the report's figures is most of the writer's time: matplotlib lays each figure out
and draws it once per format (PNG, PDF, SVG), about 1.4 s of CPU per figure. A figure equal
to one drawn before (the same design and settings analysed again) gives the same files, so
:func:`save_cached` keeps them and copies them on the next run instead of drawing again.

Key: SHA-256 of

* the figure's whole state as pickled (``cloudpickle``, so that the functions of a secondary
  axis are included by value): its artists, their data and properties; taken out are the two
  things that differ between equal figures, the ids of the transforms' parents (memory
  addresses) and the pyplot figure number;
* the formats, every rcParam (except the backend and GUI ones, which savefig does not read),
  the versions of matplotlib, FreeType, Pillow and NumPy, the fonts matplotlib knows,
  ``SOURCE_DATE_EPOCH`` (the PDF's date), motorlink's version and the source of
  ``reports/plotting`` and of this module (the code that draws and saves).

Entry: ``<cache directory>/figures/<key[:32]>/`` (:func:`motorlink.symbolic.cache.cache_directory`)
with ``figure.<format>`` and ``manifest.json``, the key and the SHA-256 of each file. An entry
whose manifest or files do not match is drawn again and overwritten, never trusted (a
``RuntimeWarning`` says so). Writes are atomic (temporary file in the entry + ``os.replace``),
the manifest last. At most :data:`MAX_ENTRIES` entries are kept, the least recently used go
first. ``MOTORLINK_FIGURE_CACHE=0`` turns the cache off (every figure drawn).
"""
from __future__ import annotations

import functools
import hashlib
import io
import json
import os
import pickle
import shutil
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import cloudpickle
import numpy as np

from .. import __version__
from ..symbolic.cache import cache_directory

__all__ = ["CACHE_SUBDIRECTORY", "ENV", "MAX_ENTRIES", "enabled", "cache_folder", "figure_key", "save_cached"]

#: Subfolder of the motorlink cache directory holding the figures.
CACHE_SUBDIRECTORY = "figures"
#: Environment variable that turns the cache off (``0``, ``off``, ``false``, ``no``).
ENV = "MOTORLINK_FIGURE_CACHE"
#: Entries kept (one per figure; a main job has 12, 0.1-0.35 MB each: at most about 50 MB).
MAX_ENTRIES = 240
#: Layout of the entries (changed when the entry format changes).
_FORMAT = 1
#: rcParams that savefig does not read (backend and GUI settings): left out of the key.
_RC_IGNORED = ("backend", "backend_fallback", "interactive", "toolbar", "savefig.directory", "figure.raise_window",
               "tk.window_focus", "webagg.")


def enabled() -> bool:
    """Whether the cache is on (``$MOTORLINK_FIGURE_CACHE`` is not 0/off/false/no)."""
    return os.environ.get(ENV, "1").strip().lower() not in ("0", "off", "false", "no")


def cache_folder() -> Path:
    """The folder of the entries (not created): ``<cache directory>/figures``."""
    return cache_directory() / CACHE_SUBDIRECTORY


class _Fingerprint(cloudpickle.Pickler):
    """A pickler of a figure's state without what differs between equal figures, and without
    changing the figure (matplotlib's own pickling advances the callback counters)."""

    def __init__(self, file: io.BytesIO) -> None:
        from matplotlib.cbook import CallbackRegistry, Grouper
        from matplotlib.figure import Figure
        from matplotlib.transforms import TransformNode

        super().__init__(file, protocol=5)
        self._types = (TransformNode, Figure, CallbackRegistry, Grouper)

    def reducer_override(self, obj: Any) -> Any:
        transform, figure, callbacks, grouper = self._types
        if isinstance(obj, transform):  # parents keyed by id(): memory addresses
            state = {k: v for k, v in vars(obj).items() if k != "_parents"}
        elif isinstance(obj, figure):  # the pyplot number counts the figures of the process
            state = obj.__getstate__()
            for name in ("_number", "_restore_to_pylab"):
                state.pop(name, None)
        elif isinstance(obj, callbacks):  # as its __getstate__, the counter read, not advanced
            state = {**vars(obj), "_func_cid_map": None, "_cid_gen": repr(obj._cid_gen),
                     "callbacks": {s: {cid: proxy() for cid, proxy in d.items() if cid in obj._pickled_cids}
                                   for s, d in obj.callbacks.items()}}
        elif isinstance(obj, grouper):  # sets of axes (order by address) as lists in the grouper's order
            state = {**vars(obj), "_ordering": dict(obj._ordering),
                     "_mapping": [(k, sorted(v, key=obj._ordering.__getitem__)) for k, v in obj._mapping.items()]}
        else:
            return super().reducer_override(obj)
        return (object.__new__, (type(obj),), state)


@functools.lru_cache(maxsize=1)
def _process_material() -> str:
    """What the files depend on that stays the same in a process (versions, fonts, sources)."""
    import matplotlib
    import PIL
    from matplotlib import font_manager, ft2font

    digest = hashlib.sha256()
    for path in sorted((Path(__file__).parent / "plotting").glob("*.py")) + [Path(__file__)]:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    fonts = sorted((f.fname, f.name, f.style, f.variant, str(f.weight), str(f.stretch))
                   for f in font_manager.fontManager.ttflist)
    return json.dumps({"format": _FORMAT, "motorlink": __version__, "matplotlib": matplotlib.__version__,
                       "freetype": ft2font.__freetype_version__, "pillow": PIL.__version__, "numpy": np.__version__,
                       "source": digest.hexdigest(), "fonts": hashlib.sha256(repr(fonts).encode()).hexdigest()})


def figure_key(fig: Any, formats: Sequence[str]) -> str | None:
    """The key of the files ``formats`` of ``fig`` as it is now; None when ``fig`` cannot be pickled."""
    import matplotlib

    buffer = io.BytesIO()
    try:
        _Fingerprint(buffer).dump(fig)
    except (pickle.PicklingError, TypeError, AttributeError, ValueError, RecursionError):
        return None
    rc = [(k, repr(v)) for k, v in sorted(matplotlib.rcParams.items()) if not k.startswith(_RC_IGNORED)]
    digest = hashlib.sha256(buffer.getvalue())
    digest.update(json.dumps({"formats": list(formats), "rc": rc, "source_date_epoch": os.environ.get(
        "SOURCE_DATE_EPOCH"), "process": _process_material()}).encode())
    return digest.hexdigest()


def _entry(key: str) -> Path:
    return cache_folder() / key[:32]


def _fetch(key: str, formats: Sequence[str], paths: Sequence[Path]) -> bool:
    """Copy the entry ``key`` to ``paths`` (one per format); False when absent or broken (then warned)."""
    entry = _entry(key)
    manifest = entry / "manifest.json"
    if not manifest.is_file():
        return False
    try:
        recorded = json.loads(manifest.read_text(encoding="utf-8"))
        if recorded.get("key") != key:
            raise ValueError("the manifest is of another key")
        blobs = []
        for fmt in formats:
            data = (entry / f"figure.{fmt}").read_bytes()
            if hashlib.sha256(data).hexdigest() != recorded["files"][fmt]:
                raise ValueError(f"figure.{fmt} does not match its checksum")
            blobs.append(data)
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        warnings.warn(f"figure cache entry {entry} is broken ({exc}); the figure is drawn again",
                      RuntimeWarning, stacklevel=3)
        return False
    for path, data in zip(paths, blobs):
        path.write_bytes(data)
    try:
        os.utime(entry)  # recently used: pruned last
    except OSError:
        pass
    return True


def _store(key: str, formats: Sequence[str], paths: Sequence[Path]) -> None:
    """Keep ``paths`` (the files ``formats`` just drawn) under ``key``; a cache that cannot be
    written is left alone (the files are already where they belong)."""
    entry = _entry(key)
    try:
        entry.mkdir(parents=True, exist_ok=True)
        files = {}
        for fmt, path in zip(formats, paths):
            data = path.read_bytes()
            files[fmt] = hashlib.sha256(data).hexdigest()
            _atomic_write(entry / f"figure.{fmt}", data)
        _atomic_write(entry / "manifest.json", json.dumps({"key": key, "files": files}, indent=1).encode())
        _prune(entry.parent)
    except OSError:
        return


def _atomic_write(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=path.suffix)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except OSError:
        Path(tmp).unlink(missing_ok=True)
        raise


def _prune(folder: Path) -> None:
    """Remove the least recently used entries beyond :data:`MAX_ENTRIES`."""
    entries = [p for p in folder.iterdir() if p.is_dir()]
    if len(entries) <= MAX_ENTRIES:
        return
    entries.sort(key=lambda p: p.stat().st_mtime)
    for old in entries[: len(entries) - MAX_ENTRIES]:
        shutil.rmtree(old, ignore_errors=True)


def save_cached(fig: Any, stem: str | Path, formats: Sequence[str]) -> tuple[list[Path], bool]:
    """:func:`~motorlink.reports.plotting.style.save_figure` of ``fig`` to ``stem.<format>``,
    the files copied from the cache when an equal figure was drawn before.

    Returns the written paths and whether they came from the cache. The figure is closed
    either way. ``stem`` is a stem; a name ending in ``.pdf``, ``.png`` or ``.svg`` is saved
    by ``save_figure``'s rules and not cached.
    """
    import matplotlib.pyplot as plt

    from .plotting.style import save_figure

    stem = Path(stem)
    formats = tuple(formats)
    paths = [stem.with_name(f"{stem.name}.{fmt}") for fmt in formats]
    is_stem = stem.suffix.lower() not in (".pdf", ".png", ".svg")  # (a file name: save_figure's own rules)
    key = figure_key(fig, formats) if enabled() and is_stem else None
    if key is not None:
        stem.parent.mkdir(parents=True, exist_ok=True)
        if _fetch(key, formats, paths):
            plt.close(fig)
            return paths, True
    written = save_figure(fig, stem, formats=formats)
    if key is not None:
        _store(key, formats, written)
    return written, False
