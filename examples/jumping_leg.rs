//! Worked example 1 of the paper (Kurazume & Hasegawa §3.1, docs/theory.md §3): the jumping leg.
//!
//! ```text
//! cargo run --release --example jumping_leg -- [--out DIR] [--json] [--urdf PATH]
//! cargo run --release --example jumping_leg -- --help    # every option with its default
//! ```
//!
//! Prints Figs. 3–9 as tables (or, with `--json`, one JSON object on stdout; Fig. 3 also with the
//! exact IME polygon, docs/theory.md §7, and the IME's share of it along the push +z) and writes
//! `fig3.svg` … `fig9.svg` under `--out DIR` (default `target/figures/jumping_leg/`). The study
//! itself is [`spacearm::studies::jumping_leg::run`] (Figs. 3–7) and [`spacearm::studies::jump`] (Figs. 8–9, the simulated jump); this program only prints and plots it.

#[path = "common/cli.rs"]
mod cli;
#[path = "common/jump.rs"]
mod jump;
#[path = "common/poly.rs"]
mod poly;
#[path = "common/svg.rs"]
mod svg;

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Parser;
use cli::{emit, fail, w};
use serde_json::{Value, json};
use spacearm::capability::{CapabilityError, CapabilityRequest, CapabilityWorkspace};
use spacearm::dynamics::{ModelData, Payload, forward_kinematics};
use spacearm::model::{Base, Model};
use spacearm::studies::jumping_leg::{self, BODY_MASS, Ellipse, JumpingLeg, Posture, TORQUE_LIMIT};
use svg::{LegendPos, Note, Panel, Shape};

/// The jumping leg (Kurazume & Hasegawa §3.1, docs/theory.md §3).
///
/// Prints Figs. 3–9 as tables, or with --json one JSON object, and writes fig3.svg … fig9.svg
/// under --out.
#[derive(Debug, Parser)]
#[command(name = cli::PROG)]
struct Args {
    #[command(flatten)]
    figures: cli::Figures,
    #[command(flatten)]
    output: cli::Json,
    /// Run on this URDF (fixed base; needs 2 joints and a frame `hip`) [default: the built-in leg, spacearm::models::jumping_leg()]
    #[arg(long, value_name = "PATH")]
    urdf: Option<PathBuf>,
    /// The jump (Figs. 8–9): friction coefficient at the foot
    #[arg(long, default_value_t = 1.0)]
    mu: f64,
    /// The jump: knee torque while pushing, N·m (extending the knee)
    #[arg(long, default_value_t = 300.0)]
    knee_torque: f64,
    /// The jump: how long the knee pushes before it locks, s
    #[arg(long, default_value_t = 0.1)]
    push_time: f64,
}

