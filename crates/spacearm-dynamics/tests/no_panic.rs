//! Issue 6 item 2: every public algorithm, driven with NaN, ±Inf, wrong lengths, huge values, a
//! bad frame id, data from another model and singular postures, returns a typed error or a
//! finite result — never a panic, never a non-finite number reported as success.

use std::panic::{AssertUnwindSafe, catch_unwind};

use nalgebra::{Matrix6, Vector3};
use spacearm_dynamics::*;
use spacearm_model::{Base, FrameId, Inertia, JointSpec, LinkSpec, Model, ModelDescription};
use spacearm_testutil::{Rng, random_tree};

/// What one call did.
enum Outcome {
    Finite,
    Error(DynamicsError),
}

/// Runs `f`, failing the test on a panic or a non-finite output returned as `Ok`.
fn run(label: &str, f: impl FnOnce() -> Result<Vec<f64>, DynamicsError>) -> Outcome {
    match catch_unwind(AssertUnwindSafe(f)) {
        Err(_) => panic!("{label}: panicked"),
        Ok(Ok(out)) => {
            if let Some(k) = out.iter().position(|x| !x.is_finite()) {
                panic!("{label}: returned Ok with a non-finite output at {k} ({})", out[k]);
            }
            Outcome::Finite
        }
        Ok(Err(e)) => {
            assert!(!e.to_string().is_empty(), "{label}: empty error message");
            Outcome::Error(e)
        }
    }
}

/// The corrupted versions of a good input of length `n`, with the error each must give
/// (`None`: any typed error or a finite result is acceptable).
fn corruptions(arg: &'static str, good: &[f64]) -> Vec<(String, Vec<f64>, Option<DynamicsError>)> {
    let n = good.len();
    let mut out = Vec::new();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for index in [0, n / 2, n - 1] {
            let mut x = good.to_vec();
            x[index] = bad;
            out.push((format!("{arg}[{index}] = {bad}"), x, Some(DynamicsError::NonFinite { arg, index, value: bad })));
        }
    }
    for len in [0, n - 1, n + 1] {
        let x: Vec<f64> = good.iter().copied().chain(std::iter::repeat(0.1)).take(len).collect();
        out.push((format!("{arg} of length {len}"), x, Some(DynamicsError::WrongLength { arg, expected: n, got: len })));
    }
    // Finite but extreme: products overflow to ±Inf unless the algorithm says so.
    for scale in [1e155, 1e300] {
        out.push((format!("{arg} × {scale:e}"), good.iter().map(|x| x * scale).collect(), None));
    }
    out
}

fn check_expected(label: &str, outcome: Outcome, expected: &Option<DynamicsError>) {
    match (outcome, expected) {
        (Outcome::Error(e), Some(want)) => match (&e, want) {
            // NaN ≠ NaN: compare the fields that name the element.
            (DynamicsError::NonFinite { arg: a, index: i, .. }, DynamicsError::NonFinite { arg: b, index: j, .. }) => {
                assert!(a == b && i == j, "{label}: got {e}, expected {want}")
            }
            _ => assert_eq!(&e, want, "{label}"),
        },
        (Outcome::Finite, Some(want)) => panic!("{label}: succeeded, expected the error {want}"),
        (_, None) => {}
    }
}

type Call<'m> = Box<dyn Fn(&mut Data, &[f64], &[f64], &[f64]) -> Result<Vec<f64>, DynamicsError> + 'm>;

