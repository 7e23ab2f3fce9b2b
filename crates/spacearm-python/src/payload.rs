//! `spacearm.Payload`: a rigid payload held at the hand (SPEC §4.3).

use nalgebra::{Matrix3, Matrix6, Vector3};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use spacearm::dynamics::{DynamicsError, Payload as RustPayload};

use crate::convert::{array, float_array, matrix, na_out, scalar, vec_out};
use crate::errors::value_error;

/// A rigid payload held at the hand: `mass` (kg), `com` the offset of its centre of mass from the
/// hand point (m) and `inertia` its rotational inertia about that centre of mass (kg·m², a 3×3
/// matrix or its 3 principal moments; default zero: a point mass). `com` and `inertia` are in
/// world axes, like the world-aligned Jacobians they are combined with; use `in_world(R)` for
/// values given in the hand frame.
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
            Some(c) => Vector3::from(array::<3>(c, "com", "offset of the payload's CoM from the hand point, m")?),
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

    /// Offset of the CoM from the hand point, world axes, m. Shape (3,).
    #[getter]
    fn com<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, self.inner.com().as_slice())
    }

    /// Rotational inertia about the CoM, world axes, kg·m². Shape (3, 3).
    #[getter]
    fn inertia<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        na_out(py, &self.inner.inertia())
    }

    /// `W = [[m I, -m c×], [m c×, I_c - m c× c×]]`, the spatial inertia about the hand point
    /// (world axes; kg, kg·m, kg·m²). Shape (6, 6).
    fn spatial_inertia<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        na_out(py, &self.inner.spatial_inertia())
    }

    /// The payload with `com` and `inertia` read as given in the hand frame, whose world
    /// rotation is `rotation` (3, 3): `c_w = R c`, `I_w = R I Rᵀ`.
    fn in_world(&self, rotation: &Bound<'_, PyAny>) -> PyResult<Self> {
        let r = Matrix3::from_row_slice(&matrix(rotation, "rotation", 3, 3, "a rotation matrix")?);
        self.inner.in_world(&r).map(|inner| Payload { inner }).map_err(payload_error)
    }

    fn __repr__(&self) -> String {
        let c = self.inner.com();
        format!("Payload(mass={}, com=[{}, {}, {}])", self.inner.mass(), c.x, c.y, c.z)
    }
}

/// A 3×3 inertia from a (3, 3) matrix or (3,) principal moments.
fn inertia_matrix(obj: &Bound<'_, PyAny>) -> PyResult<Matrix3<f64>> {
    let a = float_array(obj, "inertia")?;
    match a.shape.as_slice() {
        [3] => Ok(Matrix3::from_diagonal(&Vector3::from(array::<3>(obj, "inertia", "principal moments, kg·m²")?))),
        _ => Ok(Matrix3::from_row_slice(&matrix(obj, "inertia", 3, 3, "rotational inertia about the CoM, kg·m²")?)),
    }
}

/// `W` from a `Payload` or a (6, 6) array-like (argument `arg`).
pub(crate) fn spatial_inertia_arg(obj: &Bound<'_, PyAny>, arg: &str) -> PyResult<Matrix6<f64>> {
    if let Ok(p) = obj.cast::<Payload>() {
        return Ok(p.get().inner.spatial_inertia());
    }
    let m = matrix(obj, arg, 6, 6, "a spatial inertia about the hand point, or a spacearm.Payload")?;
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
