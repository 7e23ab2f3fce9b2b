//! [`Rng`]: SplitMix64, small, deterministic and dependency-free, with the draws the tests use.

use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Vector3};
use spacearm_model::Inertia;

/// SplitMix64 (Steele, Lea, Flood 2014): the state advances by the golden-ratio increment and
/// each output is a mix of it. Good enough for test data, and the same on every platform.
///
/// The state is public so `Rng(seed)` and [`Rng::new`] are the same generator. Every method
/// draws a fixed number of outputs in a fixed order (the rejection samplers excepted, which
/// draw until they accept), so a seed always gives the same sequence.
#[derive(Debug, Clone)]
pub struct Rng(pub u64);

impl Rng {
    /// The generator with state `seed`.
    pub const fn new(seed: u64) -> Self {
        Rng(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1): the top 53 bits of one output.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi): `lo + (hi − lo) u`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Uniform in [−1, 1) (`2u − 1`).
    pub fn signed(&mut self) -> f64 {
        2.0 * self.uniform() - 1.0
    }

    /// Uniform in `0..n` (`n > 0`; modulo, so very slightly biased for large `n`).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    /// `true` with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.uniform() < p
    }

    /// Shuffles `v` in place (Fisher–Yates, from the back).
    pub fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            v.swap(i, self.below(i + 1));
        }
    }

    /// `n` entries uniform in [lo, hi).
    pub fn vec(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.range(lo, hi)).collect()
    }

    /// Three entries uniform in [lo, hi).
    pub fn vec3(&mut self, lo: f64, hi: f64) -> [f64; 3] {
        [self.range(lo, hi), self.range(lo, hi), self.range(lo, hi)]
    }

    /// A random 3-D unit vector as an array: [`Rng::vec3`] in [−1, 1)³ until its norm is in
    /// (0.1, 1], then divided by it. (The random URDF descriptions of
    /// [`crate::random_tree_description`] use it; it draws differently from
    /// [`Rng::unit_vector3`].)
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

    /// A random 3-D unit vector: three draws in [−1, 1) until the norm is in (0.2, 1), then
    /// normalized. (The random models of [`crate::random_tree`] use it; it draws differently
    /// from [`Rng::unit_vec3`].)
    pub fn unit_vector3(&mut self) -> Vector3<f64> {
        loop {
            let v = Vector3::new(self.range(-1., 1.), self.range(-1., 1.), self.range(-1., 1.));
            if v.norm() > 0.2 && v.norm() < 1.0 {
                return v.normalize();
            }
        }
    }

    /// Standard normal (Box–Muller, two uniforms per draw).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    /// A `rows × cols` matrix of standard normals, filled column by column.
    pub fn normal_matrix(&mut self, rows: usize, cols: usize) -> DMatrix<f64> {
        DMatrix::from_fn(rows, cols, |_, _| self.normal())
    }

    /// A vector of `len` standard normals.
    pub fn normal_vector(&mut self, len: usize) -> DVector<f64> {
        DVector::from_fn(len, |_, _| self.normal())
    }

    /// A `rows × cols` matrix uniform in [−1, 1) ([`Rng::signed`]), filled column by column.
    pub fn signed_matrix(&mut self, rows: usize, cols: usize) -> DMatrix<f64> {
        DMatrix::from_fn(rows, cols, |_, _| self.signed())
    }

    /// A uniformly distributed unit vector of length `len` (a normalized [`Rng::normal_vector`],
    /// drawn again if its norm is below 1e-3).
    pub fn unit_vector(&mut self, len: usize) -> DVector<f64> {
        loop {
            let v = self.normal_vector(len);
            let n = v.norm();
            if n > 1e-3 {
                return v / n;
            }
        }
    }

    /// A random symmetric positive definite `n × n` matrix, eigenvalues roughly in [0.1, 10]:
    /// `B Bᵀ / n + 0.1 I` with `B` [`Rng::normal_matrix`], symmetrized.
    pub fn spd(&mut self, n: usize) -> DMatrix<f64> {
        let b = self.normal_matrix(n, n);
        let m = &b * b.transpose() / n as f64 + DMatrix::identity(n, n) * 0.1;
        (&m + m.transpose()) * 0.5
    }

    /// A random valid body inertia: principal moments `a, b` in [0.05, 1) and `c` satisfying the
    /// triangle inequality (with a 0.01 margin), rotated by a random rotation; mass in
    /// [0.5, 5) kg; CoM in [−0.3, 0.3)³ m.
    pub fn inertia(&mut self) -> Inertia {
        let r = Rotation3::new(self.unit_vector3() * self.range(0.0, 3.0));
        let (a, b) = (self.range(0.05, 1.0), self.range(0.05, 1.0));
        let c = self.range((a - b).abs() + 0.01, a + b);
        let rot = r.matrix() * Matrix3::from_diagonal(&Vector3::new(a, b, c)) * r.matrix().transpose();
        Inertia { mass: self.range(0.5, 5.0), com: Vector3::new(self.range(-0.3, 0.3), self.range(-0.3, 0.3), self.range(-0.3, 0.3)), rotational: rot }
    }
}
