//! Fixed-base dynamics against closed forms, finite differences and each other.

use nalgebra::{DMatrix, DVector, Matrix6xX, Rotation3, Vector3};
use spacearm_dynamics::*;
use spacearm_model::{Base, Model};
use spacearm_testutil::{Rng, planar_2r, random_tree};

/// Rotation vector of a small rotation: vee((R − Rᵀ)/2) (acos-based logs lose precision here).
fn small_log(r: &nalgebra::Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]) * 0.5
}

fn assert_close(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol * (1.0 + b.abs()), "{what}: {a} vs {b}");
}

#[test]
fn planar_2r_matches_closed_forms() {
    let (m, l) = (1.3, 0.9);
    let model = planar_2r(m, l);
    let mut data = model.data();
    let tip = model.frame_id("tip").unwrap();
    let i = m * l * l / 12.0;
    let lc = l / 2.0;
    let g = 9.81;
    for &(q1, q2) in &[(0.3, 0.7), (-1.1, 2.0), (2.5, -0.4)] {
        let q = [q1, q2];
        let mm = crba(&model, &mut data, &q).unwrap().clone();
        let c2 = f64::cos(q2);
        let m11 = 2.0 * i + m * lc * lc + m * (l * l + lc * lc + 2.0 * l * lc * c2);
        let m12 = i + m * (lc * lc + l * lc * c2);
        let m22 = i + m * lc * lc;
        assert_close(mm[(0, 0)], m11, 1e-12, "M11");
        assert_close(mm[(0, 1)], m12, 1e-12, "M12");
        assert_close(mm[(1, 0)], m12, 1e-12, "M21");
        assert_close(mm[(1, 1)], m22, 1e-12, "M22");
        // Gravity along −z: potential U = m g (z_c1 + z_c2).
        let gt = gravity_torques(&model, &mut data, &q).unwrap().clone();
        let (c1, c12) = (q1.cos(), (q1 + q2).cos());
        assert_close(gt[0], m * g * (lc * c1 + l * c1 + lc * c12), 1e-12, "G1");
        assert_close(gt[1], m * g * lc * c12, 1e-12, "G2");
        let j = frame_jacobian(&model, &mut data, &q, tip).unwrap().clone();
        let (s1, s12) = (q1.sin(), (q1 + q2).sin());
        // tip = (l c1 + l c12, 0, l s1 + l s12); ω = −y (q̇1 + q̇2).
        let expect = [[-l * s1 - l * s12, -l * s12], [0.0, 0.0], [l * c1 + l * c12, l * c12], [0.0, 0.0], [-1.0, -1.0], [0.0, 0.0]];
        for r in 0..6 {
            for c in 0..2 {
                assert_close(j[(r, c)], expect[r][c], 1e-12, "J");
            }
        }
        // Coriolis of the 2R arm: h = −m l lc sin q2; C q̇ = [h(2q̇1q̇2 + q̇2²), −h q̇1²].
        let v = [0.8, -1.7];
        let ct = coriolis_torques(&model, &mut data, &q, &v).unwrap().clone();
        let h = -m * l * lc * q2.sin();
        assert_close(ct[0], h * (2.0 * v[0] * v[1] + v[1] * v[1]), 1e-12, "C1");
        assert_close(ct[1], -h * v[0] * v[0], 1e-12, "C2");
    }
}

#[test]
fn crba_equals_rnea_columns_and_mass_matrix_is_spd() {
    for (seed, base) in [(1, Base::Fixed), (2, Base::Fixed), (3, Base::Floating), (4, Base::Floating)] {
        let mut model = random_tree(seed, 7, base);
        model.set_gravity(Vector3::new(0.3, -1.0, -9.0)).unwrap();
        let mut data = model.data();
        let mut rng = Rng(seed + 100);
        let q = rng.vec(model.nq(), -2.0, 2.0);
        let nv = model.nv();
        let mm = crba(&model, &mut data, &q).unwrap().clone();
        let zero = vec![0.0; nv];
        let g = rnea(&model, &mut data, &q, &zero, &zero).unwrap().clone();
        for c in 0..nv {
            let mut e = zero.clone();
            e[c] = 1.0;
            let col = rnea(&model, &mut data, &q, &zero, &e).unwrap() - &g;
            for r in 0..nv {
                assert_close(mm[(r, c)], col[r], 1e-10, "M column");
            }
        }
        assert!((&mm - mm.transpose()).norm() < 1e-12 * mm.norm());
        assert!(mm.clone().cholesky().is_some(), "M is SPD");
    }
}

