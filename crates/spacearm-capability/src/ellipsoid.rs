//! The ellipsoid `{F : ‖A F + c‖² ≤ 1}` of docs/theory.md §2.1, its principal axes, and directional queries.
//!
//! Every capability set of this crate has this form: `A` (N×M) maps a task-space quantity `F`
//! (a wrench in N / N·m, or an acceleration in m/s² / rad/s²) to normalized joint torques, and `c`
//! (N) is the normalized bias torque. With `F₀ = −A⁺c` (least squares, minimum norm) and
//! `r² = ‖c + A F₀‖²`, the set is
//!
//! ```text
//! (F − F₀)ᵀ AᵀA (F − F₀) ≤ 1 − r²        (Eq. 18 when c = 0)
//! ```
//!
//! It is empty when `r² ≥ 1`, and unbounded along the null space of `A`.

use nalgebra::{DMatrix, DVector};
use spacearm_dynamics::linalg::{apply_qt, descending, householder_qr, jacobi_svd};

use crate::error::{CapabilityError, Result};
use crate::validate;

/// Relative tolerance below which a singular value `σᵢ` of `A` counts as zero:
/// `σᵢ ≤ UNBOUNDED_RTOL · σ_max` (i.e. eigenvalue `λᵢ ≤ 1e-24 · λ_max` of `AᵀA`). Such a principal
/// axis is reported with an infinite semi-axis, and [`Ellipsoid::length_along`] is infinite along
/// any direction `d` with `‖A d‖ ≤ UNBOUNDED_RTOL · σ_max`.
///
/// The tolerance is relative to `σ_max`, so it only catches rank deficiency at round-off level:
/// a genuinely elongated ellipsoid (axis ratio up to 10¹²) keeps finite axes.
pub const UNBOUNDED_RTOL: f64 = 1e-12;

/// An ellipsoid `{F : ‖A F + c‖² ≤ 1}` in an M-dimensional task space, possibly empty or
/// unbounded along some axes.
///
/// Units are those of the task quantity: N (and N·m for moment rows) for the IME and MFE, m/s²
/// (and rad/s²) for the DME.
#[derive(Debug, Clone, PartialEq)]
pub struct Ellipsoid {
    /// `F₀ = −A⁺c` (M).
    center: DVector<f64>,
    /// Semi-axis lengths, descending; `+∞` for unbounded axes, all zero when empty (M).
    semi_axes: DVector<f64>,
    /// Unit principal directions as columns, matching `semi_axes` (M×M, orthogonal).
    axes: DMatrix<f64>,
    /// `r² ≥ 1`: no `F` satisfies the limits.
    empty: bool,
    /// `r² = ‖c + A F₀‖²`, the part of the normalized bias no `F` can cancel.
    residual_sq: f64,
    /// `R = diag(σᵢ) Vᵀ` with the round-off singular values set to zero (M×M), so that
    /// `RᵀR = AᵀA` and `‖R d‖ = ‖A d‖` for every `d`.
    factor: DMatrix<f64>,
    /// `UNBOUNDED_RTOL · σ_max`: `‖A d‖` at or below this is treated as zero.
    unbounded_below: f64,
    /// Scalar capability index attached by the function that built the ellipsoid (e.g. the
    /// impedance-matching index `w` of Eq. 13), `None` for a bare [`Ellipsoid::from_torque_map`].
    index: Option<f64>,
}

