//! The free-flying capability path on the sat7 satellite (`examples/models/sat7.urdf`), split by
//! stage: `cargo bench -p spacearm-capability --bench free_flying_ime`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Matrix3, Vector3};
use spacearm_capability::free_flying::ime_at;
use spacearm_capability::{ImeVariant, ImeWorkspace, Task, TaskAxes, effective_payload_on_axes_into};
use spacearm_dynamics::{ModelData, Payload, effective_payload_of, free_flying, free_flying_terms, jstar_hstar};
use spacearm_model::{Base, Model};

fn bench(c: &mut Criterion) {
    let model = Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/models/sat7.urdf"), Base::Floating).unwrap();
    let hand = model.frame_id("hand").unwrap();
    let mut data = model.data();
    let q = [0.1, -0.9, 0.7, 1.1, -0.3, 0.5, 0.2];
    let payload = Payload::new(100.0, Vector3::new(0.0, 0.0, 0.25), Matrix3::identity() * 10.4).unwrap();
    c.bench_function("ff/jstar_hstar", |b| b.iter(|| jstar_hstar(&model, &mut data, black_box(&q), hand).unwrap().j_star[(0, 0)]));
    c.bench_function("ff/free_flying_terms", |b| b.iter(|| free_flying_terms(&model, &mut data, black_box(&q), hand).unwrap().k[(0, 0)]));
    c.bench_function("ff/free_flying", |b| b.iter(|| free_flying(&model, &mut data, black_box(&q), hand).unwrap().k[(0, 0)]));
    let ff = free_flying_terms(&model, &mut data, &q, hand).unwrap().clone();
    c.bench_function("ff/effective_payload_of", |b| b.iter(|| effective_payload_of(black_box(&ff), &payload).unwrap()[(0, 0)]));
    for (axes, name) in [(TaskAxes::ALL, "6d"), (TaskAxes::LINEAR, "3d")] {
        let task = Task::new(hand).axes(axes);
        let mut ws = ImeWorkspace::new(&model, &task).unwrap();
        c.bench_function(&format!("ime_workspace/{name}"), |b| {
            b.iter(|| ws.ime(&model, &mut data, black_box(&q), &payload, ImeVariant::Paper).unwrap().semi_axes()[0])
        });
        // The kernel alone (docs/theory.md §4.5 after J*, H*, W·S): Λ*, Q*, the index and the SVD of A.
        let mp = effective_payload_on_axes_into(&effective_payload_of(&ff, &payload).unwrap(), &axes).unwrap();
        c.bench_function(&format!("ime_kernel/{name}"), |b| b.iter(|| ws.solve(black_box(&ff), Some(&mp), ImeVariant::Paper).unwrap().semi_axes()[0]));
        c.bench_function(&format!("ime_workspace_torque_optimal/{name}"), |b| {
            b.iter(|| ws.ime(&model, &mut data, black_box(&q), &payload, ImeVariant::TorqueOptimal).unwrap().semi_axes()[0])
        });
        c.bench_function(&format!("mfe_workspace/{name}"), |b| b.iter(|| ws.mfe(&model, &mut data, black_box(&q), ImeVariant::Paper).unwrap().semi_axes()[0]));
        c.bench_function(&format!("dme_workspace/{name}"), |b| b.iter(|| ws.dme(&model, &mut data, black_box(&q), ImeVariant::Paper).unwrap().semi_axes()[0]));
        c.bench_function(&format!("ime_at/{name}"), |b| {
            b.iter(|| ime_at(&model, &mut data, black_box(&q), &task, &payload, ImeVariant::Paper).unwrap().semi_axes()[0])
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
