//! The satellite of docs/theory.md §4.6 (`examples/models/sat7.urdf`: 1000 kg base, 7-DOF arm), free-flying
//! and with the same arm on a fixed base: `cargo bench --bench sat7`. Names as in the README's
//! table and issue 6 (`rnea/sat7_fixed`, …, `jstar_hstar/sat7`, `ime/sat7`).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use spacearm::capability::{ImeVariant, Task, TorqueLimits};
use spacearm::dynamics::{Payload, aba, crba, frame_jacobian, rnea};
use spacearm::prelude::*;
use spacearm::studies::release::payload_in_hand;

const URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/models/sat7.urdf");

fn bench(c: &mut Criterion) {
    // A generic posture (not A/B: no zero angles) and state.
    let q = [0.1, -0.9, 0.7, 1.1, -0.3, 0.5, 0.2];
    let v7 = [0.3, 0.1, -0.2, 0.4, -0.5, 0.6, 0.1];
    let a7 = [1.0, -0.5, 0.2, 0.3, 0.7, -0.1, 0.4];
    for (base, id) in [(Base::Fixed, "sat7_fixed"), (Base::Floating, "sat7_floating")] {
        let model = Model::from_urdf_file(URDF, base).unwrap();
        let mut data = model.data();
        let hand = model.frame_id("hand").unwrap();
        let nb = model.base_dofs();
        let v: Vec<f64> = [0.05, -0.02, 0.03, 0.01, 0.02, -0.01][..nb].iter().chain(&v7).copied().collect();
        let a: Vec<f64> = [0.1, 0.2, -0.1, 0.05, -0.02, 0.03][..nb].iter().chain(&a7).copied().collect();
        c.bench_function(&format!("rnea/{id}"), |b| b.iter(|| rnea(&model, &mut data, black_box(&q), black_box(&v), black_box(&a)).unwrap()[0]));
        c.bench_function(&format!("crba/{id}"), |b| b.iter(|| crba(&model, &mut data, black_box(&q)).unwrap()[(0, 0)]));
        c.bench_function(&format!("aba/{id}"), |b| b.iter(|| aba(&model, &mut data, black_box(&q), black_box(&v), black_box(&a)).unwrap()[0]));
        c.bench_function(&format!("jacobian/{id}"), |b| b.iter(|| frame_jacobian(&model, &mut data, black_box(&q), hand).unwrap()[(0, 0)]));
    }

    let model = Model::from_urdf_file(URDF, Base::Floating).unwrap();
    let mut data = model.data();
    let hand = model.frame_id("hand").unwrap();
    // J*, H* (and R_h, K, M_c with them): one CRBA plus the Schur complement.
    c.bench_function("jstar_hstar/sat7", |b| b.iter(|| spacearm::dynamics::jstar_hstar(&model, &mut data, black_box(&q), hand).unwrap().j_star[(0, 0)]));
    // The whole free-flying IME with the 100 kg payload (hand frame, docs/theory.md §4.3): J*, H*, W·S, Q*,
    // the ellipsoid and its SVD.
    let payload: Payload = payload_in_hand(100.0).unwrap();
    let task = Task::new(hand).torque_limits(TorqueLimits::FromModel);
    let mut ws = spacearm::capability::ImeWorkspace::new(&model, &task).unwrap();
    c.bench_function("ime/sat7", |b| b.iter(|| ws.ime(&model, &mut data, black_box(&q), &payload, ImeVariant::Paper).unwrap().semi_axes()[0]));
}

criterion_group!(benches, bench);
criterion_main!(benches);
