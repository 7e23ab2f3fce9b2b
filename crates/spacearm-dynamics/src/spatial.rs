//! Spatial algebra, linear part first (docs/theory.md §0): motions `[v; ω]`, forces `[f; n]`, rigid
//! transforms and rigid-body inertias in the compact forms of Featherstone, RBDA ch. 2.

use core::ops::{Add, AddAssign, Neg, Sub};

use nalgebra::{Isometry3, Matrix3, Matrix6, Vector3, Vector6};
use spacearm_model::Inertia;

use crate::sincos::sin_cos;

/// A spatial motion vector (twist or spatial acceleration): linear part `v`, angular part `w`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    /// Linear part (m/s, or m/s² for an acceleration), of the point at the frame origin.
    pub v: Vector3<f64>,
    /// Angular part (rad/s, or rad/s²).
    pub w: Vector3<f64>,
}

/// A spatial force vector (wrench): force `f`, moment `n`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Force {
    /// Force (N).
    pub f: Vector3<f64>,
    /// Moment about the frame origin (N·m).
    pub n: Vector3<f64>,
}

impl Motion {
    /// The zero motion.
    pub const ZERO: Motion = Motion { v: Vector3::new(0.0, 0.0, 0.0), w: Vector3::new(0.0, 0.0, 0.0) };
    /// `[v; w]`.
    #[inline]
    pub fn new(v: Vector3<f64>, w: Vector3<f64>) -> Self {
        Self { v, w }
    }
    /// From a 6-vector `[v; w]`, linear part first.
    #[inline]
    pub fn from_vector(x: &Vector6<f64>) -> Self {
        Self { v: x.fixed_rows::<3>(0).into(), w: x.fixed_rows::<3>(3).into() }
    }
    /// The 6-vector `[v; w]`, linear part first.
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(self.v.x, self.v.y, self.v.z, self.w.x, self.w.y, self.w.z)
    }
    /// `s · self`.
    #[inline]
    pub fn scale(&self, s: f64) -> Self {
        Self { v: self.v * s, w: self.w * s }
    }
    /// `self ×ₘ m` (RBDA Eq. 2.31, linear first).
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion { v: self.w.cross(&m.v) + self.v.cross(&m.w), w: self.w.cross(&m.w) }
    }
    /// `self ×* f` (RBDA Eq. 2.32, force first).
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force { f: self.w.cross(&f.f), n: self.w.cross(&f.n) + self.v.cross(&f.f) }
    }
    /// Power pairing `fᵀ m`.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.v.dot(&f.f) + self.w.dot(&f.n)
    }
}

impl Force {
    /// The zero force.
    pub const ZERO: Force = Force { f: Vector3::new(0.0, 0.0, 0.0), n: Vector3::new(0.0, 0.0, 0.0) };
    /// The 6-vector `[f; n]`, force first.
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(self.f.x, self.f.y, self.f.z, self.n.x, self.n.y, self.n.z)
    }
    /// From a 6-vector `[f; n]`, force first.
    #[inline]
    pub fn from_vector(x: &Vector6<f64>) -> Self {
        Self { f: x.fixed_rows::<3>(0).into(), n: x.fixed_rows::<3>(3).into() }
    }
}

macro_rules! vector_ops {
    ($t:ident, $a:ident, $b:ident) => {
        impl Add for $t {
            type Output = $t;
            #[inline]
            fn add(self, o: $t) -> $t {
                $t { $a: self.$a + o.$a, $b: self.$b + o.$b }
            }
        }
        impl Sub for $t {
            type Output = $t;
            #[inline]
            fn sub(self, o: $t) -> $t {
                $t { $a: self.$a - o.$a, $b: self.$b - o.$b }
            }
        }
        impl AddAssign for $t {
            #[inline]
            fn add_assign(&mut self, o: $t) {
                self.$a += o.$a;
                self.$b += o.$b;
            }
        }
        impl Neg for $t {
            type Output = $t;
            #[inline]
            fn neg(self) -> $t {
                $t { $a: -self.$a, $b: -self.$b }
            }
        }
    };
}
vector_ops!(Motion, v, w);
vector_ops!(Force, f, n);

