//! The one error type of this crate.
//!
//! Every public function validates its inputs and returns one of these instead of panicking or
//! returning NaN. Messages name the offending argument (by its Rust name), the joint or entry, and
//! what was expected.

use crate::task::{TaskAxes, TaskAxis};

/// Shorthand for `Result<T, CapabilityError>`.
pub type Result<T, E = CapabilityError> = std::result::Result<T, E>;

/// Why a capability computation was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CapabilityError {
    /// A task-axis name is not one of `vx, vy, vz, wx, wy, wz`.
    #[error("unknown task axis {name:?} (expected one of vx, vy, vz, wx, wy, wz)")]
    UnknownTaskAxis {
        /// The name as given.
        name: String,
    },

    /// A task axis was listed twice.
    #[error("task axis {axis} is listed more than once")]
    DuplicateTaskAxis {
        /// The repeated axis.
        axis: TaskAxis,
    },

    /// A task must select at least one twist component.
    #[error("a task needs at least one axis, got none")]
    EmptyTask,

    /// A matrix or vector has the wrong size.
    #[error("{argument} is {found} but must be {expected}")]
    Shape {
        /// The argument's name, e.g. `"jacobian"`.
        argument: &'static str,
        /// What was passed, e.g. `"3×4"` or `"of length 3"`.
        found: String,
        /// What was expected and why, e.g. `"2×4 (one row per task axis, M = 2)"`.
        expected: String,
    },

    /// An input contains NaN or ±∞.
    #[error("{argument} has a non-finite entry {value} at {position}")]
    NonFinite {
        /// The argument's name.
        argument: &'static str,
        /// Where, e.g. `"index 2"` or `"row 1, column 0"` (0-based).
        position: String,
        /// The offending value.
        value: f64,
    },

    /// A torque limit `τᵢ^lim` (N·m or N) is zero, negative or not finite.
    #[error("torque limit of joint {joint} is {value} (must be finite and > 0)")]
    TorqueLimit {
        /// 0-based joint index.
        joint: usize,
        /// The offending value.
        value: f64,
    },

    /// A torque limit given for a model's joint (the argument `torque_limits`,
    /// [`crate::TorqueLimits::Given`]) is zero, negative or not finite.
    #[error("torque_limits[{index}] (joint '{joint}') is {value}: each torque limit must be finite and > 0 (N·m, or N for a prismatic joint)")]
    GivenTorqueLimit {
        /// 0-based index in `torque_limits` (the model's joint order).
        index: usize,
        /// The joint's name in the model.
        joint: String,
        /// The offending value.
        value: f64,
    },

    /// A torque limit (N·m or N) is positive but below [`crate::TORQUE_LIMIT_RTOL`] (1e-6) times
    /// the largest torque limit of the call. Every set (IME, DME, MFE; fixed and floating base)
    /// refuses it the same way: such a joint can exert practically no torque, the rows of the
    /// normalized map `L⁻¹Q` (docs/theory.md §2.1) then span more decades than the rank test of
    /// [`crate::UNBOUNDED_RTOL`] can resolve, and the answer would be an artefact (`+∞` radii of a
    /// bounded set, or a spurious singularity). Raised for given limits (`torque_limits[index]`,
    /// kind `InvalidInput`), for the model's effort limits (`from_model`, kind `Model`, like
    /// [`CapabilityError::MissingEffortLimit`]) and for the bare `ImeTerms::torque_limits` of
    /// [`crate::ime()`], [`crate::dme()`], [`crate::mfe()`] (no joint name).
    #[error("{}", tiny_limit_message(*index, joint.as_deref(), *value, *largest, *from_model))]
    TorqueLimitTooSmall {
        /// 0-based index in the torque limits (the model's joint order).
        index: usize,
        /// The joint's name in the model, when known.
        joint: Option<String>,
        /// The offending limit.
        value: f64,
        /// The largest torque limit of the same call.
        largest: f64,
        /// The limit is the joint's effort limit in the model (`TorqueLimits::FromModel`).
        from_model: bool,
    },

    /// A payload mass (kg) is zero, negative or not finite.
    #[error("payload mass must be > 0 and finite, got {value}")]
    PayloadMass {
        /// The offending value.
        value: f64,
    },

    /// A matrix that must be symmetric is not (beyond a relative tolerance).
    #[error(
        "{argument} is not symmetric: largest |a_ij - a_ji| is {asymmetry:e}, more than \
         {tolerance:e} (1e-9 times its largest entry)"
    )]
    NotSymmetric {
        /// The argument's name.
        argument: &'static str,
        /// `max |a_ij − a_ji|`.
        asymmetry: f64,
        /// The tolerance it was compared with.
        tolerance: f64,
    },

    /// A matrix that must be symmetric positive definite is not.
    #[error("{argument} is not positive definite")]
    NotPositiveDefinite {
        /// The argument's name.
        argument: &'static str,
    },

    /// The payload's inertia on the task axes, `M_p` (Eq. 6; for a model, the payload's spatial
    /// inertia seen on the task axes, docs/theory.md §4.3, §4.5), is not positive definite: the
    /// payload resists no acceleration along some task direction, so `M_p⁻¹` in
    /// `Q = Jᵀ (I + Λ M_p⁻¹)` (Eq. 10) does not exist. Typically a point mass (no rotational
    /// inertia) on a moment axis: give the payload a rotational inertia, or ask force axes only.
    #[error(
        "payload: its inertia on the task axes{} is not positive definite (a point mass has no rotational inertia: give the \
         payload an inertia, or ask force axes only, e.g. [vx, vy, vz])",
        on_axes(axes)
    )]
    PayloadNotInvertibleOnAxes {
        /// The task axes, when known (`None` for a bare [`crate::PayloadInertia::Matrix`] of
        /// [`crate::ime()`], whose rows are the caller's).
        axes: Option<TaskAxes>,
    },

    /// The payload is so heavy that its spatial inertia overflows `f64` (entries above about
    /// 1.8e308; no smaller finite mass is refused: a very heavy payload tends to the MFE).
    #[error("payload: mass {mass:e} kg is too large: its spatial inertia overflows (entries beyond 1.8e308)")]
    PayloadTooLarge {
        /// The payload's mass (kg).
        mass: f64,
    },

    /// The Jacobian does not have full row rank (a singular posture, or fewer joints than task
    /// axes), so the operational-space inertia `Λ = (J M⁻¹ Jᵀ)⁻¹` of Eq. 11 does not exist.
    #[error(
        "jacobian is singular: numerical rank {rank} but the task has {task_dim} axes \
         (singular posture or fewer joints than task axes), so Λ = (J M⁻¹ Jᵀ)⁻¹ does not exist"
    )]
    SingularJacobian {
        /// Numerical rank found (see [`crate::SINGULAR_JACOBIAN_RTOL`]).
        rank: usize,
        /// The task dimension `M` (rows of the Jacobian).
        task_dim: usize,
    },

    /// A direction vector is zero, so it defines no direction.
    #[error("{argument} is the zero vector, which defines no direction")]
    ZeroDirection {
        /// The argument's name.
        argument: &'static str,
    },

    /// An intermediate result overflowed or a decomposition did not converge (inputs with
    /// extreme magnitudes, around 1e150 and beyond).
    #[error("numerical failure while computing {what}: inputs too large or too ill-conditioned")]
    Numerical {
        /// What was being computed.
        what: &'static str,
    },

    /// The box section `{F : −τ^lim ≤ Q F + b ≤ τ^lim}` of [`crate::Polytope::box_section`]
    /// (docs/theory.md §7) is unbounded: `q` has numerical rank below the task dimension (see
    /// [`crate::polytope::RANK_RTOL`]), so every `F` in its null space moves freely.
    #[error(
        "q has numerical rank {rank} but the task has {task_dim} axes: the box section \
         {{F : |Q F + b| ≤ τ^lim}} is unbounded along the null space of q"
    )]
    UnboundedSection {
        /// Numerical rank of `q`.
        rank: usize,
        /// The task dimension `M` (columns of `q`).
        task_dim: usize,
    },

    /// An exact polytope would take more work than the enumeration of [`crate::polytope`] is
    /// made for (e.g. more than [`crate::polytope::SUBSET_LIMIT`] row subsets of a box section).
    #[error("{what}: {count} exceeds the limit of {limit} of the exact enumeration")]
    PolytopeTooLarge {
        /// What was counted, e.g. `"row subsets C(N, M) of the box section"`.
        what: &'static str,
        /// How many there are.
        count: usize,
        /// The largest number accepted.
        limit: usize,
    },

    /// A joint of the model has no usable effort limit and none was given.
    #[error("joint '{joint}' has effort limit {value} in the model (must be finite and > 0); pass torque limits explicitly")]
    MissingEffortLimit {
        /// The joint's name.
        joint: String,
        /// Its effort limit in the model.
        value: f64,
    },

    /// A fixed-base function was given a floating-base model.
    #[error("this function is for a fixed-base model; use the free-flying quantities for a floating base")]
    FloatingBase,

    /// The dynamics layer refused its input (bad q, frame, data).
    #[error(transparent)]
    Dynamics(#[from] spacearm_dynamics::DynamicsError),

    /// A model lookup failed (unknown frame or joint).
    #[error(transparent)]
    Model(#[from] spacearm_model::ModelError),
}

impl CapabilityError {
    /// The [`spacearm_model::ErrorKind`] of this error (every variant classified here).
    pub fn kind(&self) -> spacearm_model::ErrorKind {
        use CapabilityError as E;
        use spacearm_model::ErrorKind as K;
        match self {
            E::UnknownTaskAxis { .. }
            | E::DuplicateTaskAxis { .. }
            | E::EmptyTask
            | E::Shape { .. }
            | E::TorqueLimit { .. }
            | E::GivenTorqueLimit { .. }
            | E::TorqueLimitTooSmall { from_model: false, .. }
            | E::PayloadMass { .. }
            | E::NotSymmetric { .. }
            | E::ZeroDirection { .. }
            | E::PolytopeTooLarge { .. }
            | E::FloatingBase => K::InvalidInput,
            // The model lacks what the call asked of it (pass the limits explicitly).
            E::MissingEffortLimit { .. } | E::TorqueLimitTooSmall { from_model: true, .. } => K::Model,
            E::NonFinite { .. } => K::NonFinite,
            E::NotPositiveDefinite { .. } | E::SingularJacobian { .. } | E::Numerical { .. } => K::Singular,
            // Q is rank-deficient: the bounded set asked for does not exist (as a singular Jacobian).
            E::UnboundedSection { .. } => K::Singular,
            // The payload the caller gave has no inverse on the task axes (as a singular Jacobian: the set does not exist).
            E::PayloadNotInvertibleOnAxes { .. } => K::Singular,
            // The payload is too heavy for a meaningful result.
            E::PayloadTooLarge { .. } => K::InvalidInput,
            E::Dynamics(e) => e.kind(),
            E::Model(e) => e.kind(),
        }
    }
}

/// `" [vx, wz]"` for known axes, `""` otherwise (the message of
/// [`CapabilityError::PayloadNotInvertibleOnAxes`]).
fn on_axes(axes: &Option<TaskAxes>) -> String {
    axes.map(|a| format!(" {a}")).unwrap_or_default()
}

/// The message of [`CapabilityError::TorqueLimitTooSmall`]: the limit by its argument and entry
/// (or the joint's effort limit in the model), the value, and the smallest value accepted.
fn tiny_limit_message(index: usize, joint: Option<&str>, value: f64, largest: f64, from_model: bool) -> String {
    let rtol = crate::TORQUE_LIMIT_RTOL;
    // The smallest limit accepted, to 7 digits without trailing zeros (1e-6 · 100 prints 1e-4).
    let floor = format!("{:.6e}", rtol * largest);
    let floor = match floor.split_once('e') {
        Some((mantissa, exp)) if mantissa.contains('.') => format!("{}e{exp}", mantissa.trim_end_matches('0').trim_end_matches('.')),
        _ => floor,
    };
    if from_model {
        let joint = joint.unwrap_or("?");
        format!(
            "joint '{joint}' has effort limit {value:e} in the model, below {rtol:e} times the largest effort limit ({largest:e}): \
             so small a limit makes every capability set degenerate; pass torque_limits explicitly (each at least {floor})"
        )
    } else {
        let joint = joint.map(|j| format!(" (joint '{j}')")).unwrap_or_default();
        format!(
            "torque_limits[{index}]{joint} is {value:e}, below {rtol:e} times the largest torque limit ({largest:e}): so small a \
             limit makes every capability set degenerate (the joint can exert practically no torque); each limit must be at least {floor}"
        )
    }
}
