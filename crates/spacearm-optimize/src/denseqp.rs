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

use nalgebra::{DMatrix, DVector};

/// The reusable factorization storage of [`Qp::solve`].
#[derive(Debug, Clone, Default)]
pub(crate) struct Qp {
    /// `J` (n × n, column-major).
    j: Vec<f64>,
    /// `R` (n × n, column-major, upper triangular in its first `nact` columns).
    r: Vec<f64>,
    d: Vec<f64>,
    z: Vec<f64>,
    rv: Vec<f64>,
    /// The nonzeros of each constraint: `idx[start[i]..start[i + 1]]`.
    idx: Vec<usize>,
    start: Vec<usize>,
    norms: Vec<f64>,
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
}

/// `(cos, sin, h)` of the rotation taking `(x0, x1)` to `(h, 0)`.
#[inline]
fn givens(x0: f64, x1: f64) -> (f64, f64, f64) {
    let h = (x0 * x0 + x1 * x1).sqrt();
    (x0 / h, x1 / h, h)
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
        debug_assert_eq!(at.nrows(), n);
        debug_assert_eq!(p.shape(), (n, n));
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
        self.idx.clear();
        self.start.clear();
        let a = at.as_slice();
        for i in 0..m {
            self.start.push(self.idx.len());
            let col = &a[i * n..(i + 1) * n];
            self.idx.extend((0..n).filter(|&k| col[k] != 0.0));
        }
        self.start.push(self.idx.len());
        // P = L Lᵀ (into `r`, lower), then J = L⁻ᵀ (upper triangular).
        let (l, j) = (&mut self.r, &mut self.j);
        for c in 0..n {
            for r in c..n {
                let mut v = p[(r, c)];
                for k in 0..c {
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
        // Lᵀ J = I: column c of J by back substitution.
        for c in 0..n {
            j[c + c * n] = 1.0 / l[c + c * n];
            for r in (0..c).rev() {
                let mut v = 0.0;
                for k in r + 1..=c {
                    v += l[k + r * n] * j[k + c * n];
                }
                j[r + c * n] = -v / l[r + r * n];
            }
        }
        self.r.fill(0.0);
        // x = −P⁻¹ q = −J Jᵀ q.
        for c in 0..n {
            let col = &self.j[c * n..(c + 1) * n];
            self.d[c] = (0..n).map(|k| col[k] * q[k]).sum();
        }
        self.x.fill(0.0);
        for c in 0..n {
            let dc = self.d[c];
            for k in 0..n {
                self.x[k] -= self.j[k + c * n] * dc;
            }
        }
        let mut nact = 0usize;
        let max_iter = 10 * (m + n) + 20;
        let mut iter = 0;
        let mut eq_done = 0usize;
        let x = self.x.as_mut_slice();
        let slack = |i: usize, x: &[f64]| -> (f64, f64) {
            let (mut s, mut scale) = (-b[i], 1.0 + b[i].abs());
            for &k in &self.idx[self.start[i]..self.start[i + 1]] {
                let v = a[k + i * n] * x[k];
                s += v;
                scale += v.abs();
            }
            (s, scale)
        };
        self.norms.clear();
        for i in 0..m {
            let v: f64 = self.idx[self.start[i]..self.start[i + 1]].iter().map(|&k| a[k + i * n] * a[k + i * n]).sum();
            self.norms.push(v.sqrt());
        }
        let norms = &self.norms;
        let (j, r, d, z, rv) = (&mut self.j, &mut self.r, &mut self.d, &mut self.z, &mut self.rv);
        let (active, sign, u, is_active) = (&mut self.active, &mut self.sign, &mut self.u, &mut self.is_active);
        loop {
            // The constraint to add: the next equality, else the first hinted inequality still
            // violated, else the most violated inequality.
            let (pi, sgn) = if eq_done < meq {
                let i = eq_done;
                eq_done += 1;
                (i, if slack(i, x).0 > 0.0 { -1.0 } else { 1.0 })
            } else {
                let mut worst = None;
                let mut wv = 0.0;
                for &i in &self.hint {
                    if i >= meq && i < m && !is_active[i] {
                        let (s, scale) = slack(i, x);
                        if s < -1e-11 * scale {
                            worst = Some(i);
                            break;
                        }
                    }
                }
                if worst.is_none() {
                    for i in meq..m {
                        if is_active[i] {
                            continue;
                        }
                        let (s, scale) = slack(i, x);
                        if s < -1e-11 * scale {
                            let v = s / norms[i].max(1e-300);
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
            let nz = &self.idx[self.start[pi]..self.start[pi + 1]];
            let mut up = 0.0;
            loop {
                iter += 1;
                if iter > max_iter {
                    return false;
                }
                // d = Jᵀ n, z = J₂ d₂, r = R⁻¹ d₁.
                let (mut dnorm2, mut d2norm2) = (0.0, 0.0);
                let api = &a[pi * n..(pi + 1) * n];
                for c in 0..n {
                    let col = &j[c * n..(c + 1) * n];
                    let v = sgn * nz.iter().map(|&k| col[k] * api[k]).sum::<f64>();
                    d[c] = v;
                    dnorm2 += v * v;
                    if c >= nact {
                        d2norm2 += v * v;
                    }
                }
                z.fill(0.0);
                for (col, &dc) in j.chunks_exact(n).zip(d.iter()).skip(nact) {
                    if dc != 0.0 {
                        for (z, c) in z.iter_mut().zip(col) {
                            *z += c * dc;
                        }
                    }
                }
                for row in (0..nact).rev() {
                    let mut v = d[row];
                    for c in row + 1..nact {
                        v -= r[row + c * n] * rv[c];
                    }
                    rv[row] = v / r[row + row * n];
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
                let s = sgn * slack(pi, x).0;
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
                    for (x, z) in x.iter_mut().zip(z.iter()) {
                        *x += t * z;
                    }
                }
                for k in 0..nact {
                    u[k] -= t * rv[k];
                }
                up += t;
                if t2 <= t1 {
                    // Add the constraint: rotate d₂ onto its first entry.
                    for c in (nact + 1..n).rev() {
                        let (x0, x1) = (d[c - 1], d[c]);
                        if x1 == 0.0 {
                            continue;
                        }
                        let (cs, sn, h) = givens(x0, x1);
                        d[c - 1] = h;
                        d[c] = 0.0;
                        let (left, right) = j.split_at_mut(c * n);
                        rotate_pair(&mut left[(c - 1) * n..], &mut right[..n], cs, sn);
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
                // Drop the blocking constraint and retry the step toward the same one.
                let Some(k) = drop else { return false };
                is_active[active[k]] = false;
                active.remove(k);
                sign.remove(k);
                u.remove(k);
                drop_column(r, j, k, nact, n);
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

/// Columns `(c0, c1)` of `J` ← `(cs c0 + sn c1, −sn c0 + cs c1)` over the shorter length (the
/// plane rotation of [`givens`]; zipped, so the loop has no bounds checks and vectorizes).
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
fn drop_column(r: &mut [f64], j: &mut [f64], k: usize, nact: usize, n: usize) {
    for c in k..nact - 1 {
        for row in 0..n {
            r[row + c * n] = r[row + (c + 1) * n];
        }
    }
    for row in 0..n {
        r[row + (nact - 1) * n] = 0.0;
    }
    for c in k..nact - 1 {
        let (x0, x1) = (r[c + c * n], r[c + 1 + c * n]);
        if x1 == 0.0 {
            continue;
        }
        let (cs, sn, _) = givens(x0, x1);
        for cc in c..nact - 1 {
            let (a0, a1) = (r[c + cc * n], r[c + 1 + cc * n]);
            r[c + cc * n] = cs * a0 + sn * a1;
            r[c + 1 + cc * n] = -sn * a0 + cs * a1;
        }
        r[c + 1 + c * n] = 0.0;
        let (left, right) = j.split_at_mut((c + 1) * n);
        rotate_pair(&mut left[c * n..], &mut right[..n], cs, sn);
    }
}

#[cfg(test)]
mod tests {
    use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
    use nalgebra::{DMatrix, DVector};

    use super::Qp;
    use crate::inner::csc;

    /// Random feasible QPs (equalities, inequalities, degenerate rows) against clarabel, and the
    /// KKT conditions of the active-set solution itself.
    #[test]
    fn random_qps_match_clarabel_and_satisfy_kkt() {
        let mut state = 987654321u64;
        let mut rnd = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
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

    #[test]
    fn infeasible_constraints_are_reported() {
        let p = DMatrix::identity(2, 2);
        let q = DVector::zeros(2);
        // x₀ ≥ 1 and −x₀ ≥ 0.
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, -1.0, 0.0]);
        let b = DVector::from_column_slice(&[1.0, 0.0]);
        assert!(!Qp::default().solve(&p, &q, &a.transpose(), &b, 0));
    }
}
