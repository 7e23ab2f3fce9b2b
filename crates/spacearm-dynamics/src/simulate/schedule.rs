//! Adding contacts, locks and a capture to a [`Simulator`], and the timed events: a release, a
//! lock or unlock at a time, a grasp at a time.

use nalgebra::Vector3;
use spacearm_model::FrameId;

use super::attachment::{Attachment, FreePayload};
use super::constrained::Constraints;
use super::events::{Capture, Contact, ContactMode, EventKind, Grasp, JointLock, Trigger};
use super::{LockSchedule, PendingCapture, Simulator};
use crate::error::DynamicsError;
use crate::kinematics::frame_placement;
use crate::linalg::all_finite;

/// A contact point within this distance (m) of its plane at the start counts as touching.
pub(super) const TOUCH_TOL: f64 = 1e-9;

impl Simulator {
    /// The same simulator with point contacts `contacts` (docs/theory.md §6.2; replacing any
    /// given before). Contacts whose point is within 1e-9 m of (or below) its plane at the
    /// current state start touching; whether they stick, slide or leave is settled at the first
    /// step. Errors name the contact: a bad frame, a normal that is not a finite unit vector, a
    /// non-finite offset, `μ` negative or not finite ([`DynamicsError::BadEvent`]).
    pub fn with_contacts(mut self, contacts: &[Contact]) -> Result<Self, DynamicsError> {
        for (i, c) in contacts.iter().enumerate() {
            self.robot_data
                .check_frame(c.frame)
                .map_err(|_| DynamicsError::BadEvent { field: "frame", reason: format!("contact {i}: frame id {} is not a frame of this model", c.frame.0) })?;
            c.check(i)?;
        }
        let locked = std::mem::take(&mut self.constraints.locked);
        self.constraints = Constraints::new(&self.robot, contacts);
        self.constraints.locked = locked;
        let model = self.attachment.model(&self.robot).clone();
        self.constraints.retarget(&self.robot, &model)?;
        let n = self.robot.nq();
        for i in 0..contacts.len() {
            let (model, data) = self.attachment.dynamics(&self.robot, &mut self.robot_data);
            super::integrator::set_pose(data, &self.x, &self.origin);
            let frame = self.constraints.contacts[i].frame;
            let (p, v) = self.constraints.point(model, data, super::integrator::joints(&self.x, n), super::integrator::velocity(&self.x, n), i)?;
            let _ = frame;
            let c = &self.constraints.contacts[i].spec;
            // Touching and not moving away (one moving into the plane gets its impact at the
            // first step, one moving along it slides).
            if c.normal.dot(&p) - c.offset <= TOUCH_TOL && c.normal.dot(&v) <= 1e-9 {
                self.constraints.contacts[i].mode = ContactMode::Stick;
            }
        }
        self.g_now = vec![1.0; 2 * contacts.len() + 1];
        self.g_trial = self.g_now.clone();
        self.settled = false;
        self.check_lock_triggers(&self.locks.iter().map(|l| l.spec).collect::<Vec<_>>())?;
        Ok(self)
    }

    /// The same simulator with joint locks (docs/theory.md §6.3; added to any given before).
    /// Errors name the lock: a joint past the model's, a time not finite or negative, a
    /// lift-off trigger naming a contact that is not there (add contacts first), a capture
    /// trigger without a capture.
    pub fn with_locks(mut self, locks: &[JointLock]) -> Result<Self, DynamicsError> {
        self.check_lock_triggers(locks)?;
        for l in locks {
            if l.joint >= self.robot.nq() {
                return Err(DynamicsError::BadEvent {
                    field: "joint",
                    reason: format!("lock of joint index {}: the model has {} joints ({})", l.joint, self.robot.nq(), self.robot.joint_names().join(", ")),
                });
            }
            self.locks.push(LockSchedule { spec: *l, locked: false, unlocked: false });
        }
        Ok(self)
    }

