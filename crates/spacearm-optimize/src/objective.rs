//! What the outer problem minimizes over the joint angles `φ`, and its gradient.
//!
//! - [`PostureObjective::Torque`]: the inner optimum `c*(φ)` of docs/theory.md §5. Its gradient is exact
//!   by the envelope theorem: `∂c*/∂φₖ = gᵀ(∂ₖH φ̈* + ∂ₖτ₀) − pᵀ ∂ₖA φ̈* + p_dᵀ(∂ₖC φ̈* + ∂ₖd)`
//!   with `g = ∂c*/∂τ₀`, `p = ∂c*/∂b`, `p_d = ∂c*/∂d` from the inner solution's multipliers,
//!   and `∂ₖ` of the problem DATA (`A = S J*`, `H*`, `τ₀ = J*ᵀ W V̇_h`, `C`, `d`) — analytic for a
//!   free-flying problem without a base bound ([`crate::gradient`]), otherwise by forward
//!   differences of the dynamics; no inner re-solve per joint either way. (`c*` is piecewise
//!   smooth — `Σ|τ|` and `max|τᵢ|` are LP values — and at a kink this is one of its one-sided
//!   gradients, an element of the Clarke subdifferential.)
//! - [`PostureObjective::EffectiveMass`]: `dᵀ (W·S) d` along a unit world direction (the impact
//!   the arm feels when catching along `d`, docs/theory.md §5), central differences.
//! - [`PostureObjective::ImeLength`]: minus the free-flying IME's length along the pure force
//!   `d` (N), central differences.

use nalgebra::{DVector, Vector3, Vector6};
use spacearm_capability::free_flying::ime_at;
use spacearm_capability::{ImeVariant, Task, TorqueLimits};
use spacearm_dynamics::{Data, effective_payload, free_flying};
use spacearm_model::Model;

use crate::error::Result;
use crate::gradient::Local;
use crate::inner::{InnerStatus, QrScratch, Reduced, TorqueCost, TorqueProblem, TorqueSolution, solve_reduced, solve_reduced_cost};
use crate::null1d::ValueWork;
use crate::problem::{FreeFlyingParts, HandTask, fixed_base_problem, free_flying_problem_into, payload_inertia_at, torque_problem, torque_problem_parts};

/// Central-difference step on joint angles, rad.
pub const FD_STEP: f64 = 1e-6;

/// The outer objective (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum PostureObjective {
    /// The inner optimum with this cost.
    Torque(TorqueCost),
    /// `dᵀ(W·S)d`, kg, along a unit world direction.
    EffectiveMass([f64; 3]),
    /// `−(IME length along d)`, N (so that minimizing maximizes the force along `d`).
    ImeLength([f64; 3]),
}

/// One evaluation at `φ`.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// The objective; `+∞` where it is undefined (inner infeasible, singular posture).
    pub value: f64,
    /// `∂value/∂φ` (n), per rad; zero where the value is not finite.
    pub gradient: DVector<f64>,
    /// The inner solution (for every objective: torques are always reported).
    pub inner: TorqueSolution,
    /// Inner solves used (1 + those of any finite differences).
    pub solves: usize,
}

/// The inner problem built and solved at one posture, with what the outer problem reuses at
/// that posture: the task's solution set (the torques' linearization) and the free-flying
/// terms (`σ_min(J*)` and the exact derivatives).
pub(crate) struct Built {
    pub(crate) problem: TorqueProblem,
    pub(crate) reduced: Reduced,
    pub(crate) parts: Option<FreeFlyingParts>,
}

/// The buffers of the pool's evaluations ([`PostureObjective::pool_key`]), one per thread: a
/// free-flying pool posture's problem, its solution set and its cost are formed in them,
/// without allocating once they have their sizes (the first call), for the default `Σ|τ|` (the
/// other costs solve as [`PostureObjective::value`] does).
#[derive(Debug, Clone)]
pub(crate) struct PoolWork {
    problem: TorqueProblem,
    parts: FreeFlyingParts,
    reduced: Reduced,
    qr: QrScratch,
    value: ValueWork,
}

impl PoolWork {
    pub(crate) fn new() -> Self {
        PoolWork { problem: TorqueProblem::empty(), parts: FreeFlyingParts::empty(), reduced: Reduced::empty(), qr: QrScratch::new(), value: ValueWork::new(0) }
    }
}

