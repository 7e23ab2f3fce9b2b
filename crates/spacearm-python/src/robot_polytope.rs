//! The exact-polytope methods of `spacearm.Robot` (docs/theory.md §7): `ime_polytope`,
//! `dme_polytope`, `mfe_polytope` at one posture (the same request as `ime`, `dme`, `mfe`, by the
//! robot's kept workspace) and their batches of volumes and lengths over a stack of postures
//! (`crate::batch::run`, the GIL released).

use std::sync::Arc;

use nalgebra::DVector;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use spacearm::capability::{CapabilityRequest, CapabilitySet, CapabilityWorkspace, ImeVariant};
use spacearm::model::Model;

use crate::batch::{batch_error, on_error_arg};
use crate::capability_args::{Asked, request, request_error};
use crate::convert::vector;
use crate::ellipsoid::Kind;
use crate::errors::Error;
use crate::polytope::{Polytope, Source};
use crate::robot::Robot;

fn kind_of(set: &CapabilitySet) -> Kind {
    match set {
        CapabilitySet::Ime(_) => Kind::Ime,
        CapabilitySet::Dme => Kind::Dme,
        CapabilitySet::Mfe => Kind::Mfe,
    }
}

fn variant_name(v: ImeVariant) -> &'static str {
    match v {
        ImeVariant::Paper => "paper",
        ImeVariant::TorqueOptimal => "torque_optimal",
    }
}

impl Robot {
    /// The polytope of `req` at `q`, by the robot's kept workspace.
    fn polytope_one(&self, model: &Arc<Model>, q: &Bound<'_, PyAny>, req: CapabilityRequest) -> PyResult<Polytope> {
        let q_vec = self.q_arg(q)?;
        let (kind, axes, variant) = (kind_of(&req.set), req.task.axes, req.variant);
        let mut guard = self.lock(q.py());
        let s = &mut *guard;
        let ws = match &mut s.ws {
            Some(ws) => {
                ws.set_request(model, req.clone()).map_err(|e| request_error(model, e))?;
                ws
            }
            None => s.ws.insert(CapabilityWorkspace::new(model, &req).map_err(|e| request_error(model, e))?),
        };
        let p = ws.evaluate_polytope_into(model, &mut s.data, &q_vec).map_err(Error::from)?.clone();
        let source = Source { model: Arc::clone(model), data: s.data.clone(), request: req, q: q_vec };
        Ok(Polytope::new(p, kind, axes, variant_name(variant), source))
    }

    /// `volume` (k,), `vertex_count` (k,), `valid` (k,) and, with `direction`, `length` (k,) of
    /// the polytope of `req` at every posture of `qs`.
    fn polytope_batch<'py>(
        &self,
        py: Python<'py>,
        model: &Model,
        qs: &Bound<'py, PyAny>,
        req: CapabilityRequest,
        direction: Option<&Bound<'py, PyAny>>,
        on_error: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let on_error = on_error_arg(on_error)?;
        let (k, qs) = self.qs_arg(qs)?;
        let m = req.task.axes.dim();
        let direction = match direction.filter(|o| !o.is_none()) {
            None => None,
            Some(d) => Some(DVector::from_vec(vector(d, "direction", m, &format!("one entry per task axis {}", req.task.axes))?)),
        };
        let ws = CapabilityWorkspace::new(model, &req).map_err(|e| request_error(model, e))?;
        let template = (ws, self.lock(py).data.clone());
        let nq = model.nq();
        let mut records = py
            .detach(|| {
                crate::batch::run(&template, &qs, nq, k, [1, 1, 1], on_error, |(ws, data), q, out| {
                    let p = ws.evaluate_polytope_into(model, data, q)?;
                    out[0][0] = p.volume();
                    out[1][0] = p.vertices().nrows() as f64;
                    out[2][0] = match &direction {
                        Some(d) => p.length_along(d)?,
                        None => f64::NAN,
                    };
                    Ok(())
                })
            })
            .map_err(|e| batch_error(py, *e))?;
        let out = PyDict::new(py);
        out.set_item("volume", records.take(py, 0, &[])?)?;
        out.set_item("vertex_count", records.take(py, 1, &[])?)?;
        if direction.is_some() {
            out.set_item("length", records.take(py, 2, &[])?)?;
        }
        out.set_item("valid", records.valid_array(py))?;
        Ok(out)
    }
}