fn main() -> ExitCode {
    let args: Args = cli::parse();
    let model = match &args.urdf {
        None => spacearm::models::jumping_leg(),
        Some(p) => match Model::from_urdf_file(p, Base::Fixed) {
            Ok(m) => m,
            Err(e) => return fail(format!("cannot load {}: {e}", p.display()), 2),
        },
    };
    if model.nq() != 2 {
        return fail(format!("the model has {} joints, the jumping leg needs 2 (ankle, knee)", model.nq()), 2);
    }
    let setup = match Setup::of(&model) {
        Ok(s) => s,
        Err(e) => return fail(e, 2),
    };
    let study = match jumping_leg::run(model.clone()) {
        Ok(s) => s,
        Err(e) => return fail(e, 2),
    };
    let fig3_poly = match Fig3Polytope::of(&model, &study.fig3) {
        Ok(p) => p,
        Err(e) => return fail(format!("the Fig. 3 polytope: {e}"), 2),
    };
    let knees = match study.fig67.iter().map(|p| knee(&model, p)).collect::<Result<Vec<_>, _>>() {
        Ok(k) => k,
        Err(e) => return fail(e, 2),
    };
    let opts = spacearm::studies::jump::JumpOptions { mu: args.mu, knee_torque: args.knee_torque, push_time: args.push_time, ..Default::default() };
    if !(opts.mu.is_finite() && opts.mu >= 0.0 && opts.knee_torque.is_finite() && opts.push_time.is_finite() && opts.push_time >= 0.0) {
        return fail(
            format!("--mu {} must be finite and ≥ 0, --knee-torque {} finite, --push-time {} finite and ≥ 0", opts.mu, opts.knee_torque, opts.push_time),
            2,
        );
    }
    let jumps = match jump::Jumps::run(opts) {
        Ok(j) => j,
        Err(e) => return fail(e, 2),
    };
    let out = &args.figures.out;
    let figures = match write_figures(out, &study, &fig3_poly, &knees, &jumps) {
        Ok(f) => f,
        Err(e) => return fail(format!("writing the figures under {} failed: {e}", out.display()), 1),
    };
    if args.output.json {
        let mut v = match to_json(&study, &fig3_poly, &setup, &knees, &figures, args.urdf.as_deref()) {
            Ok(v) => v,
            Err(e) => return fail(e, 1),
        };
        if let (Value::Object(m), Value::Object(j)) = (&mut v, jumps.to_json(study.fig4.peak_phi1)) {
            m.extend(j);
        }
        for f in &figures {
            eprintln!("wrote {}", f.display());
        }
        emit(&format!("{v}\n"))
    } else {
        let mut o = String::new();
        report(&mut o, &study, &fig3_poly, &setup, &knees, args.urdf.as_deref());
        jumps.report(&mut o, study.fig4.peak_phi1);
        w!(o);
        for f in &figures {
            w!(o, "wrote {}", f.display());
        }
        emit(&o)
    }
}

// ---------------------------------------------------------------------------------------------
// Derived quantities (all from the study's data or the model).

/// What the model says about itself, for the setup lines.
struct Setup {
    link_mass: [f64; 2],
    link_length: [f64; 2],
}

impl Setup {
    fn of(model: &Model) -> Result<Self, String> {
        let mut data = model.data();
        let hip = model.frame_id("hip").map_err(|e| e.to_string())?;
        let q = [0.0; 2];
        let h = spacearm::dynamics::frame_placement(model, &mut data, &q, hip).map_err(|e| e.to_string())?.trans;
        let k = data.body_pose(1).ok_or("the model has no second body")?.trans;
        let f = data.body_pose(0).ok_or("the model has no first body")?.trans;
        let mass = |i: usize| model.bodies().get(i).map_or(0.0, |b| b.inertia.mass);
        Ok(Setup { link_mass: [mass(0), mass(1)], link_length: [(k - f).norm(), (h - k).norm()] })
    }
}

/// The push direction `[x, z]` of the jump (the body pushed up, as Figs. 4 and 9): +z.
const PUSH: [f64; 2] = [0.0, 1.0];

/// The exact IME of Fig. 3 (docs/theory.md §7) beside its ellipse: the box section
/// `{F : |Q F + b| ≤ τ^lim}` of the paper variant, a polygon in `[x, z]`.
struct Fig3Polytope {
    /// Its vertices, counter-clockwise `(x, z)`, N.
    boundary: Vec<(f64, f64)>,
    /// Its area, N².
    area: f64,
    /// `Polytope::length_along` [`PUSH`] (from the polygon's own center, the vertex centroid), N.
    length_along_push: f64,
    /// Its length along [`PUSH`] from the IME's center, N.
    length_from_ime_center: f64,
    /// The IME's length along [`PUSH`] (from its center), N.
    ime_length: f64,
}

impl Fig3Polytope {
    /// The polytope of the request the study's Fig. 3 IME uses ([`jumping_leg::Leg`]): frame `hip`,
    /// task `[vx, vz]`, `τ^lim` = [`TORQUE_LIMIT`], the [`BODY_MASS`] point mass, at rest, no
    /// gravity, paper variant.
    fn of(model: &Model, p: &Posture) -> Result<Self, CapabilityError> {
        let mut leg = jumping_leg::Leg::new(model.clone())?;
        let request = CapabilityRequest::ime(leg.task.clone(), Payload::point_mass(BODY_MASS)?);
        let mut ws = CapabilityWorkspace::new(&leg.model, &request)?;
        let q = [p.phi1, p.phi2];
        let poly = ws.evaluate_polytope(&leg.model, &mut leg.data, &q)?;
        // The ellipse of the same request (the study's `fig3.ime`), for its center and length.
        let e = ws.evaluate(&leg.model, &mut leg.data, &q)?;
        Ok(Fig3Polytope {
            boundary: poly::polygon(&poly),
            area: poly.volume(),
            length_along_push: poly.length_along(&poly::dir(&PUSH))?,
            length_from_ime_center: poly::length_from(&poly, e.center().as_slice(), &PUSH),
            ime_length: e.length_along(&poly::dir(&PUSH))?,
        })
    }

