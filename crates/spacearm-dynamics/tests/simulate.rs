//! The free-floating simulator (`spacearm_dynamics::simulate`): momentum conservation with and
//! without a payload release, the zero-momentum hand motion against `J* φ̇` (docs/theory.md §4.3), the
//! release acceleration commanded through `Q*` (docs/theory.md §4.5), the base orientation against the
//! closed-form torque-free rotation and 4th-order convergence, typed errors, no allocation.

use core::num::NonZeroUsize;

use nalgebra::{DVector, Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector3, Vector6};
use spacearm_dynamics::*;
use spacearm_model::{Base, FrameId, InertialSpec, LinkSpec, Model, ModelDescription, Placement};
use spacearm_testutil::{CountingAllocator, Rng, count, random_tree, sat7};

/// Counts this thread's allocations, so the no-allocation test ignores the other tests' threads.
#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

// ---------------------------------------------------------------------------------------------
// Helpers.

/// Simulated time of the long runs, s. 10 s at 1 ms is 40 000 ABA calls per run: ~0.2 s with
/// the workspace's dev profile (opt-level 1, dependencies at 3) or `--release`; unoptimized
/// (opt-level 0) nalgebra makes one sat7 ABA call ~1.3 ms, i.e. ~55 s per run.
const LONG: f64 = 10.0;
const DT: f64 = 1e-3;

fn steps(t: f64) -> usize {
    (t / DT).round() as usize
}

fn every(k: usize) -> NonZeroUsize {
    NonZeroUsize::new(k).unwrap()
}

/// Joint torques `τⱼ(t) = Σₖ aⱼₖ sin(ωⱼₖ t + φⱼₖ) − d q̇ⱼ`: three sinusoids per joint with
/// random amplitudes, frequencies and phases, plus viscous joint friction `d` (an internal
/// force, so momentum is still conserved; it keeps the light roll joints of sat7 from spinning
/// up to speeds a 1 ms step does not resolve).
struct Torques {
    a: Vec<[f64; 3]>,
    w: Vec<[f64; 3]>,
    phase: Vec<[f64; 3]>,
    damping: f64,
}

impl Torques {
    /// Per joint, the amplitudes sum to a value in `amplitude` (N·m or N); frequencies in
    /// `0.5..3` rad/s.
    fn new(rng: &mut Rng, n: usize, amplitude: (f64, f64), damping: f64) -> Self {
        let mut t = Torques { a: Vec::new(), w: Vec::new(), phase: Vec::new(), damping };
        for _ in 0..n {
            let total = rng.range(amplitude.0, amplitude.1);
            let split = [rng.range(0.2, 1.0), rng.range(0.2, 1.0), rng.range(0.2, 1.0)];
            let sum: f64 = split.iter().sum();
            t.a.push(split.map(|x| total * x / sum));
            t.w.push([rng.range(0.5, 3.0), rng.range(0.5, 3.0), rng.range(0.5, 3.0)]);
            t.phase.push([rng.range(0.0, 6.3), rng.range(0.0, 6.3), rng.range(0.0, 6.3)]);
        }
        t
    }
    fn eval(&self, t: f64, s: &State, tau: &mut [f64]) {
        for (j, x) in tau.iter_mut().enumerate() {
            *x = (0..3).map(|k| self.a[j][k] * (self.w[j][k] * t + self.phase[j][k]).sin()).sum::<f64>() - self.damping * s.qd[j];
        }
    }
}

/// A state with random joint positions, joint velocities and base twist (base pose random too).
fn random_state(rng: &mut Rng, model: &Model, q: f64, qd: f64, twist: f64) -> State {
    let n = model.nq();
    let r = UnitQuaternion::from_scaled_axis(rng.unit_vector3() * rng.range(0.3, 3.0));
    State {
        base_position: Vector3::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), rng.range(-2.0, 2.0)),
        base_orientation: [r.i, r.j, r.k, r.w],
        base_twist: Vector6::from_vec(rng.vec(6, -twist, twist)),
        q: DVector::from_vec(rng.vec(n, -q, q)),
        qd: DVector::from_vec(rng.vec(n, -qd, qd)),
    }
}

fn rotation(q: &[f64; 4]) -> Rotation3<f64> {
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[3], q[0], q[1], q[2])).to_rotation_matrix()
}

/// The robot's momentum `[P; L_O]` (world axes, about the world origin) by the centroidal
/// momentum matrix: `[P; L_g] = A_g ν`, `L_O = L_g + r_g × P` — independent of the simulator's
/// body-by-body sum.
fn centroidal_momentum(model: &Model, s: &State) -> (Vector3<f64>, Vector3<f64>) {
    let mut data = model.data();
    s.set_base_pose_of(&mut data).unwrap();
    let c = centroidal(model, &mut data, s.q.as_slice()).unwrap();
    let h = &c.a_g * s.generalized_velocity();
    let p = Vector3::new(h[0], h[1], h[2]);
    (p, Vector3::new(h[3], h[4], h[5]) + c.com.cross(&p))
}

