//! Checked views of the caller's pointers: input and output arrays of doubles (NULL, length and
//! finiteness checks) and NUL-terminated strings.

use std::ffi::{CStr, c_char};

use crate::status::{Failure, SA_ERR_ARGUMENT, SA_ERR_NON_FINITE, fail, null};

/// `len` doubles at `p`, which must be `expected` long and finite.
///
/// # Safety
/// `p` must be NULL or point to `len` readable doubles.
pub(crate) unsafe fn input<'a>(name: &str, p: *const f64, len: usize, expected: usize) -> Result<&'a [f64], Failure> {
    if len != expected {
        return Err(fail(SA_ERR_ARGUMENT, format!("{name} has length {len}, expected {expected}")));
    }
    if expected == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(null(name));
    }
    // SAFETY: the caller guarantees `len` readable doubles at `p`.
    let s = unsafe { std::slice::from_raw_parts(p, len) };
    check_finite(name, s)?;
    Ok(s)
}

/// `SA_ERR_NON_FINITE` naming the first NaN or infinity of `s` (`name[i]`).
pub(crate) fn check_finite(name: &str, s: &[f64]) -> Result<(), Failure> {
    match s.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(fail(SA_ERR_NON_FINITE, format!("{name}[{i}] is not finite ({})", s[i]))),
        None => Ok(()),
    }
}

/// `N` finite doubles at `p`, copied.
///
/// # Safety
/// `p` must be NULL or point to `N` readable doubles.
pub(crate) unsafe fn fixed_input<const N: usize>(name: &str, p: *const f64) -> Result<[f64; N], Failure> {
    // SAFETY: forwarded to the caller.
    let s = unsafe { input(name, p, N, N)? };
    let mut out = [0.0; N];
    out.copy_from_slice(s);
    Ok(out)
}

/// `len` writable doubles at `p`, which must be `expected` long.
///
/// # Safety
/// `p` must be NULL or point to `len` writable doubles that no input overlaps.
pub(crate) unsafe fn output<'a>(name: &str, p: *mut f64, len: usize, expected: usize) -> Result<&'a mut [f64], Failure> {
    if len != expected {
        return Err(fail(SA_ERR_ARGUMENT, format!("{name} has length {len}, expected {expected}")));
    }
    if expected == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(null(name));
    }
    // SAFETY: the caller guarantees `len` writable, unaliased doubles at `p`.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, len) })
}

/// `N` writable doubles at `p`.
///
/// # Safety
/// As [`output`] with `N` doubles.
pub(crate) unsafe fn fixed_output<'a, const N: usize>(name: &str, p: *mut f64) -> Result<&'a mut [f64], Failure> {
    // SAFETY: forwarded to the caller.
    unsafe { output(name, p, N, N) }
}

/// The UTF-8 string at `p`.
///
/// # Safety
/// `p` must be NULL or a NUL-terminated string.
pub(crate) unsafe fn c_str<'a>(name: &str, p: *const c_char) -> Result<&'a str, Failure> {
    if p.is_null() {
        return Err(null(name));
    }
    // SAFETY: non-null and NUL-terminated (caller's contract).
    unsafe { CStr::from_ptr(p) }.to_str().map_err(|e| fail(SA_ERR_ARGUMENT, format!("{name} is not UTF-8: {e}")))
}
