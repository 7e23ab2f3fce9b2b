//! The singular values and right singular vectors of the `M × M` triangular factor `R` of the
//! free-flying IME kernel ([`crate::ImeWorkspace`]): one-sided (Hestenes) Jacobi on the columns
//! of `Rᵀ` (the rows of `R`), as [`spacearm_dynamics::linalg::right_singular`], with a sharper
//! end: the sweeps stop after the first one whose rotations were all small, instead of running
//! one more sweep to find nothing left to rotate.
//!
//! Why that is exact to working precision: cyclic Jacobi converges quadratically once the
//! columns are nearly orthogonal (the largest cosine `c_k` between two columns at sweep `k`
//! gives `c_{k+1} ≲ c_k² / δ`, `δ` the relative gap of the singular values). A sweep whose every
//! cosine is at most [`SMALL`] = 1e-8 leaves cosines of about 1e-16 / δ: the singular values
//! (column lengths, which move by the square of the cosines) are exact to rounding, and each
//! singular vector is off by about 1e-16 / δ, below the rounding of the data it is computed from
//! wherever the vector is defined by its gap. On the 1024 random states of sat7 the iteration
//! takes 4–6 sweeps (6-D; 3–5 in 3-D), of which this drops the last, a verification sweep of
//! `M(M−1)/2` dot products and no rotation (most of the cost is the ~37 full rotations of the
//! first three sweeps in 6-D). Measured with the kernel's other changes: 29.8k → 26.6k
//! instructions per 6-D kernel call (`examples/ime_count.rs`).

use nalgebra::Matrix6;
use spacearm_dynamics::linalg::jacobi_svd;

/// Sweeps after which the iteration gives up (it converges in 4–6 for `M = 6`).
const MAX_SWEEPS: usize = 40;

/// A sweep whose largest column cosine `|γ| / √(αβ)` is at most this ends the iteration.
const SMALL: f64 = 1e-8;

/// The `m(m−1)/2` index pairs of a sweep in round-robin order (Brent & Luk): consecutive pairs
/// within a round are disjoint, so their rotations do not wait on each other.
const fn round_robin(m: usize) -> ([(usize, usize); 15], usize) {
    let mut pairs = [(0, 0); 15];
    let mut count = 0;
    let players = m + m % 2;
    let mut pos = [0, 1, 2, 3, 4, 5];
    let mut round = 0;
    while round + 1 < players {
        let mut i = 0;
        while i < players / 2 {
            let (a, b) = (pos[i], pos[players - 1 - i]);
            if a < m && b < m && count < pairs.len() {
                pairs[count] = if a < b { (a, b) } else { (b, a) };
                count += 1;
            }
            i += 1;
        }
        let last = pos[players - 1];
        let mut k = players - 1;
        while k > 1 {
            pos[k] = pos[k - 1];
            k -= 1;
        }
        if players > 1 {
            pos[1] = last;
        }
        round += 1;
    }
    (pairs, count)
}

/// The rotation `(t, c, s)` (`t = tan θ`, |θ| ≤ π/4) that makes two columns of squared lengths
/// `alpha`, `beta` and inner product `gamma ≠ 0` orthogonal (Rutishauser's; the same as
/// `spacearm_dynamics::linalg`'s).
#[inline(always)]
fn rotation(alpha: f64, beta: f64, gamma: f64) -> (f64, f64, f64) {
    let d = beta - alpha;
    let g = 2.0 * gamma;
    if g.abs() <= 1e-8 * d.abs() {
        let t = g / (2.0 * d);
        return (t, 1.0, t);
    }
    let h = (d * d + g * g).sqrt();
    if h.is_finite() {
        let u = d.abs() + h;
        let t = if d < 0.0 { -g } else { g } / u;
        let c = (u / (2.0 * h)).sqrt();
        (t, c, c * t)
    } else {
        let zeta = d / g;
        let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
        let c = 1.0 / (1.0 + t * t).sqrt();
        (t, c, c * t)
    }
}

/// `x · y` in two interleaved partial sums (even and odd entries), so that the products and
/// sums run two to a vector register.
#[inline(always)]
fn dot<const M: usize>(x: &[f64; M], y: &[f64; M]) -> f64 {
    let mut s = [0.0f64; 2];
    for i in 0..M {
        s[i % 2] += x[i] * y[i];
    }
    s[0] + s[1]
}

#[inline(always)]
fn norm_sq<const M: usize>(x: &[f64; M]) -> f64 {
    dot(x, x)
}

