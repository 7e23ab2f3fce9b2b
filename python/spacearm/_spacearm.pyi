"""Type stubs of the Rust extension ``spacearm._spacearm`` (crates/spacearm-python).

Conventions (docs/theory.md §0): SI units and radians; twists ``[v; w]`` and wrenches ``[f; n]``, linear
first; frame Jacobians world-aligned at the frame origin. A floating base has ``nv = 6 + nq``,
the base twist (base frame) first; ``q`` always holds the ``nq`` joint positions only.
Array arguments accept any float64 array-like (integer arrays are cast); wrong shapes,
non-float or non-finite entries raise ``ValueError`` naming the argument.
"""

from os import PathLike
from typing import Any, Callable, Literal, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
F64 = npt.F64
Bools = npt.NDArray[np.bool_]
Axis = Literal["vx", "vy", "vz", "wx", "wy", "wz"]
Axes = Union[Sequence[Axis], Axis, None]
Variant = Literal["paper", "torque_optimal"]
OnError = Literal["raise", "nan"]
TorqueLimits = Union[ArrayLike, float, None]
PayloadLike = Union["Payload", float]

class ModelError(Exception):
    """A model that cannot be built (bad URDF, non-physical inertia, ...); the message names the element."""

class SingularError(ValueError):
    """The quantity does not exist at this posture (singular Jacobian, matrix not positive definite)."""

class NonFiniteError(ValueError):
    """An argument holds NaN or an infinity; the message names it and the entry."""

class SolverError(RuntimeError):
    """The optimizer's conic solver failed to run (an infeasible problem is a status, not an error)."""

class ScenarioError(ValueError):
    """A scenario file that cannot be loaded; ``.key`` (dotted, e.g. ``sampling.x.count``) and
    ``.line`` (1-based, or None) name the place; the message reads ``file:line: key: what``."""

    key: str
    line: Optional[int]

class Payload:
    """A rigid payload held at the hand, described in the frame that holds it (the hand frame).

    ``mass`` in kg (> 0); ``com`` the offset of its centre of mass from the hand frame's origin
    in m (default 0); ``inertia`` its rotational inertia about the CoM in kg·m², a (3, 3) matrix
    or (3,) principal moments (default 0: a point mass); both in HAND axes, so the description
    does not change as the arm moves. Every call that takes a payload and a posture (``ime``,
    ``ime_batch``, ``simulate``, ``optimize_release``/``optimize_capture``, the ``FreeFlying``
    methods) rotates it into world axes at that posture itself: ``c = R c_h``,
    ``I_c = R I_h Rᵀ``, R the hand frame's world rotation (docs/theory.md §4.3). A world-axes
    description ``c_w``, ``I_w`` at a posture is the payload ``com = Rᵀ c_w``,
    ``inertia = Rᵀ I_w R``.
    """

    def __init__(self, mass: float, com: Optional[ArrayLike] = None, inertia: Optional[ArrayLike] = None) -> None: ...
    @property
    def mass(self) -> float:
        """Mass, kg."""
    @property
    def com(self) -> F64:
        """CoM offset from the hand frame's origin (3,), hand axes, m."""
    @property
    def inertia(self) -> F64:
        """Rotational inertia about the CoM (3, 3), hand axes, kg·m²."""
    def spatial_inertia(self, rotation: Optional[ArrayLike] = None) -> F64:
        """``W = [[m I, −m c×], [m c×, I_c − m c× c×]]`` (6, 6), the spatial inertia about the
        hand point (kg, kg·m, kg·m²): in hand axes, or, given the hand frame's world rotation
        ``rotation`` (3, 3; world ← hand, e.g. ``FreeFlying.hand_rotation`` or
        ``frame_placement(q, frame)[:3, :3]``), world-aligned at the hand point with
        ``c = R c_h``, ``I_c = R I_h Rᵀ``, as the free-flying quantities use it. ``ValueError``
        if ``rotation`` is not a rotation matrix."""

