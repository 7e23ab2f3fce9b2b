//! Input checks shared by the public functions: shapes, finiteness, torque limits, SPD matrices,
//! and a non-panicking SVD.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn, SVD};

use crate::error::{CapabilityError, Result};

/// Relative tolerance of the symmetry check: `|a_ij − a_ji| ≤ 1e-9 · max |a_kl|`.
const SYMMETRY_RTOL: f64 = 1e-9;

/// Errors unless `m` is `rows×cols`; `why` explains the required shape (formatted only on error:
/// pass `format_args!`, not a `format!`ed string, on hot paths).
pub(crate) fn matrix_shape(argument: &'static str, m: &DMatrix<f64>, rows: usize, cols: usize, why: impl std::fmt::Display) -> Result<()> {
    if m.shape() != (rows, cols) {
        return Err(CapabilityError::Shape { argument, found: format!("{}×{}", m.nrows(), m.ncols()), expected: format!("{rows}×{cols} ({why})") });
    }
    Ok(())
}

/// Errors unless `v` has length `len`; `why` explains the required length (formatted only on
/// error).
pub(crate) fn vector_len(argument: &'static str, v: &DVector<f64>, len: usize, why: impl std::fmt::Display) -> Result<()> {
    if v.len() != len {
        return Err(CapabilityError::Shape { argument, found: format!("of length {}", v.len()), expected: format!("of length {len} ({why})") });
    }
    Ok(())
}

/// Errors on the first NaN/±∞ entry of `m`, naming its row and column.
pub(crate) fn finite_matrix(argument: &'static str, m: &DMatrix<f64>) -> Result<()> {
    for c in 0..m.ncols() {
        for r in 0..m.nrows() {
            let value = m[(r, c)];
            if !value.is_finite() {
                return Err(CapabilityError::NonFinite { argument, position: format!("row {r}, column {c}"), value });
            }
        }
    }
    Ok(())
}

/// Errors on the first NaN/±∞ entry of `v`, naming its index.
pub(crate) fn finite_vector(argument: &'static str, v: &DVector<f64>) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(CapabilityError::NonFinite { argument, position: format!("index {i}"), value: v[i] }),
        None => Ok(()),
    }
}

/// Checks `τ^lim` (length `n`, each finite and > 0; docs/theory.md §2.1, Eq. 14), and each at
/// least [`crate::TORQUE_LIMIT_RTOL`] times the largest.
pub(crate) fn torque_limits(limits: &DVector<f64>, n: usize) -> Result<()> {
    vector_len("torque_limits", limits, n, "one per joint")?;
    if let Some(joint) = limits.iter().position(|&t| !(t.is_finite() && t > 0.0)) {
        return Err(CapabilityError::TorqueLimit { joint, value: limits[joint] });
    }
    match crate::model_task::tiny_limit(limits.as_slice()) {
        Some((index, value, largest)) => Err(CapabilityError::TorqueLimitTooSmall { index, joint: None, value, largest, from_model: false }),
        None => Ok(()),
    }
}

/// Checks that a square, finite `m` is symmetric and positive definite; returns its Cholesky
/// factorization `m = L Lᵀ`.
pub(crate) fn spd(argument: &'static str, m: &DMatrix<f64>) -> Result<Cholesky<f64, Dyn>> {
    finite_matrix(argument, m)?;
    let scale = m.amax();
    let n = m.nrows().min(m.ncols());
    let asymmetry = (0..n).flat_map(|c| (0..c).map(move |r| (r, c))).map(|(r, c)| (m[(r, c)] - m[(c, r)]).abs()).fold(0.0, f64::max);
    let tolerance = SYMMETRY_RTOL * scale;
    if asymmetry > tolerance {
        return Err(CapabilityError::NotSymmetric { argument, asymmetry, tolerance });
    }
    let chol = Cholesky::new(m.clone()).ok_or(CapabilityError::NotPositiveDefinite { argument })?;
    // Cholesky accepts pivots that are positive but lost to rounding (a singular matrix plus
    // round-off); require pivot² > ε · max|m_ij|, i.e. a condition number below about 1/ε.
    let l = chol.l_dirty();
    let min_pivot = (0..m.nrows()).map(|i| l[(i, i)]).fold(f64::INFINITY, f64::min);
    if !(min_pivot > 0.0 && min_pivot * min_pivot > f64::EPSILON * scale) {
        return Err(CapabilityError::NotPositiveDefinite { argument });
    }
    Ok(chol)
}

/// Errors unless every computed value is finite (guards intermediate overflow).
pub(crate) fn finite_result<'a>(what: &'static str, values: impl IntoIterator<Item = &'a f64>) -> Result<()> {
    if values.into_iter().all(|x| x.is_finite()) { Ok(()) } else { Err(CapabilityError::Numerical { what }) }
}

/// SVD with singular values sorted descending, without the panics of `SVD::new` (non-finite
/// input, overflow inside the iteration, non-convergence). The matrix is scaled by its largest
/// entry first, so any finite input is safe; the singular values are scaled back.
pub(crate) fn svd(what: &'static str, m: DMatrix<f64>, compute_u: bool, compute_v: bool) -> Result<SVD<f64, Dyn, Dyn>> {
    finite_result(what, m.iter())?;
    let scale = m.amax();
    let scaled = if scale > 0.0 { m / scale } else { m };
    let max_iterations = 1000 * (scaled.nrows() + scaled.ncols()).max(1);
    let mut svd = SVD::try_new_unordered(scaled, compute_u, compute_v, f64::EPSILON * 5.0, max_iterations).ok_or(CapabilityError::Numerical { what })?;
    if !svd.singular_values.iter().all(|s| s.is_finite()) {
        return Err(CapabilityError::Numerical { what });
    }
    svd.sort_by_singular_values();
    if scale > 0.0 {
        svd.singular_values *= scale;
    }
    finite_result(what, svd.singular_values.iter())?;
    Ok(svd)
}
