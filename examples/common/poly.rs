//! The exact capability polytope beside an ellipsoid (docs/theory.md §7), shared by the examples
//! that draw both: lengths along a direction from a common point, and 2-D outlines.
//!
//! Include it from an example with `#[path = "common/poly.rs"] mod poly;`.
#![allow(dead_code)]

use nalgebra::DVector;
use spacearm::capability::Polytope;

/// Half-spaces whose unit normal has `aᵢᵀd̂` at or below this are parallel to the ray and never
/// bind (as in `Polytope::length_along`).
const PARALLEL_ROW: f64 = 1e-12;

/// Distance from the point `from` (inside the polytope) to its boundary along `d` (normalized
/// here): the largest `t` with `from + t·d̂` inside, `min (bᵢ − aᵢᵀfrom)/(aᵢᵀd̂)` over the
/// half-spaces with `aᵢᵀd̂ > 0` — `Polytope::length_along` measured from another point than the
/// polytope's own center. `from` is the ellipsoid's center here, so the two lengths compare on the
/// same ray. `0` when the polytope is empty, `+∞` for a zero `d`.
pub fn length_from(p: &Polytope, from: &[f64], d: &[f64]) -> f64 {
    if p.is_empty() {
        return 0.0;
    }
    let norm = d.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm == 0.0 {
        return f64::INFINITY;
    }
    let (a, b) = p.halfspaces();
    let mut t = f64::INFINITY;
    for (row, &bi) in a.row_iter().zip(b.iter()) {
        let ad: f64 = row.iter().zip(d).map(|(r, x)| r * x / norm).sum();
        if ad > PARALLEL_ROW {
            let slack = bi - row.iter().zip(from).map(|(r, x)| r * x).sum::<f64>();
            t = t.min(slack.max(0.0) / ad);
        }
    }
    t
}

/// `d` as a task vector.
pub fn dir(d: &[f64]) -> DVector<f64> {
    DVector::from_column_slice(d)
}

/// The vertices of a full 2-D polygon in counter-clockwise order as `(x, y)` points (empty when
/// the polytope is not a full polygon: empty, flat, or not 2-D).
pub fn polygon(p: &Polytope) -> Vec<(f64, f64)> {
    p.boundary_2d().map_or_else(Vec::new, |v| v.row_iter().map(|r| (r[0], r[1])).collect())
}
