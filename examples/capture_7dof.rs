//! Capturing a drifting satellite with the free-flying 7-DOF arm (docs/theory.md §5): a 100 kg target
//! approaches the hand at 0.05 m/s; the hand grasps it at a given pose and brakes it to rest in
//! 0.5 s (0.1 m/s²). The posture behind the grasp is chosen three ways — least torque `Σ|τᵢ|`,
//! least effective mass along the approach `dᵀ(W·S)d` (the impact the arm feels), longest IME
//! along the braking force — and each optimum is scored by all three.
//!
//! ```text
//! cargo run --release --example capture_7dof -- [--json] [--starts N]
//! cargo run --release --example capture_7dof -- --help    # every option with its default
//! ```

#[path = "common/cli.rs"]
mod cli;

use std::process::ExitCode;

use clap::Parser;
use cli::w;
use nalgebra::DVector;
use serde_json::json;
use spacearm::capability::free_flying::ime_at;
use spacearm::capability::{ImeVariant, Task, TorqueLimits};
use spacearm::dynamics::{ModelData, effective_payload_of, frame_placement, free_flying};
use spacearm::model::{Base, Model};
use spacearm::optimize::{Capture, CaptureObjective, Deceleration, HandPose, HandTask, MultiStart, Options, PostureResult, TorqueCost, solve, torque_problem};
use spacearm::studies::release::{SAT7_POSTURE_A, SAT7_POSTURE_B, payload_in_hand};

/// Relative velocity of the target toward the hand, m/s, and the time to stop it, s.
const APPROACH_SPEED: f64 = 0.05;
const STOP_TIME: f64 = 0.5;
const TARGET_MASS: f64 = 100.0;
/// The target moves along −x (toward the satellite), so the hand brakes it along +x.
const APPROACH: [f64; 3] = [-1.0, 0.0, 0.0];

struct Scores {
    sum_abs_tau: f64,
    effective_mass: f64,
    ime_along_brake: f64,
    max_torque_ratio: f64,
}

fn scores(model: &Model, task: &HandTask, q: &[f64]) -> Result<Scores, Box<dyn std::error::Error>> {
    let mut data = model.data();
    let p = torque_problem(model, &mut data, q, task)?;
    let s = solve(&p, TorqueCost::SumAbs)?;
    let tau = DVector::from_column_slice(&s.tau);
    let ff = free_flying(model, &mut data, q, task.frame)?;
    let ws = effective_payload_of(ff, &task.payload)?; // the hand-frame payload at this posture
    let e = ime_at(model, &mut data, q, &Task::new(task.frame).torque_limits(TorqueLimits::Given(task.limits.clone())), &task.payload, ImeVariant::Paper)?;
    Ok(Scores {
        sum_abs_tau: s.cost,
        effective_mass: ws[(0, 0)], // d = −x: dᵀ(W·S)d = (W·S)ₓₓ
        ime_along_brake: e.length_along(&DVector::from_vec(vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0]))?,
        max_torque_ratio: if s.is_solved() { tau.component_div(&p.limits).amax() } else { f64::INFINITY },
    })
}

/// Capturing a drifting satellite with the free-flying 7-DOF arm (docs/theory.md §5).
///
/// A 100 kg target approaches the hand at 0.05 m/s and is braked to rest in 0.5 s. The posture
/// behind the grasp is optimized for least torque Σ|τᵢ|, least effective mass along the
/// approach, and longest IME along the braking force; each optimum is scored by all three.
#[derive(Debug, Parser)]
#[command(name = cli::PROG)]
struct Args {
    #[command(flatten)]
    output: cli::Json,
    /// Random starts of the optimizer per objective, besides posture A (seeded, reproducible)
    #[arg(long, value_name = "N", default_value_t = 16, value_parser = cli::count, allow_negative_numbers = true)]
    starts: usize,
}

fn main() -> ExitCode {
    let args: Args = cli::parse();
    match run(args.output.json, args.starts) {
        Ok(text) => cli::emit(&text),
        Err(e) => cli::fail(e, 1),
    }
}

