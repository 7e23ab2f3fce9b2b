//! The free-flying IME, DME and MFE (docs/theory.md §4.5) on buffers allocated once: [`ImeWorkspace`].
//!
//! Same sets, indices and errors as [`crate::ime()`] / [`crate::dme()`] on the [`crate::ImeTerms`]
//! of `J*`, `H*` and `M_p` = `W·S` (or `K`) on the task axes, by a shorter route for `M ≤ 6`:
//!
//! ```text
//! H* = L_H L_Hᵀ,  G = L_H⁻¹ J*ᵀ = Q_G R_G                          (Eq. 11 with H*; rank of R_G)
//! Q* = J*ᵀ (I + Λ* M_p⁻¹) = L_H Q_G (R_G + R_G⁻ᵀ M_p⁻¹)            (Eq. 35; module torque_map)
//! A  = L⁻¹ Q*,  A P = Q_A R_A,  R_A V = U Σ (one-sided Jacobi)      (Eq. 18: semi-axes 1/σᵢ, axes P V)
//! w  = ∏ σᵢ(Q*) = ∏ σᵢ(A) · ∏ σᵢ(L Q_A)                             (Eq. 13)
//! ```
//!
//! One orthogonal route for every posture: two Householder QRs (of `G` and of `A`, N×M) and one
//! Jacobi SVD of an M×M triangle, no Gram matrix of a posture-dependent matrix, `Λ*` never
//! formed. The work is `O(N² M)` for `L_H` and the products with it (as `H*` itself), `O(N M²)`
//! for the rest.
//!
//! At rest in orbit the bias is zero, so the center is 0 and the set is never empty.
//!
//! The same kernel serves a fixed base (module `fixed`, through [`crate::CapabilityWorkspace`]):
//! `J`, `M` in place of `J*`, `H*`, and the bias `b = C + G − Jᵀ Λ v` (`v = J̇q̇ − a_grav` on the
//! task rows for the IME, `J̇q̇` for the DME; docs/theory.md §2) with `Jᵀ Λ v = L_M Q_G R_G⁻ᵀ v`,
//! so the centre, the residual and the emptiness of docs/theory.md §2.1 come from `(A, L⁻¹ b)`
//! ([`Ellipsoid::set_torque_map`], the code of [`Ellipsoid::from_torque_map`]), and the zonotope
//! of §7 has the centre `−B⁻¹ Q_Gᵀ L_M⁻¹ b`.

mod fixed;

use nalgebra::{DMatrix, DVector, Matrix6, Matrix6xX};
use spacearm_dynamics::linalg::{
    Pivot, all_finite, apply_q, apply_qt, cholesky, cholesky_by_columns, cholesky_in_place, descending, frobenius, gram_accurate, gram_factor, householder_qr,
    lower_solve, right_singular, upper_inverse, upper_solve,
};
use spacearm_dynamics::opspace::{LambdaError, lambda_from_g};
use spacearm_dynamics::{Data, FreeFlyingTerms, JStarHStar, Payload, effective_payload_of, free_flying_terms, jstar_hstar, rotate_spatial};
use spacearm_model::Model;

use crate::ellipsoid::Ellipsoid;
use crate::error::{CapabilityError, Result};
use crate::free_flying::PAYLOAD_RANK_RTOL;
use crate::model_task::{Task, torque_limits};
use crate::operational_space::SINGULAR_JACOBIAN_RTOL;
use crate::payload_axes::{axes_of, effective_payload_on_axes_into};
use crate::polytope::{Polytope, PolytopeWorkspace};
use crate::rows;
use crate::torque_map::{self, PayloadSolve};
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
    /// `1 / τ^lim` per joint (`A = L⁻¹ Q`).
    limits_inv: Vec<f64>,
    /// `κ(L) = max τ^lim / min τ^lim`.
    limits_kappa: f64,
    /// `1 / (L_H)_ii`.
    h_inv: Vec<f64>,
    /// `L_H` (N×N); `J*ᵀ` on the task rows, `G`, `Q*`, `A` and a scratch copy (N×M).
    h_chol: DMatrix<f64>,
    jt: DMatrix<f64>,
    g: DMatrix<f64>,
    /// `G = Q_G R_G` in place (reflectors below the diagonal).
    qr_g: DMatrix<f64>,
    /// By rows (N × M, [`crate::rows`]): `G` and its QR, `Q*`, `A` and its QR, `L Q_A`.
    rows_g: Vec<f64>,
    rows_q: Vec<f64>,
    rows_a: Vec<f64>,
    rows_lq: Vec<f64>,
    q: DMatrix<f64>,
    a: DMatrix<f64>,
    scratch: DMatrix<f64>,
    out: Ellipsoid,
    /// The exact sets (docs/theory.md §7): the zonotope's generators `G` (M×N), a zero vector
    /// (the bias in orbit, N) and the polytope's own buffers.
    gens: DMatrix<f64>,
    zeros_n: DVector<f64>,
    poly: PolytopeWorkspace,
    /// A fixed base's bias (module `fixed`): `C + G` (the MFE: `G`), `b = C + G − Jᵀ Λ v`,
    /// `c = L⁻¹ b` (then `Yᵀ c` in its first `M` entries for the torque-optimal variant), the
    /// zonotope's centre (M) and `Qᵀc` scratch of the ellipsoid (N).
    nle: DVector<f64>,
    tau_bias: DVector<f64>,
    c: DVector<f64>,
    centre: DVector<f64>,
    qtc: DVector<f64>,
    /// The last payload and its `W_h⁻¹` in hand axes ([`Payload::spatial_inertia_inverse`];
    /// posture independent, rotated into world axes at each posture).
    payload_inverse: Option<(Payload, Option<Matrix6<f64>>)>,
}

