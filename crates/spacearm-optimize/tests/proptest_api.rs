//! Property tests of the public API of spacearm-optimize (issue 13): on random trees
//! (`spacearm_testutil::random_tree`, 0–4 joints, fixed or floating) and random inputs with
//! hostile values mixed in (NaN, ±∞, 1e300, 0, −0, empty or wrong-length vectors), every call
//! returns — an answer or an error with a non-empty message — and never panics. Few cases by
//! default so the suite stays fast; `PROPTEST_CASES=1000 cargo test -p spacearm-optimize --test
//! proptest_api` runs longer.

use std::ops::ControlFlow;

use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use spacearm_dynamics::{ModelData, Payload};
use spacearm_model::{Base, FrameId, Model};
use spacearm_optimize::{
    Capture, CaptureObjective, Constraints, Deceleration, HandPose, HandTask, LocalSettings, MultiStart, OptimizeError, Options, OuterProblem,
    PostureObjective, Progress, Screening, TorqueCost, TorqueProblem, multi_start_with, optimize_capture, optimize_release, solve, torque_problem,
};
use spacearm_testutil::prop::{config, hostile};
use spacearm_testutil::random_tree;

/// A vector of `n` entries, sometimes of a wrong length (empty or one too many).
fn vector(n: usize) -> impl Strategy<Value = Vec<f64>> {
    prop_oneof![8 => proptest::collection::vec(hostile(150), n), 1 => Just(vec![]), 1 => proptest::collection::vec(hostile(150), n + 1)]
}

fn model_of(seed: u64, n: usize, floating: bool) -> Model {
    random_tree(seed, n, if floating { Base::Floating } else { Base::Fixed })
}

/// `e` is a usable error: a message, and a kind.
fn check_error(e: &OptimizeError) {
    assert!(!e.to_string().trim().is_empty(), "empty message: {e:?}");
    let _ = e.kind();
}

fn frame_of(model: &Model, pick: usize) -> FrameId {
    // Sometimes (1 in 16) an id past the last frame.
    let len = model.frames().len();
    FrameId(if pick == 15 { len } else { pick % len })
}

fn cost_of(i: u8) -> TorqueCost {
    [TorqueCost::SumAbs, TorqueCost::MaxRatio, TorqueCost::WeightedSquares][usize::from(i % 3)]
}

fn small_options(starts: usize, start: Option<Vec<f64>>, limits: Option<Vec<f64>>, base_accel_bound: Option<f64>, sigma: Option<f64>) -> Options {
    Options {
        limits,
        start,
        multistart: MultiStart { starts: Some(starts), seed: 3, local: LocalSettings { max_iterations: 4, ..Default::default() } },
        constraints: Constraints { hand_pose: None, min_singular_value: sigma },
        base_accel_bound,
    }
}

