//! Feasibility restoration for the hand-pose equality `c(φ) = 0` (inverse kinematics,
//! docs/theory.md §5): Levenberg–Marquardt on `½‖c(φ)‖²` within the joint bounds. Every local
//! solve starts with it, and with a hand pose the pool restores each of its postures before
//! ranking them ([`crate::Screening::pool`]), so it runs in a workspace: one kinematic pass per
//! trial (the residual and the Jacobian together), no allocation once the workspace has its
//! shapes.

use nalgebra::{DMatrix, DVector};
use spacearm_dynamics::Data;
use spacearm_model::Model;

use crate::constraints::Constraints;
use crate::error::Result;
use crate::problem::HandTask;

/// The restoration's iterations at most (steps accepted or not) at the start of a local solve.
pub(crate) const MAX_ITERATIONS: usize = 100;

/// The same for a pool posture, which is only ranked ([`crate::Screening::pool`]): on the
/// release map's 6-D grid poses (`examples/scenarios/sat7_release_map.toml`, its first 12
/// points) 38 % of the pool's restorations do not reach the pose, after 51 iterations on average,
/// and 93 % of those that do take at most 30.
pub(crate) const POOL_ITERATIONS: usize = 30;

/// The first step's damping `μ₀` relative to the largest diagonal entry of `J Jᵀ` at the start
/// (Marquardt's scaling, as in Nielsen's choice of `μ₀`), so that the restoration does not
/// depend on the unit of length. The absolute `μ₀ = 0.01` m² used before was about 0.0003 of
/// `(J Jᵀ)ᵢᵢ` on sat7, and a robot ten times larger took other steps and other postures. From
/// random postures, far from the pose, that nearly Gauss–Newton first step overshot: on sat7's
/// hand-pose release (issue 14, the 576 pool postures of seeds 1–3) the restorations took 9.2
/// kinematic passes each, 8.2 with this (0.003 gave 8.7, 0.03 8.2), and reached the pose a
/// little more often (1721 against 1714 of 1728). The releases at six hand positions × seeds
/// 1–1000 miss the best cost as often as before (2 of 6000 each).
const INITIAL_DAMPING: f64 = 0.02;

/// The damping, relative as [`INITIAL_DAMPING`], above which no step decreases `‖c‖` (a local
/// minimum off the pose): the restoration gives up. About the absolute 1e6 m² of before on sat7.
const MAX_DAMPING: f64 = 1e5;

/// A restoration's workspace and result: the posture reached ([`Restore::q`]) and its residual.
#[derive(Debug, Clone, Default)]
pub(crate) struct Restore {
    q: Vec<f64>,
    trial: Vec<f64>,
    /// `c(φ)` and `∂c/∂φ` at `q`, then at the trial.
    c: DVector<f64>,
    jc: DMatrix<f64>,
    ct: DVector<f64>,
    jt: DMatrix<f64>,
}

impl Restore {
    /// The posture the last [`Restore::run`] reached.
    pub(crate) fn q(&self) -> &[f64] {
        &self.q
    }

    /// `max |cᵢ|` there (m, and rad with an orientation); 0 without a hand pose.
    pub(crate) fn residual(&self) -> f64 {
        self.c.amax()
    }

