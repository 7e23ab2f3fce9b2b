//! The Sℓ₁QP subproblem of the outer problem when it minimizes `Σ|τᵢ|` or `max |τᵢ|/τᵢ^lim`
//! (docs/theory.md §5): the objective is kept as the composite `‖τ(φ, φ̈)‖₁` (or `‖L⁻¹τ‖_∞`) of
//! smooth torques, not as the value `c*(φ)` of the inner LP. (`max |τᵢ|/τᵢ^lim` replaces `Σ tᵢ`
//! below by `s` with `tᵢ ≤ τᵢ^lim s`.)
//!
//! `c*(φ) = min { ‖H*(φ) φ̈ + τ₀(φ)‖₁ : A(φ) φ̈ = b, |τ| ≤ τ^lim }` is piecewise smooth: at the outer
//! optimum several torques are typically zero, so `c*` has a V-shaped kink there, which a smooth
//! quadratic model cannot represent (a trust region then collapses before the kink is reached —
//! the "converged" starts that all end at different costs). Linearizing the torques instead
//! (Fletcher's Sℓ₁QP for composite nonsmooth functions, *Practical Methods of Optimization*
//! §14.6; Yuan 1985) represents every kink exactly in the subproblem:
//!
//! ```text
//! min  Σ tᵢ + ½ dᵀB d + ρ(Σ eᵢ⁺ + eᵢ⁻ + Σ vⱼ)      over d = δφ, y, t, e, v
//! s.t. −t ≤ τ + M d + H Z y ≤ t ≤ τ^lim,
//!      c + ∇c d = e⁺ − e⁻,   g + ∇g d + v ≥ 0,   e, v ≥ 0,   box ∩ trust region on d
//! ```
//!
//! where `δφ̈ = −A⁺ G_A δφ + Z y` keeps the linearized task `A δφ̈ + G_A δφ = 0`, `M = G_τ − H A⁺ G_A`,
//! and `G_τ`, `G_A` are the exact data Jacobians at the inner optimum `φ̈*` ([`crate::gradient`]).
//! At `d = 0` the inner minimum over `y` is `c*(φ)` itself, so the predicted decrease is that of
//! the exact merit. `B` approximates the curvature in `δφ` alone (damped BFGS).
//!
//! With `B = 0` and a small box radius `Δ` the same program gives the first-order criticality
//! measure `ψ_Δ(φ) = (merit − min model)/Δ` (zero exactly at a stationary point of the exact
//! penalty, kinks included; for a smooth objective it is the ℓ₁ norm of the projected gradient).

use nalgebra::{DMatrix, DVector};

use crate::error::Result;
use crate::inner::{Reduced, TorqueCost};

/// The torques' linearization at one posture.
#[derive(Debug, Clone)]
pub(crate) struct Linearized {
    /// `τ` at the inner optimum, N·m.
    tau: DVector<f64>,
    /// `M = G_τ − H A⁺ G_A` (n × n).
    m: DMatrix<f64>,
    /// `H Z` (n × k).
    hz: DMatrix<f64>,
    limits: DVector<f64>,
    /// `Σ|τᵢ|` or `max |τᵢ|/τᵢ^lim`.
    cost: TorqueCost,
}

impl Linearized {
    /// `Mᵀ λ_τ` into `out`: the objective part of the Lagrangian's gradient for the torques'
    /// multipliers.
    pub(crate) fn lagrangian_gradient_into(&self, lambda_tau: &[f64], out: &mut [f64]) {
        crate::matvec::tr_mul_into(out, &self.m, lambda_tau);
    }

