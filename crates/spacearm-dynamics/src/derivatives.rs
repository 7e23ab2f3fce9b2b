//! Exact derivatives of the generalized Jacobian and inertia with respect to the joint positions,
//! `∂J*/∂q_k` and `∂H*/∂q_k`, and of the locked inertia at the hand `∂K/∂q_k` (docs/theory.md
//! §4.3, "Derivatives of J* and H*"), analytic, not finite differences.
//!
//! Everything is formed in base coordinates (`⁰`, see [`Data`]), where the base frame does not
//! move when a joint does: moving `q_k` by `dq` moves the subtree of joint `k` rigidly with the
//! twist `⁰S_k dq` and leaves every other body in place. A motion vector `m`, a force `f` and an
//! inertia `I` attached to the subtree therefore change at the rates (RBDA §2.9, §2.13;
//! Carpentier & Mansard 2018, "Analytical derivatives of rigid body dynamics algorithms")
//!
//! ```text
//! ∂m = S_k ×ₘ m,    ∂f = S_k ×* f,    ∂I = S_k ×* I − I S_k ×ₘ
//! ```
//!
//! which, with the CRBA's `M_ij = ⁰Sᵢᵀ ⁰Iᶜⱼ ⁰Sⱼ` (i ⪯ j), the hand Jacobian's columns `⁰Sᵢ`
//! moved to the hand point, and the product rule on `J* = J_m − J_b X`, `H* = H_m − H_bmᵀ X`,
//! `X = H_b⁻¹ H_bm`, give every term.

use nalgebra::{Cholesky, DMatrix, Matrix3, Matrix6, Matrix6xX, Vector3, Vector6};
use spacearm_model::{FrameId, Model};

use crate::data::Data;
use crate::error::DynamicsError;
use crate::free_flying::{BaseBlock, fill_jstar_hstar};
use crate::kinematics::frame_pose_updated;
use crate::payload::Payload;
use crate::spatial::{Force, SpatialInertia};

/// `∂J*/∂q_k`, `∂H*/∂q_k` and `∂K/∂q_k`, `k = 0..n`, of one hand frame at one posture
/// ([`free_flying_derivatives`]).
///
/// Units: a column of `J*` maps a joint rate to the hand twist (`[v; ω]`, world axes at the hand
/// point), and `∂J*/∂q_k` is its change per rad of a revolute `q_k` (per m of a prismatic one);
/// `∂H*/∂q_k` is in kg·m² per rad for revolute rows and columns (kg·m, kg for prismatic ones),
/// again per rad or m of `q_k`; `∂K/∂q_k` has `K`'s blocks (kg, kg·m, kg·m²) per rad or m.
/// Each `∂H*/∂q_k` and `∂K/∂q_k` is exactly symmetric.
#[derive(Debug, Clone)]
pub struct FreeFlyingDerivatives {
    frame: FrameId,
    /// `∂J*/∂q_k` (6 × n each, world axes).
    dj_star: Vec<Matrix6xX<f64>>,
    /// `∂H*/∂q_k` (n × n each).
    dh_star: Vec<DMatrix<f64>>,
    /// `∂K/∂q_k` (6 × 6 each, world axes at the hand point).
    dk: Vec<Matrix6<f64>>,
    /// `K` and the hand rotation (world ← hand) at this posture, for [`Self::effective_payload_derivatives_into`].
    k: Matrix6<f64>,
    hand_rotation: Matrix3<f64>,
    /// The hand's angular rate per unit `q_k` at a fixed base (world axes; zero unless `k ⪯ hand`).
    hand_omega: Vec<Vector3<f64>>,
    scratch: Scratch,
}

/// Per-call buffers, sized on the first call.
#[derive(Debug, Clone)]
struct Scratch {
    /// `⁰Iᶜⱼ`: the composite inertia of the subtree of joint j, base coordinates.
    ic: Vec<SpatialInertia>,
    /// `⁰Fⱼ = ⁰Iᶜⱼ ⁰Sⱼ` (the column `H_bj` of the mass matrix).
    f: Vec<Force>,
    /// Joint i is in the subtree of the current `k` (`k ⪯ i`).
    sub: Vec<bool>,
    /// The strict ancestors of the current `k`, nearest first.
    anc: Vec<usize>,
    /// Joint i moves the hand body (`i ⪯ hand`).
    on_hand: Vec<bool>,
    /// `∂H_bm/∂q_k` (6 × n).
    dhbm: Matrix6xX<f64>,
    /// `D = ∂H_bm − ∂H_b X`, then `∂X = H_b⁻¹ D` (6 × n).
    d: Matrix6xX<f64>,
}

