"""Shared fixtures: the robots under test (example-robot-data URDFs, the project's own models),
Pinocchio twins of them with the joint-order maps, and a recorder of the agreement measured."""

from __future__ import annotations

import importlib.metadata
import json
import os
import re
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

import spacearm

REPO = Path(__file__).resolve().parents[2]
SAT7 = REPO / "examples" / "models" / "sat7.urdf"
TWO_ARM = REPO / "crates" / "spacearm-model" / "tests" / "data" / "two_arm.urdf"
BROKEN = REPO / "crates" / "spacearm-model" / "tests" / "data" / "broken"

# Relative paths under example-robot-data's robots/ folder.
ERD_URDFS = {
    "panda": "panda_description/urdf/panda.urdf",
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "kinova": "kinova_description/robots/kinova.urdf",
    "baxter": "baxter_description/urdf/baxter.urdf",
}

# scripts/test-python.sh sets this: there, a missing Pinocchio is a failure, not a skip.
REQUIRE_PINOCCHIO = os.environ.get("SPACEARM_REQUIRE_PINOCCHIO") == "1"


def erd_robots_dir() -> Path | None:
    """example-robot-data's robots/ folder (cmeel.prefix/share/example-robot-data/robots in
    site-packages), found through the installed distribution or, failing that, sys.path."""
    candidates = []
    for dist in ("example-robot-data", "pin"):
        try:
            candidates.append(Path(importlib.metadata.distribution(dist).locate_file("cmeel.prefix")))
        except importlib.metadata.PackageNotFoundError:
            pass
    candidates += [Path(p) / "cmeel.prefix" for p in sys.path if p]
    for prefix in candidates:
        d = prefix / "share" / "example-robot-data" / "robots"
        if d.is_dir():
            return d
    return None


def import_pinocchio():
    try:
        import pinocchio  # noqa: F401

        return pinocchio
    except ImportError:
        if REQUIRE_PINOCCHIO:
            pytest.fail("pinocchio is required here (pip install pin)")
        pytest.skip("pinocchio is not installed (pip install pin)")


def robot_path(name: str) -> Path:
    if name == "sat7":
        return SAT7
    if name == "two_arm":
        return TWO_ARM
    d = erd_robots_dir()
    if d is None:
        if REQUIRE_PINOCCHIO:
            pytest.fail("example-robot-data's URDFs were not found (pip install example-robot-data)")
        pytest.skip("example-robot-data is not installed")
    return d / ERD_URDFS[name]


ROBOTS = ["panda", "ur5", "kinova", "baxter", "sat7", "two_arm"]
BASES = ["fixed", "floating"]


class Twin:
    """A spacearm robot and the Pinocchio model of the same URDF, with the coordinate maps.

    Ours: q = joint angles in `robot.joint_names` order, nu = [V_b; phi_dot] for a floating base.
    Pinocchio: q = [x y z, qx qy qz qw, joints by idx_q] (a continuous joint takes cos, sin),
    v = [V_b; joints by idx_v]. `vidx[i]` is the Pinocchio velocity index of our velocity i.
    """

    def __init__(self, name: str, base: str):
        pin = import_pinocchio()
        self.pin = pin
        self.name = name
        self.base = base
        path = robot_path(name)
        # spacearm refuses <mimic> (coupled joints are not supported); Pinocchio's default reads
        # mimic joints as independent ones. Both get the same text with the tags removed (the
        # panda's and baxter's finger joints), so they model the same independent joints.
        xml = re.sub(r"<mimic\b[^>]*/>", "", path.read_text())
        self.robot = spacearm.Robot.from_urdf_string(xml, base=base)
        if base == "floating":
            self.model = pin.buildModelFromXML(xml, pin.JointModelFreeFlyer())
        else:
            self.model = pin.buildModelFromXML(xml)
        self.data = self.model.createData()
        nb = 6 if base == "floating" else 0
        self.qmap = []
        vidx = list(range(nb))
        for jn in self.robot.joint_names:
            jm = self.model.joints[self.model.getJointId(jn)]
            assert jm.nv == 1, jn
            self.qmap.append((jm.idx_q, jm.nq))
            vidx.append(jm.idx_v)
        self.vidx = np.array(vidx)
        assert sorted(self.vidx) == list(range(self.model.nv))

    def pin_q(self, q, position=(0.0, 0.0, 0.0), quaternion=(0.0, 0.0, 0.0, 1.0)):
        qp = self.pin.neutral(self.model)
        if self.base == "floating":
            qp[:3] = position
            qp[3:7] = quaternion
        for (iq, nq), x in zip(self.qmap, q):
            if nq == 1:
                qp[iq] = x
            else:  # continuous joint: (cos, sin)
                qp[iq], qp[iq + 1] = np.cos(x), np.sin(x)
        return qp

    def pin_v(self, v):
        out = np.zeros(self.model.nv)
        out[self.vidx] = v
        return out

    def ours_v(self, vp):
        return np.asarray(vp)[self.vidx]

    def ours_m(self, mp):
        return np.asarray(mp)[np.ix_(self.vidx, self.vidx)]

    def random_q(self, rng):
        lo, hi = self.robot.lower_limits, self.robot.upper_limits
        lo = np.where(np.isfinite(lo), lo, -np.pi)
        hi = np.where(np.isfinite(hi), hi, np.pi)
        return rng.uniform(lo, hi)


