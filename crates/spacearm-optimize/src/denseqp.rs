//! A small dense strictly convex QP
//!
//! ```text
//! min ½ xᵀP x + qᵀx   s.t.   aᵢᵀx = bᵢ (i < meq),   aᵢᵀx ≥ bᵢ (i ≥ meq)
//! ```
//!
//! solved exactly by the dual active-set method of Goldfarb and Idnani (*Math. Programming* 27,
//! 1983; the `J = L⁻ᵀ Q`, `R` factorization of Powell's implementation): start at the
//! unconstrained minimum, add the most violated constraint (or a hinted one: [`Qp::hint`]), take the full primal step or a
//! partial one that drops the active constraint whose multiplier would turn negative; every
//! iterate is dual feasible and the dual objective grows, so the method ends after finitely many
//! steps. The subproblems of the outer SQP ([`crate::composite`], [`crate::outer`]) have 8–30
//! variables and 20–60 rows: a few µs here, where an interior-point solver's setup alone takes
//! hundreds. The workspace is reused across calls (no allocation once it has grown to the
//! largest problem).
//!
//! Structural zeros are skipped, never assumed: the constraints are stored as runs of nonzero
//! coefficients, `P`'s envelope (the first nonzero of each row, which the Cholesky factor keeps)
//! bounds the work of `L` and of `J = L⁻ᵀ`, and every column of `J` carries a row span outside
//! which it is zero (a plane rotation of two columns spans their union, or only one of them when
//! its cosine or sine is exactly zero). The subproblems' `P = diag(B, δ I)` and their short rows
//! (`±d`, `t ± (τ + M d + H Z y)`) then cost a fraction of the dense work. Only products with an
//! exact zero factor are left out, so every value is that of the dense method (up to the sign of
//! an exact zero).

use nalgebra::{DMatrix, DVector};

/// The reusable factorization storage of [`Qp::solve`].
#[derive(Debug, Clone, Default)]
pub(crate) struct Qp {
    /// `J` (n × n, column-major).
    j: Vec<f64>,
    /// Per column of `J`: the rows `lo..hi` outside which it is zero.
    span: Vec<(usize, usize)>,
    /// `R` (n × n, ROW-major — its rows are what the back substitution and the rotations of a
    /// drop read — upper triangular in its first `nact` columns).
    r: Vec<f64>,
    d: Vec<f64>,
    z: Vec<f64>,
    rv: Vec<f64>,
    /// The nonzeros of each constraint: the row runs `lo..hi` in `runs[start[i]..start[i + 1]]`.
    runs: Vec<(usize, usize)>,
    start: Vec<usize>,
    /// The envelope of `P` (and `L`): the first nonzero column of each row of the lower triangle.
    first: Vec<usize>,
    is_active: Vec<bool>,
    active: Vec<usize>,
    sign: Vec<f64>,
    u: Vec<f64>,
    /// The solution.
    pub(crate) x: DVector<f64>,
    /// The multipliers, one per row (`≥ 0` for the inequalities): `P x + q = Σ λᵢ aᵢ`.
    pub(crate) lambda: DVector<f64>,
    /// Active-set iterations of the last solve.
    pub(crate) iterations: usize,
    /// Warm start ([`Qp::solve_from`]): on entry, inequalities to add first, in this order, while violated (the
    /// active set of a similar earlier QP — the previous SQP iteration's); on exit, the active
    /// inequalities in the order they were added. Any hint gives the same solution (the QP is
    /// strictly convex); a good one saves the adds and drops of wrong constraints.
    pub(crate) hint: Vec<usize>,
    /// The direct solve on a hinted active set ([`Qp::solve_hinted`]).
    eqp: crate::eqp::Eqp,
    /// The last `P` factored, for the direct solve and the dual method of one subproblem.
    chol: Factor,
}

/// `P = L Lᵀ` within `P`'s envelope ([`envelope_cholesky`]) of the last `P` given, kept so that
/// the direct solve, the dual method and the re-solve on the active set of one subproblem (the
/// same `P` up to three times) factor it once.
#[derive(Debug, Clone, Default)]
pub(crate) struct Factor {
    p: Vec<f64>,
    l: Vec<f64>,
    first: Vec<usize>,
    positive: bool,
}

impl Factor {
    /// `(L, first)` of `P` (n × n, column-major; the lower triangle of `L`, zero above), or
    /// `None` if `P` is not positive definite; recomputed only when `P` differs (bit for bit)
    /// from the last one.
    pub(crate) fn of(&mut self, ps: &[f64], n: usize) -> Option<(&[f64], &[usize])> {
        if self.p.len() != ps.len() || self.p.iter().zip(ps).any(|(a, b)| a.to_bits() != b.to_bits()) || self.l.len() != n * n {
            self.p.clear();
            self.p.extend_from_slice(ps);
            self.l.clear();
            self.l.resize(n * n, 0.0);
            self.positive = envelope_cholesky(ps, n, &mut self.first, &mut self.l);
        }
        self.positive.then_some((&self.l, &self.first))
    }
}

/// `(cos, sin, h)` of the rotation taking `(x0, x1)` to `(h, 0)`.
#[inline]
fn givens(x0: f64, x1: f64) -> (f64, f64, f64) {
    let h = (x0 * x0 + x1 * x1).sqrt();
    (x0 / h, x1 / h, h)
}

/// `‖a‖` over the runs of its nonzeros.
fn norm(a: &[f64], runs: &[(usize, usize)]) -> f64 {
    let mut s = -0.0;
    for &(lo, hi) in runs {
        for a in &a[lo..hi] {
            s += a * a;
        }
    }
    s.sqrt()
}

/// The empty row span.
const EMPTY: (usize, usize) = (usize::MAX, 0);

/// The smallest span holding both.
#[inline]
fn union(s: (usize, usize), t: (usize, usize)) -> (usize, usize) {
    (s.0.min(t.0), s.1.max(t.1))
}

/// A row counts as satisfied when its slack is at least `−FEASIBILITY_RTOL` times the scale of
/// its rounding ([`slack`]); shared with the direct solve of [`crate::eqp`].
pub(crate) const FEASIBILITY_RTOL: f64 = 1e-11;

/// `(aᵀx − b, 1 + |b| + Σ|aₖxₖ|)`: the slack of a constraint and the scale of its rounding, over
/// the runs of `a`'s nonzeros.
#[inline(always)]
pub(crate) fn slack(a: &[f64], runs: &[(usize, usize)], b: f64, x: &[f64]) -> (f64, f64) {
    let (mut s, mut scale) = (-b, 1.0 + b.abs());
    for &(lo, hi) in runs {
        for (a, x) in a[lo..hi].iter().zip(&x[lo..hi]) {
            let v = a * x;
            s += v;
            scale += v.abs();
        }
    }
    (s, scale)
}

