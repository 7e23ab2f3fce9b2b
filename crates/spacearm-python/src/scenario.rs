//! `spacearm.Scenario` (docs/scenarios.md): a scenario file loaded by the Rust
//! `spacearm::scenario`, its point set and outputs as numpy, and `evaluate(start, stop)` — one
//! contiguous range of map points on the calling thread with the GIL released (one call per
//! Dask task). Pickles with its model (no file is read when unpickling).

use std::sync::Arc;

use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{PyArray1, PyArrayDyn};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use spacearm::model::Model;
use spacearm::scenario::{Column, STATUS_LEGEND, Sampling, Scenario as RustScenario, ScenarioError as RustScenarioError, TaskKind};

use crate::errors::{ScenarioError, model_error};
use crate::robot::Robot;

/// One entry of `outputs`: name, trailing shape, units, description.
type Output<'py> = (String, Bound<'py, PyTuple>, String, String);
/// A hand pose: position (3,) and rotation matrix (3, 3).
type Pose<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyAny>);

/// `spacearm.ScenarioError` with `.key` and `.line` (None where unknown).
fn scenario_error(py: Python<'_>, e: RustScenarioError) -> PyErr {
    let err = ScenarioError::new_err(e.to_string());
    let value = err.value(py);
    // Setting attributes on a fresh exception instance does not fail.
    let _ = value.setattr("key", e.key.clone());
    let _ = value.setattr("line", e.line);
    err
}

/// A mission study: robot, payload mass sweep, task, points, outputs (docs/scenarios.md).
#[pyclass(frozen, module = "spacearm._spacearm", name = "Scenario")]
pub struct Scenario {
    inner: Arc<RustScenario>,
    robot: Py<Robot>,
}

impl Scenario {
    fn wrap(py: Python<'_>, sc: RustScenario) -> PyResult<Self> {
        let robot = Py::new(py, Robot::from_model(sc.model().clone()))?;
        Ok(Scenario { inner: Arc::new(sc), robot })
    }
}

fn array_of<'py, T: numpy::Element>(py: Python<'py>, shape: Vec<usize>, data: Vec<T>) -> PyResult<Bound<'py, PyAny>> {
    let a = ArrayD::from_shape_vec(IxDyn(&shape), data).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(PyArrayDyn::from_owned_array(py, a).into_any())
}

