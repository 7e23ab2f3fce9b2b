//! The simulator's payload is described in the hand frame that holds it (docs/theory.md §4.3):
//! `com` is the CoM offset from the hand frame's origin and `inertia` the rotational inertia about
//! the CoM, both in hand axes. On sat7, at a posture whose hand rotation `R` is far from the
//! identity, with a payload whose CoM is off every hand axis and whose inertia is anisotropic
//! with principal axes tilted in the hand frame:
//!
//! 1. the simulator's initial accelerations and momentum are those of an independently welded
//!    model (the payload as a link of its own, placed at its CoM along its principal axes,
//!    solved by CRBA + RNEA rather than ABA);
//! 2. at rest, the hand's acceleration obeys the free-flying relation `τ = H* φ̈ + J*ᵀ F_h` with
//!    `F_h = W V̇_h` (docs/theory.md §4.3, Eqs. 29 and 32) and `W` built from the payload rotated
//!    into world axes, `c = R c_h`, `I_c = R I_h Rᵀ` — and not with the unrotated values;
//! 3. the released payload's frame is the hand frame at the release, its CoM the hand point plus
//!    `R c_h`, before and during its free flight, and its momentum uses `R I_h Rᵀ`.
//!
//! Each check is paired with one that the former convention (a world-aligned payload) fails.

use core::num::NonZeroUsize;

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector3, Vector6};
use spacearm_dynamics::*;
use spacearm_model::{Base, InertialSpec, JointSpec, LinkSpec, Model, Placement};
use spacearm_testutil::sat7;

/// The payload, hand frame: 80 kg, CoM at `COM` (m), principal moments `MOMENTS` (kg·m²) about
/// principal axes at roll-pitch-yaw `RPY` in hand axes.
const MASS: f64 = 80.0;
const COM: [f64; 3] = [0.3, -0.25, 0.45];
const MOMENTS: [f64; 3] = [3.0, 5.5, 7.5];
const RPY: [f64; 3] = [0.5, -0.4, 0.8];

/// The payload's CoM frame in the hand frame: at `COM`, axes along its principal axes.
fn principal_frame() -> Placement {
    Placement::new(COM, RPY)
}

/// `(c_h, I_h)`: CoM offset and rotational inertia about the CoM, hand axes.
fn payload_in_hand() -> (Vector3<f64>, Matrix3<f64>) {
    let r = principal_frame().isometry().rotation.to_rotation_matrix();
    let i = r.matrix() * Matrix3::from_diagonal(&Vector3::from(MOMENTS)) * r.matrix().transpose();
    (Vector3::from(COM), (i + i.transpose()) * 0.5)
}

/// The [`Payload`] the simulator takes: the hand-frame values as they are.
fn payload() -> Payload {
    let (c, i) = payload_in_hand();
    Payload::new(MASS, c, i).unwrap()
}

/// The same numbers read the former way, as world-aligned: the payload turned into hand axes
/// by `Rᵀ`, i.e. the hand-frame payload with `c = Rᵀ c_h`, `I = Rᵀ I_h R` (what a simulator that
/// still converted world values at the initial state would have welded).
fn misread(r: &Matrix3<f64>) -> Payload {
    let (c, i) = payload_in_hand();
    let i = r.transpose() * i * r;
    Payload::new(MASS, r.transpose() * c, (i + i.transpose()) * 0.5).unwrap()
}

/// sat7 with the payload welded on, built here independently of the simulator: a link `cargo`
/// whose frame is the payload's CoM frame (a fixed joint from `hand` at [`principal_frame`]),
/// carrying the diagonal principal moments at its origin.
fn welded(robot: &Model) -> Model {
    let [a, b, c] = MOMENTS;
    let inertial = InertialSpec { origin: Placement::identity(), mass: MASS, inertia: [a, 0.0, 0.0, b, 0.0, c] };
    let d = robot
        .description()
        .clone()
        .link(LinkSpec::new("cargo").with_inertial(inertial))
        .joint(JointSpec::fixed("cargo_joint", "hand", "cargo").origin(principal_frame()));
    let mut m = d.build(Base::Floating).unwrap();
    m.set_gravity(robot.gravity()).unwrap();
    assert_eq!(m.joint_names(), robot.joint_names());
    m
}

