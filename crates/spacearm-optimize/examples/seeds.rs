//! Issue 14 item 5's measurement: the default `optimize_release` of the 100 kg cube on sat7
//! (`min_singular_value = 0.1`, 128 starts, the default) for seeds 1–10 — best cost, status, every local
//! solve's status and KKT residual, wall time; `--random N`: the best of N random postures
//! solved by the inner problem (σ_min ≥ 0.1), for comparison.
//!
//! ```text
//! RAYON_NUM_THREADS=1 cargo run --release -p spacearm-optimize --example seeds [-- --random 10000] [-- --pose]
//! SEEDS=1-40 POOL=16 cargo run --release -p spacearm-optimize --example seeds -- --ms STARTS ITERATIONS KEEP
//! ```
//!
//! `--ms`: a screening schedule of your own (`POOL`: the pool factor, default 16). `MASS`: the
//! cube's mass in kg (default 100; its inertia `m·a²/6` scales with it). `POSE=x,y,z`: the
//! `--pose` target (m; default 3.5,0.5,1.0).

use std::time::Instant;

use nalgebra::{Matrix3, Vector3};
use spacearm_dynamics::{ModelData, Payload};
use spacearm_model::{Base, Model};
use spacearm_optimize::constraints::sigma_min;
use spacearm_optimize::{
    Constraints, HandPose, HandTask, LocalSettings, LocalStatus, MultiStart, Options, OuterProblem, PostureObjective, Screening, TorqueCost, joint_bounds,
    multi_start_with, optimize_release, random_start, solve, torque_problem,
};

const URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/models/sat7.urdf");

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let model = Model::from_urdf_file(URDF, Base::Floating).unwrap();
    let hand = model.frame_id("hand").unwrap();
    let mass: f64 = std::env::var("MASS").map_or(100.0, |s| s.parse().unwrap());
    let i = mass * 0.25 / 6.0;
    let payload = Payload::new(mass, Vector3::new(0.0, 0.0, 0.25), Matrix3::from_diagonal_element(i)).unwrap();
    let accel = [0.1, 0.0, 0.0, 0.0, 0.0, 0.0];
    if let Some(k) = args.iter().position(|a| a == "--random") {
        let count: usize = args[k + 1].parse().unwrap();
        let task = HandTask::new(&model, hand, payload, accel).unwrap();
        let mut data = model.data();
        let (lb, ub) = joint_bounds(&model);
        let mut best = f64::INFINITY;
        for j in 0..count {
            let q = random_start(12345, j, &lb, &ub);
            if sigma_min(&model, &mut data, &q, &task).unwrap() < 0.1 {
                continue;
            }
            let Ok(p) = torque_problem(&model, &mut data, &q, &task) else { continue };
            let s = solve(&p, TorqueCost::SumAbs).unwrap();
            if s.is_solved() {
                best = best.min(s.cost);
            }
        }
        println!("best of {count} random postures (σ_min ≥ 0.1): {best:.4} N·m");
        return;
    }
    if let Some(k) = args.iter().position(|a| a == "--landscape") {
        let iters: usize = args[k + 1].parse().unwrap();
        let task = HandTask::new(&model, hand, payload, accel).unwrap();
        let constraints = Constraints { min_singular_value: Some(0.1), ..Constraints::default() };
        let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
        let ms = MultiStart {
            starts: Some(std::env::var("STARTS").map_or(64, |s| s.parse().unwrap())),
            seed: 1,
            local: LocalSettings {
                max_iterations: iters,
                stagnation_tolerance: args[k + 2].parse().unwrap(),
                step_tolerance: 1e-10,
                decrease_tolerance: 1e-14,
                ..LocalSettings::default()
            },
        };
        let t = Instant::now();
        let r = multi_start_with(&outer, None, &ms, &Screening::NONE, None).unwrap();
        let mut v: Vec<_> = r
            .results
            .iter()
            .map(|x| (x.value, format!("{:?} kkt {:.1e} viol {:.1e}", x.status, x.kkt_residual, x.inequality_violation), x.iterations))
            .collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        for x in &v {
            println!("{:.4} {} {}", x.0, x.1, x.2);
        }
        println!("{:.1} ms", t.elapsed().as_secs_f64() * 1e3);
        return;
    }
    if let Some(k) = args.iter().position(|a| a == "--ms") {
        let v: Vec<usize> = args[k + 1..k + 4].iter().map(|a| a.parse().unwrap()).collect();
        let task = HandTask::new(&model, hand, payload, accel).unwrap();
        let mut constraints = Constraints { min_singular_value: Some(0.1), ..Constraints::default() };
        if args.iter().any(|a| a == "--pose") {
            constraints.hand_pose = Some(hand_pose());
        }
        let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
        let (s0, s1) = seed_range();
        for seed in s0..=s1 {
            let ms = MultiStart {
                starts: Some(v[0]),
                seed,
                local: LocalSettings {
                    max_iterations: std::env::var("MAXIT").map_or(LocalSettings::default().max_iterations, |s| s.parse().unwrap()),
                    ..LocalSettings::default()
                },
            };
            let t = Instant::now();
            let pool = std::env::var("POOL").map_or(Screening::POOLED.pool, |s| s.parse().unwrap());
            let r = multi_start_with(&outer, None, &ms, &Screening { iterations: v[1], keep: v[2], pool }, None).unwrap();
            let b = r.best();
            let kept: Vec<String> = r.results.iter().filter(|x| x.iterations > v[1]).map(|x| format!("{:.3}/{:?}", x.value, x.status)).collect();
            let (screen_its, kept_its): (usize, usize) =
                r.results.iter().fold((0, 0), |(s, k), x| if x.iterations > v[1] { (s + v[1], k + x.iterations - v[1]) } else { (s + x.iterations, k) });
            println!(
                "seed {seed:2}: {:.4} {:?} kkt {:.1e} {:.0} ms  iterations {screen_its} + {kept_its}  kept {}",
                b.value,
                b.status,
                b.kkt_residual,
                t.elapsed().as_secs_f64() * 1e3,
                kept.join(" ")
            );
            if std::env::var_os("SHOW_SV").is_some() {
                let mut data = model.data();
                let ff = spacearm_dynamics::free_flying(&model, &mut data, &b.q, hand).unwrap();
                let j = nalgebra::DMatrix::from_column_slice(6, 7, ff.j_star.as_slice());
                println!("  σ = {:?}  q = {:?} tau = {:?}", j.singular_values().as_slice(), b.q, b.inner.tau);
            }
        }
        return;
    }
    if let Some(k) = args.iter().position(|a| a == "--one") {
        let (seed, i): (u64, usize) = (args[k + 1].parse().unwrap(), args[k + 2].parse().unwrap());
        let task = HandTask::new(&model, hand, payload, accel).unwrap();
        let constraints = Constraints { min_singular_value: Some(0.1), ..Constraints::default() };
        let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
        let (lb, ub) = joint_bounds(&model);
        let r = outer.local_solve(&mut model.data(), &random_start(seed, i, &lb, &ub), &LocalSettings::default()).unwrap();
        println!("{:?} {:.6} kkt {:.2e} its {} tau {:?} q {:?}", r.status, r.value, r.kkt_residual, r.iterations, r.inner.tau, r.q);
        return;
    }
    if let Some(k) = args.iter().position(|a| a == "--pool") {
        // Local solves from the `keep` best of `pool` random postures ranked by the inner cost.
        let (pool, keep): (usize, usize) = (args[k + 1].parse().unwrap(), args[k + 2].parse().unwrap());
        let task = HandTask::new(&model, hand, payload, accel).unwrap();
        let constraints = Constraints { min_singular_value: Some(0.1), ..Constraints::default() };
        let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
        let (lb, ub) = joint_bounds(&model);
        let mut data = model.data();
        for seed in 1..=10u64 {
            let mut cands: Vec<(f64, Vec<f64>)> = (0..pool)
                .map(|j| {
                    let q = random_start(seed, j, &lb, &ub);
                    let pen = (0.1 - sigma_min(&model, &mut data, &q, &task).unwrap()).max(0.0);
                    let c = torque_problem(&model, &mut data, &q, &task).ok().map(|p| solve(&p, TorqueCost::SumAbs).unwrap().cost).unwrap_or(f64::INFINITY);
                    (c + 100.0 * pen, q)
                })
                .collect();
            cands.sort_by(|a, b| a.0.total_cmp(&b.0));
            let vals: Vec<String> = cands[..keep]
                .iter()
                .map(|(_, q)| {
                    let radius = std::env::var("RADIUS").map_or(LocalSettings::default().initial_radius, |s| s.parse().unwrap());
                    let r = outer.local_solve(&mut data, q, &LocalSettings { initial_radius: radius, ..LocalSettings::default() }).unwrap();
                    format!("{:.3}", r.value)
                })
                .collect();
            let hits = vals.iter().filter(|v| v.as_str() == "1.886").count();
            println!("seed {seed}: hits {hits}/{keep}: {}", vals.join(" "));
        }
        return;
    }
    if let Some(k) = args.iter().position(|a| a == "--hop") {
        // Local solves from perturbations of the best of a default multi-start.
        let amp: f64 = args[k + 1].parse().unwrap();
        let task = HandTask::new(&model, hand, payload, accel).unwrap();
        let constraints = Constraints { min_singular_value: Some(0.1), ..Constraints::default() };
        let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
        let (lb, ub) = joint_bounds(&model);
        let mut data = model.data();
        let (s0, s1) = seed_range();
        for seed in s0..=s1 {
            let ms = MultiStart { seed, ..MultiStart::default() };
            let r = multi_start_with(&outer, None, &ms, &Screening::for_problem(&outer), None).unwrap();
            let b = r.best().clone();
            let mut out = Vec::new();
            for j in 0..24 {
                let z = random_start(seed + 1000, j, &[-1.0; 7], &[1.0; 7]);
                let q: Vec<f64> = (0..7).map(|i| (b.q[i] + amp * z[i]).clamp(lb[i], ub[i])).collect();
                let rr = outer.local_solve(&mut data, &q, &LocalSettings::default()).unwrap();
                out.push(format!("{:.3}", rr.value));
            }
            println!("seed {seed} best {:.3}: {}", b.value, out.join(" "));
        }
        return;
    }
    if args.iter().any(|a| a == "--local") {
        // One local solve from each of 100 random starts: time and statuses.
        let task = HandTask::new(&model, hand, payload, accel).unwrap();
        let constraints = Constraints { min_singular_value: Some(0.1), ..Constraints::default() };
        let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
        let (lb, ub) = joint_bounds(&model);
        let mut data = model.data();
        let settings = LocalSettings::default();
        let mut counts = std::collections::BTreeMap::new();
        let (mut its, t) = (0, Instant::now());
        for i in 0..100 {
            let r = outer.local_solve(&mut data, &random_start(77, i, &lb, &ub), &settings).unwrap();
            *counts.entry(format!("{:?}", r.status)).or_insert(0) += 1;
            if r.status != LocalStatus::Converged {
                println!("start {i}: {:?} at {:.4} (KKT residual {:.1e}, σ_min violation {:.1e})", r.status, r.value, r.kkt_residual, r.inequality_violation);
            }
            its += r.iterations;
        }
        let dt = t.elapsed().as_secs_f64();
        println!("local solve: {:.2} ms mean, {:.0} µs per iteration, {:.1} iterations mean, {counts:?}", dt * 10.0, dt * 1e6 / its as f64, its as f64 / 100.0);
        return;
    }
    if args.iter().any(|a| a == "--parts") {
        parts(&model, &HandTask::new(&model, hand, payload, accel).unwrap());
        return;
    }
    let pose = args.iter().any(|a| a == "--pose");
    // `SEEDS=a-b`: another range of seeds (a holdout for the default's reliability).
    let (s0, s1) = seed_range();
    for seed in s0..=s1 {
        let mut options = Options { multistart: MultiStart { seed, ..MultiStart::default() }, ..Options::default() };
        options.constraints = Constraints { min_singular_value: Some(0.1), ..Constraints::default() };
        if pose {
            options.constraints.hand_pose = Some(hand_pose());
        }
        let t = Instant::now();
        let r = optimize_release(&model, hand, &payload, accel, TorqueCost::SumAbs, &options, None).unwrap();
        let dt = t.elapsed().as_secs_f64();
        println!(
            "seed {seed:2}: cost {:.4} N·m  {:?}  KKT residual {:.1e}  {:.1} ms  iterations {}  evaluations {}  found by {}",
            r.cost,
            r.status,
            r.kkt_residual,
            dt * 1e3,
            r.iterations,
            r.evaluations,
            r.best_found_by
        );
    }
}

