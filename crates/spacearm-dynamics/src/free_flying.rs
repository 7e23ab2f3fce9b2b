//! Free-flying manipulator quantities (docs/theory.md §4.2–4.5, Eqs. 24–35): the generalized Jacobian
//! `J*`, the generalized inertia `H*`, the hand map `R_h`, the locked robot's inertia at the hand
//! `K`, the effective payload `W·S` and the torque map `Q*`.
//!
//! All at rest, in orbit (no gravity), for a floating-base model: `ν = [V_b; φ̇]` with `V_b` in
//! the base frame, `H = [H_b H_bm; H_bmᵀ H_m]` from [`crba`](fn@crba), the hand Jacobian
//! `J = [J_b J_m]` world-aligned at the hand point. Every result is independent of how the base
//! twist is parameterized.

use std::sync::{Mutex, OnceLock};

use nalgebra::{Cholesky, DMatrix, Matrix3, Matrix6, Matrix6xX, Vector3};
use spacearm_model::{FrameId, Model};

use crate::centroidal::{fill_locked, locked_relative};
use crate::crba::crba;
use crate::data::Data;
use crate::error::DynamicsError;
use crate::jacobian::fill_jacobian;
use crate::kinematics::frame_pose_updated;
use crate::linalg::{Pivot, cholesky_in_place, cholesky_solve, cholesky_solve_in_place, cholesky3, cholesky6, lower_solve};
use crate::payload::{Payload, SPATIAL_INERTIA_RANK_TOL, check_spatial_inertia};

/// `J*` and `H*` of one hand frame at one posture ([`jstar_hstar`]). World axes; `n` joints.
#[derive(Debug, Clone, PartialEq)]
pub struct JStarHStar {
    /// The hand frame these were computed for.
    pub frame: FrameId,
    /// `J* = J_m − J_b H_b⁻¹ H_bm` (6 × n): `V_h = J* φ̇` at zero total momentum (docs/theory.md §4.3).
    pub j_star: Matrix6xX<f64>,
    /// `H* = H_m − H_bmᵀ H_b⁻¹ H_bm` (n × n, symmetric): `τ = H* φ̈ + J*ᵀ F_h` at rest (Eq. 32).
    pub h_star: DMatrix<f64>,
    /// `r_h`, the hand point (frame origin) in the world, m.
    pub hand_point: Vector3<f64>,
    /// `R`, the hand frame's rotation in the world (world ← hand): a payload described in the
    /// hand frame has `c = R c_h`, `I_c = R I_h Rᵀ` here (docs/theory.md §4.3).
    pub hand_rotation: Matrix3<f64>,
    /// `H_b⁻¹ H_bm` (6 × n).
    pub(crate) hb_inv_hbm: Matrix6xX<f64>,
}

/// [`JStarHStar`] and the locked robot seen at the hand ([`free_flying_terms`]): `R_h`, `K`,
/// `M_c`, the CoM and the total mass. Reads `J*`, `H*` through `Deref`.
#[derive(Debug, Clone, PartialEq)]
pub struct FreeFlyingTerms {
    pub(crate) jh: JStarHStar,
    /// `R_h = [[I₃, −r̃_gh], [0, I₃]]`, `r_gh = r_h − r_g` (Eqs. 24–27): `V_h = J* φ̇ + R_h V_g`.
    pub r_h: Matrix6<f64>,
    /// `K = R_h⁻ᵀ M_c R_h⁻¹`: the locked robot's spatial inertia about the hand point (§4.4).
    pub k: Matrix6<f64>,
    /// `M_c = diag(w I₃, I_g)` (§4.1).
    pub m_c: Matrix6<f64>,
    /// `r_g`, the robot's CoM in the world, m.
    pub com: Vector3<f64>,
    /// `w`, kg.
    pub total_mass: f64,
    /// `r_g − r_h` from the positions relative to the base origin (exact in orbit coordinates,
    /// unlike `com − hand_point`).
    pub(crate) hand_to_com: Vector3<f64>,
}

