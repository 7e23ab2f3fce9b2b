//! The outer objective's exact gradient (analytic derivatives of the problem data and the
//! envelope theorem, docs/theory.md §5) against central differences of the objective VALUE — an
//! independent check (each value is a full inner solve), on the satellite at random postures,
//! for each torque cost and with a subset of task axes. `Σ|τ|` and `max |τᵢ|` are piecewise
//! smooth: components whose one-sided differences disagree (a kink within the step) are skipped,
//! and most must remain.

use nalgebra::{Matrix3, Vector3};
use spacearm_capability::TaskAxes;
use spacearm_dynamics::{ModelData, Payload};
use spacearm_model::{Base, Model};
use spacearm_optimize::{HandTask, PostureObjective, TorqueCost, joint_bounds, random_start};
use spacearm_testutil::sat7;

fn payload(mass: f64) -> Payload {
    Payload::new(mass, Vector3::new(0.0, 0.0, 0.25), Matrix3::from_diagonal_element(mass * 0.25 / 6.0)).unwrap()
}

/// `(checked, skipped at kinks)` over `count` random postures; panics on a mismatch.
fn check(model: &Model, task: &HandTask, cost: TorqueCost, count: usize) -> (usize, usize) {
    let mut data = model.data();
    let objective = PostureObjective::Torque(cost);
    let (lb, ub) = joint_bounds(model);
    let h = 1e-6;
    let (mut checked, mut kinks) = (0, 0);
    for i in 0..count {
        let q = random_start(99, i, &lb, &ub);
        let e = objective.evaluate(model, &mut data, &q, task).unwrap();
        if !e.value.is_finite() {
            continue;
        }
        let scale = 1.0 + e.gradient.amax();
        let mut qq = q.clone();
        for k in 0..q.len() {
            qq[k] = q[k] + h;
            let fp = objective.value_at(model, &mut data, &qq, task).unwrap();
            qq[k] = q[k] - h;
            let fm = objective.value_at(model, &mut data, &qq, task).unwrap();
            qq[k] = q[k];
            let (fwd, bwd) = ((fp - e.value) / h, (e.value - fm) / h);
            if !(fp.is_finite() && fm.is_finite()) || (fwd - bwd).abs() > 1e-3 * scale {
                kinks += 1;
                continue;
            }
            let central = (fp - fm) / (2.0 * h);
            let err = (central - e.gradient[k]).abs();
            assert!(err <= 1e-5 * scale, "{cost:?} posture {i} joint {k}: exact {} vs central {central} (error {err:.2e}, scale {scale:.3})", e.gradient[k]);
            checked += 1;
        }
    }
    (checked, kinks)
}

#[test]
fn exact_gradient_matches_central_differences_of_the_value() {
    let model = sat7(Base::Floating);
    let hand = model.frame_id("hand").unwrap();
    for (cost, axes, mass) in [
        (TorqueCost::SumAbs, TaskAxes::ALL, 100.0),
        (TorqueCost::MaxRatio, TaskAxes::ALL, 300.0),
        (TorqueCost::WeightedSquares, TaskAxes::ALL, 100.0),
        (TorqueCost::WeightedSquares, TaskAxes::LINEAR, 50.0),
        (TorqueCost::SumAbs, TaskAxes::LINEAR, 50.0),
    ] {
        let task = HandTask::new(&model, hand, payload(mass), [0.1, -0.03, 0.05, 0.02, 0.0, -0.01]).unwrap().with_axes(axes);
        let (checked, kinks) = check(&model, &task, cost, 40);
        assert!(checked >= 150 && kinks * 4 <= checked, "{cost:?} {axes:?}: {checked} components checked, {kinks} at kinks");
    }
}

#[test]
fn exact_gradient_matches_the_difference_envelope_formula() {
    let model = sat7(Base::Floating);
    let hand = model.frame_id("hand").unwrap();
    let task = HandTask::new(&model, hand, payload(100.0), [0.1, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
    let mut data = model.data();
    let (lb, ub) = joint_bounds(&model);
    let objective = PostureObjective::Torque(TorqueCost::SumAbs);
    for i in 0..30 {
        let q = random_start(7, i, &lb, &ub);
        let exact = objective.evaluate(&model, &mut data, &q, &task).unwrap();
        let diff = objective.difference_gradient(&model, &mut data, &q, &task).unwrap();
        let err = (&exact.gradient - &diff.gradient).amax();
        assert!(err <= 1e-4 * (1.0 + exact.gradient.amax()), "posture {i}: {err:.2e}");
    }
}
