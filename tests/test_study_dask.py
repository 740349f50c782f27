"""Design studies on a real Dask LocalCluster with 2 worker processes: the results equal the
serial single-design API point by point (bit for bit), and a worker process killed during a
task does not lose or change anything."""
from __future__ import annotations

import os
import signal
import threading
import time

import numpy as np
import pytest

from motorlink.study import STATUS, evaluate_point, run, study_from_dict

distributed = pytest.importorskip("distributed")


_DATA = {
    "name": "dask",
    "design": "paper-1links",
    "grid": [{"field": "material.braid_angle", "values": ["25 deg", "35 deg"]},
             {"field": "operating.crank_speed", "from": "260 rpm", "to": "300 rpm", "steps": 2}],
    "options": {"modes": 2, "crank_angles": 8},
}


def study(n_speeds: int = 2, quantities: list[str] | None = None):
    extra = {} if quantities is None else {"quantities": quantities}
    return study_from_dict({**_DATA, **extra, "grid": [_DATA["grid"][0], _DATA["grid"][1] | {"steps": n_speeds}]})


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                       env={"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}, silence_logs=40)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def check_serial(ds, st):
    """Every point equals motorlink.study.evaluate_point (the serial single-design API)."""
    smp = st.samples_si()
    flat = {n: ds[n].values.reshape((st.size,) + ds[n].shape[len(st.shape):]) for n in ds.data_vars}
    for i in range(st.size):
        ref = evaluate_point(st, i, smp)
        assert flat["status"][i] == ref["status"] == STATUS["ok"]
        for name, v in ref["values"].items():
            got = flat[name][i]
            if np.asarray(v).dtype.kind == "f":
                np.testing.assert_array_equal(got, v, err_msg=f"{name} at point {i}")  # bit for bit
            else:
                assert (got == v).all(), name


def test_two_workers_equal_the_serial_api(client):
    st = study()
    ds = run(st, client=client, batch_size=1, progress=False)
    assert ds.attrs["workers"] == 2
    assert ds["status"].shape == (2, 2)
    check_serial(ds, st)


def test_a_worker_killed_during_a_task(client, tmp_path):
    st = study(n_speeds=3, quantities=["frequencies"])  # 6 points, one per task (the plumbing, not the numbers)
    pids = list(client.run(os.getpid).values())
    killed = []

    def kill_one_when_busy():
        # a task is running on the worker when the scheduler says so: kill that process
        deadline = time.time() + 120
        while time.time() < deadline and not killed:
            proc = client.processing()
            busy = [w for w, keys in proc.items() if keys]
            if busy:
                info = client.scheduler_info()["workers"]
                pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
                if pid in pids and info:
                    time.sleep(0.3)  # inside the task (building the design's system)
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)
                    return
            time.sleep(0.05)

    t = threading.Thread(target=kill_one_when_busy)
    t.start()
    ds = run(st, client=client, batch_size=1, out=tmp_path / "out", progress=False)
    t.join()
    assert killed, "no worker was killed"
    assert (ds["status"].values == STATUS["ok"]).all()  # the lost task was run again elsewhere
    check_serial(ds, st)


