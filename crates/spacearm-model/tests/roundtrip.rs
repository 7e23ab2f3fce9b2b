//! Round trips: URDF → Model → URDF → Model and Model → JSON → Model give an identical `Model`
//! (description included), for random trees and a hand-written URDF; infinite limits survive.

mod common;

use common::data;
use spacearm_model::{Base, JointLimits, JointSpec, JointSpecKind, LinkSpec, Model, ModelDescription};
use spacearm_testutil::random_tree_description;

fn through_urdf(m: &Model) -> Model {
    let xml = m.to_urdf_string();
    Model::from_urdf_str(&xml, m.base()).unwrap_or_else(|e| panic!("{e}\n{xml}"))
}

fn through_json(m: &Model) -> Model {
    let json = m.to_json();
    Model::from_json(&json).unwrap_or_else(|e| panic!("{e}\n{json}"))
}

#[test]
fn random_trees_round_trip() {
    for seed in 0..150u64 {
        let (d, _) = random_tree_description(seed, 1 + (seed as usize * 11) % 35);
        let base = if seed % 3 == 0 { Base::Fixed } else { Base::Floating };
        let m = d.build(base).unwrap();
        let u = through_urdf(&m);
        assert_eq!(u.description(), m.description(), "seed {seed}: URDF changed the description");
        assert_eq!(u, m, "seed {seed}: URDF round trip");
        assert_eq!(through_urdf(&u), m, "seed {seed}: second URDF round trip");
        let j = through_json(&m);
        assert_eq!(j, m, "seed {seed}: JSON round trip");
        // serde, the trait route, agrees with to_json/from_json.
        let via_serde: Model = serde_json::from_str(&serde_json::to_string(&m).unwrap()).unwrap();
        assert_eq!(via_serde, m, "seed {seed}: serde round trip");
    }
}

#[test]
fn hand_written_urdf_round_trips() {
    for base in [Base::Fixed, Base::Floating] {
        let m = Model::from_urdf_file(data("roundtrip.urdf"), base).unwrap();
        assert_eq!(m.name(), "round & trip \"robot\"");
        assert_eq!(m.joint_names(), ["shoulder_yaw", "shoulder_pitch", "elbow", "extend", "wrist_roll"]);
        assert!(m.frame_id("tool <tip>").is_ok());
        let u = through_urdf(&m);
        assert_eq!(u, m);
        assert_eq!(through_json(&m), m);
        assert_eq!(through_json(&u), m);
    }
}

#[test]
fn limits_survive_both_formats() {
    let m = Model::from_urdf_file(data("roundtrip.urdf"), Base::Fixed).unwrap();
    let lim = |name: &str| m.bodies()[m.joint_index(name).unwrap()].joint.limits;
    let inf = f64::INFINITY;
    // Continuous without <limit>: nothing limited.
    assert_eq!(lim("shoulder_yaw"), JointLimits::unlimited());
    assert_eq!(lim("shoulder_pitch"), JointLimits::new(-2.5, 1.25, 2.5, 80.0));
    // URDF 1.2, <limit/> with nothing given: every limit infinite.
    assert_eq!(lim("elbow"), JointLimits::new(-inf, inf, inf, inf));
    assert_eq!(lim("extend"), JointLimits::new(0.0, 0.15, 0.1, 200.0));
    assert_eq!(lim("wrist_roll"), JointLimits::new(-inf, inf, 6.0, 5.5));
    for m2 in [through_urdf(&m), through_json(&m)] {
        for name in m.joint_names() {
            assert_eq!(m2.bodies()[m2.joint_index(name).unwrap()].joint.limits, lim(name), "{name}");
        }
    }
    // JSON writes an infinite limit as null (JSON has no infinity) and reads null back as infinite.
    let json = m.to_json();
    assert!(json.contains("null"));
    assert!(!json.contains("inf"), "{json}");
}

#[test]
fn quaternion_origin_is_read() {
    // quat_xyzw (0, sin(π/8), 0, cos(π/8)) is a pitch of π/4.
    let m = Model::from_urdf_file(data("roundtrip.urdf"), Base::Fixed).unwrap();
    let j = &m.description().joints[1];
    assert_eq!(j.name, "shoulder_pitch");
    assert!(j.origin.rpy[0].abs() < 1e-12 && (j.origin.rpy[1] - std::f64::consts::FRAC_PI_4).abs() < 1e-12 && j.origin.rpy[2].abs() < 1e-12);
}