/// `P = L Lᵀ` of the column-major `ps` (n × n) into the lower triangle of `l` (n × n, zeroed
/// by the caller), within `P`'s envelope: `first[r]` (written here) is the first nonzero column
/// of row `r`, and `L[r, k] = 0` for `k < first[r]`. `false` if a pivot is not positive and
/// finite (`P` not positive definite).
pub(crate) fn envelope_cholesky(ps: &[f64], n: usize, first: &mut Vec<usize>, l: &mut [f64]) -> bool {
    first.clear();
    first.extend((0..n).map(|r| (0..r).find(|&k| ps[r + k * n] != 0.0).unwrap_or(r)));
    for c in 0..n {
        for r in c..n {
            if first[r] > c {
                continue;
            }
            let mut v = ps[r + c * n];
            for k in first[r].max(first[c])..c {
                v -= l[r + k * n] * l[c + k * n];
            }
            if r == c {
                if !(v > 0.0 && v.is_finite()) {
                    return false;
                }
                l[c + c * n] = v.sqrt();
            } else {
                l[r + c * n] = v / l[c + c * n];
            }
        }
    }
    true
}

impl Qp {
    /// [`Qp::solve`] warm-started from `hint` (see [`Qp::hint`]), which is replaced by this
    /// solve's active set (cleared when it fails).
    pub(crate) fn solve_from(&mut self, p: &DMatrix<f64>, q: &DVector<f64>, at: &DMatrix<f64>, b: &DVector<f64>, meq: usize, hint: &mut Vec<usize>) -> bool {
        self.hint.clear();
        self.hint.extend_from_slice(hint);
        let solved = self.run(p, q, at, b, meq);
        hint.clear();
        if solved {
            hint.extend_from_slice(&self.hint);
        }
        solved
    }

    /// [`Qp::solve_from`], first tried on `hint` as the active set itself ([`crate::eqp`]): when
    /// the equality-constrained solution on it satisfies the KKT conditions it is the QP's
    /// solution (`iterations = 0`, `hint` = its inequalities), else the dual method runs from
    /// the hint as before. A cold solve (empty `hint`) is then re-solved on the active set it
    /// found, which puts it on its active rows to rounding.
    /// The slack variables of the next solves' direct QP ([`crate::eqp::Eqp::set_slacks`]).
    pub(crate) fn set_slacks(&mut self, range: std::ops::Range<usize>) {
        self.eqp.set_slacks(range);
    }

    pub(crate) fn solve_hinted(&mut self, p: &DMatrix<f64>, q: &DVector<f64>, at: &DMatrix<f64>, b: &DVector<f64>, meq: usize, hint: &mut Vec<usize>) -> bool {
        self.solve_guided(p, q, at, b, meq, hint, false)
    }

    /// [`Qp::solve_hinted`] with the answer of a warm-started dual method re-solved on its
    /// active set too (not only a cold one's): exact to rounding whatever the hint, for the
    /// values that must be (the criticality measure, [`crate::outer`]).
    pub(crate) fn solve_exact(&mut self, p: &DMatrix<f64>, q: &DVector<f64>, at: &DMatrix<f64>, b: &DVector<f64>, meq: usize, hint: &mut Vec<usize>) -> bool {
        self.solve_guided(p, q, at, b, meq, hint, true)
    }

    #[allow(clippy::too_many_arguments)]
    fn solve_guided(
        &mut self,
        p: &DMatrix<f64>,
        q: &DVector<f64>,
        at: &DMatrix<f64>,
        b: &DVector<f64>,
        meq: usize,
        hint: &mut Vec<usize>,
        exact: bool,
    ) -> bool {
        if !hint.is_empty() && self.eqp.solve(&mut self.chol, p, q, at, b, meq, hint, &mut self.x, &mut self.lambda) {
            self.iterations = 0;
            hint.clear();
            hint.extend(self.eqp.active_inequalities(meq));
            return true;
        }
        let polish = exact || hint.is_empty();
        if !self.solve_from(p, q, at, b, meq, hint) {
            return false;
        }
        if polish {
            // A cold start begins at `−P⁻¹q` (≈ 1e10 on the variables of 1e-9 curvature) and can
            // end ~1e-6 off its active rows (a warm one too, by its path's rounding); the same
            // active set solved directly lands on them
            // (kept only if it passes the KKT test, which the exact answer does; `x`, `λ`
            // untouched otherwise).
            if self.eqp.solve(&mut self.chol, p, q, at, b, meq, hint, &mut self.x, &mut self.lambda) {
                hint.clear();
                hint.extend(self.eqp.active_inequalities(meq));
            }
        }
        true
    }

    /// Solves the QP with `at` (`n × m`, one constraint per COLUMN: `aᵢ = at[:, i]`) and `b`,
    /// the first `meq` constraints equalities. `false` if `P` is not positive definite, the
    /// constraints are infeasible (or numerically so), or the iteration limit is hit; the
    /// solution is then undefined.
    #[cfg(test)]
    pub(crate) fn solve(&mut self, p: &DMatrix<f64>, q: &DVector<f64>, at: &DMatrix<f64>, b: &DVector<f64>, meq: usize) -> bool {
        self.hint.clear();
        self.run(p, q, at, b, meq)
    }

