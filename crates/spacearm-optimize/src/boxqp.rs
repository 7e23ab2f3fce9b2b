//! The bound-constrained QP `min gᵀd + ½dᵀBd s.t. lo ≤ d ≤ hi` (`B` symmetric positive
//! definite, `lo ≤ 0 ≤ hi`), solved exactly by the primal active-set method (Nocedal & Wright,
//! *Numerical Optimization*, 2nd ed., Alg. 16.3) specialized to bounds: the working set `W` holds
//! the variables fixed at a bound; each iteration minimizes over the free ones (a Cholesky solve
//! of `B_FF`), steps to the first blocking bound, or releases the bound whose multiplier
//! `(g + Bd)ₖ` has the wrong sign (Eq. 16.42). It is the SQP step of [`crate::outer`] when there
//! are no general constraints (the trust region ∩ joint limits is a box): small and dense, where
//! a general solver's setup dominates.

use nalgebra::{DMatrix, DVector};

/// The minimizer, or `None` if a reduced Hessian is not positive definite or the iteration
/// limit is hit (the caller falls back to the general dense QP, `denseqp`).
pub(crate) fn solve(b: &DMatrix<f64>, g: &DVector<f64>, lo: &[f64], hi: &[f64]) -> Option<DVector<f64>> {
    let n = g.len();
    let mut d = DVector::zeros(n);
    // 0: free, −1: at lo, +1: at hi. Start at d = 0 with the bounds that are zero (joint limits
    // reached) in the working set.
    let mut state: Vec<i8> = (0..n)
        .map(|k| {
            if hi[k] <= 0.0 {
                1
            } else if lo[k] >= 0.0 {
                -1
            } else {
                0
            }
        })
        .collect();
    for _ in 0..10 * n + 10 {
        let free: Vec<usize> = (0..n).filter(|&k| state[k] == 0).collect();
        let grad = g + b * &d;
        // Newton step on the free variables: B_FF p_F = −(g + B d)_F.
        let mut p = DVector::zeros(n);
        if !free.is_empty() {
            let bff = DMatrix::from_fn(free.len(), free.len(), |i, j| b[(free[i], free[j])]);
            let rhs = DVector::from_fn(free.len(), |i, _| -grad[free[i]]);
            let pf = bff.cholesky()?.solve(&rhs);
            for (i, &k) in free.iter().enumerate() {
                p[k] = pf[i];
            }
        }
        let scale = 1.0 + d.amax();
        if p.amax() <= 1e-14 * scale {
            // Stationary on the working set: release the most wrong-signed multiplier.
            // At lo, λₖ = (g + Bd)ₖ must be ≥ 0; at hi, ≤ 0.
            let tol = 1e-14 * (1.0 + grad.amax());
            let worst = (0..n)
                .filter(|&k| state[k] != 0 && lo[k] < hi[k])
                .map(|k| (k, -(state[k] as f64) * grad[k]))
                .filter(|&(_, v)| v < -tol)
                .min_by(|a, b| a.1.total_cmp(&b.1));
            match worst {
                None => return Some(d),
                Some((k, _)) => state[k] = 0,
            }
            continue;
        }
        // Step to the first blocking bound (Eq. 16.41).
        let mut alpha = 1.0;
        let mut block = None;
        for &k in &free {
            let t = if p[k] > 0.0 {
                (hi[k] - d[k]) / p[k]
            } else if p[k] < 0.0 {
                (lo[k] - d[k]) / p[k]
            } else {
                f64::INFINITY
            };
            if t < alpha {
                alpha = t.max(0.0);
                block = Some(k);
            }
        }
        d += p * alpha;
        if let Some(k) = block {
            state[k] = if d[k] - lo[k] <= hi[k] - d[k] { -1 } else { 1 };
            d[k] = if state[k] < 0 { lo[k] } else { hi[k] };
        }
        for k in 0..n {
            d[k] = d[k].clamp(lo[k], hi[k]);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use nalgebra::{DMatrix, DVector};

    /// KKT of the box QP — a certificate of optimality for a convex QP: feasible, and each
    /// `(g + Bd)ₖ` is 0 where `dₖ` is strictly inside, ≥ 0 at `lo`, ≤ 0 at `hi`.
    #[test]
    fn random_box_qps_satisfy_the_kkt_conditions() {
        let mut state = 12345u64;
        let mut rnd = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for case in 0..500 {
            let n = 1 + case % 9;
            let m = DMatrix::from_fn(n, n, |_, _| rnd());
            let b = m.transpose() * &m + DMatrix::identity(n, n) * 1e-2;
            let g = DVector::from_fn(n, |_, _| 10.0 * rnd());
            // Some bounds zero (a joint at its limit), some wide, some narrow.
            let lo: Vec<f64> = (0..n).map(|k| if k % 4 == 3 { 0.0 } else { -rnd().abs() * [0.01, 1.0, 100.0][case % 3] }).collect();
            let hi: Vec<f64> = (0..n).map(|k| if k % 5 == 4 { 0.0 } else { rnd().abs() * [0.01, 1.0, 100.0][(case / 3) % 3] }).collect();
            let d = super::solve(&b, &g, &lo, &hi).expect("a positive definite box QP");
            let grad = &g + &b * &d;
            let tol = 1e-9 * (1.0 + g.amax());
            for k in 0..n {
                assert!(d[k] >= lo[k] && d[k] <= hi[k], "case {case}: d[{k}] = {} outside [{}, {}]", d[k], lo[k], hi[k]);
                if d[k] > lo[k] && d[k] < hi[k] {
                    assert!(grad[k].abs() <= tol, "case {case}: free d[{k}] with gradient {}", grad[k]);
                } else if d[k] == lo[k] && lo[k] < hi[k] {
                    assert!(grad[k] >= -tol, "case {case}: d[{k}] at lo with gradient {}", grad[k]);
                } else if lo[k] < hi[k] {
                    assert!(grad[k] <= tol, "case {case}: d[{k}] at hi with gradient {}", grad[k]);
                }
            }
        }
    }
}
