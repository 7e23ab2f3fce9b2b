//! # spacearm-optimize
//!
//! Posture optimization for releasing and capturing payloads with a free-flying (or fixed-base)
//! arm (SPEC §5): the convex inner problem — the least-torque joint accelerations for a task at
//! one posture ([`inner`]) — and, over the joint angles, a multi-start SQP (later modules).

pub mod error;
pub mod inner;
pub mod problem;

pub use error::{OptimizeError, Result};
pub use inner::{BaseAccelBound, InnerStatus, TorqueCost, TorqueProblem, TorqueSolution, solve};
pub use problem::{HandTask, torque_problem};
