//! Bad input to the optimizer's front ends is an error naming what is wrong, never a panic
//! (issue 13): no starts at all, a start outside the joint limits (named by the model's joint
//! name), a grasp orientation that is not a rotation, more starts than memory holds, an
//! observer that cancels, an iteration budget of `usize::MAX`, a robot without joints, a hand
//! pose on a frame that no joint moves.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicUsize, Ordering};

use spacearm_dynamics::Payload;
use spacearm_model::{Base, ErrorKind, FrameId, Model};
use spacearm_optimize::{
    Constraints, HandPose, LocalSettings, MultiStart, OptimizeError, Options, Progress, Stage, TorqueCost, optimize_release, random_start,
};
use spacearm_testutil::{random_tree, sat7_with_hand};

const PUSH: [f64; 6] = [0.1, 0.0, 0.0, 0.0, 0.0, 0.0];

fn release(model: &Model, frame: FrameId, options: &Options) -> Result<spacearm_optimize::PostureResult, OptimizeError> {
    optimize_release(model, frame, &Payload::point_mass(10.0).unwrap(), PUSH, TorqueCost::SumAbs, options, None)
}

fn options(starts: usize, start: Option<Vec<f64>>) -> Options {
    Options {
        start,
        multistart: MultiStart { starts: Some(starts), local: LocalSettings { max_iterations: 5, ..Default::default() }, ..Default::default() },
        ..Default::default()
    }
}

#[test]
fn no_starts_is_an_error_naming_starts() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let e = release(&model, hand, &options(0, None)).unwrap_err();
    assert!(matches!(e, OptimizeError::NoStarts), "{e:?}");
    assert_eq!(e.kind(), ErrorKind::InvalidInput);
    assert!(e.to_string().contains("starts"), "{e}");
    // With the caller's posture, zero random starts is one local solve.
    let r = release(&model, hand, &options(0, Some(vec![0.0; 7]))).unwrap();
    assert_eq!(r.starts, 1);
}

#[test]
fn a_start_outside_the_limits_names_the_joint_its_value_and_limits() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let mut q = vec![0.0; 7];
    let j = &model.bodies()[3].joint;
    let upper = j.limits.upper;
    assert!(upper.is_finite());
    q[3] = upper + 0.5;
    let e = release(&model, hand, &options(1, Some(q))).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::InvalidInput);
    let msg = e.to_string();
    assert!(msg.contains(&format!("{:?}", j.name)) && msg.contains(&format!("{}", upper + 0.5)) && msg.contains(&format!("{upper}")), "{msg}");
    assert!(msg.starts_with("start"), "{msg}");
    // The same start inside the limits is accepted (the check is not spurious).
    let mut q = vec![0.0; 7];
    q[3] = upper;
    release(&model, hand, &options(0, Some(q))).unwrap();
}

#[test]
fn a_non_finite_start_names_the_joint() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let mut q = vec![0.0; 7];
    q[5] = f64::NAN;
    let e = release(&model, hand, &options(1, Some(q))).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::NonFinite);
    assert!(e.to_string().contains(&format!("{:?}", model.bodies()[5].joint.name)), "{e}");
}

#[test]
fn a_non_rotation_orientation_says_it_is_not_a_rotation() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let cases = [
        // 3·I: orthonormality error 8, det 27 (the old message said "27 (must be finite and > 0)").
        [[3.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 3.0]],
        // A reflection: orthonormal, det −1.
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]],
    ];
    for (m, det) in cases.into_iter().zip([27.0, -1.0]) {
        let mut o = options(1, None);
        o.constraints =
            Constraints { hand_pose: Some(HandPose { position: [4.0, 0.0, 1.5], orientation: Some(m), tolerance: 1e-6 }), min_singular_value: None };
        let e = release(&model, hand, &o).unwrap_err();
        assert!(matches!(e, OptimizeError::NotRotation { determinant, .. } if determinant == det), "{e:?}");
        let msg = e.to_string();
        assert!(msg.contains("not a rotation matrix") && msg.contains(&format!("det R = {det}")), "{msg}");
        assert!(!msg.contains("must be finite and > 0"), "{msg}");
    }
}

