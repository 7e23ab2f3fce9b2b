//! The Chebyshev center: the largest ball `{x : ‖x − x_c‖ ≤ r}` inside `{x : A x ≤ b}` (unit
//! rows), i.e. the LP `max r` subject to `aᵢᵀx + r ≤ bᵢ` (the ball is inside the half-space
//! iff its center is at least `r` from the plane).
//!
//! With at most seven variables and a few dozen rows a dense tableau simplex is the simplest
//! exact method: from a point `x₀` inside the set (the vertex centroid), write
//! `x = x₀ + z⁺ − z⁻`, so the slack basis with `z = 0, r = 0` is feasible (`bᵢ − aᵢᵀx₀ ≥ 0`),
//! and pivot with Bland's rule (lowest index enters, lowest basic index leaves on ties), which
//! cannot cycle. The LP is bounded for a bounded polytope; an unbounded ray or an iteration
//! overrun is reported as `None`.

use nalgebra::{DMatrix, DVector};

use super::dense::Vec6;

/// Pivots at or below this (the rows are unit normals, the entries of order 1) count as zero.
const PIVOT_TOL: f64 = 1e-12;

/// `(x_c, r)` of the polytope `A x ≤ b` (`a` k×m, unit rows) from the interior point `x0`.
pub(super) fn solve(a: &DMatrix<f64>, b: &DVector<f64>, x0: &Vec6, m: usize) -> Option<(Vec6, f64)> {
    let k = a.nrows();
    let nvar = 2 * m + 1;
    let cols = nvar + k + 1;
    let rhs = cols - 1;
    let mut t = vec![0.0; k * cols];
    let mut basis: Vec<usize> = (nvar..nvar + k).collect();
    for i in 0..k {
        let row = &mut t[i * cols..(i + 1) * cols];
        let mut ax0 = 0.0;
        for j in 0..m {
            row[j] = a[(i, j)];
            row[m + j] = -a[(i, j)];
            ax0 += a[(i, j)] * x0[j];
        }
        row[2 * m] = 1.0;
        row[nvar + i] = 1.0;
        row[rhs] = (b[i] - ax0).max(0.0);
    }
    // Reduced costs of `max r`.
    let mut obj = vec![0.0; cols];
    obj[2 * m] = 1.0;
    let scale = 1.0 + b.amax();
    for _ in 0..100 * (k + nvar) {
        let Some(enter) = (0..rhs).find(|&j| obj[j] > PIVOT_TOL) else {
            let mut x = *x0;
            let mut r = 0.0;
            for (i, &bv) in basis.iter().enumerate() {
                let v = t[i * cols + rhs];
                if bv < m {
                    x[bv] += v;
                } else if bv < 2 * m {
                    x[bv - m] -= v;
                } else if bv == 2 * m {
                    r = v;
                }
            }
            let ok = x[..m].iter().all(|v| v.is_finite()) && r.is_finite();
            return ok.then_some((x, r.max(0.0)));
        };
        let mut leave: Option<(usize, f64)> = None;
        for i in 0..k {
            let p = t[i * cols + enter];
            if p > PIVOT_TOL {
                let ratio = t[i * cols + rhs] / p;
                leave = match leave {
                    Some((l, best)) if ratio > best + PIVOT_TOL * scale || (ratio >= best - PIVOT_TOL * scale && basis[l] < basis[i]) => Some((l, best)),
                    _ => Some((i, ratio)),
                };
            }
        }
        let (l, _) = leave?;
        let p = t[l * cols + enter];
        for j in 0..cols {
            t[l * cols + j] /= p;
        }
        for i in 0..k {
            if i != l {
                let f = t[i * cols + enter];
                if f != 0.0 {
                    for j in 0..cols {
                        t[i * cols + j] -= f * t[l * cols + j];
                    }
                }
            }
        }
        let f = obj[enter];
        for j in 0..cols {
            obj[j] -= f * t[l * cols + j];
        }
        basis[l] = enter;
    }
    None
}
