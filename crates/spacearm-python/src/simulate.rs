//! `robot.simulate(...)`: the free-floating RK4 simulation with an optional payload release
//! (`spacearm::dynamics::Simulator`), recorded into numpy arrays. The payload is given in the
//! frame that holds it (hand axes, docs/theory.md §4.3) and welded to that frame as it moves;
//! after the release it is a free rigid body whose frame starts as the hand frame.

use std::num::NonZeroUsize;

use nalgebra::{DVector, Vector6};
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods};
use pyo3::prelude::*;
use spacearm::dynamics::{ContactMode, DynamicsError, Payload as RustPayload, Simulator, State};
use spacearm::model::{FrameId, Model};

use crate::convert::{array, owned_out, vector};
use crate::errors::{dynamics_error, value_error};
use crate::payload::payload_arg;
use crate::robot::Robot;

/// More steps than this in one call is refused (a typo in `duration` or `dt`, not a simulation).
/// The record's memory is bounded separately (`Record::try_new`, `record_every`).
const MAX_STEPS: usize = 10_000_000_000;
/// Steps between two checks for Ctrl-C while the GIL is released.
const CHUNK: usize = 20_000;

/// Where the joint torques come from.
enum Torque {
    Zero,
    Constant(Vec<f64>),
    /// One row of `nq` torques per step (held during the step), row-major.
    PerStep(Vec<f64>),
    /// `torque(t, q, qd) -> (nq,)`, called at every RK4 stage.
    Callable(Py<PyAny>),
}

/// The recorded samples, one row per sample.
#[derive(Default)]
struct Record {
    n: usize,
    time: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    base_position: Vec<f64>,
    base_orientation: Vec<f64>,
    base_twist: Vec<f64>,
    linear_momentum: Vec<f64>,
    angular_momentum: Vec<f64>,
    attached: Vec<bool>,
    payload_position: Vec<f64>,
    payload_orientation: Vec<f64>,
    payload_twist: Vec<f64>,
    payload_com: Vec<f64>,
    /// Per sample and contact: mode (0 off, 1 stick, 2 slide) and force (3).
    nc: usize,
    contact_modes: Vec<i8>,
    contact_forces: Vec<f64>,
    lock_torques: Vec<f64>,
}

impl Record {
    /// Bytes of one sample for `nq` joints: time, q, qd, base (3 + 4 + 6), momentum (3 + 3),
    /// attached, payload (3 + 4 + 6 + 3).
    fn sample_bytes(nq: usize, nc: usize) -> u128 {
        8 * (1 + 3 * nq as u128 + 13 + 6 + 16 + 3 * nc as u128) + 1 + nc as u128
    }

