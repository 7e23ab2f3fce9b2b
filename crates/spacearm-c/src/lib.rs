//! # spacearm-c
//!
//! The C ABI of spacearm (`include/spacearm.h`, generated from this file by cbindgen; the test
//! `tests/header.rs` fails when the two differ): opaque [`sa_model`] / [`sa_data`] handles,
//! caller-owned column-major output buffers, `int` status codes (`SA_OK` or a negative
//! `SA_ERR_*`) and a thread-local [`sa_last_error_message`]. Every entry point checks its
//! pointers and lengths and runs inside `catch_unwind`, so no Rust panic crosses the boundary.
//!
//! Allocation: [`sa_model_from_urdf_file`], [`sa_model_from_urdf_string`] and [`sa_data_new`]
//! allocate; the dynamics calls do not on success (`tests/no_alloc.rs` checks it);
//! [`sa_free_flying_ime`] allocates its buffers on the first call for a task (frame, torque
//! limits) and nothing after that. A failure may allocate its message.

#![allow(non_camel_case_types)]

use std::cell::RefCell;
use std::ffi::{CStr, c_char, c_int};
use std::fmt::Display;
use std::panic::{AssertUnwindSafe, catch_unwind};

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3};
use spacearm_capability::{CapabilityError, ImeVariant, ImeWorkspace, Task, TorqueLimits};
use spacearm_dynamics::{Data, DynamicsError, Payload, aba, center_of_mass, crba, frame_jacobian, frame_placement, free_flying, q_star_into, rnea};
use spacearm_model::{Base, FrameId, Model, ModelError};

/// Success.
pub const SA_OK: c_int = 0;
/// A required pointer argument is NULL.
pub const SA_ERR_NULL: c_int = -1;
/// A bad argument: wrong array length, frame id out of range, a data made for another model,
/// a fixed-base model given to a free-flying function, an invalid payload or base pose, a
/// string that is not UTF-8, an unknown flag value.
pub const SA_ERR_ARGUMENT: c_int = -2;
/// An input array holds NaN or +-infinity.
pub const SA_ERR_NON_FINITE: c_int = -3;
/// The model could not be loaded or built (file, URDF, validation), an unknown frame name, or
/// a joint without an effort limit when the model's limits were asked for.
pub const SA_ERR_MODEL: c_int = -4;
/// A singular posture or a matrix that is not positive definite (H_b, H*, J* H*^-1 J*^T, K + W),
/// or a numerical failure.
pub const SA_ERR_SINGULAR: c_int = -5;
/// An internal panic was caught (a bug in spacearm: please report the message).
pub const SA_ERR_PANIC: c_int = -6;

/// IME variant of `sa_free_flying_ime`: the paper's inertia-weighted inverse (Eq. 11).
pub const SA_IME_PAPER: c_int = 0;
/// IME variant of `sa_free_flying_ime`: null-space accelerations chosen to minimize the torque.
pub const SA_IME_TORQUE_OPTIMAL: c_int = 1;

/// An immutable robot model (opaque). Made by `sa_model_from_urdf_file` or
/// `sa_model_from_urdf_string`, released by `sa_model_free`. May be shared between threads.
pub struct sa_model {
    model: Model,
}

/// Every work buffer of one model (opaque): the only allocation of the dynamics calls. Made by
/// `sa_data_new` for one model and used only with that model, by one thread at a time; holds
/// the base pose and gravity. Released by `sa_data_free`.
pub struct sa_data {
    data: Data,
    nq: usize,
    nv: usize,
    nframes: usize,
    q_star: DMatrix<f64>,
    /// The IME buffers of the last `sa_free_flying_ime` task (frame, limits), made on its first
    /// call and reused while the task stays the same, so repeated calls allocate nothing.
    ime: Option<ImeWorkspace>,
    direction: DVector<f64>,
}

/// A rigid payload held at a frame, as in the Rust `Payload`: `mass` (kg, > 0), `com` (m) the
/// vector from the frame origin to the payload's centre of mass and `inertia` (kg m^2, 3x3
/// column-major, symmetric positive semidefinite) about that centre of mass. The free-flying
/// functions take it in WORLD axes at the hand point; `sa_payload_in_world` converts one
/// described in the hand frame.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct sa_payload {
    pub mass: f64,
    pub com: [f64; 3],
    pub inertia: [f64; 9],
}

