//! The zonotope `Z = {c + Σᵢ gᵢ tᵢ : |tᵢ| ≤ 1}`: facets and vertices from the generators.
//!
//! **Preparation.** Zero generators are dropped and parallel ones merged (a merged generator is
//! the common unit direction times the sum of the lengths: `[−a, a]·u + [−b, b]·u =
//! [−(a+b), a+b]·u`), leaving `K` pairwise non-parallel unit directions `uᵢ` with lengths `ℓᵢ`.
//! If they span fewer than `M` dimensions (singular values of `[u₁ … u_K]`, [`super::RANK_RTOL`])
//! the zonotope is flat: it is built in the span (orthonormal basis from the SVD) and lifted,
//! with the pairs `±w` of the orthogonal directions `w` as extra half-spaces.
//!
//! **Facets.** A facet of a full-dimensional zonotope is the face maximizing `nᵀx` for a normal
//! `n` orthogonal to `M − 1` linearly independent generators `S` (any other `n` is maximized at
//! a face spanned by fewer directions). For each `(M−1)`-subset `S` the normal is the null vector
//! of `[u_S]ᵀ` (elimination with complete pivoting; a dependent subset is skipped), and
//! `maxₓ nᵀx = nᵀc + Σᵢ ℓᵢ |nᵀuᵢ|` — the facet `nᵀx ≤ h` and its mirror `−nᵀx ≤ −nᵀc + …`, both
//! irredundant: `2·C(K, M−1)` facets in general position.
//!
//! **Vertices.** On the facet of `n` the generators off the plane sit at `tᵢ = sign(nᵀuᵢ)`; the
//! facet is `c + Σ_{i∉Z} sign(nᵀuᵢ) gᵢ` plus the zonotope of the generators `Z` in the plane. In
//! general position `Z = S` is a basis of the plane, so the facet is a parallelotope and its
//! `2^{M−1}` corners (all signs on `S`) are vertices of `Z`; every vertex lies on a facet, so the
//! union over the facets is exactly the vertex set. A vertex is identified by its sign vector (a
//! `K`-bit key, `K ≤ 63`), so duplicates across facets are removed exactly by hashing the keys
//! (one per mirror pair `c ± w`, the zonotope being symmetric about `c`), and coordinates are
//! computed once per pair: `2 Σ_{k<M} C(K−1, k)` of them (126 for K = 7,
//! M = 6). When more than `M − 1` generators lie in a facet's plane (`|nᵀuᵢ| ≤`
//! [`super::PARALLEL_TOL`]), the facet is kept once (normals compared), all sign combinations of
//! its `Z` become candidates, and candidates are kept only if the normals of the facets tight at
//! them span `R^M` — the definition of a vertex. The common degenerate case, `M` generators in
//! the plane with one dependency `Σ cₜ gₜ = 0` (sat7's free-flying IME: the arm's null-space
//! motion needs no torque at its last two joints, so five generators depend), needs no test: a
//! sign pattern on `Z` is a vertex of the facet exactly when some functional realizes it, and by
//! Farkas' lemma the only patterns none realizes are `±sign(c)` on `supp(c)` (a functional with
//! `sign(uᵀgₜ) = sign(cₜ)` there would give `Σ cₜ uᵀgₜ > 0`).

use nalgebra::{DMatrix, DVector};

use super::dense::{self, MAX_DIM, Vec6};
use super::{PARALLEL_TOL, Parts, RANK_RTOL, SUBSET_LIMIT, Scratch, TIGHT_RTOL, ZERO_GENERATOR_RTOL, hull};
use crate::error::{CapabilityError, Result};
use crate::validate;

/// The most distinct generators: one bit each in a vertex's sign-vector key.
const MAX_GENERATORS: usize = 63;

/// The most generators in one facet plane (2^this candidates) in non-general position.
const MAX_IN_PLANE: usize = 20;

/// The most facet planes holding more than `M − 1` generators remembered by [`full`].
const MAX_PLANES: usize = 64;

/// A facet subset this close to dependent (smallest QR remainder of its unit directions), or
/// a generator this close to a facet plane without being in it (`|nᵀuᵢ|`), marks a near-
/// degenerate zonotope whose sliver facets rounding decides: its candidate vertices are then
/// checked ([`hull::retain_true_vertices`]) as in non-general position. Exact structures computed through
/// a factorization of condition `κ` arrive `≈ κ·ε` off (sat7's dependency: up to ~2e-10).
const NEAR_PLANE_TOL: f64 = 1e-6;