/// A rigid transform: the pose of a child frame in a parent frame, `x_parent = rot · x_child + trans`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Se3 {
    /// Rotation: the child's axes in parent coordinates.
    pub rot: Matrix3<f64>,
    /// Translation: the child's origin in parent coordinates (m).
    pub trans: Vector3<f64>,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Se3 {
    /// The identity transform.
    pub const IDENTITY: Se3 = Se3 { rot: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0), trans: Vector3::new(0.0, 0.0, 0.0) };
    /// From an nalgebra isometry (unit quaternion + translation).
    pub fn from_isometry(iso: &Isometry3<f64>) -> Self {
        Self { rot: *iso.rotation.to_rotation_matrix().matrix(), trans: iso.translation.vector }
    }
    /// As an nalgebra isometry (the rotation matrix turned into a unit quaternion).
    pub fn to_isometry(&self) -> Isometry3<f64> {
        let r = nalgebra::Rotation3::from_matrix_unchecked(self.rot);
        Isometry3::from_parts(self.trans.into(), nalgebra::UnitQuaternion::from_rotation_matrix(&r))
    }
    /// `self ∘ other`.
    #[inline]
    pub fn compose(&self, o: &Se3) -> Se3 {
        Se3 { rot: self.rot * o.rot, trans: self.rot * o.trans + self.trans }
    }
    /// The inverse transform (parent pose in the child frame).
    #[inline]
    pub fn inverse(&self) -> Se3 {
        let rt = self.rot.transpose();
        Se3 { rot: rt, trans: -(rt * self.trans) }
    }
    /// A point given in the child frame, in parent coordinates.
    #[inline]
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot * p + self.trans
    }
    /// Motion given in the child frame, expressed in the parent frame.
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let w = self.rot * m.w;
        Motion { v: self.rot * m.v + self.trans.cross(&w), w }
    }
    /// Motion given in the parent frame, expressed in the child frame.
    #[inline]
    pub fn inv_act_motion(&self, m: &Motion) -> Motion {
        let rt = self.rot.transpose();
        Motion { v: rt * (m.v - self.trans.cross(&m.w)), w: rt * m.w }
    }
    /// Force given in the child frame, expressed in the parent frame.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let ff = self.rot * f.f;
        Force { f: ff, n: self.rot * f.n + self.trans.cross(&ff) }
    }
    /// Force given in the parent frame, expressed in the child frame.
    #[inline]
    pub fn inv_act_force(&self, f: &Force) -> Force {
        let rt = self.rot.transpose();
        Force { f: rt * f.f, n: rt * (f.n - self.trans.cross(&f.f)) }
    }
    /// The 6×6 motion transform (child coordinates → parent coordinates).
    pub fn motion_matrix(&self) -> Matrix6<f64> {
        let mut x = Matrix6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        x.fixed_view_mut::<3, 3>(0, 3).copy_from(&(self.trans.cross_matrix() * self.rot));
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rot);
        x
    }
}

/// Rigid-body inertia about a frame origin in compact form: mass `m`, first moment
/// `h = m c`, rotational inertia `i` about the origin (RBDA §2.13).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SpatialInertia {
    /// Mass (kg).
    pub m: f64,
    /// First moment `m c` about the frame origin (kg·m).
    pub h: Vector3<f64>,
    /// Rotational inertia about the frame origin (kg·m²).
    pub i: Matrix3<f64>,
}

