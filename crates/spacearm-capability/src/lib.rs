#![warn(missing_docs)]
//! Torque-limited capability sets of a manipulator carrying a payload: the Impedance Matching
//! Ellipsoid (IME) of Kurazume & Hasegawa, and its two limits, the Dynamic Manipulability
//! Ellipsoid (DME) and the Manipulating-Force Ellipsoid (MFE). Equation numbers (Eq. n) are the
//! paper's; section numbers (§n) are those of `docs/theory.md` in the repository.
//!
//! Its core is linear algebra on matrices (`nalgebra` `DMatrix`/`DVector`) already evaluated at
//! one state ([`ImeTerms`]); the model-level layers ([`fixed_base`], [`free_flying`] and the
//! front door [`CapabilityWorkspace`]) gather those from spacearm-dynamics at a posture.
//!
//! # The problem solved
//!
//! An arm with `N` joints, task dimension `M ≤ 6` (a subset of `[vx vy vz wx wy wz]`, chosen by
//! [`TaskAxes`]), torque limits `|τᵢ| ≤ τᵢ^lim`, `L = diag(τ^lim)`:
//!
//! ```text
//! τ  = M q̈ + C + G + Jᵀ F           arm            (Eq. 5)
//! F  = M_p (ẍ − a_grav)              payload        (Eq. 6)
//! ẍ  = J q̈ + J̇ q̇                     hand           (Eq. 7)
//! ```
//!
//! With `Λ = (J M⁻¹ Jᵀ)⁻¹` and the inverse `J† = M⁻¹ Jᵀ Λ` (Eq. 11), `τ = Q F + b` where
//!
//! ```text
//! Q = Jᵀ (I + Λ M_p⁻¹)                   (Eq. 10)
//! b = C + G − Jᵀ Λ (J̇q̇ − a_grav)
//! ```
//!
//! and every set below is an [`Ellipsoid`] `{x : ‖A x + c‖ ≤ 1}`:
//!
//! | set | `x` | `A` | `c` | function |
//! |-----|-----|-----|-----|----------|
//! | IME (Eq. 18, §2.1) | wrench `F` (N, N·m) | `L⁻¹Q` | `L⁻¹b` | [`ime()`] |
//! | DME (Eq. 20, §2.2) | acceleration `ẍ` (m/s², rad/s²) | `L⁻¹JᵀΛ` | `L⁻¹(C + G − JᵀΛ J̇q̇)` | [`dme()`] |
//! | MFE (Eq. 21, §2.2) | wrench `F` | `L⁻¹Jᵀ` | `L⁻¹ bias` | [`mfe()`] |
//!
//! [`ImeVariant::TorqueOptimal`] (§2.3) lets the null-space joint accelerations of a redundant
//! arm (`N > M`) minimize the torque, replacing `(A, c)` by `(P A, P c)` with `P` the projector
//! off `range(L⁻¹ M Z)`, `Z` a null-space basis of `J`. The impedance-matching index
//! `w = σ₁⋯σ_M(Q)` (Eq. 13) is [`impedance_index`].
//!
//! An ellipsoid has center `F₀ = −A⁺c`, residual `r² = ‖c + A F₀‖²` and is
//! `(F − F₀)ᵀAᵀA(F − F₀) ≤ 1 − r²`: empty when `r² ≥ 1` (the bias torques alone exceed the
//! limits), unbounded where `A` is rank-deficient ([`UNBOUNDED_RTOL`]). Query it with
//! [`Ellipsoid::length_along`] (from the center), [`Ellipsoid::reach_along`] (from zero),
//! [`Ellipsoid::contains`] and [`Ellipsoid::volume`].
//!
//! # The front door
//!
//! One request, one workspace, for fixed and floating bases alike: a [`CapabilityRequest`]
//! (which [`CapabilitySet`] — the IME with its hand-frame payload, the DME or the MFE — the
//! [`Task`], the [`ImeVariant`] and, for a fixed base, `q̇`) evaluated by a
//! [`CapabilityWorkspace`] at any posture, or at a whole stack of them on every core
//! ([`CapabilityWorkspace::evaluate_batch`], [`CapabilityWorkspace::evaluate_batch_into`]).
//! A floating base runs the allocation-free [`ImeWorkspace`]; a fixed base the generic path
//! ([`fixed_base::ime_terms`], [`fixed_base::payload_inertia`], then [`ime()`], [`dme()`],
//! [`mfe()`]). See [`mod@capability`] and docs/theory.md §2, §4.5.
//!
//! # Modules
//!
//! - [`request`] — [`CapabilityRequest`], [`CapabilitySet`].
//! - [`mod@capability`] — [`CapabilityWorkspace`], the front door.
//! - [`batch`] — parallel batches over postures: [`EllipsoidBatch`], [`OnError`], [`BatchError`],
//!   and the row runner [`batch::run`].
//! - [`task`] — [`TaskAxes`], selecting task rows from 6-D quantities.
//! - [`ellipsoid`] — [`Ellipsoid`] from `(A, c)`, and its queries.
//! - [`mod@polytope_sets`] — the exact sets over the torque box ([`ime_polytope`], [`dme_polytope`],
//!   [`mfe_polytope`], [`CapabilityWorkspace::evaluate_polytope`]; docs/theory.md §7).
//! - [`polytope`] — [`Polytope`]: the exact sets over the torque box, the zonotope and the box
//!   section (docs/theory.md §7), with vertices, facets, volume and directional queries;
//!   [`PolytopeWorkspace`] builds them on reused buffers.
//! - [`terms`] — the inputs [`ImeTerms`] and [`PayloadInertia`].
//! - [`mod@ime`] — [`q_matrix`], [`ime()`], [`impedance_index`].
//! - [`mod@dme`], [`mod@mfe`] — the two limits.
//! - [`variant`] — [`ImeVariant`].
//! - [`model_task`] — [`Task`] (frame, axes, [`TorqueLimits`]) for the model-level functions of
//!   [`fixed_base`] (`J`, `M`, docs/theory.md §2) and [`free_flying`] (`J*`, `H*`, `W·S`, docs/theory.md §4.5).
//! - [`workspace`] — [`ImeWorkspace`]: the free-flying IME, DME and MFE on buffers allocated once
//!   (nothing allocated per call; what [`free_flying::ime_at`] and friends run).
//! - [`error`] — [`CapabilityError`]. Every public function validates its input and returns
//!   `Result`; none panics on bad input or returns NaN as a success.
//!
//! # Example
//!
//! ```
//! use nalgebra::{DMatrix, DVector};
//! use spacearm_capability::{ime, ImeTerms, ImeVariant, PayloadInertia};
//!
//! // A planar 2R arm at one posture, task [vx, vz], 1 kg payload, 10 N·m limits.
//! let jacobian = DMatrix::from_row_slice(2, 2, &[-1.41, -0.71, 0.0, -0.71]);
//! let mass_matrix = DMatrix::from_row_slice(2, 2, &[2.33, 0.58, 0.58, 0.33]);
//! let terms = ImeTerms::at_rest(jacobian, mass_matrix, DVector::from_element(2, 10.0));
//! let e = ime(&terms, &PayloadInertia::Mass(1.0), ImeVariant::Paper)?;
//! let up = e.length_along(&DVector::from_vec(vec![0.0, 1.0]))?; // N
//! assert!(up > 0.0 && up.is_finite());
//! # Ok::<(), spacearm_capability::CapabilityError>(())
//! ```

