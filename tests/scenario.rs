//! Scenario files (docs/scenarios.md): parsing, errors naming the key and the line, the point
//! order, chunked evaluation bit for bit, and each output against the function it comes from.

use spacearm::capability::{CapabilityRequest, CapabilityWorkspace, ImeVariant, Task, TaskAxes, TorqueLimits};
use spacearm::dynamics::ModelData;
use spacearm::optimize::{TorqueCost, optimize_release};
use spacearm::scenario::{Column, STATUS_LEGEND, Sampling, Scenario, ScenarioError, TaskKind};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn shipped(name: &str) -> Scenario {
    Scenario::from_file(format!("{ROOT}/examples/scenarios/{name}")).unwrap()
}

/// A small release scenario on the shipped sat7, with `extra` replacing whole lines by key.
fn text(sampling: &str) -> String {
    format!(
        r#"[robot]
urdf = "examples/models/sat7.urdf"
frame = "hand"

[payload]
mass = 100.0
com = [0.0, 0.0, 0.25]
inertia = [4.166666666666667, 4.166666666666667, 4.166666666666667, 0.0, 0.0, 0.0]
masses = [10.0, 100.0]

[task]
kind = "release"
direction = [2.0, 0.0, 0.0]
accel = 0.1

[sampling]
{sampling}

[solver]
starts = 2
max_iterations = 60
"#
    )
}

const GRID: &str = "x = { start = 4.2, stop = 4.8, count = 3 }\ny = 0.0\nz = { start = 1.2, stop = 1.6, count = 2 }";

fn load(t: &str) -> Result<Scenario, ScenarioError> {
    Scenario::from_toml_str(t, ROOT, "test.toml")
}

fn line_of(t: &str, needle: &str) -> usize {
    t.lines().position(|l| l.contains(needle)).map(|i| i + 1).unwrap_or_else(|| panic!("{needle} not in the text"))
}

#[track_caller]
fn assert_error(t: &str, key: &str, line_with: Option<&str>) -> ScenarioError {
    let e = load(t).expect_err("must fail");
    assert_eq!(e.key, key, "{e}");
    assert_eq!(e.line, line_with.map(|n| line_of(t, n)), "{e}");
    assert!(e.to_string().starts_with("test.toml"), "{e}");
    e
}

#[test]
fn the_shipped_scenarios_parse() {
    let sc = shipped("sat7_release_map.toml");
    assert_eq!(sc.kind(), TaskKind::Release);
    assert_eq!(sc.dims(), vec![("mass", 4), ("x", 4), ("y", 3), ("z", 3), ("orientation", 1)]);
    assert_eq!(sc.n_points(), 144);
    let m = sc.masses();
    assert_eq!((m[0], m[3]), (10.0, 1000.0));
    assert!((m[1] - 10f64.powf(5.0 / 3.0)).abs() < 1e-9, "log spacing: {m:?}");
    assert_eq!(sc.torque_limits(), &[100.0; 7]);
    let names: Vec<_> = sc.outputs().iter().map(|v| v.name).collect();
    assert_eq!(
        names,
        ["status", "within_limits", "q", "tau", "sum_abs_tau", "max_torque_ratio", "ime_length", "effective_mass", "base_accel", "hand_position_error"]
    );
    let cap = shipped("sat7_capture.toml");
    assert_eq!(cap.kind(), TaskKind::Capture);
    assert!(cap.outputs().iter().any(|v| v.name == "impulse"));
    let tiny = Scenario::from_file(format!("{ROOT}/python/tests/data/tiny_map.toml")).unwrap();
    assert_eq!(tiny.n_points(), 12);
}

#[test]
fn the_normalized_file_round_trips() {
    let sc = shipped("sat7_release_map.toml");
    let again = Scenario::from_toml_str(&sc.to_toml(), "/nonexistent", "normalized.toml").unwrap();
    assert_eq!(sc, again);
    assert_eq!(sc.to_toml(), again.to_toml());
    let with_model = Scenario::from_toml_str_with_model(&sc.to_toml(), sc.model().clone(), "shipped").unwrap();
    assert_eq!(sc, with_model);
}

