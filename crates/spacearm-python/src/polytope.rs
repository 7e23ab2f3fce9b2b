//! `spacearm.Polytope`: the exact IME, DME or MFE over the torque box at one posture
//! (docs/theory.md §7).

use nalgebra::DVector;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use std::sync::Arc;

use spacearm::capability::{CapabilityRequest, CapabilityWorkspace, Ellipsoid as RustEllipsoid, Polytope as RustPolytope, Reach, TaskAxes};
use spacearm::dynamics::Data;
use spacearm::model::Model;

use crate::convert::{na_out, vec_out, vector};
use crate::ellipsoid::{Ellipsoid, Kind};
use crate::errors::capability_error;

/// The exact set of task wrenches (IME, MFE; N and N·m) or accelerations (DME; m/s², rad/s²)
/// within the torque box `|τᵢ| ≤ τᵢ^lim`, in the coordinates `task_axes`: the paper variant's
/// box section `{x : |Q x + b| ≤ τ^lim}` or the torque-optimal forward zonotope
/// (docs/theory.md §7). It contains the ellipsoid of the same call and lies within √N times it.
///
/// `vertices` (V, M), `halfspaces` → `(A, b)` with `A x ≤ b` (unit rows, irredundant),
/// `faces` (F, 3) vertex indices of the outward triangulated boundary for M = 3, `boundary`
/// (V, M) the counter-clockwise polygon for M = 2, `volume`, `center`, `empty`.
#[pyclass(frozen, module = "spacearm._spacearm", name = "Polytope")]
pub struct Polytope {
    pub(crate) inner: RustPolytope,
    pub(crate) kind: Kind,
    pub(crate) task_axes: TaskAxes,
    /// `"paper"` or `"torque_optimal"`.
    pub(crate) variant: &'static str,
    /// Where the ellipsoid of the same request comes from (computed when asked for).
    pub(crate) source: Source,
}

/// The inputs of the call that made a polytope, for its `ellipsoid` (computed on access: most
/// callers never ask, and it costs as much again as a small polytope).
pub(crate) struct Source {
    pub(crate) model: Arc<Model>,
    pub(crate) data: Data,
    pub(crate) request: CapabilityRequest,
    pub(crate) q: Vec<f64>,
}

impl Source {
    fn ellipsoid(&self) -> Option<RustEllipsoid> {
        let mut data = self.data.clone();
        let mut ws = CapabilityWorkspace::new(&self.model, &self.request).ok()?;
        ws.evaluate(&self.model, &mut data, &self.q).ok().cloned()
    }
}

impl Polytope {
    pub(crate) fn new(inner: RustPolytope, kind: Kind, task_axes: TaskAxes, variant: &'static str, source: Source) -> Self {
        Polytope { inner, kind, task_axes, variant, source }
    }

    fn point(&self, d: &Bound<'_, PyAny>, arg: &str) -> PyResult<DVector<f64>> {
        let m = self.inner.dim();
        Ok(DVector::from_vec(vector(d, arg, m, &format!("one entry per task axis {}", self.axes_str()))?))
    }

    fn axes_str(&self) -> String {
        format!("[{}]", self.task_axes.axes().iter().map(|a| a.name()).collect::<Vec<_>>().join(", "))
    }
}

