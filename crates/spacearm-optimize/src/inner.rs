//! The inner problem of docs/theory.md §5: at one posture, the joint accelerations `φ̈` that achieve the
//! task with the least torque cost (convex; clarabel).
//!
//! ```text
//! minimize    cost(τ)                       Σ|τᵢ|  |  max |τᵢ|/τᵢ^lim  |  ‖L⁻¹τ‖²
//! subject to  A φ̈ = b                       task  (free-flying: A = S J*, b = V̇_h, Eq. 30)
//!             τ = H φ̈ + τ₀                  (free-flying: H = H*, τ₀ = J*ᵀ W V̇_h, Eq. 32)
//!             |τᵢ| ≤ τᵢ^lim
//!             ‖C φ̈ + d‖ ≤ β                 optional (base angular acceleration)
//! ```
//!
//! The equality is eliminated first: `φ̈ = x_p + Z y` over the null space of `A` (an SVD, so a
//! planar robot's zero rows are fine); a task outside `range(A)` is
//! [`InnerStatus::TaskUnreachable`]. A one-dimensional null space without a base bound (7 joints,
//! a 6-D task) is solved exactly by `null1d` (weighted median / minimax of lines /
//! clamped parabola, tested against clarabel); otherwise the quadratic cost with no limit active
//! is solved in closed form (the KKT system), and everything else by clarabel
//! ([`solve_clarabel`] forces this path).
//!
//! The solution carries the sensitivities of the optimal cost to the data (`∂c*/∂τ₀`, `∂c*/∂b`,
//! `∂c*/∂d`, from clarabel's duals or the KKT multipliers): by the envelope theorem they give
//! the outer problem's gradient from derivatives of `A, H, τ₀, C, d` alone, without re-solving.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector, Matrix3xX, Matrix6, Vector3};
use serde::Serialize;
use spacearm_dynamics::linalg::{apply_q, householder_qr};

use crate::error::{OptimizeError, Result, check_finite};
use crate::null1d::sign;

/// Singular values of `A` at or below this fraction of the largest count as zero.
pub const TASK_RANK_RTOL: f64 = 1e-10;
/// A task residual `‖b − A A⁺ b‖` above this fraction of `‖b‖` (plus 1e-12) is unreachable.
pub const TASK_RESIDUAL_RTOL: f64 = 1e-8;

/// The torque cost of the inner problem (docs/theory.md §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
pub enum TorqueCost {
    /// `Σ|τᵢ|` (N·m): the Fig. 13 metric. An LP.
    SumAbs,
    /// `max |τᵢ|/τᵢ^lim` (dimensionless, 1 = at a limit). An LP.
    MaxRatio,
    /// `‖L⁻¹τ‖² = Σ (τᵢ/τᵢ^lim)²` (dimensionless). A QP.
    WeightedSquares,
}

/// The optional base angular-acceleration bound `‖C φ̈ + d‖ ≤ β` (rad/s²).
#[derive(Debug, Clone, PartialEq)]
pub struct BaseAccelBound {
    /// `C` (3 × n): the base's angular acceleration (world axes) per unit of `φ̈`.
    pub c: Matrix3xX<f64>,
    /// `d`: the base's angular acceleration at `φ̈ = 0` (the payload's reaction), world, rad/s².
    pub d: Vector3<f64>,
    /// `β`, rad/s²; finite and > 0.
    pub bound: f64,
}

/// One inner problem (see the module docs). `n` joints, `m ≤ 6` task rows.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueProblem {
    /// `A` (m × n): the task rows, `S J*` (free-flying, Eq. 30) or `J` (fixed base).
    pub a: DMatrix<f64>,
    /// `b` (m): the commanded hand acceleration on the task axes, m/s² and rad/s².
    pub b: DVector<f64>,
    /// `H` (n × n, symmetric positive definite): `H*` (free-flying) or `M` (fixed base).
    pub h: DMatrix<f64>,
    /// `τ₀` (n), N·m: the torque at `φ̈ = 0`, `J*ᵀ W V̇_h` (free-flying, Eq. 32) or
    /// `G + Jᵀ W (V̇_h − a_grav)` (fixed base).
    pub tau0: DVector<f64>,
    /// `τ^lim` (n), N·m; each finite and > 0.
    pub limits: DVector<f64>,
    /// The optional base angular-acceleration bound (free-flying only).
    pub base_accel: Option<BaseAccelBound>,
}