/// The `--pose` target: the hand at (3.5, 0.5, 1.0) m, or `POSE=x,y,z` (m).
fn hand_pose() -> HandPose {
    let position = std::env::var("POSE").map_or([3.5, 0.5, 1.0], |v| {
        let p: Vec<f64> = v.split(',').map(|x| x.parse().unwrap()).collect();
        [p[0], p[1], p[2]]
    });
    HandPose { position, orientation: None, tolerance: 1e-6 }
}

/// `SEEDS=a-b`: the seeds to run (default 1–10).
fn seed_range() -> (u64, u64) {
    std::env::var("SEEDS").map_or((1, 10), |v| {
        let (a, b) = v.split_once('-').unwrap();
        (a.parse().unwrap(), b.parse().unwrap())
    })
}

/// Per-call times of the pieces of one SQP iteration, µs (`--parts`).
#[allow(dead_code)]
pub fn parts(model: &Model, task: &HandTask) {
    let mut data = model.data();
    let (lb, ub) = joint_bounds(model);
    let qs: Vec<Vec<f64>> = (0..200).map(|i| random_start(5, i, &lb, &ub)).collect();
    let time = |name: &str, f: &mut dyn FnMut(&[f64])| {
        let t = Instant::now();
        for _ in 0..5 {
            for q in &qs {
                f(q);
            }
        }
        println!("{name}: {:.1} µs", t.elapsed().as_secs_f64() * 1e6 / (5.0 * qs.len() as f64));
    };
    let obj = PostureObjective::Torque(TorqueCost::SumAbs);
    time("torque_problem", &mut |q| {
        let _ = torque_problem(model, &mut data, q, task);
    });
    let probs: Vec<_> = qs.iter().map(|q| torque_problem(model, &mut model.data(), q, task).unwrap()).collect();
    let mut j = 0;
    time("solve", &mut |_| {
        let _ = solve(&probs[j % probs.len()], TorqueCost::SumAbs);
        j += 1;
    });
    time("sigma_min", &mut |q| {
        let _ = sigma_min(model, &mut data, q, task);
    });
    time("free_flying_derivatives", &mut |q| {
        let _ = spacearm_dynamics::free_flying_derivatives(model, &mut data, q, task.frame);
    });
    time("evaluate (exact gradient)", &mut |q| {
        let _ = obj.evaluate(model, &mut data, q, task);
    });
    time("difference_gradient", &mut |q| {
        let _ = obj.difference_gradient(model, &mut data, q, task);
    });
}
