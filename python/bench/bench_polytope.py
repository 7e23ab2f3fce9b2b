"""Per-call cost of the exact capability polytopes from Python (docs/theory.md §7), side by side
with pycapacity in the same run.

    python python/bench/bench_polytope.py [--quick] [--json out.json]

Each row cycles through 200 seeded random postures within the joint limits (not one posture):

  force 3-D      robot.mfe_polytope(q, frame, τ, axes=[vx, vy, vz])   pycapacity.robot.force_polytope(J, τ, −τ)
  accel 3-D      robot.dme_polytope(q, frame, τ, axes=[vx, vy, vz])   pycapacity.robot.acceleration_polytope(J, M, τ, −τ)
  ime zonotope   sat7 free-flying robot.ime_polytope(q, "hand", payload)  (6-D, torque_optimal; no peer)
  ime section    the same, variant="paper": the 6-D box section       (no peer)

on the Panda, UR5 and Kinova of example-robot-data (zero gravity) and sat7. spacearm's call
starts from q (kinematics, dynamics and the polytope with its vertices and half-spaces);
pycapacity's is given J (and M) computed beforehand, outside its timing: the comparison favours
pycapacity. Times are medians of repeated timeit runs, µs per call.
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import sys
import timeit
from pathlib import Path

import numpy as np

import spacearm

REPO = Path(__file__).resolve().parents[2]
SAT7 = REPO / "examples" / "models" / "sat7.urdf"
ARMS = {"panda": "panda_link8", "ur5": "ee_link", "kinova": "j2s6s200_end_effector"}


def per_call_us(calls, repeat):
    """Median over `repeat` runs of one pass through `calls` (closures), µs per call."""

    def run():
        for c in calls:
            c()

    run()  # warm up
    times = timeit.repeat(run, number=1, repeat=repeat)
    return statistics.median(times) / len(calls) * 1e6


def arm(name):
    sys.path.insert(0, str(REPO / "python" / "tests"))
    try:
        from conftest import ERD_URDFS, erd_robots_dir  # type: ignore

        d = erd_robots_dir()
    finally:
        sys.path.pop(0)
    if d is None:
        return None
    xml = re.sub(r"<mimic\b[^>]*/>", "", (d / ERD_URDFS[name]).read_text())
    r = spacearm.Robot.from_urdf_string(xml, base="fixed")
    r.gravity = [0.0, 0.0, 0.0]
    return r


def postures(robot, count, rng):
    lo, hi = np.asarray(robot.lower_limits), np.asarray(robot.upper_limits)
    lo = np.where(np.isfinite(lo), lo, -np.pi)
    hi = np.where(np.isfinite(hi), hi, np.pi)
    return [rng.uniform(lo, hi) for _ in range(count)]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer repetitions (a smoke run)")
    ap.add_argument("--json", type=Path, help="also write the numbers as JSON")
    args = ap.parse_args()
    count, repeat = (40, 3) if args.quick else (200, 7)
    try:
        import pycapacity.robot as pyc
    except ImportError:
        pyc = None
        print("pycapacity not installed: spacearm columns only (pip install pycapacity)")
    rng = np.random.default_rng(0)
    rows = []

    def row(robot, what, ours, theirs):
        rows.append(dict(robot=robot, what=what, spacearm_us=ours, pycapacity_us=theirs))
        ratio = f"{theirs / ours:7.1f}x" if theirs else "      -"
        t = f"{theirs:10.1f}" if theirs else "         -"
        print(f"{robot:8s} {what:22s} {ours:9.1f} {t}  {ratio}", flush=True)

    print(f"{'robot':8s} {'per call':22s} {'spacearm':>9s} {'pycapacity':>10s}  pyc/ours  (µs)")
    axes3 = ["vx", "vy", "vz"]
    for name, frame in ARMS.items():
        r = arm(name)
        if r is None:
            print(f"{name}: example-robot-data not installed, skipped")
            continue
        qs = postures(r, count, rng)
        tau = np.full(r.nq, 50.0)
        ours = per_call_us([lambda q=q: r.mfe_polytope(q, frame, torque_limits=tau, axes=axes3) for q in qs], repeat)
        theirs = None
        if pyc is not None:
            js = [r.jacobian(q, frame)[:3] for q in qs]
            theirs = per_call_us([lambda j=j: pyc.force_polytope(j, tau, -tau) for j in js], repeat)
        row(name, "force polytope 3-D", ours, theirs)
        ours = per_call_us([lambda q=q: r.dme_polytope(q, frame, torque_limits=tau, axes=axes3) for q in qs], repeat)
        theirs = None
        if pyc is not None:
            jm = [(r.jacobian(q, frame)[:3], r.mass_matrix(q)) for q in qs]
            theirs = per_call_us([lambda j=j, m=m: pyc.acceleration_polytope(j, m, tau, -tau) for j, m in jm], repeat)
        row(name, "accel polytope 3-D", ours, theirs)
    sat = spacearm.Robot.from_urdf(SAT7, base="floating")
    qs = postures(sat, count, rng)
    payload = spacearm.Payload(100.0, com=[0, 0, 0.25], inertia=[4.17, 4.17, 4.17])
    for variant, what in (("torque_optimal", "ime zonotope 6-D"), ("paper", "ime box section 6-D")):
        ours = per_call_us([lambda q=q: sat.ime_polytope(q, "hand", payload, variant=variant) for q in qs], repeat)
        row("sat7", what, ours, None)
    ours = per_call_us([lambda q=q: sat.ime_polytope(q, "hand", payload, axes=axes3, variant="paper") for q in qs], repeat)
    row("sat7", "ime box section 3-D", ours, None)
    ours = per_call_us([lambda q=q: sat.ime(q, "hand", payload) for q in qs], repeat)
    row("sat7", "ime ellipsoid 6-D", ours, None)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
