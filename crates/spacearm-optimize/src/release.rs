//! The two front ends of docs/theory.md §5: [`optimize_release`] and [`optimize_capture`].

use nalgebra::{DVector, Matrix3, Vector3};
use serde::Serialize;
use spacearm_capability::TaskAxes;
use spacearm_dynamics::{ModelData, Payload, frame_placement};
use spacearm_model::{FrameId, Model};

use crate::constraints::{Constraints, HandPose, sigma_min};
use crate::error::{OptimizeError, Result, check_finite};
use crate::inner::{InnerStatus, TorqueCost, solve};
use crate::multistart::{MultiStart, Observer, multi_start};
use crate::objective::PostureObjective;
use crate::outer::{LocalStatus, OuterProblem};
use crate::problem::{HandTask, torque_problem};

/// Options shared by both front ends.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Options {
    /// Torque limits (N·m), model order; `None`: the model's effort limits.
    pub limits: Option<Vec<f64>>,
    /// The caller's posture: start 0 of the multi-start, and the reference for `start_cost`.
    pub start: Option<Vec<f64>>,
    /// Number of random starts, seed and local SQP settings.
    pub multistart: MultiStart,
    /// Extra constraints (capture adds the grasp pose itself).
    pub constraints: Constraints,
    /// Bound on the base's angular acceleration, rad/s².
    pub base_accel_bound: Option<f64>,
}

/// How the optimization ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Status {
    /// A local optimum satisfying every constraint (the best over all starts).
    Optimal,
    /// The best feasible point after the iteration limit.
    MaxIterations,
    /// The best feasible point, where the local solver stopped (step or decrease below its
    /// tolerances) without its KKT residual reaching [`crate::LocalSettings::kkt_tolerance`].
    Stalled,
    /// No start reached a posture satisfying the constraints with admissible torques.
    Infeasible,
}

/// Constraint residuals at the returned posture, re-evaluated there.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Residuals {
    /// `max |τᵢ|/τᵢ^lim` (≤ 1 when admissible).
    pub max_torque_ratio: f64,
    /// Hand position error, m (0 without a pose constraint).
    pub hand_position: f64,
    /// Hand orientation error angle, rad (0 without an orientation constraint).
    pub hand_orientation: f64,
    /// `σ_min(J*)` (free-flying) or `σ_min(J)` (fixed base) at `q`; 0 where `J*` is undefined.
    pub min_singular_value: f64,
    /// The bound `ε` on it that was asked for; `None`: unconstrained.
    pub min_singular_value_bound: Option<f64>,
    /// Inner status at the returned posture.
    pub inner: InnerStatus,
}

/// The answer of [`optimize_release`] / [`optimize_capture`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PostureResult {
    /// How the optimization ended.
    pub status: Status,
    /// Joint angles, rad, model order.
    pub q: Vec<f64>,
    /// Joint torques at `q` for the task, N·m.
    pub tau: Vec<f64>,
    /// Joint accelerations, rad/s².
    pub accel: Vec<f64>,
    /// The objective at `q` (N·m for Σ|τ|, kg for the effective mass, N for the IME length).
    pub cost: f64,
    /// The objective at `options.start` (or `None` if no start was given or it is infeasible).
    pub start_cost: Option<f64>,
    /// Constraint residuals, re-evaluated at `q`.
    pub residuals: Residuals,
    /// The local solver's first-order criticality measure at `q`
    /// ([`crate::LocalResult::kkt_residual`], objective units per rad; `+∞` where undefined).
    pub kkt_residual: f64,
    /// SQP iterations over all starts, a start solved again included
    /// ([`crate::MultiStartResult::iterations`]).
    pub iterations: usize,
    /// Objective evaluations over all starts (counted the same way).
    pub evaluations: usize,
    /// Local solves run: the caller's posture (if given) and the random starts.
    pub starts: usize,
    /// Starts that ended at `cost` (within 0.1 %, [`crate::MultiStartResult::found_best`]; 0 when
    /// no start is feasible). A count, not a certificate: a local optimum can be reached by
    /// several starts too; compare another `multistart.seed` to check an answer.
    pub best_found_by: usize,
    /// Wall-clock time of the multi-start, s.
    pub wall_time_s: f64,
}

