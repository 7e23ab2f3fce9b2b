//! The allocation-free free-flying kernel ([`ImeWorkspace`], behind `ime_at`, `dme_at`,
//! `mfe_at`) against the generic path: [`ime`] / [`dme`] on the [`ImeTerms`] of `J*`, `H*` with
//! `M_p` = `W·S` (or `K`) on the task axes by [`effective_payload_on_axes`] — semi-axes, axes (up
//! to sign), shape and index to 1e-10 relative, and the same errors.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3};
use spacearm_capability::free_flying::{dme_at, effective_payload_on_axes, ime_at, mfe_at};
use spacearm_capability::{
    CapabilityError, Ellipsoid, ImeTerms, ImeVariant, ImeWorkspace, PayloadInertia, Task, TaskAxes, TorqueLimits, dme, effective_payload_on_axes_into, ime,
};
use spacearm_dynamics::{Data, ModelData, Payload, effective_payload, free_flying, free_flying_terms};
use spacearm_model::{Base, FrameId, Model};
use spacearm_testutil::{Rng, random_tree, sat7_with_hand};

const TOL: f64 = 1e-10;

#[derive(Clone, Copy)]
enum Kind<'a> {
    Ime(&'a Payload),
    Mfe,
    Dme,
}

fn generic(model: &Model, data: &mut Data, q: &[f64], task: &Task, limits: &[f64], kind: Kind, variant: ImeVariant) -> Result<Ellipsoid, CapabilityError> {
    // The same J*, H*, K as the fast path (free_flying's K is computed from the bodies).
    let ff = free_flying_terms(model, data, q, task.frame)?.clone();
    let j6 = DMatrix::from_column_slice(6, ff.j_star.ncols(), ff.j_star.as_slice());
    let terms = ImeTerms::at_rest(task.axes.select_rows(&j6)?, ff.h_star.clone(), DVector::from_column_slice(limits));
    // The model-level paths name the task axes of a payload without inertia on them.
    let name_axes = |e| match e {
        CapabilityError::PayloadNotInvertibleOnAxes { axes: None } => CapabilityError::PayloadNotInvertibleOnAxes { axes: Some(task.axes) },
        other => other,
    };
    let result = match kind {
        // W invertible: Eq. 35's (W·S)⁻¹ = W⁻¹ + K⁻¹ by generic Cholesky inverses, so that
        // M_p = ((W⁻¹ + K⁻¹)_tt)⁻¹ (W − W (K + W)⁻¹ W loses ε κ(W·S) along its weak directions).
        // A singular W (a point mass): the Schur complement of W·S.
        Kind::Ime(p) => {
            let w = p.spatial_inertia_world(&ff.hand_rotation); // the hand-frame payload at this posture
            let mp = match (p.spatial_inertia_inverse(), w.cholesky(), ff.k.cholesky()) {
                (Some(_), Some(w_chol), Some(k_chol)) => inverse_on_axes(&(w_chol.inverse() + k_chol.inverse()), &task.axes),
                _ => effective_payload_on_axes(&effective_payload(&ff, &w)?, &task.axes)?,
            };
            ime(&terms, &PayloadInertia::Matrix(mp), variant)
        }
        Kind::Mfe => {
            let mp = match ff.k.cholesky() {
                Some(k_chol) => inverse_on_axes(&k_chol.inverse(), &task.axes),
                None => effective_payload_on_axes(&ff.k, &task.axes)?,
            };
            ime(&terms, &PayloadInertia::Matrix(mp), variant)
        }
        Kind::Dme => dme(&terms, variant),
    };
    result.map_err(name_axes)
}

/// `(x_tt)⁻¹` on `axes` for a 6×6 `x` (the task rows and columns, then a generic inverse).
fn inverse_on_axes(x: &Matrix6<f64>, axes: &TaskAxes) -> DMatrix<f64> {
    let t = axes.indices();
    let block = DMatrix::from_fn(t.len(), t.len(), |i, j| x[(t[i], t[j])]);
    block.cholesky().expect("a principal block of a positive definite matrix").inverse()
}

