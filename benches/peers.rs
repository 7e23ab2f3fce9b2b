//! spacearm against the Rust crate [dynibo](https://crates.io/crates/dynibo) (0.5.3, a
//! dev-dependency) in the same run, on the shipped `examples/models/sat7.urdf`, fixed and
//! floating base:
//!
//! ```sh
//! cargo bench --bench peers          # the timed comparison: prints the markdown table
//! taskset -c 1 cargo bench --bench peers   # the same pinned to one core (Linux), as issue 14 measured
//! cargo test --bench peers           # test mode (also `cargo test --benches`): the cross-check only
//! ```
//!
//! Rows: RNEA, CRBA (mass matrix), ABA (forward dynamics), the hand's frame Jacobian and the
//! gravity torques `G(q)`, fixed and floating base, and the velocity-product torques `C(q, q̇)q̇`
//! fixed base only: the algorithms both libraries offer with the same meaning. (dynibo's
//! `jacobian_derivative` is the whole `J̇`, spacearm's `frame_jdot_qdot` only `J̇q̇`; neither has
//! the other's free-flying terms `J*`, `H*` or the ellipsoids, so those are not rows.)
//!
//! **Why no criterion.** The comparison has to be interleaved: criterion runs one bench to the
//! end before the next, so on a shared machine a load change between two benches shows up as a
//! speed difference between the libraries. Here every measurement is a *batch* (passes over the
//! whole state set, about 5 ms), and for every row each of [`ROUNDS`] rounds times
//! [`BATCHES`] batches of spacearm and of dynibo alternately (the order flips from batch to
//! batch). The number shown is the median over the `ROUNDS × BATCHES` batches of the mean ns per
//! call, so both columns sample the same stretch of time. The harness is `harness = false`
//! without criterion (std's `Instant` only); `cargo bench` passes `--bench` and gets the timing,
//! any other invocation (the test mode of `cargo test --benches`) runs the cross-check and one
//! call of each row, in well under a second.
//!
//! **States.** Both libraries get the same [`States::bench`] set (1024 seeded random states of
//! `spacearm_testutil::states`: joints uniform within their ±3 rad limits, joint rates within
//! the 1 rad/s velocity limits, joint accelerations in ±1 rad/s², ABA torques within the 100 N·m
//! effort limits, base twist and base acceleration components in ±0.1), one state per call,
//! cycling; the inputs are converted to each library's convention before timing.
//!
//! **Conventions, and the cross-check.** Before timing, every row is computed by both libraries
//! on every state (the first [`CHECKED`] in test mode) and compared entry by entry (relative to
//! the largest entry, tolerance [`TOL`]); a disagreement panics, so no table is printed for calls
//! that do not compute the same thing. Conversions:
//! - gravity: dynibo's is fixed at `−9.80665 ẑ` for both bases; spacearm's models are given the
//!   same ([`Model::set_gravity`]; spacearm's defaults are `−9.81 ẑ` fixed and zero floating). The
//!   work per call is the same either way (gravity is the base's fictitious acceleration).
//! - floating base: the base pose is the identity, so the base frame is the world frame.
//!   spacearm's generalized velocity starts with the base twist `[v; ω]` in the base frame (linear
//!   first, Pinocchio's free-flyer layout), dynibo's `[ω; ṗ]` world, angular first: the same
//!   numbers, swapped. spacearm's base acceleration is the derivative of that twist (`v̇`), dynibo's
//!   the classical `[ω̇; p̈]` with `p̈ = v̇ + ω × v`: converted for dynibo's RNEA input, and back
//!   when comparing ABA outputs. Base wrenches `[f; n]` against `[n; f]`, mass-matrix rows and
//!   columns, and the Jacobian's rows (`[ṗ; ω]` against `[ω; ṗ]`) and base columns are permuted.
//!
//! **Pinocchio column.** Pinocchio is not built here: `benches/pinocchio/compare.sh` writes these
//! same states with spacearm's results (`cargo run -p spacearm-dynamics --example bench_states`),
//! runs this bench, then the C++ bench (`benches/pinocchio/bench.cpp`), which cross-checks every
//! row on every state against spacearm's results and times the states one per call in the same
//! order, and prints the three columns with the best peer's ratio (see its README).

use std::hint::black_box;
use std::time::Instant;