    /// The method itself, warm-started from [`Qp::hint`].
    fn run(&mut self, p: &DMatrix<f64>, q: &DVector<f64>, at: &DMatrix<f64>, b: &DVector<f64>, meq: usize) -> bool {
        let n = q.len();
        let m = at.ncols();
        if at.nrows() != n || p.shape() != (n, n) || b.len() != m {
            return false;
        }
        if n == 0 {
            // No step can satisfy a violated row (nor any equality).
            let feasible = meq == 0 && b.iter().all(|&b| -b >= -FEASIBILITY_RTOL * (1.0 + b.abs()));
            if feasible {
                self.x = DVector::zeros(0);
                self.lambda = DVector::zeros(m);
                self.iterations = 0;
                self.hint.clear();
            }
            return feasible;
        }
        for v in [&mut self.j, &mut self.r] {
            v.clear();
            v.resize(n * n, 0.0);
        }
        for v in [&mut self.d, &mut self.z, &mut self.rv] {
            v.clear();
            v.resize(n, 0.0);
        }
        if self.x.len() != n {
            self.x = DVector::zeros(n);
        }
        if self.lambda.len() != m {
            self.lambda = DVector::zeros(m);
        }
        self.active.clear();
        self.sign.clear();
        self.u.clear();
        self.is_active.clear();
        self.is_active.resize(m, false);
        self.runs.clear();
        self.start.clear();
        let a = at.as_slice();
        for col in a.chunks_exact(n) {
            self.start.push(self.runs.len());
            let mut k = 0;
            while let Some(lo) = col[k..].iter().position(|&v| v != 0.0) {
                let lo = k + lo;
                k = col[lo..].iter().position(|&v| v == 0.0).map_or(n, |hi| lo + hi);
                self.runs.push((lo, k));
            }
        }
        self.start.push(self.runs.len());
        // P = L Lᵀ (into `r`, lower; factored once per P, [`Factor`]), then J = L⁻ᵀ (upper
        // triangular).
        let Some((l, first)) = self.chol.of(p.as_slice(), n) else { return false };
        self.r.copy_from_slice(l);
        self.first.clear();
        self.first.extend_from_slice(first);
        let (first, l, j) = (&self.first, &self.r, &mut self.j);
        // Lᵀ J = I: column c of J by back substitution. Row c of L⁻¹ combines e_c and the rows
        // first[c]..c of L⁻¹, so column c of J is zero above the least row of their spans.
        self.span.clear();
        for c in 0..n {
            let lo = (first[c]..c).map(|k| self.span[k].0).fold(c, usize::min);
            self.span.push((lo, c + 1));
            j[c + c * n] = 1.0 / l[c + c * n];
            for r in (lo..c).rev() {
                let mut v = 0.0;
                for k in r + 1..=c {
                    v += l[k + r * n] * j[k + c * n];
                }
                j[r + c * n] = -v / l[r + r * n];
            }
        }
        self.r.fill(0.0);
        // x = −P⁻¹ q = −J Jᵀ q.
        let qs = q.as_slice();
        for c in 0..n {
            let (lo, hi) = self.span[c];
            self.d[c] = self.j[c * n + lo..c * n + hi].iter().zip(&qs[lo..hi]).map(|(j, q)| j * q).sum();
        }
        let x = self.x.as_mut_slice();
        x.fill(0.0);
        for c in 0..n {
            let (dc, (lo, hi)) = (self.d[c], self.span[c]);
            for (x, j) in x[lo..hi].iter_mut().zip(&self.j[c * n + lo..c * n + hi]) {
                *x -= j * dc;
            }
        }
        let mut nact = 0usize;
        let max_iter = 10 * (m + n) + 20;
        let mut iter = 0;
        let mut eq_done = 0usize;
        let (runs, start) = (&self.runs, &self.start);
        let bs = b.as_slice();
        let row = |i: usize| (&a[i * n..(i + 1) * n], &runs[start[i]..start[i + 1]], bs[i]);
        let (j, r, d, z, rv, span) = (&mut self.j, &mut self.r, &mut self.d, &mut self.z, &mut self.rv, &mut self.span);
        let (active, sign, u, is_active) = (&mut self.active, &mut self.sign, &mut self.u, &mut self.is_active);
        loop {
            // The constraint to add: the next equality, else the first hinted inequality still
            // violated, else the most violated inequality.
            let (pi, sgn) = if eq_done < meq {
                let i = eq_done;
                eq_done += 1;
                let (ai, ri, bi) = row(i);
                (i, if slack(ai, ri, bi, x).0 > 0.0 { -1.0 } else { 1.0 })
            } else {
                let mut worst = None;
                let mut wv = 0.0;
                for &i in &self.hint {
                    if i >= meq && i < m && !is_active[i] {
                        let (ai, ri, bi) = row(i);
                        let (s, scale) = slack(ai, ri, bi, x);
                        if s < -FEASIBILITY_RTOL * scale {
                            worst = Some(i);
                            break;
                        }
                    }
                }
                if worst.is_none() {
                    let rows = a.chunks_exact(n).zip(start.windows(2)).zip(bs.iter().zip(is_active.iter()));
                    for (i, ((ai, w), (&bi, &act))) in rows.enumerate().skip(meq) {
                        if act {
                            continue;
                        }
                        let ri = &runs[w[0]..w[1]];
                        let (s, scale) = slack(ai, ri, bi, x);
                        if s < -FEASIBILITY_RTOL * scale {
                            let v = s / norm(ai, ri).max(1e-300);
                            if v < wv {
                                wv = v;
                                worst = Some(i);
                            }
                        }
                    }
                }
                match worst {
                    None => break,
                    Some(i) => (i, 1.0),
                }
            };
            let is_eq = pi < meq;
            let (api, pruns, bpi) = row(pi);
            let mut up = 0.0;
            loop {
                iter += 1;
                if iter > max_iter {
                    return false;
                }
                // d = Jᵀ n (run by run, each column's sum in increasing rows), r = R⁻¹ d₁.
                d.fill(-0.0);
                for &(r0, r1) in pruns {
                    if r1 == r0 + 1 {
                        let ak = api[r0];
                        for ((dc, col), &(lo, hi)) in d.iter_mut().zip(j.chunks_exact(n)).zip(span.iter()) {
                            if lo <= r0 && r0 < hi {
                                *dc += col[r0] * ak;
                            }
                        }
                        continue;
                    }
                    for ((dc, col), &(lo, hi)) in d.iter_mut().zip(j.chunks_exact(n)).zip(span.iter()) {
                        let (k0, k1) = (r0.max(lo), r1.min(hi));
                        if k0 < k1 {
                            let mut v = *dc;
                            for (c, a) in col[k0..k1].iter().zip(&api[k0..k1]) {
                                v += c * a;
                            }
                            *dc = v;
                        }
                    }
                }
                let (mut dnorm2, mut d2norm2) = (0.0, 0.0);
                for (c, dc) in d.iter_mut().enumerate() {
                    let v = sgn * *dc;
                    *dc = v;
                    dnorm2 += v * v;
                    if c >= nact {
                        d2norm2 += v * v;
                    }
                }
                for row in (0..nact).rev() {
                    let mut v = d[row];
                    for (rc, rvc) in r[row * n + row + 1..row * n + nact].iter().zip(&rv[row + 1..nact]) {
                        v -= rc * rvc;
                    }
                    rv[row] = v / r[row * n + row];
                }
                // Partial (dual) step: the first active inequality whose multiplier reaches 0.
                let mut t1 = f64::INFINITY;
                let mut drop = None;
                for k in 0..nact {
                    if active[k] >= meq && rv[k] > 0.0 {
                        let t = u[k] / rv[k];
                        if t < t1 {
                            t1 = t;
                            drop = Some(k);
                        }
                    }
                }
                // Full (primal) step: the constraint satisfied.
                let s = sgn * slack(api, pruns, bpi, x).0;
                let t2 = if dnorm2 > 0.0 && d2norm2 > 1e-24 * dnorm2 { -s / d2norm2 } else { f64::INFINITY };
                if t2.is_infinite() && t1.is_infinite() {
                    return false;
                }
                if t2 <= 0.0 && !is_eq {
                    // Already satisfied (rounding): nothing to add.
                    break;
                }
                let t = t1.min(t2);
                if t2.is_finite() {
                    // z = J₂ d₂, the primal direction.
                    z.fill(0.0);
                    for c in nact..n {
                        let (dc, (lo, hi)) = (d[c], span[c]);
                        if dc != 0.0 {
                            for (z, jc) in z[lo..hi].iter_mut().zip(&j[c * n + lo..c * n + hi]) {
                                *z += jc * dc;
                            }
                        }
                    }
                    for (x, z) in x.iter_mut().zip(z.iter()) {
                        *x += t * z;
                    }
                }
                for (u, rv) in u.iter_mut().zip(rv.iter()) {
                    *u -= t * rv;
                }
                up += t;
                if t2 <= t1 {
                    // Add the constraint: rotate d₂ onto its first entry (Goldfarb–Idnani's
                    // Givens sequence from the last column down). Two successive rotations share
                    // a column: they are applied in one pass over J's rows.
                    let mut c = n - 1;
                    while c > nact {
                        let (x0, x1) = (d[c - 1], d[c]);
                        if x1 == 0.0 {
                            c -= 1;
                            continue;
                        }
                        let (cs, sn, h) = givens(x0, x1);
                        d[c - 1] = h;
                        d[c] = 0.0;
                        if c - 1 > nact && h != 0.0 {
                            let (cs2, sn2, h2) = givens(d[c - 2], h);
                            d[c - 2] = h2;
                            d[c - 1] = 0.0;
                            rotate_columns2(j, span, c - 2, (cs, sn), (cs2, sn2), n);
                            c -= 2;
                        } else {
                            rotate_columns(j, span, c - 1, cs, sn, n);
                            c -= 1;
                        }
                    }
                    for (row, &dr) in d[..=nact].iter().enumerate() {
                        r[row * n + nact] = dr;
                    }
                    active.push(pi);
                    sign.push(sgn);
                    u.push(up);
                    is_active[pi] = true;
                    nact += 1;
                    break;
                }
                // Drop the blocking constraint and retry the step toward the same one.
                let Some(k) = drop else { return false };
                is_active[active[k]] = false;
                active.remove(k);
                sign.remove(k);
                u.remove(k);
                drop_column(r, j, span, k, nact, n);
                nact -= 1;
            }
        }
        self.iterations = iter;
        self.hint.clear();
        self.hint.extend(self.active.iter().copied().filter(|&i| i >= meq));
        self.lambda.fill(0.0);
        for (k, &i) in self.active.iter().enumerate() {
            self.lambda[i] = self.sign[k] * self.u[k];
        }
        true
    }
}

