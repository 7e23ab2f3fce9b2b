//! Batches: one computation over a `(k, nq)` row-major stack of postures on every core (rayon).
//!
//! Each parallel job clones the caller's [`Data`] (base pose and gravity included) and the
//! workspace once (`for_each_init` / `map_init`) and runs, per posture, the very function a single
//! call runs ([`CapabilityWorkspace::evaluate`]), so a batch equals a loop of single calls bit for
//! bit. Postures are independent; errors name the posture index.
//!
//! - [`CapabilityWorkspace::evaluate_batch`]: one `Result<Ellipsoid>` per posture.
//! - [`CapabilityWorkspace::evaluate_batch_into`]: stacked row-major arrays ([`EllipsoidBatch`],
//!   buffers owned and reused by the caller), stopping at the first failing posture or marking
//!   it invalid ([`OnError`]).
//! - [`run`]: the runner under both, for any per-posture computation writing fixed-width rows
//!   (the Python binding's other batch calls use it too).

use std::fmt;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::DVector;
use rayon::prelude::*;
use spacearm_dynamics::Data;
use spacearm_model::Model;

use crate::capability::CapabilityWorkspace;
use crate::ellipsoid::Ellipsoid;
use crate::error::{CapabilityError, Result};

/// What a batch does at a posture whose computation fails (e.g. a singular Jacobian).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum OnError {
    /// Stop with the error of the first failing posture (by index): [`BatchError::Posture`].
    #[default]
    Stop,
    /// Fill that posture's rows with NaN, leave its `valid` flag `false`, and go on.
    Nan,
}

/// Why a batch stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum BatchError<E = CapabilityError> {
    /// The batch's own input is malformed (`qs` not `k × nq`, an output of the wrong length, a
    /// bad direction); no posture was computed.
    Input(CapabilityError),
    /// The computation failed at posture `index` (row `index` of `qs`, 0-based): the first such
    /// posture by index.
    Posture {
        /// 0-based row of `qs`.
        index: usize,
        /// What failed there.
        error: E,
    },
    /// The `interrupt` hook asked to stop (e.g. Ctrl-C in the Python binding).
    Interrupted,
}

impl<E: fmt::Display> fmt::Display for BatchError<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BatchError::Input(e) => e.fmt(f),
            BatchError::Posture { index, error } => write!(f, "posture {index}: {error}"),
            BatchError::Interrupted => f.write_str("the batch was interrupted"),
        }
    }
}

impl<E: fmt::Debug + fmt::Display> std::error::Error for BatchError<E> {}

/// The caller's output buffers of [`run`] for `k` postures: field `f` is a row-major
/// `(k, widths[f])` array, `valid[i]` whether posture `i` was computed (`k = valid.len()`).
#[derive(Debug)]
pub struct BatchOutputs<'a, const N: usize> {
    /// The fields, each of length `k · widths[f]`.
    pub fields: [&'a mut [f64]; N],
    /// Numbers per posture of each field.
    pub widths: [usize; N],
    /// One flag per posture, set to `true` when its computation succeeded.
    pub valid: &'a mut [bool],
}

/// Postures per parallel job: large enough that a job's setup (cloning the workspace and the
/// data) is noise, small enough to balance two cores on a few thousand postures.
const BLOCK: usize = 256;

/// Blocks per group: between groups the batch calls `interrupt`.
const GROUP: usize = 256;

/// One parallel job: the first posture's index, its rows of every field, its valid flags.
type Job<'a, const N: usize> = (usize, [&'a mut [f64]; N], &'a mut [bool]);

