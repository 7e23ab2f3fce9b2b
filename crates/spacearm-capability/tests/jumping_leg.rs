//! docs/theory.md §3, the planar jumping leg (Figs. 3–5) with the closed-form 2R Jacobian and mass matrix:
//! links 1 kg, 1 m uniform rods, 1 kg body at the hip, τ^lim = 10 N·m, task [vx, vz].

mod common;

use common::leg;
use nalgebra::{DMatrix, DVector};
use spacearm_capability::{Ellipsoid, ImeTerms, ImeVariant, PayloadInertia, TaskAxes, dme, ime, mfe};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

const TAU_LIM: f64 = 10.0;
const BODY_MASS: f64 = 1.0;

/// The leg's 6×2 Jacobian (joint axes along −y for angles measured from x toward z), reduced to
/// the task [vx, vz] by `TaskAxes`, as a caller with a spatial Jacobian would.
fn task_jacobian(phi1: f64, phi2: f64) -> DMatrix<f64> {
    let planar = leg::jacobian(phi1, phi2);
    let mut j6 = DMatrix::zeros(6, 2);
    j6.row_mut(0).copy_from(&planar.row(0));
    j6.row_mut(2).copy_from(&planar.row(1));
    j6.row_mut(4).fill(-1.0); // ωy
    TaskAxes::from_names(&["vx", "vz"]).unwrap().select_rows(&j6).unwrap()
}

fn terms_at_rest(phi1: f64, phi2: f64) -> ImeTerms {
    ImeTerms::at_rest(task_jacobian(phi1, phi2), leg::mass_matrix(phi2), DVector::from_element(2, TAU_LIM))
}

fn leg_ime(phi1: f64, phi2: f64) -> Ellipsoid {
    ime(&terms_at_rest(phi1, phi2), &PayloadInertia::Mass(BODY_MASS), ImeVariant::Paper).unwrap()
}

fn up() -> DVector<f64> {
    DVector::from_vec(vec![0.0, 1.0])
}

/// φ₁ grid for the Fig. 4–5 sweep, with the foot under the hip (φ₂ = π − 2φ₁).
fn sweep() -> Vec<f64> {
    (0..=2900).map(|k| 0.05 + 0.0005 * k as f64).collect() // 0.05 ..= 1.5
}

#[test]
fn closed_form_jacobian_matches_finite_differences_of_the_hip() {
    let (phi1, phi2, h) = (0.7, 1.1, 1e-6);
    let j = task_jacobian(phi1, phi2);
    let p = |a: f64, b: f64| leg::hip(a, b);
    for (col, (da, db)) in [(h, 0.0), (0.0, h)].into_iter().enumerate() {
        let plus = p(phi1 + da, phi2 + db);
        let minus = p(phi1 - da, phi2 - db);
        for row in 0..2 {
            let fd = (plus[row] - minus[row]) / (2.0 * h);
            assert!((j[(row, col)] - fd).abs() < 1e-8);
        }
    }
    // Foot under the hip along the sweep.
    assert!(leg::hip(0.9, PI - 1.8)[0].abs() < 1e-15);
}

#[test]
fn fig4_ime_length_along_z_has_a_single_interior_peak_near_0_95() {
    let phis = sweep();
    let lengths: Vec<f64> = phis.iter().map(|&p| leg_ime(p, PI - 2.0 * p).length_along(&up()).unwrap()).collect();
    let peak = (0..lengths.len()).max_by(|&a, &b| lengths[a].partial_cmp(&lengths[b]).unwrap()).unwrap();
    assert!(peak > 0 && peak < lengths.len() - 1, "peak at the boundary");
    assert!((phis[peak] - 0.95).abs() < 0.01, "peak at φ₁ = {}", phis[peak]);
    // Single peak: strictly increasing before it, strictly decreasing after.
    assert!(lengths[..=peak].windows(2).all(|w| w[1] > w[0]));
    assert!(lengths[peak..].windows(2).all(|w| w[1] < w[0]));
}

#[test]
fn fig5_dme_length_along_z_decreases_monotonically() {
    let lengths: Vec<f64> = sweep().iter().map(|&p| dme(&terms_at_rest(p, PI - 2.0 * p), ImeVariant::Paper).unwrap().length_along(&up()).unwrap()).collect();
    assert!(lengths.windows(2).all(|w| w[1] < w[0]));
}

#[test]
fn fig3_ime_lies_inside_the_mfe_in_every_direction() {
    let (phi1, phi2) = (FRAC_PI_4, FRAC_PI_2);
    let e = leg_ime(phi1, phi2);
    let terms = terms_at_rest(phi1, phi2);
    let f = mfe(&terms.jacobian, &terms.torque_limits, &DVector::zeros(2)).unwrap();
    let mut worst: f64 = 0.0;
    for k in 0..3600 {
        let angle = 2.0 * PI * k as f64 / 3600.0;
        let d = DVector::from_vec(vec![angle.cos(), angle.sin()]);
        worst = worst.max(e.length_along(&d).unwrap() / f.length_along(&d).unwrap());
    }
    assert!(worst <= 0.84, "IME/MFE length ratio reaches {worst}");
    // As sets: MFE shape ≼ IME shape (both centered at 0 here).
    let diff = e.shape() - f.shape();
    assert!(common::min_eigenvalue(&diff) > 0.0);
}

#[test]
fn holding_the_body_against_gravity_costs_the_static_torque() {
    // With gravity, the wrench that holds the body still is F = −m a_grav = [0, m g]; the
    // torque for it is Jᵀ F + G(q). Its normalized size s satisfies
    // ‖F − F₀‖ = s · length_along(F − F₀) (N = M, so r² = 0).
    let (phi1, phi2) = (FRAC_PI_4, FRAC_PI_2);
    let mut terms = terms_at_rest(phi1, phi2);
    terms.bias = leg::gravity_torque(phi1, phi2);
    terms.gravity = DVector::from_vec(vec![0.0, -leg::G]);
    let e = ime(&terms, &PayloadInertia::Mass(BODY_MASS), ImeVariant::Paper).unwrap();
    let hold = DVector::from_vec(vec![0.0, BODY_MASS * leg::G]);
    let tau = terms.jacobian.transpose() * &hold + &terms.bias;
    let s_expected = (tau / TAU_LIM).norm();
    let offset = &hold - e.center();
    let s = offset.norm() / e.length_along(&offset).unwrap();
    assert!((s - s_expected).abs() < 1e-10, "{s} vs {s_expected}");
    assert_eq!(e.contains(&hold).unwrap(), s_expected <= 1.0);
}
