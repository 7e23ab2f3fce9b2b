//! Helpers shared by the tests that drive the C entry points from Rust.
#![allow(dead_code)]

use std::ffi::{CStr, CString};
use std::ptr;

use nalgebra::{Matrix3, Matrix6, Rotation3, Unit, Vector3};

use spacearm_c::*;
use spacearm_testutil::SAT7_URDF;

/// The shipped sat7 URDF (spacearm-testutil's path).
pub const SAT7: &str = SAT7_URDF;
pub const LEG: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/models/jumping_leg.urdf");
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

/// A payload with an off-axis CoM and anisotropic inertia, in the hand frame.
pub fn lopsided_payload() -> sa_payload {
    // Principal moments 1, 2, 2.5 kg m^2 about axes turned 0.7 rad about (1, 2, 3).
    let turn = Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(1.0, 2.0, 3.0)), 0.7).into_inner();
    let inertia = turn * Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 2.5)) * turn.transpose();
    let mut i = [0.0; 9];
    i.copy_from_slice((inertia + inertia.transpose()).scale(0.5).as_slice());
    sa_payload { mass: 50.0, com: [0.1, -0.2, 0.3], inertia: i }
}

/// Two postures of sat7 whose hand rotations differ: A and an arbitrary non-singular one.
pub const HAND_FRAME_POSTURES: [[f64; 7]; 2] = [POSTURE_A, [0.4, -1.9, 0.6, 2.0, -0.5, 0.7, 0.3]];

/// A model loaded through the C ABI from `path`, floating (1) or fixed (0), and a data for it.
pub fn load_path(path: &str, floating: i32) -> (*mut sa_model, *mut sa_data) {
    let path = CString::new(path).unwrap();
    let mut model = ptr::null_mut();
    // SAFETY: valid string and out pointer.
    assert_eq!(unsafe { sa_model_from_urdf_file(path.as_ptr(), floating, &mut model) }, SA_OK, "{}", last_error());
    let mut data = ptr::null_mut();
    // SAFETY: live model, valid out pointer.
    assert_eq!(unsafe { sa_data_new(model, &mut data) }, SA_OK, "{}", last_error());
    (model, data)
}

/// The id of frame `name`.
pub fn frame_named(model: *const sa_model, name: &str) -> usize {
    let name = CString::new(name).unwrap();
    let mut id = usize::MAX;
    // SAFETY: live model, valid string and out pointer.
    assert_eq!(unsafe { sa_model_frame_id(model, name.as_ptr(), &mut id) }, SA_OK, "{}", last_error());
    id
}

/// A request for `set` on `frame` and `axes`, the paper's variant, the model's limits, at rest.
pub fn request(set: i32, frame: usize, axes: u32, payload: Option<&sa_payload>) -> sa_request {
    sa_request {
        set,
        frame,
        axes,
        payload: payload.map_or(ptr::null(), |p| p as *const sa_payload),
        torque_limits: ptr::null(),
        torque_limits_len: 0,
        variant: SA_IME_PAPER,
        qd: ptr::null(),
        qd_len: 0,
    }
}

/// W about the hand point in world axes, built by hand from the hand-frame description and the
/// hand rotation R (docs/theory.md §4.3): c = R c_h, I_c = R I_h R^T,
/// W = [[m I, -m [c]x], [m [c]x, I_c - m [c]x [c]x]].
pub fn world_w(p: &sa_payload, r: &Matrix3<f64>) -> Matrix6<f64> {
    let c = r * Vector3::from(p.com);
    let i_c = r * Matrix3::from_column_slice(&p.inertia) * r.transpose();
    let (m, cx) = (p.mass, c.cross_matrix());
    let mut w = Matrix6::zeros();
    w.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Matrix3::identity() * m));
    w.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-cx * m));
    w.fixed_view_mut::<3, 3>(3, 0).copy_from(&(cx * m));
    w.fixed_view_mut::<3, 3>(3, 3).copy_from(&(i_c - cx * cx * m));
    w
}
