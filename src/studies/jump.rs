//! The jump of the paper's Figs. 8–9 as this project defines it (docs/theory.md §3.1): the
//! free-floating leg of [`crate::models::jumping_leg_floating`] starts at rest with its foot on
//! the ground (a point contact, Coulomb friction `μ`) and the hip above the foot
//! (`φ₂ = π − 2φ₁`); the knee is driven with a constant torque extending it for `push_time`,
//! then locked for good. The jump height is the highest hip `z` after lift-off minus the hip `z`
//! at lift-off (simulated to the apex, or to a touch-down before it).

use std::f64::consts::PI;

use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;
use spacearm_dynamics::{Contact, ContactMode, DynamicsError, EventKind, JointLock, ModelData, Simulator, State, Trigger, frame_placement};
use spacearm_model::Model;

use crate::models::jumping_leg_floating;

/// The protocol's knobs.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct JumpOptions {
    /// Friction coefficient at the foot.
    pub mu: f64,
    /// Knee torque while pushing, N·m (extending the knee).
    pub knee_torque: f64,
    /// How long the knee pushes before it locks, s.
    pub push_time: f64,
    /// Time step, s.
    pub dt: f64,
    /// Give up this long after the start, s.
    pub max_time: f64,
}

impl Default for JumpOptions {
    fn default() -> Self {
        JumpOptions { mu: 1.0, knee_torque: 300.0, push_time: 0.1, dt: 1e-4, max_time: 10.0 }
    }
}

/// One jump.
#[derive(Debug, Clone, Serialize)]
pub struct Jump {
    /// The start angle of the shank from the ground, rad.
    pub phi1_start: f64,
    /// Recorded times, s (every `record_every` steps and at every event).
    pub t: Vec<f64>,
    /// Hip height, m.
    pub hip_z: Vec<f64>,
    /// The shank's angle from +x, rad.
    pub phi1: Vec<f64>,
    /// The knee's relative angle, rad.
    pub phi2: Vec<f64>,
    /// Normal contact force on the foot, N.
    pub normal_force: Vec<f64>,
    /// Tangential contact force on the foot along +x, N.
    pub tangential_force: Vec<f64>,
    /// Whether the foot touches the ground.
    pub in_contact: Vec<bool>,
    /// Lift-off time, s (`None`: the foot never left).
    pub liftoff_time: Option<f64>,
    /// Hip height at lift-off, m.
    pub liftoff_hip_z: Option<f64>,
    /// The highest hip point after lift-off, m, and when, s.
    pub apex_hip_z: Option<f64>,
    /// When the apex is reached, s.
    pub apex_time: Option<f64>,
    /// `apex_hip_z − liftoff_hip_z`, m.
    pub height: Option<f64>,
    /// Whether the foot slipped before lift-off.
    pub slipped: bool,
    /// Events: (time s, what).
    pub events: Vec<(f64, String)>,
}

