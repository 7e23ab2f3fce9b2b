//! Issue 13 item 1: every quantity is invariant to a rigid translation and rotation of the whole
//! system, at the distances of real orbits. The sat7 base is placed at 0, 1 km, 7,000 km (LEO
//! radius) and 42,164 km (GEO) in random directions with random rotations, and each result is
//! compared with the one at the identity base pose (the reference):
//!
//! - base-frame and joint-space outputs (RNEA, CRBA, ABA, `H*`, `H_b⁻¹H_bm`) directly;
//! - world-axes outputs (Jacobians, `J̇ν`, `J*`, `A_g`, `I_g`, `M_c`, `R_h`, `K`, `K⁻¹`, `Λ*`,
//!   `Q*`) after rotating back with the base rotation `R`;
//! - absolute positions (frame placements, body poses, CoM, hand point) relative to the base
//!   position, rotated back.
//!
//! Tolerance 1e-12 relative to the size of the quantity; an absolute position additionally
//! carries the rounding of its own representation, a few ulp of `|p_b|` (0.9 nm at LEO, 7 nm
//! at GEO): no API reporting a world position in `f64` can do better.
//!
//! The simulator: 10 s of sat7 under joint torques from a base at 7,000 km (and at GEO) against
//! the same run from the origin, state relative to the base, within 1e-9.

use nalgebra::{DMatrix, Matrix3, Matrix6, Quaternion, UnitQuaternion, Vector3, Vector6};
use spacearm_dynamics::*;
use spacearm_model::{FrameId, Model};
use spacearm_testutil::{Rng, sat7_with_hand};

const RADII: [f64; 4] = [0.0, 1e3, 7.0e6, 4.2164e7];
const RTOL: f64 = 1e-12;

/// A random unit direction times `r`, and a random rotation (quaternion `[x, y, z, w]` with a
/// random sign).
fn random_pose(rng: &mut Rng, r: f64) -> (Vector3<f64>, [f64; 4]) {
    let p = rng.unit_vector3() * r;
    let q = UnitQuaternion::from_scaled_axis(rng.unit_vector3() * rng.range(0.1, 3.1));
    let s = if rng.chance(0.5) { 1.0 } else { -1.0 };
    (p, [s * q.i, s * q.j, s * q.k, s * q.w])
}

fn rot_of(q: &[f64; 4]) -> Matrix3<f64> {
    *UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2])).to_rotation_matrix().matrix()
}

fn block2(r: &Matrix3<f64>) -> Matrix6<f64> {
    let mut x = Matrix6::zeros();
    x.fixed_view_mut::<3, 3>(0, 0).copy_from(r);
    x.fixed_view_mut::<3, 3>(3, 3).copy_from(r);
    x
}

/// `|a − b| ≤ rtol · max(|b|, floor) + atol` entrywise in the max norm of `b`.
#[track_caller]
fn close(what: &str, r: f64, a: &DMatrix<f64>, b: &DMatrix<f64>, rtol: f64, atol: f64) {
    assert_eq!(a.shape(), b.shape(), "{what}: shapes");
    let scale = b.amax().max(1e-300);
    let err = (a - b).amax();
    assert!(err <= rtol * scale + atol, "{what} at |p_b| = {r:e} m: error {err:e} (scale {scale:e}, tol {:e})", rtol * scale + atol);
}

