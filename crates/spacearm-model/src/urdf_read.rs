//! The strict URDF reader: a roxmltree DOM walked once, every attribute spacearm reads parsed
//! completely (the right count of numbers, nothing left over) or the load fails naming the
//! element, the attribute and the text. urdf-rs was replaced because it drops tokens it cannot
//! parse, drops `<mimic>`, cannot tell a missing `<limit>` from a zero one, and its
//! re-serialize-then-deserialize pipeline is superlinear in the number of links.
//!
//! Untrusted text: no DTD (so no entities beyond the five predefined ones and no external
//! entity, no file is ever opened), nesting at most [`crate::urdf::MAX_XML_DEPTH`], at most
//! [`MAX_URDF_BYTES`] of text and [`MAX_XML_NODES`] nodes, geometry never read.

use nalgebra::{Quaternion, UnitQuaternion};
use roxmltree::{Document, Node, ParsingOptions};

use crate::description::{InertialSpec, JointLimits, JointSpec, JointSpecKind, LinkSpec, ModelDescription, Placement};
use crate::error::ModelError;
use crate::urdf::{MAX_URDF_BYTES, MAX_XML_NODES, UrdfOptions};

/// URDF `version` as (major, minor); absent means 1.0 (as in urdfdom).
type Version = (u32, u32);

/// Where in the document: `"joint 'j1'"`, `"link 'l2' <inertial> <mass>"`, ...
struct At<'a> {
    doc: &'a Document<'a>,
    path: String,
}

impl At<'_> {
    fn child(&self, tag: &str) -> At<'_> {
        At { doc: self.doc, path: format!("{} <{tag}>", self.path) }
    }
    fn element(&self, message: impl Into<String>) -> ModelError {
        ModelError::UrdfElement { at: self.path.clone(), message: message.into() }
    }
    fn value(&self, attribute: &str, text: &str, expected: &'static str) -> ModelError {
        // Keep messages readable when the bad text is huge.
        let mut text = text.to_owned();
        if text.len() > 80 {
            let mut cut = 77;
            while !text.is_char_boundary(cut) {
                cut -= 1;
            }
            text.truncate(cut);
            text += "...";
        }
        ModelError::UrdfValue { at: self.path.clone(), attribute: attribute.into(), text, expected }
    }
    fn line(&self, node: Node<'_, '_>) -> u32 {
        self.doc.text_pos_at(node.range().start).row
    }
}

/// Whether `c` is a URDF element: in no namespace or in the `<robot>`'s (default) one, so that
/// `<xacro:...>` or vendor-prefixed elements are never taken for URDF ones.
fn is_urdf_element(c: &Node<'_, '_>) -> bool {
    c.is_element() && c.tag_name().namespace() == c.document().root_element().tag_name().namespace()
}

fn elements<'a, 'i>(node: Node<'a, 'i>, tag: &'static str) -> impl Iterator<Item = Node<'a, 'i>> {
    node.children().filter(move |c| is_urdf_element(c) && c.tag_name().name() == tag)
}

/// The one `<tag>` child of `node`, if any; two are an error (which one would count?).
fn at_most_one<'a, 'i>(node: Node<'a, 'i>, tag: &'static str, at: &At<'_>) -> Result<Option<Node<'a, 'i>>, ModelError> {
    let mut it = elements(node, tag);
    match (it.next(), it.next()) {
        (Some(first), Some(second)) => Err(at.element(format!("has more than one <{tag}> (line {} and line {})", at.line(first), at.line(second)))),
        (first, _) => Ok(first),
    }
}

fn required<'a, 'i>(node: Node<'a, 'i>, tag: &'static str, at: &At<'_>) -> Result<Node<'a, 'i>, ModelError> {
    at_most_one(node, tag, at)?.ok_or_else(|| at.element(format!("has no <{tag}>")))
}

