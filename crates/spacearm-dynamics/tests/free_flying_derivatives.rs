//! `free_flying_derivatives` (docs/theory.md §4.3, "Derivatives of J* and H*"): the analytic
//! `∂J*/∂q_k`, `∂H*/∂q_k` against central differences of `jstar_hstar`, on sat7 and on random
//! trees (prismatic joints included), at a far base pose, plus symmetry, errors and no
//! allocation after the first call.

use nalgebra::{DMatrix, Matrix3, Matrix6, Rotation3, UnitQuaternion};
use spacearm_dynamics::*;
use spacearm_model::{Base, FrameId, Model};
use spacearm_testutil::{CountingAllocator, Rng, count, random_tree, sat7_with_hand};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

const STEP: f64 = 1e-6;
/// Relative agreement with central differences, against the norm of the matrix differentiated
/// (the differences' truncation error is ~h² ≈ 1e-12, their rounding ~ε/h ≈ 1e-10).
const TOL: f64 = 1e-7;

fn to_dm(a: &nalgebra::Matrix6xX<f64>) -> DMatrix<f64> {
    DMatrix::from_column_slice(6, a.ncols(), a.as_slice())
}

/// `(∂J*/∂q_k, ∂H*/∂q_k)` for every k by central differences of `jstar_hstar`.
fn central(model: &Model, data: &mut Data, q: &[f64], frame: FrameId) -> (Vec<DMatrix<f64>>, Vec<DMatrix<f64>>) {
    let mut dj = Vec::new();
    let mut dh = Vec::new();
    for k in 0..q.len() {
        let mut qp = q.to_vec();
        qp[k] += STEP;
        let p = jstar_hstar(model, data, &qp, frame).unwrap().clone();
        qp[k] = q[k] - STEP;
        let m = jstar_hstar(model, data, &qp, frame).unwrap().clone();
        dj.push((to_dm(&p.j_star) - to_dm(&m.j_star)) / (2.0 * STEP));
        dh.push((&p.h_star - &m.h_star) / (2.0 * STEP));
    }
    (dj, dh)
}

/// `∂K/∂q_k` for every k by central differences of `free_flying_terms`.
fn central_k(model: &Model, data: &mut Data, q: &[f64], frame: FrameId) -> Vec<Matrix6<f64>> {
    (0..q.len())
        .map(|k| {
            let mut qp = q.to_vec();
            qp[k] += STEP;
            let p = free_flying_terms(model, data, &qp, frame).unwrap().k;
            qp[k] = q[k] - STEP;
            let m = free_flying_terms(model, data, &qp, frame).unwrap().k;
            (p - m) / (2.0 * STEP)
        })
        .collect()
}

/// Checks the analytic derivatives at `q` against central differences; returns the worst relative
/// error (∂J* against |J*|, ∂H* against |H*|, Frobenius norms).
fn check(model: &Model, data: &mut Data, q: &[f64], frame: FrameId, what: &str) -> f64 {
    let jh = jstar_hstar(model, data, q, frame).unwrap().clone();
    let (jn, hn) = (jh.j_star.norm().max(1e-300), jh.h_star.norm().max(1e-300));
    let (fj, fh) = central(model, data, q, frame);
    let fk = central_k(model, data, q, frame);
    let kn = free_flying_terms(model, data, q, frame).unwrap().k.norm();
    let d = free_flying_derivatives(model, data, q, frame).unwrap();
    let n = q.len();
    assert_eq!(d.n(), n);
    assert_eq!(d.frame(), frame);
    assert_eq!((d.dj_star().len(), d.dh_star().len()), (n, n));
    let mut worst: f64 = 0.0;
    for k in 0..n {
        let (aj, ah) = (to_dm(&d.dj_star()[k]), &d.dh_star()[k]);
        assert_eq!(ah.shape(), (n, n));
        assert_eq!(ah, &ah.transpose(), "{what}: ∂H*/∂q_{k} not exactly symmetric");
        let ej = (&aj - &fj[k]).norm() / jn;
        let eh = (ah - &fh[k]).norm() / hn;
        assert!(ej <= TOL, "{what}: ∂J*/∂q_{k} relative error {ej:e}\nanalytic {aj:.6}\ncentral {:.6}", fj[k]);
        assert!(eh <= TOL, "{what}: ∂H*/∂q_{k} relative error {eh:e}\nanalytic {ah:.6}\ncentral {:.6}", fh[k]);
        let dk = &d.dk()[k];
        assert_eq!(dk, &dk.transpose(), "{what}: ∂K/∂q_{k} not exactly symmetric");
        let ek = (dk - fk[k]).norm() / kn;
        assert!(ek <= TOL, "{what}: ∂K/∂q_{k} relative error {ek:e}\nanalytic {dk:.6}\ncentral {:.6}", fk[k]);
        worst = worst.max(ej).max(eh).max(ek);
    }
    // J*, H* in data are those of q (recomputed on the way).
    let again = jstar_hstar(model, data, q, frame).unwrap();
    assert_eq!(again, &jh);
    worst
}

