//! Events in the simulator (docs/theory.md §6): touch-down, lift-off, slip and stick of point
//! contacts, joint locks and the capture of a free target, against closed forms (free fall,
//! sliding with Coulomb friction, a block on a slope), docs/theory.md §6's impulse formulas computed here
//! from `M` and `J_h` independently of the simulator, and momentum conservation.

use core::num::NonZeroUsize;

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, UnitQuaternion, Vector3, Vector6};
use spacearm_dynamics::*;
use spacearm_model::{Base, FrameId, Inertia, JointSpec, LinkSpec, Model, ModelDescription, Placement};
use spacearm_testutil::{Rng, sat7};

const G: f64 = 9.81;

fn every(k: usize) -> NonZeroUsize {
    NonZeroUsize::new(k).unwrap()
}

/// A 2 kg box (0.4 × 0.3 × 0.2 m) with a frame `point` at `offset` from its CoM (the base origin),
/// floating, gravity `−9.81 ẑ` (or none).
fn block(offset: [f64; 3], gravity: bool) -> (Model, FrameId) {
    let mut m = ModelDescription::new("block")
        .link(LinkSpec::new("box").with_inertia(Inertia::cuboid(2.0, Vector3::new(0.4, 0.3, 0.2), Vector3::zeros())))
        .link(LinkSpec::new("point"))
        .joint(JointSpec::fixed("point_joint", "box", "point").origin(Placement::translation(offset)))
        .build(Base::Floating)
        .unwrap();
    if gravity {
        m.set_gravity(Vector3::new(0.0, 0.0, -G)).unwrap();
    }
    let f = m.frame_id("point").unwrap();
    (m, f)
}

fn at(model: &Model, p: [f64; 3], v: [f64; 3]) -> State {
    let mut s = State::new(model);
    s.base_position = Vector3::from(p);
    s.base_twist = Vector6::new(v[0], v[1], v[2], 0.0, 0.0, 0.0);
    s
}

fn no_torque(_: f64, _: &State, _: &mut [f64]) {}

#[test]
fn free_fall_touches_down_at_the_closed_form_time_and_stops() {
    let (model, point) = block([0.0, 0.0, 0.0], true);
    let h0 = 0.3;
    let dt = 1e-3;
    let sim = Simulator::new(&model, dt, &at(&model, [0.0, 0.0, h0], [0.0, 0.0, 0.0])).unwrap();
    let mut sim = sim.with_contacts(&[Contact::ground(point)]).unwrap();
    let traj = sim.run(400, every(1), no_torque).unwrap();
    let td: Vec<_> = traj.events().iter().filter(|e| matches!(e.kind, EventKind::TouchDown(0))).collect();
    assert_eq!(td.len(), 1, "{:?}", traj.events());
    let t_star = (2.0 * h0 / G).sqrt();
    eprintln!("touch-down located {:.2e} s from the closed form", td[0].time - t_star);
    assert!((td[0].time - t_star).abs() < 2e-9, "touch-down at {} s, closed form {t_star} s", td[0].time);
    // Plastic: the whole momentum m v is the impulse, ½ m v² is lost.
    let v = G * t_star;
    assert!((td[0].impulse[2] - 2.0 * v).abs() < 1e-8 * v, "impulse {:?}", td[0].impulse);
    assert!((td[0].energy_change + 0.5 * 2.0 * v * v).abs() < 1e-7, "energy change {}", td[0].energy_change);
    // Then at rest on the ground, carried by f_n = m g.
    let last = traj.len() - 1;
    let s = traj.samples()[last];
    assert!(s.base_position.z.abs() < 1e-9 && s.base_twist.norm() < 1e-9, "{:?} {:?}", s.base_position, s.base_twist);
    let c = traj.contacts(last)[0];
    assert_eq!(c.mode, ContactMode::Stick);
    assert!((c.force.z - 2.0 * G).abs() < 1e-9 && c.force.xy().norm() < 1e-9, "{:?}", c.force);
}

