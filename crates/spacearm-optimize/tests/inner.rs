//! The inner torque-allocation problem against independent computations: brute-force scans of
//! the null space, the robot with the payload welded on (forward dynamics), finite differences
//! of the optimal cost, and the paper's `Q*`.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector6};
use spacearm_dynamics::{ModelData, Payload, aba, crba, frame_jacobian, frame_placement, free_flying, q_star, rnea};
use spacearm_model::{Base, InertialSpec, JointSpec, LinkSpec, Model};
use spacearm_optimize::{HandTask, InnerStatus, OptimizeError, TorqueCost, TorqueProblem, solve, torque_problem};
use spacearm_testutil::sat7;

const A: [f64; 7] = [0.0, -2.3, 0.0, 2.3, 0.0, 0.0, 0.0];
const GENERIC: [f64; 7] = [0.2, -1.1, 0.4, 1.3, -0.5, 0.7, 0.3];

fn payload(mass: f64) -> Payload {
    Payload::new(mass, Vector3::new(0.0, 0.0, 0.25), Matrix3::from_diagonal_element(mass * 0.25 / 6.0)).unwrap()
}

fn task(model: &Model, mass: f64, accel: [f64; 6]) -> HandTask {
    HandTask::new(model, model.frame_id("hand").unwrap(), payload(mass), accel).unwrap()
}

fn welded(model: &Model, p: &Payload) -> Model {
    model
        .description()
        .clone()
        .link(LinkSpec::new("payload").with_inertial(InertialSpec::new(p.mass(), p.com(), p.inertia())))
        .joint(JointSpec::fixed("grip", "hand", "payload"))
        .build(model.base())
        .unwrap()
}

fn cost_of(tau: &DVector<f64>, limits: &DVector<f64>, cost: TorqueCost) -> f64 {
    match cost {
        TorqueCost::SumAbs => tau.iter().map(|t| t.abs()).sum(),
        TorqueCost::MaxRatio => tau.component_div(limits).amax(),
        TorqueCost::WeightedSquares => tau.component_div(limits).norm_squared(),
    }
}

/// Minimum of `cost` over the 1-D null space of a rank-6 `A` (7 joints), by a fine scan and
/// golden-section refinement, respecting the limits. Independent of clarabel.
fn scan(p: &TorqueProblem, cost: TorqueCost) -> f64 {
    let mut padded = DMatrix::zeros(7, 7);
    padded.view_mut((0, 0), (6, 7)).copy_from(&p.a);
    let svd = padded.svd(true, true);
    let v_t = svd.v_t.unwrap();
    let k = svd.singular_values.imin();
    let z = v_t.row(k).transpose();
    let xp = p.a.clone().pseudo_inverse(1e-12).unwrap() * &p.b;
    let f = |y: f64| {
        let tau = &p.h * (&xp + &z * y) + &p.tau0;
        if tau.iter().zip(p.limits.iter()).any(|(t, l)| t.abs() > *l) { f64::INFINITY } else { cost_of(&tau, &p.limits, cost) }
    };
    let (mut best_y, mut best) = (0.0, f64::INFINITY);
    let span = 50.0;
    for k in 0..=200_000 {
        let y = -span + 2.0 * span * k as f64 / 200_000.0;
        let v = f(y);
        if v < best {
            (best, best_y) = (v, y);
        }
    }
    let (mut lo, mut hi) = (best_y - 2.0 * span / 200_000.0, best_y + 2.0 * span / 200_000.0);
    for _ in 0..100 {
        let (a, b) = (lo + 0.382 * (hi - lo), lo + 0.618 * (hi - lo));
        if f(a) < f(b) { hi = b } else { lo = a }
    }
    best.min(f(0.5 * (lo + hi)))
}

#[test]
fn each_cost_matches_a_null_space_scan() {
    let model = sat7(Base::Floating);
    let mut data = model.data();
    for q in [A, GENERIC] {
        for mass in [10.0, 100.0, 1000.0] {
            let p = torque_problem(&model, &mut data, &q, &task(&model, mass, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0])).unwrap();
            for cost in [TorqueCost::SumAbs, TorqueCost::MaxRatio, TorqueCost::WeightedSquares] {
                let s = solve(&p, cost).unwrap();
                let brute = scan(&p, cost);
                if brute.is_infinite() {
                    assert!(matches!(s.status, InnerStatus::Infeasible { .. }), "{cost:?} m={mass}: {:?}", s.status);
                    continue;
                }
                assert!(s.is_solved(), "{cost:?} m={mass}: {:?}", s.status);
                // Reported cost equals the cost of the reported torque, and the scan's minimum.
                let tau = DVector::from_column_slice(&s.tau);
                assert!((cost_of(&tau, &p.limits, cost) - s.cost).abs() <= 1e-9 * s.cost.max(1e-9));
                assert!((s.cost - brute).abs() <= 1e-6 * brute.max(1e-6), "{cost:?} m={mass} q={q:?}: solver {} vs scan {brute}", s.cost);
                // The task holds and τ = H φ̈ + τ₀.
                let x = DVector::from_column_slice(&s.accel);
                assert!((&p.a * &x - &p.b).norm() <= 1e-8 * p.b.norm());
                assert!((&p.h * &x + &p.tau0 - &tau).norm() <= 1e-9 * tau.norm());
            }
        }
    }
}