/// The free-flying quantities of one hand frame at one posture ([`free_flying`]): the
/// [`FreeFlyingTerms`] and, computed on first use, the factorization of `H*` with
/// `Λ*⁻¹ = J* H*⁻¹ J*ᵀ`, which [`FreeFlying::lambda_star`] and [`q_star_into`] use. Reads the
/// terms through `Deref`.
///
/// The factorization (O(n³)) belongs to the terms it was computed from: [`free_flying`] resets
/// it, so it is never stale, and a caller that needs only `J*`, `H*`, `K` never pays for it.
#[derive(Debug)]
pub struct FreeFlying {
    pub(crate) terms: FreeFlyingTerms,
    /// `Λ*⁻¹`, or the failed pivot of the `H*` factorization, once asked for.
    lambda_star_inv: OnceLock<Result<Matrix6<f64>, (usize, f64)>>,
    /// The factorization's buffers, allocated with the data (`Mutex`: filled through `&self`,
    /// and `FreeFlying` stays `Sync`).
    scratch: Mutex<HStarScratch>,
}

/// Buffers of the `H*` factorization: its Cholesky factor (lower) and `H*⁻¹ J*ᵀ` (n × 6).
#[derive(Debug, Clone)]
struct HStarScratch {
    chol: DMatrix<f64>,
    inv_jt: DMatrix<f64>,
}

impl Clone for FreeFlying {
    fn clone(&self) -> Self {
        let scratch = self.scratch.lock().unwrap_or_else(|e| e.into_inner()).clone();
        FreeFlying { terms: self.terms.clone(), lambda_star_inv: self.lambda_star_inv.clone(), scratch: Mutex::new(scratch) }
    }
}

impl PartialEq for FreeFlying {
    /// Equal terms (the factorization is a function of them).
    fn eq(&self, other: &Self) -> bool {
        self.terms == other.terms
    }
}

impl std::ops::Deref for FreeFlyingTerms {
    type Target = JStarHStar;
    fn deref(&self) -> &JStarHStar {
        &self.jh
    }
}

impl std::ops::Deref for FreeFlying {
    type Target = FreeFlyingTerms;
    fn deref(&self) -> &FreeFlyingTerms {
        &self.terms
    }
}

impl FreeFlying {
    /// Buffers for `n` joints (0 for a fixed base: never filled).
    pub(crate) fn new(n: usize) -> Self {
        let jh = JStarHStar {
            frame: FrameId(0),
            j_star: Matrix6xX::zeros(n),
            // n × n: allocated on first use (`FreeFlying::reserve`).
            h_star: DMatrix::zeros(0, 0),
            hand_point: Vector3::zeros(),
            hand_rotation: Matrix3::identity(),
            hb_inv_hbm: Matrix6xX::zeros(n),
        };
        FreeFlying {
            terms: FreeFlyingTerms {
                jh,
                r_h: Matrix6::identity(),
                k: Matrix6::zeros(),
                m_c: Matrix6::zeros(),
                com: Vector3::zeros(),
                total_mass: 0.0,
                hand_to_com: Vector3::zeros(),
            },
            lambda_star_inv: OnceLock::new(),
            scratch: Mutex::new(HStarScratch { chol: DMatrix::zeros(0, 0), inv_jt: DMatrix::zeros(n, 6) }),
        }
    }

    /// Allocates the `n × n` buffers (`H*` and its factor) unless done already: by the first
    /// fill of the terms, so that the factorization later needs none.
    pub(crate) fn reserve(&mut self, n: usize) -> Result<(), DynamicsError> {
        crate::data::dense(&mut self.terms.jh.h_star, n, n, "H*")?;
        let s = self.scratch.get_mut().unwrap_or_else(|e| e.into_inner());
        crate::data::dense(&mut s.chol, n, n, "the H* factor")
    }

    /// `Λ*⁻¹ = J* H*⁻¹ J*ᵀ`, factoring `H*` on the first call after [`free_flying`].
    fn lambda_star_inv(&self) -> Result<&Matrix6<f64>, DynamicsError> {
        let r = self.lambda_star_inv.get_or_init(|| {
            let mut s = self.scratch.lock().unwrap_or_else(|e| e.into_inner());
            factor_h_star(&self.terms, &mut s)
        });
        match r {
            Ok(m) => Ok(m),
            Err((pivot, value)) => Err(DynamicsError::NotPositiveDefinite {
                what: "the generalized inertia H*",
                pivot: *pivot,
                value: *value,
                hint: "a moving body without mass or inertia about its joint axis makes H* singular",
            }),
        }
    }

