//! The front door ([`CapabilityRequest`] evaluated by [`CapabilityWorkspace`]) against the
//! generic path built here from its parts — [`ImeTerms`] then [`ime`] / [`dme`] / [`mfe`], with
//! the payload's `W` assembled by hand from `c = R c_h`, `I_c = R I_h Rᵀ` (docs/theory.md §4.3) —
//! on seeded random fixed and floating trees and on sat7, every set, both variants, task subsets;
//! batches against loops of single calls, bit for bit; the request's validation.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Rotation3, Vector3};
use spacearm_capability::batch::{self, BatchOutputs};
use spacearm_capability::fixed_base::{self, ime_terms};
use spacearm_capability::free_flying::effective_payload_on_axes;
use spacearm_capability::{
    BatchError, BatchOptions, CapabilityError, CapabilityRequest, CapabilitySet, CapabilityWorkspace, Ellipsoid, EllipsoidBatch, ImeTerms, ImeVariant, OnError,
    PayloadInertia, Task, TaskAxes, TorqueLimits, dme, ime, mfe,
};
use spacearm_dynamics::{Data, DynamicsError, ModelData, Payload, effective_payload, frame_jacobian, frame_placement, free_flying_terms, gravity_torques};
use spacearm_model::{Base, FrameId, Model};
use spacearm_testutil::{Rng, random_tree, sat7_with_hand};

/// A generic-path oracle: the set at `q` for a task, set and variant.
type Generic<'a> = &'a dyn Fn(&Model, &mut Data, &[f64], &Task, &CapabilitySet, ImeVariant) -> Result<Ellipsoid, CapabilityError>;

const VARIANTS: [ImeVariant; 2] = [ImeVariant::Paper, ImeVariant::TorqueOptimal];

fn axes_sets() -> [(TaskAxes, &'static str); 4] {
    [
        (TaskAxes::ALL, "6-D"),
        (TaskAxes::LINEAR, "3-D linear"),
        (TaskAxes::ANGULAR, "3-D angular"),
        (TaskAxes::from_names(&["vx", "vz", "wy"]).unwrap(), "[vx, vz, wy]"),
    ]
}

/// A box of random size, off-axis CoM, turned by a random rotation: anisotropic, valid moments.
fn rigid_payload(rng: &mut Rng, mass: f64) -> Payload {
    let com = Vector3::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), rng.range(-0.3, 0.3));
    let s = Vector3::new(rng.range(0.1, 0.6), rng.range(0.1, 0.6), rng.range(0.1, 0.6));
    let principal = Matrix3::from_diagonal(&Vector3::new(s.y * s.y + s.z * s.z, s.x * s.x + s.z * s.z, s.x * s.x + s.y * s.y)) * (mass / 12.0);
    let r = Rotation3::new(rng.unit_vector3() * rng.range(0.0, 3.0));
    let inertia = r.matrix() * principal * r.matrix().transpose();
    Payload::new(mass, com, (inertia + inertia.transpose()) * 0.5).unwrap()
}

/// `W` about the hand point in world axes, by hand: `c = R c_h`, `I_c = R I_h Rᵀ`,
/// `W = [[m I, −m c̃], [m c̃, I_c − m c̃ c̃]]` (docs/theory.md §4.3).
fn w_by_hand(p: &Payload, r: &Matrix3<f64>) -> Matrix6<f64> {
    let (m, c, ic) = (p.mass(), r * p.com(), r * p.inertia() * r.transpose());
    let cx = Matrix3::new(0.0, -c.z, c.y, c.z, 0.0, -c.x, -c.y, c.x, 0.0);
    let mut w = Matrix6::zeros();
    w.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Matrix3::identity() * m));
    w.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-cx * m));
    w.fixed_view_mut::<3, 3>(3, 0).copy_from(&(cx * m));
    w.fixed_view_mut::<3, 3>(3, 3).copy_from(&(ic - cx * cx * m));
    w
}

/// The `W` the floating-base kernel must see at hand rotation `r`: the hand-frame payload
/// rotated with the hand (docs/theory.md §4.3).
fn floating_w(p: &Payload, r: &Matrix3<f64>) -> Matrix6<f64> {
    w_by_hand(p, r)
}

fn hand_rotation(model: &Model, data: &mut Data, q: &[f64], frame: FrameId) -> Matrix3<f64> {
    frame_placement(model, data, q, frame).unwrap().rot
}

/// `((x_tt)⁻¹)⁻¹`-free: the task block of a 6×6 `x` (rows and columns of `axes`).
fn task_block(x: &Matrix6<f64>, axes: &TaskAxes) -> DMatrix<f64> {
    let t = axes.indices();
    DMatrix::from_fn(t.len(), t.len(), |i, j| x[(t[i], t[j])])
}

/// `M_p` on `axes` of a payload inertia `x` (6×6): `((x⁻¹)_tt)⁻¹` by generic Cholesky inverses
/// when `x` is invertible, else the Schur complement (a point mass).
fn on_axes(x: &Matrix6<f64>, axes: &TaskAxes) -> DMatrix<f64> {
    match x.cholesky() {
        Some(c) if x.symmetric_eigenvalues().min() > 1e-9 * x.symmetric_eigenvalues().max() => {
            task_block(&c.inverse(), axes).cholesky().expect("a block of a positive definite matrix").inverse()
        }
        _ => effective_payload_on_axes(x, axes).unwrap(),
    }
}