// ---------------------------------------------------------------------------------------------
// Errors and the panic guard.

/// A refused call: status code and message (allocated only on failure).
struct Failure {
    code: c_int,
    message: String,
}

fn fail(code: c_int, message: impl Display) -> Failure {
    Failure { code, message: message.to_string() }
}

fn null(name: &str) -> Failure {
    fail(SA_ERR_NULL, format!("{name} is NULL"))
}

impl From<ModelError> for Failure {
    fn from(e: ModelError) -> Self {
        fail(SA_ERR_MODEL, e)
    }
}

impl From<DynamicsError> for Failure {
    fn from(e: DynamicsError) -> Self {
        let code = match &e {
            DynamicsError::NonFinite { .. } => SA_ERR_NON_FINITE,
            DynamicsError::NotPositiveDefinite { .. } => SA_ERR_SINGULAR,
            DynamicsError::Model(_) => SA_ERR_MODEL,
            _ => SA_ERR_ARGUMENT,
        };
        fail(code, e)
    }
}

impl From<CapabilityError> for Failure {
    fn from(e: CapabilityError) -> Self {
        match e {
            CapabilityError::Dynamics(d) => d.into(),
            CapabilityError::Model(m) => m.into(),
            e => {
                let code = match &e {
                    CapabilityError::NonFinite { .. } => SA_ERR_NON_FINITE,
                    CapabilityError::NotPositiveDefinite { .. } | CapabilityError::SingularJacobian { .. } | CapabilityError::Numerical { .. } => {
                        SA_ERR_SINGULAR
                    }
                    CapabilityError::MissingEffortLimit { .. } => SA_ERR_MODEL,
                    _ => SA_ERR_ARGUMENT,
                };
                fail(code, e)
            }
        }
    }
}

thread_local! {
    /// The message of the last failed call on this thread, NUL-terminated.
    static LAST_ERROR: RefCell<Vec<u8>> = RefCell::new(vec![0]);
}

fn set_last_error(message: &str) {
    let _ = LAST_ERROR.try_with(|cell| {
        if let Ok(mut buf) = cell.try_borrow_mut() {
            buf.clear();
            buf.extend(message.bytes().map(|b| if b == 0 { b'?' } else { b }));
            buf.push(0);
        }
    });
}

/// Runs `f`, turning its failure or panic into a status code and the last-error message.
fn guard(f: impl FnOnce() -> Result<(), Failure>) -> c_int {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => SA_OK,
        Ok(Err(e)) => {
            set_last_error(&e.message);
            e.code
        }
        Err(payload) => {
            let what = payload.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| payload.downcast_ref::<String>().cloned()).unwrap_or_default();
            set_last_error(&format!("internal panic caught (a bug in spacearm, please report): {what}"));
            SA_ERR_PANIC
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Checked views of the caller's pointers.

/// `len` doubles at `p`, which must be `expected` long and finite.
///
/// # Safety
/// `p` must be NULL or point to `len` readable doubles.
unsafe fn input<'a>(name: &str, p: *const f64, len: usize, expected: usize) -> Result<&'a [f64], Failure> {
    if len != expected {
        return Err(fail(SA_ERR_ARGUMENT, format!("{name} has length {len}, expected {expected}")));
    }
    if expected == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(null(name));
    }
    // SAFETY: the caller guarantees `len` readable doubles at `p`.
    let s = unsafe { std::slice::from_raw_parts(p, len) };
    check_finite(name, s)?;
    Ok(s)
}

fn check_finite(name: &str, s: &[f64]) -> Result<(), Failure> {
    match s.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(fail(SA_ERR_NON_FINITE, format!("{name}[{i}] is not finite ({})", s[i]))),
        None => Ok(()),
    }
}

