//! Forward kinematics: the one pass every algorithm shares (joint transforms and world poses).

use nalgebra::Vector3;
use spacearm_model::{FrameId, Model};

use crate::data::Data;
use crate::error::{DynamicsError, check_vector};
use crate::spatial::{Motion, Se3};

/// Fills `li_x` and `o_x` for joint positions `q` (input already checked). `o_x` is in the base
/// frame (see [`Data`]): the base pose enters no kinematic pass, only the outputs.
pub(crate) fn update_poses(data: &mut Data, q: &[f64]) {
    let root = Se3::IDENTITY;
    for (i, &qi) in q.iter().enumerate().take(data.nq) {
        let o_parent = match data.parent[i] {
            Some(p) => data.o_x[p],
            None => root,
        };
        (data.li_x[i], data.o_x[i]) = data.joints[i].poses(qi, &o_parent);
    }
    data.poses_current = true;
}

/// Fills `o_s` (⁰Sᵢ, motion subspaces in the base frame) from up-to-date poses.
pub(crate) fn update_world_subspaces(data: &mut Data) {
    for ((s, joint), x) in data.o_s.iter_mut().zip(&data.joints).zip(&data.o_x) {
        *s = joint.world_subspace(x);
    }
}

pub(crate) fn check_q(model: &Model, data: &Data, q: &[f64]) -> Result<(), DynamicsError> {
    data.check(model)?;
    check_vector("q", q, data.nq)
}

/// Forward kinematics: world poses of every body for joint positions `q` (rad or m).
/// Read them with [`Data::body_pose`].
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), DynamicsError> {
    check_q(model, data, q)?;
    update_poses(data, q);
    Ok(())
}

/// Pose of a frame in the base frame (as `o_x`) once poses are up to date.
pub(crate) fn frame_pose_updated(data: &Data, frame: FrameId) -> Se3 {
    let local = &data.frame_placement[frame.0];
    match data.frame_body[frame.0] {
        Some(b) => data.o_x[b].compose(local),
        None => *local,
    }
}

/// World pose of `frame` at joint positions `q`.
pub fn frame_placement(model: &Model, data: &mut Data, q: &[f64], frame: FrameId) -> Result<Se3, DynamicsError> {
    data.check_frame(frame)?;
    forward_kinematics(model, data, q)?;
    Ok(data.world_pose(&frame_pose_updated(data, frame)))
}

/// Centre of mass of the whole robot (base included) in the world, m.
pub fn center_of_mass(model: &Model, data: &mut Data, q: &[f64]) -> Result<Vector3<f64>, DynamicsError> {
    forward_kinematics(model, data, q)?;
    let b = &data.base_inertia;
    let mut mass = b.m;
    // First moments about the base origin in the base frame; the base pose is applied at the end.
    let mut moment = b.h;
    for i in 0..data.nq {
        let x = &data.o_x[i];
        let bi = &data.inertia[i];
        mass += bi.m;
        moment += x.rot * bi.h + x.trans * bi.m;
    }
    if mass <= 0.0 {
        return Err(DynamicsError::NotPositiveDefinite { what: "total mass", pivot: 0, value: mass, hint: "the model has no mass" });
    }
    Ok(data.base_pose.transform_point(&(moment / mass)))
}

/// Body velocities and velocity-product accelerations `v × Sq̇` with zero `ν̇` and no gravity
/// (the bias of [`crate::frame_jdot_qdot`]). `v` has length `nv`.
pub(crate) fn update_velocities_bias(data: &mut Data, v: &[f64]) {
    let nb = data.nb;
    let v0 = if data.floating { Motion::new(Vector3::new(v[0], v[1], v[2]), Vector3::new(v[3], v[4], v[5])) } else { Motion::ZERO };
    for i in 0..data.nq {
        let s = data.joints[i].motion(v[nb + i]);
        let (vp, ap) = match data.parent[i] {
            Some(p) => (data.v[p], data.a[p]),
            None => (v0, Motion::ZERO),
        };
        let x = &data.li_x[i];
        let vi = x.inv_act_motion(&vp) + s;
        data.a[i] = x.inv_act_motion(&ap) + vi.cross_motion(&s);
        data.v[i] = vi;
    }
}
