//! Fixed-base hot paths on the 7-DOF arm (7 revolute joints, 1 m / 10 kg links):
//! `cargo bench --bench fixed_base`.
//!
//! Every bench cycles through the same [`States::bench`] set (1024 seeded random states: joints
//! uniform within their limits, else ±π; rates and accelerations uniform, ranges in
//! `spacearm_testutil::states`), one state per iteration, so a number is the mean over postures.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use spacearm::capability::fixed_base::{Task, TorqueLimits, ime_at};
use spacearm::capability::{ImeVariant, TaskAxes};
use spacearm::dynamics::{crba, forward_kinematics, frame_jacobian, frame_jdot_qdot, rnea};
use spacearm::prelude::*;
use spacearm_testutil::States;

fn bench(c: &mut Criterion) {
    let model = spacearm::models::arm_7dof(Base::Fixed);
    let mut data = model.data();
    let hand = model.frame_id("hand").unwrap();
    let s = States::bench(&model);
    let mut k = s.cycle();
    c.bench_function("fk/arm7_fixed", |b| b.iter(|| forward_kinematics(&model, &mut data, black_box(s.q(k.next()))).unwrap()));
    c.bench_function("jacobian/arm7_fixed", |b| b.iter(|| frame_jacobian(&model, &mut data, black_box(s.q(k.next())), hand).unwrap()[(0, 0)]));
    c.bench_function("jdot_qdot/arm7_fixed", |b| {
        b.iter(|| {
            let i = k.next();
            frame_jdot_qdot(&model, &mut data, black_box(s.q(i)), black_box(s.v(i)), hand).unwrap()
        })
    });
    c.bench_function("rnea/arm7_fixed", |b| {
        b.iter(|| {
            let i = k.next();
            rnea(&model, &mut data, black_box(s.q(i)), black_box(s.v(i)), black_box(s.a(i))).unwrap()[0]
        })
    });
    c.bench_function("crba/arm7_fixed", |b| b.iter(|| crba(&model, &mut data, black_box(s.q(k.next()))).unwrap()[(0, 0)]));
    c.bench_function("aba/arm7_fixed", |b| {
        b.iter(|| {
            let i = k.next();
            spacearm::dynamics::aba(&model, &mut data, black_box(s.q(i)), black_box(s.v(i)), black_box(s.tau(i))).unwrap()[0]
        })
    });

    // The whole IME: J, M, C + G, J̇q̇ from the model, then Q, the ellipsoid and its SVD.
    let task = Task::new(hand).torque_limits(TorqueLimits::FromModel);
    // W = 100·I₆ at the hand (M_p = 100·I on any axes, as the old `PayloadInertia::Mass(100.0)`).
    let payload = spacearm::dynamics::Payload::new(100.0, nalgebra::Vector3::zeros(), nalgebra::Matrix3::identity() * 100.0).unwrap();
    let rest = [0.0; 7];
    let task3 = task.clone().axes(TaskAxes::LINEAR);
    for (id, task, variant) in [
        ("ime/arm7_fixed_6d", &task, ImeVariant::Paper),
        ("ime/arm7_fixed_3d", &task3, ImeVariant::Paper),
        ("ime_torque_optimal/arm7_fixed_3d", &task3, ImeVariant::TorqueOptimal),
    ] {
        // Postures where the IME fails (singular Jacobian or mass matrix) are counted and removed
        // before timing: the bench times successful calls only.
        let mut ok = s.clone();
        let dropped = ok.retain(|q, _, _| ime_at(&model, &mut data, q, &rest, task, &payload, variant).is_ok());
        eprintln!("{id}: {} states, {dropped} failing (singular) excluded", ok.len());
        let mut k = ok.cycle();
        c.bench_function(id, |b| b.iter(|| ime_at(&model, &mut data, black_box(ok.q(k.next())), &rest, task, &payload, variant).unwrap().semi_axes()[0]));
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
