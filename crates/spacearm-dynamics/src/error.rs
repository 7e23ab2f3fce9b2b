//! Errors of the dynamics algorithms: every one names the argument or element at fault.

use spacearm_model::{ErrorKind, ModelError};
use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum DynamicsError {
    #[error("{arg} has length {got}, expected {expected}")]
    WrongLength { arg: &'static str, expected: usize, got: usize },
    #[error("{arg}[{index}] is not finite ({value})")]
    NonFinite { arg: &'static str, index: usize, value: f64 },
    #[error("{argument} is {value}; it must be {expected}")]
    OutOfDomain { argument: &'static str, value: f64, expected: &'static str },
    #[error("frame id {0} is out of range for this model")]
    BadFrameId(usize),
    #[error("this Data was made for another model ({data_model}), not for model {model}; make one with model.data()")]
    DataMismatch { data_model: String, model: String },
    #[error("{what} is not positive definite (pivot {pivot} is {value:e}); {hint}")]
    NotPositiveDefinite { what: &'static str, pivot: usize, value: f64, hint: &'static str },
    #[error("task row {0} is out of range (rows are 0..6: vx vy vz wx wy wz)")]
    BadTaskRow(usize),
    #[error("base pose is not valid: {0}")]
    BadBasePose(String),
    #[error("{what} needs a floating base (Base::Floating); this model's base is fixed")]
    FixedBase { what: &'static str },
    #[error("payload {field}: {reason}")]
    BadPayload { field: &'static str, reason: String },
    #[error("{what} is not finite (entry {index} is {value}): the inputs are too large for double precision")]
    NonFiniteResult { what: &'static str, index: usize, value: f64 },
    /// The simulated state stopped being finite (torques too large for the step, an unstable
    /// torque law): `time` is when it was met (an RK4 stage time inside the step that failed).
    #[error("the simulation diverged at t = {time} s ({what} is not finite: entry {index} is {value}); reduce dt or the torques")]
    Diverged { time: f64, what: &'static str, index: usize, value: f64 },
    /// An allocation sized by the arguments was refused (`bytes` requested for `what`).
    #[error("{what} needs {bytes} bytes, which could not be allocated")]
    OutOfMemory { what: String, bytes: u128 },
    #[error(transparent)]
    Model(#[from] ModelError),
}

impl DynamicsError {
    /// The [`ErrorKind`] of this error (every variant classified here, at compile time).
    pub fn kind(&self) -> ErrorKind {
        use DynamicsError as E;
        match self {
            E::WrongLength { .. }
            | E::OutOfDomain { .. }
            | E::BadFrameId(_)
            | E::DataMismatch { .. }
            | E::BadTaskRow(_)
            | E::BadBasePose(_)
            | E::FixedBase { .. }
            | E::BadPayload { .. } => ErrorKind::InvalidInput,
            E::NonFinite { .. } | E::Diverged { .. } => ErrorKind::NonFinite,
            E::OutOfMemory { .. } => ErrorKind::OutOfMemory,
            E::NotPositiveDefinite { .. } | E::NonFiniteResult { .. } => ErrorKind::Singular,
            E::Model(e) => e.kind(),
        }
    }
}

/// Checks that `x` has `expected` entries, all finite.
pub(crate) fn check_vector(arg: &'static str, x: &[f64], expected: usize) -> Result<(), DynamicsError> {
    if x.len() != expected {
        return Err(DynamicsError::WrongLength { arg, expected, got: x.len() });
    }
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(DynamicsError::NonFinite { arg, index, value: x[index] }),
        None => Ok(()),
    }
}

/// Checks that an algorithm's output is finite: finite inputs can still overflow (e.g. `|ν| ~ 1e155`
/// squares to infinity in the Coriolis terms), and a non-finite result is never reported as success.
pub(crate) fn check_result<'a>(what: &'static str, x: impl IntoIterator<Item = &'a f64>) -> Result<(), DynamicsError> {
    match x.into_iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((index, &value)) => Err(DynamicsError::NonFiniteResult { what, index, value }),
        None => Ok(()),
    }
}

/// [`check_result`] of a slice: a branch-free scan first (the compiler vectorizes it), the
/// position only on failure.
pub(crate) fn check_result_slice(what: &'static str, x: &[f64]) -> Result<(), DynamicsError> {
    if crate::linalg::all_finite(x) { Ok(()) } else { check_result(what, x) }
}