impl PostureObjective {
    /// The value at `q` with a zero gradient, and the inner problem it solved (for
    /// [`PostureObjective::gradient`]): the SQP needs the gradient only at accepted points.
    /// `phase1`: minimize the least `max |τᵢ|/τᵢ^lim` without limits instead (used to reach a
    /// posture where the limits can be met).
    pub(crate) fn value(&self, model: &Model, data: &mut Data, q: &[f64], task: &HandTask, phase1: bool) -> Result<(Evaluation, Option<Built>)> {
        let n = q.len();
        let (p, parts) = match torque_problem_parts(model, data, q, task) {
            Ok(p) => p,
            Err(e) if is_posture_error(&e) => return Ok((undefined(n), None)),
            Err(e) => return Err(e),
        };
        let (p, cost) = if phase1 { (relaxed(&p), TorqueCost::MaxRatio) } else { (p, self.torque_cost()) };
        let (inner, reduced) = solve_reduced(&p, cost, true)?;
        let value = match self {
            PostureObjective::Torque(_) if !inner.is_solved() => f64::INFINITY,
            PostureObjective::Torque(_) if phase1 => inner.cost * RELAX,
            PostureObjective::Torque(_) => inner.cost,
            _ => self.scalar(model, data, q, task)?,
        };
        Ok((Evaluation { value, gradient: DVector::zeros(n), inner, solves: 1 }, Some(Built { problem: p, reduced, parts })))
    }

