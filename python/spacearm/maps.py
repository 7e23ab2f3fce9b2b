"""Capability maps on Dask: every point of a ``spacearm.Scenario`` (10⁵–10⁷ posture problems),
on a laptop (a ``LocalCluster`` started here) or on any ``dask.distributed`` cluster, streamed
into a zarr store that a later run resumes.

>>> import spacearm.maps
>>> ds = spacearm.maps.run("examples/scenarios/sat7_release_map.toml", out="out/map.zarr")
>>> ds.sum_abs_tau.sel(mass=100.0)          # doctest: +SKIP

A task is one ``Scenario.evaluate(start, stop)`` call on a chunk of contiguous flat point
indices (C order over ``Scenario.dims``), run on a worker; the client writes each finished chunk
to the store, then marks it done. A rerun with the same ``out`` and the same scenario computes
only the chunks not marked done. The layout of the Dataset is in ``spacearm._map_layout`` and
docs/python.md ("Maps on Dask").

Needs ``pip install "dask[distributed]" xarray zarr`` (imported when a map is run, not by
``import spacearm``).
"""

from __future__ import annotations

import math
import os
import pickle
import time
import uuid
from pathlib import Path
from typing import Any, Callable, Optional, Union

from ._map_layout import Layout, nd_view
from ._progress import Progress

__all__ = ["run", "open_map", "load_scenario", "default_chunk_size", "calibrate", "MapInterrupted"]

DEPS_HINT = 'spacearm.maps needs dask.distributed, xarray and zarr: pip install "dask[distributed]" xarray zarr'

# Chunk sizing. A dask task costs ~1-5 ms beyond its compute (scheduler round trip, result
# serialization, the client's zarr write of the chunk; python/bench/bench_maps.py measures it):
# 0.5 s of compute per task keeps that under 1 %, well inside the 5 % budget, while a chunk is
# still small enough for a steady progress report and for a worker death to cost < 1 s of work.
TARGET_TASK_S = 0.5
# At least this many chunks per worker thread, so that the last wave of tasks leaves the
# workers idle for at most ~1/4 of a worker's share.
MIN_CHUNKS_PER_THREAD = 4
# One chunk's results (and its zarr chunk) stay below this many bytes.
MAX_CHUNK_BYTES = 32 * 2**20


class MapInterrupted(RuntimeError):
    """The run stopped before every chunk was done; the store keeps the finished ones."""


def _require_deps() -> None:
    try:
        import dask  # noqa: F401
        import distributed  # noqa: F401
        import xarray  # noqa: F401
        import zarr  # noqa: F401
    except ImportError as e:
        raise ImportError(f"{DEPS_HINT} (missing: {e.name})") from e


def load_scenario(scenario: Any) -> Any:
    """A ``spacearm.Scenario`` as given, or read from a path (``spacearm.ScenarioError`` on a bad file)."""
    if isinstance(scenario, (str, os.PathLike)):
        import spacearm

        return spacearm.Scenario.from_file(os.fspath(scenario))
    return scenario


def cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def calibrate(sc: Any, budget_s: float = 0.25, probes: int = 8) -> tuple:
    """(seconds per point, {output: dtype}) from ``evaluate(i, i+1)`` at up to ``probes``
    evenly spread points (stopping once ``budget_s`` is spent), on this process; when points
    cost under 1 ms, the per-call cost would dominate, so a contiguous run is timed instead."""
    n = int(sc.n_points)
    if n == 0:
        raise ValueError("scenario has no points (a dimension of size 0)")
    k = min(n, probes)
    spent, count, dtypes = 0.0, 0, None
    for j in range(k):
        i = (j * n) // k
        t0 = time.perf_counter()
        res = sc.evaluate(i, i + 1)
        spent += time.perf_counter() - t0
        count += 1
        if dtypes is None:
            dtypes = {name: a.dtype for name, a in res.items()}
        if spent >= budget_s:
            break
    t_point = spent / count
    if t_point < 1e-3 and n > count:
        m = int(min(n, 100_000, max(2, budget_s / max(t_point, 1e-7))))
        t0 = time.perf_counter()
        sc.evaluate(0, m)
        t_point = (time.perf_counter() - t0) / m
    return max(t_point, 1e-9), dtypes