fn set_pose(data: &mut Data, p: [f64; 3], r: &Rotation3<f64>) {
    let q = UnitQuaternion::from_rotation_matrix(r);
    data.set_base_pose(p, [q.i, q.j, q.k, q.w]).unwrap();
}

#[test]
fn sat7_matches_central_differences_at_50_postures() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let mut data = model.data();
    let mut rng = Rng(14);
    let mut worst: f64 = 0.0;
    for t in 0..50 {
        let q = rng.vec(model.nq(), -3.0, 3.0);
        worst = worst.max(check(&model, &mut data, &q, hand, &format!("sat7 posture {t}")));
    }
    eprintln!("sat7: worst relative error {worst:e}");
}

/// The frames of `model` on a leaf body, on an inner body (one with children) and on the base.
fn interesting_frames(model: &Model) -> Vec<(FrameId, &'static str)> {
    let bodies = model.bodies();
    let has_child = |b: usize| bodies.iter().any(|x| x.parent == Some(b));
    let mut out = Vec::new();
    let frames = model.frames();
    if let Some(f) = (0..frames.len()).rev().find(|&f| frames[f].body.is_some_and(|b| !has_child(b))) {
        out.push((FrameId(f), "leaf"));
    }
    if let Some(f) = (0..frames.len()).find(|&f| frames[f].body.is_some_and(has_child)) {
        out.push((FrameId(f), "inner"));
    }
    if let Some(f) = (0..frames.len()).find(|&f| frames[f].body.is_none()) {
        out.push((FrameId(f), "base"));
    }
    out
}

#[test]
fn random_trees_match_central_differences() {
    let mut worst: f64 = 0.0;
    let mut prismatic = 0;
    let mut branching = 0;
    let mut kinds = std::collections::BTreeMap::new();
    for seed in 0..40u64 {
        let n = 1 + (seed as usize % 12);
        let model = random_tree(1000 + seed, n, Base::Floating);
        prismatic += model.bodies().iter().filter(|b| b.joint.is_prismatic()).count();
        let bodies = model.bodies();
        if (0..n).any(|b| bodies.iter().filter(|x| x.parent == Some(b)).count() > 1 || bodies.iter().filter(|x| x.parent.is_none()).count() > 1) {
            branching += 1;
        }
        let mut data = model.data();
        let mut rng = Rng(seed);
        let frames = interesting_frames(&model);
        assert!(frames.iter().any(|f| f.1 == "leaf"));
        for f in &frames {
            *kinds.entry(f.1).or_insert(0) += 1;
        }
        for _ in 0..3 {
            let q = rng.vec(n, -1.0, 1.0);
            for &(frame, kind) in &frames {
                worst = worst.max(check(&model, &mut data, &q, frame, &format!("tree seed {seed} n {n} {kind} frame")));
            }
        }
    }
    assert!(prismatic > 10 && branching > 10, "the trees cover prismatic joints ({prismatic}) and branching ({branching})");
    assert!(kinds.get("inner").is_some_and(|&c| c > 10) && kinds.get("base").is_some_and(|&c| c > 10), "frames tested: {kinds:?}");
    eprintln!("random trees: {prismatic} prismatic joints, {branching} branching trees, frames {kinds:?}");
    eprintln!("random trees: worst relative error {worst:e}");
}

