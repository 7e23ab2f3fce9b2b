//! Deterministic multi-start of the local SQP ([`crate::outer`]): start 0 is the caller's
//! posture (if any), the others are drawn uniformly within the joint bounds by a SplitMix64
//! stream seeded with `(seed, start index)`. Starts run in parallel (rayon); the best result is
//! chosen by (feasible first, value, start index), so the answer does not depend on the number
//! of threads or on the order in which starts finish.
//!
//! Two phases (a standard screening scheme): every start runs a few SQP iterations, then only
//! the best few (and the caller's posture) are continued to convergence ([`Screening`]); most
//! random starts fall into poor basins that a short run already reveals. For the inner optimum
//! the random starts are the best of a larger pool ranked by their inner cost, restored onto
//! the hand pose first where one is imposed ([`Screening::pool`]).

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;
use spacearm_dynamics::ModelData;

use crate::error::{OptimizeError, Result, check_available, try_reserve};
use crate::objective::{PoolWork, PostureObjective};
use crate::outer::{LocalResult, LocalRun, LocalSettings, LocalStatus, OuterProblem, joint_bounds};
use crate::restore::Restore;

/// Multi-start settings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MultiStart {
    /// Number of random starts (besides the caller's posture); `None`: the problem's default,
    /// [`MultiStart::default_starts`] (128 where the starts come from a pool, 24 where they come
    /// from a pool restored onto a hand pose, 64 elsewhere).
    pub starts: Option<usize>,
    /// Seed of the random starts: the same seed gives the same starts and the same result.
    pub seed: u64,
    /// Settings of each local SQP solve.
    pub local: LocalSettings,
}

impl Default for MultiStart {
    fn default() -> Self {
        MultiStart { starts: None, seed: 1, local: LocalSettings::default() }
    }
}

impl MultiStart {
    /// Random starts where the problem's starts come from a pool ([`Screening::POOLED`]).
    pub const POOLED_STARTS: usize = 128;
    /// Random starts where they come from a pool restored onto a hand pose ([`Screening::POSED`]).
    pub const POSED_STARTS: usize = 24;
    /// Random starts elsewhere (an objective other than the inner optimum without a hand pose,
    /// [`Screening::DIRECT`]).
    pub const DIRECT_STARTS: usize = 64;

    /// The default number of random starts for `problem`, with [`Screening::for_problem`]'s
    /// schedule: [`MultiStart::POOLED_STARTS`], [`MultiStart::POSED_STARTS`] or
    /// [`MultiStart::DIRECT_STARTS`].
    pub fn default_starts(problem: &OuterProblem<'_>) -> usize {
        match Screening::for_problem(problem) {
            Screening::POOLED => Self::POOLED_STARTS,
            Screening::POSED => Self::POSED_STARTS,
            _ => Self::DIRECT_STARTS,
        }
    }

    /// The random starts this run makes on `problem`: `starts`, or the problem's default.
    pub fn starts_for(&self, problem: &OuterProblem<'_>) -> usize {
        self.starts.unwrap_or_else(|| Self::default_starts(problem))
    }
}

/// Which phase of the multi-start a [`Progress`] report comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// The pool ([`Screening::pool`]): `finished` of its `total` postures ranked, reported every
    /// [`POOL_REPORT`] postures and at the end, so that an observer can cancel a long pool.
    Pool,
    /// A start finished its screening iterations ([`Screening`]).
    Screening,
    /// A start's local solve ended (its result is final).
    Solving,
}

/// Progress of a multi-start run, passed to the observer while the pool is ranked, after each
/// start's screening and after each finished local solve.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Progress {
    /// The phase this report belongs to.
    pub stage: Stage,
    /// Starts through this stage so far (screened, or finished).
    pub finished: usize,
    /// Starts in all, the caller's posture included.
    pub total: usize,
}

/// The observer of a multi-start: called with each [`Progress`] (from the worker threads);
/// [`ControlFlow::Break`] cancels the run — every start not yet begun is skipped, those
/// running end after their current local solve, and the run returns
/// [`OptimizeError::Cancelled`].
pub type Observer<'a> = &'a (dyn Fn(Progress) -> ControlFlow<()> + Sync);

