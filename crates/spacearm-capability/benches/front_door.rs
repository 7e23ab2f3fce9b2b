//! The front door ([`CapabilityWorkspace`]) against the kernel behind it ([`ImeWorkspace`]) in the
//! same run, on the sat7 satellite (`examples/models/sat7.urdf`; floating, and with its bus fixed
//! for the fixed-base path), plus the parallel batch:
//! `cargo bench -p spacearm-capability --bench front_door`.
//!
//! `front_door/kernel/*` is the `ime_workspace` bench of `free_flying_ime.rs` (same states,
//! payload and task) under another name, so the two rows of one run compare directly.
//!
//! Every single-posture bench cycles through the `spacearm_testutil::States::bench` set (1024
//! seeded random postures within the joint limits), one per iteration; the postures where a call
//! fails (a singular `J*` or Jacobian) are counted (printed) and removed before timing, per bench.
//! The batch takes 4096 random postures of another seed.
//!
//! `front_door/free_flying/ime_zonotope_*` and `ime_box_section_*`: the exact polytope of the
//! same IME request (`evaluate_polytope_into`, the kernel's route: the forward zonotope, the
//! paper's box section) with its vertices and half-spaces, from `q`; `*_generic` the same set by
//! `evaluate_polytope` (the generic path).
//!
//! `front_door/fixed/*_kernel` against `*_generic`: the fixed-base kernel (sat7 with its bus
//! fixed, gravity, 2000 N·m limits, at rest) and the generic path, the IME ellipsoid (6-D, 3-D)
//! and the 3-D force polytope, IME box section and IME zonotope.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Matrix3, Vector3};
use spacearm_capability::{BatchOptions, CapabilityRequest, CapabilityWorkspace, EllipsoidBatch, ImeVariant, ImeWorkspace, Task, TaskAxes, TorqueLimits};
use spacearm_dynamics::{ModelData, Payload};
use spacearm_model::{Base, Model};
use spacearm_testutil::States;

/// The states of `s` where `ok(q)` holds, the others counted and reported.
fn passing(name: &str, s: &States, mut ok: impl FnMut(&[f64]) -> bool) -> States {
    let mut kept = s.clone();
    let dropped = kept.retain(|q, _, _| ok(q));
    eprintln!("{name}: {} states, {dropped} failing (singular) excluded", kept.len());
    kept
}

