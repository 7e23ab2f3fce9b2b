//! docs/theory.md §2.2: the IME tends to the DME as the payload mass → 0 and to the MFE as it → ∞; the DME
//! and MFE against their closed forms.

mod common;

use common::{RandomArm, explicit_m_jdagger, normalize, rel_diff};
use nalgebra::{DMatrix, DVector};
use spacearm_capability::{Ellipsoid, ImeTerms, ImeVariant, PayloadInertia, dme, ime, mfe};
use spacearm_testutil::Rng;

/// max over directions of |len_a(d)·scale − len_b(d)| / len_b(d).
fn max_length_error(a: &Ellipsoid, scale: f64, b: &Ellipsoid, dirs: &[DVector<f64>]) -> f64 {
    dirs.iter()
        .map(|d| {
            let la = a.length_along(d).unwrap() * scale;
            let lb = b.length_along(d).unwrap();
            (la - lb).abs() / lb
        })
        .fold(0.0, f64::max)
}

fn directions(rng: &mut Rng, m: usize, count: usize) -> Vec<DVector<f64>> {
    (0..count).map(|_| rng.unit_vector(m)).collect()
}

/// Checks a sequence of errors over mass decades: strictly decreasing, converging linearly in
/// the mass ratio (the last steps each gain about a factor 10, so there is no offset left), and
/// below `final_tol` at the end.
fn assert_converges(errors: &[f64], final_tol: f64, what: &str) {
    assert!(errors.windows(2).all(|w| w[1] < w[0]), "{what}: not decreasing: {errors:?}");
    let last = errors.len() - 1;
    for k in last - 2..last {
        let ratio = errors[k + 1] / errors[k];
        assert!(ratio < 0.15, "{what}: slow convergence ({ratio}) in {errors:?}");
    }
    assert!(errors[last] < final_tol, "{what}: final error {} in {errors:?}", errors[last]);
}

#[test]
fn ime_tends_to_dme_as_payload_mass_vanishes() {
    let mut rng = Rng::new(20);
    for (m, n) in [(2, 2), (2, 4), (3, 3), (3, 6), (6, 7)] {
        let t = rng.arm_moving(m, n, 0.2);
        let dirs = directions(&mut rng, m, 30);
        for variant in [ImeVariant::Paper, ImeVariant::TorqueOptimal] {
            let d = dme(&t, variant).unwrap();
            let (mut lengths, mut centers, mut residuals, mut indices) = (vec![], vec![], vec![], vec![]);
            for k in 3..=9 {
                let mass = 10f64.powi(-k);
                let e = ime(&t, &PayloadInertia::Mass(mass), variant).unwrap();
                // F = m (ẍ − a_grav): lengths scale by 1/m, the center maps to F₀/m + a_grav.
                lengths.push(max_length_error(&e, 1.0 / mass, &d, &dirs));
                let center = e.center() / mass + &t.gravity;
                centers.push((&center - d.center()).norm() / (1.0 + d.center().norm()));
                residuals.push((e.residual_sq() - d.residual_sq()).abs());
                // Index: w(Q)·m^M → w(M J†).
                let w = e.index().unwrap() * mass.powi(m as i32);
                indices.push((w - d.index().unwrap()).abs() / d.index().unwrap());
            }
            let what = format!("{variant:?} m={m} n={n}");
            assert_converges(&lengths, 1e-5, &format!("{what} lengths"));
            assert_converges(&centers, 1e-5, &format!("{what} centers"));
            assert_converges(&indices, 1e-5, &format!("{what} index"));
            // range(L⁻¹Q) = range(L⁻¹Jᵀ) for every mass and the bias difference L⁻¹JᵀΛa_grav lies
            // in it, so r² does not depend on the payload mass at all.
            assert!(residuals.iter().all(|&r| r < 1e-12), "{what}: {residuals:?}");
            if n > m && variant == ImeVariant::Paper {
                assert!(d.residual_sq() > 1e-6, "{what}: the test should exercise r² > 0");
            }
        }
    }
}

#[test]
fn ime_tends_to_mfe_as_payload_mass_grows() {
    let mut rng = Rng::new(21);
    for (m, n) in [(2, 2), (2, 5), (3, 3), (3, 4), (6, 6)] {
        let t = rng.arm_at_rest(m, n); // b = 0: Eq. 21
        let dirs = directions(&mut rng, m, 30);
        let f = mfe(&t.jacobian, &t.torque_limits, &DVector::zeros(n)).unwrap();
        let (mut lengths, mut shapes, mut indices) = (vec![], vec![], vec![]);
        for k in 2..=9 {
            let mass = 10f64.powi(k);
            let e = ime(&t, &PayloadInertia::Mass(mass), ImeVariant::Paper).unwrap();
            assert!(e.center().norm() < 1e-12);
            lengths.push(max_length_error(&e, 1.0, &f, &dirs));
            shapes.push(rel_diff(&e.shape(), &f.shape()));
            let w_jt = f.index().unwrap();
            indices.push((e.index().unwrap() - w_jt).abs() / w_jt);
        }
        let what = format!("m={m} n={n}");
        assert_converges(&lengths, 1e-5, &format!("{what} lengths"));
        assert_converges(&shapes, 1e-5, &format!("{what} shapes"));
        assert_converges(&indices, 1e-5, &format!("{what} index"));
    }
}