#[test]
fn grid_coordinates_and_flat_order() {
    let sc = load(&text(GRID)).unwrap();
    assert_eq!(sc.dims(), vec![("mass", 2), ("x", 3), ("y", 1), ("z", 2), ("orientation", 1)]);
    let Sampling::Grid { x, y, z, orientations } = sc.sampling() else { panic!() };
    assert_eq!(x, &[4.2, 4.5, 4.8]);
    assert_eq!(y, &[0.0]);
    assert_eq!(z, &[1.2, 1.6]);
    let c = sc.coords();
    assert_eq!((c.mass.as_slice(), c.x.as_slice(), c.orientation.len(), c.sample.len()), (&[10.0, 100.0][..], &x[..], 1, 0));
    // Default pointing: the hand's z axis along the (normalized) direction +x.
    let q = orientations[0];
    let s = std::f64::consts::FRAC_1_SQRT_2;
    assert!((q[1] - s).abs() < 1e-12 && (q[3] - s).abs() < 1e-12 && q[0].abs() < 1e-12 && q[2].abs() < 1e-12, "{q:?}");
    assert_eq!(sc.direction(), [1.0, 0.0, 0.0]);
    // C order: the last dimension fastest.
    assert_eq!(sc.unravel(0), vec![0, 0, 0, 0, 0]);
    assert_eq!(sc.unravel(1), vec![0, 0, 0, 1, 0]);
    assert_eq!(sc.unravel(2), vec![0, 1, 0, 0, 0]);
    assert_eq!(sc.unravel(6), vec![1, 0, 0, 0, 0]);
    assert_eq!(sc.unravel(11), vec![1, 2, 0, 1, 0]);
}

#[test]
fn unknown_key_names_key_and_line() {
    let t = text(GRID).replace("[solver]\n", "[solver]\nstrats = 3\n");
    let e = assert_error(&t, "solver.strats", Some("strats"));
    assert!(e.message.contains("unknown field"), "{e}");
    let t = text("x = { start = 4.2, stop = 4.8, cnt = 3 }\ny = 0.0\nz = 1.0");
    assert_error(&t, "sampling.x.cnt", Some("cnt"));
}

#[test]
fn a_syntax_error_names_the_key_on_its_line() {
    let t = text(GRID).replace("accel = 0.1", "accel = = 0.1");
    assert_error(&t, "task.accel", Some("accel = = 0.1"));
}

#[test]
fn wrong_type_names_key_and_line() {
    let t = text(GRID).replace("accel = 0.1", "accel = \"fast\"");
    assert_error(&t, "task.accel", Some("accel = \"fast\""));
    let t = text(GRID).replace("frame = \"hand\"", "frame = 3");
    assert_error(&t, "robot.frame", Some("frame = 3"));
}

#[test]
fn out_of_range_values_name_key_and_line() {
    let t = text("x = { start = 4.2, stop = 4.8, count = 0 }\ny = 0.0\nz = 1.0");
    let e = assert_error(&t, "sampling.x.count", Some("count = 0"));
    assert_eq!(e.to_string(), format!("test.toml:{}: sampling.x.count: must be ≥ 1, got 0", line_of(&t, "count = 0")));
    assert_error(&text(GRID).replace("masses = [10.0, 100.0]", "masses = [10.0, -1.0]"), "payload.masses[1]", Some("masses ="));
    assert_error(&text(GRID).replace("mass = 100.0", "mass = 0.0"), "payload.mass", Some("mass = 0.0"));
    assert_error(&text(GRID).replace("accel = 0.1", "accel = nan"), "task.accel", Some("accel = nan"));
    assert_error(&text(GRID).replace("[2.0, 0.0, 0.0]", "[0.0, 0.0, 0.0]"), "task.direction", Some("direction"));
    assert_error(&text(GRID).replace("starts = 2", "starts = -4"), "solver.starts", Some("starts = -4"));
    let big = "x = { start = 0.0, stop = 1.0, count = 10000 }\ny = { start = 0.0, stop = 1.0, count = 10000 }\nz = { start = 0.0, stop = 1.0, count = 2 }";
    assert_error(&text(big), "sampling", None);
    let t = text(&format!("{GRID}\norientations = [[0.0, 0.0, 0.0, 2.0]]"));
    assert_error(&t, "sampling.orientations[0]", Some("orientations"));
    let t = text(GRID).replace("frame = \"hand\"", "frame = \"hand\"\ntorque_limits = [1.0, 2.0]");
    assert_error(&t, "robot.torque_limits", Some("torque_limits"));
}

