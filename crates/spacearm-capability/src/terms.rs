//! Inputs of the IME and DME: the arm's dynamics terms at one state (docs/theory.md §2, Eqs. 5–7), and the
//! payload inertia `M_p` (Eq. 6).

use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

use crate::error::{CapabilityError, Result};
use crate::validate;

/// The fixed-base arm at one state `(q, q̇)`, in task coordinates (rows already selected, e.g. by
/// [`crate::TaskAxes::select_rows`]). `M` task axes, `N` joints.
///
/// The dynamics is `τ = M(q) q̈ + C(q, q̇) + G(q) + Jᵀ F_e` (Eq. 5) with hand acceleration
/// `ẍ = J q̈ + J̇ q̇` (Eq. 7). For a free-flying arm pass `J*` and `H*` (docs/theory.md §4.5).
#[derive(Debug, Clone, PartialEq)]
pub struct ImeTerms {
    /// Task Jacobian `J` (M×N), world-aligned at the hand point, linear rows first; full row rank.
    pub jacobian: DMatrix<f64>,
    /// Joint-space mass matrix `M(q)` (N×N, symmetric positive definite; kg·m², kg·m, kg).
    pub mass_matrix: DMatrix<f64>,
    /// Bias torque `C(q, q̇) + G(q)` (N; N·m for revolute joints, N for prismatic).
    pub bias: DVector<f64>,
    /// `J̇ q̇` (M; m/s², rad/s²). Zero at rest.
    pub jdot_qdot: DVector<f64>,
    /// Gravitational acceleration `a_grav` in task coordinates (M; m/s²), e.g. the `[vx, vz]`
    /// rows of `[0, 0, −9.81, 0, 0, 0]`. Acts on the payload only (the arm's own weight is in
    /// `bias`). The paper's `g` is `−a_grav`.
    pub gravity: DVector<f64>,
    /// Symmetric torque limits `τᵢ^lim` (N·m or N; each finite, > 0 and at least
    /// [`crate::TORQUE_LIMIT_RTOL`] times the largest), `|τᵢ| ≤ τᵢ^lim` (Eq. 14).
    pub torque_limits: DVector<f64>,
}

impl ImeTerms {
    /// Terms at rest (`q̇ = 0`) without gravity, as in orbit or in the paper's Eq. 18:
    /// `bias`, `jdot_qdot` and `gravity` are zero.
    pub fn at_rest(jacobian: DMatrix<f64>, mass_matrix: DMatrix<f64>, torque_limits: DVector<f64>) -> Self {
        let (m, n) = jacobian.shape();
        ImeTerms { jacobian, mass_matrix, bias: DVector::zeros(n), jdot_qdot: DVector::zeros(m), gravity: DVector::zeros(m), torque_limits }
    }

    /// Validates every field against the Jacobian's shape and factors `M = L_M L_Mᵀ`.
    pub(crate) fn check(&self) -> Result<CheckedTerms<'_>> {
        let (m, n) = self.jacobian.shape();
        if m == 0 || n == 0 {
            return Err(CapabilityError::Shape {
                argument: "jacobian",
                found: format!("{m}×{n}"),
                expected: "M×N with M ≥ 1 task axes and N ≥ 1 joints".to_owned(),
            });
        }
        validate::matrix_shape("mass_matrix", &self.mass_matrix, n, n, format_args!("N×N, N = {n} joints from the jacobian's columns"))?;
        validate::vector_len("bias", &self.bias, n, format_args!("one per joint, N = {n} from the jacobian's columns"))?;
        validate::vector_len("jdot_qdot", &self.jdot_qdot, m, format_args!("one per task axis, M = {m} from the jacobian's rows"))?;
        validate::vector_len("gravity", &self.gravity, m, format_args!("one per task axis, M = {m} from the jacobian's rows"))?;
        validate::finite_matrix("jacobian", &self.jacobian)?;
        validate::finite_vector("bias", &self.bias)?;
        validate::finite_vector("jdot_qdot", &self.jdot_qdot)?;
        validate::finite_vector("gravity", &self.gravity)?;
        validate::torque_limits(&self.torque_limits, n)?;
        let mass_chol = validate::spd("mass_matrix", &self.mass_matrix)?;
        Ok(CheckedTerms { terms: self, mass_chol })
    }
}

/// [`ImeTerms`] that passed [`ImeTerms::check`], with the Cholesky factor of `M`.
pub(crate) struct CheckedTerms<'a> {
    pub terms: &'a ImeTerms,
    pub mass_chol: Cholesky<f64, Dyn>,
}

impl CheckedTerms<'_> {
    /// `L⁻¹ x` row by row, `L = diag(τ^lim)` (Eq. 15–16).
    pub fn normalize_torque(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        let limits = &self.terms.torque_limits;
        DMatrix::from_fn(x.nrows(), x.ncols(), |r, c| x[(r, c)] / limits[r])
    }

    /// `L⁻¹ v` for a joint-space vector.
    pub fn normalize_torque_vector(&self, v: &DVector<f64>) -> DVector<f64> {
        v.component_div(&self.terms.torque_limits)
    }
}

/// The payload's task-space inertia `M_p` (M×M) in `F_e = M_p (ẍ − a_grav)` (Eq. 6).
#[derive(Debug, Clone, PartialEq)]
pub enum PayloadInertia {
    /// A point mass `m` (kg) on every task axis: `M_p = m·I_M`. For a task with moment rows this
    /// means `m` kg·m² about them too; use [`PayloadInertia::Matrix`] for a rigid body.
    Mass(f64),
    /// A full symmetric positive definite `M_p` (M×M), e.g. the task block of the 6×6 spatial
    /// inertia about the hand point (docs/theory.md §4.3; [`crate::TaskAxes::select_block`]).
    Matrix(DMatrix<f64>),
}

impl PayloadInertia {
    /// Validates against the task dimension `m` and factors `M_p`.
    pub(crate) fn check(&self, m: usize) -> Result<PayloadFactor> {
        match self {
            PayloadInertia::Mass(mass) => {
                if !(mass.is_finite() && *mass > 0.0) {
                    return Err(CapabilityError::PayloadMass { value: *mass });
                }
                Ok(PayloadFactor::Mass(*mass))
            }
            PayloadInertia::Matrix(mp) => {
                validate::matrix_shape("payload", mp, m, m, format_args!("M×M, M = {m} task axes"))?;
                let chol = validate::spd("payload", mp).map_err(|e| match e {
                    CapabilityError::NotPositiveDefinite { .. } => CapabilityError::PayloadNotInvertibleOnAxes { axes: None },
                    other => other,
                })?;
                Ok(PayloadFactor::Cholesky(chol))
            }
        }
    }
}

/// A validated `M_p`: a scalar mass or a Cholesky factor.
pub(crate) enum PayloadFactor {
    Mass(f64),
    Cholesky(Cholesky<f64, Dyn>),
}

impl PayloadFactor {
    /// `X M_p⁻¹` for `X` (N×M), by a Cholesky solve (`M_p` symmetric, so `X M_p⁻¹ = (M_p⁻¹ Xᵀ)ᵀ`).
    pub(crate) fn right_solve(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        match self {
            PayloadFactor::Mass(mass) => x / *mass,
            PayloadFactor::Cholesky(chol) => chol.solve(&x.transpose()).transpose(),
        }
    }
}
