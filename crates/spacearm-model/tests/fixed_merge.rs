//! Links attached through fixed joints are merged into their parent body: mass, CoM and
//! rotational inertia must equal a hand computation (parallel-axis theorem written out here),
//! their frames kept with the right placement, links fixed to the root counted in
//! `base_inertia`, every link in `total_mass`.

mod common;

use std::f64::consts::FRAC_PI_2;

use common::{Pose, assert_mat_close, assert_pose_close, assert_vec_close, parallel_axis};
use nalgebra::{Matrix3, Vector3};
use spacearm_model::{Base, InertialSpec, JointLimits, JointSpec, LinkSpec, Model, ModelDescription, Placement};
use spacearm_testutil::{rot_x, rot_y, rot_z, rpy_matrix};

fn inertial(mass: f64, xyz: [f64; 3], rpy: [f64; 3], inertia: [f64; 6]) -> InertialSpec {
    InertialSpec { origin: Placement::new(xyz, rpy), mass, inertia }
}

/// A point-like part of a body: mass, CoM and rotational inertia about the CoM, all in the body frame.
struct Part {
    m: f64,
    c: Vector3<f64>,
    i: Matrix3<f64>,
}

/// A link's inertial seen from the body frame, the link frame being at `link` in the body frame.
fn part(link: &Pose, spec: &InertialSpec) -> Part {
    let [xx, xy, xz, yy, yz, zz] = spec.inertia;
    let i_com = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
    let r = link.r * rpy_matrix(spec.origin.rpy);
    Part { m: spec.mass, c: link.apply(Vector3::from(spec.origin.xyz)), i: r * i_com * r.transpose() }
}

/// Σ of parts about their common CoM, explicitly: c = Σ mᵢcᵢ / Σ mᵢ, I = Σ Iᵢ + mᵢ(|dᵢ|²1 − dᵢdᵢᵀ).
fn sum(parts: &[Part]) -> Part {
    let m: f64 = parts.iter().map(|p| p.m).sum();
    let c = parts.iter().map(|p| p.c * p.m).sum::<Vector3<f64>>() / m;
    let i = parts.iter().map(|p| p.i + parallel_axis(p.c - c) * p.m).sum();
    Part { m, c, i }
}

const BASE: [f64; 6] = [2.0, 0.1, -0.05, 3.0, 0.2, 4.0];
const HAND: [f64; 6] = [0.02, 0.001, 0.002, 0.03, -0.003, 0.04];

fn specs() -> Vec<(&'static str, Option<InertialSpec>)> {
    vec![
        ("base", Some(inertial(20.0, [0.1, -0.2, 0.05], [0.3, 0.2, -0.1], BASE))),
        ("antenna", Some(inertial(5.0, [0.0, 0.0, 0.5], [0.1, 0.0, 0.0], [0.4, 0.0, 0.0, 0.4, 0.0, 0.02]))),
        ("arm", Some(inertial(2.0, [0.5, 0.0, 0.0], [0.0; 3], [0.001, 0.0, 0.0, 0.17, 0.0, 0.17]))),
        ("hand", Some(inertial(1.5, [0.05, 0.1, 0.0], [0.2, 0.1, -0.4], HAND))),
        ("tool", Some(inertial(0.5, [0.0, 0.0, 0.05], [0.0; 3], [1e-4, 0.0, 0.0, 1e-4, 0.0, 1e-4]))),
        ("tcp", None),
        ("finger", None),
        ("nail", Some(inertial(0.1, [0.01, 0.0, 0.0], [0.0, 0.0, 0.3], [1e-5, 0.0, 0.0, 2e-5, 0.0, 2e-5]))),
    ]
}

