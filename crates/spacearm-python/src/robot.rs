//! `spacearm.Robot`: a model and its `Data`, with every algorithm as a method (docs/python.md).

use std::path::PathBuf;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError, RwLock};

use nalgebra::{DVector, Vector3};
use numpy::{PyArray1, PyArray2, PyArrayDyn};
use pyo3::prelude::*;
use pyo3::sync::MutexExt;
use pyo3::types::{PyString, PyTuple};
use spacearm::capability::{
    BatchOptions, CapabilityRequest, CapabilitySet, CapabilityWorkspace, EllipsoidBatch as RustEllipsoidBatch, OnError, Task, TaskAxes,
};
use spacearm::dynamics::{Data, ModelData, aba, center_of_mass, crba, frame_jacobian, frame_placement, free_flying, gravity_torques, nonlinear_effects, rnea};
use spacearm::model::{Base, FrameId, Model};

use crate::batch::{self, Records, batch_error, failure, on_error_arg, signals};
use crate::convert::{array, fill_out, mat_out, stack, vec_out, vector, vector_with, write_row_major, zeros2};
use crate::ellipsoid::{Ellipsoid, Kind};
use crate::errors::{Error, dynamics_error, model_error, value_error};
use crate::free_flying::FreeFlying;
use crate::payload::payload_arg;
use crate::task::{axes_arg, limits_arg, variant_arg};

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
    ws: Option<CapabilityWorkspace>,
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

/// The set a capability call asks for, as given: the IME's payload argument, or the DME, MFE.
#[derive(Clone, Copy)]
enum Asked<'a, 'py> {
    Ime(&'a Bound<'py, PyAny>),
    Dme,
    Mfe,
}