impl Default for FreeFlyingDerivatives {
    /// Empty (sized by the first [`free_flying_derivatives`] call); allocates nothing.
    fn default() -> Self {
        FreeFlyingDerivatives {
            frame: FrameId(0),
            dj_star: Vec::new(),
            dh_star: Vec::new(),
            dk: Vec::new(),
            k: Matrix6::zeros(),
            hand_rotation: Matrix3::identity(),
            hand_omega: Vec::new(),
            scratch: Scratch {
                ic: Vec::new(),
                f: Vec::new(),
                sub: Vec::new(),
                anc: Vec::new(),
                on_hand: Vec::new(),
                dhbm: Matrix6xX::zeros(0),
                d: Matrix6xX::zeros(0),
            },
        }
    }
}

impl FreeFlyingDerivatives {
    /// The hand frame these were computed for.
    pub fn frame(&self) -> FrameId {
        self.frame
    }
    /// The number of joints `n`.
    pub fn n(&self) -> usize {
        self.dh_star.len()
    }
    /// `∂J*/∂q_k` for `k = 0..n` (each 6 × n, world axes at the hand point; per rad of a
    /// revolute `q_k`, per m of a prismatic one).
    pub fn dj_star(&self) -> &[Matrix6xX<f64>] {
        &self.dj_star
    }
    /// `∂H*/∂q_k` for `k = 0..n` (each n × n and symmetric; kg·m² per rad between revolute
    /// joints, per rad or m of `q_k`).
    pub fn dh_star(&self) -> &[DMatrix<f64>] {
        &self.dh_star
    }
    /// `∂K/∂q_k` for `k = 0..n`: the change of `K`, the locked robot's spatial inertia about the
    /// hand point in world axes ([`crate::FreeFlyingTerms::k`], docs/theory.md §4.4), each 6 × 6
    /// and symmetric (blocks in kg, kg·m, kg·m², per rad or m of `q_k`).
    pub fn dk(&self) -> &[Matrix6<f64>] {
        &self.dk
    }

    /// `∂(W·S)/∂q_k` for `k = 0..n` into `out` (length n): the change of the effective payload
    /// `W·S = W − W (K + W)⁻¹ W` ([`crate::effective_payload_of`], docs/theory.md §4.4) of a
    /// `payload` described in the hand frame, per rad (or m) of `q_k` at this posture. Both `K`
    /// and the world-axes `W = X W_h Xᵀ` (`X = diag(R, R)`, `R` the hand rotation) move: with
    /// `ω_k` the hand's angular rate per unit `q_k`, `∂W = Ω W − W Ω`, `Ω = diag(ω̃_k, ω̃_k)`, and
    /// with `A = K + W`, `B = A⁻¹ W`:
    /// `∂(W·S) = ∂W − ∂W B − Bᵀ ∂W + Bᵀ (∂K + ∂W) B` (symmetric; made exactly so).
    ///
    /// Errors: `out` of the wrong length, `K + W` not positive definite. Allocates nothing.
    pub fn effective_payload_derivatives_into(&self, payload: &Payload, out: &mut [Matrix6<f64>]) -> Result<(), DynamicsError> {
        let n = self.n();
        if out.len() != n {
            return Err(DynamicsError::WrongLength { arg: "∂(W·S)/∂q output", expected: n, got: out.len() });
        }
        let w = payload.spatial_inertia_world(&self.hand_rotation);
        let a = Cholesky::new(self.k + w).ok_or(DynamicsError::NotPositiveDefinite {
            what: "K + W",
            pivot: 0,
            value: 0.0,
            hint: "K (the locked robot at the hand) must be positive definite and W positive semidefinite",
        })?;
        let b = a.solve(&w);
        for ((o, dk), omega) in out.iter_mut().zip(&self.dk).zip(&self.hand_omega) {
            let mut om = Matrix6::zeros();
            let ox = omega.cross_matrix();
            om.fixed_view_mut::<3, 3>(0, 0).copy_from(&ox);
            om.fixed_view_mut::<3, 3>(3, 3).copy_from(&ox);
            let dw = om * w - w * om;
            let dw_b = dw * b;
            let mut d = dw - dw_b - dw_b.transpose() + b.transpose() * (dk + dw) * b;
            for r in 0..6 {
                for c in r + 1..6 {
                    let e = 0.5 * (d[(r, c)] + d[(c, r)]);
                    d[(r, c)] = e;
                    d[(c, r)] = e;
                }
            }
            *o = d;
        }
        crate::error::check_result("∂(W·S)/∂q", out.iter().flat_map(|m| m.iter()))
    }

