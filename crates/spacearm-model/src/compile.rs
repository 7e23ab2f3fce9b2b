//! From a validated description to the compiled tree: topology checks, topological order,
//! fixed-joint merging (a fixed child's mass counts in its parent body, its frame is kept).

use std::collections::HashMap;

use nalgebra::{Isometry3, Unit, Vector3};

use crate::description::{JointLimits, JointSpecKind, ModelDescription};
use crate::error::ModelError;
use crate::inertia::Inertia;
use crate::model::{Base, Body, Frame, Joint, JointType, Model, ModelId};
use crate::validate;

/// Parent joint of each link and children of each link, by index.
struct Topology {
    root: usize,
    children: Vec<Vec<usize>>, // link -> joints whose parent it is, in description order
    joint_child: Vec<usize>,
}

fn topology(d: &ModelDescription) -> Result<Topology, ModelError> {
    if d.links.is_empty() {
        return Err(ModelError::Empty);
    }
    let mut index: HashMap<&str, usize> = HashMap::with_capacity(d.links.len());
    for (i, l) in d.links.iter().enumerate() {
        if index.insert(l.name.as_str(), i).is_some() {
            return Err(ModelError::DuplicateLink(l.name.clone()));
        }
    }
    let mut seen_joint: HashMap<&str, ()> = HashMap::with_capacity(d.joints.len());
    let mut parent_joint: Vec<Option<usize>> = vec![None; d.links.len()];
    let mut parent_link: Vec<Option<usize>> = vec![None; d.links.len()];
    let mut children = vec![Vec::new(); d.links.len()];
    let mut joint_child = Vec::with_capacity(d.joints.len());
    for (j, joint) in d.joints.iter().enumerate() {
        if seen_joint.insert(joint.name.as_str(), ()).is_some() {
            return Err(ModelError::DuplicateJoint(joint.name.clone()));
        }
        let find = |role: &'static str, link: &str| {
            index.get(link).copied().ok_or_else(|| ModelError::MissingLink { joint: joint.name.clone(), role, link: link.into() })
        };
        let p = find("parent", &joint.parent)?;
        let c = find("child", &joint.child)?;
        if p == c {
            return Err(ModelError::Cycle(vec![joint.parent.clone()]));
        }
        if let Some(other) = parent_joint[c] {
            return Err(ModelError::MultipleParents { link: joint.child.clone(), joints: vec![d.joints[other].name.clone(), joint.name.clone()] });
        }
        parent_joint[c] = Some(j);
        parent_link[c] = Some(p);
        children[p].push(j);
        joint_child.push(c);
    }
    let roots: Vec<usize> = (0..d.links.len()).filter(|&i| parent_joint[i].is_none()).collect();
    let cycle_from = |start: usize| {
        // Every link here has a parent: walking up must revisit one; report that loop. The step
        // at which each link was reached finds the loop's start in O(1) (a linear walk).
        let mut step_of: HashMap<usize, usize> = HashMap::new();
        let mut path = vec![start];
        step_of.insert(start, 0);
        let mut at = start;
        while let Some(p) = parent_link[at] {
            if let Some(&k) = step_of.get(&p) {
                return ModelError::Cycle(path[k..].iter().rev().map(|&i| d.links[i].name.clone()).collect());
            }
            step_of.insert(p, path.len());
            path.push(p);
            at = p;
        }
        ModelError::Cycle(path.iter().map(|&i| d.links[i].name.clone()).collect())
    };
    match roots.len() {
        0 => return Err(cycle_from(0)),
        1 => {}
        _ => {
            return Err(ModelError::MultipleRoots(roots.iter().map(|&i| d.links[i].name.clone()).collect()));
        }
    }
    let root = roots[0];
    let mut reached = vec![false; d.links.len()];
    let mut stack = vec![root];
    while let Some(l) = stack.pop() {
        reached[l] = true;
        stack.extend(children[l].iter().map(|&j| joint_child[j]));
    }
    if let Some(unreached) = reached.iter().position(|r| !r) {
        return Err(cycle_from(unreached));
    }
    Ok(Topology { root, children, joint_child })
}