def default_chunk_size(t_point_s: float, n_points: int, threads: int, bytes_per_point: int) -> int:
    """ceil(TARGET_TASK_S / t_point), capped so that there are >= MIN_CHUNKS_PER_THREAD chunks
    per worker thread and a chunk holds <= MAX_CHUNK_BYTES; at least 1."""
    chunk = math.ceil(TARGET_TASK_S / t_point_s)
    chunk = min(chunk, max(1, n_points // (MIN_CHUNKS_PER_THREAD * max(1, threads))))
    chunk = min(chunk, max(1, MAX_CHUNK_BYTES // max(1, bytes_per_point)))
    return max(1, int(chunk))


def _bytes_per_point(sc: Any, dtypes: dict) -> int:
    return sum(int(math.prod(shape)) * dtypes[name].itemsize for name, shape, _, _ in sc.outputs if name in dtypes)


def _evaluate_chunk(sc: Any, start: int, stop: int) -> tuple:
    """The task: one Rust call on the worker, timed from inside."""
    t0 = time.perf_counter()
    res = sc.evaluate(start, stop)
    return start, stop, res, time.perf_counter() - t0


def _load_pickled(blob: bytes) -> Any:
    return pickle.loads(blob)


def _store_dtypes(path: Path) -> dict:
    import zarr

    g = zarr.open_group(str(path), mode="r")
    return {name: arr.dtype for name, arr in g.arrays()}


def _resume_layout(sc: Any, path: Path, chunk_size: Optional[int]) -> Layout:
    from ._map_layout import FORMAT
    from ._map_store import is_map_store, read_attrs

    attrs = read_attrs(path) if is_map_store(path) else {}
    if attrs.get("format") != FORMAT:
        raise ValueError(f"{path} exists and is not a spacearm map store; pass another out (--out) or overwrite=True (--overwrite)")
    if attrs.get("scenario_toml") != sc.to_toml():
        was = attrs.get("scenario_path") or "another scenario"
        raise ValueError(f"{path} holds the map of a different scenario ({was}); pass another out (--out) or overwrite=True (--overwrite) to replace it")
    stored = int(attrs["chunk_size"])
    if chunk_size is not None and int(chunk_size) != stored:
        raise ValueError(f"chunk_size={chunk_size}: {path} was written with chunk_size={stored}; resume with that (or none), or overwrite=True (--overwrite)")
    return Layout(sc, _store_dtypes(path), stored)


def _threads_of(client: Any) -> int:
    if not client.nthreads():
        client.wait_for_workers(1, timeout=120)
    return sum(client.nthreads().values())


def run(
    scenario: Any,
    client: Any = None,
    out: Union[str, os.PathLike, None] = None,
    chunk_size: Optional[int] = None,
    progress: bool = True,
    workers: Optional[int] = None,
    overwrite: bool = False,
    *,
    _stop_after_chunks: Optional[int] = None,
    _on_chunk: Optional[Callable[..., Any]] = None,
) -> Any:
    """Evaluate every point of ``scenario`` (a ``spacearm.Scenario`` or a path) on Dask and
    return the map as an ``xarray.Dataset`` on the scenario's dims (``open_map``'s view).

    ``client``: a ``distributed.Client`` to use; None starts a ``LocalCluster`` of ``workers``
    worker processes (default one per core), one thread each, closed at the end. ``out``: a
    zarr store path, written chunk by chunk as tasks finish and resumed when it already holds
    this scenario's map (a different scenario is a ``ValueError``; ``overwrite=True`` replaces
    it); None keeps the map in memory. ``chunk_size``: points per task (default: from a timing of
    a few points, see ``default_chunk_size``). ``progress``: a progress line on stderr.

    The result's ``attrs`` add the run's statistics: ``tasks_submitted``, ``chunks_done_before``,
    ``points_computed``, ``wall_s``, ``startup_s`` (of it, starting the LocalCluster),
    ``evaluate_s`` (summed Rust time in the tasks), ``points_per_s`` (after the startup),
    ``threads``, ``t_point_s`` (the calibration; None on a resume).
    ``MapInterrupted`` or ``KeyboardInterrupt`` leave the finished chunks in ``out``.
    """
    _require_deps()
    from ._map_store import MemorySink, ZarrSink

    sc = load_scenario(scenario)
    if client is not None and workers is not None:
        raise ValueError("workers: only without a client (the client's cluster has its own workers)")
    if workers is not None and int(workers) < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if chunk_size is not None and int(chunk_size) < 1:
        raise ValueError(f"chunk_size must be >= 1, got {chunk_size}")
    path = Path(out) if out is not None else None
    threads = _threads_of(client) if client is not None else int(workers or cpu_count())

    t_point = None
    if path is not None and path.exists() and not overwrite:
        layout = _resume_layout(sc, path, chunk_size)
        sink = ZarrSink.open(path, layout)
    else:
        t_point, dtypes = calibrate(sc)
        if chunk_size is None:
            chunk_size = default_chunk_size(t_point, sc.n_points, threads, _bytes_per_point(sc, dtypes))
        layout = Layout(sc, dtypes, int(chunk_size))
        sink = MemorySink(layout) if path is None else ZarrSink.create(path, layout, overwrite)

    todo = [c for c in range(layout.n_chunks) if not sink.done[c]]
    done_before = layout.n_chunks - len(todo)
    points_before = sum(b - a for a, b in map(layout.chunk_range, (c for c in range(layout.n_chunks) if sink.done[c])))
    stats = {"tasks_submitted": 0, "chunks_done_before": done_before, "points_computed": 0, "evaluate_s": 0.0, "startup_s": 0.0}
    t0 = time.perf_counter()
    if todo:
        _compute(sc, layout, sink, todo, client, threads, progress, points_before, stats, _stop_after_chunks, _on_chunk)
    wall = time.perf_counter() - t0
    ds = open_map(path) if path is not None else nd_view(sink.dataset())
    compute_s = wall - stats["startup_s"]
    ds.attrs.update(stats, wall_s=wall, threads=threads, t_point_s=t_point,
                    points_per_s=(stats["points_computed"] / compute_s if compute_s > 0 else None))
    return ds


def _compute(sc, layout, sink, todo, client, threads, progress, points_before, stats, stop_after, on_chunk) -> None:
    from distributed import Client, LocalCluster, as_completed

    own = client is None
    cluster = None
    bar = None
    pending = {}
    try:
        t0 = time.perf_counter()
        if own:
            cluster = LocalCluster(n_workers=threads, threads_per_worker=1, processes=True, dashboard_address=None)
            client = Client(cluster)
        stats["startup_s"] = time.perf_counter() - t0
        bar = Progress(layout.n_points, already=points_before, enabled=progress, label=f"map {layout.path or ''}".strip())
        token = uuid.uuid4().hex[:12]
        # The scenario reaches each worker once: a task that unpickles it, which the tasks of
        # the chunks depend on (the scheduler copies its result to each worker that needs it,
        # and recomputes it from the pickle if every worker holding it dies, which a scattered
        # object could not survive). sat7's pickles to 9 kB in 0.1 ms (bench_maps.py), so
        # pickling it into every task would cost little too, but would grow with the model
        # and with the number of tasks the scheduler holds.
        sc_future = client.submit(_load_pickled, pickle.dumps(sc, protocol=pickle.HIGHEST_PROTOCOL), key=f"spacearm-scenario-{token}")
        # A bounded window of tasks in flight: enough to keep every thread busy while the client
        # writes, without holding 10⁵ futures (or their results) at once.
        window = max(4, 3 * threads)
        chunks = iter(todo)
        queue = as_completed()

        def submit_next() -> None:
            c = next(chunks, None)
            if c is None:
                return
            start, stop = layout.chunk_range(c)
            f = client.submit(_evaluate_chunk, sc_future, start, stop, key=f"spacearm-chunk-{token}-{c}")
            pending[f.key] = (c, f)
            stats["tasks_submitted"] += 1
            queue.add(f)

        for _ in range(window):
            submit_next()
        written = 0
        for f in queue:
            c, _ = pending.pop(f.key)
            try:
                start, stop, res, t_eval = f.result()
            except Exception as e:
                a, b = layout.chunk_range(c)
                raise RuntimeError(f"chunk {c} (points {a}..{b - 1}) failed on a worker: {type(e).__name__}: {e}") from e
            layout.check_result(res, start, stop)
            sink.write(c, start, stop, res)
            written += 1
            stats["points_computed"] += stop - start
            stats["evaluate_s"] += t_eval
            bar.update(stop - start)
            if on_chunk is not None:
                on_chunk(c, written, client)
            if stop_after is not None and written >= stop_after:
                raise MapInterrupted(f"stopped after {written} chunks (_stop_after_chunks)")
            submit_next()
    finally:
        if pending:
            client.cancel([f for _, f in pending.values()])
        if bar is not None:
            bar.close()
        if own:
            if client is not None:
                client.close()
            if cluster is not None:
                cluster.close()


def open_map(path: Union[str, os.PathLike]) -> Any:
    """The map in zarr store ``path`` as an ``xarray.Dataset`` on the scenario's dims (lazy,
    dask-backed). ``xarray.open_zarr(path)`` gives the stored flat layout itself."""
    _require_deps()
    import warnings

    import xarray as xr

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*[Cc]onsolidated metadata.*")
        flat = xr.open_zarr(os.fspath(path), mask_and_scale=False)
    return nd_view(flat)
