//! docs/theory.md §2.3: the torque-optimal IME/DME against an explicit null-space construction
//! (`Z`, `B = L⁻¹MZ`, `P = I − B(BᵀB)⁻¹Bᵀ`), containment of the paper's sets, and equality
//! when `N = M`.

mod common;

use common::{RandomArm, explicit_q_b, min_eigenvalue, normal_equations_center, normalize, rel_diff};
use nalgebra::{DMatrix, DVector};
use spacearm_capability::{ImeTerms, ImeVariant, PayloadInertia, dme, ime};
use spacearm_testutil::Rng;

/// An orthonormal null-space basis of J (N×(N−M)) by modified Gram–Schmidt on the columns of
/// the projector I − Jᵀ(JJᵀ)⁻¹J, independent of the crate's QR/SVD route.
fn null_space_basis(j: &DMatrix<f64>) -> DMatrix<f64> {
    let (m, n) = j.shape();
    let jjt_inv = (j * j.transpose()).try_inverse().unwrap();
    let proj = DMatrix::identity(n, n) - j.transpose() * jjt_inv * j;
    let mut basis: Vec<DVector<f64>> = Vec::new();
    for col in proj.column_iter() {
        let mut v = col.into_owned();
        for b in &basis {
            v -= b * b.dot(&v);
        }
        if v.norm() > 1e-6 {
            basis.push(v.normalize());
        }
    }
    assert_eq!(basis.len(), n - m);
    DMatrix::from_columns(&basis)
}

/// The docs/theory.md §2.3 map (P L⁻¹ X, P L⁻¹ y) with P built from an explicit null-space basis.
fn projected(t: &ImeTerms, x: &DMatrix<f64>, y: &DVector<f64>) -> (DMatrix<f64>, DVector<f64>) {
    let n = t.jacobian.ncols();
    let z = null_space_basis(&t.jacobian);
    let b = normalize(&t.torque_limits, &(&t.mass_matrix * z));
    let p = DMatrix::identity(n, n) - &b * (b.transpose() * &b).try_inverse().unwrap() * b.transpose();
    (&p * normalize(&t.torque_limits, x), &p * y.component_div(&t.torque_limits))
}

#[test]
fn torque_optimal_ime_matches_the_explicit_projection() {
    let mut rng = Rng::new(30);
    for (m, n) in [(1, 3), (2, 3), (2, 6), (3, 7), (6, 8)] {
        let t = rng.arm_moving(m, n, 0.3);
        let mass = rng.range(0.5, 5.0);
        let e = ime(&t, &PayloadInertia::Mass(mass), ImeVariant::TorqueOptimal).unwrap();
        let (q, b) = explicit_q_b(&t, &(DMatrix::identity(m, m) * mass));
        let (a, c) = projected(&t, &q, &b);
        assert!(rel_diff(&e.shape(), &(a.transpose() * &a)) < 1e-8, "m={m} n={n}");
        let f0 = normal_equations_center(&a, &c);
        assert!((e.center() - &f0).norm() <= 1e-8 * (1.0 + f0.norm()), "m={m} n={n}");
        let r2 = (&a * &f0 + &c).norm_squared();
        assert!((e.residual_sq() - r2).abs() < 1e-9, "m={m} n={n}");
    }
}

#[test]
fn torque_optimal_dme_matches_the_explicit_projection() {
    let mut rng = Rng::new(31);
    for (m, n) in [(2, 3), (3, 6), (6, 7)] {
        let t = rng.arm_moving(m, n, 0.3);
        let e = dme(&t, ImeVariant::TorqueOptimal).unwrap();
        let m_jd = common::explicit_m_jdagger(&t);
        let bias = &t.bias - &m_jd * &t.jdot_qdot;
        let (a, c) = projected(&t, &m_jd, &bias);
        assert!(rel_diff(&e.shape(), &(a.transpose() * &a)) < 1e-8, "m={m} n={n}");
        let f0 = normal_equations_center(&a, &c);
        assert!((e.center() - &f0).norm() <= 1e-8 * (1.0 + f0.norm()), "m={m} n={n}");
    }
}

#[test]
fn torque_optimal_ime_contains_the_paper_ime() {
    let mut rng = Rng::new(32);
    for (m, n) in [(1, 2), (2, 3), (2, 5), (3, 4), (3, 7), (6, 9)] {
        // b = 0: both centered at 0, so compare lengths and shape matrices directly.
        let t = rng.arm_at_rest(m, n);
        let payload = PayloadInertia::Mass(rng.range(0.2, 5.0));
        let paper = ime(&t, &payload, ImeVariant::Paper).unwrap();
        let best = ime(&t, &payload, ImeVariant::TorqueOptimal).unwrap();
        for _ in 0..50 {
            let d = rng.unit_vector(m);
            let (lp, lb) = (paper.length_along(&d).unwrap(), best.length_along(&d).unwrap());
            assert!(lb >= lp * (1.0 - 1e-12), "m={m} n={n}: {lb} < {lp}");
        }
        let diff = paper.shape() - best.shape();
        assert!(min_eigenvalue(&diff) >= -1e-10 * paper.shape().norm(), "m={m} n={n}");

        // General bias: every boundary point of the paper IME lies in the torque-optimal one.
        let t = rng.arm_moving(m, n, 0.2);
        let paper = ime(&t, &payload, ImeVariant::Paper).unwrap();
        let best = ime(&t, &payload, ImeVariant::TorqueOptimal).unwrap();
        for _ in 0..50 {
            let d = rng.unit_vector(m);
            let f = paper.center() + &d * (paper.length_along(&d).unwrap() * (1.0 - 1e-9));
            assert!(best.contains(&f).unwrap(), "m={m} n={n}");
        }
    }
}

#[test]
fn torque_optimal_equals_paper_when_the_jacobian_is_square() {
    let mut rng = Rng::new(33);
    for m in 1..=6 {
        let t = rng.arm_moving(m, m, 0.3);
        let payload = PayloadInertia::Matrix(rng.spd(m));
        let pairs = [
            (ime(&t, &payload, ImeVariant::Paper).unwrap(), ime(&t, &payload, ImeVariant::TorqueOptimal).unwrap()),
            (dme(&t, ImeVariant::Paper).unwrap(), dme(&t, ImeVariant::TorqueOptimal).unwrap()),
        ];
        for (paper, best) in pairs {
            assert!(rel_diff(&best.shape(), &paper.shape()) < 1e-10, "m={m}");
            assert!((best.center() - paper.center()).norm() <= 1e-10 * (1.0 + paper.center().norm()));
            assert!(
                rel_diff(&DMatrix::from_column_slice(m, 1, best.semi_axes().as_slice()), &DMatrix::from_column_slice(m, 1, paper.semi_axes().as_slice()),)
                    < 1e-10
            );
            assert_eq!(best.index(), paper.index());
        }
    }
}

#[test]
fn torque_optimal_ime_is_never_empty_when_the_paper_one_is() {
    // [Q, M Z] is N×N invertible, so some (F, z) zeroes every torque: r² = 0.
    let mut rng = Rng::new(34);
    let mut t = rng.arm_at_rest(2, 5);
    t.bias = DVector::from_fn(5, |i, _| 30.0 * t.torque_limits[i] * rng.range(-1.0, 1.0));
    let payload = PayloadInertia::Mass(1.0);
    assert!(ime(&t, &payload, ImeVariant::Paper).unwrap().is_empty());
    let best = ime(&t, &payload, ImeVariant::TorqueOptimal).unwrap();
    assert!(!best.is_empty());
    assert!(best.residual_sq() < 1e-12);
    assert!(best.is_bounded());
}