/// Outcome of [`solve`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum InnerStatus {
    /// Optimal.
    Solved,
    /// The task is achievable, but not within the limits: even the least `max |τᵢ|/τᵢ^lim`
    /// (`required_ratio` > 1) exceeds them, at joint `joint` (0-based). `joint` is `None` when
    /// the torque limits can be met and the base-acceleration bound is what fails.
    Infeasible {
        /// The bottleneck joint, 0-based; `None` when the base bound is what fails.
        joint: Option<usize>,
        /// The least `max |τᵢ|/τᵢ^lim` the task needs without limits; NaN if not computed.
        required_ratio: f64,
    },
    /// No `φ̈` gives `A φ̈ = b` (a singular posture for this task).
    TaskUnreachable {
        /// `‖b − A A⁺ b‖`, m/s² and rad/s²; NaN when the outer problem could not even build
        /// the inner problem at the posture (e.g. `K + W` not positive definite).
        residual: f64,
    },
    /// clarabel stopped without a solution (iteration limit, numerical trouble).
    SolverFailed {
        /// clarabel's status, e.g. `"MaxIterations"`.
        status: String,
    },
}

/// The solution of one inner problem.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TorqueSolution {
    /// Solved, or why not.
    pub status: InnerStatus,
    /// Optimal cost (units of the cost); `+∞` unless solved.
    pub cost: f64,
    /// `φ̈` (n), rad/s²; zeros unless solved.
    pub accel: Vec<f64>,
    /// `τ = H φ̈ + τ₀` (n), N·m.
    pub tau: Vec<f64>,
    /// `∂c*/∂τ₀` (n).
    pub d_cost_d_tau0: Vec<f64>,
    /// `∂c*/∂b` (m).
    pub d_cost_d_b: Vec<f64>,
    /// `∂c*/∂d` (3), zero without a base bound.
    pub d_cost_d_base: [f64; 3],
    /// clarabel iterations (0 without clarabel).
    pub iterations: u32,
    /// Whether the solution is in closed form, without clarabel: the quadratic cost with no
    /// active limit, a unique `φ̈`, or a one-dimensional null space (`null1d`).
    pub closed_form: bool,
}

impl TorqueSolution {
    pub(crate) fn failed(n: usize, m: usize, status: InnerStatus) -> Self {
        TorqueSolution {
            status,
            cost: f64::INFINITY,
            accel: vec![0.0; n],
            tau: vec![0.0; n],
            d_cost_d_tau0: vec![0.0; n],
            d_cost_d_b: vec![0.0; m],
            d_cost_d_base: [0.0; 3],
            iterations: 0,
            closed_form: false,
        }
    }

    /// Whether `status` is [`InnerStatus::Solved`].
    pub fn is_solved(&self) -> bool {
        self.status == InnerStatus::Solved
    }
}

impl TorqueProblem {
    /// No problem yet: buffers that take their sizes when first written
    /// ([`crate::problem::free_flying_problem_into`]).
    pub(crate) fn empty() -> Self {
        TorqueProblem {
            a: DMatrix::zeros(0, 0),
            b: DVector::zeros(0),
            h: DMatrix::zeros(0, 0),
            tau0: DVector::zeros(0),
            limits: DVector::zeros(0),
            base_accel: None,
        }
    }

