//! Tall `N × M` matrices stored by rows (`[f64; M]`, `M ≤ 6` a constant): the layout of the
//! free-flying IME kernel ([`crate::ImeWorkspace`]), where `N` (the joints) is known only at run
//! time and `M` (the task axes) is small. Every step of a triangular solve or product with `L_H`
//! (N×N) and of a Householder reflection is then one fixed-width row operation, which the
//! compiler unrolls and vectorizes, instead of a short column loop of run-time length.
//!
//! The Householder layout is LAPACK's (`geqr2`), as in `spacearm_dynamics::linalg`: reflector
//! `k` is `I − τ_k u uᵀ`, `u = [0…0, 1, v]` with `v` below the diagonal of column `k`.

use nalgebra::Matrix6;

/// `y ← y + α x` on one row.
#[inline(always)]
fn axpy<const M: usize>(y: &mut [f64; M], alpha: f64, x: &[f64; M]) {
    for j in 0..M {
        y[j] += alpha * x[j];
    }
}

/// `X ← L⁻¹ X` (forward substitution, by columns of `L`): `L` the lower triangle of the
/// column-major `l` (`N × N`, `N = x.len()`), `inv[k] = 1 / L_kk`.
pub(crate) fn lower_solve<const M: usize>(l: &[f64], inv: &[f64], x: &mut [[f64; M]]) {
    let n = x.len();
    for (k, col) in l.chunks_exact(n).enumerate().take(n) {
        let mut xk = x[k];
        for v in &mut xk {
            *v *= inv[k];
        }
        x[k] = xk;
        for (xi, lik) in x[k + 1..].iter_mut().zip(&col[k + 1..]) {
            axpy(xi, -lik, &xk);
        }
    }
}

/// `X ← L X`, `L` the lower triangle of the column-major `l` (`N × N`): last column first, so
/// each step reads a row not yet overwritten.
pub(crate) fn lower_multiply<const M: usize>(l: &[f64], x: &mut [[f64; M]]) {
    let n = x.len();
    for (k, col) in l.chunks_exact(n).enumerate().take(n).rev() {
        let xk = x[k];
        for (v, s) in x[k].iter_mut().zip(&xk) {
            *v = col[k] * s;
        }
        for (xi, lik) in x[k + 1..].iter_mut().zip(&col[k + 1..]) {
            axpy(xi, *lik, &xk);
        }
    }
}

/// Householder QR `A P = Q R` in place (`N ≥ M` rows; reflectors below the diagonal, factors in
/// `tau[..M]`), with column pivoting (the remaining column of largest norm first, norms
/// recomputed at each step) when `perm` is given: column `k` of `A P` is column `perm[k]` of `A`
/// (the columns of `a` are permuted in place). Returns `R` as the leading `M × M` block.
pub(crate) fn householder_qr<const M: usize>(a: &mut [[f64; M]], tau: &mut [f64; 6], mut perm: Option<&mut [usize; 6]>) -> Matrix6<f64> {
    let n = a.len();
    if let Some(p) = perm.as_deref_mut() {
        *p = [0, 1, 2, 3, 4, 5];
    }
    for k in 0..n.min(M) {
        if let Some(p) = perm.as_deref_mut() {
            let mut norms = [0.0f64; M];
            for row in &a[k..] {
                for j in 0..M {
                    norms[j] += row[j] * row[j];
                }
            }
            let mut best = k;
            for j in k + 1..M {
                if norms[j] > norms[best] {
                    best = j;
                }
            }
            if best != k {
                for row in a.iter_mut() {
                    row.swap(k, best);
                }
                p.swap(k, best);
            }
        }
        let alpha = a[k][k];
        let norm_sq: f64 = a[k + 1..].iter().map(|r| r[k] * r[k]).sum();
        if norm_sq == 0.0 {
            tau[k] = 0.0;
            continue;
        }
        let norm = (alpha * alpha + norm_sq).sqrt();
        let beta = if alpha >= 0.0 { -norm } else { norm };
        let scale = 1.0 / (alpha - beta);
        for r in &mut a[k + 1..] {
            r[k] *= scale;
        }
        let t = (beta - alpha) / beta;
        tau[k] = t;
        a[k][k] = beta;
        // Columns k+1..M: s = t (a_k + Σ v_i a_i), a_k −= s, a_i −= v_i s (the reflected
        // columns 0..=k masked out of s).
        let mut s = a[k];
        for r in &a[k + 1..] {
            axpy(&mut s, r[k], r);
        }
        for (j, x) in s.iter_mut().enumerate() {
            *x = if j > k { *x * t } else { 0.0 };
        }
        axpy(&mut a[k], -1.0, &s);
        for r in &mut a[k + 1..] {
            let v = r[k];
            axpy(r, -v, &s);
        }
    }
    let mut r = Matrix6::zeros();
    for (i, row) in a.iter().enumerate().take(M) {
        for j in i..M {
            r[(i, j)] = row[j];
        }
    }
    r
}

/// `Y ← Q Y` for `Q` of [`householder_qr`] (`qr`, `tau`; reflectors in reverse order): on
/// `Y = [X; 0]` this forms `Q₁ X`, the thin factor times `X`, without forming `Q₁`.
pub(crate) fn apply_q<const M: usize, const K: usize>(qr: &[[f64; M]], tau: &[f64; 6], y: &mut [[f64; K]]) {
    let n = qr.len();
    for k in (0..n.min(M)).rev() {
        let t = tau[k];
        if t == 0.0 {
            continue;
        }
        let mut s = y[k];
        for (r, yi) in qr[k + 1..].iter().zip(&y[k + 1..]) {
            axpy(&mut s, r[k], yi);
        }
        for x in &mut s {
            *x *= t;
        }
        axpy(&mut y[k], -1.0, &s);
        for (r, yi) in qr[k + 1..].iter().zip(&mut y[k + 1..]) {
            axpy(yi, -r[k], &s);
        }
    }
}

