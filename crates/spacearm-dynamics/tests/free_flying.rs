//! Free-flying quantities (docs/theory.md §4): centroidal terms, J*, H*, R_h, K, W·S, Q*, each checked
//! against an independent computation (dense formulas, finite differences of a simulated
//! zero-momentum motion, body-by-body sums, the full dynamics of robot + payload).

use nalgebra::{DMatrix, DVector, Dim, Matrix, Matrix3, Matrix6, RawStorage, Rotation3, SymmetricEigen, UnitQuaternion, Vector3, Vector6};
use spacearm_dynamics::*;
use spacearm_model::{Base, FrameId, Inertia, JointLimits, JointSpec, LinkSpec, Model, ModelDescription, Placement};
use spacearm_testutil::{CountingAllocator, Rng, allocations, random_tree};

// ---------------------------------------------------------------------------------------------
// Counting allocator (per thread, so parallel tests do not disturb each other).

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

// ---------------------------------------------------------------------------------------------
// Helpers.

fn assert_mat_close<R: Dim, C: Dim, S1: RawStorage<f64, R, C>, S2: RawStorage<f64, R, C>>(
    a: &Matrix<f64, R, C, S1>,
    b: &Matrix<f64, R, C, S2>,
    tol: f64,
    what: &str,
) {
    assert_eq!(a.shape(), b.shape(), "{what}: shapes");
    let err = a.iter().zip(b.iter()).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    let scale = b.iter().map(|y| y.abs()).fold(0.0, f64::max);
    let list = |m: Vec<f64>| m.iter().map(|x| format!("{x:.6e}")).collect::<Vec<_>>().join(" ");
    assert!(err <= tol * (1.0 + scale), "{what}: max error {err:e}\n{}\n{}", list(a.iter().copied().collect()), list(b.iter().copied().collect()));
}
fn dm6(a: &Matrix6<f64>) -> DMatrix<f64> {
    DMatrix::from_column_slice(6, 6, a.as_slice())
}
fn dm(a: &nalgebra::Matrix6xX<f64>) -> DMatrix<f64> {
    DMatrix::from_column_slice(6, a.ncols(), a.as_slice())
}
fn dv6(a: &Vector6<f64>) -> DVector<f64> {
    DVector::from_column_slice(a.as_slice())
}
fn min_eig(a: &DMatrix<f64>) -> f64 {
    SymmetricEigen::new((a + a.transpose()) * 0.5).eigenvalues.min()
}
/// Rotation vector of a small rotation: vee((R − Rᵀ)/2).
fn small_log(r: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]) * 0.5
}

fn set_pose(data: &mut Data, p: &Vector3<f64>, r: &Rotation3<f64>) {
    let q = UnitQuaternion::from_rotation_matrix(r);
    data.set_base_pose([p.x, p.y, p.z], [q.i, q.j, q.k, q.w]).unwrap();
}
fn random_base_pose(rng: &mut Rng, data: &mut Data) -> (Vector3<f64>, Rotation3<f64>) {
    let p = Vector3::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), rng.range(-2.0, 2.0));
    let r = Rotation3::new(rng.unit_vector3() * rng.range(0.2, 3.0));
    set_pose(data, &p, &r);
    (p, r)
}

/// The frame with the most joints between it and the base.
fn deepest_frame(model: &Model) -> FrameId {
    let depth = |mut b: Option<usize>| {
        let mut d = 0;
        while let Some(i) = b {
            d += 1;
            b = model.bodies()[i].parent;
        }
        d
    };
    FrameId((0..model.frames().len()).max_by_key(|&f| depth(model.frames()[f].body)).unwrap())
}

/// `H` and the hand `J` as dense matrices.
fn dense(model: &Model, data: &mut Data, q: &[f64], frame: FrameId) -> (DMatrix<f64>, DMatrix<f64>) {
    let h = crba(model, data, q).unwrap().clone();
    let j = dm(frame_jacobian(model, data, q, frame).unwrap());
    (h, j)
}
/// `(J*, H*, H_b⁻¹H_bm)` by the docs/theory.md §4.3 formulas with a dense LU inverse.
fn dense_star(h: &DMatrix<f64>, j: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let n = h.nrows() - 6;
    let hbm = h.view((0, 6), (6, n)).into_owned();
    let x = h.view((0, 0), (6, 6)).into_owned().try_inverse().unwrap() * &hbm;
    let js = j.view((0, 6), (6, n)) - j.view((0, 0), (6, 6)) * &x;
    let hs = h.view((6, 6), (n, n)) - hbm.transpose() * &x;
    (js, hs, x)
}
/// `ν = [−H_b⁻¹H_bm φ̇; φ̇]`: the motion with zero total momentum.
fn zero_momentum(h: &DMatrix<f64>, phidot: &DVector<f64>) -> DVector<f64> {
    let (_, _, x) = dense_star(h, &DMatrix::zeros(6, h.nrows()));
    let mut nu = DVector::zeros(h.nrows());
    nu.rows_mut(0, 6).copy_from(&(-(&x * phidot)));
    nu.rows_mut(6, phidot.len()).copy_from(phidot);
    nu
}
/// The least-`φ̈ᵀHφ̈` solution of `A φ̈ = b`.
fn min_inertia_solution(a: &DMatrix<f64>, h: &DMatrix<f64>, b: &DVector<f64>) -> DVector<f64> {
    let hinv = h.clone().try_inverse().unwrap();
    let g = a * &hinv * a.transpose();
    &hinv * a.transpose() * g.try_inverse().unwrap() * b
}

/// CoM position and rotation of every body (base first) after forward kinematics.
fn body_states(model: &Model, data: &mut Data, q: &[f64]) -> Vec<(Vector3<f64>, Matrix3<f64>)> {
    forward_kinematics(model, data, q).unwrap();
    let base = data.base_pose();
    let mut out = vec![(base.transform_point(&model.base_inertia().com), base.rot)];
    for (i, b) in model.bodies().iter().enumerate() {
        let x = data.body_pose(i).unwrap();
        out.push((x.transform_point(&b.inertia.com), x.rot));
    }
    out
}
fn inertias(model: &Model) -> Vec<Inertia> {
    std::iter::once(*model.base_inertia()).chain(model.bodies().iter().map(|b| b.inertia)).collect()
}

/// (CoM velocity, angular velocity, CoM, rotation) of one body.
type BodyVelocity = (Vector3<f64>, Vector3<f64>, Vector3<f64>, Matrix3<f64>);

