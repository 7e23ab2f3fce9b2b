//! The rigid payload held at the hand ([`sa_payload`]), its validation and its spatial inertia.

use std::ffi::c_int;

use nalgebra::{Matrix3, Vector3};
use spacearm_dynamics::Payload;

use crate::buffers::{check_finite, fixed_input, fixed_output};
use crate::status::{Failure, SA_ERR_NON_FINITE, fail, guard, null};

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

/// The validated Rust payload of `p` (`SA_ERR_NON_FINITE` for NaN or infinity, else
/// `SA_ERR_ARGUMENT` for what `Payload::new` refuses).
pub(crate) fn payload_of(p: &sa_payload) -> Result<Payload, Failure> {
    check_finite("payload.com", &p.com)?;
    check_finite("payload.inertia", &p.inertia)?;
    if !p.mass.is_finite() {
        return Err(fail(SA_ERR_NON_FINITE, format!("payload.mass is not finite ({})", p.mass)));
    }
    Ok(Payload::new(p.mass, Vector3::from(p.com), Matrix3::from_column_slice(&p.inertia))?)
}

/// The C form of a Rust payload.
pub(crate) fn to_c_payload(p: &Payload) -> sa_payload {
    let mut inertia = [0.0; 9];
    inertia.copy_from_slice(p.inertia().as_slice());
    sa_payload { mass: p.mass(), com: p.com().into(), inertia }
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

/// Converts a payload described in the hand frame (`in_hand`: com and inertia in hand axes)
/// into world axes at the hand point (`out`): c_w = R c, I_w = R I R^T, with `hand_rotation`
/// (9, column-major) the hand frame's rotation in the world, e.g. from `sa_frame_placement`.
/// `out` may equal `in_hand`.
///
/// # Safety
/// `in_hand` NULL or readable; `hand_rotation` NULL or 9 doubles; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_payload_in_world(in_hand: *const sa_payload, hand_rotation: *const f64, out: *mut sa_payload) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let p = *unsafe { in_hand.as_ref() }.ok_or_else(|| null("in_hand"))?;
        // SAFETY: contract.
        let r = unsafe { fixed_input::<9>("hand_rotation", hand_rotation)? };
        if out.is_null() {
            return Err(null("out"));
        }
        let world = payload_of(&p)?.in_world(&Matrix3::from_column_slice(&r))?;
        // SAFETY: non-null and writable (contract).
        unsafe { out.write(to_c_payload(&world)) };
        Ok(())
    })
}
