//! `spacearm.Robot`: a model and its `Data`, with every algorithm as a method (docs/python.md).
//!
//! This file holds the class itself: its state (the shared model, the `Data` and the base pose
//! behind their locks), the constructors, the properties and the argument checks every method
//! shares (`q`, `nv`-vectors, stacks of postures, frames). The methods live by topic in their own
//! `#[pymethods] impl Robot` blocks: the dynamics in `robot_dynamics.rs`, the capability sets in
//! `robot_capability.rs`, the simulation in `simulate.rs`.

use std::path::PathBuf;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError, RwLock};

use nalgebra::Vector3;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::sync::MutexExt;
use pyo3::types::{PyString, PyTuple};
use spacearm::capability::CapabilityWorkspace;
use spacearm::dynamics::{Data, ModelData};
use spacearm::model::{Base, FrameId, Model};

use crate::convert::{array, stack, vec_out, vector, vector_with};
use crate::errors::{model_error, value_error};

/// A robot model (fixed or floating base) with its work buffers.
///
/// Conventions (docs/theory.md §0): SI units, radians; twists `[v; ω]` and wrenches `[f; n]`; frame
/// Jacobians world-aligned at the frame origin. Floating base: `ν = [V_b; φ̇]` (nv = 6 + nq) with
/// the base twist `V_b` in the base frame (Pinocchio's free-flyer), `q` holds the joint positions
/// only (nq) and the base pose is set separately (`set_base_pose`, identity by default). Joint
/// order is the model's topological order, `joint_names`. Gravity: `[0, 0, -9.81]` m/s² for a
/// fixed base, zero for a floating one (`gravity` is settable).
#[pyclass(frozen, module = "spacearm._spacearm", name = "Robot")]
pub struct Robot {
    /// The model, gravity included (its one home). Replaced whole, with the same `ModelId`, when
    /// `gravity` is set, so a call holds one consistent model for its whole run.
    model: RwLock<Arc<Model>>,
    state: Mutex<State>,
    /// The `str` object of the last frame name looked up and its frame: a call that names the
    /// frame with that same object (a string literal, a variable) skips the UTF-8 copy and the
    /// lookup by name. Held only to compare or swap, never while Python code runs.
    last_frame: Mutex<Option<(Py<PyString>, FrameId)>>,
}

pub(crate) struct State {
    pub(crate) data: Data,
    /// The capability workspace of the last request (its kernel buffers are kept while the
    /// task stays the same).
    pub(crate) ws: Option<CapabilityWorkspace>,
    base_position: [f64; 3],
    base_quaternion: [f64; 4],
}

fn base_arg(base: &str) -> PyResult<Base> {
    match base {
        "fixed" => Ok(Base::Fixed),
        "floating" => Ok(Base::Floating),
        other => Err(value_error("base", format!("'{other}' is not one of 'fixed', 'floating'"))),
    }
}

fn base_name(base: Base) -> &'static str {
    match base {
        Base::Fixed => "fixed",
        Base::Floating => "floating",
    }
}

impl Robot {
    /// The model (gravity included), shared: cheap to take, consistent for a whole call.
    pub(crate) fn model(&self) -> Arc<Model> {
        Arc::clone(&self.model.read().unwrap_or_else(PoisonError::into_inner))
    }

    pub(crate) fn from_model(model: Model) -> Self {
        let data = model.data();
        let state = State { data, ws: None, base_position: [0.0; 3], base_quaternion: [0.0, 0.0, 0.0, 1.0] };
        Robot { model: RwLock::new(Arc::new(model)), state: Mutex::new(state), last_frame: Mutex::new(None) }
    }

