//! The IME's Q, b and index against independent computations: explicit-inverse formulas,
//! forward dynamics of the arm with the payload attached, and determinants.

mod common;

use common::{RandomArm, explicit_q_b, normalize, rel_diff};
use nalgebra::{DMatrix, DVector};
use spacearm_capability::{ImeVariant, PayloadInertia, ime, impedance_index, q_matrix};
use spacearm_testutil::Rng;

fn payload_matrix(rng: &mut Rng, m: usize) -> DMatrix<f64> {
    rng.spd(m) * 2.0
}

#[test]
fn q_and_b_match_the_explicit_inverse_formulas() {
    let mut rng = Rng::new(10);
    for (m, n) in [(1, 1), (2, 2), (2, 4), (3, 3), (3, 7), (6, 6), (6, 9)] {
        let t = rng.arm_moving(m, n, 0.3);
        let mp = payload_matrix(&mut rng, m);
        let (q, b) = q_matrix(&t, &PayloadInertia::Matrix(mp.clone())).unwrap();
        let (q_ref, b_ref) = explicit_q_b(&t, &mp);
        assert!(rel_diff(&q, &q_ref) < 1e-9, "m={m} n={n}");
        assert!((&b - &b_ref).norm() <= 1e-9 * b_ref.norm(), "m={m} n={n}");

        let mass = rng.range(0.1, 10.0);
        let (q, b) = q_matrix(&t, &PayloadInertia::Mass(mass)).unwrap();
        let (q_ref, b_ref) = explicit_q_b(&t, &(DMatrix::identity(m, m) * mass));
        assert!(rel_diff(&q, &q_ref) < 1e-9);
        assert!((&b - &b_ref).norm() <= 1e-9 * b_ref.norm());
    }
}

#[test]
fn torque_q_f_plus_b_produces_the_wrench_f_in_forward_dynamics() {
    // Arm + payload: (M + JᵀM_pJ) q̈ = τ − (C + G) − JᵀM_p(J̇q̇ − a_grav), then
    // F = M_p(J q̈ + J̇q̇ − a_grav) must be the wrench τ = Q F + b was built for.
    let mut rng = Rng::new(11);
    for (m, n) in [(2, 2), (2, 5), (3, 6), (6, 7)] {
        let t = rng.arm_moving(m, n, 0.5);
        let mp = payload_matrix(&mut rng, m);
        let (q, b) = q_matrix(&t, &PayloadInertia::Matrix(mp.clone())).unwrap();
        let j = &t.jacobian;
        for _ in 0..5 {
            let f = rng.normal_vector(m) * 3.0;
            let tau = &q * &f + &b;
            let lhs = &t.mass_matrix + j.transpose() * &mp * j;
            let rhs = &tau - &t.bias - j.transpose() * &mp * (&t.jdot_qdot - &t.gravity);
            let qdd = lhs.lu().solve(&rhs).unwrap();
            let f_back = &mp * (j * &qdd + &t.jdot_qdot - &t.gravity);
            assert!((&f_back - &f).norm() <= 1e-8 * (1.0 + f.norm()), "m={m} n={n}");
        }
    }
}

#[test]
fn ime_boundary_uses_exactly_the_torque_limits() {
    // F on the boundary (center + length·d) needs ‖L⁻¹(Q F + b)‖ = 1 with the explicit Q, b.
    let mut rng = Rng::new(12);
    for (m, n) in [(2, 2), (2, 4), (3, 5), (6, 6)] {
        let t = rng.arm_moving(m, n, 0.2);
        let mass = 2.0;
        let e = ime(&t, &PayloadInertia::Mass(mass), ImeVariant::Paper).unwrap();
        let (q, b) = explicit_q_b(&t, &(DMatrix::identity(m, m) * mass));
        let a = normalize(&t.torque_limits, &q);
        let c = b.component_div(&t.torque_limits);
        for _ in 0..20 {
            let d = rng.unit_vector(m);
            let f = e.center() + &d * e.length_along(&d).unwrap();
            let tau_norm = (&a * &f + &c).norm();
            assert!((tau_norm - 1.0).abs() < 1e-9, "m={m} n={n}: ‖L⁻¹τ‖ = {tau_norm}");
        }
    }
}

