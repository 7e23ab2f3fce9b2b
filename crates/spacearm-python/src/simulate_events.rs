//! The events of `robot.simulate(...)` (docs/theory.md §6): contacts, locks and a capture given
//! as dicts, turned into the simulator's `Contact`, `JointLock` and `Capture`; the event log
//! turned back into dicts.
//!
//! - contact: `{"frame": str, "normal": (3,) = (0, 0, 1), "offset": m = 0, "mu": 1.0}`
//!   (the plane `normalᵀx = offset`, world axes);
//! - lock: `{"joint": name or index, "at": s}` or `{"joint": ..., "on": "liftoff", "contact": k}`
//!   or `{"joint": ..., "on": "capture"}`, plus optionally `"unlock_at": s`;
//! - capture: `{"frame": str, "target": Payload (in the target's own frame), "position": (3,),
//!   "orientation": (4,) xyzw = identity, "twist": (6,) world [v; w] at the target frame origin
//!   = 0, "at": s | "reach_distance": m, "braked": False, "release_time": s | None}`.

use nalgebra::{Vector3, Vector6};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use spacearm::dynamics::{Capture, Contact, Event, EventKind, Grasp, JointLock, Target, Trigger};

use crate::convert::{array, scalar};
use crate::errors::value_error;
use crate::payload::payload_arg;
use crate::robot::Robot;

/// `d[key]`, or `None` when absent or None.
fn get<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
    Ok(d.get_item(key)?.filter(|v| !v.is_none()))
}

/// Refuses keys outside `known`, naming them.
fn only(d: &Bound<'_, PyDict>, arg: &str, known: &[&str]) -> PyResult<()> {
    for k in d.keys() {
        let k: String = k.extract().map_err(|_| value_error(arg, "keys must be strings"))?;
        if !known.contains(&k.as_str()) {
            return Err(value_error(arg, format!("unknown key {k:?} (known: {})", known.join(", "))));
        }
    }
    Ok(())
}

fn dict<'py>(obj: &Bound<'py, PyAny>, arg: &str, what: &str) -> PyResult<Bound<'py, PyDict>> {
    obj.cast::<PyDict>().cloned().map_err(|_| value_error(arg, format!("expected a dict ({what})")))
}

fn list<'py>(obj: &Bound<'py, PyAny>, arg: &str) -> PyResult<Vec<Bound<'py, PyAny>>> {
    if let Ok(l) = obj.cast::<PyList>() {
        return Ok(l.iter().collect());
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        return Ok(vec![d.clone().into_any()]);
    }
    obj.try_iter().map_err(|_| value_error(arg, "expected a list of dicts"))?.collect()
}

/// `contacts=[...]`.
pub(crate) fn contacts_arg(robot: &Robot, obj: &Bound<'_, PyAny>) -> PyResult<Vec<Contact>> {
    let mut out = Vec::new();
    for (i, c) in list(obj, "contacts")?.iter().enumerate() {
        let arg = format!("contacts[{i}]");
        let d = dict(c, &arg, "frame, normal, offset, mu")?;
        only(&d, &arg, &["frame", "normal", "offset", "mu"])?;
        let frame: String = get(&d, "frame")?
            .ok_or_else(|| value_error(&arg, "needs \"frame\""))?
            .extract()
            .map_err(|_| value_error(&arg, "\"frame\" must be a frame name"))?;
        let mut contact = Contact::ground(robot.model().frame_id(&frame).map_err(|e| value_error(&arg, e))?);
        if let Some(n) = get(&d, "normal")? {
            let n = array::<3>(&n, &format!("{arg}[\"normal\"]"), "the plane's unit normal, world axes")?;
            contact.normal = Vector3::from(n);
        }
        if let Some(o) = get(&d, "offset")? {
            contact.offset = scalar(&o, &format!("{arg}[\"offset\"]"), "the plane's offset along its normal, m")?;
        }
        if let Some(mu) = get(&d, "mu")? {
            contact.mu = scalar(&mu, &format!("{arg}[\"mu\"]"), "the friction coefficient, ≥ 0")?;
        }
        out.push(contact);
    }
    Ok(out)
}

/// A joint by name or index.
fn joint_arg(robot: &Robot, obj: &Bound<'_, PyAny>, arg: &str) -> PyResult<usize> {
    if let Ok(name) = obj.extract::<String>() {
        return robot.model().joint_index(&name).map_err(|e| value_error(arg, e));
    }
    obj.extract::<usize>().map_err(|_| value_error(arg, "\"joint\" must be a joint name or index"))
}

