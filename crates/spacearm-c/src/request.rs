//! What a capability call asks ([`sa_request`]) and its flags (`SA_SET_*`, `SA_AXIS_*`,
//! `SA_IME_*`): checked into an [`Asked`] that borrows the caller's arrays, compared with the
//! request of the workspace kept in the data, and turned into a Rust [`CapabilityRequest`] only
//! when it differs (so a repeated request allocates nothing).

use std::ffi::{c_int, c_uint};

use nalgebra::DVector;
use spacearm_capability::{CapabilityRequest, CapabilitySet, CapabilityWorkspace, ImeVariant, Task, TaskAxes, TaskAxis, TorqueLimits};
use spacearm_model::{FrameId, Model};

use crate::buffers::input;
use crate::handles::frame_of;
use crate::payload::{payload_of, sa_payload};
use crate::status::{Failure, SA_ERR_ARGUMENT, fail, null};

/// `sa_request.set`: the Impedance Matching Ellipsoid (docs/theory.md §2.1, §4.5): the wrenches
/// [f; n] (N, N m) the hand can exert on the request's payload within the torque limits.
pub const SA_SET_IME: c_int = 0;
/// `sa_request.set`: the Dynamic Manipulability Ellipsoid (docs/theory.md §2.2): the hand
/// accelerations [a; alpha] (m/s^2, rad/s^2) with no payload (the IME's M_p -> 0 limit).
pub const SA_SET_DME: c_int = 1;
/// `sa_request.set`: the Manipulating-Force Ellipsoid (docs/theory.md §2.2, §4.5): the wrenches
/// (N, N m) on an immovable payload. Fixed base: Eq. 21 with the arm held static against
/// gravity; floating base: the IME's W -> infinity limit (M_p = K).
pub const SA_SET_MFE: c_int = 2;

/// Task axis bit of `sa_request.axes`: linear velocity / acceleration / force along world x.
pub const SA_AXIS_VX: c_uint = 1;
/// Task axis bit: along world y.
pub const SA_AXIS_VY: c_uint = 2;
/// Task axis bit: along world z.
pub const SA_AXIS_VZ: c_uint = 4;
/// Task axis bit: angular velocity / acceleration, or moment, about world x.
pub const SA_AXIS_WX: c_uint = 8;
/// Task axis bit: about world y.
pub const SA_AXIS_WY: c_uint = 16;
/// Task axis bit: about world z.
pub const SA_AXIS_WZ: c_uint = 32;
/// All six task axes (M = 6): `SA_AXIS_VX | ... | SA_AXIS_WZ`.
pub const SA_AXES_ALL: c_uint = 63;

/// IME variant (`sa_request.variant`, `sa_free_flying_ime`): the paper's inertia-weighted
/// inverse (Eq. 11).
pub const SA_IME_PAPER: c_int = 0;
/// IME variant: null-space accelerations chosen to minimize the torque (docs/theory.md §2.3);
/// contains the paper's set. The fixed-base MFE (a static hold) is the same for both variants.
pub const SA_IME_TORQUE_OPTIMAL: c_int = 1;

