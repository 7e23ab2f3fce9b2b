//! Status codes, the refused-call type [`Failure`], the panic [`guard`] around every entry point
//! and the thread-local last-error message ([`sa_last_error_message`]).

use std::cell::RefCell;
use std::ffi::{c_char, c_int};
use std::fmt::Display;
use std::panic::{AssertUnwindSafe, catch_unwind};

use spacearm_capability::CapabilityError;
use spacearm_dynamics::DynamicsError;
use spacearm_model::ModelError;

/// Success.
pub const SA_OK: c_int = 0;
/// A required pointer argument is NULL (checked by the C layer before any Rust call).
pub const SA_ERR_NULL: c_int = -1;
/// A bad argument: wrong array length, frame id out of range, a data made for another model,
/// a fixed-base model given to a free-flying function, an invalid payload or base pose, a
/// string that is not UTF-8, an unknown flag value, a zero direction, a torque limit <= 0.
/// Rust: DynamicsError::{WrongLength, BadFrameId, DataMismatch, BadTaskRow, BadBasePose,
/// FixedBase, BadPayload}; CapabilityError::{UnknownTaskAxis, DuplicateTaskAxis, EmptyTask,
/// Shape, TorqueLimit, PayloadMass, NotSymmetric, ZeroDirection, FloatingBase}.
pub const SA_ERR_ARGUMENT: c_int = -2;
/// An input array holds NaN or +-infinity. Rust: DynamicsError::NonFinite,
/// CapabilityError::NonFinite (the C layer checks every input array first).
pub const SA_ERR_NON_FINITE: c_int = -3;
/// The model could not be loaded or built (file, URDF, validation), an unknown frame or joint
/// name, or a joint without an effort limit when the model's limits were asked for.
/// Rust: every ModelError variant (also inside DynamicsError::Model and
/// CapabilityError::Model); CapabilityError::MissingEffortLimit.
pub const SA_ERR_MODEL: c_int = -4;
/// A singular posture, a matrix that is not positive definite (H_b, H*, J* H*^-1 J*^T, K + W,
/// W*S on the task axes: e.g. a point-mass payload on six task axes), or a numerical failure
/// (a finite input whose result overflows). Rust: DynamicsError::{NotPositiveDefinite,
/// NonFiniteResult}; CapabilityError::{NotPositiveDefinite, SingularJacobian, Numerical}.
pub const SA_ERR_SINGULAR: c_int = -5;
/// An internal panic was caught (a bug in spacearm: please report the message).
pub const SA_ERR_PANIC: c_int = -6;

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

// The status of each Rust error, chosen by its variant alone (the message only describes it):
// one arm per variant, so that a variant is never classified by what its text says. The
// variants are listed one by one; the `_` arm is required because the enums are
// `#[non_exhaustive]`, and the test `every_rust_error_variant_has_its_own_arm` fails when a
// variant is added in Rust and not here.

/// The status of a [`ModelError`]: the model could not be built, or a name is unknown.
pub(crate) fn model_status(e: &ModelError) -> c_int {
    use ModelError as E;
    match e {
        E::UrdfParse(_)
        | E::Io { .. }
        | E::Json(_)
        | E::Empty
        | E::EmptyName { .. }
        | E::DuplicateLink(_)
        | E::DuplicateJoint(_)
        | E::MissingLink { .. }
        | E::MultipleParents { .. }
        | E::MultipleRoots(_)
        | E::Cycle(_)
        | E::NonFinite { .. }
        | E::NegativeMass { .. }
        | E::InertiaWithoutMass { .. }
        | E::InertiaNotPositive { .. }
        | E::InertiaTriangle { .. }
        | E::ZeroAxis { .. }
        | E::NonUnitAxis { .. }
        | E::UnsupportedJoint { .. }
        | E::LimitOrder { .. }
        | E::NegativeLimit { .. }
        | E::UnknownFrame { .. }
        | E::UnknownJoint { .. }
        | E::BadGravity(_) => SA_ERR_MODEL,
        _ => SA_ERR_MODEL,
    }
}

/// The status of a [`DynamicsError`].
pub(crate) fn dynamics_status(e: &DynamicsError) -> c_int {
    use DynamicsError as E;
    match e {
        E::WrongLength { .. }
        | E::BadFrameId(_)
        | E::DataMismatch { .. }
        | E::BadTaskRow(_)
        | E::BadBasePose(_)
        | E::FixedBase { .. }
        | E::BadPayload { .. } => SA_ERR_ARGUMENT,
        E::NonFinite { .. } => SA_ERR_NON_FINITE,
        E::NotPositiveDefinite { .. } | E::NonFiniteResult { .. } => SA_ERR_SINGULAR,
        E::Model(m) => model_status(m),
        _ => SA_ERR_ARGUMENT,
    }
}

