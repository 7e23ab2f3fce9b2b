//! Parsing and validating a scenario file into a [`Scenario`] (docs/scenarios.md): every
//! check names the key and the line.

// `!(x > 0.0)`: NaN fails every check (it would pass `x <= 0.0`).
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::path::Path;

use nalgebra::{Matrix3, Unit, UnitQuaternion, Vector3};
use spacearm_dynamics::Payload;
use spacearm_model::{Base, Model};
use toml::Spanned;

use super::error::Source;
use super::schema::{self, Axis, BaseKind, File, HandAxis, Masses, Optimize, Range, SamplingKind, Spacing, filled};
use super::{MAX_POINTS, Objective, Sampling, Scenario, ScenarioError, TaskKind};

type Result<T> = std::result::Result<T, ScenarioError>;

/// Parses `text`, validates it and loads the model (from `robot.urdf` relative to `base_dir`,
/// or `model` when given).
pub(crate) fn load(text: &str, base_dir: &Path, name: &str, model: Option<Model>) -> Result<Scenario> {
    let src = Source { text, file: name };
    let mut file: File = toml::from_str(text).map_err(|e| src.toml_error(&e))?;
    let base = match file.robot.base.unwrap_or(BaseKind::Floating) {
        BaseKind::Fixed => Base::Fixed,
        BaseKind::Floating => Base::Floating,
    };
    let mut model = match model {
        Some(m) => m,
        None => read_model(&src, &mut file, base_dir, base)?,
    };
    match &file.robot.gravity {
        Some(g) => {
            finite_all(&src, "robot.gravity", Some(g.span()), g.get_ref())?;
            model.set_gravity(Vector3::from(*g.get_ref())).map_err(|e| src.error("robot.gravity", Some(g.span()), e.to_string()))?;
        }
        None => file.robot.gravity = Some(filled(model.gravity().into())),
    }
    if model.base() != base {
        return Err(src.error("robot.base", None, format!("the model given has a {:?} base, the file asks for {base:?}", model.base())));
    }
    let frame_name = &file.robot.frame;
    let frame = model.frame_id(frame_name.get_ref()).map_err(|_| {
        let names = model.frame_names();
        let shown: Vec<&str> = names.iter().rev().take(6).rev().copied().collect();
        src.error(
            "robot.frame",
            Some(frame_name.span()),
            format!("no frame '{}' in the model (its {} frames include: {})", frame_name.get_ref(), names.len(), shown.join(", ")),
        )
    })?;
    let limits = torque_limits(&src, &mut file, &model)?;

    // [payload]
    let p = &mut file.payload;
    let payload_mass = positive(&src, "payload.mass", &p.mass)?;
    let payload_com = *p.com.get_or_insert_with(|| filled([0.0; 3])).get_ref();
    finite_all(&src, "payload.com", p.com.as_ref().map(|c| c.span()), &payload_com)?;
    let payload_inertia = *p.inertia.get_or_insert_with(|| filled([0.0; 6])).get_ref();
    let inertia_span = p.inertia.as_ref().map(|c| c.span());
    finite_all(&src, "payload.inertia", inertia_span.clone(), &payload_inertia)?;
    Payload::new(payload_mass, Vector3::from(payload_com), inertia_matrix(&payload_inertia, 1.0))
        .map_err(|e| src.error("payload.inertia", inertia_span, format!("not a rigid body's inertia about its CoM at mass {payload_mass} kg: {e}")))?;
    let masses_field = p.masses.get_or_insert_with(|| filled(Masses::List(vec![payload_mass])));
    let masses = match masses_field.get_ref() {
        Masses::List(v) => {
            if v.is_empty() {
                return Err(src.error("payload.masses", Some(masses_field.span()), "must hold at least one mass"));
            }
            for (i, &m) in v.iter().enumerate() {
                if !(m.is_finite() && m > 0.0) {
                    return Err(src.error(format!("payload.masses[{i}]"), Some(masses_field.span()), format!("must be finite and > 0 kg, got {m}")));
                }
            }
            v.clone()
        }
        Masses::Range(r) => {
            let v = range_values(&src, "payload.masses", r)?;
            if let Some(bad) = v.iter().find(|m| !(**m > 0.0)) {
                return Err(src.error("payload.masses", Some(masses_field.span()), format!("masses must be > 0 kg, the range holds {bad}")));
            }
            v
        }
    };

    // [task]
    let t = &mut file.task;
    let d = *t.direction.get_ref();
    finite_all(&src, "task.direction", Some(t.direction.span()), &d)?;
    let norm = Vector3::from(d).norm();
    if !(norm > 1e-12) {
        return Err(src.error("task.direction", Some(t.direction.span()), "must not be the zero vector (a nonzero direction is normalized)"));
    }
    let direction = [d[0] / norm, d[1] / norm, d[2] / norm];
    let kind = match t.kind {
        schema::TaskKind::Release => TaskKind::Release,
        schema::TaskKind::Capture => TaskKind::Capture,
    };
    let (mut accel, mut speed, mut stop_time) = (f64::NAN, f64::NAN, f64::NAN);
    match kind {
        TaskKind::Release => {
            accel = required_positive(&src, "task.accel", &t.accel, "task.kind = \"release\" needs the hand acceleration, m/s²")?;
            not_for(&src, "task.speed", &t.speed, "release")?;
            not_for(&src, "task.stop_time", &t.stop_time, "release")?;
        }
        TaskKind::Capture => {
            speed = required_positive(&src, "task.speed", &t.speed, "task.kind = \"capture\" needs the approach speed, m/s")?;
            stop_time = required_positive(&src, "task.stop_time", &t.stop_time, "task.kind = \"capture\" needs the time to stop the target, s")?;
            not_for(&src, "task.accel", &t.accel, "capture")?;
        }
    }

    // [compute]
    let c = &mut file.compute;
    let optimize = c.optimize.get_or_insert_with(|| filled(Optimize::SumAbs));
    let objective = match optimize.get_ref() {
        Optimize::SumAbs => Objective::SumAbs,
        Optimize::MaxRatio => Objective::MaxRatio,
        Optimize::None => Objective::None,
    };
    let optimize_span = optimize.span();
    let ime_length = *c.ime_length.get_or_insert(true);
    let polytope_length = *c.polytope_length.get_or_insert(false);
    // The effective mass W·S and the impact simulation are free-flying quantities
    // (docs/theory.md §4.4, §6.1).
    let floating = model.is_floating();
    let given = c.effective_mass.is_some();
    let effective_mass = *c.effective_mass.get_or_insert(floating);
    if effective_mass && !floating && given {
        return Err(src.error("compute.effective_mass", None, "dᵀ(W·S)d is a free-flying quantity: needs robot.base = \"floating\""));
    }
    let impulse_field = c.impulse.get_or_insert_with(|| filled(kind == TaskKind::Capture && floating));
    let impulse = *impulse_field.get_ref();
    if impulse && kind == TaskKind::Release {
        return Err(src.error("compute.impulse", Some(impulse_field.span()), "the capture impulse needs task.kind = \"capture\""));
    }
    if impulse && !floating {
        return Err(src.error("compute.impulse", Some(impulse_field.span()), "the grasp impact is simulated free-floating: needs robot.base = \"floating\""));
    }

    // [sampling]
    let sampling = sampling(&src, &mut file, direction, objective, optimize_span)?;

    // [solver]
    let s = &mut file.solver;
    // The optimizer's own defaults for a hand-pose problem (every point imposes its pose: 24
    // starts from a restored pool, 150 iterations): they give the shipped release map's least
    // Σ|τ| at every point (docs/scenarios.md).
    let defaults = spacearm_optimize::MultiStart::default();
    let starts = count(&src, "solver.starts", s.starts.get_or_insert_with(|| filled(spacearm_optimize::MultiStart::POSED_STARTS as i64)), 1)?;
    let seed = *s.seed.get_or_insert(defaults.seed);
    let max_iterations = count(&src, "solver.max_iterations", s.max_iterations.get_or_insert_with(|| filled(defaults.local.max_iterations as i64)), 1)?;
    let tolerance = positive(&src, "solver.tolerance", s.tolerance.get_or_insert_with(|| filled(1e-6)))?;
    let min_singular_value = match &s.min_singular_value {
        None => None,
        Some(v) => Some(positive(&src, "solver.min_singular_value", v)?),
    };

    let points = masses.len() as u128
        * match &sampling {
            Sampling::Grid { x, y, z, orientations } => (x.len() as u128) * (y.len() as u128) * (z.len() as u128) * (orientations.len() as u128),
            Sampling::Postures { count, .. } => *count as u128,
        };
    if points > MAX_POINTS {
        return Err(src.error("sampling", None, format!("{points} points (masses × positions × orientations, or masses × samples): at most {MAX_POINTS}")));
    }

    Ok(Scenario {
        file,
        name: name.to_owned(),
        path: None,
        model,
        frame,
        limits,
        payload_mass,
        payload_com,
        payload_inertia,
        masses,
        kind,
        direction,
        accel,
        speed,
        stop_time,
        sampling,
        objective,
        ime_length,
        polytope_length,
        effective_mass,
        impulse,
        starts,
        seed,
        max_iterations,
        tolerance,
        min_singular_value,
    })
}