/// The SVD `A = U Σ Vᵀ` of the padded `a` (rows ≥ `m`) as the ellipsoid needs it for `m > 6`:
/// `σ` descending (M), `Vᵀ` (M×M) and `Uᵀc` (M), by nalgebra's Golub–Kahan SVD. (For `m ≤ 6`,
/// [`Ellipsoid::set_torque_map`] takes Householder QR `A = Q R` and one-sided Jacobi on `R`
/// instead: each `σᵢ` to a small relative error, where the Golub–Kahan SVD can return singular
/// values off by 1e-3 when it also computes `V` — dimforge/nalgebra#1211; seen on 7×6
/// free-flying torque maps.)
fn singular_parts(a: DMatrix<f64>, c: &DVector<f64>, m: usize) -> Result<(DVector<f64>, DMatrix<f64>, DVector<f64>)> {
    let svd = validate::svd("the SVD of a", a, true, true)?;
    let (Some(u), Some(v_t)) = (svd.u.as_ref(), svd.v_t.as_ref()) else {
        return Err(CapabilityError::Numerical { what: "the SVD of a" });
    };
    let utc = DVector::from_fn(m, |i, _| u.column(i).dot(c));
    Ok((svd.singular_values.clone(), v_t.clone(), utc))
}

/// The SVD parts of `{F : ‖A F + c‖ ≤ 1}` for `m ≤ 6` without allocating: `a` (`rows × m`
/// column-major, `rows ≥ m`), `c` (`rows`); `qr`, `qtc` scratch of the same sizes. Householder QR
/// `A/s = Q R` (`s = max|aᵢⱼ|`), one-sided Jacobi on `R` (`R V = U_R Σ`): `σ` descending (scaled
/// back), `Vᵀ` by rows, `uᵢᵀc = (R vᵢ)ᵀ (Qᵀc) / σᵢ`; each `σᵢ` to a small relative error.
pub(crate) fn singular_parts6(
    a: &[f64],
    c: &[f64],
    rows: usize,
    m: usize,
    qr: &mut [f64],
    qtc: &mut [f64],
) -> Result<([f64; 6], nalgebra::Matrix6<f64>, [f64; 6])> {
    debug_assert!(m <= 6 && rows >= m && a.len() == rows * m && c.len() == rows);
    let scale = a.iter().fold(0.0f64, |s, x| s.max(x.abs()));
    let qr = &mut qr[..rows * m];
    for (q, x) in qr.iter_mut().zip(a) {
        *q = if scale > 0.0 { x / scale } else { *x };
    }
    let mut tau = [0.0; 6];
    let r = householder_qr(qr, rows, m, &mut tau);
    let qtc = &mut qtc[..rows];
    qtc.copy_from_slice(c);
    apply_qt(qr, &tau, rows, m, qtc);
    let (sigma, v) = jacobi_svd(&r, m).ok_or(CapabilityError::Numerical { what: "the SVD of a" })?;
    let order = descending(&sigma, m);
    // σ descending (scaled back), Vᵀ by rows, Uᵀc.
    let (mut sorted, mut v_t, mut utc) = ([0.0f64; 6], nalgebra::Matrix6::<f64>::zeros(), [0.0f64; 6]);
    for (k, &i) in order[..m].iter().enumerate() {
        sorted[k] = sigma[i] * scale;
        for j in 0..m {
            v_t[(k, j)] = v[(j, i)];
        }
        if sigma[i] > 0.0 {
            // (R vᵢ)ᵀ (Qᵀc) / σᵢ, R upper triangular.
            let rv_qtc: f64 = (0..m).map(|row| (row..m).map(|col| r[(row, col)] * v[(col, i)]).sum::<f64>() * qtc[row]).sum();
            utc[k] = rv_qtc / sigma[i];
        }
    }
    if !(sorted[..m].iter().all(|x| x.is_finite()) && utc[..m].iter().all(|x| x.is_finite())) {
        return Err(CapabilityError::Numerical { what: "the SVD of a" });
    }
    Ok((sorted, v_t, utc))
}

/// The answer of [`Ellipsoid::reach_along`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reach {
    /// The origin (zero wrench / zero acceleration) is inside the set; the value is the largest
    /// `t ≥ 0` with `t·d̂` inside, `+∞` if the set is unbounded that way.
    Feasible(f64),
    /// The origin itself is outside the set (or the set is empty): even a zero task quantity
    /// violates the torque limits, e.g. the arm cannot hold itself against gravity.
    OriginOutside,
}

