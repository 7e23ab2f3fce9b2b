//! Exact torque-limited capability sets: convex polytopes in an M-dimensional task space
//! (1 ≤ M ≤ 6), docs/theory.md §7.
//!
//! The ellipsoids of this crate ([`crate::Ellipsoid`]) replace the torque box
//! `|τᵢ| ≤ τᵢ^lim` of real joints by the ball `‖L⁻¹(τ − b)‖ ≤ 1` it is inscribed in. Over the
//! box itself the capability sets are polytopes, of two kinds, and [`Polytope`] holds either:
//!
//! - **the forward set**, a zonotope `{c + Σᵢ gᵢ tᵢ : |tᵢ| ≤ 1}` ([`Polytope::zonotope`]): what
//!   the joints can produce, `gᵢ` the columns of the torque-to-task map scaled by `τᵢ^lim`
//!   (module `zonotope`);
//! - **the inverse set**, a box section `{F : −τ^lim ≤ Q F + b ≤ τ^lim}`
//!   ([`Polytope::box_section`]): the task quantities whose torques stay in the box (module
//!   `box_section`).
//!
//! Both are built exactly, as vertices *and* irredundant half-spaces, the two descriptions
//! checked against each other (every vertex satisfies every half-space, every half-space is tight
//! at an `(M−1)`-dimensional set of vertices). From them: the outward triangulated boundary for
//! M = 3 and the counter-clockwise boundary for M = 2 (module `hull`), the volume by a recursive
//! cone decomposition over the faces (module `volume`), and the largest inscribed ball by a small
//! dense LP (module `chebyshev`). [`PolytopeWorkspace`] runs the constructions on buffers kept
//! between calls.
//!
//! Why the enumerations are exact (every vertex found, every redundant half-space removed) is
//! argued in docs/theory.md §7 and, in detail, at the top of the (private) modules `zonotope` and
//! `box_section`.
//!
//! # Tolerances
//!
//! All comparisons are relative. Lengths are compared with [`TIGHT_RTOL`] times the *scale* of
//! the polytope, the largest magnitude of a vertex coordinate (the size of the numbers the
//! vertices are computed in, hence of their round-off; it cannot overflow): a vertex is on a
//! half-space, a candidate satisfies a row, a point is contained, two vertices coincide, when
//! they do to within that. Generators shorter than [`ZERO_GENERATOR_RTOL`] times the longest are
//! dropped, generators whose directions agree to [`PARALLEL_TOL`] are merged, and unit vectors
//! are linearly dependent when a Gram–Schmidt remainder (or a pivot, or a singular value relative
//! to the largest) is at most [`RANK_RTOL`]. The constructions run at unit scale (the input
//! rescaled by a power of two, exactly), so the tolerances hold for any finite magnitude.

mod box_section;
mod chebyshev;
mod dense;
mod hull;
mod section;
mod volume;
mod zonotope;

use nalgebra::{DMatrix, DVector};

use crate::ellipsoid::Reach;
use crate::error::{CapabilityError, Result};
use crate::validate;
use dense::{MAX_DIM, Vec6};

/// A half-space whose unit normal has `aᵢᵀd̂` at or below this is parallel to the ray `d̂` and
/// does not limit [`Polytope::length_along`] or [`Polytope::reach_along`].
const PARALLEL_ROW: f64 = 1e-12;

/// Relative tolerance of every length comparison (tight half-space, feasible candidate vertex,
/// containment, coincident vertices): `TIGHT_RTOL ·` the polytope's scale, the largest magnitude
/// of a vertex coordinate (see the module docs).
pub const TIGHT_RTOL: f64 = 1e-9;

/// A generator `gᵢ` with `‖gᵢ‖ ≤ ZERO_GENERATOR_RTOL · maxⱼ ‖gⱼ‖` is dropped (it adds nothing a
/// double could show).
pub const ZERO_GENERATOR_RTOL: f64 = 1e-12;

