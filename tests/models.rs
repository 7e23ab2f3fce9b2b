//! The built-in models are valid and usable by every algorithm.

use spacearm::capability::ImeVariant;
use spacearm::capability::fixed_base::{Task, TorqueLimits, ime_at};
use spacearm::prelude::*;

#[test]
fn arm_7dof_has_a_positive_definite_mass_matrix_and_an_ime() {
    let model = spacearm::models::arm_7dof(Base::Fixed);
    assert_eq!(model.nq(), 7);
    assert!((model.total_mass() - 170.0).abs() < 1e-12);
    let mut data = model.data();
    let q = [0.1, -0.4, 0.7, 1.1, -0.3, 0.5, 0.2];
    let m = spacearm::dynamics::crba(&model, &mut data, &q).unwrap().clone();
    assert!(m.symmetric_eigenvalues().min() > 1e-3);
    let task = Task::new(model.frame_id("hand").unwrap()).torque_limits(TorqueLimits::FromModel);
    // W = 100·I₆ at the hand: M_p = 100·I on the six axes.
    let payload = spacearm::dynamics::Payload::new(100.0, nalgebra::Vector3::zeros(), nalgebra::Matrix3::identity() * 100.0).unwrap();
    let e = ime_at(&model, &mut data, &q, &[0.0; 7], &task, &payload, ImeVariant::Paper).unwrap();
    assert!(e.semi_axes().iter().all(|s| s.is_finite() && *s > 0.0));
}
