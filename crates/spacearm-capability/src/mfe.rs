//! The Manipulating-Force Ellipsoid (Yoshikawa), the `M_p → ∞` limit of the IME
//! (docs/theory.md §2.2, Eq. 21).
//!
//! A static arm (`q̈ = 0`) applying the wrench `F` needs `τ = Jᵀ F + τ_bias`, so the wrenches
//! within the torque limits are `{F : ‖L⁻¹(Jᵀ F + τ_bias)‖ ≤ 1}`. With `τ_bias = 0` (at rest,
//! no gravity) this is `Fᵀ J L⁻² Jᵀ F ≤ 1`, Eq. 21 exactly.

use nalgebra::{DMatrix, DVector};

use crate::ellipsoid::Ellipsoid;
use crate::error::{CapabilityError, Result};
use crate::ime::impedance_index;
use crate::validate;

/// The MFE in wrench space (M; N, N·m): `A = L⁻¹Jᵀ`, `c = L⁻¹ bias`.
///
/// `jacobian` is `J` (M×N), `torque_limits` `τ^lim` (N, each finite > 0 and at least
/// [`crate::TORQUE_LIMIT_RTOL`] times the largest) and `bias` the static
/// torque the joints must supply besides `JᵀF` (N; N·m): usually `G(q)`, or zero for Eq. 21.
/// A rank-deficient `J` (singular posture, or N < M) is allowed: the ellipsoid is then unbounded
/// along the null space of `Jᵀ`. The result's [`Ellipsoid::index`] is `σ₁⋯σ_M` of `Jᵀ`, the
/// `M_p → ∞` limit of the impedance index.
pub fn mfe(jacobian: &DMatrix<f64>, torque_limits: &DVector<f64>, bias: &DVector<f64>) -> Result<Ellipsoid> {
    check_inputs(jacobian, torque_limits, bias)?;
    let (m, n) = jacobian.shape();
    let jt = jacobian.transpose();
    let index = impedance_index(&jt)?;
    let a = DMatrix::from_fn(n, m, |r, c| jt[(r, c)] / torque_limits[r]);
    let c = bias.component_div(torque_limits);
    Ok(Ellipsoid::from_torque_map(&a, &c)?.with_index(index))
}

/// The checks of [`mfe`]'s inputs (shared with [`crate::mfe_polytope`]): `J` M×N with both
/// non-zero and finite, valid torque limits, a finite bias of N entries.
pub(crate) fn check_inputs(jacobian: &DMatrix<f64>, torque_limits: &DVector<f64>, bias: &DVector<f64>) -> Result<()> {
    let (m, n) = jacobian.shape();
    if m == 0 || n == 0 {
        return Err(CapabilityError::Shape {
            argument: "jacobian",
            found: format!("{m}×{n}"),
            expected: "M×N with M ≥ 1 task axes and N ≥ 1 joints".to_owned(),
        });
    }
    validate::finite_matrix("jacobian", jacobian)?;
    validate::torque_limits(torque_limits, n)?;
    validate::vector_len("bias", bias, n, format_args!("one per joint, N = {n} from the jacobian's columns"))?;
    validate::finite_vector("bias", bias)
}
