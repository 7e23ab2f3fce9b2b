//! Issue 14 item 5's timings on the satellite (docs/theory.md §5), the 100 kg cube at 0.1 m/s²
//! along x with `σ_min(J*) ≥ 0.1`: `local/sat7` one local solve (composite Sℓ₁QP) from a
//! fixed generic posture, `release/sat7` the whole default `optimize_release` (64 starts,
//! screened), `release_pose/sat7` the release with the hand at a given position as well.
//! One core: `RAYON_NUM_THREADS=1 cargo bench -p spacearm-optimize --bench release`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Matrix3, Vector3};
use spacearm_dynamics::{ModelData, Payload};
use spacearm_model::Base;
use spacearm_optimize::{Constraints, HandPose, HandTask, LocalSettings, MultiStart, Options, OuterProblem, PostureObjective, TorqueCost, optimize_release};
use spacearm_testutil::sat7_with_hand;

const ACCEL: [f64; 6] = [0.1, 0.0, 0.0, 0.0, 0.0, 0.0];

fn bench(c: &mut Criterion) {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let payload = Payload::new(100.0, Vector3::new(0.0, 0.0, 0.25), Matrix3::from_diagonal_element(100.0 * 0.25 / 6.0)).unwrap();
    let task = HandTask::new(&model, hand, payload, ACCEL).unwrap();
    let constraints = Constraints { min_singular_value: Some(0.1), ..Constraints::default() };
    let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
    let mut data = model.data();
    let q = [0.3, -1.0, 0.2, 1.0, 0.1, 0.5, 0.0];
    let settings = LocalSettings::default();
    let mut group = c.benchmark_group("optimizer");
    group.sample_size(10);
    group.bench_function("local/sat7", |b| b.iter(|| outer.local_solve(&mut data, black_box(&q), &settings).unwrap().value));
    let options = Options { multistart: MultiStart::default(), constraints: constraints.clone(), ..Options::default() };
    group.bench_function("release/sat7", |b| b.iter(|| optimize_release(&model, hand, &payload, ACCEL, TorqueCost::SumAbs, &options, None).unwrap().cost));
    let pose = Options {
        constraints: Constraints { hand_pose: Some(HandPose { position: [3.5, 0.5, 1.0], orientation: None, tolerance: 1e-6 }), ..constraints.clone() },
        ..options.clone()
    };
    group.bench_function("release_pose/sat7", |b| b.iter(|| optimize_release(&model, hand, &payload, ACCEL, TorqueCost::SumAbs, &pose, None).unwrap().cost));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
