//! Small models the tests share: the planar 2R arm built in code and the satellite of docs/theory.md §4.6
//! loaded from the shipped URDF.

use nalgebra::Vector3;
use spacearm_model::{Base, FrameId, Inertia, JointSpec, LinkSpec, Model, ModelDescription, Placement};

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