#[test]
fn missing_keys_and_misplaced_ones() {
    let t = text(GRID).replace("accel = 0.1\n", "");
    assert_error(&t, "task.accel", None);
    let t = text(GRID).replace("frame = \"hand\"\n", "");
    let e = load(&t).unwrap_err();
    assert_eq!(e.key, "robot.frame", "{e}");
    let t = text(GRID).replace("accel = 0.1", "accel = 0.1\nspeed = 0.2");
    assert_error(&t, "task.speed", Some("speed"));
}

#[test]
fn bad_frame_and_missing_urdf() {
    let t = text(GRID).replace("frame = \"hand\"", "frame = \"paw\"");
    let e = assert_error(&t, "robot.frame", Some("paw"));
    assert!(e.message.contains("'paw'") && e.message.contains("hand"), "{e}");
    let t = text(GRID).replace("sat7.urdf", "sat8.urdf");
    let e = assert_error(&t, "robot.urdf", Some("sat8"));
    assert!(e.message.contains("sat8.urdf"), "{e}");
    let e = Scenario::from_toml_str(&text(GRID), "/", "test.toml").unwrap_err();
    assert_eq!(e.key, "robot.urdf");
}

#[test]
fn chunks_concatenate_to_the_whole_bit_for_bit() {
    let sc = load(&text(GRID)).unwrap();
    let n = sc.n_points();
    let whole = sc.evaluate(0..n).unwrap();
    let mut parts = sc.evaluate(0..5).unwrap();
    parts.extend(sc.evaluate(5..n).unwrap());
    assert!(whole.bits_eq(&parts));
    let Some(Column::I8(status)) = whole.column("status") else { panic!() };
    assert!(status.iter().all(|s| STATUS_LEGEND.iter().any(|(c, _)| c == s)));
    assert!(status.iter().filter(|&&s| s <= 2).count() >= n / 2, "most of these poses are reachable: {status:?}");
    assert!(sc.evaluate(3..n + 1).is_err());
}

#[test]
fn a_release_point_matches_the_optimizer_and_the_front_door() {
    let sc = load(&text(GRID)).unwrap();
    let i = 7; // mass 100 kg, x = 4.2, z = 1.6
    let chunk = sc.evaluate(i..i + 1).unwrap();
    let Some(Column::I8(status)) = chunk.column("status") else { panic!() };
    assert!(status[0] <= 2, "status {}", status[0]);
    let Sampling::Grid { x, y, z, orientations } = sc.sampling() else { panic!() };
    let idx = sc.unravel(i);
    let (options, _) = sc.options([x[idx[1]], y[idx[2]], z[idx[3]]], orientations[idx[4]]);
    let payload = sc.payload_at(sc.masses()[idx[0]]).unwrap();
    let (frame, _) = sc.frame();
    let r = optimize_release(sc.model(), frame, &payload, sc.hand_accel(), TorqueCost::SumAbs, &options, None).unwrap();
    assert_eq!(chunk.f64("q").unwrap(), r.q.as_slice());
    assert_eq!(chunk.f64("tau").unwrap(), r.tau.as_slice());
    assert!(chunk.f64("hand_position_error").unwrap()[0] <= 1e-5);
    // The IME length at the returned posture from the capability front door.
    let task = Task::new(frame).axes(TaskAxes::ALL).torque_limits(TorqueLimits::Given(sc.torque_limits().to_vec()));
    let mut ws = CapabilityWorkspace::new(sc.model(), &CapabilityRequest::ime(task, payload).variant(ImeVariant::Paper)).unwrap();
    let mut data = sc.model().data();
    let e = ws.evaluate(sc.model(), &mut data, &r.q).unwrap();
    let len = e.length_along(&nalgebra::DVector::from_vec(vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0])).unwrap();
    assert_eq!(chunk.f64("ime_length").unwrap()[0], len);
    // Σ|τ| and the kick: the base accelerates against the push (−x).
    assert_eq!(chunk.f64("sum_abs_tau").unwrap()[0], r.tau.iter().map(|t| t.abs()).sum::<f64>());
    assert!(chunk.f64("base_accel").unwrap()[0] < 0.0, "{:?}", chunk.f64("base_accel"));
}

