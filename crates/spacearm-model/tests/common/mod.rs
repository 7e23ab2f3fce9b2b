//! Test utilities of the model crate: poses composed by hand, closeness assertions, the
//! parallel-axis term and the test data path (the seeded generators and hand-built rotations are
//! `spacearm_testutil`'s). Nothing here calls into the crate's kinematics or inertia code, so
//! tests can use it as an independent reference.
#![allow(dead_code)]

use nalgebra::{Matrix3, Vector3};
use spacearm_model::Placement;
use spacearm_testutil::rpy_matrix;

/// A rigid transform as a plain (rotation, translation) pair, composed by hand.
#[derive(Debug, Clone, Copy)]
pub struct Pose {
    pub r: Matrix3<f64>,
    pub p: Vector3<f64>,
}

impl Pose {
    pub fn identity() -> Self {
        Self { r: Matrix3::identity(), p: Vector3::zeros() }
    }
    pub fn from_placement(pl: &Placement) -> Self {
        Self { r: rpy_matrix(pl.rpy), p: Vector3::from(pl.xyz) }
    }
    pub fn from_iso(iso: &nalgebra::Isometry3<f64>) -> Self {
        Self { r: *iso.rotation.to_rotation_matrix().matrix(), p: iso.translation.vector }
    }
    /// `self * other`: `other` expressed in `self`'s parent frame.
    pub fn then(&self, other: &Pose) -> Pose {
        Pose { r: self.r * other.r, p: self.p + self.r * other.p }
    }
    pub fn apply(&self, x: Vector3<f64>) -> Vector3<f64> {
        self.p + self.r * x
    }
}

pub fn assert_mat_close(a: &Matrix3<f64>, b: &Matrix3<f64>, tol: f64, what: &str) {
    let scale = 1.0 + b.norm();
    assert!((a - b).norm() <= tol * scale, "{what}: got\n{a}\nexpected\n{b}");
}
pub fn assert_vec_close(a: &Vector3<f64>, b: &Vector3<f64>, tol: f64, what: &str) {
    let scale = 1.0 + b.norm();
    assert!((a - b).norm() <= tol * scale, "{what}: got {a:?}, expected {b:?}");
}
pub fn assert_pose_close(a: &Pose, b: &Pose, tol: f64, what: &str) {
    assert_mat_close(&a.r, &b.r, tol, &format!("{what} (rotation)"));
    assert_vec_close(&a.p, &b.p, tol, &format!("{what} (translation)"));
}

/// `|d|² I − d dᵀ`: the parallel-axis term per unit mass.
pub fn parallel_axis(d: Vector3<f64>) -> Matrix3<f64> {
    Matrix3::identity() * d.dot(&d) - d * d.transpose()
}

/// Path of a file under `tests/data/`.
pub fn data(path: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(path)
}
