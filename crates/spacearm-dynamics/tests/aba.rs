//! Forward dynamics (ABA) against RNEA, the CRBA solve, momentum conservation in free flight,
//! typed errors for massless subtrees, and no allocation.

use nalgebra::{DVector, Matrix3, UnitQuaternion, Vector3, Vector6};
use spacearm_dynamics::*;
use spacearm_model::{Base, Inertia, JointSpec, LinkSpec, Model, ModelDescription, Placement};
use spacearm_testutil::{CountingAllocator, Rng, allocations, random_tree};

/// Counts this thread's allocations, so the no-allocation test ignores the other tests' threads.
#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn max_abs(x: &DVector<f64>) -> f64 {
    x.amax()
}

/// A random unit quaternion `[x, y, z, w]`.
fn random_quaternion(rng: &mut Rng) -> [f64; 4] {
    let q = UnitQuaternion::from_scaled_axis(rng.unit_vector3() * rng.range(0.3, 3.0));
    [q.i, q.j, q.k, q.w]
}

#[test]
fn aba_inverts_rnea_and_equals_crba_solve() {
    let (mut revolute, mut prismatic) = (0, 0);
    let cases = [(21, Base::Fixed), (22, Base::Fixed), (23, Base::Fixed), (24, Base::Floating), (25, Base::Floating), (26, Base::Floating)];
    for (seed, base) in cases {
        let mut model = random_tree(seed, 8, base);
        model.set_gravity(Vector3::new(0.4, -1.2, -9.81)).unwrap();
        let mut data = model.data();
        let mut rng = Rng(seed + 1000);
        // A tilted base so gravity has components along every base axis (fixed bases too).
        data.set_base_pose([rng.range(-1., 1.), rng.range(-1., 1.), rng.range(-1., 1.)], random_quaternion(&mut rng)).unwrap();
        prismatic += model.bodies().iter().filter(|b| b.joint.is_prismatic()).count();
        revolute += model.bodies().iter().filter(|b| !b.joint.is_prismatic()).count();
        let (nq, nv, nb) = (model.nq(), model.nv(), model.base_dofs());
        for trial in 0..3 {
            let q = rng.vec(nq, -2.0, 2.0);
            let v = rng.vec(nv, -1.5, 1.5);
            let mut tau = rng.vec(nv, -10.0, 10.0);
            if trial == 0 {
                // Free flight: no wrench on the base.
                tau[..nb].fill(0.0);
            }
            let qdd = aba(&model, &mut data, &q, &v, &tau).unwrap().clone();
            assert_eq!(&qdd, data.qdd());
            assert!(qdd.iter().all(|x| x.is_finite()));
            let tau_v = DVector::from_column_slice(&tau);

            let back = rnea(&model, &mut data, &q, &v, qdd.as_slice()).unwrap().clone();
            let err = max_abs(&(&back - &tau_v));
            assert!(err <= 1e-9 * (1.0 + max_abs(&tau_v)), "seed {seed} trial {trial}: rnea(aba(τ)) − τ = {err:e}\n{back}\n{tau_v}");

            let m = crba(&model, &mut data, &q).unwrap().clone();
            let nle = nonlinear_effects(&model, &mut data, &q, &v).unwrap().clone();
            let expect = m.cholesky().expect("M is SPD").solve(&(&tau_v - &nle));
            let err = max_abs(&(&qdd - &expect));
            assert!(err <= 1e-9 * (1.0 + max_abs(&expect)), "seed {seed} trial {trial}: aba − M⁻¹(τ − nle) = {err:e}\n{qdd}\n{expect}");
        }
    }
    assert!(revolute > 0 && prismatic > 0, "the trees cover both joint types ({revolute} revolute, {prismatic} prismatic)");
}

/// Origin, rotation, origin velocity and angular velocity of a body, all in the world.
type WorldState = (Vector3<f64>, Matrix3<f64>, Vector3<f64>, Vector3<f64>);