/// Every public algorithm as `(name, uses v, uses a/τ, call(data, q, v, a))`.
fn calls(model: &Model, frame: FrameId) -> Vec<(&'static str, bool, bool, Call<'_>)> {
    let m = model;
    let mut calls: Vec<(&'static str, bool, bool, Call<'_>)> = vec![
        ("forward_kinematics", false, false, Box::new(move |d, q, _, _| forward_kinematics(m, d, q).map(|()| vec![]))),
        (
            "frame_placement",
            false,
            false,
            Box::new(move |d, q, _, _| frame_placement(m, d, q, frame).map(|x| x.rot.iter().chain(x.trans.iter()).copied().collect())),
        ),
        ("center_of_mass", false, false, Box::new(move |d, q, _, _| center_of_mass(m, d, q).map(|c| c.as_slice().to_vec()))),
        ("frame_jacobian", false, false, Box::new(move |d, q, _, _| frame_jacobian(m, d, q, frame).map(|j| j.as_slice().to_vec()))),
        ("frame_jdot_qdot", true, false, Box::new(move |d, q, v, _| frame_jdot_qdot(m, d, q, v, frame).map(|x| x.as_slice().to_vec()))),
        ("rnea", true, true, Box::new(move |d, q, v, a| rnea(m, d, q, v, a).map(|t| t.as_slice().to_vec()))),
        ("nonlinear_effects", true, false, Box::new(move |d, q, v, _| nonlinear_effects(m, d, q, v).map(|t| t.as_slice().to_vec()))),
        ("gravity_torques", false, false, Box::new(move |d, q, _, _| gravity_torques(m, d, q).map(|t| t.as_slice().to_vec()))),
        ("coriolis_torques", true, false, Box::new(move |d, q, v, _| coriolis_torques(m, d, q, v).map(|t| t.as_slice().to_vec()))),
        ("crba", false, false, Box::new(move |d, q, _, _| crba(m, d, q).map(|x| x.as_slice().to_vec()))),
        ("aba", true, true, Box::new(move |d, q, v, tau| aba(m, d, q, v, tau).map(|x| x.as_slice().to_vec()))),
        (
            "operational_space_inertia",
            false,
            false,
            Box::new(move |d, q, _, _| operational_space_inertia(m, d, q, frame, &[0, 1, 2]).map(|x| x.iter().copied().collect())),
        ),
    ];
    if model.is_floating() {
        calls.push(("centroidal", false, false, Box::new(move |d, q, _, _| centroidal(m, d, q).map(|c| c.m_c.as_slice().to_vec()))));
        calls.push(("free_flying", false, false, Box::new(move |d, q, _, _| free_flying(m, d, q, frame).map(free_flying_outputs))));
        calls.push((
            "free_flying_derivatives",
            false,
            false,
            Box::new(move |d, q, _, _| {
                free_flying_derivatives(m, d, q, frame).map(|x| {
                    x.dj_star()
                        .iter()
                        .flat_map(|j| j.iter())
                        .chain(x.dh_star().iter().flat_map(|h| h.iter()))
                        .chain(x.dk().iter().flat_map(|k| k.iter()))
                        .copied()
                        .collect()
                })
            }),
        ));
    }
    calls
}

fn free_flying_outputs(ff: &FreeFlying) -> Vec<f64> {
    ff.j_star.iter().chain(ff.h_star.iter()).chain(ff.k.iter()).chain(ff.r_h.iter()).copied().collect()
}

