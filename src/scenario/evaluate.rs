//! [`Scenario::evaluate`]: the points of a range, one after the other on the calling thread
//! (the optimizer's multi-start in a one-thread pool). A point's result depends only on its
//! index and the scenario (every point uses `solver.seed`), so chunks concatenate to the whole
//! map bit for bit. A point that fails is a status and NaN, not an error of the call.

use std::ops::Range;

use nalgebra::{DVector, Quaternion, UnitQuaternion, Vector3, Vector6};
use spacearm_capability::{CapabilityRequest, CapabilityWorkspace, ImeVariant, Task, TaskAxes, TorqueLimits};
use spacearm_dynamics::{Grasp, ModelData, Payload, Simulator, State, Target, frame_placement};
use spacearm_optimize::{
    Capture, CaptureObjective, Constraints, Deceleration, HandPose, HandTask, InnerStatus, LocalSettings, MultiStart, Options, PostureObjective, TorqueCost,
    optimize_capture, optimize_release, solve, torque_problem,
};

use super::load::inertia_matrix;
use super::outputs::{Column, Dtype, MapChunk, Status};
use super::{Objective, Sampling, Scenario, ScenarioError, TaskKind};

type PointResult<T> = std::result::Result<T, Box<dyn std::error::Error + Send + Sync>>;

/// Time step of the simulator used for the grasp impact and the base acceleration, s (the
/// impact is instantaneous and the acceleration is evaluated at the initial state, so it only
/// has to be valid).
const DT: f64 = 1e-3;

/// Slack on `max |τᵢ|/τᵢ^lim ≤ 1` for `within_limits` (the solvers' own tolerance).
const LIMIT_SLACK: f64 = 1e-9;

/// An empty vector with room for `n` entries, or `None` when the memory is not there.
fn reserved<T>(n: usize) -> Option<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).ok()?;
    Some(v)
}

/// The rotation matrix (rows) of the unit quaternion `[x, y, z, w]`.
fn rotation_rows(q: [f64; 4]) -> [[f64; 3]; 3] {
    let [x, y, z, w] = q;
    let r = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)).to_rotation_matrix();
    let m = r.matrix();
    [[m[(0, 0)], m[(0, 1)], m[(0, 2)]], [m[(1, 0)], m[(1, 1)], m[(1, 2)]], [m[(2, 0)], m[(2, 1)], m[(2, 2)]]]
}

/// One point's values, NaN where not computed.
#[derive(Debug, Clone)]
struct Point {
    status: Status,
    q: Vec<f64>,
    tau: Vec<f64>,
    sum_abs_tau: f64,
    max_torque_ratio: f64,
    ime_length: f64,
    polytope_length: f64,
    effective_mass: f64,
    base_accel: [f64; 6],
    impulse: f64,
    energy_lost: f64,
    base_twist_after: [f64; 6],
    hand_position_error: f64,
}

impl Point {
    fn nan(nq: usize, status: Status) -> Point {
        let nan = f64::NAN;
        Point {
            status,
            q: vec![nan; nq],
            tau: vec![nan; nq],
            sum_abs_tau: nan,
            max_torque_ratio: nan,
            ime_length: nan,
            polytope_length: nan,
            effective_mass: nan,
            base_accel: [nan; 6],
            impulse: nan,
            energy_lost: nan,
            base_twist_after: [nan; 6],
            hand_position_error: nan,
        }
    }

    fn push(&self, name: &str, col: &mut Column) {
        match col {
            Column::I8(c) => c.push(self.status as i8),
            Column::Bool(c) => c.push(self.status as i8 <= Status::Stalled as i8 && self.max_torque_ratio <= 1.0 + LIMIT_SLACK),
            Column::F64(c) => match name {
                "q" => c.extend_from_slice(&self.q),
                "tau" => c.extend_from_slice(&self.tau),
                "sum_abs_tau" => c.push(self.sum_abs_tau),
                "max_torque_ratio" => c.push(self.max_torque_ratio),
                "ime_length" => c.push(self.ime_length),
                "polytope_length" => c.push(self.polytope_length),
                "effective_mass" => c.push(self.effective_mass),
                "base_accel" => c.extend_from_slice(&self.base_accel),
                "impulse" => c.push(self.impulse),
                "energy_lost" => c.push(self.energy_lost),
                "base_twist_after" => c.extend_from_slice(&self.base_twist_after),
                "hand_position_error" => c.push(self.hand_position_error),
                _ => c.push(f64::NAN),
            },
        }
    }
}