    /// The robot's `Data`. Waiting for it detaches from the interpreter: another thread may hold
    /// it while its own call allocates a numpy array, which can run Python code (the GC) and
    /// hand the GIL over — a blocking lock here would then deadlock.
    pub(crate) fn lock(&self, py: Python<'_>) -> MutexGuard<'_, State> {
        self.state.lock_py_attached(py).unwrap_or_else(|p| p.into_inner())
    }

    pub(crate) fn q_arg(&self, q: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        let nq = self.model().nq();
        vector_with(q, "q", nq, || format!("joint positions in rad or m, nq = {nq}"))
    }

    pub(crate) fn nv_arg(&self, x: &Bound<'_, PyAny>, arg: &str, what: &str) -> PyResult<Vec<f64>> {
        let nv = self.model().nv();
        let layout = if self.model().is_floating() { format!("{what}, base twist first, nv = 6 + nq = {nv}") } else { format!("{what}, nv = {nv}") };
        vector(x, arg, nv, &layout)
    }

    pub(crate) fn qs_arg(&self, qs: &Bound<'_, PyAny>) -> PyResult<(usize, Vec<f64>)> {
        let nq = self.model().nq();
        stack(qs, "qs", nq, &format!("joint positions, nq = {nq}"))
    }

    pub(crate) fn frame_arg(&self, frame: &str) -> PyResult<FrameId> {
        self.model().frame_id(frame).map_err(|e| value_error("frame", e))
    }

    /// [`Robot::frame_arg`] of a Python `str`, by identity when it is the object of the last
    /// lookup (strings are immutable: the same object is the same name). Any other string is
    /// looked up by name, with the same result and errors, and becomes the cached one.
    pub(crate) fn frame_of(&self, frame: &Bound<'_, PyString>) -> PyResult<FrameId> {
        if let Some((name, id)) = self.last_frame.lock().unwrap_or_else(PoisonError::into_inner).as_ref()
            && name.as_ptr() == frame.as_ptr()
        {
            return Ok(*id);
        }
        let id = self.frame_arg(&frame.to_cow()?)?;
        if frame.is_exact_instance_of::<PyString>() {
            // The previous name is released after the lock.
            let _previous = self.last_frame.lock().unwrap_or_else(PoisonError::into_inner).replace((frame.clone().unbind(), id));
        }
        Ok(id)
    }
}

#[pymethods]
impl Robot {
    /// Loads a URDF file. `base="fixed"` (the root link is the world) or `"floating"` (the root
    /// link is a free-flying base). Raises `spacearm.ModelError` naming the element at fault.
    #[staticmethod]
    #[pyo3(signature = (path, base = "fixed"))]
    fn from_urdf(py: Python<'_>, path: PathBuf, base: &str) -> PyResult<Self> {
        let base = base_arg(base)?;
        let model = py.detach(|| Model::from_urdf_file(&path, base)).map_err(model_error)?;
        Ok(Robot::from_model(model))
    }

    /// Parses a URDF document given as a string (see `from_urdf`).
    #[staticmethod]
    #[pyo3(signature = (xml, base = "fixed"))]
    fn from_urdf_string(py: Python<'_>, xml: &str, base: &str) -> PyResult<Self> {
        let base = base_arg(base)?;
        let xml = xml.to_owned();
        let model = py.detach(move || Model::from_urdf_str(&xml, base)).map_err(model_error)?;
        Ok(Robot::from_model(model))
    }

    /// A robot of the worked examples, built in code: `"jumping_leg"` (docs/theory.md §3, fixed base only),
    /// `"arm_7dof"` (the benchmark arm, default fixed) or `"sat7"` (the satellite of docs/theory.md §4.6,
    /// default floating; also shipped as examples/models/sat7.urdf).
    #[staticmethod]
    #[pyo3(signature = (name, base = None))]
    fn builtin(name: &str, base: Option<&str>) -> PyResult<Self> {
        let base = base.map(base_arg).transpose()?;
        let model = match (name, base) {
            ("jumping_leg", None | Some(Base::Fixed)) => spacearm::models::jumping_leg(),
            ("jumping_leg", Some(Base::Floating)) => return Err(value_error("base", "the jumping leg is built with a fixed base (its foot)")),
            ("arm_7dof", b) => spacearm::models::arm_7dof(b.unwrap_or(Base::Fixed)),
            ("sat7", b) => spacearm::models::sat7(b.unwrap_or(Base::Floating)),
            (other, _) => return Err(value_error("name", format!("'{other}' is not one of 'jumping_leg', 'arm_7dof', 'sat7'"))),
        };
        Ok(Robot::from_model(model))
    }

    /// The model's name (URDF `<robot name>`).
    #[getter]
    fn name(&self) -> String {
        self.model().name().to_owned()
    }

    /// `"fixed"` or `"floating"`.
    #[getter]
    fn base(&self) -> &'static str {
        base_name(self.model().base())
    }

    /// The root link (the base body).
    #[getter]
    fn base_link(&self) -> String {
        self.model().base_link().to_owned()
    }

    /// Number of joint coordinates (the base pose is not part of `q`).
    #[getter]
    fn nq(&self) -> usize {
        self.model().nq()
    }

    /// Number of generalized velocities: nq, plus 6 for a floating base (base twist first).
    #[getter]
    fn nv(&self) -> usize {
        self.model().nv()
    }