/// The generic path of a fixed base at `(q, q̇)`: `ImeTerms`, `M_p` from `W` by hand, then `ime`,
/// `dme`, or `mfe` on `J`, `τ^lim`, `G(q)` (the static hold, either variant).
fn fixed_generic(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    task: &Task,
    set: &CapabilitySet,
    variant: ImeVariant,
) -> Result<Ellipsoid, CapabilityError> {
    match set {
        CapabilitySet::Ime(p) => {
            let terms = ime_terms(model, data, q, qd, task)?;
            let w = w_by_hand(p, &hand_rotation(model, data, q, task.frame));
            ime(&terms, &PayloadInertia::Matrix(on_axes(&w, &task.axes)), variant)
        }
        CapabilitySet::Dme => dme(&ime_terms(model, data, q, qd, task)?, variant),
        CapabilitySet::Mfe => {
            let j6 = frame_jacobian(model, data, q, task.frame)?;
            let j = task.axes.select_rows(&DMatrix::from_column_slice(6, j6.ncols(), j6.as_slice()))?;
            let g = DVector::from_column_slice(gravity_torques(model, data, q)?.as_slice());
            let TorqueLimits::Given(l) = &task.torque_limits else { panic!("tests give the limits") };
            mfe(&j, &DVector::from_column_slice(l), &g)
        }
    }
}

/// The generic path of a floating base at rest: `ImeTerms` of `J*`, `H*`; `M_p` from `W·S`
/// (`(W⁻¹ + K⁻¹)_tt` inverted for an invertible `W`) or `K` (MFE).
fn floating_generic(model: &Model, data: &mut Data, q: &[f64], task: &Task, set: &CapabilitySet, variant: ImeVariant) -> Result<Ellipsoid, CapabilityError> {
    let r = hand_rotation(model, data, q, task.frame);
    let ff = free_flying_terms(model, data, q, task.frame)?.clone();
    let j6 = DMatrix::from_column_slice(6, ff.j_star.ncols(), ff.j_star.as_slice());
    let TorqueLimits::Given(l) = &task.torque_limits else { panic!("tests give the limits") };
    let terms = ImeTerms::at_rest(task.axes.select_rows(&j6)?, ff.h_star.clone(), DVector::from_column_slice(l));
    let inverse_of = |x: &Matrix6<f64>| x.cholesky().filter(|_| x.symmetric_eigenvalues().min() > 1e-9 * x.symmetric_eigenvalues().max()).map(|c| c.inverse());
    match set {
        CapabilitySet::Ime(p) => {
            let w = floating_w(p, &r);
            let mp = match (inverse_of(&w), inverse_of(&ff.k)) {
                (Some(w_inv), Some(k_inv)) => task_block(&(w_inv + k_inv), &task.axes).cholesky().unwrap().inverse(),
                _ => effective_payload_on_axes(&effective_payload(&ff, &w)?, &task.axes)?,
            };
            ime(&terms, &PayloadInertia::Matrix(mp), variant)
        }
        CapabilitySet::Mfe => ime(&terms, &PayloadInertia::Matrix(on_axes(&ff.k, &task.axes)), variant),
        CapabilitySet::Dme => dme(&terms, variant),
    }
}

fn rel(a: f64, b: f64) -> f64 {
    if a == b { 0.0 } else { (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE) }
}

/// Same set to `tol` relative: emptiness, r², center, semi-axes, index, shape, axes (up to sign,
/// where the semi-axes are separated).
fn assert_close(g: &Ellipsoid, f: &Ellipsoid, tol: f64, what: &str) {
    let m = g.dim();
    assert_eq!(f.dim(), m, "{what}: dimension");
    assert_eq!(g.is_empty(), f.is_empty(), "{what}: empty (r² {} vs {})", g.residual_sq(), f.residual_sq());
    assert!((g.residual_sq() - f.residual_sq()).abs() <= tol * g.residual_sq().max(1e-3), "{what}: r² {} vs {}", g.residual_sq(), f.residual_sq());
    let scale = g.semi_axes().iter().chain(g.center().iter()).filter(|x| x.is_finite()).fold(0.0f64, |a, x| a.max(x.abs()));
    assert!((g.center() - f.center()).amax() <= tol * scale.max(1e-300), "{what}: center {} vs {}", g.center(), f.center());
    for k in 0..m {
        assert!(rel(g.semi_axes()[k], f.semi_axes()[k]) < tol, "{what}: semi-axis {k}: {} vs {}", g.semi_axes()[k], f.semi_axes()[k]);
    }
    let (gi, fi) = (g.index().unwrap(), f.index().unwrap());
    assert!(rel(gi, fi) < tol, "{what}: index {gi} vs {fi}");
    let (gs, fs) = (g.shape(), f.shape());
    assert!((&gs - &fs).amax() <= tol * gs.amax(), "{what}: shape AᵀA");
    if g.is_empty() {
        return;
    }
    for k in 0..m {
        let gap = (0..m).filter(|&j| j != k).map(|j| rel(g.semi_axes()[j], g.semi_axes()[k])).fold(f64::INFINITY, f64::min);
        if gap < 1e-3 || !g.semi_axes()[k].is_finite() {
            continue;
        }
        let (a, b) = (g.axes().column(k), f.axes().column(k));
        let d = (a - b).norm().min((a + b).norm());
        assert!(d < tol / gap.min(1.0), "{what}: axis {k} differs by {d:e} (gap {gap:e})");
    }
}