/// The relative accuracy assumed of the generators' directions (rounding through the forward
/// map's factorizations, `≈ κ·ε`): a facet normal from a subset with QR margin `r` is known to
/// `INPUT_RTOL / r`, and generators within that of its plane are in it.
const INPUT_RTOL: f64 = 1e-13;

/// The QR margin at or below which a facet subset of unit directions is dependent (above the
/// rounding an exact dependency shows after a factorization of condition `κ`: `≈ κ·ε`, up to
/// 2e-9 on sat7's).
const SUBSET_RTOL: f64 = 1e-8;

/// A facet subset with a QR margin below this, in a plane holding more generators, has its
/// normal recomputed from the best-conditioned subset of them.
const REFINE_MARGIN: f64 = 1e-3;

/// Entries of a circuit (the dependency of `M` generators in a plane) at or below this fraction
/// of its largest are zero: those generators are not in it.
const CIRCUIT_RTOL: f64 = 1e-9;

/// The dependency `c` (`Σₜ cₜ gₜ = 0`, `c ≠ 0`) of the `M` unit directions `dirs[idx[t]]` when
/// they span exactly `M − 1` dimensions (the null vector of the `M × M` matrix of them as
/// columns, from `M − 1` of its rows that are independent); `None` otherwise.
fn circuit(dirs: &[Vec6], idx: &[usize], m: usize) -> Option<Vec6> {
    let rows: Vec6x6 = std::array::from_fn(|j| std::array::from_fn(|t| if t < idx.len() && j < m { dirs[idx[t]][j] } else { 0.0 }));
    for drop in 0..m {
        let mut sub = [[0.0; MAX_DIM]; MAX_DIM];
        let mut r = 0;
        for (j, row) in rows.iter().enumerate().take(m) {
            if j != drop {
                sub[r] = *row;
                r += 1;
            }
        }
        let mut c = [0.0; MAX_DIM];
        if dense::null_vector(&sub[..m - 1], m, RANK_RTOL, &mut c).is_some() {
            // The dropped row must be in the span of the others: the columns then depend by c.
            let residual = dense::dot(&rows[drop], &c, m).abs();
            return (residual <= 1e3 * RANK_RTOL).then_some(c);
        }
    }
    None
}

type Vec6x6 = [Vec6; MAX_DIM];

/// The generators of the plane `nᵀx = 0` (those of `in_s` and those within `tol` of it) into
/// `in_plane` (the first [`MAX_IN_PLANE`]), and of the others the sign key `base` (bit i set when
/// `nᵀuᵢ > 0`), the reach `Σ ℓᵢ |nᵀuᵢ|`; returns `(base, reach, count in plane, near)`, `near`
/// when one of the others is within [`NEAR_PLANE_TOL`] of the plane.
fn classify(n: &Vec6, dirs: &[Vec6], lens: &[f64], in_s: u64, tol: f64, m: usize, in_plane: &mut [usize; MAX_IN_PLANE]) -> (u64, f64, usize, bool) {
    let (mut base, mut reach, mut zc, mut near) = (0u64, 0.0, 0usize, false);
    for (i, (u, l)) in dirs.iter().zip(lens).enumerate() {
        let d = dense::dot(n, u, m);
        if (in_s >> i) & 1 == 1 || d.abs() <= tol {
            if zc < MAX_IN_PLANE {
                in_plane[zc] = i;
            }
            zc += 1;
        } else {
            near |= d.abs() <= NEAR_PLANE_TOL;
            reach += d.abs() * l;
            if d > 0.0 {
                base |= 1 << i;
            }
        }
    }
    (base, reach, zc, near)
}

/// Builds the zonotope of the columns of `gens / sigma` (M×N) about `center / sigma`
/// (validated) into `s.parts`.
pub(super) fn build(gens: &DMatrix<f64>, center: &DVector<f64>, sigma: f64, s: &mut Scratch) -> Result<()> {
    let m = gens.nrows();
    let mut c = [0.0; MAX_DIM];
    for i in 0..m {
        c[i] = center[i] / sigma;
    }
    merge(gens, sigma, s)?;
    if s.dirs.len() > MAX_GENERATORS {
        return Err(CapabilityError::PolytopeTooLarge {
            what: "distinct (non-parallel, non-zero) generators of the zonotope",
            count: s.dirs.len(),
            limit: MAX_GENERATORS,
        });
    }
    let Scratch { dirs, lens, keys, parts, keep, .. } = s;
    // Gram–Schmidt on the unit directions; the SVD only for a flat zonotope.
    if dense::rank_of(dirs.iter(), m, RANK_RTOL) < m {
        return flat(dirs, lens, &c, m, keys, keep, parts);
    }
    full(dirs, lens, &c, m, keys, keep, parts)
}

