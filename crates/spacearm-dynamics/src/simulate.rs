//! Free-floating simulation (SPEC §4): the robot in orbit under joint torques, its base free, the
//! total momentum conserved, optionally carrying a payload it releases at a given time.
//!
//! - **Equations of motion.** `ν̇ = ABA(q, ν, [0; τ])` ([`aba`](fn@crate::aba)), with
//!   `ν = [V_b; q̇]`, `V_b = [v; ω]` in the base frame at the base origin (SPEC §0), plus the base
//!   kinematics `ṗ_b = R_b v` and `Q̇_b = ½ Q_b ⊗ (0, ω)` (unit quaternion `Q_b`, world from base).
//!   ABA's base acceleration is that of the base-frame twist components, so it is `V̇_b` as is.
//! - **Integrator.** Classical 4th-order Runge–Kutta on the state `(p_b, Q_b, q, V_b, q̇)` with the
//!   quaternion as a vector of ℝ⁴ (its kinematics is linear and keeps the norm in exact
//!   arithmetic); the quaternion is renormalized after every step, and each RK4 stage evaluates
//!   the dynamics and the torque callback at the normalized quaternion and the stage time.
//!   Order 4 in `dt` for positions, velocities and orientation (checked in the tests).
//! - **Payload.** A rigid [`Payload`] can be welded to a frame: until its release it is part of
//!   the robot (a model with an extra link on a fixed joint to the frame's link, so `nq`, `nv`
//!   and the joint order are unchanged); at the release time the robot continues alone from the
//!   same `(p_b, Q_b, q, V_b, q̇)` (positions and velocities are continuous; accelerations jump)
//!   and the payload flies as a free rigid body: its CoM moves with constant velocity (plus the
//!   model's gravity, zero by default in orbit) and it turns by Euler's torque-free equations
//!   `I ω̇ = −ω × I ω` (body axes), so its angular momentum is constant too. (A constant angular
//!   velocity would be wrong for a payload not spinning about a principal axis.)
//! - **Momentum.** [`Simulator::momentum`] and every [`Sample`] give the total linear momentum
//!   `P` (N·s) and angular momentum `L` (N·m·s) about the world origin, world axes, of robot and
//!   payload, attached or free: in free flight (zero gravity, no base wrench) both are constant,
//!   and RK4 conserves them to its truncation error.
//!
//! Time steps are fixed (`dt`, s). A release time between two grid times splits that step at
//! the release (two RK4 sub-steps), so the record stays on the grid `t_k = k dt`. After
//! [`Simulator::new`] nothing allocates but [`Simulator::run`]'s one [`Trajectory`] (reserved
//! up front).

use core::num::NonZeroUsize;

use nalgebra::{DVector, Matrix3, Quaternion, Rotation3, SVector, SymmetricEigen, UnitQuaternion, Vector3, Vector6};
use spacearm_model::{Base, FrameId, InertialSpec, JointSpec, LinkSpec, Model};

use crate::aba::aba;
use crate::data::{Data, ModelData};
use crate::error::{DynamicsError, check_vector};
use crate::kinematics::{frame_pose_updated, update_poses, update_velocities_bias};
use crate::payload::Payload;
use crate::spatial::{Motion, Se3};

/// Offsets of the RK4 state vector `x = [p_b (3), Q_b xyzw (4), q (n), V_b (6), q̇ (n)]`: `ν` is
/// its contiguous tail, as [`aba`](fn@crate::aba) wants it.
const P: usize = 0;
const QUAT: usize = 3;
const JOINTS: usize = 7;

/// A release within this fraction of `dt` of a grid time happens at that grid time (no
/// sub-step shorter than it).
const RELEASE_SNAP: f64 = 1e-6;

/// Eigenvalues of the payload's rotational inertia at or below this fraction of the largest
/// count as zero in Euler's equations (a point mass or a thin rod has no inertia about some
/// axis; its spin about it is then carried unchanged).
const INERTIA_RANK_TOL: f64 = 1e-9;

