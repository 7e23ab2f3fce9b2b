//! Frame Jacobians, world-aligned at the frame origin (docs/theory.md §0), and the bias `J̇ν`.

use nalgebra::{Matrix3, Matrix6xX, Vector6};
use spacearm_model::{FrameId, Model};

use crate::data::Data;
use crate::error::{DynamicsError, check_vector};
use crate::kinematics::{check_q, frame_pose_updated, update_poses, update_velocities_bias};
use crate::spatial::Se3;

/// `J(q)` of `frame` (6 × nv): `[ṗ; ω] = J ν` with `ṗ` the velocity of the frame origin and
/// `ω` the angular velocity, both in world axes. Floating base: the first 6 columns map the
/// base twist (base frame). Returns `data.jacobian`.
pub fn frame_jacobian<'d>(model: &Model, data: &'d mut Data, q: &[f64], frame: FrameId) -> Result<&'d Matrix6xX<f64>, DynamicsError> {
    Ok(frame_placement_jacobian(model, data, q, frame)?.1)
}

/// The world pose of `frame` ([`crate::frame_placement`]) and its Jacobian ([`frame_jacobian`])
/// from one kinematic pass: what an inverse-kinematics step needs. Returns `data.jacobian`.
pub fn frame_placement_jacobian<'d>(model: &Model, data: &'d mut Data, q: &[f64], frame: FrameId) -> Result<(Se3, &'d Matrix6xX<f64>), DynamicsError> {
    data.check_frame(frame)?;
    check_q(model, data, q)?;
    update_poses(data, q);
    fill_jacobian(data, frame);
    let pose = data.world_pose(&frame_pose_updated(data, frame));
    Ok((pose, &data.jacobian))
}

/// Fills `data.jacobian` (world axes) from up-to-date poses; returns the frame origin in the
/// base frame (as `o_x`). The columns are formed in the base frame, then rotated to the world.
pub(crate) fn fill_jacobian(data: &mut Data, frame: FrameId) -> nalgebra::Vector3<f64> {
    let p_f = frame_pose_updated(data, frame).trans;
    let nb = data.nb;
    data.jacobian.as_mut_slice().fill(0.0);
    let mut body = data.frame_body[frame.0];
    while let Some(j) = body {
        let x = &data.o_x[j];
        let joint = &data.joints[j];
        let axis = joint.rotate_axis(&x.rot);
        let mut col = data.jacobian.column_mut(nb + j);
        if joint.prismatic {
            col.fixed_rows_mut::<3>(0).copy_from(&axis);
        } else {
            col.fixed_rows_mut::<3>(0).copy_from(&axis.cross(&(p_f - x.trans)));
            col.fixed_rows_mut::<3>(3).copy_from(&axis);
        }
        body = data.parent[j];
    }
    if data.floating {
        // Base frame: ṗ_f = v_b + ω_b × p_f, ω = ω_b.
        data.jacobian.fixed_view_mut::<3, 3>(0, 0).fill_with_identity();
        data.jacobian.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-p_f.cross_matrix()));
        data.jacobian.fixed_view_mut::<3, 3>(3, 3).fill_with_identity();
    }
    // To world axes: J = diag(R_b, R_b) ᵇJ (nothing to do for the identity, the default base
    // pose: the product would return every entry unchanged).
    let r: Matrix3<f64> = data.base_pose.rot;
    if r == Matrix3::identity() {
        return p_f;
    }
    for mut col in data.jacobian.column_iter_mut() {
        let lin = r * col.fixed_rows::<3>(0);
        let ang = r * col.fixed_rows::<3>(3);
        col.fixed_rows_mut::<3>(0).copy_from(&lin);
        col.fixed_rows_mut::<3>(3).copy_from(&ang);
    }
    p_f
}

/// `J̇(q, ν) ν`: the frame's acceleration at `ν̇ = 0` (classical acceleration of the origin and
/// angular acceleration, world axes), so that `[p̈; ω̇] = J ν̇ + J̇ν` (Eq. 7).
pub fn frame_jdot_qdot(model: &Model, data: &mut Data, q: &[f64], v: &[f64], frame: FrameId) -> Result<Vector6<f64>, DynamicsError> {
    data.check_frame(frame)?;
    check_q(model, data, q)?;
    check_vector("v", v, data.nv)?;
    update_poses(data, q);
    update_velocities_bias(data, v);
    let local = data.frame_placement[frame.0];
    let (vb, ab) = match data.frame_body[frame.0] {
        Some(b) => (data.v[b], data.a[b]),
        None if data.floating => {
            let m = crate::spatial::Motion::from_vector(&Vector6::from_column_slice(&v[..6]));
            (m, crate::spatial::Motion::ZERO)
        }
        None => (crate::spatial::Motion::ZERO, crate::spatial::Motion::ZERO),
    };
    let vf = local.inv_act_motion(&vb);
    let af = local.inv_act_motion(&ab);
    let r = data.base_pose.rot * frame_pose_updated(data, frame).rot;
    // Classical acceleration of a body-fixed point: a + ω × v (RBDA §2.11).
    let lin = r * (af.v + vf.w.cross(&vf.v));
    let ang = r * af.w;
    let jdot_qdot = Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z);
    crate::error::check_result("J̇ν", jdot_qdot.iter())?;
    Ok(jdot_qdot)
}