class Ellipsoid:
    """A capability set ``{x : |A x + c| <= 1}`` at one posture: IME/MFE in wrench space (N, N·m),
    DME in acceleration space (m/s², rad/s²), in the coordinates ``task_axes``."""

    @property
    def center(self) -> F64:
        """Center (M,)."""
    @property
    def radii(self) -> F64:
        """Semi-axis lengths (M,), descending; inf for unbounded axes, all 0 when empty."""
    @property
    def axes(self) -> F64:
        """Principal directions (M, M) as unit columns; column k goes with ``radii[k]``."""
    @property
    def index(self) -> Optional[float]:
        """The set's scalar index: Eq. 13's ``w = σ1…σM(Q)`` for the IME."""
    @property
    def empty(self) -> bool:
        """True when the bias torque alone exceeds the limits."""
    @property
    def residual_sq(self) -> float:
        """``r²``, the normalized bias torque no task quantity cancels (empty at 1)."""
    @property
    def dim(self) -> int:
        """Task dimension M."""
    @property
    def task_axes(self) -> list[str]:
        """The task axes, canonical order."""
    @property
    def kind(self) -> Literal["ime", "dme", "mfe"]:
        """Which set."""
    @property
    def units(self) -> list[str]:
        """Unit of each component."""
    @property
    def bounded(self) -> bool:
        """True when every radius is finite."""
    def length_along(self, d: ArrayLike) -> float:
        """Center-to-boundary distance along direction ``d`` (M,); inf if unbounded, 0 if empty."""
    def reach_along(self, d: ArrayLike) -> Optional[float]:
        """Distance from the origin to the boundary along ``d``; None when the origin is outside."""
    def contains(self, f: ArrayLike) -> bool:
        """Whether ``f`` (M,) is in the set."""
    def volume(self) -> float:
        """M-dimensional volume (0 when empty, inf when unbounded)."""
    def shape(self) -> F64:
        """``AᵀA`` (M, M): the set is ``(x - center)ᵀ AᵀA (x - center) <= 1 - r²``."""
    def section(self, axes: Axes) -> "Ellipsoid":
        """The slice with every component not in ``axes`` held at zero (e.g. pure forces)."""

class Polytope:
    """The exact capability set over the torque box ``|τᵢ| <= τᵢ^lim`` at one posture
    (docs/theory.md §7): the paper variant's box section ``{x : |Q x + b| <= τ^lim}`` or the
    torque-optimal forward zonotope; contains the ``Ellipsoid`` of the same call."""

    @property
    def vertices(self) -> F64:
        """(V, M), each once; counter-clockwise for a 2-D polygon; (0, M) when empty."""
    @property
    def halfspaces(self) -> Tuple[F64, F64]:
        """``(A, b)``: ``A x <= b``, A (k, M) with unit rows (facets), b (k,)."""
    @property
    def faces(self) -> Optional[npt.NDArray[np.int64]]:
        """(F, 3) vertex indices of the outward triangulated boundary (M = 3 only)."""
    @property
    def boundary(self) -> Optional[F64]:
        """(V, 2) counter-clockwise polygon (M = 2 only)."""
    @property
    def volume(self) -> float:
        """M-dimensional volume (area for M = 2); 0 when empty or flat."""
    @property
    def center(self) -> F64:
        """(M,): a zonotope's center of symmetry, a box section's vertex centroid."""
    @property
    def empty(self) -> bool:
        """True when the bias torque alone exceeds a limit."""
    @property
    def dim(self) -> int:
        """Task dimension M."""
    @property
    def affine_dim(self) -> int:
        """Dimension of the polytope itself (M when full)."""
    @property
    def task_axes(self) -> list[str]:
        """The task axes."""
    @property
    def kind(self) -> Literal["ime", "dme", "mfe"]:
        """Which set."""
    @property
    def variant(self) -> Variant:
        """``"paper"`` (box section) or ``"torque_optimal"`` (zonotope)."""
    @property
    def ellipsoid(self) -> Optional[Ellipsoid]:
        """The ``Ellipsoid`` of the same call (inside the polytope)."""
    @property
    def units(self) -> list[str]:
        """Unit of each component."""
    def length_along(self, d: ArrayLike) -> float:
        """Center-to-boundary distance along ``d`` (M,), as ``Ellipsoid.length_along``."""
    def support(self, d: ArrayLike) -> float:
        """``max dᵀx`` over the set (``d`` normalized)."""
    def reach_along(self, d: ArrayLike) -> Optional[float]:
        """Distance from the origin to the boundary along ``d``; None when the origin is outside."""
    def contains(self, x: ArrayLike) -> bool:
        """Whether ``x`` (M,) is in the set."""
    def chebyshev_center(self) -> Optional[Tuple[F64, float]]:
        """Center and radius of the largest inscribed ball; None when empty."""

