//! Batch calls: one computation over a `(k, nq)` stack of postures on every core (rayon), with
//! the GIL released. Each worker job clones the robot's `Data` (and the capability workspace, if
//! any) once (`for_each_init`) and runs the very function a single call runs, so a batch equals a
//! loop of single calls bit for bit.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use numpy::{PyArray1, PyArrayDyn};
use pyo3::prelude::*;
use rayon::prelude::*;

use crate::convert::owned_out;
use crate::errors::{Error, value_error};

/// What a batch does with a posture where the computation fails (e.g. a singular Jacobian).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum OnError {
    /// Raise the error of the first failing posture (by index), naming it.
    Raise,
    /// Fill that row with NaN and mark it invalid in `valid`.
    Nan,
}

pub(crate) fn on_error_arg(s: &str) -> PyResult<OnError> {
    match s {
        "raise" => Ok(OnError::Raise),
        "nan" => Ok(OnError::Nan),
        other => Err(value_error("on_error", format!("'{other}' is not one of 'raise', 'nan'"))),
    }
}

/// Postures per parallel job: large enough that a job's setup is noise, small enough to
/// balance two cores on a few thousand postures.
const BLOCK: usize = 256;

/// Blocks per group: between groups the batch looks for Ctrl-C.
const GROUP: usize = 256;

/// Why a batch stopped.
pub(crate) enum BatchError {
    /// The computation failed at this posture (the first such, by index).
    Row(usize, Error),
    /// A signal (Ctrl-C) arrived while the batch ran.
    Interrupted(PyErr),
}

/// One parallel job: the first posture's index, its rows of every output, its valid flags.
type Job<'a, const N: usize> = (usize, [&'a mut [f64]; N], &'a mut [bool]);

/// `N` stacked outputs, field `f` a row-major `(k, widths[f])` buffer, and whether each row was
/// computed.
pub(crate) struct Records<const N: usize> {
    pub k: usize,
    pub fields: [Vec<f64>; N],
    pub valid: Vec<bool>,
}

/// Runs `row(work, q_i, outs_i)` for every posture `q_i` (row `i` of `qs`, `nq` entries), where
/// `outs_i[f]` is row `i` of output field `f` (`widths[f]` numbers), in parallel over blocks of
/// postures, each worker with its own clone of `template` (a `Data`, or a `Data` with a
/// capability workspace). Call it inside `py.detach`.
pub(crate) fn run<const N: usize, S, F>(
    template: &S,
    qs: &[f64],
    nq: usize,
    k: usize,
    widths: [usize; N],
    on_error: OnError,
    row: F,
) -> Result<Records<N>, BatchError>
where
    S: Clone + Send + Sync,
    F: Fn(&mut S, &[f64], &mut [&mut [f64]; N]) -> Result<(), Error> + Sync,
{
    let mut fields: [Vec<f64>; N] = widths.map(|w| vec![0.0; k * w]);
    let mut valid = vec![false; k];
    // Split every output into blocks of BLOCK rows: jobs own disjoint slices.
    let nblocks = k.div_ceil(BLOCK);
    let mut jobs: Vec<Job<'_, N>> = Vec::with_capacity(nblocks);
    {
        let mut rest: [&mut [f64]; N] = fields.each_mut().map(|v| v.as_mut_slice());
        let mut valid_rest: &mut [bool] = &mut valid;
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
    let error: Mutex<Option<(usize, Error)>> = Mutex::new(None);
    let mut jobs = jobs.into_iter();
    loop {
        let group: Vec<Job<'_, N>> = jobs.by_ref().take(GROUP).collect();
        if group.is_empty() {
            break;
        }
        group.into_par_iter().for_each_init(
            || template.clone(),
            |data, (start, mut block, ok)| {
                for (r, ok) in ok.iter_mut().enumerate() {
                    let i = start + r;
                    if on_error == OnError::Raise && i > first_bad.load(Ordering::Relaxed) {
                        return;
                    }
                    let mut f = 0;
                    let mut outs: [&mut [f64]; N] = block.each_mut().map(|b| {
                        let w = widths[f];
                        f += 1;
                        &mut b[r * w..(r + 1) * w]
                    });
                    match row(data, &qs[i * nq..(i + 1) * nq], &mut outs) {
                        Ok(()) => *ok = true,
                        Err(e) => {
                            for o in outs.iter_mut() {
                                o.fill(f64::NAN);
                            }
                            if on_error == OnError::Raise {
                                first_bad.fetch_min(i, Ordering::Relaxed);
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
        // Ctrl-C between groups: the GIL is released, so attach just to look.
        Python::attach(|py| py.check_signals()).map_err(BatchError::Interrupted)?;
    }
    if let Some((i, e)) = error.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(BatchError::Row(i, e));
    }
    Ok(Records { k, fields, valid })
}

impl<const N: usize> Records<N> {
    /// Field `f` as a numpy array of shape `(k, *shape)`, without copying.
    pub(crate) fn take<'py>(&mut self, py: Python<'py>, f: usize, shape: &[usize]) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let mut full = vec![self.k];
        full.extend_from_slice(shape);
        owned_out(py, &full, std::mem::take(&mut self.fields[f]))
    }

    pub(crate) fn valid_array<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_slice(py, &self.valid)
    }
}

/// The `PyErr` of a failed batch: the posture's index and the error.
pub(crate) fn batch_error(py: Python<'_>, err: BatchError) -> PyErr {
    let (i, e) = match err {
        BatchError::Row(i, e) => (i, e),
        BatchError::Interrupted(e) => return e,
    };
    let py_err: PyErr = e.into();
    let msg = py_err.value(py).to_string();
    let ty = py_err.get_type(py);
    match ty.call1((format!("posture qs[{i}]: {msg} (pass on_error=\"nan\" to get NaN rows instead)"),)) {
        Ok(v) => PyErr::from_value(v),
        Err(_) => py_err,
    }
}
