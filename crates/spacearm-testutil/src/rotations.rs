//! Rotation matrices written out by hand (not through `nalgebra`'s Euler-angle code or the
//! model's), so tests can use them as an independent reference.

use nalgebra::Matrix3;

/// The rotation by `a` rad about x.
pub fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// The rotation by `a` rad about y.
pub fn rot_y(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// The rotation by `a` rad about z.
pub fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// URDF roll-pitch-yaw: `R = Rz(yaw) Ry(pitch) Rx(roll)` for `rpy = [roll, pitch, yaw]`.
pub fn rpy_matrix(rpy: [f64; 3]) -> Matrix3<f64> {
    rot_z(rpy[2]) * rot_y(rpy[1]) * rot_x(rpy[0])
}