/// World pose of every body's CoM (and rotation) for an independent kinetic-energy sum.
fn body_states(model: &Model, data: &mut Data, q: &[f64]) -> Vec<(Vector3<f64>, Rotation3<f64>)> {
    forward_kinematics(model, data, q).unwrap();
    let mut out = Vec::new();
    let base = data.base_pose();
    out.push((base.transform_point(&model.base_inertia().com), Rotation3::from_matrix_unchecked(base.rot)));
    for (i, b) in model.bodies().iter().enumerate() {
        let x = data.body_pose(i).unwrap();
        out.push((x.transform_point(&b.inertia.com), Rotation3::from_matrix_unchecked(x.rot)));
    }
    out
}

#[test]
fn kinetic_energy_from_mass_matrix_equals_sum_over_bodies() {
    // ½ νᵀ M ν against Σ ½(m|ṗ_c|² + ωᵀ I_w ω) with ṗ_c, ω from central differences of poses.
    for (seed, base) in [(5, Base::Fixed), (6, Base::Floating), (7, Base::Floating)] {
        let model = random_tree(seed, 6, base);
        let mut data = model.data();
        let mut rng = Rng(seed);
        let q = rng.vec(model.nq(), -2.0, 2.0);
        let nu = rng.vec(model.nv(), -1.0, 1.0);
        let nb = model.base_dofs();
        let mm = crba(&model, &mut data, &q).unwrap().clone();
        let nuv = DVector::from_column_slice(&nu);
        let ke_m = 0.5 * (nuv.transpose() * &mm * &nuv)[0];
        let h = 1e-6;
        let mut states = Vec::new();
        for sign in [-1.0, 1.0] {
            let qs: Vec<f64> = (0..model.nq()).map(|i| q[i] + sign * h * nu[nb + i]).collect();
            if base == Base::Floating {
                // Base twist in the base frame: p' = p + R v t, R' = R exp(ω t).
                let r = Rotation3::new(Vector3::new(nu[3], nu[4], nu[5]) * (sign * h));
                let p = Vector3::new(nu[0], nu[1], nu[2]) * (sign * h);
                let q4 = nalgebra::UnitQuaternion::from_rotation_matrix(&r);
                data.set_base_pose([p.x, p.y, p.z], [q4.i, q4.j, q4.k, q4.w]).unwrap();
            }
            states.push(body_states(&model, &mut data, &qs));
        }
        let mut ke = 0.0;
        let inertias: Vec<_> = std::iter::once(*model.base_inertia()).chain(model.bodies().iter().map(|b| b.inertia)).collect();
        for (k, inertia) in inertias.iter().enumerate() {
            if k == 0 && base == Base::Fixed {
                continue;
            }
            let (p0, r0) = states[0][k];
            let (p1, r1) = states[1][k];
            let pd = (p1 - p0) / (2.0 * h);
            let w = small_log((r1 * r0.inverse()).matrix()) / (2.0 * h);
            let rm = (r1.matrix() + r0.matrix()) * 0.5;
            let iw = rm * inertia.rotational * rm.transpose();
            ke += 0.5 * (inertia.mass * pd.norm_squared() + (w.transpose() * iw * w)[0]);
        }
        assert_close(ke_m, ke, 1e-7, "kinetic energy");
    }
}