#[test]
fn optimal_torques_push_the_welded_payload_as_commanded() {
    // Forward dynamics of robot + payload (one rigid model) under the optimal τ, from rest:
    // the hand's acceleration must be the commanded V̇_h.
    let model = sat7(Base::Floating);
    let mut data = model.data();
    let accel = [0.1, -0.05, 0.02, 0.01, 0.0, -0.02];
    let t = task(&model, 100.0, accel);
    let w = welded(&model, &t.payload);
    let mut wd = w.data();
    for cost in [TorqueCost::SumAbs, TorqueCost::MaxRatio, TorqueCost::WeightedSquares] {
        let p = torque_problem(&model, &mut data, &GENERIC, &t).unwrap();
        let s = solve(&p, cost).unwrap();
        assert!(s.is_solved());
        let mut tau = vec![0.0; 6];
        tau.extend_from_slice(&s.tau);
        let nu_dot = DVector::from_column_slice(aba(&w, &mut wd, &GENERIC, &[0.0; 13], &tau).unwrap().as_slice());
        let j = DMatrix::from_column_slice(6, 13, frame_jacobian(&w, &mut wd, &GENERIC, w.frame_id("hand").unwrap()).unwrap().as_slice());
        let err = (&j * &nu_dot - DVector::from_column_slice(&accel)).norm();
        assert!(err <= 1e-9, "{cost:?}: hand acceleration error {err}");
    }
}

