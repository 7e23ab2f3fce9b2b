//! Worked example 2 (docs/theory.md §4.6, paper Figs. 10–13): releasing a small satellite.
//!
//! A free-flying robot (by default [`crate::models::sat7`]) holds a payload at its hand and
//! pushes it from rest, in orbit, with `V̇_h = [0.1, 0, 0, 0, 0, 0]` (m/s², world x, no
//! rotation). For two postures — A with the links near the base folded, B with the links near
//! the payload folded — the study computes the free-flying IME (Fig. 12) and, for payload masses
//! from 10 to 1000 kg, the torques `τ = Q* F_h`, `F_h = W V̇_h` (Eq. 35), their sum `Σ|τᵢ|`, the
//! force `‖f_h‖` and the efficiency `‖f_h‖ / Σ|τᵢ|` (Fig. 13).

use nalgebra::{DVector, Matrix3, Vector3, Vector6};
use serde::Serialize;
use spacearm_capability::free_flying::ime_at;
use spacearm_capability::{CapabilityError, Ellipsoid, ImeVariant, Task, TorqueLimits};
use spacearm_dynamics::{ModelData, Payload, frame_placement, free_flying, q_star};
use spacearm_model::{FrameId, Model};

/// The commanded payload acceleration, m/s² (docs/theory.md §4.6): 0.1 along world +x.
pub const ACCEL: [f64; 6] = [0.1, 0.0, 0.0, 0.0, 0.0, 0.0];
/// The payload of Fig. 12, kg.
pub const FIG12_MASS: f64 = 100.0;
/// Fig. 13's payload masses, kg.
pub const MASSES: [f64; 9] = [10.0, 20.0, 50.0, 100.0, 200.0, 300.0, 500.0, 700.0, 1000.0];
/// The payload is a uniform cube of this edge, m, held at the centre of one face: its CoM is
/// half an edge ahead of the hand along the hand frame's z axis.
pub const PAYLOAD_EDGE: f64 = 0.5;

/// Posture A of [`crate::models::sat7`] (rad, joints 1–7): links 2–3 fold back over the base
/// (joint 2 at −2.3 rad, i.e. 132° up), links 4–5 fold forward again (joint 4 at +2.3 rad),
/// links 6–7 continue straight along +x. Hand at (4.667, 0, 1.491) m, pointing +x.
pub const SAT7_POSTURE_A: [f64; 7] = [0.0, -2.3, 0.0, 2.3, 0.0, 0.0, 0.0];
/// Posture B of [`crate::models::sat7`]: links 1–3 straight along +x, links 4–5 fold back
/// (joint 4 at −2.3 rad), links 6–7 fold forward again (joint 6 at +2.3 rad). The same hand
/// pose as A: the two differ only in where the arm is folded.
pub const SAT7_POSTURE_B: [f64; 7] = [0.0, 0.0, 0.0, -2.3, 0.0, 2.3, 0.0];

/// The payload of mass `mass` in the hand frame: a uniform cube of edge [`PAYLOAD_EDGE`], CoM
/// `PAYLOAD_EDGE / 2` along the hand's z axis.
pub fn payload_in_hand(mass: f64) -> Result<Payload, CapabilityError> {
    let i = mass * PAYLOAD_EDGE * PAYLOAD_EDGE / 6.0;
    Ok(Payload::new(mass, Vector3::new(0.0, 0.0, 0.5 * PAYLOAD_EDGE), Matrix3::from_diagonal_element(i))?)
}

/// The IME of one posture (Fig. 12): six task axes, the [`FIG12_MASS`] payload, paper variant.
#[derive(Debug, Clone, Serialize)]
pub struct Ime {
    /// Semi-axes of the 6-D IME, largest first (mixed N / N·m: the axes mix forces and moments).
    pub semi_axes: Vec<f64>,
    /// Largest pure force along world +x with zero moment, N (the IME's length along `[1,0,0,0,0,0]`).
    pub along_x: f64,
    /// The IME's section with zero moment and `f_y = 0`: the x–z force ellipse drawn in Fig. 12.
    pub xz_semi_axes: [f64; 2],
    /// Its unit principal directions `[x, z]`, matching `xz_semi_axes`.
    pub xz_axes: [[f64; 2]; 2],
    /// Impedance-matching index `w` (Eq. 13) of `Q*`.
    pub index: f64,
}

