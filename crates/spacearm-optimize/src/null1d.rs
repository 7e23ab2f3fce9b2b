//! The inner problem ([`crate::inner`]) over a ONE-dimensional null space, solved exactly (a
//! finite algorithm, no iterations): the 7-joint satellite under a 6-D task.
//!
//! With `null(A) = span(z)`, the torques are affine in one scalar `y` (`φ̈ = x_p + z y`):
//!
//! ```text
//! τ(y) = τ_p + g y,   τ_p = H x_p + τ₀,   g = H z
//! ```
//!
//! and the limits `|τᵢ(y)| ≤ τᵢ^lim` give an interval `y ∈ [y_lo, y_hi]` (empty: infeasible).
//! Each cost is a convex function of `y`:
//!
//! - `Σ|τᵢ|` is piecewise linear with breakpoints `yᵢ = −τ_p,ᵢ/gᵢ` and slope
//!   `Σ |gᵢ| sign(y − yᵢ)`: its minimizer is the weighted median of the `yᵢ` (weights `|gᵢ|`),
//!   clamped into the interval;
//! - `max |τᵢ|/τᵢ^lim` is the upper envelope of the `2n` lines `±(τ_p,ᵢ + gᵢ y)/τᵢ^lim`: its
//!   minimum lies at a crossing of a rising and a falling line (all such crossings are tried);
//!   it is infeasible when that minimum exceeds 1;
//! - `Σ(τᵢ/τᵢ^lim)²` is a parabola: its vertex, clamped into the interval.
//!
//! Multipliers. `w = ∂c*/∂τ₀` is the KKT multiplier of the constraints on `τ` (the same
//! quantity clarabel's duals give in [`crate::inner`]): stationarity in `y` is `gᵀw = 0`, with
//! `wᵢ ∈ ∂|τᵢ|` (Σ|τ|), `w = Σ θₖ σₖ eᵢₖ/τᵢₖ^lim` over the active lines with `θ ≥ 0`, `Σθ = 1`
//! (max ratio), `wᵢ = 2τᵢ/(τᵢ^lim)²` (squares), plus `sᵢ μ`, `μ ≥ 0`, on the joint whose limit
//! ends the interval at `y*`. At degenerate points (several torques zero at once, several
//! active lines, a kink on the limit) the subgradient is chosen consistently: the balance is
//! spread over the kinked joints in proportion to `|gᵢ|` (Σ|τ|), the extreme-slope active lines
//! carry it (max ratio), and a limit multiplier is used only where the kinks cannot balance.

use nalgebra::{DVector, Vector3};

use crate::inner::{InnerStatus, Reduced, TorqueCost, TorqueProblem, TorqueSolution, finish_at};

/// `y ∈ [lo, hi]` from the torque limits; at each end, the joint whose limit sets it and the
/// sign of its torque there.
struct Interval {
    lo: f64,
    hi: f64,
    lo_joint: Option<(usize, f64)>,
    hi_joint: Option<(usize, f64)>,
}

/// The interval of `y` where `|τ_p,ᵢ + gᵢ y| ≤ τᵢ^lim` for all `i`; `None` if empty.
fn interval(tau_p: &DVector<f64>, g: &DVector<f64>, limits: &DVector<f64>) -> Option<Interval> {
    let mut iv = Interval { lo: f64::NEG_INFINITY, hi: f64::INFINITY, lo_joint: None, hi_joint: None };
    for i in 0..tau_p.len() {
        let (t, gi, l) = (tau_p[i], g[i], limits[i]);
        if gi == 0.0 {
            if t.abs() > l {
                return None;
            }
            continue;
        }
        // τᵢ = −sign(gᵢ) τᵢ^lim at the lower end, +sign(gᵢ) τᵢ^lim at the upper end.
        let s = gi.signum();
        let (lo, hi) = ((-s * l - t) / gi, (s * l - t) / gi);
        if lo > iv.lo {
            iv.lo = lo;
            iv.lo_joint = Some((i, -s));
        }
        if hi < iv.hi {
            iv.hi = hi;
            iv.hi_joint = Some((i, s));
        }
    }
    (iv.lo <= iv.hi).then_some(iv)
}