impl Scenario {
    /// Evaluates the points `range` (flat indices, [`Scenario::dims`] in C order) on this
    /// thread. Errors only for a range outside `0..n_points()`; each point's own failure is
    /// its status ([`Status`]) with NaN floats.
    pub fn evaluate(&self, range: Range<usize>) -> Result<MapChunk, ScenarioError> {
        let n = self.n_points();
        if range.start > range.end || range.end > n {
            return Err(ScenarioError {
                file: self.name.clone(),
                key: "range".into(),
                line: None,
                message: format!("{}..{} is not a range of points within 0..{n}", range.start, range.end),
            });
        }
        let variables = self.outputs();
        let len = range.len();
        let too_large = |what: &str| ScenarioError {
            file: self.name.clone(),
            key: "range".into(),
            line: None,
            message: format!("{len} points: {what} does not fit in memory (evaluate fewer points per call)"),
        };
        let mut columns = Vec::with_capacity(variables.len());
        for v in &variables {
            let column = match v.dtype {
                Dtype::I8 => reserved(len).map(Column::I8),
                Dtype::Bool => reserved(len).map(Column::Bool),
                Dtype::F64 => len.checked_mul(v.len()).and_then(reserved).map(Column::F64),
            };
            columns.push(column.ok_or_else(|| too_large(v.name))?);
        }
        // The multi-start runs its starts in a rayon pool; one thread here (one process per
        // core is the caller's parallelism). The answer does not depend on the thread count.
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().map_err(|e| ScenarioError {
            file: self.name.clone(),
            key: "range".into(),
            line: None,
            message: format!("cannot start the evaluation thread: {e}"),
        })?;
        pool.install(|| {
            for i in range.clone() {
                let p = self.point(i);
                for (v, c) in variables.iter().zip(columns.iter_mut()) {
                    p.push(v.name, c);
                }
            }
        });
        Ok(MapChunk { start: range.start, len, variables, columns })
    }

    /// The payload at `mass`: the reference CoM, the reference inertia scaled by
    /// `mass / payload.mass` (same shape, other density).
    pub fn payload_at(&self, mass: f64) -> Result<Payload, spacearm_dynamics::DynamicsError> {
        Payload::new(mass, Vector3::from(self.payload_com), inertia_matrix(&self.payload_inertia, mass / self.payload_mass))
    }

    /// The hand's commanded spatial acceleration (world): release `accel·d`, capture the braking
    /// `−(speed/stop_time)·d`.
    pub fn hand_accel(&self) -> [f64; 6] {
        let a = match self.kind {
            TaskKind::Release => self.accel,
            TaskKind::Capture => -self.speed / self.stop_time,
        };
        let d = self.direction;
        [a * d[0], a * d[1], a * d[2], 0.0, 0.0, 0.0]
    }

    /// The optimizer options of a grid point at `position`, `orientation` (`[x, y, z, w]`):
    /// the given limits, `solver` settings, the hand pose as a constraint for a release (a
    /// capture adds it itself).
    pub fn options(&self, position: [f64; 3], orientation: [f64; 4]) -> (Options, HandPose) {
        let pose = HandPose { position, orientation: Some(rotation_rows(orientation)), tolerance: self.tolerance };
        let hand_pose = (self.kind == TaskKind::Release).then(|| pose.clone());
        let options = Options {
            limits: Some(self.limits.clone()),
            start: None,
            multistart: MultiStart {
                starts: Some(self.starts),
                seed: self.seed,
                local: LocalSettings { max_iterations: self.max_iterations, ..Default::default() },
            },
            constraints: Constraints { hand_pose, min_singular_value: self.min_singular_value },
            base_accel_bound: None,
        };
        (options, pose)
    }

    /// The hand pose of grid point `i`: world position (m) and rotation matrix (row-major),
    /// exactly as the optimizer gets it; `None` for sampled postures or `i` out of range.
    pub fn grid_pose(&self, i: usize) -> Option<([f64; 3], [[f64; 3]; 3])> {
        let Sampling::Grid { x, y, z, orientations } = &self.sampling else { return None };
        if i >= self.n_points() {
            return None;
        }
        let idx = self.unravel(i);
        Some(([x[idx[1]], y[idx[2]], z[idx[3]]], rotation_rows(orientations[idx[4]])))
    }