    /// An empty record with room for `samples` samples, reserved up front; `MemoryError` naming
    /// the size and the arguments when that cannot be allocated (never an abort).
    fn try_new(samples: usize, nq: usize, nc: usize, args: &str) -> PyResult<Self> {
        let bytes = samples as u128 * Self::sample_bytes(nq, nc);
        let refuse = || {
            crate::errors::kind_error(
                spacearm::model::ErrorKind::OutOfMemory,
                format!(
                    "the trajectory record of {samples} samples ({args}) needs {bytes} bytes ({:.1} GB), which could not be allocated; record fewer samples with record_every=k or a shorter duration",
                    bytes as f64 / 1e9
                ),
            )
        };
        // One probe of the whole size first: with overcommit the parts could each succeed and
        // together exceed the memory, failing later, page by page.
        let mut whole = Vec::<u8>::new();
        whole.try_reserve_exact(usize::try_from(bytes).map_err(|_| refuse())?).map_err(|_| refuse())?;
        drop(std::hint::black_box(whole));
        let mut r = Record::default();
        let k = |n: usize| samples.checked_mul(n).ok_or_else(refuse);
        r.time.try_reserve_exact(samples).map_err(|_| refuse())?;
        r.q.try_reserve_exact(k(nq)?).map_err(|_| refuse())?;
        r.qd.try_reserve_exact(k(nq)?).map_err(|_| refuse())?;
        r.base_position.try_reserve_exact(k(3)?).map_err(|_| refuse())?;
        r.base_orientation.try_reserve_exact(k(4)?).map_err(|_| refuse())?;
        r.base_twist.try_reserve_exact(k(6)?).map_err(|_| refuse())?;
        r.linear_momentum.try_reserve_exact(k(3)?).map_err(|_| refuse())?;
        r.angular_momentum.try_reserve_exact(k(3)?).map_err(|_| refuse())?;
        r.attached.try_reserve_exact(samples).map_err(|_| refuse())?;
        r.payload_position.try_reserve_exact(k(3)?).map_err(|_| refuse())?;
        r.payload_orientation.try_reserve_exact(k(4)?).map_err(|_| refuse())?;
        r.payload_twist.try_reserve_exact(k(6)?).map_err(|_| refuse())?;
        r.payload_com.try_reserve_exact(k(3)?).map_err(|_| refuse())?;
        r.nc = nc;
        r.contact_modes.try_reserve_exact(k(nc)?).map_err(|_| refuse())?;
        r.contact_forces.try_reserve_exact(k(3 * nc)?).map_err(|_| refuse())?;
        r.lock_torques.try_reserve_exact(k(nq)?).map_err(|_| refuse())?;
        Ok(r)
    }

    fn push(&mut self, sim: &mut Simulator) {
        let s = sim.state();
        let (p, l) = sim.momentum();
        self.n += 1;
        self.time.push(sim.time());
        self.q.extend_from_slice(s.q.as_slice());
        self.qd.extend_from_slice(s.qd.as_slice());
        self.base_position.extend_from_slice(s.base_position.as_slice());
        self.base_orientation.extend_from_slice(&s.base_orientation);
        self.base_twist.extend_from_slice(s.base_twist.as_slice());
        self.linear_momentum.extend_from_slice(p.as_slice());
        self.angular_momentum.extend_from_slice(l.as_slice());
        self.attached.push(sim.is_attached());
        for c in sim.contacts() {
            self.contact_modes.push(match c.mode {
                ContactMode::Off => 0,
                ContactMode::Stick => 1,
                ContactMode::Slide => 2,
            });
            self.contact_forces.extend_from_slice(c.force.as_slice());
        }
        self.lock_torques.extend_from_slice(sim.lock_torques());
        match sim.payload_state() {
            Some(ps) => {
                self.payload_position.extend_from_slice(ps.position.as_slice());
                self.payload_orientation.extend_from_slice(&ps.orientation);
                self.payload_twist.extend_from_slice(ps.twist.as_slice());
                self.payload_com.extend_from_slice(ps.com.as_slice());
            }
            None => {
                self.payload_position.extend_from_slice(&[f64::NAN; 3]);
                self.payload_orientation.extend_from_slice(&[f64::NAN; 4]);
                self.payload_twist.extend_from_slice(&[f64::NAN; 6]);
                self.payload_com.extend_from_slice(&[f64::NAN; 3]);
            }
        }
    }
}

/// Steps `first..last` (1-based step numbers), recording every `every`-th and the final one.
fn advance<F>(sim: &mut Simulator, rec: &mut Record, first: usize, last: usize, total: usize, every: usize, torque: &mut F) -> Result<(), DynamicsError>
where
    F: FnMut(usize, f64, &State, &mut [f64]),
{
    for k in first..=last {
        // `k - 1` is the index of the step being taken (0-based), for per-step torques.
        let mut f = |t: f64, s: &State, tau: &mut [f64]| torque(k - 1, t, s, tau);
        sim.step(&mut f)?;
        if k % every == 0 || k == total {
            rec.push(sim);
        }
    }
    Ok(())
}