fn sets(payloads: &[Payload]) -> Vec<CapabilitySet> {
    let mut s: Vec<CapabilitySet> = payloads.iter().copied().map(CapabilitySet::Ime).collect();
    s.extend([CapabilitySet::Dme, CapabilitySet::Mfe]);
    s
}

fn label(set: &CapabilitySet) -> String {
    match set {
        CapabilitySet::Ime(p) => format!("IME {:.1} kg", p.mass()),
        other => other.name().to_uppercase(),
    }
}

/// Every set, variant and task subset at `q`: the front door equals `generic`, or gives its error.
#[allow(clippy::too_many_arguments)]
fn compare(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: Option<&[f64]>,
    frame: FrameId,
    limits: &[f64],
    payloads: &[Payload],
    tol: f64,
    what: &str,
    generic: Generic<'_>,
) -> usize {
    let mut compared = 0;
    for (axes, axes_name) in axes_sets() {
        let task = Task::new(frame).axes(axes).torque_limits(TorqueLimits::Given(limits.to_vec()));
        for set in sets(payloads) {
            for variant in VARIANTS {
                let mut request = CapabilityRequest::new(set, task.clone()).variant(variant);
                if let (Some(qd), false) = (qd, matches!(set, CapabilitySet::Mfe)) {
                    request = request.qd(qd.to_vec());
                }
                let what = format!("{what} {axes_name} {variant:?} {}", label(&set));
                let front = CapabilityWorkspace::new(model, &request).and_then(|mut ws| ws.evaluate(model, data, q).cloned());
                // The model-level paths name the task axes of a payload without inertia on them.
                let generic = generic(model, data, q, &task, &set, variant).map_err(|e| match e {
                    CapabilityError::PayloadNotInvertibleOnAxes { axes: None } => CapabilityError::PayloadNotInvertibleOnAxes { axes: Some(axes) },
                    other => other,
                });
                match (generic, front) {
                    (Ok(g), Ok(f)) => {
                        assert_close(&g, &f, tol, &what);
                        compared += 1;
                    }
                    (Err(g), Err(f)) => assert_eq!(g, f, "{what}: errors"),
                    (g, f) => panic!("{what}: generic {g:?}, front door {f:?}"),
                }
            }
        }
    }
    compared
}

#[test]
fn front_door_equals_the_generic_path_on_random_fixed_trees() {
    let mut compared = 0;
    for seed in 0..6u64 {
        let n = 6 + (seed as usize % 3);
        let model = random_tree(300 + seed, n, Base::Fixed);
        let frame = FrameId(model.frames().len() - 1);
        let mut data = model.data();
        let mut rng = Rng(700 + seed);
        let limits: Vec<f64> = (0..n).map(|_| rng.range(300.0, 900.0)).collect();
        let payloads = [Payload::point_mass(rng.range(0.5, 5.0)).unwrap(), rigid_payload(&mut rng, 5.0), rigid_payload(&mut rng, 40.0)];
        for trial in 0..3 {
            let q = rng.vec(n, -2.0, 2.0);
            let qd = (trial > 0).then(|| rng.vec(n, -0.5, 0.5));
            let zero = vec![0.0; n];
            let generic = |m: &Model, d: &mut Data, q: &[f64], t: &Task, s: &CapabilitySet, v: ImeVariant| {
                let qd = if matches!(s, CapabilitySet::Mfe) { &zero[..] } else { qd.as_deref().unwrap_or(&zero) };
                fixed_generic(m, d, q, qd, t, s, v)
            };
            compared += compare(&model, &mut data, &q, qd.as_deref(), frame, &limits, &payloads, 1e-8, &format!("fixed seed {seed}"), &generic);
        }
    }
    assert!(compared > 150, "only {compared} successful comparisons");
}

