//! Python arguments into a Rust [`CapabilityRequest`]: the set asked for (the IME's payload, the
//! DME, the MFE), the frame, task axes, torque limits, variant and `qd` — parsed and converted,
//! nothing decided here: every rule on them (limits finite and > 0, where `qd` applies, the
//! payload policy) is `spacearm::capability`'s, checked when the request is validated; its
//! refusal comes back as a Python exception naming the Python argument ([`request_error`]).

use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyList, PyString, PyTuple};
use spacearm::capability::{CapabilityError, CapabilityRequest, CapabilitySet, ImeVariant, Task, TaskAxes, TaskAxis, TorqueLimits};
use spacearm::model::{FrameId, Model};

use crate::convert::{float_array, vector};
use crate::errors::{capability_error, value_error};
use crate::payload::payload_arg;

/// The set a capability call asks for, as given: the IME's payload argument, or the DME, MFE.
#[derive(Clone, Copy)]
pub(crate) enum Asked<'a, 'py> {
    Ime(&'a Bound<'py, PyAny>),
    Dme,
    Mfe,
}

/// The Rust request of a capability call on `model`: the arguments parsed, nothing decided here
/// (the payload policy, `qd`'s applicability, the torque limits' validity and every other rule
/// live in `spacearm::capability` and are checked when the request is validated).
pub(crate) fn request(
    model: &Model,
    asked: Asked<'_, '_>,
    frame: FrameId,
    torque_limits: Option<&Bound<'_, PyAny>>,
    axes: Option<&Bound<'_, PyAny>>,
    variant: &str,
    qd: Option<&Bound<'_, PyAny>>,
) -> PyResult<CapabilityRequest> {
    let axes = axes_arg(axes)?;
    let limits = limits_arg(model, torque_limits)?;
    let variant = variant_arg(variant)?;
    let set = match asked {
        Asked::Ime(p) => CapabilitySet::Ime(payload_arg(p, "payload")?),
        Asked::Dme => CapabilitySet::Dme,
        Asked::Mfe => CapabilitySet::Mfe,
    };
    let mut req = CapabilityRequest::new(set, Task::new(frame).axes(axes).torque_limits(limits)).variant(variant);
    if let Some(o) = qd.filter(|o| !o.is_none()) {
        let nq = model.nq();
        req = req.qd(vector(o, "qd", nq, &format!("joint velocities in rad/s or m/s, nq = {nq}"))?);
    }
    Ok(req)
}

/// The exception of a request `model` refused (`CapabilityWorkspace::new` / `set_request`): a
/// torque limit the Rust check rejects is reported as the `torque_limits` argument, its entry
/// and its joint by name; any other error as every capability error is.
pub(crate) fn request_error(model: &Model, e: CapabilityError) -> PyErr {
    match e {
        CapabilityError::TorqueLimit { joint, value } => {
            let name = model.joint_names().get(joint).copied().unwrap_or("?");
            value_error("torque_limits", format!("entry [{joint}] (joint '{name}') is {value}; limits must be finite and > 0"))
        }
        other => capability_error(other),
    }
}

/// `axes`: `None` (all six), a list of names from vx vy vz wx wy wz, or one name.
pub(crate) fn axes_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<TaskAxes> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(TaskAxes::ALL);
    };
    if let Some(axes) = interned_axes(obj) {
        return TaskAxes::new(axes.as_slice()).map_err(|e| value_error("axes", e));
    }
    let bad = || value_error("axes", "expected a list of task axes from [\"vx\", \"vy\", \"vz\", \"wx\", \"wy\", \"wz\"]");
    let parse = |item: &Bound<'_, PyAny>| -> PyResult<TaskAxis> {
        let name = item.cast::<PyString>().map_err(|_| bad())?.to_cow()?;
        TaskAxis::from_name(&name).map_err(|e| value_error("axes", e))
    };
    let axes: Vec<TaskAxis> = if obj.cast::<PyString>().is_ok() {
        vec![parse(obj)?]
    } else {
        obj.try_iter().map_err(|_| bad())?.map(|item| parse(&item?)).collect::<PyResult<_>>()?
    };
    TaskAxes::new(&axes).map_err(|e| value_error("axes", e))
}