    /// `Λ* = (J* H*⁻¹ J*ᵀ)⁻¹`, the free-flying operational-space inertia at the hand.
    /// Errors when `H*` is not positive definite or `J*` has rank < 6 (singular posture).
    pub fn lambda_star(&self) -> Result<Matrix6<f64>, DynamicsError> {
        Ok(lambda_chol(self.lambda_star_inv()?)?.inverse())
    }
}

impl JStarHStar {
    /// `H_b⁻¹ H_bm` (6 × n): the zero-momentum base twist (base frame) is `V_b = −H_b⁻¹ H_bm φ̇`.
    pub fn hb_inv_hbm(&self) -> &Matrix6xX<f64> {
        &self.hb_inv_hbm
    }
}

impl FreeFlyingTerms {
    /// `K⁻¹` in closed form ([`crate::payload::spatial_inertia_inverse`] of the locked robot:
    /// mass `w`, CoM `r_g − r_h` from the hand point, `I_g`), `None` when `I_g` is too close to
    /// singular for it.
    pub fn k_inverse(&self) -> Option<Matrix6<f64>> {
        let i_g: Matrix3<f64> = self.m_c.fixed_view::<3, 3>(3, 3).into_owned();
        crate::payload::spatial_inertia_inverse(self.total_mass, &self.hand_to_com, &i_g)
    }
}

/// A pivot `L_kk²` of the Cholesky factor of `Λ*⁻¹ = J* H*⁻¹ J*ᵀ` at or below this fraction of
/// its largest diagonal entry counts as zero: at an exactly singular posture rounding leaves a
/// pivot of ~1e-16 that a plain Cholesky accepts, and `Λ*` from it is noise. (Equivalently
/// `σ_min/σ_max` of `J* H*^{-1/2}` below ~1e-6 is reported as singular.)
pub const LAMBDA_STAR_PIVOT_RTOL: f64 = 1e-12;

fn lambda_chol(a: &Matrix6<f64>) -> Result<Cholesky<f64, nalgebra::U6>, DynamicsError> {
    let singular = |pivot, value| DynamicsError::NotPositiveDefinite {
        what: "J* H*⁻¹ J*ᵀ",
        pivot,
        value,
        hint: "J* loses rank: a singular posture, or fewer than 6 joints for a 6-D task",
    };
    let chol = Cholesky::new(*a).ok_or(singular(0, 0.0))?;
    let scale = (0..6).map(|k| a[(k, k)]).fold(0.0, f64::max);
    let l = chol.l_dirty();
    match (0..6).map(|k| (k, l[(k, k)] * l[(k, k)])).find(|&(_, d)| d.partial_cmp(&(LAMBDA_STAR_PIVOT_RTOL * scale)) != Some(std::cmp::Ordering::Greater)) {
        Some((k, d)) => Err(singular(k, d)),
        None => Ok(chol),
    }
}

fn symmetrize<R: nalgebra::Dim, S: nalgebra::RawStorageMut<f64, R, R>>(a: &mut nalgebra::Matrix<f64, R, R, S>) {
    let n = a.nrows();
    for i in 0..n {
        for k in i + 1..n {
            let s = 0.5 * (a[(i, k)] + a[(k, i)]);
            a[(i, k)] = s;
            a[(k, i)] = s;
        }
    }
}

/// `J*`, `H*`, `R_h`, `K`, `M_c` of hand `frame` for a floating-base model at joint positions
/// `q` (base pose from `data`). The `H*` factorization and `Λ*⁻¹` that [`q_star_into`] and
/// [`FreeFlying::lambda_star`] use are computed on their first use (O(n³)), once per call of
/// this function. Allocates nothing.
///
/// Errors: fixed base ([`DynamicsError::FixedBase`]); `H_b` not positive definite (no mass, or a
/// robot whose locked inertia is singular, e.g. point masses on a line); bad `q` or `frame`.
/// A singular `H*` (a massless moving body) is not an error here: `J*` and `H*` are still
/// returned, and the functions that need `H*⁻¹` ([`q_star_into`], [`FreeFlying::lambda_star`])
/// report it.
pub fn free_flying<'d>(model: &Model, data: &'d mut Data, q: &[f64], frame: FrameId) -> Result<&'d FreeFlying, DynamicsError> {
    fill_terms(model, data, q, frame, true)?;
    Ok(&data.free_flying)
}

