//! Applying events: the plastic impacts (capture §6.1, touch-down §6.2, lock §6.3), the
//! contact mode changes, and settling the modes so that every active contact pushes
//! (`f_n ≥ 0`) and every sticking one stays in its friction cone.
//!
//! Impacts are solved with every active constraint at once (`constrained.rs`): a contact whose
//! normal impulse would pull is released and the impulse solved again; a touch-down whose
//! sticking impulse leaves the friction cone becomes a sliding impulse, friction `μ p_n`
//! against the point's tangential velocity before the impact (the friction direction is held
//! during the impact: exact for a slip that does not stop or turn within it).

use nalgebra::{DVector, Vector6};

use super::attachment::{Attachment, Welded};
use super::constrained::Constraints;
use super::events::{ContactMode, Event, EventKind};
use super::integrator::{JOINTS, joints, set_pose};
use super::{Simulator, State};
use crate::crba::crba;
use crate::error::DynamicsError;
use crate::jacobian::frame_jacobian;
use crate::kinematics::frame_placement;

/// A sticking contact slips when `|f_t| > μ f_n (1 + CONE_TOL)`, so rounding at the cone's edge
/// does not flip it.
const CONE_TOL: f64 = 1e-9;
/// After an impact, a sliding contact slower than this (m/s) sticks; an active contact moving
/// along or off its plane faster than this changes mode, an off one faster into it impacts.
const STICK_SPEED: f64 = 1e-9;

/// The normal speed (m/s) below which a contact point at `v` counts as not moving off or into
/// its plane: [`STICK_SPEED`] plus 1e-6 of its speed. The constraints hold accelerations, so
/// RK4 lets the normal velocity of a fast-sliding point drift (~1e-9 of its speed at 1e-4 s).
fn speed_tol(v: &nalgebra::Vector3<f64>) -> f64 {
    STICK_SPEED + 1e-6 * v.norm()
}

/// How an active contact's point moves against what its mode allows.
enum Motion {
    Leaving,
    Into,
    Along(nalgebra::Vector3<f64>),
}

impl Simulator {
    /// Brings the contact modes to a consistent set at the current state (module docs), then
    /// the event functions to it.
    pub(super) fn settle<F: FnMut(f64, &State, &mut [f64])>(&mut self, torque: &mut F) -> Result<(), DynamicsError> {
        let nc = self.constraints.contacts.len();
        for _ in 0..3 * nc + 3 {
            if let Some(i) = self.approaching()? {
                self.touch_down(i)?;
                continue;
            }
            if let Some((i, motion)) = self.moving_contact()? {
                match motion {
                    Motion::Leaving => self.lift_off(i)?,
                    Motion::Into => {
                        self.constraints.contacts[i].mode = ContactMode::Off;
                        self.touch_down(i)?;
                    }
                    Motion::Along(u) => {
                        // Sticking with a tangential velocity: it slides along it.
                        let c = &mut self.constraints.contacts[i];
                        c.mode = ContactMode::Slide;
                        c.slip = u;
                        self.log_event(EventKind::Slip(i), Vector6::zeros(), 0.0);
                    }
                }
                continue;
            }
            self.evaluate(torque)?;
            let cs = &self.constraints.contacts;
            if let Some(i) = cs.iter().position(|c| c.mode != ContactMode::Off && c.normal_force < 0.0) {
                self.lift_off(i)?;
                continue;
            }
            let slipping = |c: &super::constrained::ContactState| {
                c.mode == ContactMode::Stick && c.tangential(&c.force).norm() > c.spec.mu * c.normal_force * (1.0 + CONE_TOL) + f64::MIN_POSITIVE
            };
            if let Some(i) = cs.iter().position(slipping) {
                self.slip(i);
                continue;
            }
            break;
        }
        self.event_values(self.t, torque, false)?;
        self.settled = true;
        Ok(())
    }

