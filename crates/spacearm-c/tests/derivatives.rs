//! `sa_free_flying_derivatives` against the Rust API (bit for bit), against central differences
//! of `sa_free_flying` and `sa_payload_spatial_inertia`-based W·S, its errors, and no allocation
//! after the first call.

mod common;

use std::ptr;

use common::*;
use nalgebra::{Matrix3, Matrix6, Vector3};
use spacearm_c::*;
use spacearm_dynamics::{ModelData, Payload, effective_payload_of, free_flying, free_flying_derivatives};
use spacearm_model::{Base, Model};
use spacearm_testutil::{CountingAllocator, count};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

const N: usize = 7;
const Q: [f64; 7] = [0.4, -1.9, 0.6, 2.0, -0.5, 0.7, 0.3];

struct Out {
    dj: Vec<f64>,
    dh: Vec<f64>,
    dk: Vec<f64>,
    dws: Vec<f64>,
}

fn call(model: *const sa_model, data: *mut sa_data, q: &[f64; 7], payload: &sa_payload, out: &mut Out) -> i32 {
    call_at(model, data, hand(model), q, payload, out)
}

fn call_at(model: *const sa_model, data: *mut sa_data, frame: usize, q: &[f64; 7], payload: &sa_payload, out: &mut Out) -> i32 {
    // SAFETY: live handles, buffers of the documented sizes.
    unsafe {
        sa_free_flying_derivatives(
            model,
            data,
            q.as_ptr(),
            N,
            frame,
            payload,
            out.dj.as_mut_ptr(),
            out.dj.len(),
            out.dh.as_mut_ptr(),
            out.dh.len(),
            out.dk.as_mut_ptr(),
            out.dk.len(),
            out.dws.as_mut_ptr(),
            out.dws.len(),
        )
    }
}

fn new_out() -> Out {
    Out { dj: vec![0.0; 6 * N * N], dh: vec![0.0; N * N * N], dk: vec![0.0; 36 * N], dws: vec![0.0; 36 * N] }
}

fn rust_payload(p: &sa_payload) -> Payload {
    Payload::new(p.mass, Vector3::from(p.com), Matrix3::from_column_slice(&p.inertia)).unwrap()
}

#[test]
#[allow(clippy::needless_range_loop)]
fn equals_the_rust_api_bit_for_bit() {
    let (model, data) = load(1);
    let payload = lopsided_payload();
    let mut out = new_out();
    assert_eq!(call(model, data, &Q, &payload, &mut out), SA_OK, "{}", last_error());

    let rust = Model::from_urdf_file(SAT7, Base::Floating).unwrap();
    let mut rd = rust.data();
    let frame = rust.frame_id("hand").unwrap();
    let d = free_flying_derivatives(&rust, &mut rd, &Q, frame).unwrap();
    let mut dws = vec![Matrix6::zeros(); N];
    d.effective_payload_derivatives_into(&rust_payload(&payload), &mut dws).unwrap();
    for k in 0..N {
        assert_eq!(&out.dj[6 * N * k..6 * N * (k + 1)], d.dj_star()[k].as_slice(), "∂J*/∂q{k}");
        assert_eq!(&out.dh[N * N * k..N * N * (k + 1)], d.dh_star()[k].as_slice(), "∂H*/∂q{k}");
        assert_eq!(&out.dk[36 * k..36 * (k + 1)], d.dk()[k].as_slice(), "∂K/∂q{k}");
        assert_eq!(&out.dws[36 * k..36 * (k + 1)], dws[k].as_slice(), "∂(W·S)/∂q{k}");
    }
    free(model, data);
}

