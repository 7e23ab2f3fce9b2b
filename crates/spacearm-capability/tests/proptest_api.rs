//! Property tests of the front door of spacearm-capability (issue 13, item 5): a
//! [`CapabilityRequest`] of every set (IME, DME, MFE) × variant × task-axis subset, with torque
//! limits from the model or given, payloads (point masses and full inertias), fixed and floating
//! bases (`spacearm_testutil::random_tree`, 0–5 joints), evaluated by a [`CapabilityWorkspace`]
//! at one posture and in batches, with hostile values mixed in (NaN, ±∞, ±1e300, 0, −0, 1e-300,
//! empty or wrong-length vectors, frame ids past the last frame). Every call returns — never
//! panics — and
//!
//! - an error has a non-empty message and a kind ([`CapabilityError::kind`]);
//! - an `Ok` ellipsoid has dimension `M`, a finite center, axes and `r²`, semi-axes `≥ 0` in
//!   descending order (`+∞` only for an unbounded axis), never NaN;
//! - a batch equals the single calls, posture by posture.
//!
//! Few cases by default so the suite stays fast; `PROPTEST_CASES=1000 cargo test -p
//! spacearm-capability --test proptest_api` runs longer.

use nalgebra::{DVector, Matrix3, Vector3};
use proptest::prelude::*;
use spacearm_capability::{
    BatchError, BatchOptions, CapabilityError, CapabilityRequest, CapabilitySet, CapabilityWorkspace, Ellipsoid, EllipsoidBatch, ImeVariant, OnError, Task,
    TaskAxes, TaskAxis, TorqueLimits,
};
use spacearm_dynamics::{ModelData, Payload};
use spacearm_model::{Base, FrameId, Model};
use spacearm_testutil::prop::{config, draw, fit, floats, hostile};
use spacearm_testutil::random_tree;

fn model_of(seed: u64, n: usize, floating: bool) -> Model {
    random_tree(seed, n, if floating { Base::Floating } else { Base::Fixed })
}

/// A frame of `model`, sometimes (1 in 16) an id past the last frame.
fn frame_of(model: &Model, pick: usize) -> FrameId {
    let len = model.frames().len();
    FrameId(if pick == 15 { len + pick } else { pick % len })
}

/// The task axes of the bits of `mask` (0: none, an error).
fn axes_of(mask: u8) -> Result<TaskAxes, CapabilityError> {
    let axes: Vec<TaskAxis> = TaskAxis::ALL.iter().enumerate().filter(|(k, _)| mask & (1 << k) != 0).map(|(_, a)| *a).collect();
    TaskAxes::new(&axes)
}

/// `e` is a usable error: a message, and a kind.
fn check_error(e: &CapabilityError) {
    assert!(!e.to_string().trim().is_empty(), "empty message: {e:?}");
    let _ = e.kind();
}

/// An `Ok` ellipsoid of dimension `m` is well formed.
fn check_ellipsoid(e: &Ellipsoid, m: usize) {
    assert_eq!(e.dim(), m);
    assert_eq!(e.semi_axes().len(), m);
    assert_eq!((e.axes().nrows(), e.axes().ncols()), (m, m));
    assert!(e.center().iter().all(|x| x.is_finite()), "center not finite: {e:?}");
    assert!(e.axes().iter().all(|x| x.is_finite()), "axes not finite: {e:?}");
    assert!(e.residual_sq().is_finite() && e.residual_sq() >= 0.0, "r² = {}", e.residual_sq());
    let s = e.semi_axes();
    assert!(s.iter().all(|x| !x.is_nan() && *x >= 0.0), "semi-axes {s:?}");
    assert!((1..m).all(|k| s[k - 1] >= s[k]), "semi-axes not descending: {s:?}");
    if let Some(w) = e.index() {
        assert!(!w.is_nan() && w >= 0.0, "index {w}");
    }
    for k in 0..m {
        let mut d = DVector::zeros(m);
        d[k] = 1.0;
        let l = e.length_along(&d).expect("a unit direction");
        assert!(!l.is_nan() && l >= 0.0, "length along axis {k}: {l}");
        let reach = e.reach_along(&d).expect("a unit direction").value();
        assert!(!reach.is_nan() && reach >= 0.0, "reach along axis {k}: {reach}");
        assert!(e.contains(&(d * 1e-300)).is_ok());
    }
    let v = e.volume();
    assert!(!v.is_nan() && v >= 0.0, "volume {v}");
    // Hostile queries are errors, not panics or NaN.
    for bad in [DVector::zeros(m), DVector::from_element(m, f64::NAN), DVector::zeros(m + 1)] {
        assert!(e.length_along(&bad).is_err() && e.reach_along(&bad).is_err());
    }
    assert!(e.contains(&DVector::from_element(m, f64::INFINITY)).is_err());
    for coords in [vec![0], (0..m).collect(), vec![m], vec![0, 0]] {
        match e.section(&coords) {
            Ok(sec) => assert!(sec.semi_axes().iter().all(|x| !x.is_nan() && *x >= 0.0), "section {coords:?}: {:?}", sec.semi_axes()),
            Err(err) => check_error(&err),
        }
    }
}

