//! `sa_capability` and `sa_capability_batch` against the Rust front door
//! (`CapabilityWorkspace`): every set, both variants and several task-axis masks, on fixed
//! (sat7 with `floating = 0`, the jumping leg) and floating (sat7, also with a turned base)
//! bases, compared bit for bit; batches against loops of single calls, with singular postures
//! in both `on_error` modes; the hand-frame payload; and the refusals of bad requests.

mod common;

use std::ptr;

use common::*;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use spacearm_c::*;
use spacearm_capability::fixed_base::ime_terms;
use spacearm_capability::{CapabilityRequest, CapabilitySet, CapabilityWorkspace, ImeVariant, PayloadInertia, Task, TaskAxes, TaskAxis, TorqueLimits, ime};
use spacearm_dynamics::{Data, ModelData, Payload, effective_payload, free_flying};
use spacearm_model::{Base, ErrorKind, Model};

/// The status the C layer documents for a Rust error kind.
fn status(kind: ErrorKind) -> i32 {
    match kind {
        ErrorKind::InvalidInput => SA_ERR_ARGUMENT,
        ErrorKind::NonFinite => SA_ERR_NON_FINITE,
        ErrorKind::Model => SA_ERR_MODEL,
        ErrorKind::Singular => SA_ERR_SINGULAR,
        ErrorKind::Solver => SA_ERR_SOLVER,
        ErrorKind::OutOfMemory => SA_ERR_OUT_OF_MEMORY,
    }
}

/// Asserts `rc == code` and that the last-error message contains `needle`.
fn expect(rc: i32, code: i32, needle: &str) {
    let msg = last_error();
    assert_eq!(rc, code, "status {rc}, expected {code}; message: {msg}");
    assert!(msg.contains(needle), "message {msg:?} should mention {needle:?}");
}

/// One request, as plain values: turned into an `sa_request` (pointing into it) and into the
/// Rust `CapabilityRequest` of the same inputs.
#[derive(Debug, Clone)]
struct Case {
    set: i32,
    frame: usize,
    axes: u32,
    payload: Option<sa_payload>,
    limits: Option<Vec<f64>>,
    variant: i32,
    qd: Option<Vec<f64>>,
}

impl Case {
    fn new(set: i32, frame: usize, axes: u32, payload: Option<sa_payload>) -> Self {
        Case { set, frame, axes, payload, limits: None, variant: SA_IME_PAPER, qd: None }
    }

    fn m(&self) -> usize {
        self.axes.count_ones() as usize
    }

    fn c(&self) -> sa_request {
        let (torque_limits, torque_limits_len) = self.limits.as_ref().map_or((ptr::null(), 0), |l| (l.as_ptr(), l.len()));
        let (qd, qd_len) = self.qd.as_ref().map_or((ptr::null(), 0), |v| (v.as_ptr(), v.len()));
        sa_request {
            set: self.set,
            frame: self.frame,
            axes: self.axes,
            payload: self.payload.as_ref().map_or(ptr::null(), |p| p as *const sa_payload),
            torque_limits,
            torque_limits_len,
            variant: self.variant,
            qd,
            qd_len,
        }
    }

    fn rust(&self) -> CapabilityRequest {
        let chosen: Vec<TaskAxis> = TaskAxis::ALL.into_iter().filter(|a| self.axes & (1 << a.index()) != 0).collect();
        let limits = self.limits.clone().map_or(TorqueLimits::FromModel, TorqueLimits::Given);
        let task = Task::new(spacearm_model::FrameId(self.frame)).axes(TaskAxes::new(&chosen).unwrap()).torque_limits(limits);
        let set = match self.set {
            SA_SET_IME => {
                let p = self.payload.unwrap();
                CapabilitySet::Ime(Payload::new(p.mass, p.com.into(), Matrix3::from_column_slice(&p.inertia)).unwrap())
            }
            SA_SET_DME => CapabilitySet::Dme,
            _ => CapabilitySet::Mfe,
        };
        let variant = if self.variant == SA_IME_PAPER { ImeVariant::Paper } else { ImeVariant::TorqueOptimal };
        let r = CapabilityRequest::new(set, task).variant(variant);
        match &self.qd {
            Some(qd) => r.qd(qd.clone()),
            None => r,
        }
    }
}