/// A cancellation flag as an [`Observer`]-compatible check: `Break` once `flag` is set (e.g. by
/// a signal handler or another thread).
pub fn cancel_on(flag: &AtomicBool) -> impl Fn(Progress) -> ControlFlow<()> + Sync + '_ {
    move |_| if flag.load(Ordering::Relaxed) { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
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
    /// SQP iterations and objective evaluations of runs solved again from their start (a
    /// screened-out run that ended best, [`multi_start_with`]): their first results were
    /// replaced in `results`, but the work was done. [`MultiStartResult::iterations`] and
    /// [`MultiStartResult::evaluations`] include them.
    pub discarded: (usize, usize),
}

impl MultiStartResult {
    /// The best local result, `results[best]`.
    pub fn best(&self) -> &LocalResult {
        &self.results[self.best]
    }

    /// SQP iterations done in all: every result's, and those of the results replaced by a
    /// second solve ([`MultiStartResult::discarded`]).
    pub fn iterations(&self) -> usize {
        self.results.iter().map(|r| r.iterations).sum::<usize>() + self.discarded.0
    }

    /// Objective evaluations done in all (as [`MultiStartResult::iterations`]).
    pub fn evaluations(&self) -> usize {
        self.results.iter().map(|r| r.evaluations).sum::<usize>() + self.discarded.1
    }

    /// How many starts ended at the best value: feasible local results within
    /// [`AGREEMENT_RTOL`] of the best's objective, the best included (0 when no start is
    /// feasible). A count, not a certificate: on sat7's release problem (issue 14, seeds 1–40,
    /// 64 starts) the least value 1.8862 N·m was reached by 1–6 starts, and the local value
    /// 2.5023 by 2–3 starts on the two seeds where it won. Comparing a second seed is the check.
    pub fn found_best(&self) -> usize {
        let best = self.best();
        if best.status == LocalStatus::Infeasible || !best.value.is_finite() {
            return 0;
        }
        let tol = AGREEMENT_RTOL * best.value.abs().max(f64::MIN_POSITIVE);
        self.results.iter().filter(|r| r.status != LocalStatus::Infeasible && (r.value - best.value).abs() <= tol).count()
    }
}

/// The relative agreement of [`MultiStartResult::found_best`]: 0.1 %, a tenth of the spread
/// across seeds that issue 14 asks for, far above what separates a converged local solve from
/// its limit (1e-6 relative on sat7) and far below what separates sat7's local optima (≥ 2 %).
pub const AGREEMENT_RTOL: f64 = 1e-3;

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
    let mut q = Vec::with_capacity(lb.len());
    random_start_into(seed, i, lb, ub, &mut q);
    q
}