#[test]
fn front_door_equals_the_generic_path_on_random_floating_trees_and_sat7() {
    let mut compared = 0;
    for seed in 0..4u64 {
        let n = 6 + (seed as usize % 3);
        let model = random_tree(500 + seed, n, Base::Floating);
        let frame = FrameId(model.frames().len() - 1);
        let mut data = model.data();
        let mut rng = Rng(800 + seed);
        let limits: Vec<f64> = (0..n).map(|_| rng.range(5.0, 50.0)).collect();
        let payloads = [Payload::point_mass(rng.range(0.5, 20.0)).unwrap(), rigid_payload(&mut rng, 5.0), rigid_payload(&mut rng, 200.0)];
        let q = rng.vec(n, -2.0, 2.0);
        compared += compare(&model, &mut data, &q, None, frame, &limits, &payloads, 1e-9, &format!("floating seed {seed}"), &floating_generic);
    }
    let (model, hand) = sat7_with_hand(Base::Floating);
    let mut data = model.data();
    data.set_base_pose([1.0, -2.0, 0.5], [0.1, 0.2, 0.3, 0.927_361_849_549_570_4]).unwrap();
    let limits = model.effort_limits();
    let mut rng = Rng(9);
    let payloads = [Payload::point_mass(100.0).unwrap(), rigid_payload(&mut rng, 100.0)];
    for q in [[0.1, -0.9, 0.7, 1.1, -0.3, 0.5, 0.2], [1.2, 0.4, -2.0, 0.8, 2.5, -1.1, 0.3]] {
        compared += compare(&model, &mut data, &q, None, hand, &limits, &payloads, 1e-9, "sat7", &floating_generic);
    }
    assert!(compared > 150, "only {compared} successful comparisons");
}

/// Every number of an ellipsoid as bits (the shape matrix included).
fn bits(e: &Ellipsoid) -> Vec<u64> {
    let mut v: Vec<u64> = e.center().iter().chain(e.semi_axes().iter()).chain(e.axes().iter()).chain(e.shape().iter()).map(|x| x.to_bits()).collect();
    v.extend([e.residual_sq().to_bits(), e.index().map_or(u64::MAX, f64::to_bits), u64::from(e.is_empty())]);
    v
}

/// `k` postures in `[-2.5, 2.5]`, with the singular straight arm (`q = 0`) at `singular`.
fn postures(nq: usize, k: usize, seed: u64, singular: &[usize]) -> Vec<f64> {
    let mut rng = Rng(seed);
    let mut qs = rng.vec(nq * k, -2.5, 2.5);
    for &i in singular {
        qs[i * nq..(i + 1) * nq].fill(0.0);
    }
    qs
}

/// `evaluate_batch` and `evaluate_batch_into` (both `on_error` modes, with a direction) equal a
/// loop of single `evaluate` calls bit for bit, failures included.
fn check_batch(model: &Model, data: &mut Data, request: &CapabilityRequest, qs: &[f64], what: &str) -> usize {
    let nq = model.nq();
    let mut ws = CapabilityWorkspace::new(model, request).unwrap();
    let looped: Vec<Result<Ellipsoid, CapabilityError>> = qs.chunks(nq).map(|q| ws.evaluate(model, data, q).cloned()).collect();
    let first_bad = looped.iter().position(Result::is_err);
    let batch = ws.evaluate_batch(model, data, qs).unwrap();
    assert_eq!(batch.len(), looped.len());
    for (i, (b, l)) in batch.iter().zip(&looped).enumerate() {
        match (b, l) {
            (Ok(b), Ok(l)) => assert_eq!(bits(b), bits(l), "{what}: posture {i}"),
            (Err(b), Err(l)) => assert_eq!(b, l, "{what}: posture {i}"),
            _ => panic!("{what}: posture {i}: batch {b:?}, loop {l:?}"),
        }
    }
    let m = ws.dim();
    let direction = DVector::from_fn(m, |i, _| 1.0 + i as f64);
    let mut out = EllipsoidBatch::default();
    let options = BatchOptions { on_error: OnError::Nan, direction: Some(&direction) };
    ws.evaluate_batch_into(model, data, qs, &mut out, options, || false).unwrap();
    assert_eq!((out.postures(), out.dim), (looped.len(), m));
    for (i, l) in looped.iter().enumerate() {
        let row = |v: &[f64], w: usize| v[i * w..(i + 1) * w].iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let length = out.length.as_ref().unwrap()[i];
        match l {
            Ok(e) => {
                assert!(out.valid[i], "{what}: posture {i} valid");
                assert_eq!(row(&out.center, m), e.center().iter().map(|x| x.to_bits()).collect::<Vec<_>>(), "{what}: center {i}");
                assert_eq!(row(&out.semi_axes, m), e.semi_axes().iter().map(|x| x.to_bits()).collect::<Vec<_>>(), "{what}: semi-axes {i}");
                let axes_row_major: Vec<u64> = (0..m).flat_map(|r| (0..m).map(move |c| (r, c))).map(|(r, c)| e.axes()[(r, c)].to_bits()).collect();
                assert_eq!(row(&out.axes, m * m), axes_row_major, "{what}: axes {i}");
                assert_eq!(out.index[i].to_bits(), e.index().unwrap().to_bits(), "{what}: index {i}");
                assert_eq!(out.residual_sq[i].to_bits(), e.residual_sq().to_bits(), "{what}: r² {i}");
                assert_eq!(out.empty[i], e.is_empty(), "{what}: empty {i}");
                assert_eq!(length.to_bits(), e.length_along(&direction).unwrap().to_bits(), "{what}: length {i}");
            }
            Err(_) => {
                assert!(!out.valid[i] && !out.empty[i], "{what}: posture {i} invalid");
                assert!(out.center[i * m..(i + 1) * m].iter().chain(&out.semi_axes[i * m..(i + 1) * m]).all(|x| x.is_nan()) && length.is_nan());
            }
        }
    }
    // Stop: the first failing posture by index, with its error.
    let stopped = ws.evaluate_batch_into(model, data, qs, &mut out, BatchOptions::default(), || false);
    match (first_bad, stopped) {
        (None, Ok(())) => {}
        (Some(i), Err(BatchError::Posture { index, error })) => {
            assert_eq!(index, i, "{what}: first failing posture");
            assert_eq!(Err(&error), looped[i].as_ref(), "{what}: its error");
        }
        (f, s) => panic!("{what}: first failing {f:?}, batch {s:?}"),
    }
    looped.iter().filter(|r| r.is_ok()).count()
}

