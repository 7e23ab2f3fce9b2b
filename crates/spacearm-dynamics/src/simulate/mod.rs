//! Free-floating simulation (docs/theory.md §4): the robot in orbit under joint torques, its base free, the
//! total momentum conserved, optionally carrying a payload it releases at a given time.
//!
//! - **Equations of motion.** `ν̇ = ABA(q, ν, [0; τ])` ([`aba`](fn@crate::aba)), with
//!   `ν = [V_b; q̇]`, `V_b = [v; ω]` in the base frame at the base origin (docs/theory.md §0), plus the base
//!   kinematics `ṗ_b = R_b v` and `Q̇_b = ½ Q_b ⊗ (0, ω)` (unit quaternion `Q_b`, world from base).
//!   ABA's base acceleration is that of the base-frame twist components, so it is `V̇_b` as is.
//! - **Integrator.** Classical 4th-order Runge–Kutta on the state `(p_b, Q_b, q, V_b, q̇)` with the
//!   quaternion as a vector of ℝ⁴ (its kinematics is linear and keeps the norm in exact
//!   arithmetic); the quaternion is renormalized after every step, and each RK4 stage evaluates
//!   the dynamics and the torque callback at the normalized quaternion and the stage time.
//!   Order 4 in `dt` for positions, velocities and orientation (checked in the tests).
//! - **Payload.** A rigid [`Payload`], described in the frame that holds it (CoM offset from the
//!   frame's origin and inertia about the CoM, both in that frame's axes; docs/theory.md §4.3),
//!   can be welded to that frame: until its release it is part of the robot (a model with an
//!   extra link on a fixed joint to the frame's link, so `nq`, `nv` and the joint order are
//!   unchanged); at the release time the robot continues alone from the same
//!   `(p_b, Q_b, q, V_b, q̇)` (positions and velocities are continuous; accelerations jump) and
//!   the payload flies as a free rigid body whose body frame is the hand frame at the release:
//!   its CoM moves with constant velocity (plus the model's gravity, zero by default in orbit)
//!   and it turns by Euler's torque-free equations `I ω̇ = −ω × I ω` (body axes, so `I` is the
//!   payload's hand-frame inertia as given), so its angular momentum is constant too. (A
//!   constant angular velocity would be wrong for a payload not spinning about a principal axis.)
//! - **Momentum.** [`Simulator::momentum`] and every [`Sample`] give the total linear momentum
//!   `P` (N·s) and angular momentum `L` (N·m·s) about the world origin, world axes, of robot and
//!   payload, attached or free: in free flight (zero gravity, no base wrench) both are constant,
//!   and RK4 conserves them to its truncation error.
//!
//! - **Events** (docs/theory.md §6): point contacts with planes ([`Contact`], Coulomb friction:
//!   sticking, sliding, lift-off, touch-down as a plastic impact), joint locks ([`JointLock`]) and
//!   the capture of a free [`Target`] ([`Capture`]: a plastic 6-D impact, then the target is the
//!   welded payload). While a contact or lock is active, every RK4 stage solves the KKT system of
//!   the active constraints instead of ABA (`constrained.rs`). State events are located to
//!   [`EVENT_TIME_TOL`] by bisecting the step (`located.rs`), applied (`impacts.rs`) and logged
//!   ([`Event`]); timed ones split the step (`schedule.rs`).
//!
//! Time steps are fixed (`dt`, s). A release time between two grid times splits that step at
//! the release (two RK4 sub-steps), so the record stays on the grid `t_k = k dt`; so do the other
//! timed events and the located state events. After [`Simulator::new`] nothing allocates
//! between events but [`Simulator::run`]'s one [`Trajectory`] (reserved up front); an event
//! allocates a few small vectors (a grasp, the welded model).
//!
//! Layout: [`State`] and [`PayloadState`] (`state.rs`), [`Sample`] and [`Trajectory`]
//! (`trajectory.rs`), the payload welded or free (`attachment.rs`), the RK4 step (`integrator.rs`),
//! the events (`events.rs`, `constrained.rs`, `located.rs`, `impacts.rs`, `schedule.rs`).

mod attachment;
mod constrained;
mod events;
mod impacts;
mod integrator;
mod located;
mod schedule;
mod state;
mod trajectory;

use core::num::NonZeroUsize;

use nalgebra::{DVector, Vector3, Vector6};
use spacearm_model::{FrameId, Model};

