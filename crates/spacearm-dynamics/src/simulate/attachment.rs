//! The payload: none, welded to a hand frame (part of the robot), or released (a free rigid
//! body). One [`Attachment`] holds whichever it is, and its only transition is
//! [`Attached`](Attachment::Attached) → [`Released`](Attachment::Released).
//!
//! The payload is described in the hand frame it is welded to (docs/theory.md §4.3): `com` is
//! its CoM offset from the hand frame's origin and `inertia` its rotational inertia about the
//! CoM, both in hand axes. Welded, it is a link of the robot on a fixed joint at the hand frame's
//! origin; released, its body frame is the hand frame at the release, so the same hand-frame
//! `com` and `inertia` serve as its body-frame constants in Euler's equations.

use nalgebra::{DVector, Matrix3, Quaternion, Rotation3, SVector, SymmetricEigen, UnitQuaternion, Vector3, Vector6};
use spacearm_model::{Base, FrameId, InertialSpec, JointSpec, LinkSpec, Model};

use super::integrator::{JOINTS, P, joints, quaternion_rate, set_pose, velocity};
use super::state::PayloadState;
use crate::data::{Data, ModelData};
use crate::error::DynamicsError;
use crate::kinematics::{frame_pose_updated, update_poses, update_velocities_bias};
use crate::payload::Payload;
use crate::spatial::Motion;

/// Eigenvalues of the payload's rotational inertia at or below this fraction of the largest
/// count as zero in Euler's equations (a point mass or a thin rod has no inertia about some
/// axis; its spin about it is then carried unchanged).
const INERTIA_RANK_TOL: f64 = 1e-9;

/// Where the payload is.
#[derive(Debug, Clone)]
#[allow(
    clippy::large_enum_variant,
    reason = "one per simulator, held inline like its robot data; boxing the free payload would allocate at the release, inside a step"
)]
pub(super) enum Attachment {
    /// No payload.
    None,
    /// Welded to the robot.
    Attached(Welded),
    /// Released: a free rigid body.
    Released(FreePayload),
}

impl Attachment {
    /// The model integrated now and its data: the welded robot while attached, else the robot.
    pub(super) fn dynamics<'a>(&'a mut self, robot: &'a Model, robot_data: &'a mut Data) -> (&'a Model, &'a mut Data) {
        match self {
            Attachment::Attached(w) => (&w.model, &mut w.data),
            _ => (robot, robot_data),
        }
    }

    /// The model integrated now: the welded robot while attached, else `robot`.
    pub(super) fn model<'a>(&'a self, robot: &'a Model) -> &'a Model {
        match self {
            Attachment::Attached(w) => &w.model,
            _ => robot,
        }
    }

    pub(super) fn is_attached(&self) -> bool {
        matches!(self, Attachment::Attached(_))
    }

    /// The release time of a payload still attached.
    pub(super) fn pending_release(&self) -> Option<f64> {
        match self {
            Attachment::Attached(w) => w.release_time,
            _ => None,
        }
    }

    /// The released payload.
    pub(super) fn free(&self) -> Option<&FreePayload> {
        match self {
            Attachment::Released(p) => Some(p),
            _ => None,
        }
    }

    /// The released payload, mutable.
    pub(super) fn free_mut(&mut self) -> Option<&mut FreePayload> {
        match self {
            Attachment::Released(p) => Some(p),
            _ => None,
        }
    }

    /// Releases an attached payload with the hand's motion in the robot state `x` (`n` joints),
    /// using `robot_data` (of the robot without payload) for the hand's pose and twist; else
    /// does nothing.
    pub(super) fn release(&mut self, robot_data: &mut Data, x: &DVector<f64>, n: usize, origin: &Vector3<f64>) {
        let free = match self {
            Attachment::Attached(w) => w.launch(robot_data, x, n, origin),
            _ => return,
        };
        *self = Attachment::Released(free);
    }
}

/// The payload's constants in its own frame (the hand frame): mass (kg), CoM offset from the
/// frame origin (m) and rotational inertia about the CoM (kg·m²), hand axes.
#[derive(Debug, Clone, Copy)]
pub(super) struct Body {
    mass: f64,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
    /// Pseudo-inverse of `inertia` (eigenvalues below [`INERTIA_RANK_TOL`] dropped).
    inertia_pinv: Matrix3<f64>,
}

impl Body {
    fn new(payload: &Payload) -> Self {
        let inertia = payload.inertia();
        let eig = SymmetricEigen::new(inertia);
        let tol = INERTIA_RANK_TOL * eig.eigenvalues.amax();
        let inv = eig.eigenvalues.map(|l| if l > tol { 1.0 / l } else { 0.0 });
        let inertia_pinv = eig.eigenvectors * Matrix3::from_diagonal(&inv) * eig.eigenvectors.transpose();
        Body { mass: payload.mass(), com: payload.com(), inertia, inertia_pinv }
    }
}

