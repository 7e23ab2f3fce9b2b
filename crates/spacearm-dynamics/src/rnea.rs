//! Recursive Newton–Euler inverse dynamics (RBDA Table 5.1), fixed or floating base.

use nalgebra::{DVector, Vector3};
use spacearm_model::Model;

use crate::data::Data;
use crate::error::{DynamicsError, check_vector};
use crate::kinematics::{check_q, joint_subspace, update_poses};
use crate::spatial::{Force, Motion};

/// Inverse dynamics `τ = M(q)ν̇ + C(q, ν)ν + G(q)` with the data's gravity.
///
/// `v`, `a` have length `nv`; for a floating base they start with the base twist and its
/// derivative in the base frame (SPEC §0) and `τ[0..6]` is the base wrench (zero for free
/// flight). Returns `data.tau`.
pub fn rnea<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64], a: &[f64]) -> Result<&'d DVector<f64>, DynamicsError> {
    check_q(model, data, q)?;
    check_vector("v", v, data.nv)?;
    check_vector("a", a, data.nv)?;
    update_poses(data, q);
    let nb = data.nb;
    // Gravity enters as a fictitious upward acceleration of the base (RBDA §5.3).
    let g_base = data.base_pose.rot.transpose() * data.gravity;
    let (v0, a0) = if data.floating {
        let m6 = |x: &[f64]| Motion::new(Vector3::new(x[0], x[1], x[2]), Vector3::new(x[3], x[4], x[5]));
        (m6(v), m6(a) - Motion::new(g_base, Vector3::zeros()))
    } else {
        (Motion::ZERO, Motion::new(-g_base, Vector3::zeros()))
    };
    for i in 0..data.nq {
        let s = joint_subspace(data, i);
        let vj = s.scale(v[nb + i]);
        let (vp, ap) = match data.parent[i] {
            Some(p) => (data.v[p], data.a[p]),
            None => (v0, a0),
        };
        let x = &data.li_x[i];
        let vi = x.inv_act_motion(&vp) + vj;
        let ai = x.inv_act_motion(&ap) + s.scale(a[nb + i]) + vi.cross_motion(&vj);
        let inertia = &data.inertia[i];
        data.f[i] = inertia.mul_motion(&ai) + vi.cross_force(&inertia.mul_motion(&vi));
        data.v[i] = vi;
        data.a[i] = ai;
    }
    let mut f0 = if data.floating {
        let b = &data.base_inertia;
        b.mul_motion(&a0) + v0.cross_force(&b.mul_motion(&v0))
    } else {
        Force::ZERO
    };
    for i in (0..data.nq).rev() {
        data.tau[nb + i] = joint_subspace(data, i).dot(&data.f[i]);
        let fp = data.li_x[i].act_force(&data.f[i]);
        match data.parent[i] {
            Some(p) => data.f[p] += fp,
            None => f0 += fp,
        }
    }
    if data.floating {
        data.tau.fixed_rows_mut::<6>(0).copy_from(&f0.to_vector());
    }
    Ok(&data.tau)
}

/// `C(q, ν)ν + G(q)`: RNEA with zero acceleration.
pub fn nonlinear_effects<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64]) -> Result<&'d DVector<f64>, DynamicsError> {
    check_q(model, data, q)?;
    check_vector("v", v, data.nv)?;
    zeroed_rnea(model, data, q, Some(v))
}

/// `G(q)`: RNEA at rest.
pub fn gravity_torques<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d DVector<f64>, DynamicsError> {
    check_q(model, data, q)?;
    zeroed_rnea(model, data, q, None)
}

/// `C(q, ν)ν`: the velocity-product terms alone (nonlinear effects at zero gravity).
pub fn coriolis_torques<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64]) -> Result<&'d DVector<f64>, DynamicsError> {
    let g = data.gravity;
    data.gravity = Vector3::zeros();
    let out = nonlinear_effects(model, data, q, v).map(|_| ());
    data.gravity = g;
    out.map(|_| &data.tau)
}

fn zeroed_rnea<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: Option<&[f64]>) -> Result<&'d DVector<f64>, DynamicsError> {
    // A fixed-size zero buffer avoids allocating; models beyond it fall back to a loop-free path.
    const ZEROS: [f64; 256] = [0.0; 256];
    let nv = data.nv;
    if nv > ZEROS.len() {
        return Err(DynamicsError::WrongLength { arg: "model dofs (max 256 for this call)", expected: ZEROS.len(), got: nv });
    }
    let z = &ZEROS[..nv];
    rnea(model, data, q, v.unwrap_or(z), z)
}
