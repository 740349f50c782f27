"""Run a study on Dask: batches of designs on worker processes, results as an xarray Dataset
written to Zarr as points finish, resumable.

* Local by default: a ``distributed.LocalCluster`` of processes, one thread each, BLAS
  single-threaded; ``scheduler=ADDRESS`` (or ``client=``) uses any existing cluster.
* Heavy objects (derived element models, assembled CasADi Functions, the harmonic-balance
  Functions) are built once per worker by :class:`StudyWorkerPlugin` (and the symbolic disk
  cache), not pickled per task; a task carries the study (a few kB) and its point indices.
* Tasks are batches of points (default: about 8 per worker for the pending points, at
  most 64 points per batch) so that scheduling overhead stays small.
* Every point gets a status (ok / partial / failed) and a reason; a failure does not
  stop the study.  A task that kills its worker is retried by Dask; one that kills
  workers repeatedly is split into single points; a single point that still does so in
  three tasks is recorded as failed.
* With ``out``, the store ``out/results.zarr`` is created before anything runs and each
  batch is written as it finishes (its status last); ``resume=True`` reopens it (the
  study's fingerprint must match) and computes only the points still pending.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Iterable

import numpy as np
from distributed.diagnostics.plugin import WorkerPlugin

from .. import __version__
from ..errors import DesignError, MotorlinkError
from .quantities import empty_values, evaluate_design, output_variables, warm_up
from .spec import Study, load_study, lookup

if TYPE_CHECKING:
    import xarray as xr
    from distributed import Client, Worker


__all__ = ["STATUS", "run", "evaluate_point", "StudyWorkerPlugin", "open_results", "results_path", "to_netcdf"]

#: Status codes of a point (variable ``status``; CF flag_values / flag_meanings).
STATUS: dict[str, int] = {"pending": 0, "ok": 1, "partial": 2, "failed": 3}
_REASON_LEN = 480
_KILL_RETRIES = 2
_THREAD_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


# ------------------------------------------------------------------ one point
def evaluate_point(study: Study, index: int, samples: dict[str, np.ndarray] | None = None) -> dict[str, Any]:
    """Point ``index`` of ``study``: ``{"values": {...}, "status": int, "reason": str, "seconds": float}``.

    Never raises for a bad design or a failed solver: those become status ``failed`` or
    ``partial`` with the reason.
    """
    t0 = time.perf_counter()
    try:
        design = study.design(index, samples)
        values, _, problems = evaluate_design(design, study.options)
        status = STATUS["partial"] if problems else STATUS["ok"]
        reason = "; ".join(problems)
    except (MotorlinkError, np.linalg.LinAlgError) as exc:  # a bad design or a failed solve: recorded, the study goes on
        values = empty_values(study.options)
        status = STATUS["failed"]
        text = " | ".join(line.strip() for line in str(exc).splitlines() if line.strip() and not line.startswith("hint"))
        reason = f"{type(exc).__name__}: {text}"
    if len(reason) > _REASON_LEN:
        reason = reason[: _REASON_LEN - 3] + "..."
    return {"values": values, "status": status, "reason": reason, "seconds": time.perf_counter() - t0}


_SAMPLES_CACHE: dict[str, dict[str, np.ndarray]] = {}


def _run_batch(study: Study, indices: list[int]) -> list[tuple[int, dict[str, Any]]]:
    """The task run on a worker: the points ``indices`` of ``study``."""
    key = study.fingerprint()
    if key not in _SAMPLES_CACHE:
        _SAMPLES_CACHE.clear()
        _SAMPLES_CACHE[key] = study.samples_si()
    smp = _SAMPLES_CACHE[key]
    return [(int(i), evaluate_point(study, int(i), smp)) for i in indices]


class StudyWorkerPlugin(WorkerPlugin):
    """Builds a study's heavy objects once per worker process (element models, CasADi
    Functions of the assembly and of the harmonic balance) by evaluating the base design;
    sets BLAS to one thread.  Registered with ``client.register_plugin``; a worker that
    joins later (or is restarted after a crash) runs it too; registering it again for the same
    base design and options does nothing (idempotent, named by their hash)."""

    idempotent = True  # a worker that already has it (same base design and options) is not warmed again

    def __init__(self, study: Study) -> None:
        self.base = study.base
        self.options = study.options
        key = hashlib.sha256(repr((study.base, study.options)).encode()).hexdigest()[:16]
        self.name = f"motorlink-study-{key}"

    def setup(self, worker: Worker | None = None) -> None:
        for k, v in _THREAD_ENV.items():
            os.environ.setdefault(k, v)
        try:
            from threadpoolctl import threadpool_limits  # optional

            threadpool_limits(1)
        except ImportError:
            pass
        try:
            warm_up(self.base, self.options)
        except MotorlinkError:
            pass  # the base design's own failure is recorded with its point

    def teardown(self, worker: Worker | None = None) -> None:
        return None


# ------------------------------------------------------------------ results in memory and on disk
class _Results:
    """Flat arrays over the points (the layout of the Zarr store)."""

    def __init__(self, study: Study) -> None:
        self.study = study
        self.spec = output_variables(study.options)
        n = study.size
        self.arrays = {name: np.repeat(v[None], n, axis=0) for name, v in empty_values(study.options).items()}
        self.arrays["status"] = np.zeros(n, np.int8)
        self.arrays["reason"] = np.full(n, "", dtype=f"U{_REASON_LEN}")
        self.arrays["compute_time"] = np.full(n, np.nan)

    def put(self, items: Iterable[tuple[int, dict[str, Any]]]) -> np.ndarray:
        idx = []
        for i, res in items:
            for name, v in res["values"].items():
                self.arrays[name][i] = v
            self.arrays["status"][i] = res["status"]
            self.arrays["reason"][i] = res["reason"]
            self.arrays["compute_time"][i] = res["seconds"]
            idx.append(i)
        return np.array(sorted(idx), dtype=np.int64)

    def flat_dataset(self) -> xr.Dataset:
        import xarray as xr

        st = self.study
        data = {}
        for name, (dims, _, units, desc) in self.spec.items():
            data[name] = (("point",) + dims, self.arrays[name], {"units": units, "long_name": desc})
        data["status"] = ("point", self.arrays["status"], {
            "flag_values": np.array(list(STATUS.values()), np.int8), "flag_meanings": " ".join(STATUS),
            "long_name": "status of the point"})
        data["reason"] = ("point", self.arrays["reason"], {"long_name": "why a point failed or is partial"})
        data["compute_time"] = ("point", self.arrays["compute_time"], {"units": "s", "long_name": "compute time of the point"})
        smp = st.samples_si()
        for s in st.sampled:
            data[f"sample_{s.name}"] = ("sample", smp[s.name] / s.scale, {"units": s.unit, "field": s.field})
        ds = xr.Dataset(data, coords={"point": np.arange(st.size), "mode": np.arange(1, st.options.modes + 1)})
        ds.attrs.update(_attrs(st))
        return ds


def _attrs(st: Study) -> dict[str, Any]:
    axes = [{"name": a.name, "field": a.field, "kind": a.kind, "unit": a.unit, "scale": a.scale,
             "values": a.values.tolist()} for a in st.grid]
    sampled = [{"name": s.name, "field": s.field, "unit": s.unit, "scale": s.scale, "distribution": s.distribution,
                "a": s.a, "b": s.b} for s in st.sampled]
    base_values = {}
    for a in st.grid:
        base_values[a.name] = lookup(st.base_si, a.field)
    for s in st.sampled:
        base_values[s.name] = lookup(st.base_si, s.field)
    return {
        "title": f"motorlink design study {st.name}",
        "study_name": st.name,
        "description": st.description,
        "base_design": st.base.name,
        "fingerprint": st.fingerprint(),
        "motorlink_version": __version__,
        "quantities": ",".join(st.options.quantities),
        "tolerance": float(st.options.tolerance),
        "forcing_tolerance": float(st.options.forcing_tolerance),
        "crank_angles": int(st.options.crank_angles),
        "crank_speed": float(st.base.operating.crank_speed),
        "magnetic_frequency": float(st.base.magnetic_frequency),
        "kmax": int(st.options.kmax or st.base.options.fourier_terms),
        "sample_count": int(st.sample_count),
        "seed": -1 if st.seed is None else int(st.seed),
        "axes_json": json.dumps(axes),
        "sampled_json": json.dumps(sampled),
        "base_values_json": json.dumps(base_values, default=str),
        "study_toml": st.source,
    }


def results_path(out: str | Path) -> Path:
    """The Zarr store of a study's output folder: ``out/results.zarr``."""
    return Path(out) / "results.zarr"


