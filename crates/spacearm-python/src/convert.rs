//! numpy in, numpy out. Inputs are float64 array-likes (numpy arrays, lists, tuples; integer
//! arrays are cast); anything else — strings, objects, complex or boolean arrays, ragged lists —
//! and wrong shapes or NaN/Inf are a `ValueError` that names the argument and the expected shape.
//! Outputs are fresh C-contiguous float64 arrays.

use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{PyArray1, PyArray2, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyFloat, PyList, PyTuple};

use crate::errors::value_error;

/// A float64 array copied out of Python: row-major `data` of `shape`.
pub(crate) struct FloatArray {
    pub shape: Vec<usize>,
    pub data: Vec<f64>,
}

fn shape_str(shape: &[usize]) -> String {
    match shape.len() {
        1 => format!("({},)", shape[0]),
        _ => format!("({})", shape.iter().map(|s| s.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

/// Copies `obj` into a row-major float64 buffer, without checking shape or finiteness.
pub(crate) fn float_array(obj: &Bound<'_, PyAny>, arg: &str) -> PyResult<FloatArray> {
    // Fast path: a contiguous float64 ndarray.
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>()
        && let Some(data) = copy_out(a, arg)?
    {
        return Ok(FloatArray { shape: a.shape().to_vec(), data });
    }
    let py = obj.py();
    static ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
    let asarray = ASARRAY.import(py, "numpy", "asarray")?;
    let arr = asarray.call1((obj,)).map_err(|e| not_memory(py, e, || value_error(arg, format!("expected a float array, got {}", type_name(obj)))))?;
    let untyped = arr.cast::<PyUntypedArray>().map_err(|_| value_error(arg, format!("expected a float array, got {}", type_name(obj))))?;
    let kind = untyped.dtype().kind();
    if !matches!(kind, b'f' | b'i' | b'u') {
        let dtype = untyped.dtype().str().map(|s| s.to_string()).unwrap_or_else(|_| "?".into());
        return Err(value_error(arg, format!("expected a float array, got an array of dtype {dtype} from {}", type_name(obj))));
    }
    // np.asarray(arr, float64, "C"); (np.ascontiguousarray would turn a scalar into shape (1,)).
    let f64_dtype = numpy::dtype::<f64>(py);
    let arr = asarray.call1((arr, f64_dtype, "C")).map_err(|e| not_memory(py, e, || value_error(arg, "cannot convert to float64")))?;
    let a = arr.cast::<PyArrayDyn<f64>>().map_err(|_| PyRuntimeError::new_err(format!("{arg}: numpy.asarray did not return float64")))?;
    let data = copy_out(a, arg)?.ok_or_else(|| PyRuntimeError::new_err(format!("{arg}: numpy.asarray did not return a contiguous array")))?;
    Ok(FloatArray { shape: a.shape().to_vec(), data })
}

/// numpy's own `MemoryError` (converting a huge list) as it is; any other error as
/// `other()` with numpy's message appended.
fn not_memory(py: Python<'_>, e: PyErr, other: impl FnOnce() -> PyErr) -> PyErr {
    if e.is_instance_of::<pyo3::exceptions::PyMemoryError>(py) {
        return e;
    }
    let other = other();
    let msg = format!("{} ({e})", other.value(py));
    PyErr::from_type(other.get_type(py), msg)
}

/// The entries of a C-contiguous float64 array, copied fallibly (a `MemoryError` naming `arg`);
/// `None` when the array is not contiguous.
fn copy_out(a: &Bound<'_, PyArrayDyn<f64>>, arg: &str) -> PyResult<Option<Vec<f64>>> {
    // SAFETY: as numpy's `to_vec`: the entries are read under the GIL, here, by nothing that
    // runs Python code, so nothing writes them meanwhile.
    let Ok(s) = (unsafe { a.as_slice() }) else { return Ok(None) };
    crate::alloc::copied(s, arg, "a copy of the array").map(Some)
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into())
}

/// Errors unless every entry is finite, naming the first offending index.
pub(crate) fn check_finite(arg: &str, a: &FloatArray) -> PyResult<()> {
    match a.data.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(flat) => {
            let mut idx = vec![0; a.shape.len()];
            let mut rest = flat;
            for d in (0..a.shape.len()).rev() {
                idx[d] = rest % a.shape[d];
                rest /= a.shape[d];
            }
            let at = idx.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(", ");
            Err(value_error(arg, format!("entry [{at}] is not finite ({})", a.data[flat])))
        }
    }
}

/// A finite vector of length `n`; `what` says what the entries are (for the message).
pub(crate) fn vector(obj: &Bound<'_, PyAny>, arg: &str, n: usize, what: &str) -> PyResult<Vec<f64>> {
    let a = float_array(obj, arg)?;
    if a.shape != [n] {
        return Err(value_error(arg, format!("expected shape ({n},) ({what}), got shape {}", shape_str(&a.shape))));
    }
    check_finite(arg, &a)?;
    Ok(a.data)
}

/// [`vector`] with the message built only on error, and without numpy calls for the common
/// inputs: a 1-D float64 ndarray (contiguous) or a list/tuple of Python floats. Anything else, or
/// any problem (shape, non-finite entries), goes through [`vector`] for the same result and error.
pub(crate) fn vector_with(obj: &Bound<'_, PyAny>, arg: &str, n: usize, what: impl FnOnce() -> String) -> PyResult<Vec<f64>> {
    if let Some(v) = fast_vector(obj, n)
        && v.iter().all(|x| x.is_finite())
    {
        return Ok(v);
    }
    vector(obj, arg, n, &what())
}

/// The entries of a contiguous 1-D float64 ndarray, or of a list/tuple of `n` floats, when `obj`
/// is one of those with `n` entries.
fn fast_vector(obj: &Bound<'_, PyAny>, n: usize) -> Option<Vec<f64>> {
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        return if a.len() == n { a.to_vec().ok() } else { None };
    }
    let floats = |items: &mut dyn Iterator<Item = Bound<'_, PyAny>>| -> Option<Vec<f64>> {
        let mut v = Vec::with_capacity(n);
        for item in items {
            v.push(item.cast::<PyFloat>().ok()?.value());
        }
        Some(v)
    };
    if let Ok(l) = obj.cast_exact::<PyList>() {
        return if l.len() == n { floats(&mut l.iter()) } else { None };
    }
    if let Ok(t) = obj.cast_exact::<PyTuple>() {
        return if t.len() == n { floats(&mut t.iter()) } else { None };
    }
    None
}

