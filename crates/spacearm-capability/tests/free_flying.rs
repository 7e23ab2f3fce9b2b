//! The free-flying IME / DME / MFE (docs/theory.md §4.5) against independent computations: the robot with
//! the payload welded on (its own `J*`, `H*`), the dynamics layer's `Q*`, and limits in `W`.

mod common;

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use spacearm_capability::free_flying::{dme_at, effective_payload_on_axes, ime_at, mfe_at};
use spacearm_capability::{CapabilityError, ImeVariant, Task, TaskAxes, TorqueLimits};
use spacearm_dynamics::{ModelData, Payload, effective_payload, free_flying, q_star};
use spacearm_model::{Base, FrameId, Inertia, InertialSpec, JointLimits, JointSpec, LinkSpec, Model, ModelDescription, Placement};
use spacearm_testutil::Rng;

/// A satellite (500 kg, 1.5 m cube) with an n-joint arm of 1 m, 8 kg bars, generic axes, frame
/// `hand` at the tip; `payload` optionally welded 0.3 m beyond the hand.
fn satellite(n: usize, payload: Option<&Payload>) -> Model {
    let axes = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let mut d = ModelDescription::new("sat").link(LinkSpec::new("bus").with_inertia(Inertia::cuboid(500.0, Vector3::new(1.5, 1.5, 1.5), Vector3::zeros())));
    let mut parent = "bus".to_string();
    for (i, &axis) in axes.iter().enumerate().take(n) {
        let link = format!("l{i}");
        let origin = if i == 0 { Placement::new([0.75, 0.0, 0.0], [0.0, std::f64::consts::FRAC_PI_2, 0.0]) } else { Placement::translation([0.0, 0.0, 1.0]) };
        d = d
            .link(LinkSpec::new(&link).with_inertia(Inertia::cuboid(8.0, Vector3::new(0.1, 0.12, 1.0), Vector3::new(0.0, 0.0, 0.5))))
            .joint(JointSpec::revolute(&format!("j{i}"), &parent, &link, axis).origin(origin).limits(JointLimits::new(-3.0, 3.0, 1.0, 40.0 + 10.0 * i as f64)));
        parent = link;
    }
    d = d.link(LinkSpec::new("hand")).joint(JointSpec::fixed("hand_joint", &parent, "hand").origin(Placement::translation([0.0, 0.0, 1.0])));
    if let Some(p) = payload {
        // The payload is described in the hand frame: weld it there as it is.
        d = d
            .link(LinkSpec::new("payload").with_inertial(InertialSpec::new(p.mass(), p.com(), p.inertia())))
            .joint(JointSpec::fixed("grip", "hand", "payload"));
    }
    d.build(Base::Floating).unwrap()
}

fn random_payload(rng: &mut Rng, mass: f64) -> (Vector3<f64>, Matrix3<f64>) {
    let com = Vector3::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), rng.range(0.1, 0.5));
    // A box of random size, turned by a random rotation: physically valid principal moments.
    let (x, y, z) = (rng.range(0.2, 1.0), rng.range(0.2, 1.0), rng.range(0.2, 1.0));
    let diag = Matrix3::from_diagonal(&Vector3::new(y * y + z * z, x * x + z * z, x * x + y * y)) * (mass / 12.0);
    let axis = nalgebra::Unit::new_normalize(Vector3::new(rng.normal(), rng.normal(), rng.normal()));
    let r = nalgebra::Rotation3::from_axis_angle(&axis, rng.range(0.0, 3.0));
    (com, r.matrix() * diag * r.matrix().transpose())
}

fn unit(rng: &mut Rng, m: usize) -> DVector<f64> {
    let d = DVector::from_fn(m, |_, _| rng.normal());
    d.normalize()
}

