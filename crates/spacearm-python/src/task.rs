//! The arguments that say what a capability is asked about: task axes, torque limits, variant.

use pyo3::prelude::*;
use pyo3::types::PyString;
use spacearm::capability::{ImeVariant, TaskAxes, TaskAxis, TorqueLimits};
use spacearm::model::Model;

use crate::convert::{float_array, vector};
use crate::errors::value_error;

/// `axes`: `None` (all six), a list of names from vx vy vz wx wy wz, or one name.
pub(crate) fn axes_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<TaskAxes> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(TaskAxes::ALL);
    };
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

/// `torque_limits`: `None` (the model's effort limits), one positive float for every joint, or an
/// (nq,) array of positive limits (N·m or N).
pub(crate) fn limits_arg(model: &Model, obj: Option<&Bound<'_, PyAny>>) -> PyResult<TorqueLimits> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(TorqueLimits::FromModel);
    };
    let nq = model.nq();
    let a = float_array(obj, "torque_limits")?;
    let v = if a.shape.is_empty() { vec![a.data[0]; nq] } else { vector(obj, "torque_limits", nq, &format!("one limit per joint, N·m or N, nq = {nq}"))? };
    if let Some(i) = v.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
        return Err(value_error("torque_limits", format!("entry [{i}] (joint '{}') is {}; limits must be finite and > 0", model.joint_names()[i], v[i])));
    }
    Ok(TorqueLimits::Given(v))
}

/// `variant`: `"paper"` (Eq. 11's inverse) or `"torque_optimal"` (SPEC §2.3).
pub(crate) fn variant_arg(s: &str) -> PyResult<ImeVariant> {
    match s {
        "paper" => Ok(ImeVariant::Paper),
        "torque_optimal" => Ok(ImeVariant::TorqueOptimal),
        other => Err(value_error("variant", format!("'{other}' is not one of 'paper', 'torque_optimal'"))),
    }
}