/// The label of a request's set.
fn kind_of(set: &CapabilitySet) -> Kind {
    match set {
        CapabilitySet::Ime(_) => Kind::Ime,
        CapabilitySet::Dme => Kind::Dme,
        CapabilitySet::Mfe => Kind::Mfe,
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

    /// The Rust request of a capability call: the arguments parsed, nothing decided here (the
    /// payload policy, `qd`'s applicability and every other rule live in
    /// `spacearm::capability`).
    fn cap_request(
        &self,
        asked: Asked<'_, '_>,
        frame: FrameId,
        torque_limits: Option<&Bound<'_, PyAny>>,
        axes: Option<&Bound<'_, PyAny>>,
        variant: &str,
        qd: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<CapabilityRequest> {
        let axes = axes_arg(axes)?;
        let limits = limits_arg(&*self.model(), torque_limits)?;
        let variant = variant_arg(variant)?;
        let set = match asked {
            Asked::Ime(p) => CapabilitySet::Ime(payload_arg(p, "payload")?),
            Asked::Dme => CapabilitySet::Dme,
            Asked::Mfe => CapabilitySet::Mfe,
        };
        let mut req = CapabilityRequest::new(set, Task::new(frame).axes(axes).torque_limits(limits)).variant(variant);
        if let Some(o) = qd.filter(|o| !o.is_none()) {
            let nq = self.model().nq();
            req = req.qd(vector(o, "qd", nq, &format!("joint velocities in rad/s or m/s, nq = {nq}"))?);
        }
        Ok(req)
    }

    fn single(&self, q: &Bound<'_, PyAny>, req: CapabilityRequest) -> PyResult<Ellipsoid> {
        let q_vec = self.q_arg(q)?;
        let (kind, axes) = (kind_of(&req.set), req.task.axes);
        let mut guard = self.lock(q.py());
        let s = &mut *guard;
        let ws = match &mut s.ws {
            Some(ws) => {
                ws.set_request(&*self.model(), req).map_err(Error::from)?;
                ws
            }
            None => s.ws.insert(CapabilityWorkspace::new(&*self.model(), &req).map_err(Error::from)?),
        };
        let e = ws.evaluate(&*self.model(), &mut s.data, &q_vec).map_err(Error::from)?.clone();
        Ok(Ellipsoid::new(e, kind, axes))
    }

    fn cap_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        req: CapabilityRequest,
        direction: Option<&Bound<'py, PyAny>>,
        on_error: &str,
    ) -> PyResult<EllipsoidBatch> {
        let on_error = on_error_arg(on_error)?;
        let (k, qs) = self.qs_arg(qs)?;
        let m = req.task.axes.dim();
        let direction = match direction.filter(|o| !o.is_none()) {
            None => None,
            Some(d) => {
                let d = DVector::from_vec(vector(d, "direction", m, &format!("one entry per task axis {}", req.task.axes))?);
                if d.norm() == 0.0 {
                    return Err(value_error("direction", "is the zero vector, which defines no direction"));
                }
                Some(d)
            }
        };
        let ws = CapabilityWorkspace::new(&*self.model(), &req).map_err(Error::from)?;
        let data = self.lock(py).data.clone();
        let model_arc = self.model();
        let model = &*model_arc;
        let mut out = RustEllipsoidBatch::default();
        py.detach(|| {
            let mut signal = None;
            let options = BatchOptions { on_error, direction: direction.as_ref() };
            let result = ws.evaluate_batch_into(model, &data, &qs, &mut out, options, signals(&mut signal));
            failure(result, signal)
        })
        .map_err(|e| batch_error(py, *e))?;
        debug_assert_eq!(out.postures(), k);
        EllipsoidBatch::from_rust(py, out, kind_of(&req.set), req.task.axes)
    }

    fn run_batch<'py, const N: usize, F>(&self, py: Python<'py>, qs: &Bound<'py, PyAny>, widths: [usize; N], on_error: OnError, row: F) -> PyResult<Records<N>>
    where
        F: Fn(&mut Data, &[f64], &mut [&mut [f64]; N]) -> Result<(), Error> + Send + Sync,
    {
        let (k, qs) = self.qs_arg(qs)?;
        let template = self.lock(py).data.clone();
        let nq = self.model().nq();
        py.detach(|| batch::run(&template, &qs, nq, k, widths, on_error, row)).map_err(|e| batch_error(py, *e))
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
        vec_out(py, &*self.model().effort_limits())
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
        vec_out(py, &*self.model().neutral())
    }

    /// The joint-space mass matrix `M(q)` (nv, nv): kg·m², kg·m, kg. Floating base: the first 6
    /// rows/columns belong to the base twist in the base frame.
    fn mass_matrix<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q_arg(q)?;
        let nv = self.model().nv();
        // Made before the lock (allocating can run Python code), filled under it.
        let out = zeros2(py, nv, nv);
        fill_out(&out, |s| crba(&*self.model(), &mut self.lock(py).data, &q).map(|m| write_row_major(m, s)))?.map_err(dynamics_error)?;
        Ok(out)
    }

    /// Inverse dynamics `τ = M(q) a + C(q, v) v + G(q)` (nv,) with the robot's gravity; `v`, `a`
    /// (nv,). Floating base: `τ[:6]` is the wrench on the base (base frame).
    fn rnea<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, a: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.q_arg(q)?;
        let v = self.nv_arg(v, "v", "generalized velocities")?;
        let a = self.nv_arg(a, "a", "generalized accelerations")?;
        let tau = rnea(&*self.model(), &mut self.lock(py).data, &q, &v, &a).map_err(dynamics_error)?.clone();
        Ok(vec_out(py, tau.as_slice()))
    }

    /// Forward dynamics `a = M(q)⁻¹ (τ − C(q, v) v − G(q))` (nv,) by the articulated-body
    /// algorithm; `v`, `tau` (nv,). Floating base: `tau[:6]` is a wrench on the base (base frame).
    fn aba<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, tau: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.q_arg(q)?;
        let v = self.nv_arg(v, "v", "generalized velocities")?;
        let tau = self.nv_arg(tau, "tau", "generalized forces")?;
        let a = aba(&*self.model(), &mut self.lock(py).data, &q, &v, &tau).map_err(dynamics_error)?.clone();
        Ok(vec_out(py, a.as_slice()))
    }

    /// `C(q, v) v + G(q)` (nv,): RNEA at zero acceleration.
    fn nonlinear_effects<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.q_arg(q)?;
        let v = self.nv_arg(v, "v", "generalized velocities")?;
        let tau = nonlinear_effects(&*self.model(), &mut self.lock(py).data, &q, &v).map_err(dynamics_error)?.clone();
        Ok(vec_out(py, tau.as_slice()))
    }

    /// `G(q)` (nv,): the generalized gravity forces.
    fn gravity_torques<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.q_arg(q)?;
        let tau = gravity_torques(&*self.model(), &mut self.lock(py).data, &q).map_err(dynamics_error)?.clone();
        Ok(vec_out(py, tau.as_slice()))
    }

    /// The frame Jacobian (6, nv): `[ṗ; ω] = J ν`, velocity of the frame origin and angular
    /// velocity in world axes (Pinocchio's LOCAL_WORLD_ALIGNED).
    fn jacobian<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, frame: &Bound<'py, PyString>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q_arg(q)?;
        let f = self.frame_of(frame)?;
        let out = zeros2(py, 6, self.model().nv());
        fill_out(&out, |s| frame_jacobian(&*self.model(), &mut self.lock(py).data, &q, f).map(|j| write_row_major(j, s)))?.map_err(dynamics_error)?;
        Ok(out)
    }

    /// The frame's pose in the world as a 4×4 homogeneous matrix (rotation, position in m).
    fn frame_placement<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, frame: &Bound<'py, PyString>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q_arg(q)?;
        let f = self.frame_of(frame)?;
        let x = frame_placement(&*self.model(), &mut self.lock(py).data, &q, f).map_err(dynamics_error)?;
        mat_out(py, 4, 4, |r, c| match (r, c) {
            (3, 3) => 1.0,
            (3, _) => 0.0,
            (_, 3) => x.trans[r],
            _ => x.rot[(r, c)],
        })
    }

    /// The centre of mass of the whole robot (base included) in the world (3,), m.
    fn center_of_mass<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.q_arg(q)?;
        let c = center_of_mass(&*self.model(), &mut self.lock(py).data, &q).map_err(dynamics_error)?;
        Ok(vec_out(py, c.as_slice()))
    }

    /// The free-flying quantities of hand `frame` at joint positions `q` (floating base only):
    /// `J*`, `H*`, `R_h`, `K`, `M_c`, CoM, total mass (docs/theory.md §4).
    fn free_flying(&self, q: &Bound<'_, PyAny>, frame: &Bound<'_, PyString>) -> PyResult<FreeFlying> {
        let py = q.py();
        let q = self.q_arg(q)?;
        let f = self.frame_of(frame)?;
        // Boxed: the Python object then holds a pointer, not a copy moved through every frame.
        let ff = Box::new(free_flying(&*self.model(), &mut self.lock(py).data, &q, f).map_err(dynamics_error)?.clone());
        // The name as an exact `str` (a subclass instance is copied, as extracting it did).
        let name = if frame.is_exact_instance_of::<PyString>() { frame.clone() } else { PyString::new(py, &frame.to_cow()?) };
        Ok(FreeFlying { inner: ff, frame: name.unbind() })
    }

    /// The Impedance Matching Ellipsoid: the wrenches (N, N·m) the hand at `frame` can apply to
    /// `payload` (a `spacearm.Payload` described in the hand frame `frame`, or a mass in kg for a
    /// point mass at the hand point) within the torque limits (`None`: the model's effort limits;
    /// a float for every joint; or (nq,)).
    ///
    /// `axes`: task components from `["vx","vy","vz","wx","wy","wz"]` (default all six).
    /// `variant`: `"paper"` (Eq. 11's inverse) or `"torque_optimal"` (docs/theory.md §2.3).
    /// The payload is rotated to world axes with the hand rotation at `q` (docs/theory.md §4.3).
    /// Fixed base: `τ = Q F + b` with `b` from gravity and `qd` (default 0); the payload's
    /// inertia on the task axes is `W` seen with no wrench on the other axes. Floating base: at
    /// rest in orbit, `J → J*`, `M → H*`, `M_p → W·S` (docs/theory.md §4.5).
    #[pyo3(signature = (q, frame, payload, torque_limits = None, axes = None, variant = "paper", qd = None))]
    #[allow(clippy::too_many_arguments)]
    fn ime(
        &self,
        q: &Bound<'_, PyAny>,
        frame: &Bound<'_, PyString>,
        payload: &Bound<'_, PyAny>,
        torque_limits: Option<&Bound<'_, PyAny>>,
        axes: Option<&Bound<'_, PyAny>>,
        variant: &str,
        qd: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Ellipsoid> {
        let req = self.cap_request(Asked::Ime(payload), self.frame_of(frame)?, torque_limits, axes, variant, qd)?;
        self.single(q, req)
    }

    /// The Dynamic Manipulability Ellipsoid: hand accelerations (m/s², rad/s²) within the torque
    /// limits with no payload (the IME's massless limit). Arguments as `ime`.
    #[pyo3(signature = (q, frame, torque_limits = None, axes = None, variant = "paper", qd = None))]
    fn dme(
        &self,
        q: &Bound<'_, PyAny>,
        frame: &Bound<'_, PyString>,
        torque_limits: Option<&Bound<'_, PyAny>>,
        axes: Option<&Bound<'_, PyAny>>,
        variant: &str,
        qd: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Ellipsoid> {
        let req = self.cap_request(Asked::Dme, self.frame_of(frame)?, torque_limits, axes, variant, qd)?;
        self.single(q, req)
    }

    /// The Manipulating-Force Ellipsoid: wrenches (N, N·m) on an immovable payload. Fixed base:
    /// `{F : ‖L⁻¹(Jᵀ F + G)‖ ≤ 1}` (Eq. 21 at zero gravity; a static hold, the same for both
    /// variants). Floating
    /// base: the IME's `W → ∞` limit, `M_p = K` (the robot must also accelerate itself).
    #[pyo3(signature = (q, frame, torque_limits = None, axes = None, variant = "paper"))]
    fn mfe(
        &self,
        q: &Bound<'_, PyAny>,
        frame: &Bound<'_, PyString>,
        torque_limits: Option<&Bound<'_, PyAny>>,
        axes: Option<&Bound<'_, PyAny>>,
        variant: &str,
    ) -> PyResult<Ellipsoid> {
        let req = self.cap_request(Asked::Mfe, self.frame_of(frame)?, torque_limits, axes, variant, None)?;
        self.single(q, req)
    }

    /// `ime` over a stack of postures `qs` (k, nq), at rest (qd = 0), on every core with the GIL
    /// released; equal to a loop of `ime` calls. `direction` (M,) adds `length` (k,), the
    /// `length_along(direction)` of each. `on_error="nan"` turns a failing posture into a NaN row
    /// (`valid[i] = False`) instead of raising.
    #[pyo3(signature = (qs, frame, payload, torque_limits = None, axes = None, variant = "paper", direction = None, on_error = "raise"))]
    #[allow(clippy::too_many_arguments)]
    fn ime_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        frame: &str,
        payload: &Bound<'py, PyAny>,
        torque_limits: Option<&Bound<'py, PyAny>>,
        axes: Option<&Bound<'py, PyAny>>,
        variant: &str,
        direction: Option<&Bound<'py, PyAny>>,
        on_error: &str,
    ) -> PyResult<EllipsoidBatch> {
        let req = self.cap_request(Asked::Ime(payload), self.frame_arg(frame)?, torque_limits, axes, variant, None)?;
        self.cap_batch(py, qs, req, direction, on_error)
    }

    /// `dme` over a stack of postures (see `ime_batch`).
    #[pyo3(signature = (qs, frame, torque_limits = None, axes = None, variant = "paper", direction = None, on_error = "raise"))]
    #[allow(clippy::too_many_arguments)]
    fn dme_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        frame: &str,
        torque_limits: Option<&Bound<'py, PyAny>>,
        axes: Option<&Bound<'py, PyAny>>,
        variant: &str,
        direction: Option<&Bound<'py, PyAny>>,
        on_error: &str,
    ) -> PyResult<EllipsoidBatch> {
        let req = self.cap_request(Asked::Dme, self.frame_arg(frame)?, torque_limits, axes, variant, None)?;
        self.cap_batch(py, qs, req, direction, on_error)
    }

    /// `mfe` over a stack of postures (see `ime_batch`).
    #[pyo3(signature = (qs, frame, torque_limits = None, axes = None, variant = "paper", direction = None, on_error = "raise"))]
    #[allow(clippy::too_many_arguments)]
    fn mfe_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        frame: &str,
        torque_limits: Option<&Bound<'py, PyAny>>,
        axes: Option<&Bound<'py, PyAny>>,
        variant: &str,
        direction: Option<&Bound<'py, PyAny>>,
        on_error: &str,
    ) -> PyResult<EllipsoidBatch> {
        let req = self.cap_request(Asked::Mfe, self.frame_arg(frame)?, torque_limits, axes, variant, None)?;
        self.cap_batch(py, qs, req, direction, on_error)
    }

    /// `free_flying` over a stack of postures `qs` (k, nq), in parallel with the GIL released.
    /// Returns a `FreeFlyingBatch` of stacked arrays: `J_star` (k, 6, nq), `H_star` (k, nq, nq),
    /// `R_h`, `K`, `M_c` (k, 6, 6), `com`, `hand_point` (k, 3), `total_mass` (k,), `valid` (k,).
    #[pyo3(signature = (qs, frame, on_error = "raise"))]
    fn free_flying_batch<'py>(&self, py: Python<'py>, qs: &Bound<'py, PyAny>, frame: &str, on_error: &str) -> PyResult<FreeFlyingBatch> {
        let on_error = on_error_arg(on_error)?;
        let f = self.frame_arg(frame)?;
        let n = self.model().nq();
        let model_arc = self.model();
        let model = &*model_arc;
        let mut rec = self.run_batch(py, qs, ff_widths(n), on_error, |data, q, out| {
            write_free_flying(free_flying(model, data, q, f)?, out);
            Ok(())
        })?;
        FreeFlyingBatch::from_records(py, &mut rec, n)
    }

    /// `mass_matrix` over a stack of postures: (k, nv, nv).
    fn mass_matrix_batch<'py>(&self, py: Python<'py>, qs: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.model().nv();
        let model_arc = self.model();
        let model = &*model_arc;
        let mut rec = self.run_batch(py, qs, [nv * nv], OnError::Stop, |data, q, out| {
            write_row_major(crba(model, data, q)?, out[0]);
            Ok(())
        })?;
        rec.take(py, 0, &[nv, nv])
    }

    /// `jacobian` over a stack of postures: (k, 6, nv).
    fn jacobian_batch<'py>(&self, py: Python<'py>, qs: &Bound<'py, PyAny>, frame: &str) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.model().nv();
        let f = self.frame_arg(frame)?;
        let model_arc = self.model();
        let model = &*model_arc;
        let mut rec = self.run_batch(py, qs, [6 * nv], OnError::Stop, |data, q, out| {
            write_row_major(frame_jacobian(model, data, q, f)?, out[0]);
            Ok(())
        })?;
        rec.take(py, 0, &[6, nv])
    }

    /// `center_of_mass` over a stack of postures: (k, 3).
    fn center_of_mass_batch<'py>(&self, py: Python<'py>, qs: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let model_arc = self.model();
        let model = &*model_arc;
        let mut rec = self.run_batch(py, qs, [3], OnError::Stop, |data, q, out| {
            out[0].copy_from_slice(center_of_mass(model, data, q)?.as_slice());
            Ok(())
        })?;
        rec.take(py, 0, &[3])
    }

    /// Simulates the free-floating robot (floating base only) for `duration` s with fixed RK4
    /// steps `dt` (s), from joint positions `q` (default `neutral()`), joint velocities `qd` and
    /// base twist `base_twist` (base frame; default at rest) at the robot's base pose, under the
    /// robot's gravity (zero by default: orbit).
    ///
    /// `torque`: None (zero), an (nq,) constant, an (steps, nq) array with one row per step
    /// (held during the step; steps = round(duration / dt)), or a callable
    /// `torque(t, q, qd) -> (nq,)` called at every RK4 stage (N·m or N).
    /// `payload` (a `spacearm.Payload`, in the hand frame (docs/theory.md §4.3), or a
    /// mass) is welded to `frame` and released at `release_time` s (None: never); from then on
    /// it flies free (torque-free rigid body) and the robot continues alone.
    /// Records the start, every `record_every`-th step and the end into a `Trajectory`.
    #[pyo3(signature = (duration, dt = 0.001, q = None, qd = None, base_twist = None, torque = None, payload = None, frame = None, release_time = None, record_every = 1))]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        duration: f64,
        dt: f64,
        q: Option<&Bound<'py, PyAny>>,
        qd: Option<&Bound<'py, PyAny>>,
        base_twist: Option<&Bound<'py, PyAny>>,
        torque: Option<&Bound<'py, PyAny>>,
        payload: Option<&Bound<'py, PyAny>>,
        frame: Option<&str>,
        release_time: Option<f64>,
        record_every: usize,
    ) -> PyResult<crate::simulate::Trajectory> {
        crate::simulate::simulate(self, py, duration, dt, q, qd, base_twist, torque, payload, frame, release_time, record_every)
    }

    /// The model as a URDF document (geometry dropped).
    fn to_urdf(&self) -> String {
        self.model().to_urdf_string()
    }

    fn __repr__(&self) -> String {
        format!("Robot(name='{}', base='{}', nq={}, nv={})", self.model().name(), base_name(self.model().base()), self.model().nq(), self.model().nv())
    }
}