/// [`random_start`] into `q`'s buffer.
fn random_start_into(seed: u64, i: usize, lb: &[f64], ub: &[f64], q: &mut Vec<f64>) {
    let mut rng = SplitMix(seed ^ (i as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
    q.clear();
    q.extend(lb.iter().zip(ub).map(|(l, u)| l + (u - l) * rng.next()));
}

/// The two-phase schedule of [`multi_start_with`]: every start runs `iterations` SQP
/// iterations (screening), then the `keep` best of them (ranked by admissibility, objective,
/// start index) and the caller's posture continue to the full [`LocalSettings::max_iterations`].
/// The others end [`LocalStatus::Screened`] (not certified), unless they stopped on their own.
///
/// [`multi_start`] takes [`Screening::for_problem`]: [`Screening::POSED`] with a hand pose,
/// [`Screening::POOLED`] for the inner optimum without one, [`Screening::DIRECT`] elsewhere.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Screening {
    /// Screening iterations per start; `0`: no screening (every start runs to the end).
    pub iterations: usize,
    /// Starts continued after screening.
    pub keep: usize,
    /// Pool factor: where the objective is the inner optimum ([`Screening::pools`]), the
    /// random starts are the best `starts` of `pool × starts` seeded random postures, ranked by
    /// (a constraint violated, inner cost, index) — one inner solve each, about 1 % of a local
    /// solve. With a hand pose each posture is first restored onto it (inverse kinematics, about
    /// as much again) and ranked there. `1` (or `0`): the random postures themselves. On sat7
    /// (issue 14) a local solve from a pooled start ends in the best basin about 3× as often
    /// without a hand pose, and with one most pooled starts do.
    pub pool: usize,
}

/// Pool postures ranked between two [`Stage::Pool`] reports.
pub const POOL_REPORT: usize = 64;

/// Screened-out runs solved again when one of them ends best ([`multi_start_with`]).
const RERUNS: usize = 4;

impl Screening {
    /// Every start runs to the end (the single-phase multi-start), from the random postures
    /// themselves.
    pub const NONE: Screening = Screening { iterations: 0, keep: 0, pool: 1 };

    /// The default where the starts come from a pool ([`Screening::pools`]), with
    /// [`MultiStart::POOLED_STARTS`]: they were already ranked by their inner cost, so a short
    /// screening of many of them ranks them best. On sat7's release (issue 14, seeds 1–400) 393
    /// of 400 seeds reach the least `Σ|τ|` (1.8862 N·m), against 377 with 64 starts screened
    /// for 35 iterations ([`Screening::DIRECT`]), at the same instruction count.
    pub const POOLED: Screening = Screening { iterations: 6, keep: 12, pool: 16 };

    /// The default where the starts come from a pool restored onto a hand pose, with
    /// [`MultiStart::POSED_STARTS`]: every start runs to the end. Restored onto the pose and
    /// ranked by their inner cost there, most of them already sit in good basins, and each
    /// converges in about 7 SQP iterations. On sat7's hand-pose release (issue 14) seeds 1–1000
    /// all reach the least `Σ|τ|` (4.5768 N·m), and at six other hand positions 5998 of seeds
    /// 1–1000 × 6 reach the best cost found at each (two seeds at (4, 0, 0.5) m end 33 % above),
    /// in 165–520 SQP iterations per call — against 1000–1400 with
    /// [`Screening::DIRECT`]'s 64 unranked starts, which missed seed 103 at (3.5, 0.5, 1.0) m.
    /// Fewer starts miss some (on seeds 1–300: 16 of a pool of 512 missed 1–3 seeds at three
    /// of the seven positions). The other objectives take it too where a hand pose is imposed,
    /// ranked by their value at the restored posture: `capture_7dof`'s 16 starts find the least
    /// effective mass (86.474 kg) that 16 unranked starts found only by chance (32 missed it).
    pub const POSED: Screening = Screening { iterations: 0, keep: 0, pool: 24 };

    /// The default for random starts without a pool (an objective other than the inner
    /// optimum, no hand pose), with [`MultiStart::DIRECT_STARTS`]: a ranking needs many
    /// iterations. On sat7's hand-pose release (issue 14; 64
    /// starts, before [`Screening::POSED`]) 999 of seeds 1–1000 reached the least `Σ|τ|`
    /// (4.5768 N·m; seed 103 ended at 7.2521). Fewer screening iterations miss more (measured
    /// with the clamped restoration before the present one: 10 iterations, 5 of seeds 101–300;
    /// 28, 2 of seeds 401–1000).
    pub const DIRECT: Screening = Screening { iterations: 35, keep: 8, pool: 1 };

    /// Whether `problem`'s random starts come from a pool of `pool` × as many postures ranked
    /// by their objective: the objective is the inner optimum, or a hand pose is imposed. A
    /// random posture (restored onto the hand pose if there is one) is then an admissible point
    /// of the outer problem, and for the inner optimum its inner cost is its objective. Without
    /// a hand pose the other objectives are not pooled: a posture's effective mass or IME length
    /// says little of its basin there.
    pub fn pools(&self, problem: &OuterProblem<'_>) -> bool {
        self.pool > 1 && (matches!(problem.objective, PostureObjective::Torque(_)) || problem.constraints.hand_pose.is_some())
    }

    /// The default schedule for `problem`: [`Screening::POSED`] where a hand pose is imposed
    /// (any objective), else [`Screening::POOLED`] for the inner optimum and
    /// [`Screening::DIRECT`] for the other objectives.
    pub fn for_problem(problem: &OuterProblem<'_>) -> Screening {
        match (problem.constraints.hand_pose.is_some(), Screening::POOLED.pools(problem)) {
            (true, _) => Screening::POSED,
            (false, true) => Screening::POOLED,
            (false, false) => Screening::DIRECT,
        }
    }
}

/// Runs the local solve from `q0` (if given) and [`MultiStart::starts_for`] random postures, with the
/// default schedule for the problem ([`Screening::for_problem`]).
pub fn multi_start(problem: &OuterProblem<'_>, q0: Option<&[f64]>, settings: &MultiStart, progress: Option<Observer<'_>>) -> Result<MultiStartResult> {
    multi_start_with(problem, q0, settings, &Screening::for_problem(problem), progress)
}

/// Bytes one start can hold at once during a run of `n` joints (its posture, its local run's
/// state and inner problem, its result), with a margin: the bound checked before a run.
fn bytes_per_start(n: usize) -> u128 {
    let n = n as u128;
    // The start, two slots each for the runs and the results (collected, then unwrapped).
    let fixed = (std::mem::size_of::<Vec<f64>>() + 2 * std::mem::size_of::<Result<LocalRun>>() + 2 * std::mem::size_of::<Result<LocalResult>>()) as u128;
    fixed + 8 * (4 * n * n + 48 * n + 128)
}

/// Checks `q0` against the search box (joint limits, `[−π, π]` for joints without limits),
/// naming the joint.
pub(crate) fn check_posture(problem: &OuterProblem<'_>, argument: &'static str, q0: &[f64]) -> Result<()> {
    let model = problem.model;
    if q0.len() != model.nq() {
        return Err(OptimizeError::Shape { argument, found: format!("of length {}", q0.len()), expected: format!("of length {} (joints)", model.nq()) });
    }
    let (lb, ub) = joint_bounds(model);
    for (i, b) in model.bodies().iter().enumerate() {
        let x = q0[i];
        if !x.is_finite() {
            return Err(OptimizeError::NonFiniteJoint { argument, joint: b.joint.name.clone(), value: x });
        }
        if x < lb[i] || x > ub[i] {
            let l = &b.joint.limits;
            let note = if l.lower.is_finite() && l.upper.is_finite() { "" } else { " (the joint has no limits: the optimizer searches [−π, π])" };
            return Err(OptimizeError::OutOfLimits { argument, joint: b.joint.name.clone(), value: x, lower: lb[i], upper: ub[i], note });
        }
    }
    Ok(())
}

/// [`multi_start`] with an explicit screening schedule. Deterministic: each run depends only on
/// its start, and the runs kept are chosen by `(admissible, objective, index)`.
///
/// Errors: [`OptimizeError::NoStarts`] without any start, [`OptimizeError::OutOfLimits`] /
/// [`OptimizeError::NonFiniteJoint`] for a `q0` outside the search box (naming the joint),
/// [`OptimizeError::OutOfMemory`] when the starts cannot be held in memory (checked before
/// anything runs), [`OptimizeError::Cancelled`] when `progress` returned `Break`.
pub fn multi_start_with(
    problem: &OuterProblem<'_>,
    q0: Option<&[f64]>,
    settings: &MultiStart,
    screening: &Screening,
    progress: Option<Observer<'_>>,
) -> Result<MultiStartResult> {
    let clock = Instant::now();
    if let Some(q) = q0 {
        check_posture(problem, "q0", q)?;
    }
    let n = problem.model.nq();
    let count = settings.starts_for(problem);
    let what = || format!("the starts (multistart.starts = {count}, {n} joints)");
    let total = count.checked_add(usize::from(q0.is_some())).ok_or_else(|| OptimizeError::OutOfMemory { what: what(), bytes: u128::MAX })?;
    if total == 0 {
        return Err(OptimizeError::NoStarts);
    }
    check_available(total as u128 * bytes_per_start(n), what)?;
    let (lb, ub) = joint_bounds(problem.model);
    let mut starts: Vec<Vec<f64>> = Vec::new();
    try_reserve(&mut starts, total, what)?;
    starts.extend(q0.map(|q| q.to_vec()));
    let done = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    if screening.pools(problem) {
        let size = count.saturating_mul(screening.pool);
        check_available(size as u128 * (8 * n as u128 + 64), what)?;
        let mut keys: Vec<(bool, f64, usize)> = Vec::new();
        try_reserve(&mut keys, size, what)?;
        let ranked = AtomicUsize::new(0);
        (0..size)
            .into_par_iter()
            .map_init(
                || (problem.model.data(), PoolWork::new(), Restore::default(), Vec::with_capacity(n)),
                |(data, work, restore, q), i| -> Result<(bool, f64, usize)> {
                    cancelled(&stop, &done, total)?;
                    random_start_into(settings.seed, i, &lb, &ub, q);
                    let (violated, value) = problem.screening_key(data, work, restore, q, &lb, &ub, false)?;
                    let finished = ranked.fetch_add(1, Ordering::Relaxed) + 1;
                    if let Some(cb) = progress
                        && (finished.is_multiple_of(POOL_REPORT) || finished == size)
                        && !stop.load(Ordering::Relaxed)
                        && cb(Progress { stage: Stage::Pool, finished, total: size }).is_break()
                    {
                        stop.store(true, Ordering::Relaxed);
                    }
                    Ok((violated, value, i))
                },
            )
            .collect_into_vec_result(&mut keys, &what)?;
        // Fewer admissible postures than starts: the violated ones are taken too, by their values.
        if keys.iter().filter(|k| !k.0).count() < count {
            let (mut data, mut work, mut restore) = (problem.model.data(), PoolWork::new(), Restore::default());
            for k in keys.iter_mut().filter(|k| k.0) {
                k.1 = problem.screening_key(&mut data, &mut work, &mut restore, &random_start(settings.seed, k.2, &lb, &ub), &lb, &ub, true)?.1;
            }
        }
        keys.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)).then(a.2.cmp(&b.2)));
        starts.extend(keys.iter().take(count).map(|k| random_start(settings.seed, k.2, &lb, &ub)));
    } else {
        starts.extend((0..count).map(|i| random_start(settings.seed, i, &lb, &ub)));
    }
    let screened = AtomicUsize::new(0);
    // The observer's verdict after a start: `Err(Cancelled)` once it (or another job) said stop.
    let observe = |stage: Stage, counter: &AtomicUsize| -> Result<()> {
        let finished = counter.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(cb) = progress
            && !stop.load(Ordering::Relaxed)
            && cb(Progress { stage, finished, total }).is_break()
        {
            stop.store(true, Ordering::Relaxed);
        }
        cancelled(&stop, &done, total)
    };
    let local = &settings.local;
    let screen = if screening.iterations == 0 { local.max_iterations } else { screening.iterations };
    // Phase 1: every start for `screen` iterations.
    let mut runs = Vec::new();
    starts
        .par_iter()
        .map_init(
            || problem.model.data(),
            |data, q| {
                cancelled(&stop, &done, total)?;
                let mut run = problem.begin(data, q, local)?;
                problem.iterate(data, &mut run, local, screen)?;
                observe(Stage::Screening, &screened)?;
                Ok(run)
            },
        )
        .collect_into_vec_result(&mut runs, &what)?;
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
    let kept = keep.clone();
    // Phase 2: continue the kept runs; end every run.
    let mut results = Vec::new();
    runs.into_par_iter()
        .zip(keep)
        .map_init(
            || problem.model.data(),
            |data, (mut run, keep)| {
                cancelled(&stop, &done, total)?;
                if keep {
                    problem.iterate(data, &mut run, local, local.max_iterations)?;
                }
                // A start not continued is not certified ([`LocalStatus::Screened`]).
                let r = problem.end(data, run, local, keep)?;
                observe(Stage::Solving, &done)?;
                Ok(r)
            },
        )
        .collect_into_vec_result(&mut results, &what)?;
    let rank = |r: &LocalResult| (r.status == LocalStatus::Infeasible, r.value);
    let best_of = |results: &[LocalResult]| {
        (0..results.len())
            .min_by(|&a, &b| {
                let (fa, va) = rank(&results[a]);
                let (fb, vb) = rank(&results[b]);
                fa.cmp(&fb).then(va.total_cmp(&vb)).then(a.cmp(&b))
            })
            .ok_or(OptimizeError::NoStarts)
    };
    let mut best = best_of(&results)?;
    // A screened-out run can end best without having been continued: ranked low at screening
    // (just outside an inequality there), it is moved onto it when it ends
    // ([`OuterProblem::end`]'s polish) and then beats every continued run, uncertified. Such a
    // run is solved again from its start with the full budget (the same first iterations,
    // deterministic), a few times at most.
    let mut rerun = kept;
    let mut discarded = (0, 0);
    for _ in 0..RERUNS {
        if rerun[best] || results[best].status == LocalStatus::Converged {
            break;
        }
        cancelled(&stop, &done, total)?;
        let mut data = problem.model.data();
        let mut run = problem.begin(&mut data, &starts[best], local)?;
        problem.iterate(&mut data, &mut run, local, local.max_iterations)?;
        let first = std::mem::replace(&mut results[best], problem.end(&mut data, run, local, true)?);
        discarded = (discarded.0 + first.iterations, discarded.1 + first.evaluations);
        rerun[best] = true;
        best = best_of(&results)?;
    }
    Ok(MultiStartResult { best, results, starts, wall_time_s: clock.elapsed().as_secs_f64(), discarded })
}