#[test]
fn json_is_validated_on_the_way_in() {
    let m = Model::from_urdf_file(data("roundtrip.urdf"), Base::Floating).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&m.to_json()).unwrap();
    v["description"]["links"][0]["inertial"]["mass"] = serde_json::json!(-1.0);
    let err = Model::from_json(&v.to_string()).unwrap_err();
    assert!(matches!(&err, spacearm_model::ModelError::NegativeMass { link, .. } if link == "base"), "{err:?}");
    assert!(matches!(Model::from_json("{ not json"), Err(spacearm_model::ModelError::Json(_))));
    let mut v: serde_json::Value = serde_json::from_str(&m.to_json()).unwrap();
    v["gravity"] = serde_json::json!([0.0, null, 0.0]);
    assert!(Model::from_json(&v.to_string()).is_err());
}

#[test]
fn gravity_and_base_survive_json() {
    let mut m = Model::from_urdf_file(data("roundtrip.urdf"), Base::Fixed).unwrap();
    m.set_gravity(nalgebra::Vector3::new(0.1, -0.2, -1.62)).unwrap();
    let j = through_json(&m);
    assert_eq!(j.gravity(), m.gravity());
    assert_eq!(j.base(), Base::Fixed);
    assert_eq!(j, m);
}

/// Descriptions the URDF format cannot tell apart from others are normalized the same way by
/// both routes: a code-built fixed joint and a URDF fixed joint agree, and so do continuous
/// joints with and without an explicit `<limit>`.
#[test]
fn code_built_fixed_and_continuous_joints_match_urdf() {
    let d = ModelDescription::new("r")
        .link(LinkSpec::new("a"))
        .link(LinkSpec::new("b"))
        .link(LinkSpec::new("c"))
        .joint(JointSpec::fixed("f", "a", "b"))
        .joint(JointSpec::continuous("c1", "b", "c", [0.0, 1.0, 0.0]));
    let from_code = d.build(Base::Fixed).unwrap();
    for xml in [
        // URDF 1.0, no <limit> at all.
        r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
           <joint name="f" type="fixed"><parent link="a"/><child link="b"/></joint>
           <joint name="c1" type="continuous"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/></joint></robot>"#,
        // URDF 1.2, no <limit> at all.
        r#"<robot name="r" version="1.2"><link name="a"/><link name="b"/><link name="c"/>
           <joint name="f" type="fixed"><parent link="a"/><child link="b"/></joint>
           <joint name="c1" type="continuous"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/></joint></robot>"#,
        // URDF 1.2, an empty <limit/>.
        r#"<robot name="r" version="1.2"><link name="a"/><link name="b"/><link name="c"/>
           <joint name="f" type="fixed"><parent link="a"/><child link="b"/></joint>
           <joint name="c1" type="continuous"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/><limit/></joint></robot>"#,
    ] {
        assert_eq!(Model::from_urdf_str(xml, Base::Fixed).unwrap(), from_code, "{xml}");
    }
    assert_eq!(through_urdf(&from_code), from_code);
}

#[test]
fn unusual_descriptions_round_trip() {
    // Continuous joint with an explicit zero effort (URDF 1.2 keeps it), a fixed joint with a
    // non-default axis and limits, a massless inertial block with an offset origin.
    let d = ModelDescription::new("odd")
        .link(LinkSpec::new("a"))
        .link(LinkSpec::new("b").with_inertial(spacearm_model::InertialSpec {
            origin: spacearm_model::Placement::translation([0.1, 0.0, 0.0]),
            mass: 0.0,
            inertia: [0.0; 6],
        }))
        .link(LinkSpec::new("c"))
        .joint(JointSpec { axis: [0.0, 0.0, 1.0], limits: JointLimits::new(-1.0, 1.0, 2.0, 3.0), ..JointSpec::fixed("f", "a", "b") })
        .joint(JointSpec::continuous("c1", "b", "c", [0.0, 1.0, 0.0]).limits(JointLimits { effort: 0.0, ..JointLimits::unlimited() }));
    let m = d.build(Base::Floating).unwrap();
    assert_eq!(through_urdf(&m), m);
    assert_eq!(through_json(&m), m);
    assert_eq!(m.description().joints[0].kind, JointSpecKind::Fixed);
}

#[test]
fn awkward_names_round_trip() {
    for name in ["a&b", "quote\"d", "apos'trophe", "<angle>", "tab\there", "new\nline", "  padded  ", "ünïcødé ✓", "semi;colon&amp;", "]]>"] {
        let d = ModelDescription::new(format!("robot {name}"))
            .link(LinkSpec::new(format!("base {name}")))
            .link(LinkSpec::new(name))
            .joint(JointSpec::continuous(&format!("joint {name}"), &format!("base {name}"), name, [0.0, 0.0, 1.0]));
        let m = d.build(Base::Fixed).unwrap();
        let xml = m.to_urdf_string();
        let back = Model::from_urdf_str(&xml, Base::Fixed).unwrap_or_else(|e| panic!("{name:?}: {e}\n{xml}"));
        assert_eq!(back, m, "{name:?}\n{xml}");
        assert_eq!(through_json(&m), m);
    }
}
