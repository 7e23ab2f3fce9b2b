//! Capability sets at one posture over the Rust front door (`CapabilityWorkspace`):
//! [`sa_capability`] (any set, any task axes, fixed or floating base) with its output struct
//! [`sa_ellipsoid_out`], and the older six-axis [`sa_free_flying_ime`], now a thin wrapper over
//! the same path.

use std::ffi::c_int;

use nalgebra::DVector;
use spacearm_capability::{CapabilitySet, Ellipsoid, TaskAxes};
use spacearm_dynamics::DynamicsError;
use spacearm_model::Model;

use crate::buffers::{fixed_output, input, output};
use crate::handles::{frame_of, pair, sa_data, sa_model};
use crate::payload::{payload_of, sa_payload};
use crate::request::{Asked, sa_request, variant_of, workspace};
use crate::status::{Failure, SA_ERR_ARGUMENT, fail, guard, null};

/// Where `sa_capability` writes the ellipsoid {x : |A x + c| <= 1} of its request
/// (docs/theory.md §2.1): caller-owned buffers sized for the task dimension M (the number of
/// bits in `sa_request.axes`). Every pointer may be NULL to skip that output (except `length`
/// when `direction` is given). x is a wrench [f; n] (N, N m) for the IME and the MFE, an
/// acceleration [a; alpha] (m/s^2, rad/s^2) for the DME, on the task axes in the order
/// vx vy vz wx wy wz, world-aligned at the hand frame's origin.
///
/// - Empty set (the bias torques alone, e.g. holding the arm and payload against gravity on a
///   fixed base, exceed the limits): `*empty` = 1, `*residual_sq` >= 1, every semi-axis 0,
///   `*length` 0; `center` is then the least-squares point closest to feasible.
/// - Unbounded set (the torques do not limit some direction): those semi-axes are +INFINITY,
///   as is `*length` along such a direction. A floating base's set is centered at 0 and never
///   empty (at rest in orbit).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct sa_ellipsoid_out {
    /// M, the length the buffers below were sized for: must equal the number of task axes of
    /// the request (checked, SA_ERR_ARGUMENT).
    pub dim: usize,
    /// M semi-axis lengths, largest first (+INFINITY for an unbounded axis, 0 when empty).
    pub semi_axes: *mut f64,
    /// The unit principal directions as the columns of an M x M column-major matrix (M*M),
    /// column k matching `semi_axes[k]`, each column's largest entry positive.
    pub axes: *mut f64,
    /// The center F0 = -A^+ c (M): the bias-balancing wrench or acceleration (0 at rest with no
    /// gravity and on a floating base).
    pub center: *mut f64,
    /// The capability index (1): the product of the singular values of the set's torque map
    /// (IME: the impedance-matching index w of Eq. 13; DME: of J^T Lambda; MFE: of J^T).
    pub index: *mut f64,
    /// The residual r^2 = |c + A F0|^2 (1), dimensionless; the set is empty when r^2 >= 1.
    pub residual_sq: *mut f64,
    /// 1 if the set is empty, else 0 (1 int).
    pub empty: *mut c_int,
    /// Input, optional: a direction (M, finite, not all zero; normalized here) along which
    /// `*length` is measured from the center, e.g. {1, 0, 0} on SA_AXIS_VX | SA_AXIS_VY |
    /// SA_AXIS_VZ for the largest force along world +x.
    pub direction: *const f64,
    /// The length along `direction` (1): N, N m, m/s^2 or rad/s^2 as the set; required when
    /// `direction` is not NULL.
    pub length: *mut f64,
}

/// The checked outputs of one evaluation.
pub(crate) struct Outputs<'a> {
    semi_axes: Option<&'a mut [f64]>,
    axes: Option<&'a mut [f64]>,
    center: Option<&'a mut [f64]>,
    index: Option<&'a mut f64>,
    residual_sq: Option<&'a mut f64>,
    empty: Option<&'a mut c_int>,
    along: Option<(&'a [f64], &'a mut f64)>,
}

/// `len` writable doubles at `p`, or `None` for NULL.
///
/// # Safety
/// `p` NULL or `len` writable doubles not overlapping any input.
pub(crate) unsafe fn optional_output<'a>(name: &str, p: *mut f64, len: usize) -> Result<Option<&'a mut [f64]>, Failure> {
    // SAFETY: forwarded to the caller.
    if p.is_null() { Ok(None) } else { Ok(Some(unsafe { output(name, p, len, len)? })) }
}