/// A finite fixed-size vector.
pub(crate) fn array<const N: usize>(obj: &Bound<'_, PyAny>, arg: &str, what: &str) -> PyResult<[f64; N]> {
    let v = vector(obj, arg, N, what)?;
    let mut out = [0.0; N];
    out.copy_from_slice(&v);
    Ok(out)
}

/// A finite `rows × cols` matrix, row-major.
pub(crate) fn matrix(obj: &Bound<'_, PyAny>, arg: &str, rows: usize, cols: usize, what: &str) -> PyResult<Vec<f64>> {
    let a = float_array(obj, arg)?;
    if a.shape != [rows, cols] {
        return Err(value_error(arg, format!("expected shape ({rows}, {cols}) ({what}), got shape {}", shape_str(&a.shape))));
    }
    check_finite(arg, &a)?;
    Ok(a.data)
}

/// A finite stack of `k` row vectors of length `n`, shape `(k, n)`; returns `(k, data)`.
pub(crate) fn stack(obj: &Bound<'_, PyAny>, arg: &str, n: usize, what: &str) -> PyResult<(usize, Vec<f64>)> {
    let a = float_array(obj, arg)?;
    if a.shape.len() != 2 || a.shape[1] != n {
        return Err(value_error(arg, format!("expected shape (k, {n}) ({what}, one row per sample), got shape {}", shape_str(&a.shape))));
    }
    check_finite(arg, &a)?;
    Ok((a.shape[0], a.data))
}