/// The status of a [`CapabilityError`].
pub(crate) fn capability_status(e: &CapabilityError) -> c_int {
    use CapabilityError as E;
    match e {
        E::UnknownTaskAxis { .. }
        | E::DuplicateTaskAxis { .. }
        | E::EmptyTask
        | E::Shape { .. }
        | E::TorqueLimit { .. }
        | E::PayloadMass { .. }
        | E::NotSymmetric { .. }
        | E::ZeroDirection { .. }
        | E::FloatingBase => SA_ERR_ARGUMENT,
        E::NonFinite { .. } => SA_ERR_NON_FINITE,
        E::NotPositiveDefinite { .. } | E::SingularJacobian { .. } | E::Numerical { .. } => SA_ERR_SINGULAR,
        E::MissingEffortLimit { .. } => SA_ERR_MODEL,
        E::Dynamics(d) => dynamics_status(d),
        E::Model(m) => model_status(m),
        _ => SA_ERR_ARGUMENT,
    }
}

impl From<ModelError> for Failure {
    fn from(e: ModelError) -> Self {
        fail(model_status(&e), e)
    }
}

impl From<DynamicsError> for Failure {
    fn from(e: DynamicsError) -> Self {
        fail(dynamics_status(&e), e)
    }
}

impl From<CapabilityError> for Failure {
    fn from(e: CapabilityError) -> Self {
        fail(capability_status(&e), e)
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

    /// The variant names of `pub enum NAME` in the Rust source `src`: the lines indented by four
    /// spaces that start with a capital letter, up to the enum's closing brace.
    fn variants<'a>(src: &'a str, name: &str) -> Vec<&'a str> {
        let start = src.find(&format!("pub enum {name} {{")).unwrap_or_else(|| panic!("no `pub enum {name}`"));
        let body = &src[start..];
        let body = &body[..body.find("\n}").expect("closing brace")];
        let variants: Vec<&str> = body
            .lines()
            .skip(1)
            .filter(|l| l.len() > 4 && l.starts_with("    ") && l.as_bytes()[4].is_ascii_uppercase())
            .map(|l| l[4..].split(|c: char| !c.is_ascii_alphanumeric()).next().unwrap_or(""))
            .collect();
        assert!(variants.len() >= 5, "{name}: found only {variants:?}");
        variants
    }

    #[test]
    fn every_rust_error_variant_has_its_own_arm() {
        let this = include_str!("status.rs");
        let mapping = &this[..this.find("impl From<ModelError> for Failure").expect("mapping")];
        let enums = [
            ("ModelError", include_str!("../../spacearm-model/src/error.rs")),
            ("DynamicsError", include_str!("../../spacearm-dynamics/src/error.rs")),
            ("CapabilityError", include_str!("../../spacearm-capability/src/error.rs")),
        ];
        for (name, src) in enums {
            for v in variants(src, name) {
                let arm = format!("E::{v}");
                let listed = mapping.match_indices(&arm).any(|(i, _)| !mapping[i + arm.len()..].starts_with(|c: char| c.is_ascii_alphanumeric()));
                assert!(listed, "{name}::{v} has no arm in the status mapping of spacearm-c (src/status.rs): choose its SA_ERR_* code");
            }
        }
    }

    #[test]
    fn statuses_follow_the_variant() {
        let nonfinite = DynamicsError::NonFinite { arg: "q", index: 0, value: f64::NAN };
        let unknown_frame = ModelError::UnknownFrame { name: "x".into(), known: String::new() };
        let cases: [(Failure, c_int); 12] = [
            (ModelError::UrdfParse("x".into()).into(), SA_ERR_MODEL),
            (DynamicsError::Model(unknown_frame.clone()).into(), SA_ERR_MODEL),
            (CapabilityError::Model(unknown_frame).into(), SA_ERR_MODEL),
            (CapabilityError::MissingEffortLimit { joint: "j".into(), value: 0.0 }.into(), SA_ERR_MODEL),
            (nonfinite.clone().into(), SA_ERR_NON_FINITE),
            (CapabilityError::Dynamics(nonfinite).into(), SA_ERR_NON_FINITE),
            (DynamicsError::NonFiniteResult { what: "tau", index: 0, value: f64::INFINITY }.into(), SA_ERR_SINGULAR),
            (DynamicsError::NotPositiveDefinite { what: "H_b", pivot: 0, value: 0.0, hint: "" }.into(), SA_ERR_SINGULAR),
            (CapabilityError::NotPositiveDefinite { argument: "payload" }.into(), SA_ERR_SINGULAR),
            (CapabilityError::Numerical { what: "svd" }.into(), SA_ERR_SINGULAR),
            (DynamicsError::DataMismatch { data_model: "a".into(), model: "b".into() }.into(), SA_ERR_ARGUMENT),
            (CapabilityError::TorqueLimit { joint: 2, value: 0.0 }.into(), SA_ERR_ARGUMENT),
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