/// One capability question, filled by the caller and read during the call only (the library
/// copies what it keeps). The same request serves fixed and floating bases; zero-initialize it
/// and set what you need:
///
/// ```c
/// sa_request req = {0};
/// req.set = SA_SET_DME; req.frame = hand; req.axes = SA_AXIS_VX | SA_AXIS_VZ;
/// req.variant = SA_IME_PAPER;   /* torque_limits NULL: the model's; qd NULL: at rest */
/// ```
///
/// The task dimension M (the length of every result) is the number of bits set in `axes`.
/// Results live in the task axes, in the order vx vy vz wx wy wz whatever the order of the
/// bits, world-aligned at the origin of `frame`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct sa_request {
    /// SA_SET_IME, SA_SET_DME or SA_SET_MFE.
    pub set: c_int,
    /// The hand frame id (`sa_model_frame_id`).
    pub frame: usize,
    /// Task axes: a non-zero OR of SA_AXIS_* bits (SA_AXES_ALL for all six); 0 or bits above
    /// SA_AXES_ALL are SA_ERR_ARGUMENT.
    pub axes: c_uint,
    /// The payload (hand frame, `sa_payload`) for SA_SET_IME, required there; must be NULL for
    /// the DME and the MFE.
    pub payload: *const sa_payload,
    /// nq torque limits (N m, or N for a prismatic joint), finite, > 0 and each at least 1e-6
    /// times the largest (else SA_ERR_ARGUMENT, whatever the set); NULL (and
    /// `torque_limits_len` ignored) for the model's effort limits.
    pub torque_limits: *const f64,
    /// Length of `torque_limits` (nq).
    pub torque_limits_len: usize,
    /// SA_IME_PAPER or SA_IME_TORQUE_OPTIMAL (for every set).
    pub variant: c_int,
    /// Joint velocities (nq, rad/s or m/s) of a fixed-base IME or DME; NULL (and `qd_len`
    /// ignored) for rest. A non-NULL `qd` is SA_ERR_ARGUMENT for the MFE (a static hold) and on
    /// a floating base (at rest in orbit).
    pub qd: *const f64,
    /// Length of `qd` (nq).
    pub qd_len: usize,
}

/// A checked [`sa_request`], borrowing the caller's arrays: nothing allocated.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Asked<'a> {
    pub(crate) set: CapabilitySet,
    pub(crate) frame: FrameId,
    pub(crate) axes: TaskAxes,
    pub(crate) limits: Option<&'a [f64]>,
    pub(crate) variant: ImeVariant,
    pub(crate) qd: Option<&'a [f64]>,
}

/// The variant of the flag `v`; `name` is the argument's name in the message.
pub(crate) fn variant_of(name: &str, v: c_int) -> Result<ImeVariant, Failure> {
    match v {
        SA_IME_PAPER => Ok(ImeVariant::Paper),
        SA_IME_TORQUE_OPTIMAL => Ok(ImeVariant::TorqueOptimal),
        x => Err(fail(SA_ERR_ARGUMENT, format!("{name} must be SA_IME_PAPER (0) or SA_IME_TORQUE_OPTIMAL (1), got {x}"))),
    }
}

/// The task axes of the bit mask `mask` (bit i = axis i of vx vy vz wx wy wz).
fn axes_of(mask: c_uint) -> Result<TaskAxes, Failure> {
    if mask == 0 {
        return Err(fail(SA_ERR_ARGUMENT, "request.axes is 0: select at least one task axis (an OR of SA_AXIS_VX .. SA_AXIS_WZ, SA_AXES_ALL = 63)"));
    }
    if mask & !SA_AXES_ALL != 0 {
        return Err(fail(SA_ERR_ARGUMENT, format!("request.axes = {mask} has bits outside SA_AXES_ALL (63): only SA_AXIS_VX (1) .. SA_AXIS_WZ (32)")));
    }
    let mut chosen = [TaskAxis::Vx; 6];
    let mut m = 0;
    for axis in TaskAxis::ALL {
        if mask & (1 << axis.index()) != 0 {
            chosen[m] = axis;
            m += 1;
        }
    }
    Ok(TaskAxes::new(&chosen[..m])?)
}

/// The optional array `name` (torque limits, `qd`): `None` for NULL (its length ignored), else
/// `len` = nq finite doubles.
///
/// # Safety
/// `p` NULL or `len` readable doubles.
unsafe fn optional<'a>(name: &str, p: *const f64, len: usize, nq: usize) -> Result<Option<&'a [f64]>, Failure> {
    if p.is_null() {
        return Ok(None);
    }
    // SAFETY: forwarded to the caller.
    Ok(Some(unsafe { input(name, p, len, nq)? }))
}

