//! Batch calls: the Python side of `spacearm::capability::batch` — the `on_error` argument, the
//! output arrays, Ctrl-C between groups of postures, and the exception naming the posture. The
//! parallel loop itself (rayon, one `Data` and workspace clone per job, the first failing
//! posture by index) is Rust's `batch::run` / `CapabilityWorkspace::evaluate_batch_into`, run with
//! the GIL released, so a batch equals a loop of single calls bit for bit.

use numpy::{PyArray1, PyArrayDyn};
use pyo3::prelude::*;
use spacearm::capability::batch::{self as rust_batch, BatchError, BatchOutputs, OnError};

use crate::alloc;
use crate::convert::owned_out;
use crate::errors::{Error, value_error};

pub(crate) fn on_error_arg(s: &str) -> PyResult<OnError> {
    match s {
        "raise" => Ok(OnError::Stop),
        "nan" => Ok(OnError::Nan),
        other => Err(value_error("on_error", format!("'{other}' is not one of 'raise', 'nan'"))),
    }
}

/// Why a batch stopped, carried out of `py.detach`: the Rust batch error, and the `PyErr` of the
/// signal check when that interrupted it (or of an allocation refused before it ran).
pub(crate) struct Failure<E> {
    error: BatchError<E>,
    signal: Option<PyErr>,
}

impl<E> Failure<E> {
    /// An output that could not be allocated (`MemoryError`); nothing ran.
    fn memory(e: PyErr) -> Box<Self> {
        Box::new(Failure { error: BatchError::Interrupted, signal: Some(e) })
    }
}

/// The interrupt hook of a Rust batch: Ctrl-C between groups. The GIL is released, so attach
/// just to look; the `PyErr` is kept in `slot`.
pub(crate) fn signals(slot: &mut Option<PyErr>) -> impl FnMut() -> bool + '_ {
    move || match Python::attach(|py| py.check_signals()) {
        Ok(()) => false,
        Err(e) => {
            *slot = Some(e);
            true
        }
    }
}

/// `result` of a Rust batch run with [`signals`] filling `signal`.
pub(crate) fn failure<T, E>(result: Result<T, BatchError<E>>, signal: Option<PyErr>) -> Result<T, Box<Failure<E>>> {
    result.map_err(|error| Box::new(Failure { error, signal }))
}

/// `N` stacked outputs, field `f` a row-major `(k, widths[f])` buffer, and whether each row was
/// computed.
pub(crate) struct Records<const N: usize> {
    pub k: usize,
    pub fields: [Vec<f64>; N],
    pub valid: Vec<bool>,
}

/// Runs `row(work, q_i, outs_i)` for every posture `q_i` (row `i` of `qs`, `nq` entries) by
/// `spacearm::capability::batch::run`, into freshly allocated [`Records`]. Call it inside
/// `py.detach`.
pub(crate) fn run<const N: usize, S, F>(
    template: &S,
    qs: &[f64],
    nq: usize,
    k: usize,
    widths: [usize; N],
    on_error: OnError,
    row: F,
) -> Result<Records<N>, Box<Failure<Error>>>
where
    S: Clone + Send + Sync,
    F: Fn(&mut S, &[f64], &mut [&mut [f64]; N]) -> Result<(), Error> + Sync,
{
    let mut fields: [Vec<f64>; N] = std::array::from_fn(|_| Vec::new());
    for (field, &w) in fields.iter_mut().zip(&widths) {
        let what = format!("the output of {k} postures × {w} numbers");
        let n = alloc::entries::<f64>(k, w, "qs", &what).map_err(Failure::memory)?;
        *field = alloc::filled(n, 0.0, "qs", &what).map_err(Failure::memory)?;
    }
    let mut valid = alloc::filled(k, false, "qs", &format!("the valid flags of {k} postures")).map_err(Failure::memory)?;
    let mut signal = None;
    let out = BatchOutputs { fields: fields.each_mut().map(|v| v.as_mut_slice()), widths, valid: &mut valid };
    let result = rust_batch::run(template, qs, nq, out, on_error, signals(&mut signal), row);
    failure(result, signal)?;
    Ok(Records { k, fields, valid })
}

impl<const N: usize> Records<N> {
    /// Field `f` as a numpy array of shape `(k, *shape)`, without copying.
    pub(crate) fn take<'py>(&mut self, py: Python<'py>, f: usize, shape: &[usize]) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        take(py, self.k, shape, std::mem::take(&mut self.fields[f]))
    }

    /// The valid flags as a numpy array, without copying.
    pub(crate) fn valid_array<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_vec(py, std::mem::take(&mut self.valid))
    }
}

/// `data` as a numpy array of shape `(k, *shape)`, without copying.
pub(crate) fn take<'py>(py: Python<'py>, k: usize, shape: &[usize], data: Vec<f64>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let mut full = vec![k];
    full.extend_from_slice(shape);
    owned_out(py, &full, data)
}

/// The `PyErr` of a failed batch: the posture's index and the error.
pub(crate) fn batch_error<E: Into<Error>>(py: Python<'_>, failure: Failure<E>) -> PyErr {
    let Failure { error, signal } = failure;
    let (i, e) = match error {
        BatchError::Posture { index, error } => (index, error),
        BatchError::Input(e) => return Error::from(e).into(),
        BatchError::Interrupted => {
            return signal.unwrap_or_else(|| PyErr::from(Error::Internal("a batch stopped for a signal that was not kept")));
        }
    };
    let py_err: PyErr = e.into().into();
    let msg = py_err.value(py).to_string();
    let ty = py_err.get_type(py);
    match ty.call1((format!("posture qs[{i}]: {msg} (pass on_error=\"nan\" to get NaN rows instead)"),)) {
        Ok(v) => PyErr::from_value(v),
        Err(_) => py_err,
    }
}