    /// From the inner problem's `A`, `b`, `H`, limits, its solution's `τ`, and the data Jacobians.
    /// `cost`: [`TorqueCost::SumAbs`] or [`TorqueCost::MaxRatio`] (the LP costs; `None` for
    /// the smooth [`TorqueCost::WeightedSquares`]).
    /// `red`: the task's solution set of `p` (the inner solve's, [`crate::inner::solve_reduced`]).
    pub(crate) fn new(
        p: &crate::inner::TorqueProblem,
        red: &Reduced,
        tau: &[f64],
        gt: &DMatrix<f64>,
        ga: &DMatrix<f64>,
        cost: TorqueCost,
    ) -> Result<Option<Self>> {
        if cost == TorqueCost::WeightedSquares {
            return Ok(None);
        }
        let m = gt - &p.h * (&red.a_pinv * ga);
        Ok(Some(Linearized { tau: DVector::from_column_slice(tau), m, hz: &p.h * &red.z, limits: p.limits.clone(), cost }))
    }

    /// The cost of torques `t`.
    fn value(&self, t: &[f64]) -> f64 {
        match self.cost {
            TorqueCost::MaxRatio => t.iter().zip(self.limits.iter()).map(|(t, l)| t.abs() / l).fold(0.0, f64::max),
            _ => t.iter().map(|t| t.abs()).sum(),
        }
    }
}

/// The constraint data of one outer point (as in [`crate::outer`]).
pub(crate) struct Rows<'a> {
    pub(crate) c: &'a DVector<f64>,
    pub(crate) jc: &'a DMatrix<f64>,
    pub(crate) g: &'a DVector<f64>,
    pub(crate) jg: &'a DMatrix<f64>,
}

/// A subproblem's solution: `(d, [λ_c; λ_g; λ_τ], model_f, viol)` (see [`step`]).
pub(crate) type Step = (DVector<f64>, DVector<f64>, f64, f64);

