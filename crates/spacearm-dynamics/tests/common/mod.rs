//! Test utilities: a seeded random-tree generator and small hand-built models.
#![allow(dead_code)]

use nalgebra::{Matrix3, Rotation3, Vector3};
use spacearm_model::{Base, Inertia, JointLimits, JointSpec, LinkSpec, Model, ModelDescription, Placement};

/// SplitMix64: deterministic, dependency-free.
pub struct Rng(pub u64);
impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        z ^ (z >> 31)
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    pub fn unit(&mut self) -> Vector3<f64> {
        loop {
            let v = Vector3::new(self.uniform(-1., 1.), self.uniform(-1., 1.), self.uniform(-1., 1.));
            if v.norm() > 0.2 && v.norm() < 1.0 {
                return v.normalize();
            }
        }
    }
    pub fn vec(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(lo, hi)).collect()
    }
    pub fn inertia(&mut self) -> Inertia {
        let r = Rotation3::new(self.unit() * self.uniform(0.0, 3.0));
        let (a, b) = (self.uniform(0.05, 1.0), self.uniform(0.05, 1.0));
        let c = self.uniform((a - b).abs() + 0.01, a + b);
        let rot = r.matrix() * Matrix3::from_diagonal(&Vector3::new(a, b, c)) * r.matrix().transpose();
        Inertia { mass: self.uniform(0.5, 5.0), com: Vector3::new(self.uniform(-0.3, 0.3), self.uniform(-0.3, 0.3), self.uniform(-0.3, 0.3)), rotational: rot }
    }
}

/// A random tree with `n` moving joints (revolute or prismatic, axes unit-normalised exactly)
/// plus some fixed-joint links carrying mass; `seed` decides everything.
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
        let origin = Placement::new(
            [rng.uniform(-1., 1.), rng.uniform(-1., 1.), rng.uniform(-1., 1.)],
            [rng.uniform(-3., 3.), rng.uniform(-1.5, 1.5), rng.uniform(-3., 3.)],
        );
        let axis = rng.unit();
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

/// Planar 2R arm in the x–z plane (joint axes −y so positive angles lift from +x toward +z),
/// uniform rods of mass `m`, length `l`, first joint at the origin.
pub fn planar_2r(m: f64, l: f64) -> Model {
    ModelDescription::new("planar2r")
        .link(LinkSpec::new("ground"))
        .link(LinkSpec::new("link1").with_inertia(Inertia::rod(m, l, Vector3::x())))
        .link(LinkSpec::new("link2").with_inertia(Inertia::rod(m, l, Vector3::x())))
        .link(LinkSpec::new("tip"))
        .joint(JointSpec::revolute("j1", "ground", "link1", [0.0, -1.0, 0.0]))
        .joint(JointSpec::revolute("j2", "link1", "link2", [0.0, -1.0, 0.0]).origin(Placement::translation([l, 0.0, 0.0])))
        .joint(JointSpec::fixed("tip_joint", "link2", "tip").origin(Placement::translation([l, 0.0, 0.0])))
        .build(Base::Fixed)
        .unwrap()
}