    /// Joint names in the model's order (the order of `q`).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model().joint_names().into_iter().map(String::from).collect()
    }

    /// Frame names: every URDF link.
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model().frame_names().into_iter().map(String::from).collect()
    }

    /// Mass of every link, base included, kg.
    #[getter]
    fn total_mass(&self) -> f64 {
        self.model().total_mass()
    }

    /// Effort limits per joint (N·m or N); inf where the URDF gives none. Shape (nq,).
    #[getter]
    fn effort_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, &self.model().effort_limits())
    }

    /// Lower position limits per joint (rad or m; -inf when unlimited). Shape (nq,).
    #[getter]
    fn lower_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.model().bodies().iter().map(|b| b.joint.limits.lower).collect();
        vec_out(py, &v)
    }

    /// Upper position limits per joint (rad or m; inf when unlimited). Shape (nq,).
    #[getter]
    fn upper_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.model().bodies().iter().map(|b| b.joint.limits.upper).collect();
        vec_out(py, &v)
    }

    /// Gravity in the world, m/s² (3,). `[0, 0, -9.81]` for a fixed base, zero for a floating one.
    #[getter]
    fn get_gravity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, self.model().gravity().as_slice())
    }

    #[setter]
    fn set_gravity(&self, g: &Bound<'_, PyAny>) -> PyResult<()> {
        let g_arr = array::<3>(g, "gravity", "m/s² in the world")?;
        let mut model = Model::clone(&self.model());
        model.set_gravity(Vector3::from(g_arr)).map_err(|e| value_error("gravity", e))?;
        *self.model.write().unwrap_or_else(PoisonError::into_inner) = Arc::new(model);
        Ok(())
    }

    /// The base pose: `(position (3,), quaternion (4,) [x, y, z, w])` of the root link in the world.
    #[getter]
    fn base_pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let (p, quat) = {
            let s = self.lock(py);
            (s.base_position, s.base_quaternion)
        };
        PyTuple::new(py, [vec_out(py, &p), vec_out(py, &quat)])
    }

    /// Sets the base pose (floating base): position (m) and unit quaternion `[x, y, z, w]` (norm 1
    /// within 1e-9; not rescaled). The indices depend on it only through frame directions.
    #[pyo3(signature = (position, quaternion = None))]
    fn set_base_pose(&self, position: &Bound<'_, PyAny>, quaternion: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let p = array::<3>(position, "position", "base position in the world, m")?;
        let quat = match quaternion.filter(|o| !o.is_none()) {
            None => [0.0, 0.0, 0.0, 1.0],
            Some(o) => array::<4>(o, "quaternion", "unit quaternion [x, y, z, w]")?,
        };
        let mut s = self.lock(position.py());
        s.data.set_base_pose(p, quat).map_err(|e| value_error("quaternion", e))?;
        s.base_position = p;
        s.base_quaternion = quat;
        Ok(())
    }

    /// A neutral configuration (nq,): zero where allowed, else the middle of the limits.
    fn neutral<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, &self.model().neutral())
    }

    /// A robot from `Model.to_json` text (the pickled form; `__reduce__`), with its base pose.
    #[staticmethod]
    #[pyo3(signature = (json, base_position = None, base_quaternion = None))]
    fn _from_model_json(json: &str, base_position: Option<&Bound<'_, PyAny>>, base_quaternion: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let robot = Robot::from_model(Model::from_json(json).map_err(model_error)?);
        if let Some(p) = base_position {
            robot.set_base_pose(p, base_quaternion)?;
        }
        Ok(robot)
    }

    /// Pickles the model itself (JSON: description, base, gravity, limits) and the base pose,
    /// so that unpickling reads no file.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let ctor = slf.get_type().getattr("_from_model_json")?;
        let (p, quat) = {
            let s = slf.get().lock(py);
            (s.base_position, s.base_quaternion)
        };
        let args = PyTuple::new(py, [slf.get().model().to_json().into_pyobject(py)?.into_any(), vec_out(py, &p).into_any(), vec_out(py, &quat).into_any()])?;
        Ok((ctor, args))
    }

    /// The model as a URDF document (geometry dropped).
    fn to_urdf(&self) -> String {
        self.model().to_urdf_string()
    }

    fn __repr__(&self) -> String {
        format!("Robot(name='{}', base='{}', nq={}, nv={})", self.model().name(), base_name(self.model().base()), self.model().nq(), self.model().nv())
    }
}
