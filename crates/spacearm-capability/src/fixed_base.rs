//! The capability sets of a fixed-base [`Model`] at one state: gathers `J`, `M`, `C + G` and
//! `J̇q̇` from spacearm-dynamics into [`ImeTerms`] (docs/theory.md §2), then calls [`ime()`], [`dme()`], [`mfe()`].
//!
//! The payload is a [`Payload`] in the hand frame (docs/theory.md §4.3). At a posture with hand
//! rotation `R` (world ← hand) its world-aligned spatial inertia about the hand point is `W`,
//! built from `c = R c_h` and `I_c = R I_h Rᵀ`, and the task-space `M_p` is `W` seen on the task
//! axes with no wrench on the others, `W_tt − W_tn W_nn⁺ W_nt` ([`payload_inertia`]): the same
//! rule as the free-flying `W·S`. So `M_p` depends on the posture.
//!
//! This is the generic path, kept as the independent reference: [`ime_at`], [`dme_at`],
//! [`mfe_at`] and [`polytope_at`] give the sets [`crate::CapabilityWorkspace`] computes for a fixed
//! base by the allocation-free kernel of [`crate::ImeWorkspace`] (equal to rounding,
//! `tests/fixed_kernel.rs`), allocating per call; [`ime_terms`] and [`payload_inertia`] expose
//! its two halves.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector6};
use spacearm_dynamics::{Data, Payload, crba, frame_jacobian, frame_jdot_qdot, frame_placement, gravity_torques, nonlinear_effects};
use spacearm_model::Model;

use crate::ellipsoid::Ellipsoid;
use crate::error::{CapabilityError, Result};
use crate::free_flying::effective_payload_on_axes;
use crate::model_task::torque_limits;
pub use crate::model_task::{Task, TorqueLimits};
use crate::polytope::Polytope;
use crate::request::CapabilitySet;
use crate::task::TaskAxes;
use crate::terms::{ImeTerms, PayloadInertia};
use crate::variant::ImeVariant;
use crate::{dme, ime, mfe};

/// The task rows of `task.frame`'s world-aligned Jacobian at `q`.
pub(crate) fn task_jacobian(model: &Model, data: &mut Data, q: &[f64], task: &Task) -> Result<DMatrix<f64>> {
    let j6 = frame_jacobian(model, data, q, task.frame)?;
    task.axes.select_rows(&DMatrix::from_column_slice(6, j6.ncols(), j6.as_slice()))
}

/// The [`ImeTerms`] of a fixed-base arm at `(q, q̇)` with the data's gravity: `bias = C + G`,
/// `J̇q̇`, the payload's gravity `a_grav` on the linear task rows. At rest with zero gravity
/// (`model.set_gravity(0)`, `qd = 0`) the bias vanishes and the IME is Eq. 18 exactly.
pub fn ime_terms(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], task: &Task) -> Result<ImeTerms> {
    if model.is_floating() {
        return Err(CapabilityError::FloatingBase);
    }
    let torque_limits = torque_limits(model, &task.torque_limits)?;
    let bias = DVector::from_column_slice(nonlinear_effects(model, data, q, qd)?.as_slice());
    let jdot = frame_jdot_qdot(model, data, q, qd, task.frame)?;
    let mass_matrix: DMatrix<f64> = crba(model, data, q)?.clone();
    let jacobian = task_jacobian(model, data, q, task)?;
    let g = model.gravity();
    let gravity = task.axes.select(&Vector6::new(g.x, g.y, g.z, 0.0, 0.0, 0.0));
    Ok(ImeTerms { jacobian, mass_matrix, bias, jdot_qdot: task.axes.select(&jdot), gravity, torque_limits })
}

/// `W` of the hand-frame `payload` in world axes at hand rotation `hand_rotation` (world ←
/// hand): `c = R c_h`, `I_c = R I_h Rᵀ` (docs/theory.md §4.3). The one place the fixed base
/// rotates a payload.
fn world_spatial_inertia(payload: &Payload, hand_rotation: &Matrix3<f64>) -> Result<Matrix6<f64>> {
    Ok(payload.spatial_inertia_world(hand_rotation))
}

/// `M_p` on `axes` of the hand-frame `payload` at hand rotation `hand_rotation` (world ← hand,
/// e.g. `frame_placement(..).rot`): the world-aligned `W` (docs/theory.md §4.3) seen on the task
/// axes with no wrench on the others, `W_tt − W_tn W_nn⁺ W_nt`
/// ([`effective_payload_on_axes`]). Exactly `m·I` comes back as [`PayloadInertia::Mass`] (a
/// point mass on force axes), anything else as [`PayloadInertia::Matrix`]; a point mass on a
/// moment axis gives a singular `M_p`, which [`ime()`] refuses (`NotPositiveDefinite` naming
/// `payload`).
pub fn payload_inertia(payload: &Payload, hand_rotation: &Matrix3<f64>, axes: &TaskAxes) -> Result<PayloadInertia> {
    let mp = effective_payload_on_axes(&world_spatial_inertia(payload, hand_rotation)?, axes)?;
    let m = payload.mass();
    let is_mass = (0..mp.nrows()).all(|r| (0..mp.ncols()).all(|c| mp[(r, c)] == if r == c { m } else { 0.0 }));
    Ok(if is_mass { PayloadInertia::Mass(m) } else { PayloadInertia::Matrix(mp) })
}

