//! The exact capability polytopes through the front door ([`CapabilityWorkspace::evaluate_polytope`],
//! docs/theory.md §7) on sat7, fixed and floating, every set, both variants, task subsets:
//!
//! - the ellipsoid of the same request lies inside (its boundary points are contained), and the
//!   polytope inside `√N` times it;
//! - the paper's box section lies inside the torque-optimal zonotope;
//! - the torque-optimal zonotope equals the one built here from the forward map of the physics,
//!   `G = (M_p⁻¹ + Λ⁻¹)⁻¹ J M⁻¹ L` (fixed base) and `G* = ((W·S)⁻¹ + Λ*⁻¹)⁻¹ J* H*⁻¹ L`
//!   (free-flying), in support function;
//! - each vertex of a box section has its torques `Q F + b` within the limits with `M` of them on
//!   a limit (computed here from the crate's `Q`, `b`);
//! - `N = M`: box section = zonotope.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use spacearm_capability::fixed_base::{ime_terms, payload_inertia_at};
use spacearm_capability::{CapabilityRequest, CapabilityWorkspace, Ellipsoid, ImeVariant, Polytope, Task, TaskAxes, TorqueLimits, q_matrix};
use spacearm_dynamics::{ModelData, Payload, crba, effective_payload_of, frame_jacobian, free_flying_terms};
use spacearm_model::{Base, Model};
use spacearm_testutil::{Rng, planar_2r, sat7_with_hand};

const LIMITS: [f64; 7] = [30.0, 25.0, 20.0, 15.0, 10.0, 8.0, 5.0];

fn payload() -> Payload {
    Payload::new(40.0, Vector3::new(0.05, -0.02, 0.2), Matrix3::new(1.2, 0.1, 0.0, 0.1, 0.9, 0.05, 0.0, 0.05, 0.7)).unwrap()
}

fn requests(task: &Task) -> Vec<(CapabilityRequest, &'static str)> {
    let mut out = Vec::new();
    for v in [ImeVariant::Paper, ImeVariant::TorqueOptimal] {
        out.push((CapabilityRequest::ime(task.clone(), payload()).variant(v), "ime"));
        out.push((CapabilityRequest::dme(task.clone()).variant(v), "dme"));
        out.push((CapabilityRequest::mfe(task.clone()).variant(v), "mfe"));
    }
    out
}

/// Points on the ellipsoid's boundary: center + Σ semi_i axis_i u_i for unit `u`.
fn boundary_points(e: &Ellipsoid, rng: &mut Rng, count: usize) -> Vec<DVector<f64>> {
    let m = e.dim();
    (0..count)
        .map(|_| {
            let u = rng.unit_vector(m);
            let mut x = e.center().clone();
            for i in 0..m {
                x += e.axes().column(i) * (e.semi_axes()[i] * u[i]);
            }
            x
        })
        .collect()
}

/// `‖(x − center)‖` in the ellipsoid's own metric: 1 on its boundary.
fn ellipsoid_radius(e: &Ellipsoid, x: &DVector<f64>) -> f64 {
    let y = e.axes().transpose() * (x - e.center());
    (0..e.dim()).map(|i| (y[i] / e.semi_axes()[i]).powi(2)).sum::<f64>().sqrt()
}

fn sat7(base: Base) -> (Model, Task) {
    let (mut model, hand) = sat7_with_hand(base);
    if base == Base::Fixed {
        // A weak gravity: a bias the joints can still hold at most postures (sat7's links are
        // heavy for these limits).
        model.set_gravity(Vector3::new(0.0, 0.03, -0.15)).unwrap();
    }
    (model, Task::new(hand).torque_limits(TorqueLimits::Given(LIMITS.to_vec())))
}