use dynibo::{BaseState, FloatingRobot, Frame, LinkId, Robot, Twist};
use nalgebra::{DMatrix, Vector3};
use spacearm::dynamics::{aba, coriolis_torques, crba, frame_jacobian, gravity_torques, rnea};
use spacearm::prelude::*;
use spacearm_testutil::States;

const URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/models/sat7.urdf");
/// dynibo's gravity (its `GRAVITY` constant), given to the spacearm models too.
const G: f64 = 9.80665;
/// Rounds of the comparison.
const ROUNDS: usize = 5;
/// Batches of each library per row and round.
const BATCHES: usize = 5;
/// Target duration of one batch, seconds.
const BATCH_S: f64 = 5e-3;
/// States cross-checked in test mode (`cargo bench` checks every state before timing).
const CHECKED: usize = 16;
/// Relative tolerance of the cross-check (relative to the largest entry of the reference).
const TOL: f64 = 1e-9;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Row {
    Rnea,
    Crba,
    Aba,
    Jacobian,
    /// `G(q)`.
    Gravity,
    /// `C(q, q̇)q̇`, fixed base only: with a floating base "zero acceleration" means `v̇ = 0` for
    /// spacearm and `p̈ = 0` for dynibo, two different terms.
    Coriolis,
}
const ROWS: [(bool, Row, &str); 11] = [
    (false, Row::Rnea, "fixed RNEA"),
    (false, Row::Crba, "fixed CRBA"),
    (false, Row::Aba, "fixed ABA"),
    (false, Row::Jacobian, "fixed Jacobian"),
    (false, Row::Gravity, "fixed gravity G(q)"),
    (false, Row::Coriolis, "fixed C(q,q̇)q̇"),
    (true, Row::Rnea, "floating RNEA"),
    (true, Row::Crba, "floating CRBA"),
    (true, Row::Aba, "floating ABA"),
    (true, Row::Jacobian, "floating Jacobian"),
    (true, Row::Gravity, "floating gravity G(q)"),
];

/// Both libraries, both bases, the states and the outputs.
struct Ctx {
    fixed: Model,
    fixed_data: spacearm::dynamics::Data,
    fixed_hand: FrameId,
    float: Model,
    float_data: spacearm::dynamics::Data,
    float_hand: FrameId,
    d_fixed: Robot,
    d_fixed_hand: LinkId,
    d_float: FloatingRobot,
    d_float_hand: LinkId,
    sf: States,
    sb: States,
    /// dynibo's base state of each floating state (identity pose, classical world motion).
    bases: Vec<BaseState>,
    out: Vec<f64>,
}

/// ω × v of spacearm's base twist `[v; ω]`.
fn omega_cross_v(v: &[f64]) -> [f64; 3] {
    let w = Vector3::new(v[3], v[4], v[5]);
    let c = w.cross(&Vector3::new(v[0], v[1], v[2]));
    [c.x, c.y, c.z]
}

impl Ctx {
    fn new() -> Self {
        let gravity = Vector3::new(0.0, 0.0, -G);
        let mut fixed = Model::from_urdf_file(URDF, Base::Fixed).unwrap();
        fixed.set_gravity(gravity).unwrap();
        let mut float = Model::from_urdf_file(URDF, Base::Floating).unwrap();
        float.set_gravity(gravity).unwrap();
        let d_fixed = Robot::from_urdf(URDF).unwrap();
        let d_float = FloatingRobot::from_urdf(URDF).unwrap();
        // The same joints in the same order.
        let names: Vec<String> = fixed.joint_names().iter().map(|s| s.to_string()).collect();
        let d_names: Vec<String> = (0..d_fixed.joint_count()).map(|i| d_fixed.joint_name(i).unwrap().to_owned()).collect();
        assert_eq!(names, d_names, "spacearm and dynibo order the joints differently");
        assert_eq!(d_float.generalized_count(), float.nv());
        let sf = States::bench(&fixed);
        let sb = States::bench(&float);
        let bases = (0..sb.len())
            .map(|i| {
                let (v, a) = (sb.v(i), sb.a(i));
                let wxv = omega_cross_v(v);
                let (mut vel, mut acc) = (Twist::zeros(), Twist::zeros());
                for k in 0..3 {
                    vel.angular[k] = v[3 + k];
                    vel.linear[k] = v[k];
                    acc.angular[k] = a[3 + k];
                    acc.linear[k] = a[k] + wxv[k];
                }
                BaseState::new(Frame::identity(), vel, acc).unwrap()
            })
            .collect();
        Ctx {
            fixed_data: fixed.data(),
            fixed_hand: fixed.frame_id("hand").unwrap(),
            float_data: float.data(),
            float_hand: float.frame_id("hand").unwrap(),
            fixed,
            float,
            d_fixed_hand: d_fixed.link_id("hand").unwrap(),
            d_float_hand: d_float.link_id("hand").unwrap(),
            d_fixed,
            d_float,
            sf,
            sb,
            bases,
            out: vec![0.0; 13 * 13],
        }
    }

