//! Exact first derivatives of the free-flying outer problem over the joint angles `φ`
//! (docs/theory.md §5), from the analytic `∂J*/∂φₖ`, `∂H*/∂φₖ`, `∂K/∂φₖ` and the hand's angular
//! rates `ω_k` of [`spacearm_dynamics::free_flying_derivatives`] (docs/theory.md §4.3,
//! "Derivatives of J* and H*") — one O(n³) pass per accepted point instead of one problem build
//! per joint.
//!
//! - The inner optimum `c*` (envelope theorem, [`crate::objective`]): with the inner solution
//!   `φ̈*`, `g = ∂c*/∂τ₀`, `p = ∂c*/∂b`,
//!   `∂c*/∂φₖ = gᵀ(∂ₖH* φ̈* + ∂ₖτ₀) − pᵀ ∂ₖA φ̈*`, where (Eqs. 29–32, `W` turning with the hand,
//!   `Ω_k = diag(ω̃_k, ω̃_k)`):
//!   `∂ₖW = Ω_k W − W Ω_k`, `∂ₖτ₀ = ∂ₖJ*ᵀ W V̇_h + J*ᵀ ∂ₖW V̇_h`,
//!   `∂ₖS = (K + W)⁻¹(∂ₖK − (∂ₖK + ∂ₖW) S)` (from `S = (K + W)⁻¹K`), `∂ₖA = ∂ₖS J* + S ∂ₖJ*`.
//! - `σ_min(J*)` (a simple singular value, `u`, `v` its singular vectors): `∂σ/∂φₖ = uᵀ ∂ₖJ* v`.
//!
//! The base angular-acceleration bound's data `C`, `d` and the fixed base keep the finite
//! differences of [`crate::objective`] (not covered here).

use nalgebra::{Cholesky, DMatrix, DVector, Matrix6, Matrix6xX, Vector3, Vector6};
use spacearm_dynamics::{Data, DynamicsError, FreeFlyingDerivatives, free_flying_derivatives, free_flying_terms};
use spacearm_model::Model;

use crate::error::Result;
use crate::inner::TorqueSolution;
use crate::problem::{FreeFlyingParts, HandTask};

/// `J*`, `K`, `W` at one posture and their derivatives.
pub(crate) struct Local<'d> {
    j_star: Matrix6xX<f64>,
    k: Matrix6<f64>,
    w: Matrix6<f64>,
    d: &'d FreeFlyingDerivatives,
}

/// The terms and derivatives of `task`'s hand at `q` (free-flying models only: the caller checks).
pub(crate) fn local<'d>(model: &Model, data: &'d mut Data, q: &[f64], task: &HandTask) -> Result<Local<'d>> {
    let parts = {
        let ff = free_flying_terms(model, data, q, task.frame)?;
        FreeFlyingParts { j_star: ff.j_star.clone(), k: ff.k, w: task.payload.spatial_inertia_world(&ff.hand_rotation) }
    };
    local_from(model, data, q, task, parts)
}

/// [`local`] with `J*`, `K`, `W` at `q` already known (from the inner problem built there).
pub(crate) fn local_from<'d>(model: &Model, data: &'d mut Data, q: &[f64], task: &HandTask, parts: FreeFlyingParts) -> Result<Local<'d>> {
    let FreeFlyingParts { j_star, k, w } = parts;
    let d = free_flying_derivatives(model, data, q, task.frame)?;
    Ok(Local { j_star, k, w, d })
}

/// `∂c*/∂φ = G_τᵀ g − G_Aᵀ p` of the inner solution `s` from its data Jacobians at `φ̈*`
/// ([`Local::data_jacobians`]).
pub(crate) fn torque_gradient_from(gt: &DMatrix<f64>, ga: &DMatrix<f64>, s: &TorqueSolution) -> DVector<f64> {
    let n = gt.ncols();
    let (mut out, mut a) = (DVector::zeros(n), vec![0.0; n]);
    crate::matvec::tr_mul_into(out.as_mut_slice(), gt, &s.d_cost_d_tau0);
    crate::matvec::tr_mul_into(&mut a, ga, &s.d_cost_d_b);
    for (o, a) in out.iter_mut().zip(&a) {
        *o -= a;
    }
    out
}