/// A posture of sat7 with a tilted base and bent joints; moving unless `at_rest`.
fn posture(model: &Model, at_rest: bool) -> State {
    let base = UnitQuaternion::from_scaled_axis(Vector3::new(0.4, -0.9, 0.6));
    let mut s = State::new(model);
    s.base_position = Vector3::new(0.7, -1.2, 0.4);
    s.base_orientation = [base.i, base.j, base.k, base.w];
    s.q = DVector::from_vec(vec![0.7, -1.1, 0.4, 1.3, -0.6, 0.9, -0.5]);
    if !at_rest {
        s.qd = DVector::from_vec(vec![0.3, -0.2, 0.5, -0.4, 0.25, -0.35, 0.6]);
        s.base_twist = Vector6::new(0.02, -0.01, 0.015, 0.03, -0.02, 0.04);
    }
    s
}

/// Joint torques, N·m.
fn torques() -> DVector<f64> {
    DVector::from_vec(vec![40.0, -25.0, 30.0, -15.0, 10.0, -8.0, 5.0])
}

/// The hand pose of `model` (frame `hand`) in state `s`.
fn hand_pose(model: &Model, s: &State) -> Se3 {
    let mut data = model.data();
    s.set_base_pose_of(&mut data).unwrap();
    frame_placement(model, &mut data, s.q.as_slice(), model.frame_id("hand").unwrap()).unwrap()
}

/// The hand twist `J ν` (world-aligned at the hand point) of `model` in state `s`.
fn hand_twist(model: &Model, s: &State) -> Vector6<f64> {
    let mut data = model.data();
    s.set_base_pose_of(&mut data).unwrap();
    let j = frame_jacobian(model, &mut data, s.q.as_slice(), model.frame_id("hand").unwrap()).unwrap();
    let nu = s.generalized_velocity();
    Vector6::from_fn(|r, _| (0..nu.len()).map(|c| j[(r, c)] * nu[c]).sum())
}

/// `ν̇` of `model` in state `s` under joint torques `tau`, by `M ν̇ = [0; τ] − C(q, ν)` (CRBA and
/// RNEA, not ABA).
fn accelerations_by_crba(model: &Model, s: &State, tau: &DVector<f64>) -> DVector<f64> {
    let mut data = model.data();
    s.set_base_pose_of(&mut data).unwrap();
    let nu = s.generalized_velocity();
    let m = crba(model, &mut data, s.q.as_slice()).unwrap().clone();
    let c = nonlinear_effects(model, &mut data, s.q.as_slice(), nu.as_slice()).unwrap().clone();
    let mut rhs = -c;
    let mut joints = rhs.rows_mut(6, tau.len());
    joints += tau;
    m.cholesky().unwrap().solve(&rhs)
}

/// `[P; L_O]` of `model` in state `s` by the centroidal momentum matrix: `[P; L_g] = A_g ν`,
/// `L_O = L_g + r_g × P`.
fn momentum_of(model: &Model, s: &State) -> (Vector3<f64>, Vector3<f64>) {
    let mut data = model.data();
    s.set_base_pose_of(&mut data).unwrap();
    let c = centroidal(model, &mut data, s.q.as_slice()).unwrap();
    let h = &c.a_g * s.generalized_velocity();
    let p = Vector3::new(h[0], h[1], h[2]);
    (p, Vector3::new(h[3], h[4], h[5]) + c.com.cross(&p))
}

/// `W = [[m I, −m c̃], [m c̃, I_c − m c̃ c̃]]` about the hand point, in the axes of `c` and `I_c`.
fn spatial_inertia(m: f64, c: &Vector3<f64>, i_c: &Matrix3<f64>) -> Matrix6<f64> {
    let cx = c.cross_matrix();
    let mut w = Matrix6::zeros();
    w.fixed_view_mut::<3, 3>(0, 0).fill_diagonal(m);
    w.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-cx * m));
    w.fixed_view_mut::<3, 3>(3, 0).copy_from(&(cx * m));
    w.fixed_view_mut::<3, 3>(3, 3).copy_from(&(i_c - cx * cx * m));
    w
}

fn relative(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

/// The rotation of a quaternion `[x, y, z, w]`.
fn rotation(q: &[f64; 4]) -> Rotation3<f64> {
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[3], q[0], q[1], q[2])).to_rotation_matrix()
}

/// The posture is one where hand and world axes differ a lot, and the payload is one whose
/// rotation matters: otherwise the checks below could not tell the frames apart.
#[test]
fn the_posture_and_payload_tell_the_frames_apart() {
    let model = sat7(Base::Floating);
    let r = hand_pose(&model, &posture(&model, true)).rot;
    let angle = Rotation3::from_matrix_unchecked(r).angle();
    let (c, i) = payload_in_hand();
    println!("hand rotation {angle:.3} rad; |R c_h − c_h| = {:.3} m; |R I_h Rᵀ − I_h| = {:.3} kg·m²", (r * c - c).norm(), (r * i * r.transpose() - i).norm());
    assert!(angle > 0.5, "hand rotation angle {angle} rad");
    assert!((r * c - c).norm() > 0.2);
    assert!((r * i * r.transpose() - i).norm() > 1.0);
    assert!(c.iter().all(|x| x.abs() > 0.1), "CoM off every hand axis");
    assert!(i.iter().enumerate().filter(|(k, _)| k % 4 != 0).all(|(_, x)| x.abs() > 0.05), "off-diagonal inertia");
}