#[test]
fn sliding_block_decelerates_at_mu_g_and_sticks_at_the_closed_form_time() {
    // The contact at the CoM: friction turns nothing, the block slides as a point mass.
    let (model, point) = block([0.0, 0.0, 0.0], true);
    let (v0, mu, dt) = (2.0, 0.4, 1e-3);
    let sim = Simulator::new(&model, dt, &at(&model, [0.0, 0.0, 0.0], [v0, 0.0, 0.0])).unwrap();
    let mut sim = sim.with_contacts(&[Contact::ground(point).with_mu(mu)]).unwrap();
    let traj = sim.run(700, every(1), no_torque).unwrap();
    let kinds: Vec<_> = traj.events().iter().map(|e| e.kind).collect();
    assert_eq!(kinds, vec![EventKind::Slip(0), EventKind::Stick(0)], "{:?}", traj.events());
    assert_eq!(traj.events()[0].time, 0.0, "sliding from the start");
    let t_stop = v0 / (mu * G);
    eprintln!("stick located {:.2e} s from the closed form", traj.events()[1].time - t_stop);
    assert!((traj.events()[1].time - t_stop).abs() < 2e-9, "stops at {} s, closed form {t_stop} s", traj.events()[1].time);
    // While sliding: friction −μ m g along the slip, normal m g.
    let c = traj.contacts(100)[0];
    assert_eq!(c.mode, ContactMode::Slide);
    assert!((c.force - Vector3::new(-mu * 2.0 * G, 0.0, 2.0 * G)).norm() < 1e-9, "{:?}", c.force);
    let x_stop = v0 * v0 / (2.0 * mu * G);
    let s = traj.samples()[traj.len() - 1];
    assert!((s.base_position.x - x_stop).abs() < 1e-8, "stops at x = {}, closed form {x_stop}", s.base_position.x);
    assert!(s.base_twist.norm() < 1e-9);
}

#[test]
fn a_block_on_a_slope_sticks_inside_the_cone_and_slips_outside() {
    let alpha: f64 = 0.3; // tan α = 0.309
    let n = Vector3::new(-alpha.sin(), 0.0, alpha.cos());
    for (mu, sticks) in [(0.5, true), (0.2, false)] {
        let (model, point) = block([0.0, 0.0, 0.0], true);
        let sim = Simulator::new(&model, 1e-3, &at(&model, [0.0, 0.0, 0.0], [0.0; 3])).unwrap();
        let mut sim = sim.with_contacts(&[Contact::ground(point).with_plane(n, 0.0).with_mu(mu)]).unwrap();
        let traj = sim.run(100, every(10), no_torque).unwrap();
        let c = traj.contacts(traj.len() - 1)[0];
        let fn_ = c.force.dot(&n);
        assert!((fn_ - 2.0 * G * alpha.cos()).abs() < 1e-9, "μ = {mu}: f_n = {fn_}");
        let ft = (c.force - n * fn_).norm();
        if sticks {
            assert_eq!(c.mode, ContactMode::Stick);
            assert!((ft - 2.0 * G * alpha.sin()).abs() < 1e-9, "μ = {mu}: f_t = {ft}");
            assert!(traj.samples()[traj.len() - 1].base_twist.norm() < 1e-9);
        } else {
            assert_eq!(c.mode, ContactMode::Slide);
            assert!((ft - mu * fn_).abs() < 1e-9, "μ = {mu}: f_t = {ft}, μ f_n = {}", mu * fn_);
            assert_eq!(traj.events()[0].kind, EventKind::Slip(0));
            // Down the slope at g (sin α − μ cos α).
            let a = G * (alpha.sin() - mu * alpha.cos());
            let t = traj.samples()[traj.len() - 1].time;
            let v = traj.samples()[traj.len() - 1].base_twist.fixed_rows::<3>(0).norm();
            assert!((v - a * t).abs() < 1e-9, "v = {v}, closed form {}", a * t);
        }
    }
}

#[test]
fn a_pushed_block_lifts_off_when_its_normal_force_reaches_zero() {
    // Thrown upward from the ground: f_n = m (g + a) < 0 at once, so it leaves at the start,
    // then comes back down at 2 v / g and touches down.
    let (model, point) = block([0.0, 0.0, 0.0], true);
    let v = 1.0;
    let sim = Simulator::new(&model, 1e-3, &at(&model, [0.0, 0.0, 0.0], [0.0, 0.0, v])).unwrap();
    let mut sim = sim.with_contacts(&[Contact::ground(point)]).unwrap();
    let traj = sim.run(300, every(1), no_torque).unwrap();
    let kinds: Vec<_> = traj.events().iter().map(|e| e.kind).collect();
    assert_eq!(kinds, vec![EventKind::TouchDown(0)], "moving away from the plane at the start is not a contact: {:?}", traj.events());
    assert!((traj.events()[0].time - 2.0 * v / G).abs() < 2e-9);
}

