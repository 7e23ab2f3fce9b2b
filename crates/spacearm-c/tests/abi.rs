//! Drives the C entry points from Rust: results equal the Rust API's, and null pointers, NaN,
//! wrong lengths, bad ids and bad payloads give their status codes and a message, never a panic.

mod common;

use std::ffi::CString;
use std::ptr;

use common::*;
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6};
use spacearm_c::*;
use spacearm_capability::free_flying::ime_at;
use spacearm_capability::{ImeVariant, ImeWorkspace, Task};
use spacearm_dynamics::{ModelData, Payload, crba, effective_payload, free_flying, q_star, q_star_into};
use spacearm_model::Base;
use spacearm_testutil::{SAT7_URDF, sat7};

const NAN: f64 = f64::NAN;

/// Asserts `rc == code` and that the last-error message contains `needle`.
fn expect(rc: i32, code: i32, needle: &str) {
    let msg = last_error();
    assert_eq!(rc, code, "status {rc}, expected {code}; message: {msg}");
    assert!(msg.contains(needle), "message {msg:?} should mention {needle:?}");
}

/// Asserts `|got - want| <= rtol * max |want|` entrywise.
fn assert_close(what: &str, got: &[f64], want: &[f64], rtol: f64) {
    assert_eq!(got.len(), want.len(), "{what}");
    let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!((g - w).abs() <= rtol * scale, "{what}[{i}]: {g} vs {w} (scale {scale})");
    }
}

#[test]
fn queries_and_fixed_base_dynamics_match_the_rust_api() {
    let (model, data) = load(0);
    let (mut nq, mut nv, mut floating, mut frames) = (0usize, 0usize, -1, 0usize);
    // SAFETY: live handle, valid out pointers (here and below: buffers of the documented sizes).
    unsafe {
        assert_eq!(sa_model_nq(model, &mut nq), SA_OK);
        assert_eq!(sa_model_nv(model, &mut nv), SA_OK);
        assert_eq!(sa_model_is_floating(model, &mut floating), SA_OK);
        assert_eq!(sa_model_frame_count(model, &mut frames), SA_OK);
    }
    assert_eq!((nq, nv, floating), (7, 7, 0));
    let rust = sat7(Base::Fixed);
    assert_eq!(frames, rust.frames().len());
    assert_eq!(hand(model), rust.frame_id("hand").unwrap().0);

    let q = POSTURE_A;
    let mut m = vec![0.0; 49];
    // SAFETY: as above.
    assert_eq!(unsafe { sa_crba(model, data, q.as_ptr(), 7, m.as_mut_ptr(), 49) }, SA_OK);
    let mut d = rust.data();
    assert_eq!(m.as_slice(), crba(&rust, &mut d, &q).unwrap().as_slice());

    // RNEA then ABA round trip: a -> tau -> a.
    let v = [0.1, -0.2, 0.3, 0.0, 0.5, -0.1, 0.2];
    let a = [1.0, 0.5, -0.3, 0.2, 0.0, 0.7, -1.0];
    let (mut tau, mut a2) = ([0.0; 7], [0.0; 7]);
    // SAFETY: as above.
    unsafe {
        assert_eq!(sa_rnea(model, data, q.as_ptr(), 7, v.as_ptr(), 7, a.as_ptr(), 7, tau.as_mut_ptr(), 7), SA_OK);
        assert_eq!(sa_aba(model, data, q.as_ptr(), 7, v.as_ptr(), 7, tau.as_ptr(), 7, a2.as_mut_ptr(), 7), SA_OK);
    }
    for k in 0..7 {
        assert!((a[k] - a2[k]).abs() < 1e-9, "{a:?} vs {a2:?}");
    }
    let (mut j, mut com, mut lim) = (vec![0.0; 42], [0.0; 3], [0.0; 7]);
    // SAFETY: as above.
    unsafe {
        assert_eq!(sa_frame_jacobian(model, data, q.as_ptr(), 7, hand(model), j.as_mut_ptr(), 42), SA_OK);
        assert_eq!(sa_center_of_mass(model, data, q.as_ptr(), 7, com.as_mut_ptr()), SA_OK);
        assert_eq!(sa_model_effort_limits(model, lim.as_mut_ptr(), 7), SA_OK);
    }
    assert!(j.iter().all(|x| x.is_finite()) && com.iter().all(|x| x.is_finite()));
    assert_eq!(lim, [100.0; 7]);
    free(model, data);
}