/// Two generators whose unit directions differ by at most `PARALLEL_TOL` (up to sign, largest
/// component) are parallel and merged into one of length `‖gᵢ‖ + ‖gⱼ‖`: the zonotope is the same,
/// and its facets are then in general position along those directions.
pub const PARALLEL_TOL: f64 = 1e-9;

/// Numerical rank: unit vectors (generator directions, normalized rows of `Q`) are linearly
/// dependent when a Gram–Schmidt remainder, an LU pivot, or a singular value relative to the
/// largest, is at or below `RANK_RTOL` (a flat zonotope, an unbounded box section, a skipped
/// row subset).
pub const RANK_RTOL: f64 = 1e-10;

/// The largest number of `M`-row subsets `C(N, M)` a box section enumerates
/// ([`Polytope::box_section`] refuses more with [`CapabilityError::PolytopeTooLarge`]; 5000 ≈
/// 50 ms). Also the limit, times 20, on the number of facets `2·C(K, M−1)` of a zonotope.
pub const SUBSET_LIMIT: usize = 5000;

/// A bounded convex polytope in an M-dimensional task space (1 ≤ M ≤ 6), given both by its
/// vertices and by its irredundant half-spaces `A x ≤ b` (unit rows), possibly empty or flat.
///
/// Units are those of the task quantity (N, N·m, m/s², rad/s²), as for [`crate::Ellipsoid`].
#[derive(Debug, Clone, PartialEq)]
pub struct Polytope {
    /// Unit outward normals, one row per half-space (k×M).
    normals: DMatrix<f64>,
    /// Offsets `b` of `A x ≤ b` (k).
    offsets: DVector<f64>,
    /// Vertices, one per row (V×M); counter-clockwise for a full 2-D polygon.
    vertices: DMatrix<f64>,
    /// For a full 3-D polytope: triangles of vertex indices, counter-clockwise seen from outside.
    faces: Option<Vec<[usize; 3]>>,
    /// See [`Polytope::center`].
    center: DVector<f64>,
    /// Dimension of the affine hull of the vertices (`M` for a full-dimensional polytope).
    affine_dim: usize,
    /// No point satisfies the half-spaces.
    empty: bool,
    /// Largest vertex coordinate magnitude: the reference of every [`TIGHT_RTOL`] comparison.
    scale: f64,
    /// For a zonotope: its merged generators as unit directions and lengths (for the exact
    /// volume, [`Polytope::volume`]); empty for every other polytope.
    generator_dirs: Vec<Vec6>,
    generator_lens: Vec<f64>,
}

/// What a construction leaves for [`Polytope::assemble_into`], in stack-array form.
#[derive(Debug, Clone, Default)]
pub(crate) struct Parts {
    m: usize,
    normals: Vec<Vec6>,
    offsets: Vec<f64>,
    vertices: Vec<Vec6>,
    center: Vec6,
    affine_dim: usize,
    empty: bool,
}

impl Parts {
    /// Empties the parts (keeping the buffers) for a polytope in `m` dimensions centered at `c`.
    fn reset(&mut self, m: usize, c: &Vec6) {
        self.m = m;
        self.normals.clear();
        self.offsets.clear();
        self.vertices.clear();
        self.center = *c;
        self.affine_dim = 0;
        self.empty = false;
    }

    /// The same parts for coordinates `x = σ x'` (vertices, offsets, center times `σ`).
    fn scale_by(&mut self, sigma: f64) -> Result<()> {
        if sigma != 1.0 {
            for v in self.vertices.iter_mut().chain(std::iter::once(&mut self.center)) {
                v.iter_mut().for_each(|x| *x *= sigma);
            }
            self.offsets.iter_mut().for_each(|h| *h *= sigma);
        }
        let values = self.vertices.iter().flat_map(|v| v.iter()).chain(&self.offsets).chain(&self.center);
        validate::finite_result("the polytope at the scale of its input", values)
    }
}

