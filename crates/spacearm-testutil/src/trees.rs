//! Seeded random kinematic trees: [`random_tree`], a built [`Model`] with `n` moving joints, and
//! [`random_tree_description`], a shuffled URDF-like [`ModelDescription`] of `n` links with every
//! joint type. They draw differently and serve different tests (dynamics and capability
//! algorithms on valid models; the model crate's parsing, compiling and round trips).

use nalgebra::{Matrix3, Vector3};
use spacearm_model::{Base, InertialSpec, JointLimits, JointSpec, JointSpecKind, LinkSpec, Model, ModelDescription, Placement};

use crate::rng::Rng;
use crate::rotations::rpy_matrix;

/// A random tree with `n` moving joints (revolute or prismatic, with limits; axes normalized
/// exactly) plus some fixed-joint links, every link carrying mass ([`Rng::inertia`]); `seed`
/// decides everything ([`Rng::new`]`(seed)`). Links `l0` (the root) to `lK` in generation order,
/// joint `jk` above link `lk`; built with `base`.
///
/// # Panics
///
/// If the tree does not build (it always does: every link has a positive mass).
pub fn random_tree(seed: u64, n: usize, base: Base) -> Model {
    let mut rng = Rng(seed);
    let mut d = ModelDescription::new(format!("random{seed}")).link(LinkSpec::new("l0").with_inertia(rng.inertia()));
    let mut names = vec!["l0".to_string()];
    let mut moving = 0;
    let mut k = 0;
    while moving < n {
        k += 1;
        let parent = names[rng.below(names.len())].clone();
        let child = format!("l{k}");
        let origin =
            Placement::new([rng.range(-1., 1.), rng.range(-1., 1.), rng.range(-1., 1.)], [rng.range(-3., 3.), rng.range(-1.5, 1.5), rng.range(-3., 3.)]);
        let axis = rng.unit_vector3();
        let axis = [axis.x, axis.y, axis.z];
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
        d = d.joint(j.origin(origin)).link(LinkSpec::new(child.clone()).with_inertia(rng.inertia()));
        names.push(child);
    }
    d.build(base).expect("random tree is valid")
}

/// A random valid inertial: mass in [0.1, 10), principal moments satisfying the triangle
/// inequality, rotated by a random rpy (`R diag Rᵀ`, [`rpy_matrix`]), CoM frame with a random
/// origin and rpy.
pub fn random_inertial(rng: &mut Rng) -> InertialSpec {
    let mass = rng.range(0.1, 10.0);
    let a = rng.range(0.01, 1.0);
    let b = rng.range(0.01, 1.0);
    let c = rng.range((a - b).abs(), a + b);
    let r = rpy_matrix(rng.vec3(-3.0, 3.0));
    let i = r * Matrix3::from_diagonal(&Vector3::new(a, b, c)) * r.transpose();
    InertialSpec {
        origin: Placement::new(rng.vec3(-0.5, 0.5), rng.vec3(-3.0, 3.0)),
        mass,
        inertia: [i[(0, 0)], 0.5 * (i[(0, 1)] + i[(1, 0)]), 0.5 * (i[(0, 2)] + i[(2, 0)]), i[(1, 1)], 0.5 * (i[(1, 2)] + i[(2, 1)]), i[(2, 2)]],
    }
}

/// A seeded random tree description with `n` links: the parent of link k chosen uniformly among
/// links < k (in generation order), joint types mixed (about a third fixed), random origins,
/// axes ([`Rng::unit_vec3`]), limits and inertias ([`random_inertial`]; some links massless),
/// then links and joints listed in shuffled order under shuffled names. Returns the description
/// (not built) and, for each link in generation order, its name.
///
/// The generator is [`Rng::new`]`(seed ^ 0x9E37_79B9_7F4A_7C15)`.
pub fn random_tree_description(seed: u64, n: usize) -> (ModelDescription, Vec<String>) {
    let mut rng = Rng::new(seed ^ 0x9E37_79B9_7F4A_7C15);
    let mut ids: Vec<usize> = (0..n).collect();
    rng.shuffle(&mut ids);
    let names: Vec<String> = ids.iter().map(|i| format!("link_{i}")).collect();
    let mut links = Vec::with_capacity(n);
    for name in &names {
        let mut l = LinkSpec::new(name.clone());
        if !rng.chance(0.15) {
            l = l.with_inertial(random_inertial(&mut rng));
        }
        links.push(l);
    }
    let mut joints = Vec::with_capacity(n.saturating_sub(1));
    for k in 1..n {
        let parent = rng.below(k);
        let kind = match rng.below(6) {
            0 | 1 => JointSpecKind::Fixed,
            2 => JointSpecKind::Continuous,
            3 => JointSpecKind::Prismatic,
            _ => JointSpecKind::Revolute,
        };
        let name = format!("joint_{}", ids[k]);
        let origin = Placement::new(rng.vec3(-1.0, 1.0), rng.vec3(-3.0, 3.0));
        let j = match kind {
            JointSpecKind::Fixed => JointSpec::fixed(&name, &names[parent], &names[k]),
            JointSpecKind::Continuous => {
                let mut j = JointSpec::continuous(&name, &names[parent], &names[k], rng.unit_vec3());
                if rng.chance(0.5) {
                    j = j.limits(JointLimits { velocity: rng.range(0.5, 5.0), effort: rng.range(1.0, 100.0), ..JointLimits::unlimited() });
                }
                j
            }
            JointSpecKind::Prismatic => JointSpec::prismatic(&name, &names[parent], &names[k], rng.unit_vec3()).limits(JointLimits::new(
                rng.range(-1.0, 0.0),
                rng.range(0.0, 1.0),
                rng.range(0.1, 2.0),
                rng.range(1.0, 500.0),
            )),
            _ => {
                let j = JointSpec::revolute(&name, &names[parent], &names[k], rng.unit_vec3());
                if rng.chance(0.3) {
                    j // no limits at all: every limit infinite
                } else {
                    j.limits(JointLimits::new(rng.range(-3.0, 0.5), rng.range(0.5, 3.0), rng.range(0.5, 5.0), rng.range(1.0, 100.0)))
                }
            }
        };
        joints.push(j.origin(origin));
    }
    rng.shuffle(&mut links);
    rng.shuffle(&mut joints);
    (ModelDescription { name: format!("random_tree_{seed}"), links, joints }, names)
}