fn cancelled(stop: &AtomicBool, done: &AtomicUsize, total: usize) -> Result<()> {
    if stop.load(Ordering::Relaxed) { Err(OptimizeError::Cancelled { finished: done.load(Ordering::Relaxed), total }) } else { Ok(()) }
}

/// `collect::<Result<Vec<_>>>()` into a vector reserved beforehand (no allocation sized by the
/// number of starts after the memory check).
trait CollectResult<T> {
    fn collect_into_vec_result(self, out: &mut Vec<T>, what: &dyn Fn() -> String) -> Result<()>;
}

impl<T: Send, I: IndexedParallelIterator<Item = Result<T>>> CollectResult<T> for I {
    fn collect_into_vec_result(self, out: &mut Vec<T>, what: &dyn Fn() -> String) -> Result<()> {
        let mut slots: Vec<Result<T>> = Vec::new();
        try_reserve(&mut slots, self.len(), what)?;
        try_reserve(out, self.len(), what)?;
        // Reuses the reserved capacity.
        self.collect_into_vec(&mut slots);
        // The first error by start index (deterministic); a cancellation only where no start failed.
        let mut cancel = None;
        for r in slots {
            match r {
                Ok(v) => out.push(v),
                Err(e @ OptimizeError::Cancelled { .. }) => cancel = cancel.or(Some(e)),
                Err(e) => return Err(e),
            }
        }
        cancel.map_or(Ok(()), Err)
    }
}

