//! Dense kernels for the task-space sizes (`M ≤ 6` columns) on caller-owned buffers, so the fast
//! capability path ([`crate::workspace`]) allocates nothing: Householder QR of an `N×M` matrix,
//! a one-sided Jacobi SVD of an `M×M` one, triangular inverses.

use nalgebra::Matrix6;

/// Householder QR of the `n × m` column-major `a` (`n ≥ m`, leading dimension `n`), in place:
/// `R` in the upper triangle, the reflector vectors below it (LAPACK `geqr2` layout, `v₀ = 1`
/// implicit), their factors in `tau`. Returns `R` as the leading `m × m` block of a `Matrix6`.
pub(crate) fn householder_qr(a: &mut [f64], n: usize, m: usize, tau: &mut [f64; 6]) -> Matrix6<f64> {
    for k in 0..m {
        householder_step(a, n, m, k, tau);
    }
    upper(a, n, m)
}

/// Reflector `k` of the QR: zeroes column `k` below the diagonal, updates columns `k+1..m`.
fn householder_step(a: &mut [f64], n: usize, m: usize, k: usize, tau: &mut [f64; 6]) {
    let (head, tail) = a.split_at_mut((k + 1) * n);
    let col = &mut head[k * n..];
    let norm_sq: f64 = col[k + 1..].iter().map(|x| x * x).sum();
    let alpha = col[k];
    if norm_sq == 0.0 {
        tau[k] = 0.0;
        return;
    }
    let norm = (alpha * alpha + norm_sq).sqrt();
    let beta = if alpha >= 0.0 { -norm } else { norm };
    let scale = 1.0 / (alpha - beta);
    for x in col[k + 1..].iter_mut() {
        *x *= scale;
    }
    let t = (beta - alpha) / beta;
    tau[k] = t;
    col[k] = beta;
    let v = &col[k + 1..];
    // Apply H = I − τ v vᵀ to the remaining columns.
    for cj in tail.chunks_exact_mut(n).take(m - k - 1) {
        reflect(&mut cj[k..], v, t);
    }
}

/// `c ← (I − τ u uᵀ) c` with `u = [1; v]` (a Householder reflector; `c` empty: nothing).
fn reflect(c: &mut [f64], v: &[f64], t: f64) {
    let Some((top, below)) = c.split_first_mut() else { return };
    let mut s = *top;
    for (x, vi) in below.iter().zip(v) {
        s += vi * x;
    }
    s *= t;
    *top -= s;
    for (x, vi) in below.iter_mut().zip(v) {
        *x -= s * vi;
    }
}

/// The upper triangle of the leading `m × m` block of the column-major `a` (leading dimension `n`).
fn upper(a: &[f64], n: usize, m: usize) -> Matrix6<f64> {
    let mut r = Matrix6::zeros();
    for (j, col) in a.chunks_exact(n).take(m).enumerate() {
        for (i, x) in col.iter().take(j + 1).enumerate() {
            r[(i, j)] = *x;
        }
    }
    r
}

/// [`householder_qr`] with column pivoting (largest remaining column first): `A P = Q R`, `P`
/// given by `perm` (column `k` of `A P` is column `perm[k]` of `A`). The columns of `a` are
/// permuted in place. Makes `R` graded, so [`right_singular`] on it converges in fewer sweeps.
pub(crate) fn householder_qr_pivoted(a: &mut [f64], n: usize, m: usize, tau: &mut [f64; 6], perm: &mut [usize; 6]) -> Matrix6<f64> {
    *perm = [0, 1, 2, 3, 4, 5];
    let mut norms = [0.0f64; 6];
    for (nj, col) in norms.iter_mut().zip(a.chunks_exact(n)).take(m) {
        *nj = col.iter().map(|x| x * x).sum();
    }
    for k in 0..m {
        let mut best = k;
        for j in k + 1..m {
            if norms[j] > norms[best] {
                best = j;
            }
        }
        if best != k {
            let (left, right) = a.split_at_mut(best * n);
            left[k * n..(k + 1) * n].swap_with_slice(&mut right[..n]);
            norms.swap(k, best);
            perm.swap(k, best);
        }
        householder_step(a, n, m, k, tau);
        // Remaining norms below row k (recomputed: downdating loses accuracy).
        for (nj, col) in norms.iter_mut().zip(a.chunks_exact(n)).take(m).skip(k + 1) {
            *nj = col[k + 1..].iter().map(|x| x * x).sum();
        }
    }
    upper(a, n, m)
}