impl Reach {
    /// The reach as a number: `0` when the origin is outside.
    pub fn value(self) -> f64 {
        match self {
            Reach::Feasible(t) => t,
            Reach::OriginOutside => 0.0,
        }
    }
}

impl Ellipsoid {
    /// The set `{F : ‖A F + c‖² ≤ 1}` for `a` (N×M, N, M ≥ 1) and `c` (N), both finite.
    ///
    /// Center `F₀ = −(AᵀA)⁺Aᵀc` (minimum-norm least squares), residual `r² = ‖c + A F₀‖²`,
    /// empty if `r² ≥ 1` (docs/theory.md §2.1). Principal axes are the eigenvectors of `AᵀA`, computed as
    /// the right singular vectors of `A` (eigenvalues `λᵢ = σᵢ²`, without squaring the condition
    /// number); semi-axes are `sqrt((1 − r²)/λᵢ)`, infinite when `σᵢ ≤ UNBOUNDED_RTOL · σ_max`
    /// (see [`UNBOUNDED_RTOL`]). N < M is allowed: `A` then has a null space, hence infinite axes.
    pub fn from_torque_map(a: &DMatrix<f64>, c: &DVector<f64>) -> Result<Self> {
        let (n, m) = a.shape();
        if n == 0 || m == 0 {
            return Err(CapabilityError::Shape {
                argument: "a", found: format!("{n}×{m}"), expected: "N×M with N ≥ 1 joints and M ≥ 1 task axes".to_owned()
            });
        }
        validate::vector_len("c", c, n, "one entry per row of a")?;
        validate::finite_matrix("a", a)?;
        validate::finite_vector("c", c)?;

        // Pad with zero rows to at least M×M so the SVD returns all M right singular vectors.
        let rows = n.max(m);
        let mut a_pad = DMatrix::zeros(rows, m);
        a_pad.rows_mut(0, n).copy_from(a);
        let mut c_pad = DVector::zeros(rows);
        c_pad.rows_mut(0, n).copy_from(c);
        if m <= 6 {
            let mut out = Ellipsoid::with_dim(m);
            let mut scratch = (a_pad.clone(), c_pad.clone());
            out.set_torque_map(a_pad.as_slice(), c_pad.as_slice(), rows, scratch.0.as_mut_slice(), scratch.1.as_mut_slice())?;
            out.index = None;
            return Ok(out);
        }
        let (sigma, v_t, utc) = singular_parts(a_pad, &c_pad, m)?;
        let unbounded_below = UNBOUNDED_RTOL * sigma[0];
        let bounded = |i: usize| sigma[i] > unbounded_below;

        // F₀ = −A⁺c = −Σ vᵢ (uᵢᵀc)/σᵢ over the non-zero σᵢ.
        let mut center = DVector::zeros(m);
        let mut factor = DMatrix::zeros(m, m);
        for i in (0..m).filter(|&i| bounded(i)) {
            let coeff = utc[i] / sigma[i];
            center -= v_t.row(i).transpose() * coeff;
            factor.row_mut(i).copy_from(&(v_t.row(i) * sigma[i]));
        }
        let residual_sq = (c + a * &center).norm_squared();
        if !(center.iter().all(|x| x.is_finite()) && residual_sq.is_finite()) {
            return Err(CapabilityError::Numerical { what: "the ellipsoid center" });
        }
        let empty = residual_sq >= 1.0;

        // Semi-axes descending = singular values ascending: walk the SVD backwards.
        let mut semi_axes = DVector::zeros(m);
        let mut axes = DMatrix::zeros(m, m);
        for (k, i) in (0..m).rev().enumerate() {
            semi_axes[k] = if empty {
                0.0
            } else if bounded(i) {
                (1.0 - residual_sq).sqrt() / sigma[i]
            } else {
                f64::INFINITY
            };
            let mut axis = v_t.row(i).transpose();
            // Deterministic sign: the largest-magnitude component is positive.
            if axis[axis.iamax()] < 0.0 {
                axis = -axis;
            }
            axes.set_column(k, &axis);
        }

        Ok(Ellipsoid { center, semi_axes, axes, empty, residual_sq, factor, unbounded_below, index: None })
    }