#[pymethods]
impl Robot {
    /// The exact IME over the torque box (docs/theory.md §7): the wrenches (N, N·m) the hand at
    /// `frame` can apply to `payload` (hand frame, or a mass in kg) with `|τᵢ| ≤ τᵢ^lim`.
    /// `variant="torque_optimal"` (default): the forward zonotope, what some torque in the box
    /// produces; `"paper"`: the box section `{F : |Q F + b| ≤ τ^lim}` of Eq. 10's torque map.
    /// Each contains the `ime` ellipsoid of the same arguments. Arguments as `ime`.
    #[pyo3(signature = (q, frame, payload, torque_limits = None, axes = None, variant = "torque_optimal", qd = None))]
    #[allow(clippy::too_many_arguments)]
    fn ime_polytope(
        &self,
        q: &Bound<'_, PyAny>,
        frame: &Bound<'_, PyString>,
        payload: &Bound<'_, PyAny>,
        torque_limits: Option<&Bound<'_, PyAny>>,
        axes: Option<&Bound<'_, PyAny>>,
        variant: &str,
        qd: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Polytope> {
        let model = self.model();
        let req = request(&model, Asked::Ime(payload), self.frame_of(frame)?, torque_limits, axes, variant, qd)?;
        self.polytope_one(&model, q, req)
    }

    /// The exact DME over the torque box: hand accelerations (m/s², rad/s²) with no payload;
    /// `"torque_optimal"` is the acceleration polytope `{J M⁻¹(τ − bias) : |τ| ≤ τ^lim}`.
    /// Arguments as `dme`.
    #[pyo3(signature = (q, frame, torque_limits = None, axes = None, variant = "torque_optimal", qd = None))]
    fn dme_polytope(
        &self,
        q: &Bound<'_, PyAny>,
        frame: &Bound<'_, PyString>,
        torque_limits: Option<&Bound<'_, PyAny>>,
        axes: Option<&Bound<'_, PyAny>>,
        variant: &str,
        qd: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Polytope> {
        let model = self.model();
        let req = request(&model, Asked::Dme, self.frame_of(frame)?, torque_limits, axes, variant, qd)?;
        self.polytope_one(&model, q, req)
    }

    /// The exact MFE over the torque box: fixed base the force polytope `{F : |JᵀF + G| ≤ τ^lim}`
    /// (a static hold, both variants); floating base the IME with `M_p = K`. Arguments as `mfe`.
    #[pyo3(signature = (q, frame, torque_limits = None, axes = None, variant = "torque_optimal"))]
    fn mfe_polytope(
        &self,
        q: &Bound<'_, PyAny>,
        frame: &Bound<'_, PyString>,
        torque_limits: Option<&Bound<'_, PyAny>>,
        axes: Option<&Bound<'_, PyAny>>,
        variant: &str,
    ) -> PyResult<Polytope> {
        let model = self.model();
        let req = request(&model, Asked::Mfe, self.frame_of(frame)?, torque_limits, axes, variant, None)?;
        self.polytope_one(&model, q, req)
    }

    /// `ime_polytope` over a stack of postures `qs` (k, nq) at rest, on every core with the GIL
    /// released: a dict of `volume` (k,), `vertex_count` (k,), `valid` (k,) and, with
    /// `direction` (M,), `length` (k,) (`length_along(direction)`). `on_error="nan"`: NaN rows.
    #[pyo3(signature = (qs, frame, payload, torque_limits = None, axes = None, variant = "torque_optimal", direction = None, on_error = "raise"))]
    #[allow(clippy::too_many_arguments)]
    fn ime_polytope_batch<'py>(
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
    ) -> PyResult<Bound<'py, PyDict>> {
        let model = self.model();
        let req = request(&model, Asked::Ime(payload), self.frame_arg(frame)?, torque_limits, axes, variant, None)?;
        self.polytope_batch(py, &model, qs, req, direction, on_error)
    }

    /// `dme_polytope` over a stack of postures (see `ime_polytope_batch`).
    #[pyo3(signature = (qs, frame, torque_limits = None, axes = None, variant = "torque_optimal", direction = None, on_error = "raise"))]
    #[allow(clippy::too_many_arguments)]
    fn dme_polytope_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        frame: &str,
        torque_limits: Option<&Bound<'py, PyAny>>,
        axes: Option<&Bound<'py, PyAny>>,
        variant: &str,
        direction: Option<&Bound<'py, PyAny>>,
        on_error: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let model = self.model();
        let req = request(&model, Asked::Dme, self.frame_arg(frame)?, torque_limits, axes, variant, None)?;
        self.polytope_batch(py, &model, qs, req, direction, on_error)
    }

    /// `mfe_polytope` over a stack of postures (see `ime_polytope_batch`).
    #[pyo3(signature = (qs, frame, torque_limits = None, axes = None, variant = "torque_optimal", direction = None, on_error = "raise"))]
    #[allow(clippy::too_many_arguments)]
    fn mfe_polytope_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        frame: &str,
        torque_limits: Option<&Bound<'py, PyAny>>,
        axes: Option<&Bound<'py, PyAny>>,
        variant: &str,
        direction: Option<&Bound<'py, PyAny>>,
        on_error: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let model = self.model();
        let req = request(&model, Asked::Mfe, self.frame_arg(frame)?, torque_limits, axes, variant, None)?;
        self.polytope_batch(py, &model, qs, req, direction, on_error)
    }
}
