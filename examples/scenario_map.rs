//! Evaluates a scenario file (docs/scenarios.md) on one thread and prints the per-point cost
//! and a status count: the serial reference of a capability map, and its timing.
//!
//! ```text
//! cargo run --release --example scenario_map -- [FILE] [--points N] [--digest] [--column NAME]
//! ```

#[path = "common/cli.rs"]
mod cli;

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use cli::w;
use spacearm::scenario::{Column, STATUS_LEGEND, Scenario};
use spacearm_testutil::Fingerprint;

/// Evaluates a scenario file point by point on one thread and reports ms/point.
#[derive(Debug, Parser)]
#[command(name = cli::PROG)]
struct Args {
    /// The scenario file
    #[arg(default_value = "examples/scenarios/sat7_release_map.toml")]
    file: PathBuf,
    /// Evaluate only the first N points (default: all)
    #[arg(long, value_name = "N", value_parser = cli::count)]
    points: Option<usize>,
    /// Also print a digest of every output value of every point (the bits, FNV-1a): two runs,
    /// or two builds, that give the same digest give the same map
    #[arg(long)]
    digest: bool,
    /// Also print one output column, point by point (e.g. `sum_abs_tau`, `status`): to see
    /// where two builds' maps differ
    #[arg(long, value_name = "NAME")]
    column: Option<String>,
}

fn main() -> ExitCode {
    let args: Args = cli::parse();
    match run(&args) {
        Ok(text) => cli::emit(&text),
        Err(e) => cli::fail(e, 1),
    }
}

fn run(args: &Args) -> Result<String, Box<dyn std::error::Error>> {
    let sc = Scenario::from_file(&args.file)?;
    let n = args.points.unwrap_or(sc.n_points()).min(sc.n_points());
    let t0 = Instant::now();
    let chunk = sc.evaluate(0..n)?;
    let dt = t0.elapsed().as_secs_f64();
    let mut out = String::new();
    w!(out, "{}: {} of {} points, dims {:?}", args.file.display(), n, sc.n_points(), sc.dims());
    w!(out, "{:.1} ms/point ({:.2} s in all, one thread)", 1e3 * dt / n.max(1) as f64, dt);
    if let Some(Column::I8(status)) = chunk.column("status") {
        for (code, name) in STATUS_LEGEND {
            w!(out, "  {code} {name:<15} {}", status.iter().filter(|&&s| s == code).count());
        }
    }
    if let Some(Column::Bool(ok)) = chunk.column("within_limits") {
        w!(out, "  within the torque limits: {}", ok.iter().filter(|&&b| b).count());
    }
    if let Some(name) = &args.column {
        let text: Vec<String> = match chunk.column(name) {
            Some(Column::F64(v)) => v.iter().map(|x| format!("{x:.6}")).collect(),
            Some(Column::I8(v)) => v.iter().map(|x| x.to_string()).collect(),
            Some(Column::Bool(v)) => v.iter().map(|x| x.to_string()).collect(),
            None => return Err(format!("no output column {name:?} in this scenario").into()),
        };
        w!(out, "{name}: {}", text.join(" "));
    }
    if args.digest {
        let (mut h, mut count) = (Fingerprint::new(), 0usize);
        for column in &chunk.columns {
            count += match column {
                Column::F64(v) => {
                    h.fs(v);
                    v.len()
                }
                Column::I8(v) => {
                    v.iter().for_each(|&x| h.u64(x as u64));
                    v.len()
                }
                Column::Bool(v) => {
                    v.iter().for_each(|&x| h.u64(x as u64));
                    v.len()
                }
            };
        }
        w!(out, "digest {:016x} of {count} values", h.0);
    }
    Ok(out)
}
