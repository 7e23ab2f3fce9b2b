//! A corpus of broken URDFs (tests/data/broken/*.urdf): each must fail with its own
//! `ModelError` variant and a message naming the element at fault. Also: files that look odd
//! but are valid, a missing file, and truncated documents that must never panic.

mod common;

use std::collections::BTreeSet;

use common::data;
use spacearm_model::{Base, Model, ModelError};

fn load(file: &str) -> Result<Model, ModelError> {
    Model::from_urdf_file(data(&format!("broken/{file}")), Base::Floating)
}

/// Loads `file`, expects an error for which `check` holds, and a message naming every `names`.
fn expect(file: &str, check: impl Fn(&ModelError) -> bool, names: &[&str]) {
    let err = match load(file) {
        Ok(_) => panic!("{file}: loaded, but it is broken"),
        Err(e) => e,
    };
    assert!(check(&err), "{file}: wrong error variant: {err:?}");
    let msg = err.to_string();
    for n in names {
        assert!(msg.contains(n), "{file}: message does not name '{n}': {msg}");
    }
}

#[test]
fn non_finite_numbers_name_the_element_and_field() {
    let nf = |element: &'static str, name: &'static str, field: &'static str, nan: bool| {
        move |e: &ModelError| {
            matches!(e, ModelError::NonFinite { element: el, name: n, field: f, value }
                if *el == element && n == name && *f == field && (if nan { value.is_nan() } else { value.is_infinite() }))
        }
    };
    expect("nan_joint_origin.urdf", nf("joint", "j_nan_origin", "origin y", true), &["j_nan_origin", "origin y"]);
    expect("inf_joint_origin.urdf", nf("joint", "j_inf_origin", "origin yaw", false), &["j_inf_origin", "origin yaw"]);
    expect("nan_inertial_origin.urdf", nf("link", "l_nan_com", "origin y", true), &["l_nan_com"]);
    expect("inf_inertial_origin.urdf", nf("link", "l_inf_com_rpy", "origin roll", false), &["l_inf_com_rpy"]);
    expect("nan_axis.urdf", nf("joint", "j_nan_axis", "axis y", true), &["j_nan_axis", "axis"]);
    expect("inf_axis.urdf", nf("joint", "j_inf_axis", "axis x", false), &["j_inf_axis", "axis"]);
    expect("nan_mass.urdf", nf("link", "l_nan_mass", "mass", true), &["l_nan_mass", "mass"]);
    expect("inf_mass.urdf", nf("link", "l_inf_mass", "mass", false), &["l_inf_mass", "mass"]);
    expect("nan_inertia.urdf", nf("link", "l_nan_inertia", "iyy", true), &["l_nan_inertia", "iyy"]);
    expect("inf_inertia.urdf", nf("link", "l_inf_inertia", "ixy", false), &["l_inf_inertia", "ixy"]);
    expect("nan_limit.urdf", nf("joint", "j_nan_limit", "lower limit", true), &["j_nan_limit", "lower"]);
}

#[test]
fn non_physical_inertias() {
    expect("negative_mass.urdf", |e| matches!(e, ModelError::NegativeMass { link, mass } if link == "l_negative_mass" && *mass == -2.5), &["l_negative_mass"]);
    expect("massless_with_inertia.urdf", |e| matches!(e, ModelError::InertiaWithoutMass { link } if link == "l_massless_inertia"), &["l_massless_inertia"]);
    // [[1, 2, 0], [2, 1, 0], [0, 0, 1]]: every diagonal entry positive, eigenvalues -1, 1, 3.
    expect(
        "inertia_not_psd.urdf",
        |e| {
            matches!(e, ModelError::InertiaNotPositive { link, moments } if link == "l_not_psd"
            && (moments[0] + 1.0).abs() < 1e-12 && (moments[1] - 1.0).abs() < 1e-12 && (moments[2] - 3.0).abs() < 1e-12)
        },
        &["l_not_psd"],
    );
    expect("inertia_negative_moment.urdf", |e| matches!(e, ModelError::InertiaNotPositive { link, .. } if link == "l_negative_moment"), &["l_negative_moment"]);
    expect(
        "inertia_triangle.urdf",
        |e| matches!(e, ModelError::InertiaTriangle { link, moments } if link == "l_triangle" && *moments == [1.0, 1.0, 3.0]),
        &["l_triangle", "triangle"],
    );
}