/// Columns `(c, c + 1)` of `J` ← `(cs J_c + sn J_{c+1}, −sn J_c + cs J_{c+1})` over the rows
/// where either may be nonzero (the plane rotation of [`givens`]), and their spans.
#[inline(always)]
fn rotate_columns(j: &mut [f64], span: &mut [(usize, usize)], c: usize, cs: f64, sn: f64, n: usize) {
    let (lo, hi) = rotate_spans(span, c, cs, sn);
    if lo < hi {
        let (left, right) = j.split_at_mut((c + 1) * n);
        rotate_pair(&mut left[c * n + lo..c * n + hi], &mut right[lo..hi], cs, sn);
    }
}

/// The span update of [`rotate_columns`] alone: `(lo, hi)` of the rows the rotation touches.
#[inline(always)]
fn rotate_spans(span: &mut [(usize, usize)], c: usize, cs: f64, sn: f64) -> (usize, usize) {
    let (s0, s1) = (span[c], span[c + 1]);
    let (lo, hi) = union(s0, s1);
    if cs != 0.0 && sn != 0.0 {
        (span[c], span[c + 1]) = ((lo, hi), (lo, hi));
    } else {
        // An exactly zero cosine or sine leaves a column out of the other's combination.
        let keep = |w: f64, s: (usize, usize)| if w != 0.0 { s } else { EMPTY };
        span[c] = union(keep(cs, s0), keep(sn, s1));
        span[c + 1] = union(keep(sn, s0), keep(cs, s1));
    }
    (lo, hi)
}

/// [`rotate_columns`] on columns `(c + 1, c + 2)` with `r1`, then on `(c, c + 1)` with `r2`, in
/// one pass over the rows of either (column `c + 1` read and written once). On a row outside a
/// rotation's own span both of its entries are exact zeros, so are its results: the values are
/// those of the two passes.
#[inline(always)]
fn rotate_columns2(j: &mut [f64], span: &mut [(usize, usize)], c: usize, r1: (f64, f64), r2: (f64, f64), n: usize) {
    let s1 = rotate_spans(span, c + 1, r1.0, r1.1);
    let s2 = rotate_spans(span, c, r2.0, r2.1);
    let (lo, hi) = union(s1, s2);
    if lo >= hi {
        return;
    }
    let (left, rest) = j.split_at_mut((c + 1) * n);
    let (mid, right) = rest.split_at_mut(n);
    let (c0, c1, c2) = (&mut left[c * n + lo..c * n + hi], &mut mid[lo..hi], &mut right[lo..hi]);
    let ((cs1, sn1), (cs2, sn2)) = (r1, r2);
    for ((x0, x1), x2) in c0.iter_mut().zip(c1.iter_mut()).zip(c2.iter_mut()) {
        let (a1, a2) = (*x1, *x2);
        let b1 = cs1 * a1 + sn1 * a2;
        *x2 = -sn1 * a1 + cs1 * a2;
        let a0 = *x0;
        *x0 = cs2 * a0 + sn2 * b1;
        *x1 = -sn2 * a0 + cs2 * b1;
    }
}

/// `(c0, c1)` ← `(cs c0 + sn c1, −sn c0 + cs c1)` (zipped, so the loop has no bounds checks).
#[inline]
fn rotate_pair(c0: &mut [f64], c1: &mut [f64], cs: f64, sn: f64) {
    for (x0, x1) in c0.iter_mut().zip(c1.iter_mut()) {
        let (a0, a1) = (*x0, *x1);
        *x0 = cs * a0 + sn * a1;
        *x1 = -sn * a0 + cs * a1;
    }
}

/// Removes column `k` of the `nact` active columns of `R`: Givens rotations restore the triangle
/// and turn `J` alike (`Jᵀ N = [R; 0]` kept).
fn drop_column(r: &mut [f64], j: &mut [f64], span: &mut [(usize, usize)], k: usize, nact: usize, n: usize) {
    for row in r.chunks_exact_mut(n) {
        row.copy_within(k + 1..nact, k);
        row[nact - 1] = 0.0;
    }
    // R's rotations first, J's (independent of R) two at a time.
    let mut pending = None;
    for c in k..nact - 1 {
        let (x0, x1) = (r[c * n + c], r[(c + 1) * n + c]);
        if x1 == 0.0 {
            if let Some((c0, cs, sn)) = pending.take() {
                rotate_columns(j, span, c0, cs, sn, n);
            }
            continue;
        }
        let (cs, sn, _) = givens(x0, x1);
        let (upper, lower) = r.split_at_mut((c + 1) * n);
        rotate_pair(&mut upper[c * n + c..c * n + nact - 1], &mut lower[c..nact - 1], cs, sn);
        r[(c + 1) * n + c] = 0.0;
        match pending.take() {
            Some((c0, cs0, sn0)) => rotate_columns2_up(j, span, c0, (cs0, sn0), (cs, sn), n),
            None => pending = Some((c, cs, sn)),
        }
    }
    if let Some((c0, cs, sn)) = pending {
        rotate_columns(j, span, c0, cs, sn, n);
    }
}