pub mod batch;
pub mod capability;
pub mod dme;
pub mod ellipsoid;
pub mod error;
pub mod fixed_base;
pub mod free_flying;
pub mod ime;
pub mod mfe;
pub mod model_task;
mod operational_space;
mod payload_axes;
pub mod polytope;
pub mod polytope_sets;
pub mod request;
mod rows;
pub mod task;
pub mod terms;
mod torque_map;
mod validate;
pub mod variant;
pub mod workspace;

pub use batch::{BatchError, BatchOptions, EllipsoidBatch, OnError};
pub use capability::CapabilityWorkspace;
pub use dme::dme;
pub use ellipsoid::{Ellipsoid, Reach, UNBOUNDED_RTOL};
pub use error::{CapabilityError, Result};
pub use ime::{ime, impedance_index, q_matrix};
pub use mfe::mfe;
pub use model_task::{TORQUE_LIMIT_RTOL, Task, TorqueLimits};
pub use operational_space::SINGULAR_JACOBIAN_RTOL;
pub use payload_axes::effective_payload_on_axes_into;
pub use polytope::{Polytope, PolytopeWorkspace};
pub use polytope_sets::{dme_polytope, ime_polytope, mfe_polytope};
pub use request::{CapabilityRequest, CapabilitySet};
pub use task::{TaskAxes, TaskAxis};
pub use terms::{ImeTerms, PayloadInertia};
pub use variant::ImeVariant;
pub use workspace::ImeWorkspace;
