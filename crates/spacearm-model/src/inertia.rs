//! Rigid-body inertia: mass, centre of mass and rotational inertia about it.

use nalgebra::{Isometry3, Matrix3, Matrix6, Vector3};
use serde::{Deserialize, Serialize};

/// Inertia of a rigid body, expressed in the frame of the body that carries it.
///
/// `rotational` is about the centre of mass `com`, in the body's axes (kg·m²).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Inertia {
    /// Mass in kg.
    pub mass: f64,
    /// Centre of mass in the body frame, m.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, body axes, kg·m².
    pub rotational: Matrix3<f64>,
}

impl Inertia {
    /// No mass at all.
    pub fn zero() -> Self {
        Self { mass: 0.0, com: Vector3::zeros(), rotational: Matrix3::zeros() }
    }

    /// A point mass at `com`.
    pub fn point(mass: f64, com: Vector3<f64>) -> Self {
        Self { mass, com, rotational: Matrix3::zeros() }
    }

    /// A uniform slender rod of `length` along the unit direction `dir` starting at the frame
    /// origin: CoM at mid-length, `m l²/12` about the two transverse axes.
    pub fn rod(mass: f64, length: f64, dir: Vector3<f64>) -> Self {
        let d = dir.normalize();
        let i = mass * length * length / 12.0;
        Self { mass, com: d * (0.5 * length), rotational: (Matrix3::identity() - outer(&d)) * i }
    }

    /// A uniform solid box with edge lengths `size` (m), centred at `com`.
    pub fn cuboid(mass: f64, size: Vector3<f64>, com: Vector3<f64>) -> Self {
        let (x, y, z) = (size.x * size.x, size.y * size.y, size.z * size.z);
        let k = mass / 12.0;
        Self { mass, com, rotational: Matrix3::from_diagonal(&Vector3::new(k * (y + z), k * (x + z), k * (x + y))) }
    }

    /// The same body seen from a parent frame: `pose` maps this body's frame into the parent's.
    pub fn transformed(&self, pose: &Isometry3<f64>) -> Self {
        let r = pose.rotation.to_rotation_matrix();
        let r = r.matrix();
        Self { mass: self.mass, com: (pose * nalgebra::Point3::from(self.com)).coords, rotational: r * self.rotational * r.transpose() }
    }

    /// Sum of two bodies rigidly joined (both expressed in the same frame): parallel-axis theorem.
    pub fn combined(&self, other: &Self) -> Self {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return Self { mass: 0.0, com: Vector3::zeros(), rotational: self.rotational + other.rotational };
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shift = |b: &Self| {
            let d = b.com - com;
            b.rotational + point_mass(b.mass, &d)
        };
        Self { mass, com, rotational: shift(self) + shift(other) }
    }

    /// Rotational inertia about the frame origin (not the CoM), kg·m².
    pub fn rotational_about_origin(&self) -> Matrix3<f64> {
        self.rotational + point_mass(self.mass, &self.com)
    }

    /// The 6×6 spatial inertia about the frame origin, `[v; ω]` ordering (docs/theory.md §4.3):
    /// `[[m I, −m c̃], [m c̃, I_c − m c̃ c̃]]`.
    pub fn spatial_matrix(&self) -> Matrix6<f64> {
        let m = self.mass;
        let cx = self.com.cross_matrix();
        let mut out = Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Matrix3::identity() * m));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-cx * m));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(cx * m));
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&(self.rotational - cx * cx * m));
        out
    }
}

/// `d dᵀ`, entry by entry.
///
/// Written out rather than as nalgebra's `d * d.transpose()`: with AVX2 enabled
/// (`-C target-cpu=x86-64-v3` or `native`), Rust 1.95 (LLVM 22.1) SLP-vectorized
/// `|c|² I − c cᵀ` inside `Data::new`'s loop over the bodies into wrong off-diagonal entries
/// (`−m c_z²` at (1, 2) for `c = (0, 0, c_z)`), so every mass matrix and RNEA of such a build was
/// wrong. `-C no-vectorize-slp` avoided it as well. `scripts/check-native-build.sh`
/// checks a native build against the baseline one.
fn outer(d: &Vector3<f64>) -> Matrix3<f64> {
    let (x, y, z) = (d.x, d.y, d.z);
    Matrix3::new(x * x, x * y, x * z, x * y, y * y, y * z, x * z, y * z, z * z)
}

/// The parallel-axis term `m (|c|² I − c cᵀ)` (kg·m²) of a point mass `m` at `c`, entry by entry
/// (see [`outer`] for why not by nalgebra's products).
fn point_mass(m: f64, c: &Vector3<f64>) -> Matrix3<f64> {
    let (xx, yy, zz) = (c.x * c.x, c.y * c.y, c.z * c.z);
    let (xy, xz, yz) = (c.x * c.y, c.x * c.z, c.y * c.z);
    Matrix3::new(yy + zz, -xy, -xz, -xy, xx + zz, -yz, -xz, -yz, xx + yy) * m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The written-out products against nalgebra's (`d dᵀ`, `−m c̃ c̃`) and the spatial matrix's
    /// rotational block `I_c − m c̃ c̃` (docs/theory.md §4.3).
    #[test]
    fn parallel_axis_terms_match_the_matrix_products() {
        let vectors = [Vector3::new(0.0, 0.0, 0.5), Vector3::new(0.3, -1.2, 2.5), Vector3::new(-4.0, 0.25, 1e-3), Vector3::zeros()];
        for c in vectors {
            assert_eq!(outer(&c), c * c.transpose(), "outer({c:?})");
            let cx = c.cross_matrix();
            let want = -(cx * cx) * 7.5;
            assert!((point_mass(7.5, &c) - want).amax() <= 1e-14 * want.amax().max(1.0), "point_mass({c:?})");
            let b = Inertia { mass: 7.5, com: c, rotational: Matrix3::new(2.0, 0.1, -0.2, 0.1, 3.0, 0.3, -0.2, 0.3, 4.0) };
            let block = b.spatial_matrix().fixed_view::<3, 3>(3, 3).into_owned();
            assert!((b.rotational_about_origin() - block).amax() <= 1e-13, "about origin, c = {c:?}");
        }
    }
}
