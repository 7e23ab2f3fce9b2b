"""Issue 13 items 3 and 5: the simulation record is bounded and fallible (MemoryError, never an
abort; record_every=k gives exactly every k-th sample), and a diverging simulation says so."""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np
import pytest

import spacearm

Q0 = np.array([0.3, -0.5, 0.8, 1.1, -0.4, 0.6, 0.2])


def test_a_record_over_100_gb_raises_memory_error_quickly():
    # 1e9 steps of ~400 B: ~400 GB. In a subprocess: an abort must fail this test, not the suite.
    code = (
        "import spacearm\n"
        "r = spacearm.Robot.builtin('sat7')\n"
        "try:\n"
        "    r.simulate(1e6, 1e-3)\n"
        "except MemoryError as e:\n"
        "    print('MemoryError:', e)\n"
    )
    t0 = time.monotonic()
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    elapsed = time.monotonic() - t0
    assert out.returncode == 0, f"the process died ({out.returncode}): {out.stderr[-2000:]}"
    assert out.stdout.startswith("MemoryError:"), out.stdout + out.stderr
    msg = out.stdout
    assert "bytes" in msg and "record_every = 1" in msg and "duration = 1000000" in msg, msg
    assert elapsed < 30, f"refused only after {elapsed:.1f} s"


def test_memory_error_in_process():
    r = spacearm.Robot.builtin("sat7")
    with pytest.raises(MemoryError, match="bytes"):
        r.simulate(1e7, 1e-3)
    # Recording every 1e6-th step of the same duration needs ~4 MB: accepted (a short run here).
    tr = r.simulate(0.05, 1e-3, record_every=1_000_000)
    assert len(tr) == 2


@pytest.mark.parametrize("k", [1, 3, 10, 49, 50, 51, 1000])
def test_record_every_k_is_every_kth_sample_of_the_full_run(k):
    r = spacearm.Robot.builtin("sat7")
    tau = lambda t, q, qd: 5 * np.sin(1.3 * t + np.arange(7)) - qd  # noqa: E731
    full = r.simulate(0.05, 1e-3, q=Q0, torque=tau)
    part = r.simulate(0.05, 1e-3, q=Q0, torque=tau, record_every=k)
    steps = 50
    idx = [i for i in range(steps + 1) if i % k == 0 or i == steps]
    assert len(full) == steps + 1
    assert len(part) == len(idx)
    for name in ("time", "q", "qd", "base_position", "base_orientation", "base_twist", "linear_momentum", "angular_momentum", "attached"):
        np.testing.assert_array_equal(getattr(part, name), getattr(full, name)[idx], err_msg=name)


def test_a_diverging_simulation_says_it_diverged():
    r = spacearm.Robot.builtin("sat7")
    with pytest.raises(spacearm.NonFiniteError, match="diverged at t = ") as e:
        r.simulate(100.0, 1e-2, q=Q0, qd=np.full(7, 0.1), torque=lambda t, q, qd: 50.0 * qd)
    assert "massless" not in str(e.value)
