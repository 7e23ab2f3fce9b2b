//! Capability sets at a stack of postures ([`sa_capability_batch`], outputs [`sa_batch_out`]),
//! in parallel over Rust's `CapabilityWorkspace::evaluate_batch_into`: each posture runs the
//! very computation of a single `sa_capability` call, so a batch equals a loop of them bit for
//! bit.

use std::ffi::c_int;

use spacearm_capability::{BatchError, BatchOptions, EllipsoidBatch, OnError};

use crate::capability::{direction_in, optional_output};
use crate::handles::{pair, sa_data, sa_model};
use crate::request::{Asked, sa_request, workspace};
use crate::status::{Failure, SA_ERR_ARGUMENT, SA_ERR_NON_FINITE, SA_ERR_PANIC, fail, guard, null};

/// `sa_capability_batch`'s `on_error`: stop at the first failing posture (by index) and return
/// its status; the postures before it are computed (`valid` 1), those after it may be skipped.
pub const SA_ON_ERROR_STOP: c_int = 0;
/// `sa_capability_batch`'s `on_error`: fill a failing posture's rows with NaN (its `empty` 0,
/// `valid` 0), go on, and return SA_OK.
pub const SA_ON_ERROR_NAN: c_int = 1;

/// Where `sa_capability_batch` writes the ellipsoids of k postures: caller-owned arrays with
/// one row per posture, posture i first at row i (row-major stacks). Each field is what
/// `sa_ellipsoid_out` holds for one posture (same units, same empty and unbounded reports), k
/// times. Every pointer but `valid` may be NULL to skip that output (`length` is required when
/// `direction` is given).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct sa_batch_out {
    /// k, the number of postures (rows of `qs`); may be 0.
    pub postures: usize,
    /// M, the task dimension the buffers were sized for: must equal the number of task axes of
    /// the request (checked).
    pub dim: usize,
    /// k * M: `semi_axes[i*M + j]` is semi-axis j of posture i, largest first.
    pub semi_axes: *mut f64,
    /// k * M * M: posture i's M x M principal directions, column-major, at `axes + i*M*M`
    /// (entry (r, c) at `axes[i*M*M + r + M*c]`, column c matching semi-axis c).
    pub axes: *mut f64,
    /// k * M: `center[i*M + j]`.
    pub center: *mut f64,
    /// k: the capability index of each posture (see `sa_ellipsoid_out.index`).
    pub index: *mut f64,
    /// k: the residual r^2 of each posture.
    pub residual_sq: *mut f64,
    /// k ints: 1 if posture i's set is empty, else 0.
    pub empty: *mut c_int,
    /// Input, optional: one direction (M, finite, not all zero) for every posture.
    pub direction: *const f64,
    /// k: the length along `direction` at each posture; required when `direction` is not NULL.
    pub length: *mut f64,
    /// k ints, required: 1 if posture i was computed, 0 if it failed (SA_ON_ERROR_NAN) or was
    /// skipped after the failing one (SA_ON_ERROR_STOP).
    pub valid: *mut c_int,
}

/// The checked buffers of `out` for `k` postures of dimension `m`.
struct BatchBuffers<'a> {
    semi_axes: Option<&'a mut [f64]>,
    axes: Option<&'a mut [f64]>,
    center: Option<&'a mut [f64]>,
    index: Option<&'a mut [f64]>,
    residual_sq: Option<&'a mut [f64]>,
    empty: Option<&'a mut [c_int]>,
    along: Option<(&'a [f64], &'a mut [f64])>,
    valid: &'a mut [c_int],
}

/// `len` writable ints at `p`, or `None` for NULL.
///
/// # Safety
/// `p` NULL or `len` writable ints not overlapping any input.
unsafe fn ints<'a>(p: *mut c_int, len: usize) -> Option<&'a mut [c_int]> {
    if p.is_null() {
        return None;
    }
    if len == 0 {
        return Some(&mut []);
    }
    // SAFETY: the caller guarantees `len` writable, unaliased ints at `p`.
    Some(unsafe { std::slice::from_raw_parts_mut(p, len) })
}

