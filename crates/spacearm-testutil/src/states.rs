//! [`States`]: the seeded random robot states every benchmark cycles through (issue 14 item 1),
//! one state per iteration, so a bench's number is an average over postures and not the cost of
//! one lucky (or unlucky) posture.
//!
//! Each state `i` has, for a model with `nq` joints and `nv = nq + base_dofs` velocities:
//!
//! - `q(i)` (`nq`): each joint uniform within its position limits `[lower, upper]` when both are
//!   finite, else uniform in `[−π, π]` (continuous joints, missing limits);
//! - `v(i)` (`nv`): the base twist (floating base: `[v; ω]` in the base frame, linear first)
//!   uniform in `±`[`BASE_RATE`] per component, each joint rate uniform in `±` its velocity limit
//!   when finite, else `±`[`JOINT_RATE`];
//! - `a(i)` (`nv`): base and joint accelerations uniform in `±`[`BASE_RATE`] and
//!   `±`[`JOINT_RATE`] per component;
//! - `tau(i)` (`nv`): the torque given to forward dynamics: zero on the base (free flight), each
//!   joint uniform in `±` its effort limit when finite, else `±`[`JOINT_TORQUE`].
//!
//! Drawn from [`Rng`] with a fixed seed, in a fixed order (state by state: `q`, `v`, `a`, `tau`),
//! so every run and every bench sees the same set. Generating [`BENCH_STATES`] states of a 7-joint
//! arm takes microseconds (≈ 40 k draws), cheap enough for `cargo test --benches`, where each
//! bench runs once.

use spacearm_model::Model;

use crate::rng::Rng;

/// The number of states the benches cycle through (≥ 1000; a power of two, so the wrap is a mask).
pub const BENCH_STATES: usize = 1024;
/// The seed of the benches' state set.
pub const BENCH_SEED: u64 = 0x5A7_2026;
/// Half-width of the uniform base twist and base acceleration components (m/s, rad/s; m/s², rad/s²).
pub const BASE_RATE: f64 = 0.1;
/// Half-width of a joint's rate (rad/s or m/s) without a finite velocity limit, and of every joint
/// acceleration (rad/s² or m/s²).
pub const JOINT_RATE: f64 = 1.0;
/// Half-width of a joint's forward-dynamics torque (N·m or N) without a finite effort limit.
pub const JOINT_TORQUE: f64 = 10.0;

/// A fixed set of random states of one model, stored flat (state `i` at `i·nq..`, `i·nv..`).
#[derive(Debug, Clone)]
pub struct States {
    n: usize,
    nq: usize,
    nv: usize,
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    tau: Vec<f64>,
}

impl States {
    /// [`BENCH_STATES`] states of `model` from [`BENCH_SEED`]: the set every bench uses.
    pub fn bench(model: &Model) -> Self {
        Self::random(model, BENCH_STATES, BENCH_SEED)
    }

    /// `count` states of `model` drawn from `seed` (see the module documentation for the ranges).
    pub fn random(model: &Model, count: usize, seed: u64) -> Self {
        let nq = model.nq();
        let nb = model.base_dofs();
        let nv = nq + nb;
        let limits: Vec<_> = model.bodies().iter().map(|b| b.joint.limits).collect();
        let mut rng = Rng::new(seed);
        let mut s = States {
            n: count,
            nq,
            nv,
            q: Vec::with_capacity(count * nq),
            v: Vec::with_capacity(count * nv),
            a: Vec::with_capacity(count * nv),
            tau: Vec::with_capacity(count * nv),
        };
        let sym = |rng: &mut Rng, h: f64| h * rng.signed();
        for _ in 0..count {
            for l in &limits {
                let (lo, hi) = if l.lower.is_finite() && l.upper.is_finite() && l.lower < l.upper {
                    (l.lower, l.upper)
                } else {
                    (-std::f64::consts::PI, std::f64::consts::PI)
                };
                s.q.push(rng.range(lo, hi));
            }
            for _ in 0..nb {
                s.v.push(sym(&mut rng, BASE_RATE));
            }
            for l in &limits {
                let h = if l.velocity.is_finite() && l.velocity > 0.0 { l.velocity } else { JOINT_RATE };
                s.v.push(sym(&mut rng, h));
            }
            for _ in 0..nb {
                s.a.push(sym(&mut rng, BASE_RATE));
            }
            for _ in 0..nq {
                s.a.push(sym(&mut rng, JOINT_RATE));
            }
            s.tau.extend(std::iter::repeat_n(0.0, nb));
            for l in &limits {
                let h = if l.effort.is_finite() && l.effort > 0.0 { l.effort } else { JOINT_TORQUE };
                s.tau.push(sym(&mut rng, h));
            }
        }
        s
    }