#[cfg(test)]
mod tests {
    use spacearm_dynamics::{ModelData, Payload};
    use spacearm_model::Base;
    use spacearm_testutil::sat7_with_hand;

    use super::*;
    use crate::constraints::sigma_min;
    use crate::{Constraints, HandPose, HandTask, TorqueCost, solve, torque_problem};

    fn posed_release(model: &spacearm_model::Model, hand: spacearm_model::FrameId) -> Result<(HandTask, Constraints)> {
        let payload = Payload::new(100.0, nalgebra::Vector3::new(0.0, 0.0, 0.25), nalgebra::Matrix3::identity() * (100.0 * 0.25 / 6.0))?;
        let task = HandTask::new(model, hand, payload, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0])?;
        let pose = HandPose { position: [3.5, 0.5, 1.0], orientation: None, tolerance: 1e-6 };
        Ok((task, Constraints { hand_pose: Some(pose), min_singular_value: Some(0.1) }))
    }

    /// With a hand pose the pool ranks each random posture where its restoration lands: the
    /// starts are those whose restored postures have the least inner cost (the public inner
    /// solver at the restored posture; a posture off the pose or below the `σ_min` bound last),
    /// ties by index. Ranking the random postures themselves would choose other starts.
    #[test]
    fn a_posed_pool_ranks_the_restored_postures() -> Result<()> {
        let (model, hand) = sat7_with_hand(Base::Floating);
        let (task, constraints) = posed_release(&model, hand)?;
        let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
        let local = LocalSettings { max_iterations: 1, ..LocalSettings::default() };
        let ms = multi_start_with(&outer, None, &MultiStart { starts: Some(4), seed: 7, local }, &Screening { iterations: 0, keep: 0, pool: 8 }, None)?;
        let (lb, ub) = joint_bounds(&model);
        let (mut data, mut restore) = (model.data(), Restore::default());
        let cost_at = |data: &mut spacearm_dynamics::Data, q: &[f64]| -> Result<f64> {
            Ok(torque_problem(&model, data, q, &task)
                .ok()
                .map(|p| solve(&p, TorqueCost::SumAbs))
                .transpose()?
                .filter(|s| s.is_solved())
                .map_or(f64::INFINITY, |s| s.cost))
        };
        let (mut restored, mut unrestored) = (Vec::new(), Vec::new());
        for i in 0..32 {
            let q = random_start(7, i, &lb, &ub);
            outer.restore(&mut data, &mut restore, &q, &lb, &ub, crate::restore::POOL_ITERATIONS)?;
            let r = restore.q().to_vec();
            let off = constraints.equalities(&model, &mut data, &r, &task)?.amax() > 1e-6;
            let violated = off || sigma_min(&model, &mut data, &r, &task)? < 0.1;
            restored.push((violated, if violated { f64::INFINITY } else { cost_at(&mut data, &r)? }, i));
            let violated = sigma_min(&model, &mut data, &q, &task)? < 0.1;
            unrestored.push((violated, if violated { f64::INFINITY } else { cost_at(&mut data, &q)? }, i));
        }
        let top4 = |keys: &mut Vec<(bool, f64, usize)>| -> Vec<Vec<f64>> {
            keys.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)).then(a.2.cmp(&b.2)));
            keys[..4].iter().map(|k| random_start(7, k.2, &lb, &ub)).collect()
        };
        assert!(restored.iter().filter(|k| !k.0).count() >= 4, "too few admissible restored postures: {restored:?}");
        assert_eq!(ms.starts, top4(&mut restored), "ranked {restored:?}");
        assert_ne!(ms.starts, top4(&mut unrestored), "the restoration changes the ranking here");
        Ok(())
    }

    /// A posed pool evaluation (the restoration, the inner cost, the `σ_min` test) allocates
    /// nothing once its workspaces have been used.
    #[test]
    fn a_posed_pool_key_allocates_nothing_after_the_first_call() -> Result<()> {
        let (model, hand) = sat7_with_hand(Base::Floating);
        let (task, constraints) = posed_release(&model, hand)?;
        let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
        let (lb, ub) = joint_bounds(&model);
        let qs: Vec<Vec<f64>> = (0..50).map(|i| random_start(4, i, &lb, &ub)).collect();
        let (mut data, mut work, mut restore) = (model.data(), PoolWork::new(), Restore::default());
        let mut keys = Vec::with_capacity(qs.len());
        outer.screening_key(&mut data, &mut work, &mut restore, &qs[0], &lb, &ub, true)?;
        let mut result = Ok(());
        let allocations = spacearm_testutil::count(|| {
            for q in &qs {
                match outer.screening_key(&mut data, &mut work, &mut restore, q, &lb, &ub, true) {
                    Ok(k) => keys.push(k),
                    Err(e) => result = Err(e),
                }
            }
        });
        result?;
        assert_eq!(allocations, 0, "allocations in 50 posed pool evaluations");
        assert!(keys.iter().filter(|k| !k.0 && k.1.is_finite()).count() > 10, "admissible postures: {keys:?}");
        Ok(())
    }
}