/// A 1-D float64 array.
pub(crate) fn vec_out<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// A zero-filled C-ordered `rows × cols` float64 array. Made uninitialized and zeroed here:
/// `PyArray2::zeros` goes through numpy's calloc, which releases and retakes the GIL for every
/// buffer above 1 KiB (a 13 × 13 mass matrix).
pub(crate) fn zeros2(py: Python<'_>, rows: usize, cols: usize) -> Bound<'_, PyArray2<f64>> {
    // SAFETY: f64 is trivially copyable; the fresh C-contiguous array of rows·cols entries is
    // zeroed through its raw data pointer before anything reads it.
    unsafe {
        let a = PyArray2::<f64>::new(py, [rows, cols], false);
        std::ptr::write_bytes(a.data(), 0, rows * cols);
        a
    }
}

/// A `rows × cols` float64 array with entries `f(r, c)`.
pub(crate) fn mat_out<'py>(py: Python<'py>, rows: usize, cols: usize, f: impl Fn(usize, usize) -> f64) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let a = zeros2(py, rows, cols);
    {
        // SAFETY: the array was just created here; nothing else can read or write it.
        let s = unsafe { a.as_slice_mut() }.map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        for r in 0..rows {
            for c in 0..cols {
                s[r * cols + c] = f(r, c);
            }
        }
    }
    Ok(a)
}

/// A nalgebra matrix (any contiguous storage) as a C-ordered 2-D array.
pub(crate) fn na_out<'py, R, C, S>(py: Python<'py>, m: &nalgebra::Matrix<f64, R, C, S>) -> PyResult<Bound<'py, PyArray2<f64>>>
where
    R: nalgebra::Dim,
    C: nalgebra::Dim,
    S: nalgebra::RawStorage<f64, R, C> + nalgebra::IsContiguous,
{
    let a = zeros2(py, m.nrows(), m.ncols());
    fill_out(&a, |s| write_row_major(m, s))?;
    Ok(a)
}

/// Runs `f` on the entries of `a`, a C-contiguous array the caller just made and has not handed
/// to Python yet (no Python code runs in `f`).
pub(crate) fn fill_out<D: numpy::ndarray::Dimension, R>(a: &Bound<'_, numpy::PyArray<f64, D>>, f: impl FnOnce(&mut [f64]) -> R) -> PyResult<R> {
    // SAFETY: the array was just created by the caller; nothing else can read or write it.
    let s = unsafe { a.as_slice_mut() }.map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(f(s))
}

/// `m` (column-major, contiguous) into the row-major buffer `out` of `m.nrows() * m.ncols()`
/// entries.
pub(crate) fn write_row_major<R, C, S>(m: &nalgebra::Matrix<f64, R, C, S>, out: &mut [f64])
where
    R: nalgebra::Dim,
    C: nalgebra::Dim,
    S: nalgebra::RawStorage<f64, R, C> + nalgebra::IsContiguous,
{
    let (rows, cols) = m.shape();
    if rows == 0 {
        return;
    }
    for (c, col) in m.as_slice().chunks_exact(rows).enumerate() {
        for (r, x) in col.iter().enumerate() {
            if let Some(o) = out.get_mut(r * cols + c) {
                *o = *x;
            }
        }
    }
}

/// A row-major buffer as an array of `shape`, without copying.
pub(crate) fn owned_out<'py>(py: Python<'py>, shape: &[usize], data: Vec<f64>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let a = ArrayD::from_shape_vec(IxDyn(shape), data).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(PyArrayDyn::from_owned_array(py, a))
}

/// A finite float (Python float, int or numpy scalar).
pub(crate) fn scalar(obj: &Bound<'_, PyAny>, arg: &str, what: &str) -> PyResult<f64> {
    let x = obj.extract::<f64>().map_err(|_| value_error(arg, format!("expected a float ({what}), got {}", type_name(obj))))?;
    if !x.is_finite() {
        return Err(value_error(arg, format!("{x} is not finite ({what})")));
    }
    Ok(x)
}
