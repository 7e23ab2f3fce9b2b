//! The posture optimizer (docs/theory.md §5) against brute force: a grid over a planar two-joint arm
//! (fixed and free-flying), 2000 random postures of the satellite, the paper's postures A and B;
//! constraints re-checked independently; infeasibility reported; runs reproducible.

use nalgebra::{Matrix3, Vector3};
use spacearm_capability::TaskAxes;
use spacearm_dynamics::{ModelData, Payload, frame_placement};
use spacearm_model::{Base, Inertia, JointLimits, JointSpec, LinkSpec, Model, ModelDescription, Placement};
use spacearm_optimize::{
    Capture, CaptureObjective, Constraints, Deceleration, HandPose, HandTask, MultiStart, Options, Status, TorqueCost, optimize_capture, optimize_release,
    random_start, solve, torque_problem,
};
use spacearm_testutil::sat7;

const A: [f64; 7] = [0.0, -2.3, 0.0, 2.3, 0.0, 0.0, 0.0];
const B: [f64; 7] = [0.0, 0.0, 0.0, -2.3, 0.0, 2.3, 0.0];

/// A planar 2R arm in the x–z plane (joints about y, 1 m / 2 kg bars), on a fixed base or a
/// 20 kg floating base; no gravity; frame `hand` at the tip.
fn planar_2r(base: Base) -> Model {
    let bar = Inertia::cuboid(2.0, Vector3::new(1.0, 0.1, 0.1), Vector3::new(0.5, 0.0, 0.0));
    let lim = JointLimits::new(-3.0, 3.0, 1.0, 30.0);
    let mut m = ModelDescription::new("planar_2r")
        .link(LinkSpec::new("base").with_inertia(Inertia::cuboid(20.0, Vector3::new(0.5, 0.5, 0.5), Vector3::zeros())))
        .link(LinkSpec::new("l1").with_inertia(bar))
        .link(LinkSpec::new("l2").with_inertia(bar))
        .link(LinkSpec::new("hand"))
        .joint(JointSpec::revolute("j1", "base", "l1", [0.0, 1.0, 0.0]).origin(Placement::translation([0.25, 0.0, 0.0])).limits(lim))
        .joint(JointSpec::revolute("j2", "l1", "l2", [0.0, 1.0, 0.0]).origin(Placement::translation([1.0, 0.0, 0.0])).limits(lim))
        .joint(JointSpec::fixed("tip", "l2", "hand").origin(Placement::translation([1.0, 0.0, 0.0])))
        .build(base)
        .unwrap();
    m.set_gravity(Vector3::zeros()).unwrap();
    m
}

fn grid_min(model: &Model, task: &HandTask, cost: TorqueCost, steps: usize) -> (f64, [f64; 2]) {
    let mut data = model.data();
    let mut best = (f64::INFINITY, [0.0; 2]);
    for i in 0..=steps {
        for j in 0..=steps {
            let q = [-3.0 + 6.0 * i as f64 / steps as f64, -3.0 + 6.0 * j as f64 / steps as f64];
            let Ok(p) = torque_problem(model, &mut data, &q, task) else { continue };
            let s = solve(&p, cost).unwrap();
            if s.is_solved() && s.cost < best.0 {
                best = (s.cost, q);
            }
        }
    }
    best
}

#[test]
fn planar_arm_matches_a_grid_search() {
    for base in [Base::Fixed, Base::Floating] {
        let model = planar_2r(base);
        let hand = model.frame_id("hand").unwrap();
        let payload = Payload::point_mass(3.0).unwrap();
        let accel = [0.4, 0.0, 0.25, 0.0, 0.0, 0.0];
        let axes = TaskAxes::from_names(&["vx", "vz"]).unwrap();
        for cost in [TorqueCost::SumAbs, TorqueCost::MaxRatio, TorqueCost::WeightedSquares] {
            let task = HandTask::new(&model, hand, payload, accel).unwrap().with_axes(axes);
            let (grid, at) = grid_min(&model, &task, cost, 240);
            let mut opts = Options { multistart: MultiStart { starts: Some(12), seed: 3, ..Default::default() }, ..Default::default() };
            // Start near the grid's optimum, inside the joint limits (a start outside them is refused).
            let inside = |i: usize, x: f64| {
                let l = &model.bodies()[i].joint.limits;
                x.clamp(l.lower, l.upper)
            };
            opts.start = Some(vec![inside(0, at[0] + 0.05), inside(1, at[1] - 0.05)]);
            let r = optimize_release_axes(&model, hand, &payload, accel, cost, &opts, &axes);
            assert!(matches!(r.status, Status::Optimal | Status::MaxIterations), "{base:?} {cost:?}: {:?}", r.status);
            assert!(r.cost <= grid * 1.01, "{base:?} {cost:?}: optimizer {} vs grid {grid} at {at:?}", r.cost);
            // Re-evaluate the returned posture independently.
            let mut data = model.data();
            let s = solve(&torque_problem(&model, &mut data, &r.q, &task).unwrap(), cost).unwrap();
            assert!((s.cost - r.cost).abs() <= 1e-9 * (1.0 + r.cost));
        }
    }
}

