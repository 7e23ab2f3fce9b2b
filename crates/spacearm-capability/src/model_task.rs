//! What a capability is asked about on a model: a frame, task axes and torque limits. Shared by
//! [`crate::fixed_base`] and [`crate::free_flying`].

use nalgebra::DVector;
use spacearm_model::{FrameId, Model};

use crate::error::{CapabilityError, Result};
use crate::task::TaskAxes;

/// Where the torque limits `τ^lim` come from.
#[derive(Debug, Clone, PartialEq)]
pub enum TorqueLimits {
    /// The effort limits of the model's joints (URDF `<limit effort>`); a joint without a
    /// finite, positive one is an error naming it.
    FromModel,
    /// One limit per joint (N·m or N), in the model's joint order.
    Given(Vec<f64>),
}

/// What the capability is asked about: a frame of the model, task axes, torque limits.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    pub frame: FrameId,
    pub axes: TaskAxes,
    pub torque_limits: TorqueLimits,
}

impl Task {
    /// All six axes of `frame`, limits from the model.
    pub fn new(frame: FrameId) -> Self {
        Task { frame, axes: TaskAxes::ALL, torque_limits: TorqueLimits::FromModel }
    }
    pub fn axes(mut self, axes: TaskAxes) -> Self {
        self.axes = axes;
        self
    }
    pub fn torque_limits(mut self, limits: TorqueLimits) -> Self {
        self.torque_limits = limits;
        self
    }
}

/// `τ^lim` (one per joint, model order) from `given`, checked: one limit per joint, each finite
/// and > 0 (docs/theory.md §2.1, Eq. 14); errors name the argument `torque_limits`, the entry and
/// its joint, or the joint without an effort limit in the model.
pub(crate) fn torque_limits(model: &Model, given: &TorqueLimits) -> Result<DVector<f64>> {
    match given {
        TorqueLimits::Given(v) => {
            let n = model.nq();
            if v.len() != n {
                return Err(CapabilityError::Shape {
                    argument: "torque_limits",
                    found: format!("of length {}", v.len()),
                    expected: format!("of length {n} (one per joint)"),
                });
            }
            if let Some(index) = v.iter().position(|&t| !(t.is_finite() && t > 0.0)) {
                let joint = model.bodies()[index].joint.name.clone();
                return Err(CapabilityError::GivenTorqueLimit { index, joint, value: v[index] });
            }
            Ok(DVector::from_column_slice(v))
        }
        TorqueLimits::FromModel => {
            for b in model.bodies() {
                let e = b.joint.limits.effort;
                if !(e.is_finite() && e > 0.0) {
                    return Err(CapabilityError::MissingEffortLimit { joint: b.joint.name.clone(), value: e });
                }
            }
            Ok(DVector::from_iterator(model.nq(), model.bodies().iter().map(|b| b.joint.limits.effort)))
        }
    }
}
