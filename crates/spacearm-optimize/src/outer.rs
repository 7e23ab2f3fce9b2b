//! The outer problem of docs/theory.md §5: minimize an objective over the joint angles within their
//! limits, subject to optional constraints — a local SQP.
//!
//! Sℓ₁QP with a trust region (Fletcher): each iteration solves the QP (exactly, by the dense
//! dual active-set method of `denseqp`; without equality or inequality constraints it is a box
//! QP, solved by `boxqp`)
//!
//! ```text
//! min_d  ∇fᵀd + ½dᵀBd + ρ(Σ eᵢ⁺ + eᵢ⁻ + Σ vⱼ)
//! s.t.   c + ∇c d = e⁺ − e⁻,   g + ∇g d + v ≥ 0,   e, v ≥ 0,
//!        max(lb − φ, −Δ) ≤ d ≤ min(ub − φ, Δ)
//! ```
//!
//! (always feasible; tried first with `e = v = 0` imposed, which gives the same step whenever
//! that is feasible and `ρ` bounds its multipliers: [`crate::composite::step_exact`]), and
//! accepts the step by the ratio of actual to predicted decrease of the
//! exact penalty `f + ρ(‖c‖₁ + ‖min(g, 0)‖₁)`. `B` is a damped-BFGS (Powell) approximation of
//! the Lagrangian's Hessian; `∇f` comes from [`crate::objective`], `∇c`, `∇g` by central
//! differences of kinematics — both only at accepted points (a rejected trial point costs one
//! problem build and inner solve, not the `n` more of the gradient). Each start is first moved
//! onto the equality constraints (the grasp pose) by Levenberg–Marquardt inverse kinematics
//! (joints at their bounds held there). Where the limits cannot be met at the start, a first
//! phase minimizes the required `max |τᵢ|/τᵢ^lim` until it drops below 0.95, or until it stops
//! anywhere below 1 (a local minimum of the ratio where the limits can be met); the real
//! objective takes over from there.
//!
//! Where a stopping test (step, predicted decrease, stagnation) fires while the criticality
//! measure [`LocalResult::kkt_residual`] is still above its tolerance, the solve takes a
//! backtracked steepest-descent step of the exact penalty (the minimizer of its first-order
//! model within the criticality box, which decreases the merit wherever the measure is
//! positive), lowers `ρ` to twice the last multipliers, restarts the curvature model at the
//! scale of that step, and goes on (up to
//! `MAX_RESTARTS` times, in practice until the iteration budget ends).

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use spacearm_dynamics::Data;
use spacearm_model::Model;

use crate::constraints::Constraints;
use crate::error::Result;
use crate::inner::TorqueSolution;
use crate::objective::{Evaluation, FD_STEP, PostureObjective};
use crate::problem::HandTask;
use crate::restore::Restore;

/// Settings of one local solve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LocalSettings {
    /// SQP iterations at most.
    pub max_iterations: usize,
    /// Initial trust-region radius, rad.
    pub initial_radius: f64,
    /// Stop when the trust region or the accepted step is below this, rad.
    pub step_tolerance: f64,
    /// Stop when the predicted decrease is below this fraction of `1 + |f|`.
    pub decrease_tolerance: f64,
    /// Stop when 8 iterations decreased the merit by less than this fraction of `1 + |f|`.
    pub stagnation_tolerance: f64,
    /// A stopped solve is [`LocalStatus::Converged`] only if its
    /// [`LocalResult::kkt_residual`] is at most this fraction of `1 + |f|` (else the solve
    /// goes on with a descent step, until its budget ends). The default `1e-4`: on sat7 the solves that stop with a
    /// residual of 3e-5 to 3e-4 N·m/rad have their value converged to 1e-10 (the remaining
    /// slope lies along a direction the curvature model holds at ~50 N·m/rad²).
    pub kkt_tolerance: f64,
}

impl Default for LocalSettings {
    fn default() -> Self {
        LocalSettings {
            max_iterations: 150,
            initial_radius: 0.4,
            step_tolerance: 1e-7,
            decrease_tolerance: 1e-10,
            stagnation_tolerance: 1e-5,
            kkt_tolerance: 1e-4,
        }
    }
}

/// How a local solve ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum LocalStatus {
    /// Converged: the solve ended (by a stopping test or its budget) at a point satisfying every
    /// constraint within its tolerance whose criticality measure [`LocalResult::kkt_residual`]
    /// is at most [`LocalSettings::kkt_tolerance`] (first-order stationary, kinks of `Σ|τ|`
    /// included).
    Converged,
    /// Iteration limit reached (the solve's) before the KKT tolerance; the point is feasible,
    /// not shown to be a local optimum.
    MaxIterations,
    /// A start the multi-start's screening ([`crate::Screening`]) did not continue, stopped by
    /// the screening's budget: the point is feasible, not shown to be a local optimum, and its
    /// criticality measure was not computed ([`LocalResult::kkt_residual`] is `+∞`). A start
    /// that stopped on its own within the screening is certified as any other.
    Screened,
    /// The descent steps and restarts that follow a stop above
    /// [`LocalSettings::kkt_tolerance`] ran out (`MAX_RESTARTS`) at a feasible point whose
    /// criticality measure [`LocalResult::kkt_residual`] is still above the tolerance: not
    /// shown to be a local optimum. (Normally the iteration budget ends first.)
    Stalled,
    /// Stopped at a point violating a constraint (or where no torque within the limits exists).
    Infeasible,
}

/// Result of one local solve.
#[derive(Debug, Clone, Serialize)]
pub struct LocalResult {
    /// How the solve ended.
    pub status: LocalStatus,
    /// The final posture, rad, model order (within the joint bounds).
    pub q: Vec<f64>,
    /// The objective at `q` (units of the [`PostureObjective`]); `+∞` where undefined.
    pub value: f64,
    /// The inner solution at `q`: torques, accelerations, status.
    pub inner: TorqueSolution,
    /// SQP iterations done.
    pub iterations: usize,
    /// Objective values computed, trial points included (finite differences not counted).
    pub evaluations: usize,
    /// Largest equality residual at `q`: a hand position error component (m) or rotation-vector
    /// component (rad); 0 without a pose constraint.
    pub equality_residual: f64,
    /// Largest inequality violation at `q` (how far `σ_min` is below its bound); 0 if none.
    pub inequality_violation: f64,
    /// The first-order criticality measure at `q` (objective units per rad): the decrease of
    /// the exact penalty's linear model within a box of [`CRITICALITY_RADIUS`] around `q`
    /// (inside the joint bounds), divided by that radius ([`crate::composite`]). Zero exactly at
    /// a KKT point, a kink of `Σ|τ|` included; for a smooth objective without constraints it is
    /// the ℓ₁ norm of the gradient projected on the bounds. `+∞` where it could not be computed,
    /// or was not: a start the multi-start's screening did not continue and that did not stop on
    /// its own ([`LocalStatus::Screened`], or [`LocalStatus::Infeasible`] there).
    pub kkt_residual: f64,
}

/// The largest accepted violation of an inequality (`σ_min` below its bound, in its units).
const INEQUALITY_TOLERANCE: f64 = 1e-8;

