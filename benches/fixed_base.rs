//! Fixed-base hot paths on the 7-DOF arm (7 revolute joints, 1 m / 10 kg links):
//! `cargo bench --bench fixed_base`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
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
}

criterion_group!(benches, bench);
criterion_main!(benches);