/// optimize_release with task axes (the planar arm commands only [vx, vz]).
fn optimize_release_axes(
    model: &Model,
    frame: spacearm_model::FrameId,
    payload: &Payload,
    accel: [f64; 6],
    cost: TorqueCost,
    opts: &Options,
    axes: &TaskAxes,
) -> spacearm_optimize::PostureResult {
    spacearm_optimize::release::optimize_release_on_axes(model, frame, payload, accel, axes, cost, opts, None).unwrap()
}

fn cube(mass: f64) -> Payload {
    Payload::new(mass, Vector3::new(0.0, 0.0, 0.25), Matrix3::from_diagonal_element(mass * 0.25 / 6.0)).unwrap()
}

const PUSH: [f64; 6] = [0.1, 0.0, 0.0, 0.0, 0.0, 0.0];

#[test]
fn satellite_beats_random_postures_and_the_papers_postures() {
    let model = sat7(Base::Floating);
    let hand = model.frame_id("hand").unwrap();
    let mut data = model.data();
    let (lb, ub) = spacearm_optimize::joint_bounds(&model);
    for mass in [10.0, 100.0, 1000.0] {
        let task = HandTask::new(&model, hand, cube(mass), PUSH).unwrap();
        let eval = |data: &mut spacearm_dynamics::Data, q: &[f64]| -> f64 {
            match torque_problem(&model, data, q, &task) {
                Ok(p) => solve(&p, TorqueCost::SumAbs).unwrap().cost,
                Err(_) => f64::INFINITY,
            }
        };
        let random_best =
            if mass == 100.0 { (0..2000).map(|i| eval(&mut data, &random_start(99, i, &lb, &ub))).fold(f64::INFINITY, f64::min) } else { f64::INFINITY };
        let (ca, cb) = (eval(&mut data, &A), eval(&mut data, &B));
        let opts = Options { start: Some(A.to_vec()), multistart: MultiStart { starts: Some(8), seed: 7, ..Default::default() }, ..Default::default() };
        let r = optimize_release(&model, hand, &cube(mass), PUSH, TorqueCost::SumAbs, &opts, None).unwrap();
        assert!(matches!(r.status, Status::Optimal | Status::MaxIterations), "{:?}", r.status);
        assert!(r.cost <= random_best * (1.0 + 1e-9), "m={mass}: {} vs best random {random_best}", r.cost);
        assert!(r.cost <= ca.min(cb) * (1.0 + 1e-9), "m={mass}: {} vs A {ca}, B {cb}", r.cost);
        assert_eq!(r.start_cost, ca.is_finite().then_some(ca));
        // The reported torques are those of the inner problem at q, within limits.
        assert!((eval(&mut data, &r.q) - r.cost).abs() <= 1e-9 * r.cost);
        assert!(r.residuals.max_torque_ratio <= 1.0 + 1e-9);
        assert!(r.q.iter().zip(lb.iter().zip(&ub)).all(|(x, (l, u))| *x >= *l && *x <= *u));
    }
}

#[test]
fn runs_are_reproducible_whatever_the_thread_count() {
    let model = sat7(Base::Floating);
    let hand = model.frame_id("hand").unwrap();
    let opts = Options { multistart: MultiStart { starts: Some(6), seed: 42, ..Default::default() }, ..Default::default() };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| optimize_release(&model, hand, &cube(100.0), PUSH, TorqueCost::MaxRatio, &opts, None).unwrap())
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one.q, two.q);
    assert_eq!(one.cost, two.cost);
    assert_eq!(one.tau, two.tau);
    assert_eq!(one.evaluations, two.evaluations);
}

