//! Composite-rigid-body algorithm for the joint-space inertia matrix (RBDA Table 6.2).

use nalgebra::DMatrix;
use spacearm_model::Model;

use crate::data::Data;
use crate::error::DynamicsError;
use crate::kinematics::{check_q, joint_subspace, update_poses};

/// The mass matrix `M(q)` (`nv × nv`, both triangles). For a floating base the first 6 rows
/// and columns belong to the base twist in the base frame (Pinocchio's free-flyer layout), and
/// the base block is the composite inertia of the whole robot. Returns `data.mass_matrix`.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d DMatrix<f64>, DynamicsError> {
    check_q(model, data, q)?;
    update_poses(data, q);
    let nb = data.nb;
    data.ic.copy_from_slice(&data.inertia);
    let mut ic0 = data.base_inertia;
    for i in (0..data.nq).rev() {
        // Ic_i is complete here: its children have larger indices.
        let to_parent = data.ic[i].transformed(&data.li_x[i]);
        match data.parent[i] {
            Some(p) => data.ic[p].add_assign(&to_parent),
            None => ic0.add_assign(&to_parent),
        }
        let s = joint_subspace(data, i);
        let mut f = data.ic[i].mul_motion(&s);
        data.mass_matrix[(nb + i, nb + i)] = s.dot(&f);
        let mut j = i;
        while let Some(p) = data.parent[j] {
            f = data.li_x[j].act_force(&f);
            let h = joint_subspace(data, p).dot(&f);
            data.mass_matrix[(nb + p, nb + i)] = h;
            data.mass_matrix[(nb + i, nb + p)] = h;
            j = p;
        }
        if data.floating {
            let fb = data.li_x[j].act_force(&f).to_vector();
            for r in 0..6 {
                data.mass_matrix[(r, nb + i)] = fb[r];
                data.mass_matrix[(nb + i, r)] = fb[r];
            }
        }
    }
    if data.floating {
        data.mass_matrix.fixed_view_mut::<6, 6>(0, 0).copy_from(&ic0.matrix());
    }
    Ok(&data.mass_matrix)
}