/// 1. With velocities (so Coriolis terms of the payload count too): the simulator's `ν̇` and
///    momentum equal the independently welded model's.
#[test]
fn initial_accelerations_and_momentum_match_a_welded_model() {
    let robot = sat7(Base::Floating);
    let hand = robot.frame_id("hand").unwrap();
    let reference = welded(&robot);
    let s = posture(&robot, false);
    let tau = torques();

    let mut sim = Simulator::with_payload(&robot, 1e-3, &s, hand, &payload(), None).unwrap();
    let nudot = sim.accelerations(tau.as_slice()).unwrap().clone();
    let expected = accelerations_by_crba(&reference, &s, &tau);
    let err = relative(&nudot, &expected);
    let (p, l) = sim.momentum();
    let (p_ref, l_ref) = momentum_of(&reference, &s);
    let (ep, el) = ((p - p_ref).norm() / p_ref.norm(), (l - l_ref).norm() / l_ref.norm());

    // The former reading welds another payload: other accelerations, other momentum.
    let r = hand_pose(&robot, &s).rot;
    let mut old = Simulator::with_payload(&robot, 1e-3, &s, hand, &misread(&r), None).unwrap();
    let nudot_old = old.accelerations(tau.as_slice()).unwrap().clone();
    let err_old = relative(&nudot_old, &expected);
    let (_, l_old) = old.momentum();
    let el_old = (l_old - l_ref).norm() / l_ref.norm();
    println!("ν̇ vs welded model: {err:.2e} (world-read payload: {err_old:.2e}); momentum {ep:.2e} {el:.2e} (world-read L: {el_old:.2e})");
    assert!(err <= 1e-10, "ν̇ {nudot} vs welded {expected} ({err:e})");
    assert!(ep <= 1e-12 && el <= 1e-12, "momentum P {p} vs {p_ref}, L {l} vs {l_ref}");
    assert!(err_old > 1e-2 && el_old > 1e-3, "the frames should give different dynamics ({err_old:e}, {el_old:e})");
}

/// 2. At rest: with `V̇_h = J ν̇` the hand's acceleration (`J̇ ν = 0` at rest) and
///    `F_h = W V̇_h` the wrench the hand applies to the payload, the robot without the payload
///    obeys `τ = H* φ̈ + J*ᵀ F_h` — with `W` of the payload rotated into world axes.
#[test]
fn at_rest_the_hand_obeys_the_free_flying_relation_with_the_rotated_payload() {
    let robot = sat7(Base::Floating);
    let hand = robot.frame_id("hand").unwrap();
    let s = posture(&robot, true);
    let tau = torques();
    let mut sim = Simulator::with_payload(&robot, 1e-3, &s, hand, &payload(), None).unwrap();
    let nudot = sim.accelerations(tau.as_slice()).unwrap().clone();
    let phi_ddot = nudot.rows(6, robot.nq()).into_owned();

    let mut data = robot.data();
    s.set_base_pose_of(&mut data).unwrap();
    let j = frame_jacobian(&robot, &mut data, s.q.as_slice(), hand).unwrap().clone();
    let vdot_h = Vector6::from_fn(|r, _| (0..nudot.len()).map(|c| j[(r, c)] * nudot[c]).sum::<f64>());
    let r = frame_placement(&robot, &mut data, s.q.as_slice(), hand).unwrap().rot;
    let ff = free_flying(&robot, &mut data, s.q.as_slice(), hand).unwrap();
    let (j_star, h_star) = (DMatrix::from_column_slice(6, robot.nq(), ff.j_star.as_slice()), ff.h_star.clone());
    let residual = |w: &Matrix6<f64>| {
        let f_h = w * vdot_h;
        let rhs = &h_star * &phi_ddot + j_star.transpose() * DVector::from_column_slice(f_h.as_slice());
        relative(&rhs, &tau)
    };

    let (c_h, i_h) = payload_in_hand();
    let (c, i_c) = (r * c_h, r * i_h * r.transpose());
    let err = residual(&spatial_inertia(MASS, &c, &i_c));
    // The relation needs the payload, rotated: without it, or with the hand-frame values read
    // as world-aligned, it fails.
    let err_bare = residual(&Matrix6::zeros());
    let err_unrotated = residual(&spatial_inertia(MASS, &c_h, &i_h));
    println!("|τ − H*φ̈ − J*ᵀ W V̇_h| / |τ| = {err:.2e}; without payload {err_bare:.2e}; W of unrotated c_h, I_h {err_unrotated:.2e}");
    assert!(err <= 1e-10, "free-flying relation off by {err:e} (relative)");
    assert!(err_bare > 0.1 && err_unrotated > 1e-2, "the check should tell the frames apart ({err_bare:e}, {err_unrotated:e})");
}