/// [`rotate_columns`] on columns `(c, c + 1)` with `r1`, then on `(c + 1, c + 2)` with `r2`, in
/// one pass over the rows (as [`rotate_columns2`]).
#[inline(always)]
fn rotate_columns2_up(j: &mut [f64], span: &mut [(usize, usize)], c: usize, r1: (f64, f64), r2: (f64, f64), n: usize) {
    let s1 = rotate_spans(span, c, r1.0, r1.1);
    let s2 = rotate_spans(span, c + 1, r2.0, r2.1);
    let (lo, hi) = union(s1, s2);
    if lo >= hi {
        return;
    }
    let (left, rest) = j.split_at_mut((c + 1) * n);
    let (mid, right) = rest.split_at_mut(n);
    let (c0, c1, c2) = (&mut left[c * n + lo..c * n + hi], &mut mid[lo..hi], &mut right[lo..hi]);
    let ((cs1, sn1), (cs2, sn2)) = (r1, r2);
    for ((x0, x1), x2) in c0.iter_mut().zip(c1.iter_mut()).zip(c2.iter_mut()) {
        let (a0, a1) = (*x0, *x1);
        *x0 = cs1 * a0 + sn1 * a1;
        let b1 = -sn1 * a0 + cs1 * a1;
        let a2 = *x2;
        *x1 = cs2 * b1 + sn2 * a2;
        *x2 = -sn2 * b1 + cs2 * a2;
    }
}

#[cfg(test)]
mod tests {
    use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
    use nalgebra::{DMatrix, DVector};

    use super::Qp;
    use crate::inner::csc;