    /// Overwrites `self` (dimension `M ≤ 6`, from [`Ellipsoid::with_dim`]) with
    /// `{F : ‖A F + c‖² ≤ 1}`: what [`Ellipsoid::from_torque_map`] computes for `M ≤ 6` (it calls
    /// this), allocation-free. `a` is `rows × M` column-major and `c` has `rows` entries
    /// (`rows ≥ M`, both finite: checked by the caller); `qr` (`rows × M`) and `qtc` (`rows`) are
    /// scratch. Householder QR `A/s = Q R` (`s = max|aᵢⱼ|`), one-sided Jacobi on `R`
    /// (`R V = U_R Σ`, `uᵢᵀc = (R vᵢ)ᵀ (Qᵀc) / σᵢ`); then centre, residual, semi-axes and axes
    /// exactly as the module documentation states. The index is left to the caller.
    pub(crate) fn set_torque_map(&mut self, a: &[f64], c: &[f64], rows: usize, qr: &mut [f64], qtc: &mut [f64]) -> Result<()> {
        let m = self.dim();
        let (sorted, v_t, utc) = singular_parts6(a, c, rows, m, qr, qtc)?;
        let unbounded_below = UNBOUNDED_RTOL * sorted[0];
        let bounded = |i: usize| sorted[i] > unbounded_below;

        // F₀ = −A⁺c = −Σ vᵢ (uᵢᵀc)/σᵢ over the non-zero σᵢ.
        self.center.fill(0.0);
        self.factor.fill(0.0);
        for i in (0..m).filter(|&i| bounded(i)) {
            let coeff = utc[i] / sorted[i];
            for j in 0..m {
                self.center[j] -= v_t[(i, j)] * coeff;
                self.factor[(i, j)] = v_t[(i, j)] * sorted[i];
            }
        }
        // r² = ‖c + A F₀‖².
        let mut residual_sq = 0.0;
        for (row, ci) in c.iter().enumerate() {
            let af: f64 = (0..m).map(|j| a[j * rows + row] * self.center[j]).sum();
            residual_sq += (ci + af) * (ci + af);
        }
        if !(self.center.iter().all(|x| x.is_finite()) && residual_sq.is_finite()) {
            return Err(CapabilityError::Numerical { what: "the ellipsoid center" });
        }
        let empty = residual_sq >= 1.0;

        // Semi-axes descending = singular values ascending: walk the SVD backwards.
        for (k, i) in (0..m).rev().enumerate() {
            self.semi_axes[k] = if empty {
                0.0
            } else if bounded(i) {
                (1.0 - residual_sq).sqrt() / sorted[i]
            } else {
                f64::INFINITY
            };
            // Deterministic sign: the largest-magnitude component is positive.
            let mut big = 0;
            for j in 1..m {
                if v_t[(i, j)].abs() > v_t[(i, big)].abs() {
                    big = j;
                }
            }
            let sign = if v_t[(i, big)] < 0.0 { -1.0 } else { 1.0 };
            for j in 0..m {
                self.axes[(j, k)] = sign * v_t[(i, j)];
            }
        }
        self.empty = empty;
        self.residual_sq = residual_sq;
        self.unbounded_below = unbounded_below;
        Ok(())
    }

    /// Sets the index (see [`Ellipsoid::index`]) in place.
    pub(crate) fn set_index(&mut self, index: Option<f64>) {
        self.index = index;
    }

