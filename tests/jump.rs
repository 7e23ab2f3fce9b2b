//! The jump of docs/theory.md §3.1 (Figs. 8–9): the floating leg pushes off the ground through
//! its knee, locks it and flies. Checked against laws that hold whatever the numbers: the
//! contact force stays in the friction cone (on its edge while sliding) and pushes, it is zero
//! in flight; in flight the linear momentum changes at exactly `m g` and the angular momentum
//! about the CoM is constant; the jump height is the apex minus the lift-off hip height.

use core::num::NonZeroUsize;

use nalgebra::{UnitQuaternion, Vector3};
use spacearm::dynamics::{Contact, ContactMode, EventKind, JointLock, ModelData, Simulator, State, Trigger, center_of_mass};
use spacearm::models::jumping_leg_floating;
use spacearm::studies::jump::{JumpOptions, jump, sweep};

#[test]
fn contact_forces_obey_coulomb_and_the_height_is_apex_minus_liftoff() {
    let opts = JumpOptions::default();
    let j = jump(50f64.to_radians(), &opts, 1).unwrap();
    let lift = j.liftoff_time.expect("the leg jumps");
    assert!(lift > 0.0 && lift < opts.push_time, "lift-off at {lift} s");
    for i in 0..j.t.len() {
        let (fn_, ft) = (j.normal_force[i], j.tangential_force[i]);
        assert!(fn_ >= -1e-9, "t = {}: a pulling normal force {fn_}", j.t[i]);
        assert!(ft.abs() <= opts.mu * fn_ * (1.0 + 1e-9) + 1e-9, "t = {}: |f_t| = {} > μ f_n = {}", j.t[i], ft.abs(), opts.mu * fn_);
        if j.t[i] > lift + 1e-9 {
            assert!(!j.in_contact[i] && fn_ == 0.0 && ft == 0.0, "t = {}: a force in flight", j.t[i]);
        }
    }
    let (apex, at_lift) = (j.apex_hip_z.unwrap(), j.liftoff_hip_z.unwrap());
    assert!((j.height.unwrap() - (apex - at_lift)).abs() < 1e-12 && apex > at_lift);
    let apex_sample = j.hip_z.iter().copied().fold(f64::MIN, f64::max);
    assert!((apex_sample - apex).abs() < 1e-6, "recorded max {apex_sample}, apex {apex}");
    // The sweep gives the same jump at the same angle.
    let s = sweep(50.0, 50.0, 1.0, &opts).unwrap();
    assert_eq!(s[0].height, j.height);
}

#[test]
fn the_flight_is_ballistic() {
    let model = jumping_leg_floating();
    let foot = model.frame_id("foot").unwrap();
    let phi1 = 40f64.to_radians();
    let mut s = State::new(&model);
    let r = UnitQuaternion::from_axis_angle(&-Vector3::y_axis(), phi1);
    s.base_orientation = [r.i, r.j, r.k, r.w];
    s.q[0] = std::f64::consts::PI - 2.0 * phi1;
    let sim = Simulator::new(&model, 1e-4, &s).unwrap().with_contacts(&[Contact::ground(foot).with_mu(2.0)]).unwrap();
    let mut sim = sim.with_locks(&[JointLock { joint: 0, lock: Trigger::LiftOff(0), unlock: None }]).unwrap();
    let traj = sim
        .run(3000, NonZeroUsize::new(10).unwrap(), |t: f64, _: &State, tau: &mut [f64]| {
            if t < 0.1 {
                tau[0] = -300.0
            }
        })
        .unwrap();
    let lift = traj.events().iter().find(|e| e.kind == EventKind::LiftOff(0)).expect("lifts off").time;
    assert!(traj.events().iter().any(|e| e.kind == EventKind::Lock(0) && e.time == lift), "locked at the lift-off: {:?}", traj.events());
    let m = model.total_mass();
    let g = 9.81;
    let flight: Vec<usize> = (0..traj.len()).filter(|&i| traj.samples()[i].time > lift + 1e-6 && traj.contacts(i)[0].mode == ContactMode::Off).collect();
    assert!(flight.len() > 100);
    let (i0, mut data) = (flight[0], model.data());
    let s0 = traj.samples()[i0];
    let l_about_com = |i: usize, data: &mut spacearm::dynamics::Data| {
        let st = traj.state(i);
        st.set_base_pose_of(data).unwrap();
        let c = center_of_mass(&model, data, st.q.as_slice()).unwrap();
        let smp = traj.samples()[i];
        smp.angular_momentum - c.cross(&smp.linear_momentum)
    };
    let l0 = l_about_com(i0, &mut data);
    for &i in &flight {
        let smp = traj.samples()[i];
        let dt = smp.time - s0.time;
        let expected = s0.linear_momentum - Vector3::new(0.0, 0.0, m * g * dt);
        assert!((smp.linear_momentum - expected).norm() < 1e-9, "t = {}: P = {:?}, ballistic {:?}", smp.time, smp.linear_momentum, expected);
        let l = l_about_com(i, &mut data);
        assert!((l - l0).norm() < 1e-9 * (1.0 + l0.norm()), "t = {}: L about the CoM {:?} vs {:?}", smp.time, l, l0);
        assert!(traj.qd(i)[0].abs() < 1e-12, "the knee stays locked");
    }
}