/// `Ω v` for `Ω = diag(ω̃, ω̃)`.
fn omega6(w: &Vector3<f64>, v: &Vector6<f64>) -> Vector6<f64> {
    let a = w.cross(&v.fixed_rows::<3>(0));
    let b = w.cross(&v.fixed_rows::<3>(3));
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

impl Local<'_> {
    /// `∂c*/∂φ` of the inner solution `s` (module docs; no base bound): `G_τᵀ g − G_Aᵀ p` with
    /// the data Jacobians of [`Local::data_jacobians`] at `φ̈*`.
    pub(crate) fn torque_gradient(&self, task: &HandTask, s: &TorqueSolution) -> Result<DVector<f64>> {
        let x = DVector::from_column_slice(&s.accel);
        let (gt, ga) = self.data_jacobians(task, &x)?;
        Ok(torque_gradient_from(&gt, &ga, s))
    }

    /// The data Jacobians at a fixed `φ̈ = x`: `G_τ = ∂(H* x + τ₀)/∂φ` (n × n, column k
    /// `∂ₖH* x + ∂ₖτ₀`) and `G_A = ∂(A x)/∂φ` (task rows × n, column k `∂ₖA x`), module docs.
    pub(crate) fn data_jacobians(&self, task: &HandTask, x: &DVector<f64>) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        let n = self.j_star.ncols();
        let kw = Cholesky::new(self.k + self.w).ok_or(DynamicsError::NotPositiveDefinite {
            what: "K + W",
            pivot: 0,
            value: 0.0,
            hint: "K (the locked robot at the hand) must be positive definite and W positive semidefinite",
        })?;
        let s_mat = kw.solve(&self.k);
        let a = task.accel;
        let f_h = self.w * a;
        let jx: Vector6<f64> = &self.j_star * x;
        let sjx = s_mat * jx;
        let rows = task.axes.indices();
        let mut gt = DMatrix::zeros(n, n);
        let mut ga = DMatrix::zeros(rows.len(), n);
        // `W v` for the two `v` of `∂W v` below (the same for every k).
        let w_sjx = self.w * sjx;
        let xs = x.as_slice();
        for k in 0..n {
            let (dj, dh, dk, om) = (&self.d.dj_star()[k], &self.d.dh_star()[k], &self.d.dk()[k], &self.d.hand_angular_rates()[k]);
            // ∂W v = Ω W v − W Ω v.
            let dw = |v: &Vector6<f64>, wv: &Vector6<f64>| omega6(om, wv) - self.w * omega6(om, v);
            // Column k of G_τ: ∂ₖH* x + ∂ₖτ₀, ∂ₖτ₀ = ∂ₖJ*ᵀ f_h + J*ᵀ ∂ₖW V̇_h (no temporaries).
            let dwa = dw(&a, &f_h);
            // `∂ₖH*` is exactly symmetric: its row i is its (contiguous) column i.
            let (dhs, gts) = (dh.as_slice(), &mut gt.as_mut_slice()[k * n..(k + 1) * n]);
            for (i, out) in gts.iter_mut().enumerate() {
                let h_x: f64 = dhs[i * n..(i + 1) * n].iter().zip(xs).map(|(h, x)| h * x).sum();
                let (dji, ji) = (dj.column(i), self.j_star.column(i));
                *out = h_x + (dji.dot(&f_h) + ji.dot(&dwa));
            }
            // ∂ₖA x = ∂ₖS J* x + S ∂ₖJ* x, ∂ₖS J* x = (K + W)⁻¹(∂ₖK J* x − (∂ₖK + ∂ₖW) S J* x).
            let djx: Vector6<f64> = dj * x;
            let dax = kw.solve(&(dk * jx - dk * sjx - dw(&sjx, &w_sjx))) + s_mat * djx;
            for (r, &i) in rows.iter().enumerate() {
                ga[(r, k)] = dax[i];
            }
        }
        Ok((gt, ga))
    }

    /// `∂σ_min(J*)/∂φ` (1 × n), or `None` where the two smallest singular values are too close
    /// for `σ_min` to be differentiable (the caller falls back to finite differences).
    /// `sv`: `J*`'s smallest singular triple at this posture if already known (with its vectors).
    pub(crate) fn sigma_min_gradient(&self, sv: Option<&crate::singular::MinSingular>) -> Option<DMatrix<f64>> {
        let n = self.j_star.ncols();
        if n == 0 {
            return None;
        }
        let computed;
        let ms = match sv {
            Some(sv) if sv.v.len() == n => sv,
            _ => {
                computed = crate::singular::min_singular(self.j_star.as_slice(), n, true)?;
                &computed
            }
        };
        if ms.gap.is_nan() || ms.gap <= 1e-6 * ms.sigma_max {
            return None;
        }
        let (u, v) = (nalgebra::Vector6::from(ms.u), DVector::from_column_slice(&ms.v));
        Some(DMatrix::from_fn(1, n, |_, k| u.dot(&(&self.d.dj_star()[k] * &v))))
    }
}

