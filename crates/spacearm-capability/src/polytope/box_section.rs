//! The box section `{F : −τ^lim ≤ Q F + b ≤ τ^lim}`: vertices by exact enumeration of the
//! tight row subsets, facets by their vertices.
//!
//! **Rows.** Each row `qᵢ` gives a slab `loᵢ ≤ q̂ᵢᵀF ≤ hiᵢ` with `q̂ᵢ = qᵢ/‖qᵢ‖`,
//! `loᵢ = (−τᵢ − bᵢ)/‖qᵢ‖`, `hiᵢ = (τᵢ − bᵢ)/‖qᵢ‖`: `2N` half-spaces with unit normals. A zero
//! row constrains only the bias: the set is empty if `|bᵢ| > τᵢ`, else the row is dropped. The
//! set is bounded iff the rows span `R^M` (rank of `Q`, [`super::RANK_RTOL`]); otherwise
//! [`crate::CapabilityError::UnboundedSection`].
//!
//! **Vertices, exactly.** A point of an M-dimensional polyhedron is a vertex iff the constraints
//! tight at it have `M` linearly independent normals. Row `i` can be tight on one side only (its
//! two sides are parallel and `τᵢ > 0` apart), so a vertex is `Q̂_S F = r` for an M-subset `S`
//! of rows with `Q̂_S` nonsingular and each `r_j ∈ {lo_j, hi_j}`, that also satisfies every other
//! row. Enumerating the `C(N, M)` subsets, factoring `Q̂_S` once each (LU with partial pivoting,
//! subsets with a pivot `≤ RANK_RTOL` skipped: unit rows, so this is a test of independence), and
//! solving for the `2^M` right-hand sides finds every vertex (7 factorizations and 448
//! candidates for N = 7, M = 6; the candidates of one subset are walked in Gray-code order,
//! one column update each, see `enumerate`). A candidate is kept when every row holds to
//! `TIGHT_RTOL · (B + |bound|)`, `B ≥ ‖F‖₁` a bound over the subset's candidates, and kept once:
//! a degenerate vertex (more than M tight rows) comes from several subsets and is deduplicated by
//! coordinates (only such vertices are compared; a vertex tight exactly at the rows of its subset
//! comes from that subset alone). No vertex means the set is empty (a bounded non-empty
//! polyhedron has one). `C(N, M) > `[`super::SUBSET_LIMIT`] is refused with
//! [`crate::CapabilityError::PolytopeTooLarge`] rather than switching to a general method: the
//! task spaces here have M ≤ 6 and arms N ≲ 12 (`C(12, 6) = 924`, about 60 000 candidates), and
//! 5000 subsets of 64 candidates each take tens of milliseconds; a double-description fallback
//! would add code without a use today.
//!
//! **Facets.** With the vertices known, a side is a facet iff the vertices tight on it span an
//! `(M−1)`-dimensional plane; repeated rows are kept once. That removes every redundant row.

use nalgebra::{DMatrix, DVector};

use super::dense::{self, Lu, MAX_DIM, Vec6};
use super::{RANK_RTOL, SUBSET_LIMIT, Scratch, TIGHT_RTOL, ZERO_GENERATOR_RTOL, hull};
use crate::error::{CapabilityError, Result};
use crate::validate;

