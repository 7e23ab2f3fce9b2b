//! The free-flying IME, DME and MFE (SPEC §4.5) on buffers allocated once: [`ImeWorkspace`].
//!
//! Same sets, indices and errors as [`crate::ime()`] / [`crate::dme()`] on the [`crate::ImeTerms`]
//! of `J*`, `H*` and `M_p` = `W·S` (or `K`) on the task axes, by a shorter route for `M ≤ 6`:
//!
//! ```text
//! H* = L_H L_Hᵀ,  G = L_H⁻¹ J*ᵀ = Q_G R_G,  Λ* = R_G⁻¹ R_G⁻ᵀ      (Eq. 11 with H*; rank of R_G)
//! Q* = J*ᵀ + J*ᵀ Λ* M_p⁻¹                                         (Eq. 35)
//! w  = ∏ σᵢ(Q*) = |det R_Q|,  Q* = Q_Q R_Q                          (Eq. 13)
//! A  = L⁻¹ Q* = Q_A R_A,  R_A V = U Σ (one-sided Jacobi)            (Eq. 18: semi-axes 1/σᵢ, axes V)
//! ```
//!
//! At rest in orbit the bias is zero, so the center is 0 and the set is never empty.

use nalgebra::{DMatrix, DVector, Matrix6};
use spacearm_dynamics::linalg::cholesky_in_place;
use spacearm_dynamics::{Data, FreeFlying, Payload, effective_payload_of, free_flying_terms, jstar_hstar};
use spacearm_model::Model;

use crate::ellipsoid::Ellipsoid;
use crate::error::{CapabilityError, Result};
use crate::model_task::{Task, torque_limits};
use crate::operational_space::SINGULAR_JACOBIAN_RTOL;
use crate::payload_axes::{axes_of, effective_payload_on_axes_into};
use crate::small_linalg::{apply_qt, descending, frobenius, householder_qr, householder_qr_pivoted, jacobi_svd, right_singular, upper_inverse};
use crate::validate;
use crate::variant::ImeVariant;

/// Every buffer of the free-flying capability sets for one model and one [`Task`]: make it once
/// ([`ImeWorkspace::new`]), then [`ImeWorkspace::ime`], [`ImeWorkspace::dme`] and
/// [`ImeWorkspace::mfe`] allocate nothing (the result is the workspace's own [`Ellipsoid`]).
/// One per thread, like [`Data`].
#[derive(Debug, Clone)]
pub struct ImeWorkspace {
    task: Task,
    /// Joints `N` and task axes `M`; `t[..M]` the task rows of `J*`.
    n: usize,
    m: usize,
    t: [usize; 6],
    limits: DVector<f64>,
    /// The check of `limits`, reported where [`crate::ime()`] reports it.
    limits_check: Result<()>,
    /// `L_H` (N×N); `J*ᵀ` on the task rows, `G`, `J*ᵀΛ*`, `Q*`, `A` and a scratch copy (N×M).
    h_chol: DMatrix<f64>,
    jt: DMatrix<f64>,
    g: DMatrix<f64>,
    jt_lambda: DMatrix<f64>,
    q: DMatrix<f64>,
    a: DMatrix<f64>,
    scratch: DMatrix<f64>,
    out: Ellipsoid,
}

impl ImeWorkspace {
    /// Buffers for `model` and `task` (the torque limits are resolved here: errors for a joint
    /// without an effort limit when `task` takes them from the model).
    pub fn new(model: &Model, task: &Task) -> Result<Self> {
        let limits = torque_limits(model, &task.torque_limits)?;
        let n = model.nq();
        let (t, m) = axes_of(&task.axes, true);
        let limits_check = validate::torque_limits(&limits, n);
        let buf = || DMatrix::zeros(n, m);
        Ok(ImeWorkspace {
            task: task.clone(),
            n,
            m,
            t,
            limits,
            limits_check,
            h_chol: DMatrix::zeros(n, n),
            jt: buf(),
            g: buf(),
            jt_lambda: buf(),
            q: buf(),
            a: buf(),
            scratch: buf(),
            out: Ellipsoid::with_dim(m),
        })
    }

    /// The task this workspace was made for.
    pub fn task(&self) -> &Task {
        &self.task
    }

    /// The last result.
    pub fn ellipsoid(&self) -> &Ellipsoid {
        &self.out
    }