/// Every buffer the constructions use, kept by a [`PolytopeWorkspace`] between calls.
#[derive(Debug, Clone, Default)]
pub(crate) struct Scratch {
    parts: Parts,
    // Zonotope: all generator lengths (also the box section's row lengths), the merged unit
    // directions and lengths, the vertex keys.
    lens_all: Vec<f64>,
    dirs: Vec<Vec6>,
    lens: Vec<f64>,
    keys: zonotope::KeySet,
    // Box section: unit rows and slab bounds, the 2N candidate sides, the enumeration's row
    // values, degenerate vertices, kept sides.
    rows: Vec<Vec6>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    sides: Vec<Vec6>,
    side_offsets: Vec<f64>,
    sv: Vec<[f64; 3]>,
    pv: Vec<Vec6>,
    shared: Vec<usize>,
    keep: Vec<usize>,
    // The 3-D boundary, and its triangles kept while a polytope has none.
    on: Vec<usize>,
    angles: Vec<(f64, usize)>,
    spare_faces: Vec<[usize; 3]>,
    // The least-squares center of an empty box section: A, c and their QR scratch.
    ls: [Vec<f64>; 4],
}

/// Builds polytopes on buffers kept between calls: after a first call, constructing a
/// zonotope or box section of the same sizes (generators or rows N, dimension M, and the same
/// vertex and facet counts — always so for zonotopes in general position) allocates nothing.
/// [`Polytope::zonotope`] and [`Polytope::box_section`] run one of these once.
#[derive(Debug, Clone)]
pub struct PolytopeWorkspace {
    scratch: Scratch,
    polytope: Polytope,
}

impl Default for PolytopeWorkspace {
    fn default() -> Self {
        PolytopeWorkspace::new()
    }
}

impl PolytopeWorkspace {
    /// An empty workspace (its buffers grow on the first call).
    pub fn new() -> Self {
        let polytope = Polytope {
            normals: DMatrix::zeros(0, 0),
            offsets: DVector::zeros(0),
            vertices: DMatrix::zeros(0, 0),
            faces: None,
            center: DVector::zeros(0),
            affine_dim: 0,
            empty: true,
            scale: 0.0,
            generator_dirs: Vec::new(),
            generator_lens: Vec::new(),
        };
        PolytopeWorkspace { scratch: Scratch::default(), polytope }
    }

    /// [`Polytope::zonotope`] into this workspace; the result lives until the next call.
    pub fn zonotope(&mut self, generators: &DMatrix<f64>, center: &DVector<f64>) -> Result<&Polytope> {
        let (m, n) = generators.shape();
        check_dim("generators", (m, n), m, "M×N with 1 ≤ M ≤ 6 task axes")?;
        validate::vector_len("center", center, m, "one entry per row of generators")?;
        validate::finite_matrix("generators", generators)?;
        validate::finite_vector("center", center)?;
        // Work at unit scale (a power of two: exact), so no intermediate under- or overflows.
        let sigma = power_of_two(generators.amax().max(center.amax()).log2());
        zonotope::build(generators, center, sigma, &mut self.scratch)?;
        self.scratch.parts.scale_by(sigma)?;
        self.polytope.assemble_into(&mut self.scratch);
        let p = &mut self.polytope;
        p.generator_dirs.clone_from(&self.scratch.dirs);
        p.generator_lens.clear();
        p.generator_lens.extend(self.scratch.lens.iter().map(|l| l * sigma));
        Ok(&self.polytope)
    }