/// One solve of the subproblem (module docs): `(d, [λ_c; λ_g; λ_τ], model)` with `model` the
/// subproblem's optimal value minus `Σ|τ|` at `d = 0` (the predicted change of the objective
/// part of the merit), and the ℓ₁ violation of the linearized constraints separately:
/// `model_f + ρ viol` is the predicted merit change plus the current violation term.
/// `None` if the solver fails. `b = None`: the LP of the criticality measure.
///
/// `hint`: the warm start of the active-set solver ([`crate::denseqp::Qp::hint`]), replaced by
/// this solve's active set (empty if it failed); empty for a cold start.
///
/// `elastic: false` imposes the linearized constraints `c + ∇c d = 0`, `g + ∇g d ≥ 0` exactly
/// (no `e`, `v`): the subproblem [`step_exact`] tries first.
#[allow(clippy::too_many_arguments)]
pub(crate) fn step(
    lin: &Linearized,
    rows: &Rows<'_>,
    b: Option<&DMatrix<f64>>,
    rho: f64,
    lo: &[f64],
    hi: &[f64],
    hint: &mut Vec<usize>,
    elastic: bool,
) -> Result<Option<Step>> {
    let n = lin.tau.len();
    let k = lin.hz.ncols();
    let (ne, ni) = (rows.c.len(), rows.g.len());
    // The elastic variables e⁺, e⁻, v (none when the constraints are imposed exactly).
    let (ne_e, ni_e) = if elastic { (ne, ni) } else { (0, 0) };
    // x = [d (n), y (k), t (n), e⁺ (ne), e⁻ (ne), v (ni), s (MaxRatio only)], `t ≥ |u|` for the
    // linearized torques `u = τ + M d + H Z y` (eliminated), `t ≤ τ^lim` bounds `|u|`.
    let (oy, ot, oe) = (n, n + k, 2 * n + k);
    let ov = oe + 2 * ne_e;
    let ratio = lin.cost == TorqueCost::MaxRatio;
    let os = ov + ni_e;
    let nx = os + usize::from(ratio);
    let nrows = rows_before_elastic(n, ne, ni) + 2 * ne_e + ni_e + if ratio { n } else { 0 };
    WORK.with(|w| {
        let mut w = w.borrow_mut();
        w.lay_out(Layout::Composite { n, k, ne, ni, elastic, ratio, curvature: b.is_some() }, nx, nrows);
        let Work { qp, p: pm, q, a, rhs, .. } = &mut *w;
        if q.len() != nx {
            *q = DVector::zeros(nx);
        } else {
            q.as_mut_slice().fill(0.0);
        }
        if rhs.len() != nrows {
            *rhs = DVector::zeros(nrows);
        } else {
            rhs.as_mut_slice().fill(0.0);
        }
        // A tiny curvature on every variable but `d` (and on `d` too for the LP of the
        // criticality measure) makes the QP strictly convex; it moves no solution that is unique
        // (`t`, `e`, `v` sit on their lower bounds `|u|`, `|c + ∇c d|`, `max(0, −g − ∇g d)`).
        let bmax = b.map_or(0.0, |b| b.diagonal().amax());
        let delta = REGULARIZATION * (1.0 + bmax);
        for i in 0..nx {
            pm[(i, i)] = delta;
        }
        if let Some(b) = b {
            pm.view_mut((0, 0), (n, n)).copy_from(b);
        }
        if ratio {
            q[os] = 1.0;
        } else {
            for v in q.rows_mut(ot, n).iter_mut() {
                *v = 1.0;
            }
        }
        for v in q.rows_mut(oe, os - oe).iter_mut() {
            *v = rho;
        }
        let mut r = 0;
        // ∇c d − e⁺ + e⁻ = −c (∇c d = −c without elastic variables).
        for i in 0..ne {
            for j in 0..n {
                a[(j, r)] = rows.jc[(i, j)];
            }
            if elastic {
                a[(oe + i, r)] = -1.0;
                a[(oe + ne + i, r)] = 1.0;
            }
            rhs[r] = -rows.c[i];
            r += 1;
        }
        let rows_tau = r;
        // t − u ≥ 0, t + u ≥ 0, −t ≥ −τ^lim (never below |τ|: d = 0 stays feasible on a limit).
        for i in 0..n {
            for sign in [-1.0, 1.0] {
                for j in 0..n {
                    a[(j, r)] = sign * lin.m[(i, j)];
                }
                for j in 0..k {
                    a[(oy + j, r)] = sign * lin.hz[(i, j)];
                }
                a[(ot + i, r)] = 1.0;
                rhs[r] = -sign * lin.tau[i];
                r += 1;
            }
            a[(ot + i, r)] = -1.0;
            rhs[r] = -lin.limits[i].max(lin.tau[i].abs());
            r += 1;
        }
        // ∇g d + v ≥ −g (∇g d ≥ −g without elastic variables).
        let rows_g = r;
        for i in 0..ni {
            for j in 0..n {
                a[(j, r)] = rows.jg[(i, j)];
            }
            if elastic {
                a[(ov + i, r)] = 1.0;
            }
            rhs[r] = -rows.g[i];
            r += 1;
        }
        // lo ≤ d ≤ hi.
        for j in 0..n {
            a[(j, r)] = 1.0;
            rhs[r] = lo[j];
            r += 1;
            a[(j, r)] = -1.0;
            rhs[r] = -hi[j];
            r += 1;
        }
        // e, v ≥ 0.
        for j in oe..os {
            a[(j, r)] = 1.0;
            r += 1;
        }
        // τᵢ^lim s − tᵢ ≥ 0.
        if ratio {
            for i in 0..n {
                a[(ot + i, r)] = -1.0;
                a[(os, r)] = lin.limits[i];
                r += 1;
            }
        }
        debug_assert_eq!(r, nrows);
        // The criticality measure's LP (`b = None`) exact to rounding from any start.
        // `t`, `e`, `v` (P diagonal there): eliminated in the direct QP where an active row
        // holds one of them alone (`t − u ≥ 0`, `e ≥ 0`, `∇g d + v ≥ −g`).
        qp.set_slacks(ot..os);
        let solved = if b.is_none() { qp.solve_exact(pm, q, a, rhs, ne, hint) } else { qp.solve_hinted(pm, q, a, rhs, ne, hint) };
        qp.set_slacks(0..0);
        if !solved {
            return Ok(None);
        }
        let x = &qp.x;
        // Within the box exactly (rounding, and the model's slope there, pushing into a joint
        // limit, would count as decrease).
        let d = DVector::from_iterator(n, x.rows(0, n).iter().zip(lo.iter().zip(hi)).map(|(x, (l, h))| x.clamp(*l, *h)));
        // [λ_c; λ_g; λ_τ] in the sign convention `B d + ∇f-part + ∇cᵀλ_c − ∇gᵀλ_g = 0`: λ_τ the
        // multipliers of the linearized torques (|λ_τ,i| ≤ 1, the subgradient of ‖·‖₁ the step
        // picks), for the Lagrangian gradient `Mᵀ λ_τ` of the BFGS update.
        let lam = &qp.lambda;
        let mut lambda = DVector::zeros(ne + ni + n);
        for i in 0..ne {
            lambda[i] = -lam[i];
        }
        for i in 0..ni {
            lambda[ne + i] = lam[rows_g + i];
        }
        for i in 0..n {
            lambda[ne + ni + i] = lam[rows_tau + 3 * i] - lam[rows_tau + 3 * i + 1];
        }
        let y = DVector::from_column_slice(&x.as_slice()[oy..oy + k]);
        finish(lin, rows, b, d, y, lambda)
    })
}

