//! The jumping-leg study (docs/theory.md §3) through the whole stack: model → dynamics → capability.

use nalgebra::DVector;
use spacearm::capability::ImeVariant;
use spacearm::capability::fixed_base::{ime_at, mfe_at};
use spacearm::dynamics::Payload;
use spacearm::model::{Base, Model};
use spacearm::studies::jumping_leg::{BODY_MASS, Leg, run};

fn urdf_leg() -> Model {
    Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/models/jumping_leg.urdf"), Base::Fixed).unwrap()
}

#[test]
fn ime_peak_near_095_and_dme_strictly_decreasing() {
    let r = run(spacearm::models::jumping_leg()).unwrap();
    assert!((r.fig4.peak_phi1 - 0.95).abs() < 0.01, "peak at {}", r.fig4.peak_phi1);
    // A single interior peak: increasing before it, decreasing after it on the grid.
    let k = r.fig4.ime_z.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).unwrap().0;
    assert!(k > 0 && k + 1 < r.fig4.ime_z.len());
    assert!(r.fig4.ime_z[..=k].windows(2).all(|w| w[1] > w[0]));
    assert!(r.fig4.ime_z[k..].windows(2).all(|w| w[1] < w[0]));
    assert!(r.fig4.dme_z.windows(2).all(|w| w[1] < w[0]), "DME along z must decrease strictly");
    // Figs. 6/7: IME along z rises then falls across 30°, 45°, 60°, 75°; the DME only falls.
    let ime: Vec<f64> = r.fig67.iter().map(|p| p.ime.along_z).collect();
    let dme: Vec<f64> = r.fig67.iter().map(|p| p.dme.along_z).collect();
    assert!(ime[1] > ime[0] && ime[2] > ime[1] && ime[3] < ime[2], "{ime:?}");
    assert!(dme.windows(2).all(|w| w[1] < w[0]), "{dme:?}");
}

#[test]
fn fig3_ime_inside_mfe_in_every_direction() {
    let mut leg = Leg::new(spacearm::models::jumping_leg()).unwrap();
    let q = [45f64.to_radians(), 90f64.to_radians()];
    let ime = ime_at(&leg.model, &mut leg.data, &q, &[0.0; 2], &leg.task, &Payload::point_mass(BODY_MASS).unwrap(), ImeVariant::Paper).unwrap();
    let mfe = mfe_at(&leg.model, &mut leg.data, &q, &leg.task, ImeVariant::Paper).unwrap();
    let mut worst: f64 = 0.0;
    for k in 0..720 {
        let t = k as f64 * std::f64::consts::PI / 360.0;
        let d = DVector::from_vec(vec![t.cos(), t.sin()]);
        worst = worst.max(ime.length_along(&d).unwrap() / mfe.length_along(&d).unwrap());
    }
    assert!(worst < 0.85 && worst > 0.5, "max IME/MFE ratio {worst}");
}

#[test]
fn builder_and_urdf_give_the_same_numbers() {
    assert_eq!(spacearm::models::jumping_leg().bodies(), urdf_leg().bodies());
    let a = run(spacearm::models::jumping_leg()).unwrap();
    let b = run(urdf_leg()).unwrap();
    assert_eq!(serde_json::to_string(&a).unwrap(), serde_json::to_string(&b).unwrap());
}

#[test]
fn fig3_numbers_match_the_closed_form_leg() {
    // J and M of the 2R leg written out by hand (uniform rods, I = m l²/12), Q = Jᵀ + M J⁻¹ M_p⁻¹.
    let (p1, p2) = (45f64.to_radians(), 90f64.to_radians());
    let (s1, c1, s12, c12) = (p1.sin(), p1.cos(), (p1 + p2).sin(), (p1 + p2).cos());
    let j = nalgebra::Matrix2::new(-s1 - s12, -s12, c1 + c12, c12);
    let i = 1.0 / 12.0;
    let m11 = 2.0 * i + 0.25 + (1.0 + 0.25 + p2.cos());
    let m12 = i + 0.25 + 0.5 * p2.cos();
    let m = nalgebra::Matrix2::new(m11, m12, m12, i + 0.25);
    let q = j.transpose() + m * j.try_inverse().unwrap() / BODY_MASS;
    let a = q / 10.0;
    let along = |d: nalgebra::Vector2<f64>| 1.0 / (a * d).norm();
    let r = run(spacearm::models::jumping_leg()).unwrap();
    assert!((r.fig3.ime.along_x - along(nalgebra::Vector2::x())).abs() < 1e-9);
    assert!((r.fig3.ime.along_z - along(nalgebra::Vector2::y())).abs() < 1e-9);
}
