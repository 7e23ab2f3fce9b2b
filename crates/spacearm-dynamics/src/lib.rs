#![warn(missing_docs)]
//! # spacearm-dynamics
//!
//! Rigid-body dynamics of a [`spacearm_model::Model`], fixed or floating base, in the
//! Model/Data style: `algorithm(&model, &mut data, inputs…)`, where [`Data`] (from
//! `model.data()`) holds every buffer so that no call allocates.
//!
//! Conventions (docs/theory.md §0): twists `[v; ω]`, wrenches `[f; n]`; frame Jacobians world-aligned at
//! the frame origin; floating base `ν = [V_b; φ̇]` with the base twist in the base frame.
//!
//! | function | computes |
//! |---|---|
//! | [`forward_kinematics`], [`frame_placement`], [`center_of_mass`] | body and frame poses, CoM |
//! | [`frame_jacobian`], [`frame_jdot_qdot`], [`frame_placement_jacobian`] | `J`, `J̇ν` (Eq. 7), pose and `J` in one pass |
//! | [`rnea`](fn@rnea), [`nonlinear_effects`], [`gravity_torques`], [`coriolis_torques`] | `τ = Mν̇ + Cν + G` (Eq. 5) |
//! | [`crba`](fn@crba) | `M(q)` |
//! | [`aba`](fn@aba) | `ν̇ = M⁻¹(τ − Cν − G)` (forward dynamics, O(n)) |
//! | [`operational_space_inertia`] | `Λ = (J M⁻¹ Jᵀ)⁻¹` (Eq. 11) |
//! | [`centroidal`](fn@centroidal) | `w`, `r_g`, `I_g`, `M_c`, `A_g` (docs/theory.md §4.1, Eqs. 22–23) |
//! | [`Payload`] | payload `W` about the hand point (docs/theory.md §4.3) |
//! | [`free_flying`](fn@free_flying), [`effective_payload`], [`s_matrix`], [`q_star_into`] | `J*`, `H*`, `R_h`, `K`; `W·S`, `S`, `Q*` (docs/theory.md §4.2–4.5, Eqs. 24–35) |
//! | [`free_flying_derivatives`] | exact `∂J*/∂q_k`, `∂H*/∂q_k` (docs/theory.md §4.3) |
//! | [`Simulator`], [`State`], [`Trajectory`] | free-floating RK4 simulation with momentum record and payload release (docs/theory.md §4) |

pub mod aba;
pub mod centroidal;
pub mod crba;
pub mod data;
pub mod derivatives;
pub mod error;
pub mod free_flying;
pub mod jacobian;
pub(crate) mod joint;
pub mod kinematics;
pub mod linalg;
pub mod locked_inertia;
pub mod opspace;
pub mod payload;
pub mod rnea;
pub mod simulate;
pub mod sincos;
pub mod spatial;

pub use crate::crba::crba;
pub use aba::aba;
pub use centroidal::{Centroidal, centroidal};
pub use data::{Data, ModelData};
pub use derivatives::{FreeFlyingDerivatives, free_flying_derivatives};
pub use error::DynamicsError;
pub use free_flying::{
    FreeFlying, FreeFlyingTerms, JStarHStar, effective_payload, effective_payload_of, free_flying, free_flying_terms, jstar_hstar, q_star, q_star_eq35_into,
    q_star_into, q_star_of_into, q_star_range_into, s_matrix,
};
pub use jacobian::{frame_jacobian, frame_jdot_qdot, frame_placement_jacobian};
pub use kinematics::{center_of_mass, forward_kinematics, frame_placement};
pub use locked_inertia::LockedInertia;
pub use opspace::operational_space_inertia;
pub use payload::{Payload, rotate_spatial, spatial_inertia_inverse};
pub use rnea::{coriolis_torques, gravity_torques, nonlinear_effects, rnea};
pub use simulate::{
    Capture, Contact, ContactMode, ContactSample, EVENT_TIME_TOL, Event, EventKind, Grasp, JointLock, PayloadState, Sample, Simulator, State, Target,
    Trajectory, Trigger,
};
pub use spatial::{Force, Motion, Se3, SpatialInertia};
