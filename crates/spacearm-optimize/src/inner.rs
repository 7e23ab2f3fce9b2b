//! The inner problem of SPEC §5: at one posture, the joint accelerations `φ̈` that achieve the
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
//! Equalities are first reduced to the row space of `A` (an SVD, so a planar robot's zero rows
//! are fine); a task outside it is [`InnerStatus::TaskUnreachable`]. The quadratic cost with no
//! limit active is solved in closed form (the KKT system); everything else by clarabel.
//!
//! The solution carries the sensitivities of the optimal cost to the data (`∂c*/∂τ₀`, `∂c*/∂b`,
//! `∂c*/∂d`, from clarabel's duals or the KKT multipliers): by the envelope theorem they give
//! the outer problem's gradient from derivatives of `A, H, τ₀, C, d` alone, without re-solving.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector, Matrix3xX, Vector3};
use serde::Serialize;

use crate::error::{OptimizeError, Result, check_finite};

/// Singular values of `A` at or below this fraction of the largest count as zero.
pub const TASK_RANK_RTOL: f64 = 1e-10;
/// A task residual `‖b − A A⁺ b‖` above this fraction of `‖b‖` (plus 1e-12) is unreachable.
pub const TASK_RESIDUAL_RTOL: f64 = 1e-8;

/// The torque cost of the inner problem (SPEC §5).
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
    pub c: Matrix3xX<f64>,
    pub d: Vector3<f64>,
    pub bound: f64,
}

/// One inner problem (see the module docs). `n` joints, `m ≤ 6` task rows.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueProblem {
    /// `A` (m × n).
    pub a: DMatrix<f64>,
    /// `b` (m).
    pub b: DVector<f64>,
    /// `H` (n × n, symmetric positive definite).
    pub h: DMatrix<f64>,
    /// `τ₀` (n), N·m.
    pub tau0: DVector<f64>,
    /// `τ^lim` (n), N·m; each finite and > 0.
    pub limits: DVector<f64>,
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
    Infeasible { joint: Option<usize>, required_ratio: f64 },
    /// No `φ̈` gives `A φ̈ = b` (a singular posture for this task): `residual = ‖b − A A⁺ b‖`.
    TaskUnreachable { residual: f64 },
    /// clarabel stopped without a solution (iteration limit, numerical trouble).
    SolverFailed { status: String },
}

/// The solution of one inner problem.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TorqueSolution {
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
    /// clarabel iterations (0 for the closed form).
    pub iterations: u32,
    /// Whether the closed form (quadratic cost, no active limit) was used.
    pub closed_form: bool,
}