/// `b ← Qᵀ b` for the `n × m` column-major `b`, `Q` from
/// [`householder_qr`] of `qr` (both leading dimension `n`).
pub(crate) fn apply_qt(qr: &[f64], tau: &[f64; 6], n: usize, m: usize, b: &mut [f64]) {
    for (k, v) in qr.chunks_exact(n).take(m).enumerate() {
        let t = tau[k];
        if t == 0.0 {
            continue;
        }
        let v = &v[k + 1..];
        for bj in b.chunks_exact_mut(n).take(m) {
            reflect(&mut bj[k..], v, t);
        }
    }
}

/// Cholesky `A = L Lᵀ` of the `n × n` column-major `a` in place (lower triangle read and
/// overwritten, left-looking on contiguous columns); `inv[j] = 1 / L_jj`. On failure the pivot
/// that was not positive.
pub(crate) fn cholesky_lower(a: &mut [f64], n: usize, inv: &mut [f64]) -> std::result::Result<(), (usize, f64)> {
    for j in 0..n {
        let (left, right) = a.split_at_mut(j * n);
        let col = &mut right[j..n];
        for lk in left.chunks_exact(n) {
            let f = lk[j];
            for (x, l) in col.iter_mut().zip(&lk[j..]) {
                *x -= f * l;
            }
        }
        let d = col[0];
        if d.is_nan() || d <= 0.0 || d.is_infinite() {
            return Err((j, d));
        }
        let d = d.sqrt();
        let r = 1.0 / d;
        inv[j] = r;
        col[0] = d;
        for x in col[1..].iter_mut() {
            *x *= r;
        }
    }
    Ok(())
}

/// `b ← L⁻¹ b` for the columns of length `n` of `b`, `L` and `inv` from [`cholesky_lower`]
/// (column-oriented: each step reads one contiguous column of `L`).
pub(crate) fn lower_solve(l: &[f64], inv: &[f64], n: usize, b: &mut [f64]) {
    for col in b.chunks_exact_mut(n) {
        for (k, lk) in l.chunks_exact(n).enumerate() {
            let x = col[k] * inv[k];
            col[k] = x;
            for (bi, li) in col[k + 1..].iter_mut().zip(&lk[k + 1..]) {
                *bi -= li * x;
            }
        }
    }
}

/// `b ← L⁻ᵀ b` for the columns of length `n` of `b` (`L`, `inv` as [`lower_solve`]).
pub(crate) fn upper_solve(l: &[f64], inv: &[f64], n: usize, b: &mut [f64]) {
    for col in b.chunks_exact_mut(n) {
        for (i, li) in l.chunks_exact(n).enumerate().rev() {
            let s: f64 = li[i + 1..].iter().zip(&col[i + 1..]).map(|(l, x)| l * x).sum();
            col[i] = (col[i] - s) * inv[i];
        }
    }
}

/// No infinity or NaN in `x` (a branch-free reduction the compiler vectorizes).
pub(crate) fn all_finite(x: &[f64]) -> bool {
    const EXP: u64 = 0x7ff0_0000_0000_0000;
    !x.iter().fold(false, |bad, v| bad | (v.to_bits() & EXP == EXP))
}

/// `AᵀA` (leading `m × m`, both triangles) of the `n × m` column-major `a`.
pub(crate) fn gram(a: &[f64], n: usize, m: usize) -> Matrix6<f64> {
    let mut s = Matrix6::zeros();
    for (j, aj) in a.chunks_exact(n).take(m).enumerate() {
        for (i, ai) in a.chunks_exact(n).take(j + 1).enumerate() {
            let x: f64 = ai.iter().zip(aj).map(|(p, q)| p * q).sum();
            s[(i, j)] = x;
            s[(j, i)] = x;
        }
    }
    s
}

