//! Operational-space inertia `Λ = (J M⁻¹ Jᵀ)⁻¹` of a frame (docs/theory.md §2, Eq. 11), and the kernel
//! [`lambda_from_g`] that forms it from `G = L_M⁻¹ Jᵀ` (`M = L_M L_Mᵀ`) for every caller: this
//! module's [`operational_space_inertia`], and the capability sets' fixed-base (`J`, `M`) and
//! free-flying (`J*`, `H*`, docs/theory.md §4.5) paths.

use nalgebra::{Dyn, Matrix6, MatrixView, U1, U6};

/// An `m × m` view into a 6×6 buffer.
pub type TaskMatrixView<'a> = MatrixView<'a, f64, Dyn, Dyn, U1, U6>;
use spacearm_model::{FrameId, Model};

use crate::crba::crba;
use crate::data::Data;
use crate::error::DynamicsError;
use crate::jacobian::fill_jacobian;
use crate::linalg::{all_finite, cholesky_in_place, frobenius, gram_accurate, gram_factor, householder_qr, jacobi_svd, lower_solve_in_place, upper_inverse};

/// Relative tolerance of the full-row-rank test on the task Jacobian in [`lambda_from_g`]: `J`
/// counts as singular when `σ_min(G) ≤ SINGULAR_TASK_RTOL · σ_max(G)`, `G = L_M⁻¹ Jᵀ`, i.e.
/// when `J M⁻¹ Jᵀ` has a condition number above 10²⁰. Scale-dependent when the task mixes
/// linear and angular rows (m vs rad).
pub const SINGULAR_TASK_RTOL: f64 = 1e-10;

/// Why [`lambda_from_g`] formed no `Λ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LambdaError {
    /// `G` (so `J`) has numerical rank `rank < m`; `smallest` is `σ_min(G)²`, the smallest
    /// eigenvalue of `J M⁻¹ Jᵀ`.
    Rank {
        /// The numerical rank found.
        rank: usize,
        /// `σ_min(G)²`.
        smallest: f64,
    },
    /// `m` is 0 or above 6, or a buffer is shorter than `n × m`.
    Shape,
    /// A non-finite intermediate (overflow); names it.
    Numerical(&'static str),
}

/// `Λ = (GᵀG)⁻¹` (leading `m × m`, `1 ≤ m ≤ 6`) for the `n × m` column-major `G = L_M⁻¹ Jᵀ`,
/// so that `Λ = (J M⁻¹ Jᵀ)⁻¹` (Eq. 11; `J*`, `H*` give `Λ*`, docs/theory.md §4.5), after the full-row-rank
/// test of [`SINGULAR_TASK_RTOL`]-like `rank_rtol` on `σ(G)`. With `GᵀG = RᵀR`:
/// `Λ = R⁻¹ R⁻ᵀ`, `R` by Cholesky of `GᵀG` when that keeps the accuracy ([`gram_accurate`]:
/// then `κ(G)` is at most a few hundred and `J` has full rank), else by Householder QR of `G`
/// (in `scratch`, `n × m`), the rank decided by the bound `κ(R) ≤ ‖R‖_F ‖R⁻¹‖_F` when that is
/// small, else by the singular values of `R` ([`jacobi_svd`]). Working on `G` keeps the
/// condition number at `κ(J) κ(M)^½` instead of squaring it. `n = 0` (no joints) is rank 0.
/// Allocates nothing.
pub fn lambda_from_g(g: &[f64], n: usize, m: usize, scratch: &mut [f64], rank_rtol: f64) -> Result<Matrix6<f64>, LambdaError> {
    if m == 0 || m > 6 || g.len() < n * m {
        return Err(LambdaError::Shape);
    }
    if n == 0 {
        // No joints: `J` (m × 0) has rank 0, and `G` has no columns to read.
        return Err(LambdaError::Rank { rank: 0, smallest: 0.0 });
    }
    let g = &g[..n * m];
    if let Some(r) = gram_factor(g, n, m) {
        let r_inv = upper_inverse(&r, m);
        if gram_accurate(frobenius(&r, m) * frobenius(&r_inv, m), n, m) {
            return lambda_of(&r_inv, m);
        }
    }
    let r = if n >= m {
        let s = scratch.get_mut(..n * m).ok_or(LambdaError::Shape)?;
        s.copy_from_slice(g);
        let mut tau = [0.0; 6];
        householder_qr(s, n, m, &mut tau)
    } else {
        let mut r = Matrix6::zeros(); // G padded with zero rows: σ(G) and zeros
        for (j, col) in g.chunks_exact(n).enumerate() {
            for (i, x) in col.iter().enumerate() {
                r[(i, j)] = *x;
            }
        }
        r
    };
    let r_inv = upper_inverse(&r, m);
    let bound = frobenius(&r, m) * frobenius(&r_inv, m);
    if n < m || !(bound.is_finite() && bound * rank_rtol < 1.0) {
        let (sigma, _) = jacobi_svd(&r, m).ok_or(LambdaError::Numerical("the SVD of L_M⁻¹Jᵀ"))?;
        let (lo, hi) = sigma[..m].iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &s| (lo.min(s), hi.max(s)));
        let rank = sigma[..m].iter().filter(|&&s| s > rank_rtol * hi).count();
        if rank < m {
            return Err(LambdaError::Rank { rank, smallest: lo * lo });
        }
    }
    lambda_of(&r_inv, m)
}

