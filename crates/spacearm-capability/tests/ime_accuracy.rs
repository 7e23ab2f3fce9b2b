//! The free-flying IME kernel ([`ImeWorkspace::solve`]) on the states the issue 14 benches time
//! and near singular postures, against references on the same `J*`, `H*`, `M_p`, with every SVD
//! by a textbook one-sided Jacobi written here ([`jacobi`]; nalgebra's Golub–Kahan SVD returns
//! singular values off by 1e-3 on some of these 7×6 matrices when it also computes `V`,
//! dimforge/nalgebra#1211, so it cannot be the yardstick):
//!
//! - the generic path's `Q*` ([`q_matrix`] on the [`ImeTerms`] of `J*`, `H*`; 1024 random sat7
//!   states), then `A = L⁻¹ Q*`; the generic [`ime`] itself agrees too (it used nalgebra's SVD
//!   until it was off on 3 of these states);
//! - an independent route: `J*ᵀ Λ* = L_H U_G Σ_G⁻¹ V_Gᵀ` from the SVD of `G = L_H⁻¹ J*ᵀ`
//!   (docs/theory.md §4.5), `Q* = J*ᵀ + J*ᵀ Λ* M_p⁻¹`. It stays accurate where `Λ*` itself grows
//!   as `1/σ_min(G)²`, so it is the reference near singular postures.
//!
//! Semi-axes from the SVD of `A`, axes its right singular vectors, the index `∏ σ(Q*)` (Eq. 13).
//! Agreement: semi-axes and index to 1e-10 relative, axes up to sign to 1e-10 / gap.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3};
use spacearm_capability::{
    Ellipsoid, ImeTerms, ImeVariant, ImeWorkspace, PayloadInertia, Task, TaskAxes, TorqueLimits, effective_payload_on_axes_into, ime, q_matrix,
};
use spacearm_dynamics::{JStarHStar, ModelData, Payload, effective_payload_of, free_flying_terms};
use spacearm_model::Base;
use spacearm_testutil::{Rng, States, sat7_with_hand, satellite_chain};

const TOL: f64 = 1e-10;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
}

/// The largest disagreement between two centred ellipsoids, relative: semi-axes, index, and
/// axes (up to sign) scaled by the gap `min_j |s_j − s_k| / s_k` that defines them.
fn disagreement(semi: &[f64], axes: &DMatrix<f64>, index: f64, f: &Ellipsoid) -> f64 {
    let m = semi.len();
    let mut worst = rel(index, f.index().unwrap());
    for k in 0..m {
        worst = worst.max(rel(semi[k], f.semi_axes()[k]));
        let gap = (0..m).filter(|&j| j != k).map(|j| rel(semi[j], semi[k])).fold(f64::INFINITY, f64::min);
        if gap < 1e-3 {
            continue;
        }
        let (a, b) = (axes.column(k), f.axes().column(k));
        worst = worst.max((a - b).norm().min((a + b).norm()) * gap.min(1.0));
    }
    worst
}

/// Textbook one-sided (Hestenes) Jacobi on the columns of `a` (cyclic by rows, Rutishauser's
/// rotation), until every pair of columns is orthogonal to 1e-15 relative: `σ` (unsorted) and
/// `V` (columns) with `A V = U Σ`.
fn jacobi(a: &DMatrix<f64>) -> (Vec<f64>, DMatrix<f64>) {
    let c = a.ncols();
    let (mut u, mut v) = (a.clone(), DMatrix::identity(c, c));
    for _ in 0..100 {
        let mut off = 0.0f64;
        for p in 0..c {
            for q in p + 1..c {
                let (alpha, beta, gamma) = (u.column(p).norm_squared(), u.column(q).norm_squared(), u.column(p).dot(&u.column(q)));
                if gamma == 0.0 {
                    continue;
                }
                off = off.max(gamma.abs() / (alpha * beta).sqrt());
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let cs = 1.0 / (1.0 + t * t).sqrt();
                let sn = cs * t;
                for x in [&mut u, &mut v] {
                    for r in 0..x.nrows() {
                        let (xp, xq) = (x[(r, p)], x[(r, q)]);
                        x[(r, p)] = cs * xp - sn * xq;
                        x[(r, q)] = sn * xp + cs * xq;
                    }
                }
            }
        }
        if off <= 1e-15 {
            break;
        }
    }
    ((0..c).map(|j| u.column(j).norm()).collect(), v)
}