    /// Sizes the buffers for `n` joints unless done already (`n` 6 × n and `n` n × n matrices:
    /// an allocation refused is [`DynamicsError::OutOfMemory`]).
    fn reserve(&mut self, n: usize) -> Result<(), DynamicsError> {
        if self.dh_star.len() == n && self.scratch.ic.len() == n {
            return Ok(());
        }
        let bytes = (n as u128) * ((n as u128) * (n as u128 + 6) + 36) * 8;
        let refused = || DynamicsError::OutOfMemory { what: format!("the derivatives of J* and H* ({n} joints)"), bytes };
        let zeros = |len: usize| -> Result<Vec<f64>, DynamicsError> {
            let mut v = Vec::new();
            v.try_reserve_exact(len).map_err(|_| refused())?;
            v.resize(len, 0.0);
            Ok(v)
        };
        let nn = n.checked_mul(n).ok_or_else(refused)?;
        let mut dj = Vec::new();
        dj.try_reserve_exact(n).map_err(|_| refused())?;
        let mut dh = Vec::new();
        dh.try_reserve_exact(n).map_err(|_| refused())?;
        for _ in 0..n {
            dj.push(Matrix6xX::from_vec(zeros(6 * n)?));
            dh.push(DMatrix::from_vec(n, n, zeros(nn)?));
        }
        self.dj_star = dj;
        self.dh_star = dh;
        let mut dk = Vec::new();
        dk.try_reserve_exact(n).map_err(|_| refused())?;
        dk.resize(n, Matrix6::zeros());
        self.dk = dk;
        let mut hand_omega = Vec::new();
        hand_omega.try_reserve_exact(n).map_err(|_| refused())?;
        hand_omega.resize(n, Vector3::zeros());
        self.hand_omega = hand_omega;
        self.scratch = Scratch {
            ic: vec![SpatialInertia::ZERO; n],
            f: vec![Force::ZERO; n],
            sub: vec![false; n],
            anc: Vec::with_capacity(n),
            on_hand: vec![false; n],
            dhbm: Matrix6xX::zeros(n),
            d: Matrix6xX::zeros(n),
        };
        Ok(())
    }