/// `J_h`, `M` of the robot at a state (the test's own computation).
fn m_and_j(model: &Model, s: &State, frame: FrameId) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut d = model.data();
    s.set_base_pose_of(&mut d).unwrap();
    let m = crba(model, &mut d, s.q.as_slice()).unwrap().clone_owned();
    let j = frame_jacobian(model, &mut d, s.q.as_slice(), frame).unwrap();
    (m, DMatrix::from_column_slice(6, j.ncols(), j.as_slice()))
}

#[test]
fn a_lock_zeroes_its_joint_rate_with_the_closed_form_impulse_and_conserves_momentum() {
    let model = sat7(Base::Floating);
    let mut rng = Rng::new(41);
    for trial in 0..4 {
        let mut s = State::new(&model);
        s.q = DVector::from_vec(rng.vec(7, -1.0, 1.0));
        s.qd = DVector::from_vec(rng.vec(7, -0.3, 0.3));
        s.base_twist = Vector6::from_vec(rng.vec(6, -0.05, 0.05));
        let k = [1, 3, 5, 6][trial];
        let sim = Simulator::new(&model, 1e-3, &s).unwrap();
        let mut sim = sim.with_locks(&[JointLock { joint: k, lock: Trigger::At(0.0), unlock: Some(Trigger::At(0.2)) }]).unwrap();
        let traj = sim
            .run(300, every(1), |_, s: &State, tau: &mut [f64]| {
                for (j, t) in tau.iter_mut().enumerate() {
                    *t = -2.0 * s.qd[j];
                }
            })
            .unwrap();
        let lock = traj.events()[0];
        assert_eq!(lock.kind, EventKind::Lock(k));
        // p = −q̇ₖ / (M⁻¹)ₖₖ, energy −½ q̇ₖ² / (M⁻¹)ₖₖ.
        let (m, _) = m_and_j(&model, &s, FrameId(0));
        let minv = m.try_inverse().unwrap();
        let mkk = minv[(6 + k, 6 + k)];
        assert!((lock.impulse[0] + s.qd[k] / mkk).abs() < 1e-9 * (1.0 + lock.impulse[0].abs()), "impulse {} vs {}", lock.impulse[0], -s.qd[k] / mkk);
        assert!((lock.energy_change + 0.5 * s.qd[k] * s.qd[k] / mkk).abs() < 1e-9, "energy change {}", lock.energy_change);
        let (p0, l0) = (traj.samples()[0].linear_momentum, traj.samples()[0].angular_momentum);
        for i in 0..traj.len() {
            let smp = traj.samples()[i];
            // Relative to the momenta: the impulse's rounding grows with cond(M) (a 1000 kg base, 10 kg links).
            assert!(
                (smp.linear_momentum - p0).norm() < 1e-10 * p0.norm() && (smp.angular_momentum - l0).norm() < 1e-10 * l0.norm(),
                "sample {i}: momentum drifts: P {:?} → {:?}, L {:?} → {:?}",
                p0.as_slice(),
                smp.linear_momentum.as_slice(),
                l0.as_slice(),
                smp.angular_momentum.as_slice()
            );
            if (1..200).contains(&i) {
                assert!(traj.qd(i)[k].abs() < 1e-10, "sample {i}: locked rate {}", traj.qd(i)[k]);
                assert!((traj.q(i)[k] - s.q[k]).abs() < 1e-10, "sample {i}: locked joint moved to {}", traj.q(i)[k]);
            }
        }
        assert_eq!(traj.events()[1].kind, EventKind::Unlock(k));
    }
}

/// A 100 kg target, CoM offset and a full inertia, at `p` with twist `v` (world, frame origin).
fn target(p: Vector3<f64>, twist: Vector6<f64>, rot: UnitQuaternion<f64>) -> Target {
    let i = Matrix3::new(12.0, 0.5, -0.3, 0.5, 9.0, 0.2, -0.3, 0.2, 7.0);
    Target { body: Payload::new(100.0, Vector3::new(0.3, -0.1, 0.05), i).unwrap(), position: p, orientation: [rot.i, rot.j, rot.k, rot.w], twist }
}