proptest! {
    #![proptest_config(config(24))]

    #[test]
    fn optimize_release_never_panics(
        seed in 0u64..1000, n in 0usize..5, floating in any::<bool>(), pick in 0usize..16, cost in any::<u8>(),
        mass in hostile(150), accel in proptest::collection::vec(hostile(150), 6), starts in 0usize..3,
        start in proptest::option::of(vector(4)), limits in proptest::option::of(vector(4)),
        bound in proptest::option::of(hostile(150)), sigma in proptest::option::of(hostile(150)),
    ) {
        let model = model_of(seed, n, floating);
        let frame = frame_of(&model, pick);
        let Ok(payload) = Payload::point_mass(mass.abs()) else { return Ok(()) };
        let accel: [f64; 6] = accel.try_into().unwrap();
        // Resize the 4-entry draws to the model when they have the "right" length.
        let fit = |v: Vec<f64>| if v.len() == 4 { v.into_iter().cycle().take(n).collect() } else { v };
        let opts = small_options(starts, start.map(fit), limits.map(fit), bound, sigma);
        match optimize_release(&model, frame, &payload, accel, cost_of(cost), &opts, None) {
            Ok(r) => prop_assert_eq!(r.q.len(), n),
            Err(e) => check_error(&e),
        }
    }

    #[test]
    fn optimize_capture_never_panics(
        seed in 0u64..1000, n in 0usize..4, floating in any::<bool>(), pick in 0usize..16, objective in 0u8..4,
        position in proptest::collection::vec(hostile(150), 3), orientation in proptest::option::of(proptest::collection::vec(hostile(150), 9)),
        tolerance in hostile(150), approach in proptest::collection::vec(hostile(150), 3), decel in hostile(150), time in proptest::option::of(hostile(150)),
        starts in 0usize..3,
    ) {
        let model = model_of(seed, n, floating);
        let frame = frame_of(&model, pick);
        let target = Payload::point_mass(5.0).unwrap();
        let orientation = orientation.map(|o| [[o[0], o[1], o[2]], [o[3], o[4], o[5]], [o[6], o[7], o[8]]]);
        let capture = Capture {
            frame,
            target,
            grasp: HandPose { position: position.try_into().unwrap(), orientation, tolerance },
            approach: approach.try_into().unwrap(),
            deceleration: match time { None => Deceleration::Accel(decel), Some(t) => Deceleration::StopWithin { relative_velocity: decel, time: t } },
        };
        let objective = match objective {
            0 => CaptureObjective::EffectiveMass,
            1 => CaptureObjective::ImeLength,
            k => CaptureObjective::Torque(cost_of(k)),
        };
        let opts = small_options(starts, None, None, None, None);
        match optimize_capture(&model, &capture, objective, &opts, None) {
            Ok(r) => prop_assert_eq!(r.q.len(), n),
            Err(e) => check_error(&e),
        }
    }

    #[test]
    fn multi_start_with_an_observer_never_panics(
        seed in 0u64..1000, n in 0usize..4, floating in any::<bool>(), starts in 0usize..4, q0 in proptest::option::of(vector(3)),
        screen in 0usize..3, keep in 0usize..3, stop_at in 0usize..6,
    ) {
        let model = model_of(seed, n, floating);
        let frame = FrameId(model.frames().len() - 1);
        let Ok(task) = HandTask::new(&model, frame, Payload::point_mass(2.0).unwrap(), [0.1, 0.0, 0.0, 0.0, 0.0, 0.0]) else { return Ok(()) };
        let constraints = Constraints::default();
        let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
        let settings = MultiStart { starts: Some(starts), seed: 1, local: LocalSettings { max_iterations: 4, ..Default::default() } };
        let calls = std::sync::atomic::AtomicUsize::new(0);
        let observer = |_: Progress| {
            if calls.fetch_add(1, std::sync::atomic::Ordering::SeqCst) >= stop_at { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
        };
        let q0 = q0.map(|v| if v.len() == 3 { v.into_iter().cycle().take(n).collect::<Vec<_>>() } else { v });
        match multi_start_with(&outer, q0.as_deref(), &settings, &Screening { iterations: screen, keep, pool: 1 }, Some(&observer)) {
            Ok(r) => {
                prop_assert_eq!(r.results.len(), r.starts.len());
                prop_assert!(r.best < r.results.len());
            }
            Err(e) => check_error(&e),
        }
    }

    #[test]
    fn the_inner_problem_never_panics(
        seed in 0u64..1000, n in 0usize..5, floating in any::<bool>(), pick in 0usize..16, q in vector(4),
        limits in vector(4), accel in proptest::collection::vec(hostile(150), 6), cost in any::<u8>(),
    ) {
        let model = model_of(seed, n, floating);
        let frame = frame_of(&model, pick);
        let fit = |v: Vec<f64>| if v.len() == 4 { v.into_iter().cycle().take(n).collect::<Vec<_>>() } else { v };
        let (q, limits) = (fit(q), fit(limits));
        let accel: [f64; 6] = accel.try_into().unwrap();
        let task = match HandTask::new(&model, frame, Payload::point_mass(1.0).unwrap(), accel) {
            Ok(t) => t.with_limits(limits),
            Err(e) => {
                check_error(&e);
                return Ok(());
            }
        };
        let mut data = model.data();
        match torque_problem(&model, &mut data, &q, &task) {
            Ok(p) => match solve(&p, cost_of(cost)) {
                Ok(s) => prop_assert_eq!(s.tau.len(), n),
                Err(e) => check_error(&e),
            },
            Err(e) => check_error(&e),
        }
    }

    #[test]
    fn solve_never_panics_on_raw_problems(
        rows in 0usize..4, n in 0usize..4, entries in proptest::collection::vec(hostile(150), 40), cost in any::<u8>(), shape_off in 0usize..3,
    ) {
        // Matrices filled from `entries`, sometimes with mismatched sizes.
        let take = |k: usize, off: usize| -> Vec<f64> { entries.iter().cycle().skip(off).take(k).copied().collect() };
        let nb = if shape_off == 1 { rows + 1 } else { rows };
        let nl = if shape_off == 2 { n + 1 } else { n };
        let h = DMatrix::from_vec(n, n, take(n * n, 3));
        let h = &h * h.transpose() + DMatrix::identity(n, n);
        let p = TorqueProblem {
            a: DMatrix::from_vec(rows, n, take(rows * n, 0)),
            b: DVector::from_vec(take(nb, 5)),
            h,
            tau0: DVector::from_vec(take(n, 7)),
            limits: DVector::from_vec(take(nl, 11).into_iter().map(f64::abs).collect()),
            base_accel: None,
        };
        match solve(&p, cost_of(cost)) {
            Ok(s) => prop_assert_eq!(s.tau.len(), n),
            Err(e) => check_error(&e),
        }
    }
}
