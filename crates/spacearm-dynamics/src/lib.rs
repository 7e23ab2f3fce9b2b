//! # spacearm-dynamics
//!
//! Rigid-body dynamics of a [`spacearm_model::Model`], fixed or floating base, in the
//! Model/Data style: `algorithm(&model, &mut data, inputs…)`, where [`Data`] (from
//! `model.data()`) holds every buffer so that no call allocates.
//!
//! Conventions (SPEC §0): twists `[v; ω]`, wrenches `[f; n]`; frame Jacobians world-aligned at
//! the frame origin; floating base `ν = [V_b; φ̇]` with the base twist in the base frame.
//!
//! | function | computes |
//! |---|---|
//! | [`forward_kinematics`], [`frame_placement`], [`center_of_mass`] | body and frame poses, CoM |
//! | [`frame_jacobian`], [`frame_jdot_qdot`] | `J`, `J̇ν` (Eq. 7) |
//! | [`rnea`], [`nonlinear_effects`], [`gravity_torques`], [`coriolis_torques`] | `τ = Mν̇ + Cν + G` (Eq. 5) |
//! | [`crba`] | `M(q)` |
//! | [`operational_space_inertia`] | `Λ = (J M⁻¹ Jᵀ)⁻¹` (Eq. 11) |

pub mod crba;
pub mod data;
pub mod error;
pub mod jacobian;
pub mod kinematics;
pub mod linalg;
pub mod opspace;
pub mod rnea;
pub mod spatial;

pub use crate::crba::crba;
pub use data::{Data, ModelData};
pub use error::DynamicsError;
pub use jacobian::{frame_jacobian, frame_jdot_qdot};
pub use kinematics::{center_of_mass, forward_kinematics, frame_placement};
pub use opspace::operational_space_inertia;
pub use rnea::{coriolis_torques, gravity_torques, nonlinear_effects, rnea};
pub use spatial::{Force, Motion, Se3, SpatialInertia};
