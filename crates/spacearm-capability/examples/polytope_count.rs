//! A deterministic harness for instruction counts (`valgrind --tool=callgrind`) of the exact IME
//! polytopes through the front door (`CapabilityWorkspace::evaluate_polytope_into`) on the 1024
//! `States::bench` states of free-flying sat7, `reps` times:
//! `cargo build --release -p spacearm-capability --example polytope_count`, then
//! `valgrind --tool=callgrind target/release/examples/polytope_count zonotope6 1` and `… 3`:
//! the difference over 2 × 1024 is the count per call (setup cancels). Modes: `zonotope6`,
//! `zonotope3` (torque-optimal: the forward zonotope), `section6`, `section3` (paper: the box
//! section). States where the call fails (singular `J*`) are skipped in every repetition alike.

use std::hint::black_box;

use nalgebra::{Matrix3, Vector3};
use spacearm_capability::{CapabilityRequest, CapabilityWorkspace, ImeVariant, Task, TaskAxes};
use spacearm_dynamics::{ModelData, Payload};
use spacearm_model::{Base, Model};
use spacearm_testutil::States;

fn main() {
    let mut args = std::env::args().skip(1);
    let mode = args.next().unwrap_or_else(|| "zonotope6".into());
    let reps: usize = args.next().map_or(1, |r| r.parse().unwrap());
    let model = Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/models/sat7.urdf"), Base::Floating).unwrap();
    let hand = model.frame_id("hand").unwrap();
    let mut data = model.data();
    let s = States::bench(&model);
    let payload = Payload::new(100.0, Vector3::new(0.0, 0.0, 0.25), Matrix3::identity() * 10.4).unwrap();
    let axes = if mode.ends_with('3') { TaskAxes::LINEAR } else { TaskAxes::ALL };
    let variant = if mode.starts_with("section") { ImeVariant::Paper } else { ImeVariant::TorqueOptimal };
    let request = CapabilityRequest::ime(Task::new(hand).axes(axes), payload).variant(variant);
    let mut ws = CapabilityWorkspace::new(&model, &request).unwrap();
    // PER_STATE=1 prints `state vertices facets volume` per call; DUMP=i (or `all`) prints the
    // vertices (`V`) and half-spaces (`H a b`) of state i, for checks against an external hull.
    let per_state = std::env::var_os("PER_STATE").is_some();
    let dump = std::env::var("DUMP").ok();
    let dumps = |i: usize| dump.as_deref().is_some_and(|d| d == "all" || d.parse::<usize>().ok() == Some(i));
    let (mut acc, mut failed) = (0usize, 0usize);
    for _ in 0..reps {
        for i in 0..s.len() {
            match ws.evaluate_polytope_into(&model, &mut data, black_box(s.q(i))) {
                Ok(p) => {
                    acc += p.vertices().nrows();
                    if per_state {
                        println!("{i} {} {} {:.12e}", p.vertices().nrows(), p.halfspaces().0.nrows(), p.volume());
                    }
                    if dumps(i) {
                        println!("S {i}");
                        for v in p.vertices().row_iter() {
                            println!("V {:?}", v.iter().collect::<Vec<_>>());
                        }
                        let (a, b) = p.halfspaces();
                        for (r, row) in a.row_iter().enumerate() {
                            println!("H {:?} {:?}", row.iter().collect::<Vec<_>>(), b[r]);
                        }
                    }
                }
                Err(_) => failed += 1,
            }
        }
    }
    println!("{acc} vertices in all, {failed} failed calls");
}