/// Inverse of the upper-triangular leading `M × M` block of `r` (entries ±∞/NaN when `r` is
/// singular): back substitution on `R X = I` column by column, each step one update with a
/// contiguous column of `r` (as `spacearm_dynamics::linalg::upper_inverse`, in the column
/// order).
pub(crate) fn upper_inverse<const M: usize>(r: &Matrix6<f64>) -> Matrix6<f64> {
    let rs = r.as_slice();
    let mut inv = [0.0f64; M];
    for (k, x) in inv.iter_mut().enumerate() {
        *x = 1.0 / rs[7 * k];
    }
    let mut x = Matrix6::zeros();
    for (j, out) in x.as_mut_slice().chunks_exact_mut(6).enumerate().take(M) {
        let mut b = [0.0f64; M];
        b[j] = inv[j];
        for k in (0..j + 1).rev() {
            if k < j {
                b[k] *= inv[k];
            }
            let (xk, col) = (b[k], &rs[6 * k..6 * k + 6]);
            for i in 0..k {
                b[i] -= xk * col[i];
            }
        }
        out[..M].copy_from_slice(&b);
    }
    x
}

/// Frobenius norm of the leading `M × M` block.
pub(crate) fn frobenius<const M: usize>(a: &Matrix6<f64>) -> f64 {
    let mut s = [0.0f64; 2];
    for col in a.as_slice().chunks_exact(6).take(M) {
        for (i, x) in col[..M].iter().enumerate() {
            s[i % 2] += x * x;
        }
    }
    (s[0] + s[1]).sqrt()
}

/// `XᵀX` (leading `M × M`, both triangles).
pub(crate) fn gram<const M: usize>(x: &[[f64; M]]) -> Matrix6<f64> {
    let mut s = Matrix6::zeros();
    for row in x {
        for i in 0..M {
            for j in 0..M {
                s[(i, j)] += row[i] * row[j];
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    fn rows<const M: usize>(a: &DMatrix<f64>) -> Vec<[f64; M]> {
        (0..a.nrows()).map(|i| std::array::from_fn(|j| a[(i, j)])).collect()
    }

    #[test]
    fn qr_solves_and_products_match_nalgebra() {
        let n = 7;
        let a = DMatrix::from_fn(n, 4, |i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0 + 0.1 * (i as f64));
        let l = DMatrix::from_fn(n, n, |i, j| {
            if i > j {
                0.3 * ((i + 2 * j) % 5) as f64 - 0.5
            } else if i == j {
                1.0 + i as f64
            } else {
                0.0
            }
        });
        let inv: Vec<f64> = (0..n).map(|i| 1.0 / l[(i, i)]).collect();
        let mut x = rows::<4>(&a);
        lower_solve(l.as_slice(), &inv, &mut x);
        let want = l.clone().solve_lower_triangular(&a).unwrap();
        let mut y = x.clone();
        lower_multiply(l.as_slice(), &mut y);
        for i in 0..n {
            for j in 0..4 {
                assert!((x[i][j] - want[(i, j)]).abs() < 1e-13 * want.amax());
                assert!((y[i][j] - a[(i, j)]).abs() < 1e-13 * a.amax());
            }
        }
        // A P = Q R: Q [R; 0] = A P, and RᵀR = (AP)ᵀ(AP).
        let mut qr = rows::<4>(&a);
        let mut tau = [0.0; 6];
        let mut perm = [0; 6];
        let r = householder_qr(&mut qr, &mut tau, Some(&mut perm));
        let mut back: Vec<[f64; 4]> = (0..n).map(|i| std::array::from_fn(|j| if i < 4 { r[(i, j)] } else { 0.0 })).collect();
        apply_q(&qr, &tau, &mut back);
        for i in 0..n {
            for j in 0..4 {
                assert!((back[i][j] - a[(i, perm[j])]).abs() < 1e-13 * a.amax(), "({i}, {j})");
            }
        }
        for k in 1..4 {
            assert!(r[(k, k)].abs() <= r[(k - 1, k - 1)].abs() * (1.0 + 1e-12), "graded R");
        }
        // R⁻¹ against nalgebra's triangular inverse; ‖·‖_F against nalgebra's norm.
        let mut r6 = nalgebra::Matrix6::zeros();
        for i in 0..4 {
            for j in i..4 {
                r6[(i, j)] = r[(i, j)];
            }
        }
        let inv = upper_inverse::<4>(&r6);
        let r4 = r6.fixed_view::<4, 4>(0, 0).into_owned();
        let want = r4.try_inverse().unwrap();
        for i in 0..6 {
            for j in 0..6 {
                let w = if i < 4 && j < 4 { want[(i, j)] } else { 0.0 };
                assert!((inv[(i, j)] - w).abs() < 1e-13 * want.amax(), "R⁻¹ ({i}, {j})");
            }
        }
        assert!((frobenius::<4>(&r6) - r4.norm()).abs() < 1e-14 * r4.norm());
        let g = gram(&rows::<4>(&a));
        let want = a.transpose() * &a;
        for i in 0..4 {
            for j in 0..4 {
                assert!((g[(i, j)] - want[(i, j)]).abs() < 1e-12 * want.amax());
            }
        }
    }
}