    /// IME length / polytope length along [`PUSH`], both from the IME's center: how conservative
    /// the ellipse is (≤ 1, the ellipse lies in the polygon).
    fn ratio(&self) -> f64 {
        self.ime_length / self.length_from_ime_center
    }
}

/// Knee position `[x, z]` (the origin of the second joint) at a posture.
fn knee(model: &Model, p: &Posture) -> Result<[f64; 2], String> {
    let mut data = model.data();
    forward_kinematics(model, &mut data, &[p.phi1, p.phi2]).map_err(|e| e.to_string())?;
    let k = data.body_pose(1).ok_or("the model has no second body")?.trans;
    Ok([k.x, k.z])
}

/// Angle of a principal direction from +x, degrees in (−90°, 90°] (an axis has no sign).
fn axis_deg(a: [f64; 2]) -> f64 {
    let d = a[1].atan2(a[0]).to_degrees();
    if d > 90.0 {
        d - 180.0
    } else if d <= -90.0 {
        d + 180.0
    } else {
        d
    }
}

/// Signed difference of two axis angles, degrees in (−90°, 90°].
fn axis_diff(a: f64, b: f64) -> f64 {
    let d = (b - a).rem_euclid(180.0);
    if d > 90.0 { d - 180.0 } else { d }
}

/// Distance from the center to the boundary along the unit direction at angle `t` (rad).
fn radial(e: &Ellipse, t: f64) -> f64 {
    let d = [t.cos(), t.sin()];
    let s: f64 = (0..2)
        .map(|k| {
            let c = d[0] * e.axes[k][0] + d[1] * e.axes[k][1];
            if e.semi_axes[k].is_finite() { (c / e.semi_axes[k]).powi(2) } else { 0.0 }
        })
        .sum();
    if s > 0.0 { 1.0 / s.sqrt() } else { f64::INFINITY }
}

/// IME vs MFE at one posture: the largest radial ratio over 3600 directions, and where.
struct Containment {
    max_ratio: f64,
    at_deg: f64,
    along_x: f64,
    along_z: f64,
}

fn containment(p: &Posture) -> Containment {
    let (mut max_ratio, mut at_deg) = (f64::NEG_INFINITY, 0.0);
    for i in 0..3600 {
        let t = PI * i as f64 / 3600.0; // ellipses are centrally symmetric: half a turn suffices
        let r = radial(&p.ime, t) / radial(&p.mfe, t);
        if r > max_ratio {
            (max_ratio, at_deg) = (r, t.to_degrees());
        }
    }
    Containment { max_ratio, at_deg, along_x: p.ime.along_x / p.mfe.along_x, along_z: p.ime.along_z / p.mfe.along_z }
}

/// Whether the IME's major axis lies on the shorter arc between the DME's and the MFE's.
fn ime_axis_between(p: &Posture) -> bool {
    let (d, i, m) = (axis_deg(p.dme.axes[0]), axis_deg(p.ime.axes[0]), axis_deg(p.mfe.axes[0]));
    (axis_diff(d, i).abs() + axis_diff(i, m).abs() - axis_diff(d, m).abs()).abs() < 1e-9
}

fn strictly_decreasing(v: &[f64]) -> bool {
    v.windows(2).all(|w| w[1] < w[0])
}

/// Rises to an interior maximum, then falls (at least one sample on each side).
fn single_interior_peak(v: &[f64]) -> bool {
    let Some(k) = (0..v.len()).max_by(|&a, &b| v[a].total_cmp(&v[b])) else {
        return false;
    };
    k > 0 && k + 1 < v.len() && v[..=k].windows(2).all(|w| w[1] > w[0]) && v[k..].windows(2).all(|w| w[1] < w[0])
}