/// Every output of one evaluation.
#[derive(Debug, Clone)]
struct Ell {
    semi: Vec<f64>,
    axes: Vec<f64>,
    center: Vec<f64>,
    index: f64,
    residual: f64,
    empty: bool,
    length: f64,
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// Bit-for-bit equality of two results (NaN-proof), with both in the message.
fn assert_same(what: &str, a: &Ell, b: &Ell) {
    let same = bits(&a.semi) == bits(&b.semi)
        && bits(&a.axes) == bits(&b.axes)
        && bits(&a.center) == bits(&b.center)
        && a.index.to_bits() == b.index.to_bits()
        && a.residual.to_bits() == b.residual.to_bits()
        && a.empty == b.empty
        && a.length.to_bits() == b.length.to_bits();
    assert!(same, "{what}:\n  {a:?}\nvs\n  {b:?}");
}

/// A direction with every task axis in it (M entries).
fn direction(m: usize) -> Vec<f64> {
    (0..m).map(|i| 1.0 + 0.5 * i as f64).collect()
}

/// `sa_capability` of `case` at `q`: every output, or the status.
fn c_eval(model: *const sa_model, data: *mut sa_data, case: &Case, q: &[f64], dir: &[f64]) -> Result<Ell, i32> {
    let m = case.m();
    let (mut semi, mut axes, mut center) = (vec![-1.0; m], vec![-1.0; m * m], vec![-1.0; m]);
    let (mut index, mut residual, mut empty, mut length) = (-1.0, -1.0, -1, -1.0);
    let out = sa_ellipsoid_out {
        dim: m,
        semi_axes: semi.as_mut_ptr(),
        axes: axes.as_mut_ptr(),
        center: center.as_mut_ptr(),
        index: &mut index,
        residual_sq: &mut residual,
        empty: &mut empty,
        direction: dir.as_ptr(),
        length: &mut length,
    };
    let request = case.c();
    // SAFETY: live handles; every buffer of the documented size for M.
    let rc = unsafe { sa_capability(model, data, &request, q.as_ptr(), q.len(), &out) };
    if rc != SA_OK {
        return Err(rc);
    }
    assert!(empty == 0 || empty == 1, "empty_out {empty}");
    Ok(Ell { semi, axes, center, index, residual, empty: empty == 1, length })
}

/// The Rust front door on the same inputs: a fresh workspace for the case.
fn rust_eval(model: &Model, data: &mut Data, case: &Case, q: &[f64], dir: &[f64]) -> Result<Ell, ErrorKind> {
    let mut ws = CapabilityWorkspace::new(model, &case.rust()).map_err(|e| e.kind())?;
    let e = ws.evaluate(model, data, q).map_err(|e| e.kind())?;
    Ok(Ell {
        semi: e.semi_axes().as_slice().to_vec(),
        axes: e.axes().as_slice().to_vec(),
        center: e.center().as_slice().to_vec(),
        index: e.index().unwrap_or(f64::NAN),
        residual: e.residual_sq(),
        empty: e.is_empty(),
        length: e.length_along(&DVector::from_column_slice(dir)).map_err(|e| e.kind())?,
    })
}

/// An arm to compare on.
struct Arm {
    name: &'static str,
    path: &'static str,
    floating: bool,
    frame: &'static str,
    postures: Vec<Vec<f64>>,
    masks: Vec<u32>,
    payload: sa_payload,
    limits: Vec<f64>,
    qd: Vec<f64>,
    base_pose: Option<([f64; 3], [f64; 4])>,
}

fn arms() -> Vec<Arm> {
    let sat7_masks = vec![
        SA_AXES_ALL,
        SA_AXIS_VX | SA_AXIS_VY | SA_AXIS_VZ,
        SA_AXIS_WX | SA_AXIS_WY | SA_AXIS_WZ,
        SA_AXIS_VX | SA_AXIS_VZ,
        SA_AXIS_VY | SA_AXIS_WZ,
        SA_AXIS_WY,
    ];
    let sat7_postures: Vec<Vec<f64>> = HAND_FRAME_POSTURES.iter().map(|q| q.to_vec()).collect();
    let sat7_limits = vec![80.0, 90.0, 100.0, 110.0, 120.0, 130.0, 140.0];
    let sat7_qd = vec![0.1, -0.2, 0.3, 0.0, 0.5, -0.1, 0.2];
    let (s, c) = (0.3f64.sin(), 0.3f64.cos());
    let sat7 = |name, floating, base_pose| Arm {
        name,
        path: SAT7,
        floating,
        frame: "hand",
        postures: sat7_postures.clone(),
        masks: sat7_masks.clone(),
        payload: lopsided_payload(),
        limits: sat7_limits.clone(),
        qd: sat7_qd.clone(),
        base_pose,
    };
    let light = sa_payload { mass: 0.5, com: [0.05, 0.0, 0.02], inertia: [0.01, 0.0, 0.0, 0.0, 0.02, 0.0, 0.0, 0.0, 0.015] };
    vec![
        sat7("sat7 fixed", false, None),
        sat7("sat7 floating", true, None),
        sat7("sat7 floating, turned base", true, Some(([1.0, -2.0, 0.5], [s * 0.6, s * 0.8, 0.0, c]))),
        Arm {
            name: "jumping leg",
            path: LEG,
            floating: false,
            frame: "hip",
            postures: vec![vec![0.8, 1.2], vec![0.3, 2.0]],
            // [vx, vz], [vx], [vz], and [vx, vz, wy] (three axes on two joints: the MFE is
            // unbounded, the IME and DME singular).
            masks: vec![SA_AXIS_VX | SA_AXIS_VZ, SA_AXIS_VX, SA_AXIS_VZ, SA_AXIS_VX | SA_AXIS_VZ | SA_AXIS_WY],
            payload: light,
            limits: vec![12.0, 8.0],
            qd: vec![0.7, -1.1],
            base_pose: None,
        },
    ]
}

/// Every case of `arm`: set x variant x mask x limits x qd (fixed-base IME and DME only).
fn cases(arm: &Arm, frame: usize) -> Vec<Case> {
    let mut out = Vec::new();
    for set in [SA_SET_IME, SA_SET_DME, SA_SET_MFE] {
        for variant in [SA_IME_PAPER, SA_IME_TORQUE_OPTIMAL] {
            for &axes in &arm.masks {
                for limits in [None, Some(arm.limits.clone())] {
                    let qds = if arm.floating || set == SA_SET_MFE { vec![None] } else { vec![None, Some(arm.qd.clone())] };
                    for qd in qds {
                        let payload = (set == SA_SET_IME).then_some(arm.payload);
                        out.push(Case { set, frame, axes, payload, limits: limits.clone(), variant, qd });
                    }
                }
            }
        }
    }
    out
}

#[test]
fn every_set_variant_and_mask_equals_the_rust_front_door() {
    let (mut ok, mut failed, mut empty, mut unbounded) = (0, 0, 0, 0);
    for arm in arms() {
        let (model, data) = load_path(arm.path, i32::from(arm.floating));
        let rust = Model::from_urdf_file(arm.path, if arm.floating { Base::Floating } else { Base::Fixed }).unwrap();
        let mut d = rust.data();
        if let Some((p, q)) = arm.base_pose {
            // SAFETY: live data, 3 and 4 doubles.
            assert_eq!(unsafe { sa_data_set_base_pose(data, p.as_ptr(), q.as_ptr()) }, SA_OK, "{}", last_error());
            d.set_base_pose(p, q).unwrap();
        }
        let frame = frame_named(model, arm.frame);
        // One C data for every case, in this order: the workspace it keeps is made, reused and
        // given new requests (set_request) along the way; Rust makes a fresh one per case.
        for case in cases(&arm, frame) {
            for q in &arm.postures {
                let dir = direction(case.m());
                let what = format!("{}: {case:?} at {q:?}", arm.name);
                match (c_eval(model, data, &case, q, &dir), rust_eval(&rust, &mut d, &case, q, &dir)) {
                    (Ok(c), Ok(r)) => {
                        assert_same(&what, &c, &r);
                        ok += 1;
                        empty += usize::from(c.empty);
                        if c.semi.contains(&f64::INFINITY) {
                            unbounded += 1;
                            assert!(!c.empty && c.semi[0] == f64::INFINITY, "{what}: +INFINITY comes first: {c:?}");
                        }
                        if c.empty {
                            assert!(c.residual >= 1.0 && c.semi.iter().all(|s| *s == 0.0) && c.length == 0.0, "{what}: {c:?}");
                        }
                    }
                    (Err(rc), Err(kind)) => {
                        assert_eq!(rc, status(kind), "{what}: {}", last_error());
                        failed += 1;
                    }
                    (c, r) => panic!("{what}: C {c:?} vs Rust {r:?} ({})", last_error()),
                }
            }
        }
        free(model, data);
    }
    println!("{ok} equal results ({empty} empty, {unbounded} unbounded), {failed} equal refusals");
    assert!(ok > 500 && empty > 0 && unbounded > 0 && failed > 0, "{ok} ok, {empty} empty, {unbounded} unbounded, {failed} failed");
}

/// A set that is empty on a fixed base (the bias alone exceeds the limits) and one that is
/// unbounded (three task axes on two joints) are reported as documented.
#[test]
fn empty_and_unbounded_sets_are_reported() {
    // sat7 fixed under gravity holding 2000 kg: holding it alone exceeds the 100 N m limits.
    let (model, data) = load(0);
    let mut heavy = cube_payload(2000.0);
    heavy.com = [0.0, 0.0, 0.5];
    let case = Case::new(SA_SET_IME, hand(model), SA_AXIS_VX | SA_AXIS_VY | SA_AXIS_VZ, Some(heavy));
    let e = c_eval(model, data, &case, &POSTURE_A, &[1.0, 0.0, 0.0]).unwrap_or_else(|rc| panic!("{rc}: {}", last_error()));
    assert!(e.empty && e.residual >= 1.0, "{e:?}");
    assert_eq!((e.semi, e.length), (vec![0.0; 3], 0.0));
    // ... and without gravity the same request is not empty.
    // SAFETY: live model, 3 doubles.
    assert_eq!(unsafe { sa_model_set_gravity(model, [0.0; 3].as_ptr()) }, SA_OK);
    let e = c_eval(model, data, &case, &POSTURE_A, &[1.0, 0.0, 0.0]).unwrap();
    assert!(!e.empty && e.semi.iter().all(|s| s.is_finite() && *s > 0.0), "{e:?}");
    free(model, data);

    // The jumping leg's MFE on [vx, vz, wy]: A = L^-1 J^T is 2 x 3, so one axis is unbounded.
    let (model, data) = load_path(LEG, 0);
    let case = Case::new(SA_SET_MFE, frame_named(model, "hip"), SA_AXIS_VX | SA_AXIS_VZ | SA_AXIS_WY, None);
    let e = c_eval(model, data, &case, &[0.8, 1.2], &[1.0, 0.0, 0.0]).unwrap();
    assert!(!e.empty && e.semi[0] == f64::INFINITY && e.semi[1..].iter().all(|s| s.is_finite()), "{e:?}");
    // Along the unbounded axis (column 0 of the axes) the length is +INFINITY too.
    let along = c_eval(model, data, &case, &[0.8, 1.2], &e.axes[0..3]).unwrap();
    assert_eq!(along.length, f64::INFINITY);
    free(model, data);
}

/// `sa_capability_batch`'s outputs, plus its status, message and failed index.
#[derive(Debug)]
struct Batch {
    rc: i32,
    message: String,
    failed: usize,
    semi: Vec<f64>,
    axes: Vec<f64>,
    center: Vec<f64>,
    index: Vec<f64>,
    residual: Vec<f64>,
    empty: Vec<i32>,
    length: Vec<f64>,
    valid: Vec<i32>,
}

impl Batch {
    /// Posture `i`'s row as a single result.
    fn row(&self, i: usize, m: usize) -> Ell {
        Ell {
            semi: self.semi[i * m..(i + 1) * m].to_vec(),
            axes: self.axes[i * m * m..(i + 1) * m * m].to_vec(),
            center: self.center[i * m..(i + 1) * m].to_vec(),
            index: self.index[i],
            residual: self.residual[i],
            empty: self.empty[i] == 1,
            length: self.length[i],
        }
    }
}

fn c_batch(model: *const sa_model, data: *mut sa_data, case: &Case, qs: &[f64], k: usize, dir: &[f64], on_error: i32) -> Batch {
    let m = case.m();
    let mut b = Batch {
        rc: 0,
        message: String::new(),
        failed: usize::MAX,
        semi: vec![-1.0; k * m],
        axes: vec![-1.0; k * m * m],
        center: vec![-1.0; k * m],
        index: vec![-1.0; k],
        residual: vec![-1.0; k],
        empty: vec![-1; k],
        length: vec![-1.0; k],
        valid: vec![-1; k],
    };
    let out = sa_batch_out {
        postures: k,
        dim: m,
        semi_axes: b.semi.as_mut_ptr(),
        axes: b.axes.as_mut_ptr(),
        center: b.center.as_mut_ptr(),
        index: b.index.as_mut_ptr(),
        residual_sq: b.residual.as_mut_ptr(),
        empty: b.empty.as_mut_ptr(),
        direction: dir.as_ptr(),
        length: b.length.as_mut_ptr(),
        valid: b.valid.as_mut_ptr(),
    };
    let request = case.c();
    // SAFETY: live handles; every buffer of the documented size for k postures and M.
    b.rc = unsafe { sa_capability_batch(model, data, &request, qs.as_ptr(), qs.len(), &out, on_error, &mut b.failed) };
    b.message = last_error();
    b
}

/// `k` postures around posture A (row-major), the straight arm (q = 0, singular) at `singular`.
fn postures(k: usize, singular: &[usize]) -> Vec<f64> {
    let mut qs = Vec::with_capacity(k * 7);
    for i in 0..k {
        for (j, a) in POSTURE_A.iter().enumerate() {
            qs.push(if singular.contains(&i) { 0.0 } else { a + 0.4 * (1.7 * i as f64 + 0.9 * j as f64).sin() });
        }
    }
    qs
}

#[test]
fn a_batch_equals_a_loop_of_single_calls() {
    // 600 postures: three blocks of the Rust runner, so the parallel jobs really split them.
    let k = 600;
    let singular = [7, 300, 599];
    let qs = postures(k, &singular);
    for floating in [1, 0] {
        let (model, data) = load(floating);
        let frame = hand(model);
        let mut ime = Case::new(SA_SET_IME, frame, SA_AXES_ALL, Some(lopsided_payload()));
        ime.variant = SA_IME_TORQUE_OPTIMAL;
        let mut dme = Case::new(SA_SET_DME, frame, SA_AXIS_VX | SA_AXIS_VY | SA_AXIS_VZ, None);
        if floating == 0 {
            dme.qd = Some(vec![0.1, -0.2, 0.3, 0.0, 0.5, -0.1, 0.2]);
        }
        let mfe = Case::new(SA_SET_MFE, frame, SA_AXIS_VX | SA_AXIS_VZ | SA_AXIS_WY, None);
        for case in [ime, dme, mfe] {
            let m = case.m();
            let dir = direction(m);
            let singles: Vec<Result<Ell, i32>> = qs.chunks(7).map(|q| c_eval(model, data, &case, q, &dir)).collect();
            let bad: Vec<usize> = (0..k).filter(|&i| singles[i].is_err()).collect();
            // The straight arm is singular for the IME and the DME (J loses rank), and for the
            // free-flying MFE (the IME with M_p = K); the fixed-base MFE needs no inverse there
            // (it is unbounded along the lost direction instead).
            if case.set == SA_SET_MFE && floating == 0 {
                assert!(bad.is_empty(), "{bad:?}");
            } else {
                assert_eq!(bad, singular, "floating {floating}, {case:?}");
                assert!(singles[7].as_ref().is_err_and(|rc| *rc == SA_ERR_SINGULAR));
            }
            let what = |i: usize| format!("floating {floating}, set {}, posture {i}", case.set);

            let b = c_batch(model, data, &case, &qs, k, &dir, SA_ON_ERROR_NAN);
            assert_eq!(b.rc, SA_OK, "{}", b.message);
            assert_eq!(b.failed, bad.first().copied().unwrap_or(k));
            for (i, single) in singles.iter().enumerate() {
                match single {
                    Ok(e) => {
                        assert_eq!(b.valid[i], 1, "{}", what(i));
                        assert_same(&what(i), &b.row(i, m), e);
                    }
                    Err(_) => {
                        assert_eq!((b.valid[i], b.empty[i]), (0, 0), "{}", what(i));
                        let r = b.row(i, m);
                        assert!(r.semi.iter().chain(&r.axes).chain(&r.center).chain([&r.index, &r.residual, &r.length]).all(|x| x.is_nan()), "{r:?}");
                    }
                }
            }

            let b = c_batch(model, data, &case, &qs, k, &dir, SA_ON_ERROR_STOP);
            match bad.first() {
                None => assert_eq!((b.rc, b.failed), (SA_OK, k), "{}", b.message),
                Some(&first) => {
                    assert_eq!(b.rc, SA_ERR_SINGULAR, "{}", b.message);
                    assert!(b.message.starts_with(&format!("posture {first}: ")), "{}", b.message);
                    assert_eq!(b.failed, first);
                    assert_eq!(b.valid[first], 0);
                    // Every posture before the failing one is computed, as the single calls.
                    for (i, single) in singles.iter().enumerate().take(first) {
                        assert_eq!(b.valid[i], 1, "{}", what(i));
                        assert_same(&what(i), &b.row(i, m), single.as_ref().unwrap());
                    }
                }
            }
        }
        // No postures: nothing to do.
        let case = Case::new(SA_SET_DME, frame, SA_AXES_ALL, None);
        let b = c_batch(model, data, &case, &[], 0, &direction(6), SA_ON_ERROR_STOP);
        assert_eq!((b.rc, b.failed), (SA_OK, 0), "{}", b.message);
        free(model, data);
    }
}

/// The hand-frame payload (off-axis CoM, anisotropic inertia) at two postures that turn the
/// hand differently: the C IME is Rust's, and on a fixed base it is the IME of the W built by
/// hand in world axes at each posture (fails if the payload were read in world axes).
#[test]
fn the_hand_frame_payload_is_rotated_at_each_posture() {
    let payload = lopsided_payload();
    for floating in [0, 1] {
        let (model, data) = load(floating);
        let base = if floating == 1 { Base::Floating } else { Base::Fixed };
        let mut rust = Model::from_urdf_file(SAT7, base).unwrap();
        // No gravity, at rest: the fixed-base IME is Eq. 18 and never empty.
        rust.set_gravity(Vector3::zeros()).unwrap();
        // SAFETY: live model, 3 doubles.
        assert_eq!(unsafe { sa_model_set_gravity(model, [0.0; 3].as_ptr()) }, SA_OK);
        let mut d = rust.data();
        let frame = hand(model);
        let [ra, rb] = HAND_FRAME_POSTURES.map(|q| Matrix3::from_column_slice(&hand_rotation(model, data, &q)));
        assert!((ra - rb).abs().max() > 0.5, "the postures must turn the hand differently: {ra} {rb}");
        for axes in [SA_AXES_ALL, SA_AXIS_VX | SA_AXIS_VY | SA_AXIS_VZ] {
            let case = Case::new(SA_SET_IME, frame, axes, Some(payload));
            let dir = direction(case.m());
            for q in HAND_FRAME_POSTURES {
                let c = c_eval(model, data, &case, &q, &dir).unwrap_or_else(|rc| panic!("{rc}: {}", last_error()));
                assert_same(&format!("floating {floating}, axes {axes}"), &c, &rust_eval(&rust, &mut d, &case, &q, &dir).unwrap());
                if axes != SA_AXES_ALL {
                    continue;
                }
                // The IME of W built by hand at this posture's hand rotation, and of W read in
                // world axes (R = I): the C result is the first and not the second.
                let r = Matrix3::from_column_slice(&hand_rotation(model, data, &q));
                let ime_of = |r: &Matrix3<f64>, d: &mut Data| -> Vec<f64> {
                    let w = world_w(&payload, r);
                    if floating == 1 {
                        let ff = free_flying(&rust, d, &q, spacearm_model::FrameId(frame)).unwrap();
                        let mp = effective_payload(ff, &w).unwrap();
                        let mut ws = spacearm_capability::ImeWorkspace::new(&rust, &Task::new(spacearm_model::FrameId(frame))).unwrap();
                        ws.solve(ff, Some(&mp), ImeVariant::Paper).unwrap().semi_axes().as_slice().to_vec()
                    } else {
                        let task = Task::new(spacearm_model::FrameId(frame));
                        let terms = ime_terms(&rust, d, &q, &[0.0; 7], &task).unwrap();
                        let mp = PayloadInertia::Matrix(DMatrix::from_column_slice(6, 6, w.as_slice()));
                        ime(&terms, &mp, ImeVariant::Paper).unwrap().semi_axes().as_slice().to_vec()
                    }
                };
                let (by_hand, unrotated) = (ime_of(&r, &mut d), ime_of(&Matrix3::identity(), &mut d));
                let scale = by_hand[0];
                let diff = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / scale;
                assert!(diff(&c.semi, &by_hand) < 1e-9, "floating {floating}: {:?} vs {by_hand:?}", c.semi);
                assert!(diff(&c.semi, &unrotated) > 1e-3, "floating {floating}: the payload read in world axes gives {unrotated:?} too");
            }
        }
        // On a floating base sa_free_flying_ime is the same call: the same numbers.
        if floating == 1 {
            let mut semi = [0.0; 6];
            let mut axes = [0.0; 36];
            let mut len = 0.0;
            let x = direction(6);
            // SAFETY: live handles, buffers of the documented sizes.
            let rc = unsafe {
                sa_free_flying_ime(
                    model,
                    data,
                    POSTURE_A.as_ptr(),
                    7,
                    frame,
                    &payload,
                    ptr::null(),
                    0,
                    SA_IME_PAPER,
                    semi.as_mut_ptr(),
                    axes.as_mut_ptr(),
                    x.as_ptr(),
                    &mut len,
                )
            };
            assert_eq!(rc, SA_OK, "{}", last_error());
            let c = c_eval(model, data, &Case::new(SA_SET_IME, frame, SA_AXES_ALL, Some(payload)), &POSTURE_A, &x).unwrap();
            assert_eq!((bits(&semi), bits(&axes), len.to_bits()), (bits(&c.semi), bits(&c.axes), c.length.to_bits()));
        }
        free(model, data);
    }
}

#[test]
fn bad_requests_are_refused_by_name() {
    let (fm, fd) = load(1);
    let (xm, xd) = load(0);
    let frame = hand(fm);
    let q = POSTURE_A;
    let payload = lopsided_payload();
    let dir = [1.0, 0.0, 0.0];
    let run = |m: *const sa_model, d: *mut sa_data, case: &Case, q: &[f64]| c_eval(m, d, case, q, &direction(case.m())).err().unwrap_or(SA_OK);
    let lin = SA_AXIS_VX | SA_AXIS_VY | SA_AXIS_VZ;
    let good = Case::new(SA_SET_DME, frame, lin, None);
    let reference = c_eval(fm, fd, &good, &q, &dir).unwrap();

    let with = |f: &dyn Fn(&mut Case)| {
        let mut c = good.clone();
        f(&mut c);
        c
    };
    // Flags and the axis mask.
    expect(run(fm, fd, &with(&|c| c.axes = 0), &q), SA_ERR_ARGUMENT, "request.axes is 0");
    expect(run(fm, fd, &with(&|c| c.axes = 64 | 1), &q), SA_ERR_ARGUMENT, "request.axes = 65 has bits outside SA_AXES_ALL");
    expect(run(fm, fd, &with(&|c| c.set = 3), &q), SA_ERR_ARGUMENT, "request.set");
    expect(run(fm, fd, &with(&|c| c.variant = 2), &q), SA_ERR_ARGUMENT, "request.variant");
    expect(run(fm, fd, &with(&|c| c.frame = 999), &q), SA_ERR_ARGUMENT, "request.frame");
    // Payloads: only the IME takes one, and needs it.
    expect(run(fm, fd, &with(&|c| c.payload = Some(payload)), &q), SA_ERR_ARGUMENT, "request.payload must be NULL for the DME");
    expect(run(fm, fd, &with(&|c| (c.set, c.payload) = (SA_SET_MFE, Some(payload))), &q), SA_ERR_ARGUMENT, "request.payload must be NULL for the MFE");
    expect(run(fm, fd, &with(&|c| c.set = SA_SET_IME), &q), SA_ERR_NULL, "request.payload");
    let mut bad = payload;
    bad.mass = 0.0;
    expect(run(fm, fd, &with(&|c| (c.set, c.payload) = (SA_SET_IME, Some(bad))), &q), SA_ERR_ARGUMENT, "request.payload mass");
    bad = payload;
    bad.com[1] = f64::NAN;
    expect(run(fm, fd, &with(&|c| (c.set, c.payload) = (SA_SET_IME, Some(bad))), &q), SA_ERR_NON_FINITE, "request.payload.com[1]");
    // A point mass on a moment axis has no inertia there.
    let point = sa_payload { mass: 5.0, com: [0.0; 3], inertia: [0.0; 9] };
    expect(
        run(fm, fd, &with(&|c| (c.set, c.payload, c.axes) = (SA_SET_IME, Some(point), SA_AXES_ALL)), &q),
        SA_ERR_SINGULAR,
        "payload: its inertia on the task axes [vx, vy, vz, wx, wy, wz] is not positive definite",
    );
    // Torque limits.
    expect(run(fm, fd, &with(&|c| c.limits = Some(vec![100.0; 6])), &q), SA_ERR_ARGUMENT, "request.torque_limits has length 6, expected 7");
    expect(
        run(fm, fd, &with(&|c| c.limits = Some(vec![100.0, 100.0, f64::NAN, 100.0, 100.0, 100.0, 100.0])), &q),
        SA_ERR_NON_FINITE,
        "request.torque_limits[2]",
    );
    expect(
        run(fm, fd, &with(&|c| c.limits = Some(vec![100.0, 100.0, 0.0, 100.0, 100.0, 100.0, 100.0])), &q),
        SA_ERR_ARGUMENT,
        "torque_limits[2] (joint 'joint3') is 0",
    );
    // One rule for tiny limits (issue 13 item 7): below 1e-6 times the largest, every set and base.
    for (m, d) in [(fm, fd), (xm, xd)] {
        for set in [SA_SET_IME, SA_SET_DME, SA_SET_MFE] {
            for tiny in [1e-10, 1e-12] {
                let payload = (set == SA_SET_IME).then_some(payload);
                let case = Case { limits: Some(vec![100.0, 100.0, tiny, 100.0, 100.0, 100.0, 100.0]), ..Case::new(set, frame, lin, payload) };
                expect(run(m, d, &case, &q), SA_ERR_ARGUMENT, &format!("torque_limits[2] (joint 'joint3') is {tiny:e}, below 1e-6 times"));
            }
        }
    }
    // qd: only on a fixed base, not for the MFE, nq finite entries.
    let qd = vec![0.1; 7];
    expect(run(fm, fd, &with(&|c| c.qd = Some(qd.clone())), &q), SA_ERR_ARGUMENT, "qd");
    expect(run(xm, xd, &with(&|c| (c.set, c.qd) = (SA_SET_MFE, Some(qd.clone()))), &q), SA_ERR_ARGUMENT, "qd");
    expect(run(xm, xd, &with(&|c| c.qd = Some(vec![0.1; 6])), &q), SA_ERR_ARGUMENT, "request.qd has length 6, expected 7");
    expect(run(xm, xd, &with(&|c| c.qd = Some(vec![0.1, 0.1, f64::INFINITY, 0.1, 0.1, 0.1, 0.1])), &q), SA_ERR_NON_FINITE, "request.qd[2]");
    assert_eq!(run(xm, xd, &with(&|c| c.qd = Some(qd.clone())), &q), SA_OK, "{}", last_error());
    // q and the posture.
    expect(run(fm, fd, &good, &q[..6]), SA_ERR_ARGUMENT, "q has length 6, expected 7");
    let mut nan_q = q;
    nan_q[3] = f64::NAN;
    expect(run(fm, fd, &good, &nan_q), SA_ERR_NON_FINITE, "q[3]");
    expect(run(fm, fd, &good, &[0.0; 7]), SA_ERR_SINGULAR, "");
    // A data of another model.
    expect(run(fm, xd, &good, &q), SA_ERR_ARGUMENT, "another model");

    // The output struct.
    let request = good.c();
    let (mut semi, mut len) = ([0.0; 3], 0.0);
    let out = |dim: usize, direction: *const f64, length: *mut f64, semi: *mut f64| sa_ellipsoid_out {
        dim,
        semi_axes: semi,
        axes: ptr::null_mut(),
        center: ptr::null_mut(),
        index: ptr::null_mut(),
        residual_sq: ptr::null_mut(),
        empty: ptr::null_mut(),
        direction,
        length,
    };
    // SAFETY: live handles; every pointer NULL or of its stated size.
    unsafe {
        let call = |o: &sa_ellipsoid_out| sa_capability(fm, fd, &request, q.as_ptr(), 7, o);
        expect(call(&out(6, ptr::null(), ptr::null_mut(), semi.as_mut_ptr())), SA_ERR_ARGUMENT, "out.dim is 6, expected 3");
        expect(call(&out(3, [0.0; 3].as_ptr(), &mut len, semi.as_mut_ptr())), SA_ERR_ARGUMENT, "out.direction is the zero vector");
        expect(call(&out(3, [f64::NAN, 0.0, 1.0].as_ptr(), &mut len, semi.as_mut_ptr())), SA_ERR_NON_FINITE, "out.direction[0]");
        expect(call(&out(3, dir.as_ptr(), ptr::null_mut(), semi.as_mut_ptr())), SA_ERR_NULL, "out.length");
        expect(sa_capability(fm, fd, &request, q.as_ptr(), 7, ptr::null()), SA_ERR_NULL, "out");
        expect(sa_capability(fm, fd, ptr::null(), q.as_ptr(), 7, &out(3, ptr::null(), ptr::null_mut(), semi.as_mut_ptr())), SA_ERR_NULL, "request");
        expect(sa_capability(fm, fd, &request, ptr::null(), 7, &out(3, ptr::null(), ptr::null_mut(), semi.as_mut_ptr())), SA_ERR_NULL, "q");
        // Every output may be skipped.
        assert_eq!(call(&out(3, ptr::null(), ptr::null_mut(), ptr::null_mut())), SA_OK, "{}", last_error());
    }
    // After all these refusals the data's workspace still gives the same numbers.
    assert_same("after the refusals", &c_eval(fm, fd, &good, &q, &dir).unwrap(), &reference);

    // The batch.
    let qs = postures(3, &[]);
    let mut valid = [0; 3];
    let batch_out = |k: usize, dim: usize, valid: *mut i32, direction: *const f64, length: *mut f64| sa_batch_out {
        postures: k,
        dim,
        semi_axes: ptr::null_mut(),
        axes: ptr::null_mut(),
        center: ptr::null_mut(),
        index: ptr::null_mut(),
        residual_sq: ptr::null_mut(),
        empty: ptr::null_mut(),
        direction,
        length,
        valid,
    };
    let mut failed = 0usize;
    let mut lengths = [0.0; 3];
    // SAFETY: live handles; every pointer NULL or of its stated size.
    unsafe {
        let o = batch_out(3, 3, valid.as_mut_ptr(), ptr::null(), ptr::null_mut());
        expect(sa_capability_batch(fm, fd, &request, qs.as_ptr(), 21, &o, 2, &mut failed), SA_ERR_ARGUMENT, "on_error");
        assert_eq!(failed, 3, "k when refused");
        expect(sa_capability_batch(fm, fd, &request, qs.as_ptr(), 20, &o, SA_ON_ERROR_STOP, &mut failed), SA_ERR_ARGUMENT, "qs has length 20, expected 21");
        let mut nan_qs = qs.clone();
        nan_qs[9] = f64::NAN;
        expect(
            sa_capability_batch(fm, fd, &request, nan_qs.as_ptr(), 21, &o, SA_ON_ERROR_NAN, &mut failed),
            SA_ERR_NON_FINITE,
            "qs[9] (posture 1, joint 'joint3')",
        );
        expect(sa_capability_batch(fm, fd, &request, ptr::null(), 21, &o, SA_ON_ERROR_NAN, &mut failed), SA_ERR_NULL, "qs");
        let no_valid = batch_out(3, 3, ptr::null_mut(), ptr::null(), ptr::null_mut());
        expect(sa_capability_batch(fm, fd, &request, qs.as_ptr(), 21, &no_valid, SA_ON_ERROR_STOP, &mut failed), SA_ERR_NULL, "out.valid");
        let wrong_dim = batch_out(3, 6, valid.as_mut_ptr(), ptr::null(), ptr::null_mut());
        expect(sa_capability_batch(fm, fd, &request, qs.as_ptr(), 21, &wrong_dim, SA_ON_ERROR_STOP, &mut failed), SA_ERR_ARGUMENT, "out.dim is 6, expected 3");
        let no_length = batch_out(3, 3, valid.as_mut_ptr(), dir.as_ptr(), ptr::null_mut());
        expect(sa_capability_batch(fm, fd, &request, qs.as_ptr(), 21, &no_length, SA_ON_ERROR_STOP, &mut failed), SA_ERR_NULL, "out.length");
        let zero_dir = batch_out(3, 3, valid.as_mut_ptr(), [0.0; 3].as_ptr(), lengths.as_mut_ptr());
        expect(
            sa_capability_batch(fm, fd, &request, qs.as_ptr(), 21, &zero_dir, SA_ON_ERROR_STOP, &mut failed),
            SA_ERR_ARGUMENT,
            "out.direction is the zero vector",
        );
        let axes0 = Case { axes: 0, ..good.clone() }.c();
        expect(sa_capability_batch(fm, fd, &axes0, qs.as_ptr(), 21, &o, SA_ON_ERROR_STOP, &mut failed), SA_ERR_ARGUMENT, "request.axes is 0");
        expect(sa_capability_batch(fm, fd, &request, qs.as_ptr(), 21, ptr::null(), SA_ON_ERROR_STOP, &mut failed), SA_ERR_NULL, "out");
        let fixed_qd = Case { qd: Some(qd.clone()), ..good.clone() };
        expect(sa_capability_batch(fm, fd, &fixed_qd.c(), qs.as_ptr(), 21, &o, SA_ON_ERROR_STOP, &mut failed), SA_ERR_ARGUMENT, "qd");
        // The failed index may be left out; a good batch then works.
        let ok = batch_out(3, 3, valid.as_mut_ptr(), dir.as_ptr(), lengths.as_mut_ptr());
        assert_eq!(sa_capability_batch(fm, fd, &request, qs.as_ptr(), 21, &ok, SA_ON_ERROR_STOP, ptr::null_mut()), SA_OK, "{}", last_error());
    }
    assert_eq!(valid, [1; 3]);
    for (i, l) in lengths.iter().enumerate() {
        assert_eq!(l.to_bits(), c_eval(fm, fd, &good, &qs[7 * i..7 * (i + 1)], &dir).unwrap().length.to_bits());
    }
    free(fm, fd);
    free(xm, xd);
}

/// One data through a sequence of requests that differ in one part each (payload, set,
/// variant, axes, limits, frame): every call is evaluated for its own request, as a fresh Rust
/// workspace would (a kept workspace that missed a change would repeat the previous numbers).
#[test]
fn each_change_of_the_request_is_seen() {
    for floating in [1, 0] {
        let (model, data) = load(floating);
        let base = if floating == 1 { Base::Floating } else { Base::Fixed };
        let mut rust = Model::from_urdf_file(SAT7, base).unwrap();
        // No gravity: no set is empty, so every change shows in the semi-axes.
        rust.set_gravity(Vector3::zeros()).unwrap();
        // SAFETY: live model, 3 doubles.
        assert_eq!(unsafe { sa_model_set_gravity(model, [0.0; 3].as_ptr()) }, SA_OK);
        let mut d = rust.data();
        let frame = hand(model);
        let a = lopsided_payload();
        let mut b = a;
        b.mass = 20.0;
        b.com = [0.0, 0.1, 0.2];
        let lin = SA_AXIS_VX | SA_AXIS_VY | SA_AXIS_VZ;
        let ime_a = Case::new(SA_SET_IME, frame, SA_AXES_ALL, Some(a));
        let steps = [
            ime_a.clone(),
            Case { payload: Some(b), ..ime_a.clone() },
            Case { payload: Some(a), ..ime_a.clone() },
            Case { variant: SA_IME_TORQUE_OPTIMAL, ..ime_a.clone() },
            Case::new(SA_SET_DME, frame, SA_AXES_ALL, None),
            Case::new(SA_SET_MFE, frame, SA_AXES_ALL, None),
            Case::new(SA_SET_MFE, frame, lin, None),
            Case { limits: Some(vec![50.0; 7]), ..Case::new(SA_SET_MFE, frame, lin, None) },
            Case { limits: Some(vec![60.0; 7]), ..Case::new(SA_SET_MFE, frame, lin, None) },
            Case::new(SA_SET_MFE, frame - 1, lin, None),
            ime_a.clone(),
        ];
        let mut previous: Option<Ell> = None;
        for (i, case) in steps.iter().enumerate() {
            let dir = direction(case.m());
            let c = c_eval(model, data, case, &POSTURE_A, &dir).unwrap_or_else(|rc| panic!("step {i}: {rc} {}", last_error()));
            let r = rust_eval(&rust, &mut d, case, &POSTURE_A, &dir).unwrap();
            assert_same(&format!("floating {floating}, step {i}: {case:?}"), &c, &r);
            if let Some(p) = &previous {
                // The torque-optimal IME equals the paper's only for N = M; here N = 7 > M.
                assert!(bits(&p.semi) != bits(&c.semi), "floating {floating}, step {i} repeats the previous numbers: {c:?}");
            }
            previous = Some(c);
        }
        free(model, data);
    }
}

/// Issues 12, 13 item 8: a huge payload is not "a point mass without rotational inertia". At
/// 1e20 kg (the largest mass spacearm accepts) its IME is computed and is the MFE (M_p = K);
/// 1e200 kg is refused as an argument naming the bound; a point mass on a moment axis is
/// SA_ERR_SINGULAR with the message naming the payload and the task axes.
#[test]
fn a_huge_payload_tends_to_the_mfe_and_a_point_mass_is_named() {
    let (model, data) = load(1);
    let frame = hand(model);
    let q = POSTURE_A;
    let eval = |req: &sa_request| {
        let (mut semi, mut len) = ([0.0; 6], 0.0);
        let dir = [1.0, 0.5, -0.3, 0.2, 0.1, 0.4];
        let out = sa_ellipsoid_out {
            dim: 6,
            semi_axes: semi.as_mut_ptr(),
            axes: ptr::null_mut(),
            center: ptr::null_mut(),
            index: ptr::null_mut(),
            residual_sq: ptr::null_mut(),
            empty: ptr::null_mut(),
            direction: dir.as_ptr(),
            length: &mut len,
        };
        // SAFETY: live handles, buffers of the documented sizes.
        let rc = unsafe { sa_capability(model, data, req, q.as_ptr(), 7, &out) };
        (rc, semi, len)
    };
    let huge = cube_payload(1e20);
    let (rc, semi, len) = eval(&request(SA_SET_IME, frame, SA_AXES_ALL, Some(&huge)));
    assert_eq!(rc, SA_OK, "{}", last_error());
    let (rc, mfe_semi, mfe_len) = eval(&request(SA_SET_MFE, frame, SA_AXES_ALL, None));
    assert_eq!(rc, SA_OK, "{}", last_error());
    assert!((len - mfe_len).abs() <= 1e-9 * mfe_len, "{len} vs the MFE's {mfe_len}");
    for (s, m) in semi.iter().zip(&mfe_semi) {
        assert!(s.is_finite() && (s - m).abs() <= 1e-9 * m, "{semi:?} vs {mfe_semi:?}");
    }
    let (rc, _, _) = eval(&request(SA_SET_IME, frame, SA_AXES_ALL, Some(&cube_payload(1e200))));
    assert_eq!(rc, SA_ERR_ARGUMENT);
    let msg = last_error();
    assert!(msg.contains("mass") && msg.contains("1e20"), "{msg}");
    let point = sa_payload { mass: 1e20, com: [0.0; 3], inertia: [0.0; 9] };
    let (rc, _, _) = eval(&request(SA_SET_IME, frame, SA_AXES_ALL, Some(&point)));
    assert_eq!(rc, SA_ERR_SINGULAR);
    let msg = last_error();
    assert!(msg.starts_with("payload: its inertia on the task axes [vx, vy, vz, wx, wy, wz] is not positive definite"), "{msg}");
    free(model, data);
}