/// The mechanical state of a floating-base robot.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Base origin in the world, m.
    pub base_position: Vector3<f64>,
    /// Base orientation (world from base) as a unit quaternion `[x, y, z, w]` (norm 1 within
    /// 1e-9, as [`Data::set_base_pose`]).
    pub base_orientation: [f64; 4],
    /// Base twist `V_b = [v; ω]` (m/s, rad/s) in the base frame at the base origin: the first
    /// 6 entries of `ν` (SPEC §0).
    pub base_twist: Vector6<f64>,
    /// Joint positions, rad (m for prismatic joints), in the model's joint order.
    pub q: DVector<f64>,
    /// Joint velocities `q̇ = φ̇`, rad/s (m/s).
    pub qd: DVector<f64>,
}

impl State {
    /// At rest at the identity base pose, joints at [`Model::neutral`].
    pub fn new(model: &Model) -> Self {
        State {
            base_position: Vector3::zeros(),
            base_orientation: [0.0, 0.0, 0.0, 1.0],
            base_twist: Vector6::zeros(),
            q: DVector::from_vec(model.neutral()),
            qd: DVector::zeros(model.nq()),
        }
    }

    /// `ν = [V_b; q̇]` (length `nv`).
    pub fn generalized_velocity(&self) -> DVector<f64> {
        let mut nu = DVector::zeros(6 + self.qd.len());
        nu.rows_mut(0, 6).copy_from(&self.base_twist);
        nu.rows_mut(6, self.qd.len()).copy_from(&self.qd);
        nu
    }

    /// Sets `data`'s base pose to this state's (see [`Data::set_base_pose`]).
    pub fn set_base_pose_of(&self, data: &mut Data) -> Result<(), DynamicsError> {
        let p = self.base_position;
        data.set_base_pose([p.x, p.y, p.z], self.base_orientation)
    }

    /// Checks lengths against `data`'s model and finiteness, and sets `data`'s base pose (which
    /// checks the quaternion's norm).
    fn check(&self, data: &mut Data) -> Result<(), DynamicsError> {
        check_vector("state.q", self.q.as_slice(), data.nq)?;
        check_vector("state.qd", self.qd.as_slice(), data.nq)?;
        check_vector("state.base_position", self.base_position.as_slice(), 3)?;
        check_vector("state.base_twist", self.base_twist.as_slice(), 6)?;
        self.set_base_pose_of(data)
    }
}

/// A released payload: a free rigid body. Its frame is the hand frame it was welded to, carried
/// rigidly from the release on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadState {
    /// The payload frame's origin (the hand point at the release) in the world, m.
    pub position: Vector3<f64>,
    /// The payload frame's orientation (world from payload), unit quaternion `[x, y, z, w]`.
    pub orientation: [f64; 4],
    /// Twist `[v; ω]` world-aligned at the payload frame's origin (like a frame Jacobian's
    /// output, SPEC §0), m/s and rad/s: continuous with the hand's twist at the release.
    pub twist: Vector6<f64>,
    /// The payload's CoM in the world, m.
    pub com: Vector3<f64>,
}

/// One recorded time of a [`Trajectory`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub time: f64,
    /// Base origin in the world, m.
    pub base_position: Vector3<f64>,
    /// Base orientation, unit quaternion `[x, y, z, w]`.
    pub base_orientation: [f64; 4],
    /// Base twist in the base frame, m/s and rad/s.
    pub base_twist: Vector6<f64>,
    /// Total linear momentum of robot and payload, world axes, N·s.
    pub linear_momentum: Vector3<f64>,
    /// Total angular momentum of robot and payload about the world origin, world axes, N·m·s.
    pub angular_momentum: Vector3<f64>,
    /// Whether the payload is still welded to the robot (false with no payload).
    pub attached: bool,
    /// The free payload after its release (`None` before, or with no payload).
    pub payload: Option<PayloadState>,
}

/// Samples of a simulation, with the joint positions and velocities of each.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    nq: usize,
    samples: Vec<Sample>,
    q: Vec<f64>,
    qd: Vec<f64>,
}