fn fast(model: &Model, data: &mut Data, q: &[f64], task: &Task, kind: Kind, variant: ImeVariant) -> Result<Ellipsoid, CapabilityError> {
    match kind {
        Kind::Ime(p) => ime_at(model, data, q, task, p, variant),
        Kind::Mfe => mfe_at(model, data, q, task, variant),
        Kind::Dme => dme_at(model, data, q, task, variant),
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
}

fn assert_same(g: &Ellipsoid, f: &Ellipsoid, what: &str) {
    let m = g.dim();
    assert_eq!(f.dim(), m, "{what}: dimension");
    assert!(!f.is_empty() && f.residual_sq() == 0.0 && f.center().iter().all(|&x| x == 0.0), "{what}: centered, not empty");
    for k in 0..m {
        let kappa = g.semi_axes()[0] / g.semi_axes()[m - 1];
        assert!(rel(g.semi_axes()[k], f.semi_axes()[k]) < TOL, "{what}: semi-axis {k}: {} vs {} (kappa {kappa:e})", g.semi_axes()[k], f.semi_axes()[k]);
    }
    let (gi, fi) = (g.index().unwrap(), f.index().unwrap());
    assert!(rel(gi, fi) < TOL, "{what}: index {gi} vs {fi}");
    let (gs, fs) = (g.shape(), f.shape());
    assert!((&gs - &fs).amax() < TOL * gs.amax(), "{what}: shape AᵀA");
    for k in 0..m {
        // Axes are defined (up to sign) where the semi-axes are separated.
        let gap = (0..m).filter(|&j| j != k).map(|j| rel(g.semi_axes()[j], g.semi_axes()[k])).fold(f64::INFINITY, f64::min);
        if gap < 1e-3 {
            continue;
        }
        let (a, b) = (g.axes().column(k), f.axes().column(k));
        let d = (a - b).norm().min((a + b).norm());
        assert!(d < TOL / gap.min(1.0), "{what}: axis {k} differs by {d:e} (gap {gap:e})");
    }
}

fn axes_sets() -> [(TaskAxes, &'static str); 4] {
    [
        (TaskAxes::ALL, "6-D"),
        (TaskAxes::LINEAR, "3-D linear"),
        (TaskAxes::ANGULAR, "3-D angular"),
        (TaskAxes::from_names(&["vx", "vz", "wy"]).unwrap(), "[vx, vz, wy]"),
    ]
}

fn rigid_payload(rng: &mut Rng, mass: f64) -> Payload {
    let com = Vector3::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), rng.range(-0.3, 0.3));
    let s = Vector3::new(rng.range(0.1, 0.5), rng.range(0.1, 0.5), rng.range(0.1, 0.5));
    let inertia = Matrix3::from_diagonal(&Vector3::new(s.y * s.y + s.z * s.z, s.x * s.x + s.z * s.z, s.x * s.x + s.y * s.y)) * (mass / 12.0);
    Payload::new(mass, com, inertia).unwrap()
}

/// Every kind, variant and task subset on one model at `q`: results equal, or the same error.
fn compare(model: &Model, q: &[f64], frame: FrameId, limits: &[f64], payloads: &[Payload], label: &str) -> usize {
    let mut data = model.data();
    let mut compared = 0;
    for (axes, axes_name) in axes_sets() {
        let task = Task::new(frame).axes(axes).torque_limits(TorqueLimits::Given(limits.to_vec()));
        let mut kinds: Vec<Kind> = payloads.iter().map(Kind::Ime).collect();
        kinds.extend([Kind::Mfe, Kind::Dme]);
        for kind in kinds {
            for variant in [ImeVariant::Paper, ImeVariant::TorqueOptimal] {
                let what = format!(
                    "{label} {axes_name} {variant:?} {}",
                    match kind {
                        Kind::Ime(p) => format!("IME {} kg", p.mass()),
                        Kind::Mfe => "MFE".into(),
                        Kind::Dme => "DME".into(),
                    }
                );
                match (generic(model, &mut data, q, &task, limits, kind, variant), fast(model, &mut data, q, &task, kind, variant)) {
                    (Ok(g), Ok(f)) => {
                        assert_same(&g, &f, &what);
                        compared += 1;
                    }
                    (Err(g), Err(f)) => assert_eq!(g, f, "{what}: errors"),
                    (g, f) => panic!("{what}: generic {g:?}, fast {f:?}"),
                }
            }
        }
    }
    compared
}

#[test]
fn fast_kernel_equals_the_generic_path_on_random_floating_trees() {
    let mut compared = 0;
    for seed in 0..12 {
        let n = 6 + (seed as usize % 4); // 6..9 joints
        let model = random_tree(100 + seed, n, Base::Floating);
        let mut rng = Rng(900 + seed);
        let frame = FrameId(model.frames().len() - 1);
        let limits: Vec<f64> = (0..n).map(|_| rng.range(5.0, 50.0)).collect();
        let payloads = [Payload::point_mass(rng.range(0.5, 20.0)).unwrap(), rigid_payload(&mut rng, 5.0), rigid_payload(&mut rng, 200.0)];
        for _ in 0..2 {
            let q = rng.vec(n, -2.0, 2.0);
            compared += compare(&model, &q, frame, &limits, &payloads, &format!("seed {seed}"));
        }
    }
    assert!(compared > 500, "only {compared} successful comparisons");
}

#[test]
fn fast_kernel_equals_the_generic_path_on_sat7() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let limits: Vec<f64> = model.bodies().iter().map(|b| b.joint.limits.effort).collect();
    let mut rng = Rng(7);
    let payloads = [
        Payload::point_mass(100.0).unwrap(),
        rigid_payload(&mut rng, 100.0),
        Payload::new(100.0, Vector3::new(0.0, 0.0, 0.25), Matrix3::identity() * 10.4).unwrap(),
    ];
    let postures: [[f64; 7]; 4] = [
        [0.0, -2.3, 0.0, 2.3, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, -2.3, 0.0, 2.3, 0.0],
        [0.1, -0.9, 0.7, 1.1, -0.3, 0.5, 0.2],
        [1.2, 0.4, -2.0, 0.8, 2.5, -1.1, 0.3],
    ];
    let mut compared = 0;
    for q in postures {
        compared += compare(&model, &q, hand, &limits, &payloads, &format!("sat7 {q:?}"));
    }
    assert!(compared > 100);
}

