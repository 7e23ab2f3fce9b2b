//! Shared pieces of the property tests (`crates/*/tests/proptest_api.rs`, issue 13 item 5): the
//! case count, floats with hostile values mixed in, and slices of a wrong length.

use proptest::prelude::*;
use proptest::test_runner::Config;

/// `PROPTEST_CASES` cases (default `default_cases`), no failure files written.
pub fn config(default_cases: u32) -> Config {
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(default_cases);
    Config { cases, failure_persistence: None, ..Config::default() }
}

/// A float in `[-1, 1)` with weight `ordinary`, else (weight 1 each) NaN, ±∞, ±1e300, 0, −0
/// or 1e-300.
pub fn hostile(ordinary: u32) -> impl Strategy<Value = f64> {
    prop_oneof![
        ordinary => -1.0..1.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e300),
        1 => Just(-1e300),
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => Just(1e-300),
    ]
}

/// `k` floats, each [`hostile`]`(ordinary)`.
pub fn floats(k: usize, ordinary: u32) -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(hostile(ordinary), k)
}

/// A vector meant to have `n` entries (drawn as 6 and cut or cycled to `n` by [`fit`]),
/// sometimes empty or one too long.
#[derive(Debug, Clone)]
pub enum Draw {
    /// The right length after [`fit`].
    Fit(Vec<f64>),
    /// No entries.
    Empty,
    /// One entry too many after [`fit`].
    Long(Vec<f64>),
}

/// A [`Draw`] of [`hostile`]`(ordinary)` floats, sometimes every entry scaled by 1e10 or 1e155
/// (finite inputs whose products overflow).
pub fn draw(ordinary: u32) -> impl Strategy<Value = Draw> {
    let scale = prop_oneof![12 => Just(1.0), 1 => Just(1e10), 1 => Just(1e155)];
    prop_oneof![
        12 => (floats(6, ordinary), scale).prop_map(|(v, s)| Draw::Fit(v.into_iter().map(|x| x * s).collect())),
        1 => Just(Draw::Empty),
        1 => floats(6, ordinary).prop_map(Draw::Long),
    ]
}

/// `d` as a slice for `n` entries: `n` of them, none, or `n + 1`.
pub fn fit(d: &Draw, n: usize) -> Vec<f64> {
    match d {
        Draw::Fit(v) => v.iter().cycle().take(n).copied().collect(),
        Draw::Empty => vec![],
        Draw::Long(v) => v.iter().cycle().take(n + 1).copied().collect(),
    }
}
