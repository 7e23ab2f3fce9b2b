//! Property tests of model building (issue 13, item 5): [`Model::from_description`] (and the
//! builder [`ModelDescription::build`]) on random hostile descriptions — names empty,
//! duplicated or dangling, parents forming cycles or forests, every joint kind, origins, axes,
//! limits and inertias with NaN, ±∞, ±1e300, 0, −0, 1e-300 — and on valid random descriptions
//! (`spacearm_testutil::random_tree_description`) with one field made hostile. Text loading
//! (URDF, JSON) is fuzzed by `fuzz_load.rs`. Every build returns — never panics — and
//!
//! - an error has a non-empty message and a kind ([`ModelError::kind`]);
//! - an `Ok` model has one frame per link, `nq` = the moving joints, finite unit axes, finite
//!   inertias with a positive semidefinite rotational part, a finite total mass equal to the sum
//!   of the link masses, and survives a JSON round trip unchanged.
//!
//! Few cases by default so the suite stays fast; `PROPTEST_CASES=1000 cargo test -p
//! spacearm-model --test proptest_api` runs longer.

use nalgebra::SymmetricEigen;
use proptest::prelude::*;
use spacearm_model::{Base, InertialSpec, JointLimits, JointSpec, JointSpecKind, LinkSpec, Model, ModelDescription, ModelError, Placement};
use spacearm_testutil::prop::{config, hostile};
use spacearm_testutil::random_tree_description;

/// A float that is rarely hostile (a description holds dozens of them: most builds should not
/// fail on the first one).
fn mostly() -> impl Strategy<Value = f64> {
    prop_oneof![40 => -1.0..1.0f64, 1 => hostile(60)]
}

fn arr3() -> impl Strategy<Value = [f64; 3]> {
    [mostly(), mostly(), mostly()]
}

/// A name from a small pool, so that duplicates and dangling references are frequent.
fn name() -> impl Strategy<Value = String> {
    prop_oneof![40 => (0usize..6).prop_map(|k| format!("l{k}")), 1 => Just(String::new()), 1 => Just("ü nicode / \"q\" <x>".to_string())]
}

fn kind() -> impl Strategy<Value = JointSpecKind> {
    prop_oneof![
        4 => Just(JointSpecKind::Revolute),
        2 => Just(JointSpecKind::Continuous),
        3 => Just(JointSpecKind::Prismatic),
        3 => Just(JointSpecKind::Fixed),
        1 => Just(JointSpecKind::Floating),
        1 => Just(JointSpecKind::Planar),
        1 => Just(JointSpecKind::Spherical),
    ]
}

fn inertial() -> impl Strategy<Value = Option<InertialSpec>> {
    let spec = (arr3(), arr3(), mostly(), [mostly(), mostly(), mostly(), mostly(), mostly(), mostly()], prop_oneof![12 => Just(true), 1 => Just(false)])
        .prop_map(|(xyz, rpy, mass, i, physical)| {
            // Half of them physical (diagonal, triangle inequality), so that builds succeed often.
            let inertia = if physical {
                let (a, b) = (i[0].abs() + 0.1, i[3].abs() + 0.1);
                [a, 0.0, 0.0, b, 0.0, a.max(b)]
            } else {
                i
            };
            InertialSpec { origin: Placement::new(xyz, rpy), mass: if physical { mass.abs() * 5.0 } else { mass }, inertia }
        });
    prop_oneof![1 => Just(None), 4 => spec.prop_map(Some)]
}

fn joint() -> impl Strategy<Value = JointSpec> {
    (name(), kind(), name(), name(), arr3(), arr3(), arr3(), prop_oneof![6 => Just(true), 1 => Just(false)], [mostly(), mostly(), mostly(), mostly()]).prop_map(
        |(n, kind, parent, child, xyz, rpy, axis, unit, l)| {
            let norm = axis.iter().map(|x| x * x).sum::<f64>().sqrt();
            let axis = if unit && norm.is_finite() && norm > 1e-3 { axis.map(|x| x / norm) } else { axis };
            let limits = JointLimits::new(-l[0].abs() * 3.0, l[1].abs() * 3.0, l[2].abs() * 10.0, if l[3] < -0.9 { l[3] } else { l[3].abs() * 100.0 });
            JointSpec { name: format!("j_{n}"), kind, parent, child, origin: Placement::new(xyz, rpy), axis, limits }
        },
    )
}

fn description() -> impl Strategy<Value = ModelDescription> {
    (
        prop_oneof![30 => Just("robot".to_string()), 1 => Just(String::new())],
        proptest::collection::vec((name(), inertial()), 0..7),
        proptest::collection::vec(joint(), 0..7),
        proptest::option::of(proptest::collection::vec(any::<usize>(), 6)),
    )
        .prop_map(|(n, links, mut joints, tree)| {
            // Mostly a tree: link k + 1 the child of joint k, its parent an earlier link, the
            // links renamed apart (hostile names and topologies otherwise).
            if let Some(parents) = &tree {
                joints.truncate(links.len().saturating_sub(1));
                for (k, j) in joints.iter_mut().enumerate() {
                    j.parent = format!("t{}", parents[k] % (k + 1));
                    j.child = format!("t{}", k + 1);
                    j.name = format!("tj{k}");
                }
            }
            let renamed = |k: usize, name: String| if tree.is_some() { format!("t{k}") } else { name };
            let mut d = ModelDescription::new(n);
            for (k, (name, inertial)) in links.into_iter().enumerate() {
                d = d.link(LinkSpec { name: renamed(k, name), inertial });
            }
            for j in joints {
                d = d.joint(j);
            }
            d
        })
}