fn torque_arg(obj: Option<&Bound<'_, PyAny>>, nq: usize, steps: usize) -> PyResult<Torque> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(Torque::Zero);
    };
    if obj.is_callable() {
        return Ok(Torque::Callable(obj.clone().unbind()));
    }
    let a = crate::convert::float_array(obj, "torque")?;
    if a.shape == [nq] {
        return Ok(Torque::Constant(vector(obj, "torque", nq, "joint torques, N·m or N")?));
    }
    if a.shape == [steps, nq] {
        crate::convert::check_finite("torque", &a)?;
        return Ok(Torque::PerStep(a.data));
    }
    Err(value_error(
        "torque",
        format!("expected a callable torque(t, q, qd), shape ({nq},) (constant) or ({steps}, {nq}) (one row per step), got shape {:?}", a.shape),
    ))
}

#[pymethods]
impl Robot {
    /// Simulates the free-floating robot (floating base only) for `duration` s with fixed RK4
    /// steps `dt` (s), from joint positions `q` (default `neutral()`), joint velocities `qd` and
    /// base twist `base_twist` (base frame; default at rest) at the robot's base pose, under the
    /// robot's gravity (zero by default: orbit).
    ///
    /// `torque`: None (zero), an (nq,) constant, an (steps, nq) array with one row per step
    /// (held during the step; steps = round(duration / dt)), or a callable
    /// `torque(t, q, qd) -> (nq,)` called at every RK4 stage (N·m or N).
    /// `payload` (a `spacearm.Payload`, in the hand frame (docs/theory.md §4.3), or a
    /// mass) is welded to `frame` and released at `release_time` s (None: never); from then on
    /// it flies free (torque-free rigid body) and the robot continues alone.
    /// `contacts`, `locks`, `capture` (docs/theory.md §6): point contacts with planes, joint
    /// locks and the capture of a free target, as dicts (see `Robot.simulate` in the stubs);
    /// their events are located to 1e-9 s and listed in `Trajectory.events`.
    /// Records the start, every `record_every`-th step and the end into a `Trajectory`.
    #[pyo3(signature = (duration, dt = 0.001, q = None, qd = None, base_twist = None, torque = None, payload = None, frame = None, release_time = None, record_every = 1, contacts = None, locks = None, capture = None))]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        duration: f64,
        dt: f64,
        q: Option<&Bound<'py, PyAny>>,
        qd: Option<&Bound<'py, PyAny>>,
        base_twist: Option<&Bound<'py, PyAny>>,
        torque: Option<&Bound<'py, PyAny>>,
        payload: Option<&Bound<'py, PyAny>>,
        frame: Option<&str>,
        release_time: Option<f64>,
        record_every: usize,
        contacts: Option<&Bound<'py, PyAny>>,
        locks: Option<&Bound<'py, PyAny>>,
        capture: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Trajectory> {
        let events = Events {
            contacts: contacts.filter(|o| !o.is_none()).map(|o| crate::simulate_events::contacts_arg(self, o)).transpose()?.unwrap_or_default(),
            locks: locks.filter(|o| !o.is_none()).map(|o| crate::simulate_events::locks_arg(self, o)).transpose()?.unwrap_or_default(),
            capture: capture.filter(|o| !o.is_none()).map(|o| crate::simulate_events::capture_arg(self, o)).transpose()?,
        };
        run(self, py, duration, dt, q, qd, base_twist, torque, payload, frame, release_time, record_every, events)
    }
}

/// The contacts, locks and capture of a simulation.
struct Events {
    contacts: Vec<spacearm::dynamics::Contact>,
    locks: Vec<spacearm::dynamics::JointLock>,
    capture: Option<spacearm::dynamics::Capture>,
}

