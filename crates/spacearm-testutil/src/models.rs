//! Small models the tests share: the planar 2R arm built in code and the satellite of docs/theory.md §4.6
//! loaded from the shipped URDF.

use nalgebra::Vector3;
use spacearm_model::{Base, FrameId, Inertia, JointLimits, JointSpec, LinkSpec, Model, ModelDescription, Placement};

/// Path of the shipped satellite, `examples/models/sat7.urdf` (docs/theory.md §4.6: 1000 kg, 2 m cube
/// base; seven 1 m, 10 kg links; frame `hand`).
pub const SAT7_URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/models/sat7.urdf");

/// The satellite of [`SAT7_URDF`] with the base `base`.
///
/// # Panics
///
/// If the shipped URDF does not load.
pub fn sat7(base: Base) -> Model {
    Model::from_urdf_file(SAT7_URDF, base).unwrap()
}

/// [`sat7`] and its frame `hand`.
///
/// # Panics
///
/// If the shipped URDF does not load or has no frame `hand`.
pub fn sat7_with_hand(base: Base) -> (Model, FrameId) {
    let model = sat7(base);
    let hand = model.frame_id("hand").unwrap();
    (model, hand)
}

/// Planar 2R arm in the x–z plane (joint axes −y so positive angles lift from +x toward +z),
/// uniform rods of mass `m` (kg), length `l` (m), first joint at the origin, frame `tip` at the
/// end of the second rod; fixed base, the default gravity.
///
/// # Panics
///
/// If `m` or `l` make a non-physical rod (not positive and finite).
pub fn planar_2r(m: f64, l: f64) -> Model {
    ModelDescription::new("planar2r")
        .link(LinkSpec::new("ground"))
        .link(LinkSpec::new("link1").with_inertia(Inertia::rod(m, l, Vector3::x())))
        .link(LinkSpec::new("link2").with_inertia(Inertia::rod(m, l, Vector3::x())))
        .link(LinkSpec::new("tip"))
        .joint(JointSpec::revolute("j1", "ground", "link1", [0.0, -1.0, 0.0]))
        .joint(JointSpec::revolute("j2", "link1", "link2", [0.0, -1.0, 0.0]).origin(Placement::translation([l, 0.0, 0.0])))
        .joint(JointSpec::fixed("tip_joint", "link2", "tip").origin(Placement::translation([l, 0.0, 0.0])))
        .build(Base::Fixed)
        .unwrap()
}

/// A satellite like [`sat7`] with an `n`-joint serial arm, for growth-with-`N` benches: a
/// 1000 kg, 2 m cube base, then `n` revolute joints alternating about z and y (as sat7's), each
/// link a 10 kg, 0.1 m square bar of length `7/n` m along z (a 7 m arm for every `n`), frame `hand`
/// at the tip; joint limits ±3 rad, 1 rad/s, 100 N·m.
///
/// # Panics
///
/// If `n` is 0 (the model does not build otherwise).
pub fn satellite_chain(n: usize, base: Base) -> (Model, FrameId) {
    let len = 7.0 / n as f64;
    let mut d = ModelDescription::new(format!("chain{n}")).link(LinkSpec::new("base").with_inertia(Inertia::cuboid(
        1000.0,
        Vector3::new(2.0, 2.0, 2.0),
        Vector3::zeros(),
    )));
    let mut parent = "base".to_string();
    for k in 0..n {
        let child = format!("link{k}");
        let axis = if k % 2 == 0 { [0.0, 0.0, 1.0] } else { [0.0, 1.0, 0.0] };
        let origin = if k == 0 { Placement::new([1.0, 0.0, 0.0], [0.0, std::f64::consts::FRAC_PI_2, 0.0]) } else { Placement::translation([0.0, 0.0, len]) };
        d = d
            .link(LinkSpec::new(child.clone()).with_inertia(Inertia::cuboid(10.0, Vector3::new(0.1, 0.1, len), Vector3::new(0.0, 0.0, 0.5 * len))))
            .joint(JointSpec::revolute(&format!("joint{k}"), &parent, &child, axis).origin(origin).limits(JointLimits::new(-3.0, 3.0, 1.0, 100.0)));
        parent = child;
    }
    let model = d
        .link(LinkSpec::new("hand"))
        .joint(JointSpec::fixed("hand_joint", &parent, "hand").origin(Placement::translation([0.0, 0.0, len])))
        .build(base)
        .unwrap();
    let hand = model.frame_id("hand").unwrap();
    (model, hand)
}