fn p(xyz: [f64; 3], rpy: [f64; 3]) -> Placement {
    Placement::new(xyz, rpy)
}
const ANTENNA: ([f64; 3], [f64; 3]) = ([0.0, 0.0, 1.0], [0.5, -0.4, 1.2]);
const J1: ([f64; 3], [f64; 3]) = ([0.2, 0.0, 0.1], [0.0, 0.3, 0.0]);
const JF1: ([f64; 3], [f64; 3]) = ([1.0, 0.2, -0.1], [0.3, -0.5, 0.7]);
const JF2: ([f64; 3], [f64; 3]) = ([0.1, 0.0, 0.0], [0.0, FRAC_PI_2, 0.0]);
const JF3: ([f64; 3], [f64; 3]) = ([0.0, 0.0, 0.1], [0.1, 0.2, 0.3]);
const J2: ([f64; 3], [f64; 3]) = ([0.0, 0.02, 0.1], [0.0, 0.0, 0.4]);
const JNAIL: ([f64; 3], [f64; 3]) = ([0.03, 0.0, 0.0], [-0.2, 0.0, 0.9]);

fn description() -> ModelDescription {
    let mut d = ModelDescription::new("merge");
    for (name, i) in specs() {
        let l = LinkSpec::new(name);
        d = d.link(match i {
            Some(i) => l.with_inertial(i),
            None => l,
        });
    }
    let lim = JointLimits::new(-1.0, 1.0, 2.0, 30.0);
    d.joint(JointSpec::fixed("j_antenna", "base", "antenna").origin(p(ANTENNA.0, ANTENNA.1)))
        .joint(JointSpec::revolute("j1", "antenna", "arm", [0.0, 0.0, 1.0]).origin(p(J1.0, J1.1)).limits(lim))
        .joint(JointSpec::fixed("jf1", "arm", "hand").origin(p(JF1.0, JF1.1)))
        .joint(JointSpec::fixed("jf2", "hand", "tool").origin(p(JF2.0, JF2.1)))
        .joint(JointSpec::fixed("jf3", "tool", "tcp").origin(p(JF3.0, JF3.1)))
        .joint(JointSpec::revolute("j2", "tool", "finger", [0.0, 1.0, 0.0]).origin(p(J2.0, J2.1)).limits(lim))
        .joint(JointSpec::fixed("j_nail", "finger", "nail").origin(p(JNAIL.0, JNAIL.1)))
}

fn pose(x: ([f64; 3], [f64; 3])) -> Pose {
    Pose::from_placement(&p(x.0, x.1))
}
fn spec(name: &str) -> InertialSpec {
    specs().into_iter().find(|(n, _)| *n == name).unwrap().1.unwrap()
}
fn assert_inertia(got: &spacearm_model::Inertia, want: &Part, what: &str) {
    assert!((got.mass - want.m).abs() < 1e-12 * want.m, "{what} mass {} vs {}", got.mass, want.m);
    assert_vec_close(&got.com, &want.c, 1e-12, &format!("{what} CoM"));
    assert_mat_close(&got.rotational, &want.i, 1e-12, &format!("{what} rotational inertia"));
}