    /// Uniform draws in [−1, 1) from a 64-bit LCG (Knuth's MMIX constants) seeded with `state`.
    fn uniform(mut state: u64) -> impl FnMut() -> f64 {
        move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    /// Random feasible QPs (equalities, inequalities, degenerate rows) against clarabel, and the
    /// KKT conditions of the active-set solution itself.
    #[test]
    fn random_qps_match_clarabel_and_satisfy_kkt() {
        let mut rnd = uniform(987654321u64);
        let mut qp = Qp::default();
        let mut compared = 0;
        for case in 0..400 {
            let n = 2 + case % 14;
            let meq = case % 3;
            let m = meq + 1 + (case * 7) % 30;
            let f = DMatrix::from_fn(n, n, |_, _| rnd());
            let mut p = f.transpose() * &f + DMatrix::identity(n, n) * [1e-6, 1e-2, 1.0][case % 3];
            p = (&p + p.transpose()) * 0.5;
            let q = DVector::from_fn(n, |_, _| 10.0 * rnd());
            // Feasible by construction: a point x0 satisfies every row (some rows tight).
            let x0 = DVector::from_fn(n, |_, _| rnd());
            let mut a = DMatrix::from_fn(m, n, |_, _| rnd());
            if m > meq + 2 {
                // A duplicated row (degenerate) and a zero coefficient pattern.
                let row = a.row(meq).into_owned();
                a.set_row(meq + 1, &row);
                a[(m - 1, 0)] = 0.0;
            }
            let b = DVector::from_fn(m, |i, _| {
                let v = a.row(i).dot(&x0.transpose());
                if i < meq || i % 4 == 0 { v } else { v - rnd().abs() }
            });
            assert!(qp.solve(&p, &q, &a.transpose(), &b, meq), "case {case}: not solved");
            let x = qp.x.clone();
            let lam = qp.lambda.clone();
            let scale = 1.0 + q.amax() + x.amax();
            for i in 0..m {
                let s = a.row(i).dot(&x.transpose()) - b[i];
                if i < meq {
                    assert!(s.abs() < 1e-8 * scale, "case {case}: equality {i} residual {s}");
                } else {
                    assert!(s > -1e-8 * scale, "case {case}: row {i} violated by {s}");
                    assert!(lam[i] >= -1e-10, "case {case}: negative multiplier {}", lam[i]);
                    assert!((lam[i] * s).abs() < 1e-7 * scale * (1.0 + lam.amax()), "case {case}: complementarity {}", lam[i] * s);
                }
            }
            let stat = &p * &x + &q - a.transpose() * &lam;
            assert!(stat.amax() < 1e-7 * scale * (1.0 + lam.amax()), "case {case}: stationarity {}", stat.amax());
            // clarabel: A x + s = b, s in {0}^meq × R₊: rows −a x ≤ −b.
            let ac = -&a;
            let bc: Vec<f64> = b.iter().map(|v| -v).collect();
            let cones = [SupportedConeT::ZeroConeT(meq), SupportedConeT::NonnegativeConeT(m - meq)];
            let settings = DefaultSettingsBuilder::default().verbose(false).build().unwrap();
            let mut s = DefaultSolver::new(&csc(&p, true), q.as_slice(), &csc(&ac, false), &bc, &cones, settings).unwrap();
            s.solve();
            if matches!(s.solution.status, SolverStatus::Solved) {
                let xc = DVector::from_column_slice(&s.solution.x);
                let obj = |x: &DVector<f64>| 0.5 * x.dot(&(&p * x)) + q.dot(x);
                assert!((obj(&x) - obj(&xc)).abs() < 1e-6 * (1.0 + obj(&xc).abs()), "case {case}: {} vs clarabel {}", obj(&x), obj(&xc));
                compared += 1;
            }
        }
        assert!(compared > 350, "{compared}");
    }

    /// The QPs of the structured tests: case `case` of `P = diag(B, δ I)` (`δ` = 1e-9 for every
    /// fifth case; an off-diagonal coupling of the tail every seventh), rows dense in the `B`
    /// block plus one slack, single-entry bounds, sparse and dense rows: `(P, A, meq)`.
    fn structured_qp(case: usize, rnd: &mut impl FnMut() -> f64) -> (DMatrix<f64>, DMatrix<f64>, usize) {
        let nb = 1 + case % 9;
        let n = nb + [0, 1, 3, 8][case % 4];
        let meq = case % 3;
        let m = meq + 3 + (case * 5) % 40;
        let f = DMatrix::from_fn(nb, nb, |_, _| rnd());
        let mut p = DMatrix::zeros(n, n);
        p.view_mut((0, 0), (nb, nb)).copy_from(&(f.transpose() * &f + DMatrix::identity(nb, nb) * 1e-3));
        for i in nb..n {
            p[(i, i)] = if case.is_multiple_of(5) { 1e-9 } else { 0.5 + rnd().abs() };
        }
        if case.is_multiple_of(7) {
            // An off-diagonal coupling of the tail: an envelope that is not a block.
            p[(n - 1, 0)] = 0.1;
            p[(0, n - 1)] = 0.1;
            p[(n - 1, n - 1)] += 1.0;
        }
        let mut a = DMatrix::<f64>::zeros(m, n);
        for i in 0..m {
            match (i + case) % 4 {
                0 => a[(i, (i * 3) % n)] = if i % 2 == 0 { 1.0 } else { -1.0 },
                1 => {
                    for k in 0..nb {
                        a[(i, k)] = rnd();
                    }
                    a[(i, if n > nb { nb + i % (n - nb) } else { nb - 1 })] = 1.0;
                }
                2 => {
                    for k in 0..n {
                        if rnd() > 0.0 {
                            a[(i, k)] = rnd();
                        }
                    }
                }
                _ => {
                    for k in 0..n {
                        a[(i, k)] = rnd();
                    }
                }
            }
        }
        (p, a, meq)
    }

    /// The dense method without the structure (the previous implementation, kept as the
    /// oracle): `(x, λ, iterations, hint)`.
    #[allow(clippy::type_complexity)]
    fn dense_reference(
        p: &DMatrix<f64>,
        q: &DVector<f64>,
        at: &DMatrix<f64>,
        b: &DVector<f64>,
        meq: usize,
        hint: &[usize],
    ) -> Option<(DVector<f64>, DVector<f64>, usize, Vec<usize>)> {
        let (n, m) = (q.len(), at.ncols());
        let a = at.as_slice();
        let (mut j, mut l, mut r) = (vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n * n]);
        let (mut d, mut z, mut rv) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for c in 0..n {
            for rr in c..n {
                let mut v = p[(rr, c)];
                for k in 0..c {
                    v -= l[rr + k * n] * l[c + k * n];
                }
                if rr == c {
                    if !(v > 0.0 && v.is_finite()) {
                        return None;
                    }
                    l[c + c * n] = v.sqrt();
                } else {
                    l[rr + c * n] = v / l[c + c * n];
                }
            }
        }
        for c in 0..n {
            j[c + c * n] = 1.0 / l[c + c * n];
            for rr in (0..c).rev() {
                let mut v = 0.0;
                for k in rr + 1..=c {
                    v += l[k + rr * n] * j[k + c * n];
                }
                j[rr + c * n] = -v / l[rr + rr * n];
            }
        }
        for c in 0..n {
            d[c] = (0..n).map(|k| j[k + c * n] * q[k]).sum();
        }
        let mut x = vec![0.0; n];
        for c in 0..n {
            for k in 0..n {
                x[k] -= j[k + c * n] * d[c];
            }
        }
        let slack = |i: usize, x: &[f64]| {
            let (mut s, mut scale) = (-b[i], 1.0 + b[i].abs());
            for k in (0..n).filter(|&k| a[k + i * n] != 0.0) {
                let v = a[k + i * n] * x[k];
                s += v;
                scale += v.abs();
            }
            (s, scale)
        };
        let norms: Vec<f64> = (0..m).map(|i| (0..n).filter(|&k| a[k + i * n] != 0.0).map(|k| a[k + i * n] * a[k + i * n]).sum::<f64>().sqrt()).collect();
        let (mut active, mut sign, mut u, mut is_active) = (Vec::new(), Vec::new(), Vec::<f64>::new(), vec![false; m]);
        let (mut nact, mut iter, mut eq_done) = (0, 0, 0);
        loop {
            let (pi, sgn) = if eq_done < meq {
                eq_done += 1;
                (eq_done - 1, if slack(eq_done - 1, &x).0 > 0.0 { -1.0 } else { 1.0 })
            } else {
                let mut worst = hint.iter().copied().find(|&i| {
                    i >= meq && i < m && !is_active[i] && {
                        let (s, scale) = slack(i, &x);
                        s < -1e-11 * scale
                    }
                });
                if worst.is_none() {
                    let mut wv = 0.0;
                    for i in (meq..m).filter(|&i| !is_active[i]) {
                        let (s, scale) = slack(i, &x);
                        if s < -1e-11 * scale && s / norms[i].max(1e-300) < wv {
                            wv = s / norms[i].max(1e-300);
                            worst = Some(i);
                        }
                    }
                }
                match worst {
                    None => break,
                    Some(i) => (i, 1.0),
                }
            };
            let mut up = 0.0;
            loop {
                iter += 1;
                if iter > 10 * (m + n) + 20 {
                    return None;
                }
                let (mut dnorm2, mut d2norm2) = (0.0, 0.0);
                for c in 0..n {
                    let v = sgn * (0..n).filter(|&k| a[k + pi * n] != 0.0).map(|k| j[k + c * n] * a[k + pi * n]).sum::<f64>();
                    d[c] = v;
                    dnorm2 += v * v;
                    if c >= nact {
                        d2norm2 += v * v;
                    }
                }
                z.fill(0.0);
                for c in (nact..n).filter(|&c| d[c] != 0.0) {
                    for k in 0..n {
                        z[k] += j[k + c * n] * d[c];
                    }
                }
                for row in (0..nact).rev() {
                    let mut v = d[row];
                    for c in row + 1..nact {
                        v -= r[row + c * n] * rv[c];
                    }
                    rv[row] = v / r[row + row * n];
                }
                let (mut t1, mut drop) = (f64::INFINITY, None);
                for k in 0..nact {
                    if active[k] >= meq && rv[k] > 0.0 && u[k] / rv[k] < t1 {
                        t1 = u[k] / rv[k];
                        drop = Some(k);
                    }
                }
                let s = sgn * slack(pi, &x).0;
                let t2 = if dnorm2 > 0.0 && d2norm2 > 1e-24 * dnorm2 { -s / d2norm2 } else { f64::INFINITY };
                if t2.is_infinite() && t1.is_infinite() {
                    return None;
                }
                if t2 <= 0.0 && pi >= meq {
                    break;
                }
                let t = t1.min(t2);
                if t2.is_finite() {
                    for k in 0..n {
                        x[k] += t * z[k];
                    }
                }
                for k in 0..nact {
                    u[k] -= t * rv[k];
                }
                up += t;
                let rot = |j: &mut [f64], c0: usize, cs: f64, sn: f64| {
                    for k in 0..n {
                        let (a0, a1) = (j[k + c0 * n], j[k + (c0 + 1) * n]);
                        j[k + c0 * n] = cs * a0 + sn * a1;
                        j[k + (c0 + 1) * n] = -sn * a0 + cs * a1;
                    }
                };
                if t2 <= t1 {
                    for c in (nact + 1..n).rev() {
                        if d[c] != 0.0 {
                            let (cs, sn, h) = super::givens(d[c - 1], d[c]);
                            d[c - 1] = h;
                            d[c] = 0.0;
                            rot(&mut j, c - 1, cs, sn);
                        }
                    }
                    for row in 0..=nact {
                        r[row + nact * n] = d[row];
                    }
                    active.push(pi);
                    sign.push(sgn);
                    u.push(up);
                    is_active[pi] = true;
                    nact += 1;
                    break;
                }
                let k = drop?;
                is_active[active[k]] = false;
                active.remove(k);
                sign.remove(k);
                u.remove(k);
                for c in k..nact - 1 {
                    for row in 0..n {
                        r[row + c * n] = r[row + (c + 1) * n];
                    }
                }
                for row in 0..n {
                    r[row + (nact - 1) * n] = 0.0;
                }
                for c in k..nact - 1 {
                    if r[c + 1 + c * n] != 0.0 {
                        let (cs, sn, _) = super::givens(r[c + c * n], r[c + 1 + c * n]);
                        for cc in c..nact - 1 {
                            let (a0, a1) = (r[c + cc * n], r[c + 1 + cc * n]);
                            r[c + cc * n] = cs * a0 + sn * a1;
                            r[c + 1 + cc * n] = -sn * a0 + cs * a1;
                        }
                        r[c + 1 + c * n] = 0.0;
                        rot(&mut j, c, cs, sn);
                    }
                }
                nact -= 1;
            }
        }
        let mut lambda = DVector::zeros(m);
        for (k, &i) in active.iter().enumerate() {
            lambda[i] = sign[k] * u[k];
        }
        Some((DVector::from_vec(x), lambda, iter, active.into_iter().filter(|&i| i >= meq).collect()))
    }

