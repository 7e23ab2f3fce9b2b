"""spacearm: floating-base dynamics and the Impedance Matching Ellipsoid (IME).

The IME (Kurazume & Hasegawa) is the set of wrenches a robot arm can apply to a payload of known
inertia within its joint torque limits, counting the torque needed to accelerate the arm
itself; the DME and MFE are its massless and immovable-payload limits. This package wraps the
Rust core (``spacearm._spacearm``) with numpy in and out:

>>> import numpy as np, spacearm
>>> robot = spacearm.Robot.builtin("sat7")            # examples/models/sat7.urdf, floating
>>> q = np.full(robot.nq, 0.3)
>>> e = robot.ime(q, "hand", spacearm.Payload(100.0), axes=["vx", "vy", "vz"])
>>> e.radii.shape
(3,)

Conventions: SI units and radians; twists ``[v; w]`` and wrenches ``[f; n]``, linear first;
frame Jacobians world-aligned at the frame origin (Pinocchio's LOCAL_WORLD_ALIGNED); a floating
base has ``nv = 6 + nq`` with the base twist in the base frame first, ``q`` holds the joint
positions only and the base pose is set with ``robot.set_base_pose`` (identity by default).

Errors, one class per kind of failure: a bad argument (wrong shape, unknown frame, a value out
of range) -> ``ValueError``; NaN or infinity in an argument -> ``spacearm.NonFiniteError`` (a
``ValueError``); a model that cannot be built, an unknown frame or joint name, a missing effort
limit -> ``spacearm.ModelError``; a posture where the quantity does not exist (singular
Jacobian, matrix not positive definite) -> ``spacearm.SingularError`` (a ``ValueError``); the
optimizer's solver failing to run -> ``spacearm.SolverError`` (a ``RuntimeError``); an output
or a number of starts too large for the memory available -> ``MemoryError`` (refused before any
work, never an abort).

Posture optimization (docs/theory.md §5): ``spacearm.optimize_release`` and ``spacearm.optimize_capture``.

Mission studies (docs/scenarios.md): ``spacearm.Scenario`` loads a TOML scenario file and
evaluates ranges of its map points (``ScenarioError``, a ``ValueError``, names the key and line).

Plots: ``spacearm.plot`` (matplotlib, imported on use).
"""

from ._spacearm import (
    Ellipsoid,
    EllipsoidBatch,
    FreeFlying,
    FreeFlyingBatch,
    ModelError,
    NonFiniteError,
    OptimizeResult,
    Payload,
    Polytope,
    Robot,
    Scenario,
    ScenarioError,
    SingularError,
    SolverError,
    Trajectory,
    __version__,
    optimize_capture,
    optimize_release,
)

#: The task components, in canonical order.
AXES = ("vx", "vy", "vz", "wx", "wy", "wz")

__all__ = [
    "AXES",
    "Ellipsoid",
    "EllipsoidBatch",
    "FreeFlying",
    "FreeFlyingBatch",
    "ModelError",
    "NonFiniteError",
    "OptimizeResult",
    "Payload",
    "Polytope",
    "Robot",
    "Scenario",
    "ScenarioError",
    "SingularError",
    "SolverError",
    "Trajectory",
    "__version__",
    "optimize_capture",
    "optimize_release",
    "plot",
]


def __getattr__(name: str):
    # `spacearm.plot` needs matplotlib; import it only when asked for.
    if name == "plot":
        import importlib

        return importlib.import_module(".plot", __name__)
    raise AttributeError(f"module 'spacearm' has no attribute {name!r}")