impl<'a> Asked<'a> {
    /// Checks `r` against `model` as far as the C layer can (flags, frame, array lengths and
    /// finiteness, payload); the rest (torque limits > 0, `qd` where it applies) is checked by
    /// the Rust front door.
    ///
    /// # Safety
    /// `r`'s pointers must be NULL or point to their stated lengths (the `sa_request` contract).
    pub(crate) unsafe fn of(model: &Model, r: &'a sa_request) -> Result<Self, Failure> {
        let nq = model.nq();
        let frame = frame_of(model, r.frame).map_err(|e| fail(e.code, format!("request.frame: {}", e.message)))?;
        let axes = axes_of(r.axes)?;
        let set = match r.set {
            SA_SET_IME => {
                // SAFETY: NULL or a readable sa_payload (contract).
                let p = unsafe { r.payload.as_ref() }.ok_or_else(|| null("request.payload (SA_SET_IME needs a payload)"))?;
                CapabilitySet::Ime(payload_of(p).map_err(|e| fail(e.code, format!("request.{}", e.message)))?)
            }
            SA_SET_DME | SA_SET_MFE if !r.payload.is_null() => {
                let name = if r.set == SA_SET_DME { "the DME (accelerations with no payload)" } else { "the MFE (an immovable payload)" };
                return Err(fail(SA_ERR_ARGUMENT, format!("request.payload must be NULL for {name}: only SA_SET_IME carries a payload")));
            }
            SA_SET_DME => CapabilitySet::Dme,
            SA_SET_MFE => CapabilitySet::Mfe,
            x => return Err(fail(SA_ERR_ARGUMENT, format!("request.set must be SA_SET_IME (0), SA_SET_DME (1) or SA_SET_MFE (2), got {x}"))),
        };
        // SAFETY: the request's arrays are NULL or of their stated lengths (contract).
        let limits = unsafe { optional("request.torque_limits", r.torque_limits, r.torque_limits_len, nq)? };
        let variant = variant_of("request.variant", r.variant)?;
        // SAFETY: as above.
        let qd = unsafe { optional("request.qd", r.qd, r.qd_len, nq)? };
        Ok(Asked { set, frame, axes, limits, variant, qd })
    }

    /// The task dimension M.
    pub(crate) fn dim(&self) -> usize {
        self.axes.dim()
    }

    /// Whether `r` is this request (compared without allocating).
    fn is(&self, r: &CapabilityRequest) -> bool {
        let limits = match (&r.task.torque_limits, self.limits) {
            (TorqueLimits::FromModel, None) => true,
            (TorqueLimits::Given(given), Some(l)) => given.as_slice() == l,
            _ => false,
        };
        r.set == self.set && r.task.frame == self.frame && r.task.axes == self.axes && limits && r.variant == self.variant && r.qd.as_deref() == self.qd
    }

    /// The Rust request (copies the torque limits and `qd`).
    fn request(&self) -> CapabilityRequest {
        let limits = self.limits.map_or(TorqueLimits::FromModel, |l| TorqueLimits::Given(l.to_vec()));
        let request = CapabilityRequest::new(self.set, Task::new(self.frame).axes(self.axes).torque_limits(limits)).variant(self.variant);
        match self.qd {
            Some(qd) => request.qd(qd),
            None => request,
        }
    }
}

/// The data's workspace for `asked` on `model` (the data's model): kept as it is when the
/// request is the one it evaluates (no allocation), else given the new request by
/// `CapabilityWorkspace::set_request` (which keeps the buffers when the task — frame, axes,
/// torque limits — is the same), or made on the first call. On error the data keeps its old
/// workspace. Also sizes the data's direction buffer `direction` to M (allocating only when M
/// changes).
pub(crate) fn workspace<'d>(
    model: &Model,
    slot: &'d mut Option<CapabilityWorkspace>,
    direction: &mut DVector<f64>,
    asked: &Asked<'_>,
) -> Result<&'d mut CapabilityWorkspace, Failure> {
    let m = asked.dim();
    if direction.len() != m {
        *direction = DVector::zeros(m);
    }
    let ws = match slot.take() {
        Some(ws) if asked.is(ws.request()) => ws,
        Some(mut ws) => {
            if let Err(e) = ws.set_request(model, asked.request()) {
                *slot = Some(ws);
                return Err(e.into());
            }
            ws
        }
        None => CapabilityWorkspace::new(model, &asked.request())?,
    };
    Ok(slot.insert(ws))
}