impl Interval {
    /// `y` clamped into the interval, and the limit that became active (joint, torque sign).
    fn clamp(&self, y: f64) -> (f64, Option<(usize, f64)>) {
        if y < self.lo {
            (self.lo, self.lo_joint)
        } else if y > self.hi {
            (self.hi, self.hi_joint)
        } else {
            (y, None)
        }
    }
}

/// `sign(x)` with `sign(0) = 0` (`f64::signum` gives ±1 at ±0).
pub(crate) fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Adds the limit multiplier `μ ≥ 0` on the active joint `(b, s_b)` that restores `gᵀw = 0`.
fn balance_with_limit(g: &DVector<f64>, w: &mut DVector<f64>, active: Option<(usize, f64)>) {
    let Some((b, sb)) = active else { return };
    let r = g.dot(w);
    let mu = (-r / (g[b] * sb)).max(0.0);
    w[b] += sb * mu;
}

/// `min Σ|τ_p + g y|` on the interval: the weighted median (module docs) and `w = ∂c*/∂τ₀`.
fn sum_abs(tau_p: &DVector<f64>, g: &DVector<f64>, iv: &Interval) -> (f64, DVector<f64>) {
    let n = tau_p.len();
    let (y, active) = weighted_median(tau_p, g, iv, &mut Vec::new());
    // Kinked joints: τᵢ(y*) = 0 to rounding.
    let kink = |i: usize| g[i] != 0.0 && (tau_p[i] + g[i] * y).abs() <= 1e-12 * (tau_p[i].abs() + (g[i] * y).abs());
    let mut w = DVector::from_fn(n, |i, _| if kink(i) { 0.0 } else { sign(tau_p[i] + g[i] * y) });
    // Kinked joints take wᵢ = sign(gᵢ) ω, |ω| ≤ 1, to cancel the rest of gᵀw; what they cannot
    // cancel goes to the active limit.
    let gk: f64 = (0..n).filter(|&i| kink(i)).map(|i| g[i].abs()).sum();
    if gk > 0.0 {
        let omega = (-g.dot(&w) / gk).clamp(-1.0, 1.0);
        for i in (0..n).filter(|&i| kink(i)) {
            w[i] = sign(g[i]) * omega;
        }
    }
    balance_with_limit(g, &mut w, active);
    (y, w)
}

/// The minimizer of `Σ|τ_p + g y|` on the interval (the weighted median of the breakpoints,
/// clamped) and the limit that became active; `bp`: a buffer for the breakpoints.
fn weighted_median(tau_p: &DVector<f64>, g: &DVector<f64>, iv: &Interval, bp: &mut Vec<(f64, f64)>) -> (f64, Option<(usize, f64)>) {
    let n = tau_p.len();
    bp.clear();
    bp.extend((0..n).filter(|&i| g[i] != 0.0).map(|i| (-tau_p[i] / g[i], g[i].abs())));
    bp.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = bp.iter().map(|b| b.1).sum();
    // The first breakpoint where the cumulative weight reaches half (the left end of a flat
    // piece, if the weights balance exactly there).
    let mut y_med = 0.0;
    let mut acc = 0.0;
    for &(y, wt) in bp.iter() {
        acc += wt;
        if acc >= 0.5 * total {
            y_med = y;
            break;
        }
    }
    iv.clamp(y_med)
}