/// The payload welded to the robot, and what its release needs.
#[derive(Debug, Clone)]
pub(super) struct Welded {
    /// The hand frame in the robot model (without payload).
    frame: FrameId,
    /// The robot with the payload as a link on a fixed joint at the hand frame, and its data.
    model: Model,
    data: Data,
    body: Body,
    release_time: Option<f64>,
}

impl Welded {
    /// `payload` (hand-frame axes, module docs) welded to `frame` of `robot`, to be released at
    /// `release_time` (s, finite, ≥ 0; `None`: never). Errors: a bad frame or release time,
    /// and model errors of the welded robot.
    pub(super) fn new(robot: &Model, frame: FrameId, payload: &Payload, release_time: Option<f64>) -> Result<Self, DynamicsError> {
        if let Some(tr) = release_time
            && !(tr.is_finite() && tr >= 0.0)
        {
            return Err(DynamicsError::BadPayload { field: "release_time", reason: format!("{tr} s; it must be finite and ≥ 0") });
        }
        // The frame's link (every frame is a link of the description) gets the payload as a
        // child on a fixed joint at its origin: its inertial block is the hand-frame payload.
        let link = robot.frame(frame).ok_or(DynamicsError::BadFrameId(frame.0))?.name.clone();
        let mut d = robot.description().clone();
        if !d.links.iter().any(|l| l.name == link) {
            return Err(DynamicsError::BadFrameId(frame.0));
        }
        let mut name = format!("{link}_payload");
        while d.links.iter().any(|l| l.name == name) || d.joints.iter().any(|j| j.name == name) {
            name.push('_');
        }
        let inertial = InertialSpec::new(payload.mass(), payload.com(), payload.inertia());
        d = d.link(LinkSpec::new(name.clone()).with_inertial(inertial)).joint(JointSpec::fixed(&name, &link, &name));
        let mut model = d.build(Base::Floating)?;
        model.set_gravity(robot.gravity())?;
        debug_assert_eq!(model.joint_names(), robot.joint_names(), "a fixed joint adds no degree of freedom");
        let data = model.data();
        Ok(Welded { frame, model, data, body: Body::new(payload), release_time })
    }

    /// The free payload leaving with the hand's pose and twist at the robot state `x` (base
    /// position relative to `origin`, and so the payload's).
    fn launch(&self, robot_data: &mut Data, x: &DVector<f64>, n: usize, origin: &Vector3<f64>) -> FreePayload {
        set_pose(robot_data, x, origin);
        update_poses(robot_data, joints(x, n));
        update_velocities_bias(robot_data, velocity(x, n));
        // World axes, relative to the base origin.
        let hand = robot_data.world_axes(&frame_pose_updated(robot_data, self.frame));
        let body = match robot_data.frame_body[self.frame.0] {
            Some(b) => robot_data.v[b],
            None => Motion::from_vector(&x.fixed_rows::<6>(JOINTS + n).into_owned()),
        };
        // The hand's twist in hand axes at the hand point; the CoM moves with it:
        // v_c = R v + (R ω) × (R c).
        let v = robot_data.frame_placement[self.frame.0].inv_act_motion(&body);
        let r = hand.rot;
        let c = r * self.body.com;
        let omega = r * v.w;
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
        let mut y = SVector::<f64, 13>::zeros();
        // `hand.trans` is relative to the base origin: p_c − o = (p_b − o) + (p_h − p_b) + R c.
        let d: Vector3<f64> = x.fixed_rows::<3>(P).into_owned();
        y.fixed_rows_mut::<3>(0).copy_from(&(d + hand.trans + c));
        y.fixed_rows_mut::<3>(3).copy_from(&(r * v.v + omega.cross(&c)));
        y.fixed_rows_mut::<4>(6).copy_from(&q.coords);
        y.fixed_rows_mut::<3>(10).copy_from(&v.w);
        FreePayload { body: self.body, y }
    }
}

/// The released payload: `y = [p_c − o (3), v_c (3), Q xyzw (4), ω (3, payload axes)]`, `Q`
/// world from payload, `o` the simulator's origin (its CoM relative to it, as the robot's base).
#[derive(Debug, Clone, Copy)]
pub(super) struct FreePayload {
    body: Body,
    y: SVector<f64, 13>,
}

