//! The user's description of a robot — links and joints exactly as given (URDF, code or JSON).
//!
//! A [`ModelDescription`] is what the user wrote; [`crate::Model`] is the validated, compiled
//! form the algorithms use. The model keeps its description, so nothing given is lost.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::inertia::Inertia;

/// A rigid placement as URDF writes it: translation `xyz` (m) then fixed-axis roll-pitch-yaw
/// `rpy` (rad), i.e. `R = Rz(yaw) Ry(pitch) Rx(roll)`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Placement {
    /// Origin of the placed frame in the reference frame, m.
    pub xyz: [f64; 3],
    /// Fixed-axis roll, pitch, yaw of the placed frame, rad.
    pub rpy: [f64; 3],
}

impl Placement {
    /// No offset, no rotation.
    pub fn identity() -> Self {
        Self::default()
    }
    /// Translation `xyz` (m), then roll-pitch-yaw `rpy` (rad).
    pub fn new(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Self { xyz, rpy }
    }
    /// A pure translation `xyz`, m.
    pub fn translation(xyz: [f64; 3]) -> Self {
        Self { xyz, rpy: [0.0; 3] }
    }
    /// The placement of an isometry (rpy recovered from its rotation).
    pub fn from_isometry(iso: &Isometry3<f64>) -> Self {
        let (r, p, y) = iso.rotation.euler_angles();
        let t = iso.translation.vector;
        Self { xyz: [t.x, t.y, t.z], rpy: [r, p, y] }
    }
    /// The isometry mapping the child frame into the parent frame.
    pub fn isometry(&self) -> Isometry3<f64> {
        let [r, p, y] = self.rpy;
        Isometry3::from_parts(Translation3::new(self.xyz[0], self.xyz[1], self.xyz[2]), UnitQuaternion::from_euler_angles(r, p, y))
    }
    pub(crate) fn values(&self) -> [(&'static str, f64); 6] {
        [
            ("origin x", self.xyz[0]),
            ("origin y", self.xyz[1]),
            ("origin z", self.xyz[2]),
            ("origin roll", self.rpy[0]),
            ("origin pitch", self.rpy[1]),
            ("origin yaw", self.rpy[2]),
        ]
    }
}

/// A link's inertial block as in URDF: mass (kg), the CoM frame `origin` in the link frame, and
/// the rotational inertia about the CoM in that frame's axes (kg·m²).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InertialSpec {
    /// The CoM frame in the link frame: its origin is the CoM, its axes are those of `inertia`.
    pub origin: Placement,
    /// Mass, kg.
    pub mass: f64,
    /// Rotational inertia about the CoM in the CoM frame's axes, kg·m²:
    /// `[ixx, ixy, ixz, iyy, iyz, izz]`.
    pub inertia: [f64; 6],
}

impl InertialSpec {
    /// Mass with its CoM at `com` (m) and rotational inertia `rotational` about it (link axes).
    /// Only the upper triangle of `rotational` is read (the lower one is assumed to mirror it).
    pub fn new(mass: f64, com: Vector3<f64>, rotational: Matrix3<f64>) -> Self {
        let i = rotational;
        Self { origin: Placement::translation([com.x, com.y, com.z]), mass, inertia: [i[(0, 0)], i[(0, 1)], i[(0, 2)], i[(1, 1)], i[(1, 2)], i[(2, 2)]] }
    }
    /// The inertial block of an [`Inertia`] given in the link frame (CoM frame axes = link axes).
    pub fn from_inertia(i: &Inertia) -> Self {
        Self::new(i.mass, i.com, i.rotational)
    }
    /// The rotational inertia matrix in the CoM frame's axes.
    pub fn matrix(&self) -> Matrix3<f64> {
        let [xx, xy, xz, yy, yz, zz] = self.inertia;
        Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
    }
    /// The inertia in the link frame (rotational inertia rotated into link axes).
    pub fn to_inertia(&self) -> Inertia {
        let iso = self.origin.isometry();
        let r = iso.rotation.to_rotation_matrix();
        let r = r.matrix();
        Inertia { mass: self.mass, com: iso.translation.vector, rotational: r * self.matrix() * r.transpose() }
    }
}