#[test]
fn corrupted_inputs_give_typed_errors_naming_the_argument() {
    for base in [Base::Fixed, Base::Floating] {
        for seed in [3, 17] {
            let model = random_tree(seed, 6, base);
            let mut data = model.data();
            let mut rng = Rng(seed);
            let q = rng.vec(model.nq(), -1.0, 1.0);
            let v = rng.vec(model.nv(), -1.0, 1.0);
            let a = rng.vec(model.nv(), -1.0, 1.0);
            let frame = FrameId(model.frames().len() - 1);
            for (name, uses_v, uses_a, call) in calls(&model, frame) {
                let label = format!("{name} ({base:?}, seed {seed})");
                // Good input succeeds, except that a random posture may be singular for Λ.
                match run(&label, || call(&mut data, &q, &v, &a)) {
                    Outcome::Finite | Outcome::Error(DynamicsError::NotPositiveDefinite { .. }) if name == "operational_space_inertia" => {}
                    Outcome::Finite => {}
                    Outcome::Error(e) => panic!("{label}: fails on good input: {e}"),
                }
                let mut cases: Vec<_> = corruptions("q", &q).into_iter().map(|(l, x, e)| (l, x, v.clone(), a.clone(), e)).collect();
                if uses_v {
                    cases.extend(corruptions("v", &v).into_iter().map(|(l, x, e)| (l, q.clone(), x, a.clone(), e)));
                }
                if uses_a {
                    let arg = if name == "aba" { "tau" } else { "a" };
                    cases.extend(corruptions(arg, &a).into_iter().map(|(l, x, e)| (l, q.clone(), v.clone(), x, e)));
                }
                for (what, q, v, a, expected) in cases {
                    let label = format!("{label} with {what}");
                    let outcome = run(&label, || call(&mut data, &q, &v, &a));
                    check_expected(&label, outcome, &expected);
                }
            }
        }
    }
}

#[test]
fn bad_frame_ids_and_foreign_data_are_errors() {
    let model = random_tree(5, 5, Base::Floating);
    let other = random_tree(6, 4, Base::Floating);
    let mut rng = Rng(5);
    let (q, v, a) = (rng.vec(5, -1.0, 1.0), rng.vec(11, -1.0, 1.0), rng.vec(11, -1.0, 1.0));
    let bad = FrameId(model.frames().len());
    for (name, _, _, call) in calls(&model, bad) {
        let mut data = model.data();
        let outcome = run(name, || call(&mut data, &q, &v, &a));
        let needs_frame = ["frame_placement", "frame_jacobian", "frame_jdot_qdot", "operational_space_inertia", "free_flying", "free_flying_derivatives"];
        if needs_frame.contains(&name) {
            check_expected(name, outcome, &Some(DynamicsError::BadFrameId(bad.0)));
        }
    }
    for (name, _, _, call) in calls(&model, FrameId(0)) {
        let mut foreign = other.data();
        let label = format!("{name} with another model's Data");
        match run(&label, || call(&mut foreign, &q, &v, &a)) {
            Outcome::Error(DynamicsError::DataMismatch { .. }) => {}
            Outcome::Error(e) => panic!("{label}: {e}, expected DataMismatch"),
            Outcome::Finite => panic!("{label}: succeeded"),
        }
    }
    let fixed = random_tree(5, 5, Base::Fixed);
    let mut data = fixed.data();
    let e = free_flying(&fixed, &mut data, &q, FrameId(0)).unwrap_err();
    assert!(matches!(e, DynamicsError::FixedBase { .. }), "{e}");
}

/// A floating 2-link chain whose distal link has no mass: `H*` is singular, ABA has a zero pivot.
fn massless_tip() -> Model {
    let body = Inertia { mass: 10.0, com: Vector3::zeros(), rotational: nalgebra::Matrix3::identity() };
    ModelDescription::new("massless_tip")
        .link(LinkSpec::new("base").with_inertia(body))
        .link(LinkSpec::new("l1").with_inertia(Inertia { mass: 1.0, com: Vector3::new(0.5, 0.0, 0.0), rotational: nalgebra::Matrix3::identity() * 0.1 }))
        .link(LinkSpec::new("l2"))
        .joint(JointSpec::revolute("j1", "base", "l1", [0.0, 0.0, 1.0]))
        .joint(JointSpec::revolute("j2", "l1", "l2", [0.0, 0.0, 1.0]).origin(spacearm_model::Placement::translation([1.0, 0.0, 0.0])))
        .build(Base::Floating)
        .unwrap()
}