fn task_for(model: &Model, frame: FrameId, payload: &Payload, accel: [f64; 6], options: &Options) -> Result<HandTask> {
    let mut task = HandTask::new_unchecked(model, frame, *payload, accel)?;
    if let Some(l) = &options.limits {
        task = task.with_limits(l.clone());
    }
    task.check_limits(model, options.limits.is_some())?;
    if let Some(b) = options.base_accel_bound {
        task = task.with_base_accel_bound(b);
    }
    Ok(task)
}

/// Optimal posture for pushing `payload` (hand frame: CoM offset, rotational inertia) held at
/// `frame` with hand acceleration `accel` (world, m/s², rad/s²) from rest, minimizing `cost`.
pub fn optimize_release(
    model: &Model,
    frame: FrameId,
    payload: &Payload,
    accel: [f64; 6],
    cost: TorqueCost,
    options: &Options,
    progress: Option<Observer<'_>>,
) -> Result<PostureResult> {
    optimize_release_on_axes(model, frame, payload, accel, &TaskAxes::ALL, cost, options, progress)
}

/// [`optimize_release`] commanding only the components `axes` of `accel` (see
/// [`HandTask::axes`]; e.g. a planar arm with `[vx, vz]` and a point mass).
#[allow(clippy::too_many_arguments)]
pub fn optimize_release_on_axes(
    model: &Model,
    frame: FrameId,
    payload: &Payload,
    accel: [f64; 6],
    axes: &TaskAxes,
    cost: TorqueCost,
    options: &Options,
    progress: Option<Observer<'_>>,
) -> Result<PostureResult> {
    let task = task_for(model, frame, payload, accel, options)?.with_axes(*axes);
    run(model, &task, PostureObjective::Torque(cost), &options.constraints, options, progress)
}

/// How hard the capture decelerates the target.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Deceleration {
    /// A deceleration, m/s².
    Accel(f64),
    /// Stop a relative velocity (m/s) within a time (s): `a = v / t`.
    StopWithin {
        /// The approach speed to remove, m/s.
        relative_velocity: f64,
        /// The time to remove it in, s (> 0).
        time: f64,
    },
}

impl Deceleration {
    fn value(&self) -> Result<f64> {
        let a = match *self {
            Deceleration::Accel(a) => a,
            Deceleration::StopWithin { relative_velocity, time } => {
                if !(time.is_finite() && time > 0.0) {
                    return Err(OptimizeError::BadParameter { argument: "deceleration time", value: time });
                }
                relative_velocity / time
            }
        };
        if !(a.is_finite() && a > 0.0) {
            return Err(OptimizeError::BadParameter { argument: "deceleration", value: a });
        }
        Ok(a)
    }
}

/// What capture minimizes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum CaptureObjective {
    /// The torque to decelerate the target (inner cost).
    Torque(TorqueCost),
    /// The effective mass `dᵀ(W·S)d` along the approach (the impact the arm feels), kg.
    EffectiveMass,
    /// Minus the IME's length along the braking force (maximize the force available), N.
    ImeLength,
}

/// A capture: the target (hand frame), where the hand grasps it, and how it approaches.
#[derive(Debug, Clone, PartialEq)]
pub struct Capture {
    /// The hand frame that grasps the target.
    pub frame: FrameId,
    /// The target's mass properties once grasped, in the hand frame (docs/theory.md §4.3).
    pub target: Payload,
    /// The pose the hand frame must be at to grasp (world; a hard constraint).
    pub grasp: HandPose,
    /// Unit direction (world) of the target's velocity relative to the hand.
    pub approach: [f64; 3],
    /// How hard the target is braked.
    pub deceleration: Deceleration,
}