#[pymethods]
impl Scenario {
    /// Loads a scenario file (TOML); `robot.urdf` is relative to the file's folder. Raises
    /// `spacearm.ScenarioError` (a ValueError) with `.key` and `.line`.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Self> {
        let sc = py.detach(|| RustScenario::from_file(&path)).map_err(|e| scenario_error(py, e))?;
        Scenario::wrap(py, sc)
    }

    /// A scenario from TOML text; relative paths are taken from `base_dir`.
    #[staticmethod]
    #[pyo3(signature = (text, base_dir = None))]
    fn from_toml(py: Python<'_>, text: &str, base_dir: Option<std::path::PathBuf>) -> PyResult<Self> {
        let text = text.to_owned();
        let base_dir = base_dir.unwrap_or_else(|| ".".into());
        let sc = py.detach(|| RustScenario::from_toml_str(&text, &base_dir, "<string>")).map_err(|e| scenario_error(py, e))?;
        Scenario::wrap(py, sc)
    }

    /// The pickled form: the normalized TOML and the model's JSON (no file is read).
    #[staticmethod]
    fn _from_state(py: Python<'_>, text: &str, model_json: &str) -> PyResult<Self> {
        let model = Model::from_json(model_json).map_err(model_error)?;
        let sc = RustScenario::from_toml_str_with_model(text, model, "<pickle>").map_err(|e| scenario_error(py, e))?;
        Scenario::wrap(py, sc)
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let me = slf.get();
        let ctor = slf.get_type().getattr("_from_state")?;
        let args = PyTuple::new(py, [me.inner.to_toml(), me.inner.model().to_json()])?;
        Ok((ctor, args))
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<Scenario>().is_ok_and(|o| *o.get().inner == *self.inner)
    }

    /// The file it was read from, or None.
    #[getter]
    fn path(&self) -> Option<String> {
        self.inner.path().map(|p| p.display().to_string())
    }

    /// The normalized scenario as TOML (defaults filled in, `robot.urdf` absolute).
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// The robot (its own copy of the scenario's model).
    #[getter]
    fn robot(&self, py: Python<'_>) -> Py<Robot> {
        self.robot.clone_ref(py)
    }

    /// Torque limits used, N·m (nq,).
    #[getter]
    fn torque_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.torque_limits())
    }

    /// `"release"` or `"capture"`.
    #[getter]
    fn kind(&self) -> &'static str {
        match self.inner.kind() {
            TaskKind::Release => "release",
            TaskKind::Capture => "capture",
        }
    }

    /// The hand frame's name.
    #[getter]
    fn frame(&self) -> String {
        self.inner.frame().1.to_owned()
    }

    /// The task's unit world direction (3,).
    #[getter]
    fn direction<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.direction())
    }

    /// Ordered dimensions: grid `mass, x, y, z, orientation`; postures `mass, sample`. The flat
    /// point index runs over them in C order.
    #[getter]
    fn dims<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, n) in self.inner.dims() {
            d.set_item(name, n)?;
        }
        Ok(d)
    }

    #[getter]
    fn n_points(&self) -> usize {
        self.inner.n_points()
    }

    /// Coordinates: `mass` (kg), grid `x`, `y`, `z` (m) and `orientation` (no, 4) quaternions
    /// `[x, y, z, w]`; postures `sample` (n, nq) joint angles, rad.
    #[getter]
    fn coords<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("mass", PyArray1::from_slice(py, self.inner.masses()))?;
        match self.inner.sampling() {
            Sampling::Grid { x, y, z, orientations } => {
                d.set_item("x", PyArray1::from_slice(py, x))?;
                d.set_item("y", PyArray1::from_slice(py, y))?;
                d.set_item("z", PyArray1::from_slice(py, z))?;
                let flat: Vec<f64> = orientations.iter().flatten().copied().collect();
                d.set_item("orientation", array_of(py, vec![orientations.len(), 4], flat)?)?;
            }
            Sampling::Postures { count, .. } => {
                let nq = self.inner.model().nq();
                let inner = Arc::clone(&self.inner);
                let n = *count;
                let flat: Vec<f64> = py.detach(move || (0..n).flat_map(|i| inner.sample_posture(i).unwrap_or_default()).collect());
                d.set_item("sample", array_of(py, vec![n, nq], flat)?)?;
            }
        }
        Ok(d)
    }

    /// `(name, trailing shape, units, description)` of every output, status first.
    #[getter]
    fn outputs<'py>(&self, py: Python<'py>) -> PyResult<Vec<Output<'py>>> {
        self.inner.outputs().into_iter().map(|v| Ok((v.name.to_owned(), PyTuple::new(py, v.shape)?, v.units.to_owned(), v.description))).collect()
    }

    /// The hand pose of grid point `i` as the optimizer gets it: `(position (3,), rotation
    /// matrix (3, 3))`, world; None for sampled postures. (For calling `optimize_release`
    /// with `grasp_position` / `grasp_orientation` exactly as `evaluate` does.)
    fn point_pose<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Option<Pose<'py>>> {
        match self.inner.grid_pose(i) {
            None if matches!(self.inner.sampling(), Sampling::Grid { .. }) => {
                Err(PyValueError::new_err(format!("i: {i} is not a point index (n_points = {})", self.inner.n_points())))
            }
            None => Ok(None),
            Some((p, r)) => Ok(Some((PyArray1::from_slice(py, &p), array_of(py, vec![3, 3], r.iter().flatten().copied().collect())?))),
        }
    }

    /// Status codes and their names.
    #[getter]
    fn status_legend<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (code, name) in STATUS_LEGEND {
            d.set_item(code, name)?;
        }
        Ok(d)
    }

    /// Evaluates points `start:stop` on this thread with the GIL released: a dict of arrays of
    /// shape `(stop - start, *trailing)` (status int8, within_limits bool, the rest float64,
    /// NaN where a point failed). Deterministic: independent of the chunking.
    fn evaluate<'py>(&self, py: Python<'py>, start: usize, stop: usize) -> PyResult<Bound<'py, PyDict>> {
        let inner = Arc::clone(&self.inner);
        let chunk = py.detach(move || inner.evaluate(start..stop)).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let d = PyDict::new(py);
        for (v, c) in chunk.variables.into_iter().zip(chunk.columns) {
            let mut shape = vec![chunk.len];
            shape.extend(&v.shape);
            let a = match c {
                Column::I8(x) => array_of(py, shape, x)?,
                Column::Bool(x) => array_of(py, shape, x)?,
                Column::F64(x) => array_of(py, shape, x)?,
            };
            d.set_item(v.name, a)?;
        }
        Ok(d)
    }

    /// Point `i` alone: scalars (int, bool, float) and arrays of the trailing shapes.
    fn evaluate_point<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyDict>> {
        let stop = i.checked_add(1).ok_or_else(|| PyValueError::new_err("i: too large"))?;
        let rows = self.evaluate(py, i, stop)?;
        let d = PyDict::new(py);
        for (k, v) in rows.iter() {
            d.set_item(k, v.get_item(0)?)?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let dims: Vec<String> = self.inner.dims().iter().map(|(n, k)| format!("{n}={k}")).collect();
        format!("Scenario(kind='{}', frame='{}', {}, n_points={})", self.kind(), self.frame(), dims.join(", "), self.inner.n_points())
    }
}
