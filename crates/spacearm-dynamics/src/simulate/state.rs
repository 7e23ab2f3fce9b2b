//! The simulated states: the robot's [`State`] and the released payload's [`PayloadState`].

use nalgebra::{DVector, Vector3, Vector6};
use spacearm_model::Model;

use crate::data::Data;
use crate::error::{DynamicsError, check_vector};

/// The mechanical state of a floating-base robot.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Base origin in the world, m.
    pub base_position: Vector3<f64>,
    /// Base orientation (world from base) as a unit quaternion `[x, y, z, w]` (norm 1 within
    /// 1e-9, as [`Data::set_base_pose`]).
    pub base_orientation: [f64; 4],
    /// Base twist `V_b = [v; ω]` (m/s, rad/s) in the base frame at the base origin: the first
    /// 6 entries of `ν` (docs/theory.md §0).
    pub base_twist: Vector6<f64>,
    /// Joint positions, rad (m for prismatic joints), in the model's joint order.
    pub q: DVector<f64>,
    /// Joint velocities `q̇ = φ̇`, rad/s (m/s).
    pub qd: DVector<f64>,
}

impl State {
    /// At rest at the identity base pose, joints at [`Model::neutral`].
    pub fn new(model: &Model) -> Self {
        State {
            base_position: Vector3::zeros(),
            base_orientation: [0.0, 0.0, 0.0, 1.0],
            base_twist: Vector6::zeros(),
            q: DVector::from_vec(model.neutral()),
            qd: DVector::zeros(model.nq()),
        }
    }

    /// `ν = [V_b; q̇]` (length `nv`).
    pub fn generalized_velocity(&self) -> DVector<f64> {
        let mut nu = DVector::zeros(6 + self.qd.len());
        nu.rows_mut(0, 6).copy_from(&self.base_twist);
        nu.rows_mut(6, self.qd.len()).copy_from(&self.qd);
        nu
    }

    /// Sets `data`'s base pose to this state's (see [`Data::set_base_pose`]).
    pub fn set_base_pose_of(&self, data: &mut Data) -> Result<(), DynamicsError> {
        let p = self.base_position;
        data.set_base_pose([p.x, p.y, p.z], self.base_orientation)
    }

    /// Checks lengths against `data`'s model and finiteness, and sets `data`'s base pose (which
    /// checks the quaternion's norm).
    pub(super) fn check(&self, data: &mut Data) -> Result<(), DynamicsError> {
        check_vector("state.q", self.q.as_slice(), data.nq)?;
        check_vector("state.qd", self.qd.as_slice(), data.nq)?;
        check_vector("state.base_position", self.base_position.as_slice(), 3)?;
        check_vector("state.base_twist", self.base_twist.as_slice(), 6)?;
        self.set_base_pose_of(data)
    }
}

/// A released payload: a free rigid body. Its frame is the hand frame it was welded to, carried
/// rigidly from the release on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadState {
    /// The payload frame's origin (the hand point at the release) in the world, m.
    pub position: Vector3<f64>,
    /// The payload frame's orientation (world from payload; the hand's at the release), unit
    /// quaternion `[x, y, z, w]`.
    pub orientation: [f64; 4],
    /// Twist `[v; ω]` world-aligned at the payload frame's origin (like a frame Jacobian's
    /// output, docs/theory.md §0), m/s and rad/s: continuous with the hand's twist at the release.
    pub twist: Vector6<f64>,
    /// The payload's CoM in the world, m: `position + R com` with `R` the payload frame's
    /// rotation and `com` the [`Payload`](crate::Payload)'s hand-frame offset.
    pub com: Vector3<f64>,
}
