//! Issue 14 item 5 on the satellite (docs/theory.md §5): the default `optimize_release` of the
//! 100 kg cube held in the hand, pushed at 0.1 m/s² along x, with `σ_min(J*) ≥ 0.1` and the
//! default 128 starts — against 10,000 random postures solved by the inner problem under the same
//! constraint, and across seeds 1–10 (about 7 s in the dev profile).

use nalgebra::{Matrix3, Vector3};
use spacearm_dynamics::{ModelData, Payload};
use spacearm_model::{Base, FrameId, Model};
use spacearm_optimize::constraints::sigma_min;
use spacearm_optimize::{
    AGREEMENT_RTOL, Constraints, HandTask, LocalStatus, MultiStart, Options, OuterProblem, PostureObjective, Screening, TorqueCost, joint_bounds, multi_start,
    multi_start_with, optimize_release, random_start, solve, torque_problem,
};
use spacearm_testutil::sat7_with_hand;

const ACCEL: [f64; 6] = [0.1, 0.0, 0.0, 0.0, 0.0, 0.0];
const SIGMA: f64 = 0.1;

fn cube() -> Payload {
    Payload::new(100.0, Vector3::new(0.0, 0.0, 0.25), Matrix3::from_diagonal_element(100.0 * 0.25 / 6.0)).unwrap()
}

fn options(seed: u64) -> Options {
    Options {
        multistart: MultiStart { seed, ..MultiStart::default() },
        constraints: Constraints { min_singular_value: Some(SIGMA), ..Constraints::default() },
        ..Options::default()
    }
}

/// The least `Σ|τ|` over `count` random postures within the joint limits with `σ_min ≥ 0.1`.
fn best_random(model: &Model, hand: FrameId, count: usize) -> f64 {
    let task = HandTask::new(model, hand, cube(), ACCEL).unwrap();
    let mut data = model.data();
    let (lb, ub) = joint_bounds(model);
    let mut best = f64::INFINITY;
    for i in 0..count {
        let q = random_start(12345, i, &lb, &ub);
        if sigma_min(model, &mut data, &q, &task).unwrap() < SIGMA {
            continue;
        }
        let Ok(p) = torque_problem(model, &mut data, &q, &task) else { continue };
        let s = solve(&p, TorqueCost::SumAbs).unwrap();
        if s.is_solved() {
            best = best.min(s.cost);
        }
    }
    best
}

#[test]
fn the_optimum_beats_10000_random_postures() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let random = best_random(&model, hand, 10_000);
    let r = optimize_release(&model, hand, &cube(), ACCEL, TorqueCost::SumAbs, &options(1), None).unwrap();
    eprintln!("optimum {:.4} N·m ({:?}, KKT residual {:.1e}), best of 10,000 random postures {random:.4} N·m", r.cost, r.status, r.kkt_residual);
    assert!(r.cost <= random, "{} vs {random}", r.cost);
    assert!(r.residuals.min_singular_value >= SIGMA - 1e-8);
    assert!(r.kkt_residual.is_finite());
}

/// Every local solve continued after screening ends at a KKT point.
#[test]
fn every_continued_start_converges() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let task = HandTask::new(&model, hand, cube(), ACCEL).unwrap();
    let constraints = Constraints { min_singular_value: Some(SIGMA), ..Constraints::default() };
    let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
    let screening = Screening::for_problem(&outer);
    assert_eq!(screening, Screening::POOLED, "the release's starts come from a pool");
    let mut failures = Vec::new();
    for seed in 1..=10 {
        let ms = multi_start(&outer, None, &MultiStart { seed, ..MultiStart::default() }, None).unwrap();
        let mut screened = 0;
        for (i, r) in ms.results.iter().enumerate() {
            if r.iterations > screening.iterations && r.status != LocalStatus::Converged {
                failures.push(format!("seed {seed} start {i}: {:?} at {:.4} (KKT residual {:.1e})", r.status, r.value, r.kkt_residual));
            }
            // A start not continued ran the screening's budget and is not certified.
            if r.status == LocalStatus::Screened {
                screened += 1;
                assert_eq!((r.iterations, r.kkt_residual), (screening.iterations, f64::INFINITY), "seed {seed} start {i}");
            }
        }
        // The others are the 12 kept and those that stopped on their own (certified).
        assert!((1..=ms.results.len() - screening.keep).contains(&screened), "seed {seed}: {screened} screened");
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn seeds_1_to_10_agree_within_one_percent() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let costs: Vec<f64> = (1..=10).map(|seed| optimize_release(&model, hand, &cube(), ACCEL, TorqueCost::SumAbs, &options(seed), None).unwrap().cost).collect();
    let (lo, hi) = costs.iter().fold((f64::INFINITY, 0.0f64), |(l, h), &c| (l.min(c), h.max(c)));
    assert!(hi <= lo * 1.01, "seeds 1–10: {costs:?}");
}

