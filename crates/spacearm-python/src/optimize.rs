//! `spacearm.optimize_release` / `spacearm.optimize_capture` (docs/theory.md §5): the posture optimizer of
//! `spacearm-optimize`, run on a helper thread with the GIL released while the calling thread
//! watches for Ctrl-C; the progress callback re-acquires the GIL, and its exceptions stop the run.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, PoisonError};
use std::time::Duration;

use nalgebra::Matrix3;
use numpy::PyArray1;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use spacearm::optimize::{
    Capture, CaptureObjective, Constraints, Deceleration, HandPose, LocalSettings, MultiStart, Observer, OptimizeError, Options, PostureResult, Progress,
    Stage, TorqueCost, optimize_capture as rust_capture, optimize_release as rust_release,
};

use crate::convert::{array, matrix, vec_out, vector};
use crate::errors::{capability_error, kind_error, value_error};
use crate::payload::payload_arg;
use crate::robot::Robot;

fn optimize_error(e: OptimizeError) -> PyErr {
    match e {
        OptimizeError::Capability(c) => capability_error(c),
        // The Rust field `multistart.starts` is the argument `starts` here.
        OptimizeError::OutOfMemory { what, bytes } => crate::alloc::out_of_memory("starts", &what.replace("multistart.starts", "starts"), bytes),
        other => kind_error(other.kind(), other.to_string()),
    }
}

fn cost_arg(cost: &str) -> PyResult<TorqueCost> {
    match cost {
        "sum_abs" => Ok(TorqueCost::SumAbs),
        "max_ratio" => Ok(TorqueCost::MaxRatio),
        "weighted_squares" => Ok(TorqueCost::WeightedSquares),
        other => {
            Err(value_error("cost", format!("{other:?}: expected \"sum_abs\" (Σ|τᵢ|), \"max_ratio\" (max |τᵢ|/τᵢ^lim) or \"weighted_squares\" (‖L⁻¹τ‖²)")))
        }
    }
}

/// The result of a posture optimization (same fields as the Rust `PostureResult`).
#[pyclass(frozen, module = "spacearm._spacearm", name = "OptimizeResult")]
pub struct OptimizeResult {
    inner: PostureResult,
}

#[pymethods]
impl OptimizeResult {
    /// `"Optimal"`, `"MaxIterations"` (best feasible point at the iteration limit), `"Stalled"`
    /// (stopped without the KKT residual reaching its tolerance) or `"Infeasible"`.
    #[getter]
    fn status(&self) -> String {
        format!("{:?}", self.inner.status)
    }
    /// Joint angles, rad (nq,).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, &self.inner.q)
    }
    /// Joint torques for the task at `q`, N·m (nq,).
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, &self.inner.tau)
    }
    /// Joint accelerations, rad/s² (nq,).
    #[getter]
    fn accel<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, &self.inner.accel)
    }
    /// The objective at `q` (N·m for Σ|τᵢ|, kg for the effective mass, −N for the IME length).
    #[getter]
    fn cost(&self) -> f64 {
        self.inner.cost
    }
    /// The objective at `start`, or None.
    #[getter]
    fn start_cost(&self) -> Option<f64> {
        self.inner.start_cost
    }
    /// Constraint residuals re-evaluated at `q`: max_torque_ratio, hand_position (m),
    /// hand_orientation (rad), min_singular_value, min_singular_value_bound, inner (status).
    #[getter]
    fn residuals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = &self.inner.residuals;
        let d = PyDict::new(py);
        d.set_item("max_torque_ratio", r.max_torque_ratio)?;
        d.set_item("hand_position", r.hand_position)?;
        d.set_item("hand_orientation", r.hand_orientation)?;
        d.set_item("min_singular_value", r.min_singular_value)?;
        d.set_item("min_singular_value_bound", r.min_singular_value_bound)?;
        d.set_item("inner", format!("{:?}", r.inner))?;
        Ok(d)
    }
    /// The local solver's first-order criticality (KKT) measure at `q`, objective units per rad
    /// (0 exactly at a stationary point; `inf` where undefined).
    #[getter]
    fn kkt_residual(&self) -> f64 {
        self.inner.kkt_residual
    }
    #[getter]
    fn iterations(&self) -> usize {
        self.inner.iterations
    }
    #[getter]
    fn evaluations(&self) -> usize {
        self.inner.evaluations
    }
    #[getter]
    fn starts(&self) -> usize {
        self.inner.starts
    }
    /// Starts that ended at `cost` (within 0.1 %; 0 when no start is feasible). A count, not a
    /// certificate: a local optimum can be reached by several starts too; compare another `seed`.
    #[getter]
    fn best_found_by(&self) -> usize {
        self.inner.best_found_by
    }
    #[getter]
    fn wall_time_s(&self) -> f64 {
        self.inner.wall_time_s
    }
    fn __repr__(&self) -> String {
        format!(
            "OptimizeResult(status={:?}, cost={}, starts={}, best_found_by={}, wall_time_s={:.3})",
            self.inner.status, self.inner.cost, self.inner.starts, self.inner.best_found_by, self.inner.wall_time_s
        )
    }
}

