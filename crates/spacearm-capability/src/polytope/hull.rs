//! Combinatorics shared by the constructions, from the vertices and the half-spaces together:
//! which half-spaces are facets, which candidate points are vertices, the counter-clockwise
//! polygon (M = 2) and the outward triangulated boundary (M = 3).
//!
//! A half-space `nᵀx ≤ h` is *tight* at a vertex `v` when `|nᵀv − h| ≤ tol`
//! (`tol = TIGHT_RTOL ·` scale, see the module docs of [`super`]).

use super::RANK_RTOL;
use super::dense::{self, MAX_DIM, Vec6};

/// Whether `nᵀv − h` is within `tol` of zero.
#[inline]
pub(super) fn is_tight(n: &Vec6, h: f64, v: &Vec6, m: usize, tol: f64) -> bool {
    (dense::dot(n, v, m) - h).abs() <= tol
}

/// Keeps of the candidates `points` those that are vertices — the normals of the half-spaces
/// tight at them span `R^M` — each once (a candidate within `tol` in every coordinate of a kept
/// one is dropped); in place, in order, allocation-free.
pub(super) fn retain_true_vertices(normals: &[Vec6], offsets: &[f64], points: &mut Vec<Vec6>, m: usize, tol: f64) {
    let mut kept = 0;
    for i in 0..points.len() {
        let v = points[i];
        let tight = normals.iter().zip(offsets).filter(|(n, h)| is_tight(n, **h, &v, m, tol)).map(|(n, _)| n);
        if dense::rank_of(tight, m, RANK_RTOL) == m && !points[..kept].iter().any(|o| (0..m).all(|j| (o[j] - v[j]).abs() <= tol)) {
            points[kept] = v;
            kept += 1;
        }
    }
    points.truncate(kept);
}

/// The indices of the half-spaces that are facets of the full-dimensional polytope with
/// vertices `vertices`: tight at vertices whose affine hull is `(M−1)`-dimensional, and not a
/// repeat (same normal to [`RANK_RTOL`], same offset to `tol`) of one kept before.
pub(super) fn facets(normals: &[Vec6], offsets: &[f64], vertices: &[Vec6], m: usize, tol: f64, keep: &mut Vec<usize>) {
    keep.clear();
    let mut basis = [[0.0; MAX_DIM]; MAX_DIM];
    for (i, (n, &h)) in normals.iter().zip(offsets).enumerate() {
        // Points on a hyperplane span at most M − 1 dimensions: stop once they do.
        let on = vertices.iter().filter(|v| is_tight(n, h, v, m, tol));
        if m > 1 && dense::affine_basis_upto(on, m, m - 1, tol, &mut basis) != m - 1 {
            continue;
        }
        if m == 1 && !vertices.iter().any(|v| is_tight(n, h, v, m, tol)) {
            continue;
        }
        let repeat = keep.iter().any(|&k| (0..m).all(|j| (normals[k][j] - n[j]).abs() <= RANK_RTOL) && (offsets[k] - h).abs() <= tol);
        if !repeat {
            keep.push(i);
        }
    }
}

/// Sorts the vertices of a convex polygon (M = 2) counter-clockwise about their centroid, in
/// place (the angles of distinct vertices differ, so an unstable sort is deterministic).
pub(super) fn counter_clockwise(vertices: &mut [Vec6]) {
    let k = vertices.len() as f64;
    let (cx, cy) = vertices.iter().fold((0.0, 0.0), |(x, y), v| (x + v[0] / k, y + v[1] / k));
    let angle = |v: &Vec6| pseudo_angle(v[0] - cx, v[1] - cy);
    vertices.sort_unstable_by(|a, b| angle(a).total_cmp(&angle(b)));
}

/// The boundary of a full 3-D polytope as triangles, counter-clockwise seen from outside: each
/// facet's tight vertices ordered by angle about the facet centroid in the plane basis
/// `(u, n × u)` (counter-clockwise about the outward normal `n`), then fanned from the first.
pub(super) fn faces_3d(
    normals: &[Vec6],
    offsets: &[f64],
    vertices: &[Vec6],
    tol: f64,
    on: &mut Vec<usize>,
    angles: &mut Vec<(f64, usize)>,
    faces: &mut Vec<[usize; 3]>,
) {
    faces.clear();
    for (n, &h) in normals.iter().zip(offsets) {
        // Branch-free collection of the tight vertices (most are not).
        on.clear();
        on.resize(vertices.len(), 0);
        let mut count = 0;
        for (i, v) in vertices.iter().enumerate() {
            on[count] = i;
            count += usize::from(is_tight(n, h, v, 3, tol));
        }
        on.truncate(count);
        if on.len() < 3 {
            continue;
        }
        let k = on.len() as f64;
        let mut g = [0.0; MAX_DIM];
        for &i in on.iter() {
            for j in 0..3 {
                g[j] += vertices[i][j] / k;
            }
        }
        // u: the in-plane part of the first vertex's offset from the centroid.
        let mut u = [0.0; MAX_DIM];
        for j in 0..3 {
            u[j] = vertices[on[0]][j] - g[j];
        }
        let un = dense::dot(&u, n, 3);
        for j in 0..3 {
            u[j] -= un * n[j];
        }
        let w = [n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0], 0.0, 0.0, 0.0];
        angles.clear();
        for &i in on.iter() {
            let d = [vertices[i][0] - g[0], vertices[i][1] - g[1], vertices[i][2] - g[2], 0.0, 0.0, 0.0];
            angles.push((pseudo_angle(dense::dot(&d, &u, 3), dense::dot(&d, &w, 3)), i));
        }
        angles.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        for t in 1..angles.len() - 1 {
            faces.push([angles[0].1, angles[t].1, angles[t + 1].1]);
        }
    }
}

/// A strictly increasing function of the angle of `(x, y)` in `(−π, π]`, without `atan2`:
/// `p = y/(|x| + |y|)` on the right half, `±2 − p` on the left (values in `(−2, 2]`).
fn pseudo_angle(x: f64, y: f64) -> f64 {
    let s = x.abs() + y.abs();
    if s == 0.0 {
        return 0.0;
    }
    let p = y / s;
    if x >= 0.0 {
        p
    } else if y >= 0.0 {
        2.0 - p
    } else {
        -2.0 - p
    }
}