    /// The structured solver against the dense method on QPs shaped like the SQP's
    /// (`P = diag(B, δ I)`, rows dense in the `B` block plus one slack, single-entry bounds,
    /// fully dense rows and matrices too), each warm-started from the previous one's active set:
    /// the same `x`, `λ`, iterations and active set, bit for bit but for the signs of zeros.
    #[test]
    fn structured_solver_matches_the_dense_method() {
        let mut rnd = uniform(123456789u64);
        let mut qp = Qp::default();
        let (mut solved, mut hinted, mut drops) = (0, 0, 0);
        for case in 0..300 {
            let (p, a, meq) = structured_qp(case, &mut rnd);
            let (n, m) = (p.nrows(), a.nrows());
            let x0 = DVector::from_fn(n, |_, _| rnd());
            let mut hint = Vec::new();
            for sweep in 0..3 {
                let q = DVector::from_fn(n, |_, _| 10.0 * rnd());
                let b = DVector::from_fn(m, |i, _| {
                    let v = a.row(i).dot(&x0.transpose());
                    if i < meq || (i + sweep) % 4 == 0 { v } else { v - rnd().abs() }
                });
                let reference = dense_reference(&p, &q, &a.transpose(), &b, meq, &hint);
                hinted += usize::from(!hint.is_empty());
                let ok = qp.solve_from(&p, &q, &a.transpose(), &b, meq, &mut hint);
                assert_eq!(ok, reference.is_some(), "case {case} sweep {sweep}");
                let Some((x, lambda, iterations, active)) = reference else { continue };
                solved += 1;
                drops += iterations - active.len() - meq;
                assert_eq!(qp.iterations, iterations, "case {case} sweep {sweep}");
                assert_eq!(hint, active, "case {case} sweep {sweep}");
                assert_eq!(qp.x, x, "case {case} sweep {sweep}");
                assert_eq!(qp.lambda, lambda, "case {case} sweep {sweep}");
            }
        }
        assert!(solved > 800 && hinted > 500 && drops > 100, "{solved} {hinted} {drops}");
    }

    /// [`Qp::solve_hinted`] on the QPs of `structured_solver_matches_the_dense_method`, hinted
    /// with the previous QP's active set (a guess, sometimes wrong) and with the QP's own (the
    /// right one): the same solution as the cold dual method to rounding, and the direct solve
    /// taken for most right guesses.
    #[test]
    fn hinted_active_set_gives_the_dual_methods_solution() {
        hinted_matches_the_dual_method(false);
    }

    /// The same with the tail variables declared slacks ([`Qp::set_slacks`]): the direct solve
    /// eliminates those with a pivot row (`crate::eqp`'s `eliminate`; the rows with one slack
    /// entry), the rest as before (the coupled tail of every seventh case is refused there and
    /// solved by the plain method).
    #[test]
    fn hinted_active_set_with_slacks_eliminated_gives_the_dual_methods_solution() {
        hinted_matches_the_dual_method(true);
    }

