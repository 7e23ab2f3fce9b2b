//! Free-flying quantities of a floating-base model at rest in orbit: J*, H*, K
//! ([`sa_free_flying`]) and the torque map Q* of a hand-frame payload ([`sa_q_star`]). No
//! allocation on success.

use std::ffi::c_int;

use spacearm_dynamics::{free_flying, q_star_into};

use crate::buffers::{fixed_output, input, output};
use crate::handles::{frame_of, pair, sa_data, sa_model};
use crate::payload::{payload_of, sa_payload};
use crate::status::{guard, null};

/// Free-flying quantities of hand `frame` at `q` (nq = n joints; base pose from the data),
/// floating base only:
/// - `j_star_out`: J* = J_m - J_b H_b^-1 H_bm, 6 x n column-major (`j_star_len` = 6 n);
/// - `h_star_out`: H* = H_m - H_bm^T H_b^-1 H_bm, n x n column-major (`h_star_len` = n n);
/// - `k_out`: K, the locked robot's spatial inertia about the hand point, 6 x 6 column-major (36).
///
/// Each output may be NULL to skip it (its length is then ignored).
///
/// # Safety
/// Handles NULL or live; each array NULL or of its stated length; outputs not overlapping inputs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_free_flying(
    model: *const sa_model,
    data: *mut sa_data,
    q: *const f64,
    q_len: usize,
    frame: usize,
    j_star_out: *mut f64,
    j_star_len: usize,
    h_star_out: *mut f64,
    h_star_len: usize,
    k_out: *mut f64,
) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let (model, d) = unsafe { pair(model, data)? };
        let frame = frame_of(model, frame)?;
        let n = d.nq;
        // SAFETY: contract.
        let q = unsafe { input("q", q, q_len, n)? };
        // SAFETY: contract (each output is NULL or of its stated length).
        let j = if j_star_out.is_null() { None } else { Some(unsafe { output("j_star_out", j_star_out, j_star_len, 6 * n)? }) };
        // SAFETY: as above.
        let h = if h_star_out.is_null() { None } else { Some(unsafe { output("h_star_out", h_star_out, h_star_len, n * n)? }) };
        // SAFETY: as above.
        let k = if k_out.is_null() { None } else { Some(unsafe { fixed_output::<36>("k_out", k_out)? }) };
        let ff = free_flying(model, &mut d.data, q, frame)?;
        if let Some(j) = j {
            j.copy_from_slice(ff.j_star.as_slice());
        }
        if let Some(h) = h {
            h.copy_from_slice(ff.h_star.as_slice());
        }
        if let Some(k) = k {
            k.copy_from_slice(ff.k.as_slice());
        }
        Ok(())
    })
}

/// The torque map Q* (Eqs. 33-35) into `q_star_out`: n x 6 column-major (`q_star_len` = 6 n),
/// so that tau = Q* F_h are the joint torques that make hand `frame` exert the wrench F_h
/// (world axes at the hand point) from rest in orbit on `payload`, which is described in the
/// hand frame (`sa_payload`) and turned into world axes at `q` here: W = X W_hand X^T,
/// X = diag(R, R), R the hand's rotation at `q` (docs/theory.md §4.3). For a singular W (a point
/// mass) Q* F_h is meaningful only for F_h in range(W) (docs/theory.md §4.5). Floating base
/// only; recomputes J*, H* (as `sa_free_flying`).
///
/// # Safety
/// Handles NULL or live; `payload` NULL or readable; each array NULL or of its stated length;
/// outputs not overlapping inputs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_q_star(
    model: *const sa_model,
    data: *mut sa_data,
    q: *const f64,
    q_len: usize,
    frame: usize,
    payload: *const sa_payload,
    q_star_out: *mut f64,
    q_star_len: usize,
) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let (model, d) = unsafe { pair(model, data)? };
        let frame = frame_of(model, frame)?;
        let n = d.nq;
        // SAFETY: contract.
        let (q, out) = unsafe { (input("q", q, q_len, n)?, output("q_star_out", q_star_out, q_star_len, 6 * n)?) };
        // SAFETY: contract.
        let payload = payload_of(unsafe { payload.as_ref() }.ok_or_else(|| null("payload"))?)?;
        let ff = free_flying(model, &mut d.data, q, frame)?;
        // The hand-frame payload in world axes at q (docs/theory.md §4.3): c = R c_h, I_c = R I_h R^T.
        let w = payload.spatial_inertia_world(&ff.hand_rotation);
        q_star_into(ff, &w, &mut d.q_star)?;
        out.copy_from_slice(d.q_star.as_slice());
        Ok(())
    })
}
