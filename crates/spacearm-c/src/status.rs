//! Status codes, the refused-call type [`Failure`], the panic [`guard`] around every entry point
//! and the thread-local last-error message ([`sa_last_error_message`]).

use std::cell::RefCell;
use std::ffi::{c_char, c_int};
use std::fmt::Display;
use std::panic::{AssertUnwindSafe, catch_unwind};

use spacearm_capability::CapabilityError;
use spacearm_dynamics::DynamicsError;
use spacearm_model::{ErrorKind, ModelError};

/// Success.
pub const SA_OK: c_int = 0;
/// A required pointer argument is NULL (checked by the C layer before any Rust call).
pub const SA_ERR_NULL: c_int = -1;
/// A bad argument: wrong array length, frame id out of range, a data made for another model,
/// a fixed-base model given to a free-flying function, an invalid payload or base pose, a
/// string that is not UTF-8, an unknown flag value, a zero direction, a torque limit <= 0 or
/// below 1e-6 times the largest given (TORQUE_LIMIT_RTOL).
/// Rust: ErrorKind::InvalidInput.
pub const SA_ERR_ARGUMENT: c_int = -2;
/// An input array holds NaN or +-infinity (the C layer checks every input array first).
/// Rust: ErrorKind::NonFinite.
pub const SA_ERR_NON_FINITE: c_int = -3;
/// The model could not be loaded or built (file, URDF, validation), an unknown frame or joint
/// name, or a joint without an effort limit (or with one below 1e-6 times the largest) when the
/// model's limits were asked for.
/// Rust: ErrorKind::Model.
pub const SA_ERR_MODEL: c_int = -4;
/// A singular posture, a matrix that is not positive definite (H_b, H*, J* H*^-1 J*^T, K + W,
/// W*S on the task axes: e.g. a point-mass payload on six task axes), or a numerical failure
/// (a finite input whose result overflows). Rust: ErrorKind::Singular.
pub const SA_ERR_SINGULAR: c_int = -5;
/// An internal panic was caught (a bug in spacearm: please report the message).
pub const SA_ERR_PANIC: c_int = -6;
/// A numerical solver failed to run (ErrorKind::Solver; the posture optimizer's conic solver).
/// No entry point of this version runs a solver, so none returns it yet.
pub const SA_ERR_SOLVER: c_int = -7;
/// An allocation whose size comes from the arguments is larger than the memory available
/// (refused before anything is computed). Rust: ErrorKind::OutOfMemory.
pub const SA_ERR_OUT_OF_MEMORY: c_int = -8;

/// A refused call: status code and message (allocated only on failure).
pub(crate) struct Failure {
    /// One of the `SA_ERR_*` codes.
    pub(crate) code: c_int,
    /// What [`sa_last_error_message`] will say.
    pub(crate) message: String,
}

/// A failure with status `code` and `message`.
pub(crate) fn fail(code: c_int, message: impl Display) -> Failure {
    Failure { code, message: message.to_string() }
}

/// `SA_ERR_NULL` for the pointer argument `name`.
pub(crate) fn null(name: &str) -> Failure {
    fail(SA_ERR_NULL, format!("{name} is NULL"))
}

/// The status of an [`ErrorKind`], one to one. Each crate classifies every one of its error
/// variants into a kind (`ModelError::kind`, `DynamicsError::kind`, `CapabilityError::kind`,
/// an exhaustive match there, checked by the compiler), so a variant is never classified by
/// what its text says, and a new variant cannot be left out.
pub(crate) fn status_of(kind: ErrorKind) -> c_int {
    match kind {
        ErrorKind::InvalidInput => SA_ERR_ARGUMENT,
        ErrorKind::NonFinite => SA_ERR_NON_FINITE,
        ErrorKind::Model => SA_ERR_MODEL,
        ErrorKind::Singular => SA_ERR_SINGULAR,
        ErrorKind::Solver => SA_ERR_SOLVER,
        ErrorKind::OutOfMemory => SA_ERR_OUT_OF_MEMORY,
    }
}

impl From<ModelError> for Failure {
    fn from(e: ModelError) -> Self {
        fail(status_of(e.kind()), e)
    }
}

impl From<DynamicsError> for Failure {
    fn from(e: DynamicsError) -> Self {
        fail(status_of(e.kind()), e)
    }
}

impl From<CapabilityError> for Failure {
    fn from(e: CapabilityError) -> Self {
        fail(status_of(e.kind()), e)
    }
}

thread_local! {
    /// The message of the last failed call on this thread, NUL-terminated.
    static LAST_ERROR: RefCell<Vec<u8>> = RefCell::new(vec![0]);
}

/// Replaces this thread's last-error message (NUL bytes become `?`).
fn set_last_error(message: &str) {
    let _ = LAST_ERROR.try_with(|cell| {
        if let Ok(mut buf) = cell.try_borrow_mut() {
            buf.clear();
            buf.extend(message.bytes().map(|b| if b == 0 { b'?' } else { b }));
            buf.push(0);
        }
    });
}

