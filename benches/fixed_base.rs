//! Fixed-base hot paths on the 7-DOF arm (7 revolute joints, 1 m / 10 kg links):
//! `cargo bench --bench fixed_base`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use spacearm::capability::fixed_base::{Task, TorqueLimits, ime_at};
use spacearm::capability::{ImeVariant, TaskAxes};
use spacearm::dynamics::{crba, forward_kinematics, frame_jacobian, frame_jdot_qdot, rnea};
use spacearm::prelude::*;

fn bench(c: &mut Criterion) {
    let model = spacearm::models::arm_7dof(Base::Fixed);
    let mut data = model.data();
    let hand = model.frame_id("hand").unwrap();
    let q = [0.1, -0.4, 0.7, 1.1, -0.3, 0.5, 0.2];
    let v = [0.3, 0.1, -0.2, 0.4, -0.5, 0.6, 0.1];
    let a = [1.0, -0.5, 0.2, 0.3, 0.7, -0.1, 0.4];
    c.bench_function("fk/arm7_fixed", |b| b.iter(|| forward_kinematics(&model, &mut data, black_box(&q)).unwrap()));
    c.bench_function("jacobian/arm7_fixed", |b| b.iter(|| frame_jacobian(&model, &mut data, black_box(&q), hand).unwrap()[(0, 0)]));
    c.bench_function("jdot_qdot/arm7_fixed", |b| b.iter(|| frame_jdot_qdot(&model, &mut data, black_box(&q), black_box(&v), hand).unwrap()));
    c.bench_function("rnea/arm7_fixed", |b| b.iter(|| rnea(&model, &mut data, black_box(&q), black_box(&v), black_box(&a)).unwrap()[0]));
    c.bench_function("crba/arm7_fixed", |b| b.iter(|| crba(&model, &mut data, black_box(&q)).unwrap()[(0, 0)]));
    c.bench_function("aba/arm7_fixed", |b| b.iter(|| spacearm::dynamics::aba(&model, &mut data, black_box(&q), black_box(&v), black_box(&a)).unwrap()[0]));

    // The whole IME: J, M, C + G, J̇q̇ from the model, then Q, the ellipsoid and its SVD.
    let task = Task::new(hand).torque_limits(TorqueLimits::FromModel);
    // W = 100·I₆ at the hand (M_p = 100·I on any axes, as the old `PayloadInertia::Mass(100.0)`).
    let payload = spacearm::dynamics::Payload::new(100.0, nalgebra::Vector3::zeros(), nalgebra::Matrix3::identity() * 100.0).unwrap();
    let rest = [0.0; 7];
    c.bench_function("ime/arm7_fixed_6d", |b| {
        b.iter(|| ime_at(&model, &mut data, black_box(&q), &rest, &task, &payload, ImeVariant::Paper).unwrap().semi_axes()[0])
    });
    let task3 = task.clone().axes(TaskAxes::LINEAR);
    c.bench_function("ime/arm7_fixed_3d", |b| {
        b.iter(|| ime_at(&model, &mut data, black_box(&q), &rest, &task3, &payload, ImeVariant::Paper).unwrap().semi_axes()[0])
    });
    c.bench_function("ime_torque_optimal/arm7_fixed_3d", |b| {
        b.iter(|| ime_at(&model, &mut data, black_box(&q), &rest, &task3, &payload, ImeVariant::TorqueOptimal).unwrap().semi_axes()[0])
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