impl Trajectory {
    fn with_capacity(nq: usize, n: usize) -> Self {
        Trajectory { nq, samples: Vec::with_capacity(n), q: Vec::with_capacity(n * nq), qd: Vec::with_capacity(n * nq) }
    }
    pub fn len(&self) -> usize {
        self.samples.len()
    }
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }
    /// Joint positions of sample `i`, rad (m). Panics if `i >= len()`, like slice indexing.
    pub fn q(&self, i: usize) -> &[f64] {
        &self.q[i * self.nq..(i + 1) * self.nq]
    }
    /// Joint velocities of sample `i`, rad/s (m/s). Panics if `i >= len()`.
    pub fn qd(&self, i: usize) -> &[f64] {
        &self.qd[i * self.nq..(i + 1) * self.nq]
    }
    /// The robot's [`State`] at sample `i` (allocates). Panics if `i >= len()`.
    pub fn state(&self, i: usize) -> State {
        let s = &self.samples[i];
        State {
            base_position: s.base_position,
            base_orientation: s.base_orientation,
            base_twist: s.base_twist,
            q: DVector::from_column_slice(self.q(i)),
            qd: DVector::from_column_slice(self.qd(i)),
        }
    }
}

/// The payload welded to the robot, and what its release needs.
#[derive(Debug, Clone)]
struct Attachment {
    /// The hand frame in the robot model (without payload).
    frame: FrameId,
    /// Robot with the payload on a fixed joint, and its data.
    welded: Model,
    welded_data: Data,
    mass: f64,
    /// CoM offset from the hand point and rotational inertia about the CoM, hand-frame axes.
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
    /// Pseudo-inverse of `inertia` (eigenvalues below [`INERTIA_RANK_TOL`] dropped).
    inertia_pinv: Matrix3<f64>,
    release_time: Option<f64>,
}

/// The released payload: `y = [p_c (3), v_c (3), Q xyzw (4), ω (3, payload axes)]`.
#[derive(Debug, Clone, Copy)]
struct FreePayload {
    y: SVector<f64, 13>,
}

/// RK4 buffers.
#[derive(Debug, Clone)]
struct Rk4 {
    x0: DVector<f64>,
    xs: DVector<f64>,
    k: [DVector<f64>; 4],
}