class _Store:
    """The Zarr store (format 2) mirroring :class:`_Results`, written batch by batch."""

    def __init__(self, path: Path, results: _Results, chunk: int) -> None:
        self.path = path
        self.results = results
        self.chunk = chunk

    @classmethod
    def create(cls, out: str | Path, results: _Results, chunk: int) -> "_Store":
        path = results_path(out)
        path.parent.mkdir(parents=True, exist_ok=True)
        ds = results.flat_dataset()
        enc = {}
        for name, var in ds.data_vars.items():
            if "point" in var.dims:
                enc[name] = {"chunks": tuple(chunk if d == "point" else var.sizes[d] for d in var.dims)}
        ds.to_zarr(path, mode="w-", zarr_format=2, encoding=enc, consolidated=True)
        return cls(path, results, chunk)

    @classmethod
    def reopen(cls, out: str | Path, results: _Results) -> "_Store":
        import xarray as xr

        path = results_path(out)
        ds = xr.open_zarr(path, consolidated=True)
        fp = ds.attrs.get("fingerprint")
        if fp != results.study.fingerprint():
            raise DesignError(f"--resume: {path} was written by another study (or another motorlink version): "
                              f"fingerprint {str(fp)[:12]}... != {results.study.fingerprint()[:12]}...",
                              hint="resume with the same study file, or choose another --out")
        for name in results.arrays:
            results.arrays[name][...] = ds[name].values
        chunk = int(ds["status"].encoding.get("chunks", (4096,))[0])
        return cls(path, results, chunk)

    def write(self, idx: np.ndarray) -> None:
        import zarr

        g = zarr.open_group(str(self.path), mode="r+", zarr_format=2)
        names = [n for n in self.results.arrays if n != "status"] + ["status"]  # status last
        for name in names:
            arr = self.results.arrays[name]
            sel = (idx,) + (slice(None),) * (arr.ndim - 1)
            g[name].set_orthogonal_selection(sel, arr[idx])


