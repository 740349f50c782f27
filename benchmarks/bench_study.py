"""Benchmark: design studies (motorlink.study).

1. Per-design cost of the default quantity set, warm, in one process: modes at 36 crank
   angles, resonance margin, steady-state response at the operating speed; breakdown by stage.
   Target: <= 0.5 s per design.
2. Throughput (designs/s) of a 24-design map with 1 and 2 Dask worker processes (LocalCluster,
   one thread each), the scheduling overhead as a fraction of the work
   ((wall x workers - compute) / compute), the efficiency against the serial per-design cost,
   and the projected throughput per core for a 10 000-design study.

Run:  OPENBLAS_NUM_THREADS=1 python benchmarks/bench_study.py   (prints medians and ratios)
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import statistics  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from motorlink.study import QuantityOptions, evaluate_design, run, study_from_dict  # noqa: E402

TARGET_S = 0.5


def per_design_cost() -> float:
    st = map_study(6, 4)
    opts = QuantityOptions()  # the default set: 5 modes, 36 angles, margin, response
    designs = [st.design(i) for i in range(st.size)]
    evaluate_design(designs[0], opts)  # warm: element models, Functions, factor tables
    totals, cpu, stages = [], [], {}
    for d in designs[1:13]:
        t0, c0 = time.perf_counter(), time.process_time()
        _, tm, problems = evaluate_design(d, opts)
        totals.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        assert not problems, problems
        for k, v in tm.items():
            stages.setdefault(k, []).append(v)
    med = statistics.median(totals)
    print(f"per-design cost, default quantities (5 modes, 36 crank angles, margin, response), warm, 1 process:")
    print(f"  median {med:.3f} s over {len(totals)} designs (target <= {TARGET_S} s: "
          f"{'met' if med <= TARGET_S else 'NOT met'}, ratio {med / TARGET_S:.2f}); CPU time median "
          f"{statistics.median(cpu):.3f} s (less sensitive to the other users of the machine)")
    for k, v in stages.items():
        print(f"    {k:9s} {statistics.median(v):.4f} s  ({100 * statistics.median(v) / med:4.1f} %)")
    return med


def map_study(n_braid: int, n_speed: int):
    return study_from_dict({
        "name": "bench", "design": "paper-1links",
        "grid": [{"field": "material.braid_angle", "from": "22 deg", "to": "40 deg", "steps": n_braid},
                 {"field": "operating.crank_speed", "from": "250 rpm", "to": "330 rpm", "steps": n_speed}],
    })


def throughput(serial_cost: float) -> None:
    from distributed import Client, LocalCluster

    st = map_study(6, 4)
    print(f"\nthroughput of a {st.size}-design map (default quantities), Dask LocalCluster, 1 thread per worker:")
    for n in (1, 2):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               env={"OPENBLAS_NUM_THREADS": "1"}, silence_logs=40)
        client = Client(cluster)
        try:
            run(map_study(2, 2), client=client, progress=False)  # warm the workers (plugin + one batch)
            ds = run(st, client=client, progress=False)
        finally:
            client.close()
            cluster.close()
        wall, comp = ds.attrs["wall_seconds"], ds.attrs["compute_seconds"]
        rate = st.size / wall
        per_point = comp / st.size
        print(f"  {n} worker(s): {rate:.2f} designs/s, wall {wall:.1f} s, compute {comp:.1f} s "
              f"({per_point:.3f} s/design on the workers), overhead {100 * ds.attrs['overhead_fraction']:.1f} % of the work,"
              f" efficiency vs serial {serial_cost * st.size / (wall * n):.2f} per worker")
        if n == 1:
            proj = 1.0 / per_point / (1 + max(ds.attrs["overhead_fraction"], 0.0))
            print(f"  projected, 10 000 designs: {proj:.2f} designs/s per core -> {10_000 / proj / 3600:.2f} core-hours")
    print(f"  (cores on this machine: {os.cpu_count()}, load average {os.getloadavg()[0]:.1f}: shared)")


if __name__ == "__main__":
    cost = per_design_cost()
    throughput(cost)
