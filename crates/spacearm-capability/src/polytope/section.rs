//! Sections of a polytope by a coordinate plane: `{x_c : x ∈ P, x_j = 0 for every axis j not in
//! coords}`, the same convention as [`crate::Ellipsoid::section`] (the other axes held at zero,
//! not left free), so the two draw comparably.
//!
//! From the half-spaces `A x ≤ b`: with the other coordinates at zero, row `i` restricts to
//! `A_{i,c} x_c ≤ bᵢ`. A row with `‖A_{i,c}‖ ≤ 1e-12` is parallel to the plane: the section is
//! empty if `bᵢ < −`[`Polytope::tolerance`], else the row is dropped. The others are normalized and
//! handed to the exact vertex enumeration of the box section (module `box_section`) as one-sided
//! slabs `loᵢ ≤ âᵢᵀx_c ≤ β̂ᵢ` whose lower side lies beyond the polytope's scale `R` (the largest
//! vertex norm: every point of the section has `âᵢᵀx_c ≥ −R`), so it never binds. The section
//! then has exact vertices and irredundant half-spaces like any full-dimensional [`Polytope`]; its
//! [`Polytope::center`] is the centroid of its own vertices. An empty or flat section (the plane
//! misses the polytope, or only touches it) lists, as a flat or empty box section does, its
//! restricted rows and their never-binding lower sides; an empty one's center is not meaningful.

use nalgebra::{DMatrix, DVector};

use super::PARALLEL_ROW;
use super::Polytope;
use super::dense::{MAX_DIM, Vec6};
use crate::error::{CapabilityError, Result};

impl Polytope {
    /// The section `{x_c : x ∈ self, x_j = 0 for every axis j not in coords}` in the coordinates
    /// `coords` (0-based, distinct, in the order given), as for [`crate::Ellipsoid::section`]:
    /// e.g. `[0, 2]` of a six-axis IME is its `f_x`–`f_z` polygon with `f_y` and the moment
    /// zero. Exact (module `section`); empty when the plane misses the polytope (also when
    /// `self` is empty). Errors: bad `coords` ([`CapabilityError::Shape`]), and those of
    /// [`Polytope::box_section`] ([`CapabilityError::PolytopeTooLarge`] for more than
    /// [`super::SUBSET_LIMIT`] subsets of `coords.len()` of the restricted half-spaces).
    pub fn section(&self, coords: &[usize]) -> Result<Polytope> {
        let m = self.dim();
        if coords.is_empty() || coords.iter().any(|&c| c >= m) || (1..coords.len()).any(|i| coords[..i].contains(&coords[i])) {
            return Err(CapabilityError::Shape {
                argument: "coords",
                found: format!("{coords:?}"),
                expected: format!("distinct axis indices in 0..{m}, at least one"),
            });
        }
        let k = coords.len();
        let tol = self.tolerance();
        let mut rows: Vec<Vec6> = Vec::with_capacity(self.normals.nrows());
        let mut offsets: Vec<f64> = Vec::with_capacity(self.normals.nrows());
        let mut empty = self.empty;
        for (row, &b) in self.normals.row_iter().zip(self.offsets.iter()) {
            let mut r = [0.0; MAX_DIM];
            for (t, &c) in coords.iter().enumerate() {
                r[t] = row[c];
            }
            let len = r[..k].iter().map(|x| x * x).sum::<f64>().sqrt();
            if len <= PARALLEL_ROW {
                empty |= b < -tol;
                continue;
            }
            rows.push(r.map(|x| x / len));
            offsets.push(b / len);
        }
        if empty || rows.is_empty() {
            return Ok(Polytope {
                normals: DMatrix::from_fn(rows.len(), k, |i, j| rows[i][j]),
                offsets: DVector::from_vec(offsets),
                vertices: DMatrix::zeros(0, k),
                faces: None,
                center: DVector::zeros(k),
                affine_dim: 0,
                empty: true,
                scale: 0.0,
                generator_dirs: Vec::new(),
                generator_lens: Vec::new(),
            });
        }
        // âᵀx ≤ β̂ as the slab −τ ≤ âᵀx + y ≤ τ with τ = R + |β̂| and y = τ − β̂: the lower side
        // β̂ − 2(R + |β̂|) ≤ −R − |β̂| lies outside the polytope's ball of radius R.
        let q = DMatrix::from_fn(rows.len(), k, |i, j| rows[i][j]);
        let tau = DVector::from_iterator(offsets.len(), offsets.iter().map(|&b| (self.scale + b.abs()).max(f64::MIN_POSITIVE)));
        let y = DVector::from_iterator(offsets.len(), offsets.iter().zip(tau.iter()).map(|(&b, &t)| t - b));
        Polytope::box_section(&q, &y, &tau)
    }
}
