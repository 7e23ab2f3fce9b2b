//! The free-flying capability path on the sat7 satellite (`examples/models/sat7.urdf`), split by
//! stage: `cargo bench -p spacearm-capability --bench free_flying_ime`.
//!
//! Every bench cycles through the same `spacearm_testutil::States::bench` set (1024 seeded random
//! joint postures, uniform within the ±3 rad limits), one state per iteration. The calls that can
//! fail on a posture (the ellipsoids: singular `J*`, `Λ*`) run on the states where they succeed:
//! the failing ones are counted (printed) and removed before timing, per bench. The kernel and
//! `effective_payload_of` benches take the `J*`, `H*`, `K` of each state, computed before timing.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Matrix3, Vector3};
use spacearm_capability::free_flying::ime_at;
use spacearm_capability::{ImeVariant, ImeWorkspace, Task, TaskAxes, effective_payload_on_axes_into};
use spacearm_dynamics::{ModelData, Payload, effective_payload_of, free_flying, free_flying_terms, jstar_hstar};
use spacearm_model::{Base, Model};
use spacearm_testutil::States;

/// The states of `s` where `ok(q)` holds, the others counted and reported.
fn passing(name: &str, s: &States, ok: impl FnMut(&[f64]) -> bool) -> States {
    let mut ok = ok;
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
    let mut k = s.cycle();
    let payload = Payload::new(100.0, Vector3::new(0.0, 0.0, 0.25), Matrix3::identity() * 10.4).unwrap();
    c.bench_function("ff/jstar_hstar", |b| b.iter(|| jstar_hstar(&model, &mut data, black_box(s.q(k.next())), hand).unwrap().j_star[(0, 0)]));
    c.bench_function("ff/free_flying_terms", |b| b.iter(|| free_flying_terms(&model, &mut data, black_box(s.q(k.next())), hand).unwrap().k[(0, 0)]));
    c.bench_function("ff/free_flying", |b| b.iter(|| free_flying(&model, &mut data, black_box(s.q(k.next())), hand).unwrap().k[(0, 0)]));
    let ffs: Vec<_> = (0..s.len()).map(|i| free_flying_terms(&model, &mut data, s.q(i), hand).unwrap().clone()).collect();
    c.bench_function("ff/effective_payload_of", |b| b.iter(|| effective_payload_of(black_box(&ffs[k.next()]), &payload).unwrap()[(0, 0)]));
    for (axes, name) in [(TaskAxes::ALL, "6d"), (TaskAxes::LINEAR, "3d")] {
        let task = Task::new(hand).axes(axes);
        let mut ws = ImeWorkspace::new(&model, &task).unwrap();
        let ok = passing(&format!("ime_workspace/{name}"), &s, |q| ws.ime(&model, &mut data, q, &payload, ImeVariant::Paper).is_ok());
        let mut k = ok.cycle();
        c.bench_function(&format!("ime_workspace/{name}"), |b| {
            b.iter(|| ws.ime(&model, &mut data, black_box(ok.q(k.next())), &payload, ImeVariant::Paper).unwrap().semi_axes()[0])
        });
        // The kernel alone (docs/theory.md §4.5 after J*, H*, W·S): Λ*, Q*, the index and the SVD of A,
        // on the terms of each state where it succeeds.
        let kernel_in: Vec<_> = ffs
            .iter()
            .map(|ff| (ff, effective_payload_on_axes_into(&effective_payload_of(ff, &payload).unwrap(), &axes).unwrap()))
            .filter(|(ff, mp)| ws.solve(ff, Some(mp), ImeVariant::Paper).is_ok())
            .collect();
        eprintln!("ime_kernel/{name}: {} states, {} failing (singular) excluded", kernel_in.len(), ffs.len() - kernel_in.len());
        let mut j = 0;
        c.bench_function(&format!("ime_kernel/{name}"), |b| {
            b.iter(|| {
                let (ff, mp) = &kernel_in[j];
                j = if j + 1 == kernel_in.len() { 0 } else { j + 1 };
                ws.solve(black_box(ff), Some(mp), ImeVariant::Paper).unwrap().semi_axes()[0]
            })
        });
        let ok = passing(&format!("ime_workspace_torque_optimal/{name}"), &s, |q| ws.ime(&model, &mut data, q, &payload, ImeVariant::TorqueOptimal).is_ok());
        let mut k = ok.cycle();
        c.bench_function(&format!("ime_workspace_torque_optimal/{name}"), |b| {
            b.iter(|| ws.ime(&model, &mut data, black_box(ok.q(k.next())), &payload, ImeVariant::TorqueOptimal).unwrap().semi_axes()[0])
        });
        let ok = passing(&format!("mfe_workspace/{name}"), &s, |q| ws.mfe(&model, &mut data, q, ImeVariant::Paper).is_ok());
        let mut k = ok.cycle();
        c.bench_function(&format!("mfe_workspace/{name}"), |b| {
            b.iter(|| ws.mfe(&model, &mut data, black_box(ok.q(k.next())), ImeVariant::Paper).unwrap().semi_axes()[0])
        });
        let ok = passing(&format!("dme_workspace/{name}"), &s, |q| ws.dme(&model, &mut data, q, ImeVariant::Paper).is_ok());
        let mut k = ok.cycle();
        c.bench_function(&format!("dme_workspace/{name}"), |b| {
            b.iter(|| ws.dme(&model, &mut data, black_box(ok.q(k.next())), ImeVariant::Paper).unwrap().semi_axes()[0])
        });
        let ok = passing(&format!("ime_at/{name}"), &s, |q| ime_at(&model, &mut data, q, &task, &payload, ImeVariant::Paper).is_ok());
        let mut k = ok.cycle();
        c.bench_function(&format!("ime_at/{name}"), |b| {
            b.iter(|| ime_at(&model, &mut data, black_box(ok.q(k.next())), &task, &payload, ImeVariant::Paper).unwrap().semi_axes()[0])
        });
    }
}

