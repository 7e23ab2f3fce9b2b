//! The front door: [`CapabilityWorkspace`] evaluates a [`CapabilityRequest`] at postures `q`, for
//! a fixed or a floating base, with one method.
//!
//! Every set is an ellipsoid `{x : ‖A x + c‖ ≤ 1}` with `A = L⁻¹ Q`, `c = L⁻¹ b`
//! (docs/theory.md §2.1):
//!
//! ```text
//! fixed base     Q = Jᵀ (I + Λ M_p⁻¹),   b = C + G − Jᵀ Λ (J̇q̇ − a_grav)     (§2, Eq. 10)
//! floating base  Q* = J*ᵀ (I + Λ* (W·S)⁻¹),  b = 0 (at rest in orbit)       (§4.5, Eqs. 32–35)
//! ```
//!
//! with the DME (`M_p → 0`) and the MFE (`M_p → ∞`; in orbit `W·S → K`) as limits (§2.2, §4.5),
//! and the torque-optimal variant projecting `(A, c)` off the null-space torques (§2.3).
//!
//! Both bases run the allocation-free kernel of [`ImeWorkspace`] (nothing allocated per
//! evaluation after the first, ellipsoids and polytopes):
//!
//! - Floating base: `J*`, `H*` and `M_p = W·S` (or `K`), no bias.
//! - Fixed base: `J`, `M`, the bias `b` from `C + G` at the request's `q̇`, `J̇q̇` and the data's
//!   gravity (`Jᵀ Λ v` from the kernel's factors, `Λ` never formed), and `M_p` from the
//!   hand-frame payload rotated at each posture. The fixed-base MFE is the static Eq. 21 with
//!   the bias `G(q)` for both variants ([`crate::fixed_base::mfe_at`] says why).
//!
//! The generic path ([`crate::fixed_base`]: [`crate::fixed_base::ime_terms`] then [`crate::ime()`],
//! [`crate::dme()`] or [`crate::mfe()`]; [`crate::free_flying`]) is the independent reference:
//! [`CapabilityWorkspace::evaluate_polytope`] runs it, and `tests/fixed_kernel.rs`,
//! `tests/front_door.rs` and `tests/polytope_kernel.rs` compare the kernel with it.
//!
//! Batches of postures: [`CapabilityWorkspace::evaluate_batch`] and
//! [`CapabilityWorkspace::evaluate_batch_into`] ([`crate::batch`]).

use spacearm_dynamics::Data;
use spacearm_model::Model;

use crate::ellipsoid::Ellipsoid;
use crate::error::Result;
use crate::polytope::Polytope;
use crate::request::{CapabilityRequest, CapabilitySet};
use crate::workspace::ImeWorkspace;
use crate::{fixed_base, free_flying};

/// Evaluates one [`CapabilityRequest`] on one model at any number of postures: make it once
/// ([`CapabilityWorkspace::new`], which validates the request), then
/// [`CapabilityWorkspace::evaluate`] per posture. One per thread, like [`Data`]; clone it for
/// more threads (the batch functions do).
///
/// ```
/// use nalgebra::DVector;
/// use spacearm_capability::{CapabilityRequest, CapabilityWorkspace, Task, TaskAxes, TorqueLimits};
/// use spacearm_dynamics::{ModelData, Payload};
/// use spacearm_model::{Base, JointSpec, LinkSpec, Inertia, Model, ModelDescription, Placement};
/// use nalgebra::Vector3;
///
/// // A planar 2R arm, 1 kg rods of 1 m, hand at the tip; no gravity (the paper's figures).
/// let rod = || Inertia::rod(1.0, 1.0, Vector3::x());
/// let model = ModelDescription::new("2r")
///     .link(LinkSpec::new("ground"))
///     .link(LinkSpec::new("l1").with_inertia(rod()))
///     .link(LinkSpec::new("l2").with_inertia(rod()))
///     .link(LinkSpec::new("hand"))
///     .joint(JointSpec::revolute("j1", "ground", "l1", [0.0, -1.0, 0.0]))
///     .joint(JointSpec::revolute("j2", "l1", "l2", [0.0, -1.0, 0.0]).origin(Placement::translation([1.0, 0.0, 0.0])))
///     .joint(JointSpec::fixed("tip", "l2", "hand").origin(Placement::translation([1.0, 0.0, 0.0])))
///     .build(Base::Fixed)?;
/// let mut model = model;
/// model.set_gravity(Vector3::zeros())?;
/// let mut data = model.data();
/// let task = Task::new(model.frame_id("hand")?)
///     .axes(TaskAxes::from_names(&["vx", "vz"])?)
///     .torque_limits(TorqueLimits::Given(vec![10.0, 10.0]));
/// let mut ws = CapabilityWorkspace::new(&model, &CapabilityRequest::ime(task, Payload::point_mass(1.0)?))?;
/// let e = ws.evaluate(&model, &mut data, &[0.8, 1.2])?;
/// let up = e.length_along(&DVector::from_vec(vec![0.0, 1.0]))?; // N
/// assert!(up > 0.0 && up.is_finite());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct CapabilityWorkspace {
    request: CapabilityRequest,
    kernel: Kernel,
}

