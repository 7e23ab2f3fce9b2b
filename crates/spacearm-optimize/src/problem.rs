//! Inner problems built from a model at a posture (docs/theory.md §5): release/capture of a payload held
//! rigidly at a hand frame, from rest, free-flying (`A = S J*`, `H = H*`, `τ₀ = J*ᵀ W V̇_h`,
//! Eqs. 30–32) or fixed-base (`A = J`, `H = M`, `τ₀ = G + Jᵀ W (V̇_h − a_grav)`, Eqs. 5–7).

use nalgebra::{Cholesky, DMatrix, DVector, Matrix3, Matrix3xX, Matrix6, Vector3, Vector6};
use spacearm_capability::TaskAxes;
use spacearm_dynamics::{Data, DynamicsError, Payload, crba, frame_jacobian, frame_placement, free_flying_terms, gravity_torques};
use spacearm_model::{FrameId, Model};

use crate::error::{OptimizeError, Result, check_finite};
use crate::inner::{BaseAccelBound, TorqueProblem};

/// What the hand must do with the payload, and within which limits.
#[derive(Debug, Clone, PartialEq)]
pub struct HandTask {
    /// The hand frame holding the payload.
    pub frame: FrameId,
    /// The payload, CoM offset and rotational inertia in the HAND frame (it turns with the hand
    /// as the posture changes).
    pub payload: Payload,
    /// Commanded hand (= payload) spatial acceleration `V̇_h`, world axes, m/s² and rad/s².
    pub accel: Vector6<f64>,
    /// Torque limits `τ^lim` (N·m), model joint order.
    pub limits: Vec<f64>,
    /// Optional bound on the base's angular acceleration, rad/s² (free-flying only).
    pub base_accel_bound: Option<f64>,
    /// The components of `V̇_h` that are commanded (default all six). A subset is exact when the
    /// payload has no inertia on the free axes (a point mass on `[vx, vy, vz]`); otherwise the
    /// free components of the hand's acceleration are left to the optimizer.
    pub axes: TaskAxes,
}

impl HandTask {
    /// A task with the model's effort limits; errors naming a joint without one.
    pub fn new(model: &Model, frame: FrameId, payload: Payload, accel: [f64; 6]) -> Result<Self> {
        let task = Self::new_unchecked(model, frame, payload, accel)?;
        task.check_limits(model, false)?;
        Ok(task)
    }

    /// [`HandTask::new`] without checking the limits (to replace them first).
    pub(crate) fn new_unchecked(model: &Model, frame: FrameId, payload: Payload, accel: [f64; 6]) -> Result<Self> {
        check_finite("accel", &accel)?;
        if frame.0 >= model.frames().len() {
            return Err(spacearm_dynamics::DynamicsError::BadFrameId(frame.0).into());
        }
        let limits = model.bodies().iter().map(|b| b.joint.limits.effort).collect();
        Ok(HandTask { frame, payload, accel: Vector6::from_column_slice(&accel), limits, base_accel_bound: None, axes: TaskAxes::ALL })
    }

    /// Every limit finite and > 0, one per joint; errors name the joint, and (`given`: the
    /// caller's limits, not the model's) the entry of `torque_limits`.
    pub(crate) fn check_limits(&self, model: &Model, given: bool) -> Result<()> {
        if self.limits.len() != model.nq() {
            return Err(OptimizeError::Shape {
                argument: "limits",
                found: format!("of length {}", self.limits.len()),
                expected: format!("of length {} (joints)", model.nq()),
            });
        }
        for (index, (b, &e)) in model.bodies().iter().zip(&self.limits).enumerate() {
            if !(e.is_finite() && e > 0.0) {
                let joint = b.joint.name.clone();
                return Err(if given {
                    spacearm_capability::CapabilityError::GivenTorqueLimit { index, joint, value: e }
                } else {
                    spacearm_capability::CapabilityError::MissingEffortLimit { joint, value: e }
                }
                .into());
            }
        }
        Ok(())
    }

    /// Replaces the torque limits `τ^lim` (N·m or N, one per joint in model order); checked when
    /// the inner problem is built and solved.
    pub fn with_limits(mut self, limits: Vec<f64>) -> Self {
        self.limits = limits;
        self
    }

    /// Commands only these components of `accel` (see [`HandTask::axes`]).
    pub fn with_axes(mut self, axes: TaskAxes) -> Self {
        self.axes = axes;
        self
    }