/// The direction `name` (`m` finite doubles, not all zero), or `None` when it is NULL.
///
/// # Safety
/// `direction` NULL or `m` readable doubles.
pub(crate) unsafe fn direction_in<'a>(name: &str, direction: *const f64, m: usize) -> Result<Option<&'a [f64]>, Failure> {
    if direction.is_null() {
        return Ok(None);
    }
    // SAFETY: forwarded to the caller.
    let d = unsafe { input(name, direction, m, m)? };
    if d.iter().all(|x| *x == 0.0) {
        return Err(fail(SA_ERR_ARGUMENT, format!("{name} is the zero vector, which defines no direction")));
    }
    Ok(Some(d))
}

/// The direction `names.0` and the double `names.1` its length goes to, or `None` when the
/// direction is NULL; the length must not be NULL then.
///
/// # Safety
/// `direction` NULL or `m` readable doubles; `length` NULL or writable.
unsafe fn along<'a>(names: (&str, &str), direction: *const f64, m: usize, length: *mut f64) -> Result<Option<(&'a [f64], &'a mut f64)>, Failure> {
    // SAFETY: forwarded to the caller.
    let Some(d) = (unsafe { direction_in(names.0, direction, m)? }) else { return Ok(None) };
    // SAFETY: forwarded to the caller.
    let length = unsafe { length.as_mut() }.ok_or_else(|| null(&format!("{} ({} is not NULL)", names.1, names.0)))?;
    Ok(Some((d, length)))
}

impl<'a> Outputs<'a> {
    /// The buffers of `out` for a task of dimension `m`.
    ///
    /// # Safety
    /// `out`'s pointers NULL or of their documented sizes for `out.dim`.
    unsafe fn of(out: &sa_ellipsoid_out, m: usize) -> Result<Self, Failure> {
        if out.dim != m {
            return Err(fail(SA_ERR_ARGUMENT, format!("out.dim is {}, expected {m} (the number of task axes in request.axes)", out.dim)));
        }
        // SAFETY: the caller's contract: each pointer NULL or of its documented size.
        unsafe {
            Ok(Outputs {
                semi_axes: optional_output("out.semi_axes", out.semi_axes, m)?,
                axes: optional_output("out.axes", out.axes, m * m)?,
                center: optional_output("out.center", out.center, m)?,
                index: out.index.as_mut(),
                residual_sq: out.residual_sq.as_mut(),
                empty: out.empty.as_mut(),
                along: along(("out.direction", "out.length"), out.direction, m, out.length)?,
            })
        }
    }

    /// Writes `e`; `buffer` (M) holds the direction while its length is computed.
    fn write(self, e: &Ellipsoid, buffer: &mut DVector<f64>) -> Result<(), Failure> {
        if let Some((d, length)) = self.along {
            buffer.as_mut_slice().copy_from_slice(d);
            *length = e.length_along(buffer)?;
        }
        if let Some(s) = self.semi_axes {
            s.copy_from_slice(e.semi_axes().as_slice());
        }
        if let Some(a) = self.axes {
            a.copy_from_slice(e.axes().as_slice());
        }
        if let Some(c) = self.center {
            c.copy_from_slice(e.center().as_slice());
        }
        if let Some(i) = self.index {
            *i = e.index().unwrap_or(f64::NAN);
        }
        if let Some(r) = self.residual_sq {
            *r = e.residual_sq();
        }
        if let Some(x) = self.empty {
            *x = c_int::from(e.is_empty());
        }
        Ok(())
    }
}

/// `asked` at `q` through the data's front-door workspace, written to `out`.
fn evaluate(model: &Model, d: &mut sa_data, asked: &Asked<'_>, q: &[f64], out: Outputs<'_>) -> Result<(), Failure> {
    let ws = workspace(model, &mut d.capability, &mut d.direction, asked)?;
    let e = ws.evaluate(model, &mut d.data, q)?;
    out.write(e, &mut d.direction)
}