/// Simulation entry point, called from `Robot.simulate`. `payload`: a hand-frame `Payload`
/// (`com` from the origin of `frame`, `inertia` about the CoM, both in the axes of `frame`) or a
/// mass in kg (a point mass at the frame's origin), passed to `Simulator::with_payload` as is.
#[allow(clippy::too_many_arguments)]
fn run<'py>(
    robot: &Robot,
    py: Python<'py>,
    duration: f64,
    dt: f64,
    q: Option<&Bound<'py, PyAny>>,
    qd: Option<&Bound<'py, PyAny>>,
    base_twist: Option<&Bound<'py, PyAny>>,
    torque: Option<&Bound<'py, PyAny>>,
    payload: Option<&Bound<'py, PyAny>>,
    frame: Option<&str>,
    release_time: Option<f64>,
    record_every: usize,
    events: Events,
) -> PyResult<Trajectory> {
    let model_arc = robot.model();
    let model: &Model = &model_arc;
    if !model.is_floating() {
        return Err(value_error("robot", "the simulator is for a floating base (Robot.from_urdf(..., base=\"floating\"))"));
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(value_error("dt", format!("{dt} s; it must be finite and > 0")));
    }
    if !(duration.is_finite() && duration >= 0.0) {
        return Err(value_error("duration", format!("{duration} s; it must be finite and >= 0")));
    }
    let steps_f = (duration / dt).round();
    if steps_f > MAX_STEPS as f64 {
        return Err(value_error("duration", format!("{duration} s at dt = {dt} s is {steps_f} steps, more than {MAX_STEPS}")));
    }
    let steps = steps_f as usize;
    let every_nz = NonZeroUsize::new(record_every).ok_or_else(|| value_error("record_every", "must be >= 1"))?;
    let every = every_nz.get();
    let nq = model.nq();
    let q0 = match q.filter(|o| !o.is_none()) {
        None => model.neutral(),
        Some(o) => robot.q_arg(o)?,
    };
    let qd0 = match qd.filter(|o| !o.is_none()) {
        None => vec![0.0; nq],
        Some(o) => vector(o, "qd", nq, &format!("joint velocities in rad/s or m/s, nq = {nq}"))?,
    };
    let twist = match base_twist.filter(|o| !o.is_none()) {
        None => [0.0; 6],
        Some(o) => array::<6>(o, "base_twist", "base twist [v; w] in the base frame, m/s and rad/s")?,
    };
    let torque = torque_arg(torque, nq, steps)?;
    let attachment: Option<(FrameId, RustPayload)> = match (payload.filter(|o| !o.is_none()), frame) {
        (None, None) => None,
        (Some(_), None) => return Err(value_error("frame", "a payload needs the frame it is held at")),
        (None, Some(_)) => return Err(value_error("payload", "a frame was given without a payload")),
        (Some(p), Some(f)) => Some((robot.frame_arg(f)?, payload_arg(p, "payload")?)),
    };
    if release_time.is_some() && attachment.is_none() {
        return Err(value_error("release_time", "there is no payload to release"));
    }
    // The robot's base pose, as every other method uses it (gravity is the model's).
    // The quaternion exactly as given to set_base_pose (its sign too): the sample at t = 0
    // reports what the user gave.
    let (base, quat) = {
        let s = robot.lock(py);
        (s.data.base_pose(), s.data.base_quaternion())
    };
    let initial = State {
        base_position: base.trans,
        base_orientation: quat,
        base_twist: Vector6::from_column_slice(&twist),
        q: DVector::from_vec(q0),
        qd: DVector::from_vec(qd0),
    };
    let mut sim = match &attachment {
        None => Simulator::new(model, dt, &initial),
        Some((f, p)) => Simulator::with_payload(model, dt, &initial, *f, p, release_time),
    }
    .map_err(sim_error)?;
    if events.capture.is_some() && attachment.is_some() {
        return Err(value_error("capture", "a capture welds the target on as the payload; give either payload or capture"));
    }
    let nc = events.contacts.len();
    if nc > 0 {
        sim = sim.with_contacts(&events.contacts).map_err(sim_error)?;
    }
    if let Some(c) = events.capture {
        sim = sim.with_capture(c).map_err(sim_error)?;
    }
    if !events.locks.is_empty() {
        sim = sim.with_locks(&events.locks).map_err(sim_error)?;
    }

    let samples = Simulator::recorded_samples(steps, every_nz);
    let mut rec = Record::try_new(samples, nq, nc, &format!("duration = {duration} s, dt = {dt} s, record_every = {every}"))?;
    rec.push(&mut sim);
    match torque {
        Torque::Callable(f) => {
            let failure: std::cell::RefCell<Option<PyErr>> = std::cell::RefCell::new(None);
            let mut call = |_: usize, t: f64, s: &State, tau: &mut [f64]| {
                if failure.borrow().is_some() {
                    return;
                }
                let result = (|| -> PyResult<Vec<f64>> {
                    let out = f.bind(py).call1((t, crate::convert::vec_out(py, s.q.as_slice()), crate::convert::vec_out(py, s.qd.as_slice())))?;
                    vector(&out, "torque(t, q, qd)", nq, "joint torques returned by the callable, N·m or N")
                })();
                match result {
                    Ok(v) => tau.copy_from_slice(&v),
                    Err(e) => *failure.borrow_mut() = Some(e),
                }
            };
            for k in 1..=steps {
                let r = advance(&mut sim, &mut rec, k, k, steps, every, &mut call);
                if let Some(e) = failure.borrow_mut().take() {
                    return Err(e);
                }
                r.map_err(sim_error)?;
            }
        }
        other => {
            let mut hold = |k: usize, _: f64, _: &State, tau: &mut [f64]| match &other {
                Torque::Zero | Torque::Callable(_) => {}
                Torque::Constant(v) => tau.copy_from_slice(v),
                Torque::PerStep(rows) => tau.copy_from_slice(&rows[k * nq..(k + 1) * nq]),
            };
            let mut first = 1;
            while first <= steps {
                let last = (first + CHUNK - 1).min(steps);
                py.detach(|| advance(&mut sim, &mut rec, first, last, steps, every, &mut hold)).map_err(sim_error)?;
                py.check_signals()?;
                first = last + 1;
            }
        }
    }
    let log = crate::simulate_events::events_out(py, sim.events())?.unbind();
    Trajectory::from_record(py, rec, nq, release_time, log)
}