#[test]
fn free_flying_and_ime_match_the_rust_api() {
    let (model, data) = load(1);
    let q = POSTURE_A;
    let frame = hand(model);
    let (mut j, mut h, mut k, mut qs, mut w_hand) = (vec![0.0; 42], vec![0.0; 49], [0.0; 36], vec![0.0; 42], [0.0; 36]);
    let payload = cube_payload(100.0);
    let r = hand_rotation(model, data, &q);
    let (mut semi, mut axes, mut along) = ([0.0; 6], [0.0; 36], 0.0);
    let x = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    // SAFETY: as above.
    unsafe {
        assert_eq!(sa_free_flying(model, data, q.as_ptr(), 7, frame, j.as_mut_ptr(), 42, h.as_mut_ptr(), 49, k.as_mut_ptr()), SA_OK);
        assert_eq!(sa_free_flying(model, data, q.as_ptr(), 7, frame, ptr::null_mut(), 0, ptr::null_mut(), 0, ptr::null_mut()), SA_OK);
        assert_eq!(sa_payload_spatial_inertia(&payload, w_hand.as_mut_ptr()), SA_OK);
        assert_eq!(sa_q_star(model, data, q.as_ptr(), 7, frame, &payload, qs.as_mut_ptr(), 42), SA_OK, "{}", last_error());
        let rc = sa_free_flying_ime(
            model,
            data,
            q.as_ptr(),
            7,
            frame,
            &payload,
            ptr::null(),
            0,
            SA_IME_PAPER,
            semi.as_mut_ptr(),
            axes.as_mut_ptr(),
            x.as_ptr(),
            &mut along,
        );
        assert_eq!(rc, SA_OK, "{}", last_error());
    }
    let rust = sat7(Base::Floating);
    let mut d = rust.data();
    let p = Payload::new(payload.mass, payload.com.into(), nalgebra::Matrix3::from_column_slice(&payload.inertia)).unwrap();
    // sa_payload_spatial_inertia: W of the payload as given, hand axes about the hand origin.
    assert_eq!(Matrix6::from_column_slice(&w_hand), p.spatial_inertia());
    let w_world = p.spatial_inertia_world(&nalgebra::Matrix3::from_column_slice(&r));
    let ff = free_flying(&rust, &mut d, &q, rust.frame_id("hand").unwrap()).unwrap();
    assert_eq!(j.as_slice(), ff.j_star.as_slice());
    assert_eq!(h.as_slice(), ff.h_star.as_slice());
    assert_eq!(k.as_slice(), ff.k.as_slice());
    assert_close("Q*", &qs, q_star(ff, &w_world).unwrap().as_slice(), 1e-12);
    // The C IME on the hand-frame payload is Rust's on the same payload.
    let e = ime_at(&rust, &mut d, &q, &Task::new(rust.frame_id("hand").unwrap()), &p, ImeVariant::Paper).unwrap();
    assert_eq!(semi.as_slice(), e.semi_axes().as_slice());
    assert_eq!(axes.as_slice(), e.axes().as_slice());
    assert_eq!(along, e.length_along(&DVector::from_column_slice(&x)).unwrap());
    // The release study's torques (README, Fig. 13): the hand-frame cube pushed at 0.1 m/s^2
    // along world +x, F_h = W_world dV (Eq. 29): tau_2 = 24.333, tau_4 = -0.994 N m.
    let f_h = w_world * nalgebra::Vector6::new(0.1, 0.0, 0.0, 0.0, 0.0, 0.0);
    let tau = nalgebra::DMatrix::from_column_slice(7, 6, &qs) * DVector::from_column_slice(f_h.as_slice());
    assert!((tau[1] - 24.333).abs() < 1e-3 && (tau[3] + 0.994).abs() < 1e-3, "{tau}");
    assert!((tau.iter().map(|t| t.abs()).sum::<f64>() - 25.327).abs() < 1e-3);

    // Torque-optimal contains the paper's set; explicit limits equal the model's.
    let mut along2 = 0.0;
    // SAFETY: as above.
    unsafe {
        let lim = [100.0; 7];
        let rc = sa_free_flying_ime(
            model,
            data,
            q.as_ptr(),
            7,
            frame,
            &payload,
            lim.as_ptr(),
            7,
            SA_IME_TORQUE_OPTIMAL,
            ptr::null_mut(),
            ptr::null_mut(),
            x.as_ptr(),
            &mut along2,
        );
        assert_eq!(rc, SA_OK, "{}", last_error());
    }
    assert!(along2 >= along * (1.0 - 1e-12), "{along2} < {along}");
    free(model, data);
}