#[test]
fn fast_kernel_reports_the_generic_errors() {
    // Five joints on a 6-D task: J* has rank 5.
    let model = random_tree(5, 5, Base::Floating);
    let frame = FrameId(model.frames().len() - 1);
    let mut data = model.data();
    let q = vec![0.3; 5];
    let limits = vec![10.0; 5];
    let task = Task::new(frame).torque_limits(TorqueLimits::Given(limits.clone()));
    let p = Payload::point_mass(3.0).unwrap();
    let g = generic(&model, &mut data, &q, &task, &limits, Kind::Ime(&p), ImeVariant::Paper).unwrap_err();
    assert!(matches!(g, CapabilityError::PayloadNotInvertibleOnAxes { axes: Some(TaskAxes::ALL) }), "{g:?}"); // checked before the rank
    let r = rigid_payload(&mut Rng(1), 3.0);
    let g = generic(&model, &mut data, &q, &task, &limits, Kind::Ime(&r), ImeVariant::Paper).unwrap_err();
    assert_eq!(g, CapabilityError::SingularJacobian { rank: 5, task_dim: 6 });
    assert_eq!(ime_at(&model, &mut data, &q, &task, &r, ImeVariant::Paper).unwrap_err(), g);
    assert_eq!(dme_at(&model, &mut data, &q, &task, ImeVariant::Paper).unwrap_err(), CapabilityError::SingularJacobian { rank: 5, task_dim: 6 });
    // A point mass has no rotational inertia: refused on a moment axis, fine on force axes.
    let model = random_tree(6, 7, Base::Floating);
    let mut data = model.data();
    let q = vec![0.2; 7];
    let task = Task::new(frame).torque_limits(TorqueLimits::Given(vec![10.0; 7]));
    assert_eq!(
        ime_at(&model, &mut data, &q, &task, &p, ImeVariant::Paper).unwrap_err(),
        CapabilityError::PayloadNotInvertibleOnAxes { axes: Some(TaskAxes::ALL) }
    );
    assert!(ime_at(&model, &mut data, &q, &task.clone().axes(TaskAxes::LINEAR), &p, ImeVariant::Paper).is_ok());
    // Bad q, bad limits, fixed base: typed errors.
    assert!(matches!(ime_at(&model, &mut data, &[f64::NAN; 7], &task, &r, ImeVariant::Paper), Err(CapabilityError::Dynamics(_))));
    let bad = task.clone().torque_limits(TorqueLimits::Given(vec![10.0, 0.0, 10.0, 10.0, 10.0, 10.0, 10.0]));
    let joint = model.bodies()[1].joint.name.clone();
    assert_eq!(ime_at(&model, &mut data, &q, &bad, &r, ImeVariant::Paper).unwrap_err(), CapabilityError::GivenTorqueLimit { index: 1, joint, value: 0.0 });
    let fixed = random_tree(6, 7, Base::Fixed);
    assert!(matches!(ImeWorkspace::new(&fixed, &task).unwrap().ime(&fixed, &mut fixed.data(), &q, &r, ImeVariant::Paper), Err(CapabilityError::Dynamics(_))));
}

#[test]
fn workspace_reuse_gives_the_single_call_results() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let mut data = model.data();
    let p = rigid_payload(&mut Rng(3), 100.0);
    for axes in [TaskAxes::ALL, TaskAxes::LINEAR] {
        let task = Task::new(hand).axes(axes);
        let mut ws = ImeWorkspace::new(&model, &task).unwrap();
        let mut rng = Rng(11);
        for _ in 0..20 {
            let q = rng.vec(7, -2.5, 2.5);
            let single = ime_at(&model, &mut data, &q, &task, &p, ImeVariant::Paper);
            let reused = ws.ime(&model, &mut data, &q, &p, ImeVariant::Paper).cloned();
            assert_eq!(single, reused);
        }
    }
}

#[test]
fn fixed_size_payload_on_axes_equals_the_generic_one() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let mut data = model.data();
    let ff = free_flying(&model, &mut data, &[0.1, -0.9, 0.7, 1.1, -0.3, 0.5, 0.2], hand).unwrap().clone();
    let mut rng = Rng(5);
    for p in [Payload::point_mass(10.0).unwrap(), rigid_payload(&mut rng, 10.0)] {
        let ws = effective_payload(&ff, &p.spatial_inertia()).unwrap();
        for (axes, name) in axes_sets() {
            let g = effective_payload_on_axes(&ws, &axes).unwrap();
            let f = effective_payload_on_axes_into(&ws, &axes).unwrap();
            let m = axes.dim();
            let diff = (0..m).flat_map(|i| (0..m).map(move |j| (i, j))).map(|(i, j)| (g[(i, j)] - f[(i, j)]).abs()).fold(0.0, f64::max);
            assert!(diff <= 1e-10 * g.amax(), "{name}: {diff:e}");
        }
    }
}