@pytest.fixture(scope="session")
def twins():
    cache = {}

    def get(name, base):
        if (name, base) not in cache:
            cache[(name, base)] = Twin(name, base)
        return cache[(name, base)]

    return get


# --- payloads: hand frame <-> world axes ------------------------------------------------------


def hand_rotation(robot, q, frame: str) -> np.ndarray:
    """R (3, 3; world <- hand): the rotation of `frame` in the world at `q`, by forward kinematics."""
    return np.asarray(robot.frame_placement(q, frame))[:3, :3]


def payload_in_hand(robot, q, frame: str, mass: float, com_world, inertia_world) -> spacearm.Payload:
    """The hand-frame `Payload` whose world-axes description at posture `q` is `com_world`
    (offset from the hand point, m) and `inertia_world` (about the CoM, (3, 3) or principal
    moments along the world axes): c_h = Rᵀ c_w, I_h = Rᵀ I_w R (docs/theory.md §4.3)."""
    r = hand_rotation(robot, q, frame)
    i_w = np.asarray(inertia_world, dtype=float)
    if i_w.shape == (3,):
        i_w = np.diag(i_w)
    i_h = r.T @ i_w @ r
    return spacearm.Payload(mass, com=r.T @ np.asarray(com_world, dtype=float), inertia=0.5 * (i_h + i_h.T))


# --- agreement recorder ---------------------------------------------------------------------

_AGREEMENT: dict = defaultdict(float)


def rel_err(ours, ref) -> float:
    """max |ours - ref| / max |ref| (absolute when ref is zero)."""
    ours = np.asarray(ours, dtype=float)
    ref = np.asarray(ref, dtype=float)
    assert ours.shape == ref.shape, (ours.shape, ref.shape)
    scale = np.max(np.abs(ref)) if ref.size else 0.0
    err = np.max(np.abs(ours - ref)) if ref.size else 0.0
    return float(err / scale) if scale > 0 else float(err)


@pytest.fixture
def agree():
    """agree(robot_label, quantity, ours, ref, tol=1e-9): asserts and records the relative error."""

    def check(label: str, quantity: str, ours, ref, tol: float = 1e-9):
        e = rel_err(ours, ref)
        key = (label, quantity)
        _AGREEMENT[key] = max(_AGREEMENT[key], e)
        assert e <= tol, f"{label} {quantity}: relative error {e:.3e} > {tol:.0e}"
        return e

    return check


def pytest_terminal_summary(terminalreporter):
    if not _AGREEMENT:
        return
    # The table folds variants and task sizes ("ime[paper,3-D].radii" -> "ime.radii"); the JSON
    # (SPACEARM_AGREEMENT_JSON) keeps every key.
    folded: dict = defaultdict(float)
    for (r, q), e in _AGREEMENT.items():
        key = (r, re.sub(r"\[.*?\]", "", q))
        folded[key] = max(folded[key], e)
    quantities = sorted({q for _, q in folded})
    labels = sorted({r for r, _ in folded})
    tr = terminalreporter
    tr.section("agreement with Pinocchio / numpy: max relative error")
    qw = max(len(q) for q in quantities) + 1
    cw = max(max(len(r) for r in labels) + 1, 9)
    tr.write_line("".ljust(qw) + "".join(r.rjust(cw) for r in labels))
    for q in quantities:
        cells = []
        for r in labels:
            e = folded.get((r, q))
            cells.append(("-" if e is None else f"{e:.1e}").rjust(cw))
        tr.write_line(q.ljust(qw) + "".join(cells))
    out = os.environ.get("SPACEARM_AGREEMENT_JSON")
    if out:
        Path(out).write_text(json.dumps({f"{r}|{q}": e for (r, q), e in sorted(_AGREEMENT.items())}, indent=1))
