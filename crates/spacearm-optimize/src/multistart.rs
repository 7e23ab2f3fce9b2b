//! Deterministic multi-start of the local SQP ([`crate::outer`]): start 0 is the caller's
//! posture (if any), the others are drawn uniformly within the joint bounds by a SplitMix64
//! stream seeded with `(seed, start index)`. Starts run in parallel (rayon); the best result is
//! chosen by (feasible first, value, start index), so the answer does not depend on the number
//! of threads or on the order in which starts finish.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;
use spacearm_dynamics::ModelData;

use crate::error::Result;
use crate::outer::{LocalResult, LocalSettings, LocalStatus, OuterProblem, joint_bounds};

/// Multi-start settings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MultiStart {
    /// Number of random starts (besides the caller's posture).
    pub starts: usize,
    pub seed: u64,
    pub local: LocalSettings,
}

impl Default for MultiStart {
    fn default() -> Self {
        MultiStart { starts: 32, seed: 1, local: LocalSettings::default() }
    }
}

/// Progress of a multi-start run, passed to the callback after each finished start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    pub finished: usize,
    pub total: usize,
}

/// Every local result, in start order, and the index of the best.
#[derive(Debug, Clone, Serialize)]
pub struct MultiStartResult {
    pub best: usize,
    pub results: Vec<LocalResult>,
    pub starts: Vec<Vec<f64>>,
    pub wall_time_s: f64,
}

impl MultiStartResult {
    pub fn best(&self) -> &LocalResult {
        &self.results[self.best]
    }
}

struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The `i`-th random start within `[lb, ub]` for `seed` (reproducible).
pub fn random_start(seed: u64, i: usize, lb: &[f64], ub: &[f64]) -> Vec<f64> {
    let mut rng = SplitMix(seed ^ (i as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
    lb.iter().zip(ub).map(|(l, u)| l + (u - l) * rng.next()).collect()
}

/// Runs the local solve from `q0` (if given) and `settings.starts` random postures.
pub fn multi_start(
    problem: &OuterProblem<'_>,
    q0: Option<&[f64]>,
    settings: &MultiStart,
    progress: Option<&(dyn Fn(Progress) + Sync)>,
) -> Result<MultiStartResult> {
    let clock = Instant::now();
    let (lb, ub) = joint_bounds(problem.model);
    let mut starts: Vec<Vec<f64>> = q0.map(|q| q.to_vec()).into_iter().collect();
    starts.extend((0..settings.starts).map(|i| random_start(settings.seed, i, &lb, &ub)));
    let total = starts.len();
    let done = AtomicUsize::new(0);
    let results = starts
        .par_iter()
        .map_init(
            || problem.model.data(),
            |data, q| {
                let r = problem.local_solve(data, q, &settings.local);
                let finished = done.fetch_add(1, Ordering::Relaxed) + 1;
                if let Some(cb) = progress {
                    cb(Progress { finished, total });
                }
                r
            },
        )
        .collect::<Result<Vec<_>>>()?;
    let rank = |r: &LocalResult| (r.status == LocalStatus::Infeasible, r.value);
    let best = (0..results.len())
        .min_by(|&a, &b| {
            let (fa, va) = rank(&results[a]);
            let (fb, vb) = rank(&results[b]);
            fa.cmp(&fb).then(va.total_cmp(&vb)).then(a.cmp(&b))
        })
        .unwrap_or(0);
    Ok(MultiStartResult { best, results, starts, wall_time_s: clock.elapsed().as_secs_f64() })
}