/// Sweep rows to print: every ~0.1 rad plus the last sample.
fn table_rows(phi1: &[f64]) -> Vec<usize> {
    let step = if phi1.len() > 2 { ((0.1 / (phi1[1] - phi1[0])).round() as usize).max(1) } else { 1 };
    let mut rows: Vec<usize> = (0..phi1.len()).step_by(step).collect();
    if let Some(last) = phi1.len().checked_sub(1)
        && rows.last() != Some(&last)
    {
        rows.push(last);
    }
    rows
}

// ---------------------------------------------------------------------------------------------
// Text report.

fn report(o: &mut String, s: &JumpingLeg, poly3: &Fig3Polytope, setup: &Setup, knees: &[[f64; 2]], urdf: Option<&Path>) {
    let model = match urdf {
        Some(p) => format!("URDF {}", p.display()),
        None => "built-in spacearm::models::jumping_leg()".to_string(),
    };
    w!(o, "Jumping leg: Kurazume & Hasegawa §3.1 (docs/theory.md §3), model: {model}");
    w!(o);
    w!(o, "Setup");
    w!(
        o,
        "  links          {:.3} kg, {:.3} m (shank) and {:.3} kg, {:.3} m (thigh); uniform rods in the built-in leg",
        setup.link_mass[0],
        setup.link_length[0],
        setup.link_mass[1],
        setup.link_length[1]
    );
    w!(o, "  body           {BODY_MASS} kg point mass at frame `hip` (the payload)");
    w!(o, "  torque limits  τ^lim = {TORQUE_LIMIT} N·m on both joints");
    w!(o, "  task           hip [x, z]; at rest (q̇ = 0), no gravity in b: every set is centred at 0 (Eq. 18)");
    w!(o, "  angles         φ₁ of link 1 from the ground (+x), φ₂ the knee's relative angle");

    let p = &s.fig3;
    w!(o);
    w!(o, "Fig. 3  φ₁ = {:.0}°, φ₂ = {:.0}°, hip at (x, z) = ({:.3}, {:.3}) m", p.phi1.to_degrees(), p.phi2.to_degrees(), p.hip[0], p.hip[1]);
    w!(o, "  {:<4} {:<5} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}", "set", "unit", "semi-ax 1", "semi-ax 2", "dir 1 [°]", "dir 2 [°]", "along x", "along z");
    for (name, unit, e) in [("IME", "N", &p.ime), ("DME", "m/s²", &p.dme), ("MFE", "N", &p.mfe)] {
        w!(
            o,
            "  {:<4} {:<5} {:>10.3} {:>10.3} {:>10.1} {:>10.1} {:>10.3} {:>10.3}{}",
            name,
            unit,
            e.semi_axes[0],
            e.semi_axes[1],
            axis_deg(e.axes[0]),
            axis_deg(e.axes[1]),
            e.along_x,
            e.along_z,
            if e.empty { "  (empty)" } else { "" }
        );
    }
    w!(o, "  (dir k: principal direction of semi-axis k, degrees from +x; along x/z: center-to-boundary length)");
    let c = containment(p);
    w!(o, "  IME / MFE      along x {:.3}, along z {:.3}; largest over all directions {:.3} (at {:.1}° from +x)", c.along_x, c.along_z, c.max_ratio, c.at_deg);
    w!(o, "                 → IME inside the MFE in every direction: {}", yes_no(c.max_ratio < 1.0));
    w!(
        o,
        "  major axes     DME {:.1}°, IME {:.1}°, MFE {:.1}° → IME's between DME's and MFE's: {}",
        axis_deg(p.dme.axes[0]),
        axis_deg(p.ime.axes[0]),
        axis_deg(p.mfe.axes[0]),
        yes_no(ime_axis_between(p))
    );
    w!(
        o,
        "  IME polytope   exact (box section |Q F + b| ≤ τ^lim, docs/theory.md §7): {} vertices, area {:.3} N², along +z {:.3} N",
        poly3.boundary.len(),
        poly3.area,
        poly3.length_along_push
    );
    w!(
        o,
        "                 IME / polytope along +z {:.4}: the ellipse reaches {:.1} % of the exact set along the push (both from the IME's centre, here 0)",
        poly3.ratio(),
        100.0 * poly3.ratio()
    );

    let w = &s.fig4;
    let rows = table_rows(&w.phi1);
    let (first, last) = (w.phi1.first().copied().unwrap_or(0.0), w.phi1.last().copied().unwrap_or(0.0));
    w!(o);
    w!(o, "Fig. 4  IME length along +z, foot under the hip (φ₂ = π − 2φ₁); {} samples, φ₁ ∈ [{first:.2}, {last:.2}] rad", w.phi1.len());
    sweep_table(o, &w.phi1, &w.ime_z, &rows, "IME z [N]", setup);
    w!(
        o,
        "  peak           φ₁ = {:.4} rad ({:.2}°), φ₂ = {:.4} rad; IME along z = {:.3} N   (paper: 0.95 rad)",
        w.peak_phi1,
        w.peak_phi1.to_degrees(),
        PI - 2.0 * w.peak_phi1,
        w.peak_ime_z
    );
    w!(o, "  single interior peak: {}", yes_no(single_interior_peak(&w.ime_z)));

    w!(o);
    w!(o, "Fig. 5  DME length along +z, same sweep");
    sweep_table(o, &w.phi1, &w.dme_z, &rows, "DME z [m/s²]", setup);
    w!(o, "  strictly decreasing over all {} samples: {}", w.dme_z.len(), yes_no(strictly_decreasing(&w.dme_z)));

    w!(o);
    w!(o, "Figs. 6–7  four postures, foot under the hip");
    w!(
        o,
        "  {:>7} {:>7} {:>16} {:>16} {:>9} {:>17} {:>12} {:>20}",
        "φ₁ [°]",
        "φ₂ [°]",
        "knee (x, z) [m]",
        "hip (x, z) [m]",
        "IME z [N]",
        "IME semi-axes [N]",
        "DME z [m/s²]",
        "DME semi-axes [m/s²]"
    );
    for (p, k) in s.fig67.iter().zip(knees) {
        w!(
            o,
            "  {:>7.1} {:>7.1} {:>16} {:>16} {:>9.3} {:>17} {:>12.3} {:>20}",
            p.phi1.to_degrees(),
            p.phi2.to_degrees(),
            format!("({:.3}, {:.3})", k[0], k[1]),
            format!("({:.3}, {:.3})", p.hip[0], p.hip[1]),
            p.ime.along_z,
            format!("{:.2}, {:.2}", p.ime.semi_axes[0], p.ime.semi_axes[1]),
            p.dme.along_z,
            format!("{:.2}, {:.2}", p.dme.semi_axes[0], p.dme.semi_axes[1]),
        );
    }
    let ime_z: Vec<f64> = s.fig67.iter().map(|p| p.ime.along_z).collect();
    let dme_z: Vec<f64> = s.fig67.iter().map(|p| p.dme.along_z).collect();
    w!(
        o,
        "  stretching the leg: DME along z strictly decreasing: {}; IME along z rises then falls: {}",
        yes_no(strictly_decreasing(&dme_z)),
        yes_no(single_interior_peak(&ime_z))
    );
}