/// Builds the section of `q · sigma` (N×M), `b`, `tau` (N), all validated, into `s.parts`.
pub(super) fn build(q: &DMatrix<f64>, b: &DVector<f64>, tau: &DVector<f64>, sigma: f64, s: &mut Scratch) -> Result<()> {
    let (n, m) = q.shape();
    let big = q.amax() * sigma;
    let entry = |i: usize, j: usize| q[(i, j)] * sigma;
    let Scratch { rows, lo, hi, lens_all: lens, sides, side_offsets, shared, sv, pv, keep, parts, ls, .. } = s;
    lens.clear();
    lens.extend((0..n).map(|i| if big > 0.0 { big * (0..m).map(|j| (entry(i, j) / big).powi(2)).sum::<f64>().sqrt() } else { 0.0 }));
    let longest = lens.iter().copied().fold(0.0, f64::max);
    rows.clear();
    lo.clear();
    hi.clear();
    let mut empty = false;
    for i in 0..n {
        let len = lens[i];
        if len == 0.0 || len <= ZERO_GENERATOR_RTOL * longest {
            // Only the bias acts on this joint.
            empty |= b[i].abs() > tau[i];
            continue;
        }
        let r: Vec6 = std::array::from_fn(|j| if j < m { entry(i, j) / len } else { 0.0 });
        rows.push(r);
        lo.push((-tau[i] - b[i]) / len);
        hi.push((tau[i] - b[i]) / len);
    }
    validate::finite_result("the normalized rows of the box section", lo.iter().chain(hi.iter()))?;
    let k = rows.len();
    // The rank of the unit rows (Gram–Schmidt remainders above RANK_RTOL).
    let rank = dense::rank_of(rows.iter(), m, RANK_RTOL);
    if rank < m {
        return Err(CapabilityError::UnboundedSection { rank, task_dim: m });
    }
    let subsets = dense::binomial(k, m);
    if subsets > SUBSET_LIMIT {
        return Err(CapabilityError::PolytopeTooLarge { what: "row subsets C(N, M) of the box section", count: subsets, limit: SUBSET_LIMIT });
    }
    // The 2N sides: q̂ᵢᵀF ≤ hiᵢ and −q̂ᵢᵀF ≤ −loᵢ.
    sides.clear();
    side_offsets.clear();
    for i in 0..k {
        sides.push(rows[i]);
        side_offsets.push(hi[i]);
        sides.push(rows[i].map(|x| -x));
        side_offsets.push(-lo[i]);
    }
    parts.reset(m, &[0.0; MAX_DIM]);
    if !empty {
        enumerate(rows, lo, hi, m, sv, pv, shared, &mut parts.vertices);
    }
    if parts.vertices.is_empty() {
        parts.center = least_squares(q, b, tau, sigma, ls)?;
        parts.normals.extend_from_slice(sides);
        parts.offsets.extend_from_slice(side_offsets);
        parts.empty = true;
        return Ok(());
    }
    let vertices = &parts.vertices;
    let scale = dense::scale_of(vertices, m);
    let tol = TIGHT_RTOL * scale;
    let mut basis = [[0.0; MAX_DIM]; MAX_DIM];
    let affine_dim = dense::affine_basis(vertices.iter(), m, tol, &mut basis);
    if affine_dim == m {
        hull::facets(sides, side_offsets, vertices, m, tol, keep);
    } else {
        // Flat: every distinct side (a valid, not minimal, description).
        keep.clear();
        for i in 0..sides.len() {
            if !keep.iter().any(|&j| (0..m).all(|c| (sides[j][c] - sides[i][c]).abs() <= RANK_RTOL) && side_offsets[j] <= side_offsets[i]) {
                keep.push(i);
            }
        }
    }
    let mut center = [0.0; MAX_DIM];
    for v in vertices {
        for j in 0..m {
            center[j] += v[j] / vertices.len() as f64;
        }
    }
    parts.normals.extend(keep.iter().map(|&i| sides[i]));
    parts.offsets.extend(keep.iter().map(|&i| side_offsets[i]));
    parts.center = center;
    parts.affine_dim = affine_dim;
    Ok(())
}