#[test]
fn batches_equal_loops_of_single_calls_bit_for_bit() {
    // Floating: 600 postures (three blocks), singular ones among them, a base pose in the data.
    let (model, hand) = sat7_with_hand(Base::Floating);
    let mut data = model.data();
    data.set_base_pose([0.5, 0.0, -1.0], [0.0, 0.0, 0.6, 0.8]).unwrap();
    let qs = postures(7, 600, 21, &[5, 257, 599]);
    let payload = rigid_payload(&mut Rng(4), 100.0);
    let mut ok = 0;
    for (axes, name) in [(TaskAxes::ALL, "6-D"), (TaskAxes::LINEAR, "3-D")] {
        for variant in VARIANTS {
            for set in [CapabilitySet::Ime(payload), CapabilitySet::Dme, CapabilitySet::Mfe] {
                let request = CapabilityRequest::new(set, Task::new(hand).axes(axes)).variant(variant);
                ok += check_batch(&model, &mut data, &request, &qs, &format!("sat7 floating {name} {variant:?} {}", set.name()));
            }
        }
    }
    // Fixed, with gravity (r² > 0, centers off zero) and joint velocities.
    let (mut model, hand) = sat7_with_hand(Base::Fixed);
    model.set_gravity(Vector3::new(0.0, 0.0, -1.62)).unwrap();
    let mut data = model.data();
    let qs = postures(7, 300, 22, &[0, 299]);
    let qd: Vec<f64> = Rng(5).vec(7, -0.3, 0.3);
    for variant in VARIANTS {
        for set in [CapabilitySet::Ime(payload), CapabilitySet::Dme, CapabilitySet::Mfe] {
            let task = Task::new(hand).axes(TaskAxes::LINEAR).torque_limits(TorqueLimits::Given(vec![2000.0; 7]));
            let mut request = CapabilityRequest::new(set, task).variant(variant);
            if !matches!(set, CapabilitySet::Mfe) {
                request = request.qd(qd.clone());
            }
            ok += check_batch(&model, &mut data, &request, &qs, &format!("sat7 fixed {variant:?} {}", set.name()));
        }
    }
    assert!(ok > 4000, "only {ok} successful postures");
}

/// Postures of `model` whose hand rotations differ pairwise by more than 0.5 rad.
fn turned_postures(model: &Model, frame: FrameId, seed: u64, count: usize) -> (Vec<f64>, Vec<Matrix3<f64>>) {
    let (nq, mut data, mut rng) = (model.nq(), model.data(), Rng(seed));
    let (mut qs, mut rots) = (Vec::new(), Vec::<Matrix3<f64>>::new());
    while rots.len() < count {
        let q = rng.vec(nq, -2.0, 2.0);
        let r = hand_rotation(model, &mut data, &q, frame);
        let angle = |a: &Matrix3<f64>| ((((a.transpose() * r).trace() - 1.0) / 2.0).clamp(-1.0, 1.0)).acos();
        if angle(&Matrix3::identity()) > 0.5 && rots.iter().all(|a| angle(a) > 0.5) {
            qs.extend(q);
            rots.push(r);
        }
    }
    (qs, rots)
}

