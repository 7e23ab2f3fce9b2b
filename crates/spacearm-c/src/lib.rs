//! # spacearm-c
//!
//! The C ABI of spacearm (`include/spacearm.h`, generated from this crate's sources by cbindgen;
//! the test `tests/header.rs` fails when the two differ): opaque [`sa_model`] / [`sa_data`]
//! handles, caller-owned column-major output buffers, `int` status codes (`SA_OK` or a negative
//! `SA_ERR_*`) and a thread-local [`sa_last_error_message`]. Every entry point checks its
//! pointers and lengths and runs inside `catch_unwind`, so no Rust panic crosses the boundary.
//!
//! Allocation: [`sa_model_from_urdf_file`], [`sa_model_from_urdf_string`] and [`sa_data_new`]
//! allocate; the dynamics calls do not on success (`tests/no_alloc.rs` checks it);
//! [`sa_free_flying_ime`] allocates its buffers on the first call for a task (frame, torque
//! limits) and nothing after that. A failure may allocate its message.
//!
//! Payloads: an [`sa_payload`] is described in the hand frame, the frame that holds it
//! (docs/theory.md §4.3); [`sa_q_star`] and [`sa_free_flying_ime`] turn it into world axes at
//! their posture themselves, so a C caller never rotates a payload.
//!
//! ## Status codes
//!
//! Every Rust error maps to one status by its variant alone (`status.rs`; the message only
//! describes the failure and is not part of the contract): compare codes, never messages.
//!
//! | status | C-layer checks | Rust error variants |
//! | --- | --- | --- |
//! | `SA_ERR_NULL` | a required pointer is NULL | — |
//! | `SA_ERR_ARGUMENT` | array length, frame id, data of another model, flag value, UTF-8 | `DynamicsError::{WrongLength, BadFrameId, DataMismatch, BadTaskRow, BadBasePose, FixedBase, BadPayload}`, `CapabilityError::{UnknownTaskAxis, DuplicateTaskAxis, EmptyTask, Shape, TorqueLimit, PayloadMass, NotSymmetric, ZeroDirection, FloatingBase}` |
//! | `SA_ERR_NON_FINITE` | NaN or infinity in an input array or payload | `DynamicsError::NonFinite`, `CapabilityError::NonFinite` |
//! | `SA_ERR_MODEL` | — | every `ModelError` (also inside `DynamicsError::Model`, `CapabilityError::Model`), `CapabilityError::MissingEffortLimit` |
//! | `SA_ERR_SINGULAR` | — | `DynamicsError::{NotPositiveDefinite, NonFiniteResult}`, `CapabilityError::{NotPositiveDefinite, SingularJacobian, Numerical}` |
//! | `SA_ERR_PANIC` | a caught panic (a bug) | — |
//!
//! `CapabilityError::{Dynamics, Model}` take the status of the error they wrap. A variant added
//! in Rust later fails the test `every_rust_error_variant_has_its_own_arm` until it is given a
//! status here.
//!
//! ## Layout
//!
//! One job per module, in the header's order:
//! - `status`: the status codes, the panic guard and the last-error message;
//! - `buffers`: checked views of the caller's pointers (arrays, strings);
//! - `handles`: [`sa_model`] and [`sa_data`], their constructors, queries and `free`;
//! - `dynamics`: CRBA, RNEA, ABA, frame Jacobian and placement, centre of mass;
//! - `free_flying`: J*, H*, K and Q* of a floating-base model;
//! - `payload`: [`sa_payload`] and its spatial inertia;
//! - `capability`: the free-flying IME.

#![allow(non_camel_case_types)]
#![warn(missing_docs)]

// cbindgen emits the items in the order it meets them, so these modules are declared in the
// header's order; the blank lines keep rustfmt from sorting them.
mod status; // SA_OK, SA_ERR_*, sa_last_error_message

mod buffers; // (no C items)

mod handles; // sa_model, sa_data and their functions

mod dynamics; // sa_crba .. sa_center_of_mass

mod free_flying; // sa_free_flying, sa_q_star

mod payload; // sa_payload, sa_payload_spatial_inertia

mod request; // SA_SET_*, SA_AXIS_*, SA_IME_*, sa_request

mod capability; // sa_ellipsoid_out, sa_capability, sa_free_flying_ime

mod batch; // SA_ON_ERROR_*, sa_batch_out, sa_capability_batch

pub use batch::*;
pub use capability::*;
pub use dynamics::*;
pub use free_flying::*;
pub use handles::*;
pub use payload::*;
pub use request::*;
pub use status::*;
