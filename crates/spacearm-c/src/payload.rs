//! The rigid payload held at the hand ([`sa_payload`]), described in the hand frame, its
//! validation and its spatial inertia (docs/theory.md §4.3).

use std::ffi::c_int;

use nalgebra::{Matrix3, Vector3};
use spacearm_dynamics::Payload;

use crate::buffers::{check_finite, fixed_output};
use crate::status::{Failure, SA_ERR_NON_FINITE, fail, guard, null};

/// A rigid payload described in the frame that holds it, the **hand frame**
/// (docs/theory.md §4.3, "Payload convention"): fixed to the hand, it does not change as the arm
/// moves. Every function that takes a payload and a posture (`sa_q_star`, `sa_free_flying_ime`)
/// turns it into world axes at that posture itself: c = R com, I_c = R inertia R^T, with R the
/// hand frame's rotation in the world there (as `sa_frame_placement` returns it).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct sa_payload {
    /// Mass, kg, finite and > 0.
    pub mass: f64,
    /// Offset of the payload's centre of mass from the hand frame's origin, m, in hand axes.
    pub com: [f64; 3],
    /// Rotational inertia about the payload's centre of mass, kg m^2, in hand axes: 3 x 3
    /// column-major, symmetric positive semidefinite, principal moments obeying the triangle
    /// inequality.
    pub inertia: [f64; 9],
}

/// The validated Rust payload of `p`, as given (hand frame): `SA_ERR_NON_FINITE` for NaN or
/// infinity, else `SA_ERR_ARGUMENT` for what `Payload::new` refuses.
pub(crate) fn payload_of(p: &sa_payload) -> Result<Payload, Failure> {
    check_finite("payload.com", &p.com)?;
    check_finite("payload.inertia", &p.inertia)?;
    if !p.mass.is_finite() {
        return Err(fail(SA_ERR_NON_FINITE, format!("payload.mass is not finite ({})", p.mass)));
    }
    Ok(Payload::new(p.mass, Vector3::from(p.com), Matrix3::from_column_slice(&p.inertia))?)
}

/// The payload's spatial inertia W into `w_out` (6 x 6 column-major, 36) in **hand axes about
/// the hand frame's origin** (docs/theory.md §4.3):
/// `W = [[m I, -m [c]x], [m [c]x, I_c - m [c]x [c]x]]` with c = `com` and I_c = `inertia` as
/// given. World-aligned at a posture where the hand's rotation is R, it is X W X^T with
/// X = diag(R, R) (what `sa_q_star` uses). Validates the payload (mass > 0, inertia symmetric
/// positive semidefinite obeying the triangle inequality).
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