/// Growth with the number of joints: `J*`, `H*` and the IME kernel (6-D, on the `J*`, `H*`,
/// `W·S` of each state) on `spacearm_testutil::satellite_chain(n)`, 64 random states each.
fn chains(c: &mut Criterion) {
    let payload = Payload::new(100.0, Vector3::new(0.0, 0.0, 0.25), Matrix3::identity() * 10.4).unwrap();
    for n in [7, 14, 28, 56, 112] {
        let (model, hand) = spacearm_testutil::satellite_chain(n, Base::Floating);
        let mut data = model.data();
        let s = States::random(&model, 64, n as u64);
        let mut k = s.cycle();
        c.bench_function(&format!("chain/jstar_hstar/{n}"), |b| {
            b.iter(|| jstar_hstar(&model, &mut data, black_box(s.q(k.next())), hand).unwrap().j_star[(0, 0)])
        });
        let mut ws = ImeWorkspace::new(&model, &Task::new(hand)).unwrap();
        let kernel_in: Vec<_> = (0..s.len())
            .map(|i| free_flying_terms(&model, &mut data, s.q(i), hand).unwrap().clone())
            .map(|ff| {
                let mp = effective_payload_on_axes_into(&effective_payload_of(&ff, &payload).unwrap(), &TaskAxes::ALL).unwrap();
                (ff, mp)
            })
            .filter(|(ff, mp)| ws.solve(ff, Some(mp), ImeVariant::Paper).is_ok())
            .collect();
        let mut j = 0;
        c.bench_function(&format!("chain/ime_kernel/{n}"), |b| {
            b.iter(|| {
                let (ff, mp) = &kernel_in[j];
                j = if j + 1 == kernel_in.len() { 0 } else { j + 1 };
                ws.solve(black_box(ff), Some(mp), ImeVariant::Paper).unwrap().semi_axes()[0]
            })
        });
    }
}

criterion_group!(benches, bench, chains);
criterion_main!(benches);
