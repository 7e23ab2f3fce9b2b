//! The capability methods of `spacearm.Robot`: `ime`, `dme`, `mfe` at one posture and their
//! batches over a stack of postures (docs/python.md). The arguments become one Rust
//! `CapabilityRequest` (`capability_args`); `spacearm::capability::CapabilityWorkspace`
//! validates and evaluates it — the robot's kept workspace for a single call, a fresh one run by
//! `evaluate_batch_into` with the GIL released for a batch — and the result is an `Ellipsoid` or
//! an `EllipsoidBatch`.

use nalgebra::DVector;
use pyo3::prelude::*;
use pyo3::types::PyString;
use spacearm::capability::{BatchOptions, CapabilityRequest, CapabilitySet, CapabilityWorkspace, EllipsoidBatch as RustEllipsoidBatch};
use spacearm::model::Model;

use crate::alloc;
use crate::batch::{batch_error, failure, on_error_arg, signals};
use crate::batch_results::EllipsoidBatch;
use crate::capability_args::{Asked, request, request_error};
use crate::convert::vector;
use crate::ellipsoid::{Ellipsoid, Kind};
use crate::errors::Error;
use crate::robot::Robot;

/// The label of a request's set.
fn kind_of(set: &CapabilitySet) -> Kind {
    match set {
        CapabilitySet::Ime(_) => Kind::Ime,
        CapabilitySet::Dme => Kind::Dme,
        CapabilitySet::Mfe => Kind::Mfe,
    }
}

impl Robot {
    /// `req` at the posture `q` on `model`, by the robot's kept workspace (its buffers are reused
    /// while the task stays the same).
    fn evaluate_one(&self, model: &Model, q: &Bound<'_, PyAny>, req: CapabilityRequest) -> PyResult<Ellipsoid> {
        let q_vec = self.q_arg(q)?;
        let (kind, axes) = (kind_of(&req.set), req.task.axes);
        let mut guard = self.lock(q.py());
        let s = &mut *guard;
        let ws = match &mut s.ws {
            Some(ws) => {
                ws.set_request(model, req).map_err(|e| request_error(model, e))?;
                ws
            }
            None => s.ws.insert(CapabilityWorkspace::new(model, &req).map_err(|e| request_error(model, e))?),
        };
        let e = ws.evaluate(model, &mut s.data, &q_vec).map_err(Error::from)?.clone();
        Ok(Ellipsoid::new(e, kind, axes))
    }

    /// `req` at every posture of the stack `qs` on `model`, with the GIL released.
    fn evaluate_batch<'py>(
        &self,
        py: Python<'py>,
        model: &Model,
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
            Some(d) => Some(DVector::from_vec(vector(d, "direction", m, &format!("one entry per task axis {}", req.task.axes))?)),
        };
        let ws = CapabilityWorkspace::new(model, &req).map_err(|e| request_error(model, e))?;
        let data = self.lock(py).data.clone();
        let mut out = reserved_batch(k, m, direction.is_some())?;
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
}

/// An empty Rust batch result with room for `k` postures of dimension `m` (its buffers are
/// filled by `evaluate_batch_into` without growing), after a probe for the scratch memory the
/// batch takes itself (one number and flag per posture): a `MemoryError` naming `qs` if the
/// outputs cannot be allocated.
fn reserved_batch(k: usize, m: usize, with_length: bool) -> PyResult<RustEllipsoidBatch> {
    let what = |field: &str| format!("the output {field} of {k} postures (task dimension {m})");
    let mut out = RustEllipsoidBatch::default();
    let per_row = [("axes", m * m), ("center", m), ("radii", m)];
    for (field, w) in per_row {
        let n = alloc::entries::<f64>(k, w, "qs", &what(field))?;
        let v = match field {
            "axes" => &mut out.axes,
            "center" => &mut out.center,
            _ => &mut out.semi_axes,
        };
        alloc::reserve(v, n, "qs", &what(field))?;
    }
    alloc::reserve(&mut out.index, k, "qs", &what("index"))?;
    alloc::reserve(&mut out.residual_sq, k, "qs", &what("residual_sq"))?;
    alloc::reserve(&mut out.valid, k, "qs", &what("valid"))?;
    alloc::reserve(&mut out.empty, k, "qs", &what("empty"))?;
    if with_length {
        let mut l = Vec::new();
        alloc::reserve(&mut l, k, "qs", &what("length"))?;
        out.length = Some(l);
    }
    // The batch's own scratch: an f64 per posture, and its jobs (one per 256 postures).
    alloc::probe(k as u128 * 9 + 4096, "qs", &what("scratch"))?;
    Ok(out)
}

#[pymethods]
impl Robot {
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
        let model = self.model();
        let req = request(&model, Asked::Ime(payload), self.frame_of(frame)?, torque_limits, axes, variant, qd)?;
        self.evaluate_one(&model, q, req)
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
        let model = self.model();
        let req = request(&model, Asked::Dme, self.frame_of(frame)?, torque_limits, axes, variant, qd)?;
        self.evaluate_one(&model, q, req)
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
        let model = self.model();
        let req = request(&model, Asked::Mfe, self.frame_of(frame)?, torque_limits, axes, variant, None)?;
        self.evaluate_one(&model, q, req)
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
        let model = self.model();
        let req = request(&model, Asked::Ime(payload), self.frame_arg(frame)?, torque_limits, axes, variant, None)?;
        self.evaluate_batch(py, &model, qs, req, direction, on_error)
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
        let model = self.model();
        let req = request(&model, Asked::Dme, self.frame_arg(frame)?, torque_limits, axes, variant, None)?;
        self.evaluate_batch(py, &model, qs, req, direction, on_error)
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
        let model = self.model();
        let req = request(&model, Asked::Mfe, self.frame_arg(frame)?, torque_limits, axes, variant, None)?;
        self.evaluate_batch(py, &model, qs, req, direction, on_error)
    }
}