/// The symmetric inertia `[ixx, iyy, izz, ixy, ixz, iyz]` times `scale`.
pub(crate) fn inertia_matrix(i: &[f64; 6], scale: f64) -> Matrix3<f64> {
    let [xx, yy, zz, xy, xz, yz] = i.map(|v| v * scale);
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

fn read_model(src: &Source<'_>, file: &mut File, base_dir: &Path, base: Base) -> Result<Model> {
    let urdf = &mut file.robot.urdf;
    let path = base_dir.join(urdf.get_ref());
    if !path.is_file() {
        return Err(src.error("robot.urdf", Some(urdf.span()), format!("no such file: {}", path.display())));
    }
    let model = Model::from_urdf_file(&path, base).map_err(|e| src.error("robot.urdf", Some(urdf.span()), format!("cannot load {}: {e}", path.display())))?;
    // Absolute, so that the normalized file loads from anywhere.
    let absolute = std::fs::canonicalize(&path).unwrap_or(path);
    *urdf = Spanned::new(urdf.span(), absolute.display().to_string());
    file.robot.base.get_or_insert(match base {
        Base::Fixed => BaseKind::Fixed,
        Base::Floating => BaseKind::Floating,
    });
    Ok(model)
}

fn torque_limits(src: &Source<'_>, file: &mut File, model: &Model) -> Result<Vec<f64>> {
    let nq = model.nq();
    let joints = model.joint_names();
    match &file.robot.torque_limits {
        Some(l) => {
            let v = l.get_ref();
            if v.len() != nq {
                return Err(src.error(
                    "robot.torque_limits",
                    Some(l.span()),
                    format!("expected {nq} values (N·m, one per joint: {}), got {}", joints.join(", "), v.len()),
                ));
            }
            for (i, &x) in v.iter().enumerate() {
                if !(x.is_finite() && x > 0.0) {
                    return Err(src.error(
                        format!("robot.torque_limits[{i}]"),
                        Some(l.span()),
                        format!("joint '{}': must be finite and > 0 N·m, got {x}", joints[i]),
                    ));
                }
            }
            Ok(v.clone())
        }
        None => {
            let v = model.effort_limits();
            if let Some(i) = v.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(src.error(
                    "robot.torque_limits",
                    None,
                    format!("not given, and joint '{}' has no effort limit in the URDF (got {}): give one limit per joint, N·m", joints[i], v[i]),
                ));
            }
            file.robot.torque_limits = Some(filled(v.clone()));
            Ok(v)
        }
    }
}

