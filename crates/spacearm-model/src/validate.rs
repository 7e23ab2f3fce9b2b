//! Physical validation of each link and joint of a description, before topology is looked at.

use nalgebra::SymmetricEigen;

use crate::description::{InertialSpec, JointSpec, JointSpecKind, LinkSpec};
use crate::error::ModelError;

/// Relative tolerance on principal moments for the positivity and triangle checks
/// (CAD exports round inertias; a violation below `1e-6·trace` is taken as rounding).
pub const INERTIA_REL_TOL: f64 = 1e-6;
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
    let m = i.matrix();
    if i.mass == 0.0 {
        return if m.iter().all(|x| *x == 0.0) { Ok(()) } else { Err(ModelError::InertiaWithoutMass { link: link.into() }) };
    }
    let eig = SymmetricEigen::new(m).eigenvalues;
    let mut moments = [eig[0], eig[1], eig[2]];
    moments.sort_by(f64::total_cmp);
    let tol = INERTIA_REL_TOL * moments.iter().map(|x| x.abs()).sum::<f64>();
    if moments[0] < -tol {
        return Err(ModelError::InertiaNotPositive { link: link.into(), moments });
    }
    // With sorted moments only the largest can exceed the sum of the other two.
    if moments[2] > moments[0] + moments[1] + tol {
        return Err(ModelError::InertiaTriangle { link: link.into(), moments });
    }
    Ok(())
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
    for (field, v) in [("velocity", l.velocity), ("effort", l.effort)] {
        if v < 0.0 {
            return Err(ModelError::NegativeLimit { joint: j.name.clone(), field, value: v });
        }
    }
    Ok(())
}