/// Fixed-step RK4 simulator of a free-floating robot (module docs). Create once, then
/// [`step`](Simulator::step) or [`run`](Simulator::run).
#[derive(Debug, Clone)]
pub struct Simulator {
    robot: Model,
    robot_data: Data,
    attachment: Option<Attachment>,
    attached: bool,
    free_payload: Option<FreePayload>,
    dt: f64,
    /// Completed steps and the time reached (the two differ only after an error inside a split step).
    steps: u64,
    t: f64,
    /// `x` of the module's RK4 layout.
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
            return Err(DynamicsError::NotPositiveDefinite { what: "the time step dt", pivot: 0, value: dt, hint: "dt must be finite and > 0 (s)" });
        }
        let mut robot_data = model.data();
        initial.check(&mut robot_data)?;
        let n = model.nq();
        let len = JOINTS + 2 * n + 6;
        let mut x = DVector::zeros(len);
        x.fixed_rows_mut::<3>(P).copy_from(&initial.base_position);
        x.fixed_rows_mut::<4>(QUAT).copy_from_slice(&initial.base_orientation);
        x.rows_mut(JOINTS, n).copy_from(&initial.q);
        x.fixed_rows_mut::<6>(JOINTS + n).copy_from(&initial.base_twist);
        x.rows_mut(JOINTS + n + 6, n).copy_from(&initial.qd);
        let zeros = DVector::zeros(len);
        Ok(Simulator {
            robot: model.clone(),
            robot_data,
            attachment: None,
            attached: false,
            free_payload: None,
            dt,
            steps: 0,
            t: 0.0,
            x,
            rk: Rk4 { x0: zeros.clone(), xs: zeros.clone(), k: [zeros.clone(), zeros.clone(), zeros.clone(), zeros] },
            stage: initial.clone(),
            tau: DVector::zeros(6 + n),
        })
    }

    /// [`Simulator::new`] with `payload` rigidly attached to `frame` and released at
    /// `release_time` (s, finite, ≥ 0; `None`: never).
    ///
    /// `payload` is given as everywhere in this crate — **world-aligned at the hand point**
    /// ([`Payload`]) — and read **at the initial state**: its CoM offset and inertia are turned
    /// into the hand frame's axes with the hand's orientation in `initial`, and carried with the
    /// hand from then on. Errors as [`Simulator::new`], plus a bad frame id and model errors of
    /// the welded robot.
    pub fn with_payload(model: &Model, dt: f64, initial: &State, frame: FrameId, payload: &Payload, release_time: Option<f64>) -> Result<Self, DynamicsError> {
        let mut sim = Simulator::new(model, dt, initial)?;
        sim.robot_data.check_frame(frame)?;
        if let Some(tr) = release_time
            && !(tr.is_finite() && tr >= 0.0)
        {
            return Err(DynamicsError::BadPayload { field: "release_time", reason: format!("{tr} s; it must be finite and ≥ 0") });
        }
        // The hand's rotation at the initial state turns the payload into hand-frame axes.
        initial.set_base_pose_of(&mut sim.robot_data)?;
        update_poses(&mut sim.robot_data, initial.q.as_slice());
        let local = *payload; // hand frame (SPEC §4.3)
        let (com, inertia) = (local.com(), local.inertia());

        // The frame's link (every frame is a link of the description) gets the payload as a
        // child on a fixed joint at its origin.
        let link = model.frame(frame).ok_or(DynamicsError::BadFrameId(frame.0))?.name.clone();
        let mut d = model.description().clone();
        if !d.links.iter().any(|l| l.name == link) {
            return Err(DynamicsError::BadFrameId(frame.0));
        }
        let mut name = format!("{link}_payload");
        while d.links.iter().any(|l| l.name == name) || d.joints.iter().any(|j| j.name == name) {
            name.push('_');
        }
        d = d.link(LinkSpec::new(name.clone()).with_inertial(InertialSpec::new(payload.mass(), com, inertia))).joint(JointSpec::fixed(&name, &link, &name));
        let mut welded = d.build(Base::Floating)?;
        welded.set_gravity(model.gravity())?;
        debug_assert_eq!(welded.joint_names(), model.joint_names(), "a fixed joint adds no degree of freedom");

        let eig = SymmetricEigen::new(inertia);
        let tol = INERTIA_RANK_TOL * eig.eigenvalues.amax();
        let inv = eig.eigenvalues.map(|l| if l > tol { 1.0 / l } else { 0.0 });
        let inertia_pinv = eig.eigenvectors * Matrix3::from_diagonal(&inv) * eig.eigenvectors.transpose();

        let welded_data = welded.data();
        sim.attachment = Some(Attachment { frame, welded, welded_data, mass: payload.mass(), com, inertia, inertia_pinv, release_time });
        sim.attached = true;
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
        match &self.attachment {
            Some(a) if self.attached => &a.welded,
            _ => &self.robot,
        }
    }
    /// Whether the payload is still attached (false with no payload).
    pub fn is_attached(&self) -> bool {
        self.attached
    }

    /// The current robot state (allocates).
    pub fn state(&self) -> State {
        let mut s = self.stage.clone();
        fill_state(&mut s, &self.x, self.robot.nq(), 1.0);
        s
    }

    /// The released payload, `None` before the release or with no payload.
    pub fn payload_state(&self) -> Option<PayloadState> {
        let a = self.attachment.as_ref()?;
        self.free_payload.map(|p| payload_state(a, &p.y))
    }

    /// Total linear momentum (N·s) and angular momentum about the world origin (N·m·s), world
    /// axes, of robot and payload (attached or free) at the current state.
    pub fn momentum(&mut self) -> (Vector3<f64>, Vector3<f64>) {
        let n = self.robot.nq();
        let data = match &mut self.attachment {
            Some(a) if self.attached => &mut a.welded_data,
            _ => &mut self.robot_data,
        };
        let (mut p, mut l) = robot_momentum(data, &self.x, n);
        if let (Some(a), Some(fp)) = (&self.attachment, &self.free_payload) {
            let (pp, lp) = payload_momentum(a, &fp.y);
            p += pp;
            l += lp;
        }
        (p, l)
    }

    /// `ν̇` of the current model at the current state for joint torques `tau` (length `nq`,
    /// N·m or N) and no base wrench: the dynamics each RK4 stage evaluates. Returns the data's
    /// buffer.
    pub fn accelerations(&mut self, tau: &[f64]) -> Result<&DVector<f64>, DynamicsError> {
        let n = self.robot.nq();
        check_vector("tau", tau, n)?;
        self.tau.fill(0.0);
        self.tau.rows_mut(6, n).copy_from_slice(tau);
        let (model, data) = match &mut self.attachment {
            Some(a) if self.attached => (&a.welded, &mut a.welded_data),
            _ => (&self.robot, &mut self.robot_data),
        };
        set_pose(data, &self.x);
        aba(model, data, self.x.rows(JOINTS, n).as_slice(), self.x.rows(JOINTS + n, 6 + n).as_slice(), self.tau.as_slice())
    }

    /// Advances one step of `dt` (two RK4 sub-steps if the release falls inside it).
    ///
    /// `torque(t, state, tau)` fills the `nq` joint torques (N·m or N; `tau` is zeroed before
    /// each call) at time `t` for the robot `state`; it is called at every RK4 stage, with the
    /// stage's time and state. Errors: a torque that is not finite
    /// ([`DynamicsError::NonFinite`], `index` = the joint; the failing stage lies in the step
    /// starting at [`time`](Simulator::time)), or what [`aba`](fn@crate::aba) reports. On error
    /// the state is that of the last completed (sub-)step.
    pub fn step<F: FnMut(f64, &State, &mut [f64])>(&mut self, torque: &mut F) -> Result<(), DynamicsError> {
        let t1 = (self.steps + 1) as f64 * self.dt;
        let snap = RELEASE_SNAP * self.dt;
        let release = if self.attached { self.attachment.as_ref().and_then(|a| a.release_time) } else { None };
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

    /// Runs `steps` steps and records the start, every `record_every`-th step and the last one.
    /// For a duration `T`, `steps = (T / dt).round()`. See [`step`](Simulator::step) for
    /// `torque` and the errors.
    pub fn run<F: FnMut(f64, &State, &mut [f64])>(&mut self, steps: usize, record_every: NonZeroUsize, mut torque: F) -> Result<Trajectory, DynamicsError> {
        let every = record_every.get();
        let mut traj = Trajectory::with_capacity(self.robot.nq(), steps / every + 2);
        self.record(&mut traj);
        for k in 1..=steps {
            self.step(&mut torque)?;
            if k % every == 0 || k == steps {
                self.record(&mut traj);
            }
        }
        Ok(traj)
    }

    /// Appends the current state to `traj`.
    fn record(&mut self, traj: &mut Trajectory) {
        let n = self.robot.nq();
        let (linear_momentum, angular_momentum) = self.momentum();
        let x = &self.x;
        traj.samples.push(Sample {
            time: self.t,
            base_position: x.fixed_rows::<3>(P).into_owned(),
            base_orientation: [x[QUAT], x[QUAT + 1], x[QUAT + 2], x[QUAT + 3]],
            base_twist: x.fixed_rows::<6>(JOINTS + n).into_owned(),
            linear_momentum,
            angular_momentum,
            attached: self.attached,
            payload: self.payload_state(),
        });
        traj.q.extend_from_slice(x.rows(JOINTS, n).as_slice());
        traj.qd.extend_from_slice(x.rows(JOINTS + n + 6, n).as_slice());
    }

    /// One RK4 step of length `h` from `self.t`; commits only on success.
    fn advance<F: FnMut(f64, &State, &mut [f64])>(&mut self, h: f64, torque: &mut F) -> Result<(), DynamicsError> {
        let n = self.robot.nq();
        let t = self.t;
        let (model, data) = match &mut self.attachment {
            Some(a) if self.attached => (&a.welded, &mut a.welded_data),
            _ => (&self.robot, &mut self.robot_data),
        };
        let Rk4 { x0, xs, k } = &mut self.rk;
        let mut f = |t: f64, x: &DVector<f64>, dx: &mut DVector<f64>| derivative(model, data, &mut self.stage, &mut self.tau, torque, t, x, dx, n);
        x0.copy_from(&self.x);
        f(t, x0, &mut k[0])?;
        xs.copy_from(x0);
        xs.axpy(0.5 * h, &k[0], 1.0);
        f(t + 0.5 * h, xs, &mut k[1])?;
        xs.copy_from(x0);
        xs.axpy(0.5 * h, &k[1], 1.0);
        f(t + 0.5 * h, xs, &mut k[2])?;
        xs.copy_from(x0);
        xs.axpy(h, &k[2], 1.0);
        f(t + h, xs, &mut k[3])?;
        // x = x0 + h/6 (k1 + 2 k2 + 2 k3 + k4), then |Q_b| = 1.
        let x = &mut self.x;
        for i in 0..x.len() {
            x[i] = x0[i] + h / 6.0 * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]);
        }
        let mut quat = x.fixed_rows_mut::<4>(QUAT);
        let norm = quat.norm();
        quat /= norm;

        if let (Some(a), Some(fp)) = (&self.attachment, &mut self.free_payload) {
            fp.y = rk4_payload(a, self.robot.gravity(), &fp.y, h);
        }
        Ok(())
    }

    /// Switches to the robot alone and launches the payload with the hand's motion.
    fn release(&mut self) {
        let Some(a) = &self.attachment else { return };
        if !self.attached {
            return;
        }
        let n = self.robot.nq();
        let data = &mut self.robot_data;
        set_pose(data, &self.x);
        update_poses(data, self.x.rows(JOINTS, n).as_slice());
        update_velocities_bias(data, self.x.rows(JOINTS + n, 6 + n).as_slice());
        let hand = frame_pose_updated(data, a.frame);
        let body = match data.frame_body[a.frame.0] {
            Some(b) => data.v[b],
            None => Motion::from_vector(&self.x.fixed_rows::<6>(JOINTS + n).into_owned()),
        };
        // The hand's twist in hand axes at the hand point; the payload's CoM moves with it.
        let v = data.frame_placement[a.frame.0].inv_act_motion(&body);
        let r = hand.rot;
        let c = r * a.com;
        let omega = r * v.w;
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
        let mut y = SVector::<f64, 13>::zeros();
        y.fixed_rows_mut::<3>(0).copy_from(&(hand.trans + c));
        y.fixed_rows_mut::<3>(3).copy_from(&(r * v.v + omega.cross(&c)));
        y.fixed_rows_mut::<4>(6).copy_from(&q.coords);
        y.fixed_rows_mut::<3>(10).copy_from(&v.w);
        self.free_payload = Some(FreePayload { y });
        self.attached = false;
    }
}