use crate::aba::aba;
use crate::data::{Data, ModelData};
use crate::error::{DynamicsError, check_vector};
use crate::kinematics::{update_poses, update_velocities_bias};
use crate::payload::Payload;
use crate::spatial::Motion;

use attachment::{Attachment, FreePayload, Welded};
use constrained::Constraints;
pub use events::{Capture, Contact, ContactMode, EVENT_TIME_TOL, Event, EventKind, Grasp, JointLock, Target, Trigger};
use integrator::{JOINTS, P, QUAT, Rk4, base_position, derivative, joints, pack, set_pose, unpack, velocity};
pub use state::{PayloadState, State};
pub use trajectory::{ContactSample, Sample, Trajectory};

/// A release within this fraction of `dt` of a grid time happens at that grid time (no
/// sub-step shorter than it).
const RELEASE_SNAP: f64 = 1e-6;

/// Fixed-step RK4 simulator of a free-floating robot (module docs). Create once, then
/// [`step`](Simulator::step) or [`run`](Simulator::run).
#[derive(Debug, Clone)]
pub struct Simulator {
    robot: Model,
    robot_data: Data,
    attachment: Attachment,
    dt: f64,
    /// Completed steps and the time reached (the two differ only after an error inside a split step).
    steps: u64,
    t: f64,
    /// The base position at the start: `x` holds the base position relative to it (`integrator.rs`).
    origin: Vector3<f64>,
    /// The robot's state in the integrator's layout (`integrator.rs`).
    x: DVector<f64>,
    rk: Rk4,
    /// The state handed to the torque callback (a stage state during a step).
    stage: State,
    /// Generalized forces `[0₆; τ]`.
    tau: DVector<f64>,
    /// Contacts and locks, and their solves (`constrained.rs`).
    constraints: Constraints,
    /// The locks asked for, with what has happened to each (`schedule.rs`).
    locks: Vec<LockSchedule>,
    /// The target until its capture (`schedule.rs`).
    capture: Option<PendingCapture>,
    /// The events so far.
    log: Vec<Event>,
    /// The state-event functions at the current state and at a trial state (`located.rs`).
    g_now: Vec<f64>,
    g_trial: Vec<f64>,
    /// The state at the start of a located step, and a scratch `ẋ`.
    x_save: DVector<f64>,
    dx: DVector<f64>,
    /// Whether the contact modes have been settled at the current state (`impacts.rs`).
    settled: bool,
}

/// A [`JointLock`] and what has happened to it.
#[derive(Debug, Clone, Copy)]
struct LockSchedule {
    spec: JointLock,
    locked: bool,
    unlocked: bool,
}

/// The target before its capture: the request and the free body.
#[derive(Debug, Clone)]
struct PendingCapture {
    spec: Capture,
    body: FreePayload,
}

impl Simulator {
    /// A simulator of the floating-base `model` with time step `dt` (s, finite, > 0) from
    /// `initial` at time 0. Errors: fixed base, bad `dt`, a state of the wrong size, not finite
    /// or with a quaternion that is not unit ([`DynamicsError::BadBasePose`]).
    pub fn new(model: &Model, dt: f64, initial: &State) -> Result<Self, DynamicsError> {
        if !model.is_floating() {
            return Err(DynamicsError::FixedBase { what: "the free-floating simulator" });
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(DynamicsError::OutOfDomain { argument: "the time step dt", value: dt, expected: "finite and > 0 (s)" });
        }
        let mut robot_data = model.data();
        initial.check(&mut robot_data)?;
        let n = model.nq();
        let origin = initial.base_position;
        let x = pack(initial, n, &origin);
        Ok(Simulator {
            origin,
            robot: model.clone(),
            robot_data,
            attachment: Attachment::None,
            dt,
            steps: 0,
            t: 0.0,
            rk: Rk4::new(x.len()),
            x_save: x.clone(),
            dx: x.clone(),
            x,
            stage: initial.clone(),
            tau: DVector::zeros(6 + n),
            constraints: Constraints::new(model, &[]),
            locks: Vec::new(),
            capture: None,
            log: Vec::with_capacity(EVENT_LOG_CAPACITY),
            g_now: vec![1.0; 1],
            g_trial: vec![1.0; 1],
            settled: true,
        })
    }

