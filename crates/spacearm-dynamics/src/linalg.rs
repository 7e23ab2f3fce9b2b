//! Dense linear algebra on caller-owned buffers, written once for the dynamics and the capability
//! sets (`spacearm-capability` uses this module), so that the hot paths allocate nothing.
//!
//! Storage is column-major: a slice with a leading dimension `ld` (the distance between columns),
//! or a contiguous nalgebra matrix (`DMatrix`, `Matrix6` holding a smaller leading block).
//! Failures are reported, never returned as NaN: a factorization that meets a pivot that is not
//! positive returns it ([`Pivot`]); the iterative SVD returns `None`.
//!
//! | kernel | computes | used by |
//! |---|---|---|
//! | [`cholesky`], [`cholesky_by_columns`], [`cholesky_in_place`], [`cholesky6`], [`cholesky3`] | `A = L Lᵀ` in place, any size; 6×6 / 3×3 instances of the same loop | `M` (Eq. 11), `H*` (docs/theory.md §4.3), `H_b`, `K + W` (Eq. 31), `IA₀` ([`crate::aba()`]) |
//! | [`lower_solve`], [`upper_solve`], [`cholesky_solve`], [`lower_solve_in_place`], [`cholesky_solve_in_place`], [`solve_spd6`] | `L⁻¹B`, `L⁻ᵀB`, `A⁻¹B` | the same |
//! | [`pivoted_cholesky`] | `Pᵀ S P = RᵀR` | the IME's `AᵀA` (Eq. 18) |
//! | [`householder_qr`], [`householder_qr_pivoted`], [`apply_qt`], [`apply_q`] | `A (P) = Q R`, `Qᵀ B`, `Q B` | `Λ*`, the index (Eq. 13), docs/theory.md §2.3 |
//! | [`gram`], [`gram_factor`], [`gram_accurate`] | `AᵀA = RᵀR` when `κ(A)` allows | the same, faster |
//! | [`jacobi_svd`], [`right_singular`], [`descending`] | one-sided Jacobi `B V = U Σ` | the ellipsoid's axes (Eq. 18) |
//! | [`upper_inverse`], [`lower_inverse`], [`frobenius`] | `R⁻¹`, `L⁻¹`, `‖·‖_F` | `Λ = R⁻¹R⁻ᵀ` (Eq. 11) |
//! | [`all_finite`] | no NaN or ±∞ | every result check |
//!
//! nalgebra's own fixed-size decompositions (`Cholesky<f64, U6>`, `SVD`) are used directly where
//! they do not allocate and are as fast (`K`, `Λ*` and `W⁻¹` in [`mod@crate::free_flying`]); the
//! kernels here are the ones the `linalg` criterion bench of `spacearm-capability` shows faster,
//! or that need what nalgebra does not give: a pivot tolerance and the failed pivot, a leading
//! block of a larger buffer, a dynamic size without allocating, column pivoting, the relative
//! accuracy of a Jacobi SVD.

mod cholesky;
mod qr;
mod svd;
mod triangular;

pub use cholesky::{
    cholesky, cholesky_by_columns, cholesky_in_place, cholesky_solve, cholesky_solve_in_place, cholesky3, cholesky6, lower_solve, lower_solve_in_place,
    pivoted_cholesky, solve_spd6, upper_solve,
};
pub use qr::{
    GRAM_RTOL, apply_q, apply_qt, gram, gram_accurate, gram_factor, householder_qr, householder_qr_in_place, householder_qr_pivoted,
    householder_qr_pivoted_in_place, upper6,
};
pub use svd::{descending, jacobi_svd, right_singular};
pub use triangular::{frobenius, lower_inverse, upper_inverse};

/// A pivot at which a Cholesky factorization stopped: its index (the column of `L`, or the step
/// of [`pivoted_cholesky`]) and the value `L_jj²` that was not positive (or not finite, or not
/// above the caller's tolerance).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pivot {
    /// The column (step) at which the factorization stopped.
    pub index: usize,
    /// The rejected `L_jj²`.
    pub value: f64,
}

/// No infinity or NaN in `x` (a branch-free reduction the compiler vectorizes).
#[inline]
pub fn all_finite(x: &[f64]) -> bool {
    const EXP: u64 = 0x7ff0_0000_0000_0000;
    !x.iter().fold(false, |bad, v| bad | (v.to_bits() & EXP == EXP))
}