    /// The same simulator with a target to capture (docs/theory.md §6.1): it flies free (under
    /// the model's gravity) until the grasp, then it is welded to `capture.frame`. Errors: a
    /// payload already attached, a bad frame, a target pose or twist not finite or a
    /// quaternion not unit, a grasp time or distance out of range ([`DynamicsError::BadEvent`]).
    pub fn with_capture(mut self, capture: Capture) -> Result<Self, DynamicsError> {
        let bad = |field: &'static str, reason: String| Err(DynamicsError::BadEvent { field, reason: format!("capture: {reason}") });
        if !matches!(self.attachment, Attachment::None) {
            return bad("payload", "the simulator already carries a payload; a capture welds the target on as its payload".into());
        }
        if self.robot_data.check_frame(capture.frame).is_err() {
            return bad("frame", format!("frame id {} is not a frame of this model", capture.frame.0));
        }
        let t = &capture.target;
        if !all_finite(t.position.as_slice()) || !all_finite(t.twist.as_slice()) || !all_finite(&t.orientation) {
            return bad(
                "target",
                format!("position {:?}, orientation {:?} or twist {:?} is not finite", t.position.as_slice(), t.orientation, t.twist.as_slice()),
            );
        }
        let qn = t.orientation.iter().map(|v| v * v).sum::<f64>().sqrt();
        if (qn - 1.0).abs() > 1e-9 {
            return bad("target", format!("orientation {:?} has norm {qn}, not 1 (within 1e-9)", t.orientation));
        }
        match capture.grasp {
            Grasp::At(tg) if !(tg.is_finite() && tg >= 0.0) => return bad("grasp", format!("time {tg} s; it must be finite and ≥ 0")),
            Grasp::OnReach { distance } if !(distance.is_finite() && distance > 0.0) => {
                return bad("grasp", format!("distance {distance} m; it must be finite and > 0"));
            }
            _ => {}
        }
        if let Some(tr) = capture.release_time
            && !(tr.is_finite() && tr >= 0.0)
        {
            return bad("release_time", format!("{tr} s; it must be finite and ≥ 0"));
        }
        let body = FreePayload::new(&t.body, &t.position, t.orientation, &t.twist, &self.origin);
        self.capture = Some(PendingCapture { spec: capture, body });
        let nc = self.constraints.contacts.len();
        self.g_now = vec![1.0; 2 * nc + 1];
        self.g_trial = self.g_now.clone();
        self.settled = false;
        Ok(self)
    }

    /// Every trigger of `locks` refers to something that exists.
    fn check_lock_triggers(&self, locks: &[JointLock]) -> Result<(), DynamicsError> {
        for l in locks {
            for trigger in std::iter::once(l.lock).chain(l.unlock) {
                let reason = match trigger {
                    Trigger::At(t) if !(t.is_finite() && t >= 0.0) => format!("joint {}: time {t} s; it must be finite and ≥ 0", l.joint),
                    Trigger::LiftOff(c) if c >= self.constraints.contacts.len() => {
                        format!("joint {}: lift-off of contact {c}, but there are {} contacts (add contacts first)", l.joint, self.constraints.contacts.len())
                    }
                    _ => continue,
                };
                return Err(DynamicsError::BadEvent { field: "trigger", reason });
            }
        }
        Ok(())
    }

    /// The earliest timed event after the current time (a release, a lock or unlock, a
    /// timed grasp), s.
    pub(super) fn next_timed(&self) -> Option<f64> {
        let snap = super::RELEASE_SNAP * self.dt;
        let after = |t: f64| (t > self.t + snap).then_some(t);
        let release = self.attachment.pending_release().and_then(after);
        let grasp = match self.capture.as_ref().map(|c| c.spec.grasp) {
            Some(Grasp::At(t)) => after(t),
            _ => None,
        };
        let locks = self.locks.iter().flat_map(|l| {
            let lock = match l.spec.lock {
                Trigger::At(t) if !l.locked => after(t),
                _ => None,
            };
            let unlock = match l.spec.unlock {
                Some(Trigger::At(t)) if !l.unlocked => after(t),
                _ => None,
            };
            lock.into_iter().chain(unlock)
        });
        release.into_iter().chain(grasp).chain(locks).min_by(f64::total_cmp)
    }

    /// Fires every timed event due at or before `until` (s): the grasp, locks, unlocks, the release.
    pub(super) fn fire_timed(&mut self, until: f64) -> Result<(), DynamicsError> {
        if let Some(Grasp::At(t)) = self.capture.as_ref().map(|c| c.spec.grasp)
            && t <= until
        {
            self.grasp()?;
        }
        for i in 0..self.locks.len() {
            let l = self.locks[i];
            if !l.locked && matches!(l.spec.lock, Trigger::At(t) if t <= until) {
                self.lock(i)?;
            }
            if l.locked && !l.unlocked && matches!(l.spec.unlock, Some(Trigger::At(t)) if t <= until) {
                self.unlock(i);
            }
        }
        if self.attachment.pending_release().is_some_and(|tr| tr <= until) {
            self.release();
        }
        Ok(())
    }

    /// Fires the locks and unlocks triggered by `kind` (a lift-off or the capture).
    pub(super) fn fire_triggered(&mut self, kind: EventKind) -> Result<(), DynamicsError> {
        let hit = |t: Trigger| match (t, kind) {
            (Trigger::LiftOff(c), EventKind::LiftOff(k)) => c == k,
            (Trigger::Capture, EventKind::Capture) => true,
            _ => false,
        };
        for i in 0..self.locks.len() {
            let l = self.locks[i];
            if !l.locked && hit(l.spec.lock) {
                self.lock(i)?;
            } else if l.locked && !l.unlocked && l.spec.unlock.is_some_and(hit) {
                self.unlock(i);
            }
        }
        Ok(())
    }

    /// The hand frame's origin in the world (the robot model; a capture is pending, so no
    /// payload is attached).
    pub(super) fn hand_position(&mut self, frame: FrameId) -> Result<Vector3<f64>, DynamicsError> {
        let n = self.robot.nq();
        super::integrator::set_pose(&mut self.robot_data, &self.x, &self.origin);
        Ok(frame_placement(&self.robot, &mut self.robot_data, super::integrator::joints(&self.x, n), frame)?.trans)
    }
}