/// The free payload's momentum from its recorded state and its hand-frame inertia `(m, I_h)`:
/// `P = m v_c`, `L_O = p_c × P + R I_h Rᵀ ω`, `v_c = v_o + ω × (p_c − p_o)`.
fn payload_momentum(p: &PayloadState, mass: f64, inertia_hand: &Matrix3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let r = rotation(&p.orientation);
    let v0 = p.twist.fixed_rows::<3>(0).into_owned();
    let w = p.twist.fixed_rows::<3>(3).into_owned();
    let vc = v0 + w.cross(&(p.com - p.position));
    let lin = vc * mass;
    (lin, p.com.cross(&lin) + r * inertia_hand * r.transpose() * w)
}

/// The angle of a small rotation, `|vee((R − Rᵀ)/2)| = sin θ` (no `acos` rounding near 0).
fn small_angle(r: &Rotation3<f64>) -> f64 {
    let m = r.matrix();
    Vector3::new(m[(2, 1)] - m[(1, 2)], m[(0, 2)] - m[(2, 0)], m[(1, 0)] - m[(0, 1)]).norm() * 0.5
}

/// Largest `|P(t) − P(0)|`, `|L(t) − L(0)|` over the samples.
fn momentum_drift(traj: &Trajectory) -> (f64, f64) {
    let s = traj.samples();
    let (p0, l0) = (s[0].linear_momentum, s[0].angular_momentum);
    s.iter().fold((0.0, 0.0), |(dp, dl), x| (f64::max(dp, (x.linear_momentum - p0).norm()), f64::max(dl, (x.angular_momentum - l0).norm())))
}

/// Hand twist `J ν` (world-aligned at the hand) of `model` in state `s`.
fn hand_twist(model: &Model, s: &State, frame: FrameId) -> Vector6<f64> {
    let mut data = model.data();
    s.set_base_pose_of(&mut data).unwrap();
    let j = frame_jacobian(model, &mut data, s.q.as_slice(), frame).unwrap().clone();
    let nu = s.generalized_velocity();
    Vector6::from_fn(|r, _| (0..nu.len()).map(|c| j[(r, c)] * nu[c]).sum())
}

/// A rigid payload as `(m, c, I_c)`: mass (kg), CoM offset from the hand point (m) and
/// rotational inertia about the CoM (kg·m²), in the axes the caller says.
type Rigid = (f64, Vector3<f64>, Matrix3<f64>);

/// A 100 kg payload with a CoM offset and a full rotational inertia, **world-aligned** at the
/// hand point.
fn payload_100kg_world(rng: &mut Rng) -> Rigid {
    let r = Rotation3::new(rng.unit_vector3() * 1.2);
    let inertia = r.matrix() * Matrix3::from_diagonal(&Vector3::new(8.0, 11.0, 15.0)) * r.matrix().transpose();
    (100.0, Vector3::new(0.35, -0.2, 0.25), inertia)
}

/// The hand-frame [`Payload`] (what the simulator takes) of a payload that is `world`
/// (world-aligned at the hand point) with `model` in state `s`: `c_h = Rᵀ c_w`, `I_h = Rᵀ I_w R`,
/// `R` the hand's rotation in `s`.
fn in_hand(model: &Model, s: &State, frame: FrameId, world: Rigid) -> Payload {
    let (m, c, i) = world;
    let mut data = model.data();
    s.set_base_pose_of(&mut data).unwrap();
    let r = frame_placement(model, &mut data, s.q.as_slice(), frame).unwrap().rot;
    let i_h = r.transpose() * i * r;
    Payload::new(m, r.transpose() * c, (i_h + i_h.transpose()) * 0.5).unwrap()
}

/// [`payload_100kg_world`] at the initial state `s`, in the hand frame: the same payload, at
/// the same place, as the tests gave the simulator when it took world-aligned payloads.
fn payload_100kg(rng: &mut Rng, model: &Model, s: &State, frame: FrameId) -> Payload {
    in_hand(model, s, frame, payload_100kg_world(rng))
}

/// `W = [[m I, −m c̃], [m c̃, I_c − m c̃ c̃]]` (docs/theory.md §4.3) of `(m, c, I_c)`, in its axes.
fn spatial_inertia_of((m, c, i): Rigid) -> Matrix6<f64> {
    let cx = c.cross_matrix();
    let mut w = Matrix6::zeros();
    w.fixed_view_mut::<3, 3>(0, 0).fill_diagonal(m);
    w.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-cx * m));
    w.fixed_view_mut::<3, 3>(3, 0).copy_from(&(cx * m));
    w.fixed_view_mut::<3, 3>(3, 3).copy_from(&(i - cx * cx * m));
    w
}

/// The robot's momentum plus the free payload's at sample `i` (after the release), computed
/// independently of the simulator.
fn independent_total_momentum(robot: &Model, traj: &Trajectory, i: usize, mass: f64, inertia_hand: &Matrix3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let s = &traj.samples()[i];
    assert!(!s.attached);
    let (p, l) = centroidal_momentum(robot, &traj.state(i));
    let (pp, lp) = payload_momentum(&s.payload.unwrap(), mass, inertia_hand);
    (p + pp, l + lp)
}

/// The welded model of a simulator whose payload is still attached (its current model).
fn welded_of(sim: &Simulator) -> &Model {
    assert!(sim.is_attached());
    sim.model()
}

// ---------------------------------------------------------------------------------------------
// 1. Momentum conservation.