/// (semi-axes descending, axes, index) of `A = L⁻¹ Q*` by [`jacobi`].
fn ellipsoid_of(q: &DMatrix<f64>, limits: &[f64]) -> (Vec<f64>, DMatrix<f64>, f64) {
    let (n, m) = q.shape();
    let a = DMatrix::from_fn(n, m, |r, c| q[(r, c)] / limits[r]);
    let (sigma, v) = jacobi(&a);
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&x, &y| sigma[x].partial_cmp(&sigma[y]).unwrap()); // ascending σ = descending semi-axes
    let semi = order.iter().map(|&i| 1.0 / sigma[i]).collect();
    let axes = DMatrix::from_fn(m, m, |r, k| v[(r, order[k])]);
    (semi, axes, jacobi(q).0.iter().product())
}

/// The independent route of the module doc: (semi-axes descending, axes, index).
fn reference(j: &DMatrix<f64>, h: &DMatrix<f64>, mp: &DMatrix<f64>, limits: &[f64]) -> (Vec<f64>, DMatrix<f64>, f64) {
    let l_h = h.clone().cholesky().unwrap().l();
    let g = l_h.solve_lower_triangular(&j.transpose()).unwrap();
    let (sigma, v) = jacobi(&g); // G V = U Σ
    let s_inv = DMatrix::from_diagonal(&DVector::from_iterator(sigma.len(), sigma.iter().map(|s| 1.0 / s)));
    let u = &g * &v * &s_inv;
    let jt_lambda = &l_h * u * s_inv * v.transpose();
    let q = j.transpose() + jt_lambda * mp.clone().cholesky().unwrap().inverse();
    ellipsoid_of(&q, limits)
}

/// The task rows of `J*` (M×N) and `M_p` on the task axes (M×M) as `DMatrix`.
fn task_terms(ff: &JStarHStar, axes: &TaskAxes, mp: &Matrix6<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let j6 = DMatrix::from_column_slice(6, ff.j_star.ncols(), ff.j_star.as_slice());
    let m = axes.dim();
    (axes.select_rows(&j6).unwrap(), DMatrix::from_fn(m, m, |r, c| mp[(r, c)]))
}

fn payload() -> Payload {
    Payload::new(100.0, Vector3::new(0.0, 0.0, 0.25), Matrix3::identity() * 10.4).unwrap()
}

#[test]
fn kernel_equals_the_generic_q_star_on_1024_random_sat7_states() {
    let (model, hand) = sat7_with_hand(Base::Floating);
    let mut data = model.data();
    let states = States::bench(&model);
    let limits: Vec<f64> = model.bodies().iter().map(|b| b.joint.limits.effort).collect();
    // Unequal limits too: the index then takes the `L Q_A` factor.
    let unequal: Vec<f64> = (0..7).map(|i| 40.0 + 15.0 * i as f64).collect();
    for (axes, name) in [(TaskAxes::ALL, "6-D"), (TaskAxes::LINEAR, "3-D")] {
        for lim in [&limits, &unequal] {
            let mut ws = ImeWorkspace::new(&model, &Task::new(hand).axes(axes).torque_limits(TorqueLimits::Given(lim.clone()))).unwrap();
            let (mut worst, mut worst_generic) = (0.0f64, 0.0f64);
            for i in 0..states.len() {
                let ff = free_flying_terms(&model, &mut data, states.q(i), hand).unwrap().clone();
                let mp = effective_payload_on_axes_into(&effective_payload_of(&ff, &payload()).unwrap(), &axes).unwrap();
                let (j, mp_dm) = task_terms(&ff, &axes, &mp);
                let terms = ImeTerms::at_rest(j, ff.h_star.clone(), DVector::from_column_slice(lim));
                let (q, _) = q_matrix(&terms, &PayloadInertia::Matrix(mp_dm.clone())).unwrap();
                let (semi, axes_ref, index) = ellipsoid_of(&q, lim);
                let f = ws.solve(&ff, Some(&mp), ImeVariant::Paper).unwrap();
                let d = disagreement(&semi, &axes_ref, index, f);
                assert!(d < TOL, "{name} state {i}: {d:e}\n{semi:?} {index}\n{f:?}");
                worst = worst.max(d);
                let g = ime(&terms, &PayloadInertia::Matrix(mp_dm), ImeVariant::Paper).unwrap();
                let dg = disagreement(&semi, &axes_ref, index, &g);
                worst_generic = worst_generic.max(dg);
                assert!(dg < TOL, "{name} generic ime(), state {i}: {dg:e}\n{semi:?} {index}\n{g:?}");
            }
            eprintln!("{name}, limits {:?}…: kernel vs the generic Q* {worst:e}; the generic ime() vs the same {worst_generic:e}", &lim[..2]);
        }
    }
}

