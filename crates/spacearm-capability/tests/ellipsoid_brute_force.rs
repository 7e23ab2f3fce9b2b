//! `Ellipsoid::from_torque_map` against brute force: bisection on ‖A F + c‖ ≤ 1 along rays,
//! normal equations, determinants and eigenvalues computed independently.

mod common;

use common::{bisect_boundary, normal_equations_center, torque_norm_sq};
use nalgebra::{DMatrix, DVector};
use spacearm_capability::{Ellipsoid, Reach};
use spacearm_testutil::Rng;

/// A random full-column-rank (A, c) with ‖c‖ = `c_norm`.
fn random_map(rng: &mut Rng, n: usize, m: usize, c_norm: f64) -> (DMatrix<f64>, DVector<f64>) {
    let a = rng.normal_matrix(n, m);
    let c = rng.unit_vector(n) * c_norm;
    (a, c)
}

fn shapes() -> Vec<(usize, usize)> {
    let mut v = Vec::new();
    for m in 1..=6 {
        for extra in 0..=3 {
            v.push((m + extra, m));
        }
    }
    v
}

#[test]
fn length_along_matches_bisection_from_the_center() {
    let mut rng = Rng::new(1);
    for (n, m) in shapes() {
        let (a, c) = random_map(&mut rng, n, m, 0.7);
        let e = Ellipsoid::from_torque_map(&a, &c).unwrap();
        assert!(!e.is_empty());
        let f0 = e.center().clone();
        for _ in 0..40 {
            let d = rng.unit_vector(m);
            let brute = bisect_boundary(|t| torque_norm_sq(&a, &c, &(&f0 + &d * t)));
            let got = e.length_along(&(&d * 3.7)).unwrap(); // not normalized on purpose
            assert!((got - brute).abs() <= 1e-9 * brute, "n={n} m={m}: length {got} vs bisection {brute}");
        }
    }
}

#[test]
fn reach_along_matches_bisection_from_the_origin() {
    let mut rng = Rng::new(2);
    for (n, m) in shapes() {
        let (a, c) = random_map(&mut rng, n, m, 0.9); // ‖c‖ < 1: origin inside
        let e = Ellipsoid::from_torque_map(&a, &c).unwrap();
        for _ in 0..40 {
            let d = rng.unit_vector(m);
            let brute = bisect_boundary(|t| torque_norm_sq(&a, &c, &(&d * t)));
            let Reach::Feasible(got) = e.reach_along(&d).unwrap() else {
                panic!("origin reported outside although ‖c‖ < 1");
            };
            assert!((got - brute).abs() <= 1e-9 * brute, "n={n} m={m}: reach {got} vs bisection {brute}");
        }
    }
}

#[test]
fn reach_reports_origin_outside() {
    let mut rng = Rng::new(3);
    // Square A: r² = 0, so the set is non-empty even though ‖c‖ = 2 puts the origin outside.
    let (a, c) = random_map(&mut rng, 3, 3, 2.0);
    let e = Ellipsoid::from_torque_map(&a, &c).unwrap();
    assert!(!e.is_empty());
    assert!(torque_norm_sq(&a, &c, &DVector::zeros(3)) > 1.0);
    assert!(!e.contains(&DVector::zeros(3)).unwrap());
    for _ in 0..10 {
        let d = rng.unit_vector(3);
        assert_eq!(e.reach_along(&d).unwrap(), Reach::OriginOutside);
        assert_eq!(e.reach_along(&d).unwrap().value(), 0.0);
    }
}

#[test]
fn center_and_residual_match_the_normal_equations() {
    let mut rng = Rng::new(4);
    for (n, m) in shapes() {
        let (a, c) = random_map(&mut rng, n, m, 0.8);
        let e = Ellipsoid::from_torque_map(&a, &c).unwrap();
        let f0 = normal_equations_center(&a, &c);
        assert!((e.center() - &f0).norm() <= 1e-8 * (1.0 + f0.norm()), "n={n} m={m}");
        let r2 = torque_norm_sq(&a, &c, &f0);
        assert!((e.residual_sq() - r2).abs() <= 1e-10, "n={n} m={m}");
        if n == m {
            assert!(e.residual_sq() < 1e-20);
        }
    }
}

#[test]
fn semi_axes_match_eigenvalues_and_bound_every_length() {
    let mut rng = Rng::new(5);
    for (n, m) in shapes() {
        let (a, c) = random_map(&mut rng, n, m, 0.6);
        let e = Ellipsoid::from_torque_map(&a, &c).unwrap();
        let r2 = torque_norm_sq(&a, &c, &normal_equations_center(&a, &c));
        // Independent: symmetric eigenvalues of AᵀA, sorted ascending → semi-axes descending.
        let mut lambda: Vec<f64> = (a.transpose() * &a).symmetric_eigen().eigenvalues.iter().copied().collect();
        lambda.sort_by(|x, y| x.partial_cmp(y).unwrap());
        for (k, l) in lambda.iter().enumerate() {
            let expected = ((1.0 - r2) / l).sqrt();
            let got = e.semi_axes()[k];
            assert!((got - expected).abs() <= 1e-7 * expected, "n={n} m={m} k={k}: {got} vs {expected}");
        }
        // Axes: orthonormal, and the length along each is its semi-axis (checked by bisection).
        let v = e.axes();
        assert!((v.transpose() * v - DMatrix::identity(m, m)).norm() < 1e-12);
        for k in 0..m {
            let d = v.column(k).into_owned();
            let brute = bisect_boundary(|t| torque_norm_sq(&a, &c, &(e.center() + &d * t)));
            assert!((brute - e.semi_axes()[k]).abs() <= 1e-9 * brute);
        }
        // Every sampled length lies between the smallest and the largest semi-axis.
        let (lo, hi) = (e.semi_axes()[m - 1], e.semi_axes()[0]);
        for _ in 0..100 {
            let len = e.length_along(&rng.unit_vector(m)).unwrap();
            assert!(len >= lo * (1.0 - 1e-12) && len <= hi * (1.0 + 1e-12));
        }
        // Sorted descending.
        assert!(e.semi_axes().as_slice().windows(2).all(|w| w[0] >= w[1]));
    }
}