/// The release study's IME number (README, Fig. 12): the hand-frame 100 kg cube at posture A can
/// be pushed with at most 41.062 N along world +x.
#[test]
fn ime_of_the_hand_frame_cube_is_the_release_study() {
    let (model, data) = load(1);
    let (q, x, mut along) = (POSTURE_A, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.0);
    let payload = cube_payload(100.0);
    // SAFETY: live handles, buffers of the documented sizes.
    let rc = unsafe {
        sa_free_flying_ime(
            model,
            data,
            q.as_ptr(),
            7,
            hand(model),
            &payload,
            ptr::null(),
            0,
            SA_IME_PAPER,
            ptr::null_mut(),
            ptr::null_mut(),
            x.as_ptr(),
            &mut along,
        )
    };
    assert_eq!(rc, SA_OK, "{}", last_error());
    assert!((along - 41.062).abs() < 1e-3, "{along}");
    free(model, data);
}

/// The C IME of `payload` at `q` (paper variant, model limits): semi-axes.
fn c_semi_axes(model: *const sa_model, data: *mut sa_data, q: &[f64; 7], payload: &sa_payload) -> [f64; 6] {
    let mut semi = [0.0; 6];
    // SAFETY: live handles, buffers of the documented sizes.
    let rc = unsafe {
        sa_free_flying_ime(
            model,
            data,
            q.as_ptr(),
            7,
            hand(model),
            payload,
            ptr::null(),
            0,
            SA_IME_PAPER,
            semi.as_mut_ptr(),
            ptr::null_mut(),
            ptr::null(),
            ptr::null_mut(),
        )
    };
    assert_eq!(rc, SA_OK, "{}", last_error());
    semi
}

/// The C calls that take a payload and a posture read it in the hand frame and rotate it with
/// the hand at that posture themselves.
#[test]
fn hand_frame_payload_is_rotated_at_each_posture() {
    let (model, data) = load(1);
    let rust = sat7(Base::Floating);
    let frame = rust.frame_id("hand").unwrap();
    let mut d = rust.data();
    let mut ws = ImeWorkspace::new(&rust, &Task::new(frame)).unwrap();
    let payload = lopsided_payload();
    let p = Payload::new(payload.mass, payload.com.into(), Matrix3::from_column_slice(&payload.inertia)).unwrap();
    let [ra, rb] = HAND_FRAME_POSTURES.map(|q| Matrix3::from_column_slice(&hand_rotation(model, data, &q)));
    assert!((ra - rb).abs().max() > 0.5, "the postures must turn the hand differently: {ra} {rb}");
    for q in HAND_FRAME_POSTURES {
        let r = Matrix3::from_column_slice(&hand_rotation(model, data, &q));
        // sa_q_star(payload) is Q* of the W built by hand at this posture.
        let mut qs = vec![0.0; 42];
        // SAFETY: live handles, buffers of the documented sizes.
        assert_eq!(unsafe { sa_q_star(model, data, q.as_ptr(), 7, frame.0, &payload, qs.as_mut_ptr(), 42) }, SA_OK, "{}", last_error());
        let ff = free_flying(&rust, &mut d, &q, frame).unwrap();
        let mut want = DMatrix::zeros(7, 6);
        q_star_into(ff, &world_w(&payload, &r), &mut want).unwrap();
        assert_close("Q*", &qs, want.as_slice(), 1e-10);
        // ... and not Q* of the payload read in world axes (what the check above would miss).
        let unrotated = q_star(ff, &world_w(&payload, &Matrix3::identity())).unwrap();
        assert!((DMatrix::from_column_slice(7, 6, &qs) - unrotated).abs().max() > 1e-3 * want.abs().max());

        // sa_free_flying_ime's semi-axes are Rust's ImeWorkspace::ime on the same hand-frame payload.
        let semi = c_semi_axes(model, data, &q, &payload);
        let e = ws.ime(&rust, &mut d, &q, &p, ImeVariant::Paper).unwrap();
        assert_eq!(semi.as_slice(), e.semi_axes().as_slice());
    }
    free(model, data);
}