/// 3. Released on a grid time after 40 ms under torques, the payload's frame is the hand frame,
///    its CoM `p_h + R_h c_h` and its twist the hand's; in free flight its CoM stays at
///    `p + R c_h` of its own pose. Released at t = 0, robot + free payload have the welded
///    model's momentum (the free payload's `L` uses `R I_h Rᵀ`).
#[test]
fn the_released_payload_is_the_hand_frame_times_its_offset() {
    let robot = sat7(Base::Floating);
    let hand = robot.frame_id("hand").unwrap();
    let (c_h, _) = payload_in_hand();
    let s0 = posture(&robot, false);
    let tau = torques();

    let mut sim = Simulator::with_payload(&robot, 1e-3, &s0, hand, &payload(), Some(0.04)).unwrap();
    let traj = sim.run(40, NonZeroUsize::new(40).unwrap(), |_, _, out| out.copy_from_slice(tau.as_slice())).unwrap();
    let last = traj.samples().last().unwrap();
    assert!((last.time - 0.04).abs() < 1e-12 && !last.attached);
    let free = last.payload.unwrap();
    let state = traj.state(traj.len() - 1);
    let x = hand_pose(&robot, &state);
    let v = hand_twist(&robot, &state);
    let com = x.trans + x.rot * c_h;
    assert!((free.position - x.trans).norm() <= 1e-12 * x.trans.norm(), "position {} vs hand {}", free.position, x.trans);
    assert!((rotation(&free.orientation).matrix() - x.rot).abs().max() <= 1e-12, "orientation vs hand rotation");
    assert!((free.com - com).norm() <= 1e-12 * com.norm(), "CoM {} vs p_h + R_h c_h = {com}", free.com);
    assert!((free.twist - v).norm() <= 1e-12 * v.norm(), "twist {} vs hand {v}", free.twist);
    // The world-read offset would put the CoM elsewhere.
    assert!((free.com - (x.trans + c_h)).norm() > 0.1);

    // Free flight: the CoM stays rigidly at the hand-frame offset of the payload frame.
    let flight = sim.run(200, NonZeroUsize::new(50).unwrap(), |_, _, out| out.copy_from_slice(tau.as_slice())).unwrap();
    for s in flight.samples() {
        let p = s.payload.unwrap();
        let expected = p.position + rotation(&p.orientation) * c_h;
        assert!((p.com - expected).norm() <= 1e-12 * expected.norm(), "t = {}: CoM {} vs {expected}", s.time, p.com);
    }
    let turned = small_angle(&(rotation(&flight.samples().last().unwrap().payload.unwrap().orientation) * rotation(&free.orientation).inverse()));
    assert!(turned > 1e-2, "the payload should turn in flight ({turned} rad)");

    // Released at t = 0: the free payload starts with the hand's motion, and robot + payload
    // carry the welded model's momentum.
    let mut sim0 = Simulator::with_payload(&robot, 1e-3, &s0, hand, &payload(), Some(0.0)).unwrap();
    assert!(!sim0.is_attached());
    let free0 = sim0.payload_state().unwrap();
    let x0 = hand_pose(&robot, &s0);
    assert!((free0.com - (x0.trans + x0.rot * c_h)).norm() <= 1e-12 * free0.com.norm());
    let (p, l) = sim0.momentum();
    let (p_ref, l_ref) = momentum_of(&welded(&robot), &s0);
    let (ep, el) = ((p - p_ref).norm() / p_ref.norm(), (l - l_ref).norm() / l_ref.norm());
    println!("release at 0: momentum vs welded model {ep:.2e} {el:.2e}");
    assert!(ep <= 1e-12 && el <= 1e-12, "P {p} vs {p_ref}, L {l} vs {l_ref}");
}

/// The angle of a small rotation, `|vee((R − Rᵀ)/2)| = sin θ`.
fn small_angle(r: &Rotation3<f64>) -> f64 {
    let m = r.matrix();
    Vector3::new(m[(2, 1)] - m[(1, 2)], m[(0, 2)] - m[(2, 0)], m[(1, 0)] - m[(0, 1)]).norm() * 0.5
}