/// Runs `row(state, q_i, outs_i)` for every posture `q_i` (row `i` of the row-major `qs`, `nq`
/// entries each), `outs_i[f]` being row `i` of field `f` of `out`, in parallel over blocks of
/// postures, each job with its own clone of `template` (e.g. a [`Data`] and a workspace).
///
/// A failing posture's rows are filled with NaN and its `valid` flag stays `false`; with
/// [`OnError::Stop`] the first failing posture (by index) is returned as
/// [`BatchError::Posture`] (postures after it may be skipped). `interrupt` is called on the
/// calling thread after every group of `256 × 256` postures; `true` stops the batch
/// ([`BatchError::Interrupted`]).
pub fn run<const N: usize, S, E, F, I>(
    template: &S,
    qs: &[f64],
    nq: usize,
    out: BatchOutputs<'_, N>,
    on_error: OnError,
    mut interrupt: I,
    row: F,
) -> Result<(), BatchError<E>>
where
    S: Clone + Send + Sync,
    E: Send,
    F: Fn(&mut S, &[f64], &mut [&mut [f64]; N]) -> Result<(), E> + Sync,
    I: FnMut() -> bool,
{
    let BatchOutputs { fields, widths, valid } = out;
    let k = valid.len();
    if qs.len() != k * nq {
        return Err(BatchError::Input(CapabilityError::Shape {
            argument: "qs",
            found: format!("of length {}", qs.len()),
            expected: format!("of length k·nq = {k}·{nq} (k postures of nq joint positions, row-major)"),
        }));
    }
    for (f, field) in fields.iter().enumerate() {
        if field.len() != k * widths[f] {
            return Err(BatchError::Input(CapabilityError::Shape {
                argument: "outputs",
                found: format!("field {f} of length {}", field.len()),
                expected: format!("of length k·width = {k}·{} (one row per posture)", widths[f]),
            }));
        }
    }
    valid.fill(false);
    // Split every field into blocks of BLOCK rows: jobs own disjoint slices.
    let nblocks = k.div_ceil(BLOCK);
    let mut jobs: Vec<Job<'_, N>> = Vec::with_capacity(nblocks);
    {
        let mut rest = fields;
        let mut valid_rest: &mut [bool] = valid;
        for b in 0..nblocks {
            let rows = BLOCK.min(k - b * BLOCK);
            let mut f = 0;
            let block: [&mut [f64]; N] = rest.each_mut().map(|r| {
                let (head, tail) = std::mem::take(r).split_at_mut(rows * widths[f]);
                *r = tail;
                f += 1;
                head
            });
            let (vh, vt) = std::mem::take(&mut valid_rest).split_at_mut(rows);
            valid_rest = vt;
            jobs.push((b * BLOCK, block, vh));
        }
    }
    let first_bad = AtomicUsize::new(usize::MAX);
    let error: Mutex<Option<(usize, E)>> = Mutex::new(None);
    let mut jobs = jobs.into_iter();
    loop {
        let group: Vec<Job<'_, N>> = jobs.by_ref().take(GROUP).collect();
        if group.is_empty() {
            break;
        }
        group.into_par_iter().for_each_init(
            || template.clone(),
            |state, (start, mut block, ok)| {
                for (r, ok) in ok.iter_mut().enumerate() {
                    let i = start + r;
                    if on_error == OnError::Stop && i > first_bad.load(Ordering::Relaxed) {
                        return;
                    }
                    let mut f = 0;
                    let mut outs: [&mut [f64]; N] = block.each_mut().map(|b| {
                        let w = widths[f];
                        f += 1;
                        &mut b[r * w..(r + 1) * w]
                    });
                    match row(state, &qs[i * nq..(i + 1) * nq], &mut outs) {
                        Ok(()) => *ok = true,
                        Err(e) => {
                            for o in outs.iter_mut() {
                                o.fill(f64::NAN);
                            }
                            if on_error == OnError::Stop {
                                first_bad.fetch_min(i, Ordering::Relaxed);
                                // A poisoned lock only means another job panicked; its slot is still valid.
                                let mut slot = error.lock().unwrap_or_else(|p| p.into_inner());
                                if slot.as_ref().is_none_or(|(j, _)| i < *j) {
                                    *slot = Some((i, e));
                                }
                            }
                        }
                    }
                }
            },
        );
        if interrupt() {
            return Err(BatchError::Interrupted);
        }
    }
    match error.into_inner().unwrap_or_else(|p| p.into_inner()) {
        Some((index, error)) => Err(BatchError::Posture { index, error }),
        None => Ok(()),
    }
}