/// [`TOL`], or `10 ε σ_max(J*)/σ_min(J*)` when that is larger: rounding `J*` itself (relative
/// `ε`) moves `σ_min(J*)` by `ε σ_max(J*)`, and with it the IME, so no two routes can agree
/// closer near a singular posture (measured: 9e-11 at a σ ratio of 1e-5, 7e-10 at 1e-6).
fn near_singular_tol(sigma_ratio: f64) -> f64 {
    TOL.max(10.0 * f64::EPSILON / sigma_ratio)
}

/// `J*` with its singular values `σ_k` replaced so that `σ_min = ratio · σ_max` (the others kept).
fn squeeze(ff: &JStarHStar, ratio: f64) -> JStarHStar {
    let j = DMatrix::from_column_slice(6, ff.j_star.ncols(), ff.j_star.as_slice());
    let mut svd = j.svd(true, true);
    let hi = svd.singular_values.max();
    let k = svd.singular_values.imin();
    svd.singular_values[k] = ratio * hi;
    let j = svd.recompose().unwrap();
    let mut out = ff.clone();
    out.j_star.copy_from_slice(j.as_slice());
    out
}

#[test]
fn kernel_equals_the_independent_route_near_singular_jacobians() {
    // J* of random sat7 states pushed towards rank 5: σ_min(J*) = ratio · σ_max(J*).
    let (model, hand) = sat7_with_hand(Base::Floating);
    let mut data = model.data();
    let states = States::random(&model, 40, 14);
    let limits: Vec<f64> = model.bodies().iter().map(|b| b.joint.limits.effort).collect();
    let mut ws = ImeWorkspace::new(&model, &Task::new(hand)).unwrap();
    for ratio in [1e-3, 1e-4, 1e-5, 1e-6, 1e-7] {
        let (mut worst, mut worst_kappa) = (0.0f64, 0.0f64);
        for i in 0..states.len() {
            let ff = free_flying_terms(&model, &mut data, states.q(i), hand).unwrap().clone();
            let mp = effective_payload_on_axes_into(&effective_payload_of(&ff, &payload()).unwrap(), &TaskAxes::ALL).unwrap();
            let near = squeeze(&ff, ratio);
            let (j, mp_dm) = task_terms(&near, &TaskAxes::ALL, &mp);
            let (semi, axes, index) = reference(&j, &near.h_star, &mp_dm, &limits);
            let f = ws.solve(&near, Some(&mp), ImeVariant::Paper).unwrap();
            worst_kappa = worst_kappa.max(semi[0] / semi[5]);
            let d = disagreement(&semi, &axes, index, f);
            assert!(d < near_singular_tol(ratio), "σ ratio {ratio:e}, state {i}: {d:e}\n{semi:?} {index}\n{f:?}");
            worst = worst.max(d);
        }
        eprintln!("σ_min(J*)/σ_max(J*) = {ratio:e}: worst disagreement with the independent route {worst:e} (worst κ(A) {worst_kappa:e})");
    }
}

/// `σ_min / σ_max` of `J*` at `q`, with the right singular vector of `σ_min` and its left one.
fn smallest(model: &spacearm_model::Model, data: &mut spacearm_dynamics::Data, hand: spacearm_model::FrameId, q: &[f64]) -> (f64, DMatrix<f64>) {
    let ff = free_flying_terms(model, data, q, hand).unwrap();
    let j = DMatrix::from_column_slice(6, 7, ff.j_star.as_slice());
    let s = j.singular_values();
    (s.min() / s.max(), j)
}