#[test]
fn gravity_is_gradient_of_potential_and_coriolis_matches_lagrange() {
    for seed in [8, 9] {
        let model = random_tree(seed, 6, Base::Fixed);
        let mut data = model.data();
        let mut rng = Rng(seed);
        let q = rng.vec(model.nq(), -2.0, 2.0);
        let v = rng.vec(model.nq(), -1.0, 1.0);
        let n = model.nq();
        let potential = |data: &mut Data, q: &[f64]| -> f64 {
            let c = center_of_mass(&model, data, q).unwrap();
            -model.total_mass() * model.gravity().dot(&c)
        };
        let g = gravity_torques(&model, &mut data, &q).unwrap().clone();
        let h = 1e-6;
        let mut qp = q.clone();
        for i in 0..n {
            qp[i] = q[i] + h;
            let up = potential(&mut data, &qp);
            qp[i] = q[i] - h;
            let um = potential(&mut data, &qp);
            qp[i] = q[i];
            assert_close(g[i], (up - um) / (2.0 * h), 1e-6, "G = ∂U/∂q");
        }
        // Lagrange: C(q, q̇)q̇ = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q.
        let vv = DVector::from_column_slice(&v);
        let mass_at = |data: &mut Data, q: &[f64]| -> DMatrix<f64> { crba(&model, data, q).unwrap().clone() };
        let shift = |s: f64| -> Vec<f64> { q.iter().zip(&v).map(|(a, b)| a + s * b).collect() };
        let mdot = (mass_at(&mut data, &shift(h)) - mass_at(&mut data, &shift(-h))) / (2.0 * h);
        let mut expected = &mdot * &vv;
        for i in 0..n {
            qp[i] = q[i] + h;
            let kp = (vv.transpose() * mass_at(&mut data, &qp) * &vv)[0];
            qp[i] = q[i] - h;
            let km = (vv.transpose() * mass_at(&mut data, &qp) * &vv)[0];
            qp[i] = q[i];
            expected[i] -= 0.5 * (kp - km) / (2.0 * h);
        }
        let c = coriolis_torques(&model, &mut data, &q, &v).unwrap().clone();
        for i in 0..n {
            assert_close(c[i], expected[i], 1e-6, "C q̇ (Lagrange)");
        }
    }
}

fn pose_fd_jacobian(model: &Model, data: &mut Data, q: &[f64], frame: spacearm_model::FrameId) -> Matrix6xX<f64> {
    let h = 1e-6;
    let mut j = Matrix6xX::zeros(model.nq());
    let mut qp = q.to_vec();
    for i in 0..q.len() {
        qp[i] = q[i] + h;
        let xp = frame_placement(model, data, &qp, frame).unwrap();
        qp[i] = q[i] - h;
        let xm = frame_placement(model, data, &qp, frame).unwrap();
        qp[i] = q[i];
        let dp = (xp.trans - xm.trans) / (2.0 * h);
        let w = small_log(&(xp.rot * xm.rot.transpose())) / (2.0 * h);
        for r in 0..3 {
            j[(r, i)] = dp[r];
            j[(3 + r, i)] = w[r];
        }
    }
    j
}

#[test]
fn jacobian_and_jdot_qdot_match_finite_differences() {
    for seed in [10, 11, 12] {
        let model = random_tree(seed, 7, Base::Fixed);
        let mut data = model.data();
        let mut rng = Rng(seed);
        let q = rng.vec(model.nq(), -2.0, 2.0);
        let v = rng.vec(model.nq(), -1.0, 1.0);
        for f in 0..model.frames().len() {
            let frame = spacearm_model::FrameId(f);
            let j = frame_jacobian(&model, &mut data, &q, frame).unwrap().clone();
            let jfd = pose_fd_jacobian(&model, &mut data, &q, frame);
            assert!((&j - &jfd).norm() < 1e-7 * (1.0 + j.norm()), "frame {f}: J vs FD\n{j}\n{jfd}");
            // J̇q̇ = d/dt (J(q(t)) q̇) at q̈ = 0.
            let h = 1e-6;
            let vv = DVector::from_column_slice(&v);
            let qp: Vec<f64> = q.iter().zip(&v).map(|(a, b)| a + h * b).collect();
            let qm: Vec<f64> = q.iter().zip(&v).map(|(a, b)| a - h * b).collect();
            let jp = frame_jacobian(&model, &mut data, &qp, frame).unwrap() * &vv;
            let jm = frame_jacobian(&model, &mut data, &qm, frame).unwrap() * &vv;
            let fd = (jp - jm) / (2.0 * h);
            let jd = frame_jdot_qdot(&model, &mut data, &q, &v, frame).unwrap();
            for r in 0..6 {
                assert_close(jd[r], fd[r], 1e-6, "J̇q̇");
            }
        }
    }
}