fn hand_pose(model: &Model, s: &State, frame: FrameId) -> Se3 {
    let mut d = model.data();
    s.set_base_pose_of(&mut d).unwrap();
    frame_placement(model, &mut d, s.q.as_slice(), frame).unwrap()
}

#[test]
fn capture_impulse_matches_the_spec_formula_free_and_braked_and_momentum_is_conserved() {
    let model = sat7(Base::Floating);
    let hand = model.frame_id("hand").unwrap();
    let mut rng = Rng::new(7);
    for braked in [false, true] {
        for _ in 0..3 {
            let mut s = State::new(&model);
            s.q = DVector::from_vec(rng.vec(7, -1.0, 1.0));
            let pose = hand_pose(&model, &s, hand);
            let rot = UnitQuaternion::from_scaled_axis(rng.unit_vector3() * 0.7);
            let twist = Vector6::new(-0.05, 0.01, 0.02, 0.01, -0.02, 0.005);
            let tg = target(pose.trans, twist, rot);
            let mut cap = Capture::new(hand, tg, Grasp::At(0.0));
            cap.braked = braked;
            let sim = Simulator::new(&model, 1e-3, &s).unwrap();
            let mut sim = sim.with_capture(cap).unwrap();
            let (p0, l0) = sim.momentum();
            let traj = sim.run(100, every(1), no_torque).unwrap();
            let e = traj.events()[0];
            assert_eq!(e.kind, EventKind::Capture);
            // docs/theory.md §6.1 from M and J_h here: P = (Λ_h⁻¹ + W_t⁻¹)⁻¹ Δv, Δv = V_t (robot at rest).
            let (m, j) = m_and_j(&model, &s, hand);
            let payload_world = {
                let r = pose.rot;
                let rt = rot.to_rotation_matrix().into_inner();
                let c = tg.position + rt * tg.body.com() - pose.trans; // world, from the hand point
                let ic = rt * tg.body.inertia() * rt.transpose();
                let cx = c.cross_matrix();
                let mut w = Matrix6::zeros();
                w.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Matrix3::identity() * 100.0));
                w.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-cx * 100.0));
                w.fixed_view_mut::<3, 3>(3, 0).copy_from(&(cx * 100.0));
                w.fixed_view_mut::<3, 3>(3, 3).copy_from(&(ic - cx * cx * 100.0));
                let _ = r;
                w
            };
            let lam_inv: DMatrix<f64> = if braked {
                // One rigid body: the base columns and the composite inertia.
                let jb = j.columns(0, 6).into_owned();
                let mbb = m.view((0, 0), (6, 6)).into_owned();
                &jb * mbb.try_inverse().unwrap() * jb.transpose()
            } else {
                &j * m.clone().try_inverse().unwrap() * j.transpose()
            };
            let dv = DVector::from_column_slice(twist.as_slice()); // the target point at the hand origin
            let w_inv = DMatrix::from_column_slice(6, 6, payload_world.try_inverse().unwrap().as_slice());
            let k = (lam_inv + w_inv).try_inverse().unwrap();
            let p = &k * &dv;
            let lost = 0.5 * dv.dot(&p);
            for r in 0..6 {
                assert!((e.impulse[r] - p[r]).abs() < 1e-8 * (1.0 + p.amax()), "braked {braked}: impulse {:?} vs {:?}", e.impulse.as_slice(), p.as_slice());
            }
            assert!((e.energy_change + lost).abs() < 1e-9 * (1.0 + lost), "braked {braked}: energy change {} vs −{lost}", e.energy_change);
            for i in 0..traj.len() {
                let smp = traj.samples()[i];
                assert!((smp.linear_momentum - p0).norm() < 1e-9 * (1.0 + p0.norm()), "braked {braked}, sample {i}: P drifts");
                assert!((smp.angular_momentum - l0).norm() < 1e-8 * (1.0 + l0.norm()), "braked {braked}, sample {i}: L drifts");
                assert_eq!((smp.attached, smp.target.is_none()), (i > 0, i > 0), "sample {i}");
            }
        }
    }
}

