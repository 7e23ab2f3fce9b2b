//! The RNEA's two joint paths (unrotated canonical revolute joints by plane rotations, every
//! other joint by general transforms) against a second RNEA written with 6×6 spatial matrices
//! (RBDA Table 5.1, spatial_v2 style) from the model's public description alone; and the
//! poses [`Data::body_pose`] composes after an RNEA (which leaves the base-frame poses stale).

use nalgebra::{DVector, Isometry3, Matrix3, Matrix6, Vector3, Vector6};
use spacearm_dynamics::*;
use spacearm_model::{Base, Inertia, JointLimits, JointSpec, LinkSpec, Model, ModelDescription, Placement};
use spacearm_testutil::Rng;

/// A tree mixing every joint structure the RNEA distinguishes: revolute about `±eₖ` with a
/// zero-rpy origin (the plane path), revolute about `±eₖ` with a rotated origin, revolute
/// about a general axis, prismatic along `±eₖ`.
fn mixed_tree(seed: u64, n: usize, base: Base) -> Model {
    let mut rng = Rng(seed);
    let mut d = ModelDescription::new(format!("mixed{seed}")).link(LinkSpec::new("l0").with_inertia(rng.inertia()));
    for k in 1..=n {
        let parent = format!("l{}", rng.below(k));
        let mut axis = [0.0; 3];
        axis[rng.below(3)] = if rng.chance(0.5) { 1.0 } else { -1.0 };
        let xyz = rng.vec3(-0.8, 0.8);
        let kind = rng.below(10);
        let rpy = if kind < 6 { [0.0; 3] } else { rng.vec3(-2.0, 2.0) };
        let name = format!("j{k}");
        let child = format!("l{k}");
        let joint = match kind {
            0..=7 => JointSpec::revolute(&name, &parent, &child, axis),
            8 => {
                let a = rng.unit_vector3();
                JointSpec::revolute(&name, &parent, &child, [a.x, a.y, a.z])
            }
            _ => JointSpec::prismatic(&name, &parent, &child, axis),
        };
        let joint = joint.origin(Placement::new(xyz, rpy)).limits(JointLimits::new(-3.0, 3.0, 2.0, 100.0));
        d = d.joint(joint).link(LinkSpec::new(child).with_inertia(rng.inertia()));
    }
    d.build(base).expect("valid tree")
}

fn skew(x: &Vector3<f64>) -> Matrix3<f64> {
    x.cross_matrix()
}

/// Motion transform parent → child coordinates for the child pose `t` in the parent, in the
/// `[v; ω]` / `[f; n]` ordering: `[Rᵀ, −Rᵀp̂; 0, Rᵀ]` (forces go back by its transpose).
fn motion_transform(t: &Isometry3<f64>) -> Matrix6<f64> {
    let rt = t.rotation.to_rotation_matrix().matrix().transpose();
    let mut x = Matrix6::zeros();
    x.fixed_view_mut::<3, 3>(0, 0).copy_from(&rt);
    x.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-rt * skew(&t.translation.vector)));
    x.fixed_view_mut::<3, 3>(3, 3).copy_from(&rt);
    x
}

/// `[m 1, −m ĉ; m ĉ, I_c − m ĉ ĉ]`.
fn spatial_inertia(i: &Inertia) -> Matrix6<f64> {
    let c = skew(&i.com);
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Matrix3::identity() * i.mass));
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-c * i.mass));
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&(c * i.mass));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&(i.rotational - c * c * i.mass));
    m
}

/// `crm(x)`: `x × m` for motions `[v; ω]`.
fn crm(x: &Vector6<f64>) -> Matrix6<f64> {
    let (v, w) = (x.fixed_rows::<3>(0).into_owned(), x.fixed_rows::<3>(3).into_owned());
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&skew(&w));
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&skew(&v));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&skew(&w));
    m
}