/// Output fields of a free-flying batch (n joints): J*, H*, R_h, K, M_c, CoM, hand point, mass.
fn ff_widths(n: usize) -> [usize; 8] {
    [6 * n, n * n, 36, 36, 36, 3, 3, 1]
}

fn write_free_flying(ff: &spacearm::dynamics::FreeFlying, out: &mut [&mut [f64]; 8]) {
    let [j_star, h_star, r_h, k, m_c, com, hand, mass] = out;
    write_row_major(&ff.j_star, j_star);
    write_row_major(&ff.h_star, h_star);
    write_row_major(&ff.r_h, r_h);
    write_row_major(&ff.k, k);
    write_row_major(&ff.m_c, m_c);
    com.copy_from_slice(ff.com.as_slice());
    hand.copy_from_slice(ff.hand_point.as_slice());
    mass[0] = ff.total_mass;
}

/// `ime_batch` / `dme_batch` / `mfe_batch` results: stacked arrays over k postures (M task axes).
#[pyclass(frozen, module = "spacearm._spacearm", name = "EllipsoidBatch")]
pub struct EllipsoidBatch {
    /// (k, M) centers.
    #[pyo3(get)]
    center: Py<PyArrayDyn<f64>>,
    /// (k, M) semi-axes, descending per row.
    #[pyo3(get)]
    radii: Py<PyArrayDyn<f64>>,
    /// (k, M, M) principal directions (columns).
    #[pyo3(get)]
    axes: Py<PyArrayDyn<f64>>,
    /// (k,) the index attached to each set (Eq. 13's w for the IME).
    #[pyo3(get)]
    index: Py<PyArrayDyn<f64>>,
    /// (k,) r² of each set.
    #[pyo3(get)]
    residual_sq: Py<PyArrayDyn<f64>>,
    /// (k,) bool, the set is empty.
    #[pyo3(get)]
    empty: Py<PyArray1<bool>>,
    /// (k,) `length_along(direction)` when a direction was given, else None.
    #[pyo3(get)]
    length: Option<Py<PyArrayDyn<f64>>>,
    /// (k,) bool, the posture was computed (False only with on_error="nan").
    #[pyo3(get)]
    valid: Py<PyArray1<bool>>,
    /// `"ime"`, `"dme"` or `"mfe"`.
    #[pyo3(get)]
    kind: &'static str,
    /// The task axes.
    #[pyo3(get)]
    task_axes: Vec<&'static str>,
}

