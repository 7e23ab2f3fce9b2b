//! The robots of the worked examples, built in code (each also shipped as a URDF under
//! `examples/models/`, and the tests check both give the same numbers).

use nalgebra::Vector3;
use spacearm_model::{Base, Inertia, JointLimits, JointSpec, LinkSpec, Model, ModelDescription, Placement};

/// The jumping leg of docs/theory.md §3 (paper Fig. 2): a planar 2-DOF leg in the x–z plane, the foot
/// pinned at the origin (the fixed base), links 1 kg, 1 m uniform rods, joint axes −y so that
/// `φ₁` lifts link 1 from the ground (+x) toward +z and `φ₂` is the knee's relative angle;
/// `τ^lim = 10 N·m`. Frame `hip` is the end of link 2, where the 1 kg body (the payload) sits.
pub fn jumping_leg() -> Model {
    let rod = Inertia::rod(1.0, 1.0, Vector3::x());
    let limits = JointLimits::new(-std::f64::consts::PI, std::f64::consts::PI, 20.0, 10.0);
    ModelDescription::new("jumping_leg")
        .link(LinkSpec::new("foot"))
        .link(LinkSpec::new("shank").with_inertia(rod))
        .link(LinkSpec::new("thigh").with_inertia(rod))
        .link(LinkSpec::new("hip"))
        .joint(JointSpec::revolute("ankle", "foot", "shank", [0.0, -1.0, 0.0]).limits(limits))
        .joint(JointSpec::revolute("knee", "shank", "thigh", [0.0, -1.0, 0.0]).origin(Placement::translation([1.0, 0.0, 0.0])).limits(limits))
        .joint(JointSpec::fixed("hip_joint", "thigh", "hip").origin(Placement::translation([1.0, 0.0, 0.0])))
        .build(Base::Fixed)
        // Constant, valid input (tests/jumping_leg.rs builds it): this cannot fail.
        .expect("the built-in jumping leg is valid")
}

/// The free-floating leg of the jump (docs/theory.md §3.1): the shank is the floating base, its
/// frame at the foot with the bar along +x; the knee (revolute about −y, relative angle `φ₂`,
/// 0 = straight) at 1 m; the thigh's far end is frame `hip`, where the 1 kg body sits as a point
/// mass; frame `foot` is the shank's free end. Links 1 kg, 1 m, uniform bars of 0.05 m square
/// cross-section; gravity 9.81 m/s² along −z. The shank's angle `φ₁` from +x is the base's
/// rotation about −y. No joint limits or effort limit bind (the knee is driven with 300 N·m).
pub fn jumping_leg_floating() -> Model {
    let bar = Inertia::cuboid(1.0, Vector3::new(1.0, 0.05, 0.05), Vector3::new(0.5, 0.0, 0.0));
    let limits = JointLimits::new(-10.0, 10.0, 1e3, 1e3);
    let mut m = ModelDescription::new("jumping_leg_floating")
        .link(LinkSpec::new("shank").with_inertia(bar))
        .link(LinkSpec::new("foot"))
        .link(LinkSpec::new("thigh").with_inertia(bar))
        .link(LinkSpec::new("hip").with_inertia(Inertia::point(1.0, Vector3::zeros())))
        .joint(JointSpec::fixed("foot_joint", "shank", "foot"))
        .joint(JointSpec::revolute("knee", "shank", "thigh", [0.0, -1.0, 0.0]).origin(Placement::translation([1.0, 0.0, 0.0])).limits(limits))
        .joint(JointSpec::fixed("hip_joint", "thigh", "hip").origin(Placement::translation([1.0, 0.0, 0.0])))
        .build(Base::Floating)
        // Constant, valid input (tests/jump.rs builds it): this cannot fail.
        .expect("the built-in floating leg is valid");
    // A constant finite gravity: set_gravity refuses only non-finite vectors, so this cannot fail.
    m.set_gravity(Vector3::new(0.0, 0.0, -9.81)).expect("a finite gravity is valid");
    m
}