fn sampling(src: &Source<'_>, file: &mut File, direction: [f64; 3], objective: Objective, optimize_span: std::ops::Range<usize>) -> Result<Sampling> {
    let s = &mut file.sampling;
    let kind = *s.kind.get_or_insert(SamplingKind::Grid);
    match kind {
        SamplingKind::Grid => {
            if objective == Objective::None {
                return Err(src.error(
                    "compute.optimize",
                    Some(optimize_span),
                    "\"none\" needs sampling.kind = \"postures\" (a grid pose is held by the optimizer: \"sum_abs\" or \"max_ratio\")",
                ));
            }
            not_for(src, "sampling.count", &s.count, "grid")?;
            if s.seed.is_some() {
                return Err(src.error("sampling.seed", None, "only for sampling.kind = \"postures\" (the optimizer's seed is solver.seed)"));
            }
            let axis = |key: &str, a: &Option<Spanned<Axis>>| -> Result<Vec<f64>> {
                let Some(a) = a else {
                    return Err(src.error(key, None, "missing: a grid needs x, y and z (a number or { start, stop, count }, m)"));
                };
                match a.get_ref() {
                    Axis::Value(v) if v.is_finite() => Ok(vec![*v]),
                    Axis::Value(v) => Err(src.error(key, Some(a.span()), format!("must be finite, got {v}"))),
                    Axis::Range(r) => range_values(src, key, r),
                }
            };
            let (x, y, z) = (axis("sampling.x", &s.x)?, axis("sampling.y", &s.y)?, axis("sampling.z", &s.z)?);
            let orientations = match (&s.orientations, &mut s.pointing) {
                (Some(_), Some(p)) => return Err(src.error("sampling.pointing", Some(p.span()), "give either orientations or pointing, not both")),
                (Some(list), None) => {
                    if list.is_empty() {
                        return Err(src.error("sampling.orientations", None, "must hold at least one quaternion [x, y, z, w]"));
                    }
                    let mut out = Vec::with_capacity(list.len());
                    for (i, q) in list.iter().enumerate() {
                        out.push(unit_quaternion(src, &format!("sampling.orientations[{i}]"), q)?);
                    }
                    out
                }
                (None, p) => {
                    let p = p.get_or_insert_with(|| filled(schema::Pointing { axis: HandAxis::Z, along: None }));
                    let (axis, along) = (p.get_ref().axis, p.get_ref().along.clone());
                    let along = match along {
                        None => direction,
                        Some(a) => {
                            let v = *a.get_ref();
                            finite_all(src, "sampling.pointing.along", Some(a.span()), &v)?;
                            if !(Vector3::from(v).norm() > 1e-12) {
                                return Err(src.error("sampling.pointing.along", Some(a.span()), "must not be the zero vector"));
                            }
                            v
                        }
                    };
                    vec![pointing(axis, along)]
                }
            };
            Ok(Sampling::Grid { x, y, z, orientations })
        }
        SamplingKind::Postures => {
            for (key, given) in [("sampling.x", s.x.is_some()), ("sampling.y", s.y.is_some()), ("sampling.z", s.z.is_some())] {
                if given {
                    return Err(src.error(key, None, "only for sampling.kind = \"grid\""));
                }
            }
            if s.orientations.is_some() || s.pointing.is_some() {
                return Err(src.error("sampling.orientations", None, "only for sampling.kind = \"grid\""));
            }
            let Some(c) = &s.count else {
                return Err(src.error("sampling.count", None, "missing: sampling.kind = \"postures\" needs the number of postures"));
            };
            let count = count(src, "sampling.count", c, 1)?;
            let seed = *s.seed.get_or_insert(1);
            Ok(Sampling::Postures { count, seed })
        }
    }
}