#[test]
fn operational_space_inertia_inverts_j_minv_jt() {
    let model = random_tree(13, 7, Base::Fixed);
    let mut data = model.data();
    let q = Rng(13).vec(model.nq(), -2.0, 2.0);
    // The frame with the longest chain of joints, so the 3 task rows have full rank.
    let depth = |mut b: Option<usize>| {
        let mut d = 0;
        while let Some(i) = b {
            d += 1;
            b = model.bodies()[i].parent;
        }
        d
    };
    let f = (0..model.frames().len()).max_by_key(|&f| depth(model.frames()[f].body)).unwrap();
    let frame = spacearm_model::FrameId(f);
    assert!(depth(model.frames()[f].body) >= 3);
    let rows = [0usize, 2, 4];
    let lambda = operational_space_inertia(&model, &mut data, &q, frame, &rows).unwrap().clone_owned();
    let mm = crba(&model, &mut data, &q).unwrap().clone();
    let j = frame_jacobian(&model, &mut data, &q, frame).unwrap().clone();
    let js = DMatrix::from_fn(3, model.nv(), |r, c| j[(rows[r], c)]);
    let inv = &js * mm.try_inverse().unwrap() * js.transpose();
    let prod = inv * lambda;
    assert!((prod - DMatrix::identity(3, 3)).norm() < 1e-9);
}

#[test]
fn bad_inputs_are_typed_errors() {
    let model = planar_2r(1.0, 1.0);
    let mut data = model.data();
    assert!(matches!(crba(&model, &mut data, &[0.0]), Err(DynamicsError::WrongLength { arg: "q", expected: 2, got: 1 })));
    assert!(matches!(rnea(&model, &mut data, &[0.0, f64::NAN], &[0.0; 2], &[0.0; 2]), Err(DynamicsError::NonFinite { arg: "q", index: 1, .. })));
    assert!(matches!(rnea(&model, &mut data, &[0.0; 2], &[0.0; 3], &[0.0; 2]), Err(DynamicsError::WrongLength { arg: "v", .. })));
    assert!(matches!(frame_jacobian(&model, &mut data, &[0.0; 2], spacearm_model::FrameId(99)), Err(DynamicsError::BadFrameId(99))));
    let other = random_tree(1, 5, Base::Fixed);
    let mut wrong = other.data();
    assert!(matches!(crba(&model, &mut wrong, &[0.0; 2]), Err(DynamicsError::DataMismatch { .. })));
    assert!(data.set_base_pose([0.0; 3], [0.0, 0.0, 0.0, 2.0]).is_err());
    // Λ at a singular posture (arm stretched, task x and z) is an error, not NaN.
    let tip = model.frame_id("tip").unwrap();
    assert!(matches!(operational_space_inertia(&model, &mut data, &[0.0, 0.0], tip, &[0, 2]), Err(DynamicsError::NotPositiveDefinite { .. })));
}

/// A `Data` is tied to the model it was made for, not to its sizes: the same planar arm with
/// 40 kg links has the same nq, nv and frames, and its mass matrix differs; pairing data made
/// for one with the other is an error naming both, and a clone of the model keeps the pairing.
#[test]
fn data_of_another_model_of_the_same_sizes_is_refused() {
    let light = planar_2r(1.0, 1.0);
    let heavy = planar_2r(40.0, 1.0);
    assert_eq!((light.nq(), light.nv(), light.frames().len()), (heavy.nq(), heavy.nv(), heavy.frames().len()));
    let q = [0.3, -0.7];
    let m_heavy = crba(&heavy, &mut heavy.data(), &q).unwrap().clone();
    let m_light = crba(&light, &mut light.data(), &q).unwrap().clone();
    assert!((m_heavy[(0, 0)] - 40.0 * m_light[(0, 0)]).abs() < 1e-9 * m_heavy[(0, 0)], "the two models differ");
    let mut light_data = light.data();
    match crba(&heavy, &mut light_data, &q) {
        Err(DynamicsError::DataMismatch { data_model, model }) => {
            assert_ne!(data_model, model);
            assert!(data_model.contains(light.name()) && model.contains(heavy.name()), "{data_model} / {model}");
        }
        other => panic!("expected DataMismatch, got {other:?}"),
    }
    assert!(matches!(rnea(&heavy, &mut light_data, &q, &[0.0; 2], &[0.0; 2]), Err(DynamicsError::DataMismatch { .. })));
    assert!(matches!(frame_jacobian(&heavy, &mut light_data, &q, heavy.frame_id("tip").unwrap()), Err(DynamicsError::DataMismatch { .. })));
    // A clone is the same model; so is one whose gravity changed.
    let mut clone = heavy.clone();
    clone.set_gravity(nalgebra::Vector3::zeros()).unwrap();
    assert_eq!(crba(&clone, &mut heavy.data(), &q).unwrap(), &m_heavy);
}

