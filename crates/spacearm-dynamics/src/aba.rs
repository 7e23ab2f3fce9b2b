//! Articulated-body algorithm for forward dynamics (RBDA Table 7.1), fixed or floating base.
//! A floating base is the root of the articulated body: its 6×6 articulated inertia is solved
//! for the base acceleration before the outward pass (RBDA §9.3).

use nalgebra::{DVector, Matrix6, Vector3, Vector6};
use spacearm_model::Model;

use crate::data::Data;
use crate::error::{DynamicsError, check_vector};
use crate::kinematics::{check_q, joint_subspace, update_poses};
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
    let nb = data.nb;
    // Gravity enters as a fictitious upward acceleration of the base (RBDA §5.3): every `a`
    // below is the true acceleration minus gravity.
    let a_grav = Motion::new(data.base_pose.rot.transpose() * data.gravity, Vector3::zeros());
    let v0 = if data.floating { Motion::new(Vector3::new(v[0], v[1], v[2]), Vector3::new(v[3], v[4], v[5])) } else { Motion::ZERO };

    // Outward: vᵢ, cᵢ = vᵢ × vJ, IAᵢ = Iᵢ, pAᵢ = vᵢ ×* Iᵢ vᵢ.
    for i in 0..data.nq {
        let vj = joint_subspace(data, i).scale(v[nb + i]);
        let vp = match data.parent[i] {
            Some(p) => data.v[p],
            None => v0,
        };
        let vi = data.li_x[i].inv_act_motion(&vp) + vj;
        let inertia = &data.inertia[i];
        data.aba_c[i] = vi.cross_motion(&vj);
        data.aba_pa[i] = vi.cross_force(&inertia.mul_motion(&vi));
        data.aba_ia[i] = inertia.matrix();
        data.v[i] = vi;
    }
    let base = &data.base_inertia;
    let mut ia0 = base.matrix();
    let mut pa0 = v0.cross_force(&base.mul_motion(&v0));

    // Inward: Uᵢ, Dᵢ, uᵢ; the articulated inertia and bias force each body passes its parent.
    for i in (0..data.nq).rev() {
        let s = joint_subspace(data, i).to_vector();
        let ia = data.aba_ia[i];
        let u_big = ia * s;
        let d = s.dot(&u_big);
        if !d.is_finite() || d <= PIVOT_REL_TOL * ia.diagonal().amax() {
            return Err(DynamicsError::NotPositiveDefinite {
                what: "the articulated inertia along a joint axis (D = SᵀIᴬS; pivot = index in ν)",
                pivot: nb + i,
                value: d,
                hint: "the subtree this joint moves has no mass or inertia along its axis (a massless leaf link?)",
            });
        }
        let u = tau[nb + i] - s.dot(&data.aba_pa[i].to_vector());
        let ia_a = ia - u_big * u_big.transpose() / d;
        let pa_a = data.aba_pa[i].to_vector() + ia_a * data.aba_c[i].to_vector() + u_big * (u / d);
        data.aba_big_u[i] = Force::from_vector(&u_big);
        data.aba_d[i] = d;
        data.aba_u[i] = u;
        // λX*ᵢ Ia iXλ with λX*ᵢ = iXλᵀ.
        let x = data.li_x[i].inverse().motion_matrix();
        let ia_up = x.transpose() * ia_a * x;
        let pa_up = data.li_x[i].act_force(&Force::from_vector(&pa_a));
        match data.parent[i] {
            Some(p) => {
                data.aba_ia[p] += ia_up;
                data.aba_pa[p] += pa_up;
            }
            None => {
                ia0 += ia_up;
                pa0 += pa_up;
            }
        }
    }

    // Base: IA₀ a₀ = τ_b − pA₀ (floating, RBDA §9.3); a fixed base accelerates at −g.
    let a0 = if data.floating {
        let rhs = Vector6::from_column_slice(&tau[..6]) - pa0.to_vector();
        let a0 = Motion::from_vector(&solve_spd6(ia0, rhs).map_err(|(pivot, value)| DynamicsError::NotPositiveDefinite {
            what: "the base articulated inertia IA₀ (6×6)",
            pivot,
            value,
            hint: "the robot as a whole has no mass or no rotational inertia about some axis (a massless base and subtree?)",
        })?);
        data.qdd.fixed_rows_mut::<6>(0).copy_from(&(a0 + a_grav).to_vector());
        a0
    } else {
        -a_grav
    };

    // Outward: q̈ᵢ = (uᵢ − Uᵢᵀ a′ᵢ)/Dᵢ with a′ᵢ = iXλ aλ + cᵢ, then aᵢ = a′ᵢ + Sᵢ q̈ᵢ.
    for i in 0..data.nq {
        let ap = match data.parent[i] {
            Some(p) => data.a[p],
            None => a0,
        };
        let a_pre = data.li_x[i].inv_act_motion(&ap) + data.aba_c[i];
        let qdd = (data.aba_u[i] - a_pre.dot(&data.aba_big_u[i])) / data.aba_d[i];
        data.qdd[nb + i] = qdd;
        data.a[i] = a_pre + joint_subspace(data, i).scale(qdd);
    }
    Ok(&data.qdd)
}

/// Solves `A x = b` for a symmetric positive definite 6×6 `A` by Cholesky. On failure returns
/// the first pivot that is not positive (relative to the largest diagonal entry) and its value.
fn solve_spd6(mut a: Matrix6<f64>, mut b: Vector6<f64>) -> Result<Vector6<f64>, (usize, f64)> {
    let tol = PIVOT_REL_TOL * a.diagonal().amax();
    for j in 0..6 {
        let d = a[(j, j)] - (0..j).map(|k| a[(j, k)] * a[(j, k)]).sum::<f64>();
        if !d.is_finite() || d <= tol {
            return Err((j, d));
        }
        let l = d.sqrt();
        a[(j, j)] = l;
        for i in j + 1..6 {
            a[(i, j)] = (a[(i, j)] - (0..j).map(|k| a[(i, k)] * a[(j, k)]).sum::<f64>()) / l;
        }
    }
    for i in 0..6 {
        b[i] = (b[i] - (0..i).map(|k| a[(i, k)] * b[k]).sum::<f64>()) / a[(i, i)];
    }
    for i in (0..6).rev() {
        b[i] = (b[i] - (i + 1..6).map(|k| a[(k, i)] * b[k]).sum::<f64>()) / a[(i, i)];
    }
    Ok(b)
}