class EllipsoidBatch:
    """Stacked results of ``ime_batch``/``dme_batch``/``mfe_batch`` over k postures."""

    center: F64
    """(k, M)"""
    radii: F64
    """(k, M)"""
    axes: F64
    """(k, M, M)"""
    index: F64
    """(k,)"""
    residual_sq: F64
    """(k,)"""
    empty: Bools
    """(k,)"""
    length: Optional[F64]
    """(k,) length along the requested direction, or None."""
    valid: Bools
    """(k,) False for rows that failed with ``on_error="nan"``."""
    kind: str
    task_axes: list[str]
    def __len__(self) -> int: ...

class FreeFlying:
    """Free-flying quantities of one hand frame at one posture (docs/theory.md §4), world axes at
    the hand point."""

    @property
    def J_star(self) -> F64:
        """``J* = J_m − J_b H_b⁻¹ H_bm`` (6, nq): hand twist per joint rate at zero momentum."""
    @property
    def H_star(self) -> F64:
        """``H* = H_m − H_bmᵀ H_b⁻¹ H_bm`` (nq, nq), kg·m²."""
    @property
    def R_h(self) -> F64:
        """``R_h = [[I, −r_gh×], [0, I]]`` (6, 6)."""
    @property
    def K(self) -> F64:
        """``K = R_h⁻ᵀ M_c R_h⁻¹`` (6, 6): the locked robot's inertia at the hand point."""
    @property
    def M_c(self) -> F64:
        """``M_c = diag(w I, I_g)`` (6, 6)."""
    @property
    def com(self) -> F64:
        """The robot's CoM (3,), m."""
    @property
    def total_mass(self) -> float:
        """kg."""
    @property
    def hand_point(self) -> F64:
        """The hand frame's origin (3,), m."""
    @property
    def hand_rotation(self) -> F64:
        """The hand frame's rotation in the world (3, 3; world ← hand) at this posture: a
        hand-frame payload has ``c = R c_h``, ``I_c = R I_h Rᵀ`` here."""
    @property
    def frame(self) -> str: ...
    def hb_inv_hbm(self) -> F64:
        """``H_b⁻¹ H_bm`` (6, nq)."""
    def effective_payload(self, W: Union[Payload, ArrayLike]) -> F64:
        """``W·S = W − W (K + W)⁻¹ W`` (6, 6). ``W``: a ``Payload`` (hand frame, rotated by
        ``hand_rotation``: ``W = payload.spatial_inertia(hand_rotation)``) or a (6, 6) spatial
        inertia taken as already world-aligned at the hand point."""
    def s_matrix(self, W: Union[Payload, ArrayLike]) -> F64:
        """``S = (K + W)⁻¹ K`` (6, 6): the hand accelerates by ``S J* φ̈`` at rest. ``W`` as in
        ``effective_payload``."""
    def q_star(self, W: Union[Payload, ArrayLike]) -> F64:
        """``Q*`` (nq, 6): ``τ = Q* F_h`` at rest in orbit, ``F_h = W V̇_h`` the wrench on the
        payload. ``W`` as in ``effective_payload``."""
    def lambda_star(self) -> F64:
        """``Λ* = (J* H*⁻¹ J*ᵀ)⁻¹`` (6, 6)."""

class FreeFlyingBatch:
    """Stacked results of ``free_flying_batch`` over k postures."""

    J_star: F64
    """(k, 6, nq)"""
    H_star: F64
    """(k, nq, nq)"""
    R_h: F64
    """(k, 6, 6)"""
    K: F64
    """(k, 6, 6)"""
    M_c: F64
    """(k, 6, 6)"""
    com: F64
    """(k, 3)"""
    hand_point: F64
    """(k, 3)"""
    total_mass: F64
    """(k,)"""
    valid: Bools
    """(k,)"""
    def __len__(self) -> int: ...