    /// An active contact whose point moves in a way its mode forbids: away from the plane,
    /// into it, or sticking along it.
    fn moving_contact(&mut self) -> Result<Option<(usize, Motion)>, DynamicsError> {
        let n = self.robot.nq();
        for i in 0..self.constraints.contacts.len() {
            let mode = self.constraints.contacts[i].mode;
            if mode == ContactMode::Off {
                continue;
            }
            let (model, data) = self.attachment.dynamics(&self.robot, &mut self.robot_data);
            set_pose(data, &self.x, &self.origin);
            let (_, v) = self.constraints.point(model, data, joints(&self.x, n), super::integrator::velocity(&self.x, n), i)?;
            let c = &self.constraints.contacts[i];
            let vn = c.spec.normal.dot(&v);
            let vt = c.tangential(&v);
            if vn > speed_tol(&v) {
                return Ok(Some((i, Motion::Leaving)));
            }
            if vn < -speed_tol(&v) {
                return Ok(Some((i, Motion::Into)));
            }
            if mode == ContactMode::Stick && vt.norm() > STICK_SPEED {
                return Ok(Some((i, Motion::Along(vt.normalize()))));
            }
        }
        Ok(None)
    }

    /// An off contact at or below its plane and moving into it.
    fn approaching(&mut self) -> Result<Option<usize>, DynamicsError> {
        let n = self.robot.nq();
        for i in 0..self.constraints.contacts.len() {
            if self.constraints.contacts[i].mode != ContactMode::Off {
                continue;
            }
            let (model, data) = self.attachment.dynamics(&self.robot, &mut self.robot_data);
            set_pose(data, &self.x, &self.origin);
            let (p, v) = self.constraints.point(model, data, joints(&self.x, n), super::integrator::velocity(&self.x, n), i)?;
            let c = &self.constraints.contacts[i].spec;
            // Faster than the drift a sliding contact's normal speed picks up (a lift-off's).
            if c.normal.dot(&p) - c.offset <= super::schedule::TOUCH_TOL && c.normal.dot(&v) < -speed_tol(&v) {
                return Ok(Some(i));
            }
        }
        Ok(None)
    }

    /// The plastic impulse of the active constraints from `start` (`nu_minus`: the rates braked
    /// joints keep), releasing contacts that would pull; `touching`: a contact touching down,
    /// made to slide when its sticking impulse leaves the cone. Returns `ν⁺`.
    fn resolve_impulse(&mut self, start: &DVector<f64>, nu_minus: &DVector<f64>, touching: Option<usize>) -> Result<DVector<f64>, DynamicsError> {
        let n = self.robot.nq();
        let q = joints(&self.x, n).to_vec();
        let (model, data) = self.attachment.dynamics(&self.robot, &mut self.robot_data);
        set_pose(data, &self.x, &self.origin);
        let mut nu = start.clone();
        for _ in 0..2 * self.constraints.contacts.len() + 2 {
            nu.copy_from(start);
            self.constraints.impulse(model, data, &q, &mut nu, nu_minus.as_slice())?;
            let cs = &mut self.constraints.contacts;
            if let Some(c) = cs.iter_mut().find(|c| c.mode != ContactMode::Off && c.normal_force < 0.0) {
                c.mode = ContactMode::Off;
                continue;
            }
            if let Some(i) = touching {
                let c = &cs[i];
                if c.mode == ContactMode::Stick && c.tangential(&c.force).norm() > c.spec.mu * c.normal_force * (1.0 + CONE_TOL) {
                    // Slide against the tangential velocity before the impact.
                    let (_, v) = self.constraints.point(model, data, &q, nu_minus.as_slice(), i)?;
                    let c = &mut self.constraints.contacts[i];
                    let vt = c.tangential(&v);
                    c.slip = if vt.norm() > 0.0 { vt.normalize() } else { -c.tangential(&c.force).normalize() };
                    c.mode = ContactMode::Slide;
                    continue;
                }
            }
            return Ok(nu);
        }
        Ok(nu)
    }

    /// Writes `ν` into the state.
    fn set_nu(&mut self, nu: &DVector<f64>) {
        let n = self.robot.nq();
        self.x.rows_mut(JOINTS + n, 6 + n).copy_from(nu);
    }

