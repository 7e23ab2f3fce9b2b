//! Rigid-body dynamics of any model (fixed or floating base): mass matrix (CRBA), inverse (RNEA)
//! and forward (ABA) dynamics, frame Jacobian and placement, centre of mass. No allocation on
//! success (`tests/no_alloc.rs`).

use std::ffi::c_int;

use spacearm_dynamics::{aba, center_of_mass, crba, frame_jacobian, frame_placement, rnea};

use crate::buffers::{fixed_output, input, output};
use crate::handles::{frame_of, pair, sa_data, sa_model};
use crate::status::guard;

/// Mass matrix M(q) (CRBA) into `m_out`: nv x nv, column-major, both triangles filled.
/// `q`: nq joint positions (rad or m).
///
/// # Safety
/// Handles NULL or live; each array NULL or of its stated length; outputs not overlapping inputs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_crba(model: *const sa_model, data: *mut sa_data, q: *const f64, q_len: usize, m_out: *mut f64, m_out_len: usize) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let (model, d) = unsafe { pair(model, data)? };
        // SAFETY: contract.
        let (q, out) = unsafe { (input("q", q, q_len, d.nq)?, output("m_out", m_out, m_out_len, d.nv * d.nv)?) };
        out.copy_from_slice(crba(model, &mut d.data, q)?.as_slice());
        Ok(())
    })
}

/// Inverse dynamics (RNEA) into `tau_out` (nv): tau = M(q) a + C(q, v) v + G(q), with `q` (nq),
/// `v` (nv) and `a` (nv); gravity from the model. For a floating base the first 6 entries are
/// the base wrench (base frame).
///
/// # Safety
/// Handles NULL or live; each array NULL or of its stated length; outputs not overlapping inputs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_rnea(
    model: *const sa_model,
    data: *mut sa_data,
    q: *const f64,
    q_len: usize,
    v: *const f64,
    v_len: usize,
    a: *const f64,
    a_len: usize,
    tau_out: *mut f64,
    tau_out_len: usize,
) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let (model, d) = unsafe { pair(model, data)? };
        // SAFETY: contract.
        let (q, v, a, out) =
            unsafe { (input("q", q, q_len, d.nq)?, input("v", v, v_len, d.nv)?, input("a", a, a_len, d.nv)?, output("tau_out", tau_out, tau_out_len, d.nv)?) };
        out.copy_from_slice(rnea(model, &mut d.data, q, v, a)?.as_slice());
        Ok(())
    })
}

/// Forward dynamics (ABA) into `a_out` (nv): a = M^-1 (tau - C v - G), with `q` (nq), `v` (nv),
/// `tau` (nv; for a floating base the first 6 entries are the wrench applied to the base).
///
/// # Safety
/// Handles NULL or live; each array NULL or of its stated length; outputs not overlapping inputs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_aba(
    model: *const sa_model,
    data: *mut sa_data,
    q: *const f64,
    q_len: usize,
    v: *const f64,
    v_len: usize,
    tau: *const f64,
    tau_len: usize,
    a_out: *mut f64,
    a_out_len: usize,
) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let (model, d) = unsafe { pair(model, data)? };
        // SAFETY: contract.
        let (q, v, tau, out) =
            unsafe { (input("q", q, q_len, d.nq)?, input("v", v, v_len, d.nv)?, input("tau", tau, tau_len, d.nv)?, output("a_out", a_out, a_out_len, d.nv)?) };
        out.copy_from_slice(aba(model, &mut d.data, q, v, tau)?.as_slice());
        Ok(())
    })
}

/// Frame Jacobian into `j_out`: 6 x nv, column-major, rows [vx vy vz wx wy wz], world-aligned
/// at the frame origin. `q`: nq; `frame`: an id from `sa_model_frame_id`.
///
/// # Safety
/// Handles NULL or live; each array NULL or of its stated length; outputs not overlapping inputs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_frame_jacobian(
    model: *const sa_model,
    data: *mut sa_data,
    q: *const f64,
    q_len: usize,
    frame: usize,
    j_out: *mut f64,
    j_out_len: usize,
) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let (model, d) = unsafe { pair(model, data)? };
        let frame = frame_of(model, frame)?;
        // SAFETY: contract.
        let (q, out) = unsafe { (input("q", q, q_len, d.nq)?, output("j_out", j_out, j_out_len, 6 * d.nv)?) };
        out.copy_from_slice(frame_jacobian(model, &mut d.data, q, frame)?.as_slice());
        Ok(())
    })
}

/// World pose of `frame` at `q` (nq): `position_out` (3, m) and `rotation_out` (9, the 3x3
/// rotation matrix, column-major; its columns are the frame's axes in world coordinates).
///
/// # Safety
/// Handles NULL or live; each array NULL or of its stated length; outputs not overlapping inputs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_frame_placement(
    model: *const sa_model,
    data: *mut sa_data,
    q: *const f64,
    q_len: usize,
    frame: usize,
    position_out: *mut f64,
    rotation_out: *mut f64,
) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let (model, d) = unsafe { pair(model, data)? };
        let frame = frame_of(model, frame)?;
        // SAFETY: contract.
        let (q, p, r) =
            unsafe { (input("q", q, q_len, d.nq)?, fixed_output::<3>("position_out", position_out)?, fixed_output::<9>("rotation_out", rotation_out)?) };
        let pose = frame_placement(model, &mut d.data, q, frame)?;
        p.copy_from_slice(pose.trans.as_slice());
        r.copy_from_slice(pose.rot.as_slice());
        Ok(())
    })
}

/// Centre of mass of the whole robot (base included) in the world into `com_out` (3, m).
///
/// # Safety
/// Handles NULL or live; each array NULL or of its stated length; outputs not overlapping inputs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_center_of_mass(model: *const sa_model, data: *mut sa_data, q: *const f64, q_len: usize, com_out: *mut f64) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let (model, d) = unsafe { pair(model, data)? };
        // SAFETY: contract.
        let (q, out) = unsafe { (input("q", q, q_len, d.nq)?, fixed_output::<3>("com_out", com_out)?) };
        out.copy_from_slice(center_of_mass(model, &mut d.data, q)?.as_slice());
        Ok(())
    })
}
