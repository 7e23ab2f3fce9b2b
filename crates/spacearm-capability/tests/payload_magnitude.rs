//! Payload masses over the whole finite range (issue 12): the free-flying IME's `W·S` (Eq. 35)
//! keeps full precision from 1e-6 kg to 1e20 kg (the largest mass accepted), checked against the generic path with `M_p`
//! from the closed form `(W⁻¹ + K⁻¹)⁻¹` on the task axes (docs/theory.md §4.5), and tends to
//! the MFE (`M_p = K`) as the mass grows; a payload with no inertia on a task axis gets its own
//! error whatever its mass.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3};
use spacearm_capability::{CapabilityError, Ellipsoid, ImeVariant, PayloadInertia, Task, TaskAxes, TorqueLimits, free_flying, ime};
use spacearm_dynamics::{ModelData, Payload, free_flying_terms};
use spacearm_model::{Base, ErrorKind};
use spacearm_testutil::sat7_with_hand;

const Q: [f64; 7] = [0.0, -2.3, 0.0, 2.3, 0.0, 0.0, 0.0];
/// From a milligram to `MAX_INERTIA_MAGNITUDE` (1e20 kg), the largest mass spacearm accepts.
const MASSES: [f64; 11] = [1e-6, 1e-3, 1.0, 40.0, 1e3, 1e6, 1e9, 1e12, 1e15, 1e18, 1e20];

/// Largest relative difference of the lengths of `a` and `b` along a fixed set of directions.
fn length_error(a: &Ellipsoid, b: &Ellipsoid) -> f64 {
    let m = a.dim();
    let mut worst = 0.0f64;
    for k in 0..2 * m {
        let d = DVector::from_fn(m, |i, _| if i == k % m { 1.0 } else { 0.1 * (k + i) as f64 - 0.3 });
        let (la, lb) = (a.length_along(&d).unwrap(), b.length_along(&d).unwrap());
        assert!(la.is_finite() && lb.is_finite(), "{la} {lb}");
        worst = worst.max((la - lb).abs() / lb);
    }
    worst
}

/// The independent reference: `ime()` on the free-flying terms with `M_p = ((W⁻¹ + K⁻¹)_tt)⁻¹`,
/// `w_inv` the payload's `W⁻¹` in world axes (a point mass at the hand point: `I/m` on force axes).
fn reference(task: &Task, w_inv: &Matrix6<f64>) -> Ellipsoid {
    let (model, _) = sat7_with_hand(Base::Floating);
    let mut data = model.data();
    let ff = free_flying_terms(&model, &mut data, &Q, task.frame).unwrap();
    let k_inv = ff.k.cholesky().unwrap().inverse();
    let idx = task.axes.indices();
    let block = DMatrix::from_fn(idx.len(), idx.len(), |r, c| w_inv[(idx[r], idx[c])] + k_inv[(idx[r], idx[c])]);
    let mp = block.cholesky().unwrap().inverse();
    let mp = (&mp + mp.transpose()) * 0.5;
    let terms = free_flying::ime_terms(&model, &mut data, &Q, task).unwrap();
    ime(&terms, &PayloadInertia::Matrix(mp), ImeVariant::Paper).unwrap()
}

#[test]
fn point_masses_from_a_milligram_to_1e20_kg_keep_full_precision() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let mut data = model.data();
    let task = Task::new(hand).axes(TaskAxes::LINEAR).torque_limits(TorqueLimits::Given(vec![100.0; 7]));
    for mass in MASSES {
        let got = free_flying::ime_at(&model, &mut data, &Q, &task, &Payload::point_mass(mass).unwrap(), ImeVariant::Paper).unwrap();
        // A point mass at the hand point: W⁻¹ is I/m on the force axes (and not needed elsewhere).
        let w_inv = Matrix6::from_fn(|r, c| if r == c && r < 3 { 1.0 / mass } else { 0.0 });
        let err = length_error(&got, &reference(&task, &w_inv));
        assert!(err < 1e-9, "point mass {mass:e} kg: lengths off by {err:e}");
    }
}

