//! URDF import and export (urdf-rs for the XML; every number is validated by
//! [`Model::from_description`] — urdf-rs itself accepts negative masses, cycles and more).
//! Geometry is ignored: mesh `package://` paths are never expanded or opened.

use std::path::Path;

use crate::description::{InertialSpec, JointLimits, JointSpec, JointSpecKind, LinkSpec, ModelDescription, Placement};
use crate::error::ModelError;
use crate::model::{Base, Model};

fn kind(k: &urdf_rs::JointType) -> JointSpecKind {
    match k {
        urdf_rs::JointType::Revolute => JointSpecKind::Revolute,
        urdf_rs::JointType::Continuous => JointSpecKind::Continuous,
        urdf_rs::JointType::Prismatic => JointSpecKind::Prismatic,
        urdf_rs::JointType::Fixed => JointSpecKind::Fixed,
        urdf_rs::JointType::Floating => JointSpecKind::Floating,
        urdf_rs::JointType::Planar => JointSpecKind::Planar,
        urdf_rs::JointType::Spherical => JointSpecKind::Spherical,
    }
}

fn placement(p: &urdf_rs::Pose) -> Placement {
    Placement { xyz: p.xyz.0, rpy: p.rpy.0 }
}

/// The description held by a URDF document.
pub fn description_from_urdf_str(xml: &str) -> Result<ModelDescription, ModelError> {
    // urdf-rs and its XML layer are not ours: keep a panic in them from crossing our API.
    let parsed = std::panic::catch_unwind(|| urdf_rs::read_from_string(xml))
        .map_err(|_| ModelError::UrdfParse("the URDF parser failed on this input".into()))?
        .map_err(|e| ModelError::UrdfParse(e.to_string()))?;
    let links = parsed
        .links
        .iter()
        .map(|l| {
            let i = &l.inertial;
            let it = &i.inertia;
            let inertia = [it.ixx, it.ixy, it.ixz, it.iyy, it.iyz, it.izz];
            // urdf-rs fills a missing <inertial> with zeros; a massless link is kept as "none".
            let none = i.mass.value == 0.0 && inertia.iter().all(|x| *x == 0.0) && placement(&i.origin) == Placement::identity();
            LinkSpec {
                name: l.name.clone(),
                inertial: (!none).then(|| InertialSpec { origin: placement(&i.origin), mass: i.mass.value, inertia }),
            }
        })
        .collect();
    let joints = parsed
        .joints
        .iter()
        .map(|j| {
            let k = kind(&j.joint_type);
            let l = &j.limit;
            let limits = match k {
                // URDF: continuous joints have no position limits; a missing <limit> reads as zeros.
                JointSpecKind::Continuous => JointLimits {
                    lower: f64::NEG_INFINITY,
                    upper: f64::INFINITY,
                    velocity: if l.velocity > 0.0 { l.velocity } else { f64::INFINITY },
                    effort: if l.effort > 0.0 { l.effort } else { f64::INFINITY },
                },
                _ => JointLimits { lower: l.lower, upper: l.upper, velocity: l.velocity, effort: l.effort },
            };
            JointSpec {
                name: j.name.clone(),
                kind: k,
                parent: j.parent.link.clone(),
                child: j.child.link.clone(),
                origin: placement(&j.origin),
                axis: j.axis.xyz.0,
                limits,
            }
        })
        .collect();
    Ok(ModelDescription { name: parsed.name.clone(), links, joints })
}

impl Model {
    /// A model from URDF text.
    pub fn from_urdf_str(xml: &str, base: Base) -> Result<Model, ModelError> {
        Model::from_description(description_from_urdf_str(xml)?, base)
    }

    /// A model from a URDF file.
    pub fn from_urdf_file(path: impl AsRef<Path>, base: Base) -> Result<Model, ModelError> {
        let path = path.as_ref();
        let xml = std::fs::read_to_string(path).map_err(|e| ModelError::Io { path: path.display().to_string(), message: e.to_string() })?;
        Model::from_urdf_str(&xml, base)
    }

    /// The model's description as URDF (links, inertials, joints and limits; no geometry).
    /// `Model::from_urdf_str(&m.to_urdf_string(), m.base())` gives back the same model.
    pub fn to_urdf_string(&self) -> String {
        description_to_urdf(&self.description)
    }
}

fn fmt(x: f64) -> String {
    // Shortest representation that reads back to the same f64.
    format!("{x:?}")
}

fn origin_tag(p: &Placement) -> String {
    let v = |a: [f64; 3]| a.iter().map(|x| fmt(*x)).collect::<Vec<_>>().join(" ");
    format!("<origin xyz=\"{}\" rpy=\"{}\"/>", v(p.xyz), v(p.rpy))
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('"', "&quot;").replace('<', "&lt;").replace('>', "&gt;")
}

/// URDF text of a description (no geometry).
pub fn description_to_urdf(d: &ModelDescription) -> String {
    let mut out = format!("<?xml version=\"1.0\"?>\n<robot name=\"{}\" version=\"1.2\">\n", escape(&d.name));
    for l in &d.links {
        match &l.inertial {
            None => out += &format!("  <link name=\"{}\"/>\n", escape(&l.name)),
            Some(i) => {
                let [xx, xy, xz, yy, yz, zz] = i.inertia.map(fmt);
                out += &format!(
                    "  <link name=\"{}\">\n    <inertial>\n      {}\n      <mass value=\"{}\"/>\n      <inertia ixx=\"{xx}\" ixy=\"{xy}\" ixz=\"{xz}\" iyy=\"{yy}\" iyz=\"{yz}\" izz=\"{zz}\"/>\n    </inertial>\n  </link>\n",
                    escape(&l.name),
                    origin_tag(&i.origin),
                    fmt(i.mass)
                );
            }
        }
    }
    for j in &d.joints {
        out += &format!(
            "  <joint name=\"{}\" type=\"{}\">\n    {}\n    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n",
            escape(&j.name),
            j.kind.as_str(),
            origin_tag(&j.origin),
            escape(&j.parent),
            escape(&j.child)
        );
        if j.kind != JointSpecKind::Fixed {
            out += &format!("    <axis xyz=\"{} {} {}\"/>\n", fmt(j.axis[0]), fmt(j.axis[1]), fmt(j.axis[2]));
            let l = &j.limits;
            let mut attrs = String::new();
            if j.kind != JointSpecKind::Continuous {
                for (name, v) in [("lower", l.lower), ("upper", l.upper)] {
                    if v.is_finite() {
                        attrs += &format!(" {name}=\"{}\"", fmt(v));
                    }
                }
            }
            // URDF 1.2: an omitted limit means no limit (infinity).
            for (name, v) in [("effort", l.effort), ("velocity", l.velocity)] {
                if v.is_finite() {
                    attrs += &format!(" {name}=\"{}\"", fmt(v));
                }
            }
            out += &format!("    <limit{attrs}/>\n");
        }
        out += "  </joint>\n";
    }
    out += "</robot>\n";
    out
}