/// `N` numbers separated by whitespace, all of them read and nothing else in the text. NaN and
/// infinities parse here and are rejected, naming the field, by validation.
fn numbers<const N: usize>(node: Node<'_, '_>, attribute: &str, at: &At<'_>, expected: &'static str) -> Result<Option<[f64; N]>, ModelError> {
    let Some(text) = node.attribute(attribute) else { return Ok(None) };
    let mut out = [0.0; N];
    let mut tokens = text.split_ascii_whitespace();
    for slot in &mut out {
        *slot = tokens.next().and_then(|t| t.parse::<f64>().ok()).ok_or_else(|| at.value(attribute, text, expected))?;
    }
    if tokens.next().is_some() {
        return Err(at.value(attribute, text, expected));
    }
    Ok(Some(out))
}

fn number(node: Node<'_, '_>, attribute: &str, at: &At<'_>) -> Result<Option<f64>, ModelError> {
    Ok(numbers::<1>(node, attribute, at, "a number")?.map(|[x]| x))
}

fn name<'a>(node: Node<'a, '_>, what: &str, at: &At<'_>) -> Result<&'a str, ModelError> {
    node.attribute("name")
        .ok_or_else(|| ModelError::UrdfElement { at: format!("a <{what}> at line {}", at.line(node)), message: "has no name attribute".into() })
}

/// `<origin xyz rpy>` (or `quat_xyzw` from URDF 1.1 on); absent attributes are zero.
fn placement(origin: Option<Node<'_, '_>>, version: Version, at: &At<'_>) -> Result<Placement, ModelError> {
    let Some(o) = origin else { return Ok(Placement::identity()) };
    let at = at.child("origin");
    let xyz = numbers::<3>(o, "xyz", &at, "3 numbers (x y z, m)")?.unwrap_or([0.0; 3]);
    let rpy = numbers::<3>(o, "rpy", &at, "3 numbers (roll pitch yaw, rad)")?;
    let Some(text) = o.attribute("quat_xyzw") else { return Ok(Placement { xyz, rpy: rpy.unwrap_or([0.0; 3]) }) };
    if version < (1, 1) {
        return Err(at.element("has quat_xyzw, which needs <robot version=\"1.1\"> or later"));
    }
    if rpy.is_some() {
        return Err(at.element("has both rpy and quat_xyzw; give one"));
    }
    let [x, y, z, w] = numbers::<4>(o, "quat_xyzw", &at, "4 numbers (x y z w)")?.unwrap_or_default();
    let q = Quaternion::new(w, x, y, z);
    // Rounded CAD output is normalized; anything further from unit norm is a mistake.
    let off = (q.norm() - 1.0).abs();
    if off.is_nan() || off > 1e-6 {
        return Err(at.value("quat_xyzw", text, "a unit quaternion (norm within 1e-6 of 1)"));
    }
    let (r, p, y) = UnitQuaternion::from_quaternion(q).euler_angles();
    Ok(Placement { xyz, rpy: [r, p, y] })
}

