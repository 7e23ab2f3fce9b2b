//! Topological order and compiled placements on seeded random trees whose links and joints are
//! listed in shuffled order: parent < child, siblings in description order, one body per
//! non-fixed joint, every link a frame, and every frame (and the whole robot's mass
//! distribution) where an independent walk over the description puts it.

mod common;

use std::collections::HashMap;

use common::{Pose, assert_mat_close, assert_pose_close, assert_vec_close, parallel_axis};
use nalgebra::{Matrix3, Vector3};
use spacearm_model::{Base, JointSpecKind, ModelDescription};
use spacearm_testutil::{random_tree_description, rpy_matrix};

/// Reference compilation: a recursive walk over the description, children in joint order.
struct Reference {
    /// Joint names of the moving bodies, depth-first pre-order.
    joint_order: Vec<String>,
    /// For each moving body (by joint name): the joint name of its parent body, None for the base.
    parent_joint: HashMap<String, Option<String>>,
    /// World pose of every link at q = 0.
    link_pose: HashMap<String, Pose>,
    /// The body (joint name of the joint moving it) each link belongs to.
    link_body: HashMap<String, Option<String>>,
}

fn reference(d: &ModelDescription) -> Reference {
    let root = d.links.iter().find(|l| !d.joints.iter().any(|j| j.child == l.name)).unwrap().name.clone();
    let mut r = Reference { joint_order: vec![], parent_joint: HashMap::new(), link_pose: HashMap::new(), link_body: HashMap::new() };
    fn walk(d: &ModelDescription, r: &mut Reference, link: &str, pose: Pose, body: Option<String>) {
        r.link_pose.insert(link.to_string(), pose);
        r.link_body.insert(link.to_string(), body.clone());
        for j in d.joints.iter().filter(|j| j.parent == link) {
            let child_pose = pose.then(&Pose::from_placement(&j.origin));
            if j.kind == JointSpecKind::Fixed {
                walk(d, r, &j.child, child_pose, body.clone());
            } else {
                r.joint_order.push(j.name.clone());
                r.parent_joint.insert(j.name.clone(), body.clone());
                walk(d, r, &j.child, child_pose, Some(j.name.clone()));
            }
        }
    }
    walk(d, &mut r, &root, Pose::identity(), None);
    r
}