/// What [`CapabilityWorkspace::evaluate_batch_into`] does besides evaluating.
#[derive(Debug, Clone, Copy, Default)]
pub struct BatchOptions<'a> {
    /// Stop at the first failing posture, or mark it invalid and go on.
    pub on_error: OnError,
    /// Also record [`Ellipsoid::length_along`] this direction (M, non-zero) per posture.
    pub direction: Option<&'a DVector<f64>>,
}

/// Stacked results of [`CapabilityWorkspace::evaluate_batch_into`] for `k` postures, task
/// dimension `dim = M`, every field row-major with one row per posture. A posture that failed
/// (with [`OnError::Nan`]) has NaN in every number, `empty = false` and `valid = false`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EllipsoidBatch {
    /// The task dimension `M`.
    pub dim: usize,
    /// `(k, M)`: the centers [`Ellipsoid::center`].
    pub center: Vec<f64>,
    /// `(k, M)`: the semi-axes [`Ellipsoid::semi_axes`], descending per posture.
    pub semi_axes: Vec<f64>,
    /// `(k, M, M)`: the principal directions [`Ellipsoid::axes`], each posture's matrix
    /// row-major (entry `[i][r][c]` is component `r` of axis `c`).
    pub axes: Vec<f64>,
    /// `(k,)`: [`Ellipsoid::index`], NaN for a set without one.
    pub index: Vec<f64>,
    /// `(k,)`: [`Ellipsoid::residual_sq`].
    pub residual_sq: Vec<f64>,
    /// `(k,)`: [`Ellipsoid::is_empty`].
    pub empty: Vec<bool>,
    /// `(k,)`: [`Ellipsoid::length_along`] the options' direction, `None` without one.
    pub length: Option<Vec<f64>>,
    /// `(k,)`: whether the posture was computed.
    pub valid: Vec<bool>,
}

impl EllipsoidBatch {
    /// The number of postures `k`.
    pub fn postures(&self) -> usize {
        self.valid.len()
    }
}

/// Writes `e` into one posture's rows: center, semi-axes, axes, index, r², empty, length.
fn write_ellipsoid(e: &Ellipsoid, direction: Option<&DVector<f64>>, out: &mut [&mut [f64]; 7]) -> Result<()> {
    let [center, semi_axes, axes, index, residual, empty, length] = out;
    center.copy_from_slice(e.center().as_slice());
    semi_axes.copy_from_slice(e.semi_axes().as_slice());
    let a = e.axes();
    let m = a.ncols();
    for (r, row) in axes.chunks_exact_mut(m.max(1)).enumerate().take(m) {
        for (c, x) in row.iter_mut().enumerate() {
            *x = a[(r, c)];
        }
    }
    index[0] = e.index().unwrap_or(f64::NAN);
    residual[0] = e.residual_sq();
    empty[0] = if e.is_empty() { 1.0 } else { 0.0 };
    if let Some(d) = direction {
        length[0] = e.length_along(d)?;
    }
    Ok(())
}

impl CapabilityWorkspace {
    /// `k` postures from the row-major `qs` (`k × nq`), or the error naming `qs`.
    fn postures_of(model: &Model, qs: &[f64]) -> Result<usize> {
        let nq = model.nq();
        if nq == 0 || !qs.len().is_multiple_of(nq) {
            return Err(CapabilityError::Shape {
                argument: "qs",
                found: format!("of length {}", qs.len()),
                expected: format!("a multiple of nq = {nq} (k postures of nq joint positions, row-major; nq ≥ 1)"),
            });
        }
        Ok(qs.len() / nq)
    }