/// The capability set of `request` at joint positions `q` (nq), for a fixed or a floating
/// base (docs/theory.md §2, §4.5), written to the caller's buffers in `out` (M = the number of
/// task axes). Fixed base: with the model's gravity and the request's q̇ (a bias torque that
/// moves the center and may empty the set); floating base: at rest in orbit, with the data's
/// base pose. The payload (IME) is in the hand frame (`sa_payload`) and is turned into world
/// axes at `q` here.
///
/// The data keeps one workspace for the last request: the first call for a request makes it;
/// a call with a different set, payload, variant or q̇ but the same task (frame, axes, torque
/// limits) keeps its buffers; a new task remakes it. On either base repeated calls with the
/// same request allocate nothing, nor do changes of only the set, payload or variant with the
/// model's torque limits (given limits and a fixed base's q̇ are copied into the new request:
/// small allocations).
///
/// Errors: SA_ERR_NULL (`request`, `out`, `q`, the IME's `request.payload`, `out.length` with a
/// direction), SA_ERR_ARGUMENT (a flag, `request.axes` 0 or above SA_AXES_ALL, a payload for the
/// DME or MFE, a frame out of range, a length, `out.dim` not M, a torque limit <= 0 or below 1e-6
/// times the largest (the same rule for every set), `qd` on a
/// floating base or for the MFE, a zero direction, a data of another model), SA_ERR_NON_FINITE
/// (NaN or infinity in `q`, the payload, the limits, `qd`, the direction), SA_ERR_MODEL (a joint
/// without an effort limit, or one below 1e-6 times the largest, when `torque_limits` is NULL),
/// SA_ERR_SINGULAR (a singular posture,
/// or a payload with no inertia on a task axis: e.g. a point mass on a moment axis).
///
/// # Safety
/// Handles NULL or live; `request` and `out` NULL or readable, their pointers NULL or of their
/// stated lengths; `q` NULL or `q_len` doubles; outputs not overlapping inputs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_capability(
    model: *const sa_model,
    data: *mut sa_data,
    request: *const sa_request,
    q: *const f64,
    q_len: usize,
    out: *const sa_ellipsoid_out,
) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let (model, d) = unsafe { pair(model, data)? };
        // SAFETY: contract.
        let request = unsafe { request.as_ref() }.ok_or_else(|| null("request"))?;
        // SAFETY: contract (the request's pointers).
        let asked = unsafe { Asked::of(model, request)? };
        // SAFETY: contract.
        let q = unsafe { input("q", q, q_len, d.nq)? };
        // SAFETY: contract.
        let out = unsafe { out.as_ref() }.ok_or_else(|| null("out"))?;
        // SAFETY: contract (the output struct's pointers).
        let out = unsafe { Outputs::of(out, asked.dim())? };
        evaluate(model, d, &asked, q, out)
    })
}

/// The free-flying Impedance Matching Ellipsoid of hand `frame` at `q` (nq = n) carrying
/// `payload`, six task axes (docs/theory.md §4.5): the wrenches F_h = [f; n] (N, N m; world axes
/// at the hand point) the hand can exert from rest in orbit within the torque limits,
/// {F : |L^-1 Q* F| <= 1}. `payload` is described in the hand frame (`sa_payload`); it is
/// turned into world axes at `q` (docs/theory.md §4.3). The same numbers as `sa_capability`
/// with SA_SET_IME and SA_AXES_ALL (it is that call, with its workspace in `data`).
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
        let variant = variant_of("variant", variant)?;
        // SAFETY: contract (each output is NULL or of its stated length).
        let out = unsafe {
            Outputs {
                semi_axes: if semi_axes_out.is_null() { None } else { Some(fixed_output::<6>("semi_axes_out", semi_axes_out)?) },
                axes: if axes_out.is_null() { None } else { Some(fixed_output::<36>("axes_out", axes_out)?) },
                center: None,
                index: None,
                residual_sq: None,
                empty: None,
                along: along(("direction", "length_out"), direction, 6, length_out)?,
            }
        };
        if !model.is_floating() {
            return Err(DynamicsError::FixedBase { what: "sa_free_flying_ime" }.into());
        }
        let asked = Asked { set: CapabilitySet::Ime(p), frame, axes: TaskAxes::ALL, limits, variant, qd: None };
        evaluate(model, d, &asked, q, out)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_zero_direction_is_refused_by_name() {
        let d = [0.0; 3];
        // SAFETY: 3 readable doubles.
        let e = unsafe { direction_in("out.direction", d.as_ptr(), 3) }.expect_err("refused");
        assert_eq!(e.code, SA_ERR_ARGUMENT);
        assert!(e.message.contains("out.direction is the zero vector"), "{}", e.message);
    }
}