/// `N` finite doubles at `p`, copied.
///
/// # Safety
/// `p` must be NULL or point to `N` readable doubles.
unsafe fn fixed_input<const N: usize>(name: &str, p: *const f64) -> Result<[f64; N], Failure> {
    // SAFETY: forwarded to the caller.
    let s = unsafe { input(name, p, N, N)? };
    let mut out = [0.0; N];
    out.copy_from_slice(s);
    Ok(out)
}

/// `len` writable doubles at `p`, which must be `expected` long.
///
/// # Safety
/// `p` must be NULL or point to `len` writable doubles that no input overlaps.
unsafe fn output<'a>(name: &str, p: *mut f64, len: usize, expected: usize) -> Result<&'a mut [f64], Failure> {
    if len != expected {
        return Err(fail(SA_ERR_ARGUMENT, format!("{name} has length {len}, expected {expected}")));
    }
    if expected == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(null(name));
    }
    // SAFETY: the caller guarantees `len` writable, unaliased doubles at `p`.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, len) })
}

/// # Safety
/// As [`output`] with `N` doubles.
unsafe fn fixed_output<'a, const N: usize>(name: &str, p: *mut f64) -> Result<&'a mut [f64], Failure> {
    // SAFETY: forwarded to the caller.
    unsafe { output(name, p, N, N) }
}

/// # Safety
/// `p` must be NULL or a live model from this library.
unsafe fn model_ref<'a>(p: *const sa_model) -> Result<&'a Model, Failure> {
    // SAFETY: a non-null `p` is a live `sa_model` (caller's contract).
    unsafe { p.as_ref() }.map(|m| &m.model).ok_or_else(|| null("model"))
}

/// The model and its data, checked to match.
///
/// # Safety
/// `m` and `d` must be NULL or live handles from this library, `d` not used elsewhere now.
unsafe fn pair<'a>(m: *const sa_model, d: *mut sa_data) -> Result<(&'a Model, &'a mut sa_data), Failure> {
    // SAFETY: forwarded to the caller.
    let model = unsafe { model_ref(m)? };
    // SAFETY: a non-null `d` is a live `sa_data` used by this thread only (caller's contract).
    let data = unsafe { d.as_mut() }.ok_or_else(|| null("data"))?;
    if data.nq != model.nq() || data.nv != model.nv() || data.nframes != model.frames().len() {
        return Err(fail(
            SA_ERR_ARGUMENT,
            format!(
                "data was made for another model (nq {}, nv {}, {} frames; this model: nq {}, nv {}, {} frames)",
                data.nq,
                data.nv,
                data.nframes,
                model.nq(),
                model.nv(),
                model.frames().len()
            ),
        ));
    }
    Ok((model, data))
}

fn frame_of(model: &Model, frame: usize) -> Result<FrameId, Failure> {
    if frame < model.frames().len() {
        Ok(FrameId(frame))
    } else {
        Err(fail(SA_ERR_ARGUMENT, format!("frame id {frame} is out of range (the model has {} frames)", model.frames().len())))
    }
}

/// # Safety
/// `p` must be NULL or a NUL-terminated string.
unsafe fn c_str<'a>(name: &str, p: *const c_char) -> Result<&'a str, Failure> {
    if p.is_null() {
        return Err(null(name));
    }
    // SAFETY: non-null and NUL-terminated (caller's contract).
    unsafe { CStr::from_ptr(p) }.to_str().map_err(|e| fail(SA_ERR_ARGUMENT, format!("{name} is not UTF-8: {e}")))
}

fn base_of(floating: c_int) -> Result<Base, Failure> {
    match floating {
        0 => Ok(Base::Fixed),
        1 => Ok(Base::Floating),
        x => Err(fail(SA_ERR_ARGUMENT, format!("floating must be 0 (fixed base) or 1 (floating base), got {x}"))),
    }
}

fn payload_of(p: &sa_payload) -> Result<Payload, Failure> {
    check_finite("payload.com", &p.com)?;
    check_finite("payload.inertia", &p.inertia)?;
    if !p.mass.is_finite() {
        return Err(fail(SA_ERR_NON_FINITE, format!("payload.mass is not finite ({})", p.mass)));
    }
    Ok(Payload::new(p.mass, Vector3::from(p.com), Matrix3::from_column_slice(&p.inertia))?)
}

