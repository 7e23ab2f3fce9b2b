//! State events located in time: the event functions, and the step that stops at the first
//! one to change sign.
//!
//! Per contact two functions, by mode — off: the gap `nᵀp − offset` (touch-down when it
//! reaches 0); sticking: `f_n` (lift-off) and `μ f_n − |f_t|` (slip); sliding: `f_n` and
//! `v_t · u`, the slip velocity along its direction (stick when it reaches 0) — and one for a
//! grasp on reach, `|p_target − p_hand| − distance`. An event is a function going from `> 0` at
//! the start of a step to `≤ 0`; the step is then bisected on its length until the first such
//! time is bracketed to [`EVENT_TIME_TOL`], and the state is left just after it.

use nalgebra::DVector;

use super::constrained::ContactState;
use super::events::{ContactMode, EVENT_TIME_TOL, Grasp};
use super::integrator::{derivative, joints, set_pose, velocity};
use super::{Simulator, State};
use crate::error::DynamicsError;

impl Simulator {
    /// Whether a state event can happen (contacts, or a grasp on reach).
    fn watches(&self) -> bool {
        !self.constraints.contacts.is_empty() || matches!(self.capture.as_ref().map(|c| c.spec.grasp), Some(Grasp::OnReach { .. }))
    }

    /// Advances to `end` (s) or to the first state event before it, which is then applied.
    pub(super) fn advance_located<F: FnMut(f64, &State, &mut [f64])>(&mut self, end: f64, torque: &mut F) -> Result<(), DynamicsError> {
        let h = end - self.t;
        if !self.watches() {
            self.advance(h, torque)?;
            self.t = end;
            if self.constraints.any_active() {
                self.evaluate(torque)?; // the lock torques of the record
            }
            return Ok(());
        }
        self.x_save.copy_from(&self.x);
        let payload = self.attachment.free().copied();
        let target = self.capture.as_ref().map(|c| c.body);
        self.advance(h, torque)?;
        self.event_values(end, torque, true)?;
        if self.first_crossing().is_none() {
            self.t = end;
            std::mem::swap(&mut self.g_now, &mut self.g_trial);
            // Sliding contacts follow their slip velocity's turns.
            for (c, u) in self.constraints.contacts.iter_mut().zip(&self.constraints.slip_now) {
                if c.mode == ContactMode::Slide {
                    c.slip = *u;
                }
            }
            return Ok(());
        }
        let (mut lo, mut hi) = (0.0, h);
        while hi - lo > EVENT_TIME_TOL {
            let mid = 0.5 * (lo + hi);
            self.restore(&payload, &target);
            self.advance(mid, torque)?;
            self.event_values(self.t + mid, torque, true)?;
            if self.first_crossing().is_some() {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        self.restore(&payload, &target);
        self.advance(hi, torque)?;
        self.event_values(self.t + hi, torque, true)?;
        let which = self.first_crossing();
        self.t += hi;
        std::mem::swap(&mut self.g_now, &mut self.g_trial);
        match which {
            Some(k) => self.fire_state(k),
            None => Ok(()),
        }
    }

    /// Puts back the state saved at the start of a located step.
    fn restore(&mut self, payload: &Option<super::attachment::FreePayload>, target: &Option<super::attachment::FreePayload>) {
        self.x.copy_from(&self.x_save);
        if let (Some(p), Some(free)) = (payload, self.attachment.free_mut()) {
            *free = *p;
        }
        if let (Some(t), Some(c)) = (target, self.capture.as_mut()) {
            c.body = *t;
        }
    }

    /// The first event function that went from `> 0` (now) to `≤ 0` (trial).
    fn first_crossing(&self) -> Option<usize> {
        self.g_now.iter().zip(&self.g_trial).position(|(&a, &b)| a > 0.0 && b <= 0.0)
    }

    /// The dynamics at the current state, for the contact forces and lock torques.
    pub(super) fn evaluate<F: FnMut(f64, &State, &mut [f64])>(&mut self, torque: &mut F) -> Result<(), DynamicsError> {
        let n = self.robot.nq();
        let (model, data) = self.attachment.dynamics(&self.robot, &mut self.robot_data);
        set_pose(data, &self.x, &self.origin);
        if self.constraints.any_active() {
            derivative(&mut self.constraints, model, data, &mut self.stage, &mut self.tau, torque, self.t, &self.x, &mut self.dx, n, &self.origin)?;
        } else {
            for c in &mut self.constraints.contacts {
                c.force.fill(0.0);
                c.normal_force = 0.0;
            }
            self.constraints.lock_torque.fill(0.0);
        }
        Ok(())
    }

    /// The event functions (module docs) at the current state, at time `t`, into the trial
    /// buffer (`trial`) or the current one.
    pub(super) fn event_values<F: FnMut(f64, &State, &mut [f64])>(&mut self, t: f64, torque: &mut F, trial: bool) -> Result<(), DynamicsError> {
        let t_now = self.t;
        self.t = t;
        let r = self.evaluate(torque);
        self.t = t_now;
        r?;
        let n = self.robot.nq();
        let nc = self.constraints.contacts.len();
        let mut g = std::mem::take(if trial { &mut self.g_trial } else { &mut self.g_now });
        g.resize(2 * nc + 1, 1.0);
        for i in 0..nc {
            let (model, data) = self.attachment.dynamics(&self.robot, &mut self.robot_data);
            set_pose(data, &self.x, &self.origin);
            let c: &ContactState = &self.constraints.contacts[i];
            let (a, b) = match c.mode {
                ContactMode::Off => {
                    let (p, _) = self.constraints.point(model, data, joints(&self.x, n), velocity(&self.x, n), i)?;
                    (c.spec.normal.dot(&p) - c.spec.offset, 1.0)
                }
                ContactMode::Stick => (c.normal_force, c.spec.mu * c.normal_force - c.tangential(&c.force).norm()),
                ContactMode::Slide => {
                    let (_, v) = self.constraints.point(model, data, joints(&self.x, n), velocity(&self.x, n), i)?;
                    let c = &self.constraints.contacts[i];
                    (c.normal_force, c.tangential(&v).dot(&c.slip))
                }
            };
            g[2 * i] = a;
            g[2 * i + 1] = b;
        }
        g[2 * nc] = match self.capture.as_ref().map(|c| (c.spec.grasp, c.spec.frame, c.body.state(&self.origin).position)) {
            Some((Grasp::OnReach { distance }, frame, p_t)) => (p_t - self.hand_position(frame)?).norm() - distance,
            _ => 1.0,
        };
        if trial {
            self.g_trial = g;
        } else {
            self.g_now = g;
        }
        Ok(())
    }

    /// The robot's velocity `ν` now (allocates; at events only).
    pub(super) fn nu(&self) -> DVector<f64> {
        DVector::from_column_slice(velocity(&self.x, self.robot.nq()))
    }
}