#[test]
fn a_sticking_foot_reproduces_the_pinned_leg() {
    // The same leg with its foot pinned (a fixed base and an ankle joint about −y), integrated
    // by RK4 on its ABA here; the floating leg with μ = 1e6 keeps its foot stuck until it lifts
    // off (after 0.05 s from 50°). Both at dt = 2.5e-5 s over 0.03 s.
    use spacearm::dynamics::aba;
    use spacearm::model::{Base, Inertia, JointLimits, JointSpec, LinkSpec, ModelDescription, Placement};
    let bar = Inertia::cuboid(1.0, Vector3::new(1.0, 0.05, 0.05), Vector3::new(0.5, 0.0, 0.0));
    let lim = JointLimits::new(-10.0, 10.0, 1e3, 1e3);
    let mut pinned = ModelDescription::new("pinned_leg")
        .link(LinkSpec::new("ground"))
        .link(LinkSpec::new("shank").with_inertia(bar))
        .link(LinkSpec::new("thigh").with_inertia(bar))
        .link(LinkSpec::new("hip").with_inertia(spacearm::model::Inertia::point(1.0, Vector3::zeros())))
        .joint(JointSpec::revolute("ankle", "ground", "shank", [0.0, -1.0, 0.0]).limits(lim))
        .joint(JointSpec::revolute("knee", "shank", "thigh", [0.0, -1.0, 0.0]).origin(Placement::translation([1.0, 0.0, 0.0])).limits(lim))
        .joint(JointSpec::fixed("hip_joint", "thigh", "hip").origin(Placement::translation([1.0, 0.0, 0.0])))
        .build(Base::Fixed)
        .unwrap();
    pinned.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    let (phi1, dt, steps) = (50f64.to_radians(), 2.5e-5, 1200);
    let tau = [0.0, -300.0];
    // Pinned: x = [q; q̇], RK4.
    let mut d = pinned.data();
    let mut f = |x: &[f64; 4]| {
        let a = aba(&pinned, &mut d, &x[..2], &x[2..], &tau).unwrap();
        [x[2], x[3], a[0], a[1]]
    };
    let mut x = [phi1, std::f64::consts::PI - 2.0 * phi1, 0.0, 0.0];
    let add = |x: &[f64; 4], k: &[f64; 4], h: f64| [x[0] + h * k[0], x[1] + h * k[1], x[2] + h * k[2], x[3] + h * k[3]];
    let mut pinned_q = vec![];
    for _ in 0..steps {
        let k1 = f(&x);
        let k2 = f(&add(&x, &k1, dt / 2.0));
        let k3 = f(&add(&x, &k2, dt / 2.0));
        let k4 = f(&add(&x, &k3, dt));
        for i in 0..4 {
            x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        pinned_q.push([x[0], x[1]]);
    }
    // Floating, sticking.
    let model = jumping_leg_floating();
    let foot = model.frame_id("foot").unwrap();
    let mut s = State::new(&model);
    let r = UnitQuaternion::from_axis_angle(&-Vector3::y_axis(), phi1);
    s.base_orientation = [r.i, r.j, r.k, r.w];
    s.q[0] = std::f64::consts::PI - 2.0 * phi1;
    let mut sim = Simulator::new(&model, dt, &s).unwrap().with_contacts(&[Contact::ground(foot).with_mu(1e6)]).unwrap();
    let mut data = model.data();
    let mut worst: f64 = 0.0;
    for (k, pinned) in pinned_q.iter().enumerate() {
        sim.step(&mut |_: f64, _: &State, t: &mut [f64]| t[0] = -300.0).unwrap();
        assert_eq!(sim.contact_modes().next(), Some(ContactMode::Stick), "step {k}: the foot must stick");
        let st = sim.state();
        let q = nalgebra::Quaternion::new(st.base_orientation[3], st.base_orientation[0], st.base_orientation[1], st.base_orientation[2]);
        let xb = UnitQuaternion::from_quaternion(q) * Vector3::x();
        let ankle = xb.z.atan2(xb.x);
        worst = worst.max((ankle - pinned[0]).abs()).max((st.q[0] - pinned[1]).abs());
        st.set_base_pose_of(&mut data).unwrap();
        let p = spacearm::dynamics::frame_placement(&model, &mut data, st.q.as_slice(), foot).unwrap().trans;
        assert!(p.norm() < 1e-9, "step {k}: the foot moved to {p:?} (penetration or slip)");
    }
    assert!(worst < 1e-9, "floating-and-sticking vs pinned: {worst:.2e} rad");
}

#[test]
fn no_event_of_a_jump_adds_energy() {
    for deg in [20.0, 35.0, 50.0, 65.0, 80.0] {
        let j = jump(f64::to_radians(deg), &JumpOptions::default(), 0).unwrap();
        assert!(!j.events.is_empty());
    }
    // The simulator's own log, with its energy changes.
    let model = jumping_leg_floating();
    let foot = model.frame_id("foot").unwrap();
    for deg in [20.0, 35.0, 50.0, 65.0, 80.0] {
        let phi1: f64 = f64::to_radians(deg);
        let mut s = State::new(&model);
        let r = UnitQuaternion::from_axis_angle(&-Vector3::y_axis(), phi1);
        s.base_orientation = [r.i, r.j, r.k, r.w];
        s.q[0] = std::f64::consts::PI - 2.0 * phi1;
        let sim = Simulator::new(&model, 1e-4, &s).unwrap().with_contacts(&[Contact::ground(foot)]).unwrap();
        let mut sim = sim.with_locks(&[JointLock { joint: 0, lock: Trigger::At(0.1), unlock: None }]).unwrap();
        let traj = sim
            .run(3000, NonZeroUsize::new(100).unwrap(), |t: f64, _: &State, tau: &mut [f64]| {
                if t < 0.1 {
                    tau[0] = -300.0
                }
            })
            .unwrap();
        for e in traj.events() {
            assert!(e.energy_change <= 1e-12, "{deg}°: {:?} at {} s adds {} J", e.kind, e.time, e.energy_change);
        }
    }
}
