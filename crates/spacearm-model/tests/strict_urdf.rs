//! Strict URDF reading (issue 13 item 1): numbers that do not parse completely, `<mimic>`,
//! missing `<limit>`s and missing required elements fail naming the element, the attribute and
//! the text; nothing is dropped or guessed. Untrusted text cannot use entities or a DTD.

use spacearm_model::urdf::{UrdfOptions, description_from_urdf_str, description_from_urdf_str_with};
use spacearm_model::{Base, ErrorKind, JointLimits, Model, ModelError};

/// A two-link robot whose link `arm` has `inertial` and whose joint `j` (of `kind`) has `body`.
fn robot(version: &str, inertial: &str, kind: &str, body: &str) -> String {
    format!(
        "<?xml version=\"1.0\"?>\n<robot name=\"r\"{version}>\n  <link name=\"base\"/>\n  <link name=\"arm\">{inertial}</link>\n  \
         <joint name=\"j\" type=\"{kind}\">\n    <parent link=\"base\"/>\n    <child link=\"arm\"/>\n    {body}\n  </joint>\n</robot>\n"
    )
}

const GOOD_INERTIAL: &str = "<inertial><origin xyz=\"0.1 0 0\" rpy=\"0 0 0\"/><mass value=\"2\"/>\
                             <inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.2\" iyz=\"0\" izz=\"0.2\"/></inertial>";
const LIMIT: &str = "<limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"2\"/>";

fn joint(body: &str) -> String {
    robot("", GOOD_INERTIAL, "revolute", body)
}
fn link(inertial: &str) -> String {
    robot("", inertial, "revolute", &format!("<axis xyz=\"0 0 1\"/>{LIMIT}"))
}

/// Expects a `UrdfValue` error at `at` for `attribute` quoting `text`.
fn expect_value(xml: &str, at: &str, attribute: &str, text: &str) {
    let err = Model::from_urdf_str(xml, Base::Fixed).expect_err(xml);
    assert!(matches!(&err, ModelError::UrdfValue { at: a, attribute: b, text: t, .. } if a == at && b == attribute && t == text), "{err:?}\nfor\n{xml}");
    let msg = err.to_string();
    assert!(msg.contains(at) && msg.contains(attribute) && msg.contains(text), "{msg}");
    assert_eq!(err.kind(), ErrorKind::Model);
}

/// Expects a `UrdfElement` error at `at` whose message contains every `words`.
fn expect_element(xml: &str, at: &str, words: &[&str]) -> ModelError {
    let err = Model::from_urdf_str(xml, Base::Fixed).expect_err(xml);
    assert!(matches!(&err, ModelError::UrdfElement { at: a, .. } if a == at), "{err:?}\nfor\n{xml}");
    let msg = err.to_string();
    for w in words {
        assert!(msg.contains(w), "'{w}' not in: {msg}");
    }
    err
}

#[test]
fn the_valid_base_documents_load() {
    let m = Model::from_urdf_str(&joint(&format!("<origin xyz=\"0.3 0.5 0.2\"/><axis xyz=\"0 0 1\"/>{LIMIT}")), Base::Fixed).unwrap();
    assert_eq!(m.nq(), 1);
    let d = m.description();
    assert_eq!(d.joints[0].origin.xyz, [0.3, 0.5, 0.2]);
    assert_eq!(d.joints[0].limits, JointLimits::new(-1.0, 1.0, 2.0, 10.0));
    assert_eq!(d.links[1].inertial.unwrap().inertia, [0.1, 0.0, 0.0, 0.2, 0.0, 0.2]);
}

