//! The one place joint types live (RBDA §4.4, `jcalc`): the joint transform `λXᵢ(q)` and the
//! motion subspace `Sᵢ` of a revolute or prismatic joint, specialized once per model for axes
//! that are exactly `±x`, `±y` or `±z` (the usual URDF case), with a general-axis fallback.

use nalgebra::{Matrix3, Vector3};
use spacearm_model::Joint;

use crate::sincos::sin_cos;
use crate::spatial::{Force, Motion, Se3, SpatialInertia, axis_angle};

/// Where the unit axis points, classified exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Axis {
    /// `σ eₖ`: coordinate `k` with sign `σ = ±1`.
    Canonical {
        k: usize,
        sign: f64,
    },
    General(Vector3<f64>),
}

impl Axis {
    fn classify(a: &Vector3<f64>) -> Axis {
        for k in 0..3 {
            let (o1, o2) = ((k + 1) % 3, (k + 2) % 3);
            if a[o1] == 0.0 && a[o2] == 0.0 && a[k].abs() == 1.0 {
                return Axis::Canonical { k, sign: a[k] };
            }
        }
        Axis::General(*a)
    }
}

/// A one-degree-of-freedom joint: its placement `λX_J` at `q = 0` and its axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct JointModel {
    pub placement: Se3,
    pub axis: Axis,
    pub prismatic: bool,
    /// The placement's rotation is exactly the identity (no 3×3 product needed).
    placement_rot_identity: bool,
}

impl JointModel {
    pub fn new(joint: &Joint) -> Self {
        let placement = Se3::from_isometry(&joint.placement);
        let placement_rot_identity = placement.rot == Matrix3::identity();
        Self { placement, axis: Axis::classify(&joint.axis), prismatic: joint.is_prismatic(), placement_rot_identity }
    }

    /// `Some((k, σ))` for a revolute joint about `σ eₖ` with an unrotated placement: then
    /// `λRᵢ = rot_k(σq)` and every transform by it mixes two coordinates (see `crate::rnea`).
    #[inline(always)]
    pub fn unrotated_canonical_revolute(&self) -> Option<(usize, f64)> {
        match self.axis {
            Axis::Canonical { k, sign } if !self.prismatic && self.placement_rot_identity => Some((k, sign)),
            _ => None,
        }
    }

    /// The unit axis in the body frame.
    #[inline]
    pub fn axis_vector(&self) -> Vector3<f64> {
        match self.axis {
            Axis::Canonical { k, sign } => {
                let mut a = Vector3::zeros();
                a[k] = sign;
                a
            }
            Axis::General(a) => a,
        }
    }

    /// `Sᵢ` in the body frame.
    #[inline]
    pub fn subspace(&self) -> Motion {
        let a = self.axis_vector();
        if self.prismatic { Motion::new(a, Vector3::zeros()) } else { Motion::new(Vector3::zeros(), a) }
    }

    /// `Sᵢ q̇`.
    #[inline]
    pub fn motion(&self, qd: f64) -> Motion {
        self.subspace().scale(qd)
    }

    /// `Sᵢᵀ f` (one component for a canonical axis).
    #[inline]
    pub fn dot_force(&self, f: &Force) -> f64 {
        let m = if self.prismatic { &f.f } else { &f.n };
        match self.axis {
            Axis::Canonical { k, sign } => sign * component(m, k),
            Axis::General(a) => a.dot(m),
        }
    }

    /// `I Sᵢ` for an inertia `I` in the body frame: for a canonical axis one column of the 6×6
    /// inertia, no product (revolute `σ[eₖ × h; I eₖ]`, prismatic `σ[m eₖ; h × eₖ]`).
    #[inline(always)]
    pub fn inertia_times_subspace(&self, ic: &SpatialInertia) -> Force {
        match self.axis {
            Axis::Canonical { k, sign } => {
                let h = &ic.h;
                let ek_x_h = match k {
                    0 => Vector3::new(0.0, -h.z, h.y),
                    1 => Vector3::new(h.z, 0.0, -h.x),
                    _ => Vector3::new(-h.y, h.x, 0.0),
                };
                if self.prismatic {
                    let mut f = Vector3::zeros();
                    f[k] = sign * ic.m;
                    Force { f, n: ek_x_h * -sign }
                } else {
                    Force { f: ek_x_h * sign, n: column(&ic.i, k) * sign }
                }
            }
            Axis::General(_) => ic.mul_motion(&self.subspace()),
        }
    }

