//! The compiled multibody tree used by every algorithm (docs/theory.md §0; docs/rust.md,
//! "Model / Data").

use nalgebra::{Isometry3, Unit, Vector3};
use serde::{Deserialize, Serialize};

use crate::description::{JointLimits, ModelDescription};
use crate::error::ModelError;
use crate::inertia::Inertia;

/// How the root link is attached to the world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Base {
    /// The root link is the world: it never moves.
    Fixed,
    /// The root link is a free-flying body with a 6-DOF twist (docs/theory.md §4).
    Floating,
}

/// A one-degree-of-freedom joint of the compiled tree (fixed joints are merged away).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointType {
    /// Rotation about `axis` by `q` rad, within position limits.
    Revolute,
    /// Rotation about `axis`, no position limits.
    Continuous,
    /// Translation along `axis` by `q` m.
    Prismatic,
}

/// The joint that moves a body relative to its parent body.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Joint name, from the description.
    pub name: String,
    /// Joint type.
    pub kind: JointType,
    /// Unit axis in the joint (= child body) frame.
    pub axis: Unit<Vector3<f64>>,
    /// The joint frame at `q = 0`, in the parent body's frame.
    pub placement: Isometry3<f64>,
    /// Position, velocity and effort limits (position limits infinite for a continuous joint).
    pub limits: JointLimits,
}

impl Joint {
    /// The motion of the joint, `X_J(q)`: child frame in the joint frame at zero.
    #[inline]
    pub fn motion(&self, q: f64) -> Isometry3<f64> {
        match self.kind {
            JointType::Revolute | JointType::Continuous => {
                Isometry3::from_parts(nalgebra::Translation3::identity(), nalgebra::UnitQuaternion::from_axis_angle(&self.axis, q))
            }
            JointType::Prismatic => Isometry3::translation(self.axis.x * q, self.axis.y * q, self.axis.z * q),
        }
    }
    /// Whether `q` is a translation (m, effort in N) rather than an angle (rad, N·m).
    pub fn is_prismatic(&self) -> bool {
        self.kind == JointType::Prismatic
    }
}

/// A moving rigid body: one URDF link plus every link attached to it through fixed joints.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Name of the URDF link whose frame is the body frame.
    pub name: String,
    /// Parent body index, `None` for the base. Invariant: `parent < self` (topological order).
    pub parent: Option<usize>,
    /// The joint that moves this body relative to its parent body (or the base).
    pub joint: Joint,
    /// Inertia in the body frame, including merged fixed-joint links.
    pub inertia: Inertia,
}

/// A named frame rigidly attached to a body (or to the base).
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Frame name: the name of the description's link.
    pub name: String,
    /// The body carrying it, `None` for the base.
    pub body: Option<usize>,
    /// The frame in that body's frame.
    pub placement: Isometry3<f64>,
}

/// Index of a frame in [`Model::frames`], from [`Model::frame_id`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FrameId(pub usize);

/// The identity of a built [`Model`]: each build or load (URDF, description, JSON) gets a new
/// one, and a clone keeps it (it has the same content). A `Data` remembers the identity of the
/// model it was made for, so pairing it with another model, even one of the same sizes, is an
/// error rather than a silent use of the other model's inertias.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ModelId(u64);

impl ModelId {
    /// A fresh identity (process-wide counter).
    pub(crate) fn fresh() -> Self {
        static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
        ModelId(NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed))
    }
}

impl std::fmt::Display for ModelId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "#{}", self.0)
    }
}

/// The validated multibody tree, and the gravity it moves in (the one place gravity lives).
/// Immutable but for gravity; see [`Model::from_description`]. Two models compare equal when
/// their content is equal, whatever their [`ModelId`].
#[derive(Debug, Clone)]
pub struct Model {
    pub(crate) id: ModelId,
    pub(crate) description: ModelDescription,
    pub(crate) base: Base,
    pub(crate) base_link: String,
    pub(crate) base_inertia: Inertia,
    pub(crate) bodies: Vec<Body>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) gravity: Vector3<f64>,
}

impl PartialEq for Model {
    fn eq(&self, other: &Self) -> bool {
        let Model { id: _, description, base, base_link, base_inertia, bodies, frames, gravity } = self;
        *description == other.description
            && *base == other.base
            && *base_link == other.base_link
            && *base_inertia == other.base_inertia
            && *bodies == other.bodies
            && *frames == other.frames
            && *gravity == other.gravity
    }
}

impl Model {
    /// This model's identity (see [`ModelId`]).
    pub fn id(&self) -> ModelId {
        self.id
    }
    /// Standard gravity for a fixed base, m/s²; a floating base defaults to zero (orbit).
    pub const EARTH_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

