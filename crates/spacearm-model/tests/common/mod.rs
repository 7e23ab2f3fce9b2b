//! Test utilities: a seeded PRNG, hand-built rotations, and a random-tree description generator.
//! Nothing here calls into the crate's kinematics or inertia code, so tests can use it as an
//! independent reference.
#![allow(dead_code)]

use nalgebra::{Matrix3, Vector3};
use spacearm_model::{InertialSpec, JointLimits, JointSpec, JointSpecKind, LinkSpec, ModelDescription, Placement};

/// splitmix64: small, deterministic, good enough for test data.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    /// Uniform in 0..n.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    pub fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            v.swap(i, self.below(i + 1));
        }
    }
    pub fn vec3(&mut self, lo: f64, hi: f64) -> [f64; 3] {
        [self.range(lo, hi), self.range(lo, hi), self.range(lo, hi)]
    }
    /// A random unit vector (rejection sampling in the unit ball).
    pub fn unit_vec3(&mut self) -> [f64; 3] {
        loop {
            let v = Vector3::from(self.vec3(-1.0, 1.0));
            let n = v.norm();
            if n > 0.1 && n <= 1.0 {
                let u = v / n;
                return [u.x, u.y, u.z];
            }
        }
    }
}

pub fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
pub fn rot_y(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}
pub fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}
/// URDF roll-pitch-yaw: `R = Rz(yaw) Ry(pitch) Rx(roll)`, written out by hand.
pub fn rpy_matrix(rpy: [f64; 3]) -> Matrix3<f64> {
    rot_z(rpy[2]) * rot_y(rpy[1]) * rot_x(rpy[0])
}

/// A rigid transform as a plain (rotation, translation) pair, composed by hand.
#[derive(Debug, Clone, Copy)]
pub struct Pose {
    pub r: Matrix3<f64>,
    pub p: Vector3<f64>,
}

impl Pose {
    pub fn identity() -> Self {
        Self { r: Matrix3::identity(), p: Vector3::zeros() }
    }
    pub fn from_placement(pl: &Placement) -> Self {
        Self { r: rpy_matrix(pl.rpy), p: Vector3::from(pl.xyz) }
    }
    pub fn from_iso(iso: &nalgebra::Isometry3<f64>) -> Self {
        Self { r: *iso.rotation.to_rotation_matrix().matrix(), p: iso.translation.vector }
    }
    /// `self * other`: `other` expressed in `self`'s parent frame.
    pub fn then(&self, other: &Pose) -> Pose {
        Pose { r: self.r * other.r, p: self.p + self.r * other.p }
    }
    pub fn apply(&self, x: Vector3<f64>) -> Vector3<f64> {
        self.p + self.r * x
    }
}

pub fn assert_mat_close(a: &Matrix3<f64>, b: &Matrix3<f64>, tol: f64, what: &str) {
    let scale = 1.0 + b.norm();
    assert!((a - b).norm() <= tol * scale, "{what}: got\n{a}\nexpected\n{b}");
}
pub fn assert_vec_close(a: &Vector3<f64>, b: &Vector3<f64>, tol: f64, what: &str) {
    let scale = 1.0 + b.norm();
    assert!((a - b).norm() <= tol * scale, "{what}: got {a:?}, expected {b:?}");
}
pub fn assert_pose_close(a: &Pose, b: &Pose, tol: f64, what: &str) {
    assert_mat_close(&a.r, &b.r, tol, &format!("{what} (rotation)"));
    assert_vec_close(&a.p, &b.p, tol, &format!("{what} (translation)"));
}

/// `|d|² I − d dᵀ`: the parallel-axis term per unit mass.
pub fn parallel_axis(d: Vector3<f64>) -> Matrix3<f64> {
    Matrix3::identity() * d.dot(&d) - d * d.transpose()
}

/// A random valid inertial: mass in [0.1, 10], principal moments satisfying the triangle
/// inequality, rotated by a random rpy (`R diag Rᵀ`), CoM frame with a random origin and rpy.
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

/// Seeded random tree with `n` links: parent of link k chosen uniformly among links < k (in
/// generation order), joint types mixed (about a third fixed), random origins, axes, limits and
/// inertias (some links massless), then links and joints listed in shuffled order under
/// shuffled names. Returns the description and, for each link in generation order, its name.
pub fn random_tree(seed: u64, n: usize) -> (ModelDescription, Vec<String>) {
    let mut rng = Rng::new(seed);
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

/// Path of a file under `tests/data/`.
pub fn data(path: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(path)
}