/// The largest violation [`OuterProblem::polish`] corrects at the end of a run (beyond it the
/// run has not converged onto the constraint).
const POLISH_LIMIT: f64 = 1e-4;

/// Descent steps and restarts of the curvature model per local solve when a stopping test
/// fires above the KKT tolerance; each counts as an iteration, so in practice the iteration
/// budget ends such a solve first ([`LocalStatus::MaxIterations`], not certified).
const MAX_RESTARTS: usize = 1000;

/// The exact penalty's initial `ρ`, relative to `1 + |f|` at the start; each QP step raises it
/// to twice its largest constraint multiplier if that is more.
const INITIAL_PENALTY: f64 = 10.0;

/// At a restart ([`OuterProblem::iterate`]) `ρ` comes down to twice the last step's largest
/// constraint multiplier — the least the exact penalty needs to be exact — but not below this
/// fraction of `1 + |f|`. A `ρ` far above the multipliers makes each step's constraint error
/// (third order after the second-order correction) outweigh a small slope: capture_7dof's
/// effective-mass run (f ≈ 86 kg, ρ = 875 from the start's 10 (1 + |f|)) crawled along its
/// grasp curve at a slope of 0.02 kg/rad and ended at `MaxIterations` 0.003 kg above the
/// curve's minimum, which it now reaches (`Optimal`).
const PENALTY_FLOOR: f64 = 0.1;

/// The box radius of the criticality measure [`LocalResult::kkt_residual`], rad.
pub const CRITICALITY_RADIUS: f64 = 0.1;

/// Joint bounds `[lb, ub]` from the model's limits (±π for unlimited joints).
pub fn joint_bounds(model: &Model) -> (Vec<f64>, Vec<f64>) {
    let pi = std::f64::consts::PI;
    model
        .bodies()
        .iter()
        .map(|b| {
            let l = &b.joint.limits;
            (if l.lower.is_finite() { l.lower } else { -pi }, if l.upper.is_finite() { l.upper } else { pi })
        })
        .unzip()
}

struct Point {
    q: Vec<f64>,
    eval: Evaluation,
    /// The inner problem at `q` (with its solution set and free-flying terms), kept until the
    /// gradient is computed.
    built: Option<crate::objective::Built>,
    phase1: bool,
    c: DVector<f64>,
    g: DVector<f64>,
    /// `J*`'s smallest singular triple at `q` where `g` came from it (for `∂σ_min/∂φ`).
    sv: Option<crate::singular::MinSingular>,
    jc: DMatrix<f64>,
    jg: DMatrix<f64>,
    /// The torques' linearization for the composite subproblem ([`crate::composite`]; `Σ|τ|`
    /// of a free-flying problem without a base bound, outside phase 1).
    lin: Option<crate::composite::Linearized>,
}

/// The objective of an outer problem with its constraints.
pub struct OuterProblem<'a> {
    /// The robot.
    pub model: &'a Model,
    /// The hand frame, payload, commanded acceleration and torque limits.
    pub task: &'a HandTask,
    /// What is minimized over the joint angles.
    pub objective: PostureObjective,
    /// The optional hand pose and singularity constraints.
    pub constraints: &'a Constraints,
}

