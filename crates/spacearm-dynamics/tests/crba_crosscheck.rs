//! CRBA cross-checks: `M eₖ = rnea(q, 0, eₖ)` with zero gravity (the RNEA is an independent
//! recursion), on random trees with general and canonical axes, prismatic, branching and fixed
//! joints, fixed and floating bases (random base poses), and on sat7.

use nalgebra::{DMatrix, Vector3};
use spacearm_dynamics::*;
use spacearm_model::{Base, JointLimits, JointSpec, LinkSpec, Model, ModelDescription, Placement};
use spacearm_testutil::{Rng, random_tree, sat7};

/// As `spacearm_testutil::random_tree`, but half the axes are `±eₖ` and half the placements have no rotation.
fn canonical_tree(seed: u64, n: usize, base: Base) -> Model {
    let mut rng = Rng(seed);
    let mut d = ModelDescription::new(format!("canon{seed}")).link(LinkSpec::new("l0").with_inertia(rng.inertia()));
    let mut names = vec!["l0".to_string()];
    let (mut moving, mut k) = (0, 0);
    while moving < n {
        k += 1;
        let parent = names[rng.below(names.len())].clone();
        let child = format!("l{k}");
        let xyz = [rng.range(-1., 1.), rng.range(-1., 1.), rng.range(-1., 1.)];
        let rpy = if rng.below(2) == 0 { [0.0; 3] } else { [rng.range(-3., 3.), rng.range(-1.5, 1.5), rng.range(-3., 3.)] };
        let axis = if rng.below(4) == 0 {
            let a = rng.unit_vector3();
            [a.x, a.y, a.z]
        } else {
            let mut a = [0.0; 3];
            a[rng.below(3)] = if rng.below(2) == 0 { 1.0 } else { -1.0 };
            a
        };
        let kind = rng.below(10);
        let j = if kind < 2 && moving > 0 {
            JointSpec::fixed(&format!("j{k}"), &parent, &child)
        } else if kind < 4 {
            moving += 1;
            JointSpec::prismatic(&format!("j{k}"), &parent, &child, axis).limits(JointLimits::new(-1.0, 1.0, 2.0, 100.0))
        } else {
            moving += 1;
            JointSpec::revolute(&format!("j{k}"), &parent, &child, axis).limits(JointLimits::new(-3.0, 3.0, 2.0, 100.0))
        };
        d = d.joint(j.origin(Placement::new(xyz, rpy))).link(LinkSpec::new(child.clone()).with_inertia(rng.inertia()));
        names.push(child);
    }
    d.build(base).expect("random tree is valid")
}

fn max_rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).abs().max() / b.abs().max()
}

fn check(model: &Model, seed: u64, worst: &mut f64) {
    let mut rng = Rng(seed ^ 0x5eed);
    let mut model = model.clone();
    model.set_gravity(Vector3::zeros()).unwrap();
    let model = &model;
    let mut data = model.data();
    if model.is_floating() {
        let p = [rng.range(-2., 2.), rng.range(-2., 2.), rng.range(-2., 2.)];
        let u = rng.unit_vector3() * (rng.range(0.0, 3.0) * 0.5).sin();
        let w = (1.0 - u.norm_squared()).sqrt();
        data.set_base_pose(p, [u.x, u.y, u.z, w]).unwrap();
    }
    let q = rng.vec(model.nq(), -2.0, 2.0);
    let nv = model.nv();
    let m = crba(model, &mut data, &q).unwrap().clone();
    assert_eq!(m, m.transpose(), "M is symmetric");
    let mut from_rnea = DMatrix::zeros(nv, nv);
    let zero = vec![0.0; nv];
    for k in 0..nv {
        let mut e = zero.clone();
        e[k] = 1.0;
        from_rnea.column_mut(k).copy_from(rnea(model, &mut data, &q, &zero, &e).unwrap());
    }
    let rel = max_rel(&m, &from_rnea);
    assert!(rel < 1e-12, "seed {seed}: |M − M_rnea| / |M| = {rel:e}");
    *worst = worst.max(rel);
}

#[test]
fn crba_columns_match_rnea() {
    let mut worst = 0.0f64;
    for seed in 0..200 {
        for base in [Base::Fixed, Base::Floating] {
            let n = 1 + (seed as usize % 12);
            check(&random_tree(seed, n, base), seed, &mut worst);
            check(&canonical_tree(seed, n, base), seed, &mut worst);
        }
    }
    for base in [Base::Fixed, Base::Floating] {
        check(&sat7(base), 7, &mut worst);
    }
    eprintln!("worst |M − M_rnea| / |M| = {worst:e}");
}
