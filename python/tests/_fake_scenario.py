"""A pure-Python stand-in for ``spacearm.Scenario`` (the contract of the Rust class), for the
map tests that need control over the cost of a point (``delay_s``: slow tasks for the
worker-kill test).

A grid "release" study of sat7 (examples/models/sat7.urdf, floating base): at each point the
posture is a cheap deterministic function of the grid pose, the torque is ``τ = Q* W V̇_h``
for a 0.1 m/s² push along world +x, and points farther than ``reach_m`` from the base are
"unreachable" (status 2, every float NaN), so the maps have failed points too.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

import spacearm

SAT7 = Path(__file__).resolve().parents[2] / "examples" / "models" / "sat7.urdf"

ACCEL = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0])


class FakeScenario:
    def __init__(self, masses=(10.0, 100.0), xs=(0.5, 1.0, 1.5), ys=(-0.5, 0.5), zs=(0.8,),
                 orientations=((0.0, 0.0, 0.0, 1.0),), reach_m=1.6, delay_s=0.0):
        self._params = dict(masses=tuple(map(float, masses)), xs=tuple(map(float, xs)),
                            ys=tuple(map(float, ys)), zs=tuple(map(float, zs)),
                            orientations=tuple(tuple(map(float, o)) for o in orientations),
                            reach_m=float(reach_m), delay_s=float(delay_s))
        self._build(SAT7.read_text())

    def _build(self, urdf: str) -> None:
        p = self._params
        self.robot = spacearm.Robot.from_urdf_string(urdf, base="floating")
        self._urdf = urdf
        self.path = None
        self.kind = "release"
        self.frame = "hand"
        self.coords = {
            "mass": np.array(p["masses"]),
            "x": np.array(p["xs"]),
            "y": np.array(p["ys"]),
            "z": np.array(p["zs"]),
            "orientation": np.array(p["orientations"]).reshape(-1, 4),
        }
        self.dims = {k: len(v) for k, v in self.coords.items()}
        self.n_points = int(np.prod(list(self.dims.values())))
        nq = self.robot.nq
        self.outputs = [
            ("status", (), "1", "0 optimal, 2 unreachable (status_legend)"),
            ("q", (nq,), "rad", "joint angles"),
            ("tau", (nq,), "N·m", "joint torques"),
            ("sum_abs_tau", (), "N·m", "Σ|τᵢ|"),
            ("cost", (), "N·m", "the objective"),
            ("ime_length", (), "N", "IME length along +x"),
            ("hand_wrench", (6,), "N, N·m", "F_h = W V̇_h"),
        ]
        self.status_legend = {0: "optimal", 1: "infeasible", 2: "unreachable"}

    # pickling carries the model, not a file path (as the real class)
    def __getstate__(self):
        return {"params": self._params, "urdf": self._urdf}

    def __setstate__(self, state):
        self._params = state["params"]
        self._build(state["urdf"])

    def to_toml(self) -> str:
        return "".join(f"{k} = {v!r}\n" for k, v in sorted(self._params.items()))

    def _point(self, i: int):
        idx = np.unravel_index(i, tuple(self.dims.values()))
        m, x, y, z = (self.coords[k][j] for k, j in zip(("mass", "x", "y", "z"), idx[:4]))
        o = self.coords["orientation"][idx[4]]
        return m, np.array([x, y, z]), o

    def evaluate_point(self, i: int) -> dict:
        if not 0 <= i < self.n_points:
            raise IndexError(f"point {i} out of range 0..{self.n_points}")
        out = self.evaluate(i, i + 1)
        return {k: (v[0].item() if v[0].ndim == 0 else v[0]) for k, v in out.items()}

    def evaluate(self, start: int, stop: int) -> dict:
        if not 0 <= start <= stop <= self.n_points:
            raise IndexError(f"range {start}..{stop} out of 0..{self.n_points}")
        n, nq = stop - start, self.robot.nq
        res = {
            "status": np.zeros(n, np.int32),
            "q": np.full((n, nq), np.nan),
            "tau": np.full((n, nq), np.nan),
            "sum_abs_tau": np.full(n, np.nan),
            "cost": np.full(n, np.nan),
            "ime_length": np.full(n, np.nan),
            "hand_wrench": np.full((n, 6), np.nan),
        }
        for r, i in enumerate(range(start, stop)):
            if self._params["delay_s"]:
                time.sleep(self._params["delay_s"])
            m, p, o = self._point(i)
            if np.linalg.norm(p) > self._params["reach_m"]:
                res["status"][r] = 2
                continue
            q = 0.4 * np.sin(np.arange(1, nq + 1) * (p.sum() + o[3]))
            payload = spacearm.Payload(m)
            ff = self.robot.free_flying(q, self.frame)
            w = payload.spatial_inertia(ff.hand_rotation)
            f_h = w @ ACCEL
            tau = ff.q_star(payload) @ f_h
            res["q"][r] = q
            res["tau"][r] = tau
            res["sum_abs_tau"][r] = np.abs(tau).sum()
            res["cost"][r] = np.abs(tau).sum()
            res["ime_length"][r] = self.robot.ime(q, self.frame, payload, axes=["vx", "vy", "vz"]).length_along([1, 0, 0])
            res["hand_wrench"][r] = f_h
        return res