impl OuterProblem<'_> {
    fn point(&self, data: &mut Data, q: &[f64], phase1: bool, evals: &mut usize) -> Result<Point> {
        let mut p = self.trial(data, q, phase1, evals)?;
        self.complete(data, &mut p)?;
        Ok(p)
    }

    /// A trial point: objective value and constraint residuals only (a rejected step needs no
    /// derivatives; [`OuterProblem::complete`] adds them on acceptance).
    fn trial(&self, data: &mut Data, q: &[f64], phase1: bool, evals: &mut usize) -> Result<Point> {
        let (eval, built) = self.objective.value(self.model, data, q, self.task, phase1)?;
        *evals += 1;
        let c = self.constraints.equalities(self.model, data, q, self.task)?;
        let j_star = built.as_ref().and_then(|b| b.parts.as_ref()).map(|p| &p.j_star);
        let (g, sv) = self.constraints.inequalities_with(self.model, data, q, self.task, j_star)?;
        let (jc, jg) = (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0));
        Ok(Point { q: q.to_vec(), eval, built, phase1, c, g, sv, jc, jg, lin: None })
    }

    /// The pool's ranking of a random posture `q` ([`crate::Screening::pool`]): whether a
    /// constraint is violated there, and the objective (one inner solve; the `σ_min` bound
    /// tested on the same `J*`, [`Constraints::violated_with`]). With a hand pose, `q` is first
    /// restored onto it in `restore` ([`Restore::run`], within `lb`, `ub`, with at most
    /// [`crate::restore::POOL_ITERATIONS`]) and ranked where it
    /// lands, where its local solve will start; one that does not reach the pose counts as
    /// violated. Where violated, the objective is `NaN` (not solved) unless `value_if_violated`:
    /// the pool ranks violated postures last, so their values matter only when fewer than the
    /// starts asked for are admissible.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn screening_key(
        &self,
        data: &mut Data,
        work: &mut crate::objective::PoolWork,
        restore: &mut Restore,
        q: &[f64],
        lb: &[f64],
        ub: &[f64],
        value_if_violated: bool,
    ) -> Result<(bool, f64)> {
        let (q, off_pose) = if self.constraints.hand_pose.is_some() {
            self.restore(data, restore, q, lb, ub, crate::restore::POOL_ITERATIONS)?;
            (restore.q(), restore.residual() > self.tolerance())
        } else {
            (q, false)
        };
        self.objective.pool_key(self.model, data, work, q, self.task, value_if_violated, |data, j_star| {
            Ok(off_pose || self.constraints.violated_with(self.model, data, q, self.task, j_star)?)
        })
    }

    /// The objective's gradient and the constraint Jacobians at a trial point.
    fn complete(&self, data: &mut Data, p: &mut Point) -> Result<()> {
        let mut built = p.built.take();
        let parts = built.as_mut().and_then(|b| b.parts.take());
        let (problem, reduced) = match &built {
            Some(b) => (Some(&b.problem), Some(&b.reduced)),
            None => (None, None),
        };
        // One pass of exact derivatives serves the objective and σ_min (crate::gradient).
        let exact_f = p.eval.value.is_finite() && self.objective.has_exact_gradient(self.model, problem);
        let mut jg = None;
        if self.model.is_floating() && (exact_f || !p.g.is_empty()) {
            let local = match parts {
                Some(parts) => crate::gradient::local_from(self.model, data, &p.q, self.task, parts),
                None => crate::gradient::local(self.model, data, &p.q, self.task),
            };
            match local {
                Ok(local) => {
                    if exact_f {
                        // The data Jacobians at φ̈* serve the gradient and the torques' linearization.
                        let x = DVector::from_column_slice(&p.eval.inner.accel);
                        let (gt, ga) = local.data_jacobians(self.task, &x)?;
                        self.objective.exact_gradient_from(&gt, &ga, p.phase1, &mut p.eval);
                        if let (false, PostureObjective::Torque(cost), Some(problem), Some(red)) = (p.phase1, self.objective, problem, reduced) {
                            p.lin = crate::composite::Linearized::new(problem, red, &p.eval.inner.tau, &gt, &ga, cost)?;
                        }
                    }
                    jg = self.constraints.inequality_jacobian(&local, p.sv.as_ref());
                }
                Err(e) if exact_f => return Err(e),
                Err(_) => {}
            }
        }
        if !exact_f {
            self.objective.gradient(self.model, data, &p.q, self.task, p.phase1, problem, &mut p.eval)?;
            // The composite subproblem from difference data Jacobians (fixed base).
            if let (false, true, PostureObjective::Torque(cost), Some(problem), Some(red)) =
                (p.phase1, p.eval.value.is_finite(), self.objective, problem, reduced)
                && problem.base_accel.is_none()
            {
                let x = DVector::from_column_slice(&p.eval.inner.accel);
                let (gt, ga) = crate::objective::difference_data_jacobians(self.model, data, &p.q, self.task, problem, &x)?;
                p.lin = crate::composite::Linearized::new(problem, red, &p.eval.inner.tau, &gt, &ga, cost)?;
            }
        }
        p.jc = self.constraints.equality_jacobian(self.model, data, &p.q, self.task, &p.c)?;
        p.jg = match jg {
            Some(jg) => jg,
            None => self.jacobian(data, &p.q, p.g.len(), |s, d, x| s.constraints.inequalities(s.model, d, x, s.task))?,
        };
        Ok(())
    }

    /// Central-difference Jacobian (`rows` × n) of a constraint function at `q`.
    fn jacobian(&self, data: &mut Data, q: &[f64], rows: usize, f: impl Fn(&Self, &mut Data, &[f64]) -> Result<DVector<f64>>) -> Result<DMatrix<f64>> {
        let n = q.len();
        let mut j = DMatrix::zeros(rows, n);
        if rows == 0 {
            return Ok(j);
        }
        let mut qq = q.to_vec();
        for k in 0..n {
            qq[k] = q[k] + FD_STEP;
            let fp = f(self, data, &qq)?;
            qq[k] = q[k] - FD_STEP;
            let fm = f(self, data, &qq)?;
            qq[k] = q[k];
            j.set_column(k, &((fp - fm) / (2.0 * FD_STEP)));
        }
        Ok(j)
    }

    /// Feasibility restoration of `q` onto the equality constraints (the grasp pose: inverse
    /// kinematics within the joint bounds `lb`, `ub`) in `work` ([`Restore::run`]), with at most
    /// `max_iterations` ([`crate::restore::MAX_ITERATIONS`] where a local solve starts,
    /// [`crate::restore::POOL_ITERATIONS`] for a pool posture).
    pub(crate) fn restore(&self, data: &mut Data, work: &mut Restore, q: &[f64], lb: &[f64], ub: &[f64], max_iterations: usize) -> Result<()> {
        work.run(self.constraints, self.model, data, self.task, q, lb, ub, self.tolerance(), max_iterations)
    }

    /// [`LocalResult::kkt_residual`] at `p` (its derivatives computed) with penalty `rho`,
    /// warm-started from `hint` (the run's last criticality LP's active set), or where that is
    /// empty from `sqp`, the run's last subproblem's ([`seed_hint`]).
    fn criticality(&self, p: &Point, rho: f64, lb: &[f64], ub: &[f64], sqp: &[usize], hint: &mut Vec<usize>) -> Result<f64> {
        seed_hint(p, sqp, hint);
        let r = CRITICALITY_RADIUS;
        Ok(self.descent(p, rho, lb, ub, r, hint)?.map_or(f64::INFINITY, |(_, decrease)| decrease.max(0.0) / r))
    }

    /// The minimizer `d` of the exact penalty's first-order model within the box of radius `r`
    /// (inside the joint bounds), and the model's decrease there (`≥ 0`); `None` if the
    /// subproblem failed.
    ///
    /// Warm-started from `hint`, the run's last criticality LP's active set (replaced by this
    /// one's), and always re-solved on the active set it ends on
    /// ([`crate::denseqp::Qp::solve_exact`]): the regularized LP's dual method starts from `−q/δ`
    /// (≈ 1e9), and its answer alone carried an absolute rounding of about 1e-6 in the
    /// decrease — at the ends of the runs of seeds 1–3, 187 of 425 decreases came out negative,
    /// where the LP's exact value is ≥ 0 (`d = 0` is feasible) — and depended on the start (a
    /// warm start measured 5–90 % less decrease). On the active set the value is exact to
    /// rounding (1e-13 at stationary points) from either start; warm, the measure costs 4–6 %
    /// less of a whole multi-start.
    fn descent(&self, p: &Point, rho: f64, lb: &[f64], ub: &[f64], r: f64, hint: &mut Vec<usize>) -> Result<Option<(DVector<f64>, f64)>> {
        let n = p.q.len();
        let merit0 = self.violation(p);
        Ok(if let Some(lin) = &p.lin {
            let (lo, hi) = trust_box(&p.q, r, lb, ub);
            let rows = crate::composite::Rows { c: &p.c, jc: &p.jc, g: &p.g, jg: &p.jg };
            crate::composite::step(lin, &rows, None, rho, &lo, &hi, hint, true)?.map(|(d, _, model_f, viol)| (d, -model_f + rho * (merit0 - viol)))
        } else {
            // A negligible curvature: the linear model's minimum over the box.
            let b = DMatrix::<f64>::identity(n, n) * crate::composite::REGULARIZATION;
            qp_step(p, &b, rho, r, lb, ub, hint, true)?.map(|(d, _, model)| {
                let dec = rho * merit0 - model(rho);
                (d, dec)
            })
        })
    }

    /// A steepest-descent step of the exact penalty where the SQP stopped short of the KKT
    /// tolerance: the first-order model's minimizer within the criticality box, backtracked
    /// (Armijo, on the model decrease, which is at least `s` times the full one at a fraction
    /// `s` of the step by convexity) until the merit falls. The model's decrease is positive
    /// exactly where the point is not stationary, so the step makes progress wherever the
    /// criticality measure says it can. Returns the accepted step's length, or `None`.
    fn descent_step(&self, data: &mut Data, run: &mut LocalRun) -> Result<Option<f64>> {
        let Some((d, decrease)) = self.descent(&run.cur, run.rho, &run.lb, &run.ub, CRITICALITY_RADIUS, &mut run.crit_hint)? else { return Ok(None) };
        if decrease.is_nan() || decrease <= 0.0 {
            return Ok(None);
        }
        let merit = run.cur.eval.value + run.rho * self.violation(&run.cur);
        let mut s = 1.0;
        for _ in 0..30 {
            let q: Vec<f64> =
                run.cur.q.iter().zip(d.iter()).zip(run.lb.iter().zip(run.ub.iter())).map(|((x, dx), (l, u))| (x + s * dx).clamp(*l, *u)).collect();
            let next = self.trial(data, &q, run.phase1, &mut run.evals)?;
            let m = next.eval.value + run.rho * self.violation(&next);
            if next.eval.value.is_finite() && merit - m >= 0.1 * s * decrease {
                let mut next = next;
                self.complete(data, &mut next)?;
                run.cur = next;
                return Ok(Some(s * d.amax()));
            }
            s *= 0.5;
        }
        Ok(None)
    }

    /// A run that ends just outside an inequality (`σ_min` a few 1e-8 below its bound: the
    /// exact penalty approaches the boundary from outside, at the rate of the last steps) moves
    /// onto it by the least-norm step `d = ∇gᵀ(∇g∇gᵀ)⁻¹(δ − g)` over the violated rows, `δ` the
    /// tolerance (Newton's step on the active set; its linearization error is `O(|d|²)`, about
    /// 1e-15 here). Kept only if it lands within the tolerances with a finite objective.
    fn polish(&self, data: &mut Data, cur: &mut Point, lb: &[f64], ub: &[f64], evals: &mut usize) -> Result<()> {
        let rows: Vec<usize> = (0..cur.g.len()).filter(|&j| cur.g[j] < -INEQUALITY_TOLERANCE).collect();
        let worst = rows.iter().map(|&j| -cur.g[j]).fold(0.0, f64::max);
        if rows.is_empty() || worst > POLISH_LIMIT || cur.jg.shape() != (cur.g.len(), cur.q.len()) || !cur.eval.value.is_finite() {
            return Ok(());
        }
        let a = cur.jg.select_rows(&rows);
        let rhs = DVector::from_iterator(rows.len(), rows.iter().map(|&j| INEQUALITY_TOLERANCE - cur.g[j]));
        let Some(ch) = (&a * a.transpose()).cholesky() else { return Ok(()) };
        let d = a.transpose() * ch.solve(&rhs);
        let q: Vec<f64> = cur.q.iter().zip(d.iter()).zip(lb.iter().zip(ub)).map(|((x, s), (l, u))| (x + s).clamp(*l, *u)).collect();
        let mut next = self.trial(data, &q, false, evals)?;
        let inside = next.g.iter().all(|&x| x >= -INEQUALITY_TOLERANCE);
        if next.eval.value.is_finite() && inside && next.c.amax() <= cur.c.amax().max(0.1 * self.tolerance()) {
            self.complete(data, &mut next)?;
            *cur = next;
        }
        Ok(())
    }

    fn violation(&self, p: &Point) -> f64 {
        p.c.iter().map(|x| x.abs()).sum::<f64>() + p.g.iter().map(|x| (-x).max(0.0)).sum::<f64>()
    }

    fn tolerance(&self) -> f64 {
        self.constraints.hand_pose.as_ref().map_or(1e-6, |h| h.tolerance)
    }

    /// One local solve from `q0`, which must lie within the joint bounds ([`joint_bounds`]);
    /// errors naming the joint otherwise ([`crate::OptimizeError::OutOfLimits`]).
    pub fn local_solve(&self, data: &mut Data, q0: &[f64], settings: &LocalSettings) -> Result<LocalResult> {
        let mut run = self.begin(data, q0, settings)?;
        self.iterate(data, &mut run, settings, settings.max_iterations)?;
        self.end(data, run, settings, true)
    }

    /// Starts a local solve at `q0` (within the bounds): restores the equality constraints, evaluates, and
    /// enters phase 1 where the limits cannot be met.
    pub(crate) fn begin(&self, data: &mut Data, q0: &[f64], settings: &LocalSettings) -> Result<LocalRun> {
        self.constraints.check()?;
        crate::multistart::check_posture(self, "q0", q0)?;
        let (lb, ub) = joint_bounds(self.model);
        // Start on the constraint manifold (e.g. the hand at the grasp pose).
        let mut restore = Restore::default();
        self.restore(data, &mut restore, q0, &lb, &ub, crate::restore::MAX_ITERATIONS)?;
        let q = restore.q().to_vec();
        let mut evals = 0;
        let is_torque = matches!(self.objective, PostureObjective::Torque(_));
        // Phase 1 when the limits cannot be met at the start.
        let mut phase1 = false;
        let mut cur = self.point(data, &q, false, &mut evals)?;
        if is_torque && !cur.eval.value.is_finite() {
            let p1 = self.point(data, &q, true, &mut evals)?;
            if p1.eval.value.is_finite() {
                phase1 = true;
                cur = p1;
            }
        }
        let rho = INITIAL_PENALTY * (1.0 + cur.eval.value.abs().min(1e6));
        let n = q.len();
        let b = DMatrix::<f64>::identity(n, n) * (1.0 + cur.eval.gradient.norm());
        Ok(LocalRun {
            cur,
            phase1,
            radius: settings.initial_radius,
            rho,
            multiplier: 0.0,
            b,
            history: Merits::default(),
            iterations: 0,
            evals,
            stopped: false,
            restarts: 0,
            lb,
            ub,
            hint: Vec::new(),
            crit_hint: Vec::new(),
        })
    }

    /// Runs SQP iterations until `run` stops (converged, stagnated, no finite objective) or has
    /// done `max_iterations` in all (so a run can be resumed with a larger budget).
    pub(crate) fn iterate(&self, data: &mut Data, run: &mut LocalRun, settings: &LocalSettings, max_iterations: usize) -> Result<()> {
        loop {
            self.iterate_until_stop(data, run, settings, max_iterations)?;
            // Phase 1 stopped where the limits can be met, but short of the margin that ends it
            // on the way (a local minimum of max |τᵢ|/τᵢ^lim between 0.95 and 1): go on with the
            // real objective from there, rather than spend the budget at the phase-1 optimum.
            if run.stopped && run.phase1 && run.cur.eval.value < 1.0 && run.iterations < max_iterations.min(settings.max_iterations) {
                let LocalRun { cur, phase1, rho, b, radius, evals, .. } = run;
                if self.leave_phase1(data, cur, phase1, rho, b, radius, settings, evals)? {
                    run.stopped = false;
                    run.history = Merits::default();
                    continue;
                }
            }
            // Stopped short of the KKT tolerance: the damped-BFGS model has gone stale (its
            // updates mix curvature from either side of kinks) — a descent step, then restart it.
            if !run.stopped || run.restarts >= MAX_RESTARTS || !run.cur.eval.value.is_finite() || run.iterations >= max_iterations.min(settings.max_iterations)
            {
                return Ok(());
            }
            let kkt = self.criticality(&run.cur, run.rho, &run.lb, &run.ub, &run.hint, &mut run.crit_hint)?;
            if kkt <= settings.kkt_tolerance * (1.0 + run.cur.eval.value.abs()) {
                return Ok(());
            }
            let n = run.cur.q.len();
            // ρ back down to what exactness needs ([`PENALTY_FLOOR`]).
            run.rho = run.rho.min((2.0 * run.multiplier).max(PENALTY_FLOOR * (1.0 + run.cur.eval.value.abs())));
            run.restarts += 1;
            run.iterations += 1;
            // A descent step of the exact penalty, then the curvature model afresh, scaled so
            // that its first step is about as long as the one that worked.
            let step = self.descent_step(data, run)?;
            run.stopped = false;
            run.history = Merits::default();
            let full = 1.0 + run.cur.eval.gradient.norm();
            (run.radius, run.b) = match step {
                Some(length) => ((2.0 * length).clamp(1e-4, settings.initial_radius), DMatrix::identity(n, n) * (kkt / length.max(1e-8)).clamp(1e-3, full)),
                // No descent along the first-order model (it misses a nonsmoothness): the
                // curvature model afresh at the gradient's scale.
                None => (0.25 * settings.initial_radius, DMatrix::identity(n, n) * full),
            };
        }
    }

    /// Ends phase 1 at `cur` when the real objective is finite there (the limits can be met):
    /// `cur` becomes that point, with the penalty, the curvature model and the radius afresh.
    /// `false`, nothing changed, otherwise.
    #[allow(clippy::too_many_arguments)]
    fn leave_phase1(
        &self,
        data: &mut Data,
        cur: &mut Point,
        phase1: &mut bool,
        rho: &mut f64,
        b: &mut DMatrix<f64>,
        radius: &mut f64,
        settings: &LocalSettings,
        evals: &mut usize,
    ) -> Result<bool> {
        let real = self.point(data, &cur.q, false, evals)?;
        if !real.eval.value.is_finite() {
            return Ok(false);
        }
        let n = cur.q.len();
        *phase1 = false;
        *cur = real;
        *rho = rho.max(INITIAL_PENALTY * (1.0 + cur.eval.value.abs()));
        *b = DMatrix::identity(n, n) * (1.0 + cur.eval.gradient.norm());
        *radius = settings.initial_radius;
        Ok(true)
    }

    fn iterate_until_stop(&self, data: &mut Data, run: &mut LocalRun, settings: &LocalSettings, max_iterations: usize) -> Result<()> {
        let max_iterations = max_iterations.min(settings.max_iterations);
        let n = run.cur.q.len();
        let LocalRun { cur, phase1, radius, rho, multiplier, b, history, iterations, evals, stopped, lb, ub, hint, .. } = run;
        if *stopped {
            return Ok(());
        }
        while *iterations < max_iterations {
            if !cur.eval.value.is_finite() {
                *stopped = true;
                break;
            }
            *iterations += 1;
            let m_now = cur.eval.value + *rho * self.violation(cur);
            // Merit after each iteration: stagnation over 8 iterations ends the solve (at a kink
            // of Σ|τ| the last digits come only slowly).
            if let Some(m_then) = history.push(m_now)
                && m_then - m_now <= settings.stagnation_tolerance * (1.0 + m_now.abs())
            {
                *stopped = true;
                break;
            }
            let Some((d, lambda, pred_model)) = qp_step(cur, b, *rho, *radius, lb, ub, hint, false)? else {
                *stopped = true;
                break;
            };
            let constraint_multipliers = cur.c.len() + cur.g.len();
            *multiplier = lambda.iter().take(constraint_multipliers).fold(0.0, |m: f64, x| m.max(x.abs()));
            *rho = rho.max(2.0 * *multiplier);
            let merit = cur.eval.value + *rho * self.violation(cur);
            let pred = merit - (cur.eval.value + pred_model(*rho));
            if pred <= settings.decrease_tolerance * (1.0 + cur.eval.value.abs()) {
                *stopped = true;
                break;
            }
            let step_to = |d: &DVector<f64>| -> Vec<f64> {
                cur.q.iter().zip(d.iter()).zip(lb.iter().zip(ub.iter())).map(|((x, s), (l, u))| (x + s).clamp(*l, *u)).collect()
            };
            let mut qn = step_to(&d);
            let mut next = self.trial(data, &qn, *phase1, evals)?;
            let ratio_of = |next: &Point, rho: f64| {
                let actual = merit - (next.eval.value + rho * self.violation(next));
                if next.eval.value.is_finite() { actual / pred } else { -1.0 }
            };
            let mut ratio = ratio_of(&next, *rho);
            // Second-order correction (Fletcher; the Maratos effect of curved constraints such as
            // σ_min = ε): re-solve with the constraints' values at the trial point,
            // `c(φ + d) − ∇c d`, and try the corrected step once.
            if ratio < 0.25 && !(cur.c.is_empty() && cur.g.is_empty()) {
                let c_soc = &next.c - &cur.jc * &d;
                let g_soc = &next.g - &cur.jg * &d;
                let (c0, g0) = (std::mem::replace(&mut cur.c, c_soc), std::mem::replace(&mut cur.g, g_soc));
                let soc = qp_step(cur, b, *rho, *radius, lb, ub, hint, false);
                cur.c = c0;
                cur.g = g0;
                if let Some((d2, _, _)) = soc? {
                    let q2 = step_to(&d2);
                    let next2 = self.trial(data, &q2, *phase1, evals)?;
                    let ratio2 = ratio_of(&next2, *rho);
                    if ratio2 > ratio {
                        (qn, next, ratio) = (q2, next2, ratio2);
                    }
                }
            }
            let dnorm = d.amax();
            // Σ|τ| has kinks where a torque changes sign: shrink gently on failure and regrow
            // fast after a good step, so one kink does not leave the radius collapsed.
            if ratio < 0.25 {
                *radius = 0.5 * dnorm.max(settings.step_tolerance);
            } else if ratio > 0.75 && dnorm > 0.9 * *radius {
                *radius = (4.0 * *radius).min(std::f64::consts::PI);
            }
            if ratio > 0.1 {
                self.complete(data, &mut next)?;
                // Damped BFGS on the Lagrangian gradient ∇f + ∇cᵀλ_c − ∇gᵀλ_g.
                let s = DVector::from_iterator(n, qn.iter().zip(&cur.q).map(|(a, b)| a - b));
                // For the composite subproblem the objective's part is `Mᵀ λ_τ` at both points with
                // the step's multipliers (not the envelope gradients, which jump across kinks).
                let (ne, ni) = (cur.c.len(), cur.g.len());
                let composite = lambda.len() == ne + ni + n && cur.lin.is_some() && next.lin.is_some();
                // (Products into one buffer each, in nalgebra's order: `crate::matvec`.)
                let mut work = vec![0.0; 2 * n];
                let (wc, wg) = work.split_at_mut(n);
                let ls = lambda.as_slice();
                let mut lag = |p: &Point| {
                    let mut f = match (&p.lin, composite) {
                        (Some(lin), true) => {
                            let mut f = DVector::zeros(n);
                            lin.lagrangian_gradient_into(&ls[ne + ni..ne + ni + n], f.as_mut_slice());
                            f
                        }
                        _ => p.eval.gradient.clone(),
                    };
                    crate::matvec::tr_mul_into(wc, &p.jc, &ls[..ne]);
                    crate::matvec::tr_mul_into(wg, &p.jg, &ls[ne..ne + ni]);
                    for ((f, c), g) in f.iter_mut().zip(wc.iter()).zip(wg.iter()) {
                        *f = (*f + c) - g;
                    }
                    f
                };
                let y = lag(&next) - lag(cur);
                bfgs_update(b, &s, &y);
                *cur = next;
                if *phase1 && cur.eval.value < 0.95 {
                    // The limits can now be met with a margin: switch to the real objective.
                    self.leave_phase1(data, cur, phase1, rho, b, radius, settings, evals)?;
                }
                if dnorm < settings.step_tolerance {
                    *stopped = true;
                    break;
                }
            }
            if *radius < settings.step_tolerance {
                *stopped = true;
                break;
            }
        }
        Ok(())
    }

    /// Ends a run: the polish onto violated inequalities, the residuals, its status (stopped by a
    /// criterion: converged; by the iteration budget: max iterations; either at an infeasible
    /// point: infeasible) and result. `certify`: compute the criticality measure (else a
    /// feasible run that did not stop on its own ends [`LocalStatus::Screened`], a start the
    /// screening did not continue).
    pub(crate) fn end(&self, data: &mut Data, run: LocalRun, settings: &LocalSettings, certify: bool) -> Result<LocalResult> {
        let LocalRun { mut cur, phase1, iterations, mut evals, stopped, rho, lb, ub, restarts, mut crit_hint, hint, .. } = run;
        let certify = certify || stopped;
        if phase1 {
            // Never reached a posture where the limits can be met: report it with the real
            // (infinite) objective and the inner problem's diagnosis.
            cur = self.point(data, &cur.q, false, &mut evals)?;
        }
        if !phase1 {
            self.polish(data, &mut cur, &lb, &ub, &mut evals)?;
        }
        let equality_residual = cur.c.amax();
        let inequality_violation = cur.g.iter().map(|x| (-x).max(0.0)).fold(0.0, f64::max);
        let feasible =
            cur.eval.value.is_finite() && cur.eval.inner.is_solved() && equality_residual <= self.tolerance() && inequality_violation <= INEQUALITY_TOLERANCE;
        let kkt_residual = if cur.eval.value.is_finite() && certify { self.criticality(&cur, rho, &lb, &ub, &hint, &mut crit_hint)? } else { f64::INFINITY };
        let status = if !feasible {
            LocalStatus::Infeasible
        } else if !certify {
            LocalStatus::Screened
        } else if kkt_residual <= settings.kkt_tolerance * (1.0 + cur.eval.value.abs()) {
            // Certified stationary, however the run ended (a stop, or the budget at a KKT point).
            LocalStatus::Converged
        } else if !stopped || restarts < MAX_RESTARTS {
            // A stop above the KKT tolerance is followed by a descent step and a restart
            // ([`OuterProblem::iterate`]) as long as the budget lasts: ending here stopped means
            // the budget (the solve's or the screening's) ran out first.
            LocalStatus::MaxIterations
        } else {
            LocalStatus::Stalled
        };
        Ok(LocalResult {
            status,
            q: cur.q,
            value: cur.eval.value,
            inner: cur.eval.inner,
            iterations,
            evaluations: evals,
            equality_residual,
            inequality_violation,
            kkt_residual,
        })
    }
}

