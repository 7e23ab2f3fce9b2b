//! Worked example 2 of the paper (Kurazume & Hasegawa §3.2, docs/theory.md §4.6): a 7-DOF arm on a
//! 1000 kg satellite releases a small satellite. The main job of spacearm.
//!
//! ```text
//! cargo run --release --example release_7dof -- [--out DIR] [--json] [--urdf PATH] [--frame NAME]
//!                                                [--qa ANGLES] [--qb ANGLES] [--builtin] [--no-optimize]
//!                                                [--min-sigma S] [--starts N]
//! cargo run --release --example release_7dof -- --help    # every option with its default
//! ```
//!
//! Prints Fig. 12 (the free-flying IME of postures A and B, beside the exact polytope of the same
//! request, docs/theory.md §7: its vertices, volume, length along the push and the IME's share of
//! it) and the Fig. 13 table (payload 10–1000 kg: `Σ|τᵢ|`, `‖f_h‖`, efficiency `‖f_h‖/Σ|τᵢ|`)
//! beside the optimizer's posture for each mass (least `Σ|τᵢ|`, docs/theory.md §5), or with `--json` one JSON object,
//! and writes `fig12.svg`, `fig13.svg` under `--out DIR` (default
//! `target/figures/release_7dof/`). The study itself is [`spacearm::studies::release::run`].

#[path = "common/cli.rs"]
mod cli;
#[path = "common/poly.rs"]
mod poly;
#[path = "common/svg.rs"]
mod svg;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Parser;
use clap::builder::NonEmptyStringValueParser;
use cli::{fail, w};
use serde_json::{Value, json};
use spacearm::capability::{CapabilityError, CapabilityRequest, CapabilityWorkspace, Task, TorqueLimits};
use spacearm::dynamics::ModelData;
use spacearm::model::{Base, FrameId, Model};
use spacearm::studies::release::{self, ACCEL, FIG12_MASS, MASSES, Optimized, PAYLOAD_EDGE, Release, SAT7_POSTURE_A, SAT7_POSTURE_B};
use svg::{Key, LegendPos, Note, Panel, Shape};

/// The shipped URDF of the built-in satellite.
const SAT7_URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/models/sat7.urdf");

/// Releasing a small satellite from a free-flying 7-DOF arm (Kurazume & Hasegawa §3.2, docs/theory.md §4.6).
///
/// Prints Fig. 12 (the free-flying IME of postures A and B) and the Fig. 13 table (payload
/// 10–1000 kg) beside the optimizer's posture for each mass, or with --json one JSON object,
/// and writes fig12.svg and fig13.svg under --out.
#[derive(Debug, Parser)]
#[command(name = cli::PROG)]
struct Args {
    #[command(flatten)]
    figures: cli::Figures,
    #[command(flatten)]
    output: cli::Json,
    /// Any robot; its root link becomes the free-flying base [default: the shipped examples/models/sat7.urdf]
    #[arg(long, value_name = "PATH", conflicts_with = "builtin")]
    urdf: Option<PathBuf>,
    /// The hand frame holding the payload [default: hand, else the last frame]
    #[arg(long, value_name = "NAME", value_parser = NonEmptyStringValueParser::new())]
    frame: Option<String>,
    /// Posture A: comma-separated joint angles in rad, model joint order [default: the documented posture A for sat7's joints, else a generic fold of the first half of the arm]
    #[arg(long, value_name = "ANGLES", value_parser = cli::angles, allow_hyphen_values = true)]
    qa: Option<cli::Angles>,
    /// Posture B, as --qa [default: the documented posture B for sat7's joints, else a generic fold of the second half of the arm]
    #[arg(long, value_name = "ANGLES", value_parser = cli::angles, allow_hyphen_values = true)]
    qb: Option<cli::Angles>,
    /// Use the satellite built in code (spacearm::models::sat7) instead of the URDF
    #[arg(long)]
    builtin: bool,
    /// Skip the posture optimizer (docs/theory.md §5)
    #[arg(long)]
    no_optimize: bool,
    /// Keep σ_min(J*) ≥ S at the optimized posture, away from singular ones (posture A has 0.265, B 0.357; 0 = unconstrained)
    #[arg(long, value_name = "S", default_value_t = 0.1, value_parser = cli::non_negative, allow_negative_numbers = true)]
    min_sigma: f64,
    /// Random starts of the optimizer per payload mass, besides A, B and the previous mass's optimum (seeded, reproducible)
    #[arg(long, value_name = "N", default_value_t = 8, value_parser = cli::count, allow_negative_numbers = true)]
    starts: usize,
}