# ------------------------------------------------------------------ the N-D dataset
def _nd_dataset(flat: xr.Dataset) -> xr.Dataset:
    """Reshape a flat store (dims ``point``, ``mode``) into the study's dimensions."""
    import xarray as xr

    axes = json.loads(flat.attrs["axes_json"])
    sampled = json.loads(flat.attrs["sampled_json"])
    count = int(flat.attrs["sample_count"])
    dims = [a["name"] for a in axes] + (["sample"] if sampled else [])
    shape = [len(a["values"]) for a in axes] + ([count] if sampled else [])
    coords: dict[str, Any] = {"mode": flat["mode"].values}
    for a in axes:
        coords[a["name"]] = xr.Variable(a["name"], np.asarray(a["values"]),
                                        {"units": a["unit"], "field": a["field"], "long_name": a["field"]})
    if sampled:
        coords["sample"] = np.arange(count)
        for s in sampled:
            v = flat[f"sample_{s['name']}"]
            coords[s["name"]] = xr.Variable("sample", v.values, {"units": s["unit"], "field": s["field"],
                                                                 "distribution": s["distribution"]})
    data = {}
    for name, var in flat.data_vars.items():
        if name.startswith("sample_") or "point" not in var.dims:
            continue
        extra = [d for d in var.dims if d != "point"]
        vals = np.asarray(var.values).reshape(shape + [flat.sizes[d] for d in extra])
        data[name] = (tuple(dims) + tuple(extra), vals, dict(var.attrs))
    ds = xr.Dataset(data, coords=coords, attrs=dict(flat.attrs))
    return ds


def open_results(out: str | Path) -> xr.Dataset:
    """The results of a study's output folder (or a ``results.zarr`` path) as an N-D Dataset."""
    import xarray as xr

    p = Path(out)
    path = p if p.suffix == ".zarr" else results_path(p)
    if not path.exists():
        raise DesignError(f"{path}: no study results here")
    return _nd_dataset(xr.open_zarr(path, consolidated=True).load())


def to_netcdf(ds: xr.Dataset, path: str | Path, *, overwrite: bool = False) -> Path:
    """Write a study Dataset as NetCDF (scipy backend, NetCDF3: no compiled extras needed)."""
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists; pass overwrite=True (or choose another file)")
    out = ds.copy()
    for name in out.variables:  # NetCDF3 has no unsigned/int64 flags in attrs; keep them plain
        fv = out[name].attrs.get("flag_values")
        if fv is not None:
            out[name].attrs["flag_values"] = np.asarray(fv, np.int8)
    out.to_netcdf(path, engine="scipy")
    return path


