//! Classical RK4 on the robot's state with its base on SE(3): the state vector
//! `x = [p_b − o (3), Q_b xyzw (4), q (n), V_b (6), q̇ (n)]`, where `o` is the base position at
//! the start of the simulation (the `origin` of these functions): the integrator adds
//! displacements of millimetres to a vector of metres, not to one of 7e6 m in orbit, so the base
//! position carries no rounding of the orbit radius from step to step, its time derivative (docs/theory.md §4: ABA plus the
//! base kinematics `ṗ_b = R_b v`, `Q̇_b = ½ Q_b ⊗ (0, ω)`) and the step, which renormalizes `Q_b`.

use nalgebra::{DVector, Matrix3, Quaternion, UnitQuaternion, Vector3};
use spacearm_model::Model;

use super::constrained::Constraints;
use super::state::State;
use crate::aba::aba;
use crate::data::Data;
use crate::error::DynamicsError;
use crate::spatial::Se3;

/// Offsets in `x`: `ν = [V_b; q̇]` is its contiguous tail, as [`aba`](fn@crate::aba) wants it.
pub(super) const P: usize = 0;
pub(super) const QUAT: usize = 3;
pub(super) const JOINTS: usize = 7;

/// `x` of `s` for `n` joints, relative to `origin` (allocates; once, in
/// [`Simulator::new`](super::Simulator::new)).
pub(super) fn pack(s: &State, n: usize, origin: &Vector3<f64>) -> DVector<f64> {
    let mut x = DVector::zeros(JOINTS + 2 * n + 6);
    x.fixed_rows_mut::<3>(P).copy_from(&(s.base_position - origin));
    x.fixed_rows_mut::<4>(QUAT).copy_from_slice(&s.base_orientation);
    x.rows_mut(JOINTS, n).copy_from(&s.q);
    x.fixed_rows_mut::<6>(JOINTS + n).copy_from(&s.base_twist);
    x.rows_mut(JOINTS + n + 6, n).copy_from(&s.qd);
    x
}

/// Copies `x` (relative to `origin`) into `s` with the quaternion divided by `norm`.
pub(super) fn unpack(s: &mut State, x: &DVector<f64>, n: usize, norm: f64, origin: &Vector3<f64>) {
    s.base_position = base_position(x, origin);
    for k in 0..4 {
        s.base_orientation[k] = x[QUAT + k] / norm;
    }
    s.q.copy_from(&x.rows(JOINTS, n));
    s.base_twist.copy_from(&x.fixed_rows::<6>(JOINTS + n));
    s.qd.copy_from(&x.rows(JOINTS + n + 6, n));
}

/// `Q̇ = ½ Q ⊗ (0, ω)` with `ω` in body axes: the kinematics of a unit quaternion (world from
/// body), linear in `Q`, so it keeps `|Q|` in exact arithmetic.
pub(super) fn quaternion_rate(q: &Quaternion<f64>, w: Vector3<f64>) -> Quaternion<f64> {
    q * Quaternion::from_imag(w) * 0.5
}

/// `Q_b` of `x` as stored (an RK4 stage's is not unit) and the rotation `R_b` of its
/// normalization.
fn base_rotation(x: &DVector<f64>) -> (Quaternion<f64>, Matrix3<f64>) {
    let raw = Quaternion::new(x[QUAT + 3], x[QUAT], x[QUAT + 1], x[QUAT + 2]);
    let unit = UnitQuaternion::new_normalize(raw);
    (raw, *unit.to_rotation_matrix().matrix())
}

/// The absolute base position of `x` (relative to `origin`).
pub(super) fn base_position(x: &DVector<f64>, origin: &Vector3<f64>) -> Vector3<f64> {
    origin + x.fixed_rows::<3>(P)
}

/// Sets `data`'s base pose to `x`'s (normalized quaternion; `x` relative to `origin`). The
/// dynamics do not depend on the translation (see [`Data`]); it only places reported positions.
pub(super) fn set_pose(data: &mut Data, x: &DVector<f64>, origin: &Vector3<f64>) {
    let (raw, rot) = base_rotation(x);
    let q = raw / raw.norm();
    data.set_base_pose_checked(Se3 { rot, trans: base_position(x, origin) }, [q.i, q.j, q.k, q.w]);
}

/// The robot's joint positions `q` in `x`.
pub(super) fn joints(x: &DVector<f64>, n: usize) -> &[f64] {
    &x.as_slice()[JOINTS..JOINTS + n]
}

/// The robot's generalized velocity `ν = [V_b; q̇]` in `x`.
pub(super) fn velocity(x: &DVector<f64>, n: usize) -> &[f64] {
    &x.as_slice()[JOINTS + n..JOINTS + 2 * n + 6]
}

/// The buffers of [`Rk4::step`], allocated once.
#[derive(Debug, Clone)]
pub(super) struct Rk4 {
    x0: DVector<f64>,
    xs: DVector<f64>,
    k: [DVector<f64>; 4],
}