/// Whether `model` has sat7's joints, so that the documented postures apply.
fn is_sat7_like(model: &Model) -> bool {
    model.joint_names() == (1..=7).map(|i| format!("joint{i}")).collect::<Vec<_>>()
}

/// Generic postures for any robot: every joint at 0.3 rad (clamped into its range), and the
/// first (A) or second (B) half of the joints folded by alternating ±1.2 rad.
fn generic_postures(model: &Model) -> (Vec<f64>, Vec<f64>) {
    let n = model.nq();
    let clamp = |i: usize, x: f64| {
        let l = &model.bodies()[i].joint.limits;
        if l.lower.is_finite() && l.upper.is_finite() { x.clamp(l.lower, l.upper) } else { x }
    };
    let fold = |first: bool| -> Vec<f64> {
        (0..n)
            .map(|i| {
                let in_half = if first { i < n.div_ceil(2) } else { i >= n / 2 };
                let x = if in_half { if i % 2 == 0 { 1.2 } else { -1.2 } } else { 0.3 };
                clamp(i, x)
            })
            .collect()
    };
    (fold(true), fold(false))
}

fn main() -> ExitCode {
    let args: Args = cli::parse();
    let urdf: Option<PathBuf> = if args.builtin { None } else { Some(args.urdf.clone().unwrap_or_else(|| PathBuf::from(SAT7_URDF))) };
    let model = match &urdf {
        None => spacearm::models::sat7(Base::Floating),
        Some(p) => match Model::from_urdf_file(p, Base::Floating) {
            Ok(m) => m,
            Err(e) => return fail(format!("cannot load {}: {e}", p.display()), 2),
        },
    };
    if model.nq() == 0 {
        let what = urdf.as_ref().map_or_else(|| "the built-in robot".to_string(), |p| p.display().to_string());
        return fail(format!("{what} has no joints: the release study needs an arm with at least one joint to hold the payload"), 2);
    }
    let frame_name = match &args.frame {
        Some(f) => f.clone(),
        None if model.frame_id("hand").is_ok() => "hand".into(),
        None => model.frame_names().last().map(|s| s.to_string()).unwrap_or_default(),
    };
    let frame = match model.frame_id(&frame_name) {
        Ok(f) => f,
        Err(e) => return fail(e, 2),
    };
    let (default_a, default_b) = if is_sat7_like(&model) { (SAT7_POSTURE_A.to_vec(), SAT7_POSTURE_B.to_vec()) } else { generic_postures(&model) };
    let qa = args.qa.map_or(default_a, |a| a.0);
    let qb = args.qb.map_or(default_b, |a| a.0);
    for (name, q) in [("--qa", &qa), ("--qb", &qb)] {
        if q.len() != model.nq() {
            return fail(format!("{name} has {} angles, the model has {} joints ({})", q.len(), model.nq(), model.joint_names().join(", ")), 2);
        }
        for (i, (x, b)) in q.iter().zip(model.bodies()).enumerate() {
            let l = &b.joint.limits;
            if *x < l.lower || *x > l.upper {
                return fail(format!("{name}: joint {i} '{}' at {x} rad is outside its range [{}, {}]", b.joint.name, l.lower, l.upper), 2);
            }
        }
    }
    // One posture at a time, so that an error says which posture it is about.
    let mut study: Option<Release> = None;
    for (name, q) in [("A", &qa), ("B", &qb)] {
        match release::run(&model, frame, &[(name, q)], &MASSES) {
            Ok(s) => match &mut study {
                None => study = Some(s),
                Some(all) => all.postures.extend(s.postures),
            },
            Err(e) => return fail(format!("posture {name} (q = [{}] rad): {e}", fmt_list(q, 3)), 2),
        }
    }
    let Some(study) = study else { return fail("no posture", 2) };
    // The exact polytope beside each IME; a robot too large for it (more than SUBSET_LIMIT row
    // subsets) still gets everything else.
    let polys: Vec<Result<Fig12Polytope, String>> = study.postures.iter().map(|p| fig12_polytope(&model, frame, &p.q).map_err(|e| e.to_string())).collect();
    // --min-sigma 0: no singularity margin.
    let min_sigma = (args.min_sigma > 0.0).then_some(args.min_sigma);
    let optimized = if !args.no_optimize {
        match optimize(&model, frame, &qa, &qb, args.starts, min_sigma) {
            Ok(o) => Some(o),
            Err(e) => return fail(format!("optimizer: {e}"), 2),
        }
    } else {
        None
    };
    let figures = match write_figures(&args.figures.out, &study, &polys, optimized.as_ref()) {
        Ok(f) => f,
        Err(e) => return fail(format!("writing the figures under {} failed: {e}", args.figures.out.display()), 1),
    };
    if args.output.json {
        match serde_json::to_string_pretty(&to_json(&study, &polys, optimized.as_ref(), urdf.as_deref(), &figures)) {
            Ok(s) => cli::emit(&format!("{s}\n")),
            Err(e) => fail(e, 1),
        }
    } else {
        cli::emit(&tables(&study, &polys, optimized.as_ref(), urdf.as_deref(), &figures))
    }
}