/// `found_best` counts the feasible starts within 0.1 % of the best value — against a count of
/// the results themselves — and `optimize_release` reports the same; no feasible start: 0.
#[test]
fn found_best_counts_the_starts_at_the_best_value() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let task = HandTask::new(&model, hand, cube(), ACCEL).unwrap();
    let constraints = Constraints { min_singular_value: Some(SIGMA), ..Constraints::default() };
    let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
    let ms = multi_start(&outer, None, &MultiStart { seed: 2, ..MultiStart::default() }, None).unwrap();
    let best = ms.best().value;
    let count = ms.results.iter().filter(|r| r.status != LocalStatus::Infeasible && r.value <= best * (1.0 + AGREEMENT_RTOL)).count();
    assert!(count >= 1);
    assert_eq!(ms.found_best(), count);
    let r = optimize_release(&model, hand, &cube(), ACCEL, TorqueCost::SumAbs, &options(2), None).unwrap();
    assert_eq!(r.best_found_by, count, "optimize_release runs the same multi-start");
    assert!(r.best_found_by <= r.starts);
    assert_eq!(r.starts, MultiStart::POOLED_STARTS, "the default release pools its starts");
    // Limits no posture meets: every start infeasible.
    let mut tiny = options(2);
    tiny.limits = Some(vec![1e-6; model.nq()]);
    tiny.multistart.starts = Some(4);
    let r = optimize_release(&model, hand, &cube(), ACCEL, TorqueCost::SumAbs, &tiny, None).unwrap();
    assert_eq!(r.status, spacearm_optimize::Status::Infeasible);
    assert_eq!(r.best_found_by, 0);
}

/// The answer is a continued, converged run. On seed 38 (held out from seeds 1–10), with 64
/// starts screened for 35 iterations (the default schedule before `Screening::POOLED`), a start
/// screened out just outside the `σ_min` bound was moved onto it when it ended and beat every
/// continued run: reported `MaxIterations` at 1.9247 N·m with a KKT residual of 0.78, before
/// such a run was solved again with the full budget (now 1.8862 N·m, `Optimal`).
#[test]
fn the_best_start_is_always_run_to_convergence() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let task = HandTask::new(&model, hand, cube(), ACCEL).unwrap();
    let constraints = Constraints { min_singular_value: Some(SIGMA), ..Constraints::default() };
    let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
    let reference = optimize_release(&model, hand, &cube(), ACCEL, TorqueCost::SumAbs, &options(1), None).unwrap().cost;
    let schedule = Screening { iterations: 35, keep: 8, pool: 16 };
    let settings = MultiStart { seed: 38, starts: Some(64), ..MultiStart::default() };
    let ms = multi_start_with(&outer, None, &settings, &schedule, None).unwrap();
    let best = ms.best();
    assert_eq!(best.status, LocalStatus::Converged, "seed 38: {:?} at {:.4} (KKT residual {:.1e})", best.status, best.value, best.kkt_residual);
    assert!(best.value <= reference * (1.0 + AGREEMENT_RTOL), "seed 38: {:.4} against seed 1's {reference:.4}", best.value);
    // The screened run solved again was work done: it stays in the totals. Its screening
    // iterations (35) and their evaluations are the discarded part.
    assert_eq!(ms.discarded.0, schedule.iterations, "seed 38: the replaced run's iterations");
    assert!(ms.discarded.1 >= ms.discarded.0, "seed 38: {:?}", ms.discarded);
    let listed: usize = ms.results.iter().map(|r| r.iterations).sum();
    assert_eq!(ms.iterations(), listed + ms.discarded.0);
    // `optimize_release` reports the multi-start's totals (the default schedule, seed 38).
    let ms = multi_start(&outer, None, &MultiStart { seed: 38, ..MultiStart::default() }, None).unwrap();
    let r = optimize_release(&model, hand, &cube(), ACCEL, TorqueCost::SumAbs, &options(38), None).unwrap();
    assert_eq!((r.iterations, r.evaluations), (ms.iterations(), ms.evaluations()));
}

/// The defaults follow the problem: pooled starts (the torque objective, no hand pose) get
/// `Screening::POOLED` and 128 starts; with a hand pose (any objective) `Screening::POSED` and
/// 24; another objective without one `Screening::DIRECT` and 64, without a pool; an explicit
/// count changes the count.
#[test]
fn defaults_follow_the_problem() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let task = HandTask::new(&model, hand, cube(), ACCEL).unwrap();
    let free = Constraints { min_singular_value: Some(SIGMA), ..Constraints::default() };
    let posed = Constraints { hand_pose: Some(spacearm_optimize::HandPose { position: [3.5, 0.5, 1.0], orientation: None, tolerance: 1e-6 }), ..free.clone() };
    let objective = PostureObjective::Torque(TorqueCost::SumAbs);
    let pooled = OuterProblem { model: &model, task: &task, objective, constraints: &free };
    let restored = OuterProblem { model: &model, task: &task, objective, constraints: &posed };
    let mass = PostureObjective::EffectiveMass([1.0, 0.0, 0.0]);
    let direct = OuterProblem { model: &model, task: &task, objective: mass, constraints: &free };
    let posed_mass = OuterProblem { model: &model, task: &task, objective: mass, constraints: &posed };
    assert_eq!((Screening::for_problem(&pooled), MultiStart::default_starts(&pooled)), (Screening::POOLED, 128));
    assert_eq!((Screening::for_problem(&restored), MultiStart::default_starts(&restored)), (Screening::POSED, 24));
    assert_eq!((Screening::for_problem(&direct), MultiStart::default_starts(&direct)), (Screening::DIRECT, 64));
    assert_eq!((Screening::for_problem(&posed_mass), MultiStart::default_starts(&posed_mass)), (Screening::POSED, 24));
    assert!(Screening::POOLED.pools(&pooled) && Screening::POSED.pools(&restored) && Screening::POSED.pools(&posed_mass) && !Screening::POOLED.pools(&direct));
    assert!(!Screening::NONE.pools(&pooled) && !Screening::DIRECT.pools(&pooled));
    let explicit = MultiStart { starts: Some(5), ..MultiStart::default() };
    assert_eq!((explicit.starts_for(&pooled), explicit.starts_for(&direct)), (5, 5));
    let ms = multi_start(&direct, None, &MultiStart { starts: Some(3), ..MultiStart::default() }, None).unwrap();
    assert_eq!(ms.results.len(), 3);
}

