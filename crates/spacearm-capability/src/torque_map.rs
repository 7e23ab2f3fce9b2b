//! The free-flying torque map `A = L⁻¹ Q*` (docs/theory.md §4.5, Eq. 35) by one Householder QR
//! of `G = L_H⁻¹ J*ᵀ`, without forming `Λ*`.
//!
//! With `H* = L_H L_Hᵀ` and `G = Q_G R_G` (thin QR, `Q_G` N×M): `Λ*⁻¹ = GᵀG = R_Gᵀ R_G` and
//! `J*ᵀ = L_H G`, so
//!
//! ```text
//! J*ᵀ Λ* = L_H Q_G R_G⁻ᵀ                                    (Eq. 11 with J*, H*)
//! Q*     = J*ᵀ (I + Λ* M_p⁻¹) = L_H Q_G B,   B = R_G + R_G⁻ᵀ M_p⁻¹   (Eq. 35)
//! A      = L⁻¹ Q*                                         (Eqs. 15–17)
//! ```
//!
//! (the DME's `B = R_G⁻ᵀ`, §2.2). Near a singular posture `Λ*` grows as `1/σ_min(G)²` while
//! `J*ᵀ Λ*` grows as `1/σ_min(G)` only: forming `Λ*` and multiplying by `J*ᵀ` leaves rounding of
//! `ε/σ_min(G)²` on every direction of `Q*`, including the well-conditioned ones that set the
//! long semi-axes. Here the one large factor `R_G⁻ᵀ` is applied once, and the rest are
//! orthogonal (`Q_G`) or fixed by `H*` (`L_H`): the error stays relative to each factor.
//! `M ≤ 6`; every M×M piece lives on the stack.

use nalgebra::Matrix6;
use spacearm_dynamics::linalg::{apply_q, cholesky_solve, frobenius, householder_qr, jacobi_svd, upper_inverse};
use spacearm_dynamics::opspace::LambdaError;

use crate::rows;

/// `R_G` and `R_G⁻¹` (leading M×M) of `G = Q_G R_G`, factored in place in `g` (N×M, N ≥ M,
/// reflectors below the diagonal and in `tau`), after the full-row-rank test on `J*` of
/// [`spacearm_dynamics::opspace::lambda_from_g`]: `σ_min(G) > rank_rtol · σ_max(G)`, decided by
/// `κ(R_G) ≤ ‖R_G‖_F ‖R_G⁻¹‖_F` when that bound is small, else by the singular values of `R_G`.
pub(crate) fn factor_g(g: &mut [f64], n: usize, m: usize, tau: &mut [f64; 6], rank_rtol: f64) -> Result<(Matrix6<f64>, Matrix6<f64>), LambdaError> {
    rank_checked(householder_qr(g, n, m, tau), m, rank_rtol)
}

/// `(R_G, R_G⁻¹)` after the rank test of [`factor_g`] on `R_G` (leading M×M, upper).
pub(crate) fn rank_checked(r: Matrix6<f64>, m: usize, rank_rtol: f64) -> Result<(Matrix6<f64>, Matrix6<f64>), LambdaError> {
    let r_inv = upper_inverse(&r, m);
    let bound = frobenius(&r, m) * frobenius(&r_inv, m);
    rank_test(r, r_inv, bound, m, rank_rtol)
}

/// [`rank_checked`] for a constant `M` (the kernel by rows): the inverse and the norms of
/// [`rows`], unrolled.
pub(crate) fn rank_checked_m<const M: usize>(r: Matrix6<f64>, rank_rtol: f64) -> Result<(Matrix6<f64>, Matrix6<f64>), LambdaError> {
    let r_inv = rows::upper_inverse::<M>(&r);
    let bound = rows::frobenius::<M>(&r) * rows::frobenius::<M>(&r_inv);
    rank_test(r, r_inv, bound, M, rank_rtol)
}

/// The rank decision of [`rank_checked`] given `bound = ‖R‖_F ‖R⁻¹‖_F ≥ κ(R)`.
fn rank_test(r: Matrix6<f64>, r_inv: Matrix6<f64>, bound: f64, m: usize, rank_rtol: f64) -> Result<(Matrix6<f64>, Matrix6<f64>), LambdaError> {
    if !(bound.is_finite() && bound * rank_rtol < 1.0) {
        let (sigma, _) = jacobi_svd(&r, m).ok_or(LambdaError::Numerical("the SVD of L_M⁻¹Jᵀ"))?;
        let (lo, hi) = sigma[..m].iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &s| (lo.min(s), hi.max(s)));
        let rank = sigma[..m].iter().filter(|&&s| s > rank_rtol * hi).count();
        if rank < m {
            return Err(LambdaError::Rank { rank, smallest: lo * lo });
        }
    }
    Ok((r, r_inv))
}

