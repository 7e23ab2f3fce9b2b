//! The fixed-base kernel behind `CapabilityWorkspace` (`evaluate`, `evaluate_polytope_into`: `J`,
//! `M` and the bias `b = C + G − Jᵀ Λ v` through the factors of `ImeWorkspace`) against the generic
//! path kept as the reference (`fixed_base::ime_at` / `dme_at` / `mfe_at` / `polytope_at`:
//! `ImeTerms`, `OperationalSpace`, `Ellipsoid::from_torque_map`), on sat7 with its bus fixed (a
//! 7-DOF arm of 10 kg, 1 m links under gravity) at seeded random `q` and `q̇`: the IME (a 5 kg
//! box, hand frame), DME and MFE, both variants, six, three and two task axes. Ellipsoids:
//! centre, semi-axes, axes (up to sign), index, residual and emptiness; polytopes: vertex and
//! facet counts, volume, support in random directions. Plus near-singular postures, empty sets
//! (the paper's variant with a large bias), the errors, and no allocation in a second pass.

use nalgebra::{Matrix3, Vector3};
use spacearm_capability::fixed_base::{dme_at, ime_at, mfe_at, polytope_at};
use spacearm_capability::{
    CapabilityError, CapabilityRequest, CapabilitySet, CapabilityWorkspace, Ellipsoid, ImeVariant, Polytope, Task, TaskAxes, TorqueLimits,
};
use spacearm_dynamics::{Data, ModelData, Payload};
use spacearm_model::{Base, FrameId, Model};
use spacearm_testutil::{CountingAllocator, Rng, States, count, random_tree, sat7_with_hand};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

const VARIANTS: [ImeVariant; 2] = [ImeVariant::Paper, ImeVariant::TorqueOptimal];

fn box_payload() -> Payload {
    Payload::new(5.0, Vector3::new(0.05, -0.02, 0.1), Matrix3::from_diagonal(&Vector3::new(0.04, 0.05, 0.06))).unwrap()
}

fn axes_sets() -> [(TaskAxes, &'static str); 3] {
    [(TaskAxes::ALL, "6-D"), (TaskAxes::LINEAR, "3-D"), (TaskAxes::from_names(&["vx", "vz"]).unwrap(), "x–z")]
}

/// Every request kind on `frame` with `limits`: IME, DME, MFE × both variants × the axes sets.
fn requests(frame: FrameId, limits: &TorqueLimits) -> Vec<(CapabilityRequest, String)> {
    let mut out = Vec::new();
    for (axes, a) in axes_sets() {
        for v in VARIANTS {
            let task = Task::new(frame).axes(axes).torque_limits(limits.clone());
            out.push((CapabilityRequest::ime(task.clone(), box_payload()).variant(v), format!("ime {a} {v:?}")));
            out.push((CapabilityRequest::dme(task.clone()).variant(v), format!("dme {a} {v:?}")));
            out.push((CapabilityRequest::mfe(task).variant(v), format!("mfe {a} {v:?}")));
        }
    }
    out
}

/// The generic path's ellipsoid of `request` at `(q, q̇)`.
fn generic(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], request: &CapabilityRequest) -> Result<Ellipsoid, CapabilityError> {
    match &request.set {
        CapabilitySet::Ime(p) => ime_at(model, data, q, qd, &request.task, p, request.variant),
        CapabilitySet::Dme => dme_at(model, data, q, qd, &request.task, request.variant),
        CapabilitySet::Mfe => mfe_at(model, data, q, &request.task, request.variant),
    }
}

/// `request` with `q̇` (the MFE is static: it takes none).
fn with_qd(request: &CapabilityRequest, qd: &[f64]) -> CapabilityRequest {
    if matches!(request.set, CapabilitySet::Mfe) { request.clone() } else { request.clone().qd(qd) }
}

fn close(a: f64, b: f64, tol: f64, scale: f64) -> bool {
    a == b || (a - b).abs() <= tol * scale.max(a.abs()).max(b.abs())
}