    /// Restores `q0` (within `lb`, `ub`) until `max |cᵢ| ≤ 0.1·tolerance`, or until no step
    /// decreases `‖c‖` (the damping above [`MAX_DAMPING`]), or `max_iterations`. A joint at a bound that
    /// the step pushes further out is held there: its column is dropped and the step solved again
    /// (at most one pass per joint). Clamped instead, the step is not the LM step, its decrease
    /// test fails and μ grows until the loop gives up off the pose (24 of seed 1's 64 hand-pose
    /// starts did so on sat7).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn run(
        &mut self,
        constraints: &Constraints,
        model: &Model,
        data: &mut Data,
        task: &HandTask,
        q0: &[f64],
        lb: &[f64],
        ub: &[f64],
        tolerance: f64,
        max_iterations: usize,
    ) -> Result<()> {
        self.q.clear();
        self.q.extend_from_slice(q0);
        constraints.equalities_with_jacobian(model, data, &self.q, task, &mut self.c, &mut self.jc)?;
        let m = self.c.len();
        if m == 0 {
            return Ok(());
        }
        // Marquardt's damping scaled to the problem: fractions of the largest `(J Jᵀ)ᵢᵢ`.
        let scale = self.jc.row_iter().map(|r| r.norm_squared()).fold(0.0, f64::max);
        let mut mu = INITIAL_DAMPING * scale;
        for _ in 0..max_iterations {
            if self.c.amax() <= 0.1 * tolerance {
                break;
            }
            let stepped = if m == 3 { self.step::<3>(mu, lb, ub) } else { self.step::<6>(mu, lb, ub) };
            if !stepped {
                break;
            }
            constraints.equalities_with_jacobian(model, data, &self.trial, task, &mut self.ct, &mut self.jt)?;
            if self.ct.norm() < self.c.norm() {
                std::mem::swap(&mut self.q, &mut self.trial);
                std::mem::swap(&mut self.c, &mut self.ct);
                std::mem::swap(&mut self.jc, &mut self.jt);
                mu = (mu * 0.3).max(1e-12 * scale);
            } else {
                mu *= 10.0;
                if mu > MAX_DAMPING * scale {
                    break;
                }
            }
        }
        Ok(())
    }

    /// The trial `φ − Jᵀ(J Jᵀ + μI)⁻¹ c` into `trial`, clamped to the bounds, for a residual of
    /// `M` rows, with the held joints' columns zero (in `jt`, column-major: a column of `M`
    /// entries per joint). `false` where `J Jᵀ + μI` is not positive definite to rounding.
    fn step<const M: usize>(&mut self, mu: f64, lb: &[f64], ub: &[f64]) -> bool {
        if self.jt.shape() == self.jc.shape() {
            self.jt.copy_from(&self.jc);
        } else {
            self.jt = self.jc.clone();
        }
        let Ok(c) = <&[f64; M]>::try_from(self.c.as_slice()) else { return false };
        let y = loop {
            let mut a = [[0.0; M]; M];
            for col in self.jt.as_slice().as_chunks::<M>().0 {
                for r in 0..M {
                    for s in 0..=r {
                        a[r][s] += col[r] * col[s];
                    }
                }
            }
            let Some(y) = solve_damped(a, mu, c) else { return false };
            let mut held = false;
            for (k, col) in self.jt.as_mut_slice().as_chunks_mut::<M>().0.iter_mut().enumerate() {
                let x = self.q[k] - dot(col, &y);
                if col.iter().any(|v| *v != 0.0) && ((x < lb[k] && self.q[k] <= lb[k]) || (x > ub[k] && self.q[k] >= ub[k])) {
                    *col = [0.0; M];
                    held = true;
                }
            }
            if !held {
                break y;
            }
        };
        self.trial.clear();
        let cols = self.jt.as_slice().as_chunks::<M>().0;
        self.trial.extend(cols.iter().enumerate().map(|(k, col)| (self.q[k] - dot(col, &y)).clamp(lb[k], ub[k])));
        true
    }
}

/// `(A + μI)⁻¹ c` for the lower triangle `a` of a symmetric positive semi-definite `A`
/// (Cholesky); `None` where a pivot is not positive (or not finite).
// Indexed as the textbook factorization and substitutions are written.
#[allow(clippy::needless_range_loop)]
fn solve_damped<const M: usize>(mut a: [[f64; M]; M], mu: f64, c: &[f64; M]) -> Option<[f64; M]> {
    for r in 0..M {
        a[r][r] += mu;
    }
    // a[r][s], s ≤ r, becomes L (row r, column s).
    for j in 0..M {
        let mut d = a[j][j];
        for k in 0..j {
            d -= a[j][k] * a[j][k];
        }
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        let l = d.sqrt();
        a[j][j] = l;
        for i in j + 1..M {
            let mut s = a[i][j];
            for k in 0..j {
                s -= a[i][k] * a[j][k];
            }
            a[i][j] = s / l;
        }
    }
    let mut y = *c;
    for i in 0..M {
        for k in 0..i {
            y[i] -= a[i][k] * y[k];
        }
        y[i] /= a[i][i];
    }
    for i in (0..M).rev() {
        for k in i + 1..M {
            y[i] -= a[k][i] * y[k];
        }
        y[i] /= a[i][i];
    }
    Some(y)
}

/// `colᵀ y`.
fn dot<const M: usize>(col: &[f64; M], y: &[f64; M]) -> f64 {
    col.iter().zip(y).map(|(a, b)| a * b).sum()
}