    /// [`Polytope::box_section`] into this workspace; the result lives until the next call.
    pub fn box_section(&mut self, q: &DMatrix<f64>, b: &DVector<f64>, tau_lim: &DVector<f64>) -> Result<&Polytope> {
        let (n, m) = q.shape();
        check_dim("q", (n, m), m, "N×M with 1 ≤ M ≤ 6 task axes")?;
        if n == 0 {
            return Err(CapabilityError::Shape { argument: "q", found: format!("{n}×{m}"), expected: "N×M with N ≥ 1 joints".to_owned() });
        }
        validate::vector_len("b", b, n, "one entry per row of q")?;
        validate::vector_len("tau_lim", tau_lim, n, "one torque limit per row of q")?;
        validate::finite_matrix("q", q)?;
        validate::finite_vector("b", b)?;
        if let Some(joint) = tau_lim.iter().position(|&t| !(t.is_finite() && t > 0.0)) {
            return Err(CapabilityError::TorqueLimit { joint, value: tau_lim[joint] });
        }
        // F = σ F' with σ a power of two near the size of the vertices, (τ + |b|)/|Q|: the
        // enumeration works at unit scale, exactly the same set.
        let reach = tau_lim.amax().max(b.amax());
        let sigma = power_of_two(reach.log2() - q.amax().log2());
        box_section::build(q, b, tau_lim, sigma, &mut self.scratch)?;
        self.scratch.parts.scale_by(sigma)?;
        self.polytope.assemble_into(&mut self.scratch);
        self.polytope.generator_dirs.clear();
        self.polytope.generator_lens.clear();
        Ok(&self.polytope)
    }

    /// The polytope of the last successful call (the empty 0-dimensional placeholder before).
    pub fn polytope(&self) -> &Polytope {
        &self.polytope
    }

    /// Takes the polytope of the last successful call out of the workspace.
    pub fn into_polytope(self) -> Polytope {
        self.polytope
    }
}

/// `2^round(e)`, `e` clamped to the normal range of `f64`; `1` for a non-finite `e` (zero input).
fn power_of_two(e: f64) -> f64 {
    if !e.is_finite() {
        return 1.0;
    }
    2f64.powi(e.round().clamp(-1000.0, 1000.0) as i32)
}

impl Polytope {
    /// The zonotope `{c + Σᵢ gᵢ tᵢ : |tᵢ| ≤ 1}`: the columns `gᵢ` of `generators` (M×N, already
    /// scaled by the torque limits; 1 ≤ M ≤ 6, N ≥ 0) about `center` (M), all finite.
    ///
    /// Zero generators are dropped, parallel ones merged ([`ZERO_GENERATOR_RTOL`],
    /// [`PARALLEL_TOL`]). If the remaining generators span fewer than M dimensions the zonotope is
    /// flat ([`Polytope::affine_dim`] `< M`, volume 0); it is then built in its own span and
    /// its half-spaces include the pairs `±u` pinning the directions `u` orthogonal to it.
    /// Facets, vertices and their exactness: module `zonotope`.
    pub fn zonotope(generators: &DMatrix<f64>, center: &DVector<f64>) -> Result<Polytope> {
        let mut ws = PolytopeWorkspace::new();
        ws.zonotope(generators, center)?;
        Ok(ws.into_polytope())
    }

    /// The box section `{F : −τ^lim ≤ Q F + b ≤ τ^lim}` for `q` (N×M, 1 ≤ M ≤ 6), `b` (N) and
    /// `tau_lim` (N, each finite and > 0), all finite.
    ///
    /// [`CapabilityError::UnboundedSection`] when `q` has rank below M (the set is unbounded);
    /// [`CapabilityError::PolytopeTooLarge`] when `C(N, M) >` [`SUBSET_LIMIT`]. An empty set (the
    /// bias `b` cannot be met) is returned as a value: [`Polytope::is_empty`], no vertices, the
    /// `2N` normalized input rows (zero rows left out) as half-spaces. Vertex enumeration and its exactness: module
    /// `box_section`.
    pub fn box_section(q: &DMatrix<f64>, b: &DVector<f64>, tau_lim: &DVector<f64>) -> Result<Polytope> {
        let mut ws = PolytopeWorkspace::new();
        ws.box_section(q, b, tau_lim)?;
        Ok(ws.into_polytope())
    }

