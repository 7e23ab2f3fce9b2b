//! Physical validation of each link and joint of a description, before topology is looked at.

use nalgebra::{Matrix3, SymmetricEigen};

use crate::description::{InertialSpec, JointSpec, JointSpecKind, LinkSpec};
use crate::error::ModelError;

/// Relative tolerance on principal moments for the positivity and triangle checks
/// (CAD exports round inertias; a violation below `1e-6·trace` is taken as rounding).
pub const INERTIA_REL_TOL: f64 = 1e-6;
/// Largest magnitude accepted for a mass (kg) and for an entry of a rotational inertia (kg·m²).
/// Real bodies are far below it (a 1e9 kg, 1 km asteroid has about 1e14 kg·m²); above it the
/// products the algorithms form (parallel-axis shifts `m |c|²`, composite inertias, `Jᵀ M J`)
/// could overflow double precision.
pub const MAX_INERTIA_MAGNITUDE: f64 = 1e20;
/// Axes whose norm is within this of 1 are normalized; others are rejected.
pub const AXIS_NORM_TOL: f64 = 1e-9;

fn finite(element: &'static str, name: &str, field: &'static str, value: f64) -> Result<(), ModelError> {
    if value.is_finite() { Ok(()) } else { Err(ModelError::NonFinite { element, name: name.into(), field, value }) }
}

pub(crate) fn link(l: &LinkSpec) -> Result<(), ModelError> {
    if l.name.is_empty() {
        return Err(ModelError::EmptyName { element: "a link" });
    }
    if let Some(inertial) = &l.inertial {
        self::inertial(&l.name, inertial)?;
    }
    Ok(())
}

fn inertial(link: &str, i: &InertialSpec) -> Result<(), ModelError> {
    for (field, v) in i.origin.values() {
        finite("link", link, field, v)?;
    }
    finite("link", link, "mass", i.mass)?;
    const NAMES: [&str; 6] = ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"];
    for (field, v) in NAMES.iter().zip(i.inertia) {
        finite("link", link, field, v)?;
    }
    if i.mass < 0.0 {
        return Err(ModelError::NegativeMass { link: link.into(), mass: i.mass });
    }
    if i.mass > MAX_INERTIA_MAGNITUDE {
        return Err(ModelError::InertiaTooLarge { link: link.into(), field: "mass", value: i.mass });
    }
    let m = i.matrix();
    if i.mass == 0.0 {
        return if m.iter().all(|x| *x == 0.0) { Ok(()) } else { Err(ModelError::InertiaWithoutMass { link: link.into() }) };
    }
    match check_rotational_inertia(&m) {
        Ok(_) => Ok(()),
        // Entries are finite (checked above).
        Err(InertiaDefect::NonFinite { value, .. } | InertiaDefect::TooLarge { value }) => {
            Err(ModelError::InertiaTooLarge { link: link.into(), field: "rotational inertia", value })
        }
        Err(InertiaDefect::NotPositive { moments }) => Err(ModelError::InertiaNotPositive { link: link.into(), moments }),
        Err(InertiaDefect::Triangle { moments }) => Err(ModelError::InertiaTriangle { link: link.into(), moments }),
    }
}

/// Why a rotational inertia cannot be a rigid body's ([`check_rotational_inertia`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InertiaDefect {
    /// The entry at (`row`, `col`) is NaN or infinite.
    NonFinite {
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// Its value.
        value: f64,
    },
    /// The largest entry magnitude, kg·m², is above [`MAX_INERTIA_MAGNITUDE`].
    TooLarge {
        /// That magnitude.
        value: f64,
    },
    /// A principal moment is negative beyond [`INERTIA_REL_TOL`] of their sum.
    NotPositive {
        /// Principal moments, ascending, kg·m².
        moments: [f64; 3],
    },
    /// The largest principal moment exceeds the sum of the other two beyond
    /// [`INERTIA_REL_TOL`] of their sum.
    Triangle {
        /// Principal moments, ascending, kg·m².
        moments: [f64; 3],
    },
}