impl EllipsoidBatch {
    /// The stacked Rust results as numpy arrays (the float arrays without copying).
    fn from_rust(py: Python<'_>, out: RustEllipsoidBatch, kind: Kind, axes: TaskAxes) -> PyResult<Self> {
        let (k, m) = (out.postures(), out.dim);
        Ok(EllipsoidBatch {
            center: batch::take(py, k, &[m], out.center)?.unbind(),
            radii: batch::take(py, k, &[m], out.semi_axes)?.unbind(),
            axes: batch::take(py, k, &[m, m], out.axes)?.unbind(),
            index: batch::take(py, k, &[], out.index)?.unbind(),
            residual_sq: batch::take(py, k, &[], out.residual_sq)?.unbind(),
            empty: PyArray1::from_slice(py, &out.empty).unbind(),
            length: out.length.map(|l| batch::take(py, k, &[], l).map(Bound::unbind)).transpose()?,
            valid: PyArray1::from_slice(py, &out.valid).unbind(),
            kind: kind.name(),
            task_axes: axes.axes().iter().map(|a| a.name()).collect(),
        })
    }
}

#[pymethods]
impl EllipsoidBatch {
    fn __len__(&self, py: Python<'_>) -> usize {
        self.valid.bind(py).len().unwrap_or(0)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!("EllipsoidBatch(kind='{}', k={}, task_axes={:?})", self.kind, self.__len__(py), self.task_axes)
    }
}