/// The hand-frame payload: an off-axis CoM and an anisotropic inertia (given in the hand frame)
/// give, at postures with different hand rotations, the set of `W` built from `R c_h`,
/// `R I_h Rᵀ`; the batch equals the loop; and a world-fixed payload (no rotation) gives another
/// set, so the rotation does happen.
fn hand_frame_payload(model: &Model, frame: FrameId, limits: Vec<f64>, generic: Generic<'_>, rotates: bool) {
    let payload = Payload::new(30.0, Vector3::new(0.15, -0.1, 0.3), Matrix3::new(0.9, 0.1, -0.05, 0.1, 0.6, 0.02, -0.05, 0.02, 0.4)).unwrap();
    let (qs, rots) = turned_postures(model, frame, 77, 6);
    let mut model = model.clone();
    model.set_gravity(Vector3::zeros()).unwrap(); // the payload's rotation acts through M_p alone
    let model = &model;
    let mut data = model.data();
    for (axes, name) in [(TaskAxes::ALL, "6-D"), (TaskAxes::LINEAR, "3-D")] {
        let task = Task::new(frame).axes(axes).torque_limits(TorqueLimits::Given(limits.clone()));
        let request = CapabilityRequest::ime(task.clone(), payload);
        let mut ws = CapabilityWorkspace::new(model, &request).unwrap();
        let batch = ws.evaluate_batch(model, &data, &qs).unwrap();
        let mut differs = 0;
        for (i, q) in qs.chunks(model.nq()).enumerate() {
            let what = format!("{name} posture {i}");
            let single = ws.evaluate(model, &mut data, q).unwrap().clone();
            assert_eq!(bits(batch[i].as_ref().unwrap()), bits(&single), "{what}: batch vs loop");
            let by_hand = generic(model, &mut data, q, &task, &CapabilitySet::Ime(payload), ImeVariant::Paper).unwrap();
            assert_close(&by_hand, &single, 1e-8, &format!("{what} (R c_h, R I_h Rᵀ)"));
            // The same payload fixed in world axes: W from c_h, I_h unrotated.
            let world_fixed = ime(
                &ime_terms_of(model, &mut data, q, &task),
                &PayloadInertia::Matrix(on_axes(&w_by_hand(&payload, &Matrix3::identity()), &axes)),
                ImeVariant::Paper,
            );
            if let Ok(world_fixed) = world_fixed {
                let d = (0..axes.dim()).map(|k| rel(world_fixed.semi_axes()[k], single.semi_axes()[k])).fold(0.0, f64::max);
                if d > 1e-3 {
                    differs += 1;
                }
            }
            assert!((rots[i] - Matrix3::identity()).amax() > 0.1);
        }
        if rotates {
            assert_eq!(differs, qs.len() / model.nq(), "{name}: a world-fixed payload must give other sets at every turned posture");
        }
    }
}

/// [`ImeTerms`] of either base at `q` (fixed: at rest with the data's gravity; floating: `J*`,
/// `H*`), for the world-fixed comparison.
fn ime_terms_of(model: &Model, data: &mut Data, q: &[f64], task: &Task) -> ImeTerms {
    if model.is_floating() {
        spacearm_capability::free_flying::ime_terms(model, data, q, task).unwrap()
    } else {
        ime_terms(model, data, q, &vec![0.0; model.nq()], task).unwrap()
    }
}

#[test]
fn fixed_base_payloads_are_in_the_hand_frame() {
    let (model, hand) = sat7_with_hand(Base::Fixed);
    let generic = |m: &Model, d: &mut Data, q: &[f64], t: &Task, s: &CapabilitySet, v: ImeVariant| fixed_generic(m, d, q, &[0.0; 7], t, s, v);
    hand_frame_payload(&model, hand, vec![4000.0; 7], &generic, true);
}

#[test]
fn floating_base_payloads_are_in_the_hand_frame() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    hand_frame_payload(&model, hand, model.effort_limits(), &floating_generic, true);
}

#[test]
fn a_point_mass_on_force_axes_is_m_times_identity_at_any_rotation() {
    let p = Payload::point_mass(3.5).unwrap();
    for seed in 0..5 {
        let r = *Rotation3::new(Rng(seed).unit_vector3() * 2.0).matrix();
        assert_eq!(fixed_base::payload_inertia(&p, &r, &TaskAxes::LINEAR).unwrap(), PayloadInertia::Mass(3.5));
        assert_eq!(fixed_base::payload_inertia(&p, &r, &TaskAxes::from_names(&["vx", "vz"]).unwrap()).unwrap(), PayloadInertia::Mass(3.5));
    }
    // A rigid payload is a matrix, and turning the hand changes it.
    let rigid = rigid_payload(&mut Rng(3), 10.0);
    let r = *Rotation3::new(Vector3::new(0.3, -1.0, 0.4)).matrix();
    let (PayloadInertia::Matrix(a), PayloadInertia::Matrix(b)) =
        (fixed_base::payload_inertia(&rigid, &Matrix3::identity(), &TaskAxes::ALL).unwrap(), fixed_base::payload_inertia(&rigid, &r, &TaskAxes::ALL).unwrap())
    else {
        panic!("a rigid payload's M_p is a matrix")
    };
    assert!((&a - &b).amax() > 1e-2 * a.amax());
    assert!((&b - DMatrix::from_column_slice(6, 6, w_by_hand(&rigid, &r).as_slice())).amax() <= 1e-12 * b.amax());
}

