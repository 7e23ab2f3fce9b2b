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
    /// base-acceleration bound, deceleration or its time) or an approach direction is zero
    /// (`value` is then its norm).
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
    /// Nothing to start from: `starts = 0` random starts and no start posture.
    #[error("starts is 0 and no start posture was given: nothing to optimize from (give starts >= 1 or a start posture)")]
    NoStarts,

    /// A target orientation is not a rotation matrix: not orthonormal, or a reflection.
    #[error("{argument} is not a rotation matrix: max |RᵀR − I| = {orthonormality_error:e} (must be below 1e-9) and det R = {determinant} (must be +1)")]
    NotRotation {
        /// The parameter, e.g. `"hand_pose.orientation"`.
        argument: &'static str,
        /// The largest entry of `|RᵀR − I|`.
        orthonormality_error: f64,
        /// `det R`.
        determinant: f64,
    },

    /// A start posture outside the search box of the optimizer: the joint's limits, or
    /// `[−π, π]` for a joint without limits.
    #[error("{argument}: joint {joint:?} is at {value}, outside its limits [{lower}, {upper}]{note}")]
    OutOfLimits {
        /// The argument, e.g. `"start"` / `"q0"`.
        argument: &'static str,
        /// The joint, by its model name.
        joint: String,
        /// The value given, rad or m.
        value: f64,
        /// The lower bound of the search box.
        lower: f64,
        /// The upper bound of the search box.
        upper: f64,
        /// `" (the joint has no limits: the optimizer searches [−π, π])"` where that applies.
        note: &'static str,
    },

    /// A posture entry is NaN or ±∞.
    #[error("{argument}: joint {joint:?} has the non-finite value {value}")]
    NonFiniteJoint {
        /// The argument, e.g. `"start"` / `"q0"`.
        argument: &'static str,
        /// The joint, by its model name.
        joint: String,
        /// That entry.
        value: f64,
    },

    /// An allocation sized by the input (the number of starts) was refused: more bytes than
    /// the memory available or than `isize::MAX`. Nothing was computed.
    #[error("{what} needs {bytes} bytes, more than can be allocated")]
    OutOfMemory {
        /// What the memory was for, naming the argument, e.g. `"the starts (multistart.starts = 1000000000)"`.
        what: String,
        /// The bytes asked for.
        bytes: u128,
    },

    /// The observer (progress callback) asked to stop ([`std::ops::ControlFlow::Break`]);
    /// nothing is returned.
    #[error("the optimization was cancelled by its observer after {finished} of {total} local solves")]
    Cancelled {
        /// Local solves finished when it stopped.
        finished: usize,
        /// Local solves in all.
        total: usize,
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

/// `Vec::try_reserve_exact` as an [`OptimizeError::OutOfMemory`] naming `what`.
pub(crate) fn try_reserve<T>(v: &mut Vec<T>, n: usize, what: impl FnOnce() -> String) -> Result<()> {
    v.try_reserve_exact(n).map_err(|_| OptimizeError::OutOfMemory { what: what(), bytes: n as u128 * std::mem::size_of::<T>() as u128 })
}

/// Errors unless `bytes` could be allocated now (a probe: allocated and freed at once, nothing
/// touched), for a bound computed from the input before the memory is taken piecewise.
pub(crate) fn check_available(bytes: u128, what: impl FnOnce() -> String) -> Result<()> {
    let oom = |what: String| OptimizeError::OutOfMemory { what, bytes };
    let Ok(n) = usize::try_from(bytes) else { return Err(oom(what())) };
    let mut probe: Vec<u8> = Vec::new();
    probe.try_reserve_exact(n).map_err(|_| oom(what()))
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
            OptimizeError::Shape { .. }
            | OptimizeError::TorqueLimit { .. }
            | OptimizeError::BadParameter { .. }
            | OptimizeError::NotApplicable { .. }
            | OptimizeError::NoStarts
            | OptimizeError::NotRotation { .. }
            | OptimizeError::OutOfLimits { .. } => K::InvalidInput,
            OptimizeError::NonFinite { .. } | OptimizeError::NonFiniteJoint { .. } => K::NonFinite,
            OptimizeError::OutOfMemory { .. } => K::OutOfMemory,
            // Not bad input: the caller stopped it (the Python binding raises the caller's own
            // exception instead); the closest kind for a C status.
            OptimizeError::Cancelled { .. } => K::Solver,
            OptimizeError::Solver(_) => K::Solver,
            OptimizeError::Capability(e) => e.kind(),
            OptimizeError::Dynamics(e) => e.kind(),
            OptimizeError::Model(e) => e.kind(),
        }
    }
}