fn to_c_payload(p: &Payload) -> sa_payload {
    let mut inertia = [0.0; 9];
    inertia.copy_from_slice(p.inertia().as_slice());
    sa_payload { mass: p.mass(), com: p.com().into(), inertia }
}

// ---------------------------------------------------------------------------------------------
// Errors.

/// The message of the last failed call on this thread (UTF-8, NUL-terminated; empty if no call
/// failed yet). Never NULL. Successful calls leave it unchanged. Valid until the next failing
/// call on the same thread; copy it to keep it.
#[unsafe(no_mangle)]
pub extern "C" fn sa_last_error_message() -> *const c_char {
    static EMPTY: &[u8; 1] = b"\0";
    // SAFETY: the buffer is never empty (it ends with NUL) and lives as long as the thread; only
    // a failing call replaces its contents, which the contract allows to invalidate the pointer.
    LAST_ERROR.try_with(|cell| unsafe { (*cell.as_ptr()).as_ptr().cast::<c_char>() }).unwrap_or(EMPTY.as_ptr().cast())
}

// ---------------------------------------------------------------------------------------------
// Model.

/// Loads a URDF file. `floating`: 0 = the root link is fixed to the world, 1 = it is a
/// free-flying base (6 extra velocity coordinates). On success `*out` is a new model to release
/// with `sa_model_free`; on failure `*out` is set to NULL.
///
/// # Safety
/// `path` must be NULL or a NUL-terminated string, `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_model_from_urdf_file(path: *const c_char, floating: c_int, out: *mut *mut sa_model) -> c_int {
    guard(|| {
        // SAFETY: `out` is NULL or writable (contract).
        let out = unsafe { out.as_mut() }.ok_or_else(|| null("out"))?;
        *out = std::ptr::null_mut();
        // SAFETY: `path` is NULL or NUL-terminated (contract).
        let path = unsafe { c_str("path", path)? };
        let model = Model::from_urdf_file(path, base_of(floating)?)?;
        *out = Box::into_raw(Box::new(sa_model { model }));
        Ok(())
    })
}

/// Builds a model from URDF text (`xml`, NUL-terminated UTF-8). `floating` and `out` as in
/// `sa_model_from_urdf_file`.
///
/// # Safety
/// `xml` must be NULL or a NUL-terminated string, `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_model_from_urdf_string(xml: *const c_char, floating: c_int, out: *mut *mut sa_model) -> c_int {
    guard(|| {
        // SAFETY: `out` is NULL or writable (contract).
        let out = unsafe { out.as_mut() }.ok_or_else(|| null("out"))?;
        *out = std::ptr::null_mut();
        // SAFETY: `xml` is NULL or NUL-terminated (contract).
        let xml = unsafe { c_str("xml", xml)? };
        let model = Model::from_urdf_str(xml, base_of(floating)?)?;
        *out = Box::into_raw(Box::new(sa_model { model }));
        Ok(())
    })
}

/// Releases a model (NULL is ignored). Every data made for it must be released too (before or
/// after; a data does not reference its model).
///
/// # Safety
/// `model` must be NULL or a model from this library not yet released.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_model_free(model: *mut sa_model) {
    if !model.is_null() {
        // SAFETY: made by Box::into_raw in this library, released once (contract).
        let _ = catch_unwind(AssertUnwindSafe(|| drop(unsafe { Box::from_raw(model) })));
    }
}

/// `*out` = nq, the number of joints (length of every `q`).
///
/// # Safety
/// `model` NULL or live, `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_model_nq(model: *const sa_model, out: *mut usize) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let (model, out) = unsafe { (model_ref(model)?, out.as_mut().ok_or_else(|| null("out"))?) };
        *out = model.nq();
        Ok(())
    })
}

/// `*out` = nv, the number of velocity coordinates: nq, plus 6 for a floating base (the base
/// twist, in the base frame, comes first).
///
/// # Safety
/// `model` NULL or live, `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_model_nv(model: *const sa_model, out: *mut usize) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let (model, out) = unsafe { (model_ref(model)?, out.as_mut().ok_or_else(|| null("out"))?) };
        *out = model.nv();
        Ok(())
    })
}