    /// Fills the derivatives from `data` just after [`fill_jstar_hstar`] (poses, `⁰Sᵢ`, the mass
    /// matrix and `X = H_b⁻¹ H_bm` up to date).
    fn fill(&mut self, data: &Data, frame: FrameId) -> Result<(), DynamicsError> {
        let n = data.nq;
        let nv = n + 6;
        self.reserve(n)?;
        self.frame = frame;
        let s = &mut self.scratch;
        let (o_s, parent) = (&data.o_s, &data.parent);
        // ⁰Iᶜⱼ: body inertias in base coordinates summed up the tree (parents have smaller indices).
        for ((ic, inertia), x) in s.ic.iter_mut().zip(&data.inertia).zip(&data.o_x) {
            *ic = inertia.transformed(x);
        }
        for i in (0..n).rev() {
            if let Some(p) = parent[i] {
                let c = s.ic[i];
                s.ic[p].add_assign(&c);
            }
        }
        for ((f, ic), si) in s.f.iter_mut().zip(&s.ic).zip(o_s) {
            *f = ic.mul_motion(si);
        }
        // The hand point (base frame) and the joints that move it.
        let p_h: Vector3<f64> = frame_pose_updated(data, frame).trans;
        s.on_hand.fill(false);
        let mut b = data.frame_body[frame.0];
        while let Some(j) = b {
            s.on_hand[j] = true;
            b = parent[j];
        }
        let hb = BaseBlock::new(&data.mass_matrix.as_slice()[..6 * nv], nv).map_err(|p| DynamicsError::NotPositiveDefinite {
            what: "the base block H_b of the mass matrix (the composite inertia of the whole robot)",
            pivot: p.index,
            value: p.value,
            hint: "the robot needs mass and a locked inertia about its CoM that is not singular",
        })?;
        let x = &data.free_flying.terms.jh.hb_inv_hbm;
        let rot = data.base_pose.rot;
        // The whole robot's composite inertia about the base origin (H_b, compact form), for K
        // (the locked robot's inertia at the hand point: ½ V_bᵀ H_b V_b = ½ V_hᵀ K V_h, V_h = J_b V_b).
        let mut total = data.base_inertia;
        for (ic, p) in s.ic.iter().zip(parent) {
            if p.is_none() {
                total.add_assign(ic);
            }
        }
        let u = total.h - p_h * (0.5 * total.m);
        // K itself, world axes: (m, R (h − m p), R I_K Rᵀ).
        {
            let i_k = total.i + (p_h * u.transpose() + u * p_h.transpose()) - Matrix3::from_diagonal_element(2.0 * p_h.dot(&u));
            let mut i_w = rot * i_k * rot.transpose();
            for r in 0..3 {
                for c in r + 1..3 {
                    let e = 0.5 * (i_w[(r, c)] + i_w[(c, r)]);
                    i_w[(r, c)] = e;
                    i_w[(c, r)] = e;
                }
            }
            self.k = SpatialInertia { m: total.m, h: rot * (total.h - p_h * total.m), i: i_w }.matrix();
            self.hand_rotation = rot * frame_pose_updated(data, frame).rot;
        }
        for k in 0..n {
            let sk = o_s[k];
            for (i, pi) in parent.iter().enumerate() {
                let below = i == k || (i > k && pi.is_some_and(|p| s.sub[p]));
                s.sub[i] = below;
            }
            s.anc.clear();
            let mut b = parent[k];
            while let Some(a) = b {
                s.anc.push(a);
                b = parent[a];
            }
            let ick = s.ic[k];
            // ∂H_b: the whole robot's composite inertia (the base's subspace is the identity), of
            // which only Iᶜ_k moves; also ∂Iᶜⱼ for every strict ancestor j of k. A rigid inertia (m, h, I) carried by the twist (v, ω) keeps its
            // mass and changes at dh = m v + ω × h, dI = ω̃ I − I ω̃ − (ṽ h̃ + h̃ ṽ) (each point mass at
            // r moves at v + ω × r), i.e. the compact form of S_k ×* Iᶜ_k − Iᶜ_k S_k ×ₘ.
            let (v, w) = (sk.v, sk.w);
            let dh_b = v * ick.m + w.cross(&ick.h);
            let (wx, vh) = (w.cross_matrix(), v.dot(&ick.h));
            let di_b = wx * ick.i - ick.i * wx - (ick.h * v.transpose() + v * ick.h.transpose()) + Matrix3::from_diagonal_element(2.0 * vh);
            let dhb = SpatialInertia { m: 0.0, h: dh_b, i: di_b }.matrix();
            // ∂K: K is the whole robot's inertia (m, h, I) moved to the hand point p
            // ([`SpatialInertia::translated`] by −p): h_K = h − m p and, with u = h − m p / 2,
            // I_K = I + (p uᵀ + u pᵀ) − 2 (p·u) 1. Differentiated with the hand point's rate dp
            // (below) and du = dh − m dp / 2; then to world axes, (0, R dh_K, R dI_K Rᵀ).
            {
                let dp = if s.on_hand[k] { sk.v + sk.w.cross(&p_h) } else { Vector3::zeros() };
                let m = total.m;
                let dh_k = dh_b - dp * m;
                let du = dh_b - dp * (0.5 * m);
                let di_k = di_b + (dp * u.transpose() + u * dp.transpose()) + (p_h * du.transpose() + du * p_h.transpose())
                    - Matrix3::from_diagonal_element(2.0 * (dp.dot(&u) + p_h.dot(&du)));
                let mut di_w = rot * di_k * rot.transpose();
                for r in 0..3 {
                    for c in r + 1..3 {
                        let e = 0.5 * (di_w[(r, c)] + di_w[(c, r)]);
                        di_w[(r, c)] = e;
                        di_w[(c, r)] = e;
                    }
                }
                self.dk[k] = SpatialInertia { m: 0.0, h: rot * dh_k, i: di_w }.matrix();
                self.hand_omega[k] = if s.on_hand[k] { rot * sk.w } else { Vector3::zeros() };
            }
            // ∂H_bm and ∂H_m from M_ij = Sᵢᵀ Iᶜⱼ Sⱼ (i ⪯ j), in three cases:
            //  k ⪯ i ⪯ j: the three factors move together, ∂M_ij = 0;
            //  i ≺ k ⪯ j: Sᵢ fixed, Iᶜⱼ Sⱼ = Fⱼ moves, ∂M_ij = Sᵢᵀ (S_k ×* Fⱼ);
            //  i ⪯ j ≺ k: Sᵢ, Sⱼ fixed, ∂M_ij = Sᵢᵀ (S_k ×* Iᶜ_k − Iᶜ_k S_k ×ₘ) Sⱼ;
            // zero when k is on another branch than j. The base's rows are the case i ≺ k.
            let dh = &mut self.dh_star[k];
            // Memsets (nalgebra's `fill` walks its element iterator).
            dh.as_mut_slice().fill(0.0);
            s.dhbm.as_mut_slice().fill(0.0);
            for j in 0..n {
                if s.sub[j] {
                    let g = sk.cross_force(&s.f[j]);
                    s.dhbm.set_column(j, &g.to_vector());
                    for &i in &s.anc {
                        let v = o_s[i].dot(&g);
                        dh[(i, j)] = v;
                        dh[(j, i)] = v;
                    }
                }
            }
            for (m, &j) in s.anc.iter().enumerate() {
                let gv = dhb * o_s[j].to_vector();
                s.dhbm.set_column(j, &gv);
                let g = Force::from_vector(&gv);
                for &i in &s.anc[m..] {
                    let v = o_s[i].dot(&g);
                    dh[(i, j)] = v;
                    dh[(j, i)] = v;
                }
            }
            // D = ∂H_bm − ∂H_b X.
            for ((dc, xc), hc) in s.d.as_mut_slice().chunks_exact_mut(6).zip(x.as_slice().chunks_exact(6)).zip(s.dhbm.as_slice().chunks_exact(6)) {
                let y = dhb * Vector6::from_column_slice(xc);
                for ((d, h), y) in dc.iter_mut().zip(hc).zip(y.iter()) {
                    *d = h - y;
                }
            }
            // ∂H* = ∂H_m − ∂H_bmᵀ X − Xᵀ ∂H_bm + Xᵀ ∂H_b X = ∂H_m − ∂H_bmᵀ X − Xᵀ D (the product
            // rule on H_bmᵀ H_b⁻¹ H_bm with ∂H_b⁻¹ = −H_b⁻¹ ∂H_b H_b⁻¹); symmetric, so the lower
            // triangle is formed and mirrored: exactly symmetric.
            // The 6-row columns of X, ∂H_bm and D as arrays (6 × n each).
            let (xs, hs, ds) = (x.as_slice().as_chunks::<6>().0, s.dhbm.as_slice().as_chunks::<6>().0, s.d.as_slice().as_chunks::<6>().0);
            let dhs = dh.as_mut_slice();
            for (c, (xc, dc)) in xs.iter().zip(ds).enumerate().take(n) {
                for (r, (xr, hr)) in xs.iter().zip(hs).enumerate().take(n).skip(c) {
                    let v = dhs[n * c + r] - (dot6(hr, xc) + dot6(xr, dc));
                    dhs[n * c + r] = v;
                    dhs[n * r + c] = v;
                }
            }
            // ∂X = H_b⁻¹ D.
            for dc in s.d.as_mut_slice().chunks_exact_mut(6) {
                hb.solve_in_place(dc);
            }
            // ∂J* = ∂J_m − ∂J_b X − J_b ∂X, base frame. J's column i (i ⪯ hand) is Sᵢ moved to
            // the hand point, P(p_h) Sᵢ with P(p) m = [v + ω × p; ω]; J_b = P(p_h). When q_k
            // moves the hand (k ⪯ hand) the hand point moves at dp = v_k + ω_k × p_h, and
            // ∂(P(p_h) Sᵢ) = [k ⪯ i] P(p_h) (S_k ×ₘ Sᵢ) + [ωᵢ × dp; 0].
            let dp = if s.on_hand[k] { sk.v + sk.w.cross(&p_h) } else { Vector3::zeros() };
            let dj = &mut self.dj_star[k];
            for (c, ((mut out, xc), dxc)) in dj.column_iter_mut().zip(x.column_iter()).zip(s.d.column_iter()).enumerate() {
                let (mut lin, mut ang) = (Vector3::zeros(), Vector3::zeros());
                if s.on_hand[c] {
                    let sc = &o_s[c];
                    if s.sub[c] {
                        let m = sk.cross_motion(sc);
                        lin += m.v + m.w.cross(&p_h);
                        ang += m.w;
                    }
                    lin += sc.w.cross(&dp);
                }
                let xw = Vector3::new(xc[3], xc[4], xc[5]);
                let (dxv, dxw) = (Vector3::new(dxc[0], dxc[1], dxc[2]), Vector3::new(dxc[3], dxc[4], dxc[5]));
                lin -= xw.cross(&dp) + dxv + dxw.cross(&p_h);
                ang -= dxw;
                // World axes: ∂J = diag(R_b, R_b) ∂ᵇJ (R_b constant).
                out.fixed_rows_mut::<3>(0).copy_from(&(rot * lin));
                out.fixed_rows_mut::<3>(3).copy_from(&(rot * ang));
            }
            crate::error::check_result_slice("∂J*/∂q", dj.as_slice())?;
            crate::error::check_result_slice("∂H*/∂q", self.dh_star[k].as_slice())?;
            crate::error::check_result_slice("∂K/∂q", self.dk[k].as_slice())?;
        }
        Ok(())
    }
}

