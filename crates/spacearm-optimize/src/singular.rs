//! The smallest singular value of a `6 × n` Jacobian (`J*` or `J`) and its singular vectors, for
//! the constraint `σ_min ≥ ε` and its gradient `∂σ/∂φₖ = uᵀ ∂ₖJ v` (docs/theory.md §5).
//!
//! Householder QR of the tall side (`Jᵀ = Q R` for `n ≥ 6`, `J = Q R` otherwise), then the
//! one-sided Jacobi SVD of the square `R` (`spacearm_dynamics::linalg::right_singular`): each singular value to a
//! small relative error, where nalgebra's Golub–Kahan SVD with vectors can be off by 1e-3
//! (dimforge/nalgebra#1211), and without its allocations.

use spacearm_dynamics::linalg::{apply_q, householder_qr, right_singular};

/// `σ_min` of `J` with its unit singular vectors (`J v = σ u`) and the distance to the nearest
/// other singular value.
pub(crate) struct MinSingular {
    /// The smallest singular value.
    pub(crate) sigma: f64,
    /// `min_{j ≠ min} |σⱼ − σ_min|` (`+∞` for a single singular value).
    pub(crate) gap: f64,
    /// The largest singular value.
    pub(crate) sigma_max: f64,
    /// Left singular vector (6).
    pub(crate) u: [f64; 6],
    /// Right singular vector (n); empty unless asked for.
    pub(crate) v: Vec<f64>,
}