/// The exact IME of Fig. 12 at one posture (docs/theory.md §7) beside its ellipsoid: the box
/// section `{F : |Q* F| ≤ τ^lim}` of the paper variant, six task axes.
struct Fig12Polytope {
    /// Number of vertices of the 6-D polytope.
    vertices: usize,
    /// Its 6-D volume, N³·(N·m)³.
    volume: f64,
    /// `Polytope::length_along` the push direction (from the polytope's own center), N.
    length_along_push: f64,
    /// The polytope's length along the push direction from the IME's center, N.
    length_from_ime_center: f64,
    /// The IME's length along the push direction (from its center), N.
    ime_length: f64,
    /// The section with zero moment and `f_y = 0` (as the ellipse drawn): counter-clockwise `(f_x, f_z)`, N.
    xz: Vec<(f64, f64)>,
    /// Area of that section, N².
    xz_area: f64,
}

impl Fig12Polytope {
    /// IME length / polytope length along the push direction, both from the IME's center: how
    /// conservative the ellipsoid is (≤ 1, the ellipsoid lies in the polytope).
    fn ratio(&self) -> f64 {
        self.ime_length / self.length_from_ime_center
    }
}

/// The polytope of the request the study's Fig. 12 IME uses ([`release::run`]): hand `frame`, six
/// task axes, `τ^lim` from the model, the [`FIG12_MASS`] payload in the hand, the paper variant.
fn fig12_polytope(model: &Model, frame: FrameId, q: &[f64]) -> Result<Fig12Polytope, CapabilityError> {
    let task = Task::new(frame).torque_limits(TorqueLimits::FromModel);
    let mut ws = CapabilityWorkspace::new(model, &CapabilityRequest::ime(task, release::payload_in_hand(FIG12_MASS)?))?;
    let mut data = model.data();
    let p = ws.evaluate_polytope(model, &mut data, q)?;
    let e = ws.evaluate(model, &mut data, q)?;
    let ime_length = e.length_along(&poly::dir(&ACCEL))?;
    let length_from_ime_center = poly::length_from(&p, e.center().as_slice(), &ACCEL);
    let xz = p.section(&[0, 2])?;
    Ok(Fig12Polytope {
        vertices: p.vertices().nrows(),
        volume: p.volume(),
        length_along_push: p.length_along(&poly::dir(&ACCEL))?,
        length_from_ime_center,
        ime_length,
        xz: poly::polygon(&xz),
        xz_area: xz.volume(),
    })
}

