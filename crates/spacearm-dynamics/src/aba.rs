//! Articulated-body algorithm for forward dynamics (RBDA Table 7.1), fixed or floating base, in
//! one fixed frame as Pinocchio v3 does in world coordinates, but in the base frame at this
//! instant (see [`Data`]: the same numbers whatever the base pose, so exact in orbit
//! coordinates): a child's articulated inertia adds to its parent's without a 6×6 congruence
//! transform. A floating base is the root of the articulated body: its 6×6 articulated inertia is solved
//! for the base acceleration before the outward pass (RBDA §9.3).

use nalgebra::{DVector, Matrix6, Vector3, Vector6};
use spacearm_model::Model;

use crate::data::Data;
use crate::error::{DynamicsError, check_vector};
use crate::kinematics::{check_q, update_poses, update_world_subspaces};
use crate::linalg::solve_spd6;
use crate::spatial::{Force, Motion};

/// A pivot at or below this fraction of the largest diagonal entry of its inertia counts as
/// zero: rounding leaves a massless direction slightly positive, and dividing by it is no answer.
const PIVOT_REL_TOL: f64 = 1e-12;

/// Forward dynamics `ν̇ = M(q)⁻¹ (τ − C(q, ν)ν − G(q))` with the data's gravity, in O(n).
///
/// `v`, `tau` have length `nv`. For a floating base `v` starts with the base twist in the base
/// frame, `tau[0..6]` is a wrench applied to the base in the base frame (zero for free flight),
/// and the result starts with the base acceleration in the base frame: exactly the `a` that
/// [`rnea`](fn@crate::rnea) takes, so `rnea(q, v, aba(q, v, τ)) = τ`. Returns `data.qdd`.
///
/// Errors with [`DynamicsError::NotPositiveDefinite`] when a joint moves a subtree with no
/// inertia along its axis or the whole floating robot has a singular inertia (`M` singular).
pub fn aba<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64], tau: &[f64]) -> Result<&'d DVector<f64>, DynamicsError> {
    check_q(model, data, q)?;
    check_vector("v", v, data.nv)?;
    check_vector("tau", tau, data.nv)?;
    update_poses(data, q);
    update_world_subspaces(data);
    // Everything in the base frame (`⁰`): the base twist and wrench as given.
    let v0 = if data.floating { Motion::new(Vector3::new(v[0], v[1], v[2]), Vector3::new(v[3], v[4], v[5])) } else { Motion::ZERO };
    outward_velocities(data, v, &v0);
    let ib = data.base_inertia;
    let mut ia0 = ib.matrix();
    let mut pa0 = v0.cross_force(&ib.mul_motion(&v0)).to_vector();
    inward_articulated(data, tau, &mut ia0, &mut pa0)?;

    // Base: IA₀ a₀ = τ_b − pA₀ (floating, RBDA §9.3); a fixed base accelerates at −g. Gravity
    // enters as a fictitious upward acceleration of the base (RBDA §5.3): every `a` here is the
    // true acceleration minus gravity.
    let a_grav = Motion::new(data.base_pose.rot.transpose() * model.gravity(), Vector3::zeros());
    let a0 = if data.floating {
        let tau_b = Force::from_vector(&Vector6::from_column_slice(&tau[..6]));
        let a0 = Motion::from_vector(&solve_spd6(ia0, tau_b.to_vector() - pa0, PIVOT_REL_TOL).map_err(|p| DynamicsError::NotPositiveDefinite {
            what: "the base articulated inertia IA₀ (6×6)",
            pivot: p.index,
            value: p.value,
            hint: "the robot as a whole has no mass or no rotational inertia about some axis (a massless base and subtree?)",
        })?);
        // The base-frame twist's derivative: the spatial acceleration in base coordinates.
        data.qdd.fixed_rows_mut::<6>(0).copy_from(&(a0 + a_grav).to_vector());
        a0
    } else {
        -a_grav
    };
    outward_accelerations(data, &a0);
    crate::error::check_result("the accelerations ν̇", data.qdd.iter())?;
    Ok(&data.qdd)
}