/// The rotation taking the hand's `axis` onto `along` by the shortest arc (a half turn about a
/// perpendicular axis when they are opposite), as `[x, y, z, w]`.
fn pointing(axis: HandAxis, along: [f64; 3]) -> [f64; 4] {
    let a = match axis {
        HandAxis::X => Vector3::x(),
        HandAxis::Y => Vector3::y(),
        HandAxis::Z => Vector3::z(),
    };
    let b = Vector3::from(along).normalize();
    let r = UnitQuaternion::rotation_between(&a, &b).unwrap_or_else(|| {
        let perp = if a.x.abs() < 0.9 { a.cross(&Vector3::x()) } else { a.cross(&Vector3::y()) };
        UnitQuaternion::from_axis_angle(&Unit::new_normalize(perp), std::f64::consts::PI)
    });
    [r.i, r.j, r.k, r.w]
}

fn unit_quaternion(src: &Source<'_>, key: &str, q: &Spanned<[f64; 4]>) -> Result<[f64; 4]> {
    let v = *q.get_ref();
    finite_all(src, key, Some(q.span()), &v)?;
    let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !((n - 1.0).abs() <= 1e-6) {
        return Err(src.error(key, Some(q.span()), format!("a unit quaternion [x, y, z, w] must have norm 1 within 1e-6, got {n}")));
    }
    Ok(v.map(|x| x / n))
}