/// Cholesky of the leading `m × m` of the symmetric `s` with diagonal pivoting (the largest
/// remaining pivot first): `Pᵀ S P = Rᵀ R`, `R` upper triangular with a positive diagonal, `P`
/// given by `perm` as in [`householder_qr_pivoted`]. For `S = AᵀA` this is the `R` of `A`'s
/// column-pivoted QR (up to the signs of its rows). `None` when a pivot is not positive and finite.
pub(crate) fn pivoted_cholesky(s: &Matrix6<f64>, m: usize, perm: &mut [usize; 6]) -> Option<Matrix6<f64>> {
    *perm = [0, 1, 2, 3, 4, 5];
    // The Schur complement stays in the original indexing; row k of R is kept by original
    // column (`rows[k][i]`) until the order of the later pivots is known.
    let mut w = [[0.0f64; 6]; 6];
    for (i, wi) in w.iter_mut().enumerate().take(m) {
        for (j, x) in wi.iter_mut().enumerate().take(m) {
            *x = s[(i, j)];
        }
    }
    let mut rows = [[0.0f64; 6]; 6];
    let mut done = [false; 6];
    for k in 0..m {
        let mut best = usize::MAX;
        for j in 0..m {
            if !done[j] && (best == usize::MAX || w[j][j] > w[best][best]) {
                best = j;
            }
        }
        let d = w[best][best];
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        done[best] = true;
        perm[k] = best;
        let d = d.sqrt();
        let inv = 1.0 / d;
        let mut row = [0.0f64; 6];
        row[best] = d;
        for j in 0..m {
            if !done[j] {
                row[j] = w[best][j] * inv;
            }
        }
        for i in 0..m {
            if !done[i] {
                for j in 0..m {
                    if !done[j] {
                        w[i][j] -= row[i] * row[j];
                    }
                }
            }
        }
        rows[k] = row;
    }
    let mut r = Matrix6::zeros();
    for (k, row) in rows.iter().enumerate().take(m) {
        for l in k..m {
            r[(k, l)] = row[perm[l]];
        }
    }
    Some(r)
}

/// Whether a result formed from a Gram matrix `AᵀA` (`n × m` `a`, condition number `κ(A)` at
/// most `kappa`) keeps the accuracy of the orthogonal route: its relative error grows as
/// `m n ε κ²` (the Gram matrix squares `κ`), held here below [`GRAM_RTOL`].
pub(crate) fn gram_accurate(kappa: f64, n: usize, m: usize) -> bool {
    kappa.is_finite() && (n * m) as f64 * f64::EPSILON * kappa * kappa <= GRAM_RTOL
}

/// The relative error a Gram-matrix shortcut may add to a result (see [`gram_accurate`]); the
/// fast kernel falls back to Householder QR beyond it.
pub(crate) const GRAM_RTOL: f64 = 1e-11;

/// Inverse of the upper-triangular leading `m × m` block of `r` (upper triangular; entries may be
/// ±∞/NaN when `r` is singular: the caller checks).
pub(crate) fn upper_inverse(r: &Matrix6<f64>, m: usize) -> Matrix6<f64> {
    let mut x = Matrix6::zeros();
    for j in 0..m {
        x[(j, j)] = 1.0 / r[(j, j)];
        for i in (0..j).rev() {
            let mut s = 0.0;
            for k in i + 1..=j {
                s += r[(i, k)] * x[(k, j)];
            }
            x[(i, j)] = -s / r[(i, i)];
        }
    }
    x
}

/// Frobenius norm of the leading `m × m` block.
pub(crate) fn frobenius(a: &Matrix6<f64>, m: usize) -> f64 {
    let mut s = 0.0;
    for j in 0..m {
        for i in 0..m {
            s += a[(i, j)] * a[(i, j)];
        }
    }
    s.sqrt()
}

