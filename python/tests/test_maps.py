"""spacearm.maps: a map on Dask equals the serial evaluation bit for bit, resumes only the
missing chunks, survives a worker killed mid-run, and refuses a store of another scenario."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("distributed")
xr = pytest.importorskip("xarray")
pytest.importorskip("zarr")

import spacearm  # noqa: E402
from spacearm import maps  # noqa: E402

from conftest import REPO  # noqa: E402

TINY = REPO / "python" / "tests" / "data" / "tiny_map.toml"  # 2 masses x 3 x 1 x 2 x 1 = 12 points
FAILED = {3, 4}  # status_legend: infeasible, failed (NaN floats)


def tiny_with(old: str, new: str):
    text = TINY.read_text()
    assert old in text
    return spacearm.Scenario.from_toml(text.replace(old, new), base_dir=str(TINY.parent))


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, Client(cluster) as c:
        yield c


@pytest.fixture(scope="module")
def sc():
    # x = 17.1 and 30 m lie outside sat7's reach: failed points (NaN, status infeasible) beside
    # solved ones. (The reachable tiny map itself is now solved at every point with 4 starts.)
    return tiny_with("x = { start = 4.2, stop = 4.8, count = 3 }", "x = { start = 4.2, stop = 30.0, count = 3 }")


def serial(sc) -> dict:
    return sc.evaluate(0, sc.n_points)


def assert_map_equals(ds, ref: dict, sc) -> None:
    """Every output of the N-D map, flattened back to point order, equals `ref` bit for bit
    (NaN equal to NaN), with the contract's dtype."""
    assert list(ds.status.dims) == list(sc.dims)
    for name, _, _, _ in sc.outputs:
        got = ds[name].values.reshape(ref[name].shape)
        assert got.dtype == ref[name].dtype, name
        assert np.array_equal(got, ref[name], equal_nan=True), name


def test_map_equals_serial_bit_for_bit(client, sc, tmp_path):
    ref = serial(sc)
    assert np.isin(ref["status"], list(FAILED)).any() and (ref["status"] == 0).any()  # both kinds of points
    mem = maps.run(sc, client=client, chunk_size=5, progress=False)  # 12 points: a short last chunk
    assert_map_equals(mem, ref, sc)
    assert mem.attrs["tasks_submitted"] == 3 and mem.attrs["points_computed"] == sc.n_points
    disk = maps.run(sc, client=client, out=tmp_path / "m.zarr", chunk_size=5, progress=False)
    assert_map_equals(disk, ref, sc)
    assert_map_equals(maps.open_map(tmp_path / "m.zarr"), ref, sc)
    # The coordinates and their units.
    assert np.array_equal(disk.mass.values, sc.coords["mass"]) and disk.mass.attrs["units"] == "kg"
    assert np.array_equal(disk.x.values, sc.coords["x"]) and disk.x.attrs["units"] == "m"
    assert np.array_equal(disk.orientation_xyzw.values, sc.coords["orientation"])
    assert list(disk.joint.values) == list(sc.robot.joint_names)
    assert disk.tau.dims[-1] == "joint" and disk.base_accel.dims[-1] == "axis6"
    assert disk.tau.attrs["units"] == "N·m" and disk.status.attrs["flag_values"] == [0, 1, 2, 3, 4]
    assert disk.attrs["scenario_toml"] == sc.to_toml() and disk.attrs["status_legend"] == sc.status_legend


def test_flat_store_reads_with_xarray(client, sc, tmp_path):
    maps.run(sc, client=client, out=tmp_path / "m.zarr", chunk_size=4, progress=False)
    flat = xr.open_zarr(tmp_path / "m.zarr")
    assert flat.status.dims == ("point",) and flat.sizes["point"] == sc.n_points
    assert flat.status.dtype == serial(sc)["status"].dtype  # not decoded to float
    assert flat.done.values.all() and flat.sizes["chunk"] == 3
    assert flat.status.encoding["chunks"] == (4,)  # one zarr chunk per task


def test_nan_only_where_the_point_failed(client, sc):
    ds = maps.run(sc, client=client, chunk_size=3, progress=False)
    failed = np.isin(ds.status.values, list(FAILED))
    assert failed.any()
    for name, shape, _, _ in sc.outputs:
        v = ds[name].values
        if v.dtype.kind != "f":
            continue
        nan = np.isnan(v).reshape(failed.shape + (-1,))
        assert nan[failed].all() and not nan[~failed].any(), name


def test_resume_recomputes_only_missing_chunks(client, sc, tmp_path):
    out = tmp_path / "m.zarr"
    n_chunks, k = 6, 2
    with pytest.raises(maps.MapInterrupted):
        maps.run(sc, client=client, out=out, chunk_size=2, progress=False, _stop_after_chunks=k)
    part = xr.open_zarr(out)
    done = part.done.values
    assert done.sum() == k
    # The chunks not done hold the not-computed values: status -1, NaN floats.
    for c in np.flatnonzero(~done):
        assert (part.status.values[2 * c:2 * c + 2] == -1).all()
        assert np.isnan(part.sum_abs_tau.values[2 * c:2 * c + 2]).all()
    ds = maps.run(sc, client=client, out=out, progress=False)  # chunk size taken from the store
    assert ds.attrs["tasks_submitted"] == n_chunks - k
    assert ds.attrs["chunks_done_before"] == k
    assert_map_equals(ds, serial(sc), sc)
    again = maps.run(sc, client=client, out=out, progress=False)
    assert again.attrs["tasks_submitted"] == 0
    assert_map_equals(again, serial(sc), sc)