#[test]
fn bad_axes() {
    expect("zero_axis.urdf", |e| matches!(e, ModelError::ZeroAxis { joint } if joint == "j_zero_axis"), &["j_zero_axis"]);
    expect(
        "non_unit_axis.urdf",
        |e| matches!(e, ModelError::NonUnitAxis { joint, axis, norm } if joint == "j_long_axis" && *axis == [0.0, 0.0, 2.0] && *norm == 2.0),
        &["j_long_axis"],
    );
    expect("non_unit_axis_just_outside.urdf", |e| matches!(e, ModelError::NonUnitAxis { joint, .. } if joint == "j_almost_axis"), &["j_almost_axis"]);
}

#[test]
fn near_unit_axis_is_accepted_and_normalized() {
    let m = Model::from_urdf_file(data("near_unit_axis.urdf"), Base::Fixed).unwrap();
    let long = &m.bodies()[m.joint_index("j_long").unwrap()].joint;
    let short = &m.bodies()[m.joint_index("j_short").unwrap()].joint;
    assert!((long.axis.norm() - 1.0).abs() < 1e-15);
    assert!((short.axis.norm() - 1.0).abs() < 1e-15);
    assert!((long.axis.into_inner() - nalgebra::Vector3::z()).norm() < 1e-15);
    assert!((short.axis.into_inner() - nalgebra::Vector3::new(0.6, 0.8, 0.0)).norm() < 1e-15);
    // The description keeps what the user wrote.
    assert_eq!(m.description().joints[0].axis, [0.0, 0.0, 1.0000000005]);
}

#[test]
fn missing_and_duplicate_names() {
    expect(
        "missing_parent.urdf",
        |e| matches!(e, ModelError::MissingLink { joint, role, link } if joint == "j_missing_parent" && *role == "parent" && link == "no_such_parent"),
        &["j_missing_parent", "no_such_parent", "parent"],
    );
    expect(
        "missing_child.urdf",
        |e| matches!(e, ModelError::MissingLink { joint, role, link } if joint == "j_missing_child" && *role == "child" && link == "no_such_child"),
        &["j_missing_child", "no_such_child", "child"],
    );
    expect("duplicate_link.urdf", |e| matches!(e, ModelError::DuplicateLink(l) if l == "twin_link"), &["twin_link"]);
    expect("duplicate_joint.urdf", |e| matches!(e, ModelError::DuplicateJoint(j) if j == "twin_joint"), &["twin_joint"]);
}

#[test]
fn bad_topology() {
    expect("two_roots.urdf", |e| matches!(e, ModelError::MultipleRoots(r) if *r == ["root_one", "root_two"]), &["root_one", "root_two"]);
    let set = |v: &[String]| v.iter().cloned().collect::<BTreeSet<_>>();
    let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<BTreeSet<_>>();
    expect("cycle_two.urdf", |e| matches!(e, ModelError::Cycle(c) if c.len() == 2 && set(c) == names(&["cyc_a", "cyc_b"])), &["cyc_a", "cyc_b"]);
    // Only the cycle's links are named, not the valid tree next to it.
    expect(
        "cycle_three_with_root.urdf",
        |e| matches!(e, ModelError::Cycle(c) if c.len() == 3 && set(c) == names(&["cyc_p", "cyc_q", "cyc_r"])),
        &["cyc_p", "cyc_q", "cyc_r"],
    );
    expect("self_loop.urdf", |e| matches!(e, ModelError::Cycle(c) if *c == ["self_loop"]), &["self_loop"]);
    expect(
        "two_parents.urdf",
        |e| matches!(e, ModelError::MultipleParents { link, joints } if link == "orphan_twice" && *joints == ["j_first", "j_second"]),
        &["orphan_twice", "j_first", "j_second"],
    );
}

