//! Deterministic multi-start of the local SQP ([`crate::outer`]): start 0 is the caller's
//! posture (if any), the others are drawn uniformly within the joint bounds by a SplitMix64
//! stream seeded with `(seed, start index)`. Starts run in parallel (rayon); the best result is
//! chosen by (feasible first, value, start index), so the answer does not depend on the number
//! of threads or on the order in which starts finish.
//!
//! Two phases (a standard screening scheme): every start runs a few SQP iterations, then only
//! the best few (and the caller's posture) are continued to convergence ([`Screening`]); most
//! random starts fall into poor basins that a short run already reveals.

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
    /// Seed of the random starts: the same seed gives the same starts and the same result.
    pub seed: u64,
    /// Settings of each local SQP solve.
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
    /// Starts finished so far.
    pub finished: usize,
    /// Starts in all, the caller's posture included.
    pub total: usize,
}

/// Every local result, in start order, and the index of the best.
#[derive(Debug, Clone, Serialize)]
pub struct MultiStartResult {
    /// Index of the best result: feasible first, then least objective, then lowest start index.
    pub best: usize,
    /// One local result per start, in start order.
    pub results: Vec<LocalResult>,
    /// The starting postures, rad: the caller's first (if given), then the random ones.
    pub starts: Vec<Vec<f64>>,
    /// Wall-clock time of the whole run, s.
    pub wall_time_s: f64,
}

impl MultiStartResult {
    /// The best local result, `results[best]`.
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

/// The two-phase schedule of [`multi_start_with`]: every start runs `iterations` SQP
/// iterations (screening), then the `keep` best of them (ranked by admissibility, objective,
/// start index) and the caller's posture continue to the full [`LocalSettings::max_iterations`].
/// The others end with [`LocalStatus::MaxIterations`] unless they already converged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Screening {
    /// Screening iterations per start; `0`: no screening (every start runs to the end).
    pub iterations: usize,
    /// Starts continued after screening.
    pub keep: usize,
}

impl Default for Screening {
    fn default() -> Self {
        Screening { iterations: 35, keep: 8 }
    }
}

impl Screening {
    /// Every start runs to the end (the single-phase multi-start).
    pub const NONE: Screening = Screening { iterations: 0, keep: 0 };
}

/// Runs the local solve from `q0` (if given) and `settings.starts` random postures, with the
/// default [`Screening`].
pub fn multi_start(
    problem: &OuterProblem<'_>,
    q0: Option<&[f64]>,
    settings: &MultiStart,
    progress: Option<&(dyn Fn(Progress) + Sync)>,
) -> Result<MultiStartResult> {
    multi_start_with(problem, q0, settings, &Screening::default(), progress)
}

/// [`multi_start`] with an explicit screening schedule. Deterministic: each run depends only on
/// its start, and the runs kept are chosen by `(admissible, objective, index)`.
pub fn multi_start_with(
    problem: &OuterProblem<'_>,
    q0: Option<&[f64]>,
    settings: &MultiStart,
    screening: &Screening,
    progress: Option<&(dyn Fn(Progress) + Sync)>,
) -> Result<MultiStartResult> {
    let clock = Instant::now();
    let (lb, ub) = joint_bounds(problem.model);
    let mut starts: Vec<Vec<f64>> = q0.map(|q| q.to_vec()).into_iter().collect();
    starts.extend((0..settings.starts).map(|i| random_start(settings.seed, i, &lb, &ub)));
    let total = starts.len();
    let done = AtomicUsize::new(0);
    let local = &settings.local;
    let screen = if screening.iterations == 0 { local.max_iterations } else { screening.iterations };
    // Phase 1: every start for `screen` iterations.
    let runs = starts
        .par_iter()
        .map_init(
            || problem.model.data(),
            |data, q| {
                let mut run = problem.begin(data, q, local)?;
                problem.iterate(data, &mut run, local, screen)?;
                Ok(run)
            },
        )
        .collect::<Result<Vec<_>>>()?;
    // The runs to continue: the caller's posture and the `keep` best.
    let mut order: Vec<usize> = (0..runs.len()).collect();
    let keys: Vec<(bool, f64)> = runs.iter().map(|r| r.rank(problem)).collect();
    order.sort_by(|&a, &b| keys[a].0.cmp(&keys[b].0).then(keys[a].1.total_cmp(&keys[b].1)).then(a.cmp(&b)));
    let mut keep = vec![screening.iterations == 0; runs.len()];
    for &i in order.iter().take(screening.keep) {
        keep[i] = true;
    }
    if q0.is_some() {
        keep[0] = true;
    }
    // Phase 2: continue the kept runs; end every run.
    let results = runs
        .into_par_iter()
        .zip(keep)
        .map_init(
            || problem.model.data(),
            |data, (mut run, keep)| {
                if keep {
                    problem.iterate(data, &mut run, local, local.max_iterations)?;
                }
                let r = problem.end(data, run, local);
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
