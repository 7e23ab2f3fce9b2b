//! Errors raised while building or loading a [`crate::Model`]. Every variant names the element at fault.

use thiserror::Error;

/// A model that cannot be built, with the offending link, joint or value named.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ModelError {
    #[error("URDF could not be parsed: {0}")]
    UrdfParse(String),
    #[error("could not read URDF file '{path}': {message}")]
    Io { path: String, message: String },
    #[error("JSON model could not be parsed: {0}")]
    Json(String),
    #[error("the model has no links")]
    Empty,
    #[error("{element} has an empty name")]
    EmptyName { element: &'static str },
    #[error("duplicate link name '{0}'")]
    DuplicateLink(String),
    #[error("duplicate joint name '{0}'")]
    DuplicateJoint(String),
    #[error("joint '{joint}' names {role} link '{link}', which does not exist")]
    MissingLink { joint: String, role: &'static str, link: String },
    #[error("link '{link}' is the child of more than one joint: {joints:?}")]
    MultipleParents { link: String, joints: Vec<String> },
    #[error("the model has more than one root link (links with no parent joint): {0:?}; connect them into one tree")]
    MultipleRoots(Vec<String>),
    #[error("the joints form a cycle through links {0:?}; a kinematic tree is required")]
    Cycle(Vec<String>),
    #[error("{element} '{name}': {field} is not finite ({value})")]
    NonFinite { element: &'static str, name: String, field: &'static str, value: f64 },
    #[error("link '{link}': mass {mass} kg is negative")]
    NegativeMass { link: String, mass: f64 },
    #[error("link '{link}': mass is 0 kg but its rotational inertia is not zero")]
    InertiaWithoutMass { link: String },
    #[error("link '{link}': rotational inertia is not positive semidefinite (principal moments {moments:?} kg·m²)")]
    InertiaNotPositive { link: String, moments: [f64; 3] },
    #[error("link '{link}': principal moments {moments:?} kg·m² violate the triangle inequality (each must be ≤ the sum of the other two)")]
    InertiaTriangle { link: String, moments: [f64; 3] },
    #[error("joint '{joint}': axis is zero")]
    ZeroAxis { joint: String },
    #[error("joint '{joint}': axis {axis:?} has norm {norm}, not 1 (within 1e-9); give a unit axis (spacearm does not rescale axes silently)")]
    NonUnitAxis { joint: String, axis: [f64; 3], norm: f64 },
    #[error("joint '{joint}': type '{kind}' is not supported (use revolute, continuous, prismatic or fixed; a floating base is chosen with Base::Floating)")]
    UnsupportedJoint { joint: String, kind: String },
    #[error("joint '{joint}': lower limit {lower} is above upper limit {upper}")]
    LimitOrder { joint: String, lower: f64, upper: f64 },
    #[error("joint '{joint}': {field} limit {value} is negative")]
    NegativeLimit { joint: String, field: &'static str, value: f64 },
    #[error("unknown frame '{name}'; known frames: {known}")]
    UnknownFrame { name: String, known: String },
    #[error("unknown joint '{name}'")]
    UnknownJoint { name: String },
    #[error("gravity {0:?} is not finite")]
    BadGravity([f64; 3]),
}

/// The kind of a failure, for every error type of the spacearm crates (`ModelError::kind`,
/// `DynamicsError::kind`, `CapabilityError::kind`, `OptimizeError::kind`): the one taxonomy
/// that the C status codes and the Python exception classes are mapped from, one to one.
/// Reaching an iteration limit or an infeasible problem is not an error but a status of the
/// result (`spacearm_optimize::Status`, `InnerStatus`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// An argument outside its domain: a wrong length or shape, an unknown name or id, a value
    /// out of range (`dt ≤ 0`, a negative torque limit), a `Data` made for another model.
    /// C `SA_ERR_ARGUMENT`, Python `ValueError`.
    InvalidInput,
    /// An argument with a NaN or infinite entry. C `SA_ERR_NON_FINITE`, Python
    /// `spacearm.NonFiniteError` (a `ValueError`).
    NonFinite,
    /// A model that cannot be built: a URDF that does not parse, a broken tree, a non-physical
    /// inertia, an unknown frame or joint name, a joint without the effort limit a call takes
    /// from the model. C `SA_ERR_MODEL`, Python `spacearm.ModelError`.
    Model,
    /// The quantity asked for does not exist at this state: a matrix that must be positive
    /// definite is not, a singular Jacobian, a result too large for double precision.
    /// C `SA_ERR_SINGULAR`, Python `spacearm.SingularError`.
    Singular,
    /// A numerical solver failed to run (not: found the problem infeasible).
    /// C `SA_ERR_SOLVER`, Python `spacearm.SolverError` (a `RuntimeError`).
    Solver,
}

impl ModelError {
    /// The [`ErrorKind`] of this error: every variant is a model error.
    pub fn kind(&self) -> ErrorKind {
        ErrorKind::Model
    }
}