/// A payload from hostile numbers, or the error it gives.
fn payload_of(kind: u8, mass: f64, com: &[f64], moments: &[f64]) -> Result<Payload, spacearm_dynamics::DynamicsError> {
    let mass = mass.abs() * 10.0;
    match kind % 3 {
        0 => Payload::point_mass(mass),
        1 => Payload::new(mass, Vector3::zeros(), Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 1.0)) * moments[0].abs()),
        _ => Payload::new(mass, Vector3::from_column_slice(com), Matrix3::from_diagonal(&Vector3::new(moments[0], moments[1], moments[2]).abs())),
    }
}

proptest! {
    #![proptest_config(config(128))]

    #[test]
    fn the_front_door_never_panics(
        seed in 0u64..1000, n in 0usize..6, floating in any::<bool>(), pick in 0usize..16, mask in 0u8..64,
        set in 0u8..3, torque_optimal in any::<bool>(), given in proptest::option::of(draw(120)), limit_scale in prop_oneof![Just(100.0), Just(1.0), Just(1e-6)],
        payload_kind in any::<u8>(), mass in hostile(120), com in floats(3, 120), moments in floats(3, 120),
        qd in prop_oneof![6 => Just(None), 1 => draw(120).prop_map(Some)], q in draw(120), p in floats(3, 120), quat in floats(4, 120),
    ) {
        let model = model_of(seed, n, floating);
        let nq = model.nq();
        let axes = match axes_of(mask) {
            Ok(a) => a,
            Err(e) => {
                check_error(&e);
                return Ok(());
            }
        };
        let limits = match &given {
            None => TorqueLimits::FromModel,
            // Mostly positive, so that most requests get past validation.
            Some(d) => TorqueLimits::Given(fit(d, nq).into_iter().map(|x| if x.is_finite() && x != 0.0 { limit_scale * x.abs() } else { x }).collect()),
        };
        let task = Task::new(frame_of(&model, pick)).axes(axes).torque_limits(limits);
        let set = match set {
            0 => match payload_of(payload_kind, mass, &com, &moments) {
                Ok(p) => CapabilitySet::Ime(p),
                Err(e) => {
                    assert!(!e.to_string().is_empty());
                    return Ok(());
                }
            },
            1 => CapabilitySet::Dme,
            _ => CapabilitySet::Mfe,
        };
        let mut request = CapabilityRequest::new(set, task).variant(if torque_optimal { ImeVariant::TorqueOptimal } else { ImeVariant::Paper });
        if let Some(qd) = &qd {
            request = request.qd(fit(qd, nq));
        }
        let mut ws = match CapabilityWorkspace::new(&model, &request) {
            Ok(ws) => ws,
            Err(e) => {
                check_error(&e);
                prop_assert!(request.validate(&model).is_err() || matches!(e, CapabilityError::Dynamics(_)), "new failed but validate passed: {}", e);
                return Ok(());
            }
        };
        let mut data = model.data();
        if floating {
            let norm = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
            let quat: Vec<f64> = if norm.is_finite() && norm > 1e-3 { quat.iter().map(|x| x / norm).collect() } else { quat.clone() };
            let _ = data.set_base_pose([p[0], p[1], p[2]], [quat[0], quat[1], quat[2], quat[3]]);
        }
        let m = axes.dim();
        let q = fit(&q, nq);
        match ws.evaluate(&model, &mut data, &q) {
            Ok(e) => check_ellipsoid(e, m),
            Err(e) => check_error(&e),
        }
        // Switching the request (same task, another set and variant) gives what a new workspace gives.
        let other = CapabilityRequest { set: [CapabilitySet::Dme, CapabilitySet::Mfe, request.set][usize::from(payload_kind % 3)], qd: None, ..request.clone() }
            .variant(if torque_optimal { ImeVariant::Paper } else { ImeVariant::TorqueOptimal });
        match ws.set_request(&model, other.clone()) {
            Ok(()) => {
                let switched = ws.evaluate(&model, &mut data, &q).cloned();
                let fresh = CapabilityWorkspace::new(&model, &other).and_then(|mut w| w.evaluate(&model, &mut data.clone(), &q).cloned());
                prop_assert_eq!(format!("{switched:?}"), format!("{fresh:?}"));
            }
            Err(e) => check_error(&e),
        }
    }

    #[test]
    fn batches_never_panic_and_equal_single_calls(
        seed in 0u64..1000, n in 0usize..5, floating in any::<bool>(), mask in 1u8..64, set in 0u8..3, torque_optimal in any::<bool>(),
        qs in floats(12, 120), extra in 0usize..2, on_error_nan in any::<bool>(), direction in proptest::option::of(floats(6, 120)),
    ) {
        let model = model_of(seed, n, floating);
        let nq = model.nq();
        let frame = FrameId(model.frames().len() - 1);
        let axes = axes_of(mask).unwrap();
        let m = axes.dim();
        let set = match set {
            0 => CapabilitySet::Ime(Payload::new(3.0, Vector3::new(0.1, 0.0, 0.0), Matrix3::identity() * 0.2).unwrap()),
            1 => CapabilitySet::Dme,
            _ => CapabilitySet::Mfe,
        };
        let request = CapabilityRequest::new(set, Task::new(frame).axes(axes)).variant(if torque_optimal { ImeVariant::TorqueOptimal } else { ImeVariant::Paper });
        let mut ws = match CapabilityWorkspace::new(&model, &request) {
            Ok(ws) => ws,
            Err(e) => {
                check_error(&e);
                return Ok(());
            }
        };
        let data = model.data();
        // Up to 3 postures (12 / nq of them), sometimes one entry too many.
        let k = 12usize.checked_div(nq).unwrap_or(0).min(3);
        let qs: Vec<f64> = qs[..k * nq + extra.min(qs.len() - k * nq)].to_vec();
        match ws.evaluate_batch(&model, &data, &qs) {
            Ok(results) => {
                prop_assert_eq!(results.len(), qs.len() / nq);
                for (i, r) in results.iter().enumerate() {
                    let mut d = data.clone();
                    let single = ws.evaluate(&model, &mut d, &qs[i * nq..(i + 1) * nq]).cloned();
                    prop_assert_eq!(format!("{r:?}"), format!("{single:?}"), "posture {}", i);
                    match r {
                        Ok(e) => check_ellipsoid(e, m),
                        Err(e) => check_error(e),
                    }
                }
            }
            Err(e) => check_error(&e),
        }
        let direction = direction.map(|d| DVector::from_iterator(m, d.into_iter().take(m)));
        let options = BatchOptions { on_error: if on_error_nan { OnError::Nan } else { OnError::Stop }, direction: direction.as_ref() };
        let mut out = EllipsoidBatch::default();
        match ws.evaluate_batch_into(&model, &data, &qs, &mut out, options, || false) {
            Ok(()) => {
                let k = qs.len() / nq;
                prop_assert_eq!(out.postures(), k);
                prop_assert_eq!(out.center.len(), k * m);
                for i in 0..k {
                    if out.valid[i] {
                        prop_assert!(out.center[i * m..(i + 1) * m].iter().all(|x| x.is_finite()));
                        prop_assert!(out.semi_axes[i * m..(i + 1) * m].iter().all(|x| !x.is_nan() && *x >= 0.0));
                        if let Some(l) = &out.length {
                            prop_assert!(!l[i].is_nan());
                        }
                    } else {
                        prop_assert!(on_error_nan);
                    }
                }
            }
            Err(BatchError::Input(e)) | Err(BatchError::Posture { error: e, .. }) => check_error(&e),
            Err(BatchError::Interrupted) => prop_assert!(false, "interrupted without an interrupt"),
        }
    }
}