/// `Λ = R⁻¹ R⁻ᵀ` (leading `m × m`) from `R⁻¹`.
fn lambda_of(r_inv: &Matrix6<f64>, m: usize) -> Result<Matrix6<f64>, LambdaError> {
    let mut lambda = Matrix6::zeros();
    for i in 0..m {
        for j in i..m {
            let x: f64 = (j..m).map(|k| r_inv[(i, k)] * r_inv[(j, k)]).sum();
            lambda[(i, j)] = x;
            lambda[(j, i)] = x;
        }
    }
    if all_finite(lambda.as_slice()) { Ok(lambda) } else { Err(LambdaError::Numerical("Λ")) }
}

/// `Λ` for the task rows `rows` (indices into `[vx vy vz wx wy wz]`, each once) of `frame`'s
/// world-aligned Jacobian: the inertia the hand presents along those directions (kg, kg·m).
/// Errors when `M` is not positive definite, or `J` loses rank along the task rows (a singular
/// posture for the task: [`SINGULAR_TASK_RTOL`]; `pivot` is the rank found, `value` the smallest
/// eigenvalue of `J M⁻¹ Jᵀ`).
pub fn operational_space_inertia<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    frame: FrameId,
    rows: &[usize],
) -> Result<TaskMatrixView<'d>, DynamicsError> {
    data.check_frame(frame)?;
    let m = rows.len();
    if m == 0 || m > 6 {
        return Err(DynamicsError::WrongLength { arg: "task rows", expected: 6, got: m });
    }
    for (k, &r) in rows.iter().enumerate() {
        if r >= 6 || rows[..k].contains(&r) {
            return Err(DynamicsError::BadTaskRow(r));
        }
    }
    crba(model, data, q)?;
    fill_jacobian(data, frame);
    let nv = data.nv;
    crate::data::dense(&mut data.chol, nv, nv, "the mass matrix factor")?;
    data.chol.copy_from(&data.mass_matrix);
    cholesky_in_place(&mut data.chol, nv).map_err(|p| DynamicsError::NotPositiveDefinite {
        what: "the mass matrix",
        pivot: p.index,
        value: p.value,
        hint: "a body with no mass or inertia on a moving joint makes M singular",
    })?;
    // G = L_M⁻¹ Jᵀ in the first m columns of `minv_jt`; `chol` is the QR scratch once G is formed.
    for (c, &r) in rows.iter().enumerate() {
        for k in 0..nv {
            data.minv_jt[(k, c)] = data.jacobian[(r, k)];
        }
    }
    lower_solve_in_place(&data.chol, nv, &mut data.minv_jt, m);
    let g = &data.minv_jt.as_slice()[..nv * m];
    data.lambda = lambda_from_g(g, nv, m, data.chol.as_mut_slice(), SINGULAR_TASK_RTOL).map_err(|e| match e {
        LambdaError::Rank { rank, smallest } => DynamicsError::NotPositiveDefinite {
            what: "J M⁻¹ Jᵀ",
            pivot: rank,
            value: smallest,
            hint: "the Jacobian loses rank along the task axes (singular posture)",
        },
        LambdaError::Shape | LambdaError::Numerical(_) => DynamicsError::NonFiniteResult { what: "Λ", index: 0, value: f64::NAN },
    })?;
    Ok(data.lambda.view((0, 0), (m, m)))
}
