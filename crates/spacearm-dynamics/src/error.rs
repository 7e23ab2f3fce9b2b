//! Errors of the dynamics algorithms: every one names the argument or element at fault.

use spacearm_model::{ErrorKind, ModelError};
use thiserror::Error;

/// Why a dynamics call failed. Every variant names the argument (by its API name) or the
/// quantity at fault; [`DynamicsError::kind`] sorts them into the [`ErrorKind`]s that Python
/// and C map to exception classes and status codes.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum DynamicsError {
    /// A slice argument has the wrong number of entries (`q` needs `nq`, `qd`/`tau` need `nv`).
    #[error("{arg} has length {got}, expected {expected}")]
    WrongLength {
        /// The argument's API name (`"q"`, `"qd"`, `"tau"`, ...).
        arg: &'static str,
        /// The length the model requires.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// An input entry is NaN or infinite.
    #[error("{arg}[{index}] is not finite ({value})")]
    NonFinite {
        /// The argument's API name.
        arg: &'static str,
        /// The first non-finite entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A scalar argument is outside its domain (a step `dt ≤ 0`, a negative duration, ...).
    #[error("{argument} is {value}; it must be {expected}")]
    OutOfDomain {
        /// The argument's API name (`"dt"`, `"duration"`, `"record_every"`, ...).
        argument: &'static str,
        /// The value given.
        value: f64,
        /// The domain, in words (`"finite and > 0"`).
        expected: &'static str,
    },
    /// A [`FrameId`](spacearm_model::FrameId) past the model's last frame.
    #[error("frame id {0} is out of range for this model")]
    BadFrameId(usize),
    /// The [`Data`](crate::Data) was made for another model (compared by
    /// [`ModelId`](spacearm_model::ModelId), not by sizes).
    #[error("this Data was made for another model ({data_model}), not for model {model}; make one with model.data()")]
    DataMismatch {
        /// The identity of the model the data was made for.
        data_model: String,
        /// The identity of the model passed.
        model: String,
    },
    /// A matrix that must be symmetric positive definite is not, to working precision (the
    /// articulated inertia, `H_b`, `H*`, the task-space inertia `Λ⁻¹`, a total mass of zero).
    #[error("{what} is not positive definite (pivot {pivot} is {value:e}); {hint}")]
    NotPositiveDefinite {
        /// The matrix, in the terms of `docs/theory.md` (`"H*"`, `"the articulated inertia of joint 'j3'"`).
        what: &'static str,
        /// The Cholesky pivot that failed (0-based).
        pivot: usize,
        /// That pivot's value (or the smallest singular value, for a rank test).
        value: f64,
        /// The likely cause and what to do.
        hint: &'static str,
    },
    /// A task row index past 5 (rows are `vx vy vz wx wy wz`).
    #[error("task row {0} is out of range (rows are 0..6: vx vy vz wx wy wz)")]
    BadTaskRow(usize),
    /// A base pose with a non-finite entry or a quaternion that is not unit (within 1e-9).
    #[error("base pose is not valid: {0}")]
    BadBasePose(String),
    /// A free-flying quantity (`J*`, `H*`, the base twist) was asked of a fixed-base model.
    #[error("{what} needs a floating base (Base::Floating); this model's base is fixed")]
    FixedBase {
        /// The quantity asked for.
        what: &'static str,
    },
    /// A payload field is not physical (negative or non-finite mass, an inertia that is not
    /// positive semidefinite, a CoM that is not finite).
    #[error("payload {field}: {reason}")]
    BadPayload {
        /// The field (`"mass"`, `"com"`, `"inertia"`).
        field: &'static str,
        /// What is wrong with it, values included.
        reason: String,
    },
    /// A simulation event is not valid (a contact's normal or friction, a lock's joint, a
    /// capture's target or trigger): `field` names it, `reason` says which one and why.
    #[error("simulation event {field}: {reason}")]
    BadEvent {
        /// The field (`"normal"`, `"mu"`, `"joint"`, `"trigger"`, ...).
        field: &'static str,
        /// Which event and what is wrong, values included.
        reason: String,
    },
    /// Finite inputs gave a non-finite result: they are too large for double precision (e.g.
    /// rates of 1e155 rad/s square to infinity in the Coriolis terms).
    #[error("{what} is not finite (entry {index} is {value}): the inputs are too large for double precision")]
    NonFiniteResult {
        /// The output quantity.
        what: &'static str,
        /// Its first non-finite entry.
        index: usize,
        /// That entry's value.
        value: f64,
    },
    /// The simulated state stopped being finite (torques too large for the step, an unstable
    /// torque law): `time` is when it was met (an RK4 stage time inside the step that failed).
    #[error("the simulation diverged at t = {time} s ({what} is not finite: entry {index} is {value}); reduce dt or the torques")]
    Diverged {
        /// The time (s) at which the state stopped being finite.
        time: f64,
        /// The state part (`"the state [p_b, Q_b, q, V_b, q̇]"` or `"the accelerations ν̇"`).
        what: &'static str,
        /// Its first non-finite entry.
        index: usize,
        /// That entry's value.
        value: f64,
    },
    /// An allocation sized by the arguments was refused (`bytes` requested for `what`).
    #[error("{what} needs {bytes} bytes, which could not be allocated")]
    OutOfMemory {
        /// What the memory was for (`"the trajectory of 10⁹ samples (...)"`).
        what: String,
        /// The size requested, in bytes.
        bytes: u128,
    },
    /// The model was refused (building it from a description, a URDF or JSON).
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
            | E::BadPayload { .. }
            | E::BadEvent { .. } => ErrorKind::InvalidInput,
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