/// [`free_flying`] without the `H*` factorization: `J*`, `H*`, `R_h`, `K`, `M_c`, the CoM and
/// the total mass, what the capability sets need (the locked terms from `H_b`, as in
/// [`free_flying`]).
pub fn free_flying_terms<'d>(model: &Model, data: &'d mut Data, q: &[f64], frame: FrameId) -> Result<&'d FreeFlyingTerms, DynamicsError> {
    fill_terms(model, data, q, frame, false)?;
    Ok(&data.free_flying.terms)
}

/// `J*` and `H*` alone (docs/theory.md §4.3), with `H_b⁻¹ H_bm` and the hand pose: one CRBA, the hand
/// Jacobian and the Schur complement. Allocates nothing.
pub fn jstar_hstar<'d>(model: &Model, data: &'d mut Data, q: &[f64], frame: FrameId) -> Result<&'d JStarHStar, DynamicsError> {
    fill_jstar_hstar(model, data, q, frame)?;
    Ok(&data.free_flying.terms.jh)
}

/// `J*`, `H*` into `data.free_flying`.
pub(crate) fn fill_jstar_hstar(model: &Model, data: &mut Data, q: &[f64], frame: FrameId) -> Result<(), DynamicsError> {
    data.check_frame(frame)?;
    if !data.floating {
        return Err(DynamicsError::FixedBase { what: "the free-flying quantities (J*, H*, K)" });
    }
    // The factorization of the previous terms is gone before they change (never stale).
    data.free_flying.lambda_star_inv.take();
    data.free_flying.reserve(data.nq)?;
    crba(model, data, q)?;
    let n = data.nq;
    let nv = n + 6;
    let hb = BaseBlock::new(&data.mass_matrix.as_slice()[..6 * nv], nv).map_err(|p| DynamicsError::NotPositiveDefinite {
        what: "the base block H_b of the mass matrix (the composite inertia of the whole robot)",
        pivot: p.index,
        value: p.value,
        hint: "the robot needs mass and a locked inertia about its CoM that is not singular",
    })?;
    fill_jacobian(data, frame);
    let hand_pose = data.world_pose(&frame_pose_updated(data, frame));
    let (hand, hand_rotation) = (hand_pose.trans, hand_pose.rot);
    let (js, hs) = (data.jacobian.as_slice(), data.mass_matrix.as_slice());
    let ff = &mut data.free_flying.terms.jh;
    ff.frame = frame;
    ff.hand_point = hand;
    ff.hand_rotation = hand_rotation;
    // docs/theory.md §4.3: V_b = −H_b⁻¹ H_bm φ̇ at zero momentum (column c of H_bm: rows 0..6 of column 6 + c).
    let x = ff.hb_inv_hbm.as_mut_slice();
    for (c, xc) in x.chunks_exact_mut(6).enumerate() {
        xc.copy_from_slice(&hs[nv * (6 + c)..nv * (6 + c) + 6]);
    }
    for xc in x.chunks_exact_mut(6) {
        hb.solve_in_place(xc);
    }
    // Plain loops on the column-major storage below: nalgebra's gemm packs large operands into a
    // heap buffer, and fixed-size chunks let the compiler drop the bounds checks.
    let x = ff.hb_inv_hbm.as_slice();
    let (j_star, h_star) = (ff.j_star.as_mut_slice(), ff.h_star.as_mut_slice());
    let (Some((jb, jm_all)), true) = (js.split_first_chunk::<36>(), hs.len() == nv * nv) else {
        return Err(DynamicsError::WrongLength { arg: "the floating-base Jacobian", expected: 6 * nv, got: js.len() });
    };
    for (c, (xc, (jm, out))) in x.chunks_exact(6).zip(jm_all.chunks_exact(6).zip(j_star.chunks_exact_mut(6))).enumerate() {
        let (Some(xc), Some(jm)) = (xc.first_chunk::<6>(), jm.first_chunk::<6>()) else { continue };
        // J* = J_m − J_b H_b⁻¹ H_bm (J_b: the first 6 columns of J), column by column of J_b.
        let mut o = *jm;
        for (k, jk) in jb.chunks_exact(6).enumerate() {
            for (o, j) in o.iter_mut().zip(jk) {
                *o -= j * xc[k];
            }
        }
        out.copy_from_slice(&o);
        // H* = H_m − H_bmᵀ H_b⁻¹ H_bm (Schur complement), lower triangle then mirrored.
        for r in c..n {
            let col = &hs[nv * (6 + r)..nv * (7 + r)];
            let (Some(hbm), Some(&hm)) = (col.first_chunk::<6>(), col.get(6 + c)) else { continue };
            let s = hm - dot6(hbm, xc);
            h_star[n * c + r] = s;
            h_star[n * r + c] = s;
        }
    }
    // Finite inputs far from any robot (a base 1e300 m away) can overflow J.
    crate::error::check_result_slice("J*", j_star)
}