    /// `½ νᵀ M ν` of the model integrated now at the current state.
    fn kinetic_energy(&mut self, nu: &DVector<f64>) -> Result<f64, DynamicsError> {
        let n = self.robot.nq();
        let (model, data) = self.attachment.dynamics(&self.robot, &mut self.robot_data);
        set_pose(data, &self.x, &self.origin);
        Constraints::kinetic_energy(model, data, joints(&self.x, n), nu)
    }

    /// Contact `i` touches down: a plastic impact (module docs).
    pub(super) fn touch_down(&mut self, i: usize) -> Result<(), DynamicsError> {
        let nu_minus = self.nu();
        let before = self.kinetic_energy(&nu_minus)?;
        self.constraints.contacts[i].mode = ContactMode::Stick;
        let nu = self.resolve_impulse(&nu_minus, &nu_minus, Some(i))?;
        let impulse = self.constraints.contacts[i].force;
        self.set_nu(&nu);
        if self.constraints.contacts[i].mode == ContactMode::Slide {
            let n = self.robot.nq();
            let (model, data) = self.attachment.dynamics(&self.robot, &mut self.robot_data);
            let (_, v) = self.constraints.point(model, data, joints(&self.x, n), nu.as_slice(), i)?;
            let c = &mut self.constraints.contacts[i];
            let vt = c.tangential(&v);
            if vt.norm() <= STICK_SPEED {
                c.mode = ContactMode::Stick;
            } else {
                c.slip = vt.normalize();
            }
        }
        let after = self.kinetic_energy(&nu)?;
        self.log_event(EventKind::TouchDown(i), Vector6::new(impulse.x, impulse.y, impulse.z, 0.0, 0.0, 0.0), after - before);
        Ok(())
    }

    /// Contact `i` leaves its plane.
    pub(super) fn lift_off(&mut self, i: usize) -> Result<(), DynamicsError> {
        self.constraints.contacts[i].mode = ContactMode::Off;
        self.log_event(EventKind::LiftOff(i), Vector6::zeros(), 0.0);
        self.fire_triggered(EventKind::LiftOff(i))
    }

    /// Sticking contact `i` starts sliding, against the tangential force it needed.
    pub(super) fn slip(&mut self, i: usize) {
        let c = &mut self.constraints.contacts[i];
        let ft = c.tangential(&c.force);
        c.slip = if ft.norm() > 0.0 { -ft.normalize() } else { c.t1 };
        c.mode = ContactMode::Slide;
        self.log_event(EventKind::Slip(i), Vector6::zeros(), 0.0);
    }

    /// A state event `k` (`located.rs`): contact `k / 2`'s first or second function, or the reach.
    pub(super) fn fire_state(&mut self, k: usize) -> Result<(), DynamicsError> {
        let nc = self.constraints.contacts.len();
        if k == 2 * nc {
            return self.grasp();
        }
        let i = k / 2;
        match (self.constraints.contacts[i].mode, k % 2) {
            (ContactMode::Off, _) => self.touch_down(i)?,
            (_, 0) => self.lift_off(i)?,
            (ContactMode::Stick, _) => self.slip(i),
            (ContactMode::Slide, _) => {
                // The slip velocity is zero at the located time; the ~1e-9 s past it leaves
                // nanometres per second, removed by the sticking impulse (its tiny impulse and
                // energy are logged as they are).
                let nu_minus = self.nu();
                let before = self.kinetic_energy(&nu_minus)?;
                self.constraints.contacts[i].mode = ContactMode::Stick;
                let nu = self.resolve_impulse(&nu_minus, &nu_minus, None)?;
                let p = self.constraints.contacts[i].force;
                self.set_nu(&nu);
                let after = self.kinetic_energy(&nu)?;
                self.log_event(EventKind::Stick(i), Vector6::new(p.x, p.y, p.z, 0.0, 0.0, 0.0), after - before);
            }
        }
        self.settled = false;
        Ok(())
    }