    fn torque_cost(&self) -> TorqueCost {
        match self.objective {
            Objective::MaxRatio => TorqueCost::MaxRatio,
            _ => TorqueCost::SumAbs,
        }
    }

    fn point(&self, i: usize) -> Point {
        let nq = self.model.nq();
        let idx = self.unravel(i);
        let mass = self.masses[idx[0]];
        let mut p = Point::nan(nq, Status::Failed);
        let ok = match &self.sampling {
            Sampling::Grid { x, y, z, orientations } => self.grid_point(mass, [x[idx[1]], y[idx[2]], z[idx[3]]], orientations[idx[4]], &mut p),
            Sampling::Postures { .. } => self.posture_point(mass, idx[1], &mut p),
        };
        match ok {
            Ok(()) => p,
            Err(_) => {
                // Keep a sampled posture: it is the point's coordinate.
                let mut failed = Point::nan(nq, Status::Failed);
                if matches!(self.sampling, Sampling::Postures { .. }) {
                    failed.q = p.q;
                }
                failed
            }
        }
    }

    fn grid_point(&self, mass: f64, position: [f64; 3], orientation: [f64; 4], p: &mut Point) -> PointResult<()> {
        let payload = self.payload_at(mass)?;
        let (options, pose) = self.options(position, orientation);
        let cost = self.torque_cost();
        let r = match self.kind {
            TaskKind::Release => optimize_release(&self.model, self.frame, &payload, self.hand_accel(), cost, &options, None)?,
            TaskKind::Capture => {
                let capture = Capture {
                    frame: self.frame,
                    target: payload,
                    grasp: pose,
                    approach: self.direction,
                    deceleration: Deceleration::StopWithin { relative_velocity: self.speed, time: self.stop_time },
                };
                optimize_capture(&self.model, &capture, CaptureObjective::Torque(cost), &options, None)?
            }
        };
        p.status = match r.status {
            spacearm_optimize::Status::Optimal => Status::Optimal,
            spacearm_optimize::Status::MaxIterations => Status::MaxIterations,
            spacearm_optimize::Status::Stalled => Status::Stalled,
            spacearm_optimize::Status::Infeasible => {
                *p = Point::nan(p.q.len(), Status::Infeasible);
                return Ok(());
            }
        };
        p.q = r.q;
        p.tau = r.tau;
        p.sum_abs_tau = p.tau.iter().map(|t| t.abs()).sum();
        p.max_torque_ratio = r.residuals.max_torque_ratio;
        p.hand_position_error = r.residuals.hand_position;
        self.posture_quantities(&payload, p)
    }

    fn posture_point(&self, mass: f64, sample: usize, p: &mut Point) -> PointResult<()> {
        let payload = self.payload_at(mass)?;
        p.q = self.sample_posture(sample).unwrap_or_default();
        p.status = Status::Optimal;
        if self.objective != Objective::None {
            let task = self.hand_task(payload);
            let mut data = self.model.data();
            let problem = torque_problem(&self.model, &mut data, &p.q, &task)?;
            let s = solve(&problem, self.torque_cost())?;
            match s.status {
                InnerStatus::Solved => {
                    p.sum_abs_tau = s.tau.iter().map(|t| t.abs()).sum();
                    p.max_torque_ratio = s.tau.iter().zip(&self.limits).map(|(t, l)| t.abs() / l).fold(0.0, f64::max);
                    p.tau = s.tau;
                }
                InnerStatus::Infeasible { .. } => p.status = Status::Infeasible,
                other => return Err(format!("inner problem: {other:?}").into()),
            }
        }
        self.posture_quantities(&payload, p)
    }

    fn hand_task(&self, payload: Payload) -> HandTask {
        HandTask {
            frame: self.frame,
            payload,
            accel: Vector6::from(self.hand_accel()),
            limits: self.limits.clone(),
            base_accel_bound: None,
            axes: TaskAxes::ALL,
        }
    }