/// `H_b = [[w I₃, −w c̃], [w c̃, I_o]]`, the whole robot's composite inertia at the base origin
/// in base axes (the mass matrix's base block), factored through its CoM form
/// `H_b = Tᵀ diag(w I₃, I_c) T`, `T = [[I₃, −c̃], [0, I₃]]`, `I_c = I_o + w c̃ c̃` (the Schur
/// complement a 6×6 Cholesky would form): `H_b⁻¹ [f; n] = [f/w + c × x_ω; x_ω]` with
/// `x_ω = I_c⁻¹ (n − c × f)`.
pub(crate) struct BaseBlock {
    w: f64,
    c: Vector3<f64>,
    /// Cholesky factor of `I_c` (lower) and the reciprocals of its pivots.
    l: Matrix3<f64>,
    inv: [f64; 3],
}

impl BaseBlock {
    /// From the first 6 rows of the mass matrix's first 6 columns (`h`, leading dimension `ld`).
    /// Errors as a 6×6 Cholesky would: the failed pivot (0 for the mass, 3 + k for `I_c`).
    pub(crate) fn new(h: &[f64], ld: usize) -> Result<Self, Pivot> {
        let at = |r: usize, c: usize| h[ld * c + r];
        let w = at(0, 0);
        if !(w > 0.0 && w.is_finite()) {
            return Err(Pivot { index: 0, value: w });
        }
        // w c̃ is the lower-left block.
        let c = Vector3::new(at(5, 1), at(3, 2), at(4, 0)) / w;
        let mut i_c = Matrix3::from_fn(|r, k| at(3 + r, 3 + k));
        // I_c = I_o + w c̃ c̃ = I_o + w (c cᵀ − |c|² I).
        let c2 = c.norm_squared();
        for r in 0..3 {
            for k in 0..3 {
                i_c[(r, k)] += w * (c[r] * c[k] - if r == k { c2 } else { 0.0 });
            }
        }
        let mut l = i_c;
        let inv = cholesky3(&mut l, 0.0).map_err(|p| Pivot { index: 3 + p.index, ..p })?;
        Ok(BaseBlock { w, c, l, inv })
    }

    /// `x ← H_b⁻¹ x` for a 6-vector `[f; n]`.
    pub(crate) fn solve_in_place(&self, x: &mut [f64]) {
        let (f, n) = (Vector3::new(x[0], x[1], x[2]), Vector3::new(x[3], x[4], x[5]));
        let mut y = n - self.c.cross(&f);
        // I_c⁻¹ by the shared substitution: as fast as the unrolled one it replaced (47.5 vs 45–49 ns
        // for the 7 solves of sat7, nalgebra's Cholesky<f64, U3> 61 ns: `linalg/spd3_solve7/*`).
        cholesky_solve(self.l.as_slice(), 3, &self.inv, 3, y.as_mut_slice(), 3);
        let v = f / self.w + self.c.cross(&y);
        x.copy_from_slice(&[v.x, v.y, v.z, y.x, y.y, y.z]);
    }
}

/// `a · b` of two 6-vectors (pairwise, so the compiler can use vector lanes).
#[inline]
fn dot6(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    (a[0] * b[0] + a[1] * b[1]) + (a[2] * b[2] + a[3] * b[3]) + (a[4] * b[4] + a[5] * b[5])
}