def test_resume_refuses_another_scenario(client, sc, tmp_path):
    out = tmp_path / "m.zarr"
    maps.run(sc, client=client, out=out, chunk_size=6, progress=False)
    other = tiny_with("masses = [10.0, 100.0]", "masses = [20.0]")
    with pytest.raises(ValueError, match=r"different scenario.*--out.*--overwrite"):
        maps.run(other, client=client, out=out, progress=False)
    with pytest.raises(ValueError, match="chunk_size=6"):
        maps.run(sc, client=client, out=out, chunk_size=4, progress=False)
    ds = maps.run(other, client=client, out=out, overwrite=True, progress=False)
    assert_map_equals(ds, serial(other), other)


def test_overwrite_refuses_a_directory_that_is_not_a_store(client, sc, tmp_path):
    d = tmp_path / "notes"
    d.mkdir()
    (d / "keep.txt").write_text("mine")
    with pytest.raises(FileExistsError, match="not a zarr store"):
        maps.run(sc, client=client, out=d, overwrite=True, progress=False)
    with pytest.raises(ValueError, match="not a spacearm map store"):
        maps.run(sc, client=client, out=d, progress=False)
    assert (d / "keep.txt").read_text() == "mine"


def test_progress_on_stderr(client, sc, capsys):
    maps.run(sc, client=client, chunk_size=4, progress=True)
    err = capsys.readouterr().err
    assert f"{sc.n_points}/{sc.n_points} points" in err and "points/s" in err and "ETA" in err
    maps.run(sc, client=client, chunk_size=4, progress=False)
    assert capsys.readouterr().err == ""


def test_default_chunk_size():
    # 0.5 s of work per task ...
    assert maps.default_chunk_size(0.01, 10**6, 2, 100) == 50
    # ... but at least 4 chunks per worker thread ...
    assert maps.default_chunk_size(0.001, 1000, 2, 100) == 125
    # ... at most MAX_CHUNK_BYTES per chunk, at least one point.
    assert maps.default_chunk_size(1e-9, 10**9, 1, 2**20) == maps.MAX_CHUNK_BYTES // 2**20
    assert maps.default_chunk_size(10.0, 10**6, 2, 100) == 1


def test_calibrated_run_has_enough_chunks(client, sc):
    ds = maps.run(sc, client=client, progress=False)
    assert ds.attrs["t_point_s"] > 0
    assert ds.attrs["n_chunks"] >= min(sc.n_points, 4 * 2)  # >= 4 per worker thread


def test_bad_arguments(client, sc):
    with pytest.raises(ValueError, match="chunk_size"):
        maps.run(sc, client=client, chunk_size=0)
    with pytest.raises(ValueError, match="workers"):
        maps.run(sc, client=client, workers=2)


def test_import_spacearm_does_not_import_dask():
    code = "import sys, spacearm; print(any(m in sys.modules for m in ('dask', 'distributed', 'xarray', 'zarr')))"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "False"


def test_missing_dependency_message(monkeypatch):
    monkeypatch.setitem(sys.modules, "zarr", None)  # `import zarr` raises ImportError
    with pytest.raises(ImportError, match=r'pip install "dask\[distributed\]" xarray zarr'):
        maps.run(spacearm.Scenario.from_file(TINY))


# Last in the module: it kills one worker of the shared cluster (its nanny starts a new one).
def test_worker_killed_mid_run(client, tmp_path):
    slow = tiny_with("starts = 4", "starts = 32")  # 12 points of ~0.1 s: tasks still running after the first
    killed = {}

    def kill_a_busy_worker(c, written, cl):
        if killed:
            return
        busy = {w: keys for w, keys in cl.processing().items() if keys}
        worker = next(iter(busy))
        pid = cl.run(os.getpid, workers=[worker])[worker]
        os.kill(pid, signal.SIGKILL)
        killed.update(pid=pid, worker=worker, tasks=len(busy[worker]))

    before = set(client.run(os.getpid).values())
    ds = maps.run(slow, client=client, out=tmp_path / "k.zarr", chunk_size=1, progress=False, _on_chunk=kill_a_busy_worker)
    assert killed and killed["tasks"] >= 1  # it died with work assigned
    assert killed["pid"] in before
    assert ds.attrs["tasks_submitted"] == slow.n_points and ds.done.values.all()
    assert_map_equals(ds, serial(slow), slow)
    client.wait_for_workers(2, timeout=60)
    assert killed["pid"] not in set(client.run(os.getpid).values())