fn dm<R: nalgebra::Dim, C: nalgebra::Dim, S: nalgebra::RawStorage<f64, R, C>>(m: &nalgebra::Matrix<f64, R, C, S>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// The representation limit of an absolute position of size `r` reported in `f64`.
fn position_atol(r: f64) -> f64 {
    4.0 * f64::EPSILON * r
}

/// Everything the crate computes at one posture, base pose from `data`, world outputs rotated
/// back by `rt = Rᵀ` and positions taken relative to `p_b` (see module docs).
struct Snapshot {
    rnea: DMatrix<f64>,
    nle: DMatrix<f64>,
    crba: DMatrix<f64>,
    aba: DMatrix<f64>,
    jacobian: DMatrix<f64>,
    jdot_qdot: DMatrix<f64>,
    placement_rot: DMatrix<f64>,
    positions: DMatrix<f64>,
    centroidal: Vec<(&'static str, DMatrix<f64>)>,
    free_flying: Vec<(&'static str, DMatrix<f64>)>,
    com_positions: DMatrix<f64>,
}

fn snapshot(model: &Model, data: &mut Data, hand: FrameId, q: &[f64], v: &[f64], a: &[f64], tau: &[f64]) -> Snapshot {
    let pose = data.base_pose();
    let (rt, pb) = (pose.rot.transpose(), pose.trans);
    let rt6 = block2(&rt);
    let rel = |p: &Vector3<f64>| rt * (p - pb);
    let rnea = dm(rnea(model, data, q, v, a).unwrap());
    let nle = dm(nonlinear_effects(model, data, q, v).unwrap());
    let crba = dm(crba(model, data, q).unwrap());
    let aba = dm(aba(model, data, q, v, tau).unwrap());
    let jacobian = dm(&(rt6 * frame_jacobian(model, data, q, hand).unwrap()));
    let jdot_qdot = dm(&(rt6 * frame_jdot_qdot(model, data, q, v, hand).unwrap()));
    let x = frame_placement(model, data, q, hand).unwrap();
    let placement_rot = dm(&(rt * x.rot));
    // Hand, every body, and the CoM: relative to the base, base axes (one column each).
    let mut cols = vec![rel(&x.trans)];
    for i in 0..model.nq() {
        cols.push(rel(&data.body_pose(i).unwrap().trans));
    }
    cols.push(rel(&center_of_mass(model, data, q).unwrap()));
    let positions = DMatrix::from_fn(3, cols.len(), |r, c| cols[c][r]);

    let c = centroidal(model, data, q).unwrap().clone();
    let centroidal = vec![
        ("total mass", DMatrix::from_element(1, 1, c.total_mass)),
        ("I_g", dm(&(rt * c.inertia * rt.transpose()))),
        ("M_c", dm(&(rt6 * c.m_c * rt6.transpose()))),
        ("A_g", dm(&(rt6 * &c.a_g))),
    ];
    let ff = free_flying(model, data, q, hand).unwrap().clone();
    let payload = Payload::new(30.0, Vector3::new(0.05, -0.1, 0.2), Matrix3::from_diagonal(&Vector3::new(0.4, 0.6, 0.5))).unwrap();
    let mut q_star = DMatrix::zeros(model.nq(), 6);
    q_star_of_into(&ff, &payload, &mut q_star).unwrap();
    let point = Payload::new(30.0, Vector3::new(0.05, -0.1, 0.2), Matrix3::zeros()).unwrap();
    let mut q_star_point = DMatrix::zeros(model.nq(), 6);
    q_star_of_into(&ff, &point, &mut q_star_point).unwrap();
    let ws = effective_payload_of(&ff, &payload).unwrap();
    let terms = free_flying_terms(model, data, q, hand).unwrap().clone();
    let jh = jstar_hstar(model, data, q, hand).unwrap().clone();
    let free_flying = vec![
        ("J*", dm(&(rt6 * &ff.j_star))),
        ("H*", ff.h_star.clone()),
        ("H_b⁻¹H_bm", dm(ff.hb_inv_hbm())),
        ("hand rotation", dm(&(rt * ff.hand_rotation))),
        ("R_h", dm(&(rt6 * ff.r_h * rt6.transpose()))),
        ("K", dm(&(rt6 * ff.k * rt6.transpose()))),
        ("K⁻¹", dm(&(rt6 * ff.k_inverse().unwrap() * rt6.transpose()))),
        ("M_c (free_flying)", dm(&(rt6 * ff.m_c * rt6.transpose()))),
        ("Λ*", dm(&(rt6 * ff.lambda_star().unwrap() * rt6.transpose()))),
        // τ = Q* F with F in world axes: Q*(R) diag(R, R) is the reference's.
        ("Q* (rigid payload)", dm(&(&q_star * rt6.transpose()))),
        ("Q* (point mass)", dm(&(&q_star_point * rt6.transpose()))),
        ("W·S", dm(&(rt6 * ws * rt6.transpose()))),
        ("J* (free_flying_terms)", dm(&(rt6 * &terms.j_star))),
        ("K (free_flying_terms)", dm(&(rt6 * terms.k * rt6.transpose()))),
        ("J* (jstar_hstar)", dm(&(rt6 * &jh.j_star))),
        ("H* (jstar_hstar)", jh.h_star.clone()),
    ];
    let com_positions = DMatrix::from_fn(3, 4, |r, k| [rel(&c.com), rel(&ff.com), rel(&ff.hand_point), rel(&terms.hand_point)][k][r]);
    Snapshot { rnea, nle, crba, aba, jacobian, jdot_qdot, placement_rot, positions, centroidal, free_flying, com_positions }
}

fn set_pose(data: &mut Data, p: &Vector3<f64>, quat: &[f64; 4]) {
    data.set_base_pose([p.x, p.y, p.z], *quat).unwrap();
}

/// Entries of [`Snapshot::free_flying`] that invert `Λ*⁻¹ = J* H*⁻¹ J*ᵀ` (mixed linear and
/// angular units, condition number ~1e4 for sat7): a rotation changes their inputs by rounding,
/// which they amplify by the condition number, so across rotations they are compared at
/// `100 κ ε`. Across translations (same rotation) everything is held to [`RTOL`].
const ILL_CONDITIONED: [&str; 3] = ["Λ*", "Q* (rigid payload)", "Q* (point mass)"];

fn compare(what: &str, r: f64, s: &Snapshot, reference: &Snapshot, ill_rtol: f64) {
    let what = |name: &str| format!("{what}: {name}");
    close(&what("rnea"), r, &s.rnea, &reference.rnea, RTOL, 0.0);
    close(&what("nonlinear_effects"), r, &s.nle, &reference.nle, RTOL, 0.0);
    close(&what("crba"), r, &s.crba, &reference.crba, RTOL, 0.0);
    close(&what("aba"), r, &s.aba, &reference.aba, RTOL, 0.0);
    close(&what("frame_jacobian"), r, &s.jacobian, &reference.jacobian, RTOL, 0.0);
    close(&what("frame_jdot_qdot"), r, &s.jdot_qdot, &reference.jdot_qdot, RTOL, 0.0);
    close(&what("frame_placement rotation"), r, &s.placement_rot, &reference.placement_rot, RTOL, 0.0);
    close(&what("positions (hand, bodies, CoM)"), r, &s.positions, &reference.positions, RTOL, position_atol(r));
    close(&what("centroidal/free-flying CoM and hand point"), r, &s.com_positions, &reference.com_positions, RTOL, position_atol(r));
    for ((name, x), (_, y)) in s.centroidal.iter().zip(&reference.centroidal).chain(s.free_flying.iter().zip(&reference.free_flying)) {
        let rtol = if ILL_CONDITIONED.contains(name) { ill_rtol } else { RTOL };
        close(&what(name), r, x, y, rtol, 0.0);
    }
}

#[test]
fn dynamics_are_invariant_to_translation_and_rotation_at_orbit_distances() {
    let (model, hand) = sat7_with_hand(spacearm_model::Base::Floating);
    let mut data = model.data();
    let mut rng = Rng(13);
    for trial in 0..4 {
        let q = rng.vec(model.nq(), -1.5, 1.5);
        let v = rng.vec(model.nv(), -0.5, 0.5);
        let a = rng.vec(model.nv(), -1.0, 1.0);
        let tau = rng.vec(model.nv(), -20.0, 20.0);
        set_pose(&mut data, &Vector3::zeros(), &[0.0, 0.0, 0.0, 1.0]);
        let reference = snapshot(&model, &mut data, hand, &q, &v, &a, &tau);
        let kappa = {
            let l = &reference.free_flying.iter().find(|(n, _)| *n == "Λ*").unwrap().1;
            let sv = l.clone().singular_values();
            sv.max() / sv.min()
        };
        let ill_rtol = RTOL.max(100.0 * kappa * f64::EPSILON);
        for r in RADII {
            let (p, quat) = random_pose(&mut rng, r);
            // Rotation only, at the origin.
            set_pose(&mut data, &Vector3::zeros(), &quat);
            assert!((data.base_pose().rot - rot_of(&quat)).amax() < 1e-15);
            let rotated = snapshot(&model, &mut data, hand, &q, &v, &a, &tau);
            // The same rotation, translated by r.
            set_pose(&mut data, &p, &quat);
            let moved = snapshot(&model, &mut data, hand, &q, &v, &a, &tau);
            compare(&format!("trial {trial}, translated"), r, &moved, &rotated, RTOL);
            compare(&format!("trial {trial}, translated and rotated (κ(Λ*) = {kappa:.1e})"), r, &moved, &reference, ill_rtol);
        }
    }
}

/// Absolute outputs keep their documented meaning: the world position is the base position plus
/// the base-relative one (checked at the origin, where both are the same numbers).
#[test]
fn world_positions_are_absolute() {
    let (model, hand) = sat7_with_hand(spacearm_model::Base::Floating);
    let mut data = model.data();
    let q = vec![0.3, -0.5, 0.8, 1.1, -0.4, 0.6, 0.2];
    let x0 = frame_placement(&model, &mut data, &q, hand).unwrap();
    let c0 = center_of_mass(&model, &mut data, &q).unwrap();
    let b0 = data.body_pose(3).unwrap().trans;
    let p = Vector3::new(7.0e6, -3.0, 12.5);
    set_pose(&mut data, &p, &[0.0, 0.0, 0.0, 1.0]);
    let x = frame_placement(&model, &mut data, &q, hand).unwrap();
    let c = center_of_mass(&model, &mut data, &q).unwrap();
    assert_eq!(x.trans, p + x0.trans);
    assert_eq!(c, p + c0);
    assert_eq!(data.body_pose(3).unwrap().trans, p + b0);
    let ff = free_flying(&model, &mut data, &q, hand).unwrap();
    assert_eq!(ff.hand_point, x.trans);
    assert!((ff.com - c).amax() <= position_atol(7e6), "free_flying CoM {} vs center_of_mass {}", ff.com, c);
}

// ---------------------------------------------------------------------------------------------
// The simulator.

fn torques(t: f64, s: &State, tau: &mut [f64]) {
    for (j, x) in tau.iter_mut().enumerate() {
        let j = j as f64;
        *x = 8.0 * (0.9 * t + 0.7 * j).sin() + 3.0 * (2.3 * t - 0.4 * j).cos() - 2.0 * s.qd[j as usize];
    }
}

fn run(model: &Model, p: Vector3<f64>, quat: [f64; 4], twist: Vector6<f64>) -> Trajectory {
    let mut initial = State::new(model);
    initial.base_position = p;
    initial.base_orientation = quat;
    initial.base_twist = twist;
    initial.q = nalgebra::DVector::from_vec(vec![0.3, -0.5, 0.8, 1.1, -0.4, 0.6, 0.2]);
    initial.qd = nalgebra::DVector::from_vec(vec![0.1, -0.2, 0.05, 0.0, 0.3, -0.1, 0.2]);
    let mut sim = Simulator::new(model, 1e-3, &initial).unwrap();
    sim.run(10_000, core::num::NonZeroUsize::new(100).unwrap(), torques).unwrap()
}

#[test]
fn a_simulation_in_orbit_coordinates_matches_the_one_at_the_origin() {
    let (model, _) = sat7_with_hand(spacearm_model::Base::Floating);
    let twist = Vector6::new(0.02, -0.01, 0.03, 0.01, 0.02, -0.015);
    let reference = run(&model, Vector3::zeros(), [0.0, 0.0, 0.0, 1.0], twist);
    let mut rng = Rng(7);
    for r in [7.0e6, 4.2164e7] {
        let (p0, quat) = random_pose(&mut rng, r);
        let rot = rot_of(&quat);
        let rt = rot.transpose();
        let traj = run(&model, p0, quat, twist);
        assert_eq!(traj.len(), reference.len());
        for (k, (s, s0)) in traj.samples().iter().zip(reference.samples()).enumerate() {
            let at = format!("sample {k} (t = {} s), |p_b| = {r:e} m", s.time);
            let tol = 1e-9;
            let d = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
            assert!(d(traj.q(k), reference.q(k)) <= tol, "{at}: q");
            assert!(d(traj.qd(k), reference.qd(k)) <= tol, "{at}: qd");
            assert!((s.base_twist - s0.base_twist).amax() <= tol, "{at}: base twist");
            // Orientation: R_b(t) = R R_b,ref(t).
            let rb = rt * rot_of(&s.base_orientation);
            assert!((rb - rot_of(&s0.base_orientation)).amax() <= tol, "{at}: base orientation");
            // Position relative to the start, base axes of the start (the reference starts at 0).
            let rel = rt * (s.base_position - p0);
            let err = (rel - s0.base_position).amax();
            assert!(err <= tol + position_atol(r), "{at}: base position error {err:e}");
            // Momentum: P rotates; L about the world origin is the reference's about p0 + p0 × P.
            let p = rt * s.linear_momentum;
            assert!((p - s0.linear_momentum).amax() <= tol * s0.linear_momentum.amax().max(1.0), "{at}: P");
            let l = rt * (s.angular_momentum - p0.cross(&s.linear_momentum));
            let l_tol = tol * s0.angular_momentum.amax().max(1.0) + 4.0 * f64::EPSILON * r * s.linear_momentum.amax();
            assert!((l - s0.angular_momentum).amax() <= l_tol, "{at}: L, error {:e}", (l - s0.angular_momentum).amax());
        }
        // The base moved: the comparison covers a real displacement.
        let last = traj.samples().last().unwrap();
        assert!((last.base_position - p0).norm() > 0.1);
    }
}

/// The quaternion given at t = 0 is the one reported at t = 0 (sign included).
#[test]
fn the_first_sample_reports_the_quaternion_as_given() {
    let (model, _) = sat7_with_hand(spacearm_model::Base::Floating);
    let q = UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -1.0, 2.0));
    let neg = [-q.i, -q.j, -q.k, -q.w];
    assert!(neg[3] < 0.0);
    let mut initial = State::new(&model);
    initial.base_orientation = neg;
    let mut sim = Simulator::new(&model, 1e-3, &initial).unwrap();
    let traj = sim.run(3, core::num::NonZeroUsize::new(1).unwrap(), |_, _, _| {}).unwrap();
    assert_eq!(traj.samples()[0].base_orientation, neg);
    let mut data = model.data();
    data.set_base_pose([0.0; 3], neg).unwrap();
    assert_eq!(data.base_quaternion(), neg);
}