/// A local solve between iterations ([`OuterProblem::begin`], [`OuterProblem::iterate`],
/// [`OuterProblem::end`]): the multi-start screens every start for a few iterations, then
/// resumes the best.
pub(crate) struct LocalRun {
    cur: Point,
    phase1: bool,
    radius: f64,
    rho: f64,
    /// The largest constraint multiplier of the last QP step.
    multiplier: f64,
    /// The damped-BFGS Hessian approximation.
    b: DMatrix<f64>,
    history: Merits,
    iterations: usize,
    evals: usize,
    /// A stopping criterion (not the iteration budget) ended the run.
    stopped: bool,
    /// Restarts of the curvature model so far ([`OuterProblem::iterate`]).
    restarts: usize,
    lb: Vec<f64>,
    ub: Vec<f64>,
    /// The active set of the last step's QP, the next one's warm start
    /// ([`crate::denseqp::Qp::hint`]; per run, so a run's result does not depend on the thread).
    hint: Vec<usize>,
    /// The active set of the run's last criticality LP, the next one's warm start.
    crit_hint: Vec<usize>,
}

/// The merits of the last 9 iterations (a ring: the stagnation test looks 8 back), so a run
/// holds no memory sized by `max_iterations`.
#[derive(Default)]
pub(crate) struct Merits {
    last: [f64; 9],
    count: usize,
}