    /// Writes the construction's parts into `self`, reusing its matrices when the shapes
    /// agree: orders a 2-D polygon counter-clockwise, triangulates a 3-D boundary.
    fn assemble_into(&mut self, s: &mut Scratch) {
        let p = &mut s.parts;
        let m = p.m;
        let scale = dense::scale_of(&p.vertices, m);
        let tol = TIGHT_RTOL * scale;
        let full = !p.empty && p.affine_dim == m;
        if full && m == 2 {
            hull::counter_clockwise(&mut p.vertices);
        }
        if full && m == 3 {
            let mut faces = self.faces.take().unwrap_or_else(|| std::mem::take(&mut s.spare_faces));
            hull::faces_3d(&p.normals, &p.offsets, &p.vertices, tol, &mut s.on, &mut s.angles, &mut faces);
            self.faces = Some(faces);
        } else if let Some(faces) = self.faces.take() {
            // Kept for the next full 3-D polytope (no allocation when the shape comes back).
            s.spare_faces = faces;
        }
        fill_rows(&mut self.normals, &p.normals, m);
        fill_rows(&mut self.vertices, &p.vertices, m);
        fill_vector(&mut self.offsets, &p.offsets);
        fill_vector(&mut self.center, &p.center[..m]);
        self.affine_dim = p.affine_dim;
        self.empty = p.empty;
        self.scale = scale;
    }

    /// Task dimension `M`.
    pub fn dim(&self) -> usize {
        self.center.len()
    }

    /// Dimension of the polytope itself (of the affine hull of its vertices): `M` when it is
    /// full-dimensional, less for a flat one (a rank-deficient generator matrix, or a section
    /// whose slabs only touch); 0 for a single point and for the empty set.
    pub fn affine_dim(&self) -> usize {
        self.affine_dim
    }

    /// `true` when no point satisfies the half-spaces (a box section whose bias `b` alone
    /// already violates the torque limits); there are then no vertices.
    pub fn is_empty(&self) -> bool {
        self.empty
    }

    /// The vertices, one per row (V×M), each once. For a full-dimensional M = 2 polygon in
    /// counter-clockwise order (see [`Polytope::boundary_2d`]). 0×M when empty.
    pub fn vertices(&self) -> &DMatrix<f64> {
        &self.vertices
    }

    /// The half-spaces `A x ≤ b`: `A` (k×M) with unit rows, `b` (k).
    ///
    /// For a full-dimensional polytope they are irredundant: each is a facet, tight at vertices
    /// spanning an `(M−1)`-dimensional plane, and no two coincide. A flat zonotope lists its own
    /// facets (lifted) and the pairs `±u` of the directions orthogonal to it; a flat box section
    /// its distinct input rows; an empty one all `2N` normalized input rows.
    pub fn halfspaces(&self) -> (&DMatrix<f64>, &DVector<f64>) {
        (&self.normals, &self.offsets)
    }

    /// For a full-dimensional polytope in M = 3: its boundary as triangles of row indices into
    /// [`Polytope::vertices`], each counter-clockwise seen from outside (normal
    /// `(v₁ − v₀) × (v₂ − v₀)` outward). Every facet's vertices are ordered around the facet
    /// centroid and fanned. `None` otherwise.
    pub fn faces(&self) -> Option<&[[usize; 3]]> {
        self.faces.as_deref()
    }

    /// For a full-dimensional polygon (M = 2): its vertices in counter-clockwise order (the rows
    /// of [`Polytope::vertices`]). `None` otherwise.
    pub fn boundary_2d(&self) -> Option<&DMatrix<f64>> {
        (self.dim() == 2 && self.affine_dim == 2 && !self.empty).then_some(&self.vertices)
    }

    /// The point directional lengths are measured from: for a zonotope its center `c` (its
    /// center of symmetry); for a box section the centroid (mean) of its vertices, interior to
    /// it, unique and cheap (the Chebyshev center, [`Polytope::chebyshev_center`], need not be
    /// unique). For an empty box section the torque-weighted least-squares point
    /// `argmin ‖L⁻¹(Q F + b)‖`, as for [`crate::Ellipsoid::center`].
    pub fn center(&self) -> &DVector<f64> {
        &self.center
    }