/// [`MinSingular`] of the column-major `6 × n` `j` (`n ≥ 1`); `vectors: false` skips `u`, `v`
/// (zero, empty). `None` on non-finite input, no convergence, or `n == 0`.
pub(crate) fn min_singular(j: &[f64], n: usize, vectors: bool) -> Option<MinSingular> {
    if n == 0 || j.len() != 6 * n {
        return None;
    }
    let wide = n >= 6;
    // The tall factor: `Jᵀ` (n × 6) when wide, else `J` (6 × n); `m` its column count.
    let (rows, m) = if wide { (n, 6) } else { (6, n) };
    let mut a = vec![0.0; rows * m];
    if wide {
        for i in 0..n {
            for r in 0..6 {
                a[i + r * n] = j[r + 6 * i];
            }
        }
    } else {
        a.copy_from_slice(j);
    }
    let mut tau = [0.0; 6];
    let r = householder_qr(&mut a, rows, m, &mut tau);
    // One-sided Jacobi on the rows of `R` (its right singular vectors are the normalized final
    // rows, no rotation accumulated): 15 % fewer instructions in `min_singular` than on its
    // columns with `V` accumulated (callgrind, the default `optimize_release` of sat7).
    let (sigma, vr) = right_singular(&r, m)?;
    let (mut imin, mut smax) = (0, 0.0f64);
    for k in 0..m {
        if sigma[k] < sigma[imin] {
            imin = k;
        }
        smax = smax.max(sigma[k]);
    }
    let s = sigma[imin];
    let gap = (0..m).filter(|&k| k != imin).map(|k| (sigma[k] - s).abs()).fold(f64::INFINITY, f64::min);
    let mut out = MinSingular { sigma: s, gap, sigma_max: smax, u: [0.0; 6], v: Vec::new() };
    if !vectors {
        return Some(out);
    }
    if s.is_nan() || s <= 0.0 {
        return None;
    }
    // `R = U_R Σ V_Rᵀ`: `R v_R = σ u_R` (`u_R` from the rotated columns), then the thin Q.
    // Normalized by its length rather than by `σ`: the two agree to `ε σ_max/σ_min`, which
    // near a singular `J` (σ ratio 1e-12) left `|u| − 1` at 1e-4.
    let mut ur = vec![0.0; rows];
    for (i, x) in ur.iter_mut().take(m).enumerate() {
        *x = (0..m).map(|c| r[(i, c)] * vr[(c, imin)]).sum::<f64>();
    }
    let len = ur.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !(len > 0.0 && len.is_finite()) {
        return None;
    }
    for x in &mut ur {
        *x /= len;
    }
    apply_q(&a, &tau, rows, m, &mut ur);
    if wide {
        // `J = Rᵀ Qᵀ = V_R Σ (Q U_R)ᵀ`: `u = v_R`, `v = Q u_R`.
        for (k, x) in out.u.iter_mut().enumerate() {
            *x = vr[(k, imin)];
        }
        out.v = ur;
    } else {
        // `J = Q R = (Q U_R) Σ V_Rᵀ`: `u = Q u_R`, `v = v_R`.
        out.u.copy_from_slice(&ur);
        out.v = (0..n).map(|k| vr[(k, imin)]).collect();
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use nalgebra::DMatrix;

    use super::min_singular;

    /// Against nalgebra's singular values, and `J v = σ u` with unit vectors, for 1–9 columns.
    #[test]
    fn matches_nalgebra_and_the_definition() {
        let mut state = 12345u64;
        let mut rnd = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for case in 0..90 {
            let n = 1 + case % 9;
            let j = DMatrix::from_fn(6, n, |_, _| rnd());
            let ms = min_singular(j.as_slice(), n, true).unwrap();
            let sv = j.singular_values();
            assert!((ms.sigma - sv.min()).abs() <= 1e-12 * sv.max(), "case {case}: {} vs {}", ms.sigma, sv.min());
            assert!((ms.sigma_max - sv.max()).abs() <= 1e-12 * sv.max());
            let v = nalgebra::DVector::from_column_slice(&ms.v);
            let u = nalgebra::DVector::from_column_slice(&ms.u);
            assert!((v.norm() - 1.0).abs() < 1e-12 && (u.norm() - 1.0).abs() < 1e-12, "case {case}");
            assert!((&j * &v - &u * ms.sigma).amax() < 1e-12, "case {case}: J v ≠ σ u");
            assert!((j.transpose() * &u - &v * ms.sigma).amax() < 1e-12, "case {case}: Jᵀ u ≠ σ v");
        }
        assert!(min_singular(&[], 0, true).is_none());
        assert!(min_singular(&[f64::NAN; 12], 2, false).is_none());
    }

    /// Near a singular `J` (`σ_min/σ_max` down to 1e-12) the vectors still satisfy both
    /// definitions to the conditioning of the pair, `ε σ_max/σ_min` (an error in `v` along `v₁`
    /// shows as `σ₁ |δ|` in `J v − σ u`, one in `u` along `u₁` in `Jᵀu − σ v`). Measured worst,
    /// this route and the accumulated-rotations one alike: 3.6e-13 at 1e-3, 3.2e-10 at 1e-6,
    /// 9.8e-8 at 1e-9.
    #[test]
    fn vectors_hold_near_a_singular_jacobian() {
        let mut state = 777u64;
        let mut rnd = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for case in 0..60 {
            let n = [4, 6, 7, 9][case % 4];
            let ratio = [1e-3, 1e-6, 1e-9, 1e-12][(case / 4) % 4];
            let a = DMatrix::from_fn(6, n, |_, _| rnd());
            let svd = a.svd(true, true);
            let k = svd.singular_values.len();
            let mut sigma = nalgebra::DVector::from_fn(k, |i, _| 1.0 - 0.15 * i as f64);
            sigma[k - 1] = ratio;
            let j = svd.u.as_ref().unwrap() * DMatrix::from_diagonal(&sigma) * svd.v_t.as_ref().unwrap();
            let ms = min_singular(j.as_slice(), n, true).unwrap();
            let v = nalgebra::DVector::from_column_slice(&ms.v);
            let u = nalgebra::DVector::from_column_slice(&ms.u);
            assert!((v.norm() - 1.0).abs() < 1e-12 && (u.norm() - 1.0).abs() < 1e-12, "case {case}");
            let tol = 1e-13 + 1e-15 / ratio;
            assert!((&j * &v - &u * ms.sigma).amax() < tol, "case {case} (n {n}, ratio {ratio:e}): J v ≠ σ u by {:e}", (&j * &v - &u * ms.sigma).amax());
            assert!(
                (j.transpose() * &u - &v * ms.sigma).amax() < tol,
                "case {case} (n {n}, ratio {ratio:e}): Jᵀ u ≠ σ v by {:e}",
                (j.transpose() * &u - &v * ms.sigma).amax()
            );
        }
    }
}