#[test]
fn six_joint_ime_boundary_matches_the_welded_robot() {
    // With N = M = 6 the torque for a payload wrench is unique: τ = H*_w J*_w⁻¹ W⁻¹ F, where
    // J*_w, H*_w belong to the robot with the payload welded on (no external wrench). The IME
    // along d̂ is then 1/‖L⁻¹ τ(d̂)‖ — computed without W·S, K, S or Q*.
    let mut rng = Rng::new(7);
    for trial in 0..6 {
        let q: Vec<f64> = (0..6).map(|_| rng.range(-1.2, 1.2)).collect();
        let bare = satellite(6, None);
        let mut data = bare.data();
        let hand = bare.frame_id("hand").unwrap();
        let r_hand = spacearm_dynamics::frame_placement(&bare, &mut data, &q, hand).unwrap().rot;
        let mass = [5.0, 50.0, 500.0][trial % 3];
        let (com, inertia) = random_payload(&mut rng, mass);
        let in_hand = Payload::new(mass, com, inertia).unwrap();
        let task = Task::new(hand);
        let e = ime_at(&bare, &mut data, &q, &task, &in_hand, ImeVariant::Paper).unwrap();

        let welded = satellite(6, Some(&in_hand));
        let mut wdata = welded.data();
        let ff = free_flying(&welded, &mut wdata, &q, welded.frame_id("hand").unwrap()).unwrap();
        let j = DMatrix::from_column_slice(6, 6, ff.j_star.as_slice());
        let map = &ff.h_star * j.try_inverse().unwrap() * in_hand.spatial_inertia_world(&r_hand).try_inverse().unwrap();
        let limits = DVector::from_vec(bare.effort_limits());
        for _ in 0..20 {
            let d = unit(&mut rng, 6);
            let tau = &map * &d;
            let expected = 1.0 / tau.component_div(&limits).norm();
            let got = e.length_along(&d).unwrap();
            assert!((got - expected).abs() <= 1e-8 * expected, "trial {trial}: {got} vs {expected}");
        }
    }
}

#[test]
fn seven_joint_ime_is_the_torque_map_q_star() {
    // Redundant arm: the paper's IME is {F : ‖L⁻¹ Q* F‖ ≤ 1} with the dynamics layer's Q*.
    let mut rng = Rng::new(11);
    let model = satellite(7, None);
    let mut data = model.data();
    let hand = model.frame_id("hand").unwrap();
    for _ in 0..5 {
        let q: Vec<f64> = (0..7).map(|_| rng.range(-1.5, 1.5)).collect();
        let (com, inertia) = random_payload(&mut rng, 80.0);
        let payload = Payload::new(80.0, com, inertia).unwrap();
        let limits = vec![30.0, 60.0, 45.0, 20.0, 80.0, 10.0, 25.0];
        let task = Task::new(hand).torque_limits(TorqueLimits::Given(limits.clone()));
        let e = ime_at(&model, &mut data, &q, &task, &payload, ImeVariant::Paper).unwrap();
        let ff = free_flying(&model, &mut data, &q, hand).unwrap();
        let qs = q_star(ff, &payload.spatial_inertia_world(&ff.hand_rotation)).unwrap();
        let l = DVector::from_vec(limits);
        for _ in 0..20 {
            let d = unit(&mut rng, 6);
            let expected = 1.0 / (&qs * &d).component_div(&l).norm();
            let got = e.length_along(&d).unwrap();
            assert!((got - expected).abs() <= 1e-9 * expected, "{got} vs {expected}");
        }
        // The torque-optimal variant never needs more torque (a superset).
        let t = ime_at(&model, &mut data, &q, &task, &payload, ImeVariant::TorqueOptimal).unwrap();
        for _ in 0..10 {
            let d = unit(&mut rng, 6);
            assert!(t.length_along(&d).unwrap() >= e.length_along(&d).unwrap() * (1.0 - 1e-12));
        }
    }
}