/// `min max |τ_p,ᵢ + gᵢ y|/τᵢ^lim` over all `y` (no limits): `(y*, c*, w = ∂c*/∂τ₀)`.
fn max_ratio(tau_p: &DVector<f64>, g: &DVector<f64>, limits: &DVector<f64>) -> (f64, f64, DVector<f64>) {
    let n = tau_p.len();
    // Line k = 2i + (0: +τᵢ, 1: −τᵢ): value aₖ + bₖ y.
    let line = |k: usize| {
        let (i, s) = (k / 2, if k.is_multiple_of(2) { 1.0 } else { -1.0 });
        (s * tau_p[i] / limits[i], s * g[i] / limits[i])
    };
    let f = |y: f64| (0..2 * n).map(&line).map(|(a, b)| a + b * y).fold(f64::NEG_INFINITY, f64::max);
    let (mut y_best, mut f_best) = (0.0, f(0.0));
    for p in 0..2 * n {
        let (ap, bp) = line(p);
        if bp <= 0.0 {
            continue;
        }
        for q in 0..2 * n {
            let (aq, bq) = line(q);
            if bq >= 0.0 {
                continue;
            }
            let y = (aq - ap) / (bp - bq);
            let v = f(y);
            if v < f_best {
                (y_best, f_best) = (y, v);
            }
        }
    }
    // Active lines at y*: the steepest rising (p) and falling (q) carry θ with θ b_p + (1−θ) b_q = 0.
    let y = y_best;
    let (mut p, mut q) = (None::<(usize, f64)>, None::<(usize, f64)>);
    for k in 0..2 * n {
        let (a, b) = line(k);
        if a + b * y >= f_best - 1e-12 * (f_best.abs() + a.abs() + (b * y).abs()) {
            if p.is_none_or(|(_, bp)| b > bp) {
                p = Some((k, b));
            }
            if q.is_none_or(|(_, bq)| b < bq) {
                q = Some((k, b));
            }
        }
    }
    let mut w = DVector::zeros(n);
    let mut add = |k: usize, theta: f64| {
        let (i, s) = (k / 2, if k.is_multiple_of(2) { 1.0 } else { -1.0 });
        w[i] += theta * s / limits[i];
    };
    if let (Some((kp, bp)), Some((kq, bq))) = (p, q) {
        if bp > 0.0 && bq < 0.0 {
            let theta = -bq / (bp - bq);
            add(kp, theta);
            add(kq, 1.0 - theta);
        } else if bq >= 0.0 {
            add(kq, 1.0); // the flattest line (slope 0 at an exact minimum)
        } else {
            add(kp, 1.0);
        }
    }
    (y, f_best, w)
}

/// `min Σ((τ_p,ᵢ + gᵢ y)/τᵢ^lim)²` on the interval: the clamped vertex, and `w`.
fn squares(tau_p: &DVector<f64>, g: &DVector<f64>, limits: &DVector<f64>, iv: &Interval) -> (f64, DVector<f64>) {
    let n = tau_p.len();
    let l2 = |i: usize| limits[i] * limits[i];
    let den: f64 = (0..n).map(|i| g[i] * g[i] / l2(i)).sum();
    let num: f64 = (0..n).map(|i| tau_p[i] * g[i] / l2(i)).sum();
    let (y, active) = iv.clamp(if den > 0.0 { -num / den } else { 0.0 });
    let mut w = DVector::from_fn(n, |i, _| 2.0 * (tau_p[i] + g[i] * y) / l2(i));
    balance_with_limit(g, &mut w, active);
    (y, w)
}

/// The least `max |τᵢ|/τᵢ^lim` without limits and its bottleneck joint, as the infeasibility
/// diagnosis of [`crate::inner::solve`] reports it.
fn infeasible(p: &TorqueProblem, red: &Reduced, tau_p: &DVector<f64>, g: &DVector<f64>) -> TorqueSolution {
    let (n, m) = (p.h.nrows(), p.b.len());
    let (y, ratio, _) = max_ratio(tau_p, g, &p.limits);
    let tau = &p.h * (&red.xp + red.z.column(0) * y) + &p.tau0;
    let status = if ratio > 1.0 {
        let joint = (0..n).max_by(|&i, &j| (tau[i] / p.limits[i]).abs().total_cmp(&(tau[j] / p.limits[j]).abs()));
        InnerStatus::Infeasible { joint, required_ratio: ratio }
    } else {
        InnerStatus::Infeasible { joint: None, required_ratio: ratio }
    };
    TorqueSolution::failed(n, m, status)
}