class Trajectory:
    """A recorded free-floating simulation (``Robot.simulate``): one row per sample. Payload
    columns are NaN before the release and without a payload."""

    time: F64
    """(n,) s"""
    q: F64
    """(n, nq) joint positions"""
    qd: F64
    """(n, nq) joint velocities"""
    base_position: F64
    """(n, 3) m, world"""
    base_orientation: F64
    """(n, 4) unit quaternion [x, y, z, w]"""
    base_twist: F64
    """(n, 6) [v; w] in the base frame"""
    linear_momentum: F64
    """(n, 3) total, N·s"""
    angular_momentum: F64
    """(n, 3) total about the world origin, N·m·s"""
    attached: Bools
    """(n,) the payload is still held"""
    payload_position: F64
    """(n, 3) released payload frame origin, m"""
    payload_orientation: F64
    """(n, 4) [x, y, z, w], world ← payload frame (the hand frame's at the release)"""
    payload_twist: F64
    """(n, 6) world-aligned at the payload frame origin"""
    payload_com: F64
    """(n, 3) its CoM in the world, m"""
    contact_modes: Any
    """(n, nc) int8 contact modes: 0 off, 1 sticking, 2 sliding (contacts in the order given)"""
    contact_forces: F64
    """(n, nc, 3) contact forces on the robot, world axes, N"""
    lock_torques: F64
    """(n, nq) constraint torques of locked joints (0 when free), N·m or N"""
    events: list
    """The events in time order: dicts ``{"time": s, "kind": "capture" | "release" | "touchdown"
    | "liftoff" | "slip" | "stick" | "lock" | "unlock", "index": contact or joint (None for capture
    and release), "impulse": (6,), "energy_change": J}``. ``impulse``: for a capture the wrench
    ``[f; n]`` of the target on the hand (world axes, at the hand point, N·s and N·m·s); for a
    touch-down ``[f; 0]`` on the robot; for a lock ``[p, 0, …]`` (N·m·s); zero otherwise."""
    release_time: Optional[float]
    def __len__(self) -> int: ...

