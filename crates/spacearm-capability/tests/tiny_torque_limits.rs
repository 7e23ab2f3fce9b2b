//! Issue 13 item 7: one rule for tiny torque limits. A limit below `TORQUE_LIMIT_RTOL` (1e-6)
//! times the largest is refused by every set — IME, DME, MFE, both variants, fixed and floating
//! base, given limits, the model's effort limits and bare `ImeTerms` — with an error naming
//! `torque_limits[i]` and the joint (before: a bounded IME reported `+∞` radii at 1e-10, and
//! whether the DME was "singular" depended on the posture). Limits at the threshold, and limits
//! all scaled by the same tiny factor, are accepted and give bounded sets.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use spacearm_capability::{
    CapabilityError, CapabilityRequest, CapabilitySet, CapabilityWorkspace, Ellipsoid, ImeTerms, ImeVariant, PayloadInertia, TORQUE_LIMIT_RTOL, Task, TaskAxes,
    TorqueLimits, dme, ime, mfe,
};
use spacearm_dynamics::{ModelData, Payload};
use spacearm_model::{Base, ErrorKind, FrameId, Model};
use spacearm_testutil::sat7_with_hand;

fn sets() -> [CapabilitySet; 3] {
    let payload = Payload::new(50.0, Vector3::zeros(), Matrix3::identity() * 5.0).unwrap();
    [CapabilitySet::Ime(payload), CapabilitySet::Dme, CapabilitySet::Mfe]
}

fn posture(model: &Model) -> Vec<f64> {
    (0..model.nq()).map(|k| 0.3 + 0.2 * k as f64).collect()
}

/// The front door's answer for `set` with limits `limits`.
fn evaluate(model: &Model, hand: FrameId, set: CapabilitySet, variant: ImeVariant, axes: TaskAxes, limits: TorqueLimits) -> Result<Ellipsoid, CapabilityError> {
    let request = CapabilityRequest::new(set, Task::new(hand).axes(axes).torque_limits(limits)).variant(variant);
    let mut data = model.data();
    let q = posture(model);
    CapabilityWorkspace::new(model, &request).and_then(|mut ws| ws.evaluate(model, &mut data, &q).cloned())
}

#[test]
fn every_set_refuses_a_tiny_given_limit_the_same_way() {
    for base in [Base::Fixed, Base::Floating] {
        let (model, hand) = sat7_with_hand(base);
        for tiny in [1e-10, 1e-12, 1e-300] {
            let mut limits = vec![100.0; model.nq()];
            limits[1] = tiny;
            for set in sets() {
                for variant in [ImeVariant::Paper, ImeVariant::TorqueOptimal] {
                    for axes in [TaskAxes::ALL, TaskAxes::LINEAR] {
                        let e = evaluate(&model, hand, set, variant, axes, TorqueLimits::Given(limits.clone())).unwrap_err();
                        let what = format!("{base:?} {} {variant:?} {axes} at {tiny:e}", set.name());
                        assert!(
                            matches!(&e, CapabilityError::TorqueLimitTooSmall { index: 1, joint: Some(j), value, largest, from_model: false }
                                if j == "joint2" && *value == tiny && *largest == 100.0),
                            "{what}: {e:?}"
                        );
                        assert_eq!(e.kind(), ErrorKind::InvalidInput, "{what}");
                        let msg = e.to_string();
                        assert!(msg.starts_with("torque_limits[1] (joint 'joint2') is ") && msg.contains("at least 1e-4"), "{what}: {msg}");
                    }
                }
            }
        }
    }
}

#[test]
fn a_tiny_effort_limit_in_the_model_is_refused_naming_the_joint() {
    for base in [Base::Fixed, Base::Floating] {
        let (model, _) = sat7_with_hand(base);
        let mut d = model.description().clone();
        let j = d.joints.iter_mut().find(|j| j.name == "joint3").unwrap();
        j.limits.effort = 1e-10;
        let model = d.build(base).unwrap();
        let hand = model.frame_id("hand").unwrap();
        for set in sets() {
            let e = evaluate(&model, hand, set, ImeVariant::Paper, TaskAxes::ALL, TorqueLimits::FromModel).unwrap_err();
            assert!(matches!(&e, CapabilityError::TorqueLimitTooSmall { index: 2, joint: Some(j), from_model: true, .. } if j == "joint3"), "{e:?}");
            assert_eq!(e.kind(), ErrorKind::Model);
            assert!(e.to_string().starts_with("joint 'joint3' has effort limit 1e-10 in the model"), "{e}");
        }
    }
}

#[test]
fn limits_at_the_threshold_or_all_scaled_are_accepted_and_bounded() {
    for base in [Base::Fixed, Base::Floating] {
        let (mut model, hand) = sat7_with_hand(base);
        model.set_gravity(Vector3::zeros()).unwrap();
        let n = model.nq();
        let mut at_threshold = vec![100.0; n];
        at_threshold[1] = TORQUE_LIMIT_RTOL * 100.0;
        for set in sets() {
            // Linear axes: the posture's own spread stays well inside the rank test.
            let e = evaluate(&model, hand, set, ImeVariant::Paper, TaskAxes::LINEAR, TorqueLimits::Given(at_threshold.clone())).unwrap();
            assert!(e.is_bounded(), "{base:?} {}: {:?}", set.name(), e.semi_axes());
            // Every limit 1e-10: the same set scaled by 1e-12 (a wrench or acceleration set is
            // linear in the limits at rest without gravity).
            let big = evaluate(&model, hand, set, ImeVariant::Paper, TaskAxes::ALL, TorqueLimits::Given(vec![100.0; n])).unwrap();
            let small = evaluate(&model, hand, set, ImeVariant::Paper, TaskAxes::ALL, TorqueLimits::Given(vec![1e-10; n])).unwrap();
            for k in 0..6 {
                let (b, s) = (big.semi_axes()[k], small.semi_axes()[k]);
                assert!(((s * 1e12 - b) / b).abs() < 1e-9, "{base:?} {} axis {k}: {s} vs {b}", set.name());
            }
        }
    }
}

#[test]
fn the_bare_functions_apply_the_same_rule() {
    let j = DMatrix::from_row_slice(2, 3, &[1.0, 0.5, 0.2, 0.0, 1.0, 0.3]);
    let m = DMatrix::from_row_slice(3, 3, &[2.0, 0.3, 0.1, 0.3, 1.5, 0.2, 0.1, 0.2, 1.0]);
    for tiny in [1e-10, 1e-12] {
        let limits = DVector::from_vec(vec![10.0, tiny, 10.0]);
        let terms = ImeTerms::at_rest(j.clone(), m.clone(), limits.clone());
        let errors = [
            ime(&terms, &PayloadInertia::Mass(2.0), ImeVariant::Paper).unwrap_err(),
            ime(&terms, &PayloadInertia::Mass(2.0), ImeVariant::TorqueOptimal).unwrap_err(),
            dme(&terms, ImeVariant::Paper).unwrap_err(),
            dme(&terms, ImeVariant::TorqueOptimal).unwrap_err(),
            mfe(&j, &limits, &DVector::zeros(3)).unwrap_err(),
        ];
        for e in errors {
            assert!(matches!(e, CapabilityError::TorqueLimitTooSmall { index: 1, joint: None, from_model: false, .. }), "{e:?}");
            assert!(e.to_string().starts_with(&format!("torque_limits[1] is {tiny:e}, below 1e-6 times")), "{e}");
        }
    }
}