@pytest.mark.slow
def test_cli_against_a_scheduler_address_with_resume(client, tmp_path, capsys):
    """``motorlink study FILE --scheduler ADDRESS --out DIR``, then ``--resume`` (nothing left)."""
    from motorlink.cli import main
    from motorlink.study import open_results

    f = tmp_path / "s.toml"
    f.write_text('name = "sched"\ndesign = "paper-1links"\nquantities = ["frequencies"]\n'
                 '[[grid]]\nfield = "links.coupler.thickness"\nvalues = ["4 mm", "6 mm"]\n'
                 '[options]\nmodes = 2\ncrank_angles = 8\n')
    address = client.scheduler.address
    out = tmp_path / "out"
    assert main(["study", str(f), "--scheduler", address, "--out", str(out), "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "2 designs (pending 0, ok 2" in text and "2 worker(s)" in text
    first = open_results(out)
    assert main(["study", str(f), "--scheduler", address, "--out", str(out), "--resume", "--no-progress"]) == 0
    again = open_results(out)
    np.testing.assert_array_equal(first["frequency_min"].values, again["frequency_min"].values)
    st = load_study_for_check(f)
    for i in range(2):
        np.testing.assert_array_equal(first["frequency_min"].values[i], evaluate_point(st, i)["values"]["frequency_min"])


def load_study_for_check(path):
    from motorlink.study import load_study

    return load_study(path)


@pytest.mark.slow
def test_ctrl_c_on_a_local_cluster_then_resume(tmp_path):
    """Ctrl-C (SIGINT) on ``motorlink study --workers 2``: exit 130, the finished points are kept
    and named, the cluster is closed; ``--resume`` completes it equal to an uninterrupted run."""
    import subprocess
    import sys

    import xarray as xr

    from motorlink.study import load_study, open_results

    f = tmp_path / "s.toml"
    f.write_text('name = "ctrlc"\ndesign = "paper-1links"\n'
                 '[[grid]]\nfield = "material.braid_angle"\nfrom = "24 deg"\nto = "36 deg"\nsteps = 4\n'
                 '[[grid]]\nfield = "operating.crank_speed"\nvalues = ["270 rpm", "300 rpm"]\n'
                 '[options]\nmodes = 2\ncrank_angles = 8\n')
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "motorlink.cli", "study", str(f), "--workers", "2", "--out",
                             str(out), "--batch-size", "1", "--no-progress"],
                            env=dict(os.environ, OPENBLAS_NUM_THREADS="1"), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    store = out / "results.zarr"
    deadline = time.time() + 300
    while time.time() < deadline and proc.poll() is None:
        time.sleep(0.3)
        try:
            if int(np.count_nonzero(xr.open_zarr(store, consolidated=False)["status"].values)) >= 2:
                break
        except Exception:
            continue
    assert proc.poll() is None, proc.stderr.read().decode()
    proc.send_signal(signal.SIGINT)
    rc = proc.wait(timeout=120)
    err = proc.stderr.read().decode()
    assert rc == 130 and "rerun with --resume" in err, err
    n_done = int(np.count_nonzero(open_results(out)["status"].values))
    assert 2 <= n_done <= 8
    st = load_study(f)
    done = run(st, workers=0, out=out, resume=True, progress=False)
    ref = run(st, workers=0, progress=False)
    for name in ref.data_vars:
        if name != "compute_time":
            assert (done[name].values == ref[name].values).all() or np.array_equal(done[name].values, ref[name].values,
                                                                                  equal_nan=True), name


class _CrashAt(distributed.WorkerPlugin):
    """Test plugin: point ``index`` kills its worker process, on every (restarted) worker."""

    name = "crash-at"

    def __init__(self, index: int) -> None:
        self.index = index

    def setup(self, worker=None) -> None:
        import motorlink.study.runner as runner

        original = runner.evaluate_point
        index = self.index

        def evaluate_point(study, i, samples=None):
            if i == index:
                os._exit(1)  # a crash in native code, as far as Dask can tell
            return original(study, i, samples)

        runner.evaluate_point = evaluate_point


@pytest.mark.slow
def test_a_point_that_always_kills_its_worker_is_recorded_and_the_rest_finishes():
    import sys

    import cloudpickle
    import dask

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    st = study()  # 4 points
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                           dashboard_address=None, silence_logs=50)
        c = distributed.Client(cluster)
        try:
            c.register_plugin(_CrashAt(1))
            ds = run(st, client=c, batch_size=2, progress=False)
        finally:
            c.close()
            cluster.close()
    status = ds["status"].values.ravel().tolist()
    assert status == [STATUS["ok"], STATUS["failed"], STATUS["ok"], STATUS["ok"]], ds["reason"].values.ravel().tolist()
    assert str(ds["reason"].values.ravel()[1]).startswith("KilledWorker")
    check_serial(ds.isel(braid_angle=[1]), study_from_dict({**_DATA, "grid": [_DATA["grid"][0] | {"values": ["35 deg"]},
                                                                              _DATA["grid"][1]]}))