/// How a request is evaluated on the model it was made for.
#[derive(Debug, Clone)]
enum Kernel {
    /// Floating base: the allocation-free kernel.
    FreeFlying(Box<ImeWorkspace>),
    /// Fixed base: the same kernel with the bias, and `q̇` (zeros at rest).
    Fixed { qd: Vec<f64>, ws: Box<ImeWorkspace> },
}

impl CapabilityWorkspace {
    /// The workspace for `request` on `model`, after [`CapabilityRequest::validate`] (errors name
    /// the field at fault). Either base gets the allocation-free kernel ([`ImeWorkspace`]).
    pub fn new(model: &Model, request: &CapabilityRequest) -> Result<Self> {
        let kernel = Self::kernel_for(model, request)?;
        Ok(CapabilityWorkspace { request: request.clone(), kernel })
    }

    fn kernel_for(model: &Model, request: &CapabilityRequest) -> Result<Kernel> {
        request.validate(model)?;
        Ok(if model.is_floating() {
            Kernel::FreeFlying(Box::new(ImeWorkspace::new(model, &request.task)?))
        } else {
            let qd = request.qd.clone().unwrap_or_else(|| vec![0.0; model.nq()]);
            Kernel::Fixed { qd, ws: Box::new(ImeWorkspace::new(model, &request.task)?) }
        })
    }

    /// Replaces the request (validated as in [`CapabilityWorkspace::new`]; on error the
    /// workspace keeps the old one). `model` must be the model the workspace was made for. A
    /// request with the same task keeps the kernel and its buffers (the task was validated
    /// already; only `qd` is checked): changing only the set, the payload, the variant or (fixed
    /// base) `qd` allocates nothing.
    pub fn set_request(&mut self, model: &Model, request: CapabilityRequest) -> Result<()> {
        let same_task = request.task == self.request.task;
        match &mut self.kernel {
            Kernel::FreeFlying(ws) if model.is_floating() && ws.task() == &request.task => request.check_qd(model)?,
            Kernel::Fixed { qd, ws } if !model.is_floating() && same_task && ws.task() == &request.task && qd.len() == model.nq() => {
                request.check_qd(model)?;
                match &request.qd {
                    Some(v) => qd.copy_from_slice(v),
                    None => qd.fill(0.0),
                }
            }
            _ => self.kernel = Self::kernel_for(model, &request)?,
        }
        self.request = request;
        Ok(())
    }

    /// The request this workspace evaluates.
    pub fn request(&self) -> &CapabilityRequest {
        &self.request
    }

    /// The task dimension `M` of every result.
    pub fn dim(&self) -> usize {
        self.request.task.axes.dim()
    }

    /// The last result ([`CapabilityWorkspace::evaluate`]); an `M`-dimensional placeholder
    /// before the first.
    pub fn ellipsoid(&self) -> &Ellipsoid {
        match &self.kernel {
            Kernel::FreeFlying(ws) | Kernel::Fixed { ws, .. } => ws.ellipsoid(),
        }
    }