impl TorqueSolution {
    fn failed(n: usize, m: usize, status: InnerStatus) -> Self {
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

    pub fn is_solved(&self) -> bool {
        self.status == InnerStatus::Solved
    }
}

impl TorqueProblem {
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

/// The row space of `A`: `U_r` (m × r) with `U_rᵀ A` of full row rank, and the residual of `b`.
fn row_space(a: &DMatrix<f64>, b: &DVector<f64>) -> Result<(DMatrix<f64>, f64)> {
    let svd = a.clone().svd(true, false);
    let u = svd.u.ok_or(OptimizeError::Solver("SVD of A".into()))?;
    let smax = svd.singular_values.max();
    let keep: Vec<usize> = (0..svd.singular_values.len()).filter(|&i| svd.singular_values[i] > TASK_RANK_RTOL * smax && smax > 0.0).collect();
    let ur = DMatrix::from_fn(a.nrows(), keep.len(), |i, j| u[(i, keep[j])]);
    let residual = (b - &ur * (ur.transpose() * b)).norm();
    Ok((ur, residual))
}

/// Solves one inner problem with `cost` (see the module docs).
pub fn solve(p: &TorqueProblem, cost: TorqueCost) -> Result<TorqueSolution> {
    let (m, n) = p.check()?;
    let (ur, residual) = row_space(&p.a, &p.b)?;
    if residual > TASK_RESIDUAL_RTOL * p.b.norm() + 1e-12 || ur.ncols() == 0 && p.b.norm() > 0.0 {
        return Ok(TorqueSolution::failed(n, m, InnerStatus::TaskUnreachable { residual }));
    }
    let ar = ur.transpose() * &p.a;
    let br = ur.transpose() * &p.b;
    if cost == TorqueCost::WeightedSquares
        && p.base_accel.is_none()
        && let Some(s) = closed_form(p, &ar, &br, &ur)?
    {
        return Ok(s);
    }
    let s = conic(p, &ar, &br, &ur, cost, true)?;
    if matches!(s.status, InnerStatus::Infeasible { .. }) {
        return diagnose(p, &ar, &br, &ur, m, n);
    }
    Ok(s)
}

/// `min ‖L⁻¹(Hφ̈ + τ₀)‖²` s.t. `A_r φ̈ = b_r` by its KKT system; `None` if a limit is violated
/// (the constrained problem then needs clarabel).
fn closed_form(p: &TorqueProblem, ar: &DMatrix<f64>, br: &DVector<f64>, ur: &DMatrix<f64>) -> Result<Option<TorqueSolution>> {
    let n = p.h.nrows();
    let r = ar.nrows();
    let linv2 = DVector::from_iterator(n, p.limits.iter().map(|l| 1.0 / (l * l)));
    let hl = DMatrix::from_fn(n, n, |i, j| p.h[(j, i)] * linv2[j]); // Hᵀ L⁻²
    let pm = &hl * &p.h * 2.0;
    let qv = &hl * &p.tau0 * 2.0;
    let mut kkt = DMatrix::zeros(n + r, n + r);
    kkt.view_mut((0, 0), (n, n)).copy_from(&pm);
    kkt.view_mut((0, n), (n, r)).copy_from(&ar.transpose());
    kkt.view_mut((n, 0), (r, n)).copy_from(ar);
    let mut rhs = DVector::zeros(n + r);
    rhs.rows_mut(0, n).copy_from(&(-qv));
    rhs.rows_mut(n, r).copy_from(br);
    let Some(sol) = kkt.lu().solve(&rhs) else { return Ok(None) };
    if !sol.iter().all(|x| x.is_finite()) {
        return Ok(None);
    }
    let accel = sol.rows(0, n).into_owned();
    let nu = sol.rows(n, r).into_owned();
    let tau = &p.h * &accel + &p.tau0;
    if tau.iter().zip(p.limits.iter()).any(|(t, l)| t.abs() >= *l) {
        return Ok(None);
    }
    let cost = tau.component_mul(&linv2).dot(&tau);
    let g = tau.component_mul(&linv2) * 2.0;
    Ok(Some(TorqueSolution {
        status: InnerStatus::Solved,
        cost,
        accel: accel.iter().copied().collect(),
        tau: tau.iter().copied().collect(),
        d_cost_d_tau0: g.iter().copied().collect(),
        d_cost_d_b: (ur * -nu).iter().copied().collect(),
        d_cost_d_base: [0.0; 3],
        iterations: 0,
        closed_form: true,
    }))
}

/// Builds `[x cols] → CSC` from a dense matrix, dropping exact zeros; `upper` keeps `i ≤ j` only.
fn csc(a: &DMatrix<f64>, upper: bool) -> CscMatrix<f64> {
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

/// The conic program for `cost`, with (`with_limits`) or without the torque limits.
/// Variables `x = [φ̈ (n); t (n, SumAbs) | s (1, MaxRatio)]`.
fn conic(p: &TorqueProblem, ar: &DMatrix<f64>, br: &DVector<f64>, ur: &DMatrix<f64>, cost: TorqueCost, with_limits: bool) -> Result<TorqueSolution> {
    let n = p.h.nrows();
    let r = ar.nrows();
    let aux = match cost {
        TorqueCost::SumAbs => n,
        TorqueCost::MaxRatio => 1,
        TorqueCost::WeightedSquares => 0,
    };
    let nx = n + aux;
    let linv = DVector::from_iterator(n, p.limits.iter().map(|l| 1.0 / l));
    // Rows: [zero: A_r φ̈ = b_r] [nonneg: cost rows (2n), limit rows (2n, or s ≤ 1)] [SOC 4].
    let cost_rows = if aux > 0 { 2 * n } else { 0 };
    let limit_rows = if !with_limits {
        0
    } else if cost == TorqueCost::MaxRatio {
        1
    } else {
        2 * n
    };
    let soc = p.base_accel.is_some();
    let rows = r + cost_rows + limit_rows + if soc { 4 } else { 0 };
    let mut a = DMatrix::zeros(rows, nx);
    let mut b = DVector::zeros(rows);
    a.view_mut((0, 0), (r, n)).copy_from(ar);
    b.rows_mut(0, r).copy_from(br);
    let mut row = r;
    for i in 0..n {
        for sign in [1.0, -1.0] {
            match cost {
                // ±(Hφ̈ + τ₀)ᵢ ≤ tᵢ
                TorqueCost::SumAbs => {
                    for j in 0..n {
                        a[(row, j)] = sign * p.h[(i, j)];
                    }
                    a[(row, n + i)] = -1.0;
                    b[row] = -sign * p.tau0[i];
                    row += 1;
                }
                // ±(Hφ̈ + τ₀)ᵢ/τᵢ^lim ≤ s
                TorqueCost::MaxRatio => {
                    for j in 0..n {
                        a[(row, j)] = sign * p.h[(i, j)] * linv[i];
                    }
                    a[(row, n)] = -1.0;
                    b[row] = -sign * p.tau0[i] * linv[i];
                    row += 1;
                }
                TorqueCost::WeightedSquares => {}
            }
        }
    }
    let limit_start = row;
    if with_limits {
        if cost == TorqueCost::MaxRatio {
            a[(row, n)] = 1.0; // s ≤ 1
            b[row] = 1.0;
            row += 1;
        } else {
            for i in 0..n {
                for sign in [1.0, -1.0] {
                    for j in 0..n {
                        a[(row, j)] = sign * p.h[(i, j)];
                    }
                    b[row] = p.limits[i] - sign * p.tau0[i];
                    row += 1;
                }
            }
        }
    }
    let soc_start = row;
    if let Some(bb) = &p.base_accel {
        // s = [β; C φ̈ + d] ∈ SOC(4): row 0 is all zeros with b = β; rows 1..4 are −C, b = d.
        b[row] = bb.bound;
        for k in 0..3 {
            for j in 0..n {
                a[(row + 1 + k, j)] = -bb.c[(k, j)];
            }
            b[row + 1 + k] = bb.d[k];
        }
    }
    let mut q = vec![0.0; nx];
    let mut pm = DMatrix::zeros(nx, nx);
    match cost {
        TorqueCost::SumAbs => q[n..].iter_mut().for_each(|x| *x = 1.0),
        TorqueCost::MaxRatio => q[n] = 1.0,
        TorqueCost::WeightedSquares => {
            let hl = DMatrix::from_fn(n, n, |i, j| p.h[(j, i)] * linv[j] * linv[j]);
            pm.view_mut((0, 0), (n, n)).copy_from(&(&hl * &p.h * 2.0));
            let qv = &hl * &p.tau0 * 2.0;
            q[..n].copy_from_slice(qv.as_slice());
        }
    }
    let mut cones = vec![SupportedConeT::ZeroConeT(r)];
    if cost_rows + limit_rows > 0 {
        cones.push(SupportedConeT::NonnegativeConeT(cost_rows + limit_rows));
    }
    if soc {
        cones.push(SupportedConeT::SecondOrderConeT(4));
    }
    let settings = DefaultSettingsBuilder::default().verbose(false).max_iter(100).build().map_err(|e| OptimizeError::Solver(e.to_string()))?;
    let mut solver =
        DefaultSolver::new(&csc(&pm, true), &q, &csc(&a, false), b.as_slice(), &cones, settings).map_err(|e| OptimizeError::Solver(format!("{e:?}")))?;
    solver.solve();
    let sol = &solver.solution;
    let m = ur.nrows();
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {}
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            return Ok(TorqueSolution::failed(n, m, InnerStatus::Infeasible { joint: None, required_ratio: f64::NAN }));
        }
        other => return Ok(TorqueSolution::failed(n, m, InnerStatus::SolverFailed { status: format!("{other:?}") })),
    }
    let accel = DVector::from_column_slice(&sol.x[..n]);
    let tau = &p.h * &accel + &p.tau0;
    let z = &sol.z;
    // ∂c*/∂τ₀: rows whose b contains ∓τ₀ contribute ±z (∂c*/∂b = −z).
    let mut g = DVector::zeros(n);
    let mut k = r;
    for i in 0..n {
        match cost {
            TorqueCost::SumAbs => g[i] += z[k] - z[k + 1],
            TorqueCost::MaxRatio => g[i] += (z[k] - z[k + 1]) * linv[i],
            TorqueCost::WeightedSquares => {}
        }
        if cost != TorqueCost::WeightedSquares {
            k += 2;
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
    let zeq = DVector::from_column_slice(&z[..r]);
    let d_base = if soc { [-z[soc_start + 1], -z[soc_start + 2], -z[soc_start + 3]] } else { [0.0; 3] };
    Ok(TorqueSolution {
        status: InnerStatus::Solved,
        cost: value,
        accel: accel.iter().copied().collect(),
        tau: tau.iter().copied().collect(),
        d_cost_d_tau0: g.iter().copied().collect(),
        d_cost_d_b: (ur * -zeq).iter().copied().collect(),
        d_cost_d_base: d_base,
        iterations: sol.iterations,
        closed_form: false,
    })
}

/// Why a problem is infeasible: the least `max |τᵢ|/τᵢ^lim` without limits (> 1: the limits
/// cannot be met; its bottleneck joint), else the base-acceleration bound.
fn diagnose(p: &TorqueProblem, ar: &DMatrix<f64>, br: &DVector<f64>, ur: &DMatrix<f64>, m: usize, n: usize) -> Result<TorqueSolution> {
    let free = TorqueProblem { base_accel: None, ..p.clone() };
    let s = conic(&free, ar, br, ur, TorqueCost::MaxRatio, false)?;
    let status = if s.is_solved() && s.cost > 1.0 {
        let joint = (0..n).max_by(|&i, &j| (s.tau[i] / p.limits[i]).abs().total_cmp(&(s.tau[j] / p.limits[j]).abs()));
        InnerStatus::Infeasible { joint, required_ratio: s.cost }
    } else {
        InnerStatus::Infeasible { joint: None, required_ratio: if s.is_solved() { s.cost } else { f64::NAN } }
    };
    Ok(TorqueSolution::failed(n, m, status))
}