/// [`fill_jstar_hstar`], then `R_h`, `K`, `M_c`, `r_g`, `w` from the base block `H_b`
/// ([`LockedInertia`], no pass over the bodies). `with_centroidal` also fills `data.centroidal`
/// (as [`crate::centroidal()`], bit for bit).
fn fill_terms(model: &Model, data: &mut Data, q: &[f64], frame: FrameId, with_centroidal: bool) -> Result<(), DynamicsError> {
    fill_jstar_hstar(model, data, q, frame)?;
    // CoM and hand point relative to the base origin (world axes): K and R_h depend only on
    // their difference, which must not carry the base's distance from the world origin.
    let locked = if with_centroidal { fill_locked(data)? } else { locked_relative(data)? };
    let hand_rel = data.world_axes(&frame_pose_updated(data, frame)).trans;
    let com = data.world_point_of(&locked.com);
    let ff = &mut data.free_flying.terms;
    ff.total_mass = locked.total_mass;
    ff.com = com;
    ff.m_c = locked.m_c();
    ff.hand_to_com = locked.com - hand_rel;
    // Eqs. 24–27: R_h, and K = R_h⁻ᵀ M_c R_h⁻¹ in closed form.
    let r_gh = (-ff.hand_to_com).cross_matrix();
    ff.r_h = Matrix6::identity();
    ff.r_h.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-r_gh));
    ff.k = locked.at_point(&hand_rel);
    crate::error::check_result("K", ff.k.iter())
}

/// The `H*` factor, `H*⁻¹J*ᵀ` (in `s`) and `Λ*⁻¹ = J* H*⁻¹ J*ᵀ` for `Q*` (Eq. 35), or the
/// failed pivot of `H*`.
fn factor_h_star(ff: &FreeFlyingTerms, s: &mut HStarScratch) -> Result<Matrix6<f64>, (usize, f64)> {
    let n = ff.j_star.ncols();
    s.chol.copy_from(&ff.h_star);
    cholesky_in_place(&mut s.chol, n).map_err(|p| (p.index, p.value))?;
    s.inv_jt.tr_copy_from(&ff.j_star);
    cholesky_solve_in_place(&s.chol, n, &mut s.inv_jt, 6);
    let mut l = Matrix6::zeros();
    for r in 0..6 {
        for c in 0..6 {
            l[(r, c)] = (0..n).map(|k| ff.j_star[(r, k)] * s.inv_jt[(k, c)]).sum();
        }
    }
    symmetrize(&mut l);
    Ok(l)
}

/// `(K + W)` factored; errors name `K + W`.
fn k_plus_w(ff: &FreeFlyingTerms, w: &Matrix6<f64>) -> Result<Cholesky<f64, nalgebra::U6>, DynamicsError> {
    check_spatial_inertia(w)?;
    Cholesky::new(ff.k + w).ok_or(DynamicsError::NotPositiveDefinite {
        what: "K + W",
        pivot: 0,
        value: 0.0,
        hint: "K (the locked robot at the hand) must be positive definite and W positive semidefinite",
    })
}

/// The effective payload `W·S = W − W (K + W)⁻¹ W` (docs/theory.md §4.4, Eqs. 31, 35): the payload as the
/// joints feel it, `F_h = (W·S) J* φ̈`. `w` is the payload's spatial inertia about the hand point,
/// world axes ([`crate::Payload::spatial_inertia_world`]). This form needs only `K + W`
/// invertible, so a singular `W` (a point mass) is fine. Symmetric, `0 ≤ W·S ≤ W` and `≤ K`.
pub fn effective_payload(ff: &FreeFlyingTerms, w: &Matrix6<f64>) -> Result<Matrix6<f64>, DynamicsError> {
    check_spatial_inertia(w)?;
    effective_inertia(ff, w)
}

/// [`effective_payload`] of a [`Payload`] described in the hand frame, turned into world axes
/// with the hand rotation of `ff` (docs/theory.md §4.3; already validated, so the matrix checks of `W`
/// are skipped): `W·S = W − W (K + W)⁻¹ W`. Allocates nothing.
pub fn effective_payload_of(ff: &FreeFlyingTerms, payload: &Payload) -> Result<Matrix6<f64>, DynamicsError> {
    effective_inertia(ff, &payload.spatial_inertia_world(&ff.hand_rotation))
}

