//! Composite-rigid-body algorithm for the joint-space inertia matrix (RBDA Table 6.2), mixing
//! body and world coordinates. The composite inertias go up the tree in body coordinates,
//! `Iᶜλ += λXᵢ* Iᶜᵢ iXλ` (compact form; for the usual canonical revolute axis `λXᵢ` is a rotation
//! about a coordinate axis plus a translation, much cheaper than a general transform), so
//! `Fᵢ = Iᶜᵢ Sᵢ` is one column of the inertia, `M(i, i) = Sᵢᵀ Fᵢ` one component of it. The
//! ancestors' entries `M(λ, i) = ⁰Sλᵀ ⁰Fᵢ` are independent 6-term products in base coordinates
//! (carrying `Fᵢ` up body by body instead is one long dependency chain per column). Those
//! poses are needed anyway: callers read them after `crba` (Jacobians, frame poses).

use nalgebra::DMatrix;
use spacearm_model::Model;

use crate::data::Data;
use crate::error::DynamicsError;
use crate::kinematics::{check_q, update_poses, update_world_subspaces};
use crate::spatial::SpatialInertia;

/// The mass matrix `M(q)` (`nv × nv`, both triangles). For a floating base the first 6 rows
/// and columns belong to the base twist in the base frame (Pinocchio's free-flyer layout), and
/// the base block is the composite inertia of the whole robot. Returns `data.mass_matrix`.
/// Also updates the body poses ([`Data::body_pose`]), as [`crate::forward_kinematics`].
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d DMatrix<f64>, DynamicsError> {
    check_q(model, data, q)?;
    update_poses(data, q);
    update_world_subspaces(data);
    let (nb, nv, n) = (data.nb, data.nv, data.nq);
    crate::data::dense(&mut data.mass_matrix, nv, nv, "the mass matrix")?;
    let mut ic0 = data.base_inertia; // the whole robot in base coordinates (floating base)
    // Column-major storage written with computed offsets: column `nb + i` (the upper triangle:
    // ancestors have smaller indices) and its mirror in row `nb + i`. Entries of bodies on
    // different branches are never written (zero since `Data::new`).
    let m = data.mass_matrix.as_mut_slice();
    // A child's contribution to its parent stays in registers when the parent is the previous
    // index (a chain); other children add theirs to `data.ic[parent]`.
    let mut carry = SpatialInertia::ZERO;
    for i in (0..n).rev() {
        // Iᶜᵢ: complete here, its children have larger indices.
        let mut ic = data.inertia[i];
        if i + 1 < n && data.parent[i + 1] == Some(i) {
            ic.add_assign(&carry);
        }
        if data.ic_from_memory[i] {
            ic.add_assign(&data.ic[i]);
        }
        let ci = nv * (nb + i);
        let joint = &data.joints[i];
        let f = joint.inertia_times_subspace(&ic);
        m[ci + nb + i] = joint.dot_force(&f);
        // ⁰Fᵢ: the ancestors' entries are independent 6-term products with ⁰Sλ (no chain).
        let of = data.o_x[i].act_force(&f);
        let mut j = i;
        while let Some(p) = data.parent[j] {
            let h = data.o_s[p].dot(&of);
            m[ci + nb + p] = h;
            m[nv * (nb + p) + nb + i] = h;
            j = p;
        }
        if data.floating {
            // M_bi: Fᵢ in base coordinates (`⁰` is the base frame, see `Data`).
            let f = of;
            let fb = [f.f.x, f.f.y, f.f.z, f.n.x, f.n.y, f.n.z];
            m[ci..ci + 6].copy_from_slice(&fb);
            for (k, x) in fb.into_iter().enumerate() {
                m[nv * k + nb + i] = x;
            }
        }
        match data.parent[i] {
            Some(p) if p + 1 == i => carry = joint.inertia_to_parent(&data.li_x[i], &ic),
            Some(p) if data.ic_first[i] => data.ic[p] = joint.inertia_to_parent(&data.li_x[i], &ic),
            Some(p) => data.ic[p].add_assign(&joint.inertia_to_parent(&data.li_x[i], &ic)),
            None if data.floating => ic0.add_assign(&joint.inertia_to_parent(&data.li_x[i], &ic)),
            None => {}
        }
    }
    if data.floating {
        // M_bb: the whole robot's composite inertia in base coordinates.
        // (Upper triangle of the 6×6 mirrored: the model's inertias need not be exactly symmetric.)
        let mb = ic0.matrix();
        for c in 0..6 {
            for r in 0..=c {
                m[nv * c + r] = mb[(r, c)];
                m[nv * r + c] = mb[(r, c)];
            }
        }
    }
    crate::error::check_result_slice("the mass matrix", m)?;
    Ok(&data.mass_matrix)
}