    /// [`Simulator::new`] with `payload` rigidly attached to `frame` and released at
    /// `release_time` (s, finite, ≥ 0; `None`: never).
    ///
    /// `payload` is described **in `frame`** (docs/theory.md §4.3): its `com` is the offset of
    /// its CoM from the frame's origin and its `inertia` the rotational inertia about the CoM,
    /// both in the frame's axes, so it moves with the frame whatever the initial posture. (Its
    /// world-aligned spatial inertia at a posture with hand rotation `R` has `c = R com` and
    /// `I_c = R inertia Rᵀ`.) Errors as [`Simulator::new`], plus a bad frame id or release time
    /// ([`DynamicsError::BadPayload`] with `field: "release_time"`) and model errors of the
    /// welded robot.
    pub fn with_payload(model: &Model, dt: f64, initial: &State, frame: FrameId, payload: &Payload, release_time: Option<f64>) -> Result<Self, DynamicsError> {
        let mut sim = Simulator::new(model, dt, initial)?;
        sim.robot_data.check_frame(frame)?;
        sim.attachment = Attachment::Attached(Welded::new(model, frame, payload, release_time)?);
        if release_time.is_some_and(|tr| tr <= RELEASE_SNAP * dt) {
            sim.release();
        }
        Ok(sim)
    }