#[test]
fn sum_abs_never_exceeds_the_papers_q_star_torque() {
    let model = sat7(Base::Floating);
    let mut data = model.data();
    let hand = model.frame_id("hand").unwrap();
    for mass in [10.0, 100.0, 500.0] {
        let t = task(&model, mass, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let p = torque_problem(&model, &mut data, &A, &t).unwrap();
        let s = solve(&p, TorqueCost::SumAbs).unwrap();
        let r = frame_placement(&model, &mut data, &A, hand).unwrap().rot;
        let wm = t.payload.spatial_inertia_world(&r);
        let ff = free_flying(&model, &mut data, &A, hand).unwrap();
        let tau_q = q_star(ff, &wm).unwrap() * DVector::from_column_slice((wm * t.accel).as_slice());
        let sum_q: f64 = tau_q.iter().map(|x| x.abs()).sum();
        assert!(s.cost <= sum_q * (1.0 + 1e-9), "m={mass}: {} > {sum_q}", s.cost);
    }
}

#[test]
fn sensitivities_match_finite_differences_of_the_optimum() {
    let model = sat7(Base::Floating);
    let mut data = model.data();
    let t = task(&model, 100.0, [0.1, 0.02, -0.01, 0.0, 0.01, 0.0]);
    let p = torque_problem(&model, &mut data, &GENERIC, &t).unwrap();
    for cost in [TorqueCost::SumAbs, TorqueCost::MaxRatio, TorqueCost::WeightedSquares] {
        let s = solve(&p, cost).unwrap();
        let h = 1e-6;
        for i in 0..7 {
            let mut pp = p.clone();
            pp.tau0[i] += h;
            let mut pm = p.clone();
            pm.tau0[i] -= h;
            let fd = (solve(&pp, cost).unwrap().cost - solve(&pm, cost).unwrap().cost) / (2.0 * h);
            assert!((fd - s.d_cost_d_tau0[i]).abs() <= 1e-4 * (1.0 + fd.abs()), "{cost:?} ∂/∂τ₀[{i}]: fd {fd} vs {}", s.d_cost_d_tau0[i]);
        }
        for i in 0..6 {
            let mut pp = p.clone();
            pp.b[i] += h;
            let mut pm = p.clone();
            pm.b[i] -= h;
            let fd = (solve(&pp, cost).unwrap().cost - solve(&pm, cost).unwrap().cost) / (2.0 * h);
            assert!((fd - s.d_cost_d_b[i]).abs() <= 1e-4 * (1.0 + fd.abs()), "{cost:?} ∂/∂b[{i}]: fd {fd} vs {}", s.d_cost_d_b[i]);
        }
    }
}

#[test]
fn infeasible_tasks_name_the_bottleneck_joint() {
    let model = sat7(Base::Floating);
    let mut data = model.data();
    let t = task(&model, 1000.0, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let p = torque_problem(&model, &mut data, &A, &t).unwrap();
    // Without limits (huge ones) the least max-ratio, scaled back to the real limits.
    let free = TorqueProblem { limits: p.limits.map(|l| l * 1e6), ..p.clone() };
    let s_free = solve(&free, TorqueCost::MaxRatio).unwrap();
    let ratio = s_free.cost * 1e6;
    assert!(ratio > 1.0, "the test needs an infeasible task, ratio {ratio}");
    let tau = DVector::from_column_slice(&s_free.tau);
    let joint = (0..7).max_by(|&i, &j| (tau[i] / p.limits[i]).abs().total_cmp(&(tau[j] / p.limits[j]).abs())).unwrap();
    for cost in [TorqueCost::SumAbs, TorqueCost::MaxRatio, TorqueCost::WeightedSquares] {
        let s = solve(&p, cost).unwrap();
        match s.status {
            InnerStatus::Infeasible { joint: Some(j), required_ratio } => {
                assert_eq!(j, joint, "{cost:?}");
                assert!((required_ratio - ratio).abs() <= 1e-5 * ratio, "{cost:?}: {required_ratio} vs {ratio}");
            }
            other => panic!("{cost:?}: expected Infeasible, got {other:?}"),
        }
        assert!(s.cost.is_infinite());
    }
}

#[test]
fn base_acceleration_bound_is_the_welded_robots_base_acceleration() {
    let model = sat7(Base::Floating);
    let mut data = model.data();
    let accel = [0.1, 0.0, 0.05, 0.0, 0.0, 0.0];
    let free_t = task(&model, 100.0, accel);
    let free = solve(&torque_problem(&model, &mut data, &GENERIC, &free_t).unwrap(), TorqueCost::SumAbs).unwrap();
    assert!(free.is_solved(), "{:?}", free.status);
    // The base's angular acceleration at the unbounded optimum, from forward dynamics.
    let w = welded(&model, &free_t.payload);
    let mut wd = w.data();
    let base_omega_dot = |tau_j: &[f64], wd: &mut spacearm_dynamics::Data| {
        let mut tau = vec![0.0; 6];
        tau.extend_from_slice(tau_j);
        let nu = aba(&w, wd, &GENERIC, &[0.0; 13], &tau).unwrap().clone();
        Vector3::new(nu[3], nu[4], nu[5]) // base frame = world at the identity base pose
    };
    let unbounded = base_omega_dot(&free.tau, &mut wd).norm();
    let bound = 0.5 * unbounded;
    let t = free_t.clone().with_base_accel_bound(bound);
    let p = torque_problem(&model, &mut data, &GENERIC, &t).unwrap();
    let bb = p.base_accel.clone().unwrap();
    let c_phi = &bb.c * DVector::from_column_slice(&free.accel) + bb.d;
    assert!((c_phi.norm() - unbounded).abs() <= 1e-9 * unbounded, "C φ̈ + d {} vs ABA {unbounded}", c_phi.norm());
    let s = solve(&p, TorqueCost::SumAbs).unwrap();
    match &s.status {
        InnerStatus::Solved => {
            let got = base_omega_dot(&s.tau, &mut wd).norm();
            assert!(got <= bound * (1.0 + 1e-6), "{got} > {bound}");
            assert!(s.cost >= free.cost * (1.0 - 1e-9));
        }
        InnerStatus::Infeasible { joint: None, .. } => {}
        other => panic!("{other:?}"),
    }
}

#[test]
fn fixed_base_torques_are_the_welded_arms_inverse_dynamics() {
    let model = sat7(Base::Fixed);
    let mut data = model.data();
    let accel = [0.1, 0.0, -0.2, 0.0, 0.05, 0.0];
    let t = task(&model, 20.0, accel).with_limits(vec![5000.0; 7]); // the arm's own weight under 1 g
    let p = torque_problem(&model, &mut data, &GENERIC, &t).unwrap();
    let s = solve(&p, TorqueCost::WeightedSquares).unwrap();
    assert!(s.is_solved());
    let w = welded(&model, &t.payload);
    let mut wd = w.data();
    let tau = rnea(&w, &mut wd, &GENERIC, &[0.0; 7], &s.accel).unwrap().clone();
    assert!((tau - DVector::from_column_slice(&s.tau)).norm() <= 1e-9 * 100.0);
    // And the hand acceleration is the commanded one.
    let j = DMatrix::from_column_slice(6, 7, frame_jacobian(&model, &mut data, &GENERIC, t.frame).unwrap().as_slice());
    assert!((j * DVector::from_column_slice(&s.accel) - Vector6::from_column_slice(&accel)).norm() < 1e-10);
    let _ = crba(&model, &mut data, &GENERIC).unwrap();
}

#[test]
fn singular_postures_and_bad_input() {
    let model = sat7(Base::Floating);
    let mut data = model.data();
    // Arm straight: the hand cannot move along its roll axis line in every direction.
    let t = task(&model, 100.0, [0.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    let p = torque_problem(&model, &mut data, &[0.0; 7], &t).unwrap();
    let s = solve(&p, TorqueCost::SumAbs).unwrap();
    assert!(matches!(s.status, InnerStatus::TaskUnreachable { .. } | InnerStatus::Solved), "{:?}", s.status);
    let t = task(&model, 100.0, [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
    let p = torque_problem(&model, &mut data, &[0.0; 7], &t).unwrap();
    let _ = solve(&p, TorqueCost::SumAbs).unwrap();

    let good = torque_problem(&model, &mut data, &GENERIC, &task(&model, 100.0, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0])).unwrap();
    let mut bad = good.clone();
    bad.tau0[3] = f64::NAN;
    assert!(matches!(solve(&bad, TorqueCost::SumAbs), Err(OptimizeError::NonFinite { argument: "tau0", index: 3, .. })));
    let mut bad = good.clone();
    bad.limits[2] = 0.0;
    assert!(matches!(solve(&bad, TorqueCost::SumAbs), Err(OptimizeError::TorqueLimit { joint: 2, .. })));
    let mut bad = good.clone();
    bad.b = DVector::zeros(5);
    assert!(matches!(solve(&bad, TorqueCost::SumAbs), Err(OptimizeError::Shape { argument: "b", .. })));
    assert!(torque_problem(&model, &mut data, &[0.0; 6], &task(&model, 1.0, [0.0; 6])).is_err());
    assert!(HandTask::new(&model, model.frame_id("hand").unwrap(), payload(1.0), [f64::INFINITY, 0.0, 0.0, 0.0, 0.0, 0.0]).is_err());
}

/// `torque_problem` (which skips the `H*` factorization, the checks of `s_matrix` and a second
/// kinematics pass) against the textbook construction from the dynamics crate: `A = S J*`,
/// `S = s_matrix(free_flying, W)`, `W` from `frame_placement`, `τ₀ = J*ᵀ W V̇_h`.
#[test]
fn torque_problem_matches_the_reference_construction() {
    let model = sat7(Base::Floating);
    let mut data = model.data();
    let (lb, ub) = spacearm_optimize::joint_bounds(&model);
    for (i, mass) in [1.0, 100.0, 1000.0].into_iter().enumerate() {
        let t = task(&model, mass, [0.1, -0.05, 0.02, 0.01, 0.0, -0.02]);
        for k in 0..5 {
            let q = if k == 0 { GENERIC.to_vec() } else { spacearm_optimize::random_start(11 + i as u64, k, &lb, &ub) };
            let p = torque_problem(&model, &mut data, &q, &t).unwrap();
            let r = frame_placement(&model, &mut data, &q, t.frame).unwrap().rot;
            let w = t.payload.spatial_inertia_world(&r);
            let ff = free_flying(&model, &mut data, &q, t.frame).unwrap();
            let s = spacearm_dynamics::s_matrix(ff, &w).unwrap();
            let j = DMatrix::from_column_slice(6, 7, ff.j_star.as_slice());
            let a = DMatrix::from_column_slice(6, 6, s.as_slice()) * &j;
            let tau0 = j.transpose() * DVector::from_column_slice((w * t.accel).as_slice());
            let close = |x: &DMatrix<f64>, y: &DMatrix<f64>, what: &str| {
                let err = (x - y).amax();
                assert!(err <= 1e-9 * (1.0 + y.amax()), "{what} at {q:?}, {mass} kg: off by {err:e}");
            };
            close(&p.a, &a, "A");
            close(&p.h, &ff.h_star, "H*");
            close(&DMatrix::from_column_slice(7, 1, p.tau0.as_slice()), &DMatrix::from_column_slice(7, 1, tau0.as_slice()), "tau0");
            assert_eq!(p.b, DVector::from_column_slice(t.accel.as_slice()));
        }
    }
}
