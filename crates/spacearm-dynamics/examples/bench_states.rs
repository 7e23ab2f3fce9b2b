//! Writes the bench states of `spacearm_testutil::States::bench` on `examples/models/sat7.urdf`
//! to a text file, with spacearm's results on each state, for the Pinocchio bench
//! (`benches/pinocchio/bench.cpp`, run by `benches/pinocchio/compare.sh`):
//!
//! ```sh
//! cargo run -q -p spacearm-dynamics --example bench_states -- --base fixed|floating OUT.txt
//! ```
//!
//! An example of `spacearm-dynamics` and not a binary of `spacearm-testutil`: the test helpers
//! deliberately do not depend on the dynamics code, and the file carries spacearm's results so
//! that the C++ side can check it computes the same thing before it times anything.
//!
//! The model gets dynibo's gravity `−9.80665 ẑ` for both bases, as `benches/peers.rs` gives it
//! (spacearm's defaults are `−9.81 ẑ` fixed and zero floating; the work per call is the same).
//!
//! Format (version 1), whitespace-separated, numbers in Rust's shortest round-trip `{:e}` form
//! (exact when read back with `strtod`):
//!
//! ```text
//! # comment lines
//! spacearm-bench-states 1
//! base fixed|floating
//! nq 7            # joints (spacearm's q; the floating base pose is the identity, not in q)
//! nv 7            # velocities (floating: 6 + nq, the base twist [v; ω] in the base frame first)
//! gravity gx gy gz
//! count 1024
//! state 0
//! q ...           # nq
//! v ...           # nv
//! a ...           # nv (floating: the base acceleration v̇ of the twist, base frame, linear first)
//! tau ...         # nv: the forward-dynamics torque (zero base wrench)
//! rnea ...        # nv: spacearm's rnea(q, v, a)
//! mdiag ...       # nv: the diagonal of spacearm's crba(q)
//! mupper ...      # nv(nv+1)/2: the upper triangle of M, row by row
//! aba ...         # nv: spacearm's aba(q, v, tau)
//! gravity_tau ... # nv: spacearm's gravity_torques(q)
//! coriolis ...    # nv: spacearm's coriolis_torques(q, v) (C(q, v)v, zero gravity)
//! jacobian ...    # 6·nv: frame_jacobian(q, hand), row by row ([ṗ; ω], world axes at the hand)
//! state 1
//! ...
//! ```

use std::fmt::Write as _;
use std::process::ExitCode;

use nalgebra::Vector3;
use spacearm_dynamics::{ModelData, aba, coriolis_torques, crba, frame_jacobian, gravity_torques, rnea};
use spacearm_model::{Base, Model};
use spacearm_testutil::{SAT7_URDF, States};

/// dynibo's gravity, as in `benches/peers.rs`.
const G: f64 = 9.80665;

fn line(out: &mut String, key: &str, xs: impl IntoIterator<Item = f64>) {
    out.push_str(key);
    for x in xs {
        write!(out, " {x:e}").unwrap();
    }
    out.push('\n');
}

fn run(base: Base, path: &str) -> Result<(), String> {
    let mut model = Model::from_urdf_file(SAT7_URDF, base).map_err(|e| format!("{SAT7_URDF}: {e}"))?;
    model.set_gravity(Vector3::new(0.0, 0.0, -G)).map_err(|e| e.to_string())?;
    let hand = model.frame_id("hand").map_err(|e| e.to_string())?;
    let mut data = model.data();
    let s = States::bench(&model);
    let nq = model.nq();
    let nv = nq + model.base_dofs();
    let g = model.gravity();
    let mut out = String::with_capacity(s.len() * nv * nv * 16);
    out.push_str("# spacearm_testutil::States::bench on examples/models/sat7.urdf, with spacearm's results\n");
    out.push_str("# (crates/spacearm-dynamics/examples/bench_states.rs documents the format)\n");
    out.push_str("spacearm-bench-states 1\n");
    writeln!(out, "base {}", if base == Base::Floating { "floating" } else { "fixed" }).unwrap();
    writeln!(out, "nq {nq}\nnv {nv}").unwrap();
    line(&mut out, "gravity", [g.x, g.y, g.z]);
    writeln!(out, "count {}", s.len()).unwrap();
    let e = |e: spacearm_dynamics::DynamicsError| e.to_string();
    for i in 0..s.len() {
        let (q, v, a, tau) = (s.q(i), s.v(i), s.a(i), s.tau(i));
        writeln!(out, "state {i}").unwrap();
        line(&mut out, "q", q.iter().copied());
        line(&mut out, "v", v.iter().copied());
        line(&mut out, "a", a.iter().copied());
        line(&mut out, "tau", tau.iter().copied());
        line(&mut out, "rnea", rnea(&model, &mut data, q, v, a).map_err(e)?.iter().copied());
        let m = crba(&model, &mut data, q).map_err(e)?.clone();
        line(&mut out, "mdiag", (0..nv).map(|k| m[(k, k)]));
        line(&mut out, "mupper", (0..nv).flat_map(|r| (r..nv).map(move |c| (r, c))).map(|(r, c)| m[(r, c)]));
        line(&mut out, "aba", aba(&model, &mut data, q, v, tau).map_err(e)?.iter().copied());
        line(&mut out, "gravity_tau", gravity_torques(&model, &mut data, q).map_err(e)?.iter().copied());
        line(&mut out, "coriolis", coriolis_torques(&model, &mut data, q, v).map_err(e)?.iter().copied());
        let j = frame_jacobian(&model, &mut data, q, hand).map_err(e)?;
        line(&mut out, "jacobian", (0..6).flat_map(|r| (0..nv).map(move |c| (r, c))).map(|(r, c)| j[(r, c)]));
    }
    if let Some(dir) = std::path::Path::new(path).parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    std::fs::write(path, out).map_err(|e| format!("{path}: {e}"))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: bench_states --base fixed|floating OUT.txt";
    let (base, path) = match args.as_slice() {
        [flag, b, p] if flag == "--base" => (b.as_str(), p.as_str()),
        _ => {
            eprintln!("{usage}");
            return ExitCode::from(2);
        }
    };
    let base = match base {
        "fixed" => Base::Fixed,
        "floating" => Base::Floating,
        other => {
            eprintln!("bench_states: --base must be fixed or floating, not '{other}'\n{usage}");
            return ExitCode::from(2);
        }
    };
    match run(base, path) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bench_states: {e}");
            ExitCode::FAILURE
        }
    }
}