#[test]
fn origin_with_a_bad_or_extra_token_is_an_error() {
    // urdf-rs read this as (0.3, 0.2, 0.7): "0,5" dropped, the fourth number taken.
    expect_value(&joint(&format!("<origin xyz=\"0.3 0,5 0.2 0.7\"/><axis xyz=\"0 0 1\"/>{LIMIT}")), "joint 'j' <origin>", "xyz", "0.3 0,5 0.2 0.7");
    expect_value(&joint(&format!("<origin xyz=\"0.3 0.5\"/><axis xyz=\"0 0 1\"/>{LIMIT}")), "joint 'j' <origin>", "xyz", "0.3 0.5");
    expect_value(&joint(&format!("<origin xyz=\"0 0 0\" rpy=\"0 0 0 0\"/><axis xyz=\"0 0 1\"/>{LIMIT}")), "joint 'j' <origin>", "rpy", "0 0 0 0");
    expect_value(
        &link("<inertial><origin xyz=\"0.1m 0 0\"/><mass value=\"2\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>"),
        "link 'arm' <inertial> <origin>",
        "xyz",
        "0.1m 0 0",
    );
}

#[test]
fn axis_with_junk_is_an_error() {
    // urdf-rs read this as (0, 0, 1).
    expect_value(&joint(&format!("<axis xyz=\"0 0 junk 1\"/>{LIMIT}")), "joint 'j' <axis>", "xyz", "0 0 junk 1");
    expect_value(&joint(&format!("<axis xyz=\"\"/>{LIMIT}")), "joint 'j' <axis>", "xyz", "");
    expect_element(&joint(&format!("<axis/>{LIMIT}")), "joint 'j' <axis>", &["xyz"]);
}

#[test]
fn mass_and_inertia_must_be_single_numbers() {
    let inertial = |mass: &str, ixy: &str| {
        format!("<inertial><mass value=\"{mass}\"/><inertia ixx=\"1\" ixy=\"{ixy}\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>")
    };
    expect_value(&link(&inertial("2 kg", "0")), "link 'arm' <inertial> <mass>", "value", "2 kg");
    expect_value(&link(&inertial("1,5", "0")), "link 'arm' <inertial> <mass>", "value", "1,5");
    expect_value(&link(&inertial("2", "0 0")), "link 'arm' <inertial> <inertia>", "ixy", "0 0");
    expect_value(&link(&inertial("2", "")), "link 'arm' <inertial> <inertia>", "ixy", "");
    // Missing pieces of <inertial> are errors too, not zeros.
    expect_element(&link("<inertial><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>"), "link 'arm' <inertial>", &["<mass>"]);
    expect_element(&link("<inertial><mass value=\"2\"/></inertial>"), "link 'arm' <inertial>", &["<inertia>"]);
    expect_element(
        &link("<inertial><mass/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>"),
        "link 'arm' <inertial> <mass>",
        &["value"],
    );
    expect_element(
        &link("<inertial><mass value=\"2\"/><inertia ixx=\"1\" ixy=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>"),
        "link 'arm' <inertial> <inertia>",
        &["ixz"],
    );
}

#[test]
fn limits_must_be_single_numbers() {
    expect_value(&joint("<axis xyz=\"0 0 1\"/><limit lower=\"-1 0\" upper=\"1\" effort=\"10\" velocity=\"2\"/>"), "joint 'j' <limit>", "lower", "-1 0");
    expect_value(&joint("<axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"10Nm\" velocity=\"2\"/>"), "joint 'j' <limit>", "effort", "10Nm");
    expect_value(&joint(&format!("<axis xyz=\"0 0 1\"/>{LIMIT}<dynamics damping=\"0,1\"/>")), "joint 'j' <dynamics>", "damping", "0,1");
}

#[test]
fn mimic_is_refused() {
    let xml = joint(&format!("<axis xyz=\"0 0 1\"/>{LIMIT}<mimic joint=\"other\" multiplier=\"2\"/>"));
    let err = expect_element(&xml, "joint 'j'", &[]);
    assert_eq!(err.to_string(), "URDF joint 'j' has <mimic> (coupled joints are not supported)");
}