#[test]
fn more_starts_than_memory_is_out_of_memory() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    for starts in [usize::MAX, 1 << 40] {
        let e = release(&model, hand, &options(starts, Some(vec![0.0; 7]))).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::OutOfMemory, "{e}");
        assert!(e.to_string().contains(&format!("starts = {starts}")), "{e}");
    }
}

#[test]
fn a_huge_iteration_budget_allocates_nothing_by_it() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let mut o = options(1, None);
    o.multistart.local.max_iterations = usize::MAX;
    // Converges (or stagnates) long before; the budget is not a capacity.
    let r = release(&model, hand, &o).unwrap();
    assert!(r.iterations < 10_000);
}

#[test]
fn an_observer_that_breaks_cancels_within_one_local_solve() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let o = options(64, None);
    let calls = AtomicUsize::new(0);
    let stop_after = |p: Progress| {
        // The pool's reports come first (its 64 × 16 postures); the starts' reports are counted.
        if p.stage == Stage::Pool {
            assert_eq!(p.total, 64 * 16);
            return ControlFlow::Continue(());
        }
        assert_eq!(p.total, 64);
        let n = calls.fetch_add(1, Ordering::SeqCst) + 1;
        if n >= 3 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    };
    let e = optimize_release(&model, hand, &Payload::point_mass(10.0).unwrap(), PUSH, TorqueCost::SumAbs, &o, Some(&stop_after)).unwrap_err();
    assert!(matches!(e, OptimizeError::Cancelled { total: 64, .. }), "{e:?}");
    // After the Break the observer is not called again; at most the other worker's running
    // start reports (one per thread).
    let n = calls.load(Ordering::SeqCst);
    assert!(n >= 3 && n < 3 + rayon::current_num_threads().max(2), "{n} calls");
}

#[test]
fn the_observer_sees_every_stage() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let o = options(4, None);
    let seen = std::sync::Mutex::new(Vec::new());
    let record = |p: Progress| {
        seen.lock().unwrap().push((p.stage, p.finished));
        ControlFlow::Continue(())
    };
    optimize_release(&model, hand, &Payload::point_mass(10.0).unwrap(), PUSH, TorqueCost::SumAbs, &o, Some(&record)).unwrap();
    let seen = seen.into_inner().unwrap();
    let of = |s: Stage| {
        let mut v: Vec<usize> = seen.iter().filter(|(t, _)| *t == s).map(|(_, f)| *f).collect();
        v.sort();
        v
    };
    assert_eq!(of(Stage::Screening), vec![1, 2, 3, 4]);
    assert_eq!(of(Stage::Solving), vec![1, 2, 3, 4]);
    // The pool of 4 × 16 postures, reported every 64 and at its end.
    assert_eq!(of(Stage::Pool), vec![64]);
}

/// A long pool (a hand pose: each posture restored first) is cancelled from its reports, before
/// any local solve: the observer's `Break` at the first `Stage::Pool` report.
#[test]
fn a_pool_is_cancelled_from_its_reports() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let mut o = options(2000, None);
    o.constraints.hand_pose = Some(spacearm_optimize::HandPose { position: [3.5, 0.5, 1.0], orientation: None, tolerance: 1e-6 });
    let reports = AtomicUsize::new(0);
    let stop = |p: Progress| {
        assert_eq!(p.stage, Stage::Pool, "no start begins once the pool was cancelled");
        reports.fetch_add(1, Ordering::SeqCst);
        ControlFlow::Break(())
    };
    let e = optimize_release(&model, hand, &Payload::point_mass(10.0).unwrap(), PUSH, TorqueCost::SumAbs, &o, Some(&stop)).unwrap_err();
    assert!(matches!(e, spacearm_optimize::OptimizeError::Cancelled { finished: 0, .. }), "{e}");
    // Each worker stops at its next posture: a few reports at most, not one per 64 of 48,000.
    assert!(reports.load(Ordering::SeqCst) <= rayon::current_num_threads().max(2), "{} reports", reports.load(Ordering::SeqCst));
}