/// `e` is a usable error: a message, and a kind.
fn check_error(e: &ModelError) {
    assert!(!e.to_string().trim().is_empty(), "empty message: {e:?}");
    let _ = e.kind();
}

/// An accepted model is well formed and survives a JSON round trip.
fn check_model(d: &ModelDescription, m: &Model) {
    assert_eq!(m.frames().len(), d.links.len(), "one frame per link");
    let moving = d.joints.iter().filter(|j| matches!(j.kind, JointSpecKind::Revolute | JointSpecKind::Continuous | JointSpecKind::Prismatic)).count();
    assert_eq!(m.nq(), moving);
    assert_eq!(m.nv(), moving + m.base_dofs());
    assert_eq!(m.neutral().len(), m.nq());
    assert_eq!(m.effort_limits().len(), m.nq());
    for b in m.bodies() {
        let axis = b.joint.axis.into_inner();
        assert!(axis.iter().all(|x| x.is_finite()) && (axis.norm() - 1.0).abs() < 1e-6, "joint {} axis {axis:?}", b.joint.name);
        assert!(b.joint.placement.translation.vector.iter().chain(b.joint.placement.rotation.coords.iter()).all(|x| x.is_finite()));
        assert!(b.parent.is_none_or(|p| p < m.bodies().len()));
    }
    let mut mass = m.base_inertia().mass;
    for i in std::iter::once(m.base_inertia()).chain(m.bodies().iter().map(|b| &b.inertia)) {
        assert!(i.mass.is_finite() && i.mass >= 0.0, "mass {}", i.mass);
        assert!(i.com.iter().chain(i.rotational.iter()).all(|x| x.is_finite()), "inertia {i:?}");
        let eig = SymmetricEigen::new(i.rotational).eigenvalues;
        assert!(eig.iter().all(|&x| x >= -1e-9 * (1.0 + i.rotational.amax())), "rotational inertia not PSD: {eig:?}");
    }
    mass += m.bodies().iter().map(|b| b.inertia.mass).sum::<f64>();
    let given: f64 = d.links.iter().filter_map(|l| l.inertial.map(|i| i.mass)).sum();
    assert!((m.total_mass() - mass).abs() <= 1e-12 * (1.0 + mass), "total mass {} vs bodies {mass}", m.total_mass());
    assert!((m.total_mass() - given).abs() <= 1e-9 * (1.0 + given), "total mass {} vs links {given}", m.total_mass());
    let back = Model::from_json(&m.to_json()).expect("JSON round trip");
    assert_eq!(back.description(), m.description());
    assert_eq!(back.bodies(), m.bodies());
    assert_eq!(back.frames(), m.frames());
}

fn build(d: ModelDescription, floating: bool) {
    let base = if floating { Base::Floating } else { Base::Fixed };
    match d.clone().build(base) {
        Ok(m) => check_model(&d, &m),
        Err(e) => check_error(&e),
    }
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn hostile_descriptions_never_panic(d in description(), floating in any::<bool>()) {
        build(d, floating);
    }

    /// A valid random description with one number replaced by a hostile one.
    #[test]
    fn one_hostile_field_never_panics(seed in 0u64..1000, n in 1usize..7, floating in any::<bool>(), pick in any::<usize>(), field in 0u8..12, x in hostile(60)) {
        let (mut d, _) = random_tree_description(seed, n);
        let joints = d.joints.len();
        let links = d.links.len();
        if joints > 0 {
            let j = &mut d.joints[pick % joints];
            match field {
                0 => j.origin.xyz[pick % 3] = x,
                1 => j.origin.rpy[pick % 3] = x,
                2 => j.axis[pick % 3] = x,
                3 => j.limits.lower = x,
                4 => j.limits.upper = x,
                5 => j.limits.velocity = x,
                6 => j.limits.effort = x,
                _ => {}
            }
        }
        if let Some(i) = d.links[pick % links].inertial.as_mut() {
            match field {
                7 => i.mass = x,
                8 => i.inertia[pick % 6] = x,
                9 => i.origin.xyz[pick % 3] = x,
                10 => i.origin.rpy[pick % 3] = x,
                11 => i.inertia[pick % 6] *= 1e300,
                _ => {}
            }
        }
        build(d, floating);
    }
}

/// Found by `one_hostile_field_never_panics`: a fixed joint with a velocity limit of −∞ was
/// accepted (the sign checks ran for moving joints only), and its JSON round trip changed the
/// model (an absent bound is written `null` and read back as +∞). Negative velocity and effort
/// limits are now refused on every joint.
#[test]
fn a_negative_limit_on_a_fixed_joint_is_refused() {
    for (velocity, effort) in [(f64::NEG_INFINITY, 1.0), (1.0, -2.0)] {
        let d = ModelDescription::new("r")
            .link(LinkSpec::new("a").with_inertia(spacearm_model::Inertia::point(1.0, nalgebra::Vector3::zeros())))
            .link(LinkSpec::new("b"))
            .joint(JointSpec::fixed("weld", "a", "b").limits(JointLimits::new(-1.0, 1.0, velocity, effort)));
        let e = d.build(Base::Floating).unwrap_err();
        assert!(matches!(&e, ModelError::NegativeLimit { joint, .. } if joint == "weld"), "{e}");
    }
}