#[test]
fn rigid_payloads_from_a_milligram_to_1e20_kg_keep_full_precision() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let mut data = model.data();
    let task = Task::new(hand).torque_limits(TorqueLimits::Given(vec![100.0; 7]));
    let mfe = free_flying::mfe_at(&model, &mut data, &Q, &task, ImeVariant::Paper).unwrap();
    for mass in MASSES {
        // CoM at the hand point, inertia m·diag(0.04, 0.05, 0.06) kg·m² (hand axes).
        let moments = Vector3::new(0.04, 0.05, 0.06) * mass;
        let p = Payload::new(mass, Vector3::zeros(), Matrix3::from_diagonal(&moments)).unwrap();
        let got = free_flying::ime_at(&model, &mut data, &Q, &task, &p, ImeVariant::Paper).unwrap();
        // W⁻¹ = diag(I/m, R I_h⁻¹ Rᵀ) in world axes (R the hand rotation at Q).
        let r = free_flying_terms(&model, &mut data, &Q, hand).unwrap().hand_rotation;
        let i_inv = r * Matrix3::from_diagonal(&moments.map(|x| 1.0 / x)) * r.transpose();
        let mut w_inv = Matrix6::zeros();
        w_inv.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Matrix3::identity() / mass));
        w_inv.fixed_view_mut::<3, 3>(3, 3).copy_from(&i_inv);
        let err = length_error(&got, &reference(&task, &w_inv));
        assert!(err < 1e-9, "rigid payload {mass:e} kg: lengths off by {err:e}");
        if mass >= 1e15 {
            // W → ∞: the IME is the MFE (M_p = K) to within K/W.
            let to_mfe = length_error(&got, &mfe);
            assert!(to_mfe < 1e-9, "{mass:e} kg: {to_mfe:e} from the MFE");
        }
    }
}

#[test]
fn a_payload_without_inertia_on_a_task_axis_is_named_whatever_its_mass() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let mut data = model.data();
    let axes = TaskAxes::from_names(&["vx", "wy"]).unwrap();
    let task = Task::new(hand).axes(axes).torque_limits(TorqueLimits::Given(vec![100.0; 7]));
    for mass in [1e-6, 1.0, 1e9, 1e20] {
        let err = free_flying::ime_at(&model, &mut data, &Q, &task, &Payload::point_mass(mass).unwrap(), ImeVariant::Paper).unwrap_err();
        assert_eq!(err, CapabilityError::PayloadNotInvertibleOnAxes { axes: Some(axes) }, "{mass:e} kg");
        assert_eq!(err.kind(), ErrorKind::Singular);
        assert!(err.to_string().starts_with("payload: its inertia on the task axes [vx, wy] is not positive definite"), "{err}");
    }
    // The fixed base names the axes too.
    let (fixed, hand) = sat7_with_hand(Base::Fixed);
    let err = spacearm_capability::fixed_base::ime_at(
        &fixed,
        &mut fixed.data(),
        &Q,
        &[0.0; 7],
        &task.clone().torque_limits(TorqueLimits::Given(vec![100.0; 7])),
        &Payload::point_mass(1e20).unwrap(),
        ImeVariant::Paper,
    );
    let _ = hand;
    assert_eq!(err.unwrap_err(), CapabilityError::PayloadNotInvertibleOnAxes { axes: Some(axes) });
}

#[test]
fn a_payload_above_the_largest_mass_is_refused_naming_the_bound() {
    for mass in [1.000001e20, 1e200, f64::MAX] {
        for err in [Payload::point_mass(mass).unwrap_err(), Payload::new(mass, Vector3::zeros(), Matrix3::identity()).unwrap_err()] {
            assert_eq!(err.kind(), ErrorKind::InvalidInput, "{mass:e}: {err}");
            let msg = err.to_string();
            assert!(msg.contains("mass") && msg.contains("1e20") && !msg.contains("point mass"), "{mass:e}: {msg}");
        }
    }
}