#[test]
fn a_drifting_target_is_grasped_when_it_reaches_the_hand() {
    let model = sat7(Base::Floating);
    let hand = model.frame_id("hand").unwrap();
    let mut s = State::new(&model);
    s.q = DVector::from_vec(vec![0.1, 0.4, -0.2, 0.8, 0.1, 0.5, 0.0]);
    let pose = hand_pose(&model, &s, hand);
    let (gap, speed, reach) = (0.05, 0.05, 0.001);
    let start = pose.trans + Vector3::new(gap, 0.0, 0.0);
    let tg = target(start, Vector6::new(-speed, 0.0, 0.0, 0.0, 0.0, 0.0), UnitQuaternion::identity());
    let sim = Simulator::new(&model, 1e-3, &s).unwrap();
    let mut sim = sim.with_capture(Capture::new(hand, tg, Grasp::OnReach { distance: reach })).unwrap();
    let traj = sim.run(1500, every(10), no_torque).unwrap();
    let e = traj.events()[0];
    assert_eq!(e.kind, EventKind::Capture);
    let t_star = (gap - reach) / speed;
    eprintln!("grasp on reach located {:.2e} s from the closed form", e.time - t_star);
    assert!((e.time - t_star).abs() < 2e-9, "grasped at {} s, closed form {t_star} s", e.time);
    assert!(e.energy_change < 0.0);
    assert!(traj.samples()[0].target.is_some() && traj.samples()[traj.len() - 1].target.is_none());
}

#[test]
fn bad_events_are_refused_naming_the_event() {
    let (model, point) = block([0.0; 3], true);
    let s = at(&model, [0.0; 3], [0.0; 3]);
    let sim = || Simulator::new(&model, 1e-3, &s).unwrap();
    let msg = |r: Result<Simulator, DynamicsError>| r.err().map(|e| e.to_string()).unwrap_or_default();
    assert!(msg(sim().with_contacts(&[Contact::ground(point).with_mu(-0.1)])).contains("contact 0"));
    assert!(msg(sim().with_contacts(&[Contact::ground(point), Contact::ground(point).with_plane(Vector3::new(0.0, 0.0, 2.0), 0.0)])).contains("contact 1"));
    assert!(msg(sim().with_contacts(&[Contact::ground(FrameId(99))])).contains("frame id 99"));
    assert!(msg(sim().with_locks(&[JointLock { joint: 0, lock: Trigger::At(0.1), unlock: None }])).contains("joint index 0"));
    let model7 = sat7(Base::Floating);
    let s7 = State::new(&model7);
    let sim7 = Simulator::new(&model7, 1e-3, &s7).unwrap();
    assert!(msg(sim7.clone().with_locks(&[JointLock { joint: 2, lock: Trigger::LiftOff(0), unlock: None }])).contains("lift-off of contact 0"));
    assert!(msg(sim7.clone().with_locks(&[JointLock { joint: 2, lock: Trigger::At(f64::NAN), unlock: None }])).contains("time NaN"));
    let tg = target(Vector3::zeros(), Vector6::zeros(), UnitQuaternion::identity());
    let hand = model7.frame_id("hand").unwrap();
    assert!(msg(sim7.clone().with_capture(Capture::new(hand, tg, Grasp::OnReach { distance: 0.0 }))).contains("distance 0"));
    let mut bad = tg;
    bad.orientation = [0.0, 0.0, 0.0, 2.0];
    assert!(msg(sim7.clone().with_capture(Capture::new(hand, bad, Grasp::At(0.0)))).contains("norm 2"));
}

/// Counts this thread's allocations.
#[global_allocator]
static GLOBAL: spacearm_testutil::CountingAllocator = spacearm_testutil::CountingAllocator;