#[test]
fn the_fixed_base_mfe_is_the_static_hold_for_both_variants() {
    // Redundant: 7 joints, 3 task axes. The torque-optimal variant has no null-space
    // acceleration to choose in a static hold, so both variants give Eq. 21 with G(q).
    let (model, hand) = sat7_with_hand(Base::Fixed);
    let mut data = model.data();
    let q = [0.1, -0.9, 0.7, 1.1, -0.3, 0.5, 0.2];
    let task = Task::new(hand).axes(TaskAxes::LINEAR).torque_limits(TorqueLimits::Given(vec![900.0; 7]));
    let mut paper = CapabilityWorkspace::new(&model, &CapabilityRequest::mfe(task.clone())).unwrap();
    let mut optimal = CapabilityWorkspace::new(&model, &CapabilityRequest::mfe(task.clone()).variant(ImeVariant::TorqueOptimal)).unwrap();
    let p = paper.evaluate(&model, &mut data, &q).unwrap().clone();
    assert_eq!(bits(&p), bits(optimal.evaluate(&model, &mut data, &q).unwrap()));
    assert!(p.residual_sq() > 0.0, "the hold against gravity is in the bias");
    // What the torque-optimal variant would make of an immovable payload (M_p → ∞, no gravity):
    // a strictly larger set than the MFE, so it is not offered as the MFE.
    let mut model = model.clone();
    model.set_gravity(Vector3::zeros()).unwrap();
    let mfe0 = paper.evaluate(&model, &mut data, &q).unwrap().clone();
    let heavy = Payload::new(1e9, Vector3::zeros(), Matrix3::identity() * 1e9).unwrap();
    let mut limit = CapabilityWorkspace::new(&model, &CapabilityRequest::ime(task, heavy).variant(ImeVariant::TorqueOptimal)).unwrap();
    let limit = limit.evaluate(&model, &mut data, &q).unwrap().clone();
    let mut rng = Rng(8);
    let mut larger = 0;
    for _ in 0..50 {
        let d = DVector::from_vec(rng.vec(3, -1.0, 1.0));
        let (l, m) = (limit.length_along(&d).unwrap(), mfe0.length_along(&d).unwrap());
        assert!(l >= m * (1.0 - 1e-9), "the M_p → ∞ torque-optimal set contains the MFE");
        larger += usize::from(l > m * 1.01);
    }
    assert!(larger > 0, "and is larger somewhere for N > M");
}

#[test]
fn requests_are_validated_naming_the_field() {
    let (fixed, hand) = sat7_with_hand(Base::Fixed);
    let (floating, _) = sat7_with_hand(Base::Floating);
    let p = Payload::point_mass(1.0).unwrap();
    let task = Task::new(hand).axes(TaskAxes::LINEAR);
    let argument = |r: Result<CapabilityWorkspace, CapabilityError>| match r {
        Err(CapabilityError::Shape { argument, .. } | CapabilityError::NonFinite { argument, .. }) => argument,
        other => panic!("expected a shape or non-finite error, got {other:?}"),
    };
    assert_eq!(argument(CapabilityWorkspace::new(&fixed, &CapabilityRequest::ime(task.clone(), p).qd(vec![0.0; 6]))), "qd");
    assert_eq!(argument(CapabilityWorkspace::new(&fixed, &CapabilityRequest::dme(task.clone()).qd(vec![0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]))), "qd");
    assert_eq!(argument(CapabilityWorkspace::new(&fixed, &CapabilityRequest::mfe(task.clone()).qd(vec![0.0; 7]))), "qd");
    assert_eq!(argument(CapabilityWorkspace::new(&floating, &CapabilityRequest::ime(task.clone(), p).qd(vec![0.0; 7]))), "qd");
    assert!(CapabilityWorkspace::new(&fixed, &CapabilityRequest::ime(task.clone(), p).qd(vec![0.1; 7])).is_ok());
    let limits = |l: Vec<f64>| task.clone().torque_limits(TorqueLimits::Given(l));
    assert_eq!(argument(CapabilityWorkspace::new(&fixed, &CapabilityRequest::dme(limits(vec![10.0; 6])))), "torque_limits");
    let zero = CapabilityRequest::dme(limits(vec![10.0, 10.0, 0.0, 10.0, 10.0, 10.0, 10.0]));
    let joint = fixed.bodies()[2].joint.name.clone();
    assert_eq!(zero.validate(&fixed).unwrap_err(), CapabilityError::GivenTorqueLimit { index: 2, joint, value: 0.0 });
    assert_eq!(
        CapabilityWorkspace::new(&floating, &CapabilityRequest::dme(Task::new(FrameId(999)))).unwrap_err(),
        CapabilityError::Dynamics(DynamicsError::BadFrameId(999))
    );
    // A joint without an effort limit, limits taken from the model.
    let bare = random_tree(3, 4, Base::Fixed);
    let mut description = bare.description().clone();
    description.joints.iter_mut().for_each(|j| j.limits.effort = f64::INFINITY);
    let unlimited = description.build(Base::Fixed).unwrap();
    let req = CapabilityRequest::dme(Task::new(FrameId(unlimited.frames().len() - 1)));
    assert!(matches!(CapabilityWorkspace::new(&unlimited, &req).unwrap_err(), CapabilityError::MissingEffortLimit { .. }));
    // A refused set_request keeps the old request.
    let good = CapabilityRequest::ime(task.clone(), p);
    let mut ws = CapabilityWorkspace::new(&floating, &good).unwrap();
    assert!(ws.set_request(&floating, CapabilityRequest::dme(task.clone()).qd(vec![0.0; 7])).is_err());
    assert_eq!(ws.request(), &good);
    // Batch inputs: qs not k × nq, a bad direction.
    let data = floating.data();
    assert!(matches!(ws.evaluate_batch(&floating, &data, &[0.0; 10]), Err(CapabilityError::Shape { argument: "qs", .. })));
    let mut out = EllipsoidBatch::default();
    let mut bad = |d: Vec<f64>| {
        let d = DVector::from_vec(d);
        match ws.evaluate_batch_into(&floating, &data, &[0.1; 14], &mut out, BatchOptions { on_error: OnError::Stop, direction: Some(&d) }, || false) {
            Err(BatchError::Input(
                CapabilityError::Shape { argument, .. } | CapabilityError::NonFinite { argument, .. } | CapabilityError::ZeroDirection { argument },
            )) => argument,
            other => panic!("expected an input error, got {other:?}"),
        }
    };
    assert_eq!(bad(vec![1.0, 0.0]), "direction");
    assert_eq!(bad(vec![0.0; 3]), "direction");
    assert_eq!(bad(vec![1.0, f64::NAN, 0.0]), "direction");
}