/// `W − W (K + W)⁻¹ W = W − YᵀY` with `Y = L⁻¹ W`, `K + W = L Lᵀ`, for a `w` known to be a
/// spatial inertia (symmetric by construction).
fn effective_inertia(ff: &FreeFlyingTerms, w: &Matrix6<f64>) -> Result<Matrix6<f64>, DynamicsError> {
    let mut l = ff.k + w;
    let inv = cholesky6(&mut l, 0.0).map_err(|p| DynamicsError::NotPositiveDefinite {
        what: "K + W",
        pivot: p.index,
        value: p.value,
        hint: "K (the locked robot at the hand) must be positive definite and W positive semidefinite",
    })?;
    let mut y = *w;
    lower_solve(l.as_slice(), 6, &inv, 6, y.as_mut_slice(), 6);
    let mut ws = Matrix6::zeros();
    for c in 0..6 {
        for r in c..6 {
            let s: f64 = (0..6).map(|k| y[(k, r)] * y[(k, c)]).sum();
            ws[(r, c)] = 0.5 * (w[(r, c)] + w[(c, r)]) - s;
            ws[(c, r)] = ws[(r, c)];
        }
    }
    Ok(ws)
}

/// Checks `w` and that its numerical rank is 6 (a Cholesky factorization alone accepts the
/// ~1e-16 eigenvalues of a point mass and returns garbage).
fn check_full_rank(w: &Matrix6<f64>) -> Result<(), DynamicsError> {
    let eig = check_spatial_inertia(w)?;
    let (lo, hi) = (eig.eigenvalues.min(), eig.eigenvalues.max());
    if lo > SPATIAL_INERTIA_RANK_TOL * hi { Ok(()) } else { Err(not_pd_w()) }
}

fn not_pd_w() -> DynamicsError {
    DynamicsError::NotPositiveDefinite {
        what: "the payload inertia W",
        pivot: 0,
        value: 0.0,
        hint: "this form needs W⁻¹; a point mass has no rotational inertia (use effective_payload / q_star_into)",
    }
}

fn k_chol(ff: &FreeFlyingTerms) -> Result<Cholesky<f64, nalgebra::U6>, DynamicsError> {
    Cholesky::new(ff.k).ok_or(DynamicsError::NotPositiveDefinite {
        what: "K",
        pivot: 0,
        value: 0.0,
        hint: "K is positive definite whenever H_b is: the locked robot's inertia is singular",
    })
}

/// `S = (K + W)⁻¹ K` (Eq. 30): the hand's acceleration at rest is `V̇_h = S J* φ̈`.
pub fn s_matrix(ff: &FreeFlyingTerms, w: &Matrix6<f64>) -> Result<Matrix6<f64>, DynamicsError> {
    Ok(k_plus_w(ff, w)?.solve(&ff.k))
}

/// `Q*` (n × 6) into `out`: `τ = Q* F_h` at rest in orbit (Eqs. 33–35), the joint torques that
/// make the hand exert the wrench `F_h` on a payload of spatial inertia `w`. Allocates nothing.
///
/// - `W` positive definite (numerical rank 6): the paper's `Q* = J*ᵀ (I + Λ* (W⁻¹ + K⁻¹))`
///   ([`q_star_eq35_into`]).
/// - `W` singular (a point mass, a thin rod; eigenvalues below [`SPATIAL_INERTIA_RANK_TOL`]
///   × the largest count as zero): only wrenches in `range(W·S) = range(W)` can be exerted
///   (a point mass at `c` takes `[f; c × f]`), and they do not fix `J* φ̈` (e.g. the hand's spin
///   under a point mass is free). [`q_star_range_into`] then picks, as Eq. 11 does, the `φ̈` of
///   least `φ̈ᵀ H* φ̈` among those producing `F_h`. `Q* F_h` is meaningful only for `F_h` in
///   `range(W)`; the component outside is not produced (it enters only through `J*ᵀ F_h`).
///
/// Errors: bad `w` (named `W`), `out` not n × 6, `H*` or `J* H*⁻¹ J*ᵀ` (restricted to
/// `range(W)` for a singular `W`) not positive definite.
pub fn q_star_into(ff: &FreeFlying, w: &Matrix6<f64>, out: &mut DMatrix<f64>) -> Result<(), DynamicsError> {
    let eig = check_spatial_inertia(w)?;
    if eig.eigenvalues.min() > SPATIAL_INERTIA_RANK_TOL * eig.eigenvalues.max() { q_star_eq35_into(ff, w, out) } else { q_star_range_into(ff, w, out) }
}