/// The IME of the hand-frame payload is the IME of the W built by hand at each posture (Rust's
/// kernel on M_p = W S of that W, docs/theory.md §4.5): fails if the payload is read in world
/// axes.
#[test]
fn hand_frame_payload_ime_is_the_ime_of_the_rotated_w() {
    let (model, data) = load(1);
    let rust = sat7(Base::Floating);
    let frame = rust.frame_id("hand").unwrap();
    let mut d = rust.data();
    let mut ws = ImeWorkspace::new(&rust, &Task::new(frame)).unwrap();
    let payload = lopsided_payload();
    for q in HAND_FRAME_POSTURES {
        let r = Matrix3::from_column_slice(&hand_rotation(model, data, &q));
        let semi = c_semi_axes(model, data, &q, &payload);
        let ff = free_flying(&rust, &mut d, &q, frame).unwrap();
        let mp = effective_payload(ff, &world_w(&payload, &r)).unwrap();
        let e = ws.solve(ff, Some(&mp), ImeVariant::Paper).unwrap();
        assert_close("IME semi-axes", &semi, e.semi_axes().as_slice(), 1e-9);
    }
    free(model, data);
}

#[test]
fn loading_errors() {
    let mut model: *mut sa_model = ptr::NonNull::dangling().as_ptr();
    let path = CString::new(SAT7_URDF).unwrap();
    let missing = CString::new("/nonexistent/robot.urdf").unwrap();
    let junk = CString::new("<robot name='x'><link name=").unwrap();
    // SAFETY: every pointer NULL or valid.
    unsafe {
        expect(sa_model_from_urdf_file(ptr::null(), 1, &mut model), SA_ERR_NULL, "path");
        assert!(model.is_null(), "*out is set to NULL on failure");
        expect(sa_model_from_urdf_file(path.as_ptr(), 1, ptr::null_mut()), SA_ERR_NULL, "out");
        expect(sa_model_from_urdf_file(path.as_ptr(), 2, &mut model), SA_ERR_ARGUMENT, "floating");
        expect(sa_model_from_urdf_file(missing.as_ptr(), 1, &mut model), SA_ERR_MODEL, "nonexistent");
        expect(sa_model_from_urdf_string(junk.as_ptr(), 0, &mut model), SA_ERR_MODEL, "URDF");
        expect(sa_model_from_urdf_string(c"\xff\xfe".as_ptr(), 0, &mut model), SA_ERR_ARGUMENT, "UTF-8");
        expect(sa_model_from_urdf_string(ptr::null(), 0, &mut model), SA_ERR_NULL, "xml");
        let mut data = ptr::NonNull::dangling().as_ptr();
        expect(sa_data_new(ptr::null(), &mut data), SA_ERR_NULL, "model");
        assert!(data.is_null());
        let mut n = 0usize;
        expect(sa_model_nq(ptr::null(), &mut n), SA_ERR_NULL, "model");
        expect(sa_model_nv(ptr::null(), &mut n), SA_ERR_NULL, "model");
        // NULL handles are ignored by the free functions.
        sa_model_free(ptr::null_mut());
        sa_data_free(ptr::null_mut());
    }
    // A URDF string loads like the file.
    let xml = CString::new(std::fs::read_to_string(SAT7_URDF).unwrap()).unwrap();
    // SAFETY: valid string and out pointer.
    unsafe {
        assert_eq!(sa_model_from_urdf_string(xml.as_ptr(), 1, &mut model), SA_OK);
        let mut nv = 0usize;
        assert_eq!(sa_model_nv(model, &mut nv), SA_OK);
        assert_eq!(nv, 13);
        let mut id = 0usize;
        let bad = CString::new("no_such_frame").unwrap();
        expect(sa_model_frame_id(model, bad.as_ptr(), &mut id), SA_ERR_MODEL, "no_such_frame");
        expect(sa_model_frame_id(model, ptr::null(), &mut id), SA_ERR_NULL, "name");
        expect(sa_model_frame_id(model, bad.as_ptr(), ptr::null_mut()), SA_ERR_NULL, "out");
        expect(sa_model_effort_limits(model, [0.0; 3].as_mut_ptr(), 3), SA_ERR_ARGUMENT, "length 3, expected 7");
        sa_model_free(model);
    }
}