/// What multiplies `R_G⁻ᵀ` in `B` (leading M×M of 6×6 buffers).
pub(crate) enum PayloadSolve<'a> {
    /// The DME: `B = R_G⁻ᵀ`.
    None,
    /// `M_p = L_p L_pᵀ` (lower triangle of `l`, `inv[k] = 1 / (L_p)_kk`).
    Cholesky { l: &'a Matrix6<f64>, inv: &'a [f64; 6] },
    /// `M_p⁻¹` itself.
    Inverse(&'a Matrix6<f64>),
}

/// `B = R_G + R_G⁻ᵀ M_p⁻¹` (M×M; `R_G⁻ᵀ` alone for the DME), so that `Q* = L_H Q_G B`.
pub(crate) fn core(r: &Matrix6<f64>, r_inv: &Matrix6<f64>, m: usize, payload: PayloadSolve<'_>) -> Matrix6<f64> {
    let mut b = Matrix6::zeros();
    match payload {
        PayloadSolve::None => {
            for i in 0..m {
                for j in 0..=i {
                    b[(i, j)] = r_inv[(j, i)];
                }
            }
        }
        PayloadSolve::Cholesky { l, inv } => {
            // R_G⁻ᵀ M_p⁻¹ = (M_p⁻¹ R_G⁻¹)ᵀ, M_p symmetric.
            let mut y = *r_inv;
            cholesky_solve(l.as_slice(), 6, &inv[..m], m, &mut y.as_mut_slice()[..6 * m], 6);
            for i in 0..m {
                for j in 0..m {
                    b[(i, j)] = r[(i, j)] + y[(j, i)];
                }
            }
        }
        PayloadSolve::Inverse(mp_inv) => {
            for j in 0..m {
                for i in 0..m {
                    let x: f64 = (0..=i).map(|k| r_inv[(k, i)] * mp_inv[(k, j)]).sum();
                    b[(i, j)] = r[(i, j)] + x;
                }
            }
        }
    }
    b
}

/// [`core`] for a constant `M` (the kernel by rows), on rows of `M` entries: the same `B`, the
/// products and the substitutions with `L_p` as row updates that unroll.
pub(crate) fn core_m<const M: usize>(r: &Matrix6<f64>, r_inv: &Matrix6<f64>, payload: PayloadSolve<'_>) -> Matrix6<f64> {
    let (rs, ri) = (r.as_slice(), r_inv.as_slice());
    // Row i of R_G⁻ᵀ X is Σ_k (R_G⁻¹)_ki · row k of X (k ≤ i).
    let mut rows = [[0.0f64; M]; M];
    match payload {
        PayloadSolve::None => {
            for (i, row) in rows.iter_mut().enumerate() {
                for (j, x) in row.iter_mut().enumerate().take(i + 1) {
                    *x = ri[6 * i + j];
                }
            }
        }
        PayloadSolve::Cholesky { l, inv } => {
            // Y = M_p⁻¹ R_G⁻¹ by rows (L_p Z = R_G⁻¹, L_pᵀ Y = Z), then B = R_G + Yᵀ.
            let ls = l.as_slice();
            let mut y = [[0.0f64; M]; M];
            for k in 0..M {
                let mut z = [0.0f64; M];
                for (j, x) in z.iter_mut().enumerate() {
                    *x = ri[6 * j + k];
                }
                for (l_kc, yc) in (0..k).map(|c| ls[6 * c + k]).zip(&y[..k]) {
                    for j in 0..M {
                        z[j] -= l_kc * yc[j];
                    }
                }
                for x in &mut z {
                    *x *= inv[k];
                }
                y[k] = z;
            }
            for k in (0..M).rev() {
                let col = &ls[6 * k..6 * k + 6];
                let mut z = y[k];
                for (c, yc) in y.iter().enumerate().skip(k + 1) {
                    for j in 0..M {
                        z[j] -= col[c] * yc[j];
                    }
                }
                for x in &mut z {
                    *x *= inv[k];
                }
                y[k] = z;
            }
            for (i, row) in rows.iter_mut().enumerate() {
                for (j, x) in row.iter_mut().enumerate() {
                    *x = y[j][i];
                }
            }
        }
        PayloadSolve::Inverse(mp_inv) => {
            // Row k of M_p⁻¹ (as given, not assumed symmetric to the last bit).
            let ms = mp_inv.as_slice();
            let mut m_rows = [[0.0f64; M]; M];
            for (k, row) in m_rows.iter_mut().enumerate() {
                for (j, x) in row.iter_mut().enumerate() {
                    *x = ms[6 * j + k];
                }
            }
            for (i, row) in rows.iter_mut().enumerate() {
                for (k, mk) in m_rows.iter().enumerate().take(i + 1) {
                    let c = ri[6 * i + k];
                    for j in 0..M {
                        row[j] += c * mk[j];
                    }
                }
            }
        }
    }
    let mut b = Matrix6::zeros();
    let bs = b.as_mut_slice();
    let dme = matches!(payload, PayloadSolve::None);
    for (i, row) in rows.iter().enumerate() {
        for (j, x) in row.iter().enumerate() {
            bs[6 * j + i] = if dme { *x } else { rs[6 * j + i] + x };
        }
    }
    b
}