    fn states(&self, floating: bool) -> &States {
        if floating { &self.sb } else { &self.sf }
    }

    /// spacearm's result of `row` on state `i`, flattened column-major, in spacearm's layout.
    fn spacearm(&mut self, floating: bool, row: Row, i: usize) -> Vec<f64> {
        let (m, d, h, s) = if floating {
            (&self.float, &mut self.float_data, self.float_hand, &self.sb)
        } else {
            (&self.fixed, &mut self.fixed_data, self.fixed_hand, &self.sf)
        };
        match row {
            Row::Rnea => rnea(m, d, s.q(i), s.v(i), s.a(i)).unwrap().as_slice().to_vec(),
            Row::Crba => crba(m, d, s.q(i)).unwrap().as_slice().to_vec(),
            Row::Aba => aba(m, d, s.q(i), s.v(i), s.tau(i)).unwrap().as_slice().to_vec(),
            Row::Jacobian => frame_jacobian(m, d, s.q(i), h).unwrap().as_slice().to_vec(),
            Row::Gravity => gravity_torques(m, d, s.q(i)).unwrap().as_slice().to_vec(),
            Row::Coriolis => coriolis_torques(m, d, s.q(i), s.v(i)).unwrap().as_slice().to_vec(),
        }
    }

    /// dynibo's result of `row` on state `i` converted to spacearm's layout (column-major).
    fn dynibo(&mut self, floating: bool, row: Row, i: usize) -> Vec<f64> {
        let nv = if floating { 13 } else { 7 };
        // p: spacearm index → dynibo index (the base's linear and angular halves swapped).
        let p = |r: usize| if floating && r < 6 { (r + 3) % 6 } else { r };
        if floating {
            let (s, base, r) = (&self.sb, &self.bases[i], &mut self.d_float);
            let (q, qd, qdd) = (s.q(i), &s.v(i)[6..], &s.a(i)[6..]);
            let out = &mut self.out;
            match row {
                Row::Rnea => r.inverse_dynamics(base, q, qd, qdd, &[], &mut out[..nv]).unwrap(),
                Row::Crba => r.mass_matrix(base, q, &mut out[..nv * nv]).unwrap(),
                Row::Aba => r.forward_dynamics(base, q, qd, s.tau(i), &[], &mut out[..nv]).unwrap(),
                Row::Jacobian => r.jacobian(base, q, self.d_float_hand, &mut out[..6 * nv]).unwrap(),
                Row::Gravity => r.gravity(base, q, &[], &mut out[..nv]).unwrap(),
                Row::Coriolis => unreachable!("no floating-base C(q, ν)ν row"),
            }
        } else {
            let (s, r) = (&self.sf, &mut self.d_fixed);
            let (q, qd, qdd) = (s.q(i), s.v(i), s.a(i));
            let out = &mut self.out;
            match row {
                Row::Rnea => r.inverse_dynamics(q, qd, qdd, &[], &mut out[..nv]).unwrap(),
                Row::Crba => r.mass_matrix(q, &mut out[..nv * nv]).unwrap(),
                Row::Aba => r.forward_dynamics(q, qd, s.tau(i), &[], &mut out[..nv]).unwrap(),
                Row::Jacobian => r.jacobian(q, self.d_fixed_hand, &mut out[..6 * nv]).unwrap(),
                Row::Gravity => r.gravity(q, &[], &mut out[..nv]).unwrap(),
                Row::Coriolis => r.velocity_product_forces(q, qd, &mut out[..nv]).unwrap(),
            }
        }
        let o = &self.out;
        match row {
            Row::Rnea | Row::Gravity | Row::Coriolis => (0..nv).map(|r| o[p(r)]).collect(),
            Row::Aba => {
                let mut x: Vec<f64> = (0..nv).map(|r| o[p(r)]).collect();
                if floating {
                    // dynibo's classical p̈ back to spacearm's v̇ = p̈ − ω × v (ω, v of the state).
                    let wxv = omega_cross_v(self.sb.v(i));
                    for k in 0..3 {
                        x[k] -= wxv[k];
                    }
                }
                x
            }
            Row::Crba => DMatrix::from_fn(nv, nv, |r, c| o[p(c) * nv + p(r)]).as_slice().to_vec(),
            Row::Jacobian => DMatrix::from_fn(6, nv, |r, c| o[p(c) * 6 + (r + 3) % 6]).as_slice().to_vec(),
        }
    }