#[test]
fn kernel_equals_the_independent_route_approaching_a_singular_posture() {
    // From a random posture, Newton steps on σ_min(J*)(q) = 0 (gradient by central differences)
    // reach a singular posture q_s; postures q_s + t d along a random unit d then have
    // σ_min/σ_max ∝ t. The kernel agrees with the independent SVD all the way in.
    let (model, hand) = sat7_with_hand(Base::Floating);
    let mut data = model.data();
    let limits: Vec<f64> = model.bodies().iter().map(|b| b.joint.limits.effort).collect();
    let mut ws = ImeWorkspace::new(&model, &Task::new(hand)).unwrap();
    let mut rng = Rng(2026);
    let mut reached = 0;
    for _ in 0..10 {
        let mut q = rng.vec(7, -2.0, 2.0);
        for _ in 0..30 {
            let (r, _) = smallest(&model, &mut data, hand, &q);
            if r < 1e-11 {
                break;
            }
            let h = 1e-7;
            let grad: Vec<f64> = (0..7)
                .map(|k| {
                    let (mut qp, mut qm) = (q.clone(), q.clone());
                    qp[k] += h;
                    qm[k] -= h;
                    (smallest(&model, &mut data, hand, &qp).0 - smallest(&model, &mut data, hand, &qm).0) / (2.0 * h)
                })
                .collect();
            let g2: f64 = grad.iter().map(|g| g * g).sum();
            for k in 0..7 {
                q[k] -= r * grad[k] / g2;
            }
        }
        let (r, _) = smallest(&model, &mut data, hand, &q);
        if r > 1e-9 {
            continue;
        }
        reached += 1;
        let d = rng.unit_vector(7);
        for t in [1e-1, 3e-2, 1e-2, 3e-3, 1e-3] {
            let qt: Vec<f64> = (0..7).map(|k| q[k] + t * d[k]).collect();
            let (ratio, _) = smallest(&model, &mut data, hand, &qt);
            let ff = free_flying_terms(&model, &mut data, &qt, hand).unwrap().clone();
            let mp = effective_payload_on_axes_into(&effective_payload_of(&ff, &payload()).unwrap(), &TaskAxes::ALL).unwrap();
            let (j, mp_dm) = task_terms(&ff, &TaskAxes::ALL, &mp);
            let (semi, axes, index) = reference(&j, &ff.h_star, &mp_dm, &limits);
            let f = ws.solve(&ff, Some(&mp), ImeVariant::Paper).unwrap();
            let dis = disagreement(&semi, &axes, index, f);
            eprintln!("t {t:e}: σ_min/σ_max {ratio:e}, κ(A) {:e}, disagreement {dis:e}", semi[0] / semi[semi.len() - 1]);
            assert!(dis < near_singular_tol(ratio), "t {t:e} (σ ratio {ratio:e}): {dis:e}");
        }
    }
    assert!(reached >= 2, "only {reached} singular postures reached");
}

#[test]
fn kernel_equals_the_generic_q_star_on_long_chains() {
    // 20 and 40 joints: H* factored by columns (the long-chain form), G and A much taller.
    for n in [20, 40] {
        let (model, hand) = satellite_chain(n, Base::Floating);
        let mut data = model.data();
        let states = States::random(&model, 30, n as u64);
        let limits: Vec<f64> = (0..n).map(|i| 50.0 + 5.0 * (i % 7) as f64).collect();
        for axes in [TaskAxes::ALL, TaskAxes::LINEAR] {
            let mut ws = ImeWorkspace::new(&model, &Task::new(hand).axes(axes).torque_limits(TorqueLimits::Given(limits.clone()))).unwrap();
            for i in 0..states.len() {
                let ff = free_flying_terms(&model, &mut data, states.q(i), hand).unwrap().clone();
                let mp = effective_payload_on_axes_into(&effective_payload_of(&ff, &payload()).unwrap(), &axes).unwrap();
                let (j, mp_dm) = task_terms(&ff, &axes, &mp);
                let terms = ImeTerms::at_rest(j, ff.h_star.clone(), DVector::from_column_slice(&limits));
                let (q, _) = q_matrix(&terms, &PayloadInertia::Matrix(mp_dm)).unwrap();
                let (semi, axes_ref, index) = ellipsoid_of(&q, &limits);
                let d = disagreement(&semi, &axes_ref, index, ws.solve(&ff, Some(&mp), ImeVariant::Paper).unwrap());
                assert!(d < TOL, "{n} joints, {axes}, state {i}: {d:e}");
            }
        }
    }
}
