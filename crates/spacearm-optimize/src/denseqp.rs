//! A small dense strictly convex QP
//!
//! ```text
//! min ½ xᵀP x + qᵀx   s.t.   aᵢᵀx = bᵢ (i < meq),   aᵢᵀx ≥ bᵢ (i ≥ meq)
//! ```
//!
//! solved exactly by the dual active-set method of Goldfarb and Idnani (*Math. Programming* 27,
//! 1983; the `J = L⁻ᵀ Q`, `R` factorization of Powell's implementation): start at the
//! unconstrained minimum, add the most violated constraint, take the full primal step or a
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
    j: DMatrix<f64>,
    r: DMatrix<f64>,
    d: DVector<f64>,
    z: DVector<f64>,
    rv: DVector<f64>,
    active: Vec<usize>,
    sign: Vec<f64>,
    u: Vec<f64>,
    /// The solution.
    pub(crate) x: DVector<f64>,
    /// The multipliers, one per row (`≥ 0` for the inequalities): `P x + q = Σ λᵢ aᵢ`.
    pub(crate) lambda: DVector<f64>,
}

impl Qp {
    /// Solves the QP with `a` (`m × n`, one constraint per row) and `b`, the first `meq` rows
    /// equalities. `false` if `P` is not positive definite, the constraints are infeasible (or
    /// numerically so), or the iteration limit is hit; the solution is then undefined.
    pub(crate) fn solve(&mut self, p: &DMatrix<f64>, q: &DVector<f64>, a: &DMatrix<f64>, b: &DVector<f64>, meq: usize) -> bool {
        let n = q.len();
        let m = a.nrows();
        debug_assert_eq!(a.ncols(), n);
        debug_assert_eq!(p.shape(), (n, n));
        if self.j.shape() != (n, n) {
            self.j = DMatrix::zeros(n, n);
            self.r = DMatrix::zeros(n, n);
            self.d = DVector::zeros(n);
            self.z = DVector::zeros(n);
            self.rv = DVector::zeros(n);
            self.x = DVector::zeros(n);
        }
        if self.lambda.len() != m {
            self.lambda = DVector::zeros(m);
        }
        self.active.clear();
        self.sign.clear();
        self.u.clear();
        // J = L⁻ᵀ (P = L Lᵀ), by an in-place Cholesky into `r` and a triangular inverse.
        let l = &mut self.r;
        l.copy_from(p);
        for c in 0..n {
            let mut s = l[(c, c)];
            for k in 0..c {
                s -= l[(c, k)] * l[(c, k)];
            }
            if !(s > 0.0 && s.is_finite()) {
                return false;
            }
            let s = s.sqrt();
            l[(c, c)] = s;
            for r in c + 1..n {
                let mut v = l[(r, c)];
                for k in 0..c {
                    v -= l[(r, k)] * l[(c, k)];
                }
                l[(r, c)] = v / s;
            }
        }
        // Lᵀ J = I with J upper triangular: column by column, back substitution.
        let j = &mut self.j;
        j.fill(0.0);
        for c in 0..n {
            j[(c, c)] = 1.0 / l[(c, c)];
            for r in (0..c).rev() {
                let mut v = 0.0;
                for k in r + 1..=c {
                    v += l[(k, r)] * j[(k, c)];
                }
                j[(r, c)] = -v / l[(r, r)];
            }
        }
        self.r.fill(0.0);
        // x = −P⁻¹ q = −J Jᵀ q.
        let jq = j.tr_mul(q);
        self.x.copy_from(&(-(&*j * jq)));
        let mut nact = 0usize;
        let max_iter = 10 * (m + n) + 20;
        let mut iter = 0;
        let mut eq_done = 0usize;
        loop {
            // The constraint to add: the next equality, else the most violated inequality.
            let (pi, sgn) = if eq_done < meq {
                let i = eq_done;
                eq_done += 1;
                let s = a.row(i).dot(&self.x.transpose()) - b[i];
                (i, if s > 0.0 { -1.0 } else { 1.0 })
            } else {
                let mut worst = None;
                let mut wv = 0.0;
                for i in meq..m {
                    if self.active.contains(&i) {
                        continue;
                    }
                    let row = a.row(i);
                    let mut s = -b[i];
                    let mut scale = 1.0 + b[i].abs();
                    let mut norm = 0.0;
                    for k in 0..n {
                        let v = row[k] * self.x[k];
                        s += v;
                        scale += v.abs();
                        norm += row[k] * row[k];
                    }
                    if s < -1e-11 * scale {
                        let v = s / norm.sqrt().max(1e-300);
                        if v < wv {
                            wv = v;
                            worst = Some(i);
                        }
                    }
                }
                match worst {
                    None => break,
                    Some(i) => (i, 1.0),
                }
            };
            let is_eq = pi < meq;
            let mut up = 0.0;
            loop {
                iter += 1;
                if iter > max_iter {
                    return false;
                }
                // d = Jᵀ n, z = J₂ d₂, r = R⁻¹ d₁.
                for c in 0..n {
                    // J is not triangular after rotations: the full product.
                    let mut v = 0.0;
                    for k in 0..n {
                        v += self.j[(k, c)] * a[(pi, k)];
                    }
                    self.d[c] = sgn * v;
                }
                let mut dnorm2 = 0.0;
                let mut d2norm2 = 0.0;
                for c in 0..n {
                    dnorm2 += self.d[c] * self.d[c];
                    if c >= nact {
                        d2norm2 += self.d[c] * self.d[c];
                    }
                }
                self.z.fill(0.0);
                for c in nact..n {
                    let dc = self.d[c];
                    if dc != 0.0 {
                        for k in 0..n {
                            self.z[k] += self.j[(k, c)] * dc;
                        }
                    }
                }
                for r in (0..nact).rev() {
                    let mut v = self.d[r];
                    for c in r + 1..nact {
                        v -= self.r[(r, c)] * self.rv[c];
                    }
                    self.rv[r] = v / self.r[(r, r)];
                }
                // Partial (dual) step: the first active inequality whose multiplier reaches 0.
                let mut t1 = f64::INFINITY;
                let mut drop = None;
                for k in 0..nact {
                    if self.active[k] >= meq && self.rv[k] > 0.0 {
                        let t = self.u[k] / self.rv[k];
                        if t < t1 {
                            t1 = t;
                            drop = Some(k);
                        }
                    }
                }
                // Full (primal) step: the constraint satisfied.
                let s = sgn * (a.row(pi).dot(&self.x.transpose()) - b[pi]);
                let t2 = if d2norm2 > 1e-24 * dnorm2 && dnorm2 > 0.0 { -s / d2norm2 } else { f64::INFINITY };
                if t2.is_infinite() && t1.is_infinite() {
                    return false;
                }
                if t2 <= 0.0 && !is_eq {
                    // Already satisfied (rounding): nothing to add.
                    break;
                }
                let t = t1.min(t2);
                if t2.is_finite() {
                    for k in 0..n {
                        self.x[k] += t * self.z[k];
                    }
                }
                for k in 0..nact {
                    self.u[k] -= t * self.rv[k];
                }
                up += t;
                if t2 <= t1 {
                    // Add the constraint: rotate d₂ onto its first entry.
                    for c in (nact + 1..n).rev() {
                        let (x0, x1) = (self.d[c - 1], self.d[c]);
                        if x1 == 0.0 {
                            continue;
                        }
                        let h = x0.hypot(x1);
                        let (cs, sn) = (x0 / h, x1 / h);
                        self.d[c - 1] = h;
                        self.d[c] = 0.0;
                        for k in 0..n {
                            let (a0, a1) = (self.j[(k, c - 1)], self.j[(k, c)]);
                            self.j[(k, c - 1)] = cs * a0 + sn * a1;
                            self.j[(k, c)] = -sn * a0 + cs * a1;
                        }
                    }
                    for r in 0..=nact {
                        self.r[(r, nact)] = self.d[r];
                    }
                    self.active.push(pi);
                    self.sign.push(sgn);
                    self.u.push(up);
                    nact += 1;
                    break;
                }
                // Drop the blocking constraint and retry the step toward the same one.
                let Some(k) = drop else { return false };
                self.drop_active(k, nact, n);
                nact -= 1;
            }
        }
        self.lambda.fill(0.0);
        for (k, &i) in self.active.iter().enumerate() {
            self.lambda[i] = self.sign[k] * self.u[k];
        }
        true
    }