/// Normalized `Q_b` of `x` and `R_b`.
fn base_rotation(x: &DVector<f64>) -> (Quaternion<f64>, Matrix3<f64>) {
    let raw = Quaternion::new(x[QUAT + 3], x[QUAT], x[QUAT + 1], x[QUAT + 2]);
    let unit = UnitQuaternion::new_normalize(raw);
    (raw, *unit.to_rotation_matrix().matrix())
}

fn set_pose(data: &mut Data, x: &DVector<f64>) {
    let (_, rot) = base_rotation(x);
    data.base_pose = Se3 { rot, trans: x.fixed_rows::<3>(P).into_owned() };
}

/// Copies `x` into `s` with the quaternion divided by `norm`.
fn fill_state(s: &mut State, x: &DVector<f64>, n: usize, norm: f64) {
    s.base_position.copy_from(&x.fixed_rows::<3>(P));
    for k in 0..4 {
        s.base_orientation[k] = x[QUAT + k] / norm;
    }
    s.q.copy_from(&x.rows(JOINTS, n));
    s.base_twist.copy_from(&x.fixed_rows::<6>(JOINTS + n));
    s.qd.copy_from(&x.rows(JOINTS + n + 6, n));
}

/// `ẋ` (module docs): base kinematics, `q̇`, and `ν̇` from ABA with the callback's torques.
#[allow(clippy::too_many_arguments)]
fn derivative<F: FnMut(f64, &State, &mut [f64])>(
    model: &Model,
    data: &mut Data,
    stage: &mut State,
    tau: &mut DVector<f64>,
    torque: &mut F,
    t: f64,
    x: &DVector<f64>,
    dx: &mut DVector<f64>,
    n: usize,
) -> Result<(), DynamicsError> {
    let (raw, rot) = base_rotation(x);
    fill_state(stage, x, n, raw.norm());
    tau.fill(0.0);
    torque(t, stage, &mut tau.as_mut_slice()[6..]);
    if let Some(j) = tau.iter().skip(6).position(|v| !v.is_finite()) {
        return Err(DynamicsError::NonFinite { arg: "the torque callback's output (index = joint)", index: j, value: tau[6 + j] });
    }
    data.base_pose = Se3 { rot, trans: x.fixed_rows::<3>(P).into_owned() };
    let nu = x.rows(JOINTS + n, 6 + n);
    let acc = aba(model, data, x.rows(JOINTS, n).as_slice(), nu.as_slice(), tau.as_slice())?;
    let (v, w) = (nu.fixed_rows::<3>(0), nu.fixed_rows::<3>(3));
    dx.fixed_rows_mut::<3>(P).copy_from(&(rot * v));
    // Q̇ = ½ Q ⊗ (0, ω), ω in the base frame.
    let qdot = raw * Quaternion::from_imag(w.into_owned()) * 0.5;
    dx.fixed_rows_mut::<4>(QUAT).copy_from(&qdot.coords);
    dx.rows_mut(JOINTS, n).copy_from(&nu.rows(6, n));
    dx.rows_mut(JOINTS + n, 6 + n).copy_from(acc);
    Ok(())
}

