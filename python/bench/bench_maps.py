"""Throughput of spacearm.maps: points per second serially and on a local Dask cluster.

    target/venv/bin/python python/bench/bench_maps.py [--scenario PATH] [--workers 2] [--chunk-size K ...]

For the scenario (default examples/scenarios/sat7_release_map.toml, needs the real
``spacearm.Scenario``):

- serial: ``sc.evaluate(0, n)`` in this process, all n points;
- cluster: ``spacearm.maps.run`` on a ``LocalCluster`` of ``--workers`` processes (one thread
  each, started before the clock), in memory, with the default (calibrated) chunk size and each
  ``--chunk-size``; rate = n / wall of the whole ``run`` call (calibration and task set-up
  included; "w/o calib." = ``attrs["points_per_s"]``, from the first task on);
- plain processes: ``workers`` spawned processes each evaluating a contiguous share, no Dask —
  what the machine itself allows (on a shared VM two vCPUs may not give twice one);
- efficiency = rate_cluster / (workers · rate_serial), and vs plain = rate_cluster / rate_plain
  (the part Dask and the map's bookkeeping cost);
- overhead, from the task stream and the Rust time measured inside each task:
  in-task = 1 − Σ evaluate / Σ task compute (the worker's wall time of each task),
  overall = 1 − Σ evaluate / (wall · workers) (scheduling, transfers, the client's writes,
  idle workers at the end, the calibration);
- the Scenario's pickle: size and dumps+loads time (what one task would pay if the scenario
  travelled with every task instead of once per worker).
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import pickle
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def _share(args) -> float:
    """Worker of the plain-process baseline: load the scenario, evaluate [start, stop)."""
    import spacearm

    path, start, stop = args
    sc = spacearm.Scenario.from_file(path)
    t0 = time.perf_counter()
    sc.evaluate(start, stop)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", type=Path, default=REPO / "examples" / "scenarios" / "sat7_release_map.toml")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--chunk-size", type=int, nargs="*", default=[1], help="extra fixed chunk sizes to time (default: 1)")
    args = ap.parse_args()

    import spacearm
    from distributed import Client, LocalCluster, get_task_stream

    from spacearm import maps

    sc = spacearm.Scenario.from_file(args.scenario)
    n = sc.n_points
    t0 = time.perf_counter()
    sc.evaluate(0, n)
    serial_s = time.perf_counter() - t0
    rate1 = n / serial_s

    bounds = [n * k // args.workers for k in range(args.workers + 1)]
    with multiprocessing.get_context("spawn").Pool(args.workers) as pool:
        pool.map(_share, [(str(args.scenario), 0, 1)] * args.workers)  # start and import first
        t0 = time.perf_counter()
        pool.map(_share, [(str(args.scenario), a, b) for a, b in zip(bounds, bounds[1:])])
        plain_s = time.perf_counter() - t0
    rate_plain = n / plain_s

    maps._require_deps()
    import xarray  # noqa: F401  (the first import is not the map's cost)
    import zarr  # noqa: F401

    blob = pickle.dumps(sc, protocol=pickle.HIGHEST_PROTOCOL)
    t0 = time.perf_counter()
    for _ in range(10):
        pickle.loads(pickle.dumps(sc, protocol=pickle.HIGHEST_PROTOCOL))
    pickle_s = (time.perf_counter() - t0) / 10

    rows = []
    with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, Client(cluster) as client:
        client.run(lambda: __import__("spacearm"))  # the import is not the map's cost
        for chunk in [None] + list(args.chunk_size):
            t0 = time.perf_counter()
            with get_task_stream(client=client) as ts:
                ds = maps.run(sc, client=client, chunk_size=chunk, progress=False)
            wall = time.perf_counter() - t0
            tasks = [t for t in ts.data if str(t["key"]).startswith("spacearm-chunk-")]
            compute = sum(s["stop"] - s["start"] for t in tasks for s in t["startstops"] if s["action"] == "compute")
            ev = ds.attrs["evaluate_s"]
            rows.append({
                "chunk": ds.attrs["chunk_size"], "tasks": ds.attrs["tasks_submitted"], "wall": wall, "rate": n / wall,
                "rate_run": ds.attrs["points_per_s"],
                "eff": (n / wall) / (args.workers * rate1), "vs_plain": (n / wall) / rate_plain, "in_task": 1 - ev / compute if compute else float("nan"),
                "overall": 1 - ev / (wall * args.workers), "task_s": compute / max(1, len(tasks)),
            })

    print(f"scenario {args.scenario.relative_to(REPO) if args.scenario.is_relative_to(REPO) else args.scenario}: {n} points {dict(sc.dims)}, "
          f"{os.cpu_count()} cores")
    print(f"serial sc.evaluate(0, {n}): {serial_s:.2f} s, {rate1:.1f} points/s ({1e3 / rate1:.1f} ms/point)")
    print(f"{args.workers} plain processes: {plain_s:.2f} s, {rate_plain:.1f} points/s (= {rate_plain / rate1:.2f} x serial)")
    print(f"Scenario pickle: {len(blob)} bytes, dumps+loads {pickle_s * 1e3:.2f} ms")
    print(f"{'workers':>7} {'chunk':>5} {'tasks':>5} {'wall s':>7} {'points/s':>9} {'w/o calib.':>10} {'effic.':>7} {'vs plain':>8} {'task s':>7} {'in-task ovh':>11} {'overall ovh':>11}")
    for r in rows:
        print(f"{args.workers:>7} {r['chunk']:>5} {r['tasks']:>5} {r['wall']:>7.2f} {r['rate']:>9.1f} {r['rate_run']:>10.1f} {r['eff']:>7.1%} {r['vs_plain']:>8.1%} {r['task_s']:>7.3f} "
              f"{r['in_task']:>11.2%} {r['overall']:>11.1%}")


if __name__ == "__main__":
    main()