#[test]
fn revolute_and_prismatic_joints_need_a_limit() {
    for kind in ["revolute", "prismatic"] {
        let xml = robot("", GOOD_INERTIAL, kind, "<axis xyz=\"0 0 1\"/>");
        // urdf-rs gave [0, 0] and effort 0 here.
        expect_element(&xml, "joint 'j'", &["no <limit>", kind, "allow_missing_limits"]);
        // Asked for explicitly: no limit at all.
        let d = description_from_urdf_str_with(&xml, &UrdfOptions::new().allow_missing_limits(true)).unwrap();
        assert_eq!(d.joints[0].limits, JointLimits::unlimited());
        let m = Model::from_urdf_str_with(&xml, Base::Fixed, &UrdfOptions::new().allow_missing_limits(true)).unwrap();
        assert_eq!(m.effort_limits(), vec![f64::INFINITY]);
    }
    // Continuous and fixed joints need none.
    for kind in ["continuous", "fixed"] {
        let d = description_from_urdf_str(&robot("", GOOD_INERTIAL, kind, "<axis xyz=\"0 0 1\"/>")).unwrap();
        assert_eq!(d.joints[0].limits, JointLimits::unlimited());
    }
}

#[test]
fn limit_attributes_follow_the_urdf_version() {
    // Before 1.2: effort and velocity are required, lower and upper default to 0.
    expect_element(&joint("<axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" velocity=\"2\"/>"), "joint 'j' <limit>", &["effort", "1.2"]);
    expect_element(&joint("<axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"2\"/>"), "joint 'j' <limit>", &["velocity"]);
    let d = description_from_urdf_str(&joint("<axis xyz=\"0 0 1\"/><limit effort=\"10\" velocity=\"2\"/>")).unwrap();
    assert_eq!(d.joints[0].limits, JointLimits::new(0.0, 0.0, 2.0, 10.0));
    let d = description_from_urdf_str_with(&joint("<axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\"/>"), &UrdfOptions::new().allow_missing_limits(true))
        .unwrap();
    assert_eq!(d.joints[0].limits, JointLimits::new(-1.0, 1.0, f64::INFINITY, f64::INFINITY));
    // 1.2: omitted means none.
    let d = description_from_urdf_str(&robot(" version=\"1.2\"", GOOD_INERTIAL, "revolute", "<axis xyz=\"0 0 1\"/><limit upper=\"1\"/>")).unwrap();
    assert_eq!(d.joints[0].limits, JointLimits::new(f64::NEG_INFINITY, 1.0, f64::INFINITY, f64::INFINITY));
    // An explicit zero effort is kept as written, in every version.
    let d = description_from_urdf_str(&robot("", GOOD_INERTIAL, "continuous", "<axis xyz=\"0 0 1\"/><limit effort=\"0\" velocity=\"0\"/>")).unwrap();
    assert_eq!(d.joints[0].limits, JointLimits::new(f64::NEG_INFINITY, f64::INFINITY, 0.0, 0.0));
}

#[test]
fn repeated_elements_are_errors() {
    expect_element(&joint(&format!("<origin xyz=\"1 0 0\"/><origin xyz=\"2 0 0\"/><axis xyz=\"0 0 1\"/>{LIMIT}")), "joint 'j'", &["more than one <origin>"]);
    expect_element(&joint(&format!("<axis xyz=\"0 0 1\"/><axis xyz=\"0 1 0\"/>{LIMIT}")), "joint 'j'", &["more than one <axis>"]);
    expect_element(&joint(&format!("<axis xyz=\"0 0 1\"/>{LIMIT}{LIMIT}")), "joint 'j'", &["more than one <limit>"]);
    expect_element(&link(&format!("{GOOD_INERTIAL}{GOOD_INERTIAL}")), "link 'arm'", &["more than one <inertial>"]);
}

