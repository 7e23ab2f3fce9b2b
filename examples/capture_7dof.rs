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
use nalgebra::{UnitQuaternion, Vector3, Vector6};
use serde_json::{Value, json};
use spacearm::capability::free_flying::ime_at;
use spacearm::capability::{ImeVariant, Task, TorqueLimits};
use spacearm::dynamics::{Grasp, ModelData, Payload, Simulator, State, Target, effective_payload_of, frame_placement, free_flying};
use spacearm::model::{Base, Model};
use spacearm::optimize::{Capture, CaptureObjective, Deceleration, HandPose, HandTask, MultiStart, Options, PostureResult, TorqueCost, solve, torque_problem};
use spacearm::studies::release::{SAT7_POSTURE_A, SAT7_POSTURE_B, payload_in_hand};

/// Relative velocity of the target toward the hand, m/s, and the time to stop it, s.
const APPROACH_SPEED: f64 = 0.05;
const STOP_TIME: f64 = 0.5;
const TARGET_MASS: f64 = 100.0;
/// The target moves along −x (toward the satellite), so the hand brakes it along +x.
const APPROACH: [f64; 3] = [-1.0, 0.0, 0.0];

/// What the capture impact does at one posture (docs/theory.md §6.1): the target, at rest
/// relative to nothing but drifting at `APPROACH_SPEED` along `APPROACH`, is grasped by the
/// hand of the robot at rest at `q` (joints free), then the whole drifts for `STOP_TIME`
/// with zero joint torques.
struct Impact {
    /// Wrench of the target on the hand at the grasp, world axes, at the hand point (N·s, N·m·s).
    impulse: Vector6<f64>,
    /// Base twist `[v; ω]` right after the grasp (base frame, the model's convention).
    base_twist_after: Vector6<f64>,
    joint_rates_after: Vec<f64>,
    energy_lost: f64,
    /// The base's rotation angle over the drift after the grasp, rad.
    base_attitude_change: f64,
    /// The same grasp with the joints braked (docs/theory.md §6.1: `P = (W·S) Δv`).
    impulse_braked: Vector6<f64>,
}

/// The impulse's force along the approach `d` (N·s): with the joints braked `0.05 dᵀ(W·S)d`.
fn along(p: &Vector6<f64>) -> f64 {
    p.fixed_rows::<3>(0).dot(&Vector3::from(APPROACH))
}

fn impact(model: &Model, q: &[f64], target: &Payload) -> Result<Impact, Box<dyn std::error::Error>> {
    let mut im = grasp(model, q, target, false)?;
    im.impulse_braked = grasp(model, q, target, true)?.impulse;
    Ok(im)
}