/// For each body, (CoM velocity, angular velocity, CoM, mid rotation) of the motion `ν` from the
/// current base pose, by central differences of the poses (base twist in the base frame:
/// `p' = p + R v t`, `R' = R exp(ω t)`).
fn body_velocities(model: &Model, data: &mut Data, q: &[f64], nu: &DVector<f64>) -> Vec<BodyVelocity> {
    let b0 = data.base_pose();
    let (p0, r0) = (b0.trans, Rotation3::from_matrix_unchecked(b0.rot));
    let h = 1e-6;
    let v = Vector3::new(nu[0], nu[1], nu[2]);
    let w = Vector3::new(nu[3], nu[4], nu[5]);
    let mut states = Vec::new();
    for s in [-h, h] {
        set_pose(data, &(p0 + r0 * v * s), &(r0 * Rotation3::new(w * s)));
        let qs: Vec<f64> = q.iter().enumerate().map(|(i, qi)| qi + s * nu[6 + i]).collect();
        states.push(body_states(model, data, &qs));
    }
    set_pose(data, &p0, &r0);
    let now = body_states(model, data, q);
    (0..now.len())
        .map(|k| {
            let ((pm, rm), (pp, rp)) = (states[0][k], states[1][k]);
            ((pp - pm) / (2.0 * h), small_log(&(rp * rm.transpose())) / (2.0 * h), now[k].0, now[k].1)
        })
        .collect()
}

/// A floating 7-R arm on a 200 kg box, random axes and placements, a massive hand fixed to the
/// last link and a massless `tool` frame fixed to the hand.
fn serial_arm(seed: u64, n: usize) -> Model {
    let mut rng = Rng(seed);
    let mut d = ModelDescription::new(format!("arm{seed}")).link(LinkSpec::new("base").with_inertia(Inertia::cuboid(
        200.0,
        Vector3::new(1.0, 1.2, 0.8),
        Vector3::new(0.1, -0.05, 0.0),
    )));
    let mut parent = "base".to_string();
    for i in 1..=n {
        let link = format!("link{i}");
        let a = rng.unit_vector3();
        let origin = Placement::new(
            [rng.range(-0.4, 0.4), rng.range(-0.4, 0.4), rng.range(0.3, 1.0)],
            [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)],
        );
        let joint = JointSpec::revolute(&format!("j{i}"), &parent, &link, [a.x, a.y, a.z]).origin(origin).limits(JointLimits::new(-3.0, 3.0, 2.0, 100.0));
        d = d.link(LinkSpec::new(link.clone()).with_inertia(rng.inertia())).joint(joint);
        parent = link;
    }
    d.link(LinkSpec::new("hand").with_inertia(rng.inertia()))
        .joint(JointSpec::fixed("wrist", &parent, "hand").origin(Placement::new([0.0, 0.0, 0.3], [0.2, -0.1, 0.4])))
        .link(LinkSpec::new("tool"))
        .joint(JointSpec::fixed("tcp", "hand", "tool").origin(Placement::new([0.05, 0.1, 0.15], [0.3, 0.2, -0.5])))
        .build(Base::Floating)
        .unwrap()
}

/// `model` with a `payload` link of `inertia` fixed to link `at` with placement `origin`.
fn attach(model: &Model, at: &str, origin: Placement, inertia: Inertia) -> Model {
    let d = model.description().clone();
    d.link(LinkSpec::new("payload").with_inertia(inertia)).joint(JointSpec::fixed("payload_mount", at, "payload").origin(origin)).build(Base::Floating).unwrap()
}

fn random_payload_inertia(rng: &mut Rng) -> Inertia {
    let i = rng.inertia();
    Inertia { mass: 10.0 * i.mass, com: i.com, rotational: i.rotational * 3.0 }
}

// ---------------------------------------------------------------------------------------------
// J*.

#[test]
fn j_star_is_the_zero_momentum_hand_jacobian() {
    for seed in [21, 22, 23] {
        let model = random_tree(seed, 7, Base::Floating);
        let mut data = model.data();
        let mut rng = Rng(seed);
        random_base_pose(&mut rng, &mut data);
        let q = rng.vec(model.nq(), -2.0, 2.0);
        let phidot = DVector::from_vec(rng.vec(model.nq(), -1.0, 1.0));
        for f in 0..model.frames().len() {
            let frame = FrameId(f);
            let ff = free_flying(&model, &mut data, &q, frame).unwrap().clone();
            let (h, j) = dense(&model, &mut data, &q, frame);
            let (js, hs, x) = dense_star(&h, &j);
            assert_mat_close(&dm(&ff.j_star), &js, 1e-10, "J* vs dense formula");
            assert_mat_close(&ff.h_star, &hs, 1e-10, "H* vs dense formula");
            assert_mat_close(&dm(ff.hb_inv_hbm()), &x, 1e-10, "H_b⁻¹H_bm");
            // The zero-momentum motion: no momentum, and the hand moves with J* φ̇.
            let nu = zero_momentum(&h, &phidot);
            let momentum = h.rows(0, 6) * &nu;
            assert!(momentum.norm() < 1e-10 * (1.0 + h.norm()), "momentum {momentum}");
            assert_mat_close(&(&j * &nu), &(dm(&ff.j_star) * &phidot), 1e-10, "J ν = J* φ̇");
        }
    }
}

struct State {
    p: Vector3<f64>,
    r: Rotation3<f64>,
    q: Vec<f64>,
}

/// Zero-momentum base twist at `s` for joint rates `phidot` (from the CRBA's momentum rows).
fn base_twist(model: &Model, data: &mut Data, s: &State, phidot: &DVector<f64>) -> Vector6<f64> {
    set_pose(data, &s.p, &s.r);
    let h = crba(model, data, &s.q).unwrap().clone();
    let nu = zero_momentum(&h, phidot);
    Vector6::from_iterator(nu.rows(0, 6).iter().copied())
}
fn advance(s: &State, vb: &Vector6<f64>, phidot: &DVector<f64>, dt: f64) -> State {
    let v = Vector3::new(vb[0], vb[1], vb[2]);
    let w = Vector3::new(vb[3], vb[4], vb[5]);
    State { p: s.p + s.r * v * dt, r: s.r * Rotation3::new(w * dt), q: s.q.iter().zip(phidot.iter()).map(|(q, v)| q + v * dt).collect() }
}
/// Midpoint (RK2) integration of the momentum-conserving motion with constant `φ̇` for time `t`.
fn integrate(model: &Model, data: &mut Data, mut s: State, phidot: &DVector<f64>, t: f64, steps: usize) -> State {
    let dt = t / steps as f64;
    for _ in 0..steps {
        let k1 = base_twist(model, data, &s, phidot);
        let mid = advance(&s, &k1, phidot, 0.5 * dt);
        let k2 = base_twist(model, data, &mid, phidot);
        s = advance(&s, &k2, phidot, dt);
    }
    s
}