/// [`LONG`] (10 s) at 1 ms, torques of 10–50 N·m: the momentum record stays within 1e-9 of its
/// start relative to its initial norm, and agrees with the centroidal momentum at every sample.
#[test]
fn momentum_is_conserved_under_joint_torques() {
    let sat = sat7(Base::Floating);
    let cases: [(&str, Model, (f64, f64)); 3] = [
        ("sat7", sat, (10.0, 50.0)),
        // Random trees: links of 0.5–5 kg (revolute and prismatic joints, fixed-joint links).
        ("random 31", random_tree(31, 6, Base::Floating), (2.0, 10.0)),
        ("random 32", random_tree(32, 8, Base::Floating), (2.0, 10.0)),
    ];
    for (name, model, amplitude) in cases {
        let mut rng = Rng(7);
        let s0 = random_state(&mut rng, &model, 1.0, 0.3, 0.1);
        let torques = Torques::new(&mut rng, model.nq(), amplitude, 5.0);
        let mut sim = Simulator::new(&model, DT, &s0).unwrap();
        let traj = sim.run(steps(LONG), every(steps(LONG) / 40), |t, s, tau| torques.eval(t, s, tau)).unwrap();
        assert_eq!(traj.len(), 41, "{name}: samples at 0, LONG/40, …, LONG");
        assert!((traj.samples().last().unwrap().time - LONG).abs() < 1e-12);
        let s = traj.samples();
        let (p0, l0) = (s[0].linear_momentum.norm(), s[0].angular_momentum.norm());
        let (dp, dl) = momentum_drift(&traj);
        // The arm really moved: some joint travelled more than 0.3 rad (≥ 1.4 rad in 10 s).
        let travel = (0..model.nq()).map(|j| (0..traj.len()).map(|i| (traj.q(i)[j] - traj.q(0)[j]).abs()).fold(0.0, f64::max)).fold(0.0, f64::max);
        println!("{name}: |P0| {p0:.3e} N·s, |L0| {l0:.3e} N·m·s, drift {:.2e} {:.2e} (relative), joint travel {travel:.2} rad", dp / p0, dl / l0);
        assert!(travel > 0.3, "{name}: the joints barely moved ({travel} rad)");
        assert!(dp <= 1e-9 * p0, "{name}: linear momentum drift {dp:e} of {p0:e}");
        assert!(dl <= 1e-9 * l0, "{name}: angular momentum drift {dl:e} of {l0:e}");
        for (i, x) in s.iter().enumerate() {
            let (p, l) = centroidal_momentum(&model, &traj.state(i));
            assert!((p - x.linear_momentum).norm() <= 1e-12 * p0.max(p.norm()), "{name} sample {i}: P {p} vs {}", x.linear_momentum);
            assert!((l - x.angular_momentum).norm() <= 1e-12 * l0.max(l.norm()), "{name} sample {i}: L {l} vs {}", x.angular_momentum);
        }
        // The quaternion stays unit.
        for x in s {
            let norm = x.base_orientation.iter().map(|c| c * c).sum::<f64>().sqrt();
            assert!((norm - 1.0).abs() <= 1e-12, "{name}: |Q| = {norm}");
        }
    }
}

