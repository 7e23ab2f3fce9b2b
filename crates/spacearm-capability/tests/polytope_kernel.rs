//! The floating-base exact polytopes by the kernel (`CapabilityWorkspace::evaluate_polytope_into`,
//! `ImeWorkspace::ime_polytope`: the torque map and the zonotope's generators `B⁻¹ Q_Gᵀ L_H⁻¹ L`
//! from the ellipsoid kernel's factors) against the generic path (`evaluate_polytope`: `J*`, `H*`,
//! `W·S` through `ImeTerms`, the forward map `(J M⁻¹ X)⁻¹ J M⁻¹`), on the `States::bench`
//! postures of sat7: the IME (100 kg cube, hand frame), DME and MFE, both variants, six, three and
//! two task axes — the same vertex count, volume and support in random directions. After one pass
//! over the states, a second pass allocates nothing (counting allocator: this test binary only).

use nalgebra::{Matrix3, Vector3};
use spacearm_capability::{CapabilityRequest, CapabilityWorkspace, ImeVariant, Polytope, Task, TaskAxes};
use spacearm_dynamics::{ModelData, Payload};
use spacearm_model::{Base, FrameId, Model};
use spacearm_testutil::{CountingAllocator, Rng, States, count};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn sat7() -> (Model, FrameId) {
    let model = Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/models/sat7.urdf"), Base::Floating).unwrap();
    let hand = model.frame_id("hand").unwrap();
    (model, hand)
}

fn requests(hand: FrameId) -> Vec<(CapabilityRequest, String)> {
    let cube = Payload::new(100.0, Vector3::new(0.0, 0.0, 0.25), Matrix3::identity() * 4.17).unwrap();
    let mut out = Vec::new();
    for (axes, a) in [(TaskAxes::ALL, "6-D"), (TaskAxes::LINEAR, "3-D"), (TaskAxes::from_names(&["vx", "vz"]).unwrap(), "x–z")] {
        for v in [ImeVariant::TorqueOptimal, ImeVariant::Paper] {
            let task = Task::new(hand).axes(axes);
            out.push((CapabilityRequest::ime(task.clone(), cube).variant(v), format!("ime {a} {v:?}")));
            out.push((CapabilityRequest::dme(task.clone()).variant(v), format!("dme {a} {v:?}")));
            out.push((CapabilityRequest::mfe(task).variant(v), format!("mfe {a} {v:?}")));
        }
    }
    out
}

fn assert_same(kernel: &Polytope, generic: &Polytope, rng: &mut Rng, what: &str) {
    assert_eq!(kernel.vertices().nrows(), generic.vertices().nrows(), "{what}: vertex counts");
    assert_eq!(kernel.halfspaces().0.nrows(), generic.halfspaces().0.nrows(), "{what}: facet counts");
    let (vk, vg) = (kernel.volume(), generic.volume());
    assert!((vk - vg).abs() <= 1e-8 * vg, "{what}: volume {vk} vs {vg}");
    let scale = generic.vertices().amax();
    for _ in 0..10 {
        let d = rng.unit_vector(generic.dim());
        let (a, b) = (kernel.support(&d).unwrap(), generic.support(&d).unwrap());
        assert!((a - b).abs() <= 1e-9 * scale, "{what}: support {a} vs {b}");
    }
}

#[test]
fn kernel_polytopes_equal_the_generic_path() {
    let (model, hand) = sat7();
    let mut data = model.data();
    let states = States::bench(&model);
    let mut rng = Rng(17);
    for (request, what) in requests(hand) {
        let mut ws = CapabilityWorkspace::new(&model, &request).unwrap();
        let mut compared = 0;
        for i in (0..states.len()).step_by(8) {
            let q = states.q(i);
            let generic = ws.evaluate_polytope(&model, &mut data, q);
            let kernel = ws.evaluate_polytope_into(&model, &mut data, q);
            match (kernel, generic) {
                (Ok(k), Ok(g)) => {
                    assert_same(k, &g, &mut rng, &format!("{what}, state {i}"));
                    compared += 1;
                }
                (Err(k), Err(g)) => assert_eq!(std::mem::discriminant(&k), std::mem::discriminant(&g), "{what}, state {i}: {k} vs {g}"),
                (k, g) => panic!("{what}, state {i}: kernel {:?} vs generic {:?}", k.map(|p| p.vertices().nrows()), g.map(|p| p.vertices().nrows())),
            }
        }
        assert!(compared > 100, "{what}: only {compared} states compared");
    }
}

#[test]
fn kernel_polytopes_allocate_nothing_after_a_pass() {
    let (model, hand) = sat7();
    let mut data = model.data();
    let states = States::bench(&model);
    for (request, what) in requests(hand) {
        let mut ws = CapabilityWorkspace::new(&model, &request).unwrap();
        let mut pass = |ws: &mut CapabilityWorkspace| {
            for i in 0..states.len() {
                let _ = ws.evaluate_polytope_into(&model, &mut data, states.q(i)).map(|p| p.vertices().nrows());
            }
        };
        pass(&mut ws);
        let allocations = count(|| pass(&mut ws));
        assert_eq!(allocations, 0, "{what}: allocations in the second pass over {} states", states.len());
    }
}
