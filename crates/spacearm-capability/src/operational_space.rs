//! `M J† = Jᵀ Λ` with the inertia-weighted right inverse of Eq. 11, `Λ = (J M⁻¹ Jᵀ)⁻¹` the
//! operational-space inertia (Khatib), without forming `M⁻¹` or `Λ⁻¹`.
//!
//! With `M = L_M L_Mᵀ` (Cholesky) and `G = L_M⁻¹ Jᵀ` (N×M), `Λ⁻¹ = GᵀG`: `Λ` comes from the one
//! kernel [`spacearm_dynamics::opspace::lambda_from_g`] that the fast path
//! ([`crate::ImeWorkspace`]) and `spacearm_dynamics::operational_space_inertia` use too, whose
//! rank test is on the singular values of `G` (condition number `κ(J)·κ(M)^½`, not squared).

use nalgebra::DMatrix;
use spacearm_dynamics::opspace::{LambdaError, SINGULAR_TASK_RTOL, lambda_from_g};

use crate::error::{CapabilityError, Result};
use crate::terms::CheckedTerms;
use crate::validate;

/// Relative tolerance of the full-row-rank test on `J`: the Jacobian counts as singular when
/// `σ_min(L_M⁻¹Jᵀ) ≤ SINGULAR_JACOBIAN_RTOL · σ_max(L_M⁻¹Jᵀ)` (`M = L_M L_Mᵀ`), i.e. when
/// `J M⁻¹ Jᵀ` has a condition number above 10²⁰. The test is scale-dependent when the task mixes
/// linear and angular rows (m vs rad). The dynamics crate's [`SINGULAR_TASK_RTOL`].
pub const SINGULAR_JACOBIAN_RTOL: f64 = SINGULAR_TASK_RTOL;

/// Operational-space quantities of the arm at one posture.
pub(crate) struct OperationalSpace {
    /// `M J† = Jᵀ Λ` (N×M), Eq. 11 substituted into Eq. 10.
    pub jt_lambda: DMatrix<f64>,
    /// `M⁻¹ Jᵀ` (N×M), whose range (scaled by `L`) is what the torque-optimal variant keeps.
    pub minv_jt: DMatrix<f64>,
}

impl OperationalSpace {
    /// Errors with [`CapabilityError::SingularJacobian`] unless `J` has full row rank, and with
    /// [`CapabilityError::Shape`] for more than 6 task axes.
    pub fn new(checked: &CheckedTerms<'_>) -> Result<Self> {
        let j = &checked.terms.jacobian;
        let (task_dim, n) = j.shape();
        if task_dim > 6 {
            return Err(CapabilityError::Shape {
                argument: "jacobian",
                found: format!("{task_dim}×{n}"),
                expected: "M×N with at most M = 6 task axes (rows of [vx vy vz wx wy wz])".to_owned(),
            });
        }
        let l_m = checked.mass_chol.l();
        let jt = j.transpose();
        let g = l_m.solve_lower_triangular(&jt).ok_or(CapabilityError::NotPositiveDefinite { argument: "mass_matrix" })?;
        validate::finite_result("L_M⁻¹Jᵀ", g.iter())?;
        let mut scratch = DMatrix::zeros(n, task_dim);
        let lambda = lambda_from_g(g.as_slice(), n, task_dim, scratch.as_mut_slice(), SINGULAR_JACOBIAN_RTOL).map_err(|e| match e {
            LambdaError::Rank { rank, .. } => CapabilityError::SingularJacobian { rank, task_dim },
            LambdaError::Numerical(what) => CapabilityError::Numerical { what },
            LambdaError::Shape => CapabilityError::Numerical { what: "Λ" },
        })?;
        let lambda = DMatrix::from_fn(task_dim, task_dim, |r, c| lambda[(r, c)]);
        let jt_lambda = &jt * lambda;
        let minv_jt = checked.mass_chol.solve(&jt);
        validate::finite_result("Jᵀ Λ", jt_lambda.iter())?;
        validate::finite_result("M⁻¹ Jᵀ", minv_jt.iter())?;
        Ok(OperationalSpace { jt_lambda, minv_jt })
    }
}