/// `gravity_torques` has its own pass (weights summed over subtrees at the base origin); it
/// must equal the RNEA at rest, `rnea(q, 0, 0)`, on fixed and floating random trees, with
/// gravity along a random direction and the base turned and moved.
#[test]
fn gravity_pass_equals_the_rnea_at_rest() {
    let mut rng = Rng::new(41);
    let mut worst = 0.0f64;
    for seed in 0..60 {
        for base in [Base::Fixed, Base::Floating] {
            let n = 1 + (seed as usize % 12);
            let mut model = random_tree(seed, n, base);
            model.set_gravity(rng.unit_vector3() * 9.81).unwrap();
            let mut data = model.data();
            let axis = rng.unit_vector3();
            let q4 = nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), 3.0 * rng.signed());
            data.set_base_pose(rng.vec3(-5.0, 5.0), [q4.i, q4.j, q4.k, q4.w]).unwrap();
            let q = rng.vec(model.nq(), -3.0, 3.0);
            let zero = vec![0.0; model.nv()];
            let want = rnea(&model, &mut data, &q, &zero, &zero).unwrap().clone();
            let got = gravity_torques(&model, &mut data, &q).unwrap().clone();
            let err = (&got - &want).norm() / (1.0 + want.norm());
            worst = worst.max(err);
            assert!(err < 1e-13, "seed {seed} {base:?}: G {got} vs RNEA at rest {want}");
        }
    }
    println!("gravity pass vs RNEA at rest: worst relative difference {worst:e}");
}

/// `rotation_vector` inverts `axis_angle` to rounding at every angle from 1e-14 rad to π:
/// `‖v̂ − v‖ ≤ 4ε (1 + ‖v‖)` (nalgebra's `scaled_axis`, by `acos`, is off by up to 2e-8 near 0
/// and fails this), and `axis_angle(v̂)` reproduces `R`.
#[test]
fn rotation_vector_inverts_axis_angle_at_every_angle() {
    use spacearm_dynamics::spatial::{axis_angle, rotation_vector};
    let mut rng = Rng::new(71);
    let pi = std::f64::consts::PI;
    let mut angles = vec![0.0, 1e-14, 1e-12, 1e-10, 1e-8, 1e-6, 1e-3, 0.5, 1.0, pi / 2.0 - 1e-9, pi / 2.0 + 1e-9, 2.0, 3.0, pi - 1e-6, pi - 1e-9, pi];
    angles.extend((0..200).map(|_| rng.range(0.0, pi)));
    let mut nalgebra_worst = 0.0f64;
    for (i, &theta) in angles.iter().enumerate() {
        let axis = rng.unit_vector3();
        let r = axis_angle(&axis, theta);
        let v = rotation_vector(&r);
        let want = axis * theta;
        // At θ = π, a and −a are the same rotation.
        let err = if theta == pi { (v - want).norm().min((v + want).norm()) } else { (v - want).norm() };
        assert!(err <= 4.0 * f64::EPSILON * (1.0 + theta), "case {i}: θ = {theta:e}, error {err:e}");
        assert!((axis_angle(&v.normalize(), v.norm()) - r).amax() <= 1e-15 || theta == 0.0, "case {i}: θ = {theta:e}");
        if theta > 0.0 && theta < 1e-6 {
            let na = nalgebra::Rotation3::from_matrix_unchecked(r).scaled_axis();
            nalgebra_worst = nalgebra_worst.max((na - want).norm() / theta);
        }
    }
    // What the test guards against: the acos route's relative error below 1e-6 rad.
    assert!(nalgebra_worst > 1e-3, "nalgebra's scaled_axis is accurate here after all: {nalgebra_worst:e}");
}