    /// The requested set at joint positions `q` (nq), with the base pose and gravity of `data`
    /// (a fixed base's bias uses `data`'s gravity and the request's `q̇`; a floating base is at
    /// rest in orbit). `model` must be the model the workspace was made for.
    ///
    /// Allocates nothing after the first call (same model and request; a fixed-base MFE with more
    /// task axes than joints excepted). Errors: bad `q` or data
    /// ([`crate::CapabilityError::Dynamics`]), a singular posture
    /// ([`crate::CapabilityError::SingularJacobian`]), a payload with no inertia on a task axis
    /// (`NotPositiveDefinite` naming `payload`), a model of the other base type.
    pub fn evaluate(&mut self, model: &Model, data: &mut Data, q: &[f64]) -> Result<&Ellipsoid> {
        let request = &self.request;
        match &mut self.kernel {
            Kernel::FreeFlying(ws) => match &request.set {
                // The payload is in the hand frame; the kernel rotates it at q (docs/theory.md §4.3).
                CapabilitySet::Ime(payload) => ws.ime(model, data, q, payload, request.variant),
                CapabilitySet::Dme => ws.dme(model, data, q, request.variant),
                CapabilitySet::Mfe => ws.mfe(model, data, q, request.variant),
            },
            Kernel::Fixed { qd, ws } => ws.fixed_ellipsoid(model, data, q, qd, &request.set, request.variant),
        }
    }

    /// The requested set's exact polytope at `q` (docs/theory.md §7): over the torque box instead
    /// of the ball — the box section of the paper's torque map ([`crate::ImeVariant::Paper`]) or
    /// the forward zonotope ([`crate::ImeVariant::TorqueOptimal`]; [`mod@crate::polytope_sets`]).
    /// It contains [`CapabilityWorkspace::evaluate`]'s ellipsoid of the same request and lies in
    /// `√N` times it. Same inputs and errors as [`CapabilityWorkspace::evaluate`], plus
    /// [`crate::CapabilityError::PolytopeTooLarge`] for more than
    /// [`crate::polytope::SUBSET_LIMIT`] row subsets. By the generic path ([`crate::fixed_base::polytope_at`],
    /// [`crate::free_flying::polytope_at`]), the reference of [`CapabilityWorkspace::evaluate_polytope_into`];
    /// allocates.
    pub fn evaluate_polytope(&self, model: &Model, data: &mut Data, q: &[f64]) -> Result<Polytope> {
        let request = &self.request;
        match &self.kernel {
            Kernel::FreeFlying(_) => free_flying::polytope_at(model, data, q, &request.task, &request.set, request.variant),
            Kernel::Fixed { qd, .. } => fixed_base::polytope_at(model, data, q, qd, &request.task, &request.set, request.variant),
        }
    }

    /// [`CapabilityWorkspace::evaluate_polytope`] into the workspace (the result lives until the
    /// next call), by the kernel of [`CapabilityWorkspace::evaluate`] ([`ImeWorkspace::ime_polytope`]:
    /// the torque map and the zonotope's generators from its factors; on a fixed base with the
    /// bias `b` and the zonotope's centre `−B⁻¹ Q_Gᵀ L_M⁻¹ b`), allocation-free after the first
    /// call unless the polytope is degenerate enough for its vertex checks; the same set as the
    /// generic path to rounding (`tests/polytope_kernel.rs`, `tests/fixed_kernel.rs`).
    pub fn evaluate_polytope_into(&mut self, model: &Model, data: &mut Data, q: &[f64]) -> Result<&Polytope> {
        let request = &self.request;
        match &mut self.kernel {
            Kernel::FreeFlying(ws) => match &request.set {
                CapabilitySet::Ime(payload) => ws.ime_polytope(model, data, q, payload, request.variant),
                CapabilitySet::Dme => ws.dme_polytope(model, data, q, request.variant),
                CapabilitySet::Mfe => ws.mfe_polytope(model, data, q, request.variant),
            },
            Kernel::Fixed { qd, ws } => ws.fixed_polytope(model, data, q, qd, &request.set, request.variant),
        }
    }
}