#[test]
fn random_trees_compile_in_topological_order() {
    let mut seen_fixed = 0;
    let mut seen_massless_body = 0;
    for seed in 0..200u64 {
        let n = 1 + (seed as usize * 7) % 40;
        let (d, _) = random_tree_description(seed, n);
        let base = if seed % 2 == 0 { Base::Fixed } else { Base::Floating };
        let m = d.clone().build(base).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        let r = reference(&d);

        // One body per non-fixed joint, in depth-first order with siblings as described.
        let n_moving = d.joints.iter().filter(|j| j.kind != JointSpecKind::Fixed).count();
        seen_fixed += d.joints.len() - n_moving;
        assert_eq!(m.nq(), n_moving, "seed {seed}");
        assert_eq!(m.nv(), n_moving + if base == Base::Floating { 6 } else { 0 });
        assert_eq!(m.joint_names(), r.joint_order, "seed {seed}");

        // Parent before child, and the right parent.
        let index: HashMap<&str, usize> = m.joint_names().into_iter().enumerate().map(|(i, n)| (n, i)).collect();
        for (i, b) in m.bodies().iter().enumerate() {
            if let Some(p) = b.parent {
                assert!(p < i, "seed {seed}: body {i} has parent {p}");
            }
            let want = r.parent_joint[&b.joint.name].as_ref().map(|j| index[j.as_str()]);
            assert_eq!(b.parent, want, "seed {seed}: parent of {}", b.joint.name);
            let spec = d.joints.iter().find(|j| j.name == b.joint.name).unwrap();
            assert_eq!(b.name, spec.child);
            if b.inertia.mass == 0.0 {
                seen_massless_body += 1;
            }
        }
        // Siblings directly under the same link keep the description's joint order.
        for link in &d.links {
            let under: Vec<usize> =
                d.joints.iter().filter(|j| j.parent == link.name && j.kind != JointSpecKind::Fixed).map(|j| index[j.name.as_str()]).collect();
            assert!(under.windows(2).all(|w| w[0] < w[1]), "seed {seed}: siblings under {} reordered", link.name);
        }

        // Every link is a frame, exactly once, on the right body, at the right place at q = 0.
        assert_eq!(m.frames().len(), d.links.len());
        let mut body_pose: Vec<Pose> = Vec::with_capacity(m.nq());
        for b in m.bodies() {
            let parent = b.parent.map_or(Pose::identity(), |p| body_pose[p]);
            body_pose.push(parent.then(&Pose::from_iso(&b.joint.placement)));
        }
        for l in &d.links {
            let f = m.frame(m.frame_id(&l.name).unwrap()).unwrap();
            let want_body = r.link_body[&l.name].as_ref().map(|j| index[j.as_str()]);
            assert_eq!(f.body, want_body, "seed {seed}: body of frame {}", l.name);
            let world = f.body.map_or(Pose::identity(), |b| body_pose[b]).then(&Pose::from_iso(&f.placement));
            assert_pose_close(&world, &r.link_pose[&l.name], 1e-12, &format!("seed {seed}: frame {}", l.name));
        }
        let root = m.frames().iter().filter(|f| f.body.is_none()).map(|f| f.name.as_str()).next().unwrap();
        assert_eq!(root, m.base_link());

        // Mass distribution at q = 0: total mass, CoM and inertia about the world origin.
        let (mut mass, mut first, mut second) = (0.0, Vector3::zeros(), Matrix3::zeros());
        for l in &d.links {
            if let Some(i) = &l.inertial {
                let pose = r.link_pose[&l.name];
                let rot = pose.r * rpy_matrix(i.origin.rpy);
                let c = pose.apply(Vector3::from(i.origin.xyz));
                mass += i.mass;
                first += c * i.mass;
                second += rot * i.matrix() * rot.transpose() + parallel_axis(c) * i.mass;
            }
        }
        assert!((m.total_mass() - mass).abs() <= 1e-12 * (1.0 + mass), "seed {seed}: total mass");
        let (mut m_mass, mut m_first, mut m_second) = (0.0, Vector3::zeros(), Matrix3::zeros());
        let mut add = |pose: &Pose, inertia: &spacearm_model::Inertia| {
            let c = pose.apply(inertia.com);
            m_mass += inertia.mass;
            m_first += c * inertia.mass;
            m_second += pose.r * inertia.rotational * pose.r.transpose() + parallel_axis(c) * inertia.mass;
        };
        add(&Pose::identity(), m.base_inertia());
        for (b, pose) in m.bodies().iter().zip(&body_pose) {
            add(pose, &b.inertia);
        }
        assert!((m_mass - mass).abs() <= 1e-12 * (1.0 + mass));
        assert_vec_close(&m_first, &first, 1e-11, &format!("seed {seed}: first moment"));
        assert_mat_close(&m_second, &second, 1e-11, &format!("seed {seed}: second moment"));
    }
    assert!(seen_fixed > 500, "the generator must exercise fixed joints ({seen_fixed})");
    assert!(seen_massless_body > 10, "and massless bodies ({seen_massless_body})");
}

#[test]
fn compiled_joints_carry_the_description() {
    for seed in 0..50u64 {
        let (d, _) = random_tree_description(seed, 25);
        let m = d.clone().build(Base::Floating).unwrap();
        for b in m.bodies() {
            let spec = d.joints.iter().find(|j| j.name == b.joint.name).unwrap();
            let axis = Vector3::from(spec.axis);
            assert!((b.joint.axis.into_inner() - axis / axis.norm()).norm() < 1e-15);
            match spec.kind {
                JointSpecKind::Continuous => {
                    assert_eq!(b.joint.kind, spacearm_model::JointType::Continuous);
                    assert_eq!((b.joint.limits.lower, b.joint.limits.upper), (f64::NEG_INFINITY, f64::INFINITY));
                    assert_eq!((b.joint.limits.velocity, b.joint.limits.effort), (spec.limits.velocity, spec.limits.effort));
                }
                JointSpecKind::Revolute => {
                    assert_eq!(b.joint.kind, spacearm_model::JointType::Revolute);
                    assert_eq!(b.joint.limits, spec.limits);
                }
                JointSpecKind::Prismatic => {
                    assert_eq!(b.joint.kind, spacearm_model::JointType::Prismatic);
                    assert_eq!(b.joint.limits, spec.limits);
                }
                _ => unreachable!(),
            }
        }
        assert_eq!(m.effort_limits(), m.bodies().iter().map(|b| b.joint.limits.effort).collect::<Vec<_>>());
    }
}

#[test]
fn link_order_in_the_description_does_not_matter() {
    // The same tree with links listed in two different orders compiles to the same bodies.
    for seed in 0..30u64 {
        let (d, _) = random_tree_description(seed, 20);
        let mut d2 = d.clone();
        d2.links.reverse();
        let (a, b) = (d.build(Base::Fixed).unwrap(), d2.build(Base::Fixed).unwrap());
        assert_eq!(a.bodies(), b.bodies());
        assert_eq!(a.base_inertia(), b.base_inertia());
    }
}