/// Every set × variant × task-axis subset on a fixed and a floating random tree (5 joints, a
/// full payload): well-formed answers or usable errors, and in orbit (`c = 0`) the torque-optimal
/// set contains the paper's (docs/theory.md §2.3) along every task axis.
#[test]
fn every_set_variant_and_axis_subset() {
    let payload = Payload::new(4.0, Vector3::new(0.05, 0.0, 0.1), Matrix3::from_diagonal(&Vector3::new(0.3, 0.4, 0.5))).unwrap();
    let mut compared = 0;
    for floating in [false, true] {
        let model = model_of(11, 5, floating);
        let frame = FrameId(model.frames().len() - 1);
        let q = [0.3, -0.4, 0.5, 0.2, -0.1];
        for mask in 1u8..64 {
            let axes = axes_of(mask).unwrap();
            let m = axes.dim();
            for set in [CapabilitySet::Ime(payload), CapabilitySet::Dme, CapabilitySet::Mfe] {
                let mut lengths = Vec::new();
                for variant in [ImeVariant::Paper, ImeVariant::TorqueOptimal] {
                    let request = CapabilityRequest::new(set, Task::new(frame).axes(axes)).variant(variant);
                    let mut ws = CapabilityWorkspace::new(&model, &request).unwrap();
                    let mut data = model.data();
                    match ws.evaluate(&model, &mut data, &q) {
                        Ok(e) => {
                            check_ellipsoid(e, m);
                            let unit = |k: usize| DVector::from_fn(m, |i, _| f64::from(u8::from(i == k)));
                            lengths.push((0..m).map(|k| e.length_along(&unit(k)).unwrap()).collect::<Vec<_>>());
                        }
                        Err(e) => check_error(&e),
                    }
                }
                if floating && lengths.len() == 2 {
                    compared += 1;
                    for (k, (&paper, &optimal)) in lengths[0].iter().zip(&lengths[1]).enumerate() {
                        assert!(optimal >= paper * (1.0 - 1e-9), "{} mask {mask:#b} axis {k}: torque-optimal {optimal} < paper {paper}", set.name());
                    }
                }
            }
        }
    }
    assert!(compared > 100, "only {compared} sets compared");
}