/// One payload of Fig. 13.
#[derive(Debug, Clone, Serialize)]
pub struct PayloadCase {
    /// Payload mass, kg.
    pub mass: f64,
    /// CoM offset from the hand point in the hand frame, m.
    pub com: [f64; 3],
    /// Rotational inertia about the payload CoM in the hand frame, kg·m² (row-major 3×3).
    pub inertia: [[f64; 3]; 3],
    /// The commanded payload (hand) acceleration `V̇_h`, world, m/s² and rad/s².
    pub accel: [f64; 6],
}

/// Fig. 13 for one posture: one entry per payload mass.
#[derive(Debug, Clone, Serialize)]
pub struct Torques {
    /// `τ = Q* F_h`, N·m, one vector per mass (joint order of the model).
    pub tau: Vec<Vec<f64>>,
    /// `Σ|τᵢ|`, N·m.
    pub sum_abs_tau: Vec<f64>,
    /// `‖f_h‖`, the force on the payload, N.
    pub force: Vec<f64>,
    /// `‖f_h‖ / Σ|τᵢ|`, N per N·m.
    pub efficiency: Vec<f64>,
    /// `max |τᵢ| / τᵢ^lim` (1 = at a torque limit).
    pub max_torque_ratio: Vec<f64>,
}

/// One posture: its angles, hand pose, link chain (for drawing), IME and torques.
#[derive(Debug, Clone, Serialize)]
pub struct Posture {
    /// The posture's label, e.g. `"A"`.
    pub name: String,
    /// Joint angles, rad, model order.
    pub q: Vec<f64>,
    /// Hand position in the world, m.
    pub hand: [f64; 3],
    /// Body origins (world, m) in model order, then the hand: the arm as a polyline.
    pub chain: Vec<[f64; 3]>,
    /// `σ_min(J*)`, the distance from a singular posture (m/s per rad/s, mixed with rad/s).
    pub min_singular_value: f64,
    /// The Fig. 12 IME at this posture.
    pub ime: Ime,
    /// The Fig. 13 torques at this posture, one entry per payload mass.
    pub torques: Torques,
}

/// Everything the example prints.
#[derive(Debug, Clone, Serialize)]
pub struct Release {
    /// Name of the hand frame.
    pub frame: String,
    /// Mass of the robot, base included, payload excluded, kg.
    pub total_mass: f64,
    /// The payload masses, kg.
    pub masses: Vec<f64>,
    /// The payloads, one per mass, in the hand frame.
    pub payloads: Vec<PayloadCase>,
    /// The postures studied, in the order given.
    pub postures: Vec<Posture>,
}

/// Runs the study on a floating-base `model` at hand `frame` for the named postures.
pub fn run(model: &Model, frame: FrameId, postures: &[(&str, &[f64])], masses: &[f64]) -> Result<Release, CapabilityError> {
    let mut data = model.data();
    let task = Task::new(frame).torque_limits(TorqueLimits::FromModel);
    let limits = model.effort_limits();
    let accel = Vector6::from_column_slice(&ACCEL);
    let payloads = masses
        .iter()
        .map(|&m| {
            let p = payload_in_hand(m)?;
            let (c, i) = (p.com(), p.inertia());
            Ok(PayloadCase {
                mass: m,
                com: [c.x, c.y, c.z],
                inertia: [[i[(0, 0)], i[(0, 1)], i[(0, 2)]], [i[(1, 0)], i[(1, 1)], i[(1, 2)]], [i[(2, 0)], i[(2, 1)], i[(2, 2)]]],
                accel: ACCEL,
            })
        })
        .collect::<Result<Vec<_>, CapabilityError>>()?;
    let mut out = Vec::with_capacity(postures.len());
    for &(name, q) in postures {
        let hand_pose = frame_placement(model, &mut data, q, frame)?;
        let mut chain: Vec<[f64; 3]> = (0..model.nq()).filter_map(|i| data.body_pose(i)).map(|p| [p.trans.x, p.trans.y, p.trans.z]).collect();
        chain.insert(0, [data.base_pose().trans.x, data.base_pose().trans.y, data.base_pose().trans.z]);
        let h = hand_pose.trans;
        chain.push([h.x, h.y, h.z]);

        let j_star = free_flying(model, &mut data, q, frame)?.j_star.clone();
        // 0 without joints (the hand cannot move; nalgebra's SVD panics on an empty matrix).
        let min_singular_value =
            if j_star.ncols() == 0 { 0.0 } else { nalgebra::DMatrix::from_column_slice(6, j_star.ncols(), j_star.as_slice()).singular_values().min() };
        let e = ime_at(model, &mut data, q, &task, &payload_in_hand(FIG12_MASS)?, ImeVariant::Paper)?;
        let ime = describe(&e)?;

        let mut torques = Torques { tau: vec![], sum_abs_tau: vec![], force: vec![], efficiency: vec![], max_torque_ratio: vec![] };
        for &m in masses {
            let w = payload_in_hand(m)?.spatial_inertia_world(&hand_pose.rot);
            let ff = free_flying(model, &mut data, q, frame)?;
            let f_h = w * accel; // Eq. 29
            let tau = q_star(ff, &w)? * DVector::from_column_slice(f_h.as_slice()); // Eq. 35
            let sum: f64 = tau.iter().map(|t| t.abs()).sum();
            let force = f_h.fixed_rows::<3>(0).norm();
            torques.max_torque_ratio.push(tau.iter().zip(&limits).map(|(t, l)| t.abs() / l).fold(0.0, f64::max));
            torques.tau.push(tau.iter().copied().collect());
            torques.sum_abs_tau.push(sum);
            torques.force.push(force);
            torques.efficiency.push(force / sum);
        }
        out.push(Posture { name: name.to_string(), q: q.to_vec(), hand: [h.x, h.y, h.z], chain, min_singular_value, ime, torques });
    }
    Ok(Release {
        frame: model.frame(frame).map_or_else(String::new, |f| f.name.clone()),
        total_mass: model.total_mass(),
        masses: masses.to_vec(),
        payloads,
        postures: out,
    })
}

