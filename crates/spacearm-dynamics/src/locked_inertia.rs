//! The locked robot as one rigid body (docs/theory.md §4.1, Eqs. 22–23), read off the base block `H_b` of
//! the floating-base mass matrix: `H_b` is the composite spatial inertia of the whole robot at
//! the base origin, base axes, `[[w I₃, −w c̃], [w c̃, I_c − w c̃ c̃]]` with `c` the CoM in the base
//! frame (the form of `W`, docs/theory.md §4.3). No pass over the bodies.

use nalgebra::{Matrix3, Matrix6, Vector3};

use crate::error::DynamicsError;

/// `w`, `r_g`, `I_g` of the locked robot, world axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LockedInertia {
    /// `w = Σ mᵢ` (Eq. 22), kg.
    pub total_mass: f64,
    /// `r_g` in the world (Eq. 22), m.
    pub com: Vector3<f64>,
    /// `I_g` about `r_g`, world axes (Eq. 23), kg·m².
    pub inertia: Matrix3<f64>,
}

impl LockedInertia {
    /// From `H_b` (base frame at the base origin) and the base pose (`rot`, `trans` in the world).
    /// Errors when the robot has no mass, or when the CoM or `I_g` overflow (a body ~1e154 m
    /// from the base: [`DynamicsError::NonFiniteResult`]).
    pub fn from_base_block(hb: &Matrix6<f64>, rot: &Matrix3<f64>, trans: &Vector3<f64>) -> Result<Self, DynamicsError> {
        let w = (hb[(0, 0)] + hb[(1, 1)] + hb[(2, 2)]) / 3.0;
        if !(w > 0.0 && w.is_finite()) {
            return Err(DynamicsError::NotPositiveDefinite { what: "the total mass w", pivot: 0, value: w, hint: "the model has no mass" });
        }
        // w c̃ is the lower-left block.
        let b = hb.fixed_view::<3, 3>(3, 0);
        let c = Vector3::new(b[(2, 1)] - b[(1, 2)], b[(0, 2)] - b[(2, 0)], b[(1, 0)] - b[(0, 1)]) / (2.0 * w);
        let cx = c.cross_matrix();
        let i_o = hb.fixed_view::<3, 3>(3, 3);
        let i_c = i_o + cx * cx * w;
        let i_g = rot * i_c * rot.transpose();
        let locked = LockedInertia { total_mass: w, com: trans + rot * c, inertia: (i_g + i_g.transpose()) * 0.5 };
        crate::error::check_result("the locked robot's CoM", locked.com.iter())?;
        crate::error::check_result("the locked robot's inertia I_g", locked.inertia.iter())?;
        Ok(locked)
    }

    /// `M_c = diag(w I₃, I_g)` (§4.1).
    pub fn m_c(&self) -> Matrix6<f64> {
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).fill_diagonal(self.total_mass);
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.inertia);
        m
    }

    /// `K = R_h⁻ᵀ M_c R_h⁻¹` (§4.4) for the hand point `p`: the locked robot's spatial inertia
    /// about `p`, world axes, `[[w I₃, w r̃], [−w r̃, I_g − w r̃ r̃]]` with `r = p − r_g`.
    pub fn at_point(&self, p: &Vector3<f64>) -> Matrix6<f64> {
        let w = self.total_mass;
        let rx = (p - self.com).cross_matrix();
        let mut k = Matrix6::zeros();
        k.fixed_view_mut::<3, 3>(0, 0).fill_diagonal(w);
        k.fixed_view_mut::<3, 3>(0, 3).copy_from(&(rx * w));
        k.fixed_view_mut::<3, 3>(3, 0).copy_from(&(rx * (-w)));
        let i = self.inertia - rx * rx * w;
        k.fixed_view_mut::<3, 3>(3, 3).copy_from(&((i + i.transpose()) * 0.5));
        k
    }
}