    /// Time step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// Current time, s.
    pub fn time(&self) -> f64 {
        self.t
    }
    /// The robot as given (without payload).
    pub fn robot(&self) -> &Model {
        &self.robot
    }
    /// The model being integrated now: the robot with the payload welded on while it is
    /// attached (its frames include the payload link, so look frames up by name), else the robot.
    pub fn model(&self) -> &Model {
        self.attachment.model(&self.robot)
    }
    /// Whether the payload is still attached (false with no payload).
    pub fn is_attached(&self) -> bool {
        self.attachment.is_attached()
    }
    /// The events so far, in time order.
    pub fn events(&self) -> &[Event] {
        &self.log
    }
    /// Each contact's mode now, in the order given to [`with_contacts`](Simulator::with_contacts).
    pub fn contact_modes(&self) -> impl Iterator<Item = ContactMode> + '_ {
        self.constraints.contacts.iter().map(|c| c.mode)
    }
    /// Each contact's mode and force on the robot (world axes, N) at the last evaluation (the
    /// end of the last step or event), in the order given.
    pub fn contacts(&self) -> impl Iterator<Item = ContactSample> + '_ {
        self.constraints.contacts.iter().map(|c| ContactSample { mode: c.mode, force: c.force })
    }
    /// The lock torques (N·m or N; zero for free joints) at the last evaluation.
    pub fn lock_torques(&self) -> &[f64] {
        &self.constraints.lock_torque
    }
    /// Whether joint `joint` is locked now.
    pub fn is_locked(&self, joint: usize) -> bool {
        self.constraints.locked.get(joint).copied().unwrap_or(false)
    }

    /// The current robot state (allocates).
    pub fn state(&self) -> State {
        let mut s = self.stage.clone();
        unpack(&mut s, &self.x, self.robot.nq(), 1.0, &self.origin);
        s
    }

    /// The released payload, `None` before the release or with no payload.
    pub fn payload_state(&self) -> Option<PayloadState> {
        self.attachment.free().map(|p| p.state(&self.origin))
    }

    /// The target before its capture, `None` after it or without one.
    pub fn target_state(&self) -> Option<PayloadState> {
        self.capture.as_ref().map(|c| c.body.state(&self.origin))
    }

    /// Total linear momentum (N·s) and angular momentum about the world origin (N·m·s), world
    /// axes, of robot, payload (attached or free) and target (before its capture) at the
    /// current state.
    pub fn momentum(&mut self) -> (Vector3<f64>, Vector3<f64>) {
        let n = self.robot.nq();
        let (_, data) = self.attachment.dynamics(&self.robot, &mut self.robot_data);
        // About the start position o first (exact), then moved to the world origin:
        // L_O = L_o + o × P.
        let (mut p, mut l) = robot_momentum(data, &self.x, n, &self.origin);
        for free in self.attachment.free().into_iter().chain(self.capture.as_ref().map(|c| &c.body)) {
            let (pp, lp) = free.momentum();
            p += pp;
            l += lp;
        }
        (p, l + self.origin.cross(&p))
    }

    /// `ν̇` of the current model at the current state for joint torques `tau` (length `nq`,
    /// N·m or N) and no base wrench, under the active contacts and locks: the dynamics each RK4
    /// stage evaluates. Returns the data's buffer.
    pub fn accelerations(&mut self, tau: &[f64]) -> Result<&DVector<f64>, DynamicsError> {
        let n = self.robot.nq();
        check_vector("tau", tau, n)?;
        self.tau.fill(0.0);
        self.tau.rows_mut(6, n).copy_from_slice(tau);
        let (model, data) = self.attachment.dynamics(&self.robot, &mut self.robot_data);
        set_pose(data, &self.x, &self.origin);
        if self.constraints.any_active() {
            return self.constraints.accelerations(model, data, joints(&self.x, n), velocity(&self.x, n), self.tau.as_slice());
        }
        aba(model, data, joints(&self.x, n), velocity(&self.x, n), self.tau.as_slice())
    }

    /// Advances one step of `dt`.
    ///
    /// The step is split at every timed event inside it (a release, a lock or unlock, a timed
    /// grasp) and at every state event (touch-down, lift-off, slip, stick, the hand reaching
    /// the target), each located to [`EVENT_TIME_TOL`]; the events are applied there and logged
    /// ([`events`](Simulator::events)).
    ///
    /// `torque(t, state, tau)` fills the `nq` joint torques (N·m or N; `tau` is zeroed before
    /// each call) at time `t` for the robot `state`; it is called at every RK4 stage, with the
    /// stage's time and state. Errors: a torque that is not finite
    /// ([`DynamicsError::NonFinite`], `index` = the joint; the failing stage lies in the step
    /// starting at [`time`](Simulator::time)), [`DynamicsError::Diverged`] (kind `NonFinite`)
    /// when the state or its accelerations stop being finite, or what [`aba`](fn@crate::aba)
    /// reports. On error the state is that of the last completed (sub-)step.
    pub fn step<F: FnMut(f64, &State, &mut [f64])>(&mut self, torque: &mut F) -> Result<(), DynamicsError> {
        while !self.step_until_event(torque)? {}
        Ok(())
    }

    /// [`step`](Simulator::step), but stops right after the first event inside the step (the
    /// state then is the one just after it, at its time); returns whether the step is complete.
    /// Call it again to continue the same step: a loop of these calls until `true` is one
    /// [`step`](Simulator::step). The way to read the state at an event (a lift-off, a grasp).
    pub fn step_until_event<F: FnMut(f64, &State, &mut [f64])>(&mut self, torque: &mut F) -> Result<bool, DynamicsError> {
        let t1 = (self.steps + 1) as f64 * self.dt;
        let snap = RELEASE_SNAP * self.dt;
        let events = self.log.len();
        loop {
            self.fire_timed(self.t + snap)?;
            if !self.settled {
                self.settle(torque)?;
            }
            if self.log.len() > events {
                return Ok(false);
            }
            if self.t >= t1 - snap {
                break;
            }
            let end = self.next_timed().filter(|&te| te < t1 - snap).unwrap_or(t1);
            self.advance_located(end, torque)?;
        }
        self.t = t1;
        self.steps += 1;
        self.fire_timed(t1 + snap)?;
        if !self.settled {
            self.settle(torque)?;
        }
        Ok(true)
    }

    /// Runs `steps` steps and records the start, every `record_every`-th step and the last one
    /// ([`Simulator::recorded_samples`] of them, reserved up front), and the events of the run.
    /// For a duration `T`, `steps = (T / dt).round()`. See [`step`](Simulator::step) for
    /// `torque` and the errors; a record too large to allocate is refused before any step with
    /// [`DynamicsError::OutOfMemory`] (kind `OutOfMemory`) naming its size.
    pub fn run<F: FnMut(f64, &State, &mut [f64])>(&mut self, steps: usize, record_every: NonZeroUsize, mut torque: F) -> Result<Trajectory, DynamicsError> {
        let every = record_every.get();
        let samples = Self::recorded_samples(steps, record_every);
        let (nq, nc) = (self.robot.nq(), self.constraints.contacts.len());
        let mut traj = Trajectory::try_with_capacity(nq, nc, samples).map_err(|bytes| DynamicsError::OutOfMemory {
            what: format!("the trajectory of {samples} samples (steps = {steps}, record_every = {every})"),
            bytes,
        })?;
        let first_event = self.log.len();
        if !self.settled {
            self.settle(&mut torque)?;
        }
        self.record(&mut traj);
        for k in 1..=steps {
            if let Err(e) = self.step(&mut torque) {
                traj.events.extend_from_slice(&self.log[first_event..]);
                return Err(e);
            }
            if k % every == 0 || k == steps {
                self.record(&mut traj);
            }
        }
        traj.events.extend_from_slice(&self.log[first_event..]);
        Ok(traj)
    }

    /// The number of samples [`run`](Simulator::run) records: the start, every
    /// `record_every`-th step and the last one.
    pub fn recorded_samples(steps: usize, record_every: NonZeroUsize) -> usize {
        let every = record_every.get();
        1 + steps / every + usize::from(!steps.is_multiple_of(every))
    }

    /// Appends the current state to `traj`, with the contact forces and lock torques of the
    /// last evaluation at it.
    fn record(&mut self, traj: &mut Trajectory) {
        let n = self.robot.nq();
        let (linear_momentum, angular_momentum) = self.momentum();
        let x = &self.x;
        let sample = Sample {
            time: self.t,
            base_position: base_position(x, &self.origin),
            base_orientation: [x[QUAT], x[QUAT + 1], x[QUAT + 2], x[QUAT + 3]],
            base_twist: x.fixed_rows::<6>(JOINTS + n).into_owned(),
            linear_momentum,
            angular_momentum,
            attached: self.attachment.is_attached(),
            payload: self.payload_state(),
            target: self.target_state(),
        };
        let contacts = self.constraints.contacts.iter().map(|c| ContactSample { mode: c.mode, force: c.force });
        traj.push(sample, joints(x, n), &velocity(x, n)[6..], contacts, &self.constraints.lock_torque);
    }

    /// One RK4 step of length `h` from `self.t` of the robot (welded or alone), of the free
    /// payload and of the target; commits only on success.
    fn advance<F: FnMut(f64, &State, &mut [f64])>(&mut self, h: f64, torque: &mut F) -> Result<(), DynamicsError> {
        let n = self.robot.nq();
        let (model, data) = self.attachment.dynamics(&self.robot, &mut self.robot_data);
        let (stage, tau, origin, cons) = (&mut self.stage, &mut self.tau, &self.origin, &mut self.constraints);
        self.rk.step(&mut self.x, self.t, h, |t, x, dx| derivative(cons, model, data, stage, tau, torque, t, x, dx, n, origin))?;
        let g = self.robot.gravity();
        if let Some(free) = self.attachment.free_mut() {
            free.advance(g, h);
        }
        if let Some(c) = self.capture.as_mut() {
            c.body.advance(g, h);
        }
        Ok(())
    }

    /// Switches to the robot alone and launches the payload with the hand's motion (no-op
    /// unless attached).
    fn release(&mut self) {
        if self.attachment.is_attached() {
            self.attachment.release(&mut self.robot_data, &self.x, self.robot.nq(), &self.origin);
            // Contacts go back to the robot's own frames.
            for c in &mut self.constraints.contacts {
                c.frame = c.spec.frame;
            }
            self.log.push(Event { time: self.t, kind: EventKind::Release, impulse: Vector6::zeros(), energy_change: 0.0 });
            self.settled = false;
        }
    }
}

