//! The satellite of docs/theory.md §4.6 (`examples/models/sat7.urdf`: 1000 kg base, 7-DOF arm), free-flying
//! and with the same arm on a fixed base: `cargo bench --bench sat7`. Names as in the README's
//! table and issue 6 (`rnea/sat7_fixed`, …, `jstar_hstar/sat7`, `free_flying_derivatives/sat7`,
//! `effective_payload_derivatives/sat7`, `ime/sat7`).
//!
//! Every bench cycles through the same [`States::bench`] set (1024 seeded random states: joints
//! uniform within their ±3 rad limits, joint rates within their 1 rad/s limits, base twist and
//! accelerations uniform, ranges in `spacearm_testutil::states`), one state per iteration, so a
//! number is the mean over postures, not the cost of one posture. `benches/peers.rs` times the
//! same calls on the same states against dynibo.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use spacearm::capability::{ImeVariant, Task, TorqueLimits};
use spacearm::dynamics::{Payload, aba, crba, frame_jacobian, rnea};
use spacearm::prelude::*;
use spacearm::studies::release::payload_in_hand;
use spacearm_testutil::States;

const URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/models/sat7.urdf");

fn bench(c: &mut Criterion) {
    for (base, id) in [(Base::Fixed, "sat7_fixed"), (Base::Floating, "sat7_floating")] {
        let model = Model::from_urdf_file(URDF, base).unwrap();
        let mut data = model.data();
        let hand = model.frame_id("hand").unwrap();
        let s = States::bench(&model);
        let mut k = s.cycle();
        c.bench_function(&format!("rnea/{id}"), |b| {
            b.iter(|| {
                let i = k.next();
                rnea(&model, &mut data, black_box(s.q(i)), black_box(s.v(i)), black_box(s.a(i))).unwrap()[0]
            })
        });
        c.bench_function(&format!("crba/{id}"), |b| b.iter(|| crba(&model, &mut data, black_box(s.q(k.next()))).unwrap()[(0, 0)]));
        // Forward dynamics with random joint torques (zero base wrench: free flight).
        c.bench_function(&format!("aba/{id}"), |b| {
            b.iter(|| {
                let i = k.next();
                aba(&model, &mut data, black_box(s.q(i)), black_box(s.v(i)), black_box(s.tau(i))).unwrap()[0]
            })
        });
        c.bench_function(&format!("jacobian/{id}"), |b| b.iter(|| frame_jacobian(&model, &mut data, black_box(s.q(k.next())), hand).unwrap()[(0, 0)]));
    }

    let model = Model::from_urdf_file(URDF, Base::Floating).unwrap();
    let mut data = model.data();
    let hand = model.frame_id("hand").unwrap();
    let s = States::bench(&model);
    let mut k = s.cycle();
    // J*, H* (and R_h, K, M_c with them): one CRBA plus the Schur complement.
    c.bench_function("jstar_hstar/sat7", |b| {
        b.iter(|| spacearm::dynamics::jstar_hstar(&model, &mut data, black_box(s.q(k.next())), hand).unwrap().j_star[(0, 0)])
    });
    // Exact ∂J*/∂q, ∂H*/∂q, ∂K/∂q (docs/theory.md §4.3), and ∂(W·S)/∂q of the 100 kg payload from them.
    c.bench_function("free_flying_derivatives/sat7", |b| {
        b.iter(|| spacearm::dynamics::free_flying_derivatives(&model, &mut data, black_box(s.q(k.next())), hand).unwrap().dh_star()[0][(0, 0)])
    });
    let payload: Payload = payload_in_hand(100.0).unwrap();
    let mut dws = vec![nalgebra::Matrix6::zeros(); model.nq()];
    c.bench_function("effective_payload_derivatives/sat7", |b| {
        b.iter(|| {
            let d = spacearm::dynamics::free_flying_derivatives(&model, &mut data, black_box(s.q(k.next())), hand).unwrap();
            d.effective_payload_derivatives_into(&payload, &mut dws).unwrap();
            dws[0][(0, 0)]
        })
    });
    // The whole free-flying IME with the 100 kg payload (hand frame, docs/theory.md §4.3): J*, H*, W·S, Q*,
    // the ellipsoid and its SVD. States where the IME fails (a singular J*) are counted and removed
    // before timing, so the bench times successful calls only.
    let task = Task::new(hand).torque_limits(TorqueLimits::FromModel);
    let mut ws = spacearm::capability::ImeWorkspace::new(&model, &task).unwrap();
    let mut ok = s.clone();
    let dropped = ok.retain(|q, _, _| ws.ime(&model, &mut data, q, &payload, ImeVariant::Paper).is_ok());
    eprintln!("ime/sat7: {} states, {dropped} failing (singular) excluded", ok.len());
    let mut k = ok.cycle();
    c.bench_function("ime/sat7", |b| b.iter(|| ws.ime(&model, &mut data, black_box(ok.q(k.next())), &payload, ImeVariant::Paper).unwrap().semi_axes()[0]));
}

criterion_group!(benches, bench);
criterion_main!(benches);