#[test]
fn j_star_matches_finite_differences_of_a_momentum_conserving_motion() {
    for seed in [31, 32, 33] {
        let model = random_tree(seed, 7, Base::Floating);
        let mut data = model.data();
        let mut rng = Rng(seed);
        let (p0, r0) = random_base_pose(&mut rng, &mut data);
        let q = rng.vec(model.nq(), -2.0, 2.0);
        let phidot = DVector::from_vec(rng.vec(model.nq(), -1.0, 1.0));
        let frame = deepest_frame(&model);
        let v_h = dm(&free_flying(&model, &mut data, &q, frame).unwrap().j_star) * &phidot;
        let t = 1e-5;
        let mut poses = Vec::new();
        for sign in [-1.0, 1.0] {
            let s = integrate(&model, &mut data, State { p: p0, r: r0, q: q.clone() }, &phidot, sign * t, 2);
            set_pose(&mut data, &s.p, &s.r);
            poses.push(frame_placement(&model, &mut data, &s.q, frame).unwrap());
        }
        let dp = (poses[1].trans - poses[0].trans) / (2.0 * t);
        let dth = small_log(&(poses[1].rot * poses[0].rot.transpose())) / (2.0 * t);
        let fd = DVector::from_iterator(6, dp.iter().chain(dth.iter()).copied());
        let err = (&fd - &v_h).norm();
        assert!(err < 1e-6 * (1.0 + v_h.norm()), "seed {seed}: FD {fd} vs J* φ̇ {v_h} (error {err:e})");
    }
}

// ---------------------------------------------------------------------------------------------
// H*.

#[test]
fn h_star_is_the_kinetic_energy_of_the_zero_momentum_motion() {
    for seed in [41, 42, 43] {
        let model = random_tree(seed, 6, Base::Floating);
        let mut data = model.data();
        let mut rng = Rng(seed);
        random_base_pose(&mut rng, &mut data);
        let q = rng.vec(model.nq(), -2.0, 2.0);
        let phidot = DVector::from_vec(rng.vec(model.nq(), -1.0, 1.0));
        let frame = deepest_frame(&model);
        let hs = free_flying(&model, &mut data, &q, frame).unwrap().h_star.clone();
        assert_eq!(hs, hs.transpose(), "H* symmetric");
        assert!(min_eig(&hs) > 0.0 && hs.clone().cholesky().is_some(), "H* positive definite");
        let h = crba(&model, &mut data, &q).unwrap().clone();
        let nu = zero_momentum(&h, &phidot);
        let ke_star = 0.5 * phidot.dot(&(&hs * &phidot));
        let ke_h = 0.5 * nu.dot(&(&h * &nu));
        assert!((ke_star - ke_h).abs() < 1e-10 * ke_h, "½φ̇ᵀH*φ̇ {ke_star} vs ½νᵀHν {ke_h}");
        // Independently: Σ ½(m|ṗ_c|² + ωᵀ I_w ω) from finite differences of body poses.
        let vel = body_velocities(&model, &mut data, &q, &nu);
        let ke: f64 = inertias(&model)
            .iter()
            .zip(&vel)
            .map(|(i, (pd, w, _, r))| 0.5 * (i.mass * pd.norm_squared() + w.dot(&(r * i.rotational * r.transpose() * w))))
            .sum();
        assert!((ke_star - ke).abs() < 1e-7 * ke, "½φ̇ᵀH*φ̇ {ke_star} vs body sum {ke}");
    }
}

