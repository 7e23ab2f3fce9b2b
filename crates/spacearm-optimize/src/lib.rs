//! # spacearm-optimize
//!
//! Posture optimization for releasing and capturing payloads with a free-flying (or fixed-base)
//! arm (docs/theory.md §5): the convex inner problem — the least-torque joint accelerations for a task at
//! one posture ([`inner`]) — and, over the joint angles, a multi-start SQP (later modules).

#![warn(missing_docs)]

pub(crate) mod boxqp;
pub(crate) mod composite;
pub mod constraints;
pub(crate) mod denseqp;
mod eqp;
pub mod error;
pub(crate) mod gradient;
pub mod inner;
pub(crate) mod matvec;
pub mod multistart;
pub(crate) mod null1d;
pub mod objective;
pub mod outer;
pub mod problem;
pub mod release;
pub(crate) mod restore;
pub(crate) mod singular;

pub use constraints::{Constraints, HandPose};
pub use error::{OptimizeError, Result};
pub use inner::{BaseAccelBound, InnerStatus, TorqueCost, TorqueProblem, TorqueSolution, solve, solve_clarabel};
pub use multistart::{
    AGREEMENT_RTOL, MultiStart, MultiStartResult, Observer, Progress, Screening, Stage, cancel_on, multi_start, multi_start_with, random_start,
};
pub use objective::{Evaluation, PostureObjective};
pub use outer::{CRITICALITY_RADIUS, LocalResult, LocalSettings, LocalStatus, OuterProblem, joint_bounds};
pub use problem::{HandTask, torque_problem};
pub use release::{Capture, CaptureObjective, Deceleration, Options, PostureResult, Residuals, Status, optimize_capture, optimize_release};