#[test]
fn matches_central_differences_of_the_c_terms() {
    let (model, data) = load(1);
    let frame = hand(model);
    let payload = cube_payload(100.0);
    let mut out = new_out();
    assert_eq!(call(model, data, &Q, &payload, &mut out), SA_OK, "{}", last_error());
    let rust = Model::from_urdf_file(SAT7, Base::Floating).unwrap();
    let mut rd = rust.data();
    let w_hand = rust_payload(&payload);
    // J*, H* through C; W·S through the Rust API at the C hand rotation.
    let mut terms = |q: &[f64; 7]| {
        let (mut j, mut h) = (vec![0.0; 6 * N], vec![0.0; N * N]);
        // SAFETY: live handles, buffers of the documented sizes.
        assert_eq!(unsafe { sa_free_flying(model, data, q.as_ptr(), N, frame, j.as_mut_ptr(), 6 * N, h.as_mut_ptr(), N * N, ptr::null_mut()) }, SA_OK);
        let ff = free_flying(&rust, &mut rd, q, rust.frame_id("hand").unwrap()).unwrap();
        let ws = effective_payload_of(ff, &w_hand).unwrap();
        (j, h, ws)
    };
    let step = 1e-6;
    let mut worst = 0.0f64;
    for k in 0..N {
        let (mut qp, mut qm) = (Q, Q);
        qp[k] += step;
        qm[k] -= step;
        let ((jp, hp, wp), (jm, hm, wm)) = (terms(&qp), terms(&qm));
        let rel = |got: &[f64], plus: &[f64], minus: &[f64]| {
            let fd: Vec<f64> = plus.iter().zip(minus).map(|(a, b)| (a - b) / (2.0 * step)).collect();
            let scale = fd.iter().fold(1.0f64, |m, x| m.max(x.abs()));
            got.iter().zip(&fd).fold(0.0f64, |m, (g, f)| m.max((g - f).abs())) / scale
        };
        let e = [
            rel(&out.dj[6 * N * k..6 * N * (k + 1)], &jp, &jm),
            rel(&out.dh[N * N * k..N * N * (k + 1)], &hp, &hm),
            rel(&out.dws[36 * k..36 * (k + 1)], wp.as_slice(), wm.as_slice()),
        ];
        for (what, e) in ["∂J*", "∂H*", "∂(W·S)"].iter().zip(e) {
            assert!(e < 1e-7, "{what}/∂q{k}: {e:e} relative to central differences");
            worst = worst.max(e);
        }
    }
    assert!(worst > 0.0);
    free(model, data);
}

#[test]
fn bad_calls_name_the_argument_and_the_second_call_allocates_nothing() {
    let payload = cube_payload(10.0);
    let (fixed, fixed_data) = load(0);
    let mut out = new_out();
    assert_eq!(call(fixed, fixed_data, &Q, &payload, &mut out), SA_ERR_ARGUMENT);
    assert!(last_error().contains("floating"), "{}", last_error());
    free(fixed, fixed_data);

    let (model, data) = load(1);
    let frame = hand(model);
    let mut short = new_out();
    short.dk.pop();
    assert_eq!(call(model, data, &Q, &payload, &mut short), SA_ERR_ARGUMENT);
    assert!(last_error().contains("dk_out"), "{}", last_error());
    // ∂(W·S) without a payload.
    // SAFETY: live handles; the outputs are NULL or of their stated lengths.
    let rc = unsafe {
        sa_free_flying_derivatives(
            model,
            data,
            Q.as_ptr(),
            N,
            frame,
            ptr::null(),
            ptr::null_mut(),
            0,
            ptr::null_mut(),
            0,
            ptr::null_mut(),
            0,
            out.dws.as_mut_ptr(),
            out.dws.len(),
        )
    };
    assert_eq!(rc, SA_ERR_NULL, "{}", last_error());
    let nan_q = [f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(call(model, data, &nan_q, &payload, &mut out), SA_ERR_NON_FINITE);

    assert_eq!(call(model, data, &Q, &payload, &mut out), SA_OK, "{}", last_error());
    let first = out.dh.clone();
    let n = count(|| assert_eq!(call_at(model, data, frame, &POSTURE_A, &payload, &mut out), SA_OK));
    assert_eq!(n, 0, "{n} allocations in a repeated sa_free_flying_derivatives");
    assert_ne!(first, out.dh, "another posture, other derivatives");
    // Only ∂H*: the rest NULL.
    // SAFETY: live handles; the outputs are NULL or of their stated lengths.
    let rc = unsafe {
        sa_free_flying_derivatives(
            model,
            data,
            Q.as_ptr(),
            N,
            frame,
            ptr::null(),
            ptr::null_mut(),
            0,
            out.dh.as_mut_ptr(),
            out.dh.len(),
            ptr::null_mut(),
            0,
            ptr::null_mut(),
            0,
        )
    };
    assert_eq!(rc, SA_OK, "{}", last_error());
    assert_eq!(first, out.dh);
    free(model, data);
}
