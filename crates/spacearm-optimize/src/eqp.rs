//! The QP of [`crate::denseqp`] solved directly on a guessed active set: the warm start that
//! ends a QP in one factorization when the guess is right.
//!
//! With the active set `W` (the equalities and the hinted inequalities) imposed as equalities,
//! the QP `min ½xᵀPx + qᵀx, A_Wᵀx = b_W` is solved by the null-space method (Nocedal & Wright
//! §16.2): `A_W = Q [R; 0]` (Householder), `Q = [Y Z]`,
//!
//! ```text
//! x = Y R⁻ᵀ b_W + Z u,   (ZᵀPZ) u = −Zᵀ(P x_W + q),   λ = R⁻¹ Yᵀ(P x + q)
//! ```
//!
//! (`x_W = Y R⁻ᵀ b_W` the least-norm point of the active rows, which `x` satisfies to rounding
//! whatever the curvature: the subproblems' `1e-9` curvature on their slack variables enters only
//! through `ZᵀPZ`). The point is the QP's unique minimizer when it is also feasible for every
//! other row and `λ ≥ 0` on the inequalities of `W`: the KKT conditions of a strictly convex QP,
//! with the feasibility tolerance of [`crate::denseqp`]. In an SQP near convergence the active
//! set repeats from one iteration to the next, so this costs one QR where the dual method adds
//! the same constraints one by one (a Givens sequence each) from `−P⁻¹q`.
//!
//! The ℓ₁ subproblems of [`crate::composite`] carry a slack `tᵢ ≥ |uᵢ|` per joint, about half
//! their variables, each in its own rows with a tiny curvature. Declared ([`Eqp::set_slacks`]),
//! each slack with an active row that holds no other slack is eliminated through it (module
//! `eliminate`), and the null-space method runs on the other variables only (8 instead of 15
//! on sat7's release); the multipliers of the eliminating rows follow from stationarity in the
//! slack. The KKT test is the same, on the full QP.

mod eliminate;

use crate::denseqp::{FEASIBILITY_RTOL, slack};
use nalgebra::{DMatrix, DVector};
use spacearm_dynamics::linalg::{apply_q, apply_qt, cholesky, householder_qr_in_place, lower_solve, upper_solve};

/// A column of `R` whose diagonal is below this fraction of the largest: `A_W` is taken as rank
/// deficient and the guess refused (the dual method then decides).
const RANK_RTOL: f64 = 1e-12;

/// Factorizations [`Eqp::solve`] tries (the guess, then a drop or an add each) before leaving
/// the QP to the dual method.
const TRIES: usize = 2;

/// What one factorization on a working set found.
enum Outcome {
    Solved,
    /// The inequality at this position of the working set has a negative multiplier.
    Drop(usize),
    /// This row is the most violated.
    Add(usize),
    Fail,
}

/// Buffers of [`Eqp::solve`], reused across calls.
#[derive(Debug, Clone, Default)]
pub(crate) struct Eqp {
    /// `A_W` (n × |W|, column-major), then its QR in place, and the reflectors' factors.
    qr: Vec<f64>,
    tau: Vec<f64>,
    /// `Z` (n × k, `k = n − |W|`), `P Z`, then `ZᵀPZ` (k × k) and its Cholesky, `1 / L_jj`.
    z: Vec<f64>,
    pz: Vec<f64>,
    h: Vec<f64>,
    h_inv: Vec<f64>,
    /// `x`, `P x + q`, the reduced gradient, `R⁻ᵀ b_W` and `λ_W`.
    x: Vec<f64>,
    g: Vec<f64>,
    u: Vec<f64>,
    y: Vec<f64>,
    /// The rows of `W` in order, and which rows are in it.
    rows: Vec<usize>,
    in_w: Vec<bool>,
    /// Per column of `P`: the rows `lo..hi` outside which it is zero.
    p_span: Vec<(usize, usize)>,
    /// The variables eliminated through their active rows where they can be ([`Eqp::set_slacks`]).
    slacks: std::ops::Range<usize>,
    /// The working set with the slacks eliminated (module `eliminate`): per slack its pivot
    /// (position in `rows`, or none) and per position whether it is one, the kept variables'
    /// indices, `γ`, the reduced `P` and `q`, the right-hand sides `b_W` (of the reduced rows,
    /// whose columns go to `qr`; the plain method's too), and the reduced `P`'s spans.
    pivot: Vec<Option<usize>>,
    is_pivot: Vec<bool>,
    kept: Vec<usize>,
    gamma: Vec<f64>,
    rp: Vec<f64>,
    rq: Vec<f64>,
    rb: Vec<f64>,
    r_span: Vec<(usize, usize)>,
    /// The full solution (`x`, `λ_W`) from the reduced one.
    full_x: Vec<f64>,
    full_y: Vec<f64>,
}