fn describe(e: &Ellipsoid) -> Result<Ime, CapabilityError> {
    let along_x = e.length_along(&DVector::from_vec(vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0]))?;
    let xz = e.section(&[0, 2])?;
    let (s, a) = (xz.semi_axes(), xz.axes());
    Ok(Ime {
        semi_axes: e.semi_axes().iter().copied().collect(),
        along_x,
        xz_semi_axes: [s[0], s[1]],
        xz_axes: [[a[(0, 0)], a[(1, 0)]], [a[(0, 1)], a[(1, 1)]]],
        index: e.index().unwrap_or(f64::NAN),
    })
}

/// The optimizer's posture for each payload mass (docs/theory.md §4.6, §5): least `Σ|τᵢ|` for the same
/// push, torque limits from the model, started from every given posture plus random ones.
#[derive(Debug, Clone, Serialize)]
pub struct Optimized {
    /// One posture per mass, rad.
    pub q: Vec<Vec<f64>>,
    /// Torques and efficiency at each optimized posture, as for A and B.
    pub torques: Torques,
    /// Optimizer status per mass (`Optimal`, `MaxIterations`, `Stalled`, `Infeasible`).
    pub status: Vec<String>,
    /// `Σ|τᵢ|` at the best of the given starting postures, per mass (N·m; null if none is admissible).
    pub start_sum_abs_tau: Vec<Option<f64>>,
    /// Wall time of each multi-start run, s.
    pub wall_time_s: Vec<f64>,
    /// `σ_min(J*)` at each optimized posture (distance from singularity).
    pub min_singular_value: Vec<f64>,
    /// The bound on `σ_min(J*)` the optimizer was given; `None`: unconstrained.
    pub min_singular_value_bound: Option<f64>,
}