impl Merits {
    /// Records `m`; returns the merit 8 iterations before it, once there is one.
    fn push(&mut self, m: f64) -> Option<f64> {
        let n = self.last.len();
        self.last[self.count % n] = m;
        self.count += 1;
        (self.count >= n).then(|| self.last[(self.count - n) % n])
    }
}

impl LocalRun {
    /// For ranking runs: `(not yet admissible, objective)`.
    pub(crate) fn rank(&self, problem: &OuterProblem<'_>) -> (bool, f64) {
        let bad = self.phase1 || !self.cur.eval.value.is_finite() || problem.violation(&self.cur) > problem.tolerance();
        (bad, self.cur.eval.value)
    }
}

/// The Sℓ₁QP step: `(d, multipliers [λ_c; λ_g], model(ρ))`, where `model(ρ)` is the QP's
/// predicted objective `∇fᵀd + ½dᵀBd + ρ(‖c + ∇c d‖₁ + ‖min(g + ∇g d, 0)‖₁)` without `f`.
/// `exact`: the QP is the criticality measure's ([`crate::denseqp::Qp::solve_exact`]).
#[allow(clippy::type_complexity, clippy::too_many_arguments)]
fn qp_step(
    p: &Point,
    b: &DMatrix<f64>,
    rho: f64,
    radius: f64,
    lb: &[f64],
    ub: &[f64],
    hint: &mut Vec<usize>,
    exact: bool,
) -> Result<Option<(DVector<f64>, DVector<f64>, Box<dyn Fn(f64) -> f64>)>> {
    let n = p.q.len();
    let (ne, ni) = (p.c.len(), p.g.len());
    if let Some(lin) = &p.lin {
        let (lo, hi) = trust_box(&p.q, radius, lb, ub);
        let rows = crate::composite::Rows { c: &p.c, jc: &p.jc, g: &p.g, jg: &p.jg };
        return Ok(crate::composite::step_exact(lin, &rows, b, rho, &lo, &hi, hint)?.map(|(d, lambda, model_f, viol)| {
            let model: Box<dyn Fn(f64) -> f64> = Box::new(move |rho| model_f + rho * viol);
            (d, lambda, model)
        }));
    }
    if ne + ni == 0 {
        // Only the box max(lb − φ, −Δ) ≤ d ≤ min(ub − φ, Δ): the exact dense active set.
        let hi: Vec<f64> = (0..n).map(|k| (ub[k] - p.q[k]).min(radius).max(0.0)).collect();
        let lo: Vec<f64> = (0..n).map(|k| -(p.q[k] - lb[k]).min(radius).max(0.0)).collect();
        if let Some(d) = crate::boxqp::solve(b, &p.eval.gradient, &lo, &hi) {
            let quad = 0.5 * d.dot(&(b * &d));
            let lin = p.eval.gradient.dot(&d);
            return Ok(Some((d, DVector::zeros(0), Box::new(move |_| lin + quad))));
        }
    }
    // x = [d (n), e⁺ (ne), e⁻ (ne), v (ni)], solved by the dense active set (crate::denseqp).
    let nx = n + 2 * ne + ni;
    let nrows = plain_rows(n, ne, ni);
    let (lo, hi) = trust_box(&p.q, radius, lb, ub);
    let solved = crate::composite::WORK.with(|w| {
        let mut w = w.borrow_mut();
        w.lay_out(crate::composite::Layout::Plain { n, ne, ni }, nx, nrows);
        let crate::composite::Work { qp, p: pm, q, a, rhs, .. } = &mut *w;
        *q = DVector::from_element(nx, rho);
        *rhs = DVector::zeros(nrows);
        let delta = crate::composite::REGULARIZATION * (1.0 + b.diagonal().amax());
        for i in 0..nx {
            pm[(i, i)] = delta;
        }
        pm.view_mut((0, 0), (n, n)).copy_from(b);
        q.rows_mut(0, n).copy_from(&p.eval.gradient);
        let mut r = 0;
        // ∇c d − e⁺ + e⁻ = −c.
        for i in 0..ne {
            for k in 0..n {
                a[(k, r)] = p.jc[(i, k)];
            }
            a[(n + i, r)] = -1.0;
            a[(n + ne + i, r)] = 1.0;
            rhs[r] = -p.c[i];
            r += 1;
        }
        // ∇g d + v ≥ −g.
        for j in 0..ni {
            for k in 0..n {
                a[(k, r)] = p.jg[(j, k)];
            }
            a[(n + 2 * ne + j, r)] = 1.0;
            rhs[r] = -p.g[j];
            r += 1;
        }
        for k in 0..n {
            a[(k, r)] = 1.0;
            rhs[r] = lo[k];
            r += 1;
            a[(k, r)] = -1.0;
            rhs[r] = -hi[k];
            r += 1;
        }
        for k in 0..2 * ne + ni {
            a[(n + k, r)] = 1.0;
            r += 1;
        }
        let solved = if exact { qp.solve_exact(pm, q, a, rhs, ne, hint) } else { qp.solve_hinted(pm, q, a, rhs, ne, hint) };
        if !solved {
            return None;
        }
        let d = DVector::from_iterator(n, qp.x.rows(0, n).iter().zip(lo.iter().zip(&hi)).map(|(x, (l, h))| x.clamp(*l, *h)));
        let mut lambda = DVector::zeros(ne + ni);
        for i in 0..ne {
            lambda[i] = -qp.lambda[i];
        }
        for j in 0..ni {
            lambda[ne + j] = qp.lambda[ne + j];
        }
        Some((d, lambda))
    });
    let Some((d, lambda)) = solved else { return Ok(None) };
    let grad = p.eval.gradient.clone();
    let (c_lin, g_lin) = (&p.c + &p.jc * &d, &p.g + &p.jg * &d);
    let quad = 0.5 * d.dot(&(b * &d));
    let lin = grad.dot(&d);
    let viol = c_lin.iter().map(|x| x.abs()).sum::<f64>() + g_lin.iter().map(|x| (-x).max(0.0)).sum::<f64>();
    Ok(Some((d, lambda, Box::new(move |rho| lin + quad + rho * viol))))
}

