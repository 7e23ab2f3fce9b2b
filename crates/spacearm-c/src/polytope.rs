//! The exact capability polytope of a request at one posture (docs/theory.md §7):
//! [`sa_capability_polytope`] and its output struct [`sa_polytope_out`].

use std::ffi::c_int;

use spacearm_capability::Polytope;

use crate::buffers::input;
use crate::capability::optional_output;
use crate::handles::{pair, sa_data, sa_model};
use crate::request::{Asked, sa_request, workspace};
use crate::status::{Failure, SA_ERR_ARGUMENT, fail, guard, null};

/// Where `sa_capability_polytope` writes the polytope of its request: caller-owned buffers for
/// the task dimension M (the number of bits in `sa_request.axes`), rows of M doubles, row-major,
/// coordinates in the order vx vy vz wx wy wz as for `sa_ellipsoid_out`.
///
/// The counts are always written (when their pointers are not NULL), also when a buffer is too
/// small: the call then fails with SA_ERR_ARGUMENT naming the buffer and the rows it needs, so a
/// caller can allocate and call again. Bounds for N joints: a zonotope has at most
/// 2·C(N, M−1) facets and 2·Σ_{k<M} C(N−1, k) vertices (N = 7, M = 6: 14 and 126); a box
/// section at most 2N facets and 2^M·C(N, M) vertices.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct sa_polytope_out {
    /// M, the row length the buffers below were sized for: must equal the number of task axes of
    /// the request (checked, SA_ERR_ARGUMENT).
    pub dim: usize,
    /// Rows available in `vertices`.
    pub vertex_capacity: usize,
    /// The vertices (vertex_capacity × M, row-major), each once; NULL to skip.
    pub vertices: *mut f64,
    /// The number of vertices V (1); NULL to skip (then `vertices` must be NULL too).
    pub vertex_count: *mut usize,
    /// Rows available in `normals` and `offsets`.
    pub halfspace_capacity: usize,
    /// The unit outward normals a_i of the half-spaces a_i·x <= b_i (halfspace_capacity × M,
    /// row-major), irredundant (each a facet); NULL to skip.
    pub normals: *mut f64,
    /// The offsets b_i (halfspace_capacity); NULL to skip.
    pub offsets: *mut f64,
    /// The number of half-spaces (1); NULL to skip (then `normals`, `offsets` must be NULL too).
    pub halfspace_count: *mut usize,
    /// The M-dimensional volume (1), in the product of the task units; 0 when empty or flat.
    pub volume: *mut f64,
    /// The center lengths are measured from (M): a zonotope's center, a box section's vertex
    /// centroid; NULL to skip.
    pub center: *mut f64,
    /// 1 if the set is empty (the bias torques alone exceed a limit), else 0 (1 int).
    pub empty: *mut c_int,
}

/// Writes `rows` (count × m, read by `row(k, j)`) into `buf` of `capacity` rows, and `count` to
/// `count_out`; a too small buffer is an error naming it.
///
/// # Safety
/// Each pointer NULL or of its documented size.
unsafe fn rows_out(
    name: &str,
    m: usize,
    capacity: usize,
    buf: *mut f64,
    count_out: *mut usize,
    count: usize,
    row: impl Fn(usize, usize) -> f64,
) -> Result<(), Failure> {
    // SAFETY: the caller's contract.
    if let Some(c) = unsafe { count_out.as_mut() } {
        *c = count;
    } else if !buf.is_null() {
        return Err(null(&format!("the count of out.{name} (out.{name} is not NULL)")));
    }
    if buf.is_null() {
        return Ok(());
    }
    if count > capacity {
        return Err(fail(SA_ERR_ARGUMENT, format!("out.{name} has room for {capacity} rows; this polytope needs {count} (the count is written)")));
    }
    // SAFETY: the caller's contract: `capacity × m` writable doubles.
    let out = unsafe { optional_output(&format!("out.{name}"), buf, capacity * m)? }.ok_or_else(|| null(name))?;
    for k in 0..count {
        for j in 0..m {
            out[k * m + j] = row(k, j);
        }
    }
    Ok(())
}

/// Writes `p` to `out` (dimension checked by the caller).
///
/// # Safety
/// `out`'s pointers NULL or of their documented sizes.
unsafe fn write(p: &Polytope, out: &sa_polytope_out) -> Result<(), Failure> {
    let m = p.dim();
    let v = p.vertices();
    let (a, b) = p.halfspaces();
    // SAFETY: forwarded.
    unsafe {
        rows_out("vertices", m, out.vertex_capacity, out.vertices, out.vertex_count, v.nrows(), |k, j| v[(k, j)])?;
        rows_out("normals", m, out.halfspace_capacity, out.normals, out.halfspace_count, a.nrows(), |k, j| a[(k, j)])?;
        rows_out("offsets", 1, out.halfspace_capacity, out.offsets, out.halfspace_count, b.len(), |k, _| b[k])?;
        if let Some(c) = optional_output("out.center", out.center, m)? {
            c.copy_from_slice(p.center().as_slice());
        }
        if let Some(x) = out.volume.as_mut() {
            *x = p.volume();
        }
        if let Some(x) = out.empty.as_mut() {
            *x = c_int::from(p.is_empty());
        }
    }
    Ok(())
}

/// The exact polytope of `request` at joint positions `q` (nq), fixed or floating base
/// (docs/theory.md §7): the set over the torque box |τ_i| <= τ_i^lim instead of the ellipsoid's
/// ball — for SA_IME_PAPER the box section {x : |Q x + b| <= τ^lim} of the paper's torque map,
/// for SA_IME_TORQUE_OPTIMAL the forward zonotope of what some torque in the box produces (the
/// fixed-base MFE is the static force polytope for both). It contains `sa_capability`'s
/// ellipsoid of the same request. Same inputs, bias and errors as `sa_capability`, plus
/// SA_ERR_ARGUMENT for a buffer with too few rows (the counts are written first) and for more
/// than 5000 row subsets of a box section. Allocates (the polytope is built on the heap).
///
/// # Safety
/// Handles NULL or live; `request` and `out` NULL or readable, their pointers NULL or of their
/// stated lengths; `q` NULL or `q_len` doubles; outputs not overlapping inputs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sa_capability_polytope(
    model: *const sa_model,
    data: *mut sa_data,
    request: *const sa_request,
    q: *const f64,
    q_len: usize,
    out: *const sa_polytope_out,
) -> c_int {
    guard(|| {
        // SAFETY: contract.
        let (model, d) = unsafe { pair(model, data)? };
        // SAFETY: contract.
        let request = unsafe { request.as_ref() }.ok_or_else(|| null("request"))?;
        // SAFETY: contract (the request's pointers).
        let asked = unsafe { Asked::of(model, request)? };
        // SAFETY: contract.
        let q = unsafe { input("q", q, q_len, d.nq)? };
        // SAFETY: contract.
        let out = unsafe { out.as_ref() }.ok_or_else(|| null("out"))?;
        let m = asked.dim();
        if out.dim != m {
            return Err(fail(SA_ERR_ARGUMENT, format!("out.dim is {}, expected {m} (the number of task axes in request.axes)", out.dim)));
        }
        let ws = workspace(model, &mut d.capability, &mut d.direction, &asked)?;
        let p = ws.evaluate_polytope_into(model, &mut d.data, q)?;
        // SAFETY: contract (the output struct's pointers).
        unsafe { write(p, out) }
    })
}