# ------------------------------------------------------------------ progress
class _Progress:
    """One line on stderr: done/total, failures, rate, estimate of time left."""

    def __init__(self, total: int, done: int, enabled: bool, stream: Any = None) -> None:
        self.total, self.done0, self.done, self.failed = total, done, done, 0
        self.enabled = enabled
        self.stream = stream or sys.stderr
        self.t0 = time.perf_counter()
        self.last = 0.0

    def update(self, done: int, failed: int, force: bool = False) -> None:
        self.done, self.failed = done, failed
        now = time.perf_counter()
        if not self.enabled or (now - self.last < 0.2 and not force and done < self.total):
            return
        self.last = now
        el = now - self.t0
        new = done - self.done0
        rate = new / el if el > 0 else 0.0
        eta = (self.total - done) / rate if rate > 0 else math.inf
        w = 28
        fill = int(w * done / max(self.total, 1))
        eta_s = "--" if not math.isfinite(eta) else (f"{eta / 60:.0f}m{eta % 60:02.0f}s" if eta >= 60 else f"{eta:.0f}s")
        self.stream.write(f"\r[{'#' * fill}{'.' * (w - fill)}] {done}/{self.total} done, {failed} failed, "
                          f"{rate:.2f} designs/s, ETA {eta_s}   ")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.update(self.done, self.failed, force=True)
            self.stream.write("\n")
            self.stream.flush()


# ------------------------------------------------------------------ run
def _batches(idx: np.ndarray, size: int) -> list[list[int]]:
    return [idx[i : i + size].tolist() for i in range(0, len(idx), size)]


def run(study: Study | str | Path, client: Client | None = None, *, out: str | Path | None = None, resume: bool = False,
        workers: int | None = None, scheduler: str | None = None, batch_size: int | None = None,
        progress: bool | None = None, on_batch: Callable[[int, int], None] | None = None) -> xr.Dataset:
    """Run a design study and return its results as an ``xarray.Dataset``.

    Parameters
    ----------
    study : a :class:`Study` or the path of a study TOML file.
    client : a ``distributed.Client`` to use (a notebook's own); default: make one.
    out : output folder; the results go to ``out/results.zarr`` as points finish.
    resume : continue the store in ``out`` (only pending points are computed).
    workers : worker processes of the local cluster (default: the CPU count); 0 runs the
        points one after the other in this process, without Dask.
    scheduler : address of an existing Dask scheduler (``tcp://host:8786``).
    batch_size : points per task (default: about 8 tasks per worker, at most 64 points).
    progress : show the progress line (default: when stderr is a terminal).
    on_batch : called with (points done, total) after each batch is stored.

    Returns
    -------
    xarray.Dataset
        Dimensions: the grid axes (file order) and ``sample``, then ``mode``; coordinates
        carry ``units``; ``status`` (flag_meanings) and ``reason`` per point; attrs of this
        run: ``startup_seconds`` (cluster start and worker warm-up), ``wall_seconds`` (from the
        first task on), ``compute_seconds`` (sum over the points), ``workers`` and
        ``overhead_fraction`` = (wall_seconds x workers - compute_seconds) / compute_seconds.
    """
    st = study if isinstance(study, Study) else load_study(study)
    _check_run_options(out, resume, client, workers, scheduler, batch_size)
    results = _Results(st)
    store = _open_store(out, resume, results, batch_size)
    pending = np.flatnonzero(results.arrays["status"] == STATUS["pending"])
    show = sys.stderr.isatty() if progress is None else bool(progress)
    bar = _Progress(st.size, st.size - pending.size, show)
    t_start = time.perf_counter()
    t0 = t_start  # reset once the workers are up (startup is reported apart)
    compute = 0.0
    n_workers = 0

    def store_items(items: list[tuple[int, dict[str, Any]]]) -> None:
        nonlocal compute
        idx = results.put(items)
        compute += sum(r["seconds"] for _, r in items)
        if store is not None and idx.size:
            store.write(idx)
        done = int(np.count_nonzero(results.arrays["status"] != STATUS["pending"]))
        failed = int(np.count_nonzero(results.arrays["status"] == STATUS["failed"]))
        bar.update(done, failed)
        if on_batch is not None:
            on_batch(done, st.size)

    own: list[Any] = []
    try:
        if pending.size and workers == 0 and client is None:
            n_workers = 1
            smp = st.samples_si()
            for i in pending:
                store_items([(int(i), evaluate_point(st, int(i), smp))])
        elif pending.size:
            if client is None:
                client = _make_client(st, workers, scheduler, own)
            else:
                plugin = StudyWorkerPlugin(st)
                client.register_plugin(plugin, name=plugin.name)
            n_workers = max(1, len(client.scheduler_info().get("workers", {})))
            t0 = time.perf_counter()
            bar.t0 = t0
            size = batch_size or int(min(64, max(1, math.ceil(pending.size / (8 * n_workers)))))
            _distributed(client, st, pending, size, store_items)
    except KeyboardInterrupt:
        bar.close()
        done = int(np.count_nonzero(results.arrays["status"] != STATUS["pending"]))
        where = f"; finished points are in {results_path(out)}, rerun with --resume" if out is not None else ""
        print(f"interrupted after {done} of {st.size} points{where}", file=sys.stderr)
        raise
    finally:
        for obj in reversed(own):
            try:
                obj.close()
            except (OSError, RuntimeError):  # a cluster already gone (CommClosedError is an OSError)
                pass
    bar.close()
    wall = time.perf_counter() - t0
    flat = results.flat_dataset()
    ds = _nd_dataset(flat)
    ds.attrs.update({"wall_seconds": wall, "startup_seconds": t0 - t_start, "compute_seconds": compute,
                     "workers": n_workers,
                     "overhead_fraction": (wall * n_workers - compute) / compute if compute > 0 else 0.0})
    return ds