#[test]
fn j_star_and_h_star_do_not_depend_on_the_base_velocity_coordinates() {
    let model = random_tree(51, 7, Base::Floating);
    let mut data = model.data();
    let mut rng = Rng(51);
    let (p, r) = random_base_pose(&mut rng, &mut data);
    let q = rng.vec(model.nq(), -2.0, 2.0);
    let frame = deepest_frame(&model);
    let ff = free_flying(&model, &mut data, &q, frame).unwrap().clone();
    let (h, j) = dense(&model, &mut data, &q, frame);
    let nv = model.nv();
    // T maps the base-frame twist to new base coordinates: ν_new = blockdiag(T, I) ν.
    let at_com = Se3 { rot: *r.matrix(), trans: p - ff.com }.motion_matrix();
    let random = DMatrix::from_fn(6, 6, |_, _| rng.range(-1.0, 1.0)) + DMatrix::identity(6, 6) * 3.0;
    for (name, t) in [("world axes at the CoM", dm6(&at_com)), ("random", random)] {
        let mut p_inv = DMatrix::identity(nv, nv);
        p_inv.view_mut((0, 0), (6, 6)).copy_from(&t.clone().try_inverse().unwrap());
        let h_new = p_inv.transpose() * &h * &p_inv;
        let j_new = &j * &p_inv;
        let (js, hs, _) = dense_star(&h_new, &j_new);
        assert_mat_close(&js, &dm(&ff.j_star), 1e-9, &format!("J* with base twist {name}"));
        assert_mat_close(&hs, &ff.h_star, 1e-9, &format!("H* with base twist {name}"));
        if name.starts_with("world") {
            // The composite inertia at the CoM, world axes, is M_c: [wI 0; 0 I_g], no coupling.
            assert_mat_close(&h_new.view((0, 0), (6, 6)).into_owned(), &dm6(&ff.m_c), 1e-10, "H_b at the CoM = M_c");
            assert!(h_new.view((0, 3), (3, 3)).abs().max() < 1e-9, "no coupling at the CoM");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Centroidal quantities, R_h and K.

#[test]
fn centroidal_quantities_against_independent_sums() {
    for seed in [61, 62] {
        let model = random_tree(seed, 7, Base::Floating);
        let mut data = model.data();
        let mut rng = Rng(seed);
        let (p, r) = random_base_pose(&mut rng, &mut data);
        let q = rng.vec(model.nq(), -2.0, 2.0);
        let nu = DVector::from_vec(rng.vec(model.nv(), -1.0, 1.0));
        let c = centroidal(&model, &mut data, &q).unwrap().clone();
        assert!((c.total_mass - model.total_mass()).abs() < 1e-12 * c.total_mass);
        let com = center_of_mass(&model, &mut data, &q).unwrap();
        assert!((c.com - com).norm() < 1e-12 * (1.0 + com.norm()), "r_g");
        // I_g = Σ (R I Rᵀ + m (|r_gi|² I − r_gi r_giᵀ)).
        let states = body_states(&model, &mut data, &q);
        let mut i_g = Matrix3::zeros();
        for (i, (pc, rot)) in inertias(&model).iter().zip(&states) {
            let d = pc - com;
            i_g += rot * i.rotational * rot.transpose() + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * i.mass;
        }
        assert!((c.inertia - i_g).abs().max() < 1e-10 * i_g.abs().max(), "I_g\n{}\n{i_g}", c.inertia);
        let mut m_c = Matrix6::zeros();
        m_c.fixed_view_mut::<3, 3>(0, 0).fill_diagonal(c.total_mass);
        m_c.fixed_view_mut::<3, 3>(3, 3).copy_from(&i_g);
        assert_mat_close(&dm6(&c.m_c), &dm6(&m_c), 1e-10, "M_c");
        // A_g ν against momentum summed body by body (velocities by finite differences).
        let mut momentum = Vector6::zeros();
        for (i, (pd, w, pc, rot)) in inertias(&model).iter().zip(&body_velocities(&model, &mut data, &q, &nu)) {
            let lin = pd * i.mass;
            let ang = rot * i.rotational * rot.transpose() * w + (pc - com).cross(&lin);
            momentum += Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z);
        }
        let ag_nu = dm(&c.a_g) * &nu;
        assert_mat_close(&ag_nu, &dv6(&momentum), 1e-7, "A_g ν vs body-by-body momentum");
        // The CRBA base block moved to the CoM (world axes) is M_c.
        let h = crba(&model, &mut data, &q).unwrap().clone();
        let x = dm6(&Se3 { rot: *r.matrix(), trans: p - com }.motion_matrix()).try_inverse().unwrap();
        let at_com = x.transpose() * h.view((0, 0), (6, 6)) * &x;
        assert_mat_close(&at_com, &dm6(&c.m_c), 1e-10, "composite inertia at the CoM");
    }
}

#[test]
fn hand_map_and_k_follow_eqs_24_to_27() {
    let model = random_tree(71, 7, Base::Floating);
    let mut data = model.data();
    let mut rng = Rng(71);
    let (p, r) = random_base_pose(&mut rng, &mut data);
    let q = rng.vec(model.nq(), -2.0, 2.0);
    let frame = deepest_frame(&model);
    let ff = free_flying(&model, &mut data, &q, frame).unwrap().clone();
    let c = centroidal(&model, &mut data, &q).unwrap().clone();
    assert_eq!((ff.total_mass, ff.com, ff.m_c), (c.total_mass, c.com, c.m_c));
    let hand = frame_placement(&model, &mut data, &q, frame).unwrap().trans;
    assert!((ff.hand_point - hand).norm() < 1e-12);
    // Eq. 27, exactly, for an arbitrary motion (momentum not zero): V_h = J* φ̇ + R_h V_g.
    let (h, j) = dense(&model, &mut data, &q, frame);
    for _ in 0..3 {
        let nu = DVector::from_vec(rng.vec(model.nv(), -1.0, 1.0));
        let v_g = dm6(&c.m_c).try_inverse().unwrap() * (dm(&c.a_g) * &nu);
        let rhs = dm(&ff.j_star) * nu.rows(6, model.nq()) + dm6(&ff.r_h) * v_g;
        assert_mat_close(&(&j * &nu), &rhs, 1e-10, "Eq. 27");
    }
    // K is the composite inertia moved to the hand point (world axes).
    let x = dm6(&Se3 { rot: *r.matrix(), trans: p - hand }.motion_matrix()).try_inverse().unwrap();
    let k = x.transpose() * h.view((0, 0), (6, 6)) * &x;
    assert_mat_close(&dm6(&ff.k), &k, 1e-10, "K = composite inertia at the hand");
    // R_hᵀ moves a wrench at the hand to the CoM (Eq. 24): moment n + r_gh × f.
    let f = Vector6::from_iterator(rng.vec(6, -1.0, 1.0));
    let moved = ff.r_h.transpose() * f;
    let lin = Vector3::new(f[0], f[1], f[2]);
    let expect = Vector3::new(f[3], f[4], f[5]) + (hand - ff.com).cross(&lin);
    assert!((Vector3::new(moved[3], moved[4], moved[5]) - expect).norm() < 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Payload, W·S, S.

#[test]
fn payload_spatial_inertia_is_the_rigid_body_inertia_at_the_hand() {
    let mut rng = Rng(81);
    let i = random_payload_inertia(&mut rng);
    let pl = Payload::new(i.mass, i.com, i.rotational).unwrap();
    // W equals the model crate's spatial inertia of the same body, and gives the kinetic energy.
    assert_mat_close(&dm6(&pl.spatial_inertia()), &dm6(&i.spatial_matrix()), 1e-14, "W");
    let v = Vector6::from_iterator(rng.vec(6, -1.0, 1.0));
    let (lin, w) = (Vector3::new(v[0], v[1], v[2]), Vector3::new(v[3], v[4], v[5]));
    let vc = lin + w.cross(&i.com);
    let ke = 0.5 * (i.mass * vc.norm_squared() + w.dot(&(i.rotational * w)));
    assert!((0.5 * v.dot(&(pl.spatial_inertia() * v)) - ke).abs() < 1e-12 * ke);
    // spatial_inertia_world rotates the hand-frame CoM and inertia: W_world = X W_hand Xᵀ for a
    // pure rotation, equal to W built from c = R c_h, I_c = R I_h Rᵀ by hand.
    let rot = Rotation3::new(rng.unit_vector3() * 1.3);
    let world = pl.spatial_inertia_world(rot.matrix());
    let mut x = Matrix6::zeros();
    x.fixed_view_mut::<3, 3>(0, 0).copy_from(rot.matrix());
    x.fixed_view_mut::<3, 3>(3, 3).copy_from(rot.matrix());
    assert_mat_close(&dm6(&world), &dm6(&(x * pl.spatial_inertia() * x.transpose())), 1e-13, "spatial_inertia_world");
    let by_hand = Payload::new(i.mass, rot * i.com, rot.matrix() * i.rotational * rot.matrix().transpose()).unwrap().spatial_inertia();
    assert_mat_close(&dm6(&world), &dm6(&by_hand), 1e-13, "W from R c_h, R I_h Rᵀ");
    assert_mat_close(&dm6(&spacearm_dynamics::rotate_spatial(rot.matrix(), &pl.spatial_inertia())), &dm6(&world), 1e-13, "rotate_spatial");
    assert_eq!(Payload::point_mass(3.0).unwrap().spatial_inertia().fixed_view::<3, 3>(3, 3).into_owned(), Matrix3::zeros());
}

#[test]
fn effective_payload_identities() {
    for seed in [91, 92, 93] {
        let model = random_tree(seed, 7, Base::Floating);
        let mut data = model.data();
        let mut rng = Rng(seed);
        random_base_pose(&mut rng, &mut data);
        let q = rng.vec(model.nq(), -2.0, 2.0);
        let ff = free_flying(&model, &mut data, &q, deepest_frame(&model)).unwrap().clone();
        let i = random_payload_inertia(&mut rng);
        let w = Payload::new(i.mass, i.com, i.rotational).unwrap().spatial_inertia();
        let ws = effective_payload(&ff, &w).unwrap();
        let ws_inv_form = effective_payload_inverse_form(&ff, &w).unwrap();
        assert_mat_close(&dm6(&ws), &dm6(&ws_inv_form), 1e-10, "W − W(K+W)⁻¹W vs (W⁻¹+K⁻¹)⁻¹");
        let s = s_matrix(&ff, &w).unwrap();
        assert_mat_close(&dm6(&(w * s)), &dm6(&ws), 1e-10, "W·S = W (K+W)⁻¹ K");
        assert_eq!(ws, ws.transpose());
        let scale = w.norm() + ff.k.norm();
        assert!(min_eig(&dm6(&ws)) > 0.0, "W·S positive definite");
        assert!(min_eig(&dm6(&(w - ws))) > -1e-9 * scale, "W·S ≤ W");
        assert!(min_eig(&dm6(&(ff.k - ws))) > -1e-9 * scale, "W·S ≤ K");
        // Eqs. 26–31 for a random φ̈: a = J*φ̈, V̇_h = S a, F_h = W·S a.
        let phidd = DVector::from_vec(rng.vec(model.nq(), -1.0, 1.0));
        let a = Vector6::from_iterator((dm(&ff.j_star) * &phidd).iter().copied());
        let vd_h = s * a;
        let f_h = ws * a;
        let tol = 1e-9 * (1.0 + f_h.norm());
        assert!((f_h - w * vd_h).norm() < tol, "Eq. 29: F_h = W V̇_h");
        assert!((f_h - ff.k * (a - vd_h)).norm() < tol, "Eq. 28: F_h = K (J*φ̈ − V̇_h)");
        let vd_g = ff.r_h.try_inverse().unwrap() * (vd_h - a);
        assert!((ff.m_c * vd_g + ff.r_h.transpose() * f_h).norm() < tol, "Eq. 26: M_c V̇_g = −R_hᵀ F_h");
        // A point mass: W singular; the safe form works, is the limit of the inverse form, and
        // has rank 3; the inverse form refuses it.
        let c = Vector3::new(0.1, -0.2, 0.05);
        let wp = Payload::new(7.0, c, Matrix3::zeros()).unwrap().spatial_inertia();
        let wsp = effective_payload(&ff, &wp).unwrap();
        assert!(matches!(effective_payload_inverse_form(&ff, &wp), Err(DynamicsError::NotPositiveDefinite { .. })));
        let eps = 1e-7 * Matrix6::identity();
        let limit = effective_payload_inverse_form(&ff, &(wp + eps)).unwrap();
        assert_mat_close(&dm6(&wsp), &dm6(&limit), 1e-5, "point-mass W·S as a limit");
        let eig = SymmetricEigen::new(wsp).eigenvalues;
        assert_eq!(eig.iter().filter(|l| l.abs() > 1e-9 * wsp.norm()).count(), 3, "rank of point-mass W·S: {eig}");
        assert!(min_eig(&dm6(&(wp - wsp))) > -1e-9 * scale, "point-mass W·S ≤ W");
        assert!(min_eig(&dm6(&(ff.k - wsp))) > -1e-9 * scale, "point-mass W·S ≤ K");
    }
}

/// Robot + payload at rest, zero momentum, joint accelerations `phidd`: the full-model
/// accelerations `ν̇ = [−H_b⁻¹H_bm φ̈; φ̈]` of `combined`.
fn combined_acceleration(combined: &Model, data: &mut Data, q: &[f64], phidd: &DVector<f64>) -> DVector<f64> {
    let h = crba(combined, data, q).unwrap().clone();
    zero_momentum(&h, phidd)
}

#[test]
fn effective_payload_and_s_match_the_robot_holding_the_payload() {
    // Eqs. 26, 30, 31 physically: attach the payload as a link, move from rest with zero
    // momentum, and read the hand acceleration and the robot's own momentum rate.
    let model = serial_arm(101, 7);
    let mut data = model.data();
    let mut rng = Rng(101);
    let (p, r) = random_base_pose(&mut rng, &mut data);
    let q = rng.vec(model.nq(), -1.5, 1.5);
    let tool = model.frame_id("tool").unwrap();
    let ff = free_flying(&model, &mut data, &q, tool).unwrap().clone();
    let a_g = dm(&centroidal(&model, &mut data, &q).unwrap().a_g);
    let rot = frame_placement(&model, &mut data, &q, tool).unwrap().rot;
    let rigid = random_payload_inertia(&mut rng);
    let point = Inertia::point(12.0, Vector3::new(0.2, -0.1, 0.3));
    for (name, inertia) in [("rigid", rigid), ("point mass", point)] {
        let w = Payload::new(inertia.mass, inertia.com, inertia.rotational).unwrap().spatial_inertia_world(&rot);
        let combined = attach(&model, "tool", Placement::identity(), inertia);
        assert_eq!(combined.joint_names(), model.joint_names());
        let mut cd = combined.data();
        set_pose(&mut cd, &p, &r);
        let s = s_matrix(&ff, &w).unwrap();
        let ws = effective_payload(&ff, &w).unwrap();
        for _ in 0..3 {
            let phidd = DVector::from_vec(rng.vec(model.nq(), -1.0, 1.0));
            let nud = combined_acceleration(&combined, &mut cd, &q, &phidd);
            let jc = dm(frame_jacobian(&combined, &mut cd, &q, combined.frame_id("tool").unwrap()).unwrap());
            let vd_h = &jc * &nud;
            let a = dm(&ff.j_star) * &phidd;
            assert_mat_close(&vd_h, &(dm6(&s) * &a), 1e-9, &format!("{name}: Eq. 30 V̇_h = S J* φ̈"));
            let f_h = dm6(&w) * &vd_h;
            assert_mat_close(&f_h, &(dm6(&ws) * &a), 1e-9, &format!("{name}: Eq. 31 F_h = W·S J* φ̈"));
            // Eq. 26: the robot's own momentum changes by the payload's reaction −F_h at the hand.
            let rate = &a_g * &nud;
            assert_mat_close(&rate, &(-(dm6(&ff.r_h).transpose() * &f_h)), 1e-9, &format!("{name}: Eq. 26"));
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Q*.

#[test]
fn q_star_reproduces_the_torques_of_robot_and_payload_together() {
    for seed in [111, 112] {
        let model = serial_arm(seed, 7);
        let mut data = model.data();
        let mut rng = Rng(seed);
        let (p, r) = random_base_pose(&mut rng, &mut data);
        let q = rng.vec(model.nq(), -1.5, 1.5);
        let tool = model.frame_id("tool").unwrap();
        let ff = free_flying(&model, &mut data, &q, tool).unwrap().clone();
        let rot = frame_placement(&model, &mut data, &q, tool).unwrap().rot;
        let inertia = random_payload_inertia(&mut rng);
        let w = Payload::new(inertia.mass, inertia.com, inertia.rotational).unwrap().spatial_inertia_world(&rot);
        let mut combined = attach(&model, "tool", Placement::identity(), inertia);
        combined.set_gravity(Vector3::zeros()).unwrap();
        let mut cd = combined.data();
        set_pose(&mut cd, &p, &r);
        // Commanded payload (hand) acceleration from rest; the least-inertia φ̈ that achieves it
        // in the combined model with zero momentum (7 joints, 6-D task: one redundant).
        let vd_h = DVector::from_vec(rng.vec(6, -1.0, 1.0));
        let ctool = combined.frame_id("tool").unwrap();
        let (hc, jc) = dense(&combined, &mut cd, &q, ctool);
        let (jsc, hsc, _) = dense_star(&hc, &jc);
        let phidd = min_inertia_solution(&jsc, &hsc, &vd_h);
        let nud = zero_momentum(&hc, &phidd);
        assert_mat_close(&(&jc * &nud), &vd_h, 1e-9, "the combined model reaches V̇_h");
        let zeros = vec![0.0; combined.nv()];
        let tau_full = rnea(&combined, &mut cd, &q, &zeros, nud.as_slice()).unwrap().clone();
        assert!(tau_full.rows(0, 6).norm() < 1e-8 * (1.0 + tau_full.norm()), "no external wrench on the base");
        let f_h = dm6(&w) * &vd_h;
        let qs = q_star(&ff, &w).unwrap();
        assert_mat_close(&(&qs * &f_h), &tau_full.rows(6, model.nq()).into_owned(), 1e-8, "τ = Q* W V̇_h");
        // Both forms of Q* agree for a positive definite W.
        let mut eq35 = DMatrix::zeros(model.nq(), 6);
        let mut range = DMatrix::zeros(model.nq(), 6);
        q_star_eq35_into(&ff, &w, &mut eq35).unwrap();
        q_star_range_into(&ff, &w, &mut range).unwrap();
        assert_mat_close(&eq35, &qs, 1e-12, "q_star picks Eq. 35");
        assert_mat_close(&range, &eq35, 1e-8, "range form = Eq. 35");
        // W → ∞: W·S → K, so Q* → J*ᵀ (I + Λ* K⁻¹), not the fixed-base MFE limit J*ᵀ.
        let heavy = q_star(&ff, &(w * 1e9)).unwrap();
        let limit = dm(&ff.j_star).transpose() * (DMatrix::identity(6, 6) + dm6(&(ff.lambda_star().unwrap() * ff.k.try_inverse().unwrap())));
        assert_mat_close(&heavy, &limit, 1e-6, "Q* as W → ∞");
        assert!((&heavy - dm(&ff.j_star).transpose()).norm() > 1e-3 * heavy.norm(), "no MFE limit in orbit");
    }
}

#[test]
fn q_star_for_a_point_mass_is_the_least_inertia_torque() {
    // W singular: Q* F_h for F_h ∈ range(W) must give the torque of the full dynamics for the
    // least-inertia φ̈ that gives the payload's CoM the acceleration F_h / m.
    for seed in [121, 122] {
        let model = serial_arm(seed, 7);
        let mut data = model.data();
        let mut rng = Rng(seed);
        let (p, r) = random_base_pose(&mut rng, &mut data);
        let q = rng.vec(model.nq(), -1.5, 1.5);
        let tool = model.frame_id("tool").unwrap();
        let ff = free_flying(&model, &mut data, &q, tool).unwrap().clone();
        let rot = frame_placement(&model, &mut data, &q, tool).unwrap().rot;
        let (m, c_local) = (25.0, Vector3::new(0.3, 0.1, -0.2));
        let w = Payload::new(m, c_local, Matrix3::zeros()).unwrap().spatial_inertia_world(&rot);
        let mut eq35 = DMatrix::zeros(model.nq(), 6);
        assert!(matches!(q_star_eq35_into(&ff, &w, &mut eq35), Err(DynamicsError::NotPositiveDefinite { .. })));
        let combined = attach(&model, "tool", Placement::translation([c_local.x, c_local.y, c_local.z]), Inertia::point(m, Vector3::zeros()));
        let mut cd = combined.data();
        set_pose(&mut cd, &p, &r);
        let pf = combined.frame_id("payload").unwrap();
        let (hc, jc) = dense(&combined, &mut cd, &q, pf);
        let (jsc, hsc, _) = dense_star(&hc, &jc);
        let acc = Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        let phidd = min_inertia_solution(&jsc.rows(0, 3).into_owned(), &hsc, &DVector::from_column_slice(acc.as_slice()));
        let nud = zero_momentum(&hc, &phidd);
        let zeros = vec![0.0; combined.nv()];
        let tau_full = rnea(&combined, &mut cd, &q, &zeros, nud.as_slice()).unwrap().rows(6, model.nq()).into_owned();
        let lin = acc * m;
        let ang = (rot * c_local).cross(&lin);
        let f_h = DVector::from_vec(vec![lin.x, lin.y, lin.z, ang.x, ang.y, ang.z]);
        assert_mat_close(&(dm6(&w) * DVector::from_vec(vec![acc.x, acc.y, acc.z, 0.0, 0.0, 0.0])), &f_h, 1e-12, "F_h ∈ range(W)");
        let qs = q_star(&ff, &w).unwrap();
        assert_mat_close(&(&qs * &f_h), &tau_full, 1e-8, "point mass: τ = Q* F_h");
    }
}

// ---------------------------------------------------------------------------------------------
// A two-arm satellite with fixed-joint hands and antenna.

fn two_arm_xml() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../spacearm-model/tests/data/two_arm.urdf")).unwrap()
}
/// Sum of every `<mass value="…"/>` in the text.
fn urdf_mass_sum(xml: &str) -> f64 {
    let key = "<mass value=\"";
    let mut rest = xml;
    let mut total = 0.0;
    while let Some(i) = rest.find(key) {
        rest = &rest[i + key.len()..];
        let end = rest.find('"').unwrap();
        total += rest[..end].parse::<f64>().unwrap();
        rest = &rest[end..];
    }
    total
}

#[test]
fn two_arm_satellite_counts_fixed_joint_links() {
    let xml = two_arm_xml();
    let model = Model::from_urdf_str(&xml, Base::Floating).unwrap();
    let mut data = model.data();
    let frame = model.frame_id("left_tool").unwrap();
    // At q = 0, base at the origin: arms straight along ±y, symmetric; antenna up.
    let c0 = centroidal(&model, &mut data, &[0.0; 6]).unwrap().clone();
    let w_urdf = urdf_mass_sum(&xml);
    assert_eq!(w_urdf, 1114.0);
    assert!((c0.total_mass - w_urdf).abs() < 1e-12);
    assert!((c0.com - Vector3::new(0.0, 0.0, 100.0 / 1114.0)).norm() < 1e-14, "r_g {}", c0.com);
    let mut rng = Rng(131);
    random_base_pose(&mut rng, &mut data);
    let q = rng.vec(6, -2.0, 2.0);
    let ff = free_flying(&model, &mut data, &q, frame).unwrap().clone();
    assert!((ff.total_mass - w_urdf).abs() < 1e-12);
    // Each arm's own end effector (a branched tree: the other arm's joints still move the base).
    for name in ["left_tool", "right_tool", "left_hand", "right_hand"] {
        let f = model.frame_id(name).unwrap();
        let ffi = free_flying(&model, &mut data, &q, f).unwrap().clone();
        let (h, j) = dense(&model, &mut data, &q, f);
        let (js, hs, _) = dense_star(&h, &j);
        assert_mat_close(&dm(&ffi.j_star), &js, 1e-10, &format!("two-arm J* at {name}"));
        assert_mat_close(&ffi.h_star, &hs, 1e-10, "two-arm H*");
        let other = if name.starts_with("left") { 3..6 } else { 0..3 };
        assert!(other.clone().all(|c| ffi.j_star.column(c).norm() > 1e-6), "{name}: the other arm's joints move this hand through the base");
    }
    // The same satellite without the two 2 kg hands: every free-flying quantity changes.
    let mut d = model.description().clone();
    for l in d.links.iter_mut().filter(|l| l.name.ends_with("_hand")) {
        l.inertial = None;
    }
    let light = d.build(Base::Floating).unwrap();
    let mut ld = light.data();
    let b = data.base_pose();
    set_pose(&mut ld, &b.trans, &Rotation3::from_matrix_unchecked(b.rot));
    let lf = free_flying(&light, &mut ld, &q, light.frame_id("left_tool").unwrap()).unwrap().clone();
    assert!((ff.total_mass - lf.total_mass - 4.0).abs() < 1e-12, "w counts the hands");
    let lc = centroidal(&light, &mut ld, &q).unwrap().clone();
    let c = centroidal(&model, &mut data, &q).unwrap().clone();
    assert!((c.com - lc.com).norm() > 1e-4, "r_g counts the hands");
    assert!((c.inertia - lc.inertia).norm() > 1e-2, "I_g counts the hands");
    assert!((dm(&ff.j_star) - dm(&lf.j_star)).norm() > 1e-4, "J* counts the hands");
    assert!((&ff.h_star - &lf.h_star).norm() > 1e-2, "H* counts the hands");
}

// ---------------------------------------------------------------------------------------------
// Errors and allocation.

#[test]
fn bad_inputs_are_typed_errors() {
    let fixed = random_tree(141, 4, Base::Fixed);
    let mut fd = fixed.data();
    assert!(matches!(free_flying(&fixed, &mut fd, &[0.0; 4], FrameId(0)), Err(DynamicsError::FixedBase { .. })));
    assert!(matches!(centroidal(&fixed, &mut fd, &[0.0; 4]), Err(DynamicsError::FixedBase { .. })));
    // Massless base, one point-mass link: H_b (the composite inertia) is singular.
    let pm = ModelDescription::new("pm")
        .link(LinkSpec::new("base"))
        .link(LinkSpec::new("bob").with_inertia(Inertia::point(1.0, Vector3::new(1.0, 0.0, 0.0))))
        .joint(JointSpec::revolute("j", "base", "bob", [0.0, 0.0, 1.0]))
        .build(Base::Floating)
        .unwrap();
    let mut pd = pm.data();
    match free_flying(&pm, &mut pd, &[0.3], FrameId(0)) {
        Err(DynamicsError::NotPositiveDefinite { what, .. }) => assert!(what.contains("H_b"), "{what}"),
        other => panic!("expected H_b error, got {other:?}"),
    }
    let model = serial_arm(142, 7);
    let mut data = model.data();
    let tool = model.frame_id("tool").unwrap();
    assert!(matches!(free_flying(&model, &mut data, &[0.0; 6], tool), Err(DynamicsError::WrongLength { arg: "q", .. })));
    assert!(matches!(free_flying(&model, &mut data, &[0.0; 7], FrameId(99)), Err(DynamicsError::BadFrameId(99))));
    // Payload fields.
    let field = |r: Result<Payload, DynamicsError>| match r {
        Err(DynamicsError::BadPayload { field, .. }) => field,
        other => panic!("expected BadPayload, got {other:?}"),
    };
    let i3 = Matrix3::identity();
    for m in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert_eq!(field(Payload::new(m, Vector3::zeros(), i3)), "mass");
    }
    assert_eq!(field(Payload::new(1.0, Vector3::new(0.0, f64::NAN, 0.0), i3)), "com");
    assert_eq!(field(Payload::new(1.0, Vector3::zeros(), Matrix3::new(1.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0))), "inertia");
    assert_eq!(field(Payload::new(1.0, Vector3::zeros(), Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -0.5)))), "inertia");
    assert_eq!(field(Payload::new(1.0, Vector3::zeros(), Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 3.0)))), "inertia");
    // W given as a matrix.
    let ff = free_flying(&model, &mut data, &[0.1; 7], tool).unwrap().clone();
    let w_field = |w: Matrix6<f64>| match effective_payload(&ff, &w) {
        Err(DynamicsError::BadPayload { field, .. }) => field,
        other => panic!("expected BadPayload, got {other:?}"),
    };
    let mut nan = Matrix6::identity();
    nan[(2, 3)] = f64::NAN;
    let mut asym = Matrix6::identity();
    asym[(0, 5)] = 0.3;
    assert_eq!(w_field(nan), "W");
    assert_eq!(w_field(asym), "W");
    assert_eq!(w_field(-Matrix6::identity()), "W");
    assert_eq!(w_field(Matrix6::zeros()), "W");
    let mut small = DMatrix::zeros(6, 6);
    assert!(matches!(q_star_into(&ff, &Matrix6::identity(), &mut small), Err(DynamicsError::WrongLength { .. })));
    // A massless last link: H* is singular; J*, H* are still returned, Q* reports H*.
    let mut d = model.description().clone();
    for l in d.links.iter_mut().filter(|l| l.name == "link7" || l.name == "hand") {
        l.inertial = None;
    }
    let limp = d.build(Base::Floating).unwrap();
    let mut ld = limp.data();
    let lf = free_flying(&limp, &mut ld, &[0.1; 7], limp.frame_id("tool").unwrap()).unwrap();
    match q_star(lf, &Matrix6::identity()) {
        Err(DynamicsError::NotPositiveDefinite { what, .. }) => assert!(what.contains("H*"), "{what}"),
        other => panic!("expected H* error, got {other:?}"),
    }
    assert!(lf.lambda_star().is_err());
}

#[test]
fn free_flying_calls_do_not_allocate() {
    let model = serial_arm(151, 7);
    let mut data = model.data();
    data.reserve_dense().unwrap(); // the dense buffers, else allocated by the first calls
    let tool = model.frame_id("tool").unwrap();
    let q = Rng(151).vec(7, -1.0, 1.0);
    let mut out = DMatrix::zeros(7, 6);
    let w_point = Payload::point_mass(5.0).unwrap().spatial_inertia();
    let before = allocations();
    let w = Payload::new(30.0, Vector3::new(0.1, 0.2, 0.3), Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 2.5))).unwrap().spatial_inertia();
    let total = centroidal(&model, &mut data, &q).unwrap().total_mass;
    let ff = free_flying(&model, &mut data, &q, tool).unwrap();
    let ws = effective_payload(ff, &w).unwrap();
    let s = s_matrix(ff, &w).unwrap();
    q_star_into(ff, &w, &mut out).unwrap();
    q_star_into(ff, &w_point, &mut out).unwrap();
    let lambda = ff.lambda_star().unwrap();
    let after = allocations();
    assert_eq!(after - before, 0, "allocations in the free-flying hot path");
    assert!(total > 0.0 && ws.norm() > 0.0 && s.norm() > 0.0 && lambda.norm() > 0.0 && out.norm() > 0.0);
}