/// Runs [`spacearm_optimize::optimize_release`] for each mass under `constraints` (e.g. the hand
/// held where A and B hold it); `starts` are added to the multi-start's random postures.
pub fn optimize(
    model: &Model,
    frame: FrameId,
    masses: &[f64],
    starts: &[&[f64]],
    multistart: &spacearm_optimize::MultiStart,
    constraints: &spacearm_optimize::Constraints,
    progress: Option<&(dyn Fn(usize, spacearm_optimize::Progress) + Sync)>,
) -> Result<Optimized, spacearm_optimize::OptimizeError> {
    use spacearm_optimize::{Options, TorqueCost, optimize_release};
    let limits = model.effort_limits();
    let mut data = model.data();
    let mut out = Optimized {
        q: vec![],
        torques: Torques { tau: vec![], sum_abs_tau: vec![], force: vec![], efficiency: vec![], max_torque_ratio: vec![] },
        status: vec![],
        start_sum_abs_tau: vec![],
        wall_time_s: vec![],
        min_singular_value: vec![],
        min_singular_value_bound: constraints.min_singular_value,
    };
    let accel = Vector6::from_column_slice(&ACCEL);
    let mut previous: Option<Vec<f64>> = None;
    let mut results: Vec<spacearm_optimize::PostureResult> = Vec::new();
    let mut starts_used: Vec<(Option<f64>, f64)> = Vec::new();
    for (k, &m) in masses.iter().enumerate() {
        let payload = payload_in_hand(m)?;
        // Each start, then the previous mass's optimum (continuation), as extra local solves.
        let mut best: Option<spacearm_optimize::PostureResult> = None;
        let mut start_cost: Option<f64> = None;
        let mut time = 0.0;
        let mut candidates: Vec<Vec<f64>> = starts.iter().map(|s| s.to_vec()).collect();
        candidates.extend(previous.clone());
        // The given postures perturbed by ±0.1 rad (seeded): A and B are symmetric (the roll
        // joints carry exactly zero torque), a kink of Σ|τ| where a gradient method can stall.
        for (i, s) in starts.iter().enumerate() {
            let (lb, ub) = spacearm_optimize::joint_bounds(model);
            let r = spacearm_optimize::random_start(multistart.seed ^ 0xA5A5, i, &vec![-0.1; s.len()], &vec![0.1; s.len()]);
            candidates.push(s.iter().zip(&r).zip(lb.iter().zip(&ub)).map(|((x, d), (l, u))| (x + d).clamp(*l, *u)).collect());
        }
        for (i, s) in candidates.iter().enumerate() {
            // The random starts run once, with the first candidate.
            let ms = if i == 0 { multistart.clone() } else { spacearm_optimize::MultiStart { starts: Some(0), ..multistart.clone() } };
            let opts = Options { start: Some(s.clone()), multistart: ms, constraints: constraints.clone(), ..Default::default() };
            let cb = progress.map(|f| {
                move |p: spacearm_optimize::Progress| {
                    f(k, p);
                    std::ops::ControlFlow::Continue(())
                }
            });
            let r = optimize_release(model, frame, &payload, ACCEL, TorqueCost::SumAbs, &opts, cb.as_ref().map(|c| c as spacearm_optimize::Observer<'_>))?;
            time += r.wall_time_s;
            if i < starts.len()
                && let Some(c) = r.start_cost
            {
                start_cost = Some(start_cost.map_or(c, |b: f64| b.min(c)));
            }
            let better = match &best {
                None => true,
                Some(b) => (r.status == spacearm_optimize::Status::Infeasible, r.cost) < (b.status == spacearm_optimize::Status::Infeasible, b.cost),
            };
            if better {
                best = Some(r);
            }
        }
        let Some(r) = best else { continue };
        results.push(r);
        starts_used.push((start_cost, time));
        previous = Some(results.last().map(|r| r.q.clone()).unwrap_or_default());
    }
    // Backward continuation: a heavier mass's posture also serves the lighter ones (their
    // torques are smaller there); re-solve from it where it could help.
    for k in (0..results.len().saturating_sub(1)).rev() {
        let payload = payload_in_hand(masses[k])?;
        let opts = Options {
            start: Some(results[k + 1].q.clone()),
            multistart: spacearm_optimize::MultiStart { starts: Some(0), ..multistart.clone() },
            constraints: constraints.clone(),
            ..Default::default()
        };
        let r = optimize_release(model, frame, &payload, ACCEL, TorqueCost::SumAbs, &opts, None)?;
        starts_used[k].1 += r.wall_time_s;
        let key = |r: &spacearm_optimize::PostureResult| (r.status == spacearm_optimize::Status::Infeasible, r.cost);
        if key(&r) < key(&results[k]) {
            results[k] = r;
        }
    }
    for ((r, &m), (start_cost, time)) in results.into_iter().zip(masses).zip(starts_used) {
        let payload = payload_in_hand(m)?;
        // Torques and efficiency of the optimized posture, as for A and B.
        let hand_pose = frame_placement(model, &mut data, &r.q, frame)?;
        let w = payload.spatial_inertia_world(&hand_pose.rot);
        let f_h = w * accel;
        let force = f_h.fixed_rows::<3>(0).norm();
        let sum: f64 = r.tau.iter().map(|t| t.abs()).sum();
        out.torques.max_torque_ratio.push(r.tau.iter().zip(&limits).map(|(t, l)| t.abs() / l).fold(0.0, f64::max));
        out.torques.tau.push(r.tau.clone());
        out.torques.sum_abs_tau.push(sum);
        out.torques.force.push(force);
        out.torques.efficiency.push(force / sum);
        out.status.push(format!("{:?}", r.status));
        out.start_sum_abs_tau.push(start_cost);
        out.wall_time_s.push(time);
        out.min_singular_value.push(r.residuals.min_singular_value);
        out.q.push(r.q);
    }
    Ok(out)
}
