//! Recursive Newton–Euler inverse dynamics (RBDA Table 5.1), fixed or floating base.

use nalgebra::{DVector, Vector3};
use spacearm_model::Model;

use crate::data::Data;
use crate::error::{DynamicsError, check_result_slice, check_vector};
use crate::joint::{PlaneTransform, cross_axis};
use crate::kinematics::{check_q, update_poses};
use crate::sincos::sin_cos;
use crate::spatial::{Force, Motion, Se3};

/// Inverse dynamics `τ = M(q)ν̇ + C(q, ν)ν + G(q)` with the data's gravity.
///
/// `v`, `a` have length `nv`; for a floating base they start with the base twist and its
/// derivative in the base frame (docs/theory.md §0) and `τ[0..6]` is the base wrench (zero for free
/// flight). Returns `data.tau`.
pub fn rnea<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64], a: &[f64]) -> Result<&'d DVector<f64>, DynamicsError> {
    check_q(model, data, q)?;
    check_vector("v", v, data.nv)?;
    check_vector("a", a, data.nv)?;
    let g = model.gravity();
    finite_torques(rnea_pass(data, q, v, a, g))
}

/// A generalized vector the RNEA reads: given, or zero (resolved at compile time).
trait Input: Copy {
    fn at(self, k: usize) -> f64;
    #[inline]
    fn motion6(self) -> Motion {
        Motion::new(Vector3::new(self.at(0), self.at(1), self.at(2)), Vector3::new(self.at(3), self.at(4), self.at(5)))
    }
}
impl Input for &[f64] {
    #[inline]
    fn at(self, k: usize) -> f64 {
        self[k]
    }
}
#[derive(Clone, Copy)]
struct Zero;
impl Input for Zero {
    #[inline]
    fn at(self, _: usize) -> f64 {
        0.0
    }
}

/// The RNEA passes on checked inputs; `gravity` is in the world.
///
/// Only the joint transforms `λXᵢ` are computed (the base-frame poses `⁰Xᵢ` are not needed;
/// [`Data::body_pose`] composes them on demand). Unrotated canonical revolute joints (the usual
/// URDF arm) take [`PlaneTransform`] steps: every transform mixes two coordinates.
fn rnea_pass<'d>(data: &'d mut Data, q: &[f64], v: impl Input, a: impl Input, gravity: Vector3<f64>) -> &'d DVector<f64> {
    let nb = data.nb;
    // Gravity enters as a fictitious upward acceleration of the base (RBDA §5.3).
    let g_base = Motion::new(data.base_pose.rot.transpose() * gravity, Vector3::zeros());
    let (v0, a0) = if data.floating { (v.motion6(), a.motion6() - g_base) } else { (Motion::ZERO, -g_base) };
    // Outward: vᵢ = iXλ vλ + Sᵢq̇ᵢ, aᵢ = iXλ aλ + Sᵢq̈ᵢ + vᵢ × Sᵢq̇ᵢ, fᵢ = Iᵢaᵢ + vᵢ ×* Iᵢvᵢ.
    for (i, &qi) in q.iter().enumerate().take(data.nq) {
        let joint = &data.joints[i];
        let (vp, ap) = match data.parent[i] {
            Some(p) => (data.v[p], data.a[p]),
            None => (v0, a0),
        };
        let (qd, qdd) = (v.at(nb + i), a.at(nb + i));
        let (li, vi, ai) = match joint.unrotated_canonical_revolute() {
            Some((0, sign)) => outward_plane::<1, 2, 0>(sign, qi, qd, qdd, &joint.placement.trans, &vp, &ap),
            Some((1, sign)) => outward_plane::<2, 0, 1>(sign, qi, qd, qdd, &joint.placement.trans, &vp, &ap),
            Some((_, sign)) => outward_plane::<0, 1, 2>(sign, qi, qd, qdd, &joint.placement.trans, &vp, &ap),
            None => {
                let (x, vj) = (joint.transform(qi), joint.motion(qd));
                let vi = x.inv_act_motion(&vp) + vj;
                let ai = x.inv_act_motion(&ap) + joint.motion(qdd) + vi.cross_motion(&vj);
                (x, vi, ai)
            }
        };
        let inertia = &data.inertia[i];
        data.f[i] = inertia.mul_motion(&ai) + vi.cross_force(&inertia.mul_motion(&vi));
        data.li_x[i] = li;
        data.v[i] = vi;
        data.a[i] = ai;
    }
    data.poses_current = false;
    let mut f0 = if data.floating {
        let b = &data.base_inertia;
        b.mul_motion(&a0) + v0.cross_force(&b.mul_motion(&v0))
    } else {
        Force::ZERO
    };
    // Inward: τᵢ = Sᵢᵀfᵢ, fλ += λXᵢ* fᵢ.
    for i in (0..data.nq).rev() {
        let fi = data.f[i];
        let joint = &data.joints[i];
        data.tau[nb + i] = joint.dot_force(&fi);
        let li = &data.li_x[i];
        let fp = match joint.unrotated_canonical_revolute() {
            Some((0, _)) => PlaneTransform::<1, 2>::of(li).act_force(&fi),
            Some((1, _)) => PlaneTransform::<2, 0>::of(li).act_force(&fi),
            Some((_, _)) => PlaneTransform::<0, 1>::of(li).act_force(&fi),
            None => li.act_force(&fi),
        };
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

/// One outward RNEA step through a revolute joint about `σ e_K` with an unrotated placement
/// (`(A, B, K)` cyclic): `λXᵢ`, `vᵢ`, `aᵢ` as in [`rnea_pass`], with `Sᵢq̇ᵢ = [0; σq̇ᵢ e_K]` and
/// `vᵢ × Sᵢq̇ᵢ = σq̇ᵢ [vᵢ × e_K; ωᵢ × e_K]`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn outward_plane<const A: usize, const B: usize, const K: usize>(
    sign: f64,
    q: f64,
    qd: f64,
    qdd: f64,
    trans: &Vector3<f64>,
    vp: &Motion,
    ap: &Motion,
) -> (Se3, Motion, Motion) {
    let (s, c) = sin_cos(sign * q);
    let x = PlaneTransform::<A, B> { c, s, trans: *trans };
    let (w, wd) = (sign * qd, sign * qdd);
    let mut vi = x.inv_act_motion(vp);
    vi.w[K] += w;
    let mut ai = x.inv_act_motion(ap);
    ai.w[K] += wd;
    ai.v += cross_axis::<A, B>(&vi.v, w);
    ai.w += cross_axis::<A, B>(&vi.w, w);
    (x.se3(), vi, ai)
}