#[allow(clippy::too_many_arguments)]
fn options(
    robot: &Robot,
    torque_limits: Option<&Bound<'_, PyAny>>,
    start: Option<&Bound<'_, PyAny>>,
    starts: Option<usize>,
    seed: u64,
    max_iterations: usize,
    min_singular_value: Option<f64>,
    base_accel_bound: Option<f64>,
) -> PyResult<Options> {
    let nq = robot.model().nq();
    let limits = match torque_limits.filter(|o| !o.is_none()) {
        None => None,
        Some(o) => Some(vector(o, "torque_limits", nq, &format!("one limit per joint, N·m, nq = {nq}"))?),
    };
    let start = match start.filter(|o| !o.is_none()) {
        None => None,
        Some(o) => Some(robot.q_arg(o).map_err(|e| value_error("start", e))?),
    };
    if max_iterations == 0 {
        return Err(value_error("max_iterations", "must be at least 1"));
    }
    Ok(Options {
        limits,
        start,
        multistart: MultiStart { starts, seed, local: LocalSettings { max_iterations, ..Default::default() } },
        constraints: Constraints { hand_pose: None, min_singular_value },
        base_accel_bound,
    })
}

fn hand_pose(position: &Bound<'_, PyAny>, orientation: Option<&Bound<'_, PyAny>>, tolerance: f64) -> PyResult<HandPose> {
    let position = array::<3>(position, "grasp_position", "hand position in the world, m")?;
    let orientation = match orientation.filter(|o| !o.is_none()) {
        None => None,
        Some(o) => {
            let m = Matrix3::from_row_slice(&matrix(o, "grasp_orientation", 3, 3, "hand rotation matrix in the world")?);
            let (orthonormality_error, determinant) = ((m.transpose() * m - Matrix3::identity()).abs().max(), m.determinant());
            if !(orthonormality_error <= 1e-9 && determinant > 0.0) {
                return Err(value_error(
                    "grasp_orientation",
                    format!("not a rotation matrix: max |RᵀR − I| = {orthonormality_error:e} (must be below 1e-9) and det R = {determinant} (must be +1)"),
                ));
            }
            Some([[m[(0, 0)], m[(0, 1)], m[(0, 2)]], [m[(1, 0)], m[(1, 1)], m[(1, 2)]], [m[(2, 0)], m[(2, 1)], m[(2, 2)]]])
        }
    };
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return Err(value_error("tolerance", format!("{tolerance} (the accepted hand pose error, m and rad: must be finite and > 0)")));
    }
    Ok(HandPose { position, orientation, tolerance })
}

/// A `progress` argument: None or a callable (anything else is a `TypeError` at the call).
fn progress_arg(progress: Option<Py<PyAny>>, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
    match progress {
        Some(p) if p.is_none(py) => Ok(None),
        Some(p) if !p.bind(py).is_callable() => {
            let ty = p.bind(py).get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
            Err(PyTypeError::new_err(format!("progress: expected a callable progress(finished, total) or None, got {ty}")))
        }
        p => Ok(p),
    }
}

/// How often the calling thread looks for Ctrl-C while the optimizer runs.
const SIGNAL_POLL: Duration = Duration::from_millis(20);