/// sat7 carrying a 100 kg payload that it releases at 0.4 [`LONG`] + 0.5 ms (4.0005 s; inside a
/// step, so the step is split): robot + payload momentum is conserved through the release, the record agrees with an
/// independent computation (welded model before, robot + free rigid body after), and the free
/// payload starts with the hand's pose and twist.
#[test]
fn momentum_is_conserved_across_a_payload_release() {
    let model = sat7(Base::Floating);
    let hand = model.frame_id("hand").unwrap();
    let mut rng = Rng(11);
    let s0 = random_state(&mut rng, &model, 1.0, 0.3, 0.1);
    let payload = payload_100kg(&mut rng, &model, &s0, hand);
    let i_hand = payload.inertia();
    let torques = Torques::new(&mut rng, model.nq(), (10.0, 50.0), 5.0);
    let t_before = 0.4 * LONG;
    let release = t_before + 0.5 * DT;
    let mut sim = Simulator::with_payload(&model, DT, &s0, hand, &payload, Some(release)).unwrap();
    assert!(sim.is_attached());
    let (m0, _) = sim.momentum();

    // Up to the step that holds the release: attached, momentum as the welded robot's.
    let mut tau = |t: f64, s: &State, tau: &mut [f64]| torques.eval(t, s, tau);
    let before = sim.run(steps(t_before), every(steps(LONG) / 100), &mut tau).unwrap();
    assert!(before.samples().iter().all(|s| s.attached && s.payload.is_none()));
    for i in (0..before.len()).step_by(10) {
        let (p, l) = centroidal_momentum(welded_of(&sim), &before.state(i));
        assert!((p - before.samples()[i].linear_momentum).norm() <= 1e-12 * p.norm());
        assert!((l - before.samples()[i].angular_momentum).norm() <= 1e-12 * l.norm());
    }
    let hand_before = hand_twist(&model, &sim.state(), hand);
    sim.step(&mut tau).unwrap();
    assert!(!sim.is_attached());
    assert!((sim.time() - (t_before + DT)).abs() < 1e-12);
    // After the split step the payload has flown 0.5 ms on its own, the hand 0.5 ms under the
    // robot's dynamics: both twists are the hand's at the release ± O(0.5 ms · acceleration).
    let free = sim.payload_state().unwrap();
    let hand_after = hand_twist(&model, &sim.state(), hand);
    let rate = (hand_after - hand_before).norm() / DT;
    assert!((free.twist - hand_after).norm() <= 2.0 * rate * 0.5e-3 + 1e-12, "payload twist {free:?} vs hand {hand_after}");

    let after = sim.run(steps(LONG) - steps(t_before) - 1, every(steps(LONG) / 100), &mut tau).unwrap();
    assert!((sim.time() - LONG).abs() < 1e-9);
    assert!(after.samples().iter().all(|s| !s.attached && s.payload.is_some()));
    let all: Vec<&Sample> = before.samples().iter().chain(after.samples()).collect();
    let (p0, l0) = (all[0].linear_momentum, all[0].angular_momentum);
    assert!((p0 - m0).norm() == 0.0);
    let dp = all.iter().map(|s| (s.linear_momentum - p0).norm()).fold(0.0, f64::max);
    let dl = all.iter().map(|s| (s.angular_momentum - l0).norm()).fold(0.0, f64::max);
    let (p0, l0) = (p0.norm(), l0.norm());
    println!("release: |P0| {p0:.3e} N·s, |L0| {l0:.3e} N·m·s, drift {:.2e} {:.2e} (relative, whole run)", dp / p0, dl / l0);
    assert!(dp <= 1e-9 * p0, "linear momentum drift {dp:e} of {p0:e}");
    assert!(dl <= 1e-9 * l0, "angular momentum drift {dl:e} of {l0:e}");
    for i in 0..after.len() {
        let (p, l) = independent_total_momentum(&model, &after, i, payload.mass(), &i_hand);
        let s = &after.samples()[i];
        assert!((p - s.linear_momentum).norm() <= 1e-11 * p0, "sample {i}: P {p} vs {}", s.linear_momentum);
        assert!((l - s.angular_momentum).norm() <= 1e-11 * l0, "sample {i}: L {l} vs {}", s.angular_momentum);
    }
    let s_end = after.samples().last().unwrap();
    // The payload is spinning off a principal axis (so Euler's equations matter) and its CoM
    // moves in a straight line at constant speed.
    let (fa, fb) = (after.samples()[0].payload.unwrap(), s_end.payload.unwrap());
    let w_body = |p: &PayloadState| rotation(&p.orientation).inverse() * p.twist.fixed_rows::<3>(3).into_owned();
    assert!((w_body(&fa) - w_body(&fb)).norm() > 1e-3 * w_body(&fa).norm(), "body angular velocity should change");
    let vc = |p: &PayloadState| p.twist.fixed_rows::<3>(0).into_owned() + p.twist.fixed_rows::<3>(3).cross(&(p.com - p.position));
    assert!((vc(&fa) - vc(&fb)).norm() <= 1e-12 * vc(&fa).norm().max(1.0));
    let straight = fa.com + vc(&fa) * (s_end.time - after.samples()[0].time);
    assert!((fb.com - straight).norm() <= 1e-10 * (1.0 + fb.com.norm()), "CoM {} vs {}", fb.com, straight);
}

/// A release exactly on a grid time: the payload leaves with the hand's pose and twist.
#[test]
fn a_released_payload_starts_with_the_hand_motion() {
    let model = sat7(Base::Floating);
    let hand = model.frame_id("hand").unwrap();
    let mut rng = Rng(12);
    let s0 = random_state(&mut rng, &model, 1.0, 0.3, 0.1);
    let payload = payload_100kg(&mut rng, &model, &s0, hand);
    let torques = Torques::new(&mut rng, model.nq(), (10.0, 50.0), 5.0);
    let mut sim = Simulator::with_payload(&model, 1e-3, &s0, hand, &payload, Some(0.25)).unwrap();
    let traj = sim.run(250, every(50), |t, s, tau| torques.eval(t, s, tau)).unwrap();
    let last = traj.samples().last().unwrap();
    assert!((last.time - 0.25).abs() < 1e-12);
    assert!(!last.attached);
    let free = last.payload.unwrap();
    let state = traj.state(traj.len() - 1);
    let v = hand_twist(&model, &state, hand);
    assert!((free.twist - v).norm() <= 1e-12 * v.norm(), "twist {} vs hand {v}", free.twist);
    let mut data = model.data();
    state.set_base_pose_of(&mut data).unwrap();
    let x = frame_placement(&model, &mut data, state.q.as_slice(), hand).unwrap();
    assert!((free.position - x.trans).norm() <= 1e-12 * x.trans.norm());
    assert!((rotation(&free.orientation).matrix() - x.rot).abs().max() <= 1e-12);
    // The CoM is the hand-frame offset carried with the hand: p_c = p_h + R_h c_h.
    assert!((free.com - (x.trans + x.rot * payload.com())).norm() <= 1e-12 * free.com.norm());
    // Release at t = 0: never attached.
    let sim0 = Simulator::with_payload(&model, 1e-3, &s0, hand, &payload, Some(0.0)).unwrap();
    assert!(!sim0.is_attached() && sim0.payload_state().is_some());
    // A point mass (no rotational inertia: Euler's equations leave its spin alone).
    let point = Payload::point_mass(20.0).unwrap();
    let mut sim = Simulator::with_payload(&model, 1e-3, &s0, hand, &point, Some(0.0205)).unwrap();
    let (p0, l0) = sim.momentum();
    let traj = sim.run(50, every(10), |t, s, tau| torques.eval(t, s, tau)).unwrap();
    let (a, b) = (traj.samples()[3].payload.unwrap(), traj.samples()[5].payload.unwrap());
    assert!((a.twist.fixed_rows::<3>(3) - b.twist.fixed_rows::<3>(3)).norm() <= 1e-15 * a.twist.norm());
    let (p1, l1) = sim.momentum();
    let (dp, dl) = ((p1 - p0).norm() / p0.norm(), (l1 - l0).norm() / l0.norm());
    // (~1e-10, all of it in the first steps: the friction on link 7's light roll is a 3 ms
    // time constant that RK4 at 1 ms resolves only to that level; the release adds nothing.)
    assert!(dp <= 1e-9 && dl <= 1e-9, "point-mass release: momentum drift {dp:e}, {dl:e} (relative)");
}