#[test]
fn unsupported_joint_types() {
    for (file, joint, kind) in
        [("floating_joint.urdf", "j_floating", "floating"), ("planar_joint.urdf", "j_planar", "planar"), ("spherical_joint.urdf", "j_spherical", "spherical")]
    {
        expect(file, |e| matches!(e, ModelError::UnsupportedJoint { joint: j, kind: k } if j == joint && k == kind), &[joint, kind]);
    }
    // Not a URDF joint type at all: the reader rejects it, naming the joint and the text.
    expect(
        "unknown_joint_type.urdf",
        |e| matches!(e, ModelError::UrdfValue { attribute, text, .. } if attribute == "type" && text == "banana"),
        &["j_banana", "banana"],
    );
}

#[test]
fn bad_limits() {
    expect(
        "limit_order.urdf",
        |e| matches!(e, ModelError::LimitOrder { joint, lower, upper } if joint == "j_limit_order" && *lower == 1.5 && *upper == -0.5),
        &["j_limit_order"],
    );
    expect(
        "negative_effort.urdf",
        |e| matches!(e, ModelError::NegativeLimit { joint, field, value } if joint == "j_negative_effort" && *field == "effort" && *value == -5.0),
        &["j_negative_effort", "effort"],
    );
    expect(
        "negative_effort_continuous.urdf",
        |e| matches!(e, ModelError::NegativeLimit { joint, field, value } if joint == "j_negative_effort_continuous" && *field == "effort" && *value == -5.0),
        &["j_negative_effort_continuous", "effort"],
    );
    expect(
        "negative_velocity.urdf",
        |e| matches!(e, ModelError::NegativeLimit { joint, field, .. } if joint == "j_negative_velocity" && *field == "velocity"),
        &["j_negative_velocity", "velocity"],
    );
    // URDF 1.2 documents: the same checks, the same variants.
    expect("limit_order_v1_2.urdf", |e| matches!(e, ModelError::LimitOrder { joint, .. } if joint == "j_limit_order"), &["j_limit_order"]);
    expect(
        "negative_effort_v1_2.urdf",
        |e| matches!(e, ModelError::NegativeLimit { joint, field, .. } if joint == "j_negative_effort" && *field == "effort"),
        &["j_negative_effort", "effort"],
    );
}

#[test]
fn unreadable_documents() {
    expect("malformed_xml.urdf", |e| matches!(e, ModelError::UrdfParse(_)), &[]);
    expect("empty.urdf", |e| matches!(e, ModelError::UrdfParse(_)), &[]);
    let missing = data("broken/no_such_file.urdf");
    let err = Model::from_urdf_file(&missing, Base::Fixed).unwrap_err();
    assert!(matches!(&err, ModelError::Io { path, .. } if path.ends_with("no_such_file.urdf")), "{err:?}");
    assert!(err.to_string().contains("no_such_file.urdf"));
}

#[test]
fn every_broken_file_is_exercised_and_fails() {
    // A file added to the corpus must fail to load (and should get its own assertion above).
    let dir = data("broken");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "urdf") {
            n += 1;
            assert!(Model::from_urdf_file(&path, Base::Fixed).is_err(), "{} loaded", path.display());
        }
    }
    assert!(n >= 39, "only {n} broken files");
}

#[test]
fn missing_meshes_are_never_opened() {
    let m = Model::from_urdf_file(data("mesh_package.urdf"), Base::Fixed).unwrap();
    assert_eq!(m.nq(), 1);
    assert_eq!(m.total_mass(), 4.0);
    let urdf = m.to_urdf_string();
    assert!(!urdf.contains("package://"), "geometry is not exported");
}

const VALID: &str = r#"<?xml version="1.0"?>
<robot name="truncate_me" version="1.2">
  <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
  <link name="base">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0.1 0.2 0.3"/>
      <mass value="10"/>
      <inertia ixx="1" ixy="0.01" ixz="0" iyy="1.2" iyz="0" izz="0.9"/>
    </inertial>
    <visual><geometry><mesh filename="package://p/m.stl"/></geometry></visual>
  </link>
  <link name="l1">
    <inertial>
      <origin xyz="0.5 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/>
    </inertial>
  </link>
  <link name="l2"/>
  <link name="tool"/>
  <!-- a comment -->
  <joint name="j1" type="revolute">
    <origin xyz="0 0 0.2" rpy="0 0 1.5707963267948966"/>
    <parent link="base"/>
    <child link="l1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/>
    <dynamics damping="0.1"/>
  </joint>
  <joint name="j2" type="continuous">
    <origin xyz="1 0 0" quat_xyzw="0 0 0.7071067811865476 0.7071067811865476"/>
    <parent link="l1"/>
    <child link="l2"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="j3" type="fixed">
    <origin xyz="0.3 0 0"/>
    <parent link="l2"/>
    <child link="tool"/>
  </joint>