/// The pool skips the inner solve of a posture that violates the `σ_min` bound, unless fewer
/// postures than the starts asked for meet it: then every violated one is ranked by its inner
/// cost too. With a bound no posture meets, the starts are the 4 of 16 pooled postures of least
/// inner cost (computed here by the public inner solver), ties by index.
#[test]
fn a_pool_without_admissible_postures_ranks_them_by_cost() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let task = HandTask::new(&model, hand, cube(), ACCEL).unwrap();
    let constraints = Constraints { min_singular_value: Some(100.0), ..Constraints::default() };
    let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
    let settings = MultiStart { starts: Some(4), seed: 5, ..MultiStart::default() };
    let ms = multi_start_with(&outer, None, &settings, &Screening { iterations: 1, keep: 1, pool: 4 }, None).unwrap();
    let (lb, ub) = joint_bounds(&model);
    let mut data = model.data();
    let mut ranked: Vec<(f64, usize)> = (0..16)
        .map(|i| {
            let q = random_start(5, i, &lb, &ub);
            assert!(sigma_min(&model, &mut data, &q, &task).unwrap() < 100.0);
            let cost = torque_problem(&model, &mut data, &q, &task)
                .ok()
                .map(|p| solve(&p, TorqueCost::SumAbs).unwrap())
                .filter(|s| s.is_solved())
                .map_or(f64::INFINITY, |s| s.cost);
            (cost, i)
        })
        .collect();
    ranked.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let want: Vec<Vec<f64>> = ranked[..4].iter().map(|&(_, i)| random_start(5, i, &lb, &ub)).collect();
    assert_eq!(ms.starts, want, "ranked {ranked:?}");
}

/// The hand-pose release (the hand held at (3.5, 0.5, 1.0) m, the default 24 starts pooled and
/// restored onto the pose, `Screening::POSED`): seeds 1–10 agree within 1 %, every start runs
/// to the end and converges, the hand ends on the pose, and the answer is at least as good as
/// the schedule before it (64 unranked starts screened for 35 iterations) on seed 1.
#[test]
fn the_hand_pose_release_agrees_across_seeds() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let task = HandTask::new(&model, hand, cube(), ACCEL).unwrap();
    let pose = spacearm_optimize::HandPose { position: pose_position(), orientation: None, tolerance: 1e-6 };
    let constraints = Constraints { hand_pose: Some(pose), min_singular_value: Some(SIGMA) };
    let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
    assert_eq!(Screening::for_problem(&outer), Screening::POSED);
    let mut costs = Vec::new();
    for seed in 1..=10 {
        let ms = multi_start(&outer, None, &MultiStart { seed, ..MultiStart::default() }, None).unwrap();
        assert_eq!(ms.results.len(), MultiStart::POSED_STARTS);
        for (i, r) in ms.results.iter().enumerate() {
            assert_eq!(r.status, LocalStatus::Converged, "seed {seed} start {i}: {:?} at {:.4} (KKT residual {:.1e})", r.status, r.value, r.kkt_residual);
        }
        let best = ms.best();
        let at = spacearm_dynamics::frame_placement(&model, &mut model.data(), &best.q, hand).unwrap().trans;
        assert!((at - Vector3::from(pose_position())).amax() <= 1e-6, "seed {seed}: the hand at {at:?}");
        costs.push(best.value);
    }
    let (lo, hi) = costs.iter().fold((f64::INFINITY, 0.0f64), |(l, h), &c| (l.min(c), h.max(c)));
    assert!(hi <= lo * 1.01, "seeds 1–10: {costs:?}");
    let before = multi_start_with(&outer, None, &MultiStart { seed: 1, starts: Some(64), ..MultiStart::default() }, &Screening::DIRECT, None).unwrap();
    assert!(costs[0] <= before.best().value * (1.0 + AGREEMENT_RTOL), "seed 1: {:.4} against {:.4} before", costs[0], before.best().value);
}

fn pose_position() -> [f64; 3] {
    [3.5, 0.5, 1.0]
}