fn sim_error(e: DynamicsError) -> PyErr {
    match e {
        DynamicsError::BadPayload { field, reason } => value_error(field, reason),
        DynamicsError::BadEvent { field, reason } => value_error(field, reason),
        DynamicsError::NonFinite { arg, index, value } => value_error("torque", format!("{arg}[{index}] is not finite ({value}) during the simulation")),
        // NonFiniteError (a ValueError) and MemoryError, by kind.
        e @ (DynamicsError::Diverged { .. } | DynamicsError::OutOfMemory { .. }) => crate::errors::kind_error(e.kind(), e.to_string()),
        other => dynamics_error(other),
    }
}

/// A recorded simulation: one row per sample (the start, every `record_every`-th step, the end).
/// Payload columns are NaN before the release (and without a payload).
#[pyclass(frozen, module = "spacearm._spacearm", name = "Trajectory")]
pub struct Trajectory {
    /// (n,) s.
    #[pyo3(get)]
    time: Py<PyArrayDyn<f64>>,
    /// (n, nq) joint positions, rad or m.
    #[pyo3(get)]
    q: Py<PyArrayDyn<f64>>,
    /// (n, nq) joint velocities.
    #[pyo3(get)]
    qd: Py<PyArrayDyn<f64>>,
    /// (n, 3) base origin in the world, m.
    #[pyo3(get)]
    base_position: Py<PyArrayDyn<f64>>,
    /// (n, 4) base orientation, unit quaternion [x, y, z, w].
    #[pyo3(get)]
    base_orientation: Py<PyArrayDyn<f64>>,
    /// (n, 6) base twist [v; w] in the base frame, m/s and rad/s.
    #[pyo3(get)]
    base_twist: Py<PyArrayDyn<f64>>,
    /// (n, 3) total linear momentum of robot and payload, N·s (world).
    #[pyo3(get)]
    linear_momentum: Py<PyArrayDyn<f64>>,
    /// (n, 3) total angular momentum about the world origin, N·m·s.
    #[pyo3(get)]
    angular_momentum: Py<PyArrayDyn<f64>>,
    /// (n,) bool, the payload is still held.
    #[pyo3(get)]
    attached: Py<PyArray1<bool>>,
    /// (n, 3) the released payload's frame origin, m.
    #[pyo3(get)]
    payload_position: Py<PyArrayDyn<f64>>,
    /// (n, 4) its orientation [x, y, z, w] (world ← payload frame; the hand frame's at the release).
    #[pyo3(get)]
    payload_orientation: Py<PyArrayDyn<f64>>,
    /// (n, 6) its twist [v; w], world-aligned at its frame origin.
    #[pyo3(get)]
    payload_twist: Py<PyArrayDyn<f64>>,
    /// (n, 3) its centre of mass in the world, m (`payload_position + R com`, `com` in hand axes).
    #[pyo3(get)]
    payload_com: Py<PyArrayDyn<f64>>,
    /// The release time asked for (s), or None.
    #[pyo3(get)]
    release_time: Option<f64>,
    /// (n, nc) int8 contact modes: 0 off, 1 sticking, 2 sliding (contacts in the order given).
    #[pyo3(get)]
    contact_modes: Py<PyArrayDyn<i8>>,
    /// (n, nc, 3) contact forces on the robot, world axes, N.
    #[pyo3(get)]
    contact_forces: Py<PyArrayDyn<f64>>,
    /// (n, nq) lock torques (constraint torques of locked joints; 0 when free), N·m or N.
    #[pyo3(get)]
    lock_torques: Py<PyArrayDyn<f64>>,
    /// The events, in time order: dicts `{"time": s, "kind": "capture" | "release" |
    /// "touchdown" | "liftoff" | "slip" | "stick" | "lock" | "unlock", "index": contact or joint
    /// (None for capture, release), "impulse": (6,) (docs: `spacearm::dynamics::Event`),
    /// "energy_change": J}`.
    #[pyo3(get)]
    events: Py<pyo3::types::PyList>,
}