#[test]
fn missing_names_types_and_links_are_errors() {
    let xml = "<robot name=\"r\"><link/></robot>";
    let err = Model::from_urdf_str(xml, Base::Fixed).unwrap_err();
    assert!(matches!(&err, ModelError::UrdfElement { at, .. } if at.contains("<link> at line 1")), "{err:?}");
    expect_element("<robot><link name=\"a\"/></robot>", "robot", &["name"]);
    expect_element(&robot("", GOOD_INERTIAL, "revolute", "").replace(" type=\"revolute\"", ""), "joint 'j'", &["type"]);
    expect_element(&joint(&format!("<axis xyz=\"0 0 1\"/>{LIMIT}")).replace("<child link=\"arm\"/>", "<child/>"), "joint 'j' <child>", &["link"]);
    expect_element(&joint(&format!("<axis xyz=\"0 0 1\"/>{LIMIT}")).replace("<parent link=\"base\"/>", ""), "joint 'j'", &["<parent>"]);
    expect_value(&robot(" version=\"2.0\"", GOOD_INERTIAL, "continuous", ""), "robot", "version", "2.0");
    expect_value(&robot(" version=\"1.x\"", GOOD_INERTIAL, "continuous", ""), "robot", "version", "1.x");
}

#[test]
fn quaternion_origins() {
    let q = "<origin quat_xyzw=\"0 0 0.7071067811865476 0.7071067811865476\"/><axis xyz=\"0 0 1\"/>";
    let d = description_from_urdf_str(&robot(" version=\"1.1\"", GOOD_INERTIAL, "continuous", q)).unwrap();
    let rpy = d.joints[0].origin.rpy;
    assert!(rpy[0].abs() < 1e-15 && rpy[1].abs() < 1e-15 && (rpy[2] - std::f64::consts::FRAC_PI_2).abs() < 1e-15, "{rpy:?}");
    // URDF 1.0 has no quat_xyzw: refused rather than ignored.
    expect_element(&robot("", GOOD_INERTIAL, "continuous", q), "joint 'j' <origin>", &["quat_xyzw", "1.1"]);
    expect_element(&robot(" version=\"1.2\"", GOOD_INERTIAL, "continuous", "<origin rpy=\"0 0 0\" quat_xyzw=\"0 0 0 1\"/>"), "joint 'j' <origin>", &["both"]);
    expect_value(&robot(" version=\"1.2\"", GOOD_INERTIAL, "continuous", "<origin quat_xyzw=\"0 0 0 2\"/>"), "joint 'j' <origin>", "quat_xyzw", "0 0 0 2");
    expect_value(&robot(" version=\"1.2\"", GOOD_INERTIAL, "continuous", "<origin quat_xyzw=\"0 0 1\"/>"), "joint 'j' <origin>", "quat_xyzw", "0 0 1");
}

#[test]
fn an_explicit_zero_inertial_is_kept() {
    let zero = "<inertial><mass value=\"0\"/><inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/></inertial>";
    let d = description_from_urdf_str(&link(zero)).unwrap();
    assert_eq!(d.links[1].inertial.unwrap().mass, 0.0);
    assert!(description_from_urdf_str(&link("")).unwrap().links[1].inertial.is_none());
}

#[test]
fn dtds_and_entities_are_refused() {
    let body = format!("<axis xyz=\"0 0 1\"/>{LIMIT}");
    for dtd in [
        "<!DOCTYPE robot [<!ENTITY secret SYSTEM \"file:///etc/passwd\">]>",
        "<!DOCTYPE robot [<!ENTITY a \"aaaaaaaaaa\"><!ENTITY b \"&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;\">]>",
        "<!DOCTYPE robot>",
    ] {
        let xml = joint(&body).replace("<robot name=\"r\">", &format!("{dtd}\n<robot name=\"&secret;\">")).replace("&secret;", "r");
        let err = Model::from_urdf_str(&xml, Base::Fixed).unwrap_err();
        assert!(matches!(&err, ModelError::UrdfParse(m) if m.contains("DTD")), "{err:?}");
    }
    // Without a DTD an unknown entity is just malformed XML; the predefined ones work.
    let xml = joint(&body).replace("name=\"r\"", "name=\"&secret;\"");
    assert!(matches!(Model::from_urdf_str(&xml, Base::Fixed), Err(ModelError::UrdfParse(_))));
    let xml = joint(&body).replace("name=\"r\"", "name=\"a &amp; b &#x41;\"");
    assert_eq!(Model::from_urdf_str(&xml, Base::Fixed).unwrap().name(), "a & b A");
}