#[test]
fn torque_optimal_ime_with_a_heavy_payload_still_contains_the_mfe() {
    // For N > M the null-space motion can redistribute torque even when the hand cannot move,
    // so the torque-optimal limit is larger than the static MFE (not equal to it).
    let mut rng = Rng::new(22);
    let t = rng.arm_at_rest(2, 4);
    let f = mfe(&t.jacobian, &t.torque_limits, &DVector::zeros(4)).unwrap();
    let e = ime(&t, &PayloadInertia::Mass(1e6), ImeVariant::TorqueOptimal).unwrap();
    for d in directions(&mut rng, 2, 50) {
        assert!(e.length_along(&d).unwrap() >= f.length_along(&d).unwrap() * (1.0 - 1e-5));
    }
}

#[test]
fn dme_matches_yoshikawa_closed_form_for_a_square_jacobian() {
    // ‖L⁻¹ M J⁻¹ (ẍ − ẍ_bias)‖ ≤ 1, ẍ_bias = J̇q̇ − J M⁻¹ (C + G).
    let mut rng = Rng::new(23);
    for m in 1..=6 {
        let t = rng.arm_moving(m, m, 0.3);
        let e = dme(&t, ImeVariant::Paper).unwrap();
        let j_inv = t.jacobian.clone().try_inverse().unwrap();
        let a = normalize(&t.torque_limits, &(&t.mass_matrix * &j_inv));
        let m_inv = t.mass_matrix.clone().try_inverse().unwrap();
        let center = &t.jdot_qdot - &t.jacobian * &m_inv * &t.bias;
        assert!(rel_diff(&e.shape(), &(a.transpose() * &a)) < 1e-9, "m={m}");
        assert!((e.center() - &center).norm() <= 1e-9 * (1.0 + center.norm()), "m={m}");
        assert!(e.residual_sq() < 1e-18);
    }
}

#[test]
fn dme_boundary_accelerations_use_exactly_the_torque_limits() {
    let mut rng = Rng::new(24);
    for (m, n) in [(2, 4), (3, 5), (6, 8)] {
        let t = rng.arm_moving(m, n, 0.2);
        let e = dme(&t, ImeVariant::Paper).unwrap();
        let m_jd = explicit_m_jdagger(&t);
        for _ in 0..20 {
            let d = rng.unit_vector(m);
            let xdd = e.center() + &d * e.length_along(&d).unwrap();
            let tau = &m_jd * (&xdd - &t.jdot_qdot) + &t.bias; // Eq. 19
            let norm = tau.component_div(&t.torque_limits).norm();
            assert!((norm - 1.0).abs() < 1e-9, "m={m} n={n}: {norm}");
        }
    }
}

#[test]
fn mfe_is_eq21_at_rest_and_shifts_with_a_bias() {
    let mut rng = Rng::new(25);
    for (m, n) in [(2, 2), (2, 3), (3, 6), (6, 6)] {
        let t = rng.arm_at_rest(m, n);
        let j = &t.jacobian;
        let e = mfe(j, &t.torque_limits, &DVector::zeros(n)).unwrap();
        let l_inv2 = DMatrix::from_diagonal(&t.torque_limits.map(|x| 1.0 / (x * x)));
        let shape = j * &l_inv2 * j.transpose(); // Eq. 21
        assert!(rel_diff(&e.shape(), &shape) < 1e-10);
        assert!(e.center().norm() == 0.0 && e.residual_sq() == 0.0);

        // With a static bias τ_g the center solves the weighted least squares
        // min ‖L⁻¹(JᵀF + τ_g)‖: F₀ = −(J L⁻² Jᵀ)⁻¹ J L⁻² τ_g.
        let tau_g = DVector::from_fn(n, |i, _| 0.2 * t.torque_limits[i] * rng.range(-1.0, 1.0));
        let e = mfe(j, &t.torque_limits, &tau_g).unwrap();
        let center = -shape.clone().lu().solve(&(j * &l_inv2 * &tau_g)).unwrap();
        assert!((e.center() - &center).norm() <= 1e-9 * (1.0 + center.norm()));
    }
}

#[test]
fn mfe_at_a_singular_posture_is_unbounded_along_the_singular_direction() {
    // Straight 2R arm along x: J's x-row vanishes, so pushing along x costs no torque.
    let j = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 2.0, 1.0]);
    let limits = DVector::from_element(2, 10.0);
    let e = mfe(&j, &limits, &DVector::zeros(2)).unwrap();
    assert!(e.semi_axes()[0].is_infinite() && e.semi_axes()[1].is_finite());
    let along_x = DVector::from_vec(vec![1.0, 0.0]);
    assert_eq!(e.length_along(&along_x).unwrap(), f64::INFINITY);
    // Along z: ‖L⁻¹Jᵀ e_z‖ = ‖[2, 1]‖/10.
    let along_z = DVector::from_vec(vec![0.0, 1.0]);
    let expected = 10.0 / 5f64.sqrt();
    assert!((e.length_along(&along_z).unwrap() - expected).abs() < 1e-12);
    assert_eq!(e.index(), Some(0.0));

    // …while the IME refuses: Λ does not exist there.
    let t = ImeTerms::at_rest(j, DMatrix::identity(2, 2), limits);
    assert!(ime(&t, &PayloadInertia::Mass(1.0), ImeVariant::Paper).is_err());
}