#[test]
fn stepping_with_a_sticking_contact_and_a_lock_does_not_allocate() {
    // A sat7 whose hand rests on a wall: the contact sticks (or slides) and joint 2 is locked.
    let model = sat7(Base::Floating);
    let hand = model.frame_id("hand").unwrap();
    let mut s = State::new(&model);
    s.q = DVector::from_vec(vec![0.1, 0.4, -0.2, 0.8, 0.1, 0.5, 0.0]);
    let p = hand_pose(&model, &s, hand).trans;
    let wall = Contact::ground(hand).with_plane(Vector3::new(-1.0, 0.0, 0.0), -p.x).with_mu(0.5);
    let sim = Simulator::new(&model, 1e-3, &s).unwrap().with_contacts(&[wall]).unwrap();
    let mut sim = sim.with_locks(&[JointLock { joint: 2, lock: Trigger::At(0.0), unlock: None }]).unwrap();
    let mut f = |_: f64, _: &State, tau: &mut [f64]| tau[0] = 1.0;
    sim.step(&mut f).unwrap(); // the lock's impulse and the first settling allocate
    let n = spacearm_testutil::count(|| {
        for _ in 0..50 {
            sim.step(&mut f).unwrap();
        }
    });
    assert!(sim.is_locked(2));
    assert_ne!(sim.contact_modes().next(), Some(ContactMode::Off), "the hand pushes on the wall");
    assert_eq!(n, 0, "{n} allocations in 50 steps");
}

#[test]
fn constrained_steps_converge_at_fourth_order() {
    // sat7 with joint 3 locked: the KKT dynamics at every RK4 stage; halving dt divides the
    // error at T by ~16 (the sliding block and free fall above are exact polynomials).
    let model = sat7(Base::Floating);
    let mut s = State::new(&model);
    s.q = DVector::from_vec(vec![0.1, 0.4, -0.2, 0.8, 0.1, 0.5, 0.0]);
    s.qd = DVector::from_vec(vec![0.2, -0.1, 0.0, 0.1, 0.3, -0.2, 0.1]);
    let run = |dt: f64| {
        let sim = Simulator::new(&model, dt, &s).unwrap().with_locks(&[JointLock { joint: 3, lock: Trigger::At(0.0), unlock: None }]).unwrap();
        let mut sim = sim;
        let mut f = |t: f64, st: &State, tau: &mut [f64]| {
            for (j, x) in tau.iter_mut().enumerate() {
                *x = 5.0 * (2.0 * t + j as f64).sin() - 0.5 * st.qd[j];
            }
        };
        for _ in 0..(0.4 / dt).round() as usize {
            sim.step(&mut f).unwrap();
        }
        let st = sim.state();
        (st.q, st.qd)
    };
    let (q_ref, qd_ref) = run(2.5e-4);
    let err = |dt: f64| {
        let (q, qd) = run(dt);
        (q - &q_ref).norm() + (qd - &qd_ref).norm()
    };
    let (e1, e2) = (err(4e-3), err(2e-3));
    let order = (e1 / e2).log2();
    assert!(order > 3.6 && order < 4.6, "observed order {order:.2} (errors {e1:.3e}, {e2:.3e})");
}

#[test]
fn momentum_is_the_same_just_before_and_just_after_the_grasp() {
    let model = sat7(Base::Floating);
    let hand = model.frame_id("hand").unwrap();
    let mut rng = Rng::new(19);
    for _ in 0..5 {
        let mut s = State::new(&model);
        s.q = DVector::from_vec(rng.vec(7, -1.0, 1.0));
        s.qd = DVector::from_vec(rng.vec(7, -0.2, 0.2));
        s.base_twist = Vector6::from_vec(rng.vec(6, -0.02, 0.02));
        let pose = hand_pose(&model, &s, hand);
        let rot = UnitQuaternion::from_scaled_axis(rng.unit_vector3() * 1.3);
        let twist = Vector6::from_vec(rng.vec(6, -0.1, 0.1));
        let mut sim = Simulator::new(&model, 1e-3, &s).unwrap().with_capture(Capture::new(hand, target(pose.trans, twist, rot), Grasp::At(0.0))).unwrap();
        let (p0, l0) = sim.momentum();
        assert!(!sim.step_until_event(&mut no_torque).unwrap(), "stops at the grasp");
        assert_eq!(sim.events()[0].kind, EventKind::Capture);
        let (p1, l1) = sim.momentum();
        let (dp, dl) = ((p1 - p0).norm() / p0.norm(), (l1 - l0).norm() / l0.norm());
        eprintln!("grasp: momentum change {dp:.1e} (linear), {dl:.1e} (angular), relative");
        assert!(dp < 1e-12 && dl < 1e-12, "P {p0:?} → {p1:?}, L {l0:?} → {l1:?}");
    }
}