#[test]
fn an_unreachable_point_is_a_status_with_nan_not_an_error() {
    let sc = load(&text("x = 20.0\ny = 0.0\nz = 0.0")).unwrap();
    let chunk = sc.evaluate(0..sc.n_points()).unwrap();
    let Some(Column::I8(status)) = chunk.column("status") else { panic!() };
    assert!(status.iter().all(|&s| s == 3 || s == 4), "{status:?}");
    assert!(chunk.f64("q").unwrap().iter().all(|x| x.is_nan()));
    assert!(chunk.f64("sum_abs_tau").unwrap().iter().all(|x| x.is_nan()));
    let Some(Column::Bool(ok)) = chunk.column("within_limits") else { panic!() };
    assert!(ok.iter().all(|b| !b));
}

#[test]
fn sampled_postures_and_a_capture() {
    let t = text("kind = \"postures\"\ncount = 3\nseed = 5");
    let sc = load(&t).unwrap();
    assert_eq!(sc.dims(), vec![("mass", 2), ("sample", 3)]);
    assert_eq!(sc.coords().sample.len(), 3);
    let c = sc.evaluate(0..6).unwrap();
    let q = c.f64("q").unwrap();
    assert_eq!(&q[..7], sc.sample_posture(0).unwrap().as_slice());
    assert_eq!(&q[7 * 3..7 * 4], sc.sample_posture(0).unwrap().as_slice(), "the same samples for every mass");
    let cap = shipped("sat7_capture.toml");
    let c = cap.evaluate(0..1).unwrap();
    let Some(Column::I8(status)) = c.column("status") else { panic!() };
    assert!(status[0] <= 2, "{status:?}");
    let impulse = c.f64("impulse").unwrap()[0];
    assert!(impulse > 0.0 && impulse < 100.0 * 0.05 + 1e-9, "impulse {impulse}");
    assert!(c.f64("energy_lost").unwrap()[0] > 0.0);
}

#[test]
fn a_fixed_base_scenario_evaluates() {
    // sat7 bolted down: with the fixed base's default gravity (−9.81 m/s² along z) the 7 m arm
    // cannot hold itself within 100 N·m; in orbit (gravity 0) it can push and catch.
    let fixed = text(GRID).replace("frame = \"hand\"", "frame = \"hand\"\nbase = \"fixed\"");
    let sc = load(&fixed).unwrap();
    let Some(Column::I8(status)) = sc.evaluate(0..1).unwrap().column("status").cloned() else { panic!() };
    assert_eq!(status, [3]);
    let t = fixed.replace("frame = \"hand\"", "frame = \"hand\"\ngravity = [0.0, 0.0, 0.0]");
    assert_error(&t.replace("[solver]", "[compute]\neffective_mass = true\n\n[solver]"), "compute.effective_mass", None);
    let sc = load(&t).unwrap();
    let c = sc.evaluate(0..4).unwrap();
    let Some(Column::I8(status)) = c.column("status") else { panic!() };
    assert!(status.iter().any(|&s| s <= 2), "{status:?}");
    assert!(c.column("base_accel").is_none());
    let t = t.replace("kind = \"release\"", "kind = \"capture\"").replace("accel = 0.1", "speed = 0.05\nstop_time = 0.5");
    let sc = load(&t).unwrap();
    let c = sc.evaluate(0..2).unwrap();
    let Some(Column::I8(status)) = c.column("status") else { panic!() };
    assert!(status.iter().any(|&s| s <= 2), "{status:?}");
    assert!(c.column("impulse").is_none() && c.column("effective_mass").is_none());
    let t = t.replace("[solver]", "[compute]\nimpulse = true\n\n[solver]");
    assert_error(&t, "compute.impulse", Some("impulse = true"));
}

/// Without `[solver]` keys a scenario takes the optimizer's own defaults for a hand-pose problem
/// (starts, seed, iterations), so a map and `optimize_release` at their defaults solve the same
/// problem.
#[test]
fn solver_defaults_are_the_optimizers() {
    let t = text(GRID).replace("starts = 2\nmax_iterations = 60\n", "");
    let filled = load(&t).unwrap().to_toml();
    let d = spacearm::optimize::MultiStart::default();
    let solver = filled.split("[solver]").nth(1).expect("a [solver] table in the filled-in file");
    let starts = spacearm::optimize::MultiStart::POSED_STARTS as u64;
    for (key, value) in [("starts", starts), ("seed", d.seed), ("max_iterations", d.local.max_iterations as u64)] {
        assert!(solver.lines().any(|l| l.replace(' ', "") == format!("{key}={value}")), "{key} = {value} not in\n{solver}");
    }
}