/// Every vertex of `{F : loᵢ ≤ q̂ᵢᵀF ≤ hiᵢ}` (unit rows spanning `R^M`), each once.
///
/// Per subset `S`: `Q̂_S⁻¹` by M solves with one LU, the row values `P = Q̂ Q̂_S⁻¹` (k×M), and
/// the candidate for `lo_S`; the `2^M` sign combinations then follow in Gray-code order, each
/// flipping one `r_j` between `lo_j` and `hi_j`, so `F` and all `q̂ᵢᵀF` change by one column
/// (`M + k` flops instead of a solve and a product). A kept vertex is recomputed directly.
#[allow(clippy::too_many_arguments)]
fn enumerate(rows: &[Vec6], lo: &[f64], hi: &[f64], m: usize, s: &mut Vec<[f64; 3]>, p: &mut Vec<Vec6>, shared: &mut Vec<usize>, out: &mut Vec<Vec6>) {
    let k = rows.len();
    // Room for every candidate (bounded), so the loops below do not allocate.
    let candidates = (dense::binomial(k, m) << m).min(1 << 14);
    out.clear();
    out.reserve(candidates);
    // Indices (in out) of the vertices tight at more than M rows.
    shared.clear();
    shared.reserve(candidates);
    let mut idx = [0usize, 1, 2, 3, 4, 5];
    let idx = &mut idx[..m];
    let mut sub = [[0.0; MAX_DIM]; MAX_DIM];
    // Per row: its value q̂ᵢᵀF for the current combination and the two feasibility thresholds
    // of this subset; p (k×M) the columns of Q̂ Q̂_S⁻¹.
    s.clear();
    s.resize(k, [0.0; 3]);
    p.clear();
    p.resize(k, [0.0; MAX_DIM]);
    loop {
        for (t, &i) in idx.iter().enumerate() {
            sub[t] = rows[i];
        }
        if let Some(lu) = Lu::new(&sub, m, RANK_RTOL) {
            // Columns of Q̂_S⁻¹ scaled by the slab widths, and the all-lo candidate.
            let mut cols = [[0.0; MAX_DIM]; MAX_DIM];
            let mut r = [0.0; MAX_DIM];
            for (t, &i) in idx.iter().enumerate() {
                let mut e = [0.0; MAX_DIM];
                e[t] = hi[i] - lo[i];
                cols[t] = lu.solve(&e);
                r[t] = lo[i];
            }
            let mut f = lu.solve(&r);
            // ‖F‖₁ ≤ bound for every combination: one tolerance per row and subset.
            let bound = f[..m].iter().chain(cols[..m].iter().flat_map(|c| c[..m].iter())).map(|x| x.abs()).sum::<f64>();
            if !bound.is_finite() {
                continue;
            }
            for i in 0..k {
                s[i] = [dense::dot(&rows[i], &f, m), lo[i] - TIGHT_RTOL * (bound + lo[i].abs()), hi[i] + TIGHT_RTOL * (bound + hi[i].abs())];
                for t in 0..m {
                    p[i][t] = dense::dot(&rows[i], &cols[t], m);
                }
            }
            let mut combo = 0u32;
            for step in 0..1u32 << m {
                if step > 0 {
                    let t = step.trailing_zeros() as usize;
                    combo ^= 1 << t;
                    let sign = if (combo >> t) & 1 == 1 { 1.0 } else { -1.0 };
                    for j in 0..m {
                        f[j] += sign * cols[t][j];
                    }
                    for i in 0..k {
                        s[i][0] += sign * p[i][t];
                    }
                }
                if !s.iter().all(|&[v, down, up]| v >= down && v <= up) {
                    continue;
                }
                // A vertex: how many rows are tight at it (to this candidate's own tolerance)?
                let fl: f64 = f[..m].iter().map(|x| x.abs()).sum();
                let mut tight = 0;
                for i in 0..k {
                    let (up, down) = (TIGHT_RTOL * (fl + hi[i].abs()), TIGHT_RTOL * (fl + lo[i].abs()));
                    tight += usize::from(s[i][0] >= hi[i] - up || s[i][0] <= lo[i] + down);
                }
                // The vertex itself, by one solve (no accumulated round-off).
                for (t, &i) in idx.iter().enumerate() {
                    r[t] = if (combo >> t) & 1 == 1 { hi[i] } else { lo[i] };
                }
                let v = lu.solve(&r);
                if tight <= m {
                    // Exactly the rows of S are tight: no other subset gives this vertex.
                    out.push(v);
                } else {
                    // Degenerate: compare with the degenerate vertices found so far.
                    let tol = TIGHT_RTOL * fl;
                    if !shared.iter().any(|&o| (0..m).all(|j| (out[o][j] - v[j]).abs() <= tol)) {
                        shared.push(out.len());
                        out.push(v);
                    }
                }
            }
        }
        if !dense::next_subset(idx, k) {
            break;
        }
    }
}

/// `argmin ‖L⁻¹(σ Q F + b)‖` (minimum norm), the center reported for an empty section: with
/// `A = σ L⁻¹ Q`, `c = L⁻¹ b`, `−A⁺c` by the SVD parts of the ellipsoid
/// ([`crate::ellipsoid::singular_parts6`]), singular values up to `RANK_RTOL · σ_max` dropped. On
/// the buffers `ls` (A, c and their scratch; allocation-free once grown).
fn least_squares(q: &DMatrix<f64>, b: &DVector<f64>, tau: &DVector<f64>, sigma: f64, ls: &mut [Vec<f64>; 4]) -> Result<Vec6> {
    let (n, m) = q.shape();
    // Padded to square at least, so the SVD has all M right singular vectors.
    let rows = n.max(m);
    let [a, c, qr, qtc] = ls;
    for (v, len) in [(&mut *a, rows * m), (&mut *c, rows), (&mut *qr, rows * m), (&mut *qtc, rows)] {
        v.clear();
        v.resize(len, 0.0);
    }
    for j in 0..m {
        for i in 0..n {
            a[j * rows + i] = q[(i, j)] * sigma / tau[i];
        }
    }
    for i in 0..n {
        c[i] = b[i] / tau[i];
    }
    let what = "the least-squares center of the box section";
    let (s, v_t, utc) = crate::ellipsoid::singular_parts6(a, c, rows, m, qr, qtc).map_err(|_| CapabilityError::Numerical { what })?;
    let eps = RANK_RTOL * s[0];
    let mut x = [0.0; MAX_DIM];
    for k in (0..m).filter(|&k| s[k] > eps) {
        let coeff = utc[k] / s[k];
        for (j, xj) in x.iter_mut().enumerate().take(m) {
            *xj -= v_t[(k, j)] * coeff;
        }
    }
    validate::finite_result(what, x.iter())?;
    Ok(x)
}
