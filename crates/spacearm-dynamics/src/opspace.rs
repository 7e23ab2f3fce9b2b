//! Operational-space inertia `Λ = (J M⁻¹ Jᵀ)⁻¹` of a frame (docs/theory.md §2, Eq. 11).

use nalgebra::{Dyn, Matrix6, MatrixView, U1, U6};

/// An `m × m` view into a 6×6 buffer.
pub type TaskMatrixView<'a> = MatrixView<'a, f64, Dyn, Dyn, U1, U6>;
use spacearm_model::{FrameId, Model};

use crate::crba::crba;
use crate::data::Data;
use crate::error::DynamicsError;
use crate::jacobian::fill_jacobian;
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place};

/// `Λ` for the task rows `rows` (indices into `[vx vy vz wx wy wz]`, each once) of `frame`'s
/// world-aligned Jacobian: the inertia the hand presents along those directions (kg, kg·m).
/// Errors when `M` or `J M⁻¹ Jᵀ` is not positive definite (a singular posture for the task).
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
    data.chol.copy_from(&data.mass_matrix);
    cholesky_in_place(&mut data.chol, nv).map_err(|(pivot, value)| DynamicsError::NotPositiveDefinite {
        what: "the mass matrix",
        pivot,
        value,
        hint: "a body with no mass or inertia on a moving joint makes M singular",
    })?;
    for (c, &r) in rows.iter().enumerate() {
        for k in 0..nv {
            data.minv_jt[(k, c)] = data.jacobian[(r, k)];
        }
    }
    cholesky_solve_in_place(&data.chol, nv, &mut data.minv_jt, m);
    // J M⁻¹ Jᵀ into the leading m×m block, then invert it by Cholesky.
    let mut a = Matrix6::<f64>::zeros();
    for (i, &r) in rows.iter().enumerate() {
        for j in 0..m {
            a[(i, j)] = (0..nv).map(|k| data.jacobian[(r, k)] * data.minv_jt[(k, j)]).sum();
        }
    }
    for i in m..6 {
        a[(i, i)] = 1.0; // pad the unused block with the identity
    }
    let chol = nalgebra::Cholesky::new(a).ok_or(DynamicsError::NotPositiveDefinite {
        what: "J M⁻¹ Jᵀ",
        pivot: 0,
        value: 0.0,
        hint: "the Jacobian loses rank along the task axes (singular posture)",
    })?;
    data.lambda = chol.inverse();
    Ok(data.lambda.view((0, 0), (m, m)))
}