/// Kernel against generic ellipsoid to `tol` (relative to the set's size for the centre and the
/// axes' directions).
fn assert_same_ellipsoid(k: &Ellipsoid, g: &Ellipsoid, tol: f64, what: &str) {
    let m = g.dim();
    assert_eq!(k.dim(), m, "{what}: dimension");
    let (rk, rg) = (k.residual_sq(), g.residual_sq());
    assert!(close(rk, rg, tol, 1.0), "{what}: residual {rk} vs {rg}");
    if (rg - 1.0).abs() > 1e-6 {
        assert_eq!(k.is_empty(), g.is_empty(), "{what}: emptiness (r² {rk} vs {rg})");
    }
    let (ik, ig) = (k.index().unwrap(), g.index().unwrap());
    assert!(close(ik, ig, tol, 0.0), "{what}: index {ik} vs {ig}");
    let finite_max = g.semi_axes().iter().filter(|s| s.is_finite()).fold(0.0f64, |a, s| a.max(*s));
    let scale = finite_max.max(g.center().amax());
    for i in 0..m {
        let (a, b) = (k.center()[i], g.center()[i]);
        assert!(close(a, b, tol, scale), "{what}: centre[{i}] {a} vs {b} (scale {scale})");
        let (a, b) = (k.semi_axes()[i], g.semi_axes()[i]);
        assert!(close(a, b, tol, 0.0) || (a.is_infinite() && b.is_infinite()), "{what}: semi-axis {i} {a} vs {b}");
    }
    if g.is_empty() {
        return;
    }
    // Axes up to sign, where the semi-axis is separated from its neighbours (else the direction
    // is not determined).
    let s = g.semi_axes();
    for i in 0..m {
        let gap = (0..m).filter(|&j| j != i).map(|j| ((s[i] - s[j]) / s[i]).abs()).fold(f64::INFINITY, f64::min);
        if !(s[i].is_finite() && gap > 1e-3) {
            continue;
        }
        let dot = k.axes().column(i).dot(&g.axes().column(i)).abs();
        assert!((1.0 - dot).abs() <= tol / gap * 10.0 + 1e-12, "{what}: axis {i} |dot| {dot} (gap {gap})");
    }
}

fn assert_same_polytope(k: &Polytope, g: &Polytope, rng: &mut Rng, what: &str) {
    assert_eq!(k.is_empty(), g.is_empty(), "{what}: emptiness");
    assert_eq!(k.vertices().nrows(), g.vertices().nrows(), "{what}: vertex counts");
    assert_eq!(k.halfspaces().0.nrows(), g.halfspaces().0.nrows(), "{what}: facet counts");
    if g.is_empty() {
        return;
    }
    let (vk, vg) = (k.volume(), g.volume());
    assert!((vk - vg).abs() <= 1e-8 * vg, "{what}: volume {vk} vs {vg}");
    let scale = g.vertices().amax();
    for _ in 0..10 {
        let d = rng.unit_vector(g.dim());
        let (a, b) = (k.support(&d).unwrap(), g.support(&d).unwrap());
        assert!((a - b).abs() <= 1e-9 * scale, "{what}: support {a} vs {b}");
    }
}

/// sat7 on a fixed bus with gravity, limits high enough that the paper's sets are often, not
/// always, non-empty.
fn arm() -> (Model, FrameId, TorqueLimits) {
    let (model, hand) = sat7_with_hand(Base::Fixed);
    (model, hand, TorqueLimits::Given(vec![450.0; 7]))
}

/// `(q, q̇)` of `States::random`, `q̇` the state's joint rates (within the velocity limits).
fn states(model: &Model, count: usize, seed: u64) -> States {
    States::random(model, count, seed)
}