/// Singular values (unsorted) and right singular vectors (columns of the returned matrix, `j` ↔
/// `sigma[j]`) of the leading `M × M` block of `r`, by one-sided Jacobi on the columns of `rᵀ`:
/// `rᵀ W = U Σ` makes `r = W Σ Uᵀ`, the right singular vectors are the final columns
/// normalized. Falls back to [`jacobi_svd`] when a singular value is zero to working precision
/// (its column then gives no direction). `None` on non-finite input or no convergence.
pub(crate) fn right_singular<const M: usize>(r: &Matrix6<f64>) -> Option<([f64; 6], Matrix6<f64>)> {
    let mut a = [[0.0f64; M]; M]; // a[j] = row j of r = column j of rᵀ
    for (j, col) in a.iter_mut().enumerate() {
        for (i, x) in col.iter_mut().enumerate() {
            *x = r[(j, i)];
        }
    }
    let mut norms = [0.0f64; M];
    for j in 0..M {
        norms[j] = norm_sq(&a[j]);
    }
    let tol = f64::EPSILON * M as f64;
    let tol_sq = tol * tol;
    let small_sq = SMALL * SMALL;
    // Columns this small against ‖R‖_F are zero to working precision.
    let floor = (f64::EPSILON * f64::EPSILON) * norms.iter().sum::<f64>();
    let (pairs, count) = const { round_robin(M) };
    let mut converged = false;
    for _ in 0..MAX_SWEEPS {
        let mut large = false;
        for &(p, q) in &pairs[..count] {
            let (alpha, beta) = (norms[p], norms[q]);
            let (x, y) = (a[p], a[q]);
            let gamma = dot(&x, &y);
            let g2 = gamma * gamma;
            if gamma == 0.0 || alpha <= floor || beta <= floor || g2 <= tol_sq * (alpha * beta) {
                continue;
            }
            large |= g2 > small_sq * (alpha * beta);
            let (t, c, s) = rotation(alpha, beta, gamma);
            let (mut xp, mut xq) = ([0.0f64; M], [0.0f64; M]);
            for i in 0..M {
                xp[i] = c * x[i] - s * y[i];
                xq[i] = s * x[i] + c * y[i];
            }
            a[p] = xp;
            a[q] = xq;
            norms[p] = alpha - t * gamma;
            norms[q] = beta + t * gamma;
        }
        if !norms.iter().all(|x| x.is_finite()) {
            return None;
        }
        if !large {
            converged = true;
            break;
        }
        // The running updates cancel for a column that a rotation made small: recompute.
        for j in 0..M {
            norms[j] = norm_sq(&a[j]);
        }
    }
    if !converged {
        return None;
    }
    let mut sigma = [0.0f64; 6];
    for j in 0..M {
        sigma[j] = norm_sq(&a[j]).sqrt();
    }
    let frobenius = sigma[..M].iter().map(|s| s * s).sum::<f64>().sqrt();
    if sigma[..M].iter().any(|&s| s <= 2.0 * f64::EPSILON * frobenius) {
        return jacobi_svd(r, M);
    }
    let mut w = Matrix6::zeros();
    for j in 0..M {
        let inv = 1.0 / sigma[j];
        for i in 0..M {
            w[(i, j)] = a[j][i] * inv;
        }
    }
    Some((sigma, w))
}

#[cfg(test)]
mod tests {
    use super::*;
    use spacearm_testutil::Rng;

    /// Against an independent SVD: nalgebra's singular values of `R` (values only: with vectors it
    /// can be off, dimforge/nalgebra#1211), and `W` orthogonal with `(R W)ᵀ (R W) = Σ²`, formed
    /// explicitly.
    #[test]
    fn matches_an_independent_svd_on_graded_and_random_triangles() {
        let mut rng = Rng(7);
        for case in 0..400 {
            let m = 1 + case % 6;
            let grade: f64 = [1.0, 1e-2, 1e-5][case % 3];
            let mut r = Matrix6::zeros();
            for i in 0..m {
                for j in i..m {
                    r[(i, j)] = rng.range(-1.0, 1.0) * grade.powi(i as i32);
                }
            }
            let (sigma, w) = match m {
                1 => right_singular::<1>(&r),
                2 => right_singular::<2>(&r),
                3 => right_singular::<3>(&r),
                4 => right_singular::<4>(&r),
                5 => right_singular::<5>(&r),
                _ => right_singular::<6>(&r),
            }
            .unwrap();
            let rd = nalgebra::DMatrix::from_fn(m, m, |i, j| r[(i, j)]);
            let mut want: Vec<f64> = rd.singular_values().iter().copied().collect();
            want.sort_by(|a, b| b.partial_cmp(a).unwrap());
            let mut got: Vec<f64> = sigma[..m].to_vec();
            got.sort_by(|a, b| b.partial_cmp(a).unwrap());
            for k in 0..m {
                // Golub–Kahan is accurate to ε σ_max absolute.
                assert!((got[k] - want[k]).abs() <= 1e-13 * want[0], "case {case}: {got:?} vs {want:?}");
            }
            let wd = nalgebra::DMatrix::from_fn(m, m, |i, j| w[(i, j)]);
            let wtw = wd.transpose() * &wd;
            assert!((wtw - nalgebra::DMatrix::identity(m, m)).amax() < 1e-13, "case {case}: W not orthogonal");
            // R W = U Σ with U orthogonal: (R W)ᵀ (R W) = Σ², to the rounding of the product
            // R W (ε‖R‖ absolute per column).
            let rw = &rd * &wd;
            let g = rw.transpose() * &rw;
            let noise = 1e-13 * got[0];
            for i in 0..m {
                for j in 0..m {
                    let want = if i == j { sigma[i] * sigma[i] } else { 0.0 };
                    let tol = 10.0 * noise * (sigma[i].max(sigma[j]) + noise);
                    assert!((g[(i, j)] - want).abs() <= tol, "case {case}: ({i}, {j}) {} vs {want}, σ {sigma:?}", g[(i, j)]);
                }
            }
        }
    }

    #[test]
    fn non_finite_input_is_none() {
        let mut r = Matrix6::identity();
        r[(0, 1)] = f64::NAN;
        assert!(right_singular::<6>(&r).is_none());
    }
}