    /// Mean ns per call of `passes` passes over the states (one call per state).
    fn batch(&mut self, floating: bool, row: Row, dynibo: bool, passes: usize) -> f64 {
        let n = self.states(floating).len();
        let t = Instant::now();
        let mut acc = 0.0;
        macro_rules! run {
            (|$i:ident| $call:expr) => {
                for _ in 0..passes {
                    for $i in 0..n {
                        let $i = black_box($i);
                        acc += $call;
                    }
                }
            };
        }
        if dynibo {
            let out = &mut self.out;
            if floating {
                let (s, r, b, h) = (&self.sb, &mut self.d_float, &self.bases, self.d_float_hand);
                match row {
                    Row::Rnea => run!(|i| {
                        r.inverse_dynamics(&b[i], s.q(i), &s.v(i)[6..], &s.a(i)[6..], &[], &mut out[..13]).unwrap();
                        out[0]
                    }),
                    Row::Crba => run!(|i| {
                        r.mass_matrix(&b[i], s.q(i), &mut out[..169]).unwrap();
                        out[0]
                    }),
                    Row::Aba => run!(|i| {
                        r.forward_dynamics(&b[i], s.q(i), &s.v(i)[6..], s.tau(i), &[], &mut out[..13]).unwrap();
                        out[0]
                    }),
                    Row::Jacobian => run!(|i| {
                        r.jacobian(&b[i], s.q(i), h, &mut out[..78]).unwrap();
                        out[0]
                    }),
                    Row::Gravity => run!(|i| {
                        r.gravity(&b[i], s.q(i), &[], &mut out[..13]).unwrap();
                        out[0]
                    }),
                    Row::Coriolis => unreachable!("no floating-base C(q, ν)ν row"),
                }
            } else {
                let (s, r, h) = (&self.sf, &mut self.d_fixed, self.d_fixed_hand);
                match row {
                    Row::Rnea => run!(|i| {
                        r.inverse_dynamics(s.q(i), s.v(i), s.a(i), &[], &mut out[..7]).unwrap();
                        out[0]
                    }),
                    Row::Crba => run!(|i| {
                        r.mass_matrix(s.q(i), &mut out[..49]).unwrap();
                        out[0]
                    }),
                    Row::Aba => run!(|i| {
                        r.forward_dynamics(s.q(i), s.v(i), s.tau(i), &[], &mut out[..7]).unwrap();
                        out[0]
                    }),
                    Row::Jacobian => run!(|i| {
                        r.jacobian(s.q(i), h, &mut out[..42]).unwrap();
                        out[0]
                    }),
                    Row::Gravity => run!(|i| {
                        r.gravity(s.q(i), &[], &mut out[..7]).unwrap();
                        out[0]
                    }),
                    Row::Coriolis => run!(|i| {
                        r.velocity_product_forces(s.q(i), s.v(i), &mut out[..7]).unwrap();
                        out[0]
                    }),
                }
            }
        } else {
            let (m, d, h, s) = if floating {
                (&self.float, &mut self.float_data, self.float_hand, &self.sb)
            } else {
                (&self.fixed, &mut self.fixed_data, self.fixed_hand, &self.sf)
            };
            match row {
                Row::Rnea => run!(|i| rnea(m, d, s.q(i), s.v(i), s.a(i)).unwrap()[0]),
                Row::Crba => run!(|i| crba(m, d, s.q(i)).unwrap()[(0, 0)]),
                Row::Aba => run!(|i| aba(m, d, s.q(i), s.v(i), s.tau(i)).unwrap()[0]),
                Row::Jacobian => run!(|i| frame_jacobian(m, d, s.q(i), h).unwrap()[(0, 0)]),
                Row::Gravity => run!(|i| gravity_torques(m, d, s.q(i)).unwrap()[0]),
                Row::Coriolis => run!(|i| coriolis_torques(m, d, s.q(i), s.v(i)).unwrap()[0]),
            }
        }
        black_box(acc);
        t.elapsed().as_nanos() as f64 / (passes * n) as f64
    }
}