#[test]
fn singular_models_and_postures_are_typed_errors() {
    let model = massless_tip();
    let mut data = model.data();
    let hand = model.frame_id("l2").unwrap();
    let (q, v, tau) = ([0.3, 0.4], [0.0; 8], [0.0; 8]);
    let e = aba(&model, &mut data, &q, &v, &tau).unwrap_err();
    assert!(matches!(e, DynamicsError::NotPositiveDefinite { .. }), "{e}");
    // J*, H* are returned; what needs H*⁻¹ reports it.
    let ff = free_flying(&model, &mut data, &q, hand).unwrap();
    assert!(free_flying_outputs(ff).iter().all(|x| x.is_finite()));
    assert!(matches!(ff.lambda_star(), Err(DynamicsError::NotPositiveDefinite { .. })));
    let w = Payload::point_mass(5.0).unwrap().spatial_inertia();
    let mut out = nalgebra::DMatrix::zeros(2, 6);
    assert!(matches!(q_star_into(ff, &w, &mut out), Err(DynamicsError::NotPositiveDefinite { .. })));

    // A 2-joint arm cannot have a 6-D Λ*: J* has rank ≤ 2.
    let arm = random_tree(9, 2, Base::Floating);
    let mut data = arm.data();
    let ff = free_flying(&arm, &mut data, &[0.2, -0.4], FrameId(arm.frames().len() - 1)).unwrap();
    assert!(ff.lambda_star().is_err());
    // Fixed base, straight 2R arm: the 2-D operational-space inertia is singular.
    let planar = spacearm_testutil::planar_2r(1.0, 1.0);
    let mut data = planar.data();
    let tip = planar.frame_id("tip").unwrap();
    let e = operational_space_inertia(&planar, &mut data, &[0.0, 0.0], tip, &[0, 2]).unwrap_err();
    assert!(matches!(e, DynamicsError::NotPositiveDefinite { .. }), "{e}");
}

#[test]
fn bad_payloads_base_poses_and_gravity_are_typed_errors() {
    let model = random_tree(4, 6, Base::Floating);
    let mut data = model.data();
    let ff = free_flying(&model, &mut data, &[0.1; 6], FrameId(model.frames().len() - 1)).unwrap().clone();
    for mass in [f64::NAN, -1.0, 0.0, f64::INFINITY] {
        assert!(matches!(Payload::point_mass(mass), Err(DynamicsError::BadPayload { .. })), "mass {mass}");
    }
    let com_nan = Payload::new(1.0, Vector3::new(f64::NAN, 0.0, 0.0), nalgebra::Matrix3::identity());
    assert!(matches!(com_nan, Err(DynamicsError::BadPayload { .. })));
    let not_pd = Payload::new(1.0, Vector3::zeros(), nalgebra::Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0)));
    assert!(matches!(not_pd, Err(DynamicsError::BadPayload { .. })));
    let mut w = Matrix6::identity();
    w[(2, 3)] = f64::NAN;
    for f in [effective_payload, s_matrix] {
        assert!(run("W with NaN", || f(&ff, &w).map(|m| m.as_slice().to_vec())).is_error());
    }
    let negative = -Matrix6::<f64>::identity();
    assert!(run("W negative", || effective_payload(&ff, &negative).map(|m| m.as_slice().to_vec())).is_error());
    let mut out = nalgebra::DMatrix::zeros(3, 6); // wrong shape: 6 joints
    assert!(run("Q* into a 3×6 buffer", || q_star_into(&ff, &Matrix6::identity(), &mut out).map(|()| vec![])).is_error());

    assert!(data.set_base_pose([0.0, f64::NAN, 0.0], [0.0, 0.0, 0.0, 1.0]).is_err());
    assert!(data.set_base_pose([0.0; 3], [0.0, 0.0, 0.0, 2.0]).is_err());
    assert!(data.set_base_pose([0.0; 3], [0.0; 4]).is_err());
    let mut with_gravity = model.clone();
    assert!(with_gravity.set_gravity(Vector3::new(0.0, f64::INFINITY, 0.0)).is_err());
}

impl Outcome {
    fn is_error(&self) -> bool {
        matches!(self, Outcome::Error(_))
    }
}
