//! One-sided (Hestenes) Jacobi SVD of a square block of at most 6 columns: singular values with a
//! small relative error each, the right singular vectors, and the order of the values.

use nalgebra::Matrix6;

/// Sweeps after which [`jacobi_svd`] gives up (it converges quadratically, in 5–8 for `M = 6`).
const MAX_SWEEPS: usize = 40;

/// The `m(m−1)/2` index pairs of a Jacobi sweep in round-robin (tournament) order (Brent & Luk):
/// consecutive pairs within a round are disjoint, so their rotations do not wait on each other.
const fn round_robin(m: usize) -> ([(usize, usize); 15], usize) {
    let mut pairs = [(0, 0); 15];
    let mut count = 0;
    let players = m + m % 2; // an odd m sits one out each round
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
        // Keep player 0, rotate the others by one.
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

/// Columns `0..M` of an `M × M` block (each of length `M`), stored as rows of the array.
type Columns<const M: usize> = [[f64; M]; M];

/// A sweep whose largest column cosine `|γ| / √(αβ)` is at most this ends the iteration.
///
/// Cyclic Jacobi converges quadratically once the columns are nearly orthogonal: the largest
/// cosine `c_k` of sweep `k` gives `c_{k+1} ≲ c_k² / δ`, `δ` the relative gap of the singular
/// values. A sweep whose cosines are all at most 1e-8 leaves cosines of about 1e-16 / δ: the
/// singular values (column lengths, which move by the square of the cosines) are exact to
/// rounding and each singular vector is off by about 1e-16 / δ, below the rounding of the data
/// wherever the vector is defined by its gap. Stopping there saves the verification sweep
/// (`M(M−1)/2` dot products, no rotation) that waiting for a sweep without rotations costs: the
/// 6-D free-flying IME kernel went from 29.8k to 26.6k instructions per call with this and
/// fixed-size pieces (`crates/spacearm-capability/examples/ime_count.rs`).
const SMALL: f64 = 1e-8;

/// `xᵀy` with two accumulators (two independent chains of additions).
#[inline(always)]
fn dot<const M: usize>(x: &[f64; M], y: &[f64; M]) -> f64 {
    let mut s = [0.0f64; 2];
    for i in 0..M {
        s[i % 2] += x[i] * y[i];
    }
    s[0] + s[1]
}

/// One-sided (Hestenes) Jacobi sweeps: rotates the columns of `a` until they are pairwise
/// orthogonal (a sweep with every cosine at most [`SMALL`]), applying the same rotations to the
/// columns of `v` when given. `None` on non-finite values or no convergence in [`MAX_SWEEPS`].
/// `M` is a constant so that the column loops unroll (the kernel runs at `M` = 6 and 3 in the
/// capability sets).
fn orthogonalize<const M: usize>(a: &mut Columns<M>, mut v: Option<&mut Columns<M>>) -> Option<()> {
    let mut norms = [0.0f64; M];
    for j in 0..M {
        norms[j] = dot(&a[j], &a[j]);
    }
    let tol = f64::EPSILON * M as f64;
    let tol_sq = tol * tol;
    let small_sq = SMALL * SMALL;
    // Columns this small against ‖B‖_F are zero to working precision: rotating them only chases
    // rounding (a rank-deficient B would never converge).
    let floor = (f64::EPSILON * f64::EPSILON) * norms.iter().sum::<f64>();
    let (pairs, count) = const { round_robin(M) };
    for _ in 0..MAX_SWEEPS {
        let mut large = false;
        for &(p, q) in &pairs[..count] {
            let (alpha, beta) = (norms[p], norms[q]);
            let gamma = dot(&a[p], &a[q]);
            let g2 = gamma * gamma;
            if gamma == 0.0 || alpha <= floor || beta <= floor || g2 <= tol_sq * (alpha * beta) {
                continue;
            }
            large |= g2 > small_sq * (alpha * beta);
            let (t, c, s) = rotation(alpha, beta, gamma);
            rotate(a, p, q, c, s)?;
            if let Some(v) = v.as_deref_mut() {
                rotate(v, p, q, c, s)?;
            }
            norms[p] = alpha - t * gamma;
            norms[q] = beta + t * gamma;
        }
        if !norms.iter().all(|x| x.is_finite()) {
            return None;
        }
        if !large {
            return Some(());
        }
        // The running updates `α − tγ` cancel for a column that a rotation made small (by up to
        // ε‖B‖² absolute, so a small column's norm can even turn negative and be skipped as
        // zero): the next sweep starts from norms recomputed from the columns.
        for j in 0..M {
            norms[j] = dot(&a[j], &a[j]);
        }
    }
    None
}

/// Columns `p ≠ q` of `x` ← `(c x_p − s x_q, s x_p + c x_q)`.
#[inline]
fn rotate<const M: usize>(x: &mut Columns<M>, p: usize, q: usize, c: f64, s: f64) -> Option<()> {
    let (head, tail) = x.split_at_mut(q.max(p));
    let (cp, cq) = if p < q { (&mut head[p], &mut tail[0]) } else { (&mut tail[0], &mut head[q]) };
    for (x, y) in cp.iter_mut().zip(cq.iter_mut()) {
        (*x, *y) = (c * *x - s * *y, s * *x + c * *y);
    }
    Some(())
}

/// Euclidean lengths of the columns (recomputed: the running updates drift), in a 6-array.
fn column_lengths<const M: usize>(a: &Columns<M>) -> [f64; 6] {
    let mut sigma = [0.0f64; 6];
    for j in 0..M {
        sigma[j] = a[j].iter().map(|x| x * x).sum::<f64>().sqrt();
    }
    sigma
}

/// Calls `$f::<M>($args)` for the runtime `m` in 1..=6 (`None` otherwise).
macro_rules! with_const_m {
    ($m:expr, $f:ident($($arg:expr),*)) => {
        match $m {
            1 => $f::<1>($($arg),*),
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            6 => $f::<6>($($arg),*),
            _ => None,
        }
    };
}

/// One-sided (Hestenes) Jacobi SVD of the leading `m × m` block of `b`: rotates its columns until
/// they are orthogonal, `B V = U Σ`. Returns the singular values (unsorted, index `j` ↔ column `j`
/// of `v`) and `V` (orthogonal), or `None` on non-finite input, no convergence or `m` outside 1..=6. Each singular
/// value has a small relative error (Demmel & Veselić), better than the Golub–Kahan SVD.
pub fn jacobi_svd(b: &Matrix6<f64>, m: usize) -> Option<([f64; 6], Matrix6<f64>)> {
    with_const_m!(m, jacobi_svd_m(b))
}

fn jacobi_svd_m<const M: usize>(b: &Matrix6<f64>) -> Option<([f64; 6], Matrix6<f64>)> {
    let mut a: Columns<M> = [[0.0; M]; M];
    for (j, col) in a.iter_mut().enumerate() {
        for (i, x) in col.iter_mut().enumerate() {
            *x = b[(i, j)];
        }
    }
    let mut v: Columns<M> = [[0.0; M]; M];
    for (j, col) in v.iter_mut().enumerate() {
        col[j] = 1.0;
    }
    orthogonalize(&mut a, Some(&mut v))?;
    let mut vm = Matrix6::zeros();
    for j in 0..M {
        for i in 0..M {
            vm[(i, j)] = v[j][i];
        }
    }
    Some((column_lengths(&a), vm))
}

/// Singular values and right singular vectors of the leading `m × m` block of `b`, by one-sided
/// Jacobi on the columns of `bᵀ` (`bᵀ W = U Σ` makes `b = W Σ Uᵀ`: the right singular vectors are
/// the normalized final columns, no rotation accumulated). On the triangular factor of a QR this
/// converges in fewer sweeps than on `b` itself (Drmač & Veselić's preconditioning). Falls back to
/// [`jacobi_svd`] when a singular value is zero to working precision (at most `2ε‖B‖_F`: its
/// column gives no direction). `None` as [`jacobi_svd`].
pub fn right_singular(b: &Matrix6<f64>, m: usize) -> Option<([f64; 6], Matrix6<f64>)> {
    with_const_m!(m, right_singular_m(b))
}

fn right_singular_m<const M: usize>(b: &Matrix6<f64>) -> Option<([f64; 6], Matrix6<f64>)> {
    let mut a: Columns<M> = [[0.0; M]; M]; // columns of bᵀ = rows of b
    for (j, col) in a.iter_mut().enumerate() {
        for (i, x) in col.iter_mut().enumerate() {
            *x = b[(j, i)];
        }
    }
    orthogonalize(&mut a, None)?;
    let sigma = column_lengths(&a);
    // `orthogonalize` leaves alone the columns at or below ε‖B‖_F (its floor); any column within
    // twice that may not be orthogonal to the others, and its direction is noise.
    let frobenius = sigma[..M].iter().map(|s| s * s).sum::<f64>().sqrt();
    if sigma[..M].iter().any(|&s| s <= 2.0 * f64::EPSILON * frobenius) {
        return jacobi_svd_m::<M>(b);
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

/// Indices `0..m` sorted by `sigma` descending (stable: ties keep index order).
pub fn descending(sigma: &[f64; 6], m: usize) -> [usize; 6] {
    let mut idx = [0, 1, 2, 3, 4, 5];
    for k in 1..m.min(6) {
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