    fn check(&self) -> Result<(usize, usize)> {
        let (m, n) = self.a.shape();
        let shape = |argument, found: String, expected: String| Err(OptimizeError::Shape { argument, found, expected });
        if n == 0 || m == 0 || m > 6 {
            return shape("a", format!("{m}×{n}"), "m×n with 1 ≤ m ≤ 6 task rows and n ≥ 1 joints".into());
        }
        if self.b.len() != m {
            return shape("b", format!("of length {}", self.b.len()), format!("of length {m} (rows of a)"));
        }
        if self.h.shape() != (n, n) {
            return shape("h", format!("{}×{}", self.h.nrows(), self.h.ncols()), format!("{n}×{n} (columns of a)"));
        }
        for (argument, v) in [("tau0", &self.tau0), ("limits", &self.limits)] {
            if v.len() != n {
                return shape(argument, format!("of length {}", v.len()), format!("of length {n} (columns of a)"));
            }
        }
        check_finite("a", self.a.as_slice())?;
        check_finite("b", self.b.as_slice())?;
        check_finite("h", self.h.as_slice())?;
        check_finite("tau0", self.tau0.as_slice())?;
        if let Some((joint, &value)) = self.limits.iter().enumerate().find(|(_, l)| !(l.is_finite() && **l > 0.0)) {
            return Err(OptimizeError::TorqueLimit { joint, value });
        }
        if let Some(bb) = &self.base_accel {
            if bb.c.ncols() != n {
                return shape("base_accel.c", format!("3×{}", bb.c.ncols()), format!("3×{n}"));
            }
            check_finite("base_accel.c", bb.c.as_slice())?;
            check_finite("base_accel.d", bb.d.as_slice())?;
            if !(bb.bound.is_finite() && bb.bound > 0.0) {
                return Err(OptimizeError::BadParameter { argument: "base_accel.bound", value: bb.bound });
            }
        }
        Ok((m, n))
    }
}

/// The task's solution set `{φ̈ : A φ̈ = b} = {x_p + Z y}` (SVD: `x_p = A⁺ b`, `Z` an orthonormal
/// basis of `null(A)`), `A⁺`, and the residual `‖b − A x_p‖` (non-zero: `b ∉ range(A)`).
#[derive(Debug, Clone)]
pub(crate) struct Reduced {
    pub(crate) xp: DVector<f64>,
    pub(crate) z: DMatrix<f64>,
    pub(crate) a_pinv: DMatrix<f64>,
    pub(crate) residual: f64,
}

impl Reduced {
    pub(crate) fn new(a: &DMatrix<f64>, b: &DVector<f64>) -> Result<Self> {
        let mut r = Reduced::empty();
        r.set(a, b, &mut QrScratch::new())?;
        Ok(r)
    }

    /// The SVD route of [`Reduced::new`] (any shape and rank).
    fn by_svd(a: &DMatrix<f64>, b: &DVector<f64>) -> Result<Self> {
        let (m, n) = a.shape();
        // Pad to at least n rows so that the SVD returns all n right singular vectors.
        let mut padded = DMatrix::zeros(m.max(n), n);
        padded.view_mut((0, 0), (m, n)).copy_from(a);
        let svd = padded.svd(true, true);
        let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else { return Err(OptimizeError::Solver("SVD of A".into())) };
        let sv = &svd.singular_values;
        let smax = sv.max();
        let mut a_pinv = DMatrix::zeros(n, m);
        let mut null = Vec::new();
        for i in 0..n {
            if smax > 0.0 && sv[i] > TASK_RANK_RTOL * smax {
                a_pinv += v_t.row(i).transpose() * u.column(i).rows(0, m).transpose() / sv[i];
            } else {
                null.push(i);
            }
        }
        let z = DMatrix::from_fn(n, null.len(), |r, c| v_t[(null[c], r)]);
        let xp = &a_pinv * b;
        let residual = (b - a * &xp).norm();
        Ok(Reduced { xp, z, a_pinv, residual })
    }

    /// No task yet: the buffers of [`Reduced::set`].
    pub(crate) fn empty() -> Self {
        Reduced { xp: DVector::zeros(0), z: DMatrix::zeros(0, 0), a_pinv: DMatrix::zeros(0, 0), residual: 0.0 }
    }

    /// [`Reduced::new`] into `self`, reusing its buffers and `scratch` on the QR route (no
    /// allocation once their shapes match `a`'s).
    pub(crate) fn set(&mut self, a: &DMatrix<f64>, b: &DVector<f64>, scratch: &mut QrScratch) -> Result<()> {
        let (m, n) = a.shape();
        if !(n == m + 1 && self.by_qr(a, b, scratch)) {
            *self = Reduced::by_svd(a, b)?;
        }
        Ok(())
    }

