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
        Self { mass, com: d * (0.5 * length), rotational: (Matrix3::identity() - d * d.transpose()) * i }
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
            b.rotational + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * b.mass
        };
        Self { mass, com, rotational: shift(self) + shift(other) }
    }

    /// Rotational inertia about the frame origin (not the CoM), kg·m².
    pub fn rotational_about_origin(&self) -> Matrix3<f64> {
        let c = self.com;
        self.rotational + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * self.mass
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