/// The rows of `qp_step`'s plain subproblem: `∇c d − e⁺ + e⁻ = −c` (ne), `∇g d + v ≥ −g` (ni),
/// the box (2n), `e, v ≥ 0` (2ne + ni).
fn plain_rows(n: usize, ne: usize, ni: usize) -> usize {
    ne + ni + 2 * n + 2 * ne + ni
}

/// The warm start of a run's first criticality LP at `p` (`crit` empty, else left as it is):
/// the active set `sqp` of the run's last SQP subproblem, and every bound `e, v ≥ 0` of the
/// elastic variables. At a stop the LP (`B = 0`, box of radius [`CRITICALITY_RADIUS`]) mostly
/// shares the subproblem's active rows (constraints, torques `t ≥ ±u`), and the elastic
/// variables sit at zero. The composite layouts share their first `ne + 5n + ni` rows
/// ([`crate::composite::rows_before_elastic`]); the
/// rows after them differ between the exact and the elastic subproblem (the max-ratio rows),
/// so only those of `sqp` before them are kept. A hint only orders the dual method's first adds
/// (any hint gives the same solution, [`crate::denseqp::Qp::hint`]), and a right one ends the LP in
/// one factorization. Cold, the regularized LP's dual method starts from `−q/δ` (≈ 1e9) and
/// took 45–69 iterations (≈ 620k instructions) at each of the 24 stops of sat7's hand-pose
/// release; seeded, 71 of its 72 criticality LPs end in the direct solve (issue 14).
fn seed_hint(p: &Point, sqp: &[usize], crit: &mut Vec<usize>) {
    if !crit.is_empty() {
        return;
    }
    let (n, ne, ni) = (p.q.len(), p.c.len(), p.g.len());
    if p.lin.is_some() {
        let shared = crate::composite::rows_before_elastic(n, ne, ni);
        crit.extend(sqp.iter().copied().filter(|&i| i < shared));
        crit.extend(shared..shared + 2 * ne + ni);
    } else {
        // The plain layout (`qp_step`) is the LP's own; a hint from another layout (a run that
        // left phase 1) keeps only rows that exist.
        let rows = plain_rows(n, ne, ni);
        crit.extend(sqp.iter().copied().filter(|&i| i < rows));
    }
}