    /// The common case of one task row fewer than joints, without the SVD: the Householder QR
    /// `Aᵀ = Q [R; 0]` (`Q` n × n), `A⁺ = Q₁ R⁻ᵀ` (`Q₁` its first `m` columns) and `z = Q eₙ`,
    /// the unit vector orthogonal to `range(Aᵀ)`. Only when `A` is certainly of full row rank
    /// (`σ_min ≥ 1/‖R⁻¹‖_F` above `1e-8 ‖R‖_F`, far above the SVD's [`TASK_RANK_RTOL`], so both
    /// paths agree on the rank); `false` otherwise (the SVD decides; `self` is then stale).
    fn by_qr(&mut self, a: &DMatrix<f64>, b: &DVector<f64>, scratch: &mut QrScratch) -> bool {
        let (m, n) = a.shape();
        if m > 6 {
            return false;
        }
        let qr = &mut scratch.qr;
        if qr.shape() == (n, m) {
            a.transpose_to(qr);
        } else {
            *qr = a.transpose();
        }
        let mut tau = [0.0; 6];
        let r = householder_qr(qr.as_mut_slice(), n, m, &mut tau);
        // R⁻¹ (upper triangular) by back substitution, column by column.
        let mut r_inv = Matrix6::<f64>::zeros();
        for c in 0..m {
            for row in (0..=c).rev() {
                let mut v = if row == c { 1.0 } else { 0.0 };
                for k in row + 1..=c {
                    v -= r[(row, k)] * r_inv[(k, c)];
                }
                r_inv[(row, c)] = v / r[(row, row)];
            }
        }
        let (rn, rin) = (r.norm(), r_inv.norm());
        if !(rn.is_finite() && rin.is_finite() && rn > 0.0 && 1.0 / rin > 1e-8 * rn) {
            return false;
        }
        // A⁺ = Q [R⁻ᵀ; 0] and z = Q eₙ: the reflectors applied to the columns of [R⁻ᵀ 0; 0 1].
        let qx = &mut scratch.qx;
        if qx.shape() != (n, m + 1) {
            *qx = DMatrix::zeros(n, m + 1);
        }
        qx.fill(0.0);
        for c in 0..m {
            for row in c..m {
                qx[(row, c)] = r_inv[(c, row)];
            }
        }
        qx[(n - 1, m)] = 1.0;
        apply_q(qr.as_slice(), &tau, n, m, qx.as_mut_slice());
        crate::matvec::copy_into(&mut self.a_pinv, &qx.columns(0, m));
        crate::matvec::copy_into(&mut self.z, &qx.columns(m, 1));
        // x_p = A⁺ b and ‖b − A x_p‖ (products as nalgebra's, `crate::matvec`; m ≤ 6).
        if self.xp.len() != n {
            self.xp = DVector::zeros(n);
        }
        crate::matvec::mul_into(self.xp.as_mut_slice(), &self.a_pinv, b.as_slice());
        let mut r = [0.0; 6];
        crate::matvec::mul_into(&mut r[..m], a, self.xp.as_slice());
        for (r, b) in r.iter_mut().zip(b.iter()) {
            *r = b - *r;
        }
        self.residual = nalgebra::DVectorView::from_slice(&r[..m], m).norm();
        true
    }
}

/// The QR route's buffers of [`Reduced::set`]: `Aᵀ` and its QR in place, and the columns
/// `Q [R⁻ᵀ 0; 0 1]`.
#[derive(Debug, Clone)]
pub(crate) struct QrScratch {
    qr: DMatrix<f64>,
    qx: DMatrix<f64>,
}

impl QrScratch {
    pub(crate) fn new() -> Self {
        QrScratch { qr: DMatrix::zeros(0, 0), qx: DMatrix::zeros(0, 0) }
    }
}

/// Solves one inner problem with `cost` (see the module docs).
pub fn solve(p: &TorqueProblem, cost: TorqueCost) -> Result<TorqueSolution> {
    solve_by(p, cost, true)
}

/// [`solve`] without the exact one-dimensional solver: clarabel (or the closed forms) only. For
/// cross-checks of `null1d`.
pub fn solve_clarabel(p: &TorqueProblem, cost: TorqueCost) -> Result<TorqueSolution> {
    solve_by(p, cost, false)
}