#[test]
fn fixed_kernel_ellipsoids_equal_the_generic_path() {
    let (model, hand, limits) = arm();
    let mut data = model.data();
    let s = states(&model, 160, 11);
    for (request, what) in requests(hand, &limits) {
        let mut ws = CapabilityWorkspace::new(&model, &request).unwrap();
        let (mut compared, mut empty, mut errors) = (0, 0, 0);
        for i in 0..s.len() {
            let (q, qd) = (s.q(i), s.v(i));
            ws.set_request(&model, with_qd(&request, qd)).unwrap();
            let g = generic(&model, &mut data, q, qd, &request);
            let k = ws.evaluate(&model, &mut data, q);
            match (k, g) {
                (Ok(k), Ok(g)) => {
                    assert_same_ellipsoid(k, &g, 1e-9, &format!("{what}, state {i}"));
                    compared += 1;
                    empty += usize::from(g.is_empty());
                }
                (Err(k), Err(g)) => {
                    assert_eq!(k, g, "{what}, state {i}");
                    errors += 1;
                }
                (k, g) => panic!("{what}, state {i}: kernel {k:?} vs generic {g:?}"),
            }
        }
        eprintln!("{what}: {compared} compared ({empty} empty), {errors} errors");
        assert!(compared >= 100, "{what}: only {compared} states compared");
        // (Six axes of seven joints leave a one-dimensional residual: rarely empty.)
        if what.contains("Paper") && !what.starts_with("mfe") && !what.contains("6-D") {
            assert!(empty > 0 && empty < compared, "{what}: {empty} of {compared} empty: both kinds wanted");
        }
    }
}

#[test]
fn fixed_kernel_polytopes_equal_the_generic_path() {
    let (model, hand, limits) = arm();
    let mut data = model.data();
    let s = states(&model, 120, 12);
    let mut rng = Rng(5);
    for (request, what) in requests(hand, &limits) {
        let mut ws = CapabilityWorkspace::new(&model, &request).unwrap();
        let mut compared = 0;
        for i in 0..s.len() {
            let (q, qd) = (s.q(i), s.v(i));
            ws.set_request(&model, with_qd(&request, qd)).unwrap();
            let g = polytope_at(&model, &mut data, q, qd, &request.task, &request.set, request.variant);
            let also = ws.evaluate_polytope(&model, &mut data, q);
            let k = ws.evaluate_polytope_into(&model, &mut data, q);
            match (k, g, also) {
                (Ok(k), Ok(g), Ok(also)) => {
                    assert_eq!(also.vertices(), g.vertices(), "{what}, state {i}: evaluate_polytope is the generic path");
                    assert_same_polytope(k, &g, &mut rng, &format!("{what}, state {i}"));
                    compared += 1;
                }
                (Err(k), Err(g), Err(_)) => assert_eq!(k, g, "{what}, state {i}"),
                (k, g, _) => panic!("{what}, state {i}: kernel {:?} vs generic {:?}", k.map(|p| p.vertices().nrows()), g.map(|p| p.vertices().nrows())),
            }
        }
        assert!(compared >= 100, "{what}: only {compared} states compared");
    }
}

/// Postures approaching the straight arm (`q = 0`, singular): both paths agree, or report the
/// same error, at every distance (to a tolerance growing as the generic path's `Λ = (J M⁻¹ Jᵀ)⁻¹`
/// loses `ε κ²`, where the kernel's orthogonal route loses `ε κ`); at `q = 0` itself the same `SingularJacobian` (the MFE: a set
/// with unbounded axes, the same on both paths).
#[test]
fn near_singular_postures_agree() {
    let (model, hand, limits) = arm();
    let mut data = model.data();
    let mut rng = Rng(23);
    let mut compared = 0;
    for (request, what) in requests(hand, &limits) {
        let mut ws = CapabilityWorkspace::new(&model, &request).unwrap();
        for (scale, tol) in [(1e-1, 1e-8), (1e-2, 1e-6), (1e-3, 1e-4), (0.0, 1e-9)] {
            for _ in 0..4 {
                let q: Vec<f64> = rng.vec(7, -1.0, 1.0).iter().map(|x| x * scale).collect();
                let qd = rng.vec(7, -0.5, 0.5);
                ws.set_request(&model, with_qd(&request, &qd)).unwrap();
                let g = generic(&model, &mut data, &q, &qd, &request);
                match (ws.evaluate(&model, &mut data, &q), g) {
                    (Ok(k), Ok(g)) => {
                        if g.is_bounded() {
                            assert_same_ellipsoid(k, &g, tol, &format!("{what}, |q| ~ {scale}"));
                        } else {
                            // Unbounded axes (the MFE at q = 0): the same number of them.
                            let inf = |e: &Ellipsoid| e.semi_axes().iter().filter(|s| s.is_infinite()).count();
                            assert_eq!(inf(k), inf(&g), "{what}, |q| ~ {scale}: unbounded axes");
                        }
                        compared += 1;
                    }
                    (Err(k), Err(g)) => {
                        assert_eq!(k, g, "{what}, |q| ~ {scale}");
                        if scale == 0.0 {
                            assert!(matches!(k, CapabilityError::SingularJacobian { .. }), "{what}: {k}");
                        }
                    }
                    (k, g) => panic!("{what}, |q| ~ {scale}: kernel {k:?} vs generic {g:?}"),
                }
            }
        }
    }
    assert!(compared > 100, "{compared}");
}

