//! Composite-rigid-body algorithm for the joint-space inertia matrix (RBDA Table 6.2), in world
//! coordinates as in Pinocchio v3: composite inertias ⁰Iᶜᵢ add without a transform, and
//! `M(λ, i) = ⁰Sλᵀ ⁰Fᵢ` is a 6-term dot product for every ancestor `λ` of `i`.

use nalgebra::DMatrix;
use spacearm_model::Model;

use crate::data::Data;
use crate::error::DynamicsError;
use crate::kinematics::{check_q, update_poses, update_world_subspaces};

/// The mass matrix `M(q)` (`nv × nv`, both triangles). For a floating base the first 6 rows
/// and columns belong to the base twist in the base frame (Pinocchio's free-flyer layout), and
/// the base block is the composite inertia of the whole robot. Returns `data.mass_matrix`.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d DMatrix<f64>, DynamicsError> {
    check_q(model, data, q)?;
    update_poses(data, q);
    update_world_subspaces(data);
    for ((ic, inertia), x) in data.ic.iter_mut().zip(&data.inertia).zip(&data.o_x) {
        *ic = inertia.transformed(x);
    }
    let nb = data.nb;
    let mut ic0 = data.base_inertia.transformed(&data.base_pose);
    let m = &mut data.mass_matrix;
    for i in (0..data.nq).rev() {
        // ⁰Iᶜᵢ is complete here: its children have larger indices.
        let f = data.ic[i].mul_motion(&data.o_s[i]);
        m[(nb + i, nb + i)] = data.o_s[i].dot(&f);
        let mut j = i;
        while let Some(p) = data.parent[j] {
            let h = data.o_s[p].dot(&f);
            m[(nb + p, nb + i)] = h;
            m[(nb + i, nb + p)] = h;
            j = p;
        }
        if data.floating {
            // M_bi: ⁰Fᵢ in base coordinates.
            let fb = data.base_pose.inv_act_force(&f).to_vector();
            m.fixed_view_mut::<6, 1>(0, nb + i).copy_from(&fb);
            m.fixed_view_mut::<1, 6>(nb + i, 0).copy_from(&fb.transpose());
        }
        let ic = data.ic[i];
        match data.parent[i] {
            Some(p) => data.ic[p].add_assign(&ic),
            None => ic0.add_assign(&ic),
        }
    }
    if data.floating {
        // M_bb: the whole robot's composite inertia in base coordinates.
        m.fixed_view_mut::<6, 6>(0, 0).copy_from(&ic0.transformed(&data.base_pose.inverse()).matrix());
    }
    crate::error::check_result("the mass matrix", data.mass_matrix.iter())?;
    Ok(&data.mass_matrix)
}
