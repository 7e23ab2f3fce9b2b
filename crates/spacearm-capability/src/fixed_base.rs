//! The capability sets of a fixed-base [`Model`] at one state: gathers `J`, `M`, `C + G` and
//! `J̇q̇` from spacearm-dynamics into [`ImeTerms`] (SPEC §2), then calls [`ime`], [`dme`], [`mfe`].

use nalgebra::{DMatrix, DVector, Vector6};
use spacearm_dynamics::{Data, crba, frame_jacobian, frame_jdot_qdot, gravity_torques, nonlinear_effects};
use spacearm_model::Model;

use crate::ellipsoid::Ellipsoid;
use crate::error::{CapabilityError, Result};
use crate::model_task::torque_limits;
pub use crate::model_task::{Task, TorqueLimits};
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

/// The IME (SPEC §2.1) of a fixed-base arm at `(q, q̇)` carrying `payload` at `task.frame`.
pub fn ime_at(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], task: &Task, payload: &PayloadInertia, variant: ImeVariant) -> Result<Ellipsoid> {
    ime(&ime_terms(model, data, q, qd, task)?, payload, variant)
}

/// The DME (Eq. 20) at `(q, q̇)`, accelerations in m/s² and rad/s².
pub fn dme_at(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], task: &Task, variant: ImeVariant) -> Result<Ellipsoid> {
    dme(&ime_terms(model, data, q, qd, task)?, variant)
}

/// The MFE (Eq. 21) at `q`, holding the arm against the data's gravity (`bias = G(q)`; zero
/// gravity gives Eq. 21 exactly).
pub fn mfe_at(model: &Model, data: &mut Data, q: &[f64], task: &Task) -> Result<Ellipsoid> {
    if model.is_floating() {
        return Err(CapabilityError::FloatingBase);
    }
    let torque_limits = torque_limits(model, &task.torque_limits)?;
    let bias = DVector::from_column_slice(gravity_torques(model, data, q)?.as_slice());
    let jacobian = task_jacobian(model, data, q, task)?;
    mfe(&jacobian, &torque_limits, &bias)
}