/// Outward (`⁰` = the base frame): ⁰vᵢ = ⁰vλ + ⁰Sᵢq̇ᵢ, cᵢ = ⁰vᵢ × ⁰Sᵢq̇ᵢ (= d⁰Sᵢ/dt q̇ᵢ), IAᵢ = ⁰Iᵢ, pAᵢ = ⁰vᵢ ×* ⁰Iᵢ⁰vᵢ.
fn outward_velocities(data: &mut Data, v: &[f64], v0: &Motion) {
    let nb = data.nb;
    for i in 0..data.nq {
        let vj = data.o_s[i].scale(v[nb + i]);
        let vp = match data.parent[i] {
            Some(p) => data.o_v[p],
            None => *v0,
        };
        let vi = vp + vj;
        let inertia = data.inertia[i].transformed(&data.o_x[i]);
        data.aba_c[i] = vi.cross_motion(&vj);
        data.aba_pa[i] = vi.cross_force(&inertia.mul_motion(&vi)).to_vector();
        data.aba_ia[i] = inertia.matrix();
        data.o_v[i] = vi;
    }
}

/// Inward: Uᵢ = IAᵢSᵢ, Dᵢ = SᵢᵀUᵢ, uᵢ = τᵢ − SᵢᵀpAᵢ, and (world coordinates: no transform)
/// IAλ += IAᵢ − UᵢUᵢᵀ/Dᵢ, pAλ += pAᵢ + IAᵃᵢcᵢ + Uᵢuᵢ/Dᵢ. The root's share goes to `ia0`, `pa0`.
fn inward_articulated(data: &mut Data, tau: &[f64], ia0: &mut Matrix6<f64>, pa0: &mut Vector6<f64>) -> Result<(), DynamicsError> {
    let nb = data.nb;
    for i in (0..data.nq).rev() {
        let s = data.o_s[i].to_vector();
        let ia = &data.aba_ia[i];
        let u_big = ia * s;
        let d = s.dot(&u_big);
        if !d.is_finite() {
            // Not a massless body: the poses themselves overflowed.
            return Err(DynamicsError::NonFiniteResult { what: "the articulated inertia along a joint axis (index in ν)", index: nb + i, value: d });
        }
        if d <= PIVOT_REL_TOL * ia.diagonal().amax() {
            return Err(DynamicsError::NotPositiveDefinite {
                what: "the articulated inertia along a joint axis (D = SᵀIᴬS; pivot = index in ν)",
                pivot: nb + i,
                value: d,
                hint: "the subtree this joint moves has no mass or inertia along its axis (a massless leaf link?)",
            });
        }
        let pa = data.aba_pa[i];
        let u = tau[nb + i] - s.dot(&pa);
        data.aba_big_u[i] = u_big;
        data.aba_d[i] = d;
        data.aba_u[i] = u;
        if data.parent[i].is_none() && !data.floating {
            continue; // a fixed base takes nothing from its children
        }
        let ia_a = ia - u_big * (u_big.transpose() / d);
        let pa_a = pa + ia_a * data.aba_c[i].to_vector() + u_big * (u / d);
        match data.parent[i] {
            Some(p) => {
                data.aba_ia[p] += ia_a;
                data.aba_pa[p] += pa_a;
            }
            None => {
                *ia0 += ia_a;
                *pa0 += pa_a;
            }
        }
    }
    Ok(())
}

/// Outward: q̈ᵢ = (uᵢ − Uᵢᵀ a′ᵢ)/Dᵢ with a′ᵢ = ⁰aλ + cᵢ, then ⁰aᵢ = a′ᵢ + ⁰Sᵢq̈ᵢ.
fn outward_accelerations(data: &mut Data, a0: &Motion) {
    let nb = data.nb;
    for i in 0..data.nq {
        let ap = match data.parent[i] {
            Some(p) => data.o_a[p],
            None => *a0,
        };
        let a_pre = ap + data.aba_c[i];
        let qdd = (data.aba_u[i] - a_pre.to_vector().dot(&data.aba_big_u[i])) / data.aba_d[i];
        data.qdd[nb + i] = qdd;
        data.o_a[i] = a_pre + data.o_s[i].scale(qdd);
    }
}
