//! A rigid payload held at the hand and its spatial inertia `W` about the hand point (docs/theory.md §4.3).
//!
//! A payload is described in **the frame that holds it** (the hand frame), because that
//! description does not change when the arm moves: `com` is the offset of the payload's CoM
//! from the hand frame's origin and `inertia` its rotational inertia about that CoM, both in
//! hand axes. At a posture where the hand frame has world rotation `R` (world ← hand), the
//! world-aligned quantities the Jacobians and `J*` are combined with (docs/theory.md §0) are `c = R c_h`,
//! `I_c = R I_h Rᵀ`: [`Payload::spatial_inertia_world`]. Every algorithm that takes a payload
//! and a posture does this rotation itself.

use nalgebra::{Matrix3, Matrix6, SymmetricEigen, Vector3};
use spacearm_model::validate::INERTIA_REL_TOL;

use crate::error::DynamicsError;

/// A validated rigid payload: mass > 0, CoM offset from the hand point, rotational inertia
/// about the CoM (symmetric, positive semidefinite, principal moments obeying the triangle
/// inequality within [`INERTIA_REL_TOL`]). Hand-frame coordinates (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Payload {
    mass: f64,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
}

impl Payload {
    /// A payload of `mass` kg with CoM at `com` (m, from the hand frame's origin) and rotational
    /// inertia `inertia` (kg·m², about the CoM), both in hand-frame axes. Errors name the field
    /// at fault.
    pub fn new(mass: f64, com: Vector3<f64>, inertia: Matrix3<f64>) -> Result<Self, DynamicsError> {
        let bad = |field, reason: String| Err(DynamicsError::BadPayload { field, reason });
        if !(mass.is_finite() && mass > 0.0) {
            return bad("mass", format!("{mass} kg; it must be finite and > 0"));
        }
        if let Some(k) = com.iter().position(|x| !x.is_finite()) {
            return bad("com", format!("component {k} is {}", com[k]));
        }
        if let Some(k) = inertia.iter().position(|x| !x.is_finite()) {
            return bad("inertia", format!("entry {} is {}", k, inertia[k]));
        }
        let scale = inertia.abs().max().max(f64::MIN_POSITIVE);
        if (inertia - inertia.transpose()).abs().max() > 1e-9 * scale {
            return bad("inertia", format!("not symmetric: {inertia:?}"));
        }
        let mut moments: [f64; 3] = SymmetricEigen::new(inertia).eigenvalues.into();
        moments.sort_by(f64::total_cmp);
        let tol = INERTIA_REL_TOL * moments.iter().map(|x| x.abs()).sum::<f64>();
        if moments[0] < -tol {
            return bad("inertia", format!("not positive semidefinite (principal moments {moments:?} kg·m²)"));
        }
        if moments[2] > moments[0] + moments[1] + tol {
            return bad("inertia", format!("principal moments {moments:?} kg·m² violate the triangle inequality"));
        }
        Ok(Payload { mass, com, inertia })
    }

    /// A point mass of `mass` kg at the hand point: its `W = diag(m I₃, 0)` is singular.
    pub fn point_mass(mass: f64) -> Result<Self, DynamicsError> {
        Self::new(mass, Vector3::zeros(), Matrix3::zeros())
    }

    /// Mass (kg).
    pub fn mass(&self) -> f64 {
        self.mass
    }
    /// CoM offset from the hand frame's origin, hand axes, m.
    pub fn com(&self) -> Vector3<f64> {
        self.com
    }
    /// Rotational inertia about the CoM, hand axes, kg·m².
    pub fn inertia(&self) -> Matrix3<f64> {
        self.inertia
    }

    /// `W_h = [[m I₃, −m c̃], [m c̃, I_c − m c̃ c̃]]` (docs/theory.md §4.3) in hand axes about the hand
    /// frame's origin: the posture-independent description. The algorithms use
    /// [`Payload::spatial_inertia_world`].
    pub fn spatial_inertia(&self) -> Matrix6<f64> {
        spatial_inertia(self.mass, &self.com, &self.inertia)
    }

    /// `W` world-aligned at the hand point for a hand frame of world rotation `hand_rotation`
    /// (world ← hand, e.g. `frame_placement(..).rot` or [`crate::JStarHStar::hand_rotation`]):
    /// the `W` of `c = R c_h`, `I_c = R I_h Rᵀ` (docs/theory.md §4.3), `= T W_h Tᵀ` with `T = diag(R, R)`;
    /// `F_h = W V̇_h` at rest (Eq. 29).
    pub fn spatial_inertia_world(&self, hand_rotation: &Matrix3<f64>) -> Matrix6<f64> {
        let r = hand_rotation;
        spatial_inertia(self.mass, &(r * self.com), &rotate_symmetric(r, &self.inertia))
    }

    /// `W_h⁻¹` in closed form ([`spatial_inertia_inverse`]), hand axes, `None` when the
    /// rotational inertia is too close to singular for it (a point mass, a thin rod).
    pub fn spatial_inertia_inverse(&self) -> Option<Matrix6<f64>> {
        spatial_inertia_inverse(self.mass, &self.com, &self.inertia)
    }
}

