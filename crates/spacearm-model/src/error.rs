//! Errors raised while building or loading a [`crate::Model`]. Every variant names the element at fault.

use thiserror::Error;

/// A model that cannot be built, with the offending link, joint or value named.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The URDF text is not well-formed XML or not a URDF document, or is nested deeper than
    /// [`crate::urdf::MAX_XML_DEPTH`]; holds the parser's message.
    #[error("URDF could not be parsed: {0}")]
    UrdfParse(String),
    /// A URDF element is missing, repeated, or not supported (`<mimic>`, a revolute joint without
    /// `<limit>`, a `<mass>` without `value`, ...). `at` names it, e.g. `"joint 'j1'"`, `"link
    /// 'arm' <inertial>"`.
    #[error("URDF {at} {message}")]
    UrdfElement {
        /// The element: the link or joint by name, then the child elements down to it.
        at: String,
        /// What is wrong, e.g. `"has <mimic> (coupled joints are not supported)"`.
        message: String,
    },
    /// A URDF attribute that does not read completely as what it must hold (e.g. `xyz="0.3 0,5
    /// 0.2"` is not 3 numbers): nothing is dropped or guessed.
    #[error("URDF {at}: {attribute}=\"{text}\" is not {expected}")]
    UrdfValue {
        /// The element, e.g. `"joint 'j1' <origin>"`.
        at: String,
        /// The attribute, e.g. `"xyz"`.
        attribute: String,
        /// The text given (cut after 80 bytes).
        text: String,
        /// What it must be, e.g. `"3 numbers (x y z, m)"`.
        expected: &'static str,
    },
    /// Input larger than spacearm accepts (a URDF above [`crate::urdf::MAX_URDF_BYTES`]): refused
    /// before the memory for it is taken. Its kind is [`ErrorKind::OutOfMemory`].
    #[error("{what}: {bytes} bytes is more than spacearm accepts")]
    OutOfMemory {
        /// What was refused, with the limit that applies.
        what: &'static str,
        /// Its size, bytes.
        bytes: u128,
    },
    /// [`crate::Model::from_urdf_file`] could not read the file.
    #[error("could not read URDF file '{path}': {message}")]
    Io {
        /// The path as given.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// [`crate::Model::from_json`] got text that is not JSON or not the model's JSON form;
    /// holds serde_json's message.
    #[error("JSON model could not be parsed: {0}")]
    Json(String),
    /// The description has no links.
    #[error("the model has no links")]
    Empty,
    /// The robot, a link or a joint has an empty name.
    #[error("{element} has an empty name")]
    EmptyName {
        /// Which one: `"the robot"`, `"a link"` or `"a joint"`.
        element: &'static str,
    },
    /// Two links have this name.
    #[error("duplicate link name '{0}'")]
    DuplicateLink(String),
    /// Two joints have this name.
    #[error("duplicate joint name '{0}'")]
    DuplicateJoint(String),
    /// A joint names a parent or child link that is not in the description.
    #[error("joint '{joint}' names {role} link '{link}', which does not exist")]
    MissingLink {
        /// The joint.
        joint: String,
        /// `"parent"` or `"child"`.
        role: &'static str,
        /// The link name that was not found.
        link: String,
    },
    /// A link is the child of two joints: the description is not a tree.
    #[error("link '{link}' is the child of more than one joint: {joints:?}")]
    MultipleParents {
        /// The link.
        link: String,
        /// The first two joints that name it as their child.
        joints: Vec<String>,
    },
    /// More than one link has no parent joint; holds those root links.
    #[error("the model has more than one root link (links with no parent joint): {0:?}; connect them into one tree")]
    MultipleRoots(Vec<String>),
    /// The joints form a closed loop (a joint whose parent is its child included); holds the
    /// links on the loop.
    #[error("the joints form a cycle through links {0:?}; a kinematic tree is required")]
    Cycle(Vec<String>),
    /// A number of a link or joint is NaN or infinite (infinite limits are accepted where they
    /// mean "none": `−∞` below, `+∞` above).
    #[error("{element} '{name}': {field} is not finite ({value})")]
    NonFinite {
        /// `"link"` or `"joint"`.
        element: &'static str,
        /// The link or joint name.
        name: String,
        /// The field, e.g. `"mass"`, `"ixy"`, `"origin roll"`, `"axis x"`, `"lower limit"`.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A link's mass is negative.
    #[error("link '{link}': mass {mass} kg is negative")]
    NegativeMass {
        /// The link.
        link: String,
        /// Its mass, kg.
        mass: f64,
    },
    /// A link of zero mass has a non-zero rotational inertia.
    #[error("link '{link}': mass is 0 kg but its rotational inertia is not zero")]
    InertiaWithoutMass {
        /// The link.
        link: String,
    },
    /// A link's rotational inertia has a negative principal moment beyond
    /// [`crate::validate::INERTIA_REL_TOL`] of their sum.
    #[error("link '{link}': rotational inertia is not positive semidefinite (principal moments {moments:?} kg·m²)")]
    InertiaNotPositive {
        /// The link.
        link: String,
        /// Principal moments about the CoM, ascending, kg·m².
        moments: [f64; 3],
    },
    /// A link's largest principal moment exceeds the sum of the other two (beyond
    /// [`crate::validate::INERTIA_REL_TOL`]): no rigid body has such an inertia.
    #[error("link '{link}': principal moments {moments:?} kg·m² violate the triangle inequality (each must be ≤ the sum of the other two)")]
    InertiaTriangle {
        /// The link.
        link: String,
        /// Principal moments about the CoM, ascending, kg·m².
        moments: [f64; 3],
    },
    /// A link's mass or rotational inertia is beyond
    /// [`crate::validate::MAX_INERTIA_MAGNITUDE`] in magnitude, or a body's merged spatial
    /// inertia (fixed-joint children shifted by the parallel-axis theorem) overflows.
    #[error("link '{link}': {field} {value:e} is beyond {max:e}, the largest magnitude spacearm accepts (later arithmetic would overflow)", max = crate::validate::MAX_INERTIA_MAGNITUDE)]
    InertiaTooLarge {
        /// The link (for a merged body, the link whose frame is the body frame).
        link: String,
        /// `"mass"`, `"rotational inertia"` (its largest entry) or `"merged spatial inertia"`.
        field: &'static str,
        /// The value at fault (kg, kg·m²).
        value: f64,
    },
    /// A moving joint's axis has a norm below 1e-12.
    #[error("joint '{joint}': axis is zero")]
    ZeroAxis {
        /// The joint.
        joint: String,
    },
    /// A moving joint's axis is not of unit norm within [`crate::validate::AXIS_NORM_TOL`].
    #[error("joint '{joint}': axis {axis:?} has norm {norm}, not 1 (within 1e-9); give a unit axis (spacearm does not rescale axes silently)")]
    NonUnitAxis {
        /// The joint.
        joint: String,
        /// The axis as given, joint frame.
        axis: [f64; 3],
        /// Its norm.
        norm: f64,
    },
    /// A floating, planar or spherical joint: only revolute, continuous, prismatic and fixed
    /// joints are supported.
    #[error("joint '{joint}': type '{kind}' is not supported (use revolute, continuous, prismatic or fixed; a floating base is chosen with Base::Floating)")]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its type as URDF writes it, e.g. `"floating"`.
        kind: String,
    },
    /// A revolute or prismatic joint's lower position limit is above its upper one.
    #[error("joint '{joint}': lower limit {lower} is above upper limit {upper}")]
    LimitOrder {
        /// The joint.
        joint: String,
        /// Lower limit, rad or m.
        lower: f64,
        /// Upper limit, rad or m.
        upper: f64,
    },
    /// A velocity or effort limit is negative.
    #[error("joint '{joint}': {field} limit {value} is negative")]
    NegativeLimit {
        /// The joint.
        joint: String,
        /// `"velocity"` or `"effort"`.
        field: &'static str,
        /// The limit, rad/s or m/s (velocity), N·m or N (effort).
        value: f64,
    },
    /// [`crate::Model::frame_id`] found no frame of this name.
    #[error("unknown frame '{name}'; known frames: {known}")]
    UnknownFrame {
        /// The name asked for.
        name: String,
        /// The model's frame names, comma-separated (the first 12, then `…`).
        known: String,
    },
    /// [`crate::Model::joint_index`] found no moving joint of this name (fixed joints are merged
    /// away).
    #[error("unknown joint '{name}'")]
    UnknownJoint {
        /// The name asked for.
        name: String,
    },
    /// [`crate::Model::set_gravity`] (or a JSON model) got a gravity vector with a NaN or
    /// infinite component; holds it, m/s².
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
    /// An allocation whose size comes from the input (a batch, a number of starts, a recorded
    /// trajectory) is larger than the memory available or than `isize::MAX` bytes: refused
    /// before anything is computed, never an abort. C `SA_ERR_OUT_OF_MEMORY`, Python
    /// `MemoryError`.
    OutOfMemory,
}

impl ModelError {
    /// The [`ErrorKind`] of this error: [`ErrorKind::OutOfMemory`] for
    /// [`ModelError::OutOfMemory`], [`ErrorKind::Model`] for every other variant.
    pub fn kind(&self) -> ErrorKind {
        match self {
            ModelError::OutOfMemory { .. } => ErrorKind::OutOfMemory,
            _ => ErrorKind::Model,
        }
    }
}
