//! The Impedance Matching Ellipsoid (IME) and index of Kurazume & Hasegawa (docs/theory.md §2, §2.1, §2.3).
//!
//! Eliminating `q̈` and `ẍ` from Eqs. 5–7 with the Eq. 11 inverse gives the torque needed to apply
//! the payload wrench `F` (N, N·m):
//!
//! ```text
//! τ = Q F + b,   Q = Jᵀ (I + Λ M_p⁻¹)            (Eq. 10, N×M)
//!                b = C + G − Jᵀ Λ (J̇q̇ − a_grav)   (N)
//! ```
//!
//! and the IME is `{F : ‖L⁻¹(Q F + b)‖ ≤ 1}` with `L = diag(τ^lim)` (Eqs. 14–18).

use nalgebra::{DMatrix, DVector};

use crate::ellipsoid::Ellipsoid;
use crate::error::{CapabilityError, Result};
use crate::operational_space::OperationalSpace;
use crate::terms::{CheckedTerms, ImeTerms, PayloadInertia};
use crate::validate;
use crate::variant::{self, ImeVariant};

/// `(Q, b)` of Eq. 10 and docs/theory.md §2: `τ = Q F_e + b` for the payload wrench `F_e` (M; N, N·m).
///
/// `Q = Jᵀ + M J† M_p⁻¹ = Jᵀ (I + Λ M_p⁻¹)` (N×M) and
/// `b = C + G − M J† (J̇q̇ − a_grav)` (N; N·m), with `M J† = Jᵀ Λ`, `Λ = (J M⁻¹ Jᵀ)⁻¹` (Eq. 11).
/// Computed by Cholesky and SVD solves (see `operational_space`), never by explicit inverses.
///
/// Errors: shapes, non-finite entries, torque limits, a non-SPD mass matrix or payload, an
/// invalid payload mass, or [`CapabilityError::SingularJacobian`].
pub fn q_matrix(terms: &ImeTerms, payload: &PayloadInertia) -> Result<(DMatrix<f64>, DVector<f64>)> {
    let (_, _, q, b) = checked_q_and_b(terms, payload)?;
    Ok((q, b))
}

/// The checked terms, `Λ` factors, and a finite `(Q, b)`: the steps [`q_matrix`] and [`ime`] share.
fn checked_q_and_b<'t>(terms: &'t ImeTerms, payload: &PayloadInertia) -> Result<(CheckedTerms<'t>, OperationalSpace, DMatrix<f64>, DVector<f64>)> {
    let checked = terms.check()?;
    let payload = payload.check(terms.jacobian.nrows())?;
    let ops = OperationalSpace::new(&checked)?;
    let (q, b) = q_and_b(&checked, &ops, &payload.right_solve(&ops.jt_lambda));
    validate::finite_result("Q", q.iter())?;
    validate::finite_result("b", b.iter())?;
    Ok((checked, ops, q, b))
}

/// `Q = Jᵀ + (JᵀΛ) M_p⁻¹` and `b`, given `JᵀΛ M_p⁻¹`.
fn q_and_b(checked: &CheckedTerms<'_>, ops: &OperationalSpace, jt_lambda_mp_inv: &DMatrix<f64>) -> (DMatrix<f64>, DVector<f64>) {
    let t = checked.terms;
    let q = t.jacobian.transpose() + jt_lambda_mp_inv; // Eq. 10
    let b = &t.bias - &ops.jt_lambda * (&t.jdot_qdot - &t.gravity);
    (q, b)
}

/// The Impedance Matching Ellipsoid `{F : ‖A F + c‖ ≤ 1}` in wrench space (M; N, N·m).
///
/// - [`ImeVariant::Paper`]: `A = L⁻¹Q`, `c = L⁻¹b` (docs/theory.md §2.1; Eq. 18 when `b = 0`).
/// - [`ImeVariant::TorqueOptimal`]: `A = P L⁻¹Q`, `c = P L⁻¹b` (docs/theory.md §2.3), a superset.
///
/// The result carries [`impedance_index`]`(Q)` as its [`Ellipsoid::index`] (the same `Q` for both
/// variants). It is never NaN, but the paper variant may be empty: for `N > M` the part of
/// `L⁻¹b` outside `range(L⁻¹Jᵀ)` cannot be cancelled by any wrench. That range does not depend on
/// `M_p`, nor does the residual `r²` (it equals the DME's). The torque-optimal variant is never
/// empty (`[Q, M Z]` is invertible, so some `(F, z)` cancels any bias); note that for `N > M` its
/// `M_p → ∞` limit contains the MFE rather than equalling it, because null-space accelerations
/// still redistribute torque when the hand cannot move.
pub fn ime(terms: &ImeTerms, payload: &PayloadInertia, variant: ImeVariant) -> Result<Ellipsoid> {
    let (checked, ops, q, b) = checked_q_and_b(terms, payload)?;
    let index = impedance_index(&q)?;
    let a = checked.normalize_torque(&q);
    let c = checked.normalize_torque_vector(&b);
    let (a, c) = variant::apply(variant, &checked, &ops, a, c)?;
    Ok(Ellipsoid::from_torque_map(&a, &c)?.with_index(index))
}

/// The impedance-matching index `w = σ₁ σ₂ ⋯ σ_M` of `Q` (N×M) (Eq. 13); `0` if `N < M`.
///
/// Units: N·m per N to the power M for a pure-force task. The paper calls `w` proportional to
/// the IME's volume; it is not. The IME's semi-axes are `sqrt(1 − r²)/σᵢ(L⁻¹Q)`, so with equal
/// limits `L = τ^lim I` its volume is `V_M (1 − r²)^{M/2} (τ^lim)^M / w`: inversely proportional
/// to `w`. A large `w` means the joints need much torque per unit payload force (poor
/// torque-to-force transmission), like the manipulability-of-force `1/w` analogy of the MFE.
/// Prefer the directional length [`Ellipsoid::length_along`] for decisions.
pub fn impedance_index(q: &DMatrix<f64>) -> Result<f64> {
    let (n, m) = q.shape();
    if n == 0 || m == 0 {
        return Err(CapabilityError::Shape {
            argument: "q", found: format!("{n}×{m}"), expected: "N×M with N ≥ 1 joints and M ≥ 1 task axes".to_owned()
        });
    }
    validate::finite_matrix("q", q)?;
    if n < m {
        return Ok(0.0); // σ_{N+1} … σ_M are zero
    }
    let svd = validate::svd("the SVD of Q", q.clone(), false, false)?;
    let w: f64 = svd.singular_values.iter().product();
    if w.is_finite() { Ok(w) } else { Err(CapabilityError::Numerical { what: "the impedance index" }) }
}