    /// The free-flying IME at `q` (as [`crate::free_flying::ime_at`]): `J*`, `H*`, `K` by
    /// [`free_flying_terms`], `M_p` = `W·S` of `payload` on the task axes, then the kernel.
    pub fn ime(&mut self, model: &Model, data: &mut Data, q: &[f64], payload: &Payload, variant: ImeVariant) -> Result<&Ellipsoid> {
        let ff = free_flying_terms(model, data, q, self.task.frame)?;
        let ws = effective_payload_of(ff, payload)?;
        let mp = effective_payload_on_axes_into(&ws, &self.task.axes)?;
        self.solve(ff, Some(&mp), variant)
    }

    /// The free-flying MFE at `q` (as [`crate::free_flying::mfe_at`]): the IME with `M_p = K`.
    pub fn mfe(&mut self, model: &Model, data: &mut Data, q: &[f64], variant: ImeVariant) -> Result<&Ellipsoid> {
        let ff = free_flying_terms(model, data, q, self.task.frame)?;
        let mp = effective_payload_on_axes_into(&ff.k, &self.task.axes)?;
        self.solve(ff, Some(&mp), variant)
    }

    /// The free-flying DME at `q` (as [`crate::free_flying::dme_at`]); needs `J*`, `H*` only.
    pub fn dme(&mut self, model: &Model, data: &mut Data, q: &[f64], variant: ImeVariant) -> Result<&Ellipsoid> {
        let ff = jstar_hstar(model, data, q, self.task.frame)?;
        self.solve(ff, None, variant)
    }

    /// The kernel on precomputed terms: `J*` (its task rows), `H*` of `ff`, and `mp` the payload
    /// inertia on the task axes (leading M×M block; e.g. [`effective_payload_on_axes_into`] of
    /// `W·S`), or `None` for the DME (`A = L⁻¹ J*ᵀ Λ*`).
    pub fn solve(&mut self, ff: &FreeFlying, mp: Option<&Matrix6<f64>>, variant: ImeVariant) -> Result<&Ellipsoid> {
        let (n, m) = (self.n, self.m);
        if ff.j_star.ncols() != n || n == 0 {
            return Err(CapabilityError::Shape {
                argument: "jacobian",
                found: format!("{}×{}", m, ff.j_star.ncols()),
                expected: format!("M×N with M ≥ 1 task axes and N = {n} ≥ 1 joints (the workspace's model)"),
            });
        }
        for i in 0..n {
            for k in 0..m {
                self.jt[(i, k)] = ff.j_star[(self.t[k], i)];
            }
        }
        finite("jacobian", &self.jt, true)?;
        finite("mass_matrix", &ff.h_star, false)?;
        self.limits_check.clone()?;
        // H* = L_H L_Hᵀ (the checks of validate::spd).
        self.h_chol.copy_from(&ff.h_star);
        spd_factor(&mut self.h_chol, n, ff.h_star.amax(), "mass_matrix")?;
        let mp_chol = match mp {
            Some(mp) => {
                let mut l = *mp;
                let scale = (0..m).flat_map(|i| (0..m).map(move |j| (i, j))).map(|ij| mp[ij].abs()).fold(0.0, f64::max);
                if !mp.iter().all(|x| x.is_finite()) {
                    return Err(CapabilityError::NotPositiveDefinite { argument: "payload" });
                }
                spd_factor(&mut l, m, scale, "payload")?;
                Some(l)
            }
            None => None,
        };
        // G = L_H⁻¹ J*ᵀ; Λ*⁻¹ = GᵀG = R_Gᵀ R_G.
        self.g.copy_from(&self.jt);
        lower_solve(&self.h_chol, n, &mut self.g, m);
        let lambda = self.lambda(n, m)?;
        {
            // Column j of J*ᵀΛ* = Σ_k column k of J*ᵀ · Λ*[k, j] (contiguous columns).
            let jt = self.jt.as_slice();
            let out = self.jt_lambda.as_mut_slice();
            for j in 0..m {
                let oj = &mut out[j * n..(j + 1) * n];
                oj.fill(0.0);
                for k in 0..m {
                    let c = lambda[(k, j)];
                    for (o, x) in oj.iter_mut().zip(&jt[k * n..(k + 1) * n]) {
                        *o += x * c;
                    }
                }
            }
        }
        validate::finite_result("Jᵀ Λ", self.jt_lambda.iter())?;
        // Eq. 35: Q* = J*ᵀ + (J*ᵀΛ*) M_p⁻¹ (M_p symmetric: solve per row); the DME takes J*ᵀΛ*.
        match &mp_chol {
            Some(l) => {
                let mut inv = [0.0; 6];
                for (k, x) in inv.iter_mut().enumerate().take(m) {
                    *x = 1.0 / l[(k, k)];
                }
                for i in 0..n {
                    let mut x = [0.0; 6];
                    for (k, xk) in x.iter_mut().enumerate().take(m) {
                        *xk = self.jt_lambda[(i, k)];
                    }
                    chol_solve6(l, &inv, m, &mut x);
                    for k in 0..m {
                        self.q[(i, k)] = self.jt[(i, k)] + x[k];
                    }
                }
                validate::finite_result("Q", self.q.iter())?;
            }
            None => self.q.copy_from(&self.jt_lambda),
        }
        // Eq. 13: w = ∏σᵢ(Q) = |det R_Q| (n ≥ m here: the rank test passed).
        self.scratch.copy_from(&self.q);
        let mut tau = [0.0; 6];
        let r_q = householder_qr(&mut self.scratch, n, m, &mut tau);
        let index: f64 = (0..m).map(|i| r_q[(i, i)].abs()).product();
        if !index.is_finite() {
            return Err(CapabilityError::Numerical { what: "the impedance index" });
        }
        // A = L⁻¹ Q (Eqs. 15–17).
        {
            let lim = self.limits.as_slice();
            for (a, q) in self.a.as_mut_slice().chunks_exact_mut(n).zip(self.q.as_slice().chunks_exact(n)) {
                for ((a, q), l) in a.iter_mut().zip(q).zip(lim) {
                    *a = q / l;
                }
            }
        }
        let mut perm = [0, 1, 2, 3, 4, 5];
        let b = match variant {
            ImeVariant::Paper => householder_qr_pivoted(&mut self.a, n, m, &mut tau, &mut perm),
            ImeVariant::TorqueOptimal => self.torque_optimal(n, m)?,
        };
        let (sigma, w) = right_singular(&b, m).ok_or(CapabilityError::Numerical { what: "the SVD of a" })?;
        // A P = Q R: the right singular vectors of A are P w.
        let mut v = Matrix6::zeros();
        for j in 0..m {
            for k in 0..m {
                v[(perm[k], j)] = w[(k, j)];
            }
        }
        self.out.set_centered(&sigma, &v, &descending(&sigma, m), index);
        Ok(&self.out)
    }