    /// Removes the `k`-th active constraint: its column leaves `R`, Givens rotations restore the
    /// triangle and turn `J` alike.
    fn drop_active(&mut self, k: usize, nact: usize, n: usize) {
        self.active.remove(k);
        self.sign.remove(k);
        self.u.remove(k);
        for c in k..nact - 1 {
            for r in 0..n {
                self.r[(r, c)] = self.r[(r, c + 1)];
            }
        }
        for r in 0..n {
            self.r[(r, nact - 1)] = 0.0;
        }
        for c in k..nact - 1 {
            let (x0, x1) = (self.r[(c, c)], self.r[(c + 1, c)]);
            if x1 == 0.0 {
                continue;
            }
            let h = x0.hypot(x1);
            let (cs, sn) = (x0 / h, x1 / h);
            for cc in c..nact - 1 {
                let (a0, a1) = (self.r[(c, cc)], self.r[(c + 1, cc)]);
                self.r[(c, cc)] = cs * a0 + sn * a1;
                self.r[(c + 1, cc)] = -sn * a0 + cs * a1;
            }
            self.r[(c + 1, c)] = 0.0;
            for r in 0..n {
                let (a0, a1) = (self.j[(r, c)], self.j[(r, c + 1)]);
                self.j[(r, c)] = cs * a0 + sn * a1;
                self.j[(r, c + 1)] = -sn * a0 + cs * a1;
            }
        }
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
            assert!(qp.solve(&p, &q, &a, &b, meq), "case {case}: not solved");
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
        assert!(!Qp::default().solve(&p, &q, &a, &b, 0));
    }
}