#[test]
fn set_request_switches_sets_and_tasks() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let mut data = model.data();
    let q = [0.1, -0.9, 0.7, 1.1, -0.3, 0.5, 0.2];
    let p = rigid_payload(&mut Rng(2), 50.0);
    let requests = [
        CapabilityRequest::ime(Task::new(hand), p),
        CapabilityRequest::dme(Task::new(hand)).variant(ImeVariant::TorqueOptimal),
        CapabilityRequest::mfe(Task::new(hand).axes(TaskAxes::LINEAR)),
        CapabilityRequest::ime(Task::new(hand).axes(TaskAxes::ANGULAR), p),
    ];
    let mut ws = CapabilityWorkspace::new(&model, &requests[0]).unwrap();
    for r in &requests {
        ws.set_request(&model, r.clone()).unwrap();
        let switched = bits(ws.evaluate(&model, &mut data, &q).unwrap());
        let fresh = bits(CapabilityWorkspace::new(&model, r).unwrap().evaluate(&model, &mut data, &q).unwrap());
        assert_eq!(switched, fresh, "{}", r.set.name());
        assert_eq!(ws.ellipsoid().dim(), r.task.axes.dim());
    }
    // Fixed base: q̇ comes and goes with the request, the task stays.
    let (model, hand) = sat7_with_hand(Base::Fixed);
    let mut data = model.data();
    let task = Task::new(hand).axes(TaskAxes::LINEAR).torque_limits(TorqueLimits::Given(vec![3000.0; 7]));
    let requests = [
        CapabilityRequest::ime(task.clone(), p).qd(vec![0.3; 7]),
        CapabilityRequest::dme(task.clone()),
        CapabilityRequest::dme(task.clone()).qd(vec![-0.2; 7]),
        CapabilityRequest::mfe(task.clone()).variant(ImeVariant::TorqueOptimal),
        CapabilityRequest::ime(task.axes(TaskAxes::ALL), p),
    ];
    let mut ws = CapabilityWorkspace::new(&model, &requests[0]).unwrap();
    for r in &requests {
        ws.set_request(&model, r.clone()).unwrap();
        let switched = bits(ws.evaluate(&model, &mut data, &q).unwrap());
        let fresh = bits(CapabilityWorkspace::new(&model, r).unwrap().evaluate(&model, &mut data, &q).unwrap());
        assert_eq!(switched, fresh, "fixed {} {:?}", r.set.name(), r.qd);
    }
}

#[test]
fn the_runner_reports_the_first_failing_posture_and_interrupts() {
    // batch::run on a toy row: posture i fails when q[0] < 0; writes 2·q.
    let k = 1000;
    let qs: Vec<f64> = (0..k).map(|i| if i == 613 || i == 900 { -1.0 } else { i as f64 }).collect();
    let row = |_: &mut (), q: &[f64], out: &mut [&mut [f64]; 1]| {
        if q[0] < 0.0 {
            return Err(q[0]);
        }
        out[0][0] = 2.0 * q[0];
        Ok(())
    };
    let (mut field, mut valid) = (vec![0.0; k], vec![false; k]);
    let out = BatchOutputs { fields: [&mut field[..]], widths: [1], valid: &mut valid };
    assert_eq!(batch::run(&(), &qs, 1, out, OnError::Stop, || false, row), Err(BatchError::Posture { index: 613, error: -1.0 }));
    let out = BatchOutputs { fields: [&mut field[..]], widths: [1], valid: &mut valid };
    assert_eq!(batch::run(&(), &qs, 1, out, OnError::Nan, || false, row), Ok(()));
    assert!(field[613].is_nan() && !valid[613] && valid[612] && field[999] == 1998.0);
    let out = BatchOutputs { fields: [&mut field[..]], widths: [1], valid: &mut valid };
    assert_eq!(batch::run(&(), &qs, 1, out, OnError::Nan, || true, row), Err(BatchError::Interrupted));
    let out = BatchOutputs { fields: [&mut field[..10]], widths: [1], valid: &mut valid };
    assert!(matches!(batch::run(&(), &qs, 1, out, OnError::Nan, || false, row), Err(BatchError::Input(CapabilityError::Shape { argument: "outputs", .. }))));
}