fn sweep_table(o: &mut String, phi1: &[f64], v: &[f64], rows: &[usize], head: &str, setup: &Setup) {
    let reach = setup.link_length[0] + setup.link_length[1];
    w!(o, "  {:>8} {:>8} {:>8} {:>9} {:>13}", "φ₁ [rad]", "φ₁ [°]", "φ₂ [rad]", "hip z [m]", head);
    for &i in rows {
        let (p, y) = (phi1[i], v[i]);
        // With φ₂ = π − 2φ₁ the thigh is at π − φ₁ from +x, so the hip is at z = (l₁ + l₂) sin φ₁.
        w!(o, "  {:>8.2} {:>8.1} {:>8.3} {:>9.3} {:>13.3}", p, p.to_degrees(), PI - 2.0 * p, reach * p.sin(), y);
    }
}

fn yes_no(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

// ---------------------------------------------------------------------------------------------
// JSON.

fn to_json(s: &JumpingLeg, poly3: &Fig3Polytope, setup: &Setup, knees: &[[f64; 2]], figures: &[PathBuf], urdf: Option<&Path>) -> Result<Value, String> {
    let err = |e: serde_json::Error| format!("cannot serialize the study: {e}");
    let c = containment(&s.fig3);
    let mut fig3 = serde_json::to_value(&s.fig3).map_err(err)?;
    if let Value::Object(m) = &mut fig3 {
        m.insert(
            "ime_over_mfe".into(),
            json!({
                "along_x": c.along_x,
                "along_z": c.along_z,
                "max_radial_ratio": c.max_ratio,
                "max_radial_ratio_at_deg": c.at_deg,
                "ime_inside_mfe": c.max_ratio < 1.0,
            }),
        );
        m.insert("ime_major_axis_between_dme_and_mfe".into(), json!(ime_axis_between(&s.fig3)));
        m.insert(
            "polytope".into(),
            json!({
                "set": "IME box section |Q F + b| <= tau_lim (paper variant, docs/theory.md §7)",
                "vertices": poly3.boundary.len(),
                "boundary": poly3.boundary.iter().map(|v| [v.0, v.1]).collect::<Vec<_>>(),
                "volume": poly3.area,
                "push_direction": PUSH,
                "length_along_push": poly3.length_along_push,
                "length_along_push_from_ime_center": poly3.length_from_ime_center,
                "ime_length_along_push": poly3.ime_length,
                "ime_to_polytope_length_ratio": poly3.ratio(),
            }),
        );
    }
    let mut fig67 = Vec::with_capacity(s.fig67.len());
    for (p, k) in s.fig67.iter().zip(knees) {
        let mut v = serde_json::to_value(p).map_err(err)?;
        if let Value::Object(m) = &mut v {
            m.insert("knee".into(), json!(k));
        }
        fig67.push(v);
    }
    let w = &s.fig4;
    Ok(json!({
        "setup": {
            "link_mass_kg": setup.link_mass,
            "link_length_m": setup.link_length,
            "body_mass_kg": BODY_MASS,
            "torque_limit_nm": TORQUE_LIMIT,
            "task": ["vx", "vz"],
            "at_rest": true,
            "gravity_in_b": false,
        },
        "fig3": fig3,
        "fig4": {
            "phi1": w.phi1,
            "ime_z": w.ime_z,
            "peak_phi1": w.peak_phi1,
            "peak_phi1_deg": w.peak_phi1.to_degrees(),
            "peak_ime_z": w.peak_ime_z,
            "single_interior_peak": single_interior_peak(&w.ime_z),
        },
        "fig5": {
            "phi1": w.phi1,
            "dme_z": w.dme_z,
            "strictly_decreasing": strictly_decreasing(&w.dme_z),
        },
        "fig67": fig67,
        "figures": figures.iter().map(|f| f.display().to_string()).collect::<Vec<_>>(),
        "model_urdf": urdf.map(|p| p.display().to_string()),
    }))
}

// ---------------------------------------------------------------------------------------------
// Figures.

fn write_figures(out: &Path, s: &JumpingLeg, poly3: &Fig3Polytope, knees: &[[f64; 2]], jumps: &jump::Jumps) -> Result<Vec<PathBuf>, svg::Error> {
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let mut written = Vec::new();
    let mut put = |name: &str, size: (u32, u32), caption: &str, panels: &[Panel]| -> Result<(), svg::Error> {
        let path = out.join(name);
        svg::write(&path, size, caption, panels)?;
        written.push(path);
        Ok(())
    };
    let (c3, p3) = fig3(&s.fig3, poly3);
    put("fig3.svg", (1200, 620), &c3, &p3)?;
    put("fig4.svg", (900, 560), "Fig. 4 — vertical force from the IME (foot under the hip, φ₂ = π − 2φ₁)", &[fig4(s)])?;
    put("fig5.svg", (900, 560), "Fig. 5 — vertical acceleration from the DME (same sweep)", &[fig5(s)])?;
    let (c6, p6) = fig67(s, knees, true);
    put("fig6.svg", (1400, 560), &c6, &p6)?;
    let (c7, p7) = fig67(s, knees, false);
    put("fig7.svg", (1400, 560), &c7, &p7)?;
    let (c8, p8) = jumps.fig8();
    put("fig8.svg", (1500, 520), &c8, &p8)?;
    let f9 = jumps.fig9(&s.fig4.phi1, &s.fig4.ime_z, s.fig4.peak_phi1);
    put("fig9.svg", (900, 560), "Fig. 9 — jump height against φ₁ (hip above the foot at the start), over the IME of Fig. 4", &[f9])?;
    Ok(written)
}

fn ellipse_shape(e: &Ellipse, center: [f64; 2], scale: f64, color: svg::RGBColor) -> Shape {
    let c = [center[0] + scale * e.center[0], center[1] + scale * e.center[1]];
    Shape::line(svg::ellipse_boundary(c, e.semi_axes, e.axes, scale, 240), color).width(3)
}

fn major_axis(e: &Ellipse, color: svg::RGBColor) -> Shape {
    Shape::line(svg::axis_segment(e.center, e.axes[0], e.semi_axes[0]), color).width(1).dashed()
}

fn fig3(p: &Posture, poly3: &Fig3Polytope) -> (String, Vec<Panel>) {
    let caption = format!("Fig. 3 — IME, MFE and DME at φ₁ = {:.0}°, φ₂ = {:.0}° (body 1 kg, τ^lim = 10 N·m)", p.phi1.to_degrees(), p.phi2.to_degrees());
    let mut force = Panel::new("force on the body [N]", "x [N]", "z [N]");
    force.shapes = vec![
        ellipse_shape(&p.mfe, [0.0; 2], 1.0, svg::ORANGE_).label(format!("MFE (major axis {:.0}°)", axis_deg(p.mfe.axes[0]))),
        ellipse_shape(&p.ime, [0.0; 2], 1.0, svg::BLUE_).label(format!("IME (major axis {:.0}°)", axis_deg(p.ime.axes[0]))),
        major_axis(&p.mfe, svg::ORANGE_),
        major_axis(&p.ime, svg::BLUE_),
        Shape::line(svg::polygon_outline(&poly3.boundary), svg::PURPLE_).width(2).dashed().label(format!(
            "exact IME polytope (dashed, |τ| ≤ τ^lim): {:.2} N along +z; IME/polytope {:.3}",
            poly3.length_along_push,
            poly3.ratio()
        )),
    ];
    force.equal_aspect = true;
    force.zero_lines = true;
    force.legend = Some(LegendPos::UpperLeft);
    force.range = svg::bbox(&force.shapes, &[]).map(|b| svg::pad(b, 0.06));
    let mut acc = Panel::new("acceleration of the body [m/s²]", "x [m/s²]", "z [m/s²]");
    acc.shapes = vec![
        ellipse_shape(&p.dme, [0.0; 2], 1.0, svg::GREEN_).label(format!("DME (major axis {:.0}°)", axis_deg(p.dme.axes[0]))),
        major_axis(&p.dme, svg::GREEN_),
    ];
    acc.equal_aspect = true;
    acc.zero_lines = true;
    acc.legend = Some(LegendPos::UpperLeft);
    acc.range = svg::bbox(&acc.shapes, &[]).map(|b| svg::pad(b, 0.06));
    (caption, vec![force, acc])
}

fn sweep_panel(phi1: &[f64], v: &[f64], y_label: &str, label: &str, color: svg::RGBColor) -> Panel {
    let mut panel = Panel::new("", "φ₁ [rad]", y_label);
    panel.shapes = vec![Shape::line(phi1.iter().copied().zip(v.iter().copied()).collect(), color).width(3).label(label)];
    let top = v.iter().copied().filter(|y| y.is_finite()).fold(0.0, f64::max);
    panel.range = Some(((0.0, PI / 2.0), (0.0, 1.15 * top.max(1e-9))));
    panel.legend = Some(LegendPos::UpperRight);
    panel
}

fn fig4(s: &JumpingLeg) -> Panel {
    let w = &s.fig4;
    let mut panel = sweep_panel(&w.phi1, &w.ime_z, "IME length along z [N]", "IME along +z", svg::BLUE_);
    panel.shapes.push(Shape::line(vec![(w.peak_phi1, 0.0), (w.peak_phi1, w.peak_ime_z)], svg::GREY_).width(1).dashed());
    let text = format!("peak: φ₁ = {:.4} rad ({:.1}°), {:.2} N", w.peak_phi1, w.peak_phi1.to_degrees(), w.peak_ime_z);
    // Annotation above the peak, shifted left when the peak is in the right half.
    let dx = if w.peak_phi1 > 0.5 * PI / 2.0 { -150 } else { 10 };
    panel.notes.push(Note::new((w.peak_phi1, w.peak_ime_z), text, svg::RED_).offset(dx, -26));
    panel.legend = Some(LegendPos::UpperRight);
    panel
}

fn fig5(s: &JumpingLeg) -> Panel {
    let w = &s.fig4;
    let label = if strictly_decreasing(&w.dme_z) { "DME along +z (strictly decreasing)" } else { "DME along +z" };
    sweep_panel(&w.phi1, &w.dme_z, "DME length along z [m/s²]", label, svg::GREEN_)
}

fn fig67(s: &JumpingLeg, knees: &[[f64; 2]], ime: bool) -> (String, Vec<Panel>) {
    let pick = |p: &Posture| if ime { p.ime.clone() } else { p.dme.clone() };
    let largest = s.fig67.iter().map(|p| pick(p).semi_axes[0]).filter(|a| a.is_finite()).fold(0.0, f64::max);
    let scale = svg::nice_scale(largest, 0.7);
    let (name, unit, color) = if ime { ("IME", "N", svg::BLUE_) } else { ("DME", "m/s²", svg::GREEN_) };
    let caption = format!(
        "Fig. {} — {name} at four postures, foot under the hip; ellipse drawn at the hip, scale 1 {unit} ↦ {} m",
        if ime { 6 } else { 7 },
        fmt_scale(scale)
    );
    let mut panels: Vec<Panel> = s
        .fig67
        .iter()
        .zip(knees)
        .map(|(p, k)| {
            let e = pick(p);
            let mut panel =
                Panel::new(format!("φ₁ = {:.0}°, φ₂ = {:.0}°; {name} z = {:.2} {unit}", p.phi1.to_degrees(), p.phi2.to_degrees(), e.along_z), "x [m]", "z [m]");
            panel.shapes = vec![
                Shape::line(vec![(0.0, 0.0), (k[0], k[1]), (p.hip[0], p.hip[1])], svg::GREY_).width(4).dots(5).label("leg"),
                ellipse_shape(&e, p.hip, scale, color).label(format!("{name} (1 {unit} ↦ {} m)", fmt_scale(scale))),
                Shape::line(vec![(p.hip[0], p.hip[1]), (p.hip[0], p.hip[1] + scale * e.along_z)], svg::RED_).width(2).label(format!("{name} along +z")),
            ];
            panel.equal_aspect = true;
            panel
        })
        .collect();
    // One common range (the foot and some ground included) so the four drawings share the scale.
    let mut range = None;
    for panel in &panels {
        if let Some(b) = svg::bbox(&panel.shapes, &[]) {
            range = Some(range.map_or(b, |r| svg::union(r, b)));
        }
    }
    let range = range.map(|((x0, x1), (y0, y1))| svg::pad(((x0.min(-0.2), x1), (y0.min(0.0), y1)), 0.05));
    for (i, panel) in panels.iter_mut().enumerate() {
        panel.range = range;
        panel.hlines = vec![0.0];
        // One legend, in the first drawing (the folded leg leaves its upper right free).
        panel.legend = if i == 0 { Some(LegendPos::UpperRight) } else { None };
    }
    (caption, panels)
}

fn fmt_scale(s: f64) -> String {
    let t = format!("{s:.6}");
    t.trim_end_matches('0').trim_end_matches('.').to_string()
}