/// `locks=[...]`.
pub(crate) fn locks_arg(robot: &Robot, obj: &Bound<'_, PyAny>) -> PyResult<Vec<JointLock>> {
    let mut out = Vec::new();
    for (i, l) in list(obj, "locks")?.iter().enumerate() {
        let arg = format!("locks[{i}]");
        let d = dict(l, &arg, "joint, at | on (+ contact), unlock_at")?;
        only(&d, &arg, &["joint", "at", "on", "contact", "unlock_at"])?;
        let joint = joint_arg(robot, &get(&d, "joint")?.ok_or_else(|| value_error(&arg, "needs \"joint\""))?, &arg)?;
        let lock = match (get(&d, "at")?, get(&d, "on")?) {
            (Some(t), None) => Trigger::At(scalar(&t, &format!("{arg}[\"at\"]"), "the lock time, s")?),
            (None, Some(on)) => match on.extract::<String>().ok().as_deref() {
                Some("liftoff") => {
                    let c =
                        get(&d, "contact")?.map(|c| c.extract::<usize>()).transpose().map_err(|_| value_error(&arg, "\"contact\" must be a contact index"))?;
                    Trigger::LiftOff(c.unwrap_or(0))
                }
                Some("capture") => Trigger::Capture,
                _ => return Err(value_error(&arg, "\"on\" must be \"liftoff\" or \"capture\"")),
            },
            _ => return Err(value_error(&arg, "give exactly one of \"at\" (s) and \"on\" (\"liftoff\" or \"capture\")")),
        };
        let unlock = get(&d, "unlock_at")?.map(|t| scalar(&t, &format!("{arg}[\"unlock_at\"]"), "the unlock time, s").map(Trigger::At)).transpose()?;
        out.push(JointLock { joint, lock, unlock });
    }
    Ok(out)
}

/// `capture={...}`.
pub(crate) fn capture_arg(robot: &Robot, obj: &Bound<'_, PyAny>) -> PyResult<Capture> {
    let arg = "capture";
    let d = dict(obj, arg, "frame, target, position, orientation, twist, at | reach_distance, braked, release_time")?;
    only(&d, arg, &["frame", "target", "position", "orientation", "twist", "at", "reach_distance", "braked", "release_time"])?;
    let frame: String = get(&d, "frame")?
        .ok_or_else(|| value_error(arg, "needs \"frame\" (the hand)"))?
        .extract()
        .map_err(|_| value_error(arg, "\"frame\" must be a frame name"))?;
    let frame = robot.model().frame_id(&frame).map_err(|e| value_error(arg, e))?;
    let body = payload_arg(&get(&d, "target")?.ok_or_else(|| value_error(arg, "needs \"target\" (a Payload in the target's frame)"))?, "capture[\"target\"]")?;
    let position = array::<3>(
        &get(&d, "position")?.ok_or_else(|| value_error(arg, "needs \"position\""))?,
        "capture[\"position\"]",
        "the target frame's origin, m, world",
    )?;
    let orientation = match get(&d, "orientation")? {
        Some(o) => array::<4>(&o, "capture[\"orientation\"]", "unit quaternion [x, y, z, w], world ← target")?,
        None => [0.0, 0.0, 0.0, 1.0],
    };
    let twist = match get(&d, "twist")? {
        Some(t) => array::<6>(&t, "capture[\"twist\"]", "[v; w], world axes, at the target frame's origin")?,
        None => [0.0; 6],
    };
    let grasp = match (get(&d, "at")?, get(&d, "reach_distance")?) {
        (Some(t), None) => Grasp::At(scalar(&t, "capture[\"at\"]", "the grasp time, s")?),
        (None, Some(r)) => Grasp::OnReach { distance: scalar(&r, "capture[\"reach_distance\"]", "the grasp distance, m")? },
        _ => return Err(value_error(arg, "give exactly one of \"at\" (s) and \"reach_distance\" (m)")),
    };
    let mut c = Capture::new(frame, Target { body, position: Vector3::from(position), orientation, twist: Vector6::from(twist) }, grasp);
    if let Some(b) = get(&d, "braked")? {
        c.braked = b.extract().map_err(|_| value_error(arg, "\"braked\" must be a bool"))?;
    }
    if let Some(t) = get(&d, "release_time")? {
        c.release_time = Some(scalar(&t, "capture[\"release_time\"]", "the release time, s")?);
    }
    Ok(c)
}

/// `(kind, index)` of an event: the kind's name and the contact or joint it is about.
fn kind(k: EventKind) -> (&'static str, Option<usize>) {
    match k {
        EventKind::Capture => ("capture", None),
        EventKind::Release => ("release", None),
        EventKind::TouchDown(i) => ("touchdown", Some(i)),
        EventKind::LiftOff(i) => ("liftoff", Some(i)),
        EventKind::Slip(i) => ("slip", Some(i)),
        EventKind::Stick(i) => ("stick", Some(i)),
        EventKind::Lock(j) => ("lock", Some(j)),
        EventKind::Unlock(j) => ("unlock", Some(j)),
    }
}

/// The log as a list of dicts `{"time", "kind", "index", "impulse", "energy_change"}`.
pub(crate) fn events_out<'py>(py: Python<'py>, events: &[Event]) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for e in events {
        let d = PyDict::new(py);
        let (k, i) = kind(e.kind);
        d.set_item("time", e.time)?;
        d.set_item("kind", k)?;
        d.set_item("index", i)?;
        d.set_item("impulse", crate::convert::vec_out(py, e.impulse.as_slice()))?;
        d.set_item("energy_change", e.energy_change)?;
        out.append(d)?;
    }
    Ok(out)
}
