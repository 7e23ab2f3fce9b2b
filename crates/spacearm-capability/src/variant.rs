//! Which joint accelerations the IME and DME allow: the paper's fixed inverse (Eq. 11), or the
//! torque-optimal choice over the null space of `J` (docs/theory.md §2.3).

use nalgebra::{DMatrix, DVector, QR};

use crate::operational_space::OperationalSpace;
use crate::terms::CheckedTerms;
use crate::validate;

/// How the joint accelerations are resolved from the hand acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ImeVariant {
    /// `q̈ = J†(ẍ − J̇q̇)` with the inertia-weighted inverse of Eq. 11: the paper's IME (Eq. 18)
    /// and Yoshikawa's DME. `A = L⁻¹Q`, `c = L⁻¹b`.
    #[default]
    Paper,
    /// `q̈ = J†(ẍ − J̇q̇) + Z z` with the null-space part `z` chosen to minimize `‖L⁻¹τ‖`
    /// (docs/theory.md §2.3). With `B = L⁻¹ M Z` and `P = I − B(BᵀB)⁻¹Bᵀ`: `A = P L⁻¹Q`, `c = P L⁻¹b`.
    /// Contains the [`ImeVariant::Paper`] set and equals it when `N = M`; its `M_p → 0` limit is
    /// Yoshikawa's DME for redundant arms.
    TorqueOptimal,
}

/// Applies the variant to the paper's normalized map `(A, c) = (L⁻¹X, L⁻¹y)`.
///
/// For [`ImeVariant::TorqueOptimal`], `P` is the orthogonal projector onto `range(L M⁻¹ Jᵀ)`:
/// that range is orthogonal to `range(B)` (`Bᵀ L M⁻¹ Jᵀ = Zᵀ Jᵀ = 0`) and has the complementary
/// dimension M. So `P = Y Yᵀ` with `Y` (N×M) an orthonormal basis of it (QR), and since
/// `‖P x‖ = ‖Yᵀ x‖`, the set is described exactly by the M×M map `(Yᵀ A, Yᵀ c)` — no null-space
/// basis `Z` needed.
pub(crate) fn apply(
    variant: ImeVariant,
    checked: &CheckedTerms<'_>,
    ops: &OperationalSpace,
    a: DMatrix<f64>,
    c: DVector<f64>,
) -> crate::Result<(DMatrix<f64>, DVector<f64>)> {
    match variant {
        ImeVariant::Paper => Ok((a, c)),
        ImeVariant::TorqueOptimal => {
            let limits = &checked.terms.torque_limits;
            let mut d = ops.minv_jt.clone(); // L M⁻¹ Jᵀ (N×M, full column rank)
            for (r, mut row) in d.row_iter_mut().enumerate() {
                row *= limits[r];
            }
            validate::finite_result("L M⁻¹ Jᵀ", d.iter())?;
            let y = QR::new(d).q();
            let y_t = y.transpose();
            Ok((&y_t * a, &y_t * c))
        }
    }
}