impl<'a> BatchBuffers<'a> {
    /// # Safety
    /// `out`'s pointers NULL or of their documented sizes for `out.postures` and `out.dim`.
    unsafe fn of(out: &sa_batch_out, m: usize) -> Result<Self, Failure> {
        if out.dim != m {
            return Err(fail(SA_ERR_ARGUMENT, format!("out.dim is {}, expected {m} (the number of task axes in request.axes)", out.dim)));
        }
        let k = out.postures;
        let too_many = || fail(SA_ERR_ARGUMENT, format!("out.postures = {k} is too large for buffers of k * {m} * {m} doubles"));
        let (km, kmm) = (k.checked_mul(m).ok_or_else(too_many)?, k.checked_mul(m * m).ok_or_else(too_many)?);
        // SAFETY: the caller's contract: each pointer NULL or of its documented size.
        unsafe {
            let valid = ints(out.valid, k).ok_or_else(|| null("out.valid"))?;
            let along = match direction_in("out.direction", out.direction, m)? {
                Some(d) => Some((d, optional_output("out.length", out.length, k)?.ok_or_else(|| null("out.length (out.direction is not NULL)"))?)),
                None => None,
            };
            Ok(BatchBuffers {
                semi_axes: optional_output("out.semi_axes", out.semi_axes, km)?,
                axes: optional_output("out.axes", out.axes, kmm)?,
                center: optional_output("out.center", out.center, km)?,
                index: optional_output("out.index", out.index, k)?,
                residual_sq: optional_output("out.residual_sq", out.residual_sq, k)?,
                empty: ints(out.empty, k),
                along,
                valid,
            })
        }
    }
}