#[test]
fn a_robot_without_joints_is_an_error_not_a_panic() {
    let model = random_tree(5, 0, Base::Floating);
    assert_eq!(model.nq(), 0);
    let frame = FrameId(model.frames().len() - 1);
    // Any outcome but a panic; an error must say something.
    match release(&model, frame, &options(2, None)) {
        Ok(r) => assert!(r.q.is_empty()),
        Err(e) => assert!(!e.to_string().is_empty()),
    }
    let mut o = options(2, None);
    o.constraints.min_singular_value = Some(0.1);
    match release(&model, frame, &o) {
        Ok(r) => assert_eq!(r.residuals.min_singular_value, 0.0),
        Err(e) => assert!(!e.to_string().is_empty()),
    }
}

#[test]
fn random_starts_lie_within_the_bounds() {
    let (model, _) = sat7_with_hand(Base::Floating);
    let (lb, ub) = spacearm_optimize::joint_bounds(&model);
    for i in 0..100 {
        let q = random_start(7, i, &lb, &ub);
        assert!(q.iter().zip(lb.iter().zip(&ub)).all(|(x, (l, u))| l <= x && x <= u));
    }
}

#[test]
fn a_bad_given_torque_limit_names_torque_limits_not_the_model() {
    // Options::limits are the caller's (Python's `torque_limits`): a 0 there is no "effort
    // limit in the model" (issue 13 item 8).
    let (model, hand) = sat7_with_hand(Base::Floating);
    for bad in [0.0, -1.0, f64::NAN] {
        let mut limits = vec![100.0; 7];
        limits[1] = bad;
        let opts = Options { limits: Some(limits), ..options(1, None) };
        let e = release(&model, hand, &opts).unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, OptimizeError::Capability(spacearm_capability::CapabilityError::GivenTorqueLimit { index: 1, .. })), "{e:?}");
        assert!(msg.contains("torque_limits[1]") && msg.contains(&model.bodies()[1].joint.name) && !msg.contains("in the model"), "{msg}");
    }
}

/// Issue 13 item 7: the IME-length objective applies the capability sets' rule for tiny torque
/// limits (below `TORQUE_LIMIT_RTOL` = 1e-6 times the largest) — an error naming
/// `torque_limits[i]` and the joint, not a posture where the objective is undefined (`+∞`).
#[test]
fn the_ime_length_objective_refuses_a_tiny_torque_limit() {
    use spacearm_optimize::{Capture, CaptureObjective, Deceleration, optimize_capture};
    let (model, hand) = sat7_with_hand(Base::Floating);
    let mut limits = vec![100.0; 7];
    limits[1] = 1e-10;
    let capture = Capture {
        frame: hand,
        target: Payload::point_mass(5.0).unwrap(),
        grasp: HandPose { position: [1.0, 0.2, 0.3], orientation: None, tolerance: 1e-3 },
        approach: [1.0, 0.0, 0.0],
        deceleration: Deceleration::Accel(0.5),
    };
    let opts = Options { limits: Some(limits), ..options(1, None) };
    let e = optimize_capture(&model, &capture, CaptureObjective::ImeLength, &opts, None).unwrap_err();
    assert!(e.to_string().contains("torque_limits[1] (joint 'joint2') is 1e-10"), "{e}");
    assert_eq!(e.kind(), ErrorKind::InvalidInput);
}

/// A hand pose on a frame that no joint moves (the base): `∂c/∂φ = 0`, so the restoration's
/// damping, relative to `J Jᵀ`, is zero. Each start gives up off the pose at once: the run
/// reports no feasible posture, with finite joint angles, and never panics.
#[test]
fn a_hand_pose_on_a_frame_no_joint_moves_is_infeasible_not_a_panic() {
    let (model, _) = sat7_with_hand(Base::Floating);
    let base = model.frame_id("satellite").expect("the base link's frame");
    let mut o = options(4, None);
    o.constraints.hand_pose = Some(HandPose { position: [3.5, 0.5, 1.0], orientation: None, tolerance: 1e-6 });
    match release(&model, base, &o) {
        Ok(r) => {
            assert!(r.q.iter().all(|x| x.is_finite()), "{:?}", r.q);
            assert!(r.residuals.hand_position > 1.0, "the base frame cannot reach the pose: {:?}", r.residuals);
            assert_eq!(format!("{:?}", r.status), "Infeasible");
        }
        Err(e) => assert!(!e.to_string().is_empty()),
    }
}