    /// The tolerance of the length comparisons: [`TIGHT_RTOL`] times the largest magnitude of a
    /// vertex coordinate.
    pub fn tolerance(&self) -> f64 {
        TIGHT_RTOL * self.scale
    }

    /// M-dimensional volume (the product of the task units, e.g. N³): `0` when empty or flat.
    ///
    /// A zonotope: `2^M Σ_S |det g_S|` over the M-subsets of its (merged) generators — exact
    /// whatever the facets' combinatorics near a degenerate structure (module `volume`).
    /// Otherwise M = 1: the length. M ≥ 2: the cone decomposition `vol(P) = (1/M) Σ_F h_F · vol(F)` over
    /// the facets `F`, `h_F` the distance of an interior point (the vertex centroid) to the
    /// facet's plane, each `vol(F)` by the same rule one dimension down, with the centroid of the
    /// facet's own vertices, down to edges (module `volume`). Exact up to round-off.
    pub fn volume(&self) -> f64 {
        if self.empty || self.affine_dim < self.dim() {
            return 0.0;
        }
        if !self.generator_dirs.is_empty()
            && let Some(v) = volume::zonotope_volume(&self.generator_dirs, &self.generator_lens, self.dim())
        {
            return v;
        }
        volume::volume(self)
    }

    /// Distance from [`Polytope::center`] to the boundary along `d` (any non-zero finite M-vector,
    /// normalized here): the largest `t` with `center + t·d̂` inside, `min (bᵢ − aᵢᵀcenter)/(aᵢᵀd̂)`
    /// over the half-spaces with `aᵢᵀd̂ > 0` — the same radial length as
    /// [`crate::Ellipsoid::length_along`], so the two compare directly about a common center (the
    /// support function is [`Polytope::support`]). `0` when empty, and along a direction leaving
    /// a flat polytope's plane. Rows with `aᵢᵀd̂ ≤ 1e-12` never bind.
    pub fn length_along(&self, d: &DVector<f64>) -> Result<f64> {
        let d = self.unit_direction(d)?;
        if self.empty {
            return Ok(0.0);
        }
        Ok(self.ray(&self.center, &d))
    }

    /// The largest `t ≥ 0` with `from + t·d̂` inside (`from` inside or on the boundary).
    fn ray(&self, from: &DVector<f64>, d: &DVector<f64>) -> f64 {
        let m = self.dim();
        let mut t = f64::INFINITY;
        for (row, &b) in self.normals.row_iter().zip(self.offsets.iter()) {
            let ad: f64 = (0..m).map(|j| row[j] * d[j]).sum();
            if ad > PARALLEL_ROW {
                let slack: f64 = b - (0..m).map(|j| row[j] * from[j]).sum::<f64>();
                t = t.min(slack.max(0.0) / ad);
            }
        }
        t
    }

    /// The support function `max_{x ∈ P} d̂ᵀx` (from the origin, `d` normalized here): the
    /// half-space `d̂ᵀx ≤ h` that just touches the polytope. `−∞` when empty.
    pub fn support(&self, d: &DVector<f64>) -> Result<f64> {
        let d = self.unit_direction(d)?;
        Ok(self.vertices.row_iter().map(|v| (0..self.dim()).map(|j| d[j] * v[j]).sum::<f64>()).fold(f64::NEG_INFINITY, f64::max))
    }

    /// How far one can go from the ORIGIN along `d` (normalized here) and stay inside: the
    /// largest `t ≥ 0` with `t·d̂` in the set, `min bᵢ/(aᵢᵀd̂)` over the half-spaces with
    /// `aᵢᵀd̂ > 0` (as [`Polytope::length_along`], from 0), as [`crate::Ellipsoid::reach_along`]. [`Reach::OriginOutside`] when the origin
    /// is not in the set (to [`Polytope::tolerance`]) or the set is empty.
    pub fn reach_along(&self, d: &DVector<f64>) -> Result<Reach> {
        let d = self.unit_direction(d)?;
        if self.empty || !self.contains(&DVector::zeros(self.dim()))? {
            return Ok(Reach::OriginOutside);
        }
        let t = self.ray(&DVector::zeros(self.dim()), &d);
        Ok(Reach::Feasible(t))
    }

