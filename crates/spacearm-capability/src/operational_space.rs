//! `M J† = Jᵀ Λ` with the inertia-weighted right inverse of Eq. 11, `Λ = (J M⁻¹ Jᵀ)⁻¹` the
//! operational-space inertia (Khatib), without forming `M⁻¹`, `Λ⁻¹` or `Λ`.
//!
//! With `M = L_M L_Mᵀ` (Cholesky) and `G = L_M⁻¹ Jᵀ = U Σ Vᵀ` (thin SVD, N×M), `Λ⁻¹ = GᵀG`, so
//! `Λ = V Σ⁻² Vᵀ` and `Jᵀ Λ = L_M G Λ = L_M U Σ⁻¹ Vᵀ`. Working on `G` keeps the condition number
//! at `κ(J)·κ(M)^½` instead of squaring it, and its singular values give the rank test.

use nalgebra::DMatrix;

use crate::error::{CapabilityError, Result};
use crate::terms::CheckedTerms;
use crate::validate;

/// Relative tolerance of the full-row-rank test on `J`: the Jacobian counts as singular when
/// `σ_min(L_M⁻¹Jᵀ) ≤ SINGULAR_JACOBIAN_RTOL · σ_max(L_M⁻¹Jᵀ)` (`M = L_M L_Mᵀ`), i.e. when
/// `J M⁻¹ Jᵀ` has a condition number above 10²⁰. The test is scale-dependent when the task mixes
/// linear and angular rows (m vs rad).
pub const SINGULAR_JACOBIAN_RTOL: f64 = 1e-10;

/// Operational-space quantities of the arm at one posture.
pub(crate) struct OperationalSpace {
    /// `M J† = Jᵀ Λ` (N×M), Eq. 11 substituted into Eq. 10.
    pub jt_lambda: DMatrix<f64>,
    /// `M⁻¹ Jᵀ` (N×M), whose range (scaled by `L`) is what the torque-optimal variant keeps.
    pub minv_jt: DMatrix<f64>,
}

impl OperationalSpace {
    /// Errors with [`CapabilityError::SingularJacobian`] unless `J` has full row rank.
    pub fn new(checked: &CheckedTerms<'_>) -> Result<Self> {
        let j = &checked.terms.jacobian;
        let task_dim = j.nrows();
        let l_m = checked.mass_chol.l();
        let jt = j.transpose();
        let g = l_m.solve_lower_triangular(&jt).ok_or(CapabilityError::NotPositiveDefinite { argument: "mass_matrix" })?;
        let svd = validate::svd("the SVD of L_M⁻¹Jᵀ", g, true, true)?;
        let sigma = &svd.singular_values; // descending, length min(N, M)
        let tol = SINGULAR_JACOBIAN_RTOL * sigma[0];
        let rank = sigma.iter().filter(|&&s| s > tol).count();
        if rank < task_dim {
            return Err(CapabilityError::SingularJacobian { rank, task_dim });
        }
        let (Some(u), Some(v_t)) = (svd.u.as_ref(), svd.v_t.as_ref()) else {
            return Err(CapabilityError::Numerical { what: "the SVD of L_M⁻¹Jᵀ" });
        };
        let mut u_sigma_inv = u.clone();
        for (i, mut col) in u_sigma_inv.column_iter_mut().enumerate() {
            col /= sigma[i];
        }
        let jt_lambda = l_m * u_sigma_inv * v_t;
        let minv_jt = checked.mass_chol.solve(&jt);
        validate::finite_result("Jᵀ Λ", jt_lambda.iter())?;
        validate::finite_result("M⁻¹ Jᵀ", minv_jt.iter())?;
        Ok(OperationalSpace { jt_lambda, minv_jt })
    }
}