/// `∂(W·S)/∂q_k` against central differences of `effective_payload_of`, for a payload with an
/// offset CoM and a point mass.
fn check_payload(model: &Model, data: &mut Data, q: &[f64], frame: FrameId, payload: &Payload, what: &str) -> f64 {
    let n = q.len();
    let ws = effective_payload_of(free_flying_terms(model, data, q, frame).unwrap(), payload).unwrap();
    let central: Vec<Matrix6<f64>> = (0..n)
        .map(|k| {
            let mut qp = q.to_vec();
            qp[k] += STEP;
            let p = effective_payload_of(free_flying_terms(model, data, &qp, frame).unwrap(), payload).unwrap();
            qp[k] = q[k] - STEP;
            let m = effective_payload_of(free_flying_terms(model, data, &qp, frame).unwrap(), payload).unwrap();
            (p - m) / (2.0 * STEP)
        })
        .collect();
    let d = free_flying_derivatives(model, data, q, frame).unwrap();
    let mut out = vec![Matrix6::zeros(); n];
    d.effective_payload_derivatives_into(payload, &mut out).unwrap();
    let mut worst: f64 = 0.0;
    for k in 0..n {
        assert_eq!(out[k], out[k].transpose(), "{what}: ∂(W·S)/∂q_{k} not exactly symmetric");
        let e = (out[k] - central[k]).norm() / ws.norm();
        assert!(e <= TOL, "{what}: ∂(W·S)/∂q_{k} relative error {e:e}\nanalytic {:.6}\ncentral {:.6}", out[k], central[k]);
        worst = worst.max(e);
    }
    // Errors, no allocation.
    let mut short = vec![Matrix6::zeros(); n.saturating_sub(1)];
    assert!(matches!(d.effective_payload_derivatives_into(payload, &mut short), Err(DynamicsError::WrongLength { .. })));
    assert_eq!(count(|| drop(d.effective_payload_derivatives_into(payload, &mut out))), 0);
    worst
}

#[test]
fn effective_payload_derivatives_match_central_differences() {
    let (sat, hand) = sat7_with_hand(Base::Floating);
    let payloads = [
        Payload::new(100.0, nalgebra::Vector3::new(0.3, -0.2, 0.5), Matrix3::new(8.0, 0.5, -0.3, 0.5, 6.0, 0.2, -0.3, 0.2, 5.0)).unwrap(),
        Payload::point_mass(40.0).unwrap(),
    ];
    let mut rng = Rng(99);
    let mut data = sat.data();
    let mut worst: f64 = 0.0;
    for t in 0..10 {
        let q = rng.vec(sat.nq(), -3.0, 3.0);
        for p in &payloads {
            worst = worst.max(check_payload(&sat, &mut data, &q, hand, p, &format!("sat7 posture {t}")));
        }
    }
    for seed in 0..12u64 {
        let n = 1 + seed as usize;
        let model = random_tree(2000 + seed, n, Base::Floating);
        let mut data = model.data();
        let q = Rng(seed).vec(n, -1.0, 1.0);
        for (frame, kind) in interesting_frames(&model) {
            for p in &payloads {
                worst = worst.max(check_payload(&model, &mut data, &q, frame, p, &format!("tree seed {seed} {kind} frame")));
            }
        }
    }
    eprintln!("W·S: worst relative error {worst:e}");
}

#[test]
fn larger_trees_match_central_differences() {
    let mut worst: f64 = 0.0;
    for (seed, n) in [(501u64, 25usize), (502, 40)] {
        let model = random_tree(seed, n, Base::Floating);
        let mut data = model.data();
        let q = Rng(seed).vec(n, -1.0, 1.0);
        for (frame, kind) in interesting_frames(&model) {
            worst = worst.max(check(&model, &mut data, &q, frame, &format!("tree seed {seed} n {n} {kind} frame")));
        }
    }
    eprintln!("larger trees: worst relative error {worst:e}");
}

#[test]
fn far_base_pose_rotates_the_derivatives() {
    let mut rng = Rng(7);
    let models: Vec<(Model, FrameId)> = vec![sat7_with_hand(Base::Floating), {
        let m = random_tree(77, 9, Base::Floating);
        let f = interesting_frames(&m)[0].0;
        (m, f)
    }];
    for (model, frame) in &models {
        let mut data = model.data();
        for _ in 0..5 {
            let q = rng.vec(model.nq(), -1.5, 1.5);
            set_pose(&mut data, [0.0; 3], &Rotation3::identity());
            let near = free_flying_derivatives(model, &mut data, &q, *frame).unwrap().clone();
            let r = Rotation3::new(rng.unit_vector3() * rng.range(0.3, 3.0));
            let dir = rng.unit_vector3() * 7.0e6;
            set_pose(&mut data, [dir.x, dir.y, dir.z], &r);
            let far = free_flying_derivatives(model, &mut data, &q, *frame).unwrap().clone();
            let rm: Matrix3<f64> = *r.matrix();
            for k in 0..model.nq() {
                // ∂H* does not depend on the base pose at all; ∂J* is rotated by diag(R, R).
                assert_eq!(far.dh_star()[k], near.dh_star()[k]);
                let mut rd = Matrix6::zeros();
                rd.fixed_view_mut::<3, 3>(0, 0).copy_from(&rm);
                rd.fixed_view_mut::<3, 3>(3, 3).copy_from(&rm);
                let want_k = rd * near.dk()[k] * rd.transpose();
                assert!((far.dk()[k] - want_k).norm() <= 1e-12 * (1.0 + want_k.norm()), "∂K/∂q_{k} rotated");
                let (a, b) = (&far.dj_star()[k], &near.dj_star()[k]);
                for c in 0..model.nq() {
                    for (off, scale) in [(0, 1.0), (3, 1.0)] {
                        let want = rm * b.fixed_view::<3, 1>(off, c);
                        let got = a.fixed_view::<3, 1>(off, c);
                        assert!((got - want).norm() <= 1e-12 * scale * (1.0 + b.norm()), "∂J*/∂q_{k} column {c}: {got} vs {want}");
                    }
                }
            }
            // And they still match central differences there.
            check(model, &mut data, &q, *frame, "far base pose");
        }
    }
}