impl Eqp {
    /// The QP (arguments as [`crate::denseqp::Qp::solve_from`]) on the active set `W` = the
    /// equalities and the inequalities of `hint`: `true`, with `x` and `λ` (`m`, zero off `W`),
    /// when its solution satisfies every other row and `λ ≥ 0` on `W`'s inequalities — then it
    /// is the QP's solution. `false` (`x`, `λ` untouched) otherwise, when `P` is not positive
    /// definite, or when a working set is rank deficient.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn solve(
        &mut self,
        chol: &mut crate::denseqp::Factor,
        p: &DMatrix<f64>,
        q: &DVector<f64>,
        at: &DMatrix<f64>,
        b: &DVector<f64>,
        meq: usize,
        hint: &[usize],
        x_out: &mut DVector<f64>,
        lambda_out: &mut DVector<f64>,
    ) -> bool {
        let n = q.len();
        let m = at.ncols();
        if n == 0 || at.nrows() != n || p.shape() != (n, n) || b.len() != m || meq > m {
            return false;
        }
        self.in_w.clear();
        self.in_w.resize(m, false);
        self.rows.clear();
        for i in 0..meq {
            self.rows.push(i);
            self.in_w[i] = true;
        }
        for &i in hint {
            if i >= meq && i < m && !self.in_w[i] {
                self.rows.push(i);
                self.in_w[i] = true;
            }
        }
        // The contract of the dual method: P positive definite (else a KKT point need not be
        // the minimum). Its Cholesky within its envelope (`diag(B, δI)`: B's), which the dual
        // method then reuses.
        if chol.of(p.as_slice(), n).is_none() {
            return false;
        }
        self.p_span.clear();
        for col in p.as_slice().chunks_exact(n) {
            let lo = col.iter().position(|&v| v != 0.0).unwrap_or(0);
            let hi = col.iter().rposition(|&v| v != 0.0).map_or(0, |h| h + 1);
            self.p_span.push((lo, hi.max(lo)));
        }
        // A few steps of the primal active-set method from the guess: drop the inequality of
        // most negative multiplier, or add the most violated row, and solve again.
        for _ in 0..TRIES {
            let outcome = match self.try_eliminated(p, q, at, b, meq) {
                Some(o) => o,
                None => self.try_rows(p, q, at, b, meq),
            };
            match outcome {
                Outcome::Solved => {
                    if x_out.len() != n {
                        *x_out = DVector::zeros(n);
                    }
                    x_out.as_mut_slice().copy_from_slice(&self.x);
                    if lambda_out.len() != m {
                        *lambda_out = DVector::zeros(m);
                    }
                    lambda_out.fill(0.0);
                    for (&i, &l) in self.rows.iter().zip(&self.y) {
                        lambda_out[i] = l;
                    }
                    return true;
                }
                Outcome::Drop(k) => {
                    self.in_w[self.rows[k]] = false;
                    self.rows.remove(k);
                }
                Outcome::Add(i) => {
                    self.in_w[i] = true;
                    self.rows.push(i);
                }
                Outcome::Fail => return false,
            }
        }
        false
    }

    /// The equality-constrained QP on `self.rows`: [`Outcome::Solved`] (`x`, `λ_W` in `self.x`,
    /// `self.y`) when the KKT conditions hold, else the row to drop or add, or a failure.
    fn try_rows(&mut self, p: &DMatrix<f64>, q: &DVector<f64>, at: &DMatrix<f64>, b: &DVector<f64>, meq: usize) -> Outcome {
        let n = q.len();
        let nw = self.rows.len();
        if nw == 0 || nw > n {
            return Outcome::Fail;
        }
        let a = at.as_slice();
        self.qr.clear();
        for &i in &self.rows {
            self.qr.extend_from_slice(&a[i * n..(i + 1) * n]);
        }
        let mut bw = std::mem::take(&mut self.rb);
        bw.clear();
        bw.extend(self.rows.iter().map(|&i| b[i]));
        let spans = std::mem::take(&mut self.p_span);
        let solved = self.null_space(n, p.as_slice(), &spans, q.as_slice(), &bw);
        self.p_span = spans;
        self.rb = bw;
        if solved.is_none() {
            return Outcome::Fail;
        }
        self.kkt(at, b, meq)
    }

    /// The equality-constrained QP `min ½xᵀPx + qᵀx, A_Wᵀx = b_W` (`n` variables, `P` column-major
    /// with its columns' nonzero `spans`, the columns of `A_W` in `self.qr`) by the null-space
    /// method (module docs): `x` in `self.x`, `λ_W` in `self.y`; `None` if `A_W` is rank deficient
    /// or `ZᵀPZ` not positive definite.
    fn null_space(&mut self, n: usize, ps: &[f64], spans: &[(usize, usize)], q: &[f64], bw: &[f64]) -> Option<()> {
        let nw = bw.len();
        if nw > n {
            return None;
        }
        let k = n - nw;
        // A_W = Q [R; 0] (its columns in `self.qr`).
        self.tau.clear();
        self.tau.resize(nw, 0.0);
        householder_qr_in_place(&mut self.qr, n, nw, &mut self.tau);
        let qr = &self.qr;
        let r = |i: usize, j: usize| qr[i + j * n];
        let r_max = (0..nw).map(|j| r(j, j).abs()).fold(0.0, f64::max);
        if !(r_max.is_finite() && (0..nw).all(|j| r(j, j).abs() > RANK_RTOL * r_max)) {
            return None;
        }
        // x_W = Y R⁻ᵀ b_W: the forward substitution with Rᵀ, then Q [y; 0].
        self.y.clear();
        for (j, &bj) in bw.iter().enumerate() {
            let s = (0..j).fold(bj, |s, l| s - r(l, j) * self.y[l]);
            self.y.push(s / r(j, j));
        }
        self.x.clear();
        self.x.extend_from_slice(&self.y);
        self.x.resize(n, 0.0);
        apply_q(qr, &self.tau, n, nw, &mut self.x);
        // g = P x_W + q.
        // Products with P over each column's nonzero rows (`diag(B, δI)`: mostly one entry).
        let prod = |x: &[f64], out: &mut Vec<f64>| {
            out.clear();
            out.extend_from_slice(q);
            for ((col, &xc), &(lo, hi)) in ps.chunks_exact(n).zip(x).zip(spans) {
                for (o, pc) in out[lo..hi].iter_mut().zip(&col[lo..hi]) {
                    *o += pc * xc;
                }
            }
        };
        prod(&self.x, &mut self.g);
        if k > 0 {
            // Z = Q [0; I], then P Z and ZᵀPZ = L Lᵀ.
            self.z.clear();
            self.z.resize(n * k, 0.0);
            for c in 0..k {
                self.z[c * n + nw + c] = 1.0;
            }
            apply_q(qr, &self.tau, n, nw, &mut self.z);
            self.pz.clear();
            self.pz.resize(n * k, 0.0);
            for (zc, pzc) in self.z.chunks_exact(n).zip(self.pz.chunks_exact_mut(n)) {
                for ((col, &zv), &(lo, hi)) in ps.chunks_exact(n).zip(zc).zip(spans) {
                    for (o, pc) in pzc[lo..hi].iter_mut().zip(&col[lo..hi]) {
                        *o += pc * zv;
                    }
                }
            }
            self.h.clear();
            for pzc in self.pz.chunks_exact(n) {
                for zr in self.z.chunks_exact(n) {
                    self.h.push(zr.iter().zip(pzc).map(|(a, b)| a * b).sum());
                }
            }
            self.h_inv.clear();
            self.h_inv.resize(k, 0.0);
            let h_inv = &mut self.h_inv;
            if cholesky(&mut self.h, k, k, 0.0, |j, v| h_inv[j] = v).is_err() {
                return None;
            }
            // (ZᵀPZ) u = −Zᵀ g, x = x_W + Z u.
            self.u.clear();
            self.u.extend(self.z.chunks_exact(n).map(|zc| -zc.iter().zip(&self.g).map(|(a, b)| a * b).sum::<f64>()));
            lower_solve(&self.h, k, &self.h_inv, k, &mut self.u, k);
            upper_solve(&self.h, k, &self.h_inv, k, &mut self.u, k);
            for (zc, &uc) in self.z.chunks_exact(n).zip(&self.u) {
                for (x, zv) in self.x.iter_mut().zip(zc) {
                    *x += zv * uc;
                }
            }
            prod(&self.x, &mut self.g);
        }
        // λ_W = R⁻¹ Yᵀ (P x + q) (Qᵀ g, its first |W| entries, then the back substitution).
        apply_qt(qr, &self.tau, n, nw, &mut self.g);
        self.y.clear();
        self.y.extend_from_slice(&self.g[..nw]);
        for j in (0..nw).rev() {
            let s = (j + 1..nw).fold(self.y[j], |s, l| s - r(j, l) * self.y[l]);
            self.y[j] = s / r(j, j);
        }
        Some(())
    }

    /// The KKT conditions left at `self.x`, `self.y` (`λ_W`): λ ≥ 0 on W's inequalities, every
    /// other row satisfied (within the feasibility tolerance of the dual method), everything
    /// finite.
    fn kkt(&self, at: &DMatrix<f64>, b: &DVector<f64>, meq: usize) -> Outcome {
        let (n, nw, a) = (at.nrows(), self.rows.len(), at.as_slice());
        if !self.x.iter().chain(&self.y).all(|v| v.is_finite()) {
            return Outcome::Fail;
        }
        let negative = self.rows.iter().zip(&self.y).enumerate().filter(|&(_, (&i, &l))| i >= meq && l < 0.0).min_by(|a, b| a.1.1.total_cmp(b.1.1));
        if let Some((k, _)) = negative {
            return Outcome::Drop(k);
        }
        let (mut worst, mut worst_v) = (None, 0.0);
        for (i, (col, &bi)) in a.chunks_exact(n).zip(b.iter()).enumerate().skip(meq) {
            if self.in_w[i] {
                continue;
            }
            let (s, scale) = slack(col, &[(0, n)], bi, &self.x);
            if s < -FEASIBILITY_RTOL * scale && s / scale < worst_v {
                worst_v = s / scale;
                worst = Some(i);
            }
        }
        match worst {
            Some(i) if nw < n => Outcome::Add(i),
            Some(_) => Outcome::Fail,
            None => Outcome::Solved,
        }
    }

    /// Declares the variables `range` as slacks (the ℓ₁ subproblems' `t`, `e`, `v`,
    /// [`crate::composite`]). [`Eqp::solve`] then eliminates each slack that has an active row
    /// holding it alone (and `P` diagonal in its column) through that row, and solves the smaller
    /// QP on the other variables; the KKT test is the same on the full QP, so only the linear
    /// algebra changes. An empty range: the plain null-space method.
    pub(crate) fn set_slacks(&mut self, range: std::ops::Range<usize>) {
        self.slacks = range;
    }

    /// The inequalities of the last successful [`Eqp::solve`]'s active set, in order.
    pub(crate) fn active_inequalities(&self, meq: usize) -> impl Iterator<Item = usize> + '_ {
        self.rows.iter().copied().filter(move |&i| i >= meq)
    }
}