/// Drops the zero columns of `gens / sigma` and merges the parallel ones into `s.dirs` (unit
/// directions) and `s.lens` (lengths).
fn merge(gens: &DMatrix<f64>, sigma: f64, s: &mut Scratch) -> Result<()> {
    let m = gens.nrows();
    let big = gens.amax() / sigma;
    s.lens_all.clear();
    for col in gens.column_iter() {
        // Scaled by the largest entry: no overflow for any finite input.
        let len = if big > 0.0 { big * col.iter().map(|x| (x / sigma / big).powi(2)).sum::<f64>().sqrt() } else { 0.0 };
        s.lens_all.push(len);
    }
    validate::finite_result("the generator lengths", s.lens_all.iter())?;
    let longest = s.lens_all.iter().copied().fold(0.0, f64::max);
    s.dirs.clear();
    s.lens.clear();
    for (col, &len) in gens.column_iter().zip(&s.lens_all) {
        if len <= ZERO_GENERATOR_RTOL * longest || len == 0.0 {
            continue;
        }
        let mut u = [0.0; MAX_DIM];
        for i in 0..m {
            u[i] = col[i] / sigma / len;
        }
        let parallel = s.dirs.iter().position(|d| {
            let (mut plus, mut minus) = (0.0f64, 0.0f64);
            for i in 0..m {
                plus = plus.max((u[i] - d[i]).abs());
                minus = minus.max((u[i] + d[i]).abs());
            }
            plus.min(minus) <= PARALLEL_TOL
        });
        match parallel {
            Some(k) => s.lens[k] += len,
            None => {
                s.dirs.push(u);
                s.lens.push(len);
            }
        }
    }
    Ok(())
}

/// The numerical rank of `[u₁ … u_K]` (M×K) and an orthonormal basis of `R^M` (M×M, columns),
/// its first `rank` columns spanning the directions.
fn rank_and_basis(dirs: &[Vec6], m: usize) -> Result<(usize, DMatrix<f64>)> {
    // Zero columns pad to M×max(K, M), so U is M×M.
    let cols = dirs.len().max(m);
    let a = DMatrix::from_fn(m, cols, |r, k| dirs.get(k).map_or(0.0, |d| d[r]));
    let svd = validate::svd("the SVD of the generators", a, true, false)?;
    let u = svd.u.ok_or(CapabilityError::Numerical { what: "the SVD of the generators" })?;
    let s = &svd.singular_values;
    let rank = s.iter().filter(|&&x| x > RANK_RTOL * s[0]).count();
    Ok((rank, u.columns(0, m).into_owned()))
}

/// A zonotope whose generators span `r < M` dimensions: built in the span, lifted back (into
/// `parts`; this degenerate path allocates).
fn flat(dirs: &[Vec6], lens: &[f64], c: &Vec6, m: usize, keys: &mut KeySet, keep: &mut Vec<usize>, parts: &mut Parts) -> Result<()> {
    let (rank, basis) = if dirs.is_empty() { (0, DMatrix::identity(m, m)) } else { rank_and_basis(dirs, m)? };
    if rank == m {
        // Gram–Schmidt saw a dependence the SVD does not: full after all.
        return full(dirs, lens, c, m, keys, keep, parts);
    }
    parts.reset(m, c);
    let lift = |y: &[f64]| {
        let mut x = [0.0; MAX_DIM];
        for i in 0..m {
            x[i] = (0..y.len()).map(|k| basis[(i, k)] * y[k]).sum();
        }
        x
    };
    if rank == 0 {
        parts.vertices.push(*c);
    } else {
        // Coordinates in the span: gᵢ ↦ Bᵀgᵢ.
        let sub_gens = DMatrix::from_fn(rank, dirs.len(), |k, j| (0..m).map(|i| basis[(i, k)] * dirs[j][i]).sum::<f64>() * lens[j]);
        let mut sub = Scratch::default();
        build(&sub_gens, &DVector::zeros(rank), 1.0, &mut sub)?;
        let sub = sub.parts;
        for v in &sub.vertices {
            let x = lift(&v[..rank]);
            parts.vertices.push(std::array::from_fn(|i| if i < m { c[i] + x[i] } else { 0.0 }));
        }
        for (n, &h) in sub.normals.iter().zip(&sub.offsets) {
            let nl = lift(&n[..rank]);
            parts.offsets.push(h + dense::dot(&nl, c, m));
            parts.normals.push(nl);
        }
        parts.affine_dim = sub.affine_dim;
    }
    // The directions orthogonal to the span pin the set to its plane.
    for k in rank..m {
        let mut w = [0.0; MAX_DIM];
        for i in 0..m {
            w[i] = basis[(i, k)];
        }
        let h = dense::dot(&w, c, m);
        parts.normals.push(w);
        parts.offsets.push(h);
        parts.normals.push(w.map(|x| -x));
        parts.offsets.push(-h);
    }
    Ok(())
}