    /// An `m`-dimensional ellipsoid to be filled by [`Ellipsoid::set_centered`] (buffers only).
    pub(crate) fn with_dim(m: usize) -> Self {
        Ellipsoid {
            center: DVector::zeros(m),
            semi_axes: DVector::zeros(m),
            axes: DMatrix::zeros(m, m),
            empty: false,
            residual_sq: 0.0,
            factor: DMatrix::zeros(m, m),
            unbounded_below: 0.0,
            index: None,
        }
    }

    /// Overwrites `self` (dimension `m`, from [`Ellipsoid::with_dim`]) with `{F : ‖A F‖ ≤ 1}`
    /// (`c = 0`: center 0, `r² = 0`, never empty) given the singular values `sigma` of `A` and its
    /// right singular vectors (columns of `v`), in the order `order` (descending `σ`), exactly as
    /// [`Ellipsoid::from_torque_map`] lays them out. Allocates nothing.
    pub(crate) fn set_centered(&mut self, sigma: &[f64; 6], v: &nalgebra::Matrix6<f64>, order: &[usize; 6], index: f64) {
        match self.dim() {
            1 => self.set_centered_m::<1>(sigma, v, order, index),
            2 => self.set_centered_m::<2>(sigma, v, order, index),
            3 => self.set_centered_m::<3>(sigma, v, order, index),
            4 => self.set_centered_m::<4>(sigma, v, order, index),
            5 => self.set_centered_m::<5>(sigma, v, order, index),
            _ => self.set_centered_m::<6>(sigma, v, order, index),
        }
    }

    /// [`Ellipsoid::set_centered`] for the constant dimension `M` (fixed-size loops, no bounds
    /// checks; the 6-D free-flying IME spent 1.6k instructions here with a run-time `m`).
    pub(crate) fn set_centered_m<const M: usize>(&mut self, sigma: &[f64; 6], v: &nalgebra::Matrix6<f64>, order: &[usize; 6], index: f64) {
        debug_assert_eq!(self.dim(), M);
        let unbounded_below = UNBOUNDED_RTOL * sigma[order[0]];
        self.center.fill(0.0);
        let (Some(factor), Some(axes), Some(semi)) = (
            self.factor.as_mut_slice().as_chunks_mut::<M>().0.first_chunk_mut::<M>(),
            self.axes.as_mut_slice().as_chunks_mut::<M>().0.first_chunk_mut::<M>(),
            self.semi_axes.as_mut_slice().first_chunk_mut::<M>(),
        ) else {
            return;
        };
        let vs = v.as_slice();
        // Column `c` of the factor (column-major M×M): row `k` is `σ v_c` of the k-th largest σ.
        for (row, &i) in order[..M].iter().enumerate() {
            let (Some(vi), s) = (vs[6 * i..].first_chunk::<M>(), sigma[i]) else { continue };
            let bounded = s > unbounded_below;
            for (c, x) in vi.iter().enumerate() {
                factor[c][row] = if bounded { x * s } else { 0.0 };
            }
        }
        // Semi-axes descending = singular values ascending; each axis's largest entry positive.
        for (k, (out, semi)) in axes.iter_mut().zip(semi.iter_mut()).enumerate() {
            let i = order[M - 1 - k];
            let Some(vi) = vs[6 * i..].first_chunk::<M>() else { continue };
            *semi = if sigma[i] > unbounded_below { 1.0 / sigma[i] } else { f64::INFINITY };
            let mut big = 0;
            for r in 1..M {
                if vi[r].abs() > vi[big].abs() {
                    big = r;
                }
            }
            let sign = if vi[big] < 0.0 { -1.0 } else { 1.0 };
            for (o, x) in out.iter_mut().zip(vi) {
                *o = sign * x;
            }
        }
        self.empty = false;
        self.residual_sq = 0.0;
        self.unbounded_below = unbounded_below;
        self.index = Some(index);
    }

    /// Attaches a scalar index (see [`Ellipsoid::index`]).
    pub(crate) fn with_index(mut self, index: f64) -> Self {
        self.index = Some(index);
        self
    }