fn grasp(model: &Model, q: &[f64], target: &Payload, braked: bool) -> Result<Impact, Box<dyn std::error::Error>> {
    let hand = model.frame_id("hand")?;
    let mut s = State::new(model);
    s.q = DVector::from_column_slice(q);
    let mut data = model.data();
    s.set_base_pose_of(&mut data)?;
    // The target's frame is the hand frame at the grasp, so its own description is the hand-frame payload.
    let pose = frame_placement(model, &mut data, q, hand)?;
    let r = UnitQuaternion::from_matrix(&pose.rot);
    let v = Vector3::from(APPROACH) * APPROACH_SPEED;
    let t = Target { body: *target, position: pose.trans, orientation: [r.i, r.j, r.k, r.w], twist: Vector6::new(v.x, v.y, v.z, 0.0, 0.0, 0.0) };
    let mut capture = spacearm::dynamics::Capture::new(hand, t, Grasp::At(0.0));
    capture.braked = braked;
    let mut sim = Simulator::new(model, 1e-3, &s)?.with_capture(capture)?;
    let mut free = |_: f64, _: &State, _: &mut [f64]| {};
    sim.step_until_event(&mut free)?; // stops right after the grasp
    let e = *sim.events().first().ok_or("the grasp did not happen")?;
    let after = sim.state();
    let steps = (STOP_TIME / sim.dt()).round() as usize;
    let traj = sim.run(steps, std::num::NonZeroUsize::MIN.saturating_add(steps - 1), free)?;
    let end = traj.samples().last().ok_or("no samples")?.base_orientation;
    let q0 =
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(s.base_orientation[3], s.base_orientation[0], s.base_orientation[1], s.base_orientation[2]));
    let q1 = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(end[3], end[0], end[1], end[2]));
    Ok(Impact {
        impulse: e.impulse,
        base_twist_after: after.base_twist,
        joint_rates_after: after.qd.iter().copied().collect(),
        energy_lost: -e.energy_change,
        base_attitude_change: q0.angle_to(&q1),
        impulse_braked: Vector6::zeros(),
    })
}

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
        let opts = Options {
            start: Some(SAT7_POSTURE_A.to_vec()),
            multistart: MultiStart { starts: Some(starts), seed: 11, ..Default::default() },
            ..Default::default()
        };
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
    let mut impacts = Vec::new();
    for (_, q, _) in &rows {
        impacts.push(impact(&model, q, &target)?);
    }
    let smallest = (0..rows.len()).min_by(|&a, &b| along(&impacts[a].impulse).total_cmp(&along(&impacts[b].impulse))).unwrap_or(0);
    if json_out {
        let key = |n: &str| match n {
            "posture A" => "A".to_string(),
            "posture B" => "B".to_string(),
            "torque Σ|τ|" => "optimized_torque".to_string(),
            "effective mass" => "optimized_effective_mass".to_string(),
            "IME length" => "optimized_ime_length".to_string(),
            other => other.to_string(),
        };
        let v = Vector3::from(APPROACH) * APPROACH_SPEED;
        let mut cap = serde_json::Map::new();
        cap.insert(
            "target".into(),
            json!({"mass": target.mass(), "com": target.com().as_slice(), "inertia": target.inertia().row_iter().map(|r| [r[0], r[1], r[2]]).collect::<Vec<_>>(), "twist": [v.x, v.y, v.z, 0.0, 0.0, 0.0], "frame": "the hand frame at the grasp (com and inertia in it); twist world [v; ω] at the grasp point"}),
        );
        cap.insert("drift".into(), json!(format!("free (zero joint torques) for {STOP_TIME} s after the grasp")));
        for ((n, q, _), im) in rows.iter().zip(&impacts) {
            cap.insert(
                key(n),
                json!({"q": q, "impulse": im.impulse.as_slice(), "base_twist_after": im.base_twist_after.as_slice(), "joint_rates_after": im.joint_rates_after, "energy_lost": im.energy_lost, "base_attitude_change_rad": im.base_attitude_change, "impulse_braked": im.impulse_braked.as_slice()}),
            );
        }
        cap.insert("smallest_impulse".into(), json!(key(rows[smallest].0)));
        let smallest_braked = (0..rows.len()).min_by(|&a, &b| along(&impacts[a].impulse_braked).total_cmp(&along(&impacts[b].impulse_braked))).unwrap_or(0);
        cap.insert("smallest_impulse_braked".into(), json!(key(rows[smallest_braked].0)));
        let capture_json = Value::Object(cap);
        let v: Vec<_> = rows
            .iter()
            .map(|(n, q, s)| json!({"posture": n, "q": q, "sum_abs_tau": s.sum_abs_tau, "effective_mass": s.effective_mass, "ime_along_brake": s.ime_along_brake, "max_torque_ratio": s.max_torque_ratio}))
            .collect();
        let opt: Vec<_> = results.iter().map(|(n, r)| json!({"objective": n, "result": r})).collect();
        return Ok(format!(
            "{}\n",
            serde_json::to_string_pretty(
                &json!({"target_mass": TARGET_MASS, "approach": APPROACH, "approach_speed": APPROACH_SPEED, "stop_time": STOP_TIME, "deceleration": decel, "grasp": capture.grasp, "rows": v, "optimized": opt, "capture": capture_json})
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
    w!(o);
    w!(
        o,
        "The capture impact (docs/theory.md §6.1): the robot at rest, the target grasped by the hand (joints free), then {STOP_TIME} s of free drift (zero joint torques)"
    );
    w!(
        o,
        "  posture                 P·d [N·s]   |P| [N·s]   |M_P| [N·m·s]   energy lost [J]   |v_base| after [m/s]   |ω_base| after [rad/s]   max|q̇| after [rad/s]   base turn [deg]   P·d braked [N·s]"
    );
    for ((name, _, _), im) in rows.iter().zip(&impacts) {
        let b = &im.base_twist_after;
        w!(
            o,
            "  {:22} {:10.4} {:11.4} {:15.4} {:17.3e} {:22.3e} {:24.3e} {:22.3e} {:17.4} {:18.4}",
            name,
            along(&im.impulse),
            im.impulse.fixed_rows::<3>(0).norm(),
            im.impulse.fixed_rows::<3>(3).norm(),
            im.energy_lost,
            b.fixed_rows::<3>(0).norm(),
            b.fixed_rows::<3>(3).norm(),
            im.joint_rates_after.iter().fold(0.0f64, |m, x| m.max(x.abs())),
            im.base_attitude_change.to_degrees(),
            along(&im.impulse_braked)
        );
    }
    let smallest_braked = (0..rows.len()).min_by(|&a, &b| along(&impacts[a].impulse_braked).total_cmp(&along(&impacts[b].impulse_braked))).unwrap_or(0);
    w!(
        o,
        "  smallest impulse along the approach: {} (joints free), {} (joints braked: P = (W·S)Δv, the effective-mass objective's model)",
        rows[smallest].0,
        rows[smallest_braked].0
    );
    w!(o, "  the base turn is over the {STOP_TIME} s of free drift after the grasp");
    Ok(o)
}