/// A 7-DOF serial arm: 7 revolute joints with axes alternating z, y, z, y, z, y, z, links
/// 1 m long along their local z and 10 kg (uniform 0.1 × 0.1 × 1 m bars: a slender rod has no
/// inertia about its own axis, which would make `M` singular for joint 7), effort limits
/// 100 N·m; frame `hand` at the tip. The benchmark arm of the README.
pub fn arm_7dof(base: Base) -> Model {
    let mut d =
        ModelDescription::new("arm_7dof").link(LinkSpec::new("base").with_inertia(Inertia::cuboid(100.0, Vector3::new(0.5, 0.5, 0.5), Vector3::zeros())));
    let mut parent = "base".to_string();
    for i in 1..=7 {
        let link = format!("link{i}");
        let axis = if i % 2 == 1 { [0.0, 0.0, 1.0] } else { [0.0, 1.0, 0.0] };
        let z = if i == 1 { 0.25 } else { 1.0 };
        d = d.link(LinkSpec::new(link.clone()).with_inertia(Inertia::cuboid(10.0, Vector3::new(0.1, 0.1, 1.0), Vector3::new(0.0, 0.0, 0.5)))).joint(
            JointSpec::revolute(&format!("joint{i}"), &parent, &link, axis)
                .origin(Placement::translation([0.0, 0.0, z]))
                .limits(JointLimits::new(-3.0, 3.0, 2.0, 100.0)),
        );
        parent = link;
    }
    d.link(LinkSpec::new("hand"))
        .joint(JointSpec::fixed("hand_joint", &parent, "hand").origin(Placement::translation([0.0, 0.0, 1.0])))
        .build(base)
        // Constant, valid input for either base (tests/models.rs builds it): this cannot fail.
        .expect("the built-in 7-DOF arm is valid")
}

/// The satellite of docs/theory.md §4.6 (paper Fig. 10), floating by default: a 2 m cube base of 1000 kg
/// (uniform), a 7-DOF arm mounted at the centre of its +x face, links 1 m and 10 kg each.
///
/// Joint 1 sits at `(1, 0, 0)` in the base frame with its frame turned so that the links run
/// along world +x at `q = 0`. Joint axes alternate roll (along the link, local z) and pitch
/// (local y = world y at `q = 0`): joints 1, 3, 5, 7 roll, 2, 4, 6 pitch. Links are uniform
/// 0.1 × 0.1 × 1 m bars (not slender rods: a rod has no inertia about its own axis, and the roll
/// joints would make `H*` singular). Effort limits 100 N·m, ranges ±3 rad. Frame `hand` is the
/// tip of link 7. Shipped as `examples/models/sat7.urdf`.
pub fn sat7(base: Base) -> Model {
    let mut d =
        ModelDescription::new("sat7").link(LinkSpec::new("satellite").with_inertia(Inertia::cuboid(1000.0, Vector3::new(2.0, 2.0, 2.0), Vector3::zeros())));
    let mut parent = "satellite".to_string();
    for i in 1..=7 {
        let link = format!("link{i}");
        let axis = if i % 2 == 1 { [0.0, 0.0, 1.0] } else { [0.0, 1.0, 0.0] };
        let origin = if i == 1 { Placement::new([1.0, 0.0, 0.0], [0.0, std::f64::consts::FRAC_PI_2, 0.0]) } else { Placement::translation([0.0, 0.0, 1.0]) };
        d = d
            .link(LinkSpec::new(link.clone()).with_inertia(Inertia::cuboid(10.0, Vector3::new(0.1, 0.1, 1.0), Vector3::new(0.0, 0.0, 0.5))))
            .joint(JointSpec::revolute(&format!("joint{i}"), &parent, &link, axis).origin(origin).limits(JointLimits::new(-3.0, 3.0, 1.0, 100.0)));
        parent = link;
    }
    d.link(LinkSpec::new("hand"))
        .joint(JointSpec::fixed("hand_joint", &parent, "hand").origin(Placement::translation([0.0, 0.0, 1.0])))
        .build(base)
        // Constant, valid input for either base (tests/models.rs builds it): this cannot fail.
        .expect("the built-in satellite is valid")
}
