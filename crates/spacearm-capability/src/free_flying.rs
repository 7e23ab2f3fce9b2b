//! The capability sets of a free-flying [`Model`] at rest in orbit (docs/theory.md §4.5, Eqs. 32–35):
//! the IME, DME and MFE of [`crate::fixed_base`] with `J → J*`, `M → H*`, `M_p → W·S` and no
//! bias (`b = 0`: at rest, no gravity).
//!
//! Task subsets (e.g. `[vx, vy, vz]`) take the task rows of `J*` and the payload as felt along
//! them with no wrench on the other axes, `((W·S)⁻¹)_tt⁻¹` ([`effective_payload_on_axes`]): the
//! same convention as the rows of `J*` (whose `Λ*_t = (J*_t H*⁻¹ J*_tᵀ)⁻¹` also leaves the other
//! axes free). For the exact forces a rigid payload takes with zero moment, ask the six-axis IME
//! and use [`Ellipsoid::section`] or [`Ellipsoid::length_along`] with a pure force.

use nalgebra::{DMatrix, DVector, Matrix6};
use spacearm_dynamics::{Data, FreeFlying, Payload, effective_payload_of, free_flying};
use spacearm_model::Model;

use crate::ellipsoid::Ellipsoid;
use crate::error::{CapabilityError, Result};
use crate::model_task::{Task, torque_limits};
use crate::polytope::Polytope;
use crate::request::CapabilitySet;
use crate::task::TaskAxes;
use crate::terms::{ImeTerms, PayloadInertia};
use crate::variant::ImeVariant;
use crate::workspace::ImeWorkspace;

/// Eigenvalues of the non-task block of `W·S` at or below this fraction of `W·S`'s largest are
/// treated as zero in [`effective_payload_on_axes`] (a point mass has no rotational inertia).
pub const PAYLOAD_RANK_RTOL: f64 = 1e-12;

/// The [`ImeTerms`] of a free-flying arm at rest at joint positions `q` (base pose from `data`):
/// the task rows of `J*`, `H*`, the torque limits, zero bias, `J̇q̇` and gravity (docs/theory.md §4.5).
pub fn ime_terms(model: &Model, data: &mut Data, q: &[f64], task: &Task) -> Result<ImeTerms> {
    let limits = torque_limits(model, &task.torque_limits)?;
    let ff = free_flying(model, data, q, task.frame)?;
    terms_from(ff, task, limits)
}

fn terms_from(ff: &FreeFlying, task: &Task, limits: DVector<f64>) -> Result<ImeTerms> {
    let j_star = DMatrix::from_column_slice(6, ff.j_star.ncols(), ff.j_star.as_slice());
    Ok(ImeTerms::at_rest(task.axes.select_rows(&j_star)?, ff.h_star.clone(), limits))
}

/// `M_p` on `axes` for the 6×6 effective payload `ws` (`W·S`, or `K` for the MFE): the Schur
/// complement `ws_tt − ws_tn ws_nn⁺ ws_nt`, i.e. `((W·S)⁻¹)_tt⁻¹` when `W·S` is invertible, the
/// inertia the payload shows along the task axes when no wrench acts on the others. All six axes
/// give `ws` itself. The pseudo-inverse drops eigenvalues of `ws_nn` below
/// [`PAYLOAD_RANK_RTOL`] × the largest of `ws` (a point mass on a force task: `ws_nn = 0`).
pub fn effective_payload_on_axes(ws: &Matrix6<f64>, axes: &TaskAxes) -> Result<DMatrix<f64>> {
    // The fixed-size kernel; its leading M × M block is the result.
    let (_, m) = crate::payload_axes::axes_of(axes, true);
    let mp = crate::payload_axes::effective_payload_on_axes_into(ws, axes)?;
    Ok(DMatrix::from_fn(m, m, |i, j| mp[(i, j)]))
}

