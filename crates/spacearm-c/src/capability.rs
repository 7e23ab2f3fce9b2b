//! The free-flying Impedance Matching Ellipsoid ([`sa_free_flying_ime`]) and its variant flags.

use std::ffi::c_int;

use spacearm_capability::{ImeVariant, ImeWorkspace, Task, TorqueLimits};

use crate::buffers::{fixed_input, fixed_output, input};
use crate::handles::{frame_of, pair, sa_data, sa_model};
use crate::payload::{payload_of, sa_payload};
use crate::status::{SA_ERR_ARGUMENT, fail, guard, null};

/// IME variant of `sa_free_flying_ime`: the paper's inertia-weighted inverse (Eq. 11).
pub const SA_IME_PAPER: c_int = 0;
/// IME variant of `sa_free_flying_ime`: null-space accelerations chosen to minimize the torque.
pub const SA_IME_TORQUE_OPTIMAL: c_int = 1;

/// The free-flying Impedance Matching Ellipsoid of hand `frame` at `q` (nq = n) carrying
/// `payload`, six task axes (docs/theory.md §4.5): the wrenches F_h = [f; n] (N, N m; world axes
/// at the hand point) the hand can exert from rest in orbit within the torque limits,
/// {F : |L^-1 Q* F| <= 1}. `payload` is described in the hand frame (`sa_payload`); it is
/// turned into world axes at `q` (docs/theory.md §4.3).
/// - `torque_limits`: n limits (N m), or NULL (and `torque_limits_len` ignored) for the model's
///   effort limits;
/// - `variant`: SA_IME_PAPER or SA_IME_TORQUE_OPTIMAL;
/// - `semi_axes_out` (6): semi-axis lengths, largest first (+infinity for an unbounded axis);
/// - `axes_out` (36): the unit principal directions as the columns of a 6 x 6 column-major
///   matrix, column k matching `semi_axes_out[k]`; either output may be NULL;
/// - `direction` (6) and `length_out` (1): if `direction` is not NULL, `*length_out` is the
///   ellipsoid's length along it (normalized here; e.g. `[1,0,0,0,0,0]` = the largest pure force
///   along world +x with zero moment, N); `length_out` must then not be NULL.
///
/// The first call for a task (frame, torque limits) allocates the IME buffers in `data`; later
/// calls with the same task allocate nothing. Floating base only.
///
/// # Safety
/// Handles NULL or live; each array NULL or of its stated length; outputs not overlapping inputs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_free_flying_ime(
    model: *const sa_model,
    data: *mut sa_data,
    q: *const f64,
    q_len: usize,
    frame: usize,
    payload: *const sa_payload,
    torque_limits: *const f64,
    torque_limits_len: usize,
    variant: c_int,
    semi_axes_out: *mut f64,
    axes_out: *mut f64,
    direction: *const f64,
    length_out: *mut f64,
) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let (model, d) = unsafe { pair(model, data)? };
        let frame = frame_of(model, frame)?;
        let n = d.nq;
        // SAFETY: contract.
        let q = unsafe { input("q", q, q_len, n)? };
        // SAFETY: contract.
        let p = payload_of(unsafe { payload.as_ref() }.ok_or_else(|| null("payload"))?)?;
        let limits = if torque_limits.is_null() {
            None
        } else {
            // SAFETY: contract.
            Some(unsafe { input("torque_limits", torque_limits, torque_limits_len, n)? })
        };
        let variant = match variant {
            SA_IME_PAPER => ImeVariant::Paper,
            SA_IME_TORQUE_OPTIMAL => ImeVariant::TorqueOptimal,
            x => return Err(fail(SA_ERR_ARGUMENT, format!("variant must be SA_IME_PAPER (0) or SA_IME_TORQUE_OPTIMAL (1), got {x}"))),
        };
        // SAFETY: contract (each output is NULL or of its stated length).
        let semi = if semi_axes_out.is_null() { None } else { Some(unsafe { fixed_output::<6>("semi_axes_out", semi_axes_out)? }) };
        // SAFETY: as above.
        let axes = if axes_out.is_null() { None } else { Some(unsafe { fixed_output::<36>("axes_out", axes_out)? }) };
        let along = if direction.is_null() {
            None
        } else {
            // SAFETY: as above.
            let dir = unsafe { fixed_input::<6>("direction", direction)? };
            // SAFETY: as above.
            let len = unsafe { length_out.as_mut() }.ok_or_else(|| null("length_out (direction is not NULL)"))?;
            Some((dir, len))
        };
        let same_task = |ws: &ImeWorkspace| {
            ws.task().frame == frame
                && match (&ws.task().torque_limits, limits) {
                    (TorqueLimits::FromModel, None) => true,
                    (TorqueLimits::Given(given), Some(l)) => given.as_slice() == l,
                    _ => false,
                }
        };
        let ws = match d.ime.take() {
            Some(ws) if same_task(&ws) => ws,
            _ => {
                let limits = limits.map_or(TorqueLimits::FromModel, |l| TorqueLimits::Given(l.to_vec()));
                ImeWorkspace::new(model, &Task::new(frame).torque_limits(limits))?
            }
        };
        let ws = d.ime.insert(ws);
        // The hand-frame payload as given: `ImeWorkspace::ime` turns it into world axes at q
        // (docs/theory.md §4.3).
        let e = ws.ime(model, &mut d.data, q, &p, variant)?;
        if let Some(s) = semi {
            s.copy_from_slice(e.semi_axes().as_slice());
        }
        if let Some(a) = axes {
            a.copy_from_slice(e.axes().as_slice());
        }
        if let Some((dir, len)) = along {
            d.direction.copy_from_slice(&dir);
            *len = e.length_along(&d.direction)?;
        }
        Ok(())
    })
}