// ---------------------------------------------------------------------------------------------
// 2. Zero momentum: the hand moves by J* φ̇.

/// From rest (zero momentum), under joint torques, the simulated hand twist `J ν` equals
/// `J* φ̇` (docs/theory.md §4.3) at every sample, and the momentum stays at zero relative to the momentum
/// the bodies exchange (the largest `Σ mᵢ |v_ci|` over the samples, N·s, the scale used since
/// the initial one is zero).
#[test]
fn from_rest_the_hand_moves_by_j_star_phidot() {
    let sat = sat7(Base::Floating);
    let tree = random_tree(33, 7, Base::Floating);
    let tree_frame = FrameId(tree.frames().len() - 1);
    for (name, model, frame, amplitude) in [("sat7", &sat, sat.frame_id("hand").unwrap(), (10.0, 50.0)), ("random 33", &tree, tree_frame, (2.0, 10.0))] {
        let mut rng = Rng(5);
        let mut s0 = random_state(&mut rng, model, 1.0, 0.0, 0.0);
        s0.qd.fill(0.0);
        s0.base_twist.fill(0.0);
        let torques = Torques::new(&mut rng, model.nq(), amplitude, 5.0);
        let mut sim = Simulator::new(model, DT, &s0).unwrap();
        let t_end = 0.3 * LONG;
        let traj = sim.run(steps(t_end), every(steps(t_end) / 30), |t, s, tau| torques.eval(t, s, tau)).unwrap();
        let mut worst: f64 = 0.0;
        let (mut momentum, mut scale): (f64, f64) = (0.0, 0.0);
        for i in 1..traj.len() {
            let s = traj.state(i);
            let v = hand_twist(model, &s, frame);
            let mut data = model.data();
            s.set_base_pose_of(&mut data).unwrap();
            let ff = free_flying(model, &mut data, s.q.as_slice(), frame).unwrap();
            let js = Vector6::from_fn(|r, _| (0..model.nq()).map(|c| ff.j_star[(r, c)] * s.qd[c]).sum());
            assert!(js.norm() > 1e-3, "{name}: the hand should move");
            worst = worst.max((v - js).norm() / js.norm());
            scale = scale.max(exchanged_momentum(model, &s));
            let x = &traj.samples()[i];
            momentum = momentum.max(x.linear_momentum.norm().max(x.angular_momentum.norm()));
        }
        let worst_momentum = momentum / scale;
        println!("{name}: max |Jν − J*φ̇| / |J*φ̇| = {worst:.2e}; max |momentum| / Σ m|v| = {worst_momentum:.2e}");
        assert!(worst <= 1e-9, "{name}: hand twist differs from J* φ̇ by {worst:e} (relative)");
        assert!(worst_momentum <= 1e-9, "{name}: momentum {worst_momentum:e} of the exchanged momentum");
    }
}

/// `Σᵢ mᵢ |v_ci|` over base and bodies: the size of the momenta the bodies exchange. Each
/// body's first frame is its own link frame (identity placement), so its CoM velocity is
/// `ṗ + ω × R c` from that frame's Jacobian.
fn exchanged_momentum(model: &Model, s: &State) -> f64 {
    let mut data = model.data();
    s.set_base_pose_of(&mut data).unwrap();
    let nu = s.generalized_velocity();
    let mut total = 0.0;
    for (f, frame) in model.frames().iter().enumerate() {
        if model.frames().iter().position(|g| g.body == frame.body) != Some(f) {
            continue;
        }
        let inertia = match frame.body {
            Some(b) => model.bodies()[b].inertia,
            None => *model.base_inertia(),
        };
        let j = frame_jacobian(model, &mut data, s.q.as_slice(), FrameId(f)).unwrap().clone();
        let x = frame_placement(model, &mut data, s.q.as_slice(), FrameId(f)).unwrap();
        let twist = Vector6::from_fn(|r, _| (0..nu.len()).map(|c| j[(r, c)] * nu[c]).sum());
        let (v, w) = (twist.fixed_rows::<3>(0).into_owned(), twist.fixed_rows::<3>(3).into_owned());
        total += inertia.mass * (v + w.cross(&(x.rot * inertia.com))).norm();
    }
    total
}