#[test]
fn infeasible_release_is_reported_not_returned_as_optimal() {
    let model = sat7(Base::Floating);
    let hand = model.frame_id("hand").unwrap();
    // 1000 kg at 5 m/s² needs 5 kN at the hand: far beyond 100 N·m joints anywhere.
    let opts = Options { multistart: MultiStart { starts: Some(3), seed: 1, ..Default::default() }, ..Default::default() };
    let r = optimize_release(&model, hand, &cube(1000.0), [5.0, 0.0, 0.0, 0.0, 0.0, 0.0], TorqueCost::SumAbs, &opts, None).unwrap();
    assert_eq!(r.status, Status::Infeasible);
    assert!(r.residuals.max_torque_ratio > 1.0, "{:?}", r.residuals);
}

/// The hand's placement at posture A, and the grasp pose constraint that holds it there (1e-6).
fn grasp_at_a(model: &Model, data: &mut spacearm_dynamics::Data, hand: spacearm_model::FrameId) -> (spacearm_dynamics::spatial::Se3, HandPose) {
    let pose = frame_placement(model, data, &A, hand).unwrap();
    let r = pose.rot;
    let grasp = HandPose {
        position: [pose.trans.x, pose.trans.y, pose.trans.z],
        orientation: Some([[r[(0, 0)], r[(0, 1)], r[(0, 2)]], [r[(1, 0)], r[(1, 1)], r[(1, 2)]], [r[(2, 0)], r[(2, 1)], r[(2, 2)]]]),
        tolerance: 1e-6,
    };
    (pose, grasp)
}

#[test]
fn capture_reaches_the_grasp_pose_and_every_objective_is_honest() {
    let model = sat7(Base::Floating);
    let hand = model.frame_id("hand").unwrap();
    let mut data = model.data();
    // The grasp pose: where posture A puts the hand, pointing +x; the target comes in along −x.
    let (pose, grasp) = grasp_at_a(&model, &mut data, hand);
    let capture = Capture {
        frame: hand,
        target: cube(100.0),
        grasp,
        approach: [-1.0, 0.0, 0.0],
        deceleration: Deceleration::StopWithin { relative_velocity: 0.05, time: 1.0 },
    };
    let opts = Options { start: Some(A.to_vec()), multistart: MultiStart { starts: Some(4), seed: 5, ..Default::default() }, ..Default::default() };
    for objective in [CaptureObjective::Torque(TorqueCost::SumAbs), CaptureObjective::EffectiveMass, CaptureObjective::ImeLength] {
        let res = optimize_capture(&model, &capture, objective, &opts, None).unwrap();
        // Feasible; Stalled (KKT residual above its tolerance) is an honest uncertified end too.
        assert!(matches!(res.status, Status::Optimal | Status::MaxIterations | Status::Stalled), "{objective:?}: {:?}", res.status);
        // Independent FK: the hand is at the grasp pose.
        let p = frame_placement(&model, &mut data, &res.q, hand).unwrap();
        assert!((p.trans - pose.trans).norm() <= 1e-5, "{objective:?}: position error {}", (p.trans - pose.trans).norm());
        assert!((p.rot - pose.rot).norm() <= 1e-5, "{objective:?}: orientation error");
        assert!(res.residuals.hand_position <= 1e-5 && res.residuals.hand_orientation <= 1e-5);
        // No worse than the start (posture A satisfies the grasp exactly).
        let start = res.start_cost.unwrap();
        assert!(res.cost <= start + 1e-9 * start.abs(), "{objective:?}: {} vs start {start}", res.cost);
    }
}