#[test]
fn schur_payload_on_axes() {
    let mut rng = Rng::new(3);
    let model = satellite(7, None);
    let mut data = model.data();
    let hand = model.frame_id("hand").unwrap();
    let q: Vec<f64> = (0..7).map(|_| rng.range(-1.0, 1.0)).collect();
    let ff = free_flying(&model, &mut data, &q, hand).unwrap();
    let (com, inertia) = random_payload(&mut rng, 40.0);
    let ws = effective_payload(ff, &Payload::new(40.0, com, inertia).unwrap().spatial_inertia()).unwrap();
    // Invertible W·S: the Schur complement is ((W·S)⁻¹)_tt⁻¹.
    let inv = ws.try_inverse().unwrap();
    for names in [&["vx", "vy", "vz"][..], &["vx", "wz"], &["wy"], &["vx", "vy", "vz", "wx", "wy", "wz"]] {
        let axes = TaskAxes::from_names(names).unwrap();
        let t = axes.indices();
        let got = effective_payload_on_axes(&ws, &axes).unwrap();
        let expected = DMatrix::from_fn(t.len(), t.len(), |i, j| inv[(t[i], t[j])]).try_inverse().unwrap();
        assert!((&got - &expected).norm() <= 1e-9 * expected.norm(), "{names:?}");
    }
    // A point mass at the hand on a force task: W·S has no rotational block, the result is the
    // translational block itself, and a moment axis has no inertia (an error, not NaN).
    let ws_point = effective_payload(ff, &Payload::point_mass(40.0).unwrap().spatial_inertia()).unwrap();
    let force = TaskAxes::from_names(&["vx", "vy", "vz"]).unwrap();
    let got = effective_payload_on_axes(&ws_point, &force).unwrap();
    assert!((got - ws_point.fixed_view::<3, 3>(0, 0)).norm() <= 1e-12 * ws_point.norm());
    let task = Task::new(hand).axes(TaskAxes::from_names(&["vx", "wz"]).unwrap());
    let err = ime_at(&model, &mut data, &q, &task, &Payload::point_mass(40.0).unwrap(), ImeVariant::Paper).unwrap_err();
    assert_eq!(err, CapabilityError::PayloadNotInvertibleOnAxes { axes: Some(TaskAxes::from_names(&["vx", "wz"]).unwrap()) });
    assert!(err.to_string().starts_with("payload: its inertia on the task axes [vx, wz] is not positive definite"), "{err}");
    let task = Task::new(hand).axes(force);
    let e = ime_at(&model, &mut data, &q, &task, &Payload::point_mass(40.0).unwrap(), ImeVariant::Paper).unwrap();
    assert!(e.semi_axes().iter().all(|s| s.is_finite() && *s > 0.0));
}

#[test]
fn limits_in_the_payload_mass() {
    // Tiny payload: F = m V̇, so IME ≈ m · DME. Huge payload: the IME tends to mfe_at (M_p = K),
    // which is smaller than the fixed-base MFE {‖L⁻¹ J*ᵀ F‖ ≤ 1} along every direction.
    let mut rng = Rng::new(5);
    let model = satellite(7, None);
    let mut data = model.data();
    let hand = model.frame_id("hand").unwrap();
    let q: Vec<f64> = (0..7).map(|_| rng.range(-1.0, 1.0)).collect();
    let task = Task::new(hand);
    let dme = dme_at(&model, &mut data, &q, &task, ImeVariant::Paper).unwrap();
    let mfe = mfe_at(&model, &mut data, &q, &task, ImeVariant::Paper).unwrap();
    let (com, inertia) = random_payload(&mut rng, 1.0);
    let small = Payload::new(1e-6, com, inertia * 1e-6).unwrap();
    let big = Payload::new(1e12, com, inertia * 1e12).unwrap();
    let ime_small = ime_at(&model, &mut data, &q, &task, &small, ImeVariant::Paper).unwrap();
    let ime_big = ime_at(&model, &mut data, &q, &task, &big, ImeVariant::Paper).unwrap();
    let ff = free_flying(&model, &mut data, &q, hand).unwrap();
    let jt = DMatrix::from_column_slice(6, 7, ff.j_star.as_slice()).transpose();
    let l = DVector::from_vec(model.effort_limits());
    for _ in 0..20 {
        let d = unit(&mut rng, 6);
        // Along d the force in the IME is m a, with a·W for a rigid body: compare with W d̂.
        let f = small.spatial_inertia_world(&ff.hand_rotation) * nalgebra::Vector6::from_column_slice(d.as_slice());
        let dir = DVector::from_column_slice(f.as_slice());
        let a_len = dme.length_along(&d).unwrap();
        let f_len = ime_small.length_along(&dir).unwrap();
        assert!((f_len - a_len * f.norm()).abs() <= 1e-5 * f_len, "{f_len} vs {}", a_len * f.norm());
        let m = mfe.length_along(&d).unwrap();
        assert!((ime_big.length_along(&d).unwrap() - m).abs() <= 1e-6 * m, "{} vs {m}", ime_big.length_along(&d).unwrap());
        let fixed = 1.0 / (&jt * &d).component_div(&l).norm();
        assert!(m < fixed, "orbit MFE {m} must be below the fixed-base formula {fixed}");
    }
}