fn solve_by(p: &TorqueProblem, cost: TorqueCost, exact: bool) -> Result<TorqueSolution> {
    Ok(solve_reduced(p, cost, exact)?.0)
}

/// [`solve`] with the task's solution set it solved over, for the outer problem's
/// linearization at the same posture ([`crate::composite::Linearized::new`]).
pub(crate) fn solve_reduced(p: &TorqueProblem, cost: TorqueCost, exact: bool) -> Result<(TorqueSolution, Reduced)> {
    let (m, n) = p.check()?;
    let red = Reduced::new(&p.a, &p.b)?;
    let s = solve_over(p, &red, cost, exact, m, n)?;
    Ok((s, red))
}

/// [`solve_reduced`]'s cost alone, in buffers, where the exact one-dimensional solver gives it
/// ([`crate::null1d::sum_abs_value`]: `Σ|τ|`, a one-dimensional `null(A)`, no base bound; the
/// same value to the bit, `+∞` where [`solve_reduced`] reports a failure); `None` elsewhere (the
/// caller solves). The same checks and errors as [`solve_reduced`].
pub(crate) fn solve_reduced_cost(
    p: &TorqueProblem,
    cost: TorqueCost,
    red: &mut Reduced,
    qr: &mut QrScratch,
    work: &mut crate::null1d::ValueWork,
) -> Result<Option<f64>> {
    p.check()?;
    if cost != TorqueCost::SumAbs || p.base_accel.is_some() {
        return Ok(None);
    }
    red.set(&p.a, &p.b, qr)?;
    // As `solve_over`: an unreachable task fails, a unique φ̈ is left to it.
    if red.residual > TASK_RESIDUAL_RTOL * p.b.norm() + 1e-12 {
        return Ok(Some(f64::INFINITY));
    }
    if red.z.ncols() != 1 {
        return Ok(None);
    }
    Ok(Some(crate::null1d::sum_abs_value(p, red, work)))
}

fn solve_over(p: &TorqueProblem, red: &Reduced, cost: TorqueCost, exact: bool, m: usize, n: usize) -> Result<TorqueSolution> {
    if red.residual > TASK_RESIDUAL_RTOL * p.b.norm() + 1e-12 {
        return Ok(TorqueSolution::failed(n, m, InnerStatus::TaskUnreachable { residual: red.residual }));
    }
    if red.z.ncols() == 0 {
        // A unique φ̈ (as many independent task rows as joints): nothing to optimize.
        let linv = DVector::from_iterator(n, p.limits.iter().map(|l| 1.0 / l));
        return Ok(unique(p, red, cost, true, &linv));
    }
    if exact && red.z.ncols() == 1 && p.base_accel.is_none() {
        return Ok(crate::null1d::solve(p, red, cost));
    }
    if cost == TorqueCost::WeightedSquares
        && p.base_accel.is_none()
        && let Some(s) = closed_form(p, red)
    {
        return Ok(s);
    }
    let s = conic(p, red, cost, true)?;
    if matches!(s.status, InnerStatus::Infeasible { .. }) {
        return diagnose(p, red, m, n);
    }
    Ok(s)
}

/// The solution at `φ̈`, with `g = ∂c*/∂τ₀` and `p_d = ∂c*/∂d`: `∂c*/∂b = A⁺ᵀ(Hᵀ g + Cᵀ p_d)`
/// (the solution set moves with `b` through `x_p = A⁺ b`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn finish(
    p: &TorqueProblem,
    red: &Reduced,
    accel: DVector<f64>,
    cost: f64,
    g: DVector<f64>,
    pd: Vector3<f64>,
    iterations: u32,
    closed_form: bool,
) -> TorqueSolution {
    let tau = &p.h * &accel + &p.tau0;
    finish_at(p, red, accel, tau, cost, g, pd, iterations, closed_form)
}

