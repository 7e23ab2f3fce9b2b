//! # spacearm
//!
//! Floating-base dynamics and the Impedance Matching Ellipsoid (IME) for robot arms, fixed
//! or free-flying (Kurazume & Hasegawa; see `docs/theory.md`). This facade re-exports the crates:
//!
//! - [`model`]: the multibody tree, URDF / builder / JSON, validation;
//! - [`dynamics`]: kinematics, Jacobians, RNEA, CRBA, operational-space inertia;
//! - [`capability`]: IME, DME, MFE ellipsoids and the impedance-matching index;
//! - [`optimize`]: the posture optimizer for release and capture (docs/theory.md §5);
//! - [`models`]: the worked examples' robots, built in code.
//!
//! ```
//! use spacearm::prelude::*;
//! let model = spacearm::models::arm_7dof(Base::Fixed);
//! let mut data = model.data();
//! let q = vec![0.3; model.nq()];
//! let m = spacearm::dynamics::crba(&model, &mut data, &q).unwrap();
//! assert_eq!(m.nrows(), 7);
//! ```

#![warn(missing_docs)]

pub use spacearm_capability as capability;
pub use spacearm_dynamics as dynamics;
pub use spacearm_model as model;
pub use spacearm_optimize as optimize;

pub mod models;
pub mod scenario;
pub mod studies;

/// The names most programs need.
pub mod prelude {
    pub use spacearm_dynamics::{Data, DynamicsError, ModelData};
    pub use spacearm_model::{Base, FrameId, Inertia, Model, ModelError};
}
