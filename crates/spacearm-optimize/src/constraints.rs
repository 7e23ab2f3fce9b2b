//! Optional constraints of the outer problem (docs/theory.md §5): the hand at a pose (capture), distance
//! from singularity `σ_min(J*) ≥ ε`. (The base angular-acceleration bound lives in the inner
//! problem, [`crate::HandTask::base_accel_bound`], where it is linear in `φ̈`.)

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6xX, Vector3};
use spacearm_dynamics::linalg::cholesky;
use spacearm_dynamics::spatial::{Se3, rotation_vector};
use spacearm_dynamics::{Data, frame_jacobian, frame_placement, frame_placement_jacobian, free_flying};
use spacearm_model::Model;

use crate::error::{OptimizeError, Result, check_finite};
use crate::problem::HandTask;
use crate::singular::{MinSingular, min_singular};

/// The hand frame's pose to reach (world, with the base pose of the `Data`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct HandPose {
    /// Position of the hand frame origin, m.
    pub position: [f64; 3],
    /// Orientation (rotation matrix, row-major), or `None` for position only.
    pub orientation: Option<[[f64; 3]; 3]>,
    /// Accepted residual: m for position, rad for the orientation error angle.
    pub tolerance: f64,
}

impl HandPose {
    /// Rows of its residual: 3 (position), 6 with an orientation.
    pub(crate) fn rows(&self) -> usize {
        if self.orientation.is_some() { 6 } else { 3 }
    }
}

/// The outer problem's constraints.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct Constraints {
    /// The pose the hand frame must reach (an equality constraint; a capture sets it to the
    /// grasp pose); `None`: free.
    pub hand_pose: Option<HandPose>,
    /// Distance from singularity, `σ_min(J*) ≥ ε` (free-flying) or `σ_min(J) ≥ ε` (fixed base),
    /// `ε > 0`; the Jacobian's rows mix m/s and rad/s per rad/s, and so does `ε`.
    pub min_singular_value: Option<f64>,
}

impl Constraints {
    pub(crate) fn check(&self) -> Result<()> {
        if let Some(h) = &self.hand_pose {
            check_finite("hand_pose.position", &h.position)?;
            if let Some(r) = &h.orientation {
                let flat: Vec<f64> = r.iter().flatten().copied().collect();
                check_finite("hand_pose.orientation", &flat)?;
                let m = Matrix3::from_row_slice(&flat);
                let orthonormality_error = (m.transpose() * m - Matrix3::identity()).abs().max();
                let determinant = m.determinant();
                if !(orthonormality_error <= 1e-9 && determinant > 0.0) {
                    return Err(OptimizeError::NotRotation { argument: "hand_pose.orientation", orthonormality_error, determinant });
                }
            }
            if !(h.tolerance.is_finite() && h.tolerance > 0.0) {
                return Err(OptimizeError::BadParameter { argument: "hand_pose.tolerance", value: h.tolerance });
            }
        }
        if let Some(e) = self.min_singular_value
            && !(e.is_finite() && e > 0.0)
        {
            return Err(OptimizeError::BadParameter { argument: "min_singular_value", value: e });
        }
        Ok(())
    }

    /// Equality residuals `c(φ)` (hand pose: position error, then the rotation vector of
    /// `R_targetᵀ R_hand` expressed in world axes).
    pub(crate) fn equalities(&self, model: &Model, data: &mut Data, q: &[f64], task: &HandTask) -> Result<DVector<f64>> {
        let Some(h) = &self.hand_pose else { return Ok(DVector::zeros(0)) };
        let pose = frame_placement(model, data, q, task.frame)?;
        let mut c = DVector::zeros(h.rows());
        pose_residual(h, &pose, c.as_mut_slice());
        Ok(c)
    }

    /// `∂c/∂φ` of [`Constraints::equalities`] (rows as there, n columns), exact: the hand's
    /// geometric Jacobian with the base held still (the pose is kinematic, base pose from `data`);
    /// the position rows are its linear rows, and the rotation vector `θ` of `R Rₜᵀ` moves as
    /// `∂θ = J_l⁻¹(θ) ω` (`∂R = ω̃ R`, `J_l` the left Jacobian of SO(3)).
    pub(crate) fn equality_jacobian(&self, model: &Model, data: &mut Data, q: &[f64], task: &HandTask, c: &DVector<f64>) -> Result<DMatrix<f64>> {
        let n = q.len();
        let Some(h) = &self.hand_pose else { return Ok(DMatrix::zeros(0, n)) };
        let j = frame_jacobian(model, data, q, task.frame)?;
        let mut out = DMatrix::zeros(h.rows(), n);
        pose_jacobian(j, c.as_slice(), &mut out);
        Ok(out)
    }

