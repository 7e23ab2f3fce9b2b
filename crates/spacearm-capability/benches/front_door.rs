//! The front door ([`CapabilityWorkspace`]) against the kernel behind it ([`ImeWorkspace`]) in the
//! same run, on the sat7 satellite (`examples/models/sat7.urdf`; floating, and with its bus fixed
//! for the fixed-base path), plus the parallel batch:
//! `cargo bench -p spacearm-capability --bench front_door`.
//!
//! `front_door/kernel/*` is the `ime_workspace` bench of `free_flying_ime.rs` (same posture,
//! payload and task) under another name, so the two rows of one run compare directly.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Matrix3, Vector3};
use spacearm_capability::{BatchOptions, CapabilityRequest, CapabilityWorkspace, EllipsoidBatch, ImeVariant, ImeWorkspace, Task, TaskAxes, TorqueLimits};
use spacearm_dynamics::{ModelData, Payload};
use spacearm_model::{Base, Model};

fn bench(c: &mut Criterion) {
    let model = Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/models/sat7.urdf"), Base::Floating).unwrap();
    let hand = model.frame_id("hand").unwrap();
    let mut data = model.data();
    let q = [0.1, -0.9, 0.7, 1.1, -0.3, 0.5, 0.2];
    let payload = Payload::new(100.0, Vector3::new(0.0, 0.0, 0.25), Matrix3::identity() * 10.4).unwrap();
    for (axes, name) in [(TaskAxes::ALL, "6d"), (TaskAxes::LINEAR, "3d")] {
        let task = Task::new(hand).axes(axes);
        let mut kernel = ImeWorkspace::new(&model, &task).unwrap();
        c.bench_function(&format!("front_door/kernel/ime_{name}"), |b| {
            b.iter(|| kernel.ime(&model, &mut data, black_box(&q), &payload, ImeVariant::Paper).unwrap().semi_axes()[0])
        });
        for (request, set) in [
            (CapabilityRequest::ime(task.clone(), payload), "ime"),
            (CapabilityRequest::mfe(task.clone()), "mfe"),
            (CapabilityRequest::dme(task.clone()), "dme"),
        ] {
            let mut ws = CapabilityWorkspace::new(&model, &request).unwrap();
            c.bench_function(&format!("front_door/free_flying/{set}_{name}"), |b| {
                b.iter(|| ws.evaluate(&model, &mut data, black_box(&q)).unwrap().semi_axes()[0])
            });
        }
    }

    // The batch: 4096 postures, every core.
    let k = 4096;
    let qs: Vec<f64> = (0..k * 7).map(|i| ((i as f64) * 0.618_033_988_75).sin() * 2.5).collect();
    let ws = CapabilityWorkspace::new(&model, &CapabilityRequest::ime(Task::new(hand), payload)).unwrap();
    let mut out = EllipsoidBatch::default();
    let mut group = c.benchmark_group("front_door/batch");
    group.sample_size(20);
    group.bench_function("ime_6d_4096", |b| {
        b.iter(|| {
            let _ = ws.evaluate_batch_into(&model, &data, black_box(&qs), &mut out, BatchOptions::default(), || false);
            out.semi_axes[0]
        })
    });
    group.finish();

    // Fixed base: the generic path behind the same door.
    let arm = Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/models/sat7.urdf"), Base::Fixed).unwrap();
    let arm_hand = arm.frame_id("hand").unwrap();
    let mut arm_data = arm.data();
    let task = Task::new(arm_hand).axes(TaskAxes::LINEAR).torque_limits(TorqueLimits::FromModel);
    let mut ws = CapabilityWorkspace::new(&arm, &CapabilityRequest::ime(task, payload)).unwrap();
    c.bench_function("front_door/fixed/ime_3d", |b| b.iter(|| ws.evaluate(&arm, &mut arm_data, black_box(&q)).unwrap().semi_axes()[0]));
}

criterion_group!(benches, bench);
criterion_main!(benches);