#[test]
fn huge_bad_text_is_cut_in_the_message() {
    let long = "1 ".repeat(10_000);
    let err = Model::from_urdf_str(&joint(&format!("<origin xyz=\"{long}\"/><axis xyz=\"0 0 1\"/>{LIMIT}")), Base::Fixed).unwrap_err();
    assert!(matches!(&err, ModelError::UrdfValue { text, .. } if text.len() <= 80 && text.ends_with("...")), "{err:?}");
}

#[test]
fn oversized_text_is_refused_as_out_of_memory() {
    let pad = " ".repeat(spacearm_model::urdf::MAX_URDF_BYTES);
    let err = Model::from_urdf_str(&format!("{}{pad}", joint(LIMIT)), Base::Fixed).unwrap_err();
    assert!(matches!(err, ModelError::OutOfMemory { .. }), "{err:?}");
    assert_eq!(err.kind(), ErrorKind::OutOfMemory);
}

#[test]
fn shipped_models_still_load() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/models");
    for f in ["sat7.urdf", "jumping_leg.urdf"] {
        let m = Model::from_urdf_file(format!("{root}/{f}"), Base::Floating).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(m.nq() > 0);
    }
}

#[test]
fn namespaced_elements_are_not_urdf_elements() {
    // A xacro leftover is not a joint; a default namespace on <robot> is fine.
    let body = format!("<axis xyz=\"0 0 1\"/>{LIMIT}");
    let xml = joint(&body)
        .replace("<robot name=\"r\">", "<robot name=\"r\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\"><xacro:joint name=\"ghost\" type=\"banana\"/>");
    assert_eq!(Model::from_urdf_str(&xml, Base::Fixed).unwrap().nq(), 1);
    let xml = joint(&body).replace("<robot name=\"r\">", "<robot name=\"r\" xmlns=\"http://example.invalid/urdf\">");
    assert_eq!(Model::from_urdf_str(&xml, Base::Fixed).unwrap().nq(), 1);
}

#[test]
fn too_many_nodes_is_an_error() {
    let n = spacearm_model::urdf::MAX_XML_NODES as usize;
    let xml = format!("<robot name=\"r\"><link name=\"a\"/>{}</robot>", "<x/>".repeat(n));
    let err = Model::from_urdf_str(&xml, Base::Fixed).unwrap_err();
    assert!(matches!(&err, ModelError::UrdfParse(m) if m.contains("XML nodes")), "{err:?}");
}

#[test]
fn an_oversized_file_is_refused_before_it_is_read() {
    // A sparse file: no disk space, no read.
    let path = std::env::temp_dir().join(format!("spacearm_oversized_{}.urdf", std::process::id()));
    let f = std::fs::File::create(&path).unwrap();
    f.set_len(spacearm_model::urdf::MAX_URDF_BYTES as u64 + 1).unwrap();
    drop(f);
    let err = Model::from_urdf_file(&path, Base::Fixed).unwrap_err();
    std::fs::remove_file(&path).unwrap();
    assert!(matches!(err, ModelError::OutOfMemory { bytes, .. } if bytes == spacearm_model::urdf::MAX_URDF_BYTES as u128 + 1), "{err:?}");
    assert_eq!(err.kind(), ErrorKind::OutOfMemory);
}