// ---------------------------------------------------------------------------------------------
// 3. Release: τ = Q* W V̇_h gives the hand the commanded acceleration.

#[test]
fn q_star_torques_give_the_commanded_release_acceleration() {
    let model = sat7(Base::Floating);
    let hand = model.frame_id("hand").unwrap();
    let mut rng = Rng(21);
    let mut s0 = random_state(&mut rng, &model, 1.0, 0.0, 0.0);
    s0.qd.fill(0.0);
    s0.base_twist.fill(0.0);
    let world = payload_100kg_world(&mut rng);
    let payload = in_hand(&model, &s0, hand, world);
    let w = spatial_inertia_of(world);
    let mut data = model.data();
    s0.set_base_pose_of(&mut data).unwrap();
    let ff = free_flying(&model, &mut data, s0.q.as_slice(), hand).unwrap();
    let q_star = q_star(ff, &w).unwrap();
    let random = Vector6::from_vec(rng.vec(6, -0.2, 0.2));
    for (name, vdot) in [("0.1 m/s² along x", Vector6::new(0.1, 0.0, 0.0, 0.0, 0.0, 0.0)), ("random", random)] {
        let f_h = w * vdot;
        let tau: DVector<f64> = &q_star * DVector::from_column_slice(f_h.as_slice());

        // (a) The simulator's dynamics at t = 0: V̇_h = J ν̇ (J̇ν = 0 at rest).
        // Steps of h = 0.1 ms for the finite differences in (b).
        let h = 1e-4;
        let mut sim = Simulator::with_payload(&model, h, &s0, hand, &payload, None).unwrap();
        let welded_hand = sim.model().frame_id("hand").unwrap();
        let mut wd = sim.model().data();
        s0.set_base_pose_of(&mut wd).unwrap();
        let j = frame_jacobian(sim.model(), &mut wd, s0.q.as_slice(), welded_hand).unwrap().clone();
        let nudot = sim.accelerations(tau.as_slice()).unwrap().clone();
        let acc = Vector6::from_fn(|r, _| (0..nudot.len()).map(|c| j[(r, c)] * nudot[c]).sum());
        let err = (acc - vdot).norm() / vdot.norm();
        // Without the payload the same torques give another acceleration (the test can fail).
        let mut bare = Simulator::new(&model, 1e-3, &s0).unwrap();
        let nudot_bare = bare.accelerations(tau.as_slice()).unwrap().clone();
        let acc_bare = Vector6::from_fn(|r, _| (0..nudot_bare.len()).map(|c| j[(r, c)] * nudot_bare[c]).sum());
        assert!((acc_bare - vdot).norm() > 0.1 * vdot.norm());

        // (b) Finite differences of the simulated hand twist V(t) = a t + b t²/2 + c t³/6 + …
        // (V(0) = 0): (4V(h) − V(2h)) / 2h = a − c h²/3 + O(h³), with c estimated by the third
        // difference; the bound allows 3× that term.
        let constant = tau.clone();
        let traj = sim.run(3, every(1), |_, _, out| out.copy_from_slice(constant.as_slice())).unwrap();
        let v: Vec<Vector6<f64>> = (0..4).map(|i| hand_twist(&model, &traj.state(i), hand)).collect();
        assert_eq!(v[0], Vector6::zeros());
        let fd = (v[1] * 4.0 - v[2]) / (2.0 * h);
        let jerk = (v[3] - v[2] * 3.0 + v[1] * 3.0 - v[0]) / (h * h * h);
        let bound = 3.0 * jerk.norm() * h * h / 3.0 + 1e-12 * vdot.norm();
        let fd_err = (fd - vdot).norm();
        println!("{name}: |J ν̇ − V̇_h| / |V̇_h| = {err:.2e}; finite differences {:.2e} (bound {:.2e})", fd_err / vdot.norm(), bound / vdot.norm());
        assert!(err <= 1e-6, "{name}: the welded model accelerates the hand at {acc}, commanded {vdot}");
        assert!(fd_err <= bound, "{name}: finite-difference acceleration {fd} vs {vdot} (error {fd_err:e}, bound {bound:e})");
    }
}

// ---------------------------------------------------------------------------------------------
// 4. Base orientation and order of accuracy.

