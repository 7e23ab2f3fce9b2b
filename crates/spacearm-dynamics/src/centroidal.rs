//! Centroidal quantities of a free-flying robot (docs/theory.md §4.1, Eqs. 22–23): total mass `w`, centre
//! of mass `r_g`, locked inertia `I_g` about it, `M_c = diag(w I₃, I_g)` and the centroidal
//! momentum matrix `A_g`.

use nalgebra::{Matrix3, Matrix6, Matrix6xX, Vector3};
use spacearm_model::Model;

use crate::crba::crba;
use crate::data::Data;
use crate::error::DynamicsError;
use crate::locked_inertia::LockedInertia;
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
    let locked = fill_locked(data)?;
    fill_momentum_matrix(data, &locked.com);
    crate::error::check_result_slice("A_g", data.centroidal.a_g.as_slice())?;
    Ok(&data.centroidal)
}

/// `w`, `r_g`, `I_g`, `M_c` into `data.centroidal` from an up-to-date mass matrix (Eqs. 22–23):
/// the locked robot read off the base block `H_b` ([`LockedInertia::from_base_block`], the one
/// the free-flying fast path uses; no pass over the bodies). Returns it with its CoM relative to
/// the base origin (world axes, as [`Data`]'s poses); `data.centroidal.com` is the absolute one.
pub(crate) fn fill_locked(data: &mut Data) -> Result<LockedInertia, DynamicsError> {
    let locked = locked_relative(data)?;
    let com = data.world_point_of(&locked.com);
    let c = &mut data.centroidal;
    c.total_mass = locked.total_mass;
    c.com = com;
    c.inertia = locked.inertia;
    c.m_c = locked.m_c();
    Ok(locked)
}

/// The locked robot from `H_b` with its CoM relative to the base origin (world axes).
pub(crate) fn locked_relative(data: &Data) -> Result<LockedInertia, DynamicsError> {
    let hb = data.mass_matrix.fixed_view::<6, 6>(0, 0).into_owned();
    LockedInertia::from_base_block(&hb, &data.base_pose.rot, &Vector3::zeros())
}

/// `A_g` into `data.centroidal.a_g` from `data.mass_matrix` and the CoM `com_rel` relative to
/// the base origin.
///
/// The first 6 rows of `H ν` are the whole robot's spatial momentum at the base origin in base
/// axes; `A_g` moves them to the CoM in world axes (the force transform of the base pose
/// relative to `r_g`).
pub(crate) fn fill_momentum_matrix(data: &mut Data, com_rel: &Vector3<f64>) {
    let to_com = Se3 { rot: data.base_pose.rot, trans: -com_rel };
    for c in 0..data.nv {
        let col = data.mass_matrix.fixed_view::<6, 1>(0, c);
        let h = to_com.act_force(&Force::from_vector(&col.clone_owned()));
        data.centroidal.a_g.column_mut(c).copy_from(&h.to_vector());
    }
}