/// The paper's variant with a large bias (fast joints, low limits): empty sets reported as such
/// by both paths, never NaN; the torque-optimal variant is never empty.
#[test]
fn empty_sets_match() {
    let (model, hand) = sat7_with_hand(Base::Fixed);
    let mut data = model.data();
    let s = states(&model, 64, 31);
    let limits = TorqueLimits::Given(vec![300.0; 7]);
    for (request, what) in requests(hand, &limits) {
        let mut ws = CapabilityWorkspace::new(&model, &request).unwrap();
        let mut empty = 0;
        for i in 0..s.len() {
            let qd: Vec<f64> = s.v(i).iter().map(|x| 3.0 * x).collect();
            ws.set_request(&model, with_qd(&request, &qd)).unwrap();
            let g = generic(&model, &mut data, s.q(i), &qd, &request);
            match (ws.evaluate(&model, &mut data, s.q(i)), g) {
                (Ok(k), Ok(g)) => {
                    // Three times the joint rates: the generic path's Λ rounds to ~1e-9 here.
                    assert_same_ellipsoid(k, &g, 1e-8, &format!("{what}, state {i}"));
                    assert!(k.center().iter().chain(k.semi_axes().iter()).all(|x| !x.is_nan()), "{what}: NaN");
                    empty += usize::from(k.is_empty());
                    if request.variant == ImeVariant::TorqueOptimal && !what.starts_with("mfe") {
                        assert!(!k.is_empty(), "{what}, state {i}: the torque-optimal set is never empty");
                    }
                }
                (Err(k), Err(g)) => assert_eq!(k, g, "{what}, state {i}"),
                (k, g) => panic!("{what}, state {i}: kernel {k:?} vs generic {g:?}"),
            }
        }
        if request.variant == ImeVariant::Paper && !what.contains("6-D") && !what.starts_with("mfe") {
            assert!(empty > s.len() / 2, "{what}: only {empty} empty");
        }
    }
}

/// Bad `q`, `q̇` (through the request), singular postures and payloads without inertia on the
/// task axes: the kernel reports the generic path's error, naming the same element.
#[test]
fn errors_are_the_generic_paths() {
    let (model, hand, limits) = arm();
    let mut data = model.data();
    let good = vec![0.3, -0.5, 0.7, 0.4, -0.2, 0.6, 0.1];
    let qd = vec![0.1; 7];
    let mut nan = good.clone();
    nan[3] = f64::NAN;
    let cases: [(&str, Vec<f64>); 4] = [("short q", vec![0.1; 6]), ("NaN q", nan), ("straight arm", vec![0.0; 7]), ("good q", good.clone())];
    let point = Payload::point_mass(3.0).unwrap();
    let mut checked = 0;
    for (axes, a) in axes_sets() {
        for v in VARIANTS {
            let task = Task::new(hand).axes(axes).torque_limits(limits.clone());
            for request in [
                CapabilityRequest::ime(task.clone(), box_payload()),
                CapabilityRequest::ime(task.clone(), point),
                CapabilityRequest::dme(task.clone()),
                CapabilityRequest::mfe(task.clone()),
            ] {
                let request = with_qd(&request.variant(v), &qd);
                let mut ws = CapabilityWorkspace::new(&model, &request).unwrap();
                for (what, q) in &cases {
                    let g = generic(&model, &mut data, q, &qd, &request);
                    let k = ws.evaluate(&model, &mut data, q).cloned();
                    let label = format!("{} {a} {v:?}, {what}", request.set.name());
                    match (&k, &g) {
                        (Err(k), Err(g)) => {
                            // (Display, not ==: a NaN in the error is not equal to itself.)
                            assert_eq!(std::mem::discriminant(k), std::mem::discriminant(g), "{label}");
                            assert_eq!(k.to_string(), g.to_string(), "{label}");
                            checked += 1;
                        }
                        (Ok(k), Ok(g)) => assert_same_ellipsoid(k, g, 1e-9, &label),
                        _ => panic!("{label}: kernel {k:?} vs generic {g:?}"),
                    }
                    let gp = polytope_at(&model, &mut data, q, &qd, &request.task, &request.set, request.variant);
                    let kp = ws.evaluate_polytope_into(&model, &mut data, q);
                    match (kp, gp) {
                        (Err(k), Err(g)) => assert_eq!(k.to_string(), g.to_string(), "{label} (polytope)"),
                        (Ok(_), Ok(_)) => {}
                        (k, g) => panic!("{label} (polytope): kernel {:?} vs generic {:?}", k.map(|p| p.vertices().nrows()), g.map(|p| p.vertices().nrows())),
                    }
                }
                // A point mass has no rotational inertia: refused on moment axes, naming them.
                if axes == TaskAxes::ALL && matches!(request.set, CapabilitySet::Ime(p) if p == point) {
                    let e = ws.evaluate(&model, &mut data, &good).unwrap_err();
                    assert_eq!(e, CapabilityError::PayloadNotInvertibleOnAxes { axes: Some(axes) });
                }
            }
        }
    }
    assert!(checked > 50, "{checked}");
    // A floating-base model for a fixed-base workspace: refused, not mixed up.
    let (floating, fhand) = sat7_with_hand(Base::Floating);
    let mut fdata = floating.data();
    let mut ws = CapabilityWorkspace::new(&model, &CapabilityRequest::dme(Task::new(hand).torque_limits(limits))).unwrap();
    assert!(ws.evaluate(&floating, &mut fdata, &good).is_err());
    let _ = fhand;
}