/// A link: a named frame that may carry mass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinkSpec {
    /// Link name, unique in the description; also the name of its frame in the model.
    pub name: String,
    /// Mass properties; `None` for a massless link (a frame only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertial: Option<InertialSpec>,
}

impl LinkSpec {
    /// A massless link named `name`.
    pub fn new(name: impl Into<String>) -> Self {
        Self { name: name.into(), inertial: None }
    }
    /// Sets the mass properties from an [`Inertia`] in the link frame (builder style).
    pub fn with_inertia(mut self, inertia: Inertia) -> Self {
        self.inertial = Some(InertialSpec::from_inertia(&inertia));
        self
    }
    /// Sets the mass properties as a URDF inertial block (builder style).
    pub fn with_inertial(mut self, inertial: InertialSpec) -> Self {
        self.inertial = Some(inertial);
        self
    }
}

/// Joint types as written in the description. `Floating`, `Planar` and `Spherical` are
/// accepted by the parser so that a clear error can name them; the tree supports the first four.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointSpecKind {
    /// Rotation about the axis, rad, within position limits.
    Revolute,
    /// Rotation about the axis, rad, without position limits.
    Continuous,
    /// Translation along the axis, m.
    Prismatic,
    /// No motion: the child link is merged into its parent body and kept as a frame.
    Fixed,
    /// URDF `floating`: rejected with [`crate::ModelError::UnsupportedJoint`]; a free-flying
    /// root is chosen with [`crate::Base::Floating`] instead.
    Floating,
    /// URDF `planar`: rejected with [`crate::ModelError::UnsupportedJoint`].
    Planar,
    /// Spherical (ball) joint: rejected with [`crate::ModelError::UnsupportedJoint`].
    Spherical,
}

impl JointSpecKind {
    /// The URDF `type` attribute of this kind, e.g. `"revolute"`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Revolute => "revolute",
            Self::Continuous => "continuous",
            Self::Prismatic => "prismatic",
            Self::Fixed => "fixed",
            Self::Floating => "floating",
            Self::Planar => "planar",
            Self::Spherical => "spherical",
        }
    }
}

/// Position (rad or m), velocity (rad/s or m/s) and effort (N·m or N) limits.
/// Infinite values mean "no limit".
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointLimits {
    /// Lower position limit, rad or m; `−∞`: none. Ignored for continuous joints.
    #[serde(with = "limit_lower")]
    pub lower: f64,
    /// Upper position limit, rad or m; `+∞`: none. Ignored for continuous joints.
    #[serde(with = "limit_upper")]
    pub upper: f64,
    /// Speed limit, rad/s or m/s; `+∞`: none.
    #[serde(with = "limit_upper")]
    pub velocity: f64,
    /// Effort limit `τ^lim`, N·m or N; `+∞`: none. The default torque limits of the capability
    /// sets and the optimizer (docs/theory.md §2.1, §5).
    #[serde(with = "limit_upper")]
    pub effort: f64,
}

/// JSON has no infinity: an absent limit is written `null` and read back as ±∞.
macro_rules! limit_serde {
    ($name:ident, $inf:expr) => {
        mod $name {
            use serde::{Deserialize, Deserializer, Serializer};
            pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
                if v.is_finite() { s.serialize_f64(*v) } else { s.serialize_none() }
            }
            pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
                Ok(Option::<f64>::deserialize(d)?.unwrap_or($inf))
            }
        }
    };
}
limit_serde!(limit_lower, f64::NEG_INFINITY);
limit_serde!(limit_upper, f64::INFINITY);

impl JointLimits {
    /// No limits: every bound infinite (also the `Default`).
    pub fn unlimited() -> Self {
        Self { lower: f64::NEG_INFINITY, upper: f64::INFINITY, velocity: f64::INFINITY, effort: f64::INFINITY }
    }
    /// Position limits `lower`, `upper` (rad or m), `velocity` (rad/s or m/s) and `effort`
    /// (N·m or N).
    pub fn new(lower: f64, upper: f64, velocity: f64, effort: f64) -> Self {
        Self { lower, upper, velocity, effort }
    }
}