/// The values of a range, both ends included (`count = 1`: `start`).
fn range_values(src: &Source<'_>, key: &str, r: &Range) -> Result<Vec<f64>> {
    let start = finite(src, &format!("{key}.start"), &r.start)?;
    let stop = finite(src, &format!("{key}.stop"), &r.stop)?;
    let n = count(src, &format!("{key}.count"), &r.count, 1)?;
    if n as u128 > MAX_POINTS {
        return Err(src.error(format!("{key}.count"), Some(r.count.span()), format!("must be at most {MAX_POINTS}, got {n}")));
    }
    let spacing = r.spacing.unwrap_or_default();
    if spacing == Spacing::Log && !(start > 0.0 && stop > 0.0) {
        return Err(src.error(format!("{key}.spacing"), Some(r.start.span()), format!("\"log\" needs start and stop > 0, got {start} and {stop}")));
    }
    if n == 1 {
        return Ok(vec![start]);
    }
    let last = (n - 1) as f64;
    let mut v: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 / last;
            match spacing {
                Spacing::Linear => start + (stop - start) * t,
                Spacing::Log => (start.ln() + (stop.ln() - start.ln()) * t).exp(),
            }
        })
        .collect();
    v[0] = start;
    v[n - 1] = stop;
    Ok(v)
}

fn finite(src: &Source<'_>, key: &str, v: &Spanned<f64>) -> Result<f64> {
    let x = *v.get_ref();
    if x.is_finite() { Ok(x) } else { Err(src.error(key, Some(v.span()), format!("must be finite, got {x}"))) }
}

fn positive(src: &Source<'_>, key: &str, v: &Spanned<f64>) -> Result<f64> {
    let x = *v.get_ref();
    if x.is_finite() && x > 0.0 { Ok(x) } else { Err(src.error(key, Some(v.span()), format!("must be finite and > 0, got {x}"))) }
}

fn required_positive(src: &Source<'_>, key: &str, v: &Option<Spanned<f64>>, why: &str) -> Result<f64> {
    match v {
        Some(v) => positive(src, key, v),
        None => Err(src.error(key, None, format!("missing: {why}"))),
    }
}

fn not_for<T>(src: &Source<'_>, key: &str, v: &Option<Spanned<T>>, kind: &str) -> Result<()> {
    match v {
        Some(v) => Err(src.error(key, Some(v.span()), format!("not used with kind = \"{kind}\": remove it"))),
        None => Ok(()),
    }
}

fn count(src: &Source<'_>, key: &str, v: &Spanned<i64>, min: i64) -> Result<usize> {
    let n = *v.get_ref();
    if n < min {
        return Err(src.error(key, Some(v.span()), format!("must be ≥ {min}, got {n}")));
    }
    usize::try_from(n).map_err(|_| src.error(key, Some(v.span()), format!("too large: {n}")))
}

fn finite_all(src: &Source<'_>, key: &str, span: Option<std::ops::Range<usize>>, v: &[f64]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(src.error(format!("{key}[{i}]"), span, format!("must be finite, got {}", v[i]))),
        None => Ok(()),
    }
}