/// Room reserved in the event log (more events still go in, allocating).
const EVENT_LOG_CAPACITY: usize = 64;

/// `[P; L_o]` of the model of `data` at `x`: `Σᵢ ⁰Xᵢ* Iᵢ vᵢ` over the base and every body, about
/// the point `origin` (where `x`'s base position is measured from), world axes.
fn robot_momentum(data: &mut Data, x: &DVector<f64>, n: usize, origin: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    set_pose(data, x, origin);
    update_poses(data, joints(x, n));
    let nu = x.rows(JOINTS + n, 6 + n);
    update_velocities_bias(data, nu.as_slice());
    let v0 = Motion::new(nu.fixed_rows::<3>(0).into_owned(), nu.fixed_rows::<3>(3).into_owned());
    // About the base origin in the base frame (the poses `o_x`), to world axes, then about
    // `origin`: + (p_b − o) × P.
    let mut h = data.base_inertia.mul_motion(&v0);
    for i in 0..n {
        h += data.o_x[i].act_force(&data.inertia[i].mul_motion(&data.v[i]));
    }
    let r = data.base_pose.rot;
    let (p, l) = (r * h.f, r * h.n);
    let d: Vector3<f64> = x.fixed_rows::<3>(P).into_owned();
    (p, l + d.cross(&p))
}