/// `T X Tᵀ` for a symmetric 6×6 `x` and `T = diag(R, R)`: a spatial inertia (or its inverse)
/// given in hand axes, expressed in world axes at the same point.
pub fn rotate_spatial(r: &Matrix3<f64>, x: &Matrix6<f64>) -> Matrix6<f64> {
    let mut out = Matrix6::zeros();
    let tl = rotate_symmetric(r, &x.fixed_view::<3, 3>(0, 0).into_owned());
    let br = rotate_symmetric(r, &x.fixed_view::<3, 3>(3, 3).into_owned());
    let tr = r * x.fixed_view::<3, 3>(0, 3) * r.transpose();
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&tl);
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&tr);
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&tr.transpose());
    out.fixed_view_mut::<3, 3>(3, 3).copy_from(&br);
    out
}

/// `R S Rᵀ`, symmetrized (rounding would otherwise leave ~1e-16 asymmetry).
fn rotate_symmetric(r: &Matrix3<f64>, s: &Matrix3<f64>) -> Matrix3<f64> {
    let x = r * s * r.transpose();
    (x + x.transpose()) * 0.5
}

/// `[[m I₃, −m c̃], [m c̃, I_c − m c̃ c̃]]`: a body's spatial inertia about a point, `c` its CoM
/// from that point and `I_c` its rotational inertia about the CoM, in one set of axes.
fn spatial_inertia(m: f64, c: &Vector3<f64>, i_c: &Matrix3<f64>) -> Matrix6<f64> {
    let cx = c.cross_matrix();
    let mut w = Matrix6::zeros();
    w.fixed_view_mut::<3, 3>(0, 0).fill_diagonal(m);
    w.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-cx * m));
    w.fixed_view_mut::<3, 3>(3, 0).copy_from(&(cx * m));
    w.fixed_view_mut::<3, 3>(3, 3).copy_from(&(i_c - cx * cx * m));
    w
}

/// `λ_min(I_c) > INVERSE_RTOL · tr(I_c)` admits [`spatial_inertia_inverse`] (checked through
/// `λ_min ≥ 1/‖I_c⁻¹‖_F`).
pub const INVERSE_RTOL: f64 = 1e-6;

/// The inverse of the spatial inertia `M = [[m I₃, −m c̃], [m c̃, I_c − m c̃ c̃]]` of a body of mass
/// `m` with CoM `c` (from the reference point) and rotational inertia `I_c` about its CoM: with
/// `M = Tᵀ diag(m I₃, I_c) T`, `T = [[I₃, −c̃], [0, I₃]]`,
///
/// ```text
/// M⁻¹ = [[I₃/m − c̃ I_c⁻¹ c̃,  c̃ I_c⁻¹], [−I_c⁻¹ c̃,  I_c⁻¹]]
/// ```
///
/// `None` unless `m > 0` and `I_c` is positive definite with `λ_min > INVERSE_RTOL · tr(I_c)`.
pub fn spatial_inertia_inverse(m: f64, c: &Vector3<f64>, i_c: &Matrix3<f64>) -> Option<Matrix6<f64>> {
    if !(m > 0.0 && m.is_finite()) {
        return None;
    }
    let i_inv = i_c.try_inverse()?;
    let i_inv = (i_inv + i_inv.transpose()) * 0.5;
    let norm = i_inv.norm();
    if !(norm.is_finite() && 1.0 / norm > INVERSE_RTOL * i_c.trace()) {
        return None;
    }
    let cx = c.cross_matrix();
    let upper_right = cx * i_inv;
    let mut out = Matrix6::zeros();
    let mut top_left = Matrix3::identity() / m - upper_right * cx;
    top_left = (top_left + top_left.transpose()) * 0.5;
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&top_left);
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&upper_right);
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&upper_right.transpose());
    out.fixed_view_mut::<3, 3>(3, 3).copy_from(&i_inv);
    Some(out)
}

/// Relative size below which an eigenvalue of a spatial inertia `W` counts as zero
/// (a point mass has three exact zeros, computed as ~1e-16·m).
pub const SPATIAL_INERTIA_RANK_TOL: f64 = 1e-9;

/// Checks a 6×6 spatial inertia given as a matrix (finite, symmetric, positive semidefinite
/// within [`SPATIAL_INERTIA_RANK_TOL`], not zero) and returns its eigen-decomposition.
pub(crate) fn check_spatial_inertia(w: &Matrix6<f64>) -> Result<SymmetricEigen<f64, nalgebra::U6>, DynamicsError> {
    let bad = |reason: String| Err(DynamicsError::BadPayload { field: "W", reason });
    if let Some(k) = w.iter().position(|x| !x.is_finite()) {
        return bad(format!("entry ({}, {}) is {}", k % 6, k / 6, w[k]));
    }
    let scale = w.abs().max();
    if scale == 0.0 {
        return bad("is zero".into());
    }
    if (w - w.transpose()).abs().max() > 1e-9 * scale {
        return bad("is not symmetric".into());
    }
    let eig = SymmetricEigen::new((w + w.transpose()) * 0.5);
    let (lo, hi) = (eig.eigenvalues.min(), eig.eigenvalues.max());
    if lo < -SPATIAL_INERTIA_RANK_TOL * hi {
        return bad(format!("is not positive semidefinite (smallest eigenvalue {lo:e}, largest {hi:e})"));
    }
    Ok(eig)
}