/// Sweeps after which [`jacobi_svd`] gives up (it converges quadratically, in 5–8 for `M = 6`).
const MAX_SWEEPS: usize = 40;

/// The `m(m−1)/2` index pairs of a Jacobi sweep in round-robin (tournament) order (Brent & Luk):
/// consecutive pairs within a round are disjoint, so their rotations do not wait on each other.
fn round_robin(m: usize) -> ([(usize, usize); 15], usize) {
    let mut pairs = [(0, 0); 15];
    let mut count = 0;
    let players = m + m % 2; // an odd m sits one out each round
    let mut pos = [0, 1, 2, 3, 4, 5];
    for _ in 0..players.saturating_sub(1) {
        for i in 0..players / 2 {
            let (a, b) = (pos[i], pos[players - 1 - i]);
            if a < m && b < m && count < pairs.len() {
                pairs[count] = (a.min(b), a.max(b));
                count += 1;
            }
        }
        // Keep player 0, rotate the others by one.
        pos[1..players].rotate_right(1);
    }
    (pairs, count)
}

/// The Jacobi rotation that makes two columns of squared norms `alpha`, `beta` and inner product
/// `gamma ≠ 0` orthogonal: `t = tan θ` (|θ| ≤ π/4), `c = cos θ`, `s = sin θ`. With `d = β − α`,
/// `h = √(d² + 4γ²)`: `t = sign(d)·2γ / (|d| + h)` and `c = √((|d| + h) / 2h)`, Rutishauser's
/// rotation with one division and two square roots on the dependency chain (the textbook
/// `ζ = d/2γ` form has three divisions); that form only when `d² + 4γ²` overflows, and
/// `t = s = γ/d`, `c = 1` once `|2γ| ≤ 10⁻⁸ |d|` (exact to rounding).
#[inline]
fn rotation(alpha: f64, beta: f64, gamma: f64) -> (f64, f64, f64) {
    let d = beta - alpha;
    let g = 2.0 * gamma;
    if g.abs() <= 1e-8 * d.abs() {
        // (g/d)² ≤ 1e-16 < ε/2: h = |d| and c = 1 to working precision (the last sweeps).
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

/// Columns `0..m` of `a` (each of length `m`), stored as rows of the array.
type Columns = [[f64; 6]; 6];

/// One-sided (Hestenes) Jacobi sweeps: rotates the columns of `a` until they are pairwise
/// orthogonal, applying the same rotations to the columns of `v` when given. `None` on
/// non-finite values or no convergence in [`MAX_SWEEPS`].
fn orthogonalize(a: &mut Columns, m: usize, mut v: Option<&mut Columns>) -> Option<()> {
    let mut norms = [0.0f64; 6];
    for j in 0..m {
        norms[j] = a[j][..m].iter().map(|x| x * x).sum();
    }
    let tol = f64::EPSILON * m as f64;
    let tol_sq = tol * tol;
    // Columns this small against ‖B‖_F are zero to working precision: rotating them only chases
    // rounding (a rank-deficient B would never converge).
    let floor = (f64::EPSILON * f64::EPSILON) * norms[..m].iter().sum::<f64>();
    let (pairs, count) = round_robin(m);
    for _ in 0..MAX_SWEEPS {
        let mut rotated = false;
        for &(p, q) in &pairs[..count] {
            let (alpha, beta) = (norms[p], norms[q]);
            let gamma: f64 = a[p][..m].iter().zip(&a[q][..m]).map(|(x, y)| x * y).sum();
            if gamma == 0.0 || alpha <= floor || beta <= floor || gamma * gamma <= tol_sq * (alpha * beta) {
                continue;
            }
            rotated = true;
            let (t, c, s) = rotation(alpha, beta, gamma);
            rotate(a, p, q, c, s, m)?;
            if let Some(v) = v.as_deref_mut() {
                rotate(v, p, q, c, s, m)?;
            }
            norms[p] = alpha - t * gamma;
            norms[q] = beta + t * gamma;
        }
        if !norms[..m].iter().all(|x| x.is_finite()) {
            return None;
        }
        if !rotated {
            return Some(());
        }
    }
    None
}

/// Columns `p ≠ q` of `x` ← `(c x_p − s x_q, s x_p + c x_q)`.
#[inline]
fn rotate(x: &mut Columns, p: usize, q: usize, c: f64, s: f64, m: usize) -> Option<()> {
    let [cp, cq] = x.get_disjoint_mut([p, q]).ok()?;
    for (x, y) in cp[..m].iter_mut().zip(&mut cq[..m]) {
        (*x, *y) = (c * *x - s * *y, s * *x + c * *y);
    }
    Some(())
}

/// Euclidean lengths of columns `0..m` (recomputed: the running updates drift).
fn column_lengths(a: &Columns, m: usize) -> [f64; 6] {
    let mut sigma = [0.0f64; 6];
    for j in 0..m {
        sigma[j] = a[j][..m].iter().map(|x| x * x).sum::<f64>().sqrt();
    }
    sigma
}

/// One-sided (Hestenes) Jacobi SVD of the leading `m × m` block of `b`: rotates its columns until
/// they are orthogonal, `B V = U Σ`. Returns the singular values (unsorted, index `j` ↔ column `j`
/// of `v`) and `V` (orthogonal), or `None` on non-finite input or no convergence. Each singular
/// value has a small relative error (Demmel & Veselić), better than the Golub–Kahan SVD.
pub(crate) fn jacobi_svd(b: &Matrix6<f64>, m: usize) -> Option<([f64; 6], Matrix6<f64>)> {
    let mut a: Columns = [[0.0; 6]; 6];
    for (j, col) in a.iter_mut().enumerate().take(m) {
        for (i, x) in col.iter_mut().enumerate().take(m) {
            *x = b[(i, j)];
        }
    }
    let mut v: Columns = [[0.0; 6]; 6];
    for (j, col) in v.iter_mut().enumerate().take(m) {
        col[j] = 1.0;
    }
    orthogonalize(&mut a, m, Some(&mut v))?;
    let mut vm = Matrix6::zeros();
    for j in 0..m {
        for i in 0..m {
            vm[(i, j)] = v[j][i];
        }
    }
    Some((column_lengths(&a, m), vm))
}

/// Singular values and right singular vectors of the leading `m × m` block of `b`, by one-sided
/// Jacobi on the columns of `bᵀ` (`bᵀ W = U Σ` makes `b = W Σ Uᵀ`: the right singular vectors are
/// the normalized final columns, no rotation accumulated). On the triangular factor of a QR this
/// converges in fewer sweeps than on `b` itself (Drmač & Veselić's preconditioning). Falls back to
/// [`jacobi_svd`] when a singular value is zero to working precision (its column gives no
/// direction). `None` as [`jacobi_svd`].
pub(crate) fn right_singular(b: &Matrix6<f64>, m: usize) -> Option<([f64; 6], Matrix6<f64>)> {
    let mut a: Columns = [[0.0; 6]; 6]; // columns of bᵀ = rows of b
    for (j, col) in a.iter_mut().enumerate().take(m) {
        for (i, x) in col.iter_mut().enumerate().take(m) {
            *x = b[(j, i)];
        }
    }
    orthogonalize(&mut a, m, None)?;
    let sigma = column_lengths(&a, m);
    let largest = sigma[..m].iter().copied().fold(0.0, f64::max);
    if sigma[..m].iter().any(|&s| s <= f64::EPSILON * largest) {
        return jacobi_svd(b, m);
    }
    let mut w = Matrix6::zeros();
    for j in 0..m {
        let inv = 1.0 / sigma[j];
        for i in 0..m {
            w[(i, j)] = a[j][i] * inv;
        }
    }
    Some((sigma, w))
}

/// Indices `0..m` sorted by `sigma` descending (stable: ties keep index order).
pub(crate) fn descending(sigma: &[f64; 6], m: usize) -> [usize; 6] {
    let mut idx = [0, 1, 2, 3, 4, 5];
    for k in 1..m {
        let mut j = k;
        while j > 0 && sigma[idx[j - 1]] < sigma[idx[j]] {
            idx.swap(j - 1, j);
            j -= 1;
        }
    }
    idx
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_robin_visits_every_pair_once_with_disjoint_neighbours() {
        for m in 1..=6 {
            let (pairs, count) = round_robin(m);
            assert_eq!(count, m * (m - 1) / 2, "m = {m}");
            let mut seen = std::collections::BTreeSet::new();
            for &(p, q) in &pairs[..count] {
                assert!(p < q && q < m, "m = {m}: ({p}, {q})");
                assert!(seen.insert((p, q)), "m = {m}: ({p}, {q}) twice");
            }
            if m == 6 {
                // Rounds of three disjoint pairs.
                for round in pairs[..count].chunks(3) {
                    let mut used = [false; 6];
                    for &(p, q) in round {
                        assert!(!used[p] && !used[q], "{round:?}");
                        used[p] = true;
                        used[q] = true;
                    }
                }
            }
        }
    }

    #[test]
    fn pivoted_cholesky_factors_the_permuted_gram_matrix() {
        // A 7×m matrix with columns of very different norms: PᵀAᵀAP = RᵀR, R upper with a
        // non-increasing diagonal (the pivot order of the column-pivoted QR).
        for m in 1..=6 {
            let n = 7;
            let a: Vec<f64> = (0..n * m).map(|k| ((k * 37 % 11) as f64 - 5.0) * (1.0 + (k / n) as f64).powi(2) + 0.1 * k as f64).collect();
            let s = gram(&a, n, m);
            let mut perm = [0; 6];
            let r = pivoted_cholesky(&s, m, &mut perm).expect("positive definite");
            let mut sorted = perm[..m].to_vec();
            sorted.sort();
            assert_eq!(sorted, (0..m).collect::<Vec<_>>());
            for i in 0..m {
                for j in 0..m {
                    let rtr: f64 = (0..m).map(|k| r[(k, i)] * r[(k, j)]).sum();
                    assert!((rtr - s[(perm[i], perm[j])]).abs() < 1e-12 * s.amax(), "m {m} ({i}, {j})");
                    if j < i {
                        assert_eq!(r[(i, j)], 0.0);
                    }
                }
                if i > 0 {
                    assert!(r[(i, i)] <= r[(i - 1, i - 1)] * (1.0 + 1e-12), "m {m}: pivots not descending");
                }
            }
        }
    }

    #[test]
    fn rotation_orthogonalizes_two_columns() {
        // Columns x, y with ‖x‖² = α, ‖y‖² = β, x·y = γ; after the rotation x·y = 0.
        for &(x, y) in &[
            ([1.0, 2.0, 0.5], [0.3, -1.0, 2.0]),
            ([1.0, 0.0, 0.0], [1.0, 1e-9, 0.0]),
            ([1e-3, 2.0, 0.0], [2.0, 1e-3, 1.0]),
            ([1.0, 0.0, 0.0], [1e-10, 2.0, 0.0]),
            ([1.0, 1e-9, 0.0], [-1e-9, 1.0, 3.0]),
        ] {
            let dot = |a: &[f64; 3], b: &[f64; 3]| a.iter().zip(b).map(|(p, q)| p * q).sum::<f64>();
            let (t, c, s) = rotation(dot(&x, &x), dot(&y, &y), dot(&x, &y));
            assert!((c * c + s * s - 1.0).abs() < 1e-15 && (s / c - t).abs() < 1e-15 * t.abs().max(1.0) && t.abs() <= 1.0);
            let xr: [f64; 3] = std::array::from_fn(|i| c * x[i] - s * y[i]);
            let yr: [f64; 3] = std::array::from_fn(|i| s * x[i] + c * y[i]);
            assert!(dot(&xr, &yr).abs() < 1e-14 * dot(&x, &x).max(dot(&y, &y)), "{x:?} {y:?}");
        }
    }
}
