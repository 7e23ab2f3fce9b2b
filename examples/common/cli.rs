//! Command-line and output pieces shared by the examples: clap 4 (derive API) argument types
//! (`--out DIR`, `--json`, comma-separated angle lists, counts, numbers ≥ 0), one parse
//! entry point, and the text-output helpers (`w!`, [`emit`], [`fail`]).
//!
//! Include it from an example with `#[path = "common/cli.rs"] mod cli;`. Parsing follows
//! clap's conventions: `-h`/`--help` prints the options with their defaults and exits 0; an
//! unknown option or a value a parser rejects is reported on stderr with exit status 2.
#![allow(dead_code)]

use std::fmt::Display;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;

/// The program's name in messages: the example being built (`release_7dof`, …).
pub const PROG: &str = env!("CARGO_BIN_NAME");

/// `--out DIR`: where the example writes its SVG figures (default `target/figures/<example>`).
#[derive(Debug, Clone, clap::Args)]
pub struct Figures {
    /// Directory for the SVG figures (created if missing)
    #[arg(long, value_name = "DIR", default_value = concat!("target/figures/", env!("CARGO_BIN_NAME")))]
    pub out: PathBuf,
}

/// `--json`: one JSON object on stdout instead of the text tables.
#[derive(Debug, Clone, clap::Args)]
pub struct Json {
    /// Print one JSON object on stdout instead of the tables
    #[arg(long)]
    pub json: bool,
}

/// Joint angles in rad, given as one comma-separated list (`0,-2.3,0,2.3,0,0,0`).
#[derive(Debug, Clone, PartialEq)]
pub struct Angles(pub Vec<f64>);

/// Value parser of [`Angles`]: every comma-separated entry a finite number (spaces allowed).
/// The length and the joint ranges are checked against the model once it is loaded.
pub fn angles(s: &str) -> Result<Angles, String> {
    s.split(',')
        .map(|t| match t.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(format!("{t:?} is not a finite number (expected comma-separated angles in rad)")),
        })
        .collect::<Result<Vec<_>, _>>()
        .map(Angles)
}

/// Value parser of a finite number ≥ 0.
pub fn non_negative(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(format!("{s:?} is not a number ≥ 0")),
    }
}

/// Value parser of a count (a whole number ≥ 0), e.g. `--starts N`.
pub fn count(s: &str) -> Result<usize, String> {
    s.trim().parse::<usize>().map_err(|_| format!("{s:?} is not a count (a whole number ≥ 0)"))
}

/// Parses the command line into `T`: prints the help and exits 0 for `-h`/`--help`, reports a
/// bad command line on stderr and exits 2. A repeated option takes its last value.
pub fn parse<T: Parser>() -> T {
    let mut cmd = T::command().args_override_self(true);
    let matches = cmd.get_matches_mut();
    T::from_arg_matches(&matches).unwrap_or_else(|e| e.format(&mut cmd).exit())
}

/// `writeln!` into a `String` (which cannot fail).
macro_rules! w {
    ($o:expr) => {
        $o.push('\n')
    };
    ($o:expr, $($arg:tt)*) => {{
        use std::fmt::Write as _;
        let _ = writeln!($o, $($arg)*);
    }};
}
#[allow(unused_imports)]
pub(crate) use w;

/// Writes `text` to stdout; a closed pipe (`| head`) is not an error.
pub fn emit(text: &str) -> ExitCode {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => fail(format!("cannot write to stdout: {e}"), 1),
    }
}

/// Reports `msg` on stderr as `<example>: msg` and returns exit status `code`.
pub fn fail(msg: impl Display, code: u8) -> ExitCode {
    eprintln!("{PROG}: {msg}");
    ExitCode::from(code)
}
