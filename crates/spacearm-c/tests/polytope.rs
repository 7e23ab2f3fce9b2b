//! `sa_capability_polytope` against the Rust front door (`CapabilityWorkspace::evaluate_polytope`):
//! vertices, half-spaces, volume, center and the empty flag bit for bit, fixed and floating sat7,
//! both variants; the counts written when a buffer is too small; the refusals.

mod common;

use std::ptr;

use common::*;
use nalgebra::{Matrix3, Vector3};
use spacearm_c::*;
use spacearm_capability::{CapabilityRequest, CapabilityWorkspace, ImeVariant, Task, TaskAxes, TorqueLimits};
use spacearm_dynamics::{ModelData, Payload};
use spacearm_model::{Base, FrameId, Model};

struct Out {
    vertices: Vec<f64>,
    nv: usize,
    normals: Vec<f64>,
    offsets: Vec<f64>,
    nh: usize,
    volume: f64,
    center: Vec<f64>,
    empty: i32,
}

fn call(model: *const sa_model, data: *mut sa_data, req: &sa_request, q: &[f64], m: usize, cap: usize) -> (i32, Out) {
    let mut o =
        Out { vertices: vec![0.0; cap * m], nv: 0, normals: vec![0.0; cap * m], offsets: vec![0.0; cap], nh: 0, volume: -1.0, center: vec![0.0; m], empty: -1 };
    let out = sa_polytope_out {
        dim: m,
        vertex_capacity: cap,
        vertices: o.vertices.as_mut_ptr(),
        vertex_count: &mut o.nv,
        halfspace_capacity: cap,
        normals: o.normals.as_mut_ptr(),
        offsets: o.offsets.as_mut_ptr(),
        halfspace_count: &mut o.nh,
        volume: &mut o.volume,
        center: o.center.as_mut_ptr(),
        empty: &mut o.empty,
    };
    // SAFETY: live handles, buffers of the stated sizes.
    let rc = unsafe { sa_capability_polytope(model, data, req, q.as_ptr(), q.len(), &out) };
    (rc, o)
}

#[test]
fn matches_the_rust_front_door_bit_for_bit() {
    let payload = cube_payload(80.0);
    let limits = vec![30.0, 25.0, 20.0, 15.0, 10.0, 8.0, 5.0];
    for floating in [0, 1] {
        let (model, data) = load(floating);
        let frame = hand(model);
        let rust_model = Model::from_urdf_file(SAT7, if floating == 1 { Base::Floating } else { Base::Fixed }).unwrap();
        let mut rust_data = rust_model.data();
        for (axes, mask) in [(TaskAxes::ALL, SA_AXES_ALL), (TaskAxes::LINEAR, SA_AXIS_VX | SA_AXIS_VY | SA_AXIS_VZ)] {
            for (variant, c_variant) in [(ImeVariant::Paper, SA_IME_PAPER), (ImeVariant::TorqueOptimal, SA_IME_TORQUE_OPTIMAL)] {
                let mut req = request(SA_SET_IME, frame, mask, Some(&payload));
                req.torque_limits = limits.as_ptr();
                req.torque_limits_len = limits.len();
                req.variant = c_variant;
                let task = Task::new(FrameId(frame)).axes(axes).torque_limits(TorqueLimits::Given(limits.clone()));
                let p = Payload::new(payload.mass, Vector3::from(payload.com), Matrix3::from_column_slice(&payload.inertia)).unwrap();
                let mut ws = CapabilityWorkspace::new(&rust_model, &CapabilityRequest::ime(task, p).variant(variant)).unwrap();
                for q in [POSTURE_A, [0.3, -1.1, 0.4, 1.9, -0.5, 0.7, 0.2]] {
                    let m = axes.dim();
                    let (rc, o) = call(model, data, &req, &q, m, 600);
                    assert_eq!(rc, SA_OK, "{}", last_error());
                    let r = ws.evaluate_polytope_into(&rust_model, &mut rust_data, &q).unwrap();
                    assert_eq!(o.nv, r.vertices().nrows());
                    assert_eq!(o.nh, r.halfspaces().1.len());
                    for k in 0..o.nv {
                        for j in 0..m {
                            assert_eq!(o.vertices[k * m + j].to_bits(), r.vertices()[(k, j)].to_bits());
                        }
                    }
                    for k in 0..o.nh {
                        assert_eq!(o.offsets[k].to_bits(), r.halfspaces().1[k].to_bits());
                        for j in 0..m {
                            assert_eq!(o.normals[k * m + j].to_bits(), r.halfspaces().0[(k, j)].to_bits());
                        }
                    }
                    assert_eq!(o.volume.to_bits(), r.volume().to_bits());
                    assert_eq!(o.center, r.center().as_slice());
                    assert_eq!(o.empty, i32::from(r.is_empty()));
                }
            }
        }
        free(model, data);
    }
}

#[test]
fn a_small_buffer_gets_the_counts_and_a_clear_error() {
    let (model, data) = load(1);
    let payload = cube_payload(80.0);
    let mut req = request(SA_SET_IME, hand(model), SA_AXES_ALL, Some(&payload));
    req.variant = SA_IME_TORQUE_OPTIMAL;
    let (rc, o) = call(model, data, &req, &POSTURE_A, 6, 10);
    assert_eq!(rc, SA_ERR_ARGUMENT);
    assert!(last_error().contains("out.vertices has room for 10 rows"), "{}", last_error());
    assert!(o.nv > 10);
    let (rc, o2) = call(model, data, &req, &POSTURE_A, 6, o.nv.max(o.nh));
    assert_eq!(rc, SA_OK, "{}", last_error());
    assert_eq!(o2.nv, o.nv);
    // Wrong dimension, NULL output, counts NULL with a buffer.
    let (rc, _) = call(model, data, &req, &POSTURE_A, 3, 200);
    assert_eq!(rc, SA_ERR_ARGUMENT);
    assert!(last_error().contains("out.dim"));
    // SAFETY: live handles; `out` NULL is refused.
    let rc = unsafe { sa_capability_polytope(model, data, &req, POSTURE_A.as_ptr(), 7, ptr::null()) };
    assert_eq!(rc, SA_ERR_NULL);
    let mut v = vec![0.0; 600];
    let out = sa_polytope_out {
        dim: 6,
        vertex_capacity: 100,
        vertices: v.as_mut_ptr(),
        vertex_count: ptr::null_mut(),
        halfspace_capacity: 0,
        normals: ptr::null_mut(),
        offsets: ptr::null_mut(),
        halfspace_count: ptr::null_mut(),
        volume: ptr::null_mut(),
        center: ptr::null_mut(),
        empty: ptr::null_mut(),
    };
    // SAFETY: as above.
    let rc = unsafe { sa_capability_polytope(model, data, &req, POSTURE_A.as_ptr(), 7, &out) };
    assert_eq!(rc, SA_ERR_NULL);
    assert!(last_error().contains("vertices"), "{}", last_error());
    let bad = [f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let (rc, _) = call(model, data, &req, &bad, 6, 200);
    assert_eq!(rc, SA_ERR_NON_FINITE);
    free(model, data);
}
