"""Releasing a small satellite (docs/theory.md §4.6, paper Figs. 10-13) from Python.

    python python/examples/release.py [--out DIR] [--json]

The sat7 robot (a 1000 kg cube satellite with a 7-DOF arm of 10 kg links, floating base) holds a
payload at its hand and pushes it from rest along world +x with 0.1 m/s². Two postures with the
same hand pose: A folds the links near the base, B the links near the payload.

- Fig. 12: the free-flying IME (six axes, 100 kg payload) of A and B, drawn as its x-z force
  section (zero moment, f_y = 0), next to the two arm postures.
- Fig. 13: for payloads of 10 to 1000 kg, the torques τ = Q* F_h (F_h = W V̇_h, Eq. 35) and the
  torque-to-force efficiency ‖f_h‖ / Σ|τᵢ| of A and B; the paper finds A better at every mass.
- The release itself: a free-floating simulation that applies that τ for 1 s, releases the
  payload, and records its velocity.

Writes fig12_ime.png, fig13_efficiency.png and release_simulation.png under --out
(default target/figures/release_py).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import spacearm

REPO = Path(__file__).resolve().parents[2]
# The postures of spacearm::studies::release (rad, joints 1-7).
POSTURES = {
    "A": np.array([0.0, -2.3, 0.0, 2.3, 0.0, 0.0, 0.0]),
    "B": np.array([0.0, 0.0, 0.0, -2.3, 0.0, 2.3, 0.0]),
}
ACCEL = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0])  # V̇_h, m/s² along world +x
EDGE = 0.5  # the payload is a uniform cube of this edge, held at the centre of one face
FIG12_MASS = 100.0


def payload_in_hand(mass: float) -> spacearm.Payload:
    """A uniform cube of edge EDGE, CoM EDGE/2 along the hand frame's z axis (hand-frame values)."""
    return spacearm.Payload(mass, com=[0.0, 0.0, 0.5 * EDGE], inertia=np.full(3, mass * EDGE**2 / 6.0))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=REPO / "target" / "figures" / "release_py")
    ap.add_argument("--json", action="store_true", help="print the numbers as one JSON object")
    ap.add_argument("--urdf", type=Path, default=REPO / "examples" / "models" / "sat7.urdf")
    args = ap.parse_args()

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from spacearm import plot

    robot = spacearm.Robot.from_urdf(args.urdf, base="floating")
    frame = "hand"
    masses = np.geomspace(10.0, 1000.0, 41)
    out = {"frame": frame, "total_mass": robot.total_mass, "masses": masses.tolist(), "postures": {}}

    per_posture = {}
    for name, q in POSTURES.items():
        hand = robot.frame_placement(q, frame)
        rot = hand[:3, :3]
        ff = robot.free_flying(q, frame)
        # Fig. 12: the 6-D IME with the 100 kg payload (hand frame: ime turns it with the hand),
        # its x-z force section.
        ime = robot.ime(q, frame, payload_in_hand(FIG12_MASS))
        xz = ime.section(["vx", "vz"])
        # Fig. 13: τ = Q* W V̇_h for each mass.
        taus, eff, ratio = [], [], []
        for m in masses:
            payload = payload_in_hand(m)
            w = payload.spatial_inertia(rot)  # world-aligned at the hand point (docs/theory.md §4.3)
            f_h = w @ ACCEL  # Eq. 29
            tau = ff.q_star(payload) @ f_h  # Eq. 35
            taus.append(tau)
            eff.append(np.linalg.norm(f_h[:3]) / np.abs(tau).sum())
            ratio.append(np.max(np.abs(tau) / robot.effort_limits))
        chain = np.array([robot.frame_placement(q, f)[:3, 3] for f in robot.frame_names])
        per_posture[name] = dict(q=q, hand=hand[:3, 3], ime=ime, xz=xz, tau=np.array(taus), efficiency=np.array(eff), ratio=np.array(ratio), chain=chain)
        out["postures"][name] = {
            "q": q.tolist(),
            "hand": hand[:3, 3].tolist(),
            "ime_semi_axes": ime.radii.tolist(),
            "ime_along_x": ime.length_along([1, 0, 0, 0, 0, 0]),
            "ime_xz_semi_axes": xz.radii.tolist(),
            "index": ime.index,
            "efficiency": per_posture[name]["efficiency"].tolist(),
            "sum_abs_tau": np.abs(per_posture[name]["tau"]).sum(axis=1).tolist(),
            "max_torque_ratio": per_posture[name]["ratio"].tolist(),
        }

    # The release: hold τ for 1 s with the 100 kg payload, release, fly on for 1 s.
    sims = {}
    for name, p in per_posture.items():
        ff = robot.free_flying(p["q"], frame)
        payload = payload_in_hand(FIG12_MASS)  # the simulator, too, takes it in the hand frame
        tau = ff.q_star(payload) @ (payload.spatial_inertia(ff.hand_rotation) @ ACCEL)
        tr = robot.simulate(2.0, 1e-3, q=p["q"], torque=tau, payload=payload, frame=frame, release_time=1.0, record_every=10)
        sims[name] = tr
        v_release = tr.payload_twist[~tr.attached][0, :3]
        out["postures"][name]["release_velocity"] = v_release.tolist()
        out["postures"][name]["momentum_drift"] = float(np.abs(tr.linear_momentum - tr.linear_momentum[0]).max())

    if args.json:
        print(json.dumps(out, indent=1))
    else:
        print(f"sat7 release study: robot {robot.total_mass:.0f} kg, frame '{frame}', V̇_h = 0.1 m/s² along +x")
        for name, p in per_posture.items():
            print(f"\nposture {name}: q = {np.round(p['q'], 3).tolist()} rad, hand at {np.round(p['hand'], 3).tolist()} m")
            print(f"  IME (6-D, {FIG12_MASS:.0f} kg): semi-axes {np.round(p['ime'].radii, 2).tolist()}, index w = {p['ime'].index:.4g}")
            print(f"  pure force along +x: {p['ime'].length_along([1, 0, 0, 0, 0, 0]):.2f} N; x-z section semi-axes {np.round(p['xz'].radii, 2).tolist()} N")
            print(f"  released at {np.round(out['postures'][name]['release_velocity'], 4).tolist()} m/s after 1 s (momentum drift {out['postures'][name]['momentum_drift']:.1e} N·s)")
        print("\n  mass kg   Σ|τ| A    Σ|τ| B    eff A     eff B   (N per N·m)")
        for i in range(0, len(masses), 5):
            a, b = per_posture["A"], per_posture["B"]
            print(f"  {masses[i]:7.1f} {np.abs(a['tau'][i]).sum():8.3f}  {np.abs(b['tau'][i]).sum():8.3f}  {a['efficiency'][i]:7.4f}  {b['efficiency'][i]:7.4f}")
        better = np.all(per_posture["A"]["efficiency"] > per_posture["B"]["efficiency"])
        print(f"\n  A more efficient than B at every mass: {'yes' if better else 'no'}")

    args.out.mkdir(parents=True, exist_ok=True)
    colors = {"A": "tab:blue", "B": "tab:orange"}
    # Fig. 12
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.8))
    for name, p in per_posture.items():
        plot.ellipsoid(ax1, p["xz"], label=f"posture {name}", color=colors[name], principal_axes=True)
        ax2.plot(p["chain"][:, 0], p["chain"][:, 2], "o-", color=colors[name], label=f"posture {name}")
    ax1.set_title(f"Fig. 12: free-flying IME, {FIG12_MASS:.0f} kg payload (x-z forces, zero moment)")
    ax1.legend()
    ax1.grid(True, alpha=0.3)
    ax2.add_patch(plt.Rectangle((-1, -1), 2, 2, color="0.85", zorder=0))
    ax2.set_aspect("equal")
    ax2.set_xlabel("x [m]")
    ax2.set_ylabel("z [m]")
    ax2.set_title("the two postures (base: 2 m cube)")
    ax2.legend()
    fig.tight_layout()
    fig.savefig(args.out / "fig12_ime.png", dpi=120)
    plt.close(fig)
    # Fig. 13
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    plot.curves(ax1, masses, {f"posture {n}": p["efficiency"] for n, p in per_posture.items()}, xlabel="payload mass [kg]", ylabel="‖f_h‖ / Σ|τᵢ|  [N / N·m]")
    plot.curves(ax2, masses, {f"posture {n}": np.abs(p["tau"]).sum(axis=1) for n, p in per_posture.items()}, xlabel="payload mass [kg]", ylabel="Σ|τᵢ| [N·m]")
    for ax in (ax1, ax2):
        ax.set_xscale("log")
    ax1.set_title("Fig. 13: torque-to-force efficiency")
    ax2.set_title("joint torque needed for 0.1 m/s²")
    fig.tight_layout()
    fig.savefig(args.out / "fig13_efficiency.png", dpi=120)
    plt.close(fig)
    # The release
    fig, ax = plt.subplots(figsize=(6, 4))
    for name, tr in sims.items():
        held, released = tr.attached, ~tr.attached
        # While held, the payload moves with the hand point: J(q) ν at each recorded state.
        hand_vx = []
        for i in np.flatnonzero(held):
            robot.set_base_pose(tr.base_position[i], tr.base_orientation[i])
            hand_vx.append((robot.jacobian(tr.q[i], frame) @ np.r_[tr.base_twist[i], tr.qd[i]])[0])
        robot.set_base_pose([0.0, 0.0, 0.0])
        ax.plot(tr.time[held], hand_vx, color=colors[name], label=f"posture {name}: hand (payload held)")
        ax.plot(tr.time[released], tr.payload_twist[released, 0], color=colors[name], linestyle="-.", label=f"posture {name}: payload, free")
    ax.axvline(1.0, color="k", linestyle=":", label="release")
    ax.plot([0, 1], [0, 0.1], color="0.5", linestyle="--", label="commanded 0.1 m/s²")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("payload velocity along x [m/s]")
    ax.set_title("release after 1 s of τ = Q* W V̇_h (100 kg)")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.out / "release_simulation.png", dpi=120)
    plt.close(fig)
    if not args.json:
        print(f"\nfigures: {', '.join(str(args.out / f) for f in ('fig12_ime.png', 'fig13_efficiency.png', 'release_simulation.png'))}")


if __name__ == "__main__":
    main()