#[test]
fn merged_bodies_match_hand_computation() {
    for base in [Base::Fixed, Base::Floating] {
        let m = description().build(base).unwrap();
        assert_eq!(m.joint_names(), ["j1", "j2"]);
        assert_eq!(m.bodies()[0].name, "arm");
        assert_eq!(m.bodies()[1].name, "finger");
        assert_eq!(m.bodies()[0].parent, None);
        assert_eq!(m.bodies()[1].parent, Some(0));

        // Base: base link plus the antenna fixed to it.
        let antenna = pose(ANTENNA);
        let want_base = sum(&[part(&Pose::identity(), &spec("base")), part(&antenna, &spec("antenna"))]);
        assert_inertia(m.base_inertia(), &want_base, "base");
        assert!((want_base.m - 25.0).abs() < 1e-15);

        // Arm body: arm + hand (fixed, rpy origin) + tool (a chain of two fixed joints); tcp massless.
        let hand = pose(JF1);
        let tool = hand.then(&pose(JF2));
        let want_arm = sum(&[part(&Pose::identity(), &spec("arm")), part(&hand, &spec("hand")), part(&tool, &spec("tool"))]);
        assert_inertia(&m.bodies()[0].inertia, &want_arm, "arm body");
        assert!((want_arm.m - 4.0).abs() < 1e-15);

        // Finger body: massless link, all its mass from the fixed nail.
        let want_finger = part(&pose(JNAIL), &spec("nail"));
        assert_inertia(&m.bodies()[1].inertia, &want_finger, "finger body");

        // The same inertias about the body origin: Σ Rᵢ Iᵢ Rᵢᵀ + mᵢ(|cᵢ|²1 − cᵢcᵢᵀ), part by part.
        let about_origin: Matrix3<f64> = [part(&Pose::identity(), &spec("arm")), part(&hand, &spec("hand")), part(&tool, &spec("tool"))]
            .iter()
            .map(|q| q.i + parallel_axis(q.c) * q.m)
            .sum();
        assert_mat_close(&m.bodies()[0].inertia.rotational_about_origin(), &about_origin, 1e-12, "arm about origin");

        // Joint placements cross the fixed joints above them.
        assert_pose_close(&Pose::from_iso(&m.bodies()[0].joint.placement), &antenna.then(&pose(J1)), 1e-14, "j1 placement");
        assert_pose_close(&Pose::from_iso(&m.bodies()[1].joint.placement), &tool.then(&pose(J2)), 1e-14, "j2 placement");

        // Every link is a frame, on the right body, at the right placement.
        let frame = |name: &str| m.frame(m.frame_id(name).unwrap()).unwrap().clone();
        let expect = [
            ("base", None, Pose::identity()),
            ("antenna", None, antenna),
            ("arm", Some(0), Pose::identity()),
            ("hand", Some(0), hand),
            ("tool", Some(0), tool),
            ("tcp", Some(0), tool.then(&pose(JF3))),
            ("finger", Some(1), Pose::identity()),
            ("nail", Some(1), pose(JNAIL)),
        ];
        assert_eq!(m.frames().len(), expect.len());
        for (name, body, placement) in expect {
            let f = frame(name);
            assert_eq!(f.body, body, "frame {name}");
            assert_pose_close(&Pose::from_iso(&f.placement), &placement, 1e-14, &format!("frame {name}"));
        }

        // Every link counts, base and merged ones included.
        let total: f64 = specs().iter().filter_map(|(_, i)| i.map(|i| i.mass)).sum();
        assert!((m.total_mass() - total).abs() < 1e-12);
        assert!((total - 29.1).abs() < 1e-12);
    }
}

#[test]
fn rpy_convention_is_urdf() {
    // A quarter turn of pitch takes the hand's x axis to the arm's -z axis (Rz·Ry·Rx, fixed axes).
    let r = rpy_matrix([0.0, FRAC_PI_2, 0.0]);
    assert!((r * Vector3::x() + Vector3::z()).norm() < 1e-15);
    let m = description().build(Base::Fixed).unwrap();
    let tool = m.frame(m.frame_id("tool").unwrap()).unwrap().placement;
    let hand = m.frame(m.frame_id("hand").unwrap()).unwrap().placement;
    let rel = hand.inverse() * tool;
    assert!((rel.rotation * Vector3::x() + Vector3::z()).norm() < 1e-14);
    // Yaw then pitch then roll about fixed axes: roll 0.3 applied first.
    let (r, pi, y) = (0.3, -0.5, 0.7);
    let want = rpy_matrix([r, pi, y]);
    let got = m.frame(m.frame_id("hand").unwrap()).unwrap().placement.rotation.to_rotation_matrix();
    assert_mat_close(got.matrix(), &want, 1e-15, "hand rotation");
    let wrong_order = rot_x(r) * rot_y(pi) * rot_z(y);
    assert!((got.matrix() - wrong_order).norm() > 0.1);
}