/// The optimizer for every mass, with a progress bar on stderr (hidden when it is not a terminal).
fn optimize(
    model: &Model,
    frame: spacearm::model::FrameId,
    qa: &[f64],
    qb: &[f64],
    starts: usize,
    min_sigma: Option<f64>,
) -> Result<Optimized, spacearm::optimize::OptimizeError> {
    let per_mass = starts + 6;
    let bar = indicatif::ProgressBar::new((MASSES.len() * per_mass) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("optimizing postures {bar:30} {pos}/{len} local solves [{elapsed_precise}] {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let progress = |k: usize, p: spacearm::optimize::Progress| {
        if p.stage == spacearm::optimize::multistart::Stage::Solving {
            bar.set_position((k * per_mass + p.finished) as u64);
            bar.set_message(format!("{} kg", MASSES[k]));
        }
    };
    let ms = spacearm::optimize::MultiStart { starts: Some(starts), seed: 2026, ..Default::default() };
    // The hand stays where posture A holds it (A and B of sat7 share that pose): the optimizer
    // chooses how to fold the arm behind the same grasp, as the paper's comparison does.
    let mut data = model.data();
    let pose = spacearm::dynamics::frame_placement(model, &mut data, qa, frame)?;
    let r = pose.rot;
    let hand_pose = spacearm::optimize::HandPose {
        position: [pose.trans.x, pose.trans.y, pose.trans.z],
        orientation: Some([[r[(0, 0)], r[(0, 1)], r[(0, 2)]], [r[(1, 0)], r[(1, 1)], r[(1, 2)]], [r[(2, 0)], r[(2, 1)], r[(2, 2)]]]),
        tolerance: 1e-6,
    };
    let constraints = spacearm::optimize::Constraints { hand_pose: Some(hand_pose), min_singular_value: min_sigma };
    let r = release::optimize(model, frame, &MASSES, &[qa, qb], &ms, &constraints, Some(&progress));
    bar.finish_and_clear();
    r
}

// ---------------------------------------------------------------------------------------------
// Output.

fn winner(s: &Release, k: usize) -> &str {
    let (a, b) = (&s.postures[0].torques.sum_abs_tau[k], &s.postures[1].torques.sum_abs_tau[k]);
    if a < b {
        "A"
    } else if b < a {
        "B"
    } else {
        "tie"
    }
}

fn tables(s: &Release, polys: &[Result<Fig12Polytope, String>], opt: Option<&Optimized>, urdf: Option<&Path>, figures: &[PathBuf]) -> String {
    let mut o = String::new();
    let src = urdf.map_or("the built-in spacearm::models::sat7".to_string(), |p| p.display().to_string());
    w!(o, "Releasing a payload from a free-flying robot (docs/theory.md §4.6): {src}");
    w!(o, "robot {:.1} kg, hand frame '{}', V̇_h = {:?} m/s² (world), payload a {PAYLOAD_EDGE} m uniform cube held at one face", s.total_mass, s.frame, ACCEL);
    for p in &s.postures {
        w!(
            o,
            "  posture {}: q = [{}] rad, hand at ({:.3}, {:.3}, {:.3}) m, σ_min(J*) = {:.3}",
            p.name,
            fmt_list(&p.q, 3),
            p.hand[0],
            p.hand[1],
            p.hand[2],
            p.min_singular_value
        );
    }
    w!(o);
    w!(o, "Fig. 12 — free-flying IME with a {FIG12_MASS} kg payload (6 task axes, paper variant, τ^lim from the model)");
    w!(o, "  posture   along +x [N]   x–z section semi-axes [N]   index w     6-D semi-axes [N | N·m]");
    for p in &s.postures {
        let e = &p.ime;
        w!(
            o,
            "  {:7} {:12.3}     {:9.3} {:9.3}          {:9.3e}   [{}]",
            p.name,
            e.along_x,
            e.xz_semi_axes[0],
            e.xz_semi_axes[1],
            e.index,
            fmt_list(&e.semi_axes, 2)
        );
    }
    w!(o, "  exact polytope of the same request (box section |Q* F| ≤ τ^lim, docs/theory.md §7), push direction V̇_h:");
    w!(o, "  posture   vertices   6-D volume [N³(N·m)³]   along push [N]   IME / polytope along push   x–z section: vertices, area [N²]");
    for (p, r) in s.postures.iter().zip(polys) {
        match r {
            Ok(x) => w!(
                o,
                "  {:7} {:10}   {:19.4e}   {:14.3}   {:25.4}   {:9}, {:.4e}",
                p.name,
                x.vertices,
                x.volume,
                x.length_along_push,
                x.ratio(),
                x.xz.len(),
                x.xz_area
            ),
            Err(e) => w!(o, "  {:7} no polytope: {e}", p.name),
        }
    }
    w!(o, "  (the ratio compares the two lengths on one ray, from the IME's centre (the origin here: at rest in orbit, b = 0);");
    w!(o, "   the IME lies inside the polytope, so it is ≤ 1: how conservative the ellipsoid is along the push)");
    w!(o);
    w!(o, "Fig. 13 — torque-to-force efficiency, τ = Q* W V̇_h (Eq. 35)");
    w!(o, "  mass [kg]   ‖f_h‖ [N]   Σ|τ| A [N·m]   Σ|τ| B [N·m]   eff. A [N/N·m]   eff. B [N/N·m]   better   max|τ|/τ^lim A, B");
    for (k, m) in s.masses.iter().enumerate() {
        let (a, b) = (&s.postures[0].torques, &s.postures[1].torques);
        let flag = |r: f64| if r > 1.0 { format!("{r:.2}!") } else { format!("{r:.2}") };
        w!(
            o,
            "  {:9.0} {:11.3} {:14.3} {:14.3} {:16.4} {:16.4}   {:6}   {}, {}",
            m,
            a.force[k],
            a.sum_abs_tau[k],
            b.sum_abs_tau[k],
            a.efficiency[k],
            b.efficiency[k],
            winner(s, k),
            flag(a.max_torque_ratio[k]),
            flag(b.max_torque_ratio[k])
        );
    }
    w!(o, "  (! = a joint would exceed its effort limit: the push is not achievable at 0.1 m/s² in that posture)");
    w!(o);
    if let Some(p) = opt {
        w!(o, "Optimized posture (docs/theory.md §5): least Σ|τ| for the same push within the effort limits, the hand held at A's (= B's) pose,");
        w!(o, "  σ_min(J*) ≥ {} (--min-sigma);", p.min_singular_value_bound.map_or("none".to_string(), |b| b.to_string()));
        w!(o, "  starts A, B, the previous mass's optimum and seeded random postures");
        w!(o, "  mass [kg]   Σ|τ| opt [N·m]   vs A     vs B     eff. opt   max|τ|/τ^lim   σ_min(J*)   status          q [rad]");
        for (k, m) in s.masses.iter().enumerate() {
            let (a, b, t) = (&s.postures[0].torques, &s.postures[1].torques, &p.torques);
            w!(
                o,
                "  {:9.0} {:16.3} {:7.1}% {:7.1}% {:10.4} {:14.2} {:11.3}   {:14}  [{}]",
                m,
                t.sum_abs_tau[k],
                100.0 * (t.sum_abs_tau[k] / a.sum_abs_tau[k] - 1.0),
                100.0 * (t.sum_abs_tau[k] / b.sum_abs_tau[k] - 1.0),
                t.efficiency[k],
                t.max_torque_ratio[k],
                p.min_singular_value[k],
                p.status[k],
                fmt_list(&p.q[k], 3)
            );
        }
        w!(o, "  (A and B use τ = Q* F_h, the paper's torque; the optimizer also chooses the null-space part of φ̈. Where A or B");
        w!(o, "   exceed a limit (!), the optimizer's posture is the cheapest admissible one, so it can cost more than theirs.)");
        w!(o, "  optimizer wall time: {:.3} s in all", p.wall_time_s.iter().sum::<f64>());
        w!(o);
    }
    for f in figures {
        w!(o, "wrote {}", f.display());
    }
    o
}

fn fmt_list(v: &[f64], digits: usize) -> String {
    v.iter().map(|x| format!("{x:.digits$}")).collect::<Vec<_>>().join(", ")
}

fn to_json(s: &Release, polys: &[Result<Fig12Polytope, String>], opt: Option<&Optimized>, urdf: Option<&Path>, figures: &[PathBuf]) -> Value {
    let mut postures = serde_json::Map::new();
    let mut fig12 = serde_json::Map::new();
    let mut fig13 = serde_json::Map::new();
    fig13.insert("masses".into(), json!(s.masses));
    fig13.insert("payloads".into(), json!(s.payloads));
    for (p, r) in s.postures.iter().zip(polys) {
        postures.insert(p.name.clone(), json!({ "q": p.q, "hand": p.hand, "chain": p.chain }));
        let mut ime = json!(p.ime);
        if let Value::Object(m) = &mut ime {
            match r {
                Ok(x) => m.insert(
                    "polytope".into(),
                    json!({
                        "set": "box section |Q* F| <= tau_lim (paper variant, docs/theory.md §7)",
                        "vertices": x.vertices,
                        "volume": x.volume,
                        "push_direction": ACCEL,
                        "length_along_push": x.length_along_push,
                        "length_along_push_from_ime_center": x.length_from_ime_center,
                        "ime_length_along_push": x.ime_length,
                        "ime_to_polytope_length_ratio": x.ratio(),
                        "xz_section": { "vertices": x.xz.len(), "area": x.xz_area, "boundary": x.xz.iter().map(|v| [v.0, v.1]).collect::<Vec<_>>() },
                    }),
                ),
                Err(e) => m.insert("polytope_error".into(), json!(e)),
            };
        }
        fig12.insert(p.name.clone(), ime);
        fig13.insert(p.name.clone(), json!(p.torques));
    }
    fig13.insert("winner".into(), json!((0..s.masses.len()).map(|k| winner(s, k)).collect::<Vec<_>>()));
    if let Some(p) = opt {
        // `postures.optimized.q` is the posture for the Fig. 12 mass; every mass's is in `q_per_mass`.
        let k12 = s.masses.iter().position(|m| *m == FIG12_MASS).unwrap_or(0);
        postures.insert("optimized".into(), json!({ "q": p.q.get(k12), "q_per_mass": p.q, "masses": s.masses, "objective": "sum_abs_tau" }));
        let mut t = serde_json::to_value(&p.torques).unwrap_or(Value::Null);
        if let Value::Object(m) = &mut t {
            m.insert("q".into(), json!(p.q));
            m.insert("status".into(), json!(p.status));
            m.insert("start_sum_abs_tau".into(), json!(p.start_sum_abs_tau));
            m.insert("wall_time_s".into(), json!(p.wall_time_s));
        }
        fig13.insert("optimized".into(), t);
    }
    json!({
        "model_urdf": urdf.map(|p| p.display().to_string()),
        "frame": s.frame,
        "total_mass": s.total_mass,
        "setup": {
            "accel": ACCEL,
            "fig12_payload_mass": FIG12_MASS,
            "payload_edge_m": PAYLOAD_EDGE,
            "task": ["vx", "vy", "vz", "wx", "wy", "wz"],
            "variant": "paper",
            "torque_limits": "model effort limits",
        },
        "postures": postures,
        "fig12": fig12,
        "fig13": fig13,
        "figures": figures.iter().map(|f| f.display().to_string()).collect::<Vec<_>>(),
    })
}

// ---------------------------------------------------------------------------------------------
// Figures.

const COLORS: [svg::RGBColor; 2] = [svg::BLUE_, svg::ORANGE_];

fn write_figures(out: &Path, s: &Release, polys: &[Result<Fig12Polytope, String>], opt: Option<&Optimized>) -> Result<Vec<PathBuf>, svg::Error> {
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let fig12 = out.join("fig12.svg");
    svg::write(
        &fig12,
        (1300, 600),
        &format!("Fig. 11–12 — postures A and B, and the x–z force section of the IME ({FIG12_MASS} kg payload)"),
        &fig12_panels(s, polys),
    )?;
    let fig13 = out.join("fig13.svg");
    svg::write(&fig13, (1300, 560), "Fig. 13 — torque-to-force efficiency ‖f_h‖ / Σ|τᵢ| when pushing the payload at 0.1 m/s²", &fig13_panels(s, opt))?;
    Ok(vec![fig12, fig13])
}

fn fig12_panels(s: &Release, polys: &[Result<Fig12Polytope, String>]) -> Vec<Panel> {
    let mut arm = Panel::new("postures (x–z plane)", "x [m]", "z [m]");
    arm.equal_aspect = true;
    arm.legend = Some(LegendPos::LowerRight);
    // The base cube's x–z outline (sat7: 2 m cube at the origin), from the first chain point.
    let b = s.postures.first().map_or([0.0; 3], |p| p.chain[0]);
    arm.shapes.push(
        Shape::line(
            vec![(b[0] - 1.0, b[2] - 1.0), (b[0] + 1.0, b[2] - 1.0), (b[0] + 1.0, b[2] + 1.0), (b[0] - 1.0, b[2] + 1.0), (b[0] - 1.0, b[2] - 1.0)],
            svg::GREY_,
        )
        .label("base (2 m cube)"),
    );
    let mut ime = Panel::new("IME section: forces f_x, f_z on the payload (zero moment) [N]", "f_x [N]", "f_z [N]");
    ime.equal_aspect = true;
    ime.zero_lines = true;
    ime.legend = Some(LegendPos::UpperRight);
    for ((p, &c), r) in s.postures.iter().zip(&COLORS).zip(polys) {
        arm.shapes.push(Shape::line(p.chain.iter().skip(1).map(|x| (x[0], x[2])).collect(), c).width(3).dots(3).label(format!("posture {}", p.name)));
        arm.notes.push(Note::new((p.hand[0], p.hand[2]), "hand", c).marker(4).offset(8, -8));
        ime.shapes.push(
            Shape::line(svg::ellipse_boundary([0.0, 0.0], p.ime.xz_semi_axes, p.ime.xz_axes, 1.0, 240), c)
                .width(3)
                .label(format!("{}: {:.1} N along x", p.name, p.ime.along_x)),
        );
        // The exact polytope's section in the same plane (zero moment, f_y = 0), dashed.
        if let Ok(x) = r
            && !x.xz.is_empty()
        {
            ime.shapes.push(Shape::line(svg::polygon_outline(&x.xz), c).width(2).dashed().label(format!(
                "{}: exact polytope (dashed), {:.1} N along x; IME/polytope {:.3}",
                p.name,
                x.length_along_push,
                x.ratio()
            )));
        }
        ime.notes.push(Note::new((p.ime.along_x, 0.0), format!("{:.1}", p.ime.along_x), c).marker(4).offset(6, if p.name == "A" { -14 } else { 14 }));
    }
    vec![arm, ime]
}

fn fig13_panels(s: &Release, opt: Option<&Optimized>) -> Vec<Panel> {
    let mut eff = Panel::new("efficiency ‖f_h‖ / Σ|τᵢ| [N per N·m]", "payload mass [kg]", "efficiency");
    eff.legend = Some(LegendPos::LowerRight);
    let mut sum = Panel::new("Σ|τᵢ| [N·m]", "payload mass [kg]", "Σ|τᵢ| [N·m]");
    sum.legend = Some(LegendPos::UpperLeft);
    for panel in [&mut eff, &mut sum] {
        panel.log_x = true;
    }
    // One curve per posture over the masses `keep` selects; those at which a joint would exceed
    // its torque limit (max|τ|/τ^lim > 1, the `!` of the table) get hollow markers: not admissible.
    let curve = |y: &[f64], ratio: &[f64], keep: &dyn Fn(usize) -> bool, color: svg::RGBColor, label: String| {
        let ks: Vec<usize> = (0..s.masses.len()).filter(|&k| keep(k)).collect();
        let over = ks.iter().enumerate().filter(|(_, k)| ratio[**k] > 1.0).map(|(i, _)| i);
        Shape::line(ks.iter().map(|&k| (s.masses[k], y[k])).collect(), color).width(3).dots(3).hollow(over).label(label)
    };
    let mut any_over = false;
    for (p, &c) in s.postures.iter().zip(&COLORS) {
        let t = &p.torques;
        any_over |= t.max_torque_ratio.iter().any(|r| *r > 1.0);
        eff.shapes.push(curve(&t.efficiency, &t.max_torque_ratio, &|_| true, c, format!("posture {}", p.name)));
        sum.shapes.push(curve(&t.sum_abs_tau, &t.max_torque_ratio, &|_| true, c, format!("posture {}", p.name)));
    }
    if let Some(p) = opt {
        // Where the optimizer found no admissible posture there is nothing to draw.
        let t = &p.torques;
        let found = |k: usize| p.status[k] != "Infeasible";
        let none: Vec<String> = (0..s.masses.len()).filter(|&k| !found(k)).map(|k| format!("{}", s.masses[k])).collect();
        any_over |= (0..s.masses.len()).any(|k| found(k) && t.max_torque_ratio[k] > 1.0);
        if none.len() == s.masses.len() {
            for panel in [&mut eff, &mut sum] {
                panel.shapes.push(Shape::legend_only("optimized: no admissible posture found", svg::GREEN_, Key::Line));
            }
        } else {
            let label = if none.is_empty() { "optimized".to_string() } else { format!("optimized (none admissible at {} kg)", none.join(", ")) };
            eff.shapes.push(curve(&t.efficiency, &t.max_torque_ratio, &found, svg::GREEN_, label.clone()));
            sum.shapes.push(curve(&t.sum_abs_tau, &t.max_torque_ratio, &found, svg::GREEN_, label));
        }
    }
    if any_over {
        for panel in [&mut eff, &mut sum] {
            panel.shapes.push(Shape::legend_only("exceeds a torque limit", svg::GREY_, Key::Ring));
        }
    }
    vec![eff, sum]
}