/// [`finish`] with the torques `τ = H φ̈ + τ₀` at `φ̈ = accel` already formed.
#[allow(clippy::too_many_arguments)]
pub(crate) fn finish_at(
    p: &TorqueProblem,
    red: &Reduced,
    accel: DVector<f64>,
    tau: DVector<f64>,
    cost: f64,
    g: DVector<f64>,
    pd: Vector3<f64>,
    iterations: u32,
    closed_form: bool,
) -> TorqueSolution {
    // `w = Hᵀ g (+ Cᵀ p_d)`, `∂c*/∂b = A⁺ᵀ w` (into their buffers, as nalgebra's products).
    let mut w = DVector::zeros(p.h.ncols());
    crate::matvec::tr_mul_into(w.as_mut_slice(), &p.h, g.as_slice());
    if let Some(bb) = &p.base_accel {
        w += bb.c.transpose() * pd;
    }
    let mut pb = vec![0.0; red.a_pinv.ncols()];
    crate::matvec::tr_mul_into(&mut pb, &red.a_pinv, w.as_slice());
    // (The vectors' storage moves into the solution, no copies.)
    TorqueSolution {
        status: InnerStatus::Solved,
        cost,
        accel: accel.data.into(),
        tau: tau.data.into(),
        d_cost_d_tau0: g.data.into(),
        d_cost_d_b: pb,
        d_cost_d_base: [pd.x, pd.y, pd.z],
        iterations,
        closed_form,
    }
}

/// `min ‖L⁻¹(τ_p + H Z y)‖²` by least squares in `y`; `None` if a limit is reached (the
/// constrained problem then needs clarabel).
fn closed_form(p: &TorqueProblem, red: &Reduced) -> Option<TorqueSolution> {
    let n = p.h.nrows();
    let linv = DVector::from_iterator(n, p.limits.iter().map(|l| 1.0 / l));
    let tau_p = &p.h * &red.xp + &p.tau0;
    let mut accel = red.xp.clone();
    if red.z.ncols() > 0 {
        let m = DMatrix::from_fn(n, red.z.ncols(), |i, j| linv[i] * (p.h.row(i) * red.z.column(j))[0]);
        let rhs = -tau_p.component_mul(&linv);
        let y = m.svd(true, true).solve(&rhs, 1e-14).ok()?;
        accel += &red.z * y;
    }
    let tau = &p.h * &accel + &p.tau0;
    if !tau.iter().all(|t| t.is_finite()) || tau.iter().zip(p.limits.iter()).any(|(t, l)| t.abs() >= *l) {
        return None;
    }
    let scaled = tau.component_mul(&linv);
    let g = scaled.component_mul(&linv) * 2.0;
    Some(finish(p, red, accel, scaled.norm_squared(), g, Vector3::zeros(), 0, true))
}