    /// Lock `idx` engages: a plastic impulse zeroes its joint's rate (docs/theory.md §6.3).
    pub(super) fn lock(&mut self, idx: usize) -> Result<(), DynamicsError> {
        let k = self.locks[idx].spec.joint;
        self.locks[idx].locked = true;
        if self.constraints.locked[k] {
            return Ok(());
        }
        let nu_minus = self.nu();
        let before = self.kinetic_energy(&nu_minus)?;
        self.constraints.locked[k] = true;
        let nu = self.resolve_impulse(&nu_minus, &nu_minus, None)?;
        let impulse = self.constraints.lock_torque[k];
        self.set_nu(&nu);
        let after = self.kinetic_energy(&nu)?;
        self.log_event(EventKind::Lock(k), Vector6::new(impulse, 0.0, 0.0, 0.0, 0.0, 0.0), after - before);
        self.settled = false;
        Ok(())
    }

    /// Lock `idx` releases its joint.
    pub(super) fn unlock(&mut self, idx: usize) {
        let k = self.locks[idx].spec.joint;
        self.locks[idx].unlocked = true;
        self.constraints.locked[k] = false;
        self.log_event(EventKind::Unlock(k), Vector6::zeros(), 0.0);
        self.settled = false;
    }

    /// The grasp (docs/theory.md §6.1): the target's momentum joins the robot's, whose model
    /// becomes the robot with the target welded to the hand; with the joints free,
    /// `(M + J_hᵀ W_t J_h) ν⁺ = M ν⁻ + J_hᵀ W_t V_t⁻` (docs/theory.md §6.1's `P = (Λ_h⁻¹ + W_t⁻¹)⁻¹ Δv` in
    /// momentum form), then the active constraints' impulses.
    pub(super) fn grasp(&mut self) -> Result<(), DynamicsError> {
        let Some(pc) = self.capture.take() else { return Ok(()) };
        let n = self.robot.nq();
        let q = joints(&self.x, n).to_vec();
        let nu_minus = self.nu();
        let frame = pc.spec.frame;
        set_pose(&mut self.robot_data, &self.x, &self.origin);
        let hand = frame_placement(&self.robot, &mut self.robot_data, &q, frame)?;
        let jh = frame_jacobian(&self.robot, &mut self.robot_data, &q, frame)?.clone_owned();
        let m_robot = crba(&self.robot, &mut self.robot_data, &q)?.clone_owned();
        let t = pc.body.state(&self.origin);
        let r_t = pc.body.rotation_matrix();
        let payload = pc.spec.payload_in_hand(&hand.rot, &hand.trans, &r_t, &t.position)?;
        let w_t = payload.spatial_inertia_world(&hand.rot);
        // The target's twist at the hand point: v + ω × (p_h − p_t).
        let (v, w) = (t.twist.fixed_rows::<3>(0).into_owned(), t.twist.fixed_rows::<3>(3).into_owned());
        let lin = v + w.cross(&(hand.trans - t.position));
        let v_t = Vector6::new(lin.x, lin.y, lin.z, w.x, w.y, w.z);
        let before = 0.5 * nu_minus.dot(&(&m_robot * &nu_minus)) + pc.body.kinetic_energy();
        let p_gen = &m_robot * &nu_minus + jh.transpose() * (w_t * v_t);
        self.attachment = Attachment::Attached(Welded::new(&self.robot, frame, &payload, pc.spec.release_time)?);
        let welded = self.attachment.model(&self.robot).clone();
        self.constraints.retarget(&self.robot, &welded)?;
        let (model, data) = self.attachment.dynamics(&self.robot, &mut self.robot_data);
        set_pose(data, &self.x, &self.origin);
        self.constraints.factor(model, data, &q)?;
        let mut free = p_gen;
        self.constraints.solve_mass(&mut free);
        self.constraints.braked = pc.spec.braked;
        let nu = if self.constraints.any_active() || pc.spec.braked { self.resolve_impulse(&free, &nu_minus, None) } else { Ok(free) };
        self.constraints.braked = false;
        let nu = nu?;
        let impulse = w_t * (v_t - &jh * &nu);
        self.set_nu(&nu);
        let after = self.kinetic_energy(&nu)?;
        self.log_event(EventKind::Capture, impulse, after - before);
        self.settled = false;
        self.fire_triggered(EventKind::Capture)
    }

    fn log_event(&mut self, kind: EventKind, impulse: Vector6<f64>, energy_change: f64) {
        self.log.push(Event { time: self.t, kind, impulse, energy_change });
    }
}