    fn hinted_matches_the_dual_method(slacks: bool) {
        let mut rnd = uniform(987654321u64);
        let (mut qp, mut cold) = (Qp::default(), Qp::default());
        let (mut solved, mut direct, mut right, mut right_direct) = (0, 0, 0, 0);
        for case in 0..300 {
            let (p, a, meq) = structured_qp(case, &mut rnd);
            let (n, m) = (p.nrows(), a.nrows());
            qp.set_slacks(if slacks { 1 + case % 9..n } else { 0..0 });
            let x0 = DVector::from_fn(n, |_, _| rnd());
            let mut hint = Vec::new();
            for sweep in 0..4 {
                let q = DVector::from_fn(n, |_, _| 10.0 * rnd());
                let b = DVector::from_fn(m, |i, _| {
                    let v = a.row(i).dot(&x0.transpose());
                    if i < meq || (i + sweep) % 4 == 0 { v } else { v - 0.1 * rnd().abs() }
                });
                let at = a.transpose();
                let ok_cold = cold.solve(&p, &q, &at, &b, meq);
                solved += usize::from(ok_cold);
                let tol = |x: &DVector<f64>| 1e-7 * (1.0 + x.amax());
                for with_own in [false, true] {
                    let mut h = if with_own { cold.hint.clone() } else { hint.clone() };
                    if with_own && !ok_cold {
                        continue;
                    }
                    right += usize::from(with_own);
                    let ok = qp.solve_hinted(&p, &q, &at, &b, meq, &mut h);
                    // Where the direct solve declined, this is `solve_from` (its own test above).
                    if !ok || qp.iterations > 0 {
                        continue;
                    }
                    assert!(ok_cold, "case {case} sweep {sweep} own {with_own}: solved directly, not by the dual method");
                    direct += 1;
                    right_direct += usize::from(with_own);
                    // Where `P` has 1e-9 entries the dual method starts at `−P⁻¹q` (≈ 1e10) and ends
                    // up to ~2e-6 off its active rows, so below the true minimum by up to λ times
                    // that: no yardstick there. The KKT conditions below, checked tightly where
                    // the direct solve answered, pin the solution (the QP is strictly convex).
                    if !case.is_multiple_of(5) {
                        let dx = (&qp.x - &cold.x).amax();
                        assert!(dx <= tol(&cold.x), "case {case} sweep {sweep} own {with_own}: x off by {dx:e}");
                    }
                    // λ is unique only where the active rows are independent (these QPs have
                    // degenerate vertices by construction): the KKT conditions instead.
                    let l = &qp.lambda;
                    let stat = (&p * &qp.x + &q - &at * l).amax();
                    let scale = 1.0 + q.amax() + l.amax() + p.amax() * qp.x.amax();
                    assert!(stat <= 1e-12 * scale, "case {case} sweep {sweep} own {with_own}: P x + q − A λ = {stat:e} (scale {scale:e})");
                    // (Relative to `|x|`: a 1e-9 curvature with nothing pinning the variable leaves
                    // it at ~1e10.)
                    let ktol = 1e-9 * (1.0 + qp.x.amax());
                    for i in 0..m {
                        let slack = at.column(i).dot(&qp.x) - b[i];
                        let ok = if i < meq { slack.abs() <= ktol } else { l[i] >= 0.0 && slack >= -ktol && (l[i] * slack).abs() <= 1e2 * ktol };
                        assert!(ok, "case {case} sweep {sweep} own {with_own}: row {i} λ {} slack {slack:e}", l[i]);
                    }
                    if !with_own {
                        hint = h;
                    }
                }
            }
        }
        assert!(solved > 1000 && direct > 300 && right_direct * 10 > right * 8, "{solved} {direct} {right} {right_direct}");
    }

    /// An indefinite `P` whose reduced Hessian on the hinted set is positive: `x = 0` satisfies
    /// the KKT conditions there but is no minimum (`−x₀²` is unbounded along `x₀ ≥ 0`). The
    /// direct solve must refuse it, as the dual method does.
    #[test]
    fn hinted_solve_refuses_an_indefinite_p() {
        let p = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, 1.0]);
        let q = DVector::zeros(2);
        let a = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
        let b = DVector::from_column_slice(&[0.0]);
        let mut hint = vec![0];
        assert!(!Qp::default().solve_hinted(&p, &q, &a.transpose(), &b, 0, &mut hint));
    }

    #[test]
    fn infeasible_constraints_are_reported() {
        let p = DMatrix::identity(2, 2);
        let q = DVector::zeros(2);
        // x₀ ≥ 1 and −x₀ ≥ 0.
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, -1.0, 0.0]);
        let b = DVector::from_column_slice(&[1.0, 0.0]);
        assert!(!Qp::default().solve(&p, &q, &a.transpose(), &b, 0));
    }

    /// A cold [`Qp::solve_hinted`] ends on the active set it found: on the structured QPs with
    /// 1e-9 curvature, where the dual method alone ends up to ~1e-6 off its active rows, the
    /// active rows hold to 1e-12 relative (and never worse than the dual method's); so does
    /// [`Qp::solve_exact`] from another QP's active set, with the cold solve's value.
    #[test]
    fn cold_solves_land_on_their_active_rows() {
        let mut rnd = uniform(555u64);
        let (mut qp, mut dual, mut warm) = (Qp::default(), Qp::default(), Qp::default());
        let (mut solved, mut off_before, mut on_after, mut warm_dual) = (0, 0, 0, 0);
        // The largest |aᵢᵀx − bᵢ| over the rows with λᵢ ≠ 0 (and the equalities), relative.
        let off = |x: &DVector<f64>, lambda: &DVector<f64>, at: &DMatrix<f64>, b: &DVector<f64>, meq: usize| {
            (0..b.len())
                .filter(|&i| i < meq || lambda[i] != 0.0)
                .map(|i| (at.column(i).dot(x) - b[i]).abs() / (1.0 + b[i].abs() + x.amax()))
                .fold(0.0, f64::max)
        };
        for case in (0..300).filter(|c| c % 5 == 0) {
            let (p, a, meq) = structured_qp(case, &mut rnd);
            let (n, m) = (p.nrows(), a.nrows());
            let x0 = DVector::from_fn(n, |_, _| rnd());
            let q = DVector::from_fn(n, |_, _| 10.0 * rnd());
            let b = DVector::from_fn(m, |i, _| {
                let v = a.row(i).dot(&x0.transpose());
                if i < meq || i % 4 == 0 { v } else { v - rnd().abs() }
            });
            let at = a.transpose();
            if !dual.solve(&p, &q, &at, &b, meq) {
                continue;
            }
            let mut hint = Vec::new();
            assert!(qp.solve_hinted(&p, &q, &at, &b, meq, &mut hint), "case {case}");
            solved += 1;
            let (before, after) = (off(&dual.x, &dual.lambda, &at, &b, meq), off(&qp.x, &qp.lambda, &at, &b, meq));
            assert!(after <= before.max(1e-12), "case {case}: {after:e} off its active rows, the dual method {before:e}");
            off_before += usize::from(before > 1e-10);
            on_after += usize::from(after <= 1e-12);
            // [`Qp::solve_exact`] warm-started from the active set of a perturbed QP (often the
            // wrong one, so the dual method runs from it): the cold solve's answer, on its rows.
            let q_near = DVector::from_fn(n, |i, _| q[i] + 5.0 * rnd());
            let mut near_hint = Vec::new();
            if warm.solve_hinted(&p, &q_near, &at, &b, meq, &mut near_hint) {
                assert!(warm.solve_exact(&p, &q, &at, &b, meq, &mut near_hint), "case {case}");
                warm_dual += usize::from(warm.iterations > 0);
                // The value, not `x`: along the 1e-9-curvature variables a KKT test at rounding
                // level leaves `x` free by rounding / 1e-9 (1e-7 seen), the value by far less.
                let value = |x: &DVector<f64>| 0.5 * x.dot(&(&p * x)) + q.dot(x);
                let (vw, vc) = (value(&warm.x), value(&qp.x));
                let warm_off = off(&warm.x, &warm.lambda, &at, &b, meq);
                assert!(
                    (vw - vc).abs() <= 1e-10 * (1.0 + vc.abs()) && warm_off <= after.max(1e-12),
                    "case {case}: warm exact value {vw:e} against the cold {vc:e}, {warm_off:e} off its rows"
                );
            }
        }
        assert!(solved > 40 && off_before > 5 && on_after * 10 >= solved * 9, "{solved} {off_before} {on_after}");
        assert!(warm_dual > 10, "the warm dual method ran {warm_dual} times");
    }
}