/// World pose and world twist (origin velocity ṗ, angular velocity ω) of the base and of
/// every body, from the body poses and `ν` alone (world-axis recursion, no spatial algebra).
fn world_states(model: &Model, data: &Data, nu: &[f64]) -> Vec<WorldState> {
    let base = data.base_pose();
    let (vb, wb) = (Vector3::new(nu[0], nu[1], nu[2]), Vector3::new(nu[3], nu[4], nu[5]));
    let mut out = vec![(base.trans, base.rot, base.rot * vb, base.rot * wb)];
    for (i, b) in model.bodies().iter().enumerate() {
        let x = data.body_pose(i).unwrap();
        let (pp, _, vp, wp) = out[b.parent.map_or(0, |p| p + 1)];
        let axis = x.rot * b.joint.axis.into_inner();
        let qd = nu[6 + i];
        let mut v = vp + wp.cross(&(x.trans - pp));
        let mut w = wp;
        if b.joint.is_prismatic() {
            v += axis * qd;
        } else {
            w += axis * qd;
        }
        out.push((x.trans, x.rot, v, w));
    }
    out
}

/// Total linear momentum and angular momentum about the world origin, world axes.
fn world_momentum(model: &Model, data: &mut Data, q: &[f64], nu: &[f64]) -> Vector6<f64> {
    forward_kinematics(model, data, q).unwrap();
    let inertias: Vec<Inertia> = std::iter::once(*model.base_inertia()).chain(model.bodies().iter().map(|b| b.inertia)).collect();
    let (mut lin, mut ang) = (Vector3::zeros(), Vector3::zeros());
    for ((p, r, v, w), inertia) in world_states(model, data, nu).into_iter().zip(&inertias) {
        let rc = r * inertia.com;
        let (c, cd) = (p + rc, v + w.cross(&rc));
        lin += cd * inertia.mass;
        ang += c.cross(&(cd * inertia.mass)) + r * inertia.rotational * r.transpose() * w;
    }
    Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
}

/// Free-flight state: base position and rotation (world), joint positions, `ν`.
#[derive(Clone)]
struct State {
    p: Vector3<f64>,
    r: Matrix3<f64>,
    q: Vec<f64>,
    nu: Vec<f64>,
}

fn set_pose(data: &mut Data, p: &Vector3<f64>, r: &Matrix3<f64>) {
    let u = UnitQuaternion::from_matrix(r);
    data.set_base_pose([p.x, p.y, p.z], [u.i, u.j, u.k, u.w]).unwrap();
}

/// `ṗ = R v_b`, `Ṙ = R ω̂_b`, `q̇ = φ̇`, `ν̇ = aba(q, ν, τ)`.
fn derivative(model: &Model, data: &mut Data, s: &State, tau: &[f64]) -> State {
    set_pose(data, &s.p, &s.r);
    let nudot = aba(model, data, &s.q, &s.nu, tau).unwrap().as_slice().to_vec();
    let vb = Vector3::new(s.nu[0], s.nu[1], s.nu[2]);
    let wb = Vector3::new(s.nu[3], s.nu[4], s.nu[5]);
    State { p: s.r * vb, r: s.r * wb.cross_matrix(), q: s.nu[6..].to_vec(), nu: nudot }
}

fn axpy(s: &State, h: f64, d: &State) -> State {
    State {
        p: s.p + d.p * h,
        r: s.r + d.r * h,
        q: s.q.iter().zip(&d.q).map(|(a, b)| a + h * b).collect(),
        nu: s.nu.iter().zip(&d.nu).map(|(a, b)| a + h * b).collect(),
    }
}

fn rk4(model: &Model, data: &mut Data, s: &State, tau: &[f64], h: f64) -> State {
    let k1 = derivative(model, data, s, tau);
    let k2 = derivative(model, data, &axpy(s, h / 2.0, &k1), tau);
    let k3 = derivative(model, data, &axpy(s, h / 2.0, &k2), tau);
    let k4 = derivative(model, data, &axpy(s, h, &k3), tau);
    let mut out = s.clone();
    for (k, w) in [(&k1, 1.0), (&k2, 2.0), (&k3, 2.0), (&k4, 1.0)] {
        out = axpy(&out, h * w / 6.0, k);
    }
    out
}

