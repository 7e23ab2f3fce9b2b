//! What can happen in a simulation besides smooth motion (docs/theory.md §6): point contacts
//! with planes, joint locks, the capture of a free target, and the [`Event`] log.
//!
//! Each event is located in time to [`EVENT_TIME_TOL`] (not at a step boundary): timed events
//! split the step at their time, state events (touch-down, lift-off, slip, stick, the hand
//! reaching the target) are found by bisection on the step length between the last step that
//! had not met them and the first that has.

use nalgebra::{Matrix3, Vector3, Vector6};
use spacearm_model::FrameId;

use crate::error::DynamicsError;
use crate::payload::Payload;

/// State events are located to this many seconds.
pub const EVENT_TIME_TOL: f64 = 1e-9;

/// A point contact between the origin of `frame` and the plane `nᵀx = offset` (world axes), the
/// robot on the side `nᵀx > offset`: unilateral, Coulomb friction `mu` (docs/theory.md §6.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// The frame whose origin touches the plane.
    pub frame: FrameId,
    /// The plane's unit normal, world axes, pointing to the free side.
    pub normal: Vector3<f64>,
    /// The plane's offset along the normal, m.
    pub offset: f64,
    /// Coulomb friction coefficient (≥ 0).
    pub mu: f64,
}

impl Contact {
    /// The ground `z = 0` (normal `+z`) with `μ = 1`.
    pub fn ground(frame: FrameId) -> Self {
        Contact { frame, normal: Vector3::z(), offset: 0.0, mu: 1.0 }
    }
    /// The same contact with friction coefficient `mu`.
    pub fn with_mu(self, mu: f64) -> Self {
        Contact { mu, ..self }
    }
    /// The same contact with the plane `normalᵀx = offset` (`normal` unit within 1e-9).
    pub fn with_plane(self, normal: Vector3<f64>, offset: f64) -> Self {
        Contact { normal, offset, ..self }
    }

    /// Checks the fields; `index` is the contact's position in the simulator's list.
    pub(super) fn check(&self, index: usize) -> Result<(), DynamicsError> {
        let bad = |field: &'static str, reason: String| Err(DynamicsError::BadEvent { field, reason: format!("contact {index}: {reason}") });
        if !self.normal.iter().all(|v| v.is_finite()) || (self.normal.norm() - 1.0).abs() > 1e-9 {
            return bad("normal", format!("{:?} is not a finite unit vector", self.normal.as_slice()));
        }
        if !self.offset.is_finite() {
            return bad("offset", format!("{} m is not finite", self.offset));
        }
        if !(self.mu.is_finite() && self.mu >= 0.0) {
            return bad("mu", format!("{}; it must be finite and ≥ 0", self.mu));
        }
        Ok(())
    }

    /// Two unit tangents `t₁, t₂` with `(n, t₁, t₂)` right-handed and orthonormal.
    pub(super) fn tangents(&self) -> (Vector3<f64>, Vector3<f64>) {
        let n = self.normal;
        let a = if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
        let t1 = (a - n * n.dot(&a)).normalize();
        (t1, n.cross(&t1))
    }
}

/// The state of a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactMode {
    /// Not touching (or touching without force).
    Off,
    /// Touching and sticking: the point does not move.
    Stick,
    /// Touching and sliding: friction `−μ f_n` along the slip velocity.
    Slide,
}

/// When a lock (or unlock) happens.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Trigger {
    /// At this time, s.
    At(f64),
    /// When contact `index` (in the simulator's contact list) lifts off.
    LiftOff(usize),
    /// At the capture of the target.
    Capture,
}

/// Locking joint `joint` (model index) at `lock` and optionally unlocking it at `unlock`
/// (docs/theory.md §6.3): a plastic impulse zeroes its rate, then it is rigid (its constraint
/// torque reported in the samples) until unlocked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLock {
    /// The joint, by its index in the model's joint order.
    pub joint: usize,
    /// When it locks.
    pub lock: Trigger,
    /// When it unlocks (`None`: never).
    pub unlock: Option<Trigger>,
}