    /// The pool's key at `q` ([`crate::outer::OuterProblem::screening_key`]): `violated` (given
    /// the problem's `J*` when it was built) and the value [`PostureObjective::value`] gives —
    /// except that a violated posture's inner solve is skipped (value `NaN`) unless
    /// `value_if_violated`. The torque objective only (the pool's); the others take `value`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn pool_key(
        &self,
        model: &Model,
        data: &mut Data,
        work: &mut PoolWork,
        q: &[f64],
        task: &HandTask,
        value_if_violated: bool,
        violated: impl FnOnce(&mut Data, Option<&nalgebra::Matrix6xX<f64>>) -> Result<bool>,
    ) -> Result<(bool, f64)> {
        if !matches!(self, PostureObjective::Torque(_)) {
            let (eval, built) = self.value(model, data, q, task, false)?;
            let j_star = built.as_ref().and_then(|b| b.parts.as_ref()).map(|p| &p.j_star);
            return Ok((violated(data, j_star)?, eval.value));
        }
        // The problem in `work`'s buffers (a fixed base's is allocated anew), then the value
        // [`PostureObjective::value`] gives.
        let floating = model.is_floating();
        let built = if floating {
            free_flying_problem_into(model, data, q, task, &mut work.problem, &mut work.parts)
        } else {
            fixed_base_problem(model, data, q, task, &mut work.problem)
        };
        match built {
            Ok(()) => {}
            Err(e) if is_posture_error(&e) => return Ok((violated(data, None)?, f64::INFINITY)),
            Err(e) => return Err(e),
        }
        let bad = violated(data, floating.then_some(&work.parts.j_star))?;
        if bad && !value_if_violated {
            return Ok((true, f64::NAN));
        }
        let cost = self.torque_cost();
        let p = &work.problem;
        let value = match solve_reduced_cost(p, cost, &mut work.reduced, &mut work.qr, &mut work.value)? {
            Some(v) => v,
            None => {
                let (inner, _) = solve_reduced(p, cost, true)?;
                if inner.is_solved() { inner.cost } else { f64::INFINITY }
            }
        };
        Ok((bad, value))
    }

    /// Fills in `e.gradient` at `q` (zero where the value is not finite); `p` is the inner problem
    /// [`PostureObjective::value`] returned.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn gradient(
        &self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        task: &HandTask,
        phase1: bool,
        p: Option<&TorqueProblem>,
        e: &mut Evaluation,
    ) -> Result<()> {
        let n = q.len();
        let Some(p) = p else { return Ok(()) };
        if !e.value.is_finite() {
            return Ok(());
        }
        e.gradient = match self {
            PostureObjective::Torque(_) => {
                let gradient = envelope_gradient(model, data, q, task, p, &e.inner, phase1)?;
                if phase1 { gradient * RELAX } else { gradient }
            }
            _ => {
                let mut gradient = DVector::zeros(n);
                let mut qq = q.to_vec();
                for k in 0..n {
                    qq[k] = q[k] + FD_STEP;
                    let fp = self.scalar(model, data, &qq, task)?;
                    qq[k] = q[k] - FD_STEP;
                    let fm = self.scalar(model, data, &qq, task)?;
                    qq[k] = q[k];
                    gradient[k] = (fp - fm) / (2.0 * FD_STEP);
                }
                gradient
            }
        };
        Ok(())
    }

    /// Whether [`PostureObjective::exact_gradient`] applies to the inner problem `p`: the inner
    /// optimum of a free-flying problem without a base bound.
    pub(crate) fn has_exact_gradient(&self, model: &Model, p: Option<&TorqueProblem>) -> bool {
        matches!(self, PostureObjective::Torque(_)) && model.is_floating() && p.is_some_and(|p| p.base_accel.is_none())
    }

    /// Fills in `e.gradient` from the exact derivatives `local` at the same posture
    /// ([`crate::gradient`]) where [`PostureObjective::has_exact_gradient`]; zero where the value
    /// is not finite.
    pub(crate) fn exact_gradient(&self, local: &Local<'_>, task: &HandTask, phase1: bool, e: &mut Evaluation) -> Result<()> {
        if e.value.is_finite() {
            let gradient = local.torque_gradient(task, &e.inner)?;
            e.gradient = if phase1 { gradient * RELAX } else { gradient };
        }
        Ok(())
    }

    /// [`PostureObjective::exact_gradient`] from the data Jacobians at the inner solution's
    /// `φ̈*` ([`crate::gradient::Local::data_jacobians`]) when the caller has them already.
    pub(crate) fn exact_gradient_from(&self, gt: &nalgebra::DMatrix<f64>, ga: &nalgebra::DMatrix<f64>, phase1: bool, e: &mut Evaluation) {
        if e.value.is_finite() {
            let gradient = crate::gradient::torque_gradient_from(gt, ga, &e.inner);
            e.gradient = if phase1 { gradient * RELAX } else { gradient };
        }
    }

    /// The value and the gradient at `q` (exact where [`crate::gradient`] covers the problem,
    /// else by differences as in the module docs); `+∞` and a zero gradient where undefined.
    pub fn evaluate(&self, model: &Model, data: &mut Data, q: &[f64], task: &HandTask) -> Result<Evaluation> {
        let (mut e, built) = self.value(model, data, q, task, false)?;
        let p = built.as_ref().map(|b| &b.problem);
        if e.value.is_finite() && self.has_exact_gradient(model, p) {
            let local = crate::gradient::local(model, data, q, task)?;
            self.exact_gradient(&local, task, false, &mut e)?;
        } else {
            self.gradient(model, data, q, task, false, p, &mut e)?;
        }
        Ok(e)
    }

    /// The gradient at `q` by the forward-difference envelope formula of the module docs (the
    /// path the base bound and the fixed base take), for cross-checks.
    pub fn difference_gradient(&self, model: &Model, data: &mut Data, q: &[f64], task: &HandTask) -> Result<Evaluation> {
        let (mut e, built) = self.value(model, data, q, task, false)?;
        self.gradient(model, data, q, task, false, built.as_ref().map(|b| &b.problem), &mut e)?;
        Ok(e)
    }

    /// The objective's value at `q` (no gradient): the inner optimum or the closed form.
    pub fn value_at(&self, model: &Model, data: &mut Data, q: &[f64], task: &HandTask) -> Result<f64> {
        Ok(self.value(model, data, q, task, false)?.0.value)
    }

    fn torque_cost(&self) -> TorqueCost {
        match self {
            PostureObjective::Torque(c) => *c,
            _ => TorqueCost::SumAbs,
        }
    }

    /// The closed-form objectives (not the inner optimum).
    fn scalar(&self, model: &Model, data: &mut Data, q: &[f64], task: &HandTask) -> Result<f64> {
        match self {
            // Not a closed form: `evaluate` solves the inner problem instead.
            PostureObjective::Torque(_) => Ok(f64::INFINITY),
            PostureObjective::EffectiveMass(d) => {
                let w = payload_inertia_at(model, data, q, task)?;
                let ff = match free_flying(model, data, q, task.frame) {
                    Ok(ff) => ff,
                    Err(_) => return Ok(f64::INFINITY),
                };
                let ws = effective_payload(ff, &w)?;
                let d6 = Vector6::new(d[0], d[1], d[2], 0.0, 0.0, 0.0);
                Ok(d6.dot(&(ws * d6)))
            }
            PostureObjective::ImeLength(d) => {
                let t = Task::new(task.frame).torque_limits(TorqueLimits::Given(task.limits.clone()));
                match ime_at(model, data, q, &t, &task.payload, ImeVariant::Paper) {
                    Ok(e) => Ok(-e.length_along(&DVector::from_vec(vec![d[0], d[1], d[2], 0.0, 0.0, 0.0]))?),
                    // Torque limits the IME refuses at every posture (below TORQUE_LIMIT_RTOL
                    // times the largest): the caller's input, not an undefined posture.
                    Err(e @ spacearm_capability::CapabilityError::TorqueLimitTooSmall { .. }) => Err(e.into()),
                    Err(_) => Ok(f64::INFINITY),
                }
            }
        }
    }
}

