//! Rust errors as Python exceptions (docs/python.md): bad arguments are `ValueError`, a model
//! that cannot be built is `spacearm.ModelError`, a posture where a quantity does not exist
//! (singular Jacobian, a mass matrix that is not positive definite) is `spacearm.SingularError`,
//! a subclass of `ValueError`.

use pyo3::exceptions::{PyException, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use spacearm::capability::CapabilityError;
use spacearm::dynamics::DynamicsError;
use spacearm::model::{ErrorKind, ModelError as RustModelError};

pyo3::create_exception!(
    spacearm,
    ModelError,
    PyException,
    "A model that cannot be built: a URDF that does not parse, a missing or duplicate link, a \
     non-physical inertia, ... The message names the element at fault."
);

pyo3::create_exception!(
    spacearm,
    SingularError,
    PyValueError,
    "The quantity asked for does not exist at this posture: a singular Jacobian (J M^-1 J^T not \
     invertible), a mass matrix or generalized inertia that is not positive definite (a massless \
     moving body), ... A subclass of ValueError."
);

pyo3::create_exception!(
    spacearm,
    NonFiniteError,
    PyValueError,
    "An argument holds NaN or an infinity; the message names it and the entry. A subclass of \
     ValueError."
);

pyo3::create_exception!(
    spacearm,
    SolverError,
    PyRuntimeError,
    "A numerical solver (the optimizer's conic solver) failed to run. An infeasible problem is \
     not an error but a status of the result. A subclass of RuntimeError."
);

pyo3::create_exception!(
    spacearm,
    ScenarioError,
    PyValueError,
    "A scenario file that cannot be loaded (docs/scenarios.md): an unknown key, a wrong type, \
     a value out of range, a missing URDF or frame. `.key` is the dotted key at fault \
     (`sampling.x.count`), `.line` its 1-based line (None where unknown); the message reads \
     `file:line: key: what`. A subclass of ValueError."
);

/// The Python exception of an [`ErrorKind`], one to one (the classification of every Rust
/// variant is the crates' own `kind()`, never the message text).
pub(crate) fn kind_error(kind: ErrorKind, msg: String) -> PyErr {
    match kind {
        ErrorKind::InvalidInput => PyValueError::new_err(msg),
        ErrorKind::NonFinite => NonFiniteError::new_err(msg),
        ErrorKind::Model => ModelError::new_err(msg),
        ErrorKind::Singular => SingularError::new_err(msg),
        ErrorKind::Solver => SolverError::new_err(msg),
        ErrorKind::OutOfMemory => pyo3::exceptions::PyMemoryError::new_err(msg),
    }
}

/// `ValueError("{arg}: {msg}")`.
pub(crate) fn value_error(arg: &str, msg: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{arg}: {msg}"))
}

/// A model-loading error: `spacearm.ModelError`, or `MemoryError` for input refused as too
/// large (`ErrorKind::OutOfMemory`, e.g. a URDF above `MAX_URDF_BYTES`).
pub(crate) fn model_error(e: RustModelError) -> PyErr {
    kind_error(e.kind(), e.to_string())
}

/// An error of a dynamics algorithm (inputs are checked before the call, so these are rare).
pub(crate) fn dynamics_error(e: DynamicsError) -> PyErr {
    let msg = e.to_string();
    match e {
        DynamicsError::NotPositiveDefinite { .. } => SingularError::new_err(msg),
        DynamicsError::DataMismatch { .. } => PyRuntimeError::new_err(msg),
        _ => PyValueError::new_err(msg),
    }
}

/// An error of a capability computation, mapped by its variant: the payload's inertia on the
/// task axes (`CapabilityError::PayloadNotInvertibleOnAxes`, the caller's input) is a
/// `ValueError` naming `payload` with the way out; a computed matrix that is not positive
/// definite, a singular Jacobian or a numerical failure means the set does not exist at this
/// posture (`SingularError`); anything else by its kind (a bad argument is a `ValueError`).
pub(crate) fn capability_error(e: CapabilityError) -> PyErr {
    match e {
        CapabilityError::PayloadNotInvertibleOnAxes { axes } => value_error(
            "payload",
            format!(
                "its inertia on the task axes{} is not positive definite (a point mass has no rotational inertia: give the \
                 Payload an inertia, or ask force axes only, e.g. axes=[\"vx\", \"vy\", \"vz\"])",
                axes.map(|a| format!(" {a}")).unwrap_or_default()
            ),
        ),
        CapabilityError::GivenTorqueLimit { index, joint, value } => {
            value_error("torque_limits", format!("entry [{index}] (joint '{joint}') is {value}; limits must be finite and > 0"))
        }
        // A positive limit below TORQUE_LIMIT_RTOL times the largest: the Rust message names
        // `torque_limits[i]` and the joint (ValueError), or the joint's effort limit in the model
        // (`from_model`: spacearm.ModelError, pass torque_limits); the same for ime, dme, mfe.
        e @ CapabilityError::TorqueLimitTooSmall { .. } => kind_error(e.kind(), e.to_string()),
        other => kind_error(other.kind(), other.to_string()),
    }
}

/// An error that can cross threads (batch calls) and become a `PyErr` afterwards.
#[derive(Debug, Clone)]
pub(crate) enum Error {
    Dynamics(DynamicsError),
    Capability(CapabilityError),
    /// A broken invariant of these bindings (a bug), raised as RuntimeError.
    Internal(&'static str),
}

impl From<DynamicsError> for Error {
    fn from(e: DynamicsError) -> Self {
        Error::Dynamics(e)
    }
}

impl From<CapabilityError> for Error {
    fn from(e: CapabilityError) -> Self {
        Error::Capability(e)
    }
}

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        match e {
            Error::Dynamics(d) => dynamics_error(d),
            Error::Capability(c) => capability_error(c),
            Error::Internal(what) => PyRuntimeError::new_err(format!("internal error in spacearm: {what}")),
        }
    }
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::Dynamics(d) => d.fmt(f),
            Error::Capability(c) => c.fmt(f),
            Error::Internal(what) => what.fmt(f),
        }
    }
}
