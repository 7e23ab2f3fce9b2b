//! # spacearm-testutil
//!
//! The helpers the tests of the spacearm crates share, in one copy: a seeded SplitMix64 [`Rng`],
//! the seeded random-tree generators ([`random_tree`], [`random_tree_description`]), small
//! hand-built and shipped models ([`planar_2r`], [`sat7`]), hand-written rotations
//! ([`rpy_matrix`]), a [`CountingAllocator`] with [`count`], and the seeded random robot
//! [`States`] every benchmark cycles through, and a [`Fingerprint`] (FNV-1a) of computed numbers.
//!
//! A dev-dependency only (`publish = false`): it depends on `spacearm-model` and nothing else of
//! the workspace, and none of the crates depends on it outside `[dev-dependencies]`. Nothing
//! here calls into the kinematics or dynamics code, so tests can use it as an independent
//! reference.
//!
//! The generators are frozen: the tests' seeds and tolerances were chosen with the numbers they
//! draw, so a change to any method that alters a sequence changes what the tests test
//! (`tests/sequences.rs` pins fingerprints of every sequence). Where two crates' helpers drew
//! differently they are kept side by side under distinct names ([`Rng::unit_vec3`] and
//! [`Rng::unit_vector3`]; [`random_tree`] and [`random_tree_description`]).

#![warn(missing_docs)]

pub mod alloc;
pub mod fingerprint;
pub mod models;
pub mod prop;
pub mod rng;
pub mod rotations;
pub mod states;
pub mod trees;

pub use alloc::{CountingAllocator, allocations, count, heap_bytes_of};
pub use fingerprint::Fingerprint;
pub use models::{SAT7_URDF, planar_2r, sat7, sat7_with_hand, satellite_chain};
pub use rng::Rng;
pub use rotations::{rot_x, rot_y, rot_z, rpy_matrix};
pub use states::{BENCH_STATES, Cycle, States};
pub use trees::{random_inertial, random_tree, random_tree_description};