fn link(node: Node<'_, '_>, version: Version, doc: &Document<'_>) -> Result<LinkSpec, ModelError> {
    let at = At { doc, path: String::new() };
    let name = name(node, "link", &at)?;
    let at = At { doc, path: format!("link '{name}'") };
    let Some(i) = at_most_one(node, "inertial", &at)? else { return Ok(LinkSpec::new(name)) };
    let at = at.child("inertial");
    let origin = placement(at_most_one(i, "origin", &at)?, version, &at)?;
    let mass_node = required(i, "mass", &at)?;
    let mass_at = at.child("mass");
    let mass = number(mass_node, "value", &mass_at)?.ok_or_else(|| mass_at.element("has no value attribute"))?;
    let inertia_node = required(i, "inertia", &at)?;
    let inertia_at = at.child("inertia");
    let mut inertia = [0.0; 6];
    for (slot, attr) in inertia.iter_mut().zip(["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]) {
        *slot = number(inertia_node, attr, &inertia_at)?.ok_or_else(|| inertia_at.element(format!("has no {attr} attribute")))?;
    }
    Ok(LinkSpec { name: name.into(), inertial: Some(InertialSpec { origin, mass, inertia }) })
}

fn kind(text: &str) -> Option<JointSpecKind> {
    Some(match text {
        "revolute" => JointSpecKind::Revolute,
        "continuous" => JointSpecKind::Continuous,
        "prismatic" => JointSpecKind::Prismatic,
        "fixed" => JointSpecKind::Fixed,
        "floating" => JointSpecKind::Floating,
        "planar" => JointSpecKind::Planar,
        "spherical" => JointSpecKind::Spherical,
        _ => return None,
    })
}

/// `<limit>`. URDF < 1.2 requires `effort` and `velocity` and defaults `lower`, `upper` to 0;
/// URDF 1.2 reads an omitted attribute as "no limit". Revolute and prismatic joints need a
/// `<limit>` (the URDF specification, urdfdom) unless `allow_missing_limits`.
fn limits(joint: Node<'_, '_>, k: JointSpecKind, version: Version, opts: &UrdfOptions, at: &At<'_>) -> Result<JointLimits, ModelError> {
    let moving_with_range = matches!(k, JointSpecKind::Revolute | JointSpecKind::Prismatic);
    let Some(l) = at_most_one(joint, "limit", at)? else {
        if moving_with_range && !opts.allow_missing_limits {
            return Err(at.element(format!(
                "({}) has no <limit>; URDF requires one on revolute and prismatic joints (give lower, upper, effort and velocity, \
                 or load with UrdfOptions::allow_missing_limits to read it as unlimited)",
                k.as_str()
            )));
        }
        return Ok(JointLimits::unlimited());
    };
    let at = at.child("limit");
    let v1_2 = version >= (1, 2);
    let lower = number(l, "lower", &at)?.unwrap_or(if v1_2 { f64::NEG_INFINITY } else { 0.0 });
    let upper = number(l, "upper", &at)?.unwrap_or(if v1_2 { f64::INFINITY } else { 0.0 });
    let rate = |attr: &'static str| -> Result<f64, ModelError> {
        match number(l, attr, &at)? {
            Some(v) => Ok(v),
            None if v1_2 || opts.allow_missing_limits => Ok(f64::INFINITY),
            None => Err(at.element(format!(
                "has no {attr} attribute (required before URDF 1.2; with <robot version=\"1.2\"> or \
                 UrdfOptions::allow_missing_limits an omitted limit means none)"
            ))),
        }
    };
    let (effort, velocity) = (rate("effort")?, rate("velocity")?);
    // Position limits mean nothing on a continuous joint (urdfdom ignores them too).
    let (lower, upper) = if k == JointSpecKind::Continuous { (f64::NEG_INFINITY, f64::INFINITY) } else { (lower, upper) };
    Ok(JointLimits { lower, upper, velocity, effort })
}

/// Numbers spacearm does not use are still checked, so a typo there is not silently accepted.
fn check_unused_numbers(joint: Node<'_, '_>, at: &At<'_>) -> Result<(), ModelError> {
    for (tag, attrs) in [
        ("dynamics", &["damping", "friction"][..]),
        ("calibration", &["rising", "falling", "reference_position"][..]),
        ("safety_controller", &["soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity"][..]),
    ] {
        if let Some(n) = at_most_one(joint, tag, at)? {
            for a in attrs {
                number(n, a, &at.child(tag))?;
            }
        }
    }
    Ok(())
}