#[pymethods]
impl Polytope {
    /// The vertices (V, M), each once; counter-clockwise for a 2-D polygon. (0, M) when empty.
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        na_out(py, self.inner.vertices())
    }

    /// `(A, b)`: the half-spaces `A x ≤ b`, `A` (k, M) with unit rows (each a facet), `b` (k,).
    #[getter]
    #[allow(clippy::type_complexity)] // the (A, b) pair of arrays Python receives
    fn halfspaces<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>)> {
        let (a, b) = self.inner.halfspaces();
        Ok((na_out(py, a)?, vec_out(py, b.as_slice())))
    }

    /// For a full 3-D polytope, the boundary triangles (F, 3) as row indices into `vertices`,
    /// counter-clockwise seen from outside; `None` otherwise.
    #[getter]
    fn faces<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<i64>>>> {
        let Some(faces) = self.inner.faces() else { return Ok(None) };
        let flat: Vec<i64> = faces.iter().flat_map(|f| f.iter().map(|&i| i as i64)).collect();
        Ok(Some(PyArray1::from_vec(py, flat).reshape([faces.len(), 3])?))
    }

    /// For a full 2-D polygon, its vertices (V, 2) in counter-clockwise order; `None` otherwise.
    #[getter]
    fn boundary<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        self.inner.boundary_2d().map(|b| na_out(py, b)).transpose()
    }

    /// M-dimensional volume in the product of the task units (area for M = 2); 0 when empty or
    /// flat.
    #[getter]
    fn volume(&self) -> f64 {
        self.inner.volume()
    }

    /// The point lengths are measured from (M,): a zonotope's center of symmetry, a box section's
    /// vertex centroid.
    #[getter]
    fn center<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, self.inner.center().as_slice())
    }

    /// True when no task quantity is reachable (the bias torque alone exceeds a limit).
    #[getter]
    fn empty(&self) -> bool {
        self.inner.is_empty()
    }

    /// Task dimension M.
    #[getter]
    fn dim(&self) -> usize {
        self.inner.dim()
    }

    /// Dimension of the polytope itself: M when full, less when flat.
    #[getter]
    fn affine_dim(&self) -> usize {
        self.inner.affine_dim()
    }

    /// The task axes, e.g. `["vx", "vz"]`.
    #[getter]
    fn task_axes(&self) -> Vec<&'static str> {
        self.task_axes.axes().iter().map(|a| a.name()).collect()
    }

    /// `"ime"`, `"dme"` or `"mfe"`.
    #[getter]
    fn kind(&self) -> &'static str {
        self.kind.name()
    }

    /// `"paper"` (the box section) or `"torque_optimal"` (the forward zonotope).
    #[getter]
    fn variant(&self) -> &'static str {
        self.variant
    }

    /// The `Ellipsoid` of the same call (the ball the box replaces), which lies inside, computed
    /// on access from the call's inputs; `None` where it could not be computed.
    #[getter]
    fn ellipsoid(&self) -> Option<Ellipsoid> {
        self.source.ellipsoid().map(|e| Ellipsoid::new(e, self.kind, self.task_axes))
    }

    /// Unit of each component, e.g. `["N", "N", "N·m"]`.
    #[getter]
    fn units(&self) -> Vec<&'static str> {
        let (lin, ang) = self.kind.units();
        self.task_axes.axes().iter().map(|a| if a.index() < 3 { lin } else { ang }).collect()
    }

    /// Distance from `center` to the boundary along `d` (M,, normalized here), as
    /// `Ellipsoid.length_along`; 0 when empty.
    fn length_along(&self, d: &Bound<'_, PyAny>) -> PyResult<f64> {
        let d = self.point(d, "d")?;
        self.inner.length_along(&d).map_err(capability_error)
    }

    /// The support function `max dᵀx` over the set (`d` normalized here), from the origin.
    fn support(&self, d: &Bound<'_, PyAny>) -> PyResult<f64> {
        let d = self.point(d, "d")?;
        self.inner.support(&d).map_err(capability_error)
    }

    /// How far one can go from the ORIGIN along `d` and stay in the set; `None` when the origin
    /// is outside.
    fn reach_along(&self, d: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
        let d = self.point(d, "d")?;
        Ok(match self.inner.reach_along(&d).map_err(capability_error)? {
            Reach::Feasible(t) => Some(t),
            Reach::OriginOutside => None,
        })
    }

    /// Whether `x` (M,) is in the set (to a relative tolerance of 1e-9 of its size).
    fn contains(&self, x: &Bound<'_, PyAny>) -> PyResult<bool> {
        let x = self.point(x, "x")?;
        self.inner.contains(&x).map_err(capability_error)
    }

    /// The largest inscribed ball as `(center (M,), radius)`; `None` when empty.
    fn chebyshev_center<'py>(&self, py: Python<'py>) -> PyResult<Option<(Bound<'py, PyArray1<f64>>, f64)>> {
        Ok(self.inner.chebyshev_center().map_err(capability_error)?.map(|(c, r)| (vec_out(py, c.as_slice()), r)))
    }

    fn __repr__(&self) -> String {
        format!(
            "Polytope(kind='{}', variant='{}', task_axes={}, vertices={}, facets={}, volume={:.6e}, empty={})",
            self.kind.name(),
            self.variant,
            self.axes_str(),
            self.inner.vertices().nrows(),
            self.inner.halfspaces().1.len(),
            self.inner.volume(),
            if self.inner.is_empty() { "True" } else { "False" }
        )
    }
}