impl SpatialInertia {
    /// No mass, no inertia.
    pub const ZERO: SpatialInertia = SpatialInertia { m: 0.0, h: Vector3::new(0.0, 0.0, 0.0), i: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0) };

    /// From a model body inertia (mass, CoM, rotational inertia about the CoM), about the body
    /// frame's origin.
    pub fn from_inertia(b: &Inertia) -> Self {
        Self { m: b.mass, h: b.com * b.mass, i: b.rotational_about_origin() }
    }
    /// `I m` = `[m v − h × ω; h × v + I ω]`.
    #[inline]
    pub fn mul_motion(&self, x: &Motion) -> Force {
        Force { f: x.v * self.m - self.h.cross(&x.w), n: self.h.cross(&x.v) + self.i * x.w }
    }
    /// The same inertia expressed in the parent frame of `x` (x: child pose in parent).
    #[inline(always)]
    pub fn transformed(&self, x: &Se3) -> SpatialInertia {
        // From I_c = I_o + m c̃ c̃ with c' = R c + p: I_o' = R I_o Rᵀ − (h̃' p̃ + p̃ h̃') − m p̃ p̃,
        // h' = R h. With ã b̃ = b aᵀ − (a·b) 1 and u = h' + (m/2) p this is
        // I_o' = R I_o Rᵀ − (p uᵀ + u pᵀ) + 2 (p·u) 1.
        let hr = x.rot * self.h;
        let p = &x.trans;
        let u = hr + p * (self.m * 0.5);
        let pu2 = 2.0 * p.dot(&u);
        let a = x.rot * self.i;
        let mut i = Matrix3::zeros();
        for r in 0..3 {
            for c in r..3 {
                let rir = a[(r, 0)] * x.rot[(c, 0)] + a[(r, 1)] * x.rot[(c, 1)] + a[(r, 2)] * x.rot[(c, 2)];
                let e = rir - (p[r] * u[c] + u[r] * p[c]) + if r == c { pu2 } else { 0.0 };
                i[(r, c)] = e;
                i[(c, r)] = e;
            }
        }
        SpatialInertia { m: self.m, h: hr + p * self.m, i }
    }
    /// [`Self::transformed`] for a pure translation `p` (no rotation).
    #[inline(always)]
    pub fn translated(&self, p: &Vector3<f64>) -> SpatialInertia {
        let u = self.h + p * (self.m * 0.5);
        let pu2 = 2.0 * p.dot(&u);
        let mut i = self.i;
        for r in 0..3 {
            for c in r..3 {
                let e = self.i[(r, c)] - (p[r] * u[c] + u[r] * p[c]) + if r == c { pu2 } else { 0.0 };
                i[(r, c)] = e;
                i[(c, r)] = e;
            }
        }
        SpatialInertia { m: self.m, h: self.h + p * self.m, i }
    }
    /// `self += o` (both about the same origin, in the same axes): the composite body.
    #[inline]
    pub fn add_assign(&mut self, o: &SpatialInertia) {
        self.m += o.m;
        self.h += o.h;
        self.i += o.i;
    }
    /// The 6×6 matrix `[[m I, −h̃], [h̃, I]]` (docs/theory.md §4.3's `W` form).
    pub fn matrix(&self) -> Matrix6<f64> {
        let mut out = Matrix6::zeros();
        let hx = self.h.cross_matrix();
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Matrix3::identity() * self.m));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-hx));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&hx);
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.i);
        out
    }
}

/// Rotation by `angle` about the unit `axis` (Rodrigues).
#[inline]
pub fn axis_angle(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = sin_cos(angle);
    let k = axis.cross_matrix();
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

/// The rotation vector `θ a` of a rotation matrix `R = exp(θ ã)` (the logarithm of SO(3)),
/// `θ ∈ [0, π]`: the inverse of [`axis_angle`].
///
/// Accurate to rounding at every angle. `θ = atan2(‖s‖, c)` with `s = vee(R − Rᵀ)/2 = sin θ a`
/// and `c = (tr R − 1)/2 = cos θ`; up to `π/2` the vector is `s θ / sin θ`; beyond, where `s`
/// loses relative accuracy, the axis comes from the symmetric part
/// `(R + Rᵀ)/2 − c I = (1 − c) a aᵀ` (its largest column), signed as `s`. (`acos(c)` alone, as
/// nalgebra 0.35's `Rotation3::angle` and `scaled_axis` compute it, resolves no angle below
/// `√(2ε) ≈ 2e-8` rad: a residual of 1e-10 rad reads as 0 or 2e-8.)
pub fn rotation_vector(r: &Matrix3<f64>) -> Vector3<f64> {
    let s = 0.5 * Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]);
    let c = 0.5 * (r.trace() - 1.0);
    let sn = s.norm();
    let theta = sn.atan2(c);
    if c >= 0.0 {
        // θ ≤ π/2: θ / sin θ ∈ [1, π/2]; at θ = 0 exactly, s = 0.
        return if sn > 0.0 { s * (theta / sn) } else { Vector3::zeros() };
    }
    // θ > π/2: `(1 − c) aᵢ aⱼ` from the symmetric part, column of the largest `aᵢ²`.
    let sym = |i: usize, j: usize| 0.5 * (r[(i, j)] + r[(j, i)]) - if i == j { c } else { 0.0 };
    let k = (0..3).max_by(|&i, &j| sym(i, i).total_cmp(&sym(j, j))).unwrap_or(0);
    let col = Vector3::new(sym(0, k), sym(1, k), sym(2, k));
    let norm = col.norm();
    if norm == 0.0 {
        return Vector3::zeros();
    }
    let axis = col / norm;
    // The sign of `a` is that of `s` (sin θ > 0); at θ = π exactly both signs are the same rotation.
    let sign = if axis.dot(&s) < 0.0 { -1.0 } else { 1.0 };
    axis * (sign * theta)
}
