//! # spacearm-c
//!
//! The C ABI of spacearm (`include/spacearm.h`, generated from this crate's sources by cbindgen;
//! the test `tests/header.rs` fails when the two differ): opaque [`sa_model`] / [`sa_data`]
//! handles, caller-owned column-major output buffers, `int` status codes (`SA_OK` or a negative
//! `SA_ERR_*`) and a thread-local [`sa_last_error_message`]. Every entry point checks its
//! pointers and lengths and runs inside `catch_unwind`, so no Rust panic crosses the boundary.
//!
//! Capability sets: [`sa_capability`] evaluates an [`sa_request`] (the IME, DME or MFE on an
//! `SA_AXIS_*` mask of task axes, fixed or floating base) at one posture into an
//! [`sa_ellipsoid_out`]; [`sa_capability_batch`] evaluates it at `k` postures in parallel into
//! an [`sa_batch_out`]. Both are thin adapters over the Rust front door
//! (`spacearm_capability::CapabilityWorkspace`, its `set_request` and `evaluate_batch_into`):
//! the C layer checks pointers, lengths, flags and finiteness and copies results; every rule of
//! the request (payload only for the IME, `qd` only where it applies, torque limits) is Rust's.
//! [`sa_free_flying_ime`] is the six-axis free-flying IME request on the same path.
//!
//! Allocation: [`sa_model_from_urdf_file`], [`sa_model_from_urdf_string`] and [`sa_data_new`]
//! allocate; the dynamics calls do not on success (`tests/no_alloc.rs` checks it).
//! [`sa_capability`] and [`sa_free_flying_ime`] keep one workspace in the data, made on the first
//! call for a request: on either base later calls with the same request, or with only the set,
//! payload or variant changed and the model's torque limits (given limits and a fixed base's q̇
//! are copied into the new request: small allocations), allocate nothing (one kernel for both). [`sa_capability_batch`] allocates on every call. A
//! failure may allocate its message.
//!
//! Payloads: an [`sa_payload`] is described in the hand frame, the frame that holds it
//! (docs/theory.md §4.3); [`sa_q_star`], [`sa_capability`], [`sa_capability_batch`] and
//! [`sa_free_flying_ime`] turn it into world axes at their posture themselves, so a C caller
//! never rotates a payload.
//!
//! ## Status codes
//!
//! Every Rust error maps to one status by its kind alone (`status_of(e.kind())` in `status.rs`;
//! each crate classifies its variants in an exhaustive `kind()` the compiler checks; the message
//! only describes the failure and is not part of the contract): compare codes, never messages.
//!
//! | status | C-layer checks | Rust `ErrorKind` |
//! | --- | --- | --- |
//! | `SA_ERR_NULL` | a required pointer is NULL | — |
//! | `SA_ERR_ARGUMENT` | array length, frame id, data of another model, flag value, axis mask, a payload where none is taken, `out.dim`, zero direction, UTF-8 | `InvalidInput` |
//! | `SA_ERR_NON_FINITE` | NaN or infinity in an input array or payload | `NonFinite` |
//! | `SA_ERR_MODEL` | — | `Model` |
//! | `SA_ERR_SINGULAR` | — | `Singular` |
//! | `SA_ERR_SOLVER` | — | `Solver` |
//! | `SA_ERR_OUT_OF_MEMORY` | — | `OutOfMemory` |
//! | `SA_ERR_PANIC` | a caught panic (a bug) | — |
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
//! - `derivatives`: ∂J*/∂q, ∂H*/∂q, ∂K/∂q and ∂(W·S)/∂q of a floating-base model;
//! - `request`: [`sa_request`] and its flags (`SA_SET_*`, `SA_AXIS_*`, `SA_IME_*`), checked and
//!   compared with the data's workspace request without allocating;
//! - `capability`: [`sa_ellipsoid_out`], [`sa_capability`] and [`sa_free_flying_ime`];
//! - `batch`: `SA_ON_ERROR_*`, [`sa_batch_out`] and [`sa_capability_batch`];
//! - `polytope`: [`sa_polytope_out`] and [`sa_capability_polytope`], the exact set over the
//!   torque box (docs/theory.md §7).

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

mod derivatives; // sa_free_flying_derivatives

mod request; // SA_SET_*, SA_AXIS_*, SA_IME_*, sa_request

mod capability; // sa_ellipsoid_out, sa_capability, sa_free_flying_ime

mod batch; // SA_ON_ERROR_*, sa_batch_out, sa_capability_batch

mod polytope; // sa_polytope_out, sa_capability_polytope

pub use batch::*;
pub use capability::*;
pub use derivatives::*;
pub use dynamics::*;
pub use free_flying::*;
pub use handles::*;
pub use payload::*;
pub use polytope::*;
pub use request::*;
pub use status::*;
