"""The Python bench scripts run end to end (`--quick`), so a change elsewhere cannot leave them
broken: `python/bench/bench_python.py` stopped at the Panda once the strict URDF reader refused
its fingers' `<mimic>` (docs/robustness.md), unnoticed because nothing ran it."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

from conftest import erd_robots_dir

BENCH = Path(__file__).resolve().parents[1] / "bench"


def run(script: str, tmp_path: Path) -> dict | list:
    out = tmp_path / f"{script}.json"
    proc = subprocess.run([sys.executable, str(BENCH / script), "--quick", "--json", str(out)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return json.loads(out.read_text())


def positive(x) -> bool:
    return isinstance(x, float) and math.isfinite(x) and x > 0


def test_bench_python_times_every_row(tmp_path):
    d = run("bench_python.py", tmp_path)
    rows = {(r["robot"], r["what"]): r for r in d["per_call"]}
    for what in ("mass_matrix", "jacobian", "free_flying (J*, H*, K)", "ime (6-D, call only)", "ime (6-D, random postures)", "ime (3-D, random postures)"):
        assert positive(rows[("sat7", what)]["spacearm_us"]), (what, rows.get(("sat7", what)))
    if erd_robots_dir() is not None:
        assert positive(rows[("panda", "mass_matrix")]["spacearm_us"]), sorted(rows)
        assert positive(rows[("panda", "ime (3-D, 2 kg, gravity)")]["spacearm_us"]), sorted(rows)
    assert d["batch_s"] and all(positive(t) for t in d["batch_s"].values()), d["batch_s"]


def test_bench_polytope_times_every_row(tmp_path):
    rows = run("bench_polytope.py", tmp_path)
    got = {(r["robot"], r["what"]) for r in rows}
    assert ("sat7", "ime zonotope 6-D") in got, got
    for r in rows:
        assert positive(r["spacearm_us"]), r
    if erd_robots_dir() is not None:
        assert {("panda", "force polytope 3-D"), ("ur5", "accel polytope 3-D"), ("kinova", "force polytope 3-D")} <= got, got
