//! A deterministic harness for instruction counts (`valgrind --tool=callgrind`): the free-flying
//! IME kernel (or the whole IME, or `J*`, `H*`, `K` alone) on the 1024 `States::bench` states of
//! sat7, `reps` times. `cargo build --release -p spacearm-capability --example ime_count`, then
//! `valgrind --tool=callgrind target/release/examples/ime_count kernel6 1` and `… kernel6 3`:
//! the difference over 2 × 1024 is the count per call (setup cancels). `… kernel 1 N` and
//! `… jh 1 N` time the kernel and `J*`, `H*` on the `N`-joint `satellite_chain` (64 states).

use std::hint::black_box;

use nalgebra::{Matrix3, Vector3};
use spacearm_capability::{ImeVariant, ImeWorkspace, Task, TaskAxes, effective_payload_on_axes_into};
use spacearm_dynamics::{ModelData, Payload, effective_payload_of, free_flying_terms, jstar_hstar};
use spacearm_model::{Base, FrameId, Model};
use spacearm_testutil::{Fingerprint, States, satellite_chain};

fn main() {
    let mut args = std::env::args().skip(1);
    let mode = args.next().unwrap_or_else(|| "kernel6".into());
    let reps: usize = args.next().map_or(1, |r| r.parse().unwrap());
    // `chain_jh N`, `chain_kernel N`: the `N`-joint `satellite_chain` instead of sat7.
    let joints: Option<usize> = args.next().map(|n| n.parse().unwrap());
    let (model, hand) = match joints {
        Some(n) => satellite_chain(n, Base::Floating),
        None => (Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/models/sat7.urdf"), Base::Floating).unwrap(), FrameId(0)),
    };
    let hand = if joints.is_some() { hand } else { model.frame_id("hand").unwrap() };
    let mut data = model.data();
    let s = if joints.is_some() { States::random(&model, 64, 7) } else { States::bench(&model) };
    let payload = Payload::new(100.0, Vector3::new(0.0, 0.0, 0.25), Matrix3::identity() * 10.4).unwrap();
    let axes = if mode.ends_with('3') { TaskAxes::LINEAR } else { TaskAxes::ALL };
    let mut ws = ImeWorkspace::new(&model, &Task::new(hand).axes(axes)).unwrap();
    let ffs: Vec<_> = (0..s.len()).map(|i| free_flying_terms(&model, &mut data, s.q(i), hand).unwrap().clone()).collect();
    let mps: Vec<_> = ffs.iter().map(|ff| effective_payload_on_axes_into(&effective_payload_of(ff, &payload).unwrap(), &axes).unwrap()).collect();
    let mut acc = 0.0;
    // `IME_DIGEST=1`: print a digest of every bit of every ellipsoid (semi-axes, axes, index)
    // instead of the sum of the largest semi-axes, to check a change bit for bit.
    if std::env::var_os("IME_DIGEST").is_some() {
        let mut h = Fingerprint::new();
        for variant in [ImeVariant::Paper, ImeVariant::TorqueOptimal] {
            for i in 0..s.len() {
                let e = match mode.as_str() {
                    "kernel6" | "kernel3" | "kernel" => ws.solve(&ffs[i], Some(&mps[i]), variant).unwrap(),
                    _ => ws.ime(&model, &mut data, s.q(i), &payload, variant).unwrap(),
                };
                h.fs(e.semi_axes().iter().chain(e.axes().iter()).chain(e.center().iter()));
                h.f(e.index().unwrap_or(f64::NAN));
            }
        }
        println!("{:016x}", h.0);
        return;
    }
    for _ in 0..reps {
        for i in 0..s.len() {
            acc += match mode.as_str() {
                "kernel6" | "kernel3" => ws.solve(black_box(&ffs[i]), Some(&mps[i]), ImeVariant::Paper).unwrap().semi_axes()[0],
                "ime6" | "ime3" => ws.ime(&model, &mut data, black_box(s.q(i)), &payload, ImeVariant::Paper).unwrap().semi_axes()[0],
                "kernel" => ws.solve(black_box(&ffs[i]), Some(&mps[i]), ImeVariant::Paper).unwrap().semi_axes()[0],
                "jh" => jstar_hstar(&model, &mut data, black_box(s.q(i)), hand).unwrap().j_star[(0, 0)],
                "terms" => free_flying_terms(&model, &mut data, black_box(s.q(i)), hand).unwrap().k[(0, 0)],
                other => panic!("unknown mode {other}"),
            };
        }
    }
    println!("{acc}");
}