#[test]
fn free_floating_momentum_is_conserved() {
    for seed in [31, 32, 33] {
        let mut model = random_tree(seed, 6, Base::Floating);
        model.set_gravity(Vector3::zeros()).unwrap();
        let mut data = model.data();
        let mut rng = Rng(seed + 2000);
        let quat = random_quaternion(&mut rng);
        let r0 = *UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(quat[3], quat[0], quat[1], quat[2])).to_rotation_matrix().matrix();
        let start = State { p: Vector3::new(0.5, -1.0, 2.0), r: r0, q: rng.vec(model.nq(), -1.5, 1.5), nu: rng.vec(model.nv(), -1.0, 1.0) };
        // Zero torques, then constant joint torques: both are internal, neither moves momentum.
        let mut tau = vec![0.0; model.nv()];
        for (run, tau_joints) in [0.0, 3.0].into_iter().enumerate() {
            tau[6..].iter_mut().for_each(|t| *t = tau_joints * rng.range(-1.0, 1.0));
            let mut s = start.clone();
            set_pose(&mut data, &s.p, &s.r);
            let h0 = world_momentum(&model, &mut data, &s.q, &s.nu);
            let mm = crba(&model, &mut data, &s.q).unwrap().clone();
            let energy = |m: &nalgebra::DMatrix<f64>, nu: &[f64]| 0.5 * DVector::from_column_slice(nu).dot(&(m * DVector::from_column_slice(nu)));
            let e0 = energy(&mm, &s.nu);
            for _ in 0..100 {
                s = rk4(&model, &mut data, &s, &tau, 1e-3);
            }
            set_pose(&mut data, &s.p, &s.r);
            let h1 = world_momentum(&model, &mut data, &s.q, &s.nu);
            let drift = (h1 - h0).norm() / h0.norm();
            assert!(drift < 1e-8, "seed {seed} run {run}: momentum drift {drift:e}\n{h0}\n{h1}");
            let moved: f64 = s.q.iter().zip(&start.q).map(|(a, b)| (a - b).abs()).sum();
            assert!(moved > 1e-2, "the joints moved ({moved})");
            if run == 0 {
                let e1 = energy(&crba(&model, &mut data, &s.q).unwrap().clone(), &s.nu);
                assert!((e1 - e0).abs() < 1e-8 * e0, "seed {seed}: kinetic energy {e0} → {e1}");
            }
        }
    }
}

/// base —j1→ l1 —j2→ l2, with `l2` massless when `massless_leaf` (and `l1` massless when not).
fn chain(base: Base, leaf_prismatic: bool, massless_leaf: bool, massless_base: bool) -> Model {
    let heavy = Inertia::cuboid(2.0, Vector3::new(0.3, 0.2, 0.1), Vector3::new(0.1, 0.0, 0.05));
    let link = |name: &str, massless: bool| if massless { LinkSpec::new(name) } else { LinkSpec::new(name).with_inertia(heavy) };
    let j2 = if leaf_prismatic { JointSpec::prismatic("j2", "l1", "l2", [1.0, 0.0, 0.0]) } else { JointSpec::revolute("j2", "l1", "l2", [1.0, 0.0, 0.0]) };
    ModelDescription::new("chain")
        .link(link("b", massless_base))
        .link(link("l1", !massless_leaf))
        .link(link("l2", massless_leaf))
        .joint(JointSpec::revolute("j1", "b", "l1", [0.0, 0.0, 1.0]).origin(Placement::translation([0.0, 0.0, 0.5])))
        .joint(j2.origin(Placement::new([0.7, 0.0, 0.0], [0.3, 0.2, 0.1])))
        .build(base)
        .unwrap()
}