/// Phase-1 relaxation: limits scaled by this, so the max-ratio LP is unconstrained in practice.
const RELAX: f64 = 1e6;

fn relaxed(p: &TorqueProblem) -> TorqueProblem {
    TorqueProblem { limits: p.limits.map(|l| l * RELAX), base_accel: None, ..p.clone() }
}

fn undefined(n: usize) -> Evaluation {
    let inner = TorqueSolution {
        status: InnerStatus::TaskUnreachable { residual: f64::NAN },
        cost: f64::INFINITY,
        accel: vec![0.0; n],
        tau: vec![0.0; n],
        d_cost_d_tau0: vec![0.0; n],
        d_cost_d_b: vec![0.0; 6],
        d_cost_d_base: [0.0; 3],
        iterations: 0,
        closed_form: false,
    };
    Evaluation { value: f64::INFINITY, gradient: DVector::zeros(n), inner, solves: 0 }
}

/// Errors that mean "this posture is singular", not "bad input".
fn is_posture_error(e: &crate::OptimizeError) -> bool {
    matches!(e, crate::OptimizeError::Dynamics(spacearm_dynamics::DynamicsError::NotPositiveDefinite { .. }) | crate::OptimizeError::Solver(_))
}

/// The data Jacobians of [`crate::gradient`]'s `data_jacobians` (`∂(H x + τ₀)/∂φ`, `∂(A x)/∂φ`
/// at a fixed `φ̈ = x`) by forward differences of the problem data (the fixed base), for the
/// composite subproblem of [`crate::composite`].
pub(crate) fn difference_data_jacobians(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    task: &HandTask,
    p0: &TorqueProblem,
    x: &DVector<f64>,
) -> Result<(nalgebra::DMatrix<f64>, nalgebra::DMatrix<f64>)> {
    let n = q.len();
    let mut gt = nalgebra::DMatrix::zeros(n, n);
    let mut ga = nalgebra::DMatrix::zeros(p0.a.nrows(), n);
    let mut qq = q.to_vec();
    for k in 0..n {
        qq[k] = q[k] + FD_STEP;
        let pp = torque_problem(model, data, &qq, task)?;
        qq[k] = q[k];
        gt.set_column(k, &(((&pp.h - &p0.h) * x + (&pp.tau0 - &p0.tau0)) / FD_STEP));
        ga.set_column(k, &(((&pp.a - &p0.a) * x) / FD_STEP));
    }
    Ok((gt, ga))
}

/// The envelope-theorem gradient (module docs).
fn envelope_gradient(model: &Model, data: &mut Data, q: &[f64], task: &HandTask, p0: &TorqueProblem, s: &TorqueSolution, phase1: bool) -> Result<DVector<f64>> {
    let n = q.len();
    let x = DVector::from_column_slice(&s.accel);
    let g = DVector::from_column_slice(&s.d_cost_d_tau0);
    let pb = DVector::from_column_slice(&s.d_cost_d_b);
    let pd = Vector3::from_column_slice(&s.d_cost_d_base);
    let mut grad = DVector::zeros(n);
    let mut qq = q.to_vec();
    for k in 0..n {
        // Forward differences of the data (one problem build per joint; the O(h) error, ~1e-6
        // relative, is far below what the SQP needs).
        qq[k] = q[k] + FD_STEP;
        let pp = torque_problem(model, data, &qq, task)?;
        qq[k] = q[k];
        let pm = p0;
        let inv = 1.0 / FD_STEP;
        let dh = (&pp.h - &pm.h) * inv;
        let dtau0 = (&pp.tau0 - &pm.tau0) * inv;
        let da = (&pp.a - &pm.a) * inv;
        let mut v = g.dot(&(&dh * &x + &dtau0)) - pb.dot(&(&da * &x));
        if let (false, Some(bp), Some(bm)) = (phase1, &pp.base_accel, &pm.base_accel) {
            let dc = (&bp.c - &bm.c) * inv;
            let dd = (bp.d - bm.d) * inv;
            v += pd.dot(&(dc * &x + dd));
        }
        grad[k] = v;
    }
    Ok(grad)
}