    /// [`CapabilityWorkspace::evaluate`] at every posture of the row-major `qs` (`k × nq`), in
    /// parallel, each job with its own clones of `data` and of this workspace: entry `i` is
    /// posture `i`'s result, bit for bit what a loop of single calls gives. Errors only for a
    /// `qs` that is not `k × nq`.
    pub fn evaluate_batch(&self, model: &Model, data: &Data, qs: &[f64]) -> Result<Vec<Result<Ellipsoid>>> {
        let nq = model.nq();
        Self::postures_of(model, qs)?;
        Ok(qs.par_chunks(nq).map_init(|| (data.clone(), self.clone()), |(data, ws), q| ws.evaluate(model, data, q).cloned()).collect())
    }

    /// [`CapabilityWorkspace::evaluate`] at every posture of the row-major `qs` (`k × nq`), in
    /// parallel as [`CapabilityWorkspace::evaluate_batch`], stacked into `out` (resized; its
    /// buffers are reused from call to call). `interrupt` is polled between groups of postures
    /// (`|| false` never interrupts).
    ///
    /// Errors: [`BatchError::Input`] for a `qs` that is not `k × nq` or a bad
    /// `options.direction` (length M, finite, non-zero); with [`OnError::Stop`],
    /// [`BatchError::Posture`] naming the first failing posture.
    pub fn evaluate_batch_into(
        &self,
        model: &Model,
        data: &Data,
        qs: &[f64],
        out: &mut EllipsoidBatch,
        options: BatchOptions<'_>,
        interrupt: impl FnMut() -> bool,
    ) -> Result<(), BatchError> {
        let k = Self::postures_of(model, qs).map_err(BatchError::Input)?;
        let m = self.dim();
        if let Some(d) = options.direction {
            check_direction(d, m).map_err(BatchError::Input)?;
        }
        let resize = |v: &mut Vec<f64>, len: usize| {
            v.clear();
            v.resize(len, 0.0);
        };
        out.dim = m;
        resize(&mut out.center, k * m);
        resize(&mut out.semi_axes, k * m);
        resize(&mut out.axes, k * m * m);
        resize(&mut out.index, k);
        resize(&mut out.residual_sq, k);
        out.valid.clear();
        out.valid.resize(k, false);
        let mut empty = vec![0.0; k];
        let mut length = match options.direction {
            Some(_) => {
                let mut l = out.length.take().unwrap_or_default();
                resize(&mut l, k);
                l
            }
            None => Vec::new(),
        };
        let with_length = usize::from(options.direction.is_some());
        let outputs = BatchOutputs {
            fields: [
                &mut out.center[..],
                &mut out.semi_axes[..],
                &mut out.axes[..],
                &mut out.index[..],
                &mut out.residual_sq[..],
                &mut empty[..],
                &mut length[..],
            ],
            widths: [m, m, m * m, 1, 1, 1, with_length],
            valid: &mut out.valid[..],
        };
        let template = (data.clone(), self.clone());
        let result = run(&template, qs, model.nq(), outputs, options.on_error, interrupt, |(data, ws), q, rows| {
            let e = ws.evaluate(model, data, q)?;
            write_ellipsoid(e, options.direction, rows)
        });
        out.empty.clear();
        out.empty.extend(empty.iter().map(|x| *x == 1.0));
        out.length = options.direction.map(|_| length);
        result
    }
}

/// A direction of `m` finite entries, not all zero.
fn check_direction(d: &DVector<f64>, m: usize) -> Result<()> {
    if d.len() != m {
        return Err(CapabilityError::Shape {
            argument: "direction",
            found: format!("of length {}", d.len()),
            expected: format!("of length {m} (one entry per task axis)"),
        });
    }
    if let Some(i) = d.iter().position(|x| !x.is_finite()) {
        return Err(CapabilityError::NonFinite { argument: "direction", position: format!("index {i}"), value: d[i] });
    }
    if d.iter().all(|x| *x == 0.0) {
        return Err(CapabilityError::ZeroDirection { argument: "direction" });
    }
    Ok(())
}
