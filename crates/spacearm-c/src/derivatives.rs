//! Exact derivatives of the free-flying terms with respect to the joint positions
//! ([`sa_free_flying_derivatives`]): ∂J*/∂q, ∂H*/∂q, ∂K/∂q and, for a payload, ∂(W·S)/∂q
//! (docs/theory.md §4.3, "Derivatives of J* and H*"). The first call on a data allocates the
//! result's buffers (n³ + 6n² + 36n numbers); later calls allocate nothing.

use std::ffi::c_int;

use nalgebra::Matrix6;
use spacearm_dynamics::free_flying_derivatives;

use crate::buffers::{input, output};
use crate::handles::{frame_of, pair, sa_data, sa_model};
use crate::payload::{payload_of, sa_payload};

/// Derivatives of the free-flying terms of hand `frame` at `q` (nq = n joints; base pose from
/// the data), floating base only, computed analytically (not by finite differences). Block `k`
/// of each output is the derivative with respect to `q[k]` (per rad of a revolute joint, per m
/// of a prismatic one), blocks in joint order, each block column-major:
/// - `dj_star_out`: ∂J*/∂q_k, n blocks of 6 x n (`dj_star_len` = 6 n n; world axes at the hand point);
/// - `dh_star_out`: ∂H*/∂q_k, n blocks of n x n (`dh_star_len` = n n n; each symmetric);
/// - `dk_out`: ∂K/∂q_k, n blocks of 6 x 6 (`dk_len` = 36 n);
/// - `d_effective_payload_out`: ∂(W·S)/∂q_k, n blocks of 6 x 6 (`d_effective_payload_len` = 36 n),
///   of `payload` described in the hand frame (as `sa_q_star`); requires `payload`.
///
/// Each output may be NULL to skip it (its length is then ignored); `payload` may be NULL when
/// `d_effective_payload_out` is. Errors as `sa_free_flying`, plus `SA_ERR_SINGULAR` when K + W is
/// not positive definite and `SA_ERR_OUT_OF_MEMORY` if the first call cannot allocate.
///
/// # Safety
/// Handles NULL or live; `payload` NULL or readable; each array NULL or of its stated length;
/// outputs not overlapping inputs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_free_flying_derivatives(
    model: *const sa_model,
    data: *mut sa_data,
    q: *const f64,
    q_len: usize,
    frame: usize,
    payload: *const sa_payload,
    dj_star_out: *mut f64,
    dj_star_len: usize,
    dh_star_out: *mut f64,
    dh_star_len: usize,
    dk_out: *mut f64,
    dk_len: usize,
    d_effective_payload_out: *mut f64,
    d_effective_payload_len: usize,
) -> c_int {
    crate::status::guard(|| {
        // SAFETY: contract.
        let (model, d) = unsafe { pair(model, data)? };
        let frame = frame_of(model, frame)?;
        let n = d.nq;
        // SAFETY: contract.
        let q = unsafe { input("q", q, q_len, n)? };
        // SAFETY: contract (each output is NULL or of its stated length).
        let optional = |name: &str, p: *mut f64, len: usize, expected: usize| {
            if p.is_null() { Ok(None) } else { unsafe { output(name, p, len, expected) }.map(Some) }
        };
        let dj = optional("dj_star_out", dj_star_out, dj_star_len, 6 * n * n)?;
        let dh = optional("dh_star_out", dh_star_out, dh_star_len, n * n * n)?;
        let dk = optional("dk_out", dk_out, dk_len, 36 * n)?;
        let dws = optional("d_effective_payload_out", d_effective_payload_out, d_effective_payload_len, 36 * n)?;
        // SAFETY: contract.
        let payload = match (unsafe { payload.as_ref() }, dws.is_some()) {
            (Some(p), true) => Some(payload_of(p)?),
            (None, true) => return Err(crate::status::null("payload")),
            (_, false) => None,
        };
        let ffd = free_flying_derivatives(model, &mut d.data, q, frame)?;
        if let Some(out) = dj {
            for (block, m) in out.chunks_exact_mut(6 * n).zip(ffd.dj_star()) {
                block.copy_from_slice(m.as_slice());
            }
        }
        if let Some(out) = dh {
            for (block, m) in out.chunks_exact_mut(n * n).zip(ffd.dh_star()) {
                block.copy_from_slice(m.as_slice());
            }
        }
        if let Some(out) = dk {
            for (block, m) in out.chunks_exact_mut(36).zip(ffd.dk()) {
                block.copy_from_slice(m.as_slice());
            }
        }
        if let (Some(out), Some(payload)) = (dws, payload) {
            if d.d_effective_payload.len() != n {
                d.d_effective_payload.resize(n, Matrix6::zeros());
            }
            ffd.effective_payload_derivatives_into(&payload, &mut d.d_effective_payload)?;
            for (block, m) in out.chunks_exact_mut(36).zip(&d.d_effective_payload) {
                block.copy_from_slice(m.as_slice());
            }
        }
        Ok(())
    })
}
