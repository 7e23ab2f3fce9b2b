//! Inverses of small triangular blocks and the Frobenius norm that bounds condition numbers
//! through them (`κ(R) ≤ ‖R‖_F ‖R⁻¹‖_F`).

use nalgebra::Matrix6;

/// Inverse of the upper-triangular leading `m × m` block (`m ≤ 6`) of `r` (upper triangular;
/// entries may be ±∞/NaN when `r` is singular: check with [`super::all_finite`]).
pub fn upper_inverse(r: &Matrix6<f64>, m: usize) -> Matrix6<f64> {
    let m = m.min(6);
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

/// Inverse of the lower-triangular leading `m × m` block (`m ≤ 6`) of `l` (e.g. a Cholesky
/// factor; entries may be ±∞/NaN when `l` is singular). The strict upper triangle of `l` is not
/// read.
pub fn lower_inverse(l: &Matrix6<f64>, m: usize) -> Matrix6<f64> {
    let m = m.min(6);
    let mut x = Matrix6::zeros();
    for c in 0..m {
        x[(c, c)] = 1.0 / l[(c, c)];
        for i in c + 1..m {
            let s: f64 = (c..i).map(|j| l[(i, j)] * x[(j, c)]).sum();
            x[(i, c)] = -s / l[(i, i)];
        }
    }
    x
}

/// Frobenius norm of the leading `m × m` block (`m ≤ 6`).
pub fn frobenius(a: &Matrix6<f64>, m: usize) -> f64 {
    let m = m.min(6);
    let mut s = 0.0;
    for j in 0..m {
        for i in 0..m {
            s += a[(i, j)] * a[(i, j)];
        }
    }
    s.sqrt()
}