    /// Bounds the base's angular acceleration by `bound`, rad/s² (free-flying only: with a
    /// fixed base [`torque_problem`] fails with [`OptimizeError::NotApplicable`]).
    pub fn with_base_accel_bound(mut self, bound: f64) -> Self {
        self.base_accel_bound = Some(bound);
        self
    }
}

/// The payload's spatial inertia `W` (world axes, about the hand point) at posture `q`: the
/// hand-frame payload rotated with the hand (docs/theory.md §4.3).
pub fn payload_inertia_at(model: &Model, data: &mut Data, q: &[f64], task: &HandTask) -> Result<Matrix6<f64>> {
    let r = frame_placement(model, data, q, task.frame)?.rot;
    Ok(task.payload.spatial_inertia_world(&r))
}

fn dm(m: &nalgebra::Matrix6xX<f64>) -> DMatrix<f64> {
    DMatrix::from_column_slice(6, m.ncols(), m.as_slice())
}

/// The inner problem of `task` at posture `q` (base pose from `data`).
pub fn torque_problem(model: &Model, data: &mut Data, q: &[f64], task: &HandTask) -> Result<TorqueProblem> {
    Ok(torque_problem_parts(model, data, q, task)?.0)
}

/// The free-flying terms an inner problem was built from, `J*`, `K` and `W` at its posture:
/// the outer problem's `σ_min(J*)` and exact derivatives at the same posture reuse them
/// instead of computing them again ([`crate::gradient::local_from`]).
#[derive(Debug, Clone)]
pub(crate) struct FreeFlyingParts {
    pub(crate) j_star: nalgebra::Matrix6xX<f64>,
    pub(crate) k: Matrix6<f64>,
    pub(crate) w: Matrix6<f64>,
}

impl FreeFlyingParts {
    /// No terms yet (`J*` takes its size when first written).
    pub(crate) fn empty() -> Self {
        FreeFlyingParts { j_star: nalgebra::Matrix6xX::zeros(0), k: Matrix6::zeros(), w: Matrix6::zeros() }
    }
}

/// [`torque_problem`] with the free-flying terms it was built from (`None` on a fixed base).
pub(crate) fn torque_problem_parts(model: &Model, data: &mut Data, q: &[f64], task: &HandTask) -> Result<(TorqueProblem, Option<FreeFlyingParts>)> {
    let mut p = TorqueProblem::empty();
    if !model.is_floating() {
        fixed_base_problem(model, data, q, task, &mut p)?;
        return Ok((p, None));
    }
    let mut parts = FreeFlyingParts::empty();
    free_flying_problem_into(model, data, q, task, &mut p, &mut parts)?;
    Ok((p, Some(parts)))
}

/// The limits' length against the model's joints.
fn check_limits_len(model: &Model, task: &HandTask) -> Result<()> {
    if task.limits.len() != model.nq() {
        return Err(OptimizeError::Shape {
            argument: "limits",
            found: format!("of length {}", task.limits.len()),
            expected: format!("of length {} (joints)", model.nq()),
        });
    }
    Ok(())
}

/// The fixed-base inner problem of `task` at `q` into `p` (allocated anew).
pub(crate) fn fixed_base_problem(model: &Model, data: &mut Data, q: &[f64], task: &HandTask, p: &mut TorqueProblem) -> Result<()> {
    check_limits_len(model, task)?;
    let w = payload_inertia_at(model, data, q, task)?;
    if task.base_accel_bound.is_some() {
        return Err(OptimizeError::NotApplicable { argument: "base_accel_bound", reason: "a fixed base does not move" });
    }
    // Eqs. 5–7 at rest: τ = M q̈ + G + Jᵀ W (V̇_h − a_grav), V̇_h = J q̈.
    let g = model.gravity();
    let f = w * (task.accel - Vector6::new(g.x, g.y, g.z, 0.0, 0.0, 0.0));
    let h = crba(model, data, q)?.clone();
    let gq = DVector::from_column_slice(gravity_torques(model, data, q)?.as_slice());
    let j = dm(frame_jacobian(model, data, q, task.frame)?);
    let tau0 = gq + j.transpose() * DVector::from_column_slice(f.as_slice());
    *p = TorqueProblem {
        a: task.axes.select_rows(&j)?,
        b: task.axes.select(&task.accel),
        h,
        tau0,
        limits: DVector::from_column_slice(&task.limits),
        base_accel: None,
    };
    Ok(())
}