/// `Q* = L_H Q_G B` into `q` and `A = L⁻¹ Q*` into `a` (both N×M, column-major): `[B; 0]`, the
/// reflectors of `Q_G` (`qr_g`, `tau` from [`factor_g`]), then the lower triangle of `l_h`
/// (N×N) column by column, then the rows scaled by `limits_inv = 1/τ^lim`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn torque_map(l_h: &[f64], qr_g: &[f64], tau: &[f64; 6], b: &Matrix6<f64>, limits_inv: &[f64], n: usize, m: usize, q: &mut [f64], a: &mut [f64]) {
    for (j, col) in q.chunks_exact_mut(n).enumerate().take(m) {
        col.fill(0.0);
        for i in 0..m {
            col[i] = b[(i, j)];
        }
    }
    apply_q(qr_g, tau, n, m, q);
    for (col, a_col) in q.chunks_exact_mut(n).zip(a.chunks_exact_mut(n)).take(m) {
        lower_multiply(l_h, n, col);
        for ((x, y), r) in a_col.iter_mut().zip(col.iter()).zip(limits_inv) {
            *x = y * r;
        }
    }
}

/// `y ← L y` for the lower triangle of the column-major `l` (N×N) and `y` (N): the last column
/// of `L` first (each step reads the still unchanged `y_k`).
pub(crate) fn lower_multiply(l: &[f64], n: usize, y: &mut [f64]) {
    for (k, l_col) in l.chunks_exact(n).enumerate().rev() {
        let yk = y[k];
        y[k] = l_col[k] * yk;
        for (y, l) in y[k + 1..].iter_mut().zip(&l_col[k + 1..]) {
            *y += l * yk;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use spacearm_testutil::Rng;

    fn check<const M: usize>(rng: &mut Rng) {
        let mut r = Matrix6::zeros();
        for i in 0..M {
            for j in i..M {
                r[(i, j)] = rng.range(-1.0, 1.0) + if i == j { 2.0 } else { 0.0 };
            }
        }
        let r_inv = rows::upper_inverse::<M>(&r);
        let spd = rng.spd(M);
        let mut l = Matrix6::zeros();
        let chol = spd.clone().cholesky().unwrap().l();
        let mp_inv_d = spd.clone().try_inverse().unwrap();
        let mut mp_inv = Matrix6::zeros();
        for i in 0..M {
            for j in 0..M {
                l[(i, j)] = chol[(i, j)];
                mp_inv[(i, j)] = mp_inv_d[(i, j)];
            }
        }
        let inv: [f64; 6] = std::array::from_fn(|k| if k < M { 1.0 / l[(k, k)] } else { 0.0 });
        // Explicitly: B = R + R⁻ᵀ M_p⁻¹, and R⁻ᵀ for the DME.
        let rd = nalgebra::DMatrix::from_fn(M, M, |i, j| r[(i, j)]);
        let rit = rd.clone().try_inverse().unwrap().transpose();
        let want_ime = &rd + &rit * &mp_inv_d;
        let cases = [
            (core_m::<M>(&r, &r_inv, PayloadSolve::None), rit.clone()),
            (core_m::<M>(&r, &r_inv, PayloadSolve::Cholesky { l: &l, inv: &inv }), want_ime.clone()),
            (core_m::<M>(&r, &r_inv, PayloadSolve::Inverse(&mp_inv)), want_ime.clone()),
        ];
        for (k, (got, want)) in cases.iter().enumerate() {
            for i in 0..6 {
                for j in 0..6 {
                    let w = if i < M && j < M { want[(i, j)] } else { 0.0 };
                    assert!((got[(i, j)] - w).abs() < 1e-12 * want.amax(), "M = {M}, case {k}: ({i}, {j}) {} vs {w}", got[(i, j)]);
                }
            }
        }
    }

    #[test]
    fn core_m_is_r_plus_r_inverse_transpose_times_the_payload_inverse() {
        let mut rng = Rng(3);
        for _ in 0..20 {
            check::<1>(&mut rng);
            check::<3>(&mut rng);
            check::<5>(&mut rng);
            check::<6>(&mut rng);
        }
    }
}
