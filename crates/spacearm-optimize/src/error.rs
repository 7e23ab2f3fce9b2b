//! The one error type of spacearm-optimize.

/// Why an optimization was refused (bad input). An infeasible task is not an error: it is a
/// status ([`crate::InnerStatus::Infeasible`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum OptimizeError {
    /// A matrix or vector has the wrong size (torque limits or `q0` not one per joint, the
    /// matrices of a [`crate::TorqueProblem`] not matching).
    #[error("{argument} is {found} but must be {expected}")]
    Shape {
        /// The argument, e.g. `"limits"`, `"q0"`, `"a"`.
        argument: &'static str,
        /// Its size, e.g. `"of length 6"` or `"3×7"`.
        found: String,
        /// The size required, and why.
        expected: String,
    },

    /// An input contains NaN or ±∞.
    #[error("{argument} has a non-finite entry {value} at index {index}")]
    NonFinite {
        /// The argument, e.g. `"accel"`, `"q0"`, `"hand_pose.position"`.
        argument: &'static str,
        /// Index of the first non-finite entry (column-major for a matrix).
        index: usize,
        /// That entry.
        value: f64,
    },

    /// A torque limit `τ^lim` of a [`crate::TorqueProblem`] is zero, negative or not finite.
    /// (A [`crate::HandTask`]'s limits are checked when it is made, with
    /// `CapabilityError::MissingEffortLimit` naming the joint.)
    #[error("torque limit of joint {joint} is {value} (must be finite and > 0)")]
    TorqueLimit {
        /// The joint, 0-based.
        joint: usize,
        /// The limit given, N·m or N.
        value: f64,
    },

    /// A bound or tolerance is not a positive finite number (a pose tolerance, `σ_min` bound,
    /// base-acceleration bound, deceleration or its time), an approach direction is zero, or
    /// a target orientation is not a rotation matrix (`value` is then its determinant).
    #[error("{argument} is {value} (must be finite and > 0)")]
    BadParameter {
        /// The parameter, e.g. `"hand_pose.tolerance"`, `"deceleration"`.
        argument: &'static str,
        /// The value given.
        value: f64,
    },

    /// An option that does not apply to this model: a base angular-acceleration bound with a
    /// fixed base.
    #[error("{argument} does not apply here: {reason}")]
    NotApplicable {
        /// The option, e.g. `"base_accel_bound"`.
        argument: &'static str,
        /// Why it does not apply.
        reason: &'static str,
    },
    /// clarabel could not be set up or rejected the problem data, or an SVD did not converge
    /// (should not happen after validation); holds the message. An inner solve that stops
    /// without a solution is [`crate::InnerStatus::SolverFailed`], not an error.
    #[error("clarabel rejected the problem: {0}")]
    Solver(String),

    /// The capability layer refused its input.
    #[error(transparent)]
    Capability(#[from] spacearm_capability::CapabilityError),

    /// The dynamics layer refused its input (bad q, frame, model).
    #[error(transparent)]
    Dynamics(#[from] spacearm_dynamics::DynamicsError),

    /// A model lookup failed (unknown frame or joint).
    #[error(transparent)]
    Model(#[from] spacearm_model::ModelError),
}

/// Shorthand for `Result<T, OptimizeError>`.
pub type Result<T, E = OptimizeError> = std::result::Result<T, E>;

pub(crate) fn check_finite(argument: &'static str, v: &[f64]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(OptimizeError::NonFinite { argument, index, value: v[index] }),
        None => Ok(()),
    }
}

impl OptimizeError {
    /// The [`spacearm_model::ErrorKind`] of this error (every variant classified here).
    pub fn kind(&self) -> spacearm_model::ErrorKind {
        use spacearm_model::ErrorKind as K;
        match self {
            OptimizeError::Shape { .. } | OptimizeError::TorqueLimit { .. } | OptimizeError::BadParameter { .. } | OptimizeError::NotApplicable { .. } => {
                K::InvalidInput
            }
            OptimizeError::NonFinite { .. } => K::NonFinite,
            OptimizeError::Solver(_) => K::Solver,
            OptimizeError::Capability(e) => e.kind(),
            OptimizeError::Dynamics(e) => e.kind(),
            OptimizeError::Model(e) => e.kind(),
        }
    }
}