/// A single free rigid body, axially symmetric (principal moments I₁ = I₂ ≠ I₃, principal axes
/// tilted in the link frame, CoM off the link origin), tumbling with no torque: the closed form
/// `R(t) = exp(t [L/I₁]×) R₀ exp(−λ t [e]×)`, `λ = (I₃ − I₁)(e·ω₀)/I₁` (e the symmetry axis in
/// body axes), `p(t) = p_c(0) + v_c t − R(t) c`.
#[test]
fn a_tumbling_rigid_body_follows_the_closed_form() {
    let (i1, i3) = (2.0, 3.5);
    let rpy = [0.4, -0.7, 1.1];
    let com = Vector3::new(0.3, -0.1, 0.2);
    let principal = Placement::new([com.x, com.y, com.z], rpy).isometry().rotation.to_rotation_matrix();
    let inertial = InertialSpec { origin: Placement::new([com.x, com.y, com.z], rpy), mass: 50.0, inertia: [i1, 0.0, 0.0, i1, 0.0, i3] };
    let model = ModelDescription::new("top").link(LinkSpec::new("body").with_inertial(inertial)).build(Base::Floating).unwrap();
    assert_eq!(model.nq(), 0);
    let e = principal * Vector3::z();
    let i_c = principal.matrix() * Matrix3::from_diagonal(&Vector3::new(i1, i1, i3)) * principal.matrix().transpose();

    let r0 = UnitQuaternion::from_scaled_axis(Vector3::new(0.3, 0.8, -0.5));
    let mut s0 = State::new(&model);
    s0.base_position = Vector3::new(1.0, -2.0, 0.5);
    s0.base_orientation = [r0.i, r0.j, r0.k, r0.w];
    let w0 = Vector3::new(0.9, -0.4, 1.3);
    let v0 = Vector3::new(0.05, 0.02, -0.03);
    s0.base_twist = Vector6::new(v0.x, v0.y, v0.z, w0.x, w0.y, w0.z);

    let t_end = 5.0;
    let r0m = r0.to_rotation_matrix();
    let l = r0m * (i_c * w0);
    let lambda = (i3 - i1) * e.dot(&w0) / i1;
    let r_exact = Rotation3::new(l / i1 * t_end) * r0m * Rotation3::new(-e * lambda * t_end);
    let vc = r0m * (v0 + w0.cross(&com));
    let p_exact = s0.base_position + r0m * com + vc * t_end - r_exact * com;

    let error = |dt: f64| {
        let mut sim = Simulator::new(&model, dt, &s0).unwrap();
        let traj = sim.run((t_end / dt).round() as usize, every(10), |_, _, _| {}).unwrap();
        for x in traj.samples() {
            let norm = x.base_orientation.iter().map(|c| c * c).sum::<f64>().sqrt();
            assert!((norm - 1.0).abs() <= 1e-12, "|Q| = {norm}");
        }
        let last = traj.samples().last().unwrap();
        assert!((last.time - t_end).abs() < 1e-9);
        let r = rotation(&last.base_orientation);
        (small_angle(&(r * r_exact.inverse())), (last.base_position - p_exact).norm())
    };
    let (a1, p1) = error(0.02);
    let (a2, p2) = error(0.01);
    let (a3, p3) = error(1e-3);
    println!(
        "rigid body: orientation errors {a1:.3e} {a2:.3e} (ratio {:.2}), {a3:.2e} at 1 ms; position {p1:.3e} {p2:.3e} (ratio {:.2}), {p3:.2e}",
        a1 / a2,
        p1 / p2
    );
    assert!((12.0..20.0).contains(&(a1 / a2)), "orientation error ratio {} (4th order: 16)", a1 / a2);
    assert!((12.0..20.0).contains(&(p1 / p2)), "position error ratio {} (4th order: 16)", p1 / p2);
    assert!(a3 <= 1e-10 && p3 <= 1e-10, "at 1 ms: {a3:e} rad, {p3:e} m");
}

/// sat7 under state-dependent torques, with a payload released between grid times: halving
/// the step divides the error (against a run at a 4× smaller step than the smallest) by ≈ 16,
/// also across the split release step, which a release snapped to the grid would spoil
/// (order 1). Light joint friction here: a stiff one (0.017 kg·m² roll inertia of link 7 over
/// 5 N·m·s is a 3 ms time constant) leaves the asymptotic range at these steps.
#[test]
fn sat7_converges_at_fourth_order_through_a_release() {
    let model = sat7(Base::Floating);
    let hand = model.frame_id("hand").unwrap();
    let mut rng = Rng(41);
    let s0 = random_state(&mut rng, &model, 1.0, 0.5, 0.1);
    let payload = payload_100kg(&mut rng, &model, &s0, hand);
    let torques = Torques::new(&mut rng, model.nq(), (10.0, 50.0), 0.5);
    // A multiple of every step below.
    let t_end = 0.48;
    let release = 0.2137;
    let run = |dt: f64| {
        let mut sim = Simulator::with_payload(&model, dt, &s0, hand, &payload, Some(release)).unwrap();
        let steps = (t_end / dt).round() as usize;
        let traj = sim.run(steps, every(steps), |t, s, tau| torques.eval(t, s, tau)).unwrap();
        let last = traj.len() - 1;
        let x = &traj.samples()[last];
        let p = x.payload.unwrap();
        let mut v: Vec<f64> = Vec::new();
        v.extend(x.base_position.iter());
        v.extend(x.base_orientation.iter());
        v.extend(x.base_twist.iter());
        v.extend(traj.q(last));
        v.extend(traj.qd(last));
        v.extend(p.position.iter());
        v.extend(p.orientation.iter());
        v.extend(p.twist.iter());
        DVector::from_vec(v)
    };
    let reference = run(5e-4);
    let e: Vec<f64> = [8e-3, 4e-3, 2e-3].iter().map(|&dt| (run(dt) - &reference).amax()).collect();
    println!("sat7 with release: errors {:.3e} {:.3e} {:.3e}, ratios {:.2} {:.2}", e[0], e[1], e[2], e[0] / e[1], e[1] / e[2]);
    for r in [e[0] / e[1], e[1] / e[2]] {
        assert!((12.0..20.0).contains(&r), "error ratio {r} (4th order: 16)");
    }
}