/// Up to six task axes, on the stack.
struct AxisList {
    axes: [TaskAxis; 6],
    len: usize,
}

impl AxisList {
    fn as_slice(&self) -> &[TaskAxis] {
        self.axes.get(..self.len).unwrap_or(&[])
    }
}

/// The axis names as interned Python strings, in [`TaskAxis::ALL`] order.
fn axis_names(py: Python<'_>) -> &[Py<PyString>; 6] {
    static NAMES: PyOnceLock<[Py<PyString>; 6]> = PyOnceLock::new();
    NAMES.get_or_init(py, || TaskAxis::ALL.map(|a| PyString::intern(py, a.name()).unbind()))
}

/// The axis whose interned name `item` is (the same object, as a string literal is).
fn interned_axis(names: &[Py<PyString>; 6], item: *mut pyo3::ffi::PyObject) -> Option<TaskAxis> {
    names.iter().zip(TaskAxis::ALL).find_map(|(n, a)| (n.as_ptr() == item).then_some(a))
}

/// The fast path of [`axes_arg`]: `obj` is one interned axis name, or an exact list or tuple of
/// at most six of them (string literals are interned). `None` for anything else, which the
/// general path then parses (a string equal to an axis name but not interned included): the
/// result is the same either way, this only skips the UTF-8 copies and the Python iterator.
fn interned_axes(obj: &Bound<'_, PyAny>) -> Option<AxisList> {
    let names = axis_names(obj.py());
    let mut list = AxisList { axes: [TaskAxis::Vx; 6], len: 0 };
    if let Some(a) = interned_axis(names, obj.as_ptr()) {
        list.axes[0] = a;
        list.len = 1;
    } else {
        // Only the items' addresses are compared: the list or tuple keeps them alive.
        let (from_list, from_tuple);
        let (n, item): (usize, &dyn Fn(usize) -> Option<*mut pyo3::ffi::PyObject>) = if let Ok(l) = obj.cast_exact::<PyList>() {
            from_list = move |i| l.get_item(i).ok().map(|x| x.as_ptr());
            (l.len(), &from_list)
        } else if let Ok(t) = obj.cast_exact::<PyTuple>() {
            from_tuple = move |i| t.get_borrowed_item(i).ok().map(|x| x.as_ptr());
            (t.len(), &from_tuple)
        } else {
            return None;
        };
        if n > list.axes.len() {
            return None;
        }
        for (i, slot) in list.axes.iter_mut().enumerate().take(n) {
            *slot = interned_axis(names, item(i)?)?;
        }
        list.len = n;
    }
    Some(list)
}

/// `torque_limits`: `None` (the model's effort limits), one float for every joint, or an (nq,)
/// array of limits (N·m or N; that they are finite and > 0 is checked with the request).
pub(crate) fn limits_arg(model: &Model, obj: Option<&Bound<'_, PyAny>>) -> PyResult<TorqueLimits> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(TorqueLimits::FromModel);
    };
    let nq = model.nq();
    let a = float_array(obj, "torque_limits")?;
    let v = if a.shape.is_empty() { vec![a.data[0]; nq] } else { vector(obj, "torque_limits", nq, &format!("one limit per joint, N·m or N, nq = {nq}"))? };
    Ok(TorqueLimits::Given(v))
}

/// `variant`: `"paper"` (Eq. 11's inverse) or `"torque_optimal"` (docs/theory.md §2.3).
pub(crate) fn variant_arg(s: &str) -> PyResult<ImeVariant> {
    match s {
        "paper" => Ok(ImeVariant::Paper),
        "torque_optimal" => Ok(ImeVariant::TorqueOptimal),
        other => Err(value_error("variant", format!("'{other}' is not one of 'paper', 'torque_optimal'"))),
    }
}
