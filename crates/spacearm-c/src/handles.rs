//! The opaque handles: [`sa_model`] (an immutable robot model) and [`sa_data`] (the work buffers
//! of one model), their constructors, queries and `free` functions, and the checks that a data
//! belongs to its model.

use std::ffi::{c_char, c_int};
use std::panic::{AssertUnwindSafe, catch_unwind};

use nalgebra::{DMatrix, DVector, Matrix6};
use spacearm_capability::CapabilityWorkspace;
use spacearm_dynamics::Data;
use spacearm_model::{Base, FrameId, Model};

use crate::buffers::{c_str, check_finite, fixed_input, output};
use crate::status::{Failure, SA_ERR_ARGUMENT, fail, guard, null};

/// An immutable robot model (opaque). Made by `sa_model_from_urdf_file` or
/// `sa_model_from_urdf_string`, released by `sa_model_free`. May be shared between threads.
pub struct sa_model {
    /// The Rust model.
    pub(crate) model: Model,
}

/// Every work buffer of one model (opaque): the only allocation of the dynamics calls. Made by
/// `sa_data_new` for one model and used only with that model, by one thread at a time; holds
/// the base pose (gravity is the model's). Released by `sa_data_free`.
pub struct sa_data {
    /// The Rust work buffers (kinematics, dynamics, free-flying terms, base pose).
    pub(crate) data: Data,
    /// The model's nq and nv (buffer sizes of the calls; the pairing is checked by model id).
    pub(crate) nq: usize,
    /// See `nq`.
    pub(crate) nv: usize,
    /// Q* (n x 6) of the last `sa_q_star`, copied out to the caller.
    pub(crate) q_star: DMatrix<f64>,
    /// ∂(W·S)/∂q_k (n of them) of the last `sa_free_flying_derivatives` with a payload, copied
    /// out to the caller; sized on the first such call.
    pub(crate) d_effective_payload: Vec<Matrix6<f64>>,
    /// The Rust front door of the last `sa_capability`, `sa_capability_batch` or
    /// `sa_free_flying_ime` request: made on the first call, kept while the request stays the
    /// same (repeated calls allocate nothing on a floating base), updated by `set_request` when
    /// it changes (its buffers are kept when only the set, payload, variant or q̇ change).
    pub(crate) capability: Option<CapabilityWorkspace>,
    /// The caller's direction (M entries of the last request), copied here so that no call
    /// allocates; resized only when the task dimension M changes.
    pub(crate) direction: DVector<f64>,
}

/// The model behind `p`.
///
/// # Safety
/// `p` must be NULL or a live model from this library.
pub(crate) unsafe fn model_ref<'a>(p: *const sa_model) -> Result<&'a Model, Failure> {
    // SAFETY: a non-null `p` is a live `sa_model` (caller's contract).
    unsafe { p.as_ref() }.map(|m| &m.model).ok_or_else(|| null("model"))
}

/// The model and its data, checked to match.
///
/// # Safety
/// `m` and `d` must be NULL or live handles from this library, `d` not used elsewhere now.
pub(crate) unsafe fn pair<'a>(m: *const sa_model, d: *mut sa_data) -> Result<(&'a Model, &'a mut sa_data), Failure> {
    // SAFETY: forwarded to the caller.
    let model = unsafe { model_ref(m)? };
    // SAFETY: a non-null `d` is a live `sa_data` used by this thread only (caller's contract).
    let data = unsafe { d.as_mut() }.ok_or_else(|| null("data"))?;
    // The data is tied to the model it was made for (its ModelId), not to its sizes: a model of
    // the same sizes but other inertias is refused (DynamicsError::DataMismatch → SA_ERR_ARGUMENT).
    data.data.check(model)?;
    Ok((model, data))
}

/// The frame id `frame`, checked against the model's frame count.
pub(crate) fn frame_of(model: &Model, frame: usize) -> Result<FrameId, Failure> {
    if frame < model.frames().len() {
        Ok(FrameId(frame))
    } else {
        Err(fail(SA_ERR_ARGUMENT, format!("frame id {frame} is out of range (the model has {} frames)", model.frames().len())))
    }
}

/// The base of the `floating` flag: 0 = fixed, 1 = floating.
pub(crate) fn base_of(floating: c_int) -> Result<Base, Failure> {
    match floating {
        0 => Ok(Base::Fixed),
        1 => Ok(Base::Floating),
        x => Err(fail(SA_ERR_ARGUMENT, format!("floating must be 0 (fixed base) or 1 (floating base), got {x}"))),
    }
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

/// Sets the gravity (3 doubles, m/s^2, world frame) every algorithm uses with `model`, e.g.
/// zero for a fixed-base arm studied in orbit. Defaults: [0, 0, -9.81] for a fixed base, zero
/// for a floating one. Data objects made for the model stay valid. Not thread-safe with calls
/// that use the model at the same time.
///
/// # Safety
/// `model` NULL or live and not used by another thread now; `gravity` NULL or 3 doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_model_set_gravity(model: *mut sa_model, gravity: *const f64) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let m = unsafe { model.as_mut() }.ok_or_else(|| null("model"))?;
        // SAFETY: contract.
        let g = unsafe { fixed_input::<3>("gravity", gravity)? };
        check_finite("gravity", &g)?;
        m.model.set_gravity(nalgebra::Vector3::from(g))?;
        Ok(())
    })
}

// ---------------------------------------------------------------------------------------------
// Data.

/// Allocates every work buffer for `model` (base pose identity). The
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
        // The dense buffers too (Data allocates them lazily otherwise): none after this call.
        let mut data = Data::new(model);
        data.reserve_dense()?;
        let d = sa_data {
            data,
            nq: model.nq(),
            nv: model.nv(),
            q_star: DMatrix::zeros(model.nq(), 6),
            d_effective_payload: Vec::new(),
            capability: None,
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