impl ImeWorkspace {
    /// Buffers for `model` and `task`. The torque limits are resolved and checked here: errors
    /// name a given limit that is not finite and > 0 ([`CapabilityError::GivenTorqueLimit`]) or
    /// a joint without an effort limit when `task` takes them from the model.
    pub fn new(model: &Model, task: &Task) -> Result<Self> {
        let limits = torque_limits(model, &task.torque_limits)?;
        let n = model.nq();
        let (t, m) = axes_of(&task.axes, true);
        let buf = || DMatrix::zeros(n, m);
        Ok(ImeWorkspace {
            task: task.clone(),
            n,
            m,
            t,
            limits_inv: limits.iter().map(|l| 1.0 / l).collect(),
            limits_kappa: limits.max() / limits.min(),
            limits,
            h_inv: vec![0.0; n],
            h_chol: DMatrix::zeros(n, n),
            jt: buf(),
            g: buf(),
            qr_g: buf(),
            rows_g: vec![0.0; n * m],
            rows_q: vec![0.0; n * m],
            rows_a: vec![0.0; n * m],
            rows_lq: vec![0.0; n * m],
            q: buf(),
            a: buf(),
            scratch: buf(),
            out: Ellipsoid::with_dim(m),
            gens: DMatrix::zeros(m, n),
            zeros_n: DVector::zeros(n),
            poly: PolytopeWorkspace::new(),
            nle: DVector::zeros(n),
            tau_bias: DVector::zeros(n),
            c: DVector::zeros(n),
            centre: DVector::zeros(m),
            qtc: DVector::zeros(n),
            payload_inverse: None,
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
    /// [`free_flying_terms`], `M_p` = `W·S` of `payload` (hand frame, turned into world axes at
    /// the hand rotation of this posture, docs/theory.md §4.3) on the task axes, then the kernel.
    pub fn ime(&mut self, model: &Model, data: &mut Data, q: &[f64], payload: &Payload, variant: ImeVariant) -> Result<&Ellipsoid> {
        self.ime_to(model, data, q, payload, variant, Target::Ellipsoid)?;
        Ok(&self.out)
    }

    /// The exact IME at `q` (docs/theory.md §7; the set [`ImeWorkspace::ime`] bounds, over the
    /// torque box instead of the ball): the box section of `τ = Q* F` ([`ImeVariant::Paper`], and
    /// for `N = M`) or the forward zonotope ([`ImeVariant::TorqueOptimal`], generators
    /// `B⁻¹ Q_Gᵀ L_H⁻¹ L` from this kernel's factors). The same set as the generic path of
    /// [`crate::CapabilityWorkspace::evaluate_polytope`]; allocates nothing after the first call
    /// unless the polytope is degenerate enough for its vertex checks.
    pub fn ime_polytope(&mut self, model: &Model, data: &mut Data, q: &[f64], payload: &Payload, variant: ImeVariant) -> Result<&Polytope> {
        self.ime_to(model, data, q, payload, variant, Target::Polytope)?;
        Ok(self.poly.polytope())
    }

    /// [`ImeWorkspace::mfe`]'s exact set (as [`ImeWorkspace::ime_polytope`], `M_p = K`).
    pub fn mfe_polytope(&mut self, model: &Model, data: &mut Data, q: &[f64], variant: ImeVariant) -> Result<&Polytope> {
        self.mfe_to(model, data, q, variant, Target::Polytope)?;
        Ok(self.poly.polytope())
    }

    /// [`ImeWorkspace::dme`]'s exact set: hand accelerations within the torque box (the
    /// acceleration polytope `{J* H*⁻¹ τ}` for [`ImeVariant::TorqueOptimal`]).
    pub fn dme_polytope(&mut self, model: &Model, data: &mut Data, q: &[f64], variant: ImeVariant) -> Result<&Polytope> {
        let ff = jstar_hstar(model, data, q, self.task.frame)?;
        self.solve_with(&ff.j_star, &ff.h_star, PayloadTerm::None, variant, Target::Polytope, None)?;
        Ok(self.poly.polytope())
    }

    /// The polytope of the last `*_polytope` call.
    pub fn polytope(&self) -> &Polytope {
        self.poly.polytope()
    }

    fn ime_to(&mut self, model: &Model, data: &mut Data, q: &[f64], payload: &Payload, variant: ImeVariant, target: Target) -> Result<()> {
        let ff = free_flying_terms(model, data, q, self.task.frame)?;
        // (W·S)⁻¹ = W⁻¹ + K⁻¹ (Eq. 35) in closed form when both are safely invertible, so that
        // M_p⁻¹ = ((W·S)⁻¹)_tt; else the Schur complement of W·S = W − W (K + W)⁻¹ W.
        // (A sum of two positive definite matrices: no cancellation, unlike W − W (K + W)⁻¹ W,
        // which loses ε κ(W·S) along the weak directions of W·S.)
        let w_inv = match &self.payload_inverse {
            Some((p, w_inv)) if p == payload => *w_inv,
            _ => self.payload_inverse.insert((*payload, payload.spatial_inertia_inverse())).1,
        };
        // W⁻¹ in world axes: T W_h⁻¹ Tᵀ, T = diag(R, R) (the inverse of T W_h Tᵀ).
        let w_inv = w_inv.map(|w| rotate_spatial(&ff.hand_rotation, &w));
        if let (Some(w_inv), Some(k_inv)) = (w_inv, ff.k_inverse())
            && let Some(mp_inv) = task_block(&(w_inv + k_inv), &self.t, self.m)
        {
            return self.solve_with(&ff.j_star, &ff.h_star, PayloadTerm::Inverse(&mp_inv), variant, target, None);
        }
        let ws = effective_payload_any_mass(ff, payload)?;
        let mp = effective_payload_on_axes_into(&ws, &self.task.axes)?;
        self.solve_with(&ff.j_star, &ff.h_star, PayloadTerm::Inertia(&mp), variant, target, None)
    }

    /// The free-flying MFE at `q` (as [`crate::free_flying::mfe_at`]): the IME with `M_p = K`
    /// (`M_p⁻¹ = (K⁻¹)_tt` in closed form when `I_g` allows).
    pub fn mfe(&mut self, model: &Model, data: &mut Data, q: &[f64], variant: ImeVariant) -> Result<&Ellipsoid> {
        self.mfe_to(model, data, q, variant, Target::Ellipsoid)?;
        Ok(&self.out)
    }

    fn mfe_to(&mut self, model: &Model, data: &mut Data, q: &[f64], variant: ImeVariant, target: Target) -> Result<()> {
        let ff = free_flying_terms(model, data, q, self.task.frame)?;
        if let Some(mp_inv) = ff.k_inverse().and_then(|k_inv| task_block(&k_inv, &self.t, self.m)) {
            return self.solve_with(&ff.j_star, &ff.h_star, PayloadTerm::Inverse(&mp_inv), variant, target, None);
        }
        let mp = effective_payload_on_axes_into(&ff.k, &self.task.axes)?;
        self.solve_with(&ff.j_star, &ff.h_star, PayloadTerm::Inertia(&mp), variant, target, None)
    }

    /// The free-flying DME at `q` (as [`crate::free_flying::dme_at`]); needs `J*`, `H*` only.
    pub fn dme(&mut self, model: &Model, data: &mut Data, q: &[f64], variant: ImeVariant) -> Result<&Ellipsoid> {
        let ff = jstar_hstar(model, data, q, self.task.frame)?;
        self.solve(ff, None, variant)
    }

    /// The kernel on precomputed terms: `J*` (its task rows), `H*` of `ff`, and `mp` the payload
    /// inertia on the task axes (leading M×M block; e.g. [`effective_payload_on_axes_into`] of
    /// `W·S`), or `None` for the DME (`A = L⁻¹ J*ᵀ Λ*`).
    pub fn solve(&mut self, ff: &JStarHStar, mp: Option<&Matrix6<f64>>, variant: ImeVariant) -> Result<&Ellipsoid> {
        self.solve_with(&ff.j_star, &ff.h_star, mp.map_or(PayloadTerm::None, PayloadTerm::Inertia), variant, Target::Ellipsoid, None)?;
        Ok(&self.out)
    }

    /// The kernel on `j` (6 × N: `J*`, or a fixed base's `J`) and `h` (N × N: `H*`, or `M`).
    /// `bias`: `None` in orbit (`b = 0`); a fixed base's `Some(v)`, `b = C + G − Jᵀ Λ v` with
    /// `C + G` in `self.nle` (module `fixed`).
    fn solve_with(
        &mut self,
        j: &Matrix6xX<f64>,
        h: &DMatrix<f64>,
        mp: PayloadTerm<'_>,
        variant: ImeVariant,
        target: Target,
        bias: Option<[f64; 6]>,
    ) -> Result<()> {
        let (n, m) = (self.n, self.m);
        self.task_rows_of(j)?;
        let hs = h.as_slice();
        if !all_finite(hs) {
            finite("mass_matrix", h, false)?;
        }
        // H* = L_H L_Hᵀ (the checks of validate::spd).
        let h_chol = self.h_chol.as_mut_slice();
        h_chol.copy_from_slice(hs);
        let scale = hs.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let not_pd = CapabilityError::NotPositiveDefinite { argument: "mass_matrix" };
        let h_inv = &mut self.h_inv;
        // The dot-product form at the sizes of one arm, the column form (contiguous updates) for
        // long chains, where it is several times faster (`chain/*` benches of free_flying_ime).
        if n < CHOLESKY_BY_COLUMNS_FROM {
            cholesky(h_chol, n, n, 0.0, |j, r| h_inv[j] = r)
        } else {
            cholesky_by_columns(h_chol, n, n, 0.0, |j, r| h_inv[j] = r)
        }
        .map_err(|_| not_pd.clone())?;
        let h_chol = self.h_chol.as_slice();
        if !min_pivot_ok((0..n).map(|i| h_chol[i * n + i]), scale) {
            return Err(not_pd);
        }
        let mp_chol = match mp {
            PayloadTerm::Inertia(mp) => {
                let mut l = *mp;
                if let Some(k) = mp.iter().position(|x| !x.is_finite()) {
                    return Err(CapabilityError::NonFinite { argument: "payload", position: format!("row {}, column {}", k % 6, k / 6), value: mp[k] });
                }
                let scale = mp.as_slice().chunks_exact(6).take(m).flat_map(|c| &c[..m]).fold(0.0f64, |a, x| a.max(x.abs()));
                spd_factor(&mut l, m, scale, "payload").map_err(|_| CapabilityError::PayloadNotInvertibleOnAxes { axes: Some(self.task.axes) })?;
                Some(l)
            }
            PayloadTerm::Inverse(_) | PayloadTerm::None => None,
        };
        let mut mp_inv_diag = [0.0; 6];
        let payload = match (&mp, &mp_chol) {
            (_, Some(l)) => {
                for (k, x) in mp_inv_diag.iter_mut().enumerate().take(m) {
                    *x = 1.0 / l[(k, k)];
                }
                PayloadSolve::Cholesky { l, inv: &mp_inv_diag }
            }
            (PayloadTerm::Inverse(mp_inv), None) => PayloadSolve::Inverse(mp_inv),
            _ => PayloadSolve::None,
        };
        if matches!(variant, ImeVariant::Paper) && n >= m && target == Target::Ellipsoid && bias.is_none() {
            let dme = matches!(mp, PayloadTerm::None);
            return match m {
                1 => self.paper::<1>(payload, dme),
                2 => self.paper::<2>(payload, dme),
                3 => self.paper::<3>(payload, dme),
                4 => self.paper::<4>(payload, dme),
                5 => self.paper::<5>(payload, dme),
                _ => self.paper::<6>(payload, dme),
            }
            .map(|_| ());
        }
        // The torque-optimal variant (and the rank error when N < M), by columns.
        // G = L_H⁻¹ J*ᵀ = Q_G R_G (the copy in `qr_g`; the torque-optimal variant reads G).
        self.g.as_mut_slice().copy_from_slice(self.jt.as_slice());
        lower_solve(self.h_chol.as_slice(), n, &self.h_inv, n, self.g.as_mut_slice(), n);
        let rank_error = |e| match e {
            LambdaError::Rank { rank, .. } => CapabilityError::SingularJacobian { rank, task_dim: m },
            LambdaError::Numerical(what) => CapabilityError::Numerical { what },
            LambdaError::Shape => CapabilityError::Numerical { what: "Λ" },
        };
        if n < m {
            // Rank at most N < M: the generic rank test names the rank found.
            lambda_from_g(self.g.as_slice(), n, m, self.scratch.as_mut_slice(), SINGULAR_JACOBIAN_RTOL).map_err(rank_error)?;
            return Err(CapabilityError::SingularJacobian { rank: n, task_dim: m });
        }
        self.qr_g.as_mut_slice().copy_from_slice(self.g.as_slice());
        let mut tau_g = [0.0; 6];
        let (r_g, r_g_inv) = torque_map::factor_g(self.qr_g.as_mut_slice(), n, m, &mut tau_g, SINGULAR_JACOBIAN_RTOL).map_err(rank_error)?;
        // Eq. 35: Q* = L_H Q_G B, A = L⁻¹ Q* (module `torque_map`).
        let b = torque_map::core(&r_g, &r_g_inv, m, payload);
        torque_map::torque_map(self.h_chol.as_slice(), self.qr_g.as_slice(), &tau_g, &b, &self.limits_inv, n, m, self.q.as_mut_slice(), self.a.as_mut_slice());
        if !all_finite(self.q.as_slice()) {
            return Err(CapabilityError::Numerical { what: if matches!(mp, PayloadTerm::None) { "Jᵀ Λ" } else { "Q" } });
        }
        if let Some(v) = bias {
            // b = C + G − Jᵀ Λ v, Jᵀ Λ v = L_M Q_G R_G⁻ᵀ v (module `torque_map`).
            let y = self.tau_bias.as_mut_slice();
            y.fill(0.0);
            for (i, x) in y.iter_mut().enumerate().take(m) {
                *x = (0..=i).map(|k| r_g_inv[(k, i)] * v[k]).sum();
            }
            apply_q(self.qr_g.as_slice(), &tau_g, n, m, y);
            torque_map::lower_multiply(self.h_chol.as_slice(), n, y);
            for (x, g) in y.iter_mut().zip(self.nle.iter()) {
                *x = g - *x;
            }
            validate::finite_result(if matches!(mp, PayloadTerm::None) { "C + G − Jᵀ Λ J̇q̇" } else { "b" }, y.iter())?;
        }
        if target == Target::Polytope {
            return self.polytope_of(&b, &tau_g, variant, bias.is_some());
        }
        if bias.is_some() {
            return self.biased_ellipsoid(n, m, variant);
        }
        let b = self.torque_optimal(n, m, false)?;
        let (sigma, w) = right_singular(&b, m).ok_or(CapabilityError::Numerical { what: "the SVD of a" })?;
        let index = self.index(n, m)?;
        let perm = [0, 1, 2, 3, 4, 5];
        // A P = Q R: the right singular vectors of A are P w.
        let mut v = Matrix6::zeros();
        for j in 0..m {
            for k in 0..m {
                v[(perm[k], j)] = w[(k, j)];
            }
        }
        self.out.set_centered(&sigma, &v, &descending(&sigma, m), index);
        Ok(())
    }

    /// The exact set of the torque map `τ = Q* x` now in `q` (`Q* = L_H Q_G B`, Eq. 35; no bias
    /// in orbit): its box section for [`ImeVariant::Paper`] and for `N = M` (where the two
    /// agree), else the forward zonotope. Its map `F = (J* H*⁻¹ Q*)⁻¹ J* H*⁻¹ τ` (docs/theory.md
    /// §7) simplifies with `J* H*⁻¹ = Gᵀ L_H⁻¹`, `G = L_H⁻¹ J*ᵀ = Q_G R_G`: `J* H*⁻¹ Q* = R_Gᵀ B`,
    /// so `F = B⁻¹ Q_Gᵀ L_H⁻¹ τ` — generators `B⁻¹ Yᵀ L` with `Y = L_H⁻ᵀ Q_G` (N×M), no other
    /// factorization.
    ///
    /// With a fixed base's bias (`biased`: `b` in `tau_bias`) the box section is of `τ = Q x + b`
    /// and the zonotope has the centre `−B⁻¹ Yᵀ b` (the generic `−(J M⁻¹ X)⁻¹ J M⁻¹ b`).
    fn polytope_of(&mut self, b: &Matrix6<f64>, tau_g: &[f64; 6], variant: ImeVariant, biased: bool) -> Result<()> {
        let (n, m) = (self.n, self.m);
        let y_bias = if biased { &self.tau_bias } else { &self.zeros_n };
        if matches!(variant, ImeVariant::Paper) || n == m {
            self.poly.box_section(&self.q, y_bias, &self.limits)?;
            return Ok(());
        }
        // Y = L_H⁻ᵀ Q_G: the thin Q_G (Q applied to [I; 0]), then the back substitution.
        let y = self.scratch.as_mut_slice();
        y.fill(0.0);
        for j in 0..m {
            y[j * n + j] = 1.0;
        }
        apply_q(self.qr_g.as_slice(), tau_g, n, m, y);
        upper_solve(self.h_chol.as_slice(), n, &self.h_inv, n, y, n);
        // B⁻¹ (leading M×M block; identity on the rest).
        let mut b6 = *b;
        for i in m..6 {
            b6[(i, i)] = 1.0;
        }
        let b_inv = b6.try_inverse().ok_or(CapabilityError::Numerical { what: "the forward map B⁻¹ of the zonotope" })?;
        for (i, (mut col, lim)) in self.gens.column_iter_mut().zip(self.limits.iter()).enumerate() {
            for (r, g) in col.iter_mut().enumerate() {
                *g = lim * (0..m).map(|k| b_inv[(r, k)] * y[k * n + i]).sum::<f64>();
            }
        }
        self.centre.fill(0.0);
        if biased {
            let mut yb = [0.0; 6];
            for (r, x) in yb.iter_mut().enumerate().take(m) {
                *x = y[r * n..(r + 1) * n].iter().zip(self.tau_bias.iter()).map(|(a, b)| a * b).sum();
            }
            for (k, c) in self.centre.iter_mut().enumerate() {
                *c = -(0..m).map(|r| b_inv[(k, r)] * yb[r]).sum::<f64>();
            }
        }
        if !all_finite(self.gens.as_slice()) || !all_finite(self.centre.as_slice()) {
            return Err(CapabilityError::Numerical { what: "the zonotope generators" });
        }
        self.poly.zonotope(&self.gens, &self.centre)?;
        Ok(())
    }

    /// `J`'s task rows transposed into `jt` (column `k` = row `t_k` of `j`, 6 × N), checked finite.
    fn task_rows_of(&mut self, j: &Matrix6xX<f64>) -> Result<()> {
        let (n, m) = (self.n, self.m);
        if j.ncols() != n || n == 0 {
            return Err(CapabilityError::Shape {
                argument: "jacobian",
                found: format!("{}×{}", m, j.ncols()),
                expected: format!("M×N with M ≥ 1 task axes and N = {n} ≥ 1 joints (the workspace's model)"),
            });
        }
        let js = j.as_slice();
        for (k, col) in self.jt.as_mut_slice().chunks_exact_mut(n).enumerate() {
            let row = self.t[k];
            for (x, j) in col.iter_mut().zip(js.chunks_exact(6)) {
                *x = j[row];
            }
        }
        if !all_finite(self.jt.as_slice()) {
            finite("jacobian", &self.jt, true)?;
        }
        Ok(())
    }

    /// The set `{x : ‖A x + c‖ ≤ 1}` of a fixed base (docs/theory.md §2.1) into `out`, with
    /// `Q` in `q`, `A = L⁻¹ Q` in `a` (and `G = L_M⁻¹ Jᵀ` in `g`), `b` in `tau_bias`: `c = L⁻¹ b`,
    /// the torque-optimal variant's `(Yᵀ A, Yᵀ c)` (docs/theory.md §2.3), the index `w(Q)`.
    fn biased_ellipsoid(&mut self, n: usize, m: usize, variant: ImeVariant) -> Result<()> {
        for ((c, b), r) in self.c.iter_mut().zip(self.tau_bias.iter()).zip(&self.limits_inv) {
            *c = b * r;
        }
        let index = self.index(n, m)?;
        match variant {
            ImeVariant::Paper => self.out.set_torque_map(self.a.as_slice(), self.c.as_slice(), n, self.scratch.as_mut_slice(), self.qtc.as_mut_slice())?,
            ImeVariant::TorqueOptimal => {
                let ya = self.torque_optimal(n, m, true)?;
                let mut a = [0.0; 36];
                for j in 0..m {
                    for i in 0..m {
                        a[j * m + i] = ya[(i, j)];
                    }
                }
                let (mut qr, mut qtc) = ([0.0; 36], [0.0; 6]);
                self.out.set_torque_map(&a[..m * m], &self.c.as_slice()[..m], m, &mut qr, &mut qtc)?;
            }
        }
        self.out.set_index(Some(index));
        Ok(())
    }

    /// The paper's IME (and the DME, MFE) by rows ([`crate::rows`], `M` task axes, `N ≥ M`), the
    /// route of the module documentation; `jt` and `h_chol`, `h_inv` are filled.
    fn paper<const M: usize>(&mut self, payload: PayloadSolve<'_>, dme: bool) -> Result<&Ellipsoid> {
        let n = self.n;
        let rank_error = |e| match e {
            LambdaError::Rank { rank, .. } => CapabilityError::SingularJacobian { rank, task_dim: M },
            LambdaError::Numerical(what) => CapabilityError::Numerical { what },
            LambdaError::Shape => CapabilityError::Numerical { what: "Λ" },
        };
        let l_h = self.h_chol.as_slice();
        // G = L_H⁻¹ J*ᵀ = Q_G R_G.
        let (g, _) = self.rows_g[..n * M].as_chunks_mut::<M>();
        let jt = self.jt.as_slice();
        for (i, row) in g.iter_mut().enumerate() {
            for (k, x) in row.iter_mut().enumerate() {
                *x = jt[k * n + i];
            }
        }
        rows::lower_solve(l_h, &self.h_inv, g);
        let mut tau_g = [0.0; 6];
        let r_g = rows::householder_qr(g, &mut tau_g, None);
        let (r_g, r_g_inv) = torque_map::rank_checked_m::<M>(r_g, SINGULAR_JACOBIAN_RTOL).map_err(rank_error)?;
        // Q* = L_H Q_G B (Eq. 35), A = L⁻¹ Q*.
        let b = torque_map::core_m::<M>(&r_g, &r_g_inv, payload);
        let (q, _) = self.rows_q[..n * M].as_chunks_mut::<M>();
        q.fill([0.0; M]);
        for (i, row) in q.iter_mut().enumerate().take(M) {
            for (j, x) in row.iter_mut().enumerate() {
                *x = b[(i, j)];
            }
        }
        rows::apply_q(g, &tau_g, q);
        rows::lower_multiply(l_h, q);
        if !all_finite(q.as_flattened()) {
            return Err(CapabilityError::Numerical { what: if dme { "Jᵀ Λ" } else { "Q" } });
        }
        let (a, _) = self.rows_a[..n * M].as_chunks_mut::<M>();
        for ((a, q), r) in a.iter_mut().zip(q.iter()).zip(&self.limits_inv) {
            for (x, y) in a.iter_mut().zip(q) {
                *x = y * r;
            }
        }
        // A P = Q_A R_A (column pivoting grades R_A), then one-sided Jacobi on R_A.
        let (mut tau, mut perm) = ([0.0; 6], [0; 6]);
        let r = rows::householder_qr(a, &mut tau, Some(&mut perm));
        let (sigma, w) = right_singular(&r, M).ok_or(CapabilityError::Numerical { what: "the SVD of a" })?;
        // Eq. 13 with Q* = L A = L Q_A R_A: w = ∏ σᵢ(A) · ∏ σᵢ(L Q_A), the second factor (τ^lim)^M
        // for equal limits, else |det R| of L Q_A (κ ≤ κ(L)) by Cholesky of its Gram matrix when
        // κ(L) allows (`gram_accurate`, the same for every posture), else by its QR.
        let mut index: f64 = sigma[..M].iter().product();
        if self.limits_kappa == 1.0 {
            index *= self.limits[0].powi(M as i32);
        } else {
            let (lq, _) = self.rows_lq[..n * M].as_chunks_mut::<M>();
            lq.fill([0.0; M]);
            for (j, row) in lq.iter_mut().enumerate().take(M) {
                row[j] = 1.0;
            }
            rows::apply_q(a, &tau, lq);
            for (row, l) in lq.iter_mut().zip(self.limits.iter()) {
                for x in row {
                    *x *= l;
                }
            }
            let mut s = rows::gram(lq);
            let by_gram = gram_accurate(self.limits_kappa, n, M) && cholesky(s.as_mut_slice(), 6, M, 0.0, |_, _| ()).is_ok();
            let r = if by_gram { s } else { rows::householder_qr(lq, &mut [0.0; 6], None) };
            index *= (0..M).map(|i| r[(i, i)].abs()).product::<f64>();
        }
        if !index.is_finite() {
            return Err(CapabilityError::Numerical { what: "the impedance index" });
        }
        // A P = Q R: the right singular vectors of A are P w.
        let mut v = Matrix6::zeros();
        for j in 0..M {
            for k in 0..M {
                v[(perm[k], j)] = w[(k, j)];
            }
        }
        self.out.set_centered_m::<M>(&sigma, &v, &descending(&sigma, M), index);
        Ok(&self.out)
    }

    /// Eq. 13 on `Q*` itself (`q`, n ≥ m): `w = |det R_Q|`, `R_Q` by Cholesky of `QᵀQ` when
    /// `κ(Q)` (bounded from `R_Q`) allows, else by Householder QR.
    fn index(&mut self, n: usize, m: usize) -> Result<f64> {
        let fast = gram_factor(self.q.as_slice(), n, m).filter(|r| gram_accurate(frobenius(r, m) * frobenius(&upper_inverse(r, m), m), n, m));
        let r = match fast {
            Some(r) => r,
            None => {
                self.scratch.as_mut_slice().copy_from_slice(self.q.as_slice());
                let mut tau = [0.0; 6];
                householder_qr(self.scratch.as_mut_slice(), n, m, &mut tau)
            }
        };
        let index: f64 = (0..m).map(|i| r[(i, i)].abs()).product();
        if index.is_finite() { Ok(index) } else { Err(CapabilityError::Numerical { what: "the impedance index" }) }
    }

    /// docs/theory.md §2.3: `Yᵀ A` (M×M) with `Y` an orthonormal basis of `range(L H*⁻¹ J*ᵀ)` (QR);
    /// `with_c`: also `c ← Qᵀ c` in place (`Yᵀ c` its first `M` entries).
    fn torque_optimal(&mut self, n: usize, m: usize, with_c: bool) -> Result<Matrix6<f64>> {
        // H*⁻¹ J*ᵀ = L_H⁻ᵀ G.
        let d = self.scratch.as_mut_slice();
        d.copy_from_slice(self.g.as_slice());
        upper_solve(self.h_chol.as_slice(), n, &self.h_inv, n, d, n);
        for col in d.chunks_exact_mut(n) {
            for (x, l) in col.iter_mut().zip(self.limits.iter()) {
                *x *= l;
            }
        }
        validate::finite_result("L M⁻¹ Jᵀ", d.iter())?;
        let mut tau = [0.0; 6];
        householder_qr(d, n, m, &mut tau);
        apply_qt(d, &tau, n, m, self.a.as_mut_slice());
        if with_c {
            apply_qt(d, &tau, n, m, self.c.as_mut_slice());
        }
        let mut b = Matrix6::zeros();
        for i in 0..m {
            for j in 0..m {
                b[(i, j)] = self.a[(i, j)];
            }
        }
        Ok(b)
    }
}

/// `W·S = W (K + W)⁻¹ K` (Eq. 35) of the hand-frame `payload` (in world axes at this posture,
/// docs/theory.md §4.3) for any finite mass: the same matrix is `W − W (K + W)⁻¹ W`
/// ([`effective_payload_of`]), which rounds to `ε‖W‖`, and `K − K (K + W)⁻¹ K` (since
/// `K (K + W)⁻¹ (K + W) = K`), which rounds to `ε‖K‖`; the one with the smaller of `W` and `K`
/// (by trace) keeps full precision, so a payload of 1e200 kg gives `W·S ≈ K`, the MFE's
/// inertia, instead of the noise of `1e200 − 1e200`. Errors when `W` itself overflows.
fn effective_payload_any_mass(ff: &FreeFlyingTerms, payload: &Payload) -> Result<Matrix6<f64>> {
    let w = payload.spatial_inertia_world(&ff.hand_rotation);
    if !all_finite(w.as_slice()) {
        return Err(CapabilityError::PayloadTooLarge { mass: payload.mass() });
    }
    if w.trace() <= ff.k.trace() {
        return Ok(effective_payload_of(ff, payload)?);
    }
    // K + W = L Lᵀ, Y = L⁻¹ K: W·S = K − YᵀY.
    let too_large = || CapabilityError::PayloadTooLarge { mass: payload.mass() };
    let chol = nalgebra::Cholesky::new(ff.k + w).ok_or(CapabilityError::Dynamics(spacearm_dynamics::DynamicsError::NotPositiveDefinite {
        what: "K + W",
        pivot: 0,
        value: 0.0,
        hint: "K (the locked robot at the hand) must be positive definite and W positive semidefinite",
    }))?;
    let y = chol.l().solve_lower_triangular(&ff.k).ok_or_else(too_large)?;
    let yty = y.transpose() * y;
    let ws = Matrix6::from_fn(|r, c| 0.5 * (ff.k[(r, c)] + ff.k[(c, r)]) - 0.5 * (yty[(r, c)] + yty[(c, r)]));
    // W·S = W (K + W)⁻¹ K = K (K + W)⁻¹ W lives in range(W): project the rounding of K − YᵀY
    // (ε‖K‖) off W's null space (a point mass's rotations), which the W form keeps exactly zero.
    let eig = w.symmetric_eigen();
    let cutoff = PAYLOAD_RANK_RTOL * eig.eigenvalues.amax();
    let mut p = Matrix6::identity();
    for i in 0..6 {
        if eig.eigenvalues[i] <= cutoff {
            let v = eig.eigenvectors.column(i);
            p -= v * v.transpose();
        }
    }
    let ws = p * ws * p;
    let ws = (ws + ws.transpose()) * 0.5;
    if all_finite(ws.as_slice()) { Ok(ws) } else { Err(too_large()) }
}

/// The number of joints from which `H*` is factored by [`cholesky_by_columns`].
const CHOLESKY_BY_COLUMNS_FROM: usize = 16;

/// What the kernel knows of the payload on the task axes.
/// What [`ImeWorkspace::solve_with`] computes: the ellipsoid, or the exact polytope.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Target {
    Ellipsoid,
    Polytope,
}

enum PayloadTerm<'a> {
    /// The DME: no payload.
    None,
    /// `M_p` (leading `M × M`).
    Inertia(&'a Matrix6<f64>),
    /// `M_p⁻¹` (leading `M × M`), positive definite by construction.
    Inverse(&'a Matrix6<f64>),
}

/// The task block `x_tt` (leading `m × m`) of a 6×6 `x`, `None` if it is not finite.
fn task_block(x: &Matrix6<f64>, t: &[usize; 6], m: usize) -> Option<Matrix6<f64>> {
    let mut out = Matrix6::zeros();
    for i in 0..m {
        for j in 0..m {
            out[(i, j)] = x[(t[i], t[j])];
        }
    }
    all_finite(out.as_slice()).then_some(out)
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
fn spd_factor<R: nalgebra::Dim, C: nalgebra::Dim, S: nalgebra::RawStorageMut<f64, R, C> + nalgebra::IsContiguous>(
    a: &mut nalgebra::Matrix<f64, R, C, S>,
    n: usize,
    scale: f64,
    argument: &'static str,
) -> Result<()> {
    cholesky_in_place(a, n).map_err(|_: Pivot| CapabilityError::NotPositiveDefinite { argument })?;
    if min_pivot_ok((0..n).map(|i| a[(i, i)]), scale) { Ok(()) } else { Err(CapabilityError::NotPositiveDefinite { argument }) }
}

/// The acceptance test of `validate::spd` on the Cholesky pivots `L_ii`: every `L_ii² > ε · scale`.
fn min_pivot_ok(pivots: impl Iterator<Item = f64>, scale: f64) -> bool {
    let min_pivot = pivots.fold(f64::INFINITY, f64::min);
    min_pivot > 0.0 && min_pivot * min_pivot > f64::EPSILON * scale
}
