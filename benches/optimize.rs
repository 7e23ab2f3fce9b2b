//! The posture optimizer on the satellite (docs/theory.md §5): `cargo bench --bench optimize`.
//! `inner/sat7_*` one inner solve (a 1-D null space: the exact solver; `inner_clarabel/*` the
//! same problems by clarabel, for comparison), `local/sat7` one local SQP from a generic posture,
//! `multistart32/sat7` 32 starts (screened, the default), `multistart32_unscreened/sat7` without
//! screening.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use spacearm::optimize::{
    Constraints, HandTask, LocalSettings, MultiStart, OuterProblem, PostureObjective, Screening, TorqueCost, multi_start, multi_start_with, solve,
    solve_clarabel, torque_problem,
};
use spacearm::prelude::*;
use spacearm::studies::release::{ACCEL, payload_in_hand};

const URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/models/sat7.urdf");

fn bench(c: &mut Criterion) {
    let model = Model::from_urdf_file(URDF, Base::Floating).unwrap();
    let mut data = model.data();
    let hand = model.frame_id("hand").unwrap();
    let task = HandTask::new(&model, hand, payload_in_hand(100.0).unwrap(), ACCEL).unwrap();
    let q = [0.3, -1.0, 0.2, 1.0, 0.1, 0.5, 0.0];
    let p = torque_problem(&model, &mut data, &q, &task).unwrap();
    c.bench_function("inner/sat7_sum_abs", |b| b.iter(|| solve(black_box(&p), TorqueCost::SumAbs).unwrap().cost));
    c.bench_function("inner/sat7_max_ratio", |b| b.iter(|| solve(black_box(&p), TorqueCost::MaxRatio).unwrap().cost));
    c.bench_function("inner/sat7_weighted_squares", |b| b.iter(|| solve(black_box(&p), TorqueCost::WeightedSquares).unwrap().cost));
    c.bench_function("inner_clarabel/sat7_sum_abs", |b| b.iter(|| solve_clarabel(black_box(&p), TorqueCost::SumAbs).unwrap().cost));
    c.bench_function("problem/sat7", |b| b.iter(|| torque_problem(&model, &mut data, black_box(&q), &task).unwrap().tau0[0]));

    let constraints = Constraints::default();
    let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
    let settings = LocalSettings::default();
    let mut group = c.benchmark_group("optimizer");
    group.sample_size(10);
    group.bench_function("local/sat7", |b| b.iter(|| outer.local_solve(&mut data, black_box(&q), &settings).unwrap().value));
    let ms = MultiStart { starts: 32, seed: 1, local: settings.clone() };
    group.bench_function("multistart32/sat7", |b| b.iter(|| multi_start(&outer, None, &ms, None).unwrap().best().value));
    group.bench_function("multistart32_unscreened/sat7", |b| b.iter(|| multi_start_with(&outer, None, &ms, &Screening::NONE, None).unwrap().best().value));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