    /// `λXᵢ* I iXλ`: an inertia in this body's frame expressed in the parent's (as
    /// [`SpatialInertia::transformed`]). For a canonical revolute axis with an unrotated placement,
    /// `li.rot` is a rotation about `eₖ` (see [`Self::poses`]): `R I Rᵀ` mixes two rows and two
    /// columns instead of two 3×3 products.
    #[inline(always)]
    pub fn inertia_to_parent(&self, li: &Se3, ic: &SpatialInertia) -> SpatialInertia {
        match self.axis {
            Axis::Canonical { k, .. } if !self.prismatic && self.placement_rot_identity => match k {
                0 => inertia_rot_translate::<1, 2>(li, ic),
                1 => inertia_rot_translate::<2, 0>(li, ic),
                _ => inertia_rot_translate::<0, 1>(li, ic),
            },
            _ => ic.transformed(li),
        }
    }

    /// `x.rot · axis` for a pose `x` of the body (a column of `x.rot` for a canonical axis).
    #[inline]
    pub fn rotate_axis(&self, rot: &Matrix3<f64>) -> Vector3<f64> {
        match self.axis {
            Axis::Canonical { k, sign } => column(rot, k) * sign,
            Axis::General(a) => rot * a,
        }
    }

    /// `⁰Sᵢ = ⁰Xᵢ Sᵢ`: the motion subspace in world coordinates, given the body's world pose.
    #[inline]
    pub fn world_subspace(&self, o_x: &Se3) -> Motion {
        let a = self.rotate_axis(&o_x.rot);
        if self.prismatic { Motion::new(a, Vector3::zeros()) } else { Motion::new(o_x.trans.cross(&a), a) }
    }

    /// `λXᵢ(q) = λX_J X_J(q)` (RBDA Table 4.1: rotation about or translation along the axis).
    #[inline]
    pub fn transform(&self, q: f64) -> Se3 {
        let p = &self.placement;
        if self.prismatic {
            return Se3 { rot: p.rot, trans: p.trans + self.rotate_axis(&p.rot) * q };
        }
        match self.axis {
            Axis::Canonical { k, sign } => Se3 { rot: rotate_columns(&p.rot, k, sin_cos(sign * q)), trans: p.trans },
            Axis::General(a) => Se3 { rot: p.rot * axis_angle(&a, q), trans: p.trans },
        }
    }

    /// `(λXᵢ(q), ⁰Xᵢ = ⁰Xλ λXᵢ)` given the parent's world pose `o_parent`.
    #[inline(always)]
    pub fn poses(&self, q: f64, o_parent: &Se3) -> (Se3, Se3) {
        match self.axis {
            Axis::Canonical { k, sign } if !self.prismatic && self.placement_rot_identity => {
                // ⁰Rᵢ = ⁰Rλ rot_k(σq): two columns instead of a 3×3 product.
                let sc = sin_cos(sign * q);
                let li = Se3 { rot: rotate_columns(&self.placement.rot, k, sc), trans: self.placement.trans };
                let o = Se3 { rot: rotate_columns(&o_parent.rot, k, sc), trans: o_parent.transform_point(&li.trans) };
                (li, o)
            }
            _ => {
                let li = self.transform(q);
                (li, o_parent.compose(&li))
            }
        }
    }
}

/// `R · rot_k(θ)` with `(sin θ, cos θ)`: a rotation about coordinate axis `k` mixes only the
/// other two columns (constant indices, so the matrix stays in registers).
#[inline(always)]
fn rotate_columns(r: &Matrix3<f64>, k: usize, sc: (f64, f64)) -> Matrix3<f64> {
    match k {
        0 => mix_columns::<1, 2>(r, sc),
        1 => mix_columns::<2, 0>(r, sc),
        _ => mix_columns::<0, 1>(r, sc),
    }
}

#[inline(always)]
fn mix_columns<const I: usize, const J: usize>(r: &Matrix3<f64>, (s, c): (f64, f64)) -> Matrix3<f64> {
    let mut out = *r;
    for row in 0..3 {
        let (a, b) = (r[(row, I)], r[(row, J)]);
        out[(row, I)] = a * c + b * s;
        out[(row, J)] = b * c - a * s;
    }
    out
}

/// Coordinate `k` of `x`, `k` dispatched to a constant index.
#[inline(always)]
fn component(x: &Vector3<f64>, k: usize) -> f64 {
    match k {
        0 => x.x,
        1 => x.y,
        _ => x.z,
    }
}