/// A set of distinct keys (the sign vectors with bit 0 clear: a vertex and its mirror through
/// `c` share one), remembering the insertion order: a bitmap of all `2^K` keys for
/// `K ≤` [`BITMAP_GENERATORS`], else open addressing (`u64::MAX` marks a free slot).
#[derive(Debug, Clone, Default)]
pub(super) struct KeySet {
    table: Vec<u64>,
    /// One bit per possible key (bitmap mode: `table` empty).
    bits: Vec<u64>,
    keys: Vec<u64>,
}

/// Up to this many generators the keys are kept in a bitmap (`2^K` bits: 512 bytes at 12).
const BITMAP_GENERATORS: usize = 12;

impl KeySet {
    /// Empties the set for keys of `generators` bits, with room for `n` keys (reusing the
    /// buffers).
    fn reset(&mut self, generators: usize, n: usize) {
        self.table.clear();
        self.bits.clear();
        if generators <= BITMAP_GENERATORS {
            self.bits.resize((1usize << generators).div_ceil(64), 0);
        } else {
            let size = (2 * n + 2).next_power_of_two();
            self.table.resize(size, u64::MAX);
        }
        self.keys.clear();
        self.keys.reserve(n);
    }

    #[inline]
    fn slot(&self, key: u64) -> usize {
        ((key ^ (key >> 31)).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 17) as usize & (self.table.len() - 1)
    }

    /// Doubles the table (only when more keys come than were reserved for).
    #[cold]
    fn grow(&mut self) {
        let keys = std::mem::take(&mut self.keys);
        let size = (4 * keys.len() + 2).next_power_of_two();
        self.table.clear();
        self.table.resize(size, u64::MAX);
        self.keys.reserve(2 * keys.len());
        for k in keys {
            self.insert(k);
        }
    }

    #[inline]
    fn insert(&mut self, key: u64) {
        if !self.bits.is_empty() {
            let (word, bit) = ((key >> 6) as usize, 1u64 << (key & 63));
            if self.bits[word] & bit == 0 {
                self.bits[word] |= bit;
                self.keys.push(key);
            }
            return;
        }
        if 2 * (self.keys.len() + 1) > self.table.len() {
            self.grow();
        }
        let mask = self.table.len() - 1;
        let mut i = self.slot(key);
        loop {
            let t = self.table[i];
            if t == key {
                return;
            }
            if t == u64::MAX {
                self.table[i] = key;
                self.keys.push(key);
                return;
            }
            i = (i + 1) & mask;
        }
    }
}

/// A full-dimensional zonotope of the `K ≥ M` unit directions `dirs` with lengths `lens`
/// (monomorphized per dimension: the loops over the `M` coordinates have constant bounds).
fn full(dirs: &[Vec6], lens: &[f64], c: &Vec6, m: usize, keys: &mut KeySet, keep: &mut Vec<usize>, parts: &mut Parts) -> Result<()> {
    match m {
        1 => full_of::<1>(dirs, lens, c, keys, keep, parts),
        2 => full_of::<2>(dirs, lens, c, keys, keep, parts),
        3 => full_of::<3>(dirs, lens, c, keys, keep, parts),
        4 => full_of::<4>(dirs, lens, c, keys, keep, parts),
        5 => full_of::<5>(dirs, lens, c, keys, keep, parts),
        _ => full_of::<6>(dirs, lens, c, keys, keep, parts),
    }
}