    /// Whether `x` (M, finite) is in the set: `aᵢᵀx ≤ bᵢ + TIGHT_RTOL · max(scale, ‖x‖∞)` for every
    /// half-space (scale: the largest magnitude of a vertex coordinate). Always `false` when empty.
    pub fn contains(&self, x: &DVector<f64>) -> Result<bool> {
        validate::vector_len("x", x, self.dim(), "one entry per task axis")?;
        validate::finite_vector("x", x)?;
        if self.empty {
            return Ok(false);
        }
        let tol = TIGHT_RTOL * self.scale.max(x.amax());
        Ok(self.normals.row_iter().zip(self.offsets.iter()).all(|(row, &b)| (0..self.dim()).map(|j| row[j] * x[j]).sum::<f64>() <= b + tol))
    }

    /// The largest inscribed ball: its center and radius (`max r` subject to
    /// `aᵢᵀx + r ≤ bᵢ`, a dense LP in M + 1 variables solved by the simplex method from the
    /// vertex centroid, module `chebyshev`). `Ok(None)` when empty; radius 0 for a flat set.
    pub fn chebyshev_center(&self) -> Result<Option<(DVector<f64>, f64)>> {
        if self.empty {
            return Ok(None);
        }
        let m = self.dim();
        let mut start = [0.0; MAX_DIM];
        for v in self.vertices.row_iter() {
            for j in 0..m {
                start[j] += v[j] / self.vertices.nrows() as f64;
            }
        }
        let (x, r) = chebyshev::solve(&self.normals, &self.offsets, &start, m).ok_or(CapabilityError::Numerical { what: "the Chebyshev center (LP)" })?;
        Ok(Some((DVector::from_column_slice(&x[..m]), r)))
    }

    fn unit_direction(&self, d: &DVector<f64>) -> Result<DVector<f64>> {
        validate::vector_len("d", d, self.dim(), "one entry per task axis")?;
        validate::finite_vector("d", d)?;
        let big = d.amax();
        if big == 0.0 {
            return Err(CapabilityError::ZeroDirection { argument: "d" });
        }
        let scaled = d / big;
        Ok(&scaled / scaled.norm())
    }
}

/// `out` (k×M) with the rows `rows`, reallocated only when its shape changes.
fn fill_rows(out: &mut DMatrix<f64>, rows: &[Vec6], m: usize) {
    let k = rows.len();
    if out.shape() != (k, m) {
        // Reuse the storage (its capacity only grows): the vertex and facet counts of a box
        // section change from posture to posture.
        let mut buf: Vec<f64> = std::mem::replace(out, DMatrix::zeros(0, 0)).data.into();
        buf.clear();
        buf.resize(k * m, 0.0);
        *out = DMatrix::from_vec(k, m, buf);
    }
    for (r, row) in rows.iter().enumerate() {
        for c in 0..m {
            out[(r, c)] = row[c];
        }
    }
}

/// `out ← values`, reusing its storage.
fn fill_vector(out: &mut DVector<f64>, values: &[f64]) {
    if out.len() != values.len() {
        let mut buf: Vec<f64> = std::mem::replace(out, DVector::zeros(0)).data.into();
        buf.clear();
        buf.extend_from_slice(values);
        *out = DVector::from_vec(buf);
        return;
    }
    out.as_mut_slice().copy_from_slice(values);
}

/// Errors unless `1 ≤ m ≤ 6`.
fn check_dim(argument: &'static str, shape: (usize, usize), m: usize, expected: &str) -> Result<()> {
    if !(1..=MAX_DIM).contains(&m) {
        return Err(CapabilityError::Shape { argument, found: format!("{}×{}", shape.0, shape.1), expected: expected.to_owned() });
    }
    Ok(())
}