impl FreePayload {
    /// A free body of inertia `body` (its own frame) whose frame is at `position`, orientation
    /// `orientation` (world from body, `[x, y, z, w]`), with twist `twist` (world `[v; ω]` at the
    /// frame origin); positions relative to `origin`.
    pub(super) fn new(body: &Payload, position: &Vector3<f64>, orientation: [f64; 4], twist: &Vector6<f64>, origin: &Vector3<f64>) -> Self {
        let body = Body::new(body);
        let q = UnitQuaternion::new_normalize(Quaternion::new(orientation[3], orientation[0], orientation[1], orientation[2]));
        let c = q * body.com;
        let (v, w) = (twist.fixed_rows::<3>(0).into_owned(), twist.fixed_rows::<3>(3).into_owned());
        let mut y = SVector::<f64, 13>::zeros();
        y.fixed_rows_mut::<3>(0).copy_from(&(position - origin + c));
        y.fixed_rows_mut::<3>(3).copy_from(&(v + w.cross(&c)));
        y.fixed_rows_mut::<4>(6).copy_from(&q.coords);
        y.fixed_rows_mut::<3>(10).copy_from(&(q.inverse() * w));
        FreePayload { body, y }
    }

    /// The body's rotation (world from body) as a matrix.
    pub(super) fn rotation_matrix(&self) -> Matrix3<f64> {
        *self.rotation().to_rotation_matrix().matrix()
    }

    /// Kinetic energy `½ m |v_c|² + ½ ωᵀ I ω`, J.
    pub(super) fn kinetic_energy(&self) -> f64 {
        let y = &self.y;
        let (vc, w) = (y.fixed_rows::<3>(3), y.fixed_rows::<3>(10));
        0.5 * self.body.mass * vc.norm_squared() + 0.5 * w.dot(&(self.body.inertia * w))
    }

    /// `Q` of `y`, normalized.
    fn rotation(&self) -> UnitQuaternion<f64> {
        let y = &self.y;
        UnitQuaternion::new_normalize(Quaternion::new(y[9], y[6], y[7], y[8]))
    }

    /// `P = m v_c`, `L_o = (p_c − o) × P + R I ω` about the simulator's origin `o`.
    pub(super) fn momentum(&self) -> (Vector3<f64>, Vector3<f64>) {
        let y = &self.y;
        let (pc, vc, w) = (y.fixed_rows::<3>(0), y.fixed_rows::<3>(3), y.fixed_rows::<3>(10));
        let p = vc * self.body.mass;
        (p, pc.cross(&p) + self.rotation() * (self.body.inertia * w))
    }

    /// Pose and twist of the payload frame, and the CoM (world, `origin` added).
    pub(super) fn state(&self, origin: &Vector3<f64>) -> PayloadState {
        let y = &self.y;
        let pc: Vector3<f64> = origin + y.fixed_rows::<3>(0);
        let vc: Vector3<f64> = y.fixed_rows::<3>(3).into_owned();
        let r = self.rotation();
        let c = r * self.body.com;
        let omega = r * y.fixed_rows::<3>(10).into_owned();
        let v0 = vc - omega.cross(&c);
        PayloadState { position: pc - c, orientation: [y[6], y[7], y[8], y[9]], twist: Vector6::new(v0.x, v0.y, v0.z, omega.x, omega.y, omega.z), com: pc }
    }

    /// One RK4 step of length `h` of the free rigid body under gravity `g`: `ṗ_c = v_c`,
    /// `v̇_c = g`, `Q̇ = ½ Q ⊗ (0, ω)`, `ω̇ = I⁺(−ω × I ω)` (Euler, payload axes), then `|Q| = 1`.
    pub(super) fn advance(&mut self, g: Vector3<f64>, h: f64) {
        let Body { inertia, inertia_pinv, .. } = self.body;
        let f = |y: &SVector<f64, 13>| {
            let mut d = SVector::<f64, 13>::zeros();
            let w: Vector3<f64> = y.fixed_rows::<3>(10).into_owned();
            d.fixed_rows_mut::<3>(0).copy_from(&y.fixed_rows::<3>(3));
            d.fixed_rows_mut::<3>(3).copy_from(&g);
            let q = Quaternion::new(y[9], y[6], y[7], y[8]);
            d.fixed_rows_mut::<4>(6).copy_from(&quaternion_rate(&q, w).coords);
            d.fixed_rows_mut::<3>(10).copy_from(&(inertia_pinv * (-w.cross(&(inertia * w)))));
            d
        };
        let y0 = &self.y;
        let k1 = f(y0);
        let k2 = f(&(y0 + k1 * (0.5 * h)));
        let k3 = f(&(y0 + k2 * (0.5 * h)));
        let k4 = f(&(y0 + k3 * h));
        let mut y = y0 + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        let mut q = y.fixed_rows_mut::<4>(6);
        let norm = q.norm();
        q /= norm;
        self.y = y;
    }
}