/// The SQP step ([`step`] with the curvature `b`) with the linearized constraints imposed exactly
/// where that answers the elastic subproblem: when the exact subproblem (`c + ∇c d = 0`,
/// `g + ∇g d ≥ 0`) is feasible within the box and its constraint multipliers are below `ρ` in
/// magnitude, its solution with `e = v = 0` satisfies the elastic subproblem's optimality
/// conditions (the ℓ₁ penalty is exact; Fletcher, *Practical Methods of Optimization* §12.3),
/// and the elastic one, strictly convex, has no other solution. Otherwise the elastic
/// subproblem itself (two solves then). The exact one has `2 ne + ni` variables and rows fewer.
#[allow(clippy::too_many_arguments)]
pub(crate) fn step_exact(lin: &Linearized, rows: &Rows<'_>, b: &DMatrix<f64>, rho: f64, lo: &[f64], hi: &[f64], hint: &mut Vec<usize>) -> Result<Option<Step>> {
    let (ne, ni) = (rows.c.len(), rows.g.len());
    if ne + ni > 0 {
        let mut exact_hint = hint.clone();
        if let Some(st) = step(lin, rows, Some(b), rho, lo, hi, &mut exact_hint, false)?
            && st.1.rows(0, ne + ni).amax() < rho
        {
            *hint = exact_hint;
            return Ok(Some(st));
        }
    }
    step(lin, rows, Some(b), rho, lo, hi, hint, true)
}

/// The rows of [`step`]'s subproblem before the bounds `e, v ≥ 0` of its elastic variables:
/// the equalities (ne), the torques' three rows each (3n), the inequalities (ni) and the box
/// (2n). The exact and the elastic subproblem share them; the max-ratio rows come after.
pub(crate) fn rows_before_elastic(n: usize, ne: usize, ni: usize) -> usize {
    ne + 3 * n + ni + 2 * n
}

/// Regularization of the subproblems' variables without curvature, relative to `1 + max Bᵢᵢ`.
pub(crate) const REGULARIZATION: f64 = 1e-9;

/// The reusable storage of [`step`] (per thread: the multi-start runs starts in parallel).
#[derive(Default)]
pub(crate) struct Work {
    pub(crate) qp: crate::denseqp::Qp,
    pub(crate) p: DMatrix<f64>,
    pub(crate) q: DVector<f64>,
    /// The constraints, one per column.
    pub(crate) a: DMatrix<f64>,
    pub(crate) rhs: DVector<f64>,
    /// The subproblem whose structure `p` and `a` hold (zero elsewhere), if any.
    pub(crate) layout: Option<Layout>,
}