/// A free rigid target: its inertia in its own frame (a [`Payload`] whose frame is the target's:
/// CoM offset from the target frame's origin, inertia about the CoM, target axes), the target
/// frame's pose and its twist at the start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    /// Mass, CoM and inertia, target-frame axes.
    pub body: Payload,
    /// The target frame's origin in the world, m.
    pub position: Vector3<f64>,
    /// The target frame's orientation (world from target), unit quaternion `[x, y, z, w]`.
    pub orientation: [f64; 4],
    /// Twist `[v; ω]`, world axes, at the target frame's origin, m/s and rad/s.
    pub twist: Vector6<f64>,
}

/// When the hand grasps the target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Grasp {
    /// At this time, s, wherever the target is (the relative pose then is kept).
    At(f64),
    /// When the target frame's origin comes within `distance` m of the hand frame's origin.
    OnReach {
        /// m, > 0.
        distance: f64,
    },
}

/// Capturing a free [`Target`] with `frame` (docs/theory.md §6.1): a plastic 6-D impact at the
/// grasp, after which the target is welded to the hand (as a payload, released at
/// `release_time` if given).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capture {
    /// The hand frame.
    pub frame: FrameId,
    /// The target.
    pub target: Target,
    /// When the grasp happens.
    pub grasp: Grasp,
    /// Joints braked during the impact (no joint rate changes; the robot takes the impact as
    /// one rigid body, so the impulse is `(W·S) Δv`), else free (the default).
    pub braked: bool,
    /// Release of the captured target, s after the start (`None`: never).
    pub release_time: Option<f64>,
}

impl Capture {
    /// Grasping `target` with `frame` as given by `grasp`, joints free, never released.
    pub fn new(frame: FrameId, target: Target, grasp: Grasp) -> Self {
        Capture { frame, target, grasp, braked: false, release_time: None }
    }

    /// The target's description in the hand frame, at hand pose `(r_h, p_h)` and target pose
    /// `(r_t, p_t)` (world): CoM offset from the hand origin and inertia in hand axes.
    pub(super) fn payload_in_hand(&self, r_h: &Matrix3<f64>, p_h: &Vector3<f64>, r_t: &Matrix3<f64>, p_t: &Vector3<f64>) -> Result<Payload, DynamicsError> {
        let b = &self.target.body;
        let r = r_h.transpose() * r_t;
        let com = r_h.transpose() * (p_t + r_t * b.com() - p_h);
        let i = r * b.inertia() * r.transpose();
        Payload::new(b.mass(), com, (i + i.transpose()) * 0.5)
    }
}

/// What happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    /// The target was grasped.
    Capture,
    /// The payload (or captured target) was released.
    Release,
    /// Contact `0` touched its plane (a plastic impact).
    TouchDown(usize),
    /// Contact `0` left its plane (its normal force reached zero).
    LiftOff(usize),
    /// Contact `0` started sliding (its friction reached `μ f_n`).
    Slip(usize),
    /// Contact `0` stopped sliding.
    Stick(usize),
    /// Joint `0` (model index) was locked (a plastic impulse).
    Lock(usize),
    /// Joint `0` was unlocked.
    Unlock(usize),
}

/// One entry of the event log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// When, s (located to [`EVENT_TIME_TOL`]).
    pub time: f64,
    /// What.
    pub kind: EventKind,
    /// The impulse: for a capture the wrench `[f; n]` (N·s, N·m·s) of the target on the hand,
    /// world axes, at the hand frame's origin; for a touch-down the contact impulse `[f; 0]`
    /// (world axes) on the robot; for a lock `[p, 0, …]`, the joint impulse (N·m·s or N·s);
    /// zero for the other events.
    pub impulse: Vector6<f64>,
    /// Kinetic energy after minus before, J (≤ 0 for the plastic impacts, 0 otherwise).
    pub energy_change: f64,
}