fn bench(c: &mut Criterion) {
    let model = Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/models/sat7.urdf"), Base::Floating).unwrap();
    let hand = model.frame_id("hand").unwrap();
    let mut data = model.data();
    let s = States::bench(&model);
    let payload = Payload::new(100.0, Vector3::new(0.0, 0.0, 0.25), Matrix3::identity() * 10.4).unwrap();
    for (axes, name) in [(TaskAxes::ALL, "6d"), (TaskAxes::LINEAR, "3d")] {
        let task = Task::new(hand).axes(axes);
        let mut kernel = ImeWorkspace::new(&model, &task).unwrap();
        let ok = passing(&format!("front_door/kernel/ime_{name}"), &s, |q| kernel.ime(&model, &mut data, q, &payload, ImeVariant::Paper).is_ok());
        let mut k = ok.cycle();
        c.bench_function(&format!("front_door/kernel/ime_{name}"), |b| {
            b.iter(|| kernel.ime(&model, &mut data, black_box(ok.q(k.next())), &payload, ImeVariant::Paper).unwrap().semi_axes()[0])
        });
        for (request, set) in [
            (CapabilityRequest::ime(task.clone(), payload), "ime"),
            (CapabilityRequest::mfe(task.clone()), "mfe"),
            (CapabilityRequest::dme(task.clone()), "dme"),
        ] {
            let mut ws = CapabilityWorkspace::new(&model, &request).unwrap();
            let id = format!("front_door/free_flying/{set}_{name}");
            let ok = passing(&id, &s, |q| ws.evaluate(&model, &mut data, q).is_ok());
            let mut k = ok.cycle();
            c.bench_function(&id, |b| b.iter(|| ws.evaluate(&model, &mut data, black_box(ok.q(k.next()))).unwrap().semi_axes()[0]));
        }
        // The exact sets of the same IME request (docs/theory.md §7): the forward zonotope
        // (torque-optimal) and the box section (paper), J*, H*, W·S included.
        for (variant, shape) in [(ImeVariant::TorqueOptimal, "zonotope"), (ImeVariant::Paper, "box_section")] {
            let mut ws = CapabilityWorkspace::new(&model, &CapabilityRequest::ime(task.clone(), payload).variant(variant)).unwrap();
            let id = format!("front_door/free_flying/ime_{shape}_{name}");
            let ok = passing(&id, &s, |q| ws.evaluate_polytope_into(&model, &mut data, q).is_ok());
            let mut k = ok.cycle();
            c.bench_function(&id, |b| b.iter(|| ws.evaluate_polytope_into(&model, &mut data, black_box(ok.q(k.next()))).unwrap().vertices().nrows()));
            // The generic path (`J*`, `H*`, `W·S` through `ImeTerms`), the kernel's reference.
            let generic = format!("front_door/free_flying/ime_{shape}_{name}_generic");
            let mut k = ok.cycle();
            c.bench_function(&generic, |b| b.iter(|| ws.evaluate_polytope(&model, &mut data, black_box(ok.q(k.next()))).unwrap().vertices().nrows()));
        }
    }

    // The batch: 4096 postures, every core.
    let k = 4096;
    let batch = States::random(&model, k, 4096);
    let qs: Vec<f64> = (0..k).flat_map(|i| batch.q(i).iter().copied()).collect();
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
    let ok = passing("front_door/fixed/ime_3d", &States::bench(&arm), |q| ws.evaluate(&arm, &mut arm_data, q).is_ok());
    let mut k = ok.cycle();
    c.bench_function("front_door/fixed/ime_3d", |b| b.iter(|| ws.evaluate(&arm, &mut arm_data, black_box(ok.q(k.next()))).unwrap().semi_axes()[0]));

    // Fixed base, limits of 2000 N·m (the sets mostly non-empty under gravity), at rest: the
    // kernel (`evaluate`, `evaluate_polytope_into`) and the generic path it is tested against
    // (`fixed_base::ime_at`, `evaluate_polytope`) on the same states.
    let limits = TorqueLimits::Given(vec![2000.0; 7]);
    for (axes, name) in [(TaskAxes::ALL, "6d"), (TaskAxes::LINEAR, "3d")] {
        let task = Task::new(arm_hand).axes(axes).torque_limits(limits.clone());
        let request = CapabilityRequest::ime(task.clone(), payload);
        let mut ws = CapabilityWorkspace::new(&arm, &request).unwrap();
        let id = format!("front_door/fixed/ime_{name}_kernel");
        let ok = passing(&id, &States::bench(&arm), |q| ws.evaluate(&arm, &mut arm_data, q).is_ok());
        let mut k = ok.cycle();
        c.bench_function(&id, |b| b.iter(|| ws.evaluate(&arm, &mut arm_data, black_box(ok.q(k.next()))).unwrap().semi_axes()[0]));
        let mut k = ok.cycle();
        let zeros = vec![0.0; 7];
        c.bench_function(&format!("front_door/fixed/ime_{name}_generic"), |b| {
            b.iter(|| {
                spacearm_capability::fixed_base::ime_at(&arm, &mut arm_data, black_box(ok.q(k.next())), &zeros, &task, &payload, ImeVariant::Paper)
                    .unwrap()
                    .semi_axes()[0]
            })
        });
    }
    // The exact 3-D sets: the force polytope (static MFE box section), the IME's box section and zonotope.
    let task = Task::new(arm_hand).axes(TaskAxes::LINEAR).torque_limits(limits);
    for (request, shape) in [
        (CapabilityRequest::mfe(task.clone()), "force_polytope_3d"),
        (CapabilityRequest::ime(task.clone(), payload), "ime_box_section_3d"),
        (CapabilityRequest::ime(task.clone(), payload).variant(ImeVariant::TorqueOptimal), "ime_zonotope_3d"),
    ] {
        let mut ws = CapabilityWorkspace::new(&arm, &request).unwrap();
        let id = format!("front_door/fixed/{shape}");
        let ok = passing(&id, &States::bench(&arm), |q| ws.evaluate_polytope_into(&arm, &mut arm_data, q).is_ok());
        let mut k = ok.cycle();
        c.bench_function(&format!("{id}_kernel"), |b| {
            b.iter(|| ws.evaluate_polytope_into(&arm, &mut arm_data, black_box(ok.q(k.next()))).unwrap().vertices().nrows())
        });
        let mut k = ok.cycle();
        c.bench_function(&format!("{id}_generic"), |b| {
            b.iter(|| ws.evaluate_polytope(&arm, &mut arm_data, black_box(ok.q(k.next()))).unwrap().vertices().nrows())
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