/// [`payload_inertia`] at joint positions `q`: the hand rotation of `task.frame` there.
pub fn payload_inertia_at(model: &Model, data: &mut Data, q: &[f64], task: &Task, payload: &Payload) -> Result<PayloadInertia> {
    let rotation = frame_placement(model, data, q, task.frame)?.rot;
    payload_inertia(payload, &rotation, &task.axes)
}

/// The set `set` of a fixed-base arm at `(q, q̇)` by the generic path (the reference of the
/// kernel behind [`crate::CapabilityWorkspace`]).
pub(crate) fn evaluate(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], task: &Task, set: &CapabilitySet, variant: ImeVariant) -> Result<Ellipsoid> {
    match set {
        CapabilitySet::Ime(payload) => {
            let terms = ime_terms(model, data, q, qd, task)?;
            ime(&terms, &payload_inertia_at(model, data, q, task, payload)?, variant).map_err(|e| match e {
                // The rows of M_p are the task's axes: name them.
                CapabilityError::PayloadNotInvertibleOnAxes { axes: None } => CapabilityError::PayloadNotInvertibleOnAxes { axes: Some(task.axes) },
                other => other,
            })
        }
        CapabilitySet::Dme => dme(&ime_terms(model, data, q, qd, task)?, variant),
        CapabilitySet::Mfe => mfe_static(model, data, q, task, variant),
    }
}

/// The IME (docs/theory.md §2.1) of a fixed-base arm at `(q, q̇)` carrying `payload` (hand frame,
/// docs/theory.md §4.3) at `task.frame`, with the data's gravity. Wrenches in N, N·m.
///
/// The generic path (it allocates): for repeated calls keep a [`crate::CapabilityWorkspace`],
/// whose kernel gives the same set allocation-free.
pub fn ime_at(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], task: &Task, payload: &Payload, variant: ImeVariant) -> Result<Ellipsoid> {
    evaluate(model, data, q, qd, task, &CapabilitySet::Ime(*payload), variant)
}

/// The DME (Eq. 20) at `(q, q̇)`, accelerations in m/s² and rad/s².
pub fn dme_at(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], task: &Task, variant: ImeVariant) -> Result<Ellipsoid> {
    evaluate(model, data, q, qd, task, &CapabilitySet::Dme, variant)
}

/// The MFE (Eq. 21) at `q`, holding the arm static against the data's gravity (`bias = G(q)`;
/// zero gravity gives Eq. 21 exactly).
///
/// Both variants give this set. The MFE is a static hold, `q̈ = 0`, and the torque-optimal
/// variant (docs/theory.md §2.3) only chooses null-space joint accelerations, of which a static
/// hold has none. (Letting the arm accelerate in its null space while the hand stays put would
/// give `{F : ‖P L⁻¹(Jᵀ F + G)‖ ≤ 1}`, the `M_p → ∞` limit of the torque-optimal IME: for `N > M`
/// a strictly larger set even without bias, since `P L⁻¹ Jᵀ ≠ L⁻¹ Jᵀ` unless `N = M`. It is not
/// Yoshikawa's MFE, so it is not offered under that name.)
pub fn mfe_at(model: &Model, data: &mut Data, q: &[f64], task: &Task, variant: ImeVariant) -> Result<Ellipsoid> {
    mfe_static(model, data, q, task, variant)
}

fn mfe_static(model: &Model, data: &mut Data, q: &[f64], task: &Task, variant: ImeVariant) -> Result<Ellipsoid> {
    // Exhaustive on purpose: a new variant must decide what the static MFE is for it.
    match variant {
        ImeVariant::Paper | ImeVariant::TorqueOptimal => {}
    }
    if model.is_floating() {
        return Err(CapabilityError::FloatingBase);
    }
    let torque_limits = torque_limits(model, &task.torque_limits)?;
    let bias = DVector::from_column_slice(gravity_torques(model, data, q)?.as_slice());
    let jacobian = task_jacobian(model, data, q, task)?;
    mfe(&jacobian, &torque_limits, &bias)
}

/// The exact polytope of `set` (docs/theory.md §7) of a fixed-base arm at `(q, q̇)` with the
/// data's gravity: [`crate::ime_polytope`] (the hand-frame payload rotated at `q`),
/// [`crate::dme_polytope`], or the static [`crate::mfe_polytope`] (both variants, as
/// [`mfe_at`]). What [`crate::CapabilityWorkspace::evaluate_polytope`] runs for a fixed base.
pub fn polytope_at(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], task: &Task, set: &CapabilitySet, variant: ImeVariant) -> Result<Polytope> {
    match set {
        CapabilitySet::Ime(payload) => {
            let terms = ime_terms(model, data, q, qd, task)?;
            crate::ime_polytope(&terms, &payload_inertia_at(model, data, q, task, payload)?, variant).map_err(|e| match e {
                CapabilityError::PayloadNotInvertibleOnAxes { axes: None } => CapabilityError::PayloadNotInvertibleOnAxes { axes: Some(task.axes) },
                other => other,
            })
        }
        CapabilitySet::Dme => crate::dme_polytope(&ime_terms(model, data, q, qd, task)?, variant),
        CapabilitySet::Mfe => {
            if model.is_floating() {
                return Err(CapabilityError::FloatingBase);
            }
            let torque_limits = torque_limits(model, &task.torque_limits)?;
            let bias = DVector::from_column_slice(gravity_torques(model, data, q)?.as_slice());
            let jacobian = task_jacobian(model, data, q, task)?;
            crate::mfe_polytope(&jacobian, &torque_limits, &bias)
        }
    }
}