impl Trajectory {
    fn from_record(py: Python<'_>, r: Record, nq: usize, release_time: Option<f64>, events: Py<pyo3::types::PyList>) -> PyResult<Self> {
        let n = r.n;
        let f = |shape: &[usize], v: Vec<f64>| -> PyResult<Py<PyArrayDyn<f64>>> { Ok(owned_out(py, shape, v)?.unbind()) };
        Ok(Trajectory {
            time: f(&[n], r.time)?,
            q: f(&[n, nq], r.q)?,
            qd: f(&[n, nq], r.qd)?,
            base_position: f(&[n, 3], r.base_position)?,
            base_orientation: f(&[n, 4], r.base_orientation)?,
            base_twist: f(&[n, 6], r.base_twist)?,
            linear_momentum: f(&[n, 3], r.linear_momentum)?,
            angular_momentum: f(&[n, 3], r.angular_momentum)?,
            attached: PyArray1::from_slice(py, &r.attached).unbind(),
            payload_position: f(&[n, 3], r.payload_position)?,
            payload_orientation: f(&[n, 4], r.payload_orientation)?,
            payload_twist: f(&[n, 6], r.payload_twist)?,
            payload_com: f(&[n, 3], r.payload_com)?,
            release_time,
            contact_modes: numpy::PyArray1::from_vec(py, r.contact_modes).reshape(vec![n, r.nc])?.unbind(),
            contact_forces: f(&[n, r.nc, 3], r.contact_forces)?,
            lock_torques: f(&[n, nq], r.lock_torques)?,
            events,
        })
    }
}

#[pymethods]
impl Trajectory {
    fn __len__(&self, py: Python<'_>) -> usize {
        self.attached.bind(py).len().unwrap_or(0)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!("Trajectory(samples={}, release_time={})", self.__len__(py), self.release_time.map_or("None".to_string(), |t| t.to_string()))
    }
}