// ---------------------------------------------------------------------------------------------
// Closed-form inverses of spatial inertias (W⁻¹, K⁻¹).

#[test]
fn spatial_inertia_inverses_invert_w_and_k() {
    for seed in [41, 42, 43, 44] {
        let mut rng = Rng(seed);
        let i = random_payload_inertia(&mut rng);
        let p = Payload::new(i.mass, i.com * 4.0, i.rotational).unwrap();
        let w = p.spatial_inertia();
        let w_inv = p.spatial_inertia_inverse().expect("a rigid payload has an invertible W");
        assert!((w * w_inv - Matrix6::identity()).amax() < 1e-10 * w.amax() * w_inv.amax(), "W W⁻¹ (seed {seed})");
        assert!((w_inv - w_inv.transpose()).amax() == 0.0, "W⁻¹ symmetric");

        let model = random_tree(seed, 6, Base::Floating);
        let mut data = model.data();
        random_base_pose(&mut rng, &mut data);
        let q = rng.vec(model.nq(), -2.0, 2.0);
        for f in 0..model.frames().len() {
            let ff = free_flying(&model, &mut data, &q, FrameId(f)).unwrap();
            let k_inv = ff.k_inverse().expect("K is invertible when H_b is");
            // Against an independent inverse (nalgebra's Cholesky of the matrix K).
            let reference = ff.k.cholesky().unwrap().inverse();
            assert!((k_inv - reference).amax() < 1e-9 * reference.amax(), "K⁻¹ (seed {seed}, frame {f})");
        }
    }
    // Singular rotational inertia: no closed-form inverse (point mass, thin rod).
    assert!(Payload::point_mass(3.0).unwrap().spatial_inertia_inverse().is_none());
    let rod = Payload::new(2.0, Vector3::new(0.1, 0.0, 0.0), Matrix3::from_diagonal(&Vector3::new(0.0, 0.5, 0.5))).unwrap();
    assert!(rod.spatial_inertia_inverse().is_none());
    assert!(spatial_inertia_inverse(0.0, &Vector3::zeros(), &Matrix3::identity()).is_none());
    assert!(spatial_inertia_inverse(f64::NAN, &Vector3::zeros(), &Matrix3::identity()).is_none());
}

