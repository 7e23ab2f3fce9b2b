//! The payload on a subset of the task axes, fixed size: the Schur complement that
//! [`crate::free_flying::effective_payload_on_axes`] returns as a `DMatrix`, without allocating.

use nalgebra::Matrix6;
use spacearm_dynamics::linalg::{all_finite, cholesky_in_place, lower_inverse};

use crate::error::{CapabilityError, Result};
use crate::free_flying::PAYLOAD_RANK_RTOL;
use crate::task::TaskAxes;

/// `M_p = ws_tt − ws_tn ws_nn⁺ ws_nt` on `axes` (the leading `M × M` block of the result;
/// docs/theory.md §4.5), what [`crate::free_flying::effective_payload_on_axes`] returns: `((W·S)⁻¹)_tt⁻¹` when `ws_nn` is well
/// inside [`PAYLOAD_RANK_RTOL`] of being singular (one Cholesky: `ws_tt − YᵀY`,
/// `Y = L⁻¹ ws_nt`), else through its eigenvalues.
pub fn effective_payload_on_axes_into(ws: &Matrix6<f64>, axes: &TaskAxes) -> Result<Matrix6<f64>> {
    let (t, m) = axes_of(axes, true);
    let (n, k) = axes_of(axes, false);
    let mut out = Matrix6::zeros();
    for i in 0..m {
        for j in 0..m {
            out[(i, j)] = ws[(t[i], t[j])];
        }
    }
    if k == 0 {
        return Ok(out);
    }
    let mut nn = Matrix6::zeros();
    for i in 0..k {
        for j in 0..k {
            nn[(i, j)] = ws[(n[i], n[j])];
        }
    }
    match well_conditioned_factor(&nn, k, ws) {
        // out −= YᵀY, Y = L⁻¹ ws_nt (ws_nn = L Lᵀ).
        Some(l_inv) => {
            let mut y = [[0.0f64; 6]; 6]; // y[j] = column j of Y
            for (j, yj) in y.iter_mut().enumerate().take(m) {
                for (a, ya) in yj.iter_mut().enumerate().take(k) {
                    *ya = (0..=a).map(|b| l_inv[(a, b)] * ws[(n[b], t[j])]).sum();
                }
            }
            for i in 0..m {
                for j in i..m {
                    let s: f64 = (0..k).map(|a| y[i][a] * y[j][a]).sum();
                    out[(i, j)] = 0.5 * (out[(i, j)] + out[(j, i)]) - s;
                    out[(j, i)] = out[(i, j)];
                }
            }
        }
        // out −= (tn · nn⁺) · nt
        None => {
            let nn_pinv = eigen_pinv(&nn, ws);
            let mut tn_pinv = [[0.0f64; 6]; 6]; // row i of tn · nn⁺
            for (i, row) in tn_pinv.iter_mut().enumerate().take(m) {
                for (b, x) in row.iter_mut().enumerate().take(k) {
                    *x = (0..k).map(|a| ws[(t[i], n[a])] * nn_pinv[(a, b)]).sum();
                }
            }
            for (i, row) in tn_pinv.iter().enumerate().take(m) {
                for j in 0..m {
                    let s: f64 = (0..k).map(|b| row[b] * ws[(n[b], t[j])]).sum();
                    out[(i, j)] -= s;
                }
            }
            for i in 0..m {
                for j in i + 1..m {
                    let s = 0.5 * (out[(i, j)] + out[(j, i)]);
                    out[(i, j)] = s;
                    out[(j, i)] = s;
                }
            }
        }
    }
    if all_finite(out.as_slice()) { Ok(out) } else { Err(CapabilityError::Numerical { what: "the effective payload on the task axes" }) }
}

/// Selected (or, `selected = false`, the other) axes of `axes`, ascending, and their count.
pub(crate) fn axes_of(axes: &TaskAxes, selected: bool) -> ([usize; 6], usize) {
    let mut idx = [0; 6];
    let mut m = 0;
    for (i, axis) in crate::task::TaskAxis::ALL.iter().enumerate() {
        if axes.contains(*axis) == selected {
            idx[m] = i;
            m += 1;
        }
    }
    (idx, m)
}

/// `L⁻¹` (leading `k × k`, lower triangular) of `nn = L Lᵀ` when every eigenvalue of `nn`
/// provably exceeds `PAYLOAD_RANK_RTOL · λ_max(ws)`: `λ_min(nn) = σ_min(L)² ≥ 1/‖L⁻¹‖_F²` and
/// `λ_max(ws) ≤ tr(ws)`.
fn well_conditioned_factor(nn: &Matrix6<f64>, k: usize, ws: &Matrix6<f64>) -> Option<Matrix6<f64>> {
    let mut l = *nn;
    cholesky_in_place(&mut l, k).ok()?;
    let inv = lower_inverse(&l, k);
    let norm_sq: f64 = (0..k).map(|c| (c..k).map(|i| inv[(i, c)] * inv[(i, c)]).sum::<f64>()).sum();
    let trace = ws.trace();
    (norm_sq.is_finite() && 1.0 / norm_sq > 2.0 * PAYLOAD_RANK_RTOL * trace).then_some(inv)
}

/// `nn⁺` dropping eigenvalues at or below `PAYLOAD_RANK_RTOL · max |λ(ws)|` (the zero padding
/// of `nn` beyond `k` only adds dropped zero eigenvalues).
fn eigen_pinv(nn: &Matrix6<f64>, ws: &Matrix6<f64>) -> Matrix6<f64> {
    let scale = ws.symmetric_eigenvalues().amax();
    let eig = nn.symmetric_eigen();
    let mut pinv = Matrix6::zeros();
    for i in 0..6 {
        let l = eig.eigenvalues[i];
        if l > PAYLOAD_RANK_RTOL * scale {
            let v = eig.eigenvectors.column(i);
            pinv += v * v.transpose() / l;
        }
    }
    pinv
}