#[test]
fn section_through_six_axes_is_the_zero_moment_force_set() {
    let mut rng = Rng::new(9);
    let model = satellite(7, None);
    let mut data = model.data();
    let hand = model.frame_id("hand").unwrap();
    let q: Vec<f64> = (0..7).map(|_| rng.range(-1.0, 1.0)).collect();
    let (com, inertia) = random_payload(&mut rng, 100.0);
    let payload = Payload::new(100.0, com, inertia).unwrap();
    let e = ime_at(&model, &mut data, &q, &Task::new(hand), &payload, ImeVariant::Paper).unwrap();
    let s = e.section(&[0, 1, 2]).unwrap();
    for _ in 0..20 {
        let d3 = unit(&mut rng, 3);
        let d6 = DVector::from_vec(vec![d3[0], d3[1], d3[2], 0.0, 0.0, 0.0]);
        let a = s.length_along(&d3).unwrap();
        let b = e.length_along(&d6).unwrap();
        assert!((a - b).abs() <= 1e-9 * b);
    }
    assert!(e.section(&[0, 0]).is_err());
    assert!(e.section(&[6]).is_err());
    assert!(e.section(&[]).is_err());
}

#[test]
fn section_of_an_offset_ellipsoid_agrees_with_membership() {
    let mut rng = Rng::new(13);
    for _ in 0..20 {
        let a = DMatrix::from_fn(5, 4, |_, _| rng.normal());
        let c = DVector::from_fn(5, |_, _| 0.3 * rng.normal());
        let e = spacearm_capability::Ellipsoid::from_torque_map(&a, &c).unwrap();
        let s = e.section(&[3, 1]).unwrap();
        for _ in 0..50 {
            let x = DVector::from_fn(2, |_, _| 2.0 * rng.normal());
            let full = DVector::from_vec(vec![0.0, x[1], 0.0, x[0]]);
            let inside = (&a * &full + &c).norm() <= 1.0;
            let margin = ((&a * &full + &c).norm() - 1.0).abs();
            if margin > 1e-9 {
                assert_eq!(s.contains(&x).unwrap(), inside);
                assert_eq!(e.contains(&full).unwrap(), inside);
            }
        }
    }
}

#[test]
fn fixed_base_and_bad_input_are_typed_errors() {
    let fixed = satellite(7, None).description().clone().build(Base::Fixed).unwrap();
    let mut data = fixed.data();
    let task = Task::new(fixed.frame_id("hand").unwrap());
    let p = Payload::point_mass(10.0).unwrap();
    let err = ime_at(&fixed, &mut data, &[0.1; 7], &task, &p, ImeVariant::Paper).unwrap_err();
    assert!(matches!(err, CapabilityError::Dynamics(spacearm_dynamics::DynamicsError::FixedBase { .. })), "{err}");
    let model = satellite(7, None);
    let mut data = model.data();
    let task = Task::new(model.frame_id("hand").unwrap());
    assert!(ime_at(&model, &mut data, &[0.1; 6], &task, &p, ImeVariant::Paper).is_err());
    assert!(ime_at(&model, &mut data, &[f64::NAN; 7], &task, &p, ImeVariant::Paper).is_err());
    assert!(ime_at(&model, &mut data, &[0.1; 7], &Task::new(FrameId(999)), &p, ImeVariant::Paper).is_err());
    let zero = Task::new(model.frame_id("hand").unwrap()).torque_limits(TorqueLimits::Given(vec![1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0]));
    let err = ime_at(&model, &mut data, &[0.1; 7], &zero, &p, ImeVariant::Paper).unwrap_err();
    assert_eq!(err, CapabilityError::GivenTorqueLimit { index: 2, joint: "j2".into(), value: 0.0 });
    assert_eq!(err.to_string(), "torque_limits[2] (joint 'j2') is 0: each torque limit must be finite and > 0 (N·m, or N for a prismatic joint)");
    // A singular posture (arm straight along its roll axes) is reported, not returned as NaN.
    let straight = [0.0; 7];
    match ime_at(&model, &mut data, &straight, &task, &p, ImeVariant::Paper) {
        Ok(e) => assert!(e.semi_axes().iter().all(|s| !s.is_nan())),
        Err(err) => assert!(matches!(err, CapabilityError::SingularJacobian { .. } | CapabilityError::PayloadNotInvertibleOnAxes { .. }), "{err}"),
    }
}