/// The reference RNEA (base at the world origin, unrotated).
fn rnea_reference(model: &Model, q: &[f64], v: &[f64], a: &[f64], g: Vector3<f64>) -> DVector<f64> {
    let nb = if model.is_floating() { 6 } else { 0 };
    let n = model.nq();
    let g6 = Vector6::new(g.x, g.y, g.z, 0.0, 0.0, 0.0);
    let (v0, a0) = if nb == 6 { (Vector6::from_column_slice(&v[..6]), Vector6::from_column_slice(&a[..6]) - g6) } else { (Vector6::zeros(), -g6) };
    let (mut vs, mut as_, mut fs, mut xs) = (vec![Vector6::zeros(); n], vec![Vector6::zeros(); n], vec![Vector6::zeros(); n], vec![Matrix6::zeros(); n]);
    for (i, b) in model.bodies().iter().enumerate() {
        let ax = b.joint.axis.into_inner();
        let s = if b.joint.is_prismatic() { Vector6::new(ax.x, ax.y, ax.z, 0.0, 0.0, 0.0) } else { Vector6::new(0.0, 0.0, 0.0, ax.x, ax.y, ax.z) };
        xs[i] = motion_transform(&(b.joint.placement * b.joint.motion(q[i])));
        let (vp, ap) = b.parent.map_or((v0, a0), |p| (vs[p], as_[p]));
        vs[i] = xs[i] * vp + s * v[nb + i];
        as_[i] = xs[i] * ap + s * a[nb + i] + crm(&vs[i]) * s * v[nb + i];
        let inertia = spatial_inertia(&b.inertia);
        fs[i] = inertia * as_[i] - crm(&vs[i]).transpose() * inertia * vs[i];
    }
    let i0 = spatial_inertia(model.base_inertia());
    let mut f0 = i0 * a0 - crm(&v0).transpose() * i0 * v0;
    let mut tau = DVector::zeros(nb + n);
    for (i, b) in model.bodies().iter().enumerate().rev() {
        let ax = b.joint.axis.into_inner();
        let s = if b.joint.is_prismatic() { Vector6::new(ax.x, ax.y, ax.z, 0.0, 0.0, 0.0) } else { Vector6::new(0.0, 0.0, 0.0, ax.x, ax.y, ax.z) };
        tau[nb + i] = s.dot(&fs[i]);
        let fp = xs[i].transpose() * fs[i];
        match b.parent {
            Some(p) => fs[p] += fp,
            None => f0 += fp,
        }
    }
    if nb == 6 {
        tau.fixed_rows_mut::<6>(0).copy_from(&f0);
    }
    tau
}

#[test]
fn both_joint_paths_match_a_spatial_matrix_rnea() {
    let mut worst = 0.0f64;
    for seed in 0..60 {
        for base in [Base::Fixed, Base::Floating] {
            let model = mixed_tree(seed, 3 + (seed as usize % 9), base);
            let mut data = model.data();
            let g = model.gravity();
            let mut rng = Rng(1000 + seed);
            for _ in 0..5 {
                let q = rng.vec(model.nq(), -3.0, 3.0);
                let v = rng.vec(model.nv(), -2.0, 2.0);
                let a = rng.vec(model.nv(), -2.0, 2.0);
                let want = rnea_reference(&model, &q, &v, &a, g);
                let got = rnea(&model, &mut data, &q, &v, &a).unwrap();
                let scale = want.amax().max(1.0);
                let err = (got - &want).amax() / scale;
                assert!(err < 1e-12, "seed {seed} {base:?}: RNEA differs from the reference by {err:e}\n{got}\n{want}");
                worst = worst.max(err);
                let zero = vec![0.0; model.nv()];
                let want = rnea_reference(&model, &q, &v, &zero, g);
                let got = nonlinear_effects(&model, &mut data, &q, &v).unwrap();
                assert!((got - &want).amax() <= 1e-12 * want.amax().max(1.0), "seed {seed} {base:?}: C(q, ν)ν + G");
            }
        }
    }
    assert!(worst > 0.0, "compared nonzero differences (the reference is a separate computation)");
}

#[test]
fn body_poses_after_an_rnea_are_those_of_forward_kinematics() {
    for seed in 0..30 {
        let model = mixed_tree(seed, 8, Base::Floating);
        let mut data = model.data();
        let quat = nalgebra::Vector4::new(0.2, -0.4, 0.1, 0.88).normalize();
        data.set_base_pose([7.0e6, -3.0, 2.0], [quat.x, quat.y, quat.z, quat.w]).unwrap();
        let mut rng = Rng(seed);
        let q = rng.vec(model.nq(), -3.0, 3.0);
        let v = rng.vec(model.nv(), -1.0, 1.0);
        // Poses of another posture first, so that stale poses would show.
        forward_kinematics(&model, &mut data, &vec![0.5; model.nq()]).unwrap();
        rnea(&model, &mut data, &q, &v, &v).unwrap();
        let after_rnea: Vec<_> = (0..model.nq()).map(|i| data.body_pose(i).unwrap()).collect();
        assert!(data.body_pose(model.nq()).is_none());
        forward_kinematics(&model, &mut data, &q).unwrap();
        for (i, x) in after_rnea.iter().enumerate() {
            let want = data.body_pose(i).unwrap();
            let dr = (x.rot - want.rot).amax();
            let dp = (x.trans - want.trans).amax();
            assert!(dr < 1e-14 && dp < 1e-8, "seed {seed} body {i}: rotation {dr:e}, position {dp:e} m (at 7e6 m)");
        }
    }
}