/// `[P; L_O]` of the model of `data` at `x`: `Σᵢ ⁰Xᵢ* Iᵢ vᵢ` over the base and every body.
fn robot_momentum(data: &mut Data, x: &DVector<f64>, n: usize) -> (Vector3<f64>, Vector3<f64>) {
    set_pose(data, x);
    update_poses(data, x.rows(JOINTS, n).as_slice());
    let nu = x.rows(JOINTS + n, 6 + n);
    update_velocities_bias(data, nu.as_slice());
    let v0 = Motion::new(nu.fixed_rows::<3>(0).into_owned(), nu.fixed_rows::<3>(3).into_owned());
    let mut h = data.base_pose.act_force(&data.base_inertia.mul_motion(&v0));
    for i in 0..n {
        h += data.o_x[i].act_force(&data.inertia[i].mul_motion(&data.v[i]));
    }
    (h.f, h.n)
}

/// `P = m v_c`, `L_O = p_c × P + R I ω` of the free payload.
fn payload_momentum(a: &Attachment, y: &SVector<f64, 13>) -> (Vector3<f64>, Vector3<f64>) {
    let (pc, vc, w) = (y.fixed_rows::<3>(0), y.fixed_rows::<3>(3), y.fixed_rows::<3>(10));
    let r = UnitQuaternion::new_normalize(Quaternion::new(y[9], y[6], y[7], y[8]));
    let p = vc * a.mass;
    (p, pc.cross(&p) + r * (a.inertia * w))
}

