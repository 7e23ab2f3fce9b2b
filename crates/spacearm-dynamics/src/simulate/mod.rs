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
//! Time steps are fixed (`dt`, s). A release time between two grid times splits that step at
//! the release (two RK4 sub-steps), so the record stays on the grid `t_k = k dt`. After
//! [`Simulator::new`] nothing allocates but [`Simulator::run`]'s one [`Trajectory`] (reserved
//! up front).
//!
//! Layout: [`State`] and [`PayloadState`] (`state.rs`), [`Sample`] and [`Trajectory`]
//! (`trajectory.rs`), the payload welded or free (`attachment.rs`), the RK4 step (`integrator.rs`).

mod attachment;
mod integrator;
mod state;
mod trajectory;

use core::num::NonZeroUsize;

use nalgebra::{DVector, Vector3};
use spacearm_model::{FrameId, Model};

use crate::aba::aba;
use crate::data::{Data, ModelData};
use crate::error::{DynamicsError, check_vector};
use crate::kinematics::{update_poses, update_velocities_bias};
use crate::payload::Payload;
use crate::spatial::Motion;

use attachment::{Attachment, Welded};
use integrator::{JOINTS, P, QUAT, Rk4, base_position, derivative, joints, pack, set_pose, unpack, velocity};
pub use state::{PayloadState, State};
pub use trajectory::{Sample, Trajectory};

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
            x,
            stage: initial.clone(),
            tau: DVector::zeros(6 + n),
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

    /// Total linear momentum (N·s) and angular momentum about the world origin (N·m·s), world
    /// axes, of robot and payload (attached or free) at the current state.
    pub fn momentum(&mut self) -> (Vector3<f64>, Vector3<f64>) {
        let n = self.robot.nq();
        let (_, data) = self.attachment.dynamics(&self.robot, &mut self.robot_data);
        // About the start position o first (exact), then moved to the world origin:
        // L_O = L_o + o × P.
        let (mut p, mut l) = robot_momentum(data, &self.x, n, &self.origin);
        if let Some(free) = self.attachment.free() {
            let (pp, lp) = free.momentum();
            p += pp;
            l += lp;
        }
        (p, l + self.origin.cross(&p))
    }

    /// `ν̇` of the current model at the current state for joint torques `tau` (length `nq`,
    /// N·m or N) and no base wrench: the dynamics each RK4 stage evaluates. Returns the data's
    /// buffer.
    pub fn accelerations(&mut self, tau: &[f64]) -> Result<&DVector<f64>, DynamicsError> {
        let n = self.robot.nq();
        check_vector("tau", tau, n)?;
        self.tau.fill(0.0);
        self.tau.rows_mut(6, n).copy_from_slice(tau);
        let (model, data) = self.attachment.dynamics(&self.robot, &mut self.robot_data);
        set_pose(data, &self.x, &self.origin);
        aba(model, data, joints(&self.x, n), velocity(&self.x, n), self.tau.as_slice())
    }

    /// Advances one step of `dt` (two RK4 sub-steps if the release falls inside it).
    ///
    /// `torque(t, state, tau)` fills the `nq` joint torques (N·m or N; `tau` is zeroed before
    /// each call) at time `t` for the robot `state`; it is called at every RK4 stage, with the
    /// stage's time and state. Errors: a torque that is not finite
    /// ([`DynamicsError::NonFinite`], `index` = the joint; the failing stage lies in the step
    /// starting at [`time`](Simulator::time)), [`DynamicsError::Diverged`] (kind `NonFinite`)
    /// when the state or its accelerations stop being finite, or what [`aba`](fn@crate::aba)
    /// reports. On error
    /// the state is that of the last completed (sub-)step.
    pub fn step<F: FnMut(f64, &State, &mut [f64])>(&mut self, torque: &mut F) -> Result<(), DynamicsError> {
        let t1 = (self.steps + 1) as f64 * self.dt;
        let snap = RELEASE_SNAP * self.dt;
        let release = self.attachment.pending_release();
        match release {
            Some(tr) if tr > self.t + snap && tr < t1 - snap => {
                self.advance(tr - self.t, torque)?;
                self.t = tr;
                self.release();
                self.advance(t1 - tr, torque)?;
            }
            _ => self.advance(t1 - self.t, torque)?,
        }
        self.t = t1;
        self.steps += 1;
        if release.is_some_and(|tr| tr <= t1 + snap) {
            self.release();
        }
        Ok(())
    }

    /// Runs `steps` steps and records the start, every `record_every`-th step and the last one
    /// ([`Simulator::recorded_samples`] of them, reserved up front). For a duration `T`,
    /// `steps = (T / dt).round()`. See [`step`](Simulator::step) for `torque` and the errors;
    /// a record too large to allocate is refused before any step with
    /// [`DynamicsError::OutOfMemory`] (kind `OutOfMemory`) naming its size.
    pub fn run<F: FnMut(f64, &State, &mut [f64])>(&mut self, steps: usize, record_every: NonZeroUsize, mut torque: F) -> Result<Trajectory, DynamicsError> {
        let every = record_every.get();
        let samples = Self::recorded_samples(steps, record_every);
        let mut traj = Trajectory::try_with_capacity(self.robot.nq(), samples).map_err(|bytes| DynamicsError::OutOfMemory {
            what: format!("the trajectory of {samples} samples (steps = {steps}, record_every = {every})"),
            bytes,
        })?;
        self.record(&mut traj);
        for k in 1..=steps {
            self.step(&mut torque)?;
            if k % every == 0 || k == steps {
                self.record(&mut traj);
            }
        }
        Ok(traj)
    }

    /// The number of samples [`run`](Simulator::run) records: the start, every
    /// `record_every`-th step and the last one.
    pub fn recorded_samples(steps: usize, record_every: NonZeroUsize) -> usize {
        let every = record_every.get();
        1 + steps / every + usize::from(!steps.is_multiple_of(every))
    }

    /// Appends the current state to `traj`.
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
        };
        traj.push(sample, joints(x, n), &velocity(x, n)[6..]);
    }

    /// One RK4 step of length `h` from `self.t` of the robot (welded or alone) and of the free
    /// payload; commits only on success.
    fn advance<F: FnMut(f64, &State, &mut [f64])>(&mut self, h: f64, torque: &mut F) -> Result<(), DynamicsError> {
        let n = self.robot.nq();
        let (model, data) = self.attachment.dynamics(&self.robot, &mut self.robot_data);
        let (stage, tau, origin) = (&mut self.stage, &mut self.tau, &self.origin);
        self.rk.step(&mut self.x, self.t, h, |t, x, dx| derivative(model, data, stage, tau, torque, t, x, dx, n, origin))?;
        if let Some(free) = self.attachment.free_mut() {
            free.advance(self.robot.gravity(), h);
        }
        Ok(())
    }

    /// Switches to the robot alone and launches the payload with the hand's motion (no-op
    /// unless attached).
    fn release(&mut self) {
        self.attachment.release(&mut self.robot_data, &self.x, self.robot.nq(), &self.origin);
    }
}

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
