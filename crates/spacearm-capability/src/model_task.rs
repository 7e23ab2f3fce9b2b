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
    /// finite, positive one, or with one below [`TORQUE_LIMIT_RTOL`] times the largest, is an
    /// error naming it.
    FromModel,
    /// One limit per joint (N·m or N), in the model's joint order: each finite, > 0 and at
    /// least [`TORQUE_LIMIT_RTOL`] times the largest.
    Given(Vec<f64>),
}

/// What the capability is asked about: a frame of the model, task axes, torque limits.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    /// The hand frame: its origin is the point where the wrench (N, N·m) or the acceleration
    /// (m/s², rad/s²) is taken, in world axes (docs/theory.md §0). An id past the model's
    /// frames is refused ([`CapabilityError::Dynamics`] with `BadFrameId`).
    pub frame: FrameId,
    /// The task rows `M ≤ 6` of `[vx vy vz wx wy wz]`: the dimension and the order of every
    /// ellipsoid's coordinates.
    pub axes: TaskAxes,
    /// `τ^lim`, from the model or given (see [`TorqueLimits`] and [`TORQUE_LIMIT_RTOL`]).
    pub torque_limits: TorqueLimits,
}

impl Task {
    /// All six axes of `frame`, limits from the model.
    pub fn new(frame: FrameId) -> Self {
        Task { frame, axes: TaskAxes::ALL, torque_limits: TorqueLimits::FromModel }
    }
    /// Sets the task axes (builder style).
    pub fn axes(mut self, axes: TaskAxes) -> Self {
        self.axes = axes;
        self
    }
    /// Sets where the torque limits come from (builder style); checked when the task is used
    /// ([`crate::CapabilityRequest::validate`]).
    pub fn torque_limits(mut self, limits: TorqueLimits) -> Self {
        self.torque_limits = limits;
        self
    }
}

/// The smallest torque limit accepted, relative to the largest of the same call: a limit
/// `τᵢ^lim < TORQUE_LIMIT_RTOL · maxⱼ τⱼ^lim` is refused with
/// [`CapabilityError::TorqueLimitTooSmall`] by every capability set (IME, DME, MFE, both
/// variants, fixed and floating base, Rust, Python and C alike).
///
/// Why one rule, and why here: `A = L⁻¹Q` (docs/theory.md §2.1) has its rows scaled by `1/τᵢ^lim`,
/// so a ratio `r` between the limits adds up to `1/r` to the spread of its singular values, on
/// top of the posture's own conditioning (often 10³–10⁶ for six mixed force/moment axes). The
/// ellipsoid decides "unbounded" at [`crate::UNBOUNDED_RTOL`] = 1e-12 of `σ_max`; left to itself
/// a limit of 1e-10 next to 100 N·m gave `+∞` radii to a bounded IME, and nearby values a DME
/// that was singular or not depending on the posture. Limits within a ratio of 10⁶ leave six
/// decades for the posture. The rule is relative (unit-free): scaling every limit by the same
/// factor scales the wrench sets by it and is always accepted.
pub const TORQUE_LIMIT_RTOL: f64 = 1e-6;

/// The first limit below [`TORQUE_LIMIT_RTOL`] times the largest, as `(index, value, largest)`.
/// `limits` are finite and > 0.
pub(crate) fn tiny_limit(limits: &[f64]) -> Option<(usize, f64, f64)> {
    let largest = limits.iter().copied().fold(0.0, f64::max);
    limits.iter().position(|&t| t < TORQUE_LIMIT_RTOL * largest).map(|i| (i, limits[i], largest))
}

/// `τ^lim` (one per joint, model order) from `given`, checked: one limit per joint, each finite
/// and > 0 (docs/theory.md §2.1, Eq. 14) and at least [`TORQUE_LIMIT_RTOL`] times the largest;
/// errors name the argument `torque_limits`, the entry and its joint, or the joint of the model
/// whose effort limit is missing or too small.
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
            if let Some((index, value, largest)) = tiny_limit(v) {
                let joint = Some(model.bodies()[index].joint.name.clone());
                return Err(CapabilityError::TorqueLimitTooSmall { index, joint, value, largest, from_model: false });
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
            let limits = DVector::from_iterator(model.nq(), model.bodies().iter().map(|b| b.joint.limits.effort));
            if let Some((index, value, largest)) = tiny_limit(limits.as_slice()) {
                let joint = Some(model.bodies()[index].joint.name.clone());
                return Err(CapabilityError::TorqueLimitTooSmall { index, joint, value, largest, from_model: true });
            }
            Ok(limits)
        }
    }
}