// ---------------------------------------------------------------------------------------------
// 5. Errors and allocation.

#[test]
fn bad_inputs_are_typed_errors() {
    let model = sat7(Base::Floating);
    let hand = model.frame_id("hand").unwrap();
    let s0 = State::new(&model);
    for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        assert!(matches!(Simulator::new(&model, dt, &s0), Err(DynamicsError::OutOfDomain { argument: "the time step dt", .. })), "dt = {dt}");
    }
    let fixed = sat7(Base::Fixed);
    assert!(matches!(Simulator::new(&fixed, 1e-3, &s0), Err(DynamicsError::FixedBase { .. })));

    let mut short = s0.clone();
    short.q = DVector::zeros(6);
    assert!(matches!(Simulator::new(&model, 1e-3, &short), Err(DynamicsError::WrongLength { arg: "state.q", expected: 7, got: 6 })));
    let mut bad = s0.clone();
    bad.qd[2] = f64::NAN;
    assert!(matches!(Simulator::new(&model, 1e-3, &bad), Err(DynamicsError::NonFinite { arg: "state.qd", index: 2, .. })));
    let mut bad = s0.clone();
    bad.base_orientation = [0.0, 0.0, 0.1, 1.0];
    assert!(matches!(Simulator::new(&model, 1e-3, &bad), Err(DynamicsError::BadBasePose(_))));

    let payload = Payload::point_mass(5.0).unwrap();
    for tr in [-1.0, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(Simulator::with_payload(&model, 1e-3, &s0, hand, &payload, Some(tr)), Err(DynamicsError::BadPayload { field: "release_time", .. })),
            "release time {tr}"
        );
    }
    assert!(matches!(Simulator::with_payload(&model, 1e-3, &s0, FrameId(99), &payload, None), Err(DynamicsError::BadFrameId(99))));

    // A torque callback returning NaN at joint 3 from t = 0.0105 s: a typed error naming the
    // joint, and the state stays at the last completed step.
    let mut sim = Simulator::new(&model, 1e-3, &s0).unwrap();
    let result = sim.run(100, every(1), |t, _, tau| {
        tau.fill(1.0);
        if t > 0.0105 {
            tau[3] = f64::NAN;
        }
    });
    match result {
        Err(DynamicsError::NonFinite { index: 3, value, .. }) => assert!(value.is_nan()),
        other => panic!("expected NonFinite at joint 3, got {other:?}"),
    }
    assert!((sim.time() - 0.010).abs() < 1e-12, "stopped at {}", sim.time());
    let mut f = |_: f64, _: &State, tau: &mut [f64]| tau[0] = f64::INFINITY;
    assert!(matches!(sim.step(&mut f), Err(DynamicsError::NonFinite { index: 0, .. })));
    assert!(matches!(sim.accelerations(&[0.0; 3]), Err(DynamicsError::WrongLength { arg: "tau", expected: 7, got: 3 })));

    // A massless moving body: ABA's error comes through.
    let d = ModelDescription::new("massless")
        .link(LinkSpec::new("base").with_inertial(InertialSpec::new(10.0, Vector3::zeros(), Matrix3::identity())))
        .link(LinkSpec::new("tip"))
        .joint(spacearm_model::JointSpec::revolute("j", "base", "tip", [0.0, 0.0, 1.0]));
    let m = d.build(Base::Floating).unwrap();
    let mut sim = Simulator::new(&m, 1e-3, &State::new(&m)).unwrap();
    assert!(matches!(sim.step(&mut |_: f64, _: &State, _: &mut [f64]| {}), Err(DynamicsError::NotPositiveDefinite { .. })));
}

#[test]
fn stepping_does_not_allocate() {
    let model = sat7(Base::Floating);
    let hand = model.frame_id("hand").unwrap();
    let mut rng = Rng(3);
    let s0 = random_state(&mut rng, &model, 1.0, 0.3, 0.1);
    let payload = payload_100kg(&mut rng, &model, &s0, hand);
    let torques = Torques::new(&mut rng, model.nq(), (10.0, 50.0), 5.0);
    let mut sim = Simulator::with_payload(&model, 1e-3, &s0, hand, &payload, Some(0.0505)).unwrap();
    let mut f = |t: f64, s: &State, tau: &mut [f64]| torques.eval(t, s, tau);
    // 100 steps through the split release step, and the momentum.
    let n = count(|| {
        for _ in 0..100 {
            sim.step(&mut f).unwrap();
        }
        let _ = sim.momentum();
    });
    assert!(!sim.is_attached());
    assert_eq!(n, 0, "{n} allocations in 100 steps");
    // A run allocates its trajectory once, whatever its length.
    let short = count(|| {
        sim.run(10, every(1), &mut f).unwrap();
    });
    let long = count(|| {
        sim.run(200, every(1), &mut f).unwrap();
    });
    assert_eq!(short, long, "run allocations: {short} for 10 steps, {long} for 200");
}