</robot>
"#;

#[test]
fn truncated_documents_never_panic() {
    let full = Model::from_urdf_str(VALID, Base::Floating).unwrap();
    assert_eq!(full.nq(), 2);
    let mut ok = 0;
    for cut in 0..VALID.len() {
        if VALID.is_char_boundary(cut) {
            // Err is fine; a panic fails the test.
            if Model::from_urdf_str(&VALID[..cut], Base::Floating).is_ok() {
                ok += 1;
            }
        }
    }
    // Only cuts after the closing </robot> (trailing newline) can still parse.
    assert!(ok <= 1, "{ok} truncated documents loaded");
}

#[test]
fn mangled_documents_never_panic() {
    // Every byte replaced by a few troublesome ones, at every 3rd offset.
    let bytes = VALID.as_bytes();
    for i in (0..bytes.len()).step_by(3) {
        for b in [b'<', b'>', b'"', b'/', b'&', b' ', b'x', b'-'] {
            let mut v = bytes.to_vec();
            v[i] = b;
            if let Ok(s) = std::str::from_utf8(&v) {
                let _ = Model::from_urdf_str(s, Base::Fixed);
            }
        }
    }
}

#[test]
fn deeply_nested_xml_is_an_error_not_a_crash() {
    let depth = 100_000;
    let xml = format!("<robot name=\"deep\">{}{}</robot>", "<link name=\"a\">".repeat(depth), "</link>".repeat(depth));
    assert!(Model::from_urdf_str(&xml, Base::Fixed).is_err());
}

#[test]
fn nesting_limit_spares_real_documents() {
    // Vendor extensions nest a little deeper than URDF proper; comments and quoted '>' don't count.
    let nest = |n: usize| format!("{}{}", "<plugin name=\"p\">".repeat(n), "</plugin>".repeat(n));
    let xml = |n: usize| {
        format!(
            "<robot name=\"r\"><!-- <<<< not a tag > --><gazebo reference=\"a>b\">{}</gazebo>\
             <link name=\"base\"/><link name=\"a\"/><joint name=\"j\" type=\"continuous\"><parent link=\"base\"/>\
             <child link=\"a\"/><axis xyz=\"0 0 1\"/></joint></robot>",
            nest(n)
        )
    };
    assert_eq!(Model::from_urdf_str(&xml(40), Base::Fixed).unwrap().nq(), 1);
    let err = Model::from_urdf_str(&xml(80), Base::Fixed).unwrap_err();
    assert!(matches!(&err, ModelError::UrdfParse(m) if m.contains("nested")), "{err:?}");
}

#[test]
fn a_long_chain_loads() {
    let n = 3000;
    let mut xml = String::from("<robot name=\"chain\"><link name=\"l0\"/>");
    for i in 1..n {
        xml += &format!(
            "<link name=\"l{i}\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\
             <joint name=\"j{i}\" type=\"{}\"><origin xyz=\"0 0 0.1\"/><parent link=\"l{}\"/><child link=\"l{i}\"/><axis xyz=\"0 1 0\"/></joint>",
            if i % 3 == 0 { "fixed" } else { "continuous" },
            i - 1
        );
    }
    xml += "</robot>";
    let m = Model::from_urdf_str(&xml, Base::Floating).unwrap();
    assert_eq!(m.nq(), (1..n).filter(|i| i % 3 != 0).count());
    assert_eq!(m.total_mass(), (n - 1) as f64);
    assert!(m.bodies().iter().enumerate().all(|(i, b)| b.parent.is_none_or(|p| p < i)));
}