    /// Task dimension `M`.
    pub fn dim(&self) -> usize {
        self.center.len()
    }

    /// Center `F₀ = −A⁺c` (M). For an empty set, the point that comes closest to satisfying the
    /// limits (least squares).
    pub fn center(&self) -> &DVector<f64> {
        &self.center
    }

    /// Semi-axis lengths in descending order (M); `+∞` marks an unbounded axis. All zero when
    /// the set is empty.
    pub fn semi_axes(&self) -> &DVector<f64> {
        &self.semi_axes
    }

    /// Unit principal directions as columns (M×M, orthogonal), column `k` matching
    /// `semi_axes()[k]`. Each column's largest-magnitude component is positive.
    pub fn axes(&self) -> &DMatrix<f64> {
        &self.axes
    }

    /// `true` when `r² ≥ 1`: the bias torque alone (e.g. holding the payload and the arm against
    /// gravity) already exceeds the torque limits, so no task quantity is achievable.
    pub fn is_empty(&self) -> bool {
        self.empty
    }

    /// `r² = ‖c + A F₀‖²` (dimensionless), the squared normalized torque that no choice of `F`
    /// can cancel; the set is empty when it reaches 1.
    pub fn residual_sq(&self) -> f64 {
        self.residual_sq
    }

    /// The shape matrix `AᵀA` (M×M, symmetric positive semidefinite), with round-off singular
    /// values removed: the set is `(F − F₀)ᵀ AᵀA (F − F₀) ≤ 1 − r²`.
    pub fn shape(&self) -> DMatrix<f64> {
        self.factor.transpose() * &self.factor
    }

    /// Whether every principal axis is finite.
    pub fn is_bounded(&self) -> bool {
        self.semi_axes.iter().all(|s| s.is_finite())
    }

    /// The scalar index attached by the function that built this ellipsoid: `w` of Eq. 13 for the
    /// IME (see [`crate::impedance_index`]); `None` for [`Ellipsoid::from_torque_map`].
    pub fn index(&self) -> Option<f64> {
        self.index
    }

    /// Distance from the center to the boundary along direction `d` (normalized here; any
    /// non-zero finite M-vector): `sqrt(1 − r²)/‖A d̂‖` (docs/theory.md §2.1).
    ///
    /// `+∞` when `‖A d̂‖ ≤ UNBOUNDED_RTOL · σ_max` (an unbounded direction). `0` when the set is
    /// empty: no task quantity at all is achievable, so no length is, in any direction.
    pub fn length_along(&self, d: &DVector<f64>) -> Result<f64> {
        let scale = self.direction_scale(d)?;
        if self.empty {
            return Ok(0.0);
        }
        // ‖A d̂‖ with d̂ = scale·d, without temporaries (allocation-free).
        let m = self.dim();
        let ad = (0..self.factor.nrows()).map(|r| (0..m).map(|c| self.factor[(r, c)] * (d[c] * scale)).sum::<f64>().powi(2)).sum::<f64>().sqrt();
        if ad <= self.unbounded_below {
            return Ok(f64::INFINITY);
        }
        Ok((1.0 - self.residual_sq).sqrt() / ad)
    }