impl Model {
    /// Validates a description and compiles it into the tree the algorithms use.
    ///
    /// Checks, each failure naming the element: finite numbers, masses ≥ 0 (a massless link
    /// must have zero inertia), rotational inertias positive semidefinite and satisfying the
    /// triangle inequality, unit joint axes (normalized only within 1e-9), ordered limits,
    /// supported joint types, unique names, existing links, a single root, no cycles.
    pub fn from_description(description: ModelDescription, base: Base) -> Result<Model, ModelError> {
        if description.name.is_empty() {
            return Err(ModelError::EmptyName { element: "the robot" });
        }
        description.links.iter().try_for_each(validate::link)?;
        description.joints.iter().try_for_each(validate::joint)?;
        let topo = topology(&description)?;
        let d = &description;

        let mut bodies: Vec<Body> = Vec::new();
        let mut frames: Vec<Frame> = Vec::with_capacity(d.links.len());
        let mut base_inertia = Inertia::zero();
        // (link, its body, the link frame in the body frame), depth first, children in order.
        let mut stack = vec![(topo.root, None::<usize>, Isometry3::identity())];
        while let Some((link, body, placement)) = stack.pop() {
            let spec = &d.links[link];
            if let Some(inertial) = &spec.inertial {
                let inertia = inertial.to_inertia().transformed(&placement);
                let target = match body {
                    None => &mut base_inertia,
                    Some(b) => &mut bodies[b].inertia,
                };
                *target = target.combined(&inertia);
            }
            frames.push(Frame { name: spec.name.clone(), body, placement });
            for &j in topo.children[link].iter().rev() {
                let js = &d.joints[j];
                let child = topo.joint_child[j];
                let origin = placement * js.origin.isometry();
                let kind = match js.kind {
                    JointSpecKind::Fixed => {
                        stack.push((child, body, origin));
                        continue;
                    }
                    JointSpecKind::Revolute => JointType::Revolute,
                    JointSpecKind::Continuous => JointType::Continuous,
                    JointSpecKind::Prismatic => JointType::Prismatic,
                    // Rejected by validate::joint.
                    JointSpecKind::Floating | JointSpecKind::Planar | JointSpecKind::Spherical => {
                        continue;
                    }
                };
                let mut limits = js.limits;
                if kind == JointType::Continuous {
                    limits = JointLimits { lower: f64::NEG_INFINITY, upper: f64::INFINITY, ..limits };
                }
                // Pushed now so indices follow the (reversed) push order; fixed below.
                bodies.push(Body {
                    name: d.links[child].name.clone(),
                    parent: body,
                    joint: Joint { name: js.name.clone(), kind, axis: Unit::new_normalize(Vector3::from(js.axis)), placement: origin, limits },
                    inertia: Inertia::zero(),
                });
                stack.push((child, Some(bodies.len() - 1), Isometry3::identity()));
            }
        }
        // Inputs are bounded (validate::MAX_INERTIA_MAGNITUDE), offsets are not: a merged child
        // far away can still overflow `m |c|²` (docs/theory.md §4.3).
        let overflow = |name: &str, i: &Inertia| match i.spatial_matrix().iter().find(|x| !x.is_finite()) {
            Some(&value) => Err(ModelError::InertiaTooLarge { link: name.into(), field: "merged spatial inertia", value }),
            None => Ok(()),
        };
        overflow(&d.links[topo.root].name, &base_inertia)?;
        bodies.iter().try_for_each(|b| overflow(&b.name, &b.inertia))?;
        let (bodies, frames) = renumber_depth_first(bodies, frames);
        let gravity = match base {
            Base::Fixed => Vector3::from(Model::EARTH_GRAVITY),
            Base::Floating => Vector3::zeros(),
        };
        Ok(Model { id: ModelId::fresh(), base_link: d.links[topo.root].name.clone(), description, base, base_inertia, bodies, frames, gravity })
    }
}

/// Bodies were numbered when pushed (siblings in reverse); renumber them in the order the
/// depth-first walk visited them (the order of their frames), so that `parent < child` holds
/// and siblings follow the description's order.
fn renumber_depth_first(bodies: Vec<Body>, frames: Vec<Frame>) -> (Vec<Body>, Vec<Frame>) {
    let mut new_index = vec![usize::MAX; bodies.len()];
    let mut next = 0;
    for f in &frames {
        if let Some(b) = f.body
            && new_index[b] == usize::MAX
        {
            new_index[b] = next;
            next += 1;
        }
    }
    let mut slots: Vec<Option<Body>> = (0..bodies.len()).map(|_| None).collect();
    for (old, mut body) in bodies.into_iter().enumerate() {
        body.parent = body.parent.map(|p| new_index[p]);
        slots[new_index[old]] = Some(body);
    }
    let bodies: Vec<Body> = slots.into_iter().flatten().collect();
    let frames = frames.into_iter().map(|f| Frame { body: f.body.map(|b| new_index[b]), ..f }).collect();
    (bodies, frames)
}