#[test]
fn ellipsoids_lie_inside_their_polytopes_and_the_polytopes_within_root_n() {
    let mut rng = Rng(20261217);
    for base in [Base::Fixed, Base::Floating] {
        let mut nonempty = 0;
        let (model, task0) = sat7(base);
        let mut data = model.data();
        for (axes, _) in [(TaskAxes::ALL, "6-D"), (TaskAxes::LINEAR, "linear"), (TaskAxes::from_names(&["vx", "vz"]).unwrap(), "xz")] {
            let task = task0.clone().axes(axes);
            for (request, name) in requests(&task) {
                let mut ws = CapabilityWorkspace::new(&model, &request).unwrap();
                for _ in 0..4 {
                    let q = rng.vec(7, -2.5, 2.5);
                    let e = ws.evaluate(&model, &mut data, &q).unwrap().clone();
                    let p = ws.evaluate_polytope(&model, &mut data, &q).unwrap();
                    let what = format!("{base:?} {name} {:?} {} axes", request.variant, axes.dim());
                    assert_eq!(p.dim(), axes.dim(), "{what}");
                    if e.is_empty() {
                        continue;
                    }
                    nonempty += 1;
                    for x in boundary_points(&e, &mut rng, 40) {
                        assert!(p.contains(&x).unwrap(), "{what}: an ellipsoid point outside the polytope");
                    }
                    // The polytope within √N × the ellipsoid (no bias: floating base, and the
                    // fixed-base sets about the same center only when there is no gravity bias).
                    if base == Base::Floating {
                        let worst = p.vertices().row_iter().map(|v| ellipsoid_radius(&e, &v.transpose())).fold(0.0, f64::max);
                        assert!(worst <= 7f64.sqrt() * (1.0 + 1e-9), "{what}: a vertex at {worst} × the ellipsoid");
                        assert!(worst >= 1.0 - 1e-9, "{what}: the polytope inside the ellipsoid ({worst})");
                    }
                }
            }
        }
        assert!(nonempty >= 36, "{base:?}: only {nonempty} of 72 sets non-empty");
    }
}

#[test]
fn the_paper_box_section_lies_in_the_torque_optimal_zonotope() {
    let mut rng = Rng(7);
    for base in [Base::Fixed, Base::Floating] {
        let (model, task) = sat7(base);
        let mut data = model.data();
        for make in [|t: Task| CapabilityRequest::ime(t, payload()), |t: Task| CapabilityRequest::dme(t)] {
            let paper = CapabilityWorkspace::new(&model, &make(task.clone())).unwrap();
            let optimal = CapabilityWorkspace::new(&model, &make(task.clone()).variant(ImeVariant::TorqueOptimal)).unwrap();
            for _ in 0..4 {
                let q = rng.vec(7, -2.5, 2.5);
                let (b, z) = (paper.evaluate_polytope(&model, &mut data, &q).unwrap(), optimal.evaluate_polytope(&model, &mut data, &q).unwrap());
                for v in b.vertices().row_iter() {
                    assert!(z.contains(&v.transpose()).unwrap(), "{base:?}: a box-section vertex outside the zonotope");
                }
                assert!(z.volume() > b.volume(), "{base:?}: volumes {} vs {}", z.volume(), b.volume());
            }
        }
    }
}

/// The support function of `p` against `z`'s in random directions, relative to `z`'s size.
fn assert_same_set(p: &Polytope, z: &Polytope, rng: &mut Rng, what: &str) {
    let scale = z.vertices().row_iter().map(|v| v.norm()).fold(0.0, f64::max);
    for _ in 0..50 {
        let d = rng.unit_vector(p.dim());
        let (a, b) = (p.support(&d).unwrap(), z.support(&d).unwrap());
        assert!((a - b).abs() <= 1e-9 * scale, "{what}: support {a} vs {b}");
    }
}

#[test]
fn the_zonotope_is_the_forward_map_of_the_physics() {
    let mut rng = Rng(99);
    let lim = DMatrix::from_diagonal(&DVector::from_column_slice(&LIMITS));
    // Fixed base: G = (M_p⁻¹ + Λ⁻¹)⁻¹ J M⁻¹ L, center −G L⁻¹ b with b = C + G(q) (at rest: gravity).
    let (model, task) = sat7(Base::Fixed);
    let mut data = model.data();
    let ws = CapabilityWorkspace::new(&model, &CapabilityRequest::ime(task.clone(), payload()).variant(ImeVariant::TorqueOptimal)).unwrap();
    for _ in 0..5 {
        let q = rng.vec(7, -2.5, 2.5);
        let p = ws.evaluate_polytope(&model, &mut data, &q).unwrap();
        let m = DMatrix::from_column_slice(7, 7, crba(&model, &mut data, &q).unwrap().as_slice());
        let m = DMatrix::from_fn(7, 7, |i, j| if i >= j { m[(i, j)] } else { m[(j, i)] });
        let j = DMatrix::from_column_slice(6, 7, frame_jacobian(&model, &mut data, &q, task.frame).unwrap().as_slice());
        let m_inv = m.clone().try_inverse().unwrap();
        let lambda_inv = &j * &m_inv * j.transpose();
        let spacearm_capability::PayloadInertia::Matrix(mp) = payload_inertia_at(&model, &mut data, &q, &task, &payload()).unwrap() else { panic!() };
        let g = (mp.try_inverse().unwrap() + &lambda_inv).try_inverse().unwrap() * &j * &m_inv;
        let terms = ime_terms(&model, &mut data, &q, &[0.0; 7], &task).unwrap();
        let (_, b) = q_matrix(&terms, &payload_inertia_at(&model, &mut data, &q, &task, &payload()).unwrap()).unwrap();
        // At rest F = (M_p⁻¹ + Λ⁻¹)⁻¹ (J M⁻¹ (τ − G(q)) − a_grav) = G (τ − b), b = G(q) + JᵀΛ a_grav.
        let z = Polytope::zonotope(&(&g * &lim), &(-(&g * &b))).unwrap();
        assert_same_set(&p, &z, &mut rng, "fixed-base zonotope");
    }
    // Free-flying: G* = ((W·S)⁻¹ + Λ*⁻¹)⁻¹ J* H*⁻¹ L, no bias.
    let (model, task) = sat7(Base::Floating);
    let mut data = model.data();
    let ws = CapabilityWorkspace::new(&model, &CapabilityRequest::ime(task.clone(), payload()).variant(ImeVariant::TorqueOptimal)).unwrap();
    for _ in 0..5 {
        let q = rng.vec(7, -2.5, 2.5);
        let p = ws.evaluate_polytope(&model, &mut data, &q).unwrap();
        let ff = free_flying_terms(&model, &mut data, &q, task.frame).unwrap();
        let js = DMatrix::from_column_slice(6, 7, ff.j_star.as_slice());
        let h_inv = DMatrix::from_column_slice(7, 7, ff.h_star.as_slice()).try_inverse().unwrap();
        let ws6 = effective_payload_of(ff, &payload()).unwrap();
        let ws_inv = DMatrix::from_column_slice(6, 6, ws6.try_inverse().unwrap().as_slice());
        let g = (ws_inv + &js * &h_inv * js.transpose()).try_inverse().unwrap() * &js * &h_inv;
        let z = Polytope::zonotope(&(&g * &lim), &DVector::zeros(6)).unwrap();
        assert_same_set(&p, &z, &mut rng, "free-flying zonotope");
    }
}