#[test]
fn fixed_children_of_a_massless_root_go_to_the_base() {
    // A fixed base whose root link is massless: only the link fixed to it has mass.
    let d = ModelDescription::new("root")
        .link(LinkSpec::new("world"))
        .link(LinkSpec::new("pedestal").with_inertial(inertial(7.0, [0.0, 0.0, 0.25], [0.0, 0.0, 0.5], [0.2, 0.0, 0.0, 0.3, 0.0, 0.1])))
        .link(LinkSpec::new("arm").with_inertial(inertial(1.0, [0.5, 0.0, 0.0], [0.0; 3], [0.0, 0.0, 0.0, 0.08, 0.0, 0.08])))
        .joint(JointSpec::fixed("bolt", "world", "pedestal").origin(p([1.0, 2.0, 0.0], [0.0, 0.0, 0.7])))
        .joint(JointSpec::continuous("j", "pedestal", "arm", [0.0, 0.0, 1.0]).origin(p([0.0, 0.0, 0.5], [0.0; 3])));
    let m = d.build(Base::Fixed).unwrap();
    let ped = Pose::from_placement(&p([1.0, 2.0, 0.0], [0.0, 0.0, 0.7]));
    let want = part(&ped, &inertial(7.0, [0.0, 0.0, 0.25], [0.0, 0.0, 0.5], [0.2, 0.0, 0.0, 0.3, 0.0, 0.1]));
    assert_inertia(m.base_inertia(), &want, "base");
    assert_eq!(m.base_link(), "world");
    assert_eq!(m.bodies()[0].parent, None);
    assert_eq!(m.total_mass(), 8.0);
}

/// The same robot as a URDF document (numbers written out), which must give the same model.
const MERGE_URDF: &str = r#"<?xml version="1.0"?>
<robot name="merge">
  <link name="base"><inertial><origin xyz="0.1 -0.2 0.05" rpy="0.3 0.2 -0.1"/><mass value="20"/>
    <inertia ixx="2" ixy="0.1" ixz="-0.05" iyy="3" iyz="0.2" izz="4"/></inertial></link>
  <link name="antenna"><inertial><origin xyz="0 0 0.5" rpy="0.1 0 0"/><mass value="5"/>
    <inertia ixx="0.4" ixy="0" ixz="0" iyy="0.4" iyz="0" izz="0.02"/></inertial></link>
  <link name="arm"><inertial><origin xyz="0.5 0 0"/><mass value="2"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.17" iyz="0" izz="0.17"/></inertial></link>
  <link name="hand"><inertial><origin xyz="0.05 0.1 0" rpy="0.2 0.1 -0.4"/><mass value="1.5"/>
    <inertia ixx="0.02" ixy="0.001" ixz="0.002" iyy="0.03" iyz="-0.003" izz="0.04"/></inertial></link>
  <link name="tool"><inertial><origin xyz="0 0 0.05"/><mass value="0.5"/>
    <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="tcp"/>
  <link name="finger"/>
  <link name="nail"><inertial><origin xyz="0.01 0 0" rpy="0 0 0.3"/><mass value="0.1"/>
    <inertia ixx="1e-5" ixy="0" ixz="0" iyy="2e-5" iyz="0" izz="2e-5"/></inertial></link>
  <joint name="j_antenna" type="fixed"><origin xyz="0 0 1" rpy="0.5 -0.4 1.2"/><parent link="base"/><child link="antenna"/></joint>
  <joint name="j1" type="revolute"><origin xyz="0.2 0 0.1" rpy="0 0.3 0"/><parent link="antenna"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="2" effort="30"/></joint>
  <joint name="jf1" type="fixed"><origin xyz="1.0 0.2 -0.1" rpy="0.3 -0.5 0.7"/><parent link="arm"/><child link="hand"/></joint>
  <joint name="jf2" type="fixed"><origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/><parent link="hand"/><child link="tool"/></joint>
  <joint name="jf3" type="fixed"><origin xyz="0 0 0.1" rpy="0.1 0.2 0.3"/><parent link="tool"/><child link="tcp"/></joint>
  <joint name="j2" type="revolute"><origin xyz="0 0.02 0.1" rpy="0 0 0.4"/><parent link="tool"/><child link="finger"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" velocity="2" effort="30"/></joint>
  <joint name="j_nail" type="fixed"><origin xyz="0.03 0 0" rpy="-0.2 0 0.9"/><parent link="finger"/><child link="nail"/></joint>
</robot>
"#;

#[test]
fn builder_equals_urdf() {
    for base in [Base::Fixed, Base::Floating] {
        let from_code = description().build(base).unwrap();
        let from_urdf = Model::from_urdf_str(MERGE_URDF, base).unwrap();
        assert_eq!(from_code.description(), from_urdf.description());
        assert_eq!(from_code, from_urdf);
    }
}