/// The capability set of `request` at each of the k postures of `qs` (row-major k x nq:
/// `qs[i*nq + j]` is joint j of posture i; `qs_len` = k nq with k = `out->postures`), in
/// parallel, written to the k-row arrays of `out`. Each posture is what `sa_capability` gives
/// for it, bit for bit (fixed or floating base, same request rules and units). The request
/// becomes the data's workspace request, as in `sa_capability`; the postures are evaluated on
/// per-job copies of the data (base pose included) and of that workspace.
///
/// - `on_error`: SA_ON_ERROR_STOP (return the first failing posture's status and message,
///   "posture i: ...") or SA_ON_ERROR_NAN (mark it invalid, NaN rows, and return SA_OK).
/// - `failed_index_out` (1, may be NULL): the index of the first posture that failed, or k when
///   none did (also when the call is refused before any posture is computed).
/// - `valid` and the rows of the computed postures are written with both modes, also when
///   SA_ON_ERROR_STOP returns a posture's error.
///
/// `qs` is checked whole first: a NaN or infinity in it refuses the batch (SA_ERR_NON_FINITE
/// naming the entry and its posture) in both modes.
///
/// Threads and memory: runs on rayon's global thread pool (its default size: the
/// RAYON_NUM_THREADS environment variable, else one thread per logical CPU; the threads are
/// started by the first batch and live until the process exits). Unlike `sa_capability`, a
/// batch allocates on every call (per-job copies of the data and workspace, the stacked
/// results); use a loop of `sa_capability` calls where no allocation is allowed.
///
/// # Safety
/// Handles NULL or live; `request` and `out` NULL or readable, their pointers NULL or of their
/// stated lengths; `qs` NULL or `qs_len` doubles; `failed_index_out` NULL or writable; outputs
/// not overlapping inputs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_capability_batch(
    model: *const sa_model,
    data: *mut sa_data,
    request: *const sa_request,
    qs: *const f64,
    qs_len: usize,
    out: *const sa_batch_out,
    on_error: c_int,
    failed_index_out: *mut usize,
) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let out = unsafe { out.as_ref() }.ok_or_else(|| null("out"))?;
        let k = out.postures;
        // SAFETY: contract.
        let failed = unsafe { failed_index_out.as_mut() };
        let failed = failed.map(|f| {
            *f = k;
            f
        });
        // SAFETY: contract.
        let (model, d) = unsafe { pair(model, data)? };
        // SAFETY: contract.
        let request = unsafe { request.as_ref() }.ok_or_else(|| null("request"))?;
        // SAFETY: contract (the request's pointers).
        let asked = unsafe { Asked::of(model, request)? };
        let on_error = match on_error {
            SA_ON_ERROR_STOP => OnError::Stop,
            SA_ON_ERROR_NAN => OnError::Nan,
            x => return Err(fail(SA_ERR_ARGUMENT, format!("on_error must be SA_ON_ERROR_STOP (0) or SA_ON_ERROR_NAN (1), got {x}"))),
        };
        let nq = d.nq;
        let expected = k.checked_mul(nq).ok_or_else(|| fail(SA_ERR_ARGUMENT, format!("out.postures = {k} is too large")))?;
        if qs_len != expected {
            return Err(fail(
                SA_ERR_ARGUMENT,
                format!("qs has length {qs_len}, expected {expected} (out.postures = {k} postures of nq = {nq} joint positions)"),
            ));
        }
        // SAFETY: contract (checked length; the slice is empty when k = 0).
        let qs = if expected == 0 { &[][..] } else { unsafe { std::slice::from_raw_parts(qs.as_ref().ok_or_else(|| null("qs"))?, expected) } };
        if let Some(i) = qs.iter().position(|x| !x.is_finite()) {
            let joint = &model.bodies()[i % nq].joint.name;
            return Err(fail(SA_ERR_NON_FINITE, format!("qs[{i}] (posture {}, joint '{joint}') is not finite ({})", i / nq, qs[i])));
        }
        let m = asked.dim();
        // SAFETY: contract (the output struct's pointers).
        let buffers = unsafe { BatchBuffers::of(out, m)? };
        let ws = workspace(model, &mut d.capability, &mut d.direction, &asked)?;
        let direction = match &buffers.along {
            Some((dir, _)) => {
                d.direction.as_mut_slice().copy_from_slice(dir);
                Some(&d.direction)
            }
            None => None,
        };
        let mut batch = EllipsoidBatch::default();
        let result = ws.evaluate_batch_into(model, &d.data, qs, &mut batch, BatchOptions { on_error, direction }, || false);
        let outcome = match result {
            Ok(()) => Ok(batch.valid.iter().position(|v| !v).unwrap_or(k)),
            Err(BatchError::Posture { index, error }) => {
                let e = Failure::from(error);
                Err((index, fail(e.code, format!("posture {index}: {}", e.message))))
            }
            Err(BatchError::Input(e)) => return Err(e.into()),
            Err(BatchError::Interrupted) => return Err(fail(SA_ERR_PANIC, "internal: the batch was interrupted, but the C batch has no interrupt")),
        };
        write(&batch, m, buffers);
        match outcome {
            Ok(first) => {
                if let Some(f) = failed {
                    *f = first;
                }
                Ok(())
            }
            Err((index, e)) => {
                if let Some(f) = failed {
                    *f = index;
                }
                Err(e)
            }
        }
    })
}

/// Copies the stacked Rust results into the caller's buffers (each posture's axes turned from
/// row-major to column-major).
fn write(batch: &EllipsoidBatch, m: usize, out: BatchBuffers<'_>) {
    if let Some(s) = out.semi_axes {
        s.copy_from_slice(&batch.semi_axes);
    }
    if let Some(a) = out.axes {
        for (dst, src) in a.chunks_exact_mut(m * m).zip(batch.axes.chunks_exact(m * m)) {
            for r in 0..m {
                for c in 0..m {
                    dst[r + m * c] = src[r * m + c];
                }
            }
        }
    }
    if let Some(c) = out.center {
        c.copy_from_slice(&batch.center);
    }
    if let Some(i) = out.index {
        i.copy_from_slice(&batch.index);
    }
    if let Some(r) = out.residual_sq {
        r.copy_from_slice(&batch.residual_sq);
    }
    if let Some(e) = out.empty {
        for (x, &b) in e.iter_mut().zip(&batch.empty) {
            *x = c_int::from(b);
        }
    }
    if let (Some((_, all)), Some(length)) = (out.along, &batch.length) {
        all.copy_from_slice(length);
    }
    for (x, &b) in out.valid.iter_mut().zip(&batch.valid) {
        *x = c_int::from(b);
    }
}
