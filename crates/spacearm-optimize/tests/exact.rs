//! The exact solver over a one-dimensional null space (7 joints, 6 task rows) against clarabel
//! (`solve_clarabel`) on random problems — feasible, with active limits, infeasible — and on
//! degenerate ones (several torques zero at the optimum, a kink on a limit), plus the
//! subgradient inequality of the reported `∂c*/∂τ₀` (the optimum is convex in `τ₀`).

use nalgebra::{DMatrix, DVector};
use spacearm_optimize::{InnerStatus, TorqueCost, TorqueProblem, TorqueSolution, solve, solve_clarabel};
use spacearm_testutil::Rng;

const COSTS: [TorqueCost; 3] = [TorqueCost::SumAbs, TorqueCost::MaxRatio, TorqueCost::WeightedSquares];

/// A random problem: `H = MᵀM + I/2`, limits scaled by `tightness` around the torque scale.
fn random_problem(rng: &mut Rng, tightness: f64) -> TorqueProblem {
    let mh = rng.signed_matrix(7, 7);
    let h = mh.transpose() * &mh + DMatrix::identity(7, 7) * 0.5;
    let limits = DVector::from_fn(7, |_, _| tightness * (1.5 + rng.signed()));
    TorqueProblem {
        a: rng.signed_matrix(6, 7),
        b: DVector::from_fn(6, |_, _| rng.signed()),
        h,
        tau0: DVector::from_fn(7, |_, _| 2.0 * rng.signed()),
        limits,
        base_accel: None,
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

/// `c*(τ₀ + δ) ≥ c*(τ₀) + wᵀδ` for random `δ` (and both sides finite where `c*` is).
fn check_subgradient(p: &TorqueProblem, cost: TorqueCost, s: &TorqueSolution, rng: &mut Rng) {
    for _ in 0..20 {
        let scale = 1e-3 * (1.0 + p.tau0.amax()) * (1.0 + 10.0 * rng.signed().abs());
        let delta = DVector::from_fn(7, |_, _| scale * rng.signed());
        let moved = TorqueProblem { tau0: &p.tau0 + &delta, ..p.clone() };
        let c = solve(&moved, cost).unwrap().cost;
        let lin = s.cost + DVector::from_column_slice(&s.d_cost_d_tau0).dot(&delta);
        assert!(c >= lin - 1e-9 * (1.0 + s.cost.abs()), "{cost:?}: c*(τ₀+δ) = {c} < {lin} (subgradient inequality)");
    }
}

fn compare(p: &TorqueProblem, cost: TorqueCost, rng: &mut Rng) -> &'static str {
    let e = solve(p, cost).unwrap();
    let c = solve_clarabel(p, cost).unwrap();
    match (&e.status, &c.status) {
        (InnerStatus::Solved, InnerStatus::Solved) => {
            assert!(e.closed_form, "{cost:?}: the 1-D null space must take the exact path");
            assert!(close(e.cost, c.cost, 1e-7), "{cost:?}: exact {} vs clarabel {}", e.cost, c.cost);
            for (x, y) in e.d_cost_d_tau0.iter().zip(&c.d_cost_d_tau0) {
                assert!(close(*x, *y, 1e-5), "{cost:?} ∂c*/∂τ₀: exact {:?} vs clarabel {:?}", e.d_cost_d_tau0, c.d_cost_d_tau0);
            }
            for (x, y) in e.d_cost_d_b.iter().zip(&c.d_cost_d_b) {
                assert!(close(*x, *y, 1e-5), "{cost:?} ∂c*/∂b: exact {:?} vs clarabel {:?}", e.d_cost_d_b, c.d_cost_d_b);
            }
            // Feasible, on the task, and the reported cost is that of the reported torques.
            let x = DVector::from_column_slice(&e.accel);
            assert!((&p.a * &x - &p.b).norm() <= 1e-9 * (1.0 + p.b.norm()));
            assert!(e.tau.iter().zip(p.limits.iter()).all(|(t, l)| t.abs() <= l * (1.0 + 1e-12)));
            check_subgradient(p, cost, &e, rng);
            "solved"
        }
        (InnerStatus::Infeasible { joint: je, required_ratio: re }, InnerStatus::Infeasible { joint: jc, required_ratio: rc }) => {
            assert!(close(*re, *rc, 1e-6), "{cost:?}: required ratio exact {re} vs clarabel {rc}");
            assert_eq!(je.is_some(), jc.is_some());
            assert!(e.cost.is_infinite());
            "infeasible"
        }
        (a, b) => panic!("{cost:?}: exact {a:?} vs clarabel {b:?}"),
    }
}

#[test]
fn exact_solver_equals_clarabel_on_random_problems() {
    let mut rng = Rng(2026);
    let mut seen = std::collections::BTreeMap::new();
    for k in 0..300 {
        // From loose (no limit active) to tight (limits active, then infeasible).
        let tightness = [100.0, 3.0, 1.5, 1.0, 0.6, 0.3][k % 6];
        let p = random_problem(&mut rng, tightness);
        for cost in COSTS {
            *seen.entry((compare(&p, cost, &mut rng), format!("{cost:?}"))).or_insert(0) += 1;
        }
    }
    // Every regime was exercised.
    for cost in COSTS {
        for what in ["solved", "infeasible"] {
            assert!(seen.get(&(what, format!("{cost:?}"))).copied().unwrap_or(0) >= 10, "{seen:?}");
        }
    }
}

/// `A` spanning `z⊥` (so `null(A) = span(z)`), `H = I`, `b = 0`: then `τ(y) = τ₀ + z y` exactly.
fn with_null_space(z: &[f64; 7], tau0: [f64; 7], limits: f64) -> TorqueProblem {
    let z = DVector::from_column_slice(z).normalize();
    let mut basis = DMatrix::identity(7, 7) - &z * z.transpose();
    basis = basis.clone().svd(true, false).u.unwrap().columns(0, 6).transpose() * basis;
    TorqueProblem {
        a: basis,
        b: DVector::zeros(6),
        h: DMatrix::identity(7, 7),
        tau0: DVector::from_row_slice(&tau0),
        limits: DVector::from_element(7, limits),
        base_accel: None,
    }
}

#[test]
fn degenerate_kinks_give_a_valid_subgradient() {
    let mut rng = Rng(7);
    let z = [1.0, 2.0, -1.0, 0.5, 0.0, 3.0, -2.0];
    let cases = [
        // Joints 0 and 1 both reach zero torque at y = 1 (τ₀ᵢ = −zᵢ), the weighted median.
        (z.map(|x| -x * 0.2), 100.0),
        ([-0.2, -0.4, 0.3, 0.1, 0.7, -0.6, 0.4], 100.0),
        // A joint with gᵢ = 0 and zero torque (joint 4), and two exact ties.
        ([-1.0, -2.0, 1.0, 0.25, 0.0, 0.0, 0.0], 100.0),
        // The kink on a limit: tight limits.
        ([-1.0, -2.0, 1.0, 0.25, 0.5, 0.0, 0.0], 1.0),
        ([0.9, -2.0, 1.0, 0.25, 0.5, -0.9, 0.3], 1.0),
        // Everything zero: c* = 0 for every cost.
        ([0.0; 7], 1.0),
    ];
    for (tau0, lim) in cases {
        let p = with_null_space(&z, tau0, lim);
        for cost in COSTS {
            let e = solve(&p, cost).unwrap();
            let c = solve_clarabel(&p, cost).unwrap();
            assert_eq!(e.is_solved(), c.is_solved(), "{cost:?} {tau0:?}: {:?} vs {:?}", e.status, c.status);
            if !e.is_solved() {
                continue;
            }
            assert!(close(e.cost, c.cost, 1e-7), "{cost:?} {tau0:?}: exact {} vs clarabel {}", e.cost, c.cost);
            // Stationarity gᵀw = 0 (g = z here) and, for Σ|τ|, w ∈ ∂Σ|τᵢ| + limit multipliers.
            let w = DVector::from_column_slice(&e.d_cost_d_tau0);
            let g = p.h.clone() * DMatrix::from_column_slice(7, 1, &z).normalize();
            assert!(g.column(0).dot(&w).abs() <= 1e-12 * (1.0 + w.amax()), "{cost:?} {tau0:?}: gᵀw = {}", g.column(0).dot(&w));
            if cost == TorqueCost::SumAbs {
                for (i, (t, wi)) in e.tau.iter().zip(w.iter()).enumerate() {
                    let at_limit = t.abs() >= lim * (1.0 - 1e-12);
                    assert!(at_limit || wi.abs() <= 1.0 + 1e-12, "joint {i}: w = {wi}");
                    assert!(t.abs() <= 1e-12 || wi * t.signum() >= 1.0 - 1e-12, "joint {i}: τ = {t}, w = {wi}");
                }
            }
            check_subgradient(&p, cost, &e, &mut rng);
        }
    }
}
