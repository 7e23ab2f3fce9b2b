//! `spacearm.Payload`: a rigid payload held at the hand, in the hand frame (docs/theory.md §4.3).

use nalgebra::{Matrix3, Matrix6, Vector3};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use spacearm::dynamics::{DynamicsError, Payload as RustPayload};

use crate::convert::{array, float_array, matrix, na_out, scalar, vec_out};
use crate::errors::value_error;

/// A rigid payload held at the hand, described in the frame that holds it (the hand frame, so
/// the description does not change when the arm moves): `mass` (kg), `com` the offset of its
/// centre of mass from the hand frame's origin (m) and `inertia` its rotational inertia about
/// that centre of mass (kg·m², a 3×3 matrix or its 3 principal moments; default zero: a point
/// mass), both in hand axes. Every method that takes a payload and a posture rotates it into
/// world axes at that posture itself (docs/theory.md §4.3).
#[pyclass(frozen, module = "spacearm._spacearm", name = "Payload")]
#[derive(Clone)]
pub struct Payload {
    pub(crate) inner: RustPayload,
}

fn payload_error(e: DynamicsError) -> PyErr {
    match e {
        DynamicsError::BadPayload { field, reason } => value_error(field, reason),
        other => crate::errors::dynamics_error(other),
    }
}

#[pymethods]
impl Payload {
    #[new]
    #[pyo3(signature = (mass, com = None, inertia = None))]
    fn new(mass: &Bound<'_, PyAny>, com: Option<&Bound<'_, PyAny>>, inertia: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let mass = scalar(mass, "mass", "kg, > 0")?;
        let com = match com {
            None => Vector3::zeros(),
            Some(c) => Vector3::from(array::<3>(c, "com", "offset of the payload's CoM from the hand frame's origin, hand axes, m")?),
        };
        let inertia = match inertia {
            None => Matrix3::zeros(),
            Some(i) => inertia_matrix(i)?,
        };
        RustPayload::new(mass, com, inertia).map(|inner| Payload { inner }).map_err(payload_error)
    }

    /// Mass, kg.
    #[getter]
    fn mass(&self) -> f64 {
        self.inner.mass()
    }

    /// Offset of the CoM from the hand frame's origin, hand axes, m. Shape (3,).
    #[getter]
    fn com<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, self.inner.com().as_slice())
    }

    /// Rotational inertia about the CoM, hand axes, kg·m². Shape (3, 3).
    #[getter]
    fn inertia<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        na_out(py, &self.inner.inertia())
    }

    /// `W = [[m I, -m c×], [m c×, I_c - m c× c×]]`, the spatial inertia about the hand point
    /// (kg, kg·m, kg·m²), shape (6, 6): in hand axes, or, given the hand frame's world rotation
    /// `rotation` (3, 3; world ← hand), world-aligned at the hand point (`c = R c_h`,
    /// `I_c = R I_h Rᵀ`), as the free-flying quantities use it.
    #[pyo3(signature = (rotation = None))]
    fn spatial_inertia<'py>(&self, py: Python<'py>, rotation: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        match rotation {
            None => na_out(py, &self.inner.spatial_inertia()),
            Some(r) => na_out(py, &self.inner.spatial_inertia_world(&rotation_arg(r)?)),
        }
    }

    fn __repr__(&self) -> String {
        let c = self.inner.com();
        format!("Payload(mass={}, com=[{}, {}, {}])", self.inner.mass(), c.x, c.y, c.z)
    }
}

/// A rotation matrix (3, 3): orthonormal with determinant +1 within 1e-9.
pub(crate) fn rotation_arg(obj: &Bound<'_, PyAny>) -> PyResult<Matrix3<f64>> {
    let r = Matrix3::from_row_slice(&matrix(obj, "rotation", 3, 3, "a rotation matrix (world ← hand)")?);
    let orthonormal = (r.transpose() * r - Matrix3::identity()).abs().max() <= 1e-9;
    if !(orthonormal && r.determinant() > 0.0) {
        return Err(value_error("rotation", format!("is not a rotation matrix (orthonormal, determinant +1): {r:?}")));
    }
    Ok(r)
}

/// A 3×3 inertia from a (3, 3) matrix or (3,) principal moments.
fn inertia_matrix(obj: &Bound<'_, PyAny>) -> PyResult<Matrix3<f64>> {
    let a = float_array(obj, "inertia")?;
    match a.shape.as_slice() {
        [3] => Ok(Matrix3::from_diagonal(&Vector3::from(array::<3>(obj, "inertia", "principal moments along the hand axes, kg·m²")?))),
        _ => Ok(Matrix3::from_row_slice(&matrix(obj, "inertia", 3, 3, "rotational inertia about the CoM, hand axes, kg·m²")?)),
    }
}

/// `W` world-aligned at the hand point from a `Payload` (hand frame, rotated by the hand frame's
/// world rotation `hand_rotation`) or a (6, 6) array-like taken as already world-aligned
/// (argument `arg`).
pub(crate) fn spatial_inertia_arg(obj: &Bound<'_, PyAny>, arg: &str, hand_rotation: &Matrix3<f64>) -> PyResult<Matrix6<f64>> {
    if let Ok(p) = obj.cast::<Payload>() {
        return Ok(p.get().inner.spatial_inertia_world(hand_rotation));
    }
    let m = matrix(obj, arg, 6, 6, "a spacearm.Payload (hand frame), or a spatial inertia about the hand point in world axes")?;
    Ok(Matrix6::from_row_slice(&m))
}

/// A `Payload` from a `Payload` or a mass in kg (a point mass at the hand point).
pub(crate) fn payload_arg(obj: &Bound<'_, PyAny>, arg: &str) -> PyResult<RustPayload> {
    if let Ok(p) = obj.cast::<Payload>() {
        return Ok(p.get().inner);
    }
    let mass = scalar(obj, arg, "a spacearm.Payload, or a mass in kg for a point mass at the hand point")?;
    RustPayload::point_mass(mass).map_err(|e| match e {
        DynamicsError::BadPayload { reason, .. } => value_error(arg, format!("mass {reason}")),
        other => crate::errors::dynamics_error(other),
    })
}