/// `C(q, ν)ν + G(q)`: RNEA with zero acceleration.
pub fn nonlinear_effects<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64]) -> Result<&'d DVector<f64>, DynamicsError> {
    check_q(model, data, q)?;
    check_vector("v", v, data.nv)?;
    let g = model.gravity();
    finite_torques(rnea_pass(data, q, v, Zero, g))
}

/// `G(q)`: the RNEA at rest, by its own pass (below).
pub fn gravity_torques<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d DVector<f64>, DynamicsError> {
    check_q(model, data, q)?;
    let g = model.gravity();
    finite_torques(gravity_pass(data, q, g))
}

/// `G(q)` without the velocity pass. At rest the RNEA's body forces are the weights alone:
/// with every body's acceleration the fictitious `−g` (RBDA §5.3), body `j` needs the wrench
/// `⁰fⱼ = ⁰Iⱼ [−g; 0] = [−mⱼ g; −⁰hⱼ × g]` (`⁰hⱼ = mⱼ ⁰cⱼ`, its first moment), written at the
/// base origin in base axes, where the wrenches of a subtree add without a transform. The
/// inward pass is then `τᵢ = ⁰Sᵢᵀ Σ_{j ∈ subtree(i)} ⁰fⱼ` and, on a floating base, `τ[0..6]` is
/// the total, the base's own weight included (base-frame coordinates, like [`rnea`]).
fn gravity_pass<'d>(data: &'d mut Data, q: &[f64], gravity: Vector3<f64>) -> &'d DVector<f64> {
    update_poses(data, q);
    let nb = data.nb;
    let g = data.base_pose.rot.transpose() * gravity;
    let weight = |m: f64, h: Vector3<f64>| Force { f: g * -m, n: g.cross(&h) };
    for i in 0..data.nq {
        let (x, inertia) = (&data.o_x[i], &data.inertia[i]);
        // ⁰hᵢ = mᵢ ⁰pᵢ + ⁰Rᵢ hᵢ: the first moment moved to the base origin.
        data.f[i] = weight(inertia.m, x.trans * inertia.m + x.rot * inertia.h);
    }
    let b = &data.base_inertia;
    let mut f0 = weight(b.m, b.h);
    for i in (0..data.nq).rev() {
        let fi = data.f[i];
        data.tau[nb + i] = data.joints[i].world_subspace(&data.o_x[i]).dot(&fi);
        match data.parent[i] {
            Some(p) => data.f[p] += fi,
            None => f0 += fi,
        }
    }
    if data.floating {
        data.tau.fixed_rows_mut::<6>(0).copy_from(&f0.to_vector());
    }
    &data.tau
}

/// `C(q, ν)ν`: the velocity-product terms alone (nonlinear effects at zero gravity).
pub fn coriolis_torques<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64]) -> Result<&'d DVector<f64>, DynamicsError> {
    check_q(model, data, q)?;
    check_vector("v", v, data.nv)?;
    finite_torques(rnea_pass(data, q, v, Zero, Vector3::zeros()))
}

/// Finite inputs can still overflow (`|ν| ~ 1e155` squares to infinity): never report that as τ.
fn finite_torques(tau: &DVector<f64>) -> Result<&DVector<f64>, DynamicsError> {
    check_result_slice("the joint torques τ", tau.as_slice())?;
    Ok(tau)
}
