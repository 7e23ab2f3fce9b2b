//! URDF import and export. Import is strict (`urdf_read`): every number spacearm reads must
//! parse completely, required elements must be there, `<mimic>` is refused, and every value is
//! then validated by [`Model::from_description`]. Geometry is ignored: mesh `package://` paths
//! are never expanded or opened, and no file other than the one passed to
//! [`Model::from_urdf_file`] is ever read.
//!
//! Limits on untrusted text: [`MAX_URDF_BYTES`], [`MAX_XML_NODES`], [`MAX_XML_DEPTH`]; DTDs (and
//! with them every entity but the five predefined ones) are refused.

use std::path::Path;

use crate::description::{JointLimits, JointSpecKind, ModelDescription, Placement};
use crate::error::ModelError;
use crate::model::{Base, Model};

/// Options of the URDF reader ([`description_from_urdf_str_with`], [`Model::from_urdf_str_with`],
/// [`Model::from_urdf_file_with`]). The default is the strict reading of the URDF specification.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub struct UrdfOptions {
    /// Read a revolute or prismatic joint without `<limit>`, and a `<limit>` without `effort` or
    /// `velocity` before URDF 1.2, as "no limit" (infinite) instead of failing.
    pub allow_missing_limits: bool,
}

impl UrdfOptions {
    /// The strict default.
    pub fn new() -> Self {
        Self::default()
    }
    /// Sets [`UrdfOptions::allow_missing_limits`] (builder style).
    pub fn allow_missing_limits(mut self, allow: bool) -> Self {
        self.allow_missing_limits = allow;
        self
    }
}

/// Largest URDF text accepted, bytes (64 MiB: a 16,000-joint arm is about 8 MB). Larger text is
/// refused with [`ModelError::OutOfMemory`] before anything is allocated for it.
pub const MAX_URDF_BYTES: usize = 64 << 20;

/// Most XML nodes (elements, text, comments) accepted in one document.
pub const MAX_XML_NODES: u32 = 4_000_000;

/// Deepest element nesting accepted. A URDF needs about five levels; the XML layers below
/// urdf-rs recurse once per level, so a hostile document could otherwise overflow the stack
/// (an abort, not a catchable panic).
pub const MAX_XML_DEPTH: usize = 64;

/// Rejects documents nested deeper than [`MAX_XML_DEPTH`] with one linear scan. Anything it
/// cannot make sense of is left for the real parser to report.
pub(crate) fn check_nesting(xml: &str) -> Result<(), ModelError> {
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

/// The description held by a URDF document, read strictly ([`UrdfOptions::default`]).
///
/// Strictness: every number read (origin `xyz`/`rpy`/`quat_xyzw`, axis `xyz`, mass `value`,
/// `ixx`..`izz`, limit `lower`/`upper`/`effort`/`velocity`, dynamics, calibration and safety
/// controller numbers) must be exactly the right count of numbers, or the load fails naming the
/// element, the attribute and the text ([`ModelError::UrdfValue`]); `<inertial>` needs `<mass>`
/// and all six `<inertia>` moments; repeated `<origin>`, `<axis>`, `<limit>`, ... are errors;
/// `<mimic>` is refused ([`ModelError::UrdfElement`]).
///
/// Limits: a revolute or prismatic joint needs a `<limit>` (see
/// [`UrdfOptions::allow_missing_limits`]). Before URDF 1.2 `effort` and `velocity` are required
/// in it and `lower`, `upper` default to 0 (the specification); from URDF 1.2 on an omitted one
/// means "no limit" (infinite). Position limits of a continuous joint are ignored (infinite).
/// Fixed and continuous joints without `<limit>` have none.
pub fn description_from_urdf_str(xml: &str) -> Result<ModelDescription, ModelError> {
    description_from_urdf_str_with(xml, &UrdfOptions::default())
}

/// [`description_from_urdf_str`] with options.
pub fn description_from_urdf_str_with(xml: &str, options: &UrdfOptions) -> Result<ModelDescription, ModelError> {
    crate::urdf_read::read(xml, options)
}

impl Model {
    /// A model from URDF text, read strictly (see [`description_from_urdf_str`]).
    pub fn from_urdf_str(xml: &str, base: Base) -> Result<Model, ModelError> {
        Model::from_urdf_str_with(xml, base, &UrdfOptions::default())
    }

    /// [`Model::from_urdf_str`] with options.
    pub fn from_urdf_str_with(xml: &str, base: Base, options: &UrdfOptions) -> Result<Model, ModelError> {
        Model::from_description(description_from_urdf_str_with(xml, options)?, base)
    }

    /// A model from a URDF file, read strictly (see [`description_from_urdf_str`]).
    pub fn from_urdf_file(path: impl AsRef<Path>, base: Base) -> Result<Model, ModelError> {
        Model::from_urdf_file_with(path, base, &UrdfOptions::default())
    }

    /// [`Model::from_urdf_file`] with options. A file larger than [`MAX_URDF_BYTES`] is refused
    /// before it is read.
    pub fn from_urdf_file_with(path: impl AsRef<Path>, base: Base, options: &UrdfOptions) -> Result<Model, ModelError> {
        let path = path.as_ref();
        let io = |e: std::io::Error| ModelError::Io { path: path.display().to_string(), message: e.to_string() };
        let len = std::fs::metadata(path).map_err(io)?.len();
        if len > MAX_URDF_BYTES as u64 {
            return Err(ModelError::OutOfMemory { what: "URDF file (limit spacearm_model::urdf::MAX_URDF_BYTES)", bytes: len.into() });
        }
        let xml = std::fs::read_to_string(path).map_err(io)?;
        Model::from_urdf_str_with(&xml, base, options)
    }

    /// The model's description as URDF 1.2 (links, inertials, joints, axes and limits; no
    /// geometry). `Model::from_urdf_str(&m.to_urdf_string(), m.base())` gives back the same
    /// model, description included, except for what URDF cannot say: position limits given to
    /// a continuous joint are dropped.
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
    // Tabs and line breaks too: XML attribute-value normalization would turn them into spaces.
    s.replace('&', "&amp;").replace('"', "&quot;").replace('<', "&lt;").replace('>', "&gt;").replace('\t', "&#9;").replace('\n', "&#10;").replace('\r', "&#13;")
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