    /// The number of states.
    pub fn len(&self) -> usize {
        self.n
    }
    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Joint positions of state `i` (`nq`).
    pub fn q(&self, i: usize) -> &[f64] {
        &self.q[i * self.nq..(i + 1) * self.nq]
    }
    /// Generalized velocity of state `i` (`nv`, base twist first).
    pub fn v(&self, i: usize) -> &[f64] {
        &self.v[i * self.nv..(i + 1) * self.nv]
    }
    /// Generalized acceleration of state `i` (`nv`, base first).
    pub fn a(&self, i: usize) -> &[f64] {
        &self.a[i * self.nv..(i + 1) * self.nv]
    }
    /// Forward-dynamics torque of state `i` (`nv`, zero base wrench first).
    pub fn tau(&self, i: usize) -> &[f64] {
        &self.tau[i * self.nv..(i + 1) * self.nv]
    }

    /// Keeps the states for which `keep(q, v, a)` holds, in order, and returns how many were
    /// dropped (for the benches of calls that fail on some postures: the failures are counted and
    /// excluded before timing).
    pub fn retain(&mut self, mut keep: impl FnMut(&[f64], &[f64], &[f64]) -> bool) -> usize {
        let n = self.len();
        let (nq, nv) = (self.nq, self.nv);
        let mut out = 0;
        for i in 0..n {
            if keep(&self.q[i * nq..(i + 1) * nq], &self.v[i * nv..(i + 1) * nv], &self.a[i * nv..(i + 1) * nv]) {
                if out != i {
                    self.q.copy_within(i * nq..(i + 1) * nq, out * nq);
                    self.v.copy_within(i * nv..(i + 1) * nv, out * nv);
                    self.a.copy_within(i * nv..(i + 1) * nv, out * nv);
                    self.tau.copy_within(i * nv..(i + 1) * nv, out * nv);
                }
                out += 1;
            }
        }
        self.q.truncate(out * nq);
        self.v.truncate(out * nv);
        self.a.truncate(out * nv);
        self.tau.truncate(out * nv);
        self.n = out;
        n - out
    }

    /// A wrapping index over the states: `let mut k = states.cycle(); b.iter(|| f(states.q(k.next())))`.
    ///
    /// # Panics
    ///
    /// If the set is empty.
    pub fn cycle(&self) -> Cycle {
        assert!(!self.is_empty(), "no states to cycle through");
        Cycle { i: 0, n: self.len() }
    }
}

/// The index of [`States::cycle`]: `0, 1, …, len − 1, 0, 1, …`.
#[derive(Debug, Clone)]
pub struct Cycle {
    i: usize,
    n: usize,
}

impl Cycle {
    /// `0, 1, …, n − 1, 0, …` (for benches cycling through their own inputs).
    ///
    /// # Panics
    ///
    /// If `n` is zero.
    pub fn new(n: usize) -> Self {
        assert!(n > 0, "no states to cycle through");
        Cycle { i: 0, n }
    }
    /// The current index, then advances (wrapping).
    #[inline]
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> usize {
        let i = self.i;
        self.i = if i + 1 == self.n { 0 } else { i + 1 };
        i
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::sat7;
    use spacearm_model::Base;

    #[test]
    fn ranges_sizes_and_retain() {
        let m = sat7(Base::Floating);
        let mut s = States::bench(&m);
        assert_eq!(s.len(), BENCH_STATES);
        for i in 0..s.len() {
            assert!(s.q(i).iter().all(|x| x.abs() <= 3.0));
            assert!(s.v(i)[..6].iter().all(|x| x.abs() <= BASE_RATE) && s.v(i)[6..].iter().all(|x| x.abs() <= 1.0));
            assert!(s.tau(i)[..6].iter().all(|&x| x == 0.0));
        }
        let q5 = s.q(5).to_vec();
        let dropped = s.retain(|q, _, _| q[0] > 0.0);
        assert_eq!(dropped + s.len(), BENCH_STATES);
        assert!((0..s.len()).all(|i| s.q(i)[0] > 0.0));
        assert!(q5[0] <= 0.0 || (0..s.len()).any(|i| s.q(i) == q5.as_slice()));
        let mut k = s.cycle();
        let first: Vec<usize> = (0..s.len() + 2).map(|_| k.next()).collect();
        assert_eq!(&first[s.len()..], &[0, 1]);
    }
}