/// Column `k` of `r`, `k` dispatched to a constant index.
#[inline(always)]
fn column(r: &Matrix3<f64>, k: usize) -> Vector3<f64> {
    match k {
        0 => r.fixed_view::<3, 1>(0, 0).into_owned(),
        1 => r.fixed_view::<3, 1>(0, 1).into_owned(),
        _ => r.fixed_view::<3, 1>(0, 2).into_owned(),
    }
}

/// `R x` for `R` a rotation in the `(A, B)` plane with `R[A][A] = R[B][B] = c`, `R[B][A] = s`,
/// `R[A][B] = −s` (the other entries exactly 0 and 1).
#[inline(always)]
pub(crate) fn rot_plane<const A: usize, const B: usize>(c: f64, s: f64, x: &Vector3<f64>) -> Vector3<f64> {
    let mut out = *x;
    out[A] = c * x[A] - s * x[B];
    out[B] = s * x[A] + c * x[B];
    out
}

/// `λXᵢ` of an unrotated canonical revolute joint about `e_K`, `K` the axis normal to the
/// `(A, B)` plane (`(A, B, K)` cyclic): the rotation as `(cos σq, sin σq)` and the placement's
/// translation. Applying it mixes two coordinates per vector (8 flops instead of 15 for a 3×3
/// product), and the joint motion `Sᵢq̇ᵢ = [0; σq̇ᵢ e_K]` touches one.
#[derive(Clone, Copy)]
pub(crate) struct PlaneTransform<const A: usize, const B: usize> {
    pub c: f64,
    pub s: f64,
    pub trans: Vector3<f64>,
}

impl<const A: usize, const B: usize> PlaneTransform<A, B> {
    /// The joint transform read back from a stored `λXᵢ` of this structure.
    #[inline(always)]
    pub fn of(li: &Se3) -> Self {
        PlaneTransform { c: li.rot[(A, A)], s: li.rot[(B, A)], trans: li.trans }
    }
    #[inline(always)]
    pub fn se3(&self) -> Se3 {
        let mut rot = Matrix3::identity();
        rot[(A, A)] = self.c;
        rot[(B, B)] = self.c;
        rot[(B, A)] = self.s;
        rot[(A, B)] = -self.s;
        Se3 { rot, trans: self.trans }
    }
    /// As [`Se3::inv_act_motion`]: `[Rᵀ(v − p × ω); Rᵀω]`.
    #[inline(always)]
    pub fn inv_act_motion(&self, m: &Motion) -> Motion {
        let v = m.v - self.trans.cross(&m.w);
        Motion { v: rot_plane::<A, B>(self.c, -self.s, &v), w: rot_plane::<A, B>(self.c, -self.s, &m.w) }
    }
    /// As [`Se3::act_force`]: `[R f; R n + p × R f]`.
    #[inline(always)]
    pub fn act_force(&self, f: &Force) -> Force {
        let ff = rot_plane::<A, B>(self.c, self.s, &f.f);
        Force { f: ff, n: rot_plane::<A, B>(self.c, self.s, &f.n) + self.trans.cross(&ff) }
    }
}

/// `x × w e_K` for `(A, B, K)` cyclic: `[w x_B, −w x_A, 0]` in the `(A, B, K)` slots.
#[inline(always)]
pub(crate) fn cross_axis<const A: usize, const B: usize>(x: &Vector3<f64>, w: f64) -> Vector3<f64> {
    let mut out = Vector3::zeros();
    out[A] = w * x[B];
    out[B] = -w * x[A];
    out
}

/// [`SpatialInertia::transformed`] for `li.rot` a rotation in the `(A, B)` plane: `R I Rᵀ`
/// mixes rows `A`, `B` then columns `A`, `B`; then the translation.
#[inline(always)]
fn inertia_rot_translate<const A: usize, const B: usize>(li: &Se3, ic: &SpatialInertia) -> SpatialInertia {
    let (c, s) = (li.rot[(A, A)], li.rot[(B, A)]);
    let mut i = ic.i;
    for col in 0..3 {
        let (a, b) = (i[(A, col)], i[(B, col)]);
        i[(A, col)] = c * a - s * b;
        i[(B, col)] = s * a + c * b;
    }
    for row in 0..3 {
        let (a, b) = (i[(row, A)], i[(row, B)]);
        i[(row, A)] = c * a - s * b;
        i[(row, B)] = s * a + c * b;
    }
    SpatialInertia { m: ic.m, h: rot_plane::<A, B>(c, s, &ic.h), i }.translated(&li.trans)
}
