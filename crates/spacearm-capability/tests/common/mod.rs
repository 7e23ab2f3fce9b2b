//! Shared test utilities: random arms (from `spacearm_testutil::Rng`), brute-force ellipsoid
//! queries and the planar 2R leg of docs/theory.md §3 in closed form.
#![allow(dead_code)]

use nalgebra::{DMatrix, DVector};
use spacearm_capability::ImeTerms;
use spacearm_testutil::Rng;

/// Random arms for the capability functions, drawn from a [`Rng`] (an extension of the shared
/// generator: the terms are this crate's).
pub trait RandomArm {
    /// A random, at-rest arm: J (m×n), SPD M, limits in [5, 20].
    fn arm_at_rest(&mut self, m: usize, n: usize) -> ImeTerms;
    /// A random arm with every bias term non-zero but moderate (`scale` ~ fraction of limits).
    fn arm_moving(&mut self, m: usize, n: usize, scale: f64) -> ImeTerms;
}

impl RandomArm for Rng {
    fn arm_at_rest(&mut self, m: usize, n: usize) -> ImeTerms {
        let j = self.normal_matrix(m, n);
        let mass = self.spd(n);
        let limits = DVector::from_fn(n, |_, _| self.range(5.0, 20.0));
        ImeTerms::at_rest(j, mass, limits)
    }

    fn arm_moving(&mut self, m: usize, n: usize, scale: f64) -> ImeTerms {
        let mut t = self.arm_at_rest(m, n);
        t.bias = DVector::from_fn(n, |i, _| scale * t.torque_limits[i] * self.range(-1.0, 1.0));
        t.jdot_qdot = self.normal_vector(m) * scale;
        t.gravity = self.normal_vector(m) * scale;
        t
    }
}

/// Largest t ≥ 0 with f(t) ≤ 1, for f convex with f(0) ≤ 1, by doubling then bisection.
/// `f64::INFINITY` if f stays ≤ 1 up to 1e12.
pub fn bisect_boundary(f: impl Fn(f64) -> f64) -> f64 {
    assert!(f(0.0) <= 1.0, "start point outside");
    let mut hi = 1e-6;
    while f(hi) <= 1.0 {
        hi *= 2.0;
        if hi > 1e12 {
            return f64::INFINITY;
        }
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) <= 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// ‖A F + c‖².
pub fn torque_norm_sq(a: &DMatrix<f64>, c: &DVector<f64>, f: &DVector<f64>) -> f64 {
    (a * f + c).norm_squared()
}

/// Least-squares center by the normal equations (A full column rank): F₀ = −(AᵀA)⁻¹Aᵀc.
pub fn normal_equations_center(a: &DMatrix<f64>, c: &DVector<f64>) -> DVector<f64> {
    let ata = a.transpose() * a;
    -ata.lu().solve(&(a.transpose() * c)).expect("AᵀA invertible")
}

/// `diag(1/l) x`: rows of x divided by the limits.
pub fn normalize(limits: &DVector<f64>, x: &DMatrix<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(x.nrows(), x.ncols(), |r, c| x[(r, c)] / limits[r])
}

/// Q and b by the textbook formulas with explicit inverses (independent of the crate's solves):
/// J† = M⁻¹Jᵀ(JM⁻¹Jᵀ)⁻¹, Q = Jᵀ + M J† M_p⁻¹, b = C + G − M J†(J̇q̇ − a_grav).
pub fn explicit_q_b(t: &ImeTerms, mp: &DMatrix<f64>) -> (DMatrix<f64>, DVector<f64>) {
    let m_inv = t.mass_matrix.clone().try_inverse().unwrap();
    let jt = t.jacobian.transpose();
    let lambda_inv = &t.jacobian * &m_inv * &jt;
    let j_dagger = &m_inv * &jt * lambda_inv.try_inverse().unwrap();
    let m_jd = &t.mass_matrix * &j_dagger;
    let q = &jt + &m_jd * mp.clone().try_inverse().unwrap();
    let b = &t.bias - &m_jd * (&t.jdot_qdot - &t.gravity);
    (q, b)
}

/// `M J†` with explicit inverses.
pub fn explicit_m_jdagger(t: &ImeTerms) -> DMatrix<f64> {
    let m_inv = t.mass_matrix.clone().try_inverse().unwrap();
    let jt = t.jacobian.transpose();
    let lambda_inv = &t.jacobian * &m_inv * &jt;
    &t.mass_matrix * &m_inv * &jt * lambda_inv.try_inverse().unwrap()
}

/// Smallest eigenvalue of a symmetric matrix.
pub fn min_eigenvalue(s: &DMatrix<f64>) -> f64 {
    let sym = (s + s.transpose()) * 0.5;
    sym.symmetric_eigen().eigenvalues.min()
}

/// Relative Frobenius difference ‖a − b‖/‖b‖.
pub fn rel_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

/// The planar 2R leg of docs/theory.md §3: uniform rods of 1 kg, 1 m (CoM at mid-length, I = ml²/12).
pub mod leg {
    use nalgebra::{DMatrix, DVector};

    pub const MASS: f64 = 1.0;
    pub const LENGTH: f64 = 1.0;
    pub const G: f64 = 9.81;

    /// Hip position [x, z] for foot angle φ₁ (from the ground) and knee angle φ₂ (relative).
    pub fn hip(phi1: f64, phi2: f64) -> [f64; 2] {
        [LENGTH * phi1.cos() + LENGTH * (phi1 + phi2).cos(), LENGTH * phi1.sin() + LENGTH * (phi1 + phi2).sin()]
    }

    /// Hip Jacobian rows [vx, vz].
    pub fn jacobian(phi1: f64, phi2: f64) -> DMatrix<f64> {
        let (s1, c1) = phi1.sin_cos();
        let (s12, c12) = (phi1 + phi2).sin_cos();
        DMatrix::from_row_slice(2, 2, &[-LENGTH * s1 - LENGTH * s12, -LENGTH * s12, LENGTH * c1 + LENGTH * c12, LENGTH * c12])
    }

    /// Joint-space mass matrix of two uniform rods.
    pub fn mass_matrix(phi2: f64) -> DMatrix<f64> {
        let (m, l) = (MASS, LENGTH);
        let lc = l / 2.0;
        let i = m * l * l / 12.0;
        let c2 = phi2.cos();
        let m11 = 2.0 * i + m * lc * lc + m * (l * l + lc * lc + 2.0 * l * lc * c2);
        let m12 = i + m * (lc * lc + l * lc * c2);
        let m22 = i + m * lc * lc;
        DMatrix::from_row_slice(2, 2, &[m11, m12, m12, m22])
    }

    /// Gravity torque G(q) of the two rods (gravity along −z).
    pub fn gravity_torque(phi1: f64, phi2: f64) -> DVector<f64> {
        let (m, l) = (MASS, LENGTH);
        let lc = l / 2.0;
        let c1 = phi1.cos();
        let c12 = (phi1 + phi2).cos();
        DVector::from_vec(vec![G * (m * lc * c1 + m * (l * c1 + lc * c12)), G * m * lc * c12])
    }
}