#[test]
fn dynamics_errors() {
    let (model, data) = load(0);
    let (fmodel, fdata) = load(1);
    let q = POSTURE_A;
    let mut nan_q = q;
    nan_q[3] = NAN;
    let mut m = vec![0.0; 49];
    let v = [0.0; 7];
    let mut out = [0.0; 7];
    // SAFETY: every pointer NULL or of its stated length.
    unsafe {
        expect(sa_crba(ptr::null(), data, q.as_ptr(), 7, m.as_mut_ptr(), 49), SA_ERR_NULL, "model");
        expect(sa_crba(model, ptr::null_mut(), q.as_ptr(), 7, m.as_mut_ptr(), 49), SA_ERR_NULL, "data");
        expect(sa_crba(model, data, ptr::null(), 7, m.as_mut_ptr(), 49), SA_ERR_NULL, "q");
        expect(sa_crba(model, data, q.as_ptr(), 7, ptr::null_mut(), 49), SA_ERR_NULL, "m_out");
        expect(sa_crba(model, data, q.as_ptr(), 6, m.as_mut_ptr(), 49), SA_ERR_ARGUMENT, "q has length 6, expected 7");
        expect(sa_crba(model, data, q.as_ptr(), 7, m.as_mut_ptr(), 48), SA_ERR_ARGUMENT, "m_out has length 48, expected 49");
        expect(sa_crba(model, data, nan_q.as_ptr(), 7, m.as_mut_ptr(), 49), SA_ERR_NON_FINITE, "q[3]");
        // A data made for the floating model (nv 13) with the fixed one (nv 7).
        expect(sa_crba(model, fdata, q.as_ptr(), 7, m.as_mut_ptr(), 49), SA_ERR_ARGUMENT, "another model");
        let mut nan_v = v;
        nan_v[0] = f64::INFINITY;
        expect(sa_rnea(model, data, q.as_ptr(), 7, nan_v.as_ptr(), 7, v.as_ptr(), 7, out.as_mut_ptr(), 7), SA_ERR_NON_FINITE, "v[0]");
        expect(sa_rnea(model, data, q.as_ptr(), 7, v.as_ptr(), 7, ptr::null(), 7, out.as_mut_ptr(), 7), SA_ERR_NULL, "a");
        expect(sa_aba(model, data, q.as_ptr(), 7, v.as_ptr(), 7, v.as_ptr(), 13, out.as_mut_ptr(), 7), SA_ERR_ARGUMENT, "tau has length 13");
        // Finite inputs whose result overflows: a numerical failure (DynamicsError::NonFiniteResult).
        let huge = [1e200; 7];
        expect(sa_rnea(model, data, q.as_ptr(), 7, huge.as_ptr(), 7, v.as_ptr(), 7, out.as_mut_ptr(), 7), SA_ERR_SINGULAR, "too large");
        let mut j = vec![0.0; 42];
        expect(sa_frame_jacobian(model, data, q.as_ptr(), 7, 999, j.as_mut_ptr(), 42), SA_ERR_ARGUMENT, "frame id 999");
        expect(sa_frame_jacobian(model, data, q.as_ptr(), 7, hand(model), j.as_mut_ptr(), 41), SA_ERR_ARGUMENT, "j_out");
        expect(sa_center_of_mass(model, data, q.as_ptr(), 7, ptr::null_mut()), SA_ERR_NULL, "com_out");
        let (mut p, mut r) = ([0.0; 3], [0.0; 9]);
        expect(sa_frame_placement(model, data, q.as_ptr(), 7, 999, p.as_mut_ptr(), r.as_mut_ptr()), SA_ERR_ARGUMENT, "frame id");
        expect(sa_frame_placement(model, data, q.as_ptr(), 7, 0, p.as_mut_ptr(), ptr::null_mut()), SA_ERR_NULL, "rotation_out");
        // Base pose.
        expect(sa_data_set_base_pose(fdata, [0.0; 3].as_ptr(), [0.0, 0.0, 0.0, 2.0].as_ptr()), SA_ERR_ARGUMENT, "norm");
        expect(sa_data_set_base_pose(fdata, [NAN, 0.0, 0.0].as_ptr(), [0.0, 0.0, 0.0, 1.0].as_ptr()), SA_ERR_NON_FINITE, "position[0]");
        expect(sa_data_set_base_pose(fdata, ptr::null(), [0.0, 0.0, 0.0, 1.0].as_ptr()), SA_ERR_NULL, "position");
        expect(sa_data_set_base_pose(ptr::null_mut(), [0.0; 3].as_ptr(), [0.0, 0.0, 0.0, 1.0].as_ptr()), SA_ERR_NULL, "data");
        let s = std::f64::consts::FRAC_1_SQRT_2;
        assert_eq!(sa_data_set_base_pose(fdata, [1.0, 2.0, 3.0].as_ptr(), [0.0, 0.0, s, s].as_ptr()), SA_OK);
    }
    // A failure leaves the message; a success does not clear it.
    let before = last_error();
    // SAFETY: as above.
    assert_eq!(unsafe { sa_crba(model, data, q.as_ptr(), 7, m.as_mut_ptr(), 49) }, SA_OK);
    assert_eq!(last_error(), before);
    free(model, data);
    free(fmodel, fdata);
}