#[test]
fn errors_not_panics() {
    let (fixed, hand) = sat7_with_hand(Base::Fixed);
    let mut data = fixed.data();
    let q = vec![0.1; fixed.nq()];
    assert!(matches!(free_flying_derivatives(&fixed, &mut data, &q, hand), Err(DynamicsError::FixedBase { .. })));
    let (model, hand) = sat7_with_hand(Base::Floating);
    let mut data = model.data();
    let q = vec![0.1; model.nq()];
    assert!(matches!(free_flying_derivatives(&model, &mut data, &q[..3], hand), Err(DynamicsError::WrongLength { .. })));
    let mut bad = q.clone();
    bad[2] = f64::NAN;
    assert!(matches!(free_flying_derivatives(&model, &mut data, &bad, hand), Err(DynamicsError::NonFinite { index: 2, .. })));
    bad[2] = f64::INFINITY;
    assert!(matches!(free_flying_derivatives(&model, &mut data, &bad, hand), Err(DynamicsError::NonFinite { index: 2, .. })));
    assert!(matches!(free_flying_derivatives(&model, &mut data, &q, FrameId(10_000)), Err(DynamicsError::BadFrameId(10_000))));
    let other = random_tree(3, 7, Base::Floating);
    assert!(matches!(free_flying_derivatives(&other, &mut data, &q, hand), Err(DynamicsError::DataMismatch { .. })));
    // Huge but finite joint positions: a result or an error, never NaN.
    let huge = vec![1e300; model.nq()];
    if let Ok(d) = free_flying_derivatives(&model, &mut data, &huge, hand) {
        assert!(d.dj_star().iter().all(|m| m.iter().all(|x| x.is_finite())));
        assert!(d.dh_star().iter().all(|m| m.iter().all(|x| x.is_finite())));
    }
    // After errors the next good call is right.
    let worst = check(&model, &mut data, &q, hand, "after errors");
    assert!(worst <= TOL);
}

#[test]
fn a_robot_without_joints_has_empty_derivatives() {
    let model = random_tree(5, 0, Base::Floating);
    assert_eq!(model.nq(), 0);
    let mut data = model.data();
    let d = free_flying_derivatives(&model, &mut data, &[], FrameId(0)).unwrap();
    assert_eq!((d.n(), d.dj_star().len(), d.dh_star().len()), (0, 0, 0));
}

#[test]
fn no_allocation_after_the_first_call() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let mut data = model.data();
    let q = vec![0.3; model.nq()];
    free_flying_derivatives(&model, &mut data, &q, hand).unwrap();
    let q2 = vec![-0.7; model.nq()];
    assert_eq!(count(|| drop(free_flying_derivatives(&model, &mut data, &q2, hand))), 0);
    // Nor on an error path.
    assert_eq!(count(|| drop(free_flying_derivatives(&model, &mut data, &q2[..2], hand))), 0);
}

/// Time per call on sat7 (printed; the dev profile is optimized): the derivatives against
/// `jstar_hstar` alone.
#[test]
fn timing_report() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let mut data = model.data();
    let mut rng = Rng(5);
    let qs: Vec<Vec<f64>> = (0..1000).map(|_| rng.vec(model.nq(), -3.0, 3.0)).collect();
    let time = |f: &mut dyn FnMut(&[f64])| {
        let mut best = f64::INFINITY;
        for _ in 0..3 {
            let t = std::time::Instant::now();
            for q in &qs {
                f(q);
            }
            best = best.min(t.elapsed().as_secs_f64() / qs.len() as f64);
        }
        best
    };
    let d = time(&mut |q| {
        std::hint::black_box(free_flying_derivatives(&model, &mut data, q, hand).unwrap());
    });
    let j = time(&mut |q| {
        std::hint::black_box(jstar_hstar(&model, &mut data, q, hand).unwrap());
    });
    eprintln!("sat7: free_flying_derivatives {:.2} µs, jstar_hstar {:.2} µs", d * 1e6, j * 1e6);
}