    /// `Λ* = (GᵀG)⁻¹ = R_G⁻¹ R_G⁻ᵀ` (leading M×M) after the full-row-rank test of
    /// [`crate::SINGULAR_JACOBIAN_RTOL`] on `σ(G) = σ(R_G)`: decided by the bound
    /// `κ(R_G) ≤ ‖R_G‖_F ‖R_G⁻¹‖_F` when that is small, else by the singular values.
    fn lambda(&mut self, n: usize, m: usize) -> Result<Matrix6<f64>> {
        let r = if n >= m {
            self.scratch.copy_from(&self.g);
            let mut tau = [0.0; 6];
            householder_qr(&mut self.scratch, n, m, &mut tau)
        } else {
            let mut r = Matrix6::zeros(); // G padded with zero rows: σ(G) and zeros
            for i in 0..n {
                for j in 0..m {
                    r[(i, j)] = self.g[(i, j)];
                }
            }
            r
        };
        let r_inv = upper_inverse(&r, m);
        let bound = frobenius(&r, m) * frobenius(&r_inv, m);
        if n < m || !(bound.is_finite() && bound * SINGULAR_JACOBIAN_RTOL < 1.0) {
            let (sigma, _) = jacobi_svd(&r, m).ok_or(CapabilityError::Numerical { what: "the SVD of L_M⁻¹Jᵀ" })?;
            let tol = SINGULAR_JACOBIAN_RTOL * sigma[..m].iter().copied().fold(0.0, f64::max);
            let rank = sigma[..m].iter().filter(|&&s| s > tol).count();
            if rank < m {
                return Err(CapabilityError::SingularJacobian { rank, task_dim: m });
            }
        }
        let mut lambda = Matrix6::zeros();
        for i in 0..m {
            for j in 0..m {
                lambda[(i, j)] = (i.max(j)..m).map(|k| r_inv[(i, k)] * r_inv[(j, k)]).sum();
            }
        }
        validate::finite_result("Λ", lambda.iter())?;
        Ok(lambda)
    }