    /// [`Constraints::equalities`] and [`Constraints::equality_jacobian`] from one kinematic
    /// pass, into `c` and `jc` (reshaped only when their shapes differ: no allocation once they
    /// have them). Without a hand pose both are empty.
    pub(crate) fn equalities_with_jacobian(
        &self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        task: &HandTask,
        c: &mut DVector<f64>,
        jc: &mut DMatrix<f64>,
    ) -> Result<()> {
        let n = q.len();
        let rows = self.hand_pose.as_ref().map_or(0, HandPose::rows);
        if c.len() != rows {
            *c = DVector::zeros(rows);
        }
        if jc.shape() != (rows, n) {
            *jc = DMatrix::zeros(rows, n);
        }
        let Some(h) = &self.hand_pose else { return Ok(()) };
        let (pose, j) = frame_placement_jacobian(model, data, q, task.frame)?;
        pose_residual(h, &pose, c.as_mut_slice());
        pose_jacobian(j, c.as_slice(), jc);
        Ok(())
    }

    /// `∂g/∂φ` of [`Constraints::inequalities`] at a free-flying posture from its exact
    /// derivatives (`σ_min`: [`crate::gradient`]; `sv`: `J*`'s smallest singular triple there,
    /// if already known); `None` where not available (the caller then uses central differences).
    pub(crate) fn inequality_jacobian(&self, local: &crate::gradient::Local<'_>, sv: Option<&MinSingular>) -> Option<DMatrix<f64>> {
        self.min_singular_value?;
        local.sigma_min_gradient(sv)
    }

    /// Inequality residuals `g(φ) ≥ 0`.
    pub(crate) fn inequalities(&self, model: &Model, data: &mut Data, q: &[f64], task: &HandTask) -> Result<DVector<f64>> {
        Ok(self.inequalities_with(model, data, q, task, None)?.0)
    }

    /// [`Constraints::inequalities`], from `J*` at `q` where it is already known (the inner
    /// problem's, [`crate::problem::FreeFlyingParts`]); then also `J*`'s smallest singular
    /// triple (for the gradient at the same posture, [`Constraints::inequality_jacobian`]).
    pub(crate) fn inequalities_with(
        &self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        task: &HandTask,
        j_star: Option<&Matrix6xX<f64>>,
    ) -> Result<(DVector<f64>, Option<MinSingular>)> {
        let Some(eps) = self.min_singular_value else { return Ok((DVector::zeros(0), None)) };
        let (sigma, sv) = match j_star {
            Some(j) => match min_singular(j.as_slice(), j.ncols(), true) {
                Some(sv) => (sv.sigma, Some(sv)),
                None => (sigma_min_of(j)?, None),
            },
            None => (sigma_min(model, data, q, task)?, None),
        };
        Ok((DVector::from_vec(vec![sigma - eps]), sv))
    }

    /// Whether an inequality is violated at `q`: [`Constraints::inequalities_with`]'s sign
    /// alone. With `J*` known (and finite), `σ_min(J*) < ε` is decided by the Cholesky of the
    /// Gram matrix less `ε²` (`J*J*ᵀ − ε²I`, or `J*ᵀJ* − ε²I` with fewer than 6 joints), which
    /// is positive definite exactly when every singular value exceeds `ε`: no SVD. It can only
    /// disagree with the SVD within rounding of `σ_min = ε` (about `1e-15 ‖J*‖²` in `σ_min²`).
    pub(crate) fn violated_with(&self, model: &Model, data: &mut Data, q: &[f64], task: &HandTask, j_star: Option<&Matrix6xX<f64>>) -> Result<bool> {
        let Some(eps) = self.min_singular_value else { return Ok(false) };
        match j_star {
            Some(j) if j.ncols() > 0 && j.iter().all(|x| x.is_finite()) => Ok(!gram_exceeds(j, eps * eps)),
            _ => Ok(self.inequalities_with(model, data, q, task, j_star)?.0.iter().any(|&x| x < 0.0)),
        }
    }
}

/// Whether `G − s I` is positive definite for the Gram matrix `G` of `j` (6 × n): `J Jᵀ` for
/// `n ≥ 6`, `JᵀJ` otherwise, i.e. whether `σ_min(J)² > s`. Its lower triangle, column-major,
/// through the shared [`cholesky`].
fn gram_exceeds(j: &Matrix6xX<f64>, s: f64) -> bool {
    let n = j.ncols();
    let m = n.min(6);
    let js = j.as_slice();
    let mut g = [0.0f64; 36];
    for b in 0..m {
        for a in b..m {
            g[6 * b + a] = if n >= 6 { (0..n).map(|k| js[a + 6 * k] * js[b + 6 * k]).sum() } else { (0..6).map(|r| js[r + 6 * a] * js[r + 6 * b]).sum() };
        }
        g[7 * b] -= s;
    }
    cholesky(&mut g, 6, m, 0.0, |_, _| {}).is_ok()
}

/// `J_l⁻¹(θ) = I − ½θ̃ + (1/θ² − (1 + cos θ)/(2θ sin θ)) θ̃²` (the series `1/12` near 0).
fn left_jacobian_inverse(theta: &Vector3<f64>) -> Matrix3<f64> {
    let t = theta.norm();
    let x = theta.cross_matrix();
    let c = if t < 1e-4 { 1.0 / 12.0 + t * t / 720.0 } else { 1.0 / (t * t) - (1.0 + t.cos()) / (2.0 * t * t.sin()) };
    Matrix3::identity() - 0.5 * x + c * x * x
}