/// Simulates one jump from `phi1` (rad) and records every `record_every`-th step (0: no record
/// but the events).
pub fn jump(phi1: f64, opts: &JumpOptions, record_every: usize) -> Result<Jump, DynamicsError> {
    if !(phi1.is_finite() && phi1 > 0.0 && phi1 < PI / 2.0) {
        return Err(DynamicsError::OutOfDomain { argument: "phi1", value: phi1, expected: "in (0, π/2) rad (the hip above the foot)" });
    }
    let model: Model = jumping_leg_floating();
    let hip = model.frame_id("hip")?;
    let foot = model.frame_id("foot")?;
    let mut s = State::new(&model);
    let r = UnitQuaternion::from_axis_angle(&-Vector3::y_axis(), phi1);
    s.base_orientation = [r.i, r.j, r.k, r.w];
    s.q[0] = PI - 2.0 * phi1;
    let sim = Simulator::new(&model, opts.dt, &s)?;
    let sim = sim.with_contacts(&[Contact::ground(foot).with_mu(opts.mu)])?;
    let mut sim = sim.with_locks(&[JointLock { joint: 0, lock: Trigger::At(opts.push_time), unlock: None }])?;
    let (tau_knee, push) = (-opts.knee_torque, opts.push_time);
    let mut torque = move |t: f64, _: &State, tau: &mut [f64]| {
        if t < push {
            tau[0] = tau_knee;
        }
    };
    let mut data = model.data();
    let mut out = Jump {
        phi1_start: phi1,
        t: vec![],
        hip_z: vec![],
        phi1: vec![],
        phi2: vec![],
        normal_force: vec![],
        tangential_force: vec![],
        in_contact: vec![],
        liftoff_time: None,
        liftoff_hip_z: None,
        apex_hip_z: None,
        apex_time: None,
        height: None,
        slipped: false,
        events: vec![],
    };
    // The hip's largest distance from the CoM once locked (a rigid body): bounds how much
    // higher the hip can still get than the CoM.
    let mut reach_above_com = f64::INFINITY;
    let mut k = 0usize;
    let mut logged = 0usize;
    loop {
        let complete = sim.step_until_event(&mut torque)?;
        let st = sim.state();
        st.set_base_pose_of(&mut data)?;
        let hip_z = frame_placement(&model, &mut data, st.q.as_slice(), hip)?.trans.z;
        let new_events = &sim.events()[logged..];
        logged = sim.events().len();
        for e in new_events {
            out.events.push((e.time, format!("{:?}", e.kind)));
            match e.kind {
                EventKind::LiftOff(0) if out.liftoff_time.is_none() => {
                    out.liftoff_time = Some(e.time);
                    out.liftoff_hip_z = Some(hip_z);
                }
                EventKind::Slip(0) if out.liftoff_time.is_none() => out.slipped = true,
                _ => {}
            }
        }
        if out.liftoff_time.is_some() && out.apex_hip_z.is_none_or(|a| hip_z > a) && sim.contact_modes().all(|m| m == ContactMode::Off) {
            out.apex_hip_z = Some(hip_z);
            out.apex_time = Some(sim.time());
        }
        if complete {
            k += 1;
        }
        if record_every > 0 && (!complete || k.is_multiple_of(record_every)) {
            let c = sim.contacts().next().map(|c| (c.mode, c.force)).unwrap_or((ContactMode::Off, Vector3::zeros()));
            let rb = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                st.base_orientation[3],
                st.base_orientation[0],
                st.base_orientation[1],
                st.base_orientation[2],
            ));
            let xb = rb * Vector3::x();
            out.t.push(sim.time());
            out.hip_z.push(hip_z);
            out.phi1.push(xb.z.atan2(xb.x));
            out.phi2.push(st.q[0]);
            out.normal_force.push(c.1.z);
            out.tangential_force.push(c.1.x);
            out.in_contact.push(c.0 != ContactMode::Off);
        }
        // Done: back on the ground after lift-off, or past the apex for good (the CoM falls
        // and even the hip's farthest point from it is below the best hip height so far).
        let airborne = out.liftoff_time.is_some();
        if airborne && sim.contact_modes().any(|m| m != ContactMode::Off) {
            break;
        }
        if airborne && sim.is_locked(0) {
            if reach_above_com.is_infinite() {
                let com = spacearm_dynamics::center_of_mass(&model, &mut data, st.q.as_slice())?;
                let h = frame_placement(&model, &mut data, st.q.as_slice(), hip)?.trans;
                reach_above_com = (h - com).norm();
            }
            let (p, _) = sim.momentum();
            let com = spacearm_dynamics::center_of_mass(&model, &mut data, st.q.as_slice())?;
            if p.z < 0.0 && com.z + reach_above_com < out.apex_hip_z.unwrap_or(f64::INFINITY) {
                break;
            }
        }
        if sim.time() > opts.max_time {
            break;
        }
    }
    out.height = match (out.apex_hip_z, out.liftoff_hip_z) {
        (Some(a), Some(l)) => Some(a - l),
        _ => None,
    };
    Ok(out)
}

/// Fig. 9: the jump height against `φ₁` from `from_deg` to `to_deg` in `step_deg` steps.
pub fn sweep(from_deg: f64, to_deg: f64, step_deg: f64, opts: &JumpOptions) -> Result<Vec<Jump>, DynamicsError> {
    let n = ((to_deg - from_deg) / step_deg).round() as usize;
    (0..=n).map(|i| jump((from_deg + step_deg * i as f64).to_radians(), opts, 0)).collect()
}
