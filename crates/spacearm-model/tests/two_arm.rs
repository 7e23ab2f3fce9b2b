//! tests/data/two_arm.urdf: a 1000 kg satellite with two 3-joint arms, fixed-joint hands,
//! massless tool frames and a fixed 50 kg antenna (geometry in the file's header comment).

mod common;

use std::f64::consts::{FRAC_PI_2, PI};

use common::{Pose, assert_mat_close, assert_vec_close, data};
use nalgebra::{Matrix3, Vector3};
use spacearm_model::{Base, InertialSpec, JointLimits, JointSpec, LinkSpec, Model, ModelDescription, Placement};

fn load(base: Base) -> Model {
    Model::from_urdf_file(data("two_arm.urdf"), base).unwrap()
}

#[test]
fn loads_with_the_documented_sizes() {
    let m = load(Base::Floating);
    assert_eq!(m.name(), "two_arm");
    assert_eq!(m.nq(), 6);
    assert_eq!(m.nv(), 12);
    assert_eq!(m.bodies().len(), 6);
    assert_eq!(m.frames().len(), 12);
    assert_eq!(m.base_link(), "base");
    assert_eq!(m.joint_names(), ["left_j1", "left_j2", "left_j3", "right_j1", "right_j2", "right_j3"]);
    // 1000 (base) + 50 (antenna) + 2 × (3 × 10 + 2): the fixed hands and antenna count.
    assert_eq!(m.total_mass(), 1114.0);
    let masses: Vec<f64> = m.bodies().iter().map(|b| b.inertia.mass).collect();
    assert_eq!(masses, [10.0, 10.0, 12.0, 10.0, 10.0, 12.0]);
    assert_eq!(m.base_inertia().mass, 1050.0);
    assert_eq!(load(Base::Fixed).nv(), 6);
    assert_eq!(m.effort_limits(), [100.0; 6]);
}

#[test]
fn merged_inertias_by_hand() {
    let m = load(Base::Floating);
    // Base + antenna: CoM (0, 0, 50·2/1050); about it, the cube 666.67 on each axis, the rod
    // 16.67 on x and y, plus parallel-axis terms m·d² for the offsets along z.
    let zc = 100.0 / 1050.0;
    let b = m.base_inertia();
    assert_vec_close(&b.com, &Vector3::new(0.0, 0.0, zc), 1e-15, "base CoM");
    let cube = 1000.0 * 8.0 / 12.0;
    let rod = 50.0 * 4.0 / 12.0;
    let ixx = cube + 1000.0 * zc * zc + rod + 50.0 * (2.0 - zc) * (2.0 - zc);
    assert_mat_close(&b.rotational, &Matrix3::from_diagonal(&Vector3::new(ixx, ixx, cube)), 1e-14, "base inertia");
    // Link 3 + hand sphere: CoM (10·0.5 + 2·1.1)/12 = 0.6 along x.
    for i in [2, 5] {
        let l3 = &m.bodies()[i].inertia;
        assert_vec_close(&l3.com, &Vector3::new(0.6, 0.0, 0.0), 1e-15, "link3 CoM");
        let iyy = 10.0 / 12.0 + 10.0 * 0.1 * 0.1 + 0.008 + 2.0 * 0.5 * 0.5;
        assert_mat_close(&l3.rotational, &Matrix3::from_diagonal(&Vector3::new(0.008, iyy, iyy)), 1e-14, "link3 inertia");
    }
}