fn payload_state(a: &Attachment, y: &SVector<f64, 13>) -> PayloadState {
    let pc: Vector3<f64> = y.fixed_rows::<3>(0).into_owned();
    let vc: Vector3<f64> = y.fixed_rows::<3>(3).into_owned();
    let r = UnitQuaternion::new_normalize(Quaternion::new(y[9], y[6], y[7], y[8]));
    let c = r * a.com;
    let omega = r * y.fixed_rows::<3>(10).into_owned();
    let v0 = vc - omega.cross(&c);
    PayloadState { position: pc - c, orientation: [y[6], y[7], y[8], y[9]], twist: Vector6::new(v0.x, v0.y, v0.z, omega.x, omega.y, omega.z), com: pc }
}

/// One RK4 step of the free payload: `ṗ_c = v_c`, `v̇_c = g`, `Q̇ = ½ Q ⊗ (0, ω)`,
/// `ω̇ = I⁺(−ω × I ω)` (Euler, payload axes), then `|Q| = 1`.
fn rk4_payload(a: &Attachment, g: Vector3<f64>, y0: &SVector<f64, 13>, h: f64) -> SVector<f64, 13> {
    let f = |y: &SVector<f64, 13>| {
        let mut d = SVector::<f64, 13>::zeros();
        let w: Vector3<f64> = y.fixed_rows::<3>(10).into_owned();
        d.fixed_rows_mut::<3>(0).copy_from(&y.fixed_rows::<3>(3));
        d.fixed_rows_mut::<3>(3).copy_from(&g);
        let q = Quaternion::new(y[9], y[6], y[7], y[8]);
        d.fixed_rows_mut::<4>(6).copy_from(&(q * Quaternion::from_imag(w) * 0.5).coords);
        d.fixed_rows_mut::<3>(10).copy_from(&(a.inertia_pinv * (-w.cross(&(a.inertia * w)))));
        d
    };
    let k1 = f(y0);
    let k2 = f(&(y0 + k1 * (0.5 * h)));
    let k3 = f(&(y0 + k2 * (0.5 * h)));
    let k4 = f(&(y0 + k3 * h));
    let mut y = y0 + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    let mut q = y.fixed_rows_mut::<4>(6);
    let norm = q.norm();
    q /= norm;
    y
}