#[test]
fn free_flying_errors() {
    let (model, data) = load(0);
    let (fm, fd) = load(1);
    let q = POSTURE_A;
    let frame = hand(fm);
    let (mut j, mut qs) = (vec![0.0; 42], vec![0.0; 42]);
    let payload = cube_payload(100.0);
    let mut w = [0.0; 36];
    // SAFETY: every pointer NULL or of its stated length.
    unsafe {
        assert_eq!(sa_payload_spatial_inertia(&payload, w.as_mut_ptr()), SA_OK);
        expect(sa_free_flying(model, data, q.as_ptr(), 7, frame, j.as_mut_ptr(), 42, ptr::null_mut(), 0, ptr::null_mut()), SA_ERR_ARGUMENT, "floating base");
        expect(sa_free_flying(fm, fd, q.as_ptr(), 7, frame, j.as_mut_ptr(), 36, ptr::null_mut(), 0, ptr::null_mut()), SA_ERR_ARGUMENT, "j_star_out");
        expect(sa_q_star(model, data, q.as_ptr(), 7, frame, &payload, qs.as_mut_ptr(), 42), SA_ERR_ARGUMENT, "floating base");
        expect(sa_q_star(fm, fd, q.as_ptr(), 7, frame, ptr::null(), qs.as_mut_ptr(), 42), SA_ERR_NULL, "payload");
        let mut bad = payload;
        bad.inertia[7] = NAN;
        expect(sa_q_star(fm, fd, q.as_ptr(), 7, frame, &bad, qs.as_mut_ptr(), 42), SA_ERR_NON_FINITE, "payload.inertia[7]");
        bad = payload;
        bad.inertia[1] += 1.0; // no longer symmetric
        expect(sa_q_star(fm, fd, q.as_ptr(), 7, frame, &bad, qs.as_mut_ptr(), 42), SA_ERR_ARGUMENT, "symmetric");
        bad = payload;
        bad.mass = 0.0;
        expect(sa_q_star(fm, fd, q.as_ptr(), 7, frame, &bad, qs.as_mut_ptr(), 42), SA_ERR_ARGUMENT, "mass");
        expect(sa_q_star(fm, fd, q.as_ptr(), 7, frame, &payload, qs.as_mut_ptr(), 43), SA_ERR_ARGUMENT, "q_star_out");
        // The straight arm (q = 0) is singular: J* loses rank.
        let zero = [0.0; 7];
        expect(sa_q_star(fm, fd, zero.as_ptr(), 7, frame, &payload, qs.as_mut_ptr(), 42), SA_ERR_SINGULAR, "");

        // Payloads.
        let mut p = payload;
        p.mass = -1.0;
        expect(sa_payload_spatial_inertia(&p, w.as_mut_ptr()), SA_ERR_ARGUMENT, "mass");
        p = payload;
        p.com[2] = NAN;
        expect(sa_payload_spatial_inertia(&p, w.as_mut_ptr()), SA_ERR_NON_FINITE, "payload.com[2]");
        p = payload;
        p.inertia[0] = 100.0; // triangle inequality
        expect(sa_payload_spatial_inertia(&p, w.as_mut_ptr()), SA_ERR_ARGUMENT, "triangle");
        expect(sa_payload_spatial_inertia(ptr::null(), w.as_mut_ptr()), SA_ERR_NULL, "payload");
        expect(sa_payload_spatial_inertia(&payload, ptr::null_mut()), SA_ERR_NULL, "w_out");

        // The IME.
        let x = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let (mut semi, mut len) = ([0.0; 6], 0.0);
        let ime = |p: *const sa_payload, lim: *const f64, lim_len: usize, variant: i32, dir: *const f64, len: *mut f64, semi: *mut f64| {
            sa_free_flying_ime(fm, fd, q.as_ptr(), 7, frame, p, lim, lim_len, variant, semi, ptr::null_mut(), dir, len)
        };
        expect(ime(ptr::null(), ptr::null(), 0, SA_IME_PAPER, x.as_ptr(), &mut len, semi.as_mut_ptr()), SA_ERR_NULL, "payload");
        p = payload;
        p.mass = 0.0;
        expect(ime(&p, ptr::null(), 0, SA_IME_PAPER, x.as_ptr(), &mut len, semi.as_mut_ptr()), SA_ERR_ARGUMENT, "mass");
        expect(ime(&payload, ptr::null(), 0, 7, x.as_ptr(), &mut len, semi.as_mut_ptr()), SA_ERR_ARGUMENT, "variant");
        // A point mass has no rotational inertia: W S is singular on six task axes.
        let point = sa_payload { mass: 5.0, com: [0.0; 3], inertia: [0.0; 9] };
        expect(ime(&point, ptr::null(), 0, SA_IME_PAPER, x.as_ptr(), &mut len, semi.as_mut_ptr()), SA_ERR_SINGULAR, "not positive definite");
        expect(ime(&payload, ptr::null(), 0, SA_IME_PAPER, x.as_ptr(), ptr::null_mut(), semi.as_mut_ptr()), SA_ERR_NULL, "length_out");
        expect(ime(&payload, ptr::null(), 0, SA_IME_PAPER, [0.0; 6].as_ptr(), &mut len, semi.as_mut_ptr()), SA_ERR_ARGUMENT, "zero vector");
        expect(ime(&payload, ptr::null(), 0, SA_IME_PAPER, [NAN; 6].as_ptr(), &mut len, semi.as_mut_ptr()), SA_ERR_NON_FINITE, "direction[0]");
        let lim = [100.0, 100.0, 0.0, 100.0, 100.0, 100.0, 100.0];
        expect(
            ime(&payload, lim.as_ptr(), 7, SA_IME_PAPER, x.as_ptr(), &mut len, semi.as_mut_ptr()),
            SA_ERR_ARGUMENT,
            "torque_limits[2] (joint 'joint3') is 0",
        );
        expect(ime(&payload, lim.as_ptr(), 6, SA_IME_PAPER, x.as_ptr(), &mut len, semi.as_mut_ptr()), SA_ERR_ARGUMENT, "torque_limits has length 6");
        expect(
            sa_free_flying_ime(
                model,
                data,
                q.as_ptr(),
                7,
                frame,
                &payload,
                ptr::null(),
                0,
                SA_IME_PAPER,
                semi.as_mut_ptr(),
                ptr::null_mut(),
                ptr::null(),
                ptr::null_mut(),
            ),
            SA_ERR_ARGUMENT,
            "floating base",
        );
    }
    free(model, data);
    free(fm, fd);
}