/// Runs the study and returns what to print: the tables, or with `json_out` one JSON object.
fn run(json_out: bool, starts: usize) -> Result<String, Box<dyn std::error::Error>> {
    let model = spacearm::models::sat7(Base::Floating);
    let hand = model.frame_id("hand")?;
    let mut data = model.data();
    // The grasp pose: where posture A (and B) holds the hand, pointing +x.
    let pose = frame_placement(&model, &mut data, &SAT7_POSTURE_A, hand)?;
    let r = pose.rot;
    let grasp = HandPose {
        position: [pose.trans.x, pose.trans.y, pose.trans.z],
        orientation: Some([[r[(0, 0)], r[(0, 1)], r[(0, 2)]], [r[(1, 0)], r[(1, 1)], r[(1, 2)]], [r[(2, 0)], r[(2, 1)], r[(2, 2)]]]),
        tolerance: 1e-6,
    };
    let target = payload_in_hand(TARGET_MASS)?;
    let capture = Capture {
        frame: hand,
        target,
        grasp,
        approach: APPROACH,
        deceleration: Deceleration::StopWithin { relative_velocity: APPROACH_SPEED, time: STOP_TIME },
    };
    let decel = APPROACH_SPEED / STOP_TIME;
    let task = HandTask::new(&model, hand, target, [decel, 0.0, 0.0, 0.0, 0.0, 0.0])?;
    let objectives = [
        ("torque Σ|τ|", CaptureObjective::Torque(TorqueCost::SumAbs)),
        ("effective mass", CaptureObjective::EffectiveMass),
        ("IME length", CaptureObjective::ImeLength),
    ];
    let bar = indicatif::ProgressBar::new((objectives.len() * (starts + 1)) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("capture: {bar:30} {pos}/{len} local solves {msg}").unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut results: Vec<(&str, PostureResult)> = Vec::new();
    for (k, (name, objective)) in objectives.iter().enumerate() {
        bar.set_message(name.to_string());
        let opts = Options { start: Some(SAT7_POSTURE_A.to_vec()), multistart: MultiStart { starts, seed: 11, ..Default::default() }, ..Default::default() };
        let per = starts + 1;
        let progress = |p: spacearm::optimize::Progress| {
            if p.stage == spacearm::optimize::multistart::Stage::Solving {
                bar.set_position((k * per + p.finished) as u64);
            }
            std::ops::ControlFlow::Continue(())
        };
        results.push((name, spacearm::optimize::optimize_capture(&model, &capture, *objective, &opts, Some(&progress))?));
    }
    bar.finish_and_clear();

    let mut rows = Vec::new();
    for (name, q) in
        [("posture A", SAT7_POSTURE_A.to_vec()), ("posture B", SAT7_POSTURE_B.to_vec())].into_iter().chain(results.iter().map(|(n, r)| (*n, r.q.clone())))
    {
        rows.push((name, q.clone(), scores(&model, &task, &q)?));
    }
    if json_out {
        let v: Vec<_> = rows
            .iter()
            .map(|(n, q, s)| json!({"posture": n, "q": q, "sum_abs_tau": s.sum_abs_tau, "effective_mass": s.effective_mass, "ime_along_brake": s.ime_along_brake, "max_torque_ratio": s.max_torque_ratio}))
            .collect();
        let opt: Vec<_> = results.iter().map(|(n, r)| json!({"objective": n, "result": r})).collect();
        return Ok(format!(
            "{}\n",
            serde_json::to_string_pretty(
                &json!({"target_mass": TARGET_MASS, "approach": APPROACH, "approach_speed": APPROACH_SPEED, "stop_time": STOP_TIME, "deceleration": decel, "grasp": capture.grasp, "rows": v, "optimized": opt})
            )?
        ));
    }
    let mut o = String::new();
    w!(
        o,
        "Capture (docs/theory.md §5): {TARGET_MASS} kg target approaching along {APPROACH:?} at {APPROACH_SPEED} m/s, stopped in {STOP_TIME} s ({decel} m/s²),"
    );
    w!(o, "grasped at ({:.3}, {:.3}, {:.3}) m with the hand pointing +x; sat7, torque limits 100 N·m", pose.trans.x, pose.trans.y, pose.trans.z);
    w!(o);
    w!(o, "  optimized for / posture   Σ|τ| [N·m]   dᵀ(W·S)d [kg]   IME along +x [N]   max|τ|/τ^lim   q [rad]");
    for (name, q, s) in &rows {
        let ql: Vec<String> = q.iter().map(|x| format!("{x:.3}")).collect();
        w!(o, "  {:22} {:12.3} {:15.3} {:18.3} {:14.2}   [{}]", name, s.sum_abs_tau, s.effective_mass, s.ime_along_brake, s.max_torque_ratio, ql.join(", "));
    }
    w!(o);
    for (name, r) in &results {
        w!(
            o,
            "  {name}: {:?}, {} starts, {} SQP iterations, {:.3} s; hand error {:.1e} m / {:.1e} rad; start (A) {:.3} → {:.3}",
            r.status,
            r.starts,
            r.iterations,
            r.wall_time_s,
            r.residuals.hand_position,
            r.residuals.hand_orientation,
            r.start_cost.unwrap_or(f64::NAN),
            r.cost
        );
    }
    Ok(o)
}
