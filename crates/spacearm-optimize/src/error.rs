//! The one error type of spacearm-optimize.

/// Why an optimization was refused (bad input). An infeasible task is not an error: it is a
/// status ([`crate::InnerStatus::Infeasible`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum OptimizeError {
    /// A matrix or vector has the wrong size.
    #[error("{argument} is {found} but must be {expected}")]
    Shape { argument: &'static str, found: String, expected: String },

    /// An input contains NaN or ±∞.
    #[error("{argument} has a non-finite entry {value} at index {index}")]
    NonFinite { argument: &'static str, index: usize, value: f64 },

    /// A torque limit (N·m or N) is zero, negative or not finite.
    #[error("torque limit of joint {joint} is {value} (must be finite and > 0)")]
    TorqueLimit { joint: usize, value: f64 },

    /// A bound or tolerance is not a positive finite number.
    #[error("{argument} is {value} (must be finite and > 0)")]
    BadParameter { argument: &'static str, value: f64 },

    /// The interior-point solver rejected the problem data (should not happen after validation).
    #[error("{argument} does not apply here: {reason}")]
    NotApplicable { argument: &'static str, reason: &'static str },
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
