//! Small API contracts: neutral(), frame and joint look-up errors, gravity defaults and checks.

mod common;

use nalgebra::Vector3;
use spacearm_model::{Base, JointLimits, JointSpec, LinkSpec, Model, ModelDescription, ModelError};

fn chain(limits: &[JointLimits]) -> ModelDescription {
    let mut d = ModelDescription::new("chain").link(LinkSpec::new("l0"));
    for (i, l) in limits.iter().enumerate() {
        d = d
            .link(LinkSpec::new(format!("l{}", i + 1)))
            .joint(JointSpec::prismatic(&format!("j{}", i + 1), &format!("l{i}"), &format!("l{}", i + 1), [1.0, 0.0, 0.0]).limits(*l));
    }
    d
}

#[test]
fn neutral_is_zero_where_allowed_else_inside_the_limits() {
    let inf = f64::INFINITY;
    let m = chain(&[
        JointLimits::new(-1.0, 1.0, 1.0, 1.0),
        JointLimits::new(0.5, 1.5, 1.0, 1.0),
        JointLimits::new(-3.0, -1.0, 1.0, 1.0),
        JointLimits::new(0.2, inf, 1.0, 1.0),
        JointLimits::new(-inf, -0.3, 1.0, 1.0),
        JointLimits::unlimited(),
        JointLimits::new(0.0, 0.0, 1.0, 1.0),
        JointLimits::new(0.0, 2.0, 1.0, 1.0),
    ])
    .build(Base::Fixed)
    .unwrap();
    assert_eq!(m.neutral(), [0.0, 1.0, -2.0, 0.2, -0.3, 0.0, 0.0, 0.0]);
    // Continuous joints ignore position limits given for them.
    let c = ModelDescription::new("c")
        .link(LinkSpec::new("a"))
        .link(LinkSpec::new("b"))
        .joint(JointSpec::continuous("j", "a", "b", [0.0, 0.0, 1.0]).limits(JointLimits::new(1.0, 2.0, 1.0, 1.0)))
        .build(Base::Fixed)
        .unwrap();
    assert_eq!(c.neutral(), [0.0]);
    assert_eq!(c.bodies()[0].joint.limits, JointLimits::new(-inf, inf, 1.0, 1.0));
}

#[test]
fn unknown_frame_lists_known_frames() {
    let m = chain(&[JointLimits::unlimited(); 3]).build(Base::Fixed).unwrap();
    assert_eq!(m.frame_id("l2").map(|f| m.frame(f).unwrap().name.clone()), Ok("l2".to_string()));
    let err = m.frame_id("hand").unwrap_err();
    match &err {
        ModelError::UnknownFrame { name, known } => {
            assert_eq!(name, "hand");
            assert_eq!(known, "l0, l1, l2, l3");
        }
        e => panic!("{e:?}"),
    }
    let msg = err.to_string();
    assert!(msg.contains("'hand'") && msg.contains("l0, l1, l2, l3"), "{msg}");
    // Long lists are cut short but still say there are more.
    let big = chain(&[JointLimits::unlimited(); 30]).build(Base::Fixed).unwrap();
    let msg = big.frame_id("nope").unwrap_err().to_string();
    assert!(msg.contains("l0") && msg.contains('…') && !msg.contains("l29"), "{msg}");
}

#[test]
fn joint_index_by_name() {
    let d = chain(&[JointLimits::unlimited(); 3]).link(LinkSpec::new("tip")).joint(JointSpec::fixed("weld", "l3", "tip"));
    let m = d.build(Base::Fixed).unwrap();
    assert_eq!(m.joint_index("j1"), Ok(0));
    assert_eq!(m.joint_index("j3"), Ok(2));
    // Fixed joints are merged away: they have no index.
    let err = m.joint_index("weld").unwrap_err();
    assert!(matches!(&err, ModelError::UnknownJoint { name } if name == "weld"));
    assert!(err.to_string().contains("weld"));
    assert!(matches!(m.joint_index("nope"), Err(ModelError::UnknownJoint { .. })));
}

