//! Centroidal quantities of a free-flying robot (docs/theory.md §4.1, Eqs. 22–23): total mass `w`, centre
//! of mass `r_g`, locked inertia `I_g` about it, `M_c = diag(w I₃, I_g)` and the centroidal
//! momentum matrix `A_g`.

use nalgebra::{Matrix3, Matrix6, Matrix6xX, Vector3};
use spacearm_model::Model;

use crate::crba::crba;
use crate::data::Data;
use crate::error::DynamicsError;
use crate::spatial::{Force, Se3};

/// The whole robot (base and every link, links on fixed joints included) at one posture.
/// World axes throughout; filled by [`centroidal`] and held in [`Data`].
#[derive(Debug, Clone, PartialEq)]
pub struct Centroidal {
    /// `w = Σ mᵢ` (Eq. 22), kg.
    pub total_mass: f64,
    /// `r_g = Σ mᵢ rᵢ / w` in the world (Eq. 22), m.
    pub com: Vector3<f64>,
    /// `I_g = Σ (Iᵢ + mᵢ r̃_giᵀ r̃_gi)` (Eq. 23, sign as in docs/theory.md §4.1): the locked rotational
    /// inertia about the CoM, world axes, kg·m².
    pub inertia: Matrix3<f64>,
    /// `M_c = diag(w I₃, I_g)` (the paper's `M` of Eq. 26): `[P_g; L_g] = M_c V_g`.
    pub m_c: Matrix6<f64>,
    /// `A_g` (6 × nv): `[P_g; L_g] = A_g ν`, linear momentum and angular momentum about the CoM,
    /// world axes (base columns first, base twist in the base frame as everywhere).
    pub a_g: Matrix6xX<f64>,
}

impl Centroidal {
    /// Buffers for a model with `nv` generalized velocities (0 for a fixed base: never filled).
    pub(crate) fn new(nv: usize) -> Self {
        Centroidal { total_mass: 0.0, com: Vector3::zeros(), inertia: Matrix3::zeros(), m_c: Matrix6::zeros(), a_g: Matrix6xX::zeros(nv) }
    }
}

/// Centroidal quantities of a floating-base model at joint positions `q` (base pose from
/// `data`). Runs [`crba`](fn@crate::crba) (so `data.mass_matrix()` is up to date afterwards). Errors for a fixed
/// base and for a model without mass.
pub fn centroidal<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d Centroidal, DynamicsError> {
    if !data.floating {
        return Err(DynamicsError::FixedBase { what: "centroidal quantities" });
    }
    crba(model, data, q)?;
    fill_locked(model, data)?;
    fill_momentum_matrix(data);
    Ok(&data.centroidal)
}

/// `w`, `r_g`, `I_g`, `M_c` into `data.centroidal` from up-to-date poses (Eqs. 22–23).
pub(crate) fn fill_locked(model: &Model, data: &mut Data) -> Result<(), DynamicsError> {
    let base = &data.base_pose;
    let body = |i: usize| (&data.o_x[i], &model.bodies()[i].inertia);
    // Eq. 22: w and r_g.
    let b = model.base_inertia();
    let mut w = b.mass;
    let mut moment = base.transform_point(&b.com) * b.mass;
    for i in 0..data.nq {
        let (x, inertia) = body(i);
        w += inertia.mass;
        moment += x.transform_point(&inertia.com) * inertia.mass;
    }
    if !(w > 0.0 && w.is_finite()) {
        return Err(DynamicsError::NotPositiveDefinite { what: "the total mass w", pivot: 0, value: w, hint: "the model has no mass" });
    }
    let r_g = moment / w;
    // Eq. 23: I_g = Σ (R Iᵢ Rᵀ + mᵢ r̃_giᵀ r̃_gi), r_gi = rᵢ − r_g.
    let term = |x: &Se3, inertia: &spacearm_model::Inertia| {
        let r_gi = (x.transform_point(&inertia.com) - r_g).cross_matrix();
        x.rot * inertia.rotational * x.rot.transpose() + r_gi.transpose() * r_gi * inertia.mass
    };
    let mut i_g = term(base, b);
    for i in 0..data.nq {
        let (x, inertia) = body(i);
        i_g += term(x, inertia);
    }
    let i_g = (i_g + i_g.transpose()) * 0.5;
    let c = &mut data.centroidal;
    c.total_mass = w;
    c.com = r_g;
    c.inertia = i_g;
    c.m_c.fill(0.0);
    c.m_c.fixed_view_mut::<3, 3>(0, 0).fill_diagonal(w);
    c.m_c.fixed_view_mut::<3, 3>(3, 3).copy_from(&i_g);
    Ok(())
}

/// `A_g` into `data.centroidal.a_g` from `data.mass_matrix` and `data.centroidal.com`.
///
/// The first 6 rows of `H ν` are the whole robot's spatial momentum at the base origin in base
/// axes; `A_g` moves them to the CoM in world axes (the force transform of the base pose
/// relative to `r_g`).
pub(crate) fn fill_momentum_matrix(data: &mut Data) {
    let to_com = Se3 { rot: data.base_pose.rot, trans: data.base_pose.trans - data.centroidal.com };
    for c in 0..data.nv {
        let col = data.mass_matrix.fixed_view::<6, 1>(0, c);
        let h = to_com.act_force(&Force::from_vector(&col.clone_owned()));
        data.centroidal.a_g.column_mut(c).copy_from(&h.to_vector());
    }
}