fn full_of<const M: usize>(dirs: &[Vec6], lens: &[f64], c: &Vec6, keys: &mut KeySet, keep: &mut Vec<usize>, parts: &mut Parts) -> Result<()> {
    let m = M;
    let k = dirs.len();
    let s = m - 1;
    let subsets = dense::binomial(k, s);
    if subsets > 10 * SUBSET_LIMIT {
        return Err(CapabilityError::PolytopeTooLarge {
            what: "facets 2·C(K, M−1) of the zonotope",
            count: subsets.saturating_mul(2),
            limit: 20 * SUBSET_LIMIT,
        });
    }
    let all: u64 = if k == 64 { u64::MAX } else { (1u64 << k) - 1 };
    let expected: usize = 2 * (0..m).map(|j| dense::binomial(k - 1, j)).sum::<usize>();
    keys.reset(k, expected / 2);
    parts.reset(m, c);
    let Parts { normals, offsets, vertices, .. } = parts;
    normals.reserve(2 * subsets);
    offsets.reserve(2 * subsets);
    let mut in_plane = [0usize; MAX_IN_PLANE];
    let mut degenerate = false;
    let mut idx = [0usize, 1, 2, 3, 4, 5];
    let idx = &mut idx[..s];
    let mut rows = [[0.0; MAX_DIM]; MAX_DIM];
    let nc_of = |n: &Vec6| dense::dot(n, c, m);
    // The generators in each facet plane holding more than M − 1 of them (bit masks): a subset
    // inside one spans that plane, whose facet pair is already listed.
    // (At most MAX_PLANES kept: past them a subset is only found listed by its normal.)
    let (mut planes, mut np) = ([0u64; MAX_PLANES], 0);
    loop {
        let in_s: u64 = idx.iter().fold(0, |acc, &i| acc | 1 << i);
        let listed = planes[..np].iter().any(|&p| in_s & !p == 0);
        let mut n = [0.0; MAX_DIM];
        let margin = if listed {
            None
        } else {
            for (t, &i) in idx.iter().enumerate() {
                rows[t] = dirs[i];
            }
            // A subset this close to dependent is dependent: its normal would be known to no
            // better than ε / margin, and its face is lower-dimensional but for rounding.
            dense::null_vector(&rows[..s], m, SUBSET_RTOL, &mut n)
        };
        if let Some(margin) = margin {
            // Nearly dependent: the normal carries ≈ ε / margin of rounding into the signs.
            degenerate |= margin <= NEAR_PLANE_TOL;
            // A generator is in the plane to within what the normal is known to: rounding of
            // the inputs (INPUT_RTOL) amplified by the subset's conditioning.
            let mut in_plane_tol = PARALLEL_TOL.max(INPUT_RTOL / margin);
            let (mut base, mut reach, mut zc, mut near) = classify(&n, dirs, lens, in_s, in_plane_tol, m, &mut in_plane);
            if zc > s && zc <= MAX_IN_PLANE && margin < REFINE_MARGIN {
                // More generators in the plane than S, and S ill-conditioned: its normal is the
                // best-conditioned (M−1)-subset's of them (the plane is the same, its normal
                // known to ε / margin; sat7 near a singular posture: 1.9e-9 off from S's).
                let (members, mut best) = (in_plane, margin);
                let mut sub = [0usize, 1, 2, 3, 4, 5];
                let sub = &mut sub[..s];
                let mut refined = [0.0; MAX_DIM];
                loop {
                    for (t, &j) in sub.iter().enumerate() {
                        rows[t] = dirs[members[j]];
                    }
                    if let Some(r) = dense::null_vector(&rows[..s], m, PARALLEL_TOL, &mut refined).filter(|&r| r > best) {
                        best = r;
                        n = refined;
                    }
                    if !dense::next_subset(sub, zc) {
                        break;
                    }
                }
                in_plane_tol = PARALLEL_TOL.max(INPUT_RTOL / best);
                (base, reach, zc, near) = classify(&n, dirs, lens, in_s, in_plane_tol, m, &mut in_plane);
            }
            degenerate |= near;
            let nc = nc_of(&n);
            if zc == s {
                // General position: the facet is the parallelotope of S.
                normals.push(n);
                offsets.push(nc + reach);
                normals.push(n.map(|x| -x));
                offsets.push(reach - nc);
                // The 2^(M−1) sign patterns on S in Gray-code order: one bit flips per step.
                let mut key = base;
                keys.insert(if key & 1 == 1 { key ^ all } else { key });
                for step in 1..1u64 << s {
                    key ^= 1 << idx[step.trailing_zeros() as usize];
                    keys.insert(if key & 1 == 1 { key ^ all } else { key });
                }
            } else {
                if zc > MAX_IN_PLANE {
                    return Err(CapabilityError::PolytopeTooLarge { what: "generators in one facet plane of the zonotope", count: zc, limit: MAX_IN_PLANE });
                }
                let seen = normals.iter().any(|o| (0..m).all(|j| (o[j] - n[j]).abs() <= in_plane_tol));
                if !seen {
                    if np < MAX_PLANES {
                        planes[np] = in_plane[..zc].iter().fold(0, |acc, &i| acc | 1 << i);
                        np += 1;
                    }
                    normals.push(n);
                    offsets.push(nc + reach);
                    normals.push(n.map(|x| -x));
                    offsets.push(reach - nc);
                    // M generators in the (M−1)-dimensional plane with a single dependency
                    // Σ cₜ gₜ = 0: the facet's vertices are exactly the sign patterns other than
                    // ±sign(c) on supp(c) (module docs), so no candidate needs the vertex test.
                    let single = if zc == m { circuit(dirs, &in_plane[..zc], m) } else { None };
                    let (mut plus, mut support) = (0u64, 0u64);
                    if let Some(c) = &single {
                        let big = c[..zc].iter().fold(0.0f64, |a, x| a.max(x.abs()));
                        for (t, &x) in c[..zc].iter().enumerate() {
                            if x.abs() > CIRCUIT_RTOL * big {
                                support |= 1 << t;
                                if x > 0.0 {
                                    plus |= 1 << t;
                                }
                            }
                        }
                    } else {
                        degenerate = true;
                    }
                    // Every sign pattern on Z, in Gray-code order (one bit flips per step).
                    let (mut combo, mut key) = (0u64, base);
                    for step in 0..1u64 << zc {
                        if step > 0 {
                            let t = step.trailing_zeros() as usize;
                            combo ^= 1 << t;
                            key ^= 1 << in_plane[t];
                        }
                        if single.is_some() && (combo & support == plus || combo & support == support & !plus) {
                            continue;
                        }
                        keys.insert(if key & 1 == 1 { key ^ all } else { key });
                    }
                }
            }
        }
        if !dense::next_subset(idx, k) {
            break;
        }
    }
    // Each key stands for a vertex c + w and its mirror c − w.
    vertices.reserve(2 * keys.keys.len());
    // w = Σᵢ ±gᵢ = −Σᵢ gᵢ + 2 Σ_{bit i set} gᵢ.
    let mut minus = [0.0; MAX_DIM];
    for i in 0..k {
        for j in 0..m {
            minus[j] -= lens[i] * dirs[i][j];
        }
    }
    for &key in &keys.keys {
        let mut w = minus;
        let mut bits = key;
        while bits != 0 {
            let i = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let t = 2.0 * lens[i];
            for j in 0..m {
                w[j] += t * dirs[i][j];
            }
        }
        vertices.push(std::array::from_fn(|j| c[j] + w[j]));
        vertices.push(std::array::from_fn(|j| c[j] - w[j]));
    }
    validate::finite_result("the zonotope vertices", vertices.iter().flat_map(|v| v.iter()).chain(offsets.iter()))?;
    if degenerate {
        let scale = dense::scale_of(vertices, m);
        let tol = TIGHT_RTOL * scale;
        hull::retain_true_vertices(normals, offsets, vertices, m, tol);
        // A subset dependent but for rounding gives the supporting plane of a lower face: only
        // the half-spaces tight on an (M−1)-dimensional set of vertices are facets.
        hull::facets(normals, offsets, vertices, m, tol, keep);
        if keep.len() < normals.len() {
            for (to, &from) in keep.iter().enumerate() {
                normals[to] = normals[from];
                offsets[to] = offsets[from];
            }
            normals.truncate(keep.len());
            offsets.truncate(keep.len());
        }
    }
    parts.affine_dim = m;
    Ok(())
}
