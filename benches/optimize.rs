//! The posture optimizer on the satellite (docs/theory.md §5): `cargo bench --bench optimize`.
//! `inner/sat7_*` one inner solve (a 1-D null space: the exact solver; `inner_clarabel/*` the
//! same problems by clarabel, for comparison), `local/sat7` one local SQP from a generic posture,
//! `multistart32/sat7` 32 starts (screened, the default), `multistart32_unscreened/sat7` without
//! screening.
//!
//! The per-posture benches (`inner/*`, `inner_clarabel/*`, `problem/sat7`) cycle through the
//! `spacearm_testutil::States::bench` set (1024 seeded random postures within the joint limits),
//! one per iteration: the torque problem of every posture is built before timing, and the postures
//! where building it or the timed solve fails (singular `J*`, infeasible torque limits) are counted
//! (printed) and removed first, per bench. `local/*` and `multistart*` are whole optimizations, not
//! per-posture calls: they keep their fixed start and seed.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use spacearm::optimize::{
    Constraints, HandTask, LocalSettings, MultiStart, OuterProblem, PostureObjective, Screening, TorqueCost, multi_start, multi_start_with, solve,
    solve_clarabel, torque_problem,
};
use spacearm::prelude::*;
use spacearm::studies::release::{ACCEL, payload_in_hand};
use spacearm_testutil::States;

const URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/models/sat7.urdf");

fn bench(c: &mut Criterion) {
    let model = Model::from_urdf_file(URDF, Base::Floating).unwrap();
    let mut data = model.data();
    let hand = model.frame_id("hand").unwrap();
    let task = HandTask::new(&model, hand, payload_in_hand(100.0).unwrap(), ACCEL).unwrap();
    let q = [0.3, -1.0, 0.2, 1.0, 0.1, 0.5, 0.0];
    let mut states = States::bench(&model);
    let dropped = states.retain(|q, _, _| torque_problem(&model, &mut data, q, &task).is_ok());
    eprintln!("problem/sat7: {} states, {dropped} failing excluded", states.len());
    let problems: Vec<_> = (0..states.len()).map(|i| torque_problem(&model, &mut data, states.q(i), &task).unwrap()).collect();
    for (id, cost, clarabel) in [
        ("inner/sat7_sum_abs", TorqueCost::SumAbs, false),
        ("inner/sat7_max_ratio", TorqueCost::MaxRatio, false),
        ("inner/sat7_weighted_squares", TorqueCost::WeightedSquares, false),
        ("inner_clarabel/sat7_sum_abs", TorqueCost::SumAbs, true),
    ] {
        let run = |p| if clarabel { solve_clarabel(p, cost) } else { solve(p, cost) };
        let ok: Vec<_> = problems.iter().filter(|p| run(p).is_ok()).collect();
        eprintln!("{id}: {} states, {} failing excluded", ok.len(), problems.len() - ok.len());
        let mut j = 0;
        c.bench_function(id, |b| {
            b.iter(|| {
                let p = ok[j];
                j = if j + 1 == ok.len() { 0 } else { j + 1 };
                run(black_box(p)).unwrap().cost
            })
        });
    }
    let mut k = states.cycle();
    c.bench_function("problem/sat7", |b| b.iter(|| torque_problem(&model, &mut data, black_box(states.q(k.next())), &task).unwrap().tau0[0]));

    let constraints = Constraints::default();
    let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
    let settings = LocalSettings::default();
    let mut group = c.benchmark_group("optimizer");
    group.sample_size(10);
    group.bench_function("local/sat7", |b| b.iter(|| outer.local_solve(&mut data, black_box(&q), &settings).unwrap().value));
    let ms = MultiStart { starts: Some(32), seed: 1, local: settings.clone() };
    group.bench_function("multistart32/sat7", |b| b.iter(|| multi_start(&outer, None, &ms, None).unwrap().best().value));
    group.bench_function("multistart32_unscreened/sat7", |b| b.iter(|| multi_start_with(&outer, None, &ms, &Screening::NONE, None).unwrap().best().value));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