/// Builds `[x cols] → CSC` from a dense matrix, dropping exact zeros; `upper` keeps `i ≤ j` only.
pub(crate) fn csc(a: &DMatrix<f64>, upper: bool) -> CscMatrix<f64> {
    let (m, n) = a.shape();
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for j in 0..n {
        for i in 0..m {
            let v = a[(i, j)];
            if v != 0.0 && (!upper || i <= j) {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

/// The conic program for `cost` over the solution set `φ̈ = x_p + Z y`, with (`with_limits`) or
/// without the torque limits. Variables `x = [y (k); t (n, SumAbs) | s (1, MaxRatio)]`; with
/// `τ = τ_p + G y`, `τ_p = H x_p + τ₀`, `G = H Z`.
fn conic(p: &TorqueProblem, red: &Reduced, cost: TorqueCost, with_limits: bool) -> Result<TorqueSolution> {
    let n = p.h.nrows();
    let k = red.z.ncols();
    let m = p.b.len();
    let aux = match cost {
        TorqueCost::SumAbs => n,
        TorqueCost::MaxRatio => 1,
        TorqueCost::WeightedSquares => 0,
    };
    let nx = k + aux;
    let linv = DVector::from_iterator(n, p.limits.iter().map(|l| 1.0 / l));
    let gm = &p.h * &red.z;
    let tau_p = &p.h * &red.xp + &p.tau0;
    if nx == 0 {
        // A unique φ̈ (square, full-rank task) and the quadratic cost: nothing to optimize.
        return Ok(unique(p, red, cost, with_limits, &linv));
    }
    // Rows: [nonneg: cost rows (2n), limit rows (2n, or s ≤ 1)] [SOC 4].
    let cost_rows = if aux > 0 { 2 * n } else { 0 };
    let limit_rows = match (with_limits, cost) {
        (false, _) => 0,
        (true, TorqueCost::MaxRatio) => 1,
        (true, _) => 2 * n,
    };
    let soc = p.base_accel.is_some();
    let rows = cost_rows + limit_rows + if soc { 4 } else { 0 };
    let mut a = DMatrix::zeros(rows, nx);
    let mut b = DVector::zeros(rows);
    let mut row = 0;
    if aux > 0 {
        for i in 0..n {
            let scale = if cost == TorqueCost::MaxRatio { linv[i] } else { 1.0 };
            let t_col = if cost == TorqueCost::SumAbs { k + i } else { k };
            for sign in [1.0, -1.0] {
                // ±τᵢ (/τᵢ^lim) ≤ tᵢ (or s)
                for j in 0..k {
                    a[(row, j)] = sign * gm[(i, j)] * scale;
                }
                a[(row, t_col)] = -1.0;
                b[row] = -sign * tau_p[i] * scale;
                row += 1;
            }
        }
    }
    let limit_start = row;
    if with_limits {
        if cost == TorqueCost::MaxRatio {
            a[(row, k)] = 1.0; // s ≤ 1
            b[row] = 1.0;
            row += 1;
        } else {
            for i in 0..n {
                for sign in [1.0, -1.0] {
                    for j in 0..k {
                        a[(row, j)] = sign * gm[(i, j)];
                    }
                    b[row] = p.limits[i] - sign * tau_p[i];
                    row += 1;
                }
            }
        }
    }
    let soc_start = row;
    if let Some(bb) = &p.base_accel {
        // s = [β; C φ̈ + d] ∈ SOC(4), C φ̈ + d = (C x_p + d) + C Z y: row 0 has b = β; rows
        // 1..4 are −C Z with b = C x_p + d.
        let cz = &bb.c * &red.z;
        let c0 = &bb.c * &red.xp + bb.d;
        b[row] = bb.bound;
        for r in 0..3 {
            for j in 0..k {
                a[(row + 1 + r, j)] = -cz[(r, j)];
            }
            b[row + 1 + r] = c0[r];
        }
    }
    let mut q = vec![0.0; nx];
    let mut pm = DMatrix::zeros(nx, nx);
    match cost {
        TorqueCost::SumAbs => q[k..].iter_mut().for_each(|x| *x = 1.0),
        TorqueCost::MaxRatio => q[k] = 1.0,
        TorqueCost::WeightedSquares => {
            // ‖L⁻¹(τ_p + G y)‖² = yᵀ(GᵀL⁻²G)y + 2 τ_pᵀL⁻²G y + const
            let lg = DMatrix::from_fn(n, k, |i, j| gm[(i, j)] * linv[i]);
            pm.view_mut((0, 0), (k, k)).copy_from(&(lg.transpose() * &lg * 2.0));
            let qv = lg.transpose() * tau_p.component_mul(&linv) * 2.0;
            q[..k].copy_from_slice(qv.as_slice());
        }
    }
    let mut cones = Vec::new();
    if cost_rows + limit_rows > 0 {
        cones.push(SupportedConeT::NonnegativeConeT(cost_rows + limit_rows));
    }
    if soc {
        cones.push(SupportedConeT::SecondOrderConeT(4));
    }
    let settings =
        DefaultSettingsBuilder::default().verbose(false).max_iter(100).equilibrate_enable(false).build().map_err(|e| OptimizeError::Solver(e.to_string()))?;
    let mut solver =
        DefaultSolver::new(&csc(&pm, true), &q, &csc(&a, false), b.as_slice(), &cones, settings).map_err(|e| OptimizeError::Solver(format!("{e:?}")))?;
    solver.solve();
    let sol = &solver.solution;
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {}
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            return Ok(TorqueSolution::failed(n, m, InnerStatus::Infeasible { joint: None, required_ratio: f64::NAN }));
        }
        other => return Ok(TorqueSolution::failed(n, m, InnerStatus::SolverFailed { status: format!("{other:?}") })),
    }
    let accel = &red.xp + &red.z * DVector::from_column_slice(&sol.x[..k]);
    let tau = &p.h * &accel + &p.tau0;
    let z = &sol.z;
    // ∂c*/∂τ₀ = ∂c*/∂τ_p: rows whose b holds ∓τ_p contribute ±z (∂c*/∂b_row = −z_row).
    let mut g = DVector::zeros(n);
    if aux > 0 {
        for i in 0..n {
            let scale = if cost == TorqueCost::MaxRatio { linv[i] } else { 1.0 };
            g[i] += (z[2 * i] - z[2 * i + 1]) * scale;
        }
    }
    if with_limits && cost != TorqueCost::MaxRatio {
        for i in 0..n {
            g[i] += z[limit_start + 2 * i] - z[limit_start + 2 * i + 1];
        }
    }
    let value = match cost {
        TorqueCost::SumAbs => tau.iter().map(|t| t.abs()).sum(),
        TorqueCost::MaxRatio => tau.iter().zip(linv.iter()).map(|(t, l)| (t * l).abs()).fold(0.0, f64::max),
        TorqueCost::WeightedSquares => {
            g += tau.component_mul(&linv).component_mul(&linv) * 2.0;
            tau.component_mul(&linv).norm_squared()
        }
    };
    let pd = if soc { -Vector3::new(z[soc_start + 1], z[soc_start + 2], z[soc_start + 3]) } else { Vector3::zeros() };
    Ok(finish(p, red, accel, value, g, pd, sol.iterations, false))
}

/// A unique `φ̈ = x_p` (no null space): the cost and its (sub)gradient in closed form.
fn unique(p: &TorqueProblem, red: &Reduced, cost: TorqueCost, with_limits: bool, linv: &DVector<f64>) -> TorqueSolution {
    let n = p.h.nrows();
    let tau = &p.h * &red.xp + &p.tau0;
    let scaled = tau.component_mul(linv);
    let ratio = scaled.amax();
    if with_limits && ratio > 1.0 {
        return TorqueSolution::failed(n, p.b.len(), InnerStatus::Infeasible { joint: Some(scaled.iamax()), required_ratio: ratio });
    }
    if with_limits && p.base_accel.as_ref().is_some_and(|bb| (&bb.c * &red.xp + bb.d).norm() > bb.bound) {
        return TorqueSolution::failed(n, p.b.len(), InnerStatus::Infeasible { joint: None, required_ratio: ratio });
    }
    let (value, g) = match cost {
        TorqueCost::SumAbs => (tau.iter().map(|t| t.abs()).sum(), tau.map(sign)),
        TorqueCost::MaxRatio => {
            let i = scaled.iamax();
            let mut g = DVector::zeros(n);
            g[i] = sign(tau[i]) * linv[i];
            (ratio, g)
        }
        TorqueCost::WeightedSquares => (scaled.norm_squared(), scaled.component_mul(linv) * 2.0),
    };
    finish(p, red, red.xp.clone(), value, g, Vector3::zeros(), 0, true)
}

/// Why a problem is infeasible: the least `max |τᵢ|/τᵢ^lim` without limits (> 1: the limits
/// cannot be met; its bottleneck joint), else the base-acceleration bound.
fn diagnose(p: &TorqueProblem, red: &Reduced, m: usize, n: usize) -> Result<TorqueSolution> {
    let free = TorqueProblem { base_accel: None, ..p.clone() };
    let s = conic(&free, red, TorqueCost::MaxRatio, false)?;
    let status = if s.is_solved() && s.cost > 1.0 {
        let joint = (0..n).max_by(|&i, &j| (s.tau[i] / p.limits[i]).abs().total_cmp(&(s.tau[j] / p.limits[j]).abs()));
        InnerStatus::Infeasible { joint, required_ratio: s.cost }
    } else {
        InnerStatus::Infeasible { joint: None, required_ratio: if s.is_solved() { s.cost } else { f64::NAN } }
    };
    Ok(TorqueSolution::failed(n, m, status))
}