#[cfg(test)]
mod tests {
    //! The constraint Jacobians against central differences of the constraint values.
    use nalgebra::{Matrix3, Rotation3, Vector3};
    use spacearm_dynamics::{ModelData, Payload};
    use spacearm_model::Base;

    use crate::constraints::{Constraints, HandPose};
    use crate::multistart::random_start;
    use crate::outer::joint_bounds;
    use crate::problem::HandTask;

    #[test]
    fn constraint_jacobians_match_central_differences() {
        let model = spacearm_testutil::sat7(Base::Floating);
        let hand = model.frame_id("hand").unwrap();
        let payload = Payload::new(100.0, Vector3::new(0.0, 0.0, 0.25), Matrix3::from_diagonal_element(4.0)).unwrap();
        let task = HandTask::new(&model, hand, payload, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
        let mut data = model.data();
        let (lb, ub) = joint_bounds(&model);
        let target = Rotation3::from_euler_angles(0.3, -0.7, 1.1).into_inner();
        let rows = [
            [target[(0, 0)], target[(0, 1)], target[(0, 2)]],
            [target[(1, 0)], target[(1, 1)], target[(1, 2)]],
            [target[(2, 0)], target[(2, 1)], target[(2, 2)]],
        ];
        let constraints =
            Constraints { hand_pose: Some(HandPose { position: [3.0, 0.5, 1.0], orientation: Some(rows), tolerance: 1e-6 }), min_singular_value: Some(0.1) };
        let h = 1e-6;
        let mut sigma_checked = 0;
        for i in 0..40 {
            let q = random_start(3, i, &lb, &ub);
            let c = constraints.equalities(&model, &mut data, &q, &task).unwrap();
            let jc = constraints.equality_jacobian(&model, &mut data, &q, &task, &c).unwrap();
            let jg = super::local(&model, &mut data, &q, &task).ok().and_then(|l| constraints.inequality_jacobian(&l, None));
            let mut qq = q.clone();
            for k in 0..q.len() {
                qq[k] = q[k] + h;
                let (cp, gp) =
                    (constraints.equalities(&model, &mut data, &qq, &task).unwrap(), constraints.inequalities(&model, &mut data, &qq, &task).unwrap());
                qq[k] = q[k] - h;
                let (cm, gm) =
                    (constraints.equalities(&model, &mut data, &qq, &task).unwrap(), constraints.inequalities(&model, &mut data, &qq, &task).unwrap());
                qq[k] = q[k];
                // The rotation vector jumps at an angle of π: skip postures near it.
                if Vector3::new(c[3], c[4], c[5]).norm() < 3.0 {
                    let err = ((cp - cm) / (2.0 * h) - jc.column(k)).amax();
                    assert!(err < 1e-6, "hand pose, posture {i} joint {k}: {err:.2e}");
                }
                if let Some(jg) = &jg {
                    let err = ((gp[0] - gm[0]) / (2.0 * h) - jg[(0, k)]).abs();
                    assert!(err < 1e-6, "σ_min, posture {i} joint {k}: {err:.2e}");
                    sigma_checked += 1;
                }
            }
        }
        assert!(sigma_checked >= 200, "{sigma_checked}");
    }
}
