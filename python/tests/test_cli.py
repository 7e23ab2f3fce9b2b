"""The `spacearm` command: --help everywhere, `map` writes a zarr store xarray reads (and
resumes it), `plot` writes PNGs, `release`/`capture` print JSON, bad scenario files exit 2 with
file:line: key on stderr and no traceback."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")
xr = pytest.importorskip("xarray")
pytest.importorskip("zarr")
pytest.importorskip("matplotlib")

import spacearm  # noqa: E402
from spacearm import cli  # noqa: E402

from conftest import REPO  # noqa: E402

TINY = REPO / "python" / "tests" / "data" / "tiny_map.toml"
CAPTURE = REPO / "examples" / "scenarios" / "sat7_capture.toml"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def tiny_text() -> str:
    """The tiny scenario with its URDF path made absolute, to copy elsewhere."""
    urdf = 'urdf = "../../../examples/models/sat7.urdf"'
    text = TINY.read_text()
    assert urdf in text
    return text.replace(urdf, f'urdf = "{REPO / "examples" / "models" / "sat7.urdf"}"')


def console_script() -> Path:
    return Path(sys.executable).parent / "spacearm"


@pytest.fixture(scope="module")
def scheduler():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        yield cluster.scheduler_address


@pytest.fixture(scope="module")
def map_store(tmp_path_factory, scheduler):
    out = tmp_path_factory.mktemp("cli") / "tiny.zarr"
    assert cli.main(["map", str(TINY), "--out", str(out), "--scheduler", scheduler, "--no-progress"]) == 0
    return out


@pytest.mark.parametrize("cmd,options", [
    ([], ["map", "release", "capture", "plot"]),
    (["map"], ["--out", "--workers", "--scheduler", "--chunk-size", "--overwrite", "--no-progress"]),
    (["release"], ["--point"]),
    (["capture"], ["--point"]),
    (["plot"], ["--out", "--orientation"]),
])
def test_help(cmd, options, capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(cmd + ["--help"])
    assert e.value.code == 0
    text = capsys.readouterr().out
    for o in options:
        assert o in text, o


def test_console_script_and_bad_scenario(tmp_path):
    exe = console_script()
    assert exe.is_file(), "the wheel install creates the `spacearm` console script"
    r = subprocess.run([str(exe), "--help"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "map" in r.stdout
    bad = tmp_path / "bad.toml"
    text = tiny_text().replace("accel = 0.1", 'accel = "fast"')
    bad.write_text(text)
    line = 1 + text[: text.index('accel = "fast"')].count("\n")
    r = subprocess.run([str(exe), "release", str(bad)], capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert f"bad.toml:{line}:" in r.stderr and "accel" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and r.stdout == ""


@pytest.mark.parametrize("edit,key", [
    (lambda t: t.replace("[task]", "[task]\nspeeed = 2.0"), "speeed"),  # unknown key
    (lambda t: t.replace('kind = "release"', 'kind = "throw"'), "kind"),  # bad value
    (lambda t: t.replace("count = 3", "count = 0"), "count"),  # empty axis
])
def test_bad_scenario_exits_2_naming_file_line_key(edit, key, tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(edit(tiny_text()))
    with pytest.raises(spacearm.ScenarioError) as e:
        spacearm.Scenario.from_file(bad)
    for cmd in (["release", str(bad)], ["map", str(bad), "--out", str(tmp_path / "m.zarr")]):
        assert cli.main(cmd) == 2
        err = capsys.readouterr().err
        assert f"bad.toml:{e.value.line}:" in err and key in err, err
    assert not (tmp_path / "m.zarr").exists()


def test_missing_scenario_file_exits_2(tmp_path, capsys):
    assert cli.main(["release", str(tmp_path / "nope.toml")]) == 2
    assert "nope.toml" in capsys.readouterr().err


def test_map_writes_a_store_xarray_reads(map_store, scheduler, capsys):
    sc = spacearm.Scenario.from_file(TINY)
    flat = xr.open_zarr(map_store)
    assert flat.sizes["point"] == sc.n_points and bool(flat.done.all())
    ref = sc.evaluate(0, sc.n_points)
    assert np.array_equal(flat.status.values, ref["status"])
    assert np.array_equal(flat.sum_abs_tau.values, ref["sum_abs_tau"], equal_nan=True)
    assert flat.sum_abs_tau.attrs["units"] == "N·m"
    # Again: nothing left to compute; another scenario into the same store is refused.
    capsys.readouterr()
    assert cli.main(["map", str(TINY), "--out", str(map_store), "--scheduler", scheduler, "--no-progress"]) == 0
    assert "this run: 0 tasks" in capsys.readouterr().out
    assert cli.main(["map", str(CAPTURE), "--out", str(map_store), "--scheduler", scheduler]) == 2
    assert "--overwrite" in capsys.readouterr().err


def test_plot_writes_pngs(map_store, tmp_path, capsys):
    assert cli.main(["plot", str(map_store), "--out", str(tmp_path / "fig")]) == 0
    files = [Path(f) for f in capsys.readouterr().out.split()]
    sc = spacearm.Scenario.from_file(TINY)
    assert len(files) == 2 * sc.dims["mass"] + 1  # sum_abs_tau and ime_length per mass, cost vs mass
    for f in files:
        assert f.parent == tmp_path / "fig"
        data = f.read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) > 5000, f


def test_release_prints_json(capsys):
    assert cli.main(["release", str(TINY)]) == 0
    doc = json.loads(capsys.readouterr().out)
    sc = spacearm.Scenario.from_file(TINY)
    nm = sc.dims["mass"]
    assert doc["kind"] == "release" and doc["n_points"] == sc.n_points and len(doc["results"]) == nm
    per_mass = sc.n_points // nm
    centre = int(np.ravel_multi_index(tuple(n // 2 for n in list(sc.dims.values())[1:]), tuple(list(sc.dims.values())[1:])))
    assert doc["point"]["index"] == centre
    for m, r in enumerate(doc["results"]):
        assert r["mass"] == sc.coords["mass"][m] and r["flat_index"] == m * per_mass + centre
        ref = sc.evaluate_point(r["flat_index"])
        assert r["status"] == int(ref["status"]) and r["status_text"] == sc.status_legend[r["status"]]
        assert len(r["q"]) == sc.robot.nq
        got_q = np.array([np.nan if v is None else v for v in r["q"]])
        assert np.array_equal(got_q, np.asarray(ref["q"]), equal_nan=True)
    assert cli.main(["release", str(TINY), "--point", str(per_mass)]) == 2  # out of range
    assert "--point" in capsys.readouterr().err


def test_capture_refuses_a_release_scenario(capsys):
    assert cli.main(["capture", str(TINY)]) == 2
    assert "spacearm release" in capsys.readouterr().err


def test_capture_prints_json(capsys):
    assert cli.main(["capture", str(CAPTURE), "--point", "0"]) == 0
    doc = json.loads(capsys.readouterr().out)
    sc = spacearm.Scenario.from_file(CAPTURE)
    assert doc["kind"] == "capture" and doc["point"]["index"] == 0
    assert doc["point"]["coords"]["x"]["value"] == sc.coords["x"][0]
    (r,) = doc["results"]  # one target mass
    ref = sc.evaluate_point(0)
    assert r["status"] == int(ref["status"]) and r["impulse"] == float(ref["impulse"])


def test_release_map_example(tmp_path):
    script = REPO / "python" / "examples" / "release_map.py"
    r = subprocess.run([sys.executable, str(script), "--help"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "--workers" in r.stdout
    r = subprocess.run([sys.executable, str(script), "--scenario", str(TINY), "--out", str(tmp_path), "--workers", "2"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "release_map.zarr").is_dir()
    pngs = sorted(tmp_path.glob("*.png"))
    assert len(pngs) == 5 and all(p.read_bytes()[:8] == PNG_MAGIC for p in pngs)
    assert "12 points" in r.stdout


def test_plot_of_an_interrupted_map(scheduler, tmp_path, capsys):
    from distributed import Client

    from spacearm import maps

    out = tmp_path / "part.zarr"
    with Client(scheduler) as client, pytest.raises(maps.MapInterrupted):
        maps.run(str(TINY), client=client, out=out, chunk_size=4, progress=False, _stop_after_chunks=1)
    assert cli.main(["plot", str(out), "--out", str(tmp_path / "fig")]) == 0
    cap = capsys.readouterr()
    assert "incomplete (1/3 chunks)" in cap.err
    assert all(Path(f).read_bytes()[:8] == PNG_MAGIC for f in cap.out.split())
