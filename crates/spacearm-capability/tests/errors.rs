//! Bad inputs give the specific error, with a message naming the argument; nothing panics and
//! nothing returns NaN as a success.

mod common;

use common::RandomArm;
use nalgebra::{DMatrix, DVector};
use spacearm_capability::{CapabilityError, Ellipsoid, ImeTerms, ImeVariant, PayloadInertia, dme, ime, impedance_index, mfe, q_matrix};
use spacearm_testutil::Rng;

fn good() -> ImeTerms {
    let mut rng = Rng::new(40);
    rng.arm_moving(2, 3, 0.1)
}

fn unit_mass() -> PayloadInertia {
    PayloadInertia::Mass(1.0)
}

/// Runs every entry point taking `ImeTerms` and returns their errors (all must fail).
fn all_errors(t: &ImeTerms, payload: &PayloadInertia) -> Vec<CapabilityError> {
    vec![ime(t, payload, ImeVariant::Paper).unwrap_err(), ime(t, payload, ImeVariant::TorqueOptimal).unwrap_err(), q_matrix(t, payload).unwrap_err()]
}

fn assert_all(t: &ImeTerms, expected: &CapabilityError, message: &str) {
    for err in all_errors(t, &unit_mass()) {
        assert_eq!(&err, expected);
        assert_eq!(err.to_string(), message);
    }
}

#[test]
fn good_terms_are_accepted() {
    let t = good();
    assert!(ime(&t, &unit_mass(), ImeVariant::Paper).is_ok());
    assert!(dme(&t, ImeVariant::TorqueOptimal).is_ok());
}

#[test]
fn wrong_shapes_name_the_argument_and_the_expected_shape() {
    let mut t = good();
    t.mass_matrix = DMatrix::identity(2, 2);
    assert_all(
        &t,
        &CapabilityError::Shape { argument: "mass_matrix", found: "2×2".into(), expected: "3×3 (N×N, N = 3 joints from the jacobian's columns)".into() },
        "mass_matrix is 2×2 but must be 3×3 (N×N, N = 3 joints from the jacobian's columns)",
    );

    let mut t = good();
    t.jdot_qdot = DVector::zeros(3);
    let err = ime(&t, &unit_mass(), ImeVariant::Paper).unwrap_err();
    assert_eq!(
        err.to_string(),
        "jdot_qdot is of length 3 but must be of length 2 (one per task axis, M = 2 from the \
         jacobian's rows)"
    );
    assert!(dme(&t, ImeVariant::Paper).is_err());

    for field in ["bias", "gravity", "torque_limits"] {
        let mut t = good();
        match field {
            "bias" => t.bias = DVector::zeros(2),
            "gravity" => t.gravity = DVector::zeros(1),
            _ => t.torque_limits = DVector::from_element(4, 1.0),
        }
        for err in all_errors(&t, &unit_mass()) {
            assert!(matches!(err, CapabilityError::Shape { argument, .. } if argument == field), "{field}: {err}");
        }
    }

    let mut t = good();
    t.jacobian = DMatrix::zeros(0, 3);
    assert!(matches!(ime(&t, &unit_mass(), ImeVariant::Paper), Err(CapabilityError::Shape { argument: "jacobian", .. })));

    let err = ime(&good(), &PayloadInertia::Matrix(DMatrix::identity(3, 3)), ImeVariant::Paper).unwrap_err();
    assert_eq!(err.to_string(), "payload is 3×3 but must be 2×2 (M×M, M = 2 task axes)");
}

#[test]
fn non_finite_entries_are_named_by_argument_and_position() {
    let mut t = good();
    t.jacobian[(1, 2)] = f64::NAN;
    let err = ime(&t, &unit_mass(), ImeVariant::Paper).unwrap_err();
    assert_eq!(err.to_string(), "jacobian has a non-finite entry NaN at row 1, column 2");

    let mut t = good();
    t.bias[1] = f64::INFINITY;
    assert_all(
        &t,
        &CapabilityError::NonFinite { argument: "bias", position: "index 1".into(), value: f64::INFINITY },
        "bias has a non-finite entry inf at index 1",
    );

    let mut t = good();
    t.mass_matrix[(0, 0)] = f64::NEG_INFINITY;
    assert!(matches!(dme(&t, ImeVariant::Paper), Err(CapabilityError::NonFinite { argument: "mass_matrix", .. })));

    let mut t = good();
    t.gravity[0] = f64::NAN;
    assert!(matches!(ime(&t, &unit_mass(), ImeVariant::Paper), Err(CapabilityError::NonFinite { argument: "gravity", .. })));
}

#[test]
fn torque_limits_must_be_finite_and_positive() {
    for bad in [0.0, -3.0, f64::NAN, f64::INFINITY] {
        let mut t = good();
        t.torque_limits[2] = bad;
        for err in all_errors(&t, &unit_mass()) {
            assert!(matches!(err, CapabilityError::TorqueLimit { joint: 2, .. }), "{err}");
        }
        let err = mfe(&t.jacobian, &t.torque_limits, &DVector::zeros(3)).unwrap_err();
        assert!(matches!(err, CapabilityError::TorqueLimit { joint: 2, .. }));
    }
    let mut t = good();
    t.torque_limits[2] = 0.0;
    let err = ime(&t, &unit_mass(), ImeVariant::Paper).unwrap_err();
    assert_eq!(err.to_string(), "torque limit of joint 2 is 0 (must be finite and > 0)");
}