/// The reported KKT residual is the first-order criticality measure, computed here without the
/// solver: with the grasp pose fixed (6 equalities, 7 joints) the feasible postures near the
/// answer form a curve, so within the measure's box of radius `r` the linear model decreases by
/// `|f'| r / ‖t‖∞` along its unit tangent `t` (no joint bound near). The slope `f' = ∇f·t` comes
/// from central differences of the effective mass along the curve (points projected back onto
/// the grasp pose by Gauss–Newton), `t` from the SVD of the pose residual's difference Jacobian.
/// Before the measure was solved on its active set, a point with `f'` = 0.025 kg/rad was
/// reported `Optimal` with a residual of exactly 0 (rounding of ~1e-6 in the decrease, clamped).
#[test]
fn capture_kkt_residual_is_the_slope_along_the_grasp_curve() {
    use nalgebra::{DMatrix, DVector};
    use spacearm_dynamics::spatial::rotation_vector;
    use spacearm_dynamics::{effective_payload_of, free_flying};
    let model = sat7(Base::Floating);
    let hand = model.frame_id("hand").unwrap();
    let mut data = model.data();
    let (pose, grasp) = grasp_at_a(&model, &mut data, hand);
    let target = cube(100.0);
    let capture =
        Capture { frame: hand, target, grasp, approach: [-1.0, 0.0, 0.0], deceleration: Deceleration::StopWithin { relative_velocity: 0.05, time: 0.5 } };
    let residual = |data: &mut spacearm_dynamics::Data, q: &[f64]| {
        let p = frame_placement(&model, data, q, hand).unwrap();
        let mut c = (p.trans - pose.trans).as_slice().to_vec();
        c.extend_from_slice(rotation_vector(&(p.rot * pose.rot.transpose())).as_slice());
        DVector::from_vec(c)
    };
    // The approach is −x: dᵀ(W·S)d = (W·S)ₓₓ.
    let mass = |data: &mut spacearm_dynamics::Data, q: &[f64]| effective_payload_of(free_flying(&model, data, q, hand).unwrap(), &target).unwrap()[(0, 0)];
    let jacobian = |data: &mut spacearm_dynamics::Data, q: &[f64]| {
        let h = 1e-6;
        let mut j = DMatrix::zeros(6, 7);
        for k in 0..7 {
            let (mut a, mut b) = (q.to_vec(), q.to_vec());
            a[k] += h;
            b[k] -= h;
            j.set_column(k, &((residual(data, &a) - residual(data, &b)) / (2.0 * h)));
        }
        j
    };
    let project = |data: &mut spacearm_dynamics::Data, q: &[f64]| {
        let mut q = q.to_vec();
        for _ in 0..20 {
            let c = residual(data, &q);
            if c.amax() < 1e-14 {
                break;
            }
            let j = jacobian(data, &q);
            let d = j.transpose() * (&j * j.transpose()).cholesky().unwrap().solve(&c);
            q.iter_mut().zip(d.iter()).for_each(|(x, d)| *x -= d);
        }
        q
    };
    for (starts, seed) in [(0, 1), (6, 11)] {
        let opts = Options { start: Some(A.to_vec()), multistart: MultiStart { starts: Some(starts), seed, ..Default::default() }, ..Default::default() };
        let res = optimize_capture(&model, &capture, CaptureObjective::EffectiveMass, &opts, None).unwrap();
        let q = &res.q;
        assert!((mass(&mut data, q) - res.cost).abs() <= 1e-9 * res.cost, "the objective is the effective mass along x");
        let svd = jacobian(&mut data, q).insert_row(6, 0.0).svd(false, true);
        let v_t = svd.v_t.unwrap();
        let k = (0..7).min_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b])).unwrap();
        let t = v_t.row(k).transpose();
        let (r, t_max) = (spacearm_optimize::CRITICALITY_RADIUS, t.amax());
        assert!(q.iter().zip(t.iter()).all(|(q, t)| q.abs() + r * t.abs() / t_max < 3.0), "a joint bound within the box: {q:?}");
        let s = 1e-3;
        let mut along = |s: f64| project(&mut data, &q.iter().zip(t.iter()).map(|(q, t)| q + s * t).collect::<Vec<_>>());
        let (qp, qm) = (along(s), along(-s));
        let slope = (mass(&mut data, &qp) - mass(&mut data, &qm)) / (2.0 * s);
        // The model's decrease |f'| r / ‖t‖∞ per unit of box radius.
        let want = slope.abs() / t_max;
        // The measure is that of the exact penalty `f + ρ‖c‖₁`: a point off the pose by ‖c‖₁
        // adds up to `ρ‖c‖₁ / r` (the step back onto the pose), with ρ < 1e4 here.
        let off = 1e4 * residual(&mut data, q).lp_norm(1) / r;
        // At a stationary point both are rounding: the measure's LP and the difference slope
        // each carry ~1e-8 kg/rad there (86 kg, the 1e-9 regularization), 1e-6 of the tolerance.
        let noise = 1e-7;
        assert!(
            res.kkt_residual >= (1.0 - 1e-3) * want - noise && res.kkt_residual <= (1.0 + 1e-3) * want + off + noise,
            "starts {starts}: KKT residual {:e} reported, {want:e} (+ at most {off:e}) from the slope {slope:e} kg/rad along the curve ({:?})",
            res.kkt_residual,
            res.status
        );
        let tol = spacearm_optimize::LocalSettings::default().kkt_tolerance * (1.0 + res.cost);
        assert!(res.status != Status::Optimal || want <= tol, "starts {starts}: Optimal with the slope {slope:e} kg/rad, tolerance {tol:e}");
    }
}