/// The principal moments (ascending, kg·m²) of the symmetric rotational inertia `i` about a
/// centre of mass, or why no rigid body has it: an entry not finite or above
/// [`MAX_INERTIA_MAGNITUDE`], a negative moment, or a violated triangle inequality (both beyond
/// [`INERTIA_REL_TOL`] of the moments' sum). The test runs on `i / max|i_jk|`, whose entries are
/// at most 1, so neither it nor its tolerance can overflow or underflow, whatever the units: the
/// same verdict at 1e-9 and at 1e9 kg·m².
pub fn check_rotational_inertia(i: &Matrix3<f64>) -> Result<[f64; 3], InertiaDefect> {
    if let Some(k) = i.iter().position(|x| !x.is_finite()) {
        return Err(InertiaDefect::NonFinite { row: k % 3, col: k / 3, value: i[k] });
    }
    let scale = i.amax();
    if scale > MAX_INERTIA_MAGNITUDE {
        return Err(InertiaDefect::TooLarge { value: scale });
    }
    if scale == 0.0 {
        return Ok([0.0; 3]);
    }
    let eig = SymmetricEigen::new(i / scale).eigenvalues;
    let mut l = [eig[0], eig[1], eig[2]];
    l.sort_by(f64::total_cmp);
    let tol = INERTIA_REL_TOL * l.iter().map(|x| x.abs()).sum::<f64>();
    let moments = l.map(|x| x * scale);
    // A NaN eigenvalue (which finite input cannot give) fails too.
    if l[0].is_nan() || l[0] < -tol {
        return Err(InertiaDefect::NotPositive { moments });
    }
    // With sorted moments only the largest can exceed the sum of the other two.
    if l[2].is_nan() || l[2] > l[0] + l[1] + tol {
        return Err(InertiaDefect::Triangle { moments });
    }
    Ok(moments)
}

pub(crate) fn joint(j: &JointSpec) -> Result<(), ModelError> {
    if j.name.is_empty() {
        return Err(ModelError::EmptyName { element: "a joint" });
    }
    for (field, v) in j.origin.values() {
        finite("joint", &j.name, field, v)?;
    }
    for (field, v) in [("axis x", j.axis[0]), ("axis y", j.axis[1]), ("axis z", j.axis[2])] {
        finite("joint", &j.name, field, v)?;
    }
    let l = &j.limits;
    for (field, v) in [("lower limit", l.lower), ("upper limit", l.upper), ("velocity limit", l.velocity), ("effort limit", l.effort)] {
        if v.is_nan() {
            return Err(ModelError::NonFinite { element: "joint", name: j.name.clone(), field, value: v });
        }
    }
    // Infinite means "no limit": only -inf is meaningful below and +inf above.
    for (field, v, bad) in [("lower limit", l.lower, f64::INFINITY), ("upper limit", l.upper, f64::NEG_INFINITY)] {
        if v == bad {
            return Err(ModelError::NonFinite { element: "joint", name: j.name.clone(), field, value: v });
        }
    }
    // On every joint, fixed ones included: a negative bound means nothing (and −∞ would not
    // survive JSON, where an absent bound is +∞).
    for (field, v) in [("velocity", l.velocity), ("effort", l.effort)] {
        if v < 0.0 {
            return Err(ModelError::NegativeLimit { joint: j.name.clone(), field, value: v });
        }
    }
    match j.kind {
        JointSpecKind::Fixed => return Ok(()),
        JointSpecKind::Floating | JointSpecKind::Planar | JointSpecKind::Spherical => {
            return Err(ModelError::UnsupportedJoint { joint: j.name.clone(), kind: j.kind.as_str().into() });
        }
        JointSpecKind::Revolute | JointSpecKind::Continuous | JointSpecKind::Prismatic => {}
    }
    let norm = (j.axis[0].powi(2) + j.axis[1].powi(2) + j.axis[2].powi(2)).sqrt();
    if norm < 1e-12 {
        return Err(ModelError::ZeroAxis { joint: j.name.clone() });
    }
    if (norm - 1.0).abs() > AXIS_NORM_TOL {
        return Err(ModelError::NonUnitAxis { joint: j.name.clone(), axis: j.axis, norm });
    }
    if j.kind != JointSpecKind::Continuous && l.lower > l.upper {
        return Err(ModelError::LimitOrder { joint: j.name.clone(), lower: l.lower, upper: l.upper });
    }
    Ok(())
}
