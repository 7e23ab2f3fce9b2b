//! What a capability evaluation is asked: [`CapabilityRequest`] — which set ([`CapabilitySet`]:
//! the IME with its payload, the DME or the MFE), the [`Task`] (frame, axes, torque limits), the
//! [`ImeVariant`] and, for a fixed base, the joint velocities `q̇`. One request serves fixed and
//! floating bases alike; [`crate::CapabilityWorkspace`] evaluates it (docs/theory.md §2, §4.5).
//!
//! The payload is described in the hand frame (docs/theory.md §4.3): `com = c_h`, `inertia = I_h`
//! in the axes of `task.frame`. At every posture it is rotated to world axes, `c = R c_h`,
//! `I_c = R I_h Rᵀ`, with `R` the hand rotation there.

use nalgebra::DVector;
use spacearm_dynamics::{DynamicsError, Payload};
use spacearm_model::Model;

use crate::error::{CapabilityError, Result};
use crate::model_task::{Task, torque_limits};
use crate::validate;
use crate::variant::ImeVariant;

/// Which torque-limited set to evaluate (docs/theory.md §2.1, §2.2, §4.5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CapabilitySet {
    /// The Impedance Matching Ellipsoid: the wrenches (N, N·m) the hand can exert on this payload
    /// (hand frame, docs/theory.md §4.3) within the torque limits.
    Ime(Payload),
    /// The Dynamic Manipulability Ellipsoid: hand accelerations (m/s², rad/s²) with no payload,
    /// the IME's `M_p → 0` limit.
    Dme,
    /// The Manipulating-Force Ellipsoid: wrenches (N, N·m) on an immovable payload. Fixed base:
    /// Eq. 21 with the arm held static against gravity; floating base: the IME's `W → ∞` limit
    /// (`M_p = K`, docs/theory.md §4.5).
    Mfe,
}

impl CapabilitySet {
    /// `"ime"`, `"dme"` or `"mfe"`.
    pub fn name(&self) -> &'static str {
        match self {
            CapabilitySet::Ime(_) => "ime",
            CapabilitySet::Dme => "dme",
            CapabilitySet::Mfe => "mfe",
        }
    }

    /// The IME's payload; `None` for the DME and the MFE.
    pub fn payload(&self) -> Option<&Payload> {
        match self {
            CapabilitySet::Ime(p) => Some(p),
            CapabilitySet::Dme | CapabilitySet::Mfe => None,
        }
    }
}

/// One capability question, for a fixed or a floating base: the set, the task, the variant and
/// (fixed base only) the joint velocities. Build it with [`CapabilityRequest::ime`],
/// [`CapabilityRequest::dme`] or [`CapabilityRequest::mfe`] and the builder methods; it is checked
/// against the model by [`CapabilityRequest::validate`] (and by
/// [`crate::CapabilityWorkspace::new`]), with errors naming the field at fault.
///
/// ```
/// use spacearm_capability::{CapabilityRequest, ImeVariant, Task, TaskAxes};
/// use spacearm_dynamics::Payload;
/// use spacearm_model::FrameId;
///
/// let task = Task::new(FrameId(3)).axes(TaskAxes::LINEAR);
/// let request = CapabilityRequest::ime(task, Payload::point_mass(2.0)?).variant(ImeVariant::TorqueOptimal).qd(vec![0.1, 0.0]);
/// assert_eq!(request.set.name(), "ime");
/// # Ok::<(), spacearm_dynamics::DynamicsError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct CapabilityRequest {
    /// Which set, with the IME's payload (hand frame).
    pub set: CapabilitySet,
    /// Frame, task axes and torque limits.
    pub task: Task,
    /// The paper's inverse (Eq. 11) or the torque-optimal null-space choice (docs/theory.md §2.3).
    pub variant: ImeVariant,
    /// Joint velocities `q̇` (rad/s or m/s, one per joint) of a fixed-base IME or DME; `None`: at
    /// rest. Must be `None` for the MFE (a static hold) and for a floating base (at rest in
    /// orbit).
    pub qd: Option<Vec<f64>>,
}

impl CapabilityRequest {
    /// `set` on `task`, the paper's variant, at rest.
    pub fn new(set: CapabilitySet, task: Task) -> Self {
        CapabilityRequest { set, task, variant: ImeVariant::Paper, qd: None }
    }

    /// The IME of `payload` (hand frame) on `task`.
    pub fn ime(task: Task, payload: Payload) -> Self {
        Self::new(CapabilitySet::Ime(payload), task)
    }

    /// The DME on `task`.
    pub fn dme(task: Task) -> Self {
        Self::new(CapabilitySet::Dme, task)
    }

    /// The MFE on `task`.
    pub fn mfe(task: Task) -> Self {
        Self::new(CapabilitySet::Mfe, task)
    }

    /// Sets the variant.
    pub fn variant(mut self, variant: ImeVariant) -> Self {
        self.variant = variant;
        self
    }

    /// Sets the joint velocities `q̇` (fixed-base IME and DME only).
    pub fn qd(mut self, qd: impl Into<Vec<f64>>) -> Self {
        self.qd = Some(qd.into());
        self
    }

    /// Checks the request against `model`: the frame exists, the torque limits (one finite,
    /// positive limit per joint, or effort limits in the model, each at least
    /// [`crate::TORQUE_LIMIT_RTOL`] times the largest), and `qd` (one finite entry per
    /// joint, and only where it applies). Errors name the field: `torque_limits`, `qd`, or the
    /// joint without an effort limit.
    pub fn validate(&self, model: &Model) -> Result<()> {
        self.checked_limits(model).map(|_| ())
    }

    /// [`CapabilityRequest::validate`], returning the resolved torque limits.
    pub(crate) fn checked_limits(&self, model: &Model) -> Result<DVector<f64>> {
        let frame = self.task.frame;
        if model.frame(frame).is_none() {
            return Err(CapabilityError::Dynamics(DynamicsError::BadFrameId(frame.0)));
        }
        let limits = torque_limits(model, &self.task.torque_limits)?;
        validate::torque_limits(&limits, model.nq())?;
        self.check_qd(model)?;
        Ok(limits)
    }

    /// The checks of `qd` alone (length, finite, and only where it applies).
    pub(crate) fn check_qd(&self, model: &Model) -> Result<()> {
        let n = model.nq();
        if let Some(qd) = &self.qd {
            let not_here =
                |why: &str| CapabilityError::Shape { argument: "qd", found: format!("of length {}", qd.len()), expected: format!("left out (None): {why}") };
            if model.is_floating() {
                return Err(not_here("the free-flying sets are at rest in orbit"));
            }
            if matches!(self.set, CapabilitySet::Mfe) {
                return Err(not_here("the MFE holds the arm static (q̇ = 0)"));
            }
            if qd.len() != n {
                return Err(CapabilityError::Shape {
                    argument: "qd",
                    found: format!("of length {}", qd.len()),
                    expected: format!("of length {n} (joint velocities, one per joint)"),
                });
            }
            if let Some(i) = qd.iter().position(|x| !x.is_finite()) {
                return Err(CapabilityError::NonFinite { argument: "qd", position: format!("index {i}"), value: qd[i] });
            }
        }
        Ok(())
    }
}
