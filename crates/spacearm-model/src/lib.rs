//! # spacearm-model
//!
//! The multibody tree of a robot: links and joints as the user gave them
//! ([`ModelDescription`], from URDF, code or JSON) and the validated, compiled [`Model`] every
//! algorithm reads — bodies in topological order (`parent < child`), 1-DOF joints, links
//! attached through fixed joints merged into their parent body (their mass counts, their frame
//! is kept), every link a named [`Frame`], and a [`Base`] that is fixed or floating.
//!
//! ```
//! use spacearm_model::{Base, Inertia, JointSpec, LinkSpec, ModelDescription, Placement};
//! use nalgebra::Vector3;
//! let model = ModelDescription::new("pendulum")
//!     .link(LinkSpec::new("world"))
//!     .link(LinkSpec::new("rod").with_inertia(Inertia::rod(1.0, 1.0, Vector3::x())))
//!     .joint(JointSpec::revolute("hinge", "world", "rod", [0.0, 1.0, 0.0]))
//!     .build(Base::Fixed)
//!     .unwrap();
//! assert_eq!(model.nq(), 1);
//! assert!(model.frame_id("rod").is_ok());
//! ```

#![warn(missing_docs)]

mod compile;
pub mod description;
mod error;
pub mod inertia;
pub mod model;
mod serde_model;
pub mod urdf;
mod urdf_read;
pub mod validate;

pub use description::{InertialSpec, JointLimits, JointSpec, JointSpecKind, LinkSpec, ModelDescription, Placement};
pub use error::{ErrorKind, ModelError};
pub use inertia::Inertia;
pub use model::{Base, Body, Frame, FrameId, Joint, JointType, Model, ModelId};
pub use urdf::UrdfOptions;