impl Rk4 {
    /// Buffers for a state of length `len`.
    pub(super) fn new(len: usize) -> Self {
        let zeros = DVector::zeros(len);
        Rk4 { x0: zeros.clone(), xs: zeros.clone(), k: [zeros.clone(), zeros.clone(), zeros.clone(), zeros] }
    }

    /// One classical RK4 step of length `h` from time `t`: `x ← x + h/6 (k₁ + 2k₂ + 2k₃ + k₄)`
    /// with `f(t, x, ẋ)` filling `ẋ`, then `|Q_b| = 1`. `x` changes only if every stage succeeds.
    pub(super) fn step<F>(&mut self, x: &mut DVector<f64>, t: f64, h: f64, mut f: F) -> Result<(), DynamicsError>
    where
        F: FnMut(f64, &DVector<f64>, &mut DVector<f64>) -> Result<(), DynamicsError>,
    {
        let Rk4 { x0, xs, k } = self;
        x0.copy_from(x);
        f(t, x0, &mut k[0])?;
        xs.copy_from(x0);
        xs.axpy(0.5 * h, &k[0], 1.0);
        f(t + 0.5 * h, xs, &mut k[1])?;
        xs.copy_from(x0);
        xs.axpy(0.5 * h, &k[1], 1.0);
        f(t + 0.5 * h, xs, &mut k[2])?;
        xs.copy_from(x0);
        xs.axpy(h, &k[2], 1.0);
        f(t + h, xs, &mut k[3])?;
        for i in 0..xs.len() {
            xs[i] = x0[i] + h / 6.0 * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]);
        }
        check_finite_state(xs, t)?;
        x.copy_from(xs);
        let mut quat = x.fixed_rows_mut::<4>(QUAT);
        let norm = quat.norm();
        quat /= norm;
        Ok(())
    }
}

/// Errors with [`DynamicsError::Diverged`] at time `t` unless every entry of `x` is finite.
pub(super) fn check_finite_state(x: &DVector<f64>, t: f64) -> Result<(), DynamicsError> {
    match x.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(DynamicsError::Diverged { time: t, what: "the state [p_b, Q_b, q, V_b, q̇]", index, value: x[index] }),
    }
}

/// `ẋ` of the robot (module docs) at time `t`: `ṗ_b = R_b v`, `Q̇_b = ½ Q_b ⊗ (0, ω)`, `q̇`, and
/// `ν̇ = ABA(q, ν, [0; τ])` with `τ` from `torque(t, stage, τ)`, where `stage` is `x` with its
/// quaternion normalized. `tau` is the `[0₆; τ]` buffer. With active contacts or locks,
/// `ν̇` comes from their KKT system instead (`constrained.rs`).
#[allow(clippy::too_many_arguments)]
pub(super) fn derivative<F: FnMut(f64, &State, &mut [f64])>(
    constraints: &mut Constraints,
    model: &Model,
    data: &mut Data,
    stage: &mut State,
    tau: &mut DVector<f64>,
    torque: &mut F,
    t: f64,
    x: &DVector<f64>,
    dx: &mut DVector<f64>,
    n: usize,
    origin: &Vector3<f64>,
) -> Result<(), DynamicsError> {
    check_finite_state(x, t)?;
    let (raw, rot) = base_rotation(x);
    unpack(stage, x, n, raw.norm(), origin);
    tau.fill(0.0);
    torque(t, stage, &mut tau.as_mut_slice()[6..]);
    if let Some(j) = tau.iter().skip(6).position(|v| !v.is_finite()) {
        return Err(DynamicsError::NonFinite { arg: "the torque callback's output (index = joint)", index: j, value: tau[6 + j] });
    }
    data.set_base_pose_checked(Se3 { rot, trans: stage.base_position }, stage.base_orientation);
    let nu = x.rows(JOINTS + n, 6 + n);
    let acc = if constraints.any_active() {
        constraints.accelerations(model, data, joints(x, n), nu.as_slice(), tau.as_slice())
    } else {
        aba(model, data, joints(x, n), nu.as_slice(), tau.as_slice())
    };
    let acc = acc.map_err(|e| match e {
        // Finite state and torques whose accelerations overflow: the run is diverging.
        DynamicsError::NonFiniteResult { index, value, .. } => DynamicsError::Diverged { time: t, what: "the accelerations ν̇", index, value },
        e => e,
    })?;
    let (v, w) = (nu.fixed_rows::<3>(0), nu.fixed_rows::<3>(3));
    dx.fixed_rows_mut::<3>(P).copy_from(&(rot * v));
    dx.fixed_rows_mut::<4>(QUAT).copy_from(&quaternion_rate(&raw, w.into_owned()).coords);
    dx.rows_mut(JOINTS, n).copy_from(&nu.rows(6, n));
    dx.rows_mut(JOINTS + n, 6 + n).copy_from(acc);
    Ok(())
}