/// [`q_star_into`] for a [`Payload`] described in the hand frame: `W` at the hand rotation of
/// `ff` (docs/theory.md §4.3), then `Q*` (n × 6) into `out`.
pub fn q_star_of_into(ff: &FreeFlying, payload: &Payload, out: &mut DMatrix<f64>) -> Result<(), DynamicsError> {
    q_star_into(ff, &payload.spatial_inertia_world(&ff.hand_rotation), out)
}

/// [`q_star_into`], allocating the result.
pub fn q_star(ff: &FreeFlying, w: &Matrix6<f64>) -> Result<DMatrix<f64>, DynamicsError> {
    let mut out = DMatrix::zeros(ff.j_star.ncols(), 6);
    q_star_into(ff, w, &mut out)?;
    Ok(out)
}

/// The paper's `Q* = J*ᵀ (I + Λ* (W⁻¹ + K⁻¹))` (Eq. 35, `(W·S)⁻¹ = W⁻¹ + K⁻¹`). Needs `W`
/// positive definite (numerical rank 6, [`SPATIAL_INERTIA_RANK_TOL`]).
pub fn q_star_eq35_into(ff: &FreeFlying, w: &Matrix6<f64>, out: &mut DMatrix<f64>) -> Result<(), DynamicsError> {
    check_out(ff, out)?;
    check_full_rank(w)?;
    let lambda = lambda_chol(ff.lambda_star_inv()?)?.inverse();
    let w_inv = Cholesky::new(*w).ok_or(not_pd_w())?.inverse();
    let k_inv = k_chol(ff)?.inverse();
    apply(ff, &(lambda * (w_inv + k_inv)), out);
    Ok(())
}

/// `Q*` for any positive semidefinite `W`, through the numerical range of `W`: with `U` an
/// orthonormal basis of `range(W)`, `Q* = J*ᵀ (I + U (Uᵀ Λ*⁻¹ U)⁻¹ (Uᵀ (W·S) U)⁻¹ Uᵀ)` — the
/// least-`φ̈ᵀH*φ̈` joint acceleration that produces `F_h ∈ range(W)` (see [`q_star_into`]).
/// Equals [`q_star_eq35_into`] when `W` is positive definite.
pub fn q_star_range_into(ff: &FreeFlying, w: &Matrix6<f64>, out: &mut DMatrix<f64>) -> Result<(), DynamicsError> {
    check_out(ff, out)?;
    let eig = check_spatial_inertia(w)?;
    let lambda_star_inv = *ff.lambda_star_inv()?;
    let ws = effective_payload(ff, w)?;
    let tol = SPATIAL_INERTIA_RANK_TOL * eig.eigenvalues.max();
    let mut u = Matrix6::<f64>::zeros();
    let mut r = 0;
    for k in 0..6 {
        if eig.eigenvalues[k] > tol {
            u.column_mut(r).copy_from(&eig.eigenvectors.column(k));
            r += 1;
        }
    }
    // r × r blocks in 6×6 buffers, padded with the identity (U's unused columns are zero).
    let pad = |mut m: Matrix6<f64>| {
        for i in r..6 {
            m.row_mut(i).fill(0.0);
            m.column_mut(i).fill(0.0);
            m[(i, i)] = 1.0;
        }
        m
    };
    let a_inv = lambda_chol(&pad(u.transpose() * lambda_star_inv * u))?.inverse();
    let m_inv = Cholesky::new(pad(u.transpose() * ws * u))
        .ok_or(DynamicsError::NotPositiveDefinite {
            what: "W·S on range(W)", pivot: 0, value: 0.0, hint: "W·S must have the rank of W (K positive definite)"
        })?
        .inverse();
    apply(ff, &(u * a_inv * m_inv * u.transpose()), out);
    Ok(())
}

fn check_out(ff: &FreeFlying, out: &DMatrix<f64>) -> Result<(), DynamicsError> {
    let n = ff.j_star.ncols();
    if out.nrows() != n {
        return Err(DynamicsError::WrongLength { arg: "Q* output rows", expected: n, got: out.nrows() });
    }
    if out.ncols() != 6 {
        return Err(DynamicsError::WrongLength { arg: "Q* output columns", expected: 6, got: out.ncols() });
    }
    Ok(())
}

/// `out = J*ᵀ (I + c)`.
fn apply(ff: &FreeFlying, c: &Matrix6<f64>, out: &mut DMatrix<f64>) {
    ff.j_star.tr_mul_to(&(Matrix6::identity() + c), out);
}
