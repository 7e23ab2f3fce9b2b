//! The Dynamic Manipulability Ellipsoid (Yoshikawa), the `M_p → 0` limit of the IME
//! (docs/theory.md §2.2, Eqs. 19–20).
//!
//! With a massless payload, `τ = M J† (ẍ − J̇q̇) + C + G` (Eq. 19), so the hand accelerations
//! reachable within the torque limits are
//!
//! ```text
//! {ẍ : ‖L⁻¹(M J† (ẍ − J̇q̇) + C + G)‖ ≤ 1},   M J† = Jᵀ Λ        (Eq. 20)
//! ```

use crate::ellipsoid::Ellipsoid;
use crate::error::Result;
use crate::ime::impedance_index;
use crate::operational_space::OperationalSpace;
use crate::terms::ImeTerms;
use crate::validate;
use crate::variant::{self, ImeVariant};

/// The DME in hand-acceleration space (M; m/s², rad/s²):
/// `A = L⁻¹ Jᵀ Λ`, `c = L⁻¹(C + G − Jᵀ Λ J̇q̇)` (Eq. 20), its center the bias acceleration
/// `ẍ_bias` of Eq. 19.
///
/// [`ImeVariant::TorqueOptimal`] applies the same null-space projection `P` as the IME
/// (docs/theory.md §2.3): Yoshikawa's DME for redundant arms. `terms.gravity` (payload gravity) does not
/// enter: there is no payload. The result's [`Ellipsoid::index`] is `σ₁⋯σ_M` of `M J† = JᵀΛ`,
/// the limit of `w(Q)·m^M` as the payload mass `m → 0`.
pub fn dme(terms: &ImeTerms, variant: ImeVariant) -> Result<Ellipsoid> {
    let checked = terms.check()?;
    let ops = OperationalSpace::new(&checked)?;
    let index = impedance_index(&ops.jt_lambda)?;
    let a = checked.normalize_torque(&ops.jt_lambda);
    let bias = &terms.bias - &ops.jt_lambda * &terms.jdot_qdot;
    let c = checked.normalize_torque_vector(&bias);
    validate::finite_result("C + G − Jᵀ Λ J̇q̇", bias.iter())?;
    let (a, c) = variant::apply(variant, &checked, &ops, a, c)?;
    Ok(Ellipsoid::from_torque_map(&a, &c)?.with_index(index))
}