/// A data object is tied to the model it was made for, not to its sizes: sat7's data with a
/// model of the same sizes but 40 kg links is refused (it used to return sat7's M[6][6] and IME),
/// with the same model it works, and `sa_model_set_gravity` keeps the pairing.
#[test]
fn data_of_a_same_size_model_is_refused() {
    let (model, data) = load(1);
    let heavy_xml = std::fs::read_to_string(SAT7_URDF).unwrap().replace("<mass value=\"10.0\"", "<mass value=\"40.0\"");
    let xml = CString::new(heavy_xml).unwrap();
    let mut heavy = ptr::null_mut();
    let q = POSTURE_A;
    let mut m = vec![0.0; 169];
    // SAFETY: live handles, buffers of the stated lengths.
    unsafe {
        assert_eq!(sa_model_from_urdf_string(xml.as_ptr(), 1, &mut heavy), SA_OK, "{}", last_error());
        let mut heavy_data = ptr::null_mut();
        assert_eq!(sa_data_new(heavy, &mut heavy_data), SA_OK);
        expect(sa_crba(heavy, data, q.as_ptr(), 7, m.as_mut_ptr(), 169), SA_ERR_ARGUMENT, "was made for another model");
        let mut light_m = vec![0.0; 169];
        assert_eq!(sa_crba(model, data, q.as_ptr(), 7, light_m.as_mut_ptr(), 169), SA_OK);
        assert_eq!(sa_crba(heavy, heavy_data, q.as_ptr(), 7, m.as_mut_ptr(), 169), SA_OK);
        assert!(m[6 * 13 + 6] > 3.0 * light_m[6 * 13 + 6], "the heavy arm's M[6][6] {} vs {}", m[6 * 13 + 6], light_m[6 * 13 + 6]);
        let payload = cube_payload(100.0);
        let mut semi = [0.0; 6];
        let code = sa_free_flying_ime(
            heavy,
            data,
            q.as_ptr(),
            7,
            hand(heavy),
            &payload,
            ptr::null(),
            0,
            SA_IME_PAPER,
            semi.as_mut_ptr(),
            ptr::null_mut(),
            ptr::null(),
            ptr::null_mut(),
        );
        expect(code, SA_ERR_ARGUMENT, "was made for another model");
        // Gravity: set on the model, the data stays paired; a NaN is refused as non-finite.
        let g = [0.0, 0.0, -1.62];
        assert_eq!(sa_model_set_gravity(heavy, g.as_ptr()), SA_OK);
        assert_eq!(sa_crba(heavy, heavy_data, q.as_ptr(), 7, m.as_mut_ptr(), 169), SA_OK);
        let bad = [0.0, f64::NAN, 0.0];
        expect(sa_model_set_gravity(heavy, bad.as_ptr()), SA_ERR_NON_FINITE, "gravity");
        expect(sa_model_set_gravity(heavy, ptr::null()), SA_ERR_NULL, "gravity");
        sa_data_free(heavy_data);
        sa_model_free(heavy);
    }
    free(model, data);
}