#[test]
fn box_section_vertices_put_m_torques_on_their_limits() {
    let mut rng = Rng(3);
    let (model, task) = sat7(Base::Fixed);
    let task = task.axes(TaskAxes::LINEAR);
    let mut data = model.data();
    // A light payload, so that the arm can hold itself against gravity at most postures.
    let light = Payload::new(1.0, Vector3::new(0.0, 0.0, 0.1), Matrix3::from_diagonal_element(0.01)).unwrap();
    let ws = CapabilityWorkspace::new(&model, &CapabilityRequest::ime(task.clone(), light)).unwrap();
    let mut checked = 0;
    for _ in 0..20 {
        let q = rng.vec(7, -2.5, 2.5);
        let p = ws.evaluate_polytope(&model, &mut data, &q).unwrap();
        if p.is_empty() {
            continue; // gravity alone exceeds a limit here
        }
        checked += 1;
        let terms = ime_terms(&model, &mut data, &q, &[0.0; 7], &task).unwrap();
        let (qm, b) = q_matrix(&terms, &payload_inertia_at(&model, &mut data, &q, &task, &light).unwrap()).unwrap();
        assert!(p.vertices().nrows() >= 4);
        for v in p.vertices().row_iter() {
            let tau = &qm * v.transpose() + &b;
            let ratio: Vec<f64> = (0..7).map(|i| tau[i].abs() / LIMITS[i]).collect();
            assert!(ratio.iter().all(|&r| r <= 1.0 + 1e-9), "a vertex beyond a limit: {ratio:?}");
            assert!(ratio.iter().filter(|&&r| r >= 1.0 - 1e-9).count() >= 3, "a vertex with fewer than 3 torques on a limit: {ratio:?}");
        }
    }
    assert!(checked >= 5, "only {checked} of 20 postures can hold the arm");
}

#[test]
fn with_as_many_joints_as_task_axes_both_variants_agree() {
    let mut rng = Rng(5);
    let mut model = planar_2r(1.0, 1.0);
    model.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    let hand = model.frame_id("tip").unwrap();
    let task = Task::new(hand).axes(TaskAxes::from_names(&["vx", "vz"]).unwrap()).torque_limits(TorqueLimits::Given(vec![20.0, 10.0]));
    let mut data = model.data();
    let point = Payload::point_mass(2.0).unwrap();
    for _ in 0..5 {
        let q = rng.vec(2, 0.3, 2.5);
        let a = CapabilityWorkspace::new(&model, &CapabilityRequest::ime(task.clone(), point)).unwrap().evaluate_polytope(&model, &mut data, &q).unwrap();
        let b = CapabilityWorkspace::new(&model, &CapabilityRequest::ime(task.clone(), point).variant(ImeVariant::TorqueOptimal))
            .unwrap()
            .evaluate_polytope(&model, &mut data, &q)
            .unwrap();
        assert_eq!(a.vertices().nrows(), 4);
        assert_same_set(&a, &b, &mut rng, "N = M");
    }
}