/// The box `max(lb − φ, −Δ) ≤ d ≤ min(ub − φ, Δ)` as `(lo, hi)`.
fn trust_box(q: &[f64], radius: f64, lb: &[f64], ub: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let hi = (0..q.len()).map(|k| (ub[k] - q[k]).min(radius).max(0.0)).collect();
    let lo = (0..q.len()).map(|k| -(q[k] - lb[k]).min(radius).max(0.0)).collect();
    (lo, hi)
}

/// Powell-damped BFGS update of `b` (kept positive definite).
fn bfgs_update(b: &mut DMatrix<f64>, s: &DVector<f64>, y: &DVector<f64>) {
    let bs = &*b * s;
    let sbs = s.dot(&bs);
    if !(sbs.is_finite() && sbs > 1e-300) {
        return;
    }
    let sy = s.dot(y);
    let theta = if sy >= 0.2 * sbs { 1.0 } else { 0.8 * sbs / (sbs - sy) };
    let r = y * theta + &bs * (1.0 - theta);
    let sr = s.dot(&r);
    if !(sr.is_finite() && sr > 1e-300) {
        return;
    }
    let upd = &*b - (&bs * bs.transpose()) / sbs + (&r * r.transpose()) / sr;
    if upd.iter().all(|x| x.is_finite()) {
        *b = upd;
    }
}

#[cfg(test)]
mod tests {
    use spacearm_dynamics::{ModelData, Payload};
    use spacearm_model::Base;
    use spacearm_testutil::sat7_with_hand;

    use super::*;
    use crate::{Constraints, HandPose, HandTask, TorqueCost, random_start};