#[test]
fn massless_subtrees_are_typed_errors_not_nan() {
    for base in [Base::Fixed, Base::Floating] {
        let nb = if base == Base::Floating { 6 } else { 0 };
        for leaf_prismatic in [false, true] {
            let model = chain(base, leaf_prismatic, true, false);
            let mut data = model.data();
            let nv = model.nv();
            let r = aba(&model, &mut data, &[0.3, -0.2], &vec![0.1; nv], &vec![1.0; nv]);
            match r {
                Err(DynamicsError::NotPositiveDefinite { pivot, value, .. }) => {
                    assert_eq!(pivot, nb + 1, "the massless leaf's joint is named");
                    assert!(value.abs() < 1e-12);
                }
                other => panic!("{base:?}, prismatic leaf {leaf_prismatic}: expected NotPositiveDefinite, got {other:?}"),
            }
            // A massless link between two massive ones is fine: its child carries the inertia.
            let ok = chain(base, leaf_prismatic, false, false);
            let mut data = ok.data();
            let qdd = aba(&ok, &mut data, &[0.3, -0.2], &vec![0.1; nv], &vec![1.0; nv]).unwrap();
            assert!(qdd.iter().all(|x| x.is_finite()));
        }
    }
    // A massless free-flying base whose only child is one revolute body: the 6×6 base system
    // is singular (the child's spin about j1 is free), which only the base solve can see.
    let model = ModelDescription::new("spinner")
        .link(LinkSpec::new("b"))
        .link(LinkSpec::new("l1").with_inertia(Inertia::cuboid(2.0, Vector3::new(0.3, 0.2, 0.1), Vector3::new(0.1, 0.0, 0.05))))
        .joint(JointSpec::revolute("j1", "b", "l1", [0.0, 0.0, 1.0]).origin(Placement::translation([0.0, 0.0, 0.5])))
        .build(Base::Floating)
        .unwrap();
    let mut data = model.data();
    let r = aba(&model, &mut data, &[0.3], &[0.1; 7], &[0.0; 7]);
    assert!(matches!(r, Err(DynamicsError::NotPositiveDefinite { pivot: 0..6, .. })), "{r:?}");
    let msg = r.unwrap_err().to_string();
    assert!(msg.contains("base articulated inertia"), "{msg}");
}

#[test]
fn bad_inputs_are_typed_errors() {
    let model = random_tree(41, 4, Base::Floating);
    let mut data = model.data();
    let (nq, nv) = (model.nq(), model.nv());
    assert!(matches!(aba(&model, &mut data, &vec![0.0; nq], &vec![0.0; nv], &vec![0.0; nq]), Err(DynamicsError::WrongLength { arg: "tau", .. })));
    let mut v = vec![0.0; nv];
    v[2] = f64::NAN;
    assert!(matches!(aba(&model, &mut data, &vec![0.0; nq], &v, &vec![0.0; nv]), Err(DynamicsError::NonFinite { arg: "v", index: 2, .. })));
    assert!(matches!(aba(&model, &mut data, &vec![0.0; nq + 1], &vec![0.0; nv], &vec![0.0; nv]), Err(DynamicsError::WrongLength { arg: "q", .. })));
    let other = random_tree(42, 5, Base::Floating);
    assert!(matches!(aba(&other, &mut data, &[0.0; 5], &[0.0; 11], &[0.0; 11]), Err(DynamicsError::DataMismatch { .. })));
}

#[test]
fn aba_does_not_allocate() {
    for base in [Base::Fixed, Base::Floating] {
        let mut model = random_tree(51, 9, base);
        model.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
        let mut data = model.data();
        let mut rng = Rng(51);
        let (q, v, tau) = (rng.vec(model.nq(), -1.0, 1.0), rng.vec(model.nv(), -1.0, 1.0), rng.vec(model.nv(), -1.0, 1.0));
        let before = allocations();
        let x = aba(&model, &mut data, &q, &v, &tau).unwrap()[0];
        let after = allocations();
        assert!(x.is_finite());
        assert_eq!(after - before, 0, "{base:?}: aba allocated");
    }
}