class Robot:
    """A robot model, fixed or floating base, with its work buffers."""

    @staticmethod
    def from_urdf(path: Union[str, PathLike], base: Literal["fixed", "floating"] = "fixed") -> "Robot":
        """Loads a URDF file; ``spacearm.ModelError`` on a bad model."""
    @staticmethod
    def from_urdf_string(xml: str, base: Literal["fixed", "floating"] = "fixed") -> "Robot":
        """Parses a URDF document."""
    @staticmethod
    def builtin(name: Literal["jumping_leg", "arm_7dof", "sat7"], base: Optional[Literal["fixed", "floating"]] = None) -> "Robot":
        """A robot of the worked examples (sat7 defaults to floating, the others to fixed)."""
    @property
    def name(self) -> str: ...
    @property
    def base(self) -> Literal["fixed", "floating"]: ...
    @property
    def base_link(self) -> str: ...
    @property
    def nq(self) -> int:
        """Number of joint coordinates."""
    @property
    def nv(self) -> int:
        """Generalized velocities: nq (+ 6 for a floating base, first)."""
    @property
    def joint_names(self) -> list[str]:
        """Joint names in the order of ``q``."""
    @property
    def frame_names(self) -> list[str]:
        """Every URDF link."""
    @property
    def total_mass(self) -> float:
        """kg, base included."""
    @property
    def effort_limits(self) -> F64:
        """(nq,) N·m or N; inf when the URDF gives none."""
    @property
    def lower_limits(self) -> F64:
        """(nq,) rad or m."""
    @property
    def upper_limits(self) -> F64:
        """(nq,) rad or m."""
    @property
    def gravity(self) -> F64:
        """(3,) m/s², world; [0, 0, -9.81] fixed, 0 floating by default. Settable."""
    @gravity.setter
    def gravity(self, g: ArrayLike) -> None: ...
    @property
    def base_pose(self) -> Tuple[F64, F64]:
        """(position (3,), quaternion [x, y, z, w] (4,))."""
    def set_base_pose(self, position: ArrayLike, quaternion: Optional[ArrayLike] = None) -> None:
        """Sets the base pose (unit quaternion, not rescaled)."""
    def neutral(self) -> F64:
        """(nq,) zero where allowed, else mid-limits."""
    def mass_matrix(self, q: ArrayLike) -> F64:
        """``M(q)`` (nv, nv)."""
    def rnea(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> F64:
        """``τ = M a + C v + G`` (nv,)."""
    def aba(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> F64:
        """``a = M⁻¹ (τ − C v − G)`` (nv,)."""
    def nonlinear_effects(self, q: ArrayLike, v: ArrayLike) -> F64:
        """``C v + G`` (nv,)."""
    def gravity_torques(self, q: ArrayLike) -> F64:
        """``G`` (nv,)."""
    def jacobian(self, q: ArrayLike, frame: str) -> F64:
        """(6, nv), world-aligned at the frame origin."""
    def frame_placement(self, q: ArrayLike, frame: str) -> F64:
        """(4, 4) homogeneous pose in the world."""
    def center_of_mass(self, q: ArrayLike) -> F64:
        """(3,) m."""
    def free_flying(self, q: ArrayLike, frame: str) -> FreeFlying:
        """``J*``, ``H*``, ``R_h``, ``K``, ``M_c``, CoM (floating base only)."""
    def free_flying_derivatives(self, q: ArrayLike, frame: str) -> Tuple[F64, F64]:
        """Exact ``(dJ, dH)``: ``dJ[k] = ∂J*/∂q_k`` (nq, 6, nq), ``dH[k] = ∂H*/∂q_k`` (nq, nq, nq),
        per rad (per m for a prismatic joint); floating base only."""
    def free_flying_payload_derivatives(self, q: ArrayLike, frame: str, payload: PayloadLike) -> Tuple[F64, F64]:
        """Exact ``(dK, dWS)``: ``dK[k] = ∂K/∂q_k``, ``dWS[k] = ∂(W·S)/∂q_k`` (nq, 6, 6) for a
        hand-frame ``Payload`` or a point mass in kg; floating base only."""
    def ime(
        self,
        q: ArrayLike,
        frame: str,
        payload: PayloadLike,
        torque_limits: TorqueLimits = None,
        axes: Axes = None,
        variant: Variant = "paper",
        qd: Optional[ArrayLike] = None,
    ) -> Ellipsoid:
        """Impedance Matching Ellipsoid in wrench space (N, N·m). ``payload``: a hand-frame
        ``Payload`` (rotated into world axes at ``q``) or a mass in kg (a point mass at the hand
        point). Floating base: at rest in orbit with ``J*``, ``H*``, ``W·S``."""
    def dme(
        self, q: ArrayLike, frame: str, torque_limits: TorqueLimits = None, axes: Axes = None, variant: Variant = "paper", qd: Optional[ArrayLike] = None
    ) -> Ellipsoid:
        """Dynamic Manipulability Ellipsoid in acceleration space (m/s², rad/s²)."""
    def mfe(self, q: ArrayLike, frame: str, torque_limits: TorqueLimits = None, axes: Axes = None, variant: Variant = "paper") -> Ellipsoid:
        """Manipulating-Force Ellipsoid (N, N·m); floating base: the IME's W → ∞ limit."""
    def ime_batch(
        self,
        qs: ArrayLike,
        frame: str,
        payload: PayloadLike,
        torque_limits: TorqueLimits = None,
        axes: Axes = None,
        variant: Variant = "paper",
        direction: Optional[ArrayLike] = None,
        on_error: OnError = "raise",
    ) -> EllipsoidBatch:
        """``ime`` over (k, nq) postures in parallel, GIL released; equal to a loop of ``ime``
        (the hand-frame ``payload`` is rotated with the hand at each posture)."""
    def dme_batch(
        self,
        qs: ArrayLike,
        frame: str,
        torque_limits: TorqueLimits = None,
        axes: Axes = None,
        variant: Variant = "paper",
        direction: Optional[ArrayLike] = None,
        on_error: OnError = "raise",
    ) -> EllipsoidBatch:
        """``dme`` over (k, nq) postures."""
    def mfe_batch(
        self,
        qs: ArrayLike,
        frame: str,
        torque_limits: TorqueLimits = None,
        axes: Axes = None,
        variant: Variant = "paper",
        direction: Optional[ArrayLike] = None,
        on_error: OnError = "raise",
    ) -> EllipsoidBatch:
        """``mfe`` over (k, nq) postures."""
    def ime_polytope(
        self,
        q: ArrayLike,
        frame: str,
        payload: PayloadLike,
        torque_limits: TorqueLimits = None,
        axes: Axes = None,
        variant: Variant = "torque_optimal",
        qd: Optional[ArrayLike] = None,
    ) -> Polytope:
        """The exact IME over the torque box (docs/theory.md §7); arguments as ``ime``."""
    def dme_polytope(
        self, q: ArrayLike, frame: str, torque_limits: TorqueLimits = None, axes: Axes = None, variant: Variant = "torque_optimal", qd: Optional[ArrayLike] = None
    ) -> Polytope:
        """The exact DME (the acceleration polytope for ``"torque_optimal"``); arguments as ``dme``."""
    def mfe_polytope(self, q: ArrayLike, frame: str, torque_limits: TorqueLimits = None, axes: Axes = None, variant: Variant = "torque_optimal") -> Polytope:
        """The exact MFE (fixed base: the force polytope ``|JᵀF + G| <= τ^lim``); arguments as ``mfe``."""
    def ime_polytope_batch(
        self,
        qs: ArrayLike,
        frame: str,
        payload: PayloadLike,
        torque_limits: TorqueLimits = None,
        axes: Axes = None,
        variant: Variant = "torque_optimal",
        direction: Optional[ArrayLike] = None,
        on_error: OnError = "raise",
    ) -> dict[str, Any]:
        """``ime_polytope`` over (k, nq) postures: ``volume``, ``vertex_count``, ``valid`` (k,) and, with ``direction``, ``length`` (k,)."""
    def dme_polytope_batch(
        self,
        qs: ArrayLike,
        frame: str,
        torque_limits: TorqueLimits = None,
        axes: Axes = None,
        variant: Variant = "torque_optimal",
        direction: Optional[ArrayLike] = None,
        on_error: OnError = "raise",
    ) -> dict[str, Any]:
        """``dme_polytope`` over (k, nq) postures (see ``ime_polytope_batch``)."""
    def mfe_polytope_batch(
        self,
        qs: ArrayLike,
        frame: str,
        torque_limits: TorqueLimits = None,
        axes: Axes = None,
        variant: Variant = "torque_optimal",
        direction: Optional[ArrayLike] = None,
        on_error: OnError = "raise",
    ) -> dict[str, Any]:
        """``mfe_polytope`` over (k, nq) postures (see ``ime_polytope_batch``)."""
    def free_flying_batch(self, qs: ArrayLike, frame: str, on_error: OnError = "raise") -> FreeFlyingBatch:
        """``free_flying`` over (k, nq) postures."""
    def mass_matrix_batch(self, qs: ArrayLike) -> F64:
        """(k, nv, nv)."""
    def jacobian_batch(self, qs: ArrayLike, frame: str) -> F64:
        """(k, 6, nv)."""
    def center_of_mass_batch(self, qs: ArrayLike) -> F64:
        """(k, 3)."""
    def simulate(
        self,
        duration: float,
        dt: float = 0.001,
        q: Optional[ArrayLike] = None,
        qd: Optional[ArrayLike] = None,
        base_twist: Optional[ArrayLike] = None,
        torque: Union[ArrayLike, Callable[[float, F64, F64], ArrayLike], None] = None,
        payload: Optional[PayloadLike] = None,
        frame: Optional[str] = None,
        release_time: Optional[float] = None,
        record_every: int = 1,
        contacts: Optional[Sequence[Mapping[str, Any]]] = None,
        locks: Optional[Sequence[Mapping[str, Any]]] = None,
        capture: Optional[Mapping[str, Any]] = None,
    ) -> Trajectory:
        """Free-floating RK4 simulation (floating base) for ``duration`` s at steps ``dt``;
        ``torque`` is None, (nq,), (steps, nq) or ``torque(t, q, qd)``; a ``payload`` held at
        ``frame`` (a hand-frame ``Payload``, welded to that frame as it moves, or a mass in kg)
        is released at ``release_time`` s.

        Events (docs/theory.md §6), each located to 1e-9 s and listed in ``Trajectory.events``:

        - ``contacts``: ``[{"frame": str, "normal": (3,) = (0, 0, 1), "offset": m = 0, "mu": 1.0}]``,
          point contacts of the frame origins with the planes ``normalᵀx = offset`` (world):
          sticking, sliding, lift-off, touch-down as a plastic impact;
        - ``locks``: ``[{"joint": name | index, "at": s}]`` or ``{"joint": ..., "on": "liftoff",
          "contact": k}`` or ``{"joint": ..., "on": "capture"}``, optionally ``"unlock_at": s``;
        - ``capture``: ``{"frame": hand, "target": Payload (in the target's own frame),
          "position": (3,), "orientation": (4,) xyzw, "twist": (6,) world [v; w] at the target
          frame origin, "at": s | "reach_distance": m, "braked": False, "release_time": None}``:
          a plastic grasp, then the target is the welded payload (not with ``payload``)."""
    def to_urdf(self) -> str:
        """The model as URDF (no geometry)."""
    @staticmethod
    def _from_model_json(json: str, base_position: Optional[ArrayLike] = None, base_quaternion: Optional[ArrayLike] = None) -> Robot:
        """The pickled form: a robot from the model's JSON and its base pose (reads no file)."""


class OptimizeResult:
    """The answer of ``optimize_release`` / ``optimize_capture`` (docs/theory.md §5)."""

    @property
    def status(self) -> str:
        """"Optimal", "MaxIterations" (best feasible point at the iteration limit), "Stalled"
        (stopped without the KKT residual reaching its tolerance) or "Infeasible"."""
    @property
    def q(self) -> F64:
        """Joint angles, rad, shape (nq,)."""
    @property
    def tau(self) -> F64:
        """Joint torques for the task at ``q``, N·m, shape (nq,)."""
    @property
    def accel(self) -> F64:
        """Joint accelerations, rad/s², shape (nq,)."""
    @property
    def cost(self) -> float:
        """The objective at ``q`` (N·m for Σ|τᵢ|, kg for the effective mass, −N for the IME length)."""
    @property
    def start_cost(self) -> float | None:
        """The objective at ``start`` (None without a start or where it is undefined)."""
    @property
    def residuals(self) -> dict[str, object]:
        """Re-evaluated at ``q``: max_torque_ratio, hand_position (m), hand_orientation (rad),
        min_singular_value, min_singular_value_bound, inner (the inner problem's status)."""
    @property
    def kkt_residual(self) -> float:
        """The local solver's first-order criticality (KKT) measure at ``q``, objective units
        per rad (0 exactly at a stationary point; inf where undefined)."""
    @property
    def iterations(self) -> int: ...
    @property
    def evaluations(self) -> int: ...
    @property
    def starts(self) -> int: ...
    @property
    def best_found_by(self) -> int:
        """Starts that ended at ``cost`` (within 0.1 %; 0 when no start is feasible). A count,
        not a certificate: a local optimum can be reached by several starts too; compare
        another ``seed``."""
    @property
    def wall_time_s(self) -> float: ...

def optimize_release(
    robot: Robot,
    frame: str,
    payload: Payload | float,
    accel: ArrayLike,
    cost: str = "sum_abs",
    torque_limits: ArrayLike | None = None,
    start: ArrayLike | None = None,
    starts: int | None = None,
    seed: int = 1,
    max_iterations: int = 150,
    grasp_position: ArrayLike | None = None,
    grasp_orientation: ArrayLike | None = None,
    tolerance: float = 1e-6,
    min_singular_value: float | None = None,
    base_accel_bound: float | None = None,
    progress: Callable[[int, int], object] | None = None,
) -> OptimizeResult:
    """Least-torque posture for pushing ``payload`` (com and inertia in the HAND frame) held at
    ``frame`` with hand acceleration ``accel`` (world, (6,), m/s² and rad/s²) from rest.
    ``cost``: "sum_abs" (Σ|τᵢ|), "max_ratio" (max |τᵢ|/τᵢ^lim), "weighted_squares" (‖L⁻¹τ‖²).
    Seeded multi-start (``starts`` random postures plus ``start``; None: 128 without a grasp
    pose, from a pool of 16 times as many ranked by their inner cost, or 24 with one, from a
    pool of 24 times as many restored onto the pose and ranked there),
    reproducible whatever the thread count; optional grasp pose, σ_min(J*) bound and base angular-acceleration bound;
    ``progress(finished, total)`` after each local solve."""

def optimize_capture(
    robot: Robot,
    frame: str,
    target: Payload | float,
    grasp_position: ArrayLike,
    approach: ArrayLike,
    grasp_orientation: ArrayLike | None = None,
    tolerance: float = 1e-6,
    deceleration: float | None = None,
    relative_velocity: float | None = None,
    stop_time: float | None = None,
    objective: str = "torque",
    cost: str = "sum_abs",
    torque_limits: ArrayLike | None = None,
    start: ArrayLike | None = None,
    starts: int | None = None,
    seed: int = 1,
    max_iterations: int = 150,
    min_singular_value: float | None = None,
    base_accel_bound: float | None = None,
    progress: Callable[[int, int], object] | None = None,
) -> OptimizeResult:
    """Best posture for catching ``target`` (a hand-frame ``Payload`` or a mass in kg, as held
    once grasped) at the grasp pose while braking it along
    ``-approach`` (``deceleration`` m/s², or ``relative_velocity`` m/s within ``stop_time`` s).
    ``objective``: "torque", "effective_mass" (dᵀ(W·S)d along the approach) or "ime_length"."""


class Scenario:
    """A mission study from a scenario file (docs/scenarios.md): robot, payload mass sweep,
    task (release or capture), points (a grid of hand poses or sampled postures) and outputs.
    Pickles with its model: unpickling reads no file."""

    @staticmethod
    def from_file(path: Union[str, PathLike[str]]) -> Scenario:
        """Loads a TOML scenario; ``robot.urdf`` is relative to the file's folder. Raises
        ``ScenarioError`` (key and line)."""
    @staticmethod
    def from_toml(text: str, base_dir: Union[str, PathLike[str], None] = ".") -> Scenario:
        """A scenario from TOML text; relative paths from ``base_dir``."""
    @staticmethod
    def _from_state(text: str, model_json: str) -> Scenario:
        """The pickled form (normalized TOML and the model's JSON)."""
    @property
    def path(self) -> Optional[str]:
        """The file it was read from, or None."""
    def to_toml(self) -> str:
        """The normalized scenario (defaults filled in, ``robot.urdf`` absolute); round-trips."""
    @property
    def robot(self) -> Robot:
        """The robot model (torque limits: ``torque_limits``)."""
    @property
    def torque_limits(self) -> F64:
        """Torque limits used, N·m (nq,)."""
    @property
    def kind(self) -> Literal["release", "capture"]:
        """The task."""
    @property
    def frame(self) -> str:
        """The hand frame."""
    @property
    def direction(self) -> F64:
        """The task's unit world direction (3,)."""
    @property
    def dims(self) -> dict[str, int]:
        """Ordered dims: grid mass, x, y, z, orientation; postures mass, sample (C order)."""
    @property
    def n_points(self) -> int:
        """Number of points."""
    @property
    def coords(self) -> dict[str, F64]:
        """``mass`` (kg), ``x``/``y``/``z`` (m), ``orientation`` (no, 4) xyzw | ``sample`` (n, nq) rad."""
    @property
    def outputs(self) -> list[tuple[str, tuple[int, ...], str, str]]:
        """(name, trailing shape, units, description) per output, status first."""
    def point_pose(self, i: int) -> Optional[Tuple[F64, F64]]:
        """Grid point ``i``'s hand pose as the optimizer gets it: (position (3,), rotation (3, 3)),
        world; None for sampled postures."""
    @property
    def status_legend(self) -> dict[int, str]:
        """Status codes: 0 optimal, 1 max_iterations, 2 stalled, 3 infeasible, 4 failed."""
    def evaluate(self, start: int, stop: int) -> dict[str, npt.NDArray[Any]]:
        """Points ``start:stop`` on this thread, GIL released: arrays (stop - start, *trailing);
        status int8, within_limits bool, floats NaN where a point failed."""
    def evaluate_point(self, i: int) -> dict[str, Any]:
        """Point ``i``: scalars and arrays of the trailing shapes."""