#[test]
fn gravity_defaults_and_validation() {
    let d = chain(&[JointLimits::unlimited()]);
    let fixed = d.clone().build(Base::Fixed).unwrap();
    assert_eq!(fixed.gravity(), Vector3::new(0.0, 0.0, -9.81));
    assert_eq!(Model::EARTH_GRAVITY, [0.0, 0.0, -9.81]);
    assert!(!fixed.is_floating());
    assert_eq!(fixed.base_dofs(), 0);
    let mut floating = d.build(Base::Floating).unwrap();
    assert_eq!(floating.gravity(), Vector3::zeros());
    assert!(floating.is_floating());
    assert_eq!(floating.base_dofs(), 6);
    floating.set_gravity(Vector3::new(0.0, 0.0, -1.62)).unwrap();
    assert_eq!(floating.gravity(), Vector3::new(0.0, 0.0, -1.62));
    for bad in [Vector3::new(f64::NAN, 0.0, 0.0), Vector3::new(0.0, f64::INFINITY, 0.0), Vector3::new(0.0, 0.0, f64::NEG_INFINITY)] {
        let err = floating.set_gravity(bad).unwrap_err();
        assert!(matches!(err, ModelError::BadGravity(_)), "{err:?}");
        assert!(err.to_string().contains("gravity"));
        // A rejected gravity leaves the model unchanged.
        assert_eq!(floating.gravity(), Vector3::new(0.0, 0.0, -1.62));
    }
}

#[test]
fn description_level_errors() {
    // Errors a URDF cannot produce but a builder or JSON can.
    let e = ModelDescription::new("x").build(Base::Fixed).unwrap_err();
    assert_eq!(e, ModelError::Empty);
    let e = ModelDescription::new("").link(LinkSpec::new("a")).build(Base::Fixed).unwrap_err();
    assert!(matches!(e, ModelError::EmptyName { .. }));
    let e = ModelDescription::new("x").link(LinkSpec::new("")).build(Base::Fixed).unwrap_err();
    assert!(matches!(e, ModelError::EmptyName { .. }));
    let e = ModelDescription::new("x")
        .link(LinkSpec::new("a"))
        .link(LinkSpec::new("b"))
        .joint(JointSpec::revolute("", "a", "b", [0.0, 0.0, 1.0]))
        .build(Base::Fixed)
        .unwrap_err();
    assert!(matches!(e, ModelError::EmptyName { .. }));
    // A single link and no joints is a valid (rigid) robot.
    let m = ModelDescription::new("rock")
        .link(LinkSpec::new("rock").with_inertia(spacearm_model::Inertia::cuboid(5.0, Vector3::new(1.0, 2.0, 3.0), Vector3::zeros())))
        .build(Base::Floating)
        .unwrap();
    assert_eq!((m.nq(), m.nv(), m.frames().len()), (0, 6, 1));
    assert_eq!(m.total_mass(), 5.0);
    assert!(m.neutral().is_empty());
}

#[test]
fn limits_that_exclude_every_position_are_rejected() {
    let inf = f64::INFINITY;
    for (l, field) in [(JointLimits::new(inf, inf, 1.0, 1.0), "lower"), (JointLimits::new(-inf, -inf, 1.0, 1.0), "upper")] {
        let err = chain(&[JointLimits::unlimited(), l]).build(Base::Fixed).unwrap_err();
        assert!(matches!(&err, ModelError::NonFinite { name, .. } if name == "j2"), "{err:?}");
        assert!(err.to_string().contains(field), "{err}");
    }
}

#[test]
fn an_out_of_range_frame_id_is_none_not_a_panic() {
    let m = spacearm_model::ModelDescription::new("one").link(spacearm_model::LinkSpec::new("base")).build(spacearm_model::Base::Fixed).unwrap();
    assert!(m.frame(spacearm_model::FrameId(0)).is_some());
    assert!(m.frame(spacearm_model::FrameId(1)).is_none());
    assert!(m.frame(spacearm_model::FrameId(usize::MAX)).is_none());
}