/// Optimal posture for catching `capture.target` at the grasp pose: the hand must be at
/// `capture.grasp` (a constraint), and decelerates the target along `−approach`.
pub fn optimize_capture(
    model: &Model,
    capture: &Capture,
    objective: CaptureObjective,
    options: &Options,
    progress: Option<Observer<'_>>,
) -> Result<PostureResult> {
    check_finite("approach", &capture.approach)?;
    let d = Vector3::from(capture.approach);
    if d.norm() < 1e-12 {
        return Err(OptimizeError::BadParameter { argument: "approach (the norm of the direction)", value: d.norm() });
    }
    let d = d.normalize();
    let a = capture.deceleration.value()?;
    let accel = [-a * d.x, -a * d.y, -a * d.z, 0.0, 0.0, 0.0];
    let task = task_for(model, capture.frame, &capture.target, accel, options)?;
    let mut constraints = options.constraints.clone();
    constraints.hand_pose = Some(capture.grasp.clone());
    let objective = match objective {
        CaptureObjective::Torque(c) => PostureObjective::Torque(c),
        CaptureObjective::EffectiveMass => PostureObjective::EffectiveMass([d.x, d.y, d.z]),
        CaptureObjective::ImeLength => PostureObjective::ImeLength([-d.x, -d.y, -d.z]),
    };
    run(model, &task, objective, &constraints, options, progress)
}

fn run(
    model: &Model,
    task: &HandTask,
    objective: PostureObjective,
    constraints: &Constraints,
    options: &Options,
    progress: Option<Observer<'_>>,
) -> Result<PostureResult> {
    constraints.check()?;
    let outer = OuterProblem { model, task, objective, constraints };
    let mut data = model.data();
    let start_cost = match &options.start {
        None => None,
        Some(q) => {
            crate::multistart::check_posture(&outer, "start", q)?;
            let e = objective.value_at(model, &mut data, q, task)?;
            e.is_finite().then_some(e)
        }
    };
    let ms = multi_start(&outer, options.start.as_deref(), &options.multistart, progress)?;
    let best = ms.best();
    let residuals = residuals(model, &mut data, &best.q, task, constraints)?;
    let status = match best.status {
        LocalStatus::Converged => Status::Optimal,
        LocalStatus::MaxIterations | LocalStatus::Screened => Status::MaxIterations,
        LocalStatus::Stalled => Status::Stalled,
        LocalStatus::Infeasible => Status::Infeasible,
    };
    Ok(PostureResult {
        status,
        q: best.q.clone(),
        tau: best.inner.tau.clone(),
        accel: best.inner.accel.clone(),
        cost: best.value,
        start_cost,
        residuals,
        kkt_residual: best.kkt_residual,
        iterations: ms.iterations(),
        evaluations: ms.evaluations(),
        starts: ms.results.len(),
        best_found_by: ms.found_best(),
        wall_time_s: ms.wall_time_s,
    })
}

/// Re-evaluates every constraint at `q` from the model (not from the solver's state).
fn residuals(model: &Model, data: &mut spacearm_dynamics::Data, q: &[f64], task: &HandTask, constraints: &Constraints) -> Result<Residuals> {
    let p = torque_problem(model, data, q, task)?;
    let s = solve(&p, TorqueCost::MaxRatio)?;
    let tau = DVector::from_column_slice(&s.tau);
    let max_torque_ratio = if s.is_solved() { tau.component_div(&p.limits).amax() } else { f64::INFINITY };
    let pose = frame_placement(model, data, q, task.frame)?;
    let (mut hand_position, mut hand_orientation) = (0.0, 0.0);
    if let Some(h) = &constraints.hand_pose {
        hand_position = (pose.trans - Vector3::from(h.position)).norm();
        if let Some(r) = &h.orientation {
            let target = Matrix3::from_row_slice(&r.iter().flatten().copied().collect::<Vec<_>>());
            hand_orientation = spacearm_dynamics::spatial::rotation_vector(&(pose.rot * target.transpose())).norm();
        }
    }
    Ok(Residuals {
        max_torque_ratio,
        hand_position,
        hand_orientation,
        min_singular_value: sigma_min(model, data, q, task)?,
        min_singular_value_bound: constraints.min_singular_value,
        inner: s.status,
    })
}