def _check_run_options(out: str | Path | None, resume: bool, client: Client | None, workers: int | None,
                       scheduler: str | None, batch_size: int | None) -> None:
    """The options of :func:`run` that exclude each other or are out of range."""
    if resume and out is None:
        raise DesignError("resume: needs out (the folder of the interrupted study)")
    if client is not None and (scheduler is not None or workers is not None):
        raise DesignError("client: give either client, scheduler or workers")
    if scheduler is not None and workers is not None:
        raise DesignError("scheduler and workers: give one (workers sizes a local cluster)")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 0):
        raise DesignError(f"workers = {workers!r}: must be an integer >= 0")
    if batch_size is not None and (isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1):
        raise DesignError(f"batch_size = {batch_size!r}: must be an integer >= 1")


def _open_store(out: str | Path | None, resume: bool, results: _Results, batch_size: int | None) -> _Store | None:
    """The zarr store in ``out``: reopened to resume, else created (never over an existing one)."""
    if out is None:
        return None
    path = results_path(out)
    if resume:
        if not path.exists():
            raise DesignError(f"--resume: {path} does not exist (nothing to resume)")
        store = _Store.reopen(out, results)
    elif path.exists():
        raise FileExistsError(f"{path} exists; pass --resume to continue it, or choose another --out")
    else:
        store = _Store.create(out, results, chunk=max(64, min(4096, batch_size or 256)))
    return store


def _make_client(st: Study, workers: int | None, scheduler: str | None, own: list[Any]) -> Client:
    from distributed import Client, LocalCluster

    if scheduler is not None:
        client = Client(scheduler)
    else:
        n = workers or os.cpu_count() or 1
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               env=dict(_THREAD_ENV), silence_logs=40)
        own.append(cluster)
        client = Client(cluster)
    own.append(client)
    plugin = StudyWorkerPlugin(st)
    client.register_plugin(plugin, name=plugin.name)
    return client


def _distributed(client: Client, st: Study, pending: np.ndarray, size: int,
                 store_items: Callable[[list[tuple[int, dict[str, Any]]]], None]) -> None:
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    # the study travels with each task (a few kB): a scattered copy would be lost with the
    # workers that hold it, and its dependants cancelled
    shared = st
    futures = {client.submit(_run_batch, shared, b, pure=False): (b, 0) for b in _batches(pending, size)}
    queue = as_completed(list(futures))
    for fut in queue:
        batch, attempt = futures.pop(fut)
        try:
            items = fut.result()
        except KilledWorker:
            # find the point that kills workers: one task per point; a single point is tried
            # _KILL_RETRIES more times (a point that only shared a dying worker then succeeds)
            if len(batch) > 1 or attempt < _KILL_RETRIES:
                for i in batch:
                    f = client.submit(_run_batch, shared, [i], pure=False)
                    futures[f] = ([i], attempt + 1 if len(batch) == 1 else 0)
                    queue.add(f)
                continue
            items = [(batch[0], _failed(st, f"KilledWorker: the point killed its worker process in {attempt + 1} "
                                            "tasks (a crash in native code, or out of memory?)"))]
        except (MotorlinkError, OSError) as exc:  # the task failed outside a point (a lost connection): record, go on
            items = [(i, _failed(st, f"{type(exc).__name__}: {exc}")) for i in batch]
        store_items(items)


def _failed(st: Study, reason: str) -> dict[str, Any]:
    return {"values": empty_values(st.options), "status": STATUS["failed"], "reason": reason[:_REASON_LEN], "seconds": 0.0}