    /// The direction of the hand's force: `+d` (release pushes), `−d` (capture brakes).
    fn force_direction(&self) -> [f64; 3] {
        let s = if self.kind == TaskKind::Release { 1.0 } else { -1.0 };
        self.direction.map(|x| s * x)
    }

    /// What depends on the posture `p.q` only (and on `p.tau` for the base acceleration).
    fn posture_quantities(&self, payload: &Payload, p: &mut Point) -> PointResult<()> {
        let q = p.q.clone();
        let d = self.force_direction();
        if self.ime_length || self.polytope_length {
            // Six task axes with a rigid payload; a point mass has no rotational inertia, so its
            // IME lives on the force axes (docs/theory.md §4.5).
            let point_mass = self.payload_inertia.iter().all(|&x| x == 0.0);
            let (axes, dir) = if point_mass {
                (TaskAxes::LINEAR, DVector::from_column_slice(&d))
            } else {
                (TaskAxes::ALL, DVector::from_vec(vec![d[0], d[1], d[2], 0.0, 0.0, 0.0]))
            };
            let task = Task::new(self.frame).axes(axes).torque_limits(TorqueLimits::Given(self.limits.clone()));
            let mut data = self.model.data();
            if self.ime_length {
                let request = CapabilityRequest::ime(task.clone(), *payload).variant(ImeVariant::Paper);
                let mut ws = CapabilityWorkspace::new(&self.model, &request)?;
                p.ime_length = ws.evaluate(&self.model, &mut data, &q)?.length_along(&dir)?;
            }
            if self.polytope_length {
                let request = CapabilityRequest::ime(task, *payload).variant(ImeVariant::TorqueOptimal);
                let mut ws = CapabilityWorkspace::new(&self.model, &request)?;
                p.polytope_length = ws.evaluate_polytope_into(&self.model, &mut data, &q)?.length_along(&dir)?;
            }
        }
        if self.effective_mass {
            let mut data = self.model.data();
            let m = PostureObjective::EffectiveMass(self.direction).value_at(&self.model, &mut data, &q, &self.hand_task(*payload))?;
            p.effective_mass = if m.is_finite() { m } else { f64::NAN };
        }
        if self.model.is_floating() && p.tau.iter().all(|t| t.is_finite()) && self.objective != Objective::None {
            let mut sim = Simulator::with_payload(&self.model, DT, &self.state_at(&q), self.frame, payload, None)?;
            let nu_dot = sim.accelerations(&p.tau)?;
            for k in 0..6 {
                p.base_accel[k] = nu_dot[k];
            }
        }
        if self.impulse {
            self.grasp_impact(payload, p)?;
        }
        Ok(())
    }

    fn state_at(&self, q: &[f64]) -> State {
        let mut s = State::new(&self.model);
        s.q = DVector::from_column_slice(q);
        s
    }

    /// The grasp of the target drifting at `speed` along the direction onto the hand of the
    /// robot at rest at `p.q`, joints braked (docs/theory.md §6.1; as examples/capture_7dof.rs).
    fn grasp_impact(&self, target: &Payload, p: &mut Point) -> PointResult<()> {
        let s = self.state_at(&p.q);
        let mut data = self.model.data();
        s.set_base_pose_of(&mut data)?;
        let pose = frame_placement(&self.model, &mut data, &p.q, self.frame)?;
        let r = UnitQuaternion::from_matrix(&pose.rot);
        let d = Vector3::from(self.direction);
        let v = d * self.speed;
        let t = Target { body: *target, position: pose.trans, orientation: [r.i, r.j, r.k, r.w], twist: Vector6::new(v.x, v.y, v.z, 0.0, 0.0, 0.0) };
        let mut capture = spacearm_dynamics::Capture::new(self.frame, t, Grasp::At(0.0));
        capture.braked = true;
        let mut sim = Simulator::new(&self.model, DT, &s)?.with_capture(capture)?;
        let mut free = |_: f64, _: &State, _: &mut [f64]| {};
        sim.step_until_event(&mut free)?;
        let e = *sim.events().first().ok_or("the grasp did not happen")?;
        p.impulse = e.impulse.fixed_rows::<3>(0).dot(&d);
        p.energy_lost = -e.energy_change;
        let after = sim.state();
        for k in 0..6 {
            p.base_twist_after[k] = after.base_twist[k];
        }
        Ok(())
    }
}