#[cfg(test)]
mod tests {
    use spacearm_dynamics::{ModelData, Payload};
    use spacearm_model::Base;
    use spacearm_testutil::sat7_with_hand;

    use super::*;
    use crate::{Constraints, joint_bounds, random_start, solve};

    #[global_allocator]
    static GLOBAL: spacearm_testutil::CountingAllocator = spacearm_testutil::CountingAllocator;

    /// A pool evaluation allocates nothing once its workspace has been used (the `σ_min` test on
    /// the same `J*` included): 2,048 of them per default release.
    #[test]
    fn pool_key_allocates_nothing_after_the_first_call() -> Result<()> {
        let (model, hand) = sat7_with_hand(Base::Floating);
        let payload = Payload::new(100.0, nalgebra::Vector3::new(0.0, 0.0, 0.25), nalgebra::Matrix3::identity() * (100.0 * 0.25 / 6.0))?;
        let task = HandTask::new(&model, hand, payload, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0])?;
        let constraints = Constraints { min_singular_value: Some(0.1), ..Constraints::default() };
        let objective = PostureObjective::Torque(TorqueCost::SumAbs);
        let (lb, ub) = joint_bounds(&model);
        let qs: Vec<Vec<f64>> = (0..100).map(|i| random_start(4, i, &lb, &ub)).collect();
        let mut data = model.data();
        let mut work = PoolWork::new();
        let mut keys = Vec::with_capacity(qs.len());
        let key = |q: &[f64], data: &mut Data, work: &mut PoolWork| {
            objective.pool_key(&model, data, work, q, &task, true, |data, j| constraints.violated_with(&model, data, q, &task, j))
        };
        key(&qs[0], &mut data, &mut work)?;
        let mut result = Ok(());
        let allocations = spacearm_testutil::count(|| {
            for q in &qs {
                match key(q, &mut data, &mut work) {
                    Ok(k) => keys.push(k),
                    Err(e) => result = Err(e),
                }
            }
        });
        result?;
        assert_eq!(allocations, 0, "allocations in 100 pool evaluations");
        assert!(keys.iter().any(|k| k.0) && keys.iter().any(|k| !k.0 && k.1.is_finite()), "both kinds of posture: {keys:?}");
        Ok(())
    }

    /// The pool's key, formed in [`PoolWork`]'s buffers by the cost-only route, is the cost of
    /// the full inner solve to the bit at every posture (feasible or not), for the default
    /// `Σ|τ|` and for the other costs (which take the full route), with one workspace reused
    /// across postures and payloads of different masses.
    #[test]
    fn pool_key_is_the_inner_cost_to_the_bit() -> Result<()> {
        let (model, hand) = sat7_with_hand(Base::Floating);
        let (lb, ub) = joint_bounds(&model);
        let mut data = model.data();
        let mut work = PoolWork::new();
        let (mut finite, mut infinite) = (0, 0);
        for (mass, cost) in [(100.0, TorqueCost::SumAbs), (3000.0, TorqueCost::SumAbs), (100.0, TorqueCost::MaxRatio), (100.0, TorqueCost::WeightedSquares)] {
            let payload = Payload::new(mass, nalgebra::Vector3::new(0.0, 0.0, 0.25), nalgebra::Matrix3::identity() * (mass * 0.25 / 6.0))?;
            let task = HandTask::new(&model, hand, payload, [0.1, 0.0, 0.0, 0.0, 0.02, 0.0])?;
            let objective = PostureObjective::Torque(cost);
            for i in 0..200 {
                let q = random_start(9, i, &lb, &ub);
                let (violated, key) = objective.pool_key(&model, &mut data, &mut work, &q, &task, true, |_, _| Ok(false))?;
                assert!(!violated);
                let s = solve(&torque_problem(&model, &mut model.data(), &q, &task)?, cost)?;
                let want = if s.is_solved() { s.cost } else { f64::INFINITY };
                assert_eq!(key.to_bits(), want.to_bits(), "posture {i}, {mass} kg, {cost:?}: pool key {key} against the inner cost {want}");
                if want.is_finite() { finite += 1 } else { infinite += 1 }
            }
        }
        // Both branches were exercised (the 3000 kg payload is beyond the limits at many postures).
        assert!(finite > 100 && infinite > 10, "{finite} finite and {infinite} infinite keys");
        Ok(())
    }
}