#[test]
fn bad_input_is_an_error() {
    let model = sat7(Base::Floating);
    let hand = model.frame_id("hand").unwrap();
    let o = Options::default();
    assert!(optimize_release(&model, hand, &cube(1.0), [f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0], TorqueCost::SumAbs, &o, None).is_err());
    let bad = Options { limits: Some(vec![1.0; 6]), ..Default::default() };
    assert!(optimize_release(&model, hand, &cube(1.0), PUSH, TorqueCost::SumAbs, &bad, None).is_err());
    let bad = Options { start: Some(vec![0.0; 3]), ..Default::default() };
    assert!(optimize_release(&model, hand, &cube(1.0), PUSH, TorqueCost::SumAbs, &bad, None).is_err());
    let bad = Options { constraints: Constraints { min_singular_value: Some(-1.0), hand_pose: None }, ..Default::default() };
    assert!(optimize_release(&model, hand, &cube(1.0), PUSH, TorqueCost::SumAbs, &bad, None).is_err());
}

/// A local solve whose phase 1 (least `max |τᵢ|/τᵢ^lim`, where the limits cannot be met at the
/// start) ends at a local minimum between 0.95 and 1 goes on with the real objective. Here, the
/// release of sat7's `examples/scenarios/sat7_release_map.toml` point 140 (1000 kg, hand at
/// (5.5, 0, 2.0) m pointing +x), from seed 1's start 20: phase 1 stops at 0.966. It then spent
/// its 150 iterations there and ended `MaxIterations` at Σ|τ| = 320.216 N·m (KKT residual 99.8),
/// as did 11 more of the 64 starts. Now it converges to 318.913 N·m, the least of the 64 starts.
#[test]
fn phase_one_ending_within_the_limits_goes_on_with_the_real_objective() {
    use spacearm_optimize::{LocalSettings, LocalStatus, OuterProblem, PostureObjective, joint_bounds};
    let model = sat7(Base::Floating);
    let hand = model.frame_id("hand").unwrap();
    let payload = Payload::new(1000.0, Vector3::new(0.0, 0.0, 0.25), Matrix3::from_diagonal_element(1000.0 * 0.25 / 6.0)).unwrap();
    let task = HandTask::new(&model, hand, payload, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap().with_limits(vec![100.0; 7]);
    // The hand's z axis along world +x (row-major world ← hand rotation).
    let pointing = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]];
    let constraints =
        Constraints { hand_pose: Some(HandPose { position: [5.5, 0.0, 2.0], orientation: Some(pointing), tolerance: 1e-6 }), min_singular_value: None };
    let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
    let (lb, ub) = joint_bounds(&model);
    let mut data = model.data();
    let r = outer.local_solve(&mut data, &random_start(1, 20, &lb, &ub), &LocalSettings::default()).unwrap();
    assert_eq!(r.status, LocalStatus::Converged, "{r:?}");
    assert!(r.iterations < 100, "{} iterations", r.iterations);
    // Σ|τ| recomputed by the inner problem at the answer, and the limits held.
    let s = solve(&torque_problem(&model, &mut data, &r.q, &task).unwrap(), TorqueCost::SumAbs).unwrap();
    assert!((s.cost - r.value).abs() <= 1e-9 * r.value && r.value < 319.0, "{} vs {}", s.cost, r.value);
    assert!(s.tau.iter().all(|t| t.abs() <= 100.0 * (1.0 + 1e-9)));
}
