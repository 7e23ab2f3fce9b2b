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
use spacearm_model::validate::{InertiaDefect, MAX_INERTIA_MAGNITUDE, check_rotational_inertia};

use crate::error::DynamicsError;

/// A validated rigid payload: mass > 0, CoM offset from the hand point, rotational inertia
/// about the CoM (symmetric, positive semidefinite, principal moments obeying the triangle
/// inequality within [`spacearm_model::validate::INERTIA_REL_TOL`]; mass and entries at most
/// [`MAX_INERTIA_MAGNITUDE`]). Hand-frame coordinates (module docs).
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
        if mass > MAX_INERTIA_MAGNITUDE {
            return bad("mass", format!("{mass:e} kg is above {MAX_INERTIA_MAGNITUDE:e} kg, the largest spacearm accepts"));
        }
        if let Some(k) = com.iter().position(|x| !x.is_finite()) {
            return bad("com", format!("component {k} is {}", com[k]));
        }
        if let Some(k) = inertia.iter().position(|x| !x.is_finite()) {
            return bad("inertia", format!("entry {} is {}", k, inertia[k]));
        }
        // Bounded first, so that neither the symmetry test nor the eigenvalues can overflow.
        let scale = inertia.amax();
        if scale > MAX_INERTIA_MAGNITUDE {
            return bad("inertia", format!("entry of magnitude {scale:e} kg·m² is above {MAX_INERTIA_MAGNITUDE:e}, the largest spacearm accepts"));
        }
        if (inertia - inertia.transpose()).amax() > 1e-9 * scale {
            return bad("inertia", format!("not symmetric: {inertia:?}"));
        }
        match check_rotational_inertia(&inertia) {
            Ok(_) => {}
            Err(InertiaDefect::NotPositive { moments }) => return bad("inertia", format!("not positive semidefinite (principal moments {moments:?} kg·m²)")),
            Err(InertiaDefect::Triangle { moments }) => return bad("inertia", format!("principal moments {moments:?} kg·m² violate the triangle inequality")),
            Err(e) => return bad("inertia", format!("{e:?}")),
        }
        // A far CoM can still overflow m·|c|² in W (docs/theory.md §4.3).
        if let Some(v) = spatial_inertia(mass, &com, &inertia).iter().find(|x| !x.is_finite()) {
            return bad("com", format!("{:?} m is so far that the spatial inertia overflows ({v})", com.as_slice()));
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
    let scale = w.amax();
    if scale == 0.0 {
        return bad("is zero".into());
    }
    if scale > MAX_INERTIA_MAGNITUDE {
        return bad(format!("has an entry of magnitude {scale:e}, above {MAX_INERTIA_MAGNITUDE:e}, the largest spacearm accepts"));
    }
    if (w - w.transpose()).amax() > 1e-9 * scale {
        return bad("is not symmetric".into());
    }
    // Eigenvalues of W / max|W_ij| (entries at most 1: nothing can overflow), scaled back.
    let mut eig = SymmetricEigen::new((w + w.transpose()) * (0.5 / scale));
    let (lo, hi) = (eig.eigenvalues.min(), eig.eigenvalues.max());
    if lo.is_nan() || hi.is_nan() || lo < -SPATIAL_INERTIA_RANK_TOL * hi {
        return bad(format!("is not positive semidefinite (smallest eigenvalue {:e}, largest {:e})", lo * scale, hi * scale));
    }
    eig.eigenvalues *= scale;
    Ok(eig)
}

/// Overflow-proof payload inertia checks (issue 13 item 2): the same verdicts at every scale.
#[cfg(test)]
mod overflow_tests {
    use nalgebra::{Matrix3, Matrix6, Rotation3, Vector3};

    use super::{Payload, check_spatial_inertia};

    /// `R diag(moments) Rᵀ` for a fixed, generic rotation.
    fn rotated(moments: [f64; 3]) -> Matrix3<f64> {
        let r = Rotation3::from_euler_angles(0.3, -0.7, 1.1);
        let m = r.matrix() * Matrix3::from_diagonal(&Vector3::from(moments)) * r.matrix().transpose();
        (m + m.transpose()) * 0.5
    }

    #[test]
    fn overflowing_inertias_are_refused() {
        // Before: the tolerance 1e-6·Σ|λ| overflowed to inf and every test passed.
        for moments in [[1e308, 1e308, -1e308], [1e308, 1e308, 1e308], [f64::MAX, 1.0, 1.0], [1e300, 1e300, -1e300]] {
            let r = Payload::new(1.0, Vector3::zeros(), Matrix3::from_diagonal(&Vector3::from(moments)));
            assert!(r.is_err(), "{moments:?} accepted");
        }
        // Off-diagonal overflow: eigenvalues of [[a, a], [a, a]] are 0 and 2a = inf.
        let a = 1e308;
        assert!(Payload::new(1.0, Vector3::zeros(), Matrix3::new(a, a, 0.0, a, a, 0.0, 0.0, 0.0, a)).is_err());
        assert!(Payload::new(1e300, Vector3::zeros(), Matrix3::identity()).is_err(), "mass above the bound");
        assert!(Payload::new(1.0, Vector3::new(1e200, 0.0, 0.0), Matrix3::identity()).is_err(), "m |c|² overflows");
    }

    #[test]
    fn verdicts_do_not_depend_on_scale() {
        for s in [1e-9, 1e-3, 1.0, 1e3, 1e9, 1e19] {
            let ok = |m: [f64; 3]| Payload::new(1.0, Vector3::new(0.1, 0.0, 0.0), rotated(m.map(|x| x * s))).is_ok();
            assert!(ok([1.0, 2.0, 3.0]), "scale {s}");
            assert!(ok([1.0, 1.0, 2.0]), "on the triangle boundary, scale {s}");
            assert!(ok([0.0, 1.0, 1.0]), "a thin rod, scale {s}");
            assert!(ok([-1e-8, 1.0, 1.0]), "rounding below zero, scale {s}");
            assert!(!ok([1.0, 1.0, 2.0001]), "triangle violated, scale {s}");
            assert!(!ok([-1e-4, 1.0, 1.0]), "negative moment, scale {s}");
        }
        for mass in [1e-6, 1.0, 1e9] {
            assert!(Payload::new(mass, Vector3::zeros(), rotated([1.0, 1.0, 1.5])).is_ok(), "mass {mass}");
        }
    }

    #[test]
    fn spatial_inertia_check_is_scale_free() {
        for s in [1e-9, 1.0, 1e9] {
            let w = Payload::new(2.0 * s, Vector3::new(0.1, 0.2, -0.3), rotated([1.0, 2.0, 2.5].map(|x| x * s))).unwrap().spatial_inertia();
            let eig = check_spatial_inertia(&w).unwrap();
            // The eigenvalues are W's own (scaled back): their sum is the trace.
            assert!((eig.eigenvalues.sum() - w.trace()).abs() <= 1e-12 * w.trace(), "scale {s}");
        }
        let mut w = Matrix6::identity() * 1e308;
        w[(0, 1)] = 1e308;
        w[(1, 0)] = 1e308;
        assert!(check_spatial_inertia(&w).is_err(), "entries beyond the bound");
        let mut w = Matrix6::identity();
        w[(5, 5)] = -1e-3;
        assert!(check_spatial_inertia(&w).is_err());
    }
}