    /// The robot's name.
    pub fn name(&self) -> &str {
        &self.description.name
    }
    /// How the root link is attached to the world.
    pub fn base(&self) -> Base {
        self.base
    }
    /// Whether the base is floating (a free-flying robot, docs/theory.md §4).
    pub fn is_floating(&self) -> bool {
        self.base == Base::Floating
    }
    /// The root link's name (the base body).
    pub fn base_link(&self) -> &str {
        &self.base_link
    }
    /// Inertia of the base body (root link plus links fixed to it), in the base frame.
    pub fn base_inertia(&self) -> &Inertia {
        &self.base_inertia
    }
    /// The moving bodies in topological order; body `i` is moved by joint `i`.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }
    /// Every frame, one per link of the description, the root link first (depth-first order);
    /// indexed by [`FrameId`].
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }
    /// The frame `id`, or `None` if this model has no such frame (ids come from
    /// [`Model::frame_id`]; a `FrameId` built by hand may be out of range).
    pub fn frame(&self, id: FrameId) -> Option<&Frame> {
        self.frames.get(id.0)
    }
    /// The description this model was built from, unchanged.
    pub fn description(&self) -> &ModelDescription {
        &self.description
    }
    /// Number of joint coordinates (the base pose is given separately; docs/theory.md §0).
    pub fn nq(&self) -> usize {
        self.bodies.len()
    }
    /// Number of generalized velocities: `nq`, plus 6 for a floating base (base twist first).
    pub fn nv(&self) -> usize {
        self.nq() + self.base_dofs()
    }
    /// 6 for a floating base, 0 for a fixed one.
    pub fn base_dofs(&self) -> usize {
        match self.base {
            Base::Fixed => 0,
            Base::Floating => 6,
        }
    }
    /// Names of the moving joints in coordinate order: entry `i` is the joint of `q[i]`.
    pub fn joint_names(&self) -> Vec<&str> {
        self.bodies.iter().map(|b| b.joint.name.as_str()).collect()
    }
    /// Frame names in [`Model::frames`] order.
    pub fn frame_names(&self) -> Vec<&str> {
        self.frames.iter().map(|f| f.name.as_str()).collect()
    }
    /// Index of a joint by name.
    pub fn joint_index(&self, name: &str) -> Result<usize, ModelError> {
        self.bodies.iter().position(|b| b.joint.name == name).ok_or_else(|| ModelError::UnknownJoint { name: name.into() })
    }
    /// Frame by name; every URDF link is a frame.
    pub fn frame_id(&self, name: &str) -> Result<FrameId, ModelError> {
        self.frames.iter().position(|f| f.name == name).map(FrameId).ok_or_else(|| {
            let mut known: Vec<&str> = self.frame_names();
            let more = known.len() > 12;
            known.truncate(12);
            ModelError::UnknownFrame { name: name.into(), known: format!("{}{}", known.join(", "), if more { ", …" } else { "" }) }
        })
    }
    /// Mass of every link, base included, kg.
    pub fn total_mass(&self) -> f64 {
        self.base_inertia.mass + self.bodies.iter().map(|b| b.inertia.mass).sum::<f64>()
    }
    /// Gravity, m/s², in the world frame.
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }
    /// Sets the gravity every algorithm uses with this model, m/s², world frame (e.g. zero for a
    /// fixed-base arm studied in orbit). Keeps the [`ModelId`]: data made for the model stay valid.
    pub fn set_gravity(&mut self, g: Vector3<f64>) -> Result<(), ModelError> {
        if !g.iter().all(|x| x.is_finite()) {
            return Err(ModelError::BadGravity([g.x, g.y, g.z]));
        }
        self.gravity = g;
        Ok(())
    }
    /// Effort limits per joint (N·m or N), as given; infinite when none was given.
    pub fn effort_limits(&self) -> Vec<f64> {
        self.bodies.iter().map(|b| b.joint.limits.effort).collect()
    }
    /// A neutral configuration: zero where allowed, else the mid-point of the position limits.
    pub fn neutral(&self) -> Vec<f64> {
        self.bodies
            .iter()
            .map(|b| {
                let l = b.joint.limits;
                if l.lower <= 0.0 && 0.0 <= l.upper {
                    0.0
                } else if l.lower.is_finite() && l.upper.is_finite() {
                    0.5 * (l.lower + l.upper)
                } else if l.lower.is_finite() {
                    l.lower
                } else {
                    l.upper
                }
            })
            .collect()
    }
}
