//! The direct QP of [`super`] with the ℓ₁ subproblems' slack variables eliminated
//! ([`Eqp::set_slacks`]): the same working set and KKT test, a smaller null-space solve.

use nalgebra::{DMatrix, DVector};

use super::{Eqp, Outcome};

impl Eqp {
    /// [`Eqp::try_rows`] with the slacks ([`Eqp::set_slacks`]) eliminated: each slack `tᵢ` with
    /// an active row `r` that holds no other slack (its pivot, the first such in `W`) is
    /// `tᵢ = (b_r − c_rᵀ w)/α_r` (`α_r` its coefficient, `c_r` the row on the other variables
    /// `w`). The other rows of `W` that hold `tᵢ` become rows on `w` (`c − (a_tᵢ/α_r) c_r`), and
    /// with `P` diagonal on the slacks (`δᵢ`) the objective on `w` has
    ///
    /// ```text
    /// P̃ = P_ww + Σ δᵢ γᵢγᵢᵀ,   q̃ = q_w − Σ (δᵢ βᵢ + q_tᵢ) γᵢ,   (βᵢ, γᵢ) = (b_r, c_r)/α_r.
    /// ```
    ///
    /// The reduced QP's multipliers are the full ones of the rows kept, and stationarity in
    /// `tᵢ` gives the pivot's: `λ_r = (δᵢ tᵢ + q_tᵢ − Σ_{r' ≠ r} λ_{r'} a_{r',tᵢ})/α_r`. Then the
    /// same KKT test on the full QP ([`Eqp::kkt`]). `None` (the plain method decides) without
    /// slacks, or where no slack has a pivot.
    pub(super) fn try_eliminated(&mut self, p: &DMatrix<f64>, q: &DVector<f64>, at: &DMatrix<f64>, b: &DVector<f64>, meq: usize) -> Option<Outcome> {
        let n = q.len();
        let (s0, s1) = (self.slacks.start, self.slacks.end);
        if s0 >= s1 || s1 > n {
            return None;
        }
        let (a, ps, q) = (at.as_slice(), p.as_slice(), q.as_slice());
        let nw = self.rows.len();
        // Pivots: per slack the first row of W holding it and no other slack.
        self.pivot.clear();
        self.pivot.resize(s1 - s0, None);
        self.is_pivot.clear();
        self.is_pivot.resize(nw, false);
        let mut any = false;
        for k in 0..nw {
            let c = &a[self.rows[k] * n..][s0..s1];
            let mut only = None;
            let mut count = 0;
            for (j, &v) in c.iter().enumerate() {
                if v != 0.0 {
                    count += 1;
                    only = Some(j);
                }
            }
            if let (1, Some(j)) = (count, only)
                && self.pivot[j].is_none()
            {
                self.pivot[j] = Some(k);
                self.is_pivot[k] = true;
                any = true;
            }
        }
        if !any {
            return None;
        }
        // `P` diagonal on the eliminated slacks.
        for (j, piv) in self.pivot.iter().enumerate() {
            let v = s0 + j;
            if piv.is_some() {
                let c = &ps[v * n..(v + 1) * n];
                if c[..v].iter().chain(&c[v + 1..]).any(|&x| x != 0.0) {
                    return None;
                }
            }
        }
        self.kept.clear();
        for v in 0..n {
            if !(s0..s1).contains(&v) || self.pivot[v - s0].is_none() {
                self.kept.push(v);
            }
        }
        let nk = self.kept.len();
        let kept = &self.kept;
        // P̃, q̃ on the kept variables.
        self.rp.clear();
        self.rp.resize(nk * nk, 0.0);
        self.rq.clear();
        self.rq.resize(nk, 0.0);
        for (ci, &c) in kept.iter().enumerate() {
            let (src, dst) = (&ps[c * n..(c + 1) * n], &mut self.rp[ci * nk..(ci + 1) * nk]);
            for (d, &r) in dst.iter_mut().zip(kept) {
                *d = src[r];
            }
            self.rq[ci] = q[c];
        }
        self.gamma.clear();
        self.gamma.resize(nk, 0.0);
        for (j, piv) in self.pivot.iter().enumerate() {
            let Some(k) = *piv else { continue };
            let v = s0 + j;
            let cr = &a[self.rows[k] * n..(self.rows[k] + 1) * n];
            let (alpha, delta) = (cr[v], ps[v * n + v]);
            let w = delta * (b[self.rows[k]] / alpha) + q[v];
            // γ = c_r/α on the kept variables.
            for (g, &c) in self.gamma.iter_mut().zip(kept) {
                *g = cr[c] / alpha;
            }
            for ci in 0..nk {
                let gc = self.gamma[ci];
                if gc == 0.0 {
                    continue;
                }
                self.rq[ci] -= w * gc;
                let dg = delta * gc;
                for (x, &gr) in self.rp[ci * nk..(ci + 1) * nk].iter_mut().zip(&self.gamma) {
                    *x += dg * gr;
                }
            }
        }
        // The rows of W but the pivots, on the kept variables, into `self.qr` (the columns of
        // the reduced `A_W`), and their right-hand sides.
        self.qr.clear();
        self.rb.clear();
        for k in 0..nw {
            if self.is_pivot[k] {
                continue;
            }
            let i = self.rows[k];
            let ci = &a[i * n..(i + 1) * n];
            let start = self.qr.len();
            self.qr.extend(kept.iter().map(|&v| ci[v]));
            let mut bi = b[i];
            for (j, piv) in self.pivot.iter().enumerate() {
                let v = s0 + j;
                let Some(kp) = *piv else { continue };
                if ci[v] == 0.0 {
                    continue;
                }
                let ip = self.rows[kp];
                let cp = &a[ip * n..(ip + 1) * n];
                let f = ci[v] / cp[v];
                for (x, &u) in self.qr[start..].iter_mut().zip(kept) {
                    *x -= f * cp[u];
                }
                bi -= f * b[ip];
            }
            self.rb.push(bi);
        }
        let nr = self.rb.len();
        if nr > nk {
            return Some(Outcome::Fail);
        }
        self.r_span.clear();
        self.r_span.resize(nk, (0, nk));
        // The reduced QP by the null-space method, with the reduced data in place of the full.
        let (rp, rq, rb, spans) = (std::mem::take(&mut self.rp), std::mem::take(&mut self.rq), std::mem::take(&mut self.rb), std::mem::take(&mut self.r_span));
        let solved = self.null_space(nk, &rp, &spans, &rq, &rb).is_some();
        (self.rp, self.rq, self.rb, self.r_span) = (rp, rq, rb, spans);
        if !solved {
            return Some(Outcome::Fail);
        }
        // Back to the full QP: x (the kept variables, then the slacks), λ_W.
        self.full_x.clear();
        self.full_x.resize(n, 0.0);
        for (&v, &x) in self.kept.iter().zip(&self.x) {
            self.full_x[v] = x;
        }
        for (j, piv) in self.pivot.iter().enumerate() {
            let Some(k) = *piv else { continue };
            let (v, i) = (s0 + j, self.rows[k]);
            let cr = &a[i * n..(i + 1) * n];
            let mut s = b[i];
            for &u in &self.kept {
                s -= cr[u] * self.full_x[u];
            }
            self.full_x[v] = s / cr[v];
        }
        self.full_y.clear();
        let mut reduced = self.y.iter();
        for k in 0..nw {
            let l = if self.is_pivot[k] { 0.0 } else { reduced.next().copied().unwrap_or(f64::NAN) };
            self.full_y.push(l);
        }
        for (j, piv) in self.pivot.iter().enumerate() {
            let Some(k) = *piv else { continue };
            let v = s0 + j;
            let mut s = ps[v * n + v] * self.full_x[v] + q[v];
            for (k2, &i2) in self.rows.iter().enumerate() {
                let c = a[i2 * n + v];
                if k2 != k && c != 0.0 {
                    s -= self.full_y[k2] * c;
                }
            }
            self.full_y[k] = s / a[self.rows[k] * n + v];
        }
        std::mem::swap(&mut self.x, &mut self.full_x);
        std::mem::swap(&mut self.y, &mut self.full_y);
        Some(self.kkt(at, b, meq))
    }
}