/// `*out` = 1 for a floating base, 0 for a fixed one.
///
/// # Safety
/// `model` NULL or live, `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_model_is_floating(model: *const sa_model, out: *mut c_int) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let (model, out) = unsafe { (model_ref(model)?, out.as_mut().ok_or_else(|| null("out"))?) };
        *out = c_int::from(model.is_floating());
        Ok(())
    })
}

/// `*out` = the number of frames (every link is one); frame ids are 0 .. count-1.
///
/// # Safety
/// `model` NULL or live, `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_model_frame_count(model: *const sa_model, out: *mut usize) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let (model, out) = unsafe { (model_ref(model)?, out.as_mut().ok_or_else(|| null("out"))?) };
        *out = model.frames().len();
        Ok(())
    })
}

/// `*out` = the id of the frame (link) called `name`. SA_ERR_MODEL if there is none.
///
/// # Safety
/// `model` NULL or live, `name` NULL or NUL-terminated, `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_model_frame_id(model: *const sa_model, name: *const c_char, out: *mut usize) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let (model, name, out) = unsafe { (model_ref(model)?, c_str("name", name)?, out.as_mut().ok_or_else(|| null("out"))?) };
        *out = model.frame_id(name)?.0;
        Ok(())
    })
}

/// The joints' effort limits from the model (N m or N; URDF `<limit effort>`), `out` of
/// length nq. A joint without a limit gives 0 or a non-finite value there.
///
/// # Safety
/// `model` NULL or live, `out` NULL or `out_len` writable doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_model_effort_limits(model: *const sa_model, out: *mut f64, out_len: usize) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let model = unsafe { model_ref(model)? };
        // SAFETY: contract.
        let out = unsafe { output("out", out, out_len, model.nq())? };
        for (o, b) in out.iter_mut().zip(model.bodies()) {
            *o = b.joint.limits.effort;
        }
        Ok(())
    })
}

// ---------------------------------------------------------------------------------------------
// Data.

/// Allocates every work buffer for `model` (base pose identity, gravity from the model). The
/// only allocation the dynamics calls need. On failure `*out` is set to NULL.
///
/// # Safety
/// `model` NULL or live, `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_data_new(model: *const sa_model, out: *mut *mut sa_data) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let out = unsafe { out.as_mut() }.ok_or_else(|| null("out"))?;
        *out = std::ptr::null_mut();
        // SAFETY: contract.
        let model = unsafe { model_ref(model)? };
        let d = sa_data {
            data: Data::new(model),
            nq: model.nq(),
            nv: model.nv(),
            nframes: model.frames().len(),
            q_star: DMatrix::zeros(model.nq(), 6),
            ime: None,
            direction: DVector::zeros(6),
        };
        *out = Box::into_raw(Box::new(d));
        Ok(())
    })
}

/// Releases a data (NULL is ignored).
///
/// # Safety
/// `data` must be NULL or a data from this library not yet released.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_data_free(data: *mut sa_data) {
    if !data.is_null() {
        // SAFETY: made by Box::into_raw in this library, released once (contract).
        let _ = catch_unwind(AssertUnwindSafe(|| drop(unsafe { Box::from_raw(data) })));
    }
}

/// Sets the base pose used by the following calls: `position` (3, m) and unit quaternion
/// `quaternion_xyzw` (4, [x, y, z, w], norm 1 within 1e-9; not rescaled) of the root link in
/// the world. Identity when the data is made.
///
/// # Safety
/// `data` NULL or live; `position` NULL or 3 doubles; `quaternion_xyzw` NULL or 4 doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_data_set_base_pose(data: *mut sa_data, position: *const f64, quaternion_xyzw: *const f64) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let d = unsafe { data.as_mut() }.ok_or_else(|| null("data"))?;
        // SAFETY: contract.
        let (p, q) = unsafe { (fixed_input::<3>("position", position)?, fixed_input::<4>("quaternion_xyzw", quaternion_xyzw)?) };
        Ok(d.data.set_base_pose(p, q)?)
    })
}

// ---------------------------------------------------------------------------------------------
// Dynamics (no allocation on success).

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
/// `v` (nv) and `a` (nv); gravity from the data. For a floating base the first 6 entries are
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

