//! The volume of a full-dimensional polytope from its vertices and facets.
//!
//! **Cone decomposition.** For a point `p` inside a d-dimensional polytope `P`, `P` is the union
//! of the cones (pyramids) from `p` over its facets, overlapping only on their boundaries, and a
//! pyramid of height `h` over a (d−1)-dimensional base of volume `B` has volume `h·B/d`. So
//! `vol_d(P) = (1/d) Σ_F dist(p, aff F) · vol_{d−1}(F)`, and each facet's volume is the same sum
//! one dimension down, taken in its own affine hull with the centroid of its own vertices as `p`,
//! down to edges (length). Any point of `P` may serve as `p` (a facet through it adds height 0),
//! so the vertex centroid is safe for flat-sided faces too.
//!
//! **Faces as vertex sets.** Every face of `P` is an intersection of facets, so the facets of a
//! face `G` are the sets `G ∩ F` (`F` a facet of `P`, vertex sets as bitsets) whose affine hull
//! has dimension `dim G − 1` (Gram–Schmidt, tolerance [`super::TIGHT_RTOL`] times the scale).
//! A face is reached along many chains, so its volume is memoized by its vertex set. Only
//! vertex coordinates, distances and lengths enter: the result is exact up to round-off, and it
//! needs no triangulation (for a zonotope it reproduces `2^M Σ_S |det g_S|`, the test reference).

use std::collections::HashMap;

use super::Polytope;
use super::dense::{self, MAX_DIM, Vec6};
use super::hull::is_tight;

/// The most M-subsets the zonotope formula sums (beyond: the cone decomposition).
const FORMULA_SUBSETS: usize = 1_000_000;

/// The volume `2^M Σ_S |det[ℓᵢuᵢ]_{i∈S}|` of the zonotope with unit directions `dirs` and
/// lengths `lens` (K ≥ M; Shephard's formula, via the parallelotopes tiling it), computed as
/// `(2L)^M Σ_S |det u_S| Π_{i∈S} ℓᵢ/L` with `L` the longest length (no overflow unless the
/// volume itself overflows); `None` when there are more than [`FORMULA_SUBSETS`] subsets.
pub(super) fn zonotope_volume(dirs: &[Vec6], lens: &[f64], m: usize) -> Option<f64> {
    let k = dirs.len();
    if k < m || dense::binomial(k, m) > FORMULA_SUBSETS {
        return None;
    }
    let longest = lens.iter().copied().fold(0.0, f64::max);
    let mut idx = [0usize, 1, 2, 3, 4, 5];
    let idx = &mut idx[..m];
    let mut rows = [[0.0; MAX_DIM]; MAX_DIM];
    let mut total = 0.0;
    loop {
        for (t, &i) in idx.iter().enumerate() {
            rows[t] = dirs[i];
        }
        if let Some(lu) = dense::Lu::new(&rows, m, 0.0) {
            total += lu.abs_det() * idx.iter().map(|&i| lens[i] / longest).product::<f64>();
        }
        if !dense::next_subset(idx, k) {
            break;
        }
    }
    Some(total * (2.0 * longest).powi(m as i32))
}

struct Ctx {
    verts: Vec<Vec6>,
    facets: Vec<Vec<u64>>,
    m: usize,
    tol: f64,
}

/// The volume of the full-dimensional, non-empty `p`.
pub(super) fn volume(p: &Polytope) -> f64 {
    let m = p.dim();
    let verts: Vec<Vec6> = p.vertices.row_iter().map(|r| std::array::from_fn(|j| if j < m { r[j] } else { 0.0 })).collect();
    if m == 1 {
        let (lo, hi) = verts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(v[0]), h.max(v[0])));
        return (hi - lo).max(0.0);
    }
    let tol = p.tolerance();
    let words = verts.len().div_ceil(64);
    let (a, b) = p.halfspaces();
    let facets = (0..a.nrows())
        .map(|f| {
            let n: Vec6 = std::array::from_fn(|j| if j < m { a[(f, j)] } else { 0.0 });
            let mut set = vec![0u64; words];
            for (i, v) in verts.iter().enumerate() {
                if is_tight(&n, b[f], v, m, tol) {
                    set[i / 64] |= 1 << (i % 64);
                }
            }
            set
        })
        .collect();
    let all: Vec<u64> = (0..words).map(|w| if (w + 1) * 64 <= verts.len() { u64::MAX } else { (1u64 << (verts.len() % 64)) - 1 }).collect();
    let ctx = Ctx { verts, facets, m, tol };
    let mut memo = HashMap::new();
    face_volume(&all, m, &ctx, &mut memo)
}

fn members(set: &[u64]) -> impl Iterator<Item = usize> + '_ {
    set.iter().enumerate().flat_map(|(w, &bits)| (0..64).filter(move |b| (bits >> b) & 1 == 1).map(move |b| 64 * w + b))
}

/// The d-dimensional volume of the face with vertex set `set`.
fn face_volume(set: &[u64], d: usize, ctx: &Ctx, memo: &mut HashMap<Vec<u64>, f64>) -> f64 {
    if let Some(&v) = memo.get(set) {
        return v;
    }
    let m = ctx.m;
    let pts: Vec<usize> = members(set).collect();
    let vol = if d == 1 {
        let mut len = 0.0f64;
        for (a, &i) in pts.iter().enumerate() {
            for &j in &pts[a + 1..] {
                let diff: Vec6 = std::array::from_fn(|c| ctx.verts[i][c] - ctx.verts[j][c]);
                len = len.max(dense::norm(&diff, m));
            }
        }
        len
    } else {
        let mut g = [0.0; MAX_DIM];
        for &i in &pts {
            for (gj, vj) in g.iter_mut().zip(&ctx.verts[i]).take(m) {
                *gj += vj / pts.len() as f64;
            }
        }
        let mut seen: Vec<Vec<u64>> = Vec::new();
        let mut basis = [[0.0; MAX_DIM]; MAX_DIM];
        let mut total = 0.0;
        for f in &ctx.facets {
            let inter: Vec<u64> = set.iter().zip(f).map(|(a, b)| a & b).collect();
            if inter == set || inter.iter().map(|w| w.count_ones() as usize).sum::<usize>() < d || seen.contains(&inter) {
                continue;
            }
            let sub: Vec<usize> = members(&inter).collect();
            if dense::affine_basis(sub.iter().map(|&i| &ctx.verts[i]), m, ctx.tol, &mut basis) != d - 1 {
                continue;
            }
            // Distance from g to the affine hull of the sub-face.
            let p0 = &ctx.verts[sub[0]];
            let mut r: Vec6 = std::array::from_fn(|j| g[j] - p0[j]);
            for _ in 0..2 {
                for bv in basis.iter().take(d - 1) {
                    let c = dense::dot(&r, bv, m);
                    for j in 0..m {
                        r[j] -= c * bv[j];
                    }
                }
            }
            let h = dense::norm(&r, m);
            total += h * face_volume(&inter, d - 1, ctx, memo);
            seen.push(inter);
        }
        total / d as f64
    };
    memo.insert(set.to_vec(), vol);
    vol
}