/// Panics unless `got` matches `want` to [`TOL`] relative to `want`'s largest entry (at least 1).
fn check(what: &str, i: usize, got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len(), "{what}, state {i}: lengths");
    let scale = want.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let err = got.iter().zip(want).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / scale;
    assert!(err <= TOL, "{what}, state {i}: dynibo and spacearm disagree (relative error {err:.3e} > {TOL:e})\n spacearm {want:?}\n dynibo   {got:?}");
    err
}

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    let n = x.len();
    if n % 2 == 1 { x[n / 2] } else { 0.5 * (x[n / 2 - 1] + x[n / 2]) }
}

fn main() {
    let timing = std::env::args().any(|a| a == "--bench");
    let t0 = Instant::now();
    let mut ctx = Ctx::new();
    let mut worst = Vec::new();
    let checked = if timing { ctx.sf.len().min(ctx.sb.len()) } else { CHECKED };
    for &(floating, row, name) in &ROWS {
        let mut w = 0.0f64;
        for i in 0..checked {
            let want = ctx.spacearm(floating, row, i);
            let got = ctx.dynibo(floating, row, i);
            w = w.max(check(name, i, &got, &want));
        }
        worst.push(w);
    }
    if !timing {
        // Test mode: one call of every row and library.
        for &(floating, row, _) in &ROWS {
            let _ = black_box(ctx.spacearm(floating, row, 1));
            let _ = black_box(ctx.dynibo(floating, row, 1));
        }
        println!(
            "peers: {} rows cross-checked on {checked} states (worst relative difference {:.1e}) in {:.3} s; `cargo bench --bench peers` times them",
            ROWS.len(),
            worst.iter().fold(0.0f64, |m, &x| m.max(x)),
            t0.elapsed().as_secs_f64()
        );
        return;
    }
    // Calibration: passes per batch for each row and library (one warm-up pass first).
    let mut passes = Vec::new();
    for &(floating, row, _) in &ROWS {
        let p = [false, true].map(|dynibo| {
            ctx.batch(floating, row, dynibo, 1);
            let ns = ctx.batch(floating, row, dynibo, 1);
            ((BATCH_S * 1e9 / (ns * ctx.states(floating).len() as f64)).round() as usize).max(1)
        });
        passes.push(p);
    }
    let mut samples = vec![[Vec::new(), Vec::new()]; ROWS.len()];
    for round in 0..ROUNDS {
        for (k, &(floating, row, _)) in ROWS.iter().enumerate() {
            for b in 0..BATCHES {
                let first_dynibo = (round + b) % 2 == 1;
                for dynibo in [first_dynibo, !first_dynibo] {
                    let ns = ctx.batch(floating, row, dynibo, passes[k][dynibo as usize]);
                    samples[k][dynibo as usize].push(ns);
                }
            }
        }
    }
    println!(
        "sat7 (`examples/models/sat7.urdf`), {} random states per pass, {ROUNDS} rounds × {BATCHES} interleaved batches of ≈ {:.0} ms per library and row;",
        ctx.sf.len(),
        BATCH_S * 1e3
    );
    println!("median ns per call over the batches; ratio = spacearm / dynibo (< 1: spacearm faster).\n");
    println!("| row | spacearm | dynibo | ratio |");
    println!("|---|---|---|---|");
    let mut spread = Vec::new();
    for (k, &(_, _, name)) in ROWS.iter().enumerate() {
        let [s, d] = &samples[k];
        let (ms, md) = (median(s.clone()), median(d.clone()));
        println!("| {name} | {ms:.0} | {md:.0} | {:.2} |", ms / md);
        let range = |x: &Vec<f64>| (x.iter().copied().fold(f64::INFINITY, f64::min), x.iter().copied().fold(0.0, f64::max));
        spread.push((name, range(s), range(d)));
    }
    println!("\nBatch range (min–max ns per call), a measure of the machine's noise:");
    for (name, (s0, s1), (d0, d1)) in spread {
        println!("    {name}: spacearm {s0:.0}–{s1:.0}, dynibo {d0:.0}–{d1:.0}");
    }
    println!("\nCross-check before timing (all {checked} states, largest difference relative to the largest entry):");
    for (&(_, _, name), w) in ROWS.iter().zip(&worst) {
        println!("    {name}: {w:.1e}");
    }
    println!("\ntotal {:.1} s", t0.elapsed().as_secs_f64());
}