#[test]
fn matrix_payload_m_identity_equals_mass_payload() {
    let mut rng = Rng::new(13);
    let t = rng.arm_moving(3, 5, 0.2);
    for variant in [ImeVariant::Paper, ImeVariant::TorqueOptimal] {
        let by_mass = ime(&t, &PayloadInertia::Mass(4.0), variant).unwrap();
        let by_matrix = ime(&t, &PayloadInertia::Matrix(DMatrix::identity(3, 3) * 4.0), variant).unwrap();
        assert!(rel_diff(&by_mass.shape(), &by_matrix.shape()) < 1e-12);
        assert!((by_mass.center() - by_matrix.center()).norm() < 1e-10);
        assert!((by_mass.index().unwrap() - by_matrix.index().unwrap()).abs() < 1e-10 * by_mass.index().unwrap());
    }
}

#[test]
fn impedance_index_is_the_square_root_of_det_qtq() {
    let mut rng = Rng::new(14);
    for (m, n) in [(1, 1), (1, 3), (2, 2), (2, 6), (3, 4), (6, 6), (6, 8)] {
        let t = rng.arm_moving(m, n, 0.1);
        let mp = payload_matrix(&mut rng, m);
        let payload = PayloadInertia::Matrix(mp.clone());
        let (q, _) = q_matrix(&t, &payload).unwrap();
        let w = impedance_index(&q).unwrap();
        let expected = (q.transpose() * &q).determinant().sqrt();
        assert!((w - expected).abs() <= 1e-9 * expected, "m={m} n={n}: {w} vs {expected}");
        let e = ime(&t, &payload, ImeVariant::Paper).unwrap();
        assert!((e.index().unwrap() - expected).abs() <= 1e-9 * expected);
    }
    // Fewer rows than columns: σ_{N+1..M} = 0.
    assert_eq!(impedance_index(&rng.normal_matrix(2, 3)).unwrap(), 0.0);
}

#[test]
fn ime_volume_is_inversely_proportional_to_the_index() {
    // The paper says "proportional" (docs/theory.md lists it among its typos); with equal limits τ, volume = V_M (1 − r²)^{M/2} τ^M / w.
    let mut rng = Rng::new(15);
    let mut t = rng.arm_at_rest(2, 2);
    t.torque_limits = DVector::from_element(2, 7.0);
    let e = ime(&t, &PayloadInertia::Mass(1.5), ImeVariant::Paper).unwrap();
    let expected = std::f64::consts::PI * 49.0 / e.index().unwrap();
    assert!((e.volume() - expected).abs() < 1e-10 * expected);
}

#[test]
fn large_bias_on_a_redundant_arm_empties_the_paper_ime_without_nan() {
    let mut rng = Rng::new(16);
    let mut t = rng.arm_at_rest(2, 4);
    t.bias = DVector::from_fn(4, |i, _| 50.0 * t.torque_limits[i] * if i % 2 == 0 { 1.0 } else { -1.0 });
    t.gravity = DVector::from_vec(vec![0.0, -9.81 * 100.0]);
    let e = ime(&t, &PayloadInertia::Mass(1.0), ImeVariant::Paper).unwrap();
    // Independent residual: the part of L⁻¹b outside range(L⁻¹Q), by the normal equations.
    let (q, b) = explicit_q_b(&t, &DMatrix::identity(2, 2));
    let a = normalize(&t.torque_limits, &q);
    let c = b.component_div(&t.torque_limits);
    let r2 = common::torque_norm_sq(&a, &c, &common::normal_equations_center(&a, &c));
    assert!(r2 >= 1.0);
    assert!(e.is_empty());
    assert!((e.residual_sq() - r2).abs() <= 1e-9 * r2);
    let all = e.center().iter().chain(e.semi_axes().iter()).chain(e.axes().iter());
    assert!(all.clone().all(|x| !x.is_nan()));
    assert!(e.semi_axes().iter().all(|&s| s == 0.0));
    assert!(!e.index().unwrap().is_nan());
    assert_eq!(e.length_along(&DVector::from_vec(vec![0.0, 1.0])).unwrap(), 0.0);
    assert_eq!(e.volume(), 0.0);
}