/// The hand-pose residual at the hand's world pose `pose` into `c` ([`HandPose::rows`]
/// entries): the position error, then (with an orientation) the rotation vector of `R Rₜᵀ`.
fn pose_residual(h: &HandPose, pose: &Se3, c: &mut [f64]) {
    let e = pose.trans - Vector3::from(h.position);
    c[..3].copy_from_slice(e.as_slice());
    if let Some(r) = &h.orientation {
        let target = Matrix3::from_fn(|i, k| r[i][k]);
        // Accurate near zero, where the SQP ends (`acos` would leave a 2e-8 rad floor that
        // the exact penalty's ρ turns into a merit increase on every step).
        let err = rotation_vector(&(pose.rot * target.transpose()));
        c[3..6].copy_from_slice(err.as_slice());
    }
}

/// `∂c/∂φ` ([`Constraints::equality_jacobian`]) into `out` (`c.len()` × n) from the hand's
/// Jacobian `j` (its last n columns are the joints') and the residual `c` (its rotation vector).
fn pose_jacobian(j: &Matrix6xX<f64>, c: &[f64], out: &mut DMatrix<f64>) {
    let (m, n) = out.shape();
    let joints = &j.as_slice()[6 * (j.ncols() - n)..];
    let jl_inv = (m == 6).then(|| left_jacobian_inverse(&Vector3::new(c[3], c[4], c[5])));
    for (col, jk) in out.as_mut_slice().chunks_exact_mut(m).zip(joints.chunks_exact(6)) {
        col[..3].copy_from_slice(&jk[..3]);
        if let Some(jl_inv) = &jl_inv {
            let w = jl_inv * Vector3::new(jk[3], jk[4], jk[5]);
            col[3..].copy_from_slice(w.as_slice());
        }
    }
}

/// `σ_min` of `J*` (floating) or `J` (fixed) at the hand; 0 where undefined (a singular `H*`,
/// no joints).
pub fn sigma_min(model: &Model, data: &mut Data, q: &[f64], task: &HandTask) -> Result<f64> {
    let j = if model.is_floating() {
        match free_flying(model, data, q, task.frame) {
            Ok(ff) => &ff.j_star,
            Err(_) => return Ok(0.0),
        }
    } else {
        frame_jacobian(model, data, q, task.frame)?
    };
    sigma_min_of(j)
}

/// `σ_min` of a hand Jacobian (`J*` or `J`); 0 without joints.
fn sigma_min_of(j: &Matrix6xX<f64>) -> Result<f64> {
    // No joints: the hand cannot be moved at all.
    if j.ncols() == 0 {
        return Ok(0.0);
    }
    crate::singular::min_singular(j.as_slice(), j.ncols(), false)
        .map(|m| m.sigma)
        .ok_or_else(|| crate::OptimizeError::Solver("the singular values of the hand Jacobian (non-finite, or no convergence)".into()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use spacearm_testutil::Rng;

    /// The Gram test agrees with the SVD's `σ_min` on random 6 × n Jacobians (n = 1 … 9, entries
    /// over six decades), with bounds just below and above `σ_min` (1e-9 relative, wider by the
    /// Gram matrix's rounding `1e-13 κ²`) and far from it; rank-deficient and zero matrices are
    /// violated for any bound above rounding.
    #[test]
    fn the_gram_test_agrees_with_the_svd() {
        let mut rng = Rng(17);
        for trial in 0..600 {
            let n = 1 + trial % 9;
            let scale = 10f64.powf(rng.range(-3.0, 3.0));
            let mut j = Matrix6xX::from_fn(n, |_, _| scale * rng.range(-1.0, 1.0));
            if trial % 7 == 0 && n > 1 {
                // A repeated column: σ_min = 0 when n ≤ 6.
                let c = j.column(0).into_owned();
                j.set_column(1, &c);
            }
            let dense = DMatrix::from_column_slice(6, n, j.as_slice());
            let sv = dense.singular_values();
            let sigma = sv.min();
            let smax = sv.max();
            if sigma <= 1e-12 * smax {
                // Rank deficient: violated for any bound above rounding.
                assert!(!gram_exceeds(&j, (1e-6 * smax).powi(2)), "trial {trial}: n = {n}, rank deficient");
                continue;
            }
            // The Gram matrix's rounding, relative to σ_min²: about ε κ².
            let band = 1e-9 + 1e-13 * (smax / sigma).powi(2);
            for f in [0.5, 1.0 - band, 1.0 + band, 2.0] {
                let eps = f * sigma;
                assert_eq!(gram_exceeds(&j, eps * eps), sigma > eps, "trial {trial}: n = {n}, σ_min {sigma:e}, ε {eps:e}");
            }
        }
        assert!(!gram_exceeds(&Matrix6xX::zeros(7), 1e-30));
    }
}