/// `free_flying_batch` results: stacked arrays over k postures.
#[pyclass(frozen, module = "spacearm._spacearm", name = "FreeFlyingBatch")]
pub struct FreeFlyingBatch {
    /// (k, 6, nq) generalized Jacobians.
    #[pyo3(get, name = "J_star")]
    j_star: Py<PyArrayDyn<f64>>,
    /// (k, nq, nq) generalized inertias.
    #[pyo3(get, name = "H_star")]
    h_star: Py<PyArrayDyn<f64>>,
    /// (k, 6, 6) hand maps.
    #[pyo3(get, name = "R_h")]
    r_h: Py<PyArrayDyn<f64>>,
    /// (k, 6, 6) locked inertias at the hand.
    #[pyo3(get, name = "K")]
    k: Py<PyArrayDyn<f64>>,
    /// (k, 6, 6) centroidal inertias.
    #[pyo3(get, name = "M_c")]
    m_c: Py<PyArrayDyn<f64>>,
    /// (k, 3) centres of mass, m.
    #[pyo3(get)]
    com: Py<PyArrayDyn<f64>>,
    /// (k, 3) hand points, m.
    #[pyo3(get)]
    hand_point: Py<PyArrayDyn<f64>>,
    /// (k,) total masses, kg.
    #[pyo3(get)]
    total_mass: Py<PyArrayDyn<f64>>,
    /// (k,) bool, the posture was computed.
    #[pyo3(get)]
    valid: Py<PyArray1<bool>>,
}

impl FreeFlyingBatch {
    fn from_records(py: Python<'_>, rec: &mut Records<8>, n: usize) -> PyResult<Self> {
        Ok(FreeFlyingBatch {
            j_star: rec.take(py, 0, &[6, n])?.unbind(),
            h_star: rec.take(py, 1, &[n, n])?.unbind(),
            r_h: rec.take(py, 2, &[6, 6])?.unbind(),
            k: rec.take(py, 3, &[6, 6])?.unbind(),
            m_c: rec.take(py, 4, &[6, 6])?.unbind(),
            com: rec.take(py, 5, &[3])?.unbind(),
            hand_point: rec.take(py, 6, &[3])?.unbind(),
            total_mass: rec.take(py, 7, &[])?.unbind(),
            valid: rec.valid_array(py).unbind(),
        })
    }
}

#[pymethods]
impl FreeFlyingBatch {
    fn __len__(&self, py: Python<'_>) -> usize {
        self.valid.bind(py).len().unwrap_or(0)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!("FreeFlyingBatch(k={})", self.__len__(py))
    }
}