#[test]
fn frames_at_rest() {
    let m = load(Base::Floating);
    let mut body_pose: Vec<Pose> = Vec::new();
    for b in m.bodies() {
        let parent = b.parent.map_or(Pose::identity(), |p| body_pose[p]);
        body_pose.push(parent.then(&Pose::from_iso(&b.joint.placement)));
    }
    let world = |name: &str| {
        let f = m.frame(m.frame_id(name).unwrap()).unwrap();
        f.body.map_or(Pose::identity(), |b| body_pose[b]).then(&Pose::from_iso(&f.placement)).p
    };
    for (side, s) in [("left", 1.0), ("right", -1.0)] {
        assert_vec_close(&world(&format!("{side}_link1")), &Vector3::new(0.0, s, 0.0), 1e-15, side);
        assert_vec_close(&world(&format!("{side}_hand")), &Vector3::new(0.0, 4.0 * s, 0.0), 1e-14, side);
        assert_vec_close(&world(&format!("{side}_tool")), &Vector3::new(0.0, 4.2 * s, 0.0), 1e-14, side);
    }
    assert_vec_close(&world("antenna"), &Vector3::new(0.0, 0.0, 1.0), 0.0, "antenna");
    // Whole-robot CoM at rest: on the z axis, 50 kg at z = 2 out of 1114 kg.
    let mut first = m.base_inertia().com * m.base_inertia().mass;
    for (b, pose) in m.bodies().iter().zip(&body_pose) {
        first += pose.apply(b.inertia.com) * b.inertia.mass;
    }
    assert_vec_close(&(first / m.total_mass()), &Vector3::new(0.0, 0.0, 100.0 / 1114.0), 1e-14, "CoM");
}

/// The same robot built in code.
fn two_arm_in_code() -> ModelDescription {
    let inertial =
        |mass: f64, com: [f64; 3], i: [f64; 3]| InertialSpec { origin: Placement::translation(com), mass, inertia: [i[0], 0.0, 0.0, i[1], 0.0, i[2]] };
    let rod = 10.0 / 12.0;
    let mut d = ModelDescription::new("two_arm")
        .link(LinkSpec::new("base").with_inertial(inertial(1000.0, [0.0; 3], [1000.0 * 8.0 / 12.0; 3])))
        .link(LinkSpec::new("antenna").with_inertial(inertial(50.0, [0.0, 0.0, 1.0], [50.0 * 4.0 / 12.0, 50.0 * 4.0 / 12.0, 0.0])));
    for side in ["left", "right"] {
        for k in 1..=3 {
            d = d.link(LinkSpec::new(format!("{side}_link{k}")).with_inertial(inertial(10.0, [0.5, 0.0, 0.0], [0.0, rod, rod])));
        }
        d = d.link(LinkSpec::new(format!("{side}_hand")).with_inertial(inertial(2.0, [0.1, 0.0, 0.0], [0.008; 3])));
        d = d.link(LinkSpec::new(format!("{side}_tool")));
    }
    d = d.joint(JointSpec::fixed("antenna_mount", "base", "antenna").origin(Placement::translation([0.0, 0.0, 1.0])));
    let lim = JointLimits::new(-PI, PI, 1.0, 100.0);
    for (side, s) in [("left", 1.0), ("right", -1.0)] {
        let n = |x: &str| format!("{side}_{x}");
        d = d
            .joint(
                JointSpec::revolute(&n("j1"), "base", &n("link1"), [0.0, 0.0, 1.0])
                    .origin(Placement::new([0.0, s, 0.0], [0.0, 0.0, s * FRAC_PI_2]))
                    .limits(lim),
            )
            .joint(JointSpec::revolute(&n("j2"), &n("link1"), &n("link2"), [0.0, 1.0, 0.0]).origin(Placement::translation([1.0, 0.0, 0.0])).limits(lim))
            .joint(JointSpec::revolute(&n("j3"), &n("link2"), &n("link3"), [0.0, 1.0, 0.0]).origin(Placement::translation([1.0, 0.0, 0.0])).limits(lim))
            .joint(JointSpec::fixed(&n("hand_mount"), &n("link3"), &n("hand")).origin(Placement::translation([1.0, 0.0, 0.0])))
            .joint(JointSpec::fixed(&n("tool_mount"), &n("hand"), &n("tool")).origin(Placement::translation([0.2, 0.0, 0.0])));
    }
    d
}

#[test]
fn builder_in_code_equals_the_urdf() {
    for base in [Base::Fixed, Base::Floating] {
        let code = two_arm_in_code().build(base).unwrap();
        let urdf = load(base);
        assert_eq!(code.description(), urdf.description());
        assert_eq!(code, urdf);
        assert_eq!(Model::from_urdf_str(&urdf.to_urdf_string(), base).unwrap(), urdf);
        assert_eq!(Model::from_json(&urdf.to_json()).unwrap(), urdf);
    }
}
