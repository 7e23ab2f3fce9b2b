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
    let g = data.gravity;
    Ok(rnea_pass(data, q, Some(v), Some(a), g))
}

/// The RNEA passes on checked inputs; `None` stands for a zero vector, `gravity` is in the world.
fn rnea_pass<'d>(data: &'d mut Data, q: &[f64], v: Option<&[f64]>, a: Option<&[f64]>, gravity: Vector3<f64>) -> &'d DVector<f64> {
    update_poses(data, q);
    let nb = data.nb;
    let at = |x: Option<&[f64]>, k: usize| x.map_or(0.0, |x| x[k]);
    // Gravity enters as a fictitious upward acceleration of the base (RBDA §5.3).
    let g_base = data.base_pose.rot.transpose() * gravity;
    let (v0, a0) = if data.floating {
        let m6 = |x: Option<&[f64]>| Motion::new(Vector3::new(at(x, 0), at(x, 1), at(x, 2)), Vector3::new(at(x, 3), at(x, 4), at(x, 5)));
        (m6(v), m6(a) - Motion::new(g_base, Vector3::zeros()))
    } else {
        (Motion::ZERO, Motion::new(-g_base, Vector3::zeros()))
    };
    for i in 0..data.nq {
        let s = joint_subspace(data, i);
        let vj = s.scale(at(v, nb + i));
        let (vp, ap) = match data.parent[i] {
            Some(p) => (data.v[p], data.a[p]),
            None => (v0, a0),
        };
        let x = &data.li_x[i];
        let vi = x.inv_act_motion(&vp) + vj;
        let ai = x.inv_act_motion(&ap) + s.scale(at(a, nb + i)) + vi.cross_motion(&vj);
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
    &data.tau
}

/// `C(q, ν)ν + G(q)`: RNEA with zero acceleration.
pub fn nonlinear_effects<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64]) -> Result<&'d DVector<f64>, DynamicsError> {
    check_q(model, data, q)?;
    check_vector("v", v, data.nv)?;
    let g = data.gravity;
    Ok(rnea_pass(data, q, Some(v), None, g))
}

/// `G(q)`: RNEA at rest.
pub fn gravity_torques<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d DVector<f64>, DynamicsError> {
    check_q(model, data, q)?;
    let g = data.gravity;
    Ok(rnea_pass(data, q, None, None, g))
}

/// `C(q, ν)ν`: the velocity-product terms alone (nonlinear effects at zero gravity).
pub fn coriolis_torques<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64]) -> Result<&'d DVector<f64>, DynamicsError> {
    check_q(model, data, q)?;
    check_vector("v", v, data.nv)?;
    Ok(rnea_pass(data, q, Some(v), None, Vector3::zeros()))
}