    /// How far one can go from the ORIGIN along `d` (normalized here) and stay inside: the
    /// largest `t ≥ 0` with `t·d̂` in the set, i.e. the force (or acceleration) achievable along
    /// `d` starting from a zero one. Solves the scalar quadratic
    /// `t²‖A d̂‖² − 2t (A d̂)ᵀ(A F₀) + ‖A F₀‖² − (1 − r²) ≤ 0`.
    ///
    /// [`Reach::OriginOutside`] when the origin is not in the set (the reach is then not defined
    /// from rest); `Feasible(+∞)` along an unbounded direction.
    pub fn reach_along(&self, d: &DVector<f64>) -> Result<Reach> {
        let d = self.unit_direction(d)?;
        if self.empty {
            return Ok(Reach::OriginOutside);
        }
        let h = &self.factor * &self.center; // A F₀ up to an orthogonal map
        let k = h.norm_squared() - (1.0 - self.residual_sq); // > 0 ⇔ origin outside
        if k > 0.0 {
            return Ok(Reach::OriginOutside);
        }
        let g = &self.factor * d;
        if g.norm() <= self.unbounded_below {
            return Ok(Reach::Feasible(f64::INFINITY));
        }
        let a = g.norm_squared();
        let beta = g.dot(&h);
        let sqrt_disc = (beta * beta - a * k).sqrt(); // ≥ |β| since k ≤ 0
        // Larger root of a t² − 2β t + k, in the cancellation-free form.
        let t = if beta >= 0.0 { (beta + sqrt_disc) / a } else { k / (beta - sqrt_disc) };
        Ok(Reach::Feasible(t.max(0.0)))
    }

    /// Whether `f` (M) is in the set: `‖A(f − F₀)‖² ≤ 1 − r²`. Always `false` when empty.
    pub fn contains(&self, f: &DVector<f64>) -> Result<bool> {
        validate::vector_len("f", f, self.dim(), "one entry per task axis")?;
        validate::finite_vector("f", f)?;
        if self.empty {
            return Ok(false);
        }
        Ok((&self.factor * (f - &self.center)).norm_squared() <= 1.0 - self.residual_sq)
    }

    /// M-dimensional volume: the unit-ball volume `π^{M/2}/Γ(M/2 + 1)` times the product of the
    /// semi-axes. `0` when empty, `+∞` when unbounded.
    pub fn volume(&self) -> f64 {
        if self.empty {
            return 0.0;
        }
        unit_ball_volume(self.dim()) * self.semi_axes.iter().product::<f64>()
    }

    /// The section `{F_t : F ∈ self, F_j = 0 for every axis j not in coords}`: the set in the
    /// coordinates `coords` (0-based, distinct, ascending order not required) with all others
    /// held at zero — e.g. the pure forces `[0, 1, 2]` of a six-axis IME (zero moment). The result
    /// is again `{x : ‖A' x + c'‖ ≤ 1}` with `A' = R P/√(1 − r²)`, `c' = −R F₀/√(1 − r²)`
    /// (`R` the factor of `AᵀA`, `P` the selection); empty if the plane misses the set. The index
    /// is not carried over.
    pub fn section(&self, coords: &[usize]) -> Result<Ellipsoid> {
        let m = self.dim();
        if coords.is_empty() || coords.iter().any(|&c| c >= m) || (1..coords.len()).any(|i| coords[..i].contains(&coords[i])) {
            return Err(CapabilityError::Shape {
                argument: "coords",
                found: format!("{coords:?}"),
                expected: format!("distinct axis indices in 0..{m}, at least one"),
            });
        }
        if self.empty {
            let k = coords.len();
            return Ellipsoid::from_torque_map(&DMatrix::zeros(1, k), &DVector::from_element(1, 1.0));
        }
        let s = (1.0 - self.residual_sq).sqrt();
        let a = DMatrix::from_fn(m, coords.len(), |r, j| self.factor[(r, coords[j])] / s);
        let c = -(&self.factor * &self.center) / s;
        Ellipsoid::from_torque_map(&a, &c)
    }

    fn unit_direction(&self, d: &DVector<f64>) -> Result<DVector<f64>> {
        Ok(d * self.direction_scale(d)?)
    }

    /// `1/‖d‖` for a direction `d` (checked: length, finite, non-zero), also when the entries
    /// are finite but their norm overflows.
    fn direction_scale(&self, d: &DVector<f64>) -> Result<f64> {
        validate::vector_len("d", d, self.dim(), "one entry per task axis")?;
        validate::finite_vector("d", d)?;
        let norm = d.norm();
        if norm == 0.0 {
            return Err(CapabilityError::ZeroDirection { argument: "d" });
        }
        if !norm.is_finite() {
            let big = d.amax();
            return Ok(1.0 / (big * d.iter().map(|x| (x / big).powi(2)).sum::<f64>().sqrt()));
        }
        Ok(1.0 / norm)
    }
}