// ---------------------------------------------------------------------------------------------
// Free-flying (floating-base models; at rest, in orbit).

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
/// (world axes at the hand point) on a payload of spatial inertia `w` from rest in orbit.
/// `w`: 6 x 6 column-major (36), symmetric positive semidefinite, about the hand point in world
/// axes (`sa_payload_spatial_inertia`). For a singular W (a point mass) Q* F_h is meaningful
/// only for F_h in range(W). Floating base only; recomputes J*, H* (as `sa_free_flying`).
///
/// # Safety
/// Handles NULL or live; each array NULL or of its stated length; outputs not overlapping inputs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_q_star(
    model: *const sa_model,
    data: *mut sa_data,
    q: *const f64,
    q_len: usize,
    frame: usize,
    w: *const f64,
    q_star_out: *mut f64,
    q_star_len: usize,
) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let (model, d) = unsafe { pair(model, data)? };
        let frame = frame_of(model, frame)?;
        let n = d.nq;
        // SAFETY: contract.
        let (q, w, out) = unsafe { (input("q", q, q_len, n)?, fixed_input::<36>("w", w)?, output("q_star_out", q_star_out, q_star_len, 6 * n)?) };
        let w = Matrix6::from_column_slice(&w);
        let ff = free_flying(model, &mut d.data, q, frame)?;
        q_star_into(ff, &w, &mut d.q_star)?;
        out.copy_from_slice(d.q_star.as_slice());
        Ok(())
    })
}

/// The payload's spatial inertia W about the frame origin into `w_out` (6 x 6 column-major,
/// 36): W = [[m I, -m [c]x], [m [c]x, I_c - m [c]x [c]x]]. Validates the payload (mass > 0,
/// inertia symmetric positive semidefinite obeying the triangle inequality).
///
/// # Safety
/// `payload` NULL or readable; `w_out` NULL or 36 writable doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_payload_spatial_inertia(payload: *const sa_payload, w_out: *mut f64) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let p = unsafe { payload.as_ref() }.ok_or_else(|| null("payload"))?;
        // SAFETY: contract.
        let out = unsafe { fixed_output::<36>("w_out", w_out)? };
        out.copy_from_slice(payload_of(p)?.spatial_inertia().as_slice());
        Ok(())
    })
}

/// The free-flying Impedance Matching Ellipsoid of hand `frame` at `q` (nq = n) carrying
/// `payload` (world axes at the hand point), six task axes: the wrenches F_h = [f; n] (N, N m)
/// the hand can exert from rest in orbit within the torque limits, {F : |L^-1 Q* F| <= 1}.
/// - `torque_limits`: n limits (N m), or NULL (and `torque_limits_len` ignored) for the model's
///   effort limits;
/// - `variant`: SA_IME_PAPER or SA_IME_TORQUE_OPTIMAL;
/// - `semi_axes_out` (6): semi-axis lengths, largest first (+infinity for an unbounded axis);
/// - `axes_out` (36): the unit principal directions as the columns of a 6 x 6 column-major
///   matrix, column k matching semi_axes_out[k]; either output may be NULL;
/// - `direction` (6) and `length_out` (1): if `direction` is not NULL, `*length_out` is the
///   ellipsoid's length along it (normalized here; e.g. [1,0,0,0,0,0] = the largest pure force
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guard_turns_a_panic_into_a_status() {
        let prev = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let code = guard(|| panic!("boom"));
        std::panic::set_hook(prev);
        assert_eq!(code, SA_ERR_PANIC);
        // SAFETY: never NULL, NUL-terminated.
        let msg = unsafe { CStr::from_ptr(sa_last_error_message()) }.to_str().unwrap();
        assert!(msg.contains("internal panic") && msg.contains("boom"), "{msg}");
    }

    #[test]
    fn message_is_empty_before_any_failure_and_never_null() {
        let p = std::thread::spawn(|| {
            // SAFETY: never NULL, NUL-terminated.
            unsafe { CStr::from_ptr(sa_last_error_message()) }.to_bytes().len()
        });
        assert_eq!(p.join().unwrap(), 0);
    }
}