fn joint(node: Node<'_, '_>, version: Version, opts: &UrdfOptions, doc: &Document<'_>) -> Result<JointSpec, ModelError> {
    let at = At { doc, path: String::new() };
    let name = name(node, "joint", &at)?;
    let at = At { doc, path: format!("joint '{name}'") };
    if at_most_one(node, "mimic", &at)?.is_some() {
        return Err(at.element("has <mimic> (coupled joints are not supported)"));
    }
    let type_text = node.attribute("type").ok_or_else(|| at.element("has no type attribute"))?;
    let k = kind(type_text)
        .ok_or_else(|| at.value("type", type_text, "a URDF joint type (revolute, continuous, prismatic, fixed, floating, planar, spherical)"))?;
    let link_of = |tag: &'static str| -> Result<String, ModelError> {
        let n = required(node, tag, &at)?;
        n.attribute("link").map(str::to_owned).ok_or_else(|| at.child(tag).element("has no link attribute"))
    };
    let (parent, child) = (link_of("parent")?, link_of("child")?);
    let origin = placement(at_most_one(node, "origin", &at)?, version, &at)?;
    let axis = match at_most_one(node, "axis", &at)? {
        None => [1.0, 0.0, 0.0],
        Some(a) => {
            let axis_at = at.child("axis");
            numbers::<3>(a, "xyz", &axis_at, "3 numbers (x y z)")?.ok_or_else(|| axis_at.element("has no xyz attribute"))?
        }
    };
    let limits = limits(node, k, version, opts, &at)?;
    check_unused_numbers(node, &at)?;
    Ok(JointSpec { name: name.into(), kind: k, parent, child, origin, axis, limits })
}

fn version(robot: Node<'_, '_>, at: &At<'_>) -> Result<Version, ModelError> {
    let Some(text) = robot.attribute("version") else { return Ok((1, 0)) };
    let bad = || at.value("version", text, "a URDF version 1.x (e.g. \"1.0\", \"1.2\")");
    let (major, minor) = text.trim().split_once('.').ok_or_else(bad)?;
    let (major, minor) = (major.parse::<u32>().map_err(|_| bad())?, minor.parse::<u32>().map_err(|_| bad())?);
    if major != 1 {
        return Err(bad());
    }
    Ok((major, minor))
}

/// The description held by URDF text (see [`crate::urdf::description_from_urdf_str_with`]).
pub(crate) fn read(xml: &str, opts: &UrdfOptions) -> Result<ModelDescription, ModelError> {
    if xml.len() > MAX_URDF_BYTES {
        return Err(ModelError::OutOfMemory { what: "URDF text (limit spacearm_model::urdf::MAX_URDF_BYTES)", bytes: xml.len() as u128 });
    }
    crate::urdf::check_nesting(xml)?;
    let doc = Document::parse_with_options(xml, ParsingOptions { allow_dtd: false, nodes_limit: MAX_XML_NODES, entity_resolver: None })
        .map_err(|e| ModelError::UrdfParse(xml_error(&e)))?;
    let robot = doc.root_element();
    if robot.tag_name().name() != "robot" {
        return Err(ModelError::UrdfParse(format!("the root element is <{}>, not <robot>", robot.tag_name().name())));
    }
    let top = At { doc: &doc, path: "robot".into() };
    let robot_name = robot.attribute("name").ok_or_else(|| top.element("has no name attribute"))?;
    let version = version(robot, &top)?;
    let mut d = ModelDescription::new(robot_name);
    for c in robot.children().filter(is_urdf_element) {
        match c.tag_name().name() {
            "link" => d.links.push(link(c, version, &doc)?),
            "joint" => d.joints.push(joint(c, version, opts, &doc)?),
            // material, gazebo, transmission, ...: nothing spacearm uses.
            _ => {}
        }
    }
    Ok(d)
}

fn xml_error(e: &roxmltree::Error) -> String {
    match e {
        roxmltree::Error::DtdDetected => {
            "the document has a DTD (<!DOCTYPE ...>); URDF needs none, and spacearm refuses DTDs so that no entity can be expanded or fetched".into()
        }
        roxmltree::Error::NodesLimitReached => format!("the document has more than {MAX_XML_NODES} XML nodes (spacearm_model::urdf::MAX_XML_NODES)"),
        _ => format!("not well-formed XML: {e}"),
    }
}
