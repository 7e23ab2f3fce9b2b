//! Allocations sized by the caller's input (a batch of k postures, an array to copy), made
//! fallibly: a size that cannot be allocated is a `MemoryError` naming the argument and the
//! bytes, never an abort of the interpreter (docs/python.md, "Errors").

use pyo3::exceptions::PyMemoryError;
use pyo3::prelude::*;

/// `MemoryError("{arg}: {what} needs {bytes} bytes, more than can be allocated")`.
pub(crate) fn out_of_memory(arg: &str, what: &str, bytes: u128) -> PyErr {
    PyMemoryError::new_err(format!("{arg}: {what} needs {bytes} bytes, more than can be allocated"))
}

/// `count · size_of::<T>()` in bytes, exact (for the message).
fn bytes_of<T>(count: u128) -> u128 {
    count.saturating_mul(std::mem::size_of::<T>() as u128)
}

/// `rows · width` entries, or a `MemoryError` when the product overflows.
pub(crate) fn entries<T>(rows: usize, width: usize, arg: &str, what: &str) -> PyResult<usize> {
    rows.checked_mul(width).ok_or_else(|| out_of_memory(arg, what, bytes_of::<T>(rows as u128 * width as u128)))
}

/// Reserves room for `n` more entries of `v` (exactly), or a `MemoryError` naming `arg`.
pub(crate) fn reserve<T>(v: &mut Vec<T>, n: usize, arg: &str, what: &str) -> PyResult<()> {
    v.try_reserve_exact(n).map_err(|_| out_of_memory(arg, what, bytes_of::<T>(n as u128)))
}

/// `vec![value; n]`, fallibly.
pub(crate) fn filled<T: Clone>(n: usize, value: T, arg: &str, what: &str) -> PyResult<Vec<T>> {
    let mut v = Vec::new();
    reserve(&mut v, n, arg, what)?;
    v.resize(n, value);
    Ok(v)
}

/// A copy of `s`, fallibly.
pub(crate) fn copied<T: Copy>(s: &[T], arg: &str, what: &str) -> PyResult<Vec<T>> {
    let mut v = Vec::new();
    reserve(&mut v, s.len(), arg, what)?;
    v.extend_from_slice(s);
    Ok(v)
}

/// Errors unless `bytes` could be allocated now: a probe (allocated and freed at once, never
/// touched) for memory a callee takes piecewise after a bound computed here.
pub(crate) fn probe(bytes: u128, arg: &str, what: &str) -> PyResult<()> {
    let n = usize::try_from(bytes).map_err(|_| out_of_memory(arg, what, bytes))?;
    let mut v: Vec<u8> = Vec::new();
    v.try_reserve_exact(n).map_err(|_| out_of_memory(arg, what, bytes))
}
