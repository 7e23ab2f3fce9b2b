//! A deterministic harness for instruction counts of one local solve (`valgrind --tool=callgrind`):
//! the problem of `benches/release.rs` (`local/sat7`: sat7, the 100 kg cube at 0.1 m/s² along x,
//! `σ_min(J*) ≥ 0.1`, Σ|τ|) from its fixed posture, `reps` times.
//! `cargo build --release -p spacearm-optimize --example local_count`, then
//! `valgrind --tool=callgrind target/release/examples/local_count 1` and `… 3`: the difference
//! over 2 is the count per solve; `callgrind_annotate` splits it by function.

use nalgebra::{Matrix3, Vector3};
use spacearm_dynamics::{ModelData, Payload};
use spacearm_model::Base;
use spacearm_optimize::{Constraints, HandTask, LocalSettings, OuterProblem, PostureObjective, TorqueCost};
use spacearm_testutil::sat7_with_hand;

fn main() {
    let reps: usize = std::env::args().nth(1).map_or(1, |r| r.parse().expect("reps: a count"));
    let (model, hand) = sat7_with_hand(Base::Floating);
    let payload = Payload::new(100.0, Vector3::new(0.0, 0.0, 0.25), Matrix3::from_diagonal_element(100.0 * 0.25 / 6.0)).expect("a valid cube");
    let task = HandTask::new(&model, hand, payload, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0]).expect("a valid task");
    let constraints = Constraints { min_singular_value: Some(0.1), ..Constraints::default() };
    let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
    let mut data = model.data();
    let q = [0.3, -1.0, 0.2, 1.0, 0.1, 0.5, 0.0];
    let settings = LocalSettings::default();
    let mut acc = 0.0;
    for _ in 0..reps {
        let r = outer.local_solve(&mut data, std::hint::black_box(&q), &settings).expect("the local solve runs");
        acc += r.value;
        if reps == 1 {
            println!("status {:?} iterations {} value {}", r.status, r.iterations, r.value);
        }
    }
    println!("{acc}");
}
