//! Feasibility restoration for the hand-pose equality `c(φ) = 0` (inverse kinematics,
//! docs/theory.md §5): Levenberg–Marquardt on `½‖c(φ)‖²` within the joint bounds. Every local
//! solve starts with it, and with a hand pose the pool restores each of its postures before
//! ranking them ([`crate::Screening::pool`]), so it runs in a workspace: one kinematic pass per
//! trial (the residual and the Jacobian together), no allocation once the workspace has its
//! shapes.

use nalgebra::{DMatrix, DVector, Matrix6, Vector6};
use spacearm_dynamics::Data;
use spacearm_dynamics::linalg::{cholesky_in_place, cholesky_solve_in_place};
use spacearm_model::Model;

use crate::constraints::Constraints;
use crate::error::Result;
use crate::problem::HandTask;

/// The restoration's iterations at most (steps accepted or not).
const MAX_ITERATIONS: usize = 100;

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
    /// decreases `‖c‖` (the damping above 1e6), or [`MAX_ITERATIONS`]. A joint at a bound that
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
    ) -> Result<()> {
        self.q.clear();
        self.q.extend_from_slice(q0);
        constraints.equalities_with_jacobian(model, data, &self.q, task, &mut self.c, &mut self.jc)?;
        let m = self.c.len();
        if m == 0 {
            return Ok(());
        }
        let mut mu = 1e-2;
        for _ in 0..MAX_ITERATIONS {
            if self.c.amax() <= 0.1 * tolerance {
                break;
            }
            // The LM step `Jᵀ(J Jᵀ + μI)⁻¹ c` with the held joints' columns zero (in `jt`).
            if self.jt.shape() == self.jc.shape() {
                self.jt.copy_from(&self.jc);
            } else {
                self.jt = self.jc.clone();
            }
            let step = loop {
                let mut a = Matrix6::<f64>::identity() * mu;
                for r in 0..m {
                    for s in 0..=r {
                        a[(r, s)] += self.jt.row(r).dot(&self.jt.row(s));
                    }
                }
                let mut y = Vector6::zeros();
                y.as_mut_slice()[..m].copy_from_slice(self.c.as_slice());
                if cholesky_in_place(&mut a, m).is_err() {
                    break None;
                }
                cholesky_solve_in_place(&a, m, &mut y, 1);
                let mut held = false;
                for k in 0..self.q.len() {
                    let d: f64 = (0..m).map(|r| self.jt[(r, k)] * y[r]).sum();
                    let x = self.q[k] - d;
                    if self.jt.column(k).iter().any(|v| *v != 0.0) && ((x < lb[k] && self.q[k] <= lb[k]) || (x > ub[k] && self.q[k] >= ub[k])) {
                        self.jt.column_mut(k).fill(0.0);
                        held = true;
                    }
                }
                if !held {
                    break Some(y);
                }
            };
            let Some(y) = step else { break };
            self.trial.clear();
            for k in 0..self.q.len() {
                let d: f64 = (0..m).map(|r| self.jt[(r, k)] * y[r]).sum();
                self.trial.push((self.q[k] - d).clamp(lb[k], ub[k]));
            }
            constraints.equalities_with_jacobian(model, data, &self.trial, task, &mut self.ct, &mut self.jt)?;
            if self.ct.norm() < self.c.norm() {
                std::mem::swap(&mut self.q, &mut self.trial);
                std::mem::swap(&mut self.c, &mut self.ct);
                std::mem::swap(&mut self.jc, &mut self.jt);
                mu = (mu * 0.3).max(1e-12);
            } else {
                mu *= 10.0;
                if mu > 1e6 {
                    break;
                }
            }
        }
        Ok(())
    }
}