impl Work {
    /// `p` (nx × nx) and `a` (nx × nrows) zero outside the structure `key`. The structure is the
    /// same for the same key and each subproblem writes every structural entry again, so
    /// matrices laid out for `key` last time are not cleared.
    pub(crate) fn lay_out(&mut self, key: Layout, nx: usize, nrows: usize) {
        if self.layout != Some(key) || self.p.shape() != (nx, nx) || self.a.shape() != (nx, nrows) {
            resize(&mut self.p, nx, nx);
            resize(&mut self.a, nx, nrows);
            self.layout = Some(key);
        }
    }
}

/// What fixes the nonzero structure of a subproblem's `P` and constraints in [`Work`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Layout {
    /// [`step`]'s: `n` joints, `k` null-space coordinates, `ne` equalities, `ni` inequalities,
    /// with the elastic variables or not, the max-ratio cost or not, with `B` or not.
    Composite { n: usize, k: usize, ne: usize, ni: usize, elastic: bool, ratio: bool, curvature: bool },
    /// The plain Sℓ₁QP of `crate::outer` (`n` joints, `ne`, `ni`).
    Plain { n: usize, ne: usize, ni: usize },
}

thread_local! {
    pub(crate) static WORK: std::cell::RefCell<Work> = std::cell::RefCell::new(Work::default());
}

/// `m` as an `r × c` zero matrix, reusing its storage.
pub(crate) fn resize(m: &mut DMatrix<f64>, r: usize, c: usize) {
    if m.shape() != (r, c) {
        *m = DMatrix::zeros(r, c);
    } else {
        // A memset (nalgebra's `fill` goes element by element through its iterator).
        m.as_mut_slice().fill(0.0);
    }
}

fn finish(lin: &Linearized, rows: &Rows<'_>, b: Option<&DMatrix<f64>>, d: DVector<f64>, y: DVector<f64>, lambda: DVector<f64>) -> Result<Option<Step>> {
    // The model's torque part at the solution, exactly (not the solver's t): `τ + M d + H Z y`,
    // then the linearized constraints, each product into one buffer (`crate::matvec`, the same
    // arithmetic as nalgebra's operators).
    let n = lin.tau.len();
    let (ne, ni) = (rows.c.len(), rows.g.len());
    let mut buf = vec![0.0; 2 * n + ne.max(ni)];
    let (tau_lin, rest) = buf.split_at_mut(n);
    let (hzy, prod) = rest.split_at_mut(n);
    crate::matvec::mul_into(tau_lin, &lin.m, d.as_slice());
    crate::matvec::mul_into(hzy, &lin.hz, y.as_slice());
    for ((u, t), h) in tau_lin.iter_mut().zip(lin.tau.iter()).zip(hzy.iter()) {
        *u = (t + *u) + h;
    }
    let quad = b.map_or(0.0, |b| {
        crate::matvec::mul_into(hzy, b, d.as_slice());
        0.5 * d.dot(&nalgebra::DVectorView::from_slice(hzy, n))
    });
    let model_f = lin.value(tau_lin) - lin.value(lin.tau.as_slice()) + quad;
    crate::matvec::mul_into(&mut prod[..ne], rows.jc, d.as_slice());
    let c_viol = rows.c.iter().zip(prod.iter()).map(|(c, p)| (c + p).abs()).sum::<f64>();
    crate::matvec::mul_into(&mut prod[..ni], rows.jg, d.as_slice());
    let g_viol = rows.g.iter().zip(prod.iter()).map(|(g, p)| (-(g + p)).max(0.0)).sum::<f64>();
    Ok(Some((d, lambda, model_f, c_viol + g_viol)))
}
