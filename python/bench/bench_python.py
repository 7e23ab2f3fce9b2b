"""Per-call cost of spacearm from Python, side by side with Pinocchio's Python bindings.

    python python/bench/bench_python.py [--quick] [--json out.json]

Robots: the sat7 satellite (examples/models/sat7.urdf, floating base, 7 joints, frame "hand")
and the Panda arm (example-robot-data, fixed base, 9 joints, frame "panda_hand") when
example-robot-data is installed. For each computation both sides do the same work from the same
Python inputs and return numpy arrays:

  mass_matrix   robot.mass_matrix(q)                 pin.crba (upper triangle only)
  jacobian      robot.jacobian(q, frame)             pin.computeFrameJacobian(..., LOCAL_WORLD_ALIGNED)
  free_flying   robot.free_flying(q, frame)          crba + frame Jacobian + ccrba in Pinocchio, then
                  + reading J_star, H_star, K          J*, H*, K in numpy (docs/theory.md §4.3-4.4)
  ime           robot.ime(q, frame, payload, axes)   the same terms as free_flying, then W·S, Λ*, Q*
                                                       and the SVD of L⁻¹Q* in numpy (docs/theory.md §4.5)

On a floating base `robot.ime` is itself the free-flying computation plus the IME in one call
(J*, H*, K by CRBA, then W·S, Λ*, Q* and the SVD; docs/theory.md §4.3-4.5): the "free_flying + ime, one
call" row is that call alone (the issue's < 5 µs target); "free_flying, then ime" is two calls.
Pinocchio has no IME, so its column is Pinocchio + numpy. Times are the median of repeated
timeit runs, in µs per call; batch calls are timed once per repeat over 100 000 postures.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import statistics
import sys
import time
import timeit
from pathlib import Path

import numpy as np

import spacearm

REPO = Path(__file__).resolve().parents[2]
SAT7 = REPO / "examples" / "models" / "sat7.urdf"


def per_call_us(fn, number, repeat):
    fn()  # warm up
    times = timeit.repeat(fn, number=number, repeat=repeat)
    return statistics.median(times) / number * 1e6


def erd_panda():
    sys.path.insert(0, str(REPO / "python" / "tests"))
    try:
        from conftest import erd_robots_dir  # type: ignore

        d = erd_robots_dir()
    finally:
        sys.path.pop(0)
    return None if d is None else d / "panda_description" / "urdf" / "panda.urdf"


def skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer repetitions (a smoke run)")
    ap.add_argument("--json", type=Path, help="also write the numbers as JSON")
    ap.add_argument("--batch", type=int, default=100_000, help="postures in the batch calls")
    args = ap.parse_args()
    number, repeat = (200, 3) if args.quick else (5000, 7)
    try:
        import pinocchio as pin
    except ImportError:
        pin = None
        print("pinocchio not installed: spacearm columns only (pip install pin)")

    rows = []

    def row(robot_name, what, ours, theirs, note=""):
        rows.append(dict(robot=robot_name, what=what, spacearm_us=ours, pinocchio_us=theirs, note=note))
        ratio = f"{theirs / ours:5.2f}x" if theirs else "   - "
        t = f"{theirs:9.2f}" if theirs else "        -"
        print(f"{robot_name:8s} {what:26s} {ours:9.2f} {t}   {ratio}  {note}", flush=True)

    print(f"{'robot':8s} {'per call':26s} {'spacearm':>9s} {'pinocchio':>9s}  pin/ours  (µs)")
    rng = np.random.default_rng(0)

    # --- sat7, floating base -------------------------------------------------------------------
    r = spacearm.Robot.from_urdf(SAT7, base="floating")
    q = rng.uniform(-1.0, 1.0, r.nq)
    frame = "hand"
    payload = spacearm.Payload(100.0, com=[0, 0, 0.25], inertia=[10.4, 10.4, 10.4])
    axes = ["vx", "vy", "vz"]
    if pin is not None:
        m = pin.buildModelFromUrdf(str(SAT7), pin.JointModelFreeFlyer())
        d = m.createData()
        qp = np.concatenate([[0, 0, 0, 0, 0, 0, 1], q])
        fid = m.getFrameId(frame, pin.BODY)
        lim = r.effort_limits

        def world_inertia(rot):
            # The hand-frame payload world-aligned at the hand point: c = R c_h, I_c = R I_h Rᵀ
            # (docs/theory.md §4.3), as robot.ime builds it at each posture.
            c = rot @ payload.com
            cx = skew(c)
            w = np.zeros((6, 6))
            w[:3, :3] = payload.mass * np.eye(3)
            w[:3, 3:] = -payload.mass * cx
            w[3:, :3] = payload.mass * cx
            w[3:, 3:] = rot @ payload.inertia @ rot.T - payload.mass * cx @ cx
            return w
        zero_v = np.zeros(m.nv)

        def pin_free_flying():
            h = pin.crba(m, d, qp)
            h = np.triu(h) + np.triu(h, 1).T
            j = pin.computeFrameJacobian(m, d, qp, fid, pin.LOCAL_WORLD_ALIGNED)
            x = np.linalg.solve(h[:6, :6], h[:6, 6:])
            j_star = j[:, 6:] - j[:, :6] @ x
            h_star = h[6:, 6:] - h[:6, 6:].T @ x
            pin.ccrba(m, d, qp, zero_v)
            r_h_inv = np.eye(6)
            r_h_inv[:3, 3:] = skew(d.oMf[fid].translation - d.com[0])
            k = r_h_inv.T @ d.Ig.matrix() @ r_h_inv
            return j_star, h_star, k, d.oMf[fid].rotation

        def pin_ime():
            j_star, h_star, k, rot = pin_free_flying()
            w = world_inertia(rot)
            ws = w - w @ np.linalg.solve(k + w, w)
            t = [0, 1, 2]
            # M_p on the force axes: Schur complement of W·S (no moment on the payload).
            mp = ws[:3, :3] - ws[:3, 3:] @ np.linalg.solve(ws[3:, 3:], ws[3:, :3])
            js = j_star[t]
            lam = np.linalg.inv(js @ np.linalg.solve(h_star, js.T))
            q_star = js.T @ (np.eye(3) + lam @ np.linalg.inv(mp))
            _, s, vt = np.linalg.svd(q_star / lim[:, None], full_matrices=False)
            return 1.0 / s, vt
    else:
        m = None

    def ours_ff():
        ff = r.free_flying(q, frame)
        return ff.J_star, ff.H_star, ff.K

    def ours_ime():
        e = r.ime(q, frame, payload, axes=axes)
        return e.radii, e.axes

    def ours_ff_ime():
        r.free_flying(q, frame)
        return r.ime(q, frame, payload, axes=axes)

    row("sat7", "mass_matrix", per_call_us(lambda: r.mass_matrix(q), number, repeat), pin and per_call_us(lambda: pin.crba(m, d, qp), number, repeat))
    row(
        "sat7",
        "jacobian",
        per_call_us(lambda: r.jacobian(q, frame), number, repeat),
        pin and per_call_us(lambda: pin.computeFrameJacobian(m, d, qp, fid, pin.LOCAL_WORLD_ALIGNED), number, repeat),
    )
    row("sat7", "free_flying (J*, H*, K)", per_call_us(ours_ff, number, repeat), pin and per_call_us(pin_free_flying, number, repeat), "pin: + numpy")
    row("sat7", "ime (3-D, 100 kg)", per_call_us(ours_ime, number, repeat), pin and per_call_us(pin_ime, number, repeat), "pin: + numpy")
    row("sat7", "free_flying+ime, one call", per_call_us(lambda: r.ime(q, frame, payload, axes=axes), number, repeat), None, "robot.ime (3-D, 100 kg); target < 5 µs")
    row("sat7", "free_flying, then ime", per_call_us(ours_ff_ime, number, repeat), None, "two calls")
    # The single-posture calls alone (no attribute read): what the binding adds to the kernels.
    row("sat7", "ime (6-D, call only)", per_call_us(lambda: r.ime(q, frame, payload), number, repeat), None)
    row("sat7", "dme (3-D, call only)", per_call_us(lambda: r.dme(q, frame, axes=axes), number, repeat), None)
    row("sat7", "mfe (3-D, call only)", per_call_us(lambda: r.mfe(q, frame, axes=axes), number, repeat), None)
    # The same calls cycling through 1000 seeded random postures (uniform in [−π, π]): what a
    # user sweeping postures sees (the one-posture rows above can sit on a cheap posture).
    postures = list(np.random.default_rng(7).uniform(-np.pi, np.pi, size=(1000, r.nq)))

    def over_postures(call):
        def loop():
            for qi in postures:
                call(qi)

        return per_call_us(loop, max(1, number // len(postures)), repeat) / len(postures)

    row("sat7", "ime (6-D, random postures)", over_postures(lambda qi: r.ime(qi, frame, payload)), None, "1000 postures; target ≤ 4 µs")
    row("sat7", "ime (3-D, random postures)", over_postures(lambda qi: r.ime(qi, frame, payload, axes=axes)), None, "1000 postures")
    ff_only = per_call_us(lambda: r.free_flying(q, frame), number, repeat)
    row("sat7", "free_flying (call only)", ff_only, None)

    # --- Panda, fixed base ---------------------------------------------------------------------
    panda = erd_panda()
    if panda is not None and panda.exists():
        # The fingers' <mimic> coupling is refused by spacearm's strict URDF reader (docs/robustness.md);
        # both libraries read the file without it (the second finger an independent joint).
        xml = re.sub(r"<mimic\b[^>]*/>", "", panda.read_text())
        rp = spacearm.Robot.from_urdf_string(xml, base="fixed")
        qa = rng.uniform(-0.5, 0.5, rp.nq)
        if pin is not None:
            mp_ = pin.buildModelFromXML(xml)
            dp = mp_.createData()
            qpp = np.zeros(mp_.nq)
            for jn, x in zip(rp.joint_names, qa):
                qpp[mp_.joints[mp_.getJointId(jn)].idx_q] = x
            fidp = mp_.getFrameId("panda_hand", pin.BODY)
        row("panda", "mass_matrix", per_call_us(lambda: rp.mass_matrix(qa), number, repeat), pin and per_call_us(lambda: pin.crba(mp_, dp, qpp), number, repeat))
        row(
            "panda",
            "jacobian",
            per_call_us(lambda: rp.jacobian(qa, "panda_hand"), number, repeat),
            pin and per_call_us(lambda: pin.computeFrameJacobian(mp_, dp, qpp, fidp, pin.LOCAL_WORLD_ALIGNED), number, repeat),
        )
        row("panda", "ime (3-D, 2 kg, gravity)", per_call_us(lambda: rp.ime(qa, "panda_hand", 2.0, torque_limits=100.0, axes=axes), number, repeat), None)

    # --- batches ---------------------------------------------------------------------------------
    k = args.batch
    qs = np.random.default_rng(1).uniform(-2.5, 2.5, size=(k, r.nq))
    brep = 1 if args.quick else 3
    print(f"\nbatch calls over {k} postures of sat7 (one call each, {os.cpu_count()} cores), s (median of {brep}):")
    batches = {}
    for name, fn in [
        ("ime_batch (3-D, 100 kg, with length)", lambda: r.ime_batch(qs, frame, payload, axes=axes, direction=[1, 0, 0], on_error="nan")),
        ("ime_batch (6-D)", lambda: r.ime_batch(qs, frame, payload, on_error="nan")),
        ("free_flying_batch", lambda: r.free_flying_batch(qs, frame)),
        ("mass_matrix_batch", lambda: r.mass_matrix_batch(qs)),
    ]:
        ts = []
        for _ in range(brep):
            t0 = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t0)
        batches[name] = statistics.median(ts)
        print(f"  {name:38s} {batches[name]:7.3f} s  ({batches[name] / k * 1e6:6.2f} µs/posture){'   target < 0.5 s' if name.startswith('ime_batch (3') else ''}")
    if pin is not None:
        n_loop = min(k, 20000)
        t0 = time.perf_counter()
        for qq in qs[:n_loop]:
            pin.crba(m, d, np.concatenate([[0, 0, 0, 0, 0, 0, 1], qq]))
        t = (time.perf_counter() - t0) / n_loop
        print(f"  {'(pinocchio crba, Python loop)':38s} {t * k:7.3f} s  ({t * 1e6:6.2f} µs/posture, extrapolated from {n_loop})")
        batches["pinocchio crba python loop (extrapolated)"] = t * k

    info = dict(
        python=platform.python_version(),
        numpy=np.__version__,
        pinocchio=getattr(pin, "__version__", None),
        spacearm=spacearm.__version__,
        cpus=os.cpu_count(),
        machine=platform.machine(),
        number=number,
        repeat=repeat,
    )
    print("\n" + ", ".join(f"{a}={b}" for a, b in info.items()))
    if args.json:
        args.json.write_text(json.dumps(dict(info=info, per_call=rows, batch_s=batches), indent=1))


if __name__ == "__main__":
    main()