/// Runs `f`, turning its failure or panic into a status code and the last-error message.
pub(crate) fn guard(f: impl FnOnce() -> Result<(), Failure>) -> c_int {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => SA_OK,
        Ok(Err(e)) => {
            set_last_error(&e.message);
            e.code
        }
        Err(payload) => {
            let what = payload.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| payload.downcast_ref::<String>().cloned()).unwrap_or_default();
            set_last_error(&format!("internal panic caught (a bug in spacearm, please report): {what}"));
            SA_ERR_PANIC
        }
    }
}

/// The message of the last failed call on this thread (UTF-8, NUL-terminated; empty if no call
/// failed yet). Never NULL. Successful calls leave it unchanged. Valid until the next failing
/// call on the same thread; copy it to keep it.
#[unsafe(no_mangle)]
pub extern "C" fn sa_last_error_message() -> *const c_char {
    static EMPTY: &[u8; 1] = b"\0";
    // SAFETY: the buffer is never empty (it ends with NUL) and lives as long as the thread; only
    // a failing call replaces its contents, which the contract allows to invalidate the pointer.
    LAST_ERROR.try_with(|cell| unsafe { (*cell.as_ptr()).as_ptr().cast::<c_char>() }).unwrap_or(EMPTY.as_ptr().cast())
}

#[cfg(test)]
mod tests {
    use std::ffi::CStr;

    use super::*;

    #[test]
    fn guard_turns_a_panic_into_a_status() {
        let prev = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let code = guard(|| panic!("boom"));
        std::panic::set_hook(prev);
        assert_eq!(code, SA_ERR_PANIC);
        // SAFETY: never NULL, NUL-terminated.
        let msg = unsafe { CStr::from_ptr(sa_last_error_message()) }.to_str().unwrap();
        assert!(msg.contains("internal panic") && msg.contains("boom"), "{msg}");
    }

    #[test]
    fn every_kind_has_its_own_status() {
        let kinds = [ErrorKind::InvalidInput, ErrorKind::NonFinite, ErrorKind::Model, ErrorKind::Singular, ErrorKind::Solver, ErrorKind::OutOfMemory];
        let mut codes: Vec<c_int> = kinds.iter().map(|&k| status_of(k)).collect();
        assert!(codes.iter().all(|&c| c < 0 && c != SA_ERR_NULL && c != SA_ERR_PANIC));
        codes.sort_unstable();
        codes.dedup();
        assert_eq!(codes.len(), kinds.len(), "one status per kind");
    }

    #[test]
    fn statuses_follow_the_variant() {
        let nonfinite = DynamicsError::NonFinite { arg: "q", index: 0, value: f64::NAN };
        let unknown_frame = ModelError::UnknownFrame { name: "x".into(), known: String::new() };
        let cases: [(Failure, c_int); 13] = [
            (ModelError::UrdfParse("x".into()).into(), SA_ERR_MODEL),
            (DynamicsError::Model(unknown_frame.clone()).into(), SA_ERR_MODEL),
            (CapabilityError::Model(unknown_frame).into(), SA_ERR_MODEL),
            (CapabilityError::MissingEffortLimit { joint: "j".into(), value: 0.0 }.into(), SA_ERR_MODEL),
            (nonfinite.clone().into(), SA_ERR_NON_FINITE),
            (CapabilityError::Dynamics(nonfinite).into(), SA_ERR_NON_FINITE),
            (DynamicsError::NonFiniteResult { what: "tau", index: 0, value: f64::INFINITY }.into(), SA_ERR_SINGULAR),
            (DynamicsError::NotPositiveDefinite { what: "H_b", pivot: 0, value: 0.0, hint: "" }.into(), SA_ERR_SINGULAR),
            (CapabilityError::PayloadNotInvertibleOnAxes { axes: None }.into(), SA_ERR_SINGULAR),
            (CapabilityError::Numerical { what: "svd" }.into(), SA_ERR_SINGULAR),
            (DynamicsError::DataMismatch { data_model: "a".into(), model: "b".into() }.into(), SA_ERR_ARGUMENT),
            (CapabilityError::TorqueLimit { joint: 2, value: 0.0 }.into(), SA_ERR_ARGUMENT),
            (DynamicsError::OutOfDomain { argument: "dt", value: 0.0, expected: "> 0" }.into(), SA_ERR_ARGUMENT),
        ];
        for (failure, code) in cases {
            assert_eq!(failure.code, code, "{}", failure.message);
        }
    }

    #[test]
    fn message_is_empty_before_any_failure_and_never_null() {
        let p = std::thread::spawn(|| {
            // SAFETY: never NULL, NUL-terminated.
            unsafe { CStr::from_ptr(sa_last_error_message()) }.to_bytes().len()
        });
        assert_eq!(p.join().unwrap(), 0);
    }
}