/// Volume of the unit ball in `m` dimensions: `V₀ = 1`, `V₁ = 2`, `V_m = V_{m−2} · 2π/m`.
fn unit_ball_volume(m: usize) -> f64 {
    match m {
        0 => 1.0,
        1 => 2.0,
        _ => unit_ball_volume(m - 2) * 2.0 * std::f64::consts::PI / m as f64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn unit_ball_volumes_match_closed_forms() {
        let expected = [2.0, PI, 4.0 * PI / 3.0, PI * PI / 2.0, 8.0 * PI * PI / 15.0, PI.powi(3) / 6.0];
        for (m, v) in expected.iter().enumerate() {
            assert!((unit_ball_volume(m + 1) - v).abs() < 1e-14 * v, "m = {}", m + 1);
        }
    }

    #[test]
    fn diagonal_map_gives_axis_aligned_ellipse() {
        // ‖diag(2, 0.5) F‖ ≤ 1: semi-axes 2 (along y) and 0.5 (along x).
        let a = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 0.5]);
        let e = Ellipsoid::from_torque_map(&a, &DVector::zeros(2)).unwrap();
        assert!((e.semi_axes()[0] - 2.0).abs() < 1e-14);
        assert!((e.semi_axes()[1] - 0.5).abs() < 1e-14);
        assert!((e.axes()[(1, 0)] - 1.0).abs() < 1e-14);
        assert!((e.axes()[(0, 1)] - 1.0).abs() < 1e-14);
        assert!((e.volume() - PI).abs() < 1e-13);
        let diag = DVector::from_vec(vec![1.0, 1.0]);
        // ‖A d̂‖ = sqrt((4 + 0.25)/2)
        assert!((e.length_along(&diag).unwrap() - 1.0 / (4.25f64 / 2.0).sqrt()).abs() < 1e-14);
    }

    #[test]
    fn direction_errors() {
        let e = Ellipsoid::from_torque_map(&DMatrix::identity(2, 2), &DVector::zeros(2)).unwrap();
        assert_eq!(e.length_along(&DVector::zeros(2)), Err(CapabilityError::ZeroDirection { argument: "d" }));
        assert!(matches!(e.length_along(&DVector::from_vec(vec![f64::NAN, 1.0])), Err(CapabilityError::NonFinite { argument: "d", .. })));
        assert!(matches!(e.reach_along(&DVector::zeros(3)), Err(CapabilityError::Shape { argument: "d", .. })));
        // Huge but finite direction is fine.
        let big = DVector::from_vec(vec![1e300, 1e300]);
        assert!((e.length_along(&big).unwrap() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn zero_map_is_the_whole_space_or_empty() {
        let a = DMatrix::zeros(2, 2);
        let whole = Ellipsoid::from_torque_map(&a, &DVector::from_vec(vec![0.5, 0.0])).unwrap();
        assert!(!whole.is_empty());
        assert!(whole.semi_axes().iter().all(|s| *s == f64::INFINITY));
        assert_eq!(whole.volume(), f64::INFINITY);
        let d = DVector::from_vec(vec![1.0, 2.0]);
        assert_eq!(whole.length_along(&d).unwrap(), f64::INFINITY);
        assert_eq!(whole.reach_along(&d).unwrap(), Reach::Feasible(f64::INFINITY));

        let none = Ellipsoid::from_torque_map(&a, &DVector::from_vec(vec![1.5, 0.0])).unwrap();
        assert!(none.is_empty());
        assert_eq!(none.volume(), 0.0);
        assert_eq!(none.length_along(&d).unwrap(), 0.0);
        assert_eq!(none.reach_along(&d).unwrap(), Reach::OriginOutside);
    }
}