/// `a · b` of two 6-vectors (pairwise, so the compiler can use vector lanes).
#[inline]
fn dot6(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    (a[0] * b[0] + a[1] * b[1]) + (a[2] * b[2] + a[3] * b[3]) + (a[4] * b[4] + a[5] * b[5])
}

/// `∂J*/∂q_k`, `∂H*/∂q_k` and `∂K/∂q_k`, `k = 0..n`, of hand `frame` for a floating-base model
/// at joint positions `q` (base pose from `data`), computed analytically (docs/theory.md §4.3,
/// "Derivatives of J* and H*"). `J*` and `H*` themselves are recomputed on the way (as
/// [`crate::jstar_hstar`], whose results this call overwrites).
///
/// O(n³) time and memory (the result holds `n³ + 6n² + 36n` numbers). The first call allocates the
/// result's buffers (never [`Data::new`] or [`Data::reserve_dense`], since `n³` can be large);
/// later calls with the same `data` allocate nothing.
///
/// Errors as [`crate::jstar_hstar`]: fixed base ([`DynamicsError::FixedBase`]), a data made for
/// another model, wrong length or non-finite `q`, a bad `frame`, `H_b` not positive definite;
/// [`DynamicsError::OutOfMemory`] if the result's buffers cannot be allocated, and
/// [`DynamicsError::NonFiniteResult`] if finite inputs overflow.
pub fn free_flying_derivatives<'d>(model: &Model, data: &'d mut Data, q: &[f64], frame: FrameId) -> Result<&'d FreeFlyingDerivatives, DynamicsError> {
    fill_jstar_hstar(model, data, q, frame)?;
    let mut out = std::mem::take(&mut data.ff_derivatives);
    let r = out.fill(data, frame);
    data.ff_derivatives = out;
    r?;
    Ok(&data.ff_derivatives)
}

impl FreeFlyingDerivatives {
    /// `ω_k`, `k = 0..n`: the hand frame's angular rate (world axes) per unit `q_k` with the base
    /// held still — the joint's world axis for a revolute joint that moves the hand, zero
    /// otherwise — so that the hand rotation changes as `∂R/∂q_k = ω̃_k R` (the rate that turns a
    /// hand-frame payload, [`Self::effective_payload_derivatives_into`]).
    pub fn hand_angular_rates(&self) -> &[Vector3<f64>] {
        &self.hand_omega
    }
}