/// `W·S` in the paper's form `(W⁻¹ + K⁻¹)⁻¹` (Eq. 35): an oracle independent of the library's
/// `W − W (K + W)⁻¹ W`. Needs `W` of numerical rank 6 (errors for a point mass).
fn effective_payload_inverse_form(ff: &FreeFlyingTerms, w: &Matrix6<f64>) -> Result<Matrix6<f64>, DynamicsError> {
    let eig = SymmetricEigen::new(*w).eigenvalues;
    let not_pd = DynamicsError::NotPositiveDefinite { what: "W", pivot: 0, value: eig.min(), hint: "the inverse form needs W⁻¹" };
    // (NaN-aware: a NaN eigenvalue fails the comparison and refuses too.)
    let well_posed = eig.min() > 1e-9 * eig.max();
    if !well_posed {
        return Err(not_pd);
    }
    let w_inv = w.try_inverse().ok_or(not_pd.clone())?;
    let k_inv = ff.k.try_inverse().ok_or(not_pd.clone())?;
    let ws = (w_inv + k_inv).try_inverse().ok_or(not_pd)?;
    Ok((ws + ws.transpose()) * 0.5)
}

/// Issue 13 item 4: the `H*` factorization is computed on first use, per `free_flying` call:
/// after a call at another posture (or another frame), `Λ*` and `Q*` are those of the new terms,
/// equal to a fresh `Data`'s, never the previous factor's.
#[test]
fn lazy_h_star_factor_is_never_stale() {
    let (model, hand) = spacearm_testutil::sat7_with_hand(spacearm_model::Base::Floating);
    let mut data = model.data();
    let q1 = [0.3, -0.5, 0.8, 1.1, -0.4, 0.6, 0.2];
    let q2 = [-0.7, 0.4, -0.2, 0.9, 1.3, -0.8, 0.5];
    let w = spacearm_dynamics::Payload::new(20.0, nalgebra::Vector3::new(0.1, 0.0, 0.2), nalgebra::Matrix3::from_diagonal_element(0.5)).unwrap();
    let l1 = free_flying(&model, &mut data, &q1, hand).unwrap().lambda_star().unwrap();
    // Second call: read Q* first, then Λ* (either may be the first use).
    let ff2 = free_flying(&model, &mut data, &q2, hand).unwrap();
    let mut qs2 = nalgebra::DMatrix::zeros(7, 6);
    q_star_of_into(ff2, &w, &mut qs2).unwrap();
    let l2 = ff2.lambda_star().unwrap();
    let clone = ff2.clone();
    let mut fresh = model.data();
    let f = free_flying(&model, &mut fresh, &q2, hand).unwrap();
    assert_eq!(l2, f.lambda_star().unwrap());
    assert_ne!(l1, l2);
    let mut qs = nalgebra::DMatrix::zeros(7, 6);
    q_star_of_into(f, &w, &mut qs).unwrap();
    assert_eq!(qs2, qs);
    // A clone keeps its own terms and factor: computing another posture does not change it.
    free_flying(&model, &mut data, &q1, hand).unwrap();
    assert_eq!(clone.lambda_star().unwrap(), l2);
}