#[test]
fn contains_agrees_with_the_definition() {
    let mut rng = Rng::new(6);
    for (n, m) in shapes() {
        let (a, c) = random_map(&mut rng, n, m, 0.5);
        let e = Ellipsoid::from_torque_map(&a, &c).unwrap();
        let scale = e.semi_axes()[0];
        for _ in 0..200 {
            let f = e.center() + rng.normal_vector(m) * (0.6 * scale);
            let value = torque_norm_sq(&a, &c, &f);
            if (value - 1.0).abs() > 1e-9 {
                assert_eq!(e.contains(&f).unwrap(), value <= 1.0, "n={n} m={m} value={value}");
            }
        }
    }
}

#[test]
fn volume_matches_the_determinant_formula() {
    let mut rng = Rng::new(7);
    let unit_ball = [2.0, std::f64::consts::PI, 4.0 / 3.0 * std::f64::consts::PI];
    for (n, m) in shapes().into_iter().filter(|&(_, m)| m <= 3) {
        let (a, c) = random_map(&mut rng, n, m, 0.5);
        let e = Ellipsoid::from_torque_map(&a, &c).unwrap();
        let r2 = torque_norm_sq(&a, &c, &normal_equations_center(&a, &c));
        let det = (a.transpose() * &a).determinant();
        let expected = unit_ball[m - 1] * (1.0 - r2).powf(m as f64 / 2.0) / det.sqrt();
        assert!((e.volume() - expected).abs() <= 1e-9 * expected, "n={n} m={m}");
    }
}

#[test]
fn empty_when_the_residual_reaches_one() {
    // A (3×2) with c orthogonal to range(A), ‖c‖ = 1.5: r² = 2.25.
    let a = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 2.0, 0.0, 0.0]);
    let c = DVector::from_vec(vec![0.3, -0.2, 1.5]);
    let e = Ellipsoid::from_torque_map(&a, &c).unwrap();
    assert!(e.is_empty());
    assert!((e.residual_sq() - 2.25).abs() < 1e-14);
    assert!(e.semi_axes().iter().all(|&s| s == 0.0));
    assert!(e.center().iter().chain(e.axes().iter()).all(|x| x.is_finite()));
    assert!((e.center() - DVector::from_vec(vec![-0.3, 0.1])).norm() < 1e-14);
    let d = DVector::from_vec(vec![1.0, 1.0]);
    assert_eq!(e.length_along(&d).unwrap(), 0.0);
    assert_eq!(e.reach_along(&d).unwrap(), Reach::OriginOutside);
    assert!(!e.contains(e.center()).unwrap());
    assert_eq!(e.volume(), 0.0);
}

#[test]
fn rank_deficient_map_is_unbounded_along_its_null_space() {
    let mut rng = Rng::new(8);
    for (n, m) in [(4, 3), (2, 3), (5, 4), (1, 2)] {
        // A = X Yᵀ with Y (m×(m−1)): null space of A is the orthogonal complement of range(Y).
        let k = (m - 1).min(n);
        let x = rng.normal_matrix(n, k);
        let y = rng.normal_matrix(m, k);
        let a = &x * y.transpose();
        let c = rng.unit_vector(n) * 0.5;
        let e = Ellipsoid::from_torque_map(&a, &c).unwrap();
        assert!(!e.is_bounded());
        let infinite = e.semi_axes().iter().filter(|s| s.is_infinite()).count();
        assert_eq!(infinite, m - k, "n={n} m={m}");
        assert!(e.semi_axes().iter().take(m - k).all(|s| s.is_infinite()));
        assert!(e.semi_axes().iter().skip(m - k).all(|s| s.is_finite() && *s > 0.0));
        assert_eq!(e.volume(), f64::INFINITY);

        // A null direction, by projecting a random vector off range(Y) (Gram–Schmidt via QR of Y
        // computed with normal equations).
        let w = rng.normal_vector(m);
        let yty = y.transpose() * &y;
        let null = &w - &y * yty.lu().solve(&(y.transpose() * &w)).unwrap();
        assert!((&a * &null).norm() < 1e-10 * null.norm());
        assert_eq!(e.length_along(&null).unwrap(), f64::INFINITY);
        assert_eq!(e.reach_along(&null).unwrap(), Reach::Feasible(f64::INFINITY));

        // Directions with a range component: finite and equal to bisection from the center.
        for _ in 0..20 {
            let d = rng.unit_vector(m);
            let brute = bisect_boundary(|t| torque_norm_sq(&a, &c, &(e.center() + &d * t)));
            let got = e.length_along(&d).unwrap();
            assert!(got.is_finite());
            assert!((got - brute).abs() <= 1e-8 * brute, "n={n} m={m}: {got} vs {brute}");
        }
    }
}