/// The free-flying IME (docs/theory.md §4.5): wrenches `F_h` the hand can exert on `payload` from rest in
/// orbit, `{F : ‖L⁻¹ Q* F‖ ≤ 1}`, `Q* = J*ᵀ (I + Λ* (W·S)⁻¹)` on the task axes (Eq. 35). N, N·m.
/// `payload` is in the hand frame (docs/theory.md §4.3): the kernel rotates it with the hand
/// rotation at `q`.
///
/// Errors: fixed base, bad `q`/frame, missing effort limits, `H*` or the task block of `J*` rank
/// deficient ([`CapabilityError::SingularJacobian`]), or a payload with no inertia on a task axis
/// (a point mass on a moment axis: [`CapabilityError::NotPositiveDefinite`] naming `payload`).
///
/// Makes an [`ImeWorkspace`] per call: keep one ([`ImeWorkspace::ime`], or a
/// [`crate::CapabilityWorkspace`] for fixed and floating bases alike) for repeated calls, which
/// then allocate nothing.
pub fn ime_at(model: &Model, data: &mut Data, q: &[f64], task: &Task, payload: &Payload, variant: ImeVariant) -> Result<Ellipsoid> {
    Ok(ImeWorkspace::new(model, task)?.ime(model, data, q, payload, variant)?.clone())
}

/// The free-flying DME: hand accelerations (m/s², rad/s²) from rest with no payload,
/// `{V̇ : ‖L⁻¹ J*ᵀ Λ* V̇‖ ≤ 1}` (Eq. 20 with `J*`, `H*`; the IME's `W → 0` limit).
pub fn dme_at(model: &Model, data: &mut Data, q: &[f64], task: &Task, variant: ImeVariant) -> Result<Ellipsoid> {
    Ok(ImeWorkspace::new(model, task)?.dme(model, data, q, variant)?.clone())
}

/// The free-flying IME's `W → ∞` limit: the wrenches the hand can exert on an immovable payload.
///
/// In orbit this is NOT the fixed-base MFE `{F : ‖L⁻¹ J*ᵀ F‖ ≤ 1}` (Eq. 21): as `W → ∞`,
/// `W·S → K`, the robot's own locked inertia at the hand, so `Q* → J*ᵀ (I + Λ* K⁻¹)` — the
/// torque must also accelerate the robot, which the payload pushes back. The set is the IME with
/// `M_p = K` (on the task axes as in [`effective_payload_on_axes`]).
pub fn mfe_at(model: &Model, data: &mut Data, q: &[f64], task: &Task, variant: ImeVariant) -> Result<Ellipsoid> {
    Ok(ImeWorkspace::new(model, task)?.mfe(model, data, q, variant)?.clone())
}

/// The exact polytope of `set` (docs/theory.md §7) of a free-flying arm at rest at `q`, by the
/// generic path: [`crate::ime_polytope`] / [`crate::dme_polytope`] on the [`ImeTerms`] of `J*`,
/// `H*`, with `M_p = W·S` (IME, the hand-frame payload rotated at `q`) or `K` (MFE) on the task
/// axes ([`effective_payload_on_axes`]). What [`crate::CapabilityWorkspace::evaluate_polytope`]
/// runs for a floating base.
pub fn polytope_at(model: &Model, data: &mut Data, q: &[f64], task: &Task, set: &CapabilitySet, variant: ImeVariant) -> Result<Polytope> {
    let limits = torque_limits(model, &task.torque_limits)?;
    let ff = free_flying(model, data, q, task.frame)?;
    let terms = terms_from(ff, task, limits)?;
    let on_axes = |ws: &Matrix6<f64>| effective_payload_on_axes(ws, &task.axes).map(PayloadInertia::Matrix);
    let name_axes = |e| match e {
        CapabilityError::PayloadNotInvertibleOnAxes { axes: None } => CapabilityError::PayloadNotInvertibleOnAxes { axes: Some(task.axes) },
        other => other,
    };
    match set {
        CapabilitySet::Ime(payload) => crate::ime_polytope(&terms, &on_axes(&effective_payload_of(ff, payload)?)?, variant).map_err(name_axes),
        CapabilitySet::Mfe => crate::ime_polytope(&terms, &on_axes(&ff.k)?, variant).map_err(name_axes),
        CapabilitySet::Dme => crate::dme_polytope(&terms, variant),
    }
}