#[test]
fn mass_matrix_must_be_symmetric_positive_definite() {
    let mut t = good();
    t.mass_matrix = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    assert_all(&t, &CapabilityError::NotPositiveDefinite { argument: "mass_matrix" }, "mass_matrix is not positive definite");
    assert!(matches!(dme(&t, ImeVariant::Paper), Err(CapabilityError::NotPositiveDefinite { argument: "mass_matrix" })));

    // Positive semidefinite (singular) is not enough.
    t.mass_matrix = DMatrix::from_row_slice(3, 3, &[1.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    assert!(matches!(ime(&t, &unit_mass(), ImeVariant::Paper), Err(CapabilityError::NotPositiveDefinite { .. })));

    t.mass_matrix = DMatrix::identity(3, 3);
    t.mass_matrix[(0, 1)] = 0.1;
    assert!(matches!(ime(&t, &unit_mass(), ImeVariant::Paper), Err(CapabilityError::NotSymmetric { argument: "mass_matrix", .. })));
}

#[test]
fn payload_must_be_physical() {
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let err = ime(&good(), &PayloadInertia::Mass(bad), ImeVariant::Paper).unwrap_err();
        assert!(matches!(err, CapabilityError::PayloadMass { .. }));
    }
    let err = q_matrix(&good(), &PayloadInertia::Mass(-1.0)).unwrap_err();
    assert_eq!(err.to_string(), "payload mass must be > 0 and finite, got -1");

    let indefinite = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
    assert_eq!(ime(&good(), &PayloadInertia::Matrix(indefinite), ImeVariant::Paper).unwrap_err(), CapabilityError::PayloadNotInvertibleOnAxes { axes: None });
}

#[test]
fn singular_jacobians_are_refused() {
    // Straight 2R leg (knee angle 0): the Jacobian loses rank.
    let j = common::leg::jacobian(0.4, 0.0);
    let t = ImeTerms::at_rest(j, common::leg::mass_matrix(0.0), DVector::from_element(2, 10.0));
    let expected = CapabilityError::SingularJacobian { rank: 1, task_dim: 2 };
    assert_eq!(ime(&t, &unit_mass(), ImeVariant::Paper).unwrap_err(), expected);
    assert_eq!(dme(&t, ImeVariant::TorqueOptimal).unwrap_err(), expected);
    assert!(expected.to_string().contains("numerical rank 1 but the task has 2 axes"));

    // More task axes than joints.
    let mut rng = Rng::new(41);
    let t = rng.arm_at_rest(3, 2);
    assert_eq!(q_matrix(&t, &unit_mass()).unwrap_err(), CapabilityError::SingularJacobian { rank: 2, task_dim: 3 });
}

#[test]
fn lower_level_functions_validate_too() {
    let a = DMatrix::identity(2, 2);
    assert!(matches!(Ellipsoid::from_torque_map(&a, &DVector::zeros(3)), Err(CapabilityError::Shape { argument: "c", .. })));
    assert!(matches!(Ellipsoid::from_torque_map(&DMatrix::zeros(0, 2), &DVector::zeros(0)), Err(CapabilityError::Shape { argument: "a", .. })));
    let mut bad = a.clone();
    bad[(1, 0)] = f64::NAN;
    assert!(matches!(Ellipsoid::from_torque_map(&bad, &DVector::zeros(2)), Err(CapabilityError::NonFinite { argument: "a", .. })));
    assert!(matches!(impedance_index(&bad), Err(CapabilityError::NonFinite { argument: "q", .. })));
    assert!(matches!(mfe(&a, &DVector::from_element(2, 1.0), &DVector::zeros(3)), Err(CapabilityError::Shape { argument: "bias", .. })));
    let e = Ellipsoid::from_torque_map(&a, &DVector::zeros(2)).unwrap();
    assert!(matches!(e.contains(&DVector::zeros(1)), Err(CapabilityError::Shape { argument: "f", .. })));
    assert!(matches!(e.contains(&DVector::from_element(2, f64::NAN)), Err(CapabilityError::NonFinite { argument: "f", .. })));
}

#[test]
fn extreme_magnitudes_never_panic_or_return_nan() {
    let mut rng = Rng::new(42);
    for scale in [1e-300, 1e-150, 1e150, 1e300] {
        let mut t = rng.arm_moving(2, 4, 0.1);
        t.jacobian *= scale;
        for variant in [ImeVariant::Paper, ImeVariant::TorqueOptimal] {
            for e in [ime(&t, &unit_mass(), variant), dme(&t, variant)].into_iter().flatten() {
                assert!(e.center().iter().all(|x| !x.is_nan()));
                assert!(e.semi_axes().iter().all(|x| !x.is_nan()));
                assert!(!e.residual_sq().is_nan());
                let len = e.length_along(&DVector::from_vec(vec![1.0, 0.0])).unwrap();
                assert!(!len.is_nan());
            }
        }
        let mut t = rng.arm_moving(2, 4, 0.1);
        t.mass_matrix *= scale;
        t.bias *= scale;
        let _ = ime(&t, &PayloadInertia::Mass(scale), ImeVariant::TorqueOptimal);
        let big = rng.normal_matrix(3, 2) * scale;
        if let Ok(e) = Ellipsoid::from_torque_map(&big, &DVector::from_element(3, 0.1)) {
            assert!(e.semi_axes().iter().all(|x| !x.is_nan()));
            let r = e.reach_along(&DVector::from_vec(vec![1.0, 1.0])).unwrap();
            assert!(!r.value().is_nan());
        }
        let _ = impedance_index(&big);
    }
}