/// Runs the optimizer `f` on a helper thread with the GIL released, while this (the calling,
/// usually main) thread polls `Python::check_signals` every [`SIGNAL_POLL`]: a signal
/// (Ctrl-C's `KeyboardInterrupt`) or an exception from `progress(finished, total)` — called
/// under the GIL after each finished local solve — cancels the run through its observer
/// (`ControlFlow::Break`: the workers stop after their current local solve), and that exception
/// object is raised, unchanged (`SystemExit`, `KeyboardInterrupt` included). The callback is
/// not called again once one call raised.
fn run_cancellable<T: Send>(py: Python<'_>, progress: Option<Py<PyAny>>, f: impl FnOnce(Observer<'_>) -> Result<T, OptimizeError> + Send) -> PyResult<T> {
    let raised: Mutex<Option<PyErr>> = Mutex::new(None);
    let cancel = AtomicBool::new(false);
    let stop_with = |e: PyErr| {
        let mut slot = raised.lock().unwrap_or_else(PoisonError::into_inner);
        slot.get_or_insert(e);
        cancel.store(true, Ordering::SeqCst);
    };
    let observer = |p: Progress| -> ControlFlow<()> {
        if cancel.load(Ordering::SeqCst) {
            return ControlFlow::Break(());
        }
        if let (Some(cb), Stage::Solving) = (&progress, p.stage) {
            // Under the GIL: look at `cancel` again (another worker's call may have raised while
            // this one waited for the GIL) and record an exception before the GIL is released,
            // so that no call starts after one raised.
            let stopped = Python::attach(|py| {
                if cancel.load(Ordering::SeqCst) {
                    return true;
                }
                cb.call1(py, (p.finished, p.total)).map_err(stop_with).is_err()
            });
            if stopped {
                return ControlFlow::Break(());
            }
        }
        ControlFlow::Continue(())
    };
    let caller = std::thread::current();
    let result = std::thread::scope(|s| {
        let worker = s.spawn(|| {
            let r = f(&observer);
            caller.unpark();
            r
        });
        while !worker.is_finished() {
            py.detach(|| std::thread::park_timeout(SIGNAL_POLL));
            if !worker.is_finished()
                && let Err(e) = py.check_signals()
            {
                stop_with(e);
            }
        }
        worker.join()
    });
    let result = match result {
        Ok(r) => r,
        Err(panic) => std::panic::resume_unwind(panic),
    };
    // An exception (the callback's, or a signal's) wins over what the run returned.
    if let Some(e) = raised.into_inner().unwrap_or_else(PoisonError::into_inner) {
        return Err(e);
    }
    result.map_err(optimize_error)
}

/// Least-torque posture for pushing `payload` held at `frame` with hand acceleration `accel`
/// (world, [ax, ay, az, αx, αy, αz], m/s² and rad/s²) from rest (docs/theory.md §5).
///
/// `payload`: a `spacearm.Payload` whose `com` and `inertia` are given in the HAND frame (they turn
/// with the hand as the posture changes: at each candidate posture `W` is built with `c = R c_h`,
/// `I_c = R I_h Rᵀ`, docs/theory.md §4.3), or a mass in kg (a point mass at the hand point). `cost`: "sum_abs" | "max_ratio" |
/// "weighted_squares". `torque_limits`: None (the model's effort limits) or (nq,). `start`: a
/// posture to start from and compare with. `starts` seeded random starts (reproducible for the
/// same `seed`, whatever the thread count); None: 128 without a grasp pose (pooled starts, a short
/// screening), 24 with one (the best of a pool restored onto the pose, each solved to the end). Optional `grasp_position` (3,) / `grasp_orientation`
/// (3, 3) keep the hand at a pose (to `tolerance`), `min_singular_value` keeps σ_min(J*) above a
/// bound, `base_accel_bound` bounds the base's angular acceleration (rad/s²). `progress(finished,
/// total)` is called after each local solve.
#[pyfunction]
#[pyo3(signature = (robot, frame, payload, accel, cost="sum_abs", torque_limits=None, start=None, starts=None, seed=1, max_iterations=150,
    grasp_position=None, grasp_orientation=None, tolerance=1e-6, min_singular_value=None, base_accel_bound=None, progress=None))]