impl Default for JointLimits {
    fn default() -> Self {
        Self::unlimited()
    }
}

/// A joint between `parent` and `child` links. `origin` places the joint frame (= the child
/// link frame at zero joint position) in the parent link frame; `axis` is in the joint frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointSpec {
    /// Joint name, unique in the description.
    pub name: String,
    /// Joint type.
    pub kind: JointSpecKind,
    /// Name of the parent link.
    pub parent: String,
    /// Name of the child link; a link is the child of at most one joint.
    pub child: String,
    /// The joint frame in the parent link frame (URDF `<origin>`); identity by default.
    #[serde(default)]
    pub origin: Placement,
    /// Joint axis in the joint frame, of unit norm within [`crate::validate::AXIS_NORM_TOL`];
    /// `[1, 0, 0]` by default, ignored for a fixed joint.
    #[serde(default = "default_axis")]
    pub axis: [f64; 3],
    /// Position, velocity and effort limits; none by default.
    #[serde(default)]
    pub limits: JointLimits,
}

fn default_axis() -> [f64; 3] {
    [1.0, 0.0, 0.0]
}

impl JointSpec {
    fn with_kind(kind: JointSpecKind, name: &str, parent: &str, child: &str, axis: [f64; 3]) -> Self {
        Self { name: name.into(), kind, parent: parent.into(), child: child.into(), origin: Placement::identity(), axis, limits: JointLimits::unlimited() }
    }
    /// A revolute joint about the unit `axis` (joint frame): identity origin, no limits.
    pub fn revolute(name: &str, parent: &str, child: &str, axis: [f64; 3]) -> Self {
        Self::with_kind(JointSpecKind::Revolute, name, parent, child, axis)
    }
    /// A continuous (unlimited revolute) joint about the unit `axis`: identity origin.
    pub fn continuous(name: &str, parent: &str, child: &str, axis: [f64; 3]) -> Self {
        Self::with_kind(JointSpecKind::Continuous, name, parent, child, axis)
    }
    /// A prismatic joint along the unit `axis` (joint frame): identity origin, no limits.
    pub fn prismatic(name: &str, parent: &str, child: &str, axis: [f64; 3]) -> Self {
        Self::with_kind(JointSpecKind::Prismatic, name, parent, child, axis)
    }
    /// A fixed joint: `child` is rigidly attached to `parent` (identity origin).
    pub fn fixed(name: &str, parent: &str, child: &str) -> Self {
        Self::with_kind(JointSpecKind::Fixed, name, parent, child, default_axis())
    }
    /// Sets the joint frame's placement in the parent link frame (builder style).
    pub fn origin(mut self, origin: Placement) -> Self {
        self.origin = origin;
        self
    }
    /// Sets the limits (builder style).
    pub fn limits(mut self, limits: JointLimits) -> Self {
        self.limits = limits;
        self
    }
}

/// Links and joints as given. Build a [`crate::Model`] with [`ModelDescription::build`].
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ModelDescription {
    /// Robot name (URDF `<robot name>`); must not be empty.
    pub name: String,
    /// Links in the order given; each becomes a frame of the model.
    pub links: Vec<LinkSpec>,
    /// Joints in the order given (sibling bodies keep this order in the compiled tree).
    pub joints: Vec<JointSpec>,
}

impl ModelDescription {
    /// An empty description named `name`.
    pub fn new(name: impl Into<String>) -> Self {
        Self { name: name.into(), links: Vec::new(), joints: Vec::new() }
    }
    /// Adds a link (builder style).
    pub fn link(mut self, link: LinkSpec) -> Self {
        self.links.push(link);
        self
    }
    /// Adds a joint (builder style).
    pub fn joint(mut self, joint: JointSpec) -> Self {
        self.joints.push(joint);
        self
    }
    /// Validates and compiles the description (see [`crate::Model::from_description`]).
    pub fn build(self, base: crate::Base) -> Result<crate::Model, crate::ModelError> {
        crate::Model::from_description(self, base)
    }
}