    /// The restoration onto the hand pose holds the joints at a bound that its step pushes
    /// further out: from the 64 random starts of seed 1 (the hand-pose release of issue 14),
    /// every one of them ends on the pose.
    #[test]
    fn restore_reaches_the_pose_from_starts_at_joint_limits() -> Result<()> {
        let (model, hand) = sat7_with_hand(Base::Floating);
        let payload = Payload::new(100.0, nalgebra::Vector3::new(0.0, 0.0, 0.25), nalgebra::Matrix3::identity() * 10.4)?;
        let task = HandTask::new(&model, hand, payload, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0])?;
        let constraints =
            Constraints { hand_pose: Some(HandPose { position: [3.5, 0.5, 1.0], orientation: None, tolerance: 1e-6 }), min_singular_value: Some(0.1) };
        let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
        let (lb, ub) = joint_bounds(&model);
        let mut data = model.data();
        let (mut reached, mut work) = (0, Restore::default());
        for i in 0..64 {
            outer.restore(&mut data, &mut work, &random_start(1, i, &lb, &ub), &lb, &ub, crate::restore::MAX_ITERATIONS)?;
            let c = outer.constraints.equalities(&model, &mut data, work.q(), &task)?;
            assert_eq!(c.amax(), work.residual(), "the workspace's residual is the constraint's");
            if c.amax() <= 0.1 * outer.tolerance() {
                reached += 1;
            }
        }
        // Clamping the LM step instead (the code before) leaves 24 of the 64 off the pose.
        assert_eq!(reached, 64, "restored onto the hand pose");
        Ok(())
    }

    /// The restoration does not depend on the unit of length: sat7 with every joint origin ten
    /// times as far (and a tenth), the pose and its tolerance scaled alike, gives the same joint
    /// angles from the same random postures. Its damping is relative to `J Jᵀ`
    /// (`restore::INITIAL_DAMPING`); the absolute 0.01 m² of before gave other postures.
    #[test]
    fn the_restoration_does_not_depend_on_the_unit_of_length() -> Result<()> {
        let xml = std::fs::read_to_string(spacearm_testutil::SAT7_URDF).expect("the shipped sat7");
        let scaled = |s: f64| -> String {
            let mut out = String::new();
            let mut rest = xml.as_str();
            let key = "<origin xyz=\"";
            while let Some(i) = rest.find(key) {
                let (head, tail) = rest.split_at(i + key.len());
                let end = tail.find('"').expect("a closed attribute");
                let v: Vec<String> = tail[..end].split_whitespace().map(|x| format!("{:e}", x.parse::<f64>().expect("a number") * s)).collect();
                out.push_str(head);
                out.push_str(&v.join(" "));
                rest = &tail[end..];
            }
            out.push_str(rest);
            out
        };
        let restored = |s: f64| -> Result<Vec<Vec<f64>>> {
            let model = spacearm_model::Model::from_urdf_str(&scaled(s), Base::Floating)?;
            let hand = model.frame_id("hand").expect("a hand");
            let payload = Payload::new(100.0, nalgebra::Vector3::new(0.0, 0.0, 0.25 * s), nalgebra::Matrix3::identity() * 10.4 * s * s)?;
            let task = HandTask::new(&model, hand, payload, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0])?;
            let pose = HandPose { position: [3.5 * s, 0.5 * s, 1.0 * s], orientation: None, tolerance: 1e-6 * s };
            let constraints = Constraints { hand_pose: Some(pose), min_singular_value: None };
            let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
            let (lb, ub) = joint_bounds(&model);
            let (mut data, mut work) = (model.data(), Restore::default());
            (0..24)
                .map(|i| {
                    outer.restore(&mut data, &mut work, &random_start(4, i, &lb, &ub), &lb, &ub, crate::restore::POOL_ITERATIONS)?;
                    Ok(work.q().to_vec())
                })
                .collect()
        };
        let one = restored(1.0)?;
        for s in [10.0, 0.1] {
            for (i, (a, b)) in one.iter().zip(restored(s)?).enumerate() {
                let d = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
                assert!(d < 1e-8, "scale {s}, posture {i}: the restored joints differ by {d:.2e} rad");
            }
        }
        Ok(())
    }

    /// The first criticality LP of a run, at its stop, seeded from the last SQP subproblem
    /// ([`seed_hint`]): the value of the cold LP, and for most stops one direct solve
    /// (`iterations = 0`) where the cold dual method takes dozens of iterations. The hand-pose
    /// release of issue 14 (equalities, the `σ_min` bound, the elastic rows) and the release
    /// without a pose.
    #[test]
    fn the_first_criticality_lp_starts_from_the_last_subproblem() -> Result<()> {
        let (model, hand) = sat7_with_hand(Base::Floating);
        let payload = Payload::new(100.0, nalgebra::Vector3::new(0.0, 0.0, 0.25), nalgebra::Matrix3::identity() * 10.4)?;
        let task = HandTask::new(&model, hand, payload, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0])?;
        let pose = HandPose { position: [3.5, 0.5, 1.0], orientation: None, tolerance: 1e-6 };
        let settings = LocalSettings::default();
        for hand_pose in [Some(pose), None] {
            let constraints = Constraints { hand_pose, min_singular_value: Some(0.1) };
            let outer = OuterProblem { model: &model, task: &task, objective: PostureObjective::Torque(TorqueCost::SumAbs), constraints: &constraints };
            let (lb, ub) = joint_bounds(&model);
            let mut data = model.data();
            let (mut stops, mut direct, mut cold_iterations, mut seeded_iterations) = (0, 0, 0, 0);
            for i in 0..12 {
                let mut run = outer.begin(&mut data, &random_start(2, i, &lb, &ub), &settings)?;
                outer.iterate_until_stop(&mut data, &mut run, &settings, settings.max_iterations)?;
                if !run.stopped || run.phase1 || !run.cur.eval.value.is_finite() {
                    continue;
                }
                stops += 1;
                let iterations = || crate::composite::WORK.with(|w| w.borrow().qp.iterations);
                let cold = outer.criticality(&run.cur, run.rho, &run.lb, &run.ub, &[], &mut Vec::new())?;
                cold_iterations += iterations();
                let mut hint = Vec::new();
                seed_hint(&run.cur, &run.hint, &mut hint);
                assert!(!hint.is_empty(), "start {i}: a seed");
                let seeded = outer.criticality(&run.cur, run.rho, &run.lb, &run.ub, &[], &mut hint)?;
                direct += usize::from(iterations() == 0);
                seeded_iterations += iterations();
                let scale = 1.0 + run.cur.eval.value.abs();
                assert!((seeded - cold).abs() <= 1e-10 * scale, "start {i}: seeded {seeded:e}, cold {cold:e}");
            }
            assert!(stops >= 8, "{stops} stops");
            assert!(cold_iterations >= 10 * stops, "the cold LPs: {cold_iterations} iterations in {stops}");
            let pose = constraints.hand_pose.is_some();
            assert!(direct * 2 >= stops, "{direct} of {stops} seeded LPs solved directly (pose {pose})");
            assert!(4 * seeded_iterations <= cold_iterations, "dual iterations: {seeded_iterations} seeded, {cold_iterations} cold (pose {pose})");
            eprintln!("pose {pose}: {stops} stops, {direct} direct; dual iterations {seeded_iterations} seeded, {cold_iterations} cold");
        }
        Ok(())
    }
}