#[allow(clippy::too_many_arguments)]
pub fn optimize_release(
    py: Python<'_>,
    robot: &Robot,
    frame: &str,
    payload: &Bound<'_, PyAny>,
    accel: &Bound<'_, PyAny>,
    cost: &str,
    torque_limits: Option<&Bound<'_, PyAny>>,
    start: Option<&Bound<'_, PyAny>>,
    starts: Option<usize>,
    seed: u64,
    max_iterations: usize,
    grasp_position: Option<&Bound<'_, PyAny>>,
    grasp_orientation: Option<&Bound<'_, PyAny>>,
    tolerance: f64,
    min_singular_value: Option<f64>,
    base_accel_bound: Option<f64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<OptimizeResult> {
    let progress = progress_arg(progress, py)?;
    let frame_id = robot.frame_arg(frame)?;
    let payload = payload_arg(payload, "payload")?;
    let accel = array::<6>(accel, "accel", "hand acceleration [ax, ay, az, αx, αy, αz], world, m/s² and rad/s²")?;
    let cost = cost_arg(cost)?;
    let mut opts = options(robot, torque_limits, start, starts, seed, max_iterations, min_singular_value, base_accel_bound)?;
    if let Some(p) = grasp_position.filter(|o| !o.is_none()) {
        opts.constraints.hand_pose = Some(hand_pose(p, grasp_orientation, tolerance)?);
    }
    let model_arc = robot.model();
    let model = &*model_arc;
    let r = run_cancellable(py, progress, |cb| rust_release(model, frame_id, &payload, accel, cost, &opts, Some(cb)))?;
    Ok(OptimizeResult { inner: r })
}

/// Best posture for catching `target` (a `Payload` in the hand frame as it will be held, rotated
/// with the hand at each candidate posture; or a mass) at the grasp pose
/// (`grasp_position` (3,), optional `grasp_orientation` (3, 3), world) while braking it: the target
/// moves along the unit world direction `approach` relative to the hand, and is decelerated by
/// `deceleration` m/s², or stopped from `relative_velocity` m/s within `stop_time` s.
/// `objective`: "torque" (the inner `cost`), "effective_mass" (dᵀ(W·S)d along the approach, kg)
/// or "ime_length" (the IME's length along the braking force, maximized). Other arguments as in
/// `optimize_release`.
#[pyfunction]
#[pyo3(signature = (robot, frame, target, grasp_position, approach, grasp_orientation=None, tolerance=1e-6, deceleration=None, relative_velocity=None,
    stop_time=None, objective="torque", cost="sum_abs", torque_limits=None, start=None, starts=None, seed=1, max_iterations=150,
    min_singular_value=None, base_accel_bound=None, progress=None))]
#[allow(clippy::too_many_arguments)]
pub fn optimize_capture(
    py: Python<'_>,
    robot: &Robot,
    frame: &str,
    target: &Bound<'_, PyAny>,
    grasp_position: &Bound<'_, PyAny>,
    approach: &Bound<'_, PyAny>,
    grasp_orientation: Option<&Bound<'_, PyAny>>,
    tolerance: f64,
    deceleration: Option<f64>,
    relative_velocity: Option<f64>,
    stop_time: Option<f64>,
    objective: &str,
    cost: &str,
    torque_limits: Option<&Bound<'_, PyAny>>,
    start: Option<&Bound<'_, PyAny>>,
    starts: Option<usize>,
    seed: u64,
    max_iterations: usize,
    min_singular_value: Option<f64>,
    base_accel_bound: Option<f64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<OptimizeResult> {
    let progress = progress_arg(progress, py)?;
    let frame_id = robot.frame_arg(frame)?;
    let target = payload_arg(target, "target")?;
    let grasp = hand_pose(grasp_position, grasp_orientation, tolerance)?;
    let approach = array::<3>(approach, "approach", "unit direction of the target's velocity relative to the hand, world")?;
    let deceleration = match (deceleration, relative_velocity, stop_time) {
        (Some(a), None, None) => Deceleration::Accel(a),
        (None, Some(v), Some(t)) => Deceleration::StopWithin { relative_velocity: v, time: t },
        _ => return Err(value_error("deceleration", "give either deceleration (m/s²) or both relative_velocity (m/s) and stop_time (s)")),
    };
    let objective = match objective {
        "torque" => CaptureObjective::Torque(cost_arg(cost)?),
        "effective_mass" => CaptureObjective::EffectiveMass,
        "ime_length" => CaptureObjective::ImeLength,
        other => return Err(value_error("objective", format!("{other:?}: expected \"torque\", \"effective_mass\" or \"ime_length\""))),
    };
    let opts = options(robot, torque_limits, start, starts, seed, max_iterations, min_singular_value, base_accel_bound)?;
    let capture = Capture { frame: frame_id, target, grasp, approach, deceleration };
    let model_arc = robot.model();
    let model = &*model_arc;
    let r = run_cancellable(py, progress, |cb| rust_capture(model, &capture, objective, &opts, Some(cb)))?;
    Ok(OptimizeResult { inner: r })
}