    /// SPEC §2.3: `Yᵀ A` (M×M) with `Y` an orthonormal basis of `range(L H*⁻¹ J*ᵀ)` (QR).
    fn torque_optimal(&mut self, n: usize, m: usize) -> Result<Matrix6<f64>> {
        // H*⁻¹ J*ᵀ = L_H⁻ᵀ G.
        self.scratch.copy_from(&self.g);
        upper_solve(&self.h_chol, n, &mut self.scratch, m);
        for i in 0..n {
            for k in 0..m {
                self.scratch[(i, k)] *= self.limits[i];
            }
        }
        validate::finite_result("L M⁻¹ Jᵀ", self.scratch.iter())?;
        let mut tau = [0.0; 6];
        householder_qr(&mut self.scratch, n, m, &mut tau);
        apply_qt(&self.scratch, &tau, n, m, &mut self.a);
        let mut b = Matrix6::zeros();
        for i in 0..m {
            for j in 0..m {
                b[(i, j)] = self.a[(i, j)];
            }
        }
        Ok(b)
    }
}

/// Errors on the first non-finite entry (`transposed`: `x` holds `Jᵀ`, report `J`'s position).
fn finite(argument: &'static str, x: &DMatrix<f64>, transposed: bool) -> Result<()> {
    for c in 0..x.ncols() {
        for r in 0..x.nrows() {
            let value = x[(r, c)];
            if !value.is_finite() {
                let (r, c) = if transposed { (c, r) } else { (r, c) };
                return Err(CapabilityError::NonFinite { argument, position: format!("row {r}, column {c}"), value });
            }
        }
    }
    Ok(())
}

/// Cholesky in place with the acceptance test of `validate::spd`: every pivot² > ε · `scale`.
fn spd_factor<R: nalgebra::Dim, C: nalgebra::Dim, S: nalgebra::RawStorageMut<f64, R, C>>(
    a: &mut nalgebra::Matrix<f64, R, C, S>,
    n: usize,
    scale: f64,
    argument: &'static str,
) -> Result<()> {
    cholesky_in_place(a, n).map_err(|_| CapabilityError::NotPositiveDefinite { argument })?;
    let min_pivot = (0..n).map(|i| a[(i, i)]).fold(f64::INFINITY, f64::min);
    if min_pivot > 0.0 && min_pivot * min_pivot > f64::EPSILON * scale { Ok(()) } else { Err(CapabilityError::NotPositiveDefinite { argument }) }
}

/// `b ← L⁻¹ b` (leading `n` rows, `m` columns), `L` the lower triangle of `l` (column-oriented:
/// each step reads one contiguous column of `L`; the pivots' reciprocals computed once).
fn lower_solve(l: &DMatrix<f64>, n: usize, b: &mut DMatrix<f64>, m: usize) {
    let (ldl, ldb) = (l.nrows(), b.nrows());
    let l = l.as_slice();
    let mut inv = [0.0f64; 64];
    let inv = if n <= 64 { &mut inv[..n] } else { return lower_solve_slow(l, ldl, n, b, m) };
    for (i, x) in inv.iter_mut().enumerate() {
        *x = 1.0 / l[i * ldl + i];
    }
    let b = b.as_mut_slice();
    for c in 0..m {
        let col = &mut b[c * ldb..c * ldb + n];
        for k in 0..n {
            let x = col[k] * inv[k];
            col[k] = x;
            let lk = &l[k * ldl + k + 1..k * ldl + n];
            for (bi, li) in col[k + 1..].iter_mut().zip(lk) {
                *bi -= li * x;
            }
        }
    }
}

/// [`lower_solve`] for more than 64 joints.
fn lower_solve_slow(l: &[f64], ldl: usize, n: usize, b: &mut DMatrix<f64>, m: usize) {
    for c in 0..m {
        for k in 0..n {
            let x = b[(k, c)] / l[k * ldl + k];
            b[(k, c)] = x;
            for i in k + 1..n {
                b[(i, c)] -= l[k * ldl + i] * x;
            }
        }
    }
}

/// `b ← L⁻ᵀ b`.
fn upper_solve(l: &DMatrix<f64>, n: usize, b: &mut DMatrix<f64>, m: usize) {
    for c in 0..m {
        for i in (0..n).rev() {
            let mut s = b[(i, c)];
            for k in i + 1..n {
                s -= l[(k, i)] * b[(k, c)];
            }
            b[(i, c)] = s / l[(i, i)];
        }
    }
}

/// `x ← (L Lᵀ)⁻¹ x` for the leading `m × m` factor `l`, `inv` the reciprocals of its pivots.
fn chol_solve6(l: &Matrix6<f64>, inv: &[f64; 6], m: usize, x: &mut [f64; 6]) {
    for i in 0..m {
        let mut s = x[i];
        for k in 0..i {
            s -= l[(i, k)] * x[k];
        }
        x[i] = s * inv[i];
    }
    for i in (0..m).rev() {
        let mut s = x[i];
        for k in i + 1..m {
            s -= l[(k, i)] * x[k];
        }
        x[i] = s * inv[i];
    }
}
