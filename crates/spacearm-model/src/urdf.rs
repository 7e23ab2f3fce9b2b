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

/// Deepest element nesting accepted. A URDF needs about five levels; the XML layers below
/// urdf-rs recurse once per level, so a hostile document could otherwise overflow the stack
/// (an abort, not a catchable panic).
pub const MAX_XML_DEPTH: usize = 64;

/// Rejects documents nested deeper than [`MAX_XML_DEPTH`] with one linear scan. Anything it
/// cannot make sense of is left for the real parser to report.
fn check_nesting(xml: &str) -> Result<(), ModelError> {
    let b = xml.as_bytes();
    let skip_past = |from: usize, end: &[u8]| b[from..].windows(end.len()).position(|w| w == end).map_or(b.len(), |k| from + k + end.len());
    let (mut i, mut depth) = (0, 0usize);
    while i < b.len() {
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        let rest = &b[i..];
        if rest.starts_with(b"<!--") {
            i = skip_past(i + 4, b"-->");
        } else if rest.starts_with(b"<![CDATA[") {
            i = skip_past(i + 9, b"]]>");
        } else if rest.starts_with(b"<?") {
            i = skip_past(i + 2, b"?>");
        } else if rest.starts_with(b"<!") || rest.starts_with(b"</") {
            depth = depth.saturating_sub(usize::from(rest[1] == b'/'));
            i = skip_past(i + 2, b">");
        } else {
            // An opening tag: find its '>' outside quoted attribute values.
            let mut quote = None;
            let mut j = i + 1;
            while j < b.len() {
                match (quote, b[j]) {
                    (None, q @ (b'"' | b'\'')) => quote = Some(q),
                    (Some(q), c) if c == q => quote = None,
                    (None, b'>') => break,
                    _ => {}
                }
                j += 1;
            }
            if j < b.len() && b[j - 1] != b'/' {
                depth += 1;
                if depth > MAX_XML_DEPTH {
                    return Err(ModelError::UrdfParse(format!("elements are nested more than {MAX_XML_DEPTH} deep; a URDF needs only a few levels")));
                }
            }
            i = j + 1;
        }
    }
    Ok(())
}

/// The description held by a URDF document.
///
/// Limits: URDF cannot tell "no `<limit>`" from "all limits zero", so an all-zero `<limit>` on
/// a fixed or continuous joint reads as no limits at all (as a code-built [`JointSpec::fixed`]
/// or [`JointSpec::continuous`] has); before URDF 1.2 a zero effort or velocity on a continuous
/// joint also means "none given". Revolute and prismatic limits are taken as written.
pub fn description_from_urdf_str(xml: &str) -> Result<ModelDescription, ModelError> {
    check_nesting(xml)?;
    // urdf-rs and its XML layer are not ours: keep a panic in them from crossing our API.
    let parsed = std::panic::catch_unwind(|| urdf_rs::read_from_string(xml))
        .map_err(|_| ModelError::UrdfParse("the URDF parser failed on this input".into()))?
        .map_err(|e| ModelError::UrdfParse(e.to_string()))?;
    // URDF 1.2 changed the meaning of omitted limits (urdf-rs fills them with infinities).
    let v1_2 = parsed
        .version
        .as_deref()
        .and_then(|v| v.trim().split_once('.'))
        .and_then(|(major, minor)| Some((major.parse::<u32>().ok()?, minor.parse::<u32>().ok()?)))
        .is_some_and(|v| v >= (1, 2));
    let links = parsed
        .links
        .iter()
        .map(|l| {
            let i = &l.inertial;
            let it = &i.inertia;
            let inertia = [it.ixx, it.ixy, it.ixz, it.iyy, it.iyz, it.izz];
            // urdf-rs fills a missing <inertial> with zeros; a massless link is kept as "none".
            let none = i.mass.value == 0.0 && inertia.iter().all(|x| *x == 0.0) && placement(&i.origin) == Placement::identity();
            LinkSpec { name: l.name.clone(), inertial: (!none).then(|| InertialSpec { origin: placement(&i.origin), mass: i.mass.value, inertia }) }
        })
        .collect();
    let joints = parsed
        .joints
        .iter()
        .map(|j| {
            let k = kind(&j.joint_type);
            let l = &j.limit;
            let given = JointLimits { lower: l.lower, upper: l.upper, velocity: l.velocity, effort: l.effort };
            // urdf-rs reads a missing <limit> as all zeros (any version); URDF < 1.2 also reads
            // a missing effort as 0. Neither means "zero": both mean "no limit given".
            let absent = given == JointLimits::new(0.0, 0.0, 0.0, 0.0);
            let limits = match k {
                JointSpecKind::Fixed if absent => JointLimits::unlimited(),
                // Continuous joints have no position limits.
                JointSpecKind::Continuous if absent => JointLimits::unlimited(),
                JointSpecKind::Continuous if !v1_2 => JointLimits {
                    lower: f64::NEG_INFINITY,
                    upper: f64::INFINITY,
                    velocity: if l.velocity == 0.0 { f64::INFINITY } else { l.velocity },
                    effort: if l.effort == 0.0 { f64::INFINITY } else { l.effort },
                },
                JointSpecKind::Continuous => JointLimits { lower: f64::NEG_INFINITY, upper: f64::INFINITY, ..given },
                _ => given,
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

    /// The model's description as URDF 1.2 (links, inertials, joints, axes and limits; no
    /// geometry). `Model::from_urdf_str(&m.to_urdf_string(), m.base())` gives back the same
    /// model, description included, except for what URDF cannot say: an inertial block that is
    /// all zeros comes back as no inertial, a fixed joint with all limits zero as unlimited, and
    /// position limits given to a continuous joint are dropped.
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
        out += &format!("    <axis xyz=\"{} {} {}\"/>\n", fmt(j.axis[0]), fmt(j.axis[1]), fmt(j.axis[2]));
        let l = &j.limits;
        if j.kind != JointSpecKind::Fixed || *l != JointLimits::unlimited() {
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
