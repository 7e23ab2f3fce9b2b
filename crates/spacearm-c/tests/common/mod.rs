//! Helpers shared by the tests that drive the C entry points from Rust.
#![allow(dead_code)]

use std::ffi::{CStr, CString};
use std::ptr;

use spacearm_c::*;
use spacearm_testutil::SAT7_URDF;

pub const POSTURE_A: [f64; 7] = [0.0, -2.3, 0.0, 2.3, 0.0, 0.0, 0.0];

pub fn last_error() -> String {
    // SAFETY: never NULL, NUL-terminated.
    unsafe { CStr::from_ptr(sa_last_error_message()) }.to_str().expect("UTF-8").to_owned()
}

/// sat7 loaded through the C ABI, floating (1) or fixed (0), and a data for it.
pub fn load(floating: i32) -> (*mut sa_model, *mut sa_data) {
    let path = CString::new(SAT7_URDF).unwrap();
    let mut model = ptr::null_mut();
    // SAFETY: valid string and out pointer.
    assert_eq!(unsafe { sa_model_from_urdf_file(path.as_ptr(), floating, &mut model) }, SA_OK, "{}", last_error());
    let mut data = ptr::null_mut();
    // SAFETY: live model, valid out pointer.
    assert_eq!(unsafe { sa_data_new(model, &mut data) }, SA_OK, "{}", last_error());
    (model, data)
}

pub fn free(model: *mut sa_model, data: *mut sa_data) {
    // SAFETY: handles from `load`, released once.
    unsafe {
        sa_data_free(data);
        sa_model_free(model);
    }
}

pub fn hand(model: *const sa_model) -> usize {
    let name = CString::new("hand").unwrap();
    let mut id = usize::MAX;
    // SAFETY: live model, valid string and out pointer.
    assert_eq!(unsafe { sa_model_frame_id(model, name.as_ptr(), &mut id) }, SA_OK);
    id
}

/// The release study's uniform cube of edge 0.5 m held at the centre of one face, in the hand
/// frame (docs/theory.md §4.6): CoM 0.25 m along the hand's z axis (world +x in posture A).
pub fn cube_payload(mass: f64) -> sa_payload {
    let i = mass * 0.25 / 6.0;
    sa_payload { mass, com: [0.0, 0.0, 0.25], inertia: [i, 0.0, 0.0, 0.0, i, 0.0, 0.0, 0.0, i] }
}

/// The hand's world rotation (column-major 3 x 3) at `q`, from `sa_frame_placement`.
pub fn hand_rotation(model: *const sa_model, data: *mut sa_data, q: &[f64; 7]) -> [f64; 9] {
    let (mut p, mut r) = ([0.0; 3], [0.0; 9]);
    // SAFETY: live handles, buffers of the documented sizes.
    assert_eq!(unsafe { sa_frame_placement(model, data, q.as_ptr(), 7, hand(model), p.as_mut_ptr(), r.as_mut_ptr()) }, SA_OK, "{}", last_error());
    r
}