/// A random fixed-base tree (prismatic and revolute joints, branches): the same sets where the
/// frame has enough joints, the same errors where it has not.
#[test]
fn random_trees_agree() {
    for seed in [3, 8, 21] {
        let model = random_tree(seed, 7, Base::Fixed);
        let frame = FrameId(model.frames().len() - 1);
        let mut data = model.data();
        let s = states(&model, 24, seed);
        for (request, what) in requests(frame, &TorqueLimits::FromModel) {
            let mut ws = CapabilityWorkspace::new(&model, &request).unwrap();
            for i in 0..s.len() {
                let (q, qd) = (s.q(i), s.v(i));
                ws.set_request(&model, with_qd(&request, qd)).unwrap();
                let g = generic(&model, &mut data, q, qd, &request);
                match (ws.evaluate(&model, &mut data, q), g) {
                    (Ok(k), Ok(g)) if g.is_bounded() => assert_same_ellipsoid(k, &g, 1e-8, &format!("tree {seed}: {what}, state {i}")),
                    (Ok(_), Ok(_)) => {}
                    (Err(k), Err(g)) => assert_eq!(k, g, "tree {seed}: {what}, state {i}"),
                    (k, g) => panic!("tree {seed}: {what}, state {i}: kernel {k:?} vs generic {g:?}"),
                }
            }
        }
    }
}

/// After one pass over the states, a second pass allocates nothing: every request kind (with a
/// non-zero `q̇`), ellipsoids and polytopes.
#[test]
fn fixed_kernel_allocates_nothing_after_a_pass() {
    let (model, hand, limits) = arm();
    let mut data = model.data();
    let s = States::bench(&model);
    let qd = vec![0.4, -0.3, 0.5, 0.2, -0.6, 0.3, 0.1];
    for (request, what) in requests(hand, &limits) {
        let mut ws = CapabilityWorkspace::new(&model, &with_qd(&request, &qd)).unwrap();
        let mut pass = |ws: &mut CapabilityWorkspace| {
            for i in 0..s.len() {
                let _ = ws.evaluate(&model, &mut data, s.q(i)).map(|e| e.semi_axes()[0]);
                let _ = ws.evaluate_polytope_into(&model, &mut data, s.q(i)).map(|p| p.vertices().nrows());
            }
        };
        pass(&mut ws);
        let allocations = count(|| pass(&mut ws));
        assert_eq!(allocations, 0, "{what}: allocations in the second pass over {} states", s.len());
    }
}
