"""The Python examples run end to end and show what the paper shows."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_release_example(tmp_path):
    pytest.importorskip("matplotlib")
    out = subprocess.run([sys.executable, str(EXAMPLES / "release.py"), "--out", str(tmp_path), "--json"], check=True, capture_output=True, text=True, timeout=300)
    data = json.loads(out.stdout)
    a, b = data["postures"]["A"], data["postures"]["B"]
    assert a["hand"] == pytest.approx(b["hand"], abs=1e-9)  # same hand pose, folded differently
    assert all(ea > eb for ea, eb in zip(a["efficiency"], b["efficiency"]))  # Fig. 13: A better
    for p in (a, b):
        assert p["release_velocity"][0] == pytest.approx(0.1, rel=0.02)  # 1 s at 0.1 m/s²
        assert p["momentum_drift"] < 1e-9
    for f in ("fig12_ime.png", "fig13_efficiency.png", "release_simulation.png"):
        assert (tmp_path / f).stat().st_size > 10_000