/// The free-flying inner problem of `task` at `q` into `p` and the terms it was built from into
/// `parts`, in their buffers: no allocation once they have the shapes of this model and task
/// (all six task axes, no base bound; otherwise `A`, `b` and the bound are allocated anew). The
/// pool's evaluations ([`crate::objective::PoolWork`]) reuse one `p` and `parts`.
pub(crate) fn free_flying_problem_into(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    task: &HandTask,
    p: &mut TorqueProblem,
    parts: &mut FreeFlyingParts,
) -> Result<()> {
    check_limits_len(model, task)?;
    let n = model.nq();
    // `J*`, `H*`, `K` and the hand rotation: the `H*` factorization of `free_flying` is not
    // needed here. Then `W` at this posture and `F_h` (Eq. 29, at rest).
    {
        let ff = free_flying_terms(model, data, q, task.frame)?;
        crate::matvec::copy_into(&mut parts.j_star, &ff.j_star);
        crate::matvec::copy_into(&mut p.h, &ff.h_star);
        parts.k = ff.k;
        parts.w = task.payload.spatial_inertia_world(&ff.hand_rotation);
    }
    let (j_star, k, w) = (&parts.j_star, parts.k, parts.w);
    let f_h = w * task.accel;
    p.base_accel = match task.base_accel_bound {
        None => None,
        Some(bound) => Some(base_angular_accel(model, data, q, task, &f_h, bound)?),
    };
    // `S = (K + W)⁻¹ K` (Eq. 30; `W` comes from a validated payload, so the checks of
    // `s_matrix` are skipped).
    let s = Cholesky::new(k + w)
        .ok_or(DynamicsError::NotPositiveDefinite {
            what: "K + W",
            pivot: 0,
            value: 0.0,
            hint: "K (the locked robot at the hand) must be positive definite and W positive semidefinite",
        })?
        .solve(&k);
    let all = task.axes == TaskAxes::ALL;
    let a = |r: usize, c: usize| (0..6).map(|i| s[(r, i)] * j_star[(i, c)]).sum::<f64>(); // Eq. 30
    if !all {
        p.a = task.axes.select_rows(&DMatrix::from_fn(6, n, a))?;
        p.b = task.axes.select(&task.accel);
    } else if p.a.shape() == (6, n) && p.b.len() == 6 {
        for c in 0..n {
            for r in 0..6 {
                p.a[(r, c)] = a(r, c);
            }
        }
        p.b.as_mut_slice().copy_from_slice(task.accel.as_slice());
    } else {
        p.a = DMatrix::from_fn(6, n, a);
        p.b = DVector::from_column_slice(task.accel.as_slice());
    }
    let tau0 = |c: usize| (0..6).map(|i| j_star[(i, c)] * f_h[i]).sum::<f64>(); // Eq. 32
    if p.tau0.len() == n {
        for c in 0..n {
            p.tau0[c] = tau0(c);
        }
    } else {
        p.tau0 = DVector::from_fn(n, |c, _| tau0(c));
    }
    if p.limits.len() == n {
        p.limits.as_mut_slice().copy_from_slice(&task.limits);
    } else {
        p.limits = DVector::from_column_slice(&task.limits);
    }
    Ok(())
}

/// The base's angular acceleration (world) at rest as `C φ̈ + d`: the base rows of
/// `H ν̇ + J_hᵀ F_h = [0; τ]` give `V̇_b = −H_b⁻¹ (H_bm φ̈ + J_bᵀ F_h)` (base frame).
fn base_angular_accel(model: &Model, data: &mut Data, q: &[f64], task: &HandTask, f_h: &Vector6<f64>, bound: f64) -> Result<BaseAccelBound> {
    let n = model.nq();
    let h = crba(model, data, q)?.clone();
    let j = dm(frame_jacobian(model, data, q, task.frame)?);
    let hb = h.view((0, 0), (6, 6)).into_owned();
    let chol = hb.cholesky().ok_or(DynamicsError::NotPositiveDefinite {
        what: "the base block H_b of the mass matrix",
        pivot: 0,
        value: 0.0,
        hint: "the robot needs mass and a locked inertia about its CoM that is not singular",
    })?;
    let hbm = h.view((0, 6), (6, n)).into_owned();
    let jb_f = j.view((0, 0), (6, 6)).transpose() * DVector::from_column_slice(f_h.as_slice());
    let x = chol.solve(&hbm);
    let y = chol.solve(&jb_f);
    let rb: Matrix3<f64> = data.base_pose().rot;
    let c = Matrix3xX::from_fn(n, |r, col| -(0..3).map(|k| rb[(r, k)] * x[(3 + k, col)]).sum::<f64>());
    let d = -(rb * Vector3::new(y[3], y[4], y[5]));
    Ok(BaseAccelBound { c, d, bound })
}