/// Solves the inner problem exactly when `null(A)` is one-dimensional and there is no base
/// bound (the caller checks both).
pub(crate) fn solve(p: &TorqueProblem, red: &Reduced, cost: TorqueCost) -> TorqueSolution {
    debug_assert!(red.z.ncols() == 1 && p.base_accel.is_none());
    let n = p.h.nrows();
    let (mut tau_p, mut g) = (DVector::zeros(n), DVector::zeros(n));
    affine(p, red, &mut tau_p, &mut g);
    let Some(iv) = interval(&tau_p, &g, &p.limits) else { return infeasible(p, red, &tau_p, &g) };
    let (y, w) = match cost {
        TorqueCost::SumAbs => sum_abs(&tau_p, &g, &iv),
        TorqueCost::WeightedSquares => squares(&tau_p, &g, &p.limits, &iv),
        TorqueCost::MaxRatio => {
            let (y, ratio, w) = max_ratio(&tau_p, &g, &p.limits);
            if ratio > 1.0 {
                return infeasible(p, red, &tau_p, &g);
            }
            (y, w)
        }
    };
    let (mut accel, mut tau) = (DVector::zeros(n), DVector::zeros(n));
    torques_at(p, red, y, &mut accel, &mut tau);
    let value = match cost {
        TorqueCost::SumAbs => tau.iter().map(|t| t.abs()).sum(),
        TorqueCost::MaxRatio => tau.iter().zip(p.limits.iter()).map(|(t, l)| (t / l).abs()).fold(0.0, f64::max),
        TorqueCost::WeightedSquares => tau.component_div(&p.limits).norm_squared(),
    };
    finish_at(p, red, accel, tau, value, w, Vector3::zeros(), 0, true)
}

/// `τ_p = H x_p + τ₀` and `g = H z` (products as nalgebra's, `crate::matvec`).
fn affine(p: &TorqueProblem, red: &Reduced, tau_p: &mut DVector<f64>, g: &mut DVector<f64>) {
    let n = p.h.nrows();
    crate::matvec::mul_into(tau_p.as_mut_slice(), &p.h, red.xp.as_slice());
    *tau_p += &p.tau0;
    crate::matvec::mul_into(g.as_mut_slice(), &p.h, &red.z.as_slice()[..n]);
}

/// `φ̈ = x_p + z y` and `τ = H φ̈ + τ₀`.
fn torques_at(p: &TorqueProblem, red: &Reduced, y: f64, accel: &mut DVector<f64>, tau: &mut DVector<f64>) {
    for ((a, x), z) in accel.iter_mut().zip(red.xp.iter()).zip(red.z.column(0).iter()) {
        *a = x + z * y;
    }
    crate::matvec::mul_into(tau.as_mut_slice(), &p.h, accel.as_slice());
    *tau += &p.tau0;
}

/// Buffers of [`sum_abs_value`] (`n` each, and the breakpoints).
#[derive(Debug, Clone)]
pub(crate) struct ValueWork {
    tau_p: DVector<f64>,
    g: DVector<f64>,
    accel: DVector<f64>,
    tau: DVector<f64>,
    bp: Vec<(f64, f64)>,
}

impl ValueWork {
    pub(crate) fn new(n: usize) -> Self {
        ValueWork { tau_p: DVector::zeros(n), g: DVector::zeros(n), accel: DVector::zeros(n), tau: DVector::zeros(n), bp: Vec::with_capacity(n) }
    }
}

/// The cost [`solve`] finds for `Σ|τ|` (`+∞` where it reports a failure), without its
/// multipliers and in `work`'s buffers: the same operations in the same order, so the same
/// value to the bit. The pool's ranking ([`crate::objective::PoolWork`]).
pub(crate) fn sum_abs_value(p: &TorqueProblem, red: &Reduced, w: &mut ValueWork) -> f64 {
    debug_assert!(red.z.ncols() == 1 && p.base_accel.is_none());
    let n = p.h.nrows();
    if w.tau_p.len() != n {
        *w = ValueWork::new(n);
    }
    affine(p, red, &mut w.tau_p, &mut w.g);
    let Some(iv) = interval(&w.tau_p, &w.g, &p.limits) else { return f64::INFINITY };
    let (y, _) = weighted_median(&w.tau_p, &w.g, &iv, &mut w.bp);
    torques_at(p, red, y, &mut w.accel, &mut w.tau);
    w.tau.iter().map(|t| t.abs()).sum()
}
